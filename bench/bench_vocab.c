/* bench_vocab: a glove.6B.50d-sized vector file (400 000 words x 50) in a
 * temporary folder: parse time, first import into a fresh store, a later
 * run that recognises the file without reading it, a clip's lookup of a
 * few hundred distinct tokens, and loading the whole stored vocabulary.
 * Each figure is the best and the median of RUNS runs, wall and CPU time
 * (the machine may be shared: CPU time shows what the work itself costs;
 * wall time includes waiting for the disk and for other processes). */
#include "check.h"
#include "util/pg_numparse.h"
#include "store/pg_store.h"
#include "text/pg_vocab.h"
#include "store/pg_vocab_store.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define WORDS 400000
#define DIM 50
#define RUNS 5

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double cpu_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Best and median of n timings, then sorted in place. */
static void summary(const char *what, double *wall, double *cpu, int n, const char *unit_note)
{
    qsort(wall, (size_t)n, sizeof *wall, cmp_double);
    qsort(cpu, (size_t)n, sizeof *cpu, cmp_double);
    printf("%-44s wall best %.4f s median %.4f s | CPU best %.4f s median %.4f s%s\n", what,
           wall[0], wall[n / 2], cpu[0], cpu[n / 2], unit_note);
}

static void remove_store(const char *db)
{
    char p[700];
    unlink(db);
    snprintf(p, sizeof p, "%s-wal", db);
    unlink(p);
    snprintf(p, sizeof p, "%s-shm", db);
    unlink(p);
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
    size_t bytes = 0;
    for (unsigned i = 0; i < WORDS; i++) {
        int n = make_word(w, i);
        int len = 0;
        memcpy(line, w, (size_t)n);
        len = n;
        for (int k = 0; k < DIM; k++) {
            double v = ((double)(next() % 2000001) - 1000000.0) / 1e6 * 1.5;
            line[len++] = ' ';
            len += (int)pg_numparse_fmt(line + len, v, 5);
        }
        line[len++] = '\n';
        fwrite(line, 1, (size_t)len, f);
        bytes += (size_t)len;
        if (i % 800 == 0 && i / 800 < 500) {
            w[n] = '\0';
            some[i / 800] = strdup(w);
        }
    }
    fclose(f);
    double t1 = now();
    printf("generated %d x %d vector file (%.1f MB) in %.2f s; %d runs each\n", WORDS, DIM,
           (double)bytes / 1e6, t1 - t0, RUNS);

    pg_err e = {0};
    double wall[RUNS], cpu[RUNS];
    pg_vocab v;
    size_t nwords = 0;
    for (int r = 0; r < RUNS; r++) {
        t0 = now();
        double c0 = cpu_now();
        if (pg_vocab_load(&v, path, 0, &e)) {
            fprintf(stderr, "%s\n", e.msg);
            return 1;
        }
        cpu[r] = cpu_now() - c0;
        wall[r] = now() - t0;
        nwords = v.n;
        pg_vocab_free(&v);
    }
    char note[64];
    snprintf(note, sizeof note, " (%zu words)", nwords);
    summary("parse only (read + numbers + hash table):", wall, cpu, RUNS, note);

    pg_store s;
    pg_vocab_ref ref;
    for (int r = 0; r < RUNS; r++) {
        remove_store(db);
        if (pg_store_open(&s, db, 0, &e)) {
            fprintf(stderr, "%s\n", e.msg);
            return 1;
        }
        t0 = now();
        double c0 = cpu_now();
        if (pg_vocab_store_ensure(&s, path, 0, &ref, &e)) {
            fprintf(stderr, "%s\n", e.msg);
            return 1;
        }
        pg_store_close(&s); /* the import is done when the store is closed */
        cpu[r] = cpu_now() - c0;
        wall[r] = now() - t0;
        if (!ref.imported) {
            fprintf(stderr, "bench_vocab: the file was not imported\n");
            return 1;
        }
    }
    summary("first import into a fresh store (+ close):", wall, cpu, RUNS, "");

    /* A later run: open, recognise the file, look up 500 tokens. */
    double lw[RUNS], lc[RUNS];
    size_t found = 0;
    int read_file = 1;
    for (int r = 0; r < RUNS; r++) {
        t0 = now();
        double c0 = cpu_now();
        if (pg_store_open(&s, db, 0, &e) || pg_vocab_store_ensure(&s, path, 0, &ref, &e)) {
            fprintf(stderr, "%s\n", e.msg);
            return 1;
        }
        wall[r] = now() - t0;
        cpu[r] = cpu_now() - c0;
        read_file = ref.read_file;
        pg_vocab sub;
        t0 = now();
        c0 = cpu_now();
        if (pg_vocab_store_subset(&s, &ref, some, 500, &sub, &e)) {
            fprintf(stderr, "%s\n", e.msg);
            return 1;
        }
        lw[r] = now() - t0;
        lc[r] = cpu_now() - c0;
        found = sub.n;
        pg_vocab_free(&sub);
        pg_store_close(&s);
    }
    snprintf(note, sizeof note, " (file read: %d)", read_file);
    summary("later run: open + recognise the file:", wall, cpu, RUNS, note);
    snprintf(note, sizeof note, " (%zu found)", found);
    summary("later run: 500 token lookups:", lw, lc, RUNS, note);

    if (pg_store_open(&s, db, 0, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return 1;
    }
    for (int r = 0; r < RUNS; r++) {
        t0 = now();
        double c0 = cpu_now();
        if (pg_vocab_store_load(&s, &ref, &v, &e)) {
            fprintf(stderr, "%s\n", e.msg);
            return 1;
        }
        wall[r] = now() - t0;
        cpu[r] = cpu_now() - c0;
        nwords = v.n;
        pg_vocab_free(&v);
    }
    snprintf(note, sizeof note, " (%zu words)", nwords);
    summary("load the whole stored vocabulary:", wall, cpu, RUNS, note);
    pg_store_close(&s);
    for (int i = 0; i < 500; i++)
        free(some[i]);
    free(some);
    return 0;
}
