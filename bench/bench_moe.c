/* bench_moe: the motion generator at the reference size (SPEC §7: state 228,
 * control 332 × 61 frames, 2-layer bidirectional GRU of 228, 8 experts of
 * 1024, batch 2048).
 *
 *  - training: forward + backward (+ the Adam step) samples/s, on one and
 *    on two OpenBLAS threads;
 *  - the two single-GEMM forms of the expert layer (nn_expert's α ⊗ x
 *    expansion times [K·in][out] weights, and X · [W_1..W_K] as a
 *    [B][K·out] product blended afterwards) at E2's size;
 *  - the GRU alone;
 *  - generation: a 60 s clip (1800 frames), the control encoder batched
 *    over every frame first, then the gating and motion networks frame by
 *    frame, the prediction fed back as the next state.
 * Prints figures; never asserts. Set BENCH_MOE_BATCH to change the batch. */
#include "nn/nn_gemm.h"
#include "nn/nn_expert.h"
#include "nn/nn_gru.h"
#include "models/moe/pg_moe.h"
#include "nn/nn_optim.h"
#include "nn/nn_rng.h"
#include "cli/pg_progress.h"

#include <cblas.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static float *falloc(size_t n) { return calloc(n ? n : 1, sizeof(float)); }

/* The other single-GEMM form, for comparison: wcat[IC][K·OC] (expert i in
 * columns i·OC..), ycat[B][K·OC] cached. */
static void expert_cat_forward(float *out, float *ycat, const float *inp, const float *alpha,
                               const float *wcat, const float *bias, int B, int K, int IC, int OC)
{
    int KO = K * OC;
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, B, KO, IC, 1.0f, inp, IC, wcat, KO,
                0.0f, ycat, KO);
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, B, OC, K, 1.0f, alpha, K, bias, OC,
                0.0f, out, OC);
    for (int b = 0; b < B; b++)
        for (int i = 0; i < K; i++) {
            float a = alpha[(size_t)b * K + i];
            const float *y = ycat + (size_t)b * KO + (size_t)i * OC;
            float *o = out + (size_t)b * OC;
            for (int j = 0; j < OC; j++) o[j] += a * y[j];
        }
}

static void expert_cat_backward(float *dinp, float *dalpha, float *dwcat, float *dbias,
                                float *dycat, const float *dout, const float *inp,
                                const float *ycat, const float *alpha, const float *wcat,
                                const float *bias, int B, int K, int IC, int OC)
{
    int KO = K * OC;
    for (int b = 0; b < B; b++)
        for (int i = 0; i < K; i++) {
            float a = alpha[(size_t)b * K + i], s = 0.0f;
            const float *g = dout + (size_t)b * OC, *y = ycat + (size_t)b * KO + (size_t)i * OC;
            float *dy = dycat + (size_t)b * KO + (size_t)i * OC;
            for (int j = 0; j < OC; j++) {
                dy[j] = a * g[j];
                s += g[j] * y[j];
            }
            dalpha[(size_t)b * K + i] += s;
        }
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, B, K, OC, 1.0f, dout, OC, bias, OC, 1.0f,
                dalpha, K);
    cblas_sgemm(CblasRowMajor, CblasTrans, CblasNoTrans, K, OC, B, 1.0f, alpha, K, dout, OC, 1.0f,
                dbias, OC);
    cblas_sgemm(CblasRowMajor, CblasTrans, CblasNoTrans, IC, KO, B, 1.0f, inp, IC, dycat, KO,
                1.0f, dwcat, KO);
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, B, IC, KO, 1.0f, dycat, KO, wcat, KO,
                1.0f, dinp, IC);
}

static void bench_expert(int B, int threads)
{
    const int K = 8, IC = 1024, OC = 1024;
    openblas_set_num_threads(threads);
    nn_rng r;
    nn_rng_seed(&r, 5);
    size_t nw = (size_t)K * IC * OC;
    float *x = falloc((size_t)B * IC), *al = falloc((size_t)B * K), *w = falloc(nw);
    float *b = falloc((size_t)K * OC), *out = falloc((size_t)B * OC), *dout = falloc((size_t)B * OC);
    float *cache = falloc((size_t)B * K * (IC > OC ? IC : OC));
    float *scratch = falloc((size_t)B * K * (IC > OC ? IC : OC));
    float *dx = falloc((size_t)B * IC), *dal = falloc((size_t)B * K), *dw = falloc(nw);
    float *db = falloc((size_t)K * OC);
    nn_rng_fill_uniform(&r, x, (size_t)B * IC, -1, 1);
    nn_rng_fill_uniform(&r, al, (size_t)B * K, 0, 0.25f);
    nn_expert_init(w, b, K, IC, OC, &r);
    nn_rng_fill_uniform(&r, dout, (size_t)B * OC, -1, 1);
    double best[2][2] = {{1e30, 1e30}, {1e30, 1e30}};
    for (int rep = 0; rep < 3; rep++) {
        double t0 = pg_progress_now();
        nn_expert_forward(NULL, out, cache, x, al, w, b, B, K, IC, OC);
        double t1 = pg_progress_now();
        nn_expert_backward(NULL, dx, dal, dw, db, scratch, dout, x, cache, al, w, b, B, K, IC, OC);
        double t2 = pg_progress_now();
        expert_cat_forward(out, cache, x, al, w, b, B, K, IC, OC);
        double t3 = pg_progress_now();
        expert_cat_backward(dx, dal, dw, db, scratch, dout, x, cache, al, w, b, B, K, IC, OC);
        double t4 = pg_progress_now();
        if (t1 - t0 < best[0][0]) best[0][0] = t1 - t0;
        if (t2 - t1 < best[0][1]) best[0][1] = t2 - t1;
        if (t3 - t2 < best[1][0]) best[1][0] = t3 - t2;
        if (t4 - t3 < best[1][1]) best[1][1] = t4 - t3;
    }
    double gflop = 2.0 * B * K * IC * OC / 1e9;
    printf("expert layer %d x (8 x 1024 -> 1024), %d thread%s:\n", B, threads,
           threads > 1 ? "s" : "");
    printf("  alpha (x) x . W[K*in][out]   forward %6.1f ms (%5.1f GFLOP/s)  backward %6.1f ms\n",
           best[0][0] * 1e3, gflop / best[0][0], best[0][1] * 1e3);
    printf("  x . W[in][K*out], blended    forward %6.1f ms (%5.1f GFLOP/s)  backward %6.1f ms\n",
           best[1][0] * 1e3, gflop / best[1][0], best[1][1] * 1e3);
    free(x), free(al), free(w), free(b), free(out), free(dout), free(cache), free(scratch);
    free(dx), free(dal), free(dw), free(db);
}

static void bench_gru(int B, int threads)
{
    openblas_set_num_threads(threads);
    nn_gru_shape s = {.in = 228, .hid = 228, .layers = 2, .dirs = 2, .steps = 61, .t_out = 30};
    nn_rng r;
    nn_rng_seed(&r, 6);
    size_t np = nn_gru_param_floats(&s), nx = (size_t)B * s.steps * s.in;
    float *p = falloc(np), *dp = falloc(np), *x = falloc(nx), *dx = falloc(nx);
    float *out = falloc((size_t)B * 2 * s.hid), *dout = falloc((size_t)B * 2 * s.hid);
    float *cache = falloc(nn_gru_cache_floats(&s, B)), *scratch = falloc(nn_gru_scratch_floats(&s, B));
    nn_gru_init(p, &s, &r);
    nn_rng_fill_uniform(&r, x, nx, -1, 1);
    nn_rng_fill_uniform(&r, dout, (size_t)B * 2 * s.hid, -1, 1);
    double bf = 1e30, bb = 1e30, bfull = 1e30;
    for (int rep = 0; rep < 2; rep++) {
        double t0 = pg_progress_now();
        nn_gru_forward(NULL, out, cache, x, p, &s, B);
        double t1 = pg_progress_now();
        nn_gru_backward(NULL, dx, dp, scratch, dout, cache, p, &s, B);
        double t2 = pg_progress_now();
        if (t1 - t0 < bf) bf = t1 - t0;
        if (t2 - t1 < bb) bb = t2 - t1;
    }
    /* every step's output (no centre shortcut), forward only */
    nn_gru_shape full = s;
    full.t_out = -1;
    float *outfull = falloc((size_t)B * s.steps * 2 * s.hid);
    for (int rep = 0; rep < 2; rep++) {
        double t0 = pg_progress_now();
        nn_gru_forward(NULL, outfull, cache, x, p, &full, B);
        double t1 = pg_progress_now();
        if (t1 - t0 < bfull) bfull = t1 - t0;
    }
    printf("GRU 2 x bidirectional 228, 61 steps, batch %d, %d thread%s: forward %.2f s "
           "(every step's output: %.2f s), backward %.2f s\n",
           B, threads, threads > 1 ? "s" : "", bf, bfull, bb);
    free(p), free(dp), free(x), free(dx), free(out), free(dout), free(cache), free(scratch);
    free(outfull);
}

static void bench_train(pg_moe *m, nn_optim_adam *opt, int B, int threads, const float *state,
                        const float *control, const float *phase, const float *target)
{
    /* products on nn_gemm's workers, as pg-moe trains */
    nn_gemm gm;
    pg_err gerr = {0};
    if (nn_gemm_init(&gm, threads, &gerr) != 0) {
        printf("bench_moe: %s\n", gerr.msg);
        return;
    }
    m->gemm = &gm;
    nn_rng drop;
    nn_rng_seed(&drop, 3);
    double bf = 1e30, bb = 1e30, bs = 1e30;
    float loss = 0.0f;
    for (int rep = 0; rep < 2; rep++) {
        double t0 = pg_progress_now();
        loss = pg_moe_forward(m, state, control, phase, target, B, 1, &drop);
        double t1 = pg_progress_now();
        pg_moe_zero_grad(m);
        pg_moe_backward(m);
        double t2 = pg_progress_now();
        nn_optim_adam_step(opt, m->params_mem, m->grads_mem, 1e-4f);
        double t3 = pg_progress_now();
        if (t1 - t0 < bf) bf = t1 - t0;
        if (t2 - t1 < bb) bb = t2 - t1;
        if (t3 - t2 < bs) bs = t3 - t2;
    }
    printf("training, batch %d, %d thread%s: forward %.2f s, backward %.2f s, Adam %.3f s "
           "-> %.0f samples/s (forward+backward), loss %.4f\n",
           B, threads, threads > 1 ? "s" : "", bf, bb, bs, B / (bf + bb), (double)loss);
    m->gemm = NULL;
    nn_gemm_free(&gm);
}

static void bench_generate(const pg_moe_config *cfg, int threads, int chunk)
{
    openblas_set_num_threads(threads);
    const int T = 1800;
    pg_moe m;
    pg_err err = {0};
    if (pg_moe_init(&m, cfg, chunk, &err) != 0) {
        fprintf(stderr, "bench_moe: %s\n", err.msg);
        return;
    }
    nn_rng r;
    nn_rng_seed(&r, 4);
    pg_moe_init_params(&m, &r);
    int S = cfg->state, XC = cfg->xc, GI = cfg->gating_in, OUT = cfg->output;
    float *feat = falloc((size_t)T * cfg->control), *xc = falloc((size_t)T * XC);
    float *state = falloc((size_t)S), *phase = falloc((size_t)GI), *out = falloc((size_t)OUT);
    nn_rng_fill_uniform(&r, feat, (size_t)T * cfg->control, -1, 1);
    double t0 = pg_progress_now();
    pg_moe_encode_clip(&m, xc, feat, T);
    double t1 = pg_progress_now();
    for (int i = 0; i < T; i++) {
        pg_moe_predict(&m, out, state, xc + (size_t)i * XC, phase, 1);
        memcpy(state, out, sizeof(float) * (size_t)S);
        /* the next gating input from the predicted phases (the blend is the
         * generator's; its cost is negligible here) */
        for (int j = 0; j < GI; j++) phase[j] = out[S + j % (OUT - S)];
    }
    double t2 = pg_progress_now();
    printf("generation, %d frames, %d thread%s: control encoder %.2f s (%.0f frames/s, chunks "
           "of %d), gating + experts %.2f s (%.0f frames/s) -> %.0f frames/s\n",
           T, threads, threads > 1 ? "s" : "", t1 - t0, T / (t1 - t0), chunk, t2 - t1,
           T / (t2 - t1), T / (t2 - t0));
    free(feat), free(xc), free(state), free(phase), free(out);
    pg_moe_free(&m);
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0); /* figures as they come: the whole run takes minutes */
    const char *eb = getenv("BENCH_MOE_BATCH");
    int B = eb ? atoi(eb) : 2048;
    if (B < 1) B = 2048;
    pg_moe_config cfg;
    pg_moe_config_default(&cfg, 228);
    pg_moe m;
    pg_err err = {0};
    if (pg_moe_init(&m, &cfg, B, &err) != 0) {
        fprintf(stderr, "bench_moe: %s\n", err.msg);
        return 1;
    }
    nn_rng r;
    nn_rng_seed(&r, 1);
    pg_moe_init_params(&m, &r);
    printf("motion generator: %zu parameters; batch %d: %.0f MiB of activations, %.0f MiB of "
           "activation gradients and scratch\n",
           m.n_params, B, m.n_acts * 4.0 / 1048576, m.n_dacts * 4.0 / 1048576);
    size_t ns = (size_t)B * cfg.state, nc = (size_t)B * cfg.window * cfg.control;
    size_t np = (size_t)B * cfg.gating_in, nt = (size_t)B * cfg.output;
    float *state = falloc(ns), *control = falloc(nc), *phase = falloc(np), *target = falloc(nt);
    nn_rng_fill_uniform(&r, state, ns, -1, 1);
    nn_rng_fill_uniform(&r, control, nc, -1, 1);
    nn_rng_fill_uniform(&r, phase, np, -1, 1);
    nn_rng_fill_uniform(&r, target, nt, -1, 1);
    nn_optim_adam opt;
    if (nn_optim_adam_init(&opt, m.n_params, &err) != 0) {
        fprintf(stderr, "bench_moe: %s\n", err.msg);
        return 1;
    }
    bench_train(&m, &opt, B, 1, state, control, phase, target);
    bench_train(&m, &opt, B, 2, state, control, phase, target);
    nn_optim_adam_free(&opt);
    pg_moe_free(&m);
    free(state), free(control), free(phase), free(target);

    bench_gru(B, 1);
    bench_gru(B, 2);
    bench_expert(B, 1);
    bench_expert(B, 2);
    bench_generate(&cfg, 1, 256);
    bench_generate(&cfg, 2, 256);
    return 0;
}
