/* Tests of the GENEA objective metrics (pg_metrics): average acceleration
 * and jerk of analytic trajectories, speed histograms binned as numpy does,
 * the Hellinger distance, and one error test per message. The parity clip
 * ties the metrics to the FK positions: the same numbers from our positions
 * and from the reference's positions.npy. */
#include "check.h"
#include "motion/pg_bvh.h"
#include "eval/pg_metrics.h"
#include "motion/pg_motion.h"
#include "util/pg_npy.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int verbose; /* PG_TEST_VERBOSE=1 prints measured values */

/* rows x 3*nj positions from f(t, j, xyz) */
typedef double (*traj_fn)(double t, size_t j, int axis, const void *arg);
static double *make_traj(size_t rows, size_t nj, double fps, traj_fn f, const void *arg)
{
    double *p = malloc(rows * nj * 3 * sizeof *p);
    for (size_t t = 0; t < rows; t++)
        for (size_t j = 0; j < nj; j++)
            for (int a = 0; a < 3; a++)
                p[(t * nj + j) * 3 + (size_t)a] = f((double)t / fps, j, a, arg);
    return p;
}

static int has(const pg_err *e, const char *s)
{
    int ok = strstr(e->msg, s) != NULL;
    if (!ok)
        fprintf(stderr, "  message was: %s\n  expected to contain: %s\n", e->msg, s);
    return ok;
}

/* ---- acceleration and jerk ---- */

static double lin_exact(double t, size_t j, int a, const void *arg)
{
    (void)arg; /* round(30 t) is the frame number: every value is exact */
    return 1.5 * (double)(j + 1) + 0.25 * (a + 1) * round(30 * t);
}
static double lin_inexact(double t, size_t j, int a, const void *arg)
{
    (void)arg;
    return 100.0 + 0.1 * (double)j - 3.7 * (a + 1) * t;
}

static void test_constant_velocity(void)
{
    pg_err e = {0};
    double *p = make_traj(50, 4, 30, lin_exact, NULL);
    double pj[4], acc = -1, jerk = -1;
    CHECK(pg_metrics_acceleration(p, 50, 12, 30, "lin", pj, &acc, &e) == 0);
    CHECK(acc == 0 && pj[0] == 0 && pj[3] == 0);
    CHECK(pg_metrics_jerk(p, 50, 12, 30, "lin", pj, &jerk, &e) == 0);
    CHECK(jerk == 0);
    /* speed: |(0.25, 0.5, 0.75)| per frame, times 30 */
    double sp;
    CHECK(pg_metrics_avg_diff(p, 50, 12, 30, 1, "lin", NULL, &sp, &e) == 0);
    CHECK_NEAR(sp, 30 * sqrt(0.0625 + 0.25 + 0.5625), 1e-12);
    free(p);

    p = make_traj(200, 3, 30, lin_inexact, NULL);
    CHECK(pg_metrics_acceleration(p, 200, 9, 30, "lin", NULL, &acc, &e) == 0);
    CHECK(pg_metrics_jerk(p, 200, 9, 30, "lin", NULL, &jerk, &e) == 0);
    /* rounding of 100-ish values (1e-14) times 30^2 / 30^3 */
    CHECK_NEAR(acc, 0, 1e-9);
    CHECK_NEAR(jerk, 0, 1e-7);
    free(p);
}

static double quad(double t, size_t j, int a, const void *arg)
{
    (void)j; (void)arg;
    return a == 0 ? t * t : 0; /* x = t^2 (cm, t in s): acceleration 2 cm/s^2 */
}
static double cubic(double t, size_t j, int a, const void *arg)
{
    (void)j; (void)arg;
    return a == 1 ? t * t * t : 0; /* y = t^3: jerk 6 cm/s^3 */
}

static void test_polynomials(void)
{
    pg_err e = {0};
    double fps = 30, acc, jerk, pj[2];
    double *p = make_traj(90, 2, fps, quad, NULL);
    CHECK(pg_metrics_acceleration(p, 90, 6, fps, "t^2", pj, &acc, &e) == 0);
    CHECK_NEAR(acc, 2, 1e-9);
    CHECK_NEAR(pj[1], 2, 1e-9);
    CHECK(pg_metrics_jerk(p, 90, 6, fps, "t^2", NULL, &jerk, &e) == 0);
    CHECK_NEAR(jerk, 0, 1e-6);
    free(p);

    /* at another frame rate the same physical motion gives the same values */
    p = make_traj(200, 2, 120, quad, NULL);
    CHECK(pg_metrics_acceleration(p, 200, 6, 120, "t^2", NULL, &acc, &e) == 0);
    CHECK_NEAR(acc, 2, 1e-7);
    free(p);

    int T = 61;
    p = make_traj((size_t)T, 2, fps, cubic, NULL);
    CHECK(pg_metrics_jerk(p, (size_t)T, 6, fps, "t^3", NULL, &jerk, &e) == 0);
    CHECK_NEAR(jerk, 6, 1e-6);
    /* second difference of (f/fps)^3 is 6 (f+1) / fps^3: mean over
     * f = 0..T-3 is 6 (T-1)/2 / fps^3, times fps^2 */
    CHECK(pg_metrics_acceleration(p, (size_t)T, 6, fps, "t^3", NULL, &acc, &e) == 0);
    CHECK_NEAR(acc, 6.0 * (T - 1) / 2 / fps, 1e-9);
    free(p);
}

typedef struct wave { double amp, freq; } wave;

static double circle(double t, size_t j, int a, const void *arg)
{
    const wave *w = arg; /* a circle in the x-z plane, radius amp */
    double ph = 2 * M_PI * w->freq * t + (double)j;
    return a == 0 ? w->amp * cos(ph) : a == 2 ? w->amp * sin(ph) : 50.0;
}
static double sine(double t, size_t j, int a, const void *arg)
{
    const wave *w = arg;
    (void)j;
    return a == 0 ? w->amp * sin(2 * M_PI * w->freq * t) : 0;
}

static void test_sinusoids(void)
{
    pg_err e = {0};
    double fps = 30, acc, jerk, sp;
    wave w = {12.0, 0.8};
    double om = 2 * M_PI * w.freq, h = 1 / fps;
    /* circle: every difference has a constant norm, exactly R (2 sin(wh/2))^n */
    double *p = make_traj(301, 3, fps, circle, &w);
    double c = 2 * sin(om * h / 2);
    CHECK(pg_metrics_avg_diff(p, 301, 9, fps, 1, "circle", NULL, &sp, &e) == 0);
    CHECK_NEAR(sp, w.amp * c * fps, 1e-9);
    CHECK(pg_metrics_acceleration(p, 301, 9, fps, "circle", NULL, &acc, &e) == 0);
    CHECK_NEAR(acc, w.amp * c * c * fps * fps, 1e-8);
    CHECK(pg_metrics_jerk(p, 301, 9, fps, "circle", NULL, &jerk, &e) == 0);
    CHECK_NEAR(jerk, w.amp * c * c * c * fps * fps * fps, 1e-6);
    /* and the continuous values R w^n within the finite-difference error */
    CHECK(fabs(acc / (w.amp * om * om) - 1) < 0.01);
    CHECK(fabs(jerk / (w.amp * om * om * om) - 1) < 0.01);
    free(p);

    /* a line sinusoid over whole periods: the averages of |A w^n sin| are
     * A w^n 2/pi */
    w.amp = 5;
    w.freq = 1.5;
    om = 2 * M_PI * w.freq;
    size_t T = 30 * 20 + 3; /* 20 s = 30 periods */
    p = make_traj(T, 1, fps, sine, &w);
    CHECK(pg_metrics_acceleration(p, T, 3, fps, "sine", NULL, &acc, &e) == 0);
    CHECK(pg_metrics_jerk(p, T, 3, fps, "sine", NULL, &jerk, &e) == 0);
    double acc_c = w.amp * om * om * 2 / M_PI, jerk_c = w.amp * om * om * om * 2 / M_PI;
    if (verbose)
        printf("sine: acceleration %.6g (continuous %.6g), jerk %.6g (continuous %.6g)\n", acc,
               acc_c, jerk, jerk_c);
    CHECK(fabs(acc / acc_c - 1) < 0.02);
    CHECK(fabs(jerk / jerk_c - 1) < 0.03);
    free(p);
}

static void test_metric_errors(void)
{
    pg_err e = {0};
    double p[4 * 6] = {0};
    double v;
    CHECK(pg_metrics_jerk(p, 3, 6, 30, "clip.bvh", NULL, &v, &e) == -1);
    CHECK(has(&e, "clip.bvh: 3 frames: average jerk needs at least 4"));
    CHECK(pg_metrics_acceleration(p, 2, 6, 30, "clip.bvh", NULL, &v, &e) == -1);
    CHECK(has(&e, "clip.bvh: 2 frames: average acceleration needs at least 3"));
    CHECK(pg_metrics_avg_diff(p, 1, 6, 30, 1, NULL, NULL, &v, &e) == -1);
    CHECK(has(&e, "positions: 1 frame: average speed needs at least 2"));
    CHECK(pg_metrics_avg_diff(p, 4, 6, 30, 4, "x", NULL, &v, &e) == -1);
    CHECK(has(&e, "x: difference order 4: expected 1, 2 or 3"));
    CHECK(pg_metrics_jerk(p, 4, 5, 30, "x", NULL, &v, &e) == -1);
    CHECK(has(&e, "x: 5 columns: expected x, y, z per joint"));
    CHECK(pg_metrics_jerk(p, 0, 0, 30, "x", NULL, &v, &e) == -1);
    CHECK(has(&e, "x: 0 columns"));
    CHECK(pg_metrics_jerk(p, 4, 6, 0, "x", NULL, &v, &e) == -1);
    CHECK(has(&e, "x: frame rate 0: expected a positive number of frames per second"));
    CHECK(pg_metrics_jerk(p, 4, 6, NAN, "x", NULL, &v, &e) == -1);
    CHECK(has(&e, "frame rate nan"));
    p[2 * 6 + 4] = NAN;
    CHECK(pg_metrics_jerk(p, 4, 6, 30, "x", NULL, &v, &e) == -1);
    CHECK(has(&e, "x: frame 2, column 4 (joint 1 y): value nan is not finite"));
    p[2 * 6 + 4] = INFINITY;
    CHECK(pg_metrics_acceleration(p, 4, 6, 30, "x", NULL, &v, &e) == -1);
    CHECK(has(&e, "value inf is not finite"));
    double s[6];
    CHECK(pg_metrics_speeds(p, 1, 6, 30, "x", s, &e) == -1);
    CHECK(has(&e, "x: 1 frame: a joint speed needs at least 2"));

    /* speeds on a good array, and the float32 conversion */
    double q[3 * 3] = {0, 0, 0, 3, 4, 0, 3, 4, 12};
    CHECK(pg_metrics_speeds(q, 3, 3, 2, "q", s, &e) == 0);
    CHECK(s[0] == 10 && s[1] == 24);
    pg_mat m;
    CHECK(pg_mat_init(&m, 3, 3, &e) == 0);
    for (int i = 0; i < 9; i++)
        m.data[i] = (float)q[i];
    double *d;
    CHECK(pg_metrics_mat_to_double(&m, &d, &e) == 0);
    CHECK(d && memcmp(d, q, sizeof q) == 0);
    free(d);
    pg_mat_free(&m);
}

/* ---- histograms ---- */

static void test_bins(void)
{
    pg_err e = {0};
    pg_speed_hist h;
    pg_hist_opts o = {1.0, 3.0, 0};
    CHECK(pg_metrics_speed_hist_init(&h, 1, &o, &e) == 0);
    CHECK(h.nedges == 4 && h.nbins == 3);
    CHECK(pg_metrics_speed_hist_bin(&h, 0) == 0 && pg_metrics_speed_hist_bin(&h, 0.999) == 0);
    CHECK(pg_metrics_speed_hist_bin(&h, 1) == 1 && pg_metrics_speed_hist_bin(&h, 2.999) == 2);
    CHECK(pg_metrics_speed_hist_bin(&h, 3) == 2);         /* the last bin is closed */
    CHECK(pg_metrics_speed_hist_bin(&h, 3.0001) == -1);   /* numpy drops it */
    CHECK(pg_metrics_speed_hist_bin(&h, -1) == -1 && pg_metrics_speed_hist_bin(&h, NAN) == -1);
    /* one joint moving along x at 1 fps: speeds 0, 0.5, 1, 3, 3, 3.5 */
    const double xs[7] = {0, 0, 0.5, 1.5, 4.5, 7.5, 11};
    double p[7 * 3] = {0};
    for (int t = 0; t < 7; t++)
        p[t * 3] = xs[t];
    CHECK(pg_metrics_speed_hist_add(&h, p, 7, 3, 1, "hand", &e) == 0);
    CHECK(h.counts[0] == 2 && h.counts[1] == 1 && h.counts[2] == 2);
    CHECK(h.dropped[0] == 1 && h.samples == 6);
    pg_metrics_speed_hist_free(&h);

    o.overflow = 1;
    CHECK(pg_metrics_speed_hist_init(&h, 1, &o, &e) == 0);
    CHECK(h.nbins == 4 && pg_metrics_speed_hist_bin(&h, 1e9) == 3 && pg_metrics_speed_hist_bin(&h, INFINITY) == 3);
    CHECK(pg_metrics_speed_hist_add(&h, p, 7, 3, 1, "hand", &e) == 0);
    CHECK(h.counts[3] == 1 && h.dropped[0] == 0);
    CHECK(pg_metrics_speed_hist_edge(&h, 3) == 3);
    pg_metrics_speed_hist_free(&h);

    /* the GENEA defaults: numpy.arange(0, 49.05, 0.05) has 981 edges i*0.05;
     * 3*0.05 = 0.15000000000000002 > 0.15, so 0.15 falls in bin 2 as in numpy */
    CHECK(pg_metrics_speed_hist_init(&h, 2, NULL, &e) == 0);
    CHECK(h.nedges == 981 && h.nbins == 980);
    CHECK(pg_metrics_speed_hist_edge(&h, 980) == 49.0);
    CHECK(pg_metrics_speed_hist_bin(&h, 0.15) == 2);
    CHECK(pg_metrics_speed_hist_bin(&h, 0.1) == 2);
    CHECK(pg_metrics_speed_hist_bin(&h, 0.0999999) == 1);
    CHECK(pg_metrics_speed_hist_bin(&h, 48.99) == 979 && pg_metrics_speed_hist_bin(&h, 49) == 979);
    CHECK(pg_metrics_speed_hist_bin(&h, 49.000001) == -1);
    pg_metrics_speed_hist_free(&h);

    /* a maximum that is not a multiple: ceil(1.3 / 0.3) = 5 edges, the last 4 * 0.3 */
    o = (pg_hist_opts){0.3, 1.0, 0};
    CHECK(pg_metrics_speed_hist_init(&h, 1, &o, &e) == 0);
    CHECK(h.nbins == 4);
    CHECK(pg_metrics_speed_hist_bin(&h, 1.1) == 3 && pg_metrics_speed_hist_bin(&h, 1.25) == -1);
    pg_metrics_speed_hist_free(&h);
    /* width 1, max 49: 50 edges, 49 bins (calc_histogram.py's default width) */
    o = (pg_hist_opts){1, 49, 0};
    CHECK(pg_metrics_speed_hist_init(&h, 1, &o, &e) == 0);
    CHECK(h.nbins == 49);
    pg_metrics_speed_hist_free(&h);
}

static void test_pooling(void)
{
    pg_err e = {0};
    wave w = {8, 0.7};
    double *a = make_traj(40, 2, 30, circle, &w);
    w.amp = 20;
    double *b = make_traj(25, 2, 30, circle, &w);
    pg_hist_opts o = {0.5, 49, 1};
    pg_speed_hist h1, ha, hb;
    CHECK(pg_metrics_speed_hist_init(&h1, 2, &o, &e) == 0);
    CHECK(pg_metrics_speed_hist_init(&ha, 2, &o, &e) == 0);
    CHECK(pg_metrics_speed_hist_init(&hb, 2, &o, &e) == 0);
    CHECK(pg_metrics_speed_hist_add(&h1, a, 40, 6, 30, "a", &e) == 0);
    CHECK(pg_metrics_speed_hist_add(&h1, b, 25, 6, 30, "b", &e) == 0);
    CHECK(h1.samples == 39 + 24); /* no difference across the two clips */
    CHECK(pg_metrics_speed_hist_add(&ha, a, 40, 6, 30, "a", &e) == 0);
    CHECK(pg_metrics_speed_hist_add(&hb, b, 25, 6, 30, "b", &e) == 0);
    CHECK(pg_metrics_speed_hist_merge(&ha, &hb, &e) == 0);
    CHECK(memcmp(ha.counts, h1.counts, h1.njoints * h1.nbins * sizeof *h1.counts) == 0);
    CHECK(ha.samples == h1.samples);
    /* circle speeds: 2 R sin(wh/2) fps (8 -> 35.2 cm/s, 20 -> 87.9: overflow) */
    int64_t tot[100];
    pg_metrics_speed_hist_total(&h1, tot);
    CHECK(tot[h1.nbins - 1] == 2 * 24);
    CHECK(tot[(size_t)floor(2 * 8 * sin(M_PI * 0.7 / 30) * 30 / 0.5)] == 2 * 39);

    double H, pj[2], jm;
    size_t used;
    CHECK(pg_metrics_speed_hist_hellinger(&h1, &ha, &H, pj, &jm, &used, &e) == 0);
    CHECK(H == 0 && pj[0] == 0 && pj[1] == 0 && jm == 0 && used == 2);
    CHECK(pg_metrics_speed_hist_hellinger(&h1, &hb, &H, pj, &jm, &used, &e) == 0);
    /* h1 = hb + (disjoint a): BC = sqrt(24/63) */
    CHECK_NEAR(H, sqrt(1 - sqrt(24.0 / 63.0)), 1e-12);
    CHECK_NEAR(jm, H, 1e-12);

    /* a joint with no counted speed: NaN, left out of the mean */
    pg_speed_hist hz;
    pg_hist_opts oz = {0.5, 49, 0};
    CHECK(pg_metrics_speed_hist_init(&hz, 2, &oz, &e) == 0);
    pg_speed_hist hz2;
    CHECK(pg_metrics_speed_hist_init(&hz2, 2, &oz, &e) == 0);
    CHECK(pg_metrics_speed_hist_add(&hz, a, 40, 6, 30, "a", &e) == 0);
    CHECK(pg_metrics_speed_hist_add(&hz2, a, 40, 6, 30, "a", &e) == 0);
    memset(hz.counts + hz.nbins, 0, hz.nbins * sizeof *hz.counts); /* joint 1 empty */
    CHECK(pg_metrics_speed_hist_hellinger(&hz, &hz2, &H, pj, &jm, &used, &e) == 0);
    CHECK(isnan(pj[1]) && pj[0] == 0 && used == 1 && jm == 0);
    CHECK(H == 0); /* both joints run at the same speed: one bin in either Total */

    /* errors */
    CHECK(pg_metrics_speed_hist_hellinger(&h1, &hz, &H, NULL, NULL, NULL, &e) == -1);
    CHECK(has(&e, "speed histograms differ in shape"));
    CHECK(pg_metrics_speed_hist_merge(&h1, &hz, &e) == -1);
    CHECK(has(&e, "speed histograms differ in shape"));
    CHECK(pg_metrics_speed_hist_add(&h1, a, 20, 9, 30, "a.bvh", &e) == -1); /* 180 of the 240 values */
    CHECK(has(&e, "a.bvh: 3 joints: the speed histograms have 2"));
    CHECK(pg_metrics_speed_hist_add(&h1, a, 1, 6, 30, "a.bvh", &e) == -1);
    CHECK(has(&e, "a.bvh: 1 frame: a speed histogram needs at least 2"));
    pg_speed_hist empty, fast;
    CHECK(pg_metrics_speed_hist_init(&empty, 2, &oz, &e) == 0);
    CHECK(pg_metrics_speed_hist_hellinger(&hz2, &empty, &H, NULL, NULL, NULL, &e) == -1);
    CHECK(has(&e, "the second speed histogram set holds no speeds"));
    CHECK(pg_metrics_speed_hist_init(&fast, 2, &oz, &e) == 0);
    CHECK(pg_metrics_speed_hist_add(&fast, b, 25, 6, 30, "b", &e) == 0); /* 87.9 cm/s > 49 */
    CHECK(pg_metrics_speed_hist_hellinger(&fast, &hz2, &H, NULL, NULL, NULL, &e) == -1);
    CHECK(has(&e, "every speed of the first set is above the last bin edge, 49 cm/s"));

    pg_metrics_speed_hist_free(&h1);
    pg_metrics_speed_hist_free(&ha);
    pg_metrics_speed_hist_free(&hb);
    pg_metrics_speed_hist_free(&hz);
    pg_metrics_speed_hist_free(&hz2);
    pg_metrics_speed_hist_free(&empty);
    pg_metrics_speed_hist_free(&fast);
    free(a);
    free(b);
}

static void test_hist_errors(void)
{
    pg_err e = {0};
    pg_speed_hist h;
    pg_hist_opts o = {0, 49, 0};
    CHECK(pg_metrics_speed_hist_init(&h, 1, &o, &e) == -1);
    CHECK(has(&e, "histogram bin width 0: expected a positive number of cm/s"));
    o = (pg_hist_opts){NAN, 49, 0};
    CHECK(pg_metrics_speed_hist_init(&h, 1, &o, &e) == -1);
    CHECK(has(&e, "histogram bin width nan"));
    o = (pg_hist_opts){1, 0.5, 0};
    CHECK(pg_metrics_speed_hist_init(&h, 1, &o, &e) == -1);
    CHECK(has(&e, "histogram maximum speed 0.5: expected a number of cm/s >= the bin width 1"));
    o = (pg_hist_opts){1, INFINITY, 0};
    CHECK(pg_metrics_speed_hist_init(&h, 1, &o, &e) == -1);
    CHECK(has(&e, "histogram maximum speed inf"));
    o = (pg_hist_opts){1e-9, 49, 0};
    CHECK(pg_metrics_speed_hist_init(&h, 1, &o, &e) == -1);
    CHECK(has(&e, "expected at most 10000000"));
    o = (pg_hist_opts){0.001, 9000, 0}; /* 9e6 bins x 26 joints */
    CHECK(pg_metrics_speed_hist_init(&h, 26, &o, &e) == -1);
    CHECK(has(&e, "for 26 joints: too large"));
    CHECK(pg_metrics_speed_hist_init(&h, 0, NULL, &e) == -1);
    CHECK(has(&e, "speed histogram: expected at least one joint"));
    pg_metrics_speed_hist_free(&h); /* safe after a failed init */
}

/* ---- Hellinger ---- */

static void test_hellinger(void)
{
    pg_err e = {0};
    double H = -1;
    const int64_t p[5] = {3, 0, 7, 1, 9}, p2[5] = {6, 0, 14, 2, 18};
    CHECK(pg_metrics_hellinger(p, p, 5, &H, &e) == 0 && H == 0);
    CHECK(pg_metrics_hellinger(p, p2, 5, &H, &e) == 0 && H == 0); /* normalised first */
    const int64_t a[4] = {1, 2, 0, 0}, b[4] = {0, 0, 5, 1};
    CHECK(pg_metrics_hellinger(a, b, 4, &H, &e) == 0);
    CHECK_NEAR(H, 1, 1e-15);
    CHECK(H <= 1);
    const int64_t u[2] = {1, 1}, v[2] = {1, 0};
    CHECK(pg_metrics_hellinger(u, v, 2, &H, &e) == 0);
    CHECK_NEAR(H, sqrt(1 - sqrt(0.5)), 1e-15);
    CHECK(pg_metrics_hellinger(v, u, 2, &H, &e) == 0); /* symmetric */
    CHECK_NEAR(H, sqrt(1 - sqrt(0.5)), 1e-15);
    /* the GENEA formula on a random pair */
    int64_t r1[50], r2[50];
    unsigned s = 12345;
    double s1 = 0, s2 = 0;
    for (int i = 0; i < 50; i++) {
        s = s * 1103515245u + 12345u;
        r1[i] = (s >> 16) % 100;
        s = s * 1103515245u + 12345u;
        r2[i] = (s >> 16) % 100;
        s1 += (double)r1[i];
        s2 += (double)r2[i];
    }
    double bc = 0;
    for (int i = 0; i < 50; i++)
        bc += sqrt((double)r1[i] / s1 * ((double)r2[i] / s2));
    CHECK(pg_metrics_hellinger(r1, r2, 50, &H, &e) == 0);
    CHECK_NEAR(H, sqrt(1 - bc), 1e-12);

    const double w1[3] = {0.2, 0.3, 0.5}, w2[3] = {0.2, 0.3, 0.5};
    CHECK(pg_metrics_hellinger_weights(w1, w2, 3, &H, &e) == 0 && H == 0);

    const int64_t z[3] = {0, 0, 0}, neg[3] = {1, -1, 0};
    CHECK(pg_metrics_hellinger(z, p, 3, &H, &e) == -1);
    CHECK(has(&e, "Hellinger distance: the first histogram is empty (no weight in 3 bins)"));
    CHECK(pg_metrics_hellinger(p, z, 3, &H, &e) == -1);
    CHECK(has(&e, "the second histogram is empty"));
    CHECK(pg_metrics_hellinger(neg, p, 3, &H, &e) == -1);
    CHECK(has(&e, "Hellinger distance: bin 1 holds a negative count"));
    CHECK(pg_metrics_hellinger(p, p, 0, &H, &e) == -1);
    CHECK(has(&e, "Hellinger distance: expected at least one bin"));
    const double wn[2] = {0.5, NAN}, wp[2] = {0.5, 0.5};
    CHECK(pg_metrics_hellinger_weights(wn, wp, 2, &H, &e) == -1);
    CHECK(has(&e, "bin 1 holds nan and 0.5: expected finite non-negative weights"));
}

static void test_mean_std(void)
{
    const double v[4] = {1, 2, 3, 4};
    double m, s;
    pg_metrics_mean_std(v, 4, &m, &s);
    CHECK(m == 2.5);
    CHECK_NEAR(s, sqrt(1.25), 1e-15); /* ddof = 0, as numpy.std */
    pg_metrics_mean_std(v, 1, &m, &s);
    CHECK(m == 1 && s == 0);
    pg_metrics_mean_std(v, 0, &m, &s);
    CHECK(isnan(m) && isnan(s));
}

/* ---- the parity clip: our FK positions and the reference's give the same numbers ---- */

static void test_parity_clip(void)
{
    pg_err e = {0};
    pg_bvh b;
    if (pg_bvh_read(&b, check_data("parity-inputs/parity_clip.bvh"), NULL, &e) != 0) {
        CHECK_MSG(0, "%s", e.msg);
        return;
    }
    pg_jointset js;
    size_t idx[26];
    double *pos = NULL;
    CHECK(pg_motion_jointset_builtin(&js, "J26", &e) == 0);
    CHECK(pg_motion_jointset_resolve(&js, &b, "parity_clip.bvh", "positions", idx, &e) == 0);
    CHECK(pg_motion_positions(&b, idx, 26, &pos, &e) == 0);
    pg_npy ref;
    if (pg_npy_read(&ref, check_data("parity-ref/positions.npy"), &e) != 0) {
        CHECK_MSG(0, "%s", e.msg);
    } else if (pos) {
        CHECK(ref.rows == b.nframes && ref.cols == 78);
        double a1, a2, j1, j2, pj1[26], pj2[26];
        CHECK(pg_metrics_acceleration(pos, b.nframes, 78, 30, "ours", pj1, &a1, &e) == 0);
        CHECK(pg_metrics_acceleration(ref.data, ref.rows, 78, 30, "ref", pj2, &a2, &e) == 0);
        CHECK(pg_metrics_jerk(pos, b.nframes, 78, 30, "ours", NULL, &j1, &e) == 0);
        CHECK(pg_metrics_jerk(ref.data, ref.rows, 78, 30, "ref", NULL, &j2, &e) == 0);
        if (verbose)
            printf("parity clip: acceleration %.9g (ref positions %.9g), jerk %.9g (%.9g)\n", a1,
                   a2, j1, j2);
        CHECK(fabs(a1 / a2 - 1) < 1e-6 && fabs(j1 / j2 - 1) < 1e-5);
        CHECK(a1 > 0 && j1 > a1);
        CHECK(pj1[0] == pj1[0]); /* defined for body_world too */
        pg_speed_hist h1, h2;
        CHECK(pg_metrics_speed_hist_init(&h1, 26, NULL, &e) == 0);
        CHECK(pg_metrics_speed_hist_init(&h2, 26, NULL, &e) == 0);
        CHECK(pg_metrics_speed_hist_add(&h1, pos, b.nframes, 78, 30, "ours", &e) == 0);
        CHECK(pg_metrics_speed_hist_add(&h2, ref.data, ref.rows, 78, 30, "ref", &e) == 0);
        double H;
        CHECK(pg_metrics_speed_hist_hellinger(&h1, &h2, &H, NULL, NULL, NULL, &e) == 0);
        if (verbose)
            printf("parity clip: Hellinger ours vs ref positions %.3g\n", H);
        CHECK(H < 0.01); /* a few speeds on a bin edge may move */
        pg_metrics_speed_hist_free(&h1);
        pg_metrics_speed_hist_free(&h2);
        pg_npy_free(&ref);
    }
    free(pos);
    pg_motion_jointset_free(&js);
    pg_bvh_free(&b);
}

int main(void)
{
    verbose = getenv("PG_TEST_VERBOSE") != NULL;
    test_constant_velocity();
    test_polynomials();
    test_sinusoids();
    test_metric_errors();
    test_bins();
    test_pooling();
    test_hist_errors();
    test_hellinger();
    test_mean_std();
    test_parity_clip();
    return check_report("test_metrics");
}
