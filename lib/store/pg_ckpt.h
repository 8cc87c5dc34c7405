/* pg_ckpt: models and their checkpoints in the store.
 *
 * A model row holds the configuration (JSON), the parent it was initialised
 * from (incremental retraining), the epoch reached, the status and the RNG
 * state; model_tensor holds every tensor (parameters and optimiser state,
 * by name) as float32; train_log one row per epoch. A checkpoint is written
 * in ONE transaction, so a run killed at any moment leaves the previous
 * epoch's checkpoint intact and `--resume` continues from it. The trainer
 * moves tensors between its slabs and these calls; the model code knows
 * nothing of SQLite. */
#ifndef PG_CKPT_H
#define PG_CKPT_H

#include <stddef.h>
#include <stdint.h>
#include "store/pg_model.h"
#include "store/pg_store.h"

#define PG_CKPT_MAX_DIMS 4

/* A view of one tensor in a caller's buffer. */
typedef struct pg_tensor {
    const char *name;                 /* e.g. "param/conv1_w", "adam_m/conv1_w" */
    float *data;                      /* numel floats */
    int ndim;
    size_t shape[PG_CKPT_MAX_DIMS];
} pg_tensor;

size_t pg_ckpt_tensor_numel(const pg_tensor *t);

/* Appends a view named prefix + name to a model kind's fixed tensor list:
 * views t[cap], their names in names (cap rows of name_cap bytes), *n used.
 * Returns the new view, with name set and data/shape left to the caller.
 * Every kind's pg_*_tensors list is filled through this. */
pg_tensor *pg_ckpt_tensor_push(pg_tensor *t, char *names, size_t name_cap, size_t *n, size_t cap,
                          const char *prefix, const char *name);


/* One epoch's log line. NaN for a value not measured (e.g. no validation). */
typedef struct pg_train_log {
    int epoch;
    double train_loss, val_loss, lr;
    const char *extra_json; /* may be NULL */
    /* The run's provenance (JSON, cli/pg_provenance.h), written to the
     * model row with the checkpoint; NULL leaves the model's as it is. */
    const char *provenance_json;
} pg_train_log;


/* Writes a checkpoint atomically: replaces every tensor listed, sets the
 * epoch and status, stores the RNG state, appends the log row and records
 * its provenance (log may be NULL). */
int pg_ckpt_save(pg_store *s, int64_t model, int epoch, const char *status,
                 const pg_tensor *tensors, size_t n, const void *rng_state, size_t rng_bytes,
                 const pg_train_log *log, pg_err *err);

/* Fills every listed tensor from the store; a missing tensor or a shape
 * different from the caller's is an error naming it. rng_state may be NULL;
 * otherwise rng_bytes must equal what was saved. */
int pg_ckpt_load(pg_store *s, int64_t model, const pg_tensor *tensors, size_t n, void *rng_state,
                 size_t rng_bytes, pg_err *err);

/* Loads only the tensors whose names start with prefix (e.g. "param/"),
 * skipping others: --init-from takes parameters, not optimiser state. */
int pg_ckpt_load_prefix(pg_store *s, int64_t model, const pg_tensor *tensors, size_t n,
                        const char *prefix, pg_err *err);

/* The trainer state blob (a model's rng_state) of every kind starts with
 * the same head: a 7-byte magic naming the kind, a version byte, then
 * little-endian 64-bit fields: the RNG's four words, the optimiser's step
 * count, the best validation loss, and the best epoch (low 32 bits) with
 * the epochs since it (high 32 bits). What follows is the kind's own. */
#define PG_CKPT_STATE_HEAD_BYTES 64

typedef struct pg_ckpt_state_head {
    uint64_t rng[4];
    int64_t adam_t;
    double best_val;
    int32_t best_epoch, bad_epochs;
} pg_ckpt_state_head;

void pg_ckpt_u64_put(unsigned char *p, uint64_t v);
uint64_t pg_ckpt_u64_get(const unsigned char *p);

void pg_ckpt_state_head_put(unsigned char *out, const char *magic, int version,
                            const pg_ckpt_state_head *h);
/* Refuses another kind's blob (naming kind, e.g. "PAE"), another version,
 * and a damaged head (all-zero RNG state, negative step or epoch counts). */
int pg_ckpt_state_head_get(const unsigned char *in, const char *magic, int version,
                           const char *kind, pg_ckpt_state_head *h, pg_err *err);


/* The training log, oldest first: *rows malloc'ed, *n entries (extra_json
 * not returned). */
int pg_ckpt_log(pg_store *s, int64_t model, pg_train_log **rows, size_t *n, pg_err *err);

#endif
