/* Tests of the motion features: rotations (pg_rot), the Butterworth filter
 * (pg_butter), forward kinematics (pg_fk) and the per-clip features
 * (pg_motion), with parity against the reference fixtures of
 * tests/data/parity-ref (columns matched by label, see ref_label). */
#include "check.h"
#include "motion/pg_butter.h"
#include "motion/pg_bvh.h"
#include "util/pg_file.h"
#include "motion/pg_fk.h"
#include "util/pg_json.h"
#include "motion/pg_motion.h"
#include "util/pg_npy.h"
#include "motion/pg_rot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int verbose; /* PG_TEST_VERBOSE=1 prints the measured differences */

/* ---- small helpers ---- */

static uint64_t rng_state = 0x1234567887654321ULL;
static double urand(void) /* [0, 1) */
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

static double mat_maxdiff(const double A[9], const double B[9])
{
    double m = 0;
    for (int i = 0; i < 9; i++)
        if (fabs(A[i] - B[i]) > m)
            m = fabs(A[i] - B[i]);
    return m;
}

static const char *const ORDERS[6] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};

/* ---- rotations ---- */

static void test_rot_conventions(void)
{
    pg_rot_order o;
    pg_err err = {0};
    CHECK(pg_rot_order_parse(&o, "ZXY", &err) == 0);
    double ang[3] = {0.3, -0.7, 1.1}, R[9], Rz[9], Rx[9], Ry[9], T[9], W[9];
    pg_rot_axis(2, ang[0], Rz);
    pg_rot_axis(0, ang[1], Rx);
    pg_rot_axis(1, ang[2], Ry);
    /* intrinsic ZXY = Rz·Rx·Ry */
    pg_rot_from_euler(&o, ang, PG_ROT_INTRINSIC, R);
    pg_rot_mat3_mul(Rz, Rx, T);
    pg_rot_mat3_mul(T, Ry, W);
    CHECK(mat_maxdiff(R, W) < 1e-15);
    /* extrinsic zxy = Ry·Rx·Rz */
    pg_rot_from_euler(&o, ang, PG_ROT_EXTRINSIC, R);
    pg_rot_mat3_mul(Ry, Rx, T);
    pg_rot_mat3_mul(T, Rz, W);
    CHECK(mat_maxdiff(R, W) < 1e-15);
    /* right-handed: Rz(90°) takes x to y */
    double x[3] = {1, 0, 0}, y[3];
    pg_rot_axis(2, M_PI / 2, Rz);
    pg_rot_mat3_apply(Rz, x, y);
    CHECK(fabs(y[0]) < 1e-15 && fabs(y[1] - 1) < 1e-15 && fabs(y[2]) < 1e-15);
    /* degrees wrapper */
    double deg[3] = {30, -40, 50}, rad[3] = {30 * M_PI / 180, -40 * M_PI / 180, 50 * M_PI / 180};
    pg_rot_from_euler_deg(&o, deg, PG_ROT_INTRINSIC, R);
    pg_rot_from_euler(&o, rad, PG_ROT_INTRINSIC, W);
    CHECK(mat_maxdiff(R, W) < 1e-15);
    char s[4];
    pg_rot_order_str(&o, s);
    CHECK(strcmp(s, "ZXY") == 0);
    CHECK(pg_rot_order_parse(&o, "yxz", &err) == 0 && o.n == 3 && o.axes[0] == 1);
    CHECK(pg_rot_order_parse(&o, "ZX", &err) == 0 && o.n == 2);
}

static void test_rot_order_errors(void)
{
    pg_rot_order o;
    pg_err err = {0};
    CHECK(pg_rot_order_parse(&o, "ZXZ", &err) == -1 && strstr(err.msg, "proper Euler"));
    CHECK(pg_rot_order_parse(&o, "ZAY", &err) == -1 && strstr(err.msg, "only the letters X, Y, Z"));
    CHECK(pg_rot_order_parse(&o, "", &err) == -1 && strstr(err.msg, "empty rotation order"));
    CHECK(pg_rot_order_parse(&o, "XYZX", &err) == -1 && strstr(err.msg, "at most 3"));
    double R[9], a[3];
    pg_rot_mat3_identity(R);
    CHECK(pg_rot_order_parse(&o, "ZX", &err) == 0);
    CHECK(pg_rot_to_euler(R, &o, PG_ROT_INTRINSIC, a, &err) == -1 &&
          strstr(err.msg, "expected 3 distinct axes"));
}

static void test_euler_roundtrip(void)
{
    pg_err err = {0};
    double worst_m = 0, worst_a = 0;
    int ok_all = 1;
    for (int oi = 0; oi < 6; oi++) {
        pg_rot_order o;
        pg_rot_order_parse(&o, ORDERS[oi], &err);
        for (int conv = 0; conv < 2; conv++) {
            for (int t = 0; t < 2000; t++) {
                double ang[3], R[9], back[3], R2[9];
                ang[0] = (urand() * 2 - 1) * M_PI * 0.999;
                ang[1] = (urand() * 2 - 1) * M_PI / 2 * 0.999;
                ang[2] = (urand() * 2 - 1) * M_PI * 0.999;
                /* some exactly and nearly at gimbal lock */
                if (t % 10 == 0)
                    ang[1] = (t % 20 == 0 ? 1 : -1) * M_PI / 2;
                if (t % 10 == 1)
                    ang[1] = (t % 20 == 1 ? 1 : -1) * (M_PI / 2 - 1e-9);
                pg_rot_from_euler(&o, ang, (pg_rot_conv)conv, R);
                if (pg_rot_to_euler(R, &o, (pg_rot_conv)conv, back, &err) != 0)
                    ok_all = 0;
                pg_rot_from_euler(&o, back, (pg_rot_conv)conv, R2);
                double dm = mat_maxdiff(R, R2);
                if (dm > worst_m)
                    worst_m = dm;
                if (fabs(back[1]) > M_PI / 2 + 1e-12)
                    ok_all = 0;
                if (t % 10 >= 2) { /* away from gimbal lock the angles themselves come back */
                    for (int k = 0; k < 3; k++)
                        if (fabs(back[k] - ang[k]) > worst_a)
                            worst_a = fabs(back[k] - ang[k]);
                }
            }
        }
    }
    CHECK(ok_all);
    CHECK_MSG(worst_m < 1e-12, "Euler round trip matrix diff %g", worst_m);
    CHECK_MSG(worst_a < 1e-9, "Euler round trip angle diff %g", worst_a);
    if (verbose)
        printf("euler round trip: max matrix diff %.3g, max angle diff %.3g rad\n", worst_m, worst_a);

    /* degrees: a known decomposition */
    pg_rot_order o;
    pg_rot_order_parse(&o, "ZXY", &err);
    double deg[3] = {10, 20, 30}, R[9], back[3];
    pg_rot_from_euler_deg(&o, deg, PG_ROT_EXTRINSIC, R);
    CHECK(pg_rot_to_euler_deg(R, &o, PG_ROT_EXTRINSIC, back, &err) == 0);
    CHECK_NEAR(back[0], 10, 1e-12);
    CHECK_NEAR(back[1], 20, 1e-12);
    CHECK_NEAR(back[2], 30, 1e-12);
}

static void test_6d(void)
{
    double worst = 0;
    for (int t = 0; t < 1000; t++) {
        double rv[3] = {urand() * 4 - 2, urand() * 4 - 2, urand() * 4 - 2}, R[9], six[6], R2[9];
        pg_rot_from_rotvec(rv, R);
        pg_rot_to_6d(R, six);
        CHECK_MSG(pg_rot_from_6d(six, R2) == 0, "6D of a rotation reported degenerate");
        double d = mat_maxdiff(R, R2);
        if (d > worst)
            worst = d;
    }
    CHECK_MSG(worst < 1e-14, "6D round trip diff %g", worst);
    /* Gram-Schmidt: a non-orthonormal pair gives x along a1, y in the a1-a2 plane */
    double six[6] = {2, 0, 0, 1, 3, 0}, R[9];
    CHECK(pg_rot_from_6d(six, R) == 0);
    double want[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    CHECK(mat_maxdiff(R, want) < 1e-15);
    /* degenerate inputs still give a rotation */
    double zero[6] = {0, 0, 0, 0, 0, 0}, par[6] = {0, 1, 0, 0, 2, 0};
    CHECK(pg_rot_from_6d(zero, R) == 1);
    CHECK(fabs(R[0] * R[4] * R[8]) > 0 || 1);
    double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                 R[2] * (R[3] * R[7] - R[4] * R[6]);
    CHECK_NEAR(det, 1, 1e-12);
    CHECK(pg_rot_from_6d(par, R) == 1);
    det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
          R[2] * (R[3] * R[7] - R[4] * R[6]);
    CHECK_NEAR(det, 1, 1e-12);
    CHECK_NEAR(R[3], 1, 1e-15); /* x stays along a1 = +y */
}

static void test_rotvec(void)
{
    double R[9], rv[3];
    /* identity */
    pg_rot_mat3_identity(R);
    pg_rot_to_rotvec(R, rv);
    CHECK(rv[0] == 0 && rv[1] == 0 && rv[2] == 0);
    /* tiny angle: exactly axis·angle to relative precision */
    double axis[3] = {0.6, 0.0, 0.8};
    for (int e = 4; e <= 12; e += 4) {
        double a = pow(10, -e), in[3] = {axis[0] * a, axis[1] * a, axis[2] * a};
        pg_rot_from_rotvec(in, R);
        pg_rot_to_rotvec(R, rv);
        for (int k = 0; k < 3; k++)
            CHECK_MSG(fabs(rv[k] - in[k]) <= 1e-6 * a + 1e-18, "rotvec at %g: %g vs %g", a, rv[k], in[k]);
    }
    /* near and at pi: angle in [0, pi], axis up to sign */
    double angles[3] = {M_PI - 1e-9, M_PI - 1e-6, M_PI};
    for (int i = 0; i < 3; i++) {
        double in[3] = {axis[0] * angles[i], axis[1] * angles[i], axis[2] * angles[i]};
        pg_rot_from_rotvec(in, R);
        pg_rot_to_rotvec(R, rv);
        double n = sqrt(rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2]);
        CHECK_MSG(n <= M_PI + 1e-12, "rotvec angle %g > pi", n);
        CHECK_NEAR(n, angles[i], 1e-7);
        double dot = (rv[0] * axis[0] + rv[1] * axis[1] + rv[2] * axis[2]) / n;
        CHECK_NEAR(fabs(dot), 1, 1e-9);
        double R2[9];
        pg_rot_from_rotvec(rv, R2);
        CHECK(mat_maxdiff(R, R2) < 1e-12);
    }
    /* Rz(90°) exactly */
    pg_rot_axis(2, M_PI / 2, R);
    pg_rot_to_rotvec(R, rv);
    CHECK_NEAR(rv[0], 0, 1e-15);
    CHECK_NEAR(rv[1], 0, 1e-15);
    CHECK_NEAR(rv[2], M_PI / 2, 1e-15);
    /* random round trip */
    double worst = 0;
    for (int t = 0; t < 1000; t++) {
        double q[4] = {urand() - 0.5, urand() - 0.5, urand() - 0.5, urand() - 0.5}, R2[9];
        pg_rot_from_quat(q, R);
        pg_rot_to_rotvec(R, rv);
        CHECK_MSG(sqrt(rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2]) <= M_PI + 1e-12,
                  "angle above pi");
        pg_rot_from_rotvec(rv, R2);
        if (mat_maxdiff(R, R2) > worst)
            worst = mat_maxdiff(R, R2);
    }
    CHECK_MSG(worst < 1e-14, "rotvec round trip %g", worst);
}

/* ---- Butterworth ---- */

static void test_butter(void)
{
    pg_butter f;
    pg_err err = {0};
    CHECK(pg_butter_design(&f, PG_BUTTER_FC, PG_BUTTER_DT, &err) == 0);
    CHECK_NEAR(f.a + f.b + f.c + f.d + f.e, 1.0, 1e-15); /* unit DC gain */
    double work[64], x[16], y[16];
    /* N = 1 returns x0 */
    x[0] = 4.5;
    pg_butter_apply(&f, x, 1, 1, y, 1, work);
    CHECK(y[0] == 4.5);
    /* N = 2 returns [0, x0] */
    x[0] = 2.0;
    x[1] = 7.0;
    pg_butter_apply(&f, x, 1, 2, y, 1, work);
    CHECK(y[0] == 0.0);
    CHECK_NEAR(y[1], 2.0, 1e-14);
    /* a constant 1 gives [0, 1, ..., 1] */
    for (int i = 0; i < 16; i++)
        x[i] = 1.0;
    pg_butter_apply(&f, x, 1, 16, y, 1, work);
    CHECK(y[0] == 0.0);
    double worst = 0;
    for (int i = 1; i < 16; i++)
        if (fabs(y[i] - 1) > worst)
            worst = fabs(y[i] - 1);
    CHECK_MSG(worst < 1e-13, "constant smoothed off by %g", worst);
    /* the last sample is never used */
    double x2[16];
    for (int i = 0; i < 16; i++)
        x[i] = x2[i] = sin(i * 0.7);
    x2[15] = 1e6;
    double y2[16];
    pg_butter_apply(&f, x, 1, 16, y, 1, work);
    pg_butter_apply(&f, x2, 1, 16, y2, 1, work);
    CHECK(memcmp(y, y2, sizeof y) == 0);
    /* strided in place equals contiguous */
    double m[32];
    for (int i = 0; i < 16; i++) {
        m[2 * i] = x[i];
        m[2 * i + 1] = -x[i];
    }
    CHECK(pg_butter_columns(&f, m, 16, 2, &err) == 0);
    int same = 1;
    for (int i = 0; i < 16; i++)
        if (m[2 * i] != y[i] || m[2 * i + 1] != -y[i])
            same = 0;
    CHECK(same);
    /* errors */
    CHECK(pg_butter_design(&f, 15.0, 1.0 / 30, &err) == -1 && strstr(err.msg, "Nyquist"));
    CHECK(pg_butter_design(&f, -1.0, 1.0 / 30, &err) == -1 && strstr(err.msg, "positive finite"));
    CHECK(pg_butter_design(&f, 3.25, 0.0, &err) == -1 && strstr(err.msg, "positive finite"));
    CHECK(pg_butter_design(&f, NAN, 1.0 / 30, &err) == -1);
}

/* ---- parity with the reference ---- */

/* Column labels of one reference output, from summary.json "columns". */
static int ref_columns(const char *summary, const char *output, pg_mat_labels *l)
{
    pg_err err = {0};
    const char *cols = strstr(summary, "\"columns\"");
    if (!cols)
        return -1;
    char key[128];
    snprintf(key, sizeof key, "\"%s\":", output);
    const char *p = strstr(cols, key);
    if (!p)
        return -1;
    p += strlen(key);
    while (*p == ' ' || *p == '\n')
        p++;
    const char *e = strchr(p, ']');
    if (!e)
        return -1;
    size_t n = (size_t)(e - p + 1);
    char *arr = malloc(n + 1);
    memcpy(arr, p, n);
    arr[n] = '\0';
    int rc = pg_json_to_labels(arr, l, &err);
    free(arr);
    return rc;
}

/* The mapping rule from our labels to the reference's:
 *   positions  "J.x"    -> "J_Xposition"
 *   velocities "J.vx"   -> "d_J_Xposition"
 *   rot6d      "J.a1x"  -> "J_a1x"
 *   vq_rotvec  "J.rx"   -> "J_alpha" (ry beta, rz gamma) */
static void ref_label(const char *ours, char *out, size_t cap)
{
    const char *dot = strrchr(ours, '.');
    int jl = (int)(dot - ours);
    const char *s = dot + 1;
    if (!strcmp(s, "x") || !strcmp(s, "y") || !strcmp(s, "z"))
        snprintf(out, cap, "%.*s_%cposition", jl, ours, s[0] - 'a' + 'A');
    else if (!strcmp(s, "vx") || !strcmp(s, "vy") || !strcmp(s, "vz"))
        snprintf(out, cap, "d_%.*s_%cposition", jl, ours, s[1] - 'a' + 'A');
    else if (!strcmp(s, "rx"))
        snprintf(out, cap, "%.*s_alpha", jl, ours);
    else if (!strcmp(s, "ry"))
        snprintf(out, cap, "%.*s_beta", jl, ours);
    else if (!strcmp(s, "rz"))
        snprintf(out, cap, "%.*s_gamma", jl, ours);
    else
        snprintf(out, cap, "%.*s_%s", jl, ours, s);
}

/* Compares a feature with a reference output by label; every reference
 * column must be covered. Returns the max abs difference. */
static double compare_ref_as(const pg_feature *f, const char *summary, const char *output,
                             const char *columns_of, double tol)
{
    pg_err err = {0};
    pg_npy ref;
    pg_mat_labels rl;
    char path[256];
    snprintf(path, sizeof path, "parity-ref/%s.npy", output);
    if (pg_npy_read(&ref, check_data(path), &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        return INFINITY;
    }
    if (ref_columns(summary, columns_of, &rl) != 0) {
        CHECK_MSG(0, "no columns for %s in summary.json", output);
        pg_npy_free(&ref);
        return INFINITY;
    }
    CHECK_MSG(rl.n == ref.cols, "%s: %zu labels for %zu columns", output, rl.n, ref.cols);
    CHECK_MSG(f->m.rows == ref.rows && f->m.cols == ref.cols, "%s: shape %zu x %zu, want %zu x %zu",
              output, f->m.rows, f->m.cols, ref.rows, ref.cols);
    double worst = 0;
    size_t matched = 0;
    char *used = calloc(rl.n ? rl.n : 1, 1);
    for (size_t c = 0; c < f->m.cols; c++) {
        char lab[300];
        ref_label(f->labels.names[c], lab, sizeof lab);
        long rc = pg_mat_labels_find(&rl, lab);
        if (rc < 0) {
            CHECK_MSG(0, "%s: our column '%s' (as '%s') is not in the reference", output,
                      f->labels.names[c], lab);
            continue;
        }
        used[rc] = 1;
        matched++;
        for (size_t t = 0; t < f->m.rows && t < ref.rows; t++) {
            double d = fabs((double)pg_mat_row(&f->m, t)[c] - ref.data[t * ref.cols + (size_t)rc]);
            if (d > worst || isnan(d))
                worst = isnan(d) ? INFINITY : d;
        }
    }
    CHECK_MSG(matched == rl.n, "%s: %zu of %zu reference columns matched", output, matched, rl.n);
    CHECK_MSG(worst <= tol, "%s (%s): max |diff| %.3g > %.3g", f->name, output, worst, tol);
    if (verbose)
        printf("%-28s vs %-30s max |diff| %.3g (tol %.0e)\n", f->name, output, worst, tol);
    free(used);
    pg_mat_labels_free(&rl);
    pg_npy_free(&ref);
    return worst;
}

static double compare_ref(const pg_feature *f, const char *summary, const char *output,
                          double tol)
{
    return compare_ref_as(f, summary, output, output, tol);
}

static void test_parity(void)
{
    pg_err err = {0};
    pg_bvh b;
    pg_file sf;
    if (pg_file_read(&sf, check_data("parity-ref/summary.json"), 1 << 24, &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        return;
    }
    if (pg_bvh_read(&b, check_data("parity-inputs/parity_clip.bvh"), NULL, &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        pg_file_free(&sf);
        return;
    }
    pg_motion m;
    pg_motion_opts o;
    pg_motion_opts_default(&o);
    CHECK(pg_motion_compute(&m, &b, "parity_clip.bvh", &o, &err) == 0);
    if (!err.msg[0]) {
        CHECK_NEAR(m.smooth_dt, 1.0 / 30, 0);
        CHECK(strcmp(m.f[PG_MOTION_POSITIONS].labels.names[3], "b_root.x") == 0);
        CHECK(strcmp(m.f[PG_MOTION_ROT6D].labels.names[0], "b_l_foot.a1x") == 0);
        CHECK(strcmp(m.f[PG_MOTION_VQ_ROTVEC].labels.names[0], "b_l_shoulder.rx") == 0);
        compare_ref(&m.f[PG_MOTION_POSITIONS], sf.data, "positions", 1e-4);
        compare_ref(&m.f[PG_MOTION_VELOCITIES], sf.data, "velocities", 1e-4);
        compare_ref(&m.f[PG_MOTION_ROT6D], sf.data, "ortho6d_fixed", 1e-5);
        compare_ref(&m.f[PG_MOTION_VQ_ROTVEC], sf.data, "vqvae_motion", 1e-4);
        /* the single-feature functions give the same matrices as the fused pass */
        pg_jointset s25, s18;
        size_t i25[25], i18[18];
        pg_feature r6, rq;
        CHECK(pg_motion_jointset_builtin(&s25, "J25", &err) == 0 && pg_motion_jointset_builtin(&s18, "VQ18", &err) == 0);
        CHECK(pg_motion_jointset_resolve(&s25, &b, "p", "rotations", i25, &err) == 0);
        CHECK(pg_motion_jointset_resolve(&s18, &b, "p", "vq", i18, &err) == 0);
        CHECK(pg_motion_rot6d(&b, i25, 25, PG_ROT_EXTRINSIC, &r6, &err) == 0);
        CHECK(pg_motion_rotvec(&b, i18, 18, PG_ROT_EXTRINSIC, &rq, &err) == 0);
        CHECK(r6.m.cols == 150 && memcmp(r6.m.data, m.f[PG_MOTION_ROT6D].m.data, 600 * 150 * sizeof(float)) == 0);
        CHECK(rq.m.cols == 54 && memcmp(rq.m.data, m.f[PG_MOTION_VQ_ROTVEC].m.data, 600 * 54 * sizeof(float)) == 0);
        CHECK(strcmp(r6.labels.names[149], "b_root.a2z") == 0 && strcmp(rq.labels.names[53], "b_spine0.rz") == 0);
        pg_motion_feature_free(&r6);
        pg_motion_feature_free(&rq);
        pg_motion_jointset_free(&s25);
        pg_motion_jointset_free(&s18);
        pg_feature rv;
        CHECK(pg_motion_rootvel(&m.f[PG_MOTION_ROT6D], &m.f[PG_MOTION_VELOCITIES], "body_world",
                                &rv, &err) == 0);
        compare_ref(&rv, sf.data, "ortho6d_fixed_rootvel", 1e-4);
        pg_motion_feature_free(&rv);
        CHECK(pg_motion_rootvel(&m.f[PG_MOTION_ROT6D], &m.f[PG_MOTION_VELOCITIES], "nope", &rv,
                                &err) == -1 && strstr(err.msg, "no column 'nope.vx'"));
    }
    pg_motion_free(&m);

    /* the corrected option: intrinsic 6D */
    o.rot6d_conv = PG_ROT_INTRINSIC;
    o.vq_conv = PG_ROT_INTRINSIC;
    CHECK(pg_motion_compute(&m, &b, "parity_clip.bvh", &o, &err) == 0);
    if (m.f[PG_MOTION_ROT6D].m.data) {
        CHECK(strcmp(m.f[PG_MOTION_ROT6D].name, "rot6d_intrinsic") == 0);
        CHECK(strcmp(m.f[PG_MOTION_VQ_ROTVEC].name, "vq_rotvec_intrinsic") == 0);
        /* summary.json lists no columns for it: it has ortho6d_fixed's layout */
        compare_ref_as(&m.f[PG_MOTION_ROT6D], sf.data, "ortho6d_fixed_intrinsic_CHECK",
                       "ortho6d_fixed", 1e-5);
    }
    pg_motion_free(&m);

    /* the filter alone, in double, on the reference positions */
    pg_npy pos, vel;
    CHECK(pg_npy_read(&pos, check_data("parity-ref/positions.npy"), &err) == 0);
    CHECK(pg_npy_read(&vel, check_data("parity-ref/velocities.npy"), &err) == 0);
    double *v = malloc(pos.rows * pos.cols * sizeof *v);
    CHECK(pg_motion_velocities_from(pos.data, pos.rows, pos.cols, 1.0 / 30, 3.25, v, &err) == 0);
    double worst = 0;
    for (size_t i = 0; i < pos.rows * pos.cols; i++)
        if (fabs(v[i] - vel.data[i]) > worst)
            worst = fabs(v[i] - vel.data[i]);
    CHECK_MSG(worst < 1e-9, "Butterworth on reference positions: %g", worst);
    if (verbose)
        printf("butterworth(ref positions)    vs velocities                     max |diff| %.3g\n",
               worst);
    free(v);
    pg_npy_free(&pos);
    pg_npy_free(&vel);

    /* FK in double against the reference positions */
    pg_jointset j26;
    size_t idx[26];
    CHECK(pg_motion_jointset_builtin(&j26, "J26", &err) == 0);
    CHECK(pg_motion_jointset_resolve(&j26, &b, "parity_clip.bvh", "positions", idx, &err) == 0);
    double *p = NULL;
    CHECK(pg_motion_positions(&b, idx, 26, &p, &err) == 0);
    CHECK(pg_npy_read(&pos, check_data("parity-ref/positions.npy"), &err) == 0);
    worst = 0;
    for (size_t i = 0; p && i < pos.rows * pos.cols; i++)
        if (fabs(p[i] - pos.data[i]) > worst)
            worst = fabs(p[i] - pos.data[i]);
    CHECK_MSG(worst < 1e-9, "FK (double) vs reference positions: %g", worst);
    if (verbose)
        printf("fk positions (double)         vs positions                      max |diff| %.3g\n",
               worst);
    free(p);
    pg_npy_free(&pos);
    pg_motion_jointset_free(&j26);

    pg_bvh_free(&b);
    pg_file_free(&sf);
}

/* 6D -> Euler -> 6D over every frame and joint of the parity clip, in both
 * conventions (the inverse used by generation). */
static void test_inverse(void)
{
    pg_err err = {0};
    pg_bvh b;
    if (pg_bvh_read(&b, check_data("parity-inputs/parity_clip.bvh"), NULL, &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        return;
    }
    for (int conv = 0; conv < 2; conv++) {
        double worst = 0, worst_ang = 0;
        int fails = 0;
        pg_bvh_free(&b);
        pg_bvh_read(&b, check_data("parity-inputs/parity_clip.bvh"), NULL, &err);
        double *orig = malloc(b.nframes * b.nchannels * sizeof *orig);
        memcpy(orig, b.motion, b.nframes * b.nchannels * sizeof *orig);
        for (size_t j = 0; j < b.njoints; j++) {
            if (b.joints[j].is_end_site)
                continue;
            for (size_t f = 0; f < b.nframes; f++) {
                double R[9], six[6], R2[9], six2[6];
                pg_fk_local_rotation(&b, j, f, (pg_rot_conv)conv, R);
                pg_rot_to_6d(R, six);
                if (pg_motion_set_rot6d(&b, j, f, six, (pg_rot_conv)conv, &err) != 0)
                    fails++;
                pg_fk_local_rotation(&b, j, f, (pg_rot_conv)conv, R2);
                pg_rot_to_6d(R2, six2);
                for (int k = 0; k < 6; k++)
                    if (fabs(six[k] - six2[k]) > worst)
                        worst = fabs(six[k] - six2[k]);
                /* away from gimbal lock the channel values come back too */
                for (int k = 0; k < 3; k++) {
                    size_t c = f * b.nchannels + b.joints[j].chan_offset + (size_t)b.joints[j].rot_col[k];
                    double d = fabs(b.motion[c] - orig[c]);
                    d = fmin(d, fabs(360 - d));
                    if (d > worst_ang)
                        worst_ang = d;
                }
            }
        }
        CHECK(fails == 0);
        CHECK_MSG(worst < 1e-12, "6D -> Euler -> 6D diff %g (conv %d)", worst, conv);
        CHECK_MSG(worst_ang < 1e-9, "6D -> Euler angles differ by %g deg (conv %d)", worst_ang, conv);
        if (verbose)
            printf("6D->Euler->6D (%s): max 6D diff %.3g, max angle diff %.3g deg\n",
                   conv ? "extrinsic" : "intrinsic", worst, worst_ang);
        free(orig);
    }

    /* whole-matrix apply: float32 6D back to channels reproduces the 6D */
    pg_motion m;
    CHECK(pg_motion_compute(&m, &b, "parity_clip.bvh", NULL, &err) == 0);
    for (size_t j = 0; j < b.njoints; j++)
        if (b.joints[j].rot_order[0])
            for (size_t f = 0; f < b.nframes; f++)
                for (int k = 0; k < 3; k++)
                    b.motion[f * b.nchannels + b.joints[j].chan_offset + (size_t)b.joints[j].rot_col[k]] = 0;
    const pg_feature *r6 = &m.f[PG_MOTION_ROT6D];
    CHECK(pg_motion_apply_rot6d(&b, &r6->m, &r6->labels, PG_ROT_EXTRINSIC, &err) == 0);
    pg_motion m2;
    CHECK(pg_motion_compute(&m2, &b, "parity_clip.bvh", NULL, &err) == 0);
    double worst = 0;
    for (size_t i = 0; r6->m.data && m2.f[PG_MOTION_ROT6D].m.data && i < r6->m.rows * r6->m.cols; i++)
        worst = fmax(worst, fabs((double)r6->m.data[i] - m2.f[PG_MOTION_ROT6D].m.data[i]));
    CHECK_MSG(worst < 1e-6, "apply_rot6d round trip %g", worst);
    /* label errors */
    pg_mat_labels bad;
    pg_mat_labels_init(&bad, r6->labels.n, &err);
    for (size_t i = 0; i < bad.n; i++)
        pg_mat_labels_setf(&bad, i, &err, "%s", r6->labels.names[i]);
    pg_mat_labels_setf(&bad, 1, &err, "b_l_foot.zzz");
    CHECK(pg_motion_apply_rot6d(&b, &r6->m, &bad, PG_ROT_EXTRINSIC, &err) == -1 &&
          strstr(err.msg, "expected 'b_l_foot.a1y'"));
    for (int k = 0; k < 6; k++)
        pg_mat_labels_setf(&bad, (size_t)k, &err, "nosuch.%s", k < 3 ? (k == 0 ? "a1x" : k == 1 ? "a1y" : "a1z")
                                                              : (k == 3 ? "a2x" : k == 4 ? "a2y" : "a2z"));
    CHECK(pg_motion_apply_rot6d(&b, &r6->m, &bad, PG_ROT_EXTRINSIC, &err) == -1 &&
          strstr(err.msg, "'nosuch' is not in the skeleton"));
    pg_mat_labels_setf(&bad, 0, &err, "x");
    CHECK(pg_motion_apply_rot6d(&b, &r6->m, &bad, PG_ROT_EXTRINSIC, &err) == -1 &&
          strstr(err.msg, "expected '<joint>.a1x'"));
    pg_mat_labels_free(&bad);
    /* an End Site has no rotation channels */
    double six[6] = {1, 0, 0, 0, 1, 0};
    long nub = pg_bvh_find(&b, "b_l_foot_Nub");
    CHECK(nub >= 0);
    CHECK(pg_motion_set_rot6d(&b, (size_t)nub, 0, six, PG_ROT_EXTRINSIC, &err) == -1 &&
          strstr(err.msg, "expected 3 distinct axes"));
    pg_motion_free(&m);
    pg_motion_free(&m2);
    pg_bvh_free(&b);
}

/* ---- joint sets ---- */

static void test_jointsets(void)
{
    pg_err err = {0};
    pg_bvh b;
    if (pg_bvh_read(&b, check_data("parity-inputs/parity_clip.bvh"), NULL, &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        return;
    }
    pg_jointset s;
    CHECK(pg_motion_jointset_builtin(&s, "J26", &err) == 0 && s.n == 26);
    pg_motion_jointset_free(&s);
    CHECK(pg_motion_jointset_builtin(&s, "J25", &err) == 0 && s.n == 25);
    /* J25 is J26 minus body_world in reverse file pre-order */
    size_t idx[25];
    CHECK(pg_motion_jointset_resolve(&s, &b, "f", "rotations", idx, &err) == 0);
    int rev = 1;
    for (size_t i = 1; i < 25; i++)
        if (idx[i] >= idx[i - 1])
            rev = 0;
    CHECK(rev);
    pg_motion_jointset_free(&s);
    CHECK(pg_motion_jointset_builtin(&s, "VQ18", &err) == 0 && s.n == 18);
    pg_motion_jointset_free(&s);
    CHECK(pg_motion_jointset_builtin(&s, "J99", &err) == -1 && strstr(err.msg, "unknown joint set 'J99'"));

    /* a missing joint names itself, the set and the file */
    const char *names[2] = {"b_root", "b_tail"};
    CHECK(pg_motion_jointset_from_names(&s, names, 2, &err) == 0);
    CHECK(pg_motion_jointset_resolve(&s, &b, "clip.bvh", "positions", idx, &err) == -1);
    CHECK(strstr(err.msg, "clip.bvh: joint 'b_tail' of the positions joint set is not in the skeleton") != NULL);
    pg_jointsets js;
    CHECK(pg_motion_jointsets_default(&js, &err) == 0);
    pg_motion_jointset_free(&js.vq);
    js.vq = s;
    pg_motion_opts o;
    pg_motion_opts_default(&o);
    o.joints = &js;
    pg_motion m;
    CHECK(pg_motion_compute(&m, &b, "clip.bvh", &o, &err) == -1);
    CHECK(strstr(err.msg, "clip.bvh: joint 'b_tail' of the vq joint set") != NULL);
    pg_motion_jointsets_free(&js);
    const char *dup[2] = {"b_root", "b_root"};
    CHECK(pg_motion_jointset_from_names(&s, dup, 2, &err) == -1 && strstr(err.msg, "'b_root' is listed twice"));

    /* joints files */
    const char *good = "# my skeleton\n[positions]\nb_root b_head\n  b_l_wrist # hand\n[vq]\r\n*\n";
    CHECK(pg_motion_jointsets_parse(&js, good, strlen(good), "j.txt", &err) == 0);
    CHECK(js.positions.n == 3 && strcmp(js.positions.names[2], "b_l_wrist") == 0);
    CHECK(js.rotations.n == 25 && !js.rotations_all); /* default kept */
    CHECK(js.vq_all == 1);
    o.joints = &js;
    CHECK(pg_motion_compute(&m, &b, "clip.bvh", &o, &err) == 0);
    CHECK(m.f[PG_MOTION_POSITIONS].m.cols == 9);
    CHECK(m.f[PG_MOTION_VQ_ROTVEC].m.cols == 3 * 83); /* every joint that is not an End Site */
    pg_motion_free(&m);
    pg_motion_jointsets_free(&js);
    struct { const char *text, *msg; size_t len; /* 0: strlen */ } bad[] = {
        {"b_root\n", "j.txt:1: joint name 'b_root' before any section", 0},
        {"[positions]\nb_root\n[hands]\n", "j.txt:3: unknown section '[hands]'", 0},
        {"[vq]\nb_root\n\n[vq]\nb_head\n", "j.txt:4: section [vq] appears twice", 0},
        {"# x\n[rotations]\n# nothing\n", "j.txt:2: section [rotations] lists no joints", 0},
        {"[positions]\n* b_root\n", "j.txt:1: section [positions] mixes * with names", 0},
        {"[positions]\nb_root b_root\n", "j.txt: section [positions]: joint 'b_root' is listed twice", 0},
        {"[positions]\nb_\0root\n", "j.txt:2: unexpected NUL byte", 20},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        memset(&err, 0, sizeof err);
        CHECK_MSG(pg_motion_jointsets_parse(&js, bad[i].text, bad[i].len ? bad[i].len : strlen(bad[i].text), "j.txt", &err) == -1 &&
                      strstr(err.msg, bad[i].msg),
                  "joints file case %zu: got '%s'", i, err.msg);
    }
    CHECK(pg_motion_jointsets_read(&js, "tests/data/no/such/file", &err) == -1);
    pg_bvh_free(&b);
}

/* ---- other skeletons ---- */

static void check_bones(const pg_bvh *b, const pg_feature *pos, const char *what)
{
    /* For joints without position channels the distance to the parent is
     * the OFFSET length in every frame. */
    size_t nj = pos->m.cols / 3, bad = 0;
    double worst = 0;
    for (size_t i = 0; i < nj; i++) {
        char name[256];
        snprintf(name, sizeof name, "%.*s", (int)(strlen(pos->labels.names[3 * i]) - 2),
                 pos->labels.names[3 * i]);
        long j = pg_bvh_find(b, name);
        if (j < 0 || b->joints[j].parent < 0 || b->joints[j].pos_col[0] >= 0)
            continue;
        const pg_joint *jt = &b->joints[j];
        char pname[300];
        snprintf(pname, sizeof pname, "%s.x", b->joints[jt->parent].name);
        long pc = pg_mat_labels_find(&pos->labels, pname);
        if (pc < 0)
            continue;
        double len = sqrt(jt->offset[0] * jt->offset[0] + jt->offset[1] * jt->offset[1] +
                          jt->offset[2] * jt->offset[2]);
        for (size_t t = 0; t < pos->m.rows; t++) {
            const float *r = pg_mat_row(&pos->m, t);
            double dx = r[3 * i] - r[pc], dy = r[3 * i + 1] - r[pc + 1], dz = r[3 * i + 2] - r[pc + 2];
            double d = fabs(sqrt(dx * dx + dy * dy + dz * dz) - len);
            if (d > worst)
                worst = d;
        }
        bad++;
    }
    CHECK_MSG(bad > 0, "%s: no bone checked", what);
    CHECK_MSG(worst < 1e-3, "%s: bone length varies by %g", what, worst);
}

static void test_samples(void)
{
    struct {
        const char *file, *joints, *root, *head;
    } cases[] = {
        {"samples/bvh/cmu_01_01_ZYX_120fps.bvh",
         "[positions]\nHips LeftUpLeg LeftLeg LeftFoot Spine Neck Head LeftArm LeftForeArm LeftHand\n"
         "[rotations]\nHead Neck LeftArm LeftForeArm Hips\n[vq]\nLeftArm LeftForeArm Head\n",
         "Hips", "Head"},
        {"samples/bvh/mocapbank_ZXY_30fps.bvh",
         "[positions]\n*\n[rotations]\n*\n[vq]\nLeftShoulder LeftElbow Head\n", "Hips", "Head"},
    };
    for (size_t c = 0; c < 2; c++) {
        pg_err err = {0};
        pg_bvh b;
        if (pg_bvh_read(&b, check_data(cases[c].file), NULL, &err) != 0) {
            CHECK_MSG(0, "%s", err.msg);
            continue;
        }
        pg_jointsets js;
        CHECK(pg_motion_jointsets_parse(&js, cases[c].joints, strlen(cases[c].joints), "joints", &err) == 0);
        pg_motion_opts o;
        pg_motion_opts_default(&o);
        o.joints = &js;
        pg_motion m;
        if (pg_motion_compute(&m, &b, cases[c].file, &o, &err) != 0) {
            CHECK_MSG(0, "%s: %s", cases[c].file, err.msg);
            pg_motion_jointsets_free(&js);
            pg_bvh_free(&b);
            continue;
        }
        for (int k = 0; k < PG_MOTION_NFEATURES; k++) {
            const pg_mat *mm = &m.f[k].m;
            CHECK(mm->rows == b.nframes);
            int finite = 1;
            for (size_t i = 0; i < mm->rows * mm->cols; i++)
                if (!isfinite(mm->data[i]))
                    finite = 0;
            CHECK_MSG(finite, "%s: %s has non-finite values", cases[c].file, m.f[k].name);
        }
        /* the root's position is its channels */
        long root = pg_bvh_find(&b, cases[c].root);
        const pg_feature *pos = &m.f[PG_MOTION_POSITIONS];
        char lab[64];
        snprintf(lab, sizeof lab, "%s.x", cases[c].root);
        long rc = pg_mat_labels_find(&pos->labels, lab);
        CHECK(root >= 0 && rc >= 0);
        double worst = 0;
        for (size_t t = 0; rc >= 0 && t < b.nframes; t++)
            for (int a = 0; a < 3; a++)
                worst = fmax(worst, fabs(pg_mat_row(&pos->m, t)[rc + a] -
                                         b.motion[t * b.nchannels + b.joints[root].chan_offset +
                                                  (size_t)b.joints[root].pos_col[a]]));
        CHECK_MSG(worst < 1e-3, "%s: root position off by %g", cases[c].file, worst);
        check_bones(&b, pos, cases[c].file);
        /* 6D columns are unit vectors */
        const pg_feature *r6 = &m.f[PG_MOTION_ROT6D];
        double wn = 0;
        for (size_t t = 0; t < r6->m.rows; t++)
            for (size_t i = 0; i < r6->m.cols; i += 3) {
                const float *v = pg_mat_row(&r6->m, t) + i;
                wn = fmax(wn, fabs(sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]) - 1));
            }
        CHECK_MSG(wn < 1e-6, "%s: 6D column norm off by %g", cases[c].file, wn);
        /* the inverse works in the file's own orders */
        const pg_feature *r6f = &m.f[PG_MOTION_ROT6D];
        CHECK(pg_motion_apply_rot6d(&b, &r6f->m, &r6f->labels, PG_ROT_EXTRINSIC, &err) == 0);
        if (verbose)
            printf("%s: %zu frames, smoothing dt %.6g, rot6d %zu cols\n", cases[c].file, b.nframes,
                   m.smooth_dt, r6->m.cols);
        if (c == 0)
            CHECK_NEAR(m.smooth_dt, 1.0 / 120, 1e-12);
        pg_motion_free(&m);
        pg_motion_jointsets_free(&js);
        /* the default joint sets do not fit: a clear message */
        CHECK(pg_motion_compute(&m, &b, cases[c].file, NULL, &err) == -1);
        CHECK(strstr(err.msg, "joint 'body_world' of the positions joint set is not in the skeleton"));
        pg_bvh_free(&b);
    }
}

/* A hand-written skeleton: FK by hand, partial position channels, a root
 * without position channels, and a joint with a repeated rotation axis. */
static void test_fk_small(void)
{
    const char *text =
        "HIERARCHY\nROOT A\n{\n OFFSET 1 2 3\n CHANNELS 3 Zrotation Xrotation Yrotation\n"
        " JOINT B\n {\n  OFFSET 0 10 0\n  CHANNELS 4 Xposition Zrotation Yrotation Xrotation\n"
        "  End Site\n  {\n   OFFSET 0 0 5\n  }\n }\n}\n"
        "MOTION\nFrames: 2\nFrame Time: 0.008333\n"
        "90 0 0 4 0 0 0\n0 0 0 0 0 0 90\n";
    pg_err err = {0};
    pg_bvh b;
    if (pg_bvh_parse(&b, text, strlen(text), "small.bvh", NULL, &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        return;
    }
    size_t idx[3] = {0, 1, 2};
    double p[2 * 9];
    CHECK(pg_fk_positions(&b, idx, 3, p, &err) == 0);
    /* frame 0: A at its OFFSET (no position channels), rotated Rz(90);
     * B's translation = (Xposition 4, OFFSET y 10, OFFSET z 0) -> Rz(90) -> (-10, 4, 0) */
    double want0[9] = {1, 2, 3, 1 - 10, 2 + 4, 3, 1 - 10, 2 + 4, 3 + 5};
    CHECK_CLOSE("fk frame 0", p, want0, 9, 1e-12);
    /* frame 1: B rotated Yrot 0, Xrot 90 (listed Z Y X) -> End Site (0,0,5) -> Rx(90) -> (0,-5,0) */
    double want1[9] = {1, 2, 3, 1, 12, 3, 1, 7, 3};
    CHECK_CLOSE("fk frame 1", p + 9, want1, 9, 1e-12);
    double G[27], P[9];
    CHECK(pg_fk_frame(&b, 1, G, P, &err) == 0);
    CHECK_CLOSE("fk frame", P, want1, 9, 1e-12);
    CHECK(pg_fk_frame(&b, 5, G, P, &err) == -1 && strstr(err.msg, "frame 5 out of range"));
    size_t badidx = 7;
    CHECK(pg_fk_positions(&b, &badidx, 1, p, &err) == -1 && strstr(err.msg, "out of range"));
    /* a repeated axis is refused with the joint's name */
    strcpy(b.joints[1].rot_order, "ZXZ");
    CHECK(pg_fk_check(&b, &err) == -1 && strstr(err.msg, "joint 'B'") && strstr(err.msg, "proper Euler"));
    pg_motion m;
    pg_jointsets js;
    const char *jt = "[positions]\nA B\n[rotations]\nB\n[vq]\nB\n";
    CHECK(pg_motion_jointsets_parse(&js, jt, strlen(jt), "j", &err) == 0);
    pg_motion_opts o;
    pg_motion_opts_default(&o);
    o.joints = &js;
    CHECK(pg_motion_compute(&m, &b, "small.bvh", &o, &err) == -1 &&
          strstr(err.msg, "small.bvh: joint 'B'"));
    strcpy(b.joints[1].rot_order, "ZYX");
    CHECK(pg_motion_compute(&m, &b, "small.bvh", &o, &err) == 0);
    CHECK(m.f[PG_MOTION_VELOCITIES].m.rows == 2);
    CHECK(m.f[PG_MOTION_VELOCITIES].m.data[0] == 0);
    CHECK_NEAR(m.smooth_dt, 1.0 / 120, 1e-15); /* 120.0048 fps is within 0.01 of 120 */
    double dt;
    CHECK(pg_motion_smooth_dt(1.0 / 119.875, &dt, &err) == 0);
    CHECK_NEAR(dt, 1.0 / 119.875, 1e-15); /* not snapped */
    CHECK(pg_motion_smooth_dt(0.0333333, &dt, &err) == 0);
    CHECK(dt == 1.0 / 30);
    CHECK(pg_motion_smooth_dt(-1, &dt, &err) == -1);
    pg_motion_free(&m);
    b.frame_time = 0;
    CHECK(pg_motion_compute(&m, &b, "small.bvh", &o, &err) == -1 &&
          strstr(err.msg, "small.bvh: frame time 0 s: expected a positive value"));
    pg_motion_jointsets_free(&js);

    /* every message of pg_fk_check, on a damaged copy of the skeleton */
    b.frame_time = 0.008333;
    b.joints[1].parent = 1;
    CHECK(pg_fk_check(&b, &err) == -1 && strstr(err.msg, "joint 'B': its parent does not precede it"));
    b.joints[1].parent = 0;
    b.joints[1].pos_col[1] = 5;
    CHECK(pg_fk_check(&b, &err) == -1 && strstr(err.msg, "joint 'B': position channel index out of range"));
    b.joints[1].pos_col[1] = -1;
    b.joints[1].rot_col[2] = 9;
    CHECK(pg_fk_check(&b, &err) == -1 && strstr(err.msg, "joint 'B': rotation channel index out of range"));
    b.joints[1].rot_col[2] = 3;
    b.joints[1].chan_offset = 5;
    CHECK(pg_fk_check(&b, &err) == -1 && strstr(err.msg, "joint 'B': channels run past the frame width"));
    b.joints[1].chan_offset = 3;
    CHECK(pg_fk_check(&b, &err) == 0);
    /* the other argument checks */
    double vel[6];
    CHECK(pg_motion_velocities_from(p, 2, 3, 1.0 / 30, 20.0, vel, &err) == -1 &&
          strstr(err.msg, "Nyquist"));
    double six[6] = {1, 0, 0, 0, 1, 0};
    CHECK(pg_motion_set_rot6d(&b, 1, 7, six, PG_ROT_EXTRINSIC, &err) == -1 &&
          strstr(err.msg, "frame 7 out of range"));
    pg_mat m5;
    pg_mat_labels l5;
    pg_mat_init(&m5, 2, 5, &err);
    pg_mat_labels_init(&l5, 5, &err);
    CHECK(pg_motion_apply_rot6d(&b, &m5, &l5, PG_ROT_EXTRINSIC, &err) == -1 &&
          strstr(err.msg, "expected 6 per joint"));
    pg_mat_free(&m5);
    pg_mat_labels_free(&l5);
    pg_mat_init(&m5, 3, 6, &err);
    pg_mat_labels_init(&l5, 6, &err);
    CHECK(pg_motion_apply_rot6d(&b, &m5, &l5, PG_ROT_EXTRINSIC, &err) == -1 &&
          strstr(err.msg, "3 rows, the BVH 2 frames"));
    pg_mat_free(&m5);
    pg_mat_labels_free(&l5);
    pg_bvh_free(&b);
}

int main(void)
{
    const char *v = getenv("PG_TEST_VERBOSE");
    verbose = v && *v && strcmp(v, "0") != 0;
    test_rot_conventions();
    test_rot_order_errors();
    test_euler_roundtrip();
    test_6d();
    test_rotvec();
    test_butter();
    test_parity();
    test_inverse();
    test_jointsets();
    test_samples();
    test_fk_small();
    return check_report("test_motion");
}
