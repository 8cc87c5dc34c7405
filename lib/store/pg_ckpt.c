/* pg_ckpt: see pg_ckpt.h. */
#include "store/pg_ckpt.h"
#include "util/pg_json.h"

#include <assert.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

size_t pg_tensor_numel(const pg_tensor *t)
{
    size_t n = 1;
    for (int i = 0; i < t->ndim; i++)
        n *= t->shape[i];
    return n;
}

pg_tensor *pg_tensor_push(pg_tensor *t, char *names, size_t name_cap, size_t *n, size_t cap,
                          const char *prefix, const char *name)
{
    assert(*n < cap);
    char *dst = names + *n * name_cap;
    snprintf(dst, name_cap, "%s%s", prefix, name);
    pg_tensor *v = &t[(*n)++];
    v->name = dst;
    return v;
}

void pg_ckpt_u64_put(unsigned char *p, uint64_t v)
{
    for (int i = 0; i < 8; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

uint64_t pg_ckpt_u64_get(const unsigned char *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++)
        v |= (uint64_t)p[i] << (8 * i);
    return v;
}

void pg_ckpt_state_head_put(unsigned char *out, const char *magic, int version,
                            const pg_ckpt_state_head *h)
{
    memcpy(out, magic, 7);
    out[7] = (unsigned char)version;
    for (int i = 0; i < 4; i++)
        pg_ckpt_u64_put(out + 8 + 8 * i, h->rng[i]);
    pg_ckpt_u64_put(out + 40, (uint64_t)h->adam_t);
    uint64_t bits;
    memcpy(&bits, &h->best_val, sizeof bits);
    pg_ckpt_u64_put(out + 48, bits);
    pg_ckpt_u64_put(out + 56, (uint64_t)(uint32_t)h->best_epoch |
                                  (uint64_t)(uint32_t)h->bad_epochs << 32);
}

int pg_ckpt_state_head_get(const unsigned char *in, const char *magic, int version,
                           const char *kind, pg_ckpt_state_head *h, pg_err *err)
{
    if (memcmp(in, magic, 7) != 0)
        return pg_fail(err, "checkpoint: the trainer state is not a %s trainer's", kind);
    if (in[7] != version)
        return pg_fail(err, "checkpoint: trainer state version %d (this build reads %d)", in[7],
                       version);
    for (int i = 0; i < 4; i++)
        h->rng[i] = pg_ckpt_u64_get(in + 8 + 8 * i);
    h->adam_t = (int64_t)pg_ckpt_u64_get(in + 40);
    uint64_t bits = pg_ckpt_u64_get(in + 48), eb = pg_ckpt_u64_get(in + 56);
    memcpy(&h->best_val, &bits, sizeof bits);
    h->best_epoch = (int32_t)(uint32_t)eb;
    h->bad_epochs = (int32_t)(uint32_t)(eb >> 32);
    /* what no trainer writes: an all-zero generator state, negative counts */
    if ((h->rng[0] | h->rng[1] | h->rng[2] | h->rng[3]) == 0 || h->adam_t < 0 ||
        h->best_epoch < 0 || h->bad_epochs < 0)
        return pg_fail(err, "checkpoint: the trainer state is damaged");
    return 0;
}

int pg_model_config_int(const char *json, const char *key, int *v, pg_err *err)
{
    char buf[64], *end;
    if (pg_json_get(json, key, buf, sizeof buf) != 0)
        return pg_fail(err, "model configuration: no '%s'", key);
    errno = 0;
    long x = strtol(buf, &end, 10);
    if (*end || end == buf || errno || x < 1 || x > 1000000)
        return pg_fail(err, "model configuration: '%s' is '%s' (expected a positive integer)", key,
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

static void shape_json(const pg_tensor *t, char *out, size_t cap)
{
    size_t n = (size_t)snprintf(out, cap, "[");
    for (int i = 0; i < t->ndim && n < cap; i++)
        n += (size_t)snprintf(out + n, cap - n, "%s%zu", i ? "," : "", t->shape[i]);
    if (n < cap)
        snprintf(out + n, cap - n, "]");
}

int pg_model_create(pg_store *s, const char *name, const char *kind, const char *config_json,
                    int64_t parent_id, int64_t *id, pg_err *err)
{
    pg_model_info tmp;
    int rc = pg_model_find(s, name, &tmp, err);
    if (rc == 0) {
        pg_model_info_free(&tmp);
        return pg_fail(err, "%s: a model named '%s' exists already (use --resume, or another name)",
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
        return pg_fail(err, "%s: out of memory", s->path);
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
        pg_fail(err, "%s: no model named '%s'", s->path, name);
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
        rc = pg_fail(err, "%s: no model with id %lld", s->path, (long long)id);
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
        return pg_fail(err, "model '%s' is the parent of model '%s' (--init-from) and cannot be "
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

static void bind_nan_null(sqlite3_stmt *st, int i, double v)
{
    if (isnan(v))
        sqlite3_bind_null(st, i);
    else
        sqlite3_bind_double(st, i, v);
}

int pg_ckpt_save(pg_store *s, int64_t model, int epoch, const char *status,
                 const pg_tensor *tensors, size_t n, const void *rng_state, size_t rng_bytes,
                 const pg_train_log *log, pg_err *err)
{
    if (pg_store_begin(s, err) != 0)
        return -1;
    sqlite3_stmt *st = NULL;
    if (pg_store_prepare(s, &st,
                         "INSERT OR REPLACE INTO model_tensor(model_id, name, shape, data) "
                         "VALUES (?, ?, ?, ?)", err) != 0)
        goto fail;
    for (size_t i = 0; i < n; i++) {
        const pg_tensor *t = &tensors[i];
        size_t numel = pg_tensor_numel(t);
        for (size_t k = 0; k < numel; k++)
            if (!isfinite(t->data[k])) {
                pg_fail(err, "checkpoint of epoch %d: tensor %s has a non-finite value at %zu "
                             "(training diverged?)", epoch, t->name, k);
                goto fail;
            }
        char shape[96];
        shape_json(t, shape, sizeof shape);
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, model);
        sqlite3_bind_text(st, 2, t->name, -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(st, 3, shape, -1, SQLITE_TRANSIENT);
        if (numel)
            sqlite3_bind_blob64(st, 4, t->data, numel * sizeof(float), SQLITE_STATIC);
        else
            sqlite3_bind_zeroblob(st, 4, 0);
        if (sqlite3_step(st) != SQLITE_DONE) {
            pg_store_fail(s, err, "cannot write tensor");
            goto fail;
        }
    }
    sqlite3_finalize(st);
    st = NULL;
    if (pg_store_prepare(s, &st,
                         "UPDATE model SET epoch = ?, status = ?, rng_state = ?, "
                         "updated_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') WHERE id = ?", err) != 0)
        goto fail;
    sqlite3_bind_int(st, 1, epoch);
    sqlite3_bind_text(st, 2, status ? status : "training", -1, SQLITE_TRANSIENT);
    if (rng_state && rng_bytes)
        sqlite3_bind_blob(st, 3, rng_state, (int)rng_bytes, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(st, 3);
    sqlite3_bind_int64(st, 4, model);
    if (sqlite3_step(st) != SQLITE_DONE || sqlite3_changes(s->db) != 1) {
        pg_fail(err, "%s: cannot update model %lld", s->path, (long long)model);
        goto fail;
    }
    sqlite3_finalize(st);
    st = NULL;
    if (log) {
        if (pg_store_prepare(s, &st,
                             "INSERT OR REPLACE INTO train_log(model_id, epoch, train_loss, val_loss, "
                             "lr, extra) VALUES (?, ?, ?, ?, ?, ?)", err) != 0)
            goto fail;
        sqlite3_bind_int64(st, 1, model);
        sqlite3_bind_int(st, 2, log->epoch);
        bind_nan_null(st, 3, log->train_loss);
        bind_nan_null(st, 4, log->val_loss);
        bind_nan_null(st, 5, log->lr);
        if (log->extra_json)
            sqlite3_bind_text(st, 6, log->extra_json, -1, SQLITE_TRANSIENT);
        else
            sqlite3_bind_null(st, 6);
        if (sqlite3_step(st) != SQLITE_DONE) {
            pg_store_fail(s, err, "cannot write training log");
            goto fail;
        }
        sqlite3_finalize(st);
        st = NULL;
    }
    return pg_store_commit(s, err);
fail:
    sqlite3_finalize(st);
    pg_store_rollback(s);
    return -1;
}

static int load_one(pg_store *s, sqlite3_stmt *st, int64_t model, const pg_tensor *t, int required,
                    pg_err *err)
{
    sqlite3_reset(st);
    sqlite3_bind_int64(st, 1, model);
    sqlite3_bind_text(st, 2, t->name, -1, SQLITE_TRANSIENT);
    int r = sqlite3_step(st);
    if (r == SQLITE_DONE)
        return required ? pg_fail(err, "%s: model %lld has no tensor '%s'", s->path,
                                  (long long)model, t->name)
                        : 1;
    if (r != SQLITE_ROW)
        return pg_store_fail(s, err, "cannot read tensor");
    char want[96];
    shape_json(t, want, sizeof want);
    const char *have = (const char *)sqlite3_column_text(st, 0);
    size_t bytes = (size_t)sqlite3_column_bytes(st, 1);
    size_t numel = pg_tensor_numel(t);
    if (!have || strcmp(have, want) != 0 || bytes != numel * sizeof(float))
        return pg_fail(err, "%s: tensor '%s' of model %lld has shape %s, this model needs %s",
                       s->path, t->name, (long long)model, have ? have : "?", want);
    if (numel)
        memcpy(t->data, sqlite3_column_blob(st, 1), bytes);
    return 0;
}

int pg_ckpt_load(pg_store *s, int64_t model, const pg_tensor *tensors, size_t n, void *rng_state,
                 size_t rng_bytes, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT shape, data FROM model_tensor WHERE model_id = ? AND name = ?",
                         err) != 0)
        return -1;
    int rc = 0;
    for (size_t i = 0; i < n && rc == 0; i++)
        rc = load_one(s, st, model, &tensors[i], 1, err);
    sqlite3_finalize(st);
    if (rc != 0 || !rng_state)
        return rc;
    if (pg_store_prepare(s, &st, "SELECT rng_state FROM model WHERE id = ?", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, model);
    if (sqlite3_step(st) != SQLITE_ROW || (size_t)sqlite3_column_bytes(st, 0) != rng_bytes)
        rc = pg_fail(err, "%s: model %lld has no RNG state of %zu bytes", s->path,
                     (long long)model, rng_bytes);
    else
        memcpy(rng_state, sqlite3_column_blob(st, 0), rng_bytes);
    sqlite3_finalize(st);
    return rc;
}

int pg_ckpt_load_prefix(pg_store *s, int64_t model, const pg_tensor *tensors, size_t n,
                        const char *prefix, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT shape, data FROM model_tensor WHERE model_id = ? AND name = ?",
                         err) != 0)
        return -1;
    int rc = 0;
    size_t pl = strlen(prefix);
    for (size_t i = 0; i < n && rc == 0; i++)
        if (strncmp(tensors[i].name, prefix, pl) == 0)
            rc = load_one(s, st, model, &tensors[i], 1, err);
    sqlite3_finalize(st);
    return rc;
}

int pg_ckpt_log(pg_store *s, int64_t model, pg_train_log **rows, size_t *n, pg_err *err)
{
    *rows = NULL;
    *n = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT epoch, train_loss, val_loss, lr FROM train_log WHERE model_id = ? "
                         "ORDER BY epoch", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, model);
    size_t cap = 0;
    int r;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? cap * 2 : 64;
            pg_train_log *nr = realloc(*rows, cap * sizeof *nr);
            if (!nr) {
                sqlite3_finalize(st);
                free(*rows);
                *rows = NULL;
                return pg_fail(err, "out of memory");
            }
            *rows = nr;
        }
        pg_train_log *l = &(*rows)[(*n)++];
        l->epoch = sqlite3_column_int(st, 0);
        l->train_loss = sqlite3_column_type(st, 1) == SQLITE_NULL ? NAN : sqlite3_column_double(st, 1);
        l->val_loss = sqlite3_column_type(st, 2) == SQLITE_NULL ? NAN : sqlite3_column_double(st, 2);
        l->lr = sqlite3_column_type(st, 3) == SQLITE_NULL ? NAN : sqlite3_column_double(st, 3);
        l->extra_json = NULL;
    }
    sqlite3_finalize(st);
    if (r != SQLITE_DONE) {
        free(*rows);
        *rows = NULL;
        *n = 0;
        return pg_store_fail(s, err, "cannot read training log");
    }
    return 0;
}
