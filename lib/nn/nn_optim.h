/* nn_optim: the optimisers and the PAE's learning-rate schedule.
 *
 * nn_optim_adam_step is PyTorch's torch.optim.Adam (no weight decay), used by the
 * VQ-VAE and the motion generator. nn_optim_adamw_step is AI4Animation's AdamW
 * (Library/AdamWR/adamw.py), used by the PAE: decoupled weight decay that is
 * NOT scaled by the learning rate, then the Adam step with the bias
 * corrections folded into the step size:
 *     p ← p·(1 − wd)
 *     p ← p − lr·√(1−β2ᵗ)/(1−β1ᵗ) · m / (√v + eps)
 * (so eps sits outside the bias correction, unlike torch.optim.Adam).
 *
 * nn_optim_cosine_wr is AI4Animation's CyclicLRWithRestarts ("cosine" policy) as
 * the reference drives it: lr and wd are rewritten before every batch,
 *     η = ½(1 + cos(π t / T)),  t = epoch in the period + batch fraction
 *     lr = lr_min + (lr_max − lr_min)·η,  wd = wd0·η·√(batch / (samples·T))
 * with the period T growing ×mult at each restart. */
#ifndef NN_OPTIM_H
#define NN_OPTIM_H

#include <stddef.h>
#include "util/pg_err.h"

typedef struct nn_optim_adam {
    size_t n;     /* parameters */
    float *m;     /* [n] first moment */
    float *v;     /* [n] second moment */
    long t;       /* steps taken */
    float beta1;  /* 0.9 */
    float beta2;  /* 0.999 */
    float eps;    /* 1e-8 */
} nn_optim_adam;

/* Zeroed moments for n parameters, PyTorch's default betas and eps. */
int nn_optim_adam_init(nn_optim_adam *a, size_t n, pg_err *err);
void nn_optim_adam_free(nn_optim_adam *a);
/* torch.optim.Adam: p ← p − lr/(1−β1ᵗ) · m / (√v / √(1−β2ᵗ) + eps). */
void nn_optim_adam_step(nn_optim_adam *a, float *params, const float *grads, float lr);
/* AI4Animation AdamW, as in the header comment. */
void nn_optim_adamw_step(nn_optim_adam *a, float *params, const float *grads, float lr, float wd);

typedef struct nn_optim_cosine_wr {
    double lr_max;  /* base learning rate (1e-4) */
    double lr_min;  /* floor (1e-7) */
    double wd;      /* base weight decay (1e-4) */
    int batch;      /* batch size */
    int samples;    /* training samples per epoch */
    int period;     /* first restart period, epochs (10) */
    double mult;    /* period factor at each restart (2) */
    int batches;    /* batches per epoch: ceil(samples / batch) */
} nn_optim_cosine_wr;

int nn_optim_cosine_wr_init(nn_optim_cosine_wr *s, double lr_max, double lr_min, double wd, int batch,
                      int samples, int period, double mult, pg_err *err);
/* lr and wd for batch j (0-based) of epoch e (0-based). Stateless; it
 * reproduces the reference's sequence, including its quirk at a restart:
 * the first batch of the restart epoch still uses the old period at its end
 * (η = 0: lr = lr_min, wd = 0) and the epoch's other batches already use the
 * new period from t = j/batches. */
void nn_optim_cosine_wr_at(const nn_optim_cosine_wr *s, int epoch, int j, double *lr, double *wd);

#endif
