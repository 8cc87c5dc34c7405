/* pg_stage_run_store: what a later stage reads of an earlier stage's runs
 * (schema: stage_run), e.g. pg-blocks keying its clips on pg-text's run. */
#ifndef PG_STAGE_RUN_STORE_H
#define PG_STAGE_RUN_STORE_H

#include "store/pg_store.h"

/* The key of the clip's last successful run of `stage` into out, "" when
 * it has none (a row that cannot be read counts as none). */
int pg_stage_run_store_key(pg_store *s, int64_t clip, const char *stage, char out[17],
                           pg_err *err);

/* Records the provenance (JSON, cli/pg_provenance.h) of the clip's run of
 * `stage`, inside the caller's transaction, after pg_store_stage_mark: it is
 * no part of the key. */
int pg_stage_run_store_set_provenance(pg_store *s, int64_t clip, const char *stage,
                                      const char *json, pg_err *err);

#endif
