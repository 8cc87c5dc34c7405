/* pg_err: the library's error channel.
 *
 * Library functions never print and never exit. They return 0 on success and
 * -1 on failure after writing one line into a caller-owned pg_err, shaped
 * "file:line: what was expected" wherever a location is known. main() prefixes
 * the program name and decides the exit code. */
#ifndef PG_ERR_H
#define PG_ERR_H

#include <stdarg.h>

typedef struct pg_err {
    char msg[1024]; /* NUL-terminated; empty while no error happened */
} pg_err;

/* Formats the message into err (if non-NULL) and returns -1, so that library
 * code can write `return pg_fail(err, "...", ...);`. */
int pg_fail(pg_err *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
int pg_vfail(pg_err *err, const char *fmt, va_list ap);

/* Prepends "prefix: " to an existing message (adds context on the way up). */
int pg_err_prefix(pg_err *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Prints a warning line "prog: warning: msg" to stderr, prog being the
 * executable's name as started (argv[0] without its folder, as the C library
 * keeps it; a msg that starts with "prog: " already is not prefixed twice).
 * Warnings are the one kind of output the library may produce; they go
 * through here so tests can silence them with PG_QUIET=1. */
void pg_warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#endif
