/* nn_spectral: see nn_spectral.h. */
#include "nn/nn_spectral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int nn_spectral_init(nn_spectral *s, int T, double window, pg_err *err)
{
    memset(s, 0, sizeof *s);
    if (T < 2 || T > 100000) return pg_err_fail(err, "spectral: window of %d frames (expected 2..100000)", T);
    if (!(window > 0.0) || !isfinite(window))
        return pg_err_fail(err, "spectral: window of %g s (expected > 0)", window);
    s->T = T;
    s->K = T / 2;
    s->tpi = (float)(2.0 * M_PI);
    int W = 2 * (s->K + 1);
    s->basis = malloc(sizeof(float) * (size_t)W * T);
    s->freq = malloc(sizeof(float) * (size_t)s->K);
    s->args = malloc(sizeof(float) * (size_t)T);
    if (!s->basis || !s->freq || !s->args) {
        nn_spectral_free(s);
        return pg_err_fail(err, "spectral: out of memory");
    }
    for (int k = 0; k <= s->K; k++)
        for (int t = 0; t < T; t++) {
            /* k·t mod T keeps the angle small, so the basis is accurate to float. */
            double a = 2.0 * M_PI * (double)(((long)k * t) % T) / T;
            s->basis[(size_t)k * T + t] = (float)cos(a);
            s->basis[(size_t)(s->K + 1 + k) * T + t] = (float)-sin(a);
        }
    /* The reference: rfftfreq(T)[1:] * T / window, all in float32. */
    float inv = (float)(1.0 / T);
    for (int k = 1; k <= s->K; k++) s->freq[k - 1] = ((float)k * inv) * (float)T / (float)window;
    /* np.linspace(-window/2, window/2, T, dtype=float32): float64, then cast. */
    double lo = -window / 2, hi = window / 2, step = (hi - lo) / (T - 1);
    for (int t = 0; t < T; t++) s->args[t] = (float)(t * step + lo);
    s->args[T - 1] = (float)hi;
    return 0;
}

void nn_spectral_free(nn_spectral *s)
{
    free(s->basis);
    free(s->freq);
    free(s->args);
    memset(s, 0, sizeof *s);
}

void nn_spectral_forward(nn_gemm *gm, float *amp, float *freq, float *offset, float *dft, const float *z,
                         const nn_spectral *s, int N)
{
    int T = s->T, K = s->K, W = 2 * (K + 1);
    nn_gemm_sgemm(gm, CblasNoTrans, CblasTrans, N, W, T, 1.0f, z, T, s->basis, T, 0.0f,
                dft, W);
    for (int n = 0; n < N; n++) {
        const float *re = dft + (size_t)n * W, *im = re + K + 1;
        double P = 0.0, FP = 0.0;
        for (int k = 1; k <= K; k++) {
            double p = (double)re[k] * re[k] + (double)im[k] * im[k];
            P += p;
            FP += s->freq[k - 1] * p;
        }
        freq[n] = P > 0.0 ? (float)(FP / P) : 0.0f;
        amp[n] = (float)(2.0 * sqrt(P) / T);
        offset[n] = re[0] / (float)T;
    }
}

void nn_spectral_backward(nn_gemm *gm, float *dz, float *ddft, const float *damp, const float *dfreq,
                          const float *doffset, const float *dft, const float *freq,
                          const nn_spectral *s, int N)
{
    int T = s->T, K = s->K, W = 2 * (K + 1);
    for (int n = 0; n < N; n++) {
        const float *re = dft + (size_t)n * W, *im = re + K + 1;
        float *dre = ddft + (size_t)n * W, *dim = dre + K + 1;
        double P = 0.0;
        for (int k = 1; k <= K; k++) P += (double)re[k] * re[k] + (double)im[k] * im[k];
        /* dF/dp_k = (f_k - F)/P,  dA/dp_k = 1/(T √P) */
        double gf = 0.0, ga = 0.0;
        if (P > 0.0) {
            if (dfreq) gf = dfreq[n] / P;
            if (damp) ga = damp[n] / (T * sqrt(P));
        }
        dre[0] = doffset ? doffset[n] / (float)T : 0.0f;
        dim[0] = 0.0f;
        for (int k = 1; k <= K; k++) {
            float dp = (float)(gf * ((double)s->freq[k - 1] - freq[n]) + ga);
            dre[k] = 2.0f * re[k] * dp;
            dim[k] = 2.0f * im[k] * dp;
        }
    }
    nn_gemm_sgemm(gm, CblasNoTrans, CblasNoTrans, N, T, W, 1.0f, ddft, W, s->basis, T,
                1.0f, dz, T);
}

/* Which linear row n uses, and which of v's two outputs are atan2's y and x. */
static int phase_linear(int n, int C, int mode) { return mode == PG_PHASE_PER_CHANNEL ? n % C : 0; }

void nn_spectral_phase_forward(float *phase, float *v, const float *z, const float *w, const float *b,
                      int N, int C, const nn_spectral *s, int mode)
{
    int T = s->T;
    int iy = mode == PG_PHASE_PER_CHANNEL ? 1 : 0, ix = 1 - iy;
    for (int n = 0; n < N; n++) {
        int l = phase_linear(n, C, mode);
        const float *zr = z + (size_t)n * T;
        for (int j = 0; j < 2; j++) {
            const float *wr = w + ((size_t)l * 2 + j) * T;
            float acc = 0.0f;
            for (int t = 0; t < T; t++) acc += wr[t] * zr[t];
            v[(size_t)n * 2 + j] = acc + b[l * 2 + j];
        }
        phase[n] = atan2f(v[(size_t)n * 2 + iy], v[(size_t)n * 2 + ix]) / s->tpi;
    }
}

void nn_spectral_phase_backward(float *dz, float *dw, float *db, const float *dphase, const float *v,
                       const float *z, const float *w, int N, int C, const nn_spectral *s,
                       int mode)
{
    int T = s->T;
    int iy = mode == PG_PHASE_PER_CHANNEL ? 1 : 0, ix = 1 - iy;
    for (int n = 0; n < N; n++) {
        int l = phase_linear(n, C, mode);
        float y = v[(size_t)n * 2 + iy], x = v[(size_t)n * 2 + ix];
        float r2 = x * x + y * y;
        if (!(r2 > 0.0f)) continue;
        /* d atan2(y, x) = (x dy - y dx) / (x² + y²) */
        float g = dphase[n] / (s->tpi * r2);
        float dv[2];
        dv[iy] = g * x;
        dv[ix] = -g * y;
        const float *zr = z + (size_t)n * T;
        for (int j = 0; j < 2; j++) {
            const float *wr = w + ((size_t)l * 2 + j) * T;
            if (dz) {
                float *dzr = dz + (size_t)n * T;
                for (int t = 0; t < T; t++) dzr[t] += dv[j] * wr[t];
            }
            if (dw) {
                float *dwr = dw + ((size_t)l * 2 + j) * T;
                for (int t = 0; t < T; t++) dwr[t] += dv[j] * zr[t];
            }
            if (db) db[l * 2 + j] += dv[j];
        }
    }
}

void nn_spectral_sinusoid_forward(float *signal, const float *amp, const float *freq, const float *phase,
                         const float *offset, const nn_spectral *s, int N)
{
    int T = s->T;
    for (int n = 0; n < N; n++) {
        float *y = signal + (size_t)n * T;
        for (int t = 0; t < T; t++)
            y[t] = amp[n] * sinf(s->tpi * (freq[n] * s->args[t] + phase[n])) + offset[n];
    }
}

void nn_spectral_sinusoid_backward(float *damp, float *dfreq, float *dphase, float *doffset,
                          const float *dsignal, const float *amp, const float *freq,
                          const float *phase, const nn_spectral *s, int N)
{
    int T = s->T;
    for (int n = 0; n < N; n++) {
        const float *dy = dsignal + (size_t)n * T;
        double da = 0.0, df = 0.0, ds = 0.0, db = 0.0;
        for (int t = 0; t < T; t++) {
            float th = s->tpi * (freq[n] * s->args[t] + phase[n]);
            float c = amp[n] * cosf(th) * s->tpi * dy[t];
            da += (double)dy[t] * sinf(th);
            df += (double)c * s->args[t];
            ds += c;
            db += dy[t];
        }
        if (damp) damp[n] += (float)da;
        if (dfreq) dfreq[n] += (float)df;
        if (dphase) dphase[n] += (float)ds;
        if (doffset) doffset[n] += (float)db;
    }
}
