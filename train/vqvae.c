/* pg-vqvae: the VQ-VAE of the interlocutor codes (SPEC §5, §7) over the store.
 *
 *   train   trains the VQ-VAE on the training blocks of a split (both roles:
 *           each block is a piece of a clip's vq_rotvec, padded to 18 frames),
 *           with a checkpoint in the store after every epoch (parameters, Adam
 *           state, EMA statistics, trainer state, log with the codebook usage),
 *           resumable bit for bit; --init-from starts from an earlier model.
 *           When training ends, the codes used over the training blocks are
 *           counted with the final weights; extraction (pg-codes) disables
 *           the others.
 *
 * Batches are gathered on the fly from the clips' matrices (read by
 * store/pg_vqvae_data, gathered by pg_vqvae_data); the run's lifecycle and
 * epoch loop are pg_trainer's, with callbacks for the codebook upkeep and
 * pg-vqvae's own lines. */
#include "cli/pg_blas_pin.h"
#include "cli/pg_cli.h"
#include "nn/nn_gemm.h"
#include "nn/nn_optim.h"
#include "nn/nn_rng.h"
#include "models/vqvae/pg_vqvae.h"
#include "store/pg_ckpt.h"
#include "util/pg_json.h"
#include "cli/pg_opt.h"
#include "store/pg_stage.h"
#include "store/pg_store.h"
#include "cli/pg_train_opts.h"
#include "cli/pg_trainer.h"
#include "cli/pg_version.h"
#include "store/pg_vqvae_store.h"
#include "store/pg_vqvae_ckpt.h"

#include <cblas.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *prog = "pg-vqvae";

static void usage(FILE *f)
{
    fprintf(f,
        "Usage: pg-vqvae train --store STORE --name NAME [options]\n"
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
        "      --threads N          threads of the products (default: the processors online;\n"
        "                           any count gives the same bytes)\n"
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
        "  -h, --help               show this help\n"
        "      --version            show the version, compiler and BLAS\n"
        "Exit status: 0 done, 1 failure (bad input), 2 usage error.\n");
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
    O_RESETCOUNT, O_NOCBADAM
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
        PG_CONFIG_STR("feature", o->c.feature), PG_CONFIG_STR("split", o->c.split),
        PG_CONFIG_STR("val_split", o->c.val_split), PG_CONFIG_STR("role", o->c.role),
        PG_CONFIG_STR("init_from", o->c.init_from)};
    if (pg_train_opts_config_get_strs(json, strs, sizeof strs / sizeof strs[0], e) != 0)
        return -1;
    const pg_config_int ints[] = {
        PG_CONFIG_VAL("batch", &o->c.batch), PG_CONFIG_VAL("early_stopping", &o->c.early_stopping),
        PG_CONFIG_VAL("max_batches", &o->c.max_batches), PG_CONFIG_VAL("epochs", &o->c.epochs),
        PG_CONFIG_VAL("threads", &o->c.threads)};
    if (pg_train_opts_config_get_ints(json, ints, sizeof ints / sizeof ints[0], e) != 0)
        return -1;
    const pg_config_num nums[] = {
        PG_CONFIG_VAL("lr", &o->c.lr)};
    if (pg_train_opts_config_get_nums(json, nums, 1, 10, e) != 0)
        return -1;
    return pg_train_opts_config_get_seed(json, &o->c.seed, e);
}

/* -------------------------------------------------------------- training */

typedef struct trainer {
    pg_vqvae m;
    nn_gemm gemm;           /* the products' threads (m.gemm points here) */
    nn_optim_adam opt;
    float *usage;           /* [N] samples per code over the training blocks (final) */
    pg_vqvae_train_state st;
    pg_vqvae_tensors tt;    /* what a checkpoint holds */
    float *x;               /* [batch][C][T] */
    float *fresh;           /* [N][D] draws for re-initialised codes */
    size_t *perm;           /* [train samples] */
    /* the run, for pg_trainer's callbacks */
    pg_store *s;
    const train_opts *o;
    const pg_vqvae_data *trn, *val;
    int64_t parent_id;      /* 0: no parent */
    /* the epoch's figures, for its log row and line */
    double recon, qloss;    /* summed over the epoch's samples */
    double val_recon;       /* NaN without validation */
    int used, reset, train_used;
} trainer;

static void trainer_free(trainer *t)
{
    pg_vqvae_free(&t->m);
    nn_gemm_free(&t->gemm);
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
        nn_optim_adam_init(&t->opt, t->m.n_params, e) != 0 ||
        nn_gemm_init(&t->gemm, o->c.threads, e) != 0)
        return -1;
    t->m.gemm = &t->gemm;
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
static eval_sums evaluate(trainer *t, const pg_vqvae_data *d, int batch)
{
    eval_sums r = {.loss = 0, .recon = 0, .qloss = 0};
    size_t *idx = malloc((size_t)batch * sizeof *idx);
    if (!idx) return (eval_sums){.loss = NAN, .recon = NAN, .qloss = NAN};
    for (size_t i = 0; i < d->nblocks; i += (size_t)batch) {
        size_t B = d->nblocks - i < (size_t)batch ? d->nblocks - i : (size_t)batch;
        for (size_t b = 0; b < B; b++) idx[b] = i + b;
        pg_vqvae_data_gather(d, idx, B, t->x);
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
static int count_usage(trainer *t, const pg_vqvae_data *d, int batch)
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
        pg_vqvae_data_gather(d, idx, B, t->x);
        pg_vqvae_encode(&t->m, t->x, (int)B, codes, NULL);
        for (size_t b = 0; b < B; b++) t->usage[codes[b]] += 1.0f;
    }
    for (int k = 0; k < N; k++) used += t->usage[k] > 0;
    free(idx), free(codes);
    return used;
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

/* pg_trainer's callbacks over a trainer. */

static int cb_fresh(void *p, pg_err *e)
{
    trainer *t = p;
    nn_rng_seed(&t->st.rng, (uint64_t)t->o->c.seed);
    pg_vqvae_init_params(&t->m, &t->st.rng);
    if (!t->parent_id)
        return 0;
    /* the parent's weights and EMA statistics, not its optimiser */
    pg_vqvae_tensors pt;
    memset(&pt, 0, sizeof pt);
    pg_vqvae_ckpt_tensors_add(&pt, &t->m, "param/", t->m.params_mem);
    pg_vqvae_ckpt_tensors_add_state(&pt, &t->m, t->usage);
    if (pg_ckpt_load_prefix(t->s, t->parent_id, pt.t, pt.n, "param/", e) != 0 ||
        pg_ckpt_load_prefix(t->s, t->parent_id, pt.t, pt.n, "ema/", e) != 0)
        return pg_err_prefix(e, "--init-from %s", t->o->c.init_from);
    return 0;
}

static int cb_restore(void *p, int64_t id, pg_err *e)
{
    trainer *t = p;
    unsigned char blob[PG_VQVAE_STATE_BYTES];
    if (pg_ckpt_load(t->s, id, t->tt.t, t->tt.n, blob, sizeof blob, e) != 0 ||
        pg_vqvae_ckpt_state_decode(&t->st, blob, e) != 0)
        return pg_err_prefix(e, "model %s", t->o->c.name);
    t->opt.t = t->st.adam_t;
    return 0;
}

/* One batch: forward (EMA and usage counts), backward, Adam over the
 * parameters pg_vqvae_optim_params names (the codebook only with
 * --codebook-adam). The optimiser steps even on a non-finite loss, which
 * then ends the run. */
static double cb_step(void *p, const size_t *idx, size_t B, int ep, int j)
{
    trainer *t = p;
    if (j == 0)
        t->recon = t->qloss = 0;
    (void)ep;
    pg_vqvae_data_gather(t->trn, idx, B, t->x);
    double l = pg_vqvae_forward(&t->m, t->x, (int)B, 1);
    pg_vqvae_zero_grad(&t->m);
    pg_vqvae_backward(&t->m);
    nn_optim_adam sub = t->opt;
    sub.n = pg_vqvae_optim_params(&t->m);
    nn_optim_adam_step(&sub, t->m.params_mem, t->m.grads_mem, (float)t->o->c.lr);
    t->opt.t = sub.t;
    t->recon += (double)t->m.recon * (double)B;
    t->qloss += (double)t->m.qloss * (double)B;
    return l;
}

static int cb_diverged(void *p, int ep, int j, double loss, pg_err *e)
{
    (void)p;
    return pg_err_fail(e, "epoch %d, batch %d: the loss is %g (training diverged; try a lower "
                       "--lr)", ep + 1, j + 1, loss);
}

static double cb_validate(void *p)
{
    trainer *t = p;
    eval_sums v = evaluate(t, t->val, t->o->c.batch);
    t->val_recon = v.recon;
    return v.loss;
}

/* After validation, as Lightning orders it: the codes no sample chose this
 * epoch get new vectors; after the last epoch the codes used over the
 * training blocks are counted with the final weights. */
static int cb_epoch_end(void *p, const pg_trainer_epoch *ep, pg_err *e)
{
    trainer *t = p;
    t->used = pg_vqvae_used(&t->m);
    pg_vqvae_draw_fresh(&t->m, &t->st.rng, t->fresh);
    t->reset = pg_vqvae_reset_unused(&t->m, t->fresh);
    pg_vqvae_zero_usage(&t->m);
    t->train_used = 0;
    if (ep->last) {
        t->train_used = count_usage(t, t->trn, t->o->c.batch);
        if (t->train_used < 0)
            return pg_err_fail(e, "out of memory counting the codes");
    }
    return 0;
}

static double per_second(const pg_trainer_epoch *ep)
{
    return (double)ep->samples / (ep->seconds > 0 ? ep->seconds : 1e-9);
}

static int cb_save(void *p, int64_t id, const pg_trainer_epoch *ep, pg_err *e)
{
    trainer *t = p;
    t->st.stopped = ep->stopped;
    t->st.adam_t = t->opt.t;
    double seen = (double)ep->samples;
    pg_json x;
    pg_json_init(&x);
    pg_json_begin_object(&x);
    pg_json_kv_num(&x, "recon", t->recon / seen);
    pg_json_kv_num(&x, "qloss", t->qloss / seen);
    pg_json_kv_num(&x, "val_recon", t->val_recon); /* null without validation */
    pg_json_kv_int(&x, "codes_used", t->used);
    pg_json_kv_num(&x, "usage", (double)t->used / t->o->arch.codes);
    pg_json_kv_int(&x, "reset", t->reset);
    pg_json_kv_int(&x, "samples", (long long)ep->samples);
    pg_json_kv_num(&x, "seconds", ep->seconds);
    pg_json_kv_num(&x, "samples_per_s", per_second(ep));
    if (ep->last)
        pg_json_kv_int(&x, "train_codes_used", t->train_used);
    pg_json_end_object(&x);
    if (pg_json_finish(&x, e) != 0) {
        pg_json_free(&x);
        return -1;
    }
    pg_train_log log = {.epoch = ep->epoch, .train_loss = ep->train_loss,
                        .val_loss = ep->val_loss, .lr = t->o->c.lr, .extra_json = x.buf,
                        .provenance_json = ep->provenance_json};
    unsigned char blob[PG_VQVAE_STATE_BYTES];
    pg_vqvae_ckpt_state_encode(&t->st, blob);
    int rc = pg_ckpt_save(t->s, id, ep->epoch, ep->last ? "done" : "training", t->tt.t, t->tt.n,
                          blob, sizeof blob, &log, e);
    pg_json_free(&x);
    return rc;
}

static void cb_batch_line(void *p, int ep, int batch, int batches, double loss, double sps)
{
    (void)p, (void)sps;
    fprintf(stderr, "%s: epoch %d: batch %d/%d, loss %.6g\n", prog, ep + 1, batch, batches, loss);
}

static void cb_report(void *p, const pg_trainer_epoch *ep)
{
    const trainer *t = p;
    int N = t->o->arch.codes;
    double seen = (double)ep->samples;
    fprintf(stderr, "%s: epoch %d/%d: loss %.6g (recon %.6g, q %.6g)", prog, ep->epoch,
            t->o->c.epochs, ep->train_loss, t->recon / seen, t->qloss / seen);
    if (!isnan(ep->val_loss)) fprintf(stderr, ", val %.6g", ep->val_loss);
    fprintf(stderr, ", codes used %d/%d (%.1f%%), %d re-initialised, %.0f samples/s\n", t->used,
            N, 100.0 * t->used / N, t->reset, per_second(ep));
    if (!ep->last)
        return;
    if (ep->stopped)
        fprintf(stderr, "%s: early stopping: no lower validation loss for %d epochs (best %.6g at "
                "epoch %d)\n", prog, t->st.bad_epochs, t->st.best_val, t->st.best_epoch);
    fprintf(stderr, "%s: model %s: done after epoch %d; %d of %d codes used over the training "
            "blocks (%.1f%%), the others are disabled at extraction\n", prog, t->o->c.name,
            ep->epoch, t->train_used, N, 100.0 * t->train_used / N);
}

static const pg_trainer_ops vqvae_ops = {
    .fresh = cb_fresh, .restore = cb_restore, .step = cb_step, .diverged = cb_diverged,
    .validate = cb_validate, .epoch_end = cb_epoch_end, .save = cb_save,
    .batch_line = cb_batch_line, .report = cb_report};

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
    pg_vqvae_data train, val;
    memset(&train, 0, sizeof train);
    memset(&val, 0, sizeof val);
    trainer t;
    memset(&t, 0, sizeof t);
    pg_model_info info, parent;
    memset(&info, 0, sizeof info);
    memset(&parent, 0, sizeof parent);
    char *cfg = NULL;
    int have_parent = 0;

    int found = pg_vqvae_ckpt_find(&s, o.c.name, &info, &e);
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

    /* the data */
    int dflags = o.c.print_key ? PG_VQDATA_KEY_ONLY : 0;
    int dr = pg_vqvae_store_load_train(&train, &s, o.c.split, o.c.role[0] ? o.c.role : NULL, o.c.feature,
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
        dr = pg_vqvae_store_load_train(&val, &s, o.c.val_split, o.c.role[0] ? o.c.role : NULL, o.c.feature,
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
        int pr = pg_vqvae_ckpt_find(&s, o.c.init_from, &parent, &e);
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
                int got;
                if (pg_model_state(&s, info.id, blob, sizeof blob, &got, &e) != 0)
                    goto fail;
                if (got)
                    stopped = pg_vqvae_ckpt_state_decode(&ts, blob, &e) == 0 && ts.stopped;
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
    t.s = &s, t.o = &o, t.trn = &train, t.val = validate ? &val : NULL;
    t.parent_id = have_parent ? parent.id : 0;
    t.val_recon = NAN;
    pg_trainer run;
    pg_trainer_init(&run, prog, &o.c, train.nblocks);
    run.perm = t.perm, run.validate = validate, run.rng = &t.st.rng;
    run.best_val = &t.st.best_val, run.best_epoch = &t.st.best_epoch;
    run.bad_epochs = &t.st.bad_epochs;
    run.lenient_val = 1;    /* a non-finite validation loss is only logged */
    run.progress = 1;
    int64_t id;
    int epoch0;
    if (config_json(&o, key, train.key, parent_hash, &cfg, &e) != 0 ||
        pg_trainer_open(&run, &vqvae_ops, &t, &s, "vqvae", cfg, &info, resume, t.parent_id, &id,
                        &epoch0, &e) != 0)
        goto fail;
    fprintf(stderr, "%s: model %s: %zu training blocks (%zu clips)%s%zu%s, batch %d, %zu "
            "batches per epoch, %d threads\n", prog, o.c.name, train.nblocks, train.nclips,
            validate ? ", " : "", validate ? val.nblocks : (size_t)0,
            validate ? " validation blocks" : "", o.c.batch, (size_t)run.batches, o.c.threads);
    if (epoch0 >= o.c.epochs || t.st.stopped) /* a resumed run with nothing to do */
        fprintf(stderr, "%s: model %s: %s at epoch %d, nothing to do\n", prog, o.c.name,
                t.st.stopped ? "stopped early" : "already", epoch0);
    else if (pg_trainer_epochs(&run, &vqvae_ops, &t, id, epoch0, &e) != 0)
        goto fail;
    exit_code = 0;
    goto done;
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
done:
    free(cfg);
    trainer_free(&t);
    pg_vqvae_data_free(&train);
    pg_vqvae_data_free(&val);
    pg_model_info_free(&info);
    if (have_parent) pg_model_info_free(&parent);
    pg_store_close(&s);
    return exit_code;
}

int main(int argc, char **argv)
{
    pg_blas_pin(argc, argv); /* the same kernel on every machine: same bytes */
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help")) {
        usage(stdout);
        return 0;
    }
    if (!strcmp(argv[1], "--version"))
        return pg_version_print(prog);
    if (!strcmp(argv[1], "train")) return cmd_train(argc - 1, argv + 1);
    fprintf(stderr, "%s: unknown command '%s' (expected train; see --help)\n", prog, argv[1]);
    return 2;
}
