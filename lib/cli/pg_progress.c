/* pg_progress: see pg_progress.h. */
#include "cli/pg_progress.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

double pg_progress_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

void pg_progress_init(pg_progress *p, const char *prog, size_t total)
{
    p->prog = prog;
    p->total = total;
    p->enabled = isatty(2) && !getenv("PG_NO_PROGRESS");
    p->started = pg_progress_now();
    p->last_draw = 0;
}

void pg_progress_update(pg_progress *p, size_t done, const char *what)
{
    if (!p->enabled)
        return;
    double t = pg_progress_now();
    if (t - p->last_draw < 0.1 && done != p->total)
        return;
    p->last_draw = t;
    if (p->total)
        fprintf(stderr, "\r%s: %zu/%zu %.60s\033[K", p->prog, done, p->total, what ? what : "");
    else
        fprintf(stderr, "\r%s: %zu %.60s\033[K", p->prog, done, what ? what : "");
    fflush(stderr);
}

void pg_progress_done(pg_progress *p)
{
    if (p->enabled)
        fprintf(stderr, "\r\033[K");
}
