/* pg_err: see pg_err.h. */
#include "pg_err.h"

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

void pg_warn(const char *fmt, ...)
{
    const char *quiet = getenv("PG_QUIET");
    if (quiet && *quiet && strcmp(quiet, "0") != 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    fputs("warning: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}
