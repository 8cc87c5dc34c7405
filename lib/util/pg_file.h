/* pg_file: whole-file reads with a size bound.
 *
 * Inputs (BVH, TSV, vector files) are read into memory in one go: it is the
 * fastest path for the parsers, and the bound keeps a huge or endless input
 * (a device, a FIFO) from allocating without limit. The buffer is always
 * NUL-terminated one byte past size, so text parsers may stop at NUL. */
#ifndef PG_FILE_H
#define PG_FILE_H

#include <stddef.h>
#include "util/pg_err.h"

#define PG_FILE_MAX_BYTES ((size_t)4 << 30) /* 4 GiB */

typedef struct pg_file {
    char *data;  /* size bytes + a terminating NUL */
    size_t size;
} pg_file;

int pg_file_read(pg_file *f, const char *path, size_t max_bytes, pg_err *err);
void pg_file_free(pg_file *f);

/* Checks that path names a readable regular file before a stage reads it
 * (a FIFO would block, a device never ends). The message says what was
 * expected and why it is not that: "x.bvh: cannot read: expected a BVH file
 * (No such file or directory)". */
int pg_file_check_input(const char *path, const char *expected, pg_err *err);

/* Writes a buffer to path atomically: a temporary file in the same folder,
 * fsync, rename. */
int pg_file_write_atomic(const char *path, const void *data, size_t size, pg_err *err);

#endif
