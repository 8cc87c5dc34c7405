/* check: the test harness. Each test program includes this, calls CHECK*
 * and ends with `return check_report("name");`, which prints
 * "name: N passed, N failed" and returns non-zero on any failure. The
 * runner (tests/run.sh) sums the per-program lines into the closing one. */
#ifndef CHECK_H
#define CHECK_H

#include <stddef.h>

typedef struct check_state {
    int passed, failed;
} check_state;

extern check_state check_g; /* the one per-program tally (test code only) */

void check_fail_at(const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
void check_pass(void);

#define CHECK(cond)                                                                    \
    do {                                                                               \
        if (cond) check_pass();                                                        \
        else check_fail_at(__FILE__, __LINE__, "CHECK(%s)", #cond);                    \
    } while (0)

#define CHECK_MSG(cond, ...)                                                           \
    do {                                                                               \
        if (cond) check_pass();                                                        \
        else check_fail_at(__FILE__, __LINE__, __VA_ARGS__);                           \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                          \
    do {                                                                               \
        double check_a_ = (a), check_b_ = (b);                                         \
        if (check_a_ - check_b_ <= (tol) && check_b_ - check_a_ <= (tol)) check_pass();\
        else check_fail_at(__FILE__, __LINE__, "%s = %.10g, %s = %.10g, |diff| > %g",  \
                           #a, check_a_, #b, check_b_, (double)(tol));                 \
    } while (0)

/* Compares n values; prints the worst index and value on failure. */
void check_close_at(const char *file, int line, const char *what, const double *got,
                    const double *want, size_t n, double abs_tol);
#define CHECK_CLOSE(what, got, want, n, tol) check_close_at(__FILE__, __LINE__, what, got, want, n, tol)

/* Path of a file under tests/data (tests run from the repository root). */
const char *check_data(const char *rel);
/* A fresh temporary directory for this test program (removed at exit). */
const char *check_tmpdir(void);

int check_report(const char *name);

#endif
