/* fuzz_metadata: a split's metadata.csv (pg_metadata_parse) on arbitrary
 * bytes; rows that parse have a non-empty session name and JSON extras. */
#include "fuzz_target.h"
#include "dataset/pg_metadata.h"

FUZZ_TARGET(metadata)
{
    pg_metadata m;
    pg_err e = {0};
    if (pg_metadata_parse(&m, (const char *)data, size, "metadata.csv", &e) != 0) {
        FUZZ_ASSERT(e.msg[0] != '\0');
        return 0;
    }
    for (size_t i = 0; i < m.nrows; i++) {
        FUZZ_ASSERT(m.rows[i].session && m.rows[i].session[0]);
        FUZZ_ASSERT(m.rows[i].extra_json && m.rows[i].extra_json[0] == '{');
    }
    pg_metadata_free(&m);
    return 0;
}
