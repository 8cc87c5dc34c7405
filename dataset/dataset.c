/* pg-dataset: the dataset stage. Normalisation statistics of a feature over
 * a split (stored, for training), and export of a split to the reference's
 * interchange layout: one .npz per clip holding Audio, Motion and Phase, the
 * features of each group concatenated column-wise after zero-padding the
 * shorter ones to the longest (as the reference's make_dataset does), plus
 * optionally one .npy per feature. */
#include "cli/pg_cli.h"
#include "cli/pg_opt.h"
#include "cli/pg_version.h"
#include "util/pg_json.h"
#include "util/pg_npy.h"
#include "store/pg_catalog_store.h"
#include "store/pg_norm_store.h"
#include "store/pg_store.h"
#include "util/pg_zip.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *prog = "pg-dataset";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: pg-dataset stats  --store STORE --feature NAME --split SPLIT [--role ROLE] [--force]\n"
            "       pg-dataset export --store STORE --split SPLIT --out DIR [--role ROLE]\n"
            "                         [--audio LIST] [--motion LIST] [--phase LIST] [--npy]\n"
            "\n"
            "stats   mean and standard deviation (ddof 0) per column of a feature over every\n"
            "        frame of the split's clips (of one role, or both), stored in norm_stats.\n"
            "        Skipped when the clips' data is unchanged since the last run.\n"
            "export  one DIR/<clip>.npz per clip with arrays Audio, Motion, Phase. LIST is a\n"
            "        comma-separated list of features; a trailing '?' marks one as optional\n"
            "        (left out when a clip lacks it). Defaults: --audio mfcc,glove,codes?\n"
            "        --motion rot6d,velocities  --phase phase?  A group none of whose\n"
            "        features a clip has is left out of its .npz.\n"
            "\n"
            "Options:\n"
            "  -s, --store STORE   the feature store\n"
            "  -f, --feature NAME  feature for stats\n"
            "  -p, --split SPLIT   trn, val or tst\n"
            "  -r, --role ROLE     main-agent or interloctr (default: both)\n"
            "  -o, --out DIR       export folder (created)\n"
            "      --npy           also write DIR/<clip>/<feature>.npy for every feature\n"
            "      --force         recompute statistics even when unchanged\n"
            "  -h, --help          show this help\n"
            "      --version       show the version, compiler and BLAS\n");
}

static int cmd_stats(pg_store *s, const char *feature, const char *split, const char *role,
                     int force)
{
    pg_err e = pg_cli_err();
    pg_catalog_store_split cl;
    if (pg_catalog_store_split_clips(s, split, role, feature, &cl, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    if (cl.n == 0) {
        fprintf(stderr, "%s: %s: no clip of split %s%s%s has feature '%s'\n", prog, s->path, split,
                role ? " and role " : "", role ? role : "", feature);
        pg_catalog_store_split_free(&cl);
        return 1;
    }
    /* The key: the data hashes of every included matrix, in clip order. */
    char keyhex[17];
    if (pg_norm_store_key(s, feature, cl.ids, cl.n, keyhex, &e) != 0)
        goto fail;
    if (!force) {
        int cur;
        if (pg_norm_store_current(s, feature, split, role, keyhex, &cur, &e) != 0)
            goto fail;
        if (cur) {
            fprintf(stderr, "%s: stats of %s over %s: up to date, skipped\n", prog, feature, split);
            pg_catalog_store_split_free(&cl);
            return 0;
        }
    }
    /* Two passes in double: the mean, then the centred squares (stable). */
    double *sum = NULL, *sq = NULL;
    pg_mat_labels labels = {0, NULL};
    size_t cols = 0, frames = 0;
    for (int pass = 0; pass < 2; pass++) {
        for (size_t i = 0; i < cl.n; i++) {
            pg_mat m;
            if (pg_store_get_matrix(s, cl.ids[i], feature, &m, pass == 0 && i == 0 ? &labels : NULL,
                                    &e) != 0)
                goto fail_free;
            if (i == 0 && pass == 0) {
                cols = m.cols;
                sum = calloc(cols ? cols : 1, sizeof *sum);
                sq = calloc(cols ? cols : 1, sizeof *sq);
                if (!sum || !sq) {
                    pg_mat_free(&m);
                    pg_err_fail(&e, "out of memory");
                    goto fail_free;
                }
            } else if (m.cols != cols) {
                pg_err_fail(&e, "feature '%s' has %zu columns in clip %s but %zu in %s", feature, m.cols,
                        cl.names[i], cols, cl.names[0]);
                pg_mat_free(&m);
                goto fail_free;
            }
            for (size_t r = 0; r < m.rows; r++) {
                const float *row = m.data + r * cols;
                if (pass == 0)
                    for (size_t c = 0; c < cols; c++)
                        sum[c] += row[c];
                else
                    for (size_t c = 0; c < cols; c++) {
                        double d = row[c] - sum[c];
                        sq[c] += d * d;
                    }
            }
            if (pass == 0)
                frames += m.rows;
            pg_mat_free(&m);
        }
        if (pass == 0) {
            if (frames == 0) {
                pg_err_fail(&e, "feature '%s' has no rows over split %s", feature, split);
                goto fail_free;
            }
            for (size_t c = 0; c < cols; c++)
                sum[c] /= (double)frames;
        }
    }
    float *mean = malloc((cols ? cols : 1) * sizeof *mean), *sd = malloc((cols ? cols : 1) * sizeof *sd);
    if (!mean || !sd) {
        free(mean);
        free(sd);
        pg_err_fail(&e, "out of memory");
        goto fail_free;
    }
    for (size_t c = 0; c < cols; c++) {
        mean[c] = (float)sum[c];
        sd[c] = (float)sqrt(sq[c] / (double)frames);
    }
    char *lj = NULL;
    int rc = pg_json_from_labels(&labels, &lj, &e);
    if (rc == 0)
        rc = pg_store_begin(s, &e);
    if (rc == 0) {
        pg_norm_stats ns = {feature, split, role, cols, mean, sd, frames, cl.n, keyhex, lj};
        rc = pg_norm_store_put(s, &ns, &e);
        if (rc == 0)
            rc = pg_store_commit(s, &e);
    }
    if (rc != 0)
        pg_store_rollback(s);
    free(lj);
    free(mean);
    free(sd);
    if (rc != 0)
        goto fail_free;
    fprintf(stderr, "%s: stats of %s over %s%s%s: %zu clips, %zu frames, %zu columns\n", prog,
            feature, split, role ? "/" : "", role ? role : "", cl.n, frames, cols);
    free(sum);
    free(sq);
    pg_mat_labels_free(&labels);
    pg_catalog_store_split_free(&cl);
    return 0;
fail_free:
    free(sum);
    free(sq);
    pg_mat_labels_free(&labels);
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
    pg_catalog_store_split_free(&cl);
    return 1;
}

/* ---- export ---- */

typedef struct group {
    const char *array;   /* Audio, Motion, Phase */
    char *names[32];
    int optional[32];
    size_t n;
} group;

static int parse_list(group *g, const char *array, const char *list)
{
    g->array = array;
    g->n = 0;
    char *copy = strdup(list), *save = NULL;
    if (!copy)
        return -1;
    for (char *t = strtok_r(copy, ",", &save); t && g->n < 32; t = strtok_r(NULL, ",", &save)) {
        size_t l = strlen(t);
        g->optional[g->n] = l > 0 && t[l - 1] == '?';
        if (g->optional[g->n])
            t[l - 1] = '\0';
        g->names[g->n++] = strdup(t);
    }
    free(copy);
    return 0;
}

static void group_free(group *g)
{
    for (size_t i = 0; i < g->n; i++)
        free(g->names[i]);
    g->n = 0;
}

static int mkdir_p(const char *path)
{
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", path);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = '\0';
            if (mkdir(buf, 0755) != 0 && errno != EEXIST)
                return -1;
            *p = '/';
        }
    return mkdir(buf, 0755) != 0 && errno != EEXIST ? -1 : 0;
}

/* Builds one group's array for a clip; *rows == 0 && *cols == 0 when the
 * clip has none of its features. */
static int build_group(pg_store *s, int64_t clip, const char *clipname, const group *g,
                       const char *npy_dir, float **out, size_t *rows, size_t *cols, pg_err *e)
{
    pg_mat mats[32];
    size_t nm = 0, maxr = 0, tc = 0;
    int rc = 0;
    for (size_t i = 0; i < g->n; i++) {
        pg_mat m;
        int r = pg_store_get_matrix(s, clip, g->names[i], &m, NULL, e);
        if (r == 1 && g->optional[i])
            continue;
        if (r != 0) {
            pg_err_prefix(e, "clip %s, %s", clipname, g->array);
            rc = -1;
            break;
        }
        if (npy_dir) {
            char path[4200];
            snprintf(path, sizeof path, "%s/%s.npy", npy_dir, g->names[i]);
            if (pg_npy_write_f32(path, 2, m.rows, m.cols, m.data, e) != 0) {
                pg_mat_free(&m);
                rc = -1;
                break;
            }
        }
        mats[nm++] = m;
        if (m.rows > maxr)
            maxr = m.rows;
        tc += m.cols;
    }
    *out = NULL;
    *rows = *cols = 0;
    if (rc == 0 && nm > 0) {
        size_t cells = maxr * tc;
        float *a = calloc(cells ? cells : 1, sizeof *a);
        if (!a) {
            rc = pg_err_fail(e, "out of memory");
        } else {
            size_t c0 = 0;
            for (size_t k = 0; k < nm; k++) {
                for (size_t r = 0; r < mats[k].rows; r++)
                    memcpy(a + r * tc + c0, mats[k].data + r * mats[k].cols,
                           mats[k].cols * sizeof(float));
                c0 += mats[k].cols;
            }
            *out = a;
            *rows = maxr;
            *cols = tc;
        }
    }
    for (size_t k = 0; k < nm; k++)
        pg_mat_free(&mats[k]);
    return rc;
}

static int cmd_export(pg_store *s, const char *split, const char *role, const char *dir,
                      group *groups, int npy)
{
    pg_err e = pg_cli_err();
    pg_catalog_store_split cl;
    if (mkdir_p(dir) != 0) {
        fprintf(stderr, "%s: %s: cannot create folder: %s\n", prog, dir, strerror(errno));
        return 1;
    }
    if (pg_catalog_store_split_clips(s, split, role, NULL, &cl, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    int rc = 0;
    size_t written = 0;
    for (size_t i = 0; i < cl.n && rc == 0; i++) {
        char npy_dir[4096], path[4200];
        if (npy) {
            snprintf(npy_dir, sizeof npy_dir, "%s/%s", dir, cl.names[i]);
            if (mkdir_p(npy_dir) != 0) {
                fprintf(stderr, "%s: %s: cannot create folder\n", prog, npy_dir);
                rc = 1;
                break;
            }
        }
        pg_zip z;
        pg_zip_init(&z);
        size_t members = 0;
        for (int g = 0; g < 3 && rc == 0; g++) {
            float *a;
            size_t r, c;
            if (build_group(s, cl.ids[i], cl.names[i], &groups[g], npy ? npy_dir : NULL, &a, &r, &c,
                            &e) != 0) {
                rc = 1;
                break;
            }
            if (!a)
                continue;
            void *buf;
            size_t len;
            char member[64];
            snprintf(member, sizeof member, "%s.npy", groups[g].array);
            if (pg_npy_encode_f32(&buf, &len, 2, r, c, a, &e) != 0 ||
                pg_zip_add(&z, member, buf, len, &e) != 0)
                rc = 1;
            else
                members++;
            free(buf);
            free(a);
        }
        if (rc == 0 && members > 0) {
            snprintf(path, sizeof path, "%s/%s.npz", dir, cl.names[i]);
            if (pg_zip_finish(&z, path, &e) != 0)
                rc = 1;
            else
                written++;
        }
        pg_zip_free(&z);
    }
    if (rc != 0)
        fprintf(stderr, "%s: %s\n", prog, e.msg);
    else
        fprintf(stderr, "%s: wrote %zu archives of split %s to %s\n", prog, written, split, dir);
    pg_catalog_store_split_free(&cl);
    return rc;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        {"store", required_argument, NULL, 's'}, {"feature", required_argument, NULL, 'f'},
        {"split", required_argument, NULL, 'p'}, {"role", required_argument, NULL, 'r'},
        {"out", required_argument, NULL, 'o'},   {"audio", required_argument, NULL, 'A'},
        {"motion", required_argument, NULL, 'M'}, {"phase", required_argument, NULL, 'P'},
        {"npy", no_argument, NULL, 'N'},         {"force", no_argument, NULL, 'F'},
        PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'},        {NULL, 0, NULL, 0}};
    const char *store = NULL, *feature = NULL, *split = NULL, *role = NULL, *out = NULL;
    const char *audio = "mfcc,glove,codes?", *motion = "rot6d,velocities", *phase = "phase?";
    int npy = 0, force = 0, c;
    while ((c = getopt_long(argc, argv, "s:f:p:r:o:h", opts, NULL)) != -1) {
        switch (c) {
        case 's': store = optarg; break;
        case 'f': feature = optarg; break;
        case 'p': split = optarg; break;
        case 'r': role = optarg; break;
        case 'o': out = optarg; break;
        case 'A': audio = optarg; break;
        case 'M': motion = optarg; break;
        case 'P': phase = optarg; break;
        case 'N': npy = 1; break;
        case 'F': force = 1; break;
        case PG_VERSION_OPT: return pg_version_print(prog);
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc - 1) {
        fprintf(stderr, "%s: expected a command, stats or export (see --help)\n", prog);
        return 2;
    }
    const char *cmd = argv[optind];
    if (!store) {
        fprintf(stderr, "%s: --store is required\n", prog);
        return 2;
    }
    if (!split || !pg_opt_is_split(split)) {
        fprintf(stderr, "%s: --split: expected trn, val or tst\n", prog);
        return 2;
    }
    if (role && !pg_opt_is_role(role)) {
        fprintf(stderr, "%s: --role: expected main-agent or interloctr, got '%s'\n", prog, role);
        return 2;
    }
    int is_stats = !strcmp(cmd, "stats"), is_export = !strcmp(cmd, "export");
    if (!is_stats && !is_export) {
        fprintf(stderr, "%s: unknown command '%s' (see --help)\n", prog, cmd);
        return 2;
    }
    if (is_stats && !feature) {
        fprintf(stderr, "%s: stats needs --feature\n", prog);
        return 2;
    }
    if (is_export && !out) {
        fprintf(stderr, "%s: export needs --out DIR\n", prog);
        return 2;
    }
    pg_store s;
    pg_err e = pg_cli_err();
    if (pg_store_open(&s, store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    int rc;
    if (is_stats) {
        rc = cmd_stats(&s, feature, split, role, force);
    } else {
        group g[3];
        parse_list(&g[0], "Audio", audio);
        parse_list(&g[1], "Motion", motion);
        parse_list(&g[2], "Phase", phase);
        rc = cmd_export(&s, split, role, out, g, npy);
        for (int i = 0; i < 3; i++)
            group_free(&g[i]);
    }
    pg_store_close(&s);
    return rc;
}
