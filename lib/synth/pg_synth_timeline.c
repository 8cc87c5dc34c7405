/* pg_synth_timeline: see pg_synth_timeline.h. */
#include "synth/pg_synth_timeline.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "synth/pg_synth_rng.h"

typedef struct builder {
    pg_synth_timeline *tl;
    const pg_synth_vocab *v;
    pg_synth_rng rng;
    size_t cap_turns, cap_phrases, cap_words, cap_syls;
    int sentence_start[2]; /* 1: the role's next word starts a sentence */
    pg_err *err;
} builder;

/* Grows *arr (of elem-sized items) so that one more fits. */
static int grow(builder *b, void **arr, size_t *cap, size_t n, size_t elem)
{
    if (n < *cap)
        return 0;
    size_t nc = *cap ? *cap * 2 : 64;
    void *p = realloc(*arr, nc * elem);
    if (!p)
        return pg_err_fail(b->err, "out of memory building a synthetic timeline");
    *arr = p;
    *cap = nc;
    return 0;
}

void pg_synth_timeline_speaker_make(pg_synth_speaker *s, uint64_t seed, int id)
{
    pg_synth_rng r;
    pg_synth_rng_derive(&r, seed, 0x5350454b /* "SPEK" */, (uint64_t)id);
    memset(s, 0, sizeof *s);
    s->id = id;
    if (pg_synth_rng_chance(&r, 0.5)) {
        s->f0 = pg_synth_rng_range(&r, 95, 135);
        s->formant_scale = pg_synth_rng_range(&r, 1.0, 1.06);
    } else {
        s->f0 = pg_synth_rng_range(&r, 165, 215);
        s->formant_scale = pg_synth_rng_range(&r, 1.1, 1.18);
    }
    s->rate = pg_synth_rng_range(&r, 4.2, 5.0);
    s->loudness = pg_synth_rng_range(&r, 0.8, 1.0);
    s->gesture = pg_synth_rng_range(&r, 0.75, 1.25);
    s->p_right = pg_synth_rng_range(&r, 0.35, 0.6);
    s->p_left = pg_synth_rng_range(&r, 0.1, 0.25);
    s->has_fingers = pg_synth_rng_chance(&r, 0.85);
}

static size_t pick(builder *b, pg_synth_wordkind k)
{
    return b->v->kind_first[k] + pg_synth_rng_below(&b->rng, (uint32_t)b->v->kind_n[k]);
}

/* The vocabulary entry of the next word of a phrase. */
static size_t choose_word(builder *b, int backchannel, int turn_initial, int question, size_t pos,
                          size_t n, int *nfunc_run)
{
    const pg_synth_vocab *v = b->v;
    if (backchannel)
        return pick(b, PG_SYNTH_BACKCHANNEL);
    if (pos == 0 && turn_initial && pg_synth_rng_chance(&b->rng, 0.4))
        return pick(b, PG_SYNTH_DISCOURSE);
    if (pos + 1 == n) {
        if (question && pg_synth_rng_chance(&b->rng, 0.35)) {
            for (size_t i = v->kind_first[PG_SYNTH_CONTENT];
                 i < v->kind_first[PG_SYNTH_CONTENT] + v->kind_n[PG_SYNTH_CONTENT]; i++)
                if (strcmp(v->words[i].text, "right") == 0)
                    return i;
        }
        if (pg_synth_rng_chance(&b->rng, 0.04))
            return pick(b, PG_SYNTH_FILLER);
        return pick(b, PG_SYNTH_CONTENT);
    }
    double u = pg_synth_rng_unit(&b->rng);
    if (pos > 0 && u < 0.05)
        return pick(b, PG_SYNTH_FILLER);
    if (u < 0.10)
        return pick(b, PG_SYNTH_MULTI);
    if (u < 0.17)
        return pick(b, PG_SYNTH_CONTRACTION);
    if (u < 0.60 && *nfunc_run < 2) {
        (*nfunc_run)++;
        return pick(b, PG_SYNTH_FUNCTION);
    }
    *nfunc_run = 0;
    return pick(b, PG_SYNTH_CONTENT);
}

/* Writes the transcript form of a word: capitalised at a sentence start
 * ("I" always), followed by its punctuation (0 for none). */
static void word_text(char *out, const char *text, int capital, char punct)
{
    size_t n = strlen(text);
    if (n > PG_SYNTH_WORD_MAX - 2)
        n = PG_SYNTH_WORD_MAX - 2;
    memcpy(out, text, n);
    out[n] = '\0';
    if (capital && out[0] >= 'a' && out[0] <= 'z')
        out[0] = (char)(out[0] - 'a' + 'A');
    /* "i", "i'm", "i mean": the pronoun is upper case anywhere. */
    for (size_t i = 0; i < n; i++)
        if (out[i] == 'i' && (i == 0 || out[i - 1] == ' ') &&
            (i + 1 == n || out[i + 1] == ' ' || out[i + 1] == '\''))
            out[i] = 'I';
    if (punct) {
        out[n] = punct;
        out[n + 1] = '\0';
    }
}

/* Appends one phrase of `role` starting at t0 with up to `target` words,
 * none ending after `limit`. Returns 1 when a phrase was made, 0 when not
 * even one word fits, -1 on error. */
static int make_phrase(builder *b, int role, double t0, size_t target, double limit,
                       int turn_initial, int backchannel)
{
    pg_synth_timeline *tl = b->tl;
    const pg_synth_speaker *sp = &tl->speaker[role];
    if (grow(b, (void **)&tl->phrases, &b->cap_phrases, tl->nphrases, sizeof *tl->phrases))
        return -1;
    pg_synth_phrase ph;
    memset(&ph, 0, sizeof ph);
    ph.role = role;
    ph.backchannel = backchannel;
    ph.question = !backchannel && pg_synth_rng_chance(&b->rng, 0.15);
    ph.gain = backchannel ? pg_synth_rng_range(&b->rng, 0.5, 0.7)
                          : pg_synth_rng_range(&b->rng, 0.75, 1.0);
    if (backchannel) {
        ph.hands = PG_SYNTH_HANDS_NONE;
    } else {
        double u = pg_synth_rng_unit(&b->rng);
        ph.hands = u < sp->p_right            ? PG_SYNTH_HANDS_RIGHT
                   : u < sp->p_right + sp->p_left ? PG_SYNTH_HANDS_LEFT
                                                 : PG_SYNTH_HANDS_BOTH;
    }
    ph.first_word = tl->nwords;
    ph.start = t0;
    size_t pidx = tl->nphrases;
    double scale = 4.5 / sp->rate;
    double t = t0;
    int nfunc = 0;
    for (size_t w = 0; w < target; w++) {
        size_t vi = choose_word(b, backchannel, turn_initial, ph.question, w, target, &nfunc);
        const pg_synth_vword *e = &b->v->words[vi];
        int last = w + 1 == target;
        /* Time the syllables first; commit only if the word fits. */
        pg_synth_syllable syl[4];
        double tt = t;
        double frac = target > 1 ? (double)w / (double)(target - 1) : 0.5;
        for (int s = 0; s < e->nsyl; s++) {
            pg_synth_syllable *y = &syl[s];
            memset(y, 0, sizeof *y);
            int filler = e->kind == PG_SYNTH_FILLER;
            y->stressed = !filler && s == e->stress;
            double nucleus;
            if (filler) {
                nucleus = pg_synth_rng_range(&b->rng, 0.25, 0.42);
                y->onset = PG_SYNTH_ONSET_NONE;
            } else {
                nucleus = (y->stressed ? pg_synth_rng_range(&b->rng, 0.19, 0.28)
                                       : pg_synth_rng_range(&b->rng, 0.10, 0.16)) * scale;
                double u = pg_synth_rng_unit(&b->rng);
                if (y->stressed)
                    y->onset = u < 0.35 ? PG_SYNTH_ONSET_PLOSIVE
                               : u < 0.65 ? PG_SYNTH_ONSET_FRICATIVE : PG_SYNTH_ONSET_NONE;
                else
                    y->onset = u < 0.30 ? PG_SYNTH_ONSET_PLOSIVE
                               : u < 0.50 ? PG_SYNTH_ONSET_FRICATIVE : PG_SYNTH_ONSET_NONE;
            }
            double cons = y->onset == PG_SYNTH_ONSET_PLOSIVE ? pg_synth_rng_range(&b->rng, 0.02, 0.03)
                          : y->onset == PG_SYNTH_ONSET_FRICATIVE ? pg_synth_rng_range(&b->rng, 0.045, 0.08)
                                                                 : 0.0;
            y->start = tt;
            y->vowel_start = tt + cons;
            y->end = y->vowel_start + nucleus;
            y->peak = y->vowel_start + 0.3 * nucleus;
            tt = y->end;
            double decl = 1.0 - 0.2 * frac;
            double level = filler ? 0.3
                           : y->stressed ? pg_synth_rng_range(&b->rng, 0.85, 1.0)
                                         : pg_synth_rng_range(&b->rng, 0.38, 0.55);
            y->loud = sp->loudness * ph.gain * decl * level;
            double pitch = (1.08 - 0.16 * frac) * pg_synth_rng_range(&b->rng, 0.97, 1.03);
            if (y->stressed)
                pitch *= 1.12;
            if (last && ph.question)
                pitch *= s + 1 == e->nsyl ? 1.35 : 1.2;
            else if (last && s + 1 == e->nsyl)
                pitch *= 0.92;
            y->f0 = sp->f0 * pitch;
            y->vowel = filler ? PG_SYNTH_SCHWA
                       : (!y->stressed && pg_synth_rng_chance(&b->rng, 0.6))
                           ? PG_SYNTH_SCHWA
                           : (int)pg_synth_rng_below(&b->rng, PG_SYNTH_NVOWELS - 1);
        }
        if (tt > limit)
            break;
        if (grow(b, (void **)&tl->words, &b->cap_words, tl->nwords, sizeof *tl->words))
            return -1;
        pg_synth_word *wd = &tl->words[tl->nwords];
        memset(wd, 0, sizeof *wd);
        wd->start = t;
        wd->end = tt;
        wd->vocab = vi;
        wd->phrase = pidx;
        wd->first_syl = tl->nsyls;
        wd->nsyl = (size_t)e->nsyl;
        char punct = 0;
        if (backchannel) {
            punct = pg_synth_rng_chance(&b->rng, 0.75) ? '.' : ',';
        } else if (last) {
            punct = ph.question ? '?' : pg_synth_rng_chance(&b->rng, 0.65) ? '.' : ',';
        } else if (e->kind == PG_SYNTH_DISCOURSE || e->kind == PG_SYNTH_FILLER) {
            double u = pg_synth_rng_unit(&b->rng);
            punct = u < 0.65 ? ',' : u < 0.75 ? '.' : 0;
        }
        int capital = backchannel || b->sentence_start[role];
        word_text(wd->text, e->text, capital, punct);
        if (!backchannel)
            b->sentence_start[role] = punct == '.' || punct == '?';
        for (int s = 0; s < e->nsyl; s++) {
            if (grow(b, (void **)&tl->syls, &b->cap_syls, tl->nsyls, sizeof *tl->syls))
                return -1;
            syl[s].word = tl->nwords;
            tl->syls[tl->nsyls++] = syl[s];
        }
        tl->nwords++;
        ph.nwords++;
        ph.end = tt;
        /* Words mostly touch; some have a short gap. */
        t = tt + (pg_synth_rng_chance(&b->rng, 0.45) ? pg_synth_rng_range(&b->rng, 0.01, 0.07) : 0);
    }
    if (ph.nwords == 0)
        return 0;
    /* A phrase cut short by the limit still ends a sentence. */
    pg_synth_word *lw = &tl->words[tl->nwords - 1];
    size_t ln = strlen(lw->text);
    char lc = ln ? lw->text[ln - 1] : 0;
    if (lc != '.' && lc != ',' && lc != '?' && ln + 1 < PG_SYNTH_WORD_MAX) {
        lw->text[ln] = '.';
        lw->text[ln + 1] = '\0';
        if (!backchannel)
            b->sentence_start[role] = 1;
    }
    tl->phrases[tl->nphrases++] = ph;
    return 1;
}

int pg_synth_timeline_speaking(const pg_synth_timeline *tl, int role, double t0, double t1)
{
    for (size_t p = 0; p < tl->nphrases; p++) {
        const pg_synth_phrase *ph = &tl->phrases[p];
        if (ph->role != role || ph->end < t0 || ph->start > t1)
            continue;
        for (size_t w = ph->first_word; w < ph->first_word + ph->nwords; w++) {
            const pg_synth_word *wd = &tl->words[w];
            for (size_t s = wd->first_syl; s < wd->first_syl + wd->nsyl; s++)
                if (tl->syls[s].end >= t0 && tl->syls[s].start <= t1)
                    return 1;
        }
    }
    return 0;
}

/* The listener's backchannels, placed in the speaker's longer pauses. */
static int add_backchannels(builder *b, size_t nphrases_turns, double limit)
{
    pg_synth_timeline *tl = b->tl;
    for (size_t p = 0; p + 1 < nphrases_turns; p++) {
        const pg_synth_phrase *a = &tl->phrases[p], *c = &tl->phrases[p + 1];
        if (a->role != c->role || c->start - a->end < 0.6)
            continue;
        if (!pg_synth_rng_chance(&b->rng, 0.3))
            continue;
        int listener = 1 - a->role;
        double s = a->end + pg_synth_rng_range(&b->rng, 0.05, 0.2);
        if (pg_synth_timeline_speaking(tl, listener, s - 0.25, s + 0.85))
            continue;
        int r = make_phrase(b, listener, s, 1, limit, 0, 1);
        if (r < 0)
            return -1;
    }
    /* Rarely, a backchannel over the speaker's speech. */
    size_t np = tl->nphrases;
    for (size_t p = 0; p < np && p < nphrases_turns; p++) {
        const pg_synth_phrase *a = &tl->phrases[p];
        if (a->backchannel || a->end - a->start < 1.5 || !pg_synth_rng_chance(&b->rng, 0.06))
            continue;
        int listener = 1 - a->role;
        double s = a->start + pg_synth_rng_range(&b->rng, 0.4, a->end - a->start - 0.6);
        if (pg_synth_timeline_speaking(tl, listener, s - 0.25, s + 0.85))
            continue;
        if (make_phrase(b, listener, s, 1, limit, 0, 1) < 0)
            return -1;
    }
    return 0;
}


typedef struct sort_item {
    double start;
    int role;
    size_t index;
} sort_item;

static int cmp_item(const void *x, const void *y)
{
    const sort_item *a = x, *c = y;
    if (a->start != c->start)
        return a->start < c->start ? -1 : 1;
    if (a->role != c->role)
        return a->role - c->role;
    return a->index < c->index ? -1 : a->index > c->index;
}

/* Reorders phrases by start time, and words and syllables with them. */
static int sort_phrases(builder *b)
{
    pg_synth_timeline *tl = b->tl;
    size_t np = tl->nphrases;
    sort_item *it = malloc((np ? np : 1) * sizeof *it);
    pg_synth_phrase *ph = malloc((np ? np : 1) * sizeof *ph);
    pg_synth_word *wd = malloc((tl->nwords ? tl->nwords : 1) * sizeof *wd);
    pg_synth_syllable *sy = malloc((tl->nsyls ? tl->nsyls : 1) * sizeof *sy);
    if (!it || !ph || !wd || !sy) {
        free(it);
        free(ph);
        free(wd);
        free(sy);
        return pg_err_fail(b->err, "out of memory sorting a synthetic timeline");
    }
    for (size_t i = 0; i < np; i++) {
        it[i].start = tl->phrases[i].start;
        it[i].role = tl->phrases[i].role;
        it[i].index = i;
    }
    qsort(it, np, sizeof *it, cmp_item);
    size_t nw = 0, ns = 0;
    for (size_t i = 0; i < np; i++) {
        pg_synth_phrase p = tl->phrases[it[i].index];
        size_t fw = p.first_word;
        p.first_word = nw;
        for (size_t w = fw; w < fw + p.nwords; w++) {
            pg_synth_word x = tl->words[w];
            size_t fs = x.first_syl;
            x.first_syl = ns;
            x.phrase = i;
            for (size_t s = fs; s < fs + x.nsyl; s++) {
                sy[ns] = tl->syls[s];
                sy[ns].word = nw;
                ns++;
            }
            wd[nw++] = x;
        }
        ph[i] = p;
    }
    free(it);
    free(tl->phrases);
    free(tl->words);
    free(tl->syls);
    tl->phrases = ph;
    tl->words = wd;
    tl->syls = sy;
    return 0;
}

int pg_synth_timeline_make(pg_synth_timeline *tl, const pg_synth_vocab *v, uint64_t seed,
                           size_t frames, const pg_synth_speaker *main_agent,
                           const pg_synth_speaker *interloc, pg_err *err)
{
    memset(tl, 0, sizeof *tl);
    if (frames < PG_SYNTH_FPS)
        return pg_err_fail(err, "a synthetic session needs at least %d frames, got %zu",
                       PG_SYNTH_FPS, frames);
    tl->frames = frames;
    tl->samples = frames * PG_SYNTH_HOP;
    tl->seconds = (double)frames / PG_SYNTH_FPS;
    tl->seed = seed;
    tl->speaker[PG_SYNTH_MAIN] = *main_agent;
    tl->speaker[PG_SYNTH_INTERLOC] = *interloc;
    builder b;
    memset(&b, 0, sizeof b);
    b.tl = tl;
    b.v = v;
    b.err = err;
    pg_synth_rng_derive(&b.rng, seed, 0x54494d45 /* "TIME" */, 0);
    tl->time_decimals = pg_synth_rng_chance(&b.rng, 0.5) ? 2 : 3;

    double limit = tl->seconds - 0.3;
    double max_turn = 0.45 * tl->seconds > 2.5 ? 0.45 * tl->seconds : 2.5;
    double t = pg_synth_rng_range(&b.rng, 0.3, 1.0);
    int role = pg_synth_rng_chance(&b.rng, 0.55) ? PG_SYNTH_MAIN : PG_SYNTH_INTERLOC;
    while (t < limit - 0.8) {
        double turn_start = t, last_end = t;
        size_t nphr = 1 + pg_synth_rng_below(&b.rng, 3);
        b.sentence_start[role] = 1;
        size_t made = 0;
        for (size_t k = 0; k < nphr && t < limit - 0.6; k++) {
            size_t nw = 3 + pg_synth_rng_below(&b.rng, 8);
            int r = make_phrase(&b, role, t, nw, limit, k == 0, 0);
            if (r < 0)
                goto fail;
            if (r == 0)
                break;
            made++;
            last_end = tl->phrases[tl->nphrases - 1].end;
            if (last_end - turn_start > max_turn)
                break;
            t = last_end + (pg_synth_rng_chance(&b.rng, 0.4) ? pg_synth_rng_range(&b.rng, 0.55, 1.0)
                                                            : pg_synth_rng_range(&b.rng, 0.2, 0.48));
        }
        if (made == 0)
            break;
        if (grow(&b, (void **)&tl->turns, &b.cap_turns, tl->nturns, sizeof *tl->turns))
            goto fail;
        tl->turns[tl->nturns].role = role;
        tl->turns[tl->nturns].start = turn_start;
        tl->turns[tl->nturns].end = last_end;
        tl->nturns++;
        t = pg_synth_rng_chance(&b.rng, 0.1) ? last_end - pg_synth_rng_range(&b.rng, 0.05, 0.3)
                                             : last_end + pg_synth_rng_range(&b.rng, 0.25, 0.9);
        role = 1 - role;
    }
    if (add_backchannels(&b, tl->nphrases, limit) != 0)
        goto fail;
    if (sort_phrases(&b) != 0)
        goto fail;
    return 0;
fail:
    pg_synth_timeline_free(tl);
    return -1;
}

void pg_synth_timeline_free(pg_synth_timeline *tl)
{
    free(tl->turns);
    free(tl->phrases);
    free(tl->words);
    free(tl->syls);
    memset(tl, 0, sizeof *tl);
}
