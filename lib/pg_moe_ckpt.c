/* pg_moe_ckpt: see pg_moe_ckpt.h. */
#include "pg_moe_ckpt.h"
#include "pg_hash.h"

#include <assert.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void add(pg_moe_tensors *tt, const char *prefix, const char *name, float *data, size_t n)
{
    assert(tt->n < PG_MOE_TENSORS_MAX);
    pg_tensor *t = &tt->t[tt->n];
    snprintf(tt->names[tt->n], sizeof tt->names[tt->n], "%s%s", prefix, name);
    t->name = tt->names[tt->n];
    t->data = data;
    t->ndim = 1;
    t->shape[0] = n;
    tt->n++;
}

void pg_moe_tensors_add_params(pg_moe_tensors *tt, const pg_moe *m, const char *prefix,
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

void pg_moe_tensors_add_stats(pg_moe_tensors *tt, pg_moe *m)
{
    for (int i = 0; i < PG_MOE_NSTATS; i++)
        add(tt, "stats/", pg_moe_stat_names[i], pg_moe_stat(m, i), pg_moe_stat_size(m, i));
}

void pg_moe_tensors_add_norm(pg_moe_tensors *tt, pg_moe_norm *n)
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

static void put_u64(unsigned char *p, uint64_t v)
{
    for (int i = 0; i < 8; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

static uint64_t get_u64(const unsigned char *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++)
        v |= (uint64_t)p[i] << (8 * i);
    return v;
}

void pg_moe_state_encode(const pg_moe_train_state *s, unsigned char out[PG_MOE_STATE_BYTES])
{
    memset(out, 0, PG_MOE_STATE_BYTES);
    memcpy(out, STATE_MAGIC, 7);
    out[7] = STATE_VERSION;
    for (int i = 0; i < 4; i++)
        put_u64(out + 8 + 8 * i, s->rng.s[i]);
    put_u64(out + 40, (uint64_t)s->adam_t);
    uint64_t bits;
    memcpy(&bits, &s->best_val, sizeof bits);
    put_u64(out + 48, bits);
    put_u64(out + 56, (uint64_t)(uint32_t)s->best_epoch);
}

int pg_moe_state_decode(pg_moe_train_state *s, const unsigned char in[PG_MOE_STATE_BYTES],
                        pg_err *err)
{
    if (memcmp(in, STATE_MAGIC, 7) != 0)
        return pg_fail(err, "checkpoint: the trainer state is not a motion generator trainer's");
    if (in[7] != STATE_VERSION)
        return pg_fail(err, "checkpoint: trainer state version %d (this build reads %d)", in[7],
                       STATE_VERSION);
    memset(s, 0, sizeof *s);
    for (int i = 0; i < 4; i++)
        s->rng.s[i] = get_u64(in + 8 + 8 * i);
    s->adam_t = (int64_t)get_u64(in + 40);
    uint64_t bits = get_u64(in + 48);
    memcpy(&s->best_val, &bits, sizeof bits);
    s->best_epoch = (int32_t)(uint32_t)get_u64(in + 56);
    if ((s->rng.s[0] | s->rng.s[1] | s->rng.s[2] | s->rng.s[3]) == 0 || s->adam_t < 0 ||
        s->best_epoch < 0)
        return pg_fail(err, "checkpoint: the trainer state is damaged");
    return 0;
}

/* ---- configuration ---- */

void pg_moe_config_json(const pg_moe_config *c, pg_json *j)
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

static int get_int(const char *json, const char *key, int *v, pg_err *err)
{
    char buf[64], *end;
    if (pg_json_get(json, key, buf, sizeof buf) != 0)
        return pg_fail(err, "model configuration: no '%s'", key);
    errno = 0;
    long x = strtol(buf, &end, 10);
    if (*end || end == buf || errno || x < 1 || x > 1000000)
        return pg_fail(err, "model configuration: '%s' is '%s' (expected a positive integer)", key,
                       buf);
    *v = (int)x;
    return 0;
}

static int get_prob(const char *json, const char *key, float *v, pg_err *err)
{
    char buf[64], *end;
    if (pg_json_get(json, key, buf, sizeof buf) != 0)
        return pg_fail(err, "model configuration: no '%s'", key);
    errno = 0;
    double x = strtod(buf, &end);
    if (*end || end == buf || errno || !(x >= 0 && x < 1))
        return pg_fail(err, "model configuration: '%s' is '%s' (expected 0 <= p < 1)", key, buf);
    *v = (float)x;
    return 0;
}

int pg_moe_config_parse(pg_moe_config *c, const char *json, pg_err *err)
{
    memset(c, 0, sizeof *c);
    struct { const char *k; int *v; } ints[] = {
        {"state", &c->state}, {"control", &c->control}, {"window", &c->window},
        {"enc_width", &c->enc_width}, {"gru_layers", &c->gru_layers}, {"xc", &c->xc},
        {"gating_in", &c->gating_in}, {"gating_hidden", &c->gating_hidden},
        {"experts", &c->experts}, {"hidden", &c->hidden}, {"output", &c->output}};
    for (size_t i = 0; i < sizeof ints / sizeof ints[0]; i++)
        if (get_int(json, ints[i].k, ints[i].v, err) != 0)
            return -1;
    if (get_prob(json, "enc_dropout", &c->enc_dropout, err) != 0 ||
        get_prob(json, "dropout", &c->dropout, err) != 0)
        return -1;
    return 0;
}

uint64_t pg_moe_params_hash(const pg_moe *m)
{
    uint64_t h = pg_hash64(m->params_mem, m->n_params * sizeof(float), 0x6d6f65706172ull);
    return pg_hash64(m->stats_mem, m->n_stats * sizeof(float), h);
}
