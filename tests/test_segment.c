/* VQ-VAE gesture segments: training pieces (split_borders.npy), their
 * corrected beats and blocks (blocks_train.npy), inference-style blocks of
 * the same pieces (blocks_infer.npy), with the beats both from summary.json
 * (recorded) and from pg_beat (live); the overlapping-cut quirk and its
 * corrected option; a piece with a long beat gap skipped and reported; and
 * a main-agent inference timeline covering every frame once. */
#include "check.h"
#include "audio/pg_audio.h"
#include "audio/pg_beat.h"
#include "util/pg_file.h"
#include "util/pg_npy.h"
#include "text/pg_phrase.h"
#include "segment/pg_segment.h"
#include "audio/pg_silence.h"
#include "text/pg_tsv.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Per-piece facts of summary.json info.blocks_{train,infer}_per_split. */
#define MAX_SPLITS 16
#define MAX_BEATS 64
typedef struct split_info {
    long frames, offset;
    int n_raw, n_beats;
    long raw[MAX_BEATS], beats[MAX_BEATS];
} split_info;

static const char *read_ints(const char *p, const char *key, long *out, int *n)
{
    p = strstr(p, key);
    if (!p || !(p = strchr(p, '[')))
        return NULL;
    p++;
    *n = 0;
    for (;;) {
        while (*p == ' ' || *p == '\n' || *p == ',')
            p++;
        if (*p == ']')
            return p + 1;
        char *e;
        long v = strtol(p, &e, 10);
        if (e == p || *n >= MAX_BEATS)
            return NULL;
        out[(*n)++] = v;
        p = e;
    }
}

static const char *read_num(const char *p, const char *key, long *out)
{
    p = strstr(p, key);
    if (!p || !(p = strchr(p, ':')))
        return NULL;
    char *e;
    *out = strtol(p + 1, &e, 10);
    return e;
}

static int load_splits(const char *section, split_info *s, int *n)
{
    pg_err e;
    pg_file f;
    if (pg_file_read(&f, check_data("parity-ref/summary.json"), 1 << 24, &e))
        return -1;
    const char *p = strstr(f.data, section);
    const char *stop = p ? strchr(p, ']') : NULL; /* not used: entries are counted */
    (void)stop;
    *n = 0;
    for (int i = 0; p && i < 8; i++) {
        split_info *x = &s[i];
        if (!(p = read_num(p, "\"gesture_frames\"", &x->frames)) ||
            !(p = read_num(p, "\"gesture_offset_frame\"", &x->offset)) ||
            !(p = read_ints(p, "\"raw_beats\"", x->raw, &x->n_raw)) ||
            !(p = read_ints(p, "\"beats\"", x->beats, &x->n_beats)))
            break;
        (*n)++;
    }
    pg_file_free(&f);
    return *n == 8 ? 0 : -1;
}

/* A beat callback replaying recorded beats, one piece after the other. */
typedef struct replay {
    const split_info *s;
    int n, next;
} replay;

static int replay_beats(void *ctx, const float *x, size_t n, double *tempo, int64_t **frames,
                        size_t *nf, pg_err *err)
{
    (void)x;
    (void)n;
    replay *r = ctx;
    if (r->next >= r->n)
        return pg_err_fail(err, "replay: no more recorded pieces");
    const split_info *s = &r->s[r->next++];
    *tempo = 0;
    *nf = (size_t)s->n_raw;
    *frames = NULL;
    if (s->n_raw) {
        *frames = malloc((size_t)s->n_raw * sizeof **frames);
        for (int i = 0; i < s->n_raw; i++)
            (*frames)[i] = s->raw[i];
    }
    return 0;
}

/* The live tracker (what pg-blocks uses). */
static int live_beats(void *ctx, const float *x, size_t n, double *tempo, int64_t **frames,
                      size_t *nf, pg_err *err)
{
    (void)ctx;
    pg_beat_opts o;
    pg_beat_opts_default(&o);
    pg_beat_result r;
    if (pg_beats_of_audio(x, n, &o, &r, err))
        return -1;
    *tempo = r.tempo;
    *nf = r.n_beats;
    *frames = NULL;
    if (r.n_beats) {
        *frames = malloc(r.n_beats * sizeof **frames);
        memcpy(*frames, r.frames, r.n_beats * sizeof **frames);
    }
    pg_beat_result_free(&r);
    return 0;
}

/* A fixed list of raw beats for every piece. */
typedef struct fixed {
    const int64_t *b;
    size_t n;
    int calls;
} fixed;

static int fixed_beats(void *ctx, const float *x, size_t n, double *tempo, int64_t **frames,
                       size_t *nf, pg_err *err)
{
    (void)x;
    (void)n;
    (void)err;
    fixed *f = ctx;
    f->calls++;
    *tempo = 120;
    *nf = f->n;
    *frames = f->n ? malloc(f->n * sizeof **frames) : NULL;
    if (f->n)
        memcpy(*frames, f->b, f->n * sizeof **frames);
    return 0;
}

typedef struct parity_data {
    pg_audio audio;
    pg_silence sil;
    pg_phrase *ph;
    size_t nph;
} parity_data;

static int load_parity(parity_data *d)
{
    pg_err e = {0};
    memset(d, 0, sizeof *d);
    pg_audio_opts ao;
    pg_audio_opts_default(&ao);
    pg_tsv t;
    if (pg_audio_load(&d->audio, check_data("parity-inputs/parity_clip.wav"), &ao, &e) ||
        pg_silence_find(d->audio.samples, d->audio.n, PG_SILENCE_MIN_RUN, &d->sil, &e) ||
        pg_tsv_read(&t, check_data("parity-inputs/parity_clip.tsv"), &e))
        return -1;
    int rc = pg_phrases(&t, PG_PHRASE_PAUSE, &d->ph, &d->nph, &e);
    pg_tsv_free(&t);
    return rc;
}

static void free_parity(parity_data *d)
{
    pg_audio_free(&d->audio);
    pg_silence_free(&d->sil);
    free(d->ph);
}

static int blocks_equal(const pg_segments *s, const pg_npy *ref)
{
    if (ref->rows != s->n_blocks || ref->cols != 6)
        return 0;
    for (size_t i = 0; i < s->n_blocks; i++) {
        const pg_block *b = &s->blocks[i];
        const double *r = ref->data + i * 6;
        if (r[0] != (double)b->piece || r[1] != (double)b->beat_start ||
            r[2] != (double)b->beat_end || r[3] != (double)(b->beat_end - b->beat_start) ||
            r[4] != (double)b->start_frame || r[5] != (double)b->end_frame)
            return 0;
    }
    return 1;
}

static void test_parity(int live)
{
    pg_err e = {0};
    parity_data d;
    CHECK(load_parity(&d) == 0);
    split_info tr[MAX_SPLITS], inf[MAX_SPLITS];
    int ntr = 0, ninf = 0;
    CHECK(load_splits("\"blocks_train_per_split\"", tr, &ntr) == 0);
    CHECK(load_splits("\"blocks_infer_per_split\"", inf, &ninf) == 0);
    pg_segment_opts o;
    pg_segment_opts_default(&o);

    /* Silences as the reference found them. */
    pg_npy sb;
    CHECK(pg_npy_read(&sb, check_data("parity-ref/silence_borders.npy"), &e) == 0);
    int sil_ok = sb.rows == d.sil.n;
    for (size_t i = 0; sil_ok && i < d.sil.n; i++)
        sil_ok = sb.data[2 * i] == (double)d.sil.first[i] && sb.data[2 * i + 1] == (double)d.sil.last[i];
    CHECK(sil_ok);
    pg_npy_free(&sb);

    /* Training pieces. */
    int64_t (*sp)[2];
    size_t nsp;
    CHECK(pg_segment_split_borders(d.ph, d.nph, d.sil.first, d.sil.last, d.sil.n, &o, &sp, &nsp, &e) == 0);
    pg_npy ref;
    CHECK(pg_npy_read(&ref, check_data("parity-ref/split_borders.npy"), &e) == 0);
    int sp_ok = ref.rows == nsp && ref.cols == 2;
    for (size_t i = 0; sp_ok && i < nsp; i++)
        sp_ok = ref.data[2 * i] == (double)sp[i][0] && ref.data[2 * i + 1] == (double)sp[i][1];
    CHECK_MSG(sp_ok, "split borders differ from split_borders.npy (%zu pieces)", nsp);
    pg_npy_free(&ref);

    /* Training blocks. */
    replay rp = {tr, ntr, 0};
    pg_segments s;
    int64_t frames = (int64_t)(d.audio.n / 1470);
    CHECK(pg_segment_train(d.ph, d.nph, d.sil.first, d.sil.last, d.sil.n, d.audio.samples,
                           d.audio.n, frames, &o, live ? live_beats : replay_beats, &rp, &s,
                           &e) == 0);
    CHECK(s.n_pieces == 8 && s.n_skipped == 0);
    for (size_t i = 0; i < s.n_pieces && (int)i < ntr; i++) {
        const pg_piece *p = &s.pieces[i];
        int same = p->n_raw == (size_t)tr[i].n_raw && p->n_beats == (size_t)tr[i].n_beats &&
                   p->start_frame == tr[i].offset && p->end_frame - p->start_frame == tr[i].frames;
        for (int k = 0; same && k < tr[i].n_raw; k++)
            same = p->raw[k] == tr[i].raw[k];
        for (int k = 0; same && k < tr[i].n_beats; k++)
            same = p->beats[k] == tr[i].beats[k];
        CHECK_MSG(same, "%s training piece %zu: beats differ from summary.json", live ? "live" : "replayed", i);
    }
    CHECK(pg_npy_read(&ref, check_data("parity-ref/blocks_train.npy"), &e) == 0);
    CHECK_MSG(blocks_equal(&s, &ref), "%s: training blocks differ from blocks_train.npy",
              live ? "live" : "replayed");
    pg_npy_free(&ref);
    pg_segments_free(&s);

    /* blocks_infer.npy: the same pieces with the inference correction
     * (summary.json: blocks_infer_per_split has the training splits). */
    replay ri = {inf, ninf, 0};
    memset(&s, 0, sizeof s);
    for (size_t i = 0; i < nsp; i++)
        CHECK(pg_segments_add_piece(&s, PG_SEG_INFER, PG_SPEAKER_SELF, sp[i][0], sp[i][1],
                                    d.audio.samples, d.audio.n, frames, &o,
                                    live ? live_beats : replay_beats, &ri, &e) == 0);
    for (size_t i = 0; i < s.n_pieces && (int)i < ninf; i++) {
        const pg_piece *p = &s.pieces[i];
        int same = p->n_beats == (size_t)inf[i].n_beats;
        for (int k = 0; same && k < inf[i].n_beats; k++)
            same = p->beats[k] == inf[i].beats[k];
        CHECK_MSG(same, "inference piece %zu: corrected beats differ from summary.json", i);
    }
    CHECK(pg_npy_read(&ref, check_data("parity-ref/blocks_infer.npy"), &e) == 0);
    CHECK_MSG(blocks_equal(&s, &ref), "%s: inference blocks differ from blocks_infer.npy",
              live ? "live" : "replayed");
    pg_npy_free(&ref);
    pg_segments_free(&s);
    free(sp);
    free_parity(&d);
}

static void test_cuts(void)
{
    pg_err e = {0};
    pg_segment_opts o;
    pg_segment_opts_default(&o);
    o.sample_rate = 1000; /* 1 sample per ms keeps the numbers readable */
    /* One phrase [0, 10000) with three silences, the last running into
     * the second phrase (which it shortens), a third phrase untouched, and
     * a silence between phrases that cuts nothing. */
    pg_phrase ph[3] = {{0.0, 10.0, 0, 0}, {12.0, 15.0, 1, 1}, {20.0, 21.0, 2, 2}};
    int64_t f[4] = {2000, 6000, 9000, 16000}, l[4] = {3000, 7000, 13000, 19000};
    int64_t (*sp)[2];
    size_t n;
    CHECK(pg_segment_split_borders(ph, 3, f, l, 4, &o, &sp, &n, &e) == 0);
    /* Reference: every silence of phrase 0 adds its head and tail. */
    static const int64_t want_ref[][2] = {{0, 2000},      {3000, 10000},  {0, 6000}, {7000, 10000},
                                          {0, 9000},      {13000, 15000}, {20000, 21000}};
    int ok = n == 7;
    for (size_t i = 0; ok && i < n; i++)
        ok = sp[i][0] == want_ref[i][0] && sp[i][1] == want_ref[i][1];
    CHECK_MSG(ok, "reference cut: %zu pieces", n);
    free(sp);
    o.cut = PG_CUT_SPLIT;
    CHECK(pg_segment_split_borders(ph, 3, f, l, 4, &o, &sp, &n, &e) == 0);
    static const int64_t want_split[][2] = {{0, 2000}, {3000, 6000}, {7000, 9000},
                                            {13000, 15000}, {20000, 21000}};
    ok = n == 5;
    for (size_t i = 0; ok && i < n; i++)
        ok = sp[i][0] == want_split[i][0] && sp[i][1] == want_split[i][1];
    CHECK_MSG(ok, "split cut: %zu pieces", n);
    free(sp);
    /* Short heads/tails (< 100 samples) are dropped; a phrase without a
     * silence is kept whatever its length; fractional borders truncate. */
    o.cut = PG_CUT_REFERENCE;
    o.sample_rate = 44100;
    pg_phrase p2[2] = {{1.0, 2.0, 0, 0}, {3.0, 3.001, 1, 1}};
    int64_t f2[1] = {44150}, l2[1] = {88000};
    CHECK(pg_segment_split_borders(p2, 2, f2, l2, 1, &o, &sp, &n, &e) == 0);
    CHECK(n == 2 && sp[0][0] == 88000 && sp[0][1] == 88200 && sp[1][0] == 132300 &&
          sp[1][1] == 132344);
    free(sp);
    CHECK(pg_segment_split_borders(NULL, 0, NULL, NULL, 0, &o, &sp, &n, &e) == 0 && n == 0 && !sp);
}

static void test_beat_corrections(void)
{
    pg_err e = {0};
    pg_segment_opts o;
    pg_segment_opts_default(&o);
    int64_t *b;
    size_t n;
    int64_t from, to;
    /* none -> [0]; close beats dropped */
    CHECK(pg_segment_beats_correct_train(NULL, 0, &o, &b, &n, &from, &to, &e) == 0 && n == 1 && b[0] == 0);
    free(b);
    int64_t r1[] = {3, 11, 19, 27, 34, 42};
    CHECK(pg_segment_beats_correct_train(r1, 6, &o, &b, &n, &from, &to, &e) == 0);
    CHECK(n == 3 && b[0] == 3 && b[1] == 19 && b[2] == 34);
    free(b);
    /* a gap of 19 after the last kept beat */
    int64_t r2[] = {0, 10, 29};
    CHECK(pg_segment_beats_correct_train(r2, 3, &o, &b, &n, &from, &to, &e) == 1 && from == 10 && to == 29);
    free(b);
    /* a gap of exactly 18 is fine */
    int64_t r3[] = {0, 18};
    CHECK(pg_segment_beats_correct_train(r3, 2, &o, &b, &n, &from, &to, &e) == 0 && n == 2);
    free(b);
    /* inference: forced 0 and end, extra beats every 9 while > 18 */
    CHECK(pg_segment_beats_correct_infer(NULL, 0, 40, &o, &b, &n, &e) == 0);
    CHECK(n == 5 && b[0] == 0 && b[1] == 9 && b[2] == 18 && b[3] == 27 && b[4] == 40);
    free(b);
    CHECK(pg_segment_beats_correct_infer(NULL, 0, 0, &o, &b, &n, &e) == 0 && n == 1 && b[0] == 0);
    free(b);
    int64_t r4[] = {0, 4};
    CHECK(pg_segment_beats_correct_infer(r4, 2, 5, &o, &b, &n, &e) == 0 && n == 2 && b[1] == 5);
    free(b);
    int64_t r5[] = {10, 12};
    CHECK(pg_segment_beats_correct_infer(r5, 2, 12, &o, &b, &n, &e) == 0);
    CHECK(n == 3 && b[0] == 0 && b[1] == 10 && b[2] == 12); /* end kept though < 9 after */
    free(b);
}

static void test_skip_long_gap(void)
{
    pg_err e = {0};
    pg_segment_opts o;
    pg_segment_opts_default(&o);
    float *audio = calloc(44100 * 10, sizeof *audio);
    pg_phrase ph[2] = {{0.0, 3.0, 0, 0}, {5.0, 9.0, 1, 1}};
    int64_t beats[] = {0, 10, 30};
    fixed fx = {beats, 3, 0};
    pg_segments s;
    CHECK(pg_segment_train(ph, 2, NULL, NULL, 0, audio, 44100 * 10, 300, &o, fixed_beats, &fx, &s,
                           &e) == 0);
    CHECK(s.n_pieces == 2 && s.n_skipped == 2 && s.n_blocks == 0);
    CHECK(s.pieces[0].skipped && strstr(s.pieces[0].reason, "beat gap of 20 frames (beat 10 to 30) exceeds 18"));
    pg_segments_free(&s);
    /* The first piece bad, the second fine: it goes on. */
    int64_t good[] = {0, 10, 20};
    fixed fg = {good, 3, 0};
    CHECK(pg_segment_train(ph, 2, NULL, NULL, 0, audio, 44100 * 10, 300, &o, fixed_beats, &fg, &s,
                           &e) == 0);
    CHECK(s.n_skipped == 0 && s.n_blocks == 4);
    CHECK(s.blocks[2].piece == 1 && s.blocks[2].start_frame == 150 && s.blocks[2].end_frame == 160);
    pg_segments_free(&s);
    /* A piece past the end of the audio: clipped, no tracker call. */
    pg_phrase late[1] = {{20.0, 21.0, 0, 0}};
    fixed fz = {good, 3, 0};
    CHECK(pg_segment_train(late, 1, NULL, NULL, 0, audio, 44100 * 10, 300, &o, fixed_beats, &fz,
                           &s, &e) == 0);
    CHECK(fz.calls == 0 && s.n_pieces == 1 && s.pieces[0].start_frame == 300 && s.n_blocks == 0);
    /* ... and said so: skipped with the reason, not ok with tempo 0 */
    CHECK(s.n_skipped == 1 && s.pieces[0].skipped);
    CHECK_MSG(strcmp(s.pieces[0].reason, "no audio: the piece starts at sample 882000, the audio ends at "
                                         "sample 441000") == 0, "reason '%s'", s.pieces[0].reason);
    pg_segments_free(&s);
    /* A phrase running past the end of the audio: numpy-style clipping. */
    pg_phrase over[1] = {{9.0, 12.0, 0, 0}};
    fixed fo = {good, 3, 0};
    CHECK(pg_segment_train(over, 1, NULL, NULL, 0, audio, 44100 * 10, 300, &o, fixed_beats, &fo,
                           &s, &e) == 0);
    CHECK(fo.calls == 1 && s.n_pieces == 1 && s.pieces[0].start_frame == 270 &&
          s.pieces[0].end_frame == 300 && s.pieces[0].end_sample == 529200);
    pg_segments_free(&s);
    /* A bad interval is an error. */
    memset(&s, 0, sizeof s);
    CHECK(pg_segments_add_piece(&s, PG_SEG_TRAIN, 0, 10, 5, audio, 10, 1, &o, fixed_beats, &fz,
                                &e) == -1 && strstr(e.msg, "is not a sample interval"));
    pg_segments_free(&s);
    free(audio);
}

static void check_cover(const pg_segments *s, int64_t frames, const char *what)
{
    int64_t next = 0;
    int ok = 1, len_ok = 1;
    for (size_t i = 0; i < s->n_blocks; i++) {
        if (s->blocks[i].start_frame != next)
            ok = 0;
        int64_t len = s->blocks[i].end_frame - s->blocks[i].start_frame;
        if (len < 1 || len > 18)
            len_ok = 0;
        next = s->blocks[i].end_frame;
    }
    CHECK_MSG(ok && next == frames, "%s: blocks do not cover [0, %lld) once (end %lld)", what,
              (long long)frames, (long long)next);
    CHECK_MSG(len_ok, "%s: a block outside 1..18 frames", what);
}

static void test_infer(void)
{
    pg_err e = {0};
    pg_segment_opts o;
    pg_segment_opts_default(&o);
    parity_data d;
    CHECK(load_parity(&d) == 0);
    /* The parity clip as both roles, live beats. */
    pg_segments s;
    CHECK(pg_segment_infer(d.ph, d.nph, d.audio.samples, d.audio.n, d.audio.samples, d.audio.n,
                           600, &o, live_beats, NULL, &s, &e) == 0);
    check_cover(&s, 600, "parity clip");
    /* Phrase 0 starts at 0: main agent first, then alternating. */
    CHECK(s.n_pieces == 12 && s.pieces[0].speaker == PG_SPEAKER_SELF &&
          s.pieces[1].speaker == PG_SPEAKER_OTHER && s.pieces[0].end_sample == 63945 &&
          s.pieces[1].start_sample == 63945 && s.pieces[1].end_sample == 105840);
    CHECK(s.pieces[11].speaker == PG_SPEAKER_OTHER && s.pieces[11].end_sample == 882000);
    pg_segments_free(&s);
    /* Fewer frames: the last phrase (ends 19.89 s) is dropped. */
    CHECK(pg_segment_infer(d.ph, d.nph, d.audio.samples, d.audio.n, d.audio.samples, d.audio.n,
                           590, &o, live_beats, NULL, &s, &e) == 0);
    check_cover(&s, 590, "590 frames");
    CHECK(s.n_pieces == 10 && s.pieces[9].start_sample == 721476);
    pg_segments_free(&s);
    /* No phrases: one interlocutor interval; a phrase not at 0 starts with a gap. */
    int64_t none[1] = {0};
    fixed fx = {none, 0, 0};
    CHECK(pg_segment_infer(NULL, 0, d.audio.samples, d.audio.n, d.audio.samples, d.audio.n, 100,
                           &o, fixed_beats, &fx, &s, &e) == 0);
    check_cover(&s, 100, "no phrases");
    CHECK(s.n_pieces == 1 && s.pieces[0].speaker == PG_SPEAKER_OTHER);
    pg_segments_free(&s);
    pg_phrase late[1] = {{1.0, 2.0, 0, 0}};
    CHECK(pg_segment_infer(late, 1, d.audio.samples, d.audio.n, d.audio.samples, d.audio.n, 100,
                           &o, fixed_beats, &fx, &s, &e) == 0);
    check_cover(&s, 100, "one phrase");
    CHECK(s.n_pieces == 3 && s.pieces[0].speaker == PG_SPEAKER_OTHER &&
          s.pieces[1].speaker == PG_SPEAKER_SELF && s.pieces[1].start_frame == 30);
    pg_segments_free(&s);
    /* Audio shorter than the motion: error. */
    CHECK(pg_segment_infer(late, 1, d.audio.samples, 1000, d.audio.samples, d.audio.n, 100, &o,
                           fixed_beats, &fx, &s, &e) == -1 && strstr(e.msg, "is shorter than"));
    free_parity(&d);
}

int main(void)
{
    test_parity(0);
    test_parity(1);
    test_cuts();
    test_beat_corrections();
    test_skip_long_gap();
    test_infer();
    return check_report("test_segment");
}
