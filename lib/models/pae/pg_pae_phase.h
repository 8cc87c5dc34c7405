/* pg_pae_phase: the phase features of one clip from a trained periodic
 * autoencoder (SPEC §7 "Phase features", the reference's extract_phases.py).
 *
 * Every frame's window (61 frames centred on it, clamped at the edges) runs
 * through the encoder; the phase channel i of that window gives, for the
 * frame, amplitude A_i, frequency F_i, offset B_i and phase S_i. Features:
 *   phase      T x 2P   P_2i = A_i sin(2π S_i), P_2i+1 = A_i cos(2π S_i)
 *                       (labels p<i>.sin, p<i>.cos)
 *   phase_vel  T x 2P   backward difference of phase (v[0] = 0), smoothed by
 *                       the Butterworth filter like joint velocities
 *   phase_params T x 4P A, F (Hz), B, S (periods) per channel
 *                       (labels p<i>.amp, p<i>.freq, p<i>.offset, p<i>.phase)
 * The whole decoder also runs (the forward is the training one); its cost
 * is small next to the encoder's. */
#ifndef PG_PAE_PHASE_H
#define PG_PAE_PHASE_H

#include "models/pae/pg_pae.h"
#include "motion/pg_butter.h"
#include "util/pg_mat.h"

typedef struct pg_pae_phases {
    pg_mat phase, phase_vel, params;
    pg_mat_labels phase_labels, vel_labels, params_labels;
} pg_pae_phases;

/* vel: the clip's velocities (rows = frames >= 1, cols = the model's input
 * channels). filter smooths phase_vel. Uses batches of m->batch_max. */
int pg_pae_phase_clip(pg_pae *m, const pg_mat *vel, const pg_butter *filter, pg_pae_phases *out,
                       pg_err *err);
void pg_pae_phases_free(pg_pae_phases *p);

/* The smoothing filter of phase_vel for a clip at fps (0: unknown, taken as
 * 30), snapped to whole frames per second as the motion stage does; clip
 * names the clip in an error. */
int pg_pae_phase_filter(double fps, const char *clip, double cutoff, pg_butter *bw, pg_err *err);

#endif
