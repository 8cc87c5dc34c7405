/* pg-plot: SVG pictures of a trained periodic autoencoder (DeepPhase,
 * SPEC §7): a clip's phase channels, or the training loss per epoch.
 * pg-pae trains the model. */
#include "cli/pg_blas_pin.h"
#include "cli/pg_cli.h"
#include "nn/nn_gemm.h"
#include "cli/pg_opt.h"
#include "cli/pg_pae_opt.h"
#include "cli/pg_version.h"
#include "models/pae/pg_pae_phase.h"
#include "store/pg_ckpt.h"
#include "store/pg_model.h"
#include "store/pg_pae_ckpt.h"
#include "store/pg_store.h"
#include "util/pg_svg.h"

#include <cblas.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *prog = "pg-plot";

static void usage(FILE *f)
{
    fprintf(f,
        "Usage: pg-plot --store STORE --model NAME --clip NAME [--start S] [--seconds S] -o FILE.svg\n"
        "       pg-plot --store STORE --model NAME --loss -o FILE.svg\n"
        "\n"
        "plot: an SVG picture of a periodic autoencoder.\n"
        "  -s, --store STORE        the feature store\n"
        "  -m, --model NAME         the trained model\n"
        "  -o, --out FILE.svg       the picture\n"
        "      --loss               the training and validation loss per epoch\n"
        "      --clip NAME          the phase channels of this clip\n"
        "      --start S            first second shown (0)\n"
        "      --seconds S          seconds shown (10)\n"
        "      --weights W          final (the last checkpoint, default) or best (lowest\n"
        "                           validation loss)\n"
        "      --threads N          threads of the products (1; any count, the same bytes)\n"
        "  -h, --help               show this help\n"
        "      --version            show the version, compiler and BLAS\n"
        "Exit status: 0 done, 1 failure (bad input), 2 usage error.\n");
}

enum { O_LOSS = 256, O_START, O_SECONDS, O_WEIGHTS, O_THREADS };

static const char *const palette[8] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                       "#9467bd", "#8c564b", "#e377c2", "#17becf"};

/* The training (and validation) loss per epoch, log scale. */
static int plot_loss(pg_store *s, const pg_model_info *info, const char *out, pg_err *e)
{
    pg_train_log *rows;
    size_t n;
    if (pg_ckpt_log(s, info->id, &rows, &n, e) != 0)
        return -1;
    if (n == 0) {
        free(rows);
        return pg_err_fail(e, "model '%s' has no training log yet", info->name);
    }
    double *x = malloc(n * sizeof *x), *yt = malloc(n * sizeof *yt), *yv = malloc(n * sizeof *yv);
    if (!x || !yt || !yv) {
        free(x), free(yt), free(yv), free(rows);
        return pg_err_fail(e, "out of memory");
    }
    double lo = INFINITY, hi = -INFINITY;
    int has_val = 0;
    for (size_t i = 0; i < n; i++) {
        x[i] = rows[i].epoch;
        yt[i] = rows[i].train_loss;
        yv[i] = rows[i].val_loss;
        for (int k = 0; k < 2; k++) {
            double v = k ? yv[i] : yt[i];
            if (isfinite(v) && v > 0) {
                lo = v < lo ? v : lo;
                hi = v > hi ? v : hi;
                has_val |= k;
            }
        }
    }
    if (!(lo <= hi)) {
        lo = 1e-3;
        hi = 1;
    }
    pg_svg g;
    pg_svg_init(&g, 720, 440);
    char title[400];
    snprintf(title, sizeof title, "PAE %s: loss per epoch (MSE, log scale)", info->name);
    pg_svg_text(&g, 360, 22, title, 14, "middle", "#000000", 0);
    pg_svg_panel p = {80, 40, 600, 340, x[0] - 0.5, x[n - 1] + 0.5, lo / 1.15, hi * 1.15, 1};
    if (n == 1)
        p.x0 = x[0] - 1, p.x1 = x[0] + 1;
    pg_svg_axes(&g, &p, 10, 6, "epoch", "loss");
    pg_svg_plot(&g, &p, x, yt, n, palette[0], 1.8);
    if (has_val)
        pg_svg_plot(&g, &p, x, yv, n, palette[1], 1.8);
    pg_svg_line(&g, 560, 56, 584, 56, palette[0], 2, NULL);
    pg_svg_text(&g, 590, 60, "training", 11, "start", "#000000", 0);
    if (has_val) {
        pg_svg_line(&g, 560, 74, 584, 74, palette[1], 2, NULL);
        pg_svg_text(&g, 590, 78, "validation", 11, "start", "#000000", 0);
    }
    int rc = pg_svg_write(&g, out, e);
    pg_svg_free(&g);
    free(x), free(yt), free(yv), free(rows);
    return rc;
}

/* The phase channels of a clip over [start, start + seconds): per channel
 * the phase S as a sawtooth in [0, 1) (wrapping where it completes a
 * period) over the amplitude A (grey, scaled by the largest amplitude
 * shown), as in DeepPhase's phase-channel pictures. */
static int plot_phases(pg_store *s, pg_pae_ckpt_model *lm, const char *clip, double start,
                       double seconds, const char *out, pg_err *e)
{
    int64_t id;
    int r = pg_store_clip_find(s, clip, &id, e);
    if (r != 0)
        return r < 0 ? -1 : pg_err_fail(e, "%s: no clip named '%s'", s->path, clip);
    pg_clip_info ci;
    if (pg_store_clip_get(s, id, &ci, e) != 0)
        return -1;
    pg_mat vel;
    r = pg_store_get_matrix(s, id, lm->feature, &vel, NULL, e);
    if (r != 0)
        return r < 0 ? -1 : pg_err_fail(e, "clip %s has no feature '%s' (run the motion stage first)",
                                    clip, lm->feature);
    pg_butter bw;
    pg_pae_phases ph;
    memset(&ph, 0, sizeof ph);
    if (pg_pae_phase_filter(ci.fps, ci.name, PG_BUTTER_FC, &bw, e) != 0 ||
        pg_pae_phase_clip(&lm->m, &vel, &bw, &ph, e) != 0) {
        pg_mat_free(&vel);
        return -1;
    }
    pg_mat_free(&vel);
    double fps = ci.fps > 0 ? ci.fps : lm->fps;
    size_t T = ph.params.rows, f0 = (size_t)floor(start * fps), f1 = f0 + (size_t)ceil(seconds * fps);
    if (f0 >= T) {
        pg_pae_phases_free(&ph);
        return pg_err_fail(e, "--start %g s is past the end of clip %s (%.2f s)", start, clip,
                       (double)T / fps);
    }
    if (f1 > T)
        f1 = T;
    size_t n = f1 - f0;
    int P = lm->m.cfg.phase_channels;
    double *tx = malloc(n * sizeof *tx), *ys = malloc(n * sizeof *ys), *ya = malloc(n * sizeof *ya);
    if (!tx || !ys || !ya) {
        free(tx), free(ys), free(ya);
        pg_pae_phases_free(&ph);
        return pg_err_fail(e, "out of memory");
    }
    double amax = 0;
    for (size_t f = f0; f < f1; f++)
        for (int i = 0; i < P; i++) {
            double a = pg_mat_row(&ph.params, f)[4 * i];
            amax = a > amax ? a : amax;
        }
    double top = 46, ph_h = 56, gap = 22, left = 70, width = 820;
    pg_svg g;
    pg_svg_init(&g, left + width + 150, top + P * (ph_h + gap) + 30);
    char title[600];
    snprintf(title, sizeof title, "%s: phase channels of PAE %s, %.1f-%.1f s (phase S in periods, "
             "grey: amplitude A / %.3g)", clip, lm->info.name, (double)f0 / fps, (double)f1 / fps,
             amax > 0 ? amax : 1.0);
    pg_svg_text(&g, left, 24, title, 13, "start", "#000000", 0);
    for (int i = 0; i < P; i++) {
        double fsum = 0, asum = 0;
        for (size_t k = 0; k < n; k++) {
            const float *q = pg_mat_row(&ph.params, f0 + k) + 4 * i;
            tx[k] = (double)(f0 + k) / fps;
            double sv = q[3] - floor(q[3]);
            ys[k] = sv;
            ya[k] = amax > 0 ? q[0] / amax : 0;
            fsum += q[1];
            asum += q[0];
        }
        pg_svg_panel p = {left, top + i * (ph_h + gap), width, ph_h, tx[0],
                          n > 1 ? tx[n - 1] : tx[0] + 1.0 / fps, 0, 1, 0};
        pg_svg_axes(&g, &p, 10, 2, i == P - 1 ? "time (s)" : NULL, NULL);
        pg_svg_plot(&g, &p, tx, ya, n, "#aaaaaa", 1.2);
        /* the sawtooth, split at wraps so no vertical strokes are drawn */
        size_t k0 = 0;
        for (size_t k = 1; k <= n; k++)
            if (k == n || fabs(ys[k] - ys[k - 1]) > 0.5) {
                pg_svg_plot(&g, &p, tx + k0, ys + k0, k - k0, palette[i % 8], 1.4);
                k0 = k;
            }
        char lab[128];
        snprintf(lab, sizeof lab, "p%d", i);
        pg_svg_text(&g, left - 40, p.py + ph_h / 2 + 4, lab, 12, "middle", palette[i % 8], 0);
        snprintf(lab, sizeof lab, "F %.2f Hz", n ? fsum / (double)n : 0.0);
        pg_svg_text(&g, left + width + 8, p.py + ph_h / 2 - 4, lab, 10, "start", "#000000", 0);
        snprintf(lab, sizeof lab, "A %.3g", n ? asum / (double)n : 0.0);
        pg_svg_text(&g, left + width + 8, p.py + ph_h / 2 + 10, lab, 10, "start", "#000000", 0);
    }
    int rc = pg_svg_write(&g, out, e);
    pg_svg_free(&g);
    free(tx), free(ys), free(ya);
    pg_pae_phases_free(&ph);
    return rc;
}

static const struct option plot_lopts[] = {
    {"store", required_argument, NULL, 's'},      {"model", required_argument, NULL, 'm'},
    {"clip", required_argument, NULL, 'c'},       {"out", required_argument, NULL, 'o'},
    {"loss", no_argument, NULL, O_LOSS},          {"start", required_argument, NULL, O_START},
    {"seconds", required_argument, NULL, O_SECONDS}, {"weights", required_argument, NULL, O_WEIGHTS},
    {"threads", required_argument, NULL, O_THREADS}, PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'},
    {NULL, 0, NULL, 0}};

int main(int argc, char **argv)
{
    pg_blas_pin(argc, argv); /* the same kernel on every machine: same bytes */
    const char *store = NULL, *model = NULL, *clip = NULL, *out = NULL, *weights = "final";
    int loss = 0, threads = 1, c;
    double start = 0, seconds = 10;
    while ((c = getopt_long(argc, argv, "s:m:c:o:h", plot_lopts, NULL)) != -1) {
        const char *bad = NULL;
        switch (c) {
        case 's': store = optarg; break;
        case 'm': model = optarg; break;
        case 'c': clip = optarg; break;
        case 'o': out = optarg; break;
        case O_LOSS: loss = 1; break;
        case O_START: if (pg_opt_num(optarg, 0, 1e7, &start)) bad = "start: expected seconds >= 0"; break;
        case O_SECONDS: if (pg_opt_num(optarg, 1e-3, 1e6, &seconds)) bad = "seconds: expected a positive number"; break;
        case O_WEIGHTS: if (pg_pae_opt_weights(optarg, &weights)) bad = PG_PAE_OPT_WEIGHTS_BAD; break;
        case O_THREADS: if (pg_opt_int(optarg, 1, 256, &threads)) bad = "threads: expected 1..256"; break;
        case PG_VERSION_OPT: return pg_version_print(prog);
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
        if (bad) {
            fprintf(stderr, "%s: --%s, got '%s'\n", prog, bad, optarg);
            return 2;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s'\n", prog, argv[optind]);
        return 2;
    }
    if (!store || !model || !out) {
        fprintf(stderr, "%s: plot needs --store STORE, --model NAME and -o FILE.svg (see --help)\n", prog);
        return 2;
    }
    if (loss == !!clip) {
        fprintf(stderr, "%s: plot needs one of --loss or --clip NAME\n", prog);
        return 2;
    }
    pg_err e = pg_cli_err();
    pg_store s;
    if (pg_store_open(&s, store, PG_STORE_READONLY, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    nn_gemm gemm;
    if (nn_gemm_init(&gemm, threads, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pg_store_close(&s);
        return 1;
    }
    int rc;
    if (loss) {
        pg_model_info info;
        memset(&info, 0, sizeof info);
        int r = pg_model_find(&s, model, &info, &e);
        if (r == 0 && strcmp(info.kind, "pae") != 0)
            r = pg_err_fail(&e, "model '%s' is a %s model, not a pae", model, info.kind);
        rc = r == 0 ? plot_loss(&s, &info, out, &e) : -1;
        pg_model_info_free(&info);
    } else {
        pg_pae_ckpt_model lm;
        rc = pg_pae_ckpt_model_load(&s, model, weights, 512, &lm, &e);
        lm.m.gemm = &gemm;
        if (rc == 0)
            rc = plot_phases(&s, &lm, clip, start, seconds, out, &e);
        pg_pae_ckpt_model_free(&lm);
    }
    if (rc != 0)
        fprintf(stderr, "%s: %s\n", prog, e.msg);
    else
        fprintf(stderr, "%s: wrote %s\n", prog, out);
    nn_gemm_free(&gemm);
    pg_store_close(&s);
    return rc != 0 ? 1 : 0;
}

