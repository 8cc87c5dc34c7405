/* pg_trainer: the run lifecycle the training executables share (pg-pae,
 * pg-vqvae, pg-moe).
 *
 *   - the --resume/--update/--replace/--init-from checks and decisions
 *     (pg-pae, pg-moe; pg-vqvae keeps its own, whose messages differ),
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
#include "cli/pg_train_opts.h"
#include "cli/pg_provenance.h"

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
    size_t size;              /* sizeof the trainer's options */
    size_t shared;            /* offsetof its pg_train_opts in them */
} pg_trainer_opts_ops;

/* The start of a run, as pg_trainer_begin and pg_trainer_decide find it. */
typedef struct pg_trainer_start {
    pg_model_info info;   /* the model named like the run, when have */
    int have;
    int resume;           /* --resume, or --update continuing an interrupted run */
    int64_t parent_id;    /* the parent's model id, 0: none */
    uint64_t parent_hash; /* the hash of the parent's weights the run started from */
} pg_trainer_start;

/* The model named like the run (one of another kind is an error, as is
 * none with --resume) and, with --resume, its options: the stored ones
 * with the command line applied over them into opts (only options outside
 * the key may change: otherwise 2, the message on stderr; opts then has
 * resume set) and the parent the run started from, out of its
 * configuration. Returns 0, 2 or -1. st is initialised here;
 * pg_trainer_start_free frees it. */
int pg_trainer_begin(pg_trainer_start *st, const pg_trainer_opts_ops *ops, const char *prog,
                     pg_store *s, const char *name, const char *kind, int resume, int argc,
                     char **argv, void *opts, pg_err *err);
void pg_trainer_start_free(pg_trainer_start *st);

/* What to do with the run once its key is known: --resume keeps the
 * stored key (else the "training data changed" error, data naming that
 * data). An existing model (not --resume): with --update and the same key
 * it is skipped when complete (its epoch is the epochs asked, or, with
 * early_stops, it was done before the epochs its configuration asked
 * for) or resumed; otherwise --update and --replace delete it, and
 * without them it is an error. A resumed run that has its epochs already
 * has nothing to do. Returns 1 to end (the line written), 0 to train
 * (st->resume set), -1 on error. */
int pg_trainer_decide(pg_trainer_start *st, const pg_trainer_opts_ops *ops, const char *prog,
                      pg_store *s, const char *name, const char *key, int update, int replace,
                      int epochs, int early_stops, const char *data, pg_err *err);

/* The parent's hash as the configuration records it ("" without one). */
void pg_trainer_parent_hex(const pg_trainer_start *st, char out[17]);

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
    const char *provenance_json; /* the run's (pg_trainer.provenance), for the checkpoint */
} pg_trainer_epoch;

/* A trainer's part of the loop, over its context m. The optional ones
 * (NULL: none, or pg_trainer's default) are what a trainer does its own
 * way (pg-vqvae: its codebook upkeep, its lines and messages). */
typedef struct pg_trainer_ops {
    /* New weights for a new run (seed, initialisation, the parent's). */
    int (*fresh)(void *m, pg_err *err);
    /* The model's checkpoint back into the trainer (tensors, state); the
     * error names the model the trainer's way. */
    int (*restore)(void *m, int64_t id, pg_err *err);
    /* One batch, samples idx[0..B) of epoch epoch (0-based), batch j:
     * forward, then (when the loss is finite) backward and the optimiser
     * step. Returns the batch's mean loss. */
    double (*step)(void *m, const size_t *idx, size_t B, int epoch, int j);
    /* The error of a non-finite batch loss (optional; default "epoch E,
     * batch J: the loss is not finite ..."). Returns -1. */
    int (*diverged)(void *m, int epoch, int j, double loss, pg_err *err);
    /* Mean loss over the validation set. */
    double (*validate)(void *m);
    /* A new lowest validation loss (optional: nothing to keep). */
    void (*improved)(void *m);
    /* After validation, before the checkpoint (optional): the model's
     * upkeep between epochs, e.g. the VQ-VAE's dead codes. */
    int (*epoch_end)(void *m, const pg_trainer_epoch *ep, pg_err *err);
    /* Writes the epoch's checkpoint (status, tensors, state, log row). */
    int (*save)(void *m, int64_t id, const pg_trainer_epoch *ep, pg_err *err);
    /* Text after the losses of the epoch line, e.g. ", lr 0.0001"
     * (optional). */
    void (*note)(void *m, char *buf, size_t cap);
    /* The progress line within an epoch (optional; default "prog: epoch
     * E/N batch J/B loss L S samples/s"); batch is 1-based. */
    void (*batch_line)(void *m, int epoch, int batch, int batches, double loss,
                       double samples_per_s);
    /* The epoch's lines (optional): the epoch line and, after the last
     * epoch, the early-stopping and end lines, instead of pg_trainer's
     * (which end with "prog: model NAME: done"). */
    void (*report)(void *m, const pg_trainer_epoch *ep);
} pg_trainer_ops;

/* A run's settings and the trainer state the loop moves on (pointers into
 * the trainer's own state; bad_epochs NULL without early stopping). */
typedef struct pg_trainer {
    const char *prog, *name;
    int epochs, batch, batches, early_stopping;
    double log_every;
    size_t n;              /* training samples (shuffled each epoch) */
    size_t per_epoch;      /* of which the first per_epoch are used */
    size_t *perm;          /* [n], the trainer's */
    int validate;          /* ops->validate is run */
    int lenient_val;       /* a non-finite validation loss is logged, not an error */
    int progress;          /* a progress display over the batches (pg_progress) */
    nn_rng *rng;
    double *best_val;
    int32_t *best_epoch, *bad_epochs;
    /* What the run computes on (cli/pg_provenance.h, its --threads),
     * recorded with the model row and each checkpoint. */
    char provenance[PG_PROVENANCE_CAP];
} pg_trainer;

/* The settings that come from the shared options (prog, name, epochs,
 * batch, early stopping, log interval, the provenance on its --threads), n
 * training samples of which
 * per_epoch (all, or --max-batches batches) make the epoch's batches; the
 * rest of t is zeroed for the caller to fill. */
void pg_trainer_init(pg_trainer *t, const char *prog, const pg_train_opts *c, size_t n);

/* Opens the run's model row and its weights: a new run creates the row
 * (kind, cfg, parent, t->provenance) and calls ops->fresh, as does a
 * resumed run that had no checkpoint yet (its row gets cfg and
 * t->provenance); a resumed
 * run calls ops->restore, writes the "resuming after epoch" line and
 * records cfg. *epoch0 is the epoch reached. */
int pg_trainer_open(const pg_trainer *t, const pg_trainer_ops *ops, void *m, pg_store *s,
                    const char *kind, const char *cfg, const pg_model_info *info, int resume,
                    int64_t parent_id, int64_t *id, int *epoch0, pg_err *err);

/* Epochs epoch0..t->epochs (or until early stopping), a checkpoint after
 * each; ends with the "done" line (without ops->report). */
int pg_trainer_epochs(const pg_trainer *t, const pg_trainer_ops *ops, void *m, int64_t id,
                      int epoch0, pg_err *err);

#endif
