/* pg_vqvae_data: the VQ-VAE's samples in memory (read by store/pg_vqvae_data),
 * and the batches gathered from them; nothing here knows the store.
 *
 * A sample is a beat block of a clip's motion feature (vq_rotvec, T x 54):
 * rows [start, start + len) of the clip the block belongs to, padded to
 * `frames` rows by repeating its last row (the reference's collate) and
 * transposed to Conv1d's [channels][frames]. The features stay whole in
 * memory, one matrix per clip; batches are gathered on the fly. */
#ifndef PG_VQVAE_DATA_H
#define PG_VQVAE_DATA_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"
#include "util/pg_mat.h"

typedef struct pg_vq_block {
    uint32_t clip;  /* index into the set's clips */
    int32_t start;  /* first frame of the block */
    int32_t len;    /* frames, 1..frames */
    int32_t idx;    /* block.idx */
} pg_vq_block;

typedef struct pg_vqvae_data {
    int channels;        /* C: columns of the feature (the same in every clip) */
    int frames;          /* T: rows of a padded sample */
    size_t nclips;
    pg_mat *mats;        /* [nclips] the feature of each clip */
    int64_t *clip_ids;   /* [nclips] */
    size_t nblocks;
    pg_vq_block *blocks; /* [nblocks] */
    char key[17];        /* data key (16 hex digits) */
} pg_vqvae_data;

/* Room for nblocks blocks of nclips clips (both still counted 0), samples
 * of `frames` rows. */
int pg_vqvae_data_alloc(pg_vqvae_data *d, size_t nblocks, size_t nclips, int frames, pg_err *err);
void pg_vqvae_data_free(pg_vqvae_data *d);

/* x[n][C][T]: the padded, transposed blocks which[0..n). */
void pg_vqvae_data_gather(const pg_vqvae_data *d, const size_t *which, size_t n, float *x);

#endif
