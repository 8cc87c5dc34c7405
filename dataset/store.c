/* pg-store: create and inspect a phasegest store; move features in and out
 * as .npy or CSV for Python users and spreadsheets. */
#include "cli/pg_cli.h"
#include "cli/pg_version.h"
#include "dataset/pg_clipname.h"
#include "util/pg_file.h"
#include "util/pg_hash.h"
#include "util/pg_json.h"
#include "util/pg_npy.h"
#include "store/pg_catalog_store.h"
#include "store/pg_provenance_store.h"
#include "store/pg_store.h"
#include "util/pg_zip.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *prog = "pg-store";

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: pg-store COMMAND STORE [ARGS]\n"
            "Create and inspect a phasegest feature store.\n"
            "\n"
            "Commands:\n"
            "  init STORE                       create (or migrate) the store\n"
            "  info STORE                       schema version, row counts and the provenance\n"
            "                                   of the models and stage runs\n"
            "  clips STORE                      one line per clip: name split role frames fps\n"
            "  features STORE [CLIP]            features: clip name rows cols stage code_version\n"
            "  export STORE CLIP FEATURE [-o FILE] [--csv]\n"
            "                                   write a feature as .npy (float32) or CSV with a\n"
            "                                   header of column labels (default: stdout)\n"
            "  import STORE CLIP FEATURE FILE.npy|FILE.npz:ARRAY [--labels a,b,...]\n"
            "                                   store a 1-D or 2-D array as a feature (stage\n"
            "                                   'import'); labels default to c0, c1, ...\n"
            "\n"
            "Options:\n"
            "  -o, --output FILE   where export writes (default: standard output)\n"
            "      --csv           export as CSV instead of .npy\n"
            "      --labels LIST   comma-separated column labels for import\n"
            "  -h, --help          show this help\n"
            "      --version       show the version, compiler and BLAS\n");
}

static int open_store(pg_store *s, const char *path, int flags)
{
    pg_err e = pg_cli_err();
    if (pg_store_open(s, path, flags, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return -1;
    }
    return 0;
}

static int find_clip(pg_store *s, const char *name, int64_t *id)
{
    pg_err e = pg_cli_err();
    int rc = pg_store_clip_find(s, name, id, &e);
    if (rc == 1)
        fprintf(stderr, "%s: %s: no clip named '%s'\n", prog, s->path, name);
    else if (rc < 0)
        fprintf(stderr, "%s: %s\n", prog, e.msg);
    return rc == 0 ? 0 : -1;
}

/* A listing's value: NULL prints as "-". */
static const char *cell(const char *t) { return t ? t : "-"; }

static int cmd_info(pg_store *s)
{
    static const char *const tables[] = {"clip", "feature", "stage_run", "skeleton", "joint",
                                          "word", "phrase", "silence", "beat", "piece", "block",
                                          "vocabulary", "vocab_word", "norm_stats", "model"};
    pg_err e = pg_cli_err();
    printf("store\t%s\n", s->path);
    int v;
    if (pg_catalog_store_schema_version(s, &v, &e) == 0)
        printf("schema_version\t%d\n", v);
    for (size_t i = 0; i < sizeof tables / sizeof tables[0]; i++) {
        int64_t n;
        /* A damaged table must not look like a healthy, empty one. */
        if (pg_catalog_store_count(s, tables[i], &n, &e) != 0) {
            fprintf(stderr, "%s: %s\n", prog, e.msg);
            return 1;
        }
        printf("%s\t%lld\n", tables[i], (long long)n);
    }
    /* What the stage runs and models ran on: each distinct provenance with
     * its row count ("-": rows from before schema 4). */
    static const char *const prov_tables[] = {"model", "stage_run"};
    for (size_t i = 0; i < 2; i++) {
        pg_provenance_store_values l;
        if (pg_provenance_store_list(s, prov_tables[i], &l, &e) != 0) {
            fprintf(stderr, "%s: %s\n", prog, e.msg);
            return 1;
        }
        for (size_t k = 0; k < l.n; k++)
            printf("provenance\t%s\t%lld\t%s\n", prov_tables[i], (long long)l.v[k].count,
                   cell(l.v[k].json));
        pg_provenance_store_free(&l);
    }
    return 0;
}

/* The rows read are printed even when the listing failed partway. */
static int cmd_clips(pg_store *s)
{
    pg_err e = pg_cli_err();
    pg_catalog_store_clips l;
    int rc = pg_catalog_store_clips_list(s, &l, &e);
    for (size_t i = 0; i < l.n; i++) {
        const pg_catalog_store_clip *c = &l.v[i];
        printf("%s\t%s\t%s\t%s\t%s\t%s\n", cell(c->name), cell(c->split), cell(c->role),
               cell(c->frames), cell(c->fps), cell(c->samples));
    }
    pg_catalog_store_clips_free(&l);
    if (rc != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    return 0;
}

static int cmd_features(pg_store *s, const char *clip)
{
    pg_err e = pg_cli_err();
    pg_catalog_store_features l;
    int rc = pg_catalog_store_features_list(s, clip, &l, &e);
    for (size_t i = 0; i < l.n; i++) {
        const pg_catalog_store_feature *f = &l.v[i];
        printf("%s\t%s\t%s\t%s\t%s\t%s\n", cell(f->clip), cell(f->name), cell(f->rows),
               cell(f->cols), cell(f->stage), cell(f->code_version));
    }
    pg_catalog_store_features_free(&l);
    if (rc != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    return 0;
}

static int write_out(const char *out, const void *data, size_t len)
{
    pg_err e = pg_cli_err();
    if (out && strcmp(out, "-") != 0) {
        if (pg_file_write_atomic(out, data, len, &e) != 0) {
            fprintf(stderr, "%s: %s\n", prog, e.msg);
            return 1;
        }
        return 0;
    }
    if (fwrite(data, 1, len, stdout) != len || fflush(stdout) != 0) {
        fprintf(stderr, "%s: cannot write to standard output\n", prog);
        return 1;
    }
    return 0;
}

static int cmd_export(pg_store *s, const char *clip, const char *feature, const char *out,
                      int csv)
{
    int64_t id;
    if (find_clip(s, clip, &id) != 0)
        return 1;
    pg_mat m;
    pg_mat_labels l;
    pg_err e = pg_cli_err();
    if (pg_store_get_matrix(s, id, feature, &m, &l, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    int rc;
    if (!csv) {
        void *buf;
        size_t len;
        if (pg_npy_encode_f32(&buf, &len, 2, m.rows, m.cols, m.data, &e) != 0) {
            fprintf(stderr, "%s: %s\n", prog, e.msg);
            rc = 1;
        } else {
            rc = write_out(out, buf, len);
            free(buf);
        }
    } else {
        /* CSV: header of labels, then %.9g values (round-trips float32). */
        size_t cap = 64 + (m.rows + 1) * (m.cols * 18 + 2);
        for (size_t c = 0; c < l.n; c++)
            cap += strlen(l.names[c]) + 3;
        char *buf = malloc(cap);
        if (!buf) {
            fprintf(stderr, "%s: out of memory\n", prog);
            rc = 1;
        } else {
            size_t n = 0;
            for (size_t c = 0; c < l.n; c++)
                n += (size_t)snprintf(buf + n, cap - n, "%s%s", c ? "," : "", l.names[c]);
            buf[n++] = '\n';
            for (size_t r = 0; r < m.rows; r++) {
                for (size_t c = 0; c < m.cols; c++)
                    n += (size_t)snprintf(buf + n, cap - n, "%s%.9g", c ? "," : "",
                                          (double)m.data[r * m.cols + c]);
                buf[n++] = '\n';
            }
            rc = write_out(out, buf, n);
            free(buf);
        }
    }
    pg_mat_free(&m);
    pg_mat_labels_free(&l);
    return rc;
}

/* FILE.npy, or ARCHIVE.npz:MEMBER for one array of a NumPy archive. */
static int read_array(pg_npy *a, const char *spec, pg_err *e)
{
    const char *colon = strstr(spec, ".npz:");
    if (!colon)
        return pg_npy_read(a, spec, e);
    char path[4096], member[256];
    size_t pl = (size_t)(colon - spec) + 4;
    if (pl >= sizeof path)
        return pg_err_fail(e, "%s: path too long", spec);
    memcpy(path, spec, pl);
    path[pl] = '\0';
    snprintf(member, sizeof member, "%s.npy", colon + 5);
    pg_file f;
    if (pg_file_read(&f, path, PG_FILE_MAX_BYTES, e) != 0)
        return -1;
    const void *d;
    size_t n;
    int rc = pg_zip_find(f.data, f.size, member, &d, &n, path, e);
    if (rc == 1)
        rc = pg_err_fail(e, "%s: no array named '%s'", path, colon + 5);
    if (rc == 0)
        rc = pg_npy_parse(a, d, n, spec, e);
    pg_file_free(&f);
    return rc;
}

static int cmd_import(pg_store *s, const char *clip, const char *feature, const char *file,
                      const char *labels_arg)
{
    pg_err e = pg_cli_err();
    pg_npy a;
    if (read_array(&a, file, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    pg_mat m;
    pg_mat_labels l = {0, NULL};
    int rc = 1;
    if (pg_mat_init(&m, a.rows, a.cols, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pg_npy_free(&a);
        return 1;
    }
    for (size_t i = 0; i < a.rows * a.cols; i++)
        m.data[i] = (float)a.data[i];
    if (pg_mat_labels_init(&l, a.cols, &e) != 0)
        goto out;
    if (labels_arg) {
        char *copy = strdup(labels_arg), *save = NULL;
        size_t n = 0;
        for (char *t = strtok_r(copy, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
            if (n < l.n)
                pg_mat_labels_setf(&l, n, &e, "%s", t);
            n++;
        }
        free(copy);
        if (n != a.cols) {
            fprintf(stderr, "%s: --labels: %zu labels given, %s has %zu columns\n", prog, n, file,
                    a.cols);
            goto out;
        }
    } else {
        for (size_t c = 0; c < a.cols; c++)
            pg_mat_labels_setf(&l, c, &e, "c%zu", c);
    }
    pg_clipname cn;
    pg_clipname_from_path(&cn, clip);
    int64_t id;
    char fh[17];
    pg_hash_hex(pg_hash64(m.data, m.rows * m.cols * sizeof(float), 0), fh);
    if (pg_store_begin(s, &e) != 0)
        goto fail;
    if (pg_store_clip_ensure(s, clip, cn.session, cn.split, cn.role, &id, &e) != 0)
        goto rollback;
    char *params = NULL;
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_json_kv_str(&j, "file", file);
    pg_json_end_object(&j);
    if (pg_json_finish(&j, &e) != 0) {
        pg_json_free(&j);
        goto rollback;
    }
    params = j.buf;
    pg_feature_meta meta = {"import", params, "import/1", fh};
    int prc = pg_store_put_matrix(s, id, feature, &m, &l, &meta, &e);
    pg_json_free(&j);
    if (prc != 0 || pg_store_commit(s, &e) != 0)
        goto rollback;
    rc = 0;
    goto out;
rollback:
    pg_store_rollback(s);
fail:
    fprintf(stderr, "%s: %s\n", prog, e.msg);
out:
    pg_mat_free(&m);
    pg_mat_labels_free(&l);
    pg_npy_free(&a);
    return rc;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {{"output", required_argument, NULL, 'o'},
                                         {"csv", no_argument, NULL, 'c'},
                                         {"labels", required_argument, NULL, 'l'},
                                         PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'},
                                         {NULL, 0, NULL, 0}};
    const char *out = NULL, *labels = NULL;
    int csv = 0, c;
    while ((c = getopt_long(argc, argv, "o:h", opts, NULL)) != -1) {
        switch (c) {
        case 'o': out = optarg; break;
        case 'c': csv = 1; break;
        case 'l': labels = optarg; break;
        case PG_VERSION_OPT: return pg_version_print(prog);
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    int nargs = argc - optind;
    char **a = argv + optind;
    if (nargs < 2) {
        fprintf(stderr, "%s: expected COMMAND STORE (see --help)\n", prog);
        return 2;
    }
    const char *cmd = a[0];
    struct { const char *name; int min, max, readonly; } cmds[] = {
        {"init", 2, 2, 0}, {"info", 2, 2, 1}, {"clips", 2, 2, 1}, {"features", 2, 3, 1},
        {"export", 4, 4, 1}, {"import", 5, 5, 0}};
    int k = -1;
    for (int i = 0; i < (int)(sizeof cmds / sizeof cmds[0]); i++)
        if (strcmp(cmd, cmds[i].name) == 0)
            k = i;
    if (k < 0) {
        fprintf(stderr, "%s: unknown command '%s' (see --help)\n", prog, cmd);
        return 2;
    }
    if (nargs < cmds[k].min || nargs > cmds[k].max) {
        fprintf(stderr, "%s: %s: wrong number of arguments (see --help)\n", prog, cmd);
        return 2;
    }
    pg_store s;
    if (open_store(&s, a[1], cmds[k].readonly ? PG_STORE_READONLY : 0) != 0)
        return 1;
    int rc = 0;
    if (!strcmp(cmd, "init"))
        rc = 0;
    else if (!strcmp(cmd, "info"))
        rc = cmd_info(&s);
    else if (!strcmp(cmd, "clips"))
        rc = cmd_clips(&s);
    else if (!strcmp(cmd, "features"))
        rc = cmd_features(&s, nargs == 3 ? a[2] : NULL);
    else if (!strcmp(cmd, "export"))
        rc = cmd_export(&s, a[2], a[3], out, csv);
    else if (!strcmp(cmd, "import"))
        rc = cmd_import(&s, a[2], a[3], a[4], labels);
    pg_store_close(&s);
    return rc;
}
