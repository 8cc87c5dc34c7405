/* pg_metrics: see pg_metrics.h. */
#include "eval/pg_metrics.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Bounds on a histogram set's memory (counts are 8 bytes each). */
#define HIST_MAX_BINS 10000000u
#define HIST_MAX_CELLS ((size_t)1 << 26)

static const char *name_or(const char *what) { return what && *what ? what : "positions"; }

int pg_metrics_check(const double *pos, size_t rows, size_t cols, double fps, size_t min_rows,
                     const char *what, const char *need, pg_err *err)
{
    what = name_or(what);
    if (!(fps > 0) || !isfinite(fps))
        return pg_err_fail(err, "%s: frame rate %g: expected a positive number of frames per second",
                       what, fps);
    if (cols == 0 || cols % 3 != 0)
        return pg_err_fail(err, "%s: %zu columns: expected x, y, z per joint (a positive multiple of 3)",
                       what, cols);
    if (rows < min_rows)
        return pg_err_fail(err, "%s: %zu frame%s: %s needs at least %zu", what, rows,
                       rows == 1 ? "" : "s", need ? need : "this metric", min_rows);
    if (rows && !pos)
        return pg_err_fail(err, "%s: no position data", what);
    for (size_t t = 0; t < rows; t++)
        for (size_t c = 0; c < cols; c++)
            if (!isfinite(pos[t * cols + c]))
                return pg_err_fail(err, "%s: frame %zu, column %zu (joint %zu %c): value %g is not finite",
                               what, t, c, c / 3, "xyz"[c % 3], pos[t * cols + c]);
    return 0;
}

/* The order-n difference of joint j's 3 coordinates starting at frame t,
 * as numpy's repeated np.diff computes it (same operations, same order). */
static void diff_at(const double *pos, size_t cols, size_t t, size_t j, int order, double d[3])
{
    for (int a = 0; a < 3; a++) {
        double v[4];
        for (int k = 0; k <= order; k++)
            v[k] = pos[(t + (size_t)k) * cols + 3 * j + (size_t)a];
        for (int lvl = 1; lvl <= order; lvl++)
            for (int k = 0; k + lvl <= order; k++)
                v[k] = v[k + 1] - v[k];
        d[a] = v[0];
    }
}

static double norm3(const double d[3]) { return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]); }

int pg_metrics_avg_diff(const double *pos, size_t rows, size_t cols, double fps, int order,
                        const char *what, double *per_joint, double *mean, pg_err *err)
{
    static const char *const needs[] = {"", "average speed", "average acceleration",
                                        "average jerk"};
    if (order < 1 || order > 3)
        return pg_err_fail(err, "%s: difference order %d: expected 1, 2 or 3", name_or(what), order);
    if (pg_metrics_check(pos, rows, cols, fps, (size_t)order + 1, what, needs[order], err) != 0)
        return -1;
    size_t nj = cols / 3, nd = rows - (size_t)order;
    double total = 0;
    for (size_t j = 0; j < nj; j++) {
        double sum = 0;
        for (size_t t = 0; t < nd; t++) {
            double d[3];
            diff_at(pos, cols, t, j, order, d);
            sum += norm3(d);
        }
        /* mean over frames, then the frame-rate factors one by one as the
         * GENEA script multiplies them */
        double a = sum / (double)nd;
        for (int k = 0; k < order; k++)
            a *= fps;
        if (per_joint)
            per_joint[j] = a;
        total += a;
    }
    if (mean)
        *mean = total / (double)nj;
    return 0;
}

int pg_metrics_acceleration(const double *pos, size_t rows, size_t cols, double fps,
                            const char *what, double *per_joint, double *mean, pg_err *err)
{
    return pg_metrics_avg_diff(pos, rows, cols, fps, 2, what, per_joint, mean, err);
}

int pg_metrics_jerk(const double *pos, size_t rows, size_t cols, double fps, const char *what,
                    double *per_joint, double *mean, pg_err *err)
{
    return pg_metrics_avg_diff(pos, rows, cols, fps, 3, what, per_joint, mean, err);
}

int pg_metrics_speeds(const double *pos, size_t rows, size_t cols, double fps, const char *what,
                      double *out, pg_err *err)
{
    if (pg_metrics_check(pos, rows, cols, fps, 2, what, "a joint speed", err) != 0)
        return -1;
    size_t nj = cols / 3;
    for (size_t t = 0; t + 1 < rows; t++)
        for (size_t j = 0; j < nj; j++) {
            double d[3];
            diff_at(pos, cols, t, j, 1, d);
            out[t * nj + j] = norm3(d) * fps;
        }
    return 0;
}

int pg_metrics_mat_to_double(const pg_mat *m, double **out, pg_err *err)
{
    *out = NULL;
    size_t n = m->rows * m->cols;
    if (n == 0)
        return 0;
    double *d = malloc(n * sizeof *d);
    if (!d)
        return pg_err_fail(err, "out of memory converting a %zu x %zu matrix", m->rows, m->cols);
    for (size_t i = 0; i < n; i++)
        d[i] = m->data[i];
    *out = d;
    return 0;
}

/* ---- speed histograms ---- */

void pg_metrics_hist_opts_default(pg_hist_opts *o)
{
    o->bin_width = PG_METRICS_BIN_WIDTH;
    o->max_speed = PG_METRICS_MAX_SPEED;
    o->overflow = 0;
}

int pg_metrics_speed_hist_init(pg_speed_hist *h, size_t njoints, const pg_hist_opts *opts, pg_err *err)
{
    memset(h, 0, sizeof *h);
    pg_hist_opts o;
    if (opts)
        o = *opts;
    else
        pg_metrics_hist_opts_default(&o);
    if (!(o.bin_width > 0) || !isfinite(o.bin_width))
        return pg_err_fail(err, "histogram bin width %g: expected a positive number of cm/s",
                       o.bin_width);
    if (!(o.max_speed >= o.bin_width) || !isfinite(o.max_speed))
        return pg_err_fail(err, "histogram maximum speed %g: expected a number of cm/s >= the bin width %g",
                       o.max_speed, o.bin_width);
    if (njoints == 0)
        return pg_err_fail(err, "speed histogram: expected at least one joint");
    /* numpy.arange(0, max + w, w) has ceil((max + w) / w) edges */
    double ne = ceil((o.max_speed + o.bin_width) / o.bin_width);
    if (!(ne >= 2) || ne - 1 > HIST_MAX_BINS)
        return pg_err_fail(err, "histogram of %g bins (maximum %g cm/s / width %g cm/s): expected at most %u",
                       ne - 1, o.max_speed, o.bin_width, HIST_MAX_BINS);
    size_t nedges = (size_t)ne, nbins = nedges - 1 + (o.overflow ? 1 : 0);
    if (nbins > HIST_MAX_CELLS / njoints)
        return pg_err_fail(err, "speed histograms of %zu bins for %zu joints: too large (at most %zu cells)",
                       nbins, njoints, HIST_MAX_CELLS);
    h->counts = calloc(njoints * nbins, sizeof *h->counts);
    h->dropped = calloc(njoints, sizeof *h->dropped);
    if (!h->counts || !h->dropped) {
        pg_metrics_speed_hist_free(h);
        return pg_err_fail(err, "out of memory for %zu x %zu histogram bins", njoints, nbins);
    }
    h->njoints = njoints;
    h->nedges = nedges;
    h->nbins = nbins;
    h->opts = o;
    return 0;
}

void pg_metrics_speed_hist_free(pg_speed_hist *h)
{
    if (!h)
        return;
    free(h->counts);
    free(h->dropped);
    memset(h, 0, sizeof *h);
}

double pg_metrics_speed_hist_edge(const pg_speed_hist *h, size_t i)
{
    /* numpy.arange: start + i * (start + step - start), start = 0 */
    return (double)i * h->opts.bin_width;
}

long pg_metrics_speed_hist_bin(const pg_speed_hist *h, double s)
{
    size_t K = h->nedges - 1; /* regular bins */
    double last = pg_metrics_speed_hist_edge(h, K);
    if (!(s >= 0)) /* negative or NaN: not a speed */
        return -1;
    if (s > last)
        return h->opts.overflow ? (long)K : -1;
    /* numpy.histogram's searchsorted on the edges themselves: bin i holds
     * e_i <= s < e_{i+1}, the last one is closed */
    double q = floor(s / h->opts.bin_width);
    size_t k = q >= (double)(K - 1) ? K - 1 : (size_t)q;
    while (k > 0 && s < pg_metrics_speed_hist_edge(h, k))
        k--;
    while (k + 1 < K && s >= pg_metrics_speed_hist_edge(h, k + 1))
        k++;
    return (long)k;
}

int pg_metrics_speed_hist_add(pg_speed_hist *h, const double *pos, size_t rows, size_t cols, double fps,
                      const char *what, pg_err *err)
{
    if (cols && cols % 3 == 0 && cols / 3 != h->njoints) /* before reading the values */
        return pg_err_fail(err, "%s: %zu joints: the speed histograms have %zu", name_or(what),
                       cols / 3, h->njoints);
    if (pg_metrics_check(pos, rows, cols, fps, 2, what, "a speed histogram", err) != 0)
        return -1;
    for (size_t t = 0; t + 1 < rows; t++)
        for (size_t j = 0; j < h->njoints; j++) {
            double d[3];
            diff_at(pos, cols, t, j, 1, d);
            long b = pg_metrics_speed_hist_bin(h, norm3(d) * fps);
            if (b < 0)
                h->dropped[j]++;
            else
                h->counts[j * h->nbins + (size_t)b]++;
        }
    h->samples += (int64_t)(rows - 1);
    return 0;
}

static int same_shape(const pg_speed_hist *a, const pg_speed_hist *b, pg_err *err)
{
    if (a->njoints != b->njoints || a->nbins != b->nbins || a->nedges != b->nedges ||
        a->opts.bin_width != b->opts.bin_width || a->opts.overflow != b->opts.overflow)
        return pg_err_fail(err, "speed histograms differ in shape (%zu joints x %zu bins of %g vs "
                            "%zu x %zu of %g)",
                       a->njoints, a->nbins, a->opts.bin_width, b->njoints, b->nbins,
                       b->opts.bin_width);
    return 0;
}

int pg_metrics_speed_hist_merge(pg_speed_hist *dst, const pg_speed_hist *src, pg_err *err)
{
    if (same_shape(dst, src, err) != 0)
        return -1;
    for (size_t i = 0; i < dst->njoints * dst->nbins; i++)
        dst->counts[i] += src->counts[i];
    for (size_t j = 0; j < dst->njoints; j++)
        dst->dropped[j] += src->dropped[j];
    dst->samples += src->samples;
    return 0;
}

void pg_metrics_speed_hist_total(const pg_speed_hist *h, int64_t *out)
{
    for (size_t b = 0; b < h->nbins; b++)
        out[b] = 0;
    for (size_t j = 0; j < h->njoints; j++)
        for (size_t b = 0; b < h->nbins; b++)
            out[b] += h->counts[j * h->nbins + b];
}

/* ---- Hellinger distance ---- */

/* With p and q normalised, 1 - sum sqrt(p q) = sum (sqrt p - sqrt q)^2 / 2
 * exactly; the second form has no cancellation, so identical histograms
 * give exactly 0 (the first leaves ~1e-8 of rounding after the sqrt). */
static double hellinger_norm(const double *p, double ps, const double *q, double qs, size_t n)
{
    double h2 = 0;
    for (size_t i = 0; i < n; i++) {
        double d = sqrt(p[i] / ps) - sqrt(q[i] / qs);
        h2 += d * d;
    }
    h2 *= 0.5;
    if (h2 < 0)
        h2 = 0;
    if (h2 > 1)
        h2 = 1;
    return sqrt(h2);
}

int pg_metrics_hellinger_weights(const double *p, const double *q, size_t n, double *out, pg_err *err)
{
    double ps = 0, qs = 0;
    for (size_t i = 0; i < n; i++) {
        if (!(p[i] >= 0) || !isfinite(p[i]) || !(q[i] >= 0) || !isfinite(q[i]))
            return pg_err_fail(err, "Hellinger distance: bin %zu holds %g and %g: expected finite "
                                "non-negative weights",
                           i, p[i], q[i]);
        ps += p[i];
        qs += q[i];
    }
    if (!(ps > 0) || !(qs > 0))
        return pg_err_fail(err, "Hellinger distance: the %s histogram is empty (no weight in %zu bins)",
                       ps > 0 ? "second" : "first", n);
    *out = hellinger_norm(p, ps, q, qs, n);
    return 0;
}

int pg_metrics_hellinger(const int64_t *p, const int64_t *q, size_t n, double *out, pg_err *err)
{
    if (n == 0)
        return pg_err_fail(err, "Hellinger distance: expected at least one bin");
    double *w = malloc(2 * n * sizeof *w);
    if (!w)
        return pg_err_fail(err, "out of memory for a Hellinger distance of %zu bins", n);
    for (size_t i = 0; i < n; i++) {
        if (p[i] < 0 || q[i] < 0) {
            free(w);
            return pg_err_fail(err, "Hellinger distance: bin %zu holds a negative count", i);
        }
        w[i] = (double)p[i];
        w[n + i] = (double)q[i];
    }
    int rc = pg_metrics_hellinger_weights(w, w + n, n, out, err);
    free(w);
    return rc;
}

int pg_metrics_speed_hist_hellinger(const pg_speed_hist *a, const pg_speed_hist *b, double *total,
                            double *per_joint, double *joint_mean, size_t *joints_used,
                            pg_err *err)
{
    if (same_shape(a, b, err) != 0)
        return -1;
    size_t nb = a->nbins;
    int64_t *ta = malloc(2 * nb * sizeof *ta);
    if (!ta)
        return pg_err_fail(err, "out of memory for %zu histogram bins", nb);
    int64_t *tb = ta + nb;
    int rc = 0;
    if (total) {
        pg_metrics_speed_hist_total(a, ta);
        pg_metrics_speed_hist_total(b, tb);
        int64_t sa = 0, sb = 0;
        for (size_t i = 0; i < nb; i++) {
            sa += ta[i];
            sb += tb[i];
        }
        if (sa == 0 || sb == 0) {
            const pg_speed_hist *e = sa == 0 ? a : b;
            free(ta);
            if (e->samples == 0)
                return pg_err_fail(err, "Hellinger distance: the %s speed histogram set holds no speeds",
                               sa == 0 ? "first" : "second");
            return pg_err_fail(err, "Hellinger distance: every speed of the %s set is above the last "
                                "bin edge, %g cm/s (raise the maximum speed or add the overflow bin)",
                           sa == 0 ? "first" : "second", pg_metrics_speed_hist_edge(e, e->nedges - 1));
        }
        if (pg_metrics_hellinger(ta, tb, nb, total, err) != 0)
            rc = -1;
    }
    double sum = 0;
    size_t used = 0;
    for (size_t j = 0; j < a->njoints && rc == 0; j++) {
        const int64_t *pa = a->counts + j * nb, *pb = b->counts + j * nb;
        int64_t sa = 0, sb = 0;
        for (size_t i = 0; i < nb; i++) {
            sa += pa[i];
            sb += pb[i];
        }
        double h = NAN;
        if (sa > 0 && sb > 0) {
            if (pg_metrics_hellinger(pa, pb, nb, &h, err) != 0) {
                rc = -1;
                break;
            }
            sum += h;
            used++;
        }
        if (per_joint)
            per_joint[j] = h;
    }
    free(ta);
    if (rc != 0)
        return -1;
    if (joint_mean)
        *joint_mean = used ? sum / (double)used : NAN;
    if (joints_used)
        *joints_used = used;
    return 0;
}

/* ---- across clips ---- */

void pg_metrics_mean_std(const double *v, size_t n, double *mean, double *std)
{
    if (n == 0) {
        *mean = *std = NAN;
        return;
    }
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += v[i];
    double m = s / (double)n, ss = 0;
    for (size_t i = 0; i < n; i++)
        ss += (v[i] - m) * (v[i] - m);
    *mean = m;
    *std = sqrt(ss / (double)n);
}
