/* The homography coordinate generator (the first one behind gen_spans):
 * set-up from H, the columns of a row that touch the source and the span
 * length; its spans are span_int.c's (integers) or span_double.c's. */
#include "remap_internal.h"
#include "kernel/mat3.h"
#include <math.h>

#define STEP_ROUND_PX 0x1p-17   /* rounding of a 16.16 end or step, px */
#define W_SIGN_REL 1e-9         /* least w over the output, relative to the largest */
#define NUM_MAX 0x1p1000        /* most |g0| u + |g1| v + |g2| over the output (and y's) */

/* H^-1 (row-major) into o for a finite H. Singular exactly when the
 * library's one singularity test (epr_k_m3_regular) says so; the inverse
 * itself keeps the remap's arithmetic (adjugate times 1 / det), whose
 * rounding the golden CRCs pin, but on the row-scaled rs (H = diag(2^r)
 * rs, so H^-1 = rs^-1 diag(2^-r)): power-of-two scalings are exact, so the
 * result is the same bits as on H itself wherever H's own det and adjugate
 * neither overflow nor underflow, and any scale of H (1e-110 I, 1e103 I)
 * gives the same inverse up to scale. */
static epr_status invert3(const epr_mat3 *H, double *o)
{
    double rs[9], dr, id;
    int r[3], i;
    if (!epr_k_m3_regular(H->m, rs, r, &dr)) return EPR_ERR_SINGULAR;
    id = 1.0 / dr;
    epr_k_m3_adj(rs, o);
    for (i = 0; i < 9; i++) o[i] = ldexp(o[i] * id, -r[i % 3]);
    return epr_k_all_finite(o, 9) ? EPR_OK : EPR_ERR_SINGULAR;
}

/* Columns u in [0, dst_width-1] of row v whose exact source position lies in
 * the box [lo_x, hi_x] x [lo_y, hi_y]. With w > 0 each bound is a linear
 * inequality in u, so the set is an interval. */
void epr_rm_hom_columns(const plan_t *pl, int vi, const double box[4], int *ulo, int *uhi)
{
    const double *g = pl->gs.hom.g, v = (double)vi;
    const double lox = box[0], hix = box[1], loy = box[2], hiy = box[3];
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
int epr_rm_hom_span_len(const plan_t *pl, int vi, int ua, int ub, double err)
{
    const double *g = pl->gs.hom.g, q = STEP_ROUND_PX, v = (double)vi, end_err = pl->gs.hom.end_err;
    double ax = g[1] * v + g[2], ay = g[4] * v + g[5], c = g[7] * v + g[8], d = g[6];
    double wa = c + d * ua, wb = c + d * ub, wmin = wa < wb ? wa : wb;
    double kx = fabs(2.0 * d * (g[0] * c - ax * d)), ky = fabs(2.0 * d * (g[3] * c - ay * d));
    double curv = (kx > ky ? kx : ky) / (wmin * wmin * wmin), b = err - end_err - q, n;
    int i;
    if (!(curv > 0.0)) n = floor(b / q);
    else n = floor((sqrt(q * q + 0.5 * curv * b) - q) / (0.25 * curv));   /* root of curv/8 n^2 + q n = b */
    if (!(n < (double)EPR_REMAP_MAX_SPAN)) n = (double)EPR_REMAP_MAX_SPAN;
    i = n < 1.0 ? 1 : (int)n;
    while (i > 1 && (double)i * i * curv / 8.0 + (double)(i + 1) * q + end_err > err) i--;
    return i;
}

/* The numerators of the normalised inverse g stay below NUM_MAX over the
 * output [0, dw] x [0, dh1], so the projection never overflows to inf - inf
 * or 0 inf (a NaN, which the clamp would put anywhere). Beyond that the map
 * sends an output corner more than 2^997 px away: H is degenerate. */
static int num_in_range(const double *g, double dw, double dh1)
{
    double bx = fabs(g[0]) * dw + fabs(g[1]) * dh1 + fabs(g[2]);
    double by = fabs(g[3]) * dw + fabs(g[4]) * dh1 + fabs(g[5]);
    return bx <= NUM_MAX && by <= NUM_MAX;
}

epr_status epr_rm_hom_init(plan_t *pl, const epr_mat3 *H)
{
    const double dw = (double)pl->p.dst_width, dh1 = (double)(pl->p.dst_height - 1);
    double ginv[9], wc[4], wmax, wmin;
    int i;
    epr_status s;
    if (!epr_k_all_finite(H->m, 9)) return EPR_ERR_NOT_FINITE;
    s = invert3(H, ginv);
    if (s != EPR_OK) return s;
    /* w over the output rectangle [0, dw] x [0, dh-1] (one column past the
     * last pixel: the last span's far end is evaluated there). w is linear,
     * so its sign is constant iff it is at the corners. */
    wc[0] = ginv[8];
    wc[1] = ginv[6] * dw + ginv[8];
    wc[2] = ginv[7] * dh1 + ginv[8];
    wc[3] = ginv[6] * dw + ginv[7] * dh1 + ginv[8];
    if (wc[0] < 0.0) for (i = 0; i < 9; i++) ginv[i] = -ginv[i];
    if (wc[0] < 0.0) for (i = 0; i < 4; i++) wc[i] = -wc[i];
    wmax = wmin = wc[0];
    for (i = 1; i < 4; i++) { if (wc[i] > wmax) wmax = wc[i]; if (wc[i] < wmin) wmin = wc[i]; }
    if (!(wmin > W_SIGN_REL * wmax)) return EPR_ERR_W_SIGN;
    pl->gen = GEN_HOMOGRAPHY;
    /* w in (0, 1]; a coefficient that overflows here (a v one of a single
     * output row, which no corner bounds) would give inf 0 = NaN */
    for (i = 0; i < 9; i++) pl->gs.hom.g[i] = ginv[i] / wmax;
    if (!epr_k_all_finite(pl->gs.hom.g, 9) || !num_in_range(pl->gs.hom.g, dw, dh1)) return EPR_ERR_SINGULAR;
    epr_rm_hom_int_setup(pl, wmin / wmax);
    return EPR_OK;
}
