/* nn_moe: the motion generator (SPEC §7, "mixture of experts"), forward,
 * backward and MSE loss, float32 on sgemm.
 *
 *   control [B][W][Cc] ─ 3 × (Linear(→E) ─ BatchNorm over [B][W][E] with the
 *       W window positions as channels ─ ReLU ─ Dropout 0.1)
 *     ─ GRU (2 layers, bidirectional, hidden E) read at the centre step
 *     ─ BatchNorm1d(2E) ─ ReLU ─ Dropout 0.1 ─ Linear(2E → XC) = X^C
 *   phase [B][GI] ─ Dropout 0.3 ─ Linear(GI→GH) ─ ELU ─ Dropout ─ Linear(GH→GH)
 *     ─ ELU ─ Dropout ─ Linear(GH→K) ─ softmax = α [B][K]
 *   [X^S | X^C] ─ Dropout 0.3 ─ E1(→HID) ─ ELU ─ Dropout ─ E2(→HID) ─ ELU
 *     ─ Dropout ─ E3(→OUT) = prediction;   loss = mean((prediction − target)²)
 *
 * with E(x, α) = Σ_i α_i (x·W_i + b_i) (nn_expert.h). Layer and tensor names
 * are the reference's modules (FineMotion src/mann/model.py: AudioEncoder,
 * GatingNetwork, MotionPredictionNetwork) so a state dict maps tensor by
 * tensor; the GRU's tensors are one block in torch.nn.GRU's flat order
 * (nn_gru.h).
 *
 * Parameters and their gradients are two slabs, the batch-norm running
 * statistics a third, activations a fourth and the activation gradients a
 * fifth; the structs below are pointers into them. To save memory the
 * encoder's BatchNorm → ReLU → Dropout run in place on one tensor, whose
 * value is > 0 exactly where ReLU passed and dropout kept, which is all the
 * two backward passes need.
 *
 * Training feeds a batch of independent frames to pg_moe_forward and
 * pg_moe_backward. Generation (inference mode) first encodes the control
 * windows of every frame of a clip, batched (pg_moe_encode_clip: the control
 * encoder does not depend on the autoregressive state), then runs the gating
 * and motion networks one step at a time (pg_moe_predict). */
#ifndef NN_MOE_H
#define NN_MOE_H

#include <stddef.h>
#include "nn/nn_gemm.h"
#include "nn/nn_gru.h"
#include "nn/nn_rng.h"
#include "util/pg_err.h"

#define PG_MOE_ENC_LAYERS 3

typedef struct pg_moe_config {
    int state;         /* S = |X^S|: state features (228: 6D rotations 150 + velocities 78) */
    int control;       /* Cc: control features per frame (332: MFCC 26 + GloVe 50 + VQ 256) */
    int window;        /* W: control window frames, odd (61); the GRU is read at W/2 */
    int enc_width;     /* E: encoder width = GRU hidden size (the reference: S) */
    int gru_layers;    /* GRU layers (2) */
    int xc;            /* XC = |X^C|: encoded control (the reference: S) */
    int gating_in;     /* GI: phase inputs (13 offsets × 16 = 208) */
    int gating_hidden; /* GH: 64 */
    int experts;       /* K: 8 */
    int hidden;        /* HID: expert layer width (1024) */
    int output;        /* OUT: S + 7 × (16 phases + 16 velocities) = 452 */
    float enc_dropout; /* control encoder dropout (0.1) */
    float dropout;     /* gating and motion network dropout (0.3) */
} pg_moe_config;

/* The SPEC's defaults for a state of `state` features (228). */
void pg_moe_config_default(pg_moe_config *c, int state);

#define PG_MOE_NPARAMS 29
typedef struct pg_moe_params {
    float *enc_w[PG_MOE_ENC_LAYERS];    /* [E][Cc] then [E][E]: encoder.highway.l.linear */
    float *enc_b[PG_MOE_ENC_LAYERS];    /* [E] */
    float *enc_bn_w[PG_MOE_ENC_LAYERS]; /* [W]: encoder.highway.l.batch_norm */
    float *enc_bn_b[PG_MOE_ENC_LAYERS]; /* [W] */
    float *gru;                         /* encoder.rnn, nn_gru.h's block */
    float *bn_w;                        /* [2E]: encoder.batch_norm */
    float *bn_b;                        /* [2E] */
    float *out_w;                       /* [XC][2E]: encoder.out */
    float *out_b;                       /* [XC] */
    float *gate_w[3];                   /* [GH][GI], [GH][GH], [K][GH]: gating.model.{1,4,7} */
    float *gate_b[3];                   /* [GH], [GH], [K] */
    float *exp_w[3];                    /* [K][S+XC][HID], [K][HID][HID], [K][HID][OUT]: motion.E{1,2,3}.W */
    float *exp_b[3];                    /* [K][HID], [K][HID], [K][OUT]: motion.E{1,2,3}.b */
} pg_moe_params;

/* Tensor names in slab order ("encoder.rnn" for the whole GRU block). */
extern const char *const pg_moe_param_names[PG_MOE_NPARAMS];

#define PG_MOE_NSTATS 8
typedef struct pg_moe_stats {
    float *enc_mean[PG_MOE_ENC_LAYERS]; /* [W] running mean */
    float *enc_var[PG_MOE_ENC_LAYERS];  /* [W] running variance */
    float *mean;                        /* [2E] */
    float *var;                         /* [2E] */
} pg_moe_stats;
extern const char *const pg_moe_stat_names[PG_MOE_NSTATS];

/* Activations for a batch of B, R = B·W window rows. */
typedef struct pg_moe_acts {
    float *control;                        /* [R][Cc] copy of the input */
    float *lin[PG_MOE_ENC_LAYERS];         /* [R][E] linear outputs */
    float *bn_mean[PG_MOE_ENC_LAYERS];     /* [W] */
    float *bn_rstd[PG_MOE_ENC_LAYERS];     /* [W] */
    float *enc[PG_MOE_ENC_LAYERS];         /* [R][E] BatchNorm → ReLU → Dropout, in place */
    float *enc_mask[PG_MOE_ENC_LAYERS];    /* [R][E] */
    float *frame_lin;                      /* [B+W−1][E] inference: first Linear per frame */
    float *bn_scale, *bn_shift;            /* [W] inference: BatchNorm as an affine map */
    float *gru_cache;                      /* nn_gru_cache_floats */
    float *gru_out;                        /* [B][2E] the centre step */
    float *mid_mean, *mid_rstd;            /* [2E] */
    float *mid;                            /* [B][2E] BatchNorm → ReLU → Dropout, in place */
    float *mid_mask;                       /* [B][2E] */
    float *xc;                             /* [B][XC] X^C */
    float *xin;                            /* [B][S+XC] [X^S | X^C] */
    float *phase;                          /* [B][GI] copy of the input */
    float *g_in[3];                        /* [B][GI], [B][GH], [B][GH] dropped-out inputs */
    float *g_mask[3];
    float *g_lin[3];                       /* [B][GH], [B][GH], [B][K] linear outputs */
    float *g_elu[2];                       /* [B][GH] */
    float *alpha;                          /* [B][K] expert weights */
    float *e_in[3];                        /* [B][S+XC], [B][HID], [B][HID] dropped-out inputs */
    float *e_mask[3];
    float *e_xa[3];                        /* [B][K·in] expert caches */
    float *e_out[3];                       /* [B][HID], [B][HID], [B][OUT]; e_out[2] = prediction */
    float *e_elu[2];                       /* [B][HID] */
    float *target;                         /* [B][OUT] */
} pg_moe_acts;

/* Activation gradients (only what the backward needs; R = B·W). */
typedef struct pg_moe_dacts {
    float *pred;       /* [B][OUT] */
    float *e_in[3];    /* [B][S+XC], [B][HID], [B][HID] */
    float *e_out[2];   /* [B][HID] (before ELU) */
    float *e_elu[2];   /* [B][HID] */
    float *xa;         /* [B][K·max(S+XC, HID)] scratch of the expert backward */
    float *alpha;      /* [B][K] */
    float *g_lin[3];   /* [B][GH], [B][GH], [B][K] */
    float *g_in[3];    /* [0] unused (NULL), [B][GH], [B][GH] */
    float *g_elu[2];   /* [B][GH] */
    float *xin;        /* [B][S+XC] */
    float *xc;         /* [B][XC] */
    float *mid;        /* [B][2E] */
    float *gru_out;    /* [B][2E] */
    float *enc;        /* [R][E] gradient of an encoder layer's output */
    float *lin;        /* [R][E] gradient of its linear output */
    float *gru_scratch;
} pg_moe_dacts;

typedef struct pg_moe {
    pg_moe_config cfg;
    nn_gru_shape gru;       /* the encoder's GRU (t_out = W/2) */
    int batch_max;          /* samples per forward at most */
    int batch;              /* samples in the last forward (0: none yet) */
    int training;           /* mode of the last forward */
    int has_target;         /* the last forward had a target (backward allowed) */
    float loss;             /* MSE of the last forward */
    size_t n_params;        /* floats in params_mem (= in grads_mem) */
    float *params_mem, *grads_mem;
    pg_moe_params params, grads;
    size_t n_stats;
    float *stats_mem;
    pg_moe_stats stats;
    size_t n_acts, n_dacts;
    float *acts_mem, *dacts_mem;
    pg_moe_acts acts;
    pg_moe_dacts dacts;
    nn_gemm *gemm;         /* products' thread pool, not owned (NULL: one thread); set after init */
} pg_moe;

/* Checks the config and allocates everything for batches up to batch_max.
 * Parameters start zero and statistics at mean 0, variance 1: call
 * pg_moe_init_params (or load them). */
int pg_moe_init(pg_moe *m, const pg_moe_config *cfg, int batch_max, pg_err *err);
void pg_moe_free(pg_moe *m);

/* PyTorch's / the reference's initialisation: linear weights and biases
 * uniform in ±1/√fan_in, batch norms 1 and 0, GRU ±1/√E, experts per
 * nn_expert.h; running statistics reset to 0 and 1. */
void pg_moe_init_params(pg_moe *m, nn_rng *rng);

/* One batch: state[B][S], control[B][W][Cc], phase[B][GI] (1 <= B <=
 * batch_max; copied), target[B][OUT] or NULL. training = 1: dropout masks
 * from rng and batch statistics (the running statistics move); 0: inference
 * mode (rng unused, may be NULL). Returns the MSE loss (0 without target). */
float pg_moe_forward(pg_moe *m, const float *state, const float *control, const float *phase,
                     const float *target, int B, int training, nn_rng *rng);
void pg_moe_zero_grad(pg_moe *m);
/* Accumulates d loss / d params of the last forward (which had a target)
 * into m->grads. */
void pg_moe_backward(pg_moe *m);
/* The last forward's prediction, [B][OUT]. */
static inline const float *pg_moe_prediction(const pg_moe *m) { return m->acts.e_out[2]; }

/* Control window of frame i of a clip's control features feat[T][Cc]:
 * window[W][Cc] = rows i − W/2 … i + W/2, zero past either edge. */
void pg_moe_control_window(float *window, const float *feat, int T, int Cc, int W, int i);

/* Inference: X^C of every frame of a clip, xc[T][XC] from feat[T][Cc],
 * windows built and encoded batch_max at a time. */
void pg_moe_encode_clip(pg_moe *m, float *xc, const float *feat, int T);
/* Inference: X^C of B ready-made windows control[B][W][Cc] (B <= batch_max). */
void pg_moe_encode(pg_moe *m, float *xc, const float *control, int B);
/* Inference: one step of the gating and motion networks for B samples
 * (B <= batch_max): out[B][OUT] from state[B][S], xc[B][XC], phase[B][GI]. */
void pg_moe_predict(pg_moe *m, float *out, const float *state, const float *xc,
                    const float *phase, int B);

/* Floats in parameter tensor i (0 <= i < PG_MOE_NPARAMS) / statistics
 * tensor i (< PG_MOE_NSTATS), and pointers into the slabs. */
size_t pg_moe_param_size(const pg_moe *m, int i);
float *pg_moe_param(pg_moe *m, int i, int grads);
size_t pg_moe_stat_size(const pg_moe *m, int i);
float *pg_moe_stat(pg_moe *m, int i);

#endif
