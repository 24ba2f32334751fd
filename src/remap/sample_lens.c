/* The lens plans' sampler: each knot interval's quadratic (span_lens.c's
 * lens_run) stepped per pixel, two integer adds per coordinate, instead of
 * short linear spans whose set-up would cost more than their pixels. The
 * taps and weights come from the position as in every sampler (sample.c's
 * formulas: the same bytes at the same positions). An interval whose every
 * pixel has all its taps inside the source takes the fast loops (the
 * plan's SIMD kernel on the coordinate list where there is one); the rest
 * go pixel by pixel through sample.c's border-aware path. */
#include "remap_internal.h"
#include <string.h>

/* Least and largest X_t >> 16 of axis i over the run's pixels: at the ends
 * or next to the vertex of the quadratic (its differences d + t dd change
 * sign once). */
static void run_extremes(const lens_run *r, int i, int32_t *mn, int32_t *mx)
{
    int t[5], j, n = 2;
    t[0] = 0;
    t[1] = r->L - 1;
    if (r->dd[i] != 0) {
        double tv = -(double)r->d[i] / (double)r->dd[i];
        if (tv > 0.0 && tv < (double)r->L) {
            int f = (int)tv;
            t[n++] = f > 0 ? f - 1 : 0;
            t[n++] = f;
            t[n++] = f + 1 < r->L ? f + 1 : r->L - 1;
        }
    }
    *mn = *mx = lens_run_at(r, i, t[0]);
    for (j = 1; j < n; j++) {
        int32_t p = lens_run_at(r, i, t[j]);
        if (p < *mn) *mn = p;
        if (p > *mx) *mx = p;
    }
}

/* 1 if every tap of every pixel of r is inside the source (as
 * span_set_interior); *ylo, *yhi: the source rows read. */
static int run_interior(const plan_t *pl, const lens_run *r, int32_t *ylo, int32_t *yhi)
{
    const uint32_t lo = (uint32_t)SAFE << 16;
    int32_t mn, mx;
    int i;
    for (i = 0; i < 2; i++) {
        const uint32_t w = (uint32_t)((i ? pl->p.src_height : pl->p.src_width) - 1) << 16;
        run_extremes(r, i, &mn, &mx);
        if (!((uint32_t)mn - lo < w && (uint32_t)mx - lo < w)) return 0;
    }
    *ylo = (mn >> 16) - SAFE;
    *yhi = (mx >> 16) - SAFE + 1;
    return 1;
}

/* GRAY8, the stepping fused with the sampling: X in 2^-32 px without the
 * SAFE bias, so its high word is the tap column and bits 24..31 the
 * weight (sample.c's interior_gray8 on the same position). */
static void quad_gray8(const lens_run *r, const unsigned char *const *tab, unsigned char *o)
{
    uint64_t X = (uint64_t)r->x[0] - ((uint64_t)SAFE << 32), Y = (uint64_t)r->x[1] - ((uint64_t)SAFE << 32);
    uint64_t dX = (uint64_t)r->d[0], dY = (uint64_t)r->d[1];
    const uint64_t ddX = (uint64_t)r->dd[0], ddY = (uint64_t)r->dd[1];
    int k;
    for (k = 0; k < r->L; k++) {
        const uint32_t ix = (uint32_t)(X >> 32), iy = (uint32_t)(Y >> 32);
        const int32_t fx = (int32_t)((uint32_t)X >> 24), fy = (int32_t)((uint32_t)Y >> 24);
        const unsigned char *r0 = tab[iy] + ix, *r1 = tab[iy + 1] + ix;
        int32_t top = ((int32_t)r0[0] << 8) + ((int32_t)r0[1] - r0[0]) * fx;
        int32_t bot = ((int32_t)r1[0] << 8) + ((int32_t)r1[1] - r1[0]) * fx;
        o[k] = (unsigned char)((top * 256 + (bot - top) * fy + 32768) >> 16);
        X += dX;
        dX += ddX;
        Y += dY;
        dY += ddY;
    }
}

/* One pixel at the unbiased 16.16 position (qx, qy >> 8 taken), C-channel
 * 8-bit or GRAY16 (sample.c's interior formulas per channel). */
static void px_n8(uint32_t qx, uint32_t qy, int C, const unsigned char *const *tab, unsigned char *o)
{
    const int32_t fx = (int32_t)(qx & 255u), fy = (int32_t)(qy & 255u);
    const unsigned char *r0 = tab[qy >> 8] + (qx >> 8) * (uint32_t)C;
    const unsigned char *r1 = tab[(qy >> 8) + 1] + (qx >> 8) * (uint32_t)C;
    int c;
    for (c = 0; c < C; c++) {
        int32_t top = ((int32_t)r0[c] << 8) + ((int32_t)r0[c + C] - r0[c]) * fx;
        int32_t bot = ((int32_t)r1[c] << 8) + ((int32_t)r1[c + C] - r1[c]) * fx;
        o[c] = (unsigned char)((top * 256 + (bot - top) * fy + 32768) >> 16);
    }
}

static void px_gray16(uint32_t qx, uint32_t qy, const unsigned char *const *tab, unsigned char *ob)
{
    const uint32_t fx = qx & 255u, fy = qy & 255u;
    const uint16_t *r0 = (const uint16_t *)(const void *)tab[qy >> 8] + (qx >> 8);
    const uint16_t *r1 = (const uint16_t *)(const void *)tab[(qy >> 8) + 1] + (qx >> 8);
    uint32_t top = r0[0] * (256u - fx) + r0[1] * fx;
    uint32_t bot = r1[0] * (256u - fx) + r1[1] * fx;
    uint16_t v = (uint16_t)((top * (256u - fy) + bot * fy + 32768u) >> 16);
    memcpy(ob, &v, sizeof v);
}

/* The portable path for every plain format: the stepping fused with the
 * sampling (no coordinate buffer: small stacks on the M4). */
static void run_portable(const plan_t *pl, const lens_run *r, const unsigned char *const *tab, unsigned char *o)
{
    const epr_remap_pixel_format f = pl->p.format;
    const int C = channels_of(f), bpp = pl->bpp;
    const uint64_t b = (uint64_t)SAFE << 32;
    uint64_t X = (uint64_t)r->x[0] - b, Y = (uint64_t)r->x[1] - b, dX = (uint64_t)r->d[0], dY = (uint64_t)r->d[1];
    const uint64_t ddX = (uint64_t)r->dd[0], ddY = (uint64_t)r->dd[1];
    int k;
    if (f == EPR_REMAP_PIX_GRAY8) {
        quad_gray8(r, tab, o);
        return;
    }
    for (k = 0; k < r->L; k++, o += bpp) {
        const uint32_t qx = (uint32_t)(X >> 24), qy = (uint32_t)(Y >> 24);
        if (f == EPR_REMAP_PIX_GRAY16) px_gray16(qx, qy, tab, o);
        else px_n8(qx, qy, C, tab, o);
        X += dX;
        dX += ddX;
        Y += dY;
        dY += ddY;
    }
}

#if EPR_RM_HAVE_X86 || EPR_RM_HAVE_NEON
/* The run's positions, unbiased 16.16 with BIAS_ROUND (simd_run's form). */
static void run_coords(const lens_run *r, int32_t *xs, int32_t *ys)
{
    uint64_t X = (uint64_t)r->x[0], Y = (uint64_t)r->x[1], dX = (uint64_t)r->d[0], dY = (uint64_t)r->d[1];
    const uint64_t ddX = (uint64_t)r->dd[0], ddY = (uint64_t)r->dd[1];
    const uint32_t b = (uint32_t)SAFE << 16;
    int k;
    for (k = 0; k < r->L; k++) {
        xs[k] = (int32_t)((uint32_t)(X >> 16) - b);
        ys[k] = (int32_t)((uint32_t)(Y >> 16) - b);
        X += dX;
        dX += ddX;
        Y += dY;
        dY += ddY;
    }
}

/* The plan's SIMD kernel on the run's coordinate list; 0: not taken. */
static int run_simd(const plan_t *pl, const lens_run *r, int32_t ylo, int32_t yhi,
                    const unsigned char *const *tab, unsigned char *o)
{
    /* a SIMD kernel's last whole group past the run, then its padding */
    int32_t xs[EPR_RM_LENS_KNOT_MAX + 8 + 2 * SIMD_GROUP], ys[EPR_RM_LENS_KNOT_MAX + 8 + 2 * SIMD_GROUP];
    if (pl->kernel == EPR_RM_KERNEL_PORTABLE) return 0;
#if EPR_RM_HAVE_X86
    if (pl->kernel == EPR_RM_KERNEL_AVX2 || pl->kernel == EPR_RM_KERNEL_AVX512) epr_rm_lens_coords_avx2(r, xs, ys);
    else run_coords(r, xs, ys);
#else
    run_coords(r, xs, ys);
#endif
    return epr_rm_sample_coords_simd(pl, xs, ys, r->L, ylo, yhi, tab, o);
}
#endif

/* An interior run (source rows [ylo, yhi]) into o. */
static void interior_run(const plan_t *pl, const lens_run *r, int32_t ylo, int32_t yhi,
                         const unsigned char *const *tab, unsigned char *o)
{
#if EPR_RM_HAVE_X86 || EPR_RM_HAVE_NEON
    if (run_simd(pl, r, ylo, yhi, tab, o)) return;
#else
    (void)ylo; (void)yhi;
#endif
    run_portable(pl, r, tab, o);
}

void epr_rm_lens_sample_row(const plan_t *pl, const unsigned char *const *tab, span *spans, int v,
                            unsigned char *dst)
{
    const row_info *ri = &pl->rows[v];
    const size_t bpp = (size_t)pl->bpp;
    int u = ri->u_lo, chain = 0, t, k;
    lens_run r;
    while (u <= ri->u_hi) {
        int32_t ylo, yhi;
        epr_rm_lens_run(pl, v, u, chain, &r);
        chain = 1;
        if (r.quad && run_interior(pl, &r, &ylo, &yhi)) {
            interior_run(pl, &r, ylo, yhi, tab, dst + (size_t)r.a * bpp);
        } else {
            for (t = 0; t < r.L; t += k) {
                for (k = 0; k < SPAN_CHUNK && t + k < r.L; k++) epr_rm_lens_px(pl, v, &r, t + k, &spans[k]);
                epr_rm_sample_spans(pl, spans, k, tab, dst);
            }
        }
        u = r.a + r.L;
    }
}
