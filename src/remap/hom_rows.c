/* The homography's row table in float (plan time): the columns, span
 * length and source rows of a row from a few float operations per row
 * instead of the double ones (software double on single-precision FPUs)
 * and the row's spans. Each answer is taken only when a proven bound on the
 * float error (against the exact value, and so against the double path,
 * whose own error is far smaller) cannot change it; otherwise the caller
 * runs the double path. So the table is the double path's, bit for bit.
 *
 * Error bounds: eps = 2^-24 (float rounding, relative). A sum of k terms
 * evaluated in float with inputs rounded to float is within (k + 2) eps of
 * the sum of the terms' magnitudes S; every bound below takes FAST_REL =
 * 2^-20 = 16 eps times such an S (covering the double path's 2^-53-level
 * errors and the rounding of the bound itself too). */
#include "remap_internal.h"
#include <math.h>

#define FAST_REL 0x1p-20      /* bound on a float sum's error, relative to its terms' magnitudes */
#define COND_MIN 0x1p-15      /* least |a| / (its terms' magnitudes) of a column constraint */
#define ROOT_REL 0x1p-18f     /* the span length's float root: relative widening */
#define CURV_REL 0x1p-19f     /* the curvature's float quotient: relative widening */
#define CANCEL_MIN 0x1p-20    /* least 0.5 curv b / q^2: the double path's sqrt(q^2 + t) - q keeps 30 bits */
#define READ_SLACK 0x1p-14    /* rows: beyond the position bounds (they are against the double projection) */
#define READ_EPS8 0x1p-21     /* 8 eps */
#define READ_W_REL 0x1p-16f   /* w <= 1 up to the rounding of its normalisation */
#define STEP_MAX 0.5          /* constant border: |dy/du| bound, so rows of neighbouring pixels differ by <= 1 */
#define STEP_ROUND_PX 0x1p-17 /* as homography.c: rounding of a 16.16 end or step */
#define G_MAX 0x1p50          /* range of the generator coefficients the float path takes */
#define G_MIN 0x1p-50
#define BIAS_PX 0x1p-9f       /* BIAS_ROUND in px: rows are floor(position + 1/512) */

/* floor and ceil of a float well inside int range */
static int floor_f(float x)
{
    int t = (int)x;
    return (float)t > x ? t - 1 : t;
}

static int ceil_f(float x) { return -floor_f(-x); }

static float clamp_f(float x, float lo, float hi) { return x < lo ? lo : x > hi ? hi : x; }

/* w over the output rectangle [0, dw] x [0, dh - 1] is linear: its least
 * value is at a corner. */
static double w_least(const plan_t *pl)
{
    const double *g = pl->gs.hom.g, du = (double)pl->p.dst_width, dv = (double)(pl->p.dst_height - 1);
    double w = g[8], t;
    t = g[6] * du + g[8]; if (t < w) w = t;
    t = g[7] * dv + g[8]; if (t < w) w = t;
    t = g[6] * du + g[7] * dv + g[8]; if (t < w) w = t;
    return w;
}

/* Columns: constraint i is a u + b(v) >= 0, b(v) = b1 v + b0 (as
 * epr_rm_hom_columns; x - lox w, hix w - x, y - loy w, hiy w - y). Its root
 * r = -b / a in float is within k + m (|r| + 1) of the double path's. */
static void cols_setup(const plan_t *pl, const double box[4], hom_fast *f)
{
    const double *g = pl->gs.hom.g, vm = (double)(pl->p.dst_height - 1);
    int i;
    f->cols = 1;
    for (i = 0; i < 4; i++) {
        const int o = i >= 2 ? 3 : 0;
        const double bd = box[i];
        /* the double path's a and b: g0 - lox g6, (g1 - lox g7) v + g2 - lox g8
         * for x - lox w, negated for hix w - x (g3.. for y) */
        double a = (i & 1) ? bd * g[6] - g[o] : g[o] - bd * g[6];
        double b1 = (i & 1) ? bd * g[7] - g[o + 1] : g[o + 1] - bd * g[7];
        double b0 = (i & 1) ? bd * g[8] - g[o + 2] : g[o + 2] - bd * g[8];
        double sa = fabs(g[o]) + fabs(bd * g[6]);
        double sb = fabs(g[o + 1]) * vm + fabs(g[o + 2]) + fabs(bd) * (fabs(g[7]) * vm + fabs(g[8]));
        if (!(fabs(a) >= COND_MIN * sa) || !(sb / fabs(a) < 0x1p40)) { f->cols = 0; return; }
        f->ca[i] = (float)a;
        f->cb1[i] = (float)b1;
        f->cb0[i] = (float)b0;
        f->ck[i] = (float)(FAST_REL * sb / fabs(a));
        f->cm[i] = (float)(FAST_REL * (sa / fabs(a) + 1.0));
    }
}

/* Span length: curv = 2 |d| max(|X|, |Y|) / wmin^3 with X, Y linear in v
 * (X = g0 c - ax d = (g0 g7 - g1 g6) v + g0 g8 - g2 g6) and w linear in u,
 * v; d = g6 = 0 makes curv 0, the same N on every row. */
static void len_setup(plan_t *pl, double err, double wl, hom_fast *f)
{
    const double *g = pl->gs.hom.g, vm = (double)(pl->p.dst_height - 1), dw = (double)pl->p.dst_width;
    const double sx = fabs(g[0]) * (fabs(g[7]) * vm + fabs(g[8])) + (fabs(g[1]) * vm + fabs(g[2])) * fabs(g[6]);
    const double sy = fabs(g[3]) * (fabs(g[7]) * vm + fabs(g[8])) + (fabs(g[4]) * vm + fabs(g[5])) * fabs(g[6]);
    const double sw = fabs(g[6]) * dw + fabs(g[7]) * vm + fabs(g[8]);
    const double b = err - pl->gs.hom.end_err - STEP_ROUND_PX;
    f->len = 0;
    f->len_const = 0;
    if (g[6] == 0.0) {
        f->len_const = epr_rm_hom_span_len(pl, 0, 0, 1, err);
        f->len = 1;
        return;
    }
    if (!(b > 0.0) || !(FAST_REL * sw <= 0.25 * wl)) return;
    f->lx1 = (float)(g[0] * g[7] - g[1] * g[6]);
    f->lx0 = (float)(g[0] * g[8] - g[2] * g[6]);
    f->ly1 = (float)(g[3] * g[7] - g[4] * g[6]);
    f->ly0 = (float)(g[3] * g[8] - g[5] * g[6]);
    f->ex = (float)(FAST_REL * sx);
    f->ey = (float)(FAST_REL * sy);
    f->ew = (float)(FAST_REL * sw);
    f->d2 = (float)(2.0 * fabs(g[6]));
    f->b = (float)b;
    f->tmin = (float)(CANCEL_MIN * STEP_ROUND_PX * STEP_ROUND_PX);
    f->len = 1;
}

/* Rows: y = Y / w at a row's two ends is within ry of the exact value:
 * |Y| <= sy and w >= wl, Y and w within 4 eps of their magnitudes' sums,
 * the quotient and the few operations after it within eps (ym + 2) each
 * (8 eps taken for 5). dy/du = P(v) / w^2, P = (g3 g7 - g4 g6) v + g3 g8 -
 * g5 g6, and w <= 1: |dy/du| >= |P| (sp1, sp0 within es). */
static void reads_setup(const plan_t *pl, double err, double wl, hom_fast *f)
{
    const double *g = pl->gs.hom.g, vm = (double)(pl->p.dst_height - 1), dw = (double)pl->p.dst_width;
    const double sy = fabs(g[3]) * dw + fabs(g[4]) * vm + fabs(g[5]);
    const double sw = fabs(g[6]) * dw + fabs(g[7]) * vm + fabs(g[8]);
    const double ym = sy / wl, ry = READ_EPS8 * (sy + ym * sw) / wl + READ_EPS8 * (ym + 2.0);
    const double s1 = g[3] * g[7] - g[4] * g[6], s0 = g[3] * g[8] - g[5] * g[6];
    const double sp = fabs(g[3]) * (fabs(g[7]) * vm + fabs(g[8])) + (fabs(g[4]) * vm + fabs(g[5])) * fabs(g[6]);
    const double step = (fabs(s0) > fabs(s1 * vm + s0) ? fabs(s0) : fabs(s1 * vm + s0)) / (wl * wl) * 1.01;
    f->reads = 0;
    /* only where no position is clamped: then every pixel is within err
     * of its exact position (the span length's contract) */
    if (!pl->int_spans || !pl->gs.hom.clamp_free || !(FAST_REL * sw <= 0.25 * wl)) return;
    if (pl->p.border == EPR_REMAP_BORDER_CONSTANT && !(step + 2.0 * (err + READ_SLACK) <= STEP_MAX)) return;
    f->ry = (float)ry;
    f->err = (float)(err + READ_SLACK);
    f->e0 = (float)(pl->gs.hom.end_err + STEP_ROUND_PX + READ_SLACK);
    f->sp1 = (float)s1;
    f->sp0 = (float)s0;
    f->es = (float)(FAST_REL * sp);
    f->reads = 1;
}

void epr_rm_hom_fast_setup(plan_t *pl, const double box[4], double err, hom_fast *f)
{
    const double *g = pl->gs.hom.g;
    const double wl = w_least(pl);
    int i;
    f->cols = f->len = f->reads = 0;
    /* nonzero coefficients within 2^-50..2^50: every float product and sum
     * below stays finite, and normal wherever its rounding matters */
    for (i = 0; i < 9; i++) {
        if (g[i] != 0.0 && !(fabs(g[i]) >= G_MIN && fabs(g[i]) <= G_MAX)) return;
        f->g[i] = (float)g[i];
    }
    if (!(wl > 0.0)) return;
    if (pl->p.border == EPR_REMAP_BORDER_CONSTANT) cols_setup(pl, box, f);
    len_setup(pl, err, wl, f);
    reads_setup(pl, err, wl, f);
}

int epr_rm_hom_columns_fast(const plan_t *pl, const hom_fast *f, int v, int *ulo, int *uhi)
{
    const float vf = (float)v, top = (float)(pl->p.dst_width + 1), w1 = (float)(pl->p.dst_width - 1);
    float lol = 0.0f, loh = 0.0f, hil = w1, hih = w1;
    int i, cl, fh;
    if (!f->cols) return 0;
    for (i = 0; i < 4; i++) {
        float bb = f->cb1[i] * vf, r, e;
        bb = bb + f->cb0[i];
        r = -bb / f->ca[i];
        e = f->cm[i] * (fabsf(r) + 1.0f);
        e = e + f->ck[i];
        if (f->ca[i] > 0.0f) {
            if (r - e > lol) lol = r - e;
            if (r + e > loh) loh = r + e;
        } else {
            if (r - e < hil) hil = r - e;
            if (r + e < hih) hih = r + e;
        }
    }
    /* lo in [lol, loh] (>= 0), hi in [hil, hih] (<= dw - 1) */
    lol = clamp_f(lol, 0.0f, top);
    loh = clamp_f(loh, 0.0f, top);
    hil = clamp_f(hil, -2.0f, w1);
    hih = clamp_f(hih, -2.0f, w1);
    cl = ceil_f(lol);
    fh = floor_f(hih);
    if (cl != ceil_f(loh) || fh != floor_f(hil)) return 0;
    if (cl <= fh) { *ulo = cl; *uhi = fh; return 1; }   /* lo <= cl <= fh <= hi */
    if (lol > hih) { *ulo = 1; *uhi = 0; return 1; }    /* lo > hi */
    return 0;
}

/* The root of curv/8 n^2 + q n = b in the form that stays accurate as
 * curv -> 0 */
static float len_root(const hom_fast *f, float curv)
{
    const float q = (float)STEP_ROUND_PX;
    float t = 0.5f * curv, s;
    t = t * f->b;
    t = t + q * q;
    s = sqrtf(t);
    s = s + q;
    return (2.0f * f->b) / s;
}

int epr_rm_hom_span_len_fast(const hom_fast *f, int v, int ua, int ub, int *n)
{
    const float vf = (float)v;
    float x = f->lx1 * vf, y = f->ly1 * vf, c = f->g[7] * vf, wa, wb, wm, kl, kh, wl3, wh3, cl, ch, nl, nh;
    int m;
    if (!f->len) return 0;
    if (f->len_const) { *n = f->len_const; return 1; }
    x = fabsf(x + f->lx0);
    y = fabsf(y + f->ly0);
    c = c + f->g[8];
    wa = f->g[6] * (float)ua;
    wa = wa + c;
    wb = f->g[6] * (float)ub;
    wb = wb + c;
    wm = wa < wb ? wa : wb;
    kl = (x - f->ex > y - f->ey ? x - f->ex : y - f->ey);
    kh = (x + f->ex > y + f->ey ? x + f->ex : y + f->ey);
    kl = kl > 0.0f ? kl * f->d2 : 0.0f;
    kh = kh * f->d2;
    wl3 = wm - f->ew;
    wl3 = wl3 * wl3 * wl3;
    wh3 = wm + f->ew;
    wh3 = wh3 * wh3 * wh3;
    cl = kl / wh3;
    cl = cl * (1.0f - CURV_REL);
    ch = kh / wl3;
    ch = ch * (1.0f + CURV_REL);
    if (!(0.5f * cl * f->b >= f->tmin)) return 0;   /* the double path's cancellation */
    nl = len_root(f, ch) * (1.0f - ROOT_REL);
    nh = len_root(f, cl) * (1.0f + ROOT_REL);
    if (nl >= (float)EPR_REMAP_MAX_SPAN) { *n = EPR_REMAP_MAX_SPAN; return 1; }
    if (nh < 1.0f) { *n = 1; return 1; }
    m = floor_f(nl);
    if (m < 1 || m != floor_f(nh)) return 0;
    *n = m;
    return 1;
}

/* y of output pixel (u, v) in float */
static float y_at(const hom_fast *f, float u, float yv, float wv)
{
    float y = f->g[3] * u, w = f->g[6] * u;
    y = y + yv;
    w = w + wv;
    return y / w;
}

/* Along a row y is monotonic (w > 0) with |dy/du| >= s: its extremes are
 * at the end pixels u_lo (a span's first pixel: within e0 = end_err +
 * 2^-17 of exact) and u_hi (pixel len - 1 of a span of len <= N: within e0,
 * plus (N - 1) 2^-17 of rounded steps, plus the chord's K (N - 1) / 2 with
 * K <= curv <= 8 err / N^2, as the span length's test passed, or N = 1),
 * and every other pixel is >= 1 px from them: at least s past the extreme
 * and within err. So the least row read is decided when the lowest
 * position any pixel may have and the highest the lower end pixel may have
 * fall in one row (likewise the greatest). Constant border: spans wholly
 * outside the source are skipped; neighbouring pixels' rows differ by <= 1
 * (STEP_MAX), so the spans' row ranges are contiguous and the skipping is
 * the clamp of their union. */
int epr_rm_hom_reads_fast(const plan_t *pl, const hom_fast *f, int v, int *yf, int *yl)
{
    const row_info *ri = &pl->rows[v];
    const int sh = pl->p.src_height;
    const float vf = (float)v, n1 = (float)(ri->span - 1), nn = (float)ri->span * (float)ri->span;
    float yv = f->g[4] * vf, wv = f->g[7] * vf, s = f->sp1 * vf, ya, yb, ea = f->e0, eb, lo, hi;
    int l, h;
    if (!f->reads) return 0;
    if (ri->u_lo > ri->u_hi) { *yf = 1; *yl = 0; return 1; }
    yv = yv + f->g[5];
    wv = wv + f->g[8];
    s = fabsf(s + f->sp0) - f->es;
    s = s > 0.0f ? s * (1.0f - READ_W_REL) : 0.0f;
    eb = (float)STEP_ROUND_PX + (4.04f * f->err) / nn;
    eb = ea + n1 * eb;
    ya = y_at(f, (float)ri->u_lo, yv, wv) + BIAS_PX;
    yb = y_at(f, (float)ri->u_hi, yv, wv) + BIAS_PX;
    /* least row: all pixels >= lo, the lower end pixel <= hi */
    lo = ya - ea < yb - eb ? ya - ea : yb - eb;
    hi = (ya < yb ? ya : yb) + s - f->err;
    lo = (lo < hi ? lo : hi) - f->ry;
    hi = (ya + ea < yb + eb ? ya + ea : yb + eb) + f->ry;
    l = floor_f(lo);
    if (l != floor_f(hi)) return 0;
    /* greatest row: all pixels <= hi, the upper end pixel >= lo */
    hi = ya + ea > yb + eb ? ya + ea : yb + eb;
    lo = (ya > yb ? ya : yb) - s + f->err;
    hi = (hi > lo ? hi : lo) + f->ry;
    lo = (ya - ea > yb - eb ? ya - ea : yb - eb) - f->ry;
    h = floor_f(hi);
    if (h != floor_f(lo)) return 0;
    h++;   /* the lower tap's row below */
    if (pl->p.border == EPR_REMAP_BORDER_REPLICATE) {
        *yf = l < 0 ? 0 : l >= sh ? sh - 1 : l;
        *yl = h < 0 ? 0 : h >= sh ? sh - 1 : h;
        return 1;
    }
    if (h < 0 || l > sh - 1) { *yf = 1; *yl = 0; return 1; }
    *yf = l < 0 ? 0 : l;
    *yl = h > sh - 1 ? sh - 1 : h;
    return 1;
}
