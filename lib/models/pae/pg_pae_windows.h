/* pg_pae_windows: the periodic autoencoder's training samples, built on the
 * fly (SPEC §7).
 *
 * A sample is one frame of one clip; its input is the window of `frames`
 * rows centred on it, with row indices clamped to the clip (the first and
 * last rows repeat past the edges, as the reference's np.clip gather does),
 * transposed to the model's channel-major [C][T] layout. The clips'
 * matrices (rows = frames, cols = C channels) are held once; a batch is
 * gathered from them, so a split never exists 61 times over in memory.
 * Samples are numbered clip by clip in the order clips were added. */
#ifndef PG_PAE_WINDOWS_H
#define PG_PAE_WINDOWS_H

#include <stddef.h>
#include "util/pg_err.h"
#include "util/pg_mat.h"

typedef struct pg_pae_windows {
    int frames;       /* T: window length, odd, >= 1 */
    size_t cols;      /* C: channels of every clip (0 until the first clip) */
    size_t nclips;
    size_t cap;
    pg_mat *clips;    /* owned matrices */
    size_t *first;    /* [nclips + 1]: sample number of each clip's first frame */
} pg_pae_windows;

int pg_pae_windows_init(pg_pae_windows *w, int frames, pg_err *err);
void pg_pae_windows_free(pg_pae_windows *w);

/* Adds a clip, taking ownership of m (left empty). A clip without rows,
 * or with a column count different from the first clip's, is refused
 * (m is then still the caller's). */
int pg_pae_windows_add(pg_pae_windows *w, pg_mat *m, const char *name, pg_err *err);

static inline size_t pg_pae_windows_count(const pg_pae_windows *w)
{
    return w->nclips ? w->first[w->nclips] : 0;
}

/* Clip and frame of sample i (< count). */
void pg_pae_windows_locate(const pg_pae_windows *w, size_t i, size_t *clip, size_t *frame);

/* One window: x[C][T] from rows data[rows][cols], centred on frame. */
void pg_pae_windows_fill(float *x, const float *data, size_t rows, size_t cols, size_t frame,
                        int frames);

/* x[B][C][T] for samples idx[0..B-1]. */
void pg_pae_windows_batch(const pg_pae_windows *w, const size_t *idx, size_t B, float *x);

#endif
