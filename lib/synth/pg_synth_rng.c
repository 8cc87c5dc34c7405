/* pg_synth_rng: see pg_synth_rng.h. */
#include "synth/pg_synth_rng.h"

#include <math.h>

uint64_t pg_synth_rng_mix64(uint64_t x)
{
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}

void pg_synth_rng_seed(pg_synth_rng *r, uint64_t seed)
{
    r->state = seed;
}

void pg_synth_rng_derive(pg_synth_rng *r, uint64_t seed, uint64_t a, uint64_t b)
{
    uint64_t h = pg_synth_rng_mix64(seed ^ 0x5eedf00dcafe1234ULL);
    h = pg_synth_rng_mix64(h ^ (a * 0x9e3779b97f4a7c15ULL));
    h = pg_synth_rng_mix64(h ^ (b * 0xc2b2ae3d27d4eb4fULL));
    r->state = h;
}

uint64_t pg_synth_rng_u64(pg_synth_rng *r)
{
    r->state += 0x9e3779b97f4a7c15ULL;
    return pg_synth_rng_mix64(r->state);
}

double pg_synth_rng_unit(pg_synth_rng *r)
{
    return (double)(pg_synth_rng_u64(r) >> 11) * (1.0 / 9007199254740992.0);
}

double pg_synth_rng_range(pg_synth_rng *r, double lo, double hi)
{
    return lo + (hi - lo) * pg_synth_rng_unit(r);
}

uint32_t pg_synth_rng_below(pg_synth_rng *r, uint32_t n)
{
    return (uint32_t)(((pg_synth_rng_u64(r) >> 32) * (uint64_t)n) >> 32);
}

int pg_synth_rng_chance(pg_synth_rng *r, double p)
{
    return pg_synth_rng_unit(r) < p;
}

double pg_synth_rng_normal(pg_synth_rng *r)
{
    double u1 = pg_synth_rng_unit(r), u2 = pg_synth_rng_unit(r);
    if (u1 < 1e-300)
        u1 = 1e-300;
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}
