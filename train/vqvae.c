/* pg-vqvae: the VQ-VAE of the interlocutor codes (SPEC §5, §7) over the store.
 *
 *   train   trains the VQ-VAE on the training blocks of a split (both roles:
 *           each block is a piece of a clip's vq_rotvec, padded to 18 frames),
 *           with a checkpoint in the store after every epoch (parameters, Adam
 *           state, EMA statistics, trainer state, log with the codebook usage),
 *           resumable bit for bit; --init-from starts from an earlier model.
 *           When training ends, the codes used over the training blocks are
 *           counted with the final weights; extraction disables the others.
 *   codes   the `codes` feature of main-agent clips (a stage: skipped when the
 *           model's weights and the clip's inference blocks and interlocutor
 *           motion are unchanged): every inference block of the interlocutor's
 *           motion is encoded, its nearest enabled code's vector repeated over
 *           the block's frames (T x 256), and the code indices (T x 1).
 *
 * Batches are gathered on the fly from the clips' matrices (pg_vqdata). */
#include "store/pg_store_sql.h"
#include "cli/pg_cli.h"
#include "nn/nn_optim.h"
#include "nn/nn_rng.h"
#include "models/vqvae/pg_vqvae.h"
#include "store/pg_ckpt.h"
#include "util/pg_hash.h"
#include "util/pg_json.h"
#include "cli/pg_opt.h"
#include "cli/pg_progress.h"
#include "store/pg_stage.h"
#include "store/pg_store.h"
#include "cli/pg_train_opts.h"
#include "cli/pg_trainer.h"
#include "store/pg_vqdata.h"
#include "store/pg_vqvae_ckpt.h"

#include <cblas.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *prog = "pg-vqvae";

/* Bump when what the codes stage computes for the same inputs changes. */
#define CODES_CODE_VERSION "codes/1"

static void usage(FILE *f)
{
    fprintf(f,
        "Usage: pg-vqvae train --store STORE --name NAME [options]\n"
        "       pg-vqvae codes --store STORE --model NAME (--clip NAME... | --split SPLIT | --all) [options]\n"
        "\n"
        "train: the VQ-VAE on the training blocks (pg-blocks) of a split, both roles; a\n"
        "checkpoint in the store after every epoch. Defaults are the reference's.\n"
        "  -s, --store STORE        the feature store\n"
        "  -n, --name NAME          model name\n"
        "      --split SPLIT        training split (trn)\n"
        "      --val-split SPLIT    validation split (val; 'none': no validation)\n"
        "      --role ROLE          only blocks of main-agent or interloctr motion (default both)\n"
        "      --feature NAME       input feature (vq_rotvec)\n"
        "      --epochs N           epochs at most (1000, PyTorch Lightning's default limit)\n"
        "      --early-stopping N   stop after N epochs without a lower validation loss\n"
        "                           (20, the reference's; 0: off)\n"
        "      --batch N            batch size (1024)\n"
        "      --lr X               Adam learning rate (1e-3)\n"
        "      --seed N             seed of initialisation, shuffles and code re-inits (1)\n"
        "      --threads N          OpenBLAS threads (default: the processors online)\n"
        "      --frames N           frames of a padded block (18)\n"
        "      --hidden N           convolution channels (512)\n"
        "      --kernel N           convolution kernel, odd (3)\n"
        "      --codes N            codebook entries (2048)\n"
        "      --dim N              code size (256)\n"
        "      --beta X             weight of mean((z_q - sg(z))^2) (0.25)\n"
        "      --decay X            EMA decay (0.99)\n"
        "      --epsilon X          EMA additive smoothing (1e-9)\n"
        "      --reset MODE         stats (default: a re-initialised code also gets fresh EMA\n"
        "                           statistics) or reference (weights only: the next EMA update\n"
        "                           overwrites them)\n"
        "      --reset-count X      cluster size of a re-initialised code (1)\n"
        "      --no-codebook-adam   leave the codebook to the EMA (the reference also steps it\n"
        "                           with Adam)\n"
        "      --max-batches N      at most N batches per epoch (tests, quick looks)\n"
        "      --log-every SECONDS  progress line interval within an epoch (10; 0: off)\n"
        "      --resume             continue the interrupted or finished run NAME\n"
        "                           (--epochs may extend it; its other options are kept)\n"
        "      --update             train only if needed: nothing when NAME is complete with\n"
        "                           the same options and data, resume when it was interrupted,\n"
        "                           else train it again (for pipelines)\n"
        "      --replace            delete an existing model NAME first\n"
        "      --init-from MODEL    start from MODEL's weights and EMA statistics (incremental\n"
        "                           retraining; the new model records MODEL as its parent)\n"
        "      --print-key          print the training key (options, data, parent) that\n"
        "                           --update compares, and exit (for pipelines)\n"
        "\n"
        "codes: the codes (T x D) and code_index (T x 1) features of main-agent clips, from\n"
        "their interlocutor's motion cut by the inference blocks.\n"
        "  -m, --model NAME         the trained model\n"
        "  -c, --clip NAME          a main-agent clip (repeatable)\n"
        "      --split SPLIT        every main-agent clip of this split\n"
        "      --all                every main-agent clip\n"
        "      --batch N            blocks per forward (64)\n"
        "      --threads N          OpenBLAS threads (1)\n"
        "      --force              recompute even when up to date\n"
        "      --record-failure     record a failed clip in the store (stage_run)\n"
        "  -h, --help               show this help\n"
        "Exit status: 0 done, 1 failure (bad input, a clip failed), 2 usage error.\n");
}

/* ---------------------------------------------------------------- options */

typedef struct train_opts {
    pg_train_opts c; /* --name, --split, --epochs, ... (pg_train_opts.h) */
    pg_vqvae_config arch; /* in_channels comes from the data */
} train_opts;

static void train_defaults(train_opts *o)
{
    memset(o, 0, sizeof *o);
    snprintf(o->c.feature, sizeof o->c.feature, "vq_rotvec");
    snprintf(o->c.split, sizeof o->c.split, "trn");
    snprintf(o->c.val_split, sizeof o->c.val_split, "val");
    o->c.epochs = 1000;
    o->c.early_stopping = 20;
    o->c.batch = 1024;
    o->c.lr = 1e-3;
    o->c.seed = 1;
    o->c.log_every = 10.0;
    pg_vqvae_config_default(&o->arch);
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    o->c.threads = n < 1 ? 1 : n > 64 ? 64 : (int)n;
}

enum {
    /* the shared options first, in pg_train_opts.h's order */
    O_SPLIT = PG_TRAIN_O_SPLIT, O_VAL, O_ROLE, O_FEATURE, O_EPOCHS, O_BATCH, O_LR, O_SEED,
    O_THREADS, O_EARLY, O_MAXB, O_LOGEVERY, O_RESUME, O_UPDATE, O_REPLACE, O_INIT, O_PRINTKEY,
    O_FRAMES, O_HIDDEN, O_KERNEL, O_CODES, O_DIM, O_BETA, O_DECAY, O_EPSILON, O_RESET,
    O_RESETCOUNT, O_NOCBADAM, O_ALL, O_FORCE, O_RECORD
};

static const struct option train_lopts[] = {
    {"store", required_argument, NULL, 's'},       {"name", required_argument, NULL, 'n'},
    {"split", required_argument, NULL, O_SPLIT},   {"val-split", required_argument, NULL, O_VAL},
    {"role", required_argument, NULL, O_ROLE},     {"feature", required_argument, NULL, O_FEATURE},
    {"epochs", required_argument, NULL, O_EPOCHS}, {"early-stopping", required_argument, NULL, O_EARLY},
    {"batch", required_argument, NULL, O_BATCH},   {"lr", required_argument, NULL, O_LR},
    {"seed", required_argument, NULL, O_SEED},     {"threads", required_argument, NULL, O_THREADS},
    {"frames", required_argument, NULL, O_FRAMES}, {"hidden", required_argument, NULL, O_HIDDEN},
    {"kernel", required_argument, NULL, O_KERNEL}, {"codes", required_argument, NULL, O_CODES},
    {"dim", required_argument, NULL, O_DIM},       {"beta", required_argument, NULL, O_BETA},
    {"decay", required_argument, NULL, O_DECAY},   {"epsilon", required_argument, NULL, O_EPSILON},
    {"reset", required_argument, NULL, O_RESET},   {"reset-count", required_argument, NULL, O_RESETCOUNT},
    {"no-codebook-adam", no_argument, NULL, O_NOCBADAM},
    {"max-batches", required_argument, NULL, O_MAXB},
    {"log-every", required_argument, NULL, O_LOGEVERY},
    {"resume", no_argument, NULL, O_RESUME},       {"update", no_argument, NULL, O_UPDATE},
    {"replace", no_argument, NULL, O_REPLACE},     {"init-from", required_argument, NULL, O_INIT},
    {"print-key", no_argument, NULL, O_PRINTKEY},
    {"help", no_argument, NULL, 'h'},              {NULL, 0, NULL, 0}};

/* The options of this trainer only (pg_train_own_fn). */
static int train_own(void *opts, int c, const char *arg, const char **bad, pg_err *e)
{
    train_opts *o = opts;
    (void)e; /* no option of its own is copied */
    pg_vqvae_config *a = &o->arch;
    switch (c) {
    case O_FRAMES: if (pg_opt_int(arg, 1, 4096, &a->frames)) *bad = "frames: expected 1..4096"; break;
    case O_HIDDEN: if (pg_opt_int(arg, 1, 8192, &a->hidden)) *bad = "hidden: expected 1..8192"; break;
    case O_KERNEL:
        if (pg_opt_int(arg, 1, 4095, &a->kernel) || a->kernel % 2 == 0) *bad = "kernel: expected an odd number 1..4095";
        break;
    case O_CODES: if (pg_opt_int(arg, 1, 65536, &a->codes)) *bad = "codes: expected 1..65536"; break;
    case O_DIM: if (pg_opt_int(arg, 1, 8192, &a->dim)) *bad = "dim: expected 1..8192"; break;
    case O_BETA: if (pg_opt_num(arg, 0, 1e6, &a->beta)) *bad = "beta: expected a number in 0..1e6"; break;
    case O_DECAY:
        if (pg_opt_num(arg, 0, 1, &a->decay) || a->decay >= 1) *bad = "decay: expected 0 <= decay < 1";
        break;
    case O_EPSILON:
        if (pg_opt_num(arg, 0, 1, &a->epsilon) || a->epsilon <= 0) *bad = "epsilon: expected 0 < epsilon <= 1";
        break;
    case O_RESET:
        if (!strcmp(arg, "stats")) a->reset_stats = 1;
        else if (!strcmp(arg, "reference")) a->reset_stats = 0;
        else *bad = "reset: expected stats or reference";
        break;
    case O_RESETCOUNT: if (pg_opt_num(arg, 0, 1e9, &a->reset_count)) *bad = "reset-count: expected a number in 0..1e9"; break;
    case O_NOCBADAM: a->codebook_adam = 0; break;
    default: return 1;
    }
    return 0;
}

/* Applies argv's options on top of o (so a resumed run can re-apply them
 * over its stored configuration). Returns 0, -1 after --help, or the exit
 * code 2. */
static int parse_train(int argc, char **argv, train_opts *o, const char **store)
{
    return pg_train_opts_parse(argc, argv, prog, train_lopts, &o->c, store, train_own, o, usage);
}

/* The options that shape the weights, as canonical JSON (the training key is
 * its hash with the data's). Epochs, threads and the log interval are left
 * out: a longer run passes through the same weights, and --resume may extend
 * a run. */
static void key_json(const void *opts, pg_json *j)
{
    const train_opts *o = opts;
    pg_vqvae_ckpt_config_json(&o->arch, j);
    pg_json_kv_str(j, "feature", o->c.feature);
    pg_json_kv_str(j, "split", o->c.split);
    pg_json_kv_str(j, "val_split", o->c.val_split);
    pg_json_kv_str(j, "role", o->c.role);
    pg_json_kv_int(j, "batch", o->c.batch);
    pg_json_kv_num(j, "lr", o->c.lr);
    pg_json_kv_int(j, "seed", o->c.seed);
    pg_json_kv_int(j, "early_stopping", o->c.early_stopping);
    pg_json_kv_int(j, "max_batches", o->c.max_batches);
    pg_json_kv_str(j, "init_from", o->c.init_from);
}

static int config_json(const train_opts *o, const char *train_key, const char *data_key,
                       const char *parent_hash, char **out, pg_err *e)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    key_json(o, &j);
    pg_json_kv_int(&j, "epochs", o->c.epochs);
    pg_json_kv_int(&j, "threads", o->c.threads);
    pg_json_kv_str(&j, "train_key", train_key);
    pg_json_kv_str(&j, "data_key", data_key);
    pg_json_kv_str(&j, "parent_hash", parent_hash);
    pg_json_end_object(&j);
    if (pg_json_finish(&j, e) != 0) {
        pg_json_free(&j);
        return -1;
    }
    *out = j.buf;
    return 0;
}

/* A stored configuration back into options. */
static int opts_from_json(train_opts *o, const char *json, pg_err *e)
{
    if (pg_vqvae_ckpt_config_parse(&o->arch, json, e) != 0) return -1;
    const pg_config_str strs[] = {
        {"feature", o->c.feature, sizeof o->c.feature}, {"split", o->c.split, sizeof o->c.split},
        {"val_split", o->c.val_split, sizeof o->c.val_split}, {"role", o->c.role, sizeof o->c.role},
        {"init_from", o->c.init_from, sizeof o->c.init_from}};
    if (pg_train_opts_config_get_strs(json, strs, sizeof strs / sizeof strs[0], e) != 0)
        return -1;
    const pg_config_int ints[] = {
        {"batch", &o->c.batch}, {"early_stopping", &o->c.early_stopping},
        {"max_batches", &o->c.max_batches}, {"epochs", &o->c.epochs}, {"threads", &o->c.threads}};
    if (pg_train_opts_config_get_ints(json, ints, sizeof ints / sizeof ints[0], e) != 0)
        return -1;
    const pg_config_num nums[] = {{"lr", &o->c.lr}};
    if (pg_train_opts_config_get_nums(json, nums, 1, 10, e) != 0)
        return -1;
    return pg_train_opts_config_get_seed(json, &o->c.seed, e);
}

/* -------------------------------------------------------------- training */

typedef struct trainer {
    pg_vqvae m;
    nn_optim_adam opt;
    float *usage;           /* [N] samples per code over the training blocks (final) */
    pg_vqvae_train_state st;
    pg_vqvae_tensors tt;    /* what a checkpoint holds */
    float *x;               /* [batch][C][T] */
    float *fresh;           /* [N][D] draws for re-initialised codes */
    size_t *perm;           /* [train samples] */
} trainer;

static void trainer_free(trainer *t)
{
    pg_vqvae_free(&t->m);
    nn_optim_adam_free(&t->opt);
    free(t->usage);
    free(t->x);
    free(t->fresh);
    free(t->perm);
    memset(t, 0, sizeof *t);
}

static int trainer_init(trainer *t, const train_opts *o, size_t nsamples, pg_err *e)
{
    memset(t, 0, sizeof *t);
    if (pg_vqvae_init(&t->m, &o->arch, o->c.batch, e) != 0 ||
        nn_optim_adam_init(&t->opt, t->m.n_params, e) != 0)
        return -1;
    size_t N = (size_t)o->arch.codes, D = (size_t)o->arch.dim;
    t->usage = calloc(N, sizeof *t->usage);
    t->x = malloc((size_t)o->c.batch * (size_t)o->arch.in_channels * (size_t)o->arch.frames *
                  sizeof *t->x);
    t->fresh = malloc(N * D * sizeof *t->fresh);
    t->perm = malloc((nsamples ? nsamples : 1) * sizeof *t->perm);
    if (!t->usage || !t->x || !t->fresh || !t->perm)
        return pg_err_fail(e, "out of memory for training buffers");
    pg_vqvae_ckpt_tensors_add(&t->tt, &t->m, "param/", t->m.params_mem);
    pg_vqvae_ckpt_tensors_add(&t->tt, &t->m, "adam_m/", t->opt.m);
    pg_vqvae_ckpt_tensors_add(&t->tt, &t->m, "adam_v/", t->opt.v);
    pg_vqvae_ckpt_tensors_add_state(&t->tt, &t->m, t->usage);
    t->st.best_val = NAN;
    return 0;
}

typedef struct eval_sums {
    double loss, recon, qloss;
} eval_sums;

/* Mean loss over every block of a set, in batches, in order; no EMA, no
 * counting. */
static eval_sums evaluate(trainer *t, const pg_vqdata *d, int batch)
{
    eval_sums r = {0, 0, 0};
    size_t *idx = malloc((size_t)batch * sizeof *idx);
    if (!idx) return (eval_sums){NAN, NAN, NAN};
    for (size_t i = 0; i < d->nblocks; i += (size_t)batch) {
        size_t B = d->nblocks - i < (size_t)batch ? d->nblocks - i : (size_t)batch;
        for (size_t b = 0; b < B; b++) idx[b] = i + b;
        pg_vqdata_gather(d, idx, B, t->x);
        double l = pg_vqvae_forward(&t->m, t->x, (int)B, 0);
        r.loss += l * (double)B;
        r.recon += (double)t->m.recon * (double)B;
        r.qloss += (double)t->m.qloss * (double)B;
    }
    free(idx);
    double n = (double)d->nblocks;
    r.loss /= n, r.recon /= n, r.qloss /= n;
    return r;
}

/* Samples per code over every block of d with the current weights (all
 * codes enabled). Returns the codes used. */
static int count_usage(trainer *t, const pg_vqdata *d, int batch)
{
    int N = t->m.cfg.codes, used = 0;
    memset(t->usage, 0, sizeof(float) * (size_t)N);
    memset(t->m.disabled, 0, (size_t)N);
    size_t *idx = malloc((size_t)batch * sizeof *idx);
    int *codes = malloc((size_t)batch * sizeof *codes);
    if (!idx || !codes) {
        free(idx), free(codes);
        return -1;
    }
    for (size_t i = 0; i < d->nblocks; i += (size_t)batch) {
        size_t B = d->nblocks - i < (size_t)batch ? d->nblocks - i : (size_t)batch;
        for (size_t b = 0; b < B; b++) idx[b] = i + b;
        pg_vqdata_gather(d, idx, B, t->x);
        pg_vqvae_encode(&t->m, t->x, (int)B, codes, NULL);
        for (size_t b = 0; b < B; b++) t->usage[codes[b]] += 1.0f;
    }
    for (int k = 0; k < N; k++) used += t->usage[k] > 0;
    free(idx), free(codes);
    return used;
}

/* A model of another kind under this name is an error naming it. */
static int find_vqvae(pg_store *s, const char *name, pg_model_info *info, pg_err *e)
{
    int rc = pg_model_find(s, name, info, e);
    if (rc != 0) return rc;
    if (strcmp(info->kind, "vqvae") != 0) {
        pg_err_fail(e, "%s: model '%s' is a %s model, not a VQ-VAE", s->path, name, info->kind);
        pg_model_info_free(info);
        return -1;
    }
    return 0;
}

static int train_key_of(const train_opts *o, const char *data_key, const char *val_key,
                        const char *parent_hash, char out[17], pg_err *e)
{
    pg_json j;
    if (pg_trainer_key_object(key_json, o, &j, e) != 0)
        return -1;
    const char *parts[4] = {j.buf, data_key, val_key, parent_hash};
    pg_stage_key(out, parts, 4);
    pg_json_free(&j);
    return 0;
}

static void print_epoch(int epoch, int epochs, const pg_train_log *l, double recon, double ql,
                        double val, int used, int codes, int reset, double sps)
{
    fprintf(stderr, "%s: epoch %d/%d: loss %.6g (recon %.6g, q %.6g)", prog, epoch, epochs,
            l->train_loss, recon, ql);
    if (!isnan(val)) fprintf(stderr, ", val %.6g", val);
    fprintf(stderr, ", codes used %d/%d (%.1f%%), %d re-initialised, %.0f samples/s\n", used,
            codes, 100.0 * used / codes, reset, sps);
}

static int cmd_train(int argc, char **argv)
{
    train_opts o;
    train_defaults(&o);
    const char *store = NULL;
    int rc = parse_train(argc, argv, &o, &store);
    if (rc) return rc < 0 ? 0 : rc;
    if (!store) {
        fprintf(stderr, "%s: train: expected --store STORE (see --help)\n", prog);
        return 2;
    }
    if (!o.c.name[0]) {
        fprintf(stderr, "%s: train: expected --name NAME (see --help)\n", prog);
        return 2;
    }
    if (o.c.resume + o.c.update + o.c.replace > 1) {
        fprintf(stderr, "%s: train: --resume, --update and --replace exclude each other\n", prog);
        return 2;
    }
    if (o.c.resume && o.c.init_from[0]) {
        fprintf(stderr, "%s: train: --resume continues a model; --init-from starts a new one\n",
                prog);
        return 2;
    }
    pg_err e = pg_cli_err();
    pg_store s;
    if (pg_store_open(&s, store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    int exit_code = 1;
    pg_vqdata train = {0}, val = {0};
    trainer t;
    memset(&t, 0, sizeof t);
    pg_model_info info, parent;
    memset(&info, 0, sizeof info);
    memset(&parent, 0, sizeof parent);
    char *cfg = NULL;
    int have_parent = 0;

    int found = find_vqvae(&s, o.c.name, &info, &e);
    if (found < 0) goto fail;
    char not_found[sizeof e.msg];
    snprintf(not_found, sizeof not_found, "%s", found ? e.msg : "");
    e.msg[0] = '\0';
    if (o.c.resume) {
        if (found == 1) {
            pg_err_fail(&e, "--resume: %s", not_found);
            goto fail;
        }
        train_opts stored = o;
        if (opts_from_json(&stored, info.config_json, &e) != 0) goto fail;
        /* the command line's options over the stored ones */
        const char *st2 = NULL;
        if (parse_train(argc, argv, &stored, &st2) != 0) goto fail;
        stored.c.resume = 1;
        o = stored;
    } else if (found == 0 && !o.c.update && !o.c.replace && !o.c.print_key) {
        pg_err_fail(&e, "%s: a model named '%s' exists already (use --resume, --update or "
                    "--replace, or another --name)", store, o.c.name);
        goto fail;
    }
    openblas_set_num_threads(o.c.threads);

    /* the data */
    int dflags = o.c.print_key ? PG_VQDATA_KEY_ONLY : 0;
    int dr = pg_vqdata_load_train(&train, &s, o.c.split, o.c.role[0] ? o.c.role : NULL, o.c.feature,
                                  o.arch.frames, dflags, &e);
    if (dr != 0) goto fail;
    if (o.c.resume && o.arch.in_channels != train.channels) {
        pg_err_fail(&e, "model '%s' takes %d channels, feature '%s' has %d", o.c.name,
                o.arch.in_channels, o.c.feature, train.channels);
        goto fail;
    }
    o.arch.in_channels = train.channels;
    int validate = 0;
    if (strcmp(o.c.val_split, "none") != 0) {
        dr = pg_vqdata_load_train(&val, &s, o.c.val_split, o.c.role[0] ? o.c.role : NULL, o.c.feature,
                                  o.arch.frames, dflags, &e);
        if (dr < 0) goto fail;
        if (dr == 1 && !o.c.print_key)
            fprintf(stderr, "%s: no validation blocks (split %s): no validation%s\n", prog,
                    o.c.val_split, o.c.early_stopping ? ", no early stopping" : "");
        else if (val.channels != train.channels) {
            pg_err_fail(&e, "feature '%s' has %d columns in split %s and %d in split %s", o.c.feature,
                    train.channels, o.c.split, val.channels, o.c.val_split);
            goto fail;
        }
        validate = dr == 0;
    }

    /* the parent, for --init-from */
    char parent_hash[64] = "";
    if (o.c.init_from[0]) {
        int pr = find_vqvae(&s, o.c.init_from, &parent, &e);
        if (pr != 0) {
            pg_err_prefix(&e, "--init-from");
            goto fail;
        }
        have_parent = 1;
        pg_vqvae_config pc;
        if (pg_vqvae_ckpt_config_parse(&pc, parent.config_json, &e) != 0) goto fail;
        pg_json a, b;
        pg_json_init(&a), pg_json_init(&b);
        pg_json_begin_object(&a), pg_json_begin_object(&b);
        pg_vqvae_ckpt_config_json(&pc, &a), pg_vqvae_ckpt_config_json(&o.arch, &b);
        pg_json_end_object(&a), pg_json_end_object(&b);
        int same = pg_json_finish(&a, &e) == 0 && pg_json_finish(&b, &e) == 0 &&
                   strcmp(a.buf, b.buf) == 0;
        if (!same && !e.msg[0])
            pg_err_fail(&e, "--init-from %s: its architecture %s differs from this one's %s",
                    o.c.init_from, a.buf, b.buf);
        pg_json_free(&a), pg_json_free(&b);
        if (!same) goto fail;
        if (pg_json_get(parent.config_json, "train_key", parent_hash, sizeof parent_hash) != 0)
            snprintf(parent_hash, sizeof parent_hash, "%lld", (long long)parent.id);
        char ep[32];
        snprintf(ep, sizeof ep, ":%d", parent.epoch);
        strncat(parent_hash, ep, sizeof parent_hash - strlen(parent_hash) - 1);
    }
    char key[17];
    if (train_key_of(&o, train.key, validate ? val.key : "", parent_hash, key, &e) != 0)
        goto fail;
    if (o.c.print_key) {
        /* for pipelines: what --update compares, with the weights it would start from */
        printf("%s\n", key);
        exit_code = 0;
        goto done;
    }

    /* what to do with an existing model */
    int resume = 0;
    if (found == 0) {
        char stored_key[64] = "";
        pg_json_get(info.config_json, "train_key", stored_key, sizeof stored_key);
        int same = strcmp(stored_key, key) == 0;
        if (o.c.resume) {
            if (!same) {
                pg_err_fail(&e, "--resume: the training data or the options differ from model "
                            "'%s' (use --update to train it again, or another --name)", o.c.name);
                goto fail;
            }
            resume = 1;
        } else if (o.c.update && same) {
            int stopped = 0;
            unsigned char blob[PG_VQVAE_STATE_BYTES];
            pg_vqvae_train_state ts;
            if (!strcmp(info.status, "done") && info.epoch > 0) {
                /* done: at the epochs asked, or stopped early */
                sqlite3_stmt *q;
                if (pg_store_prepare(&s, &q, "SELECT rng_state FROM model WHERE id = ?", &e) != 0)
                    goto fail;
                sqlite3_bind_int64(q, 1, info.id);
                if (sqlite3_step(q) == SQLITE_ROW &&
                    sqlite3_column_bytes(q, 0) == PG_VQVAE_STATE_BYTES) {
                    memcpy(blob, sqlite3_column_blob(q, 0), sizeof blob);
                    stopped = pg_vqvae_ckpt_state_decode(&ts, blob, &e) == 0 && ts.stopped;
                }
                sqlite3_finalize(q);
                if (stopped || info.epoch >= o.c.epochs) {
                    fprintf(stderr, "%s: model %s: up to date (epoch %d), skipped\n", prog,
                            o.c.name, info.epoch);
                    exit_code = 0;
                    goto done;
                }
            }
            resume = 1;
        } else if (o.c.update || o.c.replace) {
            if (pg_model_delete(&s, &info, &e) != 0) goto fail;
            fprintf(stderr, "%s: model %s: %s, trained again\n", prog, o.c.name,
                    o.c.replace ? "replaced" : "options or data changed");
            pg_model_info_free(&info);
            found = 1;
        }
    }

    if (trainer_init(&t, &o, train.nblocks, &e) != 0) goto fail;
    int64_t id;
    if (resume) {
        id = info.id;
        unsigned char blob[PG_VQVAE_STATE_BYTES];
        if (pg_ckpt_load(&s, id, t.tt.t, t.tt.n, blob, sizeof blob, &e) != 0 ||
            pg_vqvae_ckpt_state_decode(&t.st, blob, &e) != 0) {
            pg_err_prefix(&e, "model %s", o.c.name);
            goto fail;
        }
        t.opt.t = t.st.adam_t;
        fprintf(stderr, "%s: model %s: resuming after epoch %d\n", prog, o.c.name, info.epoch);
        /* the configuration records the epochs now asked for (the key is unchanged) */
        if (config_json(&o, key, train.key, parent_hash, &cfg, &e) != 0 ||
            pg_model_set_config(&s, id, cfg, &e) != 0)
            goto fail;
    } else {
        if (config_json(&o, key, train.key, parent_hash, &cfg, &e) != 0 ||
            pg_model_create(&s, o.c.name, "vqvae", cfg, have_parent ? parent.id : 0, &id, &e) != 0)
            goto fail;
        nn_rng_seed(&t.st.rng, (uint64_t)o.c.seed);
        pg_vqvae_init_params(&t.m, &t.st.rng);
        if (have_parent) {
            /* the parent's weights and EMA statistics, not its optimiser */
            pg_vqvae_tensors pt;
            memset(&pt, 0, sizeof pt);
            pg_vqvae_ckpt_tensors_add(&pt, &t.m, "param/", t.m.params_mem);
            pg_vqvae_ckpt_tensors_add_state(&pt, &t.m, t.usage);
            if (pg_ckpt_load_prefix(&s, parent.id, pt.t, pt.n, "param/", &e) != 0 ||
                pg_ckpt_load_prefix(&s, parent.id, pt.t, pt.n, "ema/", &e) != 0) {
                pg_err_prefix(&e, "--init-from %s", o.c.init_from);
                goto fail;
            }
        }
        info.epoch = 0;
    }

    size_t n = train.nblocks;
    size_t nb = (n + (size_t)o.c.batch - 1) / (size_t)o.c.batch;
    if (o.c.max_batches > 0 && (size_t)o.c.max_batches < nb) nb = (size_t)o.c.max_batches;
    fprintf(stderr, "%s: model %s: %zu training blocks (%zu clips)%s%zu%s, batch %d, %zu "
            "batches per epoch, %d threads\n", prog, o.c.name, n, train.nclips,
            validate ? ", " : "", validate ? val.nblocks : (size_t)0,
            validate ? " validation blocks" : "", o.c.batch, nb, o.c.threads);
    int epoch = info.epoch;
    int N = o.arch.codes;
    while (epoch < o.c.epochs && !t.st.stopped) {
        double t0 = pg_progress_now(), last_log = t0;
        for (size_t i = 0; i < n; i++) t.perm[i] = i;
        nn_rng_shuffle_size(&t.st.rng, t.perm, n);
        eval_sums sum = {0, 0, 0};
        size_t seen = 0;
        pg_progress pr;
        pg_progress_init(&pr, prog, nb);
        for (size_t j = 0; j < nb; j++) {
            size_t b0 = j * (size_t)o.c.batch;
            size_t B = n - b0 < (size_t)o.c.batch ? n - b0 : (size_t)o.c.batch;
            pg_vqdata_gather(&train, t.perm + b0, B, t.x);
            double l = pg_vqvae_forward(&t.m, t.x, (int)B, 1);
            pg_vqvae_zero_grad(&t.m);
            pg_vqvae_backward(&t.m);
            nn_optim_adam sub = t.opt;
            sub.n = pg_vqvae_optim_params(&t.m);
            nn_optim_adam_step(&sub, t.m.params_mem, t.m.grads_mem, (float)o.c.lr);
            t.opt.t = sub.t;
            sum.loss += l * (double)B;
            sum.recon += (double)t.m.recon * (double)B;
            sum.qloss += (double)t.m.qloss * (double)B;
            seen += B;
            if (!isfinite(l)) {
                pg_err_fail(&e, "epoch %d, batch %zu: the loss is %g (training diverged; try a "
                            "lower --lr)", epoch + 1, j + 1, l);
                goto fail;
            }
            pg_progress_update(&pr, j + 1, "batches");
            double now = pg_progress_now();
            if (o.c.log_every > 0 && now - last_log >= o.c.log_every && j + 1 < nb) {
                fprintf(stderr, "%s: epoch %d: batch %zu/%zu, loss %.6g\n", prog, epoch + 1,
                        j + 1, nb, sum.loss / (double)seen);
                last_log = now;
            }
        }
        pg_progress_done(&pr);
        double secs = pg_progress_now() - t0;
        int used = pg_vqvae_used(&t.m);
        eval_sums v = {NAN, NAN, NAN};
        if (validate) {
            v = evaluate(&t, &val, o.c.batch);
            if (isnan(t.st.best_val) || v.loss < t.st.best_val) {
                t.st.best_val = v.loss;
                t.st.best_epoch = epoch + 1;
                t.st.bad_epochs = 0;
            } else {
                t.st.bad_epochs++;
            }
            if (o.c.early_stopping > 0 && t.st.bad_epochs >= o.c.early_stopping) t.st.stopped = 1;
        }
        /* codes no sample chose this epoch get new vectors */
        pg_vqvae_draw_fresh(&t.m, &t.st.rng, t.fresh);
        int reset = pg_vqvae_reset_unused(&t.m, t.fresh);
        pg_vqvae_zero_usage(&t.m);
        epoch++;
        int last = epoch >= o.c.epochs || t.st.stopped;
        int train_used = 0;
        if (last) {
            train_used = count_usage(&t, &train, o.c.batch);
            if (train_used < 0) {
                pg_err_fail(&e, "out of memory counting the codes");
                goto fail;
            }
        }
        t.st.adam_t = t.opt.t;
        pg_json x;
        pg_json_init(&x);
        pg_json_begin_object(&x);
        pg_json_kv_num(&x, "recon", sum.recon / (double)seen);
        pg_json_kv_num(&x, "qloss", sum.qloss / (double)seen);
        pg_json_kv_num(&x, "val_recon", v.recon); /* null without validation */
        pg_json_kv_int(&x, "codes_used", used);
        pg_json_kv_num(&x, "usage", (double)used / N);
        pg_json_kv_int(&x, "reset", reset);
        pg_json_kv_int(&x, "samples", (long long)seen);
        pg_json_kv_num(&x, "seconds", secs);
        pg_json_kv_num(&x, "samples_per_s", (double)seen / (secs > 0 ? secs : 1e-9));
        if (last) pg_json_kv_int(&x, "train_codes_used", train_used);
        pg_json_end_object(&x);
        if (pg_json_finish(&x, &e) != 0) {
            pg_json_free(&x);
            goto fail;
        }
        pg_train_log log = {epoch, sum.loss / (double)seen, v.loss, o.c.lr, x.buf};
        unsigned char blob[PG_VQVAE_STATE_BYTES];
        pg_vqvae_ckpt_state_encode(&t.st, blob);
        int saved = pg_ckpt_save(&s, id, epoch, last ? "done" : "training", t.tt.t, t.tt.n, blob,
                                 sizeof blob, &log, &e);
        pg_json_free(&x);
        if (saved != 0) goto fail;
        print_epoch(epoch, o.c.epochs, &log, sum.recon / (double)seen, sum.qloss / (double)seen,
                    v.loss, used, N, reset, (double)seen / (secs > 0 ? secs : 1e-9));
        if (last) {
            if (t.st.stopped)
                fprintf(stderr, "%s: early stopping: no lower validation loss for %d epochs "
                        "(best %.6g at epoch %d)\n", prog, t.st.bad_epochs, t.st.best_val,
                        t.st.best_epoch);
            fprintf(stderr, "%s: model %s: done after epoch %d; %d of %d codes used over the "
                    "training blocks (%.1f%%), the others are disabled at extraction\n", prog,
                    o.c.name, epoch, train_used, N, 100.0 * train_used / N);
        }
    }
    if (resume && epoch == info.epoch) /* no epoch ran */
        fprintf(stderr, "%s: model %s: %s at epoch %d, nothing to do\n", prog, o.c.name,
                t.st.stopped ? "stopped early" : "already", epoch);
    exit_code = 0;
    goto done;
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
done:
    free(cfg);
    trainer_free(&t);
    pg_vqdata_free(&train);
    pg_vqdata_free(&val);
    pg_model_info_free(&info);
    if (have_parent) pg_model_info_free(&parent);
    pg_store_close(&s);
    return exit_code;
}

/* ------------------------------------------------------------------ codes */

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
    int rc = find_vqvae(s, o->model, &info, e);
    if (rc != 0) return -1;
    pg_vqvae_config c;
    int ret = -1;
    float *usage = NULL;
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
    if (pg_vqvae_init(&x->m, &c, o->batch, e) != 0) goto out;
    usage = calloc((size_t)c.codes, sizeof *usage);
    if (!usage) {
        pg_err_fail(e, "out of memory");
        goto out;
    }
    pg_vqvae_tensors tt;
    memset(&tt, 0, sizeof tt);
    pg_vqvae_ckpt_tensors_add(&tt, &x->m, "param/", x->m.params_mem);
    pg_vqvae_ckpt_tensors_add_state(&tt, &x->m, usage);
    if (pg_ckpt_load_prefix(s, info.id, tt.t, tt.n, "param/", e) != 0 ||
        pg_ckpt_load_prefix(s, info.id, tt.t, tt.n, "usage/", e) != 0) {
        pg_err_prefix(e, "model %s", o->model);
        goto out;
    }
    /* codes unused over the training blocks are disabled */
    for (int k = 0; k < c.codes; k++) {
        x->m.disabled[k] = !(usage[k] > 0);
        x->enabled += !x->m.disabled[k];
    }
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
    free(usage);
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
    pg_vqdata d;
    int64_t partner = 0;
    pg_stage st;
    int stage_ok = 0, rc = -1;
    pg_mat codes = {0}, index = {0};
    size_t *which = NULL;
    int *idx = NULL;
    if (pg_vqdata_load_infer(&d, s, clip, x->feature, x->m.cfg.frames, &partner, e) != 0) {
        memset(&d, 0, sizeof d);
        /* a clip that cannot be read is recorded as failed too */
        if (o->record_failure) {
            const char *none[1] = {""};
            if (pg_stage_init(&st, s, clip, "codes", CODES_CODE_VERSION, x->params, none, 1, 1,
                              e) == 0) {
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
        pg_vqdata_gather(&d, which, n, xb);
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
    pg_vqdata_free(&d);
    return rc;
}

/* Main-agent clips of a split (NULL: all), by name. */
static int main_agent_clips(pg_store *s, const char *split, int64_t **ids, size_t *n, pg_err *e)
{
    *ids = NULL;
    *n = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT id FROM clip WHERE role = 'main-agent' AND "
                                 "(?1 IS NULL OR split = ?1) ORDER BY name", e) != 0)
        return -1;
    if (split) sqlite3_bind_text(st, 1, split, -1, SQLITE_STATIC);
    size_t cap = 0;
    int r;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 64;
            int64_t *p = realloc(*ids, cap * sizeof *p);
            if (!p) {
                sqlite3_finalize(st);
                return pg_err_fail(e, "out of memory");
            }
            *ids = p;
        }
        (*ids)[(*n)++] = sqlite3_column_int64(st, 0);
    }
    sqlite3_finalize(st);
    return r == SQLITE_DONE ? 0 : pg_store_fail(s, e, "cannot list clips");
}

static int cmd_codes(int argc, char **argv)
{
    static const struct option lopts[] = {
        {"store", required_argument, NULL, 's'},   {"model", required_argument, NULL, 'm'},
        {"clip", required_argument, NULL, 'c'},    {"split", required_argument, NULL, O_SPLIT},
        {"all", no_argument, NULL, O_ALL},         {"batch", required_argument, NULL, O_BATCH},
        {"threads", required_argument, NULL, O_THREADS},
        {"force", no_argument, NULL, O_FORCE},     {"record-failure", no_argument, NULL, O_RECORD},
        {"help", no_argument, NULL, 'h'},          {NULL, 0, NULL, 0}};
    codes_opts o = {NULL, NULL, 64, 1, 0, 0};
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
    openblas_set_num_threads(o.threads);
    pg_err e = pg_cli_err();
    pg_store s;
    if (pg_store_open(&s, o.store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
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
        if (main_agent_clips(&s, split, &ids, &n, &e) != 0) goto fail;
        if (n == 0) {
            pg_err_fail(&e, "%s: no main-agent clips%s%s", o.store, split ? " in split " : "",
                    split ? split : "");
            goto fail;
        }
    }
    if (extractor_init(&x, &s, &o, &e) != 0) goto fail;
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
    free(ids);
    free(clips);
    pg_store_close(&s);
    return exit_code;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help")) {
        usage(stdout);
        return 0;
    }
    if (!strcmp(argv[1], "train")) return cmd_train(argc - 1, argv + 1);
    if (!strcmp(argv[1], "codes")) return cmd_codes(argc - 1, argv + 1);
    fprintf(stderr, "%s: unknown command '%s' (expected train or codes; see --help)\n", prog,
            argv[1]);
    return 2;
}
