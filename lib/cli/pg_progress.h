/* pg_progress: a one-line progress display on stderr, only when stderr is a
 * terminal (logs and make output stay clean). */
#ifndef PG_PROGRESS_H
#define PG_PROGRESS_H

#include <stddef.h>

typedef struct pg_progress {
    const char *prog;   /* program name shown first */
    size_t total;       /* 0 when unknown */
    int enabled;        /* stderr is a tty and PG_NO_PROGRESS is unset */
    double started;     /* seconds, monotonic */
    double last_draw;
} pg_progress;

void pg_progress_init(pg_progress *p, const char *prog, size_t total);
/* Redraws at most ~10 times a second. */
void pg_progress_update(pg_progress *p, size_t done, const char *what);
void pg_progress_done(pg_progress *p);

/* Monotonic clock in seconds (also used by benchmarks). */
double pg_progress_now(void);

#endif
