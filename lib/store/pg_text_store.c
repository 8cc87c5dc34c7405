/* pg_text_store: see pg_text_store.h. */
#include "store/pg_text_store.h"

#include "store/pg_store_sql.h"

#include <stdlib.h>

int pg_text_store_put_words(pg_store *s, int64_t id, const pg_tsv *t, const pg_glove *g,
                            pg_err *e)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "DELETE FROM word WHERE clip_id = ?", e))
        return -1;
    sqlite3_bind_int64(st, 1, id);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, e, "cannot delete old words");
    if (pg_store_prepare(s, &st,
                         "INSERT INTO word(clip_id, row, start_s, end_s, word, missing, token, "
                         "vocab_idx, known, start_frame, end_frame) "
                         "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", e))
        return -1;
    for (size_t i = 0; i < t->n; i++) {
        sqlite3_bind_int64(st, 1, id);
        sqlite3_bind_int64(st, 2, (sqlite3_int64)i);
        sqlite3_bind_double(st, 3, t->rows[i].start);
        sqlite3_bind_double(st, 4, t->rows[i].end);
        sqlite3_bind_text(st, 5, t->rows[i].word, -1, SQLITE_STATIC);
        sqlite3_bind_int(st, 6, t->rows[i].missing);
        sqlite3_bind_text(st, 7, g->rows[i].token, -1, SQLITE_STATIC);
        sqlite3_bind_int64(st, 8, g->rows[i].vocab_idx);
        sqlite3_bind_int(st, 9, g->rows[i].known);
        sqlite3_bind_int64(st, 10, g->rows[i].start_frame);
        sqlite3_bind_int64(st, 11, g->rows[i].end_frame);
        rc = sqlite3_step(st);
        sqlite3_reset(st);
        if (rc != SQLITE_DONE) {
            sqlite3_finalize(st);
            return pg_store_fail(s, e, "cannot store a word");
        }
    }
    sqlite3_finalize(st);
    return 0;
}

int pg_text_store_put_phrases(pg_store *s, int64_t id, const pg_phrase *ph, size_t n, pg_err *e)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "DELETE FROM phrase WHERE clip_id = ?", e))
        return -1;
    sqlite3_bind_int64(st, 1, id);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, e, "cannot delete old phrases");
    if (pg_store_prepare(s, &st, "INSERT INTO phrase(clip_id, idx, start_s, end_s, first_row, "
                                 "last_row) VALUES (?, ?, ?, ?, ?, ?)", e))
        return -1;
    for (size_t i = 0; i < n; i++) {
        sqlite3_bind_int64(st, 1, id);
        sqlite3_bind_int64(st, 2, (sqlite3_int64)i);
        sqlite3_bind_double(st, 3, ph[i].start_s);
        sqlite3_bind_double(st, 4, ph[i].end_s);
        sqlite3_bind_int64(st, 5, (sqlite3_int64)ph[i].first_row);
        sqlite3_bind_int64(st, 6, (sqlite3_int64)ph[i].last_row);
        rc = sqlite3_step(st);
        sqlite3_reset(st);
        if (rc != SQLITE_DONE) {
            sqlite3_finalize(st);
            return pg_store_fail(s, e, "cannot store a phrase");
        }
    }
    sqlite3_finalize(st);
    return 0;
}

int pg_text_store_get_phrases(pg_store *s, int64_t clip, pg_phrase **out, size_t *nout, pg_err *e)
{
    *out = NULL;
    *nout = 0;
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "SELECT start_s, end_s, first_row, last_row FROM phrase "
                                 "WHERE clip_id = ? ORDER BY idx", e))
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    pg_phrase *ph = NULL;
    size_t n = 0, cap = 0;
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (n == cap) {
            cap = cap ? cap * 2 : 64;
            pg_phrase *np = realloc(ph, cap * sizeof *np);
            if (!np) {
                sqlite3_finalize(st);
                free(ph);
                return pg_err_fail(e, "out of memory reading phrases");
            }
            ph = np;
        }
        pg_phrase *p = &ph[n++];
        p->start_s = sqlite3_column_double(st, 0);
        p->end_s = sqlite3_column_double(st, 1);
        p->first_row = (size_t)sqlite3_column_int64(st, 2);
        p->last_row = (size_t)sqlite3_column_int64(st, 3);
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) {
        free(ph);
        return pg_store_fail(s, e, "cannot read phrases");
    }
    *out = ph;
    *nout = n;
    return 0;
}
