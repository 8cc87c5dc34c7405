/* test_nn_grad: the trainer core checked three ways.
 *
 * 1. Every layer has an independent naive implementation here, in double
 *    (plain loops, textbook derivatives), whose backward is checked against
 *    central finite differences of its forward: relative error
 *    max|analytic - numeric| / max|numeric| < 1e-6 for every tensor.
 * 2. The library's float32 forward and backward (sgemm, im2col, expanded
 *    weights, chunking) are compared with that double reference on the same
 *    values (same norm-relative error, tolerances per layer below, set ~10x
 *    above what float32 gives).
 * 3. Hand-computed values for the optimisers and the schedule, dropout and
 *    rng reproducibility, error messages of the init functions, and
 *    bit-identical PAE training losses for the same seed and thread count.
 * Set NN_GRAD_VERBOSE=1 to print every measured error. */
#include "check.h"
#include "grad.h"
#include "nn/nn_act.h"
#include "nn/nn_conv1d.h"
#include "nn/nn_dropout.h"
#include "nn/nn_linear.h"
#include "nn/nn_lnv2.h"
#include "nn/nn_loss.h"
#include "nn/nn_optim.h"
#include "models/pae/pg_pae.h"
#include "nn/nn_rng.h"
#include "nn/nn_spectral.h"

#include <cblas.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FD_TOL 1e-6 /* double reference backward vs central differences */
#define FD_H 1e-5

static int verbose;
static double worst_fd; /* over the whole run, printed at the end */

/* Every finite-difference check here: step FD_H, tolerance FD_TOL. The
 * error's floor (1e-3 of the largest gradient of the whole model) keeps a
 * gradient that is exactly zero in theory (a conv bias right before LN_v2:
 * the per-row mean removes it) from being judged by its rounding noise. */
#define fd_check(what, run, ctx, ts, nt) \
    GRAD_FD_CHECK(&worst_fd, what, run, ctx, ts, nt, FD_H, FD_TOL)

/* ------------------------------------------------ naive double reference */

/* Conv1d by its definition. */
static void ref_conv_fwd(double *y, const double *x, const double *W, const double *b, int B,
                         int IC, int OC, int T, int K)
{
    int P = (K - 1) / 2;
    for (int n = 0; n < B; n++)
        for (int o = 0; o < OC; o++)
            for (int t = 0; t < T; t++) {
                double s = b[o];
                for (int i = 0; i < IC; i++)
                    for (int k = 0; k < K; k++) {
                        int u = t + k - P;
                        if (u >= 0 && u < T)
                            s += W[((size_t)o * IC + i) * K + k] * x[((size_t)n * IC + i) * T + u];
                    }
                y[((size_t)n * OC + o) * T + t] = s;
            }
}

static void ref_conv_bwd(double *dx, double *dW, double *db, const double *dy, const double *x,
                         const double *W, int B, int IC, int OC, int T, int K)
{
    int P = (K - 1) / 2;
    for (int n = 0; n < B; n++)
        for (int o = 0; o < OC; o++)
            for (int t = 0; t < T; t++) {
                double g = dy[((size_t)n * OC + o) * T + t];
                db[o] += g;
                for (int i = 0; i < IC; i++)
                    for (int k = 0; k < K; k++) {
                        int u = t + k - P;
                        if (u < 0 || u >= T) continue;
                        size_t wi = ((size_t)o * IC + i) * K + k, xi = ((size_t)n * IC + i) * T + u;
                        dW[wi] += g * x[xi];
                        dx[xi] += g * W[wi];
                    }
            }
}

/* ConvTranspose1d by its definition: input frame t adds W[i][o][k]·x to
 * output frame t + k - P. */
static void ref_convt_fwd(double *y, const double *x, const double *W, const double *b, int B,
                          int IC, int OC, int T, int K)
{
    int P = (K - 1) / 2;
    for (int n = 0; n < B; n++)
        for (int o = 0; o < OC; o++)
            for (int s = 0; s < T; s++) y[((size_t)n * OC + o) * T + s] = b[o];
    for (int n = 0; n < B; n++)
        for (int i = 0; i < IC; i++)
            for (int t = 0; t < T; t++)
                for (int o = 0; o < OC; o++)
                    for (int k = 0; k < K; k++) {
                        int s = t + k - P;
                        if (s >= 0 && s < T)
                            y[((size_t)n * OC + o) * T + s] +=
                                W[((size_t)i * OC + o) * K + k] * x[((size_t)n * IC + i) * T + t];
                    }
}

static void ref_convt_bwd(double *dx, double *dW, double *db, const double *dy, const double *x,
                          const double *W, int B, int IC, int OC, int T, int K)
{
    int P = (K - 1) / 2;
    for (int n = 0; n < B; n++)
        for (int o = 0; o < OC; o++)
            for (int s = 0; s < T; s++) db[o] += dy[((size_t)n * OC + o) * T + s];
    for (int n = 0; n < B; n++)
        for (int i = 0; i < IC; i++)
            for (int t = 0; t < T; t++)
                for (int o = 0; o < OC; o++)
                    for (int k = 0; k < K; k++) {
                        int s = t + k - P;
                        if (s < 0 || s >= T) continue;
                        double g = dy[((size_t)n * OC + o) * T + s];
                        size_t wi = ((size_t)i * OC + o) * K + k, xi = ((size_t)n * IC + i) * T + t;
                        dW[wi] += g * x[xi];
                        dx[xi] += g * W[wi];
                    }
}

/* LN_v2 with the textbook chain rule through mean and variance. */
static void ref_lnv2_fwd(double *y, const double *x, const double *a, const double *b, int R,
                         int T)
{
    for (int r = 0; r < R; r++) {
        const double *xr = x + (size_t)r * T;
        double mu = 0.0, var = 0.0;
        for (int t = 0; t < T; t++) mu += xr[t] / T;
        for (int t = 0; t < T; t++) var += (xr[t] - mu) * (xr[t] - mu) / T;
        double sd = sqrt(var + 1e-5);
        for (int t = 0; t < T; t++) y[(size_t)r * T + t] = (xr[t] - mu) / sd * a[t] + b[t];
    }
}

static void ref_lnv2_bwd(double *dx, double *da, double *db, const double *dy, const double *x,
                         const double *a, int R, int T)
{
    for (int r = 0; r < R; r++) {
        const double *xr = x + (size_t)r * T, *g = dy + (size_t)r * T;
        double mu = 0.0, var = 0.0;
        for (int t = 0; t < T; t++) mu += xr[t] / T;
        for (int t = 0; t < T; t++) var += (xr[t] - mu) * (xr[t] - mu) / T;
        double s = 1.0 / sqrt(var + 1e-5);
        double dvar = 0.0, dmu = 0.0;
        for (int t = 0; t < T; t++) {
            double dxh = g[t] * a[t];
            da[t] += g[t] * (xr[t] - mu) * s;
            db[t] += g[t];
            dvar += dxh * (xr[t] - mu) * -0.5 * s * s * s;
            dmu += -dxh * s;
        }
        for (int t = 0; t < T; t++)
            dx[(size_t)r * T + t] += g[t] * a[t] * s + dvar * 2.0 * (xr[t] - mu) / T + dmu / T;
    }
}

static double ref_elu(double x) { return x > 0 ? x : exp(x) - 1.0; }
static double ref_delu(double x) { return x > 0 ? 1.0 : exp(x); }

/* The spectral layer in double with a direct DFT. */
typedef struct ref_spec {
    int T, K;
    double window;
} ref_spec;

static void ref_dft(const ref_spec *s, const double *z, double *re, double *im)
{
    for (int k = 0; k <= s->K; k++) {
        re[k] = im[k] = 0.0;
        for (int t = 0; t < s->T; t++) {
            re[k] += z[t] * cos(2 * M_PI * k * t / s->T);
            im[k] -= z[t] * sin(2 * M_PI * k * t / s->T);
        }
    }
}

static double ref_freq_k(const ref_spec *s, int k) { return k / s->window; }
static double ref_tau(const ref_spec *s, int t)
{
    return -s->window / 2 + t * s->window / (s->T - 1);
}

static void ref_spectral_fwd(const ref_spec *s, const double *z, int N, double *A, double *F,
                             double *Bo)
{
    double re[4096], im[4096];
    for (int n = 0; n < N; n++) {
        ref_dft(s, z + (size_t)n * s->T, re, im);
        double P = 0.0, FP = 0.0;
        for (int k = 1; k <= s->K; k++) {
            double p = re[k] * re[k] + im[k] * im[k];
            P += p;
            FP += ref_freq_k(s, k) * p;
        }
        F[n] = FP / P;
        A[n] = 2.0 * sqrt(P) / s->T;
        Bo[n] = re[0] / s->T;
    }
}

static void ref_spectral_bwd(const ref_spec *s, const double *z, int N, const double *dA,
                             const double *dF, const double *dB, double *dz)
{
    double re[4096], im[4096];
    for (int n = 0; n < N; n++) {
        ref_dft(s, z + (size_t)n * s->T, re, im);
        double P = 0.0, FP = 0.0;
        for (int k = 1; k <= s->K; k++) {
            double p = re[k] * re[k] + im[k] * im[k];
            P += p;
            FP += ref_freq_k(s, k) * p;
        }
        double F = FP / P;
        for (int t = 0; t < s->T; t++) {
            double g = dB[n] / s->T;
            for (int k = 1; k <= s->K; k++) {
                double dp = dF[n] * (ref_freq_k(s, k) - F) / P + dA[n] / (s->T * sqrt(P));
                double c = cos(2 * M_PI * k * t / s->T), sn = -sin(2 * M_PI * k * t / s->T);
                g += dp * 2.0 * (re[k] * c + im[k] * sn);
            }
            dz[(size_t)n * s->T + t] += g;
        }
    }
}

static void ref_phase_fwd(const ref_spec *s, const double *z, const double *W, const double *b,
                          int N, int C, int mode, double *S)
{
    for (int n = 0; n < N; n++) {
        int l = mode == PG_PHASE_PER_CHANNEL ? n % C : 0;
        double v[2];
        for (int j = 0; j < 2; j++) {
            v[j] = b[l * 2 + j];
            for (int t = 0; t < s->T; t++) v[j] += W[((size_t)l * 2 + j) * s->T + t] * z[(size_t)n * s->T + t];
        }
        S[n] = mode == PG_PHASE_PER_CHANNEL ? atan2(v[1], v[0]) / (2 * M_PI)
                                            : atan2(v[0], v[1]) / (2 * M_PI);
    }
}

static void ref_phase_bwd(const ref_spec *s, const double *z, const double *W, const double *b,
                          int N, int C, int mode, const double *dS, double *dz, double *dW,
                          double *db)
{
    for (int n = 0; n < N; n++) {
        int l = mode == PG_PHASE_PER_CHANNEL ? n % C : 0;
        double v[2];
        for (int j = 0; j < 2; j++) {
            v[j] = b[l * 2 + j];
            for (int t = 0; t < s->T; t++) v[j] += W[((size_t)l * 2 + j) * s->T + t] * z[(size_t)n * s->T + t];
        }
        /* S = atan2(y, x)/2π: dS/dy = x/r², dS/dx = -y/r² */
        int iy = mode == PG_PHASE_PER_CHANNEL ? 1 : 0, ix = 1 - iy;
        double r2 = v[0] * v[0] + v[1] * v[1], dv[2];
        dv[iy] = dS[n] / (2 * M_PI) * v[ix] / r2;
        dv[ix] = -dS[n] / (2 * M_PI) * v[iy] / r2;
        for (int j = 0; j < 2; j++) {
            db[l * 2 + j] += dv[j];
            for (int t = 0; t < s->T; t++) {
                dW[((size_t)l * 2 + j) * s->T + t] += dv[j] * z[(size_t)n * s->T + t];
                dz[(size_t)n * s->T + t] += dv[j] * W[((size_t)l * 2 + j) * s->T + t];
            }
        }
    }
}

static void ref_sinusoid_fwd(const ref_spec *s, const double *A, const double *F, const double *S,
                             const double *Bo, int N, double *y)
{
    for (int n = 0; n < N; n++)
        for (int t = 0; t < s->T; t++)
            y[(size_t)n * s->T + t] = A[n] * sin(2 * M_PI * (F[n] * ref_tau(s, t) + S[n])) + Bo[n];
}

static void ref_sinusoid_bwd(const ref_spec *s, const double *A, const double *F, const double *S,
                             int N, const double *dy, double *dA, double *dF, double *dS,
                             double *dB)
{
    for (int n = 0; n < N; n++)
        for (int t = 0; t < s->T; t++) {
            double g = dy[(size_t)n * s->T + t], tau = ref_tau(s, t);
            double th = 2 * M_PI * (F[n] * tau + S[n]);
            dA[n] += g * sin(th);
            dF[n] += g * A[n] * cos(th) * 2 * M_PI * tau;
            dS[n] += g * A[n] * cos(th) * 2 * M_PI;
            dB[n] += g;
        }
}

/* --------------------------------------------------------- layer checks */

typedef struct lin_ctx {
    int B, IC, OC;
    double fault; /* added to one weight gradient: the checker must notice */
    double *x, *W, *b, *w, *y, *dx, *dW, *db;
} lin_ctx;

static double lin_run(void *p, int backward)
{
    lin_ctx *c = p;
    grad_ref_linear_fwd(c->y, c->x, c->W, c->b, c->B, c->IC, c->OC);
    if (backward) {
        memset(c->dx, 0, sizeof(double) * c->B * c->IC);
        memset(c->dW, 0, sizeof(double) * c->OC * c->IC);
        memset(c->db, 0, sizeof(double) * c->OC);
        grad_ref_linear_bwd(c->dx, c->dW, c->db, c->w, c->x, c->W, c->B, c->IC, c->OC);
        c->dW[3] += c->fault;
    }
    return grad_dot(c->w, c->y, (size_t)c->B * c->OC);
}

static void test_linear(nn_rng *r)
{
    lin_ctx c = {.B = 5, .IC = 7, .OC = 4, .fault = 0.0};
    size_t nx = (size_t)c.B * c.IC, nW = (size_t)c.OC * c.IC, ny = (size_t)c.B * c.OC;
    c.x = grad_dalloc(nx), c.W = grad_dalloc(nW), c.b = grad_dalloc(c.OC), c.w = grad_dalloc(ny),
    c.y = grad_dalloc(ny);
    c.dx = grad_dalloc(nx), c.dW = grad_dalloc(nW), c.db = grad_dalloc(c.OC);
    grad_dfill(r, c.x, nx, -1, 1), grad_dfill(r, c.W, nW, -1, 1), grad_dfill(r, c.b, c.OC, -1, 1);
    grad_dfill(r, c.w, ny, -1, 1);
    grad_tensor ts[] = {{"x", c.x, c.dx, nx}, {"W", c.W, c.dW, nW}, {"b", c.b, c.db, (size_t)c.OC}};
    fd_check("linear", lin_run, &c, ts, 3);
    /* The checker catches a gradient that is off by 1e-5 in one element. */
    double errs[3];
    int zero[3];
    c.fault = 1e-5;
    CHECK(grad_fd_errors(lin_run, &c, ts, 3, FD_H, errs, zero) > FD_TOL);
    CHECK(errs[1] > FD_TOL && errs[0] < FD_TOL && errs[2] < FD_TOL);
    c.fault = 0.0;

    float *fx = grad_to_float(c.x, nx), *fW = grad_to_float(c.W, nW),
          *fb = grad_to_float(c.b, c.OC), *fw = grad_to_float(c.w, ny);
    lin_run(&c, 1);
    float *fy = grad_falloc(ny), *fdx = grad_falloc(nx), *fdW = grad_falloc(nW),
          *fdb = grad_falloc(c.OC);
    nn_linear_forward(NULL, fy, fx, fW, fb, c.B, c.IC, c.OC);
    nn_linear_backward(NULL, fdx, fdW, fdb, fw, fx, fW, c.B, c.IC, c.OC);
    GRAD_CMP_F("linear out", fy, c.y, ny, 1e-6);
    GRAD_CMP_F("linear dx", fdx, c.dx, nx, 1e-6);
    GRAD_CMP_F("linear dW", fdW, c.dW, nW, 1e-6);
    GRAD_CMP_F("linear db", fdb, c.db, c.OC, 1e-6);
    /* Backward accumulates: a second call doubles the gradients. */
    nn_linear_backward(NULL, fdx, fdW, fdb, fw, fx, fW, c.B, c.IC, c.OC);
    for (size_t i = 0; i < nW; i++) c.dW[i] *= 2;
    GRAD_CMP_F("linear dW accumulates", fdW, c.dW, nW, 1e-6);
    free(fx), free(fW), free(fb), free(fw), free(fy), free(fdx), free(fdW), free(fdb);
    free(c.x), free(c.W), free(c.b), free(c.w), free(c.y), free(c.dx), free(c.dW), free(c.db);
}

typedef struct conv_ctx {
    int B, IC, OC, T, K, transposed;
    double *x, *W, *b, *w, *y, *dx, *dW, *db;
} conv_ctx;

static size_t conv_nw(const conv_ctx *c) { return (size_t)c->OC * c->IC * c->K; }

static double conv_run(void *p, int backward)
{
    conv_ctx *c = p;
    size_t nx = (size_t)c->B * c->IC * c->T, ny = (size_t)c->B * c->OC * c->T;
    if (c->transposed) ref_convt_fwd(c->y, c->x, c->W, c->b, c->B, c->IC, c->OC, c->T, c->K);
    else ref_conv_fwd(c->y, c->x, c->W, c->b, c->B, c->IC, c->OC, c->T, c->K);
    if (backward) {
        memset(c->dx, 0, sizeof(double) * nx);
        memset(c->dW, 0, sizeof(double) * conv_nw(c));
        memset(c->db, 0, sizeof(double) * c->OC);
        if (c->transposed)
            ref_convt_bwd(c->dx, c->dW, c->db, c->w, c->x, c->W, c->B, c->IC, c->OC, c->T, c->K);
        else
            ref_conv_bwd(c->dx, c->dW, c->db, c->w, c->x, c->W, c->B, c->IC, c->OC, c->T, c->K);
    }
    return grad_dot(c->w, c->y, ny);
}

/* One conv configuration: finite differences on the reference (if small
 * enough), then the library's paths against the reference. */
static void check_conv(nn_rng *r, int B, int IC, int OC, int T, int K, int transposed, double tol)
{
    char what[96];
    snprintf(what, sizeof what, "%s B%d %d->%d T%d K%d", transposed ? "convT1d" : "conv1d", B, IC,
             OC, T, K);
    conv_ctx c = {B, IC, OC, T, K, transposed, 0, 0, 0, 0, 0, 0, 0, 0};
    size_t nx = (size_t)B * IC * T, ny = (size_t)B * OC * T, nW = conv_nw(&c);
    c.x = grad_dalloc(nx), c.W = grad_dalloc(nW), c.b = grad_dalloc(OC), c.w = grad_dalloc(ny),
    c.y = grad_dalloc(ny);
    c.dx = grad_dalloc(nx), c.dW = grad_dalloc(nW), c.db = grad_dalloc(OC);
    grad_dfill(r, c.x, nx, -1, 1), grad_dfill(r, c.W, nW, -1, 1), grad_dfill(r, c.b, OC, -1, 1);
    grad_dfill(r, c.w, ny, -1, 1);
    if (nx + nW < 2000) {
        grad_tensor ts[] = {
            {"x", c.x, c.dx, nx}, {"W", c.W, c.dW, nW}, {"b", c.b, c.db, (size_t)OC}};
        fd_check(what, conv_run, &c, ts, 3);
    }
    float *fx = grad_to_float(c.x, nx), *fW = grad_to_float(c.W, nW), *fb = grad_to_float(c.b, OC),
          *fw = grad_to_float(c.w, ny);
    conv_run(&c, 1);
    float *fy = grad_falloc(ny), *fdx = grad_falloc(nx), *fdW = grad_falloc(nW),
          *fdb = grad_falloc(OC);
    float *scratch = grad_falloc(nn_conv1d_scratch_floats(IC, OC, T, K));
    char name[160];
    if (transposed) {
        nn_conv1d_transposed_forward(NULL, fy, fx, fW, fb, B, IC, OC, T, K, scratch);
        nn_conv1d_transposed_backward(NULL, fdx, fdW, fdb, fw, fx, fW, B, IC, OC, T, K, scratch);
    } else {
        nn_conv1d_forward(NULL, fy, fx, fW, fb, B, IC, OC, T, K, scratch);
        nn_conv1d_backward(NULL, fdx, fdW, fdb, fw, fx, fW, B, IC, OC, T, K, scratch);
    }
    snprintf(name, sizeof name, "%s out", what), GRAD_CMP_F(name, fy, c.y, ny, tol);
    snprintf(name, sizeof name, "%s dx", what), GRAD_CMP_F(name, fdx, c.dx, nx, tol);
    snprintf(name, sizeof name, "%s dW", what), GRAD_CMP_F(name, fdW, c.dW, nW, tol);
    snprintf(name, sizeof name, "%s db", what), GRAD_CMP_F(name, fdb, c.db, OC, tol);
    if (!transposed) {
        /* The expanded path gives the same numbers. */
        float *wt = grad_falloc((size_t)OC * T * IC * T),
              *dwt = grad_falloc((size_t)OC * T * IC * T);
        memset(fdx, 0, sizeof(float) * nx), memset(fdW, 0, sizeof(float) * nW);
        memset(fdb, 0, sizeof(float) * OC);
        nn_conv1d_expand(wt, fW, IC, OC, T, K);
        nn_conv1d_forward_expanded(NULL, fy, fx, wt, fb, B, IC, OC, T);
        nn_conv1d_backward_expanded(NULL, fdx, fdW, fdb, dwt, fw, fx, wt, B, IC, OC, T, K);
        snprintf(name, sizeof name, "%s expanded out", what), GRAD_CMP_F(name, fy, c.y, ny, tol);
        snprintf(name, sizeof name, "%s expanded dx", what), GRAD_CMP_F(name, fdx, c.dx, nx, tol);
        snprintf(name, sizeof name, "%s expanded dW", what), GRAD_CMP_F(name, fdW, c.dW, nW, tol);
        snprintf(name, sizeof name, "%s expanded db", what), GRAD_CMP_F(name, fdb, c.db, OC, tol);
        free(wt), free(dwt);
    }
    free(scratch), free(fx), free(fW), free(fb), free(fw), free(fy), free(fdx), free(fdW), free(fdb);
    free(c.x), free(c.W), free(c.b), free(c.w), free(c.y), free(c.dx), free(c.dW), free(c.db);
}

static void test_conv(nn_rng *r)
{
    check_conv(r, 2, 3, 4, 7, 3, 0, 2e-6);
    check_conv(r, 2, 3, 2, 7, 7, 0, 2e-6);  /* kernel = window, as the PAE */
    check_conv(r, 2, 2, 3, 4, 7, 0, 2e-6);  /* kernel longer than the window */
    check_conv(r, 3, 2, 2, 9, 1, 0, 2e-6);
    check_conv(r, 2, 3, 4, 6, 3, 1, 2e-6);  /* ConvTranspose1d(3, padding 1) */
    check_conv(r, 2, 4, 3, 5, 5, 1, 2e-6);
    /* PAE-sized layers, several im2col chunks (7 samples, 3 per chunk). */
    check_conv(r, 7, 78, 26, 61, 61, 0, 5e-6);
    check_conv(r, 3, 26, 78, 61, 61, 0, 5e-6);
    /* VQ-VAE-like: 18 frames, kernel 3, transposed; then two chunks. */
    check_conv(r, 40, 64, 48, 18, 3, 1, 5e-6);
    check_conv(r, 2600, 8, 6, 18, 3, 1, 5e-6);
    check_conv(r, 2600, 6, 8, 18, 3, 0, 5e-6);
}

/* A ConvTranspose1d equals a Conv1d with flipped, transposed weights. */
static void test_convt_is_flipped_conv(nn_rng *r)
{
    int B = 3, IC = 5, OC = 4, T = 11, K = 3;
    size_t nx = (size_t)B * IC * T, ny = (size_t)B * OC * T, nW = (size_t)IC * OC * K;
    float *x = grad_falloc(nx), *W = grad_falloc(nW), *Wc = grad_falloc(nW), *b = grad_falloc(OC);
    float *y1 = grad_falloc(ny), *y2 = grad_falloc(ny);
    nn_rng_fill_uniform(r, x, nx, -1, 1), nn_rng_fill_uniform(r, W, nW, -1, 1);
    nn_rng_fill_uniform(r, b, OC, -1, 1);
    for (int i = 0; i < IC; i++)
        for (int o = 0; o < OC; o++)
            for (int k = 0; k < K; k++) Wc[(o * IC + i) * K + k] = W[(i * OC + o) * K + (K - 1 - k)];
    float *scratch = grad_falloc(nn_conv1d_scratch_floats(IC, OC, T, K));
    nn_conv1d_transposed_forward(NULL, y1, x, W, b, B, IC, OC, T, K, scratch);
    nn_conv1d_forward(NULL, y2, x, Wc, b, B, IC, OC, T, K, scratch);
    double md = 0;
    for (size_t i = 0; i < ny; i++) md = fmax(md, fabs(y1[i] - y2[i]));
    CHECK_MSG(md == 0.0, "convT1d vs conv1d with flipped weights: max diff %g", md);
    free(x), free(W), free(Wc), free(b), free(y1), free(y2), free(scratch);
}

typedef struct ln_ctx {
    int R, T;
    double *x, *a, *b, *w, *y, *dx, *da, *db;
} ln_ctx;

static double ln_run(void *p, int backward)
{
    ln_ctx *c = p;
    size_t n = (size_t)c->R * c->T;
    ref_lnv2_fwd(c->y, c->x, c->a, c->b, c->R, c->T);
    if (backward) {
        memset(c->dx, 0, sizeof(double) * n);
        memset(c->da, 0, sizeof(double) * c->T);
        memset(c->db, 0, sizeof(double) * c->T);
        ref_lnv2_bwd(c->dx, c->da, c->db, c->w, c->x, c->a, c->R, c->T);
    }
    return grad_dot(c->w, c->y, n);
}

static void test_lnv2(nn_rng *r)
{
    ln_ctx c = {.R = 6, .T = 9};
    size_t n = (size_t)c.R * c.T;
    c.x = grad_dalloc(n), c.a = grad_dalloc(c.T), c.b = grad_dalloc(c.T), c.w = grad_dalloc(n),
    c.y = grad_dalloc(n);
    c.dx = grad_dalloc(n), c.da = grad_dalloc(c.T), c.db = grad_dalloc(c.T);
    grad_dfill(r, c.x, n, -2, 2), grad_dfill(r, c.a, c.T, 0.5, 1.5), grad_dfill(r, c.b, c.T, -1, 1);
    grad_dfill(r, c.w, n, -1, 1);
    grad_tensor ts[] = {{"x", c.x, c.dx, n}, {"alpha", c.a, c.da, (size_t)c.T},
                      {"beta", c.b, c.db, (size_t)c.T}};
    fd_check("lnv2", ln_run, &c, ts, 3);
    float *fx = grad_to_float(c.x, n), *fa = grad_to_float(c.a, c.T), *fb = grad_to_float(c.b, c.T),
          *fw = grad_to_float(c.w, n);
    ln_run(&c, 1);
    float *fy = grad_falloc(n), *mean = grad_falloc(c.R), *rstd = grad_falloc(c.R),
          *fdx = grad_falloc(n), *fda = grad_falloc(c.T), *fdb = grad_falloc(c.T);
    nn_lnv2_forward(fy, mean, rstd, fx, fa, fb, c.R, c.T, PG_LNV2_EPS);
    nn_lnv2_backward(fdx, fda, fdb, fw, fx, mean, rstd, fa, c.R, c.T);
    GRAD_CMP_F("lnv2 out", fy, c.y, n, 1e-6);
    GRAD_CMP_F("lnv2 dx", fdx, c.dx, n, 1e-5);
    GRAD_CMP_F("lnv2 dalpha", fda, c.da, c.T, 1e-6);
    GRAD_CMP_F("lnv2 dbeta", fdb, c.db, c.T, 1e-6);
    free(fx), free(fa), free(fb), free(fw), free(fy), free(mean), free(rstd), free(fdx), free(fda),
        free(fdb);
    free(c.x), free(c.a), free(c.b), free(c.w), free(c.y), free(c.dx), free(c.da), free(c.db);
}

/* Element-wise activations and softmax: one context, the kind says which. */
typedef struct act_ctx {
    int kind; /* 0 ELU, 1 ReLU, 2 softmax, 3 MSE */
    int R, N;
    double *x, *t, *w, *y, *dx;
} act_ctx;

static double act_run(void *p, int backward)
{
    act_ctx *c = p;
    size_t n = (size_t)c->R * c->N;
    if (c->kind == 3) {
        double s = 0.0;
        for (size_t i = 0; i < n; i++) s += (c->x[i] - c->t[i]) * (c->x[i] - c->t[i]);
        if (backward)
            for (size_t i = 0; i < n; i++) c->dx[i] = 2.0 * (c->x[i] - c->t[i]) / n;
        return s / n;
    }
    for (int r = 0; r < c->R; r++) {
        const double *x = c->x + (size_t)r * c->N;
        double *y = c->y + (size_t)r * c->N, mx = x[0], s = 0.0;
        for (int i = 0; i < c->N; i++) {
            if (c->kind == 0) y[i] = ref_elu(x[i]);
            if (c->kind == 1) y[i] = x[i] > 0 ? x[i] : 0.0;
            if (x[i] > mx) mx = x[i];
        }
        if (c->kind == 2) {
            for (int i = 0; i < c->N; i++) s += exp(x[i] - mx);
            for (int i = 0; i < c->N; i++) y[i] = exp(x[i] - mx) / s;
        }
    }
    if (backward) {
        for (int r = 0; r < c->R; r++) {
            const double *x = c->x + (size_t)r * c->N, *y = c->y + (size_t)r * c->N,
                         *g = c->w + (size_t)r * c->N;
            double *dx = c->dx + (size_t)r * c->N;
            /* softmax: full Jacobian dy_i/dx_j = y_i (δij - y_j) */
            for (int j = 0; j < c->N; j++) {
                if (c->kind == 0) dx[j] = g[j] * ref_delu(x[j]);
                if (c->kind == 1) dx[j] = x[j] > 0 ? g[j] : 0.0;
                if (c->kind == 2) {
                    dx[j] = 0.0;
                    for (int i = 0; i < c->N; i++) dx[j] += g[i] * y[i] * ((i == j) - y[j]);
                }
            }
        }
    }
    return grad_dot(c->w, c->y, n);
}

static void test_activations(nn_rng *r)
{
    const char *names[4] = {"elu", "relu", "softmax", "mse"};
    for (int kind = 0; kind < 4; kind++) {
        act_ctx c = {kind, 4, 7, 0, 0, 0, 0, 0};
        size_t n = (size_t)c.R * c.N;
        c.x = grad_dalloc(n), c.t = grad_dalloc(n), c.w = grad_dalloc(n), c.y = grad_dalloc(n),
        c.dx = grad_dalloc(n);
        grad_dfill(r, c.x, n, -2, 2), grad_dfill(r, c.t, n, -2, 2), grad_dfill(r, c.w, n, -1, 1);
        for (size_t i = 0; i < n; i++) /* keep away from ReLU's kink */
            if (fabs(c.x[i]) < 0.05) c.x[i] = 0.5;
        grad_tensor ts[] = {{"x", c.x, c.dx, n}};
        fd_check(names[kind], act_run, &c, ts, 1);
        float *fx = grad_to_float(c.x, n), *ft = grad_to_float(c.t, n), *fw = grad_to_float(c.w, n);
        double loss = act_run(&c, 1);
        float *fy = grad_falloc(n), *fdx = grad_falloc(n);
        char nm[64];
        if (kind == 0) nn_act_elu_forward(fy, fx, n), nn_act_elu_backward(fdx, fw, fy, n);
        if (kind == 1) nn_act_relu_forward(fy, fx, n), nn_act_relu_backward(fdx, fw, fy, n);
        if (kind == 2) nn_act_softmax_forward(fy, fx, c.R, c.N), nn_act_softmax_backward(fdx, fw, fy, c.R, c.N);
        if (kind == 3) {
            float l = nn_loss_mse_forward(fx, ft, n);
            nn_loss_mse_backward(fdx, fx, ft, n, 1.0f);
            CHECK_NEAR(l, loss, 1e-6 * loss);
        } else {
            snprintf(nm, sizeof nm, "%s out", names[kind]), GRAD_CMP_F(nm, fy, c.y, n, 1e-6);
        }
        snprintf(nm, sizeof nm, "%s dx", names[kind]), GRAD_CMP_F(nm, fdx, c.dx, n, 1e-6);
        /* in place forward gives the same output */
        if (kind < 3) {
            float *ip = grad_falloc(n);
            memcpy(ip, fx, sizeof(float) * n);
            if (kind == 0) nn_act_elu_forward(ip, ip, n);
            if (kind == 1) nn_act_relu_forward(ip, ip, n);
            if (kind == 2) nn_act_softmax_forward(ip, ip, c.R, c.N);
            CHECK(memcmp(ip, fy, sizeof(float) * n) == 0);
            free(ip);
        }
        free(fx), free(ft), free(fw), free(fy), free(fdx);
        free(c.x), free(c.t), free(c.w), free(c.y), free(c.dx);
    }
}

/* Spectral parameters, phase and sinusoid, each on its own. */
typedef struct spec_ctx {
    ref_spec s;
    int N, C, mode, part; /* part 0: A,F,B; 1: phase; 2: sinusoid */
    double *z, *W, *b, *wA, *wF, *wB, *wS, *A, *F, *Bo, *S, *dz, *dW, *db;
    double *pA, *pF, *pS, *pB, *dpA, *dpF, *dpS, *dpB, *y, *wy; /* sinusoid inputs */
} spec_ctx;

static double spec_run(void *p, int backward)
{
    spec_ctx *c = p;
    int N = c->N, T = c->s.T;
    size_t nz = (size_t)N * T, L = c->mode == PG_PHASE_PER_CHANNEL ? (size_t)c->C : 1;
    if (c->part == 0) {
        ref_spectral_fwd(&c->s, c->z, N, c->A, c->F, c->Bo);
        if (backward) {
            memset(c->dz, 0, sizeof(double) * nz);
            ref_spectral_bwd(&c->s, c->z, N, c->wA, c->wF, c->wB, c->dz);
        }
        return grad_dot(c->wA, c->A, N) + grad_dot(c->wF, c->F, N) + grad_dot(c->wB, c->Bo, N);
    }
    if (c->part == 1) {
        ref_phase_fwd(&c->s, c->z, c->W, c->b, N, c->C, c->mode, c->S);
        if (backward) {
            memset(c->dz, 0, sizeof(double) * nz);
            memset(c->dW, 0, sizeof(double) * L * 2 * T);
            memset(c->db, 0, sizeof(double) * L * 2);
            ref_phase_bwd(&c->s, c->z, c->W, c->b, N, c->C, c->mode, c->wS, c->dz, c->dW, c->db);
        }
        return grad_dot(c->wS, c->S, N);
    }
    ref_sinusoid_fwd(&c->s, c->pA, c->pF, c->pS, c->pB, N, c->y);
    if (backward) {
        memset(c->dpA, 0, sizeof(double) * N), memset(c->dpF, 0, sizeof(double) * N);
        memset(c->dpS, 0, sizeof(double) * N), memset(c->dpB, 0, sizeof(double) * N);
        ref_sinusoid_bwd(&c->s, c->pA, c->pF, c->pS, N, c->wy, c->dpA, c->dpF, c->dpS, c->dpB);
    }
    return grad_dot(c->wy, c->y, nz);
}

static void check_spectral(nn_rng *r, int T, int mode)
{
    pg_err err = {0};
    spec_ctx c = {.s = {T, T / 2, 2.0}, .N = 6, .C = 3, .mode = mode};
    int N = c.N;
    size_t nz = (size_t)N * T, L = mode == PG_PHASE_PER_CHANNEL ? (size_t)c.C : 1;
    size_t nW = L * 2 * T;
    double **bufs[] = {&c.A, &c.F, &c.Bo, &c.S, &c.wA, &c.wF, &c.wB, &c.wS, &c.pA, &c.pF, &c.pS,
                       &c.pB, &c.dpA, &c.dpF, &c.dpS, &c.dpB};
    for (size_t i = 0; i < sizeof bufs / sizeof *bufs; i++) *bufs[i] = grad_dalloc(N);
    c.z = grad_dalloc(nz), c.dz = grad_dalloc(nz), c.y = grad_dalloc(nz), c.wy = grad_dalloc(nz);
    c.W = grad_dalloc(nW), c.dW = grad_dalloc(nW), c.b = grad_dalloc(L * 2),
    c.db = grad_dalloc(L * 2);
    grad_dfill(r, c.z, nz, -1, 1), grad_dfill(r, c.W, nW, -1, 1), grad_dfill(r, c.b, L * 2, -1, 1);
    grad_dfill(r, c.wA, N, -1, 1), grad_dfill(r, c.wF, N, -1, 1), grad_dfill(r, c.wB, N, -1, 1);
    grad_dfill(r, c.wS, N, -1, 1), grad_dfill(r, c.wy, nz, -1, 1);
    grad_dfill(r, c.pA, N, 0.2, 2), grad_dfill(r, c.pF, N, 0.5, 5),
        grad_dfill(r, c.pS, N, -0.5, 0.5);
    grad_dfill(r, c.pB, N, -1, 1);
    char what[64];
    snprintf(what, sizeof what, "spectral T%d", T);
    c.part = 0;
    grad_tensor t0[] = {{"z", c.z, c.dz, nz}};
    fd_check(what, spec_run, &c, t0, 1);
    snprintf(what, sizeof what, "phase T%d %s", T, mode ? "per-ch" : "shared");
    c.part = 1;
    grad_tensor t1[] = {{"z", c.z, c.dz, nz}, {"W", c.W, c.dW, nW}, {"b", c.b, c.db, L * 2}};
    fd_check(what, spec_run, &c, t1, 3);
    snprintf(what, sizeof what, "sinusoid T%d", T);
    c.part = 2;
    grad_tensor t2[] = {{"A", c.pA, c.dpA, (size_t)N}, {"F", c.pF, c.dpF, (size_t)N},
                      {"S", c.pS, c.dpS, (size_t)N}, {"B", c.pB, c.dpB, (size_t)N}};
    fd_check(what, spec_run, &c, t2, 4);

    /* The library against the reference. */
    nn_spectral s;
    CHECK(nn_spectral_init(&s, T, 2.0, &err) == 0);
    float *fz = grad_to_float(c.z, nz), *fW = grad_to_float(c.W, nW),
          *fb = grad_to_float(c.b, L * 2);
    float *fwA = grad_to_float(c.wA, N), *fwF = grad_to_float(c.wF, N),
          *fwB = grad_to_float(c.wB, N), *fwS = grad_to_float(c.wS, N),
          *fwy = grad_to_float(c.wy, nz);
    float *fpA = grad_to_float(c.pA, N), *fpF = grad_to_float(c.pF, N),
          *fpS = grad_to_float(c.pS, N), *fpB = grad_to_float(c.pB, N);
    float *A = grad_falloc(N), *F = grad_falloc(N), *Bo = grad_falloc(N), *S = grad_falloc(N),
          *v = grad_falloc(2 * N);
    float *dft = grad_falloc((size_t)N * pg_spectral_dft_width(&s)),
          *ddft = grad_falloc((size_t)N * pg_spectral_dft_width(&s));
    float *dz = grad_falloc(nz), *dW = grad_falloc(nW), *db = grad_falloc(L * 2),
          *y = grad_falloc(nz);
    float *dA = grad_falloc(N), *dF = grad_falloc(N), *dS = grad_falloc(N), *dB = grad_falloc(N);
    c.part = 0, spec_run(&c, 1);
    nn_spectral_forward(NULL, A, F, Bo, dft, fz, &s, N);
    nn_spectral_backward(NULL, dz, ddft, fwA, fwF, fwB, dft, F, &s, N);
    snprintf(what, sizeof what, "spectral T%d A", T), GRAD_CMP_F(what, A, c.A, N, 1e-6);
    snprintf(what, sizeof what, "spectral T%d F", T), GRAD_CMP_F(what, F, c.F, N, 1e-6);
    snprintf(what, sizeof what, "spectral T%d B", T), GRAD_CMP_F(what, Bo, c.Bo, N, 1e-6);
    snprintf(what, sizeof what, "spectral T%d dz", T), GRAD_CMP_F(what, dz, c.dz, nz, 1e-5);
    c.part = 1, spec_run(&c, 1);
    memset(dz, 0, sizeof(float) * nz);
    nn_spectral_phase_forward(S, v, fz, fW, fb, N, c.C, &s, mode);
    nn_spectral_phase_backward(dz, dW, db, fwS, v, fz, fW, N, c.C, &s, mode);
    snprintf(what, sizeof what, "phase T%d mode %d S", T, mode), GRAD_CMP_F(what, S, c.S, N, 1e-6);
    snprintf(what, sizeof what, "phase T%d mode %d dz", T, mode),
        GRAD_CMP_F(what, dz, c.dz, nz, 1e-5);
    snprintf(what, sizeof what, "phase T%d mode %d dW", T, mode),
        GRAD_CMP_F(what, dW, c.dW, nW, 1e-5);
    snprintf(what, sizeof what, "phase T%d mode %d db", T, mode),
        GRAD_CMP_F(what, db, c.db, L * 2, 1e-5);
    c.part = 2, spec_run(&c, 1);
    nn_spectral_sinusoid_forward(y, fpA, fpF, fpS, fpB, &s, N);
    nn_spectral_sinusoid_backward(dA, dF, dS, dB, fwy, fpA, fpF, fpS, &s, N);
    snprintf(what, sizeof what, "sinusoid T%d y", T), GRAD_CMP_F(what, y, c.y, nz, 1e-5);
    snprintf(what, sizeof what, "sinusoid T%d dA", T), GRAD_CMP_F(what, dA, c.dpA, N, 1e-5);
    snprintf(what, sizeof what, "sinusoid T%d dF", T), GRAD_CMP_F(what, dF, c.dpF, N, 1e-5);
    snprintf(what, sizeof what, "sinusoid T%d dS", T), GRAD_CMP_F(what, dS, c.dpS, N, 1e-5);
    snprintf(what, sizeof what, "sinusoid T%d dB", T), GRAD_CMP_F(what, dB, c.dpB, N, 1e-5);

    float *fl[] = {fz, fW, fb, fwA, fwF, fwB, fwS, fwy, fpA, fpF, fpS, fpB, A, F, Bo, S, v, dft,
                   ddft, dz, dW, db, y, dA, dF, dS, dB};
    for (size_t i = 0; i < sizeof fl / sizeof *fl; i++) free(fl[i]);
    for (size_t i = 0; i < sizeof bufs / sizeof *bufs; i++) free(*bufs[i]);
    free(c.z), free(c.dz), free(c.y), free(c.wy), free(c.W), free(c.dW), free(c.b), free(c.db);
    nn_spectral_free(&s);
}

static void test_spectral(nn_rng *r)
{
    check_spectral(r, 9, PG_PHASE_SHARED);
    check_spectral(r, 8, PG_PHASE_PER_CHANNEL); /* even T: the Nyquist bin is in the power */
    check_spectral(r, 61, PG_PHASE_SHARED);

    /* The reference's constants: f_k = k/2 Hz for 61 frames over 2 s,
     * τ from -1 to 1, K = 30 bins. */
    nn_spectral s;
    pg_err err = {0};
    CHECK(nn_spectral_init(&s, 61, 2.0, &err) == 0);
    CHECK(s.K == 30);
    CHECK_NEAR(s.freq[0], 0.5, 1e-6);
    CHECK_NEAR(s.freq[29], 15.0, 1e-5);
    CHECK(s.args[0] == -1.0f && s.args[60] == 1.0f && s.args[30] == 0.0f);
    /* A pure sinusoid of bin 4 (2 Hz): F = 2, A = its amplitude, B = offset. */
    float z[61], A, F, Bo, dft[62];
    for (int t = 0; t < 61; t++) z[t] = 0.7f * (float)cos(2 * M_PI * 4 * t / 61.0) + 0.25f;
    nn_spectral_forward(NULL, &A, &F, &Bo, dft, z, &s, 1);
    CHECK_NEAR(F, 2.0, 1e-5);
    CHECK_NEAR(A, 0.7, 1e-5);
    CHECK_NEAR(Bo, 0.25, 1e-6);
    /* All-zero curve: the reference's 0/0 becomes 0, and no NaN gradient. */
    float z0[61] = {0}, dz[61] = {0}, ddft[62], one = 1.0f;
    nn_spectral_forward(NULL, &A, &F, &Bo, dft, z0, &s, 1);
    CHECK(F == 0.0f && A == 0.0f && Bo == 0.0f);
    nn_spectral_backward(NULL, dz, ddft, &one, &one, &one, dft, &F, &s, 1);
    int finite = 1;
    for (int t = 0; t < 61; t++) finite &= isfinite(dz[t]) != 0;
    CHECK(finite);
    nn_spectral_free(&s);

    CHECK(nn_spectral_init(&s, 1, 2.0, &err) == -1);
    CHECK(strstr(err.msg, "window of 1 frames (expected 2..100000)") != NULL);
    CHECK(nn_spectral_init(&s, 61, 0.0, &err) == -1);
    CHECK(strstr(err.msg, "window of 0 s (expected > 0)") != NULL);
}

/* ------------------------------------------------------ the whole PAE */

typedef struct ref_pae {
    pg_pae_config cfg;
    int B;
    const double *x;
    double *prm[PG_PAE_NPARAMS], *grd[PG_PAE_NPARAMS];
    size_t psz[PG_PAE_NPARAMS];
    double A[4096], F[4096], Bo[4096], S[4096]; /* phase parameters of the last run */
} ref_pae;

enum { C1W, C1B, N1A, N1B, C2W, C2B, FCW, FCB, D1W, D1B, DN1A, DN1B, D2W, D2B };

/* Forward (and backward) of the reference PAE; returns the MSE loss. */
static double ref_pae_run(void *p, int backward)
{
    ref_pae *m = p;
    const pg_pae_config *c = &m->cfg;
    int B = m->B, C = c->in_channels, H = c->hidden_channels, P = c->phase_channels, T = c->frames,
        K = c->kernel;
    ref_spec s = {T, T / 2, c->window};
    size_t nH = (size_t)B * H * T, nP = (size_t)B * P * T, nC = (size_t)B * C * T, NP = (size_t)B * P;
    double *h1 = grad_dalloc(nH), *n1 = grad_dalloc(nH), *e1 = grad_dalloc(nH),
           *lat = grad_dalloc(nP);
    double *sig = grad_dalloc(nP), *h2 = grad_dalloc(nH), *n2 = grad_dalloc(nH),
           *e2 = grad_dalloc(nH), *out = grad_dalloc(nC);
    double **w = m->prm;
    ref_conv_fwd(h1, m->x, w[C1W], w[C1B], B, C, H, T, K);
    ref_lnv2_fwd(n1, h1, w[N1A], w[N1B], B * H, T);
    for (size_t i = 0; i < nH; i++) e1[i] = ref_elu(n1[i]);
    ref_conv_fwd(lat, e1, w[C2W], w[C2B], B, H, P, T, K);
    ref_spectral_fwd(&s, lat, (int)NP, m->A, m->F, m->Bo);
    ref_phase_fwd(&s, lat, w[FCW], w[FCB], (int)NP, P, c->phase_mode, m->S);
    ref_sinusoid_fwd(&s, m->A, m->F, m->S, m->Bo, (int)NP, sig);
    ref_conv_fwd(h2, sig, w[D1W], w[D1B], B, P, H, T, K);
    ref_lnv2_fwd(n2, h2, w[DN1A], w[DN1B], B * H, T);
    for (size_t i = 0; i < nH; i++) e2[i] = ref_elu(n2[i]);
    ref_conv_fwd(out, e2, w[D2W], w[D2B], B, H, C, T, K);
    double loss = 0.0;
    for (size_t i = 0; i < nC; i++) loss += (out[i] - m->x[i]) * (out[i] - m->x[i]) / nC;

    if (backward) {
        double **g = m->grd;
        for (int i = 0; i < PG_PAE_NPARAMS; i++) memset(g[i], 0, sizeof(double) * m->psz[i]);
        double *dout = grad_dalloc(nC), *de2 = grad_dalloc(nH), *dn2 = grad_dalloc(nH),
               *dh2 = grad_dalloc(nH);
        double *dsig = grad_dalloc(nP), *dlat = grad_dalloc(nP), *de1 = grad_dalloc(nH),
               *dn1 = grad_dalloc(nH);
        double *dh1 = grad_dalloc(nH), *dx = grad_dalloc(nC);
        double *dA = grad_dalloc(NP), *dF = grad_dalloc(NP), *dS = grad_dalloc(NP),
               *dB = grad_dalloc(NP);
        for (size_t i = 0; i < nC; i++) dout[i] = 2.0 * (out[i] - m->x[i]) / nC;
        ref_conv_bwd(de2, g[D2W], g[D2B], dout, e2, w[D2W], B, H, C, T, K);
        for (size_t i = 0; i < nH; i++) dn2[i] = de2[i] * ref_delu(n2[i]);
        ref_lnv2_bwd(dh2, g[DN1A], g[DN1B], dn2, h2, w[DN1A], B * H, T);
        ref_conv_bwd(dsig, g[D1W], g[D1B], dh2, sig, w[D1W], B, P, H, T, K);
        ref_sinusoid_bwd(&s, m->A, m->F, m->S, (int)NP, dsig, dA, dF, dS, dB);
        ref_spectral_bwd(&s, lat, (int)NP, dA, dF, dB, dlat);
        ref_phase_bwd(&s, lat, w[FCW], w[FCB], (int)NP, P, c->phase_mode, dS, dlat, g[FCW], g[FCB]);
        ref_conv_bwd(de1, g[C2W], g[C2B], dlat, e1, w[C2W], B, H, P, T, K);
        for (size_t i = 0; i < nH; i++) dn1[i] = de1[i] * ref_delu(n1[i]);
        ref_lnv2_bwd(dh1, g[N1A], g[N1B], dn1, h1, w[N1A], B * H, T);
        ref_conv_bwd(dx, g[C1W], g[C1B], dh1, m->x, w[C1W], B, C, H, T, K);
        double *fr[] = {dout, de2, dn2, dh2, dsig, dlat, de1, dn1, dh1, dx, dA, dF, dS, dB};
        for (size_t i = 0; i < sizeof fr / sizeof *fr; i++) free(fr[i]);
    }
    double *fr[] = {h1, n1, e1, lat, sig, h2, n2, e2, out};
    for (size_t i = 0; i < sizeof fr / sizeof *fr; i++) free(fr[i]);
    return loss;
}

static void check_pae(nn_rng *r, const pg_pae_config *cfg, int B, int fd, double tol)
{
    pg_err err = {0};
    pg_pae m;
    CHECK(pg_pae_init(&m, cfg, B, &err) == 0);
    pg_pae_init_params(&m, r);
    /* Norm scales and shifts away from 1/0 so their gradients are exercised. */
    for (int t = 0; t < cfg->frames; t++) {
        m.params.norm1_alpha[t] = (float)nn_rng_range(r, 0.5, 1.5);
        m.params.denorm1_alpha[t] = (float)nn_rng_range(r, 0.5, 1.5);
        m.params.norm1_beta[t] = (float)nn_rng_range(r, -0.3, 0.3);
        m.params.denorm1_beta[t] = (float)nn_rng_range(r, -0.3, 0.3);
    }
    size_t nx = (size_t)B * cfg->in_channels * cfg->frames;
    float *x = grad_falloc(nx);
    nn_rng_fill_uniform(r, x, nx, -1, 1);

    ref_pae rp;
    memset(&rp, 0, sizeof rp);
    rp.cfg = *cfg;
    rp.B = B;
    double *dx = grad_dalloc(nx);
    for (size_t i = 0; i < nx; i++) dx[i] = x[i];
    rp.x = dx;
    for (int i = 0; i < PG_PAE_NPARAMS; i++) {
        rp.psz[i] = pg_pae_param_size(&m, i);
        rp.prm[i] = grad_dalloc(rp.psz[i]);
        rp.grd[i] = grad_dalloc(rp.psz[i]);
        const float *src = pg_pae_param(&m, i, 0);
        for (size_t j = 0; j < rp.psz[i]; j++) rp.prm[i][j] = src[j];
    }
    char what[96];
    snprintf(what, sizeof what, "pae %d/%d/%d T%d K%d %s", cfg->in_channels, cfg->hidden_channels,
             cfg->phase_channels, cfg->frames, cfg->kernel, cfg->phase_mode ? "per-ch" : "shared");
    if (fd) {
        grad_tensor ts[PG_PAE_NPARAMS];
        for (int i = 0; i < PG_PAE_NPARAMS; i++)
            ts[i] = (grad_tensor){pg_pae_param_names[i], rp.prm[i], rp.grd[i], rp.psz[i]};
        fd_check(what, ref_pae_run, &rp, ts, PG_PAE_NPARAMS);
    }
    double loss = ref_pae_run(&rp, 1);

    float fl = pg_pae_forward(&m, x, B);
    pg_pae_zero_grad(&m);
    pg_pae_backward(&m);
    char nm[160];
    snprintf(nm, sizeof nm, "%s loss", what);
    double le = fabs(fl - loss) / loss;
    if (verbose) printf("  float vs double  %-34s %.2e\n", nm, le);
    CHECK_MSG(le < tol, "%s: %.9g vs %.9g", nm, fl, loss);
    size_t NP = (size_t)B * cfg->phase_channels;
    float *pa = grad_falloc(NP), *pf = grad_falloc(NP), *pb = grad_falloc(NP),
          *ps = grad_falloc(NP);
    pg_pae_phase_params(&m, pa, pf, pb, ps);
    snprintf(nm, sizeof nm, "%s A", what), GRAD_CMP_F(nm, pa, rp.A, NP, tol);
    snprintf(nm, sizeof nm, "%s F", what), GRAD_CMP_F(nm, pf, rp.F, NP, tol);
    snprintf(nm, sizeof nm, "%s B", what), GRAD_CMP_F(nm, pb, rp.Bo, NP, tol);
    snprintf(nm, sizeof nm, "%s S", what), GRAD_CMP_F(nm, ps, rp.S, NP, tol);
    double global = 0.0;
    for (int i = 0; i < PG_PAE_NPARAMS; i++)
        global = fmax(global, grad_max_abs(rp.grd[i], rp.psz[i]));
    for (int i = 0; i < PG_PAE_NPARAMS; i++) {
        snprintf(nm, sizeof nm, "%s d%s", what, pg_pae_param_names[i]);
        /* a gradient that is zero in theory is judged against the largest one */
        int zero = grad_max_abs(rp.grd[i], rp.psz[i]) < 1e-9 * global;
        GRAD_CMP_F_FLOOR(nm, pg_pae_param(&m, i, 1), rp.grd[i], rp.psz[i], tol,
                    (zero ? 1.0 : 1e-3) * global);
    }
    /* The biases of the convs that feed LN_v2 have no gradient: the
     * normalisation subtracts every row's mean, bias included. */
    CHECK(grad_max_abs(rp.grd[C1B], rp.psz[C1B]) < 1e-9 * global);
    CHECK(grad_max_abs(rp.grd[D1B], rp.psz[D1B]) < 1e-9 * global);
    /* Gradients accumulate until zeroed. */
    pg_pae_backward(&m);
    for (size_t j = 0; j < rp.psz[C1W]; j++) rp.grd[C1W][j] *= 2;
    snprintf(nm, sizeof nm, "%s accumulated dconv1", what);
    GRAD_CMP_F(nm, m.grads.conv1_w, rp.grd[C1W], rp.psz[C1W], tol);

    for (int i = 0; i < PG_PAE_NPARAMS; i++) free(rp.prm[i]), free(rp.grd[i]);
    free(pa), free(pf), free(pb), free(ps), free(dx), free(x);
    pg_pae_free(&m);
}

static void test_pae(nn_rng *r)
{
    pg_pae_config c = {4, 3, 2, 9, 9, 2.0, PG_PHASE_SHARED};
    check_pae(r, &c, 3, 1, 1e-4); /* expanded convs */
    c.phase_mode = PG_PHASE_PER_CHANNEL;
    check_pae(r, &c, 3, 1, 1e-4);
    c = (pg_pae_config){5, 3, 3, 11, 3, 1.5, PG_PHASE_SHARED};
    check_pae(r, &c, 2, 1, 1e-4); /* im2col convs, another window length */
    /* Reference sizes (no finite differences: the double reference is slow). */
    pg_pae_config_default(&c);
    check_pae(r, &c, 2, 0, 1e-4);
}

static void test_pae_errors(void)
{
    pg_err err = {0};
    pg_pae m;
    pg_pae_config c;
    struct {
        int field, value;
        const char *msg;
    } cases[] = {
        {0, 0, "pae: channels 0/26/8 (expected each in 1..4096)"},
        {1, 5000, "pae: channels 78/5000/8 (expected each in 1..4096)"},
        {2, -1, "pae: channels 78/26/-1 (expected each in 1..4096)"},
        {3, 1, "pae: 1 frames per window (expected 2..4096)"},
        {4, 60, "pae: kernel 60 (expected odd, 1..121)"},
        {4, 123, "pae: kernel 123 (expected odd, 1..121)"},
        {5, 2, "pae: phase mode 2 (expected 0 shared or 1 per channel)"},
        {6, 0, "pae: batch of 0 (expected 1..1048576)"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        pg_pae_config_default(&c);
        int batch = 4;
        int *f[] = {&c.in_channels, &c.hidden_channels, &c.phase_channels, &c.frames, &c.kernel,
                    &c.phase_mode, &batch};
        *f[cases[i].field] = cases[i].value;
        err.msg[0] = 0;
        CHECK(pg_pae_init(&m, &c, batch, &err) == -1);
        CHECK_MSG(strcmp(err.msg, cases[i].msg) == 0, "got \"%s\", want \"%s\"", err.msg,
                  cases[i].msg);
    }
    pg_pae_config_default(&c);
    c.window = -1;
    CHECK(pg_pae_init(&m, &c, 4, &err) == -1);
    CHECK(strcmp(err.msg, "pae: spectral: window of -1 s (expected > 0)") == 0);
    pg_pae_config_default(&c);
    c.in_channels = c.hidden_channels = 4096;
    c.frames = 4096;
    c.kernel = 4095;
    CHECK(pg_pae_init(&m, &c, 4, &err) == -1);
    CHECK_MSG(strstr(err.msg, "MiB of buffers for these sizes (limit 16384 MiB)") != NULL, "%s",
              err.msg);
}

/* -------------------------------------------- optimisers and schedule */

static void test_optim(void)
{
    pg_err err = {0};
    nn_optim_adam a;
    float p = 1.0f, g = 0.5f;
    /* AI4Animation AdamW, hand-computed (see the header's formula). */
    CHECK(nn_optim_adam_init(&a, 1, &err) == 0);
    nn_optim_adamw_step(&a, &p, &g, 0.1f, 0.01f);
    CHECK_NEAR(p, 0.8900000632455132, 1e-7);
    g = -0.25f;
    nn_optim_adamw_step(&a, &p, &g, 0.1f, 0.0f);
    CHECK_NEAR(p, 0.8633663743517929, 2e-7);
    CHECK(a.t == 2);
    nn_optim_adam_free(&a);
    /* With wd only (zero gradient): p·(1 - wd) exactly, lr does not scale it. */
    CHECK(nn_optim_adam_init(&a, 1, &err) == 0);
    p = 2.0f, g = 0.0f;
    nn_optim_adamw_step(&a, &p, &g, 1e3f, 0.25f);
    CHECK(p == 1.5f);
    nn_optim_adam_free(&a);
    /* torch.optim.Adam */
    CHECK(nn_optim_adam_init(&a, 1, &err) == 0);
    p = 1.0f, g = 0.5f;
    nn_optim_adam_step(&a, &p, &g, 0.1f);
    CHECK_NEAR(p, 0.900000002, 1e-7);
    g = -0.25f;
    nn_optim_adam_step(&a, &p, &g, 0.1f);
    CHECK_NEAR(p, 0.8733662987078463, 2e-7);
    nn_optim_adam_free(&a);

    /* The schedule: 1000 samples, batch 100 → 10 batches per epoch, first
     * period 10 epochs, ×2; lr 1e-7..1e-4, wd 1e-4·η·√(100/(1000·T)).
     * Expected values from the formulas in double with the batch fraction
     * j/10 taken from float32 linspace, as the reference's torch.linspace. */
    nn_optim_cosine_wr s;
    CHECK(nn_optim_cosine_wr_init(&s, 1e-4, 1e-7, 1e-4, 100, 1000, 10, 2, &err) == 0);
    CHECK(s.batches == 10);
    struct {
        int e, j;
        double lr, wd;
    } want[] = {
        {0, 0, 1e-4, 1e-5},
        {5, 0, 5.0050000000000004e-05, 5e-06},
        {2, 5, 8.536998372026805e-05, 8.535533905932739e-06},
        {9, 9, 1.2464732148349426e-07, 2.4671993476971247e-09},
        {10, 0, 1e-7, 0.0},                                    /* restart batch: η = 0 */
        {10, 5, 9.984602081996975e-05, 7.060168940758274e-06}, /* new period 20 */
        {29, 3, 4.016502647499828e-07, 2.1351246021164186e-08},
        {30, 0, 1e-7, 0.0},
        {30, 1, 9.999845942431134e-05, 4.999922894109677e-06}, /* period 40 */
    };
    for (size_t i = 0; i < sizeof want / sizeof *want; i++) {
        double lr, wd;
        nn_optim_cosine_wr_at(&s, want[i].e, want[i].j, &lr, &wd);
        CHECK_MSG(fabs(lr - want[i].lr) <= 1e-9 * want[i].lr,
                  "epoch %d batch %d: lr %.12g want %.12g", want[i].e, want[i].j, lr, want[i].lr);
        CHECK_MSG(fabs(wd - want[i].wd) <= 1e-9 * want[i].wd + 1e-20,
                  "epoch %d batch %d: wd %.12g want %.12g", want[i].e, want[i].j, wd, want[i].wd);
    }
    /* 1050 samples: 11 batches, the last one short; fraction j/11. */
    CHECK(nn_optim_cosine_wr_init(&s, 1e-4, 1e-7, 1e-4, 100, 1050, 10, 2, &err) == 0);
    CHECK(s.batches == 11);
    double lr, wd;
    nn_optim_cosine_wr_at(&s, 1, 3, &lr, &wd);
    CHECK(fabs(lr - 9.606012642343724e-05) <= 1e-9 * lr);
    CHECK(fabs(wd - 9.374123561239528e-06) <= 1e-9 * wd);

    CHECK(nn_optim_cosine_wr_init(&s, 1e-4, 1e-7, 1e-4, 0, 1000, 10, 2, &err) == -1);
    CHECK(strcmp(err.msg, "schedule: batch 0 and samples 1000 (expected both >= 1)") == 0);
    CHECK(nn_optim_cosine_wr_init(&s, 1e-4, 1e-7, 1e-4, 100, 1000, 0, 2, &err) == -1);
    CHECK(strcmp(err.msg, "schedule: restart period 0 x 2 (expected period >= 1, factor >= 1)") == 0);
    CHECK(nn_optim_cosine_wr_init(&s, 1e-8, 1e-7, 1e-4, 100, 1000, 10, 2, &err) == -1);
    CHECK(strcmp(err.msg, "schedule: lr 1e-07..1e-08, wd 0.0001 (expected 0 <= min <= max, wd >= 0)") == 0);
}

/* ------------------------------------------------- rng and dropout */

static void test_rng_dropout(void)
{
    nn_rng a, b;
    nn_rng_seed(&a, 42), nn_rng_seed(&b, 42);
    int same = 1;
    for (int i = 0; i < 1000; i++) same &= nn_rng_u64(&a) == nn_rng_u64(&b);
    CHECK(same);
    nn_rng_seed(&b, 43);
    CHECK(nn_rng_u64(&a) != nn_rng_u64(&b));
    /* uniform and normal moments, below's range, shuffle is a permutation */
    double s = 0, s2 = 0, n1 = 0, n2 = 0;
    int inrange = 1, N = 200000;
    for (int i = 0; i < N; i++) {
        double u = nn_rng_uniform(&a), z = nn_rng_normal(&a);
        inrange &= u >= 0.0 && u < 1.0 && nn_rng_below(&a, 7) < 7;
        s += u, s2 += u * u, n1 += z, n2 += z * z;
    }
    CHECK(inrange);
    CHECK_NEAR(s / N, 0.5, 0.005);
    CHECK_NEAR(s2 / N - (s / N) * (s / N), 1.0 / 12, 0.002);
    CHECK_NEAR(n1 / N, 0.0, 0.01);
    CHECK_NEAR(n2 / N, 1.0, 0.01);
    int perm[100], seen[100] = {0};
    for (int i = 0; i < 100; i++) perm[i] = i;
    nn_rng_shuffle_int(&a, perm, 100);
    int ok = 1, moved = 0;
    for (int i = 0; i < 100; i++) seen[perm[i]]++, moved += perm[i] != i;
    for (int i = 0; i < 100; i++) ok &= seen[i] == 1;
    CHECK(ok && moved > 50);

    /* Dropout: same seed → same mask; keep rate 1 - p; scale 1/(1-p). */
    size_t n = 100000;
    float *x = grad_falloc(n), *y1 = grad_falloc(n), *y2 = grad_falloc(n), *m1 = grad_falloc(n),
          *m2 = grad_falloc(n);
    for (size_t i = 0; i < n; i++) x[i] = 1.0f + (float)(i % 7);
    nn_rng_seed(&a, 7), nn_rng_seed(&b, 7);
    nn_dropout_forward(y1, m1, x, n, 0.3f, 1, &a);
    nn_dropout_forward(y2, m2, x, n, 0.3f, 1, &b);
    CHECK(memcmp(m1, m2, sizeof(float) * n) == 0 && memcmp(y1, y2, sizeof(float) * n) == 0);
    size_t kept = 0;
    int scaled = 1;
    for (size_t i = 0; i < n; i++) {
        if (m1[i] != 0.0f) kept++, scaled &= m1[i] == 1.0f / 0.7f && y1[i] == x[i] * m1[i];
        else scaled &= y1[i] == 0.0f;
    }
    CHECK(scaled);
    CHECK_NEAR((double)kept / n, 0.7, 0.01);
    nn_dropout_forward(y2, m2, x, n, 0.3f, 1, &b); /* the stream moved on: another mask */
    CHECK(memcmp(m1, m2, sizeof(float) * n) != 0);
    float *d = grad_falloc(n), *g = grad_falloc(n);
    for (size_t i = 0; i < n; i++) g[i] = 0.5f;
    nn_dropout_backward(d, g, m1, n, 1);
    int okb = 1;
    for (size_t i = 0; i < n; i++) okb &= d[i] == 0.5f * m1[i];
    CHECK(okb);
    /* inference: identity, rng untouched */
    nn_rng before = a;
    nn_dropout_forward(y1, m1, x, n, 0.3f, 0, &a);
    CHECK(memcmp(y1, x, sizeof(float) * n) == 0);
    CHECK(memcmp(&before, &a, sizeof a) == 0);
    free(x), free(y1), free(y2), free(m1), free(m2), free(d), free(g);
}

/* ------------------------------------------- reproducible training */

static void train_losses(int threads, float *losses, int steps)
{
    openblas_set_num_threads(threads);
    pg_err err = {0};
    pg_pae_config c;
    pg_pae_config_default(&c);
    int B = 16;
    pg_pae m;
    nn_optim_adam opt;
    nn_optim_cosine_wr sch;
    nn_rng r;
    nn_rng_seed(&r, 1234);
    CHECK(pg_pae_init(&m, &c, B, &err) == 0);
    CHECK(nn_optim_adam_init(&opt, m.n_params, &err) == 0);
    CHECK(nn_optim_cosine_wr_init(&sch, 1e-4, 1e-7, 1e-4, B, B * steps, 10, 2, &err) == 0);
    pg_pae_init_params(&m, &r);
    size_t nx = (size_t)B * c.in_channels * c.frames;
    float *x = grad_falloc(nx);
    for (int s = 0; s < steps; s++) {
        nn_rng_fill_uniform(&r, x, nx, -1, 1);
        losses[s] = pg_pae_forward(&m, x, B);
        pg_pae_zero_grad(&m);
        pg_pae_backward(&m);
        double lr, wd;
        nn_optim_cosine_wr_at(&sch, 0, s, &lr, &wd);
        nn_optim_adamw_step(&opt, m.params_mem, m.grads_mem, (float)lr, (float)wd);
    }
    free(x);
    nn_optim_adam_free(&opt);
    pg_pae_free(&m);
}

static void test_reproducible(void)
{
    enum { STEPS = 4 };
    for (int th = 1; th <= 2; th++) {
        float a[STEPS], b[STEPS];
        train_losses(th, a, STEPS);
        train_losses(th, b, STEPS);
        int finite = 1;
        for (int s = 0; s < STEPS; s++) finite &= isfinite(a[s]) != 0;
        CHECK(finite);
        CHECK_MSG(memcmp(a, b, sizeof a) == 0,
                  "%d thread(s): losses differ between two runs with the same seed: %.9g vs %.9g",
                  th, a[STEPS - 1], b[STEPS - 1]);
        if (verbose)
            printf("  %d thread(s): losses %.6g %.6g %.6g %.6g\n", th, a[0], a[1], a[2], a[3]);
    }
    openblas_set_num_threads(1);
}

int main(void)
{
    verbose = grad_verbose();
    openblas_set_num_threads(1);
    nn_rng r;
    nn_rng_seed(&r, 20230801);
    test_linear(&r);
    test_conv(&r);
    test_convt_is_flipped_conv(&r);
    test_lnv2(&r);
    test_activations(&r);
    test_spectral(&r);
    test_pae(&r);
    test_pae_errors();
    test_optim();
    test_rng_dropout();
    test_reproducible();
    printf("test_nn_grad: worst finite-difference relative error %.2e (tolerance %.0e)\n",
           worst_fd, FD_TOL);
    return check_report("test_nn_grad");
}
