/* bench_generate: generation frames/s through pg-generate's own loop
 * (pg_moe_generate) at the reference size (SPEC §7: state 228, control 332
 * x 61 frames, GRU 2 x bidirectional 228, 8 experts of 1024), random
 * weights and control, on one OpenBLAS thread: 8 clips of 60 s (1800
 * frames) one at a time, then all 8 stepping together (one batch per frame:
 * the experts' weights are read once for all of them), then twice as many
 * clips together. The control encoder runs batched over every frame first
 * either way; it is also timed alone, and so is one head step, for the
 * split. Every figure is given in wall time and in the process's CPU time
 * (the CPU figure moves less when other jobs share the machine). Prints
 * figures; never asserts. BENCH_GEN_CLIPS / BENCH_GEN_FRAMES change the
 * workload, BENCH_GEN_BATCH the encoder's windows per batch (pg-generate's
 * default). */
#include "models/moe/pg_moe.h"
#include "nn/nn_rng.h"
#include "models/moe/pg_moe_data.h"
#include "models/moe/pg_moe_gen.h"
#include "cli/pg_progress.h"

#include <cblas.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef struct timing {
    double wall, cpu;
} timing;

static double cpu_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static timing start(void) { return (timing){pg_progress_now(), cpu_now()}; }

static timing since(timing t0) { return (timing){pg_progress_now() - t0.wall, cpu_now() - t0.cpu}; }

static void report(const char *what, double frames, timing t)
{
    printf("  %-44s %7.2f s wall %6.0f frames/s | CPU %6.0f frames/s\n", what, t.wall,
           frames / t.wall, frames / t.cpu);
}

static int generate(pg_moe *m, const pg_moe_norm *norm, pg_moe_gen_clip *clips, int n,
                    int together, pg_err *err)
{
    for (int k = 0; k < n; k += together)
        if (pg_moe_generate(m, norm, clips + k, (size_t)(n - k < together ? n - k : together), 0.5,
                            err) != 0)
            return -1;
    return 0;
}

int main(void)
{
    int nclips = getenv("BENCH_GEN_CLIPS") ? atoi(getenv("BENCH_GEN_CLIPS")) : 8;
    int T = getenv("BENCH_GEN_FRAMES") ? atoi(getenv("BENCH_GEN_FRAMES")) : 1800;
    int enc_batch = getenv("BENCH_GEN_BATCH") ? atoi(getenv("BENCH_GEN_BATCH")) : 512;
    int nbig = 2 * nclips;
    if (nclips < 1 || T < 1 || enc_batch < nbig)
        return 0;
    openblas_set_num_threads(1);
    pg_err err = {0};
    pg_moe_config c;
    pg_moe_config_default(&c, 228);
    pg_moe m;
    pg_moe_norm norm;
    if (pg_moe_init(&m, &c, enc_batch, &err) != 0 || pg_moe_data_norm_init(&norm, 228, 16, &err) != 0) {
        fprintf(stderr, "bench_generate: %s\n", err.msg);
        return 1;
    }
    nn_rng rng;
    nn_rng_seed(&rng, 1);
    pg_moe_init_params(&m, &rng);
    pg_moe_gen_clip *clips = calloc((size_t)nbig, sizeof *clips);
    float *control = malloc((size_t)nbig * T * c.control * sizeof(float));
    float *poses = malloc((size_t)nbig * T * c.state * sizeof(float));
    size_t head_in = (size_t)nclips * (c.state + c.xc + c.gating_in);
    float *head = malloc(head_in * sizeof(float)), *out = malloc((size_t)nclips * c.output * sizeof(float));
    if (!clips || !control || !poses || !head || !out) {
        fprintf(stderr, "bench_generate: out of memory\n");
        return 1;
    }
    for (size_t i = 0; i < (size_t)nbig * T * c.control; i++)
        control[i] = (float)nn_rng_normal(&rng);
    for (size_t i = 0; i < head_in; i++)
        head[i] = (float)nn_rng_normal(&rng);
    for (int k = 0; k < nbig; k++) {
        clips[k].control = control + (size_t)k * T * c.control;
        clips[k].T = (size_t)T;
        clips[k].poses = poses + (size_t)k * T * c.state;
    }
    printf("generation (pg_moe_generate), reference size, %d clips of %d frames, 1 thread, "
           "encoder batches of %d windows:\n", nclips, T, enc_batch);
    /* the parts alone, for the split (first a warm-up: the first touch of
     * the activation buffers is not the encoder's cost) */
    pg_moe_encode_clip(&m, poses, control, enc_batch < T ? enc_batch : T);
    timing t0 = start();
    pg_moe_encode_clip(&m, poses, control, T); /* poses as scratch: XC == S */
    report("control encoder alone", T, since(t0));
    int steps = T < 300 ? T : 300;
    const float *st = head, *xc = st + (size_t)nclips * c.state, *ph = xc + (size_t)nclips * c.xc;
    t0 = start();
    for (int i = 0; i < steps; i++)
        pg_moe_predict(&m, out, st, xc, ph, nclips);
    char what[64];
    snprintf(what, sizeof what, "gating + motion networks alone, %d at once", nclips);
    report(what, (double)steps * nclips, since(t0));
    double frames = (double)nclips * T;
    t0 = start();
    if (generate(&m, &norm, clips, nclips, 1, &err) != 0)
        goto fail;
    report("whole generation, one clip at a time", frames, since(t0));
    t0 = start();
    if (generate(&m, &norm, clips, nclips, nclips, &err) != 0)
        goto fail;
    snprintf(what, sizeof what, "whole generation, %d clips together", nclips);
    report(what, frames, since(t0));
    t0 = start();
    if (generate(&m, &norm, clips, nbig, nbig, &err) != 0)
        goto fail;
    snprintf(what, sizeof what, "whole generation, %d clips together", nbig);
    report(what, 2 * frames, since(t0));
    free(clips), free(control), free(poses), free(head), free(out);
    pg_moe_data_norm_free(&norm);
    pg_moe_free(&m);
    return 0;
fail:
    fprintf(stderr, "bench_generate: %s\n", err.msg);
    return 1;
}
