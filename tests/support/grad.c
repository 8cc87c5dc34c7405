/* grad: see grad.h. */
#include "grad.h"

#include "check.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

double *grad_dalloc(size_t n) { return calloc(n ? n : 1, sizeof(double)); }
float *grad_falloc(size_t n) { return calloc(n ? n : 1, sizeof(float)); }

void grad_dfill(nn_rng *r, double *x, size_t n, double lo, double hi)
{
    for (size_t i = 0; i < n; i++) x[i] = nn_rng_range(r, lo, hi);
}

float *grad_to_float(double *d, size_t n)
{
    float *f = grad_falloc(n);
    for (size_t i = 0; i < n; i++) {
        f[i] = (float)d[i];
        d[i] = f[i];
    }
    return f;
}

void grad_f2d(double *d, const float *f, size_t n)
{
    for (size_t i = 0; i < n; i++) d[i] = f[i];
}

double grad_max_abs(const double *x, size_t n)
{
    double m = 0.0;
    for (size_t i = 0; i < n; i++) m = fmax(m, fabs(x[i]));
    return m;
}

double grad_dot(const double *a, const double *b, size_t n)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++) s += a[i] * b[i];
    return s;
}

double grad_rel_err(const double *a, const double *b, size_t n, double floor)
{
    double num = 0.0, den = floor;
    for (size_t i = 0; i < n; i++) {
        double d = fabs(a[i] - b[i]);
        if (d > num || isnan(d)) num = d;
        if (fabs(b[i]) > den) den = fabs(b[i]);
    }
    return den > 0.0 ? num / den : num;
}

double grad_rel_err_f(const float *a, const double *b, size_t n, double floor)
{
    double *t = grad_dalloc(n);
    grad_f2d(t, a, n);
    double e = grad_rel_err(t, b, n, floor);
    free(t);
    return e;
}

int grad_verbose(void)
{
    const char *v = getenv("NN_GRAD_VERBOSE");
    return v && *v && *v != '0';
}

double grad_fd_errors(grad_run run, void *ctx, grad_tensor *ts, int nt, double h, double *errs,
                      int *zero)
{
    run(ctx, 1);
    double **nums = calloc((size_t)(nt > 0 ? nt : 1), sizeof *nums);
    double global = 0.0, worst = 0.0;
    for (int k = 0; k < nt; k++) {
        double *num = nums[k] = grad_dalloc(ts[k].n);
        for (size_t i = 0; i < ts[k].n; i++) {
            double save = ts[k].x[i], step = h * fmax(1.0, fabs(save));
            ts[k].x[i] = save + step;
            double lp = run(ctx, 0);
            ts[k].x[i] = save - step;
            double lm = run(ctx, 0);
            ts[k].x[i] = save;
            num[i] = (lp - lm) / (2.0 * step);
        }
        global = fmax(global, grad_max_abs(num, ts[k].n));
    }
    for (int k = 0; k < nt; k++) {
        errs[k] = grad_rel_err(ts[k].g, nums[k], ts[k].n, 1e-3 * global);
        zero[k] = grad_max_abs(nums[k], ts[k].n) < 1e-9 * global;
        if (errs[k] > worst || isnan(errs[k])) worst = errs[k];
        free(nums[k]);
    }
    free(nums);
    run(ctx, 1); /* the analytic gradients and the forward state at the base point again */
    return worst;
}

void grad_fd_check_at(const char *file, int line, double *worst, const char *what, grad_run run,
                      void *ctx, grad_tensor *ts, int nt, double h, double tol)
{
    size_t cap = (size_t)(nt > 0 ? nt : 1);
    double *errs = calloc(cap, sizeof *errs);
    int *zero = calloc(cap, sizeof *zero);
    double w = grad_fd_errors(run, ctx, ts, nt, h, errs, zero);
    if (w > *worst || isnan(w)) *worst = w;
    int verbose = grad_verbose();
    for (int k = 0; k < nt; k++) {
        if (verbose)
            printf("  finite diff      %-24s %-36s %.2e%s\n", what, ts[k].name, errs[k],
                   zero[k] ? " (gradient 0)" : "");
        if (errs[k] < tol)
            check_pass();
        else
            check_fail_at(file, line, "%s: d/d%s: analytic vs finite differences: relative error %.3e",
                          what, ts[k].name, errs[k]);
    }
    free(errs);
    free(zero);
}

void grad_cmp_f_at(const char *file, int line, const char *what, const float *got,
                   const double *want, size_t n, double tol, double floor)
{
    double e = grad_rel_err_f(got, want, n, floor);
    if (grad_verbose()) printf("  float vs double  %-40s %.2e (tol %.0e)\n", what, e, tol);
    if (e < tol)
        check_pass();
    else
        check_fail_at(file, line, "%s: float32 vs double reference: relative error %.3e >= %.1e",
                      what, e, tol);
}

void grad_ref_linear_fwd(double *y, const double *x, const double *W, const double *b, int B,
                         int IC, int OC)
{
    for (int n = 0; n < B; n++)
        for (int o = 0; o < OC; o++) {
            double s = b ? b[o] : 0.0;
            for (int i = 0; i < IC; i++) s += W[(size_t)o * IC + i] * x[(size_t)n * IC + i];
            y[(size_t)n * OC + o] = s;
        }
}

void grad_ref_linear_bwd(double *dx, double *dW, double *db, const double *dy, const double *x,
                         const double *W, int B, int IC, int OC)
{
    for (int n = 0; n < B; n++)
        for (int o = 0; o < OC; o++) {
            double g = dy[(size_t)n * OC + o];
            db[o] += g;
            for (int i = 0; i < IC; i++) {
                dW[(size_t)o * IC + i] += g * x[(size_t)n * IC + i];
                if (dx) dx[(size_t)n * IC + i] += g * W[(size_t)o * IC + i];
            }
        }
}
