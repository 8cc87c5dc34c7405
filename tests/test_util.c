/* Tests of the small utilities: hashing, npy round trip, file reads. */
#include "check.h"
#include "util/pg_file.h"
#include "util/pg_hash.h"
#include "util/pg_mat.h"
#include "util/pg_npy.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void test_hash(void)
{
    char a[17], b[17];
    pg_hash_str("hello", a);
    pg_hash_str("hello", b);
    CHECK(strcmp(a, b) == 0);
    pg_hash_str("hellp", b);
    CHECK(strcmp(a, b) != 0);
    CHECK(strlen(a) == 16);
    /* Every length up to 100 and every byte position matters. */
    unsigned char buf[100];
    memset(buf, 7, sizeof buf);
    int distinct = 1;
    uint64_t prev = pg_hash64(buf, 0, 0);
    for (size_t n = 1; n <= sizeof buf; n++) {
        uint64_t h = pg_hash64(buf, n, 0);
        if (h == prev) distinct = 0;
        prev = h;
    }
    CHECK(distinct);
    uint64_t base = pg_hash64(buf, sizeof buf, 0);
    int all_change = 1;
    for (size_t i = 0; i < sizeof buf; i++) {
        buf[i] ^= 1;
        if (pg_hash64(buf, sizeof buf, 0) == base) all_change = 0;
        buf[i] ^= 1;
    }
    CHECK(all_change);
}

static void test_npy_roundtrip(void)
{
    pg_err err = {0};
    float v[6] = {1, -2.5f, 3, 4, 5e-8f, 6};
    char path[512];
    snprintf(path, sizeof path, "%s/a.npy", check_tmpdir());
    CHECK(pg_npy_write_f32(path, 2, 2, 3, v, &err) == 0);
    pg_npy a;
    CHECK(pg_npy_read(&a, path, &err) == 0);
    CHECK(a.ndim == 2 && a.rows == 2 && a.cols == 3);
    int same = 1;
    for (int i = 0; i < 6; i++)
        if (a.data[i] != v[i]) same = 0;
    CHECK(same);
    pg_npy_free(&a);

    /* A reference fixture (float64) reads with its shape. */
    CHECK(pg_npy_read(&a, check_data("parity-ref/positions.npy"), &err) == 0);
    CHECK(a.rows == 600 && a.cols == 78);
    pg_npy_free(&a);
    CHECK(pg_npy_read(&a, check_data("parity-ref/beats.npy"), &err) == 0);
    CHECK(a.ndim == 1 && a.rows == 56);
    pg_npy_free(&a);

    /* Truncated data and a foreign file are errors with the file named. */
    pg_file f;
    CHECK(pg_file_read(&f, path, 1 << 20, &err) == 0);
    CHECK(pg_npy_parse(&a, f.data, f.size - 4, "cut.npy", &err) == -1);
    CHECK(strstr(err.msg, "cut.npy") && strstr(err.msg, "truncated"));
    CHECK(pg_npy_parse(&a, "hello world!", 12, "x.npy", &err) == -1);
    CHECK(strstr(err.msg, "expected a .npy") != NULL);
    pg_file_free(&f);
}

static void test_file_limits(void)
{
    pg_err err = {0};
    pg_file f;
    CHECK(pg_file_read(&f, "/nonexistent/x", 100, &err) == -1);
    CHECK(strstr(err.msg, "/nonexistent/x: cannot open") != NULL);
    CHECK(pg_file_read(&f, check_data("parity-inputs/parity_clip.tsv"), 10, &err) == -1);
    CHECK(strstr(err.msg, "limit") != NULL);
    CHECK(pg_file_read(&f, "tests", 100, &err) == -1);
    CHECK(strstr(err.msg, "directory") != NULL);
}

static void test_mat(void)
{
    pg_err err = {0};
    pg_mat m;
    CHECK(pg_mat_init(&m, 3, 4, &err) == 0);
    CHECK(m.data && m.data[11] == 0.0f);
    pg_mat_free(&m);
    CHECK(pg_mat_init(&m, (size_t)1 << 40, (size_t)1 << 40, &err) == -1);
    pg_mat_labels l;
    CHECK(pg_mat_labels_init(&l, 2, &err) == 0);
    CHECK(pg_mat_labels_setf(&l, 0, &err, "x_%d", 1) == 0);
    CHECK(pg_mat_labels_setf(&l, 1, &err, "y") == 0);
    CHECK(pg_mat_labels_find(&l, "y") == 1 && pg_mat_labels_find(&l, "x_1") == 0 && pg_mat_labels_find(&l, "z") == -1);
    pg_mat_labels_free(&l);
}

int main(void)
{
    test_hash();
    test_npy_roundtrip();
    test_file_limits();
    test_mat();
    return check_report("test_util");
}
