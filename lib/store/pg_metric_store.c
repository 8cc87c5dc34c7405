/* pg_metric_store: see pg_metric_store.h. */
#include "store/pg_store_sql.h"
#include "store/pg_metric_store.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int bind_text(sqlite3_stmt *st, int i, const char *s)
{
    return sqlite3_bind_text(st, i, s, -1, SQLITE_TRANSIENT);
}

static int bind_real(sqlite3_stmt *st, int i, double v)
{
    return isnan(v) ? sqlite3_bind_null(st, i) : sqlite3_bind_double(st, i, v);
}

int pg_metric_store_delete_run(pg_store *s, const char *run, pg_err *err)
{
    /* children first: the REFERENCES of metric_run */
    static const char *const tables[] = {"speed_histogram", "metric_joint", "metric",
                                         "metric_clip", "metric_run"};
    for (size_t t = 0; t < sizeof tables / sizeof *tables; t++) {
        char sql[96];
        snprintf(sql, sizeof sql, "DELETE FROM %s WHERE run = ?1", tables[t]);
        sqlite3_stmt *st;
        if (pg_store_prepare(s, &st, sql, err) != 0)
            return -1;
        bind_text(st, 1, run);
        int rc = sqlite3_step(st);
        sqlite3_finalize(st);
        if (rc != SQLITE_DONE)
            return pg_store_fail(s, err, "replacing the run's rows");
    }
    return 0;
}

int pg_metric_store_writer_open(pg_metric_store_writer *w, pg_store *s, pg_err *err)
{
    memset(w, 0, sizeof *w);
    w->s = s;
    if (pg_store_prepare(s, &w->run,
                         "INSERT INTO metric_run(run, params, code_version, generated, natural) "
                         "VALUES (?1, ?2, ?3, ?4, ?5)", err) != 0 ||
        pg_store_prepare(s, &w->clip,
                         "INSERT INTO metric_clip(run, clip, kind, path, frames, fps, pair) "
                         "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)", err) != 0 ||
        pg_store_prepare(s, &w->metric,
                         "INSERT INTO metric(run, clip, kind, name, value) VALUES (?1, ?2, ?3, ?4, ?5)",
                         err) != 0 ||
        pg_store_prepare(s, &w->joint,
                         "INSERT INTO metric_joint(run, clip, kind, joint, name, value) "
                         "VALUES (?1, ?2, ?3, ?4, ?5, ?6)", err) != 0 ||
        pg_store_prepare(s, &w->bin,
                         "INSERT INTO speed_histogram(run, clip, kind, joint, bin, lo, hi, count) "
                         "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)", err) != 0)
        return -1;
    return 0;
}

void pg_metric_store_writer_free(pg_metric_store_writer *w)
{
    sqlite3_finalize(w->run);
    sqlite3_finalize(w->clip);
    sqlite3_finalize(w->metric);
    sqlite3_finalize(w->joint);
    sqlite3_finalize(w->bin);
    memset(w, 0, sizeof *w);
}

int pg_metric_store_put_run(pg_metric_store_writer *w, const pg_metric_store_run *r, pg_err *err)
{
    sqlite3_stmt *st = w->run;
    sqlite3_reset(st);
    bind_text(st, 1, r->run);
    bind_text(st, 2, r->params);
    bind_text(st, 3, r->code_version);
    sqlite3_bind_int64(st, 4, (sqlite3_int64)r->generated);
    sqlite3_bind_int64(st, 5, (sqlite3_int64)r->natural);
    if (sqlite3_step(st) != SQLITE_DONE)
        return pg_store_fail(w->s, err, "writing the metric_run row");
    return 0;
}

int pg_metric_store_put_clip(pg_metric_store_writer *w, const pg_metric_store_clip *c,
                             pg_err *err)
{
    sqlite3_stmt *st = w->clip;
    sqlite3_reset(st);
    bind_text(st, 1, c->run);
    bind_text(st, 2, c->clip);
    bind_text(st, 3, c->kind);
    bind_text(st, 4, c->path);
    sqlite3_bind_int64(st, 5, (sqlite3_int64)c->frames);
    bind_real(st, 6, c->fps);
    if (c->pair)
        bind_text(st, 7, c->pair);
    else
        sqlite3_bind_null(st, 7);
    if (sqlite3_step(st) != SQLITE_DONE)
        return pg_store_fail(w->s, err, "writing a metric_clip row");
    return 0;
}

int pg_metric_store_put(pg_metric_store_writer *w, const char *run, const char *clip,
                        const char *kind, const char *name, double value, pg_err *err)
{
    sqlite3_stmt *st = w->metric;
    sqlite3_reset(st);
    bind_text(st, 1, run);
    bind_text(st, 2, clip);
    bind_text(st, 3, kind);
    bind_text(st, 4, name);
    bind_real(st, 5, value);
    if (sqlite3_step(st) != SQLITE_DONE)
        return pg_store_fail(w->s, err, "writing a metric row");
    return 0;
}

int pg_metric_store_put_joint(pg_metric_store_writer *w, const char *run, const char *clip,
                              const char *kind, const char *joint, const char *name, double value,
                              pg_err *err)
{
    sqlite3_stmt *st = w->joint;
    sqlite3_reset(st);
    bind_text(st, 1, run);
    bind_text(st, 2, clip);
    bind_text(st, 3, kind);
    bind_text(st, 4, joint);
    bind_text(st, 5, name);
    bind_real(st, 6, value);
    if (sqlite3_step(st) != SQLITE_DONE)
        return pg_store_fail(w->s, err, "writing a metric_joint row");
    return 0;
}

int pg_metric_store_put_bin(pg_metric_store_writer *w, const pg_metric_store_bin *b, pg_err *err)
{
    sqlite3_stmt *st = w->bin;
    sqlite3_reset(st);
    bind_text(st, 1, b->run);
    bind_text(st, 2, b->clip);
    bind_text(st, 3, b->kind);
    bind_text(st, 4, b->joint);
    sqlite3_bind_int64(st, 5, (sqlite3_int64)b->bin);
    bind_real(st, 6, b->lo);
    bind_real(st, 7, b->hi);
    sqlite3_bind_int64(st, 8, (sqlite3_int64)b->count);
    if (sqlite3_step(st) != SQLITE_DONE)
        return pg_store_fail(w->s, err, "writing a speed_histogram row");
    return 0;
}
