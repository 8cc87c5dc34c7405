/* nn_vqvae: see nn_vqvae.h. Slab layout as in nn_pae.c: a table of tensor
 * sizes, one allocation per slab, a struct of pointers carved out of it. */
#include "models/vqvae/pg_vqvae.h"

#include <assert.h>
#include "nn/nn_gemm.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "nn/nn_act.h"
#include "nn/nn_conv1d.h"
#include "nn/nn_linear.h"
#include "nn/nn_loss.h"

#define VQ_MAX_DIM 65536              /* channels, frames, codes, code size */
#define VQ_MAX_BATCH (1 << 20)
#define VQ_MAX_BYTES ((size_t)1 << 34)

const char *const pg_vqvae_param_names[PG_VQVAE_NPARAMS] = {
    "encoder.conv1.weight", "encoder.conv1.bias", "encoder.conv2.weight", "encoder.conv2.bias",
    "encoder.conv3.weight", "encoder.conv3.bias", "encoder.conv4.weight", "encoder.conv4.bias",
    "encoder.fc.weight",    "encoder.fc.bias",    "decoder.fc.weight",    "decoder.fc.bias",
    "decoder.conv4.weight", "decoder.conv4.bias", "decoder.conv3.weight", "decoder.conv3.bias",
    "decoder.conv2.weight", "decoder.conv2.bias", "decoder.conv1.weight", "decoder.conv1.bias",
    "vq.embedding.weight",
};

void pg_vqvae_config_default(pg_vqvae_config *c)
{
    c->in_channels = 54;
    c->frames = 18;
    c->hidden = 512;
    c->kernel = 3;
    c->codes = 2048;
    c->dim = 256;
    c->beta = 0.25;
    c->decay = 0.99;
    c->epsilon = 1e-9;
    c->reset_stats = 1;
    c->reset_count = 1.0;
    c->codebook_adam = 1;
}

/* (in, out) channels of encoder conv l (0..3) and decoder conv l (0..3, in
 * order of use: conv4, conv3, conv2, conv1). */
static void enc_dims(const pg_vqvae_config *c, int l, int *ic, int *oc)
{
    *ic = l == 0 ? c->in_channels : c->hidden;
    *oc = c->hidden;
}

static void dec_dims(const pg_vqvae_config *c, int l, int *ic, int *oc)
{
    *ic = c->hidden;
    *oc = l == 3 ? c->in_channels : c->hidden;
}

static void param_sizes(const pg_vqvae_config *c, size_t sz[PG_VQVAE_NPARAMS])
{
    size_t K = (size_t)c->kernel, HT = (size_t)c->hidden * (size_t)c->frames, D = (size_t)c->dim;
    for (int l = 0; l < 4; l++) {
        int ic, oc;
        enc_dims(c, l, &ic, &oc);
        sz[2 * l] = (size_t)oc * (size_t)ic * K;
        sz[2 * l + 1] = (size_t)oc;
        dec_dims(c, l, &ic, &oc);
        sz[12 + 2 * l] = (size_t)ic * (size_t)oc * K;
        sz[12 + 2 * l + 1] = (size_t)oc;
    }
    sz[8] = D * HT;
    sz[9] = D;
    sz[10] = HT * D;
    sz[11] = HT;
    sz[20] = (size_t)c->codes * D;
}

static void act_sizes(const pg_vqvae_config *c, size_t B, size_t sz[PG_VQVAE_NACTS])
{
    size_t CT = (size_t)c->in_channels * (size_t)c->frames,
           HT = (size_t)c->hidden * (size_t)c->frames, D = (size_t)c->dim;
    size_t s[PG_VQVAE_NACTS] = {B * CT, B * HT, B * HT, B * HT, B * HT, B * D, B * D,
                                B * D,  B * HT, B * HT, B * HT, B * HT, B * CT};
    memcpy(sz, s, sizeof s);
}

static void param_ptrs(pg_vqvae_params *p, float ***q)
{
    for (int l = 0; l < 4; l++) {
        q[2 * l] = &p->enc_w[l];
        q[2 * l + 1] = &p->enc_b[l];
        q[12 + 2 * l] = &p->dec_w[l];
        q[12 + 2 * l + 1] = &p->dec_b[l];
    }
    q[8] = &p->enc_fc_w;
    q[9] = &p->enc_fc_b;
    q[10] = &p->dec_fc_w;
    q[11] = &p->dec_fc_b;
    q[20] = &p->codebook;
}

static void act_ptrs(pg_vqvae_acts *a, float ***q)
{
    float **r[PG_VQVAE_NACTS] = {&a->inp,    &a->enc[0], &a->enc[1], &a->enc[2], &a->enc[3],
                                 &a->z,      &a->zq,     &a->zst,    &a->dfc,    &a->dec[0],
                                 &a->dec[1], &a->dec[2], &a->out};
    memcpy(q, r, sizeof r);
}

static void carve(float *mem, float ***ptrs, const size_t *sz, int n)
{
    for (int i = 0; i < n; i++) {
        *ptrs[i] = mem;
        mem += sz[i];
    }
}

static int check_config(const pg_vqvae_config *c, int batch_max, pg_err *err)
{
    if (c->in_channels < 1 || c->in_channels > VQ_MAX_DIM || c->hidden < 1 ||
        c->hidden > VQ_MAX_DIM)
        return pg_err_fail(err, "vqvae: channels %d/%d (expected each in 1..%d)", c->in_channels,
                       c->hidden, VQ_MAX_DIM);
    if (c->frames < 1 || c->frames > VQ_MAX_DIM)
        return pg_err_fail(err, "vqvae: %d frames per block (expected 1..%d)", c->frames, VQ_MAX_DIM);
    if (c->kernel < 1 || c->kernel % 2 == 0 || c->kernel > 2 * c->frames - 1)
        return pg_err_fail(err, "vqvae: kernel %d (expected odd, 1..%d)", c->kernel,
                       2 * c->frames - 1);
    if (c->codes < 1 || c->codes > VQ_MAX_DIM || c->dim < 1 || c->dim > VQ_MAX_DIM)
        return pg_err_fail(err, "vqvae: codebook %d x %d (expected each in 1..%d)", c->codes, c->dim,
                       VQ_MAX_DIM);
    if (!(c->beta >= 0 && c->beta <= 1e6))
        return pg_err_fail(err, "vqvae: beta %g (expected 0..1e6)", c->beta);
    if (!(c->decay >= 0 && c->decay < 1))
        return pg_err_fail(err, "vqvae: EMA decay %g (expected 0 <= decay < 1)", c->decay);
    if (!(c->epsilon > 0 && c->epsilon <= 1))
        return pg_err_fail(err, "vqvae: EMA smoothing %g (expected 0 < epsilon <= 1)", c->epsilon);
    if (!(c->reset_count >= 0 && c->reset_count <= 1e9))
        return pg_err_fail(err, "vqvae: reset count %g (expected 0..1e9)", c->reset_count);
    if (batch_max < 1 || batch_max > VQ_MAX_BATCH)
        return pg_err_fail(err, "vqvae: batch of %d (expected 1..%d)", batch_max, VQ_MAX_BATCH);
    return 0;
}

int pg_vqvae_init(pg_vqvae *m, const pg_vqvae_config *cfg, int batch_max, pg_err *err)
{
    memset(m, 0, sizeof *m);
    if (check_config(cfg, batch_max, err) != 0)
        return -1;
    const pg_vqvae_config *c = cfg;
    m->cfg = *c;
    m->batch_max = batch_max;
    size_t psz[PG_VQVAE_NPARAMS], asz[PG_VQVAE_NACTS];
    param_sizes(c, psz);
    act_sizes(c, (size_t)batch_max, asz);
    for (int i = 0; i < PG_VQVAE_NPARAMS; i++) m->n_params += psz[i];
    for (int i = 0; i < PG_VQVAE_NACTS; i++) m->n_acts += asz[i];

    size_t N = (size_t)c->codes, D = (size_t)c->dim, B = (size_t)batch_max;
    size_t scratch = 0;
    for (int l = 0; l < 4; l++) {
        int ic, oc;
        enc_dims(c, l, &ic, &oc);
        size_t s = nn_conv1d_scratch_floats(ic, oc, c->frames, c->kernel);
        if (s > scratch) scratch = s;
        dec_dims(c, l, &ic, &oc);
        s = nn_conv1d_scratch_floats(ic, oc, c->frames, c->kernel);
        if (s > scratch) scratch = s;
    }
    /* the gradient of a ReLU's input, [B][max(H, C)·T] */
    size_t dpre = B * (size_t)(c->hidden > c->in_channels ? c->hidden : c->in_channels) *
                  (size_t)c->frames;
    size_t work = N + N * D + B * N + N + scratch + dpre;
    size_t total = 2 * m->n_params + 2 * m->n_acts + work;
    size_t bytes_other = N * (sizeof(int64_t) + 1 + sizeof(double) * (D + 1)) + B * sizeof(int);
    if (total > (VQ_MAX_BYTES - bytes_other) / sizeof(float)) {
        pg_vqvae_free(m);
        return pg_err_fail(err, "vqvae: %zu MiB of buffers for these sizes (limit %zu MiB)",
                       (total * sizeof(float) + bytes_other) >> 20, VQ_MAX_BYTES >> 20);
    }
    m->params_mem = calloc(m->n_params, sizeof(float));
    m->grads_mem = calloc(m->n_params, sizeof(float));
    m->acts_mem = calloc(m->n_acts, sizeof(float));
    m->dacts_mem = calloc(m->n_acts, sizeof(float));
    m->work_mem = calloc(work, sizeof(float));
    m->idx = calloc(B, sizeof(int));
    m->counts = calloc(N, sizeof(int64_t));
    m->disabled = calloc(N, 1);
    m->ema_acc = calloc(N * (D + 1), sizeof(double));
    if (!m->params_mem || !m->grads_mem || !m->acts_mem || !m->dacts_mem || !m->work_mem ||
        !m->idx || !m->counts || !m->disabled || !m->ema_acc) {
        pg_vqvae_free(m);
        return pg_err_fail(err, "vqvae: out of memory (%zu MiB)",
                       (total * sizeof(float) + bytes_other) >> 20);
    }
    float **pp[PG_VQVAE_NPARAMS], **pa[PG_VQVAE_NACTS];
    param_ptrs(&m->params, pp);
    carve(m->params_mem, pp, psz, PG_VQVAE_NPARAMS);
    param_ptrs(&m->grads, pp);
    carve(m->grads_mem, pp, psz, PG_VQVAE_NPARAMS);
    act_ptrs(&m->acts, pa);
    carve(m->acts_mem, pa, asz, PG_VQVAE_NACTS);
    act_ptrs(&m->dacts, pa);
    carve(m->dacts_mem, pa, asz, PG_VQVAE_NACTS);
    float *w = m->work_mem;
    m->ema_size = w;
    w += N;
    m->ema_w = w;
    w += N * D;
    m->dist = w;
    w += B * N;
    m->enorm = w;
    w += N;
    m->conv_scratch = w;
    w += scratch;
    m->dpre = w;
    return 0;
}

void pg_vqvae_free(pg_vqvae *m)
{
    free(m->params_mem);
    free(m->grads_mem);
    free(m->acts_mem);
    free(m->dacts_mem);
    free(m->work_mem);
    free(m->idx);
    free(m->counts);
    free(m->disabled);
    free(m->ema_acc);
    memset(m, 0, sizeof *m);
}

size_t pg_vqvae_param_size(const pg_vqvae *m, int i)
{
    size_t sz[PG_VQVAE_NPARAMS];
    param_sizes(&m->cfg, sz);
    return sz[i];
}

float *pg_vqvae_param(pg_vqvae *m, int i, int grads)
{
    float **pp[PG_VQVAE_NPARAMS];
    param_ptrs(grads ? &m->grads : &m->params, pp);
    return *pp[i];
}

size_t pg_vqvae_optim_params(const pg_vqvae *m)
{
    return m->cfg.codebook_adam ? m->n_params
                                : m->n_params - (size_t)m->cfg.codes * (size_t)m->cfg.dim;
}

void pg_vqvae_ema_from_codebook(pg_vqvae *m)
{
    size_t N = (size_t)m->cfg.codes, D = (size_t)m->cfg.dim;
    memcpy(m->ema_w, m->params.codebook, sizeof(float) * N * D);
    memset(m->ema_size, 0, sizeof(float) * N);
}

void pg_vqvae_init_params(pg_vqvae *m, nn_rng *rng)
{
    const pg_vqvae_config *c = &m->cfg;
    pg_vqvae_params *p = &m->params;
    for (int l = 0; l < 4; l++) {
        int ic, oc;
        enc_dims(c, l, &ic, &oc);
        float bound = (float)(1.0 / sqrt((double)ic * c->kernel));
        nn_rng_fill_uniform(rng, p->enc_w[l], (size_t)oc * ic * c->kernel, -bound, bound);
        nn_rng_fill_uniform(rng, p->enc_b[l], (size_t)oc, -bound, bound);
    }
    size_t HT = (size_t)c->hidden * c->frames, D = (size_t)c->dim;
    float bound = (float)(1.0 / sqrt((double)HT));
    nn_rng_fill_uniform(rng, p->enc_fc_w, D * HT, -bound, bound);
    nn_rng_fill_uniform(rng, p->enc_fc_b, D, -bound, bound);
    bound = (float)(1.0 / sqrt((double)D));
    nn_rng_fill_uniform(rng, p->dec_fc_w, HT * D, -bound, bound);
    nn_rng_fill_uniform(rng, p->dec_fc_b, HT, -bound, bound);
    for (int l = 0; l < 4; l++) {
        int ic, oc;
        dec_dims(c, l, &ic, &oc);
        /* PyTorch's fan_in of a ConvTranspose1d weight [IC][OC][K] is OC·K */
        bound = (float)(1.0 / sqrt((double)oc * c->kernel));
        nn_rng_fill_uniform(rng, p->dec_w[l], (size_t)ic * oc * c->kernel, -bound, bound);
        nn_rng_fill_uniform(rng, p->dec_b[l], (size_t)oc, -bound, bound);
    }
    pg_vqvae_draw_fresh(m, rng, p->codebook);
    pg_vqvae_ema_from_codebook(m);
}

void pg_vqvae_draw_fresh(const pg_vqvae *m, nn_rng *rng, float *fresh)
{
    float r = (float)(1.0 / m->cfg.codes);
    nn_rng_fill_uniform(rng, fresh, (size_t)m->cfg.codes * m->cfg.dim, -r, r);
}

void pg_vqvae_nearest(pg_vqvae *m, const float *z, int B, int *idx)
{
    int N = m->cfg.codes, D = m->cfg.dim;
    assert(B >= 1 && B <= m->batch_max);
    const float *E = m->params.codebook;
    for (int k = 0; k < N; k++) {
        double s = 0.0;
        for (int j = 0; j < D; j++) s += (double)E[(size_t)k * D + j] * E[(size_t)k * D + j];
        m->enorm[k] = (float)s;
    }
    /* |z - e|² = |z|² + |e|² - 2 z·e; |z|² is the same for every code. */
    for (int b = 0; b < B; b++) memcpy(m->dist + (size_t)b * N, m->enorm, sizeof(float) * N);
    nn_gemm_sgemm(m->gemm, CblasNoTrans, CblasTrans, B, N, D, -2.0f, z, D, E, D, 1.0f,
                m->dist, N);
    for (int b = 0; b < B; b++) {
        const float *d = m->dist + (size_t)b * N;
        int best = -1;
        for (int k = 0; k < N; k++)
            if (!m->disabled[k] && (best < 0 || d[k] < d[best])) best = k;
        idx[b] = best < 0 ? 0 : best; /* every code disabled: a caller's contract */
    }
}

static void quantise(const pg_vqvae *m, const int *idx, float *zq, int B)
{
    size_t D = (size_t)m->cfg.dim;
    for (int b = 0; b < B; b++)
        memcpy(zq + (size_t)b * D, m->params.codebook + (size_t)idx[b] * D, sizeof(float) * D);
}

static void encoder_forward(pg_vqvae *m, int B)
{
    const pg_vqvae_config *c = &m->cfg;
    pg_vqvae_acts *a = &m->acts;
    pg_vqvae_params *p = &m->params;
    size_t HT = (size_t)c->hidden * c->frames;
    for (int l = 0; l < 4; l++) {
        int ic, oc;
        enc_dims(c, l, &ic, &oc);
        nn_conv1d_forward(m->gemm, a->enc[l], l ? a->enc[l - 1] : a->inp, p->enc_w[l], p->enc_b[l], B, ic,
                          oc, c->frames, c->kernel, m->conv_scratch);
        nn_act_relu_forward(a->enc[l], a->enc[l], (size_t)B * HT);
    }
    nn_linear_forward(m->gemm, a->z, a->enc[3], p->enc_fc_w, p->enc_fc_b, B, (int)HT, c->dim);
}

void pg_vqvae_encode(pg_vqvae *m, const float *x, int B, int *idx, float *zq)
{
    const pg_vqvae_config *c = &m->cfg;
    assert(B >= 1 && B <= m->batch_max);
    memcpy(m->acts.inp, x, sizeof(float) * (size_t)B * c->in_channels * c->frames);
    encoder_forward(m, B);
    int *ix = idx ? idx : m->idx;
    pg_vqvae_nearest(m, m->acts.z, B, ix);
    if (zq) quantise(m, ix, zq, B);
    m->batch = 0; /* no decoder activations: nothing to backpropagate */
}

float pg_vqvae_forward(pg_vqvae *m, const float *x, int B, int train)
{
    const pg_vqvae_config *c = &m->cfg;
    pg_vqvae_acts *a = &m->acts;
    pg_vqvae_params *p = &m->params;
    assert(B >= 1 && B <= m->batch_max); /* the batch was sized at init */
    size_t CT = (size_t)c->in_channels * c->frames, HT = (size_t)c->hidden * c->frames,
           nD = (size_t)B * c->dim;

    memcpy(a->inp, x, sizeof(float) * (size_t)B * CT);
    encoder_forward(m, B);
    pg_vqvae_nearest(m, a->z, B, m->idx);
    quantise(m, m->idx, a->zq, B);
    double q = 0.0;
    for (size_t i = 0; i < nD; i++) {
        double d = (double)a->zq[i] - a->z[i];
        q += d * d;
        a->zst[i] = a->z[i] + (a->zq[i] - a->z[i]); /* as torch: z + (z_q - z).detach() */
    }
    q /= (double)nD;
    /* decoder */
    nn_linear_forward(m->gemm, a->dfc, a->zst, p->dec_fc_w, p->dec_fc_b, B, c->dim, (int)HT);
    for (int l = 0; l < 4; l++) {
        int ic, oc;
        dec_dims(c, l, &ic, &oc);
        float *out = l < 3 ? a->dec[l] : a->out;
        nn_conv1d_transposed_forward(m->gemm, out, l ? a->dec[l - 1] : a->dfc, p->dec_w[l], p->dec_b[l], B, ic, oc,
                           c->frames, c->kernel, m->conv_scratch);
        if (l < 3) nn_act_relu_forward(out, out, (size_t)B * HT);
    }
    m->batch = B;
    m->recon = nn_loss_mse_forward(a->out, a->inp, (size_t)B * CT);
    m->qloss = (float)(q + c->beta * q);
    m->loss = m->recon + m->qloss;
    if (train) {
        for (int b = 0; b < B; b++) m->counts[m->idx[b]]++;
        pg_vqvae_ema_update(m, a->z, m->idx, B);
    }
    return m->loss;
}

void pg_vqvae_zero_grad(pg_vqvae *m) { memset(m->grads_mem, 0, sizeof(float) * m->n_params); }

/* dpre = d(ReLU output) masked by where the output is positive. */
static float *relu_grad(pg_vqvae *m, const float *dout, const float *out, size_t n)
{
    memset(m->dpre, 0, sizeof(float) * n);
    nn_act_relu_backward(m->dpre, dout, out, n);
    return m->dpre;
}

void pg_vqvae_backward(pg_vqvae *m)
{
    const pg_vqvae_config *c = &m->cfg;
    int B = m->batch, T = c->frames, K = c->kernel, D = c->dim;
    if (B < 1) return;
    pg_vqvae_acts *a = &m->acts, *d = &m->dacts;
    pg_vqvae_params *p = &m->params, *g = &m->grads;
    size_t CT = (size_t)c->in_channels * T, HT = (size_t)c->hidden * T, nD = (size_t)B * D;

    memset(m->dacts_mem, 0, sizeof(float) * m->n_acts);
    nn_loss_mse_backward(d->out, a->out, a->inp, (size_t)B * CT, 1.0f);
    /* decoder, last conv first */
    for (int l = 3; l >= 0; l--) {
        int ic, oc;
        dec_dims(c, l, &ic, &oc);
        const float *dy = l == 3 ? d->out : relu_grad(m, d->dec[l], a->dec[l], (size_t)B * HT);
        nn_conv1d_transposed_backward(m->gemm, l ? d->dec[l - 1] : d->dfc, g->dec_w[l], g->dec_b[l], dy,
                            l ? a->dec[l - 1] : a->dfc, p->dec_w[l], B, ic, oc, T, K,
                            m->conv_scratch);
    }
    nn_linear_backward(m->gemm, d->zst, g->dec_fc_w, g->dec_fc_b, d->dfc, a->zst, p->dec_fc_w, B, D,
                       (int)HT);
    /* straight through to z, plus the commitment term mean((sg(z_q) - z)²);
     * the codebook term β·mean((z_q - sg(z))²) reaches the chosen rows. */
    float s = (float)(2.0 / (double)nD), sb = (float)(2.0 * c->beta / (double)nD);
    for (int b = 0; b < B; b++) {
        float *gc = g->codebook + (size_t)m->idx[b] * D;
        for (int j = 0; j < D; j++) {
            size_t i = (size_t)b * D + j;
            float diff = a->zq[i] - a->z[i];
            d->z[i] = d->zst[i] - s * diff;
            gc[j] += sb * diff;
        }
    }
    nn_linear_backward(m->gemm, d->enc[3], g->enc_fc_w, g->enc_fc_b, d->z, a->enc[3], p->enc_fc_w, B,
                       (int)HT, D);
    for (int l = 3; l >= 0; l--) {
        int ic, oc;
        enc_dims(c, l, &ic, &oc);
        const float *dy = relu_grad(m, d->enc[l], a->enc[l], (size_t)B * HT);
        nn_conv1d_backward(m->gemm, l ? d->enc[l - 1] : NULL, g->enc_w[l], g->enc_b[l], dy,
                           l ? a->enc[l - 1] : a->inp, p->enc_w[l], B, ic, oc, T, K,
                           m->conv_scratch);
    }
}

void pg_vqvae_ema_update(pg_vqvae *m, const float *z, const int *idx, int B)
{
    const pg_vqvae_config *c = &m->cfg;
    size_t N = (size_t)c->codes, D = (size_t)c->dim;
    double *sum = m->ema_acc, *cnt = m->ema_acc + N * D;
    memset(m->ema_acc, 0, sizeof(double) * N * (D + 1));
    for (int b = 0; b < B; b++) {
        size_t k = (size_t)idx[b];
        cnt[k] += 1.0;
        for (size_t j = 0; j < D; j++) sum[k * D + j] += z[(size_t)b * D + j];
    }
    double dec = c->decay, n = 0.0;
    for (size_t k = 0; k < N; k++) {
        cnt[k] = dec * m->ema_size[k] + (1.0 - dec) * cnt[k];
        n += cnt[k];
    }
    for (size_t k = 0; k < N; k++) {
        m->ema_size[k] = (float)((cnt[k] + c->epsilon) / (n + (double)N * c->epsilon) * n);
        for (size_t j = 0; j < D; j++) {
            size_t i = k * D + j;
            m->ema_w[i] = (float)(dec * m->ema_w[i] + (1.0 - dec) * sum[i]);
            m->params.codebook[i] = (float)((double)m->ema_w[i] / (double)m->ema_size[k]);
        }
    }
}

int pg_vqvae_used(const pg_vqvae *m)
{
    int u = 0;
    for (int k = 0; k < m->cfg.codes; k++) u += m->counts[k] > 0;
    return u;
}

void pg_vqvae_zero_usage(pg_vqvae *m)
{
    memset(m->counts, 0, sizeof(int64_t) * (size_t)m->cfg.codes);
}

int pg_vqvae_reset_unused(pg_vqvae *m, const float *fresh)
{
    const pg_vqvae_config *c = &m->cfg;
    size_t D = (size_t)c->dim;
    int n = 0;
    for (int k = 0; k < c->codes; k++) {
        if (m->counts[k] > 0) continue;
        const float *f = fresh + (size_t)k * D;
        memcpy(m->params.codebook + (size_t)k * D, f, sizeof(float) * D);
        if (c->reset_stats) {
            for (size_t j = 0; j < D; j++)
                m->ema_w[(size_t)k * D + j] = (float)(f[j] * c->reset_count);
            m->ema_size[k] = (float)c->reset_count;
        }
        n++;
    }
    return n;
}
