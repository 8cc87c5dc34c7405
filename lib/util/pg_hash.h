/* pg_hash: content hashes for change detection.
 *
 * A 64-bit, four-lane multiply-rotate hash (the XXH64 construction), fast
 * enough (several GB/s) that hashing a whole BVH costs well under a
 * millisecond. Hashes are shown as 16 lowercase hex digits. They detect
 * change, they are not a security boundary. */
#ifndef PG_HASH_H
#define PG_HASH_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"

uint64_t pg_hash64(const void *data, size_t len, uint64_t seed);

/* Writes 16 hex digits and a NUL into out[17]. */
void pg_hash_hex(uint64_t h, char out[17]);

/* Hash of a whole file, as hex; -1 with a message if it cannot be read. */
int pg_hash_file(const char *path, char out[17], pg_err *err);

/* Hash of a NUL-terminated string, as hex. */
void pg_hash_str(const char *s, char out[17]);

#endif
