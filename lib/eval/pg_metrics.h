/* pg_metrics: the objective motion metrics the GENEA challenge reports
 * (SPEC §8), computed from joint positions: average acceleration, average
 * jerk, per-joint histograms of joint speeds and the Hellinger distance
 * between the histograms of two motion sets.
 *
 * Definitions follow the organisers' genea_numerical_evaluations scripts
 * (docs/pg-metrics.md quotes them and lists the differences):
 *
 *   positions  P: rows T (frames) x cols 3J (x, y, z of each joint), cm
 *   order-n difference  D_n[t] = np.diff(P, n)[t] (n = 1, 2, 3), computed
 *              as repeated first differences in the same order as numpy
 *   per-joint average  A_n[j] = fps^n * mean_t |D_n[t, joint j]|
 *   clip value  mean_j A_n[j]   (n = 2: acceleration, n = 3: jerk)
 *   speeds     s[t, j] = fps * |D_1[t, joint j]|, t = 0 .. T-2 (cm/s)
 *   histogram  bin edges e_i = i * w for i = 0 .. K, K = ceil((max + w) / w) - 1
 *              (numpy.arange(0, max + w, w): e_K = max when max is a multiple
 *              of w, else the next multiple); bin i counts e_i <= s < e_{i+1},
 *              the last bin also s == e_K; speeds above e_K are dropped (as
 *              numpy.histogram does) unless the overflow bin is asked for
 *   Hellinger  H(p, q) = sqrt(1 - sum_i sqrt(p_i q_i)), p and q the two
 *              histograms each divided by its own total
 *
 * The library only computes: no I/O, no globals. Positions are doubles
 * (FK output); float32 positions lose the small differences jerk is made of
 * (pg_metrics_mat_to_double converts a pg_mat). Every function checks its
 * input: too few frames for the difference order, a width that is not a
 * multiple of 3, a non-finite value (named by row and column), a frame rate
 * that is not positive. */
#ifndef PG_METRICS_H
#define PG_METRICS_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"
#include "util/pg_mat.h"

/* GENEA's histogram defaults: calc_histogram.py's range (bins
 * numpy.arange(0, 49 + w, w)) and the bin width of the histogram file its
 * hellinger_distance.py reads by default (hmd_vel_0.05.csv). */
#define PG_METRICS_BIN_WIDTH 0.05
#define PG_METRICS_MAX_SPEED 49.0
/* The frame rate the GENEA scripts hard-code (their * 30 factors). */
#define PG_METRICS_FPS 30.0

/* Checks a positions array: rows >= min_rows, cols a positive multiple of
 * 3, every value finite, fps > 0 and finite. `what` names the data in
 * messages (e.g. the file) and `need` says what needs min_rows frames
 * ("average jerk"). */
int pg_metrics_check(const double *pos, size_t rows, size_t cols, double fps, size_t min_rows,
                     const char *what, const char *need, pg_err *err);

/* Average norm of the order-n difference (n = 1 speed, 2 acceleration,
 * 3 jerk), scaled by fps^n: per_joint[j] (cols/3 values; may be NULL) and
 * their mean over joints in *mean. Needs rows >= n + 1. */
int pg_metrics_avg_diff(const double *pos, size_t rows, size_t cols, double fps, int order,
                        const char *what, double *per_joint, double *mean, pg_err *err);
/* The two the challenge reports: n = 2 (rows >= 3) and n = 3 (rows >= 4). */
int pg_metrics_acceleration(const double *pos, size_t rows, size_t cols, double fps,
                            const char *what, double *per_joint, double *mean, pg_err *err);
int pg_metrics_jerk(const double *pos, size_t rows, size_t cols, double fps, const char *what,
                    double *per_joint, double *mean, pg_err *err);

/* Joint speeds: out[t * (cols/3) + j] = fps * |P[t+1, j] - P[t, j]| for
 * t = 0 .. rows-2 (needs rows >= 2). */
int pg_metrics_speeds(const double *pos, size_t rows, size_t cols, double fps, const char *what,
                      double *out, pg_err *err);

/* Copies a float32 matrix into a new double array (*out, free with free()). */
int pg_metrics_mat_to_double(const pg_mat *m, double **out, pg_err *err);

/* ---- speed histograms ---- */

typedef struct pg_hist_opts {
    double bin_width; /* cm/s, > 0; PG_METRICS_BIN_WIDTH */
    double max_speed; /* cm/s, >= bin_width; PG_METRICS_MAX_SPEED (the last edge, above) */
    int overflow;     /* 1: one more bin counts every speed above the last edge */
} pg_hist_opts;

void pg_metrics_hist_opts_default(pg_hist_opts *o);

/* Per-joint speed histograms of one motion set: speeds of every clip added
 * are pooled (as the GENEA script concatenates the speeds of a folder's
 * files; differences never span two clips). */
typedef struct pg_speed_hist {
    size_t njoints;
    size_t nedges;     /* K + 1 edges e_i = i * w */
    size_t nbins;      /* K, plus 1 with the overflow bin (the last one) */
    pg_hist_opts opts;
    int64_t *counts;   /* njoints x nbins, joint-major */
    int64_t *dropped;  /* per joint: speeds above the last edge not counted */
    int64_t samples;   /* speeds per joint added so far */
} pg_speed_hist;

/* Validates opts (bin width > 0, max >= width, at most 10^7 bins). */
int pg_metrics_speed_hist_init(pg_speed_hist *h, size_t njoints, const pg_hist_opts *opts, pg_err *err);
void pg_metrics_speed_hist_free(pg_speed_hist *h);
/* Lower edge of bin i (the overflow bin starts at the last edge). */
double pg_metrics_speed_hist_edge(const pg_speed_hist *h, size_t i);
/* The bin of a speed: 0 .. nbins-1, or -1 when it is dropped. */
long pg_metrics_speed_hist_bin(const pg_speed_hist *h, double speed);
/* Adds the speeds of one clip (cols / 3 must equal h->njoints, rows >= 2). */
int pg_metrics_speed_hist_add(pg_speed_hist *h, const double *pos, size_t rows, size_t cols, double fps,
                      const char *what, pg_err *err);
/* dst += src (same joints and bins). */
int pg_metrics_speed_hist_merge(pg_speed_hist *dst, const pg_speed_hist *src, pg_err *err);
/* Sum over joints (h->nbins values): the GENEA script's "Total" column,
 * which is what its Hellinger distance compares. */
void pg_metrics_speed_hist_total(const pg_speed_hist *h, int64_t *out);

/* ---- Hellinger distance ---- */

/* H(p, q) of two count vectors of n bins, each normalised by its own sum.
 * An empty histogram (all zero) has no distribution: error. Rounding can
 * make 1 - sum sqrt(p q) slightly negative; it is clamped to 0 (numpy
 * would give NaN). Identical histograms give exactly 0, disjoint ones 1. */
int pg_metrics_hellinger(const int64_t *p, const int64_t *q, size_t n, double *out, pg_err *err);
/* The same for non-negative weights (e.g. normalised histograms). */
int pg_metrics_hellinger_weights(const double *p, const double *q, size_t n, double *out, pg_err *err);

/* Distances between two histogram sets with the same joints and bins:
 * *total between their Total columns (the GENEA number; may be NULL),
 * per_joint[j] (may be NULL; NaN where either joint's histogram is empty)
 * and *joint_mean, the mean over the joints where both are non-empty
 * (*joints_used of them; NaN when none). Fails when a Total is empty. */
int pg_metrics_speed_hist_hellinger(const pg_speed_hist *a, const pg_speed_hist *b, double *total,
                            double *per_joint, double *joint_mean, size_t *joints_used,
                            pg_err *err);

/* ---- across clips ---- */

/* Mean and population standard deviation (numpy.std, ddof = 0, as the
 * GENEA script reports "mean +- std" over clips) of n values; n = 0 gives
 * NaN for both. */
void pg_metrics_mean_std(const double *v, size_t n, double *mean, double *std);

#endif
