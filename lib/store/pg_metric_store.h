/* pg_metric_store: the objective metrics of evaluation runs (schema
 * version 3: metric_run, metric_clip, metric, metric_joint,
 * speed_histogram; schemas/003_metrics.sql). A run is written whole inside
 * the caller's transaction: its old rows deleted, then a writer adds the
 * new ones; its statements are prepared once, for the thousands of rows
 * of a run. Every double that is NaN (undefined) is stored as NULL. */
#ifndef PG_METRIC_STORE_H
#define PG_METRIC_STORE_H

#include <stdint.h>
#include "store/pg_store.h"
#include "util/pg_err.h"

struct sqlite3_stmt;

/* Deletes every row of run from the five tables. */
int pg_metric_store_delete_run(pg_store *s, const char *run, pg_err *err);

typedef struct pg_metric_store_writer {
    pg_store *s;
    struct sqlite3_stmt *run, *clip, *metric, *joint, *bin;
} pg_metric_store_writer;

/* Prepares the writer's statements; free it even when this fails. */
int pg_metric_store_writer_open(pg_metric_store_writer *w, pg_store *s, pg_err *err);
void pg_metric_store_writer_free(pg_metric_store_writer *w);

typedef struct pg_metric_store_run {
    const char *run;
    const char *params;       /* canonical JSON */
    const char *code_version; /* e.g. "metrics/1" */
    int64_t generated, natural; /* clips of each kind */
} pg_metric_store_run;

typedef struct pg_metric_store_clip {
    const char *run, *clip;
    const char *kind;         /* generated or natural */
    const char *path;
    int64_t frames;
    double fps;
    const char *pair;         /* the paired natural clip, or NULL */
} pg_metric_store_clip;

/* One non-empty bin of a joint's speed histogram: [lo, hi), hi NaN for
 * the overflow bin. */
typedef struct pg_metric_store_bin {
    const char *run, *clip, *kind, *joint;
    int64_t bin;
    double lo, hi;
    int64_t count;
} pg_metric_store_bin;

int pg_metric_store_put_run(pg_metric_store_writer *w, const pg_metric_store_run *r, pg_err *err);
int pg_metric_store_put_clip(pg_metric_store_writer *w, const pg_metric_store_clip *c,
                             pg_err *err);
/* A metric of a clip (clip "*": of a kind's summary). */
int pg_metric_store_put(pg_metric_store_writer *w, const char *run, const char *clip,
                        const char *kind, const char *name, double value, pg_err *err);
/* A metric of one joint of a clip. */
int pg_metric_store_put_joint(pg_metric_store_writer *w, const char *run, const char *clip,
                              const char *kind, const char *joint, const char *name, double value,
                              pg_err *err);
int pg_metric_store_put_bin(pg_metric_store_writer *w, const pg_metric_store_bin *b, pg_err *err);

#endif
