/* pg_pae_store: see pg_pae_store.h. */
#include "store/pg_pae_store.h"
#include "store/pg_store_sql.h"
#include "util/pg_hash.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int pg_pae_store_load(pg_store *s, const char *split, const char *role, const char *feature,
                     double fps_model, int frames, pg_pae_store_data *d, pg_err *e)
{
    memset(d, 0, sizeof *d);
    if (pg_pae_windows_init(&d->w, frames, e) != 0)
        return -1;
    sqlite3_stmt *st;
    /* the matrices are read while the listing is open: one read snapshot,
     * so the key's data hashes are those of the matrices loaded */
    if (pg_store_prepare(s, &st,
                         "SELECT c.id, c.name, c.fps, f.data_hash FROM clip c JOIN feature f "
                         "ON f.clip_id = c.id AND f.name = ?3 WHERE c.split = ?1 "
                         "AND (?2 IS NULL OR c.role = ?2) ORDER BY c.name", e) != 0)
        return -1;
    sqlite3_bind_text(st, 1, split, -1, SQLITE_TRANSIENT);
    if (role) sqlite3_bind_text(st, 2, role, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, feature, -1, SQLITE_TRANSIENT);
    int r, rc = 0;
    uint64_t key = 0x73706c6974ull;
    while (rc == 0 && (r = sqlite3_step(st)) == SQLITE_ROW) {
        int64_t id = sqlite3_column_int64(st, 0);
        char name[256];
        snprintf(name, sizeof name, "%s", (const char *)sqlite3_column_text(st, 1));
        double fps = sqlite3_column_double(st, 2);
        const char *h = (const char *)sqlite3_column_text(st, 3);
        key = pg_hash64(name, strlen(name) + 1, key);
        key = pg_hash64(h ? h : "", h ? strlen(h) : 0, key);
        if (fps > 0 && fabs(fps - fps_model) > 1e-3) {
            rc = pg_err_fail(e, "clip %s is at %g fps, the model's window is %d frames at %g fps "
                            "(pass --fps, or resample the motion)", name, fps, frames, fps_model);
            break;
        }
        pg_mat m;
        if (pg_store_get_matrix(s, id, feature, &m, NULL, e) != 0) {
            rc = -1;
            break;
        }
        if (pg_pae_windows_add(&d->w, &m, name, e) != 0) {
            pg_mat_free(&m);
            rc = -1;
        }
    }
    if (rc == 0 && r != SQLITE_DONE)
        rc = pg_store_fail(s, e, "cannot list clips");
    sqlite3_finalize(st);
    if (rc != 0)
        return -1;
    d->key = key;
    if (pg_store_prepare(s, &st,
                         "SELECT count(*) FROM clip c WHERE c.split = ?1 AND (?2 IS NULL OR c.role = ?2) "
                         "AND NOT EXISTS (SELECT 1 FROM feature f WHERE f.clip_id = c.id AND f.name = ?3)",
                         e) != 0)
        return -1;
    sqlite3_bind_text(st, 1, split, -1, SQLITE_TRANSIENT);
    if (role) sqlite3_bind_text(st, 2, role, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, feature, -1, SQLITE_TRANSIENT);
    if (sqlite3_step(st) == SQLITE_ROW)
        d->skipped = (size_t)sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return 0;
}

void pg_pae_store_free(pg_pae_store_data *d) { pg_pae_windows_free(&d->w); }
