/* The host SIMD interior samplers (not installed): which kernels exist, the
 * span form they take, and the dispatch (simd.c). Intrinsics live only in
 * sample_sse2.c, sample_avx2.c, sample_avx512.c and sample_neon.c; each
 * computes the portable sampler's formula (sample.c) bit for bit.
 *
 * The kernel is chosen once, at plan set-up (epr_rm_kernel_best: compiled
 * in, and on x86-64 the CPU reports it), and stored in the plan, so no
 * global state. EPR_REMAP_NO_SIMD (remap.h) compiles none of them in. */
#ifndef EPIRECT_REMAP_SIMD_H
#define EPIRECT_REMAP_SIMD_H

#include "epirect/remap.h"
#include <stdint.h>

#ifndef EPR_REMAP_NO_SIMD
#define EPR_REMAP_NO_SIMD 0
/* Positions x + k dx, y + k dy for k < n into xs, ys (whole vectors: up to
 * SIMD_GROUP - 1 entries past n are written too). */
void epr_rm_fill_avx512(int32_t x, int32_t y, int32_t dx, int32_t dy, int32_t n, int32_t *xs, int32_t *ys);

#endif

/* Which instruction sets this compiler/target can build kernels for. */
#if !EPR_REMAP_NO_SIMD && defined(__x86_64__) && defined(__GNUC__)
#define EPR_RM_HAVE_X86 1
#else
#define EPR_RM_HAVE_X86 0
/* Positions x + k dx, y + k dy for k < n into xs, ys (whole vectors: up to
 * SIMD_GROUP - 1 entries past n are written too). */
void epr_rm_fill_avx512(int32_t x, int32_t y, int32_t dx, int32_t dy, int32_t n, int32_t *xs, int32_t *ys);

#endif
#if !EPR_REMAP_NO_SIMD && defined(__aarch64__) && defined(__ARM_NEON) && !defined(__ARM_BIG_ENDIAN)
#define EPR_RM_HAVE_NEON 1
#else
#define EPR_RM_HAVE_NEON 0
/* Positions x + k dx, y + k dy for k < n into xs, ys (whole vectors: up to
 * SIMD_GROUP - 1 entries past n are written too). */
void epr_rm_fill_avx512(int32_t x, int32_t y, int32_t dx, int32_t dy, int32_t n, int32_t *xs, int32_t *ys);

#endif

/* Kernel kinds (values are stable: tests iterate over them). */
enum {
    EPR_RM_KERNEL_PORTABLE = 0,
    EPR_RM_KERNEL_SSE2 = 1,
    EPR_RM_KERNEL_AVX2 = 2,
    EPR_RM_KERNEL_AVX512 = 3,   /* avx512f, bw, vl, dq and vbmi */
    EPR_RM_KERNEL_NEON = 4,
    EPR_RM_KERNEL_COUNT = 5
};

/* A run of interior pixels (consecutive output pixels from one or more
 * interior spans) whose source rows are equally spaced in memory: pixel k
 * reads rows iy, iy + 1 at r0 + (iy - y0) stride + ix bpp, with
 * ix = x[k] >> 16, iy = y[k] >> 16 and weights bits 8..15 of x[k], y[k]
 * (positions unbiased, BIAS_ROUND included, non-negative). x, y hold n
 * positions and then SIMD_GROUP copies of the last one, so a kernel may
 * read whole groups. Rows y0..y1 are valid;
 * every tap offset, plus one row, fits in int32. */
#define SIMD_GROUP 16
#define SIMD_RUN_MAX 256   /* pixels per kernel call */
typedef struct simd_run {
    const unsigned char *r0;
    int32_t stride, y0, y1, sw, n;
    const int32_t *x, *y;
} simd_run;

/* 1: the CPU can run kernel kind k and it is compiled in (portable: always). */
int epr_rm_kernel_available(int k);
/* The fastest available kernel kind. */
int epr_rm_kernel_best(void);
/* Test hook: make plan use kernel kind k. EPR_ERR_ARG if k is unavailable
 * or plan is not a plan. */
epr_status epr_rm_plan_set_kernel(epr_remap_plan *plan, int k);

/* Per instruction set: 1 if the run was sampled into o (q->n pixels), 0
 * (a format the kernel does not take) to leave it to the portable sampler.
 * Every kernel takes sw >= 4. */
/* The entry point of a kernel not compiled in: takes nothing. */
#define EPR_RM_NO_KERNEL(name)                                                   \
    int name(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o)   \
    {                                                                            \
        (void)fmt; (void)q; (void)o;                                             \
        return 0;                                                                \
    }
int epr_rm_span_sse2(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o);
int epr_rm_span_avx2(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o);
int epr_rm_span_avx512(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o);
int epr_rm_span_neon(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o);

/* Positions x + k dx, y + k dy for k < n into xs, ys (whole vectors: up to
 * SIMD_GROUP - 1 entries past n are written too). */
void epr_rm_fill_avx512(int32_t x, int32_t y, int32_t dx, int32_t dy, int32_t n, int32_t *xs, int32_t *ys);

#endif
