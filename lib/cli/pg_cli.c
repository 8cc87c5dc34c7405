/* pg_cli: see pg_cli.h. */
#define _GNU_SOURCE /* program_invocation_short_name (glibc, musl) */
#include "cli/pg_cli.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The executable's name, as the C library recorded it from argv[0] at start
 * (what err(3) and warn(3) print): no state of ours to set or keep. */
static const char *prog_name(void)
{
#if defined(__linux__)
    const char *p = program_invocation_short_name;
#else
    const char *p = getprogname();
#endif
    return p && *p ? p : "phasegest";
}

pg_err pg_cli_err(void)
{
    return (pg_err){.warn = pg_cli_warn_sink};
}

void pg_cli_warn_sink(void *ctx, const char *msg)
{
    (void)ctx;
    const char *quiet = getenv("PG_QUIET");
    if (quiet && *quiet && strcmp(quiet, "0") != 0)
        return;
    const char *prog = prog_name();
    /* a message that already names the program (an executable's own
     * warning) does not get the name twice */
    size_t pl = strlen(prog);
    const char *body = strncmp(msg, prog, pl) == 0 && strncmp(msg + pl, ": ", 2) == 0 ? msg + pl + 2
                                                                                     : msg;
    fprintf(stderr, "%s: warning: %s\n", prog, body);
}

void pg_cli_warn(const char *fmt, ...)
{
    char *msg = NULL;
    va_list ap;
    va_start(ap, fmt);
    int n = vasprintf(&msg, fmt, ap);
    va_end(ap);
    if (n >= 0) {
        pg_cli_warn_sink(NULL, msg);
        free(msg);
    } else {
        pg_cli_warn_sink(NULL, "(a warning could not be formatted: out of memory)");
    }
}
