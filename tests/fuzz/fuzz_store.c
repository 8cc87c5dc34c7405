/* fuzz_store: opening a damaged store. The input is a database file image;
 * it is written to a temporary file, opened read-write (which migrates and
 * switches to WAL) and read-only, and everything the stages read back is
 * read: clips, sources, stage state, every feature with its labels and
 * every stored vocabulary. Nothing may crash, leak or allocate without
 * bound, whatever the bytes; errors are fine. */
#include "store/pg_store_sql.h"
#include "fuzz_target.h"
#include "util/pg_mat.h"
#include "store/pg_store.h"
#include "store/pg_vocab_store.h"

#include <stdio.h>
#include <string.h>
#include <unistd.h>

static int write_image(const char *path, const uint8_t *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return -1;
    int rc = (size && fwrite(data, 1, size, f) != size) ? -1 : 0;
    return fclose(f) != 0 ? -1 : rc;
}

static void remove_store(const char *path)
{
    char side[600];
    unlink(path);
    snprintf(side, sizeof side, "%s-wal", path);
    unlink(side);
    snprintf(side, sizeof side, "%s-shm", path);
    unlink(side);
    snprintf(side, sizeof side, "%s-journal", path);
    unlink(side);
}

static void read_everything(pg_store *s)
{
    pg_err e = {0};
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT id FROM clip LIMIT 64", &e) == 0) {
        while (sqlite3_step(st) == SQLITE_ROW) {
            int64_t id = sqlite3_column_int64(st, 0);
            pg_clip_info info;
            char path[256], hash[17];
            int64_t partner;
            int cur;
            (void)pg_store_clip_get(s, id, &info, &e);
            (void)pg_store_source_get(s, id, "bvh", path, sizeof path, hash, &e);
            (void)pg_store_clip_partner(s, id, &partner, &e);
            (void)pg_store_stage_current(s, id, "motion", "0123456789abcdef", &cur, &e);
        }
        sqlite3_finalize(st);
    }
    if (pg_store_prepare(s, &st, "SELECT clip_id, name FROM feature LIMIT 64", &e) == 0) {
        while (sqlite3_step(st) == SQLITE_ROW) {
            int64_t id = sqlite3_column_int64(st, 0);
            const unsigned char *name = sqlite3_column_text(st, 1);
            char nm[128];
            snprintf(nm, sizeof nm, "%s", name ? (const char *)name : "");
            pg_mat m;
            pg_mat_labels l;
            if (pg_store_get_matrix(s, id, nm, &m, &l, &e) == 0) {
                FUZZ_ASSERT(l.n == m.cols);
                pg_mat_free(&m);
                pg_mat_labels_free(&l);
            }
        }
        sqlite3_finalize(st);
    }
    if (pg_store_prepare(s, &st, "SELECT hash FROM vocabulary LIMIT 8", &e) == 0) {
        while (sqlite3_step(st) == SQLITE_ROW) {
            const unsigned char *h = sqlite3_column_text(st, 0);
            char hash[64];
            snprintf(hash, sizeof hash, "%s", h ? (const char *)h : "");
            pg_vocab_ref ref;
            if (pg_vocab_store_find(s, hash, &ref, &e) != 0)
                continue;
            pg_vocab v;
            if (pg_vocab_store_load(s, &ref, &v, &e) == 0)
                pg_vocab_free(&v);
            char *toks[3] = {"the", "a", "zzz"};
            if (pg_vocab_store_subset(s, &ref, toks, 3, &v, &e) == 0)
                pg_vocab_free(&v);
        }
        sqlite3_finalize(st);
    }
}

FUZZ_TARGET(store)
{
    char path[512];
    const char *dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    snprintf(path, sizeof path, "%s/pg-fuzz-store-%ld.db", dir, (long)getpid());
    for (int ro = 0; ro <= 1; ro++) {
        remove_store(path);
        if (write_image(path, data, size) != 0)
            abort();
        pg_store s;
        pg_err e = {0};
        if (pg_store_open(&s, path, ro ? PG_STORE_READONLY : 0, &e) == 0) {
            read_everything(&s);
            pg_store_close(&s);
        } else {
            FUZZ_ASSERT(e.msg[0] != '\0');
        }
    }
    remove_store(path);
    return 0;
}
