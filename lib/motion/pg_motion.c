/* pg_motion: see pg_motion.h. */
#include "motion/pg_motion.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/pg_file.h"
#include "motion/pg_fk.h"

/* ---- built-in joint sets (SPEC §2) ---- */

static const char *const J26[] = {
    "body_world", "b_root", "b_spine0", "b_spine1", "b_spine2", "b_spine3", "b_neck0", "b_head",
    "b_r_shoulder", "b_r_arm", "b_r_arm_twist", "b_r_forearm", "b_r_wrist_twist", "b_r_wrist",
    "b_l_shoulder", "b_l_arm", "b_l_arm_twist", "b_l_forearm", "b_l_wrist_twist", "b_l_wrist",
    "b_r_upleg", "b_r_leg", "b_r_foot", "b_l_upleg", "b_l_leg", "b_l_foot",
};

/* J26 without body_world, in reverse file pre-order: the order of the
 * reference's 6D table (an artefact of how it builds it, kept for parity). */
static const char *const J25[] = {
    "b_l_foot", "b_l_leg", "b_l_upleg", "b_r_foot", "b_r_leg", "b_r_upleg",
    "b_l_wrist", "b_l_wrist_twist", "b_l_forearm", "b_l_arm_twist", "b_l_arm", "b_l_shoulder",
    "b_r_wrist", "b_r_wrist_twist", "b_r_forearm", "b_r_arm_twist", "b_r_arm", "b_r_shoulder",
    "b_head", "b_neck0", "b_spine3", "b_spine2", "b_spine1", "b_spine0", "b_root",
};

static const char *const VQ18[] = {
    "b_l_shoulder", "b_r_shoulder", "b_l_arm_twist", "b_l_arm", "b_r_arm_twist", "b_r_arm",
    "b_l_wrist", "b_l_wrist_twist", "b_r_wrist", "b_r_wrist_twist", "b_l_forearm", "b_r_forearm",
    "b_head", "b_neck0", "b_spine3", "b_spine2", "b_spine1", "b_spine0",
};

#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

/* A name with its position, sorted by (name, position): duplicate checks and
 * lookups in O(n log n), so that a "*" set over a skeleton of tens of
 * thousands of joints does not take minutes (n^2 strcmp). */
typedef struct named_pos {
    const char *name;
    size_t pos;
} named_pos;

static int cmp_named_pos(const void *a, const void *b)
{
    const named_pos *x = a, *y = b;
    int c = strcmp(x->name, y->name);
    if (c)
        return c;
    return x->pos < y->pos ? -1 : x->pos > y->pos;
}

int pg_motion_jointset_from_names(pg_jointset *s, const char *const *names, size_t n, pg_err *err)
{
    s->n = 0;
    s->names = calloc(n ? n : 1, sizeof *s->names);
    named_pos *sorted = calloc(n ? n : 1, sizeof *sorted);
    if (!s->names || !sorted) {
        free(sorted);
        pg_motion_jointset_free(s);
        return pg_err_fail(err, "out of memory for a joint set of %zu names", n);
    }
    for (size_t i = 0; i < n; i++)
        sorted[i] = (named_pos){names[i], i};
    qsort(sorted, n, sizeof *sorted, cmp_named_pos);
    /* The duplicate reported is the earliest repeat in list order, as a
     * forward scan would find it. */
    size_t dup = n;
    for (size_t i = 1; i < n; i++)
        if (strcmp(sorted[i - 1].name, sorted[i].name) == 0 &&
            (i < 2 || strcmp(sorted[i - 2].name, sorted[i].name) != 0) && sorted[i].pos < dup)
            dup = sorted[i].pos;
    free(sorted);
    if (dup < n) {
        pg_motion_jointset_free(s);
        return pg_err_fail(err, "joint '%s' is listed twice", names[dup]);
    }
    for (size_t i = 0; i < n; i++) {
        s->names[i] = strdup(names[i]);
        if (!s->names[i]) {
            pg_motion_jointset_free(s);
            return pg_err_fail(err, "out of memory");
        }
        s->n = i + 1;
    }
    return 0;
}

int pg_motion_jointset_builtin(pg_jointset *s, const char *which, pg_err *err)
{
    if (strcmp(which, "J26") == 0)
        return pg_motion_jointset_from_names(s, J26, COUNT(J26), err);
    if (strcmp(which, "J25") == 0)
        return pg_motion_jointset_from_names(s, J25, COUNT(J25), err);
    if (strcmp(which, "VQ18") == 0)
        return pg_motion_jointset_from_names(s, VQ18, COUNT(VQ18), err);
    s->n = 0;
    s->names = NULL;
    return pg_err_fail(err, "unknown joint set '%s': expected J26, J25 or VQ18", which);
}

int pg_motion_jointset_all(pg_jointset *s, const pg_bvh *b, pg_err *err)
{
    size_t n = 0;
    const char **names = calloc(b->njoints ? b->njoints : 1, sizeof *names);
    if (!names)
        return pg_err_fail(err, "out of memory");
    for (size_t j = 0; j < b->njoints; j++)
        if (!b->joints[j].is_end_site)
            names[n++] = b->joints[j].name;
    /* duplicate names in a skeleton would be refused here, which is right:
     * features are matched by joint name */
    int rc = pg_motion_jointset_from_names(s, names, n, err);
    free(names);
    return rc;
}

void pg_motion_jointset_free(pg_jointset *s)
{
    if (!s)
        return;
    for (size_t i = 0; i < s->n; i++)
        free(s->names[i]);
    free(s->names);
    s->names = NULL;
    s->n = 0;
}

int pg_motion_jointset_resolve(const pg_jointset *s, const pg_bvh *b, const char *file,
                        const char *what, size_t *idx, pg_err *err)
{
    /* the skeleton's joints sorted by (name, index): the first of equal
     * names wins, as pg_bvh_find would have it */
    named_pos *sorted = calloc(b->njoints ? b->njoints : 1, sizeof *sorted);
    if (!sorted)
        return pg_err_fail(err, "out of memory");
    for (size_t j = 0; j < b->njoints; j++)
        sorted[j] = (named_pos){b->joints[j].name, j};
    qsort(sorted, b->njoints, sizeof *sorted, cmp_named_pos);
    for (size_t i = 0; i < s->n; i++) {
        size_t lo = 0, hi = b->njoints; /* lower bound of the name */
        while (lo < hi) {
            size_t mid = lo + (hi - lo) / 2;
            if (strcmp(sorted[mid].name, s->names[i]) < 0)
                lo = mid + 1;
            else
                hi = mid;
        }
        if (lo == b->njoints || strcmp(sorted[lo].name, s->names[i]) != 0) {
            free(sorted);
            return pg_err_fail(err, "%s: joint '%s' of the %s joint set is not in the skeleton", file,
                           s->names[i], what);
        }
        idx[i] = sorted[lo].pos;
    }
    free(sorted);
    return 0;
}

/* ---- joints files ---- */

static void jointsets_zero(pg_jointsets *js) { memset(js, 0, sizeof *js); }

int pg_motion_jointsets_default(pg_jointsets *js, pg_err *err)
{
    jointsets_zero(js);
    if (pg_motion_jointset_builtin(&js->positions, "J26", err) != 0 ||
        pg_motion_jointset_builtin(&js->rotations, "J25", err) != 0 ||
        pg_motion_jointset_builtin(&js->vq, "VQ18", err) != 0) {
        pg_motion_jointsets_free(js);
        return -1;
    }
    return 0;
}

void pg_motion_jointsets_free(pg_jointsets *js)
{
    if (!js)
        return;
    pg_motion_jointset_free(&js->positions);
    pg_motion_jointset_free(&js->rotations);
    pg_motion_jointset_free(&js->vq);
    jointsets_zero(js);
}

/* A growable list of names borrowed from the text being parsed. */
typedef struct namelist {
    char **v;
    size_t n, cap;
} namelist;

static int namelist_push(namelist *l, char *s)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? l->cap * 2 : 32;
        char **v = realloc(l->v, cap * sizeof *v);
        if (!v)
            return -1;
        l->v = v;
        l->cap = cap;
    }
    l->v[l->n++] = s;
    return 0;
}

int pg_motion_jointsets_parse(pg_jointsets *js, const char *text, size_t len, const char *name,
                       pg_err *err)
{
    static const char *const sections[3] = {"positions", "rotations", "vq"};
    if (pg_motion_jointsets_default(js, err) != 0)
        return -1;
    char *copy = malloc(len + 1);
    namelist lists[3] = {{0}};
    int seen[3] = {0, 0, 0}, star[3] = {0, 0, 0}, seenline[3] = {0, 0, 0};
    int rc = -1, cur = -1;
    if (!copy) {
        pg_err_fail(err, "out of memory");
        goto done;
    }
    memcpy(copy, text, len);
    copy[len] = '\0';
    size_t line = 1;
    char *p = copy, *end = copy + len;
    while (p < end) {
        if (*p == '\n') {
            line++;
            p++;
            continue;
        }
        if (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\f' || *p == '\v') {
            p++;
            continue;
        }
        if (*p == '\0') {
            pg_err_fail(err, "%s:%zu: unexpected NUL byte: expected a text file", name, line);
            goto done;
        }
        if (*p == '#') {
            while (p < end && *p != '\n')
                p++;
            continue;
        }
        char *tok = p;
        while (p < end && !(*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n' || *p == '\f' ||
                            *p == '\v' || *p == '\0'))
            p++;
        int at_nl = (p < end && *p == '\n');
        if (p < end && *p != '\0') /* a NUL is left for the check above */
            *p++ = '\0';
        if (tok[0] == '[') {
            int k;
            for (k = 0; k < 3; k++) {
                size_t sl = strlen(sections[k]);
                if (strncmp(tok + 1, sections[k], sl) == 0 && tok[1 + sl] == ']' &&
                    tok[2 + sl] == '\0')
                    break;
            }
            if (k == 3) {
                pg_err_fail(err, "%s:%zu: unknown section '%s': expected [positions], [rotations] or [vq]",
                        name, line, tok);
                goto done;
            }
            if (seen[k]) {
                pg_err_fail(err, "%s:%zu: section [%s] appears twice", name, line, sections[k]);
                goto done;
            }
            seen[k] = 1;
            seenline[k] = (int)line;
            cur = k;
        } else if (cur < 0) {
            pg_err_fail(err, "%s:%zu: joint name '%s' before any section: expected [positions], "
                         "[rotations] or [vq] first", name, line, tok);
            goto done;
        } else if (strcmp(tok, "*") == 0) {
            star[cur] = 1;
        } else if (namelist_push(&lists[cur], tok) != 0) {
            pg_err_fail(err, "out of memory");
            goto done;
        }
        if (at_nl)
            line++;
    }
    for (int k = 0; k < 3; k++) {
        if (!seen[k])
            continue;
        if (lists[k].n == 0 && !star[k]) {
            pg_err_fail(err, "%s:%d: section [%s] lists no joints: expected names or *", name,
                    seenline[k], sections[k]);
            goto done;
        }
        if (star[k] && lists[k].n) {
            pg_err_fail(err, "%s:%d: section [%s] mixes * with names: expected one or the other", name,
                    seenline[k], sections[k]);
            goto done;
        }
        pg_jointset *set = k == 0 ? &js->positions : k == 1 ? &js->rotations : &js->vq;
        int *all = k == 0 ? &js->positions_all : k == 1 ? &js->rotations_all : &js->vq_all;
        pg_motion_jointset_free(set);
        *all = star[k];
        if (!star[k] &&
            pg_motion_jointset_from_names(set, (const char *const *)lists[k].v, lists[k].n, err) != 0) {
            pg_err_prefix(err, "%s: section [%s]", name, sections[k]);
            goto done;
        }
    }
    rc = 0;
done:
    for (int k = 0; k < 3; k++)
        free(lists[k].v);
    free(copy);
    if (rc != 0)
        pg_motion_jointsets_free(js);
    return rc;
}

int pg_motion_jointsets_read(pg_jointsets *js, const char *path, pg_err *err)
{
    pg_file f;
    jointsets_zero(js);
    if (pg_file_read(&f, path, (size_t)16 << 20, err) != 0)
        return -1;
    int rc = pg_motion_jointsets_parse(js, f.data, f.size, path, err);
    pg_file_free(&f);
    return rc;
}

/* ---- features ---- */

void pg_motion_opts_default(pg_motion_opts *o)
{
    memset(o, 0, sizeof *o);
    o->rot6d_conv = PG_ROT_EXTRINSIC;
    o->vq_conv = PG_ROT_EXTRINSIC;
}

int pg_motion_smooth_dt(double frame_time, double *dt, pg_err *err)
{
    if (!(isfinite(frame_time) && frame_time > 0))
        return pg_err_fail(err, "frame time %g s: expected a positive value", frame_time);
    double fps = 1.0 / frame_time;
    double r = floor(fps + 0.5);
    *dt = (r >= 1 && fabs(fps - r) < 0.01) ? 1.0 / r : frame_time;
    return 0;
}

void pg_motion_feature_free(pg_feature *f)
{
    if (!f)
        return;
    pg_mat_free(&f->m);
    pg_mat_labels_free(&f->labels);
}

void pg_motion_free(pg_motion *m)
{
    if (!m)
        return;
    for (int i = 0; i < PG_MOTION_NFEATURES; i++)
        pg_motion_feature_free(&m->f[i]);
}

static void feature_zero(pg_feature *f) { memset(f, 0, sizeof *f); }

/* Allocates the matrix and labels of a feature. */
static int feature_init(pg_feature *f, const char *name, size_t rows, size_t cols, pg_err *err)
{
    feature_zero(f);
    snprintf(f->name, sizeof f->name, "%s", name);
    if (pg_mat_init(&f->m, rows, cols, err) != 0)
        return -1;
    if (pg_mat_labels_init(&f->labels, cols, err) != 0) {
        pg_mat_free(&f->m);
        return -1;
    }
    return 0;
}

/* Labels "<joint><suffix[k]>" for joint-major groups. */
static int joint_labels(pg_mat_labels *l, const pg_bvh *b, const size_t *idx, size_t n,
                        const char *const *suffix, size_t per, pg_err *err)
{
    for (size_t i = 0; i < n; i++)
        for (size_t k = 0; k < per; k++)
            if (pg_mat_labels_setf(l, i * per + k, err, "%s.%s", b->joints[idx[i]].name, suffix[k]) != 0)
                return -1;
    return 0;
}

static void to_float(pg_mat *m, const double *src)
{
    for (size_t i = 0; i < m->rows * m->cols; i++)
        m->data[i] = (float)src[i];
}

int pg_motion_positions(const pg_bvh *b, const size_t *idx, size_t n, double **pos, pg_err *err)
{
    *pos = NULL;
    size_t cols = 3 * n;
    if (b->nframes && cols && b->nframes > ((size_t)1 << 34) / sizeof(double) / cols)
        return pg_err_fail(err, "%zu frames x %zu joints is too large", b->nframes, n);
    double *p = malloc((b->nframes * cols > 0 ? b->nframes * cols : 1) * sizeof *p);
    if (!p)
        return pg_err_fail(err, "out of memory for positions");
    if (pg_fk_positions(b, idx, n, p, err) != 0) {
        free(p);
        return -1;
    }
    *pos = p;
    return 0;
}

int pg_motion_velocities_from(const double *pos, size_t rows, size_t cols, double dt, double fc,
                              double *vel, pg_err *err)
{
    pg_butter bw;
    if (pg_butter_design(&bw, fc, dt, err) != 0)
        return -1;
    if (rows == 0)
        return 0;
    /* v[0] = 0, v[t] = p[t] - p[t-1] */
    for (size_t c = 0; c < cols; c++)
        vel[c] = 0.0;
    for (size_t t = 1; t < rows; t++)
        for (size_t c = 0; c < cols; c++)
            vel[t * cols + c] = pos[t * cols + c] - pos[(t - 1) * cols + c];
    return pg_butter_columns(&bw, vel, rows, cols, err);
}

int pg_motion_rot6d(const pg_bvh *b, const size_t *idx, size_t n, pg_rot_conv conv,
                    pg_feature *out, pg_err *err)
{
    static const char *const sfx[6] = {"a1x", "a1y", "a1z", "a2x", "a2y", "a2z"};
    const char *name = conv == PG_ROT_EXTRINSIC ? "rot6d" : "rot6d_intrinsic";
    if (feature_init(out, name, b->nframes, 6 * n, err) != 0)
        return -1;
    if (joint_labels(&out->labels, b, idx, n, sfx, 6, err) != 0) {
        pg_motion_feature_free(out);
        return -1;
    }
    for (size_t f = 0; f < b->nframes; f++) {
        float *row = pg_mat_row(&out->m, f);
        for (size_t i = 0; i < n; i++) {
            double R[9], six[6];
            pg_fk_local_rotation(b, idx[i], f, conv, R);
            pg_rot_to_6d(R, six);
            for (int k = 0; k < 6; k++)
                row[6 * i + (size_t)k] = (float)six[k];
        }
    }
    return 0;
}

int pg_motion_rotvec(const pg_bvh *b, const size_t *idx, size_t n, pg_rot_conv conv,
                     pg_feature *out, pg_err *err)
{
    static const char *const sfx[3] = {"rx", "ry", "rz"};
    const char *name = conv == PG_ROT_EXTRINSIC ? "vq_rotvec" : "vq_rotvec_intrinsic";
    if (feature_init(out, name, b->nframes, 3 * n, err) != 0)
        return -1;
    if (joint_labels(&out->labels, b, idx, n, sfx, 3, err) != 0) {
        pg_motion_feature_free(out);
        return -1;
    }
    for (size_t f = 0; f < b->nframes; f++) {
        float *row = pg_mat_row(&out->m, f);
        for (size_t i = 0; i < n; i++) {
            double R[9], rv[3];
            pg_fk_local_rotation(b, idx[i], f, conv, R);
            pg_rot_to_rotvec(R, rv);
            for (int k = 0; k < 3; k++)
                row[3 * i + (size_t)k] = (float)rv[k];
        }
    }
    return 0;
}

int pg_motion_rootvel(const pg_feature *rot6d, const pg_feature *velocities, const char *root,
                      pg_feature *out, pg_err *err)
{
    static const char *const sfx[3] = {"vx", "vy", "vz"};
    long col[3];
    for (int k = 0; k < 3; k++) {
        char lab[300];
        snprintf(lab, sizeof lab, "%s.%s", root, sfx[k]);
        col[k] = pg_mat_labels_find(&velocities->labels, lab);
        if (col[k] < 0)
            return pg_err_fail(err, "velocities have no column '%s'", lab);
    }
    if (rot6d->m.rows != velocities->m.rows)
        return pg_err_fail(err, "rot6d has %zu rows, velocities %zu: expected the same", rot6d->m.rows,
                       velocities->m.rows);
    size_t rows = rot6d->m.rows, c6 = rot6d->m.cols;
    if (feature_init(out, "rot6d_rootvel", rows, c6 + 3, err) != 0)
        return -1;
    for (size_t i = 0; i < c6; i++)
        if (pg_mat_labels_setf(&out->labels, i, err, "%s", rot6d->labels.names[i]) != 0)
            goto fail;
    for (int k = 0; k < 3; k++)
        if (pg_mat_labels_setf(&out->labels, c6 + (size_t)k, err, "%s",
                           velocities->labels.names[col[k]]) != 0)
            goto fail;
    for (size_t t = 0; t < rows; t++) {
        float *o = pg_mat_row(&out->m, t);
        memcpy(o, pg_mat_row(&rot6d->m, t), c6 * sizeof *o);
        for (int k = 0; k < 3; k++)
            o[c6 + (size_t)k] = pg_mat_row(&velocities->m, t)[col[k]];
    }
    return 0;
fail:
    pg_motion_feature_free(out);
    return -1;
}

/* Resolves one joint set (or "*") against the skeleton. */
static int resolve_set(const pg_jointset *set, int all, const pg_bvh *b, const char *file,
                       const char *what, size_t **idx, size_t *n, pg_err *err)
{
    pg_jointset tmp = {0, NULL};
    const pg_jointset *s = set;
    *idx = NULL;
    *n = 0;
    if (all) {
        if (pg_motion_jointset_all(&tmp, b, err) != 0)
            return pg_err_prefix(err, "%s", file);
        s = &tmp;
    }
    *idx = malloc((s->n ? s->n : 1) * sizeof **idx);
    if (!*idx) {
        pg_motion_jointset_free(&tmp);
        return pg_err_fail(err, "out of memory");
    }
    if (pg_motion_jointset_resolve(s, b, file, what, *idx, err) != 0) {
        free(*idx);
        *idx = NULL;
        pg_motion_jointset_free(&tmp);
        return -1;
    }
    *n = s->n;
    pg_motion_jointset_free(&tmp);
    return 0;
}

int pg_motion_compute(pg_motion *out, const pg_bvh *b, const char *file,
                      const pg_motion_opts *opts, pg_err *err)
{
    pg_motion_opts dflt;
    pg_jointsets djs;
    int have_djs = 0, rc = -1;
    size_t *ip = NULL, *ir = NULL, *iv = NULL, np = 0, nr = 0, nv = 0;
    double *pos = NULL, *vel = NULL;
    memset(out, 0, sizeof *out);
    if (!opts) {
        pg_motion_opts_default(&dflt);
        opts = &dflt;
    }
    const pg_jointsets *js = opts->joints;
    if (!js) {
        if (pg_motion_jointsets_default(&djs, err) != 0)
            return -1;
        have_djs = 1;
        js = &djs;
    }
    if (pg_fk_check(b, err) != 0) {
        pg_err_prefix(err, "%s", file);
        goto done;
    }
    double dt = opts->smooth_dt;
    if (dt == 0 && pg_motion_smooth_dt(b->frame_time, &dt, err) != 0) {
        pg_err_prefix(err, "%s", file);
        goto done;
    }
    double fc = opts->smooth_fc != 0 ? opts->smooth_fc : PG_BUTTER_FC;
    out->smooth_dt = dt;
    if (resolve_set(&js->positions, js->positions_all, b, file, "positions", &ip, &np, err) != 0 ||
        resolve_set(&js->rotations, js->rotations_all, b, file, "rotations", &ir, &nr, err) != 0 ||
        resolve_set(&js->vq, js->vq_all, b, file, "vq", &iv, &nv, err) != 0)
        goto done;

    static const char *const psfx[3] = {"x", "y", "z"}, *const vsfx[3] = {"vx", "vy", "vz"};
    size_t cols = 3 * np;
    if (b->nframes && cols && b->nframes > ((size_t)1 << 34) / sizeof(double) / cols) {
        pg_err_fail(err, "%s: %zu frames x %zu joints is too large", file, b->nframes, np);
        goto done;
    }
    pos = malloc((b->nframes * cols > 0 ? b->nframes * cols : 1) * sizeof *pos);
    vel = malloc((b->nframes * cols > 0 ? b->nframes * cols : 1) * sizeof *vel);
    if (!pos || !vel) {
        pg_err_fail(err, "out of memory for positions");
        goto done;
    }
    pg_feature *fp = &out->f[PG_MOTION_POSITIONS], *fv = &out->f[PG_MOTION_VELOCITIES];
    pg_feature *fr = &out->f[PG_MOTION_ROT6D], *fq = &out->f[PG_MOTION_VQ_ROTVEC];
    static const char *const rsfx[6] = {"a1x", "a1y", "a1z", "a2x", "a2y", "a2z"};
    static const char *const qsfx[3] = {"rx", "ry", "rz"};
    if (feature_init(fp, "positions", b->nframes, cols, err) != 0 ||
        joint_labels(&fp->labels, b, ip, np, psfx, 3, err) != 0 ||
        feature_init(fv, "velocities", b->nframes, cols, err) != 0 ||
        joint_labels(&fv->labels, b, ip, np, vsfx, 3, err) != 0 ||
        feature_init(fr, opts->rot6d_conv == PG_ROT_EXTRINSIC ? "rot6d" : "rot6d_intrinsic",
                     b->nframes, 6 * nr, err) != 0 ||
        joint_labels(&fr->labels, b, ir, nr, rsfx, 6, err) != 0 ||
        feature_init(fq, opts->vq_conv == PG_ROT_EXTRINSIC ? "vq_rotvec" : "vq_rotvec_intrinsic",
                     b->nframes, 3 * nv, err) != 0 ||
        joint_labels(&fq->labels, b, iv, nv, qsfx, 3, err) != 0)
        goto done;

    /* One pass over the frames: the trigonometry of each joint's channels
     * is shared by FK, the 6D and the rotation vectors. */
    size_t *il = malloc((nr + nv ? nr + nv : 1) * sizeof *il);
    if (!il) {
        pg_err_fail(err, "out of memory");
        goto done;
    }
    memcpy(il, ir, nr * sizeof *il);
    memcpy(il + nr, iv, nv * sizeof *il);
    pg_fk_plan plan;
    int prc = pg_fk_plan_init(&plan, b, ip, np, il, nr + nv, err);
    free(il);
    if (prc != 0) {
        pg_err_prefix(err, "%s", file);
        goto done;
    }
    for (size_t f = 0; f < b->nframes; f++) {
        pg_fk_plan_frame(&plan, f);
        double *po = pos + f * cols;
        for (size_t i = 0; i < np; i++)
            memcpy(po + 3 * i, plan.P + 3 * ip[i], 3 * sizeof *po);
        const double *R6 = opts->rot6d_conv == PG_ROT_EXTRINSIC ? plan.Rext : plan.Rint;
        float *row = pg_mat_row(&fr->m, f);
        for (size_t i = 0; i < nr; i++) {
            double six[6];
            pg_rot_to_6d(R6 + 9 * ir[i], six);
            for (int k = 0; k < 6; k++)
                row[6 * i + (size_t)k] = (float)six[k];
        }
        const double *RQ = opts->vq_conv == PG_ROT_EXTRINSIC ? plan.Rext : plan.Rint;
        row = pg_mat_row(&fq->m, f);
        for (size_t i = 0; i < nv; i++) {
            double rv[3];
            pg_rot_to_rotvec(RQ + 9 * iv[i], rv);
            for (int k = 0; k < 3; k++)
                row[3 * i + (size_t)k] = (float)rv[k];
        }
    }
    pg_fk_plan_free(&plan);
    if (pg_motion_velocities_from(pos, b->nframes, cols, dt, fc, vel, err) != 0) {
        pg_err_prefix(err, "%s", file);
        goto done;
    }
    to_float(&fp->m, pos);
    to_float(&fv->m, vel);
    rc = 0;
done:
    if (rc != 0)
        pg_motion_free(out);
    free(pos);
    free(vel);
    free(ip);
    free(ir);
    free(iv);
    if (have_djs)
        pg_motion_jointsets_free(&djs);
    return rc;
}

/* ---- inverse ---- */

int pg_motion_set_rot6d(pg_bvh *b, size_t j, size_t f, const double six[6], pg_rot_conv conv,
                        pg_err *err)
{
    if (j >= b->njoints || f >= b->nframes)
        return pg_err_fail(err, "joint %zu / frame %zu out of range", j, f);
    pg_joint *jt = &b->joints[j];
    pg_rot_order o;
    if (pg_rot_order_parse(&o, jt->rot_order[0] ? jt->rot_order : "-", NULL) != 0 || o.n != 3)
        return pg_err_fail(err, "joint '%s' has rotation channels '%s': expected 3 distinct axes to "
                            "write an arbitrary rotation", jt->name, jt->rot_order);
    double R[9], deg[3];
    pg_rot_from_6d(six, R);
    if (pg_rot_to_euler_deg(R, &o, conv, deg, err) != 0)
        return pg_err_prefix(err, "joint '%s'", jt->name);
    double *frame = b->motion + f * b->nchannels + jt->chan_offset;
    for (int k = 0; k < 3; k++)
        frame[jt->rot_col[k]] = deg[k];
    return 0;
}

int pg_motion_apply_rot6d(pg_bvh *b, const pg_mat *m, const pg_mat_labels *labels, pg_rot_conv conv,
                          pg_err *err)
{
    static const char *const sfx[6] = {".a1x", ".a1y", ".a1z", ".a2x", ".a2y", ".a2z"};
    if (labels->n != m->cols || m->cols % 6 != 0)
        return pg_err_fail(err, "rot6d matrix of %zu columns with %zu labels: expected 6 per joint",
                       m->cols, labels->n);
    if (m->rows != b->nframes)
        return pg_err_fail(err, "rot6d matrix has %zu rows, the BVH %zu frames: expected the same",
                       m->rows, b->nframes);
    size_t nj = m->cols / 6;
    for (size_t i = 0; i < nj; i++) {
        /* the joint name is the first label minus ".a1x"; the group must be complete */
        const char *l0 = labels->names[6 * i];
        size_t ln = strlen(l0);
        if (ln <= 4 || strcmp(l0 + ln - 4, sfx[0]) != 0)
            return pg_err_fail(err, "rot6d column %zu is '%s': expected '<joint>.a1x'", 6 * i, l0);
        char name[512];
        if (ln - 4 >= sizeof name)
            return pg_err_fail(err, "rot6d column %zu: joint name too long", 6 * i);
        memcpy(name, l0, ln - 4);
        name[ln - 4] = '\0';
        for (int k = 1; k < 6; k++) {
            const char *lk = labels->names[6 * i + (size_t)k];
            size_t lkn = strlen(lk);
            if (lkn != ln || strncmp(lk, name, ln - 4) != 0 || strcmp(lk + ln - 4, sfx[k]) != 0)
                return pg_err_fail(err, "rot6d column %zu is '%s': expected '%s%s'", 6 * i + (size_t)k,
                               lk, name, sfx[k]);
        }
        long j = pg_bvh_find(b, name);
        if (j < 0)
            return pg_err_fail(err, "rot6d joint '%s' is not in the skeleton", name);
        for (size_t f = 0; f < m->rows; f++) {
            const float *row = pg_mat_row(m, f) + 6 * i;
            double six[6];
            for (int k = 0; k < 6; k++)
                six[k] = row[k];
            if (pg_motion_set_rot6d(b, (size_t)j, f, six, conv, err) != 0)
                return -1;
        }
    }
    return 0;
}
