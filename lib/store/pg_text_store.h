/* pg_text_store: a transcript's rows (schemas: word, phrase). pg-text
 * replaces them per clip inside its write transaction; pg-blocks reads the
 * phrases back to cut pieces. */
#ifndef PG_TEXT_STORE_H
#define PG_TEXT_STORE_H

#include "store/pg_store.h"
#include "text/pg_glove_align.h"
#include "text/pg_phrase.h"
#include "text/pg_tsv.h"

/* Replaces the clip's word rows: row i of t with its alignment g->rows[i]. */
int pg_text_store_put_words(pg_store *s, int64_t clip, const pg_tsv *t, const pg_glove *g,
                            pg_err *err);
/* Replaces the clip's phrase rows with ph[0..n). */
int pg_text_store_put_phrases(pg_store *s, int64_t clip, const pg_phrase *ph, size_t n,
                              pg_err *err);
/* The clip's phrases in order (*ph NULL and *n 0 when it has none); free(*ph). */
int pg_text_store_get_phrases(pg_store *s, int64_t clip, pg_phrase **ph, size_t *n, pg_err *err);

#endif
