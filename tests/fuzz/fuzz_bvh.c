/* fuzz_bvh: the BVH parser (pg_bvh_parse) on arbitrary bytes. A file that
 * parses must also survive what the motion stage does with it (every joint
 * through FK, 6D and rotation vectors) when it is small, and must round-trip
 * through the writer: formatted with 17 digits and parsed again it gives the
 * same hierarchy and the same values. */
#include "fuzz_target.h"
#include "motion/pg_bvh.h"
#include "motion/pg_motion.h"

#include <math.h>
#include <string.h>

static void check_round_trip(const pg_bvh *b)
{
    char *text = NULL;
    size_t len = 0;
    pg_err e = {0};
    if (pg_bvh_write_format_digits(b, 17, &text, &len, &e) != 0)
        return; /* e.g. a name the writer refuses; not a parser defect */
    pg_bvh c;
    int rc = pg_bvh_parse(&c, text, len, "round-trip", NULL, &e);
    if (rc != 0)
        fprintf(stderr, "round-trip parse failed: %s\n", e.msg);
    FUZZ_ASSERT(rc == 0);
    FUZZ_ASSERT(c.njoints == b->njoints && c.nchannels == b->nchannels && c.nframes == b->nframes);
    for (size_t j = 0; j < b->njoints; j++) {
        FUZZ_ASSERT(strcmp(c.joints[j].name, b->joints[j].name) == 0);
        FUZZ_ASSERT(c.joints[j].parent == b->joints[j].parent);
        FUZZ_ASSERT(c.joints[j].nchannels == b->joints[j].nchannels);
    }
    for (size_t i = 0; i < b->nframes * b->nchannels; i++)
        FUZZ_ASSERT(c.motion[i] == b->motion[i] || (isnan(c.motion[i]) && isnan(b->motion[i])));
    pg_bvh_free(&c);
    free(text);
}

static void run_motion(const pg_bvh *b)
{
    pg_jointsets js;
    pg_err e = {0};
    static const char all[] = "[positions]\n*\n[rotations]\n*\n[vq]\n*\n";
    if (pg_motion_jointsets_parse(&js, all, sizeof all - 1, "fuzz", &e) != 0) {
        fprintf(stderr, "%s\n", e.msg);
        abort();
    }
    pg_motion_opts o;
    pg_motion_opts_default(&o);
    o.joints = &js;
    pg_motion m;
    memset(&m, 0, sizeof m);
    if (pg_motion_compute(&m, b, "fuzz.bvh", &o, &e) == 0)
        pg_motion_free(&m);
    pg_motion_jointsets_free(&js);
}

FUZZ_TARGET(bvh)
{
    pg_bvh b;
    pg_err e = {0};
    /* The last byte chooses the tolerant mode for frame-count mismatches. */
    pg_bvh_opts o = {size && (data[size - 1] & 1), 0, 0};
    if (pg_bvh_parse(&b, (const char *)data, size, "fuzz.bvh", &o, &e) != 0) {
        FUZZ_ASSERT(e.msg[0] != '\0'); /* a failure always says why */
        return 0;
    }
    if (b.njoints <= 256 && b.nframes * b.nchannels <= 20000)
        run_motion(&b);
    if (b.nframes * b.nchannels <= 20000)
        check_round_trip(&b);
    pg_bvh_free(&b);
    return 0;
}
