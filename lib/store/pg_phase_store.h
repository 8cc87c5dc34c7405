/* pg_phase_store: the phases stage's rows of the store: which clips it
 * runs on, the data hash of its input feature, and its three features
 * (phase, phase_vel, phase_params; models/pae/pg_pae_phase.h). */
#ifndef PG_PHASE_STORE_H
#define PG_PHASE_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "models/pae/pg_pae_phase.h"
#include "store/pg_store.h"

/* The ids of the clips of split and role (each NULL: any) having feature,
 * in name order; *ids is malloc'd (NULL when none). */
int pg_phase_store_clips(pg_store *s, const char *split, const char *role, const char *feature,
                         int64_t **ids, size_t *n, pg_err *err);

/* The data hash of a clip's feature: 0 found, 1 no such feature (no
 * message), -1 error. */
int pg_phase_store_input_hash(pg_store *s, int64_t clip, const char *feature, char out[17],
                              pg_err *err);

/* Writes the three features of a clip inside the caller's open
 * transaction; on failure it rolls that transaction back. */
int pg_phase_store_put(pg_store *s, int64_t clip, const pg_pae_phases *ph,
                       const pg_feature_meta *meta, pg_err *err);

#endif
