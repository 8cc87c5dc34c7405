/* pg_mat: see pg_mat.h. */
#include "util/pg_mat.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int pg_mat_init(pg_mat *m, size_t rows, size_t cols, pg_err *err)
{
    m->rows = rows;
    m->cols = cols;
    m->data = NULL;
    if (rows == 0 || cols == 0)
        return 0;
    if (rows > PG_MAT_MAX_BYTES / sizeof(float) / cols)
        return pg_err_fail(err, "matrix of %zu x %zu values is too large", rows, cols);
    m->data = calloc(rows * cols, sizeof(float));
    if (!m->data)
        return pg_err_fail(err, "out of memory allocating a %zu x %zu matrix", rows, cols);
    return 0;
}

void pg_mat_free(pg_mat *m)
{
    if (!m)
        return;
    free(m->data);
    m->data = NULL;
    m->rows = m->cols = 0;
}

int pg_mat_labels_init(pg_mat_labels *l, size_t n, pg_err *err)
{
    l->n = n;
    l->names = NULL;
    if (n == 0)
        return 0;
    l->names = calloc(n, sizeof *l->names);
    if (!l->names)
        return pg_err_fail(err, "out of memory allocating %zu labels", n);
    return 0;
}

int pg_mat_labels_setf(pg_mat_labels *l, size_t i, pg_err *err, const char *fmt, ...)
{
    char buf[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    char *s = strdup(buf);
    if (!s)
        return pg_err_fail(err, "out of memory");
    free(l->names[i]);
    l->names[i] = s;
    return 0;
}

void pg_mat_labels_free(pg_mat_labels *l)
{
    if (!l)
        return;
    for (size_t i = 0; i < l->n && l->names; i++)
        free(l->names[i]);
    free(l->names);
    l->names = NULL;
    l->n = 0;
}

long pg_mat_labels_find(const pg_mat_labels *l, const char *name)
{
    for (size_t i = 0; i < l->n; i++)
        if (l->names[i] && strcmp(l->names[i], name) == 0)
            return (long)i;
    return -1;
}
