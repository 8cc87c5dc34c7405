/* pg-motion: the motion stage. For each BVH file: parse, compute the motion
 * features of SPEC §2 (positions, velocities, 6D rotations, VQ-VAE rotation
 * vectors) and store them, with the clip's skeleton rows, in one transaction
 * per clip. A clip whose input hash, parameters and code version are
 * unchanged since its last successful run is skipped. */
#include "cli/pg_cli.h"
#include "cli/pg_opt.h"
#include "motion/pg_bvh.h"
#include "dataset/pg_clipname.h"
#include "util/pg_file.h"
#include "util/pg_hash.h"
#include "util/pg_json.h"
#include "motion/pg_motion.h"
#include "store/pg_skeleton.h"
#include "store/pg_stage.h"
#include "cli/pg_stage_cli.h"
#include "cli/pg_stage_loop.h"
#include "cli/pg_version.h"
#include "store/pg_store.h"

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *prog = "pg-motion";

/* Bump when what this stage computes for the same input and parameters
 * changes. */
#define MOTION_CODE_VERSION "motion/1"

static void usage(FILE *f)
{
    fprintf(f,
            "Usage: pg-motion --store STORE [options] FILE.bvh...\n"
            "Compute the motion features of each BVH clip and store them:\n"
            "  positions, velocities, rot6d (or rot6d_intrinsic), vq_rotvec (or\n"
            "  vq_rotvec_intrinsic), optionally rot6d_rootvel; plus the skeleton rows.\n"
            "\n"
            "Options:\n"
            "  -s, --store STORE              the feature store (created if missing)\n"
            "      --clip NAME                clip name (one FILE only; default: the file stem)\n"
            "      --split SPLIT              set the clip's split (trn, val, tst)\n"
            "      --role ROLE                set the clip's role (main-agent, interloctr)\n"
            "  -j, --joints-file FILE         joint sets ([positions] [rotations] [vq] sections;\n"
            "                                 default: the GENEA J26 / J25 / 18 upper-body joints)\n"
            "      --rot6d-convention C       extrinsic (reference, default) or intrinsic\n"
            "      --vq-convention C          extrinsic (reference, default) or intrinsic\n"
            "      --smooth-cutoff HZ         Butterworth cut-off (default 3.25)\n"
            "      --smooth-fps FPS           Butterworth sampling rate (default: the clip's)\n"
            "      --with-rootvel             also store rot6d_rootvel (rot6d + root velocity)\n"
            "      --accept-frame-mismatch    a Frames: count that disagrees with the data is a\n"
            "                                 warning (the frames present are used)\n"
            "      --force                    recompute even when up to date\n"
            "      --record-failure           record a failed clip in the store (stage_run)\n"
            "  -h, --help                     show this help\n"
            "      --version                  show the version, compiler and BLAS\n"
            "Exit status: 0 all clips done or up to date, 1 some clip failed, 2 usage error.\n");
}

typedef struct options {
    pg_stage_cli cli; /* --store, --clip, --split, --role, --force, --record-failure */
    const char *joints_file;
    pg_motion_opts mopts;
    pg_jointsets js;
    double smooth_fps;
    int with_rootvel, accept_mismatch;
} options;

static void json_set(pg_json *j, const char *key, const pg_jointset *s, int all)
{
    pg_json_key(j, key);
    if (all) {
        pg_json_str(j, "*");
        return;
    }
    pg_json_begin_array(j);
    for (size_t i = 0; i < s->n; i++)
        pg_json_str(j, s->names[i]);
    pg_json_end_array(j);
}

/* The parameters that shape the results (they go into the stage key). */
static int params_json(const options *o, char **out, pg_err *e)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    pg_json_key(&j, "joints");
    pg_json_begin_object(&j);
    json_set(&j, "positions", &o->js.positions, o->js.positions_all);
    json_set(&j, "rotations", &o->js.rotations, o->js.rotations_all);
    json_set(&j, "vq", &o->js.vq, o->js.vq_all);
    pg_json_end_object(&j);
    pg_json_kv_str(&j, "rot6d_convention",
                   o->mopts.rot6d_conv == PG_ROT_EXTRINSIC ? "extrinsic" : "intrinsic");
    pg_json_kv_str(&j, "vq_convention",
                   o->mopts.vq_conv == PG_ROT_EXTRINSIC ? "extrinsic" : "intrinsic");
    pg_json_kv_num(&j, "smooth_cutoff_hz", o->mopts.smooth_fc ? o->mopts.smooth_fc : PG_BUTTER_FC);
    if (o->smooth_fps > 0)
        pg_json_kv_num(&j, "smooth_fps", o->smooth_fps);
    else
        pg_json_kv_str(&j, "smooth_fps", "clip");
    pg_json_key(&j, "with_rootvel");
    pg_json_bool(&j, o->with_rootvel);
    pg_json_key(&j, "accept_frame_mismatch");
    pg_json_bool(&j, o->accept_mismatch);
    pg_json_end_object(&j);
    if (pg_json_finish(&j, e) != 0) {
        pg_json_free(&j);
        return -1;
    }
    *out = j.buf;
    return 0;
}

/* The parameters of a run without options, for the store's stage_defaults. */
static int default_params(char **out, pg_err *e)
{
    options d;
    memset(&d, 0, sizeof d);
    pg_motion_opts_default(&d.mopts);
    if (pg_motion_jointsets_default(&d.js, e) != 0)
        return -1;
    int rc = params_json(&d, out, e);
    pg_motion_jointsets_free(&d.js);
    return rc;
}

/* Writes everything of one clip inside the open transaction. */
static int write_clip(pg_stage *st, const options *o, const pg_clipname *cn, const char *path,
                      const char *hash, int64_t bytes, const pg_bvh *b, const pg_motion *m,
                      pg_err *e)
{
    pg_store *s = st->store;
    int64_t id;
    if (pg_stage_cli_clip_claim(&o->cli, st, cn, &id, e) != 0)
        return -1;
    /* the clip's own rate (integer-snapped like the smoothing step), even
     * when --smooth-fps overrides the filter's */
    double dt;
    if (pg_motion_smooth_dt(b->frame_time, &dt, e) != 0)
        return -1;
    if (pg_store_source_put(s, id, "bvh", path, hash, bytes, e) != 0 ||
        pg_store_clip_set_motion(s, id, 1.0 / dt, (int64_t)b->nframes, e) != 0 ||
        pg_skeleton_put(s, id, b, e) != 0)
        return -1;
    pg_feature_meta meta = pg_stage_meta(st);
    for (int k = 0; k < PG_MOTION_NFEATURES; k++)
        if (pg_store_put_matrix(s, id, m->f[k].name, &m->f[k].m, &m->f[k].labels, &meta, e) != 0)
            return -1;
    if (o->with_rootvel) {
        pg_feature rv;
        const char *root = b->njoints ? b->joints[0].name : "";
        if (pg_motion_rootvel(&m->f[PG_MOTION_ROT6D], &m->f[PG_MOTION_VELOCITIES], root, &rv, e) != 0)
            return pg_err_prefix(e, "%s: --with-rootvel needs the root among the position joints",
                                 path);
        int rc = pg_store_put_matrix(s, id, rv.name, &rv.m, &rv.labels, &meta, e);
        pg_motion_feature_free(&rv);
        if (rc != 0)
            return -1;
    }
    return 0;
}

/* One file (a pg_stage_file_fn over the options): 0 done, 1 up to date, -1
 * failed (message in e). */
static int run_clip(void *ctx, pg_store *s, const char *path, pg_err *e)
{
    const options *o = ctx;
    pg_clipname cn;
    pg_stage_cli_clipname(&o->cli, path, &cn);
    if (pg_file_check_input(path, "a BVH file", e) != 0)
        return -1;
    struct stat sb;
    if (stat(path, &sb) != 0)
        return pg_err_fail(e, "%s: cannot stat", path);
    /* Read once: the bytes are hashed for the stage key and parsed. */
    pg_file fb;
    if (pg_file_read(&fb, path, PG_FILE_MAX_BYTES, e) != 0)
        return -1;
    char hash[17];
    pg_hash_hex(pg_hash64(fb.data, fb.size, 0), hash);

    int64_t id;
    pg_stage st;
    const char *inputs[1] = {hash};
    int src = pg_stage_cli_clip_id(&o->cli, s, &cn, &id, e);
    if (src == 0)
        src = pg_stage_cli_start_file(&o->cli, &st, s, id, &cn, inputs, 1, e);
    if (src != 0) {
        pg_file_free(&fb);
        return src;
    }

    pg_bvh b;
    pg_motion m;
    memset(&m, 0, sizeof m);
    pg_bvh_opts bo = {o->accept_mismatch, 0, 0};
    int rc = -1;
    int prc = pg_bvh_parse(&b, fb.data, fb.size, path, &bo, e);
    pg_file_free(&fb);
    if (prc != 0)
        goto fail_nobvh;
    pg_motion_opts mo = o->mopts;
    if (o->smooth_fps > 0)
        mo.smooth_dt = 1.0 / o->smooth_fps;
    if (pg_motion_compute(&m, &b, path, &mo, e) != 0)
        goto fail;
    if (pg_stage_write_begin(&st, e) != 0) {
        pg_err_prefix(e, "%s", path);
        goto fail;
    }
    if (write_clip(&st, o, &cn, path, hash, (int64_t)sb.st_size, &b, &m, e) != 0) {
        pg_store_rollback(s);
        pg_err_prefix(e, "%s", path);
        goto fail;
    }
    if (pg_stage_write_commit(&st, e) != 0) {
        pg_err_prefix(e, "%s", path);
        goto fail;
    }
    rc = 0;
    pg_motion_free(&m);
    pg_bvh_free(&b);
    pg_stage_free(&st);
    return rc;
fail:
    pg_motion_free(&m);
    pg_bvh_free(&b);
fail_nobvh:
    pg_stage_abort(&st, o->cli.record_failure, e->msg);
    pg_stage_free(&st);
    return -1;
}

int main(int argc, char **argv)
{
    enum { O_R6C = PG_STAGE_OPT_OWN, O_VQC, O_FC, O_FPS, O_ROOTVEL, O_MISMATCH };
    static const struct option lopts[] = {
        PG_STAGE_LONGOPT_STORE,
        PG_STAGE_LONGOPT_CLIP,
        PG_STAGE_LONGOPTS_SPLIT_ROLE,
        {"joints-file", required_argument, NULL, 'j'},
        {"rot6d-convention", required_argument, NULL, O_R6C},
        {"vq-convention", required_argument, NULL, O_VQC},
        {"smooth-cutoff", required_argument, NULL, O_FC},
        {"smooth-fps", required_argument, NULL, O_FPS},
        {"with-rootvel", no_argument, NULL, O_ROOTVEL},
        {"accept-frame-mismatch", no_argument, NULL, O_MISMATCH},
        PG_STAGE_LONGOPTS_END};
    options o;
    memset(&o, 0, sizeof o);
    pg_stage_cli_init(&o.cli, prog, "motion", MOTION_CODE_VERSION);
    pg_motion_opts_default(&o.mopts);
    static const char *const conv_names[] = {"extrinsic", "intrinsic", NULL};
    static const pg_rot_conv conv_values[] = {PG_ROT_EXTRINSIC, PG_ROT_INTRINSIC};
    int c, k;
    while ((c = getopt_long(argc, argv, "s:j:h", lopts, NULL)) != -1) {
        int taken = pg_stage_cli_option(&o.cli, c, optarg);
        if (taken < 0)
            return 2;
        if (taken)
            continue;
        switch (c) {
        case 'j': o.joints_file = optarg; break;
        case O_R6C:
        case O_VQC:
            if (pg_opt_choice(optarg, conv_names, &k))
                return pg_opt_bad(prog, c == O_R6C ? "rot6d-convention" : "vq-convention", optarg,
                                  "extrinsic or intrinsic");
            *(c == O_R6C ? &o.mopts.rot6d_conv : &o.mopts.vq_conv) = conv_values[k];
            break;
        case O_FC:
            if (pg_opt_pos(optarg, INFINITY, &o.mopts.smooth_fc))
                return pg_opt_bad(prog, "smooth-cutoff", optarg, "a positive number of Hz");
            break;
        case O_FPS:
            if (pg_opt_pos(optarg, INFINITY, &o.smooth_fps))
                return pg_opt_bad(prog, "smooth-fps", optarg, "a positive frame rate");
            break;
        case O_ROOTVEL: o.with_rootvel = 1; break;
        case O_MISMATCH: o.accept_mismatch = 1; break;
        case PG_VERSION_OPT: return pg_version_print(prog);
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (pg_stage_cli_check_files(&o.cli, argc - optind, "BVH file"))
        return 2;
    pg_err e = pg_cli_err();
    if (o.joints_file ? pg_motion_jointsets_read(&o.js, o.joints_file, &e)
                      : pg_motion_jointsets_default(&o.js, &e)) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 1;
    }
    o.mopts.joints = &o.js;
    if (o.smooth_fps > 0) {
        pg_butter bw;
        double fc = o.mopts.smooth_fc ? o.mopts.smooth_fc : PG_BUTTER_FC;
        if (pg_butter_design(&bw, fc, 1.0 / o.smooth_fps, &e) != 0) {
            fprintf(stderr, "%s: %s\n", prog, e.msg);
            pg_motion_jointsets_free(&o.js);
            return 2;
        }
    }
    pg_store s;
    if (params_json(&o, &o.cli.params, &e) != 0 || default_params(&o.cli.defaults, &e) != 0 ||
        pg_store_open(&s, o.cli.store, 0, &e) != 0) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        pg_stage_cli_free(&o.cli);
        pg_motion_jointsets_free(&o.js);
        return 1;
    }
    size_t failed =
        pg_stage_loop_files(prog, &s, argv + optind, (size_t)(argc - optind), run_clip, &o);
    pg_store_close(&s);
    pg_stage_cli_free(&o.cli);
    pg_motion_jointsets_free(&o.js);
    return failed ? 1 : 0;
}
