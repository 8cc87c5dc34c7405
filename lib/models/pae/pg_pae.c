/* nn_pae: see nn_pae.h. Slab layout follows llm.c: a table of tensor sizes,
 * one allocation per slab, and a struct of pointers carved out of it. */
#include "models/pae/pg_pae.h"

#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "nn/nn_act.h"
#include "nn/nn_conv1d.h"
#include "nn/nn_lnv2.h"
#include "nn/nn_loss.h"

#define PAE_MAX_DIM 4096            /* channels, frames */
#define PAE_MAX_BATCH (1 << 20)
#define PAE_MAX_BYTES ((size_t)1 << 34)

const char *const pg_pae_param_names[PG_PAE_NPARAMS] = {
    "conv1.weight",   "conv1.bias",   "norm1.alpha",   "norm1.beta",   "conv2.weight",
    "conv2.bias",     "fc.weight",    "fc.bias",       "deconv1.weight", "deconv1.bias",
    "denorm1.alpha",  "denorm1.beta", "deconv2.weight", "deconv2.bias",
};

void pg_pae_config_default(pg_pae_config *c)
{
    c->in_channels = 78;
    c->hidden_channels = 26;
    c->phase_channels = 8;
    c->frames = 61;
    c->kernel = 61;
    c->window = 2.0;
    c->phase_mode = PG_PHASE_SHARED;
}

static void param_sizes(const pg_pae_config *c, size_t sz[PG_PAE_NPARAMS])
{
    size_t C = (size_t)c->in_channels, H = (size_t)c->hidden_channels,
           P = (size_t)c->phase_channels, T = (size_t)c->frames, K = (size_t)c->kernel;
    size_t L = c->phase_mode == PG_PHASE_PER_CHANNEL ? P : 1;
    size_t s[PG_PAE_NPARAMS] = {H * C * K, H, T, T, P * H * K, P, L * 2 * T, L * 2,
                                H * P * K, H, T, T, C * H * K, C};
    memcpy(sz, s, sizeof s);
}

static void act_sizes(const pg_pae_config *c, size_t B, size_t sz[PG_PAE_NACTS])
{
    size_t C = (size_t)c->in_channels, H = (size_t)c->hidden_channels,
           P = (size_t)c->phase_channels, T = (size_t)c->frames;
    size_t W = 2 * ((size_t)c->frames / 2 + 1);
    size_t s[PG_PAE_NACTS] = {B * C * T, B * H * T, B * H, B * H, B * H * T, B * H * T,
                              B * P * T, B * P * W, B * P, B * P, B * P, B * P, B * P * 2,
                              B * P * T, B * H * T, B * H, B * H, B * H * T, B * H * T,
                              B * C * T};
    memcpy(sz, s, sizeof s);
}

static void param_ptrs(pg_pae_params *p, float ***out)
{
    float **q[PG_PAE_NPARAMS] = {&p->conv1_w,   &p->conv1_b,       &p->norm1_alpha,
                                 &p->norm1_beta, &p->conv2_w,      &p->conv2_b,
                                 &p->fc_w,      &p->fc_b,          &p->deconv1_w,
                                 &p->deconv1_b, &p->denorm1_alpha, &p->denorm1_beta,
                                 &p->deconv2_w, &p->deconv2_b};
    memcpy(out, q, sizeof q);
}

static void act_ptrs(pg_pae_acts *a, float ***out)
{
    float **q[PG_PAE_NACTS] = {&a->inp,     &a->conv1,        &a->norm1_mean,   &a->norm1_rstd,
                               &a->norm1,   &a->elu1,         &a->latent,       &a->dft,
                               &a->amp,     &a->freq,         &a->offset,       &a->phase,
                               &a->phase_v, &a->signal,       &a->deconv1,      &a->denorm1_mean,
                               &a->denorm1_rstd, &a->denorm1, &a->elu2,         &a->out};
    memcpy(out, q, sizeof q);
}

static void carve(float *mem, float ***ptrs, const size_t *sz, int n)
{
    for (int i = 0; i < n; i++) {
        *ptrs[i] = mem;
        mem += sz[i];
    }
}

/* The four convs as (in, out) channel pairs. */
static void conv_dims(const pg_pae_config *c, int l, int *ic, int *oc)
{
    int C = c->in_channels, H = c->hidden_channels, P = c->phase_channels;
    int d[4][2] = {{C, H}, {H, P}, {P, H}, {H, C}};
    *ic = d[l][0];
    *oc = d[l][1];
}

int pg_pae_init(pg_pae *m, const pg_pae_config *cfg, int batch_max, pg_err *err)
{
    memset(m, 0, sizeof *m);
    const pg_pae_config *c = cfg;
    if (c->in_channels < 1 || c->in_channels > PAE_MAX_DIM || c->hidden_channels < 1 ||
        c->hidden_channels > PAE_MAX_DIM || c->phase_channels < 1 ||
        c->phase_channels > PAE_MAX_DIM)
        return pg_err_fail(err, "pae: channels %d/%d/%d (expected each in 1..%d)", c->in_channels,
                       c->hidden_channels, c->phase_channels, PAE_MAX_DIM);
    if (c->frames < 2 || c->frames > PAE_MAX_DIM)
        return pg_err_fail(err, "pae: %d frames per window (expected 2..%d)", c->frames, PAE_MAX_DIM);
    if (c->kernel < 1 || c->kernel % 2 == 0 || c->kernel > 2 * c->frames - 1)
        return pg_err_fail(err, "pae: kernel %d (expected odd, 1..%d)", c->kernel, 2 * c->frames - 1);
    if (c->phase_mode != PG_PHASE_SHARED && c->phase_mode != PG_PHASE_PER_CHANNEL)
        return pg_err_fail(err, "pae: phase mode %d (expected 0 shared or 1 per channel)",
                       c->phase_mode);
    if (batch_max < 1 || batch_max > PAE_MAX_BATCH)
        return pg_err_fail(err, "pae: batch of %d (expected 1..%d)", batch_max, PAE_MAX_BATCH);
    m->cfg = *c;
    m->batch_max = batch_max;
    if (nn_spectral_init(&m->spec, c->frames, c->window, err) != 0) return pg_err_prefix(err, "pae");

    size_t psz[PG_PAE_NPARAMS], asz[PG_PAE_NACTS];
    param_sizes(c, psz);
    act_sizes(c, (size_t)batch_max, asz);
    for (int i = 0; i < PG_PAE_NPARAMS; i++) m->n_params += psz[i];
    for (int i = 0; i < PG_PAE_NACTS; i++) m->n_acts += asz[i];

    /* Work: expanded weights and their gradient scratch, or im2col scratch. */
    size_t T = (size_t)c->frames, wt_sz[4], dwt = 0, scratch = 0, work = 0;
    m->expanded = 2 * c->kernel > c->frames;
    for (int l = 0; l < 4; l++) {
        int ic, oc;
        conv_dims(c, l, &ic, &oc);
        wt_sz[l] = m->expanded ? (size_t)oc * T * (size_t)ic * T : 0;
        if (wt_sz[l] > dwt) dwt = wt_sz[l];
        size_t s = m->expanded ? 0 : nn_conv1d_scratch_floats(ic, oc, c->frames, c->kernel);
        if (s > scratch) scratch = s;
        work += wt_sz[l];
    }
    size_t ddft = (size_t)batch_max * (size_t)c->phase_channels * 2 * (T / 2 + 1);
    work += dwt + ddft + scratch;

    size_t total = 2 * m->n_params + 2 * m->n_acts + work;
    if (total > PAE_MAX_BYTES / sizeof(float)) {
        pg_pae_free(m);
        return pg_err_fail(err, "pae: %zu MiB of buffers for these sizes (limit %zu MiB)",
                       total * sizeof(float) >> 20, PAE_MAX_BYTES >> 20);
    }
    m->params_mem = calloc(m->n_params, sizeof(float));
    m->grads_mem = calloc(m->n_params, sizeof(float));
    m->acts_mem = calloc(m->n_acts, sizeof(float));
    m->dacts_mem = calloc(m->n_acts, sizeof(float));
    m->work_mem = calloc(work, sizeof(float));
    if (!m->params_mem || !m->grads_mem || !m->acts_mem || !m->dacts_mem || !m->work_mem) {
        pg_pae_free(m);
        return pg_err_fail(err, "pae: out of memory (%zu MiB)", total * sizeof(float) >> 20);
    }
    float **pp[PG_PAE_NPARAMS], **pa[PG_PAE_NACTS];
    param_ptrs(&m->params, pp);
    carve(m->params_mem, pp, psz, PG_PAE_NPARAMS);
    param_ptrs(&m->grads, pp);
    carve(m->grads_mem, pp, psz, PG_PAE_NPARAMS);
    act_ptrs(&m->acts, pa);
    carve(m->acts_mem, pa, asz, PG_PAE_NACTS);
    act_ptrs(&m->dacts, pa);
    carve(m->dacts_mem, pa, asz, PG_PAE_NACTS);
    float *w = m->work_mem;
    for (int l = 0; l < 4; l++) {
        m->wt[l] = wt_sz[l] ? w : NULL;
        w += wt_sz[l];
    }
    m->dwt = dwt ? w : NULL;
    w += dwt;
    m->ddft = w;
    w += ddft;
    m->conv_scratch = scratch ? w : NULL;
    return 0;
}

void pg_pae_free(pg_pae *m)
{
    free(m->params_mem);
    free(m->grads_mem);
    free(m->acts_mem);
    free(m->dacts_mem);
    free(m->work_mem);
    nn_spectral_free(&m->spec);
    memset(m, 0, sizeof *m);
}

size_t pg_pae_param_size(const pg_pae *m, int i)
{
    size_t sz[PG_PAE_NPARAMS];
    param_sizes(&m->cfg, sz);
    return sz[i];
}

float *pg_pae_param(pg_pae *m, int i, int grads)
{
    float **pp[PG_PAE_NPARAMS];
    param_ptrs(grads ? &m->grads : &m->params, pp);
    return *pp[i];
}

void pg_pae_init_params(pg_pae *m, nn_rng *rng)
{
    const pg_pae_config *c = &m->cfg;
    pg_pae_params *p = &m->params;
    float *cw[4] = {p->conv1_w, p->conv2_w, p->deconv1_w, p->deconv2_w};
    float *cb[4] = {p->conv1_b, p->conv2_b, p->deconv1_b, p->deconv2_b};
    for (int l = 0; l < 4; l++) {
        int ic, oc;
        conv_dims(c, l, &ic, &oc);
        float bound = (float)(1.0 / sqrt((double)ic * c->kernel));
        nn_rng_fill_uniform(rng, cw[l], (size_t)oc * ic * c->kernel, -bound, bound);
        nn_rng_fill_uniform(rng, cb[l], (size_t)oc, -bound, bound);
    }
    size_t L = c->phase_mode == PG_PHASE_PER_CHANNEL ? (size_t)c->phase_channels : 1;
    float bound = (float)(1.0 / sqrt((double)c->frames));
    nn_rng_fill_uniform(rng, p->fc_w, L * 2 * (size_t)c->frames, -bound, bound);
    nn_rng_fill_uniform(rng, p->fc_b, L * 2, -bound, bound);
    for (int t = 0; t < c->frames; t++) {
        p->norm1_alpha[t] = p->denorm1_alpha[t] = 1.0f;
        p->norm1_beta[t] = p->denorm1_beta[t] = 0.0f;
    }
}

static void conv_forward(pg_pae *m, int l, float *out, const float *inp, const float *w,
                         const float *b, int B)
{
    int ic, oc;
    conv_dims(&m->cfg, l, &ic, &oc);
    if (m->expanded)
        nn_conv1d_forward_expanded(m->gemm, out, inp, m->wt[l], b, B, ic, oc, m->cfg.frames);
    else
        nn_conv1d_forward(m->gemm, out, inp, w, b, B, ic, oc, m->cfg.frames, m->cfg.kernel,
                          m->conv_scratch);
}

static void conv_backward(pg_pae *m, int l, float *dinp, float *dw, float *db, const float *dout,
                          const float *inp, const float *w, int B)
{
    int ic, oc;
    conv_dims(&m->cfg, l, &ic, &oc);
    if (m->expanded)
        nn_conv1d_backward_expanded(m->gemm, dinp, dw, db, m->dwt, dout, inp, m->wt[l], B, ic, oc,
                                    m->cfg.frames, m->cfg.kernel);
    else
        nn_conv1d_backward(m->gemm, dinp, dw, db, dout, inp, w, B, ic, oc, m->cfg.frames, m->cfg.kernel,
                           m->conv_scratch);
}

float pg_pae_forward(pg_pae *m, const float *x, int B)
{
    const pg_pae_config *c = &m->cfg;
    int C = c->in_channels, H = c->hidden_channels, P = c->phase_channels, T = c->frames;
    pg_pae_acts *a = &m->acts;
    pg_pae_params *p = &m->params;
    assert(B >= 1 && B <= m->batch_max); /* the batch was sized at init */
    m->batch = B;
    size_t nBH = (size_t)B * H, nBP = (size_t)B * P;

    memcpy(a->inp, x, sizeof(float) * (size_t)B * C * T);
    if (m->expanded) {
        const float *w[4] = {p->conv1_w, p->conv2_w, p->deconv1_w, p->deconv2_w};
        for (int l = 0; l < 4; l++) {
            int ic, oc;
            conv_dims(c, l, &ic, &oc);
            nn_conv1d_expand(m->wt[l], w[l], ic, oc, T, c->kernel);
        }
    }
    /* encoder */
    conv_forward(m, 0, a->conv1, a->inp, p->conv1_w, p->conv1_b, B);
    nn_lnv2_forward(a->norm1, a->norm1_mean, a->norm1_rstd, a->conv1, p->norm1_alpha,
                    p->norm1_beta, (int)nBH, T, PG_LNV2_EPS);
    nn_act_elu_forward(a->elu1, a->norm1, nBH * T);
    conv_forward(m, 1, a->latent, a->elu1, p->conv2_w, p->conv2_b, B);
    /* phase parameters and the parametrised signal */
    nn_spectral_forward(m->gemm, a->amp, a->freq, a->offset, a->dft, a->latent, &m->spec, (int)nBP);
    nn_spectral_phase_forward(a->phase, a->phase_v, a->latent, p->fc_w, p->fc_b, (int)nBP, P, &m->spec,
                     c->phase_mode);
    nn_spectral_sinusoid_forward(a->signal, a->amp, a->freq, a->phase, a->offset, &m->spec, (int)nBP);
    /* decoder */
    conv_forward(m, 2, a->deconv1, a->signal, p->deconv1_w, p->deconv1_b, B);
    nn_lnv2_forward(a->denorm1, a->denorm1_mean, a->denorm1_rstd, a->deconv1, p->denorm1_alpha,
                    p->denorm1_beta, (int)nBH, T, PG_LNV2_EPS);
    nn_act_elu_forward(a->elu2, a->denorm1, nBH * T);
    conv_forward(m, 3, a->out, a->elu2, p->deconv2_w, p->deconv2_b, B);
    m->loss = nn_loss_mse_forward(a->out, a->inp, (size_t)B * C * T);
    return m->loss;
}

void pg_pae_zero_grad(pg_pae *m) { memset(m->grads_mem, 0, sizeof(float) * m->n_params); }

void pg_pae_backward(pg_pae *m)
{
    const pg_pae_config *c = &m->cfg;
    int B = m->batch, C = c->in_channels, H = c->hidden_channels, P = c->phase_channels,
        T = c->frames;
    if (B < 1) return;
    pg_pae_acts *a = &m->acts, *d = &m->dacts;
    pg_pae_params *p = &m->params, *g = &m->grads;
    size_t nBH = (size_t)B * H, nBP = (size_t)B * P;

    memset(m->dacts_mem, 0, sizeof(float) * m->n_acts);
    nn_loss_mse_backward(d->out, a->out, a->inp, (size_t)B * C * T, 1.0f);
    /* decoder */
    conv_backward(m, 3, d->elu2, g->deconv2_w, g->deconv2_b, d->out, a->elu2, p->deconv2_w, B);
    nn_act_elu_backward(d->denorm1, d->elu2, a->elu2, nBH * T);
    nn_lnv2_backward(d->deconv1, g->denorm1_alpha, g->denorm1_beta, d->denorm1, a->deconv1,
                     a->denorm1_mean, a->denorm1_rstd, p->denorm1_alpha, (int)nBH, T);
    conv_backward(m, 2, d->signal, g->deconv1_w, g->deconv1_b, d->deconv1, a->signal,
                  p->deconv1_w, B);
    /* through the signal to the four parameters, then to the latent curves */
    nn_spectral_sinusoid_backward(d->amp, d->freq, d->phase, d->offset, d->signal, a->amp, a->freq,
                         a->phase, &m->spec, (int)nBP);
    nn_spectral_backward(m->gemm, d->latent, m->ddft, d->amp, d->freq, d->offset, a->dft, a->freq,
                         &m->spec, (int)nBP);
    nn_spectral_phase_backward(d->latent, g->fc_w, g->fc_b, d->phase, a->phase_v, a->latent, p->fc_w,
                      (int)nBP, P, &m->spec, c->phase_mode);
    /* encoder; the input needs no gradient */
    conv_backward(m, 1, d->elu1, g->conv2_w, g->conv2_b, d->latent, a->elu1, p->conv2_w, B);
    nn_act_elu_backward(d->norm1, d->elu1, a->elu1, nBH * T);
    nn_lnv2_backward(d->conv1, g->norm1_alpha, g->norm1_beta, d->norm1, a->conv1, a->norm1_mean,
                     a->norm1_rstd, p->norm1_alpha, (int)nBH, T);
    conv_backward(m, 0, NULL, g->conv1_w, g->conv1_b, d->conv1, a->inp, p->conv1_w, B);
}

void pg_pae_phase_params(const pg_pae *m, float *amp, float *freq, float *offset, float *phase)
{
    size_t n = sizeof(float) * (size_t)m->batch * m->cfg.phase_channels;
    if (amp) memcpy(amp, m->acts.amp, n);
    if (freq) memcpy(freq, m->acts.freq, n);
    if (offset) memcpy(offset, m->acts.offset, n);
    if (phase) memcpy(phase, m->acts.phase, n);
}
