/* Corner detection: pyramid, FAST-9 segment test, Harris score, 3x3
 * non-maximum suppression, per-cell cap, sub-pixel fit, per-level share,
 * and the whole-frame entry point. */
#include <string.h>
#include "features_internal.h"

#define HARRIS_RADIUS 3
#define MIN_LEVEL_DIM (2 * EPR_FEATURES_BORDER + 1)
#define ALIGN 16u
/* Half-octave resampling: 181/256 of the size, source step 2^24 / 181 in 16.16. */
#define HALF_NUM 181
#define HALF_STEP ((1L << 24) / HALF_NUM)

typedef struct cand {
    int64_t score;
    int32_t x, y;      /* integer maximum on its level */
    float fx, fy;      /* sub-pixel position in input pixels */
} cand;

typedef struct level_img {
    const uint8_t *p;
    size_t stride;
    int w, h;
} level_img;

/* Where each part of the workspace lives (offsets from the aligned base). */
typedef struct layout {
    int levels;                          /* levels actually used */
    size_t pyr[EPR_FEATURES_MAX_LEVELS]; /* offset of level l >= 1 */
    int w[EPR_FEATURES_MAX_LEVELS], h[EPR_FEATURES_MAX_LEVELS];
    double scale[EPR_FEATURES_MAX_LEVELS];   /* input px per level px */
    uint32_t weight[EPR_FEATURES_MAX_LEVELS];/* share of the features, 2^16 / scale */
    size_t scores, cands, counts, total;
    int cells_x, cells_y;                /* grid of level 0 */
} layout;

/* Bresenham circle of radius 3, clockwise from 12 o'clock. */
static const int8_t k_circle[16][2] = {
    {0, -3}, {1, -3}, {2, -2}, {3, -1}, {3, 0}, {3, 1}, {2, 2}, {1, 3},
    {0, 3}, {-1, 3}, {-2, 2}, {-3, 1}, {-3, 0}, {-3, -1}, {-2, -2}, {-1, -3}};

epr_status epr_features_config_default(epr_features_config *cfg)
{
    if (!cfg)
        return EPR_ERR_NULL;
    cfg->max_features = 500;
    cfg->levels = 6;
    cfg->half_octaves = true;
    cfg->fast_threshold = 20;
    cfg->cell_size = 32;
    cfg->cell_cap = 4;
    return EPR_OK;
}

static epr_status config_resolve(const epr_features_config *in, epr_features_config *out)
{
    if (!in)
        return epr_features_config_default(out);
    *out = *in;
    if (out->max_features < 1 || out->max_features > EPR_FEATURES_MAX_FEATURES ||
        out->levels < 1 || out->levels > EPR_FEATURES_MAX_LEVELS ||
        out->fast_threshold < 1 || out->fast_threshold > 254 ||
        out->cell_size < 8 || out->cell_size > 256 || out->cell_cap < 1 || out->cell_cap > 64)
        return EPR_ERR_ARG;
    return EPR_OK;
}

static size_t align_up(size_t n)
{
    return (n + (ALIGN - 1)) & ~(size_t)(ALIGN - 1);
}

/* Size of level l and its scale (input px per level px). By octaves:
 * level l is the 2x2 box mean of level l - 1. By half octaves: level 2k is
 * the box mean of level 2k - 2, level 2k + 1 level 2k resampled by
 * HALF_NUM / 256 (about 2^-1/2). */
static void level_size(int half, int l, int w, int h, int *lw, int *lh, double *scale)
{
    int k = half ? l / 2 : l;
    *lw = w >> k;
    *lh = h >> k;
    *scale = (double)(1L << k);
    if (half && (l & 1)) {
        *lw = (int)(((long)*lw * HALF_NUM) >> 8);
        *lh = (int)(((long)*lh * HALF_NUM) >> 8);
        *scale *= (double)HALF_STEP / 65536.0;
    }
}

static void make_layout(const epr_features_config *cfg, int w, int h, layout *L)
{
    size_t off = 0;
    int l;
    L->levels = 0;
    for (l = 0; l < cfg->levels; l++) {
        level_size(cfg->half_octaves, l, w, h, &L->w[l], &L->h[l], &L->scale[l]);
        if (L->w[l] < MIN_LEVEL_DIM || L->h[l] < MIN_LEVEL_DIM)
            break;
        L->levels = l + 1;
        L->weight[l] = (uint32_t)(65536.0 / L->scale[l]);
        if (l > 0) {
            L->pyr[l] = off;
            off = align_up(off + (size_t)L->w[l] * (size_t)L->h[l]);
        }
    }
    L->cells_x = (w + cfg->cell_size - 1) / cfg->cell_size;
    L->cells_y = (h + cfg->cell_size - 1) / cfg->cell_size;
    L->scores = off;
    off = align_up(off + 3 * (size_t)w * sizeof(int64_t));
    L->cands = off;
    off = align_up(off + (size_t)L->cells_x * (size_t)L->cells_y * (size_t)cfg->cell_cap * sizeof(cand));
    L->counts = off;
    L->total = align_up(off + (size_t)L->cells_x * (size_t)L->cells_y) + ALIGN;
}

epr_status epr_features_workspace_size(const epr_features_config *cfg, int width, int height,
                                       size_t *bytes)
{
    epr_features_config c;
    layout L;
    epr_status s;
    if (!bytes)
        return EPR_ERR_NULL;
    if (width < 1 || height < 1 || width > EPR_FEATURES_MAX_DIM || height > EPR_FEATURES_MAX_DIM)
        return EPR_ERR_SIZE;
    s = config_resolve(cfg, &c);
    if (s != EPR_OK)
        return s;
    make_layout(&c, width, height, &L);
    *bytes = L.total;
    return EPR_OK;
}

/* Level l + 1: each pixel the 2x2 box mean of level l, rounded half up. */
static void downsample(const level_img *src, uint8_t *dst, int w, int h)
{
    int x, y;
    for (y = 0; y < h; y++) {
        const uint8_t *r0 = src->p + (size_t)(2 * y) * src->stride, *r1 = r0 + src->stride;
        for (x = 0; x < w; x++)
            dst[(size_t)y * (size_t)w + (size_t)x] =
                (uint8_t)((r0[2 * x] + r0[2 * x + 1] + r1[2 * x] + r1[2 * x + 1] + 2) >> 2);
    }
}

/* Level 2k + 1 from level 2k: bilinear at (x + 1/2) * HALF_STEP - 1/2 in
 * 16.16, 8-bit weights, rounded half up (integers: the same everywhere). */
static void resample_half(const level_img *src, uint8_t *dst, int w, int h)
{
    int x, y;
    for (y = 0; y < h; y++) {
        int32_t sy = (int32_t)(((2L * y + 1) * HALF_STEP) / 2 - 32768);
        int iy = sy >> 16, fy = (sy >> 8) & 255, iy1 = iy + 1 < src->h ? iy + 1 : iy;
        const uint8_t *r0 = src->p + (size_t)iy * src->stride, *r1 = src->p + (size_t)iy1 * src->stride;
        for (x = 0; x < w; x++) {
            int32_t sx = (int32_t)(((2L * x + 1) * HALF_STEP) / 2 - 32768);
            int ix = sx >> 16, fx = (sx >> 8) & 255, ix1 = ix + 1 < src->w ? ix + 1 : ix;
            uint32_t top = (uint32_t)(r0[ix] * (256 - fx) + r0[ix1] * fx);
            uint32_t bot = (uint32_t)(r1[ix] * (256 - fx) + r1[ix1] * fx);
            dst[(size_t)y * (size_t)w + (size_t)x] =
                (uint8_t)((top * (uint32_t)(256 - fy) + bot * (uint32_t)fy + 32768u) >> 16);
        }
    }
}

/* FAST-9: 9 contiguous circle pixels all brighter than p + t or all darker
 * than p - t. A 9-arc covers two of the four compass pixels: quick reject. */
static int fast9(const uint8_t *c, size_t stride, int t)
{
    uint32_t bright = 0, dark = 0, run;
    int p = c[0], i, nb = 0, nd = 0;
    for (i = 0; i < 16; i += 4) {
        int v = c[(ptrdiff_t)k_circle[i][1] * (ptrdiff_t)stride + k_circle[i][0]];
        nb += v > p + t;
        nd += v < p - t;
    }
    if (nb < 2 && nd < 2)
        return 0;
    for (i = 0; i < 16; i++) {
        int v = c[(ptrdiff_t)k_circle[i][1] * (ptrdiff_t)stride + k_circle[i][0]];
        bright |= (uint32_t)(v > p + t) << i;
        dark |= (uint32_t)(v < p - t) << i;
    }
    bright |= bright << 16;
    dark |= dark << 16;
    for (run = bright, i = 1; i < 9; i++)
        run &= bright >> i;
    if (run)
        return 1;
    for (run = dark, i = 1; i < 9; i++)
        run &= dark >> i;
    return run != 0;
}

/* Harris response det(M) - tr(M)^2 / 16 of the 7x7 structure tensor of
 * central differences: every sum fits 32 bits, the products 64. */
static int64_t harris(const uint8_t *c, size_t stride)
{
    int32_t a = 0, b = 0, d = 0;
    int dx, dy;
    for (dy = -HARRIS_RADIUS; dy <= HARRIS_RADIUS; dy++) {
        const uint8_t *r = c + (ptrdiff_t)dy * (ptrdiff_t)stride;
        for (dx = -HARRIS_RADIUS; dx <= HARRIS_RADIUS; dx++) {
            int32_t gx = r[dx + 1] - r[dx - 1];
            int32_t gy = r[(ptrdiff_t)stride + dx] - r[dx - (ptrdiff_t)stride];
            a += gx * gx;
            b += gx * gy;
            d += gy * gy;
        }
    }
    return (int64_t)a * d - (int64_t)b * b - (((int64_t)a + d) * ((int64_t)a + d) >> 4);
}

/* State of one level's scan: the image, the score rows and the buckets. */
typedef struct scan {
    level_img im;
    int level, cell_size, cell_cap, cells_x, threshold;
    double scale;      /* input px per level px */
    int64_t *rows;     /* 3 rows of w scores, row y at (y % 3) */
    cand *cands;       /* cell_cap per cell */
    uint8_t *counts;   /* per cell */
    const uint8_t *base;   /* the input (level 0) */
    size_t base_stride;
} scan;

static const uint8_t *pix(const level_img *im, int x, int y)
{
    return im->p + (size_t)y * im->stride + (size_t)x;
}

/* Vertex of the parabola through (-1, m), (0, c), (1, p), within +-0.5. */
static double vertex(int64_t m, int64_t c, int64_t p)
{
    double den = (double)m - 2.0 * (double)c + (double)p, off;
    if (den >= 0.0)
        return 0.0;
    off = 0.5 * ((double)m - (double)p) / den;
    return off > 0.5 ? 0.5 : (off < -0.5 ? -0.5 : off);
}

/* Keep the cell's cell_cap best, sorted by descending score; an equal score
 * found later (raster order) ranks after. */
static void bucket_insert(scan *s, const cand *c)
{
    size_t cell = (size_t)(c->y / s->cell_size) * (size_t)s->cells_x + (size_t)(c->x / s->cell_size);
    cand *b = s->cands + cell * (size_t)s->cell_cap;
    int n = s->counts[cell], i;
    if (n == s->cell_cap && b[n - 1].score >= c->score)
        return;
    i = n < s->cell_cap ? n : n - 1;
    while (i > 0 && b[i - 1].score < c->score) {
        b[i] = b[i - 1];
        i--;
    }
    b[i] = *c;
    if (n < s->cell_cap)
        s->counts[cell] = (uint8_t)(n + 1);
}

/* Strict maximum over the earlier neighbours in raster order, at least
 * equal to the later ones: one winner per plateau, deterministically. */
static int is_local_max(const scan *s, int x, int y)
{
    const int64_t *up = s->rows + (size_t)((y + 2) % 3) * (size_t)s->im.w;
    const int64_t *mid = s->rows + (size_t)(y % 3) * (size_t)s->im.w;
    const int64_t *dn = s->rows + (size_t)((y + 1) % 3) * (size_t)s->im.w;
    int64_t v = mid[x];
    return v > 0 && v > up[x - 1] && v > up[x] && v > up[x + 1] && v > mid[x - 1] &&
           v >= mid[x + 1] && v >= dn[x - 1] && v >= dn[x] && v >= dn[x + 1];
}

static void suppress_row(scan *s, int y)
{
    const int64_t *mid = s->rows + (size_t)(y % 3) * (size_t)s->im.w;
    double scale = s->scale;
    int x;
    for (x = EPR_FEATURES_BORDER; x < s->im.w - EPR_FEATURES_BORDER; x++) {
        cand c;
        size_t st = s->im.stride;
        const uint8_t *p;
        if (!is_local_max(s, x, y))
            continue;
        p = pix(&s->im, x, y);
        c.score = mid[x];
        c.x = x;
        c.y = y;
        c.fx = (float)((x + vertex(harris(p - 1, st), c.score, harris(p + 1, st)) + 0.5) * scale - 0.5);
        c.fy = (float)((y + vertex(harris(p - st, st), c.score, harris(p + st, st)) + 0.5) * scale - 0.5);
        bucket_insert(s, &c);
    }
}

/* Score every row (0 off corners and in the border), suppressing row y - 1
 * once row y is known. */
static void scan_level(scan *s)
{
    const int B = EPR_FEATURES_BORDER, w = s->im.w, h = s->im.h;
    int x, y;
    for (y = B - 1; y <= h - B; y++) {
        int64_t *row = s->rows + (size_t)(y % 3) * (size_t)w;
        for (x = 0; x < w; x++) {
            const uint8_t *p = pix(&s->im, x, y);
            int inside = y >= B && y < h - B && x >= B && x < w - B;
            row[x] = inside && fast9(p, s->im.stride, s->threshold) ? harris(p, s->im.stride) : 0;
            if (row[x] < 0)
                row[x] = 0;
        }
        if (y > B)
            suppress_row(s, y - 1);
    }
}

/* Best first: higher score, then smaller y, then smaller x (a total order,
 * so every correct sort gives the same list). */
static int cand_before(const cand *a, const cand *b)
{
    if (a->score != b->score) return a->score > b->score;
    if (a->y != b->y) return a->y < b->y;
    return a->x < b->x;
}

/* Restores the heap property below node i of a[0..n) (root = last in order). */
static void cand_sift(cand *a, size_t i, size_t n)
{
    for (;;) {
        size_t c = 2 * i + 1;
        cand t;
        if (c >= n) return;
        if (c + 1 < n && cand_before(&a[c], &a[c + 1])) c++;
        if (!cand_before(&a[i], &a[c])) return;
        t = a[i]; a[i] = a[c]; a[c] = t;
        i = c;
    }
}

/* In-place heapsort into cand_before order: no allocation (libc qsort may
 * allocate) and O(n log n) worst case. */
static void cand_sort(cand *a, size_t n)
{
    size_t i;
    for (i = n / 2; i-- > 0;) cand_sift(a, i, n);
    for (i = n; i-- > 1;) {
        cand t = a[0];
        a[0] = a[i]; a[i] = t;
        cand_sift(a, 0, i);
    }
}

/* Compact the buckets, order them best first and describe the best
 * `quota`. Returns how many were written. */
static size_t emit_level(scan *s, size_t quota, epr_feature *out)
{
    size_t cells = (size_t)s->cells_x * (size_t)((s->im.h + s->cell_size - 1) / s->cell_size);
    size_t i, n = 0;
    for (i = 0; i < cells; i++) {
        size_t k;
        for (k = 0; k < s->counts[i]; k++)
            s->cands[n++] = s->cands[i * (size_t)s->cell_cap + k];
    }
    cand_sort(s->cands, n);
    if (n > quota)
        n = quota;
    for (i = 0; i < n; i++) {
        const cand *c = &s->cands[i];
        out[i].x = c->fx;
        out[i].y = c->fy;
        out[i].score = c->score;
        out[i].level = (uint8_t)s->level;
        epr_features_describe(s->im.p, s->im.stride, c->x, c->y, &out[i]);
    }
    return n;
}

static epr_status detect_check(const epr_features_config *cfg, const uint8_t *img, size_t stride,
                               int width, int height, const void *work, const epr_feature *feat,
                               size_t capacity, epr_features_config *c)
{
    epr_status s;
    if (!img || !work || !feat)
        return EPR_ERR_NULL;
    if (width < 1 || height < 1 || width > EPR_FEATURES_MAX_DIM || height > EPR_FEATURES_MAX_DIM)
        return EPR_ERR_SIZE;
    s = config_resolve(cfg, c);
    if (s != EPR_OK)
        return s;
    if (stride < (size_t)width)
        return EPR_ERR_ARG;
    return capacity < (size_t)c->max_features ? EPR_ERR_SIZE : EPR_OK;
}

/* Level l's share of what is left: its weight over the remaining levels'. */
static size_t level_quota(size_t left, int l, const layout *L)
{
    uint64_t wsum = 0;
    int j;
    for (j = l; j < L->levels; j++)
        wsum += L->weight[j];
    return l == L->levels - 1 ? left : (size_t)((uint64_t)left * L->weight[l] / wsum);
}

/* Level j of the pyramid: the input (j = 0) or its workspace slot. */
static level_img level_view(const scan *s, const layout *L, uint8_t *base, int j)
{
    level_img v;
    v.p = j == 0 ? s->base : base + L->pyr[j];
    v.stride = j == 0 ? s->base_stride : (size_t)L->w[j];
    v.w = L->w[j];
    v.h = L->h[j];
    return v;
}

/* Level l (>= 1) into its workspace slot, from level l - 1 (octaves, or an
 * odd level) or l - 2 (an even level by half octaves); s->im becomes it. */
static void build_level(scan *s, const layout *L, uint8_t *base, int half, int l)
{
    level_img src = level_view(s, L, base, half && !(l & 1) ? l - 2 : l - 1);
    uint8_t *dst = base + L->pyr[l];
    if (half && (l & 1))
        resample_half(&src, dst, L->w[l], L->h[l]);
    else
        downsample(&src, dst, L->w[l], L->h[l]);
    s->im = level_view(s, L, base, l);
}

epr_status epr_features_detect_frame(const epr_features_config *cfg, const uint8_t *img,
                                     size_t stride, int width, int height, void *work,
                                     size_t work_bytes, epr_feature *feat, size_t capacity,
                                     size_t *count)
{
    epr_features_config c;
    layout L;
    scan s;
    uint8_t *base;
    size_t left, n = 0;
    epr_status st;
    int l;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    st = detect_check(cfg, img, stride, width, height, work, feat, capacity, &c);
    if (st != EPR_OK)
        return st;
    make_layout(&c, width, height, &L);
    if (work_bytes < L.total)
        return EPR_ERR_WORKSPACE;
    base = (uint8_t *)work + ((ALIGN - (uintptr_t)work % ALIGN) % ALIGN);
    s.im.p = img;
    s.im.stride = stride;
    s.base = img;
    s.base_stride = stride;
    s.im.w = width;
    s.im.h = height;
    s.cell_size = c.cell_size;
    s.cell_cap = c.cell_cap;
    s.threshold = c.fast_threshold;
    s.rows = (int64_t *)(void *)(base + L.scores);
    s.cands = (cand *)(void *)(base + L.cands);
    s.counts = base + L.counts;
    left = (size_t)c.max_features;
    for (l = 0; l < L.levels; l++) {
        size_t got;
        if (l > 0)
            build_level(&s, &L, base, c.half_octaves, l);
        s.level = l;
        s.scale = L.scale[l];
        s.cells_x = (s.im.w + c.cell_size - 1) / c.cell_size;
        memset(s.counts, 0, (size_t)L.cells_x * (size_t)L.cells_y);
        scan_level(&s);
        got = emit_level(&s, level_quota(left, l, &L), feat + n);
        n += got;
        left -= got;
    }
    *count = n;
    return EPR_OK;
}
