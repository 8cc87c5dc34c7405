/* pg_vqvae_ckpt: see pg_vqvae_ckpt.h. */
#include "store/pg_vqvae_ckpt.h"
#include "util/pg_hash.h"

#include <assert.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The reference's shapes, parameter i in slab order. */
static int param_shape(const pg_vqvae_config *c, int i, size_t sh[PG_CKPT_MAX_DIMS])
{
    size_t C = (size_t)c->in_channels, H = (size_t)c->hidden, K = (size_t)c->kernel,
           HT = H * (size_t)c->frames, D = (size_t)c->dim;
    if (i < 8) { /* encoder convs: [H][IC][K], [H] */
        if (i % 2) return sh[0] = H, 1;
        return sh[0] = H, sh[1] = i == 0 ? C : H, sh[2] = K, 3;
    }
    switch (i) {
    case 8: return sh[0] = D, sh[1] = HT, 2;
    case 9: return sh[0] = D, 1;
    case 10: return sh[0] = HT, sh[1] = D, 2;
    case 11: return sh[0] = HT, 1;
    case 18: return sh[0] = H, sh[1] = C, sh[2] = K, 3; /* decoder.conv1: H → C */
    case 19: return sh[0] = C, 1;
    case 20: return sh[0] = (size_t)c->codes, sh[1] = D, 2;
    default: /* decoder conv4..conv2: [H][H][K], [H] */
        if (i % 2) return sh[0] = H, 1;
        return sh[0] = H, sh[1] = H, sh[2] = K, 3;
    }
}

static pg_tensor *next_tensor(pg_vqvae_tensors *tt, const char *prefix, const char *name)
{
    return pg_ckpt_tensor_push(tt->t, tt->names[0], sizeof tt->names[0], &tt->n, PG_VQVAE_MAX_TENSORS,
                          prefix, name);
}

void pg_vqvae_ckpt_tensors_add(pg_vqvae_tensors *tt, const pg_vqvae *m, const char *prefix,
                          float *base)
{
    size_t off = 0;
    for (int i = 0; i < PG_VQVAE_NPARAMS; i++) {
        pg_tensor *t = next_tensor(tt, prefix, pg_vqvae_param_names[i]);
        t->data = base + off;
        t->ndim = param_shape(&m->cfg, i, t->shape);
        assert(pg_ckpt_tensor_numel(t) == pg_vqvae_param_size(m, i));
        off += pg_vqvae_param_size(m, i);
    }
}

void pg_vqvae_ckpt_tensors_add_state(pg_vqvae_tensors *tt, pg_vqvae *m, float *usage)
{
    size_t N = (size_t)m->cfg.codes, D = (size_t)m->cfg.dim;
    pg_tensor *t = next_tensor(tt, "", "ema/cluster_size");
    t->data = m->ema_size, t->ndim = 1, t->shape[0] = N;
    t = next_tensor(tt, "", "ema/w");
    t->data = m->ema_w, t->ndim = 2, t->shape[0] = N, t->shape[1] = D;
    t = next_tensor(tt, "", "usage/train");
    t->data = usage, t->ndim = 1, t->shape[0] = N;
}

/* ---- the state blob: magic, version, then fixed little-endian fields ---- */

#define STATE_MAGIC "PGVQVST"
#define STATE_VERSION 1

void pg_vqvae_ckpt_state_encode(const pg_vqvae_train_state *s, unsigned char out[PG_VQVAE_STATE_BYTES])
{
    memset(out, 0, PG_VQVAE_STATE_BYTES);
    pg_ckpt_state_head h = {{s->rng.s[0], s->rng.s[1], s->rng.s[2], s->rng.s[3]}, s->adam_t,
                            s->best_val, s->best_epoch, s->bad_epochs};
    pg_ckpt_state_head_put(out, STATE_MAGIC, STATE_VERSION, &h);
    pg_ckpt_u64_put(out + 64, (uint64_t)(uint32_t)s->stopped);
}

int pg_vqvae_ckpt_state_decode(pg_vqvae_train_state *s, const unsigned char in[PG_VQVAE_STATE_BYTES],
                          pg_err *err)
{
    pg_ckpt_state_head h;
    if (pg_ckpt_state_head_get(in, STATE_MAGIC, STATE_VERSION, "VQ-VAE", &h, err) != 0)
        return -1;
    memset(s, 0, sizeof *s);
    memcpy(s->rng.s, h.rng, sizeof h.rng);
    s->adam_t = h.adam_t;
    s->best_val = h.best_val;
    s->best_epoch = h.best_epoch;
    s->bad_epochs = h.bad_epochs;
    s->stopped = (int32_t)(uint32_t)pg_ckpt_u64_get(in + 64);
    if (s->stopped != 0 && s->stopped != 1)
        return pg_err_fail(err, "checkpoint: the trainer state is damaged");
    return 0;
}

/* ---- configuration ---- */

void pg_vqvae_ckpt_config_json(const pg_vqvae_config *c, pg_json *j)
{
    pg_json_kv_int(j, "in_channels", c->in_channels);
    pg_json_kv_int(j, "frames", c->frames);
    pg_json_kv_int(j, "hidden", c->hidden);
    pg_json_kv_int(j, "kernel", c->kernel);
    pg_json_kv_int(j, "codes", c->codes);
    pg_json_kv_int(j, "dim", c->dim);
    pg_json_kv_num(j, "beta", c->beta);
    pg_json_kv_num(j, "decay", c->decay);
    pg_json_kv_num(j, "epsilon", c->epsilon);
    pg_json_kv_str(j, "reset", c->reset_stats ? "stats" : "reference");
    pg_json_kv_num(j, "reset_count", c->reset_count);
    pg_json_key(j, "codebook_adam");
    pg_json_bool(j, c->codebook_adam);
}

static int get_num(const char *json, const char *key, double *v, pg_err *err)
{
    char buf[64], *end;
    if (pg_json_get(json, key, buf, sizeof buf) != 0)
        return pg_err_fail(err, "model configuration: no '%s'", key);
    errno = 0;
    *v = strtod(buf, &end);
    if (*end || end == buf || errno || !isfinite(*v))
        return pg_err_fail(err, "model configuration: '%s' is '%s' (expected a number)", key, buf);
    return 0;
}

int pg_vqvae_ckpt_config_parse(pg_vqvae_config *c, const char *json, pg_err *err)
{
    pg_vqvae_config_default(c);
    char buf[64];
    if (pg_model_config_int(json, "in_channels", &c->in_channels, err) != 0 ||
        pg_model_config_int(json, "frames", &c->frames, err) != 0 ||
        pg_model_config_int(json, "hidden", &c->hidden, err) != 0 ||
        pg_model_config_int(json, "kernel", &c->kernel, err) != 0 ||
        pg_model_config_int(json, "codes", &c->codes, err) != 0 || pg_model_config_int(json, "dim", &c->dim, err) != 0 ||
        get_num(json, "beta", &c->beta, err) != 0 || get_num(json, "decay", &c->decay, err) != 0 ||
        get_num(json, "epsilon", &c->epsilon, err) != 0 ||
        get_num(json, "reset_count", &c->reset_count, err) != 0)
        return -1;
    if (pg_json_get(json, "reset", buf, sizeof buf) != 0)
        return pg_err_fail(err, "model configuration: no 'reset'");
    if (strcmp(buf, "stats") == 0)
        c->reset_stats = 1;
    else if (strcmp(buf, "reference") == 0)
        c->reset_stats = 0;
    else
        return pg_err_fail(err, "model configuration: 'reset' is '%s' (expected stats or reference)",
                       buf);
    if (pg_json_get(json, "codebook_adam", buf, sizeof buf) != 0)
        return pg_err_fail(err, "model configuration: no 'codebook_adam'");
    if (strcmp(buf, "true") == 0)
        c->codebook_adam = 1;
    else if (strcmp(buf, "false") == 0)
        c->codebook_adam = 0;
    else
        return pg_err_fail(err, "model configuration: 'codebook_adam' is '%s' (expected true or "
                            "false)", buf);
    return 0;
}

uint64_t pg_vqvae_ckpt_extract_hash(const pg_vqvae *m)
{
    uint64_t h = pg_hash64(m->params_mem, m->n_params * sizeof(float), 0x5651564145ull);
    return pg_hash64(m->disabled, (size_t)m->cfg.codes, h);
}

int pg_vqvae_ckpt_find(pg_store *s, const char *name, pg_model_info *info, pg_err *err)
{
    int rc = pg_model_find(s, name, info, err);
    if (rc != 0)
        return rc;
    if (strcmp(info->kind, "vqvae") != 0) {
        pg_err_fail(err, "%s: model '%s' is a %s model, not a VQ-VAE", s->path, name, info->kind);
        pg_model_info_free(info);
        return -1;
    }
    return 0;
}

int pg_vqvae_ckpt_model_load(pg_vqvae *m, pg_store *s, const pg_model_info *info, int batch,
                             int *enabled, pg_err *err)
{
    *enabled = 0;
    pg_vqvae_config c;
    if (pg_vqvae_ckpt_config_parse(&c, info->config_json, err) != 0)
        return pg_err_prefix(err, "model %s", info->name);
    if (pg_vqvae_init(m, &c, batch, err) != 0)
        return -1;
    float *usage = calloc((size_t)c.codes, sizeof *usage);
    if (!usage)
        return pg_err_fail(err, "out of memory");
    pg_vqvae_tensors tt;
    memset(&tt, 0, sizeof tt);
    pg_vqvae_ckpt_tensors_add(&tt, m, "param/", m->params_mem);
    pg_vqvae_ckpt_tensors_add_state(&tt, m, usage);
    if (pg_ckpt_load_prefix(s, info->id, tt.t, tt.n, "param/", err) != 0 ||
        pg_ckpt_load_prefix(s, info->id, tt.t, tt.n, "usage/", err) != 0) {
        free(usage);
        return pg_err_prefix(err, "model %s", info->name);
    }
    for (int k = 0; k < c.codes; k++) {
        m->disabled[k] = !(usage[k] > 0);
        *enabled += !m->disabled[k];
    }
    free(usage);
    return 0;
}
