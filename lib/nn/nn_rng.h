/* nn_rng: the trainers' seeded random numbers (xoshiro256**, seeded through
 * splitmix64).
 *
 * All state lives in a pg_rng the caller owns, so two generators with the
 * same seed give the same stream whatever else runs: weight init, shuffles
 * and dropout masks are reproducible from the seed alone. The streams are the
 * project's own (no attempt to reproduce PyTorch's or NumPy's). */
#ifndef NN_RNG_H
#define NN_RNG_H

#include <stddef.h>
#include <stdint.h>

typedef struct pg_rng {
    uint64_t s[4]; /* xoshiro256** state; never all zero */
} pg_rng;

void pg_rng_seed(pg_rng *r, uint64_t seed);
uint64_t pg_rng_u64(pg_rng *r);
/* Uniform in [0, 1) with 53 random bits. */
double pg_rng_uniform(pg_rng *r);
/* Uniform in [lo, hi). */
double pg_rng_range(pg_rng *r, double lo, double hi);
/* Standard normal (Box-Muller; one draw per call, two uniforms consumed). */
double pg_rng_normal(pg_rng *r);
/* Uniform integer in [0, n) without modulo bias; n > 0. */
uint64_t pg_rng_below(pg_rng *r, uint64_t n);
/* Fills x[n] with uniform values in [lo, hi] (hi only through float rounding). */
void pg_rng_fill_uniform(pg_rng *r, float *x, size_t n, float lo, float hi);
/* Fisher-Yates shuffles in place. */
void pg_rng_shuffle_int(pg_rng *r, int *a, size_t n);
void pg_rng_shuffle_size(pg_rng *r, size_t *a, size_t n);

#endif
