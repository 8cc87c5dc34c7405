/* pg_fk: forward kinematics over a parsed BVH skeleton.
 *
 * SPEC §2: each joint's local rotation R_j comes from its Euler channels in
 * the order the file lists them, intrinsic (ZXY means Rz·Rx·Ry); globally
 * G_j = G_parent·R_j and p_j = p_parent + G_parent·t_j, where t_j is the
 * joint's position channels when it has them, else its OFFSET (per axis: a
 * joint with only some position channels takes the others from OFFSET).
 * A root's position is its position channels, its OFFSET ignored as the
 * reference does; a root without position channels stands at its OFFSET
 * (the reference would put it at the origin, but for such files the OFFSET
 * is the only placement the file states). A joint without rotation
 * channels has the identity rotation. */
#ifndef PG_FK_H
#define PG_FK_H

#include <stddef.h>
#include "motion/pg_bvh.h"
#include "util/pg_err.h"
#include "motion/pg_rot.h"

/* Checks that every joint's rotation order is usable (distinct axes) and
 * parents precede children; messages name the joint. */
int pg_fk_check(const pg_bvh *b, pg_err *err);

/* Local rotation of joint j at frame f in the given convention (the
 * extrinsic one is what the reference's 6D features use). */
void pg_fk_local_rotation(const pg_bvh *b, size_t j, size_t f, pg_rot_conv conv, double R[9]);

/* Global positions of the n joints idx[0..n-1] over all frames:
 * out[(f * n + i) * 3 + axis]. Only the selected joints and their
 * ancestors are evaluated. */
int pg_fk_positions(const pg_bvh *b, const size_t *idx, size_t n, double *out, pg_err *err);

/* A frame-by-frame evaluator for several products at once: it computes the
 * sines and cosines of each needed joint's channels once per frame and
 * derives from them both conventions of its local rotation and, for the
 * joints FK needs, global rotations and positions. */
typedef struct pg_fk_plan {
    const pg_bvh *b;
    pg_rot_order *orders;   /* per joint */
    unsigned char *need_fk; /* per joint: global transform needed */
    unsigned char *need_local; /* per joint: local rotations (both conventions) needed */
    double *G, *P;          /* per joint: global rotation (9) and position (3) */
    double *Rint, *Rext;    /* per joint: local rotation, intrinsic / extrinsic (9) */
} pg_fk_plan;

/* fk_idx: joints whose global position is wanted (their ancestors are
 * evaluated too); local_idx: joints whose local rotations are wanted. */
int pg_fk_plan_init(pg_fk_plan *p, const pg_bvh *b, const size_t *fk_idx, size_t nfk,
                    const size_t *local_idx, size_t nlocal, pg_err *err);
/* Evaluates frame f: fills P/G of need_fk joints and Rint/Rext of
 * need_local joints. */
void pg_fk_plan_frame(pg_fk_plan *p, size_t f);
void pg_fk_plan_free(pg_fk_plan *p);

/* Global rotations and positions of every joint at one frame:
 * G[9 * j ...], P[3 * j ...] (for evaluation and debugging). */
int pg_fk_frame(const pg_bvh *b, size_t f, double *G, double *P, pg_err *err);

#endif
