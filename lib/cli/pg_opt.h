/* pg_opt: checks of command-line option values shared by the executables.
 *
 * Each returns 0 and stores the value, or -1 leaving *v untouched; the
 * caller names the option in its usage message. Values must be the whole
 * argument (no trailing characters) and in range. */
#ifndef PG_OPT_H
#define PG_OPT_H

#include <stddef.h>
#include "util/pg_err.h"

/* A decimal integer in lo..hi. */
int pg_opt_int(const char *s, long lo, long hi, int *v);
/* A finite number in lo..hi. */
int pg_opt_num(const char *s, double lo, double hi, double *v);
/* A non-negative decimal integer (a seed). */
int pg_opt_seed(const char *s, long long *v);
/* A split name: trn, val or tst. 1 when it is one. */
int pg_opt_is_split(const char *s);
/* A clip role: main-agent or interloctr. 1 when it is one. */
int pg_opt_is_role(const char *s);
/* Copies src into dst[cap]; a value that does not fit is an error naming
 * --opt ("--name: value too long (at most 255 characters)"). */
int pg_opt_copy(char *dst, size_t cap, const char *src, const char *opt, pg_err *err);

#endif
