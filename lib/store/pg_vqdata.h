/* pg_vqdata: the VQ-VAE's samples, read from the store.
 *
 * A sample is a beat block of a clip's motion feature (vq_rotvec, T x 54):
 * rows [start_frame, end_frame) of the clip the block belongs to, padded to
 * `frames` rows by repeating its last row (the reference's collate) and
 * transposed to Conv1d's [channels][frames]. The features stay whole in
 * memory, one matrix per clip; batches are gathered on the fly.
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
#ifndef PG_VQDATA_H
#define PG_VQDATA_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_mat.h"
#include "store/pg_store.h"

typedef struct pg_vq_block {
    uint32_t clip;  /* index into the set's clips */
    int32_t start;  /* first frame of the block */
    int32_t len;    /* frames, 1..frames */
    int32_t idx;    /* block.idx */
} pg_vq_block;

typedef struct pg_vqdata {
    int channels;        /* C: columns of the feature (the same in every clip) */
    int frames;          /* T: rows of a padded sample */
    size_t nclips;
    pg_mat *mats;        /* [nclips] the feature of each clip */
    int64_t *clip_ids;   /* [nclips] */
    size_t nblocks;
    pg_vq_block *blocks; /* [nblocks] */
    char key[17];        /* data key (16 hex digits) */
} pg_vqdata;

/* Flags of the loaders. */
#define PG_VQDATA_KEY_ONLY 1 /* check the blocks and compute the key; the matrices
                              * keep their rows and cols but no data (no gather) */

/* Training blocks of the clips of `split` and `role` (NULL: every split,
 * both roles). 0 loaded, 1 no block at all (message set, d empty), -1 error. */
int pg_vqdata_load_train(pg_vqdata *d, pg_store *s, const char *split, const char *role,
                         const char *feature, int frames, int flags, pg_err *err);
/* Inference blocks of main-agent clip `main_clip` over its interlocutor's
 * feature; *partner receives the interlocutor's clip id. */
int pg_vqdata_load_infer(pg_vqdata *d, pg_store *s, int64_t main_clip, const char *feature,
                         int frames, int64_t *partner, pg_err *err);
void pg_vqdata_free(pg_vqdata *d);

/* x[n][C][T]: the padded, transposed blocks which[0..n). */
void pg_vqdata_gather(const pg_vqdata *d, const size_t *which, size_t n, float *x);

#endif
