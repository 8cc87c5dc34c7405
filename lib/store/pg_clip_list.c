/* pg_clip_list: see pg_clip_list.h. */
#include "store/pg_clip_list.h"
#include "store/pg_store_sql.h"

#include <stdlib.h>

int pg_clip_list_main_agents(pg_store *s, const char *split, int64_t **ids, size_t *n,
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
