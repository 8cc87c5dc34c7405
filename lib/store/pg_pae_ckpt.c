/* pg_pae_ckpt: see pg_pae_ckpt.h. */
#include "store/pg_pae_ckpt.h"
#include "util/pg_hash.h"

#include <assert.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The reference's shapes: conv weights [out][in][K], biases [out], norms
 * [T], the phase linears [L][2][T] and [L][2]. */
static int param_shape(const pg_pae_config *c, int i, size_t sh[PG_CKPT_MAX_DIMS])
{
    size_t C = (size_t)c->in_channels, H = (size_t)c->hidden_channels,
           P = (size_t)c->phase_channels, T = (size_t)c->frames, K = (size_t)c->kernel;
    size_t L = c->phase_mode == PG_PHASE_PER_CHANNEL ? P : 1;
    switch (i) {
    case 0: sh[0] = H, sh[1] = C, sh[2] = K; return 3;
    case 4: sh[0] = P, sh[1] = H, sh[2] = K; return 3;
    case 8: sh[0] = H, sh[1] = P, sh[2] = K; return 3;
    case 12: sh[0] = C, sh[1] = H, sh[2] = K; return 3;
    case 1: case 9: sh[0] = H; return 1;
    case 5: sh[0] = P; return 1;
    case 13: sh[0] = C; return 1;
    case 2: case 3: case 10: case 11: sh[0] = T; return 1;
    case 6: sh[0] = L, sh[1] = 2, sh[2] = T; return 3;
    case 7: sh[0] = L, sh[1] = 2; return 2;
    default: return 0;
    }
}

void pg_pae_ckpt_tensors_add(pg_pae_tensors *tt, const pg_pae *m, const char *prefix, float *base)
{
    size_t off = 0;
    for (int i = 0; i < PG_PAE_NPARAMS; i++) {
        pg_tensor *t = pg_ckpt_tensor_push(tt->t, tt->names[0], sizeof tt->names[0], &tt->n,
                                      PG_PAE_TENSOR_SETS * PG_PAE_NPARAMS, prefix,
                                      pg_pae_param_names[i]);
        t->data = base + off;
        t->ndim = param_shape(&m->cfg, i, t->shape);
        assert(pg_ckpt_tensor_numel(t) == pg_pae_param_size(m, i));
        off += pg_pae_param_size(m, i);
    }
}

/* ---- the state blob: magic, version, then fixed little-endian fields ---- */

#define STATE_MAGIC "PGPAEST"
#define STATE_VERSION 1

void pg_pae_ckpt_state_encode(const pg_pae_train_state *s, unsigned char out[PG_PAE_STATE_BYTES])
{
    memset(out, 0, PG_PAE_STATE_BYTES);
    pg_ckpt_state_head h = {{s->rng.s[0], s->rng.s[1], s->rng.s[2], s->rng.s[3]}, s->adam_t,
                            s->best_val, s->best_epoch, s->bad_epochs};
    pg_ckpt_state_head_put(out, STATE_MAGIC, STATE_VERSION, &h);
    pg_ckpt_u64_put(out + 64, (uint64_t)(uint32_t)s->stopped);
}

int pg_pae_ckpt_state_decode(pg_pae_train_state *s, const unsigned char in[PG_PAE_STATE_BYTES],
                        pg_err *err)
{
    pg_ckpt_state_head h;
    if (pg_ckpt_state_head_get(in, STATE_MAGIC, STATE_VERSION, "PAE", &h, err) != 0)
        return -1;
    memset(s, 0, sizeof *s);
    memcpy(s->rng.s, h.rng, sizeof h.rng);
    s->adam_t = h.adam_t;
    s->best_val = h.best_val;
    s->best_epoch = h.best_epoch;
    s->bad_epochs = h.bad_epochs;
    s->stopped = (int32_t)(uint32_t)pg_ckpt_u64_get(in + 64);
    return 0;
}

/* ---- configuration ---- */

void pg_pae_ckpt_config_json(const pg_pae_config *c, pg_json *j)
{
    pg_json_kv_int(j, "in_channels", c->in_channels);
    pg_json_kv_int(j, "hidden_channels", c->hidden_channels);
    pg_json_kv_int(j, "phase_channels", c->phase_channels);
    pg_json_kv_int(j, "frames", c->frames);
    pg_json_kv_int(j, "kernel", c->kernel);
    pg_json_kv_num(j, "window", c->window);
    pg_json_kv_str(j, "phase_mode", c->phase_mode == PG_PHASE_PER_CHANNEL ? "deepphase" : "reference");
}

int pg_pae_ckpt_config_parse(pg_pae_config *c, const char *json, pg_err *err)
{
    pg_pae_config_default(c);
    char buf[64], *end;
    if (pg_model_config_int(json, "in_channels", &c->in_channels, err) != 0 ||
        pg_model_config_int(json, "hidden_channels", &c->hidden_channels, err) != 0 ||
        pg_model_config_int(json, "phase_channels", &c->phase_channels, err) != 0 ||
        pg_model_config_int(json, "frames", &c->frames, err) != 0 ||
        pg_model_config_int(json, "kernel", &c->kernel, err) != 0)
        return -1;
    if (pg_json_get(json, "window", buf, sizeof buf) != 0)
        return pg_err_fail(err, "model configuration: no 'window'");
    c->window = strtod(buf, &end);
    if (*end || end == buf || !(c->window > 0) || !isfinite(c->window))
        return pg_err_fail(err, "model configuration: 'window' is '%s' (expected seconds > 0)", buf);
    if (pg_json_get(json, "phase_mode", buf, sizeof buf) != 0)
        return pg_err_fail(err, "model configuration: no 'phase_mode'");
    if (strcmp(buf, "reference") == 0)
        c->phase_mode = PG_PHASE_SHARED;
    else if (strcmp(buf, "deepphase") == 0)
        c->phase_mode = PG_PHASE_PER_CHANNEL;
    else
        return pg_err_fail(err, "model configuration: 'phase_mode' is '%s' (expected reference or "
                            "deepphase)", buf);
    return 0;
}

uint64_t pg_pae_ckpt_params_hash(const pg_pae *m)
{
    return pg_hash64(m->params_mem, m->n_params * sizeof(float), 0x50414531u);
}

int pg_pae_ckpt_load_params(pg_store *s, int64_t model, pg_pae *m, const char *prefix, pg_err *e)
{
    pg_pae_tensors tt;
    memset(&tt, 0, sizeof tt);
    pg_pae_ckpt_tensors_add(&tt, m, prefix, m->params_mem);
    return pg_ckpt_load_prefix(s, model, tt.t, tt.n, prefix, e);
}

void pg_pae_ckpt_model_free(pg_pae_ckpt_model *lm)
{
    pg_pae_free(&lm->m);
    pg_model_info_free(&lm->info);
}

int pg_pae_ckpt_model_load(pg_store *s, const char *name, const char *weights, int batch,
                           pg_pae_ckpt_model *lm, pg_err *e)
{
    memset(lm, 0, sizeof *lm);
    int r = pg_model_find(s, name, &lm->info, e);
    if (r != 0) {
        if (r == 1)
            pg_err_prefix(e, "--model");
        return -1;
    }
    if (strcmp(lm->info.kind, "pae") != 0)
        return pg_err_fail(e, "model '%s' is a %s model, not a pae", name, lm->info.kind);
    if (lm->info.epoch == 0)
        return pg_err_fail(e, "model '%s' has no checkpoint yet (its training has not finished an "
                          "epoch)", name);
    pg_pae_config c;
    if (pg_pae_ckpt_config_parse(&c, lm->info.config_json, e) != 0)
        return pg_err_prefix(e, "model '%s'", name);
    char buf[64];
    if (pg_json_get(lm->info.config_json, "feature", lm->feature, sizeof lm->feature) != 0)
        snprintf(lm->feature, sizeof lm->feature, "velocities");
    lm->fps = pg_json_get(lm->info.config_json, "fps", buf, sizeof buf) == 0 ? atof(buf) : 30.0;
    if (pg_pae_init(&lm->m, &c, batch, e) != 0)
        return -1;
    const char *prefix = !strcmp(weights, "best") ? "best/" : "param/";
    if (pg_pae_ckpt_load_params(s, lm->info.id, &lm->m, prefix, e) != 0) {
        if (!strcmp(weights, "best") && strstr(e->msg, "has no tensor"))
            return pg_err_fail(e, "model '%s' has no best weights (it was trained without "
                              "validation); use --weights final", name);
        return -1;
    }
    if (strcmp(lm->info.status, "done") != 0)
        pg_err_warn(e, "model %s is still training (epoch %d); its latest checkpoint is used", name,
                    lm->info.epoch);
    pg_hash_hex(pg_pae_ckpt_params_hash(&lm->m), lm->hash);
    return 0;
}
