/* pg_err: see pg_err.h. */
#include "util/pg_err.h"

#include <errno.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int pg_err_vfail(pg_err *err, const char *fmt, va_list ap)
{
    if (err)
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    return -1;
}

int pg_err_fail(pg_err *err, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    pg_err_vfail(err, fmt, ap);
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

void pg_err_warn(pg_err *err, const char *fmt, ...)
{
    if (!err || !err->warn)
        return;
    va_list ap, ap2;
    va_start(ap, fmt);
    va_copy(ap2, ap);
    int n = vsnprintf(NULL, 0, fmt, ap);
    char *msg = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (msg) {
        vsnprintf(msg, (size_t)n + 1, fmt, ap2);
        err->warn(err->warn_ctx, msg);
        free(msg);
    } else { /* out of memory: a truncated warning beats none */
        char small[256];
        vsnprintf(small, sizeof small, fmt, ap2);
        err->warn(err->warn_ctx, small);
    }
    va_end(ap2);
    va_end(ap);
}
