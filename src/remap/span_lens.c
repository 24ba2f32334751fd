/* The lens coordinate generator: output pixel -> ray (K_new^-1) -> rotation
 * (R^T) -> lens model -> source pixel (K_src), for maps that are not
 * homographies (undistortion, calibrated rectification with distortion).
 *
 * Run time, per output row: knots every K pixels (K per row, from the plan)
 * and at each interval's midpoint, a quadratic through the three, stepped
 * per pixel in 2^-32 px integers by exact second differences (lens_run:
 * the lens sampler, sample_lens.c, adds twice per coordinate per pixel;
 * the generator's spans are those positions one pixel at a time). Knots in
 * single precision (Brown/rational) or double. Error of a pixel, bounded
 * at plan time per row (row_meets, K the largest that meets max_error_px):
 *   the quadratic's interpolation error e_q, measured at the extremes of
 *   the cubic remainder t (t - h)(t - 2h) (t = h (1 -+ 1/sqrt 3), h = L / 2)
 *   in every interval of the row and counted 5/4 times (the remainder is
 *   not exactly cubic);
 *   + the knots' own error (float rounding), measured at every knot
 *   against the double position, times (5/4 + 1) 5/4 (the quadratic's
 *   Lebesgue constant, and its share in the measured e_q);
 *   + rounding to 16.16 (2^-17), of the double arithmetic and the 2^-32 px
 *   differences over <= 128 steps (2^-19).
 * tests/test_remap.c checks the bound on every pixel of many seeded random
 * lenses and rotations against a double-precision reference.
 * Deterministic: IEEE float and double without contraction and the lens
 * kernels' own atan (no libm transcendental): the same integers on every
 * target. */
#include "remap_internal.h"
#include "kernel/lens.h"
#include "kernel/mat3.h"
#include <math.h>
#include <stdlib.h>

#define FIX16_ONE 65536.0
/* 16.16 rounding of a position (2^-17), and of the double arithmetic and
 * the 2^-32 px differences over <= 128 steps (2^-19). */
#define FIX_ERR_PX (0x1p-17 + 0x1p-19)
#define QUAD_SAFETY 1.25
#define LEBESGUE 1.25            /* of the quadratic through t = 0, L/2, L on [0, L] */
#define Z_MIN_REL 1e-9           /* least ray z over the output, relative to |ray| */
#define R_SLACK 1e-9             /* relative slack on the output's largest radius */
/* Knots this far inside the clamp box keep the interval's positions inside it. */
#define KNOT_MARGIN 64.0
#define TAP_MARGIN 2.0
#define KNOTS_FIRST 128
static const int KNOTS[] = {KNOTS_FIRST, 112, 96, 80, 64, 56, 48, 40, 32, 28, 24, 20, 16, 14, 12, 10, 8, 6, 4, 2};
#define N_KNOTS ((int)(sizeof KNOTS / sizeof KNOTS[0]))
typedef char knot_max_check[KNOTS_FIRST <= EPR_RM_LENS_KNOT_MAX ? 1 : -1];

static double clampd(double a, double lo, double hi) { return a < lo ? lo : a > hi ? hi : a; }

/* floor(a * 65536 + 0.5) for |a| < 2^15. */
static int32_t to_fix16(double a)
{
    double t = a * FIX16_ONE + 0.5;
    int32_t i = (int32_t)t;
    return (double)i > t ? i - 1 : i;
}

/* Exact source position (plane pixels) of output point (u, v). */
static void lens_eval(const lens_gen *g, double u, double v, double *x, double *y)
{
    const double *M = g->M, *P = g->P;
    double rx = M[0] * u + M[1] * v + M[2], ry = M[3] * u + M[4] * v + M[5];
    double rz = M[6] * u + M[7] * v + M[8], iz = 1.0 / rz, xd, yd;
    epr_k_lens_distort(g->model, g->k, rx * iz, ry * iz, &xd, &yd, NULL);
    *x = P[0] * xd + P[1] * yd + P[2];
    *y = P[3] * xd + P[4] * yd + P[5];
}

/* The same in single precision (Brown/rational: has_f), the knots of rows
 * with a positive knot: on an FPU without double (Cortex-M4F) about 50
 * times cheaper than soft double. IEEE float without contraction: the same
 * bits on every target. Its error at each knot is measured at plan time
 * (row_meets) and enters the row's bound. */
static void lens_eval_f(const lens_gen *g, double u, double v, double *x, double *y)
{
    const float *M = g->Mf, *P = g->Pf, uf = (float)u, vf = (float)v;
    float rx = M[0] * uf + M[1] * vf + M[2], ry = M[3] * uf + M[4] * vf + M[5];
    float rz = M[6] * uf + M[7] * vf + M[8], iz = 1.0f / rz, xd, yd;
    epr_k_lens_distort_f(g->kf, rx * iz, ry * iz, &xd, &yd);
    *x = (double)(P[0] * xd + P[1] * yd + P[2]);
    *y = (double)(P[3] * xd + P[4] * yd + P[5]);
}

/* A knot: single precision or (dbl) double. */
static void knot_eval(const lens_gen *g, int dbl, double u, double v, double *x, double *y)
{
    if (dbl) lens_eval(g, u, v, x, y);
    else lens_eval_f(g, u, v, x, y);
}

/* One knot interval [a, a + L] of a row: q(t) = p0 + t (b + t c) per axis
 * through the exact positions at t = 0, L/2, L; inside: every knot well
 * inside the clamp box. */
typedef struct lens_iv {
    double p0[2], pm[2], p1[2], b[2], c[2];
    int a, L, inside;
} lens_iv;

/* p0 (may be NULL): the exact position at a, already known (the end of
 * the interval before: one evaluation fewer, the same value). */
static void iv_init(const plan_t *pl, int dbl, double v, int a, int L, const double *p0, lens_iv *iv)
{
    const lens_gen *g = &pl->gs.lens;
    const double lo = -(double)(SAFE - 1) + KNOT_MARGIN;
    const double hix = (double)(pl->p.src_width - 2 + SAFE) - KNOT_MARGIN;
    const double hiy = (double)(pl->p.src_height - 2 + SAFE) - KNOT_MARGIN;
    double pm[2], il = 1.0 / (double)L;
    int i;
    if (p0) {
        iv->p0[0] = p0[0];
        iv->p0[1] = p0[1];
    } else {
        knot_eval(g, dbl, (double)a, v, &iv->p0[0], &iv->p0[1]);
    }
    iv->a = a;
    iv->L = L;
    knot_eval(g, dbl, (double)a + 0.5 * (double)L, v, &pm[0], &pm[1]);
    knot_eval(g, dbl, (double)(a + L), v, &iv->p1[0], &iv->p1[1]);
    iv->pm[0] = pm[0];
    iv->pm[1] = pm[1];
    iv->inside = 1;
    for (i = 0; i < 2; i++) {
        const double hi = i ? hiy : hix;
        iv->b[i] = (4.0 * pm[i] - 3.0 * iv->p0[i] - iv->p1[i]) * il;
        iv->c[i] = 2.0 * (iv->p0[i] + iv->p1[i] - 2.0 * pm[i]) * il * il;
        if (!(iv->p0[i] > lo && iv->p0[i] < hi && pm[i] > lo && pm[i] < hi && iv->p1[i] > lo && iv->p1[i] < hi))
            iv->inside = 0;
    }
}

/* Sets up the generator from a lens map (see epr_rm_lens_init). */
static void lens_setup(plan_t *pl, const epr_rm_lens_map *m)
{
    lens_gen *g = &pl->gs.lens;
    double Kni[9], Rt[9], A[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, t[9];
    const double *Ks = m->K_src->m;
    double ai0 = 1.0, ai1 = 0.0, ai2 = 1.0, ai3 = 0.0;
    int i;
    if (pl->pa_set) {
        A[0] = pl->pa[0]; A[2] = pl->pa[1]; A[4] = pl->pa[2]; A[5] = pl->pa[3];
        ai0 = 1.0 / pl->pa[0]; ai1 = -pl->pa[1] / pl->pa[0];
        ai2 = 1.0 / pl->pa[2]; ai3 = -pl->pa[3] / pl->pa[2];
    }
    (void)epr_k_m3_inv_upper(m->K_new->m, Kni);
    epr_k_m3_transpose(m->R->m, Rt);
    epr_k_m3_mul(Kni, A, t);
    epr_k_m3_mul(Rt, t, g->M);
    /* source plane = A^-1 K_src (xd, yd, 1) */
    g->P[0] = ai0 * Ks[0]; g->P[1] = ai0 * Ks[1]; g->P[2] = ai0 * Ks[2] + ai1;
    g->P[3] = 0.0;         g->P[4] = ai2 * Ks[4]; g->P[5] = ai2 * Ks[5] + ai3;
    g->model = (int)m->lens->model;
    for (i = 0; i < 8; i++) g->k[i] = m->lens->k[i];
    for (i = 0; i < 9; i++) g->Mf[i] = (float)g->M[i];
    for (i = 0; i < 6; i++) g->Pf[i] = (float)g->P[i];
    for (i = 0; i < 8; i++) g->kf[i] = (float)g->k[i];
    g->has_f = g->model != EPR_K_LENS_FISHEYE;   /* its atan is double only */
}

epr_status epr_rm_lens_init(plan_t *pl, const epr_rm_lens_map *m)
{
    const double cu[4] = {0.0, (double)pl->p.dst_width, 0.0, (double)pl->p.dst_width};
    const double cv[4] = {0.0, 0.0, (double)(pl->p.dst_height - 1), (double)(pl->p.dst_height - 1)};
    double rmax = 0.0;
    int i;
    lens_setup(pl, m);
    /* z is linear over the output, so positive at the corners means
     * positive everywhere; the rays' normalised image of the rectangle is
     * then convex, its largest radius at a corner. */
    for (i = 0; i < 4; i++) {
        double r[3], in[3] = {cu[i], cv[i], 1.0}, rr;
        epr_k_m3_apply(pl->gs.lens.M, in, r);
        if (!(r[2] > Z_MIN_REL * epr_k_v3_len(r))) return EPR_ERR_W_SIGN;
        rr = sqrt(r[0] * r[0] + r[1] * r[1]) / r[2];
        if (rr > rmax) rmax = rr;
    }
    rmax *= 1.0 + R_SLACK;
    if (!(rmax <= m->lens->r_valid)) return EPR_ERR_LENS_FOLD;
    if (epr_lens_check_radius(m->lens, rmax) != EPR_OK) return EPR_ERR_LENS_FOLD;
    pl->gen = GEN_LENS;
    pl->int_spans = 0;
    return EPR_OK;
}

/* Columns of row v whose exact position lies in the box: the hull of the
 * pixels inside (a curved row can enter and leave the box anywhere), a
 * superset of the contract's interval. Its ends are the first pixel inside
 * from the left and from the right, so the pixels between them need no
 * evaluation. */
static int lens_in_box(const plan_t *pl, int u, int vi, const double box[4])
{
    double x, y;
    lens_eval(&pl->gs.lens, (double)u, (double)vi, &x, &y);
    return x >= box[0] && x <= box[1] && y >= box[2] && y <= box[3];
}

void epr_rm_lens_columns(const plan_t *pl, int vi, const double box[4], int *ulo, int *uhi)
{
    int a = 0, b = pl->p.dst_width - 1;
    while (a <= b && !lens_in_box(pl, a, vi, box)) a++;
    while (b > a && !lens_in_box(pl, b, vi, box)) b--;
    *ulo = a <= b ? a : 1;
    *uhi = a <= b ? b : 0;
}

/* Largest distance of a knot's value from the exact position. */
static double node_err(const plan_t *pl, double u, double v, const double *q)
{
    double x, y;
    lens_eval(&pl->gs.lens, u, v, &x, &y);
    return fmax(fabs(q[0] - x), fabs(q[1] - y));
}

/* The error bound of row v, columns [ua, ub), knot spacing K, knots single
 * precision or (dbl) double: over the intervals the sampler steps (inside),
 * the quadratic through the knots measured against the exact positions
 * (eq, counted QUAD_SAFETY times), plus the knots' own error en (the
 * quadratic through knots off by at most en is off by at most 5/4 en on
 * the interval, its Lebesgue constant; counted again for the measurement's
 * share), plus the fixed-point rounding. Whether it meets err: the bound
 * only grows interval by interval, so the first interval that takes it
 * past err decides (the rest are not measured). */
static double bound_of(double eq, double en)
{
    return QUAD_SAFETY * eq + (QUAD_SAFETY + 1.0) * LEBESGUE * en + FIX_ERR_PX;
}

static int row_meets(const plan_t *pl, int vi, int ua, int ub, int K, int dbl, double err)
{
    const double v = (double)vi, s3 = 1.0 / sqrt(3.0);
    double eq = 0.0, en = 0.0;
    int a, prev_in = 0;
    lens_iv iv;
    for (a = ua; a < ub; a += K) {
        int L = ub - a < K ? ub - a : K, j, i;
        iv_init(pl, dbl, v, a, L, a > ua ? iv.p1 : NULL, &iv);
        if (!iv.inside) {
            prev_in = 0;
            continue;   /* single exact pixels there */
        }
        if (!dbl) {
            /* the knot at a is the interval before's p1, measured there */
            if (!prev_in) en = fmax(en, node_err(pl, (double)a, v, iv.p0));
            en = fmax(en, node_err(pl, (double)a + 0.5 * (double)L, v, iv.pm));
            en = fmax(en, node_err(pl, (double)(a + L), v, iv.p1));
        }
        prev_in = 1;
        for (j = 0; j < 2; j++) {
            double t = 0.5 * L * (1.0 + (j ? s3 : -s3)), p[2], q;
            lens_eval(&pl->gs.lens, (double)a + t, v, &p[0], &p[1]);
            for (i = 0; i < 2; i++) {
                q = iv.p0[i] + t * (iv.b[i] + t * iv.c[i]);
                if (fabs(q - p[i]) > eq) eq = fabs(q - p[i]);
            }
        }
        if (!(bound_of(eq, en) <= err)) return 0;
    }
    return bound_of(eq, en) <= err;
}

/* Index into KNOTS of a spacing that meets err for row v (knots single or
 * double), or -1: none, not even the last (2: every pixel a knot or a
 * midpoint). Rows change slowly, so the search starts at the row above's
 * spacing and moves to larger ones while they pass, else to smaller ones
 * until one passes. */
static int knot_search(plan_t *pl, int vi, int ua, int ub, double err, int dbl)
{
    int i = 0, prev = vi > 0 ? abs(pl->rows[vi - 1].knot) : 0;
    while (prev > 0 && i < N_KNOTS - 1 && KNOTS[i] > prev) i++;
    if (row_meets(pl, vi, ua, ub, KNOTS[i], dbl, err)) {
        while (i > 0 && row_meets(pl, vi, ua, ub, KNOTS[i - 1], dbl, err)) i--;
        return i;
    }
    for (i++; i < N_KNOTS; i++)
        if (row_meets(pl, vi, ua, ub, KNOTS[i], dbl, err)) return i;
    return -1;
}

/* Plan time: rows[v].knot, the knot spacing of row v, positive for single
 * precision knots where they meet the bound, else negative (double; the
 * last spacing, 2, is exact). Spans are single pixels (returns 1): the
 * samplers step the quadratic per pixel (epr_rm_lens_run). */
int epr_rm_lens_span_len(plan_t *pl, int vi, int ua, int ub, double err)
{
    int i = pl->gs.lens.has_f ? knot_search(pl, vi, ua, ub, err, 0) : -1;
    if (i >= 0) {
        pl->rows[vi].knot = (int16_t)KNOTS[i];
    } else {
        i = knot_search(pl, vi, ua, ub, err, 1);
        pl->rows[vi].knot = (int16_t)-KNOTS[i < 0 ? N_KNOTS - 1 : i];
    }
    return 1;
}

static int64_t to_fix32(double a) { return (int64_t)floor(a * 4294967296.0 + 0.5); }

/* The knot interval of row v that holds column u (contract in
 * remap_internal.h). The quadratic in integers: X_t = x + t d + t (t - 1)
 * / 2 dd exactly, so stepping X += d, d += dd gives the same integers as
 * the closed form, wherever a caller starts. */
void epr_rm_lens_run(const plan_t *pl, int vi, int u, int chain, lens_run *r)
{
    const row_info *ri = &pl->rows[vi];
    const int K = abs(ri->knot), dbl = ri->knot < 0, a = ri->u_lo + (u - ri->u_lo) / K * K;
    const int L = ri->u_hi + 1 - a < K ? ri->u_hi + 1 - a : K;
    lens_iv iv;
    int i;
    iv_init(pl, dbl, (double)vi, a, L, chain && r->a + r->L == a ? r->p1 : NULL, &iv);
    r->a = a;
    r->L = L;
    r->quad = iv.inside;
    for (i = 0; i < 2; i++) {
        r->p1[i] = iv.p1[i];
        /* + SAFE px, + 2^-17 px: X >> 16 is 16.16 rounded to nearest; + BIAS_ROUND */
        r->x[i] = to_fix32(iv.p0[i] + (double)SAFE) + ((int64_t)BIAS_ROUND << 16) + ((int64_t)1 << 15);
        r->d[i] = to_fix32(iv.b[i] + iv.c[i]);
        r->dd[i] = to_fix32(2.0 * iv.c[i]);
    }
}

/* Pixel t of run r as a one-pixel span (biased 16.16, interior set): the
 * quadratic's position, or (no quadratic: near or beyond the clamp box)
 * the exact one, clamped. */
void epr_rm_lens_px(const plan_t *pl, int vi, const lens_run *r, int t, span *s)
{
    s->u0 = r->a + t;
    s->n = 1;
    s->dx = 0;
    s->dy = 0;
    if (r->quad) {
        s->x = lens_run_at(r, 0, t);
        s->y = lens_run_at(r, 1, t);
    } else {
        const double lo = -(double)(SAFE - 1);
        const double hix = (double)(pl->p.src_width - 1 + SAFE - 1), hiy = (double)(pl->p.src_height - 1 + SAFE - 1);
        double x, y;
        lens_eval(&pl->gs.lens, (double)(r->a + t), (double)vi, &x, &y);
        s->x = to_fix16(clampd(x, lo, hix)) + BIAS16;
        s->y = to_fix16(clampd(y, lo, hiy)) + BIAS16;
    }
    span_set_interior(pl, s);
}

/* Plan time: the source rows the sampler reads, without walking a quad
 * run pixel by pixel. span_rows's row of pixel t of run r: */
static int32_t run_row(const lens_run *r, int t) { return ((lens_run_at(r, 1, t) >> 8) >> 8) - SAFE; }

/* Pixels t0 .. t0 + n - 1 of a run whose rows do not decrease with k, the
 * pixel t0 + k (rev: t0 + n - 1 - k). */
typedef struct run_piece {
    const lens_run *r;
    int t0, n, rev;
} run_piece;

static int32_t piece_at(const run_piece *p, int k) { return run_row(p->r, p->rev ? p->t0 + p->n - 1 - k : p->t0 + k); }

/* The least row >= lo and the greatest <= hi of a piece into *mn, *mx
 * (each kept if it lies in [lo, hi]), by bisection: the rows are monotone. */
static void piece_reads(const run_piece *p, int32_t lo, int32_t hi, int32_t *mn, int32_t *mx)
{
    int a = 0, b = p->n;
    while (a < b) {   /* first k with row >= lo */
        int m = a + (b - a) / 2;
        if (piece_at(p, m) >= lo) b = m;
        else a = m + 1;
    }
    if (a < p->n && piece_at(p, a) <= hi && piece_at(p, a) < *mn) *mn = piece_at(p, a);
    a = -1;
    b = p->n - 1;
    while (a < b) {   /* last k with row <= hi */
        int m = b - (b - a) / 2;
        if (piece_at(p, m) <= hi) a = m;
        else b = m - 1;
    }
    if (a >= 0 && piece_at(p, a) >= lo && piece_at(p, a) > *mx) *mx = piece_at(p, a);
}

/* A quad run from pixel t0: X_t + 1 - X_t = d + t dd is monotone in t, so
 * X_t (and its row) is monotone on either side of the first t where that
 * difference turns (>= 0 for dd >= 0, < 0 otherwise; t = L - 1 if none). */
static void quad_reads(const lens_run *r, int t0, int32_t lo, int32_t hi, int32_t *mn, int32_t *mx)
{
    const int t1 = r->L - 1, up = r->dd[1] >= 0;
    int a = t0, b = t1;
    run_piece p;
    while (a < b) {
        int m = a + (b - a) / 2;
        int64_t df = r->d[1] + (int64_t)m * r->dd[1];
        if (up ? df >= 0 : df < 0) b = m;
        else a = m + 1;
    }
    p.r = r;
    p.t0 = t0;
    p.n = a - t0 + 1;
    p.rev = up;   /* before the turn: falling when up */
    piece_reads(&p, lo, hi, mn, mx);
    p.t0 = a;
    p.n = t1 - a + 1;
    p.rev = !up;
    piece_reads(&p, lo, hi, mn, mx);
}

void epr_rm_lens_reads(const plan_t *pl, int vi, int32_t lo, int32_t hi, int32_t *mn, int32_t *mx)
{
    const row_info *ri = &pl->rows[vi];
    int u = ri->u_lo, chain = 0, t;
    lens_run r;
    *mn = INT32_MAX;
    *mx = INT32_MIN;
    while (u <= ri->u_hi) {
        epr_rm_lens_run(pl, vi, u, chain, &r);
        chain = 1;
        if (r.quad) {
            quad_reads(&r, u - r.a, lo, hi, mn, mx);
        } else {
            for (t = u - r.a; t < r.L; t++) {   /* exact pixels: as the spans give them */
                span s;
                int32_t ya, yb;
                epr_rm_lens_px(pl, vi, &r, t, &s);
                span_rows(&s, &ya, &yb);
                if (ya >= lo && ya <= hi && ya < *mn) *mn = ya;
                if (ya >= lo && ya <= hi && ya > *mx) *mx = ya;
            }
        }
        u = r.a + r.L;
    }
}

/* Spans (contract: gen_spans in remap_internal.h): one per pixel, the
 * positions the lens sampler (sample_lens.c) steps to. */
int epr_rm_lens_spans(const plan_t *pl, int vi, int *u, span *out)
{
    const row_info *ri = &pl->rows[vi];
    int k = 0, uu = *u, chain = 0, t;
    lens_run r;
    while (k < SPAN_CHUNK && uu <= ri->u_hi) {
        epr_rm_lens_run(pl, vi, uu, chain, &r);
        chain = 1;
        for (t = uu - r.a; t < r.L && k < SPAN_CHUNK; t++) epr_rm_lens_px(pl, vi, &r, t, &out[k++]);
        uu = r.a + t;
    }
    *u = uu;
    return k;
}
