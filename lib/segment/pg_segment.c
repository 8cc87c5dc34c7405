/* pg_segment: see pg_segment.h. */
#include "segment/pg_segment.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void pg_segment_opts_default(pg_segment_opts *o)
{
    o->sample_rate = 44100.0;
    o->hop = 1470;
    o->min_beat = 9;
    o->max_beat = 18;
    o->min_piece = 100;
    o->cut = PG_CUT_REFERENCE;
}

void pg_segments_free(pg_segments *s)
{
    if (!s)
        return;
    for (size_t i = 0; i < s->n_pieces; i++) {
        free(s->pieces[i].raw);
        free(s->pieces[i].beats);
    }
    free(s->pieces);
    free(s->blocks);
    memset(s, 0, sizeof *s);
}

/* A growable list of [start, end] pairs in double (the reference keeps
 * phrase borders fractional while it cuts). */
typedef struct span_list {
    double (*v)[2];
    size_t n, cap;
} span_list;

static int span_push(span_list *l, double a, double b, pg_err *err)
{
    if (l->n == l->cap) {
        size_t nc = l->cap ? l->cap * 2 : 16;
        double (*nv)[2] = realloc(l->v, nc * sizeof *nv);
        if (!nv)
            return pg_err_fail(err, "out of memory for %zu pieces", nc);
        l->v = nv;
        l->cap = nc;
    }
    l->v[l->n][0] = a;
    l->v[l->n][1] = b;
    l->n++;
    return 0;
}

/* erase_borders_of_silence, step by step: every silence (of the list, which
 * grows by the carried-over ones) that starts inside a phrase adds the head
 * [start, silence first] and the tail [silence last, end] when long enough,
 * so two silences in one phrase give overlapping pieces. */
static int cut_reference(const double (*b)[2], size_t nb, span_list *sil, double min_len,
                         span_list *out, pg_err *err)
{
    int have_carry = 0;
    double carry[2] = {0, 0};
    for (size_t i = 0; i < nb; i++) {
        if (have_carry) {
            if (span_push(sil, carry[0], carry[1], err))
                return -1;
            have_carry = 0;
        }
        int split = 0;
        for (size_t k = 0; k < sil->n; k++) {
            double s0 = sil->v[k][0], s1 = sil->v[k][1];
            if (!(b[i][1] >= s0 && s0 >= b[i][0]))
                continue;
            split = 1;
            if (s0 - b[i][0] >= min_len && span_push(out, b[i][0], s0, err))
                return -1;
            if (b[i][1] >= s1) {
                if (b[i][1] - s1 >= min_len && span_push(out, s1, b[i][1], err))
                    return -1;
            } else if (i != nb - 1 && s1 >= b[i + 1][0]) {
                /* The reference asserts s1 <= the next phrase's end; a
                 * silence over the whole next phrase simply carries on. */
                carry[0] = b[i + 1][0];
                carry[1] = s1;
                have_carry = 1;
            }
        }
        if (!split && span_push(out, b[i][0], b[i][1], err))
            return -1;
    }
    return 0;
}

/* The corrected cut: the parts of each phrase between its silences. */
static int cut_split(const double (*b)[2], size_t nb, const span_list *sil, double min_len,
                     span_list *out, pg_err *err)
{
    double carry_end = -1;
    for (size_t i = 0; i < nb; i++) {
        double cur = b[i][0];
        int split = 0;
        if (carry_end >= 0) {
            split = 1;
            if (carry_end > cur)
                cur = carry_end;
            carry_end = -1;
        }
        for (size_t k = 0; k < sil->n; k++) {
            double s0 = sil->v[k][0], s1 = sil->v[k][1];
            if (!(b[i][1] >= s0 && s0 >= b[i][0]))
                continue;
            split = 1;
            if (s0 - cur >= min_len && span_push(out, cur, s0, err))
                return -1;
            if (s1 > cur)
                cur = s1;
            if (s1 > b[i][1] && i != nb - 1 && s1 >= b[i + 1][0])
                carry_end = s1;
        }
        if (!split) {
            if (span_push(out, b[i][0], b[i][1], err))
                return -1;
        } else if (b[i][1] - cur >= min_len && span_push(out, cur, b[i][1], err)) {
            return -1;
        }
    }
    return 0;
}

int pg_segment_split_borders(const pg_phrase *ph, size_t nph, const int64_t *sil_first,
                     const int64_t *sil_last, size_t nsil, const pg_segment_opts *o,
                     int64_t (**out)[2], size_t *n, pg_err *err)
{
    *out = NULL;
    *n = 0;
    if (nph == 0)
        return 0;
    int rc = -1;
    span_list sil = {0}, res = {0};
    double (*b)[2] = malloc(nph * sizeof *b);
    if (!b)
        return pg_err_fail(err, "out of memory for %zu phrases", nph);
    for (size_t i = 0; i < nph; i++) {
        b[i][0] = ph[i].start_s * o->sample_rate;
        b[i][1] = ph[i].end_s * o->sample_rate;
    }
    for (size_t k = 0; k < nsil; k++)
        if (span_push(&sil, (double)sil_first[k], (double)sil_last[k], err))
            goto done;
    if (o->cut == PG_CUT_SPLIT ? cut_split((const double (*)[2])b, nph, &sil, (double)o->min_piece,
                                           &res, err)
                               : cut_reference((const double (*)[2])b, nph, &sil,
                                               (double)o->min_piece, &res, err))
        goto done;
    if (res.n) {
        int64_t (*r)[2] = malloc(res.n * sizeof *r);
        if (!r) {
            pg_err_fail(err, "out of memory for %zu pieces", res.n);
            goto done;
        }
        /* np.array(..., dtype=int): truncation toward zero. */
        for (size_t i = 0; i < res.n; i++) {
            r[i][0] = (int64_t)res.v[i][0];
            r[i][1] = (int64_t)res.v[i][1];
        }
        *out = r;
        *n = res.n;
    }
    rc = 0;
done:
    free(b);
    free(sil.v);
    free(res.v);
    return rc;
}

/* A growable int64 list. */
typedef struct i64_list {
    int64_t *v;
    size_t n, cap;
} i64_list;

static int i64_push(i64_list *l, int64_t x, pg_err *err)
{
    if (l->n == l->cap) {
        size_t nc = l->cap ? l->cap * 2 : 16;
        int64_t *nv = realloc(l->v, nc * sizeof *nv);
        if (!nv)
            return pg_err_fail(err, "out of memory for %zu beats", nc);
        l->v = nv;
        l->cap = nc;
    }
    l->v[l->n++] = x;
    return 0;
}

int pg_segment_beats_correct_train(const int64_t *raw, size_t n, const pg_segment_opts *o,
                           int64_t **out, size_t *nout, int64_t *gap_from, int64_t *gap_to,
                           pg_err *err)
{
    *out = NULL;
    *nout = 0;
    i64_list l = {0};
    if (i64_push(&l, n ? raw[0] : 0, err))
        return -1;
    for (size_t i = 1; i < n; i++) {
        int64_t d = raw[i] - l.v[l.n - 1];
        if (d < o->min_beat)
            continue;
        if (d > o->max_beat) {
            if (gap_from) *gap_from = l.v[l.n - 1];
            if (gap_to) *gap_to = raw[i];
            *out = l.v;
            *nout = l.n;
            return 1;
        }
        if (i64_push(&l, raw[i], err)) {
            free(l.v);
            return -1;
        }
    }
    *out = l.v;
    *nout = l.n;
    return 0;
}

int pg_segment_beats_correct_infer(const int64_t *raw, size_t n, int64_t frames,
                           const pg_segment_opts *o, int64_t **out, size_t *nout, pg_err *err)
{
    *out = NULL;
    *nout = 0;
    /* beats = [0] + raw (unless raw starts at 0) + [frames] (unless it ends there) */
    i64_list b = {0}, l = {0};
    if (n == 0 || raw[0] != 0)
        if (i64_push(&b, 0, err))
            goto fail;
    for (size_t i = 0; i < n; i++)
        if (raw[i] <= frames && i64_push(&b, raw[i], err)) /* a tracker never exceeds it */
            goto fail;
    if (b.v[b.n - 1] != frames && i64_push(&b, frames, err))
        goto fail;
    if (i64_push(&l, b.v[0], err))
        goto fail;
    for (size_t i = 1; i < b.n; i++) {
        if (b.v[i] - l.v[l.n - 1] < o->min_beat)
            continue;
        while (b.v[i] - l.v[l.n - 1] > o->max_beat)
            if (i64_push(&l, l.v[l.n - 1] + o->min_beat, err))
                goto fail;
        if (i64_push(&l, b.v[i], err))
            goto fail;
    }
    if (l.v[l.n - 1] != b.v[b.n - 1] && i64_push(&l, b.v[b.n - 1], err))
        goto fail;
    free(b.v);
    *out = l.v;
    *nout = l.n;
    return 0;
fail:
    free(b.v);
    free(l.v);
    return -1;
}

static int push_piece(pg_segments *s, pg_piece **p, pg_err *err)
{
    if (s->n_pieces == s->pieces_cap) {
        size_t nc = s->pieces_cap ? s->pieces_cap * 2 : 16;
        pg_piece *np = realloc(s->pieces, nc * sizeof *np);
        if (!np)
            return pg_err_fail(err, "out of memory for %zu pieces", nc);
        s->pieces = np;
        s->pieces_cap = nc;
    }
    *p = &s->pieces[s->n_pieces++];
    memset(*p, 0, sizeof **p);
    return 0;
}

static int push_block(pg_segments *s, const pg_block *b, pg_err *err)
{
    if (s->n_blocks == s->blocks_cap) {
        size_t nc = s->blocks_cap ? s->blocks_cap * 2 : 64;
        pg_block *nb = realloc(s->blocks, nc * sizeof *nb);
        if (!nb)
            return pg_err_fail(err, "out of memory for %zu blocks", nc);
        s->blocks = nb;
        s->blocks_cap = nc;
    }
    s->blocks[s->n_blocks++] = *b;
    return 0;
}

int pg_segments_add_piece(pg_segments *s, int mode, int speaker, int64_t start, int64_t end,
                          const float *audio, size_t n_audio, int64_t motion_frames,
                          const pg_segment_opts *o, pg_beat_fn beats, void *beat_ctx,
                          pg_err *err)
{
    if (start < 0 || end < start)
        return pg_err_fail(err, "piece [%lld, %lld) is not a sample interval", (long long)start,
                       (long long)end);
    pg_piece *p = NULL;
    if (push_piece(s, &p, err))
        return -1;
    p->start_sample = start;
    p->end_sample = end;
    p->speaker = speaker;
    /* numpy slicing clips at the ends: audio[s:e], motion[s//hop : e//hop]. */
    int64_t na = (int64_t)n_audio;
    int64_t a0 = start < na ? start : na, a1 = end < na ? end : na;
    int64_t f0 = start / o->hop, f1 = end / o->hop;
    if (f0 > motion_frames) f0 = motion_frames;
    if (f1 > motion_frames) f1 = motion_frames;
    p->start_frame = f0;
    p->end_frame = f1;
    int64_t frames = f1 - f0;
    if (a1 > a0) {
        if (beats(beat_ctx, audio + a0, (size_t)(a1 - a0), &p->tempo, &p->raw, &p->n_raw, err)) {
            pg_err_prefix(err, "beats of samples [%lld, %lld)", (long long)a0, (long long)a1);
            return -1;
        }
    }
    if (mode == PG_SEG_TRAIN && a1 <= a0) {
        /* words wholly past the audio's end (a transcript longer than its
         * WAV): no beats to cut at, so no blocks; said, not stored as ok
         * with tempo 0 */
        p->skipped = 1;
        snprintf(p->reason, sizeof p->reason,
                 "no audio: the piece starts at sample %lld, the audio ends at sample %lld",
                 (long long)start, (long long)na);
        s->n_skipped++;
        return 0;
    }
    if (mode == PG_SEG_TRAIN) {
        int64_t from = 0, to = 0;
        int rc = pg_segment_beats_correct_train(p->raw, p->n_raw, o, &p->beats, &p->n_beats, &from, &to,
                                        err);
        if (rc < 0)
            return -1;
        if (rc == 1) {
            p->skipped = 1;
            snprintf(p->reason, sizeof p->reason,
                     "beat gap of %lld frames (beat %lld to %lld) exceeds %lld",
                     (long long)(to - from), (long long)from, (long long)to,
                     (long long)o->max_beat);
            s->n_skipped++;
            return 0;
        }
    } else if (pg_segment_beats_correct_infer(p->raw, p->n_raw, frames, o, &p->beats, &p->n_beats, err)) {
        return -1;
    }
    size_t piece = s->n_pieces - 1;
    for (size_t k = 0; k + 1 < p->n_beats; k++) {
        pg_block b = {piece, p->beats[k], p->beats[k + 1], f0 + p->beats[k], f0 + p->beats[k + 1]};
        if (push_block(s, &b, err))
            return -1;
    }
    return 0;
}

int pg_segment_train(const pg_phrase *ph, size_t nph, const int64_t *sil_first,
                     const int64_t *sil_last, size_t nsil, const float *audio, size_t n_audio,
                     int64_t motion_frames, const pg_segment_opts *o, pg_beat_fn beats,
                     void *beat_ctx, pg_segments *out, pg_err *err)
{
    memset(out, 0, sizeof *out);
    int64_t (*sp)[2];
    size_t n;
    if (pg_segment_split_borders(ph, nph, sil_first, sil_last, nsil, o, &sp, &n, err))
        return -1;
    for (size_t i = 0; i < n; i++) {
        if (pg_segments_add_piece(out, PG_SEG_TRAIN, PG_SPEAKER_SELF, sp[i][0], sp[i][1], audio,
                                  n_audio, motion_frames, o, beats, beat_ctx, err)) {
            free(sp);
            pg_segments_free(out);
            return -1;
        }
    }
    free(sp);
    return 0;
}

int pg_segment_infer(const pg_phrase *main_ph, size_t nph, const float *main_audio,
                     size_t n_main, const float *inter_audio, size_t n_inter, int64_t frames,
                     const pg_segment_opts *o, pg_beat_fn beats, void *beat_ctx,
                     pg_segments *out, pg_err *err)
{
    memset(out, 0, sizeof *out);
    if (frames < 0)
        return pg_err_fail(err, "negative frame count %lld", (long long)frames);
    int64_t len = frames * o->hop;
    if ((int64_t)n_main < len || (int64_t)n_inter < len)
        return pg_err_fail(err, "audio of %zu (main agent) and %zu (interlocutor) samples is shorter "
                       "than the interlocutor's %lld motion frames (%lld samples)",
                       n_main, n_inter, (long long)frames, (long long)len);
    int rc = -1;
    int64_t (*m)[2] = malloc((nph ? nph : 1) * sizeof *m);
    int64_t (*g)[2] = malloc((nph + 1) * sizeof *g);
    if (!m || !g) {
        pg_err_fail(err, "out of memory for %zu phrases", nph);
        goto done;
    }
    /* (get_borders * 44100).astype(int), dropping phrases ending past the cut audio. */
    size_t nm = 0, ng = 0;
    for (size_t i = 0; i < nph; i++) {
        int64_t a = (int64_t)(main_ph[i].start_s * o->sample_rate);
        int64_t b = (int64_t)(main_ph[i].end_s * o->sample_rate);
        if (b <= len) {
            m[nm][0] = a;
            m[nm][1] = b;
            nm++;
        }
    }
    if (nm == 0) {
        g[0][0] = 0;
        g[0][1] = len;
        ng = 1;
    } else {
        if (m[0][0] != 0) {
            g[ng][0] = 0;
            g[ng][1] = m[0][0];
            ng++;
        }
        for (size_t i = 0; i + 1 < nm; i++) {
            g[ng][0] = m[i][1];
            g[ng][1] = m[i + 1][0];
            ng++;
        }
        if (m[nm - 1][1] != len) {
            g[ng][0] = m[nm - 1][1];
            g[ng][1] = len;
            ng++;
        }
    }
    int main_first = nm > 0 && m[0][0] == 0;
    const int64_t (*first)[2] = main_first ? (const int64_t (*)[2])m : (const int64_t (*)[2])g;
    const int64_t (*second)[2] = main_first ? (const int64_t (*)[2])g : (const int64_t (*)[2])m;
    size_t nfirst = main_first ? nm : ng, nsecond = main_first ? ng : nm;
    int sp_first = main_first ? PG_SPEAKER_SELF : PG_SPEAKER_OTHER;
    int sp_second = main_first ? PG_SPEAKER_OTHER : PG_SPEAKER_SELF;
    for (size_t i = 0; i < nfirst; i++) {
        const float *a = sp_first == PG_SPEAKER_SELF ? main_audio : inter_audio;
        if (pg_segments_add_piece(out, PG_SEG_INFER, sp_first, first[i][0], first[i][1], a,
                                  (size_t)len, frames, o, beats, beat_ctx, err))
            goto done;
        if (i < nsecond) {
            a = sp_second == PG_SPEAKER_SELF ? main_audio : inter_audio;
            if (pg_segments_add_piece(out, PG_SEG_INFER, sp_second, second[i][0], second[i][1],
                                      a, (size_t)len, frames, o, beats, beat_ctx, err))
                goto done;
        }
    }
    rc = 0;
done:
    if (rc)
        pg_segments_free(out);
    free(m);
    free(g);
    return rc;
}
