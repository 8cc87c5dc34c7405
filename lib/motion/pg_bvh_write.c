/* pg_bvh_write: a pg_bvh back to BVH text, in the layout of the GENEA 2023
 * data (tab indentation, "Frames: N", "Frame Time: t", one frame per line,
 * values separated by single spaces, %g-style numbers, LF line ends).
 *
 * Numbers go through pg_numparse_fmt (printf "%.*g" output without printf's cost:
 * writing generated clips is on the pipeline's output path). */
#include "motion/pg_bvh.h"
#include "util/pg_file.h"
#include "util/pg_numparse.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct outbuf {
    char *p;
    size_t n, cap;
    int failed;
} outbuf;

/* Makes room for `more` bytes; on failure marks the buffer failed. */
static int ob_room(outbuf *o, size_t more)
{
    if (o->failed)
        return -1;
    if (o->cap - o->n >= more)
        return 0;
    size_t ncap = o->cap ? o->cap : 4096;
    while (ncap - o->n < more) {
        if (ncap > SIZE_MAX / 2) {
            o->failed = 1;
            return -1;
        }
        ncap *= 2;
    }
    char *np = realloc(o->p, ncap);
    if (!np) {
        o->failed = 1;
        return -1;
    }
    o->p = np;
    o->cap = ncap;
    return 0;
}

static void ob_put(outbuf *o, const char *s, size_t n)
{
    if (ob_room(o, n) == 0) {
        memcpy(o->p + o->n, s, n);
        o->n += n;
    }
}

static void ob_str(outbuf *o, const char *s) { ob_put(o, s, strlen(s)); }

static void ob_tabs(outbuf *o, size_t depth)
{
    if (ob_room(o, depth) == 0) {
        memset(o->p + o->n, '\t', depth);
        o->n += depth;
    }
}

static void ob_num(outbuf *o, double v, int digits)
{
    if (ob_room(o, PG_NUMFMT_MAX + 1) == 0)
        o->n += pg_numparse_fmt(o->p + o->n, v, digits);
}

static const char *const chan_names[6] = {"Xposition", "Yposition", "Zposition",
                                          "Xrotation", "Yrotation", "Zrotation"};

/* Checks what the writer relies on: pre-order, consistent channel columns,
 * writable names, finite values. */
static int check_writable(const pg_bvh *b, pg_err *err)
{
    if (b->njoints == 0)
        return pg_err_fail(err, "BVH writer: expected at least one joint, got none");
    size_t col = 0;
    for (size_t i = 0; i < b->njoints; i++) {
        const pg_joint *j = &b->joints[i];
        if (j->parent >= (int)i || j->parent < -1)
            return pg_err_fail(err, "BVH writer: joint %zu ('%s') has parent %d, expected a "
                           "joint before it (file pre-order)", i, j->name ? j->name : "",
                           j->parent);
        if (j->parent >= 0 && b->joints[j->parent].is_end_site)
            return pg_err_fail(err, "BVH writer: joint %zu has an End Site as its parent", i);
        if (j->is_end_site) {
            if (j->parent < 0 || j->nchannels != 0)
                return pg_err_fail(err, "BVH writer: End Site %zu must have a parent and no "
                               "channels", i);
            continue;
        }
        if (!j->name || !*j->name)
            return pg_err_fail(err, "BVH writer: joint %zu has no name", i);
        for (const char *c = j->name; *c; c++)
            if ((unsigned char)*c < 0x20 || *c == '{' || *c == '}')
                return pg_err_fail(err, "BVH writer: joint '%s' has a name that cannot be written "
                               "(control byte or brace)", j->name);
        if (j->nchannels < 0 || j->nchannels > PG_BVH_MAX_CHANNELS)
            return pg_err_fail(err, "BVH writer: joint '%s' has %d channels, expected 0..6",
                           j->name, j->nchannels);
        if (j->nchannels && j->chan_offset != col)
            return pg_err_fail(err, "BVH writer: joint '%s' has its channels at column %zu, "
                           "expected %zu (columns in joint order)", j->name, j->chan_offset,
                           col);
        for (int k = 0; k < j->nchannels; k++)
            if (j->channels[k] > PG_ZROT)
                return pg_err_fail(err, "BVH writer: joint '%s' has an unknown channel kind %d",
                               j->name, j->channels[k]);
        col += (size_t)j->nchannels;
        for (int k = 0; k < 3; k++)
            if (!isfinite(j->offset[k]))
                return pg_err_fail(err, "BVH writer: joint '%s' has a non-finite OFFSET", j->name);
    }
    if (col != b->nchannels)
        return pg_err_fail(err, "BVH writer: joints have %zu channels in all, but nchannels is %zu",
                       col, b->nchannels);
    if (b->nframes && (!b->motion || !b->nchannels))
        return pg_err_fail(err, "BVH writer: %zu frames but no motion values", b->nframes);
    if (!(b->frame_time > 0) || !isfinite(b->frame_time))
        return pg_err_fail(err, "BVH writer: expected a positive frame time, got %g",
                       b->frame_time);
    return 0;
}

static void write_offset(outbuf *o, const pg_joint *j, size_t depth)
{
    ob_tabs(o, depth);
    ob_str(o, "OFFSET");
    for (int k = 0; k < 3; k++) {
        ob_put(o, " ", 1);
        ob_num(o, j->offset[k], 9);
    }
    ob_put(o, "\n", 1);
}

int pg_bvh_write_format_digits(const pg_bvh *b, int digits, char **out, size_t *out_len,
                         pg_err *err)
{
    *out = NULL;
    *out_len = 0;
    if (check_writable(b, err) != 0)
        return -1;
    outbuf o = {NULL, 0, 0, 0};
    /* The header: keep a stack of open joints; pre-order means each joint's
     * parent is on the stack, so closing down to it gives the nesting. */
    int *stack = malloc(b->njoints * sizeof *stack);
    if (!stack)
        return pg_err_fail(err, "BVH writer: out of memory");
    size_t depth = 0;
    ob_str(&o, "HIERARCHY\n");
    for (size_t i = 0; i < b->njoints && !o.failed; i++) {
        const pg_joint *j = &b->joints[i];
        while (depth > 0 && stack[depth - 1] != j->parent) {
            depth--;
            ob_tabs(&o, depth);
            ob_str(&o, "}\n");
        }
        if (j->parent >= 0 && depth == 0) {
            free(stack);
            free(o.p);
            return pg_err_fail(err, "BVH writer: joint %zu ('%s') comes after its parent's "
                           "subtree was closed, expected file pre-order", i, j->name);
        }
        ob_tabs(&o, depth);
        if (j->is_end_site) {
            ob_str(&o, "End Site\n");
        } else {
            ob_str(&o, j->parent < 0 ? "ROOT " : "JOINT ");
            ob_str(&o, j->name);
            ob_put(&o, "\n", 1);
        }
        ob_tabs(&o, depth);
        ob_str(&o, "{\n");
        write_offset(&o, j, depth + 1);
        if (!j->is_end_site) {
            ob_tabs(&o, depth + 1);
            char cnt[16] = "CHANNELS 0";
            cnt[9] = (char)('0' + j->nchannels);
            ob_str(&o, cnt);
            for (int k = 0; k < j->nchannels; k++) {
                ob_put(&o, " ", 1);
                ob_str(&o, chan_names[j->channels[k]]);
            }
            ob_put(&o, "\n", 1);
        }
        stack[depth++] = (int)i;
    }
    while (depth > 0) {
        depth--;
        ob_tabs(&o, depth);
        ob_str(&o, "}\n");
    }
    free(stack);
    char line[64];
    ob_str(&o, "MOTION\nFrames: ");
    size_t nl = 0;
    {
        char rev[24];
        size_t v = b->nframes, r = 0;
        do {
            rev[r++] = (char)('0' + v % 10);
            v /= 10;
        } while (v);
        while (r)
            line[nl++] = rev[--r];
    }
    ob_put(&o, line, nl);
    ob_str(&o, "\nFrame Time: ");
    ob_num(&o, b->frame_time, 9);
    ob_put(&o, "\n", 1);

    const size_t nch = b->nchannels;
    if (nch > (SIZE_MAX - 2) / (PG_NUMFMT_MAX + 1)) {
        free(o.p);
        return pg_err_fail(err, "BVH writer: too many channels");
    }
    for (size_t f = 0; f < b->nframes && !o.failed; f++) {
        const double *row = b->motion + f * nch;
        if (ob_room(&o, nch * (PG_NUMFMT_MAX + 1) + 1) != 0)
            break;
        char *w = o.p + o.n;
        for (size_t k = 0; k < nch; k++) {
            if (!isfinite(row[k])) {
                free(o.p);
                return pg_err_fail(err, "BVH writer: value %zu of frame %zu is not finite", k + 1,
                               f + 1);
            }
            w += pg_numparse_fmt(w, row[k], digits);
            *w++ = ' ';
        }
        w[-1] = '\n';
        o.n = (size_t)(w - o.p);
    }
    if (o.failed) {
        free(o.p);
        return pg_err_fail(err, "BVH writer: out of memory");
    }
    *out = o.p;
    *out_len = o.n;
    return 0;
}

int pg_bvh_write_format(const pg_bvh *b, char **out, size_t *out_len, pg_err *err)
{
    return pg_bvh_write_format_digits(b, PG_BVH_WRITE_DIGITS, out, out_len, err);
}

int pg_bvh_write_digits(const pg_bvh *b, int digits, const char *path, pg_err *err)
{
    char *text;
    size_t n;
    if (pg_bvh_write_format_digits(b, digits, &text, &n, err) != 0)
        return pg_err_prefix(err, "%s", path);
    int rc = pg_file_write_atomic(path, text, n, err);
    free(text);
    return rc;
}

int pg_bvh_write(const pg_bvh *b, const char *path, pg_err *err)
{
    return pg_bvh_write_digits(b, PG_BVH_WRITE_DIGITS, path, err);
}
