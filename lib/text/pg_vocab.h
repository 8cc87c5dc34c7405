/* pg_vocab: word vectors (GloVe / word2vec text files) and their lookup.
 *
 * File format: one `word v1 ... vD` per line, fields split on ASCII
 * whitespace; an optional word2vec header line `count dim`. D is given or
 * taken from the first vector line; a line with another number of values,
 * or a value that is not a finite number, is an error naming its line.
 *
 * Indices follow the reference's Vocab: 0 = padding (zeros), 1 = unknown
 * (ones), then the file's words in file order from 2. A duplicate word
 * would shift every later index in the reference (its dict keeps the last
 * index while the weight list keeps growing); here the first occurrence
 * wins, the duplicate takes no index, and a warning names its line.
 *
 * Vectors are held as float32: each value is the float nearest to the
 * double Python's float() reads (what the store keeps). Lookup is an
 * open-addressing hash table (linear probing, load <= 1/2). A pg_vocab
 * can also be filled word by word (pg_vocab_add) with indices from
 * elsewhere, e.g. the subset of a stored vocabulary that a clip needs. */
#ifndef PG_VOCAB_H
#define PG_VOCAB_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"

#define PG_VOCAB_PAD 0
#define PG_VOCAB_UNK 1
#define PG_VOCAB_MAX_DIM 100000

typedef struct pg_vocab {
    size_t dim;         /* values per vector (> 0) */
    size_t n;           /* words held */
    size_t cap;         /* allocated words */
    int64_t *index;     /* n vocabulary indices (>= 2) */
    float *vec;         /* n * dim values, word-major */
    size_t *off;        /* n offsets of the words in text */
    uint32_t *len;      /* n word lengths in bytes */
    char *text;         /* the words, each NUL-terminated */
    size_t text_len, text_cap;
    uint64_t *slot;     /* nslot entries: 0 empty, else hash tag | word position + 1 */
    size_t nslot;       /* a power of two, >= 2 * n */
    size_t duplicates;  /* words pg_vocab_add refused because present */
    size_t header_count;/* the word2vec header's count, 0 without a header */
} pg_vocab;

/* An empty vocabulary of dim values per word. */
int pg_vocab_init(pg_vocab *v, size_t dim, pg_err *err);
void pg_vocab_free(pg_vocab *v);

/* Adds a word (len bytes) with its index and dim values. Returns 0 when
 * added, 1 when the word is already present (nothing changes), -1 on error. */
int pg_vocab_add(pg_vocab *v, const char *word, size_t len, int64_t index, const float *vec,
                 pg_err *err);

/* Position of a word (0 .. n-1), or -1 when absent. */
long pg_vocab_find(const pg_vocab *v, const char *word, size_t len);
static inline const char *pg_vocab_word(const pg_vocab *v, size_t i) { return v->text + v->off[i]; }
static inline const float *pg_vocab_vec(const pg_vocab *v, size_t i) { return v->vec + i * v->dim; }

/* Parses a vector file image (len bytes). dim 0 infers it. Messages start
 * with `name:line:`. Duplicates are counted in v->duplicates and warned. */
int pg_vocab_parse(pg_vocab *v, const char *buf, size_t len, const char *name, size_t dim,
                   pg_err *err);
int pg_vocab_load(pg_vocab *v, const char *path, size_t dim, pg_err *err);

/* Parses one decimal number at *p (stops at whitespace or end), as
 * Python's float() would read it, rounded to float32. 0 ok (p advanced),
 * -1 not a number or not finite as float32. Exposed for tests. */
int pg_vocab_parse_value(const char **p, const char *end, float *out);

#endif
