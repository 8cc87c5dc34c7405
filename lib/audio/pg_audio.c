/* pg_audio: audio files into mono float32 (see pg_audio.h). */
#include "audio/pg_audio.h"

#include <errno.h>
#include <math.h>
#include <sndfile.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

void pg_audio_opts_default(pg_audio_opts *o)
{
    o->expected_rate = PG_AUDIO_RATE;
}

void pg_audio_free(pg_audio *a)
{
    free(a->samples);
    memset(a, 0, sizeof *a);
}

/* ---- libsndfile virtual I/O over a memory buffer ---- */

typedef struct mem_io {
    const unsigned char *buf;
    sf_count_t len, pos;
} mem_io;

static sf_count_t mem_len(void *u) { return ((mem_io *)u)->len; }

static sf_count_t mem_seek(sf_count_t off, int whence, void *u)
{
    mem_io *m = u;
    sf_count_t p = whence == SEEK_SET ? off : whence == SEEK_CUR ? m->pos + off : m->len + off;
    if (p < 0 || p > m->len)
        return -1;
    m->pos = p;
    return p;
}

static sf_count_t mem_read(void *dst, sf_count_t count, void *u)
{
    mem_io *m = u;
    if (count < 0)
        return 0;
    sf_count_t left = m->len - m->pos;
    if (count > left)
        count = left;
    memcpy(dst, m->buf + m->pos, (size_t)count);
    m->pos += count;
    return count;
}

static sf_count_t mem_write(const void *src, sf_count_t count, void *u)
{
    (void)src, (void)count, (void)u;
    return 0;
}

static sf_count_t mem_tell(void *u) { return ((mem_io *)u)->pos; }

/* ---- shared reading ---- */

static const char *ext_of(const char *name)
{
    const char *slash = strrchr(name, '/');
    const char *dot = strrchr(slash ? slash : name, '.');
    return dot ? dot + 1 : "";
}

static void describe(SNDFILE *sf, int format, char *out, size_t cap)
{
    SF_FORMAT_INFO maj = {.format = format & SF_FORMAT_TYPEMASK};
    SF_FORMAT_INFO sub = {.format = format & SF_FORMAT_SUBMASK};
    const char *a = "?", *b = "?";
    if (sf_command(sf, SFC_GET_FORMAT_INFO, &maj, sizeof maj) == 0 && maj.name)
        a = maj.name;
    if (sf_command(sf, SFC_GET_FORMAT_INFO, &sub, sizeof sub) == 0 && sub.name)
        b = sub.name;
    snprintf(out, cap, "%s, %s", a, b);
}

/* libsndfile quietly shortens a WAV whose data chunk runs past the end of
 * the file (as soundfile does, so the reference reads it the same way);
 * its log says "data : N (should be M)". Say so. */
static void warn_if_truncated(SNDFILE *sf, const char *name, size_t frames, pg_err *err)
{
    char log[4096];
    log[0] = '\0';
    sf_command(sf, SFC_GET_LOG_INFO, log, sizeof log);
    const char *d = strstr(log, "\ndata : ");
    long long said, should;
    if (d && sscanf(d, "\ndata : %lld (should be %lld)", &said, &should) == 2 && said > should &&
        said != 0xFFFFFFFFLL)
        pg_err_warn(err, "%s: the header declares %lld data bytes but the file holds %lld "
                "(truncated?); using the %zu frames present",
                name, said, should, frames);
}

/* Reads everything from an open handle; closes it. */
static int read_all(pg_audio *a, SNDFILE *sf, const SF_INFO *info, const char *name,
                    const pg_audio_opts *o, pg_err *err)
{
    int rc = -1;
    float *buf = NULL, *mono = NULL;
    int major = info->format & SF_FORMAT_TYPEMASK;
    const char *ext = ext_of(name);

    a->sample_rate = info->samplerate;
    a->channels = info->channels;
    a->format = info->format;
    describe(sf, info->format, a->format_name, sizeof a->format_name);

    /* libsndfile sniffs the content, not the name: an MP3 renamed .wav
     * would decode, with the encoder's delay shifting every feature. */
    if (major == SF_FORMAT_MPEG && strcasecmp(ext, "mp3") != 0) {
        pg_err_fail(err, "%s: contains MP3 (MPEG) data, not %s audio; decode it to WAV "
                     "explicitly if that is intended",
                name, *ext ? ext : "WAV");
        goto out;
    }
    if (info->channels < 1 || info->channels > 256) {
        pg_err_fail(err, "%s: %d channels (expected 1 to 256)", name, info->channels);
        goto out;
    }
    if (info->samplerate <= 0) {
        pg_err_fail(err, "%s: invalid sample rate %d", name, info->samplerate);
        goto out;
    }
    if (o->expected_rate > 0 && info->samplerate != o->expected_rate) {
        pg_err_fail(err, "%s: sample rate %d Hz, expected %d Hz (the reference resamples; "
                     "resample the file to %d Hz first)",
                name, info->samplerate, o->expected_rate, o->expected_rate);
        goto out;
    }
    if (info->frames <= 0) {
        pg_err_fail(err, "%s: contains no audio samples", name);
        goto out;
    }
    if (info->frames != SF_COUNT_MAX && info->frames > (sf_count_t)PG_AUDIO_MAX_FRAMES) {
        pg_err_fail(err, "%s: %lld frames is more than the supported %zu", name,
                (long long)info->frames, PG_AUDIO_MAX_FRAMES);
        goto out;
    }
    size_t declared = info->frames == SF_COUNT_MAX ? PG_AUDIO_MAX_FRAMES : (size_t)info->frames;
    size_t ch_max = PG_AUDIO_MAX_SAMPLES / (size_t)info->channels;
    if (declared > ch_max) {
        if (info->frames != SF_COUNT_MAX) {
            pg_err_fail(err, "%s: %zu frames of %d channels is more than the supported %zu samples",
                    name, declared, info->channels, PG_AUDIO_MAX_SAMPLES);
            goto out;
        }
        declared = ch_max;
    }
    /* Grow with the decoded data rather than trusting the header's count
     * (a corrupt FLAC can claim billions of frames in a few bytes). */
    size_t ch = (size_t)info->channels;
    size_t first = ((size_t)1 << 20) / ch; /* ~4 MB to start with */
    size_t cap = declared < first ? declared : first;
    size_t got = 0;
    buf = malloc(cap * ch * sizeof *buf);
    if (!buf) {
        pg_err_fail(err, "%s: out of memory for %zu frames", name, cap);
        goto out;
    }
    for (;;) {
        if (got == cap) {
            if (cap >= declared)
                break;
            size_t nc = cap * 2 > declared ? declared : cap * 2;
            float *nb = realloc(buf, nc * ch * sizeof *nb);
            if (!nb) {
                pg_err_fail(err, "%s: out of memory for %zu frames", name, nc);
                goto out;
            }
            buf = nb;
            cap = nc;
        }
        sf_count_t r = sf_readf_float(sf, buf + got * ch, (sf_count_t)(cap - got));
        if (r <= 0)
            break;
        got += (size_t)r;
    }
    if (sf_error(sf) != SF_ERR_NO_ERROR) {
        pg_err_fail(err, "%s: decoding failed after %zu of %zu frames: %s", name, got, declared,
                sf_strerror(sf));
        goto out;
    }
    if (info->frames != SF_COUNT_MAX && got < declared) {
        pg_err_fail(err, "%s: truncated or corrupt: the header declares %zu frames, only %zu "
                     "could be decoded",
                name, declared, got);
        goto out;
    }
    if (got == 0) {
        pg_err_fail(err, "%s: contains no audio samples", name);
        goto out;
    }
    warn_if_truncated(sf, name, got, err);
    for (size_t i = 0; i < got * ch; i++)
        if (!isfinite(buf[i])) {
            pg_err_fail(err, "%s: sample %zu of channel %zu is %s (expected finite audio)", name,
                    i / ch, i % ch, isnan(buf[i]) ? "NaN" : "infinite");
            goto out;
        }
    if (ch == 1) {
        mono = buf;
        buf = NULL;
        if (got < cap) {
            float *s = realloc(mono, got * sizeof *s);
            if (s)
                mono = s;
        }
    } else {
        mono = malloc(got * sizeof *mono);
        if (!mono) {
            pg_err_fail(err, "%s: out of memory", name);
            goto out;
        }
        /* numpy's float32 mean over channels: sum in float32, divide. */
        for (size_t i = 0; i < got; i++) {
            const float *f = buf + i * ch;
            float s = f[0];
            for (size_t c = 1; c < ch; c++)
                s += f[c];
            mono[i] = s / (float)ch;
        }
    }
    a->samples = mono;
    mono = NULL;
    a->n = got;
    rc = 0;
out:
    free(buf);
    free(mono);
    sf_close(sf);
    if (rc != 0) {
        free(a->samples);
        memset(a, 0, sizeof *a);
    }
    return rc;
}

/* Reads n bytes at off into buf: 0 when all were read. */
typedef int read_at_fn(void *ctx, uint64_t off, unsigned char *buf, size_t n);

static int file_read_at(void *ctx, uint64_t off, unsigned char *buf, size_t n)
{
    FILE *f = ctx;
    return fseeko(f, (off_t)off, SEEK_SET) != 0 || fread(buf, 1, n, f) != n;
}

static int mem_read_at(void *ctx, uint64_t off, unsigned char *buf, size_t n)
{
    const mem_io *m = ctx;
    if (off > (uint64_t)m->len || n > (uint64_t)m->len - off)
        return -1;
    memcpy(buf, (const unsigned char *)m->buf + off, n);
    return 0;
}

static uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* A RIFF/WAVE file whose 'data' chunk comes before its 'fmt ' chunk (legal
 * RIFF, but libsndfile then reports "No 'data' chunk marker"): the byte
 * offset of that 'data' chunk, or 0 when the file is not shaped so. */
static uint64_t wav_data_before_fmt(read_at_fn *read_at, void *ctx)
{
    unsigned char h[12];
    if (read_at(ctx, 0, h, 12) || memcmp(h, "RIFF", 4) || memcmp(h + 8, "WAVE", 4))
        return 0;
    uint64_t off = 12;
    for (int i = 0; i < 4096; i++) { /* chunk headers, not a scan of the data */
        unsigned char c[8];
        if (read_at(ctx, off, c, 8))
            return 0;
        if (!memcmp(c, "fmt ", 4))
            return 0;
        if (!memcmp(c, "data", 4))
            return off;
        uint64_t size = le32(c + 4);
        off += 8 + size + (size & 1);
    }
    return 0;
}

static int open_failed(const char *name, read_at_fn *read_at, void *ctx, pg_err *err)
{
    uint64_t at = read_at ? wav_data_before_fmt(read_at, ctx) : 0;
    if (at)
        return pg_err_fail(err, "%s: a WAV whose 'data' chunk (at byte %llu) comes before its 'fmt ' "
                           "chunk, which libsndfile cannot read; expected 'fmt ' first (rewrite the "
                           "file, e.g. with sox or ffmpeg)", name, (unsigned long long)at);
    return pg_err_fail(err, "%s: not an audio file libsndfile can read (%s)", name,
                   sf_strerror(NULL));
}

int pg_audio_load(pg_audio *a, const char *path, const pg_audio_opts *o, pg_err *err)
{
    memset(a, 0, sizeof *a);
    struct stat st;
    if (stat(path, &st) != 0)
        return pg_err_fail(err, "%s: cannot open: %s", path, strerror(errno));
    if (S_ISDIR(st.st_mode))
        return pg_err_fail(err, "%s: is a directory, expected an audio file", path);
    if (S_ISREG(st.st_mode) && st.st_size == 0)
        return pg_err_fail(err, "%s: empty file (0 bytes), expected audio", path);
    SF_INFO info;
    memset(&info, 0, sizeof info);
    SNDFILE *sf = sf_open(path, SFM_READ, &info);
    if (!sf) {
        FILE *f = fopen(path, "rb");
        int rc = open_failed(path, f ? file_read_at : NULL, f, err);
        if (f)
            fclose(f);
        return rc;
    }
    return read_all(a, sf, &info, path, o, err);
}

int pg_audio_load_mem(pg_audio *a, const void *buf, size_t len, const char *name,
                      const pg_audio_opts *o, pg_err *err)
{
    memset(a, 0, sizeof *a);
    if (len == 0)
        return pg_err_fail(err, "%s: empty file (0 bytes), expected audio", name);
    mem_io m = {.buf = buf, .len = (sf_count_t)len, .pos = 0};
    SF_VIRTUAL_IO vio = {
        .get_filelen = mem_len, .seek = mem_seek, .read = mem_read, .write = mem_write,
        .tell = mem_tell};
    SF_INFO info;
    memset(&info, 0, sizeof info);
    SNDFILE *sf = sf_open_virtual(&vio, SFM_READ, &info, &m);
    if (!sf)
        return open_failed(name, mem_read_at, &m, err);
    return read_all(a, sf, &info, name, o, err);
}
