/* test_blas_pin: pg_blas_pin restarts a program whose OPENBLAS_CORETYPE is
 * unset on the reference kernel (on a CPU with AVX2 and FMA), never
 * overrides a kernel the environment names, never restarts twice (the
 * marker), and the provenance facts are filled. The program under test is
 * this one, run again as "test_blas_pin child" with a chosen environment. */
#include "check.h"
#include "cli/pg_blas_pin.h"

#include <cblas.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Runs this program as a child under `env ENVARGS`, its stdout into out. */
static void run_child(const char *envargs, char *out, size_t cap)
{
    char self[1024], cmd[1400];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    out[0] = '\0';
    if (n <= 0) {
        CHECK_MSG(0, "no /proc/self/exe");
        return;
    }
    self[n] = '\0';
    snprintf(cmd, sizeof cmd, "env -u OPENBLAS_CORETYPE -u %s PG_QUIET=1 %s '%s' child",
             PG_BLAS_PIN_MARKER, envargs, self);
    FILE *p = popen(cmd, "r");
    if (!p) {
        CHECK_MSG(0, "cannot run %s", cmd);
        return;
    }
    size_t got = fread(out, 1, cap - 1, p);
    out[got] = '\0';
    pclose(p);
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "child") == 0) {
        pg_blas_pin(argc, argv);
        const char *core = getenv("OPENBLAS_CORETYPE");
        printf("kernel=%s env=%s marker=%s\n", openblas_get_corename(), core ? core : "-",
               getenv(PG_BLAS_PIN_MARKER) ? "1" : "0");
        return 0;
    }
    char out[512];
#if defined(__x86_64__)
    __builtin_cpu_init();
    int avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
    int avx2 = 0;
#endif
    run_child("", out, sizeof out);
    if (avx2)
        CHECK_MSG(strcmp(out, "kernel=Haswell env=Haswell marker=1\n") == 0, "unset: %s", out);
    else
        CHECK_MSG(strstr(out, "env=- marker=0") != NULL, "unset, no AVX2: %s", out);
    run_child("OPENBLAS_CORETYPE=Sandybridge", out, sizeof out);
    CHECK_MSG(strcmp(out, "kernel=Sandybridge env=Sandybridge marker=0\n") == 0, "set: %s", out);
    run_child(PG_BLAS_PIN_MARKER "=1", out, sizeof out); /* already restarted once: no loop */
    CHECK_MSG(strstr(out, "env=- marker=1") != NULL, "marker: %s", out);

    pg_blas_pin_facts f;
    pg_blas_pin_facts_get(&f, 2);
    CHECK(strcmp(f.kernel, openblas_get_corename()) == 0);
    CHECK(strncmp(f.config, "OpenBLAS", 8) == 0);
    CHECK(f.cpu[0] != '\0');
    CHECK(strcmp(f.threads, "2") == 0);
    CHECK((strcmp(f.guarantee, "yes") == 0) == pg_blas_pin_reference());
    printf("test_blas_pin: kernel %s, %s, cpu %s, guarantee %s\n", f.kernel, f.config, f.cpu,
           f.guarantee);
    return check_report("test_blas_pin");
}
