/* pg_blas_pin: the same OpenBLAS kernel on every machine, and the facts a
 * trained model should record about the BLAS it came from (issue #13).
 *
 * nn_gemm makes products independent of the thread count; the kernel is the
 * rest. A DYNAMIC_ARCH OpenBLAS picks its kernel from the CPU (SkylakeX or
 * Cooperlake on AVX-512 machines, Zen, Haswell, ...) and each kernel
 * rounds differently. OPENBLAS_CORETYPE forces one, but OpenBLAS reads it
 * only when the library loads, before main: so pg_blas_pin sets it and
 * starts the program again.
 *
 * The reference kernel is Haswell (AVX2 + FMA): the newest kernel every
 * x86-64 machine of the last decade runs. */
#ifndef PG_BLAS_PIN_H
#define PG_BLAS_PIN_H

#define PG_BLAS_PIN_KERNEL "Haswell"
/* Set in the environment of the re-started program: it never restarts twice. */
#define PG_BLAS_PIN_MARKER "PG_BLAS_PINNED"

/* First thing in main. OPENBLAS_CORETYPE unset and the CPU has AVX2 and
 * FMA: sets it to Haswell and re-executes /proc/self/exe with the same argv
 * (does not return unless exec fails, which it warns of). Set to another
 * kernel: never overridden (some machines set it because a newer kernel is
 * broken there); warns once that this is not the reference kernel. No
 * AVX2/FMA: warns once that the bytes may differ from other machines.
 * Warnings go through pg_cli_warn (PG_QUIET silences them). */
void pg_blas_pin(int argc, char **argv);

/* Provenance, as strings (each NUL-terminated, cut to fit). */
typedef struct pg_blas_pin_facts {
    char kernel[64];     /* the kernel OpenBLAS runs (openblas_get_corename) */
    char config[256];    /* OpenBLAS version and build (openblas_get_config) */
    char cpu[128];       /* /proc/cpuinfo "model name", or "unknown" */
    char threads[16];    /* the thread count products run on */
    char guarantee[160]; /* "yes" or "no: why": same bytes as any machine on the
                            reference kernel with this OpenBLAS version */
} pg_blas_pin_facts;

/* Fills f; threads: what the program computes with (nn_gemm_threads). The
 * guarantee holds when OpenBLAS runs the reference kernel: results then do
 * not depend on the thread count (nn_gemm) nor on the machine. */
void pg_blas_pin_facts_get(pg_blas_pin_facts *f, int threads);

/* 1 when the kernel OpenBLAS runs is the reference kernel. */
int pg_blas_pin_reference(void);

#endif
