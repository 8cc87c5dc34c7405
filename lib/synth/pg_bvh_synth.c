/* pg_bvh_synth: see pg_bvh_synth.h. */
#include "synth/pg_bvh_synth.h"
#include "util/pg_numparse.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* splitmix64: small, good enough, state owned by the caller. */
static uint64_t rng_next(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* Uniform in [lo, hi). */
static double rng_uniform(uint64_t *s, double lo, double hi)
{
    return lo + (hi - lo) * ((double)(rng_next(s) >> 11) * (1.0 / 9007199254740992.0));
}

/* The value a 6-significant-digit %g print of v parses back to. */
static double round6(double v)
{
    char buf[PG_NUMFMT_MAX + 1];
    size_t n = pg_numparse_fmt(buf, v, 6);
    double r = v;
    pg_numparse(buf, buf + n, &r);
    return r;
}

int pg_bvh_synth_genea(pg_bvh *out, const pg_bvh *skeleton, size_t frames, unsigned seed,
                       pg_err *err)
{
    if (pg_bvh_copy_skeleton(out, skeleton, frames, err) != 0)
        return -1;
    if (!(out->frame_time > 0))
        out->frame_time = round6(1.0 / 30.0);
    const double dt = out->frame_time;
    const double two_pi = 6.283185307179586;
    uint64_t rs = 0x5eed0000ULL ^ ((uint64_t)seed * 0x2545f4914f6cdd1dULL);
    for (size_t ji = 0; ji < out->njoints; ji++) {
        const pg_joint *j = &out->joints[ji];
        for (int c = 0; c < j->nchannels; c++) {
            size_t col = j->chan_offset + (size_t)c;
            int kind = j->channels[c];
            double rest;
            if (kind <= PG_ZPOS)
                rest = skeleton->nframes && skeleton->motion ? skeleton->motion[col]
                                                             : j->offset[kind];
            else
                rest = 0;
            /* Per-channel parameters: up to three sinusoids. */
            double amp[3] = {0, 0, 0}, freq[3] = {0, 0, 0}, phase[3] = {0, 0, 0};
            double bias = rest;
            int moving = 0;
            if (kind >= PG_XROT) {
                double scale = pow(10.0, rng_uniform(&rs, -2.0, 1.5)); /* 0.01..30 degrees */
                bias = rng_uniform(&rs, -1, 1) * scale * 1.5;
                for (int k = 0; k < 3; k++) {
                    /* Faster components are smaller (max ~7 degrees a frame). */
                    amp[k] = scale * rng_uniform(&rs, 0.2, 1.0) / (double)((k + 1) * (k + 1));
                    freq[k] = rng_uniform(&rs, 0.05, 0.6) * (double)(k + 1);
                    phase[k] = rng_uniform(&rs, 0, two_pi);
                }
                moving = 1;
            } else if (j->parent < 0 && kind != PG_YPOS) {
                /* The root wanders over the floor. */
                amp[0] = rng_uniform(&rs, 10, 40);
                freq[0] = rng_uniform(&rs, 0.02, 0.08);
                phase[0] = rng_uniform(&rs, 0, two_pi);
                moving = 1;
            } else if (rest == 0 && rng_uniform(&rs, 0, 1) < 0.25) {
                /* Export noise: a constant like 4.44089e-16. */
                bias = rng_uniform(&rs, -9, 9) * pow(10.0, -(double)(15 + (int)(rng_next(&rs) % 2)));
            }
            double *m = out->motion + col;
            for (size_t f = 0; f < frames; f++) {
                double v = bias;
                if (moving) {
                    double t = (double)f * dt;
                    for (int k = 0; k < 3; k++)
                        v += amp[k] * sin(two_pi * freq[k] * t + phase[k]);
                }
                m[f * out->nchannels] = round6(v);
            }
        }
    }
    return 0;
}
