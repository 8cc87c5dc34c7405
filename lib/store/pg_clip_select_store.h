/* pg_clip_select_store: the clip ids a program's command line names
 * (--session, --clip, --all), read from the clip table. */
#ifndef PG_CLIP_SELECT_STORE_H
#define PG_CLIP_SELECT_STORE_H

#include <stddef.h>
#include "store/pg_store.h"

typedef enum pg_clip_select_by {
    PG_CLIP_SELECT_SESSION, /* both clips of a session, by name */
    PG_CLIP_SELECT_NAME,    /* the clip of that name (none or one) */
    PG_CLIP_SELECT_ALL      /* every clip, by name; arg unused */
} pg_clip_select_by;

/* The ids in *ids[0..*n) (NULL and 0 when none match); free(*ids). */
int pg_clip_select_store_ids(pg_store *s, pg_clip_select_by by, const char *arg, int64_t **ids,
                             size_t *n, pg_err *err);

/* The main-agent clips of a split (NULL: every split), by name: *ids
 * malloc'ed (the caller frees it, also on error), *n entries. */
int pg_clip_select_store_main_agents(pg_store *s, const char *split, int64_t **ids, size_t *n,
                             pg_err *err);

#endif
