/* pg_opt: see pg_opt.h. */
#include "cli/pg_opt.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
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

int pg_opt_pos(const char *s, double hi, double *v)
{
    char *end;
    /* errno is not looked at: an overflow is infinite, an underflow positive or 0 */
    double x = strtod(s, &end);
    if (*end || end == s || !isfinite(x) || x <= 0 || x > hi)
        return -1;
    *v = x;
    return 0;
}

int pg_opt_whole(const char *s, size_t hi, size_t *v)
{
    double x;
    if (pg_opt_pos(s, (double)hi, &x) || x != floor(x))
        return -1;
    *v = (size_t)x;
    return 0;
}

int pg_opt_choice(const char *s, const char *const *names, int *v)
{
    for (int i = 0; names[i]; i++)
        if (!strcmp(s, names[i])) {
            *v = i;
            return 0;
        }
    return -1;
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

int pg_opt_count(const char *s, unsigned long long max, unsigned long long *v)
{
    if (!s || !*s || *s == '-' || *s == '+')
        return -1;
    char *end;
    errno = 0;
    unsigned long long x = strtoull(s, &end, 10);
    if (errno || *end || x > max)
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

int pg_opt_bad(const char *prog, const char *opt, const char *arg, const char *fmt, ...)
{
    /* one fprintf, so that the line is one write on unbuffered stderr */
    char what[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    fprintf(stderr, "%s: --%s: expected %s, got '%s'\n", prog, opt, what, arg);
    return 2;
}
