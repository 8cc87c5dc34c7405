/* pg_beat: tempo estimation and beat tracking as librosa 0.10.0 does it
 * (feature.tempo with the autocorrelation tempogram, beat.__beat_tracker,
 * __beat_local_score, __beat_track_dp, __last_beat, __trim_beats). See
 * pg_beat.h and SPEC §3. All arithmetic is double except where librosa works
 * on the float32 envelope (the normalisation), which is mirrored. */
#include "audio/pg_beat.h"

#include "audio/pg_onset.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define AC_SIZE_S 8.0     /* tempo(): ac_size, seconds */
#define MAX_TEMPO 320.0   /* tempo(): max_tempo, bpm */

void pg_beat_opts_default(pg_beat_opts *o)
{
    o->sample_rate = 22050;
    o->hop = 1470;
    o->n_fft = 2048;
    o->n_mels = 128;
    o->start_bpm = 120;
    o->tightness = 100;
    o->trim = 1;
}

void pg_beat_result_free(pg_beat_result *r)
{
    free(r->frames);
    memset(r, 0, sizeof *r);
}

static int check_opts(const pg_beat_opts *o, pg_err *err)
{
    if (!(o->sample_rate > 0) || o->hop < 1)
        return pg_err_fail(err, "beats: sample rate and hop must be positive (got %g, %d)",
                       o->sample_rate, o->hop);
    if (!(o->start_bpm > 0))
        return pg_err_fail(err, "beats: start_bpm must be strictly positive, got %g", o->start_bpm);
    if (!(o->tightness > 0))
        return pg_err_fail(err, "beats: tightness must be strictly positive, got %g", o->tightness);
    return 0;
}

static int all_zero(const float *env, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (env[i] != 0.0f)
            return 0;
    return 1;
}

/* Autocorrelation window length in frames: time_to_frames(8 s). */
static long tempo_win(const pg_beat_opts *o)
{
    long samples = (long)(AC_SIZE_S * o->sample_rate);
    return samples / o->hop;
}

int pg_beat_tempo_of_envelope(const float *env, size_t n, const pg_beat_opts *opts, double *bpm,
                         pg_err *err)
{
    *bpm = 0;
    if (check_opts(opts, err) != 0)
        return -1;
    if (n == 0 || all_zero(env, n))
        return 0;
    long win = tempo_win(opts);
    if (win < 2 || win > 100000)
        return pg_err_fail(err, "tempo: autocorrelation window of %ld frames is out of range", win);
    size_t W = (size_t)win, pad = W / 2;
    if (n > ((size_t)1 << 32))
        return pg_err_fail(err, "tempo: envelope of %zu frames is too long", n);

    /* np.pad(mode="linear_ramp", end_values=0): ramps from 0 up to the edge
     * value (endpoint excluded), computed in double, stored as float32. */
    size_t np_ = n + 2 * pad;
    float *padded = malloc(np_ * sizeof *padded);
    double *hann = malloc(W * sizeof *hann);
    double *x = malloc(W * sizeof *x);
    double *ac = malloc(W * sizeof *ac);
    double *mean = calloc(W, sizeof *mean);
    if (!padded || !hann || !x || !ac || !mean) {
        free(padded);
        free(hann);
        free(x);
        free(ac);
        free(mean);
        return pg_err_fail(err, "tempo: out of memory");
    }
    double sl = (double)env[0] / (double)pad, sr_ = (double)env[n - 1] / (double)pad;
    for (size_t k = 0; k < pad; k++) {
        padded[k] = (float)((double)k * sl);
        padded[pad + n + k] = (float)((double)(pad - 1 - k) * sr_);
    }
    memcpy(padded + pad, env, n * sizeof *env);
    for (size_t i = 0; i < W; i++)
        hann[i] = 0.5 - 0.5 * cos(2.0 * M_PI * (double)i / (double)W);

    /* Tempogram column t: windowed frame padded[t .. t+W), autocorrelated,
     * divided by its largest magnitude (util.normalize, norm=inf); then the
     * mean over columns. */
    for (size_t t = 0; t < n; t++) {
        for (size_t i = 0; i < W; i++)
            x[i] = (double)padded[t + i] * hann[i];
        double mx = 0;
        for (size_t k = 0; k < W; k++) {
            double s = 0;
            for (size_t i = 0; i + k < W; i++)
                s += x[i] * x[i + k];
            ac[k] = s;
            if (fabs(s) > mx)
                mx = fabs(s);
        }
        double norm = mx < DBL_MIN ? 1.0 : mx;
        for (size_t k = 0; k < W; k++)
            mean[k] += ac[k] / norm;
    }
    for (size_t k = 0; k < W; k++)
        mean[k] /= (double)n;

    /* Log-normal prior over tempo_frequencies, everything >= max_tempo
     * excluded (lag 0 is infinite tempo). */
    size_t best = 0;
    double best_score = -INFINITY;
    int have = 0, below = 1;
    /* np.argmax(bpms < max_tempo) is 0 when no lag qualifies: then nothing
     * is excluded. */
    for (size_t k = 1; k < W; k++)
        if (60.0 * opts->sample_rate / ((double)opts->hop * (double)k) < MAX_TEMPO)
            below = 0;
    for (size_t k = 1; k < W; k++) {
        double f = 60.0 * opts->sample_rate / ((double)opts->hop * (double)k);
        if (!below && !(f < MAX_TEMPO))
            continue;
        below = 1;
        double z = log2(f) - log2(opts->start_bpm);
        double score = log1p(1e6 * mean[k]) + (-0.5 * z * z);
        if (!have || score > best_score) {
            best_score = score;
            best = k;
            have = 1;
        }
    }
    free(padded);
    free(hann);
    free(x);
    free(ac);
    free(mean);
    if (!have)
        return pg_err_fail(err, "tempo: no lag of the %zu-frame window is below %g bpm", W,
                       MAX_TEMPO);
    *bpm = 60.0 * opts->sample_rate / ((double)opts->hop * (double)best);
    return 0;
}

/* Numbers of beats are bounded by the envelope length; grow as needed. */
static int push(int64_t **v, size_t *n, size_t *cap, int64_t x)
{
    if (*n == *cap) {
        size_t nc = *cap ? *cap * 2 : 64;
        int64_t *p = realloc(*v, nc * sizeof *p);
        if (!p)
            return -1;
        *v = p;
        *cap = nc;
    }
    (*v)[(*n)++] = x;
    return 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int pg_beats_track(const float *env, size_t n, double bpm, const pg_beat_opts *opts,
                   pg_beat_result *out, pg_err *err)
{
    memset(out, 0, sizeof *out);
    out->tempo = bpm;
    if (check_opts(opts, err) != 0)
        return -1;
    if (!(bpm > 0) || !isfinite(bpm))
        return pg_err_fail(err, "beats: bpm must be strictly positive, got %g", bpm);
    if (n == 0)
        return 0;
    double fft_res = opts->sample_rate / (double)opts->hop;
    double pf = nearbyint(60.0 * fft_res / bpm); /* Python round(): half to even */
    if (!(pf >= 1) || pf > 1e6)
        return pg_err_fail(err, "beats: a beat period of %g frames (tempo %g bpm) is out of range",
                       pf, bpm);
    long p = (long)pf;

    double *ls = malloc(n * sizeof *ls);     /* local score */
    double *cs = malloc(n * sizeof *cs);     /* cumulative score */
    long *back = malloc(n * sizeof *back);   /* backlinks */
    float *ons = malloc(n * sizeof *ons);
    size_t K = (size_t)(2 * p + 1);
    double *gw = malloc(K * sizeof *gw);
    long lo_off = -2 * p, hi_off = -(long)nearbyint((double)p / 2.0);
    size_t L = (size_t)(hi_off - lo_off + 1);
    double *txwt = malloc(L * sizeof *txwt);
    double *maxv = malloc(n * sizeof *maxv);
    unsigned char *lm = malloc(n);
    int rc = -1;
    if (!ls || !cs || !back || !ons || !gw || !txwt || !maxv || !lm) {
        pg_err_fail(err, "beats: out of memory");
        goto out;
    }

    /* __normalize_onsets: float32 envelope over its std (ddof 1), if > 0. */
    {
        double m = 0;
        for (size_t i = 0; i < n; i++)
            m += env[i];
        m /= (double)n;
        double v = 0;
        for (size_t i = 0; i < n; i++)
            v += ((double)env[i] - m) * ((double)env[i] - m);
        float sd = n > 1 ? (float)sqrt(v / (double)(n - 1)) : NAN;
        for (size_t i = 0; i < n; i++)
            ons[i] = sd > 0 ? env[i] / sd : env[i];
    }
    /* __beat_local_score: same-length convolution with a narrow Gaussian
     * spanning +-1 period. */
    for (long j = -p; j <= p; j++) {
        double z = (double)j * 32.0 / (double)p;
        gw[j + p] = exp(-0.5 * z * z);
    }
    double ls_max = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        double s = 0;
        for (size_t k = 0; k < K; k++) {
            long long src = (long long)i + p - (long long)k;
            if (src >= 0 && src < (long long)n)
                s += gw[k] * (double)ons[src];
        }
        ls[i] = s;
        if (s > ls_max)
            ls_max = s;
    }
    /* __beat_track_dp: predecessors at offsets lo_off..hi_off. */
    for (size_t k = 0; k < L; k++) {
        double r = log((double)(-(lo_off + (long)k)) / (double)p);
        txwt[k] = -opts->tightness * (r * r);
    }
    int first_beat = 1;
    for (size_t i = 0; i < n; i++) {
        size_t bestk = 0;
        double best = -INFINITY;
        for (size_t k = 0; k < L; k++) {
            long long j = (long long)i + lo_off + (long long)k;
            double c = j < 0 ? txwt[k] : txwt[k] + cs[j];
            if (k == 0 || c > best) {
                best = c;
                bestk = k;
            }
        }
        cs[i] = ls[i] + best;
        if (first_beat && ls[i] < 0.01 * ls_max) {
            back[i] = -1;
        } else {
            back[i] = (long)i + lo_off + (long)bestk;
            first_beat = 0;
        }
    }
    /* __last_beat: the latest local maximum of the cumulative score above
     * half the median of the local maxima (util.localmax pads by edge
     * values, so frame 0 is never one). */
    size_t nmax = 0;
    for (size_t i = 0; i < n; i++) {
        double prev = i ? cs[i - 1] : cs[0];
        double next = i + 1 < n ? cs[i + 1] : cs[n - 1];
        lm[i] = cs[i] > prev && cs[i] >= next;
        if (lm[i])
            maxv[nmax++] = cs[i];
    }
    if (nmax == 0) { /* librosa raises here; there is no beat to report */
        rc = 0;
        goto out;
    }
    qsort(maxv, nmax, sizeof *maxv, cmp_double);
    double med = nmax % 2 ? maxv[nmax / 2] : (maxv[nmax / 2 - 1] + maxv[nmax / 2]) / 2.0;
    long last = -1;
    for (size_t i = n; i-- > 0;) {
        double v = (lm[i] ? cs[i] : 0.0) * 2.0;
        if (v > med) {
            last = (long)i;
            break;
        }
    }
    if (last < 0) {
        rc = 0;
        goto out;
    }
    /* Backtrack, then reverse into increasing order. */
    int64_t *beats = NULL;
    size_t nb = 0, cap = 0;
    for (long b = last;; b = back[b]) {
        if (push(&beats, &nb, &cap, b) != 0) {
            free(beats);
            pg_err_fail(err, "beats: out of memory");
            goto out;
        }
        if (back[b] < 0)
            break;
    }
    for (size_t i = 0; i < nb / 2; i++) {
        int64_t t = beats[i];
        beats[i] = beats[nb - 1 - i];
        beats[nb - 1 - i] = t;
    }
    /* __trim_beats: smooth the local score at the beats with hann(5) =
     * [0, .5, 1, .5, 0]; keep from the first beat above the threshold up
     * to, but excluding, the last one (librosa 0.10.0's slice). */
    double *sm = malloc(nb * sizeof *sm);
    if (!sm) {
        free(beats);
        pg_err_fail(err, "beats: out of memory");
        goto out;
    }
    double sq = 0;
    for (size_t i = 0; i < nb; i++) {
        double a = i > 0 ? ls[beats[i - 1]] : 0.0;
        double c = i + 1 < nb ? ls[beats[i + 1]] : 0.0;
        sm[i] = 0.5 * c + ls[beats[i]] + 0.5 * a;
        sq += sm[i] * sm[i];
    }
    double thr = opts->trim ? 0.5 * sqrt(sq / (double)nb) : 0.0;
    long vmin = -1, vmax = -1;
    for (size_t i = 0; i < nb; i++)
        if (sm[i] > thr) {
            if (vmin < 0)
                vmin = (long)i;
            vmax = (long)i;
        }
    free(sm);
    if (vmin < 0 || vmax <= vmin) {
        free(beats);
        rc = 0;
        goto out;
    }
    out->n_beats = (size_t)(vmax - vmin);
    memmove(beats, beats + vmin, out->n_beats * sizeof *beats);
    out->frames = beats;
    rc = 0;
out:
    free(ls);
    free(cs);
    free(back);
    free(ons);
    free(gw);
    free(txwt);
    free(maxv);
    free(lm);
    return rc;
}

int pg_beats_of_envelope(const float *env, size_t n, const pg_beat_opts *opts,
                         pg_beat_result *out, pg_err *err)
{
    memset(out, 0, sizeof *out);
    if (check_opts(opts, err) != 0)
        return -1;
    /* beat_track: no onsets at all -> tempo 0, no beats. */
    if (n == 0 || all_zero(env, n))
        return 0;
    double bpm;
    if (pg_beat_tempo_of_envelope(env, n, opts, &bpm, err) != 0)
        return -1;
    return pg_beats_track(env, n, bpm, opts, out, err);
}

int pg_beats_of_audio(const float *samples, size_t n, const pg_beat_opts *opts,
                      pg_beat_result *out, pg_err *err)
{
    memset(out, 0, sizeof *out);
    if (check_opts(opts, err) != 0)
        return -1;
    pg_onset_opts oo;
    pg_onset_opts_default(&oo);
    oo.sample_rate = opts->sample_rate;
    oo.n_fft = opts->n_fft;
    oo.hop = opts->hop;
    oo.n_mels = opts->n_mels;
    pg_onset oc;
    if (pg_onset_init(&oc, &oo, err) != 0)
        return -1;
    size_t T = pg_onset_frames(&oc, n);
    float *env = malloc(T * sizeof *env);
    if (!env) {
        pg_onset_free(&oc);
        return pg_err_fail(err, "beats: out of memory for %zu envelope frames", T);
    }
    int rc = pg_onset_envelope(&oc, samples, n, env, err);
    pg_onset_free(&oc);
    if (rc == 0)
        rc = pg_beats_of_envelope(env, T, opts, out, err);
    free(env);
    return rc;
}
