/* pg_vqvae_store: see pg_vqvae_store.h. */
#include "models/vqvae/pg_vqvae_data.h"

#include <stdlib.h>
#include <string.h>

int pg_vqvae_data_alloc(pg_vqvae_data *d, size_t nblocks, size_t nclips, int frames, pg_err *err)
{
    d->frames = frames;
    d->blocks = calloc(nblocks ? nblocks : 1, sizeof *d->blocks);
    d->mats = calloc(nclips ? nclips : 1, sizeof *d->mats);
    d->clip_ids = calloc(nclips ? nclips : 1, sizeof *d->clip_ids);
    if (!d->blocks || !d->mats || !d->clip_ids)
        return pg_err_fail(err, "out of memory for %zu blocks of %zu clips", nblocks, nclips);
    return 0;
}

void pg_vqvae_data_free(pg_vqvae_data *d)
{
    for (size_t i = 0; i < d->nclips; i++) pg_mat_free(&d->mats[i]);
    free(d->mats);
    free(d->clip_ids);
    free(d->blocks);
    memset(d, 0, sizeof *d);
}

void pg_vqvae_data_gather(const pg_vqvae_data *d, const size_t *which, size_t n, float *x)
{
    size_t C = (size_t)d->channels, T = (size_t)d->frames;
    for (size_t i = 0; i < n; i++) {
        const pg_vq_block *b = &d->blocks[which[i]];
        const pg_mat *m = &d->mats[b->clip];
        float *dst = x + i * C * T;
        for (size_t t = 0; t < T; t++) {
            size_t row = (size_t)b->start + (t < (size_t)b->len ? t : (size_t)b->len - 1);
            const float *src = pg_mat_row(m, row);
            for (size_t c = 0; c < C; c++) dst[c * T + t] = src[c];
        }
    }
}
