/* pg_vqvae_ckpt: what a VQ-VAE checkpoint holds, between the model's slabs
 * and pg_ckpt's tensors.
 *
 *   param/<name>         the 21 parameter tensors (codebook included)
 *   adam_m/<name>        Adam first moments    } optimiser state, so a resumed
 *   adam_v/<name>        Adam second moments   } run continues bit for bit
 *   ema/cluster_size     [N]    EMA cluster sizes   } model state (buffers in the
 *   ema/w                [N][D] EMA sums            } reference's state dict)
 *   usage/train          [N]    samples per code over the training blocks with
 *                               the final weights (0 until training is done);
 *                               extraction disables the codes counted 0
 *
 * <name> is the reference's state-dict name, shapes are the reference's
 * (Conv1d [out][in][K], ConvTranspose1d [in][out][K], Linear [out][in]).
 * The trainer's scalar state (RNG, Adam step count, early stopping) is a
 * versioned byte blob stored as the model's rng_state; the architecture is
 * part of the model's configuration JSON. */
#ifndef PG_VQVAE_CKPT_H
#define PG_VQVAE_CKPT_H

#include <stdint.h>
#include "nn/nn_rng.h"
#include "models/vqvae/pg_vqvae.h"
#include "store/pg_ckpt.h"
#include "util/pg_json.h"

#define PG_VQVAE_MAX_TENSORS (3 * PG_VQVAE_NPARAMS + 3)

typedef struct pg_vqvae_tensors {
    size_t n;
    pg_tensor t[PG_VQVAE_MAX_TENSORS];
    char names[PG_VQVAE_MAX_TENSORS][64];
} pg_vqvae_tensors;

/* Appends one view per parameter tensor, named prefix + name, over base:
 * floats laid out like m's parameter slab (params_mem, an Adam moment). */
void pg_vqvae_ckpt_tensors_add(pg_vqvae_tensors *tt, const pg_vqvae *m, const char *prefix,
                          float *base);
/* Appends ema/cluster_size, ema/w (m's own) and usage/train over usage[N]. */
void pg_vqvae_ckpt_tensors_add_state(pg_vqvae_tensors *tt, pg_vqvae *m, float *usage);

/* Trainer state between epochs. */
typedef struct pg_vqvae_train_state {
    nn_rng rng;         /* draws the next epoch's shuffle and code re-initialisations */
    int64_t adam_t;     /* Adam steps taken */
    double best_val;    /* lowest validation loss so far (NaN: none yet) */
    int32_t best_epoch; /* epoch (1-based) of best_val, 0: none */
    int32_t bad_epochs; /* epochs since best_val improved (early stopping) */
    int32_t stopped;    /* 1: early stopping ended the run */
} pg_vqvae_train_state;

#define PG_VQVAE_STATE_BYTES 72
void pg_vqvae_ckpt_state_encode(const pg_vqvae_train_state *s, unsigned char out[PG_VQVAE_STATE_BYTES]);
/* Refuses a blob of another kind or version. */
int pg_vqvae_ckpt_state_decode(pg_vqvae_train_state *s, const unsigned char in[PG_VQVAE_STATE_BYTES],
                          pg_err *err);

/* Writes the architecture and the codebook rules as keys of the open JSON
 * object j. */
void pg_vqvae_ckpt_config_json(const pg_vqvae_config *c, pg_json *j);
/* Reads them back from a model's configuration JSON; a missing or bad key
 * is an error naming it. */
int pg_vqvae_ckpt_config_parse(pg_vqvae_config *c, const char *json, pg_err *err);

/* The model `name`, which must be a VQ-VAE: 0, 1 when there is none
 * (message set, as pg_model_find), -1 for an error or another kind. */
int pg_vqvae_ckpt_find(pg_store *s, const char *name, pg_model_info *info, pg_err *err);

/* Rebuilds a stored model for extraction: its architecture from info's
 * configuration, m initialised (batch samples at most), its parameters
 * loaded, and the codes unused over its training blocks (usage/train == 0)
 * disabled; *enabled counts the others. Errors name the model; m is the
 * caller's to free either way. */
int pg_vqvae_ckpt_model_load(pg_vqvae *m, pg_store *s, const pg_model_info *info, int batch,
                             int *enabled, pg_err *err);

/* Hash of what extraction uses: the parameter slab and the disabled codes. */
uint64_t pg_vqvae_ckpt_extract_hash(const pg_vqvae *m);

#endif
