/* test_reliability: regression tests for what fuzzing and the bad-input
 * matrix found (docs/reliability.md, "Findings"), one block per finding. */
#include "check.h"
#include "motion/pg_bvh.h"
#include "util/pg_file.h"
#include "text/pg_glove_align.h"
#include "dataset/pg_metadata.h"
#include "motion/pg_motion.h"
#include "store/pg_store.h"
#include "text/pg_tsv.h"
#include "text/pg_vocab.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* F1 (fuzz_vocab, out-of-memory): a word2vec header announcing 10^11 words
 * reserved 2^26 words (1.5 GB) up front from a 40-byte file. The header is
 * now trusted only as far as the file could hold that many lines. */
static void header_count_is_bounded(void)
{
    const char *text = "100000000000 4\nthe 1 2 3 4\n";
    pg_vocab v;
    pg_err e = {0};
    CHECK(pg_vocab_parse(&v, text, strlen(text), "w2v.txt", 0, &e) == 0);
    CHECK(v.n == 1 && v.dim == 4 && v.header_count == 100000000000ULL);
    CHECK(v.cap < 4096);
    pg_vocab_free(&v);
    /* the header still sizes a real file right: 3000 words, all kept */
    size_t cap = 3000 * 32 + 32, len = 0;
    char *big = malloc(cap);
    len += (size_t)snprintf(big + len, cap - len, "3000 2\n");
    for (int i = 0; i < 3000; i++)
        len += (size_t)snprintf(big + len, cap - len, "w%d %d 1\n", i, i);
    CHECK(pg_vocab_parse(&v, big, len, "w2v.txt", 0, &e) == 0);
    CHECK(v.n == 3000 && pg_vocab_find(&v, "w2999", 5) == 2999);
    pg_vocab_free(&v);
    free(big);
}

/* F4 (bad-input matrix, vectors): a NUL byte in a vector file was reported
 * as "value 2 of 'the' is not a finite number: '2'" (the value printed up to
 * the NUL). Binary data is now named as such, with its line. */
static void vectors_with_nul(void)
{
    pg_vocab v;
    pg_err e = {0};
    CHECK(pg_vocab_parse(&v, "the 1 2\nof 3 4\0\n", 16, "v.txt", 0, &e) == -1);
    CHECK_MSG(strstr(e.msg, "v.txt:2: NUL byte at offset 14: expected a text vector file, found binary data") != NULL,
              "got '%s'", e.msg);
    CHECK(pg_vocab_parse(&v, "\xff\xfet\0h\0e\0", 8, "u16.txt", 0, &e) == -1);
    CHECK_MSG(strstr(e.msg, "u16.txt:1: NUL byte at offset 3") != NULL, "got '%s'", e.msg);
}

/* F5 (bad-input matrix, metadata.csv): a quote left open swallowed the rest
 * of the file into one session name ("x,1\ny,2\n..."), silently. */
static void metadata_open_quote(void)
{
    pg_metadata m;
    pg_err e = {0};
    const char *t = "prefix,a\nok,1\n\"x,1\ny,2\n";
    CHECK(pg_metadata_parse(&m, t, strlen(t), "metadata.csv", &e) == -1);
    CHECK_MSG(strstr(e.msg, "metadata.csv:3: a quoted field runs to the end of the file") != NULL,
              "got '%s'", e.msg);
    const char *q = "prefix,a\n\"x\ny\",1\nz,\"2\"\n";
    CHECK(pg_metadata_parse(&m, q, strlen(q), "metadata.csv", &e) == 0);
    CHECK(m.nrows == 2 && strcmp(m.rows[0].session, "x\ny") == 0 && m.rows[1].line == 4);
    pg_metadata_free(&m);
}

/* F6 (bad-input matrix, full disk): `pg-store export ... -o /dev/full`
 * succeeded: the atomic write renamed its temporary file over the device
 * node (as root, /dev/full became a regular file). Targets that are not
 * regular files are now written in place, so the error shows; a symlink to
 * a regular file keeps being a symlink. */
static void atomic_write_targets(void)
{
    pg_err e = {0};
    struct stat st;
    if (stat("/dev/full", &st) == 0 && S_ISCHR(st.st_mode)) {
        CHECK(pg_file_write_atomic("/dev/full", "abc", 3, &e) == -1);
        CHECK_MSG(strstr(e.msg, "/dev/full: write error: No space left on device") != NULL, "got '%s'", e.msg);
        CHECK(stat("/dev/full", &st) == 0 && S_ISCHR(st.st_mode));
    }
    CHECK(pg_file_write_atomic("/dev/null", "abc", 3, &e) == 0);
    CHECK(stat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode));
    char real[512], link[512], dir[512];
    snprintf(real, sizeof real, "%s/real.txt", check_tmpdir());
    snprintf(link, sizeof link, "%s/link.txt", check_tmpdir());
    snprintf(dir, sizeof dir, "%s/adir", check_tmpdir());
    CHECK(pg_file_write_atomic(real, "old", 3, &e) == 0);
    CHECK(symlink(real, link) == 0);
    CHECK(pg_file_write_atomic(link, "new!", 4, &e) == 0);
    CHECK(lstat(link, &st) == 0 && S_ISLNK(st.st_mode));
    pg_file f;
    CHECK(pg_file_read(&f, real, 100, &e) == 0 && f.size == 4 && memcmp(f.data, "new!", 4) == 0);
    pg_file_free(&f);
    CHECK(mkdir(dir, 0755) == 0);
    CHECK(pg_file_write_atomic(dir, "x", 1, &e) == -1);
    CHECK_MSG(strstr(e.msg, "adir: is a directory, expected a file to write") != NULL, "got '%s'", e.msg);
}

/* F7 (bad-input matrix, read-only store / missing folder): a WAL store on
 * read-only media could not even be read ("not a phasegest store (or
 * damaged): unable to open database file"), a stage on it or a store in a
 * missing folder got the same puzzling message. Now: read-only opens fall
 * back to an immutable open, writers are told what is not writable. (The
 * read-only mount itself is exercised by tests/cli/badinput_store.sh.) */
static void store_open_messages(void)
{
    pg_store st;
    pg_err e = {0};
    char path[512];
    snprintf(path, sizeof path, "%s/no/such/folder/s.db", check_tmpdir());
    CHECK(pg_store_open(&st, path, 0, &e) == -1);
    CHECK_MSG(strstr(e.msg, "s.db: cannot open store: cannot create it (its folder: No such file or directory)") != NULL,
              "got '%s'", e.msg);
    if (geteuid() == 0)
        return; /* root writes anywhere: the folder case needs another user */
    char dir[400];
    snprintf(dir, sizeof dir, "%.300s/rostore", check_tmpdir());
    snprintf(path, sizeof path, "%s/s.db", dir);
    CHECK(mkdir(dir, 0755) == 0);
    CHECK(pg_store_open(&st, path, 0, &e) == 0);
    pg_store_close(&st); /* WAL: -wal and -shm are removed on the last close */
    CHECK(chmod(path, 0444) == 0 && chmod(dir, 0555) == 0);
    CHECK(pg_store_open(&st, path, 0, &e) == -1);
    CHECK_MSG(strstr(e.msg, "s.db: cannot write to the store: Permission denied") != NULL, "got '%s'", e.msg);
    CHECK_MSG(pg_store_open(&st, path, PG_STORE_READONLY, &e) == 0, "%s", e.msg);
    int64_t id;
    CHECK(pg_store_clip_find(&st, "none", &id, &e) == 1);
    pg_store_close(&st);
    chmod(dir, 0755);
}

/* F2 (fuzz_tsv, UBSan): a transcript row ending at 4e105 s made the frame
 * index conversion in pg_glove_align overflow int64 (undefined behaviour);
 * one ending at 10^6 s asked for gigabytes of frames. The TSV reader now
 * refuses times beyond a day (PG_TSV_MAX_SECONDS, fixed by the text
 * stage's owner), so no such row reaches the alignment. */
static void transcript_times_are_bounded(void)
{
    const char *cases[] = {"0\t4e105\tthe\n", "0\t1\tthe\n1\t1000000\tthe\n", "86400.5\t86401\tthe\n"};
    const char *want[] = {"t.tsv:1: end time 4e+105 s is beyond 86400 s (a day)",
                          "t.tsv:2: end time 1e+06 s is beyond 86400 s (a day)",
                          "t.tsv:1: start time 86400.5 s is beyond 86400 s (a day)"};
    pg_err e = {0};
    for (int k = 0; k < 3; k++) {
        pg_tsv t;
        memset(&e, 0, sizeof e);
        CHECK(pg_tsv_parse(&t, cases[k], strlen(cases[k]), "t.tsv", &e) == -1);
        CHECK_MSG(strstr(e.msg, want[k]) != NULL, "got '%s'", e.msg);
    }
    /* an hour-long transcript aligns (108 000 frames) */
    pg_vocab v;
    CHECK(pg_vocab_parse(&v, "the 1 2\n", 8, "v.txt", 0, &e) == 0);
    pg_tsv t;
    const char *longer = "0\t1\tthe\n3000\t3600\tthe\n";
    CHECK(pg_tsv_parse(&t, longer, strlen(longer), "t.tsv", &e) == 0);
    pg_glove g;
    CHECK(pg_glove_align(&t, &v, 30.0, "t.tsv", &g, &e) == 0);
    CHECK(g.frames.rows == 108000);
    pg_glove_align_free(&g);
    pg_tsv_free(&t);
    pg_vocab_free(&v);
}

/* F3 (bad-input matrix, "10^6 joints"): joint sets were checked for
 * duplicates and resolved against the skeleton with n^2 strcmp: a "*" set
 * over a 60 000-joint BVH took 74 s in pg-motion. Now O(n log n), with the
 * same messages. */
static void jointsets_scale(void)
{
    pg_jointset s;
    pg_err e = {0};
    const char *dup[] = {"a", "b", "c", "b", "a"};
    CHECK(pg_motion_jointset_from_names(&s, dup, 5, &e) == -1);
    CHECK_MSG(strstr(e.msg, "joint 'b' is listed twice") != NULL, "got '%s'", e.msg);
    const char *dup2[] = {"x", "y", "y", "x", "x"};
    CHECK(pg_motion_jointset_from_names(&s, dup2, 5, &e) == -1);
    CHECK_MSG(strstr(e.msg, "joint 'y' is listed twice") != NULL, "got '%s'", e.msg);
    const char *ok[] = {"c", "a", "b"};
    CHECK(pg_motion_jointset_from_names(&s, ok, 3, &e) == 0);
    CHECK(s.n == 3 && strcmp(s.names[0], "c") == 0 && strcmp(s.names[2], "b") == 0);

    /* names resolve to their joints in the set's order */
    const char *bvh = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
                      "JOINT d\n{\nOFFSET 0 1 0\nCHANNELS 0\n}\nJOINT b\n{\nOFFSET 0 1 0\nCHANNELS 0\n}\n"
                      "JOINT c\n{\nOFFSET 0 1 0\nCHANNELS 0\n}\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n";
    pg_bvh b;
    CHECK(pg_bvh_parse(&b, bvh, strlen(bvh), "dup.bvh", NULL, &e) == 0);
    size_t idx[3];
    CHECK(pg_motion_jointset_resolve(&s, &b, "dup.bvh", "positions", idx, &e) == 0);
    CHECK(idx[0] == 3 && idx[1] == 0 && idx[2] == 2);
    const char *missing[] = {"b", "zz"};
    pg_jointset s2;
    CHECK(pg_motion_jointset_from_names(&s2, missing, 2, &e) == 0);
    CHECK(pg_motion_jointset_resolve(&s2, &b, "dup.bvh", "vq", idx, &e) == -1);
    CHECK_MSG(strstr(e.msg, "dup.bvh: joint 'zz' of the vq joint set is not in the skeleton") != NULL,
              "got '%s'", e.msg);
    pg_motion_jointset_free(&s2);
    pg_motion_jointset_free(&s);
    pg_bvh_free(&b);

    /* 65 536 joints (the parser's bound): "*" and resolve in well under a
     * second; quadratic took minutes */
    size_t nj = 65535, cap = nj * 48 + 256, len = 0;
    char *text = malloc(cap);
    len += (size_t)snprintf(text + len, cap - len, "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
    for (size_t i = 0; i < nj; i++)
        len += (size_t)snprintf(text + len, cap - len, "JOINT j%zu\n{\nOFFSET 0 1 0\nCHANNELS 0\n}\n", i);
    len += (size_t)snprintf(text + len, cap - len, "}\nMOTION\nFrames: 0\nFrame Time: 0.1\n");
    CHECK_MSG(pg_bvh_parse(&b, text, len, "wide.bvh", NULL, &e) == 0, "%s", e.msg);
    free(text);
    double t0 = now_s();
    CHECK(pg_motion_jointset_all(&s, &b, &e) == 0);
    size_t *all = malloc(s.n * sizeof *all);
    CHECK(pg_motion_jointset_resolve(&s, &b, "wide.bvh", "positions", all, &e) == 0);
    double dt = now_s() - t0;
    CHECK_MSG(dt < 5.0, "65536-joint set took %.1f s", dt);
    CHECK(s.n == nj + 1 && all[nj] == nj);
    free(all);
    pg_motion_jointset_free(&s);
    pg_bvh_free(&b);
}

int main(void)
{
    setenv("PG_QUIET", "1", 1);
    header_count_is_bounded();
    transcript_times_are_bounded();
    vectors_with_nul();
    metadata_open_quote();
    atomic_write_targets();
    store_open_messages();
    jointsets_scale();
    return check_report("test_reliability");
}
