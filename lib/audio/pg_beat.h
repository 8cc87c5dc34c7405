/* pg_beat: tempo estimation and beat tracking (librosa 0.10.0 beat_track).
 *
 * Follows SPEC §3 "Tempo and beats": tempo from the mean windowed
 * autocorrelation of the onset envelope with a log-normal prior around
 * start_bpm, then Ellis' dynamic-programming tracker and librosa 0.10.0's
 * trimming (which drops the last strong beat). Frames are onset-envelope
 * frames (hop samples each, frame 0 centred on sample 0).
 *
 * The reference never passes the sample rate, so librosa assumes 22050 Hz
 * for 44.1 kHz audio; `sample_rate` is that *assumed* rate (22050 by
 * default, the true rate when the corrected option is asked for). It sets
 * the onset mel filterbank's fmax, the bpm <-> frame conversion and the
 * autocorrelation window (8 s). */
#ifndef PG_BEAT_H
#define PG_BEAT_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"

typedef struct pg_beat_opts {
    double sample_rate; /* rate the analysis assumes: 22050 (reference) */
    int hop;            /* samples per envelope frame: 1470 */
    int n_fft;          /* onset STFT size: 2048 */
    int n_mels;         /* onset mel bands: 128 */
    double start_bpm;   /* tempo prior centre: 120 */
    double tightness;   /* transition weight: 100 */
    int trim;           /* 1: librosa's trim of weak leading/trailing beats */
} pg_beat_opts;

/* The reference's values (above). */
void pg_beat_opts_default(pg_beat_opts *o);

typedef struct pg_beat_result {
    double tempo;     /* bpm; 0 when the envelope is all zero (or empty) */
    size_t n_beats;
    int64_t *frames;  /* n_beats increasing envelope frames; NULL when none */
} pg_beat_result;

void pg_beat_result_free(pg_beat_result *r);

/* Tempo and beats of a piece of mono audio (samples at 44.1 kHz, float in
 * [-1, 1)): computes the onset envelope (pg_onset) and tracks it. n may be
 * small (a piece shorter than one hop has one envelope frame: no beats).
 * Plans its own FFT for the call (FFTW's planner is not thread-safe: do not
 * call this from several threads at once); for many calls, compute the
 * envelope with one reused pg_onset context (pg_onset_envelope) and call
 * pg_beats_of_envelope, which is pure computation and thread-safe. */
int pg_beats_of_audio(const float *samples, size_t n, const pg_beat_opts *opts,
                      pg_beat_result *out, pg_err *err);

/* Tempo estimate (bpm) of an onset envelope; 0 for an all-zero one. */
int pg_beat_tempo_of_envelope(const float *env, size_t n, const pg_beat_opts *opts, double *bpm,
                         pg_err *err);

/* Beats of an envelope for a given tempo (bpm > 0). */
int pg_beats_track(const float *env, size_t n, double bpm, const pg_beat_opts *opts,
                   pg_beat_result *out, pg_err *err);

/* Tempo, then beats: what beat_track does with an onset envelope. */
int pg_beats_of_envelope(const float *env, size_t n, const pg_beat_opts *opts,
                         pg_beat_result *out, pg_err *err);

#endif
