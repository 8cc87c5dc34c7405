/* pg_err: the library's error channel.
 *
 * Library functions never print and never exit. They return 0 on success and
 * -1 on failure after writing one line into a caller-owned pg_err, shaped
 * "file:line: what was expected" wherever a location is known. main() prefixes
 * the program name and decides the exit code. */
#ifndef PG_ERR_H
#define PG_ERR_H

#include <stdarg.h>

/* Where warnings go: the front end (lib/cli) prints them; a caller that
 * leaves it NULL has asked for none. */
typedef void pg_err_warn_fn(void *ctx, const char *msg);

typedef struct pg_err {
    char msg[1024];         /* NUL-terminated; empty while no error happened */
    pg_err_warn_fn *warn;   /* the caller's warning sink, or NULL */
    void *warn_ctx;
} pg_err;

/* Formats the message into err (if non-NULL) and returns -1, so that library
 * code can write `return pg_err_fail(err, "...", ...);`. */
int pg_err_fail(pg_err *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
int pg_err_vfail(pg_err *err, const char *fmt, va_list ap);

/* Prepends "prefix: " to an existing message (adds context on the way up). */
int pg_err_prefix(pg_err *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* A warning: something the caller should hear of that does not stop the
 * work (a header that disagrees with the data, a duplicate word). It is
 * formatted and handed to err's sink; the library itself never prints. */
void pg_err_warn(pg_err *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#endif
