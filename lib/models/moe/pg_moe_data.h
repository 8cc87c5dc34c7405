/* pg_moe_data: the motion generator's samples, built on the fly from the
 * clips' features (loaded by pg_moe_store; SPEC §7 "Motion generator"; FineMotion src/mann/dataset.py with
 * vel_included, the reference's final setup).
 *
 * A clip holds its features once: the character state (the state features
 * concatenated column-wise, T rows), the control features (concatenated
 * after zero-padding the shorter ones to the longest, as make_dataset does:
 * MFCC has T + 1 rows, GloVe ⌈30·end⌉, codes T), the phases and their
 * velocities. A sample is one frame i of one clip; a batch gathers
 *
 *   state    [S]        X^S of frame i (normalised)
 *   control  [W][Cc]    control rows i − W/2 … i + W/2, zero past the edges
 *   phase    [13][P]    phases at i − 30, i − 25, …, i + 30, zero past the edges
 *   target   [S + 7·2P] X^S of frame i + 1, then for m = 0…6 the phases and
 *                       phase velocities of frame i + 1 + 5m ([phase(P),
 *                       vel(P)] per offset), zero past the clip's end
 *
 * so a split never exists 61 times over in memory. The last frame of a clip
 * is skipped unless include_last (then its next state is zero, as the
 * reference's). Normalisation (pg_moe_norm): the state, the phases and the
 * phase velocities each by their own per-column mean and standard
 * deviation over the training clips (ddof 0, the reference's normalize.py;
 * a column whose deviation is below PG_MOE_STD_EPS gets 1, so a constant
 * column normalises to 0 instead of dividing by zero). The control
 * features are not normalised. */
#ifndef PG_MOE_DATA_H
#define PG_MOE_DATA_H

#include <stddef.h>
#include <stdint.h>
#include "util/pg_err.h"

#define PG_MOE_MAX_FEATURES 8
#define PG_MOE_NAME_MAX 64
/* The gather geometry of the reference (2 s at 30 fps, 13 samples). */
#define PG_MOE_WINDOW 61       /* control window frames */
#define PG_MOE_PHASE_SAMPLES 13 /* phase samples in the gating input */
#define PG_MOE_PHASE_PAD 30    /* they span −30 … +30 frames */
#define PG_MOE_FUTURES 7       /* predicted phase offsets 0, 5, …, 30 */
#define PG_MOE_STD_EPS 1e-6

/* Offset k (0 … 12) of the phase gather window: numpy.linspace(−30, 30, 13,
 * dtype=int), i.e. −30 + 5k; the futures are offsets 6 … 12 (0 … 30). */
int pg_moe_data_phase_offset(int k);

typedef struct pg_moe_features {
    int nstate, ncontrol;
    char state[PG_MOE_MAX_FEATURES][PG_MOE_NAME_MAX];   /* e.g. rot6d, velocities */
    char control[PG_MOE_MAX_FEATURES][PG_MOE_NAME_MAX]; /* e.g. mfcc, glove, codes */
    char phase[PG_MOE_NAME_MAX];                        /* phase; velocities: "<phase>_vel" */
} pg_moe_features;

/* Parses a comma-separated list ("mfcc,glove,codes") into names[]; empty
 * items, duplicates, more than PG_MOE_MAX_FEATURES or over-long names fail
 * naming `what` (e.g. "--control"). */
int pg_moe_data_parse_list(char names[][PG_MOE_NAME_MAX], int *n, const char *list, const char *what,
                      pg_err *err);

typedef struct pg_moe_clip {
    char name[256];
    int64_t id;
    size_t frames;       /* T: motion frames; 0 when loaded without motion */
    size_t crows;        /* rows of the control matrix (the longest control feature) */
    int S, Cc, P;        /* widths (S, P: 0 without motion) */
    float *state;        /* [T][S] */
    float *control;      /* [crows][Cc] */
    float *phase;        /* [T][P] */
    float *phase_vel;    /* [T][P] */
    uint64_t key;        /* hash of the used features' data hashes */
} pg_moe_clip;

/* A clip is loaded by pg_moe_store_clip_load. */
void pg_moe_data_clip_free(pg_moe_clip *c);

/* Per-column statistics: normalised = (x − mean) / std. */
typedef struct pg_moe_norm {
    int S, P;
    float *mem;                      /* one allocation */
    float *state_mean, *state_std;   /* [S] */
    float *phase_mean, *phase_std;   /* [P] */
    float *vel_mean, *vel_std;       /* [P] */
} pg_moe_norm;

int pg_moe_data_norm_init(pg_moe_norm *n, int S, int P, pg_err *err);
void pg_moe_data_norm_free(pg_moe_norm *n);
/* Mean and std (ddof 0, in double) over every frame of the clips. */
void pg_moe_data_norm_compute(pg_moe_norm *n, const pg_moe_clip *clips, size_t nclips);
/* Normalises a clip's state, phases and velocities in place. */
void pg_moe_data_norm_apply(const pg_moe_norm *n, pg_moe_clip *c);
/* The inverse for states: x[rows][S] (normalised, in double) back to the
 * data's scale in place, x · std + mean. */
void pg_moe_data_norm_denorm_state(const pg_moe_norm *n, double *x, size_t rows);

/* A training or validation set: clips and their sample numbering. */
typedef struct pg_moe_set {
    int S, Cc, P;        /* widths of every clip (from the first) */
    int include_last;    /* 1: the last frame of a clip is a sample too */
    size_t nclips, cap;
    pg_moe_clip *clips;  /* owned */
    size_t *first;       /* [nclips + 1]: sample number of each clip's first frame */
} pg_moe_set;

void pg_moe_data_set_init(pg_moe_set *d, int include_last);
void pg_moe_data_set_free(pg_moe_set *d);
/* Takes ownership of *c (left zeroed). A clip without motion, with no
 * sample, or with widths other than the first clip's is refused (c is then
 * still the caller's). */
int pg_moe_data_set_add(pg_moe_set *d, pg_moe_clip *c, pg_err *err);

static inline size_t pg_moe_set_count(const pg_moe_set *d)
{
    return d->nclips ? d->first[d->nclips] : 0;
}

/* Inputs and targets of samples idx[0 … B−1]: state[B][S],
 * control[B][W][Cc], phase[B][13·P], target[B][S + 7·2P] (target may be
 * NULL). */
void pg_moe_data_set_batch(const pg_moe_set *d, const size_t *idx, size_t B, float *state,
                      float *control, float *phase, float *target);

/* The gating input of frame i from a phase matrix ph[T][P]: out[13][P]. */
void pg_moe_data_phase_window(float *out, const float *ph, size_t T, int P, long i);

#endif
