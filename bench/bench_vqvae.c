/* bench_vqvae: VQ-VAE training throughput at the reference size (54
 * channels, 18 frames, 512 hidden, kernel 3, 2048 x 256 codebook, batch
 * 1024) on 1 and 2 OpenBLAS threads, with the time of each part of a step
 * (forward, backward, Adam) and the GFLOP/s reached; the nearest-code search
 * and the EMA update alone; encoding throughput (the codes stage); and the
 * gathering of a batch of padded blocks from clips in memory.
 *
 * FLOPs are the nominal dense count: 2·B·T·K·IC·OC per conv pass, 2·B·IC·OC
 * per linear pass, 2·B·N·D for the distances; the backward computes every
 * weight gradient and every input gradient but the first layer's. Prints
 * figures, never asserts. */
#include "nn/nn_gemm.h"
#include "nn/nn_optim.h"
#include "nn/nn_rng.h"
#include "models/vqvae/pg_vqvae.h"
#include "store/pg_vqvae_store.h"

#include <cblas.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* CPU seconds of the process (all threads): wall time suffers when other
 * jobs share the cores. */
static double cpu(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

typedef struct flops {
    double enc, dec, search; /* forward FLOPs of the encoder, decoder, distances */
    double first_conv;       /* the first encoder conv (no input gradient) */
} flops;

static flops count(const pg_vqvae_config *c, int B)
{
    double T = c->frames, K = c->kernel, C = c->in_channels, H = c->hidden, D = c->dim,
           N = c->codes, conv = 2.0 * B * T * K;
    flops f;
    f.first_conv = conv * C * H;
    f.enc = conv * (C * H + 3 * H * H) + 2.0 * B * H * T * D;
    f.dec = 2.0 * B * D * H * T + conv * (3 * H * H + H * C);
    f.search = 2.0 * B * N * D;
    return f;
}

static void bench_training(int threads, int B, int steps)
{
    openblas_set_num_threads(threads);
    pg_err err = {0};
    pg_vqvae_config c;
    pg_vqvae_config_default(&c);
    pg_vqvae m;
    nn_optim_adam opt;
    nn_rng r;
    nn_rng_seed(&r, 1);
    if (pg_vqvae_init(&m, &c, B, &err) != 0 || nn_optim_adam_init(&opt, m.n_params, &err) != 0) {
        printf("bench_vqvae: %s\n", err.msg);
        return;
    }
    pg_vqvae_init_params(&m, &r);
    nn_gemm gm; /* products on nn_gemm's workers, as the trainer runs them */
    if (nn_gemm_init(&gm, threads, &err) != 0) {
        printf("bench: %s\n", err.msg);
        return;
    }
    m.gemm = &gm;
    size_t nx = (size_t)B * c.in_channels * c.frames;
    float *x = malloc(sizeof(float) * nx);
    if (!x) return;
    nn_rng_fill_uniform(&r, x, nx, -1, 1);
    double tf = 0, tb = 0, to = 0, c0 = 0;
    float loss = 0;
    for (int s = -1; s < steps; s++) { /* step -1 warms up */
        if (s == 0) c0 = cpu();
        double t0 = now();
        loss = pg_vqvae_forward(&m, x, B, 1);
        double t1 = now();
        pg_vqvae_zero_grad(&m);
        pg_vqvae_backward(&m);
        double t2 = now();
        nn_optim_adam_step(&opt, m.params_mem, m.grads_mem, 1e-3f);
        double t3 = now();
        if (s >= 0) tf += t1 - t0, tb += t2 - t1, to += t3 - t2;
    }
    double step = (tf + tb + to) / steps, cstep = (cpu() - c0) / steps;
    flops f = count(&c, B);
    double fwd = f.enc + f.dec + f.search, bwd = 2 * (f.enc + f.dec) - f.first_conv;
    printf("VQ-VAE train  %d thread%s  batch %d: %8.1f ms/step (forward %.1f, backward %.1f, "
           "Adam %.1f)  %6.0f samples/s  %5.1f GFLOP/s  (loss %.4f)\n",
           threads, threads > 1 ? "s" : " ", B, 1e3 * step, 1e3 * tf / steps, 1e3 * tb / steps,
           1e3 * to / steps, B / step, (fwd + bwd) / step / 1e9, loss);
    printf("VQ-VAE train  %d thread%s  batch %d: %8.1f CPU ms/step  %6.0f samples per CPU second  "
           "%5.1f GFLOP per CPU second\n", threads, threads > 1 ? "s" : " ", B, 1e3 * cstep,
           B / cstep, (fwd + bwd) / cstep / 1e9);
    /* the codes stage: encoder and nearest code only */
    double t0 = now();
    int *idx = malloc(sizeof(int) * (size_t)B);
    for (int s = 0; s < steps; s++) pg_vqvae_encode(&m, x, B, idx, NULL);
    double te = (now() - t0) / steps;
    printf("VQ-VAE encode %d thread%s  batch %d: %8.1f ms/batch  %6.0f samples/s  %5.1f GFLOP/s\n",
           threads, threads > 1 ? "s" : " ", B, 1e3 * te, B / te, (f.enc + f.search) / te / 1e9);
    /* the nearest-code search and the EMA step alone */
    double best_n = 1e30, best_e = 1e30;
    for (int rep = 0; rep < 3; rep++) {
        double a = now();
        pg_vqvae_nearest(&m, m.acts.z, B, idx);
        double b = now();
        pg_vqvae_ema_update(&m, m.acts.z, idx, B);
        double e = now();
        if (b - a < best_n) best_n = b - a;
        if (e - b < best_e) best_e = e - b;
    }
    printf("VQ-VAE codes  %d thread%s  batch %d: nearest of %d codes %.1f ms (%.1f GFLOP/s), "
           "EMA update %.1f ms\n", threads, threads > 1 ? "s" : " ", B, c.codes, 1e3 * best_n,
           f.search / best_n / 1e9, 1e3 * best_e);
    free(idx);
    free(x);
    nn_optim_adam_free(&opt);
    pg_vqvae_free(&m);
    nn_gemm_free(&gm);
}

/* The trainer's input: 1024 blocks of 9..18 frames gathered (padded,
 * transposed) from clips in memory, as pg-vqvae builds every batch. */
static void bench_gather(int B)
{
    enum { CLIPS = 8, ROWS = 2700, COLS = 54, FRAMES = 18 };
    pg_vqvae_data d;
    memset(&d, 0, sizeof d);
    nn_rng r;
    nn_rng_seed(&r, 3);
    pg_err err = {0};
    d.channels = COLS, d.frames = FRAMES, d.nclips = CLIPS, d.nblocks = 4096;
    d.mats = calloc(CLIPS, sizeof *d.mats);
    d.clip_ids = calloc(CLIPS, sizeof *d.clip_ids);
    d.blocks = calloc(d.nblocks, sizeof *d.blocks);
    size_t *idx = malloc(sizeof(size_t) * (size_t)B);
    float *x = malloc(sizeof(float) * (size_t)B * COLS * FRAMES);
    if (!d.mats || !d.clip_ids || !d.blocks || !idx || !x) goto out;
    for (int c = 0; c < CLIPS; c++) {
        if (pg_mat_init(&d.mats[c], ROWS, COLS, &err) != 0) goto out;
        nn_rng_fill_uniform(&r, d.mats[c].data, (size_t)ROWS * COLS, -1, 1);
    }
    for (size_t i = 0; i < d.nblocks; i++) {
        d.blocks[i].clip = (uint32_t)nn_rng_below(&r, CLIPS);
        d.blocks[i].len = 9 + (int32_t)nn_rng_below(&r, 10);
        d.blocks[i].start = (int32_t)nn_rng_below(&r, ROWS - 18);
    }
    for (int b = 0; b < B; b++) idx[b] = (size_t)nn_rng_below(&r, d.nblocks);
    double best = 1e30;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = now();
        pg_vqvae_data_gather(&d, idx, (size_t)B, x);
        double t = now() - t0;
        if (t < best) best = t;
    }
    printf("VQ-VAE batch  gather %d blocks (9..18 x 54, padded to 18, shuffled, 8 clips): %.2f ms\n",
           B, 1e3 * best);
out:
    free(idx), free(x);
    pg_vqvae_data_free(&d);
}

int main(void)
{
    for (int th = 1; th <= 2; th++) bench_training(th, 1024, 2);
    bench_gather(1024);
    return 0;
}
