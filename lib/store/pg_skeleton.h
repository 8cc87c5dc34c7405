/* pg_skeleton: a clip's BVH skeleton as store rows (tables skeleton and
 * joint of schemas/001_init.sql), so that `sqlite3 store.db` can answer
 * questions about hierarchies, offsets, channel layouts and rotation orders
 * directly. */
#ifndef PG_SKELETON_H
#define PG_SKELETON_H

#include <stdint.h>
#include "motion/pg_bvh.h"
#include "util/pg_err.h"
#include "store/pg_store.h"

/* Replaces the skeleton rows of a clip with b's header facts and one row
 * per joint (End Sites included). Runs inside the caller's transaction. */
int pg_skeleton_put(pg_store *s, int64_t clip, const pg_bvh *b, pg_err *err);

/* The CHANNELS text of a joint, e.g. "Xposition Yposition Zposition
 * Zrotation Xrotation Yrotation" ("" for none). out needs 80 bytes. */
void pg_skeleton_channels_text(const pg_joint *j, char out[80]);

#endif
