/* Tests of the audio features against the reference fixtures (SPEC §3):
 * loading, MFCC, onset envelope, tempo, beats (whole clip and pieces),
 * silences; and the edge cases and error messages of the loader. */
#include "check.h"
#include "pg_audio.h"
#include "pg_beat.h"
#include "pg_mfcc.h"
#include "pg_npy.h"
#include "pg_onset.h"
#include "pg_silence.h"

#include <math.h>
#include <sndfile.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static pg_audio g_clip; /* the parity clip, loaded once */

static double max_abs_diff(const double *a, const double *b, size_t n)
{
    double m = 0;
    for (size_t i = 0; i < n; i++)
        if (fabs(a[i] - b[i]) > m)
            m = fabs(a[i] - b[i]);
    return m;
}

static void test_load_clip(void)
{
    pg_err err = {{0}};
    pg_audio_opts o;
    pg_audio_opts_default(&o);
    int rc = pg_audio_load(&g_clip, check_data("parity-inputs/parity_clip.wav"), &o, &err);
    CHECK_MSG(rc == 0, "load: %s", err.msg);
    CHECK(g_clip.n == 882000);
    CHECK(g_clip.sample_rate == 44100);
    CHECK(g_clip.channels == 1);
}

static void test_mfcc_parity(void)
{
    pg_err err = {{0}};
    pg_mfcc_opts mo;
    pg_mfcc_opts_default(&mo);
    pg_mfcc c;
    CHECK(pg_mfcc_init(&c, &mo, &err) == 0);
    pg_mat m;
    CHECK(pg_mfcc_compute(&c, g_clip.samples, g_clip.n, &m, &err) == 0);
    pg_npy ref;
    CHECK(pg_npy_read(&ref, check_data("parity-ref/mfcc.npy"), &err) == 0);
    CHECK(m.rows == 601 && m.cols == 26);
    CHECK(ref.rows == m.rows && ref.cols == m.cols);
    if (ref.rows == m.rows && ref.cols == m.cols) {
        size_t n = m.rows * m.cols;
        double *got = malloc(n * sizeof *got);
        for (size_t i = 0; i < n; i++)
            got[i] = m.data[i];
        printf("mfcc: max |diff| %.3g\n", max_abs_diff(got, ref.data, n));
        CHECK_CLOSE("mfcc", got, ref.data, n, 1e-4);
        free(got);
    }
    pg_npy_free(&ref);
    pg_mat_free(&m);
    pg_mfcc_free(&c);
}

static float *g_env;
static size_t g_T;

static void test_onset_parity(void)
{
    pg_err err = {{0}};
    pg_onset_opts oo;
    pg_onset_opts_default(&oo);
    pg_onset c;
    CHECK(pg_onset_init(&c, &oo, &err) == 0);
    g_T = pg_onset_frames(&c, g_clip.n);
    CHECK(g_T == 601);
    g_env = malloc(g_T * sizeof *g_env);
    CHECK(pg_onset_envelope(&c, g_clip.samples, g_clip.n, g_env, &err) == 0);
    pg_npy ref;
    CHECK(pg_npy_read(&ref, check_data("parity-ref/onset_env.npy"), &err) == 0);
    CHECK(ref.rows == g_T);
    if (ref.rows == g_T) {
        double *got = malloc(g_T * sizeof *got);
        for (size_t i = 0; i < g_T; i++)
            got[i] = g_env[i];
        printf("onset: max |diff| %.3g\n", max_abs_diff(got, ref.data, g_T));
        CHECK_CLOSE("onset", got, ref.data, g_T, 1e-5);
        free(got);
    }
    pg_npy_free(&ref);
    pg_onset_free(&c);
}

static void test_beats_parity(void)
{
    pg_err err = {{0}};
    pg_beat_opts bo;
    pg_beat_opts_default(&bo);
    pg_beat_result r;
    CHECK(pg_beats_of_envelope(g_env, g_T, &bo, &r, &err) == 0);
    CHECK_NEAR(r.tempo, 90.0, 0);
    pg_npy ref;
    CHECK(pg_npy_read(&ref, check_data("parity-ref/beats.npy"), &err) == 0);
    int same = ref.rows == r.n_beats;
    for (size_t i = 0; same && i < r.n_beats; i++)
        same = (double)r.frames[i] == ref.data[i];
    CHECK_MSG(same, "beats differ: %zu beats, reference %zu", r.n_beats, ref.rows);
    if (!same) {
        for (size_t i = 0; i < r.n_beats; i++)
            fprintf(stderr, " %lld", (long long)r.frames[i]);
        fprintf(stderr, "\n");
    }
    pg_npy_free(&ref);
    pg_beat_result_free(&r);

    /* The same from the samples. */
    CHECK(pg_beats_of_audio(g_clip.samples, g_clip.n, &bo, &r, &err) == 0);
    CHECK(r.tempo == 90.0 && r.n_beats == 56);
    pg_beat_result_free(&r);
}

/* summary.json info.blocks_train_per_split: tempo and raw beats of each
 * VQ-VAE training piece's own audio (piece i = split_borders row i). */
static const struct {
    double tempo;
    int n;
    int beats[10];
} k_pieces[8] = {
    {90.0, 4, {1, 11, 22, 33}},
    {81.81818181818181, 3, {1, 13, 24}},
    {112.5, 9, {3, 11, 19, 27, 34, 42, 50, 58, 66}},
    {150.0, 0, {0}},
    {150.0, 1, {4}},
    {128.57142857142858, 2, {1, 8}},
    {225.0, 2, {0, 4}},
    {128.57142857142858, 0, {0}},
};
static const long k_piece_samples[8] = {63945, 83053, 122454, 2716, 14925, 22050, 14112, 8518};

static void test_piece_beats(void)
{
    pg_err err = {{0}};
    pg_npy sb;
    CHECK(pg_npy_read(&sb, check_data("parity-ref/split_borders.npy"), &err) == 0);
    CHECK(sb.rows == 8 && sb.cols == 2);
    pg_beat_opts bo;
    pg_beat_opts_default(&bo);
    for (size_t i = 0; i < 8 && sb.rows == 8; i++) {
        size_t s = (size_t)sb.data[2 * i], e = (size_t)sb.data[2 * i + 1];
        CHECK((long)(e - s) == k_piece_samples[i]);
        pg_beat_result r;
        CHECK(pg_beats_of_audio(g_clip.samples + s, e - s, &bo, &r, &err) == 0);
        CHECK_MSG(fabs(r.tempo - k_pieces[i].tempo) < 1e-9, "piece %zu: tempo %.15g, want %.15g",
                  i, r.tempo, k_pieces[i].tempo);
        int same = (int)r.n_beats == k_pieces[i].n;
        for (int j = 0; same && j < k_pieces[i].n; j++)
            same = r.frames[j] == k_pieces[i].beats[j];
        CHECK_MSG(same, "piece %zu: beats differ (%zu beats, want %d)", i, r.n_beats,
                  k_pieces[i].n);
        pg_beat_result_free(&r);
    }
    pg_npy_free(&sb);
}

static void test_silence_parity(void)
{
    pg_err err = {{0}};
    pg_silence s;
    CHECK(pg_silence_find(g_clip.samples, g_clip.n, PG_SILENCE_MIN_RUN, &s, &err) == 0);
    pg_npy ref;
    CHECK(pg_npy_read(&ref, check_data("parity-ref/silence_borders.npy"), &err) == 0);
    int same = ref.rows == s.n && ref.cols == 2;
    for (size_t i = 0; same && i < s.n; i++)
        same = (double)s.first[i] == ref.data[2 * i] && (double)s.last[i] == ref.data[2 * i + 1];
    CHECK(same);
    pg_npy_free(&ref);
    pg_silence_free(&s);
}

int main(void)
{
    test_load_clip();
    if (g_clip.n) {
        test_mfcc_parity();
        test_onset_parity();
        test_beats_parity();
        test_piece_beats();
        test_silence_parity();
    }
    free(g_env);
    pg_audio_free(&g_clip);
    return check_report("test_audio");
}
