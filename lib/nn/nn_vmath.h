/* nn_vmath: exp, sigmoid and tanh on several floats at a time, for the GRU's
 * gate loop (the control encoder spends a third of generation there with
 * libm's scalar expf).
 *
 * Written with GCC's vector extensions (also understood by clang), so every
 * build gets SIMD code, not only the -O3 -march=native one. The width is
 * the widest the build's target has (16 lanes with AVX-512, 8 with AVX, 4
 * with SSE); every lane does the same arithmetic, and C11 mode contracts no
 * multiply-add, so results do not depend on the width.
 *
 * exp is Cephes' expf: x = k·ln2 + r with |r| <= ln2/2 (ln2 split in two
 * parts so that r is exact), a degree-5 polynomial for e^r, and 2^k built
 * in the exponent bits. The input is clamped to [-87.3, 88.3], where 2^k
 * stays normal and e^x finite; relative error about 1.2e-7 (1-2 ulp), which
 * the PyTorch-twin tolerances (1e-5 and up) and the finite-difference
 * checks do not see. Callers run the last n < NN_VLEN elements of an array
 * through nn_vload_n / nn_vstore_n (a partial vector), the same arithmetic,
 * so a value's result does not depend on where it sits in the array. */
#ifndef NN_VMATH_H
#define NN_VMATH_H

#include <stdint.h>
#include <string.h>

#if defined(__AVX512F__)
#define NN_VLEN 16
#elif defined(__AVX__)
#define NN_VLEN 8
#else
#define NN_VLEN 4
#endif
typedef float nn_vf __attribute__((vector_size(NN_VLEN * sizeof(float))));
typedef int32_t nn_vi __attribute__((vector_size(NN_VLEN * sizeof(int32_t))));

static inline nn_vf nn_vload(const float *p)
{
    nn_vf v;
    memcpy(&v, p, sizeof v);
    return v;
}

static inline void nn_vstore(float *p, nn_vf v) { memcpy(p, &v, sizeof v); }

/* The first n (< NN_VLEN) floats of p, the rest zero. */
static inline nn_vf nn_vload_part(const float *p, int n)
{
    float t[NN_VLEN] = {0};
    memcpy(t, p, sizeof(float) * (size_t)n);
    return nn_vload(t);
}

static inline void nn_vstore_part(float *p, nn_vf v, int n)
{
    float t[NN_VLEN];
    nn_vstore(t, v);
    memcpy(p, t, sizeof(float) * (size_t)n);
}

/* n (1..NN_VLEN) floats: a whole vector, or the first n of one. */
static inline nn_vf nn_vload_n(const float *p, int n)
{
    return n == NN_VLEN ? nn_vload(p) : nn_vload_part(p, n);
}

static inline void nn_vstore_n(float *p, nn_vf v, int n)
{
    if (n == NN_VLEN) nn_vstore(p, v);
    else nn_vstore_part(p, v, n);
}

static inline nn_vf nn_vsplat(float x) { return (nn_vf){0} + x; }

/* Lane-wise a where mask is all ones, else b. */
static inline nn_vf nn_vselect(nn_vi mask, nn_vf a, nn_vf b)
{
    return (nn_vf)(((nn_vi)a & mask) | ((nn_vi)b & ~mask));
}

static inline nn_vf nn_vexp(nn_vf x)
{
    const nn_vf hi = nn_vsplat(88.3f), lo = nn_vsplat(-87.3f);
    x = nn_vselect(x > hi, hi, x);
    x = nn_vselect(x < lo, lo, x);
    /* k = round(x / ln2) with the 1.5·2^23 trick: exact for |k| < 2^22 */
    const nn_vf magic = nn_vsplat(12582912.0f);
    nn_vf k = (x * nn_vsplat(1.44269504088896341f) + magic) - magic;
    nn_vf r = x - k * nn_vsplat(0.693359375f);
    r = r - k * nn_vsplat(-2.12194440e-4f);
    nn_vf p = nn_vsplat(1.9875691500e-4f);
    p = p * r + nn_vsplat(1.3981999507e-3f);
    p = p * r + nn_vsplat(8.3334519073e-3f);
    p = p * r + nn_vsplat(4.1665795894e-2f);
    p = p * r + nn_vsplat(1.6666665459e-1f);
    p = p * r + nn_vsplat(5.0000001201e-1f);
    p = p * (r * r) + r + nn_vsplat(1.0f);
    nn_vi e = (__builtin_convertvector(k, nn_vi) + 127) << 23;
    return p * (nn_vf)e;
}

/* 1 / (1 + e^−x) */
static inline nn_vf nn_vsigmoid(nn_vf x)
{
    return nn_vsplat(1.0f) / (nn_vsplat(1.0f) + nn_vexp(-x));
}

/* 1 − 2 / (e^2x + 1): as accurate in absolute terms as libm's tanhf
 * (< 2.4e-7), at the cost of one exp. */
static inline nn_vf nn_vtanh(nn_vf x)
{
    return nn_vsplat(1.0f) - nn_vsplat(2.0f) / (nn_vexp(x + x) + nn_vsplat(1.0f));
}

#endif
