/* nn_dropout: see nn_dropout.h. */
#include "nn/nn_dropout.h"

#include <assert.h>
#include <string.h>

void nn_dropout_forward(float *out, float *mask, const float *inp, size_t n, float p,
                        int training, nn_rng *rng)
{
    assert(p >= 0.0f && p < 1.0f);
    if (!training) {
        if (out != inp) memmove(out, inp, sizeof(float) * n);
        return;
    }
    float scale = 1.0f / (1.0f - p);
    for (size_t i = 0; i < n; i++) {
        mask[i] = nn_rng_uniform(rng) < (double)p ? 0.0f : scale;
        out[i] = inp[i] * mask[i];
    }
}

void nn_dropout_backward(float *dinp, const float *dout, const float *mask, size_t n,
                         int training)
{
    if (!training) {
        for (size_t i = 0; i < n; i++) dinp[i] += dout[i];
        return;
    }
    for (size_t i = 0; i < n; i++) dinp[i] += dout[i] * mask[i];
}
