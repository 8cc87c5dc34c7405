/* pg_moe_gen: autoregressive generation with the motion generator (SPEC §7
 * "Generation"; FineMotion moe_inference.py), for one or several clips at
 * once.
 *
 * For each clip, the control encoder runs first over every frame, batched
 * (pg_moe_encode_clip: it does not depend on the autoregressive state).
 * Then, from the all-zero normalised state and an all-zero normalised phase
 * track (T + 31 rows), each step i runs the gating and motion networks for
 * every clip still running, as one batch (so the experts' weights are read
 * once per step for all clips), and
 *   - the predicted state is the clip's output frame i and its next input;
 *   - for m = 0…6, with Θ the de-normalised phases,
 *       Θ'(i+1+5m) = λ·Θ̂(i+1+5m) + (1 − λ)·(Θ(i+5m) + ΔΘ̂(i+1+5m))
 *     where Θ(i+5m) is the gating input at offset 5m, re-normalised and
 *     written back as the phases of frame i+1+5m.
 * The outputs stay normalised; the caller de-normalises them. */
#ifndef PG_MOE_GEN_H
#define PG_MOE_GEN_H

#include <stddef.h>
#include "models/moe/pg_moe.h"
#include "util/pg_err.h"
#include "models/moe/pg_moe_data.h"

typedef struct pg_moe_gen_clip {
    const float *control; /* [T][Cc] the clip's control features */
    size_t T;             /* frames to generate (the control's rows), >= 1 */
    float *poses;         /* [T][S] output: normalised predicted states (caller's) */
} pg_moe_gen_clip;

/* Generates n clips together (1 <= n <= m->batch_max); m in inference
 * mode, norm its normalisation (phases and their velocities). */
int pg_moe_generate(pg_moe *m, const pg_moe_norm *norm, pg_moe_gen_clip *clips, size_t n,
                    double lambda, pg_err *err);

#endif
