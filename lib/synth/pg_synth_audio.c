/* pg_synth_audio: see pg_synth_audio.h. */
#include "synth/pg_synth_audio.h"

#include <errno.h>
#include <math.h>
#include <sndfile.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "synth/pg_synth_rng.h"

#define PI 3.14159265358979323846

/* Formants F1..F3 (Hz) of i e a o u and schwa (adult male averages). */
static const double formants[PG_SYNTH_NVOWELS][3] = {
    {270, 2290, 3010}, {530, 1840, 2480}, {730, 1090, 2440},
    {570, 840, 2410},  {300, 870, 2240},  {500, 1500, 2500},
};
static const double bandwidths[3] = {70, 95, 150};

/* Glottal flow over one period (Rosenberg): opening 40 %, closing 16 %. */
static double rosenberg(double p)
{
    if (p < 0.4)
        return 0.5 - 0.5 * cos(PI * p / 0.4);
    if (p < 0.56)
        return cos(0.5 * PI * (p - 0.4) / 0.16);
    return 0.0;
}

typedef struct resonator {
    double a, b, c, y1, y2;
} resonator;

/* Klatt's resonator: unit gain at DC. */
static void resonator_set(resonator *r, double f, double bw)
{
    double e = exp(-PI * bw / PG_SYNTH_RATE);
    r->c = -e * e;
    r->b = 2.0 * e * cos(2.0 * PI * f / PG_SYNTH_RATE);
    r->a = 1.0 - r->b - r->c;
}

static double resonator_run(resonator *r, double x)
{
    double y = r->a * x + r->b * r->y1 + r->c * r->y2;
    r->y2 = r->y1;
    r->y1 = y;
    return y;
}

/* Uniform noise in (-1, 1), cheaper than a normal and as good for hiss. */
static double noise(pg_synth_rng *r)
{
    return pg_synth_rng_unit(r) + pg_synth_rng_unit(r) - 1.0;
}

/* Renders one phrase into buf[0..len-1] (samples n0 .. n0+len-1). */
static void render_phrase(const pg_synth_timeline *tl, const pg_synth_phrase *ph, size_t n0,
                          size_t len, float *buf, pg_synth_rng *rng)
{
    const pg_synth_speaker *sp = &tl->speaker[ph->role];
    const pg_synth_word *w0 = &tl->words[ph->first_word];
    const pg_synth_word *wl = &tl->words[ph->first_word + ph->nwords - 1];
    size_t s0 = w0->first_syl, s1 = wl->first_syl + wl->nsyl; /* syllables [s0, s1) */
    const pg_synth_syllable *sy = tl->syls;

    double maxloud = 0, sumloud = 0;
    for (size_t s = s0; s < s1; s++) {
        if (sy[s].loud > maxloud)
            maxloud = sy[s].loud;
        sumloud += sy[s].loud;
    }
    double floor_level = 0.08 * sumloud / (double)(s1 - s0);

    resonator res[3];
    memset(res, 0, sizeof res);
    double phase = 0, g_prev = 0, f0_period = sy[s0].f0, hp_prev = 0;
    size_t k = s0; /* current syllable: the last one started */
    const double fs = PG_SYNTH_RATE;
    for (size_t i = 0; i < len; i++) {
        double t = (double)(n0 + i) / fs;
        while (k + 1 < s1 && sy[k + 1].start <= t)
            k++;
        const pg_synth_syllable *y = &sy[k];
        /* Pitch: linear between syllable peaks. */
        double f0;
        if (t <= sy[s0].peak) {
            f0 = sy[s0].f0;
        } else {
            size_t j = k;
            if (t < sy[j].peak && j > s0)
                j--;
            if (j + 1 < s1 && t < sy[j + 1].peak) {
                double u = (t - sy[j].peak) / (sy[j + 1].peak - sy[j].peak);
                f0 = sy[j].f0 + u * (sy[j + 1].f0 - sy[j].f0);
            } else {
                f0 = sy[j].f0;
            }
        }
        /* Formants: from the previous vowel to this one over the onset. */
        if ((i & 31) == 0) {
            double settle = y->vowel_start + 0.3 * (y->end - y->vowel_start);
            double u = k == s0 ? 1.0 : (t - y->start) / (settle - y->start);
            if (u > 1)
                u = 1;
            if (u < 0)
                u = 0;
            int vp = k == s0 ? y->vowel : sy[k - 1].vowel;
            for (int f = 0; f < 3; f++) {
                double fr = (1 - u) * formants[vp][f] + u * formants[y->vowel][f];
                resonator_set(&res[f], fr * sp->formant_scale, bandwidths[f] * sp->formant_scale);
            }
        }
        /* Envelopes. */
        double ev = 0, en = 0;
        if (t >= y->vowel_start && t <= y->end) {
            double u = (t - y->vowel_start) / (y->end - y->vowel_start);
            double a = 0.3;
            ev = u < a ? 0.5 - 0.5 * cos(PI * u / a) : 0.5 + 0.5 * cos(PI * (u - a) / (1 - a));
            ev *= y->loud;
        } else if (t >= y->start && t < y->vowel_start) {
            double d = y->vowel_start - y->start;
            if (y->onset == PG_SYNTH_ONSET_PLOSIVE)
                en = 0.6 * y->loud * exp(-(t - y->start) / 0.008);
            else
                en = 0.35 * y->loud * sin(PI * (t - y->start) / d);
        }
        double fl = floor_level;
        double since = t - ph->start, until = ph->end - t;
        if (since < 0.02)
            fl *= since / 0.02;
        if (y->onset != PG_SYNTH_ONSET_NONE && t < y->vowel_start)
            fl *= 0.5;
        if (ev < fl)
            ev = fl;
        /* Source: jittered pulse train plus aspiration. */
        double inc = f0_period / fs;
        phase += inc;
        if (phase >= 1.0) {
            phase -= 1.0;
            f0_period = f0 * (1.0 + 0.01 * (noise(rng) * 1.7));
        }
        double g = rosenberg(phase);
        double src = (g - g_prev) / inc * 0.05 + 0.02 * noise(rng);
        g_prev = g;
        double v = src * ev;
        for (int f = 0; f < 3; f++)
            v = resonator_run(&res[f], v);
        double hn = noise(rng);
        double fric = (hn - 0.9 * hp_prev) * en;
        hp_prev = hn;
        double out = v + fric;
        if (until < 0.005)
            out *= until / 0.005;
        buf[i] = (float)out;
    }
    /* Normalise the phrase's peak to 0.7 x its loudness. */
    float peak = 0;
    for (size_t i = 0; i < len; i++)
        if (fabsf(buf[i]) > peak)
            peak = fabsf(buf[i]);
    if (peak > 0) {
        float gain = (float)(0.7 * maxloud / peak);
        for (size_t i = 0; i < len; i++)
            buf[i] *= gain;
    }
}

int pg_synth_audio_render(const pg_synth_timeline *tl, int role, int16_t *pcm, pg_err *err)
{
    memset(pcm, 0, tl->samples * sizeof *pcm);
    size_t maxlen = 0;
    for (size_t p = 0; p < tl->nphrases; p++) {
        const pg_synth_phrase *ph = &tl->phrases[p];
        size_t n = (size_t)((ph->end - ph->start) * PG_SYNTH_RATE) + 2;
        if (ph->role == role && n > maxlen)
            maxlen = n;
    }
    if (maxlen == 0)
        return 0;
    float *buf = malloc(maxlen * sizeof *buf);
    if (!buf)
        return pg_err_fail(err, "out of memory rendering synthetic audio");
    pg_synth_rng rng;
    pg_synth_rng_derive(&rng, tl->seed, 0x41554449 /* "AUDI" */, (uint64_t)role);
    for (size_t p = 0; p < tl->nphrases; p++) {
        const pg_synth_phrase *ph = &tl->phrases[p];
        if (ph->role != role || ph->nwords == 0)
            continue;
        size_t n0 = (size_t)ceil(ph->start * PG_SYNTH_RATE);
        size_t n1 = (size_t)floor(ph->end * PG_SYNTH_RATE);
        if (n1 > tl->samples)
            n1 = tl->samples;
        if (n1 <= n0)
            continue;
        size_t len = n1 - n0;
        if (len > maxlen)
            len = maxlen;
        render_phrase(tl, ph, n0, len, buf, &rng);
        for (size_t i = 0; i < len; i++) {
            double x = buf[i] * 32767.0;
            if (x > 32767)
                x = 32767;
            if (x < -32768)
                x = -32768;
            int v = (int)lrint(x);
            /* Overlapping phrases of one role do not happen; mix anyway. */
            int mixed = pcm[n0 + i] + v;
            pcm[n0 + i] = (int16_t)(mixed > 32767 ? 32767 : mixed < -32768 ? -32768 : mixed);
        }
    }
    free(buf);
    return 0;
}

int pg_synth_audio_write(const char *path, const int16_t *pcm, size_t n, pg_err *err)
{
    size_t plen = strlen(path);
    char *tmp = malloc(plen + 8);
    if (!tmp)
        return pg_err_fail(err, "%s: out of memory", path);
    memcpy(tmp, path, plen);
    memcpy(tmp + plen, ".tmp", 5);
    SF_INFO info;
    memset(&info, 0, sizeof info);
    info.samplerate = PG_SYNTH_RATE;
    info.channels = 1;
    info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
    SNDFILE *f = sf_open(tmp, SFM_WRITE, &info);
    if (!f) {
        int rc = pg_err_fail(err, "%s: cannot create: %s", tmp, sf_strerror(NULL));
        free(tmp);
        return rc;
    }
    sf_count_t wrote = sf_write_short(f, pcm, (sf_count_t)n);
    int close_rc = sf_close(f);
    if (wrote != (sf_count_t)n || close_rc != 0) {
        remove(tmp);
        free(tmp);
        return pg_err_fail(err, "%s: cannot write %zu samples (disk full?)", path, n);
    }
    if (rename(tmp, path) != 0) {
        int rc = pg_err_fail(err, "%s: cannot rename into place: %s", path, strerror(errno));
        remove(tmp);
        free(tmp);
        return rc;
    }
    free(tmp);
    return 0;
}
