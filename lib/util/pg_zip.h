/* pg_zip: writes uncompressed ZIP archives, which is what NumPy's .npz is
 * (numpy.savez stores members without compression). Members are buffered
 * in memory and written in one atomic file write by pg_zip_finish. */
#ifndef PG_ZIP_H
#define PG_ZIP_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"

typedef struct pg_zip_entry {
    char *name;
    uint32_t crc;
    uint64_t size;
    uint64_t offset; /* of the local header */
} pg_zip_entry;

typedef struct pg_zip {
    unsigned char *buf; /* the archive so far */
    size_t len, cap;
    pg_zip_entry *entries;
    size_t nentries;
} pg_zip;

void pg_zip_init(pg_zip *z);
int pg_zip_add(pg_zip *z, const char *name, const void *data, size_t size, pg_err *err);
/* Appends the central directory and writes the archive to path atomically. */
int pg_zip_finish(pg_zip *z, const char *path, pg_err *err);
void pg_zip_free(pg_zip *z);

uint32_t pg_zip_crc32(const void *data, size_t len);



/* Finds a stored (uncompressed) member of an in-memory ZIP archive by name
 * through the central directory. 0 found (*data points into buf), 1 absent,
 * -1 malformed or compressed (message set). */
int pg_zip_find(const void *buf, size_t len, const char *member, const void **data,
                size_t *size, const char *name, pg_err *err);

#endif
