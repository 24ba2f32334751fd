/* Corner detection on one level row: FAST-9 segment test, Harris score,
 * 3x3 non-maximum suppression, sub-pixel fit and the per-cell cap of the
 * current band of cells. Rows come by pointer (a ring's rows are not
 * evenly spaced); scores are recomputed from the ring when a neighbour
 * needs them, so no score rows are kept. */
#include <limits.h>
#include <string.h>
#include "features_internal.h"

#define HARRIS_RADIUS 3
/* Half-octave resampling: 181/256 of the size, source step 2^24 / 181 in 16.16. */
#define HALF_NUM 181
#define HALF_STEP ((1L << 24) / HALF_NUM)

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
 * than p - t. A 9-arc covers two of the four compass pixels: quick reject.
 * Bit i is circle pixel i, clockwise from 12 o'clock (Bresenham, radius 3). */
static int fast9(const uint8_t *const *r, int x, int t)
{
    const uint8_t *m3 = r[-3] + x, *m2 = r[-2] + x, *m1 = r[-1] + x, *z = r[0] + x;
    const uint8_t *p1 = r[1] + x, *p2 = r[2] + x, *p3 = r[3] + x;
    int c[16], p = z[0], hi = p + t, lo = p - t, i, nb, nd;
    uint32_t bright = 0, dark = 0, run;
    c[0] = m3[0]; c[4] = z[3]; c[8] = p3[0]; c[12] = z[-3];
    nb = (c[0] > hi) + (c[4] > hi) + (c[8] > hi) + (c[12] > hi);
    nd = (c[0] < lo) + (c[4] < lo) + (c[8] < lo) + (c[12] < lo);
    if (nb < 2 && nd < 2)
        return 0;
    c[1] = m3[1]; c[2] = m2[2]; c[3] = m1[3]; c[5] = p1[3]; c[6] = p2[2]; c[7] = p3[1];
    c[9] = p3[-1]; c[10] = p2[-2]; c[11] = p1[-3]; c[13] = m1[-3]; c[14] = m2[-2]; c[15] = m3[-1];
    for (i = 0; i < 16; i++) {
        bright |= (uint32_t)(c[i] > hi) << i;
        dark |= (uint32_t)(c[i] < lo) << i;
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
 * central differences, from per-column sums that slide along a row: a
 * value next to the last one costs one new column instead of seven.
 * Integer sums (every one fits 32 bits, the products 64): the same value
 * in any order. A memo keeps the last values asked for. */
typedef struct hrow {
    const uint8_t *const *r;  /* the row's neighbourhood: r[dy], |dy| <= 4 */
    const uint8_t *bits;      /* the row's FAST bits */
    int x;                    /* centre of a, b, d (INT_MIN: none) */
    int32_t col[7][3];        /* column sums, column j at j % 7 */
    int32_t a, b, d;
    int memo_x[4];
    int64_t memo_v[4];
#if EPR_FEATURES_HAVE_SSE2
    int cb;                   /* columns cb .. cb + 7 of cs are computed */
    int32_t cs[3][8];
#endif
#if EPR_FEATURES_HAVE_AVX2
    int avx2;                 /* responses 8 at a time: pixels 8 c .. 8 c + 7 in v8[c & 1] */
    int c8[2];
    int64_t v8[2][8];
#endif
} hrow;

static void hrow_init(hrow *h, const uint8_t *const *r, int avx2)
{
    int k;
    h->r = r;
    h->x = INT_MIN;
    for (k = 0; k < 4; k++)
        h->memo_x[k] = -1;
#if EPR_FEATURES_HAVE_SSE2
    h->cb = INT_MIN / 2;
#endif
#if EPR_FEATURES_HAVE_AVX2
    h->avx2 = avx2;
    h->c8[0] = h->c8[1] = INT_MIN;
#else
    (void)avx2;
#endif
}

/* The sums of column j into s and added to abd; slide: s held the column
 * 7 to the left, which leaves abd first. With SSE2, 8 columns at a time
 * (harris_sse2.c: the same integers). */
static void col_sums(hrow *h, int j, int32_t *s, int slide, int32_t *abd)
{
    const uint8_t *const *r = h->r;
    int32_t a = 0, b = 0, d = 0;
    int dy;
#if EPR_FEATURES_HAVE_SSE2
    if (j < h->cb || j >= h->cb + 8) {
        epr_features_harris_cols_sse2(r, j, h->cs);
        h->cb = j;
    }
    a = h->cs[0][j - h->cb];
    b = h->cs[1][j - h->cb];
    d = h->cs[2][j - h->cb];
    (void)dy;
#else
    for (dy = -HARRIS_RADIUS; dy <= HARRIS_RADIUS; dy++) {
        const uint8_t *row = r[dy];
        int32_t gx = row[j + 1] - row[j - 1], gy = r[dy + 1][j] - r[dy - 1][j];
        a += gx * gx;
        b += gx * gy;
        d += gy * gy;
    }
#endif
    if (slide) {
        abd[0] -= s[0];
        abd[1] -= s[1];
        abd[2] -= s[2];
    }
    s[0] = a;
    s[1] = b;
    s[2] = d;
    abd[0] += a;
    abd[1] += b;
    abd[2] += d;
}

static int64_t harris(hrow *h, int x)
{
    int32_t abd[3];
    int64_t v;
    int k;
#if EPR_FEATURES_HAVE_AVX2
    if (h->avx2) {
        int c = x >> 3;
        if (h->c8[c & 1] != c) {
            epr_features_harris8_avx2(h->r, c * 8, h->v8[c & 1]);
            h->c8[c & 1] = c;
        }
        return h->v8[c & 1][x & 7];
    }
#endif
    if (h->memo_x[x & 3] == x)
        return h->memo_v[x & 3];
    abd[0] = h->a;
    abd[1] = h->b;
    abd[2] = h->d;
    if (h->x != INT_MIN && x > h->x && x - h->x < 7) {
        for (k = h->x + 1 + HARRIS_RADIUS; k <= x + HARRIS_RADIUS; k++)
            col_sums(h, k, h->col[k % 7], 1, abd);
    } else {
        abd[0] = abd[1] = abd[2] = 0;
        for (k = x - HARRIS_RADIUS; k <= x + HARRIS_RADIUS; k++)
            col_sums(h, k, h->col[k % 7], 0, abd);
    }
    h->a = abd[0];
    h->b = abd[1];
    h->d = abd[2];
    h->x = x;
    v = (int64_t)abd[0] * abd[2] - (int64_t)abd[1] * abd[1] -
        (((int64_t)abd[0] + abd[2]) * ((int64_t)abd[0] + abd[2]) >> 4);
    h->memo_x[x & 3] = x;
    h->memo_v[x & 3] = v;
    return v;
}

/* The SIMD FAST bits from x = 16 on (AVX2 when the CPU has it, then SSE2);
 * the first x not done. */
static int fast_simd(const uint8_t *const *rows, int w, int t, uint8_t *bits)
{
    int x = 16;
    if (epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2))
        x = epr_features_fast_avx2(rows, x, w, t, bits);
    return epr_features_fast_sse2(rows, x, w, t, bits);
}

void epr_features_fast_row(const epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y)
{
    const int B = EPR_FEATURES_BORDER;
    uint8_t *bits = lv->fast + (size_t)(y % 3) * lv->fast_stride;
    const uint8_t *r[7];   /* a local copy: the byte stores below cannot alias it */
    unsigned byte = 0;
    int x, k;
    memset(bits, 0, lv->fast_stride);
    if (y < B || y >= lv->h - B)
        return;
    for (k = 0; k < 7; k++)
        r[k] = rows[k - 3];
    /* rows, not r: r's address must not escape (see above) */
    x = EPR_FEATURES_HAVE_SSE2 ? fast_simd(rows, lv->w, st->threshold, bits) : B;
    for (x = x > B ? x : B; x < lv->w - B; x++) {
        byte |= (unsigned)fast9(r + 3, x, st->threshold) << (x & 7);
        if ((x & 7) == 7) {
            bits[x >> 3] = (uint8_t)byte;
            byte = 0;
        }
    }
    bits[x >> 3] = (uint8_t)(bits[x >> 3] | byte);
}

static int fast_bit(const uint8_t *bits, int x)
{
    return (bits[x >> 3] >> (x & 7)) & 1;
}

/* The score the suppression compares: Harris where FAST passed (clamped
 * at 0), 0 elsewhere (the FAST bits are 0 outside the border). */
static int64_t clamp0(int64_t v)
{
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

/* Strict maximum over the earlier neighbours in raster order, at least
 * equal to the later ones: one winner per plateau, deterministically.
 * h[0..2]: rows y - 1, y, y + 1. */
static int is_local_max(hrow *h, int x, int64_t v)
{
    int dx;
    if (v <= 0)
        return 0;
    if (fast_bit(h[1].bits, x - 1) && v <= clamp0(harris(&h[1], x - 1)))
        return 0;
    if (fast_bit(h[1].bits, x + 1) && v < clamp0(harris(&h[1], x + 1)))
        return 0;
    for (dx = -1; dx <= 1; dx++)
        if (fast_bit(h[0].bits, x + dx) && v <= clamp0(harris(&h[0], x + dx)))
            return 0;
    for (dx = -1; dx <= 1; dx++)
        if (fast_bit(h[2].bits, x + dx) && v < clamp0(harris(&h[2], x + dx)))
            return 0;
    return 1;
}

static void found(epr_features_stream *st, epr_flevel *lv, hrow *h, int x, int y, int64_t v)
{
    epr_feature c;
    if (!epr_features_cand_wanted(st, lv, v, x, y))
        return;   /* never reported: no sub-pixel fit */
    memset(&c, 0, sizeof c);
    c.score = v;
    c.x = (float)((x + vertex(harris(&h[1], x - 1), v, harris(&h[1], x + 1)) + 0.5) * lv->scale - 0.5);
    c.y = (float)((y + vertex(harris(&h[0], x), v, harris(&h[2], x)) + 0.5) * lv->scale - 0.5);
    epr_features_cand_add(st, lv, &c, x, y);
}

void epr_features_detect_row(epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y)
{
    const int B = EPR_FEATURES_BORDER;
    hrow h[3];
    int x;
    int k, avx2 = EPR_FEATURES_HAVE_AVX2 && epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2);
    for (k = 0; k < 3; k++) {
        hrow_init(&h[k], rows + k - 1, avx2);
        h[k].bits = lv->fast + (size_t)((y + k - 1) % 3) * lv->fast_stride;
    }
    /* FAST bits are 0 outside [B, w - B): visit the set ones, a byte at a time */
    for (x = B & ~7; x < lv->w - B; x += 8) {
        unsigned byte = h[1].bits[x >> 3];
        for (k = 0; byte; k++, byte >>= 1) {
            int64_t v;
            if (!(byte & 1u))
                continue;
            v = clamp0(harris(&h[1], x + k));
            if (is_local_max(h, x + k, v))
                found(st, lv, h, x + k, y, v);
        }
    }
}
