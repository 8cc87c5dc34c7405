/* pg_stage_cli: see pg_stage_cli.h. */
#include "cli/pg_stage_cli.h"
#include "cli/pg_provenance.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void pg_stage_cli_init(pg_stage_cli *c, const char *prog, const char *stage,
                       const char *code_version)
{
    memset(c, 0, sizeof *c);
    c->prog = prog;
    c->stage = stage;
    c->code_version = code_version;
}

void pg_stage_cli_free(pg_stage_cli *c)
{
    free(c->params);
    c->params = NULL;
    free(c->defaults);
    c->defaults = NULL;
}

int pg_stage_cli_option(pg_stage_cli *c, int opt, const char *arg)
{
    switch (opt) {
    case 's': c->store = arg; return 1;
    case PG_STAGE_OPT_CLIP: c->clip = arg; return 1;
    case PG_STAGE_OPT_SPLIT:
        if (strcmp(arg, "trn") && strcmp(arg, "val") && strcmp(arg, "tst")) {
            fprintf(stderr, "%s: --split: expected trn, val or tst, got '%s'\n", c->prog, arg);
            return -1;
        }
        c->split = arg;
        return 1;
    case PG_STAGE_OPT_ROLE:
        if (strcmp(arg, "main-agent") && strcmp(arg, "interloctr")) {
            fprintf(stderr, "%s: --role: expected main-agent or interloctr, got '%s'\n", c->prog,
                    arg);
            return -1;
        }
        c->role = arg;
        return 1;
    case PG_STAGE_OPT_FORCE: c->force = 1; return 1;
    case PG_STAGE_OPT_RECORD: c->record_failure = 1; return 1;
    default: return 0;
    }
}

int pg_stage_cli_check_store(const pg_stage_cli *c)
{
    if (!c->store) {
        fprintf(stderr, "%s: expected --store STORE (see --help)\n", c->prog);
        return 2;
    }
    return 0;
}

int pg_stage_cli_check_clip(const pg_stage_cli *c, int nfiles)
{
    if (c->clip && nfiles != 1) {
        fprintf(stderr, "%s: --clip names one clip: expected exactly one FILE, got %d\n", c->prog,
                nfiles);
        return 2;
    }
    return 0;
}

int pg_stage_cli_check_files(const pg_stage_cli *c, int nfiles, const char *what)
{
    if (pg_stage_cli_check_store(c))
        return 2;
    if (nfiles < 1) {
        fprintf(stderr, "%s: expected at least one %s (see --help)\n", c->prog, what);
        return 2;
    }
    return pg_stage_cli_check_clip(c, nfiles);
}

void pg_stage_cli_clipname(const pg_stage_cli *c, const char *path, pg_clipname *cn)
{
    pg_clipname_from_path(cn, path);
    if (c->clip)
        snprintf(cn->name, sizeof cn->name, "%s", c->clip);
}

int pg_stage_cli_clip_ensure(const pg_stage_cli *c, pg_store *s, const pg_clipname *cn,
                             int64_t *id, pg_err *e)
{
    const char *split = c->split ? c->split : (cn->split[0] ? cn->split : NULL);
    const char *role = c->role ? c->role : (cn->role[0] ? cn->role : NULL);
    return pg_store_clip_ensure(s, cn->name, cn->session[0] ? cn->session : NULL, split, role, id,
                                e);
}

int pg_stage_cli_clip_id(const pg_stage_cli *c, pg_store *s, const pg_clipname *cn, int64_t *id,
                         pg_err *e)
{
    (void)c;
    int found = pg_store_clip_find(s, cn->name, id, e);
    if (found < 0)
        return -1;
    if (found == 1)
        *id = 0; /* created with the results (pg_stage_cli_start_file), not before */
    return 0;
}

int pg_stage_cli_clip_claim(const pg_stage_cli *c, pg_stage *st, const pg_clipname *cn,
                            int64_t *id, pg_err *e)
{
    if (pg_stage_cli_clip_ensure(c, st->store, cn, id, e) != 0)
        return -1;
    if (*id != st->clip) { /* created by another writer meanwhile */
        st->clip = *id;
        if (pg_store_delete_stage_features(st->store, *id, st->name, e) != 0)
            return -1;
    }
    return 0;
}

int pg_stage_cli_start_file(const pg_stage_cli *c, pg_stage *st, pg_store *s, int64_t clip,
                            const pg_clipname *cn, const char *const *inputs, size_t ninputs,
                            pg_err *e)
{
    int rc = pg_stage_cli_start(c, st, s, clip, cn->name, inputs, ninputs, e);
    if (rc != 0 || clip != 0)
        return rc;
    const char *split = c->split ? c->split : cn->split;
    const char *role = c->role ? c->role : cn->role;
    if (pg_stage_defer_clip(st, cn->name, cn->session, split, role, e) != 0) {
        pg_stage_free(st);
        return -1;
    }
    return 0;
}

int pg_stage_cli_start(const pg_stage_cli *c, pg_stage *st, pg_store *s, int64_t clip,
                       const char *name, const char *const *inputs, size_t ninputs, pg_err *e)
{
    if (pg_stage_init(st, s, clip, c->stage, c->code_version, c->params, inputs, ninputs, c->force,
                      e) != 0)
        return -1;
    if (c->defaults && pg_stage_set_defaults(st, c->defaults, e) != 0) {
        pg_stage_free(st);
        return -1;
    }
    if (st->up_to_date) {
        fprintf(stderr, "%s: clip %s: up to date, skipped\n", c->prog, name);
        pg_stage_free(st);
        return 1;
    }
    /* The extraction stages compute on one thread (no BLAS products). */
    char prov[PG_PROVENANCE_CAP];
    pg_provenance_json(prov, sizeof prov, 1);
    if (pg_stage_set_provenance(st, prov, e) != 0) {
        pg_stage_free(st);
        return -1;
    }
    return 0;
}
