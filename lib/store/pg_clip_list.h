/* pg_clip_list: lists of clip ids out of the clip table, for executables
 * that loop over clips. */
#ifndef PG_CLIP_LIST_H
#define PG_CLIP_LIST_H

#include <stddef.h>
#include <stdint.h>
#include "store/pg_store.h"

/* The main-agent clips of a split (NULL: every split), by name: *ids
 * malloc'ed (the caller frees it, also on error), *n entries. */
int pg_clip_list_main_agents(pg_store *s, const char *split, int64_t **ids, size_t *n,
                             pg_err *err);

#endif
