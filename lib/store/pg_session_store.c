/* pg_session_store: see pg_session_store.h. */
#include "store/pg_store_sql.h"
#include "store/pg_session_store.h"

#include <stdio.h>
#include <stdlib.h>

int pg_session_store_put(pg_store *s, const char *split, const pg_metadata *m, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "INSERT OR REPLACE INTO session(name, split, main_speaker, main_fingers, "
                         "interloc_speaker, interloc_fingers, extra) VALUES (?,?,?,?,?,?,?)", err) != 0)
        return -1;
    int rc = 0;
    for (size_t i = 0; i < m->nrows && rc == 0; i++) {
        const pg_meta_row *r = &m->rows[i];
        sqlite3_reset(st);
        sqlite3_bind_text(st, 1, r->session, -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(st, 2, split, -1, SQLITE_TRANSIENT);
        if (r->main_speaker) sqlite3_bind_text(st, 3, r->main_speaker, -1, SQLITE_TRANSIENT);
        else sqlite3_bind_null(st, 3);
        if (r->main_fingers >= 0) sqlite3_bind_int(st, 4, r->main_fingers);
        else sqlite3_bind_null(st, 4);
        if (r->interloc_speaker) sqlite3_bind_text(st, 5, r->interloc_speaker, -1, SQLITE_TRANSIENT);
        else sqlite3_bind_null(st, 5);
        if (r->interloc_fingers >= 0) sqlite3_bind_int(st, 6, r->interloc_fingers);
        else sqlite3_bind_null(st, 6);
        sqlite3_bind_text(st, 7, r->extra_json, -1, SQLITE_TRANSIENT);
        if (sqlite3_step(st) != SQLITE_DONE) {
            pg_store_fail(s, err, "cannot register session");
            rc = -2;
        }
    }
    sqlite3_finalize(st);
    return rc;
}

int pg_session_store_put_source(pg_store *s, int64_t clip, const char *kind, const char *path,
                                pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "INSERT INTO clip_source(clip_id, kind, path, hash, bytes) "
                         "VALUES (?, ?, ?, '', -1) ON CONFLICT(clip_id, kind) DO UPDATE SET "
                         "path = excluded.path", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_text(st, 2, kind, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, path, -1, SQLITE_TRANSIENT);
    int rc = 0;
    if (sqlite3_step(st) != SQLITE_DONE)
        rc = pg_store_fail(s, err, "cannot record source");
    sqlite3_finalize(st);
    return rc;
}

int pg_session_store_main_sessions(pg_store *s, const char *split, char (**out)[128], size_t *n,
                                   pg_err *err)
{
    *out = NULL;
    *n = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT session FROM clip WHERE split = ? AND role = 'main-agent' "
                                 "AND session IS NOT NULL ORDER BY session", err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, split, -1, SQLITE_TRANSIENT);
    size_t cap = 0;
    int r;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 16;
            char (*nv)[128] = realloc(*out, cap * sizeof *nv);
            if (!nv) {
                sqlite3_finalize(st);
                return pg_err_fail(err, "out of memory");
            }
            *out = nv;
        }
        snprintf((*out)[(*n)++], 128, "%s", (const char *)sqlite3_column_text(st, 0));
    }
    sqlite3_finalize(st);
    return r == SQLITE_DONE ? 0 : pg_store_fail(s, err, "cannot list sessions");
}
