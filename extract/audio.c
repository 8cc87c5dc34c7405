/* pg-audio: the audio stage. For each audio file: load (mono float32,
 * 44.1 kHz), compute the features of SPEC §3 (MFCC, onset envelope, tempo,
 * beats, silences) and store them in one transaction per clip: features
 * mfcc and onset, rows in tempo, beat and silence, and the clip's sample
 * count and rate. A clip whose input hash, parameters and code version are
 * unchanged since its last successful run is skipped. */
#include "cli/pg_cli.h"
#include "audio/pg_audio.h"
#include "audio/pg_beat.h"
#include "dataset/pg_clipname.h"
#include "util/pg_file.h"
#include "util/pg_hash.h"
#include "util/pg_json.h"
#include "audio/pg_mfcc.h"
#include "audio/pg_onset.h"
#include "audio/pg_silence.h"
#include "store/pg_beat_store.h"
#include "store/pg_stage.h"
#include "cli/pg_stage_cli.h"
#include "cli/pg_stage_loop.h"
#include "cli/pg_version.h"
#include "store/pg_store.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *prog = "pg-audio";

/* Bump when what this stage computes for the same input and parameters
 * changes. */
#define AUDIO_CODE_VERSION "audio/1"

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: pg-audio --store STORE [options] FILE.wav...\n"
            "Compute the audio features of each clip and store them: features mfcc\n"
            "(T' x 26, T' = 1 + samples/1470) and onset (T' x 1); rows in tempo, beat and\n"
            "silence; the clip's sample count and rate. Any format libsndfile reads\n"
            "(WAV, FLAC, ...); 44.1 kHz only.\n"
            "\n"
            "Options:\n"
            "  -s, --store STORE       the feature store (created if missing)\n"
            "      --clip NAME         clip name (one FILE only; default: the file stem)\n"
            "      --split SPLIT       set the clip's split (trn, val, tst)\n"
            "      --role ROLE         set the clip's role (main-agent, interloctr)\n"
            "      --true-rate         onset envelope, tempo and beats at the file's true rate\n"
            "                          (the reference lets librosa assume 22050 Hz)\n"
            "      --force             recompute even when up to date\n"
            "      --record-failure    record a failed clip in the store (stage_run)\n"
            "  -h, --help              show this help\n"
            "      --version           show the version, compiler and BLAS\n"
            "Exit status: 0 all clips done or up to date, 1 some clip failed, 2 usage error.\n");
}

typedef struct options {
    pg_stage_cli cli; /* --store, --clip, --split, --role, --force, --record-failure */
    int true_rate;
} options;

/* What one clip's computation produces. */
typedef struct results {
    pg_audio audio;
    pg_mat mfcc, onset;
    pg_beat_result beats;
    pg_silence silence;
    double assumed_rate;
} results;

static void results_free(results *r)
{
    pg_audio_free(&r->audio);
    pg_mat_free(&r->mfcc);
    pg_mat_free(&r->onset);
    pg_beat_result_free(&r->beats);
    pg_silence_free(&r->silence);
}

/* The contexts (FFT plans, filterbanks) are made once for all clips. */
typedef struct engines {
    pg_mfcc mfcc;
    pg_onset onset;
    pg_beat_opts beat;
} engines;

static int params_json(const options *o, const engines *en, char **out, pg_err *e)
{
    const pg_mfcc_opts *m = &en->mfcc.o;
    const pg_onset_opts *on = &en->onset.o;
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_json_kv_int(&j, "sample_rate", PG_AUDIO_RATE);
    pg_json_key(&j, "mfcc");
    pg_json_begin_object(&j);
    pg_json_kv_int(&j, "n_fft", m->n_fft);
    pg_json_kv_int(&j, "hop", m->hop);
    pg_json_kv_int(&j, "n_mels", m->n_mels);
    pg_json_kv_int(&j, "n_mfcc", m->n_mfcc);
    pg_json_kv_num(&j, "top_db", m->top_db);
    pg_json_end_object(&j);
    pg_json_key(&j, "onset");
    pg_json_begin_object(&j);
    if (o->true_rate)
        pg_json_kv_str(&j, "assumed_rate", "true");
    else
        pg_json_kv_num(&j, "assumed_rate", on->sample_rate);
    pg_json_kv_int(&j, "n_fft", on->n_fft);
    pg_json_kv_int(&j, "hop", on->hop);
    pg_json_kv_int(&j, "n_mels", on->n_mels);
    pg_json_kv_num(&j, "top_db", on->top_db);
    pg_json_end_object(&j);
    pg_json_key(&j, "beats");
    pg_json_begin_object(&j);
    pg_json_kv_num(&j, "start_bpm", en->beat.start_bpm);
    pg_json_kv_num(&j, "tightness", en->beat.tightness);
    pg_json_key(&j, "trim");
    pg_json_bool(&j, en->beat.trim);
    pg_json_end_object(&j);
    pg_json_kv_int(&j, "silence_min_run", PG_SILENCE_MIN_RUN);
    pg_json_end_object(&j);
    if (pg_json_finish(&j, e) != 0) {
        pg_json_free(&j);
        return -1;
    }
    *out = j.buf;
    return 0;
}

static int engines_init(engines *en, const options *o, pg_err *e)
{
    memset(en, 0, sizeof *en);
    pg_mfcc_opts mo;
    pg_mfcc_opts_default(&mo);
    pg_onset_opts oo;
    pg_onset_opts_default(&oo);
    if (o->true_rate)
        oo.sample_rate = PG_AUDIO_RATE; /* every accepted file is 44.1 kHz */
    pg_beat_opts_default(&en->beat);
    en->beat.sample_rate = oo.sample_rate;
    if (pg_mfcc_init(&en->mfcc, &mo, e) != 0)
        return -1;
    if (pg_onset_init(&en->onset, &oo, e) != 0) {
        pg_mfcc_free(&en->mfcc);
        return -1;
    }
    return 0;
}

static void engines_free(engines *en)
{
    pg_mfcc_free(&en->mfcc);
    pg_onset_free(&en->onset);
}

static int compute(engines *en, const char *path, results *r, pg_err *e)
{
    memset(r, 0, sizeof *r);
    pg_audio_opts ao;
    pg_audio_opts_default(&ao);
    if (pg_audio_load(&r->audio, path, &ao, e) != 0)
        return -1;
    const float *x = r->audio.samples;
    size_t n = r->audio.n;
    if (pg_mfcc_compute(&en->mfcc, x, n, &r->mfcc, e) != 0)
        return pg_err_prefix(e, "%s", path);
    size_t T = pg_onset_frames(&en->onset, n);
    if (pg_mat_init(&r->onset, T, 1, e) != 0 ||
        pg_onset_envelope(&en->onset, x, n, r->onset.data, e) != 0 ||
        pg_beats_of_envelope(r->onset.data, T, &en->beat, &r->beats, e) != 0 ||
        pg_silence_find(x, n, PG_SILENCE_MIN_RUN, &r->silence, e) != 0)
        return pg_err_prefix(e, "%s", path);
    r->assumed_rate = en->beat.sample_rate;
    return 0;
}

/* Writes everything of one clip inside the open transaction. */
static int write_clip(pg_stage *st, const options *o, const pg_clipname *cn, const char *path,
                      const char *hash, int64_t bytes, const results *r, int hop, pg_err *e)
{
    pg_store *s = st->store;
    int64_t id;
    if (pg_stage_cli_clip_claim(&o->cli, st, cn, &id, e) != 0)
        return -1;
    if (pg_store_source_put(s, id, "wav", path, hash, bytes, e) != 0 ||
        pg_store_clip_set_audio(s, id, (int64_t)r->audio.n, r->audio.sample_rate, e) != 0)
        return -1;
    pg_feature_meta meta = pg_stage_meta(st);
    pg_mat_labels ml, ol;
    if (pg_mfcc_labels(&ml, (int)r->mfcc.cols, e) != 0)
        return -1;
    if (pg_mat_labels_init(&ol, 1, e) != 0 || pg_mat_labels_setf(&ol, 0, e, "onset") != 0) {
        pg_mat_labels_free(&ml);
        return -1;
    }
    int rc = pg_store_put_matrix(s, id, "mfcc", &r->mfcc, &ml, &meta, e);
    if (rc == 0)
        rc = pg_store_put_matrix(s, id, "onset", &r->onset, &ol, &meta, e);
    pg_mat_labels_free(&ml);
    pg_mat_labels_free(&ol);
    if (rc != 0)
        return -1;
    return pg_beat_store_put(s, id, &r->beats, hop, r->assumed_rate, r->audio.sample_rate,
                             &r->silence, e);
}

/* The parameters of a run without options, for the store's stage_defaults. */
static int default_params(char **out, pg_err *e)
{
    options d;
    memset(&d, 0, sizeof d);
    engines en;
    if (engines_init(&en, &d, e) != 0)
        return -1;
    int rc = params_json(&d, &en, out, e);
    engines_free(&en);
    return rc;
}

/* What every file's run uses. */
typedef struct audio_run {
    engines *en;
    const options *o;
} audio_run;

/* One file (a pg_stage_file_fn): 0 done, 1 up to date, -1 failed (message
 * in e). */
static int run_clip(void *ctx, pg_store *s, const char *path, pg_err *e)
{
    const audio_run *run = ctx;
    engines *en = run->en;
    const options *o = run->o;
    pg_clipname cn;
    pg_stage_cli_clipname(&o->cli, path, &cn);
    if (pg_file_check_input(path, "an audio file", e) != 0)
        return -1;
    struct stat sb;
    if (stat(path, &sb) != 0)
        return pg_err_fail(e, "%s: cannot stat", path);
    char hash[17];
    if (pg_hash_file(path, hash, e) != 0)
        return -1;

    int64_t id;
    if (pg_stage_cli_clip_id(&o->cli, s, &cn, &id, e) != 0)
        return -1;
    const char *inputs[1] = {hash};
    pg_stage st;
    int src = pg_stage_cli_start_file(&o->cli, &st, s, id, &cn, inputs, 1, e);
    if (src != 0)
        return src;
    results r;
    if (compute(en, path, &r, e) != 0)
        goto fail;
    if (pg_stage_write_begin(&st, e) != 0) {
        pg_err_prefix(e, "%s", path);
        goto fail;
    }
    if (write_clip(&st, o, &cn, path, hash, (int64_t)sb.st_size, &r, en->onset.o.hop, e) != 0) {
        pg_store_rollback(s);
        pg_err_prefix(e, "%s", path);
        goto fail;
    }
    if (pg_stage_write_commit(&st, e) != 0) {
        pg_err_prefix(e, "%s", path);
        goto fail;
    }
    results_free(&r);
    pg_stage_free(&st);
    return 0;
fail:
    results_free(&r);
    pg_stage_abort(&st, o->cli.record_failure, e->msg);
    pg_stage_free(&st);
    return -1;
}

int main(int argc, char **argv)
{
    enum { O_TRUE_RATE = PG_STAGE_OPT_OWN };
    static const struct option lopts[] = {
        PG_STAGE_LONGOPT_STORE,
        PG_STAGE_LONGOPT_CLIP,
        PG_STAGE_LONGOPTS_SPLIT_ROLE,
        {"true-rate", no_argument, NULL, O_TRUE_RATE},
        PG_STAGE_LONGOPTS_END};
    options o;
    memset(&o, 0, sizeof o);
    pg_stage_cli_init(&o.cli, prog, "audio", AUDIO_CODE_VERSION);
    int c;
    while ((c = getopt_long(argc, argv, "s:h", lopts, NULL)) != -1) {
        int taken = pg_stage_cli_option(&o.cli, c, optarg);
        if (taken < 0)
            return 2;
        if (taken)
            continue;
        switch (c) {
        case O_TRUE_RATE: o.true_rate = 1; break;
        case PG_VERSION_OPT: return pg_version_print(prog);
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (pg_stage_cli_check_files(&o.cli, argc - optind, "audio file"))
        return 2;
    pg_err e = pg_cli_err();
    engines en;
    if (engines_init(&en, &o, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    pg_store s;
    if (params_json(&o, &en, &o.cli.params, &e) != 0 || default_params(&o.cli.defaults, &e) != 0 ||
        pg_store_open(&s, o.cli.store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pg_stage_cli_free(&o.cli);
        engines_free(&en);
        return 1;
    }
    audio_run run = {&en, &o};
    size_t failed =
        pg_stage_loop_files(prog, &s, argv + optind, (size_t)(argc - optind), run_clip, &run);
    pg_store_close(&s);
    pg_stage_cli_free(&o.cli);
    engines_free(&en);
    return failed ? 1 : 0;
}
