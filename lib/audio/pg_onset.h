/* pg_onset: onset strength envelope (librosa 0.10.0 onset.onset_strength
 * with n_fft 2048, hop 1470 and the default aggregate, mean).
 *
 * The reference never passes the sample rate, so librosa builds the mel
 * filterbank for 22050 Hz (fmax 11025) although the audio is 44.1 kHz:
 * `sample_rate` is that assumed rate (22050 by default; set the true rate
 * for the corrected option). env[0] = 0 and, for t >= 1,
 * env[t] = mean over bands of max(0, S[b,t] - S[b,t-1]) with S the log-mel
 * spectrogram (dB, clipped 80 dB below its maximum). One value per STFT
 * frame: 1 + samples/hop. */
#ifndef PG_ONSET_H
#define PG_ONSET_H

#include <stddef.h>
#include "util/pg_err.h"
#include "audio/pg_mel.h"
#include "audio/pg_stft.h"

typedef struct pg_onset_opts {
    double sample_rate; /* the rate librosa assumes: 22050 */
    int n_fft;          /* 2048 */
    int hop;            /* 1470 */
    int n_mels;         /* 128 */
    double top_db;      /* 80 */
} pg_onset_opts;

void pg_onset_opts_default(pg_onset_opts *o);

typedef struct pg_onset {
    pg_onset_opts o;
    pg_stft stft;
    pg_mel mel;
} pg_onset;

int pg_onset_init(pg_onset *c, const pg_onset_opts *o, pg_err *err);
void pg_onset_free(pg_onset *c);

/* Envelope length for n samples: 1 + n/hop. */
size_t pg_onset_frames(const pg_onset *c, size_t n);

/* Envelope of x[0..n) into env[0 .. pg_onset_frames(n)). */
int pg_onset_envelope(pg_onset *c, const float *x, size_t n, float *env, pg_err *err);

#endif
