/* fuzz_npy: .npy images (pg_npy_parse) and .npz archives (pg_zip_find, then
 * the member's .npy) on arbitrary bytes: what `pg-store import` reads. */
#include "fuzz_target.h"
#include "util/pg_npy.h"
#include "util/pg_zip.h"

FUZZ_TARGET(npy)
{
    pg_err e = {0};
    pg_npy a;
    if (pg_npy_parse(&a, data, size, "fuzz.npy", &e) == 0) {
        FUZZ_ASSERT(a.ndim == 1 || a.ndim == 2);
        FUZZ_ASSERT(a.rows == 0 || a.cols == 0 || a.data != NULL);
        pg_npy_free(&a);
    }
    const void *member;
    size_t msize;
    if (pg_zip_find(data, size, "x.npy", &member, &msize, "fuzz.npz", &e) == 0) {
        FUZZ_ASSERT((const uint8_t *)member >= data && msize <= size &&
                    (const uint8_t *)member + msize <= data + size);
        if (pg_npy_parse(&a, member, msize, "fuzz.npz:x", &e) == 0)
            pg_npy_free(&a);
    }
    return 0;
}
