/* pg_synth_vocab: see pg_synth_vocab.h. */
#include "synth/pg_synth_vocab.h"

#include <stdlib.h>
#include <string.h>

/* One group: words of one kind sharing a syllable count and stress
 * position. Words are separated by `sep`. Groups of one kind must be
 * adjacent (kind_first/kind_n index them). */
typedef struct group {
    pg_synth_wordkind kind;
    int nsyl, stress;
    char sep;
    const char *words;
} group;

static const group groups[] = {
    {PG_SYNTH_FUNCTION, 1, -1, ' ',
     "the a an and but or so to of in on at for with from by as if that this it is was be "
     "are were i you we they he she me my your our their not no do did can will would could "
     "just then than there here what when where who how all some any more much too also been "
     "has have had them his her its up out off"},
    {PG_SYNTH_FUNCTION, 2, -1, ' ', "into over after under other every very even"},
    {PG_SYNTH_FUNCTION, 2, 1, ' ', "about because before again around enough without between"},
    {PG_SYNTH_CONTENT, 1, 0, ' ',
     "think know like want go get make take see look say said thing things time day way work "
     "home school year week good great bad big small long old new right left house car dog "
     "food book game friend name place world life hand part kind lot guess mean feel tell "
     "give find come came went got put talk play read write live love hate keep start stop "
     "try call help show ask need move turn run walk eat drink sleep buy pay sure true cool "
     "nice fun hard fast slow first last next best whole real mom dad kids class job town "
     "street room door bed phone shop team guy word song film stuff north south east west "
     "beach park lake trip plane train bus bike rain snow sun cold hot warm fine glad sad"},
    {PG_SYNTH_CONTENT, 2, 0, ' ',
     "people little maybe really only pretty always never something nothing happy funny money "
     "movie music water weather city country center college doctor teacher student number "
     "problem question story picture person morning evening weekend market garden window "
     "sister brother mother father busy crazy easy simple basic normal honest coffee dinner "
     "travel visit study trouble kitchen office party summer winter river mountain island "
     "lucky awesome partner parents"},
    {PG_SYNTH_CONTENT, 2, 1, ' ',
     "today tonight hotel begin believe decide explain enjoy forget prefer relax return agree "
     "alone away degree machine"},
    {PG_SYNTH_CONTENT, 3, 0, ' ',
     "yesterday family different beautiful actually probably basically everything somebody "
     "anything everyone definitely restaurant usually energy holiday animal camera hospital "
     "interview"},
    {PG_SYNTH_CONTENT, 3, 1, ' ',
     "important computer remember tomorrow together another vacation already whatever "
     "potato banana amazing apartment"},
    {PG_SYNTH_CONTENT, 4, 1, ' ', "especially experience ridiculous unfortunately"},
    {PG_SYNTH_CONTENT, 4, 2, ' ', "education conversation situation information"},
    {PG_SYNTH_CONTRACTION, 1, -1, ' ',
     "it's i'm that's i've you're they're we're there's what's i'll let's he's she's"},
    {PG_SYNTH_CONTRACTION, 1, 0, ' ', "don't can't won't"},
    {PG_SYNTH_CONTRACTION, 2, 0, ' ', "didn't doesn't isn't wasn't wouldn't couldn't"},
    {PG_SYNTH_MULTI, 2, 1, '|', "it is|you know|i mean|a lot|i guess|at least|of course|you see"},
    {PG_SYNTH_MULTI, 2, 0, '|', "kind of|sort of"},
    {PG_SYNTH_FILLER, 1, -1, ' ', "um uh hmm"},
    {PG_SYNTH_DISCOURSE, 1, 0, ' ', "yeah well so oh no yes right"},
    {PG_SYNTH_DISCOURSE, 2, 0, ' ', "okay actually"},
    {PG_SYNTH_BACKCHANNEL, 1, 0, ' ', "yeah mhm right sure wow oh yes ah"},
    {PG_SYNTH_BACKCHANNEL, 2, 1, ' ', "okay uh-huh"},
};

const char *const pg_synth_vocab_extra[] = {
    "the", ",", ".", "of", "to", "and", "in", "a", "\"", "'s", "for", "-", "that", "on", "is",
    "was", "said", "with", "he", "it", "as", "at", "by", "from", "his", "''", "``", "an", "be",
    "has", "are", "have", "but", "were", "not", "this", "who", "they", "had", "i", "which",
    "will", "their", ":", "or", "its", "one", "after", "new", "been", "also", "we", "would",
    "two", "more", "'", "first", "about", "up", "when", "year", "there", "all", "--", "out",
    "she", "other", "people", "n't", "her", "percent", "than", "over", "into", "last", "some",
    "government", "time", "$", "you", "years", "if", "no", "world", "can", "three", "do",
    ";", "president", "only", "state", "million", "could", "us", "most", "_", "against", "u.s.",
    "so", "them", "what", "him", "united", "during", "before", "may", "since", "many", "while",
    "where", "states", "because", "now", "city", "made", "like", "between", "did", "just",
    "national", "day", "country", "under", "such", "second", "then", "company", "group", "any",
    "through", "china", "four", "being", "down", "war", "back", "off", "south", "american",
    "minister", "police", "well", "including", "team", "international", "week", "officials",
    "still", "both", "even", "high", "part", "told", "those", "end", "former", "these", "make",
    "billion", "work", "our", "home", "school", "party", "house", "old", "later", "get",
    "another", "tuesday", "news", "long", "five", "called", "1", "wednesday", "military", "way",
    "used", "much", "next", "monday", "thursday", "friday", "game", "here", "?", "should",
    "take", "very", "my", "north", "security", "season", "york", "how", "public", "early",
    "according", "several", "court", "say", "around", "foreign", "10", "until", "set", "political",
    "says", "market", "however", "family", "life", "same", "general", "left", "good", "top",
    "university", "going", "number", "major", "known", "points", "won", "six", "month", "dollars",
    "bank", "2", "iraq", "use", "members", "each", "area", "found", "official", "sunday", "place",
    NULL,
};

int pg_synth_vocab_init(pg_synth_vocab *v, pg_err *err)
{
    memset(v, 0, sizeof *v);
    size_t ng = sizeof groups / sizeof groups[0];
    size_t bytes = 0, n = 0;
    for (size_t g = 0; g < ng; g++) {
        const char *s = groups[g].words;
        bytes += strlen(s) + 1;
        n++;
        for (; *s; s++)
            n += *s == groups[g].sep;
    }
    v->buf = malloc(bytes);
    v->words = malloc(n * sizeof *v->words);
    if (!v->buf || !v->words) {
        pg_synth_vocab_free(v);
        return pg_err_fail(err, "out of memory building the synthetic vocabulary");
    }
    char *p = v->buf;
    int seen[PG_SYNTH_NKINDS] = {0};
    for (size_t g = 0; g < ng; g++) {
        const group *gr = &groups[g];
        if (!seen[gr->kind]) {
            seen[gr->kind] = 1;
            v->kind_first[gr->kind] = v->n;
        }
        size_t len = strlen(gr->words);
        memcpy(p, gr->words, len + 1);
        char *w = p;
        for (size_t i = 0; i <= len; i++) {
            if (p[i] != gr->sep && p[i] != '\0')
                continue;
            p[i] = '\0';
            if (*w) {
                pg_synth_vword *e = &v->words[v->n++];
                e->text = w;
                e->nsyl = gr->nsyl;
                e->stress = gr->stress;
                e->kind = gr->kind;
                v->kind_n[gr->kind]++;
            }
            w = p + i + 1;
        }
        p += len + 1;
    }
    return 0;
}

void pg_synth_vocab_free(pg_synth_vocab *v)
{
    free(v->words);
    free(v->buf);
    memset(v, 0, sizeof *v);
}
