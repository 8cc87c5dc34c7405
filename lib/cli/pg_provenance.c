/* pg_provenance: see pg_provenance.h. */
#include "cli/pg_provenance.h"
#include "cli/pg_blas_pin.h"
#include "cli/pg_version.h"

#include <stdio.h>
#include <string.h>

/* Longest escaped string value: 7 values of this fit PG_PROVENANCE_CAP with
 * their keys and a number. */
#define VALUE_CAP 512

/* Appends "key":"value" (JSON-escaped, cut to VALUE_CAP) at *n. */
static int put_str(char *out, size_t cap, size_t *n, const char *key, const char *v)
{
    char esc[VALUE_CAP + 1];
    size_t k = 0;
    for (const unsigned char *p = (const unsigned char *)v; *p; p++) {
        char one[8];
        if (*p == '"' || *p == '\\')
            snprintf(one, sizeof one, "\\%c", *p);
        else if (*p < 0x20)
            snprintf(one, sizeof one, "\\u%04x", *p);
        else
            snprintf(one, sizeof one, "%c", *p);
        size_t l = strlen(one);
        if (k + l > VALUE_CAP)
            break;
        memcpy(esc + k, one, l);
        k += l;
    }
    esc[k] = '\0';
    int w = snprintf(out + *n, cap - *n, "%s\"%s\":\"%s\"", *n > 1 ? "," : "", key, esc);
    if (w < 0 || (size_t)w >= cap - *n)
        return -1;
    *n += (size_t)w;
    return 0;
}

/* Appends "key":number at *n. */
static int put_int(char *out, size_t cap, size_t *n, const char *key, int v)
{
    int w = snprintf(out + *n, cap - *n, "%s\"%s\":%d", *n > 1 ? "," : "", key, v);
    if (w < 0 || (size_t)w >= cap - *n)
        return -1;
    *n += (size_t)w;
    return 0;
}

int pg_provenance_json(char *out, size_t cap, int threads)
{
    if (cap < 3)
        return -1;
    pg_blas_pin_facts f;
    pg_blas_pin_facts_get(&f, threads);
    size_t n = 1;
    out[0] = '{';
    out[1] = '\0';
    if (put_str(out, cap, &n, "version", pg_version_project()) != 0 ||
        put_str(out, cap, &n, "compiler", pg_version_compiler()) != 0 ||
        put_str(out, cap, &n, "cflags", pg_version_cflags()) != 0 ||
        put_str(out, cap, &n, "blas", f.config) != 0 ||
        put_str(out, cap, &n, "kernel", f.kernel) != 0 ||
        put_int(out, cap, &n, "threads", threads) != 0 ||
        put_str(out, cap, &n, "cpu", f.cpu) != 0 ||
        put_str(out, cap, &n, "guarantee", f.guarantee) != 0 || n + 2 > cap) {
        snprintf(out, cap, "{}");
        return -1;
    }
    out[n++] = '}';
    out[n] = '\0';
    return 0;
}
