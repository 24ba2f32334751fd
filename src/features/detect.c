/* Corner detection on one level row: FAST-9 segment test, Harris score,
 * 3x3 non-maximum suppression, sub-pixel fit and the per-cell cap of the
 * current band of cells. Rows come by pointer (a ring's rows are not
 * evenly spaced); scores are recomputed from the ring when a neighbour
 * needs them, so no score rows are kept. */
#include <string.h>
#include "features_internal.h"

#define HARRIS_RADIUS 3
/* Half-octave resampling: 181/256 of the size, source step 2^24 / 181 in 16.16. */
#define HALF_NUM 181
#define HALF_STEP ((1L << 24) / HALF_NUM)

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

epr_status epr_features_config_resolve(const epr_features_config *in, epr_features_config *out)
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

/* Size of level l and its scale (input px per level px). By octaves:
 * level l is the 2x2 box mean of level l - 1. By half octaves: level 2k is
 * the box mean of level 2k - 2, level 2k + 1 level 2k resampled by
 * HALF_NUM / 256 (about 2^-1/2). */
void epr_features_level_size(int half, int l, int w, int h, int *lw, int *lh, double *scale)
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

/* FAST-9: 9 contiguous circle pixels all brighter than p + t or all darker
 * than p - t. A 9-arc covers two of the four compass pixels: quick reject. */
static int fast9(const uint8_t *const *r, int x, int t)
{
    uint32_t bright = 0, dark = 0, run;
    int p = r[0][x], i, nb = 0, nd = 0;
    for (i = 0; i < 16; i += 4) {
        int v = r[k_circle[i][1]][x + k_circle[i][0]];
        nb += v > p + t;
        nd += v < p - t;
    }
    if (nb < 2 && nd < 2)
        return 0;
    for (i = 0; i < 16; i++) {
        int v = r[k_circle[i][1]][x + k_circle[i][0]];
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
static int64_t harris(const uint8_t *const *r, int x)
{
    int32_t a = 0, b = 0, d = 0;
    int dx, dy;
    for (dy = -HARRIS_RADIUS; dy <= HARRIS_RADIUS; dy++) {
        const uint8_t *row = r[dy] + x, *up = r[dy - 1] + x, *dn = r[dy + 1] + x;
        for (dx = -HARRIS_RADIUS; dx <= HARRIS_RADIUS; dx++) {
            int32_t gx = row[dx + 1] - row[dx - 1];
            int32_t gy = dn[dx] - up[dx];
            a += gx * gx;
            b += gx * gy;
            d += gy * gy;
        }
    }
    return (int64_t)a * d - (int64_t)b * b - (((int64_t)a + d) * ((int64_t)a + d) >> 4);
}

void epr_features_fast_row(const epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y)
{
    const int B = EPR_FEATURES_BORDER;
    uint8_t *bits = lv->fast + (size_t)(y % 3) * lv->fast_stride;
    int x;
    memset(bits, 0, lv->fast_stride);
    if (y < B || y >= lv->h - B)
        return;
    for (x = B; x < lv->w - B; x++)
        if (fast9(rows, x, st->threshold))
            bits[x >> 3] = (uint8_t)(bits[x >> 3] | (1u << (x & 7)));
}

/* The score the suppression compares: Harris where FAST passed (clamped
 * at 0), 0 elsewhere (the FAST bits are 0 outside the border). */
static int64_t score_at(const epr_flevel *lv, const uint8_t *const *rows, int x, int y)
{
    const uint8_t *bits = lv->fast + (size_t)(y % 3) * lv->fast_stride;
    int64_t v;
    if (!((bits[x >> 3] >> (x & 7)) & 1))
        return 0;
    v = harris(rows, x);
    return v > 0 ? v : 0;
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
 * found later (raster order) ranks after. A candidate the heap of
 * finished ones already beats is dropped: it and whatever it would push
 * out can never be reported. */
static void bucket_insert(const epr_features_stream *st, epr_flevel *lv, const epr_fcand *c)
{
    const int cap = st->cell_cap;
    size_t cell = (size_t)(c->x / st->cell_size);
    uint32_t *b = lv->bucket + cell * (size_t)cap;
    int n = lv->counts[cell], i;
    uint32_t s;
    if (n == cap && lv->pool[b[n - 1]].score >= c->score)
        return;
    if (!epr_features_cand_viable(lv, c))
        return;
    if (n == cap)
        epr_features_slot_free(lv, b[n - 1]);
    s = epr_features_slot_alloc(lv);
    lv->pool[s] = *c;
    i = n < cap ? n : n - 1;
    while (i > 0 && lv->pool[b[i - 1]].score < c->score) {
        b[i] = b[i - 1];
        i--;
    }
    b[i] = s;
    if (n < cap)
        lv->counts[cell] = (uint8_t)(n + 1);
}

/* Strict maximum over the earlier neighbours in raster order, at least
 * equal to the later ones: one winner per plateau, deterministically.
 * *prev caches the score of (x - 1, y) (or -1), *next that of (x + 1, y). */
static int is_local_max(const epr_flevel *lv, const uint8_t *const *r, int x, int y, int64_t v,
                        int64_t prev, int64_t *next)
{
    int dx;
    if (v <= 0 || v <= (prev >= 0 ? prev : score_at(lv, r, x - 1, y)))
        return 0;
    *next = score_at(lv, r, x + 1, y);
    if (v < *next)
        return 0;
    for (dx = -1; dx <= 1; dx++)
        if (v <= score_at(lv, r - 1, x + dx, y - 1))
            return 0;
    for (dx = -1; dx <= 1; dx++)
        if (v < score_at(lv, r + 1, x + dx, y + 1))
            return 0;
    return 1;
}

static void found(const epr_features_stream *st, epr_flevel *lv, const uint8_t *const *r, int x, int y,
                  int64_t v)
{
    epr_fcand c;
    memset(&c, 0, sizeof c);
    c.score = v;
    c.x = (int16_t)x;
    c.y = (int16_t)y;
    c.fx = (float)((x + vertex(harris(r, x - 1), v, harris(r, x + 1)) + 0.5) * lv->scale - 0.5);
    c.fy = (float)((y + vertex(harris(r - 1, x), v, harris(r + 1, x)) + 0.5) * lv->scale - 0.5);
    c.state = EPR_FCAND_FOUND;
    bucket_insert(st, lv, &c);
}

void epr_features_detect_row(epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y)
{
    const int B = EPR_FEATURES_BORDER;
    const uint8_t *bits = lv->fast + (size_t)(y % 3) * lv->fast_stride;
    int64_t prev = -1, next = -1;   /* scores of (x - 1, y), (x + 1, y) when known */
    int x;
    for (x = B; x < lv->w - B; x++) {
        int64_t v, nx = -1;
        if (!((bits[x >> 3] >> (x & 7)) & 1)) {
            prev = 0;
            next = -1;
            continue;
        }
        v = next >= 0 ? next : score_at(lv, rows, x, y);
        if (is_local_max(lv, rows, x, y, v, prev, &nx))
            found(st, lv, rows, x, y, v);
        prev = v;
        next = nx;
    }
}
