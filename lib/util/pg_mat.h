/* pg_mat: a dense row-major float32 matrix that owns its buffer.
 *
 * Every per-clip feature is one of these (rows = frames, cols = channels);
 * it is also what the store reads and writes as a BLOB. */
#ifndef PG_MAT_H
#define PG_MAT_H

#include <stddef.h>
#include "util/pg_err.h"

typedef struct pg_mat {
    size_t rows;   /* frames (or samples); may be 0 */
    size_t cols;   /* channels; may be 0 only together with rows == 0 */
    float *data;   /* rows*cols values, row-major; NULL when empty */
} pg_mat;

/* Allocates a zeroed rows x cols matrix. Refuses sizes whose byte count
 * would overflow or exceed PG_MAT_MAX_BYTES. */
#define PG_MAT_MAX_BYTES ((size_t)1 << 34)
int pg_mat_init(pg_mat *m, size_t rows, size_t cols, pg_err *err);
void pg_mat_free(pg_mat *m);

static inline float *pg_mat_row(const pg_mat *m, size_t r) { return m->data + r * m->cols; }

/* A list of column labels owned by the list. */
typedef struct pg_mat_labels {
    size_t n;
    char **names;
} pg_mat_labels;

int pg_mat_labels_init(pg_mat_labels *l, size_t n, pg_err *err);
/* Sets label i to a printf-formatted string. */
int pg_mat_labels_setf(pg_mat_labels *l, size_t i, pg_err *err, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
void pg_mat_labels_free(pg_mat_labels *l);
/* Index of a label, or -1. */
long pg_mat_labels_find(const pg_mat_labels *l, const char *name);

#endif
