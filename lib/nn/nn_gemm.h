/* nn_gemm: single-precision GEMM whose bits do not depend on the thread
 * count (issue #13, "same inputs, same bytes on every machine").
 *
 * OpenBLAS's own threading splits C by the thread count, and even one
 * OpenBLAS thread blocks C differently for different M and N, so the same
 * product gives different bits on 1 and 2 threads, or computed whole versus
 * in pieces. Here C is cut into a grid of tiles whose sizes are a function
 * of (M, N, K) only (nn_gemm_tiles); every tile is one single-threaded
 * cblas_sgemm over the whole K, with the same arguments whatever the thread
 * count; the pool's threads only decide who computes which tile. So every
 * element's bits depend on (M, N, K, the data, the OpenBLAS kernel) and not
 * on the thread count. The kernel is the other half (cli/pg_blas_pin.h).
 *
 * Calling nn_gemm_sgemm sets OpenBLAS's own thread count to 1 (a
 * process-wide setting of OpenBLAS) if it is not 1 already. A NULL context
 * means one thread: the same tiles, computed in the caller. A context serves
 * one calling thread at a time. */
#ifndef NN_GEMM_H
#define NN_GEMM_H

#include <cblas.h>
#include "util/pg_err.h"

/* Tile rule, see nn_gemm_tiles. Measured with OpenBLAS 0.3.21's Haswell
 * kernel (bench_gemm): tiles of 512x256 cost a few % over one call, 256x256
 * 5-18 % (the operands are packed again for every tile). */
#define NN_GEMM_TILE_ALIGN 16              /* tile sides: multiples of this, or the whole side */
#define NN_GEMM_TILE_COUNT 8               /* splitting stops at this many tiles */
#define NN_GEMM_TILE_FLOPS (1 << 25)       /* a tile does at least 2·tm·tn·K = this */
#define NN_GEMM_TILE_AREA (1 << 17)        /* and has tm·tn >= this, */
#define NN_GEMM_TILE_FLOPS_BIGK (1 << 30)  /* or >= NN_GEMM_TILE_AREA_BIGK when it does this */
#define NN_GEMM_TILE_AREA_BIGK (1 << 14)   /* (long K, small C: weight gradients) */

struct nn_gemm_pool;

typedef struct nn_gemm {
    int threads;               /* workers + the calling thread */
    struct nn_gemm_pool *pool; /* NULL when threads == 1 */
} nn_gemm;

/* threads >= 1: starts threads − 1 worker threads (they sleep between calls). */
int nn_gemm_init(nn_gemm *g, int threads, pg_err *err);
void nn_gemm_free(nn_gemm *g);

/* Threads a context computes with (1 for NULL). */
int nn_gemm_threads(const nn_gemm *g);

/* C[M][N] = alpha · op(A) · op(B) + beta · C, row-major, arguments as
 * cblas_sgemm's after the order (op(A) is M×K, op(B) is K×N). */
void nn_gemm_sgemm(nn_gemm *g, CBLAS_TRANSPOSE ta, CBLAS_TRANSPOSE tb, int M, int N, int K,
                   float alpha, const float *A, int lda, const float *B, int ldb, float beta,
                   float *C, int ldc);

/* The tile grid of an M×N×K product: tiles of *tm rows and *tn columns (the
 * last row and column of tiles take what is left). Starting from one tile,
 * the side whose tiles are longer is cut into one more piece (sides rounded
 * up to NN_GEMM_TILE_ALIGN) while the grid has fewer than
 * NN_GEMM_TILE_COUNT tiles and the smaller tile still passes the size rule
 * above: big enough that re-packing the operands per tile stays a small
 * part of it, fine enough for a few threads to share the work. A function
 * of (M, N, K) only: never of the thread count. */
void nn_gemm_tiles(int M, int N, int K, int *tm, int *tn);

#endif
