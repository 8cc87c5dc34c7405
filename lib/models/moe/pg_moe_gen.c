/* pg_moe_gen: see pg_moe_gen.h. */
#include "models/moe/pg_moe_gen.h"

#include <stdlib.h>
#include <string.h>

int pg_moe_generate(pg_moe *m, const pg_moe_norm *norm, pg_moe_gen_clip *clips, size_t n,
                    double lambda, pg_err *err)
{
    const pg_moe_config *c = &m->cfg;
    size_t S = (size_t)c->state, XC = (size_t)c->xc, GI = (size_t)c->gating_in;
    size_t OUT = (size_t)c->output, P = (size_t)norm->P, pad = PG_MOE_PHASE_PAD;
    if (n == 0 || n > (size_t)m->batch_max)
        return pg_err_fail(err, "%zu clips at once: expected 1..%d", n, m->batch_max);
    if (GI != PG_MOE_PHASE_SAMPLES * P || OUT != S + PG_MOE_FUTURES * 2 * P ||
        (size_t)norm->S != S)
        return pg_err_fail(err, "the model's sizes (state %zu, gating %zu, output %zu) do not fit "
                            "%zu phase channels", S, GI, OUT, P);
    float **xcs = calloc(n, sizeof *xcs), **tracks = calloc(n, sizeof *tracks);
    float *state = malloc(n * S * sizeof(float)), *xc = malloc(n * XC * sizeof(float));
    float *ph = malloc(n * GI * sizeof(float)), *out = malloc(n * OUT * sizeof(float));
    size_t *which = malloc(n * sizeof *which), maxT = 0;
    int rc = -1;
    if (!xcs || !tracks || !state || !xc || !ph || !out || !which)
        goto oom;
    for (size_t k = 0; k < n; k++) {
        size_t T = clips[k].T;
        maxT = T > maxT ? T : maxT;
        xcs[k] = malloc((T ? T : 1) * XC * sizeof(float));
        tracks[k] = calloc((T + pad + 1) * P, sizeof(float));
        if (!xcs[k] || !tracks[k])
            goto oom;
        pg_moe_encode_clip(m, xcs[k], clips[k].control, (int)T);
    }
    const float *pm = norm->phase_mean, *ps = norm->phase_std;
    const float *vm = norm->vel_mean, *vs = norm->vel_std;
    int mid = PG_MOE_PHASE_SAMPLES / 2;
    for (size_t i = 0; i < maxT; i++) {
        size_t B = 0;
        for (size_t k = 0; k < n; k++) {
            const pg_moe_gen_clip *g = &clips[k];
            if (i >= g->T)
                continue;
            if (i > 0)
                memcpy(state + B * S, g->poses + (i - 1) * S, S * sizeof(float));
            else
                memset(state + B * S, 0, S * sizeof(float));
            memcpy(xc + B * XC, xcs[k] + i * XC, XC * sizeof(float));
            pg_moe_data_phase_window(ph + B * GI, tracks[k], g->T + pad + 1, (int)P, (long)i);
            which[B++] = k;
        }
        pg_moe_predict(m, out, state, xc, ph, (int)B);
        for (size_t b = 0; b < B; b++) {
            size_t k = which[b];
            const float *o = out + b * OUT;
            memcpy(clips[k].poses + i * S, o, S * sizeof(float));
            for (int f = 0; f < PG_MOE_FUTURES; f++) {
                const float *th = o + S + (size_t)f * 2 * P, *dv = th + P;
                const float *prev = ph + b * GI + (size_t)(mid + f) * P; /* Θ(i + 5f) */
                float *dst = tracks[k] + (i + 1 + (size_t)pg_moe_data_phase_offset(mid + f)) * P;
                for (size_t p = 0; p < P; p++) {
                    double theta = (double)th[p] * ps[p] + pm[p];
                    double delta = (double)dv[p] * vs[p] + vm[p];
                    double before = (double)prev[p] * ps[p] + pm[p];
                    double v = lambda * theta + (1.0 - lambda) * (before + delta);
                    dst[p] = (float)((v - pm[p]) / ps[p]);
                }
            }
        }
    }
    rc = 0;
    goto out;
oom:
    pg_err_fail(err, "out of memory generating %zu clips", n);
out:
    for (size_t k = 0; k < n && xcs && tracks; k++)
        free(xcs[k]), free(tracks[k]);
    free(xcs), free(tracks), free(state), free(xc), free(ph), free(out), free(which);
    return rc;
}
