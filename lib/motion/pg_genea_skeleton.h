/* pg_genea_skeleton: the GENEA 2023 skeleton as built-in data.
 *
 * The synthetic dataset generator (pg_synth_motion) must work from an
 * installed binary, so the real skeleton header travels inside the library
 * rather than being read from the source tree. The text is a complete BVH
 * file (hierarchy plus one rest-pose frame) that pg_bvh_parse accepts. */
#ifndef PG_GENEA_SKELETON_H
#define PG_GENEA_SKELETON_H

#include <stddef.h>

extern const char pg_genea_skeleton_bvh[];     /* NUL-terminated BVH text */
extern const size_t pg_genea_skeleton_bvh_len; /* bytes, without the NUL */

#endif
