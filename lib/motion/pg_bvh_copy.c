/* pg_bvh_copy: a deep copy of a BVH skeleton with fresh motion storage, the
 * starting point for anything that writes new motion on a known skeleton
 * (generated clips, synthetic clips). */
#include "motion/pg_bvh.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int pg_bvh_copy_skeleton(pg_bvh *dst, const pg_bvh *src, size_t nframes, pg_err *err)
{
    memset(dst, 0, sizeof *dst);
    if (src->njoints == 0)
        return pg_err_fail(err, "pg_bvh_copy_skeleton: the source has no joints");
    if (src->nchannels && nframes > SIZE_MAX / sizeof(double) / src->nchannels)
        return pg_err_fail(err, "pg_bvh_copy_skeleton: %zu frames is too many", nframes);
    dst->joints = calloc(src->njoints, sizeof *dst->joints);
    if (!dst->joints)
        return pg_err_fail(err, "pg_bvh_copy_skeleton: out of memory");
    for (size_t i = 0; i < src->njoints; i++) {
        dst->joints[i] = src->joints[i];
        dst->joints[i].name = NULL;
        dst->njoints = i + 1;
        const char *nm = src->joints[i].name ? src->joints[i].name : "";
        size_t n = strlen(nm) + 1;
        dst->joints[i].name = malloc(n);
        if (!dst->joints[i].name) {
            pg_bvh_free(dst);
            return pg_err_fail(err, "pg_bvh_copy_skeleton: out of memory");
        }
        memcpy(dst->joints[i].name, nm, n);
    }
    dst->nchannels = src->nchannels;
    dst->frame_time = src->frame_time;
    dst->nframes = nframes;
    if (nframes && src->nchannels) {
        dst->motion = calloc(nframes * src->nchannels, sizeof *dst->motion);
        if (!dst->motion) {
            pg_bvh_free(dst);
            return pg_err_fail(err, "pg_bvh_copy_skeleton: out of memory for %zu frames", nframes);
        }
    }
    return 0;
}
