/* nn_batchnorm: PyTorch's BatchNorm1d, as the motion generator uses it twice
 * (SPEC §7):
 *   (a) over a [B][C][L] tensor: the control encoder's 61 window positions
 *       are the C channels, each with its own scale/shift and running
 *       statistics, taken over the B·L values of that channel;
 *   (b) over plain [B][C] features (L = 1), after the GRU.
 *
 *   out[b][c][l] = (inp[b][c][l] − μ_c) / √(σ²_c + eps) · weight[c] + bias[c]
 *
 * Training mode uses the batch's mean and BIASED variance (n = B·L) and then
 * moves the running statistics toward the batch's with momentum m, using the
 * UNBIASED variance as PyTorch does:
 *   running_mean ← (1 − m)·running_mean + m·μ
 *   running_var  ← (1 − m)·running_var  + m·σ²·n/(n − 1)
 * (n = 1, where PyTorch refuses to train, updates with the biased σ² = 0.)
 * Inference mode normalises with the running statistics and leaves them be.
 * PyTorch's defaults: eps 1e-5, momentum 0.1, weight 1, bias 0, running
 * mean 0 and variance 1. Statistics are summed in double. */
#ifndef NN_BATCHNORM_H
#define NN_BATCHNORM_H

#define PG_BN_EPS 1e-5f
#define PG_BN_MOMENTUM 0.1f

/* out[B][C][L] from inp[B][C][L]. Caches mean[C] and rstd[C] =
 * 1/√(var + eps) for the backward: the batch's (training) or the running
 * statistics' (inference). training = 1 also updates running_mean[C] and
 * running_var[C]. out may not alias inp (the backward reads inp). */
void nn_batchnorm_forward(float *out, float *mean, float *rstd, float *running_mean,
                          float *running_var, const float *inp, const float *weight,
                          const float *bias, int B, int C, int L, float eps, float momentum,
                          int training);

/* Inference mode as a per-channel affine map, out = inp·scale[c] + shift[c],
 * with the same arithmetic as nn_batchnorm_forward's (for callers that fuse
 * it with what follows). */
void nn_batchnorm_affine(float *scale, float *shift, const float *running_mean,
                         const float *running_var, const float *weight, const float *bias, int C,
                         float eps);

/* dinp[B][C][L] += ..., dweight[C] += ..., dbias[C] += ... (any may be NULL),
 * for the mode the forward ran in: in training the gradient flows through
 * the batch statistics too; in inference the layer is a fixed affine map. */
void nn_batchnorm_backward(float *dinp, float *dweight, float *dbias, const float *dout,
                           const float *inp, const float *mean, const float *rstd,
                           const float *weight, int B, int C, int L, int training);

#endif
