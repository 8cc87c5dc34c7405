/* test_err: the error channel (pg_err_fail, pg_err_prefix), warnings handed
 * to the caller's sink (pg_err_warn), and the line the front end's sink
 * prints: "<program>: warning: <what>", the program being this executable
 * (test_err), silenced by PG_QUIET. */
#include "cli/pg_cli.h"
#include "check.h"
#include "util/pg_err.h"

#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* stderr during one pg_err_warn call, into out */
static void warn_into(char *out, size_t cap, const char *word, int n)
{
    char path[600];
    snprintf(path, sizeof path, "%s/stderr.txt", check_tmpdir());
    fflush(stderr);
    int saved = dup(2), fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (saved < 0 || fd < 0 || dup2(fd, 2) < 0) {
        CHECK_MSG(0, "cannot redirect stderr");
        out[0] = '\0';
        return;
    }
    close(fd);
    pg_err w = pg_cli_err();
    pg_err_warn(&w, "%s %d", word, n);
    fflush(stderr);
    dup2(saved, 2);
    close(saved);
    FILE *f = fopen(path, "rb");
    size_t got = f ? fread(out, 1, cap - 1, f) : 0;
    out[got] = '\0';
    if (f)
        fclose(f);
}

/* a sink that keeps the last warning */
static void keep_last(void *ctx, const char *msg)
{
    snprintf((char *)ctx, 64, "%s", msg);
}

int main(void)
{
    pg_err e = {0};
    CHECK(pg_err_fail(&e, "f.bvh:%d: expected %s", 3, "ROOT") == -1);
    CHECK(strcmp(e.msg, "f.bvh:3: expected ROOT") == 0);
    CHECK(pg_err_prefix(&e, "clip %s", "a") == -1);
    CHECK_MSG(strcmp(e.msg, "clip a: f.bvh:3: expected ROOT") == 0, "prefixed: '%s'", e.msg);
    CHECK(pg_err_fail(NULL, "no sink") == -1);

    /* the library hands warnings to the caller's sink, formatted; a failure
     * after it leaves the sink in place; no sink, no warning */
    char last[64] = "";
    pg_err k = {.warn = keep_last, .warn_ctx = last};
    pg_err_warn(&k, "%s:%d: odd", "a.tsv", 7);
    CHECK_MSG(strcmp(last, "a.tsv:7: odd") == 0, "sink got '%s'", last);
    pg_err_fail(&k, "x");
    CHECK(k.warn == keep_last && k.warn_ctx == last);
    pg_err none = {0};
    pg_err_warn(&none, "dropped");
    pg_err_warn(NULL, "dropped");

    char out[4096];
    setenv("PG_QUIET", "0", 1);
    warn_into(out, sizeof out, "f.wav: truncated, frames", 478);
    CHECK_MSG(strcmp(out, "test_err: warning: f.wav: truncated, frames 478\n") == 0, "warning: '%s'", out);
    /* an executable's message that names the program already */
    warn_into(out, sizeof out, "test_err: model m is still training, epoch", 2);
    CHECK_MSG(strcmp(out, "test_err: warning: model m is still training, epoch 2\n") == 0,
              "own name: '%s'", out);
    /* a name that only starts like the program's is kept */
    warn_into(out, sizeof out, "test_errx: y", 1);
    CHECK_MSG(strcmp(out, "test_err: warning: test_errx: y 1\n") == 0, "other name: '%s'", out);
    /* longer than any fixed buffer: printed whole */
    static char longw[3001];
    memset(longw, 'w', 3000);
    warn_into(out, sizeof out, longw, 7);
    CHECK(strlen(out) == strlen("test_err: warning: ") + 3000 + 3);
    setenv("PG_QUIET", "1", 1);
    warn_into(out, sizeof out, "quiet", 0);
    CHECK_MSG(out[0] == '\0', "PG_QUIET=1 printed '%s'", out);
    return check_report("test_err");
}
