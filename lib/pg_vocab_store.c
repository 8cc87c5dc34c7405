/* pg_vocab_store: see pg_vocab_store.h. Words are inserted in byte order
 * (SQLite's BINARY collation) so the WITHOUT ROWID B-tree is built by
 * appending, which keeps a 400 000-word import near a second. */
#include "pg_vocab_store.h"
#include "pg_file.h"
#include "pg_hash.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static int file_identity(const char *path, int64_t *bytes, int64_t *mtime_ns, pg_err *err)
{
    struct stat st;
    if (stat(path, &st) != 0)
        return pg_fail(err, "%s: cannot open: %s", path, strerror(errno));
    if (S_ISDIR(st.st_mode))
        return pg_fail(err, "%s: is a directory, expected a vector file", path);
    *bytes = (int64_t)st.st_size;
    *mtime_ns = (int64_t)st.st_mtim.tv_sec * 1000000000 + (int64_t)st.st_mtim.tv_nsec;
    return 0;
}

static void read_ref(sqlite3_stmt *st, pg_vocab_ref *ref)
{
    ref->id = sqlite3_column_int64(st, 0);
    const unsigned char *h = sqlite3_column_text(st, 1);
    snprintf(ref->hash, sizeof ref->hash, "%s", h ? (const char *)h : "");
    ref->dim = (size_t)sqlite3_column_int64(st, 2);
    ref->words = (size_t)sqlite3_column_int64(st, 3);
    ref->duplicates = (size_t)sqlite3_column_int64(st, 4);
}

#define REF_COLS "id, hash, dim, words, duplicates"

/* 0 found, 1 none, -1 error. */
static int find_by_file(pg_store *s, const char *path, int64_t bytes, int64_t mtime,
                        pg_vocab_ref *ref, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st,
                         "SELECT " REF_COLS " FROM vocabulary WHERE path = ? AND bytes = ? "
                         "AND mtime_ns = ?", err))
        return -1;
    sqlite3_bind_text(st, 1, path, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 2, bytes);
    sqlite3_bind_int64(st, 3, mtime);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW)
        read_ref(st, ref);
    sqlite3_finalize(st);
    if (rc == SQLITE_ROW)
        return 0;
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot look up the vocabulary");
    return 1;
}

int pg_vocab_store_find(pg_store *s, const char *hash, pg_vocab_ref *ref, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT " REF_COLS " FROM vocabulary WHERE hash = ?", err))
        return -1;
    sqlite3_bind_text(st, 1, hash, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW)
        read_ref(st, ref);
    sqlite3_finalize(st);
    if (rc == SQLITE_ROW)
        return 0;
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot look up the vocabulary");
    return 1;
}

static int update_file(pg_store *s, int64_t id, const char *path, int64_t bytes, int64_t mtime,
                       pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "UPDATE vocabulary SET path = ?, bytes = ?, mtime_ns = ? "
                                 "WHERE id = ?", err))
        return -1;
    sqlite3_bind_text(st, 1, path, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 2, bytes);
    sqlite3_bind_int64(st, 3, mtime);
    sqlite3_bind_int64(st, 4, id);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot update the vocabulary");
    return 0;
}

static int check_dim(const pg_vocab_ref *ref, size_t dim, const char *path, pg_err *err)
{
    if (dim && ref->dim != dim)
        return pg_fail(err, "%s: vectors have dimension %zu, expected %zu", path, ref->dim, dim);
    return 0;
}

typedef struct word_key {
    const char *w;
    uint32_t len;
    uint32_t pos;
} word_key;

static int cmp_words(const void *a, const void *b)
{
    const word_key *x = a, *y = b;
    uint32_t n = x->len < y->len ? x->len : y->len;
    int c = memcmp(x->w, y->w, n);
    if (c)
        return c;
    return (x->len > y->len) - (x->len < y->len);
}

static int insert_words(pg_store *s, int64_t id, const pg_vocab *v, pg_err *err)
{
    word_key *k = malloc((v->n ? v->n : 1) * sizeof *k);
    if (!k)
        return pg_fail(err, "out of memory sorting %zu words", v->n);
    for (size_t i = 0; i < v->n; i++) {
        k[i].w = pg_vocab_word(v, i);
        k[i].len = v->len[i];
        k[i].pos = (uint32_t)i;
    }
    qsort(k, v->n, sizeof *k, cmp_words);
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "INSERT INTO vocab_word(vocabulary_id, word, idx, vector) "
                                 "VALUES (?, ?, ?, ?)", err)) {
        free(k);
        return -1;
    }
    int rc = 0;
    sqlite3_bind_int64(st, 1, id);
    for (size_t i = 0; i < v->n; i++) {
        size_t p = k[i].pos;
        sqlite3_bind_text(st, 2, k[i].w, (int)k[i].len, SQLITE_STATIC);
        sqlite3_bind_int64(st, 3, v->index[p]);
        sqlite3_bind_blob(st, 4, pg_vocab_vec(v, p), (int)(v->dim * sizeof(float)), SQLITE_STATIC);
        if (sqlite3_step(st) != SQLITE_DONE) {
            rc = pg_store_fail(s, err, "cannot store a vocabulary word");
            break;
        }
        sqlite3_reset(st);
    }
    sqlite3_finalize(st);
    free(k);
    return rc;
}

int pg_vocab_store_ensure(pg_store *s, const char *path, size_t dim, pg_vocab_ref *ref,
                          pg_err *err)
{
    memset(ref, 0, sizeof *ref);
    int64_t bytes = 0, mtime = 0;
    if (file_identity(path, &bytes, &mtime, err))
        return -1;
    int rc = find_by_file(s, path, bytes, mtime, ref, err);
    if (rc <= 0)
        return rc < 0 ? -1 : check_dim(ref, dim, path, err);

    pg_file f;
    if (pg_file_read(&f, path, PG_FILE_MAX_BYTES, err))
        return -1;
    ref->read_file = 1;
    char hash[17];
    pg_hash_hex(pg_hash64(f.data, f.size, 0), hash);
    rc = pg_vocab_store_find(s, hash, ref, err);
    if (rc == 0) {
        /* Same content under another name or time: remember this file. */
        pg_file_free(&f);
        ref->read_file = 1;
        if (check_dim(ref, dim, path, err) || update_file(s, ref->id, path, bytes, mtime, err))
            return -1;
        return 0;
    }
    if (rc < 0) {
        pg_file_free(&f);
        return -1;
    }
    pg_vocab v;
    rc = pg_vocab_parse(&v, f.data, f.size, path, dim, err);
    pg_file_free(&f);
    if (rc)
        return -1;
    if (pg_store_begin(s, err)) {
        pg_vocab_free(&v);
        return -1;
    }
    /* Another process may have imported it while this one parsed. */
    rc = pg_vocab_store_find(s, hash, ref, err);
    if (rc == 0) {
        pg_store_rollback(s);
        pg_vocab_free(&v);
        ref->read_file = 1;
        return check_dim(ref, dim, path, err);
    }
    if (rc < 0)
        goto fail;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "INSERT INTO vocabulary(path, hash, bytes, mtime_ns, dim, words, "
                                 "duplicates) VALUES (?, ?, ?, ?, ?, ?, ?)", err))
        goto fail;
    sqlite3_bind_text(st, 1, path, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, hash, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 3, bytes);
    sqlite3_bind_int64(st, 4, mtime);
    sqlite3_bind_int64(st, 5, (sqlite3_int64)v.dim);
    sqlite3_bind_int64(st, 6, (sqlite3_int64)v.n);
    sqlite3_bind_int64(st, 7, (sqlite3_int64)v.duplicates);
    int step = sqlite3_step(st);
    sqlite3_finalize(st);
    if (step != SQLITE_DONE) {
        pg_store_fail(s, err, "cannot store the vocabulary");
        goto fail;
    }
    int64_t id = sqlite3_last_insert_rowid(s->db);
    if (insert_words(s, id, &v, err) || pg_store_commit(s, err))
        goto fail;
    ref->id = id;
    snprintf(ref->hash, sizeof ref->hash, "%s", hash);
    ref->dim = v.dim;
    ref->words = v.n;
    ref->duplicates = v.duplicates;
    ref->imported = 1;
    ref->read_file = 1;
    pg_vocab_free(&v);
    return 0;
fail:
    pg_store_rollback(s);
    pg_vocab_free(&v);
    return -1;
}

int pg_vocab_store_subset(pg_store *s, const pg_vocab_ref *ref, char *const *tokens, size_t n,
                          pg_vocab *out, pg_err *err)
{
    pg_vocab seen; /* tokens already asked for, found or not */
    if (pg_vocab_init(out, ref->dim, err))
        return -1;
    if (pg_vocab_init(&seen, 1, err)) {
        pg_vocab_free(out);
        return -1;
    }
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT idx, vector FROM vocab_word WHERE vocabulary_id = ? "
                                 "AND word = ?", err)) {
        pg_vocab_free(out);
        pg_vocab_free(&seen);
        return -1;
    }
    int rc = 0;
    const float zero = 0;
    sqlite3_bind_int64(st, 1, ref->id);
    for (size_t i = 0; i < n && rc == 0; i++) {
        size_t len = strlen(tokens[i]);
        int added = pg_vocab_add(&seen, tokens[i], len, 0, &zero, err);
        if (added < 0) {
            rc = -1;
            break;
        }
        if (added == 1)
            continue;
        sqlite3_bind_text(st, 2, tokens[i], (int)len, SQLITE_STATIC);
        int step = sqlite3_step(st);
        if (step == SQLITE_ROW) {
            const void *blob = sqlite3_column_blob(st, 1);
            size_t bytes = (size_t)sqlite3_column_bytes(st, 1);
            if (bytes != ref->dim * sizeof(float) || !blob)
                rc = pg_fail(err, "%s: vocabulary %lld: word '%.60s' has %zu vector bytes, "
                             "expected %zu", s->path, (long long)ref->id, tokens[i], bytes,
                             ref->dim * sizeof(float));
            else if (pg_vocab_add(out, tokens[i], len, sqlite3_column_int64(st, 0), blob, err) < 0)
                rc = -1;
        } else if (step != SQLITE_DONE) {
            rc = pg_store_fail(s, err, "cannot look up a word");
        }
        sqlite3_reset(st);
    }
    sqlite3_finalize(st);
    pg_vocab_free(&seen);
    if (rc)
        pg_vocab_free(out);
    return rc;
}

int pg_vocab_store_load(pg_store *s, const pg_vocab_ref *ref, pg_vocab *out, pg_err *err)
{
    if (pg_vocab_init(out, ref->dim, err))
        return -1;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT word, idx, vector FROM vocab_word WHERE "
                                 "vocabulary_id = ? ORDER BY idx", err)) {
        pg_vocab_free(out);
        return -1;
    }
    sqlite3_bind_int64(st, 1, ref->id);
    int rc = 0, step = SQLITE_DONE;
    while (rc == 0 && (step = sqlite3_step(st)) == SQLITE_ROW) {
        const char *w = (const char *)sqlite3_column_text(st, 0);
        size_t len = (size_t)sqlite3_column_bytes(st, 0);
        const void *blob = sqlite3_column_blob(st, 2);
        if ((size_t)sqlite3_column_bytes(st, 2) != ref->dim * sizeof(float) || !blob || !w)
            rc = pg_fail(err, "%s: vocabulary %lld: a word with a malformed vector", s->path,
                         (long long)ref->id);
        else if (pg_vocab_add(out, w, len, sqlite3_column_int64(st, 1), blob, err) < 0)
            rc = -1;
    }
    if (rc == 0 && step != SQLITE_DONE)
        rc = pg_store_fail(s, err, "cannot read the vocabulary");
    sqlite3_finalize(st);
    if (rc)
        pg_vocab_free(out);
    return rc;
}
