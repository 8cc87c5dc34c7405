/* test_vocab_import: the fast paths of the vector import.
 *
 * pg_vocab_parse reads the common value shape ([-]d.d, up to 8 digits each
 * side) from byte masks and everything else through pg_numparse; every
 * value must be bit-for-bit the float nearest strtod's double, whichever
 * path read it, and malformed values must get the same messages. The store
 * import sorts words by an 8-byte prefix and keeps the vectors in
 * page-sized rows; a stored vocabulary must give back exactly what was
 * parsed, by lookup and by loading it whole. */
#include "store/pg_store_sql.h"
#include "check.h"
#include "store/pg_store.h"
#include "text/pg_vocab.h"
#include "store/pg_vocab_store.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static uint64_t rng = 0x2545F4914F6CDD1Dull;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

/* A random number in one of many shapes, most of them the common one. */
static int make_value(char *s)
{
    int n = 0;
    unsigned shape = (unsigned)(next() % 10);
    if (next() % 2)
        s[n++] = '-';
    else if (shape == 9)
        s[n++] = '+';
    int nd = (int)(next() % (shape < 6 ? 9 : 12));          /* 0..8 mostly */
    int fd = (int)(next() % (shape < 6 ? 9 : 20));
    if (shape < 6 && nd == 0)
        nd = 1;
    for (int i = 0; i < nd; i++)
        s[n++] = (char)('0' + next() % 10);
    if (shape != 7 || fd) {
        s[n++] = '.';
        for (int i = 0; i < fd; i++)
            s[n++] = (char)('0' + next() % 10);
    }
    if (nd == 0 && fd == 0)
        s[n++] = '0';
    if (shape == 8)
        n += snprintf(s + n, 8, "e%d", (int)(next() % 60) - 40);
    s[n] = '\0';
    return n;
}

static const char *const seps[] = {" ", " ", " ", " ", "\t", "  ", " \t "};

static void test_values(void)
{
    enum { LINES = 3000, DIM = 13 };
    size_t cap = (size_t)LINES * DIM * 48 + 64;
    char *text = malloc(cap);
    float *want = malloc(sizeof(float) * LINES * DIM);
    char (*tok)[40] = malloc(sizeof *tok * LINES * DIM);
    size_t len = 0;
    for (int l = 0; l < LINES; l++) {
        len += (size_t)snprintf(text + len, cap - len, "w%d", l);
        for (int k = 0; k < DIM; k++) {
            char *t = tok[l * DIM + k];
            make_value(t);
            len += (size_t)snprintf(text + len, cap - len, "%s%s",
                                    seps[next() % (sizeof seps / sizeof seps[0])], t);
            want[l * DIM + k] = (float)strtod(t, NULL);
        }
        /* the last line ends at the end of the buffer, without a newline */
        if (l + 1 < LINES)
            len += (size_t)snprintf(text + len, cap - len, "%s", next() % 8 ? "\n" : "\r\n");
    }
    pg_vocab v;
    pg_err e = {0};
    CHECK_MSG(pg_vocab_parse(&v, text, len, "r.txt", 0, &e) == 0, "%s", e.msg);
    CHECK(v.n == LINES && v.dim == DIM);
    size_t bad = 0, first = 0;
    for (size_t i = 0; i < (size_t)LINES * DIM && v.n == LINES; i++) {
        uint32_t a, b;
        memcpy(&a, &v.vec[i], 4);
        memcpy(&b, &want[i], 4);
        if (a != b && bad++ == 0)
            first = i;
    }
    CHECK_MSG(bad == 0, "%zu values differ from strtod; first '%s': %.9g, want %.9g", bad,
              tok[first], (double)v.vec[first], (double)want[first]);
    pg_vocab_free(&v);

    /* Signs and zeros through the fast path (24 bytes of slack follow). */
    const char *zeros = "z -0.0 0.0 -0.000000 00000001.5 -12345678.87654321 0.00000001\n"
                        "pad 1.0 1.0 1.0 1.0 1.0 1.0\n";
    CHECK(pg_vocab_parse(&v, zeros, strlen(zeros), "z.txt", 0, &e) == 0);
    CHECK(v.n == 2 && signbit(v.vec[0]) && v.vec[0] == 0.0f && !signbit(v.vec[1]) &&
          signbit(v.vec[2]) && v.vec[3] == 1.5f && v.vec[4] == (float)-12345678.87654321 &&
          v.vec[5] == (float)0.00000001);
    pg_vocab_free(&v);

    /* Malformed values: the messages of the general path, wherever they are. */
    static const char *const badv[] = {"1.2.3", "-", "1-2", "0x10", ".", "1e", "--1", "1.5x",
                                       "12345678.123456789z", "-.", "+-1", "1.0e+", "nan"};
    for (size_t i = 0; i < sizeof badv / sizeof badv[0]; i++) {
        char buf[256], msg[128];
        snprintf(buf, sizeof buf, "a 0.5 %s 0.25\nb 0.125 0.5 0.75\nc 1.5 2.5 3.5\n", badv[i]);
        snprintf(msg, sizeof msg, "v.txt:1: value 2 of 'a' is not a finite number: '%s'", badv[i]);
        int rc = pg_vocab_parse(&v, buf, strlen(buf), "v.txt", 0, &e);
        CHECK_MSG(rc == -1 && strstr(e.msg, msg), "'%s': rc %d, '%s'", badv[i], rc, e.msg);
    }
    free(text);
    free(want);
    free(tok);
}

/* Words sharing long prefixes, differing only past byte 8, and of every
 * length: the sorted import must still find each one. */
static void test_store_roundtrip(void)
{
    enum { N = 2500, DIM = 7 };
    char path[600], db[600];
    snprintf(path, sizeof path, "%s/words.txt", check_tmpdir());
    snprintf(db, sizeof db, "%s/words.db", check_tmpdir());
    FILE *f = fopen(path, "w");
    CHECK(f != NULL);
    if (!f)
        return;
    static const char *const stems[] = {"internat", "internationally", "a", "ab", "abcdefgh",
                                        "abcdefghi", "\xc3\xa9t\xc3\xa9", "zz", "0", "-"};
    for (int i = 0; i < N; i++) {
        const char *st = stems[i % 10];
        if (i < 10)
            fprintf(f, "%s", st); /* the stems themselves */
        else
            fprintf(f, "%s%d", st, i);
        for (int k = 0; k < DIM; k++)
            fprintf(f, " %d.%03d", (int)(i % 7) - 3, (i * 7 + k * 13) % 1000);
        fprintf(f, "\n");
    }
    fprintf(f, "ab -1 -1 -1 -1 -1 -1 -1\n"); /* a duplicate: first kept */
    fclose(f);

    pg_vocab v;
    pg_err e = {0};
    CHECK(pg_vocab_load(&v, path, 0, &e) == 0 && v.n == N && v.duplicates == 1);
    pg_store s;
    CHECK(pg_store_open(&s, db, 0, &e) == 0);
    pg_vocab_ref ref;
    CHECK_MSG(pg_vocab_store_ensure(&s, path, 0, &ref, &e) == 0, "%s", e.msg);
    CHECK(ref.imported && ref.words == N && ref.duplicates == 1 && ref.dim == DIM &&
          ref.row_vectors >= 1);

    /* Every word by lookup, in file order, plus ones that are absent. */
    char **tok = malloc(sizeof *tok * (N + 3));
    for (size_t i = 0; i < N; i++)
        tok[i] = (char *)pg_vocab_word(&v, i);
    tok[N] = "internat0";
    tok[N + 1] = "abcdefg";
    tok[N + 2] = "";
    pg_vocab sub;
    CHECK_MSG(pg_vocab_store_subset(&s, &ref, tok, N + 3, &sub, &e) == 0, "%s", e.msg);
    CHECK(sub.n == N);
    size_t wrong = 0;
    for (size_t i = 0; i < v.n && sub.n == N; i++) {
        long p = pg_vocab_find(&sub, pg_vocab_word(&v, i), v.len[i]);
        if (p < 0 || sub.index[p] != v.index[i] ||
            memcmp(pg_vocab_vec(&sub, (size_t)p), pg_vocab_vec(&v, i), DIM * sizeof(float)))
            wrong++;
    }
    CHECK_MSG(wrong == 0, "%zu words looked up wrong", wrong);
    pg_vocab_free(&sub);

    /* Loaded whole: the same words, indices and vectors, in index order. */
    pg_vocab all;
    CHECK_MSG(pg_vocab_store_load(&s, &ref, &all, &e) == 0, "%s", e.msg);
    CHECK(all.n == v.n && memcmp(all.index, v.index, v.n * sizeof *v.index) == 0 &&
          memcmp(all.vec, v.vec, v.n * DIM * sizeof(float)) == 0);
    wrong = 0;
    for (size_t i = 0; i < v.n && all.n == v.n; i++)
        if (strcmp(pg_vocab_word(&all, i), pg_vocab_word(&v, i)) != 0)
            wrong++;
    CHECK(wrong == 0);
    pg_vocab_free(&all);

    /* One vector row per row_vectors words; the B-trees are sound. */
    sqlite3_stmt *st;
    CHECK(pg_store_prepare(&s, &st, "SELECT count(*) FROM vocab_vector", &e) == 0);
    CHECK(sqlite3_step(st) == SQLITE_ROW &&
          (size_t)sqlite3_column_int64(st, 0) == (N + ref.row_vectors - 1) / ref.row_vectors);
    sqlite3_finalize(st);
    CHECK(pg_store_prepare(&s, &st, "PRAGMA integrity_check", &e) == 0);
    CHECK(sqlite3_step(st) == SQLITE_ROW &&
          strcmp((const char *)sqlite3_column_text(st, 0), "ok") == 0);
    sqlite3_finalize(st);

    /* A damaged vector row is an error naming the word, not a silent miss. */
    CHECK(pg_store_exec(&s, "UPDATE vocab_vector SET vectors = x'00' WHERE first_idx = 2", &e) == 0);
    char *one[] = {(char *)pg_vocab_word(&v, 0)};
    CHECK(pg_vocab_store_subset(&s, &ref, one, 1, &sub, &e) == -1 &&
          strstr(e.msg, "has no stored vector of 28 bytes"));
    CHECK(pg_vocab_store_load(&s, &ref, &all, &e) == -1 &&
          strstr(e.msg, "vector row at index 2 is malformed"));
    CHECK(pg_store_exec(&s, "DELETE FROM vocab_vector WHERE first_idx = 2", &e) == 0);
    CHECK(pg_vocab_store_subset(&s, &ref, one, 1, &sub, &e) == -1 &&
          strstr(e.msg, "has no stored vector"));
    pg_vocab_ref broken = ref;
    broken.row_vectors = 0;
    CHECK(pg_vocab_store_subset(&s, &broken, one, 1, &sub, &e) == -1 &&
          strstr(e.msg, "damaged description"));
    free(tok);
    pg_store_close(&s);
    pg_vocab_free(&v);
}

int main(void)
{
    test_values();
    test_store_roundtrip();
    return check_report("test_vocab_import");
}
