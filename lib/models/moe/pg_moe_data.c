/* pg_moe_data: see pg_moe_data.h. */
#include "models/moe/pg_moe_data.h"
#include "models/moe/pg_moe.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int pg_moe_data_phase_offset(int k)
{
    /* numpy.linspace(-pad, pad, n, dtype=int): start + k * step, truncated */
    double step = 2.0 * PG_MOE_PHASE_PAD / (PG_MOE_PHASE_SAMPLES - 1);
    return (int)(-PG_MOE_PHASE_PAD + k * step);
}

int pg_moe_data_parse_list(char names[][PG_MOE_NAME_MAX], int *n, const char *list, const char *what,
                      pg_err *err)
{
    *n = 0;
    const char *p = list;
    for (;;) {
        const char *q = strchr(p, ',');
        size_t len = q ? (size_t)(q - p) : strlen(p);
        if (len == 0)
            return pg_err_fail(err, "%s: expected a comma-separated list of feature names, got '%s'",
                           what, list);
        if (len >= PG_MOE_NAME_MAX)
            return pg_err_fail(err, "%s: feature name too long in '%s' (at most %d characters)",
                           what, list, PG_MOE_NAME_MAX - 1);
        if (*n == PG_MOE_MAX_FEATURES)
            return pg_err_fail(err, "%s: at most %d features, got '%s'", what, PG_MOE_MAX_FEATURES,
                           list);
        memcpy(names[*n], p, len);
        names[*n][len] = 0;
        for (int k = 0; k < *n; k++)
            if (!strcmp(names[k], names[*n]))
                return pg_err_fail(err, "%s: feature '%s' listed twice", what, names[k]);
        (*n)++;
        if (!q)
            return 0;
        p = q + 1;
    }
}

void pg_moe_data_clip_free(pg_moe_clip *c)
{
    free(c->state);
    free(c->control);
    free(c->phase);
    free(c->phase_vel);
    c->state = c->control = c->phase = c->phase_vel = NULL;
    c->frames = c->crows = 0;
}

/* ---------------------------------------------------------------- norm */

int pg_moe_data_norm_init(pg_moe_norm *n, int S, int P, pg_err *err)
{
    memset(n, 0, sizeof *n);
    n->S = S;
    n->P = P;
    size_t total = 2 * (size_t)S + 4 * (size_t)P;
    n->mem = malloc((total ? total : 1) * sizeof(float));
    if (!n->mem)
        return pg_err_fail(err, "out of memory");
    n->state_mean = n->mem;
    n->state_std = n->state_mean + S;
    n->phase_mean = n->state_std + S;
    n->phase_std = n->phase_mean + P;
    n->vel_mean = n->phase_std + P;
    n->vel_std = n->vel_mean + P;
    for (int i = 0; i < S; i++)
        n->state_mean[i] = 0, n->state_std[i] = 1;
    for (int i = 0; i < P; i++)
        n->phase_mean[i] = n->vel_mean[i] = 0, n->phase_std[i] = n->vel_std[i] = 1;
    return 0;
}

void pg_moe_data_norm_free(pg_moe_norm *n)
{
    free(n->mem);
    memset(n, 0, sizeof *n);
}

/* Two passes in double over the `which` matrix of every clip. */
static void column_stats(const pg_moe_clip *clips, size_t nclips, int which, int C, float *mean,
                         float *std)
{
    double *acc = calloc((size_t)C * 2 + 1, sizeof *acc);
    if (!acc)
        return; /* keeps 0 / 1 */
    double *m = acc, *v = acc + C;
    size_t N = 0;
    for (int pass = 0; pass < 2; pass++) {
        for (size_t k = 0; k < nclips; k++) {
            const pg_moe_clip *c = &clips[k];
            const float *x = which == 0 ? c->state : which == 1 ? c->phase : c->phase_vel;
            for (size_t t = 0; t < c->frames; t++)
                for (int j = 0; j < C; j++) {
                    double d = x[t * (size_t)C + (size_t)j];
                    if (pass == 0)
                        m[j] += d;
                    else
                        v[j] += (d - m[j]) * (d - m[j]);
                }
            if (pass == 0)
                N += c->frames;
        }
        if (N == 0)
            break;
        if (pass == 0)
            for (int j = 0; j < C; j++)
                m[j] /= (double)N;
    }
    for (int j = 0; j < C && N > 0; j++) {
        double s = sqrt(v[j] / (double)N);
        mean[j] = (float)m[j];
        std[j] = s < PG_MOE_STD_EPS ? 1.0f : (float)s;
    }
    free(acc);
}

void pg_moe_data_norm_compute(pg_moe_norm *n, const pg_moe_clip *clips, size_t nclips)
{
    column_stats(clips, nclips, 0, n->S, n->state_mean, n->state_std);
    column_stats(clips, nclips, 1, n->P, n->phase_mean, n->phase_std);
    column_stats(clips, nclips, 2, n->P, n->vel_mean, n->vel_std);
}

static void normalise(float *x, size_t rows, int C, const float *mean, const float *std)
{
    for (size_t t = 0; t < rows; t++)
        for (int j = 0; j < C; j++) {
            float *p = x + t * (size_t)C + (size_t)j;
            *p = (*p - mean[j]) / std[j];
        }
}

void pg_moe_data_norm_apply(const pg_moe_norm *n, pg_moe_clip *c)
{
    if (c->state)
        normalise(c->state, c->frames, n->S, n->state_mean, n->state_std);
    if (c->phase)
        normalise(c->phase, c->frames, n->P, n->phase_mean, n->phase_std);
    if (c->phase_vel)
        normalise(c->phase_vel, c->frames, n->P, n->vel_mean, n->vel_std);
}

void pg_moe_data_norm_denorm_state(const pg_moe_norm *n, double *x, size_t rows)
{
    for (size_t t = 0; t < rows; t++)
        for (int k = 0; k < n->S; k++) {
            double *p = x + t * (size_t)n->S + (size_t)k;
            *p = *p * n->state_std[k] + n->state_mean[k];
        }
}

/* ----------------------------------------------------------------- sets */

void pg_moe_data_set_init(pg_moe_set *d, int include_last)
{
    memset(d, 0, sizeof *d);
    d->include_last = include_last;
}

void pg_moe_data_set_free(pg_moe_set *d)
{
    for (size_t i = 0; i < d->nclips; i++)
        pg_moe_data_clip_free(&d->clips[i]);
    free(d->clips);
    free(d->first);
    memset(d, 0, sizeof *d);
}

int pg_moe_data_set_add(pg_moe_set *d, pg_moe_clip *c, pg_err *err)
{
    if (!c->state || c->frames == 0)
        return pg_err_fail(err, "clip %s has no motion to train on", c->name);
    size_t n = d->include_last ? c->frames : c->frames - 1;
    if (n == 0)
        return pg_err_fail(err, "clip %s has a single frame: no sample (its last frame has no next "
                            "state)", c->name);
    if (d->nclips == 0) {
        d->S = c->S, d->Cc = c->Cc, d->P = c->P;
    } else if (c->S != d->S || c->Cc != d->Cc || c->P != d->P) {
        return pg_err_fail(err, "clip %s has %d state, %d control and %d phase columns; clip %s has "
                            "%d, %d and %d", c->name, c->S, c->Cc, c->P, d->clips[0].name, d->S,
                       d->Cc, d->P);
    }
    if (d->nclips == d->cap) {
        size_t cap = d->cap ? 2 * d->cap : 16;
        pg_moe_clip *nc = realloc(d->clips, cap * sizeof *nc);
        if (!nc)
            return pg_err_fail(err, "out of memory");
        d->clips = nc;
        size_t *nf = realloc(d->first, (cap + 1) * sizeof *nf);
        if (!nf)
            return pg_err_fail(err, "out of memory");
        d->first = nf;
        d->cap = cap;
    }
    if (d->nclips == 0)
        d->first[0] = 0;
    d->clips[d->nclips] = *c;
    d->first[d->nclips + 1] = d->first[d->nclips] + n;
    d->nclips++;
    memset(c, 0, sizeof *c);
    return 0;
}

static void locate(const pg_moe_set *d, size_t i, size_t *clip, size_t *frame)
{
    size_t lo = 0, hi = d->nclips; /* first[lo] <= i < first[hi] */
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (d->first[mid] <= i)
            lo = mid;
        else
            hi = mid;
    }
    *clip = lo;
    *frame = i - d->first[lo];
}

void pg_moe_data_phase_window(float *out, const float *ph, size_t T, int P, long i)
{
    for (int k = 0; k < PG_MOE_PHASE_SAMPLES; k++) {
        long f = i + pg_moe_data_phase_offset(k);
        float *o = out + (size_t)k * (size_t)P;
        if (f < 0 || f >= (long)T)
            memset(o, 0, (size_t)P * sizeof(float));
        else
            memcpy(o, ph + (size_t)f * (size_t)P, (size_t)P * sizeof(float));
    }
}

void pg_moe_data_set_batch(const pg_moe_set *d, const size_t *idx, size_t B, float *state,
                      float *control, float *phase, float *target)
{
    size_t S = (size_t)d->S, Cc = (size_t)d->Cc, P = (size_t)d->P;
    size_t GI = PG_MOE_PHASE_SAMPLES * P, OUT = S + PG_MOE_FUTURES * 2 * P;
    for (size_t b = 0; b < B; b++) {
        size_t ci, i;
        locate(d, idx[b], &ci, &i);
        const pg_moe_clip *c = &d->clips[ci];
        memcpy(state + b * S, c->state + i * S, S * sizeof(float));
        pg_moe_control_window(control + b * PG_MOE_WINDOW * Cc, c->control, (int)c->crows,
                              (int)Cc, PG_MOE_WINDOW, (int)i);
        pg_moe_data_phase_window(phase + b * GI, c->phase, c->frames, (int)P, (long)i);
        if (!target)
            continue;
        float *t = target + b * OUT;
        if (i + 1 < c->frames)
            memcpy(t, c->state + (i + 1) * S, S * sizeof(float));
        else
            memset(t, 0, S * sizeof(float));
        for (int m = 0; m < PG_MOE_FUTURES; m++) {
            size_t f = i + 1 + (size_t)pg_moe_data_phase_offset(PG_MOE_PHASE_SAMPLES / 2 + m);
            float *o = t + S + (size_t)m * 2 * P;
            if (f < c->frames) {
                memcpy(o, c->phase + f * P, P * sizeof(float));
                memcpy(o + P, c->phase_vel + f * P, P * sizeof(float));
            } else {
                memset(o, 0, 2 * P * sizeof(float));
            }
        }
    }
}
