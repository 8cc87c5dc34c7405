/* Tests of the feature store: migration, clips, matrices, stage keys,
 * skip-if-unchanged, recompute-on-change, rollback. */
#include "store/pg_store_sql.h"
#include "check.h"
#include "dataset/pg_clipname.h"
#include "util/pg_json.h"
#include "store/pg_stage.h"
#include "store/pg_store.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *db_path(const char *name)
{
    static char p[512];
    snprintf(p, sizeof p, "%s/%s", check_tmpdir(), name);
    return p;
}

static int count(pg_store *s, const char *sql)
{
    sqlite3_stmt *st;
    pg_err e;
    if (pg_store_prepare(s, &st, sql, &e) != 0)
        return -1;
    int n = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int(st, 0) : -1;
    sqlite3_finalize(st);
    return n;
}

static void make_mat(pg_mat *m, pg_mat_labels *l, size_t rows, size_t cols, float base)
{
    pg_err e;
    pg_mat_init(m, rows, cols, &e);
    for (size_t i = 0; i < rows * cols; i++)
        m->data[i] = base + (float)i;
    pg_mat_labels_init(l, cols, &e);
    for (size_t c = 0; c < cols; c++)
        pg_mat_labels_setf(l, c, &e, "c%zu", c);
}

static void test_migrate_empty(void)
{
    pg_err e = {0};
    pg_store s;
    const char *p = db_path("empty.db");
    CHECK(pg_store_open(&s, p, 0, &e) == 0);
    CHECK(count(&s, "PRAGMA user_version") == pg_store_schema_version());
    CHECK(count(&s, "SELECT count(*) FROM sqlite_master WHERE name = 'feature'") == 1);
    CHECK(count(&s, "PRAGMA foreign_keys") == 1);
    sqlite3_stmt *st;
    pg_store_prepare(&s, &st, "PRAGMA journal_mode", &e);
    CHECK(sqlite3_step(st) == SQLITE_ROW && strcmp((const char *)sqlite3_column_text(st, 0), "wal") == 0);
    sqlite3_finalize(st);
    pg_store_close(&s);
    /* Reopening does not migrate again and keeps data. */
    CHECK(pg_store_open(&s, p, 0, &e) == 0);
    CHECK(count(&s, "PRAGMA user_version") == pg_store_schema_version());
    pg_store_close(&s);
    /* Read-only opening works on a migrated store. */
    CHECK(pg_store_open(&s, p, PG_STORE_READONLY, &e) == 0);
    pg_store_close(&s);
}

static void test_refuse_newer_and_foreign(void)
{
    pg_err e = {0};
    pg_store s;
    const char *p = db_path("newer.db");
    CHECK(pg_store_open(&s, p, 0, &e) == 0);
    pg_store_exec(&s, "PRAGMA user_version = 999", &e);
    pg_store_close(&s);
    CHECK(pg_store_open(&s, p, 0, &e) == -1);
    CHECK(strstr(e.msg, "schema version 999, newer") != NULL);

    p = db_path("foreign.db");
    FILE *f = fopen(p, "wb");
    fputs("this is not a database, just some text that is long enough to look like a header "
          "and more text to fill a page.......................................................",
          f);
    fclose(f);
    CHECK(pg_store_open(&s, p, 0, &e) == -1);
    CHECK(strstr(e.msg, "not a phasegest store") != NULL);

    CHECK(pg_store_open(&s, "/nonexistent-dir/x.db", 0, &e) == -1);
    CHECK(strstr(e.msg, "cannot open store") != NULL);
    CHECK(pg_store_open(&s, db_path("missing.db"), PG_STORE_READONLY, &e) == -1);
}

static void test_clips_and_matrices(void)
{
    pg_err e = {0};
    pg_store s;
    CHECK(pg_store_open(&s, db_path("m.db"), 0, &e) == 0);
    int64_t a, b, again;
    CHECK(pg_store_clip_ensure(&s, "trn_2023_v0_001_main-agent", "trn_2023_v0_001", "trn",
                               "main-agent", &a, &e) == 0);
    CHECK(pg_store_clip_ensure(&s, "trn_2023_v0_001_interloctr", "trn_2023_v0_001", "trn",
                               "interloctr", &b, &e) == 0);
    CHECK(pg_store_clip_ensure(&s, "trn_2023_v0_001_main-agent", NULL, NULL, NULL, &again, &e) == 0);
    CHECK(again == a && a != b);
    int64_t partner = 0;
    CHECK(pg_store_clip_partner(&s, a, &partner, &e) == 0 && partner == b);
    pg_clip_info info;
    CHECK(pg_store_clip_set_motion(&s, a, 30.0, 600, &e) == 0);
    CHECK(pg_store_clip_get(&s, a, &info, &e) == 0);
    CHECK(strcmp(info.role, "main-agent") == 0 && info.frames == 600 && info.fps == 30.0);
    CHECK(info.samples == -1);
    int64_t none;
    CHECK(pg_store_clip_find(&s, "nope", &none, &e) == 1);

    CHECK(pg_store_source_put(&s, a, "bvh", "/data/x.bvh", "0123456789abcdef", 10, &e) == 0);
    char path[64], hash[17];
    CHECK(pg_store_source_get(&s, a, "bvh", path, sizeof path, hash, &e) == 0);
    CHECK(strcmp(path, "/data/x.bvh") == 0 && strcmp(hash, "0123456789abcdef") == 0);
    CHECK(pg_store_source_get(&s, a, "wav", path, sizeof path, hash, &e) == 1);

    pg_mat m, r;
    pg_mat_labels l, rl;
    make_mat(&m, &l, 5, 3, 1.5f);
    pg_mat_labels_setf(&l, 1, &e, "quote\"and\\slash");
    pg_feature_meta meta = {"motion", "{\"a\":1}", "motion/1", "feedfacefeedface"};
    CHECK(pg_store_put_matrix(&s, a, "positions", &m, &l, &meta, &e) == 0);
    CHECK(pg_store_get_matrix(&s, a, "positions", &r, &rl, &e) == 0);
    CHECK(r.rows == 5 && r.cols == 3 && memcmp(r.data, m.data, 15 * sizeof(float)) == 0);
    CHECK(rl.n == 3 && strcmp(rl.names[1], "quote\"and\\slash") == 0 && strcmp(rl.names[2], "c2") == 0);
    pg_mat_free(&r);
    pg_mat_labels_free(&rl);
    CHECK(pg_store_get_matrix(&s, a, "velocities", &r, NULL, &e) == 1);
    CHECK(strstr(e.msg, "no feature 'velocities'") != NULL);

    /* Label count must match; NaN is refused; an empty matrix round-trips. */
    l.n = 2;
    CHECK(pg_store_put_matrix(&s, a, "bad", &m, &l, &meta, &e) == -1);
    l.n = 3;
    m.data[4] = 0.0f / 0.0f;
    CHECK(pg_store_put_matrix(&s, a, "bad", &m, &l, &meta, &e) == -1);
    CHECK(strstr(e.msg, "non-finite value at row 1 column 1") != NULL);
    pg_mat empty = {0, 3, NULL};
    CHECK(pg_store_put_matrix(&s, a, "empty", &empty, &l, &meta, &e) == 0);
    CHECK(pg_store_get_matrix(&s, a, "empty", &r, NULL, &e) == 0 && r.rows == 0 && r.cols == 3);
    pg_mat_free(&m);
    pg_mat_labels_free(&l);

    /* A damaged BLOB is reported, not trusted. */
    pg_store_exec(&s, "UPDATE feature SET rows = 1000 WHERE name = 'positions'", &e);
    CHECK(pg_store_get_matrix(&s, a, "positions", &r, NULL, &e) == -1);
    CHECK(strstr(e.msg, "damaged") != NULL);
    pg_store_close(&s);
}

/* One "stage" over a clip, as an executable would run it. */
static int run_stage(pg_store *s, int64_t clip, const char *input_hash, const char *params,
                     int fail_midway, int *skipped, pg_err *e)
{
    pg_stage st;
    const char *inputs[1] = {input_hash};
    if (pg_stage_init(&st, s, clip, "toy", "toy/1", params, inputs, 1, 0, e) != 0)
        return -1;
    *skipped = st.up_to_date;
    if (st.up_to_date) {
        pg_stage_free(&st);
        return 0;
    }
    pg_mat m;
    pg_mat_labels l;
    make_mat(&m, &l, 4, 2, (float)strlen(params));
    pg_feature_meta meta = pg_stage_meta(&st);
    int rc = -1;
    if (pg_stage_write_begin(&st, e) != 0)
        goto out;
    if (pg_store_put_matrix(s, clip, "toy_a", &m, &l, &meta, e) != 0)
        goto abort;
    if (fail_midway) {
        pg_err_fail(e, "injected failure");
        goto abort;
    }
    if (pg_store_put_matrix(s, clip, "toy_b", &m, &l, &meta, e) != 0)
        goto abort;
    rc = pg_stage_write_commit(&st, e);
    goto out;
abort:
    pg_stage_abort(&st, 1, e->msg);
out:
    pg_mat_free(&m);
    pg_mat_labels_free(&l);
    pg_stage_free(&st);
    return rc;
}

static void test_stage_bookkeeping(void)
{
    pg_err e = {0};
    pg_store s;
    CHECK(pg_store_open(&s, db_path("stage.db"), 0, &e) == 0);
    int64_t c;
    pg_store_clip_ensure(&s, "clip", NULL, NULL, NULL, &c, &e);
    int skipped = -1;
    CHECK(run_stage(&s, c, "h1", "{\"p\":1}", 0, &skipped, &e) == 0 && skipped == 0);
    CHECK(count(&s, "SELECT count(*) FROM feature WHERE stage = 'toy'") == 2);
    /* Unchanged: skipped. */
    CHECK(run_stage(&s, c, "h1", "{\"p\":1}", 0, &skipped, &e) == 0 && skipped == 1);
    /* Changed input or parameters: recomputed. */
    CHECK(run_stage(&s, c, "h2", "{\"p\":1}", 0, &skipped, &e) == 0 && skipped == 0);
    CHECK(run_stage(&s, c, "h2", "{\"p\":22}", 0, &skipped, &e) == 0 && skipped == 0);
    CHECK(run_stage(&s, c, "h2", "{\"p\":22}", 0, &skipped, &e) == 0 && skipped == 1);

    /* A failure midway leaves the features as they were and records it. */
    sqlite3_stmt *q;
    pg_store_prepare(&s, &q, "SELECT group_concat(data_hash) FROM feature WHERE stage='toy'", &e);
    sqlite3_step(q);
    char before[64];
    snprintf(before, sizeof before, "%s", (const char *)sqlite3_column_text(q, 0));
    sqlite3_finalize(q);
    CHECK(run_stage(&s, c, "h3", "{\"p\":333}", 1, &skipped, &e) == -1);
    pg_store_prepare(&s, &q, "SELECT group_concat(data_hash) FROM feature WHERE stage='toy'", &e);
    sqlite3_step(q);
    CHECK(strcmp(before, (const char *)sqlite3_column_text(q, 0)) == 0);
    sqlite3_finalize(q);
    CHECK(count(&s, "SELECT count(*) FROM stage_run WHERE status = 'failed'") == 1);
    /* ...and the next run with the same key is not skipped. */
    CHECK(run_stage(&s, c, "h3", "{\"p\":333}", 0, &skipped, &e) == 0 && skipped == 0);
    CHECK(count(&s, "SELECT count(*) FROM stage_run WHERE status = 'ok'") == 1);
    pg_store_close(&s);

    /* Keys separate their parts. */
    char k1[17], k2[17];
    const char *p1[] = {"ab", "c"}, *p2[] = {"a", "bc"};
    pg_stage_key(k1, p1, 2);
    pg_stage_key(k2, p2, 2);
    CHECK(strcmp(k1, k2) != 0);
}

static void test_clipname(void)
{
    pg_clipname c;
    CHECK(pg_clipname_from_path(&c, "/d/trn/main-agent/bvh/trn_2023_v0_002_main-agent.bvh") == 1);
    CHECK(strcmp(c.name, "trn_2023_v0_002_main-agent") == 0);
    CHECK(strcmp(c.session, "trn_2023_v0_002") == 0 && strcmp(c.split, "trn") == 0);
    CHECK(strcmp(c.role, "main-agent") == 0);
    CHECK(pg_clipname_from_path(&c, "tst_2023_v0_010_interloctr.wav") == 1 && strcmp(c.role, "interloctr") == 0);
    CHECK(pg_clipname_from_path(&c, "x/some.clip.bvh") == 0 && strcmp(c.name, "some.clip") == 0);
    CHECK(c.session[0] == '\0');
}

static void test_json(void)
{
    pg_err e;
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_json_kv_str(&j, "order", "ZXY");
    pg_json_kv_num(&j, "fc", 3.25);
    pg_json_kv_int(&j, "n", 26);
    pg_json_key(&j, "joints");
    pg_json_begin_array(&j);
    pg_json_str(&j, "a");
    pg_json_str(&j, "b");
    pg_json_end_array(&j);
    pg_json_end_object(&j);
    CHECK(pg_json_finish(&j, &e) == 0);
    CHECK(strcmp(j.buf, "{\"order\":\"ZXY\",\"fc\":3.25,\"n\":26,\"joints\":[\"a\",\"b\"]}") == 0);
    char v[32];
    CHECK(pg_json_get(j.buf, "fc", v, sizeof v) == 0 && strcmp(v, "3.25") == 0);
    CHECK(pg_json_get(j.buf, "order", v, sizeof v) == 0 && strcmp(v, "ZXY") == 0);
    CHECK(pg_json_get(j.buf, "zz", v, sizeof v) == 1);
    pg_json_free(&j);
    pg_mat_labels l;
    CHECK(pg_json_to_labels("[1,2]", &l, &e) == -1);
    CHECK(pg_json_to_labels("{}", &l, &e) == -1);
    CHECK(pg_json_to_labels("[]", &l, &e) == 0 && l.n == 0);
    pg_mat_labels_free(&l);
}

int main(void)
{
    test_migrate_empty();
    test_refuse_newer_and_foreign();
    test_clips_and_matrices();
    test_stage_bookkeeping();
    test_clipname();
    test_json();
    return check_report("test_store");
}
