/* pg_vocab_store: see pg_vocab_store.h. The import is the cost that
 * matters (a 400 000-word file, once): words are inserted in byte order
 * (SQLite's BINARY collation) so the WITHOUT ROWID B-tree is built by
 * appending, many rows per INSERT statement (the per-statement overhead is
 * most of the cost of a small row), and the vectors go in page-sized rows
 * of vocab_vector rather than a 200-byte BLOB per word. */
#include "store/pg_store_sql.h"
#include "store/pg_vocab_store.h"
#include "util/pg_file.h"
#include "util/pg_hash.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

static int file_identity(const char *path, int64_t *bytes, int64_t *mtime_ns, pg_err *err)
{
    struct stat st;
    if (stat(path, &st) != 0)
        return pg_err_fail(err, "%s: cannot open: %s", path, strerror(errno));
    if (S_ISDIR(st.st_mode))
        return pg_err_fail(err, "%s: is a directory, expected a vector file", path);
    *bytes = (int64_t)st.st_size;
    *mtime_ns = (int64_t)st.st_mtim.tv_sec * 1000000000 + (int64_t)st.st_mtim.tv_nsec;
    return 0;
}

/* A vector file's bytes: mapped when it is a regular file, else read. For
 * a 170 MB file, reading means copying it and faulting in as much fresh
 * memory, a tenth of the import. (A mapped file truncated by another
 * process during the import would end this one with SIGBUS; vector files
 * are downloads, not rewritten in place.) */
typedef struct file_bytes {
    const char *data;
    size_t size;
    void *map;   /* the mapping, or NULL when read into f */
    pg_file f;
} file_bytes;

static int bytes_open(file_bytes *b, const char *path, pg_err *err)
{
    memset(b, 0, sizeof *b);
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
        struct stat st;
        if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0 &&
            (uint64_t)st.st_size <= PG_FILE_MAX_BYTES) {
            int flags = MAP_PRIVATE;
#ifdef MAP_POPULATE
            flags |= MAP_POPULATE; /* fault it in at once, not page by page */
#endif
            void *m = mmap(NULL, (size_t)st.st_size, PROT_READ, flags, fd, 0);
            if (m != MAP_FAILED) {
                b->map = m;
                b->data = m;
                b->size = (size_t)st.st_size;
                close(fd);
                return 0;
            }
        }
        close(fd);
    }
    if (pg_file_read(&b->f, path, PG_FILE_MAX_BYTES, err))
        return -1;
    b->data = b->f.data;
    b->size = b->f.size;
    return 0;
}

static void bytes_close(file_bytes *b)
{
    if (b->map)
        munmap(b->map, b->size);
    else
        pg_file_free(&b->f);
    memset(b, 0, sizeof *b);
}

static void read_ref(sqlite3_stmt *st, pg_vocab_ref *ref)
{
    ref->id = sqlite3_column_int64(st, 0);
    const unsigned char *h = sqlite3_column_text(st, 1);
    snprintf(ref->hash, sizeof ref->hash, "%s", h ? (const char *)h : "");
    ref->dim = (size_t)sqlite3_column_int64(st, 2);
    ref->words = (size_t)sqlite3_column_int64(st, 3);
    ref->duplicates = (size_t)sqlite3_column_int64(st, 4);
    sqlite3_int64 rv = sqlite3_column_int64(st, 5);
    ref->row_vectors = rv > 0 ? (size_t)rv : 0; /* 0: damaged, refused by the readers */
}

#define REF_COLS "id, hash, dim, words, duplicates, row_vectors"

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
        return pg_err_fail(err, "%s: vectors have dimension %zu, expected %zu", path, ref->dim, dim);
    return 0;
}

/* A word to sort: its first 8 bytes as a big-endian number (zero-padded;
 * words hold no NUL, the parser refuses them), so most comparisons touch
 * neither the word nor its length. */
typedef struct word_key {
    uint64_t pre;
    uint32_t pos;
    uint32_t len;
} word_key;

static uint64_t word_prefix(const char *w, size_t len)
{
    uint64_t x = 0;
    for (size_t i = 0; i < 8; i++)
        x = (x << 8) | (i < len ? (unsigned char)w[i] : 0u);
    return x;
}

/* Byte order of two whole words (memcmp, then the shorter first). */
static int word_order(const pg_vocab *v, const word_key *x, const word_key *y)
{
    uint32_t n = x->len < y->len ? x->len : y->len;
    int c = memcmp(pg_vocab_word(v, x->pos), pg_vocab_word(v, y->pos), n);
    if (c)
        return c;
    return (x->len > y->len) - (x->len < y->len);
}

/* Insertion sort of a run of keys with equal prefixes (runs are short:
 * words sharing their first 8 bytes). */
static void sort_run(const pg_vocab *v, word_key *k, size_t n)
{
    for (size_t i = 1; i < n; i++) {
        word_key t = k[i];
        size_t j = i;
        while (j > 0 && word_order(v, &k[j - 1], &t) > 0) {
            k[j] = k[j - 1];
            j--;
        }
        k[j] = t;
    }
}

/* The words of v in byte order: a least-significant-digit radix sort of
 * the prefixes (8 passes over 16-byte keys, stable), then equal-prefix
 * runs by whole words. qsort spent 0.2 s on 400 000 words, mostly
 * fetching words from memory to compare them. */
static word_key *sorted_words(const pg_vocab *v, pg_err *err)
{
    size_t n = v->n;
    word_key *k = malloc((n ? n : 1) * sizeof *k);
    word_key *t = malloc((n ? n : 1) * sizeof *t);
    size_t (*count)[256] = calloc(8, sizeof *count);
    if (!k || !t || !count) {
        free(k);
        free(t);
        free(count);
        pg_err_fail(err, "out of memory sorting %zu words", n);
        return NULL;
    }
    for (size_t i = 0; i < n; i++) {
        k[i].pre = word_prefix(pg_vocab_word(v, i), v->len[i]);
        k[i].pos = (uint32_t)i;
        k[i].len = v->len[i];
        for (int d = 0; d < 8; d++)
            count[d][(k[i].pre >> (8 * d)) & 0xFF]++;
    }
    for (int d = 0; d < 8; d++) {
        if (n && count[d][(k[0].pre >> (8 * d)) & 0xFF] == n)
            continue; /* every key has this byte: nothing moves */
        size_t sum = 0;
        for (int b = 0; b < 256; b++) {
            size_t c = count[d][b];
            count[d][b] = sum;
            sum += c;
        }
        for (size_t i = 0; i < n; i++)
            t[count[d][(k[i].pre >> (8 * d)) & 0xFF]++] = k[i];
        word_key *sw = k;
        k = t;
        t = sw;
    }
    for (size_t i = 0; i < n;) {
        size_t j = i + 1;
        while (j < n && k[j].pre == k[i].pre)
            j++;
        if (j - i > 1)
            sort_run(v, k + i, j - i);
        i = j;
    }
    free(t);
    free(count);
    return k;
}

/* INSERT of rows rows of columns cols each; ?1 is the vocabulary id. */
static int prepare_rows(pg_store *s, sqlite3_stmt **st, const char *head, int cols, int rows,
                        pg_err *err)
{
    char sql[8192];
    int len = snprintf(sql, sizeof sql, "%s VALUES ", head);
    int param = 2;
    for (int r = 0; r < rows && len < (int)sizeof sql - 64; r++) {
        len += snprintf(sql + len, sizeof sql - (size_t)len, "%s(?1", r ? ", " : "");
        for (int c = 0; c < cols; c++)
            len += snprintf(sql + len, sizeof sql - (size_t)len, ", ?%d", param++);
        len += snprintf(sql + len, sizeof sql - (size_t)len, ")");
    }
    return pg_store_prepare(s, st, sql, err);
}

#define WORDS_PER_INSERT 64

static int insert_words(pg_store *s, int64_t id, const pg_vocab *v, pg_err *err)
{
    word_key *k = sorted_words(v, err);
    if (!k)
        return -1;
    /* Gather the words and indices in sorted order first: these loads are
     * cache misses, and independent ones overlap here where the insert
     * loop, doing SQLite's work in between, would wait on each. */
    char *text = malloc(v->text_len ? v->text_len : 1);
    int64_t *idx = malloc((v->n ? v->n : 1) * sizeof *idx);
    if (!text || !idx) {
        free(k);
        free(text);
        free(idx);
        return pg_err_fail(err, "out of memory sorting %zu words", v->n);
    }
    size_t at = 0;
    for (size_t i = 0; i < v->n; i++) {
        memcpy(text + at, pg_vocab_word(v, k[i].pos), k[i].len);
        at += k[i].len;
        idx[i] = v->index[k[i].pos];
    }
    const char *head = "INSERT INTO vocab_word(vocabulary_id, word, idx)";
    sqlite3_stmt *many = NULL, *one = NULL;
    int rc = 0;
    if (prepare_rows(s, &many, head, 2, WORDS_PER_INSERT, err) ||
        prepare_rows(s, &one, head, 2, 1, err))
        rc = -1;
    size_t i = 0;
    at = 0;
    while (rc == 0 && i < v->n) {
        sqlite3_stmt *st = v->n - i >= WORDS_PER_INSERT ? many : one;
        int rows = st == many ? WORDS_PER_INSERT : 1;
        sqlite3_bind_int64(st, 1, id);
        for (int r = 0; r < rows; r++, i++) {
            sqlite3_bind_text(st, 2 + 2 * r, text + at, (int)k[i].len, SQLITE_STATIC);
            sqlite3_bind_int64(st, 3 + 2 * r, idx[i]);
            at += k[i].len;
        }
        if (sqlite3_step(st) != SQLITE_DONE)
            rc = pg_store_fail(s, err, "cannot store a vocabulary word");
        sqlite3_reset(st);
    }
    sqlite3_finalize(many);
    sqlite3_finalize(one);
    free(k);
    free(text);
    free(idx);
    return rc;
}

/* Vectors per vocab_vector row: as many as fill a page (a row larger than
 * a page spills into overflow pages; smaller ones waste the per-row cost). */
static int vectors_per_row(pg_store *s, size_t dim, size_t *out, pg_err *err)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "PRAGMA page_size", err))
        return -1;
    sqlite3_int64 page = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 4096;
    sqlite3_finalize(st);
    /* Leaf payload limit: page - 35; the record header and two integers
     * take at most 32 more. */
    size_t room = page >= 512 ? (size_t)page - 67 : 445;
    size_t n = room / (dim * sizeof(float));
    *out = n ? n : 1;
    return 0;
}

/* The vectors in index order (v's rows are its indices 2, 3, ...). */
static int insert_vectors(pg_store *s, int64_t id, const pg_vocab *v, size_t per_row,
                          pg_err *err)
{
    for (size_t i = 0; i < v->n; i++)
        if (v->index[i] != (int64_t)i + 2)
            return pg_err_fail(err, "vocabulary word %zu has index %lld, expected %zu", i,
                           (long long)v->index[i], i + 2);
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "INSERT INTO vocab_vector(vocabulary_id, first_idx, vectors) "
                                 "VALUES (?, ?, ?)", err))
        return -1;
    int rc = 0;
    sqlite3_bind_int64(st, 1, id);
    for (size_t i = 0; i < v->n && rc == 0; i += per_row) {
        size_t m = v->n - i < per_row ? v->n - i : per_row;
        sqlite3_bind_int64(st, 2, (sqlite3_int64)i + 2);
        sqlite3_bind_blob(st, 3, pg_vocab_vec(v, i), (int)(m * v->dim * sizeof(float)),
                          SQLITE_STATIC);
        if (sqlite3_step(st) != SQLITE_DONE)
            rc = pg_store_fail(s, err, "cannot store vocabulary vectors");
        sqlite3_reset(st);
    }
    sqlite3_finalize(st);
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

    file_bytes f;
    if (bytes_open(&f, path, err))
        return -1;
    ref->read_file = 1;
    char hash[17];
    pg_hash_hex(pg_hash64(f.data, f.size, 0), hash);
    rc = pg_vocab_store_find(s, hash, ref, err);
    if (rc == 0) {
        /* Same content under another name or time: remember this file. */
        bytes_close(&f);
        ref->read_file = 1;
        if (check_dim(ref, dim, path, err) || update_file(s, ref->id, path, bytes, mtime, err))
            return -1;
        return 0;
    }
    if (rc < 0) {
        bytes_close(&f);
        return -1;
    }
    pg_vocab v;
    rc = pg_vocab_parse(&v, f.data, f.size, path, dim, err);
    bytes_close(&f);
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
    size_t per_row;
    if (vectors_per_row(s, v.dim, &per_row, err))
        goto fail;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "INSERT INTO vocabulary(path, hash, bytes, mtime_ns, dim, words, "
                                 "duplicates, row_vectors) VALUES (?, ?, ?, ?, ?, ?, ?, ?)", err))
        goto fail;
    sqlite3_bind_text(st, 1, path, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, hash, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 3, bytes);
    sqlite3_bind_int64(st, 4, mtime);
    sqlite3_bind_int64(st, 5, (sqlite3_int64)v.dim);
    sqlite3_bind_int64(st, 6, (sqlite3_int64)v.n);
    sqlite3_bind_int64(st, 7, (sqlite3_int64)v.duplicates);
    sqlite3_bind_int64(st, 8, (sqlite3_int64)per_row);
    int step = sqlite3_step(st);
    sqlite3_finalize(st);
    if (step != SQLITE_DONE) {
        pg_store_fail(s, err, "cannot store the vocabulary");
        goto fail;
    }
    int64_t id = sqlite3_last_insert_rowid(s->db);
    if (insert_words(s, id, &v, err) || insert_vectors(s, id, &v, per_row, err) ||
        pg_store_commit(s, err))
        goto fail;
    ref->id = id;
    snprintf(ref->hash, sizeof ref->hash, "%s", hash);
    ref->dim = v.dim;
    ref->words = v.n;
    ref->duplicates = v.duplicates;
    ref->row_vectors = per_row;
    ref->imported = 1;
    ref->read_file = 1;
    pg_vocab_free(&v);
    return 0;
fail:
    pg_store_rollback(s);
    pg_vocab_free(&v);
    return -1;
}

/* Checks what a reader relies on in a stored vocabulary's description. */
static int check_ref(pg_store *s, const pg_vocab_ref *ref, pg_err *err)
{
    if (ref->row_vectors == 0 || ref->dim == 0 || ref->dim > PG_VOCAB_MAX_DIM)
        return pg_err_fail(err, "%s: vocabulary %lld: damaged description (dim %zu, %zu vectors a row)",
                       s->path, (long long)ref->id, ref->dim, ref->row_vectors);
    return 0;
}

int pg_vocab_store_subset(pg_store *s, const pg_vocab_ref *ref, char *const *tokens, size_t n,
                          pg_vocab *out, pg_err *err)
{
    pg_vocab seen; /* tokens already asked for, found or not */
    if (check_ref(s, ref, err) || pg_vocab_init(out, ref->dim, err))
        return -1;
    if (pg_vocab_init(&seen, 1, err)) {
        pg_vocab_free(out);
        return -1;
    }
    /* One indexed lookup in each table (both by primary key). */
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT w.idx, v.first_idx, v.vectors FROM vocab_word w "
                                 "LEFT JOIN vocab_vector v ON v.vocabulary_id = w.vocabulary_id "
                                 "AND v.first_idx = w.idx - (w.idx - 2) % ?3 "
                                 "WHERE w.vocabulary_id = ?1 AND w.word = ?2", err)) {
        pg_vocab_free(out);
        pg_vocab_free(&seen);
        return -1;
    }
    int rc = 0;
    const float zero = 0;
    const size_t vbytes = ref->dim * sizeof(float);
    sqlite3_bind_int64(st, 1, ref->id);
    sqlite3_bind_int64(st, 3, (sqlite3_int64)ref->row_vectors);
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
            sqlite3_int64 idx = sqlite3_column_int64(st, 0);
            sqlite3_int64 first = sqlite3_column_int64(st, 1);
            const unsigned char *blob = sqlite3_column_blob(st, 2);
            size_t bytes = (size_t)sqlite3_column_bytes(st, 2);
            size_t at = (size_t)(idx - first) * vbytes;
            if (!blob || idx < 2 || first > idx || (size_t)(idx - first) >= ref->row_vectors ||
                at + vbytes > bytes)
                rc = pg_err_fail(err, "%s: vocabulary %lld: word '%.60s' (index %lld) has no stored "
                             "vector of %zu bytes", s->path, (long long)ref->id, tokens[i],
                             (long long)idx, vbytes);
            else if (pg_vocab_add(out, tokens[i], len, idx, (const float *)(blob + at), err) < 0)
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

/* All stored vectors of a vocabulary in index order into *vec (grown as
 * rows arrive, so a damaged word count cannot size it); *count vectors. */
static int load_vectors(pg_store *s, const pg_vocab_ref *ref, float **vec, size_t *count,
                        pg_err *err)
{
    *vec = NULL;
    *count = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT first_idx, vectors FROM vocab_vector WHERE "
                                 "vocabulary_id = ? ORDER BY first_idx", err))
        return -1;
    sqlite3_bind_int64(st, 1, ref->id);
    const size_t vbytes = ref->dim * sizeof(float);
    size_t n = 0, cap = 0;
    float *all = NULL;
    int rc = 0, step = SQLITE_DONE;
    while (rc == 0 && (step = sqlite3_step(st)) == SQLITE_ROW) {
        sqlite3_int64 first = sqlite3_column_int64(st, 0);
        const void *blob = sqlite3_column_blob(st, 1);
        size_t bytes = (size_t)sqlite3_column_bytes(st, 1);
        size_t m = bytes / vbytes;
        if (!blob || first != (sqlite3_int64)n + 2 || bytes % vbytes || m == 0 ||
            m > ref->row_vectors) {
            rc = pg_err_fail(err, "%s: vocabulary %lld: vector row at index %lld is malformed "
                         "(expected index %zu, whole vectors of %zu bytes)", s->path,
                         (long long)ref->id, (long long)first, n + 2, vbytes);
            break;
        }
        if (n + m > cap) {
            size_t nc = cap ? cap * 2 : 4096;
            while (nc < n + m)
                nc *= 2;
            float *na = nc <= (size_t)-1 / vbytes ? realloc(all, nc * vbytes) : NULL;
            if (!na) {
                rc = pg_err_fail(err, "out of memory loading %zu vectors of %zu values", nc, ref->dim);
                break;
            }
            all = na;
            cap = nc;
        }
        memcpy(all + n * ref->dim, blob, bytes);
        n += m;
    }
    if (rc == 0 && step != SQLITE_DONE)
        rc = pg_store_fail(s, err, "cannot read the vocabulary");
    sqlite3_finalize(st);
    if (rc) {
        free(all);
        return -1;
    }
    *vec = all;
    *count = n;
    return 0;
}

int pg_vocab_store_load(pg_store *s, const pg_vocab_ref *ref, pg_vocab *out, pg_err *err)
{
    float *all;
    size_t nvec;
    if (check_ref(s, ref, err) || pg_vocab_init(out, ref->dim, err))
        return -1;
    if (load_vectors(s, ref, &all, &nvec, err)) {
        pg_vocab_free(out);
        return -1;
    }
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT word, idx FROM vocab_word WHERE "
                                 "vocabulary_id = ? ORDER BY idx", err)) {
        free(all);
        pg_vocab_free(out);
        return -1;
    }
    sqlite3_bind_int64(st, 1, ref->id);
    int rc = 0, step = SQLITE_DONE;
    while (rc == 0 && (step = sqlite3_step(st)) == SQLITE_ROW) {
        const char *w = (const char *)sqlite3_column_text(st, 0);
        size_t len = (size_t)sqlite3_column_bytes(st, 0);
        sqlite3_int64 idx = sqlite3_column_int64(st, 1);
        if (!w || idx < 2 || (size_t)(idx - 2) >= nvec)
            rc = pg_err_fail(err, "%s: vocabulary %lld: word '%.60s' has index %lld, outside the "
                         "%zu stored vectors", s->path, (long long)ref->id, w ? w : "",
                         (long long)idx, nvec);
        else if (pg_vocab_add(out, w, len, idx, all + (size_t)(idx - 2) * ref->dim, err) < 0)
            rc = -1;
    }
    if (rc == 0 && step != SQLITE_DONE)
        rc = pg_store_fail(s, err, "cannot read the vocabulary");
    sqlite3_finalize(st);
    free(all);
    if (rc)
        pg_vocab_free(out);
    return rc;
}
