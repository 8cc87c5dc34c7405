/* pg_beat_store: see pg_beat_store.h. */
#include "store/pg_beat_store.h"

#include "store/pg_store_sql.h"

int pg_beat_store_put(pg_store *s, int64_t id, const pg_beat_result *beats, int hop,
                      double assumed_rate, int sample_rate, const pg_silence *silence, pg_err *e)
{
    static const char *const del[] = {"DELETE FROM beat WHERE clip_id = ?1",
                                      "DELETE FROM tempo WHERE clip_id = ?1",
                                      "DELETE FROM silence WHERE clip_id = ?1"};
    sqlite3_stmt *st;
    for (size_t k = 0; k < sizeof del / sizeof del[0]; k++) {
        if (pg_store_prepare(s, &st, del[k], e) != 0)
            return -1;
        sqlite3_bind_int64(st, 1, id);
        int rc = sqlite3_step(st);
        sqlite3_finalize(st);
        if (rc != SQLITE_DONE)
            return pg_store_fail(s, e, "deleting the clip's old audio rows");
    }
    if (pg_store_prepare(s, &st,
                         "INSERT INTO tempo (clip_id, bpm, beats, hop, assumed_rate) "
                         "VALUES (?1, ?2, ?3, ?4, ?5)",
                         e) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_double(st, 2, beats->tempo);
    sqlite3_bind_int64(st, 3, (sqlite3_int64)beats->n_beats);
    sqlite3_bind_int(st, 4, hop);
    sqlite3_bind_double(st, 5, assumed_rate);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, e, "inserting the tempo");

    if (pg_store_prepare(s, &st,
                         "INSERT INTO beat (clip_id, idx, frame, time_s) VALUES (?1, ?2, ?3, ?4)",
                         e) != 0)
        return -1;
    for (size_t i = 0; i < beats->n_beats; i++) {
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, id);
        sqlite3_bind_int64(st, 2, (sqlite3_int64)i);
        sqlite3_bind_int64(st, 3, beats->frames[i]);
        sqlite3_bind_double(st, 4, (double)beats->frames[i] * hop / sample_rate);
        if (sqlite3_step(st) != SQLITE_DONE) {
            sqlite3_finalize(st);
            return pg_store_fail(s, e, "inserting a beat");
        }
    }
    sqlite3_finalize(st);

    if (pg_store_prepare(s, &st,
                         "INSERT INTO silence (clip_id, idx, first_sample, last_sample) "
                         "VALUES (?1, ?2, ?3, ?4)",
                         e) != 0)
        return -1;
    for (size_t i = 0; i < silence->n; i++) {
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, id);
        sqlite3_bind_int64(st, 2, (sqlite3_int64)i);
        sqlite3_bind_int64(st, 3, silence->first[i]);
        sqlite3_bind_int64(st, 4, silence->last[i]);
        if (sqlite3_step(st) != SQLITE_DONE) {
            sqlite3_finalize(st);
            return pg_store_fail(s, e, "inserting a silence");
        }
    }
    sqlite3_finalize(st);
    return 0;
}
