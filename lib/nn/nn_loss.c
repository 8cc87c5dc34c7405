/* nn_loss: see nn_loss.h. */
#include "nn/nn_loss.h"

float nn_loss_mse_forward(const float *pred, const float *target, size_t n)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++) {
        double d = (double)pred[i] - target[i];
        s += d * d;
    }
    return n ? (float)(s / (double)n) : 0.0f;
}

void nn_loss_mse_backward(float *dpred, const float *pred, const float *target, size_t n, float dloss)
{
    if (!n) return;
    float k = (float)(2.0 * dloss / (double)n);
    for (size_t i = 0; i < n; i++) dpred[i] += k * (pred[i] - target[i]);
}
