/* pg_phrase: phrases of a transcript (SPEC §4, the reference's get_borders).
 *
 * A new phrase starts at a row whose pause (its start minus the previous
 * row's end, in double precision as pandas subtracts) exceeds the
 * threshold (0.5 s for the VQ-VAE segments). A phrase runs from its first
 * row's start to its *last* row's end (pandas groupby first/last, not a
 * max). An empty transcript has no phrases. */
#ifndef PG_PHRASE_H
#define PG_PHRASE_H

#include <stddef.h>
#include "util/pg_err.h"
#include "text/pg_tsv.h"

#define PG_PHRASE_PAUSE 0.5

typedef struct pg_phrase {
    double start_s;    /* first row's start */
    double end_s;      /* last row's end */
    size_t first_row;  /* 0-based TSV rows, inclusive */
    size_t last_row;
} pg_phrase;

/* *out is malloc'ed (NULL when there are none); free() it. */
int pg_phrases(const pg_tsv *t, double pause, pg_phrase **out, size_t *n, pg_err *err);

#endif
