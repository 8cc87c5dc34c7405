/* pg_numparse: fast, exact decimal number parsing and %g-style formatting
 * for the text formats on the hot path (BVH motion sections).
 *
 * Parsing accepts [+-]digits[.digits][(e|E)[+-]digits] (".5" and "5." too),
 * nothing else: no hex, no "nan"/"inf", no leading blanks. Values with up to
 * 19 significant digits whose mantissa fits 2^53 and whose decimal exponent
 * is within +-22 are converted with one exactly rounded IEEE operation
 * (Clinger's fast path), which gives the correctly rounded double; anything
 * else goes to strtod, so every result equals strtod's.
 *
 * Formatting produces exactly what printf("%.*g") produces (same digits,
 * same rounding, "-0" for negative zero), without printf's per-call cost. */
#ifndef PG_NUMPARSE_H
#define PG_NUMPARSE_H

#include <stddef.h>

/* Parses the number starting at p (p < end required for a result). Returns
 * the pointer just past the number and stores the value in *out, or returns
 * NULL when no number starts at p. The character after the number is not
 * checked: callers decide what may follow. A value too large for a double
 * yields +-inf (callers that need finite values check). The text need not
 * be NUL-terminated. */
const char *pg_numparse(const char *p, const char *end, double *out);

/* Longest text pg_numparse_fmt writes (sign, 17 digits, point, "e-308"), without
 * the terminating NUL. */
#define PG_NUMFMT_MAX 32

/* Writes v like printf("%.*g", digits, v) into buf (at least PG_NUMFMT_MAX+1
 * bytes; digits is clamped to 1..17) and returns the number of characters
 * written (a NUL follows them). NaN and Inf are written as printf does. */
size_t pg_numparse_fmt(char *buf, double v, int digits);

#endif
