/* pg_vocab: see pg_vocab.h. The parser is the hot path of a 400 000-word
 * import (20 million numbers): numbers go through pg_numparse (exact and
 * fast), lines are scanned once, and the arrays are reserved from the file
 * size up front. */
#include "text/pg_vocab.h"
#include "util/pg_file.h"
#include "util/pg_hash.h"
#include "util/pg_numparse.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#if defined(__SSE2__) && defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#include <emmintrin.h>
#define PG_VOCAB_SSE2 1
#endif

#define MAX_DUP_WARNINGS 5

int pg_vocab_init(pg_vocab *v, size_t dim, pg_err *err)
{
    memset(v, 0, sizeof *v);
    if (dim == 0 || dim > PG_VOCAB_MAX_DIM)
        return pg_err_fail(err, "vector dimension %zu out of range (1..%d)", dim, PG_VOCAB_MAX_DIM);
    v->dim = dim;
    return 0;
}

void pg_vocab_free(pg_vocab *v)
{
    if (!v)
        return;
    free(v->index);
    free(v->vec);
    free(v->off);
    free(v->len);
    free(v->text);
    free(v->slot);
    memset(v, 0, sizeof *v);
}

static int reserve_words(pg_vocab *v, size_t want, pg_err *err)
{
    if (want <= v->cap)
        return 0;
    if (want > ((size_t)1 << 31) || want > (size_t)-1 / sizeof(float) / v->dim)
        return pg_err_fail(err, "vocabulary of %zu words is too large", want);
    int64_t *ni = realloc(v->index, want * sizeof *ni);
    if (ni) v->index = ni;
    float *nv = ni ? realloc(v->vec, want * v->dim * sizeof *nv) : NULL;
    if (nv) v->vec = nv;
    size_t *no = nv ? realloc(v->off, want * sizeof *no) : NULL;
    if (no) v->off = no;
    uint32_t *nl = no ? realloc(v->len, want * sizeof *nl) : NULL;
    if (nl) v->len = nl;
    if (!nl)
        return pg_err_fail(err, "out of memory for a vocabulary of %zu words of %zu values", want,
                       v->dim);
    v->cap = want;
    return 0;
}

/* A slot holds the word's position + 1 (low 32 bits) and the high 32 bits
 * of its hash, so a probe compares words only when the tags match: a
 * 400 000-word table is larger than the caches, and comparing a word means
 * touching two more arrays. */
static inline uint64_t slot_entry(uint64_t h, size_t pos)
{
    return (h & 0xFFFFFFFF00000000ull) | (uint64_t)(pos + 1);
}

static int rehash(pg_vocab *v, size_t nslot, pg_err *err)
{
    uint64_t *ns = calloc(nslot, sizeof *ns);
    if (!ns)
        return pg_err_fail(err, "out of memory for a hash table of %zu slots", nslot);
    for (size_t i = 0; i < v->n; i++) {
        uint64_t hv = pg_hash64(v->text + v->off[i], v->len[i], 0);
        size_t h = (size_t)hv & (nslot - 1);
        while (ns[h])
            h = (h + 1) & (nslot - 1);
        ns[h] = slot_entry(hv, i);
    }
    free(v->slot);
    v->slot = ns;
    v->nslot = nslot;
    return 0;
}

/* Slot of word (hash h) or of the empty slot where it would go. */
static size_t probe(const pg_vocab *v, const char *word, size_t len, uint64_t h, long *pos)
{
    size_t i = (size_t)h & (v->nslot - 1);
    uint64_t tag = h & 0xFFFFFFFF00000000ull;
    uint64_t e;
    *pos = -1;
    while ((e = v->slot[i]) != 0) {
        if ((e & 0xFFFFFFFF00000000ull) == tag) {
            size_t k = (size_t)(uint32_t)e - 1;
            if (v->len[k] == len && memcmp(v->text + v->off[k], word, len) == 0) {
                *pos = (long)k;
                return i;
            }
        }
        i = (i + 1) & (v->nslot - 1);
    }
    return i;
}

long pg_vocab_find(const pg_vocab *v, const char *word, size_t len)
{
    if (!v->nslot)
        return -1;
    long pos;
    probe(v, word, len, pg_hash64(word, len, 0), &pos);
    return pos;
}

/* Adds a word (hash h) whose vector is already in row v->n (capacity
 * reserved). 0 added, 1 already present (row v->n is left to be
 * overwritten). */
static int add_row(pg_vocab *v, const char *word, size_t len, uint64_t h, int64_t index,
                   pg_err *err)
{
    if (len > UINT32_MAX / 2)
        return pg_err_fail(err, "word of %zu bytes is too long", len);
    long pos = -1;
    size_t slot = v->nslot ? probe(v, word, len, h, &pos) : 0;
    if (pos >= 0) {
        v->duplicates++;
        return 1;
    }
    if (2 * (v->n + 1) > v->nslot) {
        if (rehash(v, v->nslot ? v->nslot * 2 : 2048, err))
            return -1;
        slot = probe(v, word, len, h, &pos);
    }
    if (v->text_len + len + 1 > v->text_cap) {
        size_t nc = v->text_cap ? v->text_cap * 2 : 16384;
        while (nc < v->text_len + len + 1)
            nc *= 2;
        char *nt = realloc(v->text, nc);
        if (!nt)
            return pg_err_fail(err, "out of memory for vocabulary words");
        v->text = nt;
        v->text_cap = nc;
    }
    size_t i = v->n;
    memcpy(v->text + v->text_len, word, len);
    v->text[v->text_len + len] = '\0';
    v->off[i] = v->text_len;
    v->len[i] = (uint32_t)len;
    v->text_len += len + 1;
    v->index[i] = index;
    v->slot[slot] = slot_entry(h, i);
    v->n++;
    return 0;
}

int pg_vocab_add(pg_vocab *v, const char *word, size_t len, int64_t index, const float *vec,
                 pg_err *err)
{
    if (len > UINT32_MAX / 2)
        return pg_err_fail(err, "word of %zu bytes is too long", len);
    if (pg_vocab_find(v, word, len) >= 0) {
        v->duplicates++;
        return 1;
    }
    if (v->n == v->cap && reserve_words(v, v->cap ? v->cap * 2 : 1024, err))
        return -1;
    memcpy(v->vec + v->n * v->dim, vec, v->dim * sizeof *vec);
    return add_row(v, word, len, pg_hash64(word, len, 0), index, err);
}

static inline int is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

#ifdef PG_VOCAB_SSE2
static const double pow10_frac[9] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8};
static const uint64_t pow10_int[9] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000,
                                      100000000};
/* The byte constants of parse_plain (with AVX2 enabled, gcc otherwise
 * rebuilds each splat from an immediate on every call). */
static const unsigned char splat[5][16] __attribute__((aligned(16))) = {
    {9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9},
    {4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {' ', ' ', ' ', ' ', ' ', ' ', ' ', ' ', ' ', ' ', ' ', ' ', ' ', ' ', ' ', ' '},
    {'0', '0', '0', '0', '0', '0', '0', '0', '0', '0', '0', '0', '0', '0', '0', '0'},
    {'.', '.', '.', '.', '.', '.', '.', '.', '.', '.', '.', '.', '.', '.', '.', '.'},
};
#define SPLAT(i) _mm_load_si128((const __m128i *)(const void *)splat[i])

/* The value of the n (1..8) digits at p (8 bytes readable). */
static inline uint64_t digits8(const char *p, int n)
{
    uint64_t v;
    memcpy(&v, p, sizeof v);
    v = (v ^ 0x3030303030303030ull) << (8 * (8 - n)); /* leading zeros fill the word */
    v = v * 10 + (v >> 8);
    v = (((v & 0x000000FF000000FFull) * (100 + (1000000ull << 32))) +
         (((v >> 16) & 0x000000FF000000FFull) * (1 + (10000ull << 32)))) >> 32;
    return v;
}

/* The common shape of a vector value, [-]d{1,8}.d{1,8} followed by a
 * space or newline, read from one 16-byte load: the field's end, digits
 * and point come from byte masks, so the next field's position does not
 * wait for this one's digits (pg_numparse finds the end digit run by digit
 * run, which made every value wait for the one before). m / 10^f with both
 * exact is the correctly rounded double, as in pg_numparse; anything else
 * returns NULL for the general path. 24 bytes must be readable at p. */
static inline const char *parse_plain(const char *p, float *out)
{
    __m128i x = _mm_loadu_si128((const __m128i *)(const void *)p);
    __m128i t = _mm_sub_epi8(x, SPLAT(0)); /* \t \n \v \f \r -> 0..4 */
    __m128i sp = _mm_or_si128(_mm_cmpeq_epi8(x, SPLAT(2)), _mm_cmpeq_epi8(_mm_min_epu8(t, SPLAT(1)), t));
    unsigned ends = (unsigned)_mm_movemask_epi8(sp);
    if (!ends)
        return NULL;
    int len = __builtin_ctz(ends);
    __m128i d = _mm_sub_epi8(x, SPLAT(3));
    unsigned digits = (unsigned)_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_min_epu8(d, SPLAT(0)), d));
    unsigned dots = (unsigned)_mm_movemask_epi8(_mm_cmpeq_epi8(x, SPLAT(4)));
    int neg = p[0] == '-';
    unsigned field = (1u << len) - 1;
    dots &= field;
    if (((digits | dots | (unsigned)neg) & field) != field || !dots || (dots & (dots - 1)))
        return NULL;
    int point = __builtin_ctz(dots);
    int nd = point - neg, fd = len - point - 1;
    if (nd < 1 || fd < 1 || nd > 8 || fd > 8)
        return NULL;
    uint64_t m = digits8(p + neg, nd) * pow10_int[fd] + digits8(p + point + 1, fd);
    double v = (double)m / pow10_frac[fd];
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    bits |= (uint64_t)neg << 63; /* a sign branch mispredicts on random signs */
    memcpy(&v, &bits, sizeof v);
    *out = (float)v; /* < 1e8: finite */
    return p + len;
}
#endif

enum { VALUES_OK, VALUES_TOO_MANY, VALUES_BAD };

/* The values of one line, [q, eol), into row (dim floats): *count read,
 * *at where it stopped (at the extra or bad value on error). */
static int parse_values(float *row, size_t dim, const char *q, const char *eol,
                        const char *end, size_t *count, const char **at)
{
    size_t k = 0;
    int rc = VALUES_OK;
    for (;;) {
        while (q < eol && is_space(*q))
            q++;
        if (q == eol)
            break;
        if (k == dim) {
            rc = VALUES_TOO_MANY;
            break;
        }
#ifdef PG_VOCAB_SSE2
        if (end - q >= 24) {
            const char *r = parse_plain(q, &row[k]);
            if (r) {
                k++;
                q = r;
                continue;
            }
        }
#endif
        /* Numbers cannot span a newline, so the parser may look past eol
         * (its fast path wants a few bytes of slack). */
        double d;
        const char *r = pg_numparse(q, end, &d);
        float f = r ? (float)d : 0.0f; /* the float nearest the double Python reads */
        if (!r || r > eol || (r < eol && !is_space(*r)) || !isfinite(f)) {
            rc = VALUES_BAD;
            break;
        }
        row[k++] = f;
        q = r;
    }
    *count = k;
    *at = q;
    return rc;
}

int pg_vocab_parse_value(const char **pp, const char *end, float *out)
{
    double d;
    const char *q = pg_numparse(*pp, end, &d);
    if (!q || (q < end && !is_space(*q) && *q != '\n'))
        return -1;
    float f = (float)d; /* nearest float to the double Python reads */
    if (!isfinite(f))
        return -1;
    *out = f;
    *pp = q;
    return 0;
}

/* Is [p, q) an unsigned decimal integer? */
static int is_uint(const char *p, const char *q, size_t *val)
{
    if (p == q || q - p > 12)
        return 0;
    size_t v = 0;
    for (; p < q; p++) {
        if (*p < '0' || *p > '9')
            return 0;
        v = v * 10 + (size_t)(*p - '0');
    }
    *val = v;
    return 1;
}

/* Fields of the line [p, eol): count and, for the first two, their bounds. */
static size_t count_fields(const char *p, const char *eol, const char **f0, const char **f0e,
                           const char **f1, const char **f1e)
{
    size_t n = 0;
    while (p < eol) {
        while (p < eol && is_space(*p))
            p++;
        if (p == eol)
            break;
        const char *s = p;
        while (p < eol && !is_space(*p))
            p++;
        if (n == 0) { *f0 = s; *f0e = p; }
        if (n == 1) { *f1 = s; *f1e = p; }
        n++;
    }
    return n;
}

int pg_vocab_parse(pg_vocab *v, const char *buf, size_t len, const char *name, size_t dim,
                   pg_err *err)
{
    memset(v, 0, sizeof *v);
    const char *p = buf, *end = buf + len;
    size_t line = 0;
    size_t header_count = 0;
    int first = 1;
    int reserved = 0;
    size_t dup_warned = 0;
    int64_t next_index = 2;

    /* A NUL byte means binary data (or UTF-16): say so, rather than report
     * a value cut short at the NUL. */
    const char *nul = len ? memchr(buf, '\0', len) : NULL;
    if (nul) {
        size_t nl = 1;
        for (const char *c = buf; c < nul; c++)
            nl += *c == '\n';
        return pg_err_fail(err, "%s:%zu: NUL byte at offset %zu: expected a text vector file, found "
                       "binary data", name, nl, (size_t)(nul - buf));
    }

    /* A UTF-8 byte-order mark (Windows editors write one) is not part of the
     * first word: kept, it made that word (often "the") silently unknown.
     * The reference's Python would keep it too; skipping it is a noted
     * deviation (docs/pg-text.md). */
    if (len >= 3 && memcmp(buf, "\xef\xbb\xbf", 3) == 0)
        p += 3;

    while (p < end) {
        const char *eol = memchr(p, '\n', (size_t)(end - p));
        if (!eol)
            eol = end;
        line++;
        const char *q = p;
        while (q < eol && is_space(*q))
            q++;
        if (q == eol) { /* blank line */
            p = eol + 1;
            continue;
        }
        if (first) {
            const char *a = NULL, *ae = NULL, *b = NULL, *be = NULL;
            size_t nf = count_fields(q, eol, &a, &ae, &b, &be);
            size_t c = 0, hd = 0;
            if (nf == 2 && is_uint(a, ae, &c) && is_uint(b, be, &hd)) {
                /* word2vec header `count dim` */
                if (hd == 0 || hd > PG_VOCAB_MAX_DIM)
                    goto fail_dim_header;
                if (dim && dim != hd) {
                    pg_err_fail(err, "%s:%zu: the header gives dimension %zu, expected %zu", name,
                            line, hd, dim);
                    goto fail;
                }
                dim = hd;
                header_count = c;
                first = 0;
                if (pg_vocab_init(v, dim, err))
                    goto fail;
                p = eol + 1;
                continue;
            }
            if (nf < 2) {
                pg_err_fail(err, "%s:%zu: expected `word v1 ... vD`, found a word without values", name,
                        line);
                goto fail;
            }
            if (!dim)
                dim = nf - 1;
            first = 0;
            if (pg_vocab_init(v, dim, err))
                goto fail;
        }
        if (!reserved) {
            /* Reserve from the file size: each value takes >= 2 bytes. A
             * header's count is trusted only as far as the file can hold
             * that many lines (a 30-byte file announcing 10^11 words must
             * not reserve gigabytes); the arrays grow if it was short. */
            size_t est = header_count ? header_count : len / (dim * 8 + 8) + 16;
            size_t fits = len / (2 * dim + 2) + 16;
            if (est > fits)
                est = fits;
            if (est > ((size_t)1 << 26))
                est = (size_t)1 << 26;
            if (reserve_words(v, est, err))
                goto fail;
            size_t ns = 2048;
            while (ns < 2 * est)
                ns *= 2;
            if (rehash(v, ns, err))
                goto fail;
            reserved = 1;
        }
        const char *w = q;
        while (q < eol && !is_space(*q))
            q++;
        size_t wlen = (size_t)(q - w);
        /* The values go straight into the next row; a duplicate's row is
         * overwritten by the next line. */
        if (v->n == v->cap && reserve_words(v, v->cap * 2, err)) {
            pg_err_prefix(err, "%s:%zu", name, line);
            goto fail;
        }
        /* The word's slot is a cache miss (the table outgrows the caches):
         * fetch it while the values are parsed. */
        uint64_t wh = pg_hash64(w, wlen, 0);
        __builtin_prefetch(&v->slot[(size_t)wh & (v->nslot - 1)]);
        float *row = v->vec + v->n * dim;
        size_t k;
        const char *at;
        int vr = parse_values(row, dim, q, eol, end, &k, &at);
        if (vr == VALUES_TOO_MANY) {
            const char *fa, *fae, *fb, *fbe;
            size_t more = count_fields(at, eol, &fa, &fae, &fb, &fbe);
            pg_err_fail(err, "%s:%zu: %zu values for '%.*s', expected %zu", name, line, dim + more,
                    (int)(wlen > 60 ? 60 : wlen), w, dim);
            goto fail;
        }
        if (vr == VALUES_BAD) {
            const char *ve = at;
            while (ve < eol && !is_space(*ve))
                ve++;
            pg_err_fail(err, "%s:%zu: value %zu of '%.*s' is not a finite number: '%.*s'", name, line,
                    k + 1, (int)(wlen > 60 ? 60 : wlen), w, (int)(ve - at > 40 ? 40 : ve - at), at);
            goto fail;
        }
        if (k != dim) {
            pg_err_fail(err, "%s:%zu: %zu values for '%.*s', expected %zu", name, line, k,
                    (int)(wlen > 60 ? 60 : wlen), w, dim);
            goto fail;
        }
        int rc = add_row(v, w, wlen, wh, next_index, err);
        if (rc < 0) {
            pg_err_prefix(err, "%s:%zu", name, line);
            goto fail;
        }
        if (rc == 1) {
            if (dup_warned < MAX_DUP_WARNINGS) {
                long firstpos = pg_vocab_find(v, w, wlen);
                pg_err_warn(err, "%s:%zu: duplicate word '%.*s' (first at index %lld); keeping the first "
                        "occurrence (the reference would shift every later index)",
                        name, line, (int)(wlen > 60 ? 60 : wlen), w,
                        (long long)v->index[firstpos]);
            }
            dup_warned++;
        } else {
            next_index++;
        }
        p = eol + 1;
    }
    if (first) {
        if (!dim) {
            pg_err_fail(err, "%s: no word vectors (empty file)", name);
            return -1;
        }
        if (pg_vocab_init(v, dim, err))
            return -1;
    }
    if (v->n == 0) {
        pg_vocab_free(v);
        return pg_err_fail(err, "%s: no word vectors (only a header)", name);
    }
    if (dup_warned > MAX_DUP_WARNINGS)
        pg_err_warn(err, "%s: %zu duplicate words in all; the first occurrence of each is kept", name,
                dup_warned);
    if (header_count && header_count != v->n + v->duplicates)
        pg_err_warn(err, "%s: the header announces %zu words, the file has %zu", name, header_count,
                v->n + v->duplicates);
    v->header_count = header_count;
    return 0;

fail_dim_header:
    pg_err_fail(err, "%s:%zu: header dimension out of range (1..%d)", name, line, PG_VOCAB_MAX_DIM);
fail:
    pg_vocab_free(v);
    return -1;
}

int pg_vocab_load(pg_vocab *v, const char *path, size_t dim, pg_err *err)
{
    memset(v, 0, sizeof *v);
    pg_file f;
    if (pg_file_read(&f, path, PG_FILE_MAX_BYTES, err))
        return -1;
    int rc = pg_vocab_parse(v, f.data, f.size, path, dim, err);
    pg_file_free(&f);
    return rc;
}
