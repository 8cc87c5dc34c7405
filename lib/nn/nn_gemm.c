/* nn_gemm: see nn_gemm.h. */
#include "nn/nn_gemm.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

/* One product, as the pool's threads see it. */
typedef struct gemm_job {
    CBLAS_TRANSPOSE ta, tb;
    int M, N, K, lda, ldb, ldc;
    float alpha, beta;
    const float *A, *B;
    float *C;
    int tm, tn, gn, ntiles; /* tile sides, tiles per row of the grid, tiles */
} gemm_job;

struct nn_gemm_pool {
    pthread_mutex_t mu;
    pthread_cond_t go, done;
    pthread_t *tid;
    int nworkers, started;
    unsigned long gen; /* bumped per product (under mu) */
    int stop;
    gemm_job job;      /* the current product; stays until all its tiles are done */
    /* (generation << 32) | next tile to take: a worker that woke for an
     * older product can never take, or use up, a tile of the current one */
    _Atomic unsigned long long next;
    atomic_int finished; /* tiles of the current product computed */
};

static int imin(int a, int b) { return a < b ? a : b; }

static int round_up(int v, int a) { return (v + a - 1) / a * a; }

/* The tile side when a side of n is cut into parts pieces. */
static int cut(int n, int parts) { return imin(n, round_up((n + parts - 1) / parts, NN_GEMM_TILE_ALIGN)); }

/* May a tile of tm x tn (of an M x N x K product) stand alone? */
static int tile_ok(int tm, int tn, int K)
{
    double work = 2.0 * tm * tn * (double)K, area = (double)tm * tn;
    if (work < NN_GEMM_TILE_FLOPS) return 0;
    return area >= (work >= NN_GEMM_TILE_FLOPS_BIGK ? NN_GEMM_TILE_AREA_BIGK : NN_GEMM_TILE_AREA);
}

void nn_gemm_tiles(int M, int N, int K, int *tm, int *tn)
{
    int m = M > 0 ? M : 1, n = N > 0 ? N : 1, gm = 1, gn = 1, a = m, b = n;
    while ((long)((m + a - 1) / a) * ((n + b - 1) / b) < NN_GEMM_TILE_COUNT) {
        /* one more piece on the side whose tiles are longer, else the other */
        int pm = gm + 1, pn = gn + 1;
        while (pm <= m && cut(m, pm) == a) pm++;
        while (pn <= n && cut(n, pn) == b) pn++;
        int ra = pm <= m && tile_ok(cut(m, pm), b, K), rb = pn <= n && tile_ok(a, cut(n, pn), K);
        if (ra && (a >= b || !rb)) gm = pm, a = cut(m, pm);
        else if (rb) gn = pn, b = cut(n, pn);
        else break;
    }
    *tm = a, *tn = b;
}

static void run_tile(const gemm_job *j, int t)
{
    int i0 = t / j->gn * j->tm, j0 = t % j->gn * j->tn;
    int m = imin(j->tm, j->M - i0), n = imin(j->tn, j->N - j0);
    const float *a = j->ta == CblasNoTrans ? j->A + (size_t)i0 * j->lda : j->A + i0;
    const float *b = j->tb == CblasNoTrans ? j->B + j0 : j->B + (size_t)j0 * j->ldb;
    cblas_sgemm(CblasRowMajor, j->ta, j->tb, m, n, j->K, j->alpha, a, j->lda, b, j->ldb, j->beta,
                j->C + (size_t)i0 * j->ldc + j0, j->ldc);
}

/* Takes and computes tiles of product gen (ntiles of them) until none is
 * left; the caller waits for the tiles, never for the workers, so a worker
 * the scheduler wakes late (a loaded machine) costs nothing. */
static void run_tiles(struct nn_gemm_pool *p, unsigned long long gen, int ntiles)
{
    unsigned long long v = atomic_load(&p->next);
    for (;;) {
        if (v >> 32 != gen || (int)(v & 0xffffffffu) >= ntiles) return;
        if (!atomic_compare_exchange_weak(&p->next, &v, v + 1)) continue;
        run_tile(&p->job, (int)(v & 0xffffffffu)); /* not finished: p->job is still ours */
        if (atomic_fetch_add(&p->finished, 1) + 1 == ntiles) {
            pthread_mutex_lock(&p->mu);
            pthread_cond_signal(&p->done);
            pthread_mutex_unlock(&p->mu);
        }
        v = atomic_load(&p->next);
    }
}

static void *worker(void *arg)
{
    struct nn_gemm_pool *p = arg;
    unsigned long seen = 0;
    pthread_mutex_lock(&p->mu);
    for (;;) {
        while (p->gen == seen && !p->stop) pthread_cond_wait(&p->go, &p->mu);
        if (p->stop) break;
        seen = p->gen;
        int ntiles = p->job.ntiles;
        pthread_mutex_unlock(&p->mu);
        run_tiles(p, (unsigned long long)(seen & 0xffffffffu), ntiles);
        pthread_mutex_lock(&p->mu);
    }
    pthread_mutex_unlock(&p->mu);
    return NULL;
}

static void pool_stop(struct nn_gemm_pool *p)
{
    pthread_mutex_lock(&p->mu);
    p->stop = 1;
    pthread_cond_broadcast(&p->go);
    pthread_mutex_unlock(&p->mu);
    for (int i = 0; i < p->started; i++) pthread_join(p->tid[i], NULL);
    pthread_cond_destroy(&p->go);
    pthread_cond_destroy(&p->done);
    pthread_mutex_destroy(&p->mu);
    free(p->tid);
    free(p);
}

int nn_gemm_init(nn_gemm *g, int threads, pg_err *err)
{
    memset(g, 0, sizeof *g);
    if (threads < 1 || threads > 1024)
        return pg_err_fail(err, "gemm: %d threads (expected 1..1024)", threads);
    openblas_set_num_threads(1); /* tiles are single-threaded products */
    g->threads = threads;
    if (threads == 1) return 0;
    struct nn_gemm_pool *p = calloc(1, sizeof *p);
    if (!p || !(p->tid = calloc((size_t)threads - 1, sizeof *p->tid))) {
        free(p);
        return pg_err_fail(err, "gemm: out of memory for a pool of %d threads", threads);
    }
    pthread_mutex_init(&p->mu, NULL);
    pthread_cond_init(&p->go, NULL);
    pthread_cond_init(&p->done, NULL);
    p->nworkers = threads - 1;
    for (; p->started < p->nworkers; p->started++)
        if (pthread_create(&p->tid[p->started], NULL, worker, p) != 0) {
            int which = p->started + 2; /* pool_stop frees p */
            pool_stop(p);
            return pg_err_fail(err, "gemm: cannot start thread %d of %d", which, threads);
        }
    g->pool = p;
    return 0;
}

void nn_gemm_free(nn_gemm *g)
{
    if (!g) return;
    if (g->pool) pool_stop(g->pool);
    memset(g, 0, sizeof *g);
}

int nn_gemm_threads(const nn_gemm *g) { return g && g->threads > 0 ? g->threads : 1; }

void nn_gemm_sgemm(nn_gemm *g, CBLAS_TRANSPOSE ta, CBLAS_TRANSPOSE tb, int M, int N, int K,
                   float alpha, const float *A, int lda, const float *B, int ldb, float beta,
                   float *C, int ldc)
{
    if (M <= 0 || N <= 0) return;
    /* Someone (an executable, another library) may have raised it since:
     * a multithreaded tile would depend on the thread count again. */
    if (openblas_get_num_threads() != 1) openblas_set_num_threads(1);
    gemm_job j = {.ta = ta, .tb = tb, .M = M, .N = N, .K = K, .lda = lda, .ldb = ldb, .ldc = ldc,
                  .alpha = alpha, .beta = beta, .A = A, .B = B, .C = C};
    nn_gemm_tiles(M, N, K, &j.tm, &j.tn);
    j.gn = (N + j.tn - 1) / j.tn;
    j.ntiles = (M + j.tm - 1) / j.tm * j.gn;
    struct nn_gemm_pool *p = g ? g->pool : NULL;
    if (!p || j.ntiles == 1) {
        for (int t = 0; t < j.ntiles; t++) run_tile(&j, t);
        return;
    }
    pthread_mutex_lock(&p->mu);
    p->job = j;
    p->gen++;
    unsigned long long gen = p->gen & 0xffffffffu;
    atomic_store(&p->finished, 0);
    atomic_store(&p->next, gen << 32);
    pthread_cond_broadcast(&p->go);
    pthread_mutex_unlock(&p->mu);
    run_tiles(p, gen, j.ntiles);
    pthread_mutex_lock(&p->mu);
    while (atomic_load(&p->finished) < j.ntiles) pthread_cond_wait(&p->done, &p->mu);
    pthread_mutex_unlock(&p->mu);
}
