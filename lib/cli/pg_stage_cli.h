/* pg_stage_cli: what the stage programs (pg-audio, pg-motion, pg-text,
 * pg-blocks) share on their command line and per clip: the options
 * --store, --clip, --split, --role, --force and --record-failure, the
 * checks of the file arguments, the clip a file names, and the start of a
 * clip's stage run (skipping a clip that is up to date).
 *
 * Each program keeps its own getopt_long loop and hands every option to
 * pg_stage_cli_option first. Unlike the rest of the library, the functions
 * that check the command line or report a skipped clip print the programs'
 * messages ("prog: ..." on stderr): they are the programs' shared front
 * end. They never exit; they return the exit status. */
#ifndef PG_STAGE_CLI_H
#define PG_STAGE_CLI_H

#include "cli/pg_version.h"
#include "dataset/pg_clipname.h"
#include "store/pg_stage.h"
#include "store/pg_store.h"

#include <getopt.h>

/* getopt_long codes of the shared long options; a program numbers its own
 * from PG_STAGE_OPT_OWN on. */
enum {
    PG_STAGE_OPT_CLIP = 256,
    PG_STAGE_OPT_SPLIT,
    PG_STAGE_OPT_ROLE,
    PG_STAGE_OPT_FORCE,
    PG_STAGE_OPT_RECORD,
    PG_STAGE_OPT_OWN
};

/* Entries of a program's struct option table: first the store, the clip
 * naming options where the program takes them, last the run options, help
 * --version and the terminator. */
#define PG_STAGE_LONGOPT_STORE {"store", required_argument, NULL, 's'}
#define PG_STAGE_LONGOPT_CLIP {"clip", required_argument, NULL, PG_STAGE_OPT_CLIP}
#define PG_STAGE_LONGOPTS_SPLIT_ROLE                                                              \
    {"split", required_argument, NULL, PG_STAGE_OPT_SPLIT},                                      \
        {"role", required_argument, NULL, PG_STAGE_OPT_ROLE}
#define PG_STAGE_LONGOPTS_END                                                                     \
    {"force", no_argument, NULL, PG_STAGE_OPT_FORCE},                                            \
        {"record-failure", no_argument, NULL, PG_STAGE_OPT_RECORD},                              \
        PG_VERSION_LONGOPT, {"help", no_argument, NULL, 'h'}, { NULL, 0, NULL, 0 }

/* A stage program's shared options and the parameters of its run. */
typedef struct pg_stage_cli {
    const char *prog;         /* "pg-audio": every message starts with it */
    const char *stage;        /* the stage's name in the store, "audio" */
    const char *code_version; /* "audio/1" */
    const char *store;        /* --store */
    const char *clip;         /* --clip: the one FILE's clip name */
    const char *split, *role; /* --split, --role (checked when given) */
    int force, record_failure;
    char *params;   /* owned: this run's parameters (canonical JSON) */
    char *defaults; /* owned: those of a run without options, or NULL */
} pg_stage_cli;

void pg_stage_cli_init(pg_stage_cli *c, const char *prog, const char *stage,
                       const char *code_version);
void pg_stage_cli_free(pg_stage_cli *c);

/* Takes getopt_long's result `opt` (argument `arg`) when it is a shared
 * option: 1 taken, 0 not a shared option, -1 a bad value (message printed;
 * the program exits with 2). A bad value is reported as it is read, before
 * any later option (--help included) is looked at. */
int pg_stage_cli_option(pg_stage_cli *c, int opt, const char *arg);

/* After the options: --store given (0, or 2 with the message printed). */
int pg_stage_cli_check_store(const pg_stage_cli *c);
/* --clip names one clip, so it takes exactly one FILE (0 or 2). */
int pg_stage_cli_check_clip(const pg_stage_cli *c, int nfiles);
/* --store, at least one FILE (`what`, e.g. "audio file"), --clip with one
 * FILE (0 or 2). */
int pg_stage_cli_check_files(const pg_stage_cli *c, int nfiles, const char *what);

/* The clip a FILE names: its GENEA name (pg_clipname), renamed by --clip. */
void pg_stage_cli_clipname(const pg_stage_cli *c, const char *path, pg_clipname *cn);
/* Registers the clip (or updates it), with --split and --role over those of
 * its name and the session of its name. */
int pg_stage_cli_clip_ensure(const pg_stage_cli *c, pg_store *s, const pg_clipname *cn,
                             int64_t *id, pg_err *e);
/* The clip's id, or 0 for a clip not in the store yet (a loose file): it is
 * created with the stage's results, or its recorded failure, never before
 * (pg_stage_cli_start_file), so a refused file leaves the store as it was. */
int pg_stage_cli_clip_id(const pg_stage_cli *c, pg_store *s, const pg_clipname *cn, int64_t *id,
                         pg_err *e);
/* Inside the stage's write transaction: registers the clip again and, when
 * another writer made it anew since pg_stage_init (another id), moves the
 * stage there and drops the stage's features of that id. */
int pg_stage_cli_clip_claim(const pg_stage_cli *c, pg_stage *st, const pg_clipname *cn,
                            int64_t *id, pg_err *e);

/* Starts the stage run of one clip (named `name` in messages) over its
 * input hashes: 0 compute it (st to be committed or aborted, then freed),
 * 1 up to date ("prog: clip NAME: up to date, skipped" printed, st freed),
 * -1 failed (message in e, st freed). */
int pg_stage_cli_start(const pg_stage_cli *c, pg_stage *st, pg_store *s, int64_t clip,
                       const char *name, const char *const *inputs, size_t ninputs, pg_err *e);
/* pg_stage_cli_start for a stage reading one file: clip 0 (from
 * pg_stage_cli_clip_id) is created, named after cn, inside the write. */
int pg_stage_cli_start_file(const pg_stage_cli *c, pg_stage *st, pg_store *s, int64_t clip,
                            const pg_clipname *cn, const char *const *inputs, size_t ninputs,
                            pg_err *e);

#endif
