/* metadata.csv parsing: known columns, unknown ones kept, errors by line. */
#include "check.h"
#include "dataset/pg_metadata.h"

#include <stdio.h>
#include <string.h>

/* a warning sink that counts and keeps the last line */
typedef struct warned {
    int n;
    char last[256];
} warned;
static void keep(void *ctx, const char *msg)
{
    warned *w = ctx;
    w->n++;
    snprintf(w->last, sizeof w->last, "%s", msg);
}

static int parse(pg_metadata *m, const char *text, pg_err *e)
{
    return pg_metadata_parse(m, text, strlen(text), "metadata.csv", e);
}

int main(void)
{
    pg_err e = {0};
    pg_metadata m;
    const char *ok = "prefix,main-agent_id,main-agent_has_fingers,interloctr_id,interloctr_has_fingers,note\n"
                     "trn_2023_v0_000,12,finger_incl,7,no_finger,\"a, quoted note\"\r\n"
                     "\n"
                     "trn_2023_v0_001,3,True,4,False,x\n";
    CHECK(parse(&m, ok, &e) == 0);
    CHECK(m.nrows == 2);
    CHECK(strcmp(m.rows[0].session, "trn_2023_v0_000") == 0);
    CHECK(strcmp(m.rows[0].main_speaker, "12") == 0 && strcmp(m.rows[0].interloc_speaker, "7") == 0);
    CHECK(m.rows[0].main_fingers == 1 && m.rows[0].interloc_fingers == 0);
    CHECK(strcmp(m.rows[0].extra_json, "{\"note\":\"a, quoted note\"}") == 0);
    CHECK(m.rows[1].line == 4 && m.rows[1].main_fingers == 1 && m.rows[1].interloc_fingers == 0);
    pg_metadata_free(&m);

    /* Finger flags: the GENEA README's fingers_incl/fingers_excl, the
     * baseline's finger_incl; anything else is unknown (-1), with a warning
     * naming file:line, column and value. */
    warned w = {0};
    pg_err we = {.warn = keep, .warn_ctx = &w};
    CHECK(parse(&m, "prefix,main-agent_has_fingers,interloctr_has_fingers\n"
                    "a,fingers_incl,fingers_excl\nb,fingers_excl,finger_incl\nc,maybe,\n", &we) == 0);
    CHECK(m.nrows == 3 && m.rows[0].main_fingers == 1 && m.rows[0].interloc_fingers == 0);
    CHECK(m.rows[1].main_fingers == 0 && m.rows[1].interloc_fingers == 1);
    CHECK(m.rows[2].main_fingers == -1 && m.rows[2].interloc_fingers == -1);
    CHECK_MSG(w.n == 1 && strcmp(w.last, "metadata.csv:4: column 'main-agent_has_fingers': expected "
                                         "fingers_incl or fingers_excl, got 'maybe'; stored as unknown") == 0,
              "%d warnings, last '%s'", w.n, w.last);
    pg_metadata_free(&m);

    /* Missing columns are tolerated; the first column is the session. */
    CHECK(parse(&m, "id\nval_2023_v0_000\nval_2023_v0_001", &e) == 0);
    CHECK(m.nrows == 2 && m.rows[1].main_speaker == NULL && m.rows[1].main_fingers == -1);
    pg_metadata_free(&m);

    CHECK(parse(&m, "", &e) == -1);
    CHECK(strstr(e.msg, "metadata.csv:1: expected a header row") != NULL);
    CHECK(parse(&m, "prefix,a\nx,1,2\n", &e) == -1);
    CHECK(strstr(e.msg, "metadata.csv:2: expected at most 2 fields") != NULL);
    CHECK(parse(&m, "prefix,a\nx,1\ny,2\nx,3\n", &e) == -1);
    CHECK(strstr(e.msg, "metadata.csv:4: session 'x' listed twice (first on line 2)") != NULL);
    CHECK(parse(&m, "prefix,a\n,1\n", &e) == -1);
    CHECK(strstr(e.msg, "metadata.csv:2: expected a session name") != NULL);
    CHECK(pg_metadata_parse(&m, "prefix\n\0x\n", 10, "metadata.csv", &e) == -1);
    CHECK(strstr(e.msg, "binary data") != NULL);
    CHECK(pg_metadata_read(&m, "/nonexistent/metadata.csv", &e) == -1);
    CHECK(strstr(e.msg, "cannot open") != NULL);
    return check_report("test_metadata");
}
