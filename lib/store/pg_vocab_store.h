/* pg_vocab_store: word-vector vocabularies kept in the store.
 *
 * A 400 000-word GloVe file is 171 MB of text; parsing it on every run
 * would dominate the text stage. It is imported once (tables vocabulary,
 * vocab_word: word -> index, and vocab_vector: the vectors in index
 * order, a page-sized run of them per row; keyed by the file's content
 * hash), and later runs recognise the file by path, size and modification
 * time without reading it, then fetch only the words a clip needs, one
 * indexed SELECT per distinct token. A changed file (other size or mtime)
 * is hashed again; identical content is not imported twice. */
#ifndef PG_VOCAB_STORE_H
#define PG_VOCAB_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"
#include "store/pg_store.h"
#include "text/pg_vocab.h"

typedef struct pg_vocab_ref {
    int64_t id;          /* vocabulary.id */
    char hash[17];       /* content hash of the file */
    size_t dim;
    size_t words;        /* distinct words */
    size_t duplicates;   /* skipped repeats */
    size_t row_vectors;  /* vectors per vocab_vector row */
    int imported;        /* 1 when this call parsed and imported the file */
    int read_file;       /* 1 when this call read the file (hash or import) */
} pg_vocab_ref;

/* Makes sure the vector file at path is in the store (dim 0: any / infer;
 * else the file must have that dimension). Must be called outside a
 * transaction; imports in one transaction of its own. */
int pg_vocab_store_ensure(pg_store *s, const char *path, size_t dim, pg_vocab_ref *ref,
                          pg_err *err);

/* Looks up a stored vocabulary by content hash: 0 found, 1 none, -1 error. */
int pg_vocab_store_find(pg_store *s, const char *hash, pg_vocab_ref *ref, pg_err *err);

/* Fills out (a fresh vocabulary of ref->dim) with those of the n tokens
 * that the stored vocabulary has, with their stored indices. */
int pg_vocab_store_subset(pg_store *s, const pg_vocab_ref *ref, char *const *tokens, size_t n,
                          pg_vocab *out, pg_err *err);

/* Loads a whole stored vocabulary (in index order). */
int pg_vocab_store_load(pg_store *s, const pg_vocab_ref *ref, pg_vocab *out, pg_err *err);

#endif
