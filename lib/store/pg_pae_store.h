/* pg_pae_store: the periodic autoencoder's training data, read from the store.
 *
 * The clips of one split (and optionally one role) having the input feature,
 * in name order, each feature matrix held once in pg_pae_windows (batches
 * are gathered from it). The data key hashes every clip's name and the
 * feature's data hash, so a trainer can tell whether its data changed. */
#ifndef PG_PAE_STORE_H
#define PG_PAE_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "models/pae/pg_pae_windows.h"
#include "store/pg_store.h"

typedef struct pg_pae_store_data {
    pg_pae_windows w;
    uint64_t key;       /* hash of the clips' names and data hashes */
    size_t skipped;     /* clips of the split without the feature */
} pg_pae_store_data;

/* Loads the windows of `frames` frames of every clip of split (role NULL:
 * both) having feature. A clip whose rate is known and differs from fps is
 * refused (the model's window is `frames` frames at fps). No clip at all is
 * not an error: d->w then counts no window. */
int pg_pae_store_load(pg_store *s, const char *split, const char *role, const char *feature,
                     double fps, int frames, pg_pae_store_data *d, pg_err *err);
void pg_pae_store_free(pg_pae_store_data *d);

#endif
