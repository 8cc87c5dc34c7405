/* pg_moe_ckpt: see pg_moe_ckpt.h. */
#include "store/pg_moe_ckpt.h"
#include "util/pg_hash.h"

#include <assert.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void add(pg_moe_tensors *tt, const char *prefix, const char *name, float *data, size_t n)
{
    pg_tensor *t = pg_ckpt_tensor_push(tt->t, tt->names[0], sizeof tt->names[0], &tt->n,
                                  PG_MOE_TENSORS_MAX, prefix, name);
    t->data = data;
    t->ndim = 1;
    t->shape[0] = n;
}

void pg_moe_ckpt_tensors_add_params(pg_moe_tensors *tt, const pg_moe *m, const char *prefix,
                               float *base)
{
    size_t off = 0;
    for (int i = 0; i < PG_MOE_NPARAMS; i++) {
        size_t n = pg_moe_param_size(m, i);
        add(tt, prefix, pg_moe_param_names[i], base + off, n);
        off += n;
    }
    assert(off == m->n_params);
}

void pg_moe_ckpt_tensors_add_stats(pg_moe_tensors *tt, pg_moe *m)
{
    for (int i = 0; i < PG_MOE_NSTATS; i++)
        add(tt, "stats/", pg_moe_stat_names[i], pg_moe_stat(m, i), pg_moe_stat_size(m, i));
}

void pg_moe_ckpt_tensors_add_norm(pg_moe_tensors *tt, pg_moe_norm *n)
{
    add(tt, "norm/", "state_mean", n->state_mean, (size_t)n->S);
    add(tt, "norm/", "state_std", n->state_std, (size_t)n->S);
    add(tt, "norm/", "phase_mean", n->phase_mean, (size_t)n->P);
    add(tt, "norm/", "phase_std", n->phase_std, (size_t)n->P);
    add(tt, "norm/", "phase_vel_mean", n->vel_mean, (size_t)n->P);
    add(tt, "norm/", "phase_vel_std", n->vel_std, (size_t)n->P);
}

/* ---- the state blob: magic, version, fixed little-endian fields ---- */

#define STATE_MAGIC "PGMOEST"
#define STATE_VERSION 1

void pg_moe_ckpt_state_encode(const pg_moe_train_state *s, unsigned char out[PG_MOE_STATE_BYTES])
{
    memset(out, 0, PG_MOE_STATE_BYTES);
    pg_ckpt_state_head h = {{s->rng.s[0], s->rng.s[1], s->rng.s[2], s->rng.s[3]}, s->adam_t,
                            s->best_val, s->best_epoch, 0};
    pg_ckpt_state_head_put(out, STATE_MAGIC, STATE_VERSION, &h);
}

int pg_moe_ckpt_state_decode(pg_moe_train_state *s, const unsigned char in[PG_MOE_STATE_BYTES],
                        pg_err *err)
{
    pg_ckpt_state_head h;
    if (pg_ckpt_state_head_get(in, STATE_MAGIC, STATE_VERSION, "motion generator", &h, err) != 0)
        return -1;
    memset(s, 0, sizeof *s);
    memcpy(s->rng.s, h.rng, sizeof h.rng);
    s->adam_t = h.adam_t;
    s->best_val = h.best_val;
    s->best_epoch = h.best_epoch;
    return 0;
}

/* ---- configuration ---- */

void pg_moe_ckpt_config_json(const pg_moe_config *c, pg_json *j)
{
    pg_json_kv_int(j, "state", c->state);
    pg_json_kv_int(j, "control", c->control);
    pg_json_kv_int(j, "window", c->window);
    pg_json_kv_int(j, "enc_width", c->enc_width);
    pg_json_kv_int(j, "gru_layers", c->gru_layers);
    pg_json_kv_int(j, "xc", c->xc);
    pg_json_kv_int(j, "gating_in", c->gating_in);
    pg_json_kv_int(j, "gating_hidden", c->gating_hidden);
    pg_json_kv_int(j, "experts", c->experts);
    pg_json_kv_int(j, "hidden", c->hidden);
    pg_json_kv_int(j, "output", c->output);
    pg_json_kv_num(j, "enc_dropout", c->enc_dropout);
    pg_json_kv_num(j, "dropout", c->dropout);
}

static int get_prob(const char *json, const char *key, float *v, pg_err *err)
{
    char buf[64], *end;
    if (pg_json_get(json, key, buf, sizeof buf) != 0)
        return pg_err_fail(err, "model configuration: no '%s'", key);
    errno = 0;
    double x = strtod(buf, &end);
    if (*end || end == buf || errno || !(x >= 0 && x < 1))
        return pg_err_fail(err, "model configuration: '%s' is '%s' (expected 0 <= p < 1)", key, buf);
    *v = (float)x;
    return 0;
}

int pg_moe_ckpt_config_parse(pg_moe_config *c, const char *json, pg_err *err)
{
    memset(c, 0, sizeof *c);
    struct { const char *k; int *v; } ints[] = {
        {"state", &c->state}, {"control", &c->control}, {"window", &c->window},
        {"enc_width", &c->enc_width}, {"gru_layers", &c->gru_layers}, {"xc", &c->xc},
        {"gating_in", &c->gating_in}, {"gating_hidden", &c->gating_hidden},
        {"experts", &c->experts}, {"hidden", &c->hidden}, {"output", &c->output}};
    for (size_t i = 0; i < sizeof ints / sizeof ints[0]; i++)
        if (pg_model_config_int(json, ints[i].k, ints[i].v, err) != 0)
            return -1;
    if (get_prob(json, "enc_dropout", &c->enc_dropout, err) != 0 ||
        get_prob(json, "dropout", &c->dropout, err) != 0)
        return -1;
    return 0;
}

int pg_moe_ckpt_model_load(pg_moe *m, pg_moe_norm *norm, pg_store *s, const pg_model_info *info,
                           int batch, pg_err *err)
{
    pg_moe_config c;
    if (pg_moe_ckpt_config_parse(&c, info->config_json, err) != 0)
        return pg_err_prefix(err, "model '%s'", info->name);
    int P = (c.output - c.state) / (2 * PG_MOE_FUTURES);
    if (P <= 0 || c.gating_in != PG_MOE_PHASE_SAMPLES * P)
        return pg_err_fail(err, "model '%s': %d outputs and %d gating inputs do not fit %d phase "
                           "channels", info->name, c.output, c.gating_in, P);
    if (pg_moe_init(m, &c, batch, err) != 0 || pg_moe_data_norm_init(norm, c.state, P, err) != 0)
        return -1;
    pg_moe_tensors tt;
    memset(&tt, 0, sizeof tt);
    pg_moe_ckpt_tensors_add_params(&tt, m, "param/", m->params_mem);
    pg_moe_ckpt_tensors_add_stats(&tt, m);
    pg_moe_ckpt_tensors_add_norm(&tt, norm);
    if (pg_ckpt_load(s, info->id, tt.t, tt.n, NULL, 0, err) != 0)
        return pg_err_prefix(err, "model '%s'", info->name);
    return 0;
}

int pg_moe_ckpt_load_weights(pg_moe *m, pg_moe_norm *norm, pg_store *s, int64_t id, pg_err *err)
{
    pg_moe_tensors tt;
    memset(&tt, 0, sizeof tt);
    pg_moe_ckpt_tensors_add_params(&tt, m, "param/", m->params_mem);
    pg_moe_ckpt_tensors_add_stats(&tt, m);
    pg_moe_ckpt_tensors_add_norm(&tt, norm);
    if (pg_ckpt_load_prefix(s, id, tt.t, tt.n, "param/", err) != 0 ||
        pg_ckpt_load_prefix(s, id, tt.t, tt.n, "stats/", err) != 0 ||
        pg_ckpt_load_prefix(s, id, tt.t, tt.n, "norm/", err) != 0)
        return -1;
    return 0;
}

uint64_t pg_moe_ckpt_params_hash(const pg_moe *m)
{
    uint64_t h = pg_hash64(m->params_mem, m->n_params * sizeof(float), 0x6d6f65706172ull);
    return pg_hash64(m->stats_mem, m->n_stats * sizeof(float), h);
}
