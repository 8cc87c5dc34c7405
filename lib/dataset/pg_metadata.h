/* pg_metadata: a split's metadata.csv (GENEA 2023): a header row, then one
 * row per session. The session name is the column named like "prefix" (or
 * the first column); speaker ids and "has fingers" flags are recognised by
 * name for each role; every other column is kept as JSON. Unknown or missing
 * columns are tolerated; a row with more fields than the header, an empty
 * session name or a duplicate session is an error naming the line. */
#ifndef PG_METADATA_H
#define PG_METADATA_H

#include <stddef.h>
#include "util/pg_err.h"

typedef struct pg_meta_row {
    char *session;
    char *main_speaker;      /* NULL when absent */
    int main_fingers;        /* 1, 0, or -1 when absent */
    char *interloc_speaker;
    int interloc_fingers;
    char *extra_json;        /* {"col":"value",...} of the other columns */
    size_t line;             /* 1-based line of the row */
} pg_meta_row;

typedef struct pg_metadata {
    pg_meta_row *rows;
    size_t nrows;
} pg_metadata;

int pg_metadata_parse(pg_metadata *m, const char *text, size_t len, const char *name, pg_err *err);
int pg_metadata_read(pg_metadata *m, const char *path, pg_err *err);
void pg_metadata_free(pg_metadata *m);

#endif
