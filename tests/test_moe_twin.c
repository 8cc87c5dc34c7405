/* test_moe_twin: the C motion generator against its PyTorch twin
 * (tests/twin/moe_twin.py, fixtures in tests/data/twin/moe): the same
 * weights and batch must give the same prediction, X^C, expert weights,
 * loss, every parameter gradient and the batch-norm running statistics, then
 * the same losses over 10 Adam steps and the same inference-mode prediction
 * afterwards. Each tensor is compared by max|C − torch| / max|torch| <
 * 1e-4 (float32 on both sides). Set NN_GRAD_VERBOSE=1 to print every error
 * and the first values. */
#include "check.h"
#include "models/moe/pg_moe.h"
#include "nn/nn_optim.h"
#include "nn/nn_rng.h"
#include "util/pg_npy.h"

#include <cblas.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TOL 1e-4

static int verbose;

/* The twin's sizes (meta.json); the fixtures' shapes are checked against them. */
static void twin_config(pg_moe_config *c)
{
    pg_moe_config_default(c, 16);
    c->control = 20;
    c->window = 9;
    c->enc_width = 16;
    c->xc = 16;
    c->gru_layers = 2;
    c->gating_in = 26;
    c->gating_hidden = 16;
    c->experts = 4;
    c->hidden = 32;
    c->output = 30;
    c->enc_dropout = 0.0f;
    c->dropout = 0.0f;
}
enum { B = 8, STEPS = 10 };
#define LR 1e-3f

/* Reads tests/data/twin/moe/<name>.npy; NULL (and a failed check) when it
 * is missing or does not hold n values. */
static double *load(const char *name, size_t n)
{
    char rel[256];
    snprintf(rel, sizeof rel, "twin/moe/%s.npy", name);
    pg_npy a;
    pg_err err = {0};
    if (pg_npy_read(&a, check_data(rel), &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        return NULL;
    }
    if (a.rows * a.cols != n) {
        CHECK_MSG(0, "%s: %zu x %zu values, expected %zu", rel, a.rows, a.cols, n);
        pg_npy_free(&a);
        return NULL;
    }
    return a.data; /* owned by the caller */
}

static float *load_f(const char *name, size_t n)
{
    double *d = load(name, n);
    if (!d) return NULL;
    float *f = malloc(sizeof(float) * (n ? n : 1));
    for (size_t i = 0; i < n; i++) f[i] = (float)d[i];
    free(d);
    return f;
}

static void compare(const char *what, const float *got, const char *name, size_t n)
{
    double *want = load(name, n);
    if (!want) return;
    double num = 0.0, den = 0.0;
    size_t worst = 0;
    for (size_t i = 0; i < n; i++) {
        double d = fabs(got[i] - want[i]);
        if (d > num || isnan(d)) num = d, worst = i;
        if (fabs(want[i]) > den) den = fabs(want[i]);
    }
    double e = den > 0.0 ? num / den : num;
    int ok = e < TOL;
    if (verbose || !ok) {
        printf("  %-44s rel %.2e  max diff %.3g at %zu", what, e, num, worst);
        printf("  C:");
        for (size_t i = 0; i < n && i < 3; i++) printf(" %.6g", got[i]);
        printf("  torch:");
        for (size_t i = 0; i < n && i < 3; i++) printf(" %.6g", want[i]);
        printf("\n");
    }
    CHECK_MSG(ok, "%s: C vs torch relative error %.3e >= %.0e", what, e, TOL);
    free(want);
}

static int load_params(pg_moe *m, const char *prefix)
{
    char name[160];
    for (int i = 0; i < PG_MOE_NPARAMS; i++) {
        snprintf(name, sizeof name, "%s%s", prefix, pg_moe_param_names[i]);
        size_t n = pg_moe_param_size(m, i);
        float *f = load_f(name, n);
        if (!f) return -1;
        memcpy(pg_moe_param(m, i, 0), f, sizeof(float) * n);
        free(f);
    }
    return 0;
}

typedef struct twin_batch {
    float *state, *control, *phase, *target;
} twin_batch;

static int load_batch(twin_batch *b, const pg_moe_config *c, const char *prefix, int rows)
{
    char name[64];
    snprintf(name, sizeof name, "%sstate", prefix);
    b->state = load_f(name, (size_t)rows * c->state);
    snprintf(name, sizeof name, "%scontrol", prefix);
    b->control = load_f(name, (size_t)rows * c->window * c->control);
    snprintf(name, sizeof name, "%sphase", prefix);
    b->phase = load_f(name, (size_t)rows * c->gating_in);
    snprintf(name, sizeof name, "%starget", prefix);
    b->target = load_f(name, (size_t)rows * c->output);
    return b->state && b->control && b->phase && b->target ? 0 : -1;
}

static void free_batch(twin_batch *b)
{
    free(b->state), free(b->control), free(b->phase), free(b->target);
}

int main(void)
{
    const char *v = getenv("NN_GRAD_VERBOSE");
    verbose = v && *v && *v != '0';
    openblas_set_num_threads(1);
    pg_moe_config cfg;
    twin_config(&cfg);
    pg_moe m;
    pg_err err = {0};
    if (pg_moe_init(&m, &cfg, B, &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
        return check_report("test_moe_twin");
    }
    twin_batch b0 = {0}, data = {0};
    if (load_params(&m, "w_") != 0 || load_batch(&b0, &cfg, "", B) != 0 ||
        load_batch(&data, &cfg, "data_", 2 * B) != 0) {
        free_batch(&b0), free_batch(&data);
        pg_moe_free(&m);
        return check_report("test_moe_twin");
    }
    nn_rng rng; /* dropout is 0: the masks are all ones */
    nn_rng_seed(&rng, 1);

    /* one training forward and backward */
    float loss = pg_moe_forward(&m, b0.state, b0.control, b0.phase, b0.target, B, 1, &rng);
    compare("prediction", pg_moe_prediction(&m), "out", (size_t)B * cfg.output);
    compare("X^C", m.acts.xc, "xc", (size_t)B * cfg.xc);
    compare("expert weights alpha", m.acts.alpha, "alpha", (size_t)B * cfg.experts);
    compare("loss", &loss, "loss", 1);
    pg_moe_zero_grad(&m);
    pg_moe_backward(&m);
    char what[160], name[160];
    for (int i = 0; i < PG_MOE_NPARAMS; i++) {
        snprintf(what, sizeof what, "d %s", pg_moe_param_names[i]);
        snprintf(name, sizeof name, "g_%s", pg_moe_param_names[i]);
        compare(what, pg_moe_param(&m, i, 1), name, pg_moe_param_size(&m, i));
    }
    for (int i = 0; i < PG_MOE_NSTATS; i++) {
        snprintf(name, sizeof name, "s_%s", pg_moe_stat_names[i]);
        compare(pg_moe_stat_names[i], pg_moe_stat(&m, i), name, pg_moe_stat_size(&m, i));
    }

    /* 10 Adam steps over the two batches in turn, from that state */
    nn_optim_adam opt;
    if (nn_optim_adam_init(&opt, m.n_params, &err) != 0) {
        CHECK_MSG(0, "%s", err.msg);
    } else {
        float losses[STEPS];
        size_t ns = (size_t)B * cfg.state, nc = (size_t)B * cfg.window * cfg.control;
        size_t np = (size_t)B * cfg.gating_in, nt = (size_t)B * cfg.output;
        for (int s = 0; s < STEPS; s++) {
            int j = s % 2;
            losses[s] = pg_moe_forward(&m, data.state + j * ns, data.control + j * nc,
                                       data.phase + j * np, data.target + j * nt, B, 1, &rng);
            pg_moe_zero_grad(&m);
            pg_moe_backward(&m);
            nn_optim_adam_step(&opt, m.params_mem, m.grads_mem, LR);
        }
        compare("training losses (10 Adam steps)", losses, "train_losses", STEPS);
        pg_moe_forward(&m, b0.state, b0.control, b0.phase, NULL, B, 0, NULL);
        compare("inference prediction after training", pg_moe_prediction(&m), "eval_out",
                (size_t)B * cfg.output);
        nn_optim_adam_free(&opt);
    }
    free_batch(&b0), free_batch(&data);
    pg_moe_free(&m);
    return check_report("test_moe_twin");
}
