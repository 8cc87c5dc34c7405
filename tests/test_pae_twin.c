/* test_pae_twin: the C periodic autoencoder against its PyTorch twin.
 *
 * tests/twin/pae_twin.py (run by hand with PyTorch; the fixtures it wrote
 * are committed under tests/data/twin/pae) builds the PAE from the SPEC in
 * float32 with torch's Conv1d, rfft and autograd. Here the same weights and
 * batch go through the C model: outputs, phase parameters, loss and every
 * parameter gradient must agree to a norm-relative error below 1e-4 (max|c -
 * torch| / max|torch|; a gradient that is zero in theory — the conv biases
 * feeding LN_v2 — against the largest gradient of the model), and so must
 * the losses of 10 AdamW steps under the warm-restart schedule, whose lr and
 * wd sequence must match to 1e-9. */
#include "check.h"
#include "nn/nn_optim.h"
#include "models/pae/pg_pae.h"
#include "util/pg_npy.h"

#include <cblas.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TOL 1e-4

enum { C = 12, H = 4, P = 3, T = 61, B = 8, STEPS = 10, BATCHES = 3 };

static int load(pg_npy *a, const char *name, size_t rows, size_t cols)
{
    char rel[128];
    pg_err err = {0};
    snprintf(rel, sizeof rel, "twin/pae/%s.npy", name);
    if (pg_npy_read(a, check_data(rel), &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        return -1;
    }
    if (a->rows * a->cols != rows * cols) {
        CHECK_MSG(0, "%s: %zux%zu values, want %zux%zu", name, a->rows, a->cols, rows, cols);
        pg_npy_free(a);
        return -1;
    }
    return 0;
}

static double max_abs(const double *x, size_t n)
{
    double m = 0;
    for (size_t i = 0; i < n; i++) m = fmax(m, fabs(x[i]));
    return m;
}

/* max|got - want| / max(max|want|, floor); phase differences are taken
 * modulo one period. */
static void compare(const char *what, const float *got, const double *want, size_t n,
                    double floor, int periodic)
{
    double num = 0, den = fmax(max_abs(want, n), floor);
    for (size_t i = 0; i < n; i++) {
        double d = got[i] - want[i];
        if (periodic) d -= round(d);
        num = fmax(num, fabs(d));
        if (isnan(d)) num = INFINITY;
    }
    double e = den > 0 ? num / den : num;
    if (getenv("NN_GRAD_VERBOSE")) printf("  %-22s %.2e\n", what, e);
    CHECK_MSG(e < TOL, "%s: C vs PyTorch relative error %.3e >= %.0e", what, e, TOL);
}

static int load_weights(pg_pae *m)
{
    for (int i = 0; i < PG_PAE_NPARAMS; i++) {
        char name[64];
        pg_npy a;
        size_t n = pg_pae_param_size(m, i);
        snprintf(name, sizeof name, "w_%s", pg_pae_param_names[i]);
        if (load(&a, name, n, 1) != 0) return -1;
        float *dst = pg_pae_param(m, i, 0);
        for (size_t j = 0; j < n; j++) dst[j] = (float)a.data[j];
        pg_npy_free(&a);
    }
    return 0;
}

static void test_forward_backward(void)
{
    pg_err err = {0};
    pg_pae_config c = {C, H, P, T, T, 2.0, PG_PHASE_SHARED};
    pg_pae m;
    CHECK(pg_pae_init(&m, &c, B, &err) == 0);
    if (load_weights(&m) != 0) return pg_pae_free(&m);
    pg_npy x;
    if (load(&x, "x", B, (size_t)C * T) != 0) return pg_pae_free(&m);
    float *xf = malloc(sizeof(float) * B * C * T);
    for (size_t i = 0; i < (size_t)B * C * T; i++) xf[i] = (float)x.data[i];
    float loss = pg_pae_forward(&m, xf, B);
    pg_pae_zero_grad(&m);
    pg_pae_backward(&m);

    struct {
        const char *name;
        const float *got;
        size_t n;
        int periodic;
    } outs[] = {
        {"out", m.acts.out, (size_t)B * C * T, 0},     {"latent", m.acts.latent, (size_t)B * P * T, 0},
        {"signal", m.acts.signal, (size_t)B * P * T, 0}, {"amp", m.acts.amp, (size_t)B * P, 0},
        {"freq", m.acts.freq, (size_t)B * P, 0},       {"offset", m.acts.offset, (size_t)B * P, 0},
        {"phase", m.acts.phase, (size_t)B * P, 1},
    };
    for (size_t i = 0; i < sizeof outs / sizeof *outs; i++) {
        pg_npy a;
        if (load(&a, outs[i].name, outs[i].n, 1) != 0) continue;
        compare(outs[i].name, outs[i].got, a.data, outs[i].n, 0.0, outs[i].periodic);
        pg_npy_free(&a);
    }
    pg_npy l;
    if (load(&l, "loss", 1, 1) == 0) {
        compare("loss", &loss, l.data, 1, 0.0, 0);
        pg_npy_free(&l);
    }
    pg_npy g[PG_PAE_NPARAMS];
    int ok[PG_PAE_NPARAMS];
    double global = 0;
    for (int i = 0; i < PG_PAE_NPARAMS; i++) {
        char name[64];
        snprintf(name, sizeof name, "g_%s", pg_pae_param_names[i]);
        ok[i] = load(&g[i], name, pg_pae_param_size(&m, i), 1) == 0;
        if (ok[i]) global = fmax(global, max_abs(g[i].data, pg_pae_param_size(&m, i)));
    }
    for (int i = 0; i < PG_PAE_NPARAMS; i++) {
        if (!ok[i]) continue;
        size_t n = pg_pae_param_size(&m, i);
        int zero = i == 1 || i == 9; /* conv1.bias, deconv1.bias */
        char what[64];
        snprintf(what, sizeof what, "d%s", pg_pae_param_names[i]);
        compare(what, pg_pae_param(&m, i, 1), g[i].data, n, (zero ? 1.0 : 1e-3) * global, 0);
        pg_npy_free(&g[i]);
    }
    free(xf);
    pg_npy_free(&x);
    pg_pae_free(&m);
}

static void test_training(void)
{
    pg_err err = {0};
    pg_pae_config c = {C, H, P, T, T, 2.0, PG_PHASE_SHARED};
    pg_pae m;
    nn_optim_adam opt;
    nn_optim_cosine_wr s;
    CHECK(pg_pae_init(&m, &c, B, &err) == 0);
    CHECK(nn_optim_adam_init(&opt, m.n_params, &err) == 0);
    CHECK(nn_optim_cosine_wr_init(&s, 1e-4, 1e-7, 1e-4, B, BATCHES * B, 2, 2, &err) == 0);
    pg_npy data, want, lrwd;
    if (load_weights(&m) != 0 || load(&data, "data", (size_t)BATCHES * B, (size_t)C * T) != 0) {
        nn_optim_adam_free(&opt);
        return pg_pae_free(&m);
    }
    if (load(&want, "train_losses", STEPS, 1) == 0 && load(&lrwd, "train_lrwd", STEPS, 2) == 0) {
        float *xf = malloc(sizeof(float) * BATCHES * B * C * T), losses[STEPS];
        for (size_t i = 0; i < (size_t)BATCHES * B * C * T; i++) xf[i] = (float)data.data[i];
        int sched_ok = 1;
        for (int k = 0; k < STEPS; k++) {
            int j = k % BATCHES;
            double lr, wd;
            nn_optim_cosine_wr_at(&s, k / BATCHES, j, &lr, &wd);
            sched_ok &= fabs(lr - lrwd.data[2 * k]) <= 1e-9 * lrwd.data[2 * k];
            sched_ok &= fabs(wd - lrwd.data[2 * k + 1]) <= 1e-9 * lrwd.data[2 * k + 1] + 1e-20;
            losses[k] = pg_pae_forward(&m, xf + (size_t)j * B * C * T, B);
            pg_pae_zero_grad(&m);
            pg_pae_backward(&m);
            nn_optim_adamw_step(&opt, m.params_mem, m.grads_mem, (float)lr, (float)wd);
        }
        CHECK_MSG(sched_ok, "lr/wd sequence differs from the twin's schedule");
        compare("train losses", losses, want.data, STEPS, 0.0, 0);
        for (int k = 0; k < STEPS; k++)
            CHECK_MSG(fabs(losses[k] - want.data[k]) < TOL * want.data[k],
                      "step %d: loss %.8g, twin %.8g", k, losses[k], want.data[k]);
        free(xf);
        pg_npy_free(&want);
        pg_npy_free(&lrwd);
    }
    pg_npy_free(&data);
    nn_optim_adam_free(&opt);
    pg_pae_free(&m);
}

int main(void)
{
    openblas_set_num_threads(1);
    test_forward_backward();
    test_training();
    return check_report("test_pae_twin");
}
