/* pg_phrase: see pg_phrase.h. */
#include "text/pg_phrase.h"

#include <stdlib.h>

int pg_phrases(const pg_tsv *t, double pause, pg_phrase **out, size_t *n, pg_err *err)
{
    *out = NULL;
    *n = 0;
    if (t->n == 0)
        return 0;
    pg_phrase *p = malloc(t->n * sizeof *p);
    if (!p)
        return pg_err_fail(err, "out of memory for %zu phrases", t->n);
    size_t k = 0;
    for (size_t i = 0; i < t->n; i++) {
        if (i == 0 || t->rows[i].start - t->rows[i - 1].end > pause) {
            p[k].start_s = t->rows[i].start;
            p[k].first_row = i;
            k++;
        }
        p[k - 1].end_s = t->rows[i].end;
        p[k - 1].last_row = i;
    }
    *out = p;
    *n = k;
    return 0;
}
