/* pg_norm_store: see pg_norm_store.h. */
#include "store/pg_store_sql.h"
#include "store/pg_norm_store.h"
#include "util/pg_hash.h"

#include <string.h>

int pg_norm_store_key(pg_store *s, const char *feature, const int64_t *clips, size_t n,
                      char key[17], pg_err *err)
{
    uint64_t h = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT data_hash FROM feature WHERE clip_id = ? AND name = ?", err) != 0)
        return -1;
    for (size_t i = 0; i < n; i++) {
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, clips[i]);
        sqlite3_bind_text(st, 2, feature, -1, SQLITE_TRANSIENT);
        if (sqlite3_step(st) == SQLITE_ROW) {
            const char *d = (const char *)sqlite3_column_text(st, 0);
            h = pg_hash64(d, strlen(d), h);
        }
    }
    sqlite3_finalize(st);
    pg_hash_hex(h, key);
    return 0;
}

int pg_norm_store_current(pg_store *s, const char *feature, const char *split, const char *role,
                          const char *key, int *current, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT 1 FROM norm_stats WHERE feature = ? AND split = ? AND role = ? "
                         "AND input_hash = ?", err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, feature, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 2, split, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, role ? role : "", -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 4, key, -1, SQLITE_TRANSIENT);
    /* a failed read is "not current": the statistics are computed again */
    *current = sqlite3_step(st) == SQLITE_ROW;
    sqlite3_finalize(st);
    return 0;
}

int pg_norm_store_put(pg_store *s, const pg_norm_stats *ns, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "INSERT OR REPLACE INTO norm_stats(feature, split, role, cols, mean, "
                         "std, frames, clips, input_hash, labels) VALUES (?,?,?,?,?,?,?,?,?,?)",
                         err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, ns->feature, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 2, ns->split, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, ns->role ? ns->role : "", -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 4, (sqlite3_int64)ns->cols);
    sqlite3_bind_blob(st, 5, ns->mean, (int)(ns->cols * sizeof(float)), SQLITE_TRANSIENT);
    sqlite3_bind_blob(st, 6, ns->std, (int)(ns->cols * sizeof(float)), SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 7, (sqlite3_int64)ns->frames);
    sqlite3_bind_int64(st, 8, (sqlite3_int64)ns->clips);
    sqlite3_bind_text(st, 9, ns->input_hash, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 10, ns->labels_json, -1, SQLITE_TRANSIENT);
    int rc = 0;
    if (sqlite3_step(st) != SQLITE_DONE)
        rc = pg_store_fail(s, err, "cannot write norm_stats");
    sqlite3_finalize(st);
    return rc;
}
