/* pg_fk: see pg_fk.h. */
#include "motion/pg_fk.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

/* The joint's rotation order; n = 0 when it has no rotation channels or an
 * unusable order (pg_fk_check reports those). */
static pg_rot_order joint_order(const pg_joint *jt)
{
    pg_rot_order o;
    if (!jt->rot_order[0] || pg_rot_order_parse(&o, jt->rot_order, NULL) != 0)
        memset(&o, 0, sizeof o);
    return o;
}

static void local_rot(const pg_joint *jt, const pg_rot_order *o, const double *frame,
                      pg_rot_conv conv, double R[9])
{
    double E[9], T[9];
    pg_rot_mat3_identity(R);
    for (int i = 0; i < o->n; i++) {
        double ang = frame[jt->chan_offset + (size_t)jt->rot_col[i]] * DEG;
        pg_rot_axis_sc(o->axes[i], sin(ang), cos(ang), E);
        if (conv == PG_ROT_INTRINSIC)
            pg_rot_mat3_mul(R, E, T);
        else
            pg_rot_mat3_mul(E, R, T);
        memcpy(R, T, sizeof T);
    }
}

static void local_trans(const pg_joint *jt, const double *frame, double t[3])
{
    for (int a = 0; a < 3; a++)
        t[a] = jt->pos_col[a] >= 0 ? frame[jt->chan_offset + (size_t)jt->pos_col[a]] : jt->offset[a];
}

int pg_fk_check(const pg_bvh *b, pg_err *err)
{
    for (size_t j = 0; j < b->njoints; j++) {
        const pg_joint *jt = &b->joints[j];
        if (jt->parent >= 0 && (size_t)jt->parent >= j)
            return pg_err_fail(err, "joint '%s': its parent does not precede it in the hierarchy",
                           jt->name);
        if (jt->rot_order[0]) {
            pg_rot_order o;
            if (pg_rot_order_parse(&o, jt->rot_order, err) != 0)
                return pg_err_prefix(err, "joint '%s'", jt->name);
        }
        for (int k = 0; k < 3; k++)
            if (jt->pos_col[k] >= jt->nchannels)
                return pg_err_fail(err, "joint '%s': position channel index out of range", jt->name);
        for (int k = 0; k < (int)strlen(jt->rot_order); k++)
            if (jt->rot_col[k] < 0 || jt->rot_col[k] >= jt->nchannels)
                return pg_err_fail(err, "joint '%s': rotation channel index out of range", jt->name);
        if (jt->chan_offset + (size_t)jt->nchannels > b->nchannels)
            return pg_err_fail(err, "joint '%s': channels run past the frame width", jt->name);
    }
    return 0;
}

void pg_fk_local_rotation(const pg_bvh *b, size_t j, size_t f, pg_rot_conv conv, double R[9])
{
    const pg_joint *jt = &b->joints[j];
    pg_rot_order o = joint_order(jt);
    local_rot(jt, &o, b->motion + f * b->nchannels, conv, R);
}

/* Local rotations of one joint from its channels: the intrinsic product
 * E0·E1·E2 and, when ext is non-NULL, the extrinsic E2·E1·E0, sharing the
 * trigonometry. */
static void local_both(const pg_joint *jt, const pg_rot_order *o, const double *frame,
                       double Rint[9], double *Rext)
{
    double E[3][9], T[9];
    for (int i = 0; i < o->n; i++) {
        double ang = frame[jt->chan_offset + (size_t)jt->rot_col[i]] * DEG;
        pg_rot_axis_sc(o->axes[i], sin(ang), cos(ang), E[i]);
    }
    switch (o->n) {
    case 0:
        pg_rot_mat3_identity(Rint);
        if (Rext)
            pg_rot_mat3_identity(Rext);
        break;
    case 1:
        memcpy(Rint, E[0], sizeof T);
        if (Rext)
            memcpy(Rext, E[0], sizeof T);
        break;
    case 2:
        pg_rot_mat3_mul(E[0], E[1], Rint);
        if (Rext)
            pg_rot_mat3_mul(E[1], E[0], Rext);
        break;
    default:
        pg_rot_mat3_mul(E[0], E[1], T);
        pg_rot_mat3_mul(T, E[2], Rint);
        if (Rext) {
            pg_rot_mat3_mul(E[2], E[1], T);
            pg_rot_mat3_mul(T, E[0], Rext);
        }
        break;
    }
}

void pg_fk_plan_free(pg_fk_plan *p)
{
    if (!p)
        return;
    free(p->orders);
    free(p->need_fk);
    free(p->need_local);
    free(p->G);
    free(p->P);
    free(p->Rint);
    free(p->Rext);
    memset(p, 0, sizeof *p);
}

int pg_fk_plan_init(pg_fk_plan *p, const pg_bvh *b, const size_t *fk_idx, size_t nfk,
                    const size_t *local_idx, size_t nlocal, pg_err *err)
{
    memset(p, 0, sizeof *p);
    p->b = b;
    for (size_t i = 0; i < nfk; i++)
        if (fk_idx[i] >= b->njoints)
            return pg_err_fail(err, "joint index %zu out of range (%zu joints)", fk_idx[i], b->njoints);
    for (size_t i = 0; i < nlocal; i++)
        if (local_idx[i] >= b->njoints)
            return pg_err_fail(err, "joint index %zu out of range (%zu joints)", local_idx[i],
                           b->njoints);
    if (pg_fk_check(b, err) != 0)
        return -1;
    size_t nj = b->njoints ? b->njoints : 1;
    p->orders = calloc(nj, sizeof *p->orders);
    p->need_fk = calloc(nj, 1);
    p->need_local = calloc(nj, 1);
    p->G = malloc(nj * 9 * sizeof *p->G);
    p->P = malloc(nj * 3 * sizeof *p->P);
    p->Rint = malloc(nj * 9 * sizeof *p->Rint);
    p->Rext = malloc(nj * 9 * sizeof *p->Rext);
    if (!p->orders || !p->need_fk || !p->need_local || !p->G || !p->P || !p->Rint || !p->Rext) {
        pg_fk_plan_free(p);
        return pg_err_fail(err, "out of memory for forward kinematics of %zu joints", b->njoints);
    }
    for (size_t j = 0; j < b->njoints; j++)
        p->orders[j] = joint_order(&b->joints[j]);
    for (size_t i = 0; i < nfk; i++)
        for (long j = (long)fk_idx[i]; j >= 0 && !p->need_fk[j]; j = b->joints[j].parent)
            p->need_fk[j] = 1;
    for (size_t i = 0; i < nlocal; i++)
        p->need_local[local_idx[i]] = 1;
    return 0;
}

void pg_fk_plan_frame(pg_fk_plan *p, size_t f)
{
    const pg_bvh *b = p->b;
    const double *frame = b->motion + f * b->nchannels;
    for (size_t j = 0; j < b->njoints; j++) {
        int fk = p->need_fk[j], loc = p->need_local[j];
        if (!fk && !loc)
            continue;
        const pg_joint *jt = &b->joints[j];
        double *R = p->Rint + 9 * j;
        local_both(jt, &p->orders[j], frame, R, loc ? p->Rext + 9 * j : NULL);
        if (!fk)
            continue;
        double t[3];
        local_trans(jt, frame, t);
        double *g = p->G + 9 * j, *pj = p->P + 3 * j;
        if (jt->parent < 0) {
            memcpy(g, R, 9 * sizeof *g);
            memcpy(pj, t, sizeof t);
        } else {
            const double *gp = p->G + 9 * (size_t)jt->parent, *pp = p->P + 3 * (size_t)jt->parent;
            double q[3];
            pg_rot_mat3_mul(gp, R, g);
            pg_rot_mat3_apply(gp, t, q);
            pj[0] = pp[0] + q[0];
            pj[1] = pp[1] + q[1];
            pj[2] = pp[2] + q[2];
        }
    }
}

int pg_fk_positions(const pg_bvh *b, const size_t *idx, size_t n, double *out, pg_err *err)
{
    pg_fk_plan p;
    if (pg_fk_plan_init(&p, b, idx, n, NULL, 0, err) != 0)
        return -1;
    for (size_t f = 0; f < b->nframes; f++) {
        pg_fk_plan_frame(&p, f);
        double *o = out + f * n * 3;
        for (size_t i = 0; i < n; i++)
            memcpy(o + 3 * i, p.P + 3 * idx[i], 3 * sizeof *o);
    }
    pg_fk_plan_free(&p);
    return 0;
}

int pg_fk_frame(const pg_bvh *b, size_t f, double *G, double *P, pg_err *err)
{
    if (f >= b->nframes)
        return pg_err_fail(err, "frame %zu out of range (%zu frames)", f, b->nframes);
    pg_fk_plan p;
    if (pg_fk_plan_init(&p, b, NULL, 0, NULL, 0, err) != 0)
        return -1;
    memset(p.need_fk, 1, b->njoints);
    pg_fk_plan_frame(&p, f);
    memcpy(G, p.G, b->njoints * 9 * sizeof *G);
    memcpy(P, p.P, b->njoints * 3 * sizeof *P);
    pg_fk_plan_free(&p);
    return 0;
}
