/* pg_silence: runs of exactly-zero audio samples.
 *
 * The GENEA recordings mark silence with digital zeros; the reference cuts
 * VQ-VAE training pieces at runs of at least 441 zero samples (10 ms at
 * 44.1 kHz). Each run is reported as [first, last], both inclusive. */
#ifndef PG_SILENCE_H
#define PG_SILENCE_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"

#define PG_SILENCE_MIN_RUN 441

typedef struct pg_silence {
    size_t n;           /* number of runs */
    int64_t *first;     /* first zero sample of run i */
    int64_t *last;      /* last zero sample of run i (inclusive) */
} pg_silence;

/* Runs of x[i] == 0 of length >= min_run (min_run >= 1). */
int pg_silence_find(const float *x, size_t n, size_t min_run, pg_silence *out, pg_err *err);
void pg_silence_free(pg_silence *s);

#endif
