/* pg_mfcc: MFCC of a clip as the reference computes them (SPEC §3):
 * librosa.feature.mfcc(y, sr=44100, n_mfcc=26, n_fft=2940, hop_length=1470)
 * in librosa 0.10.0, i.e. centred STFT with zero padding, power spectrum,
 * 128 Slaney mel bands up to sr/2, dB clipped 80 dB below the clip's
 * maximum, orthonormal DCT-II, no lifter.
 *
 * Output: T' x n_mfcc rows (T' = 1 + samples/hop), columns mfcc0.. The
 * context holds the FFT plan and filterbank: make one, reuse it for many
 * clips. */
#ifndef PG_MFCC_H
#define PG_MFCC_H

#include <stddef.h>
#include "util/pg_err.h"
#include "util/pg_mat.h"
#include "audio/pg_mel.h"
#include "audio/pg_stft.h"

typedef struct pg_mfcc_opts {
    double sample_rate; /* 44100 */
    int n_fft;          /* 2940 */
    int hop;            /* 1470 */
    int n_mels;         /* 128 */
    int n_mfcc;         /* 26 */
    double fmin;        /* 0 */
    double fmax;        /* 0 = sample_rate / 2 */
    double top_db;      /* 80; negative disables the clip */
} pg_mfcc_opts;

void pg_mfcc_opts_default(pg_mfcc_opts *o);

typedef struct pg_mfcc {
    pg_mfcc_opts o;
    pg_stft stft;
    pg_mel mel;
    double *dct;   /* n_mfcc x n_mels orthonormal DCT-II rows */
} pg_mfcc;

int pg_mfcc_init(pg_mfcc *c, const pg_mfcc_opts *o, pg_err *err);
void pg_mfcc_free(pg_mfcc *c);

/* MFCC of x[0..n) into out (allocated here: frames x n_mfcc). */
int pg_mfcc_compute(pg_mfcc *c, const float *x, size_t n, pg_mat *out, pg_err *err);

/* Column labels mfcc0 .. mfcc<n-1>. */
int pg_mfcc_labels(pg_mat_labels *l, int n_mfcc, pg_err *err);

/* Log-mel spectrogram (dB, clipped as above) of x: frames x n_mels, the
 * stage before the DCT (shared with the onset envelope). */
int pg_mfcc_logmel(pg_stft *stft, const pg_mel *mel, const float *x, size_t n, double top_db,
              double **out, size_t *frames, pg_err *err);

#endif
