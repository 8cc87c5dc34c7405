/* pg_stage: see pg_stage.h. */
#include "store/pg_store_sql.h"
#include "store/pg_stage.h"
#include "store/pg_stage_run_store.h"
#include "util/pg_hash.h"

#include <stdlib.h>
#include <string.h>

void pg_stage_key(char out[17], const char *const *parts, size_t nparts)
{
    uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (size_t i = 0; i < nparts; i++) {
        const char *p = parts[i] ? parts[i] : "";
        /* Chain: each part is hashed with the running hash as the seed, so
         * ("ab","c") and ("a","bc") differ. */
        h = pg_hash64(p, strlen(p), h) ^ (uint64_t)(i + 1);
    }
    pg_hash_hex(h, out);
}

int pg_stage_init(pg_stage *st, pg_store *s, int64_t clip, const char *name,
                  const char *code_version, const char *params_json,
                  const char *const *input_hashes, size_t ninputs, int force, pg_err *err)
{
    memset(st, 0, sizeof *st);
    st->store = s;
    st->clip = clip;
    st->name = name;
    st->code_version = code_version;
    st->params_json = strdup(params_json ? params_json : "{}");
    if (!st->params_json)
        return pg_err_fail(err, "out of memory");
    size_t n = ninputs + 3;
    const char **parts = calloc(n, sizeof *parts);
    if (!parts) {
        pg_stage_free(st);
        return pg_err_fail(err, "out of memory");
    }
    parts[0] = name;
    parts[1] = code_version;
    parts[2] = st->params_json;
    for (size_t i = 0; i < ninputs; i++)
        parts[3 + i] = input_hashes[i];
    pg_stage_key(st->key, parts, n);
    free(parts);
    if (!force) {
        if (pg_store_stage_current(s, clip, name, st->key, &st->up_to_date, err) != 0) {
            pg_stage_free(st);
            return -1;
        }
    }
    return 0;
}

void pg_stage_free(pg_stage *st)
{
    if (!st)
        return;
    free(st->params_json);
    st->params_json = NULL;
    free(st->defaults_json);
    st->defaults_json = NULL;
    free(st->new_name);
    free(st->new_session);
    free(st->new_split);
    free(st->new_role);
    st->new_name = st->new_session = st->new_split = st->new_role = NULL;
    free(st->provenance_json);
    st->provenance_json = NULL;
}

static int dup_opt(char **out, const char *v)
{
    *out = NULL;
    if (!v || !*v)
        return 0;
    *out = strdup(v);
    return *out ? 0 : -1;
}

int pg_stage_defer_clip(pg_stage *st, const char *name, const char *session, const char *split,
                        const char *role, pg_err *err)
{
    free(st->new_name);
    free(st->new_session);
    free(st->new_split);
    free(st->new_role);
    if (dup_opt(&st->new_name, name) || dup_opt(&st->new_session, session) ||
        dup_opt(&st->new_split, split) || dup_opt(&st->new_role, role) || !st->new_name)
        return pg_err_fail(err, "out of memory");
    return 0;
}

/* Inside the open transaction: the deferred clip, if any, gets its row. */
static int create_deferred(pg_stage *st, pg_err *err)
{
    if (st->clip != 0 || !st->new_name)
        return 0;
    if (pg_store_clip_ensure(st->store, st->new_name, st->new_session, st->new_split, st->new_role,
                             &st->clip, err) != 0)
        return -1;
    st->clip_is_new = 1;
    return 0;
}

int pg_stage_set_defaults(pg_stage *st, const char *defaults_json, pg_err *err)
{
    free(st->defaults_json);
    st->defaults_json = strdup(defaults_json);
    return st->defaults_json ? 0 : pg_err_fail(err, "out of memory");
}

int pg_stage_set_provenance(pg_stage *st, const char *json, pg_err *err)
{
    free(st->provenance_json);
    st->provenance_json = strdup(json);
    return st->provenance_json ? 0 : pg_err_fail(err, "out of memory");
}

/* After pg_store_stage_mark, in its transaction. */
static int write_provenance(pg_stage *st, pg_err *err)
{
    if (!st->provenance_json)
        return 0;
    return pg_stage_run_store_set_provenance(st->store, st->clip, st->name, st->provenance_json,
                                             err);
}

static int write_defaults(pg_stage *st, pg_err *err)
{
    if (!st->defaults_json)
        return 0;
    sqlite3_stmt *q;
    if (pg_store_prepare(st->store, &q,
                         "INSERT OR REPLACE INTO stage_defaults(stage, code_version, params) "
                         "VALUES (?, ?, ?)", err) != 0)
        return -1;
    sqlite3_bind_text(q, 1, st->name, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(q, 2, st->code_version, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(q, 3, st->defaults_json, -1, SQLITE_TRANSIENT);
    int rc = sqlite3_step(q);
    sqlite3_finalize(q);
    return rc == SQLITE_DONE ? 0 : pg_store_fail(st->store, err, "cannot record stage defaults");
}

int pg_stage_write_begin(pg_stage *st, pg_err *err)
{
    if (pg_store_begin(st->store, err) != 0)
        return -1;
    if (create_deferred(st, err) != 0 ||
        pg_store_delete_stage_features(st->store, st->clip, st->name, err) != 0) {
        pg_store_rollback(st->store);
        return -1;
    }
    return 0;
}

int pg_stage_write_commit(pg_stage *st, pg_err *err)
{
    if (write_defaults(st, err) != 0 ||
        pg_store_stage_mark(st->store, st->clip, st->name, st->key, st->params_json,
                            st->code_version, "ok", NULL, err) != 0 ||
        write_provenance(st, err) != 0) {
        pg_store_rollback(st->store);
        return -1;
    }
    return pg_store_commit(st->store, err);
}

void pg_stage_abort(pg_stage *st, int record_failure, const char *message)
{
    pg_store_rollback(st->store);
    if (st->clip_is_new) { /* its row went with the rollback */
        st->clip = 0;
        st->clip_is_new = 0;
    }
    if (!record_failure)
        return;
    pg_err e;
    if (pg_store_begin(st->store, &e) != 0)
        return;
    if (create_deferred(st, &e) != 0 || pg_store_stage_mark(st->store, st->clip, st->name, st->key, st->params_json,
                            st->code_version, "failed", message, &e) != 0 ||
        write_provenance(st, &e) != 0 || pg_store_commit(st->store, &e) != 0)
        pg_store_rollback(st->store);
}

pg_feature_meta pg_stage_meta(const pg_stage *st)
{
    pg_feature_meta m = {st->name, st->params_json, st->code_version, st->key};
    return m;
}
