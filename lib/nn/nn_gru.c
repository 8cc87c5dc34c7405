/* nn_gru: see nn_gru.h.
 *
 * Cache layout for a batch of B (time-major, [T][B][·]):
 *   x0                      [T][B][I] the input, transposed
 *   y_l       (l < L)       [T][B][D·H]   layer outputs
 *   gates_ld  (l < L, d < D) [T][B][3H]    W_ih x, overwritten by r, z, n
 *   hn_ld                   [T][B][H]     W_hn h + b_hn
 *   gh                      [B][3H]       the recurrent product of one step
 *   brz                     [2H]          b_ir + b_hr, b_iz + b_hz of one direction
 * Scratch: dy, dx [T][B][max(I, D·H)] (a layer's output and input
 * gradients, swapped going down), dgi [T][B][3H], dh [B][H], dgh [B][3H]. */
#include "nn/nn_gru.h"
#include "nn/nn_vmath.h"

#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static int layer_in(const nn_gru_shape *s, int l) { return l == 0 ? s->in : s->dirs * s->hid; }

size_t nn_gru_param_floats(const nn_gru_shape *s)
{
    size_t n = 0, H = (size_t)s->hid;
    for (int l = 0; l < s->layers; l++)
        n += (size_t)s->dirs * (3 * H * (size_t)layer_in(s, l) + 3 * H * H + 6 * H);
    return n;
}

size_t nn_gru_param_offset(const nn_gru_shape *s, int layer, int dir, int which, size_t *size)
{
    size_t off = 0, H = (size_t)s->hid;
    for (int l = 0; l <= layer; l++) {
        size_t NI = (size_t)layer_in(s, l);
        size_t sz[4] = {3 * H * NI, 3 * H * H, 3 * H, 3 * H};
        for (int d = 0; d < s->dirs; d++)
            for (int w = 0; w < 4; w++) {
                if (l == layer && d == dir && w == which) {
                    if (size) *size = sz[w];
                    return off;
                }
                off += sz[w];
            }
    }
    if (size) *size = 0;
    return off;
}

void nn_gru_param_name(char *buf, size_t cap, int layer, int dir, int which)
{
    static const char *const kind[4] = {"weight_ih", "weight_hh", "bias_ih", "bias_hh"};
    snprintf(buf, cap, "%s_l%d%s", kind[which & 3], layer, dir ? "_reverse" : "");
}

void nn_gru_init(float *params, const nn_gru_shape *s, nn_rng *rng)
{
    float k = (float)(1.0 / sqrt((double)s->hid));
    nn_rng_fill_uniform(rng, params, nn_gru_param_floats(s), -k, k);
}

/* Cache pointers for a batch of B. */
typedef struct gru_cache {
    float *x0, *y[PG_GRU_MAX_LAYERS], *gates[2 * PG_GRU_MAX_LAYERS], *hn[2 * PG_GRU_MAX_LAYERS];
    float *gh, *brz;
} gru_cache;

static size_t cache_layout(const nn_gru_shape *s, int B, float *mem, gru_cache *c)
{
    assert(s->layers >= 1 && s->layers <= PG_GRU_MAX_LAYERS && (s->dirs == 1 || s->dirs == 2));
    assert(s->t_out < s->steps);
    size_t TB = (size_t)s->steps * B, H = (size_t)s->hid, off = 0;
    if (c) c->x0 = mem;
    off += TB * s->in;
    for (int l = 0; l < s->layers; l++) {
        if (c) c->y[l] = mem + off;
        off += TB * s->dirs * H;
        for (int d = 0; d < s->dirs; d++) {
            if (c) c->gates[l * 2 + d] = mem + off;
            off += TB * 3 * H;
            if (c) c->hn[l * 2 + d] = mem + off;
            off += TB * H;
        }
    }
    if (c) c->gh = mem + off;
    off += (size_t)B * 3 * H;
    if (c) c->brz = mem + off;
    off += 2 * H;
    return off;
}

size_t nn_gru_cache_floats(const nn_gru_shape *s, int B) { return cache_layout(s, B, NULL, NULL); }

size_t nn_gru_scratch_floats(const nn_gru_shape *s, int B)
{
    size_t TB = (size_t)s->steps * B, H = (size_t)s->hid;
    size_t w = (size_t)(s->in > s->dirs * s->hid ? s->in : s->dirs * s->hid);
    return 2 * TB * w + TB * 3 * H + (size_t)B * H + (size_t)B * 3 * H;
}

/* Steps [t0, t1] that layer l, direction d computes. */
static void step_range(const nn_gru_shape *s, int l, int d, int *t0, int *t1)
{
    *t0 = 0;
    *t1 = s->steps - 1;
    if (l == s->layers - 1 && s->t_out >= 0) {
        if (d == 0) *t1 = s->t_out;
        else *t0 = s->t_out;
    }
}

/* One step's gates for one row, in place in g (r, z, n; see the header):
 * a = W_ih x (no bias), q = W_hh h (NULL on the first step, h = 0), brz the
 * summed r and z biases, hp the previous state (NULL: 0). NN_VLEN lanes at
 * a time through nn_vmath (libm's scalar expf was a third of the encoder's
 * time), the last few as a partial vector. */
static void gates_row(float *g, float *hc, float *h, const float *q, const float *hp,
                      const float *brz, const float *b_in, const float *b_hn, int H)
{
    int H2 = 2 * H;
    for (int j = 0; j < H2; j += NN_VLEN) {
        int n = H2 - j < NN_VLEN ? H2 - j : NN_VLEN;
        nn_vf a = nn_vload_n(g + j, n) + nn_vload_n(brz + j, n);
        if (q) a += nn_vload_n(q + j, n);
        nn_vstore_n(g + j, nn_vsigmoid(a), n);
    }
    for (int j = 0; j < H; j += NN_VLEN) {
        int n = H - j < NN_VLEN ? H - j : NN_VLEN;
        nn_vf r = nn_vload_n(g + j, n), z = nn_vload_n(g + H + j, n);
        nn_vf hj = nn_vload_n(b_hn + j, n), hprev = nn_vsplat(0.0f);
        if (q) hj += nn_vload_n(q + H2 + j, n);
        if (hp) hprev = nn_vload_n(hp + j, n);
        nn_vf nn = nn_vtanh(nn_vload_n(g + H2 + j, n) + nn_vload_n(b_in + j, n) + r * hj);
        nn_vstore_n(g + H2 + j, nn, n);
        nn_vstore_n(hc + j, hj, n);
        nn_vstore_n(h + j, (nn_vsplat(1.0f) - z) * nn + z * hprev, n);
    }
}

static void direction_forward(nn_gemm *gm, float *y, float *gates, float *hn, float *gh, float *brz,
                              const float *x, const float *w_ih, const float *w_hh,
                              const float *b_ih, const float *b_hh, const nn_gru_shape *s, int l,
                              int d, int B)
{
    int H = s->hid, H3 = 3 * H, DH = s->dirs * H, NI = layer_in(s, l), t0, t1;
    step_range(s, l, d, &t0, &t1);
    for (int j = 0; j < 2 * H; j++) brz[j] = b_ih[j] + b_hh[j];
    size_t rows = (size_t)(t1 - t0 + 1) * B;
    /* input projections of every step at once */
    nn_gemm_sgemm(gm, CblasNoTrans, CblasTrans, (int)rows, H3, NI, 1.0f,
                x + (size_t)t0 * B * NI, NI, w_ih, NI, 0.0f, gates + (size_t)t0 * B * H3, H3);
    int n = t1 - t0 + 1;
    for (int k = 0; k < n; k++) {
        int t = d == 0 ? t0 + k : t1 - k;
        int prev = k == 0 ? -1 : (d == 0 ? t - 1 : t + 1);
        const float *hp = prev >= 0 ? y + (size_t)prev * B * DH + (size_t)d * H : NULL;
        if (hp)
            nn_gemm_sgemm(gm, CblasNoTrans, CblasTrans, B, H3, H, 1.0f, hp, DH, w_hh, H,
                        0.0f, gh, H3);
        for (int b = 0; b < B; b++)
            gates_row(gates + ((size_t)t * B + b) * H3, hn + ((size_t)t * B + b) * H,
                      y + ((size_t)t * B + b) * DH + (size_t)d * H,
                      hp ? gh + (size_t)b * H3 : NULL, hp ? hp + (size_t)b * DH : NULL, brz,
                      b_ih + 2 * H, b_hh + 2 * H, H);
    }
}

void nn_gru_forward(nn_gemm *gm, float *out, float *cache, const float *inp, const float *params,
                    const nn_gru_shape *s, int B)
{
    gru_cache c;
    cache_layout(s, B, cache, &c);
    int T = s->steps, NI = s->in, H = s->hid, DH = s->dirs * H;
    for (int b = 0; b < B; b++)
        for (int t = 0; t < T; t++)
            memcpy(c.x0 + ((size_t)t * B + b) * NI, inp + ((size_t)b * T + t) * NI,
                   sizeof(float) * (size_t)NI);
    for (int l = 0; l < s->layers; l++) {
        const float *x = l == 0 ? c.x0 : c.y[l - 1];
        for (int d = 0; d < s->dirs; d++) {
            const float *w_ih = params + nn_gru_param_offset(s, l, d, PG_GRU_W_IH, NULL);
            const float *w_hh = params + nn_gru_param_offset(s, l, d, PG_GRU_W_HH, NULL);
            const float *b_ih = params + nn_gru_param_offset(s, l, d, PG_GRU_B_IH, NULL);
            const float *b_hh = params + nn_gru_param_offset(s, l, d, PG_GRU_B_HH, NULL);
            direction_forward(gm, c.y[l], c.gates[l * 2 + d], c.hn[l * 2 + d], c.gh, c.brz, x, w_ih, w_hh,
                              b_ih, b_hh, s, l, d, B);
        }
    }
    const float *y = c.y[s->layers - 1];
    if (s->t_out >= 0) {
        memcpy(out, y + (size_t)s->t_out * B * DH, sizeof(float) * (size_t)B * DH);
        return;
    }
    for (int b = 0; b < B; b++)
        for (int t = 0; t < T; t++)
            memcpy(out + ((size_t)b * T + t) * DH, y + ((size_t)t * B + b) * DH,
                   sizeof(float) * (size_t)DH);
}

/* Back through time for one direction: dy [T][B][D·H] is the layer output's
 * gradient; dx [T][B][I] (NULL: none) gets the input's. */
static void direction_backward(nn_gemm *gm, float *dx, float *dw_ih, float *dw_hh, float *db_ih,
                               float *db_hh, float *dgi, float *dh, float *dgh, const float *dy,
                               const float *y, const float *gates, const float *hn,
                               const float *x, const float *w_ih, const float *w_hh,
                               const nn_gru_shape *s, int l, int d, int B)
{
    int H = s->hid, H3 = 3 * H, DH = s->dirs * H, NI = layer_in(s, l), t0, t1;
    step_range(s, l, d, &t0, &t1);
    int n = t1 - t0 + 1;
    memset(dh, 0, sizeof(float) * (size_t)B * H);
    for (int k = n - 1; k >= 0; k--) {
        int t = d == 0 ? t0 + k : t1 - k;
        int prev = k == 0 ? -1 : (d == 0 ? t - 1 : t + 1);
        const float *hp = prev >= 0 ? y + (size_t)prev * B * DH + (size_t)d * H : NULL;
        for (int b = 0; b < B; b++) {
            const float *g = gates + ((size_t)t * B + b) * H3;
            const float *hc = hn + ((size_t)t * B + b) * H;
            const float *gy = dy + ((size_t)t * B + b) * DH + (size_t)d * H;
            const float *hpb = hp ? hp + (size_t)b * DH : NULL;
            float *gi = dgi + ((size_t)t * B + b) * H3, *gh = dgh + (size_t)b * H3;
            float *dhb = dh + (size_t)b * H;
            for (int j = 0; j < H; j++) {
                float r = g[j], z = g[H + j], nn = g[2 * H + j];
                float dht = dhb[j] + gy[j], hprev = hpb ? hpb[j] : 0.0f;
                float dan = dht * (1.0f - z) * (1.0f - nn * nn);
                float daz = dht * (hprev - nn) * z * (1.0f - z);
                float dar = dan * hc[j] * r * (1.0f - r);
                gi[j] = gh[j] = dar;
                gi[H + j] = gh[H + j] = daz;
                gi[2 * H + j] = dan;
                gh[2 * H + j] = dan * r;
                dhb[j] = dht * z;
            }
        }
        for (int b = 0; b < B; b++) {
            const float *gh = dgh + (size_t)b * H3;
            for (int j = 0; j < H3; j++) db_hh[j] += gh[j];
        }
        if (hp) {
            nn_gemm_sgemm(gm, CblasNoTrans, CblasNoTrans, B, H, H3, 1.0f, dgh, H3, w_hh,
                        H, 1.0f, dh, H);
            nn_gemm_sgemm(gm, CblasTrans, CblasNoTrans, H3, H, B, 1.0f, dgh, H3, hp, DH,
                        1.0f, dw_hh, H);
        }
    }
    size_t rows = (size_t)n * B, r0 = (size_t)t0 * B;
    const float *g = dgi + r0 * H3;
    if (dx)
        nn_gemm_sgemm(gm, CblasNoTrans, CblasNoTrans, (int)rows, NI, H3, 1.0f, g, H3,
                    w_ih, NI, 1.0f, dx + r0 * NI, NI);
    nn_gemm_sgemm(gm, CblasTrans, CblasNoTrans, H3, NI, (int)rows, 1.0f, g, H3,
                x + r0 * NI, NI, 1.0f, dw_ih, NI);
    for (size_t r = 0; r < rows; r++)
        for (int j = 0; j < H3; j++) db_ih[j] += g[r * H3 + j];
}

void nn_gru_backward(nn_gemm *gm, float *dinp, float *dparams, float *scratch, const float *dout,
                     const float *cache, const float *params, const nn_gru_shape *s, int B)
{
    gru_cache c;
    cache_layout(s, B, (float *)cache, &c);
    int T = s->steps, NI = s->in, H = s->hid, DH = s->dirs * H;
    size_t TB = (size_t)T * B, w = (size_t)(NI > DH ? NI : DH);
    float *dy = scratch, *dx = dy + TB * w, *dgi = dx + TB * w;
    float *dh = dgi + TB * 3 * H, *dgh = dh + (size_t)B * H;
    /* the last layer's output gradient, time-major */
    if (s->t_out >= 0) {
        memset(dy, 0, sizeof(float) * TB * DH);
        memcpy(dy + (size_t)s->t_out * B * DH, dout, sizeof(float) * (size_t)B * DH);
    } else {
        for (int b = 0; b < B; b++)
            for (int t = 0; t < T; t++)
                memcpy(dy + ((size_t)t * B + b) * DH, dout + ((size_t)b * T + t) * DH,
                       sizeof(float) * (size_t)DH);
    }
    for (int l = s->layers - 1; l >= 0; l--) {
        int Il = layer_in(s, l);
        int want_dx = l > 0 || dinp;
        if (want_dx) memset(dx, 0, sizeof(float) * TB * Il);
        const float *x = l == 0 ? c.x0 : c.y[l - 1];
        for (int d = 0; d < s->dirs; d++) {
            size_t o_wih = nn_gru_param_offset(s, l, d, PG_GRU_W_IH, NULL);
            size_t o_whh = nn_gru_param_offset(s, l, d, PG_GRU_W_HH, NULL);
            size_t o_bih = nn_gru_param_offset(s, l, d, PG_GRU_B_IH, NULL);
            size_t o_bhh = nn_gru_param_offset(s, l, d, PG_GRU_B_HH, NULL);
            direction_backward(gm, want_dx ? dx : NULL, dparams + o_wih, dparams + o_whh,
                               dparams + o_bih, dparams + o_bhh, dgi, dh, dgh, dy, c.y[l],
                               c.gates[l * 2 + d], c.hn[l * 2 + d], x, params + o_wih,
                               params + o_whh, s, l, d, B);
        }
        float *t = dy;
        dy = dx;
        dx = t;
    }
    if (!dinp) return;
    /* dy now holds the input's gradient, time-major */
    for (int b = 0; b < B; b++)
        for (int t = 0; t < T; t++) {
            float *gi = dinp + ((size_t)b * T + t) * NI;
            const float *src = dy + ((size_t)t * B + b) * NI;
            for (int j = 0; j < NI; j++) gi[j] += src[j];
        }
}
