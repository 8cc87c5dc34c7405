/* pg_glove_align: see pg_glove_align.h. */
#include "text/pg_glove_align.h"
#include "text/pg_token.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void pg_glove_align_tokens_free(char **tokens, size_t n)
{
    if (!tokens)
        return;
    for (size_t i = 0; i < n; i++)
        free(tokens[i]);
    free(tokens);
}

int pg_glove_align_tokens(const pg_tsv *t, char ***tokens, pg_err *err)
{
    *tokens = NULL;
    char **tk = calloc(t->n ? t->n : 1, sizeof *tk);
    if (!tk)
        return pg_err_fail(err, "out of memory for %zu tokens", t->n);
    for (size_t i = 0; i < t->n; i++) {
        /* str(NaN) == "nan", which then tokenises to itself. */
        const char *w = t->rows[i].missing ? "nan" : t->rows[i].word;
        tk[i] = pg_token_new(w, strlen(w), err);
        if (!tk[i]) {
            pg_glove_align_tokens_free(tk, i);
            return -1;
        }
    }
    *tokens = tk;
    return 0;
}

/* ceil(fps * t) as Python's math.ceil(float * int) computes it. */
static int64_t frame_of(double fps, double t)
{
    return (int64_t)ceil(t * fps);
}

int pg_glove_align(const pg_tsv *t, const pg_vocab *v, double fps, const char *name,
                   pg_glove *out, pg_err *err)
{
    memset(out, 0, sizeof *out);
    if (!(fps > 0) || fps > 1000)
        return pg_err_fail(err, "frame rate %g out of range (0, 1000]", fps);
    char **tk;
    if (pg_glove_align_tokens(t, &tk, err))
        return -1;
    out->rows = calloc(t->n ? t->n : 1, sizeof *out->rows);
    if (!out->rows) {
        pg_glove_align_tokens_free(tk, t->n);
        return pg_err_fail(err, "out of memory for %zu rows", t->n);
    }
    out->n = t->n;
    int64_t frames = t->n ? frame_of(fps, t->rows[t->n - 1].end) : 0;
    int64_t ref_frames = frames;
    size_t first_past = 0;
    for (size_t i = 0; i < t->n; i++) {
        pg_glove_row *r = &out->rows[i];
        r->token = tk[i];
        tk[i] = NULL;
        r->start_frame = frame_of(fps, t->rows[i].start);
        r->end_frame = frame_of(fps, t->rows[i].end);
        long pos = pg_vocab_find(v, r->token, strlen(r->token));
        r->known = pos >= 0;
        r->vocab_idx = pos >= 0 ? v->index[pos] : PG_VOCAB_UNK;
        out->known += (size_t)r->known;
        /* numpy fails on indices[s:e] = [idx] * (e - s) when the slice is
         * cut short by the end, except for e - s == 1 (a length-1 array
         * broadcasts, even onto an empty slice: that row is just lost). */
        if (r->end_frame - r->start_frame >= 2 && r->end_frame > ref_frames) {
            if (out->past_end == 0)
                first_past = i;
            out->past_end++;
        }
    }
    free(tk);
    if (out->past_end)
        for (size_t i = 0; i < t->n; i++)
            if (out->rows[i].end_frame > out->rows[i].start_frame && out->rows[i].end_frame > frames)
                frames = out->rows[i].end_frame;
    if (out->past_end) {
        const pg_tsv_row *r = &t->rows[first_past];
        pg_err_warn(err, "%s:%zu: row %zu ends at %g s, after the last row's end (%g s); the reference "
                "fails on this file and stores one zero row, here the %lld frames cover every "
                "row (%zu rows end late)",
                name ? name : "transcript", r->line, first_past, r->end,
                t->rows[t->n - 1].end, (long long)frames, out->past_end);
    }
    if (frames > (int64_t)1 << 31) {
        pg_glove_align_free(out);
        return pg_err_fail(err, "%s: transcript of %lld frames is too long", name ? name : "transcript",
                       (long long)frames);
    }
    if (pg_mat_init(&out->frames, (size_t)frames, v->dim, err)) {
        pg_glove_align_free(out);
        return -1;
    }
    /* Which row owns each frame: the last one covering it (0 = padding). */
    size_t *owner = calloc(frames ? (size_t)frames : 1, sizeof *owner);
    if (!owner) {
        pg_glove_align_free(out);
        return pg_err_fail(err, "out of memory for %lld frames", (long long)frames);
    }
    for (size_t i = 0; i < t->n; i++)
        for (int64_t f = out->rows[i].start_frame; f < out->rows[i].end_frame && f < frames; f++)
            owner[f] = i + 1;
    for (int64_t f = 0; f < frames; f++) {
        if (!owner[f])
            continue;
        const pg_glove_row *r = &out->rows[owner[f] - 1];
        float *dst = pg_mat_row(&out->frames, (size_t)f);
        if (r->known) {
            long pos = pg_vocab_find(v, r->token, strlen(r->token));
            memcpy(dst, pg_vocab_vec(v, (size_t)pos), v->dim * sizeof *dst);
        } else {
            for (size_t k = 0; k < v->dim; k++)
                dst[k] = 1.0f;
        }
    }
    free(owner);
    return 0;
}

void pg_glove_align_free(pg_glove *g)
{
    if (!g)
        return;
    pg_mat_free(&g->frames);
    for (size_t i = 0; i < g->n; i++)
        free(g->rows[i].token);
    free(g->rows);
    memset(g, 0, sizeof *g);
}
