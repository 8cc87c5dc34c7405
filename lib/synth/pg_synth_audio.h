/* pg_synth_audio: speech-like audio of one role of a synthetic session.
 *
 * A source-filter voice: a glottal pulse train (Rosenberg pulse shape, its
 * derivative as the radiated flow) at the syllable pitch contour with 1 %
 * period jitter and a little aspiration noise, shaped by three formant
 * resonators (the syllable's vowel, scaled by the speaker's vocal tract,
 * interpolated at syllable boundaries), times a syllable envelope (raised-
 * cosine rise to the syllable's peak, smooth decay) over a low voicing
 * floor that keeps a phrase continuous; consonant onsets add a short
 * noise burst (plosive) or a high-passed hiss (fricative). Each phrase is
 * normalised to a peak of 0.7 x its loudness, so louder (stressed)
 * syllables are louder in the file. Samples outside the role's own phrases
 * are exact zeros: the listener's clip is silent except for its own
 * backchannels. The output is 44.1 kHz mono PCM16 of tl->samples samples
 * (= frames x 1470). */
#ifndef PG_SYNTH_AUDIO_H
#define PG_SYNTH_AUDIO_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"
#include "synth/pg_synth_timeline.h"

/* Renders role's speech into pcm[0 .. tl->samples-1]. */
int pg_synth_audio_render(const pg_synth_timeline *tl, int role, int16_t *pcm, pg_err *err);

/* Writes n PCM16 samples as a 44.1 kHz mono WAV file (libsndfile),
 * through a temporary file renamed into place. */
int pg_synth_audio_write(const char *path, const int16_t *pcm, size_t n, pg_err *err);

#endif
