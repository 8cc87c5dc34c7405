/* pg_motion: the motion features of one clip (SPEC §2), from a parsed BVH.
 *
 *   positions   T x 3n  FK joint positions (cm), labels "<joint>.x|y|z"
 *   velocities  T x 3n  Butterworth-smoothed frame-to-frame deltas of those
 *                       (cm per frame), labels "<joint>.vx|vy|vz"
 *   rot6d       T x 6n  first two columns of each joint's local rotation,
 *                       joint-major "<joint>.a1x a1y a1z a2x a2y a2z"; the
 *                       reference builds the matrix in the extrinsic
 *                       convention (the default); the intrinsic one (the
 *                       joint's true local rotation) is the feature
 *                       "rot6d_intrinsic"
 *   vq_rotvec   T x 3n  rotation vectors (radians) of each joint's local
 *                       rotation, extrinsic as the reference, labels
 *                       "<joint>.rx|ry|rz" ("vq_rotvec_intrinsic" otherwise)
 *
 * Which joints each uses is data (pg_jointset): the defaults are the
 * reference's J26 (positions), J25 in reverse file pre-order as the
 * reference orders its 6D table (rotations) and the 18 upper-body joints
 * of its VQ-VAE input. Outputs follow the order of the lists. Computation
 * is in double; the matrices are float32. */
#ifndef PG_MOTION_H
#define PG_MOTION_H

#include <stddef.h>
#include "motion/pg_butter.h"
#include "motion/pg_bvh.h"
#include "util/pg_err.h"
#include "util/pg_mat.h"
#include "motion/pg_rot.h"

/* ---- joint sets ---- */

typedef struct pg_jointset {
    size_t n;
    char **names; /* owned */
} pg_jointset;

/* Built-in sets by name: "J26", "J25" (J26 without body_world, in the
 * order the reference's 6D table uses), "VQ18". */
int pg_motion_jointset_builtin(pg_jointset *s, const char *which, pg_err *err);
int pg_motion_jointset_from_names(pg_jointset *s, const char *const *names, size_t n, pg_err *err);
/* A copy of every non-End-Site joint of the skeleton in file pre-order
 * (the meaning of "*" in a joints file). */
int pg_motion_jointset_all(pg_jointset *s, const pg_bvh *b, pg_err *err);
void pg_motion_jointset_free(pg_jointset *s);

/* Resolves names to joint indices (idx holds s->n entries). A name the
 * skeleton lacks fails with "<file>: joint 'X' of the <what> joint set is not
 * in the skeleton"; file names the BVH in the message. */
int pg_motion_jointset_resolve(const pg_jointset *s, const pg_bvh *b, const char *file,
                        const char *what, size_t *idx, pg_err *err);

/* A joints file names the three sets in sections:
 *     # comment
 *     [positions]
 *     Hips Spine Head ...        (whitespace-separated, any number of lines)
 *     [rotations]
 *     *                          (every joint with channels, see above)
 *     [vq]
 *     ...
 * A missing section keeps the default for that set. Names are any
 * non-blank text (':' allowed, as in "mixamorig:Hips"). */
typedef struct pg_jointsets {
    pg_jointset positions, rotations, vq;
    int positions_all, rotations_all, vq_all; /* 1: "*" (resolved per skeleton) */
} pg_jointsets;

/* The defaults (J26, J25, VQ18). */
int pg_motion_jointsets_default(pg_jointsets *js, pg_err *err);
int pg_motion_jointsets_parse(pg_jointsets *js, const char *text, size_t len, const char *name,
                       pg_err *err);
int pg_motion_jointsets_read(pg_jointsets *js, const char *path, pg_err *err);
void pg_motion_jointsets_free(pg_jointsets *js);

/* ---- features ---- */

typedef struct pg_motion_opts {
    const pg_jointsets *joints; /* NULL: the defaults */
    pg_rot_conv rot6d_conv;     /* PG_ROT_EXTRINSIC (reference) or INTRINSIC */
    pg_rot_conv vq_conv;        /* PG_ROT_EXTRINSIC (reference) or INTRINSIC */
    double smooth_fc;           /* Hz; 0: PG_BUTTER_FC */
    double smooth_dt;           /* s; 0: from the clip's frame time (below) */
} pg_motion_opts;

void pg_motion_opts_default(pg_motion_opts *o);

/* The smoothing step for a clip: 1/round(fps) when the frame rate is within
 * 0.01 fps of an integer (GENEA writes 0.0333333 for 1/30, the reference
 * uses exactly 1/30), else the frame time itself. */
int pg_motion_smooth_dt(double frame_time, double *dt, pg_err *err);

typedef struct pg_feature {
    char name[64];
    pg_mat m;
    pg_mat_labels labels;
} pg_feature;

void pg_motion_feature_free(pg_feature *f);

enum { PG_MOTION_POSITIONS, PG_MOTION_VELOCITIES, PG_MOTION_ROT6D, PG_MOTION_VQ_ROTVEC,
       PG_MOTION_NFEATURES };

typedef struct pg_motion {
    pg_feature f[PG_MOTION_NFEATURES];
    double smooth_dt; /* the step actually used */
} pg_motion;

/* Computes every feature of a clip. `file` names the BVH in messages. */
int pg_motion_compute(pg_motion *out, const pg_bvh *b, const char *file,
                      const pg_motion_opts *opts, pg_err *err);
void pg_motion_free(pg_motion *m);

/* The individual pieces (idx from pg_motion_jointset_resolve). Matrices and
 * labels are initialised by the callee. */
int pg_motion_positions(const pg_bvh *b, const size_t *idx, size_t n, double **pos, pg_err *err);
int pg_motion_velocities_from(const double *pos, size_t rows, size_t cols, double dt, double fc,
                              double *vel, pg_err *err);
int pg_motion_rot6d(const pg_bvh *b, const size_t *idx, size_t n, pg_rot_conv conv,
                    pg_feature *out, pg_err *err);
int pg_motion_rotvec(const pg_bvh *b, const size_t *idx, size_t n, pg_rot_conv conv,
                     pg_feature *out, pg_err *err);

/* The reference's "ortho6d_fixed_rootvel": rot6d followed by the root's
 * smoothed velocity (the three velocity columns of joint `root`). */
int pg_motion_rootvel(const pg_feature *rot6d, const pg_feature *velocities, const char *root,
                      pg_feature *out, pg_err *err);

/* ---- inverse (generation) ---- */

/* Writes the rotation channels of joint j at frame f from a 6D value:
 * Gram-Schmidt to a rotation, then Euler angles (degrees) in the joint's
 * own channel order and the given convention. Fails for a joint without 3
 * distinct rotation channels. */
int pg_motion_set_rot6d(pg_bvh *b, size_t j, size_t f, const double six[6], pg_rot_conv conv,
                        pg_err *err);

/* Applies a whole rot6d matrix (labels "<joint>.a1x" ... as produced above)
 * to b, whose nframes must equal m->rows. Every joint named in the labels
 * must exist in b. */
int pg_motion_apply_rot6d(pg_bvh *b, const pg_mat *m, const pg_mat_labels *labels, pg_rot_conv conv,
                          pg_err *err);

#endif
