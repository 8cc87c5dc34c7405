/* pg_tsv: see pg_tsv.h. libcsv does the field splitting and quoting; this
 * file feeds it one physical line at a time so every row knows its line. */
#include "text/pg_tsv.h"
#include "util/pg_file.h"

#include <csv.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* pandas 1.5 STR_NA_VALUES ("None" joined the list only in pandas 2.0). */
static const char *const na_values[] = {
    "", "#N/A", "#N/A N/A", "#NA", "-1.#IND", "-1.#QNAN", "-NaN", "-nan", "1.#IND",
    "1.#QNAN", "<NA>", "N/A", "NA", "NULL", "NaN", "n/a", "nan", "null",
};

int pg_tsv_is_na(const char *field)
{
    for (size_t i = 0; i < sizeof na_values / sizeof na_values[0]; i++)
        if (strcmp(field, na_values[i]) == 0)
            return 1;
    return 0;
}

#define MAX_FIELDS 3

typedef struct parse_ctx {
    const char *name;
    pg_err *err;
    int failed;
    size_t line;          /* physical line being fed */
    size_t row_line;      /* line where the current row started */
    size_t nfields;       /* fields seen in the current row */
    char *field[MAX_FIELDS];
    pg_tsv *t;
    size_t cap;
} parse_ctx;

static void clear_fields(parse_ctx *c)
{
    for (size_t i = 0; i < MAX_FIELDS; i++) {
        free(c->field[i]);
        c->field[i] = NULL;
    }
    c->nfields = 0;
}

static void on_field(void *data, size_t len, void *vctx)
{
    parse_ctx *c = vctx;
    if (c->failed)
        return;
    if (c->nfields == 0)
        c->row_line = c->line;
    if (c->nfields < MAX_FIELDS) {
        char *s = malloc(len + 1);
        if (!s) {
            c->failed = 1;
            pg_err_fail(c->err, "%s:%zu: out of memory", c->name, c->line);
            return;
        }
        if (len)
            memcpy(s, data, len);
        s[len] = '\0';
        c->field[c->nfields] = s;
    }
    c->nfields++;
}

static int all_spaces(const char *s)
{
    for (; *s; s++)
        if (*s != ' ')
            return 0;
    return 1;
}

/* A time field: a decimal number as pandas' float parser takes it (spaces
 * around it allowed), finite and non-negative. */
static int parse_time(parse_ctx *c, const char *f, const char *what, double *out)
{
    const char *p = f;
    while (*p == ' ')
        p++;
    if (*p == '\0')
        return pg_err_fail(c->err, "%s:%zu: missing %s time (expected start<TAB>end<TAB>word)",
                       c->name, c->row_line, what);
    const char *q = p;
    if (*q == '+' || *q == '-')
        q++;
    if (!((*q >= '0' && *q <= '9') || (*q == '.' && q[1] >= '0' && q[1] <= '9'))) {
        if (!strncasecmp(q, "nan", 3) || !strncasecmp(q, "inf", 3))
            return pg_err_fail(c->err, "%s:%zu: %s time '%.40s' is not a finite number of seconds",
                           c->name, c->row_line, what, f);
        return pg_err_fail(c->err, "%s:%zu: expected the %s time in seconds (a number), found '%.40s'",
                       c->name, c->row_line, what, f);
    }
    if (q[0] == '0' && (q[1] == 'x' || q[1] == 'X'))
        return pg_err_fail(c->err, "%s:%zu: expected the %s time in seconds (a decimal number), found '%.40s'",
                       c->name, c->row_line, what, f);
    char *end;
    double v = strtod(p, &end);
    while (*end == ' ')
        end++;
    if (*end != '\0')
        return pg_err_fail(c->err, "%s:%zu: expected the %s time in seconds (a number), found '%.40s'",
                       c->name, c->row_line, what, f);
    if (!isfinite(v))
        return pg_err_fail(c->err, "%s:%zu: %s time '%.40s' is not a finite number of seconds",
                       c->name, c->row_line, what, f);
    if (v < 0)
        return pg_err_fail(c->err, "%s:%zu: %s time %g is negative, expected seconds >= 0", c->name,
                       c->row_line, what, v);
    if (v > PG_TSV_MAX_SECONDS)
        return pg_err_fail(c->err, "%s:%zu: %s time %g s is beyond %g s (a day): expected seconds "
                       "within a recording", c->name, c->row_line, what, v, PG_TSV_MAX_SECONDS);
    *out = v;
    return 0;
}

static void on_row(int term, void *vctx)
{
    (void)term;
    parse_ctx *c = vctx;
    if (c->failed)
        return;
    /* pandas skips lines of spaces only (libcsv already skips empty ones). */
    if (c->nfields == 1 && all_spaces(c->field[0])) {
        clear_fields(c);
        return;
    }
    if (c->nfields > MAX_FIELDS) {
        c->failed = 1;
        pg_err_fail(c->err, "%s:%zu: %zu tab-separated fields, expected 3 (start<TAB>end<TAB>word)",
                c->name, c->row_line, c->nfields);
        return;
    }
    if (c->nfields < 2) {
        c->failed = 1;
        pg_err_fail(c->err, "%s:%zu: missing end time and word (expected start<TAB>end<TAB>word)",
                c->name, c->row_line);
        return;
    }
    pg_tsv_row r = {0};
    r.line = c->row_line;
    if (parse_time(c, c->field[0], "start", &r.start) || parse_time(c, c->field[1], "end", &r.end)) {
        c->failed = 1;
        return;
    }
    if (r.end < r.start) {
        c->failed = 1;
        pg_err_fail(c->err, "%s:%zu: end time %g is before start time %g", c->name, c->row_line, r.end,
                r.start);
        return;
    }
    /* A two-field line has no word: pandas fills NaN. */
    if (c->nfields == 2) {
        r.word = calloc(1, 1);
        if (!r.word) {
            c->failed = 1;
            pg_err_fail(c->err, "%s:%zu: out of memory", c->name, c->row_line);
            return;
        }
        r.missing = 1;
    } else {
        if (strpbrk(c->field[2], "\r\n")) {
            c->failed = 1;
            pg_err_fail(c->err, "%s:%zu: a quoted word runs past the end of its line (a '\"' "
                    "without its closing quote?)", c->name, c->row_line);
            return;
        }
        r.word = c->field[2];
        c->field[2] = NULL;
        r.missing = pg_tsv_is_na(r.word);
    }
    if (c->t->n == c->cap) {
        size_t ncap = c->cap ? c->cap * 2 : 256;
        pg_tsv_row *nr = realloc(c->t->rows, ncap * sizeof *nr);
        if (!nr) {
            free(r.word);
            c->failed = 1;
            pg_err_fail(c->err, "%s:%zu: out of memory", c->name, c->row_line);
            return;
        }
        c->t->rows = nr;
        c->cap = ncap;
    }
    c->t->rows[c->t->n++] = r;
    clear_fields(c);
}

static int no_space(unsigned char ch)
{
    (void)ch;
    return 0; /* keep spaces: pandas does not strip them from words */
}

/* Length of a valid UTF-8 sequence at p (n bytes left), or 0 if invalid. */
static size_t utf8_len(const unsigned char *p, size_t n)
{
    unsigned char b = p[0];
    if (b < 0x80)
        return 1;
    size_t len;
    uint32_t cp;
    if (b >= 0xC2 && b <= 0xDF) { len = 2; cp = b & 0x1F; }
    else if (b >= 0xE0 && b <= 0xEF) { len = 3; cp = b & 0x0F; }
    else if (b >= 0xF0 && b <= 0xF4) { len = 4; cp = b & 0x07; }
    else return 0;
    if (len > n)
        return 0;
    for (size_t i = 1; i < len; i++) {
        if ((p[i] & 0xC0) != 0x80)
            return 0;
        cp = (cp << 6) | (p[i] & 0x3F);
    }
    if ((len == 3 && cp < 0x800) || (len == 4 && (cp < 0x10000 || cp > 0x10FFFF)) ||
        (cp >= 0xD800 && cp <= 0xDFFF))
        return 0;
    return len;
}

/* Text check before parsing: no NUL bytes, valid UTF-8 (pandas decodes
 * UTF-8 strictly), so binary garbage is named with its line. */
static int check_text(const unsigned char *b, size_t len, const char *name, pg_err *err)
{
    size_t line = 1;
    for (size_t i = 0; i < len;) {
        if (b[i] == '\n') {
            line++;
            i++;
            continue;
        }
        if (b[i] == 0)
            return pg_err_fail(err, "%s:%zu: NUL byte at offset %zu: expected a text transcript, found binary data",
                           name, line, i);
        size_t l = utf8_len(b + i, len - i);
        if (l == 0)
            return pg_err_fail(err, "%s:%zu: invalid UTF-8 byte 0x%02x at offset %zu: expected a UTF-8 text transcript",
                           name, line, b[i], i);
        i += l;
    }
    return 0;
}

int pg_tsv_parse(pg_tsv *t, const char *buf, size_t len, const char *name, pg_err *err)
{
    t->n = 0;
    t->rows = NULL;
    const unsigned char *b = (const unsigned char *)buf;
    if (len >= 3 && b[0] == 0xEF && b[1] == 0xBB && b[2] == 0xBF) {
        b += 3; /* pandas drops a UTF-8 byte-order mark */
        len -= 3;
    }
    if (check_text(b, len, name, err))
        return -1;

    struct csv_parser p;
    if (csv_init(&p, CSV_APPEND_NULL) != 0)
        return pg_err_fail(err, "%s: cannot initialise the TSV parser", name);
    csv_set_delim(&p, CSV_TAB);
    csv_set_space_func(&p, no_space);

    parse_ctx c = {0};
    c.name = name;
    c.err = err;
    c.t = t;
    c.line = 1;
    size_t pos = 0;
    while (pos < len && !c.failed) {
        const unsigned char *nl = memchr(b + pos, '\n', len - pos);
        size_t chunk = nl ? (size_t)(nl - (b + pos)) + 1 : len - pos;
        if (csv_parse(&p, b + pos, chunk, on_field, on_row, &c) != chunk && !c.failed) {
            c.failed = 1;
            pg_err_fail(err, "%s:%zu: %s", name, c.line, csv_strerror(csv_error(&p)));
        }
        pos += chunk;
        c.line++;
    }
    if (!c.failed) {
        c.line = c.line > 1 ? c.line - 1 : 1;
        if (csv_fini(&p, on_field, on_row, &c) != 0 && !c.failed) {
            c.failed = 1;
            pg_err_fail(err, "%s:%zu: %s", name, c.line, csv_strerror(csv_error(&p)));
        }
    }
    csv_free(&p);
    clear_fields(&c);
    if (c.failed) {
        pg_tsv_free(t);
        return -1;
    }
    return 0;
}

int pg_tsv_read(pg_tsv *t, const char *path, pg_err *err)
{
    t->n = 0;
    t->rows = NULL;
    pg_file f;
    if (pg_file_read(&f, path, PG_TSV_MAX_BYTES, err))
        return -1;
    int rc = pg_tsv_parse(t, f.data, f.size, path, err);
    pg_file_free(&f);
    return rc;
}

void pg_tsv_free(pg_tsv *t)
{
    if (!t)
        return;
    for (size_t i = 0; i < t->n; i++)
        free(t->rows[i].word);
    free(t->rows);
    t->rows = NULL;
    t->n = 0;
}
