/* pg-pae: the periodic autoencoder (DeepPhase, SPEC §7) over the store.
 *
 *   train   trains a PAE on the smoothed joint velocities of a split, with
 *           a checkpoint in the store after every epoch (parameters, AdamW
 *           state, trainer state, log), resumable bit for bit; --init-from
 *           starts from an earlier model (incremental retraining).
 *   phases  the phase features of clips (a stage: skipped when the model's
 *           weights and the clip's velocities are unchanged).
 *   plot    an SVG of a clip's phase channels, or of the training loss.
 *
 * Windows are gathered per batch from the clips' matrices (pg_pae_windows);
 * inputs are raw velocities, as in the reference (no normalisation). */
#include "store/pg_store_sql.h"
#include "cli/pg_cli.h"
#include "nn/nn_optim.h"
#include "models/pae/pg_pae.h"
#include "nn/nn_rng.h"
#include "store/pg_ckpt.h"
#include "util/pg_hash.h"
#include "util/pg_json.h"
#include "cli/pg_opt.h"
#include "store/pg_pae_ckpt.h"
#include "models/pae/pg_pae_phase.h"
#include "models/pae/pg_pae_windows.h"
#include "store/pg_stage.h"
#include "store/pg_store.h"
#include "util/pg_svg.h"
#include "cli/pg_train_opts.h"
#include "cli/pg_trainer.h"

#include <cblas.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *prog = "pg-pae";

#define PHASES_CODE_VERSION "phases/1"

static void usage(FILE *f)
{
    fprintf(f,
        "Usage: pg-pae train  --store STORE --name NAME [options]\n"
        "       pg-pae phases --store STORE --model NAME [--clip NAME]... [--split SPLIT] [options]\n"
        "       pg-pae plot   --store STORE --model NAME --clip NAME [--start S] [--seconds S] -o FILE.svg\n"
        "       pg-pae plot   --store STORE --model NAME --loss -o FILE.svg\n"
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
        "      --threads N          OpenBLAS threads (default: the processors online)\n"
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
        "\n"
        "phases: phase (T x 2P), phase_vel (T x 2P) and phase_params (T x 4P) per clip.\n"
        "  -m, --model NAME         the trained model\n"
        "  -c, --clip NAME          a clip (repeatable); default: every clip with the feature\n"
        "      --split SPLIT        only clips of this split\n"
        "      --role ROLE          only clips of this role\n"
        "      --weights W          final (the last checkpoint, default) or best (lowest\n"
        "                           validation loss)\n"
        "      --batch N            windows per forward (512)\n"
        "      --threads N          OpenBLAS threads (1)\n"
        "      --smooth-cutoff HZ   Butterworth cut-off for phase_vel (3.25)\n"
        "      --force              recompute even when up to date\n"
        "      --record-failure     record a failed clip in the store (stage_run)\n"
        "\n"
        "plot: an SVG picture.\n"
        "  -o, --out FILE.svg       the picture\n"
        "      --loss               the training and validation loss per epoch\n"
        "      --clip NAME          the phase channels of this clip\n"
        "      --start S            first second shown (0)\n"
        "      --seconds S          seconds shown (10)\n"
        "  -h, --help               show this help\n"
        "Exit status: 0 done, 1 failure (bad input, a clip failed), 2 usage error.\n");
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
    O_LRMIN, O_WD, O_PERIOD, O_MULT, O_PMODE, O_PHASES, O_HIDDEN, O_WINDOW, O_FPS, O_KERNEL,
    O_WEIGHTS, O_CUTOFF, O_FORCE, O_RECORD, O_LOSS, O_START, O_SECONDS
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

/* The options that shape the weights, as canonical JSON (the training key
 * is its hash with the data's). Epochs, threads and the log interval are
 * left out: a longer run passes through the same weights, and --resume may
 * extend a run. */
static void key_json(const void *opts, pg_json *j)
{
    const train_opts *o = opts;
    pg_pae_config c = {o->in_channels, o->hidden, o->phases, o->frames, o->kernel, o->window, o->phase_mode};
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

static const pg_trainer_opts_ops opts_ops = {train_defaults, opts_from_json, parse_train, key_json,
                                             key_names, sizeof key_names / sizeof key_names[0],
                                             1};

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
        {"feature", o->c.feature, sizeof o->c.feature}, {"split", o->c.split, sizeof o->c.split},
        {"val_split", o->c.val_split, sizeof o->c.val_split}, {"role", o->c.role, sizeof o->c.role},
        {"init_from", o->c.init_from, sizeof o->c.init_from}};
    if (pg_train_opts_config_get_strs(json, strs, sizeof strs / sizeof strs[0], e) != 0)
        return -1;
    const pg_config_int ints[] = {
        {"batch", &o->c.batch}, {"restart_period", &o->restart_period},
        {"early_stopping", &o->c.early_stopping}, {"max_batches", &o->c.max_batches},
        {"epochs", &o->c.epochs}, {"threads", &o->c.threads}};
    if (pg_train_opts_config_get_ints(json, ints, sizeof ints / sizeof ints[0], e) != 0)
        return -1;
    const pg_config_num nums[] = {
        {"fps", &o->fps}, {"lr", &o->c.lr}, {"lr_min", &o->lr_min}, {"wd", &o->wd},
        {"restart_mult", &o->restart_mult}};
    if (pg_train_opts_config_get_nums(json, nums, sizeof nums / sizeof nums[0], 1e9, e) != 0)
        return -1;
    return pg_train_opts_config_get_seed(json, &o->c.seed, e);
}

/* -------------------------------------------------------------- data */

typedef struct split_data {
    pg_pae_windows w;
    uint64_t key;       /* hash of the clips' names and data hashes */
    size_t skipped;     /* clips of the split without the feature */
} split_data;

static int load_split(pg_store *s, const train_opts *o, const char *split, split_data *d, pg_err *e)
{
    memset(d, 0, sizeof *d);
    if (pg_pae_windows_init(&d->w, o->frames, e) != 0)
        return -1;
    const char *role = o->c.role[0] ? o->c.role : NULL;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT c.id, c.name, c.fps, f.data_hash FROM clip c JOIN feature f "
                         "ON f.clip_id = c.id AND f.name = ?3 WHERE c.split = ?1 "
                         "AND (?2 IS NULL OR c.role = ?2) ORDER BY c.name", e) != 0)
        return -1;
    sqlite3_bind_text(st, 1, split, -1, SQLITE_TRANSIENT);
    if (role) sqlite3_bind_text(st, 2, role, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, o->c.feature, -1, SQLITE_TRANSIENT);
    int r, rc = 0;
    uint64_t key = 0x73706c6974ull;
    while (rc == 0 && (r = sqlite3_step(st)) == SQLITE_ROW) {
        int64_t id = sqlite3_column_int64(st, 0);
        char name[256];
        snprintf(name, sizeof name, "%s", (const char *)sqlite3_column_text(st, 1));
        double fps = sqlite3_column_double(st, 2);
        const char *h = (const char *)sqlite3_column_text(st, 3);
        key = pg_hash64(name, strlen(name) + 1, key);
        key = pg_hash64(h ? h : "", h ? strlen(h) : 0, key);
        if (fps > 0 && fabs(fps - o->fps) > 1e-3) {
            rc = pg_err_fail(e, "clip %s is at %g fps, the model's window is %d frames at %g fps "
                            "(pass --fps, or resample the motion)", name, fps, o->frames, o->fps);
            break;
        }
        pg_mat m;
        if (pg_store_get_matrix(s, id, o->c.feature, &m, NULL, e) != 0) {
            rc = -1;
            break;
        }
        if (pg_pae_windows_add(&d->w, &m, name, e) != 0) {
            pg_mat_free(&m);
            rc = -1;
        }
    }
    if (rc == 0 && r != SQLITE_DONE)
        rc = pg_store_fail(s, e, "cannot list clips");
    sqlite3_finalize(st);
    if (rc != 0)
        return -1;
    d->key = key;
    if (pg_store_prepare(s, &st,
                         "SELECT count(*) FROM clip c WHERE c.split = ?1 AND (?2 IS NULL OR c.role = ?2) "
                         "AND NOT EXISTS (SELECT 1 FROM feature f WHERE f.clip_id = c.id AND f.name = ?3)",
                         e) != 0)
        return -1;
    sqlite3_bind_text(st, 1, split, -1, SQLITE_TRANSIENT);
    if (role) sqlite3_bind_text(st, 2, role, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, o->c.feature, -1, SQLITE_TRANSIENT);
    if (sqlite3_step(st) == SQLITE_ROW)
        d->skipped = (size_t)sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return 0;
}

static void split_free(split_data *d) { pg_pae_windows_free(&d->w); }

/* -------------------------------------------------------------- training */

typedef struct trainer {
    pg_pae m;
    nn_optim_adam opt;
    float *best;           /* [n_params] parameters of the best validation epoch */
    pg_pae_train_state st;
    pg_pae_tensors tt;     /* what a checkpoint holds */
    float *x;              /* [batch][C][T] */
    size_t *perm;          /* [train samples] */
    /* the run, for pg_trainer's callbacks */
    pg_store *s;
    const train_opts *o;
    const split_data *trn, *val;
    nn_optim_cosine_wr sched;
    double lr, lr0, wd0;   /* the last batch's rate; the epoch's first rate and decay */
    int64_t parent_id;
    uint64_t parent_hash;
} trainer;

static void trainer_free(trainer *t)
{
    pg_pae_free(&t->m);
    nn_optim_adam_free(&t->opt);
    free(t->best);
    free(t->x);
    free(t->perm);
    memset(t, 0, sizeof *t);
}

static int trainer_init(trainer *t, const train_opts *o, size_t nsamples, int validate, pg_err *e)
{
    memset(t, 0, sizeof *t);
    pg_pae_config c = {o->in_channels, o->hidden, o->phases, o->frames, o->kernel, o->window,
                       o->phase_mode};
    if (pg_pae_init(&t->m, &c, o->c.batch, e) != 0 || nn_optim_adam_init(&t->opt, t->m.n_params, e) != 0)
        return -1;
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

/* Loads a model's parameters (prefix "param/" or "best/") into m. */
static int load_params(pg_store *s, int64_t id, pg_pae *m, const char *prefix, pg_err *e)
{
    pg_pae_tensors tt;
    memset(&tt, 0, sizeof tt);
    pg_pae_ckpt_tensors_add(&tt, m, prefix, m->params_mem);
    return pg_ckpt_load_prefix(s, id, tt.t, tt.n, prefix, e);
}

/* pg_trainer's callbacks over a trainer. */

static int cb_fresh(void *p, pg_err *e)
{
    trainer *t = p;
    nn_rng_seed(&t->st.rng, (uint64_t)t->o->c.seed);
    pg_pae_init_params(&t->m, &t->st.rng);
    if (t->parent_id > 0) {
        if (load_params(t->s, t->parent_id, &t->m, "param/", e) != 0)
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
        return -1;
    t->opt.t = (long)t->st.adam_t;
    return 0;
}

static float cb_step(void *p, const size_t *idx, size_t B, int ep, int j)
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
    pg_train_log lg = {ep->epoch, ep->train_loss, ep->val_loss, t->lr0, extra};
    return pg_ckpt_save(t->s, id, ep->epoch, ep->last ? "done" : "training", t->tt.t, t->tt.n,
                        blob, sizeof blob, &lg, e);
}

static void cb_note(void *p, char *buf, size_t cap)
{
    const trainer *t = p;
    snprintf(buf, cap, ", lr %.3g", t->lr0);
}

static const pg_trainer_ops pae_ops = {cb_fresh, cb_restore, cb_step, cb_validate, cb_improved,
                                       cb_save, cb_note};

/* Runs (or continues) a training: epochs from the model's checkpoint (or
 * 0) to o->c.epochs, a checkpoint after each. */
static int train_run(pg_store *s, const train_opts *o, const pg_model_info *info, int resume,
                     int64_t parent_id, uint64_t parent_hash, const char *keyhex,
                     const split_data *trn, const split_data *val, pg_err *e)
{
    trainer t;
    size_t n = pg_pae_windows_count(&trn->w);
    size_t per_epoch = n;
    if (o->c.max_batches > 0 && (size_t)o->c.max_batches * (size_t)o->c.batch < n)
        per_epoch = (size_t)o->c.max_batches * (size_t)o->c.batch;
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
    t.parent_id = parent_id, t.parent_hash = parent_hash;
    openblas_set_num_threads(o->c.threads);
    pg_trainer run = {prog, o->c.name, "PG_PAE_TEST_KILL_AFTER_EPOCH", o->c.epochs, o->c.batch,
                      sched.batches, o->c.early_stopping, o->c.log_every, n, per_epoch, t.perm,
                      val != NULL, &t.st.rng, &t.st.best_val, &t.st.best_epoch,
                      &t.st.bad_epochs};
    char phex[17] = "", *cfg = NULL;
    if (parent_id > 0)
        pg_hash_hex(parent_hash, phex);
    int rc = -1, epoch0 = 0;
    int64_t id = 0;
    if (config_json(o, keyhex, phex, &cfg, e) != 0 ||
        pg_trainer_open(&run, &pae_ops, &t, s, "pae", cfg, info, resume, parent_id, &id, &epoch0,
                        e) != 0)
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
    int rc = 1, resume = o.c.resume;
    pg_model_info info, parent;
    memset(&info, 0, sizeof info);
    memset(&parent, 0, sizeof parent);
    split_data trn, val;
    memset(&trn, 0, sizeof trn);
    memset(&val, 0, sizeof val);
    uint64_t parent_hash = 0;
    int64_t parent_id = 0;
    char keyhex[17];

    int have = 0;
    if (pg_trainer_find_run(&s, o.c.name, "pae", resume, &info, &have, &e) != 0)
        goto fail;
    if (resume) {
        /* the stored configuration, with the command line applied over it:
         * only options outside the key (epochs, threads, ...) may change */
        train_opts stored, merged;
        int r = pg_trainer_resume_opts(&opts_ops, prog, &info, argc, argv, &stored, &merged,
                                       sizeof merged, &e);
        if (r < 0)
            goto fail;
        if (r == 2) {
            rc = 2;
            goto out;
        }
        o = merged;
        o.c.resume = 1;
        char ph[32] = "";
        pg_json_get(info.config_json, "parent_hash", ph, sizeof ph);
        parent_hash = ph[0] ? strtoull(ph, NULL, 16) : 0;
        parent_id = info.parent_id;
    } else {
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
    if (load_split(&s, &o, o.c.split, &trn, &e) != 0)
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
        if (load_split(&s, &o, o.c.val_split, &val, &e) != 0)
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
        pg_pae_config pc = {o.in_channels, o.hidden, o.phases, o.frames, o.kernel, o.window,
                            o.phase_mode};
        pg_pae tmp;
        if (pg_pae_init(&tmp, &pc, 1, &e) != 0)
            goto fail;
        if (load_params(&s, parent.id, &tmp, "param/", &e) != 0) {
            pg_pae_free(&tmp);
            pg_err_prefix(&e, "--init-from %s: its architecture must match this run's", o.c.init_from);
            goto fail;
        }
        parent_hash = pg_pae_ckpt_params_hash(&tmp);
        parent_id = parent.id;
        pg_pae_free(&tmp);
    }
    if (pg_trainer_key(key_json, &o, 0x7061656b6579ull, trn.key, validate_on ? val.key : 0,
                       parent_hash, keyhex, &e) != 0)
        goto fail;
    char stored_key[64] = "";
    if (have)
        pg_json_get(info.config_json, "train_key", stored_key, sizeof stored_key);

    /* an existing model: resume, skip, replace or refuse */
    if (resume) {
        if (strcmp(stored_key, keyhex) != 0) {
            pg_err_fail(&e, "model '%s': its training data changed since the run started (the clips "
                        "of %s/%s or their '%s'); start again with --replace or --update",
                    o.c.name, o.c.split, validate_on ? o.c.val_split : "-", o.c.feature);
            goto fail;
        }
    } else if (have) {
        int same = strcmp(stored_key, keyhex) == 0, stopped = 0;
        if (o.c.update && same) {
            train_opts so;
            train_defaults(&so);
            if (opts_from_json(&so, info.config_json, &e) != 0)
                goto fail;
            /* done before its epochs: early stopping ended it */
            stopped = !strcmp(info.status, "done") && info.epoch < so.c.epochs;
        }
        int r = pg_trainer_existing(&s, prog, &info, o.c.update, o.c.replace, same, o.c.epochs, stopped,
                                    &resume, &e);
        if (r < 0)
            goto fail;
        if (r == 1) {
            rc = 0;
            goto out;
        }
    }
    if (pg_trainer_nothing_to_do(prog, &info, resume, o.c.epochs)) {
        rc = 0;
        goto out;
    }
    if (train_run(&s, &o, &info, resume, parent_id, parent_hash, keyhex, &trn,
                  validate_on ? &val : NULL, &e) == 0) {
        rc = 0;
        goto out;
    }
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
    rc = 1;
out:
    split_free(&trn);
    split_free(&val);
    pg_model_info_free(&info);
    pg_model_info_free(&parent);
    pg_store_close(&s);
    return rc;
}

/* ------------------------------------------------------------ the model */

typedef struct loaded_model {
    pg_pae m;
    pg_model_info info;
    char hash[17];       /* of the weights in use */
    char feature[64];    /* its input feature */
    double fps;
} loaded_model;

static void loaded_free(loaded_model *lm)
{
    pg_pae_free(&lm->m);
    pg_model_info_free(&lm->info);
}

static int load_model(pg_store *s, const char *name, const char *weights, int batch,
                      loaded_model *lm, pg_err *e)
{
    memset(lm, 0, sizeof *lm);
    int r = pg_model_find(s, name, &lm->info, e);
    if (r != 0) {
        if (r == 1)
            pg_err_prefix(e, "--model");
        return -1;
    }
    if (strcmp(lm->info.kind, "pae") != 0)
        return pg_err_fail(e, "model '%s' is a %s model, not a pae", name, lm->info.kind);
    if (lm->info.epoch == 0)
        return pg_err_fail(e, "model '%s' has no checkpoint yet (its training has not finished an "
                          "epoch)", name);
    pg_pae_config c;
    if (pg_pae_ckpt_config_parse(&c, lm->info.config_json, e) != 0)
        return pg_err_prefix(e, "model '%s'", name);
    char buf[64];
    if (pg_json_get(lm->info.config_json, "feature", lm->feature, sizeof lm->feature) != 0)
        snprintf(lm->feature, sizeof lm->feature, "velocities");
    lm->fps = pg_json_get(lm->info.config_json, "fps", buf, sizeof buf) == 0 ? atof(buf) : 30.0;
    if (pg_pae_init(&lm->m, &c, batch, e) != 0)
        return -1;
    const char *prefix = !strcmp(weights, "best") ? "best/" : "param/";
    if (load_params(s, lm->info.id, &lm->m, prefix, e) != 0) {
        if (!strcmp(weights, "best") && strstr(e->msg, "has no tensor"))
            return pg_err_fail(e, "model '%s' has no best weights (it was trained without "
                              "validation); use --weights final", name);
        return -1;
    }
    if (strcmp(lm->info.status, "done") != 0)
        pg_cli_warn("%s: model %s is still training (epoch %d); its latest checkpoint is used", prog,
                name, lm->info.epoch);
    pg_hash_hex(pg_pae_ckpt_params_hash(&lm->m), lm->hash);
    return 0;
}

/* ------------------------------------------------------------- phases */

typedef struct phase_opts {
    const char *store, *model, *split, *role, *weights;
    const char **clips;
    size_t nclips;
    int batch, threads, force, record_failure;
    double cutoff;
} phase_opts;

static int feature_hash(pg_store *s, int64_t clip, const char *name, char out[17], pg_err *e)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT data_hash FROM feature WHERE clip_id = ? AND name = ?", e) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_text(st, 2, name, -1, SQLITE_TRANSIENT);
    int r = sqlite3_step(st), rc = 1;
    if (r == SQLITE_ROW) {
        snprintf(out, 17, "%s", (const char *)sqlite3_column_text(st, 0));
        rc = 0;
    } else if (r != SQLITE_DONE) {
        rc = pg_store_fail(s, e, "cannot read feature");
    }
    sqlite3_finalize(st);
    return rc;
}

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

/* Smoothing filter for a clip's rate (the motion stage's snapping: whole
 * frames per second). */
static int clip_filter(const pg_clip_info *ci, double cutoff, pg_butter *bw, pg_err *e)
{
    double fps = ci->fps > 0 ? floor(ci->fps + 0.5) : 30.0;
    if (pg_butter_design(bw, cutoff, 1.0 / fps, e) != 0)
        return pg_err_prefix(e, "clip %s at %g fps", ci->name, fps);
    return 0;
}

/* 0 done, 1 up to date, -1 failed. */
static int phases_clip(pg_store *s, const phase_opts *o, loaded_model *lm, const char *params,
                       const char *defaults, int64_t clip, pg_err *e)
{
    pg_clip_info ci;
    if (pg_store_clip_get(s, clip, &ci, e) != 0)
        return -1;
    char vh[17];
    int r = feature_hash(s, clip, lm->feature, vh, e);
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
    pg_mat vel;
    pg_pae_phases ph;
    pg_butter bw;
    memset(&ph, 0, sizeof ph);
    if (ci.fps > 0 && fabs(ci.fps - lm->fps) > 1e-3) {
        pg_err_fail(e, "clip %s is at %g fps, model %s was trained at %g fps", ci.name, ci.fps,
                lm->info.name, lm->fps);
        goto fail;
    }
    if (clip_filter(&ci, o->cutoff, &bw, e) != 0)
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
    if (pg_store_put_matrix(s, clip, "phase", &ph.phase, &ph.phase_labels, &meta, e) != 0 ||
        pg_store_put_matrix(s, clip, "phase_vel", &ph.phase_vel, &ph.vel_labels, &meta, e) != 0 ||
        pg_store_put_matrix(s, clip, "phase_params", &ph.params, &ph.params_labels, &meta, e) != 0) {
        pg_store_rollback(s);
        goto fail;
    }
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

static int list_clips(pg_store *s, const char *split, const char *role, const char *feature,
                      int64_t **ids, size_t *n, pg_err *e)
{
    *ids = NULL;
    *n = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT c.id FROM clip c WHERE (?1 IS NULL OR c.split = ?1) AND "
                         "(?2 IS NULL OR c.role = ?2) AND EXISTS (SELECT 1 FROM feature f WHERE "
                         "f.clip_id = c.id AND f.name = ?3) ORDER BY c.name", e) != 0)
        return -1;
    if (split) sqlite3_bind_text(st, 1, split, -1, SQLITE_TRANSIENT);
    if (role) sqlite3_bind_text(st, 2, role, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, feature, -1, SQLITE_TRANSIENT);
    size_t cap = 0;
    int r;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 64;
            int64_t *ni = realloc(*ids, cap * sizeof *ni);
            if (!ni) {
                sqlite3_finalize(st);
                return pg_err_fail(e, "out of memory");
            }
            *ids = ni;
        }
        (*ids)[(*n)++] = sqlite3_column_int64(st, 0);
    }
    sqlite3_finalize(st);
    return r == SQLITE_DONE ? 0 : pg_store_fail(s, e, "cannot list clips");
}

static const struct option phase_lopts[] = {
    {"store", required_argument, NULL, 's'},     {"model", required_argument, NULL, 'm'},
    {"clip", required_argument, NULL, 'c'},      {"split", required_argument, NULL, O_SPLIT},
    {"role", required_argument, NULL, O_ROLE},   {"weights", required_argument, NULL, O_WEIGHTS},
    {"batch", required_argument, NULL, O_BATCH}, {"threads", required_argument, NULL, O_THREADS},
    {"smooth-cutoff", required_argument, NULL, O_CUTOFF}, {"force", no_argument, NULL, O_FORCE},
    {"record-failure", no_argument, NULL, O_RECORD}, {"help", no_argument, NULL, 'h'},
    {NULL, 0, NULL, 0}};

static int cmd_phases(int argc, char **argv)
{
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
    optind = 0;
    while ((c = getopt_long(argc, argv, "s:m:c:h", phase_lopts, NULL)) != -1) {
        const char *bad = NULL;
        switch (c) {
        case 's': o.store = optarg; break;
        case 'm': o.model = optarg; break;
        case 'c': o.clips[o.nclips++] = optarg; break;
        case O_SPLIT: if (!pg_opt_is_split(optarg)) bad = "split: expected trn, val or tst"; else o.split = optarg; break;
        case O_ROLE: if (!pg_opt_is_role(optarg)) bad = "role: expected main-agent or interloctr"; else o.role = optarg; break;
        case O_WEIGHTS:
            if (strcmp(optarg, "final") && strcmp(optarg, "best")) bad = "weights: expected final or best";
            else o.weights = optarg;
            break;
        case O_BATCH: if (pg_opt_int(optarg, 1, 65536, &o.batch)) bad = "batch: expected 1..65536"; break;
        case O_THREADS: if (pg_opt_int(optarg, 1, 256, &o.threads)) bad = "threads: expected 1..256"; break;
        case O_CUTOFF: if (pg_opt_num(optarg, 1e-6, 1e6, &o.cutoff)) bad = "smooth-cutoff: expected a positive number of Hz"; break;
        case O_FORCE: o.force = 1; break;
        case O_RECORD: o.record_failure = 1; break;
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
    openblas_set_num_threads(o.threads);
    pg_err e = pg_cli_err();
    pg_store s;
    if (pg_store_open(&s, o.store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        rc = 1;
        goto out_opts;
    }
    rc = 1;
    loaded_model lm;
    int64_t *ids = NULL;
    size_t n = 0, failed = 0, done = 0, skipped = 0;
    char *params = NULL, *defaults = NULL;
    if (load_model(&s, o.model, o.weights, o.batch, &lm, &e) != 0)
        goto fail;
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
        if (list_clips(&s, o.split, o.role, lm.feature, &ids, &n, &e) != 0)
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
    loaded_free(&lm);
    pg_store_close(&s);
out_opts:
    free(o.clips);
    return rc;
}

/* --------------------------------------------------------------- plots */

static const char *const palette[8] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                       "#9467bd", "#8c564b", "#e377c2", "#17becf"};

/* The training (and validation) loss per epoch, log scale. */
static int plot_loss(pg_store *s, const pg_model_info *info, const char *out, pg_err *e)
{
    pg_train_log *rows;
    size_t n;
    if (pg_ckpt_log(s, info->id, &rows, &n, e) != 0)
        return -1;
    if (n == 0) {
        free(rows);
        return pg_err_fail(e, "model '%s' has no training log yet", info->name);
    }
    double *x = malloc(n * sizeof *x), *yt = malloc(n * sizeof *yt), *yv = malloc(n * sizeof *yv);
    if (!x || !yt || !yv) {
        free(x), free(yt), free(yv), free(rows);
        return pg_err_fail(e, "out of memory");
    }
    double lo = INFINITY, hi = -INFINITY;
    int has_val = 0;
    for (size_t i = 0; i < n; i++) {
        x[i] = rows[i].epoch;
        yt[i] = rows[i].train_loss;
        yv[i] = rows[i].val_loss;
        for (int k = 0; k < 2; k++) {
            double v = k ? yv[i] : yt[i];
            if (isfinite(v) && v > 0) {
                lo = v < lo ? v : lo;
                hi = v > hi ? v : hi;
                has_val |= k;
            }
        }
    }
    if (!(lo <= hi)) {
        lo = 1e-3;
        hi = 1;
    }
    pg_svg g;
    pg_svg_init(&g, 720, 440);
    char title[400];
    snprintf(title, sizeof title, "PAE %s: loss per epoch (MSE, log scale)", info->name);
    pg_svg_text(&g, 360, 22, title, 14, "middle", "#000000", 0);
    pg_svg_panel p = {80, 40, 600, 340, x[0] - 0.5, x[n - 1] + 0.5, lo / 1.15, hi * 1.15, 1};
    if (n == 1)
        p.x0 = x[0] - 1, p.x1 = x[0] + 1;
    pg_svg_axes(&g, &p, 10, 6, "epoch", "loss");
    pg_svg_plot(&g, &p, x, yt, n, palette[0], 1.8);
    if (has_val)
        pg_svg_plot(&g, &p, x, yv, n, palette[1], 1.8);
    pg_svg_line(&g, 560, 56, 584, 56, palette[0], 2, NULL);
    pg_svg_text(&g, 590, 60, "training", 11, "start", "#000000", 0);
    if (has_val) {
        pg_svg_line(&g, 560, 74, 584, 74, palette[1], 2, NULL);
        pg_svg_text(&g, 590, 78, "validation", 11, "start", "#000000", 0);
    }
    int rc = pg_svg_write(&g, out, e);
    pg_svg_free(&g);
    free(x), free(yt), free(yv), free(rows);
    return rc;
}

/* The phase channels of a clip over [start, start + seconds): per channel
 * the phase S as a sawtooth in [0, 1) (wrapping where it completes a
 * period) over the amplitude A (grey, scaled by the largest amplitude
 * shown), as in DeepPhase's phase-channel pictures. */
static int plot_phases(pg_store *s, loaded_model *lm, const char *clip, double start,
                       double seconds, const char *out, pg_err *e)
{
    int64_t id;
    int r = pg_store_clip_find(s, clip, &id, e);
    if (r != 0)
        return r < 0 ? -1 : pg_err_fail(e, "%s: no clip named '%s'", s->path, clip);
    pg_clip_info ci;
    if (pg_store_clip_get(s, id, &ci, e) != 0)
        return -1;
    pg_mat vel;
    r = pg_store_get_matrix(s, id, lm->feature, &vel, NULL, e);
    if (r != 0)
        return r < 0 ? -1 : pg_err_fail(e, "clip %s has no feature '%s' (run the motion stage first)",
                                    clip, lm->feature);
    pg_butter bw;
    pg_pae_phases ph;
    memset(&ph, 0, sizeof ph);
    if (clip_filter(&ci, PG_BUTTER_FC, &bw, e) != 0 ||
        pg_pae_phase_clip(&lm->m, &vel, &bw, &ph, e) != 0) {
        pg_mat_free(&vel);
        return -1;
    }
    pg_mat_free(&vel);
    double fps = ci.fps > 0 ? ci.fps : lm->fps;
    size_t T = ph.params.rows, f0 = (size_t)floor(start * fps), f1 = f0 + (size_t)ceil(seconds * fps);
    if (f0 >= T) {
        pg_pae_phases_free(&ph);
        return pg_err_fail(e, "--start %g s is past the end of clip %s (%.2f s)", start, clip,
                       (double)T / fps);
    }
    if (f1 > T)
        f1 = T;
    size_t n = f1 - f0;
    int P = lm->m.cfg.phase_channels;
    double *tx = malloc(n * sizeof *tx), *ys = malloc(n * sizeof *ys), *ya = malloc(n * sizeof *ya);
    if (!tx || !ys || !ya) {
        free(tx), free(ys), free(ya);
        pg_pae_phases_free(&ph);
        return pg_err_fail(e, "out of memory");
    }
    double amax = 0;
    for (size_t f = f0; f < f1; f++)
        for (int i = 0; i < P; i++) {
            double a = pg_mat_row(&ph.params, f)[4 * i];
            amax = a > amax ? a : amax;
        }
    double top = 46, ph_h = 56, gap = 22, left = 70, width = 820;
    pg_svg g;
    pg_svg_init(&g, left + width + 150, top + P * (ph_h + gap) + 30);
    char title[600];
    snprintf(title, sizeof title, "%s: phase channels of PAE %s, %.1f-%.1f s (phase S in periods, "
             "grey: amplitude A / %.3g)", clip, lm->info.name, (double)f0 / fps, (double)f1 / fps,
             amax > 0 ? amax : 1.0);
    pg_svg_text(&g, left, 24, title, 13, "start", "#000000", 0);
    for (int i = 0; i < P; i++) {
        double fsum = 0, asum = 0;
        for (size_t k = 0; k < n; k++) {
            const float *q = pg_mat_row(&ph.params, f0 + k) + 4 * i;
            tx[k] = (double)(f0 + k) / fps;
            double sv = q[3] - floor(q[3]);
            ys[k] = sv;
            ya[k] = amax > 0 ? q[0] / amax : 0;
            fsum += q[1];
            asum += q[0];
        }
        pg_svg_panel p = {left, top + i * (ph_h + gap), width, ph_h, tx[0],
                          n > 1 ? tx[n - 1] : tx[0] + 1.0 / fps, 0, 1, 0};
        pg_svg_axes(&g, &p, 10, 2, i == P - 1 ? "time (s)" : NULL, NULL);
        pg_svg_plot(&g, &p, tx, ya, n, "#aaaaaa", 1.2);
        /* the sawtooth, split at wraps so no vertical strokes are drawn */
        size_t k0 = 0;
        for (size_t k = 1; k <= n; k++)
            if (k == n || fabs(ys[k] - ys[k - 1]) > 0.5) {
                pg_svg_plot(&g, &p, tx + k0, ys + k0, k - k0, palette[i % 8], 1.4);
                k0 = k;
            }
        char lab[128];
        snprintf(lab, sizeof lab, "p%d", i);
        pg_svg_text(&g, left - 40, p.py + ph_h / 2 + 4, lab, 12, "middle", palette[i % 8], 0);
        snprintf(lab, sizeof lab, "F %.2f Hz", n ? fsum / (double)n : 0.0);
        pg_svg_text(&g, left + width + 8, p.py + ph_h / 2 - 4, lab, 10, "start", "#000000", 0);
        snprintf(lab, sizeof lab, "A %.3g", n ? asum / (double)n : 0.0);
        pg_svg_text(&g, left + width + 8, p.py + ph_h / 2 + 10, lab, 10, "start", "#000000", 0);
    }
    int rc = pg_svg_write(&g, out, e);
    pg_svg_free(&g);
    free(tx), free(ys), free(ya);
    pg_pae_phases_free(&ph);
    return rc;
}

static const struct option plot_lopts[] = {
    {"store", required_argument, NULL, 's'},      {"model", required_argument, NULL, 'm'},
    {"clip", required_argument, NULL, 'c'},       {"out", required_argument, NULL, 'o'},
    {"loss", no_argument, NULL, O_LOSS},          {"start", required_argument, NULL, O_START},
    {"seconds", required_argument, NULL, O_SECONDS}, {"weights", required_argument, NULL, O_WEIGHTS},
    {"threads", required_argument, NULL, O_THREADS}, {"help", no_argument, NULL, 'h'},
    {NULL, 0, NULL, 0}};

static int cmd_plot(int argc, char **argv)
{
    const char *store = NULL, *model = NULL, *clip = NULL, *out = NULL, *weights = "final";
    int loss = 0, threads = 1, c;
    double start = 0, seconds = 10;
    optind = 0;
    while ((c = getopt_long(argc, argv, "s:m:c:o:h", plot_lopts, NULL)) != -1) {
        const char *bad = NULL;
        switch (c) {
        case 's': store = optarg; break;
        case 'm': model = optarg; break;
        case 'c': clip = optarg; break;
        case 'o': out = optarg; break;
        case O_LOSS: loss = 1; break;
        case O_START: if (pg_opt_num(optarg, 0, 1e7, &start)) bad = "start: expected seconds >= 0"; break;
        case O_SECONDS: if (pg_opt_num(optarg, 1e-3, 1e6, &seconds)) bad = "seconds: expected a positive number"; break;
        case O_WEIGHTS:
            if (strcmp(optarg, "final") && strcmp(optarg, "best")) bad = "weights: expected final or best";
            else weights = optarg;
            break;
        case O_THREADS: if (pg_opt_int(optarg, 1, 256, &threads)) bad = "threads: expected 1..256"; break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
        if (bad) {
            fprintf(stderr, "%s: --%s, got '%s'\n", prog, bad, optarg);
            return 2;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s'\n", prog, argv[optind]);
        return 2;
    }
    if (!store || !model || !out) {
        fprintf(stderr, "%s: plot needs --store STORE, --model NAME and -o FILE.svg (see --help)\n", prog);
        return 2;
    }
    if (loss == !!clip) {
        fprintf(stderr, "%s: plot needs one of --loss or --clip NAME\n", prog);
        return 2;
    }
    openblas_set_num_threads(threads);
    pg_err e = pg_cli_err();
    pg_store s;
    if (pg_store_open(&s, store, PG_STORE_READONLY, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    int rc;
    if (loss) {
        pg_model_info info;
        memset(&info, 0, sizeof info);
        int r = pg_model_find(&s, model, &info, &e);
        if (r == 0 && strcmp(info.kind, "pae") != 0)
            r = pg_err_fail(&e, "model '%s' is a %s model, not a pae", model, info.kind);
        rc = r == 0 ? plot_loss(&s, &info, out, &e) : -1;
        pg_model_info_free(&info);
    } else {
        loaded_model lm;
        rc = load_model(&s, model, weights, 512, &lm, &e);
        if (rc == 0)
            rc = plot_phases(&s, &lm, clip, start, seconds, out, &e);
        loaded_free(&lm);
    }
    if (rc != 0)
        fprintf(stderr, "%s: %s\n", prog, e.msg);
    else
        fprintf(stderr, "%s: wrote %s\n", prog, out);
    pg_store_close(&s);
    return rc != 0 ? 1 : 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "%s: expected a command: train, phases or plot (see --help)\n", prog);
        return 2;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "-h") || !strcmp(cmd, "--help")) {
        usage(stdout);
        return 0;
    }
    if (!strcmp(cmd, "train"))
        return cmd_train(argc - 1, argv + 1);
    if (!strcmp(cmd, "phases"))
        return cmd_phases(argc - 1, argv + 1);
    if (!strcmp(cmd, "plot"))
        return cmd_plot(argc - 1, argv + 1);
    fprintf(stderr, "%s: unknown command '%s' (expected train, phases or plot)\n", prog, cmd);
    return 2;
}
