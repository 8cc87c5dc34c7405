/* bench_generate: generation frames/s through pg-generate's own loop
 * (pg_moe_generate) at the reference size (SPEC §7: state 228, control 332
 * x 61 frames, GRU 2 x bidirectional 228, 8 experts of 1024), random
 * weights and control, on one OpenBLAS thread: 8 clips of 60 s (1800
 * frames) one at a time, then all 8 stepping together (one batch per frame:
 * the experts' weights are read once for all of them). The control encoder
 * runs batched over every frame first either way. Prints figures; never
 * asserts. BENCH_GEN_CLIPS / BENCH_GEN_FRAMES change the workload,
 * BENCH_GEN_BATCH the encoder's windows per batch (512, pg-generate's). */
#include "nn_moe.h"
#include "nn_rng.h"
#include "pg_moe_data.h"
#include "pg_moe_gen.h"
#include "pg_progress.h"

#include <cblas.h>
#include <stdio.h>
#include <stdlib.h>

int main(void)
{
    int nclips = getenv("BENCH_GEN_CLIPS") ? atoi(getenv("BENCH_GEN_CLIPS")) : 8;
    int T = getenv("BENCH_GEN_FRAMES") ? atoi(getenv("BENCH_GEN_FRAMES")) : 1800;
    int enc_batch = getenv("BENCH_GEN_BATCH") ? atoi(getenv("BENCH_GEN_BATCH")) : 512;
    if (nclips < 1 || T < 1 || enc_batch < nclips)
        return 0;
    openblas_set_num_threads(1);
    pg_err err = {{0}};
    pg_moe_config c;
    pg_moe_config_default(&c, 228);
    pg_moe m;
    pg_moe_norm norm;
    if (pg_moe_init(&m, &c, enc_batch, &err) != 0 || pg_moe_norm_init(&norm, 228, 16, &err) != 0) {
        fprintf(stderr, "bench_generate: %s\n", err.msg);
        return 1;
    }
    pg_rng rng;
    pg_rng_seed(&rng, 1);
    pg_moe_init_params(&m, &rng);
    pg_moe_gen_clip *clips = calloc((size_t)nclips, sizeof *clips);
    float *control = malloc((size_t)nclips * T * c.control * sizeof(float));
    float *poses = malloc((size_t)nclips * T * c.state * sizeof(float));
    if (!clips || !control || !poses) {
        fprintf(stderr, "bench_generate: out of memory\n");
        return 1;
    }
    for (size_t i = 0; i < (size_t)nclips * T * c.control; i++)
        control[i] = (float)pg_rng_normal(&rng);
    for (int k = 0; k < nclips; k++) {
        clips[k].control = control + (size_t)k * T * c.control;
        clips[k].T = (size_t)T;
        clips[k].poses = poses + (size_t)k * T * c.state;
    }
    /* the control encoder alone, for the split */
    double t0 = pg_now();
    pg_moe_encode_clip(&m, poses, control, T); /* poses as scratch: XC == S */
    double enc = pg_now() - t0;
    t0 = pg_now();
    for (int k = 0; k < nclips; k++)
        if (pg_moe_generate(&m, &norm, &clips[k], 1, 0.5, &err) != 0) {
            fprintf(stderr, "bench_generate: %s\n", err.msg);
            return 1;
        }
    double one = pg_now() - t0;
    t0 = pg_now();
    if (pg_moe_generate(&m, &norm, clips, (size_t)nclips, 0.5, &err) != 0) {
        fprintf(stderr, "bench_generate: %s\n", err.msg);
        return 1;
    }
    double all = pg_now() - t0;
    double frames = (double)nclips * T;
    printf("generation (pg_moe_generate), %d clips of %d frames, 1 thread: control encoder "
           "(batches of %d) %.0f frames/s; one clip at a time %.2f s (%.0f frames/s); %d together %.2f s (%.0f "
           "frames/s)\n", nclips, T, enc_batch, T / enc, one, frames / one, nclips, all, frames / all);
    free(clips), free(control), free(poses);
    pg_moe_norm_free(&norm);
    pg_moe_free(&m);
    return 0;
}
