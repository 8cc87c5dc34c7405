/* pg_bvh_parse: the BVH reader (HIERARCHY + MOTION) into a pg_bvh.
 *
 * Two parts: a small tokenizer for the hierarchy (keywords, names, numbers,
 * braces; nesting kept on an explicit stack so no input depth can overflow
 * the C stack), and a tight line loop for the motion section, which is the
 * hot path (the whole feature pipeline starts here): numbers are read in
 * place with pg_numparse, straight into the frame matrix. Every allocation
 * is bounded by the size of the text, never by a count the file declares. */
#include "motion/pg_bvh.h"
#include "util/pg_file.h"
#include "util/pg_hash.h"
#include "util/pg_numparse.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define PG_BVH_DEFAULT_MAX_JOINTS 65536
#define PG_BVH_DEFAULT_MAX_VALUES 100000000 /* 10^8 motion values */

typedef struct tok {
    const char *p; /* NULL at end of file */
    size_t n;
    size_t line;
} tok;

typedef struct lexer {
    const char *p, *end;
    size_t line;
    size_t last_line; /* line where the last token ended (for end-of-file messages) */
    const char *name; /* for messages */
    pg_err *err;
} lexer;

/* Name lookup for the duplicate-name check: open addressing over joint
 * indices, rebuilt on growth. */
typedef struct name_set {
    long *slot; /* -1 empty, else joint index */
    size_t cap; /* power of two */
    size_t used;
} name_set;

typedef struct parser {
    lexer lx;
    pg_bvh *b;
    size_t cap_joints;
    size_t max_joints;
    size_t *offset_line; /* per joint: line of its OFFSET, 0 if none yet */
    size_t *chan_line;   /* per joint: line of its CHANNELS, 0 if none yet */
    size_t *name_line;   /* per joint: line where it was declared */
    int *stack;
    size_t depth, cap_stack;
    name_set names;
} parser;

static int is_space(unsigned char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

/* Shows a token for a message: quoted, control and non-ASCII bytes escaped,
 * long tokens cut. */
static const char *show(const tok *t, char *buf, size_t size)
{
    if (!t->p) {
        snprintf(buf, size, "end of file");
        return buf;
    }
    size_t o = 0;
    buf[o++] = '\'';
    for (size_t i = 0; i < t->n && o + 8 < size; i++) {
        unsigned char c = (unsigned char)t->p[i];
        if (i >= 40) {
            memcpy(buf + o, "...", 3);
            o += 3;
            break;
        }
        if (c >= 0x20 && c < 0x7f) {
            buf[o++] = (char)c;
        } else {
            snprintf(buf + o, size - o, "\\x%02x", c);
            o += 4;
        }
    }
    buf[o++] = '\'';
    buf[o] = '\0';
    return buf;
}

/* Next token: a brace, or a run of non-blank, non-brace bytes. */
static tok next_tok(lexer *lx)
{
    while (lx->p < lx->end && is_space((unsigned char)*lx->p)) {
        if (*lx->p == '\n')
            lx->line++;
        lx->p++;
    }
    /* End of file is reported on the last line that has something. */
    tok t = {NULL, 0, lx->last_line};
    if (lx->p >= lx->end)
        return t;
    t.p = lx->p;
    t.line = lx->last_line = lx->line;
    if (*lx->p == '{' || *lx->p == '}') {
        lx->p++;
        t.n = 1;
        return t;
    }
    while (lx->p < lx->end && !is_space((unsigned char)*lx->p) && *lx->p != '{' &&
           *lx->p != '}')
        lx->p++;
    t.n = (size_t)(lx->p - t.p);
    return t;
}

static int tok_is(const tok *t, const char *kw)
{
    size_t n = strlen(kw);
    return t->p && t->n == n && strncasecmp(t->p, kw, n) == 0;
}

/* Fails with "name:line: <msg>"; binary input gets a plainer message. */
static int fail_at(lexer *lx, size_t line, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int fail_at(lexer *lx, size_t line, const char *fmt, ...)
{
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return pg_err_fail(lx->err, "%s:%zu: %s", lx->name, line, msg);
}

/* A token holding a NUL or another control byte means binary data. */
static int check_text(lexer *lx, const tok *t)
{
    if (!t->p)
        return 0;
    for (size_t i = 0; i < t->n; i++) {
        unsigned char c = (unsigned char)t->p[i];
        if (c < 0x20 || c == 0x7f)
            return fail_at(lx, t->line,
                           "expected BVH text, got the control byte 0x%02x (a binary file?)", c);
    }
    return 0;
}

static tok expect_tok(parser *ps, int *bad)
{
    tok t = next_tok(&ps->lx);
    *bad = check_text(&ps->lx, &t);
    return t;
}

/* Whether s[0..n) is valid UTF-8 (no overlongs, no surrogates). */
static int valid_utf8(const unsigned char *s, size_t n)
{
    size_t i = 0;
    while (i < n) {
        unsigned c = s[i];
        if (c < 0x80) {
            i++;
            continue;
        }
        size_t len;
        unsigned min;
        if (c >= 0xc2 && c <= 0xdf) { len = 2; min = 0x80; c &= 0x1f; }
        else if (c >= 0xe0 && c <= 0xef) { len = 3; min = 0x800; c &= 0x0f; }
        else if (c >= 0xf0 && c <= 0xf4) { len = 4; min = 0x10000; c &= 0x07; }
        else return 0;
        if (i + len > n)
            return 0;
        for (size_t k = 1; k < len; k++) {
            if ((s[i + k] & 0xc0) != 0x80)
                return 0;
            c = (c << 6) | (s[i + k] & 0x3f);
        }
        if (c < min || c > 0x10ffff || (c >= 0xd800 && c <= 0xdfff))
            return 0;
        i += len;
    }
    return 1;
}

/* Parses a whole token as a finite number. */
static int tok_number(parser *ps, const tok *t, double *out, const char *what)
{
    char sb[128];
    if (!t->p)
        return fail_at(&ps->lx, t->line, "expected %s, got end of file", what);
    const char *e = pg_numparse(t->p, t->p + t->n, out);
    if (!e || e != t->p + t->n) {
        int special = 0;
        const char *q = t->p;
        size_t n = t->n;
        if (n && (*q == '-' || *q == '+')) { q++; n--; }
        if ((n == 3 && (strncasecmp(q, "nan", 3) == 0 || strncasecmp(q, "inf", 3) == 0)) ||
            (n == 8 && strncasecmp(q, "infinity", 8) == 0) ||
            (n >= 4 && strncasecmp(q, "nan(", 4) == 0))
            special = 1;
        return fail_at(&ps->lx, t->line, "expected %s, got %s%s", what,
                       show(t, sb, sizeof sb),
                       special ? " (NaN and Inf are not allowed)" : "");
    }
    if (!isfinite(*out))
        return fail_at(&ps->lx, t->line, "expected %s, got %s (out of the range of a double)",
                       what, show(t, sb, sizeof sb));
    return 0;
}

/* ---- joints ---------------------------------------------------------------- */

static int names_insert(parser *ps, long j, long *dup)
{
    name_set *ns = &ps->names;
    *dup = -1;
    if (ns->used * 2 >= ns->cap) {
        size_t ncap = ns->cap ? ns->cap * 2 : 256;
        long *ns2 = malloc(ncap * sizeof *ns2);
        if (!ns2)
            return -1;
        for (size_t i = 0; i < ncap; i++)
            ns2[i] = -1;
        for (size_t i = 0; i < ns->cap; i++) {
            if (ns->slot[i] < 0)
                continue;
            const char *nm = ps->b->joints[ns->slot[i]].name;
            size_t h = (size_t)pg_hash64(nm, strlen(nm), 0) & (ncap - 1);
            while (ns2[h] >= 0)
                h = (h + 1) & (ncap - 1);
            ns2[h] = ns->slot[i];
        }
        free(ns->slot);
        ns->slot = ns2;
        ns->cap = ncap;
    }
    const char *nm = ps->b->joints[j].name;
    size_t h = (size_t)pg_hash64(nm, strlen(nm), 0) & (ns->cap - 1);
    while (ns->slot[h] >= 0) {
        if (strcmp(ps->b->joints[ns->slot[h]].name, nm) == 0) {
            *dup = ns->slot[h];
            return 0;
        }
        h = (h + 1) & (ns->cap - 1);
    }
    ns->slot[h] = j;
    ns->used++;
    return 0;
}

static int oom(parser *ps)
{
    return pg_err_fail(ps->lx.err, "%s: out of memory", ps->lx.name);
}

/* Appends a joint (name owned by the caller until success) and pushes it. */
static int add_joint(parser *ps, char *name, int parent, int end_site, size_t line)
{
    pg_bvh *b = ps->b;
    if (b->njoints >= ps->max_joints) {
        free(name);
        return fail_at(&ps->lx, line, "expected at most %zu joints (the max_joints bound)",
                       ps->max_joints);
    }
    if (b->njoints == ps->cap_joints) {
        size_t ncap = ps->cap_joints ? ps->cap_joints * 2 : 64;
        pg_joint *nj = realloc(b->joints, ncap * sizeof *nj);
        if (!nj) { free(name); return oom(ps); }
        b->joints = nj;
        size_t *nl = realloc(ps->offset_line, ncap * sizeof *nl);
        if (!nl) { free(name); return oom(ps); }
        ps->offset_line = nl;
        size_t *nc = realloc(ps->chan_line, ncap * sizeof *nc);
        if (!nc) { free(name); return oom(ps); }
        ps->chan_line = nc;
        size_t *nn = realloc(ps->name_line, ncap * sizeof *nn);
        if (!nn) { free(name); return oom(ps); }
        ps->name_line = nn;
        ps->cap_joints = ncap;
    }
    if (ps->depth == ps->cap_stack) {
        size_t ncap = ps->cap_stack ? ps->cap_stack * 2 : 64;
        int *st = realloc(ps->stack, ncap * sizeof *st);
        if (!st) { free(name); return oom(ps); }
        ps->stack = st;
        ps->cap_stack = ncap;
    }
    size_t j = b->njoints++;
    pg_joint *jt = &b->joints[j];
    memset(jt, 0, sizeof *jt);
    jt->name = name;
    jt->parent = parent;
    jt->is_end_site = end_site;
    jt->rot_col[0] = jt->rot_col[1] = jt->rot_col[2] = -1;
    jt->pos_col[0] = jt->pos_col[1] = jt->pos_col[2] = -1;
    ps->offset_line[j] = 0;
    ps->chan_line[j] = 0;
    ps->name_line[j] = line;
    ps->stack[ps->depth++] = (int)j;
    if (!end_site) {
        long dup;
        if (names_insert(ps, (long)j, &dup) != 0)
            return oom(ps);
        if (dup >= 0)
            return fail_at(&ps->lx, line,
                           "expected a unique joint name, got '%s' again (first at line %zu)",
                           name, ps->name_line[dup]);
    }
    return 0;
}

/* Reads the joint name that follows ROOT/JOINT on the same line (it may hold
 * blanks inside and may be followed by '{'). */
static int read_name(parser *ps, const char *kw, size_t line, char **out)
{
    lexer *lx = &ps->lx;
    const char *p = lx->p;
    while (p < lx->end && (*p == ' ' || *p == '\t'))
        p++;
    const char *s = p;
    while (p < lx->end && *p != '\n' && *p != '\r' && *p != '{' && *p != '}')
        p++;
    const char *e = p;
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\v' || e[-1] == '\f'))
        e--;
    if (e == s) {
        int bad;
        tok t = expect_tok(ps, &bad);
        if (bad)
            return -1;
        char sb[128];
        return fail_at(lx, t.p ? t.line : line, "expected a joint name after %s, got %s", kw,
                       show(&t, sb, sizeof sb));
    }
    /* A control byte inside a name on an otherwise readable line is a
     * naming problem, not binary data: say which byte and where. */
    for (const char *q = s; q < e; q++)
        if ((unsigned char)*q < 0x20 || *q == 0x7f) {
            int at = (int)(q - s);
            if (*q == '\t')
                return fail_at(lx, line,
                               "expected a joint name without tabs (blanks inside a name are "
                               "spaces), got a tab after '%.*s' in the name after %s",
                               at > 60 ? 60 : at, s, kw);
            if (*q == '\0') /* NUL: binary data, as anywhere else */
                return fail_at(lx, line,
                               "expected BVH text, got the control byte 0x00 (a binary file?)");
            return fail_at(lx, line,
                           "expected a joint name of printable characters, got the control byte "
                           "0x%02x after '%.*s' in the name after %s",
                           (unsigned char)*q, at > 60 ? 60 : at, s, kw);
        }
    if (!valid_utf8((const unsigned char *)s, (size_t)(e - s)))
        return fail_at(lx, line, "expected a UTF-8 joint name after %s, got invalid bytes", kw);
    size_t n = (size_t)(e - s);
    char *name = malloc(n + 1);
    if (!name)
        return oom(ps);
    memcpy(name, s, n);
    name[n] = '\0';
    lx->p = e;
    *out = name;
    return 0;
}

static int expect_open(parser *ps, const char *after)
{
    int bad;
    tok t = expect_tok(ps, &bad);
    if (bad)
        return -1;
    if (t.p && t.n == 1 && *t.p == '{')
        return 0;
    char sb[128];
    return fail_at(&ps->lx, t.line, "expected '{' after %s, got %s", after,
                   show(&t, sb, sizeof sb));
}

static int read_offset(parser *ps, pg_joint *jt, size_t j, size_t line)
{
    if (ps->offset_line[j])
        return fail_at(&ps->lx, line,
                       "expected one OFFSET in joint '%s', got a second one (first at line %zu)",
                       jt->name, ps->offset_line[j]);
    ps->offset_line[j] = line;
    for (int k = 0; k < 3; k++) {
        int bad;
        tok t = expect_tok(ps, &bad);
        if (bad)
            return -1;
        char what[64];
        snprintf(what, sizeof what, "the %c value of OFFSET", "XYZ"[k]);
        if (tok_number(ps, &t, &jt->offset[k], what) != 0)
            return -1;
    }
    return 0;
}

static const char *const chan_names[6] = {"Xposition", "Yposition", "Zposition",
                                          "Xrotation", "Yrotation", "Zrotation"};

static int read_channels(parser *ps, pg_joint *jt, size_t j, size_t line)
{
    char sb[128];
    if (ps->chan_line[j])
        return fail_at(&ps->lx, line,
                       "expected one CHANNELS line in joint '%s', got a second one (first at "
                       "line %zu)",
                       jt->name, ps->chan_line[j]);
    ps->chan_line[j] = line;
    int bad;
    tok t = expect_tok(ps, &bad);
    if (bad)
        return -1;
    if (!t.p || t.n != 1 || *t.p < '0' || *t.p > '6')
        return fail_at(&ps->lx, t.line, "expected a channel count 0..6 after CHANNELS, got %s",
                       show(&t, sb, sizeof sb));
    int n = *t.p - '0';
    unsigned used = 0;
    for (int i = 0; i < n; i++) {
        t = expect_tok(ps, &bad);
        if (bad)
            return -1;
        int c = -1;
        for (int k = 0; k < 6; k++)
            if (tok_is(&t, chan_names[k]))
                c = k;
        if (c < 0)
            return fail_at(&ps->lx, t.line,
                           "expected a channel name (Xposition Yposition Zposition Xrotation "
                           "Yrotation Zrotation) as channel %d of %d of joint '%s', got %s",
                           i + 1, n, jt->name, show(&t, sb, sizeof sb));
        if (used & (1u << c))
            return fail_at(&ps->lx, t.line,
                           "expected each channel once in joint '%s', got %s twice", jt->name,
                           chan_names[c]);
        used |= 1u << c;
        jt->channels[i] = (unsigned char)c;
        if (c <= PG_ZPOS) {
            jt->pos_col[c] = i;
        } else {
            size_t r = strlen(jt->rot_order);
            jt->rot_order[r] = "XYZ"[c - PG_XROT];
            jt->rot_order[r + 1] = '\0';
            jt->rot_col[r] = i;
        }
    }
    jt->nchannels = n;
    jt->chan_offset = ps->b->nchannels;
    ps->b->nchannels += (size_t)n;
    return 0;
}

/* End Sites are named "<parent>_Nub" as the reference names them, but a
 * real joint may carry that name (Spine_Nub beside Spine's End Site), and
 * then every lookup by name would find whichever came first. Real joints
 * keep their names; a generated name that is taken gets the first free
 * suffix "_1", "_2", ... (a deviation from the reference, whose dictionary
 * silently merges the two). Runs once the whole hierarchy is known. */
static int unique_end_site_names(parser *ps)
{
    pg_bvh *b = ps->b;
    for (size_t j = 0; j < b->njoints; j++) {
        pg_joint *jt = &b->joints[j];
        if (!jt->is_end_site)
            continue;
        size_t base = strlen(jt->name);
        for (unsigned k = 1;; k++) {
            long dup;
            if (names_insert(ps, (long)j, &dup) != 0)
                return oom(ps);
            if (dup < 0)
                break;
            char *nn = malloc(base + 12);
            if (!nn)
                return oom(ps);
            memcpy(nn, jt->name, base);
            snprintf(nn + base, 12, "_%u", k);
            free(jt->name);
            jt->name = nn; /* the first base bytes stay "<parent>_Nub" */
        }
    }
    return 0;
}

/* HIERARCHY ... up to and including the MOTION keyword. */
static int parse_hierarchy(parser *ps)
{
    lexer *lx = &ps->lx;
    pg_bvh *b = ps->b;
    char sb[128];
    int bad;
    tok t = expect_tok(ps, &bad);
    if (bad)
        return -1;
    if (!tok_is(&t, "HIERARCHY")) {
        if (!t.p)
            return fail_at(lx, t.line, "expected 'HIERARCHY', got end of file (an empty file)");
        return fail_at(lx, t.line, "expected 'HIERARCHY' at the start of a BVH file, got %s",
                       show(&t, sb, sizeof sb));
    }
    for (;;) {
        t = expect_tok(ps, &bad);
        if (bad)
            return -1;
        if (ps->depth == 0) {
            if (tok_is(&t, "ROOT")) {
                char *name;
                if (read_name(ps, "ROOT", t.line, &name) != 0 ||
                    add_joint(ps, name, -1, 0, t.line) != 0 ||
                    expect_open(ps, "ROOT name"))
                    return -1;
                continue;
            }
            if (tok_is(&t, "MOTION")) {
                if (b->njoints == 0)
                    return fail_at(lx, t.line, "expected 'ROOT' before MOTION");
                if (b->nchannels == 0)
                    return fail_at(lx, t.line,
                                   "expected at least one channel in the hierarchy before "
                                   "MOTION, got none");
                return 0;
            }
            return fail_at(lx, t.line, "expected %s, got %s",
                           b->njoints ? "'ROOT' or 'MOTION'" : "'ROOT'",
                           show(&t, sb, sizeof sb));
        }
        size_t j = (size_t)ps->stack[ps->depth - 1];
        pg_joint *jt = &b->joints[j];
        if (t.p && t.n == 1 && *t.p == '}') {
            if (!ps->offset_line[j])
                return fail_at(lx, t.line, "expected OFFSET in %s '%s' before '}'",
                               jt->is_end_site ? "End Site" : "joint", jt->name);
            ps->depth--;
            continue;
        }
        if (tok_is(&t, "OFFSET")) {
            if (read_offset(ps, jt, j, t.line) != 0)
                return -1;
            continue;
        }
        if (jt->is_end_site)
            return fail_at(lx, t.line, "expected OFFSET or '}' in the End Site of '%s', got %s",
                           b->joints[jt->parent].name, show(&t, sb, sizeof sb));
        if (tok_is(&t, "CHANNELS")) {
            if (read_channels(ps, jt, j, t.line) != 0)
                return -1;
            continue;
        }
        if (tok_is(&t, "JOINT")) {
            char *name;
            if (read_name(ps, "JOINT", t.line, &name) != 0 ||
                add_joint(ps, name, (int)j, 0, t.line) != 0 || expect_open(ps, "JOINT name"))
                return -1;
            continue;
        }
        if (tok_is(&t, "End")) {
            size_t line = t.line;
            t = expect_tok(ps, &bad);
            if (bad)
                return -1;
            if (!tok_is(&t, "Site"))
                return fail_at(lx, t.line, "expected 'Site' after 'End', got %s",
                               show(&t, sb, sizeof sb));
            size_t pl = strlen(jt->name);
            char *name = malloc(pl + 5);
            if (!name)
                return oom(ps);
            memcpy(name, jt->name, pl);
            memcpy(name + pl, "_Nub", 5);
            if (add_joint(ps, name, (int)j, 1, line) != 0 || expect_open(ps, "End Site"))
                return -1;
            continue;
        }
        return fail_at(lx, t.line,
                       "expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint '%s', got %s",
                       jt->name, show(&t, sb, sizeof sb));
    }
}

/* ---- MOTION ------------------------------------------------------------------ */

static int parse_count(const tok *t, size_t *out)
{
    if (!t->p || t->n == 0 || t->n > 15)
        return -1;
    size_t v = 0;
    for (size_t i = 0; i < t->n; i++) {
        if (t->p[i] < '0' || t->p[i] > '9')
            return -1;
        v = v * 10 + (size_t)(t->p[i] - '0');
    }
    *out = v;
    return 0;
}

/* Counts the non-blank lines in [p, end). */
static size_t count_lines(const char *p, const char *end)
{
    size_t n = 0;
    int blank = 1;
    for (; p < end; p++) {
        if (*p == '\n') {
            n += !blank;
            blank = 1;
        } else if (!is_space((unsigned char)*p)) {
            blank = 0;
        }
    }
    return n + !blank;
}

/* Counts the values of one frame line starting at p, for a message. */
static size_t count_values(const char *p, const char *end)
{
    size_t n = 0;
    while (p < end && *p != '\n') {
        while (p < end && *p != '\n' && is_space((unsigned char)*p))
            p++;
        if (p >= end || *p == '\n')
            break;
        n++;
        while (p < end && !is_space((unsigned char)*p))
            p++;
    }
    return n;
}

static int parse_motion(parser *ps, const pg_bvh_opts *opts)
{
    lexer *lx = &ps->lx;
    pg_bvh *b = ps->b;
    char sb[128];
    int bad;
    tok t = expect_tok(ps, &bad);
    if (bad)
        return -1;
    if (!tok_is(&t, "Frames:"))
        return fail_at(lx, t.line, "expected 'Frames:' after MOTION, got %s",
                       show(&t, sb, sizeof sb));
    t = expect_tok(ps, &bad);
    if (bad)
        return -1;
    size_t declared;
    if (parse_count(&t, &declared) != 0)
        return fail_at(lx, t.line, "expected a frame count (0 or more) after 'Frames:', got %s",
                       show(&t, sb, sizeof sb));
    size_t frames_line = t.line;
    t = expect_tok(ps, &bad);
    if (bad)
        return -1;
    tok t2 = {NULL, 0, t.line};
    if (tok_is(&t, "Frame")) {
        t2 = expect_tok(ps, &bad);
        if (bad)
            return -1;
    }
    if (!tok_is(&t, "Frame") || !tok_is(&t2, "Time:"))
        return fail_at(lx, t.line, "expected 'Frame Time:' after the frame count, got %s",
                       show(t.p && tok_is(&t, "Frame") ? &t2 : &t, sb, sizeof sb));
    t = expect_tok(ps, &bad);
    if (bad)
        return -1;
    if (tok_number(ps, &t, &b->frame_time, "a frame time in seconds after 'Frame Time:'") != 0)
        return -1;
    if (!(b->frame_time > 0))
        return fail_at(lx, t.line, "expected a positive frame time after 'Frame Time:', got %s",
                       show(&t, sb, sizeof sb));
    /* The rest of the Frame Time line must be blank. */
    const char *p = lx->p, *end = lx->end;
    while (p < end && *p != '\n' && is_space((unsigned char)*p))
        p++;
    if (p < end && *p != '\n') {
        lx->p = p;
        tok r = next_tok(lx);
        return fail_at(lx, r.line, "expected the end of the line after the frame time, got %s",
                       show(&r, sb, sizeof sb));
    }
    size_t line = lx->line;
    if (p < end) {
        p++; /* the newline */
        line++;
    }

    const size_t nch = b->nchannels;
    size_t max_frames = opts && opts->max_frames ? opts->max_frames
                                                 : PG_BVH_DEFAULT_MAX_VALUES / nch;
    if (max_frames == 0)
        max_frames = 1;
    /* Every value takes at least two bytes (a digit and a separator) but the
     * last, so the text bounds the frames it can hold. */
    size_t rest = (size_t)(end - p);
    size_t phys = (rest / 2 + 1) / nch + 1;
    size_t cap = declared < phys ? declared : phys;
    if (cap > max_frames + 1)
        cap = max_frames + 1;
    if (cap) {
        b->motion = malloc(cap * nch * sizeof *b->motion);
        if (!b->motion)
            return oom(ps);
    }
    size_t f = 0;
    int accept = opts && opts->accept_frame_mismatch;
    while (p < end) {
        /* One line. */
        const char *ls = p;
        size_t k = 0;
        double *row = NULL;
        if (f < declared) {
            if (f == cap) {
                /* Only reachable if the bound above were wrong; grow safely. */
                size_t ncap = cap ? cap * 2 : 16;
                double *nm = realloc(b->motion, ncap * nch * sizeof *nm);
                if (!nm)
                    return oom(ps);
                b->motion = nm;
                cap = ncap;
            }
            row = b->motion + f * nch;
        } else {
            /* Past the declared count: only see whether more frames follow. */
            while (p < end && *p != '\n' && is_space((unsigned char)*p))
                p++;
            if (p < end && *p != '\n') {
                size_t extra = count_lines(ls, end);
                if (!accept)
                    return fail_at(lx, frames_line,
                                   "header says Frames: %zu but the data has %zu frames",
                                   declared, declared + extra);
                pg_err_warn(ps->lx.err, "%s:%zu: header says Frames: %zu but the data has %zu frames; "
                        "reading the first %zu",
                        lx->name, frames_line, declared, declared + extra, declared);
                break;
            }
            if (p < end) {
                p++;
                line++;
            }
            continue;
        }
        for (;;) {
            while (p < end && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\v' || *p == '\f'))
                p++;
            if (p >= end || *p == '\n')
                break;
            double v;
            const char *q = pg_numparse(p, end, &v);
            if (!q || (q < end && !is_space((unsigned char)*q)) || !isfinite(v)) {
                const char *te = p;
                while (te < end && !is_space((unsigned char)*te))
                    te++;
                tok bt = {p, (size_t)(te - p), line};
                lx->line = line;
                if (check_text(lx, &bt) != 0)
                    return -1;
                char what[96];
                snprintf(what, sizeof what, "a number (value %zu of frame %zu)", k + 1, f + 1);
                if (tok_number(ps, &bt, &v, what) == 0)
                    return fail_at(lx, line, "expected %s, got %s", what,
                                   show(&bt, sb, sizeof sb));
                return -1;
            }
            if (k < nch)
                row[k] = v;
            k++;
            p = q;
        }
        if (k == 0) {
            /* A blank line: skipped. */
        } else if (k != nch) {
            int last = p >= end || count_lines(p, end) == 0;
            if (k < nch && last && accept) {
                pg_err_warn(ps->lx.err, "%s:%zu: the last frame line has %zu of %zu values (a truncated "
                        "file?); dropping it",
                        lx->name, line, k, nch);
                break;
            }
            return fail_at(lx, line, "expected %zu values in frame %zu, got %zu%s", nch, f + 1,
                           k > nch ? count_values(ls, end) : k,
                           k < nch && last ? " (a truncated file?)" : "");
        } else {
            f++;
            if (f > max_frames)
                return fail_at(lx, line, "expected at most %zu frames (the max_frames bound)",
                               max_frames);
        }
        if (p < end) {
            p++; /* the newline */
            line++;
        }
    }
    if (f < declared) {
        if (!accept)
            return fail_at(lx, frames_line, "header says Frames: %zu but the data has %zu frames",
                           declared, f);
        pg_err_warn(ps->lx.err, "%s:%zu: header says Frames: %zu but the data has %zu frames; using %zu",
                lx->name, frames_line, declared, f, f);
    }
    b->nframes = f;
    if (f == 0) {
        free(b->motion);
        b->motion = NULL;
    }
    return 0;
}

static void parser_free(parser *ps)
{
    free(ps->offset_line);
    free(ps->chan_line);
    free(ps->name_line);
    free(ps->stack);
    free(ps->names.slot);
}

int pg_bvh_parse(pg_bvh *b, const char *text, size_t len, const char *name,
                 const pg_bvh_opts *opts, pg_err *err)
{
    memset(b, 0, sizeof *b);
    parser ps;
    memset(&ps, 0, sizeof ps);
    ps.lx.p = text;
    ps.lx.end = text + len;
    ps.lx.line = 1;
    ps.lx.last_line = 1;
    ps.lx.name = name ? name : "<bvh>";
    ps.lx.err = err;
    ps.b = b;
    ps.max_joints = opts && opts->max_joints ? opts->max_joints : PG_BVH_DEFAULT_MAX_JOINTS;
    if (!text)
        len = 0, ps.lx.end = ps.lx.p;
    /* A UTF-8 byte order mark is allowed. */
    if (len >= 3 && memcmp(text, "\xef\xbb\xbf", 3) == 0)
        ps.lx.p += 3;
    int rc = parse_hierarchy(&ps);
    if (rc == 0)
        rc = unique_end_site_names(&ps);
    if (rc == 0)
        rc = parse_motion(&ps, opts);
    parser_free(&ps);
    if (rc != 0)
        pg_bvh_free(b);
    return rc;
}

int pg_bvh_read(pg_bvh *b, const char *path, const pg_bvh_opts *opts, pg_err *err)
{
    memset(b, 0, sizeof *b);
    pg_file f;
    if (pg_file_read(&f, path, PG_FILE_MAX_BYTES, err) != 0)
        return -1;
    int rc = pg_bvh_parse(b, f.data, f.size, path, opts, err);
    pg_file_free(&f);
    return rc;
}

void pg_bvh_free(pg_bvh *b)
{
    if (!b)
        return;
    for (size_t i = 0; i < b->njoints; i++)
        free(b->joints[i].name);
    free(b->joints);
    free(b->motion);
    memset(b, 0, sizeof *b);
}

long pg_bvh_find(const pg_bvh *b, const char *name)
{
    for (size_t i = 0; i < b->njoints; i++)
        if (strcmp(b->joints[i].name, name) == 0)
            return (long)i;
    return -1;
}
