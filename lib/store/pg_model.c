/* pg_model: see pg_model.h. */
#include "store/pg_store_sql.h"
#include "store/pg_model.h"
#include "util/pg_json.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int pg_model_config_int(const char *json, const char *key, int *v, pg_err *err)
{
    char buf[64], *end;
    if (pg_json_get(json, key, buf, sizeof buf) != 0)
        return pg_err_fail(err, "model configuration: no '%s'", key);
    errno = 0;
    long x = strtol(buf, &end, 10);
    if (*end || end == buf || errno || x < 1 || x > 1000000)
        return pg_err_fail(err, "model configuration: '%s' is '%s' (expected a positive integer)", key,
                       buf);
    *v = (int)x;
    return 0;
}

void pg_model_info_free(pg_model_info *m)
{
    if (!m)
        return;
    free(m->config_json);
    m->config_json = NULL;
}

int pg_model_create(pg_store *s, const char *name, const char *kind, const char *config_json,
                    int64_t parent_id, int64_t *id, pg_err *err)
{
    pg_model_info tmp;
    int rc = pg_model_find(s, name, &tmp, err);
    if (rc == 0) {
        pg_model_info_free(&tmp);
        return pg_err_fail(err, "%s: a model named '%s' exists already (use --resume, or another name)",
                       s->path, name);
    }
    if (rc < 0)
        return -1;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "INSERT INTO model(name, kind, config, parent_id) VALUES (?, ?, ?, ?)",
                         err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, name, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 2, kind, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, config_json ? config_json : "{}", -1, SQLITE_TRANSIENT);
    if (parent_id > 0)
        sqlite3_bind_int64(st, 4, parent_id);
    else
        sqlite3_bind_null(st, 4);
    int r = sqlite3_step(st);
    sqlite3_finalize(st);
    if (r != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot create model");
    *id = sqlite3_last_insert_rowid(s->db);
    return 0;
}

static int read_info(pg_store *s, sqlite3_stmt *st, pg_model_info *info, pg_err *err)
{
    memset(info, 0, sizeof *info);
    info->id = sqlite3_column_int64(st, 0);
    snprintf(info->name, sizeof info->name, "%s", (const char *)sqlite3_column_text(st, 1));
    snprintf(info->kind, sizeof info->kind, "%s", (const char *)sqlite3_column_text(st, 2));
    const unsigned char *cfg = sqlite3_column_text(st, 3);
    info->config_json = strdup(cfg ? (const char *)cfg : "{}");
    info->parent_id = sqlite3_column_type(st, 4) == SQLITE_NULL ? 0 : sqlite3_column_int64(st, 4);
    info->epoch = sqlite3_column_int(st, 5);
    snprintf(info->status, sizeof info->status, "%s", (const char *)sqlite3_column_text(st, 6));
    if (!info->config_json)
        return pg_err_fail(err, "%s: out of memory", s->path);
    return 0;
}

#define MODEL_COLS "id, name, kind, config, parent_id, epoch, status"

int pg_model_find(pg_store *s, const char *name, pg_model_info *info, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT " MODEL_COLS " FROM model WHERE name = ?", err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, name, -1, SQLITE_TRANSIENT);
    int r = sqlite3_step(st), rc;
    if (r == SQLITE_ROW)
        rc = read_info(s, st, info, err);
    else if (r == SQLITE_DONE) {
        pg_err_fail(err, "%s: no model named '%s'", s->path, name);
        rc = 1;
    }
    else
        rc = pg_store_fail(s, err, "cannot look up model");
    sqlite3_finalize(st);
    return rc;
}

int pg_model_get(pg_store *s, int64_t id, pg_model_info *info, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT " MODEL_COLS " FROM model WHERE id = ?", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    int r = sqlite3_step(st), rc;
    if (r == SQLITE_ROW)
        rc = read_info(s, st, info, err);
    else if (r == SQLITE_DONE)
        rc = pg_err_fail(err, "%s: no model with id %lld", s->path, (long long)id);
    else
        rc = pg_store_fail(s, err, "cannot read model");
    sqlite3_finalize(st);
    return rc;
}

int pg_model_set_config(pg_store *s, int64_t id, const char *config_json, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "UPDATE model SET config = ? WHERE id = ?", err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, config_json, -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 2, id);
    int ok = sqlite3_step(st) == SQLITE_DONE;
    sqlite3_finalize(st);
    return ok ? 0 : pg_store_fail(s, err, "cannot update the model's configuration");
}

int pg_model_set_provenance(pg_store *s, int64_t id, const char *json, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "UPDATE model SET provenance = ? WHERE id = ?", err) != 0)
        return -1;
    sqlite3_bind_text(st, 1, json, -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 2, id);
    int ok = sqlite3_step(st) == SQLITE_DONE;
    sqlite3_finalize(st);
    return ok ? 0 : pg_store_fail(s, err, "cannot record the model's provenance");
}

int pg_model_state(pg_store *s, int64_t id, void *buf, size_t bytes, int *got, pg_err *err)
{
    *got = 0;
    sqlite3_stmt *q;
    if (pg_store_prepare(s, &q, "SELECT rng_state FROM model WHERE id = ?", err) != 0)
        return -1;
    sqlite3_bind_int64(q, 1, id);
    if (sqlite3_step(q) == SQLITE_ROW && sqlite3_column_bytes(q, 0) == (int)bytes) {
        memcpy(buf, sqlite3_column_blob(q, 0), bytes);
        *got = 1;
    }
    sqlite3_finalize(q);
    return 0;
}

/* 1 and the first child's name when some model names id as its parent. */
static int model_child(pg_store *s, int64_t id, char *child, size_t cap, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT name FROM model WHERE parent_id = ? ORDER BY id LIMIT 1",
                         err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    int r = sqlite3_step(st), rc = 0;
    if (r == SQLITE_ROW) {
        snprintf(child, cap, "%s", (const char *)sqlite3_column_text(st, 0));
        rc = 1;
    } else if (r != SQLITE_DONE) {
        rc = pg_store_fail(s, err, "cannot look up models");
    }
    sqlite3_finalize(st);
    return rc;
}

int pg_model_delete(pg_store *s, const pg_model_info *info, pg_err *err)
{
    char child[256];
    int r = model_child(s, info->id, child, sizeof child, err);
    if (r < 0)
        return -1;
    if (r == 1)
        return pg_err_fail(err, "model '%s' is the parent of model '%s' (--init-from) and cannot be "
                            "replaced; train under another --name", info->name, child);
    if (pg_store_begin(s, err) != 0)
        return -1;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "DELETE FROM model WHERE id = ?", err) != 0) {
        pg_store_rollback(s);
        return -1;
    }
    sqlite3_bind_int64(st, 1, info->id);
    int ok = sqlite3_step(st) == SQLITE_DONE;
    sqlite3_finalize(st);
    if (!ok) {
        pg_store_fail(s, err, "cannot delete the old model");
        pg_store_rollback(s);
        return -1;
    }
    return pg_store_commit(s, err);
}
