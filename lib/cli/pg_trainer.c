/* pg_trainer: see pg_trainer.h. */
#include "cli/pg_trainer.h"
#include "util/pg_hash.h"
#include "cli/pg_progress.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PG_TRAINER_VALUE_MAX 600

int pg_trainer_check_modes(int resume, int update, int replace, int print_key,
                           const char *init_from, const char *name, pg_err *err)
{
    if (resume + update + replace > 1)
        return pg_err_fail(err, "--resume, --update and --replace exclude each other");
    if (print_key && resume)
        return pg_err_fail(err, "--print-key prints the key of a new run; it cannot be combined with "
                            "--resume");
    if (resume && init_from[0])
        return pg_err_fail(err, "--init-from starts a new run; a resumed run keeps its own start");
    if (init_from[0] && !strcmp(init_from, name))
        return pg_err_fail(err, "--init-from names the model being trained ('%s'); use another --name",
                       name);
    return 0;
}

int pg_trainer_key_object(pg_trainer_key_fn fn, const void *opts, pg_json *j, pg_err *err)
{
    pg_json_init(j);
    pg_json_begin_object(j);
    fn(opts, j);
    pg_json_end_object(j);
    if (pg_json_finish(j, err) != 0) {
        pg_json_free(j);
        return -1;
    }
    return 0;
}

int pg_trainer_key(pg_trainer_key_fn fn, const void *opts, uint64_t seed, uint64_t trn_key,
                   uint64_t val_key, uint64_t parent_hash, char out[17], pg_err *err)
{
    pg_json j;
    if (pg_trainer_key_object(fn, opts, &j, err) != 0)
        return -1;
    uint64_t k = pg_hash64(j.buf, j.len, seed);
    pg_json_free(&j);
    uint64_t parts[3] = {trn_key, val_key, parent_hash};
    pg_hash_hex(pg_hash64(parts, sizeof parts, k), out);
    return 0;
}

/* A JSON number (written %.17g) shown as %g in messages. */
static void pretty_num(char *v, size_t cap)
{
    char *end;
    double x = strtod(v, &end);
    if (end != v && !*end)
        snprintf(v, cap, "%g", x);
}

/* The value of key in fn's object for opts ("?" when absent). */
static void key_value(pg_trainer_key_fn fn, const void *opts, const char *key, char *v,
                      size_t cap)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    fn(opts, &j);
    pg_json_end_object(&j);
    snprintf(v, cap, "?");
    if (j.buf)
        pg_json_get(j.buf, key, v, cap);
    pg_json_free(&j);
}

/* --resume keeps the run's key options: the first of names[n] whose value
 * differs between stored and merged (the stored options with the command
 * line applied) is returned with both values (numbers shown %g when
 * pretty); -1 when none differs. */
static int resume_diff(pg_trainer_key_fn fn, const void *stored, const void *merged,
                       const char *const *names, size_t n, int pretty,
                       char va[PG_TRAINER_VALUE_MAX], char vb[PG_TRAINER_VALUE_MAX])
{
    for (size_t k = 0; k < n; k++) {
        key_value(fn, stored, names[k], va, PG_TRAINER_VALUE_MAX);
        key_value(fn, merged, names[k], vb, PG_TRAINER_VALUE_MAX);
        if (strcmp(va, vb)) {
            if (pretty) {
                pretty_num(va, PG_TRAINER_VALUE_MAX);
                pretty_num(vb, PG_TRAINER_VALUE_MAX);
            }
            return (int)k;
        }
    }
    return -1;
}

/* The model named like the run: *have 1 when it exists (a model of
 * another kind is an error), 0 when not, which --resume refuses. */
static int find_run(pg_store *s, const char *name, const char *kind, int resume,
                    pg_model_info *info, int *have, pg_err *err)
{
    int found = pg_model_find(s, name, info, err);
    if (found < 0)
        return -1;
    *have = found == 0;
    if (*have && strcmp(info->kind, kind) != 0)
        return pg_err_fail(err, "model '%s' is a %s model, not a %s", name, info->kind, kind);
    if (resume && !*have)
        return pg_err_fail(err, "%s: no model named '%s' to resume (train it without --resume first)",
                       s->path, name);
    return 0;
}

/* --resume keeps the run's options: its stored ones (into stored, size
 * bytes) with the command line applied over them (into merged, for the
 * caller to use). Returns 0; 2 when a key option differs (the message on
 * stderr); -1 when the stored configuration cannot be read. */
static int resume_opts(const pg_trainer_opts_ops *ops, const char *prog,
                       const pg_model_info *info, int argc, char **argv, void *stored,
                       void *merged, size_t size, pg_err *err)
{
    ops->defaults(stored);
    if (ops->from_json(stored, info->config_json, err) != 0)
        return pg_err_prefix(err, "model '%s'", info->name);
    memcpy(merged, stored, size);
    const char *ignored = NULL;
    ops->parse(argc, argv, merged, &ignored);
    char va[PG_TRAINER_VALUE_MAX], vb[PG_TRAINER_VALUE_MAX];
    int k = resume_diff(ops->key, stored, merged, ops->names, ops->n, ops->pretty, va,
                                   vb);
    if (k < 0)
        return 0;
    fprintf(stderr, "%s: --resume keeps the run's configuration: its %s is '%s', the command "
                    "line asks for '%s' (start a new run with --replace or another --name)\n",
            prog, ops->names[k], va, vb);
    return 2;
}

/* A resumed run that has its epochs already: 1 with the "nothing to do"
 * line written, else 0. */
static int nothing_to_do(const char *prog, const pg_model_info *info, int resume, int epochs)
{
    if (!resume || info->epoch < epochs)
        return 0;
    fprintf(stderr, "%s: model %s has completed %d epochs; nothing to do (pass --epochs N > %d "
                    "to train further)\n", prog, info->name, info->epoch, info->epoch);
    return 1;
}

/* What to do with an existing model named like the run (not --resume):
 * with --update and the same key (same), skip it when complete (its epoch
 * is the epochs asked, or it stopped early before them) or resume it;
 * otherwise, with --update or --replace, delete it. Returns 1 to skip (the
 * "up to date" line written), 0 to go on (*resume set), -1 on error. */
static int existing(pg_store *s, const char *prog, const pg_model_info *info, int update,
                    int replace, int same, int epochs, int stopped_early, int *resume,
                    pg_err *err)
{
    *resume = 0;
    if (update && same) {
        if (info->epoch == epochs || (stopped_early && info->epoch < epochs)) {
            fprintf(stderr, "%s: model %s: up to date (%d epochs), skipped\n", prog, info->name,
                    info->epoch);
            return 1;
        }
        if (info->epoch < epochs) {
            *resume = 1;
            return 0;
        }
    }
    if (!update && !replace)
        return pg_err_fail(err, "%s: a model named '%s' exists already (use --resume, --update, "
                            "--replace, or another --name)", s->path, info->name);
    if (pg_model_delete(s, info, err) != 0)
        return -1;
    fprintf(stderr, "%s: model %s: replaced (%s)\n", prog, info->name,
            replace ? "--replace" : "its options or data changed");
    return 0;
}

/* The shared options inside a trainer's options o. */
static pg_train_opts *shared_of(const pg_trainer_opts_ops *ops, void *o)
{
    return (pg_train_opts *)((char *)o + ops->shared);
}

/* The epochs a stored configuration asked for. */
static int stored_epochs_of(const pg_trainer_opts_ops *ops, const pg_model_info *info,
                            int *epochs, pg_err *err)
{
    void *o = malloc(ops->size);
    if (!o)
        return pg_err_fail(err, "out of memory");
    ops->defaults(o);
    int rc = ops->from_json(o, info->config_json, err);
    *epochs = shared_of(ops, o)->epochs;
    free(o);
    return rc;
}

int pg_trainer_begin(pg_trainer_start *st, const pg_trainer_opts_ops *ops, const char *prog,
                     pg_store *s, const char *name, const char *kind, int resume, int argc,
                     char **argv, void *opts, pg_err *err)
{
    memset(st, 0, sizeof *st);
    st->resume = resume;
    if (find_run(s, name, kind, resume, &st->info, &st->have, err) != 0)
        return -1;
    if (!resume)
        return 0;
    /* the stored configuration, with the command line applied over it:
     * only options outside the key (epochs, threads, ...) may change */
    void *stored = malloc(ops->size), *merged = malloc(ops->size);
    int r = stored && merged ? resume_opts(ops, prog, &st->info, argc, argv, stored,
                                                      merged, ops->size, err)
                             : pg_err_fail(err, "out of memory");
    if (r == 0) {
        memcpy(opts, merged, ops->size);
        shared_of(ops, opts)->resume = 1;
    }
    free(stored);
    free(merged);
    if (r != 0)
        return r;
    char ph[32] = "";
    pg_json_get(st->info.config_json, "parent_hash", ph, sizeof ph);
    st->parent_hash = ph[0] ? strtoull(ph, NULL, 16) : 0;
    st->parent_id = st->info.parent_id;
    return 0;
}

void pg_trainer_start_free(pg_trainer_start *st)
{
    pg_model_info_free(&st->info);
    memset(st, 0, sizeof *st);
}

int pg_trainer_decide(pg_trainer_start *st, const pg_trainer_opts_ops *ops, const char *prog,
                      pg_store *s, const char *name, const char *key, int update, int replace,
                      int epochs, int early_stops, const char *data, pg_err *err)
{
    char stored_key[64] = "";
    if (st->have)
        pg_json_get(st->info.config_json, "train_key", stored_key, sizeof stored_key);
    int same = strcmp(stored_key, key) == 0;
    if (st->resume) {
        if (!same)
            return pg_err_fail(err, "model '%s': its training data changed since the run started "
                               "(%s); start again with --replace or --update", name, data);
    } else if (st->have) {
        int stopped = 0;
        if (early_stops && update && same) {
            /* done before the epochs it asked for: early stopping ended it */
            int stored_epochs = 0;
            if (stored_epochs_of(ops, &st->info, &stored_epochs, err) != 0)
                return -1;
            stopped = !strcmp(st->info.status, "done") && st->info.epoch < stored_epochs;
        }
        int r = existing(s, prog, &st->info, update, replace, same, epochs, stopped,
                                    &st->resume, err);
        if (r != 0)
            return r;
    }
    return nothing_to_do(prog, &st->info, st->resume, epochs);
}

void pg_trainer_parent_hex(const pg_trainer_start *st, char out[17])
{
    out[0] = '\0';
    if (st->parent_id > 0)
        pg_hash_hex(st->parent_hash, out);
}

int pg_trainer_find_parent(pg_store *s, const char *name, const char *kind, pg_model_info *info,
                           pg_err *err)
{
    if (pg_model_find(s, name, info, err) != 0)
        return pg_err_prefix(err, "--init-from");
    if (strcmp(info->kind, kind) != 0)
        return pg_err_fail(err, "--init-from: model '%s' is a %s model, not a %s", name, info->kind,
                       kind);
    if (info->epoch == 0)
        return pg_err_fail(err, "--init-from: model '%s' has no checkpoint yet", name);
    return 0;
}

void pg_trainer_init(pg_trainer *t, const char *prog, const pg_train_opts *c, size_t n)
{
    size_t per_epoch = n, batch = (size_t)c->batch;
    if (c->max_batches > 0 && (size_t)c->max_batches * batch < n)
        per_epoch = (size_t)c->max_batches * batch;
    *t = (pg_trainer){.prog = prog, .name = c->name, .epochs = c->epochs, .batch = c->batch,
                      .batches = (int)((per_epoch + batch - 1) / batch),
                      .early_stopping = c->early_stopping, .log_every = c->log_every, .n = n,
                      .per_epoch = per_epoch};
    pg_provenance_json(t->provenance, sizeof t->provenance, c->threads);
}

int pg_trainer_open(const pg_trainer *t, const pg_trainer_ops *ops, void *m, pg_store *s,
                    const char *kind, const char *cfg, const pg_model_info *info, int resume,
                    int64_t parent_id, int64_t *id, int *epoch0, pg_err *err)
{
    *epoch0 = 0;
    if (!resume || info->epoch == 0) {
        if (resume) {
            *id = info->id;
            if (pg_model_set_config(s, *id, cfg, err) != 0)
                return -1;
        } else if (pg_model_create(s, t->name, kind, cfg, parent_id, id, err) != 0) {
            return -1;
        }
        if (pg_model_set_provenance(s, *id, t->provenance, err) != 0)
            return -1;
        return ops->fresh(m, err);
    }
    *id = info->id;
    if (ops->restore(m, *id, err) != 0)
        return -1;
    *epoch0 = info->epoch;
    fprintf(stderr, "%s: model %s: resuming after epoch %d\n", t->prog, t->name, *epoch0);
    return pg_model_set_config(s, *id, cfg, err);
}

/* Validation after an epoch: the loss, and whether it is the lowest yet
 * (bookkeeping for --weights best and early stopping). */
static int validate_epoch(const pg_trainer *t, const pg_trainer_ops *ops, void *m, int ep,
                          double *val_loss, int *improved, pg_err *err)
{
    *val_loss = ops->validate(m);
    if (!isfinite(*val_loss) && !t->lenient_val)
        return pg_err_fail(err, "epoch %d: the validation loss is not finite", ep + 1);
    if (isnan(*t->best_val) || *val_loss < *t->best_val) {
        *t->best_val = *val_loss;
        *t->best_epoch = ep + 1;
        if (t->bad_epochs)
            *t->bad_epochs = 0;
        *improved = 1;
        if (ops->improved)
            ops->improved(m);
    } else if (t->bad_epochs) {
        (*t->bad_epochs)++;
    }
    return 0;
}

/* pg_trainer's own lines after an epoch. */
static void report_epoch(const pg_trainer *t, const pg_trainer_ops *ops, void *m,
                         const pg_trainer_epoch *e, int improved)
{
    char note[128] = "";
    if (ops->note)
        ops->note(m, note, sizeof note);
    double sps = (double)e->samples / e->seconds;
    if (t->validate)
        fprintf(stderr, "%s: epoch %d/%d: train loss %.6g, val loss %.6g%s%s (%.1f s, %.0f "
                        "samples/s)\n", t->prog, e->epoch, t->epochs, e->train_loss, e->val_loss,
                improved ? " (best)" : "", note, e->seconds, sps);
    else
        fprintf(stderr, "%s: epoch %d/%d: train loss %.6g%s (%.1f s, %.0f samples/s)\n",
                t->prog, e->epoch, t->epochs, e->train_loss, note, e->seconds, sps);
    if (e->stopped)
        fprintf(stderr, "%s: early stopping: no lower validation loss for %d epochs (best "
                        "%.6g after epoch %d)\n", t->prog, t->early_stopping, *t->best_val,
                *t->best_epoch);
}

/* The batches of epoch ep: their summed loss and samples. */
static int train_epoch(const pg_trainer *t, const pg_trainer_ops *ops, void *m, int ep,
                       double *sum, size_t *seen, double *secs, pg_err *err)
{
    size_t batch = (size_t)t->batch;
    for (size_t i = 0; i < t->n; i++)
        t->perm[i] = i;
    nn_rng_shuffle_size(t->rng, t->perm, t->n);
    double t0 = pg_progress_now(), last_log = t0;
    pg_progress pr;
    if (t->progress)
        pg_progress_init(&pr, t->prog, (size_t)t->batches);
    *sum = 0;
    *seen = 0;
    for (int j = 0; j < t->batches; j++) {
        size_t off = (size_t)j * batch;
        size_t B = t->per_epoch - off < batch ? t->per_epoch - off : batch;
        double loss = ops->step(m, t->perm + off, B, ep, j);
        if (!isfinite(loss)) {
            if (ops->diverged)
                return ops->diverged(m, ep, j, loss, err);
            return pg_err_fail(err, "epoch %d, batch %d: the loss is not finite (training "
                                "diverged; try a lower --lr)", ep + 1, j + 1);
        }
        *sum += loss * (double)B;
        *seen += B;
        if (t->progress)
            pg_progress_update(&pr, (size_t)j + 1, "batches");
        double now = pg_progress_now();
        if (t->log_every > 0 && now - last_log >= t->log_every && j + 1 < t->batches) {
            double mean = *sum / (double)*seen, sps = (double)*seen / (now - t0);
            if (ops->batch_line)
                ops->batch_line(m, ep, j + 1, t->batches, mean, sps);
            else
                fprintf(stderr, "%s: epoch %d/%d batch %d/%d loss %.6g %.0f samples/s\n",
                        t->prog, ep + 1, t->epochs, j + 1, t->batches, mean, sps);
            last_log = now;
        }
    }
    if (t->progress)
        pg_progress_done(&pr);
    *secs = pg_progress_now() - t0;
    return 0;
}

int pg_trainer_epochs(const pg_trainer *t, const pg_trainer_ops *ops, void *m, int64_t id,
                      int epoch0, pg_err *err)
{
    for (int ep = epoch0; ep < t->epochs; ep++) {
        double sum = 0, secs = 0;
        size_t seen = 0;
        if (train_epoch(t, ops, m, ep, &sum, &seen, &secs, err) != 0)
            return -1;
        double val_loss = NAN;
        int improved = 0;
        if (t->validate && validate_epoch(t, ops, m, ep, &val_loss, &improved, err) != 0)
            return -1;
        int stop = t->early_stopping > 0 && t->bad_epochs && *t->bad_epochs >= t->early_stopping;
        pg_trainer_epoch e = {.epoch = ep + 1, .last = stop || ep + 1 == t->epochs,
                              .stopped = stop, .train_loss = sum / (double)seen,
                              .val_loss = val_loss, .seconds = secs, .samples = seen,
                              .batches = t->batches, .provenance_json = t->provenance};
        if (ops->epoch_end && ops->epoch_end(m, &e, err) != 0)
            return -1;
        if (ops->save(m, id, &e, err) != 0)
            return -1;
        if (ops->report)
            ops->report(m, &e);
        else
            report_epoch(t, ops, m, &e, improved);
        if (stop)
            break;
    }
    if (!ops->report)
        fprintf(stderr, "%s: model %s: done\n", t->prog, t->name);
    return 0;
}
