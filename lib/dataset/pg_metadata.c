/* pg_metadata: see pg_metadata.h. libcsv does the quoting rules; we collect
 * fields per record through its callbacks. */
#include "dataset/pg_metadata.h"
#include "util/pg_file.h"
#include "util/pg_json.h"

#include <csv.h>
#include <ctype.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define MAX_FIELDS 256

typedef struct parse_state {
    const char *name;
    char *fields[MAX_FIELDS];
    size_t nfields;
    char **header;
    size_t nheader;
    size_t line;        /* line of the record being collected */
    size_t next_line;   /* line after the last complete record */
    pg_metadata *m;
    pg_err *err;
    int failed;
    /* header column roles */
    int col_session, col_main_id, col_main_fingers, col_int_id, col_int_fingers;
} parse_state;

static char *dup_n(const char *s, size_t n)
{
    char *d = malloc(n + 1);
    if (d) {
        memcpy(d, s, n);
        d[n] = '\0';
    }
    return d;
}

static void on_field(void *data, size_t len, void *ctx)
{
    parse_state *ps = ctx;
    if (ps->failed)
        return;
    if (ps->nfields == MAX_FIELDS) {
        ps->failed = pg_err_fail(ps->err, "%s:%zu: more than %d fields in a row", ps->name,
                             ps->line, MAX_FIELDS);
        return;
    }
    char *f = dup_n(data ? data : "", data ? len : 0);
    if (!f) {
        ps->failed = pg_err_fail(ps->err, "%s: out of memory", ps->name);
        return;
    }
    ps->fields[ps->nfields++] = f;
}

static char *dup_or_null(const char *s) { return s ? strdup(s) : NULL; }

static int lower_contains(const char *s, const char *needle)
{
    char buf[128];
    size_t i = 0;
    for (; s[i] && i + 1 < sizeof buf; i++)
        buf[i] = (char)tolower((unsigned char)s[i]);
    buf[i] = '\0';
    return strstr(buf, needle) != NULL;
}

static void classify_header(parse_state *ps)
{
    ps->col_session = ps->col_main_id = ps->col_main_fingers = -1;
    ps->col_int_id = ps->col_int_fingers = -1;
    for (size_t i = 0; i < ps->nheader; i++) {
        const char *h = ps->header[i];
        int is_main = lower_contains(h, "main");
        int is_int = lower_contains(h, "interlo");
        int is_finger = lower_contains(h, "finger");
        int is_id = lower_contains(h, "id") || lower_contains(h, "speaker");
        if (lower_contains(h, "prefix") || lower_contains(h, "session") || lower_contains(h, "name"))
            ps->col_session = (int)i;
        else if (is_main && is_finger) ps->col_main_fingers = (int)i;
        else if (is_int && is_finger) ps->col_int_fingers = (int)i;
        else if (is_main && is_id) ps->col_main_id = (int)i;
        else if (is_int && is_id) ps->col_int_id = (int)i;
    }
    if (ps->col_session < 0)
        ps->col_session = 0;
}

/* A "has fingers" value: the GENEA 2023 README's fingers_incl/fingers_excl,
 * the 2023 baseline's finger_incl, plain booleans, and no_finger. Whole
 * words only (case aside): a value that merely contains "no" or "incl"
 * is not guessed at. 1, 0, -1 when empty, -2 when not understood. */
static int parse_flag(const char *v)
{
    if (!v || !*v)
        return -1;
    static const char *const yes[] = {"fingers_incl", "finger_incl", "true", "yes", "1"};
    static const char *const no[] = {"fingers_excl", "finger_excl", "no_finger", "false", "no", "0"};
    for (size_t i = 0; i < sizeof yes / sizeof yes[0]; i++)
        if (!strcasecmp(v, yes[i]))
            return 1;
    for (size_t i = 0; i < sizeof no / sizeof no[0]; i++)
        if (!strcasecmp(v, no[i]))
            return 0;
    return -2;
}

/* An unknown value is stored as unknown (NULL), with a warning naming it. */
static int flag_of(parse_state *ps, int col)
{
    const char *v = col >= 0 && (size_t)col < ps->nfields && ps->fields[col][0] ? ps->fields[col] : NULL;
    int f = parse_flag(v);
    if (f == -2) {
        pg_err_warn(ps->err, "%s:%zu: column '%s': expected fingers_incl or fingers_excl, got '%.80s'; "
                    "stored as unknown", ps->name, ps->line, ps->header[col], v);
        f = -1;
    }
    return f;
}

static void clear_fields(parse_state *ps)
{
    for (size_t i = 0; i < ps->nfields; i++)
        free(ps->fields[i]);
    ps->nfields = 0;
}

static void on_record(int c, void *ctx)
{
    (void)c;
    parse_state *ps = ctx;
    if (ps->failed) {
        clear_fields(ps);
        return;
    }
    /* A blank line is one empty field: skip it. */
    if (ps->nfields == 0 || (ps->nfields == 1 && ps->fields[0][0] == '\0')) {
        clear_fields(ps);
        return;
    }
    if (!ps->header) {
        ps->header = malloc(ps->nfields * sizeof *ps->header);
        if (!ps->header) {
            ps->failed = pg_err_fail(ps->err, "%s: out of memory", ps->name);
            return;
        }
        memcpy(ps->header, ps->fields, ps->nfields * sizeof *ps->header);
        ps->nheader = ps->nfields;
        ps->nfields = 0;
        classify_header(ps);
        return;
    }
    if (ps->nfields > ps->nheader) {
        ps->failed = pg_err_fail(ps->err, "%s:%zu: expected at most %zu fields (as in the header), got %zu",
                             ps->name, ps->line, ps->nheader, ps->nfields);
        clear_fields(ps);
        return;
    }
    const char *sess = (size_t)ps->col_session < ps->nfields ? ps->fields[ps->col_session] : "";
    if (!*sess) {
        ps->failed = pg_err_fail(ps->err, "%s:%zu: expected a session name in column '%s'", ps->name,
                             ps->line, ps->header[ps->col_session]);
        clear_fields(ps);
        return;
    }
    for (size_t i = 0; i < ps->m->nrows; i++)
        if (!strcmp(ps->m->rows[i].session, sess)) {
            ps->failed = pg_err_fail(ps->err, "%s:%zu: session '%s' listed twice (first on line %zu)",
                                 ps->name, ps->line, sess, ps->m->rows[i].line);
            clear_fields(ps);
            return;
        }
    pg_meta_row *nr = realloc(ps->m->rows, (ps->m->nrows + 1) * sizeof *nr);
    if (!nr) {
        ps->failed = pg_err_fail(ps->err, "%s: out of memory", ps->name);
        clear_fields(ps);
        return;
    }
    ps->m->rows = nr;
    pg_meta_row *r = &nr[ps->m->nrows++];
    memset(r, 0, sizeof *r);
    r->line = ps->line;
    r->session = strdup(sess);
#define FIELD(col) ((col) >= 0 && (size_t)(col) < ps->nfields && ps->fields[col][0] ? ps->fields[col] : NULL)
    r->main_speaker = dup_or_null(FIELD(ps->col_main_id));
    r->interloc_speaker = dup_or_null(FIELD(ps->col_int_id));
    r->main_fingers = flag_of(ps, ps->col_main_fingers);
    r->interloc_fingers = flag_of(ps, ps->col_int_fingers);
#undef FIELD
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_object(&j);
    for (size_t i = 0; i < ps->nfields; i++) {
        int ic = (int)i;
        if (ic == ps->col_session || ic == ps->col_main_id || ic == ps->col_int_id ||
            ic == ps->col_main_fingers || ic == ps->col_int_fingers)
            continue;
        pg_json_kv_str(&j, ps->header[i], ps->fields[i]);
    }
    pg_json_end_object(&j);
    if (pg_json_finish(&j, ps->err) != 0 || !r->session) {
        pg_json_free(&j);
        ps->failed = pg_err_fail(ps->err, "%s: out of memory", ps->name);
    } else {
        r->extra_json = j.buf;
    }
    clear_fields(ps);
}

int pg_metadata_parse(pg_metadata *m, const char *text, size_t len, const char *name, pg_err *err)
{
    m->rows = NULL;
    m->nrows = 0;
    parse_state ps;
    memset(&ps, 0, sizeof ps);
    ps.name = name;
    ps.m = m;
    ps.err = err;
    if (memchr(text, '\0', len))
        return pg_err_fail(err, "%s: binary data (NUL byte), expected CSV text", name);
    struct csv_parser p;
    if (csv_init(&p, CSV_APPEND_NULL) != 0)
        return pg_err_fail(err, "%s: cannot initialise the CSV parser", name);
    /* Feed line by line so records know their line number. */
    size_t pos = 0, line = 1;
    ps.line = 1;
    while (pos < len && !ps.failed) {
        const char *nl = memchr(text + pos, '\n', len - pos);
        size_t n = nl ? (size_t)(nl - (text + pos)) + 1 : len - pos;
        if (p.status == 0 && p.pstate == 0)
            ps.line = line; /* a record starts here (not inside a quoted field) */
        if (csv_parse(&p, text + pos, n, on_field, on_record, &ps) != n) {
            ps.failed = pg_err_fail(err, "%s:%zu: malformed CSV: %s", name, line,
                                csv_strerror(csv_error(&p)));
            break;
        }
        pos += n;
        line++;
    }
    /* A quote still open at the end (libcsv: field begun (2), quoted) would
     * swallow the rest of the file into one field; pandas refuses it too. */
    if (!ps.failed && p.pstate == 2 && p.quoted)
        ps.failed = pg_err_fail(err, "%s:%zu: a quoted field runs to the end of the file (a '\"' "
                            "without its closing quote?)", name, ps.line);
    if (!ps.failed)
        csv_fini(&p, on_field, on_record, &ps);
    csv_free(&p);
    clear_fields(&ps);
    for (size_t i = 0; i < ps.nheader; i++)
        free(ps.header[i]);
    free(ps.header);
    if (!ps.failed && !ps.nheader) {
        pg_metadata_free(m);
        return pg_err_fail(err, "%s:1: expected a header row", name);
    }
    if (ps.failed) {
        pg_metadata_free(m);
        return -1;
    }
    return 0;
}

int pg_metadata_read(pg_metadata *m, const char *path, pg_err *err)
{
    pg_file f;
    m->rows = NULL;
    m->nrows = 0;
    if (pg_file_read(&f, path, 64u << 20, err) != 0)
        return -1;
    int rc = pg_metadata_parse(m, f.data, f.size, path, err);
    pg_file_free(&f);
    return rc;
}

void pg_metadata_free(pg_metadata *m)
{
    if (!m)
        return;
    for (size_t i = 0; i < m->nrows; i++) {
        free(m->rows[i].session);
        free(m->rows[i].main_speaker);
        free(m->rows[i].interloc_speaker);
        free(m->rows[i].extra_json);
    }
    free(m->rows);
    m->rows = NULL;
    m->nrows = 0;
}
