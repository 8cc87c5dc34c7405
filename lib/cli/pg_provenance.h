/* pg_provenance: the provenance a stage run or a model records in the store
 * (issue #13), as one JSON object:
 *   {"version":"0.4-12-gabcdef0","compiler":"cc (Debian 12.2.0-14) 12.2.0",
 *    "cflags":"-O2 -g","blas":"OpenBLAS 0.3.21 ...","kernel":"Haswell",
 *    "threads":2,"cpu":"AMD EPYC 7B13","guarantee":"yes"}
 * version, compiler and cflags as --version prints them (cli/pg_version.h);
 * blas, kernel, cpu and guarantee from pg_blas_pin_facts_get. The store
 * takes the string as it is (store/pg_stage.h, store/pg_model.h): it is in
 * no key or hash, so it never makes a run out of date. */
#ifndef PG_PROVENANCE_H
#define PG_PROVENANCE_H

#include <stddef.h>

/* Room for any provenance object: each string value is cut (at a
 * character, never inside an escape) to fit its share. */
#define PG_PROVENANCE_CAP 4096

/* Writes the object into out (cap >= PG_PROVENANCE_CAP always fits);
 * threads: the thread count products are computed with. Returns 0, or -1
 * when cap is too small (out then holds "{}"). */
int pg_provenance_json(char *out, size_t cap, int threads);

#endif
