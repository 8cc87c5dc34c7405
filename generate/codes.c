/* pg-codes: the codes stage — the `codes` feature of main-agent clips from a
 * trained VQ-VAE (pg-vqvae train; SPEC §5, §7). A stage: a clip is skipped
 * when the model's weights and its inference blocks and interlocutor motion
 * are unchanged. Every inference block of the interlocutor's motion is
 * encoded, its nearest enabled code's vector repeated over the block's
 * frames (T x 256), and the code indices (T x 1). Codes unused over the
 * model's training blocks are disabled.
 *
 * Blocks are gathered from the interlocutor's matrix (pg_vqvae_data). */
#include "cli/pg_blas_pin.h"
#include "cli/pg_cli.h"
#include "nn/nn_gemm.h"
#include "cli/pg_opt.h"
#include "cli/pg_provenance.h"
#include "cli/pg_version.h"
#include "models/vqvae/pg_vqvae.h"
#include "store/pg_clip_select_store.h"
#include "store/pg_stage.h"
#include "store/pg_store.h"
#include "store/pg_vqvae_store.h"
#include "store/pg_vqvae_ckpt.h"
#include "util/pg_hash.h"
#include "util/pg_json.h"

#include <cblas.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *prog = "pg-codes";

/* Bump when what the codes stage computes for the same inputs changes. */
#define CODES_CODE_VERSION "codes/1"

static void usage(FILE *f)
{
    fprintf(f,
        "Usage: pg-codes --store STORE --model NAME (--clip NAME... | --split SPLIT | --all) [options]\n"
        "\n"
        "The codes (T x D) and code_index (T x 1) features of main-agent clips, from\n"
        "their interlocutor's motion cut by the inference blocks.\n"
        "  -s, --store STORE        the feature store\n"
        "  -m, --model NAME         the trained model (pg-vqvae train)\n"
        "  -c, --clip NAME          a main-agent clip (repeatable)\n"
        "      --split SPLIT        every main-agent clip of this split\n"
        "      --all                every main-agent clip\n"
        "      --batch N            blocks per forward (64)\n"
        "      --threads N          threads of the products (1; any count, the same bytes)\n"
        "      --force              recompute even when up to date\n"
        "      --record-failure     record a failed clip in the store (stage_run)\n"
        "  -h, --help               show this help\n"
        "      --version            show the version, compiler and BLAS\n"
        "Exit status: 0 done, 1 failure (bad input, a clip failed), 2 usage error.\n");
}

enum { O_SPLIT = 256, O_ALL, O_BATCH, O_THREADS, O_FORCE, O_RECORD };

typedef struct codes_opts {
    const char *store, *model;
    int batch, threads, force, record_failure;
} codes_opts;

typedef struct extractor {
    pg_vqvae m;
    char model_hash[17];
    char feature[64];
    char params[512];   /* the stage's parameters (canonical JSON) */
    int enabled;        /* codes not disabled */
} extractor;

static int extractor_init(extractor *x, pg_store *s, const codes_opts *o, pg_err *e)
{
    memset(x, 0, sizeof *x);
    pg_model_info info;
    int rc = pg_vqvae_ckpt_find(s, o->model, &info, e);
    if (rc != 0) return -1;
    pg_vqvae_config c;
    int ret = -1;
    if (strcmp(info.status, "done") != 0) {
        pg_err_fail(e, "model '%s' has not finished training (epoch %d; pg-vqvae train --resume "
                   "--name %s)", o->model, info.epoch, o->model);
        goto out;
    }
    if (pg_vqvae_ckpt_config_parse(&c, info.config_json, e) != 0 ||
        pg_json_get(info.config_json, "feature", x->feature, sizeof x->feature) != 0) {
        if (!e->msg[0]) pg_err_fail(e, "model configuration: no 'feature'");
        pg_err_prefix(e, "model %s", o->model);
        goto out;
    }
    if (pg_vqvae_ckpt_model_load(&x->m, s, &info, o->batch, &x->enabled, e) != 0) goto out;
    if (x->enabled == 0) {
        pg_err_fail(e, "model %s: no code was used over its training blocks (usage/train is all "
                   "zero)", o->model);
        goto out;
    }
    pg_hash_hex(pg_vqvae_ckpt_extract_hash(&x->m), x->model_hash);
    snprintf(x->params, sizeof x->params, "{\"model\":\"%s\",\"feature\":\"%s\"}", o->model,
             x->feature);
    ret = 0;
out:
    pg_model_info_free(&info);
    return ret;
}

static int put_feature(pg_store *s, int64_t clip, const char *name, const pg_mat *m,
                       const char *label_prefix, const pg_feature_meta *meta, pg_err *e)
{
    pg_mat_labels l;
    if (pg_mat_labels_init(&l, m->cols, e) != 0) return -1;
    int rc = 0;
    for (size_t i = 0; i < m->cols && rc == 0; i++)
        rc = m->cols == 1 ? pg_mat_labels_setf(&l, i, e, "%s", label_prefix)
                          : pg_mat_labels_setf(&l, i, e, "%s%zu", label_prefix, i);
    if (rc == 0) rc = pg_store_put_matrix(s, clip, name, m, &l, meta, e);
    pg_mat_labels_free(&l);
    return rc;
}

/* 0 done, 1 up to date, -1 failed. */
static int codes_clip(pg_store *s, const codes_opts *o, extractor *x, int64_t clip, pg_err *e)
{
    pg_clip_info ci;
    if (pg_store_clip_get(s, clip, &ci, e) != 0) return -1;
    pg_vqvae_data d;
    int64_t partner = 0;
    pg_stage st;
    int stage_ok = 0, rc = -1;
    pg_mat codes = {0}, index = {0};
    size_t *which = NULL;
    int *idx = NULL;
    if (pg_vqvae_store_load_infer(&d, s, clip, x->feature, x->m.cfg.frames, &partner, e) != 0) {
        memset(&d, 0, sizeof d);
        /* a clip that cannot be read is recorded as failed too */
        if (o->record_failure) {
            const char *none[1] = {""};
            if (pg_stage_init(&st, s, clip, "codes", CODES_CODE_VERSION, x->params, none, 1, 1,
                              e) == 0) {
                char prov[PG_PROVENANCE_CAP];
                pg_provenance_json(prov, sizeof prov, o->threads);
                pg_stage_set_provenance(&st, prov, e); /* without it if short of memory */
                char msg[1024];
                snprintf(msg, sizeof msg, "%s", e->msg);
                pg_stage_abort(&st, 1, msg);
                pg_stage_free(&st);
                snprintf(e->msg, sizeof e->msg, "%s", msg);
            }
        }
        return -1;
    }
    if (d.channels != x->m.cfg.in_channels) {
        pg_err_fail(e, "clip %s: feature '%s' of the interlocutor has %d columns, the model takes %d",
                ci.name, x->feature, d.channels, x->m.cfg.in_channels);
        goto out;
    }
    const char *inputs[2] = {x->model_hash, d.key};
    if (pg_stage_init(&st, s, clip, "codes", CODES_CODE_VERSION, x->params, inputs, 2, o->force,
                      e) != 0)
        goto out;
    stage_ok = 1;
    if (st.up_to_date) {
        fprintf(stderr, "%s: clip %s: up to date, skipped\n", prog, ci.name);
        rc = 1;
        goto out;
    }
    char prov[PG_PROVENANCE_CAP];
    pg_provenance_json(prov, sizeof prov, o->threads);
    if (pg_stage_set_provenance(&st, prov, e) != 0) goto abort;
    size_t T = d.mats[0].rows, D = (size_t)x->m.cfg.dim, B = (size_t)o->batch;
    if (pg_mat_init(&codes, T, D, e) != 0 || pg_mat_init(&index, T, 1, e) != 0) goto abort;
    which = malloc(B * sizeof *which);
    idx = malloc(B * sizeof *idx);
    float *xb = malloc(B * (size_t)d.channels * (size_t)d.frames * sizeof *xb);
    unsigned char *seen = calloc((size_t)x->m.cfg.codes, 1);
    if (!which || !idx || !xb || !seen) {
        free(xb), free(seen);
        pg_err_fail(e, "out of memory");
        goto abort;
    }
    int distinct = 0;
    for (size_t i = 0; i < d.nblocks; i += B) {
        size_t n = d.nblocks - i < B ? d.nblocks - i : B;
        for (size_t b = 0; b < n; b++) which[b] = i + b;
        pg_vqvae_data_gather(&d, which, n, xb);
        pg_vqvae_encode(&x->m, xb, (int)n, idx, NULL);
        for (size_t b = 0; b < n; b++) {
            const pg_vq_block *blk = &d.blocks[i + b];
            const float *v = x->m.params.codebook + (size_t)idx[b] * D;
            for (int t = 0; t < blk->len; t++) {
                size_t row = (size_t)blk->start + (size_t)t;
                memcpy(pg_mat_row(&codes, row), v, D * sizeof(float));
                index.data[row] = (float)idx[b];
            }
            distinct += !seen[idx[b]];
            seen[idx[b]] = 1;
        }
    }
    free(xb), free(seen);
    if (pg_stage_write_begin(&st, e) != 0) goto abort;
    pg_feature_meta meta = pg_stage_meta(&st);
    if (put_feature(s, clip, "codes", &codes, "vq", &meta, e) != 0 ||
        put_feature(s, clip, "code_index", &index, "code", &meta, e) != 0) {
        pg_store_rollback(s);
        goto abort;
    }
    if (pg_stage_write_commit(&st, e) != 0) goto abort;
    char partner_name[256];
    pg_clip_info pi;
    snprintf(partner_name, sizeof partner_name, "%s",
             pg_store_clip_get(s, partner, &pi, e) == 0 ? pi.name : "?");
    fprintf(stderr, "%s: clip %s: %zu blocks over %s, %d distinct codes; codes %zu x %zu\n",
            prog, ci.name, d.nblocks, partner_name, distinct, T, D);
    rc = 0;
    goto out;
abort:
    pg_stage_abort(&st, o->record_failure, e->msg);
out:
    if (stage_ok) pg_stage_free(&st);
    pg_mat_free(&codes);
    pg_mat_free(&index);
    free(which);
    free(idx);
    pg_vqvae_data_free(&d);
    return rc;
}

static int cmd_codes(int argc, char **argv)
{
    static const struct option lopts[] = {
        {"store", required_argument, NULL, 's'},   {"model", required_argument, NULL, 'm'},
        {"clip", required_argument, NULL, 'c'},    {"split", required_argument, NULL, O_SPLIT},
        {"all", no_argument, NULL, O_ALL},         {"batch", required_argument, NULL, O_BATCH},
        {"threads", required_argument, NULL, O_THREADS},
        {"force", no_argument, NULL, O_FORCE},     {"record-failure", no_argument, NULL, O_RECORD},
        PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'},          {NULL, 0, NULL, 0}};
    codes_opts o = {.batch = 64, .threads = 1};
    const char *split = NULL;
    int all = 0, c;
    size_t nclips = 0;
    char **clips = calloc((size_t)argc + 1, sizeof *clips);
    if (!clips) {
        fprintf(stderr, "%s: out of memory\n", prog);
        return 1;
    }
    optind = 0;
    while ((c = getopt_long(argc, argv, "s:m:c:h", lopts, NULL)) != -1) {
        const char *bad = NULL;
        switch (c) {
        case 's': o.store = optarg; break;
        case 'm': o.model = optarg; break;
        case 'c': clips[nclips++] = optarg; break;
        case O_SPLIT:
            if (!pg_opt_is_split(optarg)) bad = "split: expected trn, val or tst";
            else split = optarg;
            break;
        case O_ALL: all = 1; break;
        case O_BATCH: if (pg_opt_int(optarg, 1, 65536, &o.batch)) bad = "batch: expected 1..65536"; break;
        case O_THREADS: if (pg_opt_int(optarg, 1, 256, &o.threads)) bad = "threads: expected 1..256"; break;
        case O_FORCE: o.force = 1; break;
        case O_RECORD: o.record_failure = 1; break;
        case PG_VERSION_OPT: free(clips); return pg_version_print(prog);
        case 'h': usage(stdout); free(clips); return 0;
        default: usage(stderr); free(clips); return 2;
        }
        if (bad) {
            fprintf(stderr, "%s: --%s, got '%s'\n", prog, bad, optarg);
            free(clips);
            return 2;
        }
    }
    const char *why = NULL;
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s'\n", prog, argv[optind]);
        free(clips);
        return 2;
    }
    if (!o.store) why = "codes: expected --store STORE";
    else if (!o.model) why = "codes: expected --model NAME";
    else if ((nclips > 0) + (split != NULL) + all != 1)
        why = "codes: expected one of --clip NAME..., --split SPLIT or --all";
    if (why) {
        fprintf(stderr, "%s: %s (see --help)\n", prog, why);
        free(clips);
        return 2;
    }
    pg_err e = pg_cli_err();
    pg_store s;
    if (pg_store_open(&s, o.store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        free(clips);
        return 1;
    }
    nn_gemm gemm;
    if (nn_gemm_init(&gemm, o.threads, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pg_store_close(&s);
        free(clips);
        return 1;
    }
    int64_t *ids = NULL;
    size_t n = 0;
    int exit_code = 1, failed = 0;
    extractor x;
    memset(&x, 0, sizeof x);
    if (nclips) {
        ids = calloc(nclips, sizeof *ids);
        if (!ids) {
            pg_err_fail(&e, "out of memory");
            goto fail;
        }
        for (size_t i = 0; i < nclips; i++) {
            int r = pg_store_clip_find(&s, clips[i], &ids[i], &e);
            if (r == 1) pg_err_fail(&e, "%s: no clip named '%s'", o.store, clips[i]);
            if (r != 0) goto fail;
        }
        n = nclips;
    } else {
        if (pg_clip_select_store_main_agents(&s, split, &ids, &n, &e) != 0) goto fail;
        if (n == 0) {
            pg_err_fail(&e, "%s: no main-agent clips%s%s", o.store, split ? " in split " : "",
                    split ? split : "");
            goto fail;
        }
    }
    if (extractor_init(&x, &s, &o, &e) != 0) goto fail;
    x.m.gemm = &gemm;
    for (size_t i = 0; i < n; i++) {
        pg_err ce = pg_cli_err();
        if (codes_clip(&s, &o, &x, ids[i], &ce) < 0) {
            fprintf(stderr, "%s: %s\n", prog, ce.msg);
            failed++;
        }
    }
    exit_code = failed ? 1 : 0;
    goto done;
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
done:
    pg_vqvae_free(&x.m);
    nn_gemm_free(&gemm);
    free(ids);
    free(clips);
    pg_store_close(&s);
    return exit_code;
}

int main(int argc, char **argv)
{
    pg_blas_pin(argc, argv); /* the same kernel on every machine: same bytes */
    return cmd_codes(argc, argv);
}
