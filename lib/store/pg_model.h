/* pg_model: the model table — one row per trained model (name, kind,
 * configuration JSON, parent, epochs completed, status). */
#ifndef PG_MODEL_H
#define PG_MODEL_H

#include <stddef.h>
#include <stdint.h>
#include "store/pg_store.h"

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

/* Creates a model; refuses an existing name (the caller decides: resume,
 * or a new name). parent_id 0 for none. */
int pg_model_create(pg_store *s, const char *name, const char *kind, const char *config_json,
                    int64_t parent_id, int64_t *id, pg_err *err);
/* 0 found, 1 no such model (message set), -1 error. */
int pg_model_find(pg_store *s, const char *name, pg_model_info *info, pg_err *err);
int pg_model_get(pg_store *s, int64_t id, pg_model_info *info, pg_err *err);

/* Replaces a model's configuration JSON (a resumed run records the epochs
 * now asked for; the training key is unchanged). */
int pg_model_set_config(pg_store *s, int64_t id, const char *config_json, pg_err *err);
/* Records what the run of a model ran on (JSON, cli/pg_provenance.h); no
 * part of its training key. pg_ckpt_save records it with each checkpoint
 * too (pg_train_log.provenance_json). */
int pg_model_set_provenance(pg_store *s, int64_t id, const char *json, pg_err *err);
/* Deletes a model with its tensors and log, in one transaction; a model
 * that is another's parent (--init-from) is refused, naming the child. */
int pg_model_delete(pg_store *s, const pg_model_info *info, pg_err *err);

/* The model's trainer state blob (rng_state) into buf when it holds
 * exactly `bytes` bytes: *got 1; otherwise (none yet, another size, an
 * unreadable row) *got 0 and buf untouched. -1 only when the query cannot
 * be prepared. */
int pg_model_state(pg_store *s, int64_t id, void *buf, size_t bytes, int *got, pg_err *err);

/* A positive integer (1..1000000) of a model's configuration JSON; a
 * missing or bad key is an error naming it. */
int pg_model_config_int(const char *json, const char *key, int *v, pg_err *err);

#endif
