/* Host threads for the CLI. The library has none and keeps no state
 * between calls (no globals), so independent library calls may run at
 * once, each with its own workspace; outputs written by index and merged
 * in a fixed order give the same bytes for any thread count. Built
 * without thread support (Meson's dependency('threads') not found), the
 * tasks run one after the other on the caller. */
#ifndef EPIRECT_CLI_THREAD_H
#define EPIRECT_CLI_THREAD_H

#include <stddef.h>
#include "epirect/epirect.h"

/* Most threads --threads takes, and most the default takes. */
#define CLI_THREADS_MAX 16
#define CLI_THREADS_AUTO_MAX 4

/* The default thread count: the online cores, 1..CLI_THREADS_AUTO_MAX
 * (1 without thread support). */
int cli_thread_default(void);

/* task(ctx, k) for k = 0..n-1, at once (task 0 on the caller, the others
 * on threads of their own, at most CLI_THREADS_MAX at once); a task whose
 * thread cannot start (or past that count) runs on the caller. Returns
 * once every task is done. */
typedef void (*cli_task)(void *ctx, int k);
void cli_thread_run(int n, cli_task task, void *ctx);

/* A pool of threads - 1 workers for many jobs (cli_pool_run); NULL when
 * threads < 2, without thread support or when no worker starts: NULL
 * runs everything on the caller. cli_pool_stop(NULL) is a no-op. */
typedef struct cli_pool cli_pool;
cli_pool *cli_pool_start(int threads);
void cli_pool_stop(cli_pool *p);
/* Threads of p, the caller included (1 for NULL). */
int cli_pool_threads(const cli_pool *p);
/* task(ctx, k) for k = 0..n-1, each once, taken in turn by the caller and
 * the workers as they come free (which thread runs which k varies: the
 * tasks' results must not depend on it); returns once every task is done.
 * One job at a time: not from inside a task. */
void cli_pool_run(cli_pool *p, int n, cli_task task, void *ctx);

/* Parts of n items for `threads` threads, each of at least min_items
 * (1..threads; 1 when n is small), and part k's range [*lo, *hi) of
 * parts contiguous ones. */
int cli_thread_parts(size_t n, int threads, size_t min_items);
void cli_thread_range(size_t n, int parts, int k, size_t *lo, size_t *hi);

/* epr_features_match_guided_grid (default config) over the pool's
 * threads, the left features split in contiguous parts
 * (epr_features_match_guided_part, then _join): the same m, pairs and
 * count as one call. */
epr_status cli_guided_threads(cli_pool *pool, const epr_mat3 *F, const epr_feature *a, size_t na,
                              const epr_feature *b, size_t nb, epr_match *m, epr_features_pair *pairs,
                              size_t capacity, size_t *count);

/* epr_features_match_work over the pool's threads: the left features in
 * contiguous parts (epr_features_match_part), joined in order
 * (epr_features_match_join): the same m, pairs and count as one call. */
epr_status cli_match_threads(cli_pool *pool, const epr_feature *a, size_t na, const epr_feature *b, size_t nb,
                             const epr_features_match_config *mc, epr_match *m, epr_features_pair *pairs,
                             size_t capacity, size_t *count);

/* epr_features_refine over the pool's threads (contiguous parts of the n
 * matches, each with its own workspace): the same out, ncc and kept as
 * one call (each match's refinement depends only on its own inputs). */
epr_status cli_refine_threads(cli_pool *pool, const epr_features_refine_config *cfg,
                              const epr_features_gray *left, const epr_features_gray *right,
                              const epr_match *in, const float *linear, size_t n, epr_match *out,
                              float *ncc, uint8_t *kept);

#endif
