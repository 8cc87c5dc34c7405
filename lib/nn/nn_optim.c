/* nn_optim: see nn_optim.h. Step scalars are computed in double (Python
 * floats in the reference), element updates in float. */
#include "nn/nn_optim.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int nn_optim_adam_init(nn_optim_adam *a, size_t n, pg_err *err)
{
    memset(a, 0, sizeof *a);
    a->m = calloc(n ? n : 1, sizeof(float));
    a->v = calloc(n ? n : 1, sizeof(float));
    if (!a->m || !a->v) {
        nn_optim_adam_free(a);
        return pg_err_fail(err, "adam: out of memory for %zu parameters", n);
    }
    a->n = n;
    a->beta1 = 0.9f;
    a->beta2 = 0.999f;
    a->eps = 1e-8f;
    return 0;
}

void nn_optim_adam_free(nn_optim_adam *a)
{
    free(a->m);
    free(a->v);
    memset(a, 0, sizeof *a);
}

void nn_optim_adam_step(nn_optim_adam *a, float *params, const float *grads, float lr)
{
    a->t++;
    float b1 = a->beta1, b2 = a->beta2;
    double bc1 = 1.0 - pow(b1, (double)a->t), bc2 = 1.0 - pow(b2, (double)a->t);
    float step = (float)(lr / bc1), bc2s = (float)sqrt(bc2);
    for (size_t i = 0; i < a->n; i++) {
        float g = grads[i];
        a->m[i] = b1 * a->m[i] + (1.0f - b1) * g;
        a->v[i] = b2 * a->v[i] + (1.0f - b2) * g * g;
        params[i] -= step * (a->m[i] / (sqrtf(a->v[i]) / bc2s + a->eps));
    }
}

void nn_optim_adamw_step(nn_optim_adam *a, float *params, const float *grads, float lr, float wd)
{
    a->t++;
    float b1 = a->beta1, b2 = a->beta2;
    double bc1 = 1.0 - pow(b1, (double)a->t), bc2 = 1.0 - pow(b2, (double)a->t);
    float step = (float)(lr * sqrt(bc2) / bc1), keep = (float)(1.0 - (double)wd);
    for (size_t i = 0; i < a->n; i++) {
        float g = grads[i];
        a->m[i] = b1 * a->m[i] + (1.0f - b1) * g;
        a->v[i] = b2 * a->v[i] + (1.0f - b2) * g * g;
        params[i] = params[i] * keep - step * (a->m[i] / (sqrtf(a->v[i]) + a->eps));
    }
}

int nn_optim_cosine_wr_init(nn_optim_cosine_wr *s, double lr_max, double lr_min, double wd, int batch,
                      int samples, int period, double mult, pg_err *err)
{
    memset(s, 0, sizeof *s);
    if (batch < 1 || samples < 1)
        return pg_err_fail(err, "schedule: batch %d and samples %d (expected both >= 1)", batch, samples);
    if (period < 1 || !(mult >= 1.0) || !isfinite(mult))
        return pg_err_fail(err, "schedule: restart period %d x %g (expected period >= 1, factor >= 1)",
                       period, mult);
    if (!(lr_max >= lr_min) || !(lr_min >= 0.0) || !(wd >= 0.0))
        return pg_err_fail(err, "schedule: lr %g..%g, wd %g (expected 0 <= min <= max, wd >= 0)",
                       lr_min, lr_max, wd);
    s->lr_max = lr_max;
    s->lr_min = lr_min;
    s->wd = wd;
    s->batch = batch;
    s->samples = samples;
    s->period = period;
    s->mult = mult;
    s->batches = samples / batch + (samples % batch ? 1 : 0);
    return 0;
}

/* torch.linspace(0, 1, batches + 1) in float32, element j, as the reference's
 * batch increments. */
static double batch_fraction(int batches, int j)
{
    int steps = batches + 1, halfway = steps / 2;
    float step = 1.0f / (float)batches;
    return j < halfway ? (double)(step * (float)j) : (double)(1.0f - step * (float)(steps - j - 1));
}

void nn_optim_cosine_wr_at(const nn_optim_cosine_wr *s, int epoch, int j, double *lr, double *wd)
{
    long start = 0, T = s->period, prev = 0; /* the period holding `epoch` starts at `start` */
    while (epoch >= start + T) {
        start += T;
        prev = T;
        T = (long)ceil((double)T * s->mult);
    }
    double t, period;
    if (j == 0 && epoch == start && prev > 0) {
        t = (double)prev; /* the reference computes the restart batch before restarting */
        period = (double)prev;
    } else {
        t = (double)(epoch - start) + batch_fraction(s->batches, j);
        period = (double)T;
    }
    double eta = 0.5 * (1.0 + cos(M_PI * (t / period)));
    *lr = s->lr_min + (s->lr_max - s->lr_min) * eta;
    *wd = s->wd * eta * sqrt((double)s->batch / ((double)s->samples * period));
}
