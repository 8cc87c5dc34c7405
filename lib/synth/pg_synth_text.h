/* pg_synth_text: the transcripts and the word-vector file of the synthetic
 * dataset.
 *
 * A transcript lists one role's words as `start<TAB>end<TAB>word` lines
 * (GENEA layout, no header), times rounded to the session's 2 or 3
 * decimals with trailing zeros dropped ("0", "1.2", "3.456"), in time
 * order; the times are the word's first syllable onset and last syllable
 * end, so they match the audio. The vector file is in GloVe text format
 * (a word and 50 values per line, no header): it covers the tokens (SPEC
 * §4 tokenisation) of the vocabulary except multi-word and hyphenated
 * entries and about one content word in eight (so transcripts have
 * out-of-vocabulary words, as with the real glove.6B), plus common words
 * the generator never says. Values are deterministic per word (they do not
 * depend on the seed): a class centroid (function, content, contraction,
 * filler, discourse, backchannel, extra) plus a per-word part. */
#ifndef PG_SYNTH_TEXT_H
#define PG_SYNTH_TEXT_H

#include <stddef.h>
#include "util/pg_err.h"
#include "synth/pg_synth_timeline.h"
#include "synth/pg_synth_vocab.h"

#define PG_SYNTH_VECTOR_DIM 50

/* The transcript of role's words, malloc'ed (may be empty: *len == 0). */
int pg_synth_text_tsv(const pg_synth_timeline *tl, int role, char **out, size_t *len,
                      pg_err *err);

/* The lookup token of a transcript word as SPEC §4 makes it (ASCII): one
 * trailing `: ? ; , ! .` dropped, then the last two characters if the
 * token is longer than 2 and its second-to-last is an apostrophe, then
 * lower case. Writes at most cap-1 bytes and a NUL. */
void pg_synth_text_token(const char *word, char *out, size_t cap);

/* 1 when the vector file has a vector for this vocabulary entry's token. */
int pg_synth_text_has_vector(const pg_synth_vword *w);

/* The vector file, malloc'ed. */
int pg_synth_text_vectors(const pg_synth_vocab *v, char **out, size_t *len, pg_err *err);

#endif
