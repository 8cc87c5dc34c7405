/* pg_norm_store: normalisation statistics (table norm_stats): the mean and
 * standard deviation per column of a feature over a split's clips, keyed
 * by the data of the clips they were computed from, so an unchanged split
 * is not computed again. */
#ifndef PG_NORM_STORE_H
#define PG_NORM_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "store/pg_store.h"
#include "util/pg_err.h"

/* The input key of statistics of a feature over clips: the data hashes of
 * the clips' matrices chained in clip order (a clip without the feature
 * adds nothing), as 16 hex digits. */
int pg_norm_store_key(pg_store *s, const char *feature, const int64_t *clips, size_t n,
                      char key[17], pg_err *err);

/* *current = 1 when norm_stats holds the statistics of feature over
 * split/role (NULL: both roles) made from the data of key. */
int pg_norm_store_current(pg_store *s, const char *feature, const char *split, const char *role,
                          const char *key, int *current, pg_err *err);

typedef struct pg_norm_stats {
    const char *feature, *split;
    const char *role;       /* NULL: both roles (stored as '') */
    size_t cols;
    const float *mean, *std; /* cols each */
    size_t frames, clips;
    const char *input_hash;  /* pg_norm_store_key */
    const char *labels_json; /* JSON array of the cols labels */
} pg_norm_stats;

/* Inserts or replaces statistics, inside the caller's transaction. */
int pg_norm_store_put(pg_store *s, const pg_norm_stats *ns, pg_err *err);

#endif
