/* nn_pae: the periodic autoencoder (DeepPhase, SPEC §7), forward, backward
 * and MSE loss, float32 on sgemm.
 *
 *   x [B][C][T] ─ conv1 (C→H, kernel K) ─ norm1 (LN_v2) ─ ELU ─ conv2 (H→P)
 *     = latent [B][P][T] ─ per channel: F, A, B (rFFT) and S (Linear T→2, atan2)
 *     ─ signal = A sin(2π(F τ + S)) + B ─ deconv1 (P→H) ─ denorm1 ─ ELU
 *     ─ deconv2 (H→C) = out [B][C][T];   loss = mean((out − x)²)
 *
 * Layer and parameter names are the reference's (FineMotion src/pae/model.py)
 * so a state dict maps field by field; x is channel-major per sample (the
 * reference's input transposed to Conv1d's layout). Parameters, their
 * gradients, activations and activation gradients are four slabs; the
 * structs below are pointers into them. Convolutions run on the expanded
 * (banded-matrix) path when the kernel covers more than half the window, as
 * in the PAE (K = T), else on the im2col path.
 *
 * Sizes are set at init; phase extraction reads acts.amp/freq/offset/phase
 * after a forward (or copies them with pg_pae_phase_params). */
#ifndef NN_PAE_H
#define NN_PAE_H

#include <stddef.h>
#include "nn/nn_gemm.h"
#include "nn/nn_rng.h"
#include "nn/nn_spectral.h"
#include "util/pg_err.h"

typedef struct pg_pae_config {
    int in_channels;     /* C: input curves (78 = 26 joints x 3 velocity components) */
    int hidden_channels; /* H: intermediate channels (26; the reference uses C/3) */
    int phase_channels;  /* P: latent phase channels (8) */
    int frames;          /* T: frames per window (61) */
    int kernel;          /* K: conv kernel, odd (61: the reference uses T) */
    double window;       /* seconds the window spans (2.0) */
    int phase_mode;      /* PG_PHASE_SHARED (reference, default) or PG_PHASE_PER_CHANNEL */
} pg_pae_config;

void pg_pae_config_default(pg_pae_config *c);

#define PG_PAE_NPARAMS 14
typedef struct pg_pae_params {
    float *conv1_w;       /* [H][C][K] */
    float *conv1_b;       /* [H] */
    float *norm1_alpha;   /* [T] */
    float *norm1_beta;    /* [T] */
    float *conv2_w;       /* [P][H][K] */
    float *conv2_b;       /* [P] */
    float *fc_w;          /* [L][2][T], L = 1 (shared: the reference's fc[1]) or P */
    float *fc_b;          /* [L][2] */
    float *deconv1_w;     /* [H][P][K] */
    float *deconv1_b;     /* [H] */
    float *denorm1_alpha; /* [T] */
    float *denorm1_beta;  /* [T] */
    float *deconv2_w;     /* [C][H][K] */
    float *deconv2_b;     /* [C] */
} pg_pae_params;

/* Names of the parameter tensors in slab order (the reference's, with
 * "fc.w"/"fc.b" for the phase linears). */
extern const char *const pg_pae_param_names[PG_PAE_NPARAMS];

#define PG_PAE_NACTS 20
typedef struct pg_pae_acts {
    float *inp;          /* [B][C][T] copy of the input (and target) */
    float *conv1;        /* [B][H][T] */
    float *norm1_mean;   /* [B·H] */
    float *norm1_rstd;   /* [B·H] */
    float *norm1;        /* [B][H][T] */
    float *elu1;         /* [B][H][T] */
    float *latent;       /* [B][P][T] */
    float *dft;          /* [B·P][2(T/2+1)] */
    float *amp;          /* [B][P] A */
    float *freq;         /* [B][P] F, Hz */
    float *offset;       /* [B][P] B */
    float *phase;        /* [B][P] S, in periods (−½, ½] */
    float *phase_v;      /* [B·P][2] the phase linear's outputs */
    float *signal;       /* [B][P][T] */
    float *deconv1;      /* [B][H][T] */
    float *denorm1_mean; /* [B·H] */
    float *denorm1_rstd; /* [B·H] */
    float *denorm1;      /* [B][H][T] */
    float *elu2;         /* [B][H][T] */
    float *out;          /* [B][C][T] */
} pg_pae_acts;

typedef struct pg_pae {
    pg_pae_config cfg;
    int batch_max;         /* samples per forward at most */
    int batch;             /* samples in the last forward (0: none yet) */
    float loss;            /* MSE of the last forward */
    size_t n_params;       /* floats in params_mem (= in grads_mem) */
    float *params_mem, *grads_mem;
    pg_pae_params params, grads;
    size_t n_acts;         /* floats in acts_mem (= in dacts_mem) */
    float *acts_mem, *dacts_mem;
    pg_pae_acts acts, dacts;
    int expanded;          /* 1: convs on the expanded path */
    float *work_mem;       /* expanded weights and scratch */
    float *wt[4];          /* expanded conv1, conv2, deconv1, deconv2 */
    float *dwt;            /* expanded-gradient scratch */
    float *ddft;           /* [B·P][2(T/2+1)] scratch */
    float *conv_scratch;   /* im2col scratch */
    nn_spectral spec;
    nn_gemm *gemm;         /* products' thread pool, not owned (NULL: one thread); set after init */
} pg_pae;

/* Checks the config and allocates everything for batches up to batch_max.
 * Parameters start zero: call pg_pae_init_params (or load them). */
int pg_pae_init(pg_pae *m, const pg_pae_config *cfg, int batch_max, pg_err *err);
void pg_pae_free(pg_pae *m);

/* PyTorch's default initialisation: conv and linear weights and biases
 * uniform in ±1/√fan_in (fan_in = in_channels·K, or T), norms 1 and 0. */
void pg_pae_init_params(pg_pae *m, nn_rng *rng);

/* Runs x[B][C][T] (1 <= B <= batch_max; copied) and returns the MSE loss. */
float pg_pae_forward(pg_pae *m, const float *x, int B);
void pg_pae_zero_grad(pg_pae *m);
/* Accumulates d loss / d params of the last forward into m->grads. */
void pg_pae_backward(pg_pae *m);

/* Copies the last forward's phase parameters, each [B][P]; any may be NULL. */
void pg_pae_phase_params(const pg_pae *m, float *amp, float *freq, float *offset, float *phase);

/* Floats in parameter tensor i (0 <= i < PG_PAE_NPARAMS). */
size_t pg_pae_param_size(const pg_pae *m, int i);
/* Pointer to parameter tensor i in the slab (grads: in the gradient slab). */
float *pg_pae_param(pg_pae *m, int i, int grads);

#endif
