/* test_vqvae_grad: the VQ-VAE model checked against a naive double
 * reference, central finite differences and hand-computed values.
 *
 * 1. Gradients. The loss has a piecewise-constant nearest-code choice and
 *    stop-gradients, so it is checked through its surrogate: at the base
 *    point the code indices, sg(z_q), sg(z) and the straight-through offset
 *    Δ = z_q − z are frozen, and
 *      S = mean((dec(z + Δ) − x)²) + mean((z_q⁰ − z)²) + β·mean((E[idx] − z⁰)²)
 *    is differentiated by finite differences in double. Its gradient at the
 *    base point is exactly what the straight-through estimator computes, so
 *    the double reference's backward is checked against it (relative error
 *    < 1e-6), then the library's float32 forward and backward against the
 *    double reference (< 1e-4, norm-relative) — encoder, decoder (transposed
 *    convolutions) and codebook gradients alike.
 * 2. The nearest-code search (sgemm distances) against a naive search in
 *    double, with disabled codes and ties.
 * 3. The EMA update against hand-worked numbers; the loss of a training
 *    forward uses the codebook before the update.
 * 4. Re-initialisation of unused codes, with and without fresh EMA
 *    statistics (the deviation and the reference), and the usage counts.
 * 5. Initialisation bounds, config errors, Adam without the codebook,
 *    reproducible training.
 * Set NN_GRAD_VERBOSE=1 to print every measured error. */
#include "check.h"
#include "grad.h"
#include "nn/nn_optim.h"
#include "nn/nn_rng.h"
#include "models/vqvae/pg_vqvae.h"

#include <cblas.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FD_TOL 1e-6
#define FD_H 1e-5
#define F32_TOL 1e-4

static int verbose;
static double worst_fd, worst_f32;

static void cmp_f(const char *what, const float *got, const double *want, size_t n, double floor)
{
    double e = grad_rel_err_f(got, want, n, floor);
    if (e > worst_f32 || isnan(e)) worst_f32 = e;
    if (verbose) printf("  float vs double  %-28s %.2e\n", what, e);
    CHECK_MSG(e < F32_TOL, "%s: float32 vs double reference: relative error %.3e >= %.0e", what, e,
              F32_TOL);
}

/* ------------------------------------------------ naive double reference */

/* Conv1d (transposed = 0, W [OC][IC][K]: y[o][t] += W·x[i][t+k-P]) or
 * ConvTranspose1d (transposed = 1, W [IC][OC][K]: x[i][t] adds W·x to
 * y[o][t+k-P]), by the definition. */
static void ref_conv(double *y, const double *x, const double *W, const double *b, int B, int IC,
                     int OC, int T, int K, int transposed)
{
    int P = (K - 1) / 2;
    for (int n = 0; n < B; n++)
        for (int o = 0; o < OC; o++)
            for (int t = 0; t < T; t++) y[((size_t)n * OC + o) * T + t] = b[o];
    for (int n = 0; n < B; n++)
        for (int i = 0; i < IC; i++)
            for (int o = 0; o < OC; o++)
                for (int k = 0; k < K; k++)
                    for (int t = 0; t < T; t++) {
                        int u = transposed ? t + k - P : t - (k - P); /* output frame */
                        if (u < 0 || u >= T) continue;
                        double w = transposed ? W[((size_t)i * OC + o) * K + k]
                                              : W[((size_t)o * IC + i) * K + k];
                        y[((size_t)n * OC + o) * T + u] += w * x[((size_t)n * IC + i) * T + t];
                    }
}

static void ref_conv_bwd(double *dx, double *dW, double *db, const double *dy, const double *x,
                         const double *W, int B, int IC, int OC, int T, int K, int transposed)
{
    int P = (K - 1) / 2;
    for (int n = 0; n < B; n++)
        for (int o = 0; o < OC; o++)
            for (int t = 0; t < T; t++) db[o] += dy[((size_t)n * OC + o) * T + t];
    for (int n = 0; n < B; n++)
        for (int i = 0; i < IC; i++)
            for (int o = 0; o < OC; o++)
                for (int k = 0; k < K; k++)
                    for (int t = 0; t < T; t++) {
                        int u = transposed ? t + k - P : t - (k - P);
                        if (u < 0 || u >= T) continue;
                        size_t wi = transposed ? ((size_t)i * OC + o) * K + k
                                               : ((size_t)o * IC + i) * K + k;
                        size_t xi = ((size_t)n * IC + i) * T + t;
                        double g = dy[((size_t)n * OC + o) * T + u];
                        dW[wi] += g * x[xi];
                        if (dx) dx[xi] += g * W[wi];
                    }
}

/* ReLU in place; returns the smallest |pre-activation| (distance to the kink). */
static double ref_relu(double *x, size_t n)
{
    double m = INFINITY;
    for (size_t i = 0; i < n; i++) {
        m = fmin(m, fabs(x[i]));
        if (x[i] < 0) x[i] = 0;
    }
    return m;
}

static void ref_relu_bwd(double *d, const double *y, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!(y[i] > 0)) d[i] = 0;
}

/* The double VQ-VAE. freeze = 0: choose the codes and record the frozen
 * quantities; freeze = 1: use them (the surrogate S of the header). */
typedef struct ref_vq {
    pg_vqvae_config c;
    int B;
    const double *x;
    double *prm[PG_VQVAE_NPARAMS], *grd[PG_VQVAE_NPARAMS];
    size_t psz[PG_VQVAE_NPARAMS];
    int freeze;
    int idx[64];
    double zq0[512], z0[512], delta[512];
    double z[512], out[4096], kink, recon, q;
} ref_vq;

static double ref_vq_run(void *p, int backward)
{
    ref_vq *m = p;
    const pg_vqvae_config *c = &m->c;
    int B = m->B, C = c->in_channels, T = c->frames, H = c->hidden, K = c->kernel, D = c->dim,
        N = c->codes;
    size_t nH = (size_t)B * H * T, nC = (size_t)B * C * T, nD = (size_t)B * D;
    double **w = m->prm;
    double *h[4], *g[3], *dfc = grad_dalloc(nH), *zst = grad_dalloc(nD);
    for (int l = 0; l < 4; l++) h[l] = grad_dalloc(nH);
    for (int l = 0; l < 3; l++) g[l] = grad_dalloc(nH);
    m->kink = INFINITY;
    for (int l = 0; l < 4; l++) {
        ref_conv(h[l], l ? h[l - 1] : m->x, w[2 * l], w[2 * l + 1], B, l ? H : C, H, T, K, 0);
        m->kink = fmin(m->kink, ref_relu(h[l], nH));
    }
    grad_ref_linear_fwd(m->z, h[3], w[8], w[9], B, H * T, D);
    const double *E = w[20];
    if (!m->freeze) {
        for (int b = 0; b < B; b++) {
            int best = 0;
            double bd = INFINITY;
            for (int k = 0; k < N; k++) {
                double dd = 0;
                for (int j = 0; j < D; j++) {
                    double e = m->z[b * D + j] - E[(size_t)k * D + j];
                    dd += e * e;
                }
                if (dd < bd) bd = dd, best = k;
            }
            m->idx[b] = best;
            for (int j = 0; j < D; j++) {
                m->zq0[b * D + j] = E[(size_t)best * D + j];
                m->z0[b * D + j] = m->z[b * D + j];
                m->delta[b * D + j] = m->zq0[b * D + j] - m->z[b * D + j];
            }
        }
    }
    double qc = 0, qb = 0;
    for (int b = 0; b < B; b++)
        for (int j = 0; j < D; j++) {
            size_t i = (size_t)b * D + j;
            double zq = E[(size_t)m->idx[b] * D + j];
            zst[i] = m->z[i] + m->delta[i];
            qc += (m->zq0[i] - m->z[i]) * (m->zq0[i] - m->z[i]);
            qb += (zq - m->z0[i]) * (zq - m->z0[i]);
        }
    qc /= (double)nD, qb /= (double)nD;
    grad_ref_linear_fwd(dfc, zst, w[10], w[11], B, D, H * T);
    for (int l = 0; l < 4; l++) {
        double *out = l < 3 ? g[l] : m->out;
        ref_conv(out, l ? g[l - 1] : dfc, w[12 + 2 * l], w[13 + 2 * l], B, H, l < 3 ? H : C, T,
                 K, 1);
        if (l < 3) m->kink = fmin(m->kink, ref_relu(out, nH));
    }
    double recon = 0;
    for (size_t i = 0; i < nC; i++) recon += (m->out[i] - m->x[i]) * (m->out[i] - m->x[i]);
    recon /= (double)nC;
    m->recon = recon, m->q = qc;
    double loss = recon + qc + c->beta * qb;

    if (backward) {
        double **gr = m->grd;
        for (int i = 0; i < PG_VQVAE_NPARAMS; i++) memset(gr[i], 0, sizeof(double) * m->psz[i]);
        double *dout = grad_dalloc(nC), *dg[3], *ddfc = grad_dalloc(nH), *dzst = grad_dalloc(nD),
               *dz = grad_dalloc(nD), *dh[4];
        for (int l = 0; l < 3; l++) dg[l] = grad_dalloc(nH);
        for (int l = 0; l < 4; l++) dh[l] = grad_dalloc(nH);
        for (size_t i = 0; i < nC; i++) dout[i] = 2.0 * (m->out[i] - m->x[i]) / (double)nC;
        for (int l = 3; l >= 0; l--) {
            double *dy = l == 3 ? dout : dg[l];
            if (l < 3) ref_relu_bwd(dy, g[l], nH);
            ref_conv_bwd(l ? dg[l - 1] : ddfc, gr[12 + 2 * l], gr[13 + 2 * l], dy,
                         l ? g[l - 1] : dfc, w[12 + 2 * l], B, H, l < 3 ? H : C, T, K, 1);
        }
        grad_ref_linear_bwd(dzst, gr[10], gr[11], ddfc, zst, w[10], B, D, H * T);
        for (int b = 0; b < B; b++)
            for (int j = 0; j < D; j++) {
                size_t i = (size_t)b * D + j;
                double zq = E[(size_t)m->idx[b] * D + j];
                dz[i] = dzst[i] - 2.0 * (m->zq0[i] - m->z[i]) / (double)nD;
                gr[20][(size_t)m->idx[b] * D + j] += c->beta * 2.0 * (zq - m->z0[i]) / (double)nD;
            }
        grad_ref_linear_bwd(dh[3], gr[8], gr[9], dz, h[3], w[8], B, H * T, D);
        for (int l = 3; l >= 0; l--) {
            ref_relu_bwd(dh[l], h[l], nH);
            ref_conv_bwd(l ? dh[l - 1] : NULL, gr[2 * l], gr[2 * l + 1], dh[l],
                         l ? h[l - 1] : m->x, w[2 * l], B, l ? H : C, H, T, K, 0);
        }
        free(dout), free(ddfc), free(dzst), free(dz);
        for (int l = 0; l < 3; l++) free(dg[l]);
        for (int l = 0; l < 4; l++) free(dh[l]);
    }
    for (int l = 0; l < 4; l++) free(h[l]);
    for (int l = 0; l < 3; l++) free(g[l]);
    free(dfc), free(zst);
    return loss;
}

/* Central differences of the surrogate for every parameter; errors per tensor. */
static void fd_check(ref_vq *m)
{
    grad_tensor ts[PG_VQVAE_NPARAMS];
    for (int k = 0; k < PG_VQVAE_NPARAMS; k++)
        ts[k] = (grad_tensor){pg_vqvae_param_names[k], m->prm[k], m->grd[k], m->psz[k]};
    double errs[PG_VQVAE_NPARAMS];
    int zero[PG_VQVAE_NPARAMS];
    double w = grad_fd_errors(ref_vq_run, m, ts, PG_VQVAE_NPARAMS, FD_H, errs, zero);
    if (w > worst_fd || isnan(w)) worst_fd = w;
    for (int k = 0; k < PG_VQVAE_NPARAMS; k++) {
        if (verbose) printf("  finite diff      %-28s %.2e\n", ts[k].name, errs[k]);
        CHECK_MSG(errs[k] < FD_TOL, "d/d%s: analytic vs finite differences: relative error %.3e",
                  ts[k].name, errs[k]);
    }
}

/* ------------------------------------------------------------ gradients */

static void check_model(nn_rng *r, const pg_vqvae_config *cfg, int B, double code_scale, int fd)
{
    pg_err err = {0};
    pg_vqvae m;
    CHECK(pg_vqvae_init(&m, cfg, B, &err) == 0);
    pg_vqvae_init_params(&m, r);
    size_t N = (size_t)cfg->codes, D = (size_t)cfg->dim;
    /* codes spread like the encoder's outputs, so the choice has clear margins */
    if (code_scale > 0) {
        nn_rng_fill_uniform(r, m.params.codebook, N * D, (float)-code_scale, (float)code_scale);
        pg_vqvae_ema_from_codebook(&m);
    }
    size_t nx = (size_t)B * cfg->in_channels * cfg->frames;
    float *x = grad_falloc(nx);
    ref_vq rv;
    memset(&rv, 0, sizeof rv);
    rv.c = *cfg;
    rv.B = B;
    double *dx = grad_dalloc(nx);
    rv.x = dx;
    for (int i = 0; i < PG_VQVAE_NPARAMS; i++) {
        rv.psz[i] = pg_vqvae_param_size(&m, i);
        rv.prm[i] = grad_dalloc(rv.psz[i]);
        rv.grd[i] = grad_dalloc(rv.psz[i]);
        const float *src = pg_vqvae_param(&m, i, 0);
        for (size_t j = 0; j < rv.psz[i]; j++) rv.prm[i][j] = src[j];
    }
    /* inputs whose ReLUs all stay clear of the kink under the perturbations
     * (a perturbation of FD_H moves a pre-activation by about that much) */
    for (int attempt = 0; attempt < (fd ? 50 : 1); attempt++) {
        nn_rng_fill_uniform(r, x, nx, -1, 1);
        for (size_t i = 0; i < nx; i++) dx[i] = x[i];
        rv.freeze = 0;
        ref_vq_run(&rv, 0);
        if (rv.kink > 20 * FD_H) break;
    }
    if (fd)
        CHECK_MSG(rv.kink > 20 * FD_H, "no input kept the ReLUs away from their kink (%.2e)",
                  rv.kink);
    rv.freeze = 1;
    char what[96];
    snprintf(what, sizeof what, "vqvae C%d T%d H%d K%d N%zu D%zu B%d", cfg->in_channels,
             cfg->frames, cfg->hidden, cfg->kernel, N, D, B);
    if (verbose) printf(" %s\n", what);
    if (fd) fd_check(&rv);
    double loss = ref_vq_run(&rv, 1);

    float fl = pg_vqvae_forward(&m, x, B, 0);
    int same_idx = 1;
    for (int b = 0; b < B; b++) same_idx &= m.idx[b] == rv.idx[b];
    CHECK_MSG(same_idx, "%s: float and double choose different codes", what);
    double le = fabs(fl - loss) / loss;
    if (verbose) printf("  float vs double  %-28s %.2e\n", "loss", le);
    CHECK_MSG(le < F32_TOL, "%s: loss %.9g vs %.9g", what, fl, loss);
    CHECK_MSG(fabs(m.recon - rv.recon) < F32_TOL * rv.recon, "%s: recon %.9g vs %.9g", what,
              m.recon, rv.recon);
    CHECK_MSG(fabs(m.qloss - (1 + cfg->beta) * rv.q) < F32_TOL * (1 + cfg->beta) * rv.q + 1e-12,
              "%s: qloss %.9g vs %.9g", what, m.qloss, (1 + cfg->beta) * rv.q);
    cmp_f("z", m.acts.z, rv.z, (size_t)B * D, 0);
    cmp_f("out", m.acts.out, rv.out, nx, 0);
    pg_vqvae_zero_grad(&m);
    pg_vqvae_backward(&m);
    double global = 0;
    for (int i = 0; i < PG_VQVAE_NPARAMS; i++)
        global = fmax(global, grad_max_abs(rv.grd[i], rv.psz[i]));
    for (int i = 0; i < PG_VQVAE_NPARAMS; i++) {
        char nm[64];
        snprintf(nm, sizeof nm, "d%s", pg_vqvae_param_names[i]);
        cmp_f(nm, pg_vqvae_param(&m, i, 1), rv.grd[i], rv.psz[i], 1e-3 * global);
    }
    /* Only the chosen codes have a gradient. */
    int stray = 0;
    for (size_t k = 0; k < N; k++) {
        int chosen = 0;
        for (int b = 0; b < B; b++) chosen |= m.idx[b] == (int)k;
        for (size_t j = 0; j < D && !chosen; j++) stray |= m.grads.codebook[k * D + j] != 0;
    }
    CHECK_MSG(!stray, "%s: a code nobody chose has a gradient", what);
    /* Gradients accumulate until zeroed. */
    pg_vqvae_backward(&m);
    for (size_t j = 0; j < rv.psz[0]; j++) rv.grd[0][j] *= 2;
    cmp_f("accumulated dencoder.conv1", m.grads.enc_w[0], rv.grd[0], rv.psz[0], 0);

    for (int i = 0; i < PG_VQVAE_NPARAMS; i++) free(rv.prm[i]), free(rv.grd[i]);
    free(dx), free(x);
    pg_vqvae_free(&m);
}

static pg_vqvae_config small_config(int C, int T, int H, int K, int N, int D)
{
    pg_vqvae_config c;
    pg_vqvae_config_default(&c);
    c.in_channels = C, c.frames = T, c.hidden = H, c.kernel = K, c.codes = N, c.dim = D;
    return c;
}

static void test_gradients(nn_rng *r)
{
    pg_vqvae_config c = small_config(3, 5, 4, 3, 6, 3);
    check_model(r, &c, 4, 0.3, 1);
    c = small_config(2, 4, 3, 1, 5, 2); /* kernel 1 */
    c.beta = 0.7;
    check_model(r, &c, 3, 0.3, 1);
    c = small_config(4, 7, 5, 5, 9, 4); /* kernel 5, more samples than codes */
    check_model(r, &c, 12, 0.3, 1);
    /* the reference's sizes, without finite differences (the double reference is slow),
     * and the true initial codebook (tiny codes) */
    pg_vqvae_config_default(&c);
    check_model(r, &c, 2, 0, 0);
}

/* ------------------------------------------------------- nearest code */

static void test_nearest(nn_rng *r)
{
    pg_err err = {0};
    pg_vqvae_config c = small_config(2, 3, 2, 1, 64, 8);
    enum { B = 50 };
    pg_vqvae m;
    CHECK(pg_vqvae_init(&m, &c, B, &err) == 0);
    nn_rng_fill_uniform(r, m.params.codebook, 64 * 8, -1, 1);
    for (int j = 0; j < 8; j++) m.params.codebook[20 * 8 + j] = m.params.codebook[7 * 8 + j];
    for (int k = 40; k < 64; k += 3) m.disabled[k] = 1;
    float z[B * 8];
    nn_rng_fill_uniform(r, z, sizeof z / sizeof *z, -1, 1);
    for (int j = 0; j < 8; j++) z[3 * 8 + j] = m.params.codebook[7 * 8 + j]; /* a tie: 7 and 20 */
    for (int j = 0; j < 8; j++) z[4 * 8 + j] = m.params.codebook[43 * 8 + j]; /* a disabled code */
    int idx[B];
    pg_vqvae_nearest(&m, z, B, idx);
    int agree = 0, valid = 1, close = 1;
    for (int b = 0; b < B; b++) {
        int best = -1;
        double bd = INFINITY, chosen = 0;
        for (int k = 0; k < 64; k++) {
            double d = 0;
            for (int j = 0; j < 8; j++) {
                double e = (double)z[b * 8 + j] - m.params.codebook[k * 8 + j];
                d += e * e;
            }
            if (k == idx[b]) chosen = d;
            if (!m.disabled[k] && d < bd) bd = d, best = k;
        }
        agree += idx[b] == best;
        valid &= idx[b] >= 0 && idx[b] < 64 && !m.disabled[idx[b]];
        close &= chosen <= bd + 1e-5 * (1 + bd);
    }
    CHECK_MSG(valid, "nearest: a disabled or out-of-range code was chosen");
    CHECK_MSG(close, "nearest: a chosen code is farther than the naive nearest");
    CHECK_MSG(agree == B, "nearest: %d of %d samples agree with the naive search", agree, B);
    CHECK_MSG(idx[3] == 7, "nearest: a tie goes to the lower index (got %d)", idx[3]);
    CHECK_MSG(idx[4] != 43, "nearest: disabled code 43 chosen");
    pg_vqvae_free(&m);
}

/* --------------------------------------------------------------- EMA */

static void test_ema(void)
{
    pg_err err = {0};
    pg_vqvae_config c = small_config(1, 1, 1, 1, 2, 1);
    c.decay = 0.5, c.epsilon = 0.1;
    pg_vqvae m;
    CHECK(pg_vqvae_init(&m, &c, 3, &err) == 0);
    m.params.codebook[0] = 1, m.params.codebook[1] = 3;
    pg_vqvae_ema_from_codebook(&m);
    CHECK(m.ema_w[0] == 1 && m.ema_w[1] == 3 && m.ema_size[0] == 0 && m.ema_size[1] == 0);
    /* z = 2, 4 → code 0; z = 5 → code 1: counts 2, 1, sums 6, 5.
     * size = 0.5·0 + 0.5·(2, 1) = (1, 0.5); n = 1.5;
     * size = (size + 0.1) / (1.5 + 2·0.1) · 1.5 = (1.65, 0.9) / 1.7;
     * sum  = 0.5·(1, 3) + 0.5·(6, 5) = (3.5, 4); codebook = sum / size. */
    float z1[3] = {2, 4, 5};
    int i1[3] = {0, 0, 1};
    pg_vqvae_ema_update(&m, z1, i1, 3);
    CHECK_NEAR(m.ema_size[0], 1.65 / 1.7, 1e-6);
    CHECK_NEAR(m.ema_size[1], 0.9 / 1.7, 1e-6);
    CHECK_NEAR(m.ema_w[0], 3.5, 1e-6);
    CHECK_NEAR(m.ema_w[1], 4.0, 1e-6);
    CHECK_NEAR(m.params.codebook[0], 3.5 * 1.7 / 1.65, 1e-5);
    CHECK_NEAR(m.params.codebook[1], 4.0 * 1.7 / 0.9, 1e-5);
    /* z = 3 → code 1: size = 0.5·(0.970588, 0.529412) + 0.5·(0, 1) = (0.485294, 0.764706),
     * n = 1.25, size = (size + 0.1) / 1.45 · 1.25; sum = 0.5·(3.5, 4) + 0.5·(0, 3). */
    float z2[1] = {3};
    int i2[1] = {1};
    pg_vqvae_ema_update(&m, z2, i2, 1);
    double s0 = (0.5 * 1.65 / 1.7 + 0.1) / 1.45 * 1.25, s1 = (0.5 * 0.9 / 1.7 + 0.5 + 0.1) / 1.45 * 1.25;
    CHECK_NEAR(m.ema_size[0], s0, 1e-6);
    CHECK_NEAR(m.ema_size[1], s1, 1e-6);
    CHECK_NEAR(m.ema_size[0] + m.ema_size[1], 1.25, 1e-6); /* smoothing keeps the total */
    CHECK_NEAR(m.params.codebook[0], 1.75 / s0, 1e-5);
    CHECK_NEAR(m.params.codebook[1], 3.5 / s1, 1e-5);
    pg_vqvae_free(&m);

    /* In a training forward the loss uses the codebook before the update,
     * then the codes are counted and the EMA applied; an evaluation
     * forward changes nothing. */
    c = small_config(2, 3, 3, 3, 4, 2);
    nn_rng r;
    nn_rng_seed(&r, 7);
    CHECK(pg_vqvae_init(&m, &c, 5, &err) == 0);
    pg_vqvae_init_params(&m, &r);
    nn_rng_fill_uniform(&r, m.params.codebook, 8, -0.5f, 0.5f);
    pg_vqvae_ema_from_codebook(&m);
    float x[5 * 6], before[8];
    nn_rng_fill_uniform(&r, x, 30, -1, 1);
    memcpy(before, m.params.codebook, sizeof before);
    float l0 = pg_vqvae_forward(&m, x, 5, 0);
    CHECK(memcmp(before, m.params.codebook, sizeof before) == 0 && pg_vqvae_used(&m) == 0);
    float l1 = pg_vqvae_forward(&m, x, 5, 1);
    CHECK_MSG(l0 == l1, "training forward loss %.9g differs from the evaluation loss %.9g", l1, l0);
    int64_t total = 0;
    for (int k = 0; k < 4; k++) total += m.counts[k];
    CHECK(total == 5 && pg_vqvae_used(&m) >= 1);
    float zc[10];
    int ic[5];
    memcpy(zc, m.acts.z, sizeof zc);
    memcpy(ic, m.idx, sizeof ic);
    pg_vqvae ref;
    CHECK(pg_vqvae_init(&ref, &c, 5, &err) == 0);
    memcpy(ref.params.codebook, before, sizeof before);
    pg_vqvae_ema_from_codebook(&ref);
    pg_vqvae_ema_update(&ref, zc, ic, 5);
    CHECK(memcmp(ref.params.codebook, m.params.codebook, sizeof before) == 0);
    pg_vqvae_free(&ref);
    pg_vqvae_free(&m);
}

/* ------------------------------------------------------ code re-init */

static void test_reset(void)
{
    pg_err err = {0};
    nn_rng r;
    nn_rng_seed(&r, 11);
    for (int stats = 1; stats >= 0; stats--) {
        pg_vqvae_config c = small_config(2, 3, 3, 3, 8, 2);
        c.reset_stats = stats;
        c.reset_count = 2.0;
        pg_vqvae m;
        CHECK(pg_vqvae_init(&m, &c, 4, &err) == 0);
        pg_vqvae_init_params(&m, &r);
        nn_rng_fill_uniform(&r, m.params.codebook, 16, -0.5f, 0.5f);
        pg_vqvae_ema_from_codebook(&m);
        float x[4 * 6];
        nn_rng_fill_uniform(&r, x, 24, -1, 1);
        pg_vqvae_forward(&m, x, 4, 1);
        int used = pg_vqvae_used(&m);
        CHECK(used >= 1 && used <= 4);
        float book[16], ew[16], es[8], fresh[16];
        memcpy(book, m.params.codebook, sizeof book);
        memcpy(ew, m.ema_w, sizeof ew);
        memcpy(es, m.ema_size, sizeof es);
        pg_vqvae_draw_fresh(&m, &r, fresh);
        int bound = 1;
        for (int i = 0; i < 16; i++) bound &= fabsf(fresh[i]) <= 1.0f / 8;
        CHECK_MSG(bound, "fresh codes outside ±1/N");
        int n = pg_vqvae_reset_unused(&m, fresh);
        CHECK_MSG(n == 8 - used, "%d codes reset, %d unused", n, 8 - used);
        int ok = 1;
        for (int k = 0; k < 8; k++) {
            int u = m.counts[k] > 0;
            for (int j = 0; j < 2; j++) {
                int i = k * 2 + j;
                ok &= m.params.codebook[i] == (u ? book[i] : fresh[i]);
                ok &= m.ema_w[i] == (u || !stats ? ew[i] : fresh[i] * 2.0f);
            }
            ok &= m.ema_size[k] == (u || !stats ? es[k] : 2.0f);
        }
        CHECK_MSG(ok, "reset (%s): used codes changed or unused ones not reset as specified",
                  stats ? "stats" : "reference");
        /* The next EMA step, with none of the reset codes chosen: with fresh
         * statistics they keep their new vectors; in the reference the step
         * overwrites them with sum/size from statistics no reset touched. */
        int was_used[8], k0 = -1;
        for (int k = 0; k < 8; k++) {
            was_used[k] = m.counts[k] > 0;
            if (was_used[k] && k0 < 0) k0 = k;
        }
        pg_vqvae_zero_usage(&m);
        CHECK(pg_vqvae_used(&m) == 0);
        float z1[2] = {0.25f, -0.125f};
        int i1[1] = {k0};
        pg_vqvae_ema_update(&m, z1, i1, 1);
        double n1 = 0.01;
        for (int k = 0; k < 8; k++)
            n1 += 0.99 * (was_used[k] || !stats ? es[k] : 2.0);
        int kept = 1, over = 1, checked = 0;
        for (int k = 0; k < 8; k++) {
            if (was_used[k]) continue;
            checked++;
            for (int j = 0; j < 2; j++) {
                int i = 2 * k + j;
                double got = m.params.codebook[i];
                if (stats) {
                    kept &= fabs(got - fresh[i]) <= 1e-6 * fabs(fresh[i]) + 1e-12;
                } else {
                    double size = (0.99 * es[k] + 1e-9) / (n1 + 8e-9) * n1;
                    double want = 0.99 * ew[i] / size;
                    over &= fabs(got - want) <= 1e-5 * fabs(want);
                    over &= got != fresh[i];
                }
            }
        }
        CHECK(checked == 8 - used);
        CHECK_MSG(kept, "reset with fresh statistics: a re-initialised code moved at the next "
                        "EMA step without being chosen");
        CHECK_MSG(over, "reference reset: the next EMA step should overwrite the new vectors");
        pg_vqvae_free(&m);
    }
}

/* ------------------------------------------- init, errors, optimiser */

static void test_init_and_errors(void)
{
    pg_err err = {0};
    nn_rng r;
    nn_rng_seed(&r, 3);
    pg_vqvae_config c = small_config(5, 6, 7, 3, 16, 4);
    pg_vqvae m;
    CHECK(pg_vqvae_init(&m, &c, 2, &err) == 0);
    pg_vqvae_init_params(&m, &r);
    /* PyTorch's bounds: Conv1d 1/√(IC·K), ConvTranspose1d 1/√(OC·K), Linear 1/√in */
    double bounds[PG_VQVAE_NPARAMS] = {
        1 / sqrt(15.0), 1 / sqrt(15.0), 1 / sqrt(21.0), 1 / sqrt(21.0), 1 / sqrt(21.0),
        1 / sqrt(21.0), 1 / sqrt(21.0), 1 / sqrt(21.0), 1 / sqrt(42.0), 1 / sqrt(42.0),
        1 / sqrt(4.0),  1 / sqrt(4.0),  1 / sqrt(21.0), 1 / sqrt(21.0), 1 / sqrt(21.0),
        1 / sqrt(21.0), 1 / sqrt(21.0), 1 / sqrt(21.0), 1 / sqrt(15.0), 1 / sqrt(15.0),
        1 / 16.0};
    for (int i = 0; i < PG_VQVAE_NPARAMS; i++) {
        const float *p = pg_vqvae_param(&m, i, 0);
        size_t n = pg_vqvae_param_size(&m, i);
        double mx = 0;
        for (size_t j = 0; j < n; j++) mx = fmax(mx, fabs(p[j]));
        CHECK_MSG(mx <= bounds[i] * (1 + 1e-6) && mx > 0.5 * bounds[i],
                  "%s: max |value| %.4g, bound %.4g", pg_vqvae_param_names[i], mx, bounds[i]);
    }
    CHECK(memcmp(m.ema_w, m.params.codebook, sizeof(float) * 64) == 0);
    int zero = 1;
    for (int k = 0; k < 16; k++) zero &= m.ema_size[k] == 0;
    CHECK(zero);
    CHECK(pg_vqvae_optim_params(&m) == m.n_params);
    pg_vqvae_free(&m);
    c.codebook_adam = 0;
    CHECK(pg_vqvae_init(&m, &c, 2, &err) == 0);
    CHECK(pg_vqvae_optim_params(&m) == m.n_params - 64);
    CHECK(m.params.codebook == m.params_mem + m.n_params - 64); /* the codebook is last */
    pg_vqvae_free(&m);

    struct { pg_vqvae_config c; int batch; const char *msg; } bad[] = {
        {small_config(0, 6, 7, 3, 16, 4), 2, "channels 0/7 (expected each in 1..65536)"},
        {small_config(5, 6, 0, 3, 16, 4), 2, "channels 5/0 (expected each in 1..65536)"},
        {small_config(5, 0, 7, 3, 16, 4), 2, "0 frames per block (expected 1..65536)"},
        {small_config(5, 6, 7, 2, 16, 4), 2, "kernel 2 (expected odd, 1..11)"},
        {small_config(5, 6, 7, 13, 16, 4), 2, "kernel 13 (expected odd, 1..11)"},
        {small_config(5, 6, 7, 3, 0, 4), 2, "codebook 0 x 4 (expected each in 1..65536)"},
        {small_config(5, 6, 7, 3, 16, 0), 2, "codebook 16 x 0 (expected each in 1..65536)"},
        {small_config(5, 6, 7, 3, 16, 4), 0, "batch of 0 (expected 1..1048576)"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        CHECK(pg_vqvae_init(&m, &bad[i].c, bad[i].batch, &err) == -1);
        CHECK_MSG(strstr(err.msg, bad[i].msg) != NULL, "got '%s', want '%s'", err.msg, bad[i].msg);
    }
    c = small_config(5, 6, 7, 3, 16, 4);
    c.beta = -1;
    CHECK(pg_vqvae_init(&m, &c, 2, &err) == -1 && strstr(err.msg, "beta -1 (expected 0..1e6)"));
    c.beta = 0.25, c.decay = 1;
    CHECK(pg_vqvae_init(&m, &c, 2, &err) == -1 &&
          strstr(err.msg, "EMA decay 1 (expected 0 <= decay < 1)"));
    c.decay = 0.99, c.epsilon = 0;
    CHECK(pg_vqvae_init(&m, &c, 2, &err) == -1 &&
          strstr(err.msg, "EMA smoothing 0 (expected 0 < epsilon <= 1)"));
    c.epsilon = 1e-9, c.reset_count = -2;
    CHECK(pg_vqvae_init(&m, &c, 2, &err) == -1 &&
          strstr(err.msg, "reset count -2 (expected 0..1e9)"));
    c = small_config(5000, 18, 60000, 3, 2048, 256);
    CHECK(pg_vqvae_init(&m, &c, 1024, &err) == -1 && strstr(err.msg, "MiB of buffers"));
}

/* A few Adam steps: losses fall, repeat bit for bit with the same seed, and
 * with codebook_adam = 0 the codebook moves by the EMA only. */
static void train_steps(int codebook_adam, float *losses, int steps, float *book_out,
                        float *book_ema)
{
    pg_err err = {0};
    nn_rng r;
    nn_rng_seed(&r, 99);
    pg_vqvae_config c = small_config(6, 8, 16, 3, 32, 8);
    c.codebook_adam = codebook_adam;
    enum { B = 16 };
    pg_vqvae m;
    nn_optim_adam opt;
    CHECK(pg_vqvae_init(&m, &c, B, &err) == 0);
    CHECK(nn_optim_adam_init(&opt, m.n_params, &err) == 0);
    pg_vqvae_init_params(&m, &r);
    float x[B * 48];
    for (int b = 0; b < B; b++) /* smooth curves, a learnable signal */
        for (int ch = 0; ch < 6; ch++)
            for (int t = 0; t < 8; t++)
                x[(b * 6 + ch) * 8 + t] = (float)(0.5 * sin(0.3 * t * (ch + 1) + b));
    for (int s = 0; s < steps; s++) {
        losses[s] = pg_vqvae_forward(&m, x, B, 1);
        memcpy(book_ema, m.params.codebook, sizeof(float) * 32 * 8);
        pg_vqvae_zero_grad(&m);
        pg_vqvae_backward(&m);
        nn_optim_adam a = opt;
        a.n = pg_vqvae_optim_params(&m);
        nn_optim_adam_step(&a, m.params_mem, m.grads_mem, 1e-3f);
        opt.t = a.t;
    }
    memcpy(book_out, m.params.codebook, sizeof(float) * 32 * 8);
    nn_optim_adam_free(&opt);
    pg_vqvae_free(&m);
}

static void test_training(void)
{
    enum { STEPS = 30 };
    float a[STEPS], b[STEPS], ba[256], be[256], bb[256], bbe[256];
    train_steps(1, a, STEPS, ba, be);
    train_steps(1, b, STEPS, bb, bbe);
    CHECK_MSG(memcmp(a, b, sizeof a) == 0, "two runs with the same seed differ");
    CHECK_MSG(a[STEPS - 1] < 0.85 * a[0], "loss %.4g -> %.4g: did not fall", a[0], a[STEPS - 1]);
    CHECK_MSG(memcmp(ba, be, sizeof ba) != 0, "codebook_adam: Adam did not move the codebook");
    train_steps(0, b, STEPS, bb, bbe);
    CHECK_MSG(memcmp(bb, bbe, sizeof bb) == 0, "codebook_adam = 0: Adam moved the codebook");
    CHECK_MSG(b[STEPS - 1] < 0.85 * b[0], "loss %.4g -> %.4g: did not fall", b[0], b[STEPS - 1]);
    if (verbose) printf("  training: loss %.5g -> %.5g (codebook_adam 0: %.5g)\n", a[0], a[STEPS - 1], b[STEPS - 1]);
}

int main(void)
{
    verbose = grad_verbose();
    openblas_set_num_threads(1);
    nn_rng r;
    nn_rng_seed(&r, 20230802);
    test_gradients(&r);
    test_nearest(&r);
    test_ema();
    test_reset();
    test_init_and_errors();
    test_training();
    printf("test_vqvae_grad: worst finite-difference relative error %.2e (tolerance %.0e), "
           "worst float32 vs double %.2e (tolerance %.0e)\n", worst_fd, FD_TOL, worst_f32, F32_TOL);
    return check_report("test_vqvae_grad");
}
