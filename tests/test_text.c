/* Text features: transcript reading, tokens, word vectors, GloVe frame
 * alignment and phrases, against the reference fixtures (parity-ref) and
 * one test per error message. */
#include "store/pg_store_sql.h"
#include "check.h"
#include "util/pg_file.h"
#include "text/pg_glove_align.h"
#include "util/pg_json.h"
#include "util/pg_npy.h"
#include "text/pg_phrase.h"
#include "text/pg_token.h"
#include "text/pg_tsv.h"
#include "text/pg_vocab.h"
#include "store/pg_vocab_store.h"

#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int parse_str(pg_tsv *t, const char *text, pg_err *e)
{
    return pg_tsv_parse(t, text, strlen(text), "t.tsv", e);
}

/* The JSON array of strings after "key": in summary.json. */
static int summary_strings(const char *key, pg_mat_labels *out)
{
    pg_err e;
    pg_file f;
    if (pg_file_read(&f, check_data("parity-ref/summary.json"), 1 << 24, &e))
        return -1;
    char pat[64];
    snprintf(pat, sizeof pat, "\"%s\"", key);
    const char *p = strstr(f.data, pat);
    const char *b = p ? strchr(p, '[') : NULL;
    int rc = b ? pg_json_to_labels(b, out, &e) : -1;
    pg_file_free(&f);
    return rc;
}

static void test_tokens(void)
{
    static const char *const cases[][2] = {
        {"Yeah,", "yeah"},   {"um.", "um"},     {"don't", "don"},       {"it's", "it"},
        {"It's.", "it"},     {"And", "and"},    {"I'm", "i"},        {"you're", "you're"},
        {"'s", "'s"},        {"a's", "a"},    {"it is", "it is"},    {"?", ""},
        {"..", "."},         {"Hello!", "hello"}, {"wait;", "wait"},   {"x:", "x"},
        {"O'Neil", "o'neil"}, {"rock'n'roll", "rock'n'roll"}, {"dogs'", "dogs'"},
        {"ÉCOLE", "école"},  {"Straße", "straße"}, {"İ", "i\xcc\x87"}, {"ΟΔΟΣ", "οδο\xcf\x82"},
        {"ΣΑ", "\xcf\x83α"},        {"naïve.", "naïve"}, {"l'é", "l"},        {"nan", "nan"},
        {"Ǆ", "ǆ"},          {"ΑΣ.", "α\xcf\x82"}, {"ΑΣ'ΑΒ", "α\xcf\x83'αβ"}, {"1Σ", "1\xcf\x83"},
    };
    pg_err e;
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char *t = pg_token_new(cases[i][0], strlen(cases[i][0]), &e);
        CHECK_MSG(t && strcmp(t, cases[i][1]) == 0, "token('%s') = '%s', want '%s'", cases[i][0],
                  t ? t : "(null)", cases[i][1]);
        free(t);
    }
    CHECK(pg_token_lower_cp('Q') == 'q');
    CHECK(pg_token_lower_cp(0x0178) == 0x00FF); /* Ÿ -> ÿ */
    CHECK(pg_token_lower_cp(0x1E9E) == 0x00DF); /* ẞ -> ß */
    CHECK(pg_token_lower_cp(0x2C2F) == 0x2C5F); /* Glagolitic, new in Unicode 14 */
    CHECK(pg_token_lower_cp(0x0131) == 0x0131); /* dotless i has no lowercase mapping */
    CHECK(pg_token_lower_cp(0x10400) == 0x10428); /* Deseret */
    /* An invalid byte passes through unchanged. */
    char *t = pg_token_new("A\xff", 2, &e);
    CHECK(t && strcmp(t, "a\xff") == 0);
    free(t);
}

static void test_parity(void)
{
    pg_err e = {0};
    pg_tsv t;
    CHECK(pg_tsv_read(&t, check_data("parity-inputs/parity_clip.tsv"), &e) == 0);
    CHECK(t.n == 34);
    pg_mat_labels words = {0}, tokens = {0};
    CHECK(summary_strings("words_as_read_by_pandas", &words) == 0);
    CHECK(summary_strings("tokens", &tokens) == 0);
    CHECK(words.n == t.n && tokens.n == t.n);
    int words_ok = words.n == t.n;
    for (size_t i = 0; words_ok && i < t.n; i++)
        if (strcmp(words.names[i], t.rows[i].word) != 0 || t.rows[i].missing)
            words_ok = 0;
    CHECK(words_ok);

    pg_vocab v;
    CHECK(pg_vocab_load(&v, check_data("parity-inputs/glove50.txt"), 0, &e) == 0);
    CHECK(v.dim == 50 && v.n == 50 && v.duplicates == 0);
    CHECK(pg_vocab_find(&v, "the", 3) == 0 && v.index[0] == 2);

    pg_glove g;
    CHECK(pg_glove_align(&t, &v, 30.0, "parity_clip.tsv", &g, &e) == 0);
    int tok_ok = tokens.n == g.n;
    for (size_t i = 0; tok_ok && i < g.n; i++)
        if (strcmp(tokens.names[i], g.rows[i].token) != 0)
            tok_ok = 0;
    CHECK_MSG(tok_ok, "tokens differ from summary.json info.glove.tokens");

    pg_npy rows, ref;
    CHECK(pg_npy_read(&rows, check_data("parity-ref/glove_rows_CHECK.npy"), &e) == 0);
    CHECK(rows.rows == g.n && rows.cols == 3);
    int rows_ok = rows.rows == g.n;
    for (size_t i = 0; rows_ok && i < g.n; i++)
        if (rows.data[i * 3] != (double)g.rows[i].start_frame ||
            rows.data[i * 3 + 1] != (double)g.rows[i].end_frame ||
            rows.data[i * 3 + 2] != (double)g.rows[i].vocab_idx)
            rows_ok = 0;
    CHECK_MSG(rows_ok, "per-row start/end frame and vocabulary index differ from glove_rows_CHECK");
    CHECK(g.past_end == 0);

    CHECK(pg_npy_read(&ref, check_data("parity-ref/glove.npy"), &e) == 0);
    CHECK(ref.rows == 597 && ref.cols == 50);
    CHECK(g.frames.rows == ref.rows && g.frames.cols == ref.cols);
    if (g.frames.rows == ref.rows && g.frames.cols == ref.cols) {
        /* float32 storage: every value is exactly the float nearest the
         * reference's float64 (so |diff| <= 2^-24 |ref|). */
        size_t bad = 0, n = ref.rows * ref.cols;
        double maxd = 0;
        for (size_t i = 0; i < n; i++) {
            if (g.frames.data[i] != (float)ref.data[i])
                bad++;
            double d = fabs((double)g.frames.data[i] - ref.data[i]);
            if (d > maxd)
                maxd = d;
        }
        CHECK_MSG(bad == 0, "%zu of %zu GloVe values differ from (float)glove.npy", bad, n);
        CHECK(maxd <= 3e-7);
        /* Padding, unknown and a word row. */
        CHECK(g.frames.data[50 * 50] == 0.0f);      /* frame 50: gap -> padding */
        CHECK(g.frames.data[5 * 50 + 7] == 1.0f);   /* frame 5: 'crystal' unknown */
        CHECK(g.frames.data[0] == 0.418f);          /* frame 0: 'the' */
    }
    pg_npy_free(&ref);
    pg_npy_free(&rows);

    pg_phrase *ph;
    size_t nph;
    CHECK(pg_phrases(&t, PG_PHRASE_PAUSE, &ph, &nph, &e) == 0);
    pg_npy pb;
    CHECK(pg_npy_read(&pb, check_data("parity-ref/phrase_borders.npy"), &e) == 0);
    CHECK(pb.rows == nph && pb.cols == 2);
    int ph_ok = pb.rows == nph;
    for (size_t i = 0; ph_ok && i < nph; i++)
        if (pb.data[2 * i] != ph[i].start_s || pb.data[2 * i + 1] != ph[i].end_s)
            ph_ok = 0;
    CHECK_MSG(ph_ok, "phrases differ from phrase_borders.npy");
    CHECK(nph == 6 && ph[1].first_row == 7 && ph[1].last_row == 29);
    pg_npy_free(&pb);
    free(ph);

    pg_glove_align_free(&g);
    pg_vocab_free(&v);
    pg_mat_labels_free(&words);
    pg_mat_labels_free(&tokens);
    pg_tsv_free(&t);
}

static void test_tsv_forms(void)
{
    pg_err e = {0};
    pg_tsv t;
    /* Empty file: zero rows, zero frames, no phrases. */
    CHECK(parse_str(&t, "", &e) == 0 && t.n == 0);
    pg_vocab v;
    CHECK(pg_vocab_load(&v, check_data("parity-inputs/glove50.txt"), 0, &e) == 0);
    pg_glove g;
    CHECK(pg_glove_align(&t, &v, 30, "t.tsv", &g, &e) == 0);
    CHECK(g.frames.rows == 0 && g.n == 0);
    pg_glove_align_free(&g);
    pg_phrase *ph;
    size_t nph;
    CHECK(pg_phrases(&t, 0.5, &ph, &nph, &e) == 0 && nph == 0 && ph == NULL);
    pg_tsv_free(&t);

    /* Blank and space-only lines skipped, CRLF, BOM, no final newline,
     * several words, inner and outer spaces kept, quoted field. */
    CHECK(parse_str(&t, "\xef\xbb\xbf" "0\t0.5\tit is\r\n\n   \n0.5\t1.25\t Yeah,\r\n"
                        "1.3\t2\t\"quoted\ttab\"\n 2.5 \t 3 \tend.", &e) == 0);
    CHECK(t.n == 4);
    if (t.n == 4) {
        CHECK(strcmp(t.rows[0].word, "it is") == 0 && t.rows[0].line == 1);
        CHECK(strcmp(t.rows[1].word, " Yeah,") == 0 && t.rows[1].line == 4);
        CHECK(t.rows[1].start == 0.5 && t.rows[1].end == 1.25);
        CHECK(strcmp(t.rows[2].word, "quoted\ttab") == 0);
        CHECK(t.rows[3].start == 2.5 && t.rows[3].end == 3.0 && t.rows[3].line == 6);
    }
    pg_tsv_free(&t);

    /* Words pandas reads as missing become token "nan". */
    CHECK(parse_str(&t, "0\t1\tNA\n1\t2\tnull\n2\t3\tnan\n3\t4\t\n4\t5\n5\t6\tNone\n6\t7\tN/A\n",
                    &e) == 0);
    CHECK(t.n == 7);
    if (t.n == 7) {
        CHECK(t.rows[0].missing && t.rows[1].missing && t.rows[2].missing && t.rows[3].missing);
        CHECK(t.rows[4].missing && !t.rows[5].missing && t.rows[6].missing);
        char **tk;
        CHECK(pg_glove_align_tokens(&t, &tk, &e) == 0);
        CHECK(strcmp(tk[0], "nan") == 0 && strcmp(tk[3], "nan") == 0 && strcmp(tk[4], "nan") == 0);
        CHECK(strcmp(tk[5], "none") == 0);
        pg_glove_align_tokens_free(tk, t.n);
    }
    pg_tsv_free(&t);
    CHECK(pg_tsv_is_na("NaN") && pg_tsv_is_na("") && !pg_tsv_is_na("na") && !pg_tsv_is_na(" NA"));

    /* Tokens with apostrophes and punctuation look up the right words. */
    CHECK(parse_str(&t, "0\t0.1\tThe,\n0.1\t0.2\tit's\n0.2\t0.3\tWas.\n0.3\t0.4\t's\n", &e) == 0);
    CHECK(pg_glove_align(&t, &v, 30, "t.tsv", &g, &e) == 0);
    CHECK(g.n == 4 && g.rows[0].vocab_idx == 2);       /* the */
    CHECK(g.rows[1].vocab_idx == (int64_t)v.index[pg_vocab_find(&v, "it", 2)]);
    CHECK(g.rows[2].vocab_idx == (int64_t)v.index[pg_vocab_find(&v, "was", 3)]);
    CHECK(g.rows[3].vocab_idx == (int64_t)v.index[pg_vocab_find(&v, "'s", 2)]);
    CHECK(g.known == 4);
    pg_glove_align_free(&g);
    pg_tsv_free(&t);
    pg_vocab_free(&v);
}

static void test_tsv_errors(void)
{
    static const char *const cases[][2] = {
        {"0\t1\tok\nabc\t2\tx\n", "t.tsv:2: expected the start time in seconds (a number), found 'abc'"},
        {"0\tx1\tok\n", "t.tsv:1: expected the end time in seconds (a number), found 'x1'"},
        {"0\t1\tok\n\n5\n", "t.tsv:3: missing end time and word"},
        {"0\t\tword\n", "t.tsv:1: missing end time"},
        {"\t1\tword\n", "t.tsv:1: missing start time"},
        {"2\t1\tword\n", "t.tsv:1: end time 1 is before start time 2"},
        {"nan\t1\tword\n", "t.tsv:1: start time 'nan' is not a finite number of seconds"},
        {"0\tinf\tword\n", "t.tsv:1: end time 'inf' is not a finite number of seconds"},
        {"0\t1e999\tword\n", "t.tsv:1: end time '1e999' is not a finite number of seconds"},
        {"-1\t1\tword\n", "t.tsv:1: start time -1 is negative"},
        {"0x1\t2\tword\n", "t.tsv:1: expected the start time in seconds (a decimal number)"},
        {"0\t1\tone\ttwo\n", "t.tsv:1: 4 tab-separated fields, expected 3"},
        {"0\t1\tok\n1\t2\tb\x00" "ad\n", "t.tsv:2: NUL byte"},
        {"0\t1\tok\n\n1\t2\t\xc3\x28\n", "t.tsv:3: invalid UTF-8 byte 0xc3"},
        {"1,5\t2\tx\n", "t.tsv:1: expected the start time in seconds (a number), found '1,5'"},
        {"0\t1e6\tx\n", "t.tsv:1: end time 1e+06 s is beyond 86400 s (a day)"},
        {"0\t1\tok\n1\t2\t\"open\n2\t3\tx\n", "t.tsv:2: a quoted word runs past the end of its line"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        pg_err e = {0};
        pg_tsv t;
        size_t len = strlen(cases[i][0]);
        if (strstr(cases[i][1], "NUL"))
            len = 19; /* the embedded NUL */
        int rc = pg_tsv_parse(&t, cases[i][0], len, "t.tsv", &e);
        CHECK_MSG(rc == -1 && strstr(e.msg, cases[i][1]) != NULL, "case %zu: rc %d, '%s', want '%s'",
                  i, rc, e.msg, cases[i][1]);
        CHECK(t.n == 0 && t.rows == NULL);
    }
    /* Binary garbage from a real binary file. */
    pg_err e = {0};
    pg_tsv t;
    CHECK(pg_tsv_read(&t, check_data("parity-inputs/parity_clip.wav"), &e) == -1);
    CHECK(strstr(e.msg, "parity_clip.wav:1:") != NULL);
    CHECK(pg_tsv_read(&t, check_data("no/such.tsv"), &e) == -1 && strstr(e.msg, "cannot open"));
}

static void test_past_end(void)
{
    pg_err e = {0};
    pg_vocab v;
    CHECK(pg_vocab_load(&v, check_data("parity-inputs/glove50.txt"), 0, &e) == 0);
    pg_tsv t;
    /* Row 1 ends at 5 s, the last row at 2 s: the reference would fail. */
    CHECK(parse_str(&t, "0\t1\tthe\n1\t5\tof\n1.5\t2\tand\n", &e) == 0);
    pg_glove g;
    CHECK(pg_glove_align(&t, &v, 30, "t.tsv", &g, &e) == 0);
    CHECK(g.past_end == 1 && g.frames.rows == 150);
    long of = pg_vocab_find(&v, "of", 2), and = pg_vocab_find(&v, "and", 3);
    if (g.frames.rows == 150) {
        CHECK(g.frames.data[100 * 50] == pg_vocab_vec(&v, (size_t)of)[0]);  /* frame 100: of */
        CHECK(g.frames.data[50 * 50] == pg_vocab_vec(&v, (size_t)and)[0]);  /* frame 50: and overwrote */
    }
    pg_glove_align_free(&g);
    pg_tsv_free(&t);
    /* A one-frame row past the end does not fail in numpy: it is dropped. */
    CHECK(parse_str(&t, "0\t1\tthe\n3\t3.02\tof\n1.5\t2\tand\n", &e) == 0);
    CHECK(pg_glove_align(&t, &v, 30, "t.tsv", &g, &e) == 0);
    CHECK(g.past_end == 0 && g.frames.rows == 60);
    pg_glove_align_free(&g);
    pg_tsv_free(&t);
    /* A zero-length row past the end neither. */
    CHECK(parse_str(&t, "0\t1\tthe\n3\t3\tof\n1.5\t2\tand\n", &e) == 0);
    CHECK(pg_glove_align(&t, &v, 30, "t.tsv", &g, &e) == 0);
    CHECK(g.past_end == 0 && g.frames.rows == 60);
    pg_glove_align_free(&g);
    pg_tsv_free(&t);
    /* The real sample transcripts read cleanly. */
    CHECK(pg_tsv_read(&t, check_data("samples/tsv/trn_2023_v0_095_main-agent.tsv"), &e) == 0);
    CHECK(t.n == 116);
    pg_tsv_free(&t);
    pg_vocab_free(&v);
}

static int parse_vocab(pg_vocab *v, const char *text, size_t dim, pg_err *e)
{
    return pg_vocab_parse(v, text, strlen(text), "v.txt", dim, e);
}

static void test_vocab(void)
{
    pg_err e = {0};
    pg_vocab v;
    /* word2vec header, dimension from the header. */
    CHECK(parse_vocab(&v, "3 2\nhello 1 2\nworld -0.5 1e-3\nna\xc3\xafve 3 4\n", 0, &e) == 0);
    CHECK(v.dim == 2 && v.n == 3 && v.header_count == 3);
    long w = pg_vocab_find(&v, "world", 5);
    CHECK(w == 1 && v.index[w] == 3);
    CHECK(w >= 0 && pg_vocab_vec(&v, (size_t)w)[0] == -0.5f &&
          pg_vocab_vec(&v, (size_t)w)[1] == (float)1e-3);
    CHECK(pg_vocab_find(&v, "na\xc3\xafve", 6) == 2);
    CHECK(pg_vocab_find(&v, "nope", 4) == -1);
    pg_vocab_free(&v);
    /* A UTF-8 byte-order mark is not part of the first word (GloVe or a
     * word2vec header line). */
    CHECK(parse_vocab(&v, "\xef\xbb\xbfthe 1 2\nof 3 4\n", 0, &e) == 0);
    CHECK(v.n == 2 && pg_vocab_find(&v, "the", 3) == 0 && pg_vocab_find(&v, "\xef\xbb\xbfthe", 6) == -1);
    pg_vocab_free(&v);
    CHECK(parse_vocab(&v, "\xef\xbb\xbf" "1 2\nthe 1 2\n", 0, &e) == 0);
    CHECK(v.n == 1 && v.header_count == 1 && pg_vocab_find(&v, "the", 3) == 0);
    pg_vocab_free(&v);
    /* GloVe without header, dimension inferred; CRLF, blank lines, tabs. */
    CHECK(parse_vocab(&v, "a 1 2 3\r\n\nb\t4 5 6\r\n", 0, &e) == 0);
    CHECK(v.dim == 3 && v.n == 2 && pg_vocab_vec(&v, 1)[2] == 6.0f);
    pg_vocab_free(&v);
    /* Duplicates: the first occurrence wins, no index is used up. */
    CHECK(parse_vocab(&v, "a 1 1\nb 2 2\na 3 3\nc 4 4\n", 0, &e) == 0);
    CHECK(v.n == 3 && v.duplicates == 1);
    CHECK(pg_vocab_vec(&v, (size_t)pg_vocab_find(&v, "a", 1))[0] == 1.0f);
    CHECK(v.index[pg_vocab_find(&v, "c", 1)] == 4);
    pg_vocab_free(&v);
    /* Given dimension; a two-number first line that is a header. */
    CHECK(parse_vocab(&v, "1 1\n5 7\n", 0, &e) == 0 && v.dim == 1 && v.n == 1);
    pg_vocab_free(&v);
    /* Exact float rounding of long and extreme numbers. */
    CHECK(parse_vocab(&v, "x 0.1000000000000000055511151231257827 3.4028234e38 1e-45\n", 0, &e) == 0);
    CHECK(v.n == 1 && v.vec[0] == 0.1f && v.vec[1] == 3.4028234e38f && v.vec[2] == 1e-45f);
    pg_vocab_free(&v);
    /* The real sample file. */
    CHECK(pg_vocab_load(&v, check_data("samples/wordvec/glove.6B.50d.first50.txt"), 50, &e) == 0);
    CHECK(v.n == 50 && pg_vocab_find(&v, "'s", 2) == 9);
    pg_vocab_free(&v);

    static const char *const bad[][2] = {
        {"a 1 2\nb 1\n", "v.txt:2: 1 values for 'b', expected 2"},
        {"a 1 2\nb 1 2 3 4\n", "v.txt:2: 4 values for 'b', expected 2"},
        {"a 1 2\n\nb 1 x\n", "v.txt:3: value 2 of 'b' is not a finite number: 'x'"},
        {"a 1 nan\n", "v.txt:1: value 2 of 'a' is not a finite number: 'nan'"},
        {"a 1 1e39\n", "v.txt:1: value 2 of 'a' is not a finite number: '1e39'"},
        {"a 1 2\n", "v.txt:1: 2 values for 'a', expected 3"},
        {"3 5\na 1 2 3 4 5\n", "v.txt:1: the header gives dimension 5, expected 4"},
        {"", "v.txt: no word vectors (empty file)"},
        {"\n\n", "v.txt: no word vectors (empty file)"},
        {"10 3\n", "v.txt: no word vectors (only a header)"},
        {"lonely\n", "v.txt:1: expected `word v1 ... vD`, found a word without values"},
        {"2 0\n", "v.txt:1: header dimension out of range"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        size_t dim = (i == 5) ? 3 : (i == 6) ? 4 : 0;
        int rc = parse_vocab(&v, bad[i][0], dim, &e);
        CHECK_MSG(rc == -1 && strstr(e.msg, bad[i][1]) != NULL, "vocab case %zu: rc %d, '%s'", i,
                  rc, e.msg);
        CHECK(v.n == 0 && v.vec == NULL);
    }
    CHECK(pg_vocab_load(&v, check_data("no/such.txt"), 0, &e) == -1 && strstr(e.msg, "cannot open"));
    CHECK(pg_vocab_init(&v, 0, &e) == -1 && strstr(e.msg, "dimension 0 out of range"));

    /* A large table: every word is found at its position. */
    CHECK(pg_vocab_init(&v, 2, &e) == 0);
    int all = 1;
    char word[32];
    float vec[2] = {0, 0};
    for (int i = 0; i < 20000; i++) {
        int n = snprintf(word, sizeof word, "w%d", i);
        vec[0] = (float)i;
        if (pg_vocab_add(&v, word, (size_t)n, i + 2, vec, &e) != 0)
            all = 0;
    }
    for (int i = 0; i < 20000 && all; i++) {
        int n = snprintf(word, sizeof word, "w%d", i);
        long p = pg_vocab_find(&v, word, (size_t)n);
        if (p != i || pg_vocab_vec(&v, (size_t)p)[0] != (float)i)
            all = 0;
    }
    CHECK(all && v.n == 20000 && pg_vocab_add(&v, "w7", 2, 99, vec, &e) == 1);
    pg_vocab_free(&v);
}

static int write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fputs(text, f);
    return fclose(f);
}

static int count_rows(pg_store *s, const char *sql)
{
    sqlite3_stmt *st;
    pg_err e;
    if (pg_store_prepare(s, &st, sql, &e))
        return -1;
    int n = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int(st, 0) : -1;
    sqlite3_finalize(st);
    return n;
}

static void test_vocab_store(void)
{
    pg_err e = {0};
    char db[512], copy[512], vec[512];
    snprintf(db, sizeof db, "%s/vocab.db", check_tmpdir());
    snprintf(copy, sizeof copy, "%s/glove_copy.txt", check_tmpdir());
    snprintf(vec, sizeof vec, "%s/dups.txt", check_tmpdir());
    pg_store s;
    CHECK(pg_store_open(&s, db, 0, &e) == 0);
    pg_vocab_ref r;
    const char *glove = check_data("parity-inputs/glove50.txt");
    CHECK(pg_vocab_store_ensure(&s, glove, 0, &r, &e) == 0);
    CHECK(r.imported == 1 && r.read_file == 1 && r.words == 50 && r.dim == 50);
    CHECK(count_rows(&s, "SELECT count(*) FROM vocab_word") == 50);
    /* Later: recognised by path, size and mtime without reading. */
    pg_vocab_ref r2;
    CHECK(pg_vocab_store_ensure(&s, glove, 50, &r2, &e) == 0);
    CHECK(r2.imported == 0 && r2.read_file == 0 && r2.id == r.id && strcmp(r2.hash, r.hash) == 0);
    CHECK(pg_vocab_store_ensure(&s, glove, 100, &r2, &e) == -1 &&
          strstr(e.msg, "vectors have dimension 50, expected 100"));
    /* The same content elsewhere: hashed, not imported again. */
    pg_file f;
    CHECK(pg_file_read(&f, glove, 1 << 24, &e) == 0);
    CHECK(pg_file_write_atomic(copy, f.data, f.size, &e) == 0);
    pg_file_free(&f);
    CHECK(pg_vocab_store_ensure(&s, copy, 0, &r2, &e) == 0);
    CHECK(r2.imported == 0 && r2.read_file == 1 && r2.id == r.id);
    CHECK(count_rows(&s, "SELECT count(*) FROM vocabulary") == 1);

    /* The aligned parity clip from the store's subset equals the file's. */
    pg_tsv t;
    CHECK(pg_tsv_read(&t, check_data("parity-inputs/parity_clip.tsv"), &e) == 0);
    char **tk;
    CHECK(pg_glove_align_tokens(&t, &tk, &e) == 0);
    pg_vocab sub, full;
    CHECK(pg_vocab_store_subset(&s, &r, tk, t.n, &sub, &e) == 0);
    CHECK(sub.n == 10); /* distinct known tokens of the clip */
    pg_glove_align_tokens_free(tk, t.n);
    CHECK(pg_vocab_store_load(&s, &r, &full, &e) == 0 && full.n == 50);
    CHECK(full.index[0] == 2 && strcmp(pg_vocab_word(&full, 0), "the") == 0);
    pg_glove a, b;
    CHECK(pg_glove_align(&t, &sub, 30, "t", &a, &e) == 0);
    CHECK(pg_glove_align(&t, &full, 30, "t", &b, &e) == 0);
    CHECK(a.frames.rows == 597 && b.frames.rows == 597 &&
          memcmp(a.frames.data, b.frames.data, 597 * 50 * sizeof(float)) == 0);
    int idx_same = 1;
    for (size_t i = 0; i < a.n; i++)
        if (a.rows[i].vocab_idx != b.rows[i].vocab_idx)
            idx_same = 0;
    CHECK(idx_same);
    pg_glove_align_free(&a);
    pg_glove_align_free(&b);
    pg_vocab_free(&sub);
    pg_vocab_free(&full);
    pg_tsv_free(&t);

    /* Duplicates are counted; a broken file imports nothing. */
    CHECK(write_text(vec, "3 2\nx 1 2\ny 3 4\nx 5 6\n") == 0);
    CHECK(pg_vocab_store_ensure(&s, vec, 0, &r2, &e) == 0);
    CHECK(r2.imported && r2.words == 2 && r2.duplicates == 1 && r2.dim == 2);
    CHECK(count_rows(&s, "SELECT duplicates FROM vocabulary WHERE dim = 2") == 1);
    /* Rewritten (new size): hashed and imported as a new vocabulary. */
    CHECK(write_text(vec, "x 1 2\ny 3\n") == 0);
    CHECK(pg_vocab_store_ensure(&s, vec, 0, &r2, &e) == -1 && strstr(e.msg, "dups.txt:2: 1 values for 'y', expected 2"));
    CHECK(count_rows(&s, "SELECT count(*) FROM vocabulary") == 2);
    CHECK(pg_vocab_store_ensure(&s, "/nonexistent/v.txt", 0, &r2, &e) == -1 &&
          strstr(e.msg, "cannot open"));
    pg_store_close(&s);
}

int main(void)
{
    test_tokens();
    test_parity();
    test_tsv_forms();
    test_tsv_errors();
    test_past_end();
    test_vocab();
    test_vocab_store();
    return check_report("test_text");
}
