/* nn_lnv2: see nn_lnv2.h. Row statistics are summed in double: a 61-step
 * mean is cheap either way and this keeps it independent of the order. */
#include "nn/nn_lnv2.h"

#include <math.h>
#include <stddef.h>

void nn_lnv2_forward(float *out, float *mean, float *rstd, const float *inp, const float *alpha,
                     const float *beta, int R, int T, float eps)
{
    for (int r = 0; r < R; r++) {
        const float *x = inp + (size_t)r * T;
        float *y = out + (size_t)r * T;
        double s = 0.0;
        for (int t = 0; t < T; t++) s += x[t];
        float m = (float)(s / T);
        double v = 0.0;
        for (int t = 0; t < T; t++) {
            double d = (double)x[t] - m;
            v += d * d;
        }
        float rs = (float)(1.0 / sqrt(v / T + eps));
        for (int t = 0; t < T; t++) y[t] = (x[t] - m) * rs * alpha[t] + beta[t];
        mean[r] = m;
        rstd[r] = rs;
    }
}

void nn_lnv2_backward(float *dinp, float *dalpha, float *dbeta, const float *dout,
                      const float *inp, const float *mean, const float *rstd, const float *alpha,
                      int R, int T)
{
    for (int r = 0; r < R; r++) {
        const float *x = inp + (size_t)r * T;
        const float *dy = dout + (size_t)r * T;
        float m = mean[r], rs = rstd[r];
        /* With xhat = (x - m)·rs and g = dy·alpha:
         * dx = rs · (g - mean(g) - xhat · mean(g · xhat)). */
        double sg = 0.0, sgx = 0.0;
        for (int t = 0; t < T; t++) {
            float xh = (x[t] - m) * rs;
            float g = dy[t] * alpha[t];
            sg += g;
            sgx += (double)g * xh;
            if (dalpha) dalpha[t] += dy[t] * xh;
            if (dbeta) dbeta[t] += dy[t];
        }
        if (dinp) {
            float mg = (float)(sg / T), mgx = (float)(sgx / T);
            float *dx = dinp + (size_t)r * T;
            for (int t = 0; t < T; t++) {
                float xh = (x[t] - m) * rs;
                dx[t] += rs * (dy[t] * alpha[t] - mg - xh * mgx);
            }
        }
    }
}
