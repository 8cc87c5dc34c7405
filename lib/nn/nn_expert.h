/* nn_expert: the motion network's mixture-of-experts layer (SPEC §7),
 *
 *   E(x, α) = Σ_i α_i (x · W_i + b_i),   i = 1..K experts,
 *
 * per sample, with the blend weights α[B][K] from the gating network.
 * Weights are stored as the reference's ExpertLinear stores them,
 * weight[K][IC][OC] (x · W_i, not W_i · x) and bias[K][OC] (its [K][1][OC]).
 *
 * All K experts run as ONE sgemm: the input is expanded per sample into
 *   xa[b][i][j] = α[b][i] · x[b][j]            [B][K·IC]
 * so that  out = xa · weight + α · bias,  weight viewed as [K·IC][OC].
 * (The other single-GEMM form, X · [W_1..W_K] as a [B][K·OC] product blended
 * afterwards, does the same flops; bench_moe measures both.) xa is the cache
 * the backward needs. */
#ifndef NN_EXPERT_H
#define NN_EXPERT_H

#include "nn/nn_gemm.h"

#include "nn/nn_rng.h"

/* The reference's initialisation: weight uniform in ±√(6/(IC·OC)), bias
 * uniform in ±√(6/OC) (its ExpertLinear.weights of shape [K][1][OC]). */
void nn_expert_init(float *weight, float *bias, int K, int IC, int OC, nn_rng *rng);

/* Batches up to PG_EXPERT_CHUNK_MAX samples (generation steps) multiply by
 * the weight PG_EXPERT_CHUNK_ROWS rows at a time (see nn_expert.c; chosen
 * by measurement, bench_generate). */
#define PG_EXPERT_CHUNK_MAX 24
#define PG_EXPERT_CHUNK_ROWS 16

/* out[B][OC] from inp[B][IC] and alpha[B][K]; writes the cache xa[B][K·IC]. */
void nn_expert_forward(nn_gemm *gm, float *out, float *xa, const float *inp, const float *alpha,
                       const float *weight, const float *bias, int B, int K, int IC, int OC);

/* dinp[B][IC], dalpha[B][K], dweight[K][IC][OC], dbias[K][OC] += ... (any of
 * the four may be NULL). dxa: scratch of B·K·IC floats (needed when dinp or
 * dalpha is wanted). */
void nn_expert_backward(nn_gemm *gm, float *dinp, float *dalpha, float *dweight, float *dbias, float *dxa,
                        const float *dout, const float *inp, const float *xa,
                        const float *alpha, const float *weight, const float *bias, int B,
                        int K, int IC, int OC);

#endif
