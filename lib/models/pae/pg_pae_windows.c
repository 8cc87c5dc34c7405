/* pg_pae_windows: see pg_pae_windows.h. */
#include "models/pae/pg_pae_windows.h"

#include <stdlib.h>
#include <string.h>

int pg_pae_windows_init(pg_pae_windows *w, int frames, pg_err *err)
{
    memset(w, 0, sizeof *w);
    if (frames < 1 || frames % 2 == 0)
        return pg_err_fail(err, "pae windows: %d frames per window (expected an odd number >= 1)",
                       frames);
    w->frames = frames;
    w->first = calloc(1, sizeof *w->first);
    if (!w->first)
        return pg_err_fail(err, "pae windows: out of memory");
    return 0;
}

void pg_pae_windows_free(pg_pae_windows *w)
{
    for (size_t i = 0; i < w->nclips; i++)
        pg_mat_free(&w->clips[i]);
    free(w->clips);
    free(w->first);
    memset(w, 0, sizeof *w);
}

int pg_pae_windows_add(pg_pae_windows *w, pg_mat *m, const char *name, pg_err *err)
{
    if (m->rows == 0)
        return pg_err_fail(err, "clip %s: no frames (expected at least one row)", name);
    if (w->nclips > 0 && m->cols != w->cols)
        return pg_err_fail(err, "clip %s: %zu channels, the clips before it have %zu", name, m->cols,
                       w->cols);
    if (w->nclips == w->cap) {
        size_t cap = w->cap ? 2 * w->cap : 16;
        pg_mat *nc = realloc(w->clips, cap * sizeof *nc);
        if (!nc)
            return pg_err_fail(err, "pae windows: out of memory");
        w->clips = nc;
        size_t *nf = realloc(w->first, (cap + 1) * sizeof *nf);
        if (!nf)
            return pg_err_fail(err, "pae windows: out of memory");
        w->first = nf;
        w->cap = cap;
    }
    w->cols = m->cols;
    w->clips[w->nclips] = *m;
    w->first[w->nclips + 1] = w->first[w->nclips] + m->rows;
    w->nclips++;
    memset(m, 0, sizeof *m);
    return 0;
}

void pg_pae_windows_locate(const pg_pae_windows *w, size_t i, size_t *clip, size_t *frame)
{
    /* binary search for the last clip whose first sample is <= i */
    size_t lo = 0, hi = w->nclips;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (w->first[mid] <= i)
            lo = mid;
        else
            hi = mid;
    }
    *clip = lo;
    *frame = i - w->first[lo];
}

void pg_pae_windows_fill(float *x, const float *data, size_t rows, size_t cols, size_t frame,
                        int frames)
{
    long half = frames / 2, last = (long)rows - 1;
    for (int t = 0; t < frames; t++) {
        long r = (long)frame + t - half;
        r = r < 0 ? 0 : r > last ? last : r;
        const float *row = data + (size_t)r * cols;
        for (size_t c = 0; c < cols; c++)
            x[c * (size_t)frames + (size_t)t] = row[c];
    }
}

void pg_pae_windows_batch(const pg_pae_windows *w, const size_t *idx, size_t B, float *x)
{
    size_t per = w->cols * (size_t)w->frames;
    for (size_t b = 0; b < B; b++) {
        size_t clip, frame;
        pg_pae_windows_locate(w, idx[b], &clip, &frame);
        const pg_mat *m = &w->clips[clip];
        pg_pae_windows_fill(x + b * per, m->data, m->rows, m->cols, frame, w->frames);
    }
}
