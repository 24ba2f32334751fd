/* The homography's span ends in double, for the plans the integer form
 * cannot hold (w of the inverse varying more than 63x over the output, or
 * homogeneous source coordinates of 2^21 px and more): exact projection at
 * the span ends (one divide shared by x and y), 16.16 start and step in
 * between. Deterministic: IEEE double with no contraction gives the same
 * integers on every target. */
#include "remap_internal.h"

#define FIX16_ONE 65536.0
#define STEP_CLEAR 0x1p-18   /* distance from the integers that makes the fast step exact */

/* NaN (numerators overflowing in opposite signs, far outside) goes to lo,
 * so every position converted to 16.16 is in range. */
static double clampd(double a, double lo, double hi) { return a > lo ? (a < hi ? a : hi) : lo; }

/* Row-constant parts of the projection of output row v. They are the very
 * products the full expression g[0] u + g[1] v + g[2] forms first, so the
 * results are bit-identical to evaluating it whole; precomputing them only
 * saves work. */
typedef struct row_proj {
    double g1v, g4v, g7v, lo, hix, hiy;
} row_proj;

static void row_proj_init(const plan_t *pl, double v, row_proj *r)
{
    const double *g = pl->gs.hom.g;
    r->g1v = g[1] * v;
    r->g4v = g[4] * v;
    r->g7v = g[7] * v;
    r->lo = -(double)(SAFE - 1);
    r->hix = (double)(pl->p.src_width - 1 + SAFE - 1);
    r->hiy = (double)(pl->p.src_height - 1 + SAFE - 1);
}

static void project(const plan_t *pl, const row_proj *r, double u, double *x, double *y)
{
    const double *g = pl->gs.hom.g;
    double w = g[6] * u + r->g7v + g[8];
    double iw = 1.0 / w;
    double xx = (g[0] * u + r->g1v + g[2]) * iw, yy = (g[3] * u + r->g4v + g[5]) * iw;
    *x = clampd(xx, r->lo, r->hix);
    *y = clampd(yy, r->lo, r->hiy);
}

/* floor(a * 65536 + 0.5) for |a| < 2^15 (clamped positions and their
 * steps). */
static int32_t to_fix16(double a)
{
    double t = a * FIX16_ONE + 0.5;
    /* truncation toward zero, one compare for negatives: cheaper than floor() */
    int32_t i = (int32_t)t;
    return (double)i > t ? i - 1 : i;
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
        double t = d * inv65 + 0.5, f;
        int32_t i = (int32_t)t;
        if ((double)i > t) i--;
        f = t - (double)i;
        if (f >= STEP_CLEAR && f <= 1.0 - STEP_CLEAR) return i;
    }
    return to_fix16(d / (double)len);
}

/* One exactly evaluated span end at column u: its 16.16 position and the
 * side of the clamp box it is on. */
typedef struct dbl_end {
    double x, y;
    int32_t fx, fy;
    int side;
} dbl_end;

static void dbl_end_at(const plan_t *pl, const row_proj *rp, int u, dbl_end *e)
{
    const int32_t lo = -((int32_t)(SAFE - 1) << 16);
    const int32_t hix = (int32_t)(pl->p.src_width - 2 + SAFE) << 16;
    const int32_t hiy = (int32_t)(pl->p.src_height - 2 + SAFE) << 16;
    project(pl, rp, (double)u, &e->x, &e->y);
    e->fx = to_fix16(e->x);
    e->fy = to_fix16(e->y);
    e->side = clamp_side(e->fx, lo, hix) | clamp_side(e->fy, lo, hiy) << 2;
}

/* As epr_rm_hom_spans_int (contract: gen_spans in remap_internal.h), from
 * the double projection. */
int epr_rm_hom_spans_double(const plan_t *pl, int v, int *u, span *out)
{
    const row_info *ri = &pl->rows[v];
    int k = 0, u0 = *u, n = ri->span;
    double inv65;
    dbl_end e0, e1;
    row_proj rp;
    if (u0 > ri->u_hi) return 0;
    row_proj_init(pl, (double)v, &rp);
    inv65 = FIX16_ONE / (double)n;
    dbl_end_at(pl, &rp, u0, &e0);
    while (k < SPAN_CHUNK && u0 <= ri->u_hi) {
        int len = ri->u_hi - u0 + 1;
        span *s = &out[k++];
        if (len > n) len = n;
        dbl_end_at(pl, &rp, u0 + len, &e1);
        if (e1.side != e0.side && len > 1) {   /* straddles the box edge: one exact pixel */
            len = 1;
            dbl_end_at(pl, &rp, u0 + 1, &e1);
        }
        s->u0 = u0;
        s->n = len;
        s->x = e0.fx + BIAS16;
        s->y = e0.fy + BIAS16;
        s->dx = step_fix16(e1.x - e0.x, len, n, inv65);
        s->dy = step_fix16(e1.y - e0.y, len, n, inv65);
        span_set_interior(pl, s);
        u0 += len;
        e0 = e1;
    }
    *u = u0;
    return k;
}
