/* pg_fk: see pg_fk.h. */
#include "pg_fk.h"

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
    pg_mat3_identity(R);
    for (int i = 0; i < o->n; i++) {
        double ang = frame[jt->chan_offset + (size_t)jt->rot_col[i]] * DEG;
        pg_rot_axis_sc(o->axes[i], sin(ang), cos(ang), E);
        if (conv == PG_ROT_INTRINSIC)
            pg_mat3_mul(R, E, T);
        else
            pg_mat3_mul(E, R, T);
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
            return pg_fail(err, "joint '%s': its parent does not precede it in the hierarchy",
                           jt->name);
        if (jt->rot_order[0]) {
            pg_rot_order o;
            if (pg_rot_order_parse(&o, jt->rot_order, err) != 0)
                return pg_err_prefix(err, "joint '%s'", jt->name);
        }
        for (int k = 0; k < 3; k++)
            if (jt->pos_col[k] >= jt->nchannels)
                return pg_fail(err, "joint '%s': position channel index out of range", jt->name);
        for (int k = 0; k < (int)strlen(jt->rot_order); k++)
            if (jt->rot_col[k] < 0 || jt->rot_col[k] >= jt->nchannels)
                return pg_fail(err, "joint '%s': rotation channel index out of range", jt->name);
        if (jt->chan_offset + (size_t)jt->nchannels > b->nchannels)
            return pg_fail(err, "joint '%s': channels run past the frame width", jt->name);
    }
    return 0;
}

void pg_fk_local_rotation(const pg_bvh *b, size_t j, size_t f, pg_rot_conv conv, double R[9])
{
    const pg_joint *jt = &b->joints[j];
    pg_rot_order o = joint_order(jt);
    local_rot(jt, &o, b->motion + f * b->nchannels, conv, R);
}

/* One frame of FK over the joints with need[j] set (parents are marked too). */
static void fk_frame(const pg_bvh *b, const pg_rot_order *orders, const unsigned char *need,
                     const double *frame, double *G, double *P)
{
    for (size_t j = 0; j < b->njoints; j++) {
        if (need && !need[j])
            continue;
        const pg_joint *jt = &b->joints[j];
        double R[9], t[3];
        local_rot(jt, &orders[j], frame, PG_ROT_INTRINSIC, R);
        local_trans(jt, frame, t);
        double *g = G + 9 * j, *p = P + 3 * j;
        if (jt->parent < 0) {
            memcpy(g, R, sizeof R);
            memcpy(p, t, sizeof t);
        } else {
            const double *gp = G + 9 * (size_t)jt->parent, *pp = P + 3 * (size_t)jt->parent;
            double q[3];
            pg_mat3_mul(gp, R, g);
            pg_mat3_apply(gp, t, q);
            p[0] = pp[0] + q[0];
            p[1] = pp[1] + q[1];
            p[2] = pp[2] + q[2];
        }
    }
}

static int prepare(const pg_bvh *b, pg_rot_order **orders, double **G, double **P, pg_err *err)
{
    *orders = NULL;
    *G = *P = NULL;
    if (pg_fk_check(b, err) != 0)
        return -1;
    size_t nj = b->njoints ? b->njoints : 1;
    *orders = calloc(nj, sizeof **orders);
    *G = malloc(nj * 9 * sizeof **G);
    *P = malloc(nj * 3 * sizeof **P);
    if (!*orders || !*G || !*P) {
        free(*orders);
        free(*G);
        free(*P);
        *orders = NULL;
        *G = *P = NULL;
        return pg_fail(err, "out of memory for forward kinematics of %zu joints", b->njoints);
    }
    for (size_t j = 0; j < b->njoints; j++)
        (*orders)[j] = joint_order(&b->joints[j]);
    return 0;
}

int pg_fk_positions(const pg_bvh *b, const size_t *idx, size_t n, double *out, pg_err *err)
{
    pg_rot_order *orders;
    double *G, *P;
    for (size_t i = 0; i < n; i++)
        if (idx[i] >= b->njoints)
            return pg_fail(err, "joint index %zu out of range (%zu joints)", idx[i], b->njoints);
    if (prepare(b, &orders, &G, &P, err) != 0)
        return -1;
    unsigned char *need = calloc(b->njoints ? b->njoints : 1, 1);
    if (!need) {
        free(orders); free(G); free(P);
        return pg_fail(err, "out of memory");
    }
    for (size_t i = 0; i < n; i++)
        for (long j = (long)idx[i]; j >= 0 && !need[j]; j = b->joints[j].parent)
            need[j] = 1;
    for (size_t f = 0; f < b->nframes; f++) {
        fk_frame(b, orders, need, b->motion + f * b->nchannels, G, P);
        double *o = out + f * n * 3;
        for (size_t i = 0; i < n; i++)
            memcpy(o + 3 * i, P + 3 * idx[i], 3 * sizeof *o);
    }
    free(need);
    free(orders);
    free(G);
    free(P);
    return 0;
}

int pg_fk_frame(const pg_bvh *b, size_t f, double *G, double *P, pg_err *err)
{
    if (f >= b->nframes)
        return pg_fail(err, "frame %zu out of range (%zu frames)", f, b->nframes);
    pg_rot_order *orders;
    double *g, *p;
    if (prepare(b, &orders, &g, &p, err) != 0)
        return -1;
    fk_frame(b, orders, NULL, b->motion + f * b->nchannels, G, P);
    free(orders);
    free(g);
    free(p);
    return 0;
}
