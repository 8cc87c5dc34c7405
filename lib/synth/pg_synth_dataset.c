/* pg_synth_dataset: see pg_synth_dataset.h. */
#include "synth/pg_synth_dataset.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "motion/pg_bvh.h"
#include "synth/pg_synth_audio.h"
#include "synth/pg_synth_motion.h"
#include "synth/pg_synth_rng.h"
#include "synth/pg_synth_text.h"

const char *const pg_synth_dataset_split_names[PG_SYNTH_NSPLITS] = {"trn", "val", "tst"};
const char *const pg_synth_dataset_role_names[2] = {"main-agent", "interloctr"};
static const char *const kinds[3] = {"bvh", "wav", "tsv"};

#define PATH_CAP 4096

/* The actor pool of a seed: distinct two-digit ids. */
static void speaker_pool(uint64_t seed, int ids[PG_SYNTH_POOL])
{
    pg_synth_rng r;
    pg_synth_rng_derive(&r, seed, 0x504f4f4c /* "POOL" */, 0);
    for (int i = 0; i < PG_SYNTH_POOL; i++) {
        int id, dup;
        do {
            id = 10 + (int)pg_synth_rng_below(&r, 90);
            dup = 0;
            for (int j = 0; j < i; j++)
                dup |= ids[j] == id;
        } while (dup);
        ids[i] = id;
    }
}

int pg_synth_dataset_session_make(pg_synth_timeline *tl, const pg_synth_vocab *v, uint64_t seed,
                          int split, size_t index, size_t frames, pg_err *err)
{
    int ids[PG_SYNTH_POOL];
    speaker_pool(seed, ids);
    pg_synth_rng r;
    pg_synth_rng_derive(&r, seed, 0x53455353 /* "SESS" */, (uint64_t)split * 1000 + index);
    uint32_t a = pg_synth_rng_below(&r, PG_SYNTH_POOL);
    uint32_t b = (a + 1 + pg_synth_rng_below(&r, PG_SYNTH_POOL - 1)) % PG_SYNTH_POOL;
    uint64_t session_seed = pg_synth_rng_u64(&r);
    pg_synth_speaker sa, sb;
    pg_synth_timeline_speaker_make(&sa, seed, ids[a]);
    pg_synth_timeline_speaker_make(&sb, seed, ids[b]);
    return pg_synth_timeline_make(tl, v, session_seed, frames, &sa, &sb, err);
}

static int mkdir_p(const char *path, pg_err *err)
{
    char buf[PATH_CAP];
    size_t n = strlen(path);
    if (n >= sizeof buf)
        return pg_err_fail(err, "%s: path too long", path);
    memcpy(buf, path, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (buf[i] != '/' && buf[i] != '\0')
            continue;
        char c = buf[i];
        buf[i] = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return pg_err_fail(err, "%s: cannot create folder: %s", buf, strerror(errno));
        struct stat st;
        if (stat(buf, &st) != 0 || !S_ISDIR(st.st_mode))
            return pg_err_fail(err, "%s: exists and is not a folder", buf);
        buf[i] = c;
    }
    return 0;
}

/* 1 if path is a missing or empty folder, 0 if a non-empty one, -1 on
 * error (not a folder, unreadable). */
static int empty_or_missing(const char *path, pg_err *err)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        if (errno == ENOENT)
            return 1;
        return pg_err_fail(err, "%s: %s", path, strerror(errno));
    }
    if (!S_ISDIR(st.st_mode))
        return pg_err_fail(err, "%s: exists and is not a folder", path);
    DIR *d = opendir(path);
    if (!d)
        return pg_err_fail(err, "%s: cannot list: %s", path, strerror(errno));
    struct dirent *e;
    int empty = 1;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0) {
            empty = 0;
            break;
        }
    closedir(d);
    return empty;
}

/* Writes data to path through path.tmp (no fsync: a generated dataset can
 * always be generated again). */
static int write_file(const char *path, const void *data, size_t n, pg_err *err)
{
    char tmp[PATH_CAP + 8];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    if (!f)
        return pg_err_fail(err, "%s: cannot create: %s", tmp, strerror(errno));
    int ok = fwrite(data, 1, n, f) == n;
    ok &= fclose(f) == 0;
    if (!ok) {
        remove(tmp);
        return pg_err_fail(err, "%s: cannot write %zu bytes (disk full?)", path, n);
    }
    if (rename(tmp, path) != 0) {
        int rc = pg_err_fail(err, "%s: cannot rename into place: %s", path, strerror(errno));
        remove(tmp);
        return rc;
    }
    return 0;
}

typedef struct writer {
    const pg_synth_dataset_opts *o;
    pg_synth_report_fn report;
    void *ctx;
    pg_synth_dataset_stats *st;
    pg_err *err;
} writer;

static void done(writer *w, const char *path, size_t bytes)
{
    w->st->files++;
    w->st->bytes += bytes;
    if (w->report)
        w->report(w->ctx, path, bytes);
}

static int clip_path(char *out, const writer *w, int split, int role, int kind, size_t index)
{
    int n = snprintf(out, PATH_CAP, "%s/%s/%s/%s/%s_2023_v0_%03zu_%s.%s", w->o->out,
                     pg_synth_dataset_split_names[split], pg_synth_dataset_role_names[role], kinds[kind],
                     pg_synth_dataset_split_names[split], index, pg_synth_dataset_role_names[role], kinds[kind]);
    if (n < 0 || n >= PATH_CAP)
        return pg_err_fail(w->err, "%s: output path too long", w->o->out);
    return 0;
}

static int write_session(writer *w, const pg_synth_vocab *v, const pg_bvh *skeleton, int split,
                         size_t index, pg_synth_speaker sp[2])
{
    pg_synth_timeline tl;
    if (pg_synth_dataset_session_make(&tl, v, w->o->seed, split, index, w->o->frames, w->err) != 0)
        return -1;
    sp[0] = tl.speaker[0];
    sp[1] = tl.speaker[1];
    int rc = 0;
    char path[PATH_CAP];
    int16_t *pcm = malloc(tl.samples * sizeof *pcm);
    if (!pcm) {
        pg_synth_timeline_free(&tl);
        return pg_err_fail(w->err, "out of memory for %zu audio samples", tl.samples);
    }
    for (int role = 0; role < 2 && rc == 0; role++) {
        /* Audio. */
        if ((rc = clip_path(path, w, split, role, 1, index)) != 0)
            break;
        if ((rc = pg_synth_audio_render(&tl, role, pcm, w->err)) != 0)
            break;
        if ((rc = pg_synth_audio_write(path, pcm, tl.samples, w->err)) != 0)
            break;
        done(w, path, 44 + 2 * tl.samples);
        /* Transcript. */
        char *text;
        size_t len;
        if ((rc = clip_path(path, w, split, role, 2, index)) != 0)
            break;
        if ((rc = pg_synth_text_tsv(&tl, role, &text, &len, w->err)) != 0)
            break;
        rc = write_file(path, text, len, w->err);
        free(text);
        if (rc != 0)
            break;
        done(w, path, len);
        /* Motion (the test split's main agent is what a system generates). */
        if (split == 2 && role == PG_SYNTH_MAIN)
            continue;
        if ((rc = clip_path(path, w, split, role, 0, index)) != 0)
            break;
        pg_bvh b;
        if ((rc = pg_synth_motion_make(&b, skeleton, &tl, role, w->err)) != 0)
            break;
        rc = pg_bvh_write_format_digits(&b, 6, &text, &len, w->err);
        pg_bvh_free(&b);
        if (rc != 0)
            break;
        rc = write_file(path, text, len, w->err);
        free(text);
        if (rc != 0)
            break;
        done(w, path, len);
    }
    free(pcm);
    pg_synth_timeline_free(&tl);
    return rc;
}

/* Removes <split>_2023_v0_<NNN>_<role>.<kind> files with NNN >= count.
 * tst/main-agent/bvh is never touched: the generator does not write there,
 * so what is there (a system's output) is not ours to remove. */
static int remove_stale(writer *w, int split, int role, int kind, size_t count)
{
    if (split == 2 && role == PG_SYNTH_MAIN && kind == 0)
        return 0;
    char dir[PATH_CAP];
    snprintf(dir, sizeof dir, "%s/%s/%s/%s", w->o->out, pg_synth_dataset_split_names[split],
             pg_synth_dataset_role_names[role], kinds[kind]);
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    char prefix[32], suffix[64];
    snprintf(prefix, sizeof prefix, "%s_2023_v0_", pg_synth_dataset_split_names[split]);
    snprintf(suffix, sizeof suffix, "_%s.%s", pg_synth_dataset_role_names[role], kinds[kind]);
    size_t pl = strlen(prefix), sl = strlen(suffix);
    struct dirent *e;
    int rc = 0;
    while ((e = readdir(d)) != NULL && rc == 0) {
        const char *nm = e->d_name;
        size_t n = strlen(nm);
        if (n != pl + 3 + sl || strncmp(nm, prefix, pl) != 0 || strcmp(nm + pl + 3, suffix) != 0)
            continue;
        const char *dg = nm + pl;
        if (dg[0] < '0' || dg[0] > '9' || dg[1] < '0' || dg[1] > '9' || dg[2] < '0' || dg[2] > '9')
            continue;
        size_t idx = (size_t)((dg[0] - '0') * 100 + (dg[1] - '0') * 10 + (dg[2] - '0'));
        if (idx < count)
            continue;
        char path[PATH_CAP * 2];
        snprintf(path, sizeof path, "%s/%s", dir, nm);
        if (unlink(path) != 0)
            rc = pg_err_fail(w->err, "%s: cannot remove stale file: %s", path, strerror(errno));
        else
            w->st->removed++;
    }
    closedir(d);
    return rc;
}

int pg_synth_dataset_write(const pg_synth_dataset_opts *o, pg_synth_report_fn report, void *ctx,
                           pg_synth_dataset_stats *st, pg_err *err)
{
    memset(st, 0, sizeof *st);
    if (!o->out || !*o->out)
        return pg_err_fail(err, "no output folder given");
    if (strlen(o->out) > PATH_CAP - 128)
        return pg_err_fail(err, "%s: output path too long", o->out);
    if (o->frames < PG_SYNTH_FPS)
        return pg_err_fail(err, "sessions must be at least %d frames (1 s), got %zu", PG_SYNTH_FPS,
                       o->frames);
    for (int s = 0; s < PG_SYNTH_NSPLITS; s++)
        if (o->sessions[s] >= PG_SYNTH_MAX_SESSIONS)
            return pg_err_fail(err, "%s: %zu sessions is more than the layout's 3-digit numbers allow "
                           "(at most %d)", pg_synth_dataset_split_names[s], o->sessions[s],
                           PG_SYNTH_MAX_SESSIONS - 1);
    int e = empty_or_missing(o->out, err);
    if (e < 0)
        return -1;
    if (e == 0 && !o->force)
        return pg_err_fail(err, "%s: folder is not empty (use --force to write into it)", o->out);

    writer w = {o, report, ctx, st, err};
    pg_synth_vocab v;
    if (pg_synth_vocab_init(&v, err) != 0)
        return -1;
    pg_bvh skel;
    if (pg_synth_motion_skeleton(&skel, err) != 0) {
        pg_synth_vocab_free(&v);
        return -1;
    }
    int rc = 0;
    char path[PATH_CAP];
    for (int s = 0; s < PG_SYNTH_NSPLITS && rc == 0; s++) {
        for (int role = 0; role < 2 && rc == 0; role++)
            for (int k = 0; k < 3 && rc == 0; k++) {
                if (s == 2 && role == PG_SYNTH_MAIN && k == 0)
                    continue;
                snprintf(path, sizeof path, "%s/%s/%s/%s", o->out, pg_synth_dataset_split_names[s],
                         pg_synth_dataset_role_names[role], kinds[k]);
                rc = mkdir_p(path, err);
            }
        if (rc != 0)
            break;
        /* metadata.csv, filled while the sessions are written. */
        size_t cap = 128 + 64 * o->sessions[s];
        char *csv = malloc(cap);
        if (!csv) {
            rc = pg_err_fail(err, "out of memory");
            break;
        }
        size_t n = (size_t)snprintf(csv, cap, "prefix,main-agent_id,main-agent_has_fingers,"
                                              "interloctr_id,interloctr_has_fingers\n");
        for (size_t i = 0; i < o->sessions[s] && rc == 0; i++) {
            pg_synth_speaker sp[2];
            rc = write_session(&w, &v, &skel, s, i, sp);
            if (rc == 0) {
                n += (size_t)snprintf(csv + n, cap - n, "%s_2023_v0_%03zu,%d,%s,%d,%s\n",
                                      pg_synth_dataset_split_names[s], i, sp[0].id,
                                      sp[0].has_fingers ? "fingers_incl" : "fingers_excl",
                                      sp[1].id,
                                      sp[1].has_fingers ? "fingers_incl" : "fingers_excl");
                st->sessions++;
            }
        }
        if (rc == 0) {
            snprintf(path, sizeof path, "%s/%s/metadata.csv", o->out, pg_synth_dataset_split_names[s]);
            rc = write_file(path, csv, n, err);
            if (rc == 0)
                done(&w, path, n);
        }
        free(csv);
        if (rc == 0 && o->force)
            for (int role = 0; role < 2 && rc == 0; role++)
                for (int k = 0; k < 3 && rc == 0; k++)
                    rc = remove_stale(&w, s, role, k, o->sessions[s]);
    }
    if (rc == 0) {
        char *text;
        size_t len;
        snprintf(path, sizeof path, "%s/glove.synth.50d.txt", o->out);
        rc = pg_synth_text_vectors(&v, &text, &len, err);
        if (rc == 0) {
            rc = write_file(path, text, len, err);
            free(text);
            if (rc == 0)
                done(&w, path, len);
        }
    }
    pg_bvh_free(&skel);
    pg_synth_vocab_free(&v);
    return rc;
}
