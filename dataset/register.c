/* pg-register: registers a GENEA-layout dataset in a store: the sessions of
 * each split's metadata.csv and one clip per (session, role) found in the
 * layout, with the paths of its bvh/wav/tsv files. Stages hash and read the
 * files themselves; registration only says what exists. */
#include "cli/pg_cli.h"
#include "cli/pg_opt.h"
#include "cli/pg_version.h"
#include "dataset/pg_clipname.h"
#include "dataset/pg_metadata.h"
#include "store/pg_session_store.h"
#include "store/pg_store.h"

#include <dirent.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *prog = "pg-register";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: pg-register --store STORE [--split SPLIT]... DATA_ROOT\n"
            "Register the sessions and clips of a GENEA 2023 layout dataset:\n"
            "  DATA_ROOT/{trn,val,tst}/metadata.csv\n"
            "  DATA_ROOT/{trn,val,tst}/{main-agent,interloctr}/{bvh,wav,tsv}/<split>_2023_v0_<NNN>_<role>.<ext>\n"
            "\n"
            "Options:\n"
            "  -s, --store STORE   the feature store (created if missing)\n"
            "      --split SPLIT   only this split (repeatable; default trn, val, tst)\n"
            "  -h, --help          show this help\n"
            "      --version       show the version, compiler and BLAS\n"
            "A split folder that is missing is skipped with a note; one without metadata.csv\n"
            "registers its clips without session metadata.\n");
}

static int register_sessions(pg_store *s, const char *split, const char *csv_path, pg_err *e)
{
    pg_metadata m;
    if (pg_metadata_read(&m, csv_path, e) != 0)
        return -1;
    int rc = pg_session_store_put(s, split, &m, e);
    if (rc == -1) { /* nothing tried */
        pg_metadata_free(&m);
        return -1;
    }
    fprintf(stderr, "%s: %s: %zu sessions\n", prog, csv_path, m.nrows);
    pg_metadata_free(&m);
    return rc ? -1 : 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* Registers every <split>_*_<role>.<ext> file of one folder. */
static int register_folder(pg_store *s, const char *dir, const char *split, const char *role,
                           const char *kind, size_t *nclips, pg_err *e)
{
    DIR *d = opendir(dir);
    if (!d)
        return 0; /* e.g. tst/main-agent/bvh does not exist */
    char **names = NULL;
    size_t n = 0, cap = 0;
    struct dirent *de;
    size_t kl = strlen(kind);
    while ((de = readdir(d))) {
        size_t l = strlen(de->d_name);
        if (l <= kl + 1 || de->d_name[l - kl - 1] != '.' || strcmp(de->d_name + l - kl, kind) != 0)
            continue;
        if (n == cap) {
            cap = cap ? cap * 2 : 64;
            char **nn = realloc(names, cap * sizeof *nn);
            if (!nn) {
                closedir(d);
                free(names);
                return pg_err_fail(e, "out of memory");
            }
            names = nn;
        }
        names[n++] = strdup(de->d_name);
    }
    closedir(d);
    if (n) /* qsort(NULL, 0) is undefined behaviour (UBSan) */
        qsort(names, n, sizeof *names, cmp_str);
    int rc = 0;
    for (size_t i = 0; i < n && rc == 0; i++) {
        char path[4096];
        if ((size_t)snprintf(path, sizeof path, "%s/%s", dir, names[i]) >= sizeof path) {
            fprintf(stderr, "%s: %s/%s: path too long, skipped\n", prog, dir, names[i]);
            continue;
        }
        pg_clipname cn;
        if (!pg_clipname_from_path(&cn, path) || strcmp(cn.split, split) || strcmp(cn.role, role)) {
            fprintf(stderr, "%s: %s: name does not follow <%s>_2023_v0_<NNN>_%s.%s, skipped\n", prog,
                    path, split, role, kind);
            continue;
        }
        int64_t id;
        if (pg_store_clip_ensure(s, cn.name, cn.session, cn.split, cn.role, &id, e) != 0) {
            rc = -1;
            break;
        }
        /* Hash "" until a stage hashes the bytes; the path is what matters here. */
        rc = pg_session_store_put_source(s, id, kind, path, e);
        (*nclips)++;
    }
    for (size_t i = 0; i < n; i++)
        free(names[i]);
    free(names);
    return rc;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {{"store", required_argument, NULL, 's'},
                                         {"split", required_argument, NULL, 'p'},
                                         PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    const char *store = NULL;
    const char *splits[8];
    int nsplits = 0, c;
    while ((c = getopt_long(argc, argv, "s:h", opts, NULL)) != -1) {
        switch (c) {
        case 's': store = optarg; break;
        case 'p':
            if (!pg_opt_is_split(optarg)) {
                fprintf(stderr, "%s: --split: expected trn, val or tst, got '%s'\n", prog, optarg);
                return 2;
            }
            if (nsplits < 8)
                splits[nsplits++] = optarg;
            break;
        case PG_VERSION_OPT: return pg_version_print(prog);
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (!store || optind != argc - 1) {
        fprintf(stderr, "%s: expected --store STORE and one DATA_ROOT (see --help)\n", prog);
        return 2;
    }
    const char *root = argv[optind];
    struct stat sb;
    if (stat(root, &sb) != 0 || !S_ISDIR(sb.st_mode)) {
        fprintf(stderr, "%s: %s: expected a dataset folder\n", prog, root);
        return 1;
    }
    if (nsplits == 0) {
        splits[0] = "trn";
        splits[1] = "val";
        splits[2] = "tst";
        nsplits = 3;
    }
    pg_store s;
    pg_err e = pg_cli_err();
    if (pg_store_open(&s, store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    if (pg_store_begin(&s, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pg_store_close(&s);
        return 1;
    }
    static const char *const roles[] = {"main-agent", "interloctr"};
    static const char *const kinds[] = {"bvh", "wav", "tsv"};
    size_t total = 0, present = 0;
    int rc = 0;
    for (int i = 0; i < nsplits && rc == 0; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", root, splits[i]);
        if (stat(path, &sb) != 0) {
            fprintf(stderr, "%s: %s: no such split folder, skipped\n", prog, path);
            continue;
        }
        present++;
        snprintf(path, sizeof path, "%s/%s/metadata.csv", root, splits[i]);
        if (stat(path, &sb) == 0) {
            if (register_sessions(&s, splits[i], path, &e) != 0)
                rc = -1;
        } else {
            fprintf(stderr, "%s: %s: missing; clips registered without session metadata\n", prog,
                    path);
        }
        for (int r = 0; r < 2 && rc == 0; r++)
            for (int k = 0; k < 3 && rc == 0; k++) {
                snprintf(path, sizeof path, "%s/%s/%s/%s", root, splits[i], roles[r], kinds[k]);
                if (register_folder(&s, path, splits[i], roles[r], kinds[k], &total, &e) != 0)
                    rc = -1;
            }
    }
    if (rc == 0 && present == 0) {
        pg_err_fail(&e, "%s: expected a GENEA layout: none of the split folders (trn, val, tst) exists",
                root);
        rc = -1;
    }
    if (rc == 0 && pg_store_commit(&s, &e) == 0) {
        fprintf(stderr, "%s: %zu files registered\n", prog, total);
    } else {
        pg_store_rollback(&s);
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        rc = 1;
    }
    pg_store_close(&s);
    return rc ? 1 : 0;
}
