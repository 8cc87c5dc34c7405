/* pg_rot: 3-D rotations as the motion features need them — Euler angles in
 * any Tait-Bryan order and either convention, rotation matrices, the 6D
 * representation (Zhou et al. 2019), quaternions and rotation vectors.
 *
 * Matrices are 3x3 row-major doubles (R[3*r + c]) acting on column vectors.
 * Angles are radians unless a name ends in _deg.
 *
 * Conventions, for an order "ZXY" with angles (z, x, y):
 *   intrinsic (BVH, PyMO, scipy upper-case "ZXY"): R = Rz(z)·Rx(x)·Ry(y)
 *   extrinsic (scipy lower-case "zxy"):            R = Ry(y)·Rx(x)·Rz(z)
 * An order has 1 to 3 distinct axes; decomposing a matrix needs 3. Proper
 * Euler orders (an axis repeated, like ZXZ) are rejected by
 * pg_rot_order_parse: BVH files practically never use them. */
#ifndef PG_ROT_H
#define PG_ROT_H

#include <stddef.h>
#include "util/pg_err.h"

typedef enum pg_rot_conv { PG_ROT_INTRINSIC = 0, PG_ROT_EXTRINSIC = 1 } pg_rot_conv;

/* A parsed rotation order: axes[0..n-1] in 0 (X), 1 (Y), 2 (Z). */
typedef struct pg_rot_order {
    int axes[3];
    int n;
} pg_rot_order;

/* Parses "ZXY", "zx", "Y", ... (case-insensitive). Rejects empty strings,
 * letters other than X/Y/Z, more than 3 axes and repeated axes. */
int pg_rot_order_parse(pg_rot_order *o, const char *text, pg_err *err);
/* Writes the order as upper-case letters into out[4]. */
void pg_rot_order_str(const pg_rot_order *o, char out[4]);

/* C = A·B (C may alias neither A nor B). */
void pg_rot_mat3_mul(const double A[9], const double B[9], double C[9]);
/* y = A·x */
void pg_rot_mat3_apply(const double A[9], const double x[3], double y[3]);
void pg_rot_mat3_identity(double A[9]);

/* Rotation by `rad` about one axis (0 X, 1 Y, 2 Z). */
void pg_rot_axis(int axis, double rad, double R[9]);
/* Same from a precomputed sine and cosine. */
void pg_rot_axis_sc(int axis, double s, double c, double R[9]);

/* Euler angles (ang[i] belongs to o->axes[i]) to a matrix. */
void pg_rot_from_euler(const pg_rot_order *o, const double *ang, pg_rot_conv conv, double R[9]);
void pg_rot_from_euler_deg(const pg_rot_order *o, const double *deg, pg_rot_conv conv,
                           double R[9]);

/* Matrix to Euler angles in a 3-axis order, the middle angle in
 * [-pi/2, pi/2], the others in (-pi, pi]. Stable at gimbal lock (the
 * middle angle at ±90°, where only the sum/difference of the outer angles
 * is defined: the first angle is then taken as given by the matrix and the
 * third absorbs the rest). R is assumed to be a rotation. Returns -1 (with
 * a message) only for an order of fewer than 3 axes. */
int pg_rot_to_euler(const double R[9], const pg_rot_order *o, pg_rot_conv conv, double ang[3],
                    pg_err *err);
int pg_rot_to_euler_deg(const double R[9], const pg_rot_order *o, pg_rot_conv conv,
                        double deg[3], pg_err *err);

/* 6D: the first two columns, six = (R00 R10 R20, R01 R11 R21). */
void pg_rot_to_6d(const double R[9], double six[6]);
/* 6D back to a rotation by Gram-Schmidt: x = normalize(a1),
 * z = normalize(x × a2), y = z × x. Degenerate input (a1 ≈ 0, or a2
 * parallel to a1) is completed with a perpendicular axis rather than
 * producing NaN; returns 1 in that case, else 0. */
int pg_rot_from_6d(const double six[6], double R[9]);

/* Unit quaternion (w, x, y, z) of a rotation matrix, w >= 0. */
void pg_rot_to_quat(const double R[9], double q[4]);
void pg_rot_from_quat(const double q[4], double R[9]);

/* Rotation vector (axis · angle, angle in [0, pi]) as scipy's as_rotvec:
 * accurate near 0 (series) and near pi (from the quaternion). */
void pg_rot_to_rotvec(const double R[9], double rv[3]);
void pg_rot_from_rotvec(const double rv[3], double R[9]);

#endif
