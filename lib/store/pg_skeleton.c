/* pg_skeleton: see pg_skeleton.h. */
#include "store/pg_store_sql.h"
#include "store/pg_skeleton.h"

#include <string.h>

void pg_skeleton_channels_text(const pg_joint *j, char out[80])
{
    static const char *const names[6] = {"Xposition", "Yposition", "Zposition",
                                         "Xrotation", "Yrotation", "Zrotation"};
    size_t len = 0;
    out[0] = '\0';
    for (int c = 0; c < j->nchannels && c < PG_BVH_MAX_CHANNELS; c++) {
        const char *n = j->channels[c] < 6 ? names[j->channels[c]] : "?";
        size_t l = strlen(n);
        if (len + l + 2 > 80)
            break;
        if (len)
            out[len++] = ' ';
        memcpy(out + len, n, l + 1);
        len += l;
    }
}

int pg_skeleton_put(pg_store *s, int64_t clip, const pg_bvh *b, pg_err *err)
{
    sqlite3_stmt *st;
    /* joint rows reference the skeleton row: delete them first */
    if (pg_store_prepare(s, &st, "DELETE FROM joint WHERE clip_id = ?", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot delete joint rows");
    if (pg_store_prepare(s, &st,
                         "INSERT OR REPLACE INTO skeleton(clip_id, frame_time, frames, channels, "
                         "joints) VALUES (?, ?, ?, ?, ?)", err) != 0)
        return -1;
    sqlite3_bind_int64(st, 1, clip);
    sqlite3_bind_double(st, 2, b->frame_time);
    sqlite3_bind_int64(st, 3, (sqlite3_int64)b->nframes);
    sqlite3_bind_int64(st, 4, (sqlite3_int64)b->nchannels);
    sqlite3_bind_int64(st, 5, (sqlite3_int64)b->njoints);
    rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return pg_store_fail(s, err, "cannot write skeleton row");
    if (pg_store_prepare(s, &st,
                         "INSERT INTO joint(clip_id, idx, name, parent, end_site, offset_x, "
                         "offset_y, offset_z, channels, rot_order, chan_offset) "
                         "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", err) != 0)
        return -1;
    for (size_t j = 0; j < b->njoints; j++) {
        const pg_joint *jt = &b->joints[j];
        char ch[80];
        pg_skeleton_channels_text(jt, ch);
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, clip);
        sqlite3_bind_int64(st, 2, (sqlite3_int64)j);
        sqlite3_bind_text(st, 3, jt->name, -1, SQLITE_STATIC);
        if (jt->parent >= 0)
            sqlite3_bind_int64(st, 4, jt->parent);
        else
            sqlite3_bind_null(st, 4);
        sqlite3_bind_int(st, 5, jt->is_end_site ? 1 : 0);
        sqlite3_bind_double(st, 6, jt->offset[0]);
        sqlite3_bind_double(st, 7, jt->offset[1]);
        sqlite3_bind_double(st, 8, jt->offset[2]);
        sqlite3_bind_text(st, 9, ch, -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(st, 10, jt->rot_order, -1, SQLITE_STATIC);
        sqlite3_bind_int64(st, 11, (sqlite3_int64)jt->chan_offset);
        if (sqlite3_step(st) != SQLITE_DONE) {
            pg_store_fail(s, err, "cannot write joint row");
            sqlite3_finalize(st);
            return pg_err_prefix(err, "joint '%s'", jt->name);
        }
    }
    sqlite3_finalize(st);
    return 0;
}
