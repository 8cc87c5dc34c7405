/* pg_butter: see pg_butter.h. */
#include "motion/pg_butter.h"

#include <math.h>
#include <stdlib.h>

int pg_butter_design(pg_butter *f, double fc, double dt, pg_err *err)
{
    if (!(isfinite(fc) && fc > 0) || !(isfinite(dt) && dt > 0))
        return pg_err_fail(err, "Butterworth cut-off %g Hz and step %g s: expected positive finite values",
                       fc, dt);
    if (fc * dt >= 0.5)
        return pg_err_fail(err, "Butterworth cut-off %g Hz is not below the Nyquist frequency %g Hz", fc,
                       0.5 / dt);
    double wc = tan(M_PI * fc * dt);
    double k1 = sqrt(2.0) * wc;
    double k2 = wc * wc;
    double a = k2 / (1.0 + k1 + k2);
    double b = 2.0 * a;
    double c = a;
    double k3 = b / k2;
    f->a = a;
    f->b = b;
    f->c = c;
    f->d = -2.0 * a + k3;
    f->e = 1.0 - 2.0 * a - k3;
    return 0;
}

void pg_butter_apply(const pg_butter *f, const double *x, size_t stride, size_t n, double *y,
                     size_t ystride, double *work)
{
    if (n == 0)
        return;
    if (n == 1) {
        y[0] = x[0];
        return;
    }
    const double a = f->a, b = f->b, c = f->c, d = f->d, e = f->e;
    /* Forward pass over in[s] (s = 0..n): in[0] = in[1] = x0, in[s] = x[s-2].
     * fw holds y[0..n+2]; bw holds z[0..n]. */
    double *fw = work, *bw = work + n + 3;
    double x0 = x[0];
    fw[0] = fw[1] = x0;
    double in2 = x0, in1 = x0; /* in[s-2], in[s-1] */
    for (size_t s = 2; s <= n; s++) {
        double in0 = x[(s - 2) * stride];
        fw[s] = a * in0 + b * in1 + c * in2 + d * fw[s - 1] + e * fw[s - 2];
        in2 = in1;
        in1 = in0;
    }
    fw[n + 1] = fw[n + 2] = fw[n];
    /* Backward pass: z[n-1] = y[n+1], z[n] = y[n+2], z[0] stays 0. */
    bw[n - 1] = fw[n + 1];
    bw[n] = fw[n + 2];
    for (size_t k = n - 2; k >= 1; k--)
        bw[k] = a * fw[k + 2] + b * fw[k + 3] + c * fw[k + 4] + d * bw[k + 1] + e * bw[k + 2];
    bw[0] = 0.0;
    for (size_t k = 0; k < n; k++)
        y[k * ystride] = bw[k];
}

int pg_butter_columns(const pg_butter *f, double *data, size_t rows, size_t cols, pg_err *err)
{
    if (rows == 0 || cols == 0)
        return 0;
    if (rows > ((size_t)-1 / sizeof(double) - 4) / 2)
        return pg_err_fail(err, "Butterworth over %zu rows: too many", rows);
    double *work = malloc((2 * rows + 4) * sizeof *work);
    if (!work)
        return pg_err_fail(err, "out of memory smoothing %zu rows", rows);
    for (size_t j = 0; j < cols; j++)
        pg_butter_apply(f, data + j, cols, rows, data + j, cols, work);
    free(work);
    return 0;
}
