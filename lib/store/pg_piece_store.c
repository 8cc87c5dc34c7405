/* pg_piece_store: see pg_piece_store.h. */
#include "store/pg_piece_store.h"

#include "store/pg_store_sql.h"
#include "util/pg_json.h"

#include <stdlib.h>

/* A piece's beats are stored as a JSON array of piece-local frames. */
static char *beats_json(const int64_t *b, size_t n, pg_err *e)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_array(&j);
    for (size_t i = 0; i < n; i++)
        pg_json_int(&j, (long long)b[i]);
    pg_json_end_array(&j);
    if (pg_json_finish(&j, e)) {
        pg_json_free(&j);
        return NULL;
    }
    return j.buf;
}

int pg_piece_store_put_pieces(pg_store *s, int64_t clip, const char *kind, const pg_segments *g,
                              int64_t self_audio, int64_t other_audio, pg_err *e)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "INSERT INTO piece(clip_id, kind, idx, audio_clip_id, "
                                 "start_sample, end_sample, start_frame, end_frame, tempo, "
                                 "raw_beats, beats, status, reason) "
                                 "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", e))
        return -1;
    int rc = 0;
    for (size_t i = 0; i < g->n_pieces && rc == 0; i++) {
        const pg_piece *p = &g->pieces[i];
        char *raw = beats_json(p->raw, p->n_raw, e);
        char *cor = raw ? beats_json(p->beats, p->n_beats, e) : NULL;
        if (!raw || !cor) {
            free(raw);
            rc = -1;
            break;
        }
        sqlite3_bind_int64(st, 1, clip);
        sqlite3_bind_text(st, 2, kind, -1, SQLITE_STATIC);
        sqlite3_bind_int64(st, 3, (sqlite3_int64)i);
        sqlite3_bind_int64(st, 4, p->speaker == PG_SPEAKER_SELF ? self_audio : other_audio);
        sqlite3_bind_int64(st, 5, p->start_sample);
        sqlite3_bind_int64(st, 6, p->end_sample);
        sqlite3_bind_int64(st, 7, p->start_frame);
        sqlite3_bind_int64(st, 8, p->end_frame);
        sqlite3_bind_double(st, 9, p->tempo);
        sqlite3_bind_text(st, 10, raw, -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(st, 11, cor, -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(st, 12, p->skipped ? "skipped" : "ok", -1, SQLITE_STATIC);
        if (p->skipped)
            sqlite3_bind_text(st, 13, p->reason, -1, SQLITE_STATIC);
        else
            sqlite3_bind_null(st, 13);
        if (sqlite3_step(st) != SQLITE_DONE)
            rc = pg_store_fail(s, e, "cannot store a piece");
        sqlite3_reset(st);
        free(raw);
        free(cor);
    }
    sqlite3_finalize(st);
    return rc;
}

int pg_piece_store_put_blocks(pg_store *s, int64_t motion_clip, const char *kind, int64_t source,
                              const pg_segments *g, pg_err *e)
{
    sqlite3_stmt *st;
    if (pg_store_prepare(s, &st, "INSERT INTO block(clip_id, kind, source_clip_id, idx, piece, "
                                 "beat_start, beat_end, start_frame, end_frame) "
                                 "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)", e))
        return -1;
    int rc = 0;
    for (size_t i = 0; i < g->n_blocks && rc == 0; i++) {
        const pg_block *b = &g->blocks[i];
        sqlite3_bind_int64(st, 1, motion_clip);
        sqlite3_bind_text(st, 2, kind, -1, SQLITE_STATIC);
        sqlite3_bind_int64(st, 3, source);
        sqlite3_bind_int64(st, 4, (sqlite3_int64)i);
        sqlite3_bind_int64(st, 5, (sqlite3_int64)b->piece);
        sqlite3_bind_int64(st, 6, b->beat_start);
        sqlite3_bind_int64(st, 7, b->beat_end);
        sqlite3_bind_int64(st, 8, b->start_frame);
        sqlite3_bind_int64(st, 9, b->end_frame);
        if (sqlite3_step(st) != SQLITE_DONE)
            rc = pg_store_fail(s, e, "cannot store a block");
        sqlite3_reset(st);
    }
    sqlite3_finalize(st);
    return rc;
}

int pg_piece_store_delete(pg_store *s, int64_t clip, pg_err *e)
{
    static const char *const sql[] = {"DELETE FROM piece WHERE clip_id = ?",
                                      "DELETE FROM block WHERE source_clip_id = ?"};
    for (size_t i = 0; i < 2; i++) {
        sqlite3_stmt *st;
        if (pg_store_prepare(s, &st, sql[i], e))
            return -1;
        sqlite3_bind_int64(st, 1, clip);
        int rc = sqlite3_step(st);
        sqlite3_finalize(st);
        if (rc != SQLITE_DONE)
            return pg_store_fail(s, e, "cannot delete old pieces and blocks");
    }
    return 0;
}
