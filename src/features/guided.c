/* Guided re-matching along the epipolar lines of a known F. */
#include <math.h>
#include <string.h>
#include "features_internal.h"
#include "kernel/sampson.h"

epr_status epr_features_guided_config_default(epr_features_guided_config *cfg)
{
    if (!cfg)
        return EPR_ERR_NULL;
    cfg->tolerance = 2.0;
    cfg->ratio = 0.8;
    cfg->max_distance = 64;
    return EPR_OK;
}

static epr_status guided_check(const epr_mat3 *F, const epr_feature *a, size_t na,
                               const epr_feature *b, size_t nb,
                               const epr_features_guided_config *in, epr_features_guided_config *c)
{
    size_t i;
    double fn = 0.0;
    if (!F || !a || !b)
        return EPR_ERR_NULL;
    if (na > EPR_FEATURES_MAX_FEATURES || nb > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    if (in)
        *c = *in;
    else
        epr_features_guided_config_default(c);
    for (i = 0; i < 9; i++) {
        if (!isfinite(F->m[i]))
            return EPR_ERR_NOT_FINITE;
        fn += F->m[i] * F->m[i];
    }
    if (!isfinite(c->tolerance) || !isfinite(c->ratio))
        return EPR_ERR_NOT_FINITE;
    if (!(fn > 0.0))
        return EPR_ERR_RANK;
    if (!(c->tolerance > 0.0) || !(c->ratio > 0.0 && c->ratio <= 1.0) || c->max_distance < 0 ||
        c->max_distance > 256)
        return EPR_ERR_ARG;
    return epr_features_positions_finite(a, na, b, nb);
}

/* Nearest and second-nearest band candidate of one left feature: the
 * terms t of its epipolar line, the best index (nb: none) and distances. */
typedef struct band {
    const double *f;
    const epr_feature *q, *b;
    uint64_t qw[4];
    size_t nb, best;
    epr_k_epi t;
    double tol2;
    uint32_t d1, d2;
} band;

/* Right feature j when it is in the band (squared Sampson distance <= tol2,
 * tested without a division); ties go to the lower index, so the result
 * does not depend on the order in which candidates come. */
static void band_try(band *bd, size_t j)
{
    const double *f = bd->f;
    double x1 = bd->b[j].x, y1 = bd->b[j].y;
    uint32_t d;
    bd->t.e = x1 * bd->t.a0 + y1 * bd->t.a1 + bd->t.a2;
    bd->t.b0 = f[0] * x1 + f[3] * y1 + f[6];
    bd->t.b1 = f[1] * x1 + f[4] * y1 + f[7];
    if (!(bd->t.e * bd->t.e <= bd->tol2 * epr_k_epi_den(&bd->t)))
        return;
    d = epr_features_hamming_w(bd->qw, bd->b[j].desc);
    if (d < bd->d1 || (d == bd->d1 && j < bd->best)) {
        bd->d2 = bd->d1;
        bd->d1 = d;
        bd->best = j;
    } else if (d < bd->d2) {
        bd->d2 = d;
    }
}

static void band_start(band *bd, const epr_feature *q)
{
    bd->t = epr_k_epi_terms(bd->f, q->x, q->y, 0.0, 0.0);
    bd->q = q;
    epr_features_desc_words(q->desc, bd->qw);
    bd->best = bd->nb;
    bd->d1 = 257;
    bd->d2 = 257;
}

/* The right features bucketed by a grid of square cells (side s, origin
 * x0, y0, gx x gy cells): cell c holds order[start[c] .. start[c + 1]),
 * ascending. bmax bounds |(F^T x1)_{0,1}|^2 over the cells' box. all: no
 * grid (every feature is a candidate). */
typedef struct grid {
    double x0, y0, s, bmax;
    int gx, gy, all;
    uint32_t *start, *order;
} grid;

/* Cells of about GRID_PER_CELL features; at most this many cells. */
#define GRID_PER_CELL 4
static size_t grid_cap(size_t nb) { return nb / GRID_PER_CELL + 16; }

static int grid_cell(const grid *g, double x, double y)
{
    int cx = (int)((x - g->x0) / g->s), cy = (int)((y - g->y0) / g->s);
    cx = cx < 0 ? 0 : (cx >= g->gx ? g->gx - 1 : cx);
    cy = cy < 0 ? 0 : (cy >= g->gy ? g->gy - 1 : cy);
    return cx + g->gx * cy;
}

/* Bound of |b|^2, b affine in x1, over the box: |b|^2 is convex, so its
 * largest value is at a corner. */
static double grid_bmax(const double *f, const grid *g)
{
    double m = 0.0;
    int k;
    for (k = 0; k < 4; k++) {
        double x = g->x0 + ((k & 1) ? g->gx * g->s : 0.0), y = g->y0 + ((k & 2) ? g->gy * g->s : 0.0);
        double b0 = f[0] * x + f[3] * y + f[6], b1 = f[1] * x + f[4] * y + f[7];
        if (b0 * b0 + b1 * b1 > m)
            m = b0 * b0 + b1 * b1;
    }
    return m;
}

/* Counting sort of b into cells of about GRID_PER_CELL features, side at
 * least 2 tolerance; g->all when the positions span more than 1e7 px. */
static void grid_build(grid *g, const double *f, const epr_feature *b, size_t nb, double tol,
                       uint32_t *work)
{
    double x1, y1, w, h;
    size_t j, cap = grid_cap(nb), cells;
    memset(g, 0, sizeof *g);
    g->all = 1;
    if (nb == 0)
        return;
    g->x0 = x1 = b[0].x;
    g->y0 = y1 = b[0].y;
    for (j = 1; j < nb; j++) {
        g->x0 = b[j].x < g->x0 ? b[j].x : g->x0;
        g->y0 = b[j].y < g->y0 ? b[j].y : g->y0;
        x1 = b[j].x > x1 ? b[j].x : x1;
        y1 = b[j].y > y1 ? b[j].y : y1;
    }
    w = x1 - g->x0;
    h = y1 - g->y0;
    if (!(w <= 1e7 && h <= 1e7))
        return;
    g->s = sqrt((w + 1.0) * (h + 1.0) / (double)(nb / GRID_PER_CELL + 1));
    g->s = g->s < 2.0 * tol ? 2.0 * tol : (g->s < 1.0 ? 1.0 : g->s);
    for (;;) {
        g->gx = (int)(w / g->s) + 1;
        g->gy = (int)(h / g->s) + 1;
        if ((double)g->gx * (double)g->gy <= (double)cap)
            break;
        g->s *= 1.25;
    }
    cells = (size_t)g->gx * (size_t)g->gy;
    g->start = work;
    g->order = work + cells + 1;
    memset(g->start, 0, (cells + 1) * sizeof *g->start);
    for (j = 0; j < nb; j++)
        g->start[grid_cell(g, b[j].x, b[j].y) + 1]++;
    for (j = 0; j < cells; j++)
        g->start[j + 1] += g->start[j];
    for (j = 0; j < nb; j++)   /* start[c] runs ahead, then is restored */
        g->order[g->start[grid_cell(g, b[j].x, b[j].y)]++] = (uint32_t)j;
    for (j = cells; j > 0; j--)
        g->start[j] = g->start[j - 1];
    g->start[0] = 0;
    g->bmax = grid_bmax(f, g);
    g->all = 0;
}

/* The candidates of bd's left feature: every right feature in the cells
 * within the band. A point within Sampson distance tol has |e| <= tol
 * sqrt(|a|^2 + |b|^2), so it lies within w = tol sqrt(1 + bmax / |a|^2)
 * of the line a in the right image (plus a margin for rounding). Per
 * column of cells (per row when the line is steep) the rows it crosses. */
static void band_grid(band *bd, const grid *g, double tol)
{
    double l2 = bd->t.a0 * bd->t.a0 + bd->t.a1 * bd->t.a1, w, p, q, uo, vo, vmax, hv;
    int steep = fabs(bd->t.a0) > fabs(bd->t.a1), nu, nv, iu;
    size_t j;
    w = g->all || !(l2 > 0.0) ? HUGE_VAL : tol * sqrt(1.0 + g->bmax / l2) * 1.0001 + 1e-3;
    if (!(w < g->s * (g->gx + g->gy))) {
        for (j = 0; j < bd->nb; j++)
            band_try(bd, j);
        return;
    }
    p = steep ? bd->t.a1 : bd->t.a0;   /* the line p u + q v + a2 = 0, |q| >= |p| */
    q = steep ? bd->t.a0 : bd->t.a1;
    uo = steep ? g->y0 : g->x0;
    vo = steep ? g->x0 : g->y0;
    nu = steep ? g->gy : g->gx;
    nv = steep ? g->gx : g->gy;
    vmax = vo + nv * g->s;
    hv = w * sqrt(l2) / fabs(q);
    for (iu = 0; iu < nu; iu++) {
        double va = -(p * (uo + iu * g->s) + bd->t.a2) / q, vb = -(p * (uo + (iu + 1) * g->s) + bd->t.a2) / q;
        double lo = (va < vb ? va : vb) - hv, hi = (va < vb ? vb : va) + hv;
        int r0, r1, r;
        if (!(hi >= vo && lo <= vmax))
            continue;
        r0 = lo <= vo ? 0 : (int)((lo - vo) / g->s);
        r1 = hi >= vmax ? nv - 1 : (int)((hi - vo) / g->s);
        r1 = r1 > nv - 1 ? nv - 1 : r1;
        for (r = r0; r <= r1; r++) {
            int c = steep ? r + g->gx * iu : iu + g->gx * r;
            for (j = g->start[c]; j < g->start[c + 1]; j++)
                band_try(bd, g->order[j]);
        }
    }
}

/* Add (i, j, d) to pairs[*n] (ordered by i): a right feature already
 * claimed keeps the lower distance (the earlier claim on a tie). owned
 * (may be NULL) marks the right features claimed, to skip the search. */
static void claim(epr_features_pair *pairs, size_t *n, size_t capacity, uint8_t *owned, uint32_t i,
                  uint32_t j, uint32_t d)
{
    size_t k = *n;
    if (!owned || owned[j])
        for (k = 0; k < *n && pairs[k].b != j; k++)
            ;
    if (k < *n) {
        if (d >= pairs[k].distance)
            return;
        memmove(&pairs[k], &pairs[k + 1], (*n - k - 1) * sizeof *pairs);
        (*n)--;
    } else if (*n == capacity) {
        return;
    }
    if (owned)
        owned[j] = 1;
    pairs[*n].a = i;
    pairs[*n].b = j;
    pairs[*n].distance = d;
    (*n)++;
}

/* Both entry points: g NULL scans every right feature. */
static void guided_run(const epr_mat3 *F, const epr_feature *a, size_t na, const epr_feature *b,
                       size_t nb, const epr_features_guided_config *c, const grid *g, uint8_t *owned,
                       epr_match *m, epr_features_pair *pairs, size_t capacity, size_t *count)
{
    band bd;
    size_t i, j, n = 0;
    bd.f = F->m;
    bd.b = b;
    bd.nb = nb;
    bd.tol2 = c->tolerance * c->tolerance;
    for (i = 0; i < na && capacity > 0; i++) {
        band_start(&bd, &a[i]);
        if (g)
            band_grid(&bd, g, c->tolerance);
        else
            for (j = 0; j < nb; j++)
                band_try(&bd, j);
        if (bd.best == nb || bd.d1 > (uint32_t)c->max_distance ||
            (bd.d2 <= 256 && !((double)bd.d1 < c->ratio * (double)bd.d2)))
            continue;
        claim(pairs, &n, capacity, owned, (uint32_t)i, (uint32_t)bd.best, bd.d1);
    }
    for (i = 0; m && i < n; i++) {
        m[i].x0 = a[pairs[i].a].x;
        m[i].y0 = a[pairs[i].a].y;
        m[i].x1 = b[pairs[i].b].x;
        m[i].y1 = b[pairs[i].b].y;
    }
    *count = n;
}

epr_status epr_features_match_guided(const epr_mat3 *F, const epr_feature *a, size_t na,
                                     const epr_feature *b, size_t nb,
                                     const epr_features_guided_config *cfg, epr_match *m,
                                     epr_features_pair *pairs, size_t capacity, size_t *count)
{
    epr_features_guided_config c;
    epr_status s;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    if (!pairs)
        return EPR_ERR_NULL;
    s = guided_check(F, a, na, b, nb, cfg, &c);
    if (s != EPR_OK)
        return s;
    guided_run(F, a, na, b, nb, &c, NULL, NULL, m, pairs, capacity, count);
    return EPR_OK;
}

/* Workspace: 3 bytes of alignment slack, the cell starts and the order
 * (uint32), the claimed flags (bytes). */
static size_t grid_bytes(size_t nb)
{
    return 3 + (grid_cap(nb) + 1 + nb) * sizeof(uint32_t) + nb;
}

epr_status epr_features_guided_workspace_size(size_t nb, size_t *bytes)
{
    if (!bytes)
        return EPR_ERR_NULL;
    if (nb > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    *bytes = grid_bytes(nb);
    return EPR_OK;
}

epr_status epr_features_match_guided_grid(const epr_mat3 *F, const epr_feature *a, size_t na,
                                          const epr_feature *b, size_t nb,
                                          const epr_features_guided_config *cfg, void *work,
                                          size_t work_bytes, epr_match *m, epr_features_pair *pairs,
                                          size_t capacity, size_t *count)
{
    epr_features_guided_config c;
    grid g;
    uint32_t *w32;
    uint8_t *owned;
    epr_status s;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    if (!pairs || !work)
        return EPR_ERR_NULL;
    s = guided_check(F, a, na, b, nb, cfg, &c);
    if (s != EPR_OK)
        return s;
    if (work_bytes < grid_bytes(nb))
        return EPR_ERR_WORKSPACE;
    w32 = (uint32_t *)(void *)((uint8_t *)work + ((4 - (uintptr_t)work % 4) % 4));
    owned = (uint8_t *)(w32 + grid_cap(nb) + 1 + nb);
    memset(owned, 0, nb);
    grid_build(&g, F->m, b, nb, c.tolerance, w32);
    guided_run(F, a, na, b, nb, &c, &g, owned, m, pairs, capacity, count);
    return EPR_OK;
}
