/* bench_gemm: the cost of deterministic products (nn_gemm) against plain
 * cblas_sgemm on 1 and 2 OpenBLAS threads, over the GEMMs of one training
 * step of each model at the trainers' defaults (PAE batch 512, VQ-VAE 1024,
 * motion generator 2048), shapes as the layers call them (logged from one
 * forward + backward of each model). Prints, per model and mode, the GEMM
 * time of a step, the GEMM-only samples/s it allows and GFLOP/s, and the
 * loss of nn_gemm against plain OpenBLAS on as many threads; never asserts.
 * The GEMMs are ~all of a step's time (bench_pae, bench_vqvae, bench_moe).
 * BENCH_GEMM_REPS (default 2): repetitions, the best one counts.
 * BENCH_GEMM_MODEL: pae, vqvae or moe to run only that one.
 * BENCH_GEMM_VERBOSE=1: also each shape's times and tile grid. */
#include "cli/pg_progress.h"
#include "nn/nn_gemm.h"
#include "nn/nn_rng.h"

#include <cblas.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct call {
    int M, N, K, ta, tb, count; /* count: calls of this shape per step */
} call;

static const call pae[] = {
    {512, 488, 1586, 0, 1, 1}, {512, 488, 1586, 0, 0, 1}, {512, 4758, 1586, 0, 1, 1},
    {512, 1586, 488, 0, 1, 1}, {512, 1586, 488, 0, 0, 1}, {512, 1586, 4758, 0, 1, 1},
    {512, 1586, 4758, 0, 0, 1}, {488, 1586, 512, 1, 0, 1}, {4758, 1586, 512, 1, 0, 1},
    {4096, 62, 61, 0, 1, 1}, {4096, 61, 62, 0, 0, 1}, {1586, 488, 512, 1, 0, 1},
    {1586, 4758, 512, 1, 0, 1}, {0, 0, 0, 0, 0, 0}};
static const call vqvae[] = {
    {512, 666, 1536, 0, 0, 324}, {512, 1536, 666, 0, 1, 162}, {512, 666, 162, 0, 0, 54},
    {512, 162, 666, 0, 1, 54}, {54, 666, 1536, 0, 0, 27}, {512, 450, 1536, 0, 0, 12},
    {512, 1536, 450, 0, 1, 6}, {512, 450, 162, 0, 0, 2}, {512, 162, 450, 0, 1, 2},
    {9216, 256, 1024, 1, 0, 1}, {54, 450, 1536, 0, 0, 1}, {256, 9216, 1024, 1, 0, 1},
    {1024, 9216, 256, 0, 1, 1}, {1024, 9216, 256, 0, 0, 1}, {1024, 256, 9216, 0, 1, 1},
    {1024, 256, 9216, 0, 0, 1}, {1024, 2048, 256, 0, 1, 1}, {0, 0, 0, 0, 0, 0}};
static const call moe[] = {
    {684, 228, 2048, 1, 0, 180}, {2048, 684, 228, 0, 1, 180}, {2048, 228, 684, 0, 0, 180},
    {8, 1024, 2048, 1, 0, 2}, {684, 456, 63488, 1, 0, 2}, {684, 228, 124928, 1, 0, 2},
    {63488, 684, 456, 0, 1, 2}, {63488, 456, 684, 0, 0, 2}, {228, 228, 124928, 1, 0, 2},
    {2048, 8, 1024, 0, 1, 2}, {2048, 1024, 8, 0, 0, 2}, {124928, 684, 228, 0, 1, 2},
    {124928, 228, 684, 0, 0, 2}, {124928, 228, 228, 0, 1, 2}, {124928, 228, 228, 0, 0, 2},
    {8192, 452, 2048, 1, 0, 1}, {8192, 1024, 2048, 1, 0, 1}, {8, 64, 2048, 1, 0, 1},
    {8, 452, 2048, 1, 0, 1}, {64, 64, 2048, 1, 0, 1}, {64, 208, 2048, 1, 0, 1},
    {3648, 1024, 2048, 1, 0, 1}, {228, 456, 2048, 1, 0, 1}, {228, 332, 124928, 1, 0, 1},
    {2048, 8192, 452, 0, 1, 1}, {2048, 8192, 1024, 0, 1, 1}, {2048, 8, 64, 0, 1, 1},
    {2048, 8, 452, 0, 1, 1}, {2048, 64, 8, 0, 0, 1}, {2048, 64, 64, 0, 1, 1},
    {2048, 64, 64, 0, 0, 1}, {2048, 64, 208, 0, 1, 1}, {2048, 456, 228, 0, 0, 1},
    {2048, 452, 8192, 0, 0, 1}, {2048, 452, 8, 0, 0, 1}, {2048, 3648, 1024, 0, 1, 1},
    {2048, 228, 456, 0, 1, 1}, {2048, 1024, 8192, 0, 0, 1}, {2048, 1024, 3648, 0, 0, 1},
    {124928, 228, 332, 0, 1, 1}, {0, 0, 0, 0, 0, 0}};

/* modes: 0/1 plain OpenBLAS on 1/2 threads, 2/3 nn_gemm on 1/2 threads */
static const char *const mode_name[4] = {"OpenBLAS 1 thread ", "OpenBLAS 2 threads",
                                         "nn_gemm  1 thread ", "nn_gemm  2 threads"};

/* Seconds of one shape's calls (count of them) in mode md; best of reps. */
static double time_call(const call *c, int md, nn_gemm *g, int reps, nn_rng *r)
{
    size_t na = (size_t)c->M * c->K, nb = (size_t)c->K * c->N, nc = (size_t)c->M * c->N;
    float *a = malloc(sizeof(float) * na), *b = malloc(sizeof(float) * nb),
          *cc = calloc(nc, sizeof(float));
    if (!a || !b || !cc) {
        free(a), free(b), free(cc);
        return -1.0;
    }
    nn_rng_fill_uniform(r, a, na, -1, 1);
    nn_rng_fill_uniform(r, b, nb, -1, 1);
    CBLAS_TRANSPOSE ta = c->ta ? CblasTrans : CblasNoTrans, tb = c->tb ? CblasTrans : CblasNoTrans;
    int lda = c->ta ? c->M : c->K, ldb = c->tb ? c->K : c->N;
    double best = 1e30;
    for (int rep = 0; rep < reps; rep++) {
        if (md < 2) openblas_set_num_threads(md + 1);
        double t0 = pg_progress_now();
        for (int i = 0; i < c->count; i++) {
            if (md < 2)
                cblas_sgemm(CblasRowMajor, ta, tb, c->M, c->N, c->K, 1.0f, a, lda, b, ldb, 1.0f,
                            cc, c->N);
            else
                nn_gemm_sgemm(&g[md - 2], ta, tb, c->M, c->N, c->K, 1.0f, a, lda, b, ldb, 1.0f, cc,
                              c->N);
        }
        double t = pg_progress_now() - t0;
        if (t < best) best = t;
    }
    free(a), free(b), free(cc);
    return best;
}

static void bench_model(const char *name, const call *calls, int batch, nn_gemm *g, int reps,
                        int verbose)
{
    double t[4] = {0}, flops = 0;
    nn_rng r;
    nn_rng_seed(&r, 5);
    for (const call *c = calls; c->count; c++) {
        flops += 2.0 * c->M * c->N * (double)c->K * c->count;
        double tc[4];
        for (int md = 0; md < 4; md++) t[md] += tc[md] = time_call(c, md, g, reps, &r); /* interleaved */
        if (verbose) {
            int tm, tn;
            nn_gemm_tiles(c->M, c->N, c->K, &tm, &tn);
            printf("  %6d x %5d x %6d %c%c x%-3d tiles %4dx%-4d (%3d)  ms: %8.2f %8.2f %8.2f %8.2f"
                   "  nn_gemm/OpenBLAS 1: %+5.1f %%  2: %+5.1f %%\n",
                   c->M, c->N, c->K, c->ta ? 'T' : 'N', c->tb ? 'T' : 'N', c->count, tm, tn,
                   ((c->M + tm - 1) / tm) * ((c->N + tn - 1) / tn), 1e3 * tc[0], 1e3 * tc[1],
                   1e3 * tc[2], 1e3 * tc[3], 100.0 * (tc[0] / tc[2] - 1.0),
                   100.0 * (tc[1] / tc[3] - 1.0));
        }
    }
    for (int md = 0; md < 4; md++)
        printf("%-6s batch %4d  %s: GEMMs %8.1f ms/step  %7.0f samples/s  %6.1f GFLOP/s%s\n", name,
               batch, mode_name[md], 1e3 * t[md], batch / t[md], flops / t[md] / 1e9,
               "");
    printf("%-6s nn_gemm vs OpenBLAS: 1 thread %+.1f %%, 2 threads %+.1f %% samples/s;"
           " nn_gemm 2 vs OpenBLAS 1: %+.1f %%\n",
           name, 100.0 * (t[0] / t[2] - 1.0), 100.0 * (t[1] / t[3] - 1.0),
           100.0 * (t[0] / t[3] - 1.0));
}

int main(void)
{
    const char *e = getenv("BENCH_GEMM_REPS"), *only = getenv("BENCH_GEMM_MODEL");
    int reps = e && atoi(e) > 0 ? atoi(e) : 2;
    const char *v = getenv("BENCH_GEMM_VERBOSE");
    int verbose = v && *v == '1';
    nn_gemm g[2];
    pg_err err = {0};
    if (nn_gemm_init(&g[0], 1, &err) != 0 || nn_gemm_init(&g[1], 2, &err) != 0) {
        fprintf(stderr, "bench_gemm: %s\n", err.msg);
        return 1;
    }
    if (!only || !strcmp(only, "pae")) bench_model("PAE", pae, 512, g, reps, verbose);
    if (!only || !strcmp(only, "vqvae")) bench_model("VQ-VAE", vqvae, 1024, g, reps, verbose);
    if (!only || !strcmp(only, "moe")) bench_model("MoE", moe, 2048, g, reps, verbose);
    nn_gemm_free(&g[0]);
    nn_gemm_free(&g[1]);
    return 0;
}
