/* nn_conv1d: 1-D convolution and transposed convolution, stride 1, zero
 * "same" padding P = (K-1)/2 (K odd), so every output has the input's T
 * frames. Tensors are [B][C][T] (PyTorch's Conv1d layout), float32.
 *
 *   Conv1d          out[b][o][t] = bias[o] + Σ_i Σ_k W[o][i][k] · inp[b][i][t+k-P]
 *   ConvTranspose1d out[b][o][t] = bias[o] + Σ_i Σ_k W[i][o][k] · inp[b][i][t-k+P]
 *
 * (weights in PyTorch's layouts: Conv1d [OC][IC][K], ConvTranspose1d
 * [IC][OC][K]; a transposed conv is a conv with flipped, transposed weights.)
 *
 * Two ways to the same numbers:
 *  - im2col: chunks of samples are unrolled into a (IC·K) x (chunk·T) matrix
 *    and multiplied by W with sgemm. Any K; the VQ-VAE's kernel-3 convs.
 *  - expanded: W is expanded once into its banded (OC·T) x (IC·T) matrix
 *    Wt[(o,t)][(i,s)] = W[o][i][s-t+P], and the whole batch is one sgemm
 *    out[B][OC·T] = inp[B][IC·T] · Wtᵀ. Several times faster when K is close
 *    to T (the PAE: K = T = 61) because the GEMM is large in every dimension.
 *
 * Backward functions accumulate (+=) into dinp, dweight, dbias; each may be
 * NULL to skip it (dinp of a first layer). */
#ifndef NN_CONV1D_H
#define NN_CONV1D_H

#include "nn/nn_gemm.h"

#include <stddef.h>

/* Floats of scratch the im2col functions need for these sizes (any batch). */
size_t nn_conv1d_scratch_floats(int IC, int OC, int T, int K);

/* im2col path. scratch: nn_conv1d_scratch_floats(IC, OC, T, K) floats.
 * out[B][OC][T] from inp[B][IC][T], weight[OC][IC][K], bias[OC] (or NULL). */
void nn_conv1d_forward(nn_gemm *gm, float *out, const float *inp, const float *weight, const float *bias,
                       int B, int IC, int OC, int T, int K, float *scratch);
void nn_conv1d_backward(nn_gemm *gm, float *dinp, float *dweight, float *dbias, const float *dout,
                        const float *inp, const float *weight, int B, int IC, int OC, int T,
                        int K, float *scratch);

/* ConvTranspose1d, weight[IC][OC][K], im2col path; same scratch size. */
void nn_conv1d_transposed_forward(nn_gemm *gm, float *out, const float *inp, const float *weight, const float *bias,
                        int B, int IC, int OC, int T, int K, float *scratch);
void nn_conv1d_transposed_backward(nn_gemm *gm, float *dinp, float *dweight, float *dbias, const float *dout,
                         const float *inp, const float *weight, int B, int IC, int OC, int T,
                         int K, float *scratch);

/* Expanded path. wt[(OC·T)][(IC·T)] = the banded matrix of weight[OC][IC][K]. */
void nn_conv1d_expand(float *wt, const float *weight, int IC, int OC, int T, int K);
/* out[B][OC][T] = inp · wtᵀ + bias. */
void nn_conv1d_forward_expanded(nn_gemm *gm, float *out, const float *inp, const float *wt, const float *bias,
                                int B, int IC, int OC, int T);
/* dwt: scratch of OC·T·IC·T floats (the gradient of wt before it is folded
 * back onto the K taps). */
void nn_conv1d_backward_expanded(nn_gemm *gm, float *dinp, float *dweight, float *dbias, float *dwt,
                                 const float *dout, const float *inp, const float *wt, int B,
                                 int IC, int OC, int T, int K);

#endif
