/* test_fuzz_corpus: every fuzz target (tests/fuzz/fuzz_<reader>.c) run over
 * its committed seed corpus (tests/fuzz/corpus/<reader>/) and over the
 * inputs of past findings (tests/fuzz/regress/<reader>/), in the ordinary
 * build and under `make asan`. A target aborts on a broken invariant and the
 * sanitizers catch what the fuzzer would; here each input must simply come
 * back. The regression inputs name what they once did in their file names
 * (docs/reliability.md lists them). */
#define PG_FUZZ_REPLAY 1
#include "check.h"

#include "fuzz/fuzz_audio.c"
#include "fuzz/fuzz_bvh.c"
#include "fuzz/fuzz_joints.c"
#include "fuzz/fuzz_metadata.c"
#include "fuzz/fuzz_npy.c"
#include "fuzz/fuzz_store.c"
#include "fuzz/fuzz_tsv.c"
#include "fuzz/fuzz_vocab.c"

#include "util/pg_file.h"

#include <dirent.h>
#include <string.h>

typedef int (*target_fn)(const uint8_t *, size_t);

static const struct {
    const char *reader;
    target_fn fn;
} targets[] = {
    {"audio", pg_fuzz_audio},       {"bvh", pg_fuzz_bvh},   {"joints", pg_fuzz_joints},
    {"metadata", pg_fuzz_metadata}, {"npy", pg_fuzz_npy},   {"store", pg_fuzz_store},
    {"tsv", pg_fuzz_tsv},           {"vocab", pg_fuzz_vocab},
};

/* Runs fn over every file of dir; returns how many ran (-1: no folder). */
static long replay_dir(const char *dir, target_fn fn)
{
    DIR *d = opendir(dir);
    if (!d)
        return -1;
    long n = 0;
    struct dirent *de;
    while ((de = readdir(d)) != NULL) {
        if (de->d_name[0] == '.')
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        pg_file f;
        pg_err e;
        if (pg_file_read(&f, path, (size_t)16 << 20, &e) != 0) {
            CHECK(!"corpus file readable");
            fprintf(stderr, "%s\n", e.msg);
            continue;
        }
        CHECK(fn((const uint8_t *)f.data, f.size) == 0);
        pg_file_free(&f);
        n++;
    }
    closedir(d);
    return n;
}

int main(void)
{
    setenv("PG_QUIET", "1", 1);
    for (size_t i = 0; i < sizeof targets / sizeof targets[0]; i++) {
        char dir[256];
        snprintf(dir, sizeof dir, "tests/fuzz/corpus/%s", targets[i].reader);
        long n = replay_dir(dir, targets[i].fn);
        CHECK(n > 0); /* every target has seeds */
        snprintf(dir, sizeof dir, "tests/fuzz/regress/%s", targets[i].reader);
        (void)replay_dir(dir, targets[i].fn);
    }
    /* The empty input reaches every reader too. */
    for (size_t i = 0; i < sizeof targets / sizeof targets[0]; i++)
        CHECK(targets[i].fn((const uint8_t *)"", 0) == 0);
    return check_report("test_fuzz_corpus");
}
