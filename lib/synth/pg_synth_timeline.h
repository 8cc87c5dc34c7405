/* pg_synth_timeline: who says what when in one synthetic dyadic session.
 *
 * A session is a conversation between two speakers (role 0 = the main
 * agent, role 1 = the interlocutor) taking turns: a turn is 1-3 phrases of
 * one speaker; phrases are words; words are syllables. Everything the
 * other generators need is here as plain data, a pure function of the
 * session seed: the audio renders the syllables (pitch, loudness, vowel),
 * the motion follows the stressed syllables and phrase ends, the TSV lists
 * the words. Times are seconds from the start of the clip; both roles'
 * clips share the timeline (they are synchronised recordings).
 *
 * Shape of the conversation (docs/builtin-dataset.md has the details):
 * turns alternate between the roles with a gap of 0.25-0.9 s (10 % of
 * turns overlap the previous one by 0.05-0.3 s); inside a turn, phrases
 * are separated by pauses of 0.2-1.0 s (40 % longer than 0.5 s); the
 * listener occasionally says a one-word backchannel ("yeah", "mhm") in a
 * pause of the speaker. Speaking rate is about 4.5 syllables per second
 * inside phrases. */
#ifndef PG_SYNTH_TIMELINE_H
#define PG_SYNTH_TIMELINE_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"
#include "synth/pg_synth_vocab.h"

#define PG_SYNTH_MAIN 0
#define PG_SYNTH_INTERLOC 1
#define PG_SYNTH_FPS 30
#define PG_SYNTH_RATE 44100
#define PG_SYNTH_HOP 1470 /* audio samples per motion frame */

/* Vowels (formant sets) of the audio: i e a o u and schwa. */
enum { PG_SYNTH_NVOWELS = 6, PG_SYNTH_SCHWA = 5 };
/* Syllable onsets. */
enum { PG_SYNTH_ONSET_NONE = 0, PG_SYNTH_ONSET_PLOSIVE, PG_SYNTH_ONSET_FRICATIVE };
/* Which arms gesture during a phrase. */
enum { PG_SYNTH_HANDS_NONE = 0, PG_SYNTH_HANDS_RIGHT = 1, PG_SYNTH_HANDS_LEFT = 2,
       PG_SYNTH_HANDS_BOTH = 3 };

/* A speaker's constant traits (one actor across sessions). */
typedef struct pg_synth_speaker {
    int id;               /* two-digit actor id, as in metadata.csv */
    int has_fingers;      /* 1: finger joints animated (fingers_incl) */
    double f0;            /* base pitch, Hz (90-220) */
    double formant_scale; /* vocal-tract scale of the formants (1.0-1.18) */
    double rate;          /* syllables per second inside phrases (4.0-5.0) */
    double loudness;      /* overall speech level (0.75-1.0) */
    double gesture;       /* gesture amplitude scale (0.75-1.25) */
    double p_right;       /* probability that a phrase is gestured with the right arm only */
    double p_left;        /* ... the left arm only; both arms otherwise */
} pg_synth_speaker;

typedef struct pg_synth_syllable {
    double start;       /* onset of the syllable (its consonant, if any) */
    double vowel_start; /* start of the voiced nucleus */
    double peak;        /* time of the loudness maximum */
    double end;         /* end of voicing */
    double loud;        /* peak amplitude, 0..1 (stressed ~2x unstressed) */
    double f0;          /* pitch at the peak, Hz */
    int stressed;       /* 1 for the word's stressed syllable */
    int vowel;          /* 0..PG_SYNTH_NVOWELS-1 */
    int onset;          /* PG_SYNTH_ONSET_* */
    size_t word;        /* index into words */
} pg_synth_syllable;

#define PG_SYNTH_WORD_MAX 40

typedef struct pg_synth_word {
    double start, end;  /* first syllable start, last syllable end */
    size_t vocab;       /* index into the vocabulary */
    char text[PG_SYNTH_WORD_MAX]; /* as written in the transcript: case, punctuation */
    size_t first_syl, nsyl;
    size_t phrase;
} pg_synth_word;

typedef struct pg_synth_phrase {
    int role;           /* PG_SYNTH_MAIN or PG_SYNTH_INTERLOC */
    int backchannel;    /* 1: a listener's one-word response */
    int question;       /* 1: ends with '?' and a rising pitch */
    int hands;          /* PG_SYNTH_HANDS_* (NONE for backchannels) */
    double start, end;  /* first word start, last word end */
    double gain;        /* phrase loudness factor (0.75-1.0) */
    size_t first_word, nwords;
} pg_synth_phrase;

typedef struct pg_synth_turn {
    int role;
    double start, end;
} pg_synth_turn;

typedef struct pg_synth_timeline {
    size_t frames;      /* motion frames (30 fps) */
    size_t samples;     /* audio samples = frames * 1470 */
    double seconds;     /* frames / 30 */
    uint64_t seed;      /* the session's seed (audio and motion derive theirs from it) */
    int time_decimals;  /* 2 or 3: how the transcript rounds its times */
    pg_synth_speaker speaker[2];
    pg_synth_turn *turns;
    size_t nturns;
    pg_synth_phrase *phrases; /* sorted by start time, both roles */
    size_t nphrases;
    pg_synth_word *words;     /* phrase by phrase, in phrase order */
    size_t nwords;
    pg_synth_syllable *syls;  /* word by word */
    size_t nsyls;
} pg_synth_timeline;

/* Traits of a speaker drawn from (seed, id): the same actor sounds and
 * moves the same in every session of a dataset. */
void pg_synth_timeline_speaker_make(pg_synth_speaker *s, uint64_t seed, int id);

/* Builds a session of `frames` frames (>= 30) between two speakers from
 * the session seed. The vocabulary must outlive nothing: word texts are
 * copied. Fails only when out of memory. */
int pg_synth_timeline_make(pg_synth_timeline *tl, const pg_synth_vocab *v, uint64_t seed,
                           size_t frames, const pg_synth_speaker *main_agent,
                           const pg_synth_speaker *interloc, pg_err *err);
void pg_synth_timeline_free(pg_synth_timeline *tl);

/* 1 when `role` has a syllable overlapping [t0, t1]. */
int pg_synth_timeline_speaking(const pg_synth_timeline *tl, int role, double t0, double t1);

#endif
