/* pg_err: see pg_err.h. */
#define _GNU_SOURCE /* program_invocation_short_name (glibc, musl) */
#include "util/pg_err.h"

#include <errno.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int pg_vfail(pg_err *err, const char *fmt, va_list ap)
{
    if (err)
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    return -1;
}

int pg_fail(pg_err *err, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    pg_vfail(err, fmt, ap);
    va_end(ap);
    return -1;
}

int pg_err_prefix(pg_err *err, const char *fmt, ...)
{
    if (!err)
        return -1;
    char head[512], old[sizeof err->msg];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(head, sizeof head, fmt, ap);
    va_end(ap);
    memcpy(old, err->msg, sizeof old);
    size_t hl = strlen(head);
    if (hl > sizeof err->msg - 3)
        hl = sizeof err->msg - 3;
    memcpy(err->msg, head, hl);
    memcpy(err->msg + hl, ": ", 2);
    size_t room = sizeof err->msg - hl - 3;
    size_t ol = strlen(old);
    if (ol > room)
        ol = room;
    memcpy(err->msg + hl + 2, old, ol);
    err->msg[hl + 2 + ol] = '\0';
    return -1;
}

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

void pg_warn(const char *fmt, ...)
{
    const char *quiet = getenv("PG_QUIET");
    if (quiet && *quiet && strcmp(quiet, "0") != 0)
        return;
    const char *prog = prog_name();
    va_list ap, ap2;
    va_start(ap, fmt);
    va_copy(ap2, ap);
    int n = vsnprintf(NULL, 0, fmt, ap);
    char *msg = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (msg) {
        vsnprintf(msg, (size_t)n + 1, fmt, ap2);
        /* a message that already names the program (an executable's own
         * warning) does not get the name twice */
        size_t pl = strlen(prog);
        const char *body = strncmp(msg, prog, pl) == 0 && strncmp(msg + pl, ": ", 2) == 0
                               ? msg + pl + 2 : msg;
        fprintf(stderr, "%s: warning: %s\n", prog, body);
        free(msg);
    } else { /* out of memory: print it unformatted-in-advance */
        fprintf(stderr, "%s: warning: ", prog);
        vfprintf(stderr, fmt, ap2);
        fputc('\n', stderr);
    }
    va_end(ap2);
    va_end(ap);
}
