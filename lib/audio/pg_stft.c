/* pg_stft: centred power spectra with FFTW (see pg_stft.h). */
#include "audio/pg_stft.h"

#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int pg_stft_init(pg_stft *s, int n_fft, int hop, int measure, pg_err *err)
{
    memset(s, 0, sizeof *s);
    if (n_fft < 2 || n_fft % 2 != 0 || n_fft > (1 << 24))
        return pg_err_fail(err, "stft: n_fft must be even and in [2, 2^24], got %d", n_fft);
    if (hop < 1)
        return pg_err_fail(err, "stft: hop must be >= 1, got %d", hop);
    s->n_fft = n_fft;
    s->hop = hop;
    s->n_bins = n_fft / 2 + 1;
    s->window = malloc((size_t)n_fft * sizeof *s->window);
    s->in = fftwf_alloc_real((size_t)n_fft);
    s->out = fftwf_alloc_complex((size_t)s->n_bins);
    if (!s->window || !s->in || !s->out) {
        pg_stft_free(s);
        return pg_err_fail(err, "stft: out of memory for n_fft %d", n_fft);
    }
    /* Periodic ("fftbins") Hann, as scipy.signal.get_window('hann', N). */
    for (int i = 0; i < n_fft; i++)
        s->window[i] = 0.5 - 0.5 * cos(2.0 * M_PI * i / n_fft);
    s->plan = fftwf_plan_dft_r2c_1d(n_fft, s->in, (fftwf_complex *)s->out,
                                    measure ? FFTW_MEASURE : FFTW_ESTIMATE);
    if (!s->plan) {
        pg_stft_free(s);
        return pg_err_fail(err, "stft: FFTW could not plan a size-%d transform", n_fft);
    }
    return 0;
}

void pg_stft_free(pg_stft *s)
{
    if (s->plan)
        fftwf_destroy_plan((fftwf_plan)s->plan);
    fftwf_free(s->in);
    fftwf_free(s->out);
    free(s->window);
    memset(s, 0, sizeof *s);
}

size_t pg_stft_frames(const pg_stft *s, size_t n)
{
    return 1 + n / (size_t)s->hop;
}

void pg_stft_power_frame(pg_stft *s, const float *x, size_t n, size_t t, double *pow)
{
    const int nf = s->n_fft;
    /* Frame t covers padded samples [t*hop, t*hop + n_fft), i.e. signal
     * samples starting at t*hop - n_fft/2; outside [0, n) is zero. */
    long long start = (long long)(t * (size_t)s->hop) - nf / 2;
    if (start >= 0 && start + nf <= (long long)n) { /* interior frame */
        const float *src = x + start;
        for (int i = 0; i < nf; i++)
            s->in[i] = (float)((double)src[i] * s->window[i]);
    } else {
        for (int i = 0; i < nf; i++) {
            long long j = start + i;
            double v = (j >= 0 && j < (long long)n) ? (double)x[j] : 0.0;
            s->in[i] = (float)(v * s->window[i]);
        }
    }
    fftwf_execute((fftwf_plan)s->plan);
    const fftwf_complex *o = (const fftwf_complex *)s->out;
    for (int k = 0; k < s->n_bins; k++) {
        double re = o[k][0], im = o[k][1];
        pow[k] = re * re + im * im;
    }
}
