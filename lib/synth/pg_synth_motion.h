/* pg_synth_motion: body motion of one role of a synthetic session, on the
 * real GENEA 2023 skeleton (pg_genea_skeleton), driven by the timeline.
 *
 * The motion depends on the speech so that models can learn it (the rules
 * and their constants are in docs/builtin-dataset.md, and tests check
 * them): the speaker's arms rise into gesture space during its phrases and
 * make a stroke on every stressed syllable (the stroke's fastest movement
 * at the syllable's loudness peak, its apex 0.1 s later, its amplitude
 * proportional to the syllable's loudness); the
 * head nods at the end of each own phrase; a listener nods 0.4 s after the
 * other's phrase ends; the jaw opens with every syllable; the spine
 * breathes and sways and the body drifts slowly. Every curve is a sum of
 * C2 bumps, C2 smooth steps and sinusoids, so trajectories are C2.
 * Position channels keep the skeleton's rest values (bones keep their
 * length) except the root's X/Z translation; rotations are in degrees,
 * rounded to 6 significant digits like the real %g files. The
 * interlocutor stands 160 cm in front of the main agent, facing it. */
#ifndef PG_SYNTH_MOTION_H
#define PG_SYNTH_MOTION_H

#include "motion/pg_bvh.h"
#include "util/pg_err.h"
#include "synth/pg_synth_timeline.h"

/* The GENEA skeleton (83 joints, 6 channels each) with its one rest frame,
 * parsed from the built-in text. */
int pg_synth_motion_skeleton(pg_bvh *b, pg_err *err);

/* Fills out (a new pg_bvh, free with pg_bvh_free) with tl->frames frames of
 * role's motion. skeleton is what pg_synth_motion_skeleton returns. */
int pg_synth_motion_make(pg_bvh *out, const pg_bvh *skeleton, const pg_synth_timeline *tl,
                         int role, pg_err *err);

/* The smooth bump (1 - u^2)^3 for |u| < 1, else 0: peak 1 at u = 0, C2. */
double pg_synth_motion_bump(double u);
/* A stroke's shape over time t (s) from the stressed syllable's peak: a
 * C2 rise from 0 at t = -0.1 to 1 at t = +0.1 (fastest at t = 0), then a
 * C2 return to 0 at t = +0.6. */
double pg_synth_motion_stroke(double t);
/* The C2 smooth step 6u^5 - 15u^4 + 10u^3 on [0, 1], 0 below, 1 above. */
double pg_synth_motion_smoothstep(double u);

#endif
