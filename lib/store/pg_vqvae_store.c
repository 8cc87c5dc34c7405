/* pg_vqvae_store: see pg_vqvae_store.h. */
#include "store/pg_store_sql.h"
#include "store/pg_vqvae_store.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/pg_hash.h"

static uint64_t mix(uint64_t h, const void *p, size_t n) { return pg_hash64(p, n, h); }

static uint64_t mix_i64(uint64_t h, int64_t v) { return mix(h, &v, sizeof v); }

static int clip_name(pg_store *s, int64_t id, char *out, size_t cap, pg_err *err)
{
    pg_clip_info info;
    if (pg_store_clip_get(s, id, &info, err) != 0) return -1;
    snprintf(out, cap, "%s", info.name);
    return 0;
}

/* Reads clip `id`'s feature into d (a new clip slot; with KEY_ONLY only its
 * shape) and mixes its data hash into *h. */
static int add_clip(pg_vqvae_data *d, pg_store *s, int64_t id, const char *feature, int flags,
                    uint64_t *h, pg_err *err)
{
    char name[256];
    if (clip_name(s, id, name, sizeof name, err) != 0) return -1;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT rows, cols, data_hash FROM feature WHERE clip_id = ? "
                                 "AND name = ?", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_text(st, 2, feature, -1, SQLITE_STATIC);
    int r = sqlite3_step(st);
    if (r != SQLITE_ROW) {
        sqlite3_finalize(st);
        if (r == SQLITE_DONE)
            return pg_err_fail(err, "clip %s: no feature '%s' (run pg-motion first)", name, feature);
        return pg_store_fail(s, err, "cannot read a feature");
    }
    int64_t rows = sqlite3_column_int64(st, 0), cols = sqlite3_column_int64(st, 1);
    const unsigned char *t = sqlite3_column_text(st, 2);
    *h = mix_i64(*h, id);
    *h = mix(*h, t ? (const char *)t : "", t ? strlen((const char *)t) : 0);
    sqlite3_finalize(st);
    pg_mat *m = &d->mats[d->nclips];
    if (rows < 1 || cols < 1)
        return pg_err_fail(err, "clip %s: feature '%s' is empty (%lld x %lld)", name, feature,
                       (long long)rows, (long long)cols);
    if (flags & PG_VQDATA_KEY_ONLY) {
        m->rows = (size_t)rows, m->cols = (size_t)cols;
    } else {
        int rc = pg_store_get_matrix(s, id, feature, m, NULL, err);
        if (rc != 0) return -1;
    }
    d->clip_ids[d->nclips++] = id;
    if (d->nclips == 1)
        d->channels = (int)m->cols;
    else if (m->cols != (size_t)d->channels)
        return pg_err_fail(err, "clip %s: feature '%s' has %zu columns, other clips' have %d", name,
                       feature, m->cols, d->channels);
    return 0;
}

/* Checks a block against its clip's feature and the padded length. */
static int check_block(pg_store *s, const pg_vqvae_data *d, const pg_vq_block *b, int64_t end,
                       pg_err *err)
{
    const pg_mat *m = &d->mats[b->clip];
    int64_t start = b->start, len = end - start;
    if (start >= 0 && len >= 1 && len <= d->frames && (uint64_t)end <= m->rows) return 0;
    char name[256];
    if (clip_name(s, d->clip_ids[b->clip], name, sizeof name, err) != 0) return -1;
    if (len < 1 || len > d->frames || start < 0)
        return pg_err_fail(err, "clip %s: block %d has frames %lld..%lld (expected 1..%d frames "
                       "from frame 0 on)", name, b->idx, (long long)start, (long long)end,
                       d->frames);
    return pg_err_fail(err, "clip %s: block %d (frames %lld..%lld) runs past the %zu rows of its "
                   "feature (blocks older than the motion? re-run pg-blocks)",
                   name, b->idx, (long long)start, (long long)end, m->rows);
}

/* count(*) of sql with either two text parameters (either may be NULL) or
 * two integers. */
static int count_rows(pg_store *s, const char *sql, const char *t1, const char *t2, int64_t a,
                      int64_t b, int64_t *n, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, sql, err) != 0) return -1;
    if (a) {
        sqlite3_bind_int64(st, 1, a), sqlite3_bind_int64(st, 2, b);
    } else {
        if (t1) sqlite3_bind_text(st, 1, t1, -1, SQLITE_STATIC);
        if (t2) sqlite3_bind_text(st, 2, t2, -1, SQLITE_STATIC);
    }
    int r = sqlite3_step(st);
    *n = r == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    return r == SQLITE_ROW ? 0 : pg_store_fail(s, err, "cannot count blocks");
}

int pg_vqvae_store_load_train(pg_vqvae_data *d, pg_store *s, const char *split, const char *role,
                         const char *feature, int frames, int flags, pg_err *err)
{
    memset(d, 0, sizeof *d);
    if (frames < 1) return pg_err_fail(err, "vqdata: %d frames per sample (expected >= 1)", frames);
    int64_t nb, nc;
    const char *where = "FROM block b JOIN clip c ON c.id = b.clip_id WHERE b.kind = 'train' "
                        "AND (?1 IS NULL OR c.split = ?1) AND (?2 IS NULL OR c.role = ?2)";
    char sql[512];
    snprintf(sql, sizeof sql, "SELECT count(*) %s", where);
    if (count_rows(s, sql, split, role, 0, 0, &nb, err) != 0) return -1;
    snprintf(sql, sizeof sql, "SELECT count(DISTINCT b.clip_id) %s", where);
    if (count_rows(s, sql, split, role, 0, 0, &nc, err) != 0) return -1;
    if (nb == 0) {
        pg_err_fail(err, "%s: no training blocks%s%s%s%s%s (run pg-blocks first)", s->path,
                split ? " of split '" : "", split ? split : "", split ? "'" : "",
                role ? " and role " : "", role ? role : "");
        return 1;
    }
    if (pg_vqvae_data_alloc(d, (size_t)nb, (size_t)nc, frames, err) != 0) goto fail;
    sqlite3_stmt *st;
    snprintf(sql, sizeof sql, "SELECT b.clip_id, b.source_clip_id, b.idx, b.start_frame, "
             "b.end_frame %s ORDER BY b.clip_id, b.source_clip_id, b.idx", where);
    if (pg_store_prepare(s, &st, sql, err) != 0) goto fail;
    if (split) sqlite3_bind_text(st, 1, split, -1, SQLITE_STATIC);
    if (role) sqlite3_bind_text(st, 2, role, -1, SQLITE_STATIC);
    uint64_t h = mix(0x7671646174610001ull, feature, strlen(feature));
    h = mix_i64(h, frames);
    int r;
    int64_t last = -1;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
        int64_t clip = sqlite3_column_int64(st, 0), src = sqlite3_column_int64(st, 1);
        int64_t start = sqlite3_column_int64(st, 3), end = sqlite3_column_int64(st, 4);
        if (d->nblocks == (size_t)nb) break; /* rows added since the count: ignore them */
        if (clip != last) {
            if (d->nclips == (size_t)nc) break;
            if (add_clip(d, s, clip, feature, flags, &h, err) != 0) {
                sqlite3_finalize(st);
                goto fail;
            }
            last = clip;
        }
        pg_vq_block *b = &d->blocks[d->nblocks];
        b->clip = (uint32_t)(d->nclips - 1);
        b->idx = (int32_t)sqlite3_column_int(st, 2);
        b->start = (int32_t)(start > INT32_MAX ? INT32_MAX : start < INT32_MIN ? INT32_MIN : start);
        b->len = (int32_t)(end - start > INT32_MAX ? INT32_MAX
                           : end - start < INT32_MIN ? INT32_MIN : end - start);
        if (check_block(s, d, b, end, err) != 0) {
            sqlite3_finalize(st);
            goto fail;
        }
        d->nblocks++;
        int64_t row[5] = {clip, src, b->idx, start, end};
        h = mix(h, row, sizeof row);
    }
    sqlite3_finalize(st);
    if (r != SQLITE_ROW && r != SQLITE_DONE) {
        pg_store_fail(s, err, "cannot read training blocks");
        goto fail;
    }
    pg_hash_hex(h, d->key);
    return 0;
fail:
    pg_vqvae_data_free(d);
    return -1;
}

int pg_vqvae_store_load_infer(pg_vqvae_data *d, pg_store *s, int64_t main_clip, const char *feature,
                         int frames, int64_t *partner, pg_err *err)
{
    memset(d, 0, sizeof *d);
    if (frames < 1) return pg_err_fail(err, "vqdata: %d frames per sample (expected >= 1)", frames);
    pg_clip_info mi, pi;
    if (pg_store_clip_get(s, main_clip, &mi, err) != 0) return -1;
    if (strcmp(mi.role, "main-agent") != 0)
        return pg_err_fail(err, "clip %s: not a main-agent clip (codes are a main agent's feature, "
                       "made from its interlocutor's motion)", mi.name);
    int rc = pg_store_clip_partner(s, main_clip, partner, err);
    if (rc == 1)
        return pg_err_fail(err, "clip %s: no interlocutor clip in its session", mi.name);
    if (rc != 0 || pg_store_clip_get(s, *partner, &pi, err) != 0) return -1;
    int64_t nb;
    if (count_rows(s, "SELECT count(*) FROM block WHERE kind = 'infer' AND source_clip_id = ?1 "
                      "AND clip_id = ?2", NULL, NULL, main_clip, *partner, &nb, err) != 0)
        return -1;
    if (nb == 0)
        return pg_err_fail(err, "clip %s: no inference blocks over %s (run pg-blocks first)",
                       mi.name, pi.name);
    if (pg_vqvae_data_alloc(d, (size_t)nb, 1, frames, err) != 0) goto fail;
    uint64_t h = mix(0x7671646174610002ull, feature, strlen(feature));
    h = mix_i64(h, frames);
    if (add_clip(d, s, *partner, feature, 0, &h, err) != 0) goto fail;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT idx, start_frame, end_frame FROM block WHERE kind = "
                                 "'infer' AND source_clip_id = ? AND clip_id = ? ORDER BY idx",
                         err) != 0)
        goto fail;
    sqlite3_bind_int64(st, 1, main_clip);
    sqlite3_bind_int64(st, 2, *partner);
    int r;
    int64_t next = 0;
    while ((r = sqlite3_step(st)) == SQLITE_ROW && d->nblocks < (size_t)nb) {
        int64_t start = sqlite3_column_int64(st, 1), end = sqlite3_column_int64(st, 2);
        pg_vq_block *b = &d->blocks[d->nblocks];
        b->clip = 0;
        b->idx = (int32_t)sqlite3_column_int(st, 0);
        if (start != next) {
            pg_err_fail(err, "clip %s: inference block %d starts at frame %lld, expected %lld (the "
                    "blocks must cover %s's frames once, in order; re-run pg-blocks)", mi.name,
                    b->idx, (long long)start, (long long)next, pi.name);
            sqlite3_finalize(st);
            goto fail;
        }
        b->start = (int32_t)(start > INT32_MAX ? INT32_MAX : start);
        b->len = (int32_t)(end - start > INT32_MAX ? INT32_MAX
                           : end - start < INT32_MIN ? INT32_MIN : end - start);
        if (check_block(s, d, b, end, err) != 0) {
            sqlite3_finalize(st);
            goto fail;
        }
        d->nblocks++;
        next = end;
        int64_t row[3] = {b->idx, start, end};
        h = mix(h, row, sizeof row);
    }
    sqlite3_finalize(st);
    if (r != SQLITE_ROW && r != SQLITE_DONE) {
        pg_store_fail(s, err, "cannot read inference blocks");
        goto fail;
    }
    if ((uint64_t)next != d->mats[0].rows) {
        pg_err_fail(err, "clip %s: the inference blocks cover frames 0..%lld of %s's %zu (re-run "
                "pg-blocks)", mi.name, (long long)next, pi.name, d->mats[0].rows);
        goto fail;
    }
    pg_hash_hex(h, d->key);
    return 0;
fail:
    pg_vqvae_data_free(d);
    return -1;
}
