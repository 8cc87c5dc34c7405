/* pg_version: see pg_version.h. */
#include "cli/pg_version.h"

#include <cblas.h>
#include <stdio.h>

/* build/gen/pg_build_info.c (scripts/embed-version.sh) */
extern const char pg_build_info_version[];
extern const char pg_build_info_compiler[];
extern const char pg_build_info_cflags[];

const char *pg_version_project(void) { return pg_build_info_version; }
const char *pg_version_compiler(void) { return pg_build_info_compiler; }
const char *pg_version_cflags(void) { return pg_build_info_cflags; }

const char *pg_version_blas(void)
{
    const char *c = openblas_get_config();
    return c && *c ? c : "unknown";
}

int pg_version_print(const char *prog)
{
    printf("%s (phasegest) %s\n", prog, pg_version_project());
    printf("compiler: %s, flags: %s\n", pg_version_compiler(), pg_version_cflags());
    printf("BLAS: %s\n", pg_version_blas());
    fflush(stdout);
    return 0;
}
