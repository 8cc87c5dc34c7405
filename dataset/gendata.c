/* pg-gendata: writes the built-in synthetic dataset (two speakers taking
 * turns; speech-like audio, transcripts, word vectors and GENEA-skeleton
 * motion that follows the speech) in the GENEA 2023 layout. It is the
 * default input of the main pipeline and of the end-to-end tests; see
 * docs/pg-gendata.md and docs/builtin-dataset.md. */
#include "cli/pg_cli.h"
#include "cli/pg_opt.h"
#include "cli/pg_version.h"
#include "synth/pg_synth_dataset.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const char *prog = "pg-gendata";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: pg-gendata --out DIR [options]\n"
            "Write a deterministic synthetic dataset in the GENEA 2023 layout:\n"
            "  DIR/{trn,val,tst}/{main-agent,interloctr}/{bvh,wav,tsv}/<split>_2023_v0_<NNN>_<role>.<ext>\n"
            "  DIR/{trn,val,tst}/metadata.csv      (tst has no main-agent BVH)\n"
            "  DIR/glove.synth.50d.txt             (GloVe-format word vectors, 50 values)\n"
            "\n"
            "Options:\n"
            "  -o, --out DIR          output folder (created; must be empty unless --force)\n"
            "  -s, --seed N           seed (default 1); same seed and options give identical files\n"
            "      --trn N            training sessions (default 4)\n"
            "      --val N            validation sessions (default 1)\n"
            "      --tst N            test sessions (default 1)\n"
            "      --sessions T,V,S   the three counts at once, e.g. 4,1,1\n"
            "  -t, --seconds S        length of every session in seconds (default 30, 2..3600;\n"
            "                         rounded to whole 1/30 s frames)\n"
            "  -f, --force            write into a non-empty folder, replacing files and removing\n"
            "                         layout-named files of sessions beyond the new counts\n"
            "  -q, --quiet            print only the summary line\n"
            "  -h, --help             show this help\n"
            "      --version          show the version, compiler and BLAS\n"
            "Each file written is listed on stderr. Exit status: 0 on success, 1 when the\n"
            "dataset cannot be written, 2 on a usage error.\n");
}

static int usage_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int usage_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s: ", prog);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\nTry '%s --help'.\n", prog);
    return 2;
}

typedef struct report_ctx {
    int quiet;
    size_t root_len;
} report_ctx;

static void report(void *ctx, const char *path, size_t bytes)
{
    const report_ctx *r = ctx;
    if (!r->quiet)
        fprintf(stderr, "%s: wrote %s (%zu bytes)\n", prog, path, bytes);
}

int main(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"out", required_argument, NULL, 'o'},     {"seed", required_argument, NULL, 's'},
        {"trn", required_argument, NULL, 1},       {"val", required_argument, NULL, 2},
        {"tst", required_argument, NULL, 3},       {"sessions", required_argument, NULL, 4},
        {"seconds", required_argument, NULL, 't'}, {"force", no_argument, NULL, 'f'},
        {"quiet", no_argument, NULL, 'q'},         PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    pg_synth_dataset_opts o;
    memset(&o, 0, sizeof o);
    o.seed = 1;
    o.sessions[0] = 4;
    o.sessions[1] = 1;
    o.sessions[2] = 1;
    double seconds = 30;
    int quiet = 0, c;
    unsigned long long v;
    while ((c = getopt_long(argc, argv, "o:s:t:fqh", longopts, NULL)) != -1) {
        switch (c) {
        case 'o':
            o.out = optarg;
            break;
        case 's':
            if (pg_opt_count(optarg, UINT64_MAX, &v) != 0)
                return usage_error("--seed: expected a non-negative integer, got '%s'", optarg);
            o.seed = v;
            break;
        case 1:
        case 2:
        case 3:
            if (pg_opt_count(optarg, PG_SYNTH_MAX_SESSIONS - 1, &v) != 0)
                return usage_error("expected a session count 0..999, got '%s'", optarg);
            o.sessions[c - 1] = (size_t)v;
            break;
        case 4: {
            char buf[64];
            if (strlen(optarg) >= sizeof buf)
                return usage_error("--sessions: expected T,V,S (three counts), got '%s'", optarg);
            strcpy(buf, optarg);
            char *parts[3], *save = NULL, *p = buf;
            int np = 0;
            for (char *tok; np < 4 && (tok = strtok_r(p, ",", &save)) != NULL; p = NULL) {
                if (np < 3)
                    parts[np] = tok;
                np++;
            }
            size_t commas = 0;
            for (const char *q = optarg; *q; q++)
                commas += *q == ',';
            if (np != 3 || commas != 2)
                return usage_error("--sessions: expected T,V,S (three counts), got '%s'", optarg);
            for (int i = 0; i < 3; i++) {
                if (pg_opt_count(parts[i], PG_SYNTH_MAX_SESSIONS - 1, &v) != 0)
                    return usage_error("--sessions: expected counts 0..999, got '%s'", optarg);
                o.sessions[i] = (size_t)v;
            }
            break;
        }
        case 't':
            if (pg_opt_num(optarg, 2, 3600, &seconds) != 0)
                return usage_error("--seconds: expected a number of seconds from 2 to 3600, "
                                   "got '%s'", optarg);
            break;
        case 'f':
            o.force = 1;
            break;
        case 'q':
            quiet = 1;
            break;
        case PG_VERSION_OPT:
            return pg_version_print(prog);
        case 'h':
            usage(stdout);
            return 0;
        default:
            fprintf(stderr, "Try '%s --help'.\n", prog);
            return 2;
        }
    }
    if (optind < argc)
        return usage_error("unexpected argument '%s'", argv[optind]);
    if (!o.out || !*o.out)
        return usage_error("%s", "--out DIR is required");
    o.frames = (size_t)lround(seconds * 30.0);

    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    report_ctx rc = {quiet, strlen(o.out)};
    pg_synth_dataset_stats st;
    pg_err err = pg_cli_err();
    if (pg_synth_dataset_write(&o, report, &rc, &st, &err) != 0) {
        fprintf(stderr, "%s: %s\n", prog, err.msg);
        return 1;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double el = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    fprintf(stderr,
            "%s: %s: %zu sessions (trn %zu, val %zu, tst %zu) of %zu frames (%.2f s), seed %llu: "
            "%zu files, %.1f MB in %.2f s",
            prog, o.out, st.sessions, o.sessions[0], o.sessions[1], o.sessions[2], o.frames,
            (double)o.frames / 30.0, (unsigned long long)o.seed, st.files,
            (double)st.bytes / 1e6, el);
    if (st.removed)
        fprintf(stderr, "; removed %zu stale files", st.removed);
    fprintf(stderr, "\n");
    return 0;
}
