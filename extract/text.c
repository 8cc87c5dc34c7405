/* pg-text: the text stage. Imports the word-vector file into the store once
 * (later runs recognise it without reading it), then for each transcript:
 * reads the TSV, tokenises, looks up only the clip's distinct tokens in the
 * stored vocabulary, aligns the vectors to motion frames (SPEC §4) and
 * stores the word rows, the phrase rows and the `glove` feature (T'' x D)
 * in one transaction per clip. A clip whose transcript, vocabulary,
 * parameters and code version are unchanged is skipped. */
#include "cli/pg_cli.h"
#include "cli/pg_opt.h"
#include "dataset/pg_clipname.h"
#include "util/pg_file.h"
#include "text/pg_glove_align.h"
#include "util/pg_hash.h"
#include "util/pg_json.h"
#include "text/pg_phrase.h"
#include "cli/pg_progress.h"
#include "store/pg_stage.h"
#include "cli/pg_stage_cli.h"
#include "cli/pg_stage_loop.h"
#include "cli/pg_version.h"
#include "store/pg_store.h"
#include "store/pg_text_store.h"
#include "text/pg_tsv.h"
#include "store/pg_vocab_store.h"

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *prog = "pg-text";

/* Bump when what this stage computes for the same inputs changes. */
#define TEXT_CODE_VERSION "text/1"

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: pg-text --store STORE --vectors FILE [options] FILE.tsv...\n"
            "       pg-text --store STORE --vectors FILE --import-only\n"
            "Import a GloVe/word2vec text file into the store (once), then for each\n"
            "transcript store its words, phrases and the frame-aligned vectors `glove`.\n"
            "\n"
            "Options:\n"
            "  -s, --store STORE      the feature store (created if missing)\n"
            "  -v, --vectors FILE     word vectors: `word v1 ... vD` lines, optional\n"
            "                         word2vec header `count dim`\n"
            "      --dim D            expected vector dimension (default: from the file)\n"
            "      --import-only      import the vectors and exit\n"
            "      --clip NAME        clip name (one FILE only; default: the file stem)\n"
            "      --fps FPS          frames per second of the alignment (default 30)\n"
            "      --pause S          phrase break: a pause longer than S seconds (default 0.5)\n"
            "      --force            recompute even when up to date\n"
            "      --record-failure   record a failed clip in the store (stage_run)\n"
            "  -h, --help             show this help\n"
            "      --version          show the version, compiler and BLAS\n"
            "Exit status: 0 all clips done or up to date, 1 some clip failed, 2 usage error.\n");
}

typedef struct options {
    pg_stage_cli cli; /* --store, --clip, --force, --record-failure; the defaults are those of
                         a run without options over the same vectors */
    const char *vectors;
    size_t dim;
    double fps, pause;
    int import_only;
} options;

static int params_json(const options *o, const pg_vocab_ref *ref, char **out, pg_err *e)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_json_kv_num(&j, "fps", o->fps);
    pg_json_kv_num(&j, "pause_s", o->pause);
    pg_json_kv_str(&j, "vectors_hash", ref->hash);
    pg_json_kv_int(&j, "dim", (long long)ref->dim);
    pg_json_end_object(&j);
    if (pg_json_finish(&j, e) != 0) {
        pg_json_free(&j);
        return -1;
    }
    *out = j.buf;
    return 0;
}

/* What every transcript's run uses: the vocabulary is the store's. */
typedef struct text_run {
    const options *o;
    const pg_vocab_ref *ref;
} text_run;

/* One transcript (a pg_stage_file_fn): 0 done, 1 up to date, -1 failed
 * (message in e). */
static int run_clip(void *ctx, pg_store *s, const char *path, pg_err *e)
{
    const text_run *run = ctx;
    const options *o = run->o;
    const pg_vocab_ref *ref = run->ref;
    pg_clipname cn;
    pg_stage_cli_clipname(&o->cli, path, &cn);
    if (pg_file_check_input(path, "a TSV transcript file", e) != 0)
        return -1;
    pg_file fb;
    if (pg_file_read(&fb, path, PG_TSV_MAX_BYTES, e) != 0)
        return -1;
    char hash[17];
    pg_hash_hex(pg_hash64(fb.data, fb.size, 0), hash);
    int64_t bytes = (int64_t)fb.size;

    int64_t id;
    pg_stage st;
    const char *inputs[2] = {hash, ref->hash};
    /* the clip's split and role come from its name only (no --split, --role) */
    int src = pg_stage_cli_clip_id(&o->cli, s, &cn, &id, e);
    if (src == 0)
        src = pg_stage_cli_start_file(&o->cli, &st, s, id, &cn, inputs, 2, e);
    if (src != 0) {
        pg_file_free(&fb);
        return src;
    }
    pg_tsv t = {0};
    pg_glove g = {0};
    pg_vocab v = {0};
    pg_phrase *ph = NULL;
    size_t nph = 0;
    int rc = -1;
    int prc = pg_tsv_parse(&t, fb.data, fb.size, path, e);
    pg_file_free(&fb);
    if (prc)
        goto fail;
    /* Tokens first, then only their vectors from the store. */
    char **toks0;
    if (pg_glove_align_tokens(&t, &toks0, e))
        goto fail;
    int vrc = pg_vocab_store_subset(s, ref, toks0, t.n, &v, e);
    pg_glove_align_tokens_free(toks0, t.n);
    if (vrc)
        goto fail;
    if (pg_glove_align(&t, &v, o->fps, path, &g, e) || pg_phrases(&t, o->pause, &ph, &nph, e))
        goto fail;
    pg_mat_labels labels;
    if (pg_mat_labels_init(&labels, v.dim, e))
        goto fail;
    for (size_t k = 0; k < v.dim; k++)
        if (pg_mat_labels_setf(&labels, k, e, "e%zu", k)) {
            pg_mat_labels_free(&labels);
            goto fail;
        }
    if (pg_stage_write_begin(&st, e)) {
        pg_mat_labels_free(&labels);
        goto fail;
    }
    id = st.clip; /* a new clip gets its row here */
    pg_feature_meta meta = pg_stage_meta(&st);
    if (pg_store_source_put(s, id, "tsv", path, hash, bytes, e) ||
        pg_text_store_put_words(s, id, &t, &g, e) ||
        pg_text_store_put_phrases(s, id, ph, nph, e) ||
        pg_store_put_matrix(s, id, "glove", &g.frames, &labels, &meta, e)) {
        pg_mat_labels_free(&labels);
        pg_store_rollback(s);
        goto fail;
    }
    pg_mat_labels_free(&labels);
    if (pg_stage_write_commit(&st, e))
        goto fail;
    fprintf(stderr, "%s: clip %s: %zu words (%zu known), %zu phrases, %zu frames\n", prog,
            cn.name, t.n, g.known, nph, g.frames.rows);
    rc = 0;
    goto done;
fail:
    if (strncmp(e->msg, path, strlen(path)) != 0)
        pg_err_prefix(e, "%s", path);
    pg_stage_abort(&st, o->cli.record_failure, e->msg);
done:
    free(ph);
    pg_glove_align_free(&g);
    pg_vocab_free(&v);
    pg_tsv_free(&t);
    pg_stage_free(&st);
    return rc;
}

int main(int argc, char **argv)
{
    enum { O_DIM = PG_STAGE_OPT_OWN, O_IMPORT, O_FPS, O_PAUSE };
    static const struct option lopts[] = {
        PG_STAGE_LONGOPT_STORE,
        {"vectors", required_argument, NULL, 'v'},
        {"dim", required_argument, NULL, O_DIM},
        {"import-only", no_argument, NULL, O_IMPORT},
        PG_STAGE_LONGOPT_CLIP,
        {"fps", required_argument, NULL, O_FPS},
        {"pause", required_argument, NULL, O_PAUSE},
        PG_STAGE_LONGOPTS_END};
    options o;
    memset(&o, 0, sizeof o);
    pg_stage_cli_init(&o.cli, prog, "text", TEXT_CODE_VERSION);
    o.fps = 30;
    o.pause = PG_PHRASE_PAUSE;
    int c;
    while ((c = getopt_long(argc, argv, "s:v:h", lopts, NULL)) != -1) {
        int taken = pg_stage_cli_option(&o.cli, c, optarg);
        if (taken < 0)
            return 2;
        if (taken)
            continue;
        switch (c) {
        case 'v': o.vectors = optarg; break;
        case O_DIM:
            if (pg_opt_whole(optarg, PG_VOCAB_MAX_DIM, &o.dim))
                return pg_opt_bad(prog, "dim", optarg, "a whole number 1..%d", PG_VOCAB_MAX_DIM);
            break;
        case O_IMPORT: o.import_only = 1; break;
        case O_FPS:
            if (pg_opt_pos(optarg, 1000, &o.fps))
                return pg_opt_bad(prog, "fps", optarg, "a frame rate in (0, 1000]");
            break;
        case O_PAUSE:
            if (pg_opt_pos(optarg, INFINITY, &o.pause))
                return pg_opt_bad(prog, "pause", optarg, "a positive number of seconds");
            break;
        case PG_VERSION_OPT: return pg_version_print(prog);
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (!o.cli.store || !o.vectors) {
        fprintf(stderr, "%s: expected --store STORE and --vectors FILE (see --help)\n", prog);
        return 2;
    }
    if (!o.import_only && optind >= argc) {
        fprintf(stderr, "%s: expected at least one TSV file or --import-only (see --help)\n", prog);
        return 2;
    }
    if (o.import_only && optind < argc) {
        fprintf(stderr, "%s: --import-only takes no TSV files\n", prog);
        return 2;
    }
    if (pg_stage_cli_check_clip(&o.cli, argc - optind))
        return 2;
    pg_err e = pg_cli_err();
    pg_store s;
    if (pg_store_open(&s, o.cli.store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    pg_vocab_ref ref;
    double t0 = pg_progress_now();
    if (pg_vocab_store_ensure(&s, o.vectors, o.dim, &ref, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pg_store_close(&s);
        return 1;
    }
    if (ref.imported)
        fprintf(stderr, "%s: imported %s: %zu words x %zu (%zu duplicates skipped) in %.2f s\n",
                prog, o.vectors, ref.words, ref.dim, ref.duplicates, pg_progress_now() - t0);
    if (o.import_only) {
        if (!ref.imported)
            fprintf(stderr, "%s: %s: already in the store (vocabulary %lld, %zu words x %zu)\n",
                    prog, o.vectors, (long long)ref.id, ref.words, ref.dim);
        pg_store_close(&s);
        return 0;
    }
    options dflt = {0};
    dflt.fps = 30;
    dflt.pause = PG_PHRASE_PAUSE;
    if (params_json(&o, &ref, &o.cli.params, &e) != 0 ||
        params_json(&dflt, &ref, &o.cli.defaults, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pg_stage_cli_free(&o.cli);
        pg_store_close(&s);
        return 1;
    }
    text_run run = {&o, &ref};
    size_t failed =
        pg_stage_loop_files(prog, &s, argv + optind, (size_t)(argc - optind), run_clip, &run);
    pg_store_close(&s);
    pg_stage_cli_free(&o.cli);
    return failed ? 1 : 0;
}
