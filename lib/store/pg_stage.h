/* pg_stage: the bookkeeping every extraction stage shares.
 *
 * A stage's key for a clip is the hash of its code version, its parameters
 * (canonical JSON) and the content hashes of its inputs. A stage run:
 *   1. pg_stage_init: compute the key; up_to_date = 1 when the last ok run
 *      had the same key (unless forced) — then the caller skips the clip;
 *   2. compute, outside any lock (so make -j stages compute in parallel);
 *   3. pg_stage_write_begin: BEGIN IMMEDIATE, drop the stage's old features;
 *      write every product; pg_stage_write_commit: record ok, COMMIT.
 * On failure pg_stage_abort rolls back (the store is as before) and, when
 * asked, records the failure in its own transaction. */
#ifndef PG_STAGE_H
#define PG_STAGE_H

#include "store/pg_store.h"

/* Computes a stage key: hash of the parts, NUL-separated. */
void pg_stage_key(char out[17], const char *const *parts, size_t nparts);

typedef struct pg_stage {
    pg_store *store;
    int64_t clip;
    const char *name;          /* e.g. "motion" */
    const char *code_version;  /* e.g. "motion/1" */
    char *params_json;         /* owned copy */
    char key[17];
    int up_to_date;
    char *defaults_json;       /* owned; the stage's parameters without options */
    /* A clip not in the store yet (clip 0): created inside the write
     * transaction, or with a recorded failure, and never before, so that a
     * refused file leaves no row behind. Owned. */
    char *new_name, *new_session, *new_split, *new_role;
    int clip_is_new;           /* st->clip was created by this run's open transaction */
    char *provenance_json;     /* owned; recorded with the run, or NULL */
} pg_stage;

int pg_stage_init(pg_stage *st, pg_store *s, int64_t clip, const char *name,
                  const char *code_version, const char *params_json,
                  const char *const *input_hashes, size_t ninputs, int force, pg_err *err);
void pg_stage_free(pg_stage *st);

/* Records the parameters this stage uses when given no options (written to
 * stage_defaults at commit), so that features made otherwise are a query
 * away (view feature_nondefault). */
int pg_stage_set_defaults(pg_stage *st, const char *defaults_json, pg_err *err);

/* The provenance (JSON, cli/pg_provenance.h) recorded with the run, ok or
 * failed. Not part of the key: a run whose provenance alone differs is
 * still up to date. */
int pg_stage_set_provenance(pg_stage *st, const char *json, pg_err *err);

/* Names the clip to create for a run started with clip 0 (NULL or "" for
 * what is unknown). */
int pg_stage_defer_clip(pg_stage *st, const char *name, const char *session, const char *split,
                        const char *role, pg_err *err);

/* BEGIN IMMEDIATE; creates a deferred clip (st->clip is then its id) and
 * drops the stage's old features of the clip. */
int pg_stage_write_begin(pg_stage *st, pg_err *err);
int pg_stage_write_commit(pg_stage *st, pg_err *err);
/* Rolls back; with record_failure, stores status 'failed' and the message. */
void pg_stage_abort(pg_stage *st, int record_failure, const char *message);

/* Metadata for pg_store_put_matrix from this run. */
pg_feature_meta pg_stage_meta(const pg_stage *st);

#endif
