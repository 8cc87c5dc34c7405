/* bench_vocab: a glove.6B.50d-sized vector file (400 000 words x 50) in a
 * temporary folder: parse time, first import into a fresh store, a later
 * run that recognises the file without reading it, a clip's lookup of a
 * few hundred distinct tokens, and loading the whole stored vocabulary. */
#include "check.h"
#include "pg_numparse.h"
#include "pg_store.h"
#include "pg_vocab.h"
#include "pg_vocab_store.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define WORDS 400000
#define DIM 50

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

/* Words like GloVe's: lower-case letters, some punctuation and digits. */
static int make_word(char *w, unsigned i)
{
    static const char al[] = "abcdefghijklmnopqrstuvwxyz";
    int n = 0;
    unsigned len = 2 + (unsigned)(next() % 8);
    for (unsigned k = 0; k < len; k++)
        w[n++] = al[next() % 26];
    n += snprintf(w + n, 16, "%u", i); /* unique */
    return n;
}

int main(void)
{
    char path[600], db[600];
    snprintf(path, sizeof path, "%s/glove.bench.50d.txt", check_tmpdir());
    snprintf(db, sizeof db, "%s/bench.db", check_tmpdir());
    double t0 = now();
    FILE *f = fopen(path, "w");
    if (!f) {
        perror(path);
        return 1;
    }
    char line[2048], w[64];
    char **some = calloc(500, sizeof *some);
    for (unsigned i = 0; i < WORDS; i++) {
        int n = make_word(w, i);
        int len = 0;
        memcpy(line, w, (size_t)n);
        len = n;
        for (int k = 0; k < DIM; k++) {
            double v = ((double)(next() % 2000001) - 1000000.0) / 1e6 * 1.5;
            line[len++] = ' ';
            len += (int)pg_numfmt(line + len, v, 5);
        }
        line[len++] = '\n';
        fwrite(line, 1, (size_t)len, f);
        if (i % 800 == 0 && i / 800 < 500) {
            w[n] = '\0';
            some[i / 800] = strdup(w);
        }
    }
    fclose(f);
    double t1 = now();
    printf("generated %d x %d vector file in %.2f s\n", WORDS, DIM, t1 - t0);

    pg_err e = {{0}};
    pg_vocab v;
    t0 = now();
    if (pg_vocab_load(&v, path, 0, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return 1;
    }
    t1 = now();
    printf("parse only (read + numbers + hash table): %.3f s, %zu words\n", t1 - t0, v.n);
    pg_vocab_free(&v);

    pg_store s;
    if (pg_store_open(&s, db, 0, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return 1;
    }
    pg_vocab_ref ref;
    t0 = now();
    if (pg_vocab_store_ensure(&s, path, 0, &ref, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return 1;
    }
    t1 = now();
    printf("first import into a fresh store: %.3f s (imported %d, %zu words)\n", t1 - t0,
           ref.imported, ref.words);
    pg_store_close(&s);

    /* A later run: open, recognise the file, look up 500 tokens. */
    t0 = now();
    if (pg_store_open(&s, db, 0, &e) || pg_vocab_store_ensure(&s, path, 0, &ref, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return 1;
    }
    double t2 = now();
    pg_vocab sub;
    if (pg_vocab_store_subset(&s, &ref, some, 500, &sub, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return 1;
    }
    t1 = now();
    printf("later run: open + recognise %.4f s (file read: %d), 500 token lookups %.4f s "
           "(%zu found)\n", t2 - t0, ref.read_file, t1 - t2, sub.n);
    pg_vocab_free(&sub);
    t0 = now();
    if (pg_vocab_store_load(&s, &ref, &v, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return 1;
    }
    t1 = now();
    printf("load the whole stored vocabulary: %.3f s (%zu words)\n", t1 - t0, v.n);
    pg_vocab_free(&v);
    pg_store_close(&s);
    for (int i = 0; i < 500; i++)
        free(some[i]);
    free(some);
    return 0;
}
