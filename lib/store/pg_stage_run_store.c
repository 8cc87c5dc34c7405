/* pg_stage_run_store: see pg_stage_run_store.h. */
#include "store/pg_stage_run_store.h"

#include "store/pg_store_sql.h"

#include <stdio.h>

int pg_stage_run_store_key(pg_store *s, int64_t clip, const char *stage, char out[17], pg_err *e)
{
    out[0] = '\0';
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT key FROM stage_run WHERE clip_id = ? AND stage = ? "
                                 "AND status = 'ok'", e))
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_text(st, 2, stage, -1, SQLITE_STATIC);
    if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0))
        snprintf(out, 17, "%s", (const char *)sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
    return 0;
}

int pg_stage_run_store_set_provenance(pg_store *s, int64_t clip, const char *stage,
                                      const char *json, pg_err *e)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "UPDATE stage_run SET provenance = ? WHERE clip_id = ? AND "
                                 "stage = ?", e))
        return -1;
    sqlite3_bind_text(st, 1, json, -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 2, clip);
    sqlite3_bind_text(st, 3, stage, -1, SQLITE_TRANSIENT);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : pg_store_fail(s, e, "cannot record the stage run's provenance");
}
