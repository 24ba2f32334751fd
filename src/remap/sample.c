/* The samplers, one per pixel format, and one output row from the
 * generator's spans. Bilinear with 8-bit weights: result = round-half-up of
 * ((1-fy)((1-fx) p00 + fx p01) + fy((1-fx) p10 + fx p11)) with fx, fy in
 * 1/256. Interior spans (every tap inside) run a branch-free loop per
 * format; the rest the border-aware edge_span. */
#include "remap_internal.h"
#include "sample_dsp.h"
#include <string.h>

/* The staged RGB8/RGBA8 sampler where the compiler can use 16-bit vector
 * lanes, else the scalar loop (see EPR_REMAP_STAGED in remap.h). */
#ifndef EPR_REMAP_STAGED
#if defined(__SSE2__) || defined(_M_X64) || defined(__ARM_NEON) || defined(__ARM_NEON__) || \
    defined(__aarch64__) || defined(__ALTIVEC__) || defined(__riscv_vector)
#define EPR_REMAP_STAGED 1
#else
#define EPR_REMAP_STAGED 0
#endif
#endif

static void interior_gray8(const span *s, const unsigned char *const *tab, unsigned char *o)
{
    int32_t x = s->x - ((int32_t)SAFE << 16), y = s->y - ((int32_t)SAFE << 16);
    int32_t dx = s->dx, dy = s->dy, k, n = s->n;
    for (k = 0; k < n; k++) {
        uint32_t qx = (uint32_t)x >> 8, qy = (uint32_t)y >> 8;
        int32_t fx = (int32_t)(qx & 255u), fy = (int32_t)(qy & 255u);
        const unsigned char *r0 = tab[qy >> 8] + (qx >> 8);
        const unsigned char *r1 = tab[(qy >> 8) + 1] + (qx >> 8);
        int32_t top = ((int32_t)r0[0] << 8) + ((int32_t)r0[1] - r0[0]) * fx;
        int32_t bot = ((int32_t)r1[0] << 8) + ((int32_t)r1[1] - r1[0]) * fx;
        o[k] = (unsigned char)((top * 256 + (bot - top) * fy + 32768) >> 16);
        x += dx;
        y += dy;
    }
}

/* Multi-channel 8-bit, scalar: one loop per channel. */
#if !EPR_REMAP_STAGED
#define INTERIOR_N8(NAME, C)                                                              \
static void NAME(const span *s, const unsigned char *const *tab, unsigned char *o)       \
{                                                                                         \
    int32_t x = s->x - ((int32_t)SAFE << 16), y = s->y - ((int32_t)SAFE << 16);           \
    int32_t dx = s->dx, dy = s->dy, k, c, n = s->n;                                       \
    for (k = 0; k < n; k++, o += C) {                                                     \
        uint32_t qx = (uint32_t)x >> 8, qy = (uint32_t)y >> 8;                            \
        int32_t fx = (int32_t)(qx & 255u), fy = (int32_t)(qy & 255u);                     \
        const unsigned char *r0 = tab[qy >> 8] + (qx >> 8) * C;                           \
        const unsigned char *r1 = tab[(qy >> 8) + 1] + (qx >> 8) * C;                     \
        for (c = 0; c < C; c++) {                                                         \
            int32_t top = ((int32_t)r0[c] << 8) + ((int32_t)r0[c + C] - r0[c]) * fx;      \
            int32_t bot = ((int32_t)r1[c] << 8) + ((int32_t)r1[c + C] - r1[c]) * fx;      \
            o[c] = (unsigned char)((top * 256 + (bot - top) * fy + 32768) >> 16);         \
        }                                                                                 \
        x += dx;                                                                          \
        y += dy;                                                                          \
    }                                                                                     \
}
INTERIOR_N8(interior_rgb8, 3)
INTERIOR_N8(interior_rgba8, 4)
#else
/* Staged: per span, (1) gather the four taps and the weights of every pixel
 * into small buffers laid out like the output row, with one 4-byte copy per
 * tap (C = 3: the stray fourth byte is overwritten by the next pixel or lands
 * in the padding), then (2) interpolate every byte in a loop the compiler
 * vectorises, 16-bit arithmetic only. The vertical step t (256 - fy) + u fy
 * needs 24 bits, so it is split exactly: with t = 256 th + tl, u = 256 uh + ul,
 *   H = th (256 - fy) + uh fy, L = tl (256 - fy) + ul fy  (both in [0, 65280])
 *   floor((t (256 - fy) + u fy + 32768) / 65536) = floor((H + floor(L / 256) + 128) / 256)
 * (the left side is 256 H + L + 32768 over 65536; dropping L mod 256 < 256
 * cannot cross a multiple of 256 in the numerator's quotient), and
 * H + floor(L / 256) + 128 <= 65535 because the result is <= 255.
 * Each lane's (b - a) fx and friends are exact mod 2^16 since the true
 * results lie in [0, 65280]. */
#define STAGE_MAX (EPR_REMAP_MAX_SPAN * 4)

static uint16_t lerp_byte(unsigned a, unsigned b, unsigned c, unsigned d, uint16_t fx, uint16_t fy)
{
    uint16_t t = (uint16_t)((a << 8) + (uint16_t)(b - a) * fx);
    uint16_t u = (uint16_t)((c << 8) + (uint16_t)(d - c) * fx);
    uint16_t th = (uint16_t)(t >> 8), uh = (uint16_t)(u >> 8);
    uint16_t tl = (uint16_t)(t & 255u), ul = (uint16_t)(u & 255u);
    uint16_t hi = (uint16_t)((th << 8) + (uint16_t)(uh - th) * fy);
    uint16_t lo = (uint16_t)((tl << 8) + (uint16_t)(ul - tl) * fy);
    return (uint16_t)((uint16_t)(hi + (lo >> 8) + 128u) >> 8);
}

/* Exactly 16 bytes: one or two vector iterations, no remainder loop. */
static void stage_lerp16(const unsigned char *restrict a, const unsigned char *restrict b,
                         const unsigned char *restrict c, const unsigned char *restrict d,
                         const unsigned char *restrict wx, const unsigned char *restrict wy,
                         unsigned char *restrict o)
{
    int i;
    /* NOLINTNEXTLINE(clang-analyzer-core.CallAndMessage): all 16 gathered */
    for (i = 0; i < 16; i++) o[i] = (unsigned char)lerp_byte(a[i], b[i], c[i], d[i], wx[i], wy[i]);
}

/* n bytes in blocks of 16; the last block overlaps the one before (its
 * bytes are recomputed to the same values), so no scalar tail. */
static void stage_lerp(const unsigned char *a, const unsigned char *b, const unsigned char *c,
                       const unsigned char *d, const unsigned char *wx, const unsigned char *wy,
                       unsigned char *o, int n)
{
    int i;
    if (n < 16) {
        /* NOLINTNEXTLINE(clang-analyzer-core.CallAndMessage): all n bytes gathered */
        for (i = 0; i < n; i++) o[i] = (unsigned char)lerp_byte(a[i], b[i], c[i], d[i], wx[i], wy[i]);
        return;
    }
    for (i = 0; i + 16 <= n; i += 16) stage_lerp16(a + i, b + i, c + i, d + i, wx + i, wy + i, o + i);
    if (i < n) {
        i = n - 16;
        stage_lerp16(a + i, b + i, c + i, d + i, wx + i, wy + i, o + i);
    }
}

/* C = 3: the right taps' 4-byte copy reads one byte past the pixel pair,
 * allowed only while that byte is still in the source row (ix <= sw - 3 for
 * the whole span; else exact 3-byte copies). The six buffers are rows of one
 * array so that a single base register addresses all of them. */
#define STAGE_ROW (STAGE_MAX + 4)
#define STAGED_GATHER(C, NB)                                                                  \
    for (k = 0; k < n; k++) {                                                                 \
        uint32_t qx = (uint32_t)x >> 8, qy = (uint32_t)y >> 8;                                \
        uint32_t wx = (qx & 255u) * 0x01010101u, wy = (qy & 255u) * 0x01010101u;              \
        const unsigned char *r0 = tab[qy >> 8] + (qx >> 8) * C;                               \
        const unsigned char *r1 = tab[(qy >> 8) + 1] + (qx >> 8) * C;                         \
        unsigned char *q = st + C * k;                                                        \
        memcpy(q, r0, 4);                                                                     \
        memcpy(q + STAGE_ROW, r0 + C, NB);                                                    \
        memcpy(q + 2 * STAGE_ROW, r1, 4);                                                     \
        memcpy(q + 3 * STAGE_ROW, r1 + C, NB);                                                \
        memcpy(q + 4 * STAGE_ROW, &wx, 4);                                                    \
        memcpy(q + 5 * STAGE_ROW, &wy, 4);                                                    \
        x += dx;                                                                              \
        y += dy;                                                                              \
    }
#define STAGED_N8(NAME, C)                                                                    \
static void NAME(const span *s, const unsigned char *const *tab, unsigned char *o, int sw)    \
{                                                                                             \
    unsigned char st[6 * STAGE_ROW];                                                          \
    int32_t x = s->x - ((int32_t)SAFE << 16), y = s->y - ((int32_t)SAFE << 16);               \
    int32_t dx = s->dx, dy = s->dy, k, n = s->n, xl = x + (n - 1) * dx;                       \
    if (C == 4 || ((x > xl ? x : xl) >> 16) <= sw - 3) {                                      \
        STAGED_GATHER(C, 4)                                                                   \
    } else {                                                                                  \
        STAGED_GATHER(C, 3)                                                                   \
    }                                                                                         \
    stage_lerp(st, st + STAGE_ROW, st + 2 * STAGE_ROW, st + 3 * STAGE_ROW, st + 4 * STAGE_ROW, \
               st + 5 * STAGE_ROW, o, C * n);                                                 \
}
STAGED_N8(staged_rgb8, 3)
STAGED_N8(staged_rgba8, 4)
#endif

static void interior_gray16(const span *s, const unsigned char *const *tab, unsigned char *ob)
{
    int32_t x = s->x - ((int32_t)SAFE << 16), y = s->y - ((int32_t)SAFE << 16);
    int32_t dx = s->dx, dy = s->dy, k, n = s->n;
    uint16_t *o = (uint16_t *)(void *)ob;
    for (k = 0; k < n; k++) {
        uint32_t qx = (uint32_t)x >> 8, qy = (uint32_t)y >> 8;
        uint32_t fx = qx & 255u, fy = qy & 255u;
        const uint16_t *r0 = (const uint16_t *)(const void *)tab[qy >> 8] + (qx >> 8);
        const uint16_t *r1 = (const uint16_t *)(const void *)tab[(qy >> 8) + 1] + (qx >> 8);
        /* Unsigned sum of non-negative terms: at most 65535 * 65536 + 32768 < 2^32. */
        uint32_t top = r0[0] * (256u - fx) + r0[1] * fx;
        uint32_t bot = r1[0] * (256u - fx) + r1[1] * fx;
        o[k] = (uint16_t)((top * (256u - fy) + bot * fy + 32768u) >> 16);
        x += dx;
        y += dy;
    }
}

/* Border-aware path: any pixel, taps outside the source take the fill value
 * (constant) or the nearest edge pixel (replicate). Same arithmetic. */
static void edge_span(const plan_t *pl, const span *s, const unsigned char *const *tab,
                      unsigned char *o)
{
    const int C = channels_of(pl->p.format), bpp = pl->bpp;
    const int sw = pl->p.src_width, sh = pl->p.src_height;
    const int rep = pl->p.border == EPR_REMAP_BORDER_REPLICATE;
    const int wide = pl->p.format == EPR_REMAP_PIX_GRAY16;
    int32_t x = s->x, y = s->y, k;
    for (k = 0; k < s->n; k++, o += bpp, x += s->dx, y += s->dy) {
        int32_t qx = x >> 8, qy = y >> 8;
        uint32_t fx = (uint32_t)qx & 255u, fy = (uint32_t)qy & 255u;
        int32_t ix = (qx >> 8) - SAFE, iy = (qy >> 8) - SAFE;
        int32_t xs[2], ys[2];
        int inx[2], iny[2], c, a, b;
        xs[0] = ix; xs[1] = ix + 1; ys[0] = iy; ys[1] = iy + 1;
        for (a = 0; a < 2; a++) {
            if (rep) {
                xs[a] = xs[a] < 0 ? 0 : xs[a] >= sw ? sw - 1 : xs[a];
                ys[a] = ys[a] < 0 ? 0 : ys[a] >= sh ? sh - 1 : ys[a];
                inx[a] = iny[a] = 1;
            } else {
                inx[a] = xs[a] >= 0 && xs[a] < sw;
                iny[a] = ys[a] >= 0 && ys[a] < sh;
            }
        }
        if (!rep && !((inx[0] || inx[1]) && (iny[0] || iny[1]))) {
            /* No tap inside: exactly the fill value. */
            for (c = 0; c < C; c++) {
                if (wide) ((uint16_t *)(void *)o)[c] = pl->p.fill[c];
                else o[c] = (unsigned char)pl->p.fill[c];
            }
            continue;
        }
        for (c = 0; c < C; c++) {
            uint32_t t[2][2], top, bot;
            for (a = 0; a < 2; a++)
                for (b = 0; b < 2; b++) {
                    if (iny[a] && inx[b]) {
                        if (wide) t[a][b] = ((const uint16_t *)(const void *)tab[ys[a]])[xs[b]];
                        else t[a][b] = tab[ys[a]][xs[b] * C + c];
                    } else {
                        t[a][b] = pl->p.fill[c];
                    }
                }
            top = t[0][0] * (256u - fx) + t[0][1] * fx;
            bot = t[1][0] * (256u - fx) + t[1][1] * fx;
            if (wide) ((uint16_t *)(void *)o)[c] = (uint16_t)((top * (256u - fy) + bot * fy + 32768u) >> 16);
            else o[c] = (unsigned char)((top * (256u - fy) + bot * fy + 32768u) >> 16);
        }
    }
}

static void fill_pixels(const plan_t *pl, unsigned char *o, int n)
{
    const int C = channels_of(pl->p.format);
    int k, c;
    if (n <= 0) return;
    if (pl->p.format == EPR_REMAP_PIX_GRAY16) {
        uint16_t *w = (uint16_t *)(void *)o;
        for (k = 0; k < n; k++) w[k] = pl->p.fill[0];
        return;
    }
    if (C == 1) {
        memset(o, pl->p.fill[0], (size_t)n);
        return;
    }
    for (k = 0; k < n; k++, o += C)
        for (c = 0; c < C; c++) o[c] = (unsigned char)pl->p.fill[c];
}

/* The interior sampler of format fmt (every tap inside the source; sw the
 * source width). */
static void interior_span(epr_remap_pixel_format fmt, int sw, const span *s, const unsigned char *const *tab,
                          unsigned char *o)
{
#if EPR_REMAP_DSP   /* the DSP extension's samplers (sample_dsp.c), same bytes */
    if (fmt == EPR_REMAP_PIX_GRAY8) { epr_rm_dsp_gray8(s, tab, o); return; }
    if (fmt == EPR_REMAP_PIX_RGBA8) { epr_rm_dsp_rgba8(s, tab, o); return; }
    if (fmt == EPR_REMAP_PIX_GRAY16) { epr_rm_dsp_gray16(s, tab, o); return; }
    if (fmt == EPR_REMAP_PIX_RGB8) { epr_rm_dsp_rgb8(s, tab, o); return; }
#endif
    if (fmt == EPR_REMAP_PIX_GRAY8) interior_gray8(s, tab, o);
#if EPR_REMAP_STAGED
    else if (fmt == EPR_REMAP_PIX_RGB8) staged_rgb8(s, tab, o, sw);
    else if (fmt == EPR_REMAP_PIX_RGBA8) staged_rgba8(s, tab, o, sw);
#else
    else if (fmt == EPR_REMAP_PIX_RGB8) interior_rgb8(s, tab, o);
    else if (fmt == EPR_REMAP_PIX_RGBA8) interior_rgba8(s, tab, o);
#endif
    else interior_gray16(s, tab, o);
#if !EPR_REMAP_STAGED
    (void)sw;
#endif
}

/* Pixel k of span s has every tap inside the source (as span_set_interior
 * for one pixel). */
static int px_inside(const plan_t *pl, const span *s, int32_t k)
{
    const uint32_t lo = (uint32_t)SAFE << 16;
    uint32_t x = (uint32_t)s->x + (uint32_t)k * (uint32_t)s->dx - lo;
    uint32_t y = (uint32_t)s->y + (uint32_t)k * (uint32_t)s->dy - lo;
    return (x < ((uint32_t)(pl->p.src_width - 1) << 16)) & (y < ((uint32_t)(pl->p.src_height - 1) << 16));
}

/* Interior spans from s[0] (count of them at most, contiguous, output row
 * dst): the target's fast sampler where there is one (DSP extension, or the
 * plan's SIMD kernel), else the portable one. Returns the spans done. */
static int interior_run(const plan_t *pl, const span *s, int count, const unsigned char *const *tab,
                        unsigned char *dst)
{
    int m;
#if EPR_REMAP_DSP
    return epr_rm_dsp_run(pl->p.format, s, count, tab, dst);
#endif
    if ((m = epr_rm_sample_simd(pl, s, count, tab, dst)) > 0) return m;
    interior_span(pl->p.format, pl->p.src_width, s, tab, dst + (size_t)s->u0 * (size_t)pl->bpp);
    return 1;
}

/* A span not wholly inside (output row dst): positions are linear in k and
 * the inside is a box, so its inside pixels are one run [a, b); that run
 * takes the interior sampler, the pixels before and after it the
 * border-aware one (same bytes either way, far fewer instructions). */
void epr_rm_sample_mixed(const plan_t *pl, const span *s, const unsigned char *const *tab, unsigned char *dst)
{
    int32_t a = 0, b = s->n;
    span part = *s;
    unsigned char *o = dst + (size_t)s->u0 * (size_t)pl->bpp;
    while (a < b && !px_inside(pl, s, a)) a++;
    while (b > a && !px_inside(pl, s, b - 1)) b--;
    if (a > 0) {
        part.n = a;
        edge_span(pl, &part, tab, o);
    }
    if (b > a) {
        part.u0 = s->u0 + a;
        part.x = (int32_t)((uint32_t)s->x + (uint32_t)a * (uint32_t)s->dx);
        part.y = (int32_t)((uint32_t)s->y + (uint32_t)a * (uint32_t)s->dy);
        part.n = b - a;
        part.interior = 1;
        (void)interior_run(pl, &part, 1, tab, dst);
    }
    if (b < s->n) {
        part.u0 = s->u0 + b;
        part.x = (int32_t)((uint32_t)s->x + (uint32_t)b * (uint32_t)s->dx);
        part.y = (int32_t)((uint32_t)s->y + (uint32_t)b * (uint32_t)s->dy);
        part.n = s->n - b;
        part.interior = 0;
        edge_span(pl, &part, tab, o + (size_t)b * (size_t)pl->bpp);
    }
}

void epr_rm_sample_row(const plan_t *pl, const remap_work *w, int v, unsigned char *dst)
{
    /* Locals: the output stores (bytes) could alias the work. */
    const row_info *ri = &pl->rows[v];
    const int bpp = pl->bpp;
    const unsigned char *const *tab = w->tab;
    span *const spans = w->spans;
    int u = ri->u_lo, n;
    if (is_yuv_fmt(pl->p.format)) { epr_rm_yuv_sample_row(pl, w, v, dst); return; }
    if (is_plane_fmt(pl->p.format)) { epr_rm_sample_plane_row(pl, w, v, dst); return; }
    fill_pixels(pl, dst, ri->u_lo);
    if (pl->gen == GEN_LENS) {   /* the quadratic stepped per pixel (sample_lens.c) */
        epr_rm_lens_sample_row(pl, tab, spans, v, dst);
        u = ri->u_hi + 1;
    }
#if EPR_REMAP_DSP   /* chord-form rows: span generation fused into the DSP samplers */
    if (pl->gen == GEN_HOMOGRAPHY && pl->int_spans && pl->gs.hom.chord && ri->u_lo <= ri->u_hi)
        epr_rm_dsp_row_chord(pl, v, tab, dst);
    else
#endif
    while ((n = gen_spans(pl, v, &u, spans)) > 0)
        epr_rm_sample_spans(pl, spans, n, tab, dst);
    if (ri->u_hi >= ri->u_lo)
        fill_pixels(pl, dst + (size_t)(ri->u_hi + 1) * (size_t)bpp, pl->p.dst_width - 1 - ri->u_hi);
    else
        fill_pixels(pl, dst + (size_t)ri->u_lo * (size_t)bpp, pl->p.dst_width - ri->u_lo);
}

/* For the lens sampler's pixels near or beyond the edges. */
void epr_rm_sample_spans(const plan_t *pl, span *s, int n, const unsigned char *const *tab, unsigned char *dst)
{
    int i;
    for (i = 0; i < n; i++) {
        if (!s[i].interior) epr_rm_sample_mixed(pl, &s[i], tab, dst);
        else i += interior_run(pl, &s[i], n - i, tab, dst) - 1;
    }
}
