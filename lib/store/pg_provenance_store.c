/* pg_provenance_store: see pg_provenance_store.h. */
#include "store/pg_provenance_store.h"

#include "store/pg_store_sql.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void pg_provenance_store_free(pg_provenance_store_values *l)
{
    if (!l)
        return;
    for (size_t i = 0; i < l->n; i++)
        free(l->v[i].json);
    free(l->v);
    l->v = NULL;
    l->n = 0;
}

int pg_provenance_store_list(pg_store *s, const char *table, pg_provenance_store_values *out,
                             pg_err *err)
{
    out->v = NULL;
    out->n = 0;
    char sql[160];
    snprintf(sql, sizeof sql, "SELECT provenance, count(*) FROM %s GROUP BY provenance "
                              "ORDER BY 2 DESC, 1", table);
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, sql, err) != 0)
        return -1;
    size_t cap = 0;
    int r;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        if (out->n == cap) {
            cap = cap ? 2 * cap : 8;
            pg_provenance_store_value *nv = realloc(out->v, cap * sizeof *nv);
            if (!nv)
                goto oom;
            out->v = nv;
        }
        const unsigned char *t = sqlite3_column_text(st, 0);
        pg_provenance_store_value *v = &out->v[out->n];
        v->json = t ? strdup((const char *)t) : NULL;
        v->count = sqlite3_column_int64(st, 1);
        if (t && !v->json)
            goto oom;
        out->n++;
    }
    if (r != SQLITE_DONE) {
        pg_store_fail(s, err, "cannot list provenance");
        sqlite3_finalize(st);
        pg_provenance_store_free(out);
        return -1;
    }
    sqlite3_finalize(st);
    return 0;
oom:
    sqlite3_finalize(st);
    pg_provenance_store_free(out);
    return pg_err_fail(err, "out of memory");
}
