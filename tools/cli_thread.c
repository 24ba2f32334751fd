/* Host threads for the CLI (cli_thread.h): a fork-join runner, a pool,
 * and the library calls of match split over the pool. */
#define _POSIX_C_SOURCE 200809L
#include "cli_thread.h"

#include <stdlib.h>
#include <string.h>

/* The switch: POSIX threads when Meson found them (EPR_TOOL_THREADS=1),
 * else every task on the caller, in order. */
#if defined(EPR_TOOL_THREADS) && EPR_TOOL_THREADS
#include <pthread.h>
#include <unistd.h>
#define CLI_THREADS 1
#else
#define CLI_THREADS 0
#endif

int cli_thread_default(void)
{
#if CLI_THREADS && defined(_SC_NPROCESSORS_ONLN)
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    if (n < 1) return 1;
    return n > CLI_THREADS_AUTO_MAX ? CLI_THREADS_AUTO_MAX : (int)n;
#else
    return 1;
#endif
}

#if CLI_THREADS
typedef struct slot {
    cli_task task;
    void *ctx;
    int k;
} slot;

static void *slot_main(void *p)
{
    const slot *s = (const slot *)p;
    s->task(s->ctx, s->k);
    return NULL;
}
#endif

void cli_thread_run(int n, cli_task task, void *ctx)
{
#if CLI_THREADS
    pthread_t th[CLI_THREADS_MAX];
    slot sl[CLI_THREADS_MAX];
    int started[CLI_THREADS_MAX] = {0};
    int k;
    for (k = 1; k < n && k < CLI_THREADS_MAX; k++) {
        sl[k].task = task;
        sl[k].ctx = ctx;
        sl[k].k = k;
        started[k] = pthread_create(&th[k], NULL, slot_main, &sl[k]) == 0;
    }
    if (n > 0) task(ctx, 0);
    for (k = 1; k < n; k++) {
        if (k < CLI_THREADS_MAX && started[k]) (void)pthread_join(th[k], NULL);
        else task(ctx, k);   /* no thread for it: here */
    }
#else
    int k;
    for (k = 0; k < n; k++) task(ctx, k);
#endif
}

/* ---- the pool ---- */

#if CLI_THREADS
struct cli_pool {
    pthread_mutex_t mu;
    pthread_cond_t work, done;   /* a new job; the job's last task done */
    pthread_t th[CLI_THREADS_MAX];
    int nth, quit, n, next, finished;
    unsigned gen;                /* jobs posted */
    cli_task task;
    void *ctx;
};

/* Take the current job's tasks until none is left (mu held on entry and
 * on return). */
static void pool_take(cli_pool *p)
{
    while (p->next < p->n) {
        int k = p->next++;
        (void)pthread_mutex_unlock(&p->mu);
        p->task(p->ctx, k);
        (void)pthread_mutex_lock(&p->mu);
        if (++p->finished == p->n) (void)pthread_cond_signal(&p->done);
    }
}

static void *pool_main(void *arg)
{
    cli_pool *p = (cli_pool *)arg;
    unsigned seen = 0;
    (void)pthread_mutex_lock(&p->mu);
    for (;;) {
        while (!p->quit && p->gen == seen) (void)pthread_cond_wait(&p->work, &p->mu);
        if (p->quit) break;
        seen = p->gen;
        pool_take(p);
    }
    (void)pthread_mutex_unlock(&p->mu);
    return NULL;
}
#endif

cli_pool *cli_pool_start(int threads)
{
#if CLI_THREADS
    cli_pool *p;
    if (threads < 2) return NULL;
    p = (cli_pool *)calloc(1, sizeof *p);
    if (!p) return NULL;
    if (pthread_mutex_init(&p->mu, NULL) != 0) {
        free(p);
        return NULL;
    }
    (void)pthread_cond_init(&p->work, NULL);
    (void)pthread_cond_init(&p->done, NULL);
    if (threads > CLI_THREADS_MAX) threads = CLI_THREADS_MAX;
    while (p->nth < threads - 1 && pthread_create(&p->th[p->nth], NULL, pool_main, p) == 0) p->nth++;
    if (p->nth == 0) {
        cli_pool_stop(p);
        return NULL;
    }
    return p;
#else
    (void)threads;
    return NULL;
#endif
}

void cli_pool_stop(cli_pool *p)
{
#if CLI_THREADS
    int k;
    if (!p) return;
    (void)pthread_mutex_lock(&p->mu);
    p->quit = 1;
    (void)pthread_cond_broadcast(&p->work);
    (void)pthread_mutex_unlock(&p->mu);
    for (k = 0; k < p->nth; k++) (void)pthread_join(p->th[k], NULL);
    (void)pthread_cond_destroy(&p->work);
    (void)pthread_cond_destroy(&p->done);
    (void)pthread_mutex_destroy(&p->mu);
    free(p);
#else
    (void)p;
#endif
}

int cli_pool_threads(const cli_pool *p)
{
#if CLI_THREADS
    return p ? p->nth + 1 : 1;
#else
    (void)p;
    return 1;
#endif
}

void cli_pool_run(cli_pool *p, int n, cli_task task, void *ctx)
{
    int k;
#if CLI_THREADS
    if (p && n > 1) {
        (void)pthread_mutex_lock(&p->mu);
        p->task = task;
        p->ctx = ctx;
        p->n = n;
        p->next = 0;
        p->finished = 0;
        p->gen++;
        (void)pthread_cond_broadcast(&p->work);
        pool_take(p);   /* the caller takes tasks too: a late worker costs nothing */
        while (p->finished < p->n) (void)pthread_cond_wait(&p->done, &p->mu);
        (void)pthread_mutex_unlock(&p->mu);
        return;
    }
#else
    (void)p;
#endif
    for (k = 0; k < n; k++) task(ctx, k);
}

int cli_thread_parts(size_t n, int threads, size_t min_items)
{
    size_t p = min_items ? n / min_items : n;
    if (threads < 1) threads = 1;
    if (threads > CLI_THREADS_MAX) threads = CLI_THREADS_MAX;
    return p < 1 ? 1 : (p < (size_t)threads ? (int)p : threads);
}

void cli_thread_range(size_t n, int parts, int k, size_t *lo, size_t *hi)
{
    *lo = n * (size_t)k / (size_t)parts;
    *hi = n * (size_t)(k + 1) / (size_t)parts;
}

/* ---- guided matching, the left features split ---- */

/* Fewest left features per thread: below, the threads cost more than the
 * bands they share. */
#define GUIDED_MIN 256

/* The parts' works are the caller's (allocated before the job, from its
 * heap, where earlier sections' freed memory is already mapped: a fresh
 * process pays a page fault per first touch, and the workers' own heaps
 * would be fresh in every run). */
typedef struct gpart {
    const epr_mat3 *F;
    const epr_feature *a, *b;
    size_t na, nb, wb;
    int parts;
    void *work[CLI_THREADS_MAX];
    epr_status st[CLI_THREADS_MAX];
} gpart;

static void guided_task(void *ctx, int k)
{
    gpart *g = (gpart *)ctx;
    size_t lo, hi;
    cli_thread_range(g->na, g->parts, k, &lo, &hi);
    g->st[k] = epr_features_match_guided_part(g->F, g->a, g->na, lo, hi - lo, g->b, g->nb, NULL, g->work[k], g->wb);
}

epr_status cli_guided_threads(cli_pool *pool, const epr_mat3 *F, const epr_feature *a, size_t na,
                              const epr_feature *b, size_t nb, epr_match *m, epr_features_pair *pairs,
                              size_t capacity, size_t *count)
{
    gpart g;
    int k, parts = cli_thread_parts(na, cli_pool_threads(pool), GUIDED_MIN);
    epr_status st = EPR_OK;
    if (parts == 1) {   /* one call */
        size_t wb = 0;
        void *work;
        st = epr_features_guided_workspace_size(nb, &wb);
        work = st == EPR_OK ? malloc(wb) : NULL;
        if (st == EPR_OK)
            st = work ? epr_features_match_guided_grid(F, a, na, b, nb, NULL, work, wb, m, pairs, capacity, count)
                      : EPR_ERR_WORKSPACE;
        free(work);
        return st;
    }
    memset(&g, 0, sizeof g);
    g.F = F; g.a = a; g.b = b; g.na = na; g.nb = nb; g.parts = parts;
    st = epr_features_guided_part_workspace_size(na, nb, &g.wb);
    for (k = 0; k < parts && st == EPR_OK; k++)
        if (!(g.work[k] = malloc(g.wb))) st = EPR_ERR_WORKSPACE;
    if (st == EPR_OK) cli_pool_run(pool, parts, guided_task, &g);
    for (k = 0; k < parts && st == EPR_OK; k++) st = g.st[k];
    if (st == EPR_OK)
        st = epr_features_match_guided_join(F, a, na, b, nb, NULL, g.work, (size_t)parts, g.wb, m, pairs, capacity, count);
    else if (count)
        *count = 0;
    for (k = 0; k < parts; k++) free(g.work[k]);
    return st;
}

/* ---- descriptor matches, the left features split ---- */

/* Fewest left features per thread. */
#define MATCH_MIN 128

typedef struct mpart {
    const epr_feature *a, *b;
    size_t na, nb, wb;
    const epr_features_match_config *mc;
    int parts;
    void *work[CLI_THREADS_MAX];
    epr_status st[CLI_THREADS_MAX];
} mpart;

static void match_task(void *ctx, int k)
{
    mpart *p = (mpart *)ctx;
    size_t lo, hi;
    cli_thread_range(p->na, p->parts, k, &lo, &hi);
    p->st[k] = epr_features_match_part(p->a, p->na, lo, hi - lo, p->b, p->nb, p->mc, p->work[k], p->wb);
}

epr_status cli_match_threads(cli_pool *pool, const epr_feature *a, size_t na, const epr_feature *b, size_t nb,
                             const epr_features_match_config *mc, epr_match *m, epr_features_pair *pairs,
                             size_t capacity, size_t *count)
{
    mpart p;
    int k;
    epr_status st;
    memset(&p, 0, sizeof p);
    p.a = a; p.b = b; p.na = na; p.nb = nb; p.mc = mc;
    p.parts = cli_thread_parts(na, cli_pool_threads(pool), MATCH_MIN);
    st = epr_features_match_workspace_size(na, nb, &p.wb);
    if (st != EPR_OK) return st;
    if (p.parts == 1 || (mc && !mc->mutual)) {   /* one call */
        void *work = malloc(p.wb);
        st = work ? epr_features_match_work(a, na, b, nb, mc, work, p.wb, m, pairs, capacity, count) : EPR_ERR_WORKSPACE;
        free(work);
        return st;
    }
    for (k = 0; k < p.parts && st == EPR_OK; k++)   /* the caller's heap, as guided's */
        if (!(p.work[k] = malloc(p.wb))) st = EPR_ERR_WORKSPACE;
    if (st == EPR_OK) cli_pool_run(pool, p.parts, match_task, &p);
    for (k = 0; k < p.parts && st == EPR_OK; k++) st = p.st[k];
    if (st == EPR_OK)
        st = epr_features_match_join(a, na, b, nb, mc, p.work, (size_t)p.parts, p.wb, m, pairs, capacity, count);
    for (k = 0; k < p.parts; k++) free(p.work[k]);
    return st;
}

/* ---- the refinement, the matches split ---- */

/* Fewest matches per part, and parts per thread: a match's refinement
 * takes 1 to 20 steps, so smaller parts than halves even the threads out. */
#define REFINE_MIN 32
#define REFINE_CHUNKS 4

typedef struct rpart {
    const epr_features_refine_config *cfg;
    const epr_features_gray *left, *right;
    const epr_match *in;
    const float *linear;
    size_t n, wb;
    int parts;
    epr_match *out;
    float *ncc;
    uint8_t *kept;
    void *work[CLI_THREADS_MAX];   /* the caller's heap, as guided's */
    epr_status st[CLI_THREADS_MAX];
} rpart;

static void refine_task(void *ctx, int k)
{
    rpart *r = (rpart *)ctx;
    size_t lo, hi, nk = 0;
    cli_thread_range(r->n, r->parts, k, &lo, &hi);
    r->st[k] = epr_features_refine(r->cfg, r->left, r->right, r->in + lo, r->linear ? r->linear + 4 * lo : NULL,
                                   hi - lo, r->work[k], r->wb, r->out + lo, r->ncc ? r->ncc + lo : NULL, r->kept + lo,
                                   &nk);
}

epr_status cli_refine_threads(cli_pool *pool, const epr_features_refine_config *cfg,
                              const epr_features_gray *left, const epr_features_gray *right,
                              const epr_match *in, const float *linear, size_t n, epr_match *out,
                              float *ncc, uint8_t *kept)
{
    rpart r;
    int k;
    epr_status st = EPR_OK;
    if (!out || !kept || (n > 0 && !in)) return EPR_ERR_NULL;
    memset(&r, 0, sizeof r);
    r.cfg = cfg; r.left = left; r.right = right; r.in = in; r.linear = linear; r.n = n;
    r.out = out; r.ncc = ncc; r.kept = kept;
    k = cli_pool_threads(pool);
    r.parts = cli_thread_parts(n, k > 1 ? REFINE_CHUNKS * k : 1, REFINE_MIN);
    st = epr_features_refine_workspace_size(cfg, &r.wb);
    for (k = 0; k < r.parts && st == EPR_OK; k++)
        if (!(r.work[k] = malloc(r.wb ? r.wb : 1))) st = EPR_ERR_WORKSPACE;
    if (st == EPR_OK) cli_pool_run(pool, r.parts, refine_task, &r);
    for (k = 0; k < r.parts && st == EPR_OK; k++) st = r.st[k];
    for (k = 0; k < r.parts; k++) free(r.work[k]);
    return st;
}
