/* pg_synth_motion: see pg_synth_motion.h. The constants here are the ones
 * docs/builtin-dataset.md states; change both together. */
#include "synth/pg_synth_motion.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "motion/pg_genea_skeleton.h"
#include "util/pg_numparse.h"
#include "synth/pg_synth_rng.h"

#define PI 3.14159265358979323846
#define STROKE_W 0.1 /* half the rise of a stroke, s */
#define STROKE_R 0.5 /* its return, s */

double pg_synth_motion_bump(double u)
{
    if (u <= -1.0 || u >= 1.0)
        return 0.0;
    double a = 1.0 - u * u;
    return a * a * a;
}

double pg_synth_motion_stroke(double t)
{
    if (t <= STROKE_W)
        return pg_synth_motion_smoothstep((t + STROKE_W) / (2 * STROKE_W));
    return 1.0 - pg_synth_motion_smoothstep((t - STROKE_W) / STROKE_R);
}

double pg_synth_motion_smoothstep(double u)
{
    if (u <= 0.0)
        return 0.0;
    if (u >= 1.0)
        return 1.0;
    return u * u * u * (u * (6.0 * u - 15.0) + 10.0);
}

int pg_synth_motion_skeleton(pg_bvh *b, pg_err *err)
{
    if (pg_bvh_parse(b, pg_genea_skeleton_bvh, pg_genea_skeleton_bvh_len, "built-in GENEA skeleton",
                     NULL, err) != 0)
        return -1;
    if (b->nframes < 1) {
        pg_bvh_free(b);
        return pg_err_fail(err, "built-in GENEA skeleton: expected one rest frame");
    }
    return 0;
}

/* A slow wander: three sinusoids of weights .5 .3 .2 (|value| <= 1). */
typedef struct sway {
    double f[3], ph[3];
} sway;

static void sway_make(sway *s, pg_synth_rng *r, double fmin, double fmax)
{
    for (int i = 0; i < 3; i++) {
        s->f[i] = pg_synth_rng_range(r, fmin, fmax);
        s->ph[i] = pg_synth_rng_range(r, 0, 2 * PI);
    }
}

static double sway_at(const sway *s, double t)
{
    static const double w[3] = {0.5, 0.3, 0.2};
    double v = 0;
    for (int i = 0; i < 3; i++)
        v += w[i] * sin(2 * PI * s->f[i] * t + s->ph[i]);
    return v;
}

/* Curves over frames. */
typedef struct curves {
    size_t T;
    double *hold[2];   /* gesture hold of the right (0) / left (1) arm, 0..1 */
    double *stroke[2]; /* sum of stroke bumps per arm */
    double *accent;    /* head accents on own stressed syllables */
    double *nod;       /* own phrase-end nods */
    double *lnod;      /* listener nods */
    double *jaw;       /* syllable mouth opening */
    double *turn;      /* 0..1 while holding the floor */
    double *slab;
} curves;

/* Adds amp * bump((t - c) / w) over the frames it covers. */
static void add_bump(double *x, size_t T, double c, double w, double amp)
{
    double f0 = ceil((c - w) * PG_SYNTH_FPS), f1 = floor((c + w) * PG_SYNTH_FPS);
    if (f0 < 0)
        f0 = 0;
    if (f1 > (double)T - 1)
        f1 = (double)T - 1;
    for (double f = f0; f <= f1; f++)
        x[(size_t)f] += amp * pg_synth_motion_bump((f / PG_SYNTH_FPS - c) / w);
}

/* Adds a stroke: amp times a fast C2 rise centred on c (from c - W to
 * c + W, so the speed peaks at c) and a slower return to 0 over R. */
static void add_stroke(double *x, size_t T, double c, double amp)
{
    double f0 = ceil((c - STROKE_W) * PG_SYNTH_FPS);
    double f1 = floor((c + STROKE_W + STROKE_R) * PG_SYNTH_FPS);
    if (f0 < 0)
        f0 = 0;
    if (f1 > (double)T - 1)
        f1 = (double)T - 1;
    for (double f = f0; f <= f1; f++)
        x[(size_t)f] += amp * pg_synth_motion_stroke(f / PG_SYNTH_FPS - c);
}

/* Multiplies prod by (1 - h) for a hold rising over [a0, a1] and falling
 * over [b0, b1] (the OR of holds is 1 - prod). */
static void or_hold(double *prod, size_t T, double a0, double a1, double b0, double b1)
{
    double f0 = ceil(a0 * PG_SYNTH_FPS), f1 = floor(b1 * PG_SYNTH_FPS);
    if (f0 < 0)
        f0 = 0;
    if (f1 > (double)T - 1)
        f1 = (double)T - 1;
    for (double f = f0; f <= f1; f++) {
        double t = f / PG_SYNTH_FPS;
        double h = pg_synth_motion_smoothstep((t - a0) / (a1 - a0)) *
                   (1.0 - pg_synth_motion_smoothstep((t - b0) / (b1 - b0)));
        prod[(size_t)f] *= 1.0 - h;
    }
}

static int curves_make(curves *c, const pg_synth_timeline *tl, int role, pg_synth_rng *rng,
                       pg_err *err)
{
    size_t T = tl->frames;
    c->T = T;
    c->slab = calloc(9 * T, sizeof *c->slab);
    if (!c->slab)
        return pg_err_fail(err, "out of memory for synthetic motion curves");
    double **all[9] = {&c->hold[0], &c->hold[1], &c->stroke[0], &c->stroke[1], &c->accent,
                       &c->nod, &c->lnod, &c->jaw, &c->turn};
    for (int i = 0; i < 9; i++)
        *all[i] = c->slab + (size_t)i * T;
    for (size_t f = 0; f < T; f++)
        c->hold[0][f] = c->hold[1][f] = c->turn[f] = 1.0; /* products, see or_hold */

    for (size_t p = 0; p < tl->nphrases; p++) {
        const pg_synth_phrase *ph = &tl->phrases[p];
        const pg_synth_word *w0 = &tl->words[ph->first_word];
        const pg_synth_word *wl = &tl->words[ph->first_word + ph->nwords - 1];
        if (ph->role == role) {
            /* Own phrase: holds, strokes, accents, jaw, the phrase-end nod. */
            int right = ph->hands == PG_SYNTH_HANDS_RIGHT || ph->hands == PG_SYNTH_HANDS_BOTH;
            int left = ph->hands == PG_SYNTH_HANDS_LEFT || ph->hands == PG_SYNTH_HANDS_BOTH;
            double share = ph->hands == PG_SYNTH_HANDS_BOTH ? 0.85 : 1.0;
            if (right)
                or_hold(c->hold[0], T, ph->start - 0.5, ph->start + 0.1, ph->end, ph->end + 1.0);
            if (left)
                or_hold(c->hold[1], T, ph->start - 0.5, ph->start + 0.1, ph->end, ph->end + 1.0);
            for (size_t s = w0->first_syl; s < wl->first_syl + wl->nsyl; s++) {
                const pg_synth_syllable *y = &tl->syls[s];
                double hw = 0.6 * (y->end - y->start);
                add_bump(c->jaw, T, y->peak, hw > 0.06 ? hw : 0.06, y->loud);
                if (!y->stressed || ph->backchannel)
                    continue;
                if (right)
                    add_stroke(c->stroke[0], T, y->peak, share * y->loud);
                if (left)
                    add_stroke(c->stroke[1], T, y->peak, share * y->loud);
                add_bump(c->accent, T, y->peak, 0.2, y->loud);
            }
            add_bump(c->nod, T, ph->end + 0.15, 0.3, pg_synth_rng_range(rng, 0.8, 1.0));
        } else if (!ph->backchannel) {
            /* The other's phrase end: nod in response unless talking. */
            double amp = pg_synth_rng_range(rng, 0.7, 1.0);
            if (!pg_synth_timeline_speaking(tl, role, ph->end, ph->end + 0.75))
                add_bump(c->lnod, T, ph->end + 0.4, 0.35, amp);
        }
    }
    for (size_t i = 0; i < tl->nturns; i++)
        if (tl->turns[i].role == role)
            or_hold(c->turn, T, tl->turns[i].start - 0.3, tl->turns[i].start + 0.3,
                    tl->turns[i].end, tl->turns[i].end + 0.8);
    for (size_t f = 0; f < T; f++) {
        c->hold[0][f] = 1.0 - c->hold[0][f];
        c->hold[1][f] = 1.0 - c->hold[1][f];
        c->turn[f] = 1.0 - c->turn[f];
    }
    return 0;
}

typedef struct rig {
    const pg_bvh *b;
    double *M;
    size_t nch, T;
    unsigned char *touched; /* per column: animated (to be rounded) */
    pg_err *err;
    int failed;
} rig;

/* Column of a joint's channel; marks it animated. -1 (and a message) if
 * the skeleton lacks it. */
static long col(rig *r, const char *joint, enum pg_channel ch)
{
    long j = pg_bvh_find(r->b, joint);
    if (j >= 0) {
        const pg_joint *jt = &r->b->joints[j];
        for (int k = 0; k < jt->nchannels; k++)
            if (jt->channels[k] == ch) {
                size_t c = jt->chan_offset + (size_t)k;
                r->touched[c] = 1;
                return (long)c;
            }
    }
    if (!r->failed)
        pg_err_fail(r->err, "skeleton lacks joint '%s' or one of its channels (a GENEA skeleton "
                "expected)", joint);
    r->failed = 1;
    return -1;
}

static double *at(rig *r, size_t f, long c)
{
    return &r->M[f * r->nch + (size_t)c];
}

/* Rounds a value to 6 significant digits, as a %g file stores it. */
static double round6(double v)
{
    char buf[PG_NUMFMT_MAX + 1];
    size_t n = pg_numparse_fmt(buf, v, 6);
    double out = v;
    pg_numparse(buf, buf + n, &out);
    return out;
}

int pg_synth_motion_make(pg_bvh *out, const pg_bvh *skeleton, const pg_synth_timeline *tl,
                         int role, pg_err *err)
{
    memset(out, 0, sizeof *out);
    size_t T = tl->frames;
    if (pg_bvh_copy_skeleton(out, skeleton, T, err) != 0)
        return -1;
    size_t nch = out->nchannels;
    for (size_t f = 0; f < T; f++)
        memcpy(out->motion + f * nch, skeleton->motion, nch * sizeof *out->motion);

    rig r = {out, out->motion, nch, T, calloc(nch, 1), err, 0};
    curves c;
    memset(&c, 0, sizeof c);
    if (!r.touched) {
        pg_bvh_free(out);
        return pg_err_fail(err, "out of memory for synthetic motion");
    }
    pg_synth_rng rng;
    pg_synth_rng_derive(&rng, tl->seed, 0x4d4f544e /* "MOTN" */, (uint64_t)role);
    const pg_synth_speaker *sp = &tl->speaker[role];
    double g = sp->gesture;
    if (curves_make(&c, tl, role, &rng, err) != 0)
        goto fail;

    /* Idle parameters. */
    sway s_spine0, s_spine1, s_headY, s_headZ, s_rootX, s_rootZ, s_rootY, s_rootR;
    sway_make(&s_spine0, &rng, 0.05, 0.2);
    sway_make(&s_spine1, &rng, 0.05, 0.2);
    sway_make(&s_headY, &rng, 0.05, 0.25);
    sway_make(&s_headZ, &rng, 0.05, 0.25);
    sway_make(&s_rootX, &rng, 0.02, 0.08);
    sway_make(&s_rootZ, &rng, 0.02, 0.08);
    sway_make(&s_rootY, &rng, 0.03, 0.1);
    sway_make(&s_rootR, &rng, 0.03, 0.1);
    double breath_f = pg_synth_rng_range(&rng, 0.22, 0.3);
    double breath_ph = pg_synth_rng_range(&rng, 0, 2 * PI);
    double place_x = role == PG_SYNTH_INTERLOC ? pg_synth_rng_range(&rng, -8, 8) : 0.0;

    long root_x = col(&r, "body_world", PG_XPOS), root_z = col(&r, "body_world", PG_ZPOS);
    long root_yaw = col(&r, "body_world", PG_YROT);
    long hip_y = col(&r, "b_root", PG_YROT), hip_z = col(&r, "b_root", PG_ZROT);
    long upleg_z[2] = {col(&r, "b_r_upleg", PG_ZROT), col(&r, "b_l_upleg", PG_ZROT)};
    long sp0_z = col(&r, "b_spine0", PG_ZROT), sp1_y = col(&r, "b_spine1", PG_YROT);
    long sp1_x = col(&r, "b_spine1", PG_XROT), sp2_x = col(&r, "b_spine2", PG_XROT);
    long sp3_x = col(&r, "b_spine3", PG_XROT);
    long neck_x = col(&r, "b_neck0", PG_XROT), head_x = col(&r, "b_head", PG_XROT);
    long head_y = col(&r, "b_head", PG_YROT), head_z = col(&r, "b_head", PG_ZROT);
    long jaw_x = col(&r, "b_jaw", PG_XROT);
    static const char *const side[2] = {"r", "l"};
    long arm_z[2], arm_y[2], fore_y[2], wrist_z[2], twist_x[2], shoulder_z[2];
    static const char *const fingers[4] = {"index", "middle", "ring", "pinky"};
    long finger_z[2][4][3];
    for (int a = 0; a < 2; a++) {
        char name[32];
        snprintf(name, sizeof name, "b_%s_arm", side[a]);
        arm_z[a] = col(&r, name, PG_ZROT);
        arm_y[a] = col(&r, name, PG_YROT);
        snprintf(name, sizeof name, "b_%s_forearm", side[a]);
        fore_y[a] = col(&r, name, PG_YROT);
        snprintf(name, sizeof name, "b_%s_wrist", side[a]);
        wrist_z[a] = col(&r, name, PG_ZROT);
        snprintf(name, sizeof name, "b_%s_wrist_twist", side[a]);
        twist_x[a] = col(&r, name, PG_XROT);
        snprintf(name, sizeof name, "b_%s_shoulder", side[a]);
        shoulder_z[a] = col(&r, name, PG_ZROT);
        for (int k = 0; k < 4; k++)
            for (int ph = 0; ph < 3; ph++) {
                snprintf(name, sizeof name, "b_%s_%s%d", side[a], fingers[k], ph + 1);
                finger_z[a][k][ph] = col(&r, name, PG_ZROT);
            }
    }
    if (r.failed)
        goto fail;

    for (size_t f = 0; f < T; f++) {
        double t = (double)f / PG_SYNTH_FPS;
        /* Root: slow drift, weight shift; the interlocutor faces the agent. */
        *at(&r, f, root_x) += place_x + 2.0 * sway_at(&s_rootX, t);
        *at(&r, f, root_z) += (role == PG_SYNTH_INTERLOC ? 160.0 : 0.0) + 1.5 * sway_at(&s_rootZ, t);
        *at(&r, f, root_yaw) += role == PG_SYNTH_INTERLOC ? 180.0 : 0.0;
        *at(&r, f, hip_y) += 1.5 * sway_at(&s_rootY, t);
        double hz = 0.8 * sway_at(&s_rootR, t);
        *at(&r, f, hip_z) += hz;
        *at(&r, f, upleg_z[0]) -= hz;
        *at(&r, f, upleg_z[1]) -= hz;
        /* Spine: sway, breathing, leaning in while holding the floor. */
        double br = sin(2 * PI * breath_f * t + breath_ph);
        *at(&r, f, sp0_z) += 1.2 * sway_at(&s_spine0, t);
        *at(&r, f, sp1_y) += 1.5 * sway_at(&s_spine1, t);
        *at(&r, f, sp1_x) += 2.5 * c.turn[f];
        *at(&r, f, sp2_x) += 0.6 * br;
        *at(&r, f, sp3_x) += 0.4 * br;
        /* Head: phrase-end nods, listener nods, accents, a slow wander. */
        double nod = 7.0 * c.nod[f] + 5.0 * c.lnod[f] + 2.0 * g * c.accent[f];
        *at(&r, f, neck_x) += 0.4 * nod;
        *at(&r, f, head_x) += nod;
        *at(&r, f, head_y) += 3.0 * sway_at(&s_headY, t);
        *at(&r, f, head_z) += 1.5 * sway_at(&s_headZ, t);
        *at(&r, f, jaw_x) += 7.0 * c.jaw[f];
        /* Arms (s = +1 right, -1 left: the mirror negates Y and Z). */
        for (int a = 0; a < 2; a++) {
            double s = a == 0 ? 1.0 : -1.0;
            double H = c.hold[a][f], S = g * c.stroke[a][f];
            *at(&r, f, arm_z[a]) += s * (72.0 - 10.0 * H - 4.0 * S);
            *at(&r, f, arm_y[a]) += s * (8.0 + 15.0 * H + 10.0 * S);
            *at(&r, f, fore_y[a]) += s * (28.0 + 30.0 * H + 24.0 * S);
            *at(&r, f, wrist_z[a]) += s * (5.0 + 12.0 * S);
            *at(&r, f, twist_x[a]) += -25.0 * H;
            *at(&r, f, shoulder_z[a]) += -s * 3.0 * S;
            double open = sp->has_fingers ? 1.0 - 0.5 * H : 1.0;
            for (int k = 0; k < 4; k++) {
                static const double curl[3] = {15.0, 20.0, 12.0};
                for (int ph = 0; ph < 3; ph++)
                    *at(&r, f, finger_z[a][k][ph]) +=
                        s * (curl[ph] + (ph == 0 ? 4.0 * k : 0.0)) * open;
            }
        }
    }
    for (size_t ci = 0; ci < nch; ci++)
        if (r.touched[ci])
            for (size_t f = 0; f < T; f++)
                r.M[f * nch + ci] = round6(r.M[f * nch + ci]);
    free(c.slab);
    free(r.touched);
    return 0;
fail:
    free(c.slab);
    free(r.touched);
    pg_bvh_free(out);
    return -1;
}
