/* pg_silence: runs of exactly-zero samples (see pg_silence.h). */
#include "audio/pg_silence.h"

#include <stdlib.h>
#include <string.h>

void pg_silence_free(pg_silence *s)
{
    free(s->first);
    free(s->last);
    memset(s, 0, sizeof *s);
}

int pg_silence_find(const float *x, size_t n, size_t min_run, pg_silence *out, pg_err *err)
{
    memset(out, 0, sizeof *out);
    if (min_run < 1)
        return pg_err_fail(err, "silence: the minimum run must be at least 1 sample");
    size_t cap = 0;
    size_t i = 0;
    while (i < n) {
        if (x[i] != 0.0f) {
            i++;
            continue;
        }
        size_t j = i;
        while (j < n && x[j] == 0.0f)
            j++;
        if (j - i >= min_run) {
            if (out->n == cap) {
                size_t nc = cap ? cap * 2 : 16;
                int64_t *f = realloc(out->first, nc * sizeof *f);
                if (f)
                    out->first = f;
                int64_t *l = f ? realloc(out->last, nc * sizeof *l) : NULL;
                if (!f || !l) {
                    pg_silence_free(out);
                    return pg_err_fail(err, "silence: out of memory");
                }
                out->last = l;
                cap = nc;
            }
            out->first[out->n] = (int64_t)i;
            out->last[out->n] = (int64_t)(j - 1);
            out->n++;
        }
        i = j;
    }
    return 0;
}
