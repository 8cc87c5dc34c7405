/* pg_json: see pg_json.h. */
#include "util/pg_json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void pg_json_init(pg_json *j) { memset(j, 0, sizeof *j); }

void pg_json_free(pg_json *j)
{
    free(j->buf);
    memset(j, 0, sizeof *j);
}

static void put(pg_json *j, const char *s, size_t n)
{
    if (j->oom)
        return;
    if (j->len + n + 1 > j->cap) {
        size_t cap = j->cap ? j->cap : 64;
        while (cap < j->len + n + 1)
            cap *= 2;
        char *b = realloc(j->buf, cap);
        if (!b) {
            j->oom = 1;
            return;
        }
        j->buf = b;
        j->cap = cap;
    }
    memcpy(j->buf + j->len, s, n);
    j->len += n;
    j->buf[j->len] = '\0';
}

static void puts_(pg_json *j, const char *s) { put(j, s, strlen(s)); }

static void sep(pg_json *j)
{
    if (j->need_comma)
        put(j, ",", 1);
    j->need_comma = 1;
}

void pg_json_begin_object(pg_json *j) { sep(j); put(j, "{", 1); j->need_comma = 0; }
void pg_json_end_object(pg_json *j) { put(j, "}", 1); j->need_comma = 1; }
void pg_json_begin_array(pg_json *j) { sep(j); put(j, "[", 1); j->need_comma = 0; }
void pg_json_end_array(pg_json *j) { put(j, "]", 1); j->need_comma = 1; }

static void quoted(pg_json *j, const char *s)
{
    put(j, "\"", 1);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        char esc[8];
        switch (*p) {
        case '"': puts_(j, "\\\""); break;
        case '\\': puts_(j, "\\\\"); break;
        case '\n': puts_(j, "\\n"); break;
        case '\r': puts_(j, "\\r"); break;
        case '\t': puts_(j, "\\t"); break;
        default:
            if (*p < 0x20) {
                snprintf(esc, sizeof esc, "\\u%04x", *p);
                puts_(j, esc);
            } else {
                put(j, (const char *)p, 1);
            }
        }
    }
    put(j, "\"", 1);
}

void pg_json_key(pg_json *j, const char *key)
{
    sep(j);
    quoted(j, key);
    put(j, ":", 1);
    j->need_comma = 0;
}

void pg_json_str(pg_json *j, const char *s) { sep(j); quoted(j, s ? s : ""); }

void pg_json_num(pg_json *j, double v)
{
    char b[40];
    sep(j);
    if (!isfinite(v))
        snprintf(b, sizeof b, "null");
    else if (v == floor(v) && fabs(v) < 1e15)
        snprintf(b, sizeof b, "%.0f", v);
    else
        snprintf(b, sizeof b, "%.17g", v);
    puts_(j, b);
}

void pg_json_int(pg_json *j, long long v)
{
    char b[32];
    sep(j);
    snprintf(b, sizeof b, "%lld", v);
    puts_(j, b);
}

void pg_json_bool(pg_json *j, int v) { sep(j); puts_(j, v ? "true" : "false"); }
void pg_json_kv_str(pg_json *j, const char *k, const char *s) { pg_json_key(j, k); pg_json_str(j, s); }
void pg_json_kv_num(pg_json *j, const char *k, double v) { pg_json_key(j, k); pg_json_num(j, v); }
void pg_json_kv_int(pg_json *j, const char *k, long long v) { pg_json_key(j, k); pg_json_int(j, v); }

int pg_json_finish(pg_json *j, pg_err *err)
{
    if (j->oom)
        return pg_err_fail(err, "out of memory building JSON");
    if (!j->buf)
        put(j, "", 0);
    if (j->oom || !j->buf)
        return pg_err_fail(err, "out of memory building JSON");
    return 0;
}

int pg_json_from_labels(const pg_mat_labels *l, char **out, pg_err *err)
{
    pg_json j;
    pg_json_init(&j);
    pg_json_begin_array(&j);
    for (size_t i = 0; i < l->n; i++)
        pg_json_str(&j, l->names[i]);
    pg_json_end_array(&j);
    if (pg_json_finish(&j, err) != 0) {
        pg_json_free(&j);
        return -1;
    }
    *out = j.buf;
    return 0;
}

/* Reads one JSON string starting at *pp (which points at the opening quote)
 * into out (cap bytes); advances *pp past the closing quote. */
static int read_string(const char **pp, char *out, size_t cap)
{
    const char *p = *pp;
    if (*p != '"')
        return -1;
    p++;
    size_t n = 0;
    while (*p && *p != '"') {
        char c = *p++;
        if (c == '\\') {
            char e = *p++;
            switch (e) {
            case 'n': c = '\n'; break;
            case 't': c = '\t'; break;
            case 'r': c = '\r'; break;
            case 'b': c = '\b'; break;
            case 'f': c = '\f'; break;
            case 'u': {
                unsigned v = 0;
                for (int k = 0; k < 4; k++) {
                    char h = *p++;
                    v <<= 4;
                    if (h >= '0' && h <= '9') v |= (unsigned)(h - '0');
                    else if (h >= 'a' && h <= 'f') v |= (unsigned)(h - 'a' + 10);
                    else if (h >= 'A' && h <= 'F') v |= (unsigned)(h - 'A' + 10);
                    else return -1;
                }
                c = v < 0x80 ? (char)v : '?'; /* labels are ASCII in practice */
                break;
            }
            case '\0': return -1;
            default: c = e;
            }
        }
        if (n + 1 < cap)
            out[n++] = c;
    }
    if (*p != '"')
        return -1;
    if (cap)
        out[n] = '\0';
    *pp = p + 1;
    return 0;
}

int pg_json_to_labels(const char *text, pg_mat_labels *l, pg_err *err)
{
    l->n = 0;
    l->names = NULL;
    const char *p = text;
    while (*p == ' ')
        p++;
    if (*p != '[')
        return pg_err_fail(err, "labels: expected a JSON array");
    /* Count strings first: the number of top-level quotes / 2 bounds it. */
    size_t count = 0;
    for (const char *q = p; *q; q++)
        if (*q == '"' && (q == p || q[-1] != '\\'))
            count++;
    if (pg_mat_labels_init(l, count / 2 + 1, err) != 0)
        return -1;
    size_t n = 0;
    p++;
    char buf[512];
    for (;;) {
        while (*p == ' ' || *p == ',' || *p == '\n')
            p++;
        if (*p == ']')
            break;
        if (read_string(&p, buf, sizeof buf) != 0 || n >= l->n) {
            pg_mat_labels_free(l);
            return pg_err_fail(err, "labels: malformed JSON array of strings");
        }
        l->names[n] = strdup(buf);
        if (!l->names[n]) {
            pg_mat_labels_free(l);
            return pg_err_fail(err, "out of memory");
        }
        n++;
    }
    l->n = n;
    return 0;
}

int pg_json_get(const char *text, const char *key, char *out, size_t cap)
{
    size_t kl = strlen(key);
    const char *p = text;
    int depth = 0;
    while (*p) {
        if (*p == '{' || *p == '[') { depth++; p++; continue; }
        if (*p == '}' || *p == ']') { depth--; p++; continue; }
        if (*p == '"') {
            const char *start = p + 1;
            char tmp[256];
            if (read_string(&p, tmp, sizeof tmp) != 0)
                return -1;
            if (depth == 1 && (size_t)(p - start - 1) == kl && memcmp(start, key, kl) == 0) {
                while (*p == ' ')
                    p++;
                if (*p != ':')
                    continue;
                p++;
                while (*p == ' ')
                    p++;
                if (*p == '"')
                    return read_string(&p, out, cap) == 0 ? 0 : -1;
                size_t n = 0;
                while (*p && *p != ',' && *p != '}' && n + 1 < cap)
                    out[n++] = *p++;
                out[n] = '\0';
                return 0;
            }
            continue;
        }
        p++;
    }
    return 1;
}
