/* The PAE trainer's library pieces: windows gathered on the fly (clamping,
 * layout, numbering, errors), the checkpoint tensor table, the trainer
 * state blob and the configuration JSON (round trips, every error), and
 * phase extraction of one clip (shapes, labels, the phase manifold, the
 * smoothed phase velocity, errors). */
#include "check.h"
#include "models/pae/pg_pae.h"
#include "store/pg_pae_ckpt.h"
#include "models/pae/pg_pae_phase.h"
#include "models/pae/pg_pae_windows.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A rows x cols clip whose value encodes (clip, row, col). */
static pg_mat clip_mat(size_t rows, size_t cols, int tag)
{
    pg_mat m;
    pg_err e;
    if (pg_mat_init(&m, rows, cols, &e) != 0)
        abort();
    for (size_t r = 0; r < rows; r++)
        for (size_t c = 0; c < cols; c++)
            m.data[r * cols + c] = (float)(tag * 10000 + (int)r * 10 + (int)c);
    return m;
}

static void test_windows(void)
{
    pg_err e = {0};
    pg_pae_windows w;
    CHECK(pg_pae_windows_init(&w, 4, &e) == -1 && strstr(e.msg, "expected an odd number"));
    CHECK(pg_pae_windows_init(&w, 5, &e) == 0);
    pg_mat a = clip_mat(3, 2, 1), b = clip_mat(7, 2, 2), bad = clip_mat(4, 3, 3), empty = {0, 0, NULL};
    CHECK(pg_pae_windows_add(&w, &empty, "e", &e) == -1 && strstr(e.msg, "clip e: no frames"));
    CHECK(pg_pae_windows_add(&w, &a, "a", &e) == 0 && a.data == NULL);
    CHECK(pg_pae_windows_add(&w, &b, "b", &e) == 0);
    CHECK(pg_pae_windows_add(&w, &bad, "c", &e) == -1 &&
          strstr(e.msg, "clip c: 3 channels, the clips before it have 2"));
    pg_mat_free(&bad);
    CHECK(pg_pae_windows_count(&w) == 10);
    size_t clip, frame;
    pg_pae_windows_locate(&w, 0, &clip, &frame);
    CHECK(clip == 0 && frame == 0);
    pg_pae_windows_locate(&w, 2, &clip, &frame);
    CHECK(clip == 0 && frame == 2);
    pg_pae_windows_locate(&w, 3, &clip, &frame);
    CHECK(clip == 1 && frame == 0);
    pg_pae_windows_locate(&w, 9, &clip, &frame);
    CHECK(clip == 1 && frame == 6);

    /* sample 1 = clip a, frame 1: rows clamp(-1..3) = 0 0 1 2 2, [C][T] layout */
    size_t idx[2] = {1, 9};
    float x[2 * 2 * 5];
    pg_pae_windows_batch(&w, idx, 2, x);
    const float want_a0[5] = {10000, 10000, 10010, 10020, 10020};
    const float want_a1[5] = {10001, 10001, 10011, 10021, 10021};
    int ok = 1;
    for (int t = 0; t < 5; t++)
        ok &= x[t] == want_a0[t] && x[5 + t] == want_a1[t];
    CHECK_MSG(ok, "window of clip a, frame 1: %g %g %g %g %g", x[0], x[1], x[2], x[3], x[4]);
    /* sample 9 = clip b, last frame 6: rows 4 5 6 6 6 */
    const float want_b0[5] = {20040, 20050, 20060, 20060, 20060};
    ok = 1;
    for (int t = 0; t < 5; t++)
        ok &= x[10 + t] == want_b0[t] && x[15 + t] == want_b0[t] + 1;
    CHECK(ok);
    pg_pae_windows_free(&w);

    /* a one-frame clip repeats its only row */
    float y[3];
    float one[1] = {7};
    pg_pae_windows_fill(y, one, 1, 1, 0, 3);
    CHECK(y[0] == 7 && y[1] == 7 && y[2] == 7);
}

static void test_state_and_config(void)
{
    pg_err e = {0};
    pg_pae_train_state s, t;
    memset(&s, 0, sizeof s);
    nn_rng_seed(&s.rng, 42);
    s.adam_t = 123456789012LL;
    s.best_val = 0.0123;
    s.best_epoch = 17;
    s.bad_epochs = 3;
    s.stopped = 1;
    unsigned char blob[PG_PAE_STATE_BYTES];
    pg_pae_ckpt_state_encode(&s, blob);
    CHECK(pg_pae_ckpt_state_decode(&t, blob, &e) == 0);
    CHECK(memcmp(&s.rng, &t.rng, sizeof s.rng) == 0 && t.adam_t == s.adam_t &&
          t.best_val == s.best_val && t.best_epoch == 17 && t.bad_epochs == 3 && t.stopped == 1);
    s.best_val = NAN;
    pg_pae_ckpt_state_encode(&s, blob);
    CHECK(pg_pae_ckpt_state_decode(&t, blob, &e) == 0 && isnan(t.best_val));
    unsigned char bad[PG_PAE_STATE_BYTES];
    memcpy(bad, blob, sizeof bad);
    bad[0] = 'X';
    CHECK(pg_pae_ckpt_state_decode(&t, bad, &e) == -1 && strstr(e.msg, "not a PAE trainer's"));
    memcpy(bad, blob, sizeof bad);
    bad[7] = 99;
    CHECK(pg_pae_ckpt_state_decode(&t, bad, &e) == -1 && strstr(e.msg, "version 99"));
    memcpy(bad, blob, sizeof bad);
    memset(bad + 8, 0, 32); /* an all-zero generator cannot come from a seed */
    CHECK(pg_pae_ckpt_state_decode(&t, bad, &e) == -1 && strstr(e.msg, "damaged"));

    pg_pae_config c, d;
    pg_pae_config_default(&c);
    c.hidden_channels = 5;
    c.phase_mode = PG_PHASE_PER_CHANNEL;
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_pae_ckpt_config_json(&c, &j);
    pg_json_end_object(&j);
    CHECK(pg_json_finish(&j, &e) == 0);
    CHECK(pg_pae_ckpt_config_parse(&d, j.buf, &e) == 0);
    CHECK(c.in_channels == d.in_channels && c.hidden_channels == d.hidden_channels &&
          c.phase_channels == d.phase_channels && c.frames == d.frames && c.kernel == d.kernel &&
          c.window == d.window && c.phase_mode == d.phase_mode);
    pg_json_free(&j);
    CHECK(pg_pae_ckpt_config_parse(&d, "{\"in_channels\":78}", &e) == -1 &&
          strstr(e.msg, "no 'hidden_channels'"));
    CHECK(pg_pae_ckpt_config_parse(&d, "{\"in_channels\":-3}", &e) == -1 &&
          strstr(e.msg, "'in_channels' is '-3' (expected a positive integer)"));
    const char *base = "{\"in_channels\":6,\"hidden_channels\":2,\"phase_channels\":2,\"frames\":5,"
                       "\"kernel\":5";
    char buf[512];
    snprintf(buf, sizeof buf, "%s}", base);
    CHECK(pg_pae_ckpt_config_parse(&d, buf, &e) == -1 && strstr(e.msg, "no 'window'"));
    snprintf(buf, sizeof buf, "%s,\"window\":0}", base);
    CHECK(pg_pae_ckpt_config_parse(&d, buf, &e) == -1 && strstr(e.msg, "'window' is '0'"));
    snprintf(buf, sizeof buf, "%s,\"window\":1}", base);
    CHECK(pg_pae_ckpt_config_parse(&d, buf, &e) == -1 && strstr(e.msg, "no 'phase_mode'"));
    snprintf(buf, sizeof buf, "%s,\"window\":1,\"phase_mode\":\"x\"}", base);
    CHECK(pg_pae_ckpt_config_parse(&d, buf, &e) == -1 && strstr(e.msg, "'phase_mode' is 'x'"));
    snprintf(buf, sizeof buf, "%s,\"window\":1,\"phase_mode\":\"reference\"}", base);
    CHECK(pg_pae_ckpt_config_parse(&d, buf, &e) == 0 && d.frames == 5 && d.phase_mode == PG_PHASE_SHARED);
}

static void test_tensors(void)
{
    pg_err e = {0};
    pg_pae_config c;
    pg_pae_config_default(&c);
    pg_pae m;
    CHECK(pg_pae_init(&m, &c, 1, &e) == 0);
    pg_pae_tensors tt;
    memset(&tt, 0, sizeof tt);
    pg_pae_ckpt_tensors_add(&tt, &m, "param/", m.params_mem);
    pg_pae_ckpt_tensors_add(&tt, &m, "adam_m/", m.grads_mem);
    CHECK(tt.n == 2 * PG_PAE_NPARAMS);
    CHECK(strcmp(tt.t[0].name, "param/conv1.weight") == 0 && tt.t[0].ndim == 3 &&
          tt.t[0].shape[0] == 26 && tt.t[0].shape[1] == 78 && tt.t[0].shape[2] == 61);
    CHECK(strcmp(tt.t[PG_PAE_NPARAMS + 13].name, "adam_m/deconv2.bias") == 0 &&
          tt.t[PG_PAE_NPARAMS + 13].shape[0] == 78);
    CHECK(tt.t[6].ndim == 3 && tt.t[6].shape[0] == 1 && tt.t[6].shape[1] == 2); /* fc[1] only */
    size_t total = 0;
    for (int i = 0; i < PG_PAE_NPARAMS; i++)
        total += pg_ckpt_tensor_numel(&tt.t[i]);
    CHECK(total == m.n_params);
    CHECK(tt.t[PG_PAE_NPARAMS + 5].data == pg_pae_param(&m, 5, 1)); /* same offsets */
    /* the parameter hash follows the weights */
    uint64_t h0 = pg_pae_ckpt_params_hash(&m);
    m.params_mem[m.n_params - 1] = 1.0f;
    CHECK(pg_pae_ckpt_params_hash(&m) != h0);
    pg_pae_free(&m);
}

static void test_phases(void)
{
    pg_err e = {0};
    pg_pae_config c = {6, 2, 3, 9, 9, 0.3, PG_PHASE_SHARED};
    pg_pae m;
    CHECK(pg_pae_init(&m, &c, 4, &e) == 0); /* batches of 4: a clip of 10 frames takes 3 */
    nn_rng r;
    nn_rng_seed(&r, 5);
    pg_pae_init_params(&m, &r);
    pg_mat vel;
    CHECK(pg_mat_init(&vel, 10, 6, &e) == 0);
    for (size_t i = 0; i < 60; i++)
        vel.data[i] = (float)sin(0.7 * (double)i) * 0.5f;
    pg_butter bw;
    CHECK(pg_butter_design(&bw, PG_BUTTER_FC, PG_BUTTER_DT, &e) == 0);
    pg_pae_phases ph;
    CHECK(pg_pae_phase_clip(&m, &vel, &bw, &ph, &e) == 0);
    CHECK(ph.phase.rows == 10 && ph.phase.cols == 6 && ph.phase_vel.cols == 6 && ph.params.cols == 12);
    CHECK(strcmp(ph.phase_labels.names[0], "p0.sin") == 0 && strcmp(ph.phase_labels.names[5], "p2.cos") == 0);
    CHECK(strcmp(ph.params_labels.names[4], "p1.amp") == 0 && strcmp(ph.params_labels.names[11], "p2.phase") == 0);
    CHECK(strcmp(ph.vel_labels.names[3], "p1.cos") == 0);
    /* the manifold from the parameters; the parameters of frame 7 equal a
     * lone forward of its window */
    double worst = 0;
    for (size_t t = 0; t < 10; t++)
        for (int i = 0; i < 3; i++) {
            const float *q = pg_mat_row(&ph.params, t) + 4 * i, *p = pg_mat_row(&ph.phase, t) + 2 * i;
            double a = q[0], s = q[3];
            worst = fmax(worst, fabs(p[0] - a * sin(2 * M_PI * s)));
            worst = fmax(worst, fabs(p[1] - a * cos(2 * M_PI * s)));
            CHECK(s > -0.5000001 && s <= 0.5000001);
        }
    CHECK_NEAR(worst, 0, 1e-6);
    float x[6 * 9], amp[3], phs[3];
    pg_pae_windows_fill(x, vel.data, 10, 6, 7, 9);
    pg_pae_forward(&m, x, 1);
    pg_pae_phase_params(&m, amp, NULL, NULL, phs);
    CHECK_NEAR(pg_mat_row(&ph.params, 7)[4], amp[1], 1e-6);
    CHECK_NEAR(pg_mat_row(&ph.params, 7)[11], phs[2], 1e-6);
    /* phase_vel: the Butterworth of the backward difference, first row 0 */
    double d[10], want[10];
    for (size_t t = 0; t < 10; t++)
        d[t] = t ? (double)pg_mat_row(&ph.phase, t)[4] - pg_mat_row(&ph.phase, t - 1)[4] : 0.0;
    CHECK(pg_butter_columns(&bw, d, 10, 1, &e) == 0);
    memcpy(want, d, sizeof d);
    double got[10];
    for (size_t t = 0; t < 10; t++)
        got[t] = pg_mat_row(&ph.phase_vel, t)[4];
    CHECK_CLOSE("phase_vel p2.sin", got, want, 10, 1e-6);
    CHECK(got[0] == 0.0);
    pg_pae_phases_free(&ph);

    /* errors */
    pg_mat wrong;
    CHECK(pg_mat_init(&wrong, 5, 7, &e) == 0);
    CHECK(pg_pae_phase_clip(&m, &wrong, &bw, &ph, &e) == -1 &&
          strstr(e.msg, "velocities have 7 columns, the model reads 6"));
    pg_mat_free(&wrong);
    pg_mat none = {0, 0, NULL};
    CHECK(pg_pae_phase_clip(&m, &none, &bw, &ph, &e) == -1 && strstr(e.msg, "no frames"));
    pg_mat_free(&vel);
    pg_pae_free(&m);
}

int main(void)
{
    test_windows();
    test_state_and_config();
    test_tensors();
    test_phases();
    return check_report("test_pae_train");
}
