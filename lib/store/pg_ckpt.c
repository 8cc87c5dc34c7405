/* pg_ckpt: see pg_ckpt.h. */
#include "store/pg_store_sql.h"
#include "store/pg_ckpt.h"
#include "util/pg_json.h"

#include <assert.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

size_t pg_ckpt_tensor_numel(const pg_tensor *t)
{
    size_t n = 1;
    for (int i = 0; i < t->ndim; i++)
        n *= t->shape[i];
    return n;
}

pg_tensor *pg_ckpt_tensor_push(pg_tensor *t, char *names, size_t name_cap, size_t *n, size_t cap,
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
        return pg_err_fail(err, "checkpoint: the trainer state is not a %s trainer's", kind);
    if (in[7] != version)
        return pg_err_fail(err, "checkpoint: trainer state version %d (this build reads %d)", in[7],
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
        return pg_err_fail(err, "checkpoint: the trainer state is damaged");
    return 0;
}

static void shape_json(const pg_tensor *t, char *out, size_t cap)
{
    size_t n = (size_t)snprintf(out, cap, "[");
    for (int i = 0; i < t->ndim && n < cap; i++)
        n += (size_t)snprintf(out + n, cap - n, "%s%zu", i ? "," : "", t->shape[i]);
    if (n < cap)
        snprintf(out + n, cap - n, "]");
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
        size_t numel = pg_ckpt_tensor_numel(t);
        for (size_t k = 0; k < numel; k++)
            if (!isfinite(t->data[k])) {
                pg_err_fail(err, "checkpoint of epoch %d: tensor %s has a non-finite value at %zu "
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
        pg_err_fail(err, "%s: cannot update model %lld", s->path, (long long)model);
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
        if (log->provenance_json && pg_model_set_provenance(s, model, log->provenance_json, err) != 0)
            goto fail;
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
        return required ? pg_err_fail(err, "%s: model %lld has no tensor '%s'", s->path,
                                  (long long)model, t->name)
                        : 1;
    if (r != SQLITE_ROW)
        return pg_store_fail(s, err, "cannot read tensor");
    char want[96];
    shape_json(t, want, sizeof want);
    const char *have = (const char *)sqlite3_column_text(st, 0);
    size_t bytes = (size_t)sqlite3_column_bytes(st, 1);
    size_t numel = pg_ckpt_tensor_numel(t);
    if (!have || strcmp(have, want) != 0 || bytes != numel * sizeof(float))
        return pg_err_fail(err, "%s: tensor '%s' of model %lld has shape %s, this model needs %s",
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
        rc = pg_err_fail(err, "%s: model %lld has no RNG state of %zu bytes", s->path,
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
                return pg_err_fail(err, "out of memory");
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
