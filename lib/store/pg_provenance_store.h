/* pg_provenance_store: the provenance recorded with the stage runs and the
 * models of a store (schema 004: stage_run.provenance, model.provenance),
 * for listing (pg-store info). The values are written by their table's
 * module (pg_stage_run_store_set_provenance, pg_model_set_provenance,
 * pg_ckpt_save) as the JSON the caller built (cli/pg_provenance.h). */
#ifndef PG_PROVENANCE_STORE_H
#define PG_PROVENANCE_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "store/pg_store.h"
#include "util/pg_err.h"

typedef struct pg_provenance_store_value {
    char *json;    /* NULL: rows without provenance (written before schema 4) */
    int64_t count; /* rows with it */
} pg_provenance_store_value;

typedef struct pg_provenance_store_values {
    pg_provenance_store_value *v;
    size_t n;
} pg_provenance_store_values;

/* The distinct provenance values of a table ("model" or "stage_run", not
 * user input) with their row counts, most rows first (then by value).
 * Nothing is kept on error. */
int pg_provenance_store_list(pg_store *s, const char *table, pg_provenance_store_values *out,
                             pg_err *err);
void pg_provenance_store_free(pg_provenance_store_values *l);

#endif
