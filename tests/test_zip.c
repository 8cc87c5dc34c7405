/* ZIP (.npz) writer and reader: round trip, CRC, damaged archives. */
#include "check.h"
#include "util/pg_file.h"
#include "util/pg_npy.h"
#include "util/pg_zip.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(void)
{
    pg_err e = {0};
    /* CRC-32 of "123456789" is the standard check value. */
    CHECK(pg_zip_crc32("123456789", 9) == 0xcbf43926u);

    float a[4] = {1, 2, 3, 4};
    void *npy;
    size_t len;
    CHECK(pg_npy_encode_f32(&npy, &len, 2, 2, 2, a, &e) == 0);
    pg_zip z;
    pg_zip_init(&z);
    CHECK(pg_zip_add(&z, "Audio.npy", npy, len, &e) == 0);
    CHECK(pg_zip_add(&z, "Motion.npy", "xyz", 3, &e) == 0);
    char path[512];
    snprintf(path, sizeof path, "%s/t.npz", check_tmpdir());
    CHECK(pg_zip_finish(&z, path, &e) == 0);
    pg_zip_free(&z);

    pg_file f;
    CHECK(pg_file_read(&f, path, 1 << 20, &e) == 0);
    const void *d;
    size_t n;
    CHECK(pg_zip_find(f.data, f.size, "Audio.npy", &d, &n, "t.npz", &e) == 0);
    CHECK(n == len && memcmp(d, npy, len) == 0);
    pg_npy arr;
    CHECK(pg_npy_parse(&arr, d, n, "Audio", &e) == 0 && arr.rows == 2 && arr.data[3] == 4.0);
    pg_npy_free(&arr);
    CHECK(pg_zip_find(f.data, f.size, "Motion.npy", &d, &n, "t.npz", &e) == 0 && n == 3);
    CHECK(pg_zip_find(f.data, f.size, "Phase.npy", &d, &n, "t.npz", &e) == 1);
    /* Damage: truncated archive, garbage. */
    CHECK(pg_zip_find(f.data, f.size - 30, "Audio.npy", &d, &n, "t.npz", &e) == -1);
    CHECK(pg_zip_find("garbage garbage garbage!", 24, "Audio.npy", &d, &n, "g.npz", &e) == -1);
    CHECK(strstr(e.msg, "g.npz: not a zip archive") != NULL);
    /* A central directory pointing past the end. */
    char *bad = malloc(f.size);
    memcpy(bad, f.data, f.size);
    bad[f.size - 6] = (char)0xff; /* central directory offset */
    bad[f.size - 5] = (char)0xff;
    CHECK(pg_zip_find(bad, f.size, "Audio.npy", &d, &n, "b.npz", &e) == -1);
    free(bad);
    pg_file_free(&f);
    free(npy);
    return check_report("test_zip");
}
