/* pg_numparse: see pg_numparse.h. */
#include "util/pg_numparse.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Powers of ten exactly representable as doubles (10^22 is the last). */
static const double pg_pow10_exact[23] = {
    1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
};

#define PG_TWO53 9007199254740992ULL

/* The general case: copy the (already validated) text and let strtod do it. */
static double slow_strtod(const char *s, size_t n)
{
    char small[128];
    char *buf = n < sizeof small ? small : malloc(n + 1);
    if (!buf)
        return NAN; /* out of memory: callers reject non-finite values */
    memcpy(buf, s, n);
    buf[n] = '\0';
    double v = strtod(buf, NULL);
    if (buf != small)
        free(buf);
    return v;
}

/* Any number: digit by digit, strtod for what the fast path cannot do. */
static const char *numparse_general(const char *p, const char *end, double *out)
{
    const char *s = p;
    int neg = 0;
    if (p < end && (*p == '-' || *p == '+')) {
        neg = *p == '-';
        p++;
    }
    uint64_t m = 0;
    int nsig = 0;      /* significant digits held in m */
    int exp10 = 0;     /* value = m * 10^exp10 */
    int many = 0;      /* more than 19 significant digits: use strtod */
    int ndigits = 0;
    while (p < end && (unsigned)(*p - '0') < 10u) {
        unsigned d = (unsigned)(*p - '0');
        if (nsig < 19) {
            m = m * 10 + d;
            if (m)
                nsig++;
        } else {
            many = 1;
        }
        ndigits++;
        p++;
    }
    if (p < end && *p == '.') {
        p++;
        while (p < end && (unsigned)(*p - '0') < 10u) {
            unsigned d = (unsigned)(*p - '0');
            if (nsig < 19) {
                m = m * 10 + d;
                if (m)
                    nsig++;
                exp10--;
            } else {
                many = 1;
            }
            ndigits++;
            p++;
        }
    }
    if (ndigits == 0)
        return NULL;
    if (p < end && (*p == 'e' || *p == 'E')) {
        /* An exponent only when digits follow; otherwise the 'e' is not
         * part of the number (the caller sees it). */
        const char *q = p + 1;
        int eneg = 0;
        if (q < end && (*q == '-' || *q == '+')) {
            eneg = *q == '-';
            q++;
        }
        if (q < end && (unsigned)(*q - '0') < 10u) {
            int ev = 0;
            while (q < end && (unsigned)(*q - '0') < 10u) {
                if (ev < 100000)
                    ev = ev * 10 + (*q - '0');
                q++;
            }
            exp10 += eneg ? -ev : ev;
            p = q;
        }
    }
    double v;
    if (m == 0 && !many) {
        v = 0.0;
    } else if (!many && m <= PG_TWO53 && exp10 >= -22 && exp10 <= 22) {
        /* Both operands exact, one rounding: the correctly rounded result. */
        v = exp10 >= 0 ? (double)m * pg_pow10_exact[exp10]
                       : (double)m / pg_pow10_exact[-exp10];
    } else if (!many && exp10 > 22 && exp10 <= 22 + 15 &&
               m <= PG_TWO53 / (uint64_t)pg_pow10_exact[exp10 - 22]) {
        /* Move the excess exponent into the (still exact) mantissa. */
        v = (double)(m * (uint64_t)pg_pow10_exact[exp10 - 22]) * 1e22;
    } else {
        *out = slow_strtod(s, (size_t)(p - s));
        return p;
    }
    *out = neg ? -v : v;
    return p;
}

/* ---- formatting ---------------------------------------------------------- */

#ifdef __SIZEOF_INT128__
typedef unsigned __int128 u128;
#define P5(hi, lo) (((u128)(hi) << 64) | (u128)(lo))
static const u128 pg_pow5[56] = {
    P5(0x0000000000000000u, 0x0000000000000001u), /* 5^0 */
    P5(0x0000000000000000u, 0x0000000000000005u), /* 5^1 */
    P5(0x0000000000000000u, 0x0000000000000019u), /* 5^2 */
    P5(0x0000000000000000u, 0x000000000000007du), /* 5^3 */
    P5(0x0000000000000000u, 0x0000000000000271u), /* 5^4 */
    P5(0x0000000000000000u, 0x0000000000000c35u), /* 5^5 */
    P5(0x0000000000000000u, 0x0000000000003d09u), /* 5^6 */
    P5(0x0000000000000000u, 0x000000000001312du), /* 5^7 */
    P5(0x0000000000000000u, 0x000000000005f5e1u), /* 5^8 */
    P5(0x0000000000000000u, 0x00000000001dcd65u), /* 5^9 */
    P5(0x0000000000000000u, 0x00000000009502f9u), /* 5^10 */
    P5(0x0000000000000000u, 0x0000000002e90eddu), /* 5^11 */
    P5(0x0000000000000000u, 0x000000000e8d4a51u), /* 5^12 */
    P5(0x0000000000000000u, 0x0000000048c27395u), /* 5^13 */
    P5(0x0000000000000000u, 0x000000016bcc41e9u), /* 5^14 */
    P5(0x0000000000000000u, 0x000000071afd498du), /* 5^15 */
    P5(0x0000000000000000u, 0x0000002386f26fc1u), /* 5^16 */
    P5(0x0000000000000000u, 0x000000b1a2bc2ec5u), /* 5^17 */
    P5(0x0000000000000000u, 0x000003782dace9d9u), /* 5^18 */
    P5(0x0000000000000000u, 0x00001158e460913du), /* 5^19 */
    P5(0x0000000000000000u, 0x000056bc75e2d631u), /* 5^20 */
    P5(0x0000000000000000u, 0x0001b1ae4d6e2ef5u), /* 5^21 */
    P5(0x0000000000000000u, 0x000878678326eac9u), /* 5^22 */
    P5(0x0000000000000000u, 0x002a5a058fc295edu), /* 5^23 */
    P5(0x0000000000000000u, 0x00d3c21bcecceda1u), /* 5^24 */
    P5(0x0000000000000000u, 0x0422ca8b0a00a425u), /* 5^25 */
    P5(0x0000000000000000u, 0x14adf4b7320334b9u), /* 5^26 */
    P5(0x0000000000000000u, 0x6765c793fa10079du), /* 5^27 */
    P5(0x0000000000000002u, 0x04fce5e3e2502611u), /* 5^28 */
    P5(0x000000000000000au, 0x18f07d736b90be55u), /* 5^29 */
    P5(0x0000000000000032u, 0x7cb2734119d3b7a9u), /* 5^30 */
    P5(0x00000000000000fcu, 0x6f7c40458122964du), /* 5^31 */
    P5(0x00000000000004eeu, 0x2d6d415b85acef81u), /* 5^32 */
    P5(0x00000000000018a6u, 0xe32246c99c60ad85u), /* 5^33 */
    P5(0x0000000000007b42u, 0x6fab61f00de36399u), /* 5^34 */
    P5(0x000000000002684cu, 0x2e58e9b04570f1fdu), /* 5^35 */
    P5(0x00000000000c097cu, 0xe7bc90715b34b9f1u), /* 5^36 */
    P5(0x00000000003c2f70u, 0x86aed236c807a1b5u), /* 5^37 */
    P5(0x00000000012ced32u, 0xa16a1b11e8262889u), /* 5^38 */
    P5(0x0000000005e0a1fdu, 0x2712875988becaadu), /* 5^39 */
    P5(0x000000001d6329f1u, 0xc35ca4bfabb9f561u), /* 5^40 */
    P5(0x0000000092efd1b8u, 0xd0cf37be5aa1cae5u), /* 5^41 */
    P5(0x00000002deaf189cu, 0x140c16b7c528f679u), /* 5^42 */
    P5(0x0000000e596b7b0cu, 0x643c7196d9ccd05du), /* 5^43 */
    P5(0x00000047bf19673du, 0xf52e37f2410011d1u), /* 5^44 */
    P5(0x00000166bb7f0435u, 0xc9e717bb45005915u), /* 5^45 */
    P5(0x00000701a97b150cu, 0xf18376a85901bd69u), /* 5^46 */
    P5(0x000023084f676940u, 0xb7915149bd08b30du), /* 5^47 */
    P5(0x0000af298d050e43u, 0x95d69670b12b7f41u), /* 5^48 */
    P5(0x00036bcfc1194751u, 0xed30f03375d97c45u), /* 5^49 */
    P5(0x00111b0ec57e6499u, 0xa1f4b1014d3f6d59u), /* 5^50 */
    P5(0x00558749db77f700u, 0x29c77506823d22bdu), /* 5^51 */
    P5(0x01aba4714957d300u, 0xd0e549208b31adb1u), /* 5^52 */
    P5(0x085a36366eb71f04u, 0x147a6da2b7f86475u), /* 5^53 */
    P5(0x29c30f1029939b14u, 0x6664242d97d9f649u), /* 5^54 */
    P5(0xd0cf4b50cfe20765u, 0xfff4b4e3f741cf6du), /* 5^55 */
};

static const uint64_t pg_pow10_u64[18] = {
    1ULL, 10ULL, 100ULL, 1000ULL, 10000ULL, 100000ULL, 1000000ULL, 10000000ULL,
    100000000ULL, 1000000000ULL, 10000000000ULL, 100000000000ULL, 1000000000000ULL,
    10000000000000ULL, 100000000000000ULL, 1000000000000000ULL, 10000000000000000ULL,
    100000000000000000ULL,
};

static int bits128(u128 x)
{
    uint64_t hi = (uint64_t)(x >> 64), lo = (uint64_t)x;
    if (hi)
        return 128 - __builtin_clzll(hi);
    return lo ? 64 - __builtin_clzll(lo) : 0;
}

/* round-half-even(f * 2^e2 * 10^k) into *M, exactly. Returns 0, or -1 when
 * the operands do not fit 128 bits (the caller falls back to printf). */
static int scaled_round(uint64_t f, int e2, int k, uint64_t *M)
{
    int t = e2 + k; /* 10^k = 5^k * 2^k */
    u128 q;
    if (k >= 0) {
        if (k > 31)
            return -1;
        u128 n = (u128)f * pg_pow5[k];
        if (t >= 0) {
            if (bits128(n) + t > 127)
                return -1;
            q = n << t;
        } else {
            int s = -t;
            if (s >= 127)
                return -1;
            q = n >> s;
            u128 rem = n & ((((u128)1) << s) - 1);
            u128 half = ((u128)1) << (s - 1);
            if (rem > half || (rem == half && (q & 1)))
                q++;
        }
    } else {
        if (-k > 54)
            return -1;
        u128 n, d = pg_pow5[-k];
        if (t >= 0) {
            if (53 + t > 126)
                return -1;
            n = (u128)f << t;
        } else {
            if (bits128(d) + (-t) > 126)
                return -1;
            n = f;
            d <<= -t;
        }
        q = n / d;
        u128 rem = n - q * d;
        if (2 * rem > d || (2 * rem == d && (q & 1)))
            q++;
    }
    if (q >> 63)
        return -1;
    *M = (uint64_t)q;
    return 0;
}
#endif

size_t pg_numparse_fmt(char *buf, double v, int digits)
{
    if (digits < 1)
        digits = 1;
    if (digits > 17)
        digits = 17;
    if (!isfinite(v))
        return (size_t)snprintf(buf, PG_NUMFMT_MAX + 1, "%.*g", digits, v);
    char *o = buf;
    if (signbit(v)) {
        *o++ = '-';
        v = -v;
    }
    if (v == 0.0) {
        *o++ = '0';
        *o = '\0';
        return (size_t)(o - buf);
    }
#ifdef __SIZEOF_INT128__
    if (v < DBL_MIN)
        goto fallback; /* subnormal: leave it to printf */
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    const uint64_t f = (bits & ((1ULL << 52) - 1)) | (1ULL << 52); /* v = f * 2^e2 */
    const int be = (int)(bits >> 52);
    const int e2 = be - 1075;
    /* Decimal exponent estimate: log10(v) with log10(1 + x) ~ x*log10(2)
     * (the chord); off by one only near powers of ten, fixed below. */
    double lg = ((double)(be - 1023) + (double)(f - (1ULL << 52)) * 0x1p-52) *
                0.30102999566398120;
    int X = (int)lg;
    if (lg < (double)X)
        X--;
    uint64_t M = 0;
    const uint64_t lo = pg_pow10_u64[digits - 1], hi = pg_pow10_u64[digits];
    for (int tries = 0;; tries++) {
        if (tries > 3 || scaled_round(f, e2, digits - 1 - X, &M) != 0)
            goto fallback;
        if (M >= hi)
            X++;
        else if (M < lo)
            X--;
        else
            break;
    }
    char d[20];
    {
        static const char two[201] =
            "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
            "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
            "8081828384858687888990919293949596979899";
        int i = digits;
        while (i >= 2) { /* two digits a step: half the dependent divisions */
            unsigned r = (unsigned)(M % 100);
            M /= 100;
            d[i - 1] = two[2 * r + 1];
            d[i - 2] = two[2 * r];
            i -= 2;
        }
        if (i == 1)
            d[0] = (char)('0' + M);
    }
    int nd = digits;
    while (nd > 1 && d[nd - 1] == '0')
        nd--;
    if (X >= -4 && X < digits) {
        if (X >= 0) {
            int i = 0;
            for (; i <= X; i++)
                *o++ = d[i];
            if (nd > X + 1) {
                *o++ = '.';
                for (; i < nd; i++)
                    *o++ = d[i];
            }
        } else {
            *o++ = '0';
            *o++ = '.';
            for (int z = 0; z < -X - 1; z++)
                *o++ = '0';
            for (int i = 0; i < nd; i++)
                *o++ = d[i];
        }
    } else {
        *o++ = d[0];
        if (nd > 1) {
            *o++ = '.';
            for (int i = 1; i < nd; i++)
                *o++ = d[i];
        }
        *o++ = 'e';
        int ax = X;
        if (ax < 0) {
            *o++ = '-';
            ax = -ax;
        } else {
            *o++ = '+';
        }
        if (ax >= 100) {
            *o++ = (char)('0' + ax / 100);
            ax %= 100;
            *o++ = (char)('0' + ax / 10);
            *o++ = (char)('0' + ax % 10);
        } else {
            *o++ = (char)('0' + ax / 10);
            *o++ = (char)('0' + ax % 10);
        }
    }
    *o = '\0';
    return (size_t)(o - buf);
fallback:
#endif
    {
        size_t used = (size_t)(o - buf);
        int n = snprintf(o, PG_NUMFMT_MAX + 1 - used, "%.*g", digits, v);
        return used + (size_t)(n > 0 ? n : 0);
    }
}

/* ---- the common case, eight bytes at a time ------------------------------ */

/* Motion text is short numbers ("-12.3456", "4.44089e-16"); the cost there
 * is branch mispredictions on digit-run lengths, so the runs are measured
 * and converted eight bytes at a time (the SWAR digit tricks of simdjson and
 * fast_float). Anything else goes to numparse_general. */
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define PG_NUMPARSE_SWAR 1

static inline uint64_t load8(const char *p)
{
    uint64_t w;
    memcpy(&w, p, sizeof w);
    return w;
}

/* Leading digits (0..8) of a word already XORed with '0' in every byte. A
 * carry out of a non-digit byte only reaches later bytes, so the count of
 * leading digits is exact. */
static inline int leading_digits(uint64_t t0)
{
    uint64_t t1 = t0 + 0x0606060606060606ULL;
    uint64_t bad = (t0 | t1) & 0xF0F0F0F0F0F0F0F0ULL;
    return bad ? __builtin_ctzll(bad) >> 3 : 8;
}

/* The value of the first n (1..8) digit bytes of t0. */
static inline uint64_t digits_value(uint64_t t0, int n)
{
    uint64_t v = t0 << (8 * (8 - n)); /* leading zero digits fill the word */
    v = v * 10 + (v >> 8);
    v = (((v & 0x000000FF000000FFULL) * (100 + (1000000ULL << 32))) +
         (((v >> 16) & 0x000000FF000000FFULL) * (1 + (10000ULL << 32)))) >> 32;
    return v;
}
#endif

static const uint64_t pg_pow10_small[9] = {1, 10, 100, 1000, 10000, 100000, 1000000,
                                           10000000, 100000000};

const char *pg_numparse(const char *p, const char *end, double *out)
{
#ifdef PG_NUMPARSE_SWAR
    if (end - p >= 24) {
        const char *q = p;
        int neg = *q == '-';
        q += neg;
        uint64_t t0 = load8(q) ^ 0x3030303030303030ULL;
        int nd = leading_digits(t0);
        if (nd == 8)
            return numparse_general(p, end, out);
        uint64_t m = nd ? digits_value(t0, nd) : 0;
        q += nd;
        int fd = 0;
        if (*q == '.') {
            q++;
            uint64_t u0 = load8(q) ^ 0x3030303030303030ULL;
            fd = leading_digits(u0);
            if (fd == 8)
                return numparse_general(p, end, out);
            if (fd)
                m = m * pg_pow10_small[fd] + digits_value(u0, fd);
            q += fd;
        }
        if (nd + fd == 0)
            return numparse_general(p, end, out);
        int e10 = -fd;
        if (*q == 'e' || *q == 'E') {
            const char *r = q + 1;
            int eneg = 0;
            if (*r == '-' || *r == '+') {
                eneg = *r == '-';
                r++;
            }
            /* r < p + 21 here, so three more bytes are in the buffer. */
            unsigned d0 = (unsigned)(r[0] - '0'), d1 = (unsigned)(r[1] - '0'),
                     d2 = (unsigned)(r[2] - '0');
            if (d0 >= 10)
                goto done; /* "12e": the 'e' is not part of the number */
            int ev = (int)d0;
            r++;
            if (d1 < 10) {
                ev = ev * 10 + (int)d1;
                r++;
                if (d2 < 10)
                    return numparse_general(p, end, out); /* 3+ exponent digits */
            }
            e10 += eneg ? -ev : ev;
            q = r;
        }
        if (e10 < -22 || e10 > 22)
            return numparse_general(p, end, out);
    done:;
        /* m has at most 14 digits: exact, and so is the power of ten. */
        double v = e10 < 0 ? (double)m / pg_pow10_exact[-e10] : (double)m * pg_pow10_exact[e10];
        *out = neg ? -v : v;
        return q;
    }
#endif
    return numparse_general(p, end, out);
}
