/* pg_stage_loop: see pg_stage_loop.h. */
#include "cli/pg_cli.h"
#include "cli/pg_stage_loop.h"

#include <stdio.h>
#include <string.h>

void pg_stage_loop_init(pg_stage_loop *l, const char *prog, size_t n)
{
    l->prog = prog;
    l->n = n;
    l->failed = 0;
    pg_progress_init(&l->progress, prog, n);
}

void pg_stage_loop_show(pg_stage_loop *l, size_t i, const char *what)
{
    pg_progress_update(&l->progress, i, what);
}

void pg_stage_loop_result(pg_stage_loop *l, int rc, const pg_err *e)
{
    if (rc >= 0)
        return;
    pg_progress_done(&l->progress); /* the message starts on a clean line */
    fprintf(stderr, "%s: %s\n", l->prog, e->msg);
    l->failed++;
}

size_t pg_stage_loop_finish(pg_stage_loop *l)
{
    pg_progress_update(&l->progress, l->n, "");
    pg_progress_done(&l->progress);
    return l->failed;
}

size_t pg_stage_loop_files(const char *prog, pg_store *s, char *const *paths, size_t n,
                           pg_stage_file_fn run, void *ctx)
{
    pg_stage_loop l;
    pg_stage_loop_init(&l, prog, n);
    for (size_t i = 0; i < n; i++) {
        pg_err e = pg_cli_err();
        pg_stage_loop_show(&l, i, paths[i]);
        pg_stage_loop_result(&l, run(ctx, s, paths[i], &e), &e);
    }
    return pg_stage_loop_finish(&l);
}
