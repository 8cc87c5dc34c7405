/* test_vqvae_store: the VQ-VAE's side of the store.
 *
 * pg_vqvae_data: training blocks of a split and role in the documented order,
 * padding by the last frame and Conv1d's layout, the data key, inference
 * blocks covering the interlocutor once; one test per error message.
 * pg_vqvae_ckpt: tensor names and shapes, a checkpoint round trip, the
 * trainer-state blob and the configuration JSON (and their errors), the
 * extraction hash. */
#include "store/pg_store_sql.h"
#include "check.h"
#include "models/vqvae/pg_vqvae.h"
#include "store/pg_ckpt.h"
#include "store/pg_stage.h"
#include "store/pg_store.h"
#include "store/pg_vqvae_store.h"
#include "store/pg_vqvae_ckpt.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { ROWS = 10, COLS = 3, FRAMES = 6 };

static int64_t clip(pg_store *s, const char *name, const char *session, const char *split,
                    const char *role)
{
    pg_err e = {0};
    int64_t id = 0;
    CHECK(pg_store_clip_ensure(s, name, session, split, role, &id, &e) == 0);
    return id;
}

/* feature value of clip k, row r, column c: 1000k + 10r + c */
static void put_feature(pg_store *s, int64_t id, int k, size_t rows, size_t cols, float shift)
{
    pg_err e = {0};
    pg_mat m;
    pg_mat_labels l;
    CHECK(pg_mat_init(&m, rows, cols, &e) == 0);
    CHECK(pg_mat_labels_init(&l, cols, &e) == 0);
    for (size_t r = 0; r < rows; r++)
        for (size_t c = 0; c < cols; c++) m.data[r * cols + c] = 1000.0f * k + 10.0f * r + c + shift;
    for (size_t c = 0; c < cols; c++) pg_mat_labels_setf(&l, c, &e, "j.r%zu", c);
    pg_feature_meta meta = {"motion", "{}", "motion/1", "0000000000000000"};
    CHECK(pg_store_put_matrix(s, id, "vq_rotvec", &m, &l, &meta, &e) == 0);
    pg_mat_free(&m);
    pg_mat_labels_free(&l);
}

static void block(pg_store *s, int64_t id, const char *kind, int64_t src, int idx, int start,
                  int end)
{
    char sql[256];
    pg_err e = {0};
    snprintf(sql, sizeof sql,
             "INSERT OR REPLACE INTO block(clip_id, kind, source_clip_id, idx, piece, beat_start, "
             "beat_end, start_frame, end_frame) VALUES (%lld, '%s', %lld, %d, 0, 0, %d, %d, %d)",
             (long long)id, kind, (long long)src, idx, end - start, start, end);
    CHECK_MSG(pg_store_exec(s, sql, &e) == 0, "%s", e.msg);
}

static void exec(pg_store *s, const char *sql)
{
    pg_err e = {0};
    CHECK_MSG(pg_store_exec(s, sql, &e) == 0, "%s", e.msg);
}

static void expect_err(int rc, int want, const pg_err *e, const char *msg)
{
    CHECK_MSG(rc == want, "rc %d, want %d (%s)", rc, want, e->msg);
    CHECK_MSG(strstr(e->msg, msg) != NULL, "message '%s' lacks '%s'", e->msg, msg);
}

static void test_data(void)
{
    pg_err e = {0};
    pg_store s;
    char path[512];
    snprintf(path, sizeof path, "%s/vq.db", check_tmpdir());
    CHECK(pg_store_open(&s, path, 0, &e) == 0);
    int64_t tm = clip(&s, "trn_2023_v0_000_main-agent", "trn_2023_v0_000", "trn", "main-agent");
    int64_t ti = clip(&s, "trn_2023_v0_000_interloctr", "trn_2023_v0_000", "trn", "interloctr");
    int64_t vm = clip(&s, "val_2023_v0_000_main-agent", "val_2023_v0_000", "val", "main-agent");
    int64_t vi = clip(&s, "val_2023_v0_000_interloctr", "val_2023_v0_000", "val", "interloctr");
    put_feature(&s, tm, 1, ROWS, COLS, 0);
    put_feature(&s, ti, 2, ROWS, COLS, 0);
    put_feature(&s, vm, 3, ROWS, COLS, 0);
    put_feature(&s, vi, 4, ROWS, COLS, 0);
    /* inserted out of order: the interlocutor's motion cut by both audios */
    block(&s, ti, "train", ti, 0, 6, 10);
    block(&s, ti, "train", tm, 1, 3, 8);
    block(&s, ti, "train", tm, 0, 0, 3);
    block(&s, tm, "train", tm, 0, 1, 7);
    block(&s, vm, "train", vm, 0, 2, 5);

    pg_vqvae_data d;
    CHECK(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", FRAMES, 0, &e) == 0);
    CHECK(d.nblocks == 4 && d.nclips == 2 && d.channels == COLS && d.frames == FRAMES);
    /* order: motion clip, source clip, index */
    int want[4][3] = {{0, 1, 6}, {1, 0, 3}, {1, 3, 5}, {1, 6, 4}}; /* clip slot, start, len */
    int order = 1;
    for (int i = 0; i < 4; i++)
        order &= (int)d.blocks[i].clip == want[i][0] && d.blocks[i].start == want[i][1] &&
                 d.blocks[i].len == want[i][2];
    CHECK_MSG(order, "training blocks not in (clip, source, idx) order");
    CHECK(d.clip_ids[0] == tm && d.clip_ids[1] == ti);
    /* gather: [C][T], the last frame repeated */
    size_t which[2] = {2, 0};
    float x[2 * COLS * FRAMES];
    pg_vqvae_data_gather(&d, which, 2, x);
    int ok = 1;
    for (int c = 0; c < COLS; c++)
        for (int t = 0; t < FRAMES; t++) {
            int r0 = 3 + (t < 5 ? t : 4), r1 = 1 + t;
            ok &= x[c * FRAMES + t] == 2000.0f + 10.0f * r0 + c;
            ok &= x[COLS * FRAMES + c * FRAMES + t] == 1000.0f + 10.0f * r1 + c;
        }
    CHECK_MSG(ok, "gather: wrong rows, padding or layout");
    char key[17];
    memcpy(key, d.key, sizeof key);
    pg_vqvae_data_free(&d);

    /* role filter; the key is stable and follows the data */
    CHECK(pg_vqvae_store_load_train(&d, &s, "trn", "main-agent", "vq_rotvec", FRAMES, 0, &e) == 0);
    CHECK(d.nblocks == 1 && d.clip_ids[0] == tm);
    pg_vqvae_data_free(&d);
    CHECK(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", FRAMES, 0, &e) == 0);
    CHECK(strcmp(d.key, key) == 0);
    pg_vqvae_data_free(&d);
    /* the key alone: the same key and shapes, no data */
    CHECK(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", FRAMES, PG_VQDATA_KEY_ONLY, &e) == 0);
    CHECK(strcmp(d.key, key) == 0 && d.nblocks == 4 && d.mats[1].rows == ROWS &&
          d.mats[1].cols == COLS && d.mats[1].data == NULL);
    pg_vqvae_data_free(&d);
    CHECK(pg_vqvae_store_load_train(&d, &s, NULL, NULL, "vq_rotvec", FRAMES, 0, &e) == 0);
    CHECK(d.nblocks == 5 && d.nclips == 3 && strcmp(d.key, key) != 0);
    pg_vqvae_data_free(&d);
    put_feature(&s, ti, 2, ROWS, COLS, 0.5f);
    CHECK(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", FRAMES, 0, &e) == 0);
    CHECK_MSG(strcmp(d.key, key) != 0, "the data key ignores a changed feature");
    pg_vqvae_data_free(&d);
    put_feature(&s, ti, 2, ROWS, COLS, 0);
    block(&s, ti, "train", ti, 0, 5, 10);
    CHECK(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", FRAMES, 0, &e) == 0);
    CHECK_MSG(strcmp(d.key, key) != 0, "the data key ignores a changed block");
    pg_vqvae_data_free(&d);
    block(&s, ti, "train", ti, 0, 6, 10);

    /* errors */
    expect_err(pg_vqvae_store_load_train(&d, &s, "tst", NULL, "vq_rotvec", FRAMES, 0, &e), 1, &e,
               "no training blocks of split 'tst' (run pg-blocks first)");
    expect_err(pg_vqvae_store_load_train(&d, &s, "val", "interloctr", "vq_rotvec", FRAMES, 0, &e), 1, &e,
               "no training blocks of split 'val' and role interloctr");
    expect_err(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "rot6d", FRAMES, 0, &e), -1, &e,
               "clip trn_2023_v0_000_main-agent: no feature 'rot6d' (run pg-motion first)");
    expect_err(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", 0, 0, &e), -1, &e,
               "0 frames per sample (expected >= 1)");
    expect_err(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", 5, 0, &e), -1, &e,
               "clip trn_2023_v0_000_main-agent: block 0 has frames 1..7 (expected 1..5 frames");
    block(&s, ti, "train", ti, 0, 6, 11);
    expect_err(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", FRAMES, 0, &e), -1, &e,
               "clip trn_2023_v0_000_interloctr: block 0 (frames 6..11) runs past the 10 rows of "
               "its feature");
    expect_err(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", FRAMES, PG_VQDATA_KEY_ONLY,
                                    &e), -1, &e, "block 0 (frames 6..11) runs past the 10 rows");
    block(&s, ti, "train", ti, 0, 7, 7);
    expect_err(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", FRAMES, 0, &e), -1, &e,
               "block 0 has frames 7..7");
    block(&s, ti, "train", ti, 0, 6, 10);
    put_feature(&s, ti, 2, ROWS, COLS + 1, 0);
    expect_err(pg_vqvae_store_load_train(&d, &s, "trn", NULL, "vq_rotvec", FRAMES, 0, &e), -1, &e,
               "clip trn_2023_v0_000_interloctr: feature 'vq_rotvec' has 4 columns, other "
               "clips' have 3");
    put_feature(&s, ti, 2, ROWS, COLS, 0);

    /* inference: the main agent's blocks over the interlocutor, in order */
    block(&s, ti, "infer", tm, 0, 0, 4);
    block(&s, ti, "infer", tm, 2, 7, 10);
    block(&s, ti, "infer", tm, 1, 4, 7);
    int64_t partner = 0;
    CHECK(pg_vqvae_store_load_infer(&d, &s, tm, "vq_rotvec", FRAMES, &partner, &e) == 0);
    CHECK(partner == ti && d.nblocks == 3 && d.nclips == 1 && d.clip_ids[0] == ti);
    CHECK(d.blocks[1].start == 4 && d.blocks[1].len == 3 && d.blocks[2].start == 7);
    pg_vqvae_data_free(&d);
    expect_err(pg_vqvae_store_load_infer(&d, &s, ti, "vq_rotvec", FRAMES, &partner, &e), -1, &e,
               "clip trn_2023_v0_000_interloctr: not a main-agent clip");
    expect_err(pg_vqvae_store_load_infer(&d, &s, vm, "vq_rotvec", FRAMES, &partner, &e), -1, &e,
               "clip val_2023_v0_000_main-agent: no inference blocks over "
               "val_2023_v0_000_interloctr (run pg-blocks first)");
    int64_t lone = clip(&s, "loose_main-agent", "loose", "trn", "main-agent");
    expect_err(pg_vqvae_store_load_infer(&d, &s, lone, "vq_rotvec", FRAMES, &partner, &e), -1, &e,
               "clip loose_main-agent: no interlocutor clip in its session");
    block(&s, ti, "infer", tm, 1, 5, 7);
    expect_err(pg_vqvae_store_load_infer(&d, &s, tm, "vq_rotvec", FRAMES, &partner, &e), -1, &e,
               "clip trn_2023_v0_000_main-agent: inference block 1 starts at frame 5, expected 4");
    block(&s, ti, "infer", tm, 1, 4, 7);
    block(&s, ti, "infer", tm, 2, 7, 9);
    expect_err(pg_vqvae_store_load_infer(&d, &s, tm, "vq_rotvec", FRAMES, &partner, &e), -1, &e,
               "the inference blocks cover frames 0..9 of trn_2023_v0_000_interloctr's 10");
    block(&s, ti, "infer", tm, 2, 7, 15);
    expect_err(pg_vqvae_store_load_infer(&d, &s, tm, "vq_rotvec", FRAMES, &partner, &e), -1, &e,
               "block 2 has frames 7..15 (expected 1..6 frames");
    exec(&s, "DELETE FROM feature WHERE name = 'vq_rotvec' AND clip_id = "
             "(SELECT id FROM clip WHERE name = 'trn_2023_v0_000_interloctr')");
    expect_err(pg_vqvae_store_load_infer(&d, &s, tm, "vq_rotvec", FRAMES, &partner, &e), -1, &e,
               "clip trn_2023_v0_000_interloctr: no feature 'vq_rotvec'");
    pg_store_close(&s);
}

static pg_vqvae_config tiny(void)
{
    pg_vqvae_config c;
    pg_vqvae_config_default(&c);
    c.in_channels = 3, c.frames = 4, c.hidden = 5, c.codes = 7, c.dim = 2;
    return c;
}

static void test_ckpt(void)
{
    pg_err e = {0};
    pg_vqvae_config c = tiny();
    pg_vqvae m, m2;
    nn_rng r;
    nn_rng_seed(&r, 5);
    CHECK(pg_vqvae_init(&m, &c, 2, &e) == 0);
    CHECK(pg_vqvae_init(&m2, &c, 2, &e) == 0);
    pg_vqvae_init_params(&m, &r);
    float usage[7] = {1, 0, 2, 0, 0, 3, 0}, usage2[7] = {0};
    m.ema_size[3] = 1.5f;
    pg_vqvae_tensors tt, t2;
    memset(&tt, 0, sizeof tt);
    memset(&t2, 0, sizeof t2);
    pg_vqvae_ckpt_tensors_add(&tt, &m, "param/", m.params_mem);
    pg_vqvae_ckpt_tensors_add_state(&tt, &m, usage);
    pg_vqvae_ckpt_tensors_add(&t2, &m2, "param/", m2.params_mem);
    pg_vqvae_ckpt_tensors_add_state(&t2, &m2, usage2);
    CHECK(tt.n == PG_VQVAE_NPARAMS + 3);
    struct { int i; const char *name; int ndim; size_t s0, s1, s2; } shapes[] = {
        {0, "param/encoder.conv1.weight", 3, 5, 3, 3}, {2, "param/encoder.conv2.weight", 3, 5, 5, 3},
        {8, "param/encoder.fc.weight", 2, 2, 20, 0},   {10, "param/decoder.fc.weight", 2, 20, 2, 0},
        {11, "param/decoder.fc.bias", 1, 20, 0, 0},    {12, "param/decoder.conv4.weight", 3, 5, 5, 3},
        {18, "param/decoder.conv1.weight", 3, 5, 3, 3}, {19, "param/decoder.conv1.bias", 1, 3, 0, 0},
        {20, "param/vq.embedding.weight", 2, 7, 2, 0}, {21, "ema/cluster_size", 1, 7, 0, 0},
        {22, "ema/w", 2, 7, 2, 0},                      {23, "usage/train", 1, 7, 0, 0}};
    for (size_t k = 0; k < sizeof shapes / sizeof *shapes; k++) {
        const pg_tensor *t = &tt.t[shapes[k].i];
        CHECK_MSG(!strcmp(t->name, shapes[k].name) && t->ndim == shapes[k].ndim &&
                      t->shape[0] == shapes[k].s0 && (t->ndim < 2 || t->shape[1] == shapes[k].s1) &&
                      (t->ndim < 3 || t->shape[2] == shapes[k].s2),
                  "tensor %d: %s, %d dims", shapes[k].i, t->name, t->ndim);
    }
    pg_store s;
    char path[512];
    snprintf(path, sizeof path, "%s/ck.db", check_tmpdir());
    CHECK(pg_store_open(&s, path, 0, &e) == 0);
    int64_t id;
    CHECK(pg_model_create(&s, "vq", "vqvae", "{}", 0, &id, &e) == 0);
    pg_vqvae_train_state st = {{{0}}, 0, NAN, 0, 0, 0}, st2;
    nn_rng_seed(&st.rng, 42);
    st.adam_t = 123, st.best_val = 0.25, st.best_epoch = 4, st.bad_epochs = 2, st.stopped = 1;
    unsigned char blob[PG_VQVAE_STATE_BYTES], blob2[PG_VQVAE_STATE_BYTES];
    pg_vqvae_ckpt_state_encode(&st, blob);
    CHECK(pg_ckpt_save(&s, id, 3, "done", tt.t, tt.n, blob, sizeof blob, NULL, &e) == 0);
    CHECK(pg_ckpt_load(&s, id, t2.t, t2.n, blob2, sizeof blob2, &e) == 0);
    CHECK(memcmp(m.params_mem, m2.params_mem, sizeof(float) * m.n_params) == 0);
    CHECK(memcmp(usage, usage2, sizeof usage) == 0 && m2.ema_size[3] == 1.5f);
    CHECK(memcmp(m.ema_w, m2.ema_w, sizeof(float) * 14) == 0);
    CHECK(pg_vqvae_ckpt_state_decode(&st2, blob2, &e) == 0);
    CHECK(memcmp(&st2.rng, &st.rng, sizeof st.rng) == 0 && st2.adam_t == 123 &&
          st2.best_val == 0.25 && st2.best_epoch == 4 && st2.bad_epochs == 2 && st2.stopped == 1);
    pg_store_close(&s);

    /* the state blob's errors */
    unsigned char bad[PG_VQVAE_STATE_BYTES];
    memcpy(bad, blob, sizeof bad);
    bad[0] = 'X';
    expect_err(pg_vqvae_ckpt_state_decode(&st2, bad, &e), -1, &e, "not a VQ-VAE trainer's");
    memcpy(bad, blob, sizeof bad);
    bad[7] = 9;
    expect_err(pg_vqvae_ckpt_state_decode(&st2, bad, &e), -1, &e,
               "trainer state version 9 (this build reads 1)");
    memcpy(bad, blob, sizeof bad);
    memset(bad + 8, 0, 32);
    expect_err(pg_vqvae_ckpt_state_decode(&st2, bad, &e), -1, &e, "the trainer state is damaged");

    /* configuration JSON round trip and errors */
    pg_vqvae_config a = tiny(), b;
    a.kernel = 5, a.beta = 0.3, a.decay = 0.9, a.epsilon = 1e-7, a.reset_stats = 0;
    a.reset_count = 0.5, a.codebook_adam = 0;
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_vqvae_ckpt_config_json(&a, &j);
    pg_json_end_object(&j);
    CHECK(pg_json_finish(&j, &e) == 0);
    CHECK_MSG(pg_vqvae_ckpt_config_parse(&b, j.buf, &e) == 0, "%s", e.msg);
    CHECK(a.in_channels == b.in_channels && a.frames == b.frames && a.hidden == b.hidden &&
          a.kernel == b.kernel && a.codes == b.codes && a.dim == b.dim && a.beta == b.beta &&
          a.decay == b.decay && a.epsilon == b.epsilon && a.reset_stats == b.reset_stats &&
          a.reset_count == b.reset_count && a.codebook_adam == b.codebook_adam);
    struct { const char *from, *to, *msg; } edits[] = {
        {"\"codes\":7", "\"codex\":7", "model configuration: no 'codes'"},
        {"\"hidden\":5", "\"hidden\":\"x\"", "'hidden' is 'x' (expected a positive integer)"},
        {"\"beta\":0.29999999999999999", "\"beta\":\"y\"", "'beta' is 'y' (expected a number)"},
        {"\"reset\":\"reference\"", "\"reset\":\"never\"", "'reset' is 'never' (expected stats or reference)"},
        {"\"codebook_adam\":false", "\"codebook_adam\":2", "'codebook_adam' is '2' (expected true or false)"},
    };
    for (size_t k = 0; k < sizeof edits / sizeof *edits; k++) {
        char buf[1024], *p = strstr(j.buf, edits[k].from);
        CHECK_MSG(p != NULL, "no '%s' in %s", edits[k].from, j.buf);
        if (!p) continue;
        snprintf(buf, sizeof buf, "%.*s%s%s", (int)(p - j.buf), j.buf, edits[k].to,
                 p + strlen(edits[k].from));
        expect_err(pg_vqvae_ckpt_config_parse(&b, buf, &e), -1, &e, edits[k].msg);
    }
    pg_json_free(&j);

    /* the extraction hash follows the weights and the disabled codes */
    uint64_t h0 = pg_vqvae_ckpt_extract_hash(&m);
    m.disabled[2] = 1;
    uint64_t h1 = pg_vqvae_ckpt_extract_hash(&m);
    m.disabled[2] = 0;
    m.params.codebook[0] += 1;
    uint64_t h2 = pg_vqvae_ckpt_extract_hash(&m);
    CHECK(h0 != h1 && h0 != h2 && h1 != h2);
    pg_vqvae_free(&m);
    pg_vqvae_free(&m2);
}

int main(void)
{
    test_data();
    test_ckpt();
    return check_report("test_vqvae_store");
}
