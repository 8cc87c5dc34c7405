/* fuzz_vocab: GloVe / word2vec text vectors (pg_vocab_parse) on arbitrary
 * bytes, the dimension inferred; every word that loaded must be found again
 * at its own position and carry finite values. */
#include "fuzz_target.h"
#include "text/pg_vocab.h"

#include <math.h>
#include <string.h>

FUZZ_TARGET(vocab)
{
    pg_vocab v;
    pg_err e = {0};
    if (pg_vocab_parse(&v, (const char *)data, size, "fuzz.txt", 0, &e) != 0) {
        FUZZ_ASSERT(e.msg[0] != '\0');
        return 0;
    }
    FUZZ_ASSERT(v.dim > 0 && v.dim <= PG_VOCAB_MAX_DIM);
    for (size_t i = 0; i < v.n; i++) {
        const char *w = pg_vocab_word(&v, i);
        FUZZ_ASSERT(pg_vocab_find(&v, w, v.len[i]) == (long)i);
        FUZZ_ASSERT(v.index[i] >= 2);
        const float *x = pg_vocab_vec(&v, i);
        for (size_t d = 0; d < v.dim; d++)
            FUZZ_ASSERT(isfinite(x[d]));
    }
    pg_vocab_free(&v);
    return 0;
}
