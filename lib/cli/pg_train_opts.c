/* pg_train_opts: see pg_train_opts.h. */
#include "cli/pg_cli.h"
#include "cli/pg_train_opts.h"
#include "util/pg_json.h"
#include "cli/pg_opt.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int pg_train_opts_find(pg_train_opts *o, int c, const char *arg, const char **store, const char **bad,
                 pg_err *err)
{
    switch (c) {
    case 's': *store = arg; break;
    case 'n':
        if (!*arg) *bad = "name: expected a model name";
        else return pg_opt_copy(o->name, sizeof o->name, arg, "name", err);
        break;
    case PG_TRAIN_O_SPLIT:
        if (!pg_opt_is_split(arg)) *bad = "split: expected trn, val or tst";
        else snprintf(o->split, sizeof o->split, "%s", arg);
        break;
    case PG_TRAIN_O_VAL:
        if (!pg_opt_is_split(arg) && strcmp(arg, "none")) *bad = "val-split: expected trn, val, tst or none";
        else snprintf(o->val_split, sizeof o->val_split, "%s", arg);
        break;
    case PG_TRAIN_O_ROLE:
        if (!pg_opt_is_role(arg)) *bad = "role: expected main-agent or interloctr";
        else snprintf(o->role, sizeof o->role, "%s", arg);
        break;
    case PG_TRAIN_O_FEATURE:
        if (!*arg) *bad = "feature: expected a feature name";
        else return pg_opt_copy(o->feature, sizeof o->feature, arg, "feature", err);
        break;
    case PG_TRAIN_O_EPOCHS: if (pg_opt_int(arg, 1, 1000000, &o->epochs)) *bad = "epochs: expected 1..1000000"; break;
    case PG_TRAIN_O_BATCH: if (pg_opt_int(arg, 1, 65536, &o->batch)) *bad = "batch: expected 1..65536"; break;
    case PG_TRAIN_O_LR: if (pg_opt_num(arg, 0, 10, &o->lr)) *bad = "lr: expected a number in 0..10"; break;
    case PG_TRAIN_O_SEED: if (pg_opt_seed(arg, &o->seed)) *bad = "seed: expected a non-negative integer"; break;
    case PG_TRAIN_O_THREADS: if (pg_opt_int(arg, 1, 256, &o->threads)) *bad = "threads: expected 1..256"; break;
    case PG_TRAIN_O_EARLY: if (pg_opt_int(arg, 0, 1000000, &o->early_stopping)) *bad = "early-stopping: expected a patience in epochs (0: off)"; break;
    case PG_TRAIN_O_MAXB: if (pg_opt_int(arg, 0, 100000000, &o->max_batches)) *bad = "max-batches: expected a count (0: all)"; break;
    case PG_TRAIN_O_LOGEVERY: if (pg_opt_num(arg, 0, 1e6, &o->log_every)) *bad = "log-every: expected seconds >= 0"; break;
    case PG_TRAIN_O_RESUME: o->resume = 1; break;
    case PG_TRAIN_O_UPDATE: o->update = 1; break;
    case PG_TRAIN_O_REPLACE: o->replace = 1; break;
    case PG_TRAIN_O_PRINTKEY: o->print_key = 1; break;
    case PG_TRAIN_O_INIT:
        if (!*arg) *bad = "init-from: expected a model name";
        else return pg_opt_copy(o->init_from, sizeof o->init_from, arg, "init-from", err);
        break;
    default: return 1;
    }
    return 0;
}

int pg_train_opts_parse(int argc, char **argv, const char *prog, const struct option *lopts,
                   pg_train_opts *c, const char **store, pg_train_own_fn own, void *opts,
                   void (*usage)(FILE *))
{
    int k;
    optind = 0; /* GNU: full re-initialisation, so argv can be parsed twice */
    while ((k = getopt_long(argc, argv, "s:n:h", lopts, NULL)) != -1) {
        const char *bad = NULL;
        pg_err e = pg_cli_err();
        int r = pg_train_opts_find(c, k, optarg, store, &bad, &e);
        if (r == 1 && k == 'h') {
            usage(stdout);
            return -1;
        }
        if (r == 1 && (k == '?' || (r = own(opts, k, optarg, &bad, &e)) == 1)) {
            usage(stderr);
            return 2;
        }
        if (r < 0) {
            fprintf(stderr, "%s: %s\n", prog, e.msg);
            return 2;
        }
        if (bad) {
            fprintf(stderr, "%s: --%s, got '%s'\n", prog, bad, optarg);
            return 2;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s'\n", prog, argv[optind]);
        return 2;
    }
    return 0;
}

int pg_train_opts_config_get_strs(const char *json, const pg_config_str *f, size_t n, pg_err *err)
{
    for (size_t i = 0; i < n; i++)
        if (pg_json_get(json, f[i].key, f[i].dst, f[i].cap) != 0)
            return pg_err_fail(err, "model configuration: no '%s'", f[i].key);
    return 0;
}

int pg_train_opts_config_get_ints(const char *json, const pg_config_int *f, size_t n, pg_err *err)
{
    char buf[64];
    for (size_t i = 0; i < n; i++)
        if (pg_json_get(json, f[i].key, buf, sizeof buf) != 0 ||
            pg_opt_int(buf, 0, 100000000, f[i].dst) != 0)
            return pg_err_fail(err, "model configuration: no valid '%s'", f[i].key);
    return 0;
}

int pg_train_opts_config_get_nums(const char *json, const pg_config_num *f, size_t n, double hi,
                       pg_err *err)
{
    char buf[64];
    for (size_t i = 0; i < n; i++)
        if (pg_json_get(json, f[i].key, buf, sizeof buf) != 0 ||
            pg_opt_num(buf, 0, hi, f[i].dst) != 0)
            return pg_err_fail(err, "model configuration: no valid '%s'", f[i].key);
    return 0;
}

int pg_train_opts_config_get_seed(const char *json, long long *seed, pg_err *err)
{
    char buf[64], *end;
    if (pg_json_get(json, "seed", buf, sizeof buf) != 0 || (*seed = strtoll(buf, &end, 10), *end))
        return pg_err_fail(err, "model configuration: no valid 'seed'");
    return 0;
}
