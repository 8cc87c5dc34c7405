/* test_opt: the option-value checks of cli/pg_opt that the stage programs
 * use (positive numbers, whole numbers, choices) and the usage-error line
 * of pg_opt_bad; the accepted and refused values are those the programs'
 * own parsers accepted before they moved here. */
#include "check.h"
#include "cli/pg_opt.h"

#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

/* stderr and the result of one pg_opt_bad call */
static int bad_into(char *out, size_t cap)
{
    char path[600];
    snprintf(path, sizeof path, "%s/stderr.txt", check_tmpdir());
    fflush(stderr);
    int saved = dup(2), fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (saved < 0 || fd < 0 || dup2(fd, 2) < 0) {
        CHECK_MSG(0, "cannot redirect stderr");
        out[0] = '\0';
        return -1;
    }
    close(fd);
    int rc = pg_opt_bad("pg-x", "dim", "1.5", "a whole number 1..%d", 64);
    fflush(stderr);
    dup2(saved, 2);
    close(saved);
    FILE *f = fopen(path, "rb");
    size_t got = f ? fread(out, 1, cap - 1, f) : 0;
    out[got] = '\0';
    if (f)
        fclose(f);
    return rc;
}

int main(void)
{
    double d = -7;
    CHECK(pg_opt_pos("30", 1000, &d) == 0 && d == 30);
    CHECK(pg_opt_pos("1000", 1000, &d) == 0 && d == 1000);
    CHECK(pg_opt_pos("5e-1", INFINITY, &d) == 0 && d == 0.5);
    /* an underflow to a subnormal is positive, so accepted */
    CHECK(pg_opt_pos("1e-310", INFINITY, &d) == 0 && d > 0);
    static const char *const refused[] = {"", "0", "-0", "-1", "1000.5", "inf", "nan",
                                          "1e400", "1e-400", "30x", "30 "};
    for (size_t i = 0; i < sizeof refused / sizeof refused[0]; i++) {
        d = -7;
        CHECK_MSG(pg_opt_pos(refused[i], 1000, &d) == -1 && d == -7, "'%s' accepted", refused[i]);
    }
    size_t n = 0;
    CHECK(pg_opt_whole("64", 100, &n) == 0 && n == 64);
    CHECK(pg_opt_whole("64.0", 100, &n) == 0 && n == 64);
    CHECK(pg_opt_whole("6.4e1", 100, &n) == 0 && n == 64);
    CHECK(pg_opt_whole("100", 100, &n) == 0 && n == 100);
    n = 9;
    CHECK(pg_opt_whole("1.5", 100, &n) == -1 && n == 9);
    CHECK(pg_opt_whole("0", 100, &n) == -1 && n == 9);
    CHECK(pg_opt_whole("101", 100, &n) == -1 && n == 9);
    CHECK(pg_opt_whole("0.5", 100, &n) == -1 && n == 9);

    static const char *const names[] = {"train", "infer", "both", NULL};
    int k = -1;
    CHECK(pg_opt_choice("train", names, &k) == 0 && k == 0);
    CHECK(pg_opt_choice("both", names, &k) == 0 && k == 2);
    k = -1;
    CHECK(pg_opt_choice("Both", names, &k) == -1 && k == -1);
    CHECK(pg_opt_choice("", names, &k) == -1 && k == -1);
    CHECK(pg_opt_choice("train ", names, &k) == -1 && k == -1);

    char out[256];
    CHECK(bad_into(out, sizeof out) == 2);
    CHECK_MSG(strcmp(out, "pg-x: --dim: expected a whole number 1..64, got '1.5'\n") == 0,
              "line: '%s'", out);
    return check_report("test_opt");
}
