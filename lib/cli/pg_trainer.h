/* pg_trainer: the run lifecycle the training executables share (pg-pae,
 * pg-moe; pg-vqvae uses the key and mode helpers).
 *
 *   - the --resume/--update/--replace/--init-from checks and decisions,
 *   - the training key (the options that shape the weights, the data and
 *     the parent's weights) and the check that --resume keeps it,
 *   - opening the model row (a new run, or a resumed one),
 *   - the epoch loop: shuffle, batches, validation, best epoch, early
 *     stopping, a checkpoint after every epoch, progress lines.
 *
 * Each trainer keeps its model, optimiser and data; it hands the loop a
 * small table of functions (pg_trainer_ops) over its own context. Like
 * pg_progress, this writes the executables' progress lines to stderr
 * ("prog: model NAME: ..."); errors go through pg_err. */
#ifndef PG_TRAINER_H
#define PG_TRAINER_H

#include <stddef.h>
#include <stdint.h>
#include "nn/nn_rng.h"
#include "store/pg_ckpt.h"
#include "util/pg_json.h"

/* --resume, --update and --replace exclude each other, as do --print-key
 * (pass 0 where there is none) and --resume; --init-from starts a new run,
 * from another model. 0, or -1 with the usage error in err. */
int pg_trainer_check_modes(int resume, int update, int replace, int print_key,
                           const char *init_from, const char *name, pg_err *err);

/* Writes a trainer's key options as keys of the open object j. */
typedef void (*pg_trainer_key_fn)(const void *opts, pg_json *j);

/* The key options as one finished JSON object (j initialised here; the
 * caller frees it). */
int pg_trainer_key_object(pg_trainer_key_fn fn, const void *opts, pg_json *j, pg_err *err);

/* The training key as 16 hex digits: the key options (hashed with seed, a
 * constant per kind), the two splits' data keys and the parent's hash. */
int pg_trainer_key(pg_trainer_key_fn fn, const void *opts, uint64_t seed, uint64_t trn_key,
                   uint64_t val_key, uint64_t parent_hash, char out[17], pg_err *err);

#define PG_TRAINER_VALUE_MAX 600

/* --resume keeps the run's key options: the first of names[n] whose value
 * differs between stored and merged (the stored options with the command
 * line applied) is returned with both values (numbers shown %g when
 * pretty); -1 when none differs. */
int pg_trainer_resume_diff(pg_trainer_key_fn fn, const void *stored, const void *merged,
                           const char *const *names, size_t n, int pretty,
                           char va[PG_TRAINER_VALUE_MAX], char vb[PG_TRAINER_VALUE_MAX]);

/* The model named like the run: *have 1 when it exists (a model of
 * another kind is an error), 0 when not, which --resume refuses. */
int pg_trainer_find_run(pg_store *s, const char *name, const char *kind, int resume,
                        pg_model_info *info, int *have, pg_err *err);

/* A trainer's options, handled without knowing their struct (--resume). */
typedef struct pg_trainer_opts_ops {
    void (*defaults)(void *o);
    int (*from_json)(void *o, const char *json, pg_err *err);
    /* the command line over o (0, -1 or 2 as pg_train_opts_parse) */
    int (*parse)(int argc, char **argv, void *o, const char **store);
    pg_trainer_key_fn key;
    const char *const *names; /* the key options */
    size_t n;
    int pretty;               /* numbers shown %g in the message */
} pg_trainer_opts_ops;

/* --resume keeps the run's options: its stored ones (into stored, size
 * bytes) with the command line applied over them (into merged, for the
 * caller to use). Returns 0; 2 when a key option differs (the message on
 * stderr); -1 when the stored configuration cannot be read. */
int pg_trainer_resume_opts(const pg_trainer_opts_ops *ops, const char *prog,
                           const pg_model_info *info, int argc, char **argv, void *stored,
                           void *merged, size_t size, pg_err *err);

/* What to do with an existing model named like the run (not --resume):
 * with --update and the same key (same), skip it when complete (its epoch
 * is the epochs asked, or it stopped early before them) or resume it;
 * otherwise, with --update or --replace, delete it. Returns 1 to skip (the
 * "up to date" line written), 0 to go on (*resume set), -1 on error. */
int pg_trainer_existing(pg_store *s, const char *prog, const pg_model_info *info, int update,
                        int replace, int same, int epochs, int stopped_early, int *resume,
                        pg_err *err);

/* A resumed run that has its epochs already: 1 with the "nothing to do"
 * line written, else 0. */
int pg_trainer_nothing_to_do(const char *prog, const pg_model_info *info, int resume, int epochs);

/* A parent for --init-from: of this kind, with a checkpoint. */
int pg_trainer_find_parent(pg_store *s, const char *name, const char *kind, pg_model_info *info,
                           pg_err *err);

/* One epoch's figures, for the checkpoint's log row. */
typedef struct pg_trainer_epoch {
    int epoch;            /* 1-based */
    int last;             /* the run ends after it (status "done") */
    int stopped;          /* early stopping ended the run */
    double train_loss, val_loss; /* val NaN without validation */
    double seconds;
    size_t samples;
    int batches;
} pg_trainer_epoch;

/* A trainer's part of the loop, over its context m. */
typedef struct pg_trainer_ops {
    /* New weights for a new run (seed, initialisation, the parent's). */
    int (*fresh)(void *m, pg_err *err);
    /* The model's checkpoint back into the trainer (tensors, state). */
    int (*restore)(void *m, int64_t id, pg_err *err);
    /* One batch, samples idx[0..B) of epoch epoch (0-based), batch j:
     * forward, then (when the loss is finite) backward and the optimiser
     * step. Returns the batch's mean loss. */
    float (*step)(void *m, const size_t *idx, size_t B, int epoch, int j);
    /* Mean loss over the validation set. */
    double (*validate)(void *m);
    /* A new lowest validation loss (NULL: nothing to keep). */
    void (*improved)(void *m);
    /* Writes the epoch's checkpoint (status, tensors, state, log row). */
    int (*save)(void *m, int64_t id, const pg_trainer_epoch *ep, pg_err *err);
    /* Text after the losses of the epoch line, e.g. ", lr 0.0001" (NULL:
     * none). */
    void (*note)(void *m, char *buf, size_t cap);
} pg_trainer_ops;

/* A run's settings and the trainer state the loop moves on (pointers into
 * the trainer's own state; bad_epochs NULL without early stopping). */
typedef struct pg_trainer {
    const char *prog, *name;
    const char *kill_env;  /* unused (the crash tests kill from outside); kept
                            * while positional initialisers still fill it */
    int epochs, batch, batches, early_stopping;
    double log_every;
    size_t n;              /* training samples (shuffled each epoch) */
    size_t per_epoch;      /* of which the first per_epoch are used */
    size_t *perm;          /* [n], the trainer's */
    int validate;          /* ops->validate is run */
    nn_rng *rng;
    double *best_val;
    int32_t *best_epoch, *bad_epochs;
} pg_trainer;

/* Opens the run's model row and its weights: a new run creates the row
 * (kind, cfg, parent) and calls ops->fresh, as does a resumed run that had
 * no checkpoint yet (its row gets cfg); a resumed run calls ops->restore
 * and records cfg. *epoch0 is the epoch reached. */
int pg_trainer_open(const pg_trainer *t, const pg_trainer_ops *ops, void *m, pg_store *s,
                    const char *kind, const char *cfg, const pg_model_info *info, int resume,
                    int64_t parent_id, int64_t *id, int *epoch0, pg_err *err);

/* Epochs epoch0..t->epochs (or until early stopping), a checkpoint after
 * each; ends with the "done" line. */
int pg_trainer_epochs(const pg_trainer *t, const pg_trainer_ops *ops, void *m, int64_t id,
                      int epoch0, pg_err *err);

#endif
