/* nn_linear: fully connected layer, out = inp · Wᵀ + b, through sgemm.
 *
 * Weights are stored as PyTorch's nn.Linear stores them, [OC][IC], so a
 * reference state dict copies in as is. Backward accumulates (+=) into the
 * gradient buffers; any of dinp, dweight, dbias may be NULL to skip it. */
#ifndef NN_LINEAR_H
#define NN_LINEAR_H

#include "nn/nn_gemm.h"

/* out[B][OC] = inp[B][IC] · weight[OC][IC]ᵀ + bias[OC] (bias may be NULL). */
void nn_linear_forward(nn_gemm *gm, float *out, const float *inp, const float *weight, const float *bias,
                       int B, int IC, int OC);

/* dinp[B][IC] += dout · weight; dweight[OC][IC] += doutᵀ · inp;
 * dbias[OC] += Σ_b dout[b]. */
void nn_linear_backward(nn_gemm *gm, float *dinp, float *dweight, float *dbias, const float *dout,
                        const float *inp, const float *weight, int B, int IC, int OC);

#endif
