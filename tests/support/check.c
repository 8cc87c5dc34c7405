/* check: see check.h. */
#include "check.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

check_state check_g;

void check_pass(void) { check_g.passed++; }

void check_fail_at(const char *file, int line, const char *fmt, ...)
{
    check_g.failed++;
    fprintf(stderr, "FAIL %s:%d: ", file, line);
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

void check_close_at(const char *file, int line, const char *what, const double *got,
                    const double *want, size_t n, double abs_tol)
{
    double worst = 0;
    size_t wi = 0;
    int nan = 0;
    for (size_t i = 0; i < n; i++) {
        double d = fabs(got[i] - want[i]);
        if (isnan(got[i]) != isnan(want[i])) { nan = 1; wi = i; break; }
        if (d > worst) { worst = d; wi = i; }
    }
    if (!nan && worst <= abs_tol) {
        check_pass();
        return;
    }
    check_fail_at(file, line, "%s: max |diff| %.3g > %.3g at index %zu (got %.10g, want %.10g)",
                  what, worst, abs_tol, wi, n ? got[wi] : 0.0, n ? want[wi] : 0.0);
}

const char *check_data(const char *rel)
{
    static char buf[4][1024]; /* a few paths alive at once */
    static int k;
    k = (k + 1) % 4;
    snprintf(buf[k], sizeof buf[k], "tests/data/%s", rel);
    return buf[k];
}

static char tmpdir[256];

static void rm_tmpdir(void)
{
    if (!tmpdir[0] || getenv("CHECK_KEEP_TMP"))
        return;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", tmpdir);
}

const char *check_tmpdir(void)
{
    if (!tmpdir[0]) {
        const char *base = getenv("TMPDIR");
        snprintf(tmpdir, sizeof tmpdir, "%s/pgtest.XXXXXX", base && *base ? base : "/tmp");
        if (!mkdtemp(tmpdir)) {
            perror("mkdtemp");
            exit(2);
        }
        atexit(rm_tmpdir);
    }
    return tmpdir;
}

int check_report(const char *name)
{
    printf("%s: %d passed, %d failed\n", name, check_g.passed, check_g.failed);
    fflush(stdout);
    return check_g.failed ? 1 : 0;
}
