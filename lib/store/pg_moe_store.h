/* pg_moe_store: the motion generator's data read out of the store — one
 * clip's features (pg_moe_data's pg_moe_clip), a split's main-agent clips
 * as a training set, and what generation needs to know about the state
 * features (their labels, the 6D rotation feature and its convention). The
 * samples and batches built from them are pg_moe_data's, which knows
 * nothing of SQLite. */
#ifndef PG_MOE_STORE_H
#define PG_MOE_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "models/moe/pg_moe_data.h"
#include "store/pg_store.h"
#include "util/pg_err.h"

/* Loads clip `id`'s features: the control always; with_motion also the
 * state and phases (which must all have the same number of rows). A
 * missing feature fails naming the clip, the feature and the stage that
 * makes it; so do a state/phase row mismatch and an empty control. */
int pg_moe_store_clip_load(pg_moe_clip *c, pg_store *s, int64_t id, const pg_moe_features *f,
                           int with_motion, pg_err *err);

/* The main-agent clips of `split` that have the first state feature, in
 * name order, loaded raw (not normalised) into set (initialised by the
 * caller); *key hashes their names and data, *skipped counts the
 * main-agent clips of the split without that feature. */
int pg_moe_store_split_load(pg_store *s, const char *split, const pg_moe_features *f,
                            pg_moe_set *set, uint64_t *key, size_t *skipped, pg_err *err);

/* What generation needs to know about the data, besides the architecture. */
typedef struct pg_moe_store_info {
    char rot6d[PG_MOE_NAME_MAX];  /* the state feature holding 6D rotations ("" none) */
    char convention[16];          /* its rot6d_convention */
    double fps;                   /* frame rate of the clip */
    char *labels;                 /* state column labels, comma-separated (owned) */
} pg_moe_store_info;

/* The rot6d state feature, its convention and the state labels of clip. */
int pg_moe_store_info_get(pg_moe_store_info *di, pg_store *s, const pg_moe_features *f,
                          int64_t clip, pg_err *err);
void pg_moe_store_info_free(pg_moe_store_info *di);

#endif
