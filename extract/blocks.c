/* pg-blocks: the blocks stage (SPEC §5). For each clip of the sessions
 * asked for: its training pieces (phrases cut at silences) with their own
 * beats and the blocks between corrected beats, for every motion clip of
 * the session whose frame count matches the audio (the other role's and
 * the clip's own, as the reference pairs them); and for a main-agent clip,
 * the inference pieces of its timeline (its phrases and the gaps between
 * them, beats of the active speaker) cutting the interlocutor's motion.
 *
 * Inputs from the store: phrases (pg-text), motion frame counts (pg-motion)
 * and the WAV paths of clip_source (pg-register / pg-audio); the audio is
 * read again for the per-piece beats and the silences. One transaction per
 * clip; a clip whose inputs, parameters and code version are unchanged is
 * skipped. */
#include "cli/pg_cli.h"
#include "cli/pg_opt.h"
#include "audio/pg_audio.h"
#include "audio/pg_beat.h"
#include "util/pg_json.h"
#include "audio/pg_onset.h"
#include "text/pg_phrase.h"
#include "segment/pg_segment.h"
#include "audio/pg_silence.h"
#include "store/pg_clip_select_store.h"
#include "store/pg_piece_store.h"
#include "store/pg_stage.h"
#include "store/pg_stage_run_store.h"
#include "cli/pg_stage_cli.h"
#include "cli/pg_stage_loop.h"
#include "cli/pg_version.h"
#include "store/pg_store.h"
#include "store/pg_text_store.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *prog = "pg-blocks";

/* Bump when what this stage computes for the same inputs changes. */
#define BLOCKS_CODE_VERSION "blocks/1"

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: pg-blocks --store STORE [options] (--session NAME... | --clip NAME... | --all)\n"
            "VQ-VAE pieces and beat blocks from what the store holds (phrases from\n"
            "pg-text, motion frame counts from pg-motion, WAV paths from clip_source).\n"
            "\n"
            "Options:\n"
            "  -s, --store STORE      the feature store\n"
            "      --session NAME     both clips of a session (repeatable)\n"
            "      --clip NAME        one clip (repeatable)\n"
            "      --all              every clip in the store\n"
            "      --kind K           train, infer or both (default both)\n"
            "      --cut C            reference (default: the reference's overlapping pieces\n"
            "                         when a phrase holds several silences) or split (the\n"
            "                         non-overlapping pieces between the silences)\n"
            "      --true-rate        beats at the file's true rate (the reference lets\n"
            "                         librosa assume 22050 Hz)\n"
            "      --force            recompute even when up to date\n"
            "      --record-failure   record a failed clip in the store (stage_run)\n"
            "  -h, --help             show this help\n"
            "      --version          show the version, compiler and BLAS\n"
            "Exit status: 0 all clips done or up to date, 1 some clip failed, 2 usage error.\n");
}

enum { KIND_TRAIN = 1, KIND_INFER = 2 };

typedef struct options {
    pg_stage_cli cli; /* --store, --force, --record-failure (--clip here is this program's) */
    int kinds, true_rate;
    pg_segment_opts seg;
} options;

/* ---- the beat tracker, one onset context for all pieces ---- */

typedef struct tracker {
    pg_onset onset;
    pg_beat_opts beat;
} tracker;

static int track(void *ctx, const float *x, size_t n, double *tempo, int64_t **frames,
                 size_t *nframes, pg_err *err)
{
    tracker *t = ctx;
    size_t nf = pg_onset_frames(&t->onset, n);
    float *env = malloc(nf * sizeof *env);
    if (!env)
        return pg_err_fail(err, "out of memory for an onset envelope of %zu frames", nf);
    pg_beat_result r;
    if (pg_onset_envelope(&t->onset, x, n, env, err) ||
        pg_beats_of_envelope(env, nf, &t->beat, &r, err)) {
        free(env);
        return -1;
    }
    free(env);
    *tempo = r.tempo;
    *nframes = r.n_beats;
    *frames = NULL;
    if (r.n_beats) {
        *frames = malloc(r.n_beats * sizeof **frames);
        if (!*frames) {
            pg_beat_result_free(&r);
            return pg_err_fail(err, "out of memory");
        }
        memcpy(*frames, r.frames, r.n_beats * sizeof **frames);
    }
    pg_beat_result_free(&r);
    return 0;
}

/* ---- reading the store ---- */

typedef struct clip_data {
    pg_clip_info info;
    int has_wav;
    char wav[4096];
    char wav_hash[17];
    char text_key[17];   /* "" when pg-text has not run */
    pg_phrase *ph;
    size_t nph;
    pg_audio audio;      /* loaded on demand */
    int loaded;
} clip_data;

static void clip_data_free(clip_data *c)
{
    free(c->ph);
    if (c->loaded)
        pg_audio_free(&c->audio);
    memset(c, 0, sizeof *c);
}

static int clip_data_read(pg_store *s, int64_t id, clip_data *c, pg_err *e)
{
    memset(c, 0, sizeof *c);
    if (pg_store_clip_get(s, id, &c->info, e))
        return -1;
    int rc = pg_store_source_get(s, id, "wav", c->wav, sizeof c->wav, c->wav_hash, e);
    if (rc < 0)
        return -1;
    c->has_wav = rc == 0;
    if (pg_stage_run_store_key(s, id, "text", c->text_key, e))
        return -1;
    return c->text_key[0] ? pg_text_store_get_phrases(s, id, &c->ph, &c->nph, e) : 0;
}

static int clip_audio(clip_data *c, pg_err *e)
{
    if (c->loaded)
        return 0;
    if (!c->has_wav)
        return pg_err_fail(e, "clip %s: no audio file recorded (run pg-register or pg-audio first)",
                       c->info.name);
    pg_audio_opts ao;
    pg_audio_opts_default(&ao);
    if (pg_audio_load(&c->audio, c->wav, &ao, e))
        return -1;
    c->loaded = 1;
    return 0;
}

/* ---- one clip ---- */

static int params_json(const options *o, char **out, pg_err *e)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_json_kv_str(&j, "kind", o->kinds == (KIND_TRAIN | KIND_INFER) ? "both"
                               : o->kinds == KIND_TRAIN ? "train" : "infer");
    pg_json_kv_str(&j, "cut", o->seg.cut == PG_CUT_SPLIT ? "split" : "reference");
    pg_json_kv_num(&j, "sample_rate", o->seg.sample_rate);
    pg_json_kv_int(&j, "hop", (long long)o->seg.hop);
    pg_json_kv_int(&j, "min_beat", (long long)o->seg.min_beat);
    pg_json_kv_int(&j, "max_beat", (long long)o->seg.max_beat);
    pg_json_kv_int(&j, "min_piece", (long long)o->seg.min_piece);
    pg_json_kv_int(&j, "silence_min_run", PG_SILENCE_MIN_RUN);
    pg_json_key(&j, "true_rate");
    pg_json_bool(&j, o->true_rate);
    pg_json_end_object(&j);
    if (pg_json_finish(&j, e)) {
        pg_json_free(&j);
        return -1;
    }
    *out = j.buf;
    return 0;
}

static void report_skipped(const char *clip, const pg_segments *g)
{
    for (size_t i = 0; i < g->n_pieces; i++)
        if (g->pieces[i].skipped)
            fprintf(stderr, "%s: clip %s: training piece %zu (samples %lld..%lld) skipped: %s\n",
                    prog, clip, i, (long long)g->pieces[i].start_sample,
                    (long long)g->pieces[i].end_sample, g->pieces[i].reason);
}

/* 0 done, 1 up to date, -1 failed. `a` is the clip, `b` its partner (NULL
 * when it has none). */
static int run_clip(pg_store *s, const options *o, tracker *tr, clip_data *a, clip_data *b,
                    pg_err *e)
{
    char frames_a[32], frames_b[32];
    snprintf(frames_a, sizeof frames_a, "frames=%lld", (long long)a->info.frames);
    snprintf(frames_b, sizeof frames_b, "partner_frames=%lld", b ? (long long)b->info.frames : -2);
    const char *inputs[6] = {a->wav_hash, a->text_key, frames_a, frames_b,
                             b ? b->wav_hash : "", b ? b->info.name : ""};
    pg_stage st;
    int src = pg_stage_cli_start(&o->cli, &st, s, a->info.id, a->info.name, inputs, 6, e);
    if (src != 0)
        return src;
    pg_segments train = {0}, infer = {0};
    int rc = -1, did_train = 0, did_infer = 0;
    int64_t hop = o->seg.hop;
    /* Training: the motion clips whose frames equal samples / hop exactly. */
    int64_t motions[2];
    size_t nmotion = 0;
    if (o->kinds & KIND_TRAIN) {
        if (!a->text_key[0]) {
            pg_err_fail(e, "clip %s: no phrases (run pg-text first)", a->info.name);
            goto fail;
        }
        if (clip_audio(a, e))
            goto fail;
        int64_t n = (int64_t)a->audio.n;
        const clip_data *cand[2] = {b, a}; /* the other role's motion first, as the reference */
        for (int k = 0; k < 2; k++)
            if (cand[k] && cand[k]->info.frames >= 0 && n == cand[k]->info.frames * hop)
                motions[nmotion++] = cand[k]->info.id;
        if (nmotion) {
            pg_silence sil;
            if (pg_silence_find(a->audio.samples, a->audio.n, PG_SILENCE_MIN_RUN, &sil, e))
                goto fail;
            int trc = pg_segment_train(a->ph, a->nph, sil.first, sil.last, sil.n,
                                       a->audio.samples, a->audio.n, n / hop, &o->seg, track, tr,
                                       &train, e);
            pg_silence_free(&sil);
            if (trc)
                goto fail;
            did_train = 1;
            report_skipped(a->info.name, &train);
        } else {
            fprintf(stderr, "%s: clip %s: no motion with %lld frames (samples / %lld): no "
                    "training blocks, as the reference\n", prog, a->info.name,
                    (long long)(n / hop), (long long)hop);
        }
    }
    /* Inference: a main-agent clip's timeline over the interlocutor's motion. */
    if ((o->kinds & KIND_INFER) && b && !strcmp(a->info.role, "main-agent") &&
        !strcmp(b->info.role, "interloctr")) {
        if (b->info.frames < 0) {
            pg_err_fail(e, "clip %s: the interlocutor %s has no motion (run pg-motion first)",
                    a->info.name, b->info.name);
            goto fail;
        }
        if (!a->text_key[0]) {
            pg_err_fail(e, "clip %s: no phrases (run pg-text first)", a->info.name);
            goto fail;
        }
        if (clip_audio(a, e) || clip_audio(b, e))
            goto fail;
        if (pg_segment_infer(a->ph, a->nph, a->audio.samples, a->audio.n, b->audio.samples,
                             b->audio.n, b->info.frames, &o->seg, track, tr, &infer, e)) {
            pg_err_prefix(e, "clip %s", a->info.name);
            goto fail;
        }
        did_infer = 1;
    }
    if (pg_stage_write_begin(&st, e))
        goto fail;
    if (pg_piece_store_delete(s, a->info.id, e))
        goto fail_tx;
    if (did_train) {
        if (pg_piece_store_put_pieces(s, a->info.id, "train", &train, a->info.id, a->info.id, e))
            goto fail_tx;
        for (size_t k = 0; k < nmotion; k++)
            if (pg_piece_store_put_blocks(s, motions[k], "train", a->info.id, &train, e))
                goto fail_tx;
    }
    if (did_infer &&
        (pg_piece_store_put_pieces(s, a->info.id, "infer", &infer, a->info.id, b->info.id, e) ||
         pg_piece_store_put_blocks(s, b->info.id, "infer", a->info.id, &infer, e)))
        goto fail_tx;
    if (pg_stage_write_commit(&st, e))
        goto fail;
    fprintf(stderr, "%s: clip %s:", prog, a->info.name);
    if (did_train)
        fprintf(stderr, " %zu training pieces (%zu skipped), %zu blocks x %zu motions;",
                train.n_pieces, train.n_skipped, train.n_blocks, nmotion);
    if (did_infer)
        fprintf(stderr, " %zu inference pieces, %zu blocks over %s;", infer.n_pieces,
                infer.n_blocks, b->info.name);
    if (!did_train && !did_infer)
        fprintf(stderr, " nothing to cut;");
    fputc('\n', stderr);
    rc = 0;
    goto done;
fail_tx:
    pg_store_rollback(s);
fail:
    pg_stage_abort(&st, o->cli.record_failure, e->msg);
done:
    pg_segments_free(&train);
    pg_segments_free(&infer);
    pg_stage_free(&st);
    return rc;
}

/* ---- which clips ---- */

typedef struct id_list {
    int64_t *v;
    size_t n, cap;
} id_list;

static int id_push(id_list *l, int64_t id, pg_err *e)
{
    for (size_t i = 0; i < l->n; i++)
        if (l->v[i] == id)
            return 0;
    if (l->n == l->cap) {
        size_t nc = l->cap ? l->cap * 2 : 16;
        int64_t *nv = realloc(l->v, nc * sizeof *nv);
        if (!nv)
            return pg_err_fail(e, "out of memory");
        l->v = nv;
        l->cap = nc;
    }
    l->v[l->n++] = id;
    return 0;
}

/* Adds the clips `by` names to l (each once); *found counts them. */
static int select_ids(pg_store *s, pg_clip_select_by by, const char *arg, id_list *l,
                      size_t *found, pg_err *e)
{
    int64_t *v;
    if (pg_clip_select_store_ids(s, by, arg, &v, found, e))
        return -1;
    int rc = 0;
    for (size_t i = 0; i < *found && rc == 0; i++)
        rc = id_push(l, v[i], e);
    free(v);
    return rc;
}

/* Frees the option lists on the way out of main. */
static int finish_args(const char **sessions, const char **clips, int code)
{
    free(sessions);
    free(clips);
    return code;
}

int main(int argc, char **argv)
{
    /* --clip is repeatable here and names stored clips: this program's own */
    enum { O_SESSION = PG_STAGE_OPT_OWN, O_CLIP, O_ALL, O_KIND, O_CUT, O_TRUE };
    static const struct option lopts[] = {
        PG_STAGE_LONGOPT_STORE,
        {"session", required_argument, NULL, O_SESSION},
        {"clip", required_argument, NULL, O_CLIP},
        {"all", no_argument, NULL, O_ALL},
        {"kind", required_argument, NULL, O_KIND},
        {"cut", required_argument, NULL, O_CUT},
        {"true-rate", no_argument, NULL, O_TRUE},
        PG_STAGE_LONGOPTS_END};
    options o;
    memset(&o, 0, sizeof o);
    pg_stage_cli_init(&o.cli, prog, "blocks", BLOCKS_CODE_VERSION);
    o.kinds = KIND_TRAIN | KIND_INFER;
    pg_segment_opts_default(&o.seg);
    const char **sessions = calloc((size_t)argc, sizeof *sessions);
    const char **clips = calloc((size_t)argc, sizeof *clips);
    if (!sessions || !clips) {
        fprintf(stderr, "%s: out of memory\n", prog);
        return finish_args(sessions, clips, 1);
    }
    static const char *const kind_names[] = {"train", "infer", "both", NULL};
    static const int kind_values[] = {KIND_TRAIN, KIND_INFER, KIND_TRAIN | KIND_INFER};
    static const char *const cut_names[] = {"reference", "split", NULL};
    static const int cut_values[] = {PG_CUT_REFERENCE, PG_CUT_SPLIT};
    size_t nsess = 0, nclips = 0;
    int all = 0, c, k;
    while ((c = getopt_long(argc, argv, "s:h", lopts, NULL)) != -1) {
        int taken = pg_stage_cli_option(&o.cli, c, optarg);
        if (taken < 0)
            return finish_args(sessions, clips, 2);
        if (taken)
            continue;
        switch (c) {
        case O_SESSION: sessions[nsess++] = optarg; break;
        case O_CLIP: clips[nclips++] = optarg; break;
        case O_ALL: all = 1; break;
        case O_KIND:
            if (pg_opt_choice(optarg, kind_names, &k))
                return finish_args(sessions, clips,
                                   pg_opt_bad(prog, "kind", optarg, "train, infer or both"));
            o.kinds = kind_values[k];
            break;
        case O_CUT:
            if (pg_opt_choice(optarg, cut_names, &k))
                return finish_args(sessions, clips,
                                   pg_opt_bad(prog, "cut", optarg, "reference or split"));
            o.seg.cut = cut_values[k];
            break;
        case O_TRUE: o.true_rate = 1; break;
        case PG_VERSION_OPT: return finish_args(sessions, clips, pg_version_print(prog));
        case 'h': usage(stdout); return finish_args(sessions, clips, 0);
        default: usage(stderr); return finish_args(sessions, clips, 2);
        }
    }
    if (pg_stage_cli_check_store(&o.cli))
        return finish_args(sessions, clips, 2);
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s' (clips are named with --session, --clip "
                "or --all)\n", prog, argv[optind]);
        return finish_args(sessions, clips, 2);
    }
    if (!nsess && !nclips && !all) {
        fprintf(stderr, "%s: expected --session NAME, --clip NAME or --all (see --help)\n", prog);
        return finish_args(sessions, clips, 2);
    }
    pg_err e = pg_cli_err();
    pg_store s;
    options dflt;
    memset(&dflt, 0, sizeof dflt);
    dflt.kinds = KIND_TRAIN | KIND_INFER;
    pg_segment_opts_default(&dflt.seg);
    if (params_json(&o, &o.cli.params, &e) || params_json(&dflt, &o.cli.defaults, &e) ||
        pg_store_open(&s, o.cli.store, 0, &e)) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pg_stage_cli_free(&o.cli);
        return finish_args(sessions, clips, 1);
    }
    int status = 0;
    id_list ids = {0};
    size_t found;
    for (size_t i = 0; i < nsess && !status; i++) {
        if (select_ids(&s, PG_CLIP_SELECT_SESSION, sessions[i], &ids, &found, &e))
            status = 1;
        else if (!found) {
            fprintf(stderr, "%s: no clips of session '%s' in the store\n", prog, sessions[i]);
            status = 1;
        }
    }
    for (size_t i = 0; i < nclips && !status; i++) {
        if (select_ids(&s, PG_CLIP_SELECT_NAME, clips[i], &ids, &found, &e))
            status = 1;
        else if (!found) {
            fprintf(stderr, "%s: no clip named '%s' in the store\n", prog, clips[i]);
            status = 1;
        }
    }
    if (all && !status && select_ids(&s, PG_CLIP_SELECT_ALL, NULL, &ids, &found, &e))
        status = 1;
    if (status && e.msg[0])
        fprintf(stderr, "%s: %s\n", prog, e.msg);

    tracker tr;
    pg_onset_opts oo;
    pg_onset_opts_default(&oo);
    pg_beat_opts_default(&tr.beat);
    if (o.true_rate) {
        oo.sample_rate = PG_AUDIO_RATE;
        tr.beat.sample_rate = PG_AUDIO_RATE;
    }
    int have_onset = 0;
    if (!status) {
        if (pg_onset_init(&tr.onset, &oo, &e)) {
            fprintf(stderr, "%s: %s\n", prog, e.msg);
            status = 1;
        } else {
            have_onset = 1;
        }
    }
    pg_stage_loop loop;
    pg_stage_loop_init(&loop, prog, ids.n);
    for (size_t i = 0; i < ids.n && !status; i++) {
        clip_data a, b;
        int64_t partner;
        e = pg_cli_err();
        memset(&b, 0, sizeof b);
        int rc = clip_data_read(&s, ids.v[i], &a, &e);
        pg_stage_loop_show(&loop, i, a.info.name);
        int prc = rc ? -1 : pg_store_clip_partner(&s, ids.v[i], &partner, &e);
        if (prc == 0)
            rc = clip_data_read(&s, partner, &b, &e);
        else if (prc < 0)
            rc = -1;
        if (rc == 0)
            rc = run_clip(&s, &o, &tr, &a, prc == 0 ? &b : NULL, &e);
        pg_stage_loop_result(&loop, rc, &e);
        clip_data_free(&a);
        clip_data_free(&b);
    }
    size_t failed = pg_stage_loop_finish(&loop);
    if (have_onset)
        pg_onset_free(&tr.onset);
    pg_store_close(&s);
    free(ids.v);
    pg_stage_cli_free(&o.cli);
    free(sessions);
    free(clips);
    return status ? status : failed ? 1 : 0;
}
