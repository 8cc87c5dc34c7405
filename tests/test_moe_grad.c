/* test_moe_grad: the motion generator's layers and model checked three ways.
 *
 * 1. Every layer (batch norm in both uses, GRU, expert layer) and the whole
 *    generator have an independent naive implementation here, in double
 *    (plain loops, textbook derivatives, the GRU step by step per sample,
 *    the expert layer one expert at a time), whose backward is checked
 *    against central finite differences of its forward: relative error
 *    max|analytic − numeric| / max|numeric| < 1e-6 for every tensor.
 * 2. The library's float32 forward and backward (sgemm, time-major GRU with
 *    one input GEMM per layer, the single-GEMM expert layer, in-place
 *    activations) are compared with that double reference on the same
 *    values (tolerances per check below, ~10x above what float32 gives).
 * 3. Hand-computed batch-norm running statistics, inference-path
 *    consistency (batched encoder + per-step head = the full forward),
 *    init error messages, and a short training run.
 * Set NN_GRAD_VERBOSE=1 to print every measured error. */
#include "check.h"
#include "grad.h"
#include "nn/nn_act.h"
#include "nn/nn_batchnorm.h"
#include "nn/nn_expert.h"
#include "nn/nn_gru.h"
#include "models/moe/pg_moe.h"
#include "nn/nn_optim.h"
#include "nn/nn_rng.h"

#include <cblas.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FD_TOL 1e-6 /* double reference backward vs central differences */
#define FD_H 1e-5

static int verbose;
static double worst_fd; /* over the whole run, printed at the end */

/* Every finite-difference check here: step FD_H, tolerance FD_TOL. */
#define fd_check(what, run, ctx, ts, nt) \
    GRAD_FD_CHECK(&worst_fd, what, run, ctx, ts, nt, FD_H, FD_TOL)

/* ------------------------------------------------ naive double reference */

static double ref_sigmoid(double x) { return 1.0 / (1.0 + exp(-x)); }
static double ref_elu(double x) { return x > 0 ? x : exp(x) - 1.0; }
static double ref_delu(double x) { return x > 0 ? 1.0 : exp(x); }

/* Batch norm over [B][C][L] by its definition. Training: batch statistics
 * (biased variance); inference: rm/rv. */
static void ref_bn_stats(const double *x, int B, int C, int L, int c, double *mu, double *var)
{
    double s = 0.0, n = (double)B * L;
    for (int b = 0; b < B; b++)
        for (int l = 0; l < L; l++) s += x[((size_t)b * C + c) * L + l];
    *mu = s / n;
    double v = 0.0;
    for (int b = 0; b < B; b++)
        for (int l = 0; l < L; l++) {
            double d = x[((size_t)b * C + c) * L + l] - *mu;
            v += d * d;
        }
    *var = v / n;
}

static void ref_bn_fwd(double *y, const double *x, const double *w, const double *bias,
                       const double *rm, const double *rv, int B, int C, int L, int training)
{
    for (int c = 0; c < C; c++) {
        double mu, var;
        if (training) ref_bn_stats(x, B, C, L, c, &mu, &var);
        else mu = rm[c], var = rv[c];
        double sd = sqrt(var + 1e-5);
        for (int b = 0; b < B; b++)
            for (int l = 0; l < L; l++) {
                size_t i = ((size_t)b * C + c) * L + l;
                y[i] = (x[i] - mu) / sd * w[c] + bias[c];
            }
    }
}

/* The textbook chain rule through mean and variance. */
static void ref_bn_bwd(double *dx, double *dw, double *db, const double *dy, const double *x,
                       const double *w, const double *rm, const double *rv, int B, int C, int L,
                       int training)
{
    double n = (double)B * L;
    for (int c = 0; c < C; c++) {
        double mu = 0.0, var = 0.0;
        if (training) ref_bn_stats(x, B, C, L, c, &mu, &var);
        else mu = rm[c], var = rv[c];
        double sd = sqrt(var + 1e-5), dvar = 0.0, dmu = 0.0, sdx = 0.0;
        for (int b = 0; b < B; b++)
            for (int l = 0; l < L; l++) {
                size_t i = ((size_t)b * C + c) * L + l;
                double xh = (x[i] - mu) / sd, dxh = dy[i] * w[c];
                dw[c] += dy[i] * xh;
                db[c] += dy[i];
                dvar += dxh * (x[i] - mu) * -0.5 / (sd * sd * sd);
                dmu += -dxh / sd;
                sdx += -2.0 * (x[i] - mu);
            }
        if (!dx) continue;
        dmu += dvar * sdx / n;
        for (int b = 0; b < B; b++)
            for (int l = 0; l < L; l++) {
                size_t i = ((size_t)b * C + c) * L + l;
                if (training)
                    dx[i] += dy[i] * w[c] / sd + dvar * 2.0 * (x[i] - mu) / n + dmu / n;
                else
                    dx[i] += dy[i] * w[c] / sd;
            }
    }
}

/* The GRU step by step, one sample at a time, batch-first [B][T][·]. Its
 * parameter offsets are computed here independently of nn_gru. */
typedef struct rgru {
    int NI, H, L, D, T, B;
    double *y[4];                        /* [B][T][D·H] per layer */
    double *r[8], *z[8], *n[8], *hn[8];  /* [B][T][H] per layer·2 + dir */
} rgru;

static size_t rgru_off(const rgru *g, int layer, int dir, int which)
{
    size_t off = 0, H = (size_t)g->H;
    for (int l = 0; l < g->L; l++) {
        size_t NI = (size_t)(l == 0 ? g->NI : g->D * g->H);
        size_t sz[4] = {3 * H * NI, 3 * H * H, 3 * H, 3 * H};
        for (int d = 0; d < g->D; d++)
            for (int w = 0; w < 4; w++) {
                if (l == layer && d == dir && w == which) return off;
                off += sz[w];
            }
    }
    return off;
}

static size_t rgru_nparams(const rgru *g) { return rgru_off(g, g->L, 0, 0); }

static void rgru_alloc(rgru *g, int NI, int H, int L, int D, int T, int B)
{
    memset(g, 0, sizeof *g);
    g->NI = NI, g->H = H, g->L = L, g->D = D, g->T = T, g->B = B;
    size_t BT = (size_t)B * T;
    for (int l = 0; l < L; l++) {
        g->y[l] = grad_dalloc(BT * D * H);
        for (int d = 0; d < D; d++) {
            int k = l * 2 + d;
            g->r[k] = grad_dalloc(BT * H), g->z[k] = grad_dalloc(BT * H);
            g->n[k] = grad_dalloc(BT * H), g->hn[k] = grad_dalloc(BT * H);
        }
    }
}

static void rgru_free(rgru *g)
{
    for (int l = 0; l < 4; l++) free(g->y[l]);
    for (int k = 0; k < 8; k++) free(g->r[k]), free(g->z[k]), free(g->n[k]), free(g->hn[k]);
}

static void rgru_fwd(rgru *g, const double *x, const double *p)
{
    int H = g->H, T = g->T, DH = g->D * H;
    double h[64], hnew[64];
    for (int l = 0; l < g->L; l++) {
        const double *in = l == 0 ? x : g->y[l - 1];
        int NI = l == 0 ? g->NI : DH;
        for (int d = 0; d < g->D; d++) {
            const double *Wi = p + rgru_off(g, l, d, 0), *Wh = p + rgru_off(g, l, d, 1);
            const double *bi = p + rgru_off(g, l, d, 2), *bh = p + rgru_off(g, l, d, 3);
            int k = l * 2 + d;
            for (int b = 0; b < g->B; b++) {
                for (int j = 0; j < H; j++) h[j] = 0.0;
                for (int s = 0; s < T; s++) {
                    int t = d ? T - 1 - s : s;
                    const double *xt = in + ((size_t)b * T + t) * NI;
                    size_t at = ((size_t)b * T + t) * H;
                    for (int j = 0; j < H; j++) {
                        double gi[3], gh[3];
                        for (int q = 0; q < 3; q++) {
                            gi[q] = bi[q * H + j];
                            for (int u = 0; u < NI; u++) gi[q] += Wi[(size_t)(q * H + j) * NI + u] * xt[u];
                            gh[q] = bh[q * H + j];
                            for (int u = 0; u < H; u++) gh[q] += Wh[(size_t)(q * H + j) * H + u] * h[u];
                        }
                        double r = ref_sigmoid(gi[0] + gh[0]), z = ref_sigmoid(gi[1] + gh[1]);
                        double n = tanh(gi[2] + r * gh[2]);
                        hnew[j] = (1.0 - z) * n + z * h[j];
                        g->r[k][at + j] = r, g->z[k][at + j] = z, g->n[k][at + j] = n;
                        g->hn[k][at + j] = gh[2];
                    }
                    for (int j = 0; j < H; j++) {
                        h[j] = hnew[j];
                        g->y[l][((size_t)b * T + t) * DH + (size_t)d * H + j] = hnew[j];
                    }
                }
            }
        }
    }
}

/* dy [B][T][D·H] of the last layer; dx [B][T][I] (may be NULL), dp += ... */
static void rgru_bwd(rgru *g, double *dx, double *dp, const double *dy, const double *x,
                     const double *p)
{
    int H = g->H, T = g->T, DH = g->D * H, B = g->B;
    size_t BT = (size_t)B * T;
    double *dyl = grad_dalloc(BT * DH);
    memcpy(dyl, dy, sizeof(double) * BT * DH);
    double dh[64], dhp[64], dar[64], daz[64], dan[64], dhn[64];
    for (int l = g->L - 1; l >= 0; l--) {
        const double *in = l == 0 ? x : g->y[l - 1];
        int NI = l == 0 ? g->NI : DH;
        double *dxl = grad_dalloc(BT * NI);
        for (int d = 0; d < g->D; d++) {
            const double *Wi = p + rgru_off(g, l, d, 0), *Wh = p + rgru_off(g, l, d, 1);
            double *dWi = dp + rgru_off(g, l, d, 0), *dWh = dp + rgru_off(g, l, d, 1);
            double *dbi = dp + rgru_off(g, l, d, 2), *dbh = dp + rgru_off(g, l, d, 3);
            int k = l * 2 + d;
            for (int b = 0; b < B; b++) {
                for (int j = 0; j < H; j++) dh[j] = 0.0;
                for (int s = T - 1; s >= 0; s--) {
                    int t = d ? T - 1 - s : s, tp = d ? t + 1 : t - 1;
                    size_t at = ((size_t)b * T + t) * H;
                    const double *hp = s > 0 ? g->y[l] + ((size_t)b * T + tp) * DH + (size_t)d * H : NULL;
                    const double *xt = in + ((size_t)b * T + t) * NI;
                    for (int j = 0; j < H; j++) {
                        dh[j] += dyl[((size_t)b * T + t) * DH + (size_t)d * H + j];
                        double r = g->r[k][at + j], z = g->z[k][at + j], n = g->n[k][at + j];
                        double hpj = hp ? hp[j] : 0.0;
                        double dz = dh[j] * (hpj - n), dn = dh[j] * (1.0 - z);
                        dhp[j] = dh[j] * z;
                        dan[j] = dn * (1.0 - n * n);
                        double dr = dan[j] * g->hn[k][at + j];
                        dhn[j] = dan[j] * r;
                        daz[j] = dz * z * (1.0 - z);
                        dar[j] = dr * r * (1.0 - r);
                    }
                    for (int j = 0; j < H; j++) {
                        const double gi[3] = {dar[j], daz[j], dan[j]}, gh[3] = {dar[j], daz[j], dhn[j]};
                        for (int q = 0; q < 3; q++) {
                            dbi[q * H + j] += gi[q];
                            dbh[q * H + j] += gh[q];
                            for (int u = 0; u < NI; u++) {
                                dWi[(size_t)(q * H + j) * NI + u] += gi[q] * xt[u];
                                dxl[((size_t)b * T + t) * NI + u] += gi[q] * Wi[(size_t)(q * H + j) * NI + u];
                            }
                            if (!hp) continue;
                            for (int u = 0; u < H; u++) {
                                dWh[(size_t)(q * H + j) * H + u] += gh[q] * hp[u];
                                dhp[u] += gh[q] * Wh[(size_t)(q * H + j) * H + u];
                            }
                        }
                    }
                    for (int j = 0; j < H; j++) dh[j] = dhp[j];
                }
            }
        }
        if (l > 0) {
            free(dyl);
            dyl = dxl;
        } else {
            if (dx)
                for (size_t i = 0; i < BT * NI; i++) dx[i] += dxl[i];
            free(dxl);
        }
    }
    free(dyl);
}

/* The expert layer one expert at a time, by its definition. */
static void ref_expert_fwd(double *y, const double *x, const double *al, const double *W,
                           const double *bias, int B, int K, int IC, int OC)
{
    for (int b = 0; b < B; b++)
        for (int o = 0; o < OC; o++) y[(size_t)b * OC + o] = 0.0;
    for (int i = 0; i < K; i++)
        for (int b = 0; b < B; b++)
            for (int o = 0; o < OC; o++) {
                double s = bias[(size_t)i * OC + o];
                for (int j = 0; j < IC; j++)
                    s += x[(size_t)b * IC + j] * W[((size_t)i * IC + j) * OC + o];
                y[(size_t)b * OC + o] += al[(size_t)b * K + i] * s;
            }
}

static void ref_expert_bwd(double *dx, double *dal, double *dW, double *db, const double *dy,
                           const double *x, const double *al, const double *W,
                           const double *bias, int B, int K, int IC, int OC)
{
    for (int i = 0; i < K; i++)
        for (int b = 0; b < B; b++)
            for (int o = 0; o < OC; o++) {
                double g = dy[(size_t)b * OC + o], a = al[(size_t)b * K + i];
                double s = bias[(size_t)i * OC + o];
                db[(size_t)i * OC + o] += a * g;
                for (int j = 0; j < IC; j++) {
                    size_t wi = ((size_t)i * IC + j) * OC + o;
                    s += x[(size_t)b * IC + j] * W[wi];
                    dW[wi] += a * x[(size_t)b * IC + j] * g;
                    if (dx) dx[(size_t)b * IC + j] += a * W[wi] * g;
                }
                dal[(size_t)b * K + i] += s * g;
            }
}

static void ref_softmax_fwd(double *y, const double *x, int B, int K)
{
    for (int b = 0; b < B; b++) {
        double s = 0.0;
        for (int i = 0; i < K; i++) s += exp(x[(size_t)b * K + i]);
        for (int i = 0; i < K; i++) y[(size_t)b * K + i] = exp(x[(size_t)b * K + i]) / s;
    }
}

/* dx_i = Σ_j dy_j · y_j (δ_ij − y_i) */
static void ref_softmax_bwd(double *dx, const double *dy, const double *y, int B, int K)
{
    for (int b = 0; b < B; b++)
        for (int i = 0; i < K; i++)
            for (int j = 0; j < K; j++) {
                double yi = y[(size_t)b * K + i], yj = y[(size_t)b * K + j];
                dx[(size_t)b * K + i] += dy[(size_t)b * K + j] * yj * ((i == j) - yi);
            }
}

/* --------------------------------------------------------- batch norm */

typedef struct bn_ctx {
    int B, C, L, training;
    double *x, *w, *b, *rm, *rv, *wy, *y, *dx, *dw, *db;
} bn_ctx;

static double bn_run(void *p, int backward)
{
    bn_ctx *c = p;
    size_t n = (size_t)c->B * c->C * c->L;
    ref_bn_fwd(c->y, c->x, c->w, c->b, c->rm, c->rv, c->B, c->C, c->L, c->training);
    if (backward) {
        memset(c->dx, 0, sizeof(double) * n);
        memset(c->dw, 0, sizeof(double) * c->C);
        memset(c->db, 0, sizeof(double) * c->C);
        ref_bn_bwd(c->dx, c->dw, c->db, c->wy, c->x, c->w, c->rm, c->rv, c->B, c->C, c->L, c->training);
    }
    return grad_dot(c->wy, c->y, n);
}

static void check_bn(nn_rng *r, const char *what, int B, int C, int L, int training)
{
    bn_ctx c = {.B = B, .C = C, .L = L, .training = training};
    size_t n = (size_t)B * C * L;
    c.x = grad_dalloc(n), c.w = grad_dalloc(C), c.b = grad_dalloc(C), c.rm = grad_dalloc(C),
    c.rv = grad_dalloc(C);
    c.wy = grad_dalloc(n), c.y = grad_dalloc(n), c.dx = grad_dalloc(n), c.dw = grad_dalloc(C),
    c.db = grad_dalloc(C);
    grad_dfill(r, c.x, n, -2, 3), grad_dfill(r, c.w, C, 0.5, 1.5), grad_dfill(r, c.b, C, -1, 1);
    grad_dfill(r, c.rm, C, -0.5, 0.5), grad_dfill(r, c.rv, C, 0.5, 2),
        grad_dfill(r, c.wy, n, -1, 1);
    grad_tensor ts[] = {{"x", c.x, c.dx, n}, {"weight", c.w, c.dw, (size_t)C},
                      {"bias", c.b, c.db, (size_t)C}};
    fd_check(what, bn_run, &c, ts, 3);

    float *fx = grad_to_float(c.x, n), *fw = grad_to_float(c.w, C), *fb = grad_to_float(c.b, C);
    float *frm = grad_to_float(c.rm, C), *frv = grad_to_float(c.rv, C),
          *fwy = grad_to_float(c.wy, n);
    bn_run(&c, 1);
    float *fy = grad_falloc(n), *fdx = grad_falloc(n), *fdw = grad_falloc(C), *fdb = grad_falloc(C);
    float *mean = grad_falloc(C), *rstd = grad_falloc(C);
    nn_batchnorm_forward(fy, mean, rstd, frm, frv, fx, fw, fb, B, C, L, PG_BN_EPS,
                         PG_BN_MOMENTUM, training);
    nn_batchnorm_backward(fdx, fdw, fdb, fwy, fx, mean, rstd, fw, B, C, L, training);
    char name[96];
    snprintf(name, sizeof name, "%s out", what);
    GRAD_CMP_F(name, fy, c.y, n, 1e-6);
    snprintf(name, sizeof name, "%s dx", what);
    GRAD_CMP_F(name, fdx, c.dx, n, 1e-5);
    snprintf(name, sizeof name, "%s dweight", what);
    GRAD_CMP_F(name, fdw, c.dw, C, 1e-5);
    snprintf(name, sizeof name, "%s dbias", what);
    GRAD_CMP_F(name, fdb, c.db, C, 1e-6);
    /* inference leaves the running statistics alone */
    if (!training) {
        double ermv = 0.0;
        for (int i = 0; i < C; i++) ermv = fmax(ermv, fabs(frm[i] - c.rm[i]) + fabs(frv[i] - c.rv[i]));
        CHECK_MSG(ermv == 0.0, "%s: running statistics changed in inference", what);
    }
    free(fx), free(fw), free(fb), free(frm), free(frv), free(fwy), free(fy), free(fdx);
    free(fdw), free(fdb), free(mean), free(rstd);
    free(c.x), free(c.w), free(c.b), free(c.rm), free(c.rv), free(c.wy), free(c.y), free(c.dx);
    free(c.dw), free(c.db);
}

static void test_batchnorm(nn_rng *r)
{
    /* (a) window positions as channels: [B][C][L] */
    check_bn(r, "bn [B][C][L] training", 3, 4, 5, 1);
    check_bn(r, "bn [B][C][L] inference", 3, 4, 5, 0);
    /* (b) plain features: [B][C] */
    check_bn(r, "bn [B][C] training", 6, 5, 1, 1);
    check_bn(r, "bn [B][C] inference", 6, 5, 1, 0);
}

/* Running statistics by hand: momentum 0.1, unbiased variance. Channel 0 of
 * a [2][2][2] tensor sees x = {1,2 | 3,4}, then {0,0 | 0,4}, then {2,2 | 2,2}:
 *   step 1: mean 2.5, unbiased var 5/3: rm = 0.25,   rv = 0.9 + 0.1·5/3 = 1.0666667
 *   step 2: mean 1,   unbiased var 4:   rm = 0.325,  rv = 0.96 + 0.4   = 1.36
 *   step 3: mean 2,   unbiased var 0:   rm = 0.4925, rv = 1.224
 * Channel 1 holds channel 0 + 10 (mean + 10, same variances):
 *   rm = 1.25, 0.9·1.25 + 1.1 = 2.225, 0.9·2.225 + 1.2 = 3.2025 and the same rv. The [B][C] form (L = 1) with
 * rows {1, 2, 3, 4} of one channel: mean 2.5, unbiased var 5/3 as step 1. */
static void test_bn_running(void)
{
    const float xs[3][4] = {{1, 2, 3, 4}, {0, 0, 0, 4}, {2, 2, 2, 2}};
    const double want_rm0[3] = {0.25, 0.325, 0.4925}, want_rm1[3] = {1.25, 2.225, 3.2025};
    const double want_rv[3] = {0.9 + 0.1 * 5.0 / 3.0, 1.36, 1.224};
    float w[2] = {1, 1}, b[2] = {0, 0}, rm[2] = {0, 0}, rv[2] = {1, 1}, mean[2], rstd[2];
    float x[8], y[8];
    for (int s = 0; s < 3; s++) {
        /* [b][c][l]: b = 0 holds values 0, 1 of the step, b = 1 values 2, 3 */
        for (int bb = 0; bb < 2; bb++)
            for (int l = 0; l < 2; l++) {
                x[(bb * 2 + 0) * 2 + l] = xs[s][bb * 2 + l];
                x[(bb * 2 + 1) * 2 + l] = xs[s][bb * 2 + l] + 10.0f;
            }
        nn_batchnorm_forward(y, mean, rstd, rm, rv, x, w, b, 2, 2, 2, PG_BN_EPS, PG_BN_MOMENTUM, 1);
        CHECK_NEAR(rm[0], want_rm0[s], 1e-6);
        CHECK_NEAR(rm[1], want_rm1[s], 1e-6);
        CHECK_NEAR(rv[0], want_rv[s], 1e-6);
        CHECK_NEAR(rv[1], want_rv[s], 1e-6);
    }
    /* step 3 normalised a constant channel: (x − mean)·rstd = 0 */
    CHECK_NEAR(y[0], 0.0, 1e-6);
    /* inference: (x − rm)/√(rv + eps) */
    x[0] = 3.0f;
    nn_batchnorm_forward(y, mean, rstd, rm, rv, x, w, b, 2, 2, 2, PG_BN_EPS, PG_BN_MOMENTUM, 0);
    CHECK_NEAR(y[0], (3.0 - 0.4925) / sqrt(1.224 + 1e-5), 1e-5);
    CHECK_NEAR(rm[0], 0.4925, 1e-6);
    /* [B][C] */
    float x1[4] = {1, 2, 3, 4}, y1[4], rm1 = 0, rv1 = 1;
    nn_batchnorm_forward(y1, mean, rstd, &rm1, &rv1, x1, w, b, 4, 1, 1, PG_BN_EPS, PG_BN_MOMENTUM, 1);
    CHECK_NEAR(rm1, 0.25, 1e-7);
    CHECK_NEAR(rv1, 0.9 + 0.1 * 5.0 / 3.0, 1e-6);
    CHECK_NEAR(y1[0], -1.5 / sqrt(1.25 + 1e-5), 1e-6);
}

/* ---------------------------------------------------------------- GRU */

typedef struct gru_ctx {
    rgru g;
    double fault; /* added to one weight gradient: the checker must notice */
    double *x, *p, *wy, *dx, *dp;
} gru_ctx;

static double gru_run(void *q, int backward)
{
    gru_ctx *c = q;
    rgru *g = &c->g;
    size_t nx = (size_t)g->B * g->T * g->NI, ny = (size_t)g->B * g->T * g->D * g->H;
    rgru_fwd(g, c->x, c->p);
    if (backward) {
        memset(c->dx, 0, sizeof(double) * nx);
        memset(c->dp, 0, sizeof(double) * rgru_nparams(g));
        rgru_bwd(g, c->dx, c->dp, c->wy, c->x, c->p);
        c->dp[5] += c->fault;
    }
    return grad_dot(c->wy, g->y[g->L - 1], ny);
}

static void check_gru(nn_rng *r, int NI, int H, int L, int D, int T, int B, int t_out,
                      double tol)
{
    gru_ctx c = {.fault = 0.0};
    rgru *g = &c.g;
    rgru_alloc(g, NI, H, L, D, T, B);
    size_t nx = (size_t)B * T * NI, DH = (size_t)D * H, ny = (size_t)B * T * DH;
    size_t np = rgru_nparams(g);
    c.x = grad_dalloc(nx), c.p = grad_dalloc(np), c.wy = grad_dalloc(ny), c.dx = grad_dalloc(nx),
    c.dp = grad_dalloc(np);
    grad_dfill(r, c.x, nx, -1, 1), grad_dfill(r, c.p, np, -0.6, 0.6),
        grad_dfill(r, c.wy, ny, -1, 1);
    if (t_out >= 0) /* only that step's output counts */
        for (int b = 0; b < B; b++)
            for (int t = 0; t < T; t++)
                if (t != t_out) memset(c.wy + ((size_t)b * T + t) * DH, 0, sizeof(double) * DH);
    char what[96];
    snprintf(what, sizeof what, "gru I%d H%d L%d D%d T%d%s", NI, H, L, D, T,
             t_out >= 0 ? " t_out" : "");
    grad_tensor ts[] = {{"x", c.x, c.dx, nx}, {"params", c.p, c.dp, np}};
    fd_check(what, gru_run, &c, ts, 2);
    if (L == 1 && D == 1) {
        /* The checker catches a gradient that is off by 1e-5 in one element. */
        double errs[2];
        int zero[2];
        c.fault = 1e-5;
        CHECK(grad_fd_errors(gru_run, &c, ts, 2, FD_H, errs, zero) > FD_TOL);
        CHECK(errs[1] > FD_TOL && errs[0] < FD_TOL);
        c.fault = 0.0;
    }

    nn_gru_shape s = {.in = NI, .hid = H, .layers = L, .dirs = D, .steps = T, .t_out = t_out};
    CHECK_MSG(nn_gru_param_floats(&s) == np, "%s: %zu parameters, reference %zu", what,
              nn_gru_param_floats(&s), np);
    for (int l = 0; l < L; l++)
        for (int d = 0; d < D; d++)
            for (int w = 0; w < 4; w++) {
                size_t sz;
                CHECK(nn_gru_param_offset(&s, l, d, w, &sz) == rgru_off(g, l, d, w));
            }
    float *fx = grad_to_float(c.x, nx), *fp = grad_to_float(c.p, np),
          *fwy = grad_to_float(c.wy, ny);
    gru_run(&c, 1);
    size_t nout = t_out >= 0 ? (size_t)B * DH : ny;
    float *fy = grad_falloc(nout), *fdout = grad_falloc(nout), *fdx = grad_falloc(nx),
          *fdp = grad_falloc(np);
    float *cache = grad_falloc(nn_gru_cache_floats(&s, B)),
          *scratch = grad_falloc(nn_gru_scratch_floats(&s, B));
    double *want_y = grad_dalloc(nout);
    for (int b = 0; b < B; b++)
        for (int t = 0; t < T; t++) {
            if (t_out >= 0 && t != t_out) continue;
            size_t src = ((size_t)b * T + t) * DH, dst = t_out >= 0 ? (size_t)b * DH : src;
            memcpy(want_y + dst, g->y[L - 1] + src, sizeof(double) * DH);
            for (size_t j = 0; j < DH; j++) fdout[dst + j] = fwy[src + j];
        }
    nn_gru_forward(NULL, fy, cache, fx, fp, &s, B);
    nn_gru_backward(NULL, fdx, fdp, scratch, fdout, cache, fp, &s, B);
    char name[128];
    snprintf(name, sizeof name, "%s out (naive steps)", what);
    GRAD_CMP_F(name, fy, want_y, nout, tol);
    snprintf(name, sizeof name, "%s dx", what);
    GRAD_CMP_F(name, fdx, c.dx, nx, tol);
    snprintf(name, sizeof name, "%s dparams", what);
    GRAD_CMP_F(name, fdp, c.dp, np, tol);
    /* backward accumulates; a NULL dinp skips the input gradient */
    nn_gru_backward(NULL, NULL, fdp, scratch, fdout, cache, fp, &s, B);
    for (size_t i = 0; i < np; i++) c.dp[i] *= 2;
    snprintf(name, sizeof name, "%s dparams accumulate", what);
    GRAD_CMP_F(name, fdp, c.dp, np, tol);
    free(fx), free(fp), free(fwy), free(fy), free(fdout), free(fdx), free(fdp), free(cache);
    free(scratch), free(want_y);
    free(c.x), free(c.p), free(c.wy), free(c.dx), free(c.dp);
    rgru_free(g);
}

static void test_gru(nn_rng *r)
{
    check_gru(r, 3, 4, 1, 1, 4, 2, -1, 1e-5);
    check_gru(r, 3, 4, 1, 2, 3, 2, -1, 1e-5);
    check_gru(r, 3, 4, 2, 2, 4, 3, -1, 1e-5);
    check_gru(r, 5, 3, 2, 2, 5, 2, 2, 1e-5); /* the generator's use: centre step only */
    check_gru(r, 4, 3, 2, 1, 5, 2, 3, 1e-5);
    char name[32];
    nn_gru_param_name(name, sizeof name, 1, 1, PG_GRU_W_IH);
    CHECK(strcmp(name, "weight_ih_l1_reverse") == 0);
    nn_gru_param_name(name, sizeof name, 0, 0, PG_GRU_B_HH);
    CHECK(strcmp(name, "bias_hh_l0") == 0);
}

/* ------------------------------------------------------------- experts */

typedef struct exp_ctx {
    int B, K, IC, OC;
    double *x, *al, *W, *b, *wy, *y, *dx, *dal, *dW, *db;
} exp_ctx;

static double exp_run(void *p, int backward)
{
    exp_ctx *c = p;
    ref_expert_fwd(c->y, c->x, c->al, c->W, c->b, c->B, c->K, c->IC, c->OC);
    if (backward) {
        memset(c->dx, 0, sizeof(double) * c->B * c->IC);
        memset(c->dal, 0, sizeof(double) * c->B * c->K);
        memset(c->dW, 0, sizeof(double) * c->K * c->IC * c->OC);
        memset(c->db, 0, sizeof(double) * c->K * c->OC);
        ref_expert_bwd(c->dx, c->dal, c->dW, c->db, c->wy, c->x, c->al, c->W, c->b, c->B, c->K,
                       c->IC, c->OC);
    }
    return grad_dot(c->wy, c->y, (size_t)c->B * c->OC);
}

static void test_expert(nn_rng *r)
{
    exp_ctx c = {.B = 5, .K = 3, .IC = 4, .OC = 6};
    size_t nx = (size_t)c.B * c.IC, na = (size_t)c.B * c.K, nW = (size_t)c.K * c.IC * c.OC;
    size_t nb = (size_t)c.K * c.OC, ny = (size_t)c.B * c.OC;
    c.x = grad_dalloc(nx), c.al = grad_dalloc(na), c.W = grad_dalloc(nW), c.b = grad_dalloc(nb),
    c.wy = grad_dalloc(ny);
    c.y = grad_dalloc(ny), c.dx = grad_dalloc(nx), c.dal = grad_dalloc(na), c.dW = grad_dalloc(nW),
    c.db = grad_dalloc(nb);
    grad_dfill(r, c.x, nx, -1, 1), grad_dfill(r, c.al, na, 0, 1), grad_dfill(r, c.W, nW, -1, 1);
    grad_dfill(r, c.b, nb, -1, 1), grad_dfill(r, c.wy, ny, -1, 1);
    grad_tensor ts[] = {{"x", c.x, c.dx, nx}, {"alpha", c.al, c.dal, na}, {"W", c.W, c.dW, nW},
                      {"b", c.b, c.db, nb}};
    fd_check("expert", exp_run, &c, ts, 4);

    float *fx = grad_to_float(c.x, nx), *fal = grad_to_float(c.al, na),
          *fW = grad_to_float(c.W, nW);
    float *fb = grad_to_float(c.b, nb), *fwy = grad_to_float(c.wy, ny);
    exp_run(&c, 1);
    float *fy = grad_falloc(ny), *xa = grad_falloc(nx * c.K), *dxa = grad_falloc(nx * c.K),
          *fdx = grad_falloc(nx);
    float *fdal = grad_falloc(na), *fdW = grad_falloc(nW), *fdb = grad_falloc(nb);
    nn_expert_forward(NULL, fy, xa, fx, fal, fW, fb, c.B, c.K, c.IC, c.OC);
    nn_expert_backward(NULL, fdx, fdal, fdW, fdb, dxa, fwy, fx, xa, fal, fW, fb, c.B, c.K, c.IC, c.OC);
    GRAD_CMP_F("expert out (one GEMM vs per-expert loop)", fy, c.y, ny, 1e-6);
    GRAD_CMP_F("expert dx", fdx, c.dx, nx, 1e-6);
    GRAD_CMP_F("expert dalpha", fdal, c.dal, na, 1e-6);
    GRAD_CMP_F("expert dW", fdW, c.dW, nW, 1e-6);
    GRAD_CMP_F("expert db", fdb, c.db, nb, 1e-6);
    /* NULL outputs are skipped, the rest still accumulate */
    nn_expert_backward(NULL, NULL, NULL, fdW, NULL, dxa, fwy, fx, xa, fal, fW, fb, c.B, c.K, c.IC, c.OC);
    for (size_t i = 0; i < nW; i++) c.dW[i] *= 2;
    GRAD_CMP_F("expert dW accumulates", fdW, c.dW, nW, 1e-6);

    /* the reference's initialisation bounds, and values that fill them */
    int K = 8, IC = 40, OC = 30;
    float *w = grad_falloc((size_t)K * IC * OC), *bb = grad_falloc((size_t)K * OC);
    nn_expert_init(w, bb, K, IC, OC, r);
    double wb = sqrt(6.0 / (IC * OC)), bbd = sqrt(6.0 / OC), wmax = 0, bmax = 0;
    for (int i = 0; i < K * IC * OC; i++) wmax = fmax(wmax, fabs(w[i]));
    for (int i = 0; i < K * OC; i++) bmax = fmax(bmax, fabs(bb[i]));
    CHECK(wmax <= wb * (1 + 1e-6) && wmax > 0.95 * wb);
    CHECK(bmax <= bbd * (1 + 1e-6) && bmax > 0.9 * bbd);
    free(w), free(bb);
    free(fx), free(fal), free(fW), free(fb), free(fwy), free(fy), free(xa), free(dxa);
    free(fdx), free(fdal), free(fdW), free(fdb);
    free(c.x), free(c.al), free(c.W), free(c.b), free(c.wy), free(c.y), free(c.dx), free(c.dal);
    free(c.dW), free(c.db);
}

/* ------------------------------------------------------- whole generator */

/* Parameter and statistics indices in nn_moe's slab order. */
enum {
    P_GRU = 12, P_BN_W = 13, P_BN_B = 14, P_OUT_W = 15, P_OUT_B = 16, P_GATE = 17, P_EXP = 23,
    S_MEAN = 6, S_VAR = 7
};
#define P_ENC_W(l) (4 * (l))
#define P_ENC_B(l) (4 * (l) + 1)
#define P_ENC_BNW(l) (4 * (l) + 2)
#define P_ENC_BNB(l) (4 * (l) + 3)

/* The generator in double, built from the reference layers above, with the
 * float model's dropout masks (ones in inference). */
typedef struct refm {
    pg_moe_config c;
    int B, training;
    size_t np, ns, off[PG_MOE_NPARAMS], soff[PG_MOE_NSTATS];
    double *p, *g, *st;
    double *state, *control, *phase, *target;
    double *enc_mask[3], *mid_mask, *g_mask[3], *e_mask[3];
    double *lin[3], *bn[3], *enc[3], *gyc, *mid_bn, *mid, *xc, *xin;
    double *gi[3], *gl[3], *ge[2], *alpha, *ei[3], *eo[3], *ee[2];
    rgru gru;
    double loss;
} refm;

#define RP(r, i) ((r)->p + (r)->off[i])
#define RG(r, i) ((r)->g + (r)->off[i])
#define RS(r, i) ((r)->st + (r)->soff[i])

static void refm_init(refm *r, pg_moe *m, int B)
{
    memset(r, 0, sizeof *r);
    const pg_moe_config *c = &m->cfg;
    r->c = *c;
    r->B = B;
    r->np = m->n_params, r->ns = m->n_stats;
    for (int i = 0; i < PG_MOE_NPARAMS; i++) r->off[i] = (size_t)(pg_moe_param(m, i, 0) - m->params_mem);
    for (int i = 0; i < PG_MOE_NSTATS; i++) r->soff[i] = (size_t)(pg_moe_stat(m, i) - m->stats_mem);
    r->p = grad_dalloc(r->np), r->g = grad_dalloc(r->np), r->st = grad_dalloc(r->ns);
    grad_f2d(r->p, m->params_mem, r->np);
    grad_f2d(r->st, m->stats_mem, r->ns);
    size_t R = (size_t)B * c->window, E = (size_t)c->enc_width, E2 = 2 * E;
    size_t SX = (size_t)(c->state + c->xc), GH = (size_t)c->gating_hidden, K = (size_t)c->experts;
    size_t HID = (size_t)c->hidden, OUT = (size_t)c->output, GI = (size_t)c->gating_in;
    r->state = grad_dalloc(B * (size_t)c->state), r->control = grad_dalloc(R * c->control);
    r->phase = grad_dalloc(B * GI), r->target = grad_dalloc(B * OUT);
    for (int l = 0; l < 3; l++) {
        r->enc_mask[l] = grad_dalloc(R * E), r->lin[l] = grad_dalloc(R * E),
        r->bn[l] = grad_dalloc(R * E);
        r->enc[l] = grad_dalloc(R * E);
    }
    r->mid_mask = grad_dalloc(B * E2), r->gyc = grad_dalloc(B * E2),
    r->mid_bn = grad_dalloc(B * E2);
    r->mid = grad_dalloc(B * E2), r->xc = grad_dalloc(B * (size_t)c->xc),
    r->xin = grad_dalloc(B * SX);
    size_t gin[3] = {GI, GH, GH}, gout[3] = {GH, GH, K}, ein[3] = {SX, HID, HID};
    size_t eout[3] = {HID, HID, OUT};
    for (int l = 0; l < 3; l++) {
        r->g_mask[l] = grad_dalloc(B * gin[l]), r->gi[l] = grad_dalloc(B * gin[l]);
        r->gl[l] = grad_dalloc(B * gout[l]);
        r->e_mask[l] = grad_dalloc(B * ein[l]), r->ei[l] = grad_dalloc(B * ein[l]);
        r->eo[l] = grad_dalloc(B * eout[l]);
    }
    for (int l = 0; l < 2; l++) r->ge[l] = grad_dalloc(B * GH), r->ee[l] = grad_dalloc(B * HID);
    r->alpha = grad_dalloc(B * K);
    rgru_alloc(&r->gru, c->enc_width, c->enc_width, c->gru_layers, 2, c->window, B);
}

static void refm_free(refm *r)
{
    free(r->p), free(r->g), free(r->st), free(r->state), free(r->control), free(r->phase);
    free(r->target);
    for (int l = 0; l < 3; l++) {
        free(r->enc_mask[l]), free(r->lin[l]), free(r->bn[l]), free(r->enc[l]);
        free(r->g_mask[l]), free(r->gi[l]), free(r->gl[l]), free(r->e_mask[l]), free(r->ei[l]);
        free(r->eo[l]);
    }
    for (int l = 0; l < 2; l++) free(r->ge[l]), free(r->ee[l]);
    free(r->mid_mask), free(r->gyc), free(r->mid_bn), free(r->mid), free(r->xc), free(r->xin);
    free(r->alpha);
    rgru_free(&r->gru);
}

/* Masks of the float model's last forward (training), or ones. */
static void refm_masks(refm *r, const pg_moe *m)
{
    const pg_moe_config *c = &r->c;
    size_t B = (size_t)r->B, R = B * c->window, E = (size_t)c->enc_width;
    size_t SX = (size_t)(c->state + c->xc), GH = (size_t)c->gating_hidden;
    size_t HID = (size_t)c->hidden, GI = (size_t)c->gating_in;
    size_t gin[3] = {GI, GH, GH}, ein[3] = {SX, HID, HID};
    const pg_moe_acts *a = &m->acts;
    int tr = r->training;
    for (int l = 0; l < 3; l++) {
        for (size_t i = 0; i < R * E; i++) r->enc_mask[l][i] = tr ? a->enc_mask[l][i] : 1.0;
        for (size_t i = 0; i < B * gin[l]; i++) r->g_mask[l][i] = tr ? a->g_mask[l][i] : 1.0;
        for (size_t i = 0; i < B * ein[l]; i++) r->e_mask[l][i] = tr ? a->e_mask[l][i] : 1.0;
    }
    for (size_t i = 0; i < B * 2 * E; i++) r->mid_mask[i] = tr ? a->mid_mask[i] : 1.0;
}

static void mul(double *y, const double *x, const double *mask, size_t n)
{
    for (size_t i = 0; i < n; i++) y[i] = x[i] * mask[i];
}

static double refm_run(void *q, int backward)
{
    refm *r = q;
    const pg_moe_config *c = &r->c;
    int B = r->B, W = c->window, R = B * W, E = c->enc_width, E2 = 2 * E, S = c->state;
    int XC = c->xc, SX = S + XC, GI = c->gating_in, GH = c->gating_hidden, K = c->experts;
    int HID = c->hidden, OUT = c->output, tr = r->training, mid_t = W / 2;
    size_t nRE = (size_t)R * E;
    /* control encoder */
    const double *x = r->control;
    int in = c->control;
    for (int l = 0; l < 3; l++) {
        grad_ref_linear_fwd(r->lin[l], x, RP(r, P_ENC_W(l)), RP(r, P_ENC_B(l)), R, in, E);
        ref_bn_fwd(r->bn[l], r->lin[l], RP(r, P_ENC_BNW(l)), RP(r, P_ENC_BNB(l)), RS(r, 2 * l),
                   RS(r, 2 * l + 1), B, W, E, tr);
        for (size_t i = 0; i < nRE; i++) r->enc[l][i] = fmax(r->bn[l][i], 0.0) * r->enc_mask[l][i];
        x = r->enc[l];
        in = E;
    }
    rgru_fwd(&r->gru, r->enc[2], RP(r, P_GRU));
    const double *gy = r->gru.y[c->gru_layers - 1];
    for (int b = 0; b < B; b++)
        memcpy(r->gyc + (size_t)b * E2, gy + ((size_t)b * W + mid_t) * E2, sizeof(double) * E2);
    ref_bn_fwd(r->mid_bn, r->gyc, RP(r, P_BN_W), RP(r, P_BN_B), RS(r, S_MEAN), RS(r, S_VAR), B, E2,
               1, tr);
    for (int i = 0; i < B * E2; i++) r->mid[i] = fmax(r->mid_bn[i], 0.0) * r->mid_mask[i];
    grad_ref_linear_fwd(r->xc, r->mid, RP(r, P_OUT_W), RP(r, P_OUT_B), B, E2, XC);
    for (int b = 0; b < B; b++)
        for (int j = 0; j < SX; j++)
            r->xin[(size_t)b * SX + j] = j < S ? r->state[(size_t)b * S + j] : r->xc[(size_t)b * XC + j - S];
    /* gating */
    int gin[3] = {GI, GH, GH}, gout[3] = {GH, GH, K};
    const double *gx = r->phase;
    for (int l = 0; l < 3; l++) {
        mul(r->gi[l], gx, r->g_mask[l], (size_t)B * gin[l]);
        grad_ref_linear_fwd(r->gl[l], r->gi[l], RP(r, P_GATE + 2 * l), RP(r, P_GATE + 2 * l + 1), B,
                       gin[l], gout[l]);
        if (l < 2) {
            for (int i = 0; i < B * GH; i++) r->ge[l][i] = ref_elu(r->gl[l][i]);
            gx = r->ge[l];
        }
    }
    ref_softmax_fwd(r->alpha, r->gl[2], B, K);
    /* motion */
    int ein[3] = {SX, HID, HID}, eout[3] = {HID, HID, OUT};
    const double *ex = r->xin;
    for (int l = 0; l < 3; l++) {
        mul(r->ei[l], ex, r->e_mask[l], (size_t)B * ein[l]);
        ref_expert_fwd(r->eo[l], r->ei[l], r->alpha, RP(r, P_EXP + 2 * l), RP(r, P_EXP + 2 * l + 1),
                       B, K, ein[l], eout[l]);
        if (l < 2) {
            for (int i = 0; i < B * HID; i++) r->ee[l][i] = ref_elu(r->eo[l][i]);
            ex = r->ee[l];
        }
    }
    size_t nOut = (size_t)B * OUT;
    double loss = 0.0;
    for (size_t i = 0; i < nOut; i++) loss += (r->eo[2][i] - r->target[i]) * (r->eo[2][i] - r->target[i]);
    r->loss = loss /= (double)nOut;
    if (!backward) return loss;

    /* backward */
    memset(r->g, 0, sizeof(double) * r->np);
    size_t big = (size_t)B * (SX > HID ? SX : HID);
    double *dy = grad_dalloc(nOut), *dal = grad_dalloc((size_t)B * K), *da = grad_dalloc(big),
           *db = grad_dalloc(big);
    for (size_t i = 0; i < nOut; i++) dy[i] = 2.0 * (r->eo[2][i] - r->target[i]) / (double)nOut;
    double *dcur = dy;
    for (int l = 2; l >= 0; l--) {
        memset(da, 0, sizeof(double) * big);
        ref_expert_bwd(da, dal, RG(r, P_EXP + 2 * l), RG(r, P_EXP + 2 * l + 1), dcur, r->ei[l],
                       r->alpha, RP(r, P_EXP + 2 * l), RP(r, P_EXP + 2 * l + 1), B, K, ein[l],
                       eout[l]);
        for (int i = 0; i < B * ein[l]; i++) {
            da[i] *= r->e_mask[l][i];
            if (l > 0) da[i] *= ref_delu(r->eo[l - 1][i]);
        }
        memcpy(db, da, sizeof(double) * big);
        dcur = db; /* d of E_l's pre-activation input, or of xin for l = 0 */
    }
    double *dxin = grad_dalloc((size_t)B * SX);
    memcpy(dxin, db, sizeof(double) * B * SX);
    double *dgl = grad_dalloc((size_t)B * (GH > K ? GH : K)), *dgi = grad_dalloc((size_t)B * GH);
    ref_softmax_bwd(dgl, dal, r->alpha, B, K);
    for (int l = 2; l >= 0; l--) {
        memset(dgi, 0, sizeof(double) * B * GH);
        grad_ref_linear_bwd(l > 0 ? dgi : NULL, RG(r, P_GATE + 2 * l), RG(r, P_GATE + 2 * l + 1),
                            dgl, r->gi[l], RP(r, P_GATE + 2 * l), B, gin[l], gout[l]);
        if (l > 0)
            for (int i = 0; i < B * GH; i++)
                dgl[i] = dgi[i] * r->g_mask[l][i] * ref_delu(r->gl[l - 1][i]);
    }
    double *dxc = grad_dalloc((size_t)B * XC), *dmid = grad_dalloc((size_t)B * E2),
           *dgyc = grad_dalloc((size_t)B * E2);
    for (int b = 0; b < B; b++)
        memcpy(dxc + (size_t)b * XC, dxin + (size_t)b * SX + S, sizeof(double) * XC);
    grad_ref_linear_bwd(dmid, RG(r, P_OUT_W), RG(r, P_OUT_B), dxc, r->mid, RP(r, P_OUT_W), B, E2,
                        XC);
    for (int i = 0; i < B * E2; i++) dmid[i] *= r->mid_mask[i] * (r->mid_bn[i] > 0);
    ref_bn_bwd(dgyc, RG(r, P_BN_W), RG(r, P_BN_B), dmid, r->gyc, RP(r, P_BN_W), RS(r, S_MEAN), RS(r, S_VAR), B, E2,
               1, tr);
    double *dgy = grad_dalloc((size_t)R * E2), *denc = grad_dalloc(nRE), *dlin = grad_dalloc(nRE);
    for (int b = 0; b < B; b++)
        memcpy(dgy + ((size_t)b * W + mid_t) * E2, dgyc + (size_t)b * E2, sizeof(double) * E2);
    rgru_bwd(&r->gru, denc, RG(r, P_GRU), dgy, r->enc[2], RP(r, P_GRU));
    for (int l = 2; l >= 0; l--) {
        for (size_t i = 0; i < nRE; i++) denc[i] *= r->enc_mask[l][i] * (r->bn[l][i] > 0);
        memset(dlin, 0, sizeof(double) * nRE);
        ref_bn_bwd(dlin, RG(r, P_ENC_BNW(l)), RG(r, P_ENC_BNB(l)), denc, r->lin[l],
                   RP(r, P_ENC_BNW(l)), RS(r, 2 * l), RS(r, 2 * l + 1), B, W, E, tr);
        memset(denc, 0, sizeof(double) * nRE);
        grad_ref_linear_bwd(l > 0 ? denc : NULL, RG(r, P_ENC_W(l)), RG(r, P_ENC_B(l)), dlin,
                       l > 0 ? r->enc[l - 1] : r->control, RP(r, P_ENC_W(l)), R,
                       l > 0 ? E : c->control, E);
    }
    free(dy), free(dal), free(da), free(db), free(dxin), free(dgl), free(dgi), free(dxc);
    free(dmid), free(dgyc), free(dgy), free(denc), free(dlin);
    return loss;
}

static void small_config(pg_moe_config *c)
{
    pg_moe_config_default(c, 5);
    c->control = 4;
    c->window = 5;
    c->enc_width = 3;
    c->xc = 4;
    c->gating_in = 6;
    c->gating_hidden = 5;
    c->experts = 3;
    c->hidden = 7;
    c->output = 6;
    c->enc_dropout = 0.2f;
    c->dropout = 0.3f;
}

typedef struct moe_batch {
    float *state, *control, *phase, *target;
} moe_batch;

static void batch_alloc(moe_batch *b, const pg_moe_config *c, int B, nn_rng *r)
{
    size_t ns = (size_t)B * c->state, nc = (size_t)B * c->window * c->control;
    size_t np = (size_t)B * c->gating_in, nt = (size_t)B * c->output;
    b->state = grad_falloc(ns), b->control = grad_falloc(nc), b->phase = grad_falloc(np),
    b->target = grad_falloc(nt);
    nn_rng_fill_uniform(r, b->state, ns, -1, 1);
    nn_rng_fill_uniform(r, b->control, nc, -1, 2);
    nn_rng_fill_uniform(r, b->phase, np, -1, 1);
    nn_rng_fill_uniform(r, b->target, nt, -1, 1);
}

static void batch_free(moe_batch *b) { free(b->state), free(b->control), free(b->phase), free(b->target); }

static void refm_inputs(refm *r, const moe_batch *bt)
{
    const pg_moe_config *c = &r->c;
    size_t B = (size_t)r->B;
    grad_f2d(r->state, bt->state, B * c->state);
    grad_f2d(r->control, bt->control, B * c->window * c->control);
    grad_f2d(r->phase, bt->phase, B * c->gating_in);
    grad_f2d(r->target, bt->target, B * c->output);
}

static void compare_model(const char *what, pg_moe *m, refm *r, double tol)
{
    char name[160];
    double global = grad_max_abs(r->g, r->np);
    snprintf(name, sizeof name, "%s prediction", what);
    GRAD_CMP_F(name, pg_moe_prediction(m), r->eo[2], (size_t)r->B * r->c.output, tol);
    CHECK_MSG(fabs(m->loss - r->loss) <= tol * r->loss, "%s: loss %.9g, reference %.9g", what,
              (double)m->loss, r->loss);
    for (int i = 0; i < PG_MOE_NPARAMS; i++) {
        snprintf(name, sizeof name, "%s d %s", what, pg_moe_param_names[i]);
        GRAD_CMP_F_FLOOR(name, pg_moe_param(m, i, 1), RG(r, i), pg_moe_param_size(m, i), tol,
                    1e-3 * global);
    }
}

static void fd_model(const char *what, refm *r, pg_moe *m)
{
    grad_tensor ts[PG_MOE_NPARAMS];
    for (int i = 0; i < PG_MOE_NPARAMS; i++)
        ts[i] = (grad_tensor){pg_moe_param_names[i], RP(r, i), RG(r, i), pg_moe_param_size(m, i)};
    fd_check(what, refm_run, r, ts, PG_MOE_NPARAMS);
}

static void test_moe_model(nn_rng *rng)
{
    pg_moe_config cfg;
    small_config(&cfg);
    const int B = 4;
    pg_moe m;
    pg_err err = {0};
    CHECK(pg_moe_init(&m, &cfg, B, &err) == 0);
    pg_moe_init_params(&m, rng);
    /* batch norms away from their identity start */
    for (int l = 0; l < 3; l++) {
        nn_rng_fill_uniform(rng, m.params.enc_bn_w[l], (size_t)cfg.window, 0.5f, 1.5f);
        nn_rng_fill_uniform(rng, m.params.enc_bn_b[l], (size_t)cfg.window, -0.5f, 0.5f);
    }
    nn_rng_fill_uniform(rng, m.params.bn_w, 2 * (size_t)cfg.enc_width, 0.5f, 1.5f);
    nn_rng_fill_uniform(rng, m.params.bn_b, 2 * (size_t)cfg.enc_width, -0.5f, 0.5f);
    moe_batch bt;
    batch_alloc(&bt, &cfg, B, rng);

    /* training mode, with dropout */
    refm r;
    refm_init(&r, &m, B);
    r.training = 1;
    refm_inputs(&r, &bt);
    nn_rng drop;
    nn_rng_seed(&drop, 7);
    pg_moe_forward(&m, bt.state, bt.control, bt.phase, bt.target, B, 1, &drop);
    pg_moe_zero_grad(&m);
    pg_moe_backward(&m);
    refm_masks(&r, &m);
    size_t ndrop = 0, nmask = (size_t)B * cfg.window * cfg.enc_width;
    for (size_t i = 0; i < nmask; i++) ndrop += m.acts.enc_mask[0][i] == 0.0f;
    CHECK(ndrop > 0 && ndrop < nmask);
    fd_model("moe training", &r, &m);
    refm_run(&r, 1);
    compare_model("moe training", &m, &r, 1e-4);

    /* running statistics after one step: 0.9·(0, 1) + 0.1·(mean, unbiased var) */
    {
        int W = cfg.window, E = cfg.enc_width;
        double *want_m = grad_dalloc(W), *want_v = grad_dalloc(W);
        for (int cc = 0; cc < W; cc++) {
            double mu, var, n = (double)B * E;
            ref_bn_stats(r.lin[1], B, W, E, cc, &mu, &var);
            want_m[cc] = 0.1 * mu;
            want_v[cc] = 0.9 + 0.1 * var * n / (n - 1);
        }
        GRAD_CMP_F("moe running mean (encoder layer 1)", m.stats.enc_mean[1], want_m, W, 1e-5);
        GRAD_CMP_F("moe running var (encoder layer 1)", m.stats.enc_var[1], want_v, W, 1e-5);
        free(want_m), free(want_v);
    }

    /* inference mode, with those running statistics */
    r.training = 0;
    grad_f2d(r.st, m.stats_mem, r.ns);
    refm_masks(&r, &m);
    pg_moe_forward(&m, bt.state, bt.control, bt.phase, bt.target, B, 0, NULL);
    pg_moe_zero_grad(&m);
    pg_moe_backward(&m);
    fd_model("moe inference", &r, &m);
    refm_run(&r, 1);
    compare_model("moe inference", &m, &r, 1e-4);
    /* inference leaves the statistics alone */
    double *st = grad_dalloc(m.n_stats);
    grad_f2d(st, m.stats_mem, m.n_stats);
    CHECK(grad_rel_err(st, r.st, m.n_stats, 1.0) == 0.0);
    free(st);

    refm_free(&r);
    batch_free(&bt);
    pg_moe_free(&m);
}

/* The inference path: encoder batched first, then the head per step, gives
 * the full inference forward; clip windows are the clip's rows with zeros
 * past the edges. */
static void test_moe_inference(nn_rng *rng)
{
    pg_moe_config cfg;
    small_config(&cfg);
    cfg.window = 7;
    const int B = 6, T = 9;
    pg_moe m;
    pg_err err = {0};
    CHECK(pg_moe_init(&m, &cfg, B, &err) == 0);
    pg_moe_init_params(&m, rng);
    for (int i = 0; i < 2 * cfg.enc_width; i++) m.stats.mean[i] = 0.1f * i, m.stats.var[i] = 0.5f + 0.1f * i;
    /* the encoder layers' BatchNorms away from identity too, so that
     * encode_clip's fused per-position affine maps are checked against
     * encoder_forward's per position, and some positions' ReLU cuts */
    for (int l = 0; l < PG_MOE_ENC_LAYERS; l++)
        for (int w = 0; w < cfg.window; w++) {
            m.stats.enc_mean[l][w] = 0.05f * (float)(w - 3);
            m.stats.enc_var[l][w] = 0.4f + 0.2f * (float)w;
            m.params.enc_bn_w[l][w] = 0.5f + 0.15f * (float)w;
            m.params.enc_bn_b[l][w] = 0.1f * (float)(3 - w);
        }
    moe_batch bt;
    batch_alloc(&bt, &cfg, B, rng);
    size_t nOut = (size_t)B * cfg.output, nxc = (size_t)B * cfg.xc;
    pg_moe_forward(&m, bt.state, bt.control, bt.phase, NULL, B, 0, NULL);
    CHECK(m.loss == 0.0f);
    float *full = grad_falloc(nOut), *xc = grad_falloc(nxc), *out = grad_falloc(nOut),
          *one = grad_falloc(cfg.output);
    memcpy(full, pg_moe_prediction(&m), sizeof(float) * nOut);
    pg_moe_encode(&m, xc, bt.control, B);
    pg_moe_predict(&m, out, bt.state, xc, bt.phase, B);
    double *dfull = grad_dalloc(nOut);
    grad_f2d(dfull, full, nOut);
    GRAD_CMP_F("encode + predict = forward", out, dfull, nOut, 1e-6);
    /* one sample at a time */
    double worst = 0.0;
    for (int b = 0; b < B; b++) {
        pg_moe_predict(&m, one, bt.state + (size_t)b * cfg.state, xc + (size_t)b * cfg.xc,
                       bt.phase + (size_t)b * cfg.gating_in, 1);
        worst = fmax(worst, grad_rel_err_f(one, dfull + (size_t)b * cfg.output, cfg.output, 0.0));
    }
    CHECK_MSG(worst < 1e-5, "per-sample predict vs batched: relative error %.3e", worst);

    /* clip encoding in chunks of batch_max vs windows built by hand */
    size_t nf = (size_t)T * cfg.control, nw = (size_t)cfg.window * cfg.control;
    float *feat = grad_falloc(nf), *xclip = grad_falloc((size_t)T * cfg.xc), *win = grad_falloc(nw);
    float *xone = grad_falloc(cfg.xc);
    nn_rng_fill_uniform(rng, feat, nf, -1, 1);
    pg_moe_encode_clip(&m, xclip, feat, T);
    worst = 0.0;
    int zeros_ok = 1;
    for (int i = 0; i < T; i++) {
        for (int k = 0; k < cfg.window; k++) {
            int f = i - cfg.window / 2 + k;
            for (int j = 0; j < cfg.control; j++)
                win[(size_t)k * cfg.control + j] = f >= 0 && f < T ? feat[(size_t)f * cfg.control + j] : 0.0f;
        }
        float *auto_win = grad_falloc(nw);
        pg_moe_control_window(auto_win, feat, T, cfg.control, cfg.window, i);
        zeros_ok &= memcmp(auto_win, win, sizeof(float) * nw) == 0;
        free(auto_win);
        pg_moe_encode(&m, xone, win, 1);
        double *d = grad_dalloc(cfg.xc);
        grad_f2d(d, xone, cfg.xc);
        worst = fmax(worst, grad_rel_err_f(xclip + (size_t)i * cfg.xc, d, cfg.xc, 0.0));
        free(d);
    }
    CHECK(zeros_ok);
    CHECK_MSG(worst < 1e-5, "encode_clip vs per-frame windows: relative error %.3e", worst);
    free(feat), free(xclip), free(win), free(xone);
    free(full), free(xc), free(out), free(one), free(dfull);
    batch_free(&bt);
    pg_moe_free(&m);
}

static void expect_init_error(const pg_moe_config *c, int batch, const char *want)
{
    pg_moe m;
    pg_err err = {0};
    int rc = pg_moe_init(&m, c, batch, &err);
    CHECK_MSG(rc == -1 && strstr(err.msg, want), "pg_moe_init: rc %d, message \"%s\", expected \"%s\"",
              rc, err.msg, want);
    if (rc == 0) pg_moe_free(&m);
}

static void test_moe_errors(void)
{
    pg_moe_config c;
    struct {
        int *field;
        const char *msg;
    } dims[] = {
        {&c.state, "moe: state width 0 (expected 1..65536)"},
        {&c.control, "moe: control width 0"},
        {&c.window, "moe: window 0"},
        {&c.enc_width, "moe: encoder width 0"},
        {&c.xc, "moe: X^C width 0"},
        {&c.gating_in, "moe: gating inputs 0"},
        {&c.gating_hidden, "moe: gating width 0"},
        {&c.experts, "moe: experts 0"},
        {&c.hidden, "moe: expert width 0"},
        {&c.output, "moe: output width 0"},
    };
    for (size_t i = 0; i < sizeof dims / sizeof dims[0]; i++) {
        pg_moe_config_default(&c, 228);
        *dims[i].field = 0;
        expect_init_error(&c, 4, dims[i].msg);
    }
    pg_moe_config_default(&c, 228);
    c.window = 60;
    expect_init_error(&c, 4, "moe: window of 60 frames (expected an odd number)");
    pg_moe_config_default(&c, 228);
    c.gru_layers = 0;
    expect_init_error(&c, 4, "moe: 0 GRU layers (expected 1..16)");
    pg_moe_config_default(&c, 228);
    c.dropout = 1.0f;
    expect_init_error(&c, 4, "moe: dropout 0.1 / 1 (expected each in [0, 1))");
    pg_moe_config_default(&c, 228);
    c.enc_dropout = -0.5f;
    expect_init_error(&c, 4, "moe: dropout -0.5 / 0.3 (expected each in [0, 1))");
    pg_moe_config_default(&c, 228);
    expect_init_error(&c, 0, "moe: batch of 0 (expected 1..1048576)");
    pg_moe_config_default(&c, 228);
    c.hidden = 65536;
    expect_init_error(&c, 4, "MiB of buffers for these sizes (limit 32768 MiB)");
}

/* A short training run: Adam on one batch lowers the loss, and the same
 * seeds give the same losses bit for bit. */
static void train_losses(float *losses, int steps)
{
    pg_moe_config cfg;
    small_config(&cfg);
    const int B = 8;
    pg_moe m;
    pg_err err = {0};
    pg_moe_init(&m, &cfg, B, &err);
    nn_rng init, drop;
    nn_rng_seed(&init, 11);
    nn_rng_seed(&drop, 12);
    pg_moe_init_params(&m, &init);
    moe_batch bt;
    batch_alloc(&bt, &cfg, B, &init);
    nn_optim_adam opt;
    nn_optim_adam_init(&opt, m.n_params, &err);
    for (int s = 0; s < steps; s++) {
        losses[s] = pg_moe_forward(&m, bt.state, bt.control, bt.phase, bt.target, B, 1, &drop);
        pg_moe_zero_grad(&m);
        pg_moe_backward(&m);
        nn_optim_adam_step(&opt, m.params_mem, m.grads_mem, 3e-3f);
    }
    nn_optim_adam_free(&opt);
    batch_free(&bt);
    pg_moe_free(&m);
}

static void test_moe_train(void)
{
    enum { STEPS = 60 };
    float a[STEPS], b[STEPS];
    train_losses(a, STEPS);
    train_losses(b, STEPS);
    CHECK(memcmp(a, b, sizeof a) == 0);
    double first = (a[0] + a[1] + a[2]) / 3, last = (a[STEPS - 1] + a[STEPS - 2] + a[STEPS - 3]) / 3;
    if (verbose) printf("  training loss %.4f -> %.4f\n", first, last);
    CHECK_MSG(last < 0.7 * first, "training: loss %.4f -> %.4f", first, last);
}

int main(void)
{
    verbose = grad_verbose();
    openblas_set_num_threads(1);
    nn_rng r;
    nn_rng_seed(&r, 20230802);
    test_batchnorm(&r);
    test_bn_running();
    test_gru(&r);
    test_expert(&r);
    test_moe_model(&r);
    test_moe_inference(&r);
    test_moe_errors();
    test_moe_train();
    printf("test_moe_grad: worst finite-difference relative error %.2e (tolerance %.0e)\n",
           worst_fd, FD_TOL);
    return check_report("test_moe_grad");
}
