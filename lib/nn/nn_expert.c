/* nn_expert: see nn_expert.h. */
#include "nn/nn_expert.h"

#include <math.h>
#include <stddef.h>

void nn_expert_init(float *weight, float *bias, int K, int IC, int OC, nn_rng *rng)
{
    float wb = (float)sqrt(6.0 / ((double)IC * OC)), bb = (float)sqrt(6.0 / OC);
    nn_rng_fill_uniform(rng, weight, (size_t)K * IC * OC, -wb, wb);
    nn_rng_fill_uniform(rng, bias, (size_t)K * OC, -bb, bb);
}

void nn_expert_forward(nn_gemm *gm, float *out, float *xa, const float *inp, const float *alpha,
                       const float *weight, const float *bias, int B, int K, int IC, int OC)
{
    size_t KI = (size_t)K * IC;
    for (int b = 0; b < B; b++) {
        const float *x = inp + (size_t)b * IC;
        for (int i = 0; i < K; i++) {
            float a = alpha[(size_t)b * K + i];
            float *row = xa + (size_t)b * KI + (size_t)i * IC;
            for (int j = 0; j < IC; j++) row[j] = a * x[j];
        }
    }
    /* out = α · bias, then += xa · weight. For a few samples (generation
     * steps) one GEMM spends most of its time packing the weight (61 MB
     * over the three layers at the reference size) for a product that is
     * B multiply-adds per weight. Products of PG_EXPERT_CHUNK_ROWS rows of
     * the weight at a time are small enough for OpenBLAS's small-matrix
     * path, which reads the operands in place: 3× faster at 8 samples on
     * OpenBLAS 0.3.21, and as fast as a matrix-vector product at 1
     * (docs/benchmarks.md). Larger batches (training) pack as usual. */
    nn_gemm_sgemm(gm, CblasNoTrans, CblasNoTrans, B, OC, K, 1.0f, alpha, K, bias, OC,
                0.0f, out, OC);
    if (B > PG_EXPERT_CHUNK_MAX) {
        nn_gemm_sgemm(gm, CblasNoTrans, CblasNoTrans, B, OC, (int)KI, 1.0f, xa, (int)KI,
                    weight, OC, 1.0f, out, OC);
        return;
    }
    for (size_t r = 0; r < KI; r += PG_EXPERT_CHUNK_ROWS) {
        int n = KI - r < PG_EXPERT_CHUNK_ROWS ? (int)(KI - r) : PG_EXPERT_CHUNK_ROWS;
        nn_gemm_sgemm(gm, CblasNoTrans, CblasNoTrans, B, OC, n, 1.0f, xa + r, (int)KI,
                    weight + r * (size_t)OC, OC, 1.0f, out, OC);
    }
}

void nn_expert_backward(nn_gemm *gm, float *dinp, float *dalpha, float *dweight, float *dbias, float *dxa,
                        const float *dout, const float *inp, const float *xa,
                        const float *alpha, const float *weight, const float *bias, int B,
                        int K, int IC, int OC)
{
    size_t KI = (size_t)K * IC;
    if (dweight)
        nn_gemm_sgemm(gm, CblasTrans, CblasNoTrans, (int)KI, OC, B, 1.0f, xa, (int)KI,
                    dout, OC, 1.0f, dweight, OC);
    if (dbias)
        nn_gemm_sgemm(gm, CblasTrans, CblasNoTrans, K, OC, B, 1.0f, alpha, K, dout, OC,
                    1.0f, dbias, OC);
    if (!dinp && !dalpha) return;
    /* dxa = dout · weightᵀ, then back through xa = α ⊗ x */
    nn_gemm_sgemm(gm, CblasNoTrans, CblasTrans, B, (int)KI, OC, 1.0f, dout, OC, weight,
                OC, 0.0f, dxa, (int)KI);
    if (dalpha) /* the bias term: dα[b][i] += dout[b] · bias[i] */
        nn_gemm_sgemm(gm, CblasNoTrans, CblasTrans, B, K, OC, 1.0f, dout, OC, bias, OC,
                    1.0f, dalpha, K);
    for (int b = 0; b < B; b++) {
        const float *x = inp + (size_t)b * IC;
        float *dx = dinp ? dinp + (size_t)b * IC : NULL;
        for (int i = 0; i < K; i++) {
            const float *g = dxa + (size_t)b * KI + (size_t)i * IC;
            float a = alpha[(size_t)b * K + i];
            if (dalpha) {
                float s = 0.0f;
                for (int j = 0; j < IC; j++) s += g[j] * x[j];
                dalpha[(size_t)b * K + i] += s;
            }
            if (dx)
                for (int j = 0; j < IC; j++) dx[j] += a * g[j];
        }
    }
}
