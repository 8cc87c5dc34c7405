/* nn_spectral: the periodic autoencoder's phase layer (DeepPhase, SPEC §7).
 *
 * Every latent curve z (one channel of one sample, T frames covering
 * `window` seconds) is reduced to four numbers and rebuilt as a sinusoid:
 *   X_k = Σ_t z_t e^{-2πikt/T}              rFFT as a product with a DFT basis
 *   p_k = |X_k|², k = 1..K, K = T/2          power without the DC bin
 *   F = Σ f_k p_k / Σ p_k,  f_k = k/window   frequency (Hz)
 *   A = 2 √(Σ p_k) / T                       amplitude
 *   B = Re(X_0) / T                          offset
 *   S = atan2(v_a, v_b) / 2π, v = W z + b    phase from a Linear(T → 2)
 *   y_t = A sin(2π(F·τ_t + S)) + B,  τ = linspace(-window/2, window/2, T)
 * As in the reference all four are differentiable functions of z; the
 * backward functions carry gradients through every one of them.
 *
 * Phase modes. PG_PHASE_SHARED is the reference code's (FineMotion's PAE):
 * it builds one linear per channel but evaluates `fc[1]` for every channel
 * and takes atan2(v[0], v[1]); only that one linear (L = 1) is stored here.
 * PG_PHASE_PER_CHANNEL is the original DeepPhase: linear c for channel c
 * (L = C) and atan2(v[1], v[0]).
 *
 * Rows are n = b·C + c (channel c of sample b), each of T floats. Where the
 * reference would produce NaN (all power zero: 0/0; a zero phase vector: a
 * 0/0 gradient) the value and its gradient are 0 instead. */
#ifndef NN_SPECTRAL_H
#define NN_SPECTRAL_H

#include "nn/nn_gemm.h"

#include "util/pg_err.h"

enum { PG_PHASE_SHARED = 0, PG_PHASE_PER_CHANNEL = 1 };

typedef struct nn_spectral {
    int T;        /* frames per window, >= 2 */
    int K;        /* power bins 1..K, K = T/2 */
    float tpi;    /* 2π rounded to float, as the reference's constant */
    float *basis; /* [2(K+1)][T]: rows k = cos(2πkt/T), rows K+1+k = -sin(2πkt/T) */
    float *freq;  /* [K]: f_k for bins 1..K, computed as the reference does in float */
    float *args;  /* [T]: τ_t */
} nn_spectral;

int nn_spectral_init(nn_spectral *s, int T, double window, pg_err *err);
void nn_spectral_free(nn_spectral *s);

/* Floats per row of the cached DFT: 2(K+1) (real parts, then imaginary). */
static inline int pg_spectral_dft_width(const nn_spectral *s) { return 2 * (s->K + 1); }

/* amp, freq, offset [N]; dft[N][2(K+1)] cached for the backward. */
void nn_spectral_forward(nn_gemm *gm, float *amp, float *freq, float *offset, float *dft, const float *z,
                         const nn_spectral *s, int N);
/* dz[N][T] += ...; ddft: scratch of N·2(K+1) floats. d* inputs may be NULL
 * (no gradient from that output). */
void nn_spectral_backward(nn_gemm *gm, float *dz, float *ddft, const float *damp, const float *dfreq,
                          const float *doffset, const float *dft, const float *freq,
                          const nn_spectral *s, int N);

/* phase[N] and v[N][2] (cached) from z[N][T]; w[L][2][T], b[L][2]. */
void nn_spectral_phase_forward(float *phase, float *v, const float *z, const float *w, const float *b,
                      int N, int C, const nn_spectral *s, int mode);
void nn_spectral_phase_backward(float *dz, float *dw, float *db, const float *dphase, const float *v,
                       const float *z, const float *w, int N, int C, const nn_spectral *s,
                       int mode);

/* signal[N][T] = amp · sin(2π(freq·τ + phase)) + offset. */
void nn_spectral_sinusoid_forward(float *signal, const float *amp, const float *freq, const float *phase,
                         const float *offset, const nn_spectral *s, int N);
/* damp, dfreq, dphase, doffset [N] += ... */
void nn_spectral_sinusoid_backward(float *damp, float *dfreq, float *dphase, float *doffset,
                          const float *dsignal, const float *amp, const float *freq,
                          const float *phase, const nn_spectral *s, int N);

#endif
