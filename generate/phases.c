/* pg-phases: the phases stage: the phase features of clips from a trained
 * periodic autoencoder (DeepPhase, SPEC §7), skipped when the model's
 * weights and the clip's velocities are unchanged. pg-pae trains the model. */
#include "cli/pg_blas_pin.h"
#include "cli/pg_cli.h"
#include "nn/nn_gemm.h"
#include "cli/pg_opt.h"
#include "cli/pg_pae_opt.h"
#include "cli/pg_provenance.h"
#include "cli/pg_version.h"
#include "models/pae/pg_pae_phase.h"
#include "store/pg_pae_ckpt.h"
#include "store/pg_phase_store.h"
#include "store/pg_stage.h"
#include "store/pg_store.h"
#include "util/pg_json.h"

#include <cblas.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *prog = "pg-phases";

#define PHASES_CODE_VERSION "phases/1"

static void usage(FILE *f)
{
    fprintf(f,
        "Usage: pg-phases --store STORE --model NAME [--clip NAME]... [--split SPLIT] [options]\n"
        "\n"
        "phases: phase (T x 2P), phase_vel (T x 2P) and phase_params (T x 4P) per clip.\n"
        "  -s, --store STORE        the feature store\n"
        "  -m, --model NAME         the trained model\n"
        "  -c, --clip NAME          a clip (repeatable); default: every clip with the feature\n"
        "      --split SPLIT        only clips of this split\n"
        "      --role ROLE          only clips of this role\n"
        "      --weights W          final (the last checkpoint, default) or best (lowest\n"
        "                           validation loss)\n"
        "      --batch N            windows per forward (512)\n"
        "      --threads N          threads of the products (1; any count, the same bytes)\n"
        "      --smooth-cutoff HZ   Butterworth cut-off for phase_vel (3.25)\n"
        "      --force              recompute even when up to date\n"
        "      --record-failure     record a failed clip in the store (stage_run)\n"
        "  -h, --help               show this help\n"
        "      --version            show the version, compiler and BLAS\n"
        "Exit status: 0 done, 1 failure (bad input, a clip failed), 2 usage error.\n");
}

enum { O_SPLIT = 256, O_ROLE, O_WEIGHTS, O_BATCH, O_THREADS, O_CUTOFF, O_FORCE, O_RECORD };

typedef struct phase_opts {
    const char *store, *model, *split, *role, *weights;
    const char **clips;
    size_t nclips;
    int batch, threads, force, record_failure;
    double cutoff;
} phase_opts;

static int phase_params_json(const phase_opts *o, const char *weights, double cutoff,
                             const char *feature, char **out, pg_err *e)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_json_kv_str(&j, "model", o->model);
    pg_json_kv_str(&j, "weights", weights);
    pg_json_kv_str(&j, "feature", feature);
    pg_json_kv_num(&j, "smooth_cutoff_hz", cutoff);
    pg_json_end_object(&j);
    if (pg_json_finish(&j, e) != 0) {
        pg_json_free(&j);
        return -1;
    }
    *out = j.buf;
    return 0;
}

/* 0 done, 1 up to date, -1 failed. */
static int phases_clip(pg_store *s, const phase_opts *o, pg_pae_ckpt_model *lm, const char *params,
                       const char *defaults, int64_t clip, pg_err *e)
{
    pg_clip_info ci;
    if (pg_store_clip_get(s, clip, &ci, e) != 0)
        return -1;
    char vh[17];
    int r = pg_phase_store_input_hash(s, clip, lm->feature, vh, e);
    if (r != 0) {
        if (r == 1)
            pg_err_fail(e, "clip %s has no feature '%s' (run the motion stage first)", ci.name,
                    lm->feature);
        return -1;
    }
    const char *inputs[2] = {lm->hash, vh};
    pg_stage st;
    if (pg_stage_init(&st, s, clip, "phases", PHASES_CODE_VERSION, params, inputs, 2, o->force, e) != 0)
        return -1;
    if (pg_stage_set_defaults(&st, defaults, e) != 0) {
        pg_stage_free(&st);
        return -1;
    }
    if (st.up_to_date) {
        fprintf(stderr, "%s: clip %s: up to date, skipped\n", prog, ci.name);
        pg_stage_free(&st);
        return 1;
    }
    char prov[PG_PROVENANCE_CAP];
    pg_provenance_json(prov, sizeof prov, o->threads);
    if (pg_stage_set_provenance(&st, prov, e) != 0) {
        pg_stage_free(&st);
        return -1;
    }
    pg_mat vel;
    pg_pae_phases ph;
    pg_butter bw;
    memset(&ph, 0, sizeof ph);
    if (ci.fps > 0 && fabs(ci.fps - lm->fps) > 1e-3) {
        pg_err_fail(e, "clip %s is at %g fps, model %s was trained at %g fps", ci.name, ci.fps,
                lm->info.name, lm->fps);
        goto fail;
    }
    if (pg_pae_phase_filter(ci.fps, ci.name, o->cutoff, &bw, e) != 0)
        goto fail;
    if (pg_store_get_matrix(s, clip, lm->feature, &vel, NULL, e) != 0)
        goto fail;
    r = pg_pae_phase_clip(&lm->m, &vel, &bw, &ph, e);
    pg_mat_free(&vel);
    if (r != 0) {
        pg_err_prefix(e, "clip %s", ci.name);
        goto fail;
    }
    if (pg_stage_write_begin(&st, e) != 0)
        goto fail;
    pg_feature_meta meta = pg_stage_meta(&st);
    if (pg_phase_store_put(s, clip, &ph, &meta, e) != 0)
        goto fail;
    if (pg_stage_write_commit(&st, e) != 0)
        goto fail;
    fprintf(stderr, "%s: clip %s: %zu frames of phases\n", prog, ci.name, ph.phase.rows);
    pg_pae_phases_free(&ph);
    pg_stage_free(&st);
    return 0;
fail:
    pg_pae_phases_free(&ph);
    pg_stage_abort(&st, o->record_failure, e->msg);
    pg_stage_free(&st);
    return -1;
}

static const struct option phase_lopts[] = {
    {"store", required_argument, NULL, 's'},     {"model", required_argument, NULL, 'm'},
    {"clip", required_argument, NULL, 'c'},      {"split", required_argument, NULL, O_SPLIT},
    {"role", required_argument, NULL, O_ROLE},   {"weights", required_argument, NULL, O_WEIGHTS},
    {"batch", required_argument, NULL, O_BATCH}, {"threads", required_argument, NULL, O_THREADS},
    {"smooth-cutoff", required_argument, NULL, O_CUTOFF}, {"force", no_argument, NULL, O_FORCE},
    {"record-failure", no_argument, NULL, O_RECORD}, PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'},
    {NULL, 0, NULL, 0}};

int main(int argc, char **argv)
{
    pg_blas_pin(argc, argv); /* the same kernel on every machine: same bytes */
    phase_opts o;
    memset(&o, 0, sizeof o);
    o.weights = "final";
    o.batch = 512;
    o.threads = 1;
    o.cutoff = PG_BUTTER_FC;
    o.clips = calloc((size_t)argc, sizeof *o.clips);
    if (!o.clips) {
        fprintf(stderr, "%s: out of memory\n", prog);
        return 1;
    }
    int c, rc = 2;
    while ((c = getopt_long(argc, argv, "s:m:c:h", phase_lopts, NULL)) != -1) {
        const char *bad = NULL;
        switch (c) {
        case 's': o.store = optarg; break;
        case 'm': o.model = optarg; break;
        case 'c': o.clips[o.nclips++] = optarg; break;
        case O_SPLIT: if (!pg_opt_is_split(optarg)) bad = "split: expected trn, val or tst"; else o.split = optarg; break;
        case O_ROLE: if (!pg_opt_is_role(optarg)) bad = "role: expected main-agent or interloctr"; else o.role = optarg; break;
        case O_WEIGHTS: if (pg_pae_opt_weights(optarg, &o.weights)) bad = PG_PAE_OPT_WEIGHTS_BAD; break;
        case O_BATCH: if (pg_opt_int(optarg, 1, 65536, &o.batch)) bad = "batch: expected 1..65536"; break;
        case O_THREADS: if (pg_opt_int(optarg, 1, 256, &o.threads)) bad = "threads: expected 1..256"; break;
        case O_CUTOFF: if (pg_opt_num(optarg, 1e-6, 1e6, &o.cutoff)) bad = "smooth-cutoff: expected a positive number of Hz"; break;
        case O_FORCE: o.force = 1; break;
        case O_RECORD: o.record_failure = 1; break;
        case PG_VERSION_OPT: rc = pg_version_print(prog); goto out_opts;
        case 'h': usage(stdout); rc = 0; goto out_opts;
        default: usage(stderr); goto out_opts;
        }
        if (bad) {
            fprintf(stderr, "%s: --%s, got '%s'\n", prog, bad, optarg);
            goto out_opts;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s'\n", prog, argv[optind]);
        goto out_opts;
    }
    if (!o.store || !o.model) {
        fprintf(stderr, "%s: phases needs --store STORE and --model NAME (see --help)\n", prog);
        goto out_opts;
    }
    if (o.nclips && (o.split || o.role)) {
        fprintf(stderr, "%s: --clip names clips; --split/--role select them (use one or the other)\n",
                prog);
        goto out_opts;
    }
    pg_err e = pg_cli_err();
    pg_store s;
    if (pg_store_open(&s, o.store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        rc = 1;
        goto out_opts;
    }
    nn_gemm gemm;
    if (nn_gemm_init(&gemm, o.threads, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pg_store_close(&s);
        rc = 1;
        goto out_opts;
    }
    rc = 1;
    pg_pae_ckpt_model lm;
    int64_t *ids = NULL;
    size_t n = 0, failed = 0, done = 0, skipped = 0;
    char *params = NULL, *defaults = NULL;
    if (pg_pae_ckpt_model_load(&s, o.model, o.weights, o.batch, &lm, &e) != 0)
        goto fail;
    lm.m.gemm = &gemm;
    if (phase_params_json(&o, o.weights, o.cutoff, lm.feature, &params, &e) != 0 ||
        phase_params_json(&o, "final", PG_BUTTER_FC, lm.feature, &defaults, &e) != 0)
        goto fail;
    if (o.nclips) {
        ids = calloc(o.nclips, sizeof *ids);
        if (!ids) {
            pg_err_fail(&e, "out of memory");
            goto fail;
        }
        for (size_t i = 0; i < o.nclips; i++) {
            int r = pg_store_clip_find(&s, o.clips[i], &ids[i], &e);
            if (r < 0)
                goto fail;
            if (r == 1) {
                pg_err_fail(&e, "%s: no clip named '%s'", o.store, o.clips[i]);
                goto fail;
            }
        }
        n = o.nclips;
    } else {
        if (pg_phase_store_clips(&s, o.split, o.role, lm.feature, &ids, &n, &e) != 0)
            goto fail;
        if (n == 0) {
            pg_err_fail(&e, "%s: no clip%s%s%s%s has feature '%s' (run the motion stage first)", o.store,
                    o.split ? " of split " : "", o.split ? o.split : "",
                    o.role ? " and role " : "", o.role ? o.role : "", lm.feature);
            goto fail;
        }
    }
    for (size_t i = 0; i < n; i++) {
        e = pg_cli_err();
        int r = phases_clip(&s, &o, &lm, params, defaults, ids[i], &e);
        if (r < 0) {
            fprintf(stderr, "%s: %s\n", prog, e.msg);
            failed++;
        } else if (r == 1) {
            skipped++;
        } else {
            done++;
        }
    }
    if (n > 1)
        fprintf(stderr, "%s: phases of model %s: %zu clips done, %zu up to date, %zu failed\n", prog,
                o.model, done, skipped, failed);
    rc = failed ? 1 : 0;
    goto out;
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
    rc = 1;
out:
    free(params);
    free(defaults);
    free(ids);
    pg_pae_ckpt_model_free(&lm);
    nn_gemm_free(&gemm);
    pg_store_close(&s);
out_opts:
    free(o.clips);
    return rc;
}

