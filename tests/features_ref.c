/* A plain whole-frame reference of the features detector, written from the
 * contract in include/epirect/features.h and nothing else of the library
 * but its pattern tables: every pyramid level as a whole image, a score
 * image, 3x3 suppression over it, the per-cell cap by sorting each cell,
 * the per-level shares, and the descriptor read straight off the level
 * image (disc moments, a 5x5 box mean per test point). Slow, heap-using
 * test code: the row-streaming library must give exactly this list. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "features_ref.h"
#include "../src/features/features_internal.h"

#define B EPR_FEATURES_BORDER

typedef struct rimg {
    int w, h;
    uint8_t *p;
} rimg;

typedef struct rcand {
    int64_t score;
    int x, y, cell;
    float fx, fy;
} rcand;

static int px(const rimg *im, int x, int y)
{
    return im->p[(size_t)y * (size_t)im->w + (size_t)x];
}

/* Level 2k + 1 from 2k: bilinear at (i + 1/2) 2^24/181 - 1/2 in 16.16. */
static void ref_half(const rimg *s, rimg *d)
{
    const long step = (1L << 24) / 181;
    int x, y;
    for (y = 0; y < d->h; y++)
        for (x = 0; x < d->w; x++) {
            long sy = (2L * y + 1) * step / 2 - 32768, sx = (2L * x + 1) * step / 2 - 32768;
            int iy = (int)(sy >> 16), ix = (int)(sx >> 16);
            int fy = (int)((sy >> 8) & 255), fx = (int)((sx >> 8) & 255);
            int iy1 = iy + 1 < s->h ? iy + 1 : iy, ix1 = ix + 1 < s->w ? ix + 1 : ix;
            unsigned top = (unsigned)(px(s, ix, iy) * (256 - fx) + px(s, ix1, iy) * fx);
            unsigned bot = (unsigned)(px(s, ix, iy1) * (256 - fx) + px(s, ix1, iy1) * fx);
            d->p[(size_t)y * (size_t)d->w + (size_t)x] =
                (uint8_t)((top * (unsigned)(256 - fy) + bot * (unsigned)fy + 32768u) >> 16);
        }
}

static void ref_box(const rimg *s, rimg *d)
{
    int x, y;
    for (y = 0; y < d->h; y++)
        for (x = 0; x < d->w; x++)
            d->p[(size_t)y * (size_t)d->w + (size_t)x] =
                (uint8_t)((px(s, 2 * x, 2 * y) + px(s, 2 * x + 1, 2 * y) + px(s, 2 * x, 2 * y + 1) +
                           px(s, 2 * x + 1, 2 * y + 1) + 2) >> 2);
}

static int ref_fast(const rimg *im, int x, int y, int t)
{
    static const int cx[16] = {0, 1, 2, 3, 3, 3, 2, 1, 0, -1, -2, -3, -3, -3, -2, -1};
    static const int cy[16] = {-3, -3, -2, -1, 0, 1, 2, 3, 3, 3, 2, 1, 0, -1, -2, -3};
    int p = px(im, x, y), start, k, sign;
    for (sign = -1; sign <= 1; sign += 2)
        for (start = 0; start < 16; start++) {
            for (k = 0; k < 9; k++) {
                int v = px(im, x + cx[(start + k) % 16], y + cy[(start + k) % 16]);
                if (!(sign > 0 ? v > p + t : v < p - t))
                    break;
            }
            if (k == 9)
                return 1;
        }
    return 0;
}

static int64_t ref_harris(const rimg *im, int x, int y)
{
    int64_t a = 0, b = 0, d = 0;
    int i, j;
    for (j = y - 3; j <= y + 3; j++)
        for (i = x - 3; i <= x + 3; i++) {
            int64_t gx = px(im, i + 1, j) - px(im, i - 1, j), gy = px(im, i, j + 1) - px(im, i, j - 1);
            a += gx * gx;
            b += gx * gy;
            d += gy * gy;
        }
    return a * d - b * b - ((a + d) * (a + d) >> 4);
}

/* The parabola's vertex through (-1, m), (0, c), (1, p), clamped to
 * +-0.5; 0 when it opens upwards or is flat. */
static double ref_vertex(int64_t m, int64_t c, int64_t p)
{
    double den = (double)m - 2.0 * (double)c + (double)p;
    double off = den < 0.0 ? 0.5 * ((double)m - (double)p) / den : 0.0;
    return fmin(0.5, fmax(-0.5, off));
}

static int ref_before(const void *pa, const void *pb)
{
    const rcand *a = (const rcand *)pa, *b = (const rcand *)pb;
    if (a->score != b->score) return a->score > b->score ? -1 : 1;
    if (a->y != b->y) return a->y < b->y ? -1 : 1;
    return a->x < b->x ? -1 : (a->x > b->x);
}

static int ref_cell_before(const void *pa, const void *pb)
{
    const rcand *a = (const rcand *)pa, *b = (const rcand *)pb;
    if (a->cell != b->cell) return a->cell < b->cell ? -1 : 1;
    return ref_before(pa, pb);
}

static int box5(const rimg *im, int x, int y)
{
    int s = 0, i, j;
    for (j = -2; j <= 2; j++)
        for (i = -2; i <= 2; i++)
            s += px(im, x + i, y + j);
    return (s + 12) / 25;
}

static void ref_describe(const rimg *im, const rcand *c, int level, epr_feature *f)
{
    int64_t m10 = 0, m01 = 0, best = 0;
    int dx, dy, k, bin = 0;
    for (dy = -15; dy <= 15; dy++)
        for (dx = -15; dx <= 15; dx++)
            if (dx * dx + dy * dy <= 225) {
                m10 += dx * px(im, c->x + dx, c->y + dy);
                m01 += dy * px(im, c->x + dx, c->y + dy);
            }
    for (k = 0; k < EPR_FEATURES_ANGLE_BINS; k++) {
        int64_t d = m10 * epr_features_bin_cs[k][0] + m01 * epr_features_bin_cs[k][1];
        if (k == 0 || d > best) {
            best = d;
            bin = k;
        }
    }
    memset(f, 0, sizeof *f);
    for (k = 0; k < EPR_FEATURES_PAIRS; k++) {
        const int8_t *t = epr_features_pattern[bin][k];
        if (box5(im, c->x + t[0], c->y + t[1]) < box5(im, c->x + t[2], c->y + t[3]))
            f->desc[k >> 3] = (uint8_t)(f->desc[k >> 3] | (1u << (k & 7)));
    }
    f->x = c->fx;
    f->y = c->fy;
    f->score = c->score;
    f->level = (uint8_t)level;
    f->angle_bin = (uint8_t)bin;
    f->angle = (float)bin * (float)(6.283185307179586 / EPR_FEATURES_ANGLE_BINS);
}

/* The corners of one level that pass suppression, capped per cell. */
static size_t ref_level_corners(const rimg *im, const epr_features_config *c, double scale, rcand *out)
{
    int64_t *sc = (int64_t *)calloc((size_t)im->w * (size_t)im->h, sizeof *sc);
    int cells_x = (im->w + c->cell_size - 1) / c->cell_size, cells_y = (im->h + c->cell_size - 1) / c->cell_size;
    size_t n = 0, kept = 0, i;
    int x, y, run = 0;
    (void)cells_y;
    for (y = B; y < im->h - B; y++)
        for (x = B; x < im->w - B; x++)
            if (ref_fast(im, x, y, c->fast_threshold)) {
                int64_t v = ref_harris(im, x, y);
                sc[(size_t)y * (size_t)im->w + (size_t)x] = v > 0 ? v : 0;
            }
    for (y = B; y < im->h - B; y++)
        for (x = B; x < im->w - B; x++) {
            const int64_t *s = sc + (size_t)y * (size_t)im->w + (size_t)x;
            const ptrdiff_t W = im->w;
            int64_t v = s[0];
            if (v <= 0 || v <= s[-W - 1] || v <= s[-W] || v <= s[-W + 1] || v <= s[-1] || v < s[1] ||
                v < s[W - 1] || v < s[W] || v < s[W + 1])
                continue;
            out[n].score = v;
            out[n].x = x;
            out[n].y = y;
            out[n].fx = (float)((x + ref_vertex(ref_harris(im, x - 1, y), v, ref_harris(im, x + 1, y)) + 0.5) * scale - 0.5);
            out[n].fy = (float)((y + ref_vertex(ref_harris(im, x, y - 1), v, ref_harris(im, x, y + 1)) + 0.5) * scale - 0.5);
            n++;
        }
    free(sc);
    /* per cell, best first, the first cell_cap */
    for (i = 0; i < n; i++)
        out[i].cell = (out[i].y / c->cell_size) * cells_x + out[i].x / c->cell_size;
    qsort(out, n, sizeof *out, ref_cell_before);
    for (i = 0; i < n; i++) {
        run = i > 0 && out[i].cell == out[i - 1].cell ? run + 1 : 0;
        if (run < c->cell_cap)
            out[kept++] = out[i];
    }
    qsort(out, kept, sizeof *out, ref_before);
    return kept;
}

/* Cells along a side of n px holding a pixel of [B, n - B): counted one
 * by one. */
static int ref_cells(int n, int cell)
{
    int k, count = 0;
    for (k = 0; k * cell < n; k++)
        if (k * cell + cell - 1 >= B && k * cell <= n - B - 1)
            count++;
    return count;
}

int ref_features_detect(const epr_features_config *cfg, const uint8_t *img, int w, int h,
                        epr_feature *out, size_t *count)
{
    epr_features_config c;
    rimg lv[EPR_FEATURES_MAX_LEVELS];
    double scale[EPR_FEATURES_MAX_LEVELS];
    uint32_t weight[EPR_FEATURES_MAX_LEVELS];
    rcand *cand = (rcand *)malloc((size_t)w * (size_t)h * sizeof *cand + sizeof *cand);
    size_t left, n = 0;
    int L = 0, l, j;
    if (cfg) c = *cfg; else epr_features_config_default(&c);
    for (l = 0; l < c.levels; l++) {
        int k = c.half_octaves ? l / 2 : l, odd = c.half_octaves && (l & 1);
        lv[l].w = odd ? ((w >> k) * 181) >> 8 : w >> k;
        lv[l].h = odd ? ((h >> k) * 181) >> 8 : h >> k;
        scale[l] = (double)(1 << k) * (odd ? (double)((1L << 24) / 181) / 65536.0 : 1.0);
        if (lv[l].w < 2 * B + 1 || lv[l].h < 2 * B + 1)
            break;
        weight[l] = (uint32_t)(65536.0 / scale[l]);
        lv[l].p = (uint8_t *)malloc((size_t)lv[l].w * (size_t)lv[l].h);
        if (l == 0)
            memcpy(lv[0].p, img, (size_t)w * (size_t)h);
        else if (odd)
            ref_half(&lv[l - 1], &lv[l]);
        else
            ref_box(&lv[c.half_octaves ? l - 2 : l - 1], &lv[l]);
        L = l + 1;
    }
    /* the shares, from the grid alone: what is left times the level's
     * weight over the remaining levels' (the last: all that is left), at
     * most cell_cap per cell that holds a pixel of [B, w - B) x [B, h - B) */
    left = (size_t)c.max_features;
    for (l = 0; l < L; l++) {
        uint64_t wsum = 0;
        size_t got = ref_level_corners(&lv[l], &c, scale[l], cand), q, i, most;
        for (j = l; j < L; j++)
            wsum += weight[j];
        q = l == L - 1 ? left : (size_t)((uint64_t)left * weight[l] / wsum);
        most = (size_t)ref_cells(lv[l].w, c.cell_size) * (size_t)ref_cells(lv[l].h, c.cell_size) *
               (size_t)c.cell_cap;
        if (q > most)
            q = most;
        left -= q;
        if (got > q)
            got = q;
        for (i = 0; i < got; i++)
            ref_describe(&lv[l], &cand[i], l, &out[n + i]);
        n += got;
    }
    for (l = 0; l < L; l++)
        free(lv[l].p);
    free(cand);
    *count = n;
    return 0;
}
