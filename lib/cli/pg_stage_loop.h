/* pg_stage_loop: the per-clip loop of the stage programs. A progress line
 * (pg_progress: only on a terminal) over the clips; each clip's run returns
 * 0 done, 1 up to date or -1 failed; a failure is printed as
 * "prog: message" on stderr and counted, and the loop goes on with the next
 * clip (the program exits 1 when any failed). Like pg_progress it writes to
 * stderr: it is the programs' loop, not a computation. */
#ifndef PG_STAGE_LOOP_H
#define PG_STAGE_LOOP_H

#include "util/pg_err.h"
#include "cli/pg_progress.h"
#include "store/pg_store.h"

#include <stddef.h>

typedef struct pg_stage_loop {
    const char *prog;
    pg_progress progress;
    size_t n;      /* clips in the loop */
    size_t failed; /* clips whose run returned -1 */
} pg_stage_loop;

void pg_stage_loop_init(pg_stage_loop *l, const char *prog, size_t n);
/* Shows clip i (0-based, `what` names it) as the one being worked on. */
void pg_stage_loop_show(pg_stage_loop *l, size_t i, const char *what);
/* Takes a clip's result: for -1 clears the progress line, prints e's
 * message and counts the failure. */
void pg_stage_loop_result(pg_stage_loop *l, int rc, const pg_err *e);
/* Shows all clips done, clears the line; returns the number failed. */
size_t pg_stage_loop_finish(pg_stage_loop *l);

/* One FILE's run over the store: 0 done, 1 up to date, -1 failed (message
 * in e). ctx is the program's own (its options, its engines). */
typedef int (*pg_stage_file_fn)(void *ctx, pg_store *s, const char *path, pg_err *e);

/* The whole loop over files (e starts empty for each); returns the number
 * of files that failed. */
size_t pg_stage_loop_files(const char *prog, pg_store *s, char *const *paths, size_t n,
                           pg_stage_file_fn run, void *ctx);

#endif
