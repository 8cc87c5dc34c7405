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
#include "pg_store.h"

#define PG_CKPT_MAX_DIMS 4

/* A view of one tensor in a caller's buffer. */
typedef struct pg_tensor {
    const char *name;                 /* e.g. "param/conv1_w", "adam_m/conv1_w" */
    float *data;                      /* numel floats */
    int ndim;
    size_t shape[PG_CKPT_MAX_DIMS];
} pg_tensor;

size_t pg_tensor_numel(const pg_tensor *t);

typedef struct pg_model_info {
    int64_t id;
    char name[256];
    char kind[32];       /* pae | vqvae | moe */
    char *config_json;   /* owned */
    int64_t parent_id;   /* 0 when none */
    int epoch;           /* epochs completed (0 before the first checkpoint) */
    char status[16];     /* training | done */
} pg_model_info;

void pg_model_info_free(pg_model_info *m);

/* One epoch's log line. NaN for a value not measured (e.g. no validation). */
typedef struct pg_train_log {
    int epoch;
    double train_loss, val_loss, lr;
    const char *extra_json; /* may be NULL */
} pg_train_log;

/* Creates a model; refuses an existing name (the caller decides: resume,
 * or a new name). parent_id 0 for none. */
int pg_model_create(pg_store *s, const char *name, const char *kind, const char *config_json,
                    int64_t parent_id, int64_t *id, pg_err *err);
/* 0 found, 1 no such model (message set), -1 error. */
int pg_model_find(pg_store *s, const char *name, pg_model_info *info, pg_err *err);
int pg_model_get(pg_store *s, int64_t id, pg_model_info *info, pg_err *err);

/* Writes a checkpoint atomically: replaces every tensor listed, sets the
 * epoch and status, stores the RNG state, appends the log row (log may be
 * NULL). */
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

/* The training log, oldest first: *rows malloc'ed, *n entries (extra_json
 * not returned). */
int pg_ckpt_log(pg_store *s, int64_t model, pg_train_log **rows, size_t *n, pg_err *err);

#endif
