/* pg_synth_text: see pg_synth_text.h. */
#include "synth/pg_synth_text.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/pg_hash.h"
#include "util/pg_numparse.h"
#include "synth/pg_synth_rng.h"

typedef struct sbuf {
    char *p;
    size_t n, cap;
    int failed;
} sbuf;

static void sb_put(sbuf *s, const char *text, size_t n)
{
    if (s->failed)
        return;
    if (s->cap - s->n < n + 1) {
        size_t nc = s->cap ? s->cap : 4096;
        while (nc - s->n < n + 1)
            nc *= 2;
        char *np = realloc(s->p, nc);
        if (!np) {
            s->failed = 1;
            return;
        }
        s->p = np;
        s->cap = nc;
    }
    memcpy(s->p + s->n, text, n);
    s->n += n;
    s->p[s->n] = '\0';
}

static void sb_str(sbuf *s, const char *text) { sb_put(s, text, strlen(text)); }

static int sb_done(sbuf *s, char **out, size_t *len, pg_err *err, const char *what)
{
    if (s->failed) {
        free(s->p);
        *out = NULL;
        *len = 0;
        return pg_err_fail(err, "out of memory writing %s", what);
    }
    if (!s->p) {
        s->p = malloc(1);
        if (!s->p)
            return pg_err_fail(err, "out of memory writing %s", what);
        s->p[0] = '\0';
    }
    *out = s->p;
    *len = s->n;
    return 0;
}

/* A time rounded to `dec` decimals, trailing zeros dropped. */
static void put_time(sbuf *s, double t, int dec)
{
    double scale = dec == 3 ? 1000.0 : 100.0;
    double r = floor(t * scale + 0.5) / scale;
    char buf[64];
    int n = snprintf(buf, sizeof buf, "%.*f", dec, r);
    if (n <= 0 || (size_t)n >= sizeof buf)
        n = 0;
    while (n > 0 && buf[n - 1] == '0')
        n--;
    if (n > 0 && buf[n - 1] == '.')
        n--;
    if (n == 0)
        buf[n++] = '0';
    sb_put(s, buf, (size_t)n);
}

int pg_synth_text_tsv(const pg_synth_timeline *tl, int role, char **out, size_t *len,
                      pg_err *err)
{
    sbuf s = {NULL, 0, 0, 0};
    for (size_t p = 0; p < tl->nphrases; p++) {
        const pg_synth_phrase *ph = &tl->phrases[p];
        if (ph->role != role)
            continue;
        for (size_t w = ph->first_word; w < ph->first_word + ph->nwords; w++) {
            const pg_synth_word *wd = &tl->words[w];
            put_time(&s, wd->start, tl->time_decimals);
            sb_put(&s, "\t", 1);
            put_time(&s, wd->end, tl->time_decimals);
            sb_put(&s, "\t", 1);
            sb_str(&s, wd->text);
            sb_put(&s, "\n", 1);
        }
    }
    return sb_done(&s, out, len, err, "a synthetic transcript");
}

void pg_synth_text_token(const char *word, char *out, size_t cap)
{
    if (cap == 0)
        return;
    size_t n = strlen(word);
    if (n > 0 && strchr(":?;,!.", word[n - 1]))
        n--;
    if (n > 2 && word[n - 2] == '\'')
        n -= 2;
    if (n >= cap)
        n = cap - 1;
    for (size_t i = 0; i < n; i++) {
        char c = word[i];
        out[i] = c >= 'A' && c <= 'Z' ? (char)(c - 'A' + 'a') : c;
    }
    out[n] = '\0';
}

int pg_synth_text_has_vector(const pg_synth_vword *w)
{
    if (strchr(w->text, ' ') || strchr(w->text, '-'))
        return 0;
    if (w->kind != PG_SYNTH_CONTENT)
        return 1;
    return pg_hash64(w->text, strlen(w->text), 0x6f6f76 /* "oov" */) % 8 != 0;
}

/* Appends a vector line for token of class k. */
static void put_vector(sbuf *s, const char *token, int k)
{
    pg_synth_rng cr, wr;
    pg_synth_rng_derive(&cr, 0x474c4f56 /* "GLOV" */, 1, (uint64_t)k);
    pg_synth_rng_derive(&wr, 0x474c4f56, 2, pg_hash64(token, strlen(token), 0));
    sb_str(s, token);
    for (int d = 0; d < PG_SYNTH_VECTOR_DIM; d++) {
        double v = 0.6 * pg_synth_rng_normal(&cr) + 0.45 * pg_synth_rng_normal(&wr);
        char buf[PG_NUMFMT_MAX + 2];
        buf[0] = ' ';
        size_t n = pg_numparse_fmt(buf + 1, v, 5);
        sb_put(s, buf, n + 1);
    }
    sb_put(s, "\n", 1);
}

int pg_synth_text_vectors(const pg_synth_vocab *v, char **out, size_t *len, pg_err *err)
{
    size_t nextra = 0;
    while (pg_synth_vocab_extra[nextra])
        nextra++;
    char (*seen)[PG_SYNTH_WORD_MAX] = malloc((v->n + nextra + 1) * sizeof *seen);
    if (!seen)
        return pg_err_fail(err, "out of memory writing the synthetic vector file");
    size_t nseen = 0;
    sbuf s = {NULL, 0, 0, 0};
    for (size_t i = 0; i < v->n + nextra; i++) {
        char tok[PG_SYNTH_WORD_MAX];
        int k;
        if (i < v->n) {
            if (!pg_synth_text_has_vector(&v->words[i]))
                continue;
            pg_synth_text_token(v->words[i].text, tok, sizeof tok);
            k = (int)v->words[i].kind;
        } else {
            /* Extra words are written as they are (",", "'s" included). */
            snprintf(tok, sizeof tok, "%s", pg_synth_vocab_extra[i - v->n]);
            k = PG_SYNTH_NKINDS;
        }
        int dup = tok[0] == '\0';
        for (size_t j = 0; j < nseen && !dup; j++)
            dup = strcmp(seen[j], tok) == 0;
        if (dup)
            continue;
        memcpy(seen[nseen++], tok, sizeof tok);
        put_vector(&s, tok, k);
    }
    free(seen);
    return sb_done(&s, out, len, err, "the synthetic vector file");
}
