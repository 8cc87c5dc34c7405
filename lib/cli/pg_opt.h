/* pg_opt: checks of command-line option values shared by the executables.
 *
 * Each returns 0 and stores the value, or -1 leaving *v untouched; the
 * caller names the option in its usage message (pg_opt_bad prints the
 * common form). Values must be the whole argument (no trailing characters)
 * and in range. */
#ifndef PG_OPT_H
#define PG_OPT_H

#include <stddef.h>
#include "util/pg_err.h"

/* A decimal integer in lo..hi. */
int pg_opt_int(const char *s, long lo, long hi, int *v);
/* A finite number in lo..hi. */
int pg_opt_num(const char *s, double lo, double hi, double *v);
/* A finite number in (0, hi]. Unlike pg_opt_num, a value too small to be
 * represented exactly (an underflow) is accepted: it is still positive. */
int pg_opt_pos(const char *s, double hi, double *v);
/* A whole number 1..hi written as any number (64, 64.0 or 6.4e1). */
int pg_opt_whole(const char *s, size_t hi, size_t *v);
/* One of names (NULL-terminated): *v is its index. */
int pg_opt_choice(const char *s, const char *const *names, int *v);
/* A non-negative decimal integer (a seed). */
int pg_opt_seed(const char *s, long long *v);
/* A split name: trn, val or tst. 1 when it is one. */
int pg_opt_is_split(const char *s);
/* A count 0..max in decimal digits only (no sign, no blank; up to 2^64 - 1);
 * 0 ok, -1 not. */
int pg_opt_count(const char *s, unsigned long long max, unsigned long long *v);
/* A clip role: main-agent or interloctr. 1 when it is one. */
int pg_opt_is_role(const char *s);
/* Copies src into dst[cap]; a value that does not fit is an error naming
 * --opt ("--name: value too long (at most 255 characters)"). */
int pg_opt_copy(char *dst, size_t cap, const char *src, const char *opt, pg_err *err);

/* Prints "PROG: --OPT: expected WHAT, got 'ARG'" (WHAT formatted from fmt)
 * on stderr and returns 2, the usage error's exit status. */
int pg_opt_bad(const char *prog, const char *opt, const char *arg, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

#endif
