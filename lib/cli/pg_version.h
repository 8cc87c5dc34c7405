/* pg_version: what a program is (issue #13): the project version (git
 * describe at build time), the compiler and flags it was built with, and
 * the BLAS it runs on. Every program's --version prints it (GNU style); the
 * provenance the store records with stage runs and models names the same
 * (cli/pg_provenance.h). The build writes the figures into a generated file
 * (scripts/embed-version.sh). */
#ifndef PG_VERSION_H
#define PG_VERSION_H

/* git describe --always --dirty --tags of the build, or "unknown". */
const char *pg_version_project(void);
/* The compiler's first --version line, e.g. "cc (Debian 12.2.0-14) 12.2.0". */
const char *pg_version_compiler(void);
/* The CFLAGS of the build, e.g. "-O2 -g". */
const char *pg_version_cflags(void);
/* The BLAS library and its version: OpenBLAS's configuration string. */
const char *pg_version_blas(void);

/* getopt_long's code of --version, clear of every program's own codes,
 * and its entry of a struct option table. */
#define PG_VERSION_OPT 0x5056
#define PG_VERSION_LONGOPT {"version", no_argument, NULL, PG_VERSION_OPT}

/* --version: three lines on stdout,
 *   PROG (phasegest) VERSION
 *   compiler: COMPILER, flags: CFLAGS
 *   BLAS: OPENBLAS-CONFIG
 * Returns 0, the program's exit status. */
int pg_version_print(const char *prog);

#endif
