/* pg_mel: Slaney mel filterbank and dB conversion (see pg_mel.h). */
#include "audio/pg_mel.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define F_SP (200.0 / 3)    /* Hz per mel below 1 kHz */
#define MIN_LOG_HZ 1000.0

double pg_mel_from_hz(double hz)
{
    double min_log_mel = MIN_LOG_HZ / F_SP;
    double logstep = log(6.4) / 27.0;
    if (hz >= MIN_LOG_HZ)
        return min_log_mel + log(hz / MIN_LOG_HZ) / logstep;
    return hz / F_SP;
}

double pg_mel_to_hz(double mel)
{
    double min_log_mel = MIN_LOG_HZ / F_SP;
    double logstep = log(6.4) / 27.0;
    if (mel >= min_log_mel)
        return MIN_LOG_HZ * exp(logstep * (mel - min_log_mel));
    return F_SP * mel;
}

void pg_mel_free(pg_mel *m)
{
    free(m->first);
    free(m->count);
    free(m->off);
    free(m->w);
    memset(m, 0, sizeof *m);
}

int pg_mel_init(pg_mel *m, double sr, int n_fft, int n_mels, double f_lo, double f_hi,
                pg_err *err)
{
    memset(m, 0, sizeof *m);
    if (!(sr > 0) || n_fft < 2 || n_mels < 1 || n_mels > 4096)
        return pg_err_fail(err, "mel: invalid filterbank (sr %g, n_fft %d, n_mels %d)", sr, n_fft,
                       n_mels);
    if (f_hi <= 0)
        f_hi = sr / 2;
    if (!(f_lo >= 0 && f_lo < f_hi))
        return pg_err_fail(err, "mel: need 0 <= fmin < fmax, got %g, %g", f_lo, f_hi);
    int nb = n_fft / 2 + 1;
    m->n_mels = n_mels;
    m->n_bins = nb;
    double *fft_f = malloc((size_t)nb * sizeof *fft_f);
    double *mel_f = malloc((size_t)(n_mels + 2) * sizeof *mel_f);
    float *row = malloc((size_t)nb * sizeof *row);
    m->first = calloc((size_t)n_mels, sizeof *m->first);
    m->count = calloc((size_t)n_mels, sizeof *m->count);
    m->off = calloc((size_t)n_mels, sizeof *m->off);
    m->w = malloc((size_t)n_mels * (size_t)nb * sizeof *m->w); /* shrunk below */
    if (!fft_f || !mel_f || !row || !m->first || !m->count || !m->off || !m->w) {
        free(fft_f);
        free(mel_f);
        free(row);
        pg_mel_free(m);
        return pg_err_fail(err, "mel: out of memory");
    }
    /* np.fft.rfftfreq(n_fft, 1/sr): k * (1 / (n * d)). */
    double val = 1.0 / (n_fft * (1.0 / sr));
    for (int k = 0; k < nb; k++)
        fft_f[k] = k * val;
    /* n_mels + 2 points evenly spaced in mel (np.linspace, endpoint exact). */
    double lo = pg_mel_from_hz(f_lo), hi = pg_mel_from_hz(f_hi);
    double step = (hi - lo) / (n_mels + 1);
    for (int i = 0; i < n_mels + 2; i++)
        mel_f[i] = pg_mel_to_hz(i * step + lo);
    mel_f[n_mels + 1] = pg_mel_to_hz(hi);

    size_t used = 0;
    for (int i = 0; i < n_mels; i++) {
        double d0 = mel_f[i + 1] - mel_f[i], d1 = mel_f[i + 2] - mel_f[i + 1];
        double enorm = 2.0 / (mel_f[i + 2] - mel_f[i]);
        int first = -1, last = -1;
        for (int k = 0; k < nb; k++) {
            double lower = -(mel_f[i] - fft_f[k]) / d0;
            double upper = (mel_f[i + 2] - fft_f[k]) / d1;
            double w = fmax(0.0, fmin(lower, upper));
            /* librosa keeps float32 weights, scaled in place. */
            float w32 = (float)w;
            w32 = (float)((double)w32 * enorm);
            row[k] = w32;
            if (w32 != 0.0f) {
                if (first < 0)
                    first = k;
                last = k;
            }
        }
        m->off[i] = used;
        if (first < 0) { /* an empty band (too many mels for the FFT size) */
            m->first[i] = 0;
            m->count[i] = 0;
            continue;
        }
        m->first[i] = first;
        m->count[i] = last - first + 1;
        for (int k = first; k <= last; k++)
            m->w[used++] = row[k];
    }
    double *shrunk = realloc(m->w, (used ? used : 1) * sizeof *m->w);
    if (shrunk)
        m->w = shrunk;
    free(fft_f);
    free(mel_f);
    free(row);
    return 0;
}

void pg_mel_apply(const pg_mel *m, const double *pow, double *mel)
{
    for (int i = 0; i < m->n_mels; i++) {
        const double *w = m->w + m->off[i];
        const double *p = pow + m->first[i];
        double s = 0;
        for (int k = 0; k < m->count[i]; k++)
            s += w[k] * p[k];
        mel[i] = s;
    }
}

void pg_mel_power_to_db(double *x, size_t n, double top_db)
{
    const double amin = (double)1e-10f; /* numpy compares in float32 */
    double mx = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        double v = 10.0 * log10(x[i] > amin ? x[i] : amin);
        x[i] = v;
        if (v > mx)
            mx = v;
    }
    if (top_db >= 0 && n) {
        double floor_db = mx - top_db;
        for (size_t i = 0; i < n; i++)
            if (x[i] < floor_db)
                x[i] = floor_db;
    }
}
