/* The homography's span ends in integer arithmetic (every plan whose w and
 * source positions are moderate, see epr_rm_hom_int_setup): the numerators
 * X, Y and W of the projection are exact 64-bit integers stepped by integer
 * increments, 1 / W is carried from span end to span end by a Newton step
 * from an extrapolated guess, and x = X (1 / W) is a 64x64 high product.
 * No floating point, no divide but one 32-bit one per row, so it costs the
 * same everywhere and gives the same integers on every target. Accuracy
 * (bounded by the plan in end_err): coefficient rounding (2^-40 px, 2^-61
 * units), 1 / W within 2^-50 relative, truncations below 2^-31 px. */
#include "remap_internal.h"
#include <math.h>

/* 1: no unsigned __int128 (see remap.h) */
#ifndef EPR_REMAP_NO_INT128
#define EPR_REMAP_NO_INT128 0
#endif
/* 1: a 64x64 -> 128 product is at hand (one instruction on 64-bit hosts) */
#if defined(__SIZEOF_INT128__) && !EPR_REMAP_NO_INT128
#define HAVE_U128 1
#else
#define HAVE_U128 0
#endif

#define NUM_UNIT 0x1p40          /* numerators of x + SAFE, y + SAFE: 2^-40 px units */
#define W_UNIT 0x1p61            /* w: 2^-61 units */
#define NUM_MAX_PX 0x1p21        /* numerators (px) must stay below: 2^61 units */
#define W_RATIO_MAX 63.0         /* w over the output within 1:63 (1 / w in recip_crude's range) */
#define POS_MAX_PX 32768.0       /* the shifted positions that matter are below 2^15 px */
#define FIX32_TO_16_HALF 32768u /* 2^-32 px units to 16.16, rounded: + 2^15, >> 16 */
#define DOUBLE_END_ERR 0x1p-30   /* double span ends: rounding of the double operations */
#define COEF_MAX_PX 0x1p22       /* |coefficient| of a numerator: 2^62 units */
#define COEF_MAX_W 2.0           /* |coefficient| of w: 2^62 units */
#define DEV_SCALE 0x1p-12f       /* 2^-32 px (chord) -> 2^-20 px (deviation) units */
#define DEV_UNIT_PX 0x1p-20      /* the deviation's unit (truncated to it) */
#define DEV_MAX_PX 512.0         /* chord form only while |deviation| stays below */
#define CHORD_MAX_WIDTH 8192     /* t (L - t) <= 2^24: exact in float */
#define FLT_EPS 0x1p-24          /* float rounding, relative */
#define CHORD_MAX_EXTRA_PX 0x1p-12 /* most the chord form may add to a span end's error */

/* floor(a b / 2^64); exact either way (64-bit hosts: one multiply) */
static uint64_t mulhi_u64(uint64_t a, uint64_t b)
{
#if HAVE_U128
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
    return (int32_t)((mulhi_u64((uint64_t)X, r) + FIX32_TO_16_HALF) >> 16) + BIAS_ROUND;
}

static int32_t end_fix(int64_t X, uint64_t r, uint64_t lo, uint64_t hi)
{
    uint64_t q = X <= 0 ? lo : mulhi_u64((uint64_t)X, r);
    q = q < lo ? lo : q > hi ? hi : q;
    return (int32_t)((q + FIX32_TO_16_HALF) >> 16) + BIAS_ROUND;
}

/* Next reciprocal guess: the polynomial through the last span ends while
 * they are equally spaced (even of them in a row, the latest included); the
 * modular arithmetic is exact whenever the result is a sane guess. */
static uint64_t recip_guess(int even, uint64_t r0, uint64_t r1, uint64_t r2)
{
    return even >= 3 ? 3u * (r0 - r1) + r2 : even == 2 ? 2u * r0 - r1 : r0;
}

/* Numerators at (u0, v), their steps over n columns, and 1 / W there. */
static uint64_t int_row_start(const hom_gen *ip, int u0, int v, int n, int64_t *X, int64_t *Y,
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

/* rm_div_round(d, len) for len == n (the span length of nearly every span
 * of a row) by a multiply where the 64x64 high product is one instruction:
 * with a = d + len / 2 + len 2^32 (in (0, 2^40)) and m = ceil(2^63 / n),
 * 2 a m 2^-64 = a / len + under 2^-23, which never reaches the next
 * multiple of 1 / len: floor gives rm_div_round's value + 2^32 exactly. */
#define DIV_BY_MUL HAVE_U128
typedef struct span_div {
    int32_t n;
    uint64_t m;
} span_div;

static span_div span_div_of(int32_t n)
{
    span_div dv;
    dv.n = n;
#if DIV_BY_MUL
    dv.m = (((uint64_t)1 << 63) - 1u) / (uint64_t)n + 1u;
#else
    dv.m = 0;
#endif
    return dv;
}

static int32_t div_round_by(int32_t d, int32_t len, const span_div *dv)
{
    if (DIV_BY_MUL && len == dv->n) {
        uint64_t a = (uint64_t)((int64_t)d + len / 2 + ((int64_t)len << 32));
        return (int32_t)((int64_t)mulhi_u64(a << 1, dv->m) - ((int64_t)1 << 32));
    }
    return rm_div_round(d, len);
}

/* A span of the integer generators from its exact ends (px, py) at u0 and
 * (qx, qy) at u0 + len (biased 16.16); dv: the row's usual length. */
static void put_span(const plan_t *pl, const span_div *dv, span *s, int u0, int len, int32_t px,
                     int32_t py, int32_t qx, int32_t qy)
{
    s->u0 = u0;
    s->n = len;
    s->x = px;
    s->y = py;
    s->dx = div_round_by(qx - px, len, dv);
    s->dy = div_round_by(qy - py, len, dv);
    span_set_interior(pl, s);
}

/* Spans of a clamp-free plan: no end is clamped, none straddles. */
static int gen_spans_int_in(const plan_t *pl, int v, int *u, span *out)
{
    const row_info *ri = &pl->rows[v];
    const hom_gen *ip = &pl->gs.hom;
    int k = 0, u0 = *u, n = ri->span, uhi = ri->u_hi, even;
    int64_t X, Y, W, dX, dY, dW;
    uint64_t r0, r1 = 0, r2 = 0;   /* 1 / W at the last three span ends, r0 the latest */
    int32_t px, py;
    span_div dv;
    if (u0 > uhi) return 0;
    if (n > uhi - u0 + 1) n = uhi - u0 + 1;   /* one span; keeps gx[0] n within the output */
    dv = span_div_of(n);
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
        put_span(pl, &dv, s, u0, len, px, py, qx, qy);
        k++;
        u0 += len;
        px = qx;
        py = qy;
    }
    *u = u0;
    return k;
}

/* ---------------------------------------------------------------------------
 * The chord form, for clamp-free plans of moderate curvature. Along row v,
 * with X, W linear in t = u - u_a, x(t) = X(t) / W(t) is exactly
 *   x(t) = x(0) + D t / L + D k t (L - t) / (L (1 + k t)),
 * D = x(L) - x(0), k = dW/du / W(0): the chord through the row's two exact
 * ends (u_a = u_lo and u_a + L = u_hi + 1, integers as above) plus a
 * deviation. The chord is stepped in 64-bit integers (2^-32 px); the
 * deviation, at most a few px, is evaluated in float (a handful of
 * operations and one divide per span end instead of a reciprocal and two
 * 64x64 products), so its relative error stays near 2^-21 and its absolute
 * error far below the span ends' budget (epr_rm_hom_int_setup bounds it).
 * IEEE float with one rounding per operation (each result is assigned to a
 * float: C99 drops any excess precision there; no contraction) gives the same
 * integers on every target, hardware or software float.
 * ------------------------------------------------------------------------ */
/* floor(a / b) for b in [1, 2^16): four 16-bit digits of 32-bit divides
 * (a 64-bit divide is a long library routine on 32-bit cores) */
static uint64_t udiv64_16(uint64_t a, uint32_t b)
{
    uint64_t q = 0;
    uint32_t r = 0;
    int i;
    for (i = 48; i >= 0; i -= 16) {
        uint32_t t = (r << 16) | (uint32_t)((a >> i) & 0xffffu);
        q = (q << 16) | (t / b);
        r = t % b;
    }
    return q;
}

/* round(a / b) (halves up), b in [1, 2^16) */
static int64_t div_round64(int64_t a, int64_t b)
{
    int64_t t = a + b / 2;
    if (t >= 0) return (int64_t)udiv64_16((uint64_t)t, (uint32_t)b);
    return -(int64_t)udiv64_16((uint64_t)(-t) + (uint64_t)(b - 1), (uint32_t)b);
}

/* (x + SAFE) 2^32 at t = 0 and t = L of row v and the row's float terms. */
static void chord_row_init(const hom_gen *ip, int ua, int v, int L, int n, chord_row *c, int64_t *qx0,
                           int64_t *qy0)
{
    int64_t X, Y, W, dX, dY, dW, dx, dy;
    uint64_t r = int_row_start(ip, ua, v, L, &X, &Y, &W, &dX, &dY, &dW), rl;
    float fw, fd;
    *qx0 = (int64_t)mulhi_u64((uint64_t)X, r);
    *qy0 = (int64_t)mulhi_u64((uint64_t)Y, r);
    rl = recip_refine((uint64_t)(W + dW), recip_crude((uint64_t)(W + dW)));
    c->qxl = (int64_t)mulhi_u64((uint64_t)(X + dX), rl);
    c->qyl = (int64_t)mulhi_u64((uint64_t)(Y + dY), rl);
    dx = c->qxl - *qx0;
    dy = c->qyl - *qy0;
    c->sx = div_round64(dx * n, L);
    c->sy = div_round64(dy * n, L);
    c->lf = (float)L;
    fw = (float)W;
    c->k = (float)ip->gw[0];
    c->k = c->k / fw;
    fd = (float)dx;
    fd = fd * c->k;
    fd = fd / c->lf;
    c->gx = fd * DEV_SCALE;
    fd = (float)dy;
    fd = fd * c->k;
    fd = fd / c->lf;
    c->gy = fd * DEV_SCALE;
}

/* The cursor at the span end u of row v (contract: remap_internal.h; the
 * state at u, an end of an earlier call's span, is recomputed, so the same
 * call gives the same spans). */
#if defined(__GNUC__)
#define CHORD_INLINE inline __attribute__((always_inline))
#else
#define CHORD_INLINE inline
#endif
static CHORD_INLINE void chord_begin(const plan_t *pl, int v, int u, chord_cur *k)
{
    const row_info *ri = &pl->rows[v];
    const int ua = ri->u_lo, L = ri->u_hi + 1 - ri->u_lo, n = ri->span;
    int64_t qx0, qy0;
    float h;
    chord_row_init(&pl->gs.hom, ua, v, L, n, &k->c, &qx0, &qy0);
    k->t = u - ua;
    k->L = L;
    k->n = n;
    k->nf = (float)n;
    k->c.cx = qx0 + CHORD_BIAS + k->c.sx * (k->t / n);
    k->c.cy = qy0 + CHORD_BIAS + k->c.sy * (k->t / n);
    k->qxe = chord_fix(k->c.qxl + CHORD_BIAS, 0.0f);
    k->qye = chord_fix(k->c.qyl + CHORD_BIAS, 0.0f);
    k->tf = (float)k->t;
    h = chord_h(&k->c, k->tf);
    k->px = chord_fix(k->c.cx, k->c.gx * h);
    k->py = chord_fix(k->c.cy, k->c.gy * h);
}

void epr_rm_chord_begin(const plan_t *pl, int v, int u, chord_cur *k)
{
    chord_begin(pl, v, u, k);
}

/* Spans of a chord-form row (contract: gen_spans). Ends at t = j n and at
 * t = L; chord_begin inlined so that the cursor can live in registers. */
static int gen_spans_chord(const plan_t *pl, int v, int *u, span *out)
{
    const row_info *ri = &pl->rows[v];
    int k = 0;
    chord_cur c;
    span_div dv;
    if (*u > ri->u_hi) return 0;
    chord_begin(pl, v, *u, &c);
    dv = span_div_of(c.n);
    while (k < SPAN_CHUNK && c.t < c.L) {
        const int32_t px = c.px, py = c.py, u0 = ri->u_lo + c.t;
        const int len = chord_next(&c);
        put_span(pl, &dv, &out[k], u0, len, px, py, c.px, c.py);
        k++;
    }
    *u = ri->u_lo + c.t;
    return k;
}

/* The homography's spans from the integer numerators (contract: gen_spans
 * in remap_internal.h). A span whose ends lie on different sides of the
 * clamp box (the chord to a clamped end is not the function) is cut to one
 * pixel: such pixels are evaluated exactly until the span no longer
 * straddles the box edge. */
int epr_rm_hom_spans_int(const plan_t *pl, int v, int *u, span *out)
{
    const row_info *ri = &pl->rows[v];
    const hom_gen *ip = &pl->gs.hom;
    /* clamp box [-(SAFE - 1), size - 2 + SAFE] shifted by SAFE, in 2^-32 px
     * and as biased 16.16 positions (end_fix of lo, hi) */
    const uint64_t lo = (uint64_t)1 << 32;
    const uint64_t hix = (uint64_t)(pl->p.src_width - 2 + 2 * SAFE) << 32;
    const uint64_t hiy = (uint64_t)(pl->p.src_height - 2 + 2 * SAFE) << 32;
    const int32_t blo = ((int32_t)1 << 16) + BIAS_ROUND;
    const int32_t bhix = (int32_t)(pl->p.src_width - 2 + 2 * SAFE) * 65536 + BIAS_ROUND;
    const int32_t bhiy = (int32_t)(pl->p.src_height - 2 + 2 * SAFE) * 65536 + BIAS_ROUND;
    int k = 0, u0 = *u, n = ri->span, uhi = ri->u_hi, even, side0;
    int64_t X, Y, W, dX, dY, dW;
    uint64_t r0, r1 = 0, r2 = 0;
    int32_t px, py;
    span_div dv;
    if (ip->chord) return gen_spans_chord(pl, v, u, out);
    if (ip->clamp_free) return gen_spans_int_in(pl, v, u, out);
    if (u0 > uhi) return 0;
    if (n > uhi - u0 + 1) n = uhi - u0 + 1;   /* one span; keeps gx[0] n within the output */
    dv = span_div_of(n);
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
        put_span(pl, &dv, s, u0, len, px, py, qx, qy);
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


/* The chord form (gen_spans_chord) when the plan is clamp-free, at most
 * CHORD_MAX_WIDTH wide and its rows deviate from their chords by at most
 * DEV_MAX_PX. Its end error adds to the exact ends' (end_err): the chord's
 * steps (1/2 unit of 2^-32 px each, dst_width of them at most), D's own
 * error times the deviation's factor, the deviation's float error and its
 * truncation to 2^-20 px.
 * Deviation: |x(t) - chord| <= L^2/8 max|x''| with x'' as in
 * epr_rm_hom_span_len (largest where w is least; its coefficient is linear
 * in v inside the absolute value, so rows 0 and dst_height - 1 bound it).
 * Float error of the deviation, relative, first order: k 3 eps, D k / L
 * 3 eps, 1 + k t (4 |k t| + 1) eps with |k t| / (1 + k t) <= 1 / wmin - 1,
 * the divide and the last product 2 eps. D's error (the two ends', 2
 * end_err) times the deviation's factor k t (L - t) / (L (1 + k t)), at most
 * 1 / wmin - 1 in size. Plans whose extra error would exceed
 * CHORD_MAX_EXTRA_PX keep the span-end generator. */
static void chord_setup(plan_t *pl, double wmin)
{
    hom_gen *h = &pl->gs.hom;
    const double *g = h->g, d = g[6], L = (double)pl->p.dst_width;
    double curv = 0.0, dev, rel, extra;
    int i;
    h->chord = 0;
    if (!h->clamp_free || pl->p.dst_width > CHORD_MAX_WIDTH) return;
    for (i = 0; i < 2; i++) {
        double v = i ? (double)(pl->p.dst_height - 1) : 0.0, c = g[7] * v + g[8];
        double kx = fabs(2.0 * d * (g[0] * c - (g[1] * v + g[2]) * d));
        double ky = fabs(2.0 * d * (g[3] * c - (g[4] * v + g[5]) * d));
        if (kx > curv) curv = kx;
        if (ky > curv) curv = ky;
    }
    dev = (L * L / 8.0) * curv / (wmin * wmin * wmin) * 1.01 + 1.0;   /* 1 px for the integer model */
    if (!(dev <= DEV_MAX_PX)) return;
    rel = (4.0 * (1.0 / wmin - 1.0) + 9.0) * FLT_EPS * 1.01;
    extra = L * 0x1p-33 + 2.0 * h->end_err * (1.0 / wmin - 1.0) + dev * rel + DEV_UNIT_PX;
    if (!(extra <= CHORD_MAX_EXTRA_PX)) return;
    h->end_err += extra;
    h->chord = 1;
}

/* Chooses the integer span generator when it fits: w >= 1/63 over the
 * output (w in 2^-61 units stays in [2^55, 2^61], 1 / w in recip_crude's
 * range) and numerators of x + SAFE, y + SAFE below 2^21 (2^61 in 2^-40
 * units, every partial sum included). Sets end_err: rounding of the
 * coefficients (<= 1 unit each, times u + v + 1 <= dw + dh) and of the
 * double sums g + SAFE g_w that make them, 1 / w (2^-50 relative; the
 * shifted positions that matter are below 2^15), truncations (2^-31). */
void epr_rm_hom_int_setup(plan_t *pl, double wmin)
{
    hom_gen *h = &pl->gs.hom;
    const double *g = h->g;
    const double span = (double)pl->p.dst_width + (double)pl->p.dst_height;
    const double du = (double)pl->p.dst_width, dv = (double)(pl->p.dst_height - 1);
    const double sf = (double)SAFE, xlo = -(double)(SAFE - 1) + 1.0;
    const double xhi = (double)(pl->p.src_width - 2 + SAFE) - 1.0, yhi = (double)(pl->p.src_height - 2 + SAFE) - 1.0;
    double gs[6], t[2], tw, ex, ew, xq = POS_MAX_PX;
    int i, j, in = 1;
    pl->int_spans = 0;
    h->end_err = DOUBLE_END_ERR;
    if (!(wmin >= 1.0 / W_RATIO_MAX)) return;
    for (j = 0; j < 2; j++)
        for (i = 0; i < 3; i++) gs[3 * j + i] = g[3 * j + i] + sf * g[6 + i];
    for (j = 0; j < 2; j++) {
        t[j] = fabs(gs[3 * j]) * du + fabs(gs[3 * j + 1]) * dv + fabs(gs[3 * j + 2]);
        if (!(t[j] <= NUM_MAX_PX)) return;
    }
    tw = fabs(g[6]) * du + fabs(g[7]) * dv + fabs(g[8]);
    /* The bounds above leave a coefficient free when its variable is 0 over
     * the output (g[1], g[4], g[7] on a one-row output): keep each one in
     * int64 range (2^62 units) so the conversion below is defined. */
    for (i = 0; i < 3; i++)
        if (!(fabs(gs[i]) < COEF_MAX_PX && fabs(gs[3 + i]) < COEF_MAX_PX && fabs(g[6 + i]) < COEF_MAX_W)) return;
    for (i = 0; i < 3; i++) {
        h->gx[i] = (int64_t)floor(gs[i] * NUM_UNIT + 0.5);
        h->gy[i] = (int64_t)floor(gs[3 + i] * NUM_UNIT + 0.5);
        h->gw[i] = (int64_t)floor(g[6 + i] * W_UNIT + 0.5);
    }
    /* x = X / w is quasi-linear: its extremes over the output rectangle are
     * at the corners. 1 px to spare for the integer errors. */
    for (i = 0; i < 4; i++) {
        double uu = i & 1 ? du : 0.0, vv = i & 2 ? dv : 0.0, w = g[6] * uu + g[7] * vv + g[8];
        double x = (g[0] * uu + g[1] * vv + g[2]) / w, y = (g[3] * uu + g[4] * vv + g[5]) / w;
        if (!(x >= xlo && x <= xhi && y >= xlo && y <= yhi)) in = 0;
    }
    h->clamp_free = in;
    ex = span / NUM_UNIT + ((t[0] > t[1] ? t[0] : t[1]) + 2.0 * sf * tw) * 0x1p-52;
    ew = span / W_UNIT;
    h->end_err = (ex + xq * ew) / (wmin - ew) + xq * 0x1p-50 + 0x1p-31;
    pl->int_spans = 1;
    chord_setup(pl, wmin);
}
