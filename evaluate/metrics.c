/* pg-metrics: the objective metrics the GENEA challenge reports, for
 * generated against natural motion (SPEC §8; definitions in pg_metrics.h
 * and docs/pg-metrics.md). Reads BVH files (or folders of them), computes
 * FK joint positions, per-clip average acceleration, jerk and speed, and
 * the speed histograms' Hellinger distances (per clip against the pooled
 * natural set, against the paired natural clip, and pooled generated
 * against pooled natural as the GENEA scripts report it). Prints a table or
 * JSON; with --store, writes the run into the store in one transaction. */
#include "cli/pg_cli.h"
#include "cli/pg_opt.h"
#include "motion/pg_bvh.h"
#include "dataset/pg_clipname.h"
#include "util/pg_file.h"
#include "util/pg_json.h"
#include "eval/pg_metrics.h"
#include "motion/pg_motion.h"
#include "cli/pg_progress.h"
#include "cli/pg_version.h"
#include "store/pg_metric_store.h"
#include "store/pg_store.h"

#include <dirent.h>
#include <errno.h>
#include <float.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

static const char *prog = "pg-metrics";

/* Bump when what is computed for the same files and options changes. */
#define METRICS_CODE_VERSION "metrics/1"

enum { GEN = 0, NAT = 1 };
static const char *const kind_name[2] = {"generated", "natural"};

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: pg-metrics [options] GENERATED... [--natural NATURAL...]\n"
            "Objective motion metrics as the GENEA challenge reports them: average acceleration\n"
            "and jerk of FK joint positions, and the Hellinger distance between joint-speed\n"
            "histograms of generated and natural motion.\n"
            "\n"
            "GENERATED and NATURAL are BVH files or folders of them (every *.bvh inside, sorted);\n"
            "paths after --natural are natural motion, paths after --generated (or before\n"
            "--natural) generated motion. Each generated clip is paired with the natural clip of\n"
            "the same file stem, else of the same GENEA session (see --pair-by).\n"
            "\n"
            "Options:\n"
            "      --natural                  the following paths are natural motion\n"
            "      --generated                the following paths are generated motion\n"
            "      --fps F                    frame rate for every file (default: each file's Frame\n"
            "                                 Time, rounded to an integer rate within 0.01 fps; the\n"
            "                                 files must then agree)\n"
            "  -j, --joints SET               J26 (default, SPEC §2), J25, all (every joint of the\n"
            "                                 first clip's skeleton, no End Sites) or a FILE: joint\n"
            "                                 names separated by white space (# comments), or a\n"
            "                                 joints file with a [positions] section\n"
            "  -w, --bin-width W              speed histogram bin width, cm/s (default 0.05)\n"
            "  -m, --max-speed M              last bin edge, cm/s (default 49; bins as\n"
            "                                 numpy.arange(0, M + W, W))\n"
            "      --overflow                 count speeds above M in an extra bin (default: left\n"
            "                                 out, as numpy.histogram in the GENEA scripts does)\n"
            "      --pair-by name|order       pair clips by name (default) or by argument order\n"
            "      --json                     print JSON instead of the table\n"
            "  -s, --store STORE              also write the results into the store ...\n"
            "  -n, --name RUN                 ... as run RUN (replacing an earlier run RUN)\n"
            "      --no-histograms            with --store: do not store the speed histograms\n"
            "      --accept-frame-mismatch    a Frames: count that disagrees with the data is a\n"
            "                                 warning (the frames present are used)\n"
            "  -h, --help                     show this help\n"
            "      --version                  show the version, compiler and BLAS\n"
            "Exit status: 0 done, 1 bad input (nothing is stored), 2 usage error.\n");
}

/* ---- inputs ---- */

typedef struct clip {
    char *path;
    pg_clipname cn;       /* name = file stem; session/role when GENEA-shaped */
    int kind;
    size_t frames;
    double fps;           /* the rate used */
    double acc, jerk, speed;
    double *acc_j, *jerk_j, *speed_j, *hell_j; /* per joint */
    int64_t dropped;
    pg_speed_hist hist;
    double h_pool, h_pair; /* NaN when undefined */
    long pair;             /* index of the paired natural clip, -1 */
} clip;

typedef struct pathlist {
    char **v;
    int *kind;
    size_t n, cap;
} pathlist;

static int pathlist_push(pathlist *l, const char *path, int kind)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 16;
        char **v = realloc(l->v, cap * sizeof *v);
        if (!v)
            return -1;
        l->v = v;
        int *k = realloc(l->kind, cap * sizeof *k);
        if (!k)
            return -1;
        l->kind = k;
        l->cap = cap;
    }
    l->v[l->n] = strdup(path);
    if (!l->v[l->n])
        return -1;
    l->kind[l->n++] = kind;
    return 0;
}

static void pathlist_free(pathlist *l)
{
    for (size_t i = 0; i < l->n; i++)
        free(l->v[i]);
    free(l->v);
    free(l->kind);
    memset(l, 0, sizeof *l);
}

static int is_bvh_name(const char *s)
{
    size_t n = strlen(s);
    return n > 4 && strcasecmp(s + n - 4, ".bvh") == 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* A file is one clip; a folder gives its *.bvh files in name order. */
static int expand(pathlist *out, const char *path, int kind, pg_err *e)
{
    struct stat sb;
    if (stat(path, &sb) != 0)
        return pg_err_fail(e, "%s: cannot read: %s", path, strerror(errno));
    if (!S_ISDIR(sb.st_mode)) {
        if (pathlist_push(out, path, kind) != 0)
            return pg_err_fail(e, "out of memory");
        return 0;
    }
    DIR *d = opendir(path);
    if (!d)
        return pg_err_fail(e, "%s: cannot open the folder: %s", path, strerror(errno));
    pathlist tmp = {0};
    struct dirent *de;
    int rc = 0;
    size_t plen = strlen(path);
    int slash = plen > 0 && path[plen - 1] == '/';
    while ((de = readdir(d)) != NULL) {
        if (de->d_name[0] == '.' || !is_bvh_name(de->d_name))
            continue;
        size_t n = plen + strlen(de->d_name) + 2;
        char *full = malloc(n);
        if (!full) {
            rc = pg_err_fail(e, "out of memory");
            break;
        }
        snprintf(full, n, "%s%s%s", path, slash ? "" : "/", de->d_name);
        struct stat fs;
        int regular = stat(full, &fs) == 0 && S_ISREG(fs.st_mode);
        if (regular && pathlist_push(&tmp, full, kind) != 0)
            rc = pg_err_fail(e, "out of memory");
        free(full);
        if (rc)
            break;
    }
    closedir(d);
    if (rc == 0 && tmp.n == 0)
        rc = pg_err_fail(e, "%s: no .bvh files in this folder", path);
    if (rc == 0) {
        qsort(tmp.v, tmp.n, sizeof *tmp.v, cmp_str);
        for (size_t i = 0; i < tmp.n && rc == 0; i++)
            if (pathlist_push(out, tmp.v[i], kind) != 0)
                rc = pg_err_fail(e, "out of memory");
    }
    pathlist_free(&tmp);
    return rc;
}

/* ---- joint sets ---- */

typedef struct joints_opt {
    const char *spec; /* as given */
    int all;          /* resolve per the first clip */
    pg_jointset set;
} joints_opt;

/* A joints FILE: a sectioned joints file (its [positions] set) or a plain
 * list of names, which is read as the [positions] section. */
static int joints_from_file(joints_opt *jo, const char *path, pg_err *e)
{
    pg_file f;
    if (pg_file_read(&f, path, (size_t)16 << 20, e) != 0)
        return -1;
    int sectioned = 0, at_line_start = 1, in_comment = 0;
    for (size_t i = 0; i < f.size; i++) {
        char c = f.data[i];
        if (c == '\n') {
            at_line_start = 1;
            in_comment = 0;
        } else if (in_comment || c == ' ' || c == '\t' || c == '\r') {
            continue;
        } else if (c == '#') {
            in_comment = 1;
        } else {
            if (at_line_start && c == '[') {
                sectioned = 1;
                break;
            }
            at_line_start = 0;
        }
    }
    pg_jointsets js;
    int rc;
    if (sectioned) {
        rc = pg_motion_jointsets_parse(&js, f.data, f.size, path, e);
        if (rc == 0 && !strstr(f.data, "[positions]")) {
            pg_motion_jointsets_free(&js);
            rc = pg_err_fail(e, "%s: no [positions] section: expected the joints to evaluate there "
                            "(or a plain list of names)", path);
        }
    } else {
        /* same line numbers: the section header goes on line 1 */
        static const char head[] = "[positions] ";
        size_t n = sizeof head - 1 + f.size;
        char *t = malloc(n + 1);
        if (!t) {
            pg_file_free(&f);
            return pg_err_fail(e, "out of memory");
        }
        memcpy(t, head, sizeof head - 1);
        memcpy(t + sizeof head - 1, f.data, f.size);
        t[n] = '\0';
        rc = pg_motion_jointsets_parse(&js, t, n, path, e);
        free(t);
        if (rc != 0 && strstr(e->msg, "section [positions] lists no joints"))
            snprintf(e->msg, sizeof e->msg, "%s: lists no joints: expected joint names or *",
                     path);
    }
    pg_file_free(&f);
    if (rc != 0)
        return -1;
    jo->all = js.positions_all;
    jo->set = js.positions;
    memset(&js.positions, 0, sizeof js.positions);
    pg_motion_jointsets_free(&js);
    return 0;
}

static int joints_init(joints_opt *jo, const char *spec, pg_err *e)
{
    memset(jo, 0, sizeof *jo);
    jo->spec = spec ? spec : "J26";
    if (strcmp(jo->spec, "J26") == 0 || strcmp(jo->spec, "J25") == 0)
        return pg_motion_jointset_builtin(&jo->set, jo->spec, e);
    if (strcmp(jo->spec, "all") == 0 || strcmp(jo->spec, "*") == 0) {
        jo->all = 1;
        return 0;
    }
    return joints_from_file(jo, jo->spec, e);
}

/* ---- per clip ---- */

typedef struct options {
    double fps;                 /* 0: from the files */
    joints_opt joints;
    pg_hist_opts hist;
    int pair_by_order, json, no_histograms, accept_mismatch;
    const char *store, *run;
} options;

static void clip_free(clip *c)
{
    free(c->path);
    free(c->acc_j);
    free(c->jerk_j);
    free(c->speed_j);
    free(c->hell_j);
    pg_metrics_speed_hist_free(&c->hist);
}

/* The rate of a file: its Frame Time, snapped to an integer rate like the
 * motion stage does (0.0333333 s is 30 fps). */
static int file_fps(const pg_bvh *b, const char *path, double *fps, pg_err *e)
{
    double dt;
    if (pg_motion_smooth_dt(b->frame_time, &dt, e) != 0)
        return pg_err_prefix(e, "%s", path);
    *fps = 1.0 / dt;
    return 0;
}

/* Reads a clip, computes its positions and metrics. ref_fps/ref_path: the
 * first clip's rate (0 before it) for the agreement check. */
static int clip_compute(clip *c, const options *o, const pg_jointset *js, double ref_fps,
                        const char *ref_path, pg_err *e)
{
    pg_bvh b;
    pg_bvh_opts bo = {o->accept_mismatch, 0, 0};
    if (pg_bvh_read(&b, c->path, &bo, e) != 0)
        return -1;
    int rc = -1;
    size_t nj = js->n, *idx = NULL;
    double *pos = NULL;
    double ffps = 0;
    if (file_fps(&b, c->path, &ffps, e) != 0)
        goto done;
    if (o->fps > 0) {
        c->fps = o->fps;
    } else {
        if (ref_fps > 0 && fabs(ffps - ref_fps) > 0.01) {
            pg_err_fail(e, "%s: %g fps, but %s is %g fps: every clip must have the same frame rate "
                       "(resample, or state one with --fps)",
                    c->path, ffps, ref_path, ref_fps);
            goto done;
        }
        c->fps = ffps;
    }
    c->frames = b.nframes;
    idx = malloc(nj * sizeof *idx);
    c->acc_j = malloc(nj * sizeof *c->acc_j);
    c->jerk_j = malloc(nj * sizeof *c->jerk_j);
    c->speed_j = malloc(nj * sizeof *c->speed_j);
    c->hell_j = malloc(nj * sizeof *c->hell_j);
    if (!idx || !c->acc_j || !c->jerk_j || !c->speed_j || !c->hell_j) {
        pg_err_fail(e, "out of memory");
        goto done;
    }
    if (pg_motion_jointset_resolve(js, &b, c->path, "evaluated", idx, e) != 0 ||
        pg_motion_positions(&b, idx, nj, &pos, e) != 0)
        goto done;
    size_t cols = 3 * nj;
    if (pg_metrics_jerk(pos, b.nframes, cols, c->fps, c->path, c->jerk_j, &c->jerk, e) != 0 ||
        pg_metrics_acceleration(pos, b.nframes, cols, c->fps, c->path, c->acc_j, &c->acc, e) != 0 ||
        pg_metrics_avg_diff(pos, b.nframes, cols, c->fps, 1, c->path, c->speed_j, &c->speed, e) != 0)
        goto done;
    if (pg_metrics_speed_hist_init(&c->hist, nj, &o->hist, e) != 0 ||
        pg_metrics_speed_hist_add(&c->hist, pos, b.nframes, cols, c->fps, c->path, e) != 0)
        goto done;
    c->dropped = 0;
    for (size_t j = 0; j < nj; j++)
        c->dropped += c->hist.dropped[j];
    rc = 0;
done:
    free(pos);
    free(idx);
    pg_bvh_free(&b);
    return rc;
}

/* ---- pairing ---- */

/* The session a clip belongs to: its GENEA session, else its stem. */
static const char *clip_key(const clip *c) { return c->cn.session[0] ? c->cn.session : c->cn.name; }

static void pair_by_name(clip *clips, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        clip *g = &clips[i];
        if (g->kind != GEN)
            continue;
        long same = -1, pref = -1, any = -1;
        size_t cands = 0;
        /* same role, else the main agent (what systems generate) */
        const char *want = g->cn.role[0] ? g->cn.role : "main-agent";
        for (size_t k = 0; k < n; k++) {
            const clip *r = &clips[k];
            if (r->kind != NAT)
                continue;
            if (strcmp(r->cn.name, g->cn.name) == 0) {
                same = (long)k;
                break;
            }
            if (!r->cn.session[0] || strcmp(r->cn.session, clip_key(g)) != 0)
                continue;
            cands++;
            any = (long)k;
            if (pref < 0 && strcmp(r->cn.role, want) == 0)
                pref = (long)k;
        }
        g->pair = same >= 0 ? same : pref >= 0 ? pref : cands == 1 ? any : -1;
    }
}

static int pair_by_order(clip *clips, size_t n, pg_err *e)
{
    size_t ng = 0, nn = 0;
    for (size_t i = 0; i < n; i++)
        *(clips[i].kind == GEN ? &ng : &nn) += 1;
    if (ng != nn)
        return pg_err_fail(e, "--pair-by order: %zu generated and %zu natural clips: expected as many "
                          "of each", ng, nn);
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (clips[i].kind != GEN)
            continue;
        while (clips[k].kind != NAT)
            k++;
        clips[i].pair = (long)k++;
    }
    return 0;
}

/* ---- summary ---- */

typedef struct summary {
    size_t n[2];
    double acc_m[2], acc_s[2], jerk_m[2], jerk_s[2], speed_m[2], speed_s[2];
    double hp_m[2], hp_s[2], hpair_m, hpair_s;
    size_t npair;
    pg_speed_hist pool[2];
    int have_pool[2];
    double h_total, h_joint_mean;  /* pooled generated vs pooled natural */
    size_t h_joints;
    double *h_joint;               /* per joint, pooled */
    double *acc_j[2], *jerk_j[2];  /* per joint, mean over clips */
    int64_t dropped[2], speeds[2];
} summary;

static void summary_free(summary *s)
{
    for (int k = 0; k < 2; k++) {
        pg_metrics_speed_hist_free(&s->pool[k]);
        free(s->acc_j[k]);
        free(s->jerk_j[k]);
    }
    free(s->h_joint);
}

static int summarise(summary *s, clip *clips, size_t n, size_t nj, const options *o, pg_err *e)
{
    memset(s, 0, sizeof *s);
    s->h_total = s->h_joint_mean = NAN;
    double *v = malloc((n ? n : 1) * sizeof *v);
    s->h_joint = malloc(nj * sizeof *s->h_joint);
    for (int k = 0; k < 2; k++) {
        s->acc_j[k] = calloc(nj, sizeof *s->acc_j[k]);
        s->jerk_j[k] = calloc(nj, sizeof *s->jerk_j[k]);
    }
    if (!v || !s->h_joint || !s->acc_j[0] || !s->acc_j[1] || !s->jerk_j[0] || !s->jerk_j[1]) {
        free(v);
        return pg_err_fail(e, "out of memory");
    }
    for (size_t j = 0; j < nj; j++)
        s->h_joint[j] = NAN;
    /* pooled histograms */
    for (size_t i = 0; i < n; i++) {
        int k = clips[i].kind;
        if (!s->have_pool[k]) {
            if (pg_metrics_speed_hist_init(&s->pool[k], nj, &o->hist, e) != 0)
                goto fail;
            s->have_pool[k] = 1;
        }
        if (pg_metrics_speed_hist_merge(&s->pool[k], &clips[i].hist, e) != 0)
            goto fail;
        s->n[k]++;
        s->dropped[k] += clips[i].dropped;
        s->speeds[k] += clips[i].hist.samples * (int64_t)nj;
        for (size_t j = 0; j < nj; j++) {
            s->acc_j[k][j] += clips[i].acc_j[j];
            s->jerk_j[k][j] += clips[i].jerk_j[j];
        }
    }
    for (int k = 0; k < 2; k++)
        for (size_t j = 0; j < nj && s->n[k]; j++) {
            s->acc_j[k][j] /= (double)s->n[k];
            s->jerk_j[k][j] /= (double)s->n[k];
        }
    /* per clip against the pooled natural set, and against the pair */
    for (size_t i = 0; i < n; i++) {
        clip *c = &clips[i];
        c->h_pool = c->h_pair = NAN;
        for (size_t j = 0; j < nj; j++)
            c->hell_j[j] = NAN;
        if (!s->have_pool[NAT])
            continue;
        if (c->dropped == c->hist.samples * (int64_t)nj) { /* an empty histogram */
            fprintf(stderr, "%s: warning: %s: every joint speed is above %g cm/s: no Hellinger "
                    "distance for this clip (raise --max-speed or use --overflow)\n",
                    prog, c->path, pg_metrics_speed_hist_edge(&c->hist, c->hist.nedges - 1));
            continue;
        }
        if (pg_metrics_speed_hist_hellinger(&c->hist, &s->pool[NAT], &c->h_pool, c->hell_j, NULL, NULL,
                                    e) != 0) {
            pg_err_prefix(e, "%s against the natural motion", c->path);
            goto fail;
        }
        const clip *pc = c->kind == GEN && c->pair >= 0 ? &clips[c->pair] : NULL;
        if (pc && pc->dropped == pc->hist.samples * (int64_t)nj)
            continue; /* its own warning says why */
        if (pc &&
            pg_metrics_speed_hist_hellinger(&c->hist, &clips[c->pair].hist, &c->h_pair, NULL, NULL, NULL,
                                    e) != 0) {
            pg_err_prefix(e, "%s against %s", c->path, clips[c->pair].path);
            goto fail;
        }
    }
    for (int k = 0; k < 2; k++) {
        size_t m;
#define MEAN_STD(field, mean, std)                                                             \
    m = 0;                                                                                     \
    for (size_t i = 0; i < n; i++)                                                             \
        if (clips[i].kind == k && !isnan(clips[i].field))                                      \
            v[m++] = clips[i].field;                                                           \
    pg_metrics_mean_std(v, m, &s->mean[k], &s->std[k]);
        MEAN_STD(acc, acc_m, acc_s)
        MEAN_STD(jerk, jerk_m, jerk_s)
        MEAN_STD(speed, speed_m, speed_s)
        MEAN_STD(h_pool, hp_m, hp_s)
#undef MEAN_STD
    }
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        if (clips[i].kind == GEN && !isnan(clips[i].h_pair))
            v[m++] = clips[i].h_pair;
    s->npair = m;
    pg_metrics_mean_std(v, m, &s->hpair_m, &s->hpair_s);
    for (int k = 0; k < 2; k++)
        if (s->have_pool[k] && s->have_pool[NAT] && s->dropped[k] == s->speeds[k]) {
            pg_err_fail(e, "every joint speed of the %s motion is above %g cm/s: its speed histogram is "
                       "empty (raise --max-speed or use --overflow)",
                    kind_name[k], pg_metrics_speed_hist_edge(&s->pool[k], s->pool[k].nedges - 1));
            goto fail;
        }
    if (s->have_pool[GEN] && s->have_pool[NAT] &&
        pg_metrics_speed_hist_hellinger(&s->pool[GEN], &s->pool[NAT], &s->h_total, s->h_joint,
                                &s->h_joint_mean, &s->h_joints, e) != 0) {
        pg_err_prefix(e, "the generated set against the natural set");
        goto fail;
    }
    free(v);
    return 0;
fail:
    free(v);
    return -1;
}

/* ---- output ---- */

static void fmt_num(char *b, size_t cap, double v)
{
    if (isnan(v))
        snprintf(b, cap, "-");
    else
        snprintf(b, cap, "%.6g", v);
}

static void fmt_pm(char *b, size_t cap, double m, double s)
{
    if (isnan(m))
        snprintf(b, cap, "-");
    else
        snprintf(b, cap, "%.6g +- %.4g", m, s);
}

static void print_table(const clip *clips, size_t n, const summary *s, const options *o,
                        const pg_jointset *js)
{
    size_t w = 4;
    for (size_t i = 0; i < n; i++)
        if (strlen(clips[i].cn.name) > w)
            w = strlen(clips[i].cn.name);
    char fpsb[32];
    if (o->fps > 0)
        snprintf(fpsb, sizeof fpsb, "%g fps (--fps)", o->fps);
    else
        snprintf(fpsb, sizeof fpsb, "%g fps", n ? clips[0].fps : 0.0);
    printf("# %zu joints (%s), %s; acceleration cm/s^2, jerk cm/s^3, speed cm/s;\n", js->n,
           o->joints.spec, fpsb);
    printf("# speed histograms: bins of %g cm/s up to %g cm/s%s; hellinger: against the pooled "
           "natural histogram,\n# pair_hellinger: against the paired natural clip (all joints "
           "summed, as the GENEA scripts)\n",
           o->hist.bin_width, pg_metrics_speed_hist_edge(&clips[0].hist, clips[0].hist.nedges - 1),
           o->hist.overflow ? " plus an overflow bin" : " (faster speeds left out)");
    printf("%-9s  %-*s  %7s  %12s  %12s  %10s  %9s  %14s  %s\n", "kind", (int)w, "clip", "frames",
           "acceleration", "jerk", "speed", "hellinger", "pair_hellinger", "pair");
    for (size_t i = 0; i < n; i++) {
        const clip *c = &clips[i];
        char a[32], j[32], sp[32], h[32], hp[32];
        fmt_num(a, sizeof a, c->acc);
        fmt_num(j, sizeof j, c->jerk);
        fmt_num(sp, sizeof sp, c->speed);
        fmt_num(h, sizeof h, c->h_pool);
        fmt_num(hp, sizeof hp, c->h_pair);
        printf("%-9s  %-*s  %7zu  %12s  %12s  %10s  %9s  %14s  %s\n", kind_name[c->kind], (int)w,
               c->cn.name, c->frames, a, j, sp, h, hp,
               c->kind == GEN && c->pair >= 0 ? clips[c->pair].cn.name : "-");
    }
    printf("\n%-9s  %5s  %-26s  %-26s  %-22s  %s\n", "summary", "clips",
           "acceleration (mean +- std)", "jerk (mean +- std)", "speed (mean +- std)",
           "hellinger (mean +- std)");
    for (int k = 0; k < 2; k++) {
        if (!s->n[k])
            continue;
        char a[64], j[64], sp[64], h[64];
        fmt_pm(a, sizeof a, s->acc_m[k], s->acc_s[k]);
        fmt_pm(j, sizeof j, s->jerk_m[k], s->jerk_s[k]);
        fmt_pm(sp, sizeof sp, s->speed_m[k], s->speed_s[k]);
        fmt_pm(h, sizeof h, s->hp_m[k], s->hp_s[k]);
        printf("%-9s  %5zu  %-26s  %-26s  %-22s  %s\n", kind_name[k], s->n[k], a, j, sp, h);
    }
    if (s->have_pool[NAT]) {
        char h[64];
        fmt_pm(h, sizeof h, s->hpair_m, s->hpair_s);
        printf("\npaired clips: %zu of %zu generated, pair_hellinger %s\n", s->npair, s->n[GEN], h);
        if (s->have_pool[GEN]) {
            printf("pooled Hellinger distance, generated vs natural speed histograms (all joints "
                   "summed): %.6g\n",
                   s->h_total);
            printf("mean per-joint Hellinger distance (pooled clips): %.6g over %zu joints\n",
                   s->h_joint_mean, s->h_joints);
        }
    }
}

static void json_params(pg_json *j, const options *o, const pg_jointset *js, double fps)
{
    pg_json_begin_object(j);
    if (o->fps > 0)
        pg_json_kv_num(j, "fps", o->fps);
    else
        pg_json_kv_num(j, "fps_from_files", fps);
    pg_json_kv_str(j, "joint_set", o->joints.spec);
    pg_json_key(j, "joints");
    pg_json_begin_array(j);
    for (size_t i = 0; i < js->n; i++)
        pg_json_str(j, js->names[i]);
    pg_json_end_array(j);
    pg_json_kv_num(j, "bin_width", o->hist.bin_width);
    pg_json_kv_num(j, "max_speed", o->hist.max_speed);
    pg_json_key(j, "overflow");
    pg_json_bool(j, o->hist.overflow);
    pg_json_kv_str(j, "pair_by", o->pair_by_order ? "order" : "name");
    pg_json_end_object(j);
}

static int print_json(const clip *clips, size_t n, const summary *s, const options *o,
                      const pg_jointset *js, pg_err *e)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_json_key(&j, "params");
    json_params(&j, o, js, n ? clips[0].fps : 0);
    pg_json_kv_str(&j, "code_version", METRICS_CODE_VERSION);
    pg_json_key(&j, "clips");
    pg_json_begin_array(&j);
    for (size_t i = 0; i < n; i++) {
        const clip *c = &clips[i];
        pg_json_begin_object(&j);
        pg_json_kv_str(&j, "kind", kind_name[c->kind]);
        pg_json_kv_str(&j, "clip", c->cn.name);
        pg_json_kv_str(&j, "path", c->path);
        pg_json_kv_int(&j, "frames", (long long)c->frames);
        pg_json_kv_num(&j, "acceleration", c->acc);
        pg_json_kv_num(&j, "jerk", c->jerk);
        pg_json_kv_num(&j, "speed", c->speed);
        pg_json_kv_num(&j, "hellinger_speed", c->h_pool);
        pg_json_key(&j, "pair");
        if (c->kind == GEN && c->pair >= 0)
            pg_json_str(&j, clips[c->pair].cn.name);
        else
            pg_json_num(&j, NAN); /* null */
        pg_json_kv_num(&j, "hellinger_speed_pair", c->h_pair);
        pg_json_kv_int(&j, "dropped_speeds", (long long)c->dropped);
        pg_json_end_object(&j);
    }
    pg_json_end_array(&j);
    pg_json_key(&j, "summary");
    pg_json_begin_object(&j);
    for (int k = 0; k < 2; k++) {
        if (!s->n[k])
            continue;
        pg_json_key(&j, kind_name[k]);
        pg_json_begin_object(&j);
        pg_json_kv_int(&j, "clips", (long long)s->n[k]);
        pg_json_kv_num(&j, "acceleration_mean", s->acc_m[k]);
        pg_json_kv_num(&j, "acceleration_std", s->acc_s[k]);
        pg_json_kv_num(&j, "jerk_mean", s->jerk_m[k]);
        pg_json_kv_num(&j, "jerk_std", s->jerk_s[k]);
        pg_json_kv_num(&j, "speed_mean", s->speed_m[k]);
        pg_json_kv_num(&j, "speed_std", s->speed_s[k]);
        pg_json_kv_num(&j, "hellinger_speed_mean", s->hp_m[k]);
        pg_json_kv_num(&j, "hellinger_speed_std", s->hp_s[k]);
        pg_json_kv_int(&j, "speeds", (long long)s->speeds[k]);
        pg_json_kv_int(&j, "dropped_speeds", (long long)s->dropped[k]);
        pg_json_end_object(&j);
    }
    pg_json_kv_int(&j, "paired", (long long)s->npair);
    pg_json_kv_num(&j, "hellinger_speed_pair_mean", s->hpair_m);
    pg_json_kv_num(&j, "hellinger_speed_pair_std", s->hpair_s);
    pg_json_kv_num(&j, "hellinger_speed", s->h_total);
    pg_json_kv_num(&j, "hellinger_speed_joint_mean", s->h_joint_mean);
    pg_json_key(&j, "hellinger_speed_joint");
    pg_json_begin_object(&j);
    for (size_t i = 0; i < js->n; i++)
        pg_json_kv_num(&j, js->names[i], s->h_joint[i]);
    pg_json_end_object(&j);
    pg_json_end_object(&j);
    pg_json_end_object(&j);
    if (pg_json_finish(&j, e) != 0) {
        pg_json_free(&j);
        return -1;
    }
    printf("%s\n", j.buf);
    pg_json_free(&j);
    return 0;
}

/* ---- store ---- */

static int put_metric(pg_metric_store_writer *w, const char *run, const char *clipname, int kind,
                      const char *name, double v, pg_err *e)
{
    return pg_metric_store_put(w, run, clipname, kind_name[kind], name, v, e);
}

static int put_joint(pg_metric_store_writer *w, const char *run, const char *clipname, int kind,
                     const char *joint, const char *name, double v, pg_err *e)
{
    return pg_metric_store_put_joint(w, run, clipname, kind_name[kind], joint, name, v, e);
}

static int store_rows(pg_store *s, const clip *clips, size_t n, const summary *sm,
                      const options *o, const pg_jointset *js, pg_err *e)
{
    const char *run = o->run;
    if (pg_metric_store_delete_run(s, run, e) != 0)
        return -1;
    pg_json pj;
    pg_json_init(&pj);
    json_params(&pj, o, js, n ? clips[0].fps : 0);
    if (pg_json_finish(&pj, e) != 0) {
        pg_json_free(&pj);
        return -1;
    }
    pg_metric_store_writer w;
    int rc = -1;
    if (pg_metric_store_writer_open(&w, s, e) != 0)
        goto done;
    pg_metric_store_run mr = {run, pj.buf, METRICS_CODE_VERSION, (int64_t)sm->n[GEN],
                              (int64_t)sm->n[NAT]};
    if (pg_metric_store_put_run(&w, &mr, e) != 0)
        goto done;
    for (size_t i = 0; i < n; i++) {
        const clip *c = &clips[i];
        const char *nm = c->cn.name;
        pg_metric_store_clip mc = {run, nm, kind_name[c->kind], c->path, (int64_t)c->frames, c->fps,
                                   c->kind == GEN && c->pair >= 0 ? clips[c->pair].cn.name : NULL};
        if (pg_metric_store_put_clip(&w, &mc, e) != 0)
            goto done;
        if (put_metric(&w, run, nm, c->kind, "acceleration", c->acc, e) != 0 ||
            put_metric(&w, run, nm, c->kind, "jerk", c->jerk, e) != 0 ||
            put_metric(&w, run, nm, c->kind, "speed", c->speed, e) != 0 ||
            put_metric(&w, run, nm, c->kind, "dropped_speeds", (double)c->dropped, e) != 0)
            goto done;
        if (sm->have_pool[NAT] &&
            put_metric(&w, run, nm, c->kind, "hellinger_speed", c->h_pool, e) != 0)
            goto done;
        if (c->kind == GEN && c->pair >= 0 &&
            put_metric(&w, run, nm, c->kind, "hellinger_speed_pair", c->h_pair, e) != 0)
            goto done;
        for (size_t j = 0; j < js->n; j++) {
            const char *jn = js->names[j];
            if (put_joint(&w, run, nm, c->kind, jn, "acceleration", c->acc_j[j], e) != 0 ||
                put_joint(&w, run, nm, c->kind, jn, "jerk", c->jerk_j[j], e) != 0 ||
                put_joint(&w, run, nm, c->kind, jn, "speed", c->speed_j[j], e) != 0)
                goto done;
            if (sm->have_pool[NAT] &&
                put_joint(&w, run, nm, c->kind, jn, "hellinger_speed", c->hell_j[j], e) != 0)
                goto done;
            if (o->no_histograms)
                continue;
            const pg_speed_hist *h = &c->hist;
            for (size_t b = 0; b < h->nbins; b++) {
                int64_t cnt = h->counts[j * h->nbins + b];
                if (!cnt)
                    continue;
                pg_metric_store_bin mb = {run, nm, kind_name[c->kind], jn, (int64_t)b,
                                          pg_metrics_speed_hist_edge(h, b),
                                          b + 1 < h->nedges ? pg_metrics_speed_hist_edge(h, b + 1)
                                                            : NAN,
                                          cnt};
                if (pg_metric_store_put_bin(&w, &mb, e) != 0)
                    goto done;
            }
        }
    }
    for (int k = 0; k < 2; k++) {
        if (!sm->n[k])
            continue;
        if (put_metric(&w, run, "*", k, "clips", (double)sm->n[k], e) != 0 ||
            put_metric(&w, run, "*", k, "acceleration_mean", sm->acc_m[k], e) != 0 ||
            put_metric(&w, run, "*", k, "acceleration_std", sm->acc_s[k], e) != 0 ||
            put_metric(&w, run, "*", k, "jerk_mean", sm->jerk_m[k], e) != 0 ||
            put_metric(&w, run, "*", k, "jerk_std", sm->jerk_s[k], e) != 0 ||
            put_metric(&w, run, "*", k, "speed_mean", sm->speed_m[k], e) != 0 ||
            put_metric(&w, run, "*", k, "speed_std", sm->speed_s[k], e) != 0 ||
            put_metric(&w, run, "*", k, "dropped_speeds", (double)sm->dropped[k], e) != 0)
            goto done;
        if (sm->have_pool[NAT] &&
            (put_metric(&w, run, "*", k, "hellinger_speed_mean", sm->hp_m[k], e) != 0 ||
             put_metric(&w, run, "*", k, "hellinger_speed_std", sm->hp_s[k], e) != 0))
            goto done;
        for (size_t j = 0; j < js->n; j++)
            if (put_joint(&w, run, "*", k, js->names[j], "acceleration", sm->acc_j[k][j], e) != 0 ||
                put_joint(&w, run, "*", k, js->names[j], "jerk", sm->jerk_j[k][j], e) != 0)
                goto done;
    }
    if (sm->have_pool[GEN] && sm->have_pool[NAT]) {
        if (put_metric(&w, run, "*", GEN, "hellinger_speed", sm->h_total, e) != 0 ||
            put_metric(&w, run, "*", GEN, "hellinger_speed_joint_mean", sm->h_joint_mean, e) != 0)
            goto done;
        if (sm->npair &&
            (put_metric(&w, run, "*", GEN, "hellinger_speed_pair_mean", sm->hpair_m, e) != 0 ||
             put_metric(&w, run, "*", GEN, "hellinger_speed_pair_std", sm->hpair_s, e) != 0))
            goto done;
        for (size_t j = 0; j < js->n; j++)
            if (put_joint(&w, run, "*", GEN, js->names[j], "hellinger_speed", sm->h_joint[j],
                          e) != 0)
                goto done;
    }
    rc = 0;
done:
    pg_metric_store_writer_free(&w);
    pg_json_free(&pj);
    return rc;
}

static int store_write(const clip *clips, size_t n, const summary *sm, const options *o,
                       const pg_jointset *js, pg_err *e)
{
    pg_store s;
    if (pg_store_open(&s, o->store, 0, e) != 0)
        return -1;
    int rc = -1;
    if (pg_store_begin(&s, e) == 0) {
        if (store_rows(&s, clips, n, sm, o, js, e) == 0 && pg_store_commit(&s, e) == 0)
            rc = 0;
        else
            pg_store_rollback(&s);
    }
    pg_store_close(&s);
    if (rc != 0)
        pg_err_prefix(e, "%s", o->store);
    return rc;
}

/* ---- main ---- */

int main(int argc, char **argv)
{
    enum { O_NATURAL = 256, O_GENERATED, O_FPS, O_OVERFLOW, O_PAIR, O_JSON, O_NOHIST,
           O_MISMATCH };
    static const struct option lopts[] = {
        {"natural", no_argument, NULL, O_NATURAL},
        {"generated", no_argument, NULL, O_GENERATED},
        {"fps", required_argument, NULL, O_FPS},
        {"joints", required_argument, NULL, 'j'},
        {"bin-width", required_argument, NULL, 'w'},
        {"max-speed", required_argument, NULL, 'm'},
        {"overflow", no_argument, NULL, O_OVERFLOW},
        {"pair-by", required_argument, NULL, O_PAIR},
        {"json", no_argument, NULL, O_JSON},
        {"store", required_argument, NULL, 's'},
        {"name", required_argument, NULL, 'n'},
        {"no-histograms", no_argument, NULL, O_NOHIST},
        {"accept-frame-mismatch", no_argument, NULL, O_MISMATCH},
        PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0}};
    options o;
    memset(&o, 0, sizeof o);
    pg_metrics_hist_opts_default(&o.hist);
    const char *joints_spec = NULL;
    pathlist args = {0};
    int cur = GEN, c;
    /* "-": paths come back in order (code 1), so --natural switches the
     * kind of the paths that follow it */
    while ((c = getopt_long(argc, argv, "-j:w:m:s:n:h", lopts, NULL)) != -1) {
        switch (c) {
        case 1:
            if (pathlist_push(&args, optarg, cur) != 0) {
                fprintf(stderr, "%s: out of memory\n", prog);
                return 1;
            }
            break;
        case O_NATURAL: cur = NAT; break;
        case O_GENERATED: cur = GEN; break;
        case O_FPS:
            if (pg_opt_num(optarg, DBL_TRUE_MIN, DBL_MAX, &o.fps) != 0) {
                fprintf(stderr, "%s: --fps: expected a positive frame rate, got '%s'\n", prog,
                        optarg);
                return 2;
            }
            break;
        case 'j': joints_spec = optarg; break;
        case 'w':
            if (pg_opt_num(optarg, DBL_TRUE_MIN, DBL_MAX, &o.hist.bin_width) != 0) {
                fprintf(stderr, "%s: --bin-width: expected a positive number of cm/s, got '%s'\n",
                        prog, optarg);
                return 2;
            }
            break;
        case 'm':
            if (pg_opt_num(optarg, DBL_TRUE_MIN, DBL_MAX, &o.hist.max_speed) != 0) {
                fprintf(stderr, "%s: --max-speed: expected a positive number of cm/s, got '%s'\n",
                        prog, optarg);
                return 2;
            }
            break;
        case O_OVERFLOW: o.hist.overflow = 1; break;
        case O_PAIR:
            if (strcmp(optarg, "name") == 0)
                o.pair_by_order = 0;
            else if (strcmp(optarg, "order") == 0)
                o.pair_by_order = 1;
            else {
                fprintf(stderr, "%s: --pair-by: expected name or order, got '%s'\n", prog, optarg);
                return 2;
            }
            break;
        case O_JSON: o.json = 1; break;
        case 's': o.store = optarg; break;
        case 'n': o.run = optarg; break;
        case O_NOHIST: o.no_histograms = 1; break;
        case O_MISMATCH: o.accept_mismatch = 1; break;
        case PG_VERSION_OPT:
            pathlist_free(&args);
            return pg_version_print(prog);
        case 'h':
            pathlist_free(&args);
            usage(stdout);
            return 0;
        default:
            pathlist_free(&args);
            usage(stderr);
            return 2;
        }
    }
    for (int i = optind; i < argc; i++) /* after "--" */
        if (pathlist_push(&args, argv[i], cur) != 0) {
            fprintf(stderr, "%s: out of memory\n", prog);
            return 1;
        }
    int rcode = 2;
    size_t ngen_args = 0;
    for (size_t i = 0; i < args.n; i++)
        ngen_args += args.kind[i] == GEN;
    if (ngen_args == 0) {
        fprintf(stderr, "%s: expected at least one generated BVH file or folder (see --help)\n",
                prog);
        pathlist_free(&args);
        return 2;
    }
    if (!o.store != !o.run) {
        fprintf(stderr, "%s: %s\n", prog,
                o.store ? "--store needs --name RUN (the run's name in the store)"
                        : "--name needs --store STORE");
        pathlist_free(&args);
        return 2;
    }
    if (o.run && !o.run[0]) {
        fprintf(stderr, "%s: --name: expected a non-empty run name\n", prog);
        pathlist_free(&args);
        return 2;
    }
    if (o.no_histograms && !o.store) {
        fprintf(stderr, "%s: --no-histograms is about the store: expected --store too\n", prog);
        pathlist_free(&args);
        return 2;
    }
    pg_err e = pg_cli_err();
    /* histogram options are checked before any file is read */
    pg_speed_hist probe;
    if (pg_metrics_speed_hist_init(&probe, 1, &o.hist, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pathlist_free(&args);
        return 2;
    }
    pg_metrics_speed_hist_free(&probe);

    rcode = 1;
    pathlist files = {0};
    clip *clips = NULL;
    size_t n = 0;
    summary sm;
    memset(&sm, 0, sizeof sm);
    if (joints_init(&o.joints, joints_spec, &e) != 0)
        goto fail;
    for (size_t i = 0; i < args.n; i++)
        if (expand(&files, args.v[i], args.kind[i], &e) != 0)
            goto fail;
    clips = calloc(files.n, sizeof *clips);
    if (!clips) {
        pg_err_fail(&e, "out of memory");
        goto fail;
    }
    /* names: unique within a kind (they key the store's rows) */
    for (size_t i = 0; i < files.n; i++) {
        clip *cl = &clips[i];
        cl->kind = files.kind[i];
        cl->pair = -1;
        cl->h_pool = cl->h_pair = NAN;
        cl->path = strdup(files.v[i]);
        n++;
        if (!cl->path) {
            pg_err_fail(&e, "out of memory");
            goto fail;
        }
        pg_clipname_from_path(&cl->cn, cl->path);
        for (size_t k = 0; k < i; k++)
            if (clips[k].kind == cl->kind && strcmp(clips[k].cn.name, cl->cn.name) == 0) {
                pg_err_fail(&e, "%s and %s are both %s clip '%s': expected one file per clip name",
                        clips[k].path, cl->path, kind_name[cl->kind], cl->cn.name);
                goto fail;
            }
    }
    pg_progress pr;
    pg_progress_init(&pr, prog, n);
    for (size_t i = 0; i < n; i++) {
        pg_progress_update(&pr, i, clips[i].path);
        if (i == 0 && o.joints.all) {
            /* "all": the joints of the first clip's skeleton */
            pg_bvh b;
            pg_bvh_opts bo = {o.accept_mismatch, 0, 0};
            if (pg_bvh_read(&b, clips[0].path, &bo, &e) != 0) {
                pg_progress_done(&pr);
                goto fail;
            }
            int rc = pg_motion_jointset_all(&o.joints.set, &b, &e);
            pg_bvh_free(&b);
            if (rc != 0) {
                pg_err_prefix(&e, "%s", clips[0].path);
                pg_progress_done(&pr);
                goto fail;
            }
        }
        if (clip_compute(&clips[i], &o, &o.joints.set, i ? clips[0].fps : 0, clips[0].path, &e) !=
            0) {
            pg_progress_done(&pr);
            goto fail;
        }
    }
    pg_progress_update(&pr, n, "");
    pg_progress_done(&pr);
    if (o.pair_by_order) {
        if (pair_by_order(clips, n, &e) != 0)
            goto fail;
    } else {
        pair_by_name(clips, n);
    }
    if (summarise(&sm, clips, n, o.joints.set.n, &o, &e) != 0)
        goto fail;
    for (int k = 0; k < 2; k++)
        if (sm.dropped[k] && !o.hist.overflow)
            fprintf(stderr,
                    "%s: note: %lld of %lld %s joint speeds (%.2g%%) are above %g cm/s and left out "
                    "of the histograms, as the GENEA scripts do (--overflow counts them)\n",
                    prog, (long long)sm.dropped[k], (long long)sm.speeds[k], kind_name[k],
                    100.0 * (double)sm.dropped[k] / (double)sm.speeds[k],
                    pg_metrics_speed_hist_edge(&clips[0].hist, clips[0].hist.nedges - 1));
    if (o.store && store_write(clips, n, &sm, &o, &o.joints.set, &e) != 0)
        goto fail;
    if (o.json) {
        if (print_json(clips, n, &sm, &o, &o.joints.set, &e) != 0)
            goto fail;
    } else {
        print_table(clips, n, &sm, &o, &o.joints.set);
    }
    if (fflush(stdout) != 0 || ferror(stdout)) {
        pg_err_fail(&e, "cannot write the results to standard output: %s", strerror(errno));
        goto fail;
    }
    if (o.store)
        fprintf(stderr, "%s: stored run '%s' (%zu generated, %zu natural clips) in %s\n", prog,
                o.run, sm.n[GEN], sm.n[NAT], o.store);
    rcode = 0;
    goto done;
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
done:
    summary_free(&sm);
    for (size_t i = 0; i < n; i++)
        clip_free(&clips[i]);
    free(clips);
    pathlist_free(&files);
    pathlist_free(&args);
    pg_motion_jointset_free(&o.joints.set);
    return rcode;
}
