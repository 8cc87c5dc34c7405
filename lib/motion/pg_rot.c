/* pg_rot: see pg_rot.h. */
#include "motion/pg_rot.h"

#include <math.h>
#include <string.h>

int pg_rot_order_parse(pg_rot_order *o, const char *text, pg_err *err)
{
    memset(o, 0, sizeof *o);
    size_t len = strlen(text);
    if (len == 0)
        return pg_err_fail(err, "empty rotation order: expected 1 to 3 of X, Y, Z");
    if (len > 3)
        return pg_err_fail(err, "rotation order '%s' has %zu axes: expected at most 3", text, len);
    for (size_t i = 0; i < len; i++) {
        int a;
        switch (text[i]) {
        case 'X': case 'x': a = 0; break;
        case 'Y': case 'y': a = 1; break;
        case 'Z': case 'z': a = 2; break;
        default:
            return pg_err_fail(err, "rotation order '%s': expected only the letters X, Y, Z", text);
        }
        for (size_t k = 0; k < i; k++)
            if (o->axes[k] == a)
                return pg_err_fail(err,
                               "rotation order '%s' repeats an axis: proper Euler orders (like ZXZ) "
                               "are not supported, expected distinct axes (like ZXY)",
                               text);
        o->axes[i] = a;
    }
    o->n = (int)len;
    return 0;
}

void pg_rot_order_str(const pg_rot_order *o, char out[4])
{
    int i;
    for (i = 0; i < o->n && i < 3; i++)
        out[i] = (char)('X' + o->axes[i]);
    out[i] = '\0';
}

void pg_rot_mat3_mul(const double A[9], const double B[9], double C[9])
{
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            C[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] + A[3 * r + 2] * B[6 + c];
}

void pg_rot_mat3_apply(const double A[9], const double x[3], double y[3])
{
    for (int r = 0; r < 3; r++)
        y[r] = A[3 * r] * x[0] + A[3 * r + 1] * x[1] + A[3 * r + 2] * x[2];
}

void pg_rot_mat3_identity(double A[9])
{
    static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    memcpy(A, I, sizeof I);
}

void pg_rot_axis_sc(int axis, double s, double c, double R[9])
{
    switch (axis) {
    case 0:
        R[0] = 1; R[1] = 0; R[2] = 0;
        R[3] = 0; R[4] = c; R[5] = -s;
        R[6] = 0; R[7] = s; R[8] = c;
        break;
    case 1:
        R[0] = c;  R[1] = 0; R[2] = s;
        R[3] = 0;  R[4] = 1; R[5] = 0;
        R[6] = -s; R[7] = 0; R[8] = c;
        break;
    default:
        R[0] = c; R[1] = -s; R[2] = 0;
        R[3] = s; R[4] = c;  R[5] = 0;
        R[6] = 0; R[7] = 0;  R[8] = 1;
        break;
    }
}

void pg_rot_axis(int axis, double rad, double R[9])
{
    pg_rot_axis_sc(axis, sin(rad), cos(rad), R);
}

void pg_rot_from_euler(const pg_rot_order *o, const double *ang, pg_rot_conv conv, double R[9])
{
    double E[9], T[9];
    pg_rot_mat3_identity(R);
    for (int i = 0; i < o->n; i++) {
        pg_rot_axis(o->axes[i], ang[i], E);
        /* intrinsic: each next rotation is about the moved axes (right
         * product); extrinsic: about the fixed axes (left product). */
        if (conv == PG_ROT_INTRINSIC)
            pg_rot_mat3_mul(R, E, T);
        else
            pg_rot_mat3_mul(E, R, T);
        memcpy(R, T, sizeof T);
    }
}

void pg_rot_from_euler_deg(const pg_rot_order *o, const double *deg, pg_rot_conv conv,
                           double R[9])
{
    double rad[3] = {0, 0, 0};
    for (int i = 0; i < o->n && i < 3; i++)
        rad[i] = deg[i] * (M_PI / 180.0);
    pg_rot_from_euler(o, rad, conv, R);
}

/* Intrinsic decomposition R = R_i(a)·R_j(b)·R_k(c) for distinct i, j, k.
 * s = +1 for a cyclic order (XYZ, YZX, ZXY), -1 otherwise; then
 * R[i][k] = s·sin b, and a comes from column k. c is taken from
 * M = R_i(a)^T·R = R_j(b)·R_k(c), whose row j is row j of R_k(c): this
 * stays exact at gimbal lock, where a alone is ill-defined. */
static void to_euler_intrinsic(const double R[9], int i, int j, int k, double ang[3])
{
    double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
#define RM(r, c) R[3 * (r) + (c)]
    double sb = s * RM(i, k);
    double cb = hypot(RM(i, i), RM(i, j));
    double b = atan2(sb, cb);
    double a = atan2(-s * RM(j, k), RM(k, k));
    double ca = cos(a), sa = sin(a);
    /* row j of R_i(a)^T·R: column j of R_i(a) is cos a·e_j + s·sin a·e_k */
    double mji = ca * RM(j, i) + s * sa * RM(k, i);
    double mjj = ca * RM(j, j) + s * sa * RM(k, j);
    double c = atan2(s * mji, mjj);
#undef RM
    ang[0] = a;
    ang[1] = b;
    ang[2] = c;
}

int pg_rot_to_euler(const double R[9], const pg_rot_order *o, pg_rot_conv conv, double ang[3],
                    pg_err *err)
{
    if (o->n != 3)
        return pg_err_fail(err, "a rotation order of %d axes cannot represent every rotation: "
                            "expected 3 distinct axes", o->n);
    if (conv == PG_ROT_INTRINSIC) {
        to_euler_intrinsic(R, o->axes[0], o->axes[1], o->axes[2], ang);
    } else {
        /* extrinsic (i, j, k) with (a, b, c) = intrinsic (k, j, i) with (c, b, a) */
        double t[3];
        to_euler_intrinsic(R, o->axes[2], o->axes[1], o->axes[0], t);
        ang[0] = t[2];
        ang[1] = t[1];
        ang[2] = t[0];
    }
    return 0;
}

int pg_rot_to_euler_deg(const double R[9], const pg_rot_order *o, pg_rot_conv conv,
                        double deg[3], pg_err *err)
{
    if (pg_rot_to_euler(R, o, conv, deg, err) != 0)
        return -1;
    for (int i = 0; i < 3; i++)
        deg[i] *= 180.0 / M_PI;
    return 0;
}

void pg_rot_to_6d(const double R[9], double six[6])
{
    six[0] = R[0]; six[1] = R[3]; six[2] = R[6];
    six[3] = R[1]; six[4] = R[4]; six[5] = R[7];
}

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

static void cross3(const double a[3], const double b[3], double c[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

int pg_rot_from_6d(const double six[6], double R[9])
{
    const double tiny = 1e-12;
    int repaired = 0;
    double x[3] = {six[0], six[1], six[2]}, a2[3] = {six[3], six[4], six[5]}, y[3], z[3];
    double n = norm3(x);
    if (!(n > tiny)) { /* also catches NaN */
        x[0] = 1; x[1] = 0; x[2] = 0;
        n = 1;
        repaired = 1;
    }
    for (int i = 0; i < 3; i++)
        x[i] /= n;
    cross3(x, a2, z);
    n = norm3(z);
    if (!(n > tiny)) {
        /* a2 parallel to a1: any perpendicular completes the frame; take
         * the coordinate axis least aligned with x. */
        double e[3] = {0, 0, 0};
        int m = 0;
        for (int i = 1; i < 3; i++)
            if (fabs(x[i]) < fabs(x[m]))
                m = i;
        e[m] = 1;
        cross3(x, e, z);
        n = norm3(z);
        repaired = 1;
    }
    for (int i = 0; i < 3; i++)
        z[i] /= n;
    cross3(z, x, y);
    for (int r = 0; r < 3; r++) {
        R[3 * r] = x[r];
        R[3 * r + 1] = y[r];
        R[3 * r + 2] = z[r];
    }
    return repaired;
}

void pg_rot_to_quat(const double R[9], double q[4])
{
    /* Shepperd: divide by the largest of the four candidate terms. */
    double tr = R[0] + R[4] + R[8];
    double w, x, y, z;
    if (tr >= R[0] && tr >= R[4] && tr >= R[8]) {
        double t = sqrt(1.0 + tr) * 2.0; /* 4w */
        w = 0.25 * t;
        x = (R[7] - R[5]) / t;
        y = (R[2] - R[6]) / t;
        z = (R[3] - R[1]) / t;
    } else if (R[0] >= R[4] && R[0] >= R[8]) {
        double t = sqrt(1.0 + R[0] - R[4] - R[8]) * 2.0; /* 4x */
        w = (R[7] - R[5]) / t;
        x = 0.25 * t;
        y = (R[1] + R[3]) / t;
        z = (R[2] + R[6]) / t;
    } else if (R[4] >= R[8]) {
        double t = sqrt(1.0 + R[4] - R[0] - R[8]) * 2.0; /* 4y */
        w = (R[2] - R[6]) / t;
        x = (R[1] + R[3]) / t;
        y = 0.25 * t;
        z = (R[5] + R[7]) / t;
    } else {
        double t = sqrt(1.0 + R[8] - R[0] - R[4]) * 2.0; /* 4z */
        w = (R[3] - R[1]) / t;
        x = (R[2] + R[6]) / t;
        y = (R[5] + R[7]) / t;
        z = 0.25 * t;
    }
    double n = sqrt(w * w + x * x + y * y + z * z);
    if (w < 0)
        n = -n;
    q[0] = w / n;
    q[1] = x / n;
    q[2] = y / n;
    q[3] = z / n;
}

void pg_rot_from_quat(const double q[4], double R[9])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
    R[0] = 1 - 2 * (y * y + z * z);
    R[1] = 2 * (x * y - z * w);
    R[2] = 2 * (x * z + y * w);
    R[3] = 2 * (x * y + z * w);
    R[4] = 1 - 2 * (x * x + z * z);
    R[5] = 2 * (y * z - x * w);
    R[6] = 2 * (x * z - y * w);
    R[7] = 2 * (y * z + x * w);
    R[8] = 1 - 2 * (x * x + y * y);
}

void pg_rot_to_rotvec(const double R[9], double rv[3])
{
    double q[4];
    pg_rot_to_quat(R, q); /* w >= 0, so the angle is in [0, pi] */
    double vn = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double angle = 2.0 * atan2(vn, q[0]);
    double scale;
    if (angle <= 1e-3) {
        double a2 = angle * angle;
        scale = 2.0 + a2 / 12.0 + 7.0 * a2 * a2 / 2880.0; /* angle / sin(angle/2) */
    } else {
        scale = angle / sin(angle / 2.0);
    }
    rv[0] = scale * q[1];
    rv[1] = scale * q[2];
    rv[2] = scale * q[3];
}

void pg_rot_from_rotvec(const double rv[3], double R[9])
{
    double angle = norm3(rv), scale;
    if (angle <= 1e-3) {
        double a2 = angle * angle;
        scale = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0; /* sin(angle/2) / angle */
    } else {
        scale = sin(angle / 2.0) / angle;
    }
    double q[4] = {cos(angle / 2.0), scale * rv[0], scale * rv[1], scale * rv[2]};
    pg_rot_from_quat(q, R);
}
