/* pg_store: the SQLite feature store.
 *
 * One database file holds every clip, feature matrix and row-shaped product
 * (words, phrases, beats, blocks, ...) of every stage, plus models. Opening
 * applies forward migrations from schemas/ (compiled in), sets WAL mode, a
 * busy timeout and foreign keys. Writers take the write lock up front
 * (BEGIN IMMEDIATE) so concurrent stages under `make -j` queue instead of
 * failing with "database is locked". A stage writes one clip's results in
 * one transaction: on any error it rolls back and the store is as before.
 *
 * This header names no SQLite type but the opaque handle: executables use
 * the typed functions of the store's modules (one per table family). The
 * modules themselves write their SQL through store/pg_store_sql.h. */
#ifndef PG_STORE_H
#define PG_STORE_H

#include <stdint.h>
#include "util/pg_err.h"
#include "util/pg_mat.h"

#define PG_STORE_READONLY 1 /* open read-only; no migration */
/* The SQLite header's application_id of a phasegest store ("PGst"), so that
 * `file` and the store itself tell it from other applications' databases. */
#define PG_STORE_APPLICATION_ID 0x50477374

struct sqlite3;

typedef struct pg_store {
    struct sqlite3 *db;
    char *path;
    int in_tx;   /* 1 inside pg_store_begin/commit */
} pg_store;

/* Highest schema version this build knows. */
int pg_store_schema_version(void);

/* Opens (creating if needed, unless READONLY) and migrates. A store whose
 * user_version is newer than this build knows is refused. */
int pg_store_open(pg_store *s, const char *path, int flags, pg_err *err);
void pg_store_close(pg_store *s);

/* BEGIN IMMEDIATE / COMMIT / ROLLBACK. rollback is safe to call anytime. */
int pg_store_begin(pg_store *s, pg_err *err);
int pg_store_commit(pg_store *s, pg_err *err);
void pg_store_rollback(pg_store *s);


/* ---- clips ---- */

typedef struct pg_clip_info {
    int64_t id;
    char name[256];
    char session[128];   /* "" when NULL */
    char split[16];
    char role[32];
    double fps;          /* 0 when unknown */
    int64_t frames;      /* -1 when unknown */
    int64_t samples;     /* -1 when unknown */
    int64_t sample_rate; /* 0 when unknown */
} pg_clip_info;

/* Finds a clip by name, creating it if missing. session/split/role may be
 * NULL (left as they are when the clip exists). */
int pg_store_clip_ensure(pg_store *s, const char *name, const char *session, const char *split,
                         const char *role, int64_t *id, pg_err *err);
/* 0 found, 1 not found (no message), -1 error. */
int pg_store_clip_find(pg_store *s, const char *name, int64_t *id, pg_err *err);
int pg_store_clip_get(pg_store *s, int64_t id, pg_clip_info *info, pg_err *err);
int pg_store_clip_set_motion(pg_store *s, int64_t id, double fps, int64_t frames, pg_err *err);
int pg_store_clip_set_audio(pg_store *s, int64_t id, int64_t samples, int64_t rate, pg_err *err);
/* The other role's clip of the same session: 0 found, 1 none, -1 error. */
int pg_store_clip_partner(pg_store *s, int64_t id, int64_t *partner, pg_err *err);

/* Records a source file of a clip (kind: bvh, wav, tsv) and its hash. */
int pg_store_source_put(pg_store *s, int64_t clip, const char *kind, const char *path,
                        const char *hash, int64_t bytes, pg_err *err);
/* 0 found (path/hash copied, path truncated to path_cap), 1 none, -1 error. */
int pg_store_source_get(pg_store *s, int64_t clip, const char *kind, char *path, size_t path_cap,
                        char hash[17], pg_err *err);

/* ---- features ---- */

typedef struct pg_feature_meta {
    const char *stage;        /* the stage writing it */
    const char *params_json;  /* JSON object */
    const char *code_version; /* e.g. "motion/1" */
    const char *input_hash;   /* the stage key for this clip */
} pg_feature_meta;

/* Inserts or replaces feature `name` of a clip. labels->n must equal m->cols. */
int pg_store_put_matrix(pg_store *s, int64_t clip, const char *name, const pg_mat *m,
                        const pg_mat_labels *labels, const pg_feature_meta *meta, pg_err *err);
/* Reads a feature. labels may be NULL. 1 when the clip has no such feature
 * (message set), -1 on other errors. */
int pg_store_get_matrix(pg_store *s, int64_t clip, const char *name, pg_mat *m,
                        pg_mat_labels *labels, pg_err *err);
/* Deletes every feature a stage wrote for a clip (before rewriting it). */
int pg_store_delete_stage_features(pg_store *s, int64_t clip, const char *stage, pg_err *err);

/* ---- stage bookkeeping ---- */

/* *current = 1 when the clip's last run of stage succeeded with this key. */
int pg_store_stage_current(pg_store *s, int64_t clip, const char *stage, const char *key,
                           int *current, pg_err *err);
/* Records a run (status "ok" or "failed"). */
int pg_store_stage_mark(pg_store *s, int64_t clip, const char *stage, const char *key,
                        const char *params_json, const char *code_version, const char *status,
                        const char *message, pg_err *err);

#endif
