/* nn_expert: see nn_expert.h. */
#include "nn_expert.h"

#include <cblas.h>
#include <math.h>
#include <stddef.h>

void pg_expert_init(float *weight, float *bias, int K, int IC, int OC, pg_rng *rng)
{
    float wb = (float)sqrt(6.0 / ((double)IC * OC)), bb = (float)sqrt(6.0 / OC);
    pg_rng_fill_uniform(rng, weight, (size_t)K * IC * OC, -wb, wb);
    pg_rng_fill_uniform(rng, bias, (size_t)K * OC, -bb, bb);
}

void pg_expert_forward(float *out, float *xa, const float *inp, const float *alpha,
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
    /* out = α · bias, then += xa · weight. With a few samples (generation
     * steps) a GEMM spends most of its time packing the weight (61 MB over
     * the three layers at the reference size); a matrix-vector product per
     * sample streams it instead, which is faster up to 3 samples
     * (bench_generate; docs/benchmarks.md). */
    if (B <= PG_EXPERT_GEMV_MAX) {
        for (int b = 0; b < B; b++) {
            const float *ab = alpha + (size_t)b * K;
            float *o = out + (size_t)b * OC;
            cblas_sgemv(CblasRowMajor, CblasTrans, K, OC, 1.0f, bias, OC, ab, 1, 0.0f, o, 1);
            cblas_sgemv(CblasRowMajor, CblasTrans, (int)KI, OC, 1.0f, weight, OC,
                        xa + (size_t)b * KI, 1, 1.0f, o, 1);
        }
        return;
    }
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, B, OC, K, 1.0f, alpha, K, bias, OC,
                0.0f, out, OC);
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, B, OC, (int)KI, 1.0f, xa, (int)KI,
                weight, OC, 1.0f, out, OC);
}

void pg_expert_backward(float *dinp, float *dalpha, float *dweight, float *dbias, float *dxa,
                        const float *dout, const float *inp, const float *xa,
                        const float *alpha, const float *weight, const float *bias, int B,
                        int K, int IC, int OC)
{
    size_t KI = (size_t)K * IC;
    if (dweight)
        cblas_sgemm(CblasRowMajor, CblasTrans, CblasNoTrans, (int)KI, OC, B, 1.0f, xa, (int)KI,
                    dout, OC, 1.0f, dweight, OC);
    if (dbias)
        cblas_sgemm(CblasRowMajor, CblasTrans, CblasNoTrans, K, OC, B, 1.0f, alpha, K, dout, OC,
                    1.0f, dbias, OC);
    if (!dinp && !dalpha) return;
    /* dxa = dout · weightᵀ, then back through xa = α ⊗ x */
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, B, (int)KI, OC, 1.0f, dout, OC, weight,
                OC, 0.0f, dxa, (int)KI);
    if (dalpha) /* the bias term: dα[b][i] += dout[b] · bias[i] */
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, B, K, OC, 1.0f, dout, OC, bias, OC,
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
