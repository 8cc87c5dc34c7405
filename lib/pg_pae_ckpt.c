/* pg_pae_ckpt: see pg_pae_ckpt.h. */
#include "pg_pae_ckpt.h"
#include "pg_hash.h"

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

void pg_pae_tensors_add(pg_pae_tensors *tt, const pg_pae *m, const char *prefix, float *base)
{
    assert(tt->n + PG_PAE_NPARAMS <= PG_PAE_TENSOR_SETS * PG_PAE_NPARAMS);
    size_t off = 0;
    for (int i = 0; i < PG_PAE_NPARAMS; i++) {
        pg_tensor *t = &tt->t[tt->n];
        snprintf(tt->names[tt->n], sizeof tt->names[tt->n], "%s%s", prefix, pg_pae_param_names[i]);
        t->name = tt->names[tt->n];
        t->data = base + off;
        t->ndim = param_shape(&m->cfg, i, t->shape);
        assert(pg_tensor_numel(t) == pg_pae_param_size(m, i));
        off += pg_pae_param_size(m, i);
        tt->n++;
    }
}

/* ---- the state blob: magic, version, then fixed little-endian fields ---- */

#define STATE_MAGIC "PGPAEST"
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

void pg_pae_state_encode(const pg_pae_train_state *s, unsigned char out[PG_PAE_STATE_BYTES])
{
    memset(out, 0, PG_PAE_STATE_BYTES);
    memcpy(out, STATE_MAGIC, 7);
    out[7] = STATE_VERSION;
    for (int i = 0; i < 4; i++)
        put_u64(out + 8 + 8 * i, s->rng.s[i]);
    put_u64(out + 40, (uint64_t)s->adam_t);
    uint64_t bits;
    memcpy(&bits, &s->best_val, sizeof bits);
    put_u64(out + 48, bits);
    put_u64(out + 56, (uint64_t)(uint32_t)s->best_epoch | (uint64_t)(uint32_t)s->bad_epochs << 32);
    put_u64(out + 64, (uint64_t)(uint32_t)s->stopped);
}

int pg_pae_state_decode(pg_pae_train_state *s, const unsigned char in[PG_PAE_STATE_BYTES],
                        pg_err *err)
{
    if (memcmp(in, STATE_MAGIC, 7) != 0)
        return pg_fail(err, "checkpoint: the trainer state is not a PAE trainer's");
    if (in[7] != STATE_VERSION)
        return pg_fail(err, "checkpoint: trainer state version %d (this build reads %d)", in[7],
                       STATE_VERSION);
    memset(s, 0, sizeof *s);
    for (int i = 0; i < 4; i++)
        s->rng.s[i] = get_u64(in + 8 + 8 * i);
    s->adam_t = (int64_t)get_u64(in + 40);
    uint64_t bits = get_u64(in + 48), eb = get_u64(in + 56);
    memcpy(&s->best_val, &bits, sizeof bits);
    s->best_epoch = (int32_t)(uint32_t)eb;
    s->bad_epochs = (int32_t)(uint32_t)(eb >> 32);
    s->stopped = (int32_t)(uint32_t)get_u64(in + 64);
    if ((s->rng.s[0] | s->rng.s[1] | s->rng.s[2] | s->rng.s[3]) == 0 || s->adam_t < 0 ||
        s->best_epoch < 0 || s->bad_epochs < 0)
        return pg_fail(err, "checkpoint: the trainer state is damaged");
    return 0;
}

/* ---- configuration ---- */

void pg_pae_config_json(const pg_pae_config *c, pg_json *j)
{
    pg_json_kv_int(j, "in_channels", c->in_channels);
    pg_json_kv_int(j, "hidden_channels", c->hidden_channels);
    pg_json_kv_int(j, "phase_channels", c->phase_channels);
    pg_json_kv_int(j, "frames", c->frames);
    pg_json_kv_int(j, "kernel", c->kernel);
    pg_json_kv_num(j, "window", c->window);
    pg_json_kv_str(j, "phase_mode", c->phase_mode == PG_PHASE_PER_CHANNEL ? "deepphase" : "reference");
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

int pg_pae_config_parse(pg_pae_config *c, const char *json, pg_err *err)
{
    pg_pae_config_default(c);
    char buf[64], *end;
    if (get_int(json, "in_channels", &c->in_channels, err) != 0 ||
        get_int(json, "hidden_channels", &c->hidden_channels, err) != 0 ||
        get_int(json, "phase_channels", &c->phase_channels, err) != 0 ||
        get_int(json, "frames", &c->frames, err) != 0 ||
        get_int(json, "kernel", &c->kernel, err) != 0)
        return -1;
    if (pg_json_get(json, "window", buf, sizeof buf) != 0)
        return pg_fail(err, "model configuration: no 'window'");
    c->window = strtod(buf, &end);
    if (*end || end == buf || !(c->window > 0) || !isfinite(c->window))
        return pg_fail(err, "model configuration: 'window' is '%s' (expected seconds > 0)", buf);
    if (pg_json_get(json, "phase_mode", buf, sizeof buf) != 0)
        return pg_fail(err, "model configuration: no 'phase_mode'");
    if (strcmp(buf, "reference") == 0)
        c->phase_mode = PG_PHASE_SHARED;
    else if (strcmp(buf, "deepphase") == 0)
        c->phase_mode = PG_PHASE_PER_CHANNEL;
    else
        return pg_fail(err, "model configuration: 'phase_mode' is '%s' (expected reference or "
                            "deepphase)", buf);
    return 0;
}

uint64_t pg_pae_params_hash(const pg_pae *m)
{
    return pg_hash64(m->params_mem, m->n_params * sizeof(float), 0x50414531u);
}
