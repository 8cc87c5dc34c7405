/* nn_dropout: inverted dropout. In training each element is kept with
 * probability 1 - p and then scaled by 1/(1 - p); at inference (or p = 0)
 * it is the identity. The mask (0 or the scale) is drawn from the caller's
 * rng, so the same seed gives the same mask. */
#ifndef NN_DROPOUT_H
#define NN_DROPOUT_H

#include <stddef.h>
#include "nn/nn_rng.h"

/* out[n] = inp · mask; mask[n] is written in training mode (read by the
 * backward). training = 0: out = inp, mask and rng untouched. Requires
 * 0 <= p < 1. out may equal inp. */
void nn_dropout_forward(float *out, float *mask, const float *inp, size_t n, float p,
                        int training, nn_rng *rng);
/* dinp += dout · mask (training) or dout (inference). */
void nn_dropout_backward(float *dinp, const float *dout, const float *mask, size_t n,
                         int training);

#endif
