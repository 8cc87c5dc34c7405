/* pg_synth_vocab: the fixed English vocabulary of the synthetic dataset.
 *
 * A few hundred conversational words and entries, each with its syllable
 * count, which syllable is stressed and what kind of word it is, so the
 * timeline can give every syllable a duration, a loudness and a pitch
 * accent, and the text writer can give the words their punctuation. The
 * entries are written as in a GENEA transcript (lower case here; the
 * writer capitalises sentence starts and "I"): apostrophes ("don't",
 * "it's") and multi-word entries ("it is", "you know") included. The list
 * is constant data; pg_synth_vocab_init makes an owned, indexed copy. */
#ifndef PG_SYNTH_VOCAB_H
#define PG_SYNTH_VOCAB_H

#include <stddef.h>
#include "util/pg_err.h"

typedef enum pg_synth_wordkind {
    PG_SYNTH_FUNCTION = 0, /* unstressed: the, and, of, to, ... */
    PG_SYNTH_CONTENT,      /* one stressed syllable: think, people, remember */
    PG_SYNTH_CONTRACTION,  /* don't, it's, I'm (stressed when negative) */
    PG_SYNTH_MULTI,        /* several words in one entry: it is, you know */
    PG_SYNTH_FILLER,       /* um, uh, hmm: long, quiet, never stressed */
    PG_SYNTH_DISCOURSE,    /* turn openers: yeah, well, so, okay */
    PG_SYNTH_BACKCHANNEL,  /* the listener's yeah, mhm, uh-huh */
    PG_SYNTH_NKINDS
} pg_synth_wordkind;

typedef struct pg_synth_vword {
    const char *text;      /* NUL-terminated, lower case, points into the vocab's buffer */
    int nsyl;              /* 1..4 */
    int stress;            /* stressed syllable (0-based), -1 for none */
    pg_synth_wordkind kind;
} pg_synth_vword;

typedef struct pg_synth_vocab {
    pg_synth_vword *words;              /* n entries, in table order */
    size_t n;
    size_t kind_first[PG_SYNTH_NKINDS]; /* entries of one kind are contiguous */
    size_t kind_n[PG_SYNTH_NKINDS];
    char *buf;                          /* owned text of every entry */
} pg_synth_vocab;

int pg_synth_vocab_init(pg_synth_vocab *v, pg_err *err);
void pg_synth_vocab_free(pg_synth_vocab *v);

/* Extra words for the vector file that the generator never says (a real
 * GloVe file holds many more words than any transcript). NULL-terminated. */
extern const char *const pg_synth_vocab_extra[];

#endif
