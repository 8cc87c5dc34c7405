/* pg_catalog_store: what a store holds, for listing: the schema version,
 * row counts, the clips and the features (pg-store info, clips, features),
 * and the clips of a split (pg-dataset).
 *
 * The listings keep every value as the text SQLite gives for it (a REAL
 * fps reads "30.0"), because they are printed as they are; NULL stays
 * NULL. On a read error partway they keep the rows read before it (free
 * them either way), so a listing can print what it read before failing. */
#ifndef PG_CATALOG_STORE_H
#define PG_CATALOG_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "store/pg_store.h"
#include "util/pg_err.h"

/* The store's schema version (PRAGMA user_version). */
int pg_catalog_store_schema_version(pg_store *s, int *v, pg_err *err);

/* The number of rows of a table, one of the schema's (not user input): a
 * damaged table is an error ("cannot count TABLE"), not an empty one. */
int pg_catalog_store_count(pg_store *s, const char *table, int64_t *n, pg_err *err);

typedef struct pg_catalog_store_clip {
    char *name, *split, *role, *frames, *fps, *samples;
} pg_catalog_store_clip;

typedef struct pg_catalog_store_clips {
    pg_catalog_store_clip *v;
    size_t n;
} pg_catalog_store_clips;

/* Every clip, in name order. */
int pg_catalog_store_clips_list(pg_store *s, pg_catalog_store_clips *out, pg_err *err);
void pg_catalog_store_clips_free(pg_catalog_store_clips *c);

typedef struct pg_catalog_store_feature {
    char *clip, *name, *rows, *cols, *stage, *code_version;
} pg_catalog_store_feature;

typedef struct pg_catalog_store_features {
    pg_catalog_store_feature *v;
    size_t n;
} pg_catalog_store_features;

/* The features of one clip (by name), or of every clip when clip is NULL,
 * in clip then feature name order. */
int pg_catalog_store_features_list(pg_store *s, const char *clip, pg_catalog_store_features *out,
                                   pg_err *err);
void pg_catalog_store_features_free(pg_catalog_store_features *f);

typedef struct pg_catalog_store_split {
    int64_t *ids;
    char **names;
    size_t n;
} pg_catalog_store_split;

/* The clips of a split, of one role (NULL: both), and only those having
 * a feature (NULL: all), in name order. Nothing is kept on error. */
int pg_catalog_store_split_clips(pg_store *s, const char *split, const char *role,
                                 const char *feature, pg_catalog_store_split *out, pg_err *err);
void pg_catalog_store_split_free(pg_catalog_store_split *c);

#endif
