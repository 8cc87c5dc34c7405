/* test_vqvae_twin: the C VQ-VAE against its PyTorch twin.
 *
 * tests/twin/vqvae_twin.py (run by hand with PyTorch; the fixtures it wrote
 * are committed under tests/data/twin/vqvae) builds the VQ-VAE from the SPEC
 * in float64, as the reference trains, with torch's Conv1d, ConvTranspose1d,
 * autograd and torch.optim.Adam. Here the same weights and batch go through
 * the float32 C model: the codes chosen must be the same; z, z_q, the output,
 * the three loss terms, every parameter gradient (straight-through) and the
 * EMA statistics and codebook after the update must agree to a norm-relative
 * error below 1e-4 (max|c - torch| / max|torch|); so must the losses of 10
 * Adam steps over epochs of 3 batches with the re-initialisation of unused
 * codes after each epoch (the twin's uniform draws are replayed), the codes
 * used and reset per epoch (exactly), and the final parameters and EMA
 * statistics. */
#include "check.h"
#include "nn/nn_optim.h"
#include "models/vqvae/pg_vqvae.h"
#include "util/pg_npy.h"

#include <cblas.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TOL 1e-4

enum { C = 5, T = 6, H = 8, K = 3, D = 4, N = 16, B = 12, BATCHES = 3, STEPS = 10 };

static int load(pg_npy *a, const char *name, size_t n)
{
    char rel[128];
    pg_err err = {0};
    snprintf(rel, sizeof rel, "twin/vqvae/%s.npy", name);
    if (pg_npy_read(a, check_data(rel), &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        return -1;
    }
    if (a->rows * a->cols != n) {
        CHECK_MSG(0, "%s: %zux%zu values, want %zu", name, a->rows, a->cols, n);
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

static double worst;

/* max|got - want| / max(max|want|, floor). */
static void compare(const char *what, const float *got, const double *want, size_t n, double floor)
{
    double num = 0, den = fmax(max_abs(want, n), floor);
    for (size_t i = 0; i < n; i++) {
        double d = fabs(got[i] - want[i]);
        if (d > num || isnan(d)) num = isnan(d) ? INFINITY : d;
    }
    double e = den > 0 ? num / den : num;
    if (e > worst) worst = e;
    if (getenv("NN_GRAD_VERBOSE")) printf("  %-30s %.2e\n", what, e);
    CHECK_MSG(e < TOL, "%s: C vs PyTorch relative error %.3e >= %.0e", what, e, TOL);
}

static void compare_file(const char *what, const char *file, const float *got, size_t n,
                         double floor)
{
    pg_npy a;
    if (load(&a, file, n) != 0) return;
    compare(what, got, a.data, n, floor);
    pg_npy_free(&a);
}

static int load_floats(const char *name, float *dst, size_t n)
{
    pg_npy a;
    if (load(&a, name, n) != 0) return -1;
    for (size_t i = 0; i < n; i++) dst[i] = (float)a.data[i];
    pg_npy_free(&a);
    return 0;
}

static int load_weights(pg_vqvae *m)
{
    for (int i = 0; i < PG_VQVAE_NPARAMS; i++) {
        char name[96];
        snprintf(name, sizeof name, "w_%s", pg_vqvae_param_names[i]);
        if (load_floats(name, pg_vqvae_param(m, i, 0), pg_vqvae_param_size(m, i)) != 0) return -1;
    }
    pg_vqvae_ema_from_codebook(m);
    return 0;
}

static pg_vqvae_config twin_config(void)
{
    pg_vqvae_config c;
    pg_vqvae_config_default(&c);
    c.in_channels = C, c.frames = T, c.hidden = H, c.kernel = K, c.codes = N, c.dim = D;
    return c;
}

static void test_forward_backward(void)
{
    pg_err err = {0};
    pg_vqvae_config c = twin_config();
    pg_vqvae m;
    CHECK(pg_vqvae_init(&m, &c, B, &err) == 0);
    float *x = malloc(sizeof(float) * B * C * T);
    if (load_weights(&m) != 0 || load_floats("x", x, (size_t)B * C * T) != 0) {
        free(x);
        return pg_vqvae_free(&m);
    }
    float loss = pg_vqvae_forward(&m, x, B, 1);
    pg_npy a;
    if (load(&a, "idx", B) == 0) {
        int same = 1;
        for (int b = 0; b < B; b++) same &= m.idx[b] == (int)a.data[b];
        CHECK_MSG(same, "the C model chooses other codes than the twin");
        pg_npy_free(&a);
    }
    compare_file("z", "z", m.acts.z, (size_t)B * D, 0);
    compare_file("zq", "zq", m.acts.zq, (size_t)B * D, 0);
    compare_file("out", "out", m.acts.out, (size_t)B * C * T, 0);
    float terms[3] = {m.recon, m.qloss, loss};
    compare_file("loss terms", "loss", terms, 3, 0);
    if (load(&a, "loss", 3) == 0) {
        for (int i = 0; i < 3; i++)
            CHECK_MSG(fabs(terms[i] - a.data[i]) < TOL * a.data[i], "loss term %d: %.9g vs %.9g",
                      i, terms[i], a.data[i]);
        pg_npy_free(&a);
    }
    compare_file("EMA cluster sizes", "ema_size", m.ema_size, N, 0);
    compare_file("EMA sums", "ema_w", m.ema_w, (size_t)N * D, 0);
    compare_file("codebook after the EMA", "codebook_ema", m.params.codebook, (size_t)N * D, 0);
    pg_vqvae_zero_grad(&m);
    pg_vqvae_backward(&m);
    pg_npy g[PG_VQVAE_NPARAMS];
    int ok[PG_VQVAE_NPARAMS];
    double global = 0;
    for (int i = 0; i < PG_VQVAE_NPARAMS; i++) {
        char name[96];
        snprintf(name, sizeof name, "g_%s", pg_vqvae_param_names[i]);
        ok[i] = load(&g[i], name, pg_vqvae_param_size(&m, i)) == 0;
        if (ok[i]) global = fmax(global, max_abs(g[i].data, pg_vqvae_param_size(&m, i)));
    }
    for (int i = 0; i < PG_VQVAE_NPARAMS; i++) {
        if (!ok[i]) continue;
        char what[96];
        snprintf(what, sizeof what, "d%s", pg_vqvae_param_names[i]);
        compare(what, pg_vqvae_param(&m, i, 1), g[i].data, pg_vqvae_param_size(&m, i),
                1e-3 * global);
        pg_npy_free(&g[i]);
    }
    free(x);
    pg_vqvae_free(&m);
}

static void test_training(void)
{
    pg_err err = {0};
    pg_vqvae_config c = twin_config();
    pg_vqvae m;
    nn_optim_adam opt;
    CHECK(pg_vqvae_init(&m, &c, B, &err) == 0);
    CHECK(nn_optim_adam_init(&opt, m.n_params, &err) == 0);
    enum { EPOCHS = (STEPS + BATCHES - 1) / BATCHES };
    size_t nx = (size_t)BATCHES * B * C * T;
    float *data = malloc(sizeof(float) * nx), *fresh = malloc(sizeof(float) * EPOCHS * N * D);
    pg_npy want, wused, wreset;
    if (load_weights(&m) != 0 || load_floats("data", data, nx) != 0 ||
        load_floats("fresh", fresh, (size_t)EPOCHS * N * D) != 0 ||
        load(&want, "train_losses", STEPS) != 0) {
        free(data), free(fresh), nn_optim_adam_free(&opt);
        return pg_vqvae_free(&m);
    }
    float losses[STEPS];
    int used[EPOCHS], reset[EPOCHS], e = 0;
    for (int s = 0; s < STEPS; s++) {
        int j = s % BATCHES;
        losses[s] = pg_vqvae_forward(&m, data + (size_t)j * B * C * T, B, 1);
        pg_vqvae_zero_grad(&m);
        pg_vqvae_backward(&m);
        nn_optim_adam_step(&opt, m.params_mem, m.grads_mem, 1e-3f);
        if (j == BATCHES - 1) {
            used[e] = pg_vqvae_used(&m);
            reset[e] = pg_vqvae_reset_unused(&m, fresh + (size_t)e * N * D);
            pg_vqvae_zero_usage(&m);
            e++;
        }
    }
    compare("train losses", losses, want.data, STEPS, 0);
    for (int s = 0; s < STEPS; s++)
        CHECK_MSG(fabs(losses[s] - want.data[s]) < TOL * want.data[s], "step %d: loss %.8g, twin %.8g",
                  s, losses[s], want.data[s]);
    CHECK(e == STEPS / BATCHES);
    if (load(&wused, "train_used", (size_t)e) == 0 && load(&wreset, "train_reset", (size_t)e) == 0) {
        for (int k = 0; k < e; k++)
            CHECK_MSG(used[k] == (int)wused.data[k] && reset[k] == (int)wreset.data[k],
                      "epoch %d: %d codes used, %d reset; twin %g, %g", k, used[k], reset[k],
                      wused.data[k], wreset.data[k]);
        pg_npy_free(&wused);
        pg_npy_free(&wreset);
    }
    for (int i = 0; i < PG_VQVAE_NPARAMS; i++) {
        char file[96], what[96];
        snprintf(file, sizeof file, "final_%s", pg_vqvae_param_names[i]);
        snprintf(what, sizeof what, "final %s", pg_vqvae_param_names[i]);
        compare_file(what, file, pg_vqvae_param(&m, i, 0), pg_vqvae_param_size(&m, i), 0);
    }
    compare_file("final EMA cluster sizes", "final_ema_size", m.ema_size, N, 0);
    compare_file("final EMA sums", "final_ema_w", m.ema_w, (size_t)N * D, 0);
    pg_npy_free(&want);
    free(data), free(fresh);
    nn_optim_adam_free(&opt);
    pg_vqvae_free(&m);
}

int main(void)
{
    openblas_set_num_threads(1);
    test_forward_backward();
    test_training();
    printf("test_vqvae_twin: worst relative error %.2e (tolerance %.0e)\n", worst, TOL);
    return check_report("test_vqvae_twin");
}
