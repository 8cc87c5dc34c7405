/* nn_loss: mean squared error, the loss of all three models
 * (PyTorch's MSELoss with reduction "mean": over every element). */
#ifndef NN_LOSS_H
#define NN_LOSS_H

#include <stddef.h>

/* mean((pred - target)²) over n elements, summed in double. */
float nn_loss_mse_forward(const float *pred, const float *target, size_t n);
/* dpred += dloss · 2 (pred - target) / n. */
void nn_loss_mse_backward(float *dpred, const float *pred, const float *target, size_t n, float dloss);

#endif
