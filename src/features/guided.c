/* Guided re-matching along the epipolar lines of a known F. */
#include <math.h>
#include <string.h>
#include "guided_internal.h"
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
    double fn = 0.0;
    if (!F || !a || !b)
        return EPR_ERR_NULL;
    if (na > EPR_FEATURES_MAX_FEATURES || nb > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    if (in)
        *c = *in;
    else
        epr_features_guided_config_default(c);
    if (epr_features_F_norm2(F, &fn) != EPR_OK)
        return EPR_ERR_NOT_FINITE;
    if (!isfinite(c->tolerance) || !isfinite(c->ratio))
        return EPR_ERR_NOT_FINITE;
    if (!(fn > 0.0))
        return EPR_ERR_RANK;
    if (!(c->tolerance > 0.0) || !(c->ratio > 0.0 && c->ratio <= 1.0) || c->max_distance < 0 ||
        c->max_distance > 256)
        return EPR_ERR_ARG;
    return epr_features_positions_finite(a, na, b, nb);
}

/* Candidates whose Hamming distances are taken at once (at least), and
 * room for the candidates waiting: the SIMD strip scans take a chunk of
 * up to BAND_CAP - nc entries at once and store whole registers (slack). */
#define BAND_BATCH 16
#if EPR_FEATURES_HAVE_AVX2 && EPR_FEATURES_HAVE_AVX512
#define BAND_CAP 32
#define BAND_SLACK 16
#else
#define BAND_CAP BAND_BATCH
#define BAND_SLACK 0
#endif

/* One left feature's band: the terms a0, a1, a2 of its epipolar line, its
 * descriptor words, the candidates found so far (cand[nc], waiting for
 * their distances) and the nearest of those taken (s). */
typedef struct band {
    const double *f;
    const epr_feature *b;
    uint64_t qw[4];
    size_t nb;
    double a0, a1, a2, tol2, tol2l2;
    int popcnt;
#if EPR_FEATURES_HAVE_AVX2 && EPR_FEATURES_HAVE_AVX512
    int simd;   /* 2 AVX-512, 1 AVX2, 0 the portable strip scan */
#endif
    epr_fguided s;
    uint32_t nc, cand[BAND_CAP + BAND_SLACK];
} band;

/* The distances of the waiting candidates into bd->s. */
static void band_flush(band *bd)
{
    uint32_t i;
#if EPR_FEATURES_HAVE_POPCNT
    if (bd->popcnt) {
        epr_features_guided_take_popcnt(&bd->s, bd->qw, bd->b, bd->cand, bd->nc);
        bd->nc = 0;
        return;
    }
#endif
    for (i = 0; i < bd->nc; i++)
        epr_features_guided_take(&bd->s, epr_features_hamming_w(bd->qw, bd->b[bd->cand[i]].desc), bd->cand[i]);
    bd->nc = 0;
}

/* Whether (x1, y1) is in the band of the line (a0, a1, a2): squared
 * Sampson distance <= t2, tested without a division; e^2 <= tl = t2 (a0^2
 * + a1^2) accepts at once (the denominator's sum starts with those terms,
 * so it is no smaller as rounded). */
static inline int band_in(const double *f, double a0, double a1, double a2, double t2, double tl, double x1,
                          double y1)
{
    epr_k_epi t;
    double e = x1 * a0 + y1 * a1 + a2;
    if (e * e <= tl)
        return 1;
    t.a0 = a0;
    t.a1 = a1;
    t.b0 = f[0] * x1 + f[3] * y1 + f[6];
    t.b1 = f[1] * x1 + f[4] * y1 + f[7];
    return e * e <= t2 * epr_k_epi_den(&t);
}

/* Right feature j at (x1, y1), when in the band: a candidate. */
static void band_try(band *bd, uint32_t j, double x1, double y1)
{
    if (!band_in(bd->f, bd->a0, bd->a1, bd->a2, bd->tol2, bd->tol2l2, x1, y1))
        return;
    bd->cand[bd->nc++] = j;
    if (bd->nc == BAND_BATCH)
        band_flush(bd);
}

static void band_start(band *bd, const epr_feature *q)
{
    epr_k_epi t = epr_k_epi_terms(bd->f, q->x, q->y, 0.0, 0.0);
    bd->a0 = t.a0;
    bd->a1 = t.a1;
    bd->a2 = t.a2;
    bd->tol2l2 = bd->tol2 * (t.a0 * t.a0 + t.a1 * t.a1);
    epr_features_desc_words(q->desc, bd->qw);
    bd->s.best = (uint32_t)bd->nb;
    bd->s.d1 = 257;
    bd->s.d2 = 257;
    bd->nc = 0;
}

/* The right features bucketed for one line direction: strips of width w
 * along u (u = x for lines closer to horizontal, u = y otherwise), each cut
 * into m rows of height h along v (the other coordinate) and sorted by v:
 * cell k m + r holds order[start[k m + r] .. start[k m + r + 1]), so
 * strip k is order[start[k m] .. start[k m + m]), ascending in v (the cell
 * index is monotone in v); pos[2 i], pos[2 i + 1] are the x, y of
 * order[i], v is pos[2 i + vi]. bm[k] bounds |(F^T x1)_{0,1}|^2 over strip
 * k. Cells are found by multiplying with iw = 1 / w, ih = 1 / h, the same
 * rounding when built and when searched. */
typedef struct strips {
    double u0, v0, w, h, iw, ih;
    int n, m, vi;
    uint32_t *start, *order;
    float *pos;
    double *bm;
} strips;

/* Both directions (st[1]: u = y); all: no buckets (every feature is a
 * candidate). */
typedef struct grid {
    double bmax, span;
    int all;
    strips st[2];
} grid;

/* Strips STRIP_WIDTH times as wide as square cells of about GRID_PER_CELL
 * features (wider: fewer strips per line, narrower: fewer features beside
 * a sloped band; 1.5 is the least work over the books and synth pairs),
 * cut into STRIP_ROWS rows per cell side: at most grid_cap cells and
 * strip_cap strips per direction. */
#define GRID_PER_CELL 4
#define STRIP_WIDTH 1.5
#define STRIP_ROWS 4
static size_t strip_cap(size_t nb) { return nb / GRID_PER_CELL + 16; }
static size_t grid_cap(size_t nb) { return STRIP_ROWS * strip_cap(nb); }

static int strips_row(const strips *t, double v)
{
    int r = (int)((v - t->v0) * t->ih);
    return r < 0 ? 0 : (r >= t->m ? t->m - 1 : r);
}

static int strips_cell(const strips *t, const epr_feature *f)
{
    double u = t->vi ? f->x : f->y, v = t->vi ? f->y : f->x;
    int k = (int)((u - t->u0) * t->iw);
    k = k < 0 ? 0 : (k >= t->n ? t->n - 1 : k);
    return strips_row(t, v) + t->m * k;
}

/* Bound of |b|^2, b affine in x1, over the box [x0, x1] x [y0, y1]: |b|^2
 * is convex, so its largest value is at a corner. */
static double box_bmax(const double *f, double x0, double y0, double x1, double y1)
{
    double m = 0.0;
    int k;
    for (k = 0; k < 4; k++) {
        double x = (k & 1) ? x1 : x0, y = (k & 2) ? y1 : y0;
        double b0 = f[0] * x + f[3] * y + f[6], b1 = f[1] * x + f[4] * y + f[7];
        if (b0 * b0 + b1 * b1 > m)
            m = b0 * b0 + b1 * b1;
    }
    return m;
}

/* Whether entry i of t sorts after entry j: by v, then by index (a total
 * order, so the result is unique). */
static int strips_after(const strips *t, uint32_t i, uint32_t j)
{
    float vi = t->pos[2 * i + t->vi], vj = t->pos[2 * j + t->vi];
    return vi > vj || (vi == vj && t->order[i] > t->order[j]);
}

static void strips_swap(strips *t, uint32_t i, uint32_t j)
{
    uint32_t o = t->order[i];
    float x = t->pos[2 * i], y = t->pos[2 * i + 1];
    t->order[i] = t->order[j];
    t->pos[2 * i] = t->pos[2 * j];
    t->pos[2 * i + 1] = t->pos[2 * j + 1];
    t->order[j] = o;
    t->pos[2 * j] = x;
    t->pos[2 * j + 1] = y;
}

/* Heap sort of the entries [lo, lo + n) (O(n log n) however they cluster,
 * no memory): sift entry lo + r down the heap of n. */
static void strips_sift(strips *t, uint32_t lo, uint32_t r, uint32_t n)
{
    for (;;) {
        uint32_t c = 2 * r + 1;
        if (c >= n)
            return;
        if (c + 1 < n && strips_after(t, lo + c + 1, lo + c))
            c++;
        if (!strips_after(t, lo + c, lo + r))
            return;
        strips_swap(t, lo + r, lo + c);
        r = c;
    }
}

static void strips_sort(strips *t, uint32_t lo, uint32_t n)
{
    uint32_t r;
    for (r = n / 2; r-- > 0;)
        strips_sift(t, lo, r, n);
    for (r = n; r-- > 1;) {
        strips_swap(t, lo, lo + r);
        strips_sift(t, lo, 0, r);
    }
}

/* Counting sort of b into t's cells, the positions, a sort by v within
 * each cell, the strips' bounds. */
static void strips_fill(strips *t, const double *f, const epr_feature *b, size_t nb)
{
    size_t j, cells = (size_t)t->n * (size_t)t->m;
    int k;
    memset(t->start, 0, (cells + 1) * sizeof *t->start);
    for (j = 0; j < nb; j++)
        t->start[strips_cell(t, &b[j]) + 1]++;
    for (j = 0; j < cells; j++)
        t->start[j + 1] += t->start[j];
    for (j = 0; j < nb; j++)   /* start[c] runs ahead, then is restored */
        t->order[t->start[strips_cell(t, &b[j])]++] = (uint32_t)j;
    for (j = cells; j > 0; j--)
        t->start[j] = t->start[j - 1];
    t->start[0] = 0;
    for (j = 0; j < nb; j++) {
        t->pos[2 * j] = b[t->order[j]].x;
        t->pos[2 * j + 1] = b[t->order[j]].y;
    }
    for (j = 0; j < cells; j++)
        strips_sort(t, t->start[j], t->start[j + 1] - t->start[j]);
    for (k = 0; k < t->n; k++) {
        double ua = t->u0 + k * t->w, ub = t->u0 + (k + 1) * t->w, va = t->v0, vb = t->v0 + t->m * t->h;
        t->bm[k] = t->vi ? box_bmax(f, ua, va, ub, vb) : box_bmax(f, va, ua, vb, ub);
    }
}

/* Strips of width w along u over the span su, rows of height h over sv,
 * at most cap cells; the arrays carved from *work and *bm. */
static void strips_size(strips *t, int vi, double u0, double v0, double su, double sv, double w, double h,
                        size_t cap, size_t nb, uint32_t *work, double *bm)
{
    t->vi = vi;
    t->u0 = u0;
    t->v0 = v0;
    t->w = w;
    t->h = h;
    for (;;) {
        t->n = (int)(su / t->w) + 1;
        t->m = (int)(sv / t->h) + 1;
        if ((double)t->n * (double)t->m <= (double)cap && (double)t->n <= (double)(cap / STRIP_ROWS))
            break;
        t->w *= 1.25;
        t->h *= 1.25;
    }
    t->iw = 1.0 / t->w;
    t->ih = 1.0 / t->h;
    t->start = work;
    t->order = work + cap + 1;
    t->pos = (float *)(void *)(t->order + nb);
    t->bm = bm;
}

/* Words of the workspace per direction: the cell starts, the order, the
 * positions (uint32 and float). */
static size_t strips_words(size_t nb) { return grid_cap(nb) + 1 + 3 * nb; }

/* Both directions' buckets of b, cells of side about s (at least 2
 * tolerance) split into strips; g->all when a position is beyond 1e7 px
 * (then rounding of the line's terms could exceed the margins below). */
static void grid_build(grid *g, const double *f, const epr_feature *b, size_t nb, double tol,
                       uint32_t *work, double *bm)
{
    double x0, y0, x1, y1, w, h, s;
    size_t j, cap = grid_cap(nb);
    memset(g, 0, sizeof *g);
    g->all = 1;
    if (nb == 0)
        return;
    x0 = x1 = b[0].x;
    y0 = y1 = b[0].y;
    for (j = 1; j < nb; j++) {
        x0 = b[j].x < x0 ? b[j].x : x0;
        y0 = b[j].y < y0 ? b[j].y : y0;
        x1 = b[j].x > x1 ? b[j].x : x1;
        y1 = b[j].y > y1 ? b[j].y : y1;
    }
    if (!(x0 >= -1e7 && y0 >= -1e7 && x1 <= 1e7 && y1 <= 1e7))
        return;
    w = x1 - x0;
    h = y1 - y0;
    s = sqrt((w + 1.0) * (h + 1.0) / (double)(nb / GRID_PER_CELL + 1));
    s = s < 2.0 * tol ? 2.0 * tol : (s < 1.0 ? 1.0 : s);
    strips_size(&g->st[0], 1, x0, y0, w, h, s * STRIP_WIDTH, s / STRIP_ROWS, cap, nb, work, bm);
    strips_size(&g->st[1], 0, y0, x0, h, w, s * STRIP_WIDTH, s / STRIP_ROWS, cap, nb, work + strips_words(nb),
                bm + strip_cap(nb));
    strips_fill(&g->st[0], f, b, nb);
    strips_fill(&g->st[1], f, b, nb);
    g->bmax = box_bmax(f, x0, y0, x1, y1);
    g->span = w + h + 2.0 * s;
    g->all = 0;
}

/* The band candidates among the entries [j, je) of t (je - j at most
 * BAND_CAP - bd->nc) whose v is in [lo, hi]; 0 when it met an entry past
 * hi (the rest of the strip is). The SIMD kernels test every entry
 * without a branch (about half of the entries a band scans are in it: a
 * branch there is a coin toss on x86-64), the same decisions as band_in
 * and the range; the portable loop, for targets where a branch is cheap
 * and a double operation is not, stops early. */
static int strip_scan(band *bd, const strips *t, uint32_t j, uint32_t je, double lo, double hi)
{
    const float *pos = t->pos;
    const double *f = bd->f;
    double a0 = bd->a0, a1 = bd->a1, a2 = bd->a2, tl = bd->tol2l2, t2 = bd->tol2;
    uint32_t nc = bd->nc, *cand = bd->cand, vi = (uint32_t)t->vi;
#if EPR_FEATURES_HAVE_AVX2 && EPR_FEATURES_HAVE_AVX512
    if (bd->simd) {
        const double ln[6] = {a0, a1, a2, a0 * a0 + a1 * a1, tl, t2};
        bd->nc = bd->simd == 2 ? epr_features_strip_scan_avx512(f, ln, lo, hi, t->vi, pos, t->order, j, je, cand, nc)
                               : epr_features_strip_scan_avx2(f, ln, lo, hi, t->vi, pos, t->order, j, je, cand, nc);
        return 1;
    }
#endif
    for (; j < je; j++) {
        double v = pos[2 * j + vi];
        if (v < lo)
            continue;
        if (v > hi)
            break;
        if (band_in(f, a0, a1, a2, t2, tl, pos[2 * j], pos[2 * j + 1]))
            cand[nc++] = t->order[j];
    }
    bd->nc = nc;
    return j == je;
}

/* The candidates of bd's left feature in strip k of t (line v = al + be u,
 * vp its v at the strip's lower edge, band half-height c1 sqrt(l2 + bm[k])
 * + c2 along v): the features of the strip whose v is within the band's
 * range over the strip. Returns the line's v at the upper edge. */
static double band_strip(band *bd, const strips *t, int k, double vp, double al, double be, double c1,
                         double c2, double l2)
{
    double vn = al + be * (t->u0 + (k + 1) * t->w), hv = c1 * sqrt(l2 + t->bm[k]) + c2;
    double lo = (vp < vn ? vp : vn) - hv, hi = (vp < vn ? vn : vp) + hv;
    uint32_t j, je;
    if (!(hi >= t->v0 && lo <= t->v0 + t->m * t->h))
        return vn;
    je = t->start[k * t->m + strips_row(t, hi) + 1];
    j = t->start[k * t->m + strips_row(t, lo)];
    while (j < je) {
        uint32_t room = BAND_CAP - bd->nc, jn = je - j > room ? j + room : je;
        int more = strip_scan(bd, t, j, jn, lo, hi);
        j = jn;
        if (bd->nc >= BAND_BATCH)
            band_flush(bd);
        if (!more)
            break;
    }
    return vn;
}

/* The candidates of bd's left feature: every right feature near the band.
 * A point within Sampson distance tol has |e| <= tol sqrt(|a|^2 + |b|^2),
 * so it lies within tol sqrt(l2 + B) / |q| along v of the line a (l2 =
 * |a|^2, B bounding |b|^2 over the strip, q the larger of a's first two
 * terms), plus margins (a relative 1e-4 and 1e-3 px) far above rounding. */
static void band_grid(band *bd, const grid *g, double tol)
{
    double l2 = bd->a0 * bd->a0 + bd->a1 * bd->a1, w, p, q, al, be, c1, c2, vp;
    int steep = fabs(bd->a0) > fabs(bd->a1), k;
    const strips *t = &g->st[steep];
    size_t j;
    w = g->all || !(l2 > 0.0) ? HUGE_VAL : tol * sqrt(1.0 + g->bmax / l2) * 1.0001 + 1e-3;
    if (!(w < g->span)) {
        for (j = 0; j < bd->nb; j++)
            band_try(bd, (uint32_t)j, bd->b[j].x, bd->b[j].y);
        return;
    }
    p = steep ? bd->a1 : bd->a0;   /* the line p u + q v + a2 = 0, |q| >= |p| */
    q = steep ? bd->a0 : bd->a1;
    al = -bd->a2 / q;
    be = -p / q;
    c1 = tol * 1.0001 / fabs(q);
    c2 = 1e-3 * sqrt(l2) / fabs(q);
    vp = al + be * t->u0;
    for (k = 0; k < t->n; k++)
        vp = band_strip(bd, t, k, vp, al, be, c1, c2, l2);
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

static void band_setup(band *bd, const epr_mat3 *F, const epr_feature *b, size_t nb,
                       const epr_features_guided_config *c)
{
    bd->f = F->m;
    bd->b = b;
    bd->nb = nb;
    bd->tol2 = c->tolerance * c->tolerance;
    bd->popcnt = epr_features_kernel_available(EPR_FEATURES_KERNEL_POPCNT);
#if EPR_FEATURES_HAVE_AVX2 && EPR_FEATURES_HAVE_AVX512
    bd->simd = epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX512)
                   ? 2
                   : epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2);
#endif
}

/* Left feature q's claim: 1 with its nearest right feature in bd->s when
 * that passes the cap and the ratio test. g NULL scans every right one. */
static inline int band_claim(band *bd, const epr_feature *q, const grid *g, const epr_features_guided_config *c)
{
    size_t j;
    band_start(bd, q);
    if (g)
        band_grid(bd, g, c->tolerance);
    else
        for (j = 0; j < bd->nb; j++)
            band_try(bd, (uint32_t)j, bd->b[j].x, bd->b[j].y);
    band_flush(bd);
    return !(bd->s.best == bd->nb || bd->s.d1 > (uint32_t)c->max_distance ||
             (bd->s.d2 <= 256 && !((double)bd->s.d1 < c->ratio * (double)bd->s.d2)));
}

static void guided_positions(const epr_feature *a, const epr_feature *b, const epr_features_pair *pairs,
                             size_t n, epr_match *m)
{
    size_t i;
    for (i = 0; m && i < n; i++) {
        m[i].x0 = a[pairs[i].a].x;
        m[i].y0 = a[pairs[i].a].y;
        m[i].x1 = b[pairs[i].b].x;
        m[i].y1 = b[pairs[i].b].y;
    }
}

/* Both entry points: g NULL scans every right feature. */
static void guided_run(const epr_mat3 *F, const epr_feature *a, size_t na, const epr_feature *b,
                       size_t nb, const epr_features_guided_config *c, const grid *g, uint8_t *owned,
                       epr_match *m, epr_features_pair *pairs, size_t capacity, size_t *count)
{
    band bd;
    size_t i, n = 0;
    band_setup(&bd, F, b, nb, c);
    for (i = 0; i < na && capacity > 0; i++)
        if (band_claim(&bd, &a[i], g, c))
            claim(pairs, &n, capacity, owned, (uint32_t)i, bd.s.best, bd.s.d1);
    guided_positions(a, b, pairs, n, m);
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

/* Workspace: 7 bytes of alignment slack, the grid (there, not on the
 * stack: firmware stacks are small), per direction the strips' bounds
 * (double), the cell starts, the order and the positions (32-bit words),
 * then the claimed flags (bytes). */
static size_t grid_bytes(size_t nb)
{
    return 7 + sizeof(grid) + 2 * strip_cap(nb) * sizeof(double) + 2 * strips_words(nb) * sizeof(uint32_t) + nb;
}

/* The grid's parts in a workspace of grid_bytes(nb) at work (any alignment). */
static grid *grid_carve(void *work, size_t nb, double **bm, uint32_t **w32, uint8_t **owned)
{
    grid *g = (grid *)(void *)((uint8_t *)work + ((8 - (uintptr_t)work % 8) % 8));
    *bm = (double *)(void *)(g + 1);
    *w32 = (uint32_t *)(void *)(*bm + 2 * strip_cap(nb));
    *owned = (uint8_t *)(*w32 + 2 * strips_words(nb));
    return g;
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
    grid *g;
    uint32_t *w32;
    double *bm;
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
    g = grid_carve(work, nb, &bm, &w32, &owned);
    memset(owned, 0, nb);
    grid_build(g, F->m, b, nb, c.tolerance, w32, bm);
    guided_run(F, a, na, b, nb, &c, g, owned, m, pairs, capacity, count);
    return EPR_OK;
}

/* Workspace of a part: 7 bytes of alignment slack, a header (what the
 * part scanned: GUIDED_TAG, first, n, na, nb, the cap, F, tolerance and
 * ratio), per left feature its claim (right index or none, distance),
 * then a grid's workspace (whose claimed flags the join uses). */
#define GUIDED_TAG 0x47554944u
typedef struct ghead {
    uint32_t tag, first, n, na, nb, maxd;
    double f[9], tol, ratio;
} ghead;

static size_t part_bytes(size_t na, size_t nb)
{
    return 7 + sizeof(ghead) + 2 * na * sizeof(uint32_t) + grid_bytes(nb);
}

static ghead *part_head(void *work)
{
    return (ghead *)(void *)((uint8_t *)work + ((8 - (uintptr_t)work % 8) % 8));
}

static void part_fill_head(ghead *h, const epr_mat3 *F, size_t first, size_t n, size_t na, size_t nb,
                           const epr_features_guided_config *c)
{
    memset(h, 0, sizeof *h);
    h->first = (uint32_t)first;
    h->n = (uint32_t)n;
    h->na = (uint32_t)na;
    h->nb = (uint32_t)nb;
    h->maxd = (uint32_t)c->max_distance;
    memcpy(h->f, F->m, sizeof h->f);
    h->tol = c->tolerance;
    h->ratio = c->ratio;
}

epr_status epr_features_guided_part_workspace_size(size_t na, size_t nb, size_t *bytes)
{
    if (!bytes)
        return EPR_ERR_NULL;
    if (na > EPR_FEATURES_MAX_FEATURES || nb > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    *bytes = part_bytes(na, nb);
    return EPR_OK;
}

epr_status epr_features_match_guided_part(const epr_mat3 *F, const epr_feature *a, size_t na, size_t first,
                                          size_t n, const epr_feature *b, size_t nb,
                                          const epr_features_guided_config *cfg, void *work, size_t work_bytes)
{
    epr_features_guided_config c;
    ghead *h;
    grid *g;
    band bd;
    uint32_t *props, *w32;
    double *bm;
    uint8_t *owned;
    size_t i;
    epr_status s;
    if (!work)
        return EPR_ERR_NULL;
    s = guided_check(F, a, na, b, nb, cfg, &c);
    if (s == EPR_OK && (first > na || n > na - first))
        s = EPR_ERR_ARG;
    if (s == EPR_OK && work_bytes < part_bytes(na, nb))
        s = EPR_ERR_WORKSPACE;
    if (s != EPR_OK)
        return s;
    h = part_head(work);
    h->tag = 0;
    props = (uint32_t *)(void *)(h + 1);
    g = grid_carve(props + 2 * na, nb, &bm, &w32, &owned);
    grid_build(g, F->m, b, nb, c.tolerance, w32, bm);
    band_setup(&bd, F, b, nb, &c);
    for (i = first; i < first + n; i++) {
        int ok = band_claim(&bd, &a[i], g, &c);
        props[2 * i] = ok ? bd.s.best : UINT32_MAX;
        props[2 * i + 1] = bd.s.d1;
    }
    part_fill_head(h, F, first, n, na, nb, &c);
    h->tag = GUIDED_TAG;
    return EPR_OK;
}

/* Whether works[parts] are parts of a[na] x b[nb] under F and c covering
 * [0, na) in order. */
static int guided_parts_cover(void *const *works, size_t parts, const epr_mat3 *F, size_t na, size_t nb,
                              const epr_features_guided_config *c)
{
    size_t k, next = 0, i;
    for (k = 0; k < parts; k++) {
        const ghead *h = part_head(works[k]);
        int same = h->tag == GUIDED_TAG && h->first == next && h->n <= na - next && h->na == na && h->nb == nb &&
                   h->maxd == (uint32_t)c->max_distance && h->tol == c->tolerance && h->ratio == c->ratio;
        for (i = 0; i < 9; i++)
            same = same && h->f[i] == F->m[i];
        if (!same)
            return 0;
        next += h->n;
    }
    return next == na;
}

epr_status epr_features_match_guided_join(const epr_mat3 *F, const epr_feature *a, size_t na,
                                          const epr_feature *b, size_t nb,
                                          const epr_features_guided_config *cfg, void *const *works,
                                          size_t parts, size_t work_bytes, epr_match *m,
                                          epr_features_pair *pairs, size_t capacity, size_t *count)
{
    epr_features_guided_config c;
    uint32_t *w32;
    double *bm;
    uint8_t *owned;
    size_t i, k, n = 0;
    epr_status s;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    if (!pairs || !works)
        return EPR_ERR_NULL;
    for (k = 0; k < parts; k++)
        if (!works[k])
            return EPR_ERR_NULL;
    s = guided_check(F, a, na, b, nb, cfg, &c);
    if (s == EPR_OK && work_bytes < part_bytes(na, nb))
        s = EPR_ERR_WORKSPACE;
    if (s == EPR_OK && (parts == 0 || !guided_parts_cover(works, parts, F, na, nb, &c)))
        s = EPR_ERR_ARG;
    if (s != EPR_OK)
        return s;
    (void)grid_carve((uint32_t *)(void *)(part_head(works[0]) + 1) + 2 * na, nb, &bm, &w32, &owned);
    memset(owned, 0, nb);
    for (k = 0; k < parts; k++) {   /* the claims in order of a, as one call makes them */
        const ghead *h = part_head(works[k]);
        const uint32_t *props = (const uint32_t *)(const void *)(h + 1);
        for (i = h->first; i < (size_t)h->first + h->n && capacity > 0; i++)
            if (props[2 * i] != UINT32_MAX)
                claim(pairs, &n, capacity, owned, (uint32_t)i, props[2 * i], props[2 * i + 1]);
    }
    guided_positions(a, b, pairs, n, m);
    *count = n;
    return EPR_OK;
}
