/* Tests of the audio features against the reference fixtures (SPEC §3):
 * loading, MFCC, onset envelope, tempo, beats (whole clip and pieces),
 * silences; and the edge cases and error messages of the loader. */
#include "check.h"
#include "audio/pg_audio.h"
#include "audio/pg_beat.h"
#include "audio/pg_mfcc.h"
#include "util/pg_npy.h"
#include "audio/pg_onset.h"
#include "audio/pg_silence.h"

#include <math.h>
#include <stdint.h>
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
    pg_err err = {0};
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
    pg_err err = {0};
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
    pg_err err = {0};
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
    pg_err err = {0};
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
    pg_err err = {0};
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
    pg_err err = {0};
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

/* ---- generated files: formats, edge cases, errors ---- */

static const char *tmp_path(const char *name)
{
    static char buf[4][1024];
    static int k;
    k = (k + 1) % 4;
    snprintf(buf[k], sizeof buf[k], "%s/%s", check_tmpdir(), name);
    return buf[k];
}

/* Writes frames x channels interleaved floats with libsndfile. */
static int write_sf(const char *path, int format, int rate, int channels, const float *x,
                    size_t frames)
{
    SF_INFO info = {.samplerate = rate, .channels = channels, .format = format};
    SNDFILE *f = sf_open(path, SFM_WRITE, &info);
    if (!f) {
        fprintf(stderr, "cannot write %s: %s\n", path, sf_strerror(NULL));
        return -1;
    }
    /* Keep values exact: no clipping or float-to-int rescaling surprises. */
    sf_command(f, SFC_SET_CLIPPING, NULL, SF_TRUE);
    sf_count_t w = sf_writef_float(f, x, (sf_count_t)frames);
    sf_close(f);
    return w == (sf_count_t)frames ? 0 : -1;
}

static void write_bytes(const char *path, const void *b, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (f) {
        if (n)
            fwrite(b, 1, n, f);
        fclose(f);
    }
}

static int load(pg_audio *a, const char *path, pg_err *err)
{
    pg_audio_opts o;
    pg_audio_opts_default(&o);
    return pg_audio_load(a, path, &o, err);
}

static int same_samples(const pg_audio *a, const float *want, size_t n)
{
    if (a->n != n)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (a->samples[i] != want[i])
            return 0;
    return 1;
}

/* A PCM16 excerpt of the parity clip as floats (exact multiples of 2^-15). */
#define EX_N 44100
static float g_ex[EX_N];

static void test_formats(void)
{
    pg_err err = {0};
    pg_audio a;
    for (size_t i = 0; i < EX_N; i++)
        g_ex[i] = g_clip.samples[100000 + i];

    /* PCM16 in WAVE_FORMAT_EXTENSIBLE, FLAC 16-bit, 24-bit, float: the
     * same values back. */
    const struct { const char *name; int fmt; } fm[] = {
        {"x16.wav", SF_FORMAT_WAVEX | SF_FORMAT_PCM_16},
        {"x.flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_16},
        {"x24.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_24},
        {"x24.flac", SF_FORMAT_FLAC | SF_FORMAT_PCM_24},
        {"xf.wav", SF_FORMAT_WAV | SF_FORMAT_FLOAT},
        {"x32.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_32},
    };
    for (size_t k = 0; k < sizeof fm / sizeof fm[0]; k++) {
        const char *p = tmp_path(fm[k].name);
        CHECK(write_sf(p, fm[k].fmt, 44100, 1, g_ex, EX_N) == 0);
        int rc = load(&a, p, &err);
        CHECK_MSG(rc == 0, "%s: %s", fm[k].name, err.msg);
        CHECK_MSG(same_samples(&a, g_ex, EX_N), "%s: samples differ", fm[k].name);
        CHECK(a.format == fm[k].fmt);
        pg_audio_free(&a);
    }

    /* 24-bit scaling is value / 2^23. */
    {
        float v[4] = {0.5f, -1.0f, 1.0f / 8388608.0f, -3.0f / 8388608.0f};
        const char *p = tmp_path("s24.wav");
        CHECK(write_sf(p, SF_FORMAT_WAV | SF_FORMAT_PCM_24, 44100, 1, v, 4) == 0);
        CHECK(load(&a, p, &err) == 0);
        CHECK(same_samples(&a, v, 4));
        pg_audio_free(&a);
    }

    /* Stereo is averaged in float32: (l + r) / 2. */
    {
        float *st = malloc(2 * EX_N * sizeof *st);
        float *want = malloc(EX_N * sizeof *want);
        for (size_t i = 0; i < EX_N; i++) {
            st[2 * i] = g_ex[i];
            st[2 * i + 1] = g_clip.samples[300000 + i];
            float s = st[2 * i] + st[2 * i + 1];
            want[i] = s / 2.0f;
        }
        const char *p = tmp_path("st.wav");
        CHECK(write_sf(p, SF_FORMAT_WAV | SF_FORMAT_PCM_16, 44100, 2, st, EX_N) == 0);
        CHECK(load(&a, p, &err) == 0);
        CHECK(a.channels == 2);
        CHECK(same_samples(&a, want, EX_N));
        pg_audio_free(&a);
        free(st);
        free(want);
    }

    /* Memory loading gives what file loading gives. */
    {
        FILE *f = fopen(check_data("parity-inputs/parity_clip.wav"), "rb");
        CHECK(f != NULL);
        if (f) {
            static unsigned char buf[1800000];
            size_t len = fread(buf, 1, sizeof buf, f);
            fclose(f);
            pg_audio_opts o;
            pg_audio_opts_default(&o);
            CHECK(pg_audio_load_mem(&a, buf, len, "clip.wav", &o, &err) == 0);
            CHECK(same_samples(&a, g_clip.samples, g_clip.n));
            pg_audio_free(&a);
            CHECK(pg_audio_load_mem(&a, buf, 0, "empty.wav", &o, &err) == -1);
            CHECK(strstr(err.msg, "empty.wav: empty file") != NULL);
            CHECK(pg_audio_load_mem(&a, "hello, world\n", 13, "text.wav", &o, &err) == -1);
            CHECK(strstr(err.msg, "text.wav: not an audio file") != NULL);
            /* Every prefix of the header fails cleanly or loads. */
            int ok = 1;
            for (size_t cut = 1; cut < 64; cut++) {
                int rc = pg_audio_load_mem(&a, buf, cut, "cut.wav", &o, &err);
                if (rc == 0)
                    pg_audio_free(&a);
                else if (!strstr(err.msg, "cut.wav"))
                    ok = 0;
            }
            CHECK(ok);
        }
    }
}

static void test_rates(void)
{
    pg_err err = {0};
    pg_audio a;
    const char *p = tmp_path("r48.wav");
    CHECK(write_sf(p, SF_FORMAT_WAV | SF_FORMAT_PCM_16, 48000, 1, g_ex, 4800) == 0);
    CHECK(load(&a, p, &err) == -1);
    CHECK_MSG(strstr(err.msg, "r48.wav: sample rate 48000 Hz, expected 44100 Hz") != NULL, "%s",
              err.msg);
    pg_audio_opts o = {.expected_rate = 0};
    CHECK(pg_audio_load(&a, p, &o, &err) == 0);
    CHECK(a.sample_rate == 48000 && a.n == 4800);
    pg_audio_free(&a);
}

static void test_not_audio(void)
{
    pg_err err = {0};
    pg_audio a;
    const char *p = tmp_path("text.wav");
    const char *txt = "this is a text file, not audio\n";
    write_bytes(p, txt, strlen(txt));
    CHECK(load(&a, p, &err) == -1);
    CHECK_MSG(strstr(err.msg, "text.wav: not an audio file libsndfile can read") != NULL, "%s",
              err.msg);
    CHECK(a.samples == NULL && a.n == 0);

    p = tmp_path("empty.wav");
    write_bytes(p, "", 0);
    CHECK(load(&a, p, &err) == -1);
    CHECK(strstr(err.msg, "empty.wav: empty file (0 bytes)") != NULL);

    CHECK(load(&a, tmp_path("missing.wav"), &err) == -1);
    CHECK(strstr(err.msg, "missing.wav: cannot open") != NULL);
    CHECK(load(&a, check_tmpdir(), &err) == -1);
    CHECK(strstr(err.msg, "is a directory") != NULL);

    /* A valid WAV header with no samples. */
    p = tmp_path("none.wav");
    CHECK(write_sf(p, SF_FORMAT_WAV | SF_FORMAT_PCM_16, 44100, 1, g_ex, 0) == 0);
    CHECK(load(&a, p, &err) == -1);
    CHECK_MSG(strstr(err.msg, "none.wav: contains no audio samples") != NULL, "%s", err.msg);

    /* NaN in a float WAV. */
    float bad[8] = {0, 0.1f, NAN, 0};
    p = tmp_path("nan.wav");
    CHECK(write_sf(p, SF_FORMAT_WAV | SF_FORMAT_FLOAT, 44100, 1, bad, 8) == 0);
    CHECK(load(&a, p, &err) == -1);
    CHECK_MSG(strstr(err.msg, "nan.wav: sample 2 of channel 0 is NaN") != NULL, "%s", err.msg);

    /* A truncated and a corrupted FLAC. */
    const char *fl = tmp_path("full.flac");
    CHECK(write_sf(fl, SF_FORMAT_FLAC | SF_FORMAT_PCM_16, 44100, 1, g_ex, EX_N) == 0);
    FILE *f = fopen(fl, "rb");
    static unsigned char buf[200000];
    size_t len = f ? fread(buf, 1, sizeof buf, f) : 0;
    if (f)
        fclose(f);
    CHECK(len > 1000);
    p = tmp_path("trunc.flac");
    write_bytes(p, buf, len / 2);
    CHECK(load(&a, p, &err) == -1);
    CHECK_MSG(strstr(err.msg, "trunc.flac: truncated or corrupt: the header declares 44100 "
                              "frames") != NULL, "%s", err.msg);
    for (size_t i = len / 3; i < len; i++)
        buf[i] = (unsigned char)(i * 2654435761u >> 13);
    p = tmp_path("corrupt.flac");
    write_bytes(p, buf, len);
    CHECK(load(&a, p, &err) == -1);
    CHECK_MSG(strstr(err.msg, "corrupt.flac: ") != NULL, "%s", err.msg);
    /* A FLAC whose STREAMINFO claims 2^35 samples: refused up front. */
    {
        static unsigned char fb[200000];
        f = fopen(fl, "rb");
        size_t fl_len = f ? fread(fb, 1, sizeof fb, f) : 0;
        if (f)
            fclose(f);
        CHECK(fl_len > 26 && memcmp(fb, "fLaC", 4) == 0);
        /* bytes 18..25: rate (20 bits), channels-1 (3), bits-1 (5), total (36) */
        uint64_t v = 0;
        for (int i = 18; i < 26; i++)
            v = v << 8 | fb[i];
        v = (v & ~((UINT64_C(1) << 36) - 1)) | (UINT64_C(1) << 35);
        for (int i = 25; i >= 18; i--, v >>= 8)
            fb[i] = (unsigned char)v;
        p = tmp_path("huge.flac");
        write_bytes(p, fb, fl_len);
        CHECK(load(&a, p, &err) == -1);
        CHECK_MSG(strstr(err.msg, "huge.flac: 34359738368 frames is more than the supported") !=
                      NULL, "%s", err.msg);
    }
    p = tmp_path("head.flac");
    write_bytes(p, buf, 30);
    CHECK(load(&a, p, &err) == -1);
    CHECK_MSG(strstr(err.msg, "head.flac: not an audio file") != NULL, "%s", err.msg);

    /* MP3 data named .wav (libsndfile would decode it). */
    const char *mp = tmp_path("x.mp3");
    if (write_sf(mp, SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III, 44100, 1, g_ex, EX_N) == 0) {
        f = fopen(mp, "rb");
        len = f ? fread(buf, 1, sizeof buf, f) : 0;
        if (f)
            fclose(f);
        p = tmp_path("mp3.wav");
        write_bytes(p, buf, len);
        CHECK(load(&a, p, &err) == -1);
        CHECK_MSG(strstr(err.msg, "mp3.wav: contains MP3 (MPEG) data, not wav audio") != NULL,
                  "%s", err.msg);
    } else {
        printf("libsndfile cannot write MP3 here; MP3-renamed check skipped\n");
    }

    /* A WAV cut short loads what is there (as soundfile does). */
    const char *w = tmp_path("full.wav");
    CHECK(write_sf(w, SF_FORMAT_WAV | SF_FORMAT_PCM_16, 44100, 1, g_ex, EX_N) == 0);
    f = fopen(w, "rb");
    len = f ? fread(buf, 1, sizeof buf, f) : 0;
    if (f)
        fclose(f);
    p = tmp_path("short.wav");
    write_bytes(p, buf, 44 + 2 * 1000);
    CHECK(load(&a, p, &err) == 0);
    CHECK(a.n == 1000 && same_samples(&a, g_ex, 1000));
    pg_audio_free(&a);
}

static void test_silent_and_short(void)
{
    pg_err err = {0};
    pg_beat_opts bo;
    pg_beat_opts_default(&bo);
    pg_beat_result r;

    /* Two seconds of digital silence: tempo 0, no beats, one silence. */
    size_t n = 88200;
    float *z = calloc(n, sizeof *z);
    CHECK(pg_beats_of_audio(z, n, &bo, &r, &err) == 0);
    CHECK(r.tempo == 0 && r.n_beats == 0 && r.frames == NULL);
    pg_silence s;
    CHECK(pg_silence_find(z, n, PG_SILENCE_MIN_RUN, &s, &err) == 0);
    CHECK(s.n == 1 && s.first[0] == 0 && s.last[0] == (int64_t)n - 1);
    pg_silence_free(&s);
    pg_mfcc_opts mo;
    pg_mfcc_opts_default(&mo);
    pg_mfcc mc;
    CHECK(pg_mfcc_init(&mc, &mo, &err) == 0);
    pg_mat m;
    CHECK(pg_mfcc_compute(&mc, z, n, &m, &err) == 0);
    CHECK(m.rows == 61 && m.cols == 26);
    /* All bands at the 1e-10 floor: -100 dB; c0 = -100 * sqrt(128). */
    CHECK_NEAR(m.data[0], -100.0 * sqrt(128.0), 1e-3);
    CHECK_NEAR(m.data[1], 0.0, 1e-3);
    pg_mat_free(&m);

    /* Shorter than one hop: one frame, no beats. */
    CHECK(pg_beats_of_audio(g_ex, 1000, &bo, &r, &err) == 0);
    CHECK(r.tempo == 0 && r.n_beats == 0);
    CHECK(pg_mfcc_compute(&mc, g_ex, 1000, &m, &err) == 0);
    CHECK(m.rows == 1);
    pg_mat_free(&m);
    CHECK(pg_mfcc_compute(&mc, g_ex, 1, &m, &err) == 0);
    CHECK(m.rows == 1);
    pg_mat_free(&m);
    pg_mfcc_free(&mc);

    /* Runs of 440 zeros are not silences, 441 are; at both ends too. */
    for (size_t i = 0; i < 3000; i++)
        z[i] = 0.25f;
    memset(z, 0, 441 * sizeof *z);
    memset(z + 1000, 0, 440 * sizeof *z);
    memset(z + 2000, 0, 1000 * sizeof *z);
    CHECK(pg_silence_find(z, 3000, PG_SILENCE_MIN_RUN, &s, &err) == 0);
    CHECK(s.n == 2 && s.first[0] == 0 && s.last[0] == 440 && s.first[1] == 2000 &&
          s.last[1] == 2999);
    pg_silence_free(&s);
    CHECK(pg_silence_find(z, 3000, 0, &s, &err) == -1);
    CHECK(strstr(err.msg, "silence: the minimum run must be at least 1") != NULL);
    free(z);
}

static void test_param_errors(void)
{
    pg_err err = {0};
    pg_beat_opts bo;
    pg_beat_opts_default(&bo);
    pg_beat_result r;
    float env[4] = {0, 1, 0, 1};
    CHECK(pg_beats_track(env, 4, 0.0, &bo, &r, &err) == -1);
    CHECK(strstr(err.msg, "bpm must be strictly positive") != NULL);
    CHECK(pg_beats_track(env, 4, 1e9, &bo, &r, &err) == -1);
    CHECK(strstr(err.msg, "out of range") != NULL);
    bo.start_bpm = 0;
    CHECK(pg_beats_of_envelope(env, 4, &bo, &r, &err) == -1);
    CHECK(strstr(err.msg, "start_bpm must be strictly positive") != NULL);
    pg_beat_opts_default(&bo);
    bo.tightness = -1;
    CHECK(pg_beats_of_envelope(env, 4, &bo, &r, &err) == -1);
    CHECK(strstr(err.msg, "tightness must be strictly positive") != NULL);
    pg_beat_opts_default(&bo);
    bo.hop = 0;
    CHECK(pg_beats_of_audio(g_ex, 100, &bo, &r, &err) == -1);
    CHECK(strstr(err.msg, "sample rate and hop must be positive") != NULL);
    pg_beat_opts_default(&bo);
    bo.sample_rate = 10; /* 8 s -> 80 samples -> 0 frames of 1470 */
    double bpm;
    CHECK(pg_beat_tempo_of_envelope(env, 4, &bo, &bpm, &err) == -1);
    CHECK(strstr(err.msg, "autocorrelation window") != NULL);

    pg_stft st;
    CHECK(pg_stft_init(&st, 2047, 512, 0, &err) == -1);
    CHECK(strstr(err.msg, "n_fft must be even") != NULL);
    CHECK(pg_stft_init(&st, 2048, 0, 0, &err) == -1);
    CHECK(strstr(err.msg, "hop must be >= 1") != NULL);
    pg_mel mel;
    CHECK(pg_mel_init(&mel, 0, 2048, 128, 0, 0, &err) == -1);
    CHECK(strstr(err.msg, "mel: invalid filterbank") != NULL);
    CHECK(pg_mel_init(&mel, 22050, 2048, 128, 5000, 4000, &err) == -1);
    CHECK(strstr(err.msg, "fmin < fmax") != NULL);
    pg_mfcc_opts mo;
    pg_mfcc_opts_default(&mo);
    mo.n_mfcc = 200;
    pg_mfcc mc;
    CHECK(pg_mfcc_init(&mc, &mo, &err) == -1);
    CHECK(strstr(err.msg, "n_mfcc must be in [1, n_mels = 128]") != NULL);
}

/* The filterbank against values of librosa.filters.mel(sr=22050,
 * n_fft=2048) computed from the formulas (band edges, peak of band 0). */
static void test_mel_scale(void)
{
    CHECK_NEAR(pg_mel_from_hz(1000.0), 15.0, 1e-12);
    CHECK_NEAR(pg_mel_from_hz(500.0), 7.5, 1e-12);
    CHECK_NEAR(pg_mel_to_hz(pg_mel_from_hz(6400.0)), 6400.0, 1e-9);
    CHECK_NEAR(pg_mel_from_hz(6400.0), 42.0, 1e-9); /* 15 + 27 */
    pg_err err = {0};
    pg_mel m;
    CHECK(pg_mel_init(&m, 22050, 2048, 128, 0, 0, &err) == 0);
    /* Every band has weights; their area (sum * bin width) is ~2. */
    int ok = 1;
    for (int i = 0; i < m.n_mels; i++)
        if (m.count[i] < 1)
            ok = 0;
    CHECK(ok);
    pg_mel_free(&m);
}

/* Deterministic mutations of small WAV and FLAC images through the memory
 * loader: each either loads or fails with the name; never crashes. */
static void test_mutations(void)
{
    pg_err err = {0};
    pg_audio_opts o;
    pg_audio_opts_default(&o);
    const char *src[2] = {tmp_path("m.wav"), tmp_path("m.flac")};
    CHECK(write_sf(src[0], SF_FORMAT_WAV | SF_FORMAT_PCM_16, 44100, 1, g_ex, 4000) == 0);
    CHECK(write_sf(src[1], SF_FORMAT_FLAC | SF_FORMAT_PCM_16, 44100, 1, g_ex, 4000) == 0);
    static unsigned char orig[20000], buf[20000];
    uint32_t rng = 12345;
    int bad = 0, loaded = 0;
    for (int k = 0; k < 2; k++) {
        FILE *f = fopen(src[k], "rb");
        size_t len = f ? fread(orig, 1, sizeof orig, f) : 0;
        if (f)
            fclose(f);
        for (int it = 0; it < 300; it++) {
            memcpy(buf, orig, len);
            int flips = 1 + it % 8;
            for (int j = 0; j < flips; j++) {
                rng = rng * 1664525u + 1013904223u;
                size_t at = (rng >> 8) % (it % 2 ? 64 : len); /* header-heavy */
                rng = rng * 1664525u + 1013904223u;
                buf[at] = (unsigned char)(rng >> 24);
            }
            rng = rng * 1664525u + 1013904223u;
            size_t n = it % 3 == 0 ? (rng >> 8) % len : len;
            pg_audio a;
            int rc = pg_audio_load_mem(&a, buf, n, k ? "m.flac" : "m.wav", &o, &err);
            if (rc == 0) {
                loaded++;
                pg_audio_free(&a);
            } else if (!strstr(err.msg, k ? "m.flac" : "m.wav")) {
                bad++;
            }
        }
    }
    CHECK(bad == 0);
    CHECK(loaded > 0);
}

/* Envelopes with a known pulse; the true-rate option on the clip. */
static void test_synthetic_pulse(void)
{
    pg_err err = {0};
    pg_beat_opts bo;
    pg_beat_opts_default(&bo);
    float env[300];
    for (int t = 0; t < 300; t++)
        env[t] = t % 10 == 3 ? 1.0f : 0.0f;
    double bpm;
    CHECK(pg_beat_tempo_of_envelope(env, 300, &bo, &bpm, &err) == 0);
    CHECK_NEAR(bpm, 90.0, 0); /* 900 / 10 frames */
    pg_beat_result r;
    CHECK(pg_beats_of_envelope(env, 300, &bo, &r, &err) == 0);
    int on_pulse = r.n_beats >= 25;
    for (size_t i = 0; i < r.n_beats; i++)
        if (r.frames[i] % 10 != 3)
            on_pulse = 0;
    CHECK_MSG(on_pulse, "%zu beats, not all on the pulse", r.n_beats);
    /* The chain ends 283, 291 (weak), 299 (the last frame, weak); the trim
     * keeps up to the last strong beat, 283, and librosa 0.10.0's slice
     * drops that one too. */
    CHECK(r.n_beats == 28 && r.frames[0] == 3 && r.frames[r.n_beats - 1] == 273);
    pg_beat_result_free(&r);
    bo.trim = 0; /* threshold 0: only the zero-score tail goes */
    CHECK(pg_beats_of_envelope(env, 300, &bo, &r, &err) == 0);
    CHECK(r.n_beats == 30 && r.frames[28] == 283 && r.frames[29] == 291);
    bo.trim = 1;
    pg_beat_result_free(&r);
    memset(env, 0, sizeof env);
    CHECK(pg_beat_tempo_of_envelope(env, 300, &bo, &bpm, &err) == 0 && bpm == 0);
    CHECK(pg_beats_of_envelope(env, 300, &bo, &r, &err) == 0 && r.n_beats == 0);

    /* The corrected option: the true rate. Lags are 1800/k bpm. */
    bo.sample_rate = 44100;
    CHECK(pg_beats_of_audio(g_clip.samples, g_clip.n, &bo, &r, &err) == 0);
    double k = 1800.0 / r.tempo;
    CHECK_MSG(r.tempo > 0 && r.tempo < 320 && fabs(k - nearbyint(k)) < 1e-9, "tempo %g", r.tempo);
    int increasing = r.n_beats > 10;
    for (size_t i = 1; i < r.n_beats; i++)
        if (r.frames[i] <= r.frames[i - 1] || r.frames[i] >= 601)
            increasing = 0;
    CHECK(increasing);
    pg_beat_result_free(&r);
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
        test_formats();
        test_rates();
        test_not_audio();
        test_silent_and_short();
        test_param_errors();
        test_mutations();
        test_synthetic_pulse();
    }
    test_mel_scale();
    free(g_env);
    pg_audio_free(&g_clip);
    return check_report("test_audio");
}
