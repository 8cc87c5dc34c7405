/* pg_segment: gesture pieces and beat blocks for the VQ-VAE (SPEC §5).
 *
 * Training (the reference's process_vqvae.py): the phrases of a clip, in
 * samples (seconds * 44100 kept fractional, truncated at the end), are cut
 * at the silences that start inside them; each piece's audio gets its own
 * beats; the beats are corrected (start from [0] when there are none, keep
 * a beat only >= 9 frames after the last kept one) and the motion between
 * consecutive kept beats makes the blocks (9..18 frames). A kept beat more
 * than 18 frames after the previous one is an assertion that ends the whole
 * reference run; here the piece is marked skipped with the reason and the
 * other pieces go on.
 *
 * The reference cuts a phrase holding several silences into overlapping
 * pieces ([start, s_k.first] and [s_k.last, end] for every silence k):
 * PG_CUT_REFERENCE (default) reproduces that, PG_CUT_SPLIT cuts the phrase
 * into the non-overlapping pieces between its silences.
 *
 * Inference (the reference's vqvae_inference.py, per main-agent clip):
 * the main agent's phrases (truncated to samples, those ending after
 * T*hop dropped, not cut at silences) and the gaps between them cover
 * [0, T*hop); each interval takes the beats of the active speaker's audio
 * (main agent in a phrase, interlocutor in a gap), with beats forced at 0
 * and at the interval's frame count and extra beats every 9 frames while a
 * gap exceeds 18, so its blocks (1..18 frames) cover every frame once.
 *
 * Frames of a piece [s, e) (samples) are [s/hop, e/hop) (integer
 * division), clipped to the motion's frame count as numpy slicing does;
 * beats are piece-local envelope frames. The beat tracker is a callback so
 * that tests can feed recorded beats and the executables pg_beat. */
#ifndef PG_SEGMENT_H
#define PG_SEGMENT_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"
#include "text/pg_phrase.h"

enum { PG_CUT_REFERENCE = 0, PG_CUT_SPLIT = 1 };
enum { PG_SEG_TRAIN = 0, PG_SEG_INFER = 1 };
enum { PG_SPEAKER_SELF = 0, PG_SPEAKER_OTHER = 1 }; /* infer: main agent / interlocutor */

typedef struct pg_segment_opts {
    double sample_rate; /* 44100 */
    int64_t hop;        /* samples per motion frame: 1470 */
    int64_t min_beat;   /* 9 frames */
    int64_t max_beat;   /* 18 frames */
    int64_t min_piece;  /* 100 samples: shorter cut pieces are dropped */
    int cut;            /* PG_CUT_REFERENCE */
} pg_segment_opts;

void pg_segment_opts_default(pg_segment_opts *o);

/* The beat tracker: tempo and beats (increasing envelope frames) of n
 * mono samples. *frames is malloc'ed by the callback (NULL when none). */
typedef int (*pg_beat_fn)(void *ctx, const float *samples, size_t n, double *tempo,
                          int64_t **frames, size_t *nframes, pg_err *err);

typedef struct pg_piece {
    int64_t start_sample, end_sample; /* [start, end) of the clip's audio */
    int64_t start_frame, end_frame;   /* motion frames [start, end) */
    int speaker;                      /* whose audio gave the beats (PG_SPEAKER_*) */
    double tempo;                     /* of the piece's audio */
    size_t n_raw;
    int64_t *raw;                     /* tracker beats, piece-local */
    size_t n_beats;
    int64_t *beats;                   /* corrected beats, piece-local */
    int skipped;                      /* training: a beat gap > max_beat, or no audio */
    char reason[160];                 /* why it was skipped */
} pg_piece;

typedef struct pg_block {
    size_t piece;                     /* index into pieces */
    int64_t beat_start, beat_end;     /* piece-local frames */
    int64_t start_frame, end_frame;   /* global motion frames [start, end) */
} pg_block;

typedef struct pg_segments {
    size_t n_pieces;
    pg_piece *pieces;
    size_t n_blocks;
    pg_block *blocks;
    size_t n_skipped;                 /* training pieces skipped */
    size_t pieces_cap, blocks_cap;    /* allocated entries */
} pg_segments;

void pg_segments_free(pg_segments *s);

/* Training pieces in samples from phrases and silences ([first, last]
 * inclusive, sorted). *out is malloc'ed pairs [start, end) (NULL if none). */
int pg_segment_split_borders(const pg_phrase *ph, size_t nph, const int64_t *sil_first,
                     const int64_t *sil_last, size_t nsil, const pg_segment_opts *o,
                     int64_t (**out)[2], size_t *n, pg_err *err);

/* Beat corrections (see above). *out malloc'ed. Training returns 1 (with
 * gap_from and gap_to: the kept beat and the beat too far after it) when a
 * gap exceeds max_beat; 0 otherwise; -1 on error. */
int pg_segment_beats_correct_train(const int64_t *raw, size_t n, const pg_segment_opts *o,
                           int64_t **out, size_t *nout, int64_t *gap_from, int64_t *gap_to,
                           pg_err *err);
int pg_segment_beats_correct_infer(const int64_t *raw, size_t n, int64_t frames,
                           const pg_segment_opts *o, int64_t **out, size_t *nout, pg_err *err);

/* Appends one piece [start, end) of `audio` (n_audio samples) cut from a
 * motion of `motion_frames` frames: tracks its beats, corrects them for
 * `mode` and appends its blocks. */
int pg_segments_add_piece(pg_segments *s, int mode, int speaker, int64_t start, int64_t end,
                          const float *audio, size_t n_audio, int64_t motion_frames,
                          const pg_segment_opts *o, pg_beat_fn beats, void *beat_ctx,
                          pg_err *err);

/* Training pieces and blocks of one clip (its phrases, silences, audio)
 * for a motion of motion_frames frames. The reference skips a clip unless
 * n_audio / hop == motion_frames (exactly); that check is the caller's. */
int pg_segment_train(const pg_phrase *ph, size_t nph, const int64_t *sil_first,
                     const int64_t *sil_last, size_t nsil, const float *audio, size_t n_audio,
                     int64_t motion_frames, const pg_segment_opts *o, pg_beat_fn beats,
                     void *beat_ctx, pg_segments *out, pg_err *err);

/* Inference blocks of a main-agent clip: its phrases, both roles' audio
 * (each at least T*hop samples), T = the interlocutor's motion frames. */
int pg_segment_infer(const pg_phrase *main_ph, size_t nph, const float *main_audio,
                     size_t n_main, const float *inter_audio, size_t n_inter, int64_t frames,
                     const pg_segment_opts *o, pg_beat_fn beats, void *beat_ctx,
                     pg_segments *out, pg_err *err);

#endif
