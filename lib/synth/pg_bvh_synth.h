/* pg_bvh_synth: synthetic BVH clips on a real skeleton, for benchmarks and
 * the built-in dataset.
 *
 * The motion is smooth and deterministic for a seed: every rotation channel
 * is a bias plus a sum of three sinusoids (0.05-1.8 Hz, amplitudes
 * from hundredths of a degree to tens of degrees), the root's X/Z position
 * wanders slowly, and every other position channel stays at the template's
 * rest value (bones keep their length, as in the GENEA data; some zero
 * components carry the 1e-16-sized constants real exports have). Values are
 * rounded to 6 significant digits, so the clip in memory equals what parsing
 * its %g text gives, and its text looks like the real data (~7.8 MB for 60 s
 * on the GENEA skeleton). */
#ifndef PG_BVH_SYNTH_H
#define PG_BVH_SYNTH_H

#include <stddef.h>
#include "motion/pg_bvh.h"

/* Fills out (a new pg_bvh; free with pg_bvh_free) with the hierarchy and
 * frame time of skeleton (1/30 s if it has none) and `frames` frames. Rest
 * values of position channels come from the skeleton's first frame when it
 * has one (genea2023_skeleton.bvh does), else from the OFFSETs. */
int pg_bvh_synth_genea(pg_bvh *out, const pg_bvh *skeleton, size_t frames, unsigned seed,
                       pg_err *err);

#endif
