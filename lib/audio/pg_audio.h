/* pg_audio: reading speech audio into mono float32 samples.
 *
 * Any container libsndfile reads (WAV PCM 16/24/32-bit or float,
 * WAVE_FORMAT_EXTENSIBLE, RF64, AIFF, FLAC, ...). Integer PCM is scaled as
 * libsndfile and soundfile (hence librosa) do: int16 / 32768, int24 /
 * 2^23, int32 / 2^31. Several channels are averaged in float32 like
 * numpy's mean. The GENEA data is all 44.1 kHz; the reference silently
 * resamples other rates, so here another rate is an error unless the caller
 * accepts any rate (then the samples are returned at their own rate).
 *
 * A file that is not audio (empty, text, an MP3 renamed .wav, a truncated
 * or corrupt FLAC, NaN/Inf float samples, no samples at all) fails with a
 * message naming the file; nothing is half-loaded. */
#ifndef PG_AUDIO_H
#define PG_AUDIO_H

#include <stddef.h>
#include "util/pg_err.h"

#define PG_AUDIO_RATE 44100
/* At most 2^31 samples per channel (13.5 h at 44.1 kHz). */
#define PG_AUDIO_MAX_FRAMES ((size_t)1 << 31)
/* At most 2^32 samples over all channels (16 GiB of float32). */
#define PG_AUDIO_MAX_SAMPLES ((size_t)1 << 32)

typedef struct pg_audio_opts {
    int expected_rate; /* 44100; 0 accepts any rate */
} pg_audio_opts;

void pg_audio_opts_default(pg_audio_opts *o);

typedef struct pg_audio {
    float *samples;      /* n mono samples */
    size_t n;
    int sample_rate;
    int channels;        /* of the file (before averaging) */
    int format;          /* libsndfile SF_FORMAT_* (major | subtype) */
    char format_name[96];/* e.g. "WAV (Microsoft), Signed 16 bit PCM" */
} pg_audio;

int pg_audio_load(pg_audio *a, const char *path, const pg_audio_opts *o, pg_err *err);
/* The same from memory (libsndfile virtual I/O); name is used in messages
 * and, like a path, its extension is compared with the content. */
int pg_audio_load_mem(pg_audio *a, const void *buf, size_t len, const char *name,
                      const pg_audio_opts *o, pg_err *err);
void pg_audio_free(pg_audio *a);

#endif
