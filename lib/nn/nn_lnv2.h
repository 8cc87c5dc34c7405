/* nn_lnv2: AI4Animation's "LN_v2" normalisation, as the DeepPhase PAE uses
 * it after its first conv of the encoder and of the decoder.
 *
 * Each row (one channel of one sample, T time steps) is normalised over
 * time with its own mean and biased variance, then scaled and shifted by
 * parameters that belong to the TIME STEP (alpha[T], beta[T], shared by all
 * rows):  out[r][t] = (inp[r][t] - mean_r) / sqrt(var_r + eps) · alpha[t] + beta[t].
 * The reference initialises alpha = 1, beta = 0, eps = 1e-5. */
#ifndef NN_LNV2_H
#define NN_LNV2_H

#define PG_LNV2_EPS 1e-5f

/* out[R][T] from inp[R][T]; caches mean[R] and rstd[R] = 1/sqrt(var+eps)
 * for the backward. */
void nn_lnv2_forward(float *out, float *mean, float *rstd, const float *inp, const float *alpha,
                     const float *beta, int R, int T, float eps);

/* dinp[R][T] += ..., dalpha[T] += ..., dbeta[T] += ... (any may be NULL). */
void nn_lnv2_backward(float *dinp, float *dalpha, float *dbeta, const float *dout,
                      const float *inp, const float *mean, const float *rstd, const float *alpha,
                      int R, int T);

#endif
