/* pg-moe: trains the motion generator (the mixture of experts of SPEC §7)
 * over the store.
 *
 * The samples are every frame of the main-agent clips of a split: the
 * clip's own state (6D rotations + velocities by default), its control
 * (its own MFCC and GloVe, and the `codes` feature, which encodes the
 * interlocutor's motion), its phases; built on the fly per batch
 * (pg_moe_data). The state and phase normalisation is computed over the
 * training clips and stored with the model. A checkpoint (parameters, Adam
 * state, batch-norm statistics, normalisation, trainer state, log) goes
 * into the store after every epoch, so --resume continues bit for bit;
 * --init-from starts from an earlier model (incremental retraining);
 * --update trains only when needed (pipelines). */
#include "cli/pg_blas_pin.h"
#include "cli/pg_cli.h"
#include "nn/nn_gemm.h"
#include "models/moe/pg_moe.h"
#include "nn/nn_optim.h"
#include "nn/nn_rng.h"
#include "store/pg_ckpt.h"
#include "util/pg_json.h"
#include "cli/pg_opt.h"
#include "store/pg_moe_ckpt.h"
#include "store/pg_moe_store.h"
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

static const char *prog = "pg-moe";

static void usage(FILE *f)
{
    fprintf(f,
        "Usage: pg-moe train --store STORE --name NAME [options]\n"
        "\n"
        "train: the motion generator on the main-agent clips of a split; a checkpoint in the\n"
        "store after every epoch. Defaults are the paper's (SPEC section 7).\n"
        "  -s, --store STORE        the feature store\n"
        "  -n, --name NAME          model name\n"
        "      --split SPLIT        training split (trn)\n"
        "      --val-split SPLIT    validation split (val; 'none': no validation)\n"
        "      --state LIST         state features, comma-separated (rot6d,velocities)\n"
        "      --control LIST       control features (mfcc,glove,codes)\n"
        "      --phase NAME         phase feature; its velocities are NAME_vel (phase)\n"
        "      --epochs N           epochs (50)\n"
        "      --batch N            batch size (2048)\n"
        "      --lr X               Adam learning rate (1e-4)\n"
        "      --seed N             seed of initialisation, shuffles and dropout (1)\n"
        "      --threads N          threads of the products (default: the processors online;\n"
        "                           any count gives the same bytes)\n"
        "      --hidden N           expert layer width (1024)\n"
        "      --experts N          experts (8)\n"
        "      --gating-hidden N    gating network width (64)\n"
        "      --enc-width N        control encoder width and GRU hidden size (the state's)\n"
        "      --dropout P          gating and motion network dropout (0.3)\n"
        "      --enc-dropout P      control encoder dropout (0.1)\n"
        "      --include-last       the last frame of a clip is a sample too, with a zero next\n"
        "                           state (the reference's); default: skipped\n"
        "      --max-batches N      at most N batches per epoch (tests, quick looks)\n"
        "      --log-every SECONDS  progress line interval within an epoch (10; 0: off)\n"
        "      --resume             continue the interrupted or finished run NAME\n"
        "                           (--epochs may extend it; its other options are kept)\n"
        "      --update             train only if needed: nothing when NAME is complete with\n"
        "                           the same options and data, resume when it was interrupted,\n"
        "                           else train it again (for pipelines)\n"
        "      --replace            delete an existing model NAME first\n"
        "      --init-from MODEL    start from MODEL's weights and normalisation (incremental\n"
        "                           retraining; the new model records MODEL as its parent)\n"
        "      --print-key          print the run's training key (a hash of the options that\n"
        "                           shape the weights, the data and the parent) and exit;\n"
        "                           pipelines train only when it changes\n"
        "  -h, --help               show this help\n"
        "      --version            show the version, compiler and BLAS\n"
        "Exit status: 0 done, 1 failure (bad input), 2 usage error.\n");
}

/* ---------------------------------------------------------------- options */

typedef struct train_opts {
    pg_train_opts c; /* --name, --split, --epochs, ... (pg_train_opts.h) */
    char state[512], control[512], phase[PG_MOE_NAME_MAX];
    int include_last;
    int hidden, experts, gating_hidden, enc_width;
    double dropout, enc_dropout;
} train_opts;

static void train_defaults(void *opts)
{
    train_opts *o = opts;
    memset(o, 0, sizeof *o);
    snprintf(o->c.split, sizeof o->c.split, "trn");
    snprintf(o->c.val_split, sizeof o->c.val_split, "val");
    snprintf(o->state, sizeof o->state, "rot6d,velocities");
    snprintf(o->control, sizeof o->control, "mfcc,glove,codes");
    snprintf(o->phase, sizeof o->phase, "phase");
    o->c.epochs = 50;
    o->c.batch = 2048;
    o->c.lr = 1e-4;
    o->c.seed = 1;
    o->hidden = 1024;
    o->experts = 8;
    o->gating_hidden = 64;
    o->dropout = 0.3;
    o->enc_dropout = 0.1;
    o->c.log_every = 10.0;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    o->c.threads = n < 1 ? 1 : n > 64 ? 64 : (int)n;
}

enum {
    /* the shared options first, in pg_train_opts.h's order */
    O_SPLIT = PG_TRAIN_O_SPLIT, O_VAL, O_ROLE, O_FEATURE, O_EPOCHS, O_BATCH, O_LR, O_SEED,
    O_THREADS, O_EARLY, O_MAXB, O_LOGEVERY, O_RESUME, O_UPDATE, O_REPLACE, O_INIT, O_PRINTKEY,
    O_STATE, O_CONTROL, O_PHASE, O_HIDDEN, O_EXPERTS, O_GHIDDEN, O_ENCW, O_DROPOUT, O_ENCDROP,
    O_LAST
};

static const struct option train_lopts[] = {
    {"store", required_argument, NULL, 's'},       {"name", required_argument, NULL, 'n'},
    {"split", required_argument, NULL, O_SPLIT},   {"val-split", required_argument, NULL, O_VAL},
    {"state", required_argument, NULL, O_STATE},   {"control", required_argument, NULL, O_CONTROL},
    {"phase", required_argument, NULL, O_PHASE},   {"epochs", required_argument, NULL, O_EPOCHS},
    {"batch", required_argument, NULL, O_BATCH},   {"lr", required_argument, NULL, O_LR},
    {"seed", required_argument, NULL, O_SEED},     {"threads", required_argument, NULL, O_THREADS},
    {"hidden", required_argument, NULL, O_HIDDEN}, {"experts", required_argument, NULL, O_EXPERTS},
    {"gating-hidden", required_argument, NULL, O_GHIDDEN},
    {"enc-width", required_argument, NULL, O_ENCW},
    {"dropout", required_argument, NULL, O_DROPOUT},
    {"enc-dropout", required_argument, NULL, O_ENCDROP},
    {"include-last", no_argument, NULL, O_LAST},   {"max-batches", required_argument, NULL, O_MAXB},
    {"log-every", required_argument, NULL, O_LOGEVERY},
    {"resume", no_argument, NULL, O_RESUME},       {"update", no_argument, NULL, O_UPDATE},
    {"replace", no_argument, NULL, O_REPLACE},     {"init-from", required_argument, NULL, O_INIT},
    {"print-key", no_argument, NULL, O_PRINTKEY},
    {"help", no_argument, NULL, 'h'},              {NULL, 0, NULL, 0}};

/* The options of this trainer only (pg_train_own_fn). */
static int train_own(void *opts, int c, const char *arg, const char **bad, pg_err *e)
{
    train_opts *o = opts;
    switch (c) {
    case O_STATE: return pg_opt_copy(o->state, sizeof o->state, arg, "state", e);
    case O_CONTROL: return pg_opt_copy(o->control, sizeof o->control, arg, "control", e);
    case O_PHASE:
        if (!*arg) *bad = "phase: expected a feature name";
        else return pg_opt_copy(o->phase, sizeof o->phase - 4, arg, "phase", e);
        break;
    case O_HIDDEN: if (pg_opt_int(arg, 1, 65536, &o->hidden)) *bad = "hidden: expected 1..65536"; break;
    case O_EXPERTS: if (pg_opt_int(arg, 1, 256, &o->experts)) *bad = "experts: expected 1..256"; break;
    case O_GHIDDEN: if (pg_opt_int(arg, 1, 65536, &o->gating_hidden)) *bad = "gating-hidden: expected 1..65536"; break;
    case O_ENCW: if (pg_opt_int(arg, 1, 65536, &o->enc_width)) *bad = "enc-width: expected 1..65536"; break;
    case O_DROPOUT: if (pg_opt_num(arg, 0, 0.99, &o->dropout)) *bad = "dropout: expected a probability in 0..0.99"; break;
    case O_ENCDROP: if (pg_opt_num(arg, 0, 0.99, &o->enc_dropout)) *bad = "enc-dropout: expected a probability in 0..0.99"; break;
    case O_LAST: o->include_last = 1; break;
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

/* The options that shape the weights (the training key hashes them with
 * the data). Epochs, threads and the log interval are left out: a longer
 * run passes through the same weights, and --resume may extend a run. */
static void key_json(const void *opts, pg_json *j)
{
    const train_opts *o = opts;
    pg_json_kv_str(j, "split", o->c.split);
    pg_json_kv_str(j, "val_split", o->c.val_split);
    pg_json_kv_str(j, "state_features", o->state);
    pg_json_kv_str(j, "control_features", o->control);
    pg_json_kv_str(j, "phase_feature", o->phase);
    pg_json_kv_int(j, "batch", o->c.batch);
    pg_json_kv_num(j, "lr", o->c.lr);
    pg_json_kv_int(j, "seed", o->c.seed);
    pg_json_kv_int(j, "hidden_opt", o->hidden);
    pg_json_kv_int(j, "experts_opt", o->experts);
    pg_json_kv_int(j, "gating_hidden_opt", o->gating_hidden);
    pg_json_kv_int(j, "enc_width_opt", o->enc_width);
    pg_json_kv_num(j, "dropout_opt", o->dropout);
    pg_json_kv_num(j, "enc_dropout_opt", o->enc_dropout);
    pg_json_kv_int(j, "include_last", o->include_last);
    pg_json_kv_int(j, "max_batches", o->c.max_batches);
    pg_json_kv_str(j, "init_from", o->c.init_from);
}

static const char *const key_names[] = {
    "split", "val_split", "state_features", "control_features", "phase_feature", "batch", "lr",
    "seed", "hidden_opt", "experts_opt", "gating_hidden_opt", "enc_width_opt", "dropout_opt",
    "enc_dropout_opt", "include_last", "max_batches", "init_from"};

static int opts_from_json(void *opts, const char *json, pg_err *e);
static int parse_train(int argc, char **argv, void *opts, const char **store);

static const pg_trainer_opts_ops opts_ops = {
    .defaults = train_defaults, .from_json = opts_from_json, .parse = parse_train,
    .key = key_json, .names = key_names, .n = sizeof key_names / sizeof key_names[0],
    .size = sizeof(train_opts), .shared = offsetof(train_opts, c)};

typedef pg_moe_store_info data_info; /* what generation needs to know about the data */

static int config_json(const train_opts *o, const pg_moe_config *mc, const data_info *di,
                       const char *train_key, const char *parent_hash, char **out, pg_err *e)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_moe_ckpt_config_json(mc, &j);
    key_json(o, &j);
    pg_json_kv_int(&j, "epochs", o->c.epochs);
    pg_json_kv_int(&j, "threads", o->c.threads);
    pg_json_kv_int(&j, "phase_channels", (mc->output - mc->state) / (2 * PG_MOE_FUTURES));
    pg_json_kv_str(&j, "rot6d_feature", di->rot6d);
    pg_json_kv_str(&j, "rot6d_convention", di->convention);
    pg_json_kv_num(&j, "fps", di->fps);
    pg_json_kv_str(&j, "train_key", train_key);
    pg_json_kv_str(&j, "parent_hash", parent_hash);
    pg_json_kv_str(&j, "state_labels", di->labels ? di->labels : "");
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
    const pg_config_str strs[] = {
        PG_CONFIG_STR("split", o->c.split), PG_CONFIG_STR("val_split", o->c.val_split),
        PG_CONFIG_STR("state_features", o->state), PG_CONFIG_STR("control_features", o->control),
        PG_CONFIG_STR("phase_feature", o->phase), PG_CONFIG_STR("init_from", o->c.init_from)};
    if (pg_train_opts_config_get_strs(json, strs, sizeof strs / sizeof strs[0], e) != 0)
        return -1;
    const pg_config_int ints[] = {
        PG_CONFIG_VAL("batch", &o->c.batch), PG_CONFIG_VAL("hidden_opt", &o->hidden),
        PG_CONFIG_VAL("experts_opt", &o->experts),
        PG_CONFIG_VAL("gating_hidden_opt", &o->gating_hidden),
        PG_CONFIG_VAL("enc_width_opt", &o->enc_width),
        PG_CONFIG_VAL("include_last", &o->include_last),
        PG_CONFIG_VAL("max_batches", &o->c.max_batches), PG_CONFIG_VAL("epochs", &o->c.epochs),
        PG_CONFIG_VAL("threads", &o->c.threads)};
    if (pg_train_opts_config_get_ints(json, ints, sizeof ints / sizeof ints[0], e) != 0)
        return -1;
    const pg_config_num nums[] = {
        PG_CONFIG_VAL("lr", &o->c.lr), PG_CONFIG_VAL("dropout_opt", &o->dropout),
        PG_CONFIG_VAL("enc_dropout_opt", &o->enc_dropout)};
    if (pg_train_opts_config_get_nums(json, nums, sizeof nums / sizeof nums[0], 1e9, e) != 0)
        return -1;
    return pg_train_opts_config_get_seed(json, &o->c.seed, e);
}

/* -------------------------------------------------------------- data */

typedef struct split_data {
    pg_moe_set set;
    uint64_t key;       /* hash of the clips' names and data */
    size_t skipped;     /* main-agent clips of the split without motion */
} split_data;

/* Main-agent clips of a split that have the first state feature, in name
 * order, loaded raw (not normalised). */
static int load_split(pg_store *s, const train_opts *o, const pg_moe_features *f,
                      const char *split, split_data *d, pg_err *e)
{
    memset(d, 0, sizeof *d);
    pg_moe_data_set_init(&d->set, o->include_last);
    return pg_moe_store_split_load(s, split, f, &d->set, &d->key, &d->skipped, e);
}

/* -------------------------------------------------------------- training */

typedef struct trainer {
    pg_moe m;
    nn_gemm gemm;          /* the products' threads (m.gemm points here) */
    nn_optim_adam opt;
    pg_moe_norm norm;
    pg_moe_train_state st;
    pg_moe_tensors tt;     /* what a checkpoint holds */
    float *state, *control, *phase, *target; /* one batch */
    size_t *perm;
    /* the run, for pg_trainer's callbacks */
    pg_store *s;
    const train_opts *o;
    split_data *trn, *val;
    int64_t parent_id;
    uint64_t parent_hash;
} trainer;

static void trainer_free(trainer *t)
{
    pg_moe_free(&t->m);
    nn_gemm_free(&t->gemm);
    nn_optim_adam_free(&t->opt);
    pg_moe_data_norm_free(&t->norm);
    free(t->state), free(t->control), free(t->phase), free(t->target), free(t->perm);
    memset(t, 0, sizeof *t);
}

static void arch_from_opts(const train_opts *o, int S, int Cc, int P, pg_moe_config *c)
{
    pg_moe_config_default(c, S);
    c->control = Cc;
    c->window = PG_MOE_WINDOW;
    c->enc_width = o->enc_width > 0 ? o->enc_width : S;
    c->xc = S;
    c->gating_in = PG_MOE_PHASE_SAMPLES * P;
    c->gating_hidden = o->gating_hidden;
    c->experts = o->experts;
    c->hidden = o->hidden;
    c->output = S + PG_MOE_FUTURES * 2 * P;
    c->dropout = (float)o->dropout;
    c->enc_dropout = (float)o->enc_dropout;
}

static int trainer_init(trainer *t, const pg_moe_config *c, int batch, size_t nsamples, int threads,
                        pg_err *e)
{
    memset(t, 0, sizeof *t);
    int P = (c->output - c->state) / (2 * PG_MOE_FUTURES);
    if (pg_moe_init(&t->m, c, batch, e) != 0 || nn_optim_adam_init(&t->opt, t->m.n_params, e) != 0 ||
        pg_moe_data_norm_init(&t->norm, c->state, P, e) != 0 || nn_gemm_init(&t->gemm, threads, e) != 0)
        return -1;
    t->m.gemm = &t->gemm;
    size_t B = (size_t)batch;
    t->state = malloc(B * (size_t)c->state * sizeof(float));
    t->control = malloc(B * (size_t)c->window * (size_t)c->control * sizeof(float));
    t->phase = malloc(B * (size_t)c->gating_in * sizeof(float));
    t->target = malloc(B * (size_t)c->output * sizeof(float));
    t->perm = malloc((nsamples ? nsamples : 1) * sizeof *t->perm);
    if (!t->state || !t->control || !t->phase || !t->target || !t->perm)
        return pg_err_fail(e, "out of memory for training buffers");
    pg_moe_ckpt_tensors_add_params(&t->tt, &t->m, "param/", t->m.params_mem);
    pg_moe_ckpt_tensors_add_params(&t->tt, &t->m, "adam_m/", t->opt.m);
    pg_moe_ckpt_tensors_add_params(&t->tt, &t->m, "adam_v/", t->opt.v);
    pg_moe_ckpt_tensors_add_stats(&t->tt, &t->m);
    pg_moe_ckpt_tensors_add_norm(&t->tt, &t->norm);
    t->st.best_val = NAN;
    return 0;
}

/* MSE over every sample of a set, inference mode, in order. */
static double validate(trainer *t, const pg_moe_set *d, int batch)
{
    size_t n = pg_moe_set_count(d);
    size_t *idx = malloc((size_t)batch * sizeof *idx);
    if (!idx)
        return NAN;
    double sum = 0;
    for (size_t i = 0; i < n; i += (size_t)batch) {
        size_t B = n - i < (size_t)batch ? n - i : (size_t)batch;
        for (size_t b = 0; b < B; b++)
            idx[b] = i + b;
        pg_moe_data_set_batch(d, idx, B, t->state, t->control, t->phase, t->target);
        sum += (double)pg_moe_forward(&t->m, t->state, t->control, t->phase, t->target, (int)B, 0,
                                      NULL) * (double)B;
    }
    free(idx);
    return sum / (double)n;
}

/* Loads a parent's parameters, statistics and normalisation into t. */
static int load_parent(pg_store *s, int64_t id, trainer *t, pg_err *e)
{
    return pg_moe_ckpt_load_weights(&t->m, &t->norm, s, id, e);
}

/* pg_trainer's callbacks over a trainer. */

static int cb_fresh(void *p, pg_err *e)
{
    trainer *t = p;
    nn_rng_seed(&t->st.rng, (uint64_t)t->o->c.seed);
    pg_moe_init_params(&t->m, &t->st.rng);
    if (t->parent_id > 0) {
        if (load_parent(t->s, t->parent_id, t, e) != 0)
            return -1;
        if (pg_moe_ckpt_params_hash(&t->m) != t->parent_hash)
            return pg_err_fail(e, "the parent model's weights changed since this run started; start "
                              "again with --replace");
    } else {
        pg_moe_data_norm_compute(&t->norm, t->trn->set.clips, t->trn->set.nclips);
    }
    return 0;
}

static int cb_restore(void *p, int64_t id, pg_err *e)
{
    trainer *t = p;
    unsigned char blob[PG_MOE_STATE_BYTES];
    if (pg_ckpt_load(t->s, id, t->tt.t, t->tt.n, blob, sizeof blob, e) != 0 ||
        pg_moe_ckpt_state_decode(&t->st, blob, e) != 0)
        return pg_err_prefix(e, "cannot resume model '%s'", t->o->c.name);
    t->opt.t = (long)t->st.adam_t;
    return 0;
}

static double cb_step(void *p, const size_t *idx, size_t B, int ep, int j)
{
    trainer *t = p;
    (void)ep, (void)j;
    pg_moe_data_set_batch(&t->trn->set, idx, B, t->state, t->control, t->phase, t->target);
    float loss = pg_moe_forward(&t->m, t->state, t->control, t->phase, t->target, (int)B, 1,
                                &t->st.rng);
    if (!isfinite(loss))
        return loss;
    pg_moe_zero_grad(&t->m);
    pg_moe_backward(&t->m);
    nn_optim_adam_step(&t->opt, t->m.params_mem, t->m.grads_mem, (float)t->o->c.lr);
    return loss;
}

static double cb_validate(void *p)
{
    trainer *t = p;
    return validate(t, &t->val->set, t->o->c.batch);
}

static int cb_save(void *p, int64_t id, const pg_trainer_epoch *ep, pg_err *e)
{
    trainer *t = p;
    t->st.adam_t = t->opt.t;
    unsigned char blob[PG_MOE_STATE_BYTES];
    pg_moe_ckpt_state_encode(&t->st, blob);
    char extra[256];
    snprintf(extra, sizeof extra,
             "{\"seconds\":%.3f,\"samples_per_s\":%.1f,\"batches\":%d,\"samples\":%zu}",
             ep->seconds, (double)ep->samples / ep->seconds, ep->batches, ep->samples);
    pg_train_log lg = {.epoch = ep->epoch, .train_loss = ep->train_loss,
                       .val_loss = ep->val_loss, .lr = t->o->c.lr, .extra_json = extra,
                       .provenance_json = ep->provenance_json};
    return pg_ckpt_save(t->s, id, ep->epoch, ep->last ? "done" : "training", t->tt.t, t->tt.n,
                        blob, sizeof blob, &lg, e);
}

static const pg_trainer_ops moe_ops = {.fresh = cb_fresh, .restore = cb_restore,
                                       .step = cb_step, .validate = cb_validate, .save = cb_save};

/* A run as cmd_train decided it. */
typedef struct run_args {
    pg_store *s;
    const train_opts *o;
    const pg_moe_config *mc;
    const data_info *di;
    const pg_trainer_start *st;
    const char *keyhex;
    split_data *trn, *val; /* val NULL without validation */
} run_args;

/* Runs (or continues) a training from the model's checkpoint (or epoch 0)
 * to o->c.epochs, a checkpoint after each epoch. trn and val are raw; they
 * are normalised here with the run's statistics. */
static int train_run(const run_args *a, pg_err *e)
{
    pg_store *s = a->s;
    const train_opts *o = a->o;
    const pg_moe_config *mc = a->mc;
    split_data *trn = a->trn, *val = a->val;
    trainer t;
    size_t n = pg_moe_set_count(&trn->set);
    pg_trainer run;
    pg_trainer_init(&run, prog, &o->c, n);
    size_t per_epoch = run.per_epoch;
    int batches = run.batches;
    if (trainer_init(&t, mc, o->c.batch, n, o->c.threads, e) != 0) {
        trainer_free(&t);
        return -1;
    }
    t.s = s, t.o = o, t.trn = trn, t.val = val;
    t.parent_id = a->st->parent_id, t.parent_hash = a->st->parent_hash;
    /* no early stopping (moe takes no --early-stopping: 0) */
    run.perm = t.perm, run.validate = val != NULL, run.rng = &t.st.rng;
    run.best_val = &t.st.best_val, run.best_epoch = &t.st.best_epoch;
    char phex[17], *cfg = NULL;
    pg_trainer_parent_hex(a->st, phex);
    int rc = -1, epoch0 = 0;
    int64_t id = 0;
    if (config_json(o, mc, a->di, a->keyhex, phex, &cfg, e) != 0 ||
        pg_trainer_open(&run, &moe_ops, &t, s, "moe", cfg, &a->st->info, a->st->resume,
                        a->st->parent_id, &id, &epoch0, e) != 0)
        goto done;
    for (size_t i = 0; i < trn->set.nclips; i++)
        pg_moe_data_norm_apply(&t.norm, &trn->set.clips[i]);
    for (size_t i = 0; val && i < val->set.nclips; i++)
        pg_moe_data_norm_apply(&t.norm, &val->set.clips[i]);
    fprintf(stderr, "%s: model %s: %zu training samples from %zu clips (%zu per epoch, %d batches "
                    "of %d), %zu validation samples; state %d, control %d x %d, phases %d; "
                    "%zu parameters, %d threads\n",
            prog, o->c.name, n, trn->set.nclips, per_epoch, batches, o->c.batch,
            val ? pg_moe_set_count(&val->set) : 0, mc->state, mc->window, mc->control,
            mc->gating_in / PG_MOE_PHASE_SAMPLES, t.m.n_params, o->c.threads);
    rc = pg_trainer_epochs(&run, &moe_ops, &t, id, epoch0, e);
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
    if (pg_trainer_check_modes(o.c.resume, o.c.update, o.c.replace, o.c.print_key, o.c.init_from, o.c.name,
                               &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 2;
    }
    pg_moe_features feats;
    memset(&feats, 0, sizeof feats);
    if (pg_moe_data_parse_list(feats.state, &feats.nstate, o.state, "--state", &e) != 0 ||
        pg_moe_data_parse_list(feats.control, &feats.ncontrol, o.control, "--control", &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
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
    split_data trn, val;
    memset(&trn, 0, sizeof trn);
    memset(&val, 0, sizeof val);
    data_info di;
    memset(&di, 0, sizeof di);
    char keyhex[17];

    pg_trainer_start st;
    int r = pg_trainer_begin(&st, &opts_ops, prog, &s, o.c.name, "moe", o.c.resume, argc, argv, &o,
                             &e);
    if (r < 0)
        goto fail;
    if (r == 2) {
        rc = 2;
        goto out;
    }
    int resume = st.resume;
    if (resume) {
        /* the stored feature lists */
        memset(&feats, 0, sizeof feats);
        if (pg_moe_data_parse_list(feats.state, &feats.nstate, o.state, "--state", &e) != 0 ||
            pg_moe_data_parse_list(feats.control, &feats.ncontrol, o.control, "--control", &e) != 0)
            goto fail;
    }
    snprintf(feats.phase, sizeof feats.phase, "%s", o.phase);

    /* the data */
    int validate_on = strcmp(o.c.val_split, "none") != 0;
    if (load_split(&s, &o, &feats, o.c.split, &trn, &e) != 0)
        goto fail;
    if (pg_moe_set_count(&trn.set) == 0) {
        pg_err_fail(&e, "%s: no main-agent clip of split %s has feature '%s' (run the motion stage "
                    "first)", store, o.c.split, feats.state[0]);
        goto fail;
    }
    if (trn.skipped)
        fprintf(stderr, "%s: %zu main-agent clip%s of split %s without '%s' left out\n", prog,
                trn.skipped, trn.skipped > 1 ? "s" : "", o.c.split, feats.state[0]);
    if (validate_on) {
        if (load_split(&s, &o, &feats, o.c.val_split, &val, &e) != 0)
            goto fail;
        if (pg_moe_set_count(&val.set) == 0) {
            pg_err_fail(&e, "%s: no main-agent clip of validation split %s has feature '%s' (run the "
                        "motion stage first, or pass --val-split none)", store, o.c.val_split,
                    feats.state[0]);
            goto fail;
        }
        if (val.set.S != trn.set.S || val.set.Cc != trn.set.Cc || val.set.P != trn.set.P) {
            pg_err_fail(&e, "split %s has %d state, %d control and %d phase columns; split %s has "
                        "%d, %d and %d", o.c.val_split, val.set.S, val.set.Cc, val.set.P, o.c.split,
                    trn.set.S, trn.set.Cc, trn.set.P);
            goto fail;
        }
    }
    pg_moe_config mc;
    arch_from_opts(&o, trn.set.S, trn.set.Cc, trn.set.P, &mc);
    if (pg_moe_store_info_get(&di, &s, &feats, trn.set.clips[0].id, &e) != 0)
        goto fail;
    if (resume) {
        pg_moe_config sc;
        if (pg_moe_ckpt_config_parse(&sc, st.info.config_json, &e) != 0) {
            pg_err_prefix(&e, "model '%s'", o.c.name);
            goto fail;
        }
        if (sc.state != mc.state || sc.control != mc.control || sc.output != mc.output) {
            pg_err_fail(&e, "model '%s': the data now has %d state, %d control and %d output "
                        "columns, the run started with %d, %d and %d", o.c.name, mc.state,
                    mc.control, mc.output, sc.state, sc.control, sc.output);
            goto fail;
        }
    }

    /* the parent of a new run */
    if (!resume && o.c.init_from[0]) {
        if (pg_trainer_find_parent(&s, o.c.init_from, "moe", &parent, &e) != 0)
            goto fail;
        trainer tmp;
        if (trainer_init(&tmp, &mc, 1, 1, 1, &e) != 0 || load_parent(&s, parent.id, &tmp, &e) != 0) {
            trainer_free(&tmp);
            pg_err_prefix(&e, "--init-from %s: its architecture must match this run's", o.c.init_from);
            goto fail;
        }
        st.parent_hash = pg_moe_ckpt_params_hash(&tmp.m);
        st.parent_id = parent.id;
        trainer_free(&tmp);
    }
    if (pg_trainer_key(key_json, &o, 0x6d6f656b6579ull, trn.key, validate_on ? val.key : 0,
                       st.parent_hash, keyhex, &e) != 0)
        goto fail;
    if (o.c.print_key) {
        printf("%s\n", keyhex);
        rc = 0;
        goto out;
    }

    /* an existing model: resume, skip, replace or refuse */
    char data[512];
    snprintf(data, sizeof data, "the main-agent clips of %s/%s or their features", o.c.split,
             validate_on ? o.c.val_split : "-");
    r = pg_trainer_decide(&st, &opts_ops, prog, &s, o.c.name, keyhex, o.c.update, o.c.replace,
                          o.c.epochs, 0, data, &e);
    if (r < 0)
        goto fail;
    run_args ra = {.s = &s, .o = &o, .mc = &mc, .di = &di, .st = &st, .keyhex = keyhex,
                   .trn = &trn, .val = validate_on ? &val : NULL};
    if (r == 1 || train_run(&ra, &e) == 0) {
        rc = 0;
        goto out;
    }
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
    rc = 1;
out:
    pg_moe_store_info_free(&di);
    pg_moe_data_set_free(&trn.set);
    pg_moe_data_set_free(&val.set);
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
    fprintf(stderr, "%s: unknown command '%s' (expected train)\n", prog, cmd);
    return 2;
}
