/* pg_glove_align: word vectors per motion frame from a transcript (SPEC §4).
 *
 * The reference's Vocab.encode_tsv: T'' = ceil(fps * end of the last row)
 * frames of padding (index 0, zeros); each row, in file order, fills frames
 * [ceil(fps*start), ceil(fps*end)) (double products, as Python's math.ceil)
 * with its token's vector, or the unknown vector (index 1, ones), later
 * rows overwriting earlier ones.
 *
 * Deviation (documented): when a row ends after the last row's end, the
 * reference's numpy assignment fails and its process_text.py stores a
 * single zero row for the whole clip; here T'' grows to cover every row and
 * a warning names the first such row. (A one-frame row past the end does
 * not fail in numpy, a length-1 array broadcasts: it is dropped, as there.)
 * An empty transcript gives 0 frames. */
#ifndef PG_GLOVE_ALIGN_H
#define PG_GLOVE_ALIGN_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"
#include "util/pg_mat.h"
#include "text/pg_tsv.h"
#include "text/pg_vocab.h"

typedef struct pg_glove_row {
    char *token;          /* lookup token (pg_token_new, or "nan" when missing) */
    int64_t start_frame;  /* ceil(fps * start) */
    int64_t end_frame;    /* ceil(fps * end); the row fills [start_frame, end_frame) */
    int64_t vocab_idx;    /* 1 unknown, >= 2 a vocabulary word */
    int known;            /* vocab_idx >= 2 */
} pg_glove_row;

typedef struct pg_glove {
    pg_mat frames;        /* T'' x dim */
    size_t n;             /* rows (= the transcript's) */
    pg_glove_row *rows;
    size_t past_end;      /* rows ending after the last row's end (the deviation) */
    size_t known;         /* rows whose token is in the vocabulary */
} pg_glove;

/* Tokens of every row, in order (n = t->n); free with pg_glove_align_tokens_free. */
int pg_glove_align_tokens(const pg_tsv *t, char ***tokens, pg_err *err);
void pg_glove_align_tokens_free(char **tokens, size_t n);

/* Aligns a transcript with a vocabulary at fps frames per second (30).
 * `name` (the TSV path) names rows in warnings. The vocabulary's indices
 * are used as they are (a store subset keeps the file's indices). */
int pg_glove_align(const pg_tsv *t, const pg_vocab *v, double fps, const char *name,
                   pg_glove *out, pg_err *err);
void pg_glove_align_free(pg_glove *g);

#endif
