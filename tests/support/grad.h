/* grad: what the gradient tests (test_nn_grad, test_moe_grad,
 * test_vqvae_grad) share: zeroed double/float buffers, norm-relative
 * errors, the central finite-difference check of a double reference's
 * backward, the float32-vs-double comparison, and the naive linear layer.
 * The tolerances stay in each test; a failed check names its call site.
 * NN_GRAD_VERBOSE=1 prints every measured error. */
#ifndef GRAD_H
#define GRAD_H

#include "nn/nn_rng.h"

#include <stddef.h>

/* Zeroed buffers (never NULL for n = 0, so a test can free them alike). */
double *grad_dalloc(size_t n);
float *grad_falloc(size_t n);
/* Uniform values in [lo, hi). */
void grad_dfill(nn_rng *r, double *x, size_t n, double lo, double hi);
/* Rounds a double tensor to float and back, so both sides see the same
 * values; returns the float copy. */
float *grad_to_float(double *d, size_t n);
void grad_f2d(double *d, const float *f, size_t n);

double grad_max_abs(const double *x, size_t n);
double grad_dot(const double *a, const double *b, size_t n);
/* max|a - b| / max(max|b|, floor) (b the reference; a NaN counts as the
 * worst). The floor keeps a gradient that is zero in theory from being
 * judged by its rounding noise. */
double grad_rel_err(const double *a, const double *b, size_t n, double floor);
double grad_rel_err_f(const float *a, const double *b, size_t n, double floor);

/* 1 when NN_GRAD_VERBOSE asks for every measured error. */
int grad_verbose(void);

/* Finite differences. run(ctx, backward) evaluates the scalar L (Σ w·y of a
 * layer, or a model's loss) for the current tensor values; with
 * backward = 1 it also fills the analytic gradients of every listed tensor
 * (zeroed first by run). */
typedef struct grad_tensor {
    const char *name;
    double *x, *g;
    size_t n;
} grad_tensor;
typedef double (*grad_run)(void *ctx, int backward);

/* Central differences with step h·max(1, |x|) for every element; errs[k]
 * is tensor k's relative error against them (floor: 1e-3 of the largest
 * numeric gradient of all tensors), zero[k] says its numeric gradient is
 * ~0. Ends with run(ctx, 1) at the unchanged values. Returns the worst. */
double grad_fd_errors(grad_run run, void *ctx, grad_tensor *ts, int nt, double h, double *errs,
                      int *zero);

/* Checks every tensor's error < tol ("WHAT: d/dNAME: analytic vs finite
 * differences: ..."); raises *worst to the worst error. */
void grad_fd_check_at(const char *file, int line, double *worst, const char *what, grad_run run,
                      void *ctx, grad_tensor *ts, int nt, double h, double tol);
#define GRAD_FD_CHECK(worst, what, run, ctx, ts, nt, h, tol)                                      \
    grad_fd_check_at(__FILE__, __LINE__, worst, what, run, ctx, ts, nt, h, tol)

/* Checks the library's float32 result against the double reference:
 * grad_rel_err_f(got, want, n, floor) < tol. */
void grad_cmp_f_at(const char *file, int line, const char *what, const float *got,
                   const double *want, size_t n, double tol, double floor);
#define GRAD_CMP_F(what, got, want, n, tol)                                                       \
    grad_cmp_f_at(__FILE__, __LINE__, what, got, want, n, tol, 0.0)
#define GRAD_CMP_F_FLOOR(what, got, want, n, tol, floor)                                          \
    grad_cmp_f_at(__FILE__, __LINE__, what, got, want, n, tol, floor)

/* The naive linear layer y = W·x + b over a batch (W [OC][IC], b NULL for
 * none); the backward adds into dx (skipped when NULL), dW and db. */
void grad_ref_linear_fwd(double *y, const double *x, const double *W, const double *b, int B,
                         int IC, int OC);
void grad_ref_linear_bwd(double *dx, double *dW, double *db, const double *dy, const double *x,
                         const double *W, int B, int IC, int OC);

#endif
