/* nn_batchnorm: see nn_batchnorm.h. A channel's values are B rows of L
 * contiguous floats, (b·C + c)·L onwards; each channel is walked row by row. */
#include "nn/nn_batchnorm.h"

#include <math.h>
#include <stddef.h>

void nn_batchnorm_forward(float *out, float *mean, float *rstd, float *running_mean,
                          float *running_var, const float *inp, const float *weight,
                          const float *bias, int B, int C, int L, float eps, float momentum,
                          int training)
{
    size_t n = (size_t)B * L;
    for (int c = 0; c < C; c++) {
        float m, rs;
        if (training) {
            double s = 0.0;
            for (int b = 0; b < B; b++) {
                const float *x = inp + ((size_t)b * C + c) * L;
                for (int l = 0; l < L; l++) s += x[l];
            }
            double mu = s / (double)n, v = 0.0;
            for (int b = 0; b < B; b++) {
                const float *x = inp + ((size_t)b * C + c) * L;
                for (int l = 0; l < L; l++) {
                    double d = x[l] - mu;
                    v += d * d;
                }
            }
            double var = v / (double)n, unbiased = n > 1 ? v / (double)(n - 1) : var;
            m = (float)mu;
            rs = (float)(1.0 / sqrt(var + eps));
            running_mean[c] = (float)((1.0 - momentum) * running_mean[c] + momentum * mu);
            running_var[c] = (float)((1.0 - momentum) * running_var[c] + momentum * unbiased);
        } else {
            m = running_mean[c];
            rs = (float)(1.0 / sqrt((double)running_var[c] + eps));
        }
        mean[c] = m;
        rstd[c] = rs;
        /* y = x·a + k with a = rs·w, k = b − m·a: one multiply-add per value */
        float a = rs * weight[c], k = bias[c] - m * a;
        for (int b = 0; b < B; b++) {
            const float *x = inp + ((size_t)b * C + c) * L;
            float *y = out + ((size_t)b * C + c) * L;
            for (int l = 0; l < L; l++) y[l] = x[l] * a + k;
        }
    }
}

void nn_batchnorm_affine(float *scale, float *shift, const float *running_mean,
                         const float *running_var, const float *weight, const float *bias, int C,
                         float eps)
{
    for (int c = 0; c < C; c++) {
        float rs = (float)(1.0 / sqrt((double)running_var[c] + eps));
        scale[c] = rs * weight[c];
        shift[c] = bias[c] - running_mean[c] * scale[c];
    }
}

void nn_batchnorm_backward(float *dinp, float *dweight, float *dbias, const float *dout,
                           const float *inp, const float *mean, const float *rstd,
                           const float *weight, int B, int C, int L, int training)
{
    size_t n = (size_t)B * L;
    for (int c = 0; c < C; c++) {
        float m = mean[c], rs = rstd[c], w = weight[c];
        /* Σ dy and Σ dy·xhat give dweight, dbias and, in training, the two
         * terms the batch statistics add:
         * dx = rs·w·(dy − mean(dy) − xhat·mean(dy·xhat)). */
        double sg = 0.0, sgx = 0.0;
        for (int b = 0; b < B; b++) {
            const float *x = inp + ((size_t)b * C + c) * L;
            const float *dy = dout + ((size_t)b * C + c) * L;
            for (int l = 0; l < L; l++) {
                sg += dy[l];
                sgx += (double)dy[l] * ((x[l] - m) * rs);
            }
        }
        if (dweight) dweight[c] += (float)sgx;
        if (dbias) dbias[c] += (float)sg;
        if (!dinp) continue;
        float a = rs * w;
        float mg = training ? (float)(sg / (double)n) : 0.0f;
        float mgx = training ? (float)(sgx / (double)n) : 0.0f;
        for (int b = 0; b < B; b++) {
            const float *x = inp + ((size_t)b * C + c) * L;
            const float *dy = dout + ((size_t)b * C + c) * L;
            float *dx = dinp + ((size_t)b * C + c) * L;
            for (int l = 0; l < L; l++) dx[l] += a * (dy[l] - mg - (x[l] - m) * rs * mgx);
        }
    }
}
