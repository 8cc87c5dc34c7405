/* pg_moe_ckpt: what a motion-generator checkpoint holds, between the
 * model's slabs and pg_ckpt's tensors, and the model's configuration.
 *
 *   param/<name>   the 29 parameter tensors (nn_moe.h's names, which are the
 *                  reference's state-dict keys)
 *   adam_m/<name>  Adam first moments     } optimiser state, so a resumed
 *   adam_v/<name>  Adam second moments    } run continues bit for bit
 *   stats/<name>   the batch norms' running means and variances
 *   norm/state_mean, norm/state_std, norm/phase_mean, norm/phase_std,
 *   norm/phase_vel_mean, norm/phase_vel_std
 *                  the normalisation of the state, phases and phase
 *                  velocities (pg_moe_data.h), which generation needs
 *
 * Tensors are stored flat (one dimension). The trainer's scalar state (the
 * RNG for later epochs' shuffles and dropout masks, Adam's step count, the
 * best validation loss) is a versioned byte blob in the model's rng_state;
 * the architecture goes into the configuration JSON. */
#ifndef PG_MOE_CKPT_H
#define PG_MOE_CKPT_H

#include <stdint.h>
#include "models/moe/pg_moe.h"
#include "nn/nn_rng.h"
#include "store/pg_ckpt.h"
#include "util/pg_json.h"
#include "models/moe/pg_moe_data.h"

#define PG_MOE_TENSORS_MAX (3 * PG_MOE_NPARAMS + PG_MOE_NSTATS + 6)

typedef struct pg_moe_tensors {
    size_t n;
    pg_tensor t[PG_MOE_TENSORS_MAX];
    char names[PG_MOE_TENSORS_MAX][80];
} pg_moe_tensors;

/* Appends one view per parameter tensor named prefix + name over base (a
 * buffer laid out like m's parameter slab). */
void pg_moe_ckpt_tensors_add_params(pg_moe_tensors *tt, const pg_moe *m, const char *prefix,
                               float *base);
/* Appends the running statistics ("stats/...", over m's statistics slab). */
void pg_moe_ckpt_tensors_add_stats(pg_moe_tensors *tt, pg_moe *m);
/* Appends the six normalisation vectors ("norm/..."). */
void pg_moe_ckpt_tensors_add_norm(pg_moe_tensors *tt, pg_moe_norm *n);

typedef struct pg_moe_train_state {
    nn_rng rng;         /* shuffles and dropout masks of the next epoch */
    int64_t adam_t;     /* Adam steps taken */
    double best_val;    /* lowest validation loss so far (NaN: none) */
    int32_t best_epoch; /* its epoch (1-based), 0: none */
} pg_moe_train_state;

#define PG_MOE_STATE_BYTES 64
void pg_moe_ckpt_state_encode(const pg_moe_train_state *s, unsigned char out[PG_MOE_STATE_BYTES]);
int pg_moe_ckpt_state_decode(pg_moe_train_state *s, const unsigned char in[PG_MOE_STATE_BYTES],
                        pg_err *err);

/* The architecture as keys of the open JSON object j, and back. */
void pg_moe_ckpt_config_json(const pg_moe_config *c, pg_json *j);
int pg_moe_ckpt_config_parse(pg_moe_config *c, const char *json, pg_err *err);

/* Rebuilds a stored model for inference: its architecture from info's
 * configuration (which must fit whole phase channels), m (batch rows at
 * most) and norm initialised, and its parameters, statistics and
 * normalisation loaded from the latest checkpoint. Errors name the model;
 * m and norm are the caller's to free either way. */
int pg_moe_ckpt_model_load(pg_moe *m, pg_moe_norm *norm, pg_store *s, const pg_model_info *info,
                           int batch, pg_err *err);

/* Loads a checkpoint's parameters, statistics and normalisation (not its
 * optimiser state) into an initialised m and norm (--init-from). */
int pg_moe_ckpt_load_weights(pg_moe *m, pg_moe_norm *norm, pg_store *s, int64_t id, pg_err *err);

/* Hash of the parameter and statistics slabs (identifies the weights). */
uint64_t pg_moe_ckpt_params_hash(const pg_moe *m);

#endif
