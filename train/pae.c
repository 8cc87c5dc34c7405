/* pg-pae: training of the periodic autoencoder (DeepPhase, SPEC §7) over
 * the store.
 *
 *   train   trains a PAE on the smoothed joint velocities of a split, with
 *           a checkpoint in the store after every epoch (parameters, AdamW
 *           state, trainer state, log), resumable bit for bit; --init-from
 *           starts from an earlier model (incremental retraining).
 *
 * Windows are gathered per batch from the clips' matrices (pg_pae_windows,
 * read by store/pg_pae_store_data); inputs are raw velocities, as in the
 * reference (no normalisation). The phases of a trained model are
 * pg-phases' (generate/phases.c), its pictures pg-plot's (evaluate/plot.c). */
#include "cli/pg_blas_pin.h"
#include "cli/pg_cli.h"
#include "nn/nn_gemm.h"
#include "nn/nn_optim.h"
#include "models/pae/pg_pae.h"
#include "nn/nn_rng.h"
#include "store/pg_ckpt.h"
#include "util/pg_json.h"
#include "cli/pg_opt.h"
#include "store/pg_pae_ckpt.h"
#include "store/pg_pae_store.h"
#include "store/pg_store.h"
#include "cli/pg_train_opts.h"
#include "cli/pg_trainer.h"
#include "cli/pg_version.h"

#include <cblas.h>
#include <getopt.h>
#include <stddef.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *prog = "pg-pae";

static void usage(FILE *f)
{
    fprintf(f,
        "Usage: pg-pae train  --store STORE --name NAME [options]\n"
        "\n"
        "train: the periodic autoencoder on the velocities of a split; a checkpoint in the store\n"
        "after every epoch. Defaults are the paper's/reference's.\n"
        "  -s, --store STORE        the feature store\n"
        "  -n, --name NAME          model name\n"
        "      --split SPLIT        training split (trn)\n"
        "      --val-split SPLIT    validation split (val; 'none': no validation)\n"
        "      --role ROLE          main-agent or interloctr (default: both)\n"
        "      --feature NAME       input feature (velocities)\n"
        "      --epochs N           epochs (150; with --early-stopping: at most)\n"
        "      --batch N            batch size (512)\n"
        "      --lr X               learning rate at the top of the cosine (1e-4)\n"
        "      --lr-min X           learning rate at its bottom (1e-7)\n"
        "      --wd X               weight decay (1e-4; scaled as in AdamWR)\n"
        "      --restart-period N   epochs of the first cosine period (10)\n"
        "      --restart-mult X     period factor at each restart (2)\n"
        "      --seed N             seed of initialisation and shuffles (1)\n"
        "      --threads N          threads of the products (default: the processors online;\n"
        "                           any count gives the same bytes)\n"
        "      --early-stopping N   stop after N epochs without a lower validation loss\n"
        "                           (the reference code's rule, patience 20; default off)\n"
        "      --phase-mode MODE    reference (fc[1] for every channel, atan2(v0, v1)) or\n"
        "                           deepphase (one linear per channel, atan2(v1, v0))\n"
        "      --phases N           phase channels (8)\n"
        "      --hidden N           intermediate channels (input channels / 3)\n"
        "      --window SECONDS     window length (2.0); frames = fps * window + 1\n"
        "      --fps FPS            frame rate of the data (30)\n"
        "      --kernel N           convolution kernel, odd (the window's frames)\n"
        "      --max-batches N      at most N batches per epoch (tests, quick looks)\n"
        "      --log-every SECONDS  progress line interval within an epoch (10)\n"
        "      --resume             continue the interrupted or finished run NAME\n"
        "                           (--epochs may extend it; its other options are kept)\n"
        "      --update             train only if needed: nothing when NAME is complete with\n"
        "                           the same options and data, resume when it was interrupted,\n"
        "                           else train it again (for pipelines)\n"
        "      --replace            delete an existing model NAME first\n"
        "      --init-from MODEL    start from MODEL's weights (incremental retraining; the\n"
        "                           new model records MODEL as its parent)\n"
        "  -h, --help               show this help\n"
        "      --version            show the version, compiler and BLAS\n"
        "\n"
        "The phases of a trained model: pg-phases; its pictures: pg-plot.\n"
        "Exit status: 0 done, 1 failure (bad input), 2 usage error.\n");
}

/* ---------------------------------------------------------------- options */

typedef struct train_opts {
    pg_train_opts c; /* --name, --split, --epochs, ... (pg_train_opts.h) */
    int restart_period;
    int hidden, phases, kernel, phase_mode, in_channels, frames;
    double lr_min, wd, restart_mult, window, fps;
} train_opts;

static void train_defaults(void *opts)
{
    train_opts *o = opts;
    memset(o, 0, sizeof *o);
    snprintf(o->c.feature, sizeof o->c.feature, "velocities");
    snprintf(o->c.split, sizeof o->c.split, "trn");
    snprintf(o->c.val_split, sizeof o->c.val_split, "val");
    o->c.epochs = 150;
    o->c.batch = 512;
    o->restart_period = 10;
    o->restart_mult = 2.0;
    o->c.lr = 1e-4;
    o->lr_min = 1e-7;
    o->wd = 1e-4;
    o->window = 2.0;
    o->fps = 30.0;
    o->phases = 8;
    o->c.seed = 1;
    o->c.log_every = 10.0;
    o->phase_mode = PG_PHASE_SHARED;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    o->c.threads = n < 1 ? 1 : n > 64 ? 64 : (int)n;
}

enum {
    /* the shared options first, in pg_train_opts.h's order */
    O_SPLIT = PG_TRAIN_O_SPLIT, O_VAL, O_ROLE, O_FEATURE, O_EPOCHS, O_BATCH, O_LR, O_SEED,
    O_THREADS, O_EARLY, O_MAXB, O_LOGEVERY, O_RESUME, O_UPDATE, O_REPLACE, O_INIT, O_PRINTKEY,
    O_LRMIN, O_WD, O_PERIOD, O_MULT, O_PMODE, O_PHASES, O_HIDDEN, O_WINDOW, O_FPS, O_KERNEL
};

static const struct option train_lopts[] = {
    {"store", required_argument, NULL, 's'},     {"name", required_argument, NULL, 'n'},
    {"split", required_argument, NULL, O_SPLIT}, {"val-split", required_argument, NULL, O_VAL},
    {"role", required_argument, NULL, O_ROLE},   {"feature", required_argument, NULL, O_FEATURE},
    {"epochs", required_argument, NULL, O_EPOCHS}, {"batch", required_argument, NULL, O_BATCH},
    {"lr", required_argument, NULL, O_LR},       {"lr-min", required_argument, NULL, O_LRMIN},
    {"wd", required_argument, NULL, O_WD},       {"restart-period", required_argument, NULL, O_PERIOD},
    {"restart-mult", required_argument, NULL, O_MULT}, {"seed", required_argument, NULL, O_SEED},
    {"threads", required_argument, NULL, O_THREADS},
    {"early-stopping", required_argument, NULL, O_EARLY},
    {"phase-mode", required_argument, NULL, O_PMODE}, {"phases", required_argument, NULL, O_PHASES},
    {"hidden", required_argument, NULL, O_HIDDEN}, {"window", required_argument, NULL, O_WINDOW},
    {"fps", required_argument, NULL, O_FPS},     {"kernel", required_argument, NULL, O_KERNEL},
    {"max-batches", required_argument, NULL, O_MAXB},
    {"log-every", required_argument, NULL, O_LOGEVERY},
    {"resume", no_argument, NULL, O_RESUME},     {"update", no_argument, NULL, O_UPDATE},
    {"replace", no_argument, NULL, O_REPLACE},   {"init-from", required_argument, NULL, O_INIT},
    {"help", no_argument, NULL, 'h'},            {NULL, 0, NULL, 0}};

/* The options of this trainer only (pg_train_own_fn). */
static int train_own(void *opts, int c, const char *arg, const char **bad, pg_err *e)
{
    train_opts *o = opts;
    (void)e; /* no option of its own is copied */
    switch (c) {
    case O_LRMIN: if (pg_opt_num(arg, 0, 10, &o->lr_min)) *bad = "lr-min: expected a number in 0..10"; break;
    case O_WD: if (pg_opt_num(arg, 0, 1, &o->wd)) *bad = "wd: expected a number in 0..1"; break;
    case O_PERIOD: if (pg_opt_int(arg, 1, 1000000, &o->restart_period)) *bad = "restart-period: expected 1..1000000 epochs"; break;
    case O_MULT: if (pg_opt_num(arg, 1, 100, &o->restart_mult)) *bad = "restart-mult: expected a factor in 1..100"; break;
    case O_PMODE:
        if (!strcmp(arg, "reference")) o->phase_mode = PG_PHASE_SHARED;
        else if (!strcmp(arg, "deepphase")) o->phase_mode = PG_PHASE_PER_CHANNEL;
        else *bad = "phase-mode: expected reference or deepphase";
        break;
    case O_PHASES: if (pg_opt_int(arg, 1, 256, &o->phases)) *bad = "phases: expected 1..256"; break;
    case O_HIDDEN: if (pg_opt_int(arg, 1, 4096, &o->hidden)) *bad = "hidden: expected 1..4096"; break;
    case O_WINDOW: if (pg_opt_num(arg, 1e-3, 60, &o->window)) *bad = "window: expected seconds in 0.001..60"; break;
    case O_FPS: if (pg_opt_num(arg, 1, 1000, &o->fps)) *bad = "fps: expected 1..1000"; break;
    case O_KERNEL:
        if (pg_opt_int(arg, 1, 4095, &o->kernel) || o->kernel % 2 == 0) *bad = "kernel: expected an odd number 1..4095";
        break;
    default: return 1;
    }
    return 0;
}

/* Applies argv's options on top of o (so a resumed run can re-apply them
 * over its stored configuration). Returns 0, -1 after --help, or the exit
 * code 2. */
static int parse_train(int argc, char **argv, void *opts, const char **store)
{
    train_opts *o = opts;
    return pg_train_opts_parse(argc, argv, prog, train_lopts, &o->c, store, train_own, o, usage);
}

/* The architecture the options describe. */
static pg_pae_config arch_of(const train_opts *o)
{
    return (pg_pae_config){.in_channels = o->in_channels, .hidden_channels = o->hidden,
                           .phase_channels = o->phases, .frames = o->frames,
                           .kernel = o->kernel, .window = o->window,
                           .phase_mode = o->phase_mode};
}

/* The options that shape the weights, as canonical JSON (the training key
 * is its hash with the data's). Epochs, threads and the log interval are
 * left out: a longer run passes through the same weights, and --resume may
 * extend a run. */
static void key_json(const void *opts, pg_json *j)
{
    const train_opts *o = opts;
    pg_pae_config c = arch_of(o);
    pg_pae_ckpt_config_json(&c, j);
    pg_json_kv_num(j, "fps", o->fps);
    pg_json_kv_str(j, "feature", o->c.feature);
    pg_json_kv_str(j, "split", o->c.split);
    pg_json_kv_str(j, "val_split", o->c.val_split);
    pg_json_kv_str(j, "role", o->c.role);
    pg_json_kv_int(j, "batch", o->c.batch);
    pg_json_kv_num(j, "lr", o->c.lr);
    pg_json_kv_num(j, "lr_min", o->lr_min);
    pg_json_kv_num(j, "wd", o->wd);
    pg_json_kv_int(j, "restart_period", o->restart_period);
    pg_json_kv_num(j, "restart_mult", o->restart_mult);
    pg_json_kv_int(j, "seed", o->c.seed);
    pg_json_kv_int(j, "early_stopping", o->c.early_stopping);
    pg_json_kv_int(j, "max_batches", o->c.max_batches);
    pg_json_kv_str(j, "init_from", o->c.init_from);
}

static const char *const key_names[] = {
    "in_channels", "hidden_channels", "phase_channels", "frames", "kernel", "window",
    "phase_mode", "fps", "feature", "split", "val_split", "role", "batch", "lr", "lr_min", "wd",
    "restart_period", "restart_mult", "seed", "early_stopping", "max_batches", "init_from"};

static int opts_from_json(void *opts, const char *json, pg_err *e);
static int parse_train(int argc, char **argv, void *opts, const char **store);

static const pg_trainer_opts_ops opts_ops = {
    .defaults = train_defaults, .from_json = opts_from_json, .parse = parse_train,
    .key = key_json, .names = key_names, .n = sizeof key_names / sizeof key_names[0],
    .pretty = 1, .size = sizeof(train_opts), .shared = offsetof(train_opts, c)};

static int config_json(const train_opts *o, const char *train_key, const char *parent_hash,
                       char **out, pg_err *e)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    key_json(o, &j);
    pg_json_kv_int(&j, "epochs", o->c.epochs);
    pg_json_kv_int(&j, "threads", o->c.threads);
    pg_json_kv_str(&j, "train_key", train_key);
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
static int opts_from_json(void *opts, const char *json, pg_err *e)
{
    train_opts *o = opts;
    pg_pae_config c;
    if (pg_pae_ckpt_config_parse(&c, json, e) != 0)
        return -1;
    o->in_channels = c.in_channels;
    o->hidden = c.hidden_channels;
    o->phases = c.phase_channels;
    o->frames = c.frames;
    o->kernel = c.kernel;
    o->window = c.window;
    o->phase_mode = c.phase_mode;
    const pg_config_str strs[] = {
        PG_CONFIG_STR("feature", o->c.feature), PG_CONFIG_STR("split", o->c.split),
        PG_CONFIG_STR("val_split", o->c.val_split), PG_CONFIG_STR("role", o->c.role),
        PG_CONFIG_STR("init_from", o->c.init_from)};
    if (pg_train_opts_config_get_strs(json, strs, sizeof strs / sizeof strs[0], e) != 0)
        return -1;
    const pg_config_int ints[] = {
        PG_CONFIG_VAL("batch", &o->c.batch), PG_CONFIG_VAL("restart_period", &o->restart_period),
        PG_CONFIG_VAL("early_stopping", &o->c.early_stopping),
        PG_CONFIG_VAL("max_batches", &o->c.max_batches), PG_CONFIG_VAL("epochs", &o->c.epochs),
        PG_CONFIG_VAL("threads", &o->c.threads)};
    if (pg_train_opts_config_get_ints(json, ints, sizeof ints / sizeof ints[0], e) != 0)
        return -1;
    const pg_config_num nums[] = {
        PG_CONFIG_VAL("fps", &o->fps), PG_CONFIG_VAL("lr", &o->c.lr),
        PG_CONFIG_VAL("lr_min", &o->lr_min), PG_CONFIG_VAL("wd", &o->wd),
        PG_CONFIG_VAL("restart_mult", &o->restart_mult)};
    if (pg_train_opts_config_get_nums(json, nums, sizeof nums / sizeof nums[0], 1e9, e) != 0)
        return -1;
    return pg_train_opts_config_get_seed(json, &o->c.seed, e);
}

/* -------------------------------------------------------------- training */

typedef struct trainer {
    pg_pae m;
    nn_gemm gemm;          /* the products' threads (m.gemm points here) */
    nn_optim_adam opt;
    float *best;           /* [n_params] parameters of the best validation epoch */
    pg_pae_train_state st;
    pg_pae_tensors tt;     /* what a checkpoint holds */
    float *x;              /* [batch][C][T] */
    size_t *perm;          /* [train samples] */
    /* the run, for pg_trainer's callbacks */
    pg_store *s;
    const train_opts *o;
    const pg_pae_store_data *trn, *val;
    nn_optim_cosine_wr sched;
    double lr, lr0, wd0;   /* the last batch's rate; the epoch's first rate and decay */
    int64_t parent_id;
    uint64_t parent_hash;
} trainer;

static void trainer_free(trainer *t)
{
    pg_pae_free(&t->m);
    nn_gemm_free(&t->gemm);
    nn_optim_adam_free(&t->opt);
    free(t->best);
    free(t->x);
    free(t->perm);
    memset(t, 0, sizeof *t);
}

static int trainer_init(trainer *t, const train_opts *o, size_t nsamples, int validate, pg_err *e)
{
    memset(t, 0, sizeof *t);
    pg_pae_config c = arch_of(o);
    if (pg_pae_init(&t->m, &c, o->c.batch, e) != 0 || nn_optim_adam_init(&t->opt, t->m.n_params, e) != 0 ||
        nn_gemm_init(&t->gemm, o->c.threads, e) != 0)
        return -1;
    t->m.gemm = &t->gemm;
    t->best = calloc(t->m.n_params, sizeof *t->best);
    t->x = malloc((size_t)o->c.batch * (size_t)c.in_channels * (size_t)c.frames * sizeof *t->x);
    t->perm = malloc((nsamples ? nsamples : 1) * sizeof *t->perm);
    if (!t->best || !t->x || !t->perm)
        return pg_err_fail(e, "out of memory for training buffers");
    pg_pae_ckpt_tensors_add(&t->tt, &t->m, "param/", t->m.params_mem);
    pg_pae_ckpt_tensors_add(&t->tt, &t->m, "adam_m/", t->opt.m);
    pg_pae_ckpt_tensors_add(&t->tt, &t->m, "adam_v/", t->opt.v);
    if (validate)
        pg_pae_ckpt_tensors_add(&t->tt, &t->m, "best/", t->best);
    t->st.best_val = NAN;
    return 0;
}

/* Mean squared error over every sample of a split, in batches, in order. */
static double validate(trainer *t, const pg_pae_windows *w, int batch)
{
    size_t n = pg_pae_windows_count(w), idx_cap = (size_t)batch;
    size_t *idx = malloc(idx_cap * sizeof *idx);
    if (!idx)
        return NAN;
    double sum = 0;
    for (size_t i = 0; i < n; i += (size_t)batch) {
        size_t B = n - i < (size_t)batch ? n - i : (size_t)batch;
        for (size_t b = 0; b < B; b++)
            idx[b] = i + b;
        pg_pae_windows_batch(w, idx, B, t->x);
        sum += (double)pg_pae_forward(&t->m, t->x, (int)B) * (double)B;
    }
    free(idx);
    return sum / (double)n;
}

/* pg_trainer's callbacks over a trainer. */

static int cb_fresh(void *p, pg_err *e)
{
    trainer *t = p;
    nn_rng_seed(&t->st.rng, (uint64_t)t->o->c.seed);
    pg_pae_init_params(&t->m, &t->st.rng);
    if (t->parent_id > 0) {
        if (pg_pae_ckpt_load_params(t->s, t->parent_id, &t->m, "param/", e) != 0)
            return -1;
        if (pg_pae_ckpt_params_hash(&t->m) != t->parent_hash)
            return pg_err_fail(e, "the parent model's weights changed since this run started; start "
                              "again with --replace");
    }
    memcpy(t->best, t->m.params_mem, t->m.n_params * sizeof(float));
    return 0;
}

static int cb_restore(void *p, int64_t id, pg_err *e)
{
    trainer *t = p;
    unsigned char blob[PG_PAE_STATE_BYTES];
    if (pg_ckpt_load(t->s, id, t->tt.t, t->tt.n, blob, sizeof blob, e) != 0 ||
        pg_pae_ckpt_state_decode(&t->st, blob, e) != 0)
        return pg_err_prefix(e, "cannot resume model '%s'", t->o->c.name);
    t->opt.t = (long)t->st.adam_t;
    return 0;
}

static double cb_step(void *p, const size_t *idx, size_t B, int ep, int j)
{
    trainer *t = p;
    double wd = 0;
    pg_pae_windows_batch(&t->trn->w, idx, B, t->x);
    nn_optim_cosine_wr_at(&t->sched, ep, j, &t->lr, &wd);
    if (j == 0)
        t->lr0 = t->lr, t->wd0 = wd;
    float loss = pg_pae_forward(&t->m, t->x, (int)B);
    if (!isfinite(loss))
        return loss;
    pg_pae_zero_grad(&t->m);
    pg_pae_backward(&t->m);
    nn_optim_adamw_step(&t->opt, t->m.params_mem, t->m.grads_mem, (float)t->lr, (float)wd);
    return loss;
}

static double cb_validate(void *p)
{
    trainer *t = p;
    return validate(t, &t->val->w, t->o->c.batch);
}

static void cb_improved(void *p)
{
    trainer *t = p;
    memcpy(t->best, t->m.params_mem, t->m.n_params * sizeof(float));
}

static int cb_save(void *p, int64_t id, const pg_trainer_epoch *ep, pg_err *e)
{
    trainer *t = p;
    t->st.adam_t = t->opt.t;
    t->st.stopped = ep->stopped;
    unsigned char blob[PG_PAE_STATE_BYTES];
    pg_pae_ckpt_state_encode(&t->st, blob);
    char extra[256];
    snprintf(extra, sizeof extra,
             "{\"wd\":%.9g,\"lr_last\":%.9g,\"seconds\":%.3f,\"samples_per_s\":%.1f,"
             "\"batches\":%d,\"samples\":%zu}", t->wd0, t->lr, ep->seconds,
             (double)ep->samples / ep->seconds, ep->batches, ep->samples);
    pg_train_log lg = {.epoch = ep->epoch, .train_loss = ep->train_loss,
                       .val_loss = ep->val_loss, .lr = t->lr0, .extra_json = extra,
                       .provenance_json = ep->provenance_json};
    return pg_ckpt_save(t->s, id, ep->epoch, ep->last ? "done" : "training", t->tt.t, t->tt.n,
                        blob, sizeof blob, &lg, e);
}

static void cb_note(void *p, char *buf, size_t cap)
{
    const trainer *t = p;
    snprintf(buf, cap, ", lr %.3g", t->lr0);
}

static const pg_trainer_ops pae_ops = {.fresh = cb_fresh, .restore = cb_restore,
                                       .step = cb_step, .validate = cb_validate,
                                       .improved = cb_improved, .save = cb_save,
                                       .note = cb_note};

/* Runs (or continues) a training: epochs from the model's checkpoint (or
 * 0) to o->c.epochs, a checkpoint after each. */
static int train_run(pg_store *s, const train_opts *o, const pg_trainer_start *st,
                     const char *keyhex, const pg_pae_store_data *trn, const pg_pae_store_data *val, pg_err *e)
{
    trainer t;
    size_t n = pg_pae_windows_count(&trn->w);
    pg_trainer run;
    pg_trainer_init(&run, prog, &o->c, n);
    size_t per_epoch = run.per_epoch;
    if (per_epoch > (size_t)0x7fffffff)
        return pg_err_fail(e, "%zu training samples per epoch (at most %d; use --max-batches)",
                       per_epoch, 0x7fffffff);
    nn_optim_cosine_wr sched;
    if (nn_optim_cosine_wr_init(&sched, o->c.lr, o->lr_min, o->wd, o->c.batch, (int)per_epoch,
                          o->restart_period, o->restart_mult, e) != 0)
        return -1;
    if (trainer_init(&t, o, n, val != NULL, e) != 0) {
        trainer_free(&t);
        return -1;
    }
    t.s = s, t.o = o, t.trn = trn, t.val = val, t.sched = sched;
    t.parent_id = st->parent_id, t.parent_hash = st->parent_hash;
    run.batches = sched.batches; /* the schedule's count: the same ceil(per_epoch / batch) */
    run.perm = t.perm, run.validate = val != NULL, run.rng = &t.st.rng;
    run.best_val = &t.st.best_val, run.best_epoch = &t.st.best_epoch;
    run.bad_epochs = &t.st.bad_epochs;
    char phex[17], *cfg = NULL;
    pg_trainer_parent_hex(st, phex);
    int rc = -1, epoch0 = 0;
    int64_t id = 0;
    if (config_json(o, keyhex, phex, &cfg, e) != 0 ||
        pg_trainer_open(&run, &pae_ops, &t, s, "pae", cfg, &st->info, st->resume, st->parent_id,
                        &id, &epoch0, e) != 0)
        goto done;
    fprintf(stderr, "%s: model %s: %zu training windows from %zu clips (%zu per epoch, %d batches "
                    "of %d), %zu validation windows, %d threads\n",
            prog, o->c.name, n, trn->w.nclips, per_epoch, sched.batches, o->c.batch,
            val ? pg_pae_windows_count(&val->w) : 0, o->c.threads);
    rc = pg_trainer_epochs(&run, &pae_ops, &t, id, epoch0, e);
done:
    free(cfg);
    trainer_free(&t);
    return rc;
}

static int cmd_train(int argc, char **argv)
{
    train_opts o;
    train_defaults(&o);
    const char *store = NULL;
    int prc = parse_train(argc, argv, &o, &store);
    if (prc)
        return prc < 0 ? 0 : prc;
    if (!store || !o.c.name[0]) {
        fprintf(stderr, "%s: train needs --store STORE and --name NAME (see --help)\n", prog);
        return 2;
    }
    pg_err e = pg_cli_err();
    if (pg_trainer_check_modes(o.c.resume, o.c.update, o.c.replace, 0, o.c.init_from, o.c.name, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 2;
    }
    if (o.c.early_stopping && !strcmp(o.c.val_split, "none")) {
        fprintf(stderr, "%s: --early-stopping needs a validation split (--val-split)\n", prog);
        return 2;
    }
    pg_store s;
    if (pg_store_open(&s, store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    int rc = 1;
    pg_model_info parent;
    memset(&parent, 0, sizeof parent);
    pg_pae_store_data trn, val;
    memset(&trn, 0, sizeof trn);
    memset(&val, 0, sizeof val);
    char keyhex[17];

    pg_trainer_start st;
    int r = pg_trainer_begin(&st, &opts_ops, prog, &s, o.c.name, "pae", o.c.resume, argc, argv, &o,
                             &e);
    if (r < 0)
        goto fail;
    if (r == 2) {
        rc = 2;
        goto out;
    }
    int resume = st.resume;
    if (!resume) {
        o.frames = (int)(o.fps * o.window) + 1;
        if (o.frames % 2 == 0) {
            fprintf(stderr, "%s: a window of %g s at %g fps is %d frames; a centred window needs "
                            "an odd count (change --window or --fps)\n",
                    prog, o.window, o.fps, o.frames);
            rc = 2;
            goto out;
        }
    }

    /* the data */
    int validate_on = strcmp(o.c.val_split, "none") != 0;
    const char *role = o.c.role[0] ? o.c.role : NULL;
    if (pg_pae_store_load(&s, o.c.split, role, o.c.feature, o.fps, o.frames, &trn, &e) != 0)
        goto fail;
    if (pg_pae_windows_count(&trn.w) == 0) {
        pg_err_fail(&e, "%s: no clip of split %s%s%s has feature '%s' (run the motion stage first)",
                store, o.c.split, o.c.role[0] ? " and role " : "", o.c.role, o.c.feature);
        goto fail;
    }
    if (trn.skipped)
        fprintf(stderr, "%s: %zu clip%s of split %s without '%s' left out\n", prog, trn.skipped,
                trn.skipped > 1 ? "s" : "", o.c.split, o.c.feature);
    if (validate_on) {
        if (pg_pae_store_load(&s, o.c.val_split, role, o.c.feature, o.fps, o.frames, &val, &e) != 0)
            goto fail;
        if (pg_pae_windows_count(&val.w) == 0) {
            pg_err_fail(&e, "%s: no clip of validation split %s has feature '%s' (run the motion "
                        "stage first, or pass --val-split none)", store, o.c.val_split, o.c.feature);
            goto fail;
        }
        if ((int)val.w.cols != (int)trn.w.cols) {
            pg_err_fail(&e, "'%s' has %zu columns in split %s but %zu in %s", o.c.feature, val.w.cols,
                    o.c.val_split, trn.w.cols, o.c.split);
            goto fail;
        }
    }
    if (!resume) {
        o.in_channels = (int)trn.w.cols;
        if (!o.hidden)
            o.hidden = o.in_channels / 3 > 0 ? o.in_channels / 3 : 1;
        if (!o.kernel)
            o.kernel = o.frames;
        if (o.kernel > 2 * o.frames - 1) {
            fprintf(stderr, "%s: --kernel %d is longer than twice the window (%d frames)\n", prog,
                    o.kernel, o.frames);
            rc = 2;
            goto out;
        }
    } else if ((int)trn.w.cols != o.in_channels) {
        pg_err_fail(&e, "model '%s': '%s' now has %zu columns, the run started with %d", o.c.name,
                o.c.feature, trn.w.cols, o.in_channels);
        goto fail;
    }

    /* the parent of a new run (incremental retraining) */
    if (!resume && o.c.init_from[0]) {
        if (pg_trainer_find_parent(&s, o.c.init_from, "pae", &parent, &e) != 0)
            goto fail;
        pg_pae_config pc = arch_of(&o);
        pg_pae tmp;
        if (pg_pae_init(&tmp, &pc, 1, &e) != 0)
            goto fail;
        if (pg_pae_ckpt_load_params(&s, parent.id, &tmp, "param/", &e) != 0) {
            pg_pae_free(&tmp);
            pg_err_prefix(&e, "--init-from %s: its architecture must match this run's", o.c.init_from);
            goto fail;
        }
        st.parent_hash = pg_pae_ckpt_params_hash(&tmp);
        st.parent_id = parent.id;
        pg_pae_free(&tmp);
    }
    if (pg_trainer_key(key_json, &o, 0x7061656b6579ull, trn.key, validate_on ? val.key : 0,
                       st.parent_hash, keyhex, &e) != 0)
        goto fail;

    /* an existing model: resume, skip, replace or refuse */
    char data[1024];
    snprintf(data, sizeof data, "the clips of %s/%s or their '%s'", o.c.split,
             validate_on ? o.c.val_split : "-", o.c.feature);
    r = pg_trainer_decide(&st, &opts_ops, prog, &s, o.c.name, keyhex, o.c.update, o.c.replace,
                          o.c.epochs, 1, data, &e);
    if (r < 0)
        goto fail;
    if (r == 1 || train_run(&s, &o, &st, keyhex, &trn, validate_on ? &val : NULL, &e) == 0) {
        rc = 0;
        goto out;
    }
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
    rc = 1;
out:
    pg_pae_store_free(&trn);
    pg_pae_store_free(&val);
    pg_model_info_free(&parent);
    pg_trainer_start_free(&st);
    pg_store_close(&s);
    return rc;
}

int main(int argc, char **argv)
{
    pg_blas_pin(argc, argv); /* the same kernel on every machine: same bytes */
    if (argc < 2) {
        fprintf(stderr, "%s: expected a command: train (see --help)\n", prog);
        return 2;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "-h") || !strcmp(cmd, "--help")) {
        usage(stdout);
        return 0;
    }
    if (!strcmp(cmd, "--version"))
        return pg_version_print(prog);
    if (!strcmp(cmd, "train"))
        return cmd_train(argc - 1, argv + 1);
    /* the former subcommands are programs of their own now */
    if (!strcmp(cmd, "phases") || !strcmp(cmd, "plot")) {
        fprintf(stderr, "%s: '%s' is now the program pg-%s (see pg-%s --help)\n", prog, cmd, cmd,
                cmd);
        return 2;
    }
    fprintf(stderr, "%s: unknown command '%s' (expected train)\n", prog, cmd);
    return 2;
}
