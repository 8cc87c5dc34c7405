/* pg_stft: centred short-time power spectra (librosa.stft with center=True,
 * pad_mode="constant", a periodic Hann window, then |X|^2).
 *
 * Frame t is centred on sample t*hop: the signal is padded with n_fft/2
 * zeros on each side, so there are 1 + n/hop frames (n_fft even). The
 * context owns an FFTW single-precision r2c plan and its buffers; make one
 * per FFT size and reuse it for every clip (planning is the slow part and
 * FFTW's planner is not thread-safe: create contexts from one thread). */
#ifndef PG_STFT_H
#define PG_STFT_H

#include <stddef.h>
#include "util/pg_err.h"

typedef struct pg_stft {
    int n_fft;        /* even, >= 2 */
    int hop;          /* >= 1 */
    int n_bins;       /* n_fft/2 + 1 */
    double *window;   /* n_fft periodic Hann coefficients */
    float *in;        /* n_fft, FFTW-aligned */
    void *out;        /* n_bins fftwf_complex, FFTW-aligned */
    void *plan;       /* fftwf_plan */
} pg_stft;

/* measure: 1 plans with FFTW_MEASURE (slower to create, faster to run),
 * 0 with FFTW_ESTIMATE. */
int pg_stft_init(pg_stft *s, int n_fft, int hop, int measure, pg_err *err);
void pg_stft_free(pg_stft *s);

/* Number of centred frames of an n-sample signal: 1 + n/hop. */
size_t pg_stft_frames(const pg_stft *s, size_t n);

/* Power spectrum of frame t of x[0..n) into pow[0..n_bins). */
void pg_stft_power_frame(pg_stft *s, const float *x, size_t n, size_t t, double *pow);

#endif
