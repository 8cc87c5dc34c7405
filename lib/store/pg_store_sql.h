/* pg_store_sql: the SQL level of the store, for the store's own modules
 * (lib/store/ only: executables, nn/ and models/ never include it, which
 * tests/cli/layout.sh checks). Defined in pg_store.c. */
#ifndef PG_STORE_SQL_H
#define PG_STORE_SQL_H

#include <sqlite3.h>
#include "store/pg_store.h"

/* Runs SQL without results. */
int pg_store_exec(pg_store *s, const char *sql, pg_err *err);
/* Prepares a statement; message names the SQL on error. */
int pg_store_prepare(pg_store *s, sqlite3_stmt **st, const char *sql, pg_err *err);
/* Message for the last SQLite error, with context. */
int pg_store_fail(pg_store *s, pg_err *err, const char *what);

#endif
