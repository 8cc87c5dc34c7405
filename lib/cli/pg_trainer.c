/* pg_trainer: see pg_trainer.h. */
#include "cli/pg_trainer.h"
#include "util/pg_hash.h"
#include "cli/pg_progress.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

int pg_trainer_resume_diff(pg_trainer_key_fn fn, const void *stored, const void *merged,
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

int pg_trainer_find_run(pg_store *s, const char *name, const char *kind, int resume,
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

int pg_trainer_resume_opts(const pg_trainer_opts_ops *ops, const char *prog,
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
    int k = pg_trainer_resume_diff(ops->key, stored, merged, ops->names, ops->n, ops->pretty, va,
                                   vb);
    if (k < 0)
        return 0;
    fprintf(stderr, "%s: --resume keeps the run's configuration: its %s is '%s', the command "
                    "line asks for '%s' (start a new run with --replace or another --name)\n",
            prog, ops->names[k], va, vb);
    return 2;
}

int pg_trainer_nothing_to_do(const char *prog, const pg_model_info *info, int resume, int epochs)
{
    if (!resume || info->epoch < epochs)
        return 0;
    fprintf(stderr, "%s: model %s has completed %d epochs; nothing to do (pass --epochs N > %d "
                    "to train further)\n", prog, info->name, info->epoch, info->epoch);
    return 1;
}

int pg_trainer_existing(pg_store *s, const char *prog, const pg_model_info *info, int update,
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
        return ops->fresh(m, err);
    }
    *id = info->id;
    if (ops->restore(m, *id, err) != 0)
        return pg_err_prefix(err, "cannot resume model '%s'", t->name);
    *epoch0 = info->epoch;
    if (pg_model_set_config(s, *id, cfg, err) != 0)
        return -1;
    fprintf(stderr, "%s: model %s: resuming after epoch %d\n", t->prog, t->name, *epoch0);
    return 0;
}

/* Validation after an epoch: the loss, and whether it is the lowest yet
 * (bookkeeping for --weights best and early stopping). */
static int validate_epoch(const pg_trainer *t, const pg_trainer_ops *ops, void *m, int ep,
                          double *val_loss, int *improved, pg_err *err)
{
    *val_loss = ops->validate(m);
    if (!isfinite(*val_loss))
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

int pg_trainer_epochs(const pg_trainer *t, const pg_trainer_ops *ops, void *m, int64_t id,
                      int epoch0, pg_err *err)
{
    size_t batch = (size_t)t->batch;
    for (int ep = epoch0; ep < t->epochs; ep++) {
        for (size_t i = 0; i < t->n; i++)
            t->perm[i] = i;
        nn_rng_shuffle_size(t->rng, t->perm, t->n);
        double t0 = pg_progress_now(), last_log = t0, sum = 0;
        size_t seen = 0;
        for (int j = 0; j < t->batches; j++) {
            size_t off = (size_t)j * batch;
            size_t B = t->per_epoch - off < batch ? t->per_epoch - off : batch;
            float loss = ops->step(m, t->perm + off, B, ep, j);
            if (!isfinite(loss))
                return pg_err_fail(err, "epoch %d, batch %d: the loss is not finite (training "
                                    "diverged; try a lower --lr)", ep + 1, j + 1);
            sum += (double)loss * (double)B;
            seen += B;
            double now = pg_progress_now();
            if (t->log_every > 0 && now - last_log >= t->log_every && j + 1 < t->batches) {
                fprintf(stderr, "%s: epoch %d/%d batch %d/%d loss %.6g %.0f samples/s\n", t->prog,
                        ep + 1, t->epochs, j + 1, t->batches, sum / (double)seen,
                        (double)seen / (now - t0));
                last_log = now;
            }
        }
        double secs = pg_progress_now() - t0, train_loss = sum / (double)seen, val_loss = NAN;
        int improved = 0;
        if (t->validate && validate_epoch(t, ops, m, ep, &val_loss, &improved, err) != 0)
            return -1;
        int stop = t->early_stopping > 0 && t->bad_epochs && *t->bad_epochs >= t->early_stopping;
        pg_trainer_epoch e = {.epoch = ep + 1, .last = stop || ep + 1 == t->epochs,
                              .stopped = stop, .train_loss = train_loss, .val_loss = val_loss,
                              .seconds = secs, .samples = seen, .batches = t->batches};
        if (ops->save(m, id, &e, err) != 0)
            return -1;
        char note[128] = "";
        if (ops->note)
            ops->note(m, note, sizeof note);
        if (t->validate)
            fprintf(stderr, "%s: epoch %d/%d: train loss %.6g, val loss %.6g%s%s (%.1f s, %.0f "
                            "samples/s)\n", t->prog, ep + 1, t->epochs, train_loss, val_loss,
                    improved ? " (best)" : "", note, secs, (double)seen / secs);
        else
            fprintf(stderr, "%s: epoch %d/%d: train loss %.6g%s (%.1f s, %.0f samples/s)\n",
                    t->prog, ep + 1, t->epochs, train_loss, note, secs, (double)seen / secs);
        if (stop) {
            fprintf(stderr, "%s: early stopping: no lower validation loss for %d epochs (best "
                            "%.6g after epoch %d)\n", t->prog, t->early_stopping, *t->best_val,
                    *t->best_epoch);
            break;
        }
    }
    fprintf(stderr, "%s: model %s: done\n", t->prog, t->name);
    return 0;
}
