/* nn_act: see nn_act.h. */
#include "nn/nn_act.h"

#include <math.h>

void nn_act_elu_forward(float *out, const float *inp, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        float x = inp[i];
        out[i] = x > 0.0f ? x : expm1f(x);
    }
}

void nn_act_elu_backward(float *dinp, const float *dout, const float *out, size_t n)
{
    for (size_t i = 0; i < n; i++) dinp[i] += dout[i] * (out[i] > 0.0f ? 1.0f : out[i] + 1.0f);
}

void nn_act_relu_forward(float *out, const float *inp, size_t n)
{
    for (size_t i = 0; i < n; i++) out[i] = inp[i] > 0.0f ? inp[i] : 0.0f;
}

void nn_act_relu_backward(float *dinp, const float *dout, const float *out, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (out[i] > 0.0f) dinp[i] += dout[i];
}

void nn_act_softmax_forward(float *out, const float *inp, int R, int N)
{
    for (int r = 0; r < R; r++) {
        const float *x = inp + (size_t)r * N;
        float *y = out + (size_t)r * N;
        float mx = x[0];
        for (int i = 1; i < N; i++)
            if (x[i] > mx) mx = x[i];
        double s = 0.0;
        for (int i = 0; i < N; i++) {
            y[i] = expf(x[i] - mx);
            s += y[i];
        }
        float inv = (float)(1.0 / s);
        for (int i = 0; i < N; i++) y[i] *= inv;
    }
}

void nn_act_softmax_backward(float *dinp, const float *dout, const float *out, int R, int N)
{
    for (int r = 0; r < R; r++) {
        const float *y = out + (size_t)r * N, *dy = dout + (size_t)r * N;
        float *dx = dinp + (size_t)r * N;
        double dot = 0.0;
        for (int i = 0; i < N; i++) dot += (double)dy[i] * y[i];
        for (int i = 0; i < N; i++) dx[i] += y[i] * (dy[i] - (float)dot);
    }
}
