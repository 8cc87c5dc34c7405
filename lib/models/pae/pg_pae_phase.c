/* pg_pae_phase: see pg_pae_phase.h. */
#include "models/pae/pg_pae_phase.h"
#include "models/pae/pg_pae_windows.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void pg_pae_phases_free(pg_pae_phases *p)
{
    pg_mat_free(&p->phase);
    pg_mat_free(&p->phase_vel);
    pg_mat_free(&p->params);
    pg_mat_labels_free(&p->phase_labels);
    pg_mat_labels_free(&p->vel_labels);
    pg_mat_labels_free(&p->params_labels);
}

static int make_labels(pg_pae_phases *o, int P, pg_err *err)
{
    static const char *const prm[4] = {"amp", "freq", "offset", "phase"};
    if (pg_mat_labels_init(&o->phase_labels, (size_t)2 * P, err) != 0 ||
        pg_mat_labels_init(&o->vel_labels, (size_t)2 * P, err) != 0 ||
        pg_mat_labels_init(&o->params_labels, (size_t)4 * P, err) != 0)
        return -1;
    for (int i = 0; i < P; i++) {
        for (int k = 0; k < 2; k++) {
            const char *sc = k ? "cos" : "sin";
            if (pg_mat_labels_setf(&o->phase_labels, (size_t)(2 * i + k), err, "p%d.%s", i, sc) != 0 ||
                pg_mat_labels_setf(&o->vel_labels, (size_t)(2 * i + k), err, "p%d.%s", i, sc) != 0)
                return -1;
        }
        for (int k = 0; k < 4; k++)
            if (pg_mat_labels_setf(&o->params_labels, (size_t)(4 * i + k), err, "p%d.%s", i, prm[k]) != 0)
                return -1;
    }
    return 0;
}

int pg_pae_phase_clip(pg_pae *m, const pg_mat *vel, const pg_butter *filter, pg_pae_phases *out,
                       pg_err *err)
{
    memset(out, 0, sizeof *out);
    const pg_pae_config *c = &m->cfg;
    int P = c->phase_channels, T = c->frames;
    if (vel->rows == 0)
        return pg_err_fail(err, "velocities have no frames");
    if (vel->cols != (size_t)c->in_channels)
        return pg_err_fail(err, "velocities have %zu columns, the model reads %d", vel->cols,
                       c->in_channels);
    size_t rows = vel->rows, per = (size_t)c->in_channels * (size_t)T;
    size_t bmax = (size_t)m->batch_max;
    float *x = malloc(bmax * per * sizeof *x);
    float *amp = malloc(bmax * (size_t)P * sizeof *amp), *freq = malloc(bmax * (size_t)P * sizeof *freq);
    float *off = malloc(bmax * (size_t)P * sizeof *off), *ph = malloc(bmax * (size_t)P * sizeof *ph);
    double *d = malloc(rows * (size_t)2 * P * sizeof *d);
    int rc = -1;
    if (!x || !amp || !freq || !off || !ph || !d) {
        pg_err_fail(err, "phases: out of memory for %zu frames", rows);
        goto done;
    }
    if (make_labels(out, P, err) != 0 || pg_mat_init(&out->phase, rows, (size_t)2 * P, err) != 0 ||
        pg_mat_init(&out->phase_vel, rows, (size_t)2 * P, err) != 0 ||
        pg_mat_init(&out->params, rows, (size_t)4 * P, err) != 0)
        goto done;
    for (size_t f0 = 0; f0 < rows; f0 += bmax) {
        size_t B = rows - f0 < bmax ? rows - f0 : bmax;
        for (size_t b = 0; b < B; b++)
            pg_pae_windows_fill(x + b * per, vel->data, rows, vel->cols, f0 + b, T);
        pg_pae_forward(m, x, (int)B);
        pg_pae_phase_params(m, amp, freq, off, ph);
        for (size_t b = 0; b < B; b++) {
            float *pr = pg_mat_row(&out->phase, f0 + b), *qr = pg_mat_row(&out->params, f0 + b);
            for (int i = 0; i < P; i++) {
                size_t k = b * (size_t)P + (size_t)i;
                double a = amp[k], s = 2.0 * M_PI * (double)ph[k];
                pr[2 * i] = (float)(a * sin(s));
                pr[2 * i + 1] = (float)(a * cos(s));
                qr[4 * i] = amp[k];
                qr[4 * i + 1] = freq[k];
                qr[4 * i + 2] = off[k];
                qr[4 * i + 3] = ph[k];
            }
        }
    }
    /* velocities of the phases: backward difference, v[0] = 0, then the
     * zero-phase Butterworth per column, in double as for joints */
    size_t W = (size_t)2 * P;
    for (size_t r = 0; r < rows; r++)
        for (size_t k = 0; k < W; k++)
            d[r * W + k] = r == 0 ? 0.0
                                  : (double)out->phase.data[r * W + k] -
                                        (double)out->phase.data[(r - 1) * W + k];
    if (pg_butter_columns(filter, d, rows, W, err) != 0)
        goto done;
    for (size_t i = 0; i < rows * W; i++)
        out->phase_vel.data[i] = (float)d[i];
    rc = 0;
done:
    if (rc != 0)
        pg_pae_phases_free(out);
    free(x);
    free(amp);
    free(freq);
    free(off);
    free(ph);
    free(d);
    return rc;
}

int pg_pae_phase_filter(double fps, const char *clip, double cutoff, pg_butter *bw, pg_err *e)
{
    double f = fps > 0 ? floor(fps + 0.5) : 30.0;
    if (pg_butter_design(bw, cutoff, 1.0 / f, e) != 0)
        return pg_err_prefix(e, "clip %s at %g fps", clip, f);
    return 0;
}
