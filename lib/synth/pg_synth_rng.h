/* pg_synth_rng: the deterministic random stream of the synthetic dataset
 * generator (splitmix64).
 *
 * Everything the generator makes is a pure function of its seed, so a
 * dataset is reproducible byte for byte on any machine: the stream is a
 * plain struct passed by pointer (no hidden state), integer arithmetic
 * only until the final conversion to double. Independent sub-streams (per
 * session, per role, per purpose) are derived with pg_synth_rng_derive so
 * that, e.g., adding training sessions leaves the validation ones alone. */
#ifndef PG_SYNTH_RNG_H
#define PG_SYNTH_RNG_H

#include <stdint.h>

typedef struct pg_synth_rng {
    uint64_t state;
} pg_synth_rng;

void pg_synth_rng_seed(pg_synth_rng *r, uint64_t seed);
/* A stream for (seed, a, b): sub-streams of one seed are unrelated. */
void pg_synth_rng_derive(pg_synth_rng *r, uint64_t seed, uint64_t a, uint64_t b);
uint64_t pg_synth_rng_u64(pg_synth_rng *r);
/* Uniform in [0, 1) with 53 random bits. */
double pg_synth_rng_unit(pg_synth_rng *r);
/* Uniform in [lo, hi). */
double pg_synth_rng_range(pg_synth_rng *r, double lo, double hi);
/* Uniform integer in [0, n) (n >= 1), without modulo bias worth noting
 * (multiply-shift on 64 bits). */
uint32_t pg_synth_rng_below(pg_synth_rng *r, uint32_t n);
/* 1 with probability p. */
int pg_synth_rng_chance(pg_synth_rng *r, double p);
/* Standard normal (Box-Muller, one value per call). */
double pg_synth_rng_normal(pg_synth_rng *r);

/* The splitmix64 finaliser: a 64-bit mixing function (also used to derive
 * per-word values from a word's hash). */
uint64_t pg_synth_rng_mix64(uint64_t x);

#endif
