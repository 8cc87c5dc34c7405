/* pg_clip_select_store: see pg_clip_select_store.h. */
#include "store/pg_clip_select_store.h"

#include "store/pg_store_sql.h"

#include <stdlib.h>

int pg_clip_select_store_ids(pg_store *s, pg_clip_select_by by, const char *arg, int64_t **out,
                             size_t *nout, pg_err *e)
{
    static const char *const sql[] = {
        [PG_CLIP_SELECT_SESSION] = "SELECT id FROM clip WHERE session = ? ORDER BY name",
        [PG_CLIP_SELECT_NAME] = "SELECT id FROM clip WHERE name = ?",
        [PG_CLIP_SELECT_ALL] = "SELECT id FROM clip ORDER BY name"};
    *out = NULL;
    *nout = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, sql[by], e))
        return -1;
    if (by != PG_CLIP_SELECT_ALL)
        sqlite3_bind_text(st, 1, arg, -1, SQLITE_STATIC);
    int64_t *ids = NULL;
    size_t n = 0, cap = 0;
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (n == cap) {
            size_t nc = cap ? cap * 2 : 16;
            int64_t *nv = realloc(ids, nc * sizeof *nv);
            if (!nv) {
                sqlite3_finalize(st);
                free(ids);
                return pg_err_fail(e, "out of memory");
            }
            ids = nv;
            cap = nc;
        }
        ids[n++] = sqlite3_column_int64(st, 0);
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) {
        free(ids);
        return pg_store_fail(s, e, "cannot list clips");
    }
    *out = ids;
    *nout = n;
    return 0;
}

int pg_clip_select_store_main_agents(pg_store *s, const char *split, int64_t **ids, size_t *n,
                             pg_err *e)
{
    *ids = NULL;
    *n = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT id FROM clip WHERE role = 'main-agent' AND "
                                 "(?1 IS NULL OR split = ?1) ORDER BY name", e) != 0)
        return -1;
    if (split) sqlite3_bind_text(st, 1, split, -1, SQLITE_STATIC);
    size_t cap = 0;
    int r;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 64;
            int64_t *p = realloc(*ids, cap * sizeof *p);
            if (!p) {
                sqlite3_finalize(st);
                return pg_err_fail(e, "out of memory");
            }
            *ids = p;
        }
        (*ids)[(*n)++] = sqlite3_column_int64(st, 0);
    }
    sqlite3_finalize(st);
    return r == SQLITE_DONE ? 0 : pg_store_fail(s, e, "cannot list clips");
}
