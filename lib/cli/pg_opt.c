/* pg_opt: see pg_opt.h. */
#include "cli/pg_opt.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int pg_opt_int(const char *s, long lo, long hi, int *v)
{
    char *end;
    errno = 0;
    long x = strtol(s, &end, 10);
    if (*end || end == s || errno || x < lo || x > hi)
        return -1;
    *v = (int)x;
    return 0;
}

int pg_opt_num(const char *s, double lo, double hi, double *v)
{
    char *end;
    errno = 0;
    double x = strtod(s, &end);
    if (*end || end == s || errno || !isfinite(x) || x < lo || x > hi)
        return -1;
    *v = x;
    return 0;
}

int pg_opt_seed(const char *s, long long *v)
{
    char *end;
    errno = 0;
    long long x = strtoll(s, &end, 10);
    if (*end || end == s || errno || x < 0)
        return -1;
    *v = x;
    return 0;
}

int pg_opt_is_split(const char *s)
{
    return !strcmp(s, "trn") || !strcmp(s, "val") || !strcmp(s, "tst");
}

int pg_opt_is_role(const char *s) { return !strcmp(s, "main-agent") || !strcmp(s, "interloctr"); }

int pg_opt_copy(char *dst, size_t cap, const char *src, const char *opt, pg_err *err)
{
    if (strlen(src) >= cap)
        return pg_err_fail(err, "--%s: value too long (at most %zu characters)", opt, cap - 1);
    snprintf(dst, cap, "%s", src);
    return 0;
}
