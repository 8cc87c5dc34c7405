/* nn_vqvae: the VQ-VAE of the interlocutor codes (SPEC §7), forward,
 * backward, the EMA codebook and the nearest-code search, float32 on sgemm.
 *
 *   x [B][C][T] ─ 4 × (Conv1d k3 p1 → ReLU) C→H→H→H→H ─ flatten [B][H·T]
 *     ─ Linear → z [B][D] ─ nearest codebook row (L2) → z_q
 *     ─ z_st = z + (z_q − z) (straight through: d/dz_st passes to z)
 *     ─ Linear D → H·T ─ view [B][H][T] ─ 3 × (ConvTranspose1d k3 p1 → ReLU)
 *     ─ ConvTranspose1d H→C = out [B][C][T]
 *   loss = mean((out − x)²) + mean((sg(z_q) − z)²) + β·mean((z_q − sg(z))²)
 *
 * The decoder is the reference's (FineMotion src/vqvae/model.py): its fc has
 * no activation, its convs run conv4 (H→H), conv3, conv2 with a ReLU after
 * each, then conv1 (H→C) without one. β (0.25) weighs the codebook term, not
 * the commitment term, as in the reference. The codebook is an ordinary
 * parameter too (the reference hands every parameter to Adam, so the β term
 * moves it between EMA updates); `codebook_adam = 0` leaves it to the EMA.
 *
 * EMA (after every training forward, from that forward's z and codes):
 *   size ← decay·size + (1 − decay)·count;  n = Σ size
 *   size ← (size + ε) / (n + N·ε) · n        (additive smoothing)
 *   sum  ← decay·sum + (1 − decay)·Σ_{b: code b = k} z_b
 *   codebook ← sum / size
 * with size = 0 and sum = the initial codebook at the start. Codes not used
 * in an epoch are re-initialised (pg_vqvae_reset_unused).
 *
 * Parameter names are the reference's state-dict names. Parameters, their
 * gradients, activations and activation gradients are four slabs; the EMA
 * statistics live beside them (they are model state, not parameters). The
 * reference computes in float64; this is float32 throughout, with the EMA
 * arithmetic of one update done in double and rounded. */
#ifndef NN_VQVAE_H
#define NN_VQVAE_H

#include <stddef.h>
#include "nn/nn_gemm.h"
#include <stdint.h>
#include "nn/nn_rng.h"
#include "util/pg_err.h"

typedef struct pg_vqvae_config {
    int in_channels;    /* C: 54 (18 joints x 3 rotation-vector components) */
    int frames;         /* T: 18, the longest block (shorter blocks are padded) */
    int hidden;         /* H: 512 conv channels */
    int kernel;         /* K: 3, odd (padding (K-1)/2 keeps T frames) */
    int codes;          /* N: 2048 codebook entries */
    int dim;            /* D: 256, the code dimension */
    double beta;        /* 0.25, weight of mean((z_q - sg(z))^2) */
    double decay;       /* 0.99, EMA decay */
    double epsilon;     /* 1e-9, additive smoothing of the cluster sizes */
    int reset_stats;    /* 1 (default): a re-initialised code also gets fresh EMA
                         * statistics (a documented deviation); 0: the reference
                         * (weights only: the next EMA update overwrites them) */
    double reset_count; /* cluster size a re-initialised code starts with (1.0;
                         * its EMA sum is the new vector times this) */
    int codebook_adam;  /* 1 (reference): Adam also steps the codebook */
} pg_vqvae_config;

void pg_vqvae_config_default(pg_vqvae_config *c);

#define PG_VQVAE_NPARAMS 21
typedef struct pg_vqvae_params {
    float *enc_w[4], *enc_b[4]; /* Conv1d [H][IC][K], [H]; IC = C then H */
    float *enc_fc_w;            /* [D][H·T] */
    float *enc_fc_b;            /* [D] */
    float *dec_fc_w;            /* [H·T][D] */
    float *dec_fc_b;            /* [H·T] */
    float *dec_w[4], *dec_b[4]; /* ConvTranspose1d [IC][OC][K]; in order of use:
                                 * conv4, conv3, conv2 (H→H), conv1 (H→C) */
    float *codebook;            /* [N][D], last in the slab */
} pg_vqvae_params;

/* Names of the parameter tensors in slab order (the reference's). */
extern const char *const pg_vqvae_param_names[PG_VQVAE_NPARAMS];

#define PG_VQVAE_NACTS 13
typedef struct pg_vqvae_acts {
    float *inp;      /* [B][C][T] copy of the input (and target) */
    float *enc[4];   /* [B][H][T] after each ReLU */
    float *z;        /* [B][D] encoder output */
    float *zq;       /* [B][D] nearest codebook rows */
    float *zst;      /* [B][D] z + (z_q - z), the decoder input */
    float *dfc;      /* [B][H·T] decoder fc output */
    float *dec[3];   /* [B][H][T] after each decoder ReLU */
    float *out;      /* [B][C][T] */
} pg_vqvae_acts;

typedef struct pg_vqvae {
    pg_vqvae_config cfg;
    int batch_max;        /* samples per forward at most */
    int batch;            /* samples in the last forward (0: none yet) */
    float loss;           /* recon + qloss of the last forward */
    float recon;          /* mean((out - x)^2) */
    float qloss;          /* (1 + beta)·mean((z_q - z)^2) */
    size_t n_params;      /* floats in params_mem (= in grads_mem) */
    float *params_mem, *grads_mem;
    pg_vqvae_params params, grads;
    size_t n_acts;        /* floats in acts_mem (= in dacts_mem) */
    float *acts_mem, *dacts_mem;
    pg_vqvae_acts acts, dacts;
    int *idx;             /* [batch_max] code of each sample of the last forward */
    float *ema_size;      /* [N] EMA cluster sizes */
    float *ema_w;         /* [N][D] EMA sums */
    int64_t *counts;      /* [N] samples per code since pg_vqvae_zero_usage */
    unsigned char *disabled; /* [N] 1: never chosen (extraction: unused codes) */
    float *work_mem;      /* one allocation: the EMA statistics and the scratch below */
    float *dist;          /* [batch_max][N] scratch: |e|^2 - 2 z·e */
    float *enorm;         /* [N] scratch: |e|^2 */
    float *conv_scratch;  /* im2col scratch */
    float *dpre;          /* [batch_max][max(H, C)·T] scratch: gradient before a ReLU */
    double *ema_acc;      /* [N][D + 1] scratch: one batch's sums and counts per code */
    nn_gemm *gemm;         /* products' thread pool, not owned (NULL: one thread); set after init */
} pg_vqvae;

/* Checks the config and allocates everything for batches up to batch_max.
 * Parameters and EMA statistics start zero: call pg_vqvae_init_params (or
 * load them). */
int pg_vqvae_init(pg_vqvae *m, const pg_vqvae_config *cfg, int batch_max, pg_err *err);
void pg_vqvae_free(pg_vqvae *m);

/* PyTorch's default initialisation (weights and biases uniform in
 * ±1/√fan_in; fan_in = IC·K for Conv1d, OC·K for ConvTranspose1d, in for
 * Linear), the codebook uniform in ±1/N, then pg_vqvae_ema_from_codebook. */
void pg_vqvae_init_params(pg_vqvae *m, nn_rng *rng);
/* EMA statistics from the current codebook: sums = codebook, sizes 0. */
void pg_vqvae_ema_from_codebook(pg_vqvae *m);

/* Runs x[B][C][T] (1 <= B <= batch_max; copied) and returns the loss. With
 * train = 1 it counts the codes chosen and then applies the EMA update (the
 * loss and the saved activations are those before the update). */
float pg_vqvae_forward(pg_vqvae *m, const float *x, int B, int train);
void pg_vqvae_zero_grad(pg_vqvae *m);
/* Accumulates d loss / d params of the last forward into m->grads: the
 * decoder's gradient at z_st goes straight to z. */
void pg_vqvae_backward(pg_vqvae *m);

/* Encoder and nearest code only: idx[B] (may be NULL: then m->idx) and,
 * when zq is not NULL, the code vectors zq[B][D]. Disabled codes are never
 * chosen; ties go to the lowest index. Counts nothing, updates nothing. */
void pg_vqvae_encode(pg_vqvae *m, const float *x, int B, int *idx, float *zq);
/* The nearest enabled codebook row of each z[B][D] (B <= batch_max). */
void pg_vqvae_nearest(pg_vqvae *m, const float *z, int B, int *idx);

/* One EMA step from z[B][D] and their codes idx[B]: statistics and codebook. */
void pg_vqvae_ema_update(pg_vqvae *m, const float *z, const int *idx, int B);

/* Codes used since the last pg_vqvae_zero_usage. */
int pg_vqvae_used(const pg_vqvae *m);
void pg_vqvae_zero_usage(pg_vqvae *m);
/* Every code with a zero count takes its row of fresh[N][D] (uniform in
 * ±1/N, drawn by the caller) as its vector, and, with reset_stats, EMA sum
 * fresh·reset_count and size reset_count. Returns the number of codes reset. */
int pg_vqvae_reset_unused(pg_vqvae *m, const float *fresh);
/* fresh[N][D] uniform in ±1/N from rng, for pg_vqvae_reset_unused. */
void pg_vqvae_draw_fresh(const pg_vqvae *m, nn_rng *rng, float *fresh);

/* Floats in parameter tensor i (0 <= i < PG_VQVAE_NPARAMS). */
size_t pg_vqvae_param_size(const pg_vqvae *m, int i);
/* Pointer to parameter tensor i in the slab (grads: in the gradient slab). */
float *pg_vqvae_param(pg_vqvae *m, int i, int grads);
/* Leading floats of the parameter slab the optimiser steps: all of them,
 * or all but the codebook when codebook_adam is 0. */
size_t pg_vqvae_optim_params(const pg_vqvae *m);

#endif
