/* pg_phase_store: see pg_phase_store.h. */
#include "store/pg_phase_store.h"
#include "store/pg_store_sql.h"

#include <stdio.h>
#include <stdlib.h>

int pg_phase_store_clips(pg_store *s, const char *split, const char *role, const char *feature,
                         int64_t **ids, size_t *n, pg_err *e)
{
    *ids = NULL;
    *n = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT c.id FROM clip c WHERE (?1 IS NULL OR c.split = ?1) AND "
                         "(?2 IS NULL OR c.role = ?2) AND EXISTS (SELECT 1 FROM feature f WHERE "
                         "f.clip_id = c.id AND f.name = ?3) ORDER BY c.name", e) != 0)
        return -1;
    if (split) sqlite3_bind_text(st, 1, split, -1, SQLITE_TRANSIENT);
    if (role) sqlite3_bind_text(st, 2, role, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, feature, -1, SQLITE_TRANSIENT);
    size_t cap = 0;
    int r;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 64;
            int64_t *ni = realloc(*ids, cap * sizeof *ni);
            if (!ni) {
                sqlite3_finalize(st);
                return pg_err_fail(e, "out of memory");
            }
            *ids = ni;
        }
        (*ids)[(*n)++] = sqlite3_column_int64(st, 0);
    }
    sqlite3_finalize(st);
    return r == SQLITE_DONE ? 0 : pg_store_fail(s, e, "cannot list clips");
}

int pg_phase_store_input_hash(pg_store *s, int64_t clip, const char *feature, char out[17],
                              pg_err *e)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT data_hash FROM feature WHERE clip_id = ? AND name = ?", e) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_text(st, 2, feature, -1, SQLITE_TRANSIENT);
    int r = sqlite3_step(st), rc = 1;
    if (r == SQLITE_ROW) {
        snprintf(out, 17, "%s", (const char *)sqlite3_column_text(st, 0));
        rc = 0;
    } else if (r != SQLITE_DONE) {
        rc = pg_store_fail(s, e, "cannot read feature");
    }
    sqlite3_finalize(st);
    return rc;
}

int pg_phase_store_put(pg_store *s, int64_t clip, const pg_pae_phases *ph,
                       const pg_feature_meta *meta, pg_err *e)
{
    if (pg_store_put_matrix(s, clip, "phase", &ph->phase, &ph->phase_labels, meta, e) != 0 ||
        pg_store_put_matrix(s, clip, "phase_vel", &ph->phase_vel, &ph->vel_labels, meta, e) != 0 ||
        pg_store_put_matrix(s, clip, "phase_params", &ph->params, &ph->params_labels, meta, e) != 0) {
        pg_store_rollback(s);
        return -1;
    }
    return 0;
}
