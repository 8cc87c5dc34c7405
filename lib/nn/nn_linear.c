/* nn_linear: see nn_linear.h. */
#include "nn/nn_linear.h"

#include <stddef.h>

void nn_linear_forward(nn_gemm *gm, float *out, const float *inp, const float *weight, const float *bias,
                       int B, int IC, int OC)
{
    float beta = 0.0f;
    if (bias) {
        for (int b = 0; b < B; b++)
            for (int o = 0; o < OC; o++) out[(size_t)b * OC + o] = bias[o];
        beta = 1.0f;
    }
    nn_gemm_sgemm(gm, CblasNoTrans, CblasTrans, B, OC, IC, 1.0f, inp, IC, weight, IC,
                beta, out, OC);
}

void nn_linear_backward(nn_gemm *gm, float *dinp, float *dweight, float *dbias, const float *dout,
                        const float *inp, const float *weight, int B, int IC, int OC)
{
    if (dinp)
        nn_gemm_sgemm(gm, CblasNoTrans, CblasNoTrans, B, IC, OC, 1.0f, dout, OC,
                    weight, IC, 1.0f, dinp, IC);
    if (dweight)
        nn_gemm_sgemm(gm, CblasTrans, CblasNoTrans, OC, IC, B, 1.0f, dout, OC, inp, IC,
                    1.0f, dweight, IC);
    if (dbias)
        for (int b = 0; b < B; b++)
            for (int o = 0; o < OC; o++) dbias[o] += dout[(size_t)b * OC + o];
}
