/* test_gendata: the built-in synthetic dataset (pg_synth_*): the embedded
 * skeleton, the timeline's invariants, the audio and motion rules on
 * hand-made timelines (exact values), and a written dataset: layout and
 * naming, metadata, parsing with the project's readers, sample/frame
 * counts, transcript times, vector coverage, determinism, and the
 * speech-motion dependence that training tests rely on. */
#include "check.h"
#include "motion/pg_bvh.h"
#include "util/pg_file.h"
#include "motion/pg_fk.h"
#include "motion/pg_genea_skeleton.h"
#include "dataset/pg_metadata.h"
#include "synth/pg_synth_audio.h"
#include "synth/pg_synth_dataset.h"
#include "synth/pg_synth_motion.h"
#include "synth/pg_synth_rng.h"
#include "synth/pg_synth_text.h"
#include "synth/pg_synth_timeline.h"
#include "synth/pg_synth_vocab.h"
#include "text/pg_token.h"
#include "text/pg_tsv.h"
#include "text/pg_vocab.h"

#include <math.h>
#include <sndfile.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static double corr(const double *x, const double *y, size_t n)
{
    double mx = 0, my = 0;
    for (size_t i = 0; i < n; i++) {
        mx += x[i];
        my += y[i];
    }
    mx /= (double)n;
    my /= (double)n;
    double sxy = 0, sxx = 0, syy = 0;
    for (size_t i = 0; i < n; i++) {
        sxy += (x[i] - mx) * (y[i] - my);
        sxx += (x[i] - mx) * (x[i] - mx);
        syy += (y[i] - my) * (y[i] - my);
    }
    return sxy / sqrt(sxx * syy + 1e-300);
}

static long colof(const pg_bvh *b, const char *joint, enum pg_channel ch)
{
    long j = pg_bvh_find(b, joint);
    if (j < 0)
        return -1;
    for (int k = 0; k < b->joints[j].nchannels; k++)
        if (b->joints[j].channels[k] == ch)
            return (long)(b->joints[j].chan_offset + (size_t)k);
    return -1;
}

static double val(const pg_bvh *b, size_t f, long c)
{
    return b->motion[f * b->nchannels + (size_t)c];
}

static size_t frame_at(double t)
{
    return (size_t)lround(t * PG_SYNTH_FPS);
}

/* ---- the embedded skeleton ---- */

static void test_skeleton(void)
{
    pg_file f;
    pg_err e = {0};
    CHECK(pg_file_read(&f, check_data("samples/genea2023_skeleton.bvh"), 1 << 20, &e) == 0);
    CHECK(f.size == pg_genea_skeleton_bvh_len);
    CHECK(f.size == pg_genea_skeleton_bvh_len && memcmp(f.data, pg_genea_skeleton_bvh, f.size) == 0);
    pg_file_free(&f);

    pg_bvh b;
    CHECK(pg_synth_motion_skeleton(&b, &e) == 0);
    size_t joints = 0, ends = 0;
    int all6 = 1;
    for (size_t j = 0; j < b.njoints; j++) {
        if (b.joints[j].is_end_site) {
            ends++;
            continue;
        }
        joints++;
        all6 &= b.joints[j].nchannels == 6 && strcmp(b.joints[j].rot_order, "ZXY") == 0;
    }
    CHECK(joints == 83);
    CHECK(ends == 27);
    CHECK(all6);
    CHECK(b.nchannels == 83 * 6);
    CHECK_NEAR(b.frame_time, 0.0333333, 1e-12);
    CHECK(strcmp(b.joints[0].name, "body_world") == 0);
    pg_bvh_free(&b);
}

/* ---- small pieces ---- */

static void test_rng_and_shapes(void)
{
    pg_synth_rng a, b;
    pg_synth_rng_seed(&a, 42);
    pg_synth_rng_seed(&b, 42);
    int same = 1;
    for (int i = 0; i < 100; i++)
        same &= pg_synth_rng_u64(&a) == pg_synth_rng_u64(&b);
    CHECK(same);
    pg_synth_rng_derive(&a, 1, 2, 3);
    pg_synth_rng_derive(&b, 1, 2, 4);
    CHECK(pg_synth_rng_u64(&a) != pg_synth_rng_u64(&b));
    double s = 0, ss = 0;
    uint32_t lo = 10, hi = 0;
    for (int i = 0; i < 20000; i++) {
        double x = pg_synth_rng_normal(&a);
        s += x;
        ss += x * x;
        uint32_t k = pg_synth_rng_below(&a, 10);
        lo = k < lo ? k : lo;
        hi = k > hi ? k : hi;
    }
    CHECK_NEAR(s / 20000, 0.0, 0.05);
    CHECK_NEAR(ss / 20000, 1.0, 0.05);
    CHECK(lo == 0 && hi == 9);

    CHECK_NEAR(pg_synth_motion_bump(0), 1.0, 0);
    CHECK_NEAR(pg_synth_motion_bump(1), 0.0, 0);
    CHECK_NEAR(pg_synth_motion_bump(-1.5), 0.0, 0);
    CHECK_NEAR(pg_synth_motion_bump(0.5), 0.421875, 1e-15);
    /* C2 at the edge: value, slope and curvature go to 0. */
    double h = 1e-4, u = 1 - h;
    CHECK(pg_synth_motion_bump(u) < 1e-10);
    CHECK(fabs((pg_synth_motion_bump(u) - pg_synth_motion_bump(u - h)) / h) < 1e-6);
    CHECK_NEAR(pg_synth_motion_smoothstep(0.5), 0.5, 1e-15);
    CHECK_NEAR(pg_synth_motion_smoothstep(-1), 0.0, 0);
    CHECK_NEAR(pg_synth_motion_smoothstep(2), 1.0, 0);
}

static void test_vocab_and_tokens(void)
{
    pg_synth_vocab v;
    pg_err e = {0};
    CHECK(pg_synth_vocab_init(&v, &e) == 0);
    CHECK(v.n >= 300 && v.n <= 600);
    int contiguous = 1, apostrophes = 0, multi = 0, sylok = 1;
    for (size_t i = 0; i < v.n; i++) {
        int k = v.words[i].kind;
        contiguous &= i >= v.kind_first[k] && i < v.kind_first[k] + v.kind_n[k];
        apostrophes += strchr(v.words[i].text, '\'') != NULL;
        multi += strchr(v.words[i].text, ' ') != NULL;
        sylok &= v.words[i].nsyl >= 1 && v.words[i].nsyl <= 4 && v.words[i].stress < v.words[i].nsyl;
    }
    CHECK(contiguous);
    CHECK(apostrophes >= 10);
    CHECK(multi >= 5);
    CHECK(sylok);
    for (int k = 0; k < PG_SYNTH_NKINDS; k++)
        CHECK(v.kind_n[k] > 0);

    /* The SPEC §4 token, and agreement with the pipeline's tokeniser. */
    static const char *const cases[][2] = {
        {"Yeah,", "yeah"}, {"um.", "um"},   {"right?", "right"}, {"don't", "don"},
        {"It's", "it"},    {"I'm.", "i"},   {"it is", "it is"},  {"they're", "they're"},
        {"ok", "ok"},      {"I", "i"},      {"a.", "a"},         {"Uh-huh.", "uh-huh"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char tok[64];
        pg_synth_text_token(cases[i][0], tok, sizeof tok);
        CHECK_MSG(strcmp(tok, cases[i][1]) == 0, "token(%s) = %s, want %s", cases[i][0], tok,
                  cases[i][1]);
        char *ref = pg_token_new(cases[i][0], strlen(cases[i][0]), &e);
        CHECK_MSG(ref && strcmp(ref, tok) == 0, "pg_token_new(%s) = %s, synth %s", cases[i][0],
                  ref ? ref : "(null)", tok);
        free(ref);
    }
    pg_synth_vocab_free(&v);
}

/* ---- timeline invariants over many sessions ---- */

static void test_timeline(void)
{
    pg_synth_vocab v;
    pg_err e = {0};
    CHECK(pg_synth_vocab_init(&v, &e) == 0);
    int sorted = 1, inside = 1, monotone = 1, syl_ok = 1, pauses_ok = 1, text_ok = 1;
    int alternate = 1;
    size_t long_pauses = 0, backchannels = 0, questions = 0, turns = 0, overlaps = 0;
    size_t both_speak = 0;
    double syl_time = 0, nsyl = 0;
    for (size_t sess = 0; sess < 12; sess++) {
        pg_synth_timeline tl;
        CHECK(pg_synth_dataset_session_make(&tl, &v, 7, 0, sess, 900, &e) == 0);
        CHECK(tl.samples == 900 * 1470);
        CHECK(tl.nphrases > 4);
        double last_end[2] = {-1, -1};
        for (size_t p = 0; p < tl.nphrases; p++) {
            const pg_synth_phrase *ph = &tl.phrases[p];
            if (p > 0)
                sorted &= tl.phrases[p - 1].start <= ph->start;
            inside &= ph->start >= 0 && ph->end <= tl.seconds;
            if (last_end[ph->role] >= 0) {
                double pause = ph->start - last_end[ph->role];
                pauses_ok &= pause >= 0.2 - 1e-9;
                long_pauses += pause > 0.5;
            }
            last_end[ph->role] = ph->end;
            backchannels += ph->backchannel;
            questions += ph->question;
            both_speak += pg_synth_timeline_speaking(&tl, 1 - ph->role, ph->start, ph->end);
            double prev = -1;
            for (size_t w = ph->first_word; w < ph->first_word + ph->nwords; w++) {
                const pg_synth_word *wd = &tl.words[w];
                monotone &= wd->start >= prev && wd->end > wd->start && wd->phrase == p;
                prev = wd->end;
                text_ok &= strlen(wd->text) > 0;
                const pg_synth_syllable *y0 = &tl.syls[wd->first_syl];
                const pg_synth_syllable *yl = &tl.syls[wd->first_syl + wd->nsyl - 1];
                syl_ok &= fabs(y0->start - wd->start) < 1e-12 && fabs(yl->end - wd->end) < 1e-12;
                for (size_t s = wd->first_syl; s < wd->first_syl + wd->nsyl; s++) {
                    const pg_synth_syllable *y = &tl.syls[s];
                    syl_ok &= y->start <= y->vowel_start && y->vowel_start < y->peak &&
                              y->peak < y->end && y->word == w && y->loud > 0 && y->loud <= 1 &&
                              y->f0 > 80 && y->f0 < 330;
                    syl_time += y->end - y->start;
                    nsyl += 1;
                }
            }
            /* Phrase-final punctuation. */
            const char *lt = tl.words[ph->first_word + ph->nwords - 1].text;
            char lc = lt[strlen(lt) - 1];
            text_ok &= lc == '.' || lc == ',' || lc == '?';
            if (ph->question)
                text_ok &= lc == '?';
        }
        for (size_t i = 0; i < tl.nturns; i++) {
            if (i > 0) {
                alternate &= tl.turns[i].role != tl.turns[i - 1].role;
                overlaps += tl.turns[i].start < tl.turns[i - 1].end;
            }
            turns++;
        }
        pg_synth_timeline_free(&tl);
    }
    CHECK(sorted);
    CHECK(inside);
    CHECK(monotone);
    CHECK(syl_ok);
    CHECK(pauses_ok);
    CHECK(text_ok);
    CHECK(alternate);
    CHECK(long_pauses > 10);
    CHECK(backchannels >= 3);
    CHECK(questions >= 3);
    CHECK(overlaps >= 1 && overlaps * 5 < turns);
    double rate = nsyl / syl_time;
    CHECK_MSG(rate > 4.0 && rate < 6.0, "speaking rate %.2f syllables/s", rate);
    printf("timeline: %zu turns, %zu overlapping, %zu backchannels, %zu phrases with both "
           "speaking, %.2f syllables/s while voicing\n", turns, overlaps, backchannels,
           both_speak, rate);
    pg_synth_vocab_free(&v);
}

/* ---- hand-made timelines: the rules, exactly ---- */

typedef struct handmade {
    pg_synth_timeline tl;
} handmade;

/* One phrase of role 0 (right hand) with four syllables, one word each:
 * stressed at 1.0 s (loud 0.8), unstressed at 1.3 s, stressed at 2.0 s
 * (loud 0.4), unstressed at 2.3; phrase 0.5 .. 2.5 s. Then one phrase of
 * role 1 from 4.0 to 4.5 s. 8 s in all. */
static void handmade_make(handmade *h, int hands)
{
    pg_synth_timeline *tl = &h->tl;
    memset(tl, 0, sizeof *tl);
    tl->frames = 240;
    tl->samples = 240 * 1470;
    tl->seconds = 8;
    tl->seed = 99;
    tl->time_decimals = 3;
    for (int r = 0; r < 2; r++) {
        pg_synth_timeline_speaker_make(&tl->speaker[r], 5, 20 + r);
        tl->speaker[r].gesture = 1.0;
        tl->speaker[r].has_fingers = 1;
    }
    tl->nphrases = 2;
    tl->nwords = 5;
    tl->nsyls = 5;
    tl->phrases = calloc(2, sizeof *tl->phrases);
    tl->words = calloc(5, sizeof *tl->words);
    tl->syls = calloc(5, sizeof *tl->syls);
    tl->nturns = 2;
    tl->turns = calloc(2, sizeof *tl->turns);
    static const double peak[5] = {1.0, 1.3, 2.0, 2.3, 4.2};
    static const double loud[5] = {0.8, 0.3, 0.4, 0.2, 0.7};
    static const int stressed[5] = {1, 0, 1, 0, 1};
    for (int i = 0; i < 5; i++) {
        pg_synth_syllable *y = &tl->syls[i];
        y->start = i == 0 ? 0.5 : i == 4 ? 4.0 : peak[i] - 0.1;
        y->vowel_start = peak[i] - 0.05;
        y->peak = peak[i];
        y->end = i == 3 ? 2.5 : i == 4 ? 4.5 : peak[i] + 0.15;
        y->loud = loud[i];
        y->f0 = 120;
        y->stressed = stressed[i];
        y->vowel = i % PG_SYNTH_NVOWELS;
        y->word = (size_t)i;
        pg_synth_word *w = &tl->words[i];
        w->start = y->start;
        w->end = y->end;
        w->first_syl = (size_t)i;
        w->nsyl = 1;
        w->phrase = i < 4 ? 0 : 1;
        snprintf(w->text, sizeof w->text, "w%d", i);
    }
    tl->phrases[0] = (pg_synth_phrase){0, 0, 0, hands, 0.5, 2.5, 1.0, 0, 4};
    tl->phrases[1] = (pg_synth_phrase){1, 0, 0, PG_SYNTH_HANDS_LEFT, 4.0, 4.5, 1.0, 4, 1};
    tl->turns[0] = (pg_synth_turn){0, 0.5, 2.5};
    tl->turns[1] = (pg_synth_turn){1, 4.0, 4.5};
}

static void test_motion_rules(void)
{
    pg_err e = {0};
    pg_bvh skel;
    CHECK(pg_synth_motion_skeleton(&skel, &e) == 0);
    handmade h;
    handmade_make(&h, PG_SYNTH_HANDS_RIGHT);
    pg_bvh m0, m1;
    CHECK(pg_synth_motion_make(&m0, &skel, &h.tl, 0, &e) == 0);
    CHECK(pg_synth_motion_make(&m1, &skel, &h.tl, 1, &e) == 0);
    CHECK(m0.nframes == 240 && m0.nchannels == skel.nchannels);

    long rfore = colof(&m0, "b_r_forearm", PG_YROT), lfore = colof(&m0, "b_l_forearm", PG_YROT);
    long rarm = colof(&m0, "b_r_arm", PG_YROT), rwrist = colof(&m0, "b_r_wrist", PG_ZROT);
    long head = colof(&m0, "b_head", PG_XROT), neck = colof(&m0, "b_neck0", PG_XROT);
    long jaw = colof(&m0, "b_jaw", PG_XROT), tongue = colof(&m0, "b_tongue1", PG_XROT);
    long rootx = colof(&m0, "body_world", PG_XPOS), rooty = colof(&m0, "body_world", PG_YPOS);
    long rootz = colof(&m0, "body_world", PG_ZPOS), yaw = colof(&m0, "body_world", PG_YROT);
    long spine_pos = colof(&m0, "b_spine1", PG_YPOS);
    /* Right forearm flexion = 28 + 30 H + 24 g S, arm 8 + 15 H + 10 g S,
     * wrist 5 + 12 g S: H = 1 inside the phrase; the stroke S rises from
     * 0 (0.1 s before the stressed peak) through 0.5 loud (at the peak) to
     * loud (its apex, 0.1 s after), and returns to 0 0.5 s later. */
    CHECK_NEAR(val(&m0, frame_at(1.0), rfore), 28 + 30 + 24 * 0.8 * 0.5, 1e-3);
    CHECK_NEAR(val(&m0, frame_at(1.1), rfore), 28 + 30 + 24 * 0.8, 1e-3);
    CHECK_NEAR(val(&m0, frame_at(2.1), rfore), 28 + 30 + 24 * 0.4, 1e-3);
    CHECK_NEAR(val(&m0, frame_at(1.1), rarm), 8 + 15 + 10 * 0.8, 1e-3);
    CHECK_NEAR(val(&m0, frame_at(1.1), rwrist), 5 + 12 * 0.8, 1e-3);
    /* Stroke amplitude ratio = loudness ratio (2:1). */
    double a1 = val(&m0, frame_at(1.1), rfore) - 58, a2 = val(&m0, frame_at(2.1), rfore) - 58;
    CHECK_NEAR(a1 / a2, 2.0, 1e-3);
    /* The movement is fastest at the stressed peak, still at the apex. */
    double v_peak = val(&m0, frame_at(1.0) + 1, rfore) - val(&m0, frame_at(1.0) - 1, rfore);
    double v_apex = val(&m0, frame_at(1.1) + 1, rfore) - val(&m0, frame_at(1.1) - 1, rfore);
    CHECK_MSG(v_peak > 10 * fabs(v_apex) && v_peak > 5, "speed at peak %.3f, at apex %.3f",
              v_peak, v_apex);
    /* Unstressed syllables (1.3 s) make no stroke: once the first stroke
     * has returned (1.6 s) the arm is at the hold until the next one. */
    CHECK_NEAR(val(&m0, frame_at(1.7), rfore), 58, 1e-3);
    /* The left arm rests (right-hand phrase): -(28) at rest, mirror sign. */
    CHECK_NEAR(val(&m0, frame_at(1.1), colof(&m0, "b_l_forearm", PG_YROT)), -28, 1e-3);
    /* Rest before the hold (it rises from 0.5 s before the phrase). */
    CHECK_NEAR(val(&m0, 0, rfore), 28, 1e-3);
    CHECK_NEAR(val(&m0, frame_at(0.3), rfore), 28 + 30 * 0.5, 1e-3);
    /* ... and after it (it falls over 1 s after the phrase end). */
    CHECK_NEAR(val(&m0, frame_at(3.0), rfore), 28 + 30 * 0.5, 1e-3);
    CHECK_NEAR(val(&m0, frame_at(3.6), rfore), 28, 1e-3);
    /* Own phrase-end nod: centre 2.5 + 0.15 s, 7 x (0.8..1.0) degrees; the
     * last stressed syllable (2.0 s) is 0.65 s away (accent width 0.2). */
    double nod = val(&m0, frame_at(2.65), head);
    CHECK_MSG(nod >= 5.6 - 1e-3 && nod <= 7.0 + 1e-3, "own nod %.3f", nod);
    CHECK_NEAR(val(&m0, frame_at(2.65), neck), 0.4 * nod, 1e-3);
    /* Accent on the stressed syllable: 2 g loud. */
    CHECK_NEAR(val(&m0, frame_at(1.0), head), 2 * 0.8, 1e-3);
    /* Listener nod: role 0 nods 0.4 s after role 1's phrase end (4.5 s). */
    double lnod = val(&m0, frame_at(4.9), head);
    CHECK_MSG(lnod >= 3.5 - 1e-3 && lnod <= 5.0 + 1e-3, "listener nod %.3f", lnod);
    /* ... and role 1 after role 0's phrase end at 2.5 s (it is silent then). */
    double lnod1 = val(&m1, frame_at(2.9), head);
    CHECK_MSG(lnod1 >= 3.5 - 1e-3 && lnod1 <= 5.0 + 1e-3, "listener nod %.3f", lnod1);
    /* Role 1 does not gesture with its arms during role 0's phrase. */
    CHECK_NEAR(val(&m1, frame_at(1.0), colof(&m1, "b_r_forearm", PG_YROT)), 28, 1e-3);
    /* Jaw: 7 x loudness at a syllable peak (neighbours are out of reach). */
    CHECK_NEAR(val(&m0, frame_at(1.0), jaw), 7 * 0.8, 1e-3);
    CHECK_NEAR(val(&m1, frame_at(1.0), jaw), 0, 1e-3);
    /* Constant channels keep the rest values; positions keep the OFFSETs. */
    CHECK(val(&m0, 100, tongue) == skel.motion[tongue]);
    CHECK(val(&m0, 100, spine_pos) == skel.motion[spine_pos]);
    CHECK(val(&m0, 100, rooty) == 0);
    /* Root drift is small; the interlocutor stands 160 cm ahead, facing back. */
    double maxdx = 0;
    for (size_t f = 0; f < m0.nframes; f++)
        maxdx = fmax(maxdx, fabs(val(&m0, f, rootx)));
    CHECK(maxdx > 0 && maxdx <= 2.0 + 1e-3);
    CHECK_NEAR(val(&m1, 0, rootz), 160, 1.5 + 1e-3);
    CHECK_NEAR(val(&m1, 0, yaw), 180, 1e-9);
    CHECK_NEAR(val(&m0, 0, yaw), 0, 1e-9);
    /* Values carry at most 6 significant digits (as a %g file). */
    int six = 1;
    for (size_t i = 0; i < m0.nframes * m0.nchannels; i++) {
        char buf[64];
        snprintf(buf, sizeof buf, "%.6g", m0.motion[i]);
        six &= strtod(buf, NULL) == m0.motion[i];
    }
    CHECK(six);
    /* Smooth: the second difference of every channel is small. */
    double worst = 0;
    for (size_t c = 0; c < m0.nchannels; c++)
        for (size_t f = 2; f < m0.nframes; f++) {
            double d2 = val(&m0, f, (long)c) - 2 * val(&m0, f - 1, (long)c) + val(&m0, f - 2, (long)c);
            worst = fmax(worst, fabs(d2));
        }
    CHECK_MSG(worst < 5.0, "largest second difference %.3f degrees/frame^2", worst);
    pg_bvh_free(&m0);
    pg_bvh_free(&m1);

    /* Both hands: each arm gets 0.85 of the stroke. */
    pg_synth_timeline_free(&h.tl);
    handmade_make(&h, PG_SYNTH_HANDS_BOTH);
    CHECK(pg_synth_motion_make(&m0, &skel, &h.tl, 0, &e) == 0);
    CHECK_NEAR(val(&m0, frame_at(1.1), rfore), 58 + 24 * 0.85 * 0.8, 1e-3);
    CHECK_NEAR(val(&m0, frame_at(1.1), lfore), -(58 + 24 * 0.85 * 0.8), 1e-3);
    pg_bvh_free(&m0);
    pg_synth_timeline_free(&h.tl);

    /* A skeleton without the GENEA joints is refused with a message. */
    pg_bvh small;
    static const char txt[] = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation "
                              "Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\n"
                              "Frames: 1\nFrame Time: 0.0333333\n0 0 0\n";
    CHECK(pg_bvh_parse(&small, txt, sizeof txt - 1, "small", NULL, &e) == 0);
    handmade_make(&h, PG_SYNTH_HANDS_RIGHT);
    CHECK(pg_synth_motion_make(&m0, &small, &h.tl, 0, &e) == -1);
    CHECK(strstr(e.msg, "skeleton lacks joint 'body_world'") != NULL);
    pg_synth_timeline_free(&h.tl);
    pg_bvh_free(&small);
    pg_bvh_free(&skel);
}

static double rms_at(const int16_t *x, size_t n, double t, double half)
{
    long a = (long)((t - half) * PG_SYNTH_RATE), b = (long)((t + half) * PG_SYNTH_RATE);
    if (a < 0)
        a = 0;
    if (b > (long)n)
        b = (long)n;
    double s = 0;
    for (long i = a; i < b; i++)
        s += (double)x[i] * x[i];
    return b > a ? sqrt(s / (double)(b - a)) : 0;
}

static void test_audio_rules(void)
{
    pg_err e = {0};
    handmade h;
    handmade_make(&h, PG_SYNTH_HANDS_RIGHT);
    int16_t *a0 = malloc(h.tl.samples * sizeof *a0), *a1 = malloc(h.tl.samples * sizeof *a1);
    CHECK(pg_synth_audio_render(&h.tl, 0, a0, &e) == 0);
    CHECK(pg_synth_audio_render(&h.tl, 1, a1, &e) == 0);
    /* Exact zeros outside the role's own phrases, sound inside. */
    size_t p0 = (size_t)ceil(0.5 * PG_SYNTH_RATE), p1 = (size_t)floor(2.5 * PG_SYNTH_RATE);
    size_t nz_out = 0, z_in = 0;
    for (size_t i = 0; i < h.tl.samples; i++) {
        if (i < p0 || i >= p1)
            nz_out += a0[i] != 0;
        else
            z_in += a0[i] == 0;
    }
    CHECK(nz_out == 0);
    CHECK_MSG(z_in * 100 < p1 - p0, "%zu zero samples inside the phrase", z_in);
    size_t nz1 = 0;
    for (size_t i = 0; i < (size_t)(3.9 * PG_SYNTH_RATE); i++)
        nz1 += a1[i] != 0;
    CHECK(nz1 == 0); /* the listener is silent while the other speaks */
    /* Louder syllables are louder: 0.8 vs 0.3 and 0.4 vs 0.2. */
    double r1 = rms_at(a0, h.tl.samples, 1.0, 0.03), r2 = rms_at(a0, h.tl.samples, 1.3, 0.03);
    double r3 = rms_at(a0, h.tl.samples, 2.0, 0.03), r4 = rms_at(a0, h.tl.samples, 2.3, 0.03);
    CHECK_MSG(r1 > 1.5 * r2 && r3 > 1.3 * r4 && r1 > 1.3 * r3, "rms %.0f %.0f %.0f %.0f", r1, r2,
              r3, r4);
    /* Peak normalised to 0.7 x the phrase's loudest syllable. */
    int peak = 0;
    for (size_t i = 0; i < h.tl.samples; i++)
        peak = abs(a0[i]) > peak ? abs(a0[i]) : peak;
    CHECK_NEAR(peak, 0.7 * 0.8 * 32767, 2);
    /* Pitch near the 120 Hz target (autocorrelation at the loudest syllable). */
    size_t s0 = (size_t)(0.98 * PG_SYNTH_RATE);
    double best = -1;
    int lag_best = 0;
    for (int lag = 200; lag < 600; lag++) {
        double c = 0, ea = 0, eb = 0;
        for (size_t k = 0; k < 1500; k++) {
            c += (double)a0[s0 + k] * a0[s0 + k + (size_t)lag];
            ea += (double)a0[s0 + k] * a0[s0 + k];
            eb += (double)a0[s0 + k + (size_t)lag] * a0[s0 + k + (size_t)lag];
        }
        c /= sqrt(ea * eb) + 1e-9;
        if (c > best) {
            best = c;
            lag_best = lag;
        }
    }
    CHECK_MSG(fabs(PG_SYNTH_RATE / (double)lag_best - 120) < 6, "pitch %.1f Hz (r %.2f)",
              PG_SYNTH_RATE / (double)lag_best, best);
    /* Same input, same samples. */
    int16_t *again = malloc(h.tl.samples * sizeof *again);
    CHECK(pg_synth_audio_render(&h.tl, 0, again, &e) == 0);
    CHECK(memcmp(a0, again, h.tl.samples * sizeof *a0) == 0);
    free(again);
    /* Writing into a missing folder fails with the path in the message. */
    CHECK(pg_synth_audio_write("/nonexistent-dir/x.wav", a0, 10, &e) == -1);
    CHECK(strstr(e.msg, "/nonexistent-dir/x.wav.tmp: cannot create") != NULL);
    free(a0);
    free(a1);
    pg_synth_timeline_free(&h.tl);
}

/* ---- a written dataset ---- */

static int files_equal(const char *a, const char *b)
{
    pg_file fa, fb;
    pg_err e = {0};
    if (pg_file_read(&fa, a, (size_t)1 << 30, &e) != 0)
        return 0;
    if (pg_file_read(&fb, b, (size_t)1 << 30, &e) != 0) {
        pg_file_free(&fa);
        return 0;
    }
    int eq = fa.size == fb.size && memcmp(fa.data, fb.data, fa.size) == 0;
    pg_file_free(&fa);
    pg_file_free(&fb);
    return eq;
}

static void clip(char *out, size_t cap, const char *root, int split, int role, const char *kind,
                 size_t i)
{
    snprintf(out, cap, "%s/%s/%s/%s/%s_2023_v0_%03zu_%s.%s", root, pg_synth_dataset_split_names[split],
             pg_synth_dataset_role_names[role], kind, pg_synth_dataset_split_names[split], i,
             pg_synth_dataset_role_names[role], kind);
}

static int16_t *read_wav(const char *path, size_t *n, int *rate, int *channels, int *format)
{
    SF_INFO in;
    memset(&in, 0, sizeof in);
    SNDFILE *f = sf_open(path, SFM_READ, &in);
    if (!f)
        return NULL;
    int16_t *x = malloc((size_t)in.frames * in.channels * sizeof *x + 2);
    *n = (size_t)sf_read_short(f, x, in.frames * in.channels);
    sf_close(f);
    *rate = in.samplerate;
    *channels = in.channels;
    *format = in.format;
    return x;
}

typedef struct dep_stats {
    double *speed, *rms; /* own-clip frames over all clips */
    size_t n, cap;
    double nod_sum, nod_base;
    size_t nods;
} dep_stats;

static void dep_push(dep_stats *d, double speed, double rms)
{
    if (d->n == d->cap) {
        d->cap = d->cap ? d->cap * 2 : 4096;
        d->speed = realloc(d->speed, d->cap * sizeof *d->speed);
        d->rms = realloc(d->rms, d->cap * sizeof *d->rms);
    }
    d->speed[d->n] = speed;
    d->rms[d->n] = rms;
    d->n++;
}

static void test_dataset(void)
{
    const char *tmp = check_tmpdir();
    char root[1024], root2[1024], root3[1024], path[2048], path2[2048];
    snprintf(root, sizeof root, "%s/data", tmp);
    snprintf(root2, sizeof root2, "%s/data2", tmp);
    snprintf(root3, sizeof root3, "%s/data3", tmp);
    pg_err e = {0};
    pg_synth_dataset_opts o = {root, 3, {3, 1, 1}, 450, 0};
    pg_synth_dataset_stats st;
    CHECK(pg_synth_dataset_write(&o, NULL, NULL, &st, &e) == 0);
    CHECK_MSG(st.files == 5 * 6 - 1 + 3 + 1, "%zu files", st.files);
    CHECK(st.sessions == 5);

    /* Layout and naming. */
    size_t missing = 0;
    for (int s = 0; s < 3; s++)
        for (size_t i = 0; i < o.sessions[s]; i++)
            for (int r = 0; r < 2; r++)
                for (int k = 0; k < 3; k++) {
                    static const char *const kinds[3] = {"bvh", "wav", "tsv"};
                    clip(path, sizeof path, root, s, r, kinds[k], i);
                    int want = !(s == 2 && r == 0 && k == 0);
                    missing += exists(path) != want;
                }
    CHECK(missing == 0);
    snprintf(path, sizeof path, "%s/tst/main-agent/bvh", root);
    CHECK(!exists(path));
    snprintf(path, sizeof path, "%s/glove.synth.50d.txt", root);
    CHECK(exists(path));

    /* metadata.csv: the real columns, one row per session. */
    for (int s = 0; s < 3; s++) {
        snprintf(path, sizeof path, "%s/%s/metadata.csv", root, pg_synth_dataset_split_names[s]);
        pg_file f;
        CHECK(pg_file_read(&f, path, 1 << 20, &e) == 0);
        static const char header[] = "prefix,main-agent_id,main-agent_has_fingers,"
                                     "interloctr_id,interloctr_has_fingers\n";
        CHECK(f.size >= sizeof header - 1 && memcmp(f.data, header, sizeof header - 1) == 0);
        pg_file_free(&f);
        pg_metadata m;
        CHECK(pg_metadata_read(&m, path, &e) == 0);
        CHECK(m.nrows == o.sessions[s]);
        for (size_t i = 0; i < m.nrows; i++) {
            char want[32];
            snprintf(want, sizeof want, "%s_2023_v0_%03zu", pg_synth_dataset_split_names[s], i);
            CHECK(strcmp(m.rows[i].session, want) == 0);
            CHECK(m.rows[i].main_speaker && strlen(m.rows[i].main_speaker) == 2);
            CHECK(m.rows[i].interloc_speaker &&
                  strcmp(m.rows[i].main_speaker, m.rows[i].interloc_speaker) != 0);
            CHECK(m.rows[i].main_fingers >= 0 && m.rows[i].interloc_fingers >= 0);
        }
        pg_metadata_free(&m);
    }

    /* Vectors: GloVe text, 50 values per line, ~90 % of spoken tokens. */
    pg_vocab vec;
    snprintf(path, sizeof path, "%s/glove.synth.50d.txt", root);
    CHECK(pg_vocab_load(&vec, path, 0, &e) == 0);
    CHECK(vec.dim == 50);
    CHECK(vec.n > 300);
    CHECK(vec.duplicates == 0);
    CHECK(vec.header_count == 0);

    /* Per clip: parse everything, sample and frame counts, times. */
    dep_stats dep;
    memset(&dep, 0, sizeof dep);
    size_t distinct_cap = 4096, ndistinct = 0, noov = 0;
    char (*distinct)[64] = calloc(distinct_cap, 64);
    int bvh_ok = 1, wav_ok = 1, tsv_ok = 1, zeros_ok = 1, listener_zeros = 1;
    double listener_zero_frac_min = 1;
    size_t long_zero_runs = 0;
    pg_synth_vocab sv;
    CHECK(pg_synth_vocab_init(&sv, &e) == 0);
    for (int s = 0; s < 3; s++)
        for (size_t i = 0; i < o.sessions[s]; i++) {
            pg_synth_timeline tl;
            CHECK(pg_synth_dataset_session_make(&tl, &sv, o.seed, s, i, o.frames, &e) == 0);
            for (int r = 0; r < 2; r++) {
                size_t n;
                int rate, ch, fmt;
                clip(path, sizeof path, root, s, r, "wav", i);
                int16_t *x = read_wav(path, &n, &rate, &ch, &fmt);
                wav_ok &= x && rate == 44100 && ch == 1 &&
                          fmt == (SF_FORMAT_WAV | SF_FORMAT_PCM_16) && n == o.frames * 1470;
                if (!x)
                    continue;
                /* Exact-zero runs: the pauses. */
                size_t run = 0, zeros = 0;
                for (size_t k = 0; k <= n; k++) {
                    if (k < n && x[k] == 0) {
                        run++;
                        zeros++;
                    } else {
                        long_zero_runs += run >= (size_t)(0.5 * 44100);
                        run = 0;
                    }
                }
                zeros_ok &= zeros > n / 5;
                /* Listener: zeros while only the other speaks. */
                size_t lz = 0, ln = 0;
                for (size_t f = 0; f < o.frames; f++) {
                    double t = (f + 0.5) / 30.0;
                    if (!pg_synth_timeline_speaking(&tl, 1 - r, t - 0.02, t + 0.02) ||
                        pg_synth_timeline_speaking(&tl, r, t - 0.05, t + 0.05))
                        continue;
                    for (size_t k = f * 1470; k < (f + 1) * 1470; k++) {
                        lz += x[k] == 0;
                        ln++;
                    }
                }
                if (ln) {
                    double frac = (double)lz / (double)ln;
                    listener_zeros &= frac == 1.0;
                    listener_zero_frac_min = fmin(listener_zero_frac_min, frac);
                }
                /* Transcript. */
                pg_tsv t;
                clip(path, sizeof path, root, s, r, "tsv", i);
                CHECK(pg_tsv_read(&t, path, &e) == 0);
                double prev = 0;
                for (size_t k = 0; k < t.n; k++) {
                    tsv_ok &= t.rows[k].start >= prev && t.rows[k].end > t.rows[k].start &&
                              t.rows[k].end <= o.frames / 30.0 && !t.rows[k].missing;
                    prev = t.rows[k].end;
                    char tok[64];
                    pg_synth_text_token(t.rows[k].word, tok, sizeof tok);
                    int dup = 0;
                    for (size_t q = 0; q < ndistinct && !dup; q++)
                        dup = strcmp(distinct[q], tok) == 0;
                    if (!dup && ndistinct < distinct_cap) {
                        memcpy(distinct[ndistinct++], tok, 64);
                        noov += pg_vocab_find(&vec, tok, strlen(tok)) < 0;
                    }
                }
                /* The transcript matches the timeline's words. */
                size_t nw = 0;
                for (size_t p = 0; p < tl.nphrases; p++)
                    if (tl.phrases[p].role == r)
                        nw += tl.phrases[p].nwords;
                tsv_ok &= nw == t.n;
                pg_tsv_free(&t);
                /* Motion. */
                clip(path, sizeof path, root, s, r, "bvh", i);
                if (s == 2 && r == 0) {
                    free(x);
                    continue;
                }
                pg_bvh b;
                CHECK(pg_bvh_read(&b, path, NULL, &e) == 0);
                size_t nj = 0;
                for (size_t j = 0; j < b.njoints; j++)
                    nj += !b.joints[j].is_end_site;
                bvh_ok &= nj == 83 && b.nframes == o.frames && b.nchannels == 498 &&
                          fabs(b.frame_time - 0.0333333) < 1e-12;
                /* File content equals the in-memory generator. */
                pg_bvh skel, mem;
                CHECK(pg_synth_motion_skeleton(&skel, &e) == 0);
                CHECK(pg_synth_motion_make(&mem, &skel, &tl, r, &e) == 0);
                bvh_ok &= memcmp(mem.motion, b.motion, b.nframes * b.nchannels * sizeof(double)) == 0;
                pg_bvh_free(&mem);
                pg_bvh_free(&skel);
                /* Dependence: wrist speed vs audio RMS, own clip. */
                size_t idx[2] = {(size_t)pg_bvh_find(&b, "b_r_wrist"),
                                 (size_t)pg_bvh_find(&b, "b_l_wrist")};
                double *pos = malloc(b.nframes * 6 * sizeof *pos);
                CHECK(pg_fk_positions(&b, idx, 2, pos, &e) == 0);
                for (size_t f = 1; f < b.nframes; f++) {
                    double sp = 0;
                    for (int w = 0; w < 2; w++) {
                        double dx = pos[(f * 2 + w) * 3] - pos[((f - 1) * 2 + w) * 3];
                        double dy = pos[(f * 2 + w) * 3 + 1] - pos[((f - 1) * 2 + w) * 3 + 1];
                        double dz = pos[(f * 2 + w) * 3 + 2] - pos[((f - 1) * 2 + w) * 3 + 2];
                        sp += sqrt(dx * dx + dy * dy + dz * dz);
                    }
                    double ss = 0;
                    for (size_t k = f * 1470; k < (f + 1) * 1470; k++)
                        ss += (double)x[k] * x[k];
                    dep_push(&dep, sp, sqrt(ss / 1470) / 32768.0);
                }
                free(pos);
                /* Listener nods: head X 0.4 s after the other's phrase ends. */
                long hx = colof(&b, "b_head", PG_XROT);
                for (size_t p = 0; p < tl.nphrases; p++) {
                    const pg_synth_phrase *ph = &tl.phrases[p];
                    if (ph->role == r || ph->backchannel ||
                        pg_synth_timeline_speaking(&tl, r, ph->end - 0.6, ph->end + 0.75))
                        continue;
                    size_t fa = frame_at(ph->end + 0.4), fb = frame_at(ph->end - 0.3);
                    if (fa >= b.nframes)
                        continue;
                    dep.nod_sum += val(&b, fa, hx);
                    dep.nod_base += val(&b, fb, hx);
                    dep.nods++;
                }
                pg_bvh_free(&b);
                free(x);
            }
            pg_synth_timeline_free(&tl);
        }
    CHECK(wav_ok);
    CHECK(bvh_ok);
    CHECK(tsv_ok);
    CHECK(zeros_ok);
    CHECK(long_zero_runs >= 5);
    CHECK_MSG(listener_zeros, "listener audio not all zeros: min fraction %.4f",
              listener_zero_frac_min);
    double oov = (double)noov / (double)ndistinct;
    CHECK_MSG(noov >= 3 && oov > 0.03 && oov < 0.2, "%zu of %zu tokens OOV", noov, ndistinct);
    double c = corr(dep.speed, dep.rms, dep.n);
    CHECK_MSG(c > 0.3, "corr(wrist speed, audio RMS) = %.3f", c);
    double nod = dep.nods ? (dep.nod_sum - dep.nod_base) / (double)dep.nods : 0;
    CHECK_MSG(dep.nods >= 5 && nod > 2.0, "listener nod %.2f deg over %zu events", nod, dep.nods);
    printf("dataset: corr(wrist speed, audio RMS per frame) = %.3f over %zu frames; listener head "
           "X +%.2f deg 0.4 s after the other's phrase end (%zu events); %zu/%zu tokens OOV\n",
           c, dep.n, nod, dep.nods, noov, ndistinct);
    free(dep.speed);
    free(dep.rms);
    free(distinct);
    pg_vocab_free(&vec);

    /* Determinism: same options, identical bytes; another seed differs. */
    pg_synth_dataset_opts o2 = o;
    o2.out = root2;
    CHECK(pg_synth_dataset_write(&o2, NULL, NULL, &st, &e) == 0);
    int same = 1;
    for (int s = 0; s < 3; s++) {
        snprintf(path, sizeof path, "%s/%s/metadata.csv", root, pg_synth_dataset_split_names[s]);
        snprintf(path2, sizeof path2, "%s/%s/metadata.csv", root2, pg_synth_dataset_split_names[s]);
        same &= files_equal(path, path2);
        for (size_t i = 0; i < o.sessions[s]; i++)
            for (int r = 0; r < 2; r++)
                for (int k = 0; k < 3; k++) {
                    static const char *const kinds[3] = {"bvh", "wav", "tsv"};
                    if (s == 2 && r == 0 && k == 0)
                        continue;
                    clip(path, sizeof path, root, s, r, kinds[k], i);
                    clip(path2, sizeof path2, root2, s, r, kinds[k], i);
                    same &= files_equal(path, path2);
                }
    }
    CHECK(same);
    pg_synth_dataset_opts o3 = o;
    o3.out = root3;
    o3.seed = 4;
    o3.sessions[0] = 1;
    o3.sessions[1] = o3.sessions[2] = 0;
    CHECK(pg_synth_dataset_write(&o3, NULL, NULL, &st, &e) == 0);
    int differ = 1;
    for (int k = 0; k < 3; k++) {
        static const char *const kinds[3] = {"bvh", "wav", "tsv"};
        clip(path, sizeof path, root, 0, 0, kinds[k], 0);
        clip(path2, sizeof path2, root3, 0, 0, kinds[k], 0);
        differ &= !files_equal(path, path2);
    }
    CHECK(differ);

    /* A session does not depend on how many sessions the split has. */
    pg_synth_dataset_opts o4 = o;
    o4.out = root3;
    o4.seed = 3;
    o4.sessions[0] = 1;
    o4.force = 1;
    CHECK(pg_synth_dataset_write(&o4, NULL, NULL, &st, &e) == 0);
    clip(path, sizeof path, root, 0, 1, "wav", 0);
    clip(path2, sizeof path2, root3, 0, 1, "wav", 0);
    CHECK(files_equal(path, path2));

    /* Refusals and --force. */
    o2.force = 0;
    CHECK(pg_synth_dataset_write(&o2, NULL, NULL, &st, &e) == -1);
    CHECK(strstr(e.msg, "folder is not empty (use --force") != NULL);
    o2.force = 1;
    o2.sessions[0] = 1;
    CHECK(pg_synth_dataset_write(&o2, NULL, NULL, &st, &e) == 0);
    CHECK_MSG(st.removed == 2 * 3 * 2, "removed %zu", st.removed);
    clip(path, sizeof path, root2, 0, 0, "bvh", 1);
    CHECK(!exists(path));
    clip(path, sizeof path, root2, 0, 0, "bvh", 0);
    CHECK(exists(path));
    snprintf(path, sizeof path, "%s/trn/keep.txt", root2);
    FILE *keep = fopen(path, "w");
    if (keep)
        fclose(keep);
    CHECK(pg_synth_dataset_write(&o2, NULL, NULL, &st, &e) == 0);
    CHECK(exists(path)); /* other files are left alone */
    o2.frames = 10;
    CHECK(pg_synth_dataset_write(&o2, NULL, NULL, &st, &e) == -1);
    CHECK(strstr(e.msg, "at least 30 frames") != NULL);
    o2.frames = 90;
    o2.sessions[1] = 1000;
    CHECK(pg_synth_dataset_write(&o2, NULL, NULL, &st, &e) == -1);
    CHECK(strstr(e.msg, "val: 1000 sessions is more than") != NULL);
    o2.sessions[1] = 1;
    snprintf(path, sizeof path, "%s/trn/keep.txt", root2);
    o2.out = path;
    CHECK(pg_synth_dataset_write(&o2, NULL, NULL, &st, &e) == -1);
    CHECK(strstr(e.msg, "keep.txt: exists and is not a folder") != NULL);
    o2.out = "";
    CHECK(pg_synth_dataset_write(&o2, NULL, NULL, &st, &e) == -1);
    CHECK(strstr(e.msg, "no output folder given") != NULL);
    pg_synth_vocab_free(&sv);
}

int main(void)
{
    test_skeleton();
    test_rng_and_shapes();
    test_vocab_and_tokens();
    test_timeline();
    test_motion_rules();
    test_audio_rules();
    test_dataset();
    return check_report("test_gendata");
}
