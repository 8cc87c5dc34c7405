/* pg_mfcc: log-mel spectrogram and MFCC (see pg_mfcc.h). */
#include "audio/pg_mfcc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void pg_mfcc_opts_default(pg_mfcc_opts *o)
{
    o->sample_rate = 44100;
    o->n_fft = 2940;
    o->hop = 1470;
    o->n_mels = 128;
    o->n_mfcc = 26;
    o->fmin = 0;
    o->fmax = 0;
    o->top_db = 80;
}

int pg_mfcc_init(pg_mfcc *c, const pg_mfcc_opts *o, pg_err *err)
{
    memset(c, 0, sizeof *c);
    c->o = *o;
    if (o->n_mfcc < 1 || o->n_mfcc > o->n_mels)
        return pg_err_fail(err, "mfcc: n_mfcc must be in [1, n_mels = %d], got %d", o->n_mels,
                       o->n_mfcc);
    if (pg_stft_init(&c->stft, o->n_fft, o->hop, 0, err) != 0)
        return -1;
    if (pg_mel_init(&c->mel, o->sample_rate, o->n_fft, o->n_mels, o->fmin, o->fmax, err) != 0) {
        pg_mfcc_free(c);
        return -1;
    }
    size_t nm = (size_t)o->n_mels;
    c->dct = malloc((size_t)o->n_mfcc * nm * sizeof *c->dct);
    if (!c->dct) {
        pg_mfcc_free(c);
        return pg_err_fail(err, "mfcc: out of memory");
    }
    /* scipy.fftpack.dct(type=2, norm='ortho'): sqrt(1/N) for k = 0,
     * sqrt(2/N) otherwise, times cos(pi k (2n+1) / 2N). */
    for (int k = 0; k < o->n_mfcc; k++) {
        double s = k == 0 ? sqrt(1.0 / nm) : sqrt(2.0 / nm);
        for (size_t i = 0; i < nm; i++)
            c->dct[k * nm + i] = s * cos(M_PI * k * (2.0 * i + 1) / (2.0 * nm));
    }
    return 0;
}

void pg_mfcc_free(pg_mfcc *c)
{
    pg_stft_free(&c->stft);
    pg_mel_free(&c->mel);
    free(c->dct);
    memset(c, 0, sizeof *c);
}

int pg_mfcc_logmel(pg_stft *stft, const pg_mel *mel, const float *x, size_t n, double top_db,
              double **out, size_t *frames, pg_err *err)
{
    *out = NULL;
    *frames = 0;
    size_t T = pg_stft_frames(stft, n);
    size_t nm = (size_t)mel->n_mels;
    if (T > ((size_t)1 << 40) / nm)
        return pg_err_fail(err, "mel spectrogram: %zu frames is too many", T);
    double *S = malloc(T * nm * sizeof *S);
    double *pow = malloc((size_t)stft->n_bins * sizeof *pow);
    if (!S || !pow) {
        free(S);
        free(pow);
        return pg_err_fail(err, "mel spectrogram: out of memory for %zu frames", T);
    }
    for (size_t t = 0; t < T; t++) {
        pg_stft_power_frame(stft, x, n, t, pow);
        pg_mel_apply(mel, pow, S + t * nm);
    }
    free(pow);
    pg_mel_power_to_db(S, T * nm, top_db);
    *out = S;
    *frames = T;
    return 0;
}

int pg_mfcc_compute(pg_mfcc *c, const float *x, size_t n, pg_mat *out, pg_err *err)
{
    memset(out, 0, sizeof *out);
    double *S;
    size_t T;
    if (pg_mfcc_logmel(&c->stft, &c->mel, x, n, c->o.top_db, &S, &T, err) != 0)
        return -1;
    size_t nm = (size_t)c->o.n_mels, nc = (size_t)c->o.n_mfcc;
    if (pg_mat_init(out, T, nc, err) != 0) {
        free(S);
        return -1;
    }
    for (size_t t = 0; t < T; t++) {
        const double *s = S + t * nm;
        float *o = pg_mat_row(out, t);
        for (size_t k = 0; k < nc; k++) {
            const double *d = c->dct + k * nm;
            double acc = 0;
            for (size_t i = 0; i < nm; i++)
                acc += d[i] * s[i];
            o[k] = (float)acc;
        }
    }
    free(S);
    return 0;
}

int pg_mfcc_labels(pg_mat_labels *l, int n_mfcc, pg_err *err)
{
    if (pg_mat_labels_init(l, (size_t)n_mfcc, err) != 0)
        return -1;
    for (int k = 0; k < n_mfcc; k++)
        if (pg_mat_labels_setf(l, (size_t)k, err, "mfcc%d", k) != 0) {
            pg_mat_labels_free(l);
            return -1;
        }
    return 0;
}
