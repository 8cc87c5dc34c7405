/* pg_blas_pin: see pg_blas_pin.h. */
#include "cli/pg_blas_pin.h"
#include "cli/pg_cli.h"

#include <cblas.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

static int cpu_has_avx2_fma(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
    return 0;
#endif
}

static const char *corename(void)
{
    const char *c = openblas_get_corename();
    return c ? c : "unknown";
}

int pg_blas_pin_reference(void) { return strcasecmp(corename(), PG_BLAS_PIN_KERNEL) == 0; }

void pg_blas_pin(int argc, char **argv)
{
    (void)argc;
    const char *core = getenv("OPENBLAS_CORETYPE");
    if (core && *core) {
        if (strcasecmp(core, PG_BLAS_PIN_KERNEL) != 0)
            pg_cli_warn("OPENBLAS_CORETYPE=%s is not the reference kernel (%s): results may "
                        "differ in the last bits from other machines",
                        core, PG_BLAS_PIN_KERNEL);
        else if (!pg_blas_pin_reference()) /* set, but this OpenBLAS ignored it */
            pg_cli_warn("OPENBLAS_CORETYPE=%s but OpenBLAS runs its %s kernel: results may "
                        "differ in the last bits from other machines",
                        core, corename());
        return;
    }
    if (!cpu_has_avx2_fma()) {
        pg_cli_warn("this CPU has no AVX2/FMA: OpenBLAS runs its %s kernel, not the reference "
                    "(%s); results may differ in the last bits from other machines",
                    corename(), PG_BLAS_PIN_KERNEL);
        return;
    }
    if (getenv(PG_BLAS_PIN_MARKER)) { /* restarted once already: do not loop */
        pg_cli_warn("cannot pin OpenBLAS to its %s kernel (runs %s): results may differ in the "
                    "last bits from other machines",
                    PG_BLAS_PIN_KERNEL, corename());
        return;
    }
    if (setenv("OPENBLAS_CORETYPE", PG_BLAS_PIN_KERNEL, 1) != 0 ||
        setenv(PG_BLAS_PIN_MARKER, "1", 1) != 0) {
        pg_cli_warn("cannot set OPENBLAS_CORETYPE: results may differ in the last bits from "
                    "other machines");
        return;
    }
    fflush(NULL);
    execv("/proc/self/exe", argv);
    unsetenv("OPENBLAS_CORETYPE"); /* exec failed: this process keeps its kernel */
    pg_cli_warn("cannot restart with OPENBLAS_CORETYPE=%s (OpenBLAS runs %s): results may "
                "differ in the last bits from other machines",
                PG_BLAS_PIN_KERNEL, corename());
}

static void cpu_model(char *out, size_t cap)
{
    snprintf(out, cap, "unknown");
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f) return;
    char line[512];
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, "model name", 10) != 0) continue;
        const char *v = strchr(line, ':');
        if (!v) continue;
        v++;
        while (*v == ' ' || *v == '\t') v++;
        size_t n = strcspn(v, "\n");
        snprintf(out, cap, "%.*s", (int)n, v);
        break;
    }
    fclose(f);
}

void pg_blas_pin_facts_get(pg_blas_pin_facts *f, int threads)
{
    memset(f, 0, sizeof *f);
    snprintf(f->kernel, sizeof f->kernel, "%s", corename());
    const char *cfg = openblas_get_config();
    snprintf(f->config, sizeof f->config, "%s", cfg ? cfg : "unknown");
    cpu_model(f->cpu, sizeof f->cpu);
    snprintf(f->threads, sizeof f->threads, "%d", threads);
    if (pg_blas_pin_reference())
        snprintf(f->guarantee, sizeof f->guarantee, "yes");
    else
        snprintf(f->guarantee, sizeof f->guarantee, "no: OpenBLAS runs %s, not the reference %s",
                 f->kernel, PG_BLAS_PIN_KERNEL);
}
