/* pg-bvh: inspect or validate BVH files: the joint tree with channel
 * layouts and rotation orders, the channel columns, or a JSON summary. */
#include "cli/pg_cli.h"
#include "cli/pg_version.h"
#include "motion/pg_bvh.h"
#include "util/pg_json.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *prog = "pg-bvh";

enum mode { MODE_TREE, MODE_CHANNELS, MODE_JSON, MODE_CHECK };

static const char *const chan_name[6] = {"Xposition", "Yposition", "Zposition",
                                         "Xrotation", "Yrotation", "Zrotation"};
static const char *const chan_short[6] = {"Xp", "Yp", "Zp", "Xr", "Yr", "Zr"};

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: pg-bvh [--tree|--channels|--json|--check] [--accept-frame-mismatch] FILE.bvh...\n"
            "Show the skeleton and motion layout of BVH files, or only check that they parse.\n"
            "\n"
            "Output (to standard output):\n"
            "  -t, --tree       summary line, then the joint tree, one joint a line, indented\n"
            "                   by depth: name, channels in file order (Xp = Xposition, Zr =\n"
            "                   Zrotation, ...), rotation order, first column (the default)\n"
            "  -c, --channels   one line per motion column: column TAB joint TAB channel\n"
            "  -j, --json       one JSON object per file: counts, frame time, fps and the\n"
            "                   joints with parents, offsets, channels and rotation orders\n"
            "  -k, --check      only validate: prints 'FILE: ok' or the error\n"
            "\n"
            "Options:\n"
            "  -a, --accept-frame-mismatch\n"
            "                   a 'Frames:' count that disagrees with the data is a warning:\n"
            "                   fewer lines than declared are used as they are, extra lines\n"
            "                   past the declared count are ignored (as the reference does)\n"
            "  -h, --help       show this help\n"
            "      --version    show the version, compiler and BLAS\n"
            "\n"
            "Exit status: 0 when every file parsed, 1 when one did not (the message names\n"
            "file:line and what was expected), 2 on a usage error.\n");
}

static void summary_counts(const pg_bvh *b, size_t *joints, size_t *ends)
{
    *joints = *ends = 0;
    for (size_t i = 0; i < b->njoints; i++) {
        if (b->joints[i].is_end_site)
            (*ends)++;
        else
            (*joints)++;
    }
}

static void print_summary(const char *path, const pg_bvh *b)
{
    size_t joints, ends;
    summary_counts(b, &joints, &ends);
    printf("%s: %zu joints, %zu End Sites, %zu channels, %zu frames, frame time %g s "
           "(%.4f fps), %.3f s\n",
           path, joints, ends, b->nchannels, b->nframes, b->frame_time, 1.0 / b->frame_time,
           (double)b->nframes * b->frame_time);
}

static void print_tree(const pg_bvh *b)
{
    /* Depth from the parent links (pre-order: a parent comes first). */
    size_t *depth = calloc(b->njoints ? b->njoints : 1, sizeof *depth);
    if (!depth) {
        fprintf(stderr, "%s: out of memory\n", prog);
        return;
    }
    for (size_t i = 0; i < b->njoints; i++) {
        const pg_joint *j = &b->joints[i];
        depth[i] = j->parent >= 0 ? depth[j->parent] + 1 : 0;
        for (size_t d = 0; d < depth[i]; d++)
            fputs("  ", stdout);
        if (j->is_end_site) {
            printf("%s (End Site)\n", j->name);
            continue;
        }
        printf("%s [%d", j->name, j->nchannels);
        if (j->nchannels) {
            fputc(' ', stdout);
            for (int c = 0; c < j->nchannels; c++)
                fputs(chan_short[j->channels[c]], stdout);
        }
        if (j->rot_order[0])
            printf(", rotation %s", j->rot_order);
        if (j->nchannels)
            printf(", column %zu", j->chan_offset);
        fputs("]\n", stdout);
    }
    free(depth);
}

static void print_channels(const pg_bvh *b)
{
    for (size_t i = 0; i < b->njoints; i++) {
        const pg_joint *j = &b->joints[i];
        for (int c = 0; c < j->nchannels; c++)
            printf("%zu\t%s\t%s\n", j->chan_offset + (size_t)c, j->name,
                   chan_name[j->channels[c]]);
    }
}

static int print_json(const char *path, const pg_bvh *b)
{
    size_t joints, ends;
    summary_counts(b, &joints, &ends);
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_json_kv_str(&j, "file", path);
    pg_json_kv_int(&j, "joints", (long long)joints);
    pg_json_kv_int(&j, "end_sites", (long long)ends);
    pg_json_kv_int(&j, "channels", (long long)b->nchannels);
    pg_json_kv_int(&j, "frames", (long long)b->nframes);
    pg_json_kv_num(&j, "frame_time", b->frame_time);
    pg_json_kv_num(&j, "fps", 1.0 / b->frame_time);
    pg_json_kv_num(&j, "duration", (double)b->nframes * b->frame_time);
    pg_json_key(&j, "skeleton");
    pg_json_begin_array(&j);
    for (size_t i = 0; i < b->njoints; i++) {
        const pg_joint *jt = &b->joints[i];
        pg_json_begin_object(&j);
        pg_json_kv_str(&j, "name", jt->name);
        pg_json_kv_int(&j, "parent", jt->parent); /* index in this array, -1 for a root */
        pg_json_key(&j, "end_site");
        pg_json_bool(&j, jt->is_end_site);
        pg_json_key(&j, "offset");
        pg_json_begin_array(&j);
        for (int k = 0; k < 3; k++)
            pg_json_num(&j, jt->offset[k]);
        pg_json_end_array(&j);
        if (!jt->is_end_site) {
            pg_json_key(&j, "channels");
            pg_json_begin_array(&j);
            for (int c = 0; c < jt->nchannels; c++)
                pg_json_str(&j, chan_name[jt->channels[c]]);
            pg_json_end_array(&j);
            pg_json_kv_str(&j, "rotation_order", jt->rot_order);
            pg_json_kv_int(&j, "column", (long long)jt->chan_offset);
        }
        pg_json_end_object(&j);
    }
    pg_json_end_array(&j);
    pg_json_end_object(&j);
    pg_err err = pg_cli_err();
    if (pg_json_finish(&j, &err) != 0) {
        fprintf(stderr, "%s: %s\n", prog, err.msg);
        pg_json_free(&j);
        return -1;
    }
    printf("%s\n", j.buf);
    pg_json_free(&j);
    return 0;
}

int main(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"tree", no_argument, NULL, 't'},
        {"channels", no_argument, NULL, 'c'},
        {"json", no_argument, NULL, 'j'},
        {"check", no_argument, NULL, 'k'},
        {"accept-frame-mismatch", no_argument, NULL, 'a'},
        PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    enum mode mode = MODE_TREE;
    int modes = 0;
    pg_bvh_opts opts = {0, 0, 0};
    int c;
    while ((c = getopt_long(argc, argv, "tcjkah", longopts, NULL)) != -1) {
        switch (c) {
        case 't': mode = MODE_TREE; modes++; break;
        case 'c': mode = MODE_CHANNELS; modes++; break;
        case 'j': mode = MODE_JSON; modes++; break;
        case 'k': mode = MODE_CHECK; modes++; break;
        case 'a': opts.accept_frame_mismatch = 1; break;
        case PG_VERSION_OPT: return pg_version_print(prog);
        case 'h': usage(stdout); return 0;
        default:
            fprintf(stderr, "%s: try '%s --help'\n", prog, prog);
            return 2;
        }
    }
    if (modes > 1) {
        fprintf(stderr, "%s: choose one of --tree, --channels, --json, --check\n", prog);
        return 2;
    }
    if (optind >= argc) {
        fprintf(stderr, "%s: expected a BVH file (try '%s --help')\n", prog, prog);
        return 2;
    }
    int status = 0;
    for (int i = optind; i < argc; i++) {
        const char *path = argv[i];
        pg_bvh b;
        pg_err err = pg_cli_err();
        if (pg_bvh_read(&b, path, &opts, &err) != 0) {
            fprintf(stderr, "%s: %s\n", prog, err.msg);
            status = 1;
            continue;
        }
        switch (mode) {
        case MODE_TREE:
            print_summary(path, &b);
            print_tree(&b);
            break;
        case MODE_CHANNELS:
            print_channels(&b);
            break;
        case MODE_JSON:
            if (print_json(path, &b) != 0)
                status = 1;
            break;
        case MODE_CHECK:
            printf("%s: ok\n", path);
            break;
        }
        pg_bvh_free(&b);
    }
    if (fflush(stdout) != 0) {
        fprintf(stderr, "%s: error writing standard output\n", prog);
        return 1;
    }
    return status;
}
