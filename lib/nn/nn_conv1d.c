/* nn_conv1d: see nn_conv1d.h.
 *
 * The im2col path is built from two cores over a generic "N channels in,
 * M channels out" convolution, so that forward, input gradient and both
 * directions of the transposed conv are the same code with different
 * (possibly flipped) weights:
 *   conv_apply: out[j][m][t] += Σ_{n,k} w[m][n][k] · inp[j][n][t+k-P]
 *   conv_wgrad: dw[m][n][k]  += Σ_{j,t} a[j][m][t] · c[j][n][t+k-P]          */
#include "nn/nn_conv1d.h"

#include <assert.h>
#include <string.h>

/* Floats of unrolled input per chunk; 4 MiB keeps a chunk near the caches. */
#define COL_BUDGET ((size_t)1 << 20)

static int imax(int a, int b) { return a > b ? a : b; }

static int chunk_samples(int IC, int OC, int T, int K)
{
    size_t per = (size_t)imax(IC, OC) * (size_t)K * (size_t)T;
    size_t nb = COL_BUDGET / per;
    return nb < 1 ? 1 : (int)nb;
}

size_t nn_conv1d_scratch_floats(int IC, int OC, int T, int K)
{
    size_t nb = (size_t)chunk_samples(IC, OC, T, K), C = (size_t)imax(IC, OC);
    return C * (size_t)K * nb * (size_t)T  /* col */
           + C * nb * (size_t)T            /* gathered outputs */
           + (size_t)IC * (size_t)OC * (size_t)K; /* flipped weights */
}

/* col[(n,k)][(j,t)] = inp[b0+j][n][t+k-P] (0 outside the clip), j < nj. */
static void im2col(float *col, const float *inp, int b0, int nj, int N, int T, int K)
{
    int P = (K - 1) / 2;
    size_t ld = (size_t)nj * T;
    for (int n = 0; n < N; n++)
        for (int k = 0; k < K; k++) {
            float *row = col + ((size_t)n * K + k) * ld;
            int shift = k - P;
            int t0 = -shift, t1 = T - shift; /* valid t: t0 <= t < t1, clamped to [0, T] */
            if (t0 < 0) t0 = 0;
            if (t0 > T) t0 = T;
            if (t1 > T) t1 = T;
            if (t1 < t0) t1 = t0;
            for (int j = 0; j < nj; j++) {
                float *dst = row + (size_t)j * T;
                const float *src = inp + ((size_t)(b0 + j) * N + n) * T;
                if (t0 > 0) memset(dst, 0, sizeof(float) * (size_t)t0);
                if (t1 > t0) memcpy(dst + t0, src + t0 + shift, sizeof(float) * (size_t)(t1 - t0));
                if (t1 < T) memset(dst + t1, 0, sizeof(float) * (size_t)(T - t1));
            }
        }
}

static void conv_apply(nn_gemm *gm, float *out, const float *inp, const float *w, int B, int N, int M, int T,
                       int K, float *scratch)
{
    int nb = chunk_samples(N, M, T, K);
    int C = imax(N, M);
    float *col = scratch;
    float *ybuf = col + (size_t)C * K * nb * T;
    for (int b0 = 0; b0 < B; b0 += nb) {
        int nj = B - b0 < nb ? B - b0 : nb;
        int ld = nj * T;
        im2col(col, inp, b0, nj, N, T, K);
        nn_gemm_sgemm(gm, CblasNoTrans, CblasNoTrans, M, ld, N * K, 1.0f, w, N * K, col,
                    ld, 0.0f, ybuf, ld);
        for (int j = 0; j < nj; j++)
            for (int m = 0; m < M; m++) {
                float *o = out + ((size_t)(b0 + j) * M + m) * T;
                const float *y = ybuf + (size_t)m * ld + (size_t)j * T;
                for (int t = 0; t < T; t++) o[t] += y[t];
            }
    }
}

static void conv_wgrad(nn_gemm *gm, float *dw, const float *a, const float *c, int B, int M, int N, int T,
                       int K, float *scratch)
{
    int nb = chunk_samples(N, M, T, K);
    int C = imax(N, M);
    float *col = scratch;
    float *abuf = col + (size_t)C * K * nb * T;
    for (int b0 = 0; b0 < B; b0 += nb) {
        int nj = B - b0 < nb ? B - b0 : nb;
        int ld = nj * T;
        for (int j = 0; j < nj; j++)
            for (int m = 0; m < M; m++)
                memcpy(abuf + (size_t)m * ld + (size_t)j * T, a + ((size_t)(b0 + j) * M + m) * T,
                       sizeof(float) * (size_t)T);
        im2col(col, c, b0, nj, N, T, K);
        nn_gemm_sgemm(gm, CblasNoTrans, CblasTrans, M, N * K, ld, 1.0f, abuf, ld, col,
                    ld, 1.0f, dw, N * K);
    }
}

/* dst[n][m][k] = src[m][n][K-1-k]: the weights of the adjoint convolution. */
static void flip_transpose(float *dst, const float *src, int M, int N, int K)
{
    for (int m = 0; m < M; m++)
        for (int n = 0; n < N; n++)
            for (int k = 0; k < K; k++)
                dst[((size_t)n * M + m) * K + k] = src[((size_t)m * N + n) * K + (K - 1 - k)];
}

static void fill_bias(float *out, const float *bias, int B, int C, int T)
{
    for (int b = 0; b < B; b++)
        for (int c = 0; c < C; c++) {
            float *o = out + ((size_t)b * C + c) * T;
            float v = bias ? bias[c] : 0.0f;
            for (int t = 0; t < T; t++) o[t] = v;
        }
}

/* Summed in double: a bias gathers B·T terms. */
static void bias_grad(float *dbias, const float *dout, int B, int C, int T)
{
    for (int c = 0; c < C; c++) {
        double s = 0.0;
        for (int b = 0; b < B; b++) {
            const float *d = dout + ((size_t)b * C + c) * T;
            for (int t = 0; t < T; t++) s += d[t];
        }
        dbias[c] += (float)s;
    }
}

static float *flip_buffer(float *scratch, int IC, int OC, int T, int K)
{
    return scratch + nn_conv1d_scratch_floats(IC, OC, T, K) - (size_t)IC * OC * K;
}

void nn_conv1d_forward(nn_gemm *gm, float *out, const float *inp, const float *weight, const float *bias,
                       int B, int IC, int OC, int T, int K, float *scratch)
{
    assert(K % 2 == 1 && K >= 1 && T >= 1);
    fill_bias(out, bias, B, OC, T);
    conv_apply(gm, out, inp, weight, B, IC, OC, T, K, scratch);
}

void nn_conv1d_backward(nn_gemm *gm, float *dinp, float *dweight, float *dbias, const float *dout,
                        const float *inp, const float *weight, int B, int IC, int OC, int T,
                        int K, float *scratch)
{
    assert(K % 2 == 1 && K >= 1 && T >= 1);
    if (dbias) bias_grad(dbias, dout, B, OC, T);
    if (dweight) conv_wgrad(gm, dweight, dout, inp, B, OC, IC, T, K, scratch);
    if (dinp) {
        float *wf = flip_buffer(scratch, IC, OC, T, K);
        flip_transpose(wf, weight, OC, IC, K); /* [IC][OC][K] */
        conv_apply(gm, dinp, dout, wf, B, OC, IC, T, K, scratch);
    }
}

void nn_conv1d_transposed_forward(nn_gemm *gm, float *out, const float *inp, const float *weight, const float *bias,
                        int B, int IC, int OC, int T, int K, float *scratch)
{
    assert(K % 2 == 1 && K >= 1 && T >= 1);
    float *wf = flip_buffer(scratch, IC, OC, T, K);
    flip_transpose(wf, weight, IC, OC, K); /* [OC][IC][K] */
    fill_bias(out, bias, B, OC, T);
    conv_apply(gm, out, inp, wf, B, IC, OC, T, K, scratch);
}

void nn_conv1d_transposed_backward(nn_gemm *gm, float *dinp, float *dweight, float *dbias, const float *dout,
                         const float *inp, const float *weight, int B, int IC, int OC, int T,
                         int K, float *scratch)
{
    assert(K % 2 == 1 && K >= 1 && T >= 1);
    if (dbias) bias_grad(dbias, dout, B, OC, T);
    /* dW[i][o][k] += Σ inp[j][i][s] · dout[j][o][s+k-P] */
    if (dweight) conv_wgrad(gm, dweight, inp, dout, B, IC, OC, T, K, scratch);
    /* dinp[j][i][t] += Σ W[i][o][k] · dout[j][o][t+k-P]: a plain conv by W. */
    if (dinp) conv_apply(gm, dinp, dout, weight, B, OC, IC, T, K, scratch);
}

void nn_conv1d_expand(float *wt, const float *weight, int IC, int OC, int T, int K)
{
    assert(K % 2 == 1 && K >= 1 && T >= 1);
    int P = (K - 1) / 2;
    size_t ld = (size_t)IC * T;
    for (int o = 0; o < OC; o++)
        for (int t = 0; t < T; t++) {
            float *row = wt + ((size_t)o * T + t) * ld;
            /* s runs over the taps k = s - t + P in [0, K) that land in the window. */
            int s0 = t - P < 0 ? 0 : t - P;
            int s1 = t - P + K > T ? T : t - P + K; /* one past the last s */
            for (int i = 0; i < IC; i++) {
                float *r = row + (size_t)i * T;
                const float *w = weight + ((size_t)o * IC + i) * K;
                memset(r, 0, sizeof(float) * (size_t)T);
                if (s1 > s0) memcpy(r + s0, w + (s0 - t + P), sizeof(float) * (size_t)(s1 - s0));
            }
        }
}

void nn_conv1d_forward_expanded(nn_gemm *gm, float *out, const float *inp, const float *wt, const float *bias,
                                int B, int IC, int OC, int T)
{
    int ICT = IC * T, OCT = OC * T;
    fill_bias(out, bias, B, OC, T);
    nn_gemm_sgemm(gm, CblasNoTrans, CblasTrans, B, OCT, ICT, 1.0f, inp, ICT, wt, ICT,
                1.0f, out, OCT);
}

void nn_conv1d_backward_expanded(nn_gemm *gm, float *dinp, float *dweight, float *dbias, float *dwt,
                                 const float *dout, const float *inp, const float *wt, int B,
                                 int IC, int OC, int T, int K)
{
    assert(K % 2 == 1 && K >= 1 && T >= 1);
    int ICT = IC * T, OCT = OC * T, P = (K - 1) / 2;
    if (dbias) bias_grad(dbias, dout, B, OC, T);
    if (dinp)
        nn_gemm_sgemm(gm, CblasNoTrans, CblasNoTrans, B, ICT, OCT, 1.0f, dout, OCT, wt,
                    ICT, 1.0f, dinp, ICT);
    if (dweight) {
        nn_gemm_sgemm(gm, CblasTrans, CblasNoTrans, OCT, ICT, B, 1.0f, dout, OCT, inp,
                    ICT, 0.0f, dwt, ICT);
        /* Fold: every band entry (o,t),(i,s) belongs to tap k = s - t + P. */
        for (int o = 0; o < OC; o++)
            for (int t = 0; t < T; t++) {
                const float *row = dwt + ((size_t)o * T + t) * ICT;
                int s0 = t - P < 0 ? 0 : t - P;
                int s1 = t - P + K > T ? T : t - P + K;
                for (int i = 0; i < IC; i++) {
                    const float *r = row + (size_t)i * T;
                    float *dw = dweight + ((size_t)o * IC + i) * K;
                    for (int s = s0; s < s1; s++) dw[s - t + P] += r[s];
                }
            }
    }
}
