/* Tests of nn_vmath (the GRU's vector exp, sigmoid and tanh) against libm
 * in double: accuracy over the whole range the gates see, the clamps at
 * both ends, NaN passing through, and that a value's result does not
 * depend on its lane or on whether it came through a partial vector. */
#include "check.h"
#include "nn/nn_vmath.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

enum { N = 400001 };

static float xs[N], ys[N];

/* f over xs[0..n) in whole vectors and one partial one, as the GRU runs it */
static void apply(nn_vf (*f)(nn_vf), float *y, const float *x, int n)
{
    for (int j = 0; j < n; j += NN_VLEN) {
        int k = n - j < NN_VLEN ? n - j : NN_VLEN;
        nn_vstore_n(y + j, f(nn_vload_n(x + j, k)), k);
    }
}

static void sweep(float lo, float hi)
{
    for (int i = 0; i < N; i++) xs[i] = lo + (hi - lo) * (float)i / (float)(N - 1);
}

static void test_exp(void)
{
    sweep(-87.0f, 88.0f);
    apply(nn_vexp, ys, xs, N);
    double worst = 0.0;
    for (int i = 0; i < N; i++) {
        double want = exp((double)xs[i]);
        worst = fmax(worst, fabs(ys[i] - want) / want);
    }
    printf("test_vmath: exp on [-87, 88]: worst relative error %.2e\n", worst);
    CHECK_MSG(worst < 2.5e-7, "exp relative error %.3e (tolerance 2.5e-7)", worst);
    /* exact where the polynomial is exact */
    float one;
    nn_vstore_part(&one, nn_vexp(nn_vsplat(0.0f)), 1);
    CHECK(one == 1.0f);
    /* clamped, finite and normal at the ends, never inf or 0 */
    float big[NN_VLEN], small[NN_VLEN];
    nn_vstore(big, nn_vexp(nn_vsplat(1000.0f)));
    nn_vstore(small, nn_vexp(nn_vsplat(-1000.0f)));
    CHECK(isfinite(big[0]) && big[0] > 1e38f);
    CHECK(isnormal(small[0]) && small[0] < 1e-37f);
    nn_vstore(big, nn_vexp(nn_vsplat(INFINITY)));
    CHECK(isfinite(big[0]));
    float nan[NN_VLEN];
    nn_vstore(nan, nn_vexp(nn_vsplat(NAN)));
    CHECK(isnan(nan[0]));
}

static void test_sigmoid_tanh(void)
{
    sweep(-40.0f, 40.0f);
    apply(nn_vsigmoid, ys, xs, N);
    double ws = 0.0;
    for (int i = 0; i < N; i++) ws = fmax(ws, fabs(ys[i] - 1.0 / (1.0 + exp(-(double)xs[i]))));
    apply(nn_vtanh, ys, xs, N);
    double wt = 0.0;
    for (int i = 0; i < N; i++) wt = fmax(wt, fabs(ys[i] - tanh((double)xs[i])));
    printf("test_vmath: sigmoid, tanh on [-40, 40]: worst absolute error %.2e, %.2e\n", ws, wt);
    CHECK_MSG(ws < 1.5e-7, "sigmoid absolute error %.3e (tolerance 1.5e-7)", ws);
    CHECK_MSG(wt < 3e-7, "tanh absolute error %.3e (tolerance 3e-7)", wt);
    /* saturation: exactly 0/1 and ±1 far out, in range */
    float v[NN_VLEN];
    nn_vstore(v, nn_vsigmoid(nn_vsplat(200.0f)));
    CHECK(v[0] == 1.0f);
    nn_vstore(v, nn_vsigmoid(nn_vsplat(-200.0f)));
    CHECK(v[0] >= 0.0f && v[0] < 1e-37f);
    nn_vstore(v, nn_vtanh(nn_vsplat(200.0f)));
    CHECK(v[0] == 1.0f);
    nn_vstore(v, nn_vtanh(nn_vsplat(-200.0f)));
    CHECK(v[0] == -1.0f);
    nn_vstore(v, nn_vtanh(nn_vsplat(NAN)));
    CHECK(isnan(v[0]));
    nn_vstore(v, nn_vsigmoid(nn_vsplat(NAN)));
    CHECK(isnan(v[0]));
}

/* The same value gives the same bits in every lane and through the
 * partial-vector path (so results do not depend on array offsets). */
static void test_lanes(void)
{
    float x[NN_VLEN], y[NN_VLEN];
    for (int k = 0; k < NN_VLEN; k++) x[k] = -3.7f + 0.9f * (float)k;
    nn_vstore(y, nn_vtanh(nn_vload(x)));
    int same = 1;
    for (int k = 0; k < NN_VLEN; k++) {
        float one[NN_VLEN] = {0}, r;
        one[0] = x[k];
        nn_vstore_part(&r, nn_vtanh(nn_vload_part(one, 1)), 1);
        same &= memcmp(&r, &y[k], sizeof r) == 0;
        float rot[NN_VLEN];
        for (int j = 0; j < NN_VLEN; j++) rot[j] = x[(j + k) % NN_VLEN];
        float out[NN_VLEN];
        nn_vstore(out, nn_vtanh(nn_vload(rot)));
        same &= memcmp(&out[0], &y[k], sizeof(float)) == 0;
    }
    CHECK_MSG(same, "a value's tanh depends on its lane");
    int n = NN_VLEN - 1;
    float part[NN_VLEN] = {0};
    nn_vstore_part(part, nn_vsplat(5.0f), n);
    CHECK(part[n - 1] == 5.0f && part[n] == 0.0f); /* stores only n */
}

int main(void)
{
    test_exp();
    test_sigmoid_tanh();
    test_lanes();
    return check_report("test_vmath");
}
