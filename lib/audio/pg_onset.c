/* pg_onset: onset strength envelope (see pg_onset.h). */
#include "audio/pg_onset.h"

#include "audio/pg_mfcc.h"

#include <stdlib.h>
#include <string.h>

void pg_onset_opts_default(pg_onset_opts *o)
{
    o->sample_rate = 22050;
    o->n_fft = 2048;
    o->hop = 1470;
    o->n_mels = 128;
    o->top_db = 80;
}

int pg_onset_init(pg_onset *c, const pg_onset_opts *o, pg_err *err)
{
    memset(c, 0, sizeof *c);
    c->o = *o;
    if (pg_stft_init(&c->stft, o->n_fft, o->hop, 0, err) != 0)
        return -1;
    if (pg_mel_init(&c->mel, o->sample_rate, o->n_fft, o->n_mels, 0.0, 0.5 * o->sample_rate,
                    err) != 0) {
        pg_onset_free(c);
        return -1;
    }
    return 0;
}

void pg_onset_free(pg_onset *c)
{
    pg_stft_free(&c->stft);
    pg_mel_free(&c->mel);
    memset(c, 0, sizeof *c);
}

size_t pg_onset_frames(const pg_onset *c, size_t n)
{
    return pg_stft_frames(&c->stft, n);
}

int pg_onset_envelope(pg_onset *c, const float *x, size_t n, float *env, pg_err *err)
{
    double *S;
    size_t T;
    if (pg_mfcc_logmel(&c->stft, &c->mel, x, n, c->o.top_db, &S, &T, err) != 0)
        return -1;
    size_t nm = (size_t)c->mel.n_mels;
    env[0] = 0.0f;
    for (size_t t = 1; t < T; t++) {
        const double *cur = S + t * nm, *prev = cur - nm;
        double acc = 0;
        for (size_t b = 0; b < nm; b++) {
            double d = cur[b] - prev[b];
            if (d > 0)
                acc += d;
        }
        env[t] = (float)(acc / (double)nm);
    }
    free(S);
    return 0;
}
