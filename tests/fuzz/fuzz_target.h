/* fuzz_target.h: the shape shared by every fuzz target.
 *
 * A target is written once as FUZZ_TARGET(reader) { ... } over (data, size).
 * Built by tests/fuzz/fuzz.mk it becomes libFuzzer's LLVMFuzzerTestOneInput;
 * with PG_FUZZ_REPLAY defined (tests/test_fuzz_corpus.c includes every
 * target) it is the plain function pg_fuzz_<reader>, which the replay test
 * runs over the committed corpus and the regression inputs under the
 * ordinary (and the ASan) build. A target must not crash, leak or hit
 * undefined behaviour on any input; a broken invariant aborts. */
#ifndef FUZZ_TARGET_H
#define FUZZ_TARGET_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

/* A property that must hold: report and abort (libFuzzer saves the input). */
#define FUZZ_ASSERT(c)                                                                    \
    do {                                                                                  \
        if (!(c)) {                                                                       \
            fprintf(stderr, "%s:%d: fuzz invariant failed: %s\n", __FILE__, __LINE__, #c); \
            abort();                                                                      \
        }                                                                                 \
    } while (0)

#ifdef PG_FUZZ_REPLAY
#define FUZZ_TARGET(reader) int pg_fuzz_##reader(const uint8_t *data, size_t size)
#else
#define FUZZ_TARGET(reader)                                      \
    int pg_fuzz_##reader(const uint8_t *data, size_t size);      \
    int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) \
    {                                                            \
        return pg_fuzz_##reader(data, size);                     \
    }                                                            \
    int pg_fuzz_##reader(const uint8_t *data, size_t size)
#endif

#endif
