/* test_gemm: nn_gemm's products are bit for bit the same on 1, 2, 3 and 4
 * threads (and with no context) over many shapes, all four transpose cases,
 * alpha/beta, leading dimensions wider than the matrices and operands at
 * odd addresses; they match a double-precision reference within the
 * classic bound |c − ĉ| <= γ·(|α|·Σ|a||b| + |β c|), γ = (K + 2)·2⁻²³; the
 * tile rule is a function of (M, N, K) alone and covers C exactly once. */
#include "check.h"
#include "nn/nn_gemm.h"
#include "models/pae/pg_pae.h"
#include "nn/nn_optim.h"
#include "nn/nn_rng.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct shape {
    int M, N, K;
} shape;

/* the trainers' shapes (PAE, VQ-VAE, motion generator at the reference
 * sizes, some scaled down in K to keep the test quick), edge cases, and
 * sizes just off the tile alignment */
static const shape shapes[] = {
    {1, 1, 1},       {1, 37, 5},     {5, 1, 300},    {3, 7, 0},       {17, 33, 65},
    {64, 64, 64},    {127, 129, 63}, {128, 128, 2048}, {129, 257, 300}, {512, 488, 1586},
    {512, 1586, 488}, {488, 1586, 512}, {4096, 62, 61}, {512, 666, 1536}, {54, 666, 1536},
    {1024, 2048, 256}, {2048, 684, 228}, {684, 228, 20000}, {2048, 8, 1024}, {8, 1024, 2048},
    {300, 1000, 333}, {1000, 300, 777}, {24, 1536, 16},
};

static int cases_run, tiles_checked;

static float *rnd(nn_rng *r, size_t n, float lo, float hi)
{
    float *p = malloc(sizeof(float) * (n ? n : 1) + 64);
    nn_rng_fill_uniform(r, p, n, lo, hi);
    return p;
}

/* A op(A)·op(B) with operands of the given transposes, leading dimensions
 * pad wider than needed; C computed on every thread count. */
static void check_case(nn_gemm *g, int ng, const shape *s, int ta, int tb, float alpha,
                       float beta, int pad, int shift, nn_rng *r)
{
    int M = s->M, N = s->N, K = s->K;
    int ar = ta ? K : M, ac = ta ? M : K, br = tb ? N : K, bc = tb ? K : N;
    int lda = ac + pad, ldb = bc + pad, ldc = N + pad;
    float *A0 = rnd(r, (size_t)ar * lda + 1, -1, 1), *B0 = rnd(r, (size_t)br * ldb + 1, -1, 1);
    float *C0 = rnd(r, (size_t)M * ldc + 1, -1, 1);
    const float *A = A0 + shift, *B = B0 + shift; /* shift 1: not 16-byte aligned */
    float *want = malloc(sizeof(float) * (size_t)M * ldc + 4), *got = malloc(sizeof(float) * (size_t)M * ldc + 4);
    CBLAS_TRANSPOSE TA = ta ? CblasTrans : CblasNoTrans, TB = tb ? CblasTrans : CblasNoTrans;

    memcpy(want, C0, sizeof(float) * (size_t)M * ldc);
    nn_gemm_sgemm(NULL, TA, TB, M, N, K, alpha, A, lda, B, ldb, beta, want, ldc);
    int same = 1;
    for (int t = 0; t < ng; t++) {
        memcpy(got, C0, sizeof(float) * (size_t)M * ldc);
        nn_gemm_sgemm(&g[t], TA, TB, M, N, K, alpha, A, lda, B, ldb, beta, got, ldc);
        if (memcmp(got, want, sizeof(float) * (size_t)M * ldc) != 0) {
            same = 0;
            CHECK_MSG(0, "M=%d N=%d K=%d ta=%d tb=%d: %d threads differ from none", M, N, K, ta,
                      tb, g[t].threads);
        }
    }
    if (same) check_pass();

    /* double reference on a sample of elements (all of them when small) */
    double worst = 0.0;
    size_t total = (size_t)M * N, step = total > 4096 ? total / 4096 : 1;
    for (size_t e = 0; e < total; e += step) {
        int i = (int)(e / N), j = (int)(e % N);
        double acc = 0.0, mag = 0.0;
        for (int k = 0; k < K; k++) {
            double a = ta ? A[(size_t)k * lda + i] : A[(size_t)i * lda + k];
            double b = tb ? B[(size_t)j * ldb + k] : B[(size_t)k * ldb + j];
            acc += a * b, mag += fabs(a * b);
        }
        double c0 = C0[(size_t)i * ldc + j];
        double ref = alpha * acc + beta * c0;
        double bound = (K + 2) * ldexp(1.0, -23) * (fabs(alpha) * mag + fabs(beta * c0)) + 1e-30;
        double q = fabs(want[(size_t)i * ldc + j] - ref) / bound;
        if (q > worst) worst = q;
    }
    CHECK_MSG(worst <= 1.0, "M=%d N=%d K=%d ta=%d tb=%d: error %.3g of the bound", M, N, K, ta,
              tb, worst);
    /* the padding between rows is never written */
    int pad_ok = 1;
    for (int i = 0; i < M && pad; i++)
        if (memcmp(want + (size_t)i * ldc + N, C0 + (size_t)i * ldc + N, sizeof(float) * pad))
            pad_ok = 0;
    CHECK_MSG(pad_ok, "M=%d N=%d K=%d: wrote past N", M, N, K);
    cases_run++;
    free(A0), free(B0), free(C0), free(want), free(got);
}

/* Two PAE training steps (reference size, batch 64) on context g: the
 * parameters after them, to compare bit for bit across thread counts. */
static float *pae_steps(nn_gemm *g, size_t *n)
{
    pg_err err = {0};
    pg_pae_config c;
    pg_pae_config_default(&c);
    pg_pae m;
    nn_optim_adam opt;
    nn_rng r;
    nn_rng_seed(&r, 7);
    int B = 64;
    if (pg_pae_init(&m, &c, B, &err) != 0 || nn_optim_adam_init(&opt, m.n_params, &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        return NULL;
    }
    m.gemm = g;
    pg_pae_init_params(&m, &r);
    size_t nx = (size_t)B * c.in_channels * c.frames;
    float *x = malloc(sizeof(float) * nx), *out = malloc(sizeof(float) * m.n_params);
    nn_rng_fill_uniform(&r, x, nx, -1, 1);
    for (int s = 0; s < 2; s++) {
        pg_pae_forward(&m, x, B);
        pg_pae_zero_grad(&m);
        pg_pae_backward(&m);
        nn_optim_adamw_step(&opt, m.params_mem, m.grads_mem, 1e-3f, 1e-6f);
    }
    memcpy(out, m.params_mem, sizeof(float) * m.n_params);
    *n = m.n_params;
    free(x);
    nn_optim_adam_free(&opt);
    pg_pae_free(&m);
    return out;
}

static void check_tiles(void)
{
    for (size_t s = 0; s < sizeof shapes / sizeof *shapes; s++) {
        int M = shapes[s].M, N = shapes[s].N, K = shapes[s].K, tm, tn, tm2, tn2;
        nn_gemm_tiles(M, N, K, &tm, &tn);
        nn_gemm_tiles(M, N, K, &tm2, &tn2);
        CHECK(tm == tm2 && tn == tn2);
        CHECK_MSG(tm >= 1 && tn >= 1 && tm <= (M > 0 ? M : 1) && tn <= (N > 0 ? N : 1),
                  "M=%d N=%d K=%d: tile %dx%d", M, N, K, tm, tn);
        CHECK_MSG((tm == M || tm % NN_GEMM_TILE_ALIGN == 0) && (tn == N || tn % NN_GEMM_TILE_ALIGN == 0),
                  "M=%d N=%d K=%d: tile %dx%d not aligned", M, N, K, tm, tn);
        tiles_checked++;
    }
    int tm, tn;
    nn_gemm_tiles(64, 64, 64, &tm, &tn); /* 0.5 MFLOP: one tile */
    CHECK(tm == 64 && tn == 64);
    nn_gemm_tiles(2048, 684, 228, &tm, &tn); /* a GRU step of the motion generator */
    CHECK_MSG(tm == 512 && tn == 352, "2048x684x228: %dx%d", tm, tn);
}

int main(void)
{
    nn_gemm g[4];
    pg_err err = {0};
    int ng = 0;
    for (int t = 1; t <= 4; t++, ng++)
        if (nn_gemm_init(&g[ng], t, &err) != 0) {
            CHECK_MSG(0, "%s", err.msg);
            break;
        }
    CHECK(nn_gemm_threads(NULL) == 1);
    CHECK(ng == 4 && nn_gemm_threads(&g[3]) == 4);
    CHECK(nn_gemm_init(&(nn_gemm){0}, 0, &err) == -1 && strstr(err.msg, "threads"));
    check_tiles();

    nn_rng r;
    nn_rng_seed(&r, 13);
    for (size_t s = 0; s < sizeof shapes / sizeof *shapes; s++)
        for (int c = 0; c < 4; c++) {
            int ta = c & 1, tb = c >> 1;
            int big = (double)shapes[s].M * shapes[s].N * shapes[s].K > 4e8;
            if (big && c != (int)(s % 4)) continue; /* one transpose case of the big ones */
            check_case(g, ng, &shapes[s], ta, tb, 1.0f, 0.0f, 0, 0, &r);
            if (!big) check_case(g, ng, &shapes[s], ta, tb, -2.0f, 1.0f, 3, 1, &r);
        }
    /* the same product run again on the 4-thread pool: no state kept */
    check_case(g, ng, &shapes[13], 0, 1, 0.5f, 0.25f, 1, 1, &r);
    size_t n0 = 0, n1 = 0;
    float *p0 = pae_steps(NULL, &n0);
    for (int t = 1; t < ng && p0; t += 2) { /* 2 and 4 threads */
        float *p1 = pae_steps(&g[t], &n1);
        CHECK_MSG(p1 && n1 == n0 && memcmp(p0, p1, sizeof(float) * n0) == 0,
                  "PAE parameters after 2 steps differ on %d threads", g[t].threads);
        free(p1);
    }
    free(p0);
    printf("test_gemm: %d products on %d thread counts + none, %d tile grids\n", cases_run, ng,
           tiles_checked);
    for (int t = 0; t < ng; t++) nn_gemm_free(&g[t]);
    nn_gemm_free(NULL);
    return check_report("test_gemm");
}
