/* fuzz_tsv: the transcript reader (pg_tsv_parse) on arbitrary bytes; rows
 * that parse must keep the documented invariants (finite, 0 <= start <= end),
 * and go on through tokenising, frame alignment (GloVe rows) and phrase
 * splitting as the text stage does. */
#include "fuzz_target.h"
#include "text/pg_glove_align.h"
#include "text/pg_phrase.h"
#include "text/pg_tsv.h"
#include "text/pg_vocab.h"

#include <math.h>

FUZZ_TARGET(tsv)
{
    pg_tsv t;
    pg_err e = {0};
    if (pg_tsv_parse(&t, (const char *)data, size, "fuzz.tsv", &e) != 0) {
        FUZZ_ASSERT(e.msg[0] != '\0');
        return 0;
    }
    for (size_t i = 0; i < t.n; i++) {
        FUZZ_ASSERT(isfinite(t.rows[i].start) && isfinite(t.rows[i].end));
        FUZZ_ASSERT(t.rows[i].start >= 0 && t.rows[i].end >= t.rows[i].start);
        FUZZ_ASSERT(t.rows[i].word != NULL);
    }
    char **tokens = NULL;
    if (pg_glove_align_tokens(&t, &tokens, &e) == 0)
        pg_glove_align_tokens_free(tokens, t.n);
    pg_vocab v;
    static const char vectors[] = "the 1 2\nyes 3 4\n";
    if (pg_vocab_parse(&v, vectors, sizeof vectors - 1, "fuzz-vocab", 0, &e) != 0)
        abort();
    pg_glove g;
    if (pg_glove_align(&t, &v, 30.0, "fuzz.tsv", &g, &e) == 0)
        pg_glove_align_free(&g);
    pg_vocab_free(&v);
    pg_phrase *ph = NULL;
    size_t nph = 0;
    if (pg_phrases(&t, 0.5, &ph, &nph, &e) == 0)
        free(ph);
    pg_tsv_free(&t);
    return 0;
}
