/* Ambiguity of matches along their epipolar lines: whether another right
 * feature that looks alike lies in the band of a match's line (a repeated
 * pattern), testing only the cells of the right features the band crosses. */
#include <math.h>
#include <string.h>
#include "guided_internal.h"
#include "kernel/sampson.h"

epr_status epr_features_ambiguity_config_default(epr_features_ambiguity_config *cfg)
{
    if (!cfg)
        return EPR_ERR_NULL;
    cfg->band = 10.0;
    cfg->near = 4.0;
    cfg->ratio = 0.8;
    cfg->max_distance = 24;
    return EPR_OK;
}

/* Strips as wide as square cells of about AMB_PER_CELL features each over
 * the right features' box, at most amb_strips per orientation, each cut
 * into rows AMB_ROWS times shorter (fewer features tested beyond the
 * band's ends), at most amb_cap cells per orientation. */
#define AMB_PER_CELL 2
#define AMB_ROWS 4
#define AMB_SLACK 64
static size_t amb_strips(size_t nb) { return nb / AMB_PER_CELL + AMB_SLACK; }
static size_t amb_cap(size_t nb) { return AMB_ROWS * amb_strips(nb); }

/* The right features in cells s wide and h high, for one line orientation: n
 * strips along u (x for lines nearer horizontal, y otherwise), each of m
 * cells along v, so that the cells of strip k along v are k m .. k m + m - 1
 * and their features order[start[k m] .. start[k m + m]) lie together.
 * bm[k] bounds |(F^T x1)_{0,1}|^2 over strip k. */
typedef struct amb_axis {
    int n, m, vi;
    double u0, v0;
    uint32_t *start, *order;
    double *bm;
} amb_axis;

/* all: no cells (every feature is tested). rec[4 j ..] holds right
 * feature j's x, y and the squares of its terms b0, b1 (they depend on F
 * only): the band test then takes the denominator's sum in its order. */
typedef struct amb_grid {
    double s, is, h, ih;
    int all;
    double *rec;
    amb_axis ax[2];
} amb_grid;

/* The cell of coordinate t along an axis from t0 (clamped to 0..n-1, in
 * doubles first: t may be far outside). The same rounding when filled and
 * when searched, and monotone in t. */
static int amb_idx(double t, double t0, double is, int n)
{
    double r = (t - t0) * is;
    if (!(r >= 0.0))
        return 0;
    return r >= (double)n ? n - 1 : (int)r;
}

static size_t amb_cell(const amb_grid *g, const amb_axis *x, const epr_feature *f)
{
    double u = x->vi ? f->x : f->y, v = x->vi ? f->y : f->x;
    return (size_t)amb_idx(u, x->u0, g->is, x->n) * (size_t)x->m + (size_t)amb_idx(v, x->v0, g->ih, x->m);
}

/* Bound of |b|^2, b = (F^T x1)_{0,1} affine in x1, over the box of centre
 * (cx, cy) and half-sides (hx, hy): each |b_i| is at most its value at
 * the centre plus the half-sides times its slopes. */
static double amb_bound(const double *f, double cx, double cy, double hx, double hy)
{
    double b0 = fabs(f[0] * cx + f[3] * cy + f[6]) + fabs(f[0]) * hx + fabs(f[3]) * hy;
    double b1 = fabs(f[1] * cx + f[4] * cy + f[7]) + fabs(f[1]) * hx + fabs(f[4]) * hy;
    return b0 * b0 + b1 * b1;
}

/* Counting sort of b into x's cells, and the strips' bounds. */
static void amb_fill(const amb_grid *g, amb_axis *x, const double *f, const epr_feature *b, size_t nb)
{
    size_t j, cells = (size_t)x->n * (size_t)x->m;
    int k;
    memset(x->start, 0, (cells + 1) * sizeof *x->start);
    for (j = 0; j < nb; j++)
        x->start[amb_cell(g, x, &b[j]) + 1]++;
    for (j = 0; j < cells; j++)
        x->start[j + 1] += x->start[j];
    for (j = 0; j < nb; j++)   /* start[c] runs ahead, then is restored */
        x->order[x->start[amb_cell(g, x, &b[j])]++] = (uint32_t)j;
    for (j = cells; j > 0; j--)
        x->start[j] = x->start[j - 1];
    x->start[0] = 0;
    for (k = 0; k < x->n; k++) {
        double cu = x->u0 + (k + 0.5) * g->s, cv = x->v0 + 0.5 * x->m * g->h;
        double hu = 0.5 * g->s, hv = 0.5 * x->m * g->h;
        x->bm[k] = x->vi ? amb_bound(f, cu, cv, hu, hv) : amb_bound(f, cv, cu, hv, hu);
    }
}

/* Both orientations' cells of b (axis 1: u = y), carved from w32 and bm;
 * g->all when there is no feature or a position is beyond 1e7 px. */
static void amb_build(amb_grid *g, const double *f, const epr_feature *b, size_t nb, uint32_t *w32, double *bm)
{
    double x0, y0, x1, y1;
    size_t j, cap = amb_cap(nb);
    int nx, ny, mx, my;
    memset(g, 0, sizeof *g);
    g->all = 1;
    g->rec = bm + 2 * amb_strips(nb);
    x0 = y0 = HUGE_VAL;
    x1 = y1 = -HUGE_VAL;
    for (j = 0; j < nb; j++) {   /* the records, and the features' box */
        double x = b[j].x, y = b[j].y, b0 = f[0] * x + f[3] * y + f[6], b1 = f[1] * x + f[4] * y + f[7];
        double *r = g->rec + 4 * j;
        r[0] = x;
        r[1] = y;
        r[2] = b0 * b0;
        r[3] = b1 * b1;
        if (x < x0) x0 = x;
        if (x > x1) x1 = x;
        if (y < y0) y0 = y;
        if (y > y1) y1 = y;
    }
    if (nb == 0 || !(x0 >= -1e7 && y0 >= -1e7 && x1 <= 1e7 && y1 <= 1e7))
        return;
    g->s = sqrt((x1 - x0 + 1.0) * (y1 - y0 + 1.0) / (double)(nb / AMB_PER_CELL + 1));
    for (;;) {   /* grown until the cells fit (w / s <= sqrt(w nb): no int overflow) */
        g->h = g->s / AMB_ROWS;
        nx = (int)((x1 - x0) / g->s) + 1;
        ny = (int)((y1 - y0) / g->s) + 1;
        mx = (int)((x1 - x0) / g->h) + 1;
        my = (int)((y1 - y0) / g->h) + 1;
        if ((size_t)nx <= amb_strips(nb) && (size_t)ny <= amb_strips(nb) && (double)nx * (double)my <= (double)cap &&
            (double)ny * (double)mx <= (double)cap)
            break;
        g->s *= 1.25;
    }
    g->is = 1.0 / g->s;
    g->ih = 1.0 / g->h;
    for (j = 0; j < 2; j++) {
        amb_axis *x = &g->ax[j];
        x->vi = j == 0;
        x->n = j == 0 ? nx : ny;
        x->m = j == 0 ? my : mx;
        x->u0 = j == 0 ? x0 : y0;
        x->v0 = j == 0 ? y0 : x0;
        x->start = w32 + j * (cap + 1 + nb);
        x->order = x->start + cap + 1;
        x->bm = bm + j * amb_strips(nb);
        amb_fill(g, x, f, b, nb);
    }
    g->all = 0;
}

/* Candidates whose Hamming distances are taken at once. */
#define AMB_BATCH 16

/* One match: the terms of its left feature's line, its right feature's
 * position, the left descriptor's words, the match's own distance, the
 * candidates waiting for their distances (cand[nc]) and the nearest of
 * those taken (s). */
typedef struct amb_one {
    const double *rec;
    const epr_feature *b;
    const epr_features_ambiguity_config *c;
    double a0, a1, a2, l2, bx, by, t2, near2;
    uint64_t qw[4];
    uint32_t d1, nb, nc, cand[AMB_BATCH];
    int popcnt;
    epr_fguided s;
} amb_one;

/* Whether right feature j is another one in the band: squared Sampson
 * distance e^2 / den at most t2, den = a0^2 + a1^2 + b0^2 + b1^2 summed in
 * that order (as epr_k_epi_den), so the same test bit for bit. */
static int amb_in(const amb_one *o, uint32_t j)
{
    const double *r = o->rec + 4 * (size_t)j;
    double e = o->a0 * r[0] + o->a1 * r[1] + o->a2, dx, dy;
    if (!(e * e <= o->t2 * (o->l2 + r[2] + r[3])))
        return 0;
    dx = r[0] - o->bx;
    dy = r[1] - o->by;
    return dx * dx + dy * dy > o->near2;
}

/* The distances of the waiting candidates into o->s; whether the nearest
 * so far looks alike (a nearer one only more so: the test below is
 * monotone in the distance, so the nearest decides). */
static int amb_flush(amb_one *o)
{
    uint32_t i;
#if EPR_FEATURES_HAVE_POPCNT
    if (o->popcnt)
        epr_features_guided_take_popcnt(&o->s, o->qw, o->b, o->cand, o->nc);
    else
#endif
        for (i = 0; i < o->nc; i++)
            epr_features_guided_take(&o->s, epr_features_hamming_w(o->qw, o->b[o->cand[i]].desc), o->cand[i]);
    o->nc = 0;
    return o->s.best < o->nb &&
           (o->s.d1 <= (uint32_t)o->c->max_distance || !((double)o->d1 < o->c->ratio * (double)o->s.d1));
}

/* Right feature j, when in the band, a candidate; whether a full batch
 * looked alike. */
static int amb_try(amb_one *o, uint32_t j)
{
    if (!amb_in(o, j))
        return 0;
    o->cand[o->nc++] = j;
    return o->nc == AMB_BATCH && amb_flush(o);
}

/* Whether o's match is ambiguous: the strips of the axis nearer the line
 * (v = al + be u), in each the cells within the band's range along v. A
 * point within Sampson distance T has |e| <= T sqrt(l2 + B) (l2 = |a|^2, B
 * bounding |b|^2 over the strip), so lies within that over |q| along v of
 * the line, plus margins (a relative 1e-4 and 1e-3 px) far above rounding. */
static int amb_scan(amb_one *o, const amb_grid *g, size_t nb)
{
    double l2 = o->l2, p, q, al, be, c1, c2, t = sqrt(o->t2);
    int steep = fabs(o->a0) > fabs(o->a1), k;
    const amb_axis *x = &g->ax[steep];
    size_t j;
    if (g->all || !(l2 > 0.0)) {
        for (j = 0; j < nb; j++)
            if (amb_try(o, (uint32_t)j))
                return 1;
        return amb_flush(o);
    }
    p = steep ? o->a1 : o->a0;   /* the line p u + q v + a2 = 0, |q| >= |p| */
    q = steep ? o->a0 : o->a1;
    al = -o->a2 / q;
    be = -p / q;
    c1 = t * 1.0001 / fabs(q);
    c2 = 1e-3 * sqrt(l2) / fabs(q);
    for (k = 0; k < x->n; k++) {
        double va = al + be * (x->u0 + k * g->s), vb = al + be * (x->u0 + (k + 1) * g->s);
        double hv = c1 * sqrt(l2 + x->bm[k]) + c2, lo = (va < vb ? va : vb) - hv, hi = (va < vb ? vb : va) + hv;
        uint32_t i, ie;
        if (!(hi >= x->v0 && lo <= x->v0 + x->m * g->h))
            continue;
        i = x->start[(size_t)k * (size_t)x->m + (size_t)amb_idx(lo, x->v0, g->ih, x->m)];
        ie = x->start[(size_t)k * (size_t)x->m + (size_t)amb_idx(hi, x->v0, g->ih, x->m) + 1];
        for (; i < ie; i++)
            if (amb_try(o, x->order[i]))
                return 1;
    }
    return amb_flush(o);
}

epr_status epr_features_ambiguity_check(const epr_mat3 *F, const epr_feature *a, size_t na, const epr_feature *b,
                                        size_t nb, const epr_features_pair *pairs, size_t n,
                                        const epr_features_ambiguity_config *c)
{
    size_t i;
    double fn = 0.0;
    if (na > EPR_FEATURES_MAX_FEATURES || nb > EPR_FEATURES_MAX_FEATURES || n > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    if (epr_features_F_norm2(F, &fn) != EPR_OK)
        return EPR_ERR_NOT_FINITE;
    if (!isfinite(c->band) || !isfinite(c->near) || !isfinite(c->ratio))
        return EPR_ERR_NOT_FINITE;
    if (!(fn > 0.0))
        return EPR_ERR_RANK;
    if (!(c->band > 0.0) || !(c->near >= 0.0) || !(c->ratio > 0.0 && c->ratio <= 1.0) || c->max_distance < 0 ||
        c->max_distance > 256)
        return EPR_ERR_ARG;
    for (i = 0; i < n; i++)
        if (pairs[i].a >= na || pairs[i].b >= nb)
            return EPR_ERR_ARG;
    return epr_features_positions_finite(a, na, b, nb);
}

/* Workspace: 7 bytes of alignment slack, the grid, per orientation the
 * strips' bounds (double), the features' records (4 doubles each), per
 * orientation the cell starts and the order (32-bit words). */
static size_t amb_words(size_t nb) { return 2 * amb_strips(nb) + 4 * nb; }
static size_t amb_bytes(size_t nb)
{
    return 7 + sizeof(amb_grid) + amb_words(nb) * sizeof(double) + 2 * (amb_cap(nb) + 1 + nb) * sizeof(uint32_t);
}

epr_status epr_features_ambiguity_workspace_size(size_t nb, size_t *bytes)
{
    epr_status s = !bytes ? EPR_ERR_NULL : (nb > EPR_FEATURES_MAX_FEATURES ? EPR_ERR_SIZE : EPR_OK);
    if (s == EPR_OK)
        *bytes = amb_bytes(nb);
    return s;
}

epr_status epr_features_ambiguous(const epr_mat3 *F, const epr_feature *a, size_t na, const epr_feature *b,
                                  size_t nb, const epr_features_pair *pairs, size_t n,
                                  const epr_features_ambiguity_config *cfg, void *work, size_t work_bytes,
                                  uint8_t *ambiguous, size_t *count)
{
    epr_features_ambiguity_config c;
    amb_grid *g;
    amb_one o;
    epr_status s;
    size_t i;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    if (!F || !a || !b || !pairs || !work || !ambiguous)
        return EPR_ERR_NULL;
    if (cfg)
        c = *cfg;
    else
        epr_features_ambiguity_config_default(&c);
    s = epr_features_ambiguity_check(F, a, na, b, nb, pairs, n, &c);
    if (s != EPR_OK)
        return s;
    if (work_bytes < amb_bytes(nb))
        return EPR_ERR_WORKSPACE;
    g = (amb_grid *)(void *)((uint8_t *)work + ((8 - (uintptr_t)work % 8) % 8));
    amb_build(g, F->m, b, nb, (uint32_t *)(void *)((double *)(void *)(g + 1) + amb_words(nb)),
              (double *)(void *)(g + 1));
    o.rec = g->rec;
    o.b = b;
    o.c = &c;
    o.t2 = c.band * c.band;
    o.near2 = c.near * c.near;
    o.nb = (uint32_t)nb;
    o.popcnt = epr_features_kernel_available(EPR_FEATURES_KERNEL_POPCNT);
    for (i = 0; i < n; i++) {
        const epr_feature *fa = &a[pairs[i].a], *fb = &b[pairs[i].b];
        epr_k_epi t = epr_k_epi_terms(F->m, fa->x, fa->y, 0.0, 0.0);
        o.a0 = t.a0;
        o.a1 = t.a1;
        o.a2 = t.a2;
        o.l2 = t.a0 * t.a0 + t.a1 * t.a1;
        o.bx = fb->x;
        o.by = fb->y;
        epr_features_desc_words(fa->desc, o.qw);
        o.d1 = epr_features_hamming_w(o.qw, fb->desc);
        o.nc = 0;
        o.s.best = o.nb;
        o.s.d1 = o.s.d2 = 257;
        ambiguous[i] = (uint8_t)amb_scan(&o, g, nb);
        *count += ambiguous[i];
    }
    return EPR_OK;
}
