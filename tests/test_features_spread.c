/* epr_features_spread: a spread subset of matches (features.h). Known
 * answers on small grids, seeded random sets against the contract's
 * invariants (a prefix of each cell's matches in order, ranks taken in
 * turn, the first ones of the last rank, order kept), every status. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <math.h>
#include <cmocka.h>

#include "epirect/features.h"
#include "testutil.h"

#define NMAX 600
#define CELL 10

static void put(epr_match *m, epr_features_pair *p, size_t i, double x, double y, uint32_t d)
{
    m[i].x0 = x;
    m[i].y0 = y;
    m[i].x1 = x + 1.0;
    m[i].y1 = y;
    p[i].a = (uint32_t)i;
    p[i].b = (uint32_t)(1000 + i);
    p[i].distance = d;
}

static size_t run(epr_match *m, epr_features_pair *p, size_t n, int w, int h, size_t max)
{
    static uint8_t work[4 * (NMAX * 2 + 4000) + 64];
    size_t wb = 0, count = 99;
    assert_int_equal(epr_features_spread_workspace_size(n, w, h, CELL, &wb), EPR_OK);
    assert_true(wb + 1 <= sizeof work);
    /* an odd address: the workspace may have any alignment */
    assert_int_equal(epr_features_spread(m, p, n, w, h, CELL, max, work + 1, wb, &count), EPR_OK);
    return count;
}

/* Two cells: the left one with five matches, the right with two, ranked
 * in order (the distances play no part). */
static void test_spread_known(void **state)
{
    epr_match m[7];
    epr_features_pair p[7];
    size_t k;
    (void)state;
    put(m, p, 0, 1, 1, 30);    /* left cell, rank 0 */
    put(m, p, 1, 2, 2, 10);    /* left, rank 1 */
    put(m, p, 2, 15, 3, 40);   /* right, rank 0 */
    put(m, p, 3, 3, 4, 20);    /* left, rank 2 */
    put(m, p, 4, 4, 5, 30);    /* left, rank 3 */
    put(m, p, 5, 16, 6, 5);    /* right, rank 1 */
    put(m, p, 6, 5, 7, 50);    /* left, rank 4 */
    k = run(m, p, 7, 20, 10, 3);   /* rank 0 (0, 2), then the first of rank 1: 1 */
    assert_int_equal(k, 3);
    assert_int_equal(p[0].a, 0);
    assert_int_equal(p[1].a, 1);
    assert_int_equal(p[2].a, 2);
    assert_true(m[2].x0 == 15.0 && m[2].y0 == 3.0 && m[2].x1 == 16.0);
    put(m, p, 0, 1, 1, 30);
    put(m, p, 1, 2, 2, 10);
    put(m, p, 2, 15, 3, 40);
    k = run(m, p, 7, 20, 10, 5);   /* ranks 0 and 1 (4), then rank 2: 3 */
    assert_int_equal(k, 5);
    assert_int_equal(p[3].a, 3);
    assert_int_equal(p[4].a, 5);
    assert_true(m[4].x0 == 16.0 && m[4].y0 == 6.0);
}

/* Points outside the image go to the nearest cell; pairs may be NULL. */
static void test_spread_edges(void **state)
{
    epr_match m[6];
    epr_features_pair p[6];
    size_t k;
    (void)state;
    put(m, p, 0, -5, -5, 7);   /* left cell (clamped), rank 0 */
    put(m, p, 1, 35, 50, 9);   /* right cell (clamped from x 35, y 50), rank 0 */
    put(m, p, 2, 12, 2, 3);    /* right, rank 1 */
    put(m, p, 3, 0, 0, 9);     /* left, rank 1 */
    put(m, p, 4, 1, 9, 9);     /* left, rank 2 */
    put(m, p, 5, 19, 9, 9);    /* right, rank 2 */
    k = run(m, NULL, 6, 20, 10, 4);
    assert_int_equal(k, 4);
    assert_true(m[0].x0 == -5.0 && m[1].x0 == 35.0 && m[2].x0 == 12.0 && m[3].x0 == 0.0);
    assert_int_equal(p[3].a, 3);   /* pairs untouched */
}

/* n <= max: nothing changes; max 0 keeps nothing. */
static void test_spread_small(void **state)
{
    epr_match m[3], m0[3];
    epr_features_pair p[3], p0[3];
    (void)state;
    put(m, p, 0, 1, 1, 1);
    put(m, p, 1, 2, 1, 2);
    put(m, p, 2, 3, 1, 3);
    memcpy(m0, m, sizeof m);
    memcpy(p0, p, sizeof p);
    assert_int_equal(run(m, p, 3, 20, 10, 3), 3);
    assert_memory_equal(m, m0, sizeof m);
    assert_memory_equal(p, p0, sizeof p);
    assert_int_equal(run(m, p, 3, 20, 10, 0), 0);
    assert_int_equal(run(m, p, 0, 20, 10, 5), 0);
}

/* The grid cell of (x, y), clamped (the contract's). */
static size_t cell_of(double x, double y, size_t gx, size_t gy)
{
    double cx = floor(x / CELL), cy = floor(y / CELL);
    cx = cx < 0 ? 0 : cx > (double)gx - 1 ? (double)gx - 1 : cx;
    cy = cy < 0 ? 0 : cy > (double)gy - 1 ? (double)gy - 1 : cy;
    return (size_t)cy * gx + (size_t)cx;
}

/* Random sets: count = min(n, max); kept in order; per cell a prefix of
 * its matches; cell counts min(total, r) or min(total, r + 1) for one r,
 * the cells at r + 1 those whose match of rank r comes first;
 * deterministic. */
static void check_random(tu_rng *rng, int w, int h)
{
    static epr_match m[NMAX], m0[NMAX];
    static epr_features_pair p[NMAX], p0[NMAX];
    static uint64_t best_dropped[1000], worst_kept[1000];
    static unsigned kept_in[1000], total[1000];
    size_t n = (size_t)(tu_next(rng) % NMAX) + 1, max = (size_t)(tu_next(rng) % (n + 10)), k, i;
    size_t gx = (size_t)(w + CELL - 1) / CELL, gy = (size_t)(h + CELL - 1) / CELL;
    unsigned r = 0xffffffffu;
    int64_t worst_r = -1, best_r = INT64_MAX;   /* -1: no rank r kept */
    uint8_t kept[NMAX];
    for (i = 0; i < n; i++)
        put(m, p, i, tu_uniform(rng, -3, w + 3), tu_uniform(rng, -3, h + 3), (uint32_t)(tu_next(rng) % 40));
    memcpy(m0, m, n * sizeof *m);
    memcpy(p0, p, n * sizeof *p);
    k = run(m, p, n, w, h, max);
    assert_int_equal(k, n < max ? n : max);
    memset(kept, 0, sizeof kept);
    for (i = 0; i < k; i++) {
        assert_true(i == 0 || p[i].a > p[i - 1].a);   /* order kept */
        assert_memory_equal(&m[i], &m0[p[i].a], sizeof *m);
        kept[p[i].a] = 1;
    }
    memset(kept_in, 0, sizeof kept_in);
    memset(total, 0, sizeof total);
    memset(worst_kept, 0, sizeof worst_kept);
    memset(best_dropped, 0xff, sizeof best_dropped);
    for (i = 0; i < n; i++) {
        size_t c = cell_of(m0[i].x0, m0[i].y0, gx, gy);
        uint64_t q = (uint64_t)i;
        total[c]++;
        if (kept[i]) {
            kept_in[c]++;
            worst_kept[c] = q > worst_kept[c] ? q : worst_kept[c];
        } else {
            best_dropped[c] = q < best_dropped[c] ? q : best_dropped[c];
        }
    }
    for (i = 0; i < gx * gy; i++) {
        assert_true(kept_in[i] == 0 || total[i] == kept_in[i] || worst_kept[i] < best_dropped[i]);
        if (kept_in[i] < total[i] && kept_in[i] < r)
            r = kept_in[i];
    }
    for (i = 0; i < gx * gy; i++) {   /* every cell: its first r, r + 1 or all */
        assert_true(kept_in[i] == total[i] || kept_in[i] == r || kept_in[i] == r + 1);
        if (kept_in[i] == r + 1 && (int64_t)worst_kept[i] > worst_r)   /* its rank r kept */
            worst_r = (int64_t)worst_kept[i];
        if (kept_in[i] == r && total[i] > r && (int64_t)best_dropped[i] < best_r)   /* its rank r dropped */
            best_r = (int64_t)best_dropped[i];
    }
    assert_true(worst_r < best_r);   /* of rank r, the first ones */
    memcpy(m, m0, n * sizeof *m);   /* deterministic */
    memcpy(p, p0, n * sizeof *p);
    assert_int_equal(run(m, p, n, w, h, max), k);
    for (i = 0; i < k; i++)
        assert_true(kept[p[i].a]);
}

static void test_spread_random(void **state)
{
    tu_rng rng;
    int t;
    (void)state;
    tu_seed(&rng, 20261215u);
    for (t = 0; t < 300; t++)
        check_random(&rng, 20 + (int)(tu_next(&rng) % 200), 20 + (int)(tu_next(&rng) % 150));
}

static void test_spread_status(void **state)
{
    epr_match m[2];
    epr_features_pair p[2];
    uint8_t work[4 * (600 + 300)];
    size_t count = 7, wb = 0;
    (void)state;
    put(m, p, 0, 1, 1, 1);
    put(m, p, 1, 2, 2, 2);
    assert_int_equal(epr_features_spread_workspace_size(2, 20, 10, CELL, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_spread_workspace_size(EPR_FEATURES_MAX_FEATURES + 1, 20, 10, CELL, &wb),
                     EPR_ERR_SIZE);
    assert_int_equal(epr_features_spread_workspace_size(2, 0, 10, CELL, &wb), EPR_ERR_SIZE);
    assert_int_equal(epr_features_spread_workspace_size(2, 20, 0, CELL, &wb), EPR_ERR_SIZE);
    assert_int_equal(epr_features_spread_workspace_size(2, 20, 10, 0, &wb), EPR_ERR_SIZE);
    assert_int_equal(epr_features_spread_workspace_size(2, 257, 256, 1, &wb), EPR_ERR_SIZE);   /* > 65536 cells */
    assert_int_equal(epr_features_spread_workspace_size(2, 256, 256, 1, &wb), EPR_OK);
    assert_int_equal(epr_features_spread_workspace_size(2, 20, 10, CELL, &wb), EPR_OK);
    assert_true(wb <= sizeof work);
    assert_int_equal(epr_features_spread(m, p, 2, 20, 10, CELL, 1, work, wb, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_spread(m, p, 2, 20, 10, CELL, 1, NULL, wb, &count), EPR_ERR_NULL);
    assert_int_equal(count, 0);
    count = 7;
    assert_int_equal(epr_features_spread(NULL, p, 2, 20, 10, CELL, 1, work, wb, &count), EPR_ERR_NULL);
    assert_int_equal(count, 0);
    assert_int_equal(epr_features_spread(NULL, NULL, 0, 20, 10, CELL, 1, work, wb, &count), EPR_OK);
    assert_int_equal(epr_features_spread(m, p, 2, 20, 10, CELL, 1, work, wb - 1, &count), EPR_ERR_WORKSPACE);
    assert_int_equal(epr_features_spread(m, p, 2, 0, 10, CELL, 1, work, wb, &count), EPR_ERR_SIZE);
    assert_int_equal(epr_features_spread(m, p, EPR_FEATURES_MAX_FEATURES + 1, 20, 10, CELL, 1, work, wb, &count),
                     EPR_ERR_SIZE);
    m[1].y0 = NAN;
    count = 7;
    assert_int_equal(epr_features_spread(m, p, 2, 20, 10, CELL, 1, work, wb, &count), EPR_ERR_NOT_FINITE);
    assert_int_equal(count, 0);
    assert_true(isnan(m[1].y0) && p[0].a == 0 && p[1].a == 1);   /* unchanged */
    m[1].y0 = 2;
    assert_int_equal(epr_features_spread(m, p, 2, 20, 10, CELL, 1, work, wb, &count), EPR_OK);
    assert_int_equal(count, 1);
    assert_int_equal(p[0].a, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spread_known),
        cmocka_unit_test(test_spread_edges),
        cmocka_unit_test(test_spread_small),
        cmocka_unit_test(test_spread_random),
        cmocka_unit_test(test_spread_status),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
