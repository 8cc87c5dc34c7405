/* test_moe_data: the motion generator's data path and generation loop.
 * pg_moe_data (feature lists, clips from the store with every error message,
 * batches against a naive gather, normalisation), pg_moe_ckpt (state blob,
 * configuration) and pg_moe_gen (several clips together equal one at a time;
 * the loop against a direct transcription of SPEC §7's blending formula). */
#include "check.h"
#include "models/moe/pg_moe.h"
#include "nn/nn_rng.h"
#include "store/pg_moe_ckpt.h"
#include "store/pg_moe_store.h"
#include "models/moe/pg_moe_gen.h"
#include "store/pg_store.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { T = 40 };

static int has(const pg_err *e, const char *s)
{
    int ok = strstr(e->msg, s) != NULL;
    if (!ok)
        fprintf(stderr, "message '%s' lacks '%s'\n", e->msg, s);
    return ok;
}

/* value of feature f at row r, column c */
static float val(int f, size_t r, size_t c) { return 1000.0f * f + 10.0f * (float)r + (float)c; }

static void put(pg_store *s, int64_t id, const char *name, int f, size_t rows, size_t cols,
                const char *label)
{
    pg_err e = {0};
    pg_mat m;
    pg_mat_labels l;
    CHECK(pg_mat_init(&m, rows, cols, &e) == 0);
    CHECK(pg_mat_labels_init(&l, cols, &e) == 0);
    for (size_t r = 0; r < rows; r++)
        for (size_t c = 0; c < cols; c++)
            m.data[r * cols + c] = val(f, r, c);
    for (size_t c = 0; c < cols; c++)
        pg_mat_labels_setf(&l, c, &e, "%s%zu", label, c);
    pg_feature_meta meta = {"test", "{}", "test/1", "0000000000000000"};
    CHECK(pg_store_put_matrix(s, id, name, &m, &l, &meta, &e) == 0);
    pg_mat_free(&m);
    pg_mat_labels_free(&l);
}

static void test_lists(void)
{
    pg_err e = {0};
    char names[PG_MOE_MAX_FEATURES][PG_MOE_NAME_MAX];
    int n;
    CHECK(pg_moe_data_parse_list(names, &n, "mfcc,glove,codes", "--control", &e) == 0);
    CHECK(n == 3 && !strcmp(names[2], "codes"));
    CHECK(pg_moe_data_parse_list(names, &n, "mfcc,,glove", "--control", &e) != 0);
    CHECK(has(&e, "--control: expected a comma-separated list of feature names, got 'mfcc,,glove'"));
    CHECK(pg_moe_data_parse_list(names, &n, "", "--state", &e) != 0 && has(&e, "--state: expected"));
    char longname[100];
    memset(longname, 'x', 80);
    longname[80] = 0;
    CHECK(pg_moe_data_parse_list(names, &n, longname, "--state", &e) != 0 && has(&e, "feature name too long"));
    CHECK(pg_moe_data_parse_list(names, &n, "a,b,c,d,e,f,g,h,i", "--state", &e) != 0 && has(&e, "at most 8 features"));
    CHECK(pg_moe_data_parse_list(names, &n, "a,b,a", "--state", &e) != 0 && has(&e, "feature 'a' listed twice"));
    for (int k = 0; k < PG_MOE_PHASE_SAMPLES; k++)
        CHECK(pg_moe_data_phase_offset(k) == -30 + 5 * k);
}

static pg_moe_features feats(void)
{
    pg_moe_features f;
    memset(&f, 0, sizeof f);
    f.nstate = 2, f.ncontrol = 2;
    snprintf(f.state[0], PG_MOE_NAME_MAX, "s1");
    snprintf(f.state[1], PG_MOE_NAME_MAX, "s2");
    snprintf(f.control[0], PG_MOE_NAME_MAX, "mfcc");
    snprintf(f.control[1], PG_MOE_NAME_MAX, "glove");
    snprintf(f.phase, PG_MOE_NAME_MAX, "phase");
    return f;
}

/* Batch of samples idx from one clip, against a direct gather. */
static void check_batch(const pg_moe_set *d, const pg_moe_clip *c)
{
    size_t idx[4] = {0, 5, 20, T - 2};
    size_t S = 3, Cc = 3, P = 2, W = PG_MOE_WINDOW, GI = 13 * P, OUT = S + 7 * 2 * P;
    float *st = malloc(4 * S * sizeof(float)), *ctl = malloc(4 * W * Cc * sizeof(float));
    float *ph = malloc(4 * GI * sizeof(float)), *tg = malloc(4 * OUT * sizeof(float));
    pg_moe_data_set_batch(d, idx, 4, st, ctl, ph, tg);
    int bad = 0;
    for (size_t b = 0; b < 4; b++) {
        long i = (long)idx[b];
        for (size_t j = 0; j < S; j++)
            bad += st[b * S + j] != c->state[(size_t)i * S + j];
        for (size_t k = 0; k < W; k++) {
            long r = i - 30 + (long)k;
            for (size_t j = 0; j < Cc; j++) {
                float want = r < 0 || r >= (long)c->crows ? 0.0f : c->control[(size_t)r * Cc + j];
                bad += ctl[(b * W + k) * Cc + j] != want;
            }
        }
        for (size_t k = 0; k < 13; k++) {
            long r = i - 30 + 5 * (long)k;
            for (size_t j = 0; j < P; j++) {
                float want = r < 0 || r >= T ? 0.0f : c->phase[(size_t)r * P + j];
                bad += ph[b * GI + k * P + j] != want;
            }
        }
        for (size_t j = 0; j < S; j++)
            bad += tg[b * OUT + j] != c->state[(size_t)(i + 1) * S + j];
        for (size_t m = 0; m < 7; m++) {
            long r = i + 1 + 5 * (long)m;
            for (size_t j = 0; j < P; j++) {
                float wp = r >= T ? 0.0f : c->phase[(size_t)r * P + j];
                float wv = r >= T ? 0.0f : c->phase_vel[(size_t)r * P + j];
                bad += tg[b * OUT + S + m * 2 * P + j] != wp;
                bad += tg[b * OUT + S + m * 2 * P + P + j] != wv;
            }
        }
    }
    CHECK_MSG(bad == 0, "batch: %d values differ from the direct gather", bad);
    free(st), free(ctl), free(ph), free(tg);
}

static void test_store(void)
{
    char path[512];
    snprintf(path, sizeof path, "%s/moe.db", check_tmpdir());
    pg_err e = {0};
    pg_store s;
    CHECK(pg_store_open(&s, path, 0, &e) == 0);
    int64_t a = 0, b = 0, one = 0;
    CHECK(pg_store_clip_ensure(&s, "trn_2023_v0_000_main-agent", "trn_2023_v0_000", "trn", "main-agent", &a, &e) == 0);
    CHECK(pg_store_clip_ensure(&s, "trn_2023_v0_001_main-agent", "trn_2023_v0_001", "trn", "main-agent", &b, &e) == 0);
    CHECK(pg_store_clip_ensure(&s, "trn_2023_v0_002_main-agent", "trn_2023_v0_002", "trn", "main-agent", &one, &e) == 0);
    /* clip a: state s1 (2 cols) + s2 (1), control mfcc T+1 x 2 + glove T-3 x 1, phases 2 */
    put(&s, a, "s1", 1, T, 2, "j.a1");
    put(&s, a, "s2", 2, T, 1, "v");
    put(&s, a, "mfcc", 3, T + 1, 2, "m");
    put(&s, a, "glove", 4, T - 3, 1, "g");
    pg_moe_features f = feats();
    pg_moe_clip c;
    CHECK(pg_moe_store_clip_load(&c, &s, a, &f, 1, &e) != 0);
    CHECK(has(&e, "clip trn_2023_v0_000_main-agent has no feature 'phase' (run the phases stage (pg-pae phases))"));
    put(&s, a, "phase", 5, T, 2, "p");
    put(&s, a, "phase_vel", 6, T - 1, 2, "pv");
    CHECK(pg_moe_store_clip_load(&c, &s, a, &f, 1, &e) != 0);
    CHECK(has(&e, "'phase' is 40 x 2 and 'phase_vel' 39 x 2; the state has 40 rows"));
    put(&s, a, "phase_vel", 6, T, 2, "pv");
    CHECK(pg_moe_store_clip_load(&c, &s, a, &f, 1, &e) == 0);
    CHECK(c.frames == T && c.crows == T + 1 && c.S == 3 && c.Cc == 3 && c.P == 2);
    CHECK(c.state[5 * 3 + 0] == val(1, 5, 0) && c.state[5 * 3 + 2] == val(2, 5, 0));
    /* the control: glove zero-padded to the longest (mfcc's T + 1 rows) */
    CHECK(c.control[(size_t)T * 3 + 1] == val(3, T, 1) && c.control[(size_t)T * 3 + 2] == 0.0f);
    CHECK(c.control[(size_t)(T - 4) * 3 + 2] == val(4, T - 4, 0));
    /* a missing control feature names the stage; codes name the way out */
    pg_moe_features fc = f;
    fc.ncontrol = 3;
    snprintf(fc.control[2], PG_MOE_NAME_MAX, "codes");
    pg_moe_clip tmp;
    CHECK(pg_moe_store_clip_load(&tmp, &s, a, &fc, 1, &e) != 0);
    CHECK(has(&e, "has no feature 'codes' (run the codes stage (pg-codes), or leave it out of --control, e.g. --control mfcc,glove)"));
    snprintf(fc.control[2], PG_MOE_NAME_MAX, "glove2");
    fc.ncontrol = 2;
    snprintf(fc.control[1], PG_MOE_NAME_MAX, "glove2");
    CHECK(pg_moe_store_clip_load(&tmp, &s, a, &fc, 0, &e) != 0 && has(&e, "(run the motion stage (pg-motion))"));
    /* state rows disagree */
    put(&s, b, "s1", 1, T, 2, "j.a1");
    put(&s, b, "s2", 2, T - 1, 1, "v");
    put(&s, b, "mfcc", 3, T + 1, 2, "m");
    put(&s, b, "glove", 4, T, 1, "g");
    CHECK(pg_moe_store_clip_load(&tmp, &s, b, &f, 1, &e) != 0);
    CHECK(has(&e, "clip trn_2023_v0_001_main-agent: state feature 's2' has 39 rows, 's1' 40"));
    /* empty control */
    put(&s, one, "mfcc", 3, 0, 2, "m");
    put(&s, one, "glove", 4, 0, 1, "g");
    pg_moe_features f0 = f;
    CHECK(pg_moe_store_clip_load(&tmp, &s, one, &f0, 0, &e) != 0 && has(&e, "its control features have no rows"));

    /* sets */
    pg_moe_set d;
    pg_moe_data_set_init(&d, 0);
    pg_moe_clip nomotion;
    put(&s, one, "mfcc", 3, 3, 2, "m");
    CHECK(pg_moe_store_clip_load(&nomotion, &s, one, &f, 0, &e) == 0);
    CHECK(pg_moe_data_set_add(&d, &nomotion, &e) != 0 && has(&e, "has no motion to train on"));
    pg_moe_data_clip_free(&nomotion);
    CHECK(pg_moe_data_set_add(&d, &c, &e) == 0);
    CHECK(pg_moe_set_count(&d) == T - 1);
    check_batch(&d, &d.clips[0]);
    /* a single frame has no sample unless the last frame counts */
    put(&s, one, "s1", 1, 1, 2, "j.a1");
    put(&s, one, "s2", 2, 1, 1, "v");
    put(&s, one, "phase", 5, 1, 2, "p");
    put(&s, one, "phase_vel", 6, 1, 2, "pv");
    pg_moe_clip single;
    CHECK(pg_moe_store_clip_load(&single, &s, one, &f, 1, &e) == 0);
    CHECK(pg_moe_data_set_add(&d, &single, &e) != 0 && has(&e, "has a single frame: no sample"));
    pg_moe_set d2;
    pg_moe_data_set_init(&d2, 1);
    CHECK(pg_moe_data_set_add(&d2, &single, &e) == 0 && pg_moe_set_count(&d2) == 1);
    /* include_last: the last frame's next state is zero */
    float st[3], ctl[PG_MOE_WINDOW * 3], ph[26], tg[3 + 28];
    size_t i0 = 0;
    pg_moe_data_set_batch(&d2, &i0, 1, st, ctl, ph, tg);
    CHECK(tg[0] == 0.0f && tg[2] == 0.0f && st[0] == val(1, 0, 0));
    /* widths must agree */
    put(&s, b, "s2", 2, T, 2, "v");
    pg_moe_clip wide;
    CHECK(pg_moe_store_clip_load(&wide, &s, b, &f, 1, &e) != 0); /* b has no phases yet */
    put(&s, b, "phase", 5, T, 2, "p");
    put(&s, b, "phase_vel", 6, T, 2, "pv");
    CHECK(pg_moe_store_clip_load(&wide, &s, b, &f, 1, &e) == 0);
    CHECK(pg_moe_data_set_add(&d, &wide, &e) != 0);
    CHECK(has(&e, "clip trn_2023_v0_001_main-agent has 4 state, 3 control and 2 phase columns; clip trn_2023_v0_000_main-agent has 3, 3 and 2"));
    pg_moe_data_clip_free(&wide);

    /* normalisation: ddof 0 per column, a constant column gets std 1 */
    pg_moe_norm n;
    CHECK(pg_moe_data_norm_init(&n, 3, 2, &e) == 0);
    pg_moe_data_norm_compute(&n, d.clips, d.nclips);
    double m = 0, v = 0;
    for (size_t r = 0; r < T; r++)
        m += val(1, r, 1);
    m /= T;
    for (size_t r = 0; r < T; r++)
        v += (val(1, r, 1) - m) * (val(1, r, 1) - m);
    CHECK_NEAR(n.state_mean[1], m, 1e-3);
    CHECK_NEAR(n.state_std[1], sqrt(v / T), 1e-4);
    CHECK_NEAR(n.phase_mean[0], 5000.0 + 10.0 * (T - 1) / 2.0, 1e-3);
    CHECK(single.state == NULL); /* d2 owns it now */
    pg_moe_norm nc;
    CHECK(pg_moe_data_norm_init(&nc, 3, 2, &e) == 0);
    pg_moe_data_norm_compute(&nc, d2.clips, d2.nclips); /* one frame: every column constant */
    CHECK(nc.state_std[0] == 1.0f && nc.state_mean[0] == val(1, 0, 0) && nc.vel_std[1] == 1.0f);
    pg_moe_data_norm_apply(&nc, &d2.clips[0]);
    CHECK(d2.clips[0].state[0] == 0.0f && d2.clips[0].phase_vel[1] == 0.0f);
    pg_moe_data_norm_free(&n);
    pg_moe_data_norm_free(&nc);
    pg_moe_data_set_free(&d);
    pg_moe_data_set_free(&d2);
    pg_store_close(&s);
}

static void test_ckpt(void)
{
    pg_err e = {0};
    pg_moe_train_state a, b;
    memset(&a, 0, sizeof a);
    nn_rng_seed(&a.rng, 7);
    a.adam_t = 123;
    a.best_val = 0.25;
    a.best_epoch = 4;
    unsigned char blob[PG_MOE_STATE_BYTES];
    pg_moe_ckpt_state_encode(&a, blob);
    CHECK(pg_moe_ckpt_state_decode(&b, blob, &e) == 0);
    CHECK(b.adam_t == 123 && b.best_val == 0.25 && b.best_epoch == 4 && b.rng.s[3] == a.rng.s[3]);
    unsigned char bad[PG_MOE_STATE_BYTES];
    memcpy(bad, blob, sizeof bad);
    bad[0] = 'X';
    CHECK(pg_moe_ckpt_state_decode(&b, bad, &e) != 0 && has(&e, "is not a motion generator trainer's"));
    memcpy(bad, blob, sizeof bad);
    bad[7] = 9;
    CHECK(pg_moe_ckpt_state_decode(&b, bad, &e) != 0 && has(&e, "trainer state version 9 (this build reads 1)"));
    memcpy(bad, blob, sizeof bad);
    memset(bad + 8, 0, 32);
    CHECK(pg_moe_ckpt_state_decode(&b, bad, &e) != 0 && has(&e, "the trainer state is damaged"));

    pg_moe_config c, r;
    pg_moe_config_default(&c, 228);
    c.hidden = 256;
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_moe_ckpt_config_json(&c, &j);
    pg_json_end_object(&j);
    CHECK(pg_json_finish(&j, &e) == 0);
    CHECK(pg_moe_ckpt_config_parse(&r, j.buf, &e) == 0);
    CHECK(r.hidden == 256 && r.state == 228 && r.output == 452 && fabsf(r.dropout - 0.3f) < 1e-7f);
    pg_json_free(&j);
    CHECK(pg_moe_ckpt_config_parse(&r, "{\"state\":228}", &e) != 0 && has(&e, "model configuration: no 'control'"));
    CHECK(pg_moe_ckpt_config_parse(&r, "{\"state\":\"x\"}", &e) != 0 && has(&e, "'state' is 'x' (expected a positive integer)"));
    CHECK(pg_moe_ckpt_config_parse(&r, "{\"state\":1,\"control\":1,\"window\":1,\"enc_width\":1,\"gru_layers\":1,"
                                  "\"xc\":1,\"gating_in\":1,\"gating_hidden\":1,\"experts\":1,\"hidden\":1,"
                                  "\"output\":1,\"enc_dropout\":1.5,\"dropout\":0}", &e) != 0 &&
          has(&e, "'enc_dropout' is '1.5' (expected 0 <= p < 1)"));
}

/* SPEC §7 "Generation" transcribed directly for one clip, B = 1 per step. */
static void generate_direct(pg_moe *m, const pg_moe_norm *n, const float *control, size_t Tg,
                            double lambda, float *poses)
{
    int S = m->cfg.state, P = n->P, GI = m->cfg.gating_in, OUT = m->cfg.output;
    float *xc = malloc(Tg * (size_t)m->cfg.xc * sizeof(float));
    float *track = calloc((Tg + 31) * (size_t)P, sizeof(float));
    float *state = calloc((size_t)S, sizeof(float)), *gin = malloc((size_t)GI * sizeof(float));
    float *out = malloc((size_t)OUT * sizeof(float));
    pg_moe_encode_clip(m, xc, control, (int)Tg);
    for (size_t i = 0; i < Tg; i++) {
        for (int k = 0; k < 13; k++) {
            long f = (long)i - 30 + 5 * k;
            for (int p = 0; p < P; p++)
                gin[k * P + p] = f < 0 ? 0.0f : track[(size_t)f * P + p];
        }
        pg_moe_predict(m, out, state, xc + i * (size_t)m->cfg.xc, gin, 1);
        memcpy(state, out, (size_t)S * sizeof(float));
        memcpy(poses + i * (size_t)S, out, (size_t)S * sizeof(float));
        for (int mm = 0; mm < 7; mm++)
            for (int p = 0; p < P; p++) {
                double th = out[S + mm * 2 * P + p] * n->phase_std[p] + n->phase_mean[p];
                double dv = out[S + mm * 2 * P + P + p] * n->vel_std[p] + n->vel_mean[p];
                double prev = gin[(6 + mm) * P + p] * n->phase_std[p] + n->phase_mean[p];
                double v = lambda * th + (1 - lambda) * (prev + dv);
                track[(i + 1 + 5 * (size_t)mm) * P + p] = (float)((v - n->phase_mean[p]) / n->phase_std[p]);
            }
    }
    free(xc), free(track), free(state), free(gin), free(out);
}

static void test_generate(void)
{
    pg_err e = {0};
    pg_moe_config c;
    pg_moe_config_default(&c, 6);
    c.control = 5, c.enc_width = 4, c.gating_hidden = 8, c.experts = 3, c.hidden = 16;
    c.gating_in = 13 * 2, c.output = 6 + 7 * 4;
    pg_moe m;
    CHECK(pg_moe_init(&m, &c, 32, &e) == 0);
    nn_rng rng;
    nn_rng_seed(&rng, 3);
    pg_moe_init_params(&m, &rng);
    pg_moe_norm n;
    CHECK(pg_moe_data_norm_init(&n, 6, 2, &e) == 0);
    for (int p = 0; p < 2; p++) {
        n.phase_mean[p] = 0.1f * (float)(p + 1), n.phase_std[p] = 0.5f + (float)p;
        n.vel_mean[p] = -0.05f, n.vel_std[p] = 0.2f;
    }
    size_t lens[3] = {50, 37, 1};
    float *ctl[3], *poses[3], *direct = malloc(50 * 6 * sizeof(float));
    pg_moe_gen_clip g[3];
    for (int k = 0; k < 3; k++) {
        ctl[k] = malloc(lens[k] * 5 * sizeof(float));
        poses[k] = malloc(lens[k] * 6 * sizeof(float));
        for (size_t i = 0; i < lens[k] * 5; i++)
            ctl[k][i] = (float)nn_rng_normal(&rng);
        g[k].control = ctl[k], g[k].T = lens[k], g[k].poses = poses[k];
    }
    CHECK(pg_moe_generate(&m, &n, g, 0, 0.5, &e) != 0 && has(&e, "0 clips at once: expected 1..32"));
    pg_moe_norm wrong;
    CHECK(pg_moe_data_norm_init(&wrong, 6, 3, &e) == 0);
    CHECK(pg_moe_generate(&m, &wrong, g, 1, 0.5, &e) != 0 && has(&e, "do not fit 3 phase channels"));
    pg_moe_data_norm_free(&wrong);
    for (int lam = 0; lam < 3; lam++) {
        double lambda = lam * 0.5;
        CHECK(pg_moe_generate(&m, &n, g, 3, lambda, &e) == 0);
        for (int k = 0; k < 3; k++) {
            generate_direct(&m, &n, ctl[k], lens[k], lambda, direct);
            double worst = 0;
            for (size_t i = 0; i < lens[k] * 6; i++) {
                double d = fabs((double)direct[i] - poses[k][i]);
                worst = d > worst ? d : worst;
            }
            CHECK_MSG(worst < 1e-5, "lambda %.1f clip %d: together vs direct differ by %g", lambda, k, worst);
        }
    }
    /* the phase blending matters: λ = 0 and λ = 1 give different motion */
    float *p1 = malloc(50 * 6 * sizeof(float));
    generate_direct(&m, &n, ctl[0], 50, 1.0, p1);
    generate_direct(&m, &n, ctl[0], 50, 0.0, direct);
    double dd = 0;
    for (size_t i = 0; i < 50 * 6; i++)
        dd += fabs((double)p1[i] - direct[i]);
    CHECK(dd > 1e-4);
    free(p1);
    for (int k = 0; k < 3; k++)
        free(ctl[k]), free(poses[k]);
    free(direct);
    pg_moe_data_norm_free(&n);
    pg_moe_free(&m);
}

int main(void)
{
    test_lists();
    test_store();
    test_ckpt();
    test_generate();
    return check_report("test_moe_data");
}
