/* pg_json: the little JSON the store needs: building objects/arrays into a
 * growable buffer (parameters, labels, configurations), and reading back an
 * array of strings (column labels) or a flat object's values.
 *
 * Output is canonical (no spaces, keys in the order added) so that two runs
 * with the same parameters produce byte-identical JSON and the same hash. */
#ifndef PG_JSON_H
#define PG_JSON_H

#include <stddef.h>
#include "util/pg_err.h"
#include "util/pg_mat.h"

typedef struct pg_json {
    char *buf;    /* NUL-terminated text so far */
    size_t len;
    size_t cap;
    int need_comma; /* a value was written at the current nesting level */
    int oom;        /* an allocation failed; pg_json_finish reports it */
} pg_json;

void pg_json_init(pg_json *j);
void pg_json_free(pg_json *j);
void pg_json_begin_object(pg_json *j);
void pg_json_end_object(pg_json *j);
void pg_json_begin_array(pg_json *j);
void pg_json_end_array(pg_json *j);
void pg_json_key(pg_json *j, const char *key);          /* inside an object */
void pg_json_str(pg_json *j, const char *s);
void pg_json_num(pg_json *j, double v);                 /* %.17g, integers plain */
void pg_json_int(pg_json *j, long long v);
void pg_json_bool(pg_json *j, int v);
/* key + value shorthands */
void pg_json_kv_str(pg_json *j, const char *key, const char *s);
void pg_json_kv_num(pg_json *j, const char *key, double v);
void pg_json_kv_int(pg_json *j, const char *key, long long v);
/* Returns 0 and leaves j->buf as the text, or -1 on allocation failure. */
int pg_json_finish(pg_json *j, pg_err *err);

/* Labels <-> JSON array of strings. */
int pg_json_from_labels(const pg_mat_labels *l, char **out, pg_err *err);
int pg_json_to_labels(const char *text, pg_mat_labels *l, pg_err *err);

/* Finds "key": value in a flat JSON object and copies the value's text
 * (strings unquoted and unescaped) into out. 0 found, 1 absent, -1 malformed. */
int pg_json_get(const char *text, const char *key, char *out, size_t cap);

#endif
