/* Fixed-point, row-streaming remap. Layers (see remap.h): plan (double, once)
 * -> per-row span generator (exact projection every N pixels, integer spans)
 * -> integer bilinear sampler over a table of source-row pointers, filled by
 * the frame, pull or push driver. */
#include "epirect/remap.h"
#include <float.h>
#include <math.h>
#include <string.h>

#define PLAN_MAGIC 0x52504d31u   /* "RPM1" */
#define RING_MAGIC 0x52494e47u   /* "RING" */
#define SPAN_CHUNK 64            /* spans generated per call (bounded scratch) */
#define SAFE ((int32_t)EPR_REMAP_SAFE_MARGIN)
/* Biased positions: 16.16 + SAFE px + 1/512 px so that (pos >> 8) is the
 * position rounded to 1/256 px and always non-negative. */
#define BIAS16 (((int32_t)SAFE << 16) + 128)

typedef struct row_info {
    int16_t y_first, y_last;   /* source rows read (y_first > y_last: none) */
    int16_t u_lo, u_hi;        /* output columns that may read the source */
    int16_t span;              /* N for this row */
    int16_t emit_after;        /* push: emitted once this source row is in (-1: at once) */
} row_info;

/* One run of output pixels: position of pixel k is (x + k dx, y + k dy),
 * biased 16.16 (BIAS16 added). interior: every tap of every pixel is inside
 * the source, so the sampler can skip all border logic. */
typedef struct span {
    int32_t u0, n;
    int32_t x, y, dx, dy;
    int32_t interior;
} span;

/* Integer span ends (see gen_spans_int): at (u, v) the numerators of
 * x + SAFE and y + SAFE are gx[0] u + gx[1] v + gx[2] and likewise gy, in
 * 2^-40 units, and w is gw[0] u + gw[1] v + gw[2] in 2^-61 units. */
typedef struct int_proj {
    int64_t gx[3], gy[3], gw[3];
    int clamp_free;                /* every position of the output lies inside the clamp box */
} int_proj;

struct epr_remap_plan {
    uint32_t magic;
    epr_remap_params p;
    int bpp;                       /* bytes per pixel */
    double g[9];                   /* output -> source, w > 0 over the output */
    int int_spans;                 /* 1: span ends from ip (integers); 0: double */
    int_proj ip;
    double end_err;                /* bound on a span end's error before its 16.16 rounding */
    int ring_rows, window_rows, first_output_after, max_row_lag, min_span, max_span;
    size_t bytes;
    row_info *rows;                /* dst_height */
    const unsigned char **tab;     /* src_height: row pointers for the current output row */
    span *spans;                   /* SPAN_CHUNK scratch */
};

struct epr_remap_ring {
    uint32_t magic;
    epr_remap_plan *plan;
    int rows;                      /* slots */
    int next_y, next_v;
    int32_t *tags;                 /* source row held by each slot, -1 none */
    unsigned char *data;           /* rows * src_row_bytes */
    unsigned char *out;            /* one output row */
    size_t src_row_bytes;
};

static size_t align_up(size_t n) { return (n + 15u) & ~(size_t)15u; }

static void *align_ptr(void *buf)
{
    uintptr_t a = (uintptr_t)buf;
    return (unsigned char *)buf + ((16u - (a & 15u)) & 15u);
}

epr_status epr_pixel_size(epr_pixel_format format, int *bytes)
{
    if (!bytes) return EPR_ERR_NULL;
    switch (format) {
    case EPR_PIX_GRAY8: *bytes = 1; return EPR_OK;
    case EPR_PIX_RGB8: *bytes = 3; return EPR_OK;
    case EPR_PIX_RGBA8: *bytes = 4; return EPR_OK;
    case EPR_PIX_GRAY16: *bytes = 2; return EPR_OK;
    default: return EPR_ERR_ARG;
    }
}

static int channels_of(epr_pixel_format f)
{
    return f == EPR_PIX_RGB8 ? 3 : f == EPR_PIX_RGBA8 ? 4 : 1;
}

epr_status epr_remap_params_default(epr_remap_params *p, int src_width, int src_height,
                                    int dst_width, int dst_height, epr_pixel_format format)
{
    if (!p) return EPR_ERR_NULL;
    memset(p, 0, sizeof *p);
    p->src_width = src_width;
    p->src_height = src_height;
    p->dst_width = dst_width;
    p->dst_height = dst_height;
    p->format = format;
    p->border = EPR_BORDER_CONSTANT;
    p->max_ring_rows = 0;
    p->max_error_px = 1.0 / 256.0;
    return EPR_OK;
}

static epr_status check_params(const epr_remap_params *p, int *bpp)
{
    int c, i;
    epr_status s;
    if (!p) return EPR_ERR_NULL;
    if (p->src_width < 1 || p->src_width > EPR_REMAP_MAX_SRC_DIM ||
        p->src_height < 1 || p->src_height > EPR_REMAP_MAX_SRC_DIM ||
        p->dst_width < 1 || p->dst_width > EPR_REMAP_MAX_DST_DIM ||
        p->dst_height < 1 || p->dst_height > EPR_REMAP_MAX_DST_DIM)
        return EPR_ERR_SIZE;
    s = epr_pixel_size(p->format, bpp);
    if (s != EPR_OK) return s;
    if (p->border != EPR_BORDER_CONSTANT && p->border != EPR_BORDER_REPLICATE) return EPR_ERR_ARG;
    if (p->max_ring_rows < 0) return EPR_ERR_SIZE;
    if (!isfinite(p->max_error_px)) return EPR_ERR_NOT_FINITE;
    if (p->max_error_px != 0.0 && (p->max_error_px < 1.0 / 512.0 || p->max_error_px > 1.0))
        return EPR_ERR_ARG;
    c = channels_of(p->format);
    if (p->format != EPR_PIX_GRAY16)
        for (i = 0; i < c; i++)
            if (p->fill[i] > 255) return EPR_ERR_ARG;
    return EPR_OK;
}

epr_status epr_remap_plan_size(const epr_remap_params *p, size_t *bytes)
{
    int bpp;
    epr_status s;
    if (!p || !bytes) return EPR_ERR_NULL;
    s = check_params(p, &bpp);
    if (s != EPR_OK) return s;
    *bytes = 16 + align_up(sizeof(epr_remap_plan))
           + align_up((size_t)p->dst_height * sizeof(row_info))
           + align_up((size_t)p->src_height * sizeof(const unsigned char *))
           + align_up(SPAN_CHUNK * sizeof(span));
    return EPR_OK;
}

/* ---------------------------------------------------------------------------
 * Span generator: exact projection at the span ends (one divide shared by
 * x and y), 16.16 start and step in between. Deterministic: IEEE double with
 * no contraction gives the same integers on every target.
 * ------------------------------------------------------------------------ */

/* Compares and floors of the span generator on the IEEE-754 bit pattern,
 * for cores that do doubles in software (Cortex-M4F: single-precision FPU
 * only), where each soft-float add, multiply, compare or conversion costs
 * tens of instructions and these integer versions a few, with the same
 * answers. Needs binary64 doubles stored in the integer byte order. Cores
 * with a double FPU keep the plain code (faster there). -DEPR_REMAP_DBL_BITS
 * =0 or 1 overrides. */
#ifndef EPR_REMAP_DBL_BITS
#if ((defined(__arm__) && (!defined(__ARM_FP) || !(__ARM_FP & 8))) || \
     (defined(__riscv) && (!defined(__riscv_flen) || __riscv_flen < 64))) && \
    defined(__BYTE_ORDER__) && defined(__FLOAT_WORD_ORDER__) && __BYTE_ORDER__ == __FLOAT_WORD_ORDER__ && \
    FLT_RADIX == 2 && DBL_MANT_DIG == 53 && DBL_MAX_EXP == 1024 && FLT_MANT_DIG == 24 && FLT_MAX_EXP == 128
#define EPR_REMAP_DBL_BITS 1
#else
#define EPR_REMAP_DBL_BITS 0
#endif
#endif

#if EPR_REMAP_DBL_BITS
static uint64_t dbl_bits(double a)
{
    uint64_t b;
    memcpy(&b, &a, sizeof b);
    return b;
}

/* Order-preserving key: a < b iff key(a) < key(b) for finite a, b unless
 * both are zeros (every compare below has a nonzero side). */
static uint64_t dbl_key(double a)
{
    uint64_t b = dbl_bits(a);
    return (b >> 63) ? ~b : b | 0x8000000000000000ull;
}

/* floor(fl(a 2^k + 0.5)) for finite a with |a 2^k| < 2^31, k = 0 or 16
 * (a 2^16 is exact in double: only the exponent moves), without the
 * soft-float multiply and add: the exact sum in units of the last place of
 * a 2^k, rounded to 53 significant bits as the add rounds (nearest, ties to
 * even), then floored. *clear (if not NULL) is set when that rounded sum is
 * at least 2^-18 from every integer, tested exactly on its fraction bits. */
static int32_t dbl_floor_half(double a, int k, int *clear)
{
    uint64_t b = dbl_bits(a), m, u, one, frac;
    int ex = (int)((b >> 52) & 0x7ffu), sh = 1075 - ex - k, drop = 0;
    int64_t sum, ip;
    if (ex == 0 || sh >= 64) {       /* |a 2^k| < 2^-11: the sum rounds to within 2^-11 of 0.5 */
        if (clear) *clear = 1;
        return 0;
    }
    /* |a 2^k| = m 2^-sh, 22 <= sh <= 63 */
    m = (b & 0x000fffffffffffffull) | 0x0010000000000000ull;
    sum = (int64_t)((uint64_t)1 << (sh - 1)) + ((b >> 63) ? -(int64_t)m : (int64_t)m);
    if (sum == 0) {                  /* exactly zero */
        if (clear) *clear = 0;
        return 0;
    }
    u = sum < 0 ? (uint64_t)-sum : (uint64_t)sum;   /* < 2^63 */
    while (u >> (53 + drop)) drop++;
    if (drop) {
        uint64_t half = (uint64_t)1 << (drop - 1), rem = u & ((half << 1) - 1u);
        u >>= drop;
        if (rem > half || (rem == half && (u & 1u))) u++;
        u <<= drop;
    }
    one = (uint64_t)1 << sh;
    frac = u & (one - 1u);
    if (clear) *clear = frac >= (one >> 18) && one - frac >= (one >> 18);
    ip = (int64_t)(u >> sh);
    return (int32_t)(sum < 0 ? -(ip + (frac != 0)) : ip);
}

/* x / 2^k rounded toward minus infinity (>> of a negative value is
 * implementation-defined in C). */
static int64_t floor_shift(int64_t x, int k)
{
    return x >= 0 ? (int64_t)((uint64_t)x >> k) : -(int64_t)(((uint64_t)-x + (((uint64_t)1 << k) - 1u)) >> k);
}

/* a b as a 128-bit (hi, lo) pair from 32-bit halves. */
static void mul_64x64(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo)
{
    uint64_t a0 = (uint32_t)a, a1 = a >> 32, b0 = (uint32_t)b, b1 = b >> 32;
    uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    uint64_t mid = (p00 >> 32) + (uint32_t)p01 + (uint32_t)p10;
    *lo = (mid << 32) | (uint32_t)p00;
    *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
}

/* e = 2^116 - q mm as a signed 128-bit (hi, lo) pair (|e| < 2^127). */
static void recip_residual(uint64_t q, uint64_t mm, uint64_t *hi, uint64_t *lo)
{
    uint64_t ph, pl;
    mul_64x64(q, mm, &ph, &pl);
    *lo = 0u - pl;
    *hi = ((uint64_t)1 << 52) - ph - (pl != 0u);
}

/* 2^116 / mm rounded to nearest, for mm in (2^63, 2^64) not a power of two:
 * the 53-bit significand of a correctly rounded reciprocal. A float divide
 * gives 22 bits (|q0 - Q| < 2^30.2), two Newton steps on the exact residual
 * bring it within 2 (step 1: < 2^8.4 quadratic + 4 truncation; step 2:
 * < 2), and the exact residual then fixes floor(Q) and the rounding
 * (no ties: 2^117 = (2q + 1) mm has no solution). */
static uint64_t recip_round(uint64_t mm)
{
    uint32_t d = (uint32_t)(mm >> 32), fb;
    float yf = 1.0f / (float)d;
    uint64_t q, eh, el;
    memcpy(&fb, &yf, sizeof fb);
    /* yf = F 2^(E - 150), q0 = yf 2^84 = F 2^(E - 66), E in {95, 96} */
    q = (uint64_t)((fb & 0x7fffffu) | 0x800000u) << (((fb >> 23) & 0xffu) - 66u);
    recip_residual(q, mm, &eh, &el);           /* |e| < 2^94.2 */
    q += (uint64_t)floor_shift((int64_t)eh * (int64_t)(q >> 21), 31);
    recip_residual(q, mm, &eh, &el);           /* |e| < 2^73 */
    q += (uint64_t)floor_shift((int64_t)((eh << 20) | (el >> 44)) * (int64_t)(q >> 21), 51);
    recip_residual(q, mm, &eh, &el);
    while ((int64_t)eh < 0) {                  /* q > Q */
        q--;
        el += mm;
        eh += (el < mm);
    }
    while (eh != 0 || el >= mm) {              /* q + 1 <= Q */
        q++;
        eh -= (el < mm);
        el -= mm;
    }
    return el > (mm >> 1) ? q + 1u : q;        /* 0 <= e < mm: round */
}

/* 1 / w for a positive normal w, correctly rounded (the same double as the
 * division) from integers; outside [2^-1022, 2^1021] it divides. */
static double dbl_recip(double w)
{
    uint64_t b = dbl_bits(w), m = (b & 0x000fffffffffffffull) | 0x0010000000000000ull, r;
    unsigned ew = (unsigned)((b >> 52) & 0x7ffu);
    double out;
    if ((b >> 63) || ew == 0u || ew > 2044u) return 1.0 / w;
    if (m == 0x0010000000000000ull) r = (uint64_t)(2046u - ew) << 52;   /* a power of two */
    else r = ((uint64_t)(2045u - ew) << 52) | (recip_round(m << 11) - 0x0010000000000000ull);
    memcpy(&out, &r, sizeof out);
    return out;
}
#endif

#if !EPR_REMAP_DBL_BITS
static double clampd(double a, double lo, double hi) { return a < lo ? lo : a > hi ? hi : a; }
#endif

/* Row-constant parts of the projection of output row v. They are the very
 * products the full expression g[0] u + g[1] v + g[2] forms first, so the
 * results are bit-identical to evaluating it whole; precomputing them only
 * saves work (the span ends are soft-float on cores without a double FPU,
 * where they dominate the cost of a row). */
typedef struct row_proj {
    double g1v, g4v, g7v, lo, hix, hiy;
#if EPR_REMAP_DBL_BITS
    uint64_t klo, khix, khiy;   /* dbl_key of the bounds */
#endif
} row_proj;

static void row_proj_init(const epr_remap_plan *pl, double v, row_proj *r)
{
    const double *g = pl->g;
    r->g1v = g[1] * v;
    r->g4v = g[4] * v;
    r->g7v = g[7] * v;
    r->lo = -(double)(SAFE - 1);
    r->hix = (double)(pl->p.src_width - 1 + SAFE - 1);
    r->hiy = (double)(pl->p.src_height - 1 + SAFE - 1);
#if EPR_REMAP_DBL_BITS
    r->klo = dbl_key(r->lo);
    r->khix = dbl_key(r->hix);
    r->khiy = dbl_key(r->hiy);
#endif
}

static void project(const epr_remap_plan *pl, const row_proj *r, double u, double *x, double *y)
{
    const double *g = pl->g;
    double w = g[6] * u + r->g7v + g[8];
#if EPR_REMAP_DBL_BITS
    double iw = dbl_recip(w);
#else
    double iw = 1.0 / w;
#endif
    double xx = (g[0] * u + r->g1v + g[2]) * iw, yy = (g[3] * u + r->g4v + g[5]) * iw;
#if EPR_REMAP_DBL_BITS
    uint64_t kx = dbl_key(xx), ky = dbl_key(yy);
    *x = kx < r->klo ? r->lo : kx > r->khix ? r->hix : xx;
    *y = ky < r->klo ? r->lo : ky > r->khiy ? r->hiy : yy;
#else
    *x = clampd(xx, r->lo, r->hix);
    *y = clampd(yy, r->lo, r->hiy);
#endif
}

/* floor(a * 65536 + 0.5) for |a| < 2^15 (clamped positions and their
 * steps). */
static int32_t to_fix16(double a)
{
#if EPR_REMAP_DBL_BITS
    return dbl_floor_half(a, 16, NULL);
#else
    double t = a * 65536.0 + 0.5;
    /* truncation toward zero, one compare for negatives: cheaper than floor() */
    int32_t i = (int32_t)t;
    return (double)i > t ? i - 1 : i;
#endif
}

/* to_fix16(d / len) without the divide when len == n (all but a row's last
 * span), for cores that divide doubles in software (the divide dominates
 * there). inv65 = 65536 / n rounded, so t = d inv65 + 0.5 differs from the
 * exact path's fl(fl(d / n) 65536 + 0.5) by < 2^-19 (|d / n| < 2^15: the
 * reciprocal and product add < 3.01 ulp relative, < 2^-20 absolute at 2^31,
 * and each +0.5 rounds by <= 2^-22). When t is at least 2^-18 from every
 * integer both floor to the same value; otherwise divide. Bit-identical. */
static int32_t step_fix16(double d, int len, int n, double inv65)
{
    if (len == n) {
#if EPR_REMAP_DBL_BITS
        int clear;
        int32_t i = dbl_floor_half(d * inv65, 0, &clear);
        if (clear) return i;
#else
        double t = d * inv65 + 0.5, f;
        int32_t i = (int32_t)t;
        if ((double)i > t) i--;
        f = t - (double)i;
        if (f >= 0x1p-18 && f <= 1.0 - 0x1p-18) return i;
#endif
    }
    return to_fix16(d / (double)len);
}

/* Which side of the clamp box [lo, hi] a (16.16) position is on: 0 inside,
 * 1 at or below lo, 2 at or above hi. */
static int clamp_side(int32_t p, int32_t lo, int32_t hi) { return p <= lo ? 1 : p >= hi ? 2 : 0; }

static void set_interior(const epr_remap_plan *pl, span *s);

/* Spans of output row v starting at column *u (within [u_lo, u_hi]), at most
 * SPAN_CHUNK; *u advances. Returns the number of spans written. A span
 * whose ends lie on different sides of the clamp box (the chord to a clamped
 * end is not the function) is cut to one pixel: such pixels are evaluated
 * exactly until the span no longer straddles the box edge. */
static int gen_spans_dbl(const epr_remap_plan *pl, int v, int *u, span *out)
{
    const row_info *ri = &pl->rows[v];
    const int32_t lo = -((int32_t)(SAFE - 1) << 16);
    const int32_t hix = (int32_t)(pl->p.src_width - 2 + SAFE) << 16;
    const int32_t hiy = (int32_t)(pl->p.src_height - 2 + SAFE) << 16;
    int k = 0, u0 = *u, n = ri->span, side0;
    double x0, y0, x1, y1, inv65;
    int32_t fx0, fy0;
    row_proj rp;
    if (u0 > ri->u_hi) return 0;
    row_proj_init(pl, (double)v, &rp);
    inv65 = 65536.0 / (double)n;
    project(pl, &rp, (double)u0, &x0, &y0);
    fx0 = to_fix16(x0);
    fy0 = to_fix16(y0);
    side0 = clamp_side(fx0, lo, hix) | clamp_side(fy0, lo, hiy) << 2;
    while (k < SPAN_CHUNK && u0 <= ri->u_hi) {
        int len = ri->u_hi - u0 + 1, side1;
        int32_t fx1, fy1;
        span *s = &out[k++];
        if (len > n) len = n;
        project(pl, &rp, (double)(u0 + len), &x1, &y1);
        fx1 = to_fix16(x1);
        fy1 = to_fix16(y1);
        side1 = clamp_side(fx1, lo, hix) | clamp_side(fy1, lo, hiy) << 2;
        if (side1 != side0 && len > 1) {
            len = 1;
            project(pl, &rp, (double)(u0 + 1), &x1, &y1);
            fx1 = to_fix16(x1);
            fy1 = to_fix16(y1);
            side1 = clamp_side(fx1, lo, hix) | clamp_side(fy1, lo, hiy) << 2;
        }
        s->u0 = u0;
        s->n = len;
        s->x = fx0 + BIAS16;
        s->y = fy0 + BIAS16;
        s->dx = step_fix16(x1 - x0, len, n, inv65);
        s->dy = step_fix16(y1 - y0, len, n, inv65);
        set_interior(pl, s);
        u0 += len;
        x0 = x1;
        y0 = y1;
        fx0 = fx1;
        fy0 = fy1;
        side0 = side1;
    }
    *u = u0;
    return k;
}

/* ---------------------------------------------------------------------------
 * Integer span generator (every plan whose w and source positions are
 * moderate, see plan_int_proj): the numerators X, Y and W of the projection
 * are exact 64-bit integers stepped by integer increments, 1 / W is carried
 * from span end to span end by a Newton step from an extrapolated guess, and
 * x = X (1 / W) is a 64x64 high product. No floating point, no divide but
 * one 32-bit one per row, so it costs the same everywhere and gives the same
 * integers on every target. Accuracy (bounded by the plan in end_err):
 * coefficient rounding (2^-sx, 2^-61 units), 1 / W within 2^-50 relative,
 * truncations below 2^-31 px.
 * ------------------------------------------------------------------------ */

/* floor(a b / 2^64); exact either way (64-bit hosts: one multiply) */
static uint64_t mulhi_u64(uint64_t a, uint64_t b)
{
#if defined(__SIZEOF_INT128__) && !defined(EPR_REMAP_NO_INT128)
    __extension__ typedef unsigned __int128 u128_t;
    return (uint64_t)(((u128_t)a * b) >> 64);
#else
    uint64_t a0 = (uint32_t)a, a1 = a >> 32, b0 = (uint32_t)b, b1 = b >> 32;
    uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0;
    uint64_t mid = (p00 >> 32) + (uint32_t)p01 + (uint32_t)p10;
    return a1 * b1 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
#endif
}

#define R_ONE ((uint64_t)1 << 53)   /* w r for r = 2^117 / w, in 2^-53 units */

/* 2^117 / w within 2^-9 relative, for w in [2^55, 2^61 + 2^45): one 32-bit
 * divide by the top bits (d in [2^10, 2^16]). */
static uint64_t recip_crude(uint64_t w)
{
    uint32_t d = (uint32_t)(w >> 45);
    return (uint64_t)(0xffffffffu / d) << 40;
}

/* r = 2^117 / w with |1 - w r 2^-117| < 2^-50.9, refined from the guess r
 * (anything; a guess off by more than 2^-4 restarts from recip_crude).
 * Newton: r' = r (1 + e), e = 1 - w r, leaves e^2 + 2^-52.9 (truncation of
 * e to 2^-53, of r e to 1 unit of r >= 2^55); it stops after the step made
 * with |e| <= 2^-26. */
static uint64_t recip_refine(uint64_t w, uint64_t r)
{
    for (;;) {
        uint64_t t = mulhi_u64(w, r), a, c;
        if (t > R_ONE + (R_ONE >> 4) || t < R_ONE - (R_ONE >> 4)) {
            r = recip_crude(w);
            continue;
        }
        a = t > R_ONE ? t - R_ONE : R_ONE - t;   /* |e| 2^53 <= 2^49 */
        c = mulhi_u64(r, a << 11);               /* r |e| */
        r = t > R_ONE ? r - c : r + c;
        if (a <= ((uint64_t)1 << 27)) return r;
    }
}

/* Biased 16.16 position (BIAS16 added), rounded to nearest, from the
 * numerator X of x + SAFE and r = 1 / w: X r 2^-64 is (x + SAFE) 2^32.
 * end_fix: any X, the position clamped to [lo, hi] (2^-32 px units, lo >= 1);
 * end_fix_in: X > 0 and the position inside [lo, hi]. */
static int32_t end_fix_in(int64_t X, uint64_t r)
{
    return (int32_t)((mulhi_u64((uint64_t)X, r) + 32768u) >> 16) + 128;
}

static int32_t end_fix(int64_t X, uint64_t r, uint64_t lo, uint64_t hi)
{
    uint64_t q = X <= 0 ? lo : mulhi_u64((uint64_t)X, r);
    q = q < lo ? lo : q > hi ? hi : q;
    return (int32_t)((q + 32768u) >> 16) + 128;
}

/* round(d / len) (halves up) for len >= 1 */
static int32_t div_round(int32_t d, int32_t len)
{
    int32_t t = d + len / 2, q = t / len;
    return q * len > t ? q - 1 : q;
}

static void set_interior(const epr_remap_plan *pl, span *s)
{
    int32_t ixmax = (int32_t)(pl->p.src_width - 2), iymax = (int32_t)(pl->p.src_height - 2);
    int32_t xa = ((s->x >> 8) >> 8) - SAFE, ya = ((s->y >> 8) >> 8) - SAFE;
    int32_t xb = (((s->x + (s->n - 1) * s->dx) >> 8) >> 8) - SAFE;
    int32_t yb = (((s->y + (s->n - 1) * s->dy) >> 8) >> 8) - SAFE;
    /* stepping is linear, so the first and last pixel bound the span */
    s->interior = xa >= 0 && xb >= 0 && ya >= 0 && yb >= 0 &&
                  xa <= ixmax && xb <= ixmax && ya <= iymax && yb <= iymax;
}

/* Next reciprocal guess: the polynomial through the last span ends while
 * they are equally spaced (even of them in a row, the latest included); the
 * modular arithmetic is exact whenever the result is a sane guess. */
static uint64_t recip_guess(int even, uint64_t r0, uint64_t r1, uint64_t r2)
{
    return even >= 3 ? 3u * (r0 - r1) + r2 : even == 2 ? 2u * r0 - r1 : r0;
}

/* Numerators at (u0, v), their steps over n columns, and 1 / W there. */
static uint64_t int_row_start(const int_proj *ip, int u0, int v, int n, int64_t *X, int64_t *Y,
                              int64_t *W, int64_t *dX, int64_t *dY, int64_t *dW)
{
    *X = ip->gx[0] * u0 + ip->gx[1] * v + ip->gx[2];
    *Y = ip->gy[0] * u0 + ip->gy[1] * v + ip->gy[2];
    *W = ip->gw[0] * u0 + ip->gw[1] * v + ip->gw[2];
    *dX = ip->gx[0] * n;
    *dY = ip->gy[0] * n;
    *dW = ip->gw[0] * n;
    return recip_refine((uint64_t)*W, recip_crude((uint64_t)*W));
}

/* A span of the integer generators from its exact ends (px, py) at u0 and
 * (qx, qy) at u0 + len (biased 16.16). */
static void put_span(const epr_remap_plan *pl, span *s, int u0, int len, int32_t px, int32_t py,
                     int32_t qx, int32_t qy)
{
    s->u0 = u0;
    s->n = len;
    s->x = px;
    s->y = py;
    s->dx = div_round(qx - px, len);
    s->dy = div_round(qy - py, len);
    set_interior(pl, s);
}

/* Spans of a clamp-free plan: no end is clamped, none straddles. */
static int gen_spans_int_in(const epr_remap_plan *pl, int v, int *u, span *out)
{
    const row_info *ri = &pl->rows[v];
    const int_proj *ip = &pl->ip;
    int k = 0, u0 = *u, n = ri->span, uhi = ri->u_hi, even;
    int64_t X, Y, W, dX, dY, dW;
    uint64_t r0, r1 = 0, r2 = 0;   /* 1 / W at the last three span ends, r0 the latest */
    int32_t px, py;
    if (u0 > uhi) return 0;
    if (n > uhi - u0 + 1) n = uhi - u0 + 1;   /* one span; keeps gx[0] n within the output */
    r0 = int_row_start(ip, u0, v, n, &X, &Y, &W, &dX, &dY, &dW);
    even = 1;   /* ends so far n apart in a row, the latest included (guess order) */
    px = end_fix_in(X, r0);
    py = end_fix_in(Y, r0);
    while (k < SPAN_CHUNK && u0 <= uhi) {
        int len = uhi - u0 + 1;
        span *s = &out[k];
        uint64_t guess;
        int32_t qx, qy;
        if (len >= n) {
            len = n;
            X += dX;
            Y += dY;
            W += dW;
            guess = recip_guess(even, r0, r1, r2);
            even++;
        } else {
            X += ip->gx[0] * len;
            Y += ip->gy[0] * len;
            W += ip->gw[0] * len;
            guess = r0;
        }
        r2 = r1;
        r1 = r0;
        r0 = recip_refine((uint64_t)W, guess);
        qx = end_fix_in(X, r0);
        qy = end_fix_in(Y, r0);
        put_span(pl, s, u0, len, px, py, qx, qy);
        k++;
        u0 += len;
        px = qx;
        py = qy;
    }
    *u = u0;
    return k;
}

/* As gen_spans_dbl, from the integer numerators. */
static int gen_spans_int(const epr_remap_plan *pl, int v, int *u, span *out)
{
    const row_info *ri = &pl->rows[v];
    const int_proj *ip = &pl->ip;
    /* clamp box [-(SAFE - 1), size - 2 + SAFE] shifted by SAFE, in 2^-32 px
     * and as biased 16.16 positions (end_fix of lo, hi) */
    const uint64_t lo = (uint64_t)1 << 32;
    const uint64_t hix = (uint64_t)(pl->p.src_width - 2 + 2 * SAFE) << 32;
    const uint64_t hiy = (uint64_t)(pl->p.src_height - 2 + 2 * SAFE) << 32;
    const int32_t blo = ((int32_t)1 << 16) + 128;
    const int32_t bhix = (int32_t)(pl->p.src_width - 2 + 2 * SAFE) * 65536 + 128;
    const int32_t bhiy = (int32_t)(pl->p.src_height - 2 + 2 * SAFE) * 65536 + 128;
    int k = 0, u0 = *u, n = ri->span, uhi = ri->u_hi, even, side0;
    int64_t X, Y, W, dX, dY, dW;
    uint64_t r0, r1 = 0, r2 = 0;
    int32_t px, py;
    if (ip->clamp_free) return gen_spans_int_in(pl, v, u, out);
    if (u0 > uhi) return 0;
    if (n > uhi - u0 + 1) n = uhi - u0 + 1;   /* one span; keeps gx[0] n within the output */
    r0 = int_row_start(ip, u0, v, n, &X, &Y, &W, &dX, &dY, &dW);
    even = 1;
    px = end_fix(X, r0, lo, hix);
    py = end_fix(Y, r0, lo, hiy);
    side0 = clamp_side(px, blo, bhix) | clamp_side(py, blo, bhiy) << 2;
    while (k < SPAN_CHUNK && u0 <= uhi) {
        int len = uhi - u0 + 1, side1;
        span *s = &out[k];
        int64_t X1, Y1, W1;
        uint64_t guess, r;
        int32_t qx, qy;
        if (len >= n) {
            len = n;
            X1 = X + dX;
            Y1 = Y + dY;
            W1 = W + dW;
            guess = recip_guess(even, r0, r1, r2);
        } else {
            X1 = X + ip->gx[0] * len;
            Y1 = Y + ip->gy[0] * len;
            W1 = W + ip->gw[0] * len;
            guess = r0;
        }
        r = recip_refine((uint64_t)W1, guess);
        qx = end_fix(X1, r, lo, hix);
        qy = end_fix(Y1, r, lo, hiy);
        side1 = clamp_side(qx, blo, bhix) | clamp_side(qy, blo, bhiy) << 2;
        if (side1 != side0 && len > 1) {   /* straddles the box edge: one exact pixel */
            len = 1;
            X1 = X + ip->gx[0];
            Y1 = Y + ip->gy[0];
            W1 = W + ip->gw[0];
            r = recip_refine((uint64_t)W1, r0);
            qx = end_fix(X1, r, lo, hix);
            qy = end_fix(Y1, r, lo, hiy);
            side1 = clamp_side(qx, blo, bhix) | clamp_side(qy, blo, bhiy) << 2;
        }
        even = len == n ? even + 1 : 1;
        r2 = r1;
        r1 = r0;
        r0 = r;
        put_span(pl, s, u0, len, px, py, qx, qy);
        k++;
        u0 += len;
        X = X1;
        Y = Y1;
        W = W1;
        px = qx;
        py = qy;
        side0 = side1;
    }
    *u = u0;
    return k;
}

static int gen_spans(const epr_remap_plan *pl, int v, int *u, span *out)
{
    return pl->int_spans ? gen_spans_int(pl, v, u, out) : gen_spans_dbl(pl, v, u, out);
}

/* ---------------------------------------------------------------------------
 * Sampler: bilinear with 8-bit weights, result = round-half-up of
 * ((1-fy)((1-fx) p00 + fx p01) + fy((1-fx) p10 + fx p11)) with fx, fy in
 * 1/256. Interior spans run a branch-free loop per format.
 * ------------------------------------------------------------------------ */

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

/* Multi-channel 8-bit: two implementations, bit-identical (the golden CRCs
 * hold for both). Targets with a vector unit the compiler can use for
 * 16-bit lanes get the staged one; scalar cores (Cortex-M) the direct
 * per-channel loop, which is fewer instructions there. Define
 * EPR_REMAP_STAGED to 0 or 1 to choose. */
#ifndef EPR_REMAP_STAGED
#if defined(__SSE2__) || defined(_M_X64) || defined(__ARM_NEON) || defined(__ARM_NEON__) || \
    defined(__aarch64__) || defined(__ALTIVEC__) || defined(__riscv_vector)
#define EPR_REMAP_STAGED 1
#else
#define EPR_REMAP_STAGED 0
#endif
#endif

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
static void edge_span(const epr_remap_plan *pl, const span *s, const unsigned char *const *tab,
                      unsigned char *o)
{
    const int C = channels_of(pl->p.format), bpp = pl->bpp;
    const int sw = pl->p.src_width, sh = pl->p.src_height;
    const int rep = pl->p.border == EPR_BORDER_REPLICATE;
    const int wide = pl->p.format == EPR_PIX_GRAY16;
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

static void fill_pixels(const epr_remap_plan *pl, unsigned char *o, int n)
{
    const int C = channels_of(pl->p.format);
    int k, c;
    if (n <= 0) return;
    if (pl->p.format == EPR_PIX_GRAY16) {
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

/* Output row v from pl->tab (entries y_first..y_last valid). */
static void sample_row(const epr_remap_plan *pl, int v, unsigned char *dst)
{
    const row_info *ri = &pl->rows[v];
    const int bpp = pl->bpp;
    const unsigned char *const *tab = pl->tab;
    int u = ri->u_lo, i, n;
    fill_pixels(pl, dst, ri->u_lo);
    while ((n = gen_spans(pl, v, &u, pl->spans)) > 0) {
        for (i = 0; i < n; i++) {
            const span *s = &pl->spans[i];
            unsigned char *o = dst + (size_t)s->u0 * (size_t)bpp;
            if (!s->interior) edge_span(pl, s, tab, o);
            else if (pl->p.format == EPR_PIX_GRAY8) interior_gray8(s, tab, o);
#if EPR_REMAP_STAGED
            else if (pl->p.format == EPR_PIX_RGB8) staged_rgb8(s, tab, o, pl->p.src_width);
            else if (pl->p.format == EPR_PIX_RGBA8) staged_rgba8(s, tab, o, pl->p.src_width);
#else
            else if (pl->p.format == EPR_PIX_RGB8) interior_rgb8(s, tab, o);
            else if (pl->p.format == EPR_PIX_RGBA8) interior_rgba8(s, tab, o);
#endif
            else interior_gray16(s, tab, o);
        }
    }
    if (ri->u_hi >= ri->u_lo)
        fill_pixels(pl, dst + (size_t)(ri->u_hi + 1) * (size_t)bpp, pl->p.dst_width - 1 - ri->u_hi);
    else
        fill_pixels(pl, dst + (size_t)ri->u_lo * (size_t)bpp, pl->p.dst_width - ri->u_lo);
}

/* ---------------------------------------------------------------------------
 * Plan
 * ------------------------------------------------------------------------ */

static epr_status invert3(const double *a, double *o)
{
    double c0 = a[4] * a[8] - a[5] * a[7], c1 = a[5] * a[6] - a[3] * a[8], c2 = a[3] * a[7] - a[4] * a[6];
    double det = a[0] * c0 + a[1] * c1 + a[2] * c2, bound = 1.0, id;
    int i;
    /* Relative to the product of the row norms (Hadamard's bound on |det|),
     * not to max |a_ij|^3: a pure translation by 20000 px or a 4x shrink
     * with a large shift is far from singular. */
    for (i = 0; i < 3; i++) bound *= sqrt(a[3 * i] * a[3 * i] + a[3 * i + 1] * a[3 * i + 1] + a[3 * i + 2] * a[3 * i + 2]);
    if (!(bound > 0.0) || !(fabs(det) > 1e-12 * bound)) return EPR_ERR_SINGULAR;
    id = 1.0 / det;
    o[0] = c0 * id; o[1] = (a[2] * a[7] - a[1] * a[8]) * id; o[2] = (a[1] * a[5] - a[2] * a[4]) * id;
    o[3] = c1 * id; o[4] = (a[0] * a[8] - a[2] * a[6]) * id; o[5] = (a[2] * a[3] - a[0] * a[5]) * id;
    o[6] = c2 * id; o[7] = (a[1] * a[6] - a[0] * a[7]) * id; o[8] = (a[0] * a[4] - a[1] * a[3]) * id;
    for (i = 0; i < 9; i++) if (!isfinite(o[i])) return EPR_ERR_SINGULAR;
    return EPR_OK;
}

/* Columns u in [0, dst_width-1] of row v whose exact source position lies in
 * the box [lo_x, hi_x] x [lo_y, hi_y]. With w > 0 each bound is a linear
 * inequality in u, so the set is an interval. */
static void row_interval(const epr_remap_plan *pl, double v, double lox, double hix,
                         double loy, double hiy, int *ulo, int *uhi)
{
    const double *g = pl->g;
    double lo = 0.0, hi = (double)(pl->p.dst_width - 1);
    double ax = g[1] * v + g[2], ay = g[4] * v + g[5], aw = g[7] * v + g[8];
    double cf[4][2];
    int i;
    /* a u + b >= 0 for each of: x - lox w, hix w - x, y - loy w, hiy w - y */
    cf[0][0] = g[0] - lox * g[6]; cf[0][1] = ax - lox * aw;
    cf[1][0] = hix * g[6] - g[0]; cf[1][1] = hix * aw - ax;
    cf[2][0] = g[3] - loy * g[6]; cf[2][1] = ay - loy * aw;
    cf[3][0] = hiy * g[6] - g[3]; cf[3][1] = hiy * aw - ay;
    for (i = 0; i < 4; i++) {
        double a = cf[i][0], b = cf[i][1];
        if (a > 0.0) { double r = -b / a; if (r > lo) lo = r; }
        else if (a < 0.0) { double r = -b / a; if (r < hi) hi = r; }
        else if (b < 0.0) { lo = 1.0; hi = 0.0; }
    }
    if (!(lo <= hi)) { *ulo = 1; *uhi = 0; return; }
    *ulo = (int)ceil(lo);
    *uhi = (int)floor(hi);
}

/* Largest N <= EPR_REMAP_MAX_SPAN with N^2/8 max|f''| + (N + 1) 2^-17 + end_err
 * <= err over [ua, ub], f = x(u) and y(u). Pixel k of a span of len <= N
 * is start + k step: the chord through the exact ends is within
 * len^2/8 max|f''| of f (and for f = (a + b u)/(c + d u),
 * f'' = -2 d (b c - a d) / (c + d u)^3, largest where w is smallest); the
 * rounded ends move it by at most 2^-17 + end_err (a convex combination of
 * the two end errors); the rounded step by 2^-17 per pixel, k <= N - 1;
 * 2^-17 spare. */
static int row_span(const epr_remap_plan *pl, double v, int ua, int ub, double err)
{
    const double *g = pl->g, q = 1.0 / 131072.0;
    double ax = g[1] * v + g[2], ay = g[4] * v + g[5], c = g[7] * v + g[8], d = g[6];
    double wa = c + d * ua, wb = c + d * ub, wmin = wa < wb ? wa : wb;
    double kx = fabs(2.0 * d * (g[0] * c - ax * d)), ky = fabs(2.0 * d * (g[3] * c - ay * d));
    double curv = (kx > ky ? kx : ky) / (wmin * wmin * wmin), b = err - pl->end_err - q, n;
    int i;
    if (!(curv > 0.0)) n = floor(b / q);
    else n = floor((sqrt(q * q + 0.5 * curv * b) - q) / (0.25 * curv));   /* root of curv/8 n^2 + q n = b */
    if (!(n < (double)EPR_REMAP_MAX_SPAN)) n = (double)EPR_REMAP_MAX_SPAN;
    i = n < 1.0 ? 1 : (int)n;
    while (i > 1 && (double)i * i * curv / 8.0 + (double)(i + 1) * q + pl->end_err > err) i--;
    return i;
}

/* Chooses the integer span generator when it fits: w >= 1/63 over the
 * output (w in 2^-61 units stays in [2^55, 2^61], 1 / w in recip_crude's
 * range) and numerators of x + SAFE, y + SAFE below 2^21 (2^61 in 2^-40
 * units, every partial sum included). Sets end_err: rounding of the
 * coefficients (<= 1 unit each, times u + v + 1 <= dw + dh) and of the
 * double sums g + SAFE g_w that make them, 1 / w (2^-50 relative; the
 * shifted positions that matter are below 2^15), truncations (2^-31). */
static void plan_int_proj(epr_remap_plan *pl, double wmin)
{
    const double *g = pl->g;
    const double span = (double)pl->p.dst_width + (double)pl->p.dst_height;
    const double du = (double)pl->p.dst_width, dv = (double)(pl->p.dst_height - 1);
    const double sf = (double)SAFE, xlo = -(double)(SAFE - 1) + 1.0;
    const double xhi = (double)(pl->p.src_width - 2 + SAFE) - 1.0, yhi = (double)(pl->p.src_height - 2 + SAFE) - 1.0;
    double gs[6], t[2], tw, ex, ew, xq = 32768.0;
    int i, j, in = 1;
    pl->int_spans = 0;
    pl->end_err = 1.0 / 1073741824.0;   /* double path: rounding of the double operations */
    if (!(wmin >= 1.0 / 63.0)) return;
    for (j = 0; j < 2; j++)
        for (i = 0; i < 3; i++) gs[3 * j + i] = g[3 * j + i] + sf * g[6 + i];
    for (j = 0; j < 2; j++) {
        t[j] = fabs(gs[3 * j]) * du + fabs(gs[3 * j + 1]) * dv + fabs(gs[3 * j + 2]);
        if (!(t[j] <= 2097152.0)) return;   /* 2^21 */
    }
    tw = fabs(g[6]) * du + fabs(g[7]) * dv + fabs(g[8]);
    for (i = 0; i < 3; i++) {
        pl->ip.gx[i] = (int64_t)floor(gs[i] * 1099511627776.0 + 0.5);        /* 2^40 */
        pl->ip.gy[i] = (int64_t)floor(gs[3 + i] * 1099511627776.0 + 0.5);
        pl->ip.gw[i] = (int64_t)floor(g[6 + i] * 2305843009213693952.0 + 0.5);   /* 2^61 */
    }
    /* x = X / w is quasi-linear: its extremes over the output rectangle are
     * at the corners. 1 px to spare for the integer errors. */
    for (i = 0; i < 4; i++) {
        double uu = i & 1 ? du : 0.0, vv = i & 2 ? dv : 0.0, w = g[6] * uu + g[7] * vv + g[8];
        double x = (g[0] * uu + g[1] * vv + g[2]) / w, y = (g[3] * uu + g[4] * vv + g[5]) / w;
        if (!(x >= xlo && x <= xhi && y >= xlo && y <= yhi)) in = 0;
    }
    pl->ip.clamp_free = in;
    ex = span / 1099511627776.0 + ((t[0] > t[1] ? t[0] : t[1]) + 2.0 * sf * tw) * 0x1p-52;
    ew = span / 2305843009213693952.0;
    pl->end_err = (ex + xq * ew) / (wmin - ew) + xq * 0x1p-50 + 0x1p-31;
    pl->int_spans = 1;
}

epr_status epr_remap_plan_init(const epr_mat3 *H, const epr_remap_params *p,
                               void *buf, size_t bytes, epr_remap_plan **plan)
{
    epr_remap_plan *pl;
    unsigned char *mem;
    size_t need;
    int bpp, i, v, running, sw, sh, dw, dh;
    double ginv[9], wc[4], wmax, wmin, err;
    epr_status s;

    if (!H || !p || !buf || !plan) return EPR_ERR_NULL;
    s = epr_remap_plan_size(p, &need);
    if (s != EPR_OK) return s;
    if (bytes < need) return EPR_ERR_WORKSPACE;
    (void)check_params(p, &bpp);
    for (i = 0; i < 9; i++) if (!isfinite(H->m[i])) return EPR_ERR_NOT_FINITE;
    s = invert3(H->m, ginv);
    if (s != EPR_OK) return s;

    sw = p->src_width; sh = p->src_height; dw = p->dst_width; dh = p->dst_height;
    /* w over the output rectangle [0, dw] x [0, dh-1] (one column past the
     * last pixel: the last span's far end is evaluated there). w is linear,
     * so its sign is constant iff it is at the corners. */
    wc[0] = ginv[8];
    wc[1] = ginv[6] * dw + ginv[8];
    wc[2] = ginv[7] * (dh - 1) + ginv[8];
    wc[3] = ginv[6] * dw + ginv[7] * (dh - 1) + ginv[8];
    if (wc[0] < 0.0) for (i = 0; i < 9; i++) ginv[i] = -ginv[i];
    if (wc[0] < 0.0) for (i = 0; i < 4; i++) wc[i] = -wc[i];
    wmax = wmin = wc[0];
    for (i = 1; i < 4; i++) { if (wc[i] > wmax) wmax = wc[i]; if (wc[i] < wmin) wmin = wc[i]; }
    if (!(wmin > 1e-9 * wmax)) return EPR_ERR_W_SIGN;

    mem = (unsigned char *)align_ptr(buf);
    pl = (epr_remap_plan *)(void *)mem;
    memset(pl, 0, sizeof *pl);
    pl->magic = PLAN_MAGIC;
    pl->p = *p;
    pl->bpp = bpp;
    for (i = 0; i < 9; i++) pl->g[i] = ginv[i] / wmax;   /* w in (0, 1] */
    pl->bytes = need;
    mem += align_up(sizeof *pl);
    pl->rows = (row_info *)(void *)mem;
    mem += align_up((size_t)dh * sizeof(row_info));
    pl->tab = (const unsigned char **)(void *)mem;
    mem += align_up((size_t)sh * sizeof(const unsigned char *));
    pl->spans = (span *)(void *)mem;
    for (i = 0; i < sh; i++) pl->tab[i] = NULL;

    err = p->max_error_px == 0.0 ? 1.0 / 256.0 : p->max_error_px;
    plan_int_proj(pl, wmin / wmax);

    pl->ring_rows = 0;
    pl->window_rows = 0;
    pl->min_span = EPR_REMAP_MAX_SPAN;
    pl->max_span = 1;
    pl->first_output_after = 0;
    pl->max_row_lag = 0;
    running = -1;
    for (v = 0; v < dh; v++) {
        row_info *ri = &pl->rows[v];
        int ulo, uhi, u, n, k, yf = sh, yl = -1;
        if (p->border == EPR_BORDER_CONSTANT) {
            /* 1 px beyond the region where any tap is inside: later pixels are
             * decided by the integer positions, not by this double test. */
            row_interval(pl, (double)v, -2.0, (double)sw + 1.0, -2.0, (double)sh + 1.0, &ulo, &uhi);
        } else {
            ulo = 0;
            uhi = dw - 1;
        }
        ri->u_lo = (int16_t)ulo;
        ri->u_hi = (int16_t)uhi;
        ri->span = (int16_t)(uhi >= ulo ? row_span(pl, (double)v, ulo, uhi + 1, err) : EPR_REMAP_MAX_SPAN);
        if (uhi >= ulo) {
            if (ri->span < pl->min_span) pl->min_span = ri->span;
            if (ri->span > pl->max_span) pl->max_span = ri->span;
        }
        /* Rows the sampler will read: from the very spans it will use. */
        u = ulo;
        while ((n = gen_spans(pl, v, &u, pl->spans)) > 0) {
            for (k = 0; k < n; k++) {
                const span *sp = &pl->spans[k];
                int32_t ya = ((sp->y >> 8) >> 8) - SAFE;
                int32_t yb = (((sp->y + (sp->n - 1) * sp->dy) >> 8) >> 8) - SAFE;
                int32_t lo = ya < yb ? ya : yb, hi = (ya < yb ? yb : ya) + 1;
                if (p->border == EPR_BORDER_REPLICATE) {
                    lo = lo < 0 ? 0 : lo >= sh ? sh - 1 : lo;
                    hi = hi < 0 ? 0 : hi >= sh ? sh - 1 : hi;
                } else {
                    if (hi < 0 || lo > sh - 1) continue;   /* reads nothing */
                    if (lo < 0) lo = 0;
                    if (hi > sh - 1) hi = sh - 1;
                }
                if (lo < yf) yf = lo;
                if (hi > yl) yl = hi;
            }
        }
        if (yl < yf) { yf = 1; yl = 0; }   /* canonical empty range */
        ri->y_first = (int16_t)yf;
        ri->y_last = (int16_t)yl;
        if (yl >= yf) {
            if (yl > running) running = yl;
            if (yl - yf + 1 > pl->window_rows) pl->window_rows = yl - yf + 1;
            /* Push emits v once row `running` is in; the ring must then still
             * hold y_first. */
            if (running - yf + 1 > pl->ring_rows) pl->ring_rows = running - yf + 1;
        }
        ri->emit_after = (int16_t)running;
        if (v == 0) pl->first_output_after = running + 1;
        if (running - v > pl->max_row_lag) pl->max_row_lag = running - v;
    }
    if (pl->min_span > pl->max_span) pl->min_span = pl->max_span;
    if (p->max_ring_rows > 0 && pl->ring_rows > p->max_ring_rows) {
        pl->magic = 0;
        return EPR_ERR_RING_LIMIT;
    }
    *plan = pl;
    return EPR_OK;
}

static int plan_ok(const epr_remap_plan *pl) { return pl && pl->magic == PLAN_MAGIC; }

static size_t src_row_bytes(const epr_remap_plan *pl)
{
    return (size_t)pl->p.src_width * (size_t)pl->bpp;
}

epr_status epr_remap_ring_size(const epr_remap_plan *plan, int ring_rows, size_t *bytes)
{
    if (!plan || !bytes) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    /* More slots than source rows are never used; the cap also keeps the
     * size arithmetic far from overflow with a 32-bit size_t. */
    if (ring_rows < 0 || ring_rows > plan->p.src_height) return EPR_ERR_SIZE;
    if (ring_rows == 0) ring_rows = plan->ring_rows;
    *bytes = 16 + align_up(sizeof(epr_remap_ring))
           + align_up((size_t)ring_rows * sizeof(int32_t))
           + align_up((size_t)ring_rows * src_row_bytes(plan))
           + align_up((size_t)plan->p.dst_width * (size_t)plan->bpp);
    return EPR_OK;
}

epr_status epr_remap_plan_info(const epr_remap_plan *plan, epr_remap_info *info)
{
    if (!plan || !info) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    info->ring_rows = plan->ring_rows;
    info->window_rows = plan->window_rows;
    info->first_output_after = plan->first_output_after;
    info->max_row_lag = plan->max_row_lag;
    info->min_span = plan->min_span;
    info->max_span = plan->max_span;
    info->plan_bytes = plan->bytes;
    (void)epr_remap_ring_size(plan, 0, &info->ring_bytes);
    info->src_row_bytes = src_row_bytes(plan);
    info->dst_row_bytes = (size_t)plan->p.dst_width * (size_t)plan->bpp;
    info->int_spans = plan->int_spans;
    return EPR_OK;
}

epr_status epr_remap_row_range(const epr_remap_plan *plan, int v, int *y_first, int *y_last)
{
    if (!plan || !y_first || !y_last) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    if (v < 0 || v >= plan->p.dst_height) return EPR_ERR_SIZE;
    *y_first = plan->rows[v].y_first;
    *y_last = plan->rows[v].y_last;
    return EPR_OK;
}

epr_status epr_remap_row_coords(epr_remap_plan *plan, int v, int32_t *x16, int32_t *y16,
                                int *u_lo, int *u_hi)
{
    int u, n, i, k;
    if (!plan || !x16 || !y16 || !u_lo || !u_hi) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    if (v < 0 || v >= plan->p.dst_height) return EPR_ERR_SIZE;
    *u_lo = plan->rows[v].u_lo;
    *u_hi = plan->rows[v].u_hi;
    u = *u_lo;
    while ((n = gen_spans(plan, v, &u, plan->spans)) > 0)
        for (i = 0; i < n; i++) {
            /* locals: the stores could alias the span */
            const span *s = &plan->spans[i];
            int32_t x = s->x - BIAS16, y = s->y - BIAS16, dx = s->dx, dy = s->dy, len = s->n;
            int32_t *xo = x16 + s->u0, *yo = y16 + s->u0;
            for (k = 0; k < len; k++, x += dx, y += dy) {
                xo[k] = x;
                yo[k] = y;
            }
        }
    return EPR_OK;
}

/* ---------------------------------------------------------------------------
 * Drivers
 * ------------------------------------------------------------------------ */

static epr_status check_rows(const epr_remap_plan *pl, const void *ptr, size_t stride)
{
    if (stride < src_row_bytes(pl) && pl->p.src_height > 1) return EPR_ERR_SIZE;
    if (pl->p.format == EPR_PIX_GRAY16 && (((uintptr_t)ptr & 1u) || (stride & 1u))) return EPR_ERR_ARG;
    return EPR_OK;
}

epr_status epr_remap_frame(epr_remap_plan *plan, const void *src, size_t src_stride,
                           void *dst, size_t dst_stride)
{
    const unsigned char *s = (const unsigned char *)src;
    unsigned char *d = (unsigned char *)dst;
    size_t drow;
    int v, y;
    epr_status st;
    if (!plan || !src || !dst) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    st = check_rows(plan, src, src_stride);
    if (st != EPR_OK) return st;
    drow = (size_t)plan->p.dst_width * (size_t)plan->bpp;
    if (dst_stride < drow && plan->p.dst_height > 1) return EPR_ERR_SIZE;
    if (plan->p.format == EPR_PIX_GRAY16 && (((uintptr_t)dst & 1u) || (dst_stride & 1u))) return EPR_ERR_ARG;
    for (v = 0; v < plan->p.dst_height; v++) {
        const row_info *ri = &plan->rows[v];
        for (y = ri->y_first; y <= ri->y_last; y++) plan->tab[y] = s + (size_t)y * src_stride;
        sample_row(plan, v, d + (size_t)v * dst_stride);
    }
    return EPR_OK;
}

epr_status epr_remap_pull_row(epr_remap_plan *plan, int v, epr_remap_src_row_fn src_row,
                              void *user, void *dst_row)
{
    const row_info *ri;
    int y;
    if (!plan || !src_row || !dst_row) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    if (v < 0 || v >= plan->p.dst_height) return EPR_ERR_SIZE;
    if (plan->p.format == EPR_PIX_GRAY16 && ((uintptr_t)dst_row & 1u)) return EPR_ERR_ARG;
    ri = &plan->rows[v];
    for (y = ri->y_first; y <= ri->y_last; y++) {
        const void *r = src_row(user, y);
        if (!r) return EPR_ERR_RING_MISS;
        if (plan->p.format == EPR_PIX_GRAY16 && ((uintptr_t)r & 1u)) return EPR_ERR_ARG;
        plan->tab[y] = (const unsigned char *)r;
    }
    sample_row(plan, v, (unsigned char *)dst_row);
    return EPR_OK;
}

epr_status epr_remap_ring_init(epr_remap_plan *plan, int ring_rows, void *buf, size_t bytes,
                               epr_remap_ring **ring)
{
    epr_remap_ring *r;
    unsigned char *mem;
    size_t need;
    int i;
    epr_status s;
    if (!plan || !buf || !ring) return EPR_ERR_NULL;
    s = epr_remap_ring_size(plan, ring_rows, &need);
    if (s != EPR_OK) return s;
    if (bytes < need) return EPR_ERR_WORKSPACE;
    if (ring_rows == 0) ring_rows = plan->ring_rows;
    mem = (unsigned char *)align_ptr(buf);
    r = (epr_remap_ring *)(void *)mem;
    memset(r, 0, sizeof *r);
    r->magic = RING_MAGIC;
    r->plan = plan;
    r->rows = ring_rows;
    r->src_row_bytes = src_row_bytes(plan);
    mem += align_up(sizeof *r);
    r->tags = (int32_t *)(void *)mem;
    mem += align_up((size_t)ring_rows * sizeof(int32_t));
    r->data = mem;
    mem += align_up((size_t)ring_rows * r->src_row_bytes);
    r->out = mem;
    for (i = 0; i < ring_rows; i++) r->tags[i] = -1;
    *ring = r;
    return EPR_OK;
}

static int ring_ok(const epr_remap_ring *r) { return r && r->magic == RING_MAGIC && plan_ok(r->plan); }

epr_status epr_remap_ring_slot(epr_remap_ring *ring, int y, void **slot)
{
    if (!ring || !slot) return EPR_ERR_NULL;
    if (!ring_ok(ring)) return EPR_ERR_ARG;
    if (y < 0 || y >= ring->plan->p.src_height) return EPR_ERR_SIZE;
    if (y != ring->next_y) return EPR_ERR_ORDER;
    if (ring->rows == 0) return EPR_ERR_SIZE;
    *slot = ring->data + (size_t)(y % ring->rows) * ring->src_row_bytes;
    return EPR_OK;
}

epr_status epr_remap_push_row(epr_remap_ring *ring, int y, const void *row,
                              epr_remap_emit_fn emit, void *user)
{
    epr_remap_plan *pl;
    if (!ring || !emit) return EPR_ERR_NULL;
    if (!ring_ok(ring)) return EPR_ERR_ARG;
    pl = ring->plan;
    if (y < 0 || y >= pl->p.src_height) return EPR_ERR_SIZE;
    if (y != ring->next_y) return EPR_ERR_ORDER;
    if (ring->rows > 0) {
        int slot = y % ring->rows;
        unsigned char *dst = ring->data + (size_t)slot * ring->src_row_bytes;
        if (row && row != dst) memcpy(dst, row, ring->src_row_bytes);
        ring->tags[slot] = y;
    }
    ring->next_y = y + 1;
    while (ring->next_v < pl->p.dst_height && pl->rows[ring->next_v].emit_after <= y) {
        int v = ring->next_v, r;
        const row_info *ri = &pl->rows[v];
        epr_status s;
        for (r = ri->y_first; r <= ri->y_last; r++) {
            int slot;
            if (ring->rows == 0) return EPR_ERR_RING_MISS;
            slot = r % ring->rows;
            if (ring->tags[slot] != r) return EPR_ERR_RING_MISS;
            pl->tab[r] = ring->data + (size_t)slot * ring->src_row_bytes;
        }
        sample_row(pl, v, ring->out);
        ring->next_v = v + 1;
        s = emit(user, v, ring->out);
        if (s < 0) return s;
    }
    return EPR_OK;
}

epr_status epr_remap_ring_emitted(const epr_remap_ring *ring, int *rows)
{
    if (!ring || !rows) return EPR_ERR_NULL;
    if (!ring_ok(ring)) return EPR_ERR_ARG;
    *rows = ring->next_v;
    return EPR_OK;
}
