/* bench_audio: time of the audio features of one minute of 44.1 kHz speech-
 * like audio (MFCC, onset envelope, tempo + beats, silences) on one core.
 * The signal is synthetic: voiced syllables (a gliding pitch with
 * harmonics shaped by three formants), noisy fricatives and digital-zero
 * pauses, so every code path (including the silence floor) runs. Target:
 * MFCC + onset + beats <= 50 ms. Prints figures, never asserts. */
#include "audio/pg_beat.h"
#include "audio/pg_mfcc.h"
#include "audio/pg_onset.h"
#include "cli/pg_progress.h"
#include "audio/pg_silence.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define RATE 44100
#define SECONDS 60
#define REPS 7

static uint32_t rng_state = 2463534242u;
static double urand(void) /* xorshift32, [0, 1) */
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state / 4294967296.0;
}

/* Gain of a formant filter (resonance bump) at frequency f. */
static double formants(double f, const double *fc)
{
    double g = 0;
    static const double bw[3] = {90, 120, 180};
    for (int k = 0; k < 3; k++) {
        double d = (f - fc[k]) / bw[k];
        g += 1.0 / (1.0 + d * d) / (k + 1);
    }
    return g;
}

static void synth(float *x, size_t n)
{
    size_t i = 0;
    double phase = 0;
    while (i < n) {
        /* a pause of exact zeros (0.15-0.8 s) every few syllables */
        if (urand() < 0.2) {
            size_t len = (size_t)((0.15 + 0.65 * urand()) * RATE);
            for (size_t k = 0; k < len && i < n; k++)
                x[i++] = 0.0f;
            continue;
        }
        size_t len = (size_t)((0.12 + 0.25 * urand()) * RATE);
        int fricative = urand() < 0.25;
        double f0a = 90 + 120 * urand(), f0b = 90 + 120 * urand();
        double fc[3] = {300 + 500 * urand(), 900 + 1400 * urand(), 2300 + 800 * urand()};
        double amp = 0.05 + 0.25 * urand();
        for (size_t k = 0; k < len && i < n; k++, i++) {
            double t = (double)k / (double)len;
            double env = sin(M_PI * t);
            env *= env;
            double v = 0;
            if (fricative) {
                v = (urand() - 0.5) * 0.6;
            } else {
                double f0 = f0a + (f0b - f0a) * t;
                phase += 2 * M_PI * f0 / RATE;
                for (int h = 1; h * f0 < 5000; h++)
                    v += formants(h * f0, fc) * sin(h * phase) / h;
                v += (urand() - 0.5) * 0.01;
            }
            x[i] = (float)(amp * env * v);
        }
    }
}

/* CPU time of this process: less sensitive than wall time to other load. */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(void)
{
    size_t n = (size_t)RATE * SECONDS;
    float *x = malloc(n * sizeof *x);
    if (!x)
        return 1;
    synth(x, n);
    pg_err err = {0};

    double t0 = pg_progress_now();
    pg_mfcc_opts mo;
    pg_mfcc_opts_default(&mo);
    pg_mfcc mc;
    pg_onset_opts oo;
    pg_onset_opts_default(&oo);
    pg_onset oc;
    if (pg_mfcc_init(&mc, &mo, &err) != 0 || pg_onset_init(&oc, &oo, &err) != 0) {
        fprintf(stderr, "bench_audio: %s\n", err.msg);
        return 1;
    }
    double t_init = pg_progress_now() - t0;
    pg_beat_opts bo;
    pg_beat_opts_default(&bo);
    size_t T = pg_onset_frames(&oc, n);
    float *env = malloc(T * sizeof *env);

    double tm[REPS], to[REPS], tb[REPS], ts[REPS], tt[REPS], tc[REPS];
    size_t nbeats = 0, nsil = 0;
    double tempo = 0;
    for (int r = 0; r < REPS; r++) {
        pg_mat m;
        double ca = cpu_now();
        double a = pg_progress_now();
        pg_mfcc_compute(&mc, x, n, &m, &err);
        double b = pg_progress_now();
        pg_onset_envelope(&oc, x, n, env, &err);
        double c = pg_progress_now();
        pg_beat_result br;
        pg_beats_of_envelope(env, T, &bo, &br, &err);
        double d = pg_progress_now();
        tc[r] = cpu_now() - ca;
        pg_silence s;
        pg_silence_find(x, n, PG_SILENCE_MIN_RUN, &s, &err);
        double e = pg_progress_now();
        tm[r] = b - a;
        to[r] = c - b;
        tb[r] = d - c;
        ts[r] = e - d;
        tt[r] = d - a;
        nbeats = br.n_beats;
        tempo = br.tempo;
        nsil = s.n;
        pg_beat_result_free(&br);
        pg_silence_free(&s);
        pg_mat_free(&m);
    }
    qsort(tm, REPS, sizeof *tm, cmp);
    qsort(to, REPS, sizeof *to, cmp);
    qsort(tb, REPS, sizeof *tb, cmp);
    qsort(ts, REPS, sizeof *ts, cmp);
    qsort(tt, REPS, sizeof *tt, cmp);
    qsort(tc, REPS, sizeof *tc, cmp);
    printf("bench_audio: %d s of 44.1 kHz audio, %zu frames, median of %d runs, one core\n",
           SECONDS, T, REPS);
    printf("  contexts (FFT plans, filterbanks) %8.2f ms (once)\n", t_init * 1e3);
    printf("  MFCC (%zu x 26)                  %8.2f ms\n", T, tm[REPS / 2] * 1e3);
    printf("  onset envelope                   %8.2f ms\n", to[REPS / 2] * 1e3);
    printf("  tempo + beats                    %8.2f ms  (%.2f bpm, %zu beats)\n",
           tb[REPS / 2] * 1e3, tempo, nbeats);
    printf("  silences                         %8.2f ms  (%zu runs)\n", ts[REPS / 2] * 1e3, nsil);
    printf("  MFCC + onset + beats             %8.2f ms  (target <= 50 ms; best %.2f)\n",
           tt[REPS / 2] * 1e3, tt[0] * 1e3);
    printf("  MFCC + onset + beats, CPU time   %8.2f ms\n", tc[REPS / 2] * 1e3);
    free(env);
    free(x);
    pg_mfcc_free(&mc);
    pg_onset_free(&oc);
    return 0;
}
