/* pg-generate: gestures of the main agent of a session, as BVH, from a
 * trained motion generator (SPEC §7 "Generation"; FineMotion
 * moe_inference.py).
 *
 * Per session: the control features of its main-agent clip (its own MFCC
 * and GloVe, the codes of its interlocutor's motion) are encoded for every
 * frame at once, batched (the control encoder does not depend on the
 * autoregressive state); then, from the all-zero normalised state and
 * phases, each frame's gating and motion networks run one step, the
 * predicted state becomes the next input and the predicted phases are
 * blended into the phase track (λ). Several sessions step together, so
 * the experts' weights are read once per step for all of them. The states
 * are de-normalised, their 6D rotations turned into Euler angles in each
 * joint's channel order and the rotation convention of the model's rot6d
 * feature, and written into a copy of a template skeleton whose first
 * frame gives every other channel (the root translation, joints outside
 * the state). The loop itself is pg_moe_gen's. */
#include "store/pg_session_store.h"
#include "cli/pg_blas_pin.h"
#include "cli/pg_cli.h"
#include "nn/nn_gemm.h"
#include "models/moe/pg_moe.h"
#include "motion/pg_bvh.h"
#include "motion/pg_butter.h"
#include "store/pg_ckpt.h"
#include "util/pg_file.h"
#include "motion/pg_genea_skeleton.h"
#include "util/pg_json.h"
#include "store/pg_moe_ckpt.h"
#include "store/pg_moe_store.h"
#include "models/moe/pg_moe_gen.h"
#include "motion/pg_motion.h"
#include "cli/pg_opt.h"
#include "cli/pg_progress.h"
#include "cli/pg_version.h"
#include "store/pg_store.h"

#include <cblas.h>
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *prog = "pg-generate";

static void usage(FILE *f)
{
    fprintf(f,
        "Usage: pg-generate --store STORE --model NAME (--session SESSION... | --split SPLIT)\n"
        "                   --out DIR [options]\n"
        "\n"
        "Generates the main agent's motion of each session from its audio and text features\n"
        "and its interlocutor's codes, and writes DIR/<session>_main-agent.bvh.\n"
        "  -s, --store STORE      the feature store\n"
        "  -m, --model NAME       the trained motion generator (pg-moe train)\n"
        "  -S, --session SESSION  a session, e.g. tst_2023_v0_002 (repeatable)\n"
        "      --split SPLIT      every session of the split with a main-agent clip\n"
        "  -o, --out DIR          output folder (created)\n"
        "      --template FILE    BVH whose skeleton and first frame are used (default: the\n"
        "                         built-in GENEA 2023 skeleton)\n"
        "      --lambda X         phase blending: X * predicted + (1 - X) * (previous +\n"
        "                         predicted velocity) (0.5)\n"
        "      --smooth           Butterworth-smooth the generated state (3.25 Hz, as the\n"
        "                         reference: the normalised state, before the inverse)\n"
        "      --seed N           accepted for scripts; generation is deterministic\n"
        "                         (inference mode: no dropout)\n"
        "      --together N       sessions generated in one batch (8)\n"
        "      --batch N          frames per control-encoder batch (512)\n"
        "      --threads N        threads of the products (1; any count, the same bytes)\n"
        "  -h, --help             show this help\n"
        "      --version          show the version, compiler and BLAS\n"
        "Exit status: 0 done, 1 failure (bad input), 2 usage error.\n");
}

/* ------------------------------------------------------------ the model */

typedef struct gen_model {
    pg_moe m;
    nn_gemm gemm;           /* the products' threads (m.gemm points here) */
    pg_moe_norm norm;
    pg_moe_features feats;
    pg_rot_conv conv;
    pg_mat_labels state_labels;
    int P;                  /* phase channels */
    char rot6d[PG_MOE_NAME_MAX];
    char name[256];
} gen_model;

static void gen_model_free(gen_model *g)
{
    pg_moe_free(&g->m);
    nn_gemm_free(&g->gemm);
    pg_moe_data_norm_free(&g->norm);
    pg_mat_labels_free(&g->state_labels);
}

static int split_labels(const char *s, pg_mat_labels *l, pg_err *e)
{
    size_t n = 1;
    for (const char *p = s; *p; p++)
        n += *p == ',';
    if (pg_mat_labels_init(l, n, e) != 0)
        return -1;
    const char *p = s;
    for (size_t i = 0; i < n; i++) {
        const char *q = strchr(p, ',');
        int len = (int)(q ? (size_t)(q - p) : strlen(p));
        if (pg_mat_labels_setf(l, i, e, "%.*s", len, p) != 0)
            return -1;
        p = q ? q + 1 : p + len;
    }
    return 0;
}

static int load_model(pg_store *s, const char *name, int batch, gen_model *g, pg_err *e)
{
    memset(g, 0, sizeof *g);
    snprintf(g->name, sizeof g->name, "%s", name);
    pg_model_info info;
    int r = pg_model_find(s, name, &info, e);
    if (r != 0) {
        if (r == 1)
            pg_err_prefix(e, "--model");
        return -1;
    }
    int rc = -1;
    pg_moe_config c;
    char *labels = NULL;
    if (strcmp(info.kind, "moe") != 0) {
        pg_err_fail(e, "model '%s' is a %s model, not a moe (train one with pg-moe train)", name,
                info.kind);
        goto out;
    }
    if (info.epoch == 0) {
        pg_err_fail(e, "model '%s' has no checkpoint yet (its training has not finished an epoch)",
                name);
        goto out;
    }
    if (pg_moe_ckpt_config_parse(&c, info.config_json, e) != 0) {
        pg_err_prefix(e, "model '%s'", name);
        goto out;
    }
    char st[512], ct[512], conv[32] = "extrinsic";
    if (pg_json_get(info.config_json, "state_features", st, sizeof st) != 0 ||
        pg_json_get(info.config_json, "control_features", ct, sizeof ct) != 0 ||
        pg_json_get(info.config_json, "phase_feature", g->feats.phase, sizeof g->feats.phase) != 0 ||
        pg_json_get(info.config_json, "rot6d_feature", g->rot6d, sizeof g->rot6d) != 0) {
        pg_err_fail(e, "model '%s': its configuration lacks the feature lists", name);
        goto out;
    }
    pg_json_get(info.config_json, "rot6d_convention", conv, sizeof conv);
    g->conv = !strcmp(conv, "intrinsic") ? PG_ROT_INTRINSIC : PG_ROT_EXTRINSIC;
    if (pg_moe_data_parse_list(g->feats.state, &g->feats.nstate, st, "state_features", e) != 0 ||
        pg_moe_data_parse_list(g->feats.control, &g->feats.ncontrol, ct, "control_features", e) != 0)
        goto out;
    size_t cap = 16 * (size_t)c.state + 64;
    labels = malloc(cap);
    if (!labels) {
        pg_err_fail(e, "out of memory");
        goto out;
    }
    if (pg_json_get(info.config_json, "state_labels", labels, cap) != 0 ||
        split_labels(labels, &g->state_labels, e) != 0 ||
        g->state_labels.n != (size_t)c.state) {
        pg_err_fail(e, "model '%s': its configuration's state labels do not match its %d state "
                   "columns", name, c.state);
        goto out;
    }
    if (!g->rot6d[0]) {
        pg_err_fail(e, "model '%s': its state (%s) has no 6D rotations to write as BVH", name, st);
        goto out;
    }
    g->P = (c.output - c.state) / (2 * PG_MOE_FUTURES);
    if (pg_moe_ckpt_model_load(&g->m, &g->norm, s, &info, batch, e) != 0)
        goto out;
    g->m.gemm = &g->gemm;
    if (strcmp(info.status, "done") != 0)
        pg_cli_warn("%s: model %s is still training (epoch %d); its latest checkpoint is used", prog,
                name, info.epoch);
    rc = 0;
out:
    free(labels);
    pg_model_info_free(&info);
    return rc;
}

/* ------------------------------------------------------------ a session */

typedef struct job {
    char session[128];
    pg_moe_clip clip;   /* the control */
    size_t T;           /* frames generated (control rows) */
    float *poses;       /* [T][S] normalised predicted states */
} job;

static void job_free(job *j)
{
    pg_moe_data_clip_free(&j->clip);
    free(j->poses);
    j->poses = NULL;
}

/* Autoregressive generation of n jobs together (pg_moe_gen). */
static int run_jobs(gen_model *g, job *jobs, size_t n, double lambda, pg_err *e)
{
    size_t S = (size_t)g->m.cfg.state;
    pg_moe_gen_clip *gc = calloc(n, sizeof *gc);
    if (!gc)
        return pg_err_fail(e, "out of memory");
    int rc = 0;
    for (size_t k = 0; k < n && rc == 0; k++) {
        job *j = &jobs[k];
        j->T = j->clip.crows;
        j->poses = malloc(j->T * S * sizeof(float));
        if (!j->poses)
            rc = pg_err_fail(e, "out of memory for session %s (%zu frames)", j->session, j->T);
        gc[k].control = j->clip.control;
        gc[k].T = j->T;
        gc[k].poses = j->poses;
    }
    if (rc == 0)
        rc = pg_moe_generate(&g->m, &g->norm, gc, n, lambda, e);
    free(gc);
    return rc;
}

/* De-normalises (after optional smoothing), and writes the BVH. */
static int write_job(gen_model *g, const job *j, const pg_bvh *tmpl, int smooth, const char *path,
                     pg_err *e)
{
    size_t S = (size_t)g->m.cfg.state, T = j->T;
    double *x = malloc(T * S * sizeof *x);
    if (!x)
        return pg_err_fail(e, "out of memory");
    for (size_t k = 0; k < T * S; k++)
        x[k] = j->poses[k];
    if (smooth) {
        pg_butter bw;
        if (pg_butter_design(&bw, PG_BUTTER_FC, PG_BUTTER_DT, e) != 0 ||
            pg_butter_columns(&bw, x, T, S, e) != 0) {
            free(x);
            return -1;
        }
    }
    pg_moe_data_norm_denorm_state(&g->norm, x, T);
    /* the 6D columns: labels "<joint>.a1x" … in groups of 6 */
    size_t n6 = 0;
    for (size_t k = 0; k < S; k++) {
        const char *l = g->state_labels.names[k];
        size_t ln = strlen(l);
        n6 += ln > 4 && l[ln - 4] == '.' && l[ln - 3] == 'a' && (l[ln - 2] == '1' || l[ln - 2] == '2');
    }
    pg_mat m = {0};
    pg_mat_labels lab = {0};
    pg_bvh b = {0};
    int rc = -1;
    if (n6 == 0 || n6 % 6 != 0) {
        pg_err_fail(e, "model '%s': %zu state columns look like 6D rotations (expected a multiple of 6)",
                g->name, n6);
        goto out;
    }
    if (pg_mat_init(&m, T, n6, e) != 0 || pg_mat_labels_init(&lab, n6, e) != 0)
        goto out;
    size_t c6 = 0;
    for (size_t k = 0; k < S; k++) {
        const char *l = g->state_labels.names[k];
        size_t ln = strlen(l);
        if (!(ln > 4 && l[ln - 4] == '.' && l[ln - 3] == 'a' && (l[ln - 2] == '1' || l[ln - 2] == '2')))
            continue;
        if (pg_mat_labels_setf(&lab, c6, e, "%s", l) != 0)
            goto out;
        for (size_t t = 0; t < T; t++)
            pg_mat_row(&m, t)[c6] = (float)x[t * S + k];
        c6++;
    }
    if (pg_bvh_copy_skeleton(&b, tmpl, T, e) != 0)
        goto out;
    for (size_t t = 0; t < T; t++)
        memcpy(b.motion + t * b.nchannels, tmpl->motion, b.nchannels * sizeof(double));
    if (pg_motion_apply_rot6d(&b, &m, &lab, g->conv, e) != 0) {
        pg_err_prefix(e, "template skeleton");
        goto out;
    }
    if (pg_bvh_write(&b, path, e) != 0)
        goto out;
    rc = 0;
out:
    free(x);
    pg_mat_free(&m);
    pg_mat_labels_free(&lab);
    pg_bvh_free(&b);
    return rc;
}

int main(int argc, char **argv)
{
    pg_blas_pin(argc, argv); /* the same kernel on every machine: same bytes */
    enum { O_SPLIT = 256, O_TEMPLATE, O_LAMBDA, O_SMOOTH, O_SEED, O_TOGETHER, O_BATCH, O_THREADS };
    static const struct option lopts[] = {
        {"store", required_argument, NULL, 's'},   {"model", required_argument, NULL, 'm'},
        {"session", required_argument, NULL, 'S'}, {"split", required_argument, NULL, O_SPLIT},
        {"out", required_argument, NULL, 'o'},     {"template", required_argument, NULL, O_TEMPLATE},
        {"lambda", required_argument, NULL, O_LAMBDA}, {"smooth", no_argument, NULL, O_SMOOTH},
        {"seed", required_argument, NULL, O_SEED}, {"together", required_argument, NULL, O_TOGETHER},
        {"batch", required_argument, NULL, O_BATCH}, {"threads", required_argument, NULL, O_THREADS},
        PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'},          {NULL, 0, NULL, 0}};
    const char *store = NULL, *model = NULL, *split = NULL, *outdir = NULL, *tpath = NULL;
    char (*sessions)[128] = calloc((size_t)argc + 1, sizeof *sessions);
    size_t nsess = 0;
    double lambda = 0.5;
    int smooth = 0, together = 8, batch = 512, threads = 1, c;
    if (!sessions) {
        fprintf(stderr, "%s: out of memory\n", prog);
        return 1;
    }
    while ((c = getopt_long(argc, argv, "s:m:S:o:h", lopts, NULL)) != -1) {
        const char *bad = NULL;
        long long seed; /* accepted for scripts; generation is deterministic */
        switch (c) {
        case 's': store = optarg; break;
        case 'm': model = optarg; break;
        case 'S':
            if (!*optarg || strlen(optarg) >= 128) bad = "session: expected a session name (e.g. tst_2023_v0_002)";
            else snprintf(sessions[nsess++], 128, "%s", optarg);
            break;
        case O_SPLIT:
            if (!pg_opt_is_split(optarg)) bad = "split: expected trn, val or tst";
            else split = optarg;
            break;
        case 'o': outdir = optarg; break;
        case O_TEMPLATE: tpath = optarg; break;
        case O_LAMBDA:
            if (pg_opt_num(optarg, 0, 1, &lambda)) bad = "lambda: expected a number in 0..1";
            break;
        case O_SMOOTH: smooth = 1; break;
        case O_SEED:
            if (pg_opt_seed(optarg, &seed)) bad = "seed: expected a non-negative integer";
            break;
        case O_TOGETHER: if (pg_opt_int(optarg, 1, 4096, &together)) bad = "together: expected 1..4096"; break;
        case O_BATCH: if (pg_opt_int(optarg, 1, 65536, &batch)) bad = "batch: expected 1..65536"; break;
        case O_THREADS: if (pg_opt_int(optarg, 1, 256, &threads)) bad = "threads: expected 1..256"; break;
        case PG_VERSION_OPT: free(sessions); return pg_version_print(prog);
        case 'h': usage(stdout); free(sessions); return 0;
        default: usage(stderr); free(sessions); return 2;
        }
        if (bad) {
            fprintf(stderr, "%s: --%s, got '%s'\n", prog, bad, optarg);
            free(sessions);
            return 2;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s'\n", prog, argv[optind]);
        free(sessions);
        return 2;
    }
    if (!store || !model || !outdir || (nsess == 0) == (split == NULL)) {
        fprintf(stderr, "%s: needs --store STORE, --model NAME, --out DIR and one of --session "
                        "SESSION or --split SPLIT (see --help)\n", prog);
        free(sessions);
        return 2;
    }
    pg_err e = pg_cli_err();
    pg_store s;
    pg_bvh tmpl = {0};
    gen_model g;
    memset(&g, 0, sizeof g);
    if (nn_gemm_init(&g.gemm, threads, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        free(sessions);
        return 1;
    }
    job *jobs = NULL;
    int rc = 1;
    if (pg_store_open(&s, store, PG_STORE_READONLY, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        free(sessions);
        return 1;
    }
    if (tpath ? pg_bvh_read(&tmpl, tpath, NULL, &e)
              : pg_bvh_parse(&tmpl, pg_genea_skeleton_bvh, pg_genea_skeleton_bvh_len,
                             "built-in GENEA skeleton", NULL, &e))
        goto fail;
    if (tmpl.nframes == 0) {
        pg_err_fail(&e, "%s: the template has no frame (its first frame gives the channels the model "
                    "does not generate)", tpath);
        goto fail;
    }
    if (split) {
        free(sessions);
        if (pg_session_store_main_sessions(&s, split, &sessions, &nsess, &e) != 0)
            goto fail;
        if (nsess == 0) {
            pg_err_fail(&e, "%s: no session of split %s has a main-agent clip", store, split);
            goto fail;
        }
    }
    if (load_model(&s, model, batch, &g, &e) != 0)
        goto fail;
    if (together > g.m.batch_max)
        together = g.m.batch_max;
    jobs = calloc(nsess, sizeof *jobs);
    if (!jobs) {
        pg_err_fail(&e, "out of memory");
        goto fail;
    }
    /* every session's control first: unknown sessions and missing features
     * fail before any work */
    for (size_t k = 0; k < nsess; k++) {
        char clip[160];
        int64_t id;
        snprintf(jobs[k].session, sizeof jobs[k].session, "%s", sessions[k]);
        snprintf(clip, sizeof clip, "%s_main-agent", sessions[k]);
        int r = pg_store_clip_find(&s, clip, &id, &e);
        if (r < 0)
            goto fail;
        if (r == 1) {
            pg_err_fail(&e, "%s: no session '%s' (no clip %s)", store, sessions[k], clip);
            goto fail;
        }
        if (pg_moe_store_clip_load(&jobs[k].clip, &s, id, &g.feats, 0, &e) != 0)
            goto fail;
        if (jobs[k].clip.Cc != g.m.cfg.control) {
            pg_err_fail(&e, "clip %s: its control features (%s ...) have %d columns, model %s takes %d",
                    clip, g.feats.control[0], jobs[k].clip.Cc, model, g.m.cfg.control);
            goto fail;
        }
    }
    if (mkdir(outdir, 0777) != 0 && errno != EEXIST) {
        pg_err_fail(&e, "%s: cannot create the output folder: %s", outdir, strerror(errno));
        goto fail;
    }
    double t0 = pg_progress_now();
    size_t frames = 0;
    for (size_t k0 = 0; k0 < nsess; k0 += (size_t)together) {
        size_t n = nsess - k0 < (size_t)together ? nsess - k0 : (size_t)together;
        if (run_jobs(&g, jobs + k0, n, lambda, &e) != 0)
            goto fail;
        for (size_t k = k0; k < k0 + n; k++) {
            char path[4096];
            snprintf(path, sizeof path, "%s/%s_main-agent.bvh", outdir, jobs[k].session);
            if (write_job(&g, &jobs[k], &tmpl, smooth, path, &e) != 0) {
                pg_err_prefix(&e, "%s", path);
                goto fail;
            }
            frames += jobs[k].T;
            fprintf(stderr, "%s: wrote %s (%zu frames)\n", prog, path, jobs[k].T);
            job_free(&jobs[k]);
        }
    }
    double secs = pg_progress_now() - t0;
    fprintf(stderr, "%s: %zu session%s, %zu frames in %.2f s (%.0f frames/s, %d at once, %d "
                    "thread%s)\n", prog, nsess, nsess > 1 ? "s" : "", frames, secs,
            secs > 0 ? (double)frames / secs : 0.0, together, threads, threads > 1 ? "s" : "");
    rc = 0;
    goto out;
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
    rc = 1;
out:
    for (size_t k = 0; jobs && k < nsess; k++)
        job_free(&jobs[k]);
    free(jobs);
    gen_model_free(&g);
    pg_bvh_free(&tmpl);
    pg_store_close(&s);
    free(sessions);
    return rc;
}
