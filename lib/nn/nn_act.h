/* nn_act: element-wise activations and the row softmax.
 *
 * The backward passes read the forward's OUTPUT, not its input, so a forward
 * may run in place (out == inp). Backward accumulates (+=) into dinp. */
#ifndef NN_ACT_H
#define NN_ACT_H

#include <stddef.h>

/* ELU with alpha = 1 (PyTorch's default): x > 0 ? x : exp(x) - 1. */
void nn_act_elu_forward(float *out, const float *inp, size_t n);
/* Slope 1 where out > 0, else exp(x) = out + 1. */
void nn_act_elu_backward(float *dinp, const float *dout, const float *out, size_t n);

/* ReLU: max(x, 0); slope 1 where out > 0 (0 at x = 0, as PyTorch). */
void nn_act_relu_forward(float *out, const float *inp, size_t n);
void nn_act_relu_backward(float *dinp, const float *dout, const float *out, size_t n);

/* Softmax over each row of inp[R][N] (max-shifted). */
void nn_act_softmax_forward(float *out, const float *inp, int R, int N);
/* dinp = out · (dout - Σ dout·out) per row. */
void nn_act_softmax_backward(float *dinp, const float *dout, const float *out, int R, int N);

#endif
