/* pg_bvh: a BVH motion file in memory (hierarchy + motion), its parser and
 * writer.
 *
 * Joints are kept in file pre-order, End Sites included (an End Site is a
 * leaf named "<parent>_Nub", as the reference names it), and refer to their
 * parent by index so the array may be reallocated safely. Motion values are
 * kept in double precision exactly as parsed. */
#ifndef PG_BVH_H
#define PG_BVH_H

#include <stddef.h>
#include "util/pg_err.h"

/* Channel kinds, as written in a CHANNELS line. */
enum pg_channel { PG_XPOS, PG_YPOS, PG_ZPOS, PG_XROT, PG_YROT, PG_ZROT };

#define PG_BVH_MAX_CHANNELS 6 /* per joint */

typedef struct pg_joint {
    char *name;            /* owned; End Sites are named "<parent>_Nub" */
    int parent;            /* index into pg_bvh.joints, -1 for a root */
    int is_end_site;       /* 1 for an End Site (no channels) */
    double offset[3];      /* OFFSET x y z */
    int nchannels;         /* 0, 3 or 6 in practice; any 0..6 accepted */
    unsigned char channels[PG_BVH_MAX_CHANNELS]; /* enum pg_channel, in file order */
    size_t chan_offset;    /* column of this joint's first channel in a frame */
    /* Derived from channels[] (filled by the parser, used by FK): */
    char rot_order[4];     /* rotation axes in listed order, e.g. "ZXY"; "" if none */
    int rot_col[3];        /* channel index (0..5, within the joint) of each listed rotation;
                              -1 past strlen(rot_order) (joints with < 3 rotations) */
    int pos_col[3];        /* channel index of X/Y/Z position, -1 when absent */
} pg_joint;

typedef struct pg_bvh {
    pg_joint *joints;      /* njoints entries, file pre-order */
    size_t njoints;
    size_t nchannels;      /* sum of nchannels: the width of a frame */
    size_t nframes;
    double frame_time;     /* seconds per frame, as written */
    double *motion;        /* nframes * nchannels values, row-major */
} pg_bvh;

/* Parser options. */
typedef struct pg_bvh_opts {
    int accept_frame_mismatch; /* 1: a Frames: count that disagrees with the data
                                  is a warning and the frames present are used */
    size_t max_joints;         /* 0 = default bound (65536; End Sites count) */
    size_t max_frames;         /* 0 = default bound (10^8 values in all) */
} pg_bvh_opts;

/* Parses a BVH text of len bytes (need not be NUL-terminated). `name` is
 * used in messages ("name:line: expected ..."). opts may be NULL. Memory is
 * bounded by len whatever the file declares; on failure *b is left empty
 * (safe to pg_bvh_free). docs/pg-bvh.md lists what is accepted. */
int pg_bvh_parse(pg_bvh *b, const char *text, size_t len, const char *name,
                 const pg_bvh_opts *opts, pg_err *err);
int pg_bvh_read(pg_bvh *b, const char *path, const pg_bvh_opts *opts, pg_err *err);
void pg_bvh_free(pg_bvh *b);

/* Makes dst a copy of src's hierarchy and frame time with nframes frames of
 * zeroed motion (nframes may be 0). dst owns its memory. */
int pg_bvh_copy_skeleton(pg_bvh *dst, const pg_bvh *src, size_t nframes, pg_err *err);

/* Index of the joint with this name, or -1. */
long pg_bvh_find(const pg_bvh *b, const char *name);

/* Writes the BVH in the GENEA header layout (tabs, "Frame Time: %g"-style,
 * values %g with enough digits to round-trip what was parsed). */
int pg_bvh_write(const pg_bvh *b, const char *path, pg_err *err);
/* Same, into a malloc'ed buffer. */
int pg_bvh_write_format(const pg_bvh *b, char **out, size_t *out_len, pg_err *err);

/* Significant digits of the values pg_bvh_write_format/pg_bvh_write print:
 * printf("%.9g") output, exactly. 9 digits reproduce every value of a %g
 * (6-digit) file and every float32 exactly; a second write of a file we
 * wrote is byte-identical. OFFSETs and the frame time always use 9. */
#define PG_BVH_WRITE_DIGITS 9
/* pg_bvh_write_format with another number of significant digits (1..17) for the
 * motion values (6 gives files like the GENEA data, 17 round-trips any
 * double). */
int pg_bvh_write_format_digits(const pg_bvh *b, int digits, char **out, size_t *out_len,
                         pg_err *err);
int pg_bvh_write_digits(const pg_bvh *b, int digits, const char *path, pg_err *err);

#endif
