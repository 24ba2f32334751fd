/* A spread subset of matches (epr_features_spread in features.h): after
 * guided matching a textured pair has several hundred matches along F,
 * far more than a rectification needs; each one costs a refinement on the
 * pixels, a share of two robust fits and of the ambiguity check. Ranks
 * per grid cell keep the subset spread over the left image, as the
 * rectifier's accuracy needs; within a cell the caller's order decides
 * (guided matches come by left feature: pyramid level, then detector
 * score). Why not the lowest descriptor distance first: on a chessboard
 * scene the board's crisp corners have the lowest distances and crowd
 * out the background, so that the ambiguity check of `epirect match` no
 * longer sees the board's look-alikes against the background's F
 * (tools/bench/MATCHER.md). */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "epirect/features.h"

/* Most cells accepted. */
#define SPREAD_MAX_CELLS ((size_t)1 << 16)

/* The grid of cell x cell px cells over width x height: its number of
 * cells (*gx columns), 0 when out of range. */
static size_t grid_cells(int width, int height, int cell, size_t *gx)
{
    size_t gy;
    if (width < 1 || height < 1 || cell < 1)
        return 0;
    *gx = ((size_t)width + (size_t)cell - 1) / (size_t)cell;
    gy = ((size_t)height + (size_t)cell - 1) / (size_t)cell;
    return *gx * gy > SPREAD_MAX_CELLS ? 0 : *gx * gy;
}

epr_status epr_features_spread_workspace_size(size_t n, int width, int height, int cell, size_t *bytes)
{
    size_t gx = 0, cells = grid_cells(width, height, cell, &gx);
    if (!bytes)
        return EPR_ERR_NULL;
    if (n > EPR_FEATURES_MAX_FEATURES || cells == 0)
        return EPR_ERR_SIZE;
    /* cell counts, ranks, rank histogram; + 3: alignment */
    *bytes = sizeof(uint32_t) * (cells + 2 * n + 1) + 3;
    return EPR_OK;
}

/* Index of the cell of (x, y), clamped to the grid (gx x gy). */
static size_t cell_of(double x, double y, int cell, size_t gx, size_t gy)
{
    double cx = floor(x / cell), cy = floor(y / cell);
    cx = cx < 0.0 ? 0.0 : cx > (double)(gx - 1) ? (double)(gx - 1) : cx;
    cy = cy < 0.0 ? 0.0 : cy > (double)(gy - 1) ? (double)(gy - 1) : cy;
    return (size_t)cy * gx + (size_t)cx;
}

static epr_status spread_check(const epr_match *m, size_t n, const void *work, const size_t *count)
{
    size_t i;
    if (!count || !work || (n > 0 && !m))
        return EPR_ERR_NULL;
    if (n > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    for (i = 0; i < n; i++)
        if (!isfinite(m[i].x0) || !isfinite(m[i].y0))
            return EPR_ERR_NOT_FINITE;
    return EPR_OK;
}

epr_status epr_features_spread(epr_match *m, epr_features_pair *pairs, size_t n, int width, int height,
                               int cell, size_t max, void *work, size_t work_bytes, size_t *count)
{
    size_t gx = 0, cells = grid_cells(width, height, cell, &gx), need = 0, i, j, r = 0, below = 0, take;
    uint32_t *cnt, *rank, *ranks;
    epr_status st;
    if (count)
        *count = 0;
    st = spread_check(m, n, work, count);
    if (st != EPR_OK)
        return st;
    st = epr_features_spread_workspace_size(n, width, height, cell, &need);
    if (st != EPR_OK)
        return st;
    if (work_bytes < need)
        return EPR_ERR_WORKSPACE;
    if (n <= max) {
        *count = n;
        return EPR_OK;
    }
    cnt = (uint32_t *)(void *)((uint8_t *)work + ((4 - (uintptr_t)work % 4) % 4));
    rank = cnt + cells;
    ranks = rank + n;
    memset(cnt, 0, cells * sizeof *cnt);
    memset(ranks, 0, (n + 1) * sizeof *ranks);
    for (i = 0; i < n; i++) {
        rank[i] = cnt[cell_of(m[i].x0, m[i].y0, cell, gx, cells / gx)]++;
        ranks[rank[i]]++;
    }
    while (below + ranks[r] < max)   /* ranks below r all kept; rank r in part */
        below += ranks[r++];
    take = max - below;
    for (i = j = 0; i < n; i++)
        if (rank[i] < r || (rank[i] == r && take > 0 && take--)) {
            m[j] = m[i];
            if (pairs)
                pairs[j] = pairs[i];
            j++;
        }
    *count = j;
    return EPR_OK;
}
