/* pg_butter: the zero-phase second-order Butterworth low-pass of
 * AI4Animation, reproduced exactly as the reference applies it (SPEC §2
 * "Velocities"): a forward pass over the input padded as
 * [x0, x0, x0, x1, ..., x_{N-2}] (the last sample is never used), a
 * backward pass, and an output whose first value is always 0.
 *
 * It smooths joint velocities, root velocities, phase velocities and,
 * optionally, generated motion, so it works on one strided column of any
 * row-major array, in double precision. */
#ifndef PG_BUTTER_H
#define PG_BUTTER_H

#include <stddef.h>
#include "util/pg_err.h"

/* Filter coefficients for cut-off fc (Hz) at sampling interval dt (s). */
typedef struct pg_butter {
    double a, b, c, d, e;
} pg_butter;

/* The reference uses fc = 3.25 Hz, dt = 1/30 s. */
#define PG_BUTTER_FC 3.25
#define PG_BUTTER_DT (1.0 / 30.0)

/* Fails for non-finite or non-positive fc/dt and for fc at or above the
 * Nyquist frequency 1/(2 dt) (tan would blow up or turn negative). */
int pg_butter_design(pg_butter *f, double fc, double dt, pg_err *err);

/* Smooths n values x[0], x[stride], ... into y[0], y[ystride], ...
 * (y may be x with the same stride). work must hold 2n + 4 doubles.
 * N = 0 does nothing, N = 1 copies x0, N = 2 gives [0, x0]. */
void pg_butter_apply(const pg_butter *f, const double *x, size_t stride, size_t n, double *y,
                     size_t ystride, double *work);

/* Convenience: smooths every column of a rows x cols row-major array in
 * place (allocates its own work space). */
int pg_butter_columns(const pg_butter *f, double *data, size_t rows, size_t cols, pg_err *err);

#endif
