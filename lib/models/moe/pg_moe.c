/* nn_moe: see nn_moe.h. Slabs follow llm.c: a table of tensor sizes, one
 * allocation per slab, and a struct of pointers carved out of it. */
#include "models/moe/pg_moe.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "nn/nn_act.h"
#include "nn/nn_batchnorm.h"
#include "nn/nn_dropout.h"
#include "nn/nn_expert.h"
#include "nn/nn_linear.h"
#include "nn/nn_loss.h"

#define MOE_MAX_DIM 65536
#define MOE_MAX_BATCH (1 << 20)
#define MOE_MAX_BYTES ((size_t)1 << 35)
#define MOE_MAX_TENSORS 64

const char *const pg_moe_param_names[PG_MOE_NPARAMS] = {
    "encoder.highway.0.linear.weight", "encoder.highway.0.linear.bias",
    "encoder.highway.0.batch_norm.weight", "encoder.highway.0.batch_norm.bias",
    "encoder.highway.1.linear.weight", "encoder.highway.1.linear.bias",
    "encoder.highway.1.batch_norm.weight", "encoder.highway.1.batch_norm.bias",
    "encoder.highway.2.linear.weight", "encoder.highway.2.linear.bias",
    "encoder.highway.2.batch_norm.weight", "encoder.highway.2.batch_norm.bias",
    "encoder.rnn",
    "encoder.batch_norm.weight", "encoder.batch_norm.bias",
    "encoder.out.weight", "encoder.out.bias",
    "gating.model.1.weight", "gating.model.1.bias",
    "gating.model.4.weight", "gating.model.4.bias",
    "gating.model.7.weight", "gating.model.7.bias",
    "motion.E1.W", "motion.E1.b", "motion.E2.W", "motion.E2.b", "motion.E3.W", "motion.E3.b",
};

const char *const pg_moe_stat_names[PG_MOE_NSTATS] = {
    "encoder.highway.0.batch_norm.running_mean", "encoder.highway.0.batch_norm.running_var",
    "encoder.highway.1.batch_norm.running_mean", "encoder.highway.1.batch_norm.running_var",
    "encoder.highway.2.batch_norm.running_mean", "encoder.highway.2.batch_norm.running_var",
    "encoder.batch_norm.running_mean",           "encoder.batch_norm.running_var",
};

void pg_moe_config_default(pg_moe_config *c, int state)
{
    c->state = state;
    c->control = 26 + 50 + 256;
    c->window = 61;
    c->enc_width = state;
    c->gru_layers = 2;
    c->xc = state;
    c->gating_in = 13 * 16;
    c->gating_hidden = 64;
    c->experts = 8;
    c->hidden = 1024;
    c->output = state + 7 * (16 + 16);
    c->enc_dropout = 0.1f;
    c->dropout = 0.3f;
}

/* ------------------------------------------------------------ slab tables */

typedef struct slab_table {
    float **ptr[MOE_MAX_TENSORS];
    size_t n[MOE_MAX_TENSORS];
    int count;
} slab_table;

static void add(slab_table *t, float **p, size_t n)
{
    t->ptr[t->count] = p;
    t->n[t->count++] = n;
}

static size_t table_floats(const slab_table *t)
{
    size_t s = 0;
    for (int i = 0; i < t->count; i++) s += t->n[i];
    return s;
}

static void carve(const slab_table *t, float *mem)
{
    for (int i = 0; i < t->count; i++) {
        *t->ptr[i] = mem;
        mem += t->n[i];
    }
}

static void param_table(const pg_moe_config *c, const nn_gru_shape *g, pg_moe_params *p,
                        slab_table *t)
{
    size_t E = (size_t)c->enc_width, W = (size_t)c->window, E2 = 2 * E;
    size_t GI = (size_t)c->gating_in, GH = (size_t)c->gating_hidden, K = (size_t)c->experts;
    size_t SX = (size_t)(c->state + c->xc), HID = (size_t)c->hidden, OUT = (size_t)c->output;
    t->count = 0;
    for (int l = 0; l < PG_MOE_ENC_LAYERS; l++) {
        add(t, &p->enc_w[l], E * (l == 0 ? (size_t)c->control : E));
        add(t, &p->enc_b[l], E);
        add(t, &p->enc_bn_w[l], W);
        add(t, &p->enc_bn_b[l], W);
    }
    add(t, &p->gru, nn_gru_param_floats(g));
    add(t, &p->bn_w, E2);
    add(t, &p->bn_b, E2);
    add(t, &p->out_w, (size_t)c->xc * E2);
    add(t, &p->out_b, (size_t)c->xc);
    size_t gin[3] = {GI, GH, GH}, gout[3] = {GH, GH, K};
    for (int l = 0; l < 3; l++) {
        add(t, &p->gate_w[l], gout[l] * gin[l]);
        add(t, &p->gate_b[l], gout[l]);
    }
    size_t ein[3] = {SX, HID, HID}, eout[3] = {HID, HID, OUT};
    for (int l = 0; l < 3; l++) {
        add(t, &p->exp_w[l], K * ein[l] * eout[l]);
        add(t, &p->exp_b[l], K * eout[l]);
    }
}

static void stat_table(const pg_moe_config *c, pg_moe_stats *s, slab_table *t)
{
    t->count = 0;
    for (int l = 0; l < PG_MOE_ENC_LAYERS; l++) {
        add(t, &s->enc_mean[l], (size_t)c->window);
        add(t, &s->enc_var[l], (size_t)c->window);
    }
    add(t, &s->mean, 2 * (size_t)c->enc_width);
    add(t, &s->var, 2 * (size_t)c->enc_width);
}

static void act_table(const pg_moe_config *c, const nn_gru_shape *g, size_t B, pg_moe_acts *a,
                      slab_table *t)
{
    size_t E = (size_t)c->enc_width, W = (size_t)c->window, R = B * W, E2 = 2 * E;
    size_t GI = (size_t)c->gating_in, GH = (size_t)c->gating_hidden, K = (size_t)c->experts;
    size_t SX = (size_t)(c->state + c->xc), HID = (size_t)c->hidden, OUT = (size_t)c->output;
    t->count = 0;
    add(t, &a->control, R * (size_t)c->control);
    for (int l = 0; l < PG_MOE_ENC_LAYERS; l++) {
        add(t, &a->lin[l], R * E);
        add(t, &a->bn_mean[l], W);
        add(t, &a->bn_rstd[l], W);
        add(t, &a->enc[l], R * E);
        add(t, &a->enc_mask[l], R * E);
    }
    add(t, &a->frame_lin, (B + W - 1) * E);
    add(t, &a->bn_scale, W);
    add(t, &a->bn_shift, W);
    add(t, &a->gru_cache, nn_gru_cache_floats(g, (int)B));
    add(t, &a->gru_out, B * E2);
    add(t, &a->mid_mean, E2);
    add(t, &a->mid_rstd, E2);
    add(t, &a->mid, B * E2);
    add(t, &a->mid_mask, B * E2);
    add(t, &a->xc, B * (size_t)c->xc);
    add(t, &a->xin, B * SX);
    add(t, &a->phase, B * GI);
    size_t gin[3] = {GI, GH, GH}, gout[3] = {GH, GH, K};
    for (int l = 0; l < 3; l++) {
        add(t, &a->g_in[l], B * gin[l]);
        add(t, &a->g_mask[l], B * gin[l]);
        add(t, &a->g_lin[l], B * gout[l]);
    }
    add(t, &a->g_elu[0], B * GH);
    add(t, &a->g_elu[1], B * GH);
    add(t, &a->alpha, B * K);
    size_t ein[3] = {SX, HID, HID}, eout[3] = {HID, HID, OUT};
    for (int l = 0; l < 3; l++) {
        add(t, &a->e_in[l], B * ein[l]);
        add(t, &a->e_mask[l], B * ein[l]);
        add(t, &a->e_xa[l], B * K * ein[l]);
        add(t, &a->e_out[l], B * eout[l]);
    }
    add(t, &a->e_elu[0], B * HID);
    add(t, &a->e_elu[1], B * HID);
    add(t, &a->target, B * OUT);
}

/* The small per-sample gradients come first, up to d->xa (zeroed by every
 * backward), then the scratch and the big encoder ones (zeroed where needed). */
static void dact_table(const pg_moe_config *c, const nn_gru_shape *g, size_t B, pg_moe_dacts *d,
                       slab_table *t)
{
    size_t E = (size_t)c->enc_width, W = (size_t)c->window, R = B * W, E2 = 2 * E;
    size_t GH = (size_t)c->gating_hidden, K = (size_t)c->experts;
    size_t SX = (size_t)(c->state + c->xc), HID = (size_t)c->hidden, OUT = (size_t)c->output;
    size_t xa_in = SX > HID ? SX : HID;
    t->count = 0;
    add(t, &d->pred, B * OUT);
    add(t, &d->e_in[0], B * SX);
    add(t, &d->e_in[1], B * HID);
    add(t, &d->e_in[2], B * HID);
    for (int l = 0; l < 2; l++) {
        add(t, &d->e_out[l], B * HID);
        add(t, &d->e_elu[l], B * HID);
        add(t, &d->g_elu[l], B * GH);
    }
    add(t, &d->alpha, B * K);
    add(t, &d->g_lin[0], B * GH);
    add(t, &d->g_lin[1], B * GH);
    add(t, &d->g_lin[2], B * K);
    add(t, &d->g_in[1], B * GH);
    add(t, &d->g_in[2], B * GH);
    add(t, &d->xin, B * SX);
    add(t, &d->xc, B * (size_t)c->xc);
    add(t, &d->mid, B * E2);
    add(t, &d->gru_out, B * E2);
    add(t, &d->xa, B * K * xa_in);
    add(t, &d->enc, R * E);
    add(t, &d->lin, R * E);
    add(t, &d->gru_scratch, nn_gru_scratch_floats(g, (int)B));
}

/* --------------------------------------------------------- init and free */

static int check_dim(pg_err *err, const char *what, int v)
{
    if (v < 1 || v > MOE_MAX_DIM)
        return pg_err_fail(err, "moe: %s %d (expected 1..%d)", what, v, MOE_MAX_DIM);
    return 0;
}

int pg_moe_init(pg_moe *m, const pg_moe_config *cfg, int batch_max, pg_err *err)
{
    memset(m, 0, sizeof *m);
    const pg_moe_config *c = cfg;
    if (check_dim(err, "state width", c->state) || check_dim(err, "control width", c->control) ||
        check_dim(err, "window", c->window) || check_dim(err, "encoder width", c->enc_width) ||
        check_dim(err, "X^C width", c->xc) || check_dim(err, "gating inputs", c->gating_in) ||
        check_dim(err, "gating width", c->gating_hidden) ||
        check_dim(err, "experts", c->experts) || check_dim(err, "expert width", c->hidden) ||
        check_dim(err, "output width", c->output))
        return -1;
    if (c->window % 2 == 0)
        return pg_err_fail(err, "moe: window of %d frames (expected an odd number)", c->window);
    if (c->gru_layers < 1 || c->gru_layers > PG_GRU_MAX_LAYERS)
        return pg_err_fail(err, "moe: %d GRU layers (expected 1..%d)", c->gru_layers,
                       PG_GRU_MAX_LAYERS);
    if (!(c->enc_dropout >= 0.0f && c->enc_dropout < 1.0f) ||
        !(c->dropout >= 0.0f && c->dropout < 1.0f))
        return pg_err_fail(err, "moe: dropout %g / %g (expected each in [0, 1))",
                       (double)c->enc_dropout, (double)c->dropout);
    if (batch_max < 1 || batch_max > MOE_MAX_BATCH)
        return pg_err_fail(err, "moe: batch of %d (expected 1..%d)", batch_max, MOE_MAX_BATCH);
    m->cfg = *c;
    m->batch_max = batch_max;
    m->gru = (nn_gru_shape){.in = c->enc_width, .hid = c->enc_width, .layers = c->gru_layers,
                            .dirs = 2, .steps = c->window, .t_out = c->window / 2};

    slab_table tp, ts, ta, td;
    param_table(c, &m->gru, &m->params, &tp);
    stat_table(c, &m->stats, &ts);
    act_table(c, &m->gru, (size_t)batch_max, &m->acts, &ta);
    dact_table(c, &m->gru, (size_t)batch_max, &m->dacts, &td);
    m->n_params = table_floats(&tp);
    m->n_stats = table_floats(&ts);
    m->n_acts = table_floats(&ta);
    m->n_dacts = table_floats(&td);
    /* sizes are products of bounded ints; doubles catch what size_t could wrap */
    double total = 2.0 * (double)m->n_params + (double)m->n_stats + (double)m->n_acts +
                   (double)m->n_dacts;
    if (total * sizeof(float) > (double)MOE_MAX_BYTES)
        return pg_err_fail(err, "moe: %.0f MiB of buffers for these sizes (limit %zu MiB)",
                       total * sizeof(float) / 1048576.0, MOE_MAX_BYTES >> 20);
    m->params_mem = calloc(m->n_params, sizeof(float));
    m->grads_mem = calloc(m->n_params, sizeof(float));
    m->stats_mem = calloc(m->n_stats, sizeof(float));
    m->acts_mem = calloc(m->n_acts, sizeof(float));
    m->dacts_mem = calloc(m->n_dacts, sizeof(float));
    if (!m->params_mem || !m->grads_mem || !m->stats_mem || !m->acts_mem || !m->dacts_mem) {
        pg_moe_free(m);
        return pg_err_fail(err, "moe: out of memory (%.0f MiB)", total * sizeof(float) / 1048576.0);
    }
    carve(&tp, m->params_mem);
    param_table(c, &m->gru, &m->grads, &tp);
    carve(&tp, m->grads_mem);
    carve(&ts, m->stats_mem);
    carve(&ta, m->acts_mem);
    carve(&td, m->dacts_mem);
    m->dacts.g_in[0] = NULL;
    for (int l = 0; l < PG_MOE_ENC_LAYERS; l++)
        for (int i = 0; i < c->window; i++) m->stats.enc_var[l][i] = 1.0f;
    for (int i = 0; i < 2 * c->enc_width; i++) m->stats.var[i] = 1.0f;
    return 0;
}

void pg_moe_free(pg_moe *m)
{
    free(m->params_mem);
    free(m->grads_mem);
    free(m->stats_mem);
    free(m->acts_mem);
    free(m->dacts_mem);
    memset(m, 0, sizeof *m);
}

static void fill(float *x, size_t n, float v)
{
    for (size_t i = 0; i < n; i++) x[i] = v;
}

static void init_linear(float *w, float *b, int in, int out, nn_rng *rng)
{
    float k = (float)(1.0 / sqrt((double)in));
    nn_rng_fill_uniform(rng, w, (size_t)in * out, -k, k);
    nn_rng_fill_uniform(rng, b, (size_t)out, -k, k);
}

void pg_moe_init_params(pg_moe *m, nn_rng *rng)
{
    const pg_moe_config *c = &m->cfg;
    pg_moe_params *p = &m->params;
    int E = c->enc_width, W = c->window, K = c->experts, HID = c->hidden;
    for (int l = 0; l < PG_MOE_ENC_LAYERS; l++) {
        init_linear(p->enc_w[l], p->enc_b[l], l == 0 ? c->control : E, E, rng);
        fill(p->enc_bn_w[l], (size_t)W, 1.0f);
        fill(p->enc_bn_b[l], (size_t)W, 0.0f);
    }
    nn_gru_init(p->gru, &m->gru, rng);
    fill(p->bn_w, 2 * (size_t)E, 1.0f);
    fill(p->bn_b, 2 * (size_t)E, 0.0f);
    init_linear(p->out_w, p->out_b, 2 * E, c->xc, rng);
    int gin[3] = {c->gating_in, c->gating_hidden, c->gating_hidden};
    int gout[3] = {c->gating_hidden, c->gating_hidden, K};
    for (int l = 0; l < 3; l++) init_linear(p->gate_w[l], p->gate_b[l], gin[l], gout[l], rng);
    int ein[3] = {c->state + c->xc, HID, HID}, eout[3] = {HID, HID, c->output};
    for (int l = 0; l < 3; l++) nn_expert_init(p->exp_w[l], p->exp_b[l], K, ein[l], eout[l], rng);
    for (int l = 0; l < PG_MOE_ENC_LAYERS; l++) {
        fill(m->stats.enc_mean[l], (size_t)W, 0.0f);
        fill(m->stats.enc_var[l], (size_t)W, 1.0f);
    }
    fill(m->stats.mean, 2 * (size_t)E, 0.0f);
    fill(m->stats.var, 2 * (size_t)E, 1.0f);
}

/* ------------------------------------------------------------ forward */

/* ReLU in place without a branch: on values of random sign a compare and
 * jump mispredicts half the time (~13 ns a value here against ~2). Clearing
 * every value whose sign bit is set is max(x, 0) for every number. */
static void relu_inplace(float *x, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        uint32_t u;
        memcpy(&u, x + i, sizeof u);
        u &= (u >> 31) - 1u;
        memcpy(x + i, &u, sizeof u);
    }
}

/* a->control → a->xc for B windows. */
static void encoder_forward(pg_moe *m, int B, int training, nn_rng *rng)
{
    const pg_moe_config *c = &m->cfg;
    pg_moe_acts *a = &m->acts;
    pg_moe_params *p = &m->params;
    pg_moe_stats *st = &m->stats;
    int E = c->enc_width, W = c->window, R = B * W;
    size_t nRE = (size_t)R * E, nBE2 = (size_t)B * 2 * E;
    const float *x = a->control;
    int in = c->control;
    for (int l = 0; l < PG_MOE_ENC_LAYERS; l++) {
        nn_linear_forward(m->gemm, a->lin[l], x, p->enc_w[l], p->enc_b[l], R, in, E);
        nn_batchnorm_forward(a->enc[l], a->bn_mean[l], a->bn_rstd[l], st->enc_mean[l],
                             st->enc_var[l], a->lin[l], p->enc_bn_w[l], p->enc_bn_b[l], B, W, E,
                             PG_BN_EPS, PG_BN_MOMENTUM, training);
        relu_inplace(a->enc[l], nRE);
        nn_dropout_forward(a->enc[l], a->enc_mask[l], a->enc[l], nRE, c->enc_dropout, training,
                           rng);
        x = a->enc[l];
        in = E;
    }
    nn_gru_forward(m->gemm, a->gru_out, a->gru_cache, a->enc[PG_MOE_ENC_LAYERS - 1], p->gru, &m->gru, B);
    nn_batchnorm_forward(a->mid, a->mid_mean, a->mid_rstd, st->mean, st->var, a->gru_out,
                         p->bn_w, p->bn_b, B, 2 * E, 1, PG_BN_EPS, PG_BN_MOMENTUM, training);
    relu_inplace(a->mid, nBE2);
    nn_dropout_forward(a->mid, a->mid_mask, a->mid, nBE2, c->enc_dropout, training, rng);
    nn_linear_forward(m->gemm, a->xc, a->mid, p->out_w, p->out_b, B, 2 * E, c->xc);
}

/* state, a->xc, a->phase → a->e_out[2] for B samples. */
static void head_forward(pg_moe *m, const float *state, int B, int training, nn_rng *rng)
{
    const pg_moe_config *c = &m->cfg;
    pg_moe_acts *a = &m->acts;
    pg_moe_params *p = &m->params;
    int S = c->state, XC = c->xc, SX = S + XC, GI = c->gating_in, GH = c->gating_hidden;
    int K = c->experts, HID = c->hidden, OUT = c->output;
    size_t nB = (size_t)B;
    float q = c->dropout;
    for (int b = 0; b < B; b++) {
        memcpy(a->xin + (size_t)b * SX, state + (size_t)b * S, sizeof(float) * (size_t)S);
        memcpy(a->xin + (size_t)b * SX + S, a->xc + (size_t)b * XC, sizeof(float) * (size_t)XC);
    }
    /* gating network */
    int gin[3] = {GI, GH, GH}, gout[3] = {GH, GH, K};
    const float *g = a->phase;
    for (int l = 0; l < 3; l++) {
        nn_dropout_forward(a->g_in[l], a->g_mask[l], g, nB * gin[l], q, training, rng);
        nn_linear_forward(m->gemm, a->g_lin[l], a->g_in[l], p->gate_w[l], p->gate_b[l], B, gin[l],
                          gout[l]);
        if (l < 2) {
            nn_act_elu_forward(a->g_elu[l], a->g_lin[l], nB * GH);
            g = a->g_elu[l];
        }
    }
    nn_act_softmax_forward(a->alpha, a->g_lin[2], B, K);
    /* motion network */
    int ein[3] = {SX, HID, HID}, eout[3] = {HID, HID, OUT};
    const float *x = a->xin;
    for (int l = 0; l < 3; l++) {
        nn_dropout_forward(a->e_in[l], a->e_mask[l], x, nB * ein[l], q, training, rng);
        nn_expert_forward(m->gemm, a->e_out[l], a->e_xa[l], a->e_in[l], a->alpha, p->exp_w[l],
                          p->exp_b[l], B, K, ein[l], eout[l]);
        if (l < 2) {
            nn_act_elu_forward(a->e_elu[l], a->e_out[l], nB * HID);
            x = a->e_elu[l];
        }
    }
}

static int clamp_batch(const pg_moe *m, int B)
{
    if (B < 1) return 1;
    return B > m->batch_max ? m->batch_max : B;
}

float pg_moe_forward(pg_moe *m, const float *state, const float *control, const float *phase,
                     const float *target, int B, int training, nn_rng *rng)
{
    const pg_moe_config *c = &m->cfg;
    pg_moe_acts *a = &m->acts;
    B = clamp_batch(m, B);
    m->batch = B;
    m->training = training;
    m->has_target = target != NULL;
    size_t nOut = (size_t)B * c->output;
    memcpy(a->control, control, sizeof(float) * (size_t)B * c->window * c->control);
    memcpy(a->phase, phase, sizeof(float) * (size_t)B * c->gating_in);
    encoder_forward(m, B, training, rng);
    head_forward(m, state, B, training, rng);
    m->loss = 0.0f;
    if (target) {
        memcpy(a->target, target, sizeof(float) * nOut);
        m->loss = nn_loss_mse_forward(a->e_out[2], a->target, nOut);
    }
    return m->loss;
}

/* ------------------------------------------------------------ backward */

void pg_moe_zero_grad(pg_moe *m) { memset(m->grads_mem, 0, sizeof(float) * m->n_params); }

/* Back through ReLU → Dropout run in place: the gradient passes (times
 * the mask) where out > 0, i.e. where both passed. Branch-free like
 * relu_inplace: as integers, the bits of a float are > 0 exactly when the
 * float is. */
static void relu_dropout_backward_inplace(float *d, const float *mask, const float *out,
                                          size_t n, int training)
{
    for (size_t i = 0; i < n; i++) {
        int32_t o;
        memcpy(&o, out + i, sizeof o);
        uint32_t keep = 0u - (uint32_t)(o > 0), u;
        float g = training ? d[i] * mask[i] : d[i];
        memcpy(&u, &g, sizeof u);
        u &= keep;
        memcpy(d + i, &u, sizeof u);
    }
}

void pg_moe_backward(pg_moe *m)
{
    const pg_moe_config *c = &m->cfg;
    int B = m->batch, tr = m->training;
    if (B < 1 || !m->has_target) return;
    pg_moe_acts *a = &m->acts;
    pg_moe_dacts *d = &m->dacts;
    pg_moe_params *p = &m->params, *g = &m->grads;
    int S = c->state, XC = c->xc, SX = S + XC, GI = c->gating_in, GH = c->gating_hidden;
    int K = c->experts, HID = c->hidden, OUT = c->output, E = c->enc_width, W = c->window;
    int R = B * W;
    size_t nB = (size_t)B, nRE = (size_t)R * E;

    memset(m->dacts_mem, 0, sizeof(float) * (size_t)(d->xa - m->dacts_mem));
    nn_loss_mse_backward(d->pred, a->e_out[2], a->target, nB * OUT, 1.0f);
    /* motion network; every expert layer adds to dα */
    int ein[3] = {SX, HID, HID}, eout[3] = {HID, HID, OUT};
    const float *dy = d->pred;
    for (int l = 2; l >= 0; l--) {
        nn_expert_backward(m->gemm, d->e_in[l], d->alpha, g->exp_w[l], g->exp_b[l], d->xa, dy, a->e_in[l],
                           a->e_xa[l], a->alpha, p->exp_w[l], p->exp_b[l], B, K, ein[l],
                           eout[l]);
        if (l > 0) {
            nn_dropout_backward(d->e_elu[l - 1], d->e_in[l], a->e_mask[l], nB * HID, tr);
            nn_act_elu_backward(d->e_out[l - 1], d->e_elu[l - 1], a->e_elu[l - 1], nB * HID);
            dy = d->e_out[l - 1];
        }
    }
    nn_dropout_backward(d->xin, d->e_in[0], a->e_mask[0], nB * SX, tr);
    /* gating network (the phases need no gradient) */
    int gin[3] = {GI, GH, GH}, gout[3] = {GH, GH, K};
    nn_act_softmax_backward(d->g_lin[2], d->alpha, a->alpha, B, K);
    for (int l = 2; l >= 0; l--) {
        nn_linear_backward(m->gemm, d->g_in[l], g->gate_w[l], g->gate_b[l], d->g_lin[l], a->g_in[l],
                           p->gate_w[l], B, gin[l], gout[l]);
        if (l > 0) {
            nn_dropout_backward(d->g_elu[l - 1], d->g_in[l], a->g_mask[l], nB * GH, tr);
            nn_act_elu_backward(d->g_lin[l - 1], d->g_elu[l - 1], a->g_elu[l - 1], nB * GH);
        }
    }
    /* X^C back into the control encoder */
    for (int b = 0; b < B; b++)
        memcpy(d->xc + (size_t)b * XC, d->xin + (size_t)b * SX + S, sizeof(float) * (size_t)XC);
    nn_linear_backward(m->gemm, d->mid, g->out_w, g->out_b, d->xc, a->mid, p->out_w, B, 2 * E, XC);
    relu_dropout_backward_inplace(d->mid, a->mid_mask, a->mid, nB * 2 * E, tr);
    nn_batchnorm_backward(d->gru_out, g->bn_w, g->bn_b, d->mid, a->gru_out, a->mid_mean,
                          a->mid_rstd, p->bn_w, B, 2 * E, 1, tr);
    memset(d->enc, 0, sizeof(float) * nRE);
    nn_gru_backward(m->gemm, d->enc, g->gru, d->gru_scratch, d->gru_out, a->gru_cache, p->gru, &m->gru, B);
    for (int l = PG_MOE_ENC_LAYERS - 1; l >= 0; l--) {
        relu_dropout_backward_inplace(d->enc, a->enc_mask[l], a->enc[l], nRE, tr);
        memset(d->lin, 0, sizeof(float) * nRE);
        nn_batchnorm_backward(d->lin, g->enc_bn_w[l], g->enc_bn_b[l], d->enc, a->lin[l],
                              a->bn_mean[l], a->bn_rstd[l], p->enc_bn_w[l], B, W, E, tr);
        if (l > 0) {
            memset(d->enc, 0, sizeof(float) * nRE);
            nn_linear_backward(m->gemm, d->enc, g->enc_w[l], g->enc_b[l], d->lin, a->enc[l - 1],
                               p->enc_w[l], R, E, E);
        } else {
            nn_linear_backward(m->gemm, NULL, g->enc_w[0], g->enc_b[0], d->lin, a->control, p->enc_w[0],
                               R, c->control, E);
        }
    }
}

/* ------------------------------------------------------------ inference */

void pg_moe_control_window(float *window, const float *feat, int T, int Cc, int W, int i)
{
    int half = W / 2;
    for (int k = 0; k < W; k++) {
        int f = i - half + k;
        float *row = window + (size_t)k * Cc;
        if (f < 0 || f >= T) memset(row, 0, sizeof(float) * (size_t)Cc);
        else memcpy(row, feat + (size_t)f * Cc, sizeof(float) * (size_t)Cc);
    }
}

void pg_moe_encode(pg_moe *m, float *xc, const float *control, int B)
{
    const pg_moe_config *c = &m->cfg;
    B = clamp_batch(m, B);
    memcpy(m->acts.control, control, sizeof(float) * (size_t)B * c->window * c->control);
    encoder_forward(m, B, 0, NULL);
    memcpy(xc, m->acts.xc, sizeof(float) * (size_t)B * c->xc);
    m->batch = B;
    m->has_target = 0; /* the head's activations are not this batch's */
}

/* rows[n][W][E] = ReLU(rows · scale[w] + shift[w]) in place: an encoder
 * layer's BatchNorm (inference: an affine map per window position) and
 * ReLU in one pass; dropout is the identity in inference. */
static void bn_relu_rows(float *rows, const float *scale, const float *shift, int n, int W, int E)
{
    for (int k = 0; k < n * W; k++) {
        float *x = rows + (size_t)k * E, a = scale[k % W], c = shift[k % W];
        for (int e = 0; e < E; e++) {
            float y = x[e] * a + c;
            x[e] = y < 0.0f ? 0.0f : y; /* a NaN goes on, as through relu_inplace */
        }
    }
}

/* Inference over the windows of frames i0 … i0+n−1 of a clip. Same layers
 * as encoder_forward, but the first Linear runs once per FRAME, not once
 * per window row: a frame's row is identical in the W windows that hold
 * it, so its product is computed once and gathered (a row past the clip's
 * edge is zero, its product the bias). That removes W−1 of every W
 * products of the widest layer and the copying of W·Cc floats per window. */
static void encode_frames(pg_moe *m, const float *feat, int T, int i0, int n)
{
    const pg_moe_config *c = &m->cfg;
    pg_moe_acts *a = &m->acts;
    pg_moe_params *p = &m->params;
    pg_moe_stats *st = &m->stats;
    int E = c->enc_width, W = c->window, half = W / 2, Cc = c->control;
    /* products of frames f0 … f1, the clip's part of those the windows read */
    int lo = i0 - half, hi = i0 + n - 1 + half;
    int f0 = lo < 0 ? 0 : lo, f1 = hi > T - 1 ? T - 1 : hi;
    float *lin0 = a->frame_lin;
    if (f1 >= f0)
        nn_linear_forward(m->gemm, lin0, feat + (size_t)f0 * Cc, p->enc_w[0], p->enc_b[0], f1 - f0 + 1, Cc,
                          E);
    float *scale = a->bn_scale, *shift = a->bn_shift;
    for (int l = 0; l < PG_MOE_ENC_LAYERS; l++) {
        nn_batchnorm_affine(scale, shift, st->enc_mean[l], st->enc_var[l], p->enc_bn_w[l],
                            p->enc_bn_b[l], W, PG_BN_EPS);
        if (l == 0) {
            for (int k = 0; k < n; k++)
                for (int w = 0; w < W; w++) {
                    int f = i0 + k - half + w;
                    const float *src = f >= 0 && f < T ? lin0 + (size_t)(f - f0) * E : p->enc_b[0];
                    memcpy(a->enc[0] + ((size_t)k * W + w) * E, src, sizeof(float) * (size_t)E);
                }
        } else {
            nn_linear_forward(m->gemm, a->enc[l], a->enc[l - 1], p->enc_w[l], p->enc_b[l], n * W, E, E);
        }
        bn_relu_rows(a->enc[l], scale, shift, n, W, E);
    }
    nn_gru_forward(m->gemm, a->gru_out, a->gru_cache, a->enc[PG_MOE_ENC_LAYERS - 1], p->gru, &m->gru, n);
    nn_batchnorm_forward(a->mid, a->mid_mean, a->mid_rstd, st->mean, st->var, a->gru_out,
                         p->bn_w, p->bn_b, n, 2 * E, 1, PG_BN_EPS, PG_BN_MOMENTUM, 0);
    relu_inplace(a->mid, (size_t)n * 2 * E);
    nn_linear_forward(m->gemm, a->xc, a->mid, p->out_w, p->out_b, n, 2 * E, c->xc);
}

void pg_moe_encode_clip(pg_moe *m, float *xc, const float *feat, int T)
{
    const pg_moe_config *c = &m->cfg;
    for (int i0 = 0; i0 < T; i0 += m->batch_max) {
        int n = T - i0 < m->batch_max ? T - i0 : m->batch_max;
        encode_frames(m, feat, T, i0, n);
        memcpy(xc + (size_t)i0 * c->xc, m->acts.xc, sizeof(float) * (size_t)n * c->xc);
    }
    m->batch = 0;
    m->has_target = 0;
}

void pg_moe_predict(pg_moe *m, float *out, const float *state, const float *xc,
                    const float *phase, int B)
{
    const pg_moe_config *c = &m->cfg;
    B = clamp_batch(m, B);
    memcpy(m->acts.xc, xc, sizeof(float) * (size_t)B * c->xc);
    memcpy(m->acts.phase, phase, sizeof(float) * (size_t)B * c->gating_in);
    head_forward(m, state, B, 0, NULL);
    memcpy(out, m->acts.e_out[2], sizeof(float) * (size_t)B * c->output);
    m->batch = B;
    m->has_target = 0;
}

/* ------------------------------------------------------------ tensors */

size_t pg_moe_param_size(const pg_moe *m, int i)
{
    pg_moe_params p;
    slab_table t;
    param_table(&m->cfg, &m->gru, &p, &t);
    return i >= 0 && i < t.count ? t.n[i] : 0;
}

float *pg_moe_param(pg_moe *m, int i, int grads)
{
    pg_moe_params tmp;
    slab_table t;
    param_table(&m->cfg, &m->gru, &tmp, &t);
    if (i < 0 || i >= t.count) return NULL;
    float *base = grads ? m->grads_mem : m->params_mem;
    for (int k = 0; k < i; k++) base += t.n[k];
    return base;
}

size_t pg_moe_stat_size(const pg_moe *m, int i)
{
    pg_moe_stats s;
    slab_table t;
    stat_table(&m->cfg, &s, &t);
    return i >= 0 && i < t.count ? t.n[i] : 0;
}

float *pg_moe_stat(pg_moe *m, int i)
{
    pg_moe_stats s;
    slab_table t;
    stat_table(&m->cfg, &s, &t);
    if (i < 0 || i >= t.count) return NULL;
    float *base = m->stats_mem;
    for (int k = 0; k < i; k++) base += t.n[k];
    return base;
}
