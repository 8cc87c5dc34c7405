/* pg_vqvae_store: the VQ-VAE's samples read out of the store, into
 * models/vqvae/pg_vqvae_data's pg_vqvae_data (which gathers the batches and
 * frees it, and knows nothing of SQLite). A block is rows
 * [start_frame, end_frame) of the clip it belongs to.
 *
 *  - training: every block of kind 'train' of the clips of one split, both
 *    roles (a clip's audio cuts the other role's motion and its own, so a
 *    motion clip has blocks from both sources), ordered by motion clip,
 *    source clip and index;
 *  - inference: the blocks of kind 'infer' of a main-agent clip (source),
 *    which belong to its interlocutor's motion and must cover it once, in
 *    order.
 *
 * The data key hashes the feature's data hash of every clip and every block
 * row, so a trainer can tell whether its training data changed. */
#ifndef PG_VQVAE_STORE_H
#define PG_VQVAE_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "models/vqvae/pg_vqvae_data.h"
#include "store/pg_store.h"

/* Flags of the loaders. */
#define PG_VQDATA_KEY_ONLY 1 /* check the blocks and compute the key; the matrices
                              * keep their rows and cols but no data (no gather) */

/* Training blocks of the clips of `split` and `role` (NULL: every split,
 * both roles). 0 loaded, 1 no block at all (message set, d empty), -1 error. */
int pg_vqvae_store_load_train(pg_vqvae_data *d, pg_store *s, const char *split, const char *role,
                         const char *feature, int frames, int flags, pg_err *err);
/* Inference blocks of main-agent clip `main_clip` over its interlocutor's
 * feature; *partner receives the interlocutor's clip id. */
int pg_vqvae_store_load_infer(pg_vqvae_data *d, pg_store *s, int64_t main_clip, const char *feature,
                         int frames, int64_t *partner, pg_err *err);

#endif
