/* Models and checkpoints in the store: create, save, load, shapes, log,
 * atomicity of a failed save. */
#include "check.h"
#include "store/pg_ckpt.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(void)
{
    pg_err e = {0};
    pg_store s;
    char path[512];
    snprintf(path, sizeof path, "%s/m.db", check_tmpdir());
    CHECK(pg_store_open(&s, path, 0, &e) == 0);
    int64_t id, child;
    CHECK(pg_model_create(&s, "pae-a", "pae", "{\"batch\":512}", 0, &id, &e) == 0);
    CHECK(pg_model_create(&s, "pae-a", "pae", "{}", 0, &child, &e) == -1);
    CHECK(strstr(e.msg, "exists already") != NULL);
    CHECK(pg_model_create(&s, "pae-b", "pae", "{}", id, &child, &e) == 0);

    float w[6] = {1, 2, 3, 4, 5, 6}, b[2] = {7, 8}, m[6] = {0};
    pg_tensor t[3] = {{"param/w", w, 2, {2, 3}}, {"param/b", b, 1, {2}}, {"adam_m/w", m, 2, {2, 3}}};
    unsigned char rng[16];
    memset(rng, 0xab, sizeof rng);
    pg_train_log log = {1, 0.5, 0.75, 1e-4, "{\"samples_per_s\":1000}", NULL};
    CHECK(pg_ckpt_save(&s, id, 1, "training", t, 3, rng, sizeof rng, &log, &e) == 0);

    float w2[6] = {0}, b2[2] = {0}, m2[6] = {0};
    unsigned char rng2[16] = {0};
    pg_tensor u[3] = {{"param/w", w2, 2, {2, 3}}, {"param/b", b2, 1, {2}}, {"adam_m/w", m2, 2, {2, 3}}};
    CHECK(pg_ckpt_load(&s, id, u, 3, rng2, sizeof rng2, &e) == 0);
    CHECK(memcmp(w, w2, sizeof w) == 0 && memcmp(b, b2, sizeof b) == 0);
    CHECK(memcmp(rng, rng2, sizeof rng) == 0);

    pg_model_info info;
    CHECK(pg_model_find(&s, "pae-a", &info, &e) == 0);
    CHECK(info.epoch == 1 && strcmp(info.kind, "pae") == 0 && strcmp(info.config_json, "{\"batch\":512}") == 0);
    pg_model_info_free(&info);
    CHECK(pg_model_find(&s, "pae-b", &info, &e) == 0 && info.parent_id == id);
    pg_model_info_free(&info);
    CHECK(pg_model_find(&s, "nope", &info, &e) == 1 && strstr(e.msg, "no model named 'nope'"));

    /* Shape mismatch and missing tensors are named. */
    pg_tensor bad = {"param/w", w2, 2, {3, 2}};
    CHECK(pg_ckpt_load(&s, id, &bad, 1, NULL, 0, &e) == -1);
    CHECK(strstr(e.msg, "tensor 'param/w'") && strstr(e.msg, "[2,3]") && strstr(e.msg, "[3,2]"));
    pg_tensor missing = {"param/zz", w2, 1, {1}};
    CHECK(pg_ckpt_load(&s, id, &missing, 1, NULL, 0, &e) == -1 && strstr(e.msg, "no tensor 'param/zz'"));

    /* --init-from: parameters only. */
    memset(w2, 0, sizeof w2);
    memset(m2, 0x7f, sizeof m2);
    float keep = m2[0];
    CHECK(pg_ckpt_load_prefix(&s, id, u, 3, "param/", &e) == 0);
    CHECK(w2[5] == 6.0f && m2[0] == keep);

    /* A non-finite tensor aborts the save and leaves epoch 1 intact. */
    w[3] = NAN;
    log.epoch = 2;
    CHECK(pg_ckpt_save(&s, id, 2, "training", t, 3, rng, sizeof rng, &log, &e) == -1);
    CHECK(strstr(e.msg, "non-finite value") != NULL);
    CHECK(pg_model_find(&s, "pae-a", &info, &e) == 0 && info.epoch == 1);
    pg_model_info_free(&info);
    CHECK(pg_ckpt_load(&s, id, u, 1, NULL, 0, &e) == 0 && w2[3] == 4.0f);
    w[3] = 4;
    CHECK(pg_ckpt_save(&s, id, 2, "done", t, 3, rng, sizeof rng, &log, &e) == 0);

    pg_train_log *rows;
    size_t n;
    CHECK(pg_ckpt_log(&s, id, &rows, &n, &e) == 0);
    CHECK(n == 2 && rows[0].epoch == 1 && rows[1].epoch == 2 && rows[0].val_loss == 0.75);
    free(rows);
    pg_store_close(&s);
    return check_report("test_ckpt");
}
