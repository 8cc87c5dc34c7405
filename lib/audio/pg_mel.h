/* pg_mel: Slaney mel filterbank and power-to-dB conversion (librosa 0.10.0
 * filters.mel with htk=False, norm="slaney", and power_to_db with ref 1).
 *
 * Slaney's mel scale is linear below 1 kHz (200/3 Hz per mel) and
 * logarithmic above (step ln(6.4)/27 per mel). Band i is a triangle over
 * mel_f[i]..mel_f[i+2] scaled by 2/(mel_f[i+2] - mel_f[i]) (constant area).
 * The weights are rounded to float32 as librosa stores them; everything
 * else is double. */
#ifndef PG_MEL_H
#define PG_MEL_H

#include <stddef.h>
#include "util/pg_err.h"

typedef struct pg_mel {
    int n_mels;
    int n_bins;     /* n_fft/2 + 1 */
    int *first;     /* per band: first FFT bin with a non-zero weight */
    int *count;     /* per band: number of bins from first */
    size_t *off;    /* per band: offset of its weights in w */
    double *w;      /* the non-zero weights, band after band */
} pg_mel;

/* fmax <= 0 means sr/2. */
int pg_mel_init(pg_mel *m, double sr, int n_fft, int n_mels, double fmin, double fmax,
                pg_err *err);
void pg_mel_free(pg_mel *m);

/* mel[0..n_mels) = filterbank applied to a power spectrum pow[0..n_bins). */
void pg_mel_apply(const pg_mel *m, const double *pow, double *mel);

/* Slaney mel scale. */
double pg_mel_from_hz(double hz);
double pg_mel_to_hz(double mel);

/* In place: x = 10*log10(max(amin, x)) with amin = float32(1e-10), then, when
 * top_db >= 0, x = max(x, max(x) - top_db) over all n values. */
void pg_mel_power_to_db(double *x, size_t n, double top_db);

#endif
