/* bench_pae: periodic-autoencoder training throughput at the reference size
 * (78 channels, 26 hidden, 8 phases, 61 frames, kernel 61, batch 512) on 1
 * and 2 OpenBLAS threads, the GFLOP/s it reaches, and OpenBLAS sgemm's own
 * rate on a large square product in the same run for comparison. Also the two
 * conv paths (im2col vs expanded weights) on the PAE's first layer.
 *
 * FLOPs are the nominal dense count of the convolutions (2·B·T·K·IC·OC per
 * pass; the forward has 4 such passes, the backward 4 weight gradients and 3
 * input gradients), as a framework would report them; the rest of the model
 * is under 1% of it. Prints figures, never asserts. */
#include "nn/nn_gemm.h"
#include "nn/nn_conv1d.h"
#include "nn/nn_optim.h"
#include "models/pae/pg_pae.h"
#include "nn/nn_rng.h"
#include "models/pae/pg_pae_windows.h"

#include <cblas.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double sgemm_peak(int n)
{
    float *a = malloc(sizeof(float) * (size_t)n * n), *b = malloc(sizeof(float) * (size_t)n * n),
          *c = malloc(sizeof(float) * (size_t)n * n);
    if (!a || !b || !c) return 0.0;
    for (size_t i = 0; i < (size_t)n * n; i++) a[i] = b[i] = 1e-3f * (float)(i % 13);
    double best = 1e30;
    for (int rep = 0; rep < 4; rep++) {
        double t0 = now();
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, n, n, 1.0f, a, n, b, n, 0.0f, c, n);
        double t = now() - t0;
        if (t < best) best = t;
    }
    free(a), free(b), free(c);
    return 2.0 * n * n * (double)n / best / 1e9;
}

static double conv_flops(const pg_pae_config *c, int B, int passes_fwd, int passes_bwd)
{
    double T = c->frames, K = c->kernel, C = c->in_channels, H = c->hidden_channels,
           P = c->phase_channels;
    double per = 2.0 * B * T * K;
    double fwd = per * (C * H + H * P + P * H + H * C);
    double bwd_w = fwd, bwd_x = per * (H * P + P * H + H * C); /* no input gradient for x */
    return passes_fwd * fwd + passes_bwd * (bwd_w + bwd_x);
}

static void bench_training(int threads, int B, int steps)
{
    openblas_set_num_threads(threads);
    pg_err err = {0};
    pg_pae_config c;
    pg_pae_config_default(&c);
    pg_pae m;
    nn_optim_adam opt;
    nn_rng r;
    nn_rng_seed(&r, 1);
    if (pg_pae_init(&m, &c, B, &err) != 0 || nn_optim_adam_init(&opt, m.n_params, &err) != 0) {
        printf("bench_pae: %s\n", err.msg);
        return;
    }
    pg_pae_init_params(&m, &r);
    nn_gemm gm; /* products on nn_gemm's workers, as the trainer runs them */
    if (nn_gemm_init(&gm, threads, &err) != 0) {
        printf("bench: %s\n", err.msg);
        return;
    }
    m.gemm = &gm;
    size_t nx = (size_t)B * c.in_channels * c.frames;
    float *x = malloc(sizeof(float) * nx);
    nn_rng_fill_uniform(&r, x, nx, -1, 1);
    double tf = 0, tb = 0, to = 0, c0 = 0;
    float loss = 0;
    for (int s = -1; s < steps; s++) { /* step -1 warms up */
        if (s == 0) c0 = (double)clock() / CLOCKS_PER_SEC;
        double t0 = now();
        loss = pg_pae_forward(&m, x, B);
        double t1 = now();
        pg_pae_zero_grad(&m);
        pg_pae_backward(&m);
        double t2 = now();
        nn_optim_adamw_step(&opt, m.params_mem, m.grads_mem, 1e-4f, 1e-6f);
        double t3 = now();
        if (s >= 0) tf += t1 - t0, tb += t2 - t1, to += t3 - t2;
    }
    double step = (tf + tb + to) / steps;
    double cpu = ((double)clock() / CLOCKS_PER_SEC - c0) / steps; /* all threads' CPU time */
    double flops = conv_flops(&c, B, 1, 1);
    printf("PAE train  %d thread%s  batch %d: %7.1f ms/step (forward %.1f, backward %.1f, AdamW %.2f)"
           "  %7.0f samples/s  %6.1f GFLOP/s  CPU %.1f ms/step  (loss %.4f)\n",
           threads, threads > 1 ? "s" : " ", B, 1e3 * step, 1e3 * tf / steps, 1e3 * tb / steps,
           1e3 * to / steps, B / step, flops / step / 1e9, 1e3 * cpu, loss);
    /* inference only (phase extraction) */
    double t0 = now();
    for (int s = 0; s < steps; s++) pg_pae_forward(&m, x, B);
    double tinf = (now() - t0) / steps;
    printf("PAE infer  %d thread%s  batch %d: %7.1f ms/batch  %7.0f samples/s  %6.1f GFLOP/s\n",
           threads, threads > 1 ? "s" : " ", B, 1e3 * tinf, B / tinf,
           conv_flops(&c, B, 1, 0) / tinf / 1e9);
    free(x);
    nn_optim_adam_free(&opt);
    pg_pae_free(&m);
    nn_gemm_free(&gm);
}

/* The first layer (78 -> 26, K 61) forward on both conv paths. */
static void bench_conv_paths(int threads, int B)
{
    openblas_set_num_threads(threads);
    int IC = 78, OC = 26, T = 61, K = 61;
    size_t nx = (size_t)B * IC * T, nw = (size_t)OC * IC * K;
    float *x = malloc(sizeof(float) * nx), *w = malloc(sizeof(float) * nw),
          *y = malloc(sizeof(float) * (size_t)B * OC * T), *b = calloc((size_t)OC, sizeof(float));
    float *scratch = malloc(sizeof(float) * nn_conv1d_scratch_floats(IC, OC, T, K));
    float *wt = malloc(sizeof(float) * (size_t)OC * T * IC * T);
    nn_rng r;
    nn_rng_seed(&r, 2);
    nn_rng_fill_uniform(&r, x, nx, -1, 1);
    nn_rng_fill_uniform(&r, w, nw, -0.02f, 0.02f);
    double flops = 2.0 * B * T * K * IC * OC, best_i = 1e30, best_e = 1e30, best_x = 1e30;
    for (int rep = 0; rep < 3; rep++) {
        double t0 = now();
        nn_conv1d_forward(NULL, y, x, w, b, B, IC, OC, T, K, scratch);
        double t1 = now();
        nn_conv1d_expand(wt, w, IC, OC, T, K);
        double t2 = now();
        nn_conv1d_forward_expanded(NULL, y, x, wt, b, B, IC, OC, T);
        double t3 = now();
        if (t1 - t0 < best_i) best_i = t1 - t0;
        if (t2 - t1 < best_x) best_x = t2 - t1;
        if (t3 - t2 < best_e) best_e = t3 - t2;
    }
    printf("conv1 fwd  %d thread%s  batch %d: im2col %6.1f ms (%5.1f GFLOP/s), expanded %6.1f ms "
           "(%5.1f GFLOP/s) + expand %.1f ms\n",
           threads, threads > 1 ? "s" : " ", B, 1e3 * best_i, flops / best_i / 1e9, 1e3 * best_e,
           flops / best_e / 1e9, 1e3 * best_x);
    free(x), free(w), free(y), free(b), free(scratch), free(wt);
}

/* The trainer's input: a batch of 512 windows gathered (clamped, transposed)
 * from clips in memory, as pg-pae builds every batch. */
static void bench_windows(int B)
{
    pg_err err = {0};
    pg_pae_windows w;
    nn_rng r;
    nn_rng_seed(&r, 3);
    if (pg_pae_windows_init(&w, 61, &err) != 0) return;
    for (int c = 0; c < 8; c++) { /* eight 30 s clips */
        pg_mat m;
        if (pg_mat_init(&m, 900, 78, &err) != 0) break;
        nn_rng_fill_uniform(&r, m.data, m.rows * m.cols, -1, 1);
        if (pg_pae_windows_add(&w, &m, "clip", &err) != 0) pg_mat_free(&m);
    }
    size_t n = pg_pae_windows_count(&w), *idx = malloc(sizeof(size_t) * (size_t)B);
    float *x = malloc(sizeof(float) * (size_t)B * 78 * 61);
    if (!idx || !x || n == 0) { free(idx), free(x), pg_pae_windows_free(&w); return; }
    for (int b = 0; b < B; b++) idx[b] = (size_t)nn_rng_below(&r, n);
    double best = 1e30;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = now();
        pg_pae_windows_batch(&w, idx, (size_t)B, x);
        double t = now() - t0;
        if (t < best) best = t;
    }
    printf("PAE batch  gather %d windows (61 x 78, shuffled, from 8 clips): %.2f ms\n", B, 1e3 * best);
    free(idx), free(x);
    pg_pae_windows_free(&w);
}

int main(void)
{
    for (int th = 1; th <= 2; th++)
        printf("sgemm 2048^3 %d thread%s: %6.1f GFLOP/s\n", th, th > 1 ? "s" : " ", sgemm_peak(2048));
    for (int th = 1; th <= 2; th++) bench_conv_paths(th, 512);
    for (int th = 1; th <= 2; th++) bench_training(th, 512, 5);
    bench_windows(512);
    return 0;
}
