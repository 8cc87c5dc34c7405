/* pg_tsv: GENEA transcripts, `start<TAB>end<TAB>word` per line, no header.
 *
 * Read as the reference reads them (pandas read_csv, sep='\t', 3 names):
 * words keep their punctuation and inner spaces ("it is"), blank and
 * whitespace-only lines are skipped, a field starting with '"' is quoted,
 * and a word that pandas reads as missing (empty, a missing third field,
 * or one of pandas 1.5's NA strings: NA, null, nan, NaN, NULL, N/A, ...)
 * is flagged `missing`; its lookup token is then "nan" (str(float('nan'))).
 *
 * Where pandas would silently produce something the reference then trips
 * over (a non-numeric or missing time, NaN/Inf, negative times or times
 * beyond a day, end before start, extra fields, binary data), this reader
 * fails with
 * "file:line: what was expected". An empty file is valid: zero rows. */
#ifndef PG_TSV_H
#define PG_TSV_H

#include <stddef.h>
#include "util/pg_err.h"

#define PG_TSV_MAX_BYTES ((size_t)256 << 20) /* a transcript is kilobytes */
/* Times beyond a day are refused: they would only size a huge frame matrix. */
#define PG_TSV_MAX_SECONDS 86400.0

typedef struct pg_tsv_row {
    double start;  /* seconds, finite, 0 .. PG_TSV_MAX_SECONDS */
    double end;    /* seconds, >= start */
    char *word;    /* as written (UTF-8, NUL-terminated; "" for a missing field) */
    int missing;   /* 1 when pandas reads the word as NaN */
    size_t line;   /* 1-based line of the row in the file */
} pg_tsv_row;

typedef struct pg_tsv {
    size_t n;          /* rows */
    pg_tsv_row *rows;  /* n rows in file order */
} pg_tsv;

/* Reads a TSV file; messages start with the path. */
int pg_tsv_read(pg_tsv *t, const char *path, pg_err *err);
/* Parses an in-memory transcript (len bytes); `name` prefixes messages. */
int pg_tsv_parse(pg_tsv *t, const char *buf, size_t len, const char *name, pg_err *err);
void pg_tsv_free(pg_tsv *t);

/* 1 when pandas 1.5 (default na_values) reads this field as missing. */
int pg_tsv_is_na(const char *field);

#endif
