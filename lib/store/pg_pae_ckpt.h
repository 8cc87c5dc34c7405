/* pg_pae_ckpt: what a periodic-autoencoder checkpoint holds, between the
 * model's slabs and pg_ckpt's tensors.
 *
 *   param/<name>    the 14 parameter tensors (the weights phases use)
 *   adam_m/<name>   AdamW first moments     } optimiser state, so a resumed
 *   adam_v/<name>   AdamW second moments    } run continues bit for bit
 *   best/<name>     the parameters of the epoch with the lowest validation
 *                   loss (when validating)
 *
 * <name> is the reference's parameter name (conv1.weight, ...), shapes are
 * the reference's ([out][in][kernel] for convolutions). The trainer's
 * scalar state (RNG for the shuffles of later epochs, AdamW step count,
 * early-stopping bookkeeping) is a versioned byte blob stored as the model's
 * rng_state. The architecture goes into the model's configuration JSON. */
#ifndef PG_PAE_CKPT_H
#define PG_PAE_CKPT_H

#include <stdint.h>
#include "models/pae/pg_pae.h"
#include "nn/nn_rng.h"
#include "store/pg_ckpt.h"
#include "store/pg_model.h"
#include "store/pg_store.h"
#include "util/pg_json.h"

#define PG_PAE_TENSOR_SETS 4

typedef struct pg_pae_tensors {
    size_t n;
    pg_tensor t[PG_PAE_TENSOR_SETS * PG_PAE_NPARAMS];
    char names[PG_PAE_TENSOR_SETS * PG_PAE_NPARAMS][64];
} pg_pae_tensors;

/* Appends one view per parameter tensor, named prefix + name (prefix e.g.
 * "param/"), over base: floats laid out like m's parameter slab (m's
 * params_mem itself, an optimiser moment of the same length, a copy). At
 * most PG_PAE_TENSOR_SETS sets. */
void pg_pae_ckpt_tensors_add(pg_pae_tensors *tt, const pg_pae *m, const char *prefix, float *base);

/* Trainer state between epochs. */
typedef struct pg_pae_train_state {
    nn_rng rng;        /* draws the next epoch's shuffle */
    int64_t adam_t;    /* AdamW steps taken */
    double best_val;   /* lowest validation loss so far (NaN: none yet) */
    int32_t best_epoch;/* epoch (1-based) of best_val, 0: none */
    int32_t bad_epochs;/* epochs since best_val improved (early stopping) */
    int32_t stopped;   /* 1: early stopping ended the run */
} pg_pae_train_state;

#define PG_PAE_STATE_BYTES 72
void pg_pae_ckpt_state_encode(const pg_pae_train_state *s, unsigned char out[PG_PAE_STATE_BYTES]);
/* Refuses a blob of another kind or version. */
int pg_pae_ckpt_state_decode(pg_pae_train_state *s, const unsigned char in[PG_PAE_STATE_BYTES],
                        pg_err *err);

/* Writes the architecture as keys of the open JSON object j. */
void pg_pae_ckpt_config_json(const pg_pae_config *c, pg_json *j);
/* Reads them back from a model's configuration JSON; a missing or bad key
 * is an error naming it. */
int pg_pae_ckpt_config_parse(pg_pae_config *c, const char *json, pg_err *err);

/* Hash of the parameter slab (identifies the weights phases came from). */
uint64_t pg_pae_ckpt_params_hash(const pg_pae *m);

/* Loads a model's parameters (prefix "param/" or "best/") into m, whose
 * architecture must match the stored shapes. */
int pg_pae_ckpt_load_params(pg_store *s, int64_t model, pg_pae *m, const char *prefix,
                            pg_err *err);

/* A trained model ready to run (pg-phases, pg-plot). */
typedef struct pg_pae_ckpt_model {
    pg_pae m;
    pg_model_info info;
    char hash[17];       /* of the weights in use */
    char feature[64];    /* its input feature */
    double fps;
} pg_pae_ckpt_model;

/* Loads model `name` (of kind pae, at least one epoch done) with weights
 * "final" (the last checkpoint) or "best" (lowest validation loss), for
 * batches of up to `batch` windows. A model still training is used with a
 * warning on err's sink. lm is always safe to free afterwards. */
int pg_pae_ckpt_model_load(pg_store *s, const char *name, const char *weights, int batch,
                           pg_pae_ckpt_model *lm, pg_err *err);
void pg_pae_ckpt_model_free(pg_pae_ckpt_model *lm);

#endif
