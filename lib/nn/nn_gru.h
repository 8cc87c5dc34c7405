/* nn_gru: a multi-layer, optionally bidirectional GRU with PyTorch's
 * equations and weight layout (torch.nn.GRU, batch_first), the motion
 * generator's control encoder (SPEC §7: 2 layers, bidirectional).
 *
 *   r  = σ(W_ir x + b_ir + W_hr h + b_hr)
 *   z  = σ(W_iz x + b_iz + W_hz h + b_hz)
 *   n  = tanh(W_in x + b_in + r ⊙ (W_hn h + b_hn))
 *   h' = (1 − z) ⊙ n + z ⊙ h,           h = 0 before the first step
 *
 * Parameters are one block in PyTorch's flat-weight order: for each layer k,
 * for each direction (forward, then reverse): weight_ih_l{k} [3H][I_k],
 * weight_hh_l{k} [3H][H], bias_ih_l{k} [3H], bias_hh_l{k} [3H], gate rows in
 * the order r, z, n; I_0 = the input width, I_k = D·H after (layer k's input
 * is the concatenation of layer k−1's forward and reverse outputs).
 *
 * Input is batch-first [B][T][I]; the output is [B][T][D·H] (each step's
 * forward then reverse hidden state) or, when the shape names one output
 * step t_out, just [B][D·H] at that step: the last layer's forward direction
 * then runs steps 0..t_out and its reverse direction T−1 down to t_out,
 * skipping the steps nothing reads (the motion generator reads only the
 * window's centre).
 *
 * Inside, tensors are time-major ([T][B][·]) so that every step's states are
 * one strided matrix: the input projections of all steps are one sgemm per
 * layer and direction, the recurrence one sgemm per step. The forward keeps
 * in `cache` what the backward needs (the input, every layer's outputs, the
 * gates r, z, n and W_hn h + b_hn of every step); the backward runs through
 * time and accumulates (+=) into dinp and dparams. */
#ifndef NN_GRU_H
#define NN_GRU_H

#include "nn/nn_gemm.h"

#include <stddef.h>
#include "nn/nn_rng.h"

#define PG_GRU_MAX_LAYERS 16

typedef struct nn_gru_shape {
    int in;     /* I: input features per step */
    int hid;    /* H: hidden features per direction */
    int layers; /* L: 1..PG_GRU_MAX_LAYERS */
    int dirs;   /* D: directions, 1 or 2 (bidirectional) */
    int steps;  /* T: time steps, >= 1 */
    int t_out;  /* -1: output every step; else 0..T−1: output only that step */
} nn_gru_shape;

enum { PG_GRU_W_IH = 0, PG_GRU_W_HH = 1, PG_GRU_B_IH = 2, PG_GRU_B_HH = 3 };

/* Floats of the parameter block. */
size_t nn_gru_param_floats(const nn_gru_shape *s);
/* Offset in the block and size of tensor `which` (PG_GRU_W_IH...) of layer
 * `layer`, direction `dir` (0 forward, 1 reverse). */
size_t nn_gru_param_offset(const nn_gru_shape *s, int layer, int dir, int which, size_t *size);
/* PyTorch's name of that tensor ("weight_ih_l0_reverse"); buf of >= 32. */
void nn_gru_param_name(char *buf, size_t cap, int layer, int dir, int which);
/* PyTorch's initialisation: every tensor uniform in ±1/√H. */
void nn_gru_init(float *params, const nn_gru_shape *s, nn_rng *rng);

/* Floats of cache the forward fills for batches up to B, and of scratch the
 * backward needs. */
size_t nn_gru_cache_floats(const nn_gru_shape *s, int B);
size_t nn_gru_scratch_floats(const nn_gru_shape *s, int B);

/* out ([B][T][D·H], or [B][D·H] with t_out) from inp[B][T][I]. */
void nn_gru_forward(nn_gemm *gm, float *out, float *cache, const float *inp, const float *params,
                    const nn_gru_shape *s, int B);

/* dinp[B][T][I] (may be NULL: no input gradient) and dparams (the block's
 * layout) += the gradients of Σ dout·out for the last forward's cache.
 * dout has out's shape. */
void nn_gru_backward(nn_gemm *gm, float *dinp, float *dparams, float *scratch, const float *dout,
                     const float *cache, const float *params, const nn_gru_shape *s, int B);

#endif
