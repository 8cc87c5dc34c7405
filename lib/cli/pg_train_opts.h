/* pg_train_opts: the command-line options the training executables share
 * (pg-pae, pg-vqvae, pg-moe train), their checks and messages.
 *
 * Each trainer keeps its own getopt_long table and usage text, and embeds
 * pg_train_opts in its options; its parse loop hands every option code to
 * pg_train_opts_find first. Options a trainer does not list (e.g. --role for
 * pg-moe) simply never reach here, and their fields stay at the trainer's
 * defaults. */
#ifndef PG_TRAIN_OPTS_H
#define PG_TRAIN_OPTS_H

#include <getopt.h>
#include <stdio.h>
#include "util/pg_err.h"

typedef struct pg_train_opts {
    char name[256], feature[64], split[16], val_split[16], role[32], init_from[256];
    int epochs, batch, early_stopping, max_batches, threads;
    double lr, log_every;
    long long seed;
    int resume, update, replace, print_key;
} pg_train_opts;

/* getopt_long codes of the shared options; a trainer's own start at
 * PG_TRAIN_O_OWN. 's' (--store) and 'n' (--name) are shared too. */
enum {
    PG_TRAIN_O_SPLIT = 256, PG_TRAIN_O_VAL, PG_TRAIN_O_ROLE, PG_TRAIN_O_FEATURE, PG_TRAIN_O_EPOCHS,
    PG_TRAIN_O_BATCH, PG_TRAIN_O_LR, PG_TRAIN_O_SEED, PG_TRAIN_O_THREADS, PG_TRAIN_O_EARLY,
    PG_TRAIN_O_MAXB, PG_TRAIN_O_LOGEVERY, PG_TRAIN_O_RESUME, PG_TRAIN_O_UPDATE, PG_TRAIN_O_REPLACE,
    PG_TRAIN_O_INIT, PG_TRAIN_O_PRINTKEY, PG_TRAIN_O_OWN
};

/* Applies option c with value arg (store receives --store). Returns 1 when
 * c is not a shared option (the trainer's own), 0 when applied; a bad value
 * sets *bad to the usage text ("epochs: expected 1..1000000"), a value too
 * long for its field returns -1 with the message in err. */
int pg_train_opts_find(pg_train_opts *o, int c, const char *arg, const char **store, const char **bad,
                 pg_err *err);

/* A trainer's own options: applies c (not a shared one) to opts and
 * returns 0 (a bad value sets *bad, as above), -1 for a value too long
 * (err), 1 for an option it does not know either. */
typedef int (*pg_train_own_fn)(void *opts, int c, const char *arg, const char **bad,
                               pg_err *err);

/* Parses argv ("train" first) with getopt_long over lopts, the shared
 * options into *c and the trainer's through own, on top of what they hold
 * (a resumed run re-applies the command line over its stored options), so
 * optind is reset first. Returns 0; -1 after --help (usage(stdout)); or the
 * exit code 2 after a usage error, its message on stderr ("prog: --epochs:
 * expected 1..1000000, got '0'", usage(stderr) for an unknown option). */
int pg_train_opts_parse(int argc, char **argv, const char *prog, const struct option *lopts,
                   pg_train_opts *c, const char **store, pg_train_own_fn own, void *opts,
                   void (*usage)(FILE *));

/* A stored configuration (a model's JSON, flat) back into options, by
 * tables of keys and fields, in table order; the first missing or invalid
 * key is an error naming it ("model configuration: no 'split'", "... no
 * valid 'batch'"). Integers are 0..100000000, numbers 0..hi. */
typedef struct pg_config_str { const char *key; char *dst; size_t cap; } pg_config_str;
typedef struct pg_config_int { const char *key; int *dst; } pg_config_int;
typedef struct pg_config_num { const char *key; double *dst; } pg_config_num;

/* Table rows: PG_CONFIG_STR("split", o->split) for a char array,
 * PG_CONFIG_VAL("batch", &o->batch) for an int or a double. */
#define PG_CONFIG_STR(k, array) {.key = (k), .dst = (array), .cap = sizeof(array)}
#define PG_CONFIG_VAL(k, ptr) {.key = (k), .dst = (ptr)}

int pg_train_opts_config_get_strs(const char *json, const pg_config_str *f, size_t n, pg_err *err);
int pg_train_opts_config_get_ints(const char *json, const pg_config_int *f, size_t n, pg_err *err);
int pg_train_opts_config_get_nums(const char *json, const pg_config_num *f, size_t n, double hi,
                       pg_err *err);
int pg_train_opts_config_get_seed(const char *json, long long *seed, pg_err *err);

#endif
