/* pg_synth_dataset: the built-in synthetic dataset, written in the GENEA
 * 2023 layout (SPEC §1):
 *
 *   <out>/{trn,val,tst}/{main-agent,interloctr}/{bvh,wav,tsv}/<split>_2023_v0_<NNN>_<role>.<ext>
 *   <out>/{trn,val,tst}/metadata.csv
 *   <out>/glove.synth.50d.txt
 *
 * tst has no main-agent BVH. metadata.csv has the real data's columns,
 * `prefix,main-agent_id,main-agent_has_fingers,interloctr_id,
 * interloctr_has_fingers`, with two-digit actor ids and fingers_incl /
 * fingers_excl. Speakers come from a pool of 8 actors per seed, so the
 * same actor appears in several sessions and splits (as in the real data).
 * Each session's content depends only on (seed, split, index, frames):
 * changing how many sessions a split has leaves the others unchanged.
 * Files are written through a temporary name and renamed into place. */
#ifndef PG_SYNTH_DATASET_H
#define PG_SYNTH_DATASET_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"
#include "synth/pg_synth_timeline.h"

#define PG_SYNTH_NSPLITS 3
#define PG_SYNTH_POOL 8
#define PG_SYNTH_MAX_SESSIONS 1000 /* NNN has three digits */

extern const char *const pg_synth_dataset_split_names[PG_SYNTH_NSPLITS]; /* trn val tst */
extern const char *const pg_synth_dataset_role_names[2];                 /* main-agent interloctr */

typedef struct pg_synth_dataset_opts {
    const char *out;                    /* root folder */
    uint64_t seed;
    size_t sessions[PG_SYNTH_NSPLITS];  /* per split, each < PG_SYNTH_MAX_SESSIONS */
    size_t frames;                      /* per session (>= 30) */
    int force;                          /* 1: write into a non-empty folder */
} pg_synth_dataset_opts;

typedef struct pg_synth_dataset_stats {
    size_t files, bytes, sessions;
    size_t removed;                     /* stale layout files removed (--force) */
} pg_synth_dataset_stats;

/* Called after each file is written (path, size in bytes). */
typedef void (*pg_synth_report_fn)(void *ctx, const char *path, size_t bytes);

/* The two speakers and the timeline of session `index` of split `split`
 * (0 trn, 1 val, 2 tst); free the timeline with pg_synth_timeline_free. */
int pg_synth_dataset_session_make(pg_synth_timeline *tl, const pg_synth_vocab *v, uint64_t seed,
                          int split, size_t index, size_t frames, pg_err *err);

/* Writes the whole dataset. Refuses a non-empty `out` unless force; with
 * force, also removes files of the layout's naming left over from a larger
 * earlier run (and nothing else; tst/main-agent/bvh is left alone). report
 * may be NULL. */
int pg_synth_dataset_write(const pg_synth_dataset_opts *o, pg_synth_report_fn report, void *ctx,
                           pg_synth_dataset_stats *st, pg_err *err);

#endif
