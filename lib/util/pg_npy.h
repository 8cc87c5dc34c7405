/* pg_npy: NumPy .npy files (format 1.0/2.0/3.0), 1-D or 2-D, C order
 * (Fortran-ordered arrays are transposed to row-major on reading).
 *
 * The interchange format with Python users and the reference fixtures.
 * Reading accepts little-endian f4, f8, i4, i8, u1, b1 and converts to
 * double; writing produces float32 ('<f4'), float64 or int64. */
#ifndef PG_NPY_H
#define PG_NPY_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"

typedef struct pg_npy {
    int ndim;        /* 1 or 2 (0-d arrays are read as 1-D of length 1) */
    size_t rows;     /* shape[0] */
    size_t cols;     /* shape[1], or 1 for 1-D arrays */
    double *data;    /* rows*cols values */
} pg_npy;

int pg_npy_read(pg_npy *a, const char *path, pg_err *err);
/* Parses an in-memory .npy image (used for .npz members and fuzzing). */
int pg_npy_parse(pg_npy *a, const void *buf, size_t len, const char *name, pg_err *err);
void pg_npy_free(pg_npy *a);

/* Serialises into a freshly malloc'ed buffer (*out, *out_len). ndim 1 writes
 * shape (rows,), ndim 2 (rows, cols). */
int pg_npy_encode_f32(void **out, size_t *out_len, int ndim, size_t rows, size_t cols,
                      const float *data, pg_err *err);
int pg_npy_encode_f64(void **out, size_t *out_len, int ndim, size_t rows, size_t cols,
                      const double *data, pg_err *err);
int pg_npy_encode_i64(void **out, size_t *out_len, int ndim, size_t rows, size_t cols,
                      const int64_t *data, pg_err *err);

int pg_npy_write_f32(const char *path, int ndim, size_t rows, size_t cols, const float *data,
                     pg_err *err);

#endif
