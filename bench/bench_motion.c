/* bench_motion: the motion stage on a 60 s synthetic clip with the real
 * GENEA 2023 skeleton (83 joints x 6 channels + 27 End Sites, 1800 frames):
 * parse, every motion feature, and the store write (skeleton rows + four
 * feature matrices in one transaction). Target: <= 60 ms wall for all of
 * it. Prints best-of-N figures; never asserts. */
#include "check.h"
#include "motion/pg_bvh.h"
#include "synth/pg_bvh_synth.h"
#include "motion/pg_fk.h"
#include "motion/pg_motion.h"
#include "cli/pg_progress.h"
#include "store/pg_skeleton.h"
#include "store/pg_store.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int fail(const pg_err *e)
{
    fprintf(stderr, "bench_motion: %s\n", e->msg);
    return 1;
}

int main(void)
{
    pg_err err = {0};
    pg_bvh skel, clip;
    if (pg_bvh_read(&skel, check_data("samples/genea2023_skeleton.bvh"), NULL, &err) != 0)
        return fail(&err);
    if (pg_bvh_synth_genea(&clip, &skel, 1800, 1, &err) != 0)
        return fail(&err);
    char *text;
    size_t len;
    if (pg_bvh_write_format(&clip, &text, &len, &err) != 0)
        return fail(&err);
    printf("clip: %zu joints (incl. End Sites), %zu channels, %zu frames, %.2f MB of text\n",
           clip.njoints, clip.nchannels, clip.nframes, (double)len / 1e6);

    char path[512];
    snprintf(path, sizeof path, "%s/bench.db", check_tmpdir());
    pg_store s;
    if (pg_store_open(&s, path, 0, &err) != 0)
        return fail(&err);
    int64_t id;
    if (pg_store_clip_ensure(&s, "bench_clip", NULL, NULL, NULL, &id, &err) != 0)
        return fail(&err);

    const int runs = 10;
    double best_parse = 1e30, best_pos = 1e30, best_feat = 1e30, best_store = 1e30, best_all = 1e30;
    pg_feature_meta meta = {"motion", "{}", "motion/bench", "0000000000000000"};
    for (int r = 0; r < runs; r++) {
        pg_bvh b;
        pg_motion m;
        double t0 = pg_progress_now();
        if (pg_bvh_parse(&b, text, len, "synthetic.bvh", NULL, &err) != 0)
            return fail(&err);
        double t1 = pg_progress_now();
        if (pg_motion_compute(&m, &b, "synthetic.bvh", NULL, &err) != 0)
            return fail(&err);
        double t2 = pg_progress_now();
        if (pg_store_begin(&s, &err) != 0 || pg_skeleton_put(&s, id, &b, &err) != 0)
            return fail(&err);
        for (int k = 0; k < PG_MOTION_NFEATURES; k++)
            if (pg_store_put_matrix(&s, id, m.f[k].name, &m.f[k].m, &m.f[k].labels, &meta, &err) != 0)
                return fail(&err);
        if (pg_store_commit(&s, &err) != 0)
            return fail(&err);
        double t3 = pg_progress_now();
        /* FK alone (positions of J26, which walks their ancestors) */
        pg_jointset j26;
        size_t idx[26];
        double *pos;
        pg_motion_jointset_builtin(&j26, "J26", &err);
        pg_motion_jointset_resolve(&j26, &b, "synthetic.bvh", "positions", idx, &err);
        double t4 = pg_progress_now();
        if (pg_motion_positions(&b, idx, 26, &pos, &err) != 0)
            return fail(&err);
        double t5 = pg_progress_now();
        free(pos);
        pg_motion_jointset_free(&j26);
        pg_motion_free(&m);
        pg_bvh_free(&b);
        if (t1 - t0 < best_parse) best_parse = t1 - t0;
        if (t2 - t1 < best_feat) best_feat = t2 - t1;
        if (t3 - t2 < best_store) best_store = t3 - t2;
        if (t3 - t0 < best_all) best_all = t3 - t0;
        if (t5 - t4 < best_pos) best_pos = t5 - t4;
    }
    printf("parse:             %7.2f ms\n", best_parse * 1e3);
    printf("motion features:   %7.2f ms  (of which FK positions of J26: %.2f ms)\n", best_feat * 1e3,
           best_pos * 1e3);
    printf("store write:       %7.2f ms  (skeleton + 4 matrices, one transaction)\n",
           best_store * 1e3);
    printf("total:             %7.2f ms  (best of %d; target <= 60 ms)\n", best_all * 1e3, runs);
    pg_store_close(&s);
    free(text);
    pg_bvh_free(&clip);
    pg_bvh_free(&skel);
    return 0;
}
