/* pg_moe_store: see pg_moe_store.h. */
#include "store/pg_moe_store.h"
#include "store/pg_store_sql.h"
#include "util/pg_hash.h"
#include "util/pg_json.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The stage that makes a feature, for messages. */
static const char *stage_hint(const char *f)
{
    if (!strcmp(f, "mfcc") || !strcmp(f, "onset"))
        return "run the audio stage (pg-audio)";
    if (!strcmp(f, "glove"))
        return "run the text stage (pg-text)";
    if (!strcmp(f, "codes"))
        return "run the codes stage (pg-codes), or leave it out of --control, e.g. "
               "--control mfcc,glove";
    if (!strncmp(f, "phase", 5))
        return "run the phases stage (pg-pae phases)";
    return "run the motion stage (pg-motion)";
}

static int feature_get(pg_store *s, int64_t id, const char *clip, const char *name, pg_mat *m,
                       uint64_t *key, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT data_hash FROM feature WHERE clip_id = ? AND name = ?",
                         err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_text(st, 2, name, -1, SQLITE_TRANSIENT);
    int r = sqlite3_step(st);
    char h[32] = "";
    if (r == SQLITE_ROW && sqlite3_column_text(st, 0))
        snprintf(h, sizeof h, "%s", (const char *)sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
    if (r == SQLITE_DONE)
        return pg_err_fail(err, "clip %s has no feature '%s' (%s)", clip, name, stage_hint(name));
    if (r != SQLITE_ROW)
        return pg_store_fail(s, err, "cannot read a feature");
    *key = pg_hash64(name, strlen(name) + 1, *key);
    *key = pg_hash64(h, strlen(h), *key);
    return pg_store_get_matrix(s, id, name, m, NULL, err) == 0 ? 0 : -1;
}

/* Concatenates mats[0..n-1] column-wise into *out ([rows][sum cols]),
 * zero-padding each to `rows`. */
static float *concat(const pg_mat *mats, int n, size_t rows, int *cols)
{
    size_t C = 0;
    for (int k = 0; k < n; k++)
        C += mats[k].cols;
    *cols = (int)C;
    size_t nv = rows * C;
    float *out = calloc(nv ? nv : 1, sizeof *out);
    if (!out)
        return NULL;
    size_t c0 = 0;
    for (int k = 0; k < n; k++) {
        for (size_t r = 0; r < mats[k].rows && r < rows; r++)
            memcpy(out + r * C + c0, pg_mat_row(&mats[k], r), mats[k].cols * sizeof(float));
        c0 += mats[k].cols;
    }
    return out;
}

int pg_moe_store_clip_load(pg_moe_clip *c, pg_store *s, int64_t id, const pg_moe_features *f,
                           int with_motion, pg_err *err)
{
    memset(c, 0, sizeof *c);
    c->id = id;
    pg_clip_info ci;
    if (pg_store_clip_get(s, id, &ci, err) != 0)
        return -1;
    snprintf(c->name, sizeof c->name, "%s", ci.name);
    pg_mat mats[PG_MOE_MAX_FEATURES + 2];
    memset(mats, 0, sizeof mats);
    int rc = -1, nm = 0;
    uint64_t key = 0x6d6f65636c6970ull;
    /* control: padded to the longest */
    size_t rows = 0;
    for (int k = 0; k < f->ncontrol; k++, nm++) {
        if (feature_get(s, id, c->name, f->control[k], &mats[k], &key, err) != 0)
            goto out;
        rows = mats[k].rows > rows ? mats[k].rows : rows;
    }
    if (rows == 0) {
        pg_err_fail(err, "clip %s: its control features have no rows", c->name);
        goto out;
    }
    c->crows = rows;
    if (!(c->control = concat(mats, f->ncontrol, rows, &c->Cc)))
        goto oom;
    for (int k = 0; k < nm; k++)
        pg_mat_free(&mats[k]);
    nm = 0;
    if (with_motion) {
        size_t T = 0;
        for (int k = 0; k < f->nstate; k++, nm++) {
            if (feature_get(s, id, c->name, f->state[k], &mats[k], &key, err) != 0)
                goto out;
            if (k == 0)
                T = mats[0].rows;
            else if (mats[k].rows != T) {
                pg_err_fail(err, "clip %s: state feature '%s' has %zu rows, '%s' %zu", c->name,
                        f->state[k], mats[k].rows, f->state[0], T);
                nm++;
                goto out;
            }
        }
        if (T == 0) {
            pg_err_fail(err, "clip %s: its state features have no rows", c->name);
            goto out;
        }
        char vel[PG_MOE_NAME_MAX + 8];
        snprintf(vel, sizeof vel, "%s_vel", f->phase);
        if (feature_get(s, id, c->name, f->phase, &mats[nm], &key, err) != 0)
            goto out;
        nm++;
        if (feature_get(s, id, c->name, vel, &mats[nm], &key, err) != 0)
            goto out;
        nm++;
        const pg_mat *ph = &mats[nm - 2], *pv = &mats[nm - 1];
        if (ph->rows != T || pv->rows != T || ph->cols != pv->cols || ph->cols == 0) {
            pg_err_fail(err, "clip %s: '%s' is %zu x %zu and '%s' %zu x %zu; the state has %zu rows "
                         "(run the phases stage again after the motion stage)", c->name,
                    f->phase, ph->rows, ph->cols, vel, pv->rows, pv->cols, T);
            goto out;
        }
        c->frames = T;
        c->P = (int)ph->cols;
        if (!(c->state = concat(mats, f->nstate, T, &c->S)))
            goto oom;
        c->phase = malloc(T * ph->cols * sizeof(float));
        c->phase_vel = malloc(T * pv->cols * sizeof(float));
        if (!c->phase || !c->phase_vel)
            goto oom;
        memcpy(c->phase, ph->data, T * ph->cols * sizeof(float));
        memcpy(c->phase_vel, pv->data, T * pv->cols * sizeof(float));
    }
    c->key = key;
    rc = 0;
    goto out;
oom:
    pg_err_fail(err, "out of memory loading clip %s", c->name);
out:
    for (int k = 0; k < nm; k++)
        pg_mat_free(&mats[k]);
    if (rc != 0)
        pg_moe_data_clip_free(c);
    return rc;
}

int pg_moe_store_split_load(pg_store *s, const char *split, const pg_moe_features *f,
                            pg_moe_set *set, uint64_t *key_out, size_t *skipped, pg_err *e)
{
    *skipped = 0;
    *key_out = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT c.id, c.name, EXISTS (SELECT 1 FROM feature f WHERE f.clip_id = c.id "
                         "AND f.name = ?2) FROM clip c WHERE c.split = ?1 AND c.role = 'main-agent' "
                         "ORDER BY c.name", e) != 0)
        return -1;
    sqlite3_bind_text(st, 1, split, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 2, f->state[0], -1, SQLITE_TRANSIENT);
    int r, rc = 0;
    uint64_t key = 0x6d6f6573706cull;
    int64_t *ids = NULL;
    size_t n = 0, cap = 0;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        if (!sqlite3_column_int(st, 2)) {
            (*skipped)++;
            continue;
        }
        if (n == cap) {
            cap = cap ? 2 * cap : 32;
            int64_t *ni = realloc(ids, cap * sizeof *ni);
            if (!ni) {
                rc = pg_err_fail(e, "out of memory");
                break;
            }
            ids = ni;
        }
        ids[n++] = sqlite3_column_int64(st, 0);
    }
    if (rc == 0 && r != SQLITE_DONE)
        rc = pg_store_fail(s, e, "cannot list clips");
    sqlite3_finalize(st);
    for (size_t i = 0; i < n && rc == 0; i++) {
        pg_moe_clip c;
        if (pg_moe_store_clip_load(&c, s, ids[i], f, 1, e) != 0) {
            rc = -1;
            break;
        }
        key = pg_hash64(c.name, strlen(c.name) + 1, key);
        key = pg_hash64(&c.key, sizeof c.key, key);
        if (pg_moe_data_set_add(set, &c, e) != 0) {
            pg_moe_data_clip_free(&c);
            rc = -1;
        }
    }
    free(ids);
    *key_out = key;
    return rc;
}

int pg_moe_store_info_get(pg_moe_store_info *di, pg_store *s, const pg_moe_features *f,
                          int64_t clip, pg_err *e)
{
    memset(di, 0, sizeof *di);
    snprintf(di->convention, sizeof di->convention, "extrinsic");
    pg_clip_info ci;
    if (pg_store_clip_get(s, clip, &ci, e) != 0)
        return -1;
    di->fps = ci.fps > 0 ? ci.fps : 30.0;
    size_t len = 0, cap = 0;
    for (int k = 0; k < f->nstate; k++) {
        sqlite3_stmt *st;
        if (pg_store_prepare(s, &st, "SELECT labels, params FROM feature WHERE clip_id = ? AND name = ?",
                             e) != 0)
            return -1;
        sqlite3_bind_int64(st, 1, clip);
        sqlite3_bind_text(st, 2, f->state[k], -1, SQLITE_TRANSIENT);
        if (sqlite3_step(st) != SQLITE_ROW) {
            sqlite3_finalize(st);
            return pg_store_fail(s, e, "cannot read a feature's labels");
        }
        pg_mat_labels l;
        int rc = pg_json_to_labels((const char *)sqlite3_column_text(st, 0), &l, e);
        char conv[32] = "";
        const char *params = (const char *)sqlite3_column_text(st, 1);
        if (params)
            pg_json_get(params, "rot6d_convention", conv, sizeof conv);
        sqlite3_finalize(st);
        if (rc != 0)
            return -1;
        int is6d = l.n >= 6 && l.n % 6 == 0 && strstr(l.names[0], ".a1x") != NULL;
        if (is6d && !di->rot6d[0]) {
            snprintf(di->rot6d, sizeof di->rot6d, "%s", f->state[k]);
            if (strstr(f->state[k], "intrinsic"))
                snprintf(di->convention, sizeof di->convention, "intrinsic");
            else if (conv[0])
                snprintf(di->convention, sizeof di->convention, "%.15s", conv);
        }
        for (size_t i = 0; i < l.n; i++) {
            size_t need = len + strlen(l.names[i]) + 2;
            if (need > cap) {
                cap = need * 2;
                char *nb = realloc(di->labels, cap);
                if (!nb) {
                    pg_mat_labels_free(&l);
                    return pg_err_fail(e, "out of memory");
                }
                di->labels = nb;
            }
            len += (size_t)sprintf(di->labels + len, "%s%s", len ? "," : "", l.names[i]);
        }
        pg_mat_labels_free(&l);
    }
    return 0;
}

void pg_moe_store_info_free(pg_moe_store_info *di)
{
    free(di->labels);
    di->labels = NULL;
}
