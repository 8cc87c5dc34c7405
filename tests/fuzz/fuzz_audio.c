/* fuzz_audio: audio through libsndfile's virtual I/O (pg_audio_load_mem) on
 * arbitrary bytes, any sample rate accepted so that decoding goes on past
 * the header; loaded audio has samples and they are finite. */
#include "fuzz_target.h"
#include "audio/pg_audio.h"

#include <math.h>

FUZZ_TARGET(audio)
{
    pg_audio a;
    pg_err e = {0};
    pg_audio_opts o;
    pg_audio_opts_default(&o);
    o.expected_rate = 0;
    if (pg_audio_load_mem(&a, data, size, "fuzz.wav", &o, &e) != 0) {
        FUZZ_ASSERT(e.msg[0] != '\0');
        return 0;
    }
    FUZZ_ASSERT(a.n > 0 && a.samples != NULL && a.sample_rate > 0);
    for (size_t i = 0; i < a.n; i++)
        FUZZ_ASSERT(isfinite(a.samples[i]));
    pg_audio_free(&a);
    return 0;
}
