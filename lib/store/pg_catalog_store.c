/* pg_catalog_store: see pg_catalog_store.h. */
#include "store/pg_store_sql.h"
#include "store/pg_catalog_store.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int pg_catalog_store_schema_version(pg_store *s, int *v, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "PRAGMA user_version", err) != 0)
        return -1;
    int rc = -1;
    if (sqlite3_step(st) == SQLITE_ROW) {
        *v = sqlite3_column_int(st, 0);
        rc = 0;
    } else {
        pg_store_fail(s, err, "cannot read the schema version");
    }
    sqlite3_finalize(st);
    return rc;
}

int pg_catalog_store_count(pg_store *s, const char *table, int64_t *n, pg_err *err)
{
    char sql[96];
    snprintf(sql, sizeof sql, "SELECT count(*) FROM %s", table);
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, sql, err) != 0)
        return -1;
    int r = sqlite3_step(st);
    if (r == SQLITE_ROW)
        *n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    if (r != SQLITE_ROW)
        return pg_err_fail(err, "%s: cannot count %s: %s", s->path, table, sqlite3_errmsg(s->db));
    return 0;
}

/* Column i as text, NULL for NULL; *oom set when a copy fails. */
static char *col_text(sqlite3_stmt *st, int i, int *oom)
{
    const unsigned char *t = sqlite3_column_text(st, i);
    if (!t)
        return NULL;
    char *c = strdup((const char *)t);
    if (!c)
        *oom = 1;
    return c;
}

/* Runs a listing of 6 text columns into rows of 6 char * (the row structs
 * of this file), growing *v; rows read before an error are kept. */
static int list6(pg_store *s, const char *sql, const char *arg, char *(**v)[6], size_t *n,
                 pg_err *err)
{
    *v = NULL;
    *n = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, sql, err) != 0)
        return -1;
    if (arg)
        sqlite3_bind_text(st, 1, arg, -1, SQLITE_TRANSIENT);
    size_t cap = 0;
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 64;
            char *(*nv)[6] = realloc(*v, cap * sizeof *nv);
            if (!nv) {
                sqlite3_finalize(st);
                return pg_err_fail(err, "out of memory");
            }
            *v = nv;
        }
        int oom = 0;
        for (int i = 0; i < 6; i++)
            (*v)[*n][i] = col_text(st, i, &oom);
        if (oom) {
            for (int i = 0; i < 6; i++)
                free((*v)[*n][i]);
            sqlite3_finalize(st);
            return pg_err_fail(err, "out of memory");
        }
        (*n)++;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_err_fail(err, "%s: %s", s->path, sqlite3_errmsg(s->db));
    return 0;
}

static void free6(char *(*v)[6], size_t n)
{
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 6; k++)
            free(v[i][k]);
    free(v);
}

/* Moves list6's n rows into a new array of n rows of `size` bytes, each
 * made by fill from its six strings (which it takes over). */
static int move_rows(char *(*v)[6], size_t n, void **out, size_t size,
                     void (*fill)(void *row, char *const f[6]), pg_err *err)
{
    *out = n ? calloc(n, size) : NULL;
    if (n && !*out) {
        free6(v, n);
        return pg_err_fail(err, "out of memory");
    }
    for (size_t i = 0; i < n; i++)
        fill((char *)*out + i * size, v[i]);
    free(v);
    return 0;
}

static void fill_clip(void *row, char *const f[6])
{
    *(pg_catalog_store_clip *)row = (pg_catalog_store_clip){
        .name = f[0], .split = f[1], .role = f[2], .frames = f[3], .fps = f[4], .samples = f[5]};
}

static void fill_feature(void *row, char *const f[6])
{
    *(pg_catalog_store_feature *)row = (pg_catalog_store_feature){
        .clip = f[0], .name = f[1], .rows = f[2], .cols = f[3], .stage = f[4], .code_version = f[5]};
}

int pg_catalog_store_clips_list(pg_store *s, pg_catalog_store_clips *out, pg_err *err)
{
    char *(*v)[6];
    size_t n;
    int rc = list6(s, "SELECT name, split, role, frames, fps, samples FROM clip ORDER BY name", NULL,
                   &v, &n, err);
    out->n = 0;
    void *rows;
    if (move_rows(v, n, &rows, sizeof *out->v, fill_clip, err) != 0)
        return -1;
    out->v = rows;
    out->n = n;
    return rc;
}

void pg_catalog_store_clips_free(pg_catalog_store_clips *c)
{
    for (size_t i = 0; i < c->n; i++) {
        pg_catalog_store_clip *r = &c->v[i];
        free(r->name);
        free(r->split);
        free(r->role);
        free(r->frames);
        free(r->fps);
        free(r->samples);
    }
    free(c->v);
    memset(c, 0, sizeof *c);
}

int pg_catalog_store_features_list(pg_store *s, const char *clip, pg_catalog_store_features *out,
                                   pg_err *err)
{
    char *(*v)[6];
    size_t n;
    int rc = list6(s,
                   clip ? "SELECT c.name, f.name, f.rows, f.cols, f.stage, f.code_version "
                          "FROM feature f JOIN clip c ON c.id = f.clip_id "
                          "WHERE c.name = ?1 ORDER BY c.name, f.name"
                        : "SELECT c.name, f.name, f.rows, f.cols, f.stage, f.code_version "
                          "FROM feature f JOIN clip c ON c.id = f.clip_id "
                          "ORDER BY c.name, f.name",
                   clip, &v, &n, err);
    out->n = 0;
    void *rows;
    if (move_rows(v, n, &rows, sizeof *out->v, fill_feature, err) != 0)
        return -1;
    out->v = rows;
    out->n = n;
    return rc;
}

void pg_catalog_store_features_free(pg_catalog_store_features *f)
{
    for (size_t i = 0; i < f->n; i++) {
        pg_catalog_store_feature *r = &f->v[i];
        free(r->clip);
        free(r->name);
        free(r->rows);
        free(r->cols);
        free(r->stage);
        free(r->code_version);
    }
    free(f->v);
    memset(f, 0, sizeof *f);
}

int pg_catalog_store_split_clips(pg_store *s, const char *split, const char *role,
                                 const char *feature, pg_catalog_store_split *out, pg_err *err)
{
    memset(out, 0, sizeof *out);
    sqlite3_stmt *st;
    const char *sql =
        "SELECT c.id, c.name FROM clip c WHERE c.split = ?1 AND (?2 IS NULL OR c.role = ?2) "
        "AND (?3 IS NULL OR EXISTS (SELECT 1 FROM feature f WHERE f.clip_id = c.id AND f.name = ?3)) "
        "ORDER BY c.name";
    if (pg_store_prepare(s, &st, sql, err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, split, -1, SQLITE_TRANSIENT);
    if (role) sqlite3_bind_text(st, 2, role, -1, SQLITE_TRANSIENT);
    if (feature) sqlite3_bind_text(st, 3, feature, -1, SQLITE_TRANSIENT);
    size_t cap = 0;
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (out->n == cap) {
            cap = cap ? cap * 2 : 32;
            int64_t *ni = realloc(out->ids, cap * sizeof *ni);
            char **nn = ni ? realloc(out->names, cap * sizeof *nn) : NULL;
            if (ni) out->ids = ni;
            if (!ni || !nn) {
                sqlite3_finalize(st);
                pg_catalog_store_split_free(out);
                return pg_err_fail(err, "out of memory");
            }
            out->names = nn;
        }
        out->ids[out->n] = sqlite3_column_int64(st, 0);
        out->names[out->n] = strdup((const char *)sqlite3_column_text(st, 1));
        out->n++;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) {
        pg_catalog_store_split_free(out);
        return pg_store_fail(s, err, "cannot list clips");
    }
    return 0;
}

void pg_catalog_store_split_free(pg_catalog_store_split *c)
{
    for (size_t i = 0; i < c->n; i++)
        free(c->names[i]);
    free(c->names);
    free(c->ids);
    memset(c, 0, sizeof *c);
}
