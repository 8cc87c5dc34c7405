/* pg_store: see pg_store.h.
 *
 * Workload: many short-lived processes (one per stage per clip under make
 * -j) each open the store, write one clip's results in one transaction and
 * exit. WAL lets readers proceed while one writer writes; BEGIN IMMEDIATE
 * plus a long busy timeout makes writers queue rather than fail. */
#include "store/pg_store_sql.h"
#include "store/pg_store.h"
#include "util/pg_hash.h"
#include "util/pg_json.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

extern const char *const pg_schema_migrations[];
extern const size_t pg_schema_migration_count;

#define BUSY_TIMEOUT_MS (10 * 60 * 1000) /* a long stage may hold the lock for a while */

int pg_store_schema_version(void) { return (int)pg_schema_migration_count; }

/* The operating system's reason behind an I/O failure, e.g. " (No space
 * left on device)" or " (File too large)": SQLite's own message is only
 * "disk I/O error". Empty for other errors. */
static const char *os_reason(sqlite3 *db, char *buf, size_t cap)
{
    buf[0] = '\0';
    if (!db)
        return buf;
    int ext = sqlite3_extended_errcode(db), code = ext & 0xff, se = sqlite3_system_errno(db);
    if ((code == SQLITE_IOERR || code == SQLITE_FULL || code == SQLITE_CANTOPEN) && se > 0)
        snprintf(buf, cap, " (%s)", strerror(se));
    else if (ext == SQLITE_IOERR_WRITE) /* at COMMIT SQLite keeps no errno */
        snprintf(buf, cap, " (a write failed: disk full or file size limit?)");
    return buf;
}

int pg_store_fail(pg_store *s, pg_err *err, const char *what)
{
    char why[128];
    return pg_err_fail(err, "%s: %s: %s%s", s->path ? s->path : "store", what,
                   s->db ? sqlite3_errmsg(s->db) : "not open", os_reason(s->db, why, sizeof why));
}

int pg_store_exec(pg_store *s, const char *sql, pg_err *err)
{
    char *msg = NULL;
    if (sqlite3_exec(s->db, sql, NULL, NULL, &msg) != SQLITE_OK) {
        char why[128];
        pg_err_fail(err, "%s: %s%s", s->path, msg ? msg : sqlite3_errmsg(s->db),
                os_reason(s->db, why, sizeof why));
        sqlite3_free(msg);
        return -1;
    }
    return 0;
}

int pg_store_prepare(pg_store *s, sqlite3_stmt **st, const char *sql, pg_err *err)
{
    if (sqlite3_prepare_v2(s->db, sql, -1, st, NULL) != SQLITE_OK) {
        pg_err_fail(err, "%s: cannot prepare statement (%s): %.120s", s->path, sqlite3_errmsg(s->db),
                sql);
        *st = NULL;
        return -1;
    }
    return 0;
}

static int user_version(pg_store *s, int *v, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "PRAGMA user_version", err) != 0)
        return -1;
    int rc = sqlite3_step(st);
    if (rc != SQLITE_ROW) {
        sqlite3_finalize(st);
        return pg_store_fail(s, err, "cannot read the schema version");
    }
    *v = sqlite3_column_int(st, 0);
    sqlite3_finalize(st);
    return 0;
}

/* One integer query (a PRAGMA or a count). */
static int query_int(pg_store *s, const char *sql, int *v, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, sql, err) != 0)
        return -1;
    int rc = sqlite3_step(st);
    *v = rc == SQLITE_ROW ? sqlite3_column_int(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : pg_store_fail(s, err, "cannot read the store's header");
}

/* Whose database this is, before anything is written to it: ours (our
 * application_id), a store made before stores carried the id (no id, but
 * phasegest's clip and stage_run tables), a new database (no id, no
 * schema), or another application's (refused: adding our 27 tables to
 * someone's database is never what was meant). *mark = 1 when the id is
 * still to be written. */
static int check_owner(pg_store *s, int *mark, pg_err *err)
{
    int app, nschema, ours;
    *mark = 0;
    if (query_int(s, "PRAGMA application_id", &app, err) != 0)
        return -1;
    if (app == PG_STORE_APPLICATION_ID)
        return 0;
    if (app != 0)
        return pg_err_fail(err, "%s: not a phasegest store: an SQLite database of another application "
                           "(application_id 0x%08x); give --store a new file or a phasegest store",
                           s->path, (unsigned)app);
    if (query_int(s, "SELECT count(*) FROM sqlite_master", &nschema, err) != 0 ||
        query_int(s, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND "
                     "name IN ('clip', 'stage_run')", &ours, err) != 0)
        return -1;
    if (nschema > 0 && ours < 2) {
        /* name a few of its tables, so the user sees whose file it is */
        char names[200] = "";
        sqlite3_stmt *st;
        if (pg_store_prepare(s, &st, "SELECT name FROM sqlite_master WHERE type = 'table' "
                                     "ORDER BY name LIMIT 4", err) != 0)
            return -1;
        size_t n = 0;
        for (int i = 0; sqlite3_step(st) == SQLITE_ROW && n < sizeof names; i++)
            n += (size_t)snprintf(names + n, sizeof names - n, "%s%s", i ? ", " : "",
                                  i == 3 ? "..." : (const char *)sqlite3_column_text(st, 0));
        sqlite3_finalize(st);
        return pg_err_fail(err, "%s: not a phasegest store: an SQLite database of another application "
                           "(tables: %s); give --store a new file or a phasegest store", s->path,
                           names[0] ? names : "none, but other schema objects");
    }
    *mark = 1;
    return 0;
}

static int migrate(pg_store *s, pg_err *err)
{
    int v;
    if (user_version(s, &v, err) != 0)
        return -1;
    int want = pg_store_schema_version();
    if (v > want)
        return pg_err_fail(err, "%s: store has schema version %d, newer than this build knows (%d); "
                            "use a newer phasegest", s->path, v, want);
    if (v == want)
        return 0;
    if (pg_store_begin(s, err) != 0)
        return -1;
    /* Re-read inside the write lock: another process may have migrated. */
    if (user_version(s, &v, err) != 0)
        goto fail;
    for (int i = v; i < want; i++) {
        if (pg_store_exec(s, pg_schema_migrations[i], err) != 0) {
            pg_err_prefix(err, "migration to schema version %d", i + 1);
            goto fail;
        }
        char sql[64];
        snprintf(sql, sizeof sql, "PRAGMA user_version = %d", i + 1);
        if (pg_store_exec(s, sql, err) != 0)
            goto fail;
    }
    return pg_store_commit(s, err);
fail:
    pg_store_rollback(s);
    return -1;
}

/* Writes the application_id of a new store, or of one made before stores
 * carried it. */
static int mark_ours(pg_store *s, pg_err *err)
{
    char sql[64];
    snprintf(sql, sizeof sql, "PRAGMA application_id = %d", PG_STORE_APPLICATION_ID);
    if (pg_store_begin(s, err) != 0)
        return -1;
    if (pg_store_exec(s, sql, err) != 0) {
        pg_store_rollback(s);
        return -1;
    }
    return pg_store_commit(s, err);
}

/* Why a store cannot be written, or NULL: the file (or, for the WAL's side
 * files, its folder) is not writable (permissions, a read-only mount). */
static const char *unwritable(const char *path, char *buf, size_t cap)
{
    if (access(path, W_OK) != 0 && errno != ENOENT) {
        snprintf(buf, cap, "%s", strerror(errno));
        return buf;
    }
    char *dir = strdup(path);
    if (!dir)
        return NULL;
    char *slash = strrchr(dir, '/');
    const char *d = slash ? (slash == dir ? "/" : (*slash = '\0', dir)) : ".";
    const char *out = NULL;
    if (access(d, W_OK) != 0) {
        snprintf(buf, cap, "its folder: %s", strerror(errno));
        out = buf;
    }
    free(dir);
    return out;
}

/* Reopens a read-only store as immutable: a WAL store on read-only media
 * (no -shm can be created) is otherwise unreadable. */
static int reopen_immutable(pg_store *s, const char *path)
{
    sqlite3_close_v2(s->db);
    s->db = NULL;
    size_t n = strlen(path);
    char *uri = malloc(3 * n + 32);
    if (!uri)
        return -1;
    char *o = uri + sprintf(uri, "file:");
    for (const char *c = path; *c; c++) /* percent-encode what URIs reserve */
        o += (*c == '%' || *c == '?' || *c == '#') ? sprintf(o, "%%%02X", (unsigned char)*c)
                                                   : (*o = *c, 1);
    sprintf(o, "?immutable=1");
    int rc = sqlite3_open_v2(uri, &s->db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI |
                             SQLITE_OPEN_NOMUTEX, NULL);
    free(uri);
    if (rc != SQLITE_OK)
        return -1;
    sqlite3_extended_result_codes(s->db, 1);
    return 0;
}

int pg_store_open(pg_store *s, const char *path, int flags, pg_err *err)
{
    memset(s, 0, sizeof *s);
    s->path = strdup(path);
    if (!s->path)
        return pg_err_fail(err, "out of memory");
    int oflags = (flags & PG_STORE_READONLY) ? SQLITE_OPEN_READONLY
                                             : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
    if (sqlite3_open_v2(path, &s->db, oflags | SQLITE_OPEN_NOMUTEX, NULL) != SQLITE_OK) {
        char why[160];
        if (!(flags & PG_STORE_READONLY) && access(path, F_OK) != 0 &&
            unwritable(path, why, sizeof why))
            pg_err_fail(err, "%s: cannot open store: cannot create it (%s)", path, why);
        else
            pg_err_fail(err, "%s: cannot open store: %s%s", path,
                    s->db ? sqlite3_errmsg(s->db) : "out of memory",
                    os_reason(s->db, why, sizeof why));
        pg_store_close(s);
        return -1;
    }
    sqlite3_extended_result_codes(s->db, 1);
    sqlite3_busy_timeout(s->db, BUSY_TIMEOUT_MS);
    /* A damaged or foreign file shows up on the first read. */
    int v;
    int rc = user_version(s, &v, err);
    int first = sqlite3_extended_errcode(s->db) & 0xff;
    if (rc != 0 && (first == SQLITE_CANTOPEN || first == SQLITE_READONLY)) {
        char why[160];
        if (!(flags & PG_STORE_READONLY) && unwritable(path, why, sizeof why)) {
            pg_err_fail(err, "%s: cannot write to the store: %s (stages need a writable store and "
                         "folder)", path, why);
            pg_store_close(s);
            return -1;
        }
        if ((flags & PG_STORE_READONLY) && reopen_immutable(s, path) == 0)
            rc = user_version(s, &v, err);
    }
    if (rc != 0) {
        char why[128];
        pg_err_fail(err, "%s: not a phasegest store (or damaged): %s%s", path, sqlite3_errmsg(s->db),
                os_reason(s->db, why, sizeof why));
        pg_store_close(s);
        return -1;
    }
    if (!(flags & PG_STORE_READONLY) && sqlite3_db_readonly(s->db, "main") == 1) {
        char why[160];
        pg_err_fail(err, "%s: cannot write to the store: %s (stages need a writable store and "
                     "folder)", path, unwritable(path, why, sizeof why) ? why : "opened read-only");
        goto fail;
    }
    int mark;
    if (check_owner(s, &mark, err) != 0)
        goto fail;
    if (pg_store_exec(s, "PRAGMA foreign_keys = ON", err) != 0)
        goto fail;
    if (!(flags & PG_STORE_READONLY)) {
        if (pg_store_exec(s, "PRAGMA journal_mode = WAL", err) != 0 ||
            pg_store_exec(s, "PRAGMA synchronous = NORMAL", err) != 0)
            goto fail;
        if (migrate(s, err) != 0)
            goto fail;
        if (mark && mark_ours(s, err) != 0)
            goto fail;
    } else {
        if (v > pg_store_schema_version()) {
            pg_err_fail(err, "%s: store has schema version %d, newer than this build knows (%d)",
                    path, v, pg_store_schema_version());
            goto fail;
        }
        if (v < pg_store_schema_version()) {
            pg_err_fail(err, "%s: store has schema version %d; open it read-write once to migrate",
                    path, v);
            goto fail;
        }
    }
    return 0;
fail:
    pg_store_close(s);
    return -1;
}

void pg_store_close(pg_store *s)
{
    if (!s)
        return;
    if (s->db) {
        if (s->in_tx)
            pg_store_rollback(s);
        sqlite3_close_v2(s->db);
    }
    free(s->path);
    memset(s, 0, sizeof *s);
}

int pg_store_begin(pg_store *s, pg_err *err)
{
    if (s->in_tx)
        return pg_err_fail(err, "%s: transaction already open", s->path);
    if (pg_store_exec(s, "BEGIN IMMEDIATE", err) != 0)
        return -1;
    s->in_tx = 1;
    return 0;
}

int pg_store_commit(pg_store *s, pg_err *err)
{
    if (!s->in_tx)
        return pg_err_fail(err, "%s: no transaction to commit", s->path);
    if (pg_store_exec(s, "COMMIT", err) != 0) {
        pg_store_rollback(s);
        return -1;
    }
    s->in_tx = 0;
    return 0;
}

void pg_store_rollback(pg_store *s)
{
    if (s->db && !sqlite3_get_autocommit(s->db))
        sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
    s->in_tx = 0;
}

/* ---- clips ---- */

static void bind_text_or_null(sqlite3_stmt *st, int i, const char *v)
{
    if (v && *v)
        sqlite3_bind_text(st, i, v, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(st, i);
}

int pg_store_clip_find(pg_store *s, const char *name, int64_t *id, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT id FROM clip WHERE name = ?", err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, name, -1, SQLITE_TRANSIENT);
    int rc = sqlite3_step(st);
    int out;
    if (rc == SQLITE_ROW) {
        *id = sqlite3_column_int64(st, 0);
        out = 0;
    } else if (rc == SQLITE_DONE) {
        out = 1;
    } else {
        out = pg_store_fail(s, err, "cannot look up clip");
    }
    sqlite3_finalize(st);
    return out;
}

int pg_store_clip_ensure(pg_store *s, const char *name, const char *session, const char *split,
                         const char *role, int64_t *id, pg_err *err)
{
    sqlite3_stmt *st;
    const char *sql =
        "INSERT INTO clip(name, session, split, role) VALUES (?1, ?2, ?3, ?4) "
        "ON CONFLICT(name) DO UPDATE SET session = coalesce(?2, session), "
        "split = coalesce(?3, split), role = coalesce(?4, role)";
    if (pg_store_prepare(s, &st, sql, err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, name, -1, SQLITE_TRANSIENT);
    bind_text_or_null(st, 2, session);
    bind_text_or_null(st, 3, split);
    bind_text_or_null(st, 4, role);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot register clip");
    if (pg_store_clip_find(s, name, id, err) != 0)
        return pg_err_fail(err, "%s: clip %s vanished after insert", s->path, name);
    return 0;
}

static void copy_col(sqlite3_stmt *st, int i, char *out, size_t cap)
{
    const unsigned char *t = sqlite3_column_text(st, i);
    snprintf(out, cap, "%s", t ? (const char *)t : "");
}

int pg_store_clip_get(pg_store *s, int64_t id, pg_clip_info *info, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT id, name, session, split, role, fps, frames, samples, sample_rate "
                         "FROM clip WHERE id = ?", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    int rc = sqlite3_step(st);
    if (rc != SQLITE_ROW) {
        sqlite3_finalize(st);
        if (rc == SQLITE_DONE)
            return pg_err_fail(err, "%s: no clip with id %lld", s->path, (long long)id);
        return pg_store_fail(s, err, "cannot read clip");
    }
    memset(info, 0, sizeof *info);
    info->id = sqlite3_column_int64(st, 0);
    copy_col(st, 1, info->name, sizeof info->name);
    copy_col(st, 2, info->session, sizeof info->session);
    copy_col(st, 3, info->split, sizeof info->split);
    copy_col(st, 4, info->role, sizeof info->role);
    info->fps = sqlite3_column_double(st, 5);
    info->frames = sqlite3_column_type(st, 6) == SQLITE_NULL ? -1 : sqlite3_column_int64(st, 6);
    info->samples = sqlite3_column_type(st, 7) == SQLITE_NULL ? -1 : sqlite3_column_int64(st, 7);
    info->sample_rate = sqlite3_column_int64(st, 8);
    sqlite3_finalize(st);
    return 0;
}

static int exec_bound(pg_store *s, const char *sql, int64_t id, double a, int64_t b,
                      pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, sql, err) != 0)
        return -1;
    sqlite3_bind_double(st, 1, a);
    sqlite3_bind_int64(st, 2, b);
    sqlite3_bind_int64(st, 3, id);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot update clip");
    return 0;
}

int pg_store_clip_set_motion(pg_store *s, int64_t id, double fps, int64_t frames, pg_err *err)
{
    return exec_bound(s, "UPDATE clip SET fps = ?1, frames = ?2 WHERE id = ?3", id, fps, frames,
                      err);
}

int pg_store_clip_set_audio(pg_store *s, int64_t id, int64_t samples, int64_t rate, pg_err *err)
{
    return exec_bound(s, "UPDATE clip SET sample_rate = ?1, samples = ?2 WHERE id = ?3", id,
                      (double)rate, samples, err);
}

int pg_store_clip_partner(pg_store *s, int64_t id, int64_t *partner, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT b.id FROM clip a JOIN clip b ON a.session = b.session "
                         "AND b.id != a.id WHERE a.id = ? ORDER BY b.role LIMIT 1", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    int rc = sqlite3_step(st);
    int out = 1;
    if (rc == SQLITE_ROW) {
        *partner = sqlite3_column_int64(st, 0);
        out = 0;
    } else if (rc != SQLITE_DONE) {
        out = pg_store_fail(s, err, "cannot look up partner clip");
    }
    sqlite3_finalize(st);
    return out;
}

int pg_store_source_put(pg_store *s, int64_t clip, const char *kind, const char *path,
                        const char *hash, int64_t bytes, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "INSERT OR REPLACE INTO clip_source(clip_id, kind, path, hash, bytes) "
                         "VALUES (?, ?, ?, ?, ?)", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_text(st, 2, kind, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, path, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 4, hash, -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 5, bytes);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot record source file");
    return 0;
}

int pg_store_source_get(pg_store *s, int64_t clip, const char *kind, char *path, size_t path_cap,
                        char hash[17], pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT path, hash FROM clip_source WHERE clip_id = ? AND kind = ?",
                         err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_text(st, 2, kind, -1, SQLITE_TRANSIENT);
    int rc = sqlite3_step(st);
    int out = 1;
    if (rc == SQLITE_ROW) {
        if (path)
            copy_col(st, 0, path, path_cap);
        if (hash)
            copy_col(st, 1, hash, 17);
        out = 0;
    } else if (rc != SQLITE_DONE) {
        out = pg_store_fail(s, err, "cannot read source file");
    }
    sqlite3_finalize(st);
    return out;
}

/* ---- features ---- */

int pg_store_put_matrix(pg_store *s, int64_t clip, const char *name, const pg_mat *m,
                        const pg_mat_labels *labels, const pg_feature_meta *meta, pg_err *err)
{
    if (!labels || labels->n != m->cols)
        return pg_err_fail(err, "feature %s: %zu labels for %zu columns", name,
                       labels ? labels->n : 0, m->cols);
    for (size_t i = 0; i < m->rows * m->cols; i++)
        if (!isfinite(m->data[i]))
            return pg_err_fail(err, "feature %s: non-finite value at row %zu column %zu", name,
                           i / m->cols, i % m->cols);
    char *lj;
    if (pg_json_from_labels(labels, &lj, err) != 0)
        return -1;
    size_t bytes = m->rows * m->cols * sizeof(float);
    char dh[17];
    pg_hash_hex(pg_hash64(m->data, bytes, 0), dh);
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "INSERT OR REPLACE INTO feature(clip_id, name, rows, cols, data, labels, "
                         "params, code_version, input_hash, data_hash, stage) "
                         "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", err) != 0) {
        free(lj);
        return -1;
    }
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_text(st, 2, name, -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 3, (sqlite3_int64)m->rows);
    sqlite3_bind_int64(st, 4, (sqlite3_int64)m->cols);
    /* A zero-length BLOB must not be bound from NULL (that is SQL NULL). */
    if (bytes)
        sqlite3_bind_blob64(st, 5, m->data, bytes, SQLITE_STATIC);
    else
        sqlite3_bind_zeroblob(st, 5, 0);
    sqlite3_bind_text(st, 6, lj, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 7, meta && meta->params_json ? meta->params_json : "{}", -1,
                      SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 8, meta && meta->code_version ? meta->code_version : "", -1,
                      SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 9, meta && meta->input_hash ? meta->input_hash : "", -1,
                      SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 10, dh, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 11, meta && meta->stage ? meta->stage : "", -1, SQLITE_TRANSIENT);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    free(lj);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot write feature");
    return 0;
}

int pg_store_get_matrix(pg_store *s, int64_t clip, const char *name, pg_mat *m,
                        pg_mat_labels *labels, pg_err *err)
{
    m->rows = m->cols = 0;
    m->data = NULL;
    if (labels) {
        labels->n = 0;
        labels->names = NULL;
    }
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT rows, cols, data, labels FROM feature WHERE clip_id = ? AND name = ?",
                         err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_text(st, 2, name, -1, SQLITE_TRANSIENT);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_DONE) {
        sqlite3_finalize(st);
        pg_err_fail(err, "%s: clip %lld has no feature '%s' (run its stage first)", s->path,
                (long long)clip, name);
        return 1;
    }
    if (rc != SQLITE_ROW) {
        sqlite3_finalize(st);
        return pg_store_fail(s, err, "cannot read feature");
    }
    sqlite3_int64 rows = sqlite3_column_int64(st, 0), cols = sqlite3_column_int64(st, 1);
    const void *blob = sqlite3_column_blob(st, 2);
    sqlite3_int64 bytes = sqlite3_column_bytes(st, 2);
    if (rows < 0 || cols < 0 || (cols && rows > (sqlite3_int64)(PG_MAT_MAX_BYTES / 4) / cols) ||
        bytes != rows * cols * (sqlite3_int64)sizeof(float)) {
        sqlite3_finalize(st);
        return pg_err_fail(err, "%s: feature '%s' of clip %lld is damaged: %lld x %lld with %lld bytes",
                       s->path, name, (long long)clip, (long long)rows, (long long)cols,
                       (long long)bytes);
    }
    if (pg_mat_init(m, (size_t)rows, (size_t)cols, err) != 0) {
        sqlite3_finalize(st);
        return -1;
    }
    if (bytes)
        memcpy(m->data, blob, (size_t)bytes);
    if (labels) {
        const unsigned char *lt = sqlite3_column_text(st, 3);
        if (pg_json_to_labels(lt ? (const char *)lt : "[]", labels, err) != 0 ||
            labels->n != (size_t)cols) {
            pg_mat_labels_free(labels);
            pg_mat_free(m);
            sqlite3_finalize(st);
            return pg_err_fail(err, "%s: feature '%s' of clip %lld has damaged labels", s->path, name,
                           (long long)clip);
        }
    }
    sqlite3_finalize(st);
    return 0;
}

int pg_store_delete_stage_features(pg_store *s, int64_t clip, const char *stage, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "DELETE FROM feature WHERE clip_id = ? AND stage = ?", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_text(st, 2, stage, -1, SQLITE_TRANSIENT);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot delete features");
    return 0;
}

/* ---- stage bookkeeping ---- */

int pg_store_stage_current(pg_store *s, int64_t clip, const char *stage, const char *key,
                           int *current, pg_err *err)
{
    *current = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT key = ? AND status = 'ok' FROM stage_run "
                         "WHERE clip_id = ? AND stage = ?", err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, key, -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 2, clip);
    sqlite3_bind_text(st, 3, stage, -1, SQLITE_TRANSIENT);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW)
        *current = sqlite3_column_int(st, 0);
    else if (rc != SQLITE_DONE) {
        sqlite3_finalize(st);
        return pg_store_fail(s, err, "cannot read stage state");
    }
    sqlite3_finalize(st);
    return 0;
}

int pg_store_stage_mark(pg_store *s, int64_t clip, const char *stage, const char *key,
                        const char *params_json, const char *code_version, const char *status,
                        const char *message, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "INSERT OR REPLACE INTO stage_run(clip_id, stage, key, params, "
                         "code_version, status, message) VALUES (?, ?, ?, ?, ?, ?, ?)", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_text(st, 2, stage, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, key, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 4, params_json ? params_json : "{}", -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 5, code_version ? code_version : "", -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 6, status, -1, SQLITE_TRANSIENT);
    if (message)
        sqlite3_bind_text(st, 7, message, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(st, 7);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot record stage run");
    return 0;
}
