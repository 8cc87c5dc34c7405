/* pg_cli: what every executable's main needs from the front end: an error
 * channel whose warnings reach the user, and the warning line itself.
 *
 * A warning prints "prog: warning: msg" to stderr, prog being the
 * executable's name as started (argv[0] without its folder, as the C library
 * keeps it); a msg that already starts with "prog: " is not prefixed twice.
 * PG_QUIET=1 silences warnings (the tests set it). */
#ifndef PG_CLI_H
#define PG_CLI_H

#include "util/pg_err.h"

/* A pg_err whose warnings are printed (pg_cli_warn_sink). */
pg_err pg_cli_err(void);

/* The sink: prints one warning line (ctx unused). */
void pg_cli_warn_sink(void *ctx, const char *msg);

/* An executable's own warning, formatted. */
void pg_cli_warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#endif
