/* The dispatch of the SIMD interior samplers (remap_simd.h): which kernels
 * this build and CPU can run, the choice stored in the plan, and the
 * per-span check that the span's source rows are equally spaced in memory
 * (the frame driver's always are; a ring's are except where it wraps; a
 * pull callback's may not be), which the kernels need to address taps as
 * 32-bit offsets. Anything else takes the portable sampler. */
#include "remap_internal.h"

int epr_rm_kernel_available(int k)
{
    switch (k) {
    case EPR_RM_KERNEL_PORTABLE: return 1;
#if EPR_RM_HAVE_X86
    case EPR_RM_KERNEL_SSE2: return 1;   /* x86-64 baseline */
    case EPR_RM_KERNEL_AVX2:
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx2") != 0;
    case EPR_RM_KERNEL_AVX512:
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
               __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
               __builtin_cpu_supports("avx512vbmi");
#endif
#if EPR_RM_HAVE_NEON
    case EPR_RM_KERNEL_NEON: return 1;   /* part of every aarch64 core */
#endif
    default: return 0;
    }
}

/* SSE2 is not chosen: without gathers or byte shuffles it measured no
 * faster than the portable path, which the compiler already vectorises for
 * SSE2 (it stays available to epr_rm_plan_set_kernel, and tested). */
int epr_rm_kernel_best(void)
{
    static const int order[] = {EPR_RM_KERNEL_AVX512, EPR_RM_KERNEL_AVX2, EPR_RM_KERNEL_NEON};
    int i;
    for (i = 0; i < (int)(sizeof order / sizeof order[0]); i++)
        if (epr_rm_kernel_available(order[i])) return order[i];
    return EPR_RM_KERNEL_PORTABLE;
}

epr_status epr_rm_plan_set_kernel(epr_remap_plan *plan, int k)
{
    if (!plan_ok(plan) || !epr_rm_kernel_available(k)) return EPR_ERR_ARG;
    plan->kernel = k;
    return EPR_OK;
}

#if EPR_RM_HAVE_X86 || EPR_RM_HAVE_NEON
/* Rows lo..hi of tab equally spaced: *stride their spacing, and every tap
 * offset (hi - lo - 1) |stride| + row_bytes within int32. */
static int rows_uniform(const unsigned char *const *tab, int32_t lo, int32_t hi, size_t row_bytes,
                        int32_t *stride)
{
    uintptr_t b = (uintptr_t)tab[lo], d = (uintptr_t)tab[lo + 1] - b, mag;
    int32_t r;
    int neg = d > UINTPTR_MAX / 2;
    for (r = lo + 2; r <= hi; r++)
        if ((uintptr_t)tab[r] - b != d * (uintptr_t)(r - lo)) return 0;
    mag = neg ? (uintptr_t)0 - d : d;
    if (mag > (uintptr_t)INT32_MAX || row_bytes > (size_t)INT32_MAX) return 0;
    if ((uint64_t)mag * (uint64_t)(hi - lo) + (uint64_t)row_bytes > (uint64_t)INT32_MAX) return 0;
    *stride = neg ? -(int32_t)mag : (int32_t)mag;
    return 1;
}

/* Spans s[0..*m) of n: interior, at most SIMD_RUN_MAX pixels in all (at
 * least the first span's), their source rows [*lo, *hi]. */
static void run_extent(const span *s, int n, int *m, int32_t *lo, int32_t *hi)
{
    int32_t px = 0, ya, yb;
    int i;
    *lo = INT32_MAX;
    *hi = INT32_MIN;
    for (i = 0; i < n && s[i].interior && (i == 0 || px + s[i].n <= SIMD_RUN_MAX); i++) {
        px += s[i].n;
        span_rows(&s[i], &ya, &yb);
        if (ya > yb) { int32_t t = ya; ya = yb; yb = t; }
        if (ya < *lo) *lo = ya;
        if (yb + 1 > *hi) *hi = yb + 1;
    }
    *m = i;
}

/* 1: kernel kind k has a sampler for fmt (every kernel takes the 8-bit
 * formats; the gather kernels gray16 too). */
static int kernel_takes(int k, epr_remap_pixel_format fmt)
{
    return fmt != EPR_REMAP_PIX_GRAY16 || k == EPR_RM_KERNEL_AVX2 || k == EPR_RM_KERNEL_AVX512;
}

/* The kernel call for pixels [0, q->n) of the run (q->n <= SIMD_RUN_MAX). */
static int run_kernel(int kernel, epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o)
{
    switch (kernel) {
    case EPR_RM_KERNEL_SSE2: return epr_rm_span_sse2(fmt, q, o);
    case EPR_RM_KERNEL_AVX2: return epr_rm_span_avx2(fmt, q, o);
    case EPR_RM_KERNEL_AVX512: return epr_rm_span_avx512(fmt, q, o);
    case EPR_RM_KERNEL_NEON: return epr_rm_span_neon(fmt, q, o);
    default: return 0;
    }
}

/* Positions of every pixel of spans s[0..m) (unbiased) into xs, ys: the
 * portable form (the compiler vectorises the induction) or, where the
 * kernel has one, its own. Returns the pixel count. */
static int32_t fill_portable(const span *s, int m, int32_t *xs, int32_t *ys)
{
    int32_t p = 0, k;
    int i;
    for (i = 0; i < m; i++) {
        uint32_t x = (uint32_t)s[i].x - ((uint32_t)SAFE << 16), y = (uint32_t)s[i].y - ((uint32_t)SAFE << 16);
        uint32_t dx = (uint32_t)s[i].dx, dy = (uint32_t)s[i].dy;
        int32_t *px = xs + p, *py = ys + p;
        for (k = 0; k < s[i].n; k++) {
            px[k] = (int32_t)x;
            py[k] = (int32_t)y;
            x += dx;
            y += dy;
        }
        p += s[i].n;
    }
    return p;
}

static int32_t fill_positions(int kernel, const span *s, int m, int32_t *xs, int32_t *ys)
{
    int32_t p = 0;
    int i;
    if (kernel != EPR_RM_KERNEL_AVX512) return fill_portable(s, m, xs, ys);
    for (i = 0; i < m; i++) {
        epr_rm_fill_avx512(s[i].x - ((int32_t)SAFE << 16), s[i].y - ((int32_t)SAFE << 16), s[i].dx, s[i].dy,
                           s[i].n, xs + p, ys + p);
        p += s[i].n;
    }
    return p;
}

/* The n >= 1 positions xs, ys (room for SIMD_GROUP more) padded by the
 * last one to a whole group, then the plan's kernel over them from the
 * rows tab[lo..hi] (q->stride set by rows_uniform) into o. */
static int run_positions(const plan_t *pl, simd_run *q, const unsigned char *const *tab, int32_t lo, int32_t hi,
                         int32_t *xs, int32_t *ys, int n, unsigned char *o)
{
    int j;
    for (j = n; j < n + SIMD_GROUP; j++) {
        /* NOLINTNEXTLINE(clang-analyzer-core.uninitialized.Assign): xs[0..n) filled by the caller */
        xs[j] = xs[n - 1];
        ys[j] = ys[n - 1];
    }
    q->r0 = tab[lo];
    q->y0 = lo;
    q->y1 = hi;
    q->sw = pl->p.src_width;
    q->n = n;
    q->x = xs;
    q->y = ys;
    return run_kernel(pl->kernel, pl->p.format, q, o);
}

/* Samples the interior spans at the start of s[0..n) (output at dst, the
 * row) with the plan's kernel; returns how many, 0 to leave s[0] to the
 * portable sampler. The positions are written out per pixel so that the
 * kernel works on whole groups across span boundaries. */
int epr_rm_sample_simd(const plan_t *pl, const span *s, int n, const unsigned char *const *tab,
                       unsigned char *dst)
{
    /* room for a fill's last whole vector past the run, then the padding */
    int32_t xs[SIMD_RUN_MAX + 2 * SIMD_GROUP], ys[SIMD_RUN_MAX + 2 * SIMD_GROUP];
    int32_t lo, hi, p;
    simd_run q;
    int m;
    if (pl->kernel == EPR_RM_KERNEL_PORTABLE || pl->p.src_width < 4 || !kernel_takes(pl->kernel, pl->p.format))
        return 0;
    run_extent(s, n, &m, &lo, &hi);
    if (m == 0 || s[0].n > SIMD_RUN_MAX) return 0;
    if (!rows_uniform(tab, lo, hi, epr_rm_src_row_bytes(pl), &q.stride)) {
        /* e.g. a ring that wraps within the run: try the first span alone */
        run_extent(s, 1, &m, &lo, &hi);
        if (!rows_uniform(tab, lo, hi, epr_rm_src_row_bytes(pl), &q.stride)) return 0;
    }
    p = fill_positions(pl->kernel, s, m, xs, ys);   /* p >= 1: m >= 1 spans of n >= 1 */
    return run_positions(pl, &q, tab, lo, hi, xs, ys, p, dst + (size_t)s[0].u0 * (size_t)pl->bpp) ? m : 0;
}

/* The lens sampler's coordinate lists (contract in remap_internal.h). */
int epr_rm_sample_coords_simd(const plan_t *pl, int32_t *xs, int32_t *ys, int n, int32_t lo, int32_t hi,
                              const unsigned char *const *tab, unsigned char *o)
{
    simd_run q;
    if (pl->kernel == EPR_RM_KERNEL_PORTABLE || pl->p.src_width < 4 || !kernel_takes(pl->kernel, pl->p.format))
        return 0;
    if (!rows_uniform(tab, lo, hi, epr_rm_src_row_bytes(pl), &q.stride)) return 0;
    return run_positions(pl, &q, tab, lo, hi, xs, ys, n, o);
}

#endif
