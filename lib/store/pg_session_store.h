/* pg_session_store: the sessions of a dataset (table session, from each
 * split's metadata.csv) and what registration records of their clips: the
 * path of each source file (clip_source). Also the sessions a split's
 * main-agent clips belong to, which generation runs over. */
#ifndef PG_SESSION_STORE_H
#define PG_SESSION_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "dataset/pg_metadata.h"
#include "store/pg_store.h"
#include "util/pg_err.h"

/* Inserts or replaces one session row per metadata row, in row order,
 * inside the caller's transaction. 0 done; -1 when the statement cannot be
 * prepared (no row was tried); -2 when a row cannot be written (the rows
 * before it are written). A message is set either way: pg-register tells
 * the two apart because it reports the file's session count only once its
 * rows were tried. */
int pg_session_store_put(pg_store *s, const char *split, const pg_metadata *m, pg_err *err);

/* Records the path of a clip's source file (kind: bvh, wav, tsv). A new
 * row gets hash "" and bytes -1 until a stage hashes the file; an existing
 * one keeps its hash and bytes and only takes the path. */
int pg_session_store_put_source(pg_store *s, int64_t clip, const char *kind, const char *path,
                                pg_err *err);

/* The sessions of a split that have a main-agent clip, in name order, as
 * a fresh array *out of *n names (free it; on error it may hold the names
 * read so far). */
int pg_session_store_main_sessions(pg_store *s, const char *split, char (**out)[128], size_t *n,
                                   pg_err *err);

#endif
