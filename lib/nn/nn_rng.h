/* nn_rng: the trainers' seeded random numbers (xoshiro256**, seeded through
 * splitmix64).
 *
 * All state lives in a nn_rng the caller owns, so two generators with the
 * same seed give the same stream whatever else runs: weight init, shuffles
 * and dropout masks are reproducible from the seed alone. The streams are the
 * project's own (no attempt to reproduce PyTorch's or NumPy's). */
#ifndef NN_RNG_H
#define NN_RNG_H

#include <stddef.h>
#include <stdint.h>

typedef struct nn_rng {
    uint64_t s[4]; /* xoshiro256** state; never all zero */
} nn_rng;

void nn_rng_seed(nn_rng *r, uint64_t seed);
uint64_t nn_rng_u64(nn_rng *r);
/* Uniform in [0, 1) with 53 random bits. */
double nn_rng_uniform(nn_rng *r);
/* Uniform in [lo, hi). */
double nn_rng_range(nn_rng *r, double lo, double hi);
/* Standard normal (Box-Muller; one draw per call, two uniforms consumed). */
double nn_rng_normal(nn_rng *r);
/* Uniform integer in [0, n) without modulo bias; n > 0. */
uint64_t nn_rng_below(nn_rng *r, uint64_t n);
/* Fills x[n] with uniform values in [lo, hi] (hi only through float rounding). */
void nn_rng_fill_uniform(nn_rng *r, float *x, size_t n, float lo, float hi);
/* Fisher-Yates shuffles in place. */
void nn_rng_shuffle_int(nn_rng *r, int *a, size_t n);
void nn_rng_shuffle_size(nn_rng *r, size_t *a, size_t n);

#endif
