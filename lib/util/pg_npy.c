/* pg_npy: see pg_npy.h. The header is a Python dict literal; we parse only
 * the three keys NumPy writes and reject anything we cannot represent. */
#include "util/pg_npy.h"
#include "util/pg_file.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *find_key(const char *h, const char *key)
{
    const char *p = strstr(h, key);
    if (!p)
        return NULL;
    p += strlen(key);
    while (*p == ' ' || *p == ':')
        p++;
    return p;
}

int pg_npy_parse(pg_npy *a, const void *buf, size_t len, const char *name, pg_err *err)
{
    const unsigned char *b = buf;
    a->ndim = 0;
    a->rows = a->cols = 0;
    a->data = NULL;
    if (len < 10 || memcmp(b, "\x93NUMPY", 6) != 0)
        return pg_err_fail(err, "%s: expected a .npy file (magic \\x93NUMPY)", name);
    int major = b[6];
    size_t hlen, hoff;
    if (major == 1) {
        hlen = (size_t)b[8] | ((size_t)b[9] << 8);
        hoff = 10;
    } else if (major == 2 || major == 3) {
        if (len < 12)
            return pg_err_fail(err, "%s: truncated .npy header", name);
        hlen = (size_t)b[8] | ((size_t)b[9] << 8) | ((size_t)b[10] << 16) | ((size_t)b[11] << 24);
        hoff = 12;
    } else {
        return pg_err_fail(err, "%s: unsupported .npy version %d", name, major);
    }
    if (hlen > len - hoff || hlen > 65536)
        return pg_err_fail(err, "%s: truncated .npy header", name);
    char *h = malloc(hlen + 1);
    if (!h)
        return pg_err_fail(err, "%s: out of memory", name);
    memcpy(h, b + hoff, hlen);
    h[hlen] = '\0';

    int rc = -1;
    const char *d = find_key(h, "'descr'");
    const char *fo = find_key(h, "'fortran_order'");
    const char *sh = find_key(h, "'shape'");
    if (!d || !fo || !sh) {
        pg_err_fail(err, "%s: .npy header lacks descr, fortran_order or shape", name);
        goto out;
    }
    /* Fortran order (numpy writes it for transposed arrays): read, then
     * transpose into row-major below. */
    int fortran = strncmp(fo, "True", 4) == 0;
    if (!fortran && strncmp(fo, "False", 5) != 0) {
        pg_err_fail(err, "%s: malformed fortran_order in the .npy header", name);
        goto out;
    }
    char descr[8] = {0};
    if (*d != '\'' || sscanf(d + 1, "%7[^']", descr) != 1) {
        pg_err_fail(err, "%s: cannot read the .npy dtype", name);
        goto out;
    }
    size_t esz;
    char kind;
    if (!strcmp(descr, "<f8")) { esz = 8; kind = 'f'; }
    else if (!strcmp(descr, "<f4")) { esz = 4; kind = 'f'; }
    else if (!strcmp(descr, "<i8")) { esz = 8; kind = 'i'; }
    else if (!strcmp(descr, "<i4")) { esz = 4; kind = 'i'; }
    else if (!strcmp(descr, "|u1") || !strcmp(descr, "|b1")) { esz = 1; kind = 'u'; }
    else {
        pg_err_fail(err, "%s: unsupported dtype '%s' (expected <f4, <f8, <i4, <i8, |u1)", name, descr);
        goto out;
    }
    if (*sh != '(') {
        pg_err_fail(err, "%s: malformed shape", name);
        goto out;
    }
    size_t dims[3];
    int nd = 0;
    const char *p = sh + 1;
    for (;;) {
        while (*p == ' ' || *p == ',')
            p++;
        if (*p == ')')
            break;
        char *endp;
        unsigned long long v = strtoull(p, &endp, 10);
        if (endp == p || nd == 3) {
            pg_err_fail(err, "%s: malformed or more than 2-D shape", name);
            goto out;
        }
        dims[nd++] = (size_t)v;
        p = endp;
    }
    if (nd > 2) {
        pg_err_fail(err, "%s: %d-D arrays are not supported (expected 1-D or 2-D)", name, nd);
        goto out;
    }
    a->ndim = nd == 0 ? 1 : nd;
    a->rows = nd == 0 ? 1 : dims[0];
    a->cols = nd == 2 ? dims[1] : 1;
    size_t n = a->rows * a->cols;
    if (a->cols && a->rows > ((size_t)1 << 40) / a->cols) {
        pg_err_fail(err, "%s: shape too large", name);
        goto out;
    }
    size_t doff = hoff + hlen;
    if (n > (len - doff) / esz) {
        pg_err_fail(err, "%s: truncated data: expected %zu values of %zu bytes", name, n, esz);
        goto out;
    }
    a->data = malloc((n ? n : 1) * sizeof(double));
    if (!a->data) {
        pg_err_fail(err, "%s: out of memory", name);
        goto out;
    }
    const unsigned char *src = b + doff;
    for (size_t i = 0; i < n; i++, src += esz) {
        double v;
        if (kind == 'f' && esz == 8) { memcpy(&v, src, 8); }
        else if (kind == 'f') { float f; memcpy(&f, src, 4); v = f; }
        else if (kind == 'i' && esz == 8) { int64_t x; memcpy(&x, src, 8); v = (double)x; }
        else if (kind == 'i') { int32_t x; memcpy(&x, src, 4); v = x; }
        else { v = *src; }
        a->data[i] = v;
    }
    if (fortran && a->rows > 1 && a->cols > 1) {
        double *t = malloc(n * sizeof(double));
        if (!t) {
            pg_err_fail(err, "%s: out of memory", name);
            goto out;
        }
        for (size_t c = 0; c < a->cols; c++)
            for (size_t r = 0; r < a->rows; r++)
                t[r * a->cols + c] = a->data[c * a->rows + r];
        free(a->data);
        a->data = t;
    }
    rc = 0;
out:
    free(h);
    if (rc != 0) {
        free(a->data);
        a->data = NULL;
    }
    return rc;
}

int pg_npy_read(pg_npy *a, const char *path, pg_err *err)
{
    pg_file f;
    if (pg_file_read(&f, path, PG_FILE_MAX_BYTES, err) != 0)
        return -1;
    int rc = pg_npy_parse(a, f.data, f.size, path, err);
    pg_file_free(&f);
    return rc;
}

void pg_npy_free(pg_npy *a)
{
    if (!a)
        return;
    free(a->data);
    a->data = NULL;
}

static int encode(void **out, size_t *out_len, const char *descr, size_t esz, int ndim,
                  size_t rows, size_t cols, const void *data, pg_err *err)
{
    char dict[160];
    int dl;
    if (ndim == 1)
        dl = snprintf(dict, sizeof dict, "{'descr': '%s', 'fortran_order': False, 'shape': (%zu,), }",
                      descr, rows);
    else
        dl = snprintf(dict, sizeof dict,
                      "{'descr': '%s', 'fortran_order': False, 'shape': (%zu, %zu), }", descr, rows,
                      cols);
    /* Pad so the data starts on a 64-byte boundary, header ending in '\n'. */
    size_t total_head = 10 + (size_t)dl + 1;
    size_t pad = (64 - total_head % 64) % 64;
    size_t hlen = (size_t)dl + pad + 1;
    size_t n = ndim == 1 ? rows : rows * cols;
    size_t len = 10 + hlen + n * esz;
    unsigned char *b = malloc(len);
    if (!b)
        return pg_err_fail(err, "out of memory encoding .npy");
    memcpy(b, "\x93NUMPY\x01\x00", 8);
    b[8] = (unsigned char)(hlen & 0xff);
    b[9] = (unsigned char)(hlen >> 8);
    memcpy(b + 10, dict, (size_t)dl);
    memset(b + 10 + dl, ' ', pad);
    b[10 + hlen - 1] = '\n';
    if (n)
        memcpy(b + 10 + hlen, data, n * esz);
    *out = b;
    *out_len = len;
    return 0;
}

int pg_npy_encode_f32(void **out, size_t *out_len, int ndim, size_t rows, size_t cols,
                      const float *data, pg_err *err)
{
    return encode(out, out_len, "<f4", 4, ndim, rows, cols, data, err);
}

int pg_npy_encode_f64(void **out, size_t *out_len, int ndim, size_t rows, size_t cols,
                      const double *data, pg_err *err)
{
    return encode(out, out_len, "<f8", 8, ndim, rows, cols, data, err);
}

int pg_npy_encode_i64(void **out, size_t *out_len, int ndim, size_t rows, size_t cols,
                      const int64_t *data, pg_err *err)
{
    return encode(out, out_len, "<i8", 8, ndim, rows, cols, data, err);
}

int pg_npy_write_f32(const char *path, int ndim, size_t rows, size_t cols, const float *data,
                     pg_err *err)
{
    void *buf = NULL;
    size_t len = 0;
    if (pg_npy_encode_f32(&buf, &len, ndim, rows, cols, data, err) != 0)
        return -1;
    int rc = pg_file_write_atomic(path, buf, len, err);
    free(buf);
    return rc;
}
