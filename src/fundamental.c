/* Fundamental matrix: normalised 8-point (streaming Givens QR or normal
 * matrix, then a 9x9 Jacobi SVD), 7-point minimal solver, MSAC with local
 * optimisation and a DEGENSAC plane check, Sampson LM refinement.
 *
 * Memory never grows with n: point sets are described by a selection
 * (mask, or "inlier of a reference F") that is re-evaluated on every pass
 * instead of being stored. Internally every estimate lives in Hartley-
 * normalised coordinates (x_n = s (x - c)); the Sampson distance is still
 * measured in pixels through the per-image scales (see sampson2). */
#include <math.h>
#include <float.h>
#include <limits.h>
#include "epirect/fundamental.h"
#include "epirect/svd.h"
#include "kernel/chol.h"
#include "kernel/const.h"
#include "kernel/givens.h"
#include "kernel/homography.h"
#include "kernel/lm.h"
#include "kernel/mat3.h"
#include "kernel/prng.h"
#include "kernel/rotation.h"
#include "kernel/sampson.h"

#define SQRT2 1.4142135623730951

/* Rank and degeneracy tolerances (relative unless said otherwise). */
/* det/tr^2 of a point set's scatter (~ lambda_min/lambda_max) at or below:
 * a 1e-6 relative thickness, the points lie on a line. */
static const double k_line_rel = 1e-12;
/* s_8 / s_1 of the epipolar rows at or below: a second (near-)null vector,
 * the rows do not fix the model (F or a homography). */
static const double k_null2_rel = 1e-10;
/* The same through the normal equations' eigenvalues (squared singular
 * values, half the digits lost in forming A^T A). */
static const double k_null2_eig_rel = 1e-15;
/* A pivot of the 7x9 elimination at or below this part of the first: rank < 7. */
static const double k_pivot_rel = 1e-10;
/* Angles sampled over [0, pi) for the 7-point pencil's basis (15 degrees). */
static const int k_pencil_steps = 12;
/* Largest |det G2| over the samples at or below: det vanishes on the pencil. */
static const double k_pencil_det_min = 1e-12;
/* s_2 / s_1 of F at or below: rank 1, no epipoles. */
static const double k_rank2_rel = 1e-10;
/* |e_3| at or below (e unit): the epipole is at infinity. */
static const double k_epipole_inf = 1e-12;

static int match_finite(const epr_match *m)
{
    return isfinite(m->x0) && isfinite(m->y0) && isfinite(m->x1) && isfinite(m->y1);
}

/* Unit Frobenius norm, largest-magnitude entry made positive (a fixed sign
 * makes results comparable across runs and platforms). 0 if F is zero. */
static int unit_sign(double *F)
{
    double nn = epr_k_norm_n(F, 9), big = 0.0;
    int i, ib = 0;
    if (!(nn > 0.0) || !isfinite(nn)) return 0;
    for (i = 0; i < 9; i++) {
        F[i] /= nn;
        if (fabs(F[i]) > big) { big = fabs(F[i]); ib = i; }
    }
    if (F[ib] < 0.0) for (i = 0; i < 9; i++) F[i] = -F[i];
    return 1;
}

/* 3x3 SVD: a = U diag(s) V^T (U returned in u, may alias a). */
static epr_status svd3(const double *a, double *u, double *s, double *v)
{
    double t[9];
    int i;
    for (i = 0; i < 9; i++) t[i] = a[i];
    {
        epr_status st = epr_svd_jacobi(t, 3, 3, s, v, 0, NULL);
        if (EPR_FAILED(st)) return st;
    }
    for (i = 0; i < 9; i++) u[i] = t[i];
    return EPR_OK;
}

/* Nearest rank-2 matrix (Frobenius), the smallest singular value zeroed. */
static epr_status rank2(double *f)
{
    double u[9], s[3], v[9];
    int r, c;
    epr_status st = svd3(f, u, s, v);
    if (EPR_FAILED(st)) return st;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            f[3 * r + c] = u[3 * r] * s[0] * v[3 * c] + u[3 * r + 1] * s[1] * v[3 * c + 1];
    return EPR_OK;
}

/* Equilibration passes at most (each halves the rows' and columns' spread
 * in binary exponent: 64 cover any double). */
static const int k_balance_passes = 64;

/* Scale line i of g (row: stride 3, step 1; column: stride 1, step 3) by
 * 2^-(e/2), e the binary exponent of its largest entry (zero lines are
 * left), adding the shifts to d. Returns 1 when a line was scaled. */
static int balance_lines(double *g, int stride, int step, int *d)
{
    int i, j, e, moved = 0;
    for (i = 0; i < 3; i++) {
        double mx = 0.0;
        for (j = 0; j < 3; j++) mx = fmax(mx, fabs(g[stride * i + step * j]));
        if (mx == 0.0) continue;
        (void)frexp(mx, &e);
        if (e / 2 == 0) continue;
        for (j = 0; j < 3; j++) g[stride * i + step * j] = ldexp(g[stride * i + step * j], -(e / 2));
        d[i] -= e / 2;
        moved = 1;
    }
    return moved;
}

/* g <- diag(2^d1) g diag(2^d0) with every row and column's largest entry
 * near 1 (Ruiz's equilibration, exact in powers of two). */
static void balance(double *g, int *d0, int *d1)
{
    int i, pass;
    for (i = 0; i < 3; i++) d0[i] = d1[i] = 0;
    for (pass = 0; pass < k_balance_passes; pass++) {
        int moved = balance_lines(g, 3, 1, d1);
        if (!(balance_lines(g, 1, 3, d0) | moved)) break;
    }
}

/* x_i *= 2^d_i for a nonzero x, times a common power of two that puts
 * the largest in [0.5, 1): nothing overflows, and only parts below 2^-1074
 * of it underflow. */
static void unbalance(double *x, const int *d)
{
    int i, e, top = INT_MIN;
    for (i = 0; i < 3; i++) {
        if (x[i] == 0.0) continue;
        (void)frexp(x[i], &e);
        if (e + d[i] > top) top = e + d[i];
    }
    for (i = 0; i < 3; i++) x[i] = ldexp(x[i], d[i] - top);
}

/* Null vectors of F (any scale) when it has rank 2, a (F a = 0) and
 * b (F^T b = 0), not normalised: sigma_2 > k_rank2_rel sigma_1 of F, or
 * of F equilibrated (balance) when F does not pass. A relative test on the
 * pixel F alone depends on where the points lie: translating exact
 * scenes by 1e5 px takes sigma_2 / sigma_1 below 1e-12, scaling by 10
 * to 1e-8; the translation and the scale only grade F's rows and
 * columns, which the equilibration undoes, while the power-of-two scaling
 * keeps an F of rank 1 exactly rank 1. The one rank test of
 * epr_fundamental_epipoles and of the fits' outputs, so they agree.
 * EPR_ERR_RANK when neither passes. */
static epr_status null_vectors(const double *F, double *a, double *b)
{
    double f[9], u[9], s[3], v[9];
    int i, d0[3], d1[3];
    epr_status st;
    for (i = 0; i < 9; i++) f[i] = F[i];
    if (!unit_sign(f)) return EPR_ERR_RANK;
    st = svd3(f, u, s, v);
    if (EPR_FAILED(st)) return st;
    if (s[1] > k_rank2_rel * s[0]) {
        for (i = 0; i < 3; i++) { a[i] = v[3 * i + 2]; b[i] = u[3 * i + 2]; }
        return EPR_OK;
    }
    balance(f, d0, d1);   /* f is not needed unbalanced any more */
    st = svd3(f, u, s, v);
    if (EPR_FAILED(st)) return st;
    if (!(s[1] > k_rank2_rel * s[0])) return EPR_ERR_RANK;
    /* F ~ diag(2^-d1) f diag(2^-d0): F (2^d0 a) = 0, F^T (2^d1 b) = 0
     * (a and b are unit vectors of the SVD, so nonzero). */
    for (i = 0; i < 3; i++) { a[i] = v[3 * i + 2]; b[i] = u[3 * i + 2]; }
    unbalance(a, d0);
    unbalance(b, d1);
    return EPR_OK;
}

/* 1 when a fit has rank < 2: its normalised fn (points O(1), so the test
 * means the same at any pixel origin and scale) has sigma_2 <=
 * k_rank2_rel sigma_1, or its pixel f has no epipoles by null_vectors
 * (never true of an exact fit so far: a guard that keeps the two in
 * agreement). Matches at a few distinct points (duplicates) can make a
 * fit of rank 1, whose Sampson distances are ratios of rounding-sized
 * terms; a degenerate fit, not a result (fuzz findings: sigma_2 = 1e-16
 * returned OK by the 8-point and RANSAC). */
static int rank_below_2(const double *fn, const double *f)
{
    double u[9], s[3], v[9], a[3], b[3];
    if (EPR_FAILED(svd3(fn, u, s, v)) || !(s[1] > k_rank2_rel * s[0])) return 1;
    return EPR_FAILED(null_vectors(f, a, b));
}

/* sigma_3 / sigma_1 at or below: rank 2 to rounding (the library's own
 * outputs are near 1e-17). */
static const double k_rank2_round = 1e-12;

/* LM step cap of epr_fundamental_refine when the caller passes 0. */
static const int k_refine_default_iters = 50;

/* ------------------------------------------------------------------ */
/* normalisation                                                         */

typedef struct xform { double s, cx, cy; } xform;           /* x_n = s (x - c) */
typedef struct norm_pair { xform t0, t1; } norm_pair;

static void xform_mat(const xform *t, double *T)
{
    T[0] = t->s; T[1] = 0.0;  T[2] = -t->s * t->cx;
    T[3] = 0.0;  T[4] = t->s; T[5] = -t->s * t->cy;
    T[6] = 0.0;  T[7] = 0.0;  T[8] = 1.0;
}

static void xform_inv_mat(const xform *t, double *T)
{
    T[0] = 1.0 / t->s; T[1] = 0.0;        T[2] = t->cx;
    T[3] = 0.0;        T[4] = 1.0 / t->s; T[5] = t->cy;
    T[6] = 0.0;        T[7] = 0.0;        T[8] = 1.0;
}

static void to_norm(const norm_pair *N, const epr_match *m, double *p)
{
    p[0] = N->t0.s * (m->x0 - N->t0.cx);
    p[1] = N->t0.s * (m->y0 - N->t0.cy);
    p[2] = N->t1.s * (m->x1 - N->t1.cx);
    p[3] = N->t1.s * (m->y1 - N->t1.cy);
}

/* o = A1^T F A0: F carried between two frames by their point transforms. */
static void frame_change(const double *A1, const double *F, const double *A0, double *o)
{
    double A1t[9];
    epr_k_m3_transpose(A1, A1t);
    epr_k_m3_mul(A1t, F, o);
    epr_k_m3_mul(o, A0, o);
}

/* pixel F = T1^T Fn T0 */
static void denormalise(const norm_pair *N, const double *Fn, double *F)
{
    double T0[9], T1[9];
    xform_mat(&N->t0, T0);
    xform_mat(&N->t1, T1);
    frame_change(T1, Fn, T0, F);
}

/* Fn = T1^-T F T0^-1 */
static void normalise_F(const norm_pair *N, const double *F, double *Fn)
{
    double A0[9], A1[9];
    xform_inv_mat(&N->t0, A0);
    xform_inv_mat(&N->t1, A1);
    frame_change(A1, F, A0, Fn);
}

/* The Sampson terms (kernel/sampson.h) of the normalised match p =
 * (x0, y0, x1, y1) under a 3x3 F (or its derivative: they are linear in F). */
static inline epr_k_epi epi_terms_of(const double *F, const double *p)
{
    return epr_k_epi_terms(F, p[0], p[1], p[2], p[3]);
}

/* Squared Sampson distance in pixels of the normalised match p under Fn.
 * Numerator x1n^T Fn x0n equals the pixel one; the pixel gradient terms are
 * the normalised ones times the other image's scale (w1 = s1^2 multiplies
 * the (Fn x0n) terms, w0 = s0^2 the (Fn^T x1n) terms). */
static double sampson2(const double *F, const double *p, double w0, double w1)
{
    epr_k_epi t = epi_terms_of(F, p);
    return epr_k_sampson2(t.e, epr_k_epi_den_w(&t, w0, w1));
}

/* The same for an inlier test: +Inf for a match on both epipoles
 * (kernel/sampson.h: never an inlier, as sel_take). */
static double sampson2_inl(const double *F, const double *p, double w0, double w1)
{
    epr_k_epi t = epi_terms_of(F, p);
    return epr_k_sampson2_inl(t.e, epr_k_epi_den_w(&t, w0, w1));
}

/* Selection of a point set without storing it: mask, and/or "Sampson
 * distance under Fref below thr"; optionally rows weighted by 1/den(Fref)
 * (the Sampson reweighting of the linear fit). */
struct lev;
typedef struct sel {
    const unsigned char *mask;
    const double *Fref;     /* normalised frame of the fit, or NULL */
    double thr2;
    int weighted;
    const struct lev *lev;  /* with Fref: leave-one-out test (see lev_take) */
} sel;

static int lev_take(const struct lev *L, const double *p, double w0, double w1, double thr2);

static inline int sel_take(const sel *S, const norm_pair *N, const epr_match *m, size_t i,
                    double *p, double *w)
{
    double w0 = N->t0.s * N->t0.s, w1 = N->t1.s * N->t1.s;
    if (S->mask && !S->mask[i]) return 0;
    to_norm(N, &m[i], p);
    *w = 1.0;
    if (S->Fref) {
        epr_k_epi t = epi_terms_of(S->Fref, p);
        double den = epr_k_epi_den_w(&t, w0, w1);
        if (!(den > 0.0) || !(t.e * t.e < S->thr2 * den)) return 0;
        /* Weight in normalised units so rows stay O(1). */
        if (S->weighted) *w = (w0 + w1) / den;
        if (S->lev && !lev_take(S->lev, p, w0, w1, S->thr2)) return 0;
    }
    return 1;
}

/* Hartley normalisation of the masked subset (two passes: Welford mean and
 * scatter, then mean distance). Also rejects coincident/collinear sets. */
static epr_status hartley(const epr_match *m, size_t n, const unsigned char *mask,
                          norm_pair *N, size_t *count)
{
    double mx[2] = {0, 0}, my[2] = {0, 0}, sxx[2] = {0, 0}, syy[2] = {0, 0}, sxy[2] = {0, 0};
    double md[2] = {0, 0};
    size_t i, k = 0;
    int im;
    for (i = 0; i < n; i++) {
        double x[2], y[2];
        if (mask && !mask[i]) continue;
        x[0] = m[i].x0; y[0] = m[i].y0; x[1] = m[i].x1; y[1] = m[i].y1;
        k++;
        for (im = 0; im < 2; im++) {
            double dx = x[im] - mx[im], dy = y[im] - my[im];
            mx[im] += dx / (double)k;
            my[im] += dy / (double)k;
            sxx[im] += dx * (x[im] - mx[im]);
            syy[im] += dy * (y[im] - my[im]);
            sxy[im] += dx * (y[im] - my[im]);
        }
    }
    *count = k;
    if (k == 0) return EPR_ERR_TOO_FEW_MATCHES;
    k = 0;
    for (i = 0; i < n; i++) {
        double x[2], y[2];
        if (mask && !mask[i]) continue;
        x[0] = m[i].x0; y[0] = m[i].y0; x[1] = m[i].x1; y[1] = m[i].y1;
        k++;
        for (im = 0; im < 2; im++)
            md[im] += (hypot(x[im] - mx[im], y[im] - my[im]) - md[im]) / (double)k;
    }
    for (im = 0; im < 2; im++) {
        double tr = sxx[im] + syy[im], det = sxx[im] * syy[im] - sxy[im] * sxy[im];
        if (!isfinite(tr) || !isfinite(md[im]) || !isfinite(mx[im]) || !isfinite(my[im]))
            return EPR_ERR_NOT_FINITE;
        /* det/tr^2 ~ lambda_min/lambda_max: a 1e-6 relative thickness is a line. */
        if (!(md[im] > 0.0) || !(tr > 0.0) || det <= k_line_rel * tr * tr) return EPR_ERR_DEGENERATE;
    }
    N->t0.s = SQRT2 / md[0]; N->t0.cx = mx[0]; N->t0.cy = my[0];
    N->t1.s = SQRT2 / md[1]; N->t1.cx = mx[1]; N->t1.cy = my[1];
    if (!isfinite(N->t0.s) || !isfinite(N->t1.s)) return EPR_ERR_NOT_FINITE;
    return EPR_OK;
}

/* ------------------------------------------------------------------ */
/* linear 8-point solve                                                  */

static void epi_row(const double *p, double w, double *r)
{
    r[0] = p[2] * p[0]; r[1] = p[2] * p[1]; r[2] = p[2];
    r[3] = p[3] * p[0]; r[4] = p[3] * p[1]; r[5] = p[3];
    r[6] = p[0];        r[7] = p[1];        r[8] = 1.0;
    if (w != 1.0) {
        double sw = sqrt(w);
        int k;
        for (k = 0; k < 9; k++) r[k] *= sw;
    }
}

/* kernel/givens.h's row updates (their one copy: out of line). */
void epr_k_givens_add(double *restrict R, double *restrict a)
{
    epr_k_givens_col(R, a, 0); epr_k_givens_col(R, a, 1); epr_k_givens_col(R, a, 2);
    epr_k_givens_col(R, a, 3); epr_k_givens_col(R, a, 4); epr_k_givens_col(R, a, 5);
    epr_k_givens_col(R, a, 6); epr_k_givens_col(R, a, 7); epr_k_givens_col(R, a, 8);
}

/* b's rotation at column j needs only row j of R, which a is done with
 * once its column j is: the two run as a wavefront, b one column behind
 * (each row alone is a serial chain of 9 sqrt/div steps). */
void epr_k_givens_add2(double *restrict R, double *restrict a, double *restrict b)
{
    int j;
    epr_k_givens_col(R, a, 0);
    for (j = 1; j < 9; j++) {
        epr_k_givens_col(R, a, j);
        epr_k_givens_col(R, b, j - 1);
    }
    epr_k_givens_col(R, b, 8);
}

/* A stream of QR rows in pairs: the row r (scratch) goes in with the one
 * held in P (*held), or is held there for the next one. qr_flush adds a
 * row still held. The same R as epr_k_givens_add on each row in turn. */
static void qr_push(double *restrict R, double *restrict P, double *restrict r, int *held)
{
    int k;
    if (*held) epr_k_givens_add2(R, P, r);
    else for (k = 0; k < 9; k++) P[k] = r[k];
    *held = !*held;
}

static void qr_flush(double *restrict R, double *restrict P, int held)
{
    if (held) epr_k_givens_add(R, P);
}

/* One row of normal_add: A[b] += r[a] r[b], b = a..8 (a constant after
 * inlining, so the loop unrolls and pairs up into vector operations; the
 * entries are independent, each still summed in row order). */
static inline void normal_row(double *restrict A, const double *restrict r, int a)
{
    double ra = r[a];
    int b;
    for (b = a; b < 9; b++) A[9 * a + b] += ra * r[b];
}

/* A (9x9, upper triangle) += r r^T. */
static void normal_add(double *restrict A, const double *restrict r)
{
    normal_row(A, r, 0); normal_row(A, r, 1); normal_row(A, r, 2);
    normal_row(A, r, 3); normal_row(A, r, 4); normal_row(A, r, 5);
    normal_row(A, r, 6); normal_row(A, r, 7); normal_row(A, r, 8);
}

/* Least-squares null vector of the selected epipolar rows, rank 2 enforced,
 * in the frame N. */
static epr_status fit_solve(double *A, size_t k, epr_fundamental_8point_solver solver, double *f);

static epr_status fit_linear(const epr_match *m, size_t n, const norm_pair *N, const sel *S,
                             epr_fundamental_8point_solver solver, double *f, size_t *count)
{
    double A[81], p[4], r[9], P[9], w;
    size_t i, k = 0;
    int j, held = 0;
    for (j = 0; j < 81; j++) A[j] = 0.0;
    for (i = 0; i < n; i++) {
        if (!sel_take(S, N, m, i, p, &w)) continue;
        k++;
        epi_row(p, w, r);
        if (solver == EPR_FUNDAMENTAL_8POINT_QR) qr_push(A, P, r, &held);
        else normal_add(A, r);
    }
    qr_flush(A, P, held);
    if (count) *count = k;
    return fit_solve(A, k, solver, f);
}

/* The null vector of the accumulated rows A (k of them: the QR's R, or
 * the normal matrix's upper triangle), rank 2 enforced. */
static epr_status fit_solve(double *A, size_t k, epr_fundamental_8point_solver solver, double *f)
{
    double s[9], v[81];
    int j;
    epr_status st;
    if (k < 8) return EPR_ERR_TOO_FEW_MATCHES;
    if (solver == EPR_FUNDAMENTAL_8POINT_QR) {
        st = epr_svd_jacobi(A, 9, 9, s, v, 0, NULL);
        if (EPR_FAILED(st)) return st;
        /* A second (near-)zero singular value: the rows do not fix F. */
        if (!(s[7] > k_null2_rel * s[0])) return EPR_ERR_DEGENERATE;
        for (j = 0; j < 9; j++) f[j] = v[9 * j + 8];
    } else {
        st = epr_svd_eig_sym(A, 9, s, v, 0, NULL);
        if (EPR_FAILED(st)) return st;
        if (!(s[1] > k_null2_eig_rel * s[8])) return EPR_ERR_DEGENERATE;
        for (j = 0; j < 9; j++) f[j] = v[9 * j + 0];
    }
    st = rank2(f);
    if (EPR_FAILED(st)) return st;
    if (!unit_sign(f)) return EPR_ERR_DEGENERATE;
    return EPR_OK;
}

static epr_status check_matches(const epr_match *m, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) if (!match_finite(&m[i])) return EPR_ERR_NOT_FINITE;
    return EPR_OK;
}

epr_status epr_fundamental_8point_with_solver(const epr_match *m, size_t n, const unsigned char *mask,
                                              epr_fundamental_8point_solver solver, epr_mat3 *F)
{
    norm_pair N;
    sel S;
    double fn[9], f[9];
    size_t cnt, i;
    epr_status st;
    if (!m || !F) return EPR_ERR_NULL;
    if (solver != EPR_FUNDAMENTAL_8POINT_QR && solver != EPR_FUNDAMENTAL_8POINT_NORMAL) return EPR_ERR_ARG;
    if (n < 8) return EPR_ERR_TOO_FEW_MATCHES;
    st = check_matches(m, n);
    if (EPR_FAILED(st)) return st;
    st = hartley(m, n, mask, &N, &cnt);
    if (cnt < 8) return EPR_ERR_TOO_FEW_MATCHES;
    if (EPR_FAILED(st)) return st;
    S.mask = mask; S.Fref = NULL; S.thr2 = 0.0; S.weighted = 0; S.lev = NULL;
    st = fit_linear(m, n, &N, &S, solver, fn, &cnt);
    if (EPR_FAILED(st)) return st;
    denormalise(&N, fn, f);
    if (!unit_sign(f) || !epr_k_all_finite(f, 9)) return EPR_ERR_NOT_FINITE;
    if (rank_below_2(fn, f)) return EPR_ERR_DEGENERATE;
    for (i = 0; i < 9; i++) F->m[i] = f[i];
    return EPR_OK;
}

epr_status epr_fundamental_8point_masked(const epr_match *m, size_t n,
                                         const unsigned char *mask, epr_mat3 *F)
{
    return epr_fundamental_8point_with_solver(m, n, mask, EPR_FUNDAMENTAL_8POINT_QR, F);
}

epr_status epr_fundamental_8point(const epr_match *m, size_t n, epr_mat3 *F)
{
    return epr_fundamental_8point_with_solver(m, n, NULL, EPR_FUNDAMENTAL_8POINT_QR, F);
}

/* ------------------------------------------------------------------ */
/* 7-point                                                               */

static double cubic_eval(const double *c, double t, double *d)
{
    /* c[3] t^3 + c[2] t^2 + c[1] t + c[0] */
    *d = (3.0 * c[3] * t + 2.0 * c[2]) * t + c[1];
    return ((c[3] * t + c[2]) * t + c[1]) * t + c[0];
}

/* Real roots of a cubic whose leading coefficient is not small compared
 * with the others (the caller rotates the pencil basis to make it so):
 * closed form (trigonometric / Cardano), then Newton polishing on the
 * original coefficients. */
static int cubic_roots(const double *c, double *r)
{
    double a = c[2] / c[3], b = c[1] / c[3], cc = c[0] / c[3];
    double Q = (a * a - 3.0 * b) / 9.0;
    double R = (2.0 * a * a * a - 9.0 * a * b + 27.0 * cc) / 54.0;
    double Q3 = Q * Q * Q;
    int nr, i, it;
    if (R * R < Q3) {
        double x = R / sqrt(Q3), th, sq;
        if (x > 1.0) x = 1.0;
        if (x < -1.0) x = -1.0;
        th = acos(x);
        sq = -2.0 * sqrt(Q);
        r[0] = sq * cos(th / 3.0) - a / 3.0;
        r[1] = sq * cos((th + 2.0 * epr_k_pi) / 3.0) - a / 3.0;
        r[2] = sq * cos((th - 2.0 * epr_k_pi) / 3.0) - a / 3.0;
        nr = 3;
    } else {
        double A = -copysign(cbrt(fabs(R) + sqrt(R * R - Q3)), R);
        double B = (A != 0.0) ? Q / A : 0.0;
        r[0] = (A + B) - a / 3.0;
        nr = 1;
    }
    for (i = 0; i < nr; i++) {
        for (it = 0; it < 4; it++) {
            double d, f = cubic_eval(c, r[i], &d), t, d2, f2;
            if (d == 0.0 || f == 0.0) break;
            t = r[i] - f / d;
            f2 = cubic_eval(c, t, &d2);
            if (!(fabs(f2) < fabs(f))) break;
            r[i] = t;
        }
    }
    return nr;
}

/* Orthonormal basis F1, F2 of the null space of the 7x9 epipolar rows of
 * p: Gaussian elimination with full pivoting (the 9x9 Jacobi SVD it
 * replaces cost most of a RANSAC run), then Gram-Schmidt. 0 when the rows
 * have rank < 7 (a pivot at or below k_pivot_rel of the first). */
static int null2_7x9(const double p[7][4], double *F1, double *F2)
{
    double A[63], x[2][9], piv0 = 0.0, d;
    int col[9], r, c, i, j, k;
    for (i = 0; i < 7; i++) epi_row(p[i], 1.0, &A[9 * i]);
    for (j = 0; j < 9; j++) col[j] = j;
    for (k = 0; k < 7; k++) {
        int br = k, bc = k;
        double big = -1.0, t;
        for (r = k; r < 7; r++)
            for (c = k; c < 9; c++)
                if (fabs(A[9 * r + col[c]]) > big) { big = fabs(A[9 * r + col[c]]); br = r; bc = c; }
        if (k == 0) piv0 = big;
        if (!(big > k_pivot_rel * piv0) || !isfinite(big)) return 0;
        if (br != k)
            for (c = 0; c < 9; c++) { t = A[9 * k + c]; A[9 * k + c] = A[9 * br + c]; A[9 * br + c] = t; }
        if (bc != k) { int tc = col[k]; col[k] = col[bc]; col[bc] = tc; }
        for (r = k + 1; r < 7; r++) {
            double f = A[9 * r + col[k]] / A[9 * k + col[k]];
            if (f == 0.0) continue;
            for (c = k; c < 9; c++) A[9 * r + col[c]] -= f * A[9 * k + col[c]];
        }
    }
    /* One null vector per free column (col[7], col[8]): back substitution. */
    for (i = 0; i < 2; i++) {
        for (j = 0; j < 9; j++) x[i][j] = 0.0;
        x[i][col[7 + i]] = 1.0;
        for (k = 6; k >= 0; k--) {
            double t = 0.0;
            for (c = k + 1; c < 9; c++) t += A[9 * k + col[c]] * x[i][col[c]];
            x[i][col[k]] = -t / A[9 * k + col[k]];
        }
    }
    d = epr_k_norm_n(x[0], 9);
    if (!(d > 0.0) || !isfinite(d)) return 0;
    for (j = 0; j < 9; j++) F1[j] = x[0][j] / d;
    d = 0.0;
    for (j = 0; j < 9; j++) d += F1[j] * x[1][j];
    for (j = 0; j < 9; j++) F2[j] = x[1][j] - d * F1[j];
    d = epr_k_norm_n(F2, 9);
    if (!(d > 0.0) || !isfinite(d)) return 0;
    for (j = 0; j < 9; j++) F2[j] /= d;
    return 1;
}

/* 7-point solve on normalised points p[7][4]; up to 3 rank-2 Fn (unit norm).
 * Returns the count, or -1 when the 7 rows do not span a 2-D null space. */
static int solve7(const double p[7][4], double Fs[3][9])
{
    double F1[9], F2[9], best = -1.0, bphi = 0.0;
    double G1[9], G2[9], adj[9], c[4], roots[3];
    int i, j, k, nr, cnt = 0;
    if (!null2_7x9(p, F1, F2)) return -1;
    /* Pick the basis G1 = cos F1 + sin F2, G2 = -sin F1 + cos F2 where
     * det(G2) (the leading coefficient in t, F = G1 + t G2) is largest, so
     * no root sits near t = infinity. */
    for (k = 0; k < k_pencil_steps; k++) {
        double phi = epr_k_pi * (double)k / (double)k_pencil_steps, cs = cos(phi), sn = sin(phi), d;
        for (j = 0; j < 9; j++) G2[j] = -sn * F1[j] + cs * F2[j];
        d = fabs(epr_k_m3_det(G2));
        if (d > best) { best = d; bphi = phi; }
    }
    if (!(best > k_pencil_det_min)) return -1;   /* det vanishes on the whole pencil */
    {
        double cs = cos(bphi), sn = sin(bphi);
        for (j = 0; j < 9; j++) {
            G1[j] = cs * F1[j] + sn * F2[j];
            G2[j] = -sn * F1[j] + cs * F2[j];
        }
    }
    /* det(A + tB) = det A + t tr(adj(A) B) + t^2 tr(adj(B) A) + t^3 det B */
    c[0] = epr_k_m3_det(G1);
    epr_k_m3_adj(G1, adj); c[1] = epr_k_m3_trace_mul(adj, G2);
    epr_k_m3_adj(G2, adj); c[2] = epr_k_m3_trace_mul(adj, G1);
    c[3] = epr_k_m3_det(G2);
    nr = cubic_roots(c, roots);
    for (i = 0; i < nr; i++) {
        double *F = Fs[cnt];
        if (!isfinite(roots[i])) continue;
        for (j = 0; j < 9; j++) F[j] = G1[j] + roots[i] * G2[j];
        if (!unit_sign(F)) continue;
        cnt++;
    }
    return cnt;
}

epr_status epr_fundamental_7point(const epr_match m[7], epr_mat3 F[3], int *count)
{
    norm_pair N;
    double p[7][4], Fs[3][9];
    size_t cnt;
    int i, j, nr;
    epr_status st;
    if (!m || !F || !count) return EPR_ERR_NULL;
    *count = 0;
    st = check_matches(m, 7);
    if (EPR_FAILED(st)) return st;
    st = hartley(m, 7, NULL, &N, &cnt);
    if (EPR_FAILED(st)) return st;
    for (i = 0; i < 7; i++) to_norm(&N, &m[i], p[i]);
    nr = solve7((const double (*)[4])p, Fs);
    if (nr <= 0) return EPR_ERR_DEGENERATE;
    for (i = 0, j = 0; i < nr; i++) {
        double f[9];
        int k;
        denormalise(&N, Fs[i], f);
        if (!unit_sign(f) || !epr_k_all_finite(f, 9)) continue;
        for (k = 0; k < 9; k++) F[j].m[k] = f[k];
        j++;
    }
    *count = j;
    return j > 0 ? EPR_OK : EPR_ERR_DEGENERATE;
}

/* ------------------------------------------------------------------ */
/* Sampson distance                                                      */

/* Squared Sampson distance in pixels of a pixel match, for an inlier test
 * (+Inf on both epipoles: never an inlier). */
static double sampson2_pix_inl(const double *F, const epr_match *m)
{
    epr_k_epi t = epr_k_epi_terms(F, m->x0, m->y0, m->x1, m->y1);
    return epr_k_sampson2_inl(t.e, epr_k_epi_den(&t));
}

/* num / den * 2^k for num >= 0, den > 0 without intermediate over/underflow:
 * the mantissas are divided and the exponents added. */
static double ratio_ldexp(double num, double den, int k)
{
    int en, ed;
    double mn = frexp(num, &en), md = frexp(den, &ed);
    return ldexp(mn / md, en - ed + k);
}

/* *d = Sampson distance (not squared) of one match under a unit-norm F, for
 * any finite coordinates; returns 0, or -1 if d exceeds DBL_MAX. Below 2^64 px (every real image) and with a normal
 * denominator it is sqrt of the kernel's squared distance. Otherwise each homogeneous point
 * x_i = (x, y, 1) is written 2^p_i u_i with max |u_i| in [0.5, 1): with
 * a = F u0, b = F^T u1, e = u1^T F u0 (all bounded by |F| = 1),
 *   d = 2^(p0+p1) |e| / hypot(2^p0 |a_12|, 2^p1 |b_12|)
 *     = 2^min(p0,p1) |e| / hypot(2^(p0-pm) |a_12|, 2^(p1-pm) |b_12|),
 * pm = max(p0, p1); the larger hypot argument is unscaled, so nothing
 * overflows and only negligible terms underflow. *d = Inf (returning 0)
 * when the denominator vanishes and e != 0 (both points on the epipoles). */
static int sampson_pix(const double *F, const epr_match *m, double *d)
{
    static const double k_fast = 18446744073709551616.0;   /* 2^64 */
    double u0[3], u1[3], e, ka, kb, h, r;
    epr_k_epi t;
    int p0, p1, pm, pn;
    if (fabs(m->x0) <= k_fast && fabs(m->y0) <= k_fast &&
        fabs(m->x1) <= k_fast && fabs(m->y1) <= k_fast) {
        double den;
        t = epr_k_epi_terms(F, m->x0, m->y0, m->x1, m->y1);
        den = epr_k_epi_den(&t);
        if (den >= DBL_MIN) {
            *d = sqrt(epr_k_sampson2(t.e, den));
            return 0;
        }
    }
    (void)frexp(fmax(fmax(fabs(m->x0), fabs(m->y0)), 1.0), &p0);
    (void)frexp(fmax(fmax(fabs(m->x1), fabs(m->y1)), 1.0), &p1);
    u0[0] = ldexp(m->x0, -p0); u0[1] = ldexp(m->y0, -p0); u0[2] = ldexp(1.0, -p0);
    u1[0] = ldexp(m->x1, -p1); u1[1] = ldexp(m->y1, -p1); u1[2] = ldexp(1.0, -p1);
    t = epr_k_epi_terms_h(F, u0[0], u0[1], u0[2], u1[0], u1[1], u1[2]);
    e = fabs(t.e);
    ka = hypot(t.a0, t.a1);
    kb = hypot(t.b0, t.b1);
    if (ka == 0.0 && kb == 0.0) {
        *d = e == 0.0 ? 0.0 : HUGE_VAL;   /* the kernel's convention */
        return 0;
    }
    if (e == 0.0) r = 0.0;
    /* One gradient zero: d = 2^(p0+p1) e / (2^p_other k). */
    else if (ka == 0.0) r = ratio_ldexp(e, kb, p0);
    else if (kb == 0.0) r = ratio_ldexp(e, ka, p1);
    else {
        pm = p0 > p1 ? p0 : p1;
        pn = p0 < p1 ? p0 : p1;
        h = hypot(ldexp(ka, p0 - pm), ldexp(kb, p1 - pm));
        r = ratio_ldexp(e, h, pn);
    }
    if (!isfinite(r)) return -1;
    *d = r;
    return 0;
}

epr_status epr_fundamental_sampson_distance(const epr_mat3 *F, const epr_match *m, double *d)
{
    double f[9], r;
    int i;
    if (!F || !m || !d) return EPR_ERR_NULL;
    if (!epr_k_all_finite(F->m, 9) || !match_finite(m)) return EPR_ERR_NOT_FINITE;
    /* Scale-free: divide by the norm so tiny/huge F neither under- nor overflow. */
    for (i = 0; i < 9; i++) f[i] = F->m[i];
    if (!unit_sign(f)) return EPR_ERR_RANK;
    if (sampson_pix(f, m, &r) != 0) return EPR_ERR_NOT_FINITE;
    *d = r;
    return EPR_OK;
}

/* RMS Sampson distance (px) of the selected matches under the unit-norm
 * f: the public cost, also the refinement's final test. */
static epr_status pix_rms(const double *f, const epr_match *m, size_t n, const unsigned char *mask,
                          double *rms)
{
    double scale = 0.0, ssq = 0.0;
    size_t i, k = 0;
    int inf = 0;
    /* sum d_i^2 = scale^2 ssq (the dnrm2 recurrence): squares of distances
     * near DBL_MAX cannot overflow, and the RMS is finite whenever every
     * distance is. */
    for (i = 0; i < n; i++) {
        double d;
        if (mask && !mask[i]) continue;
        if (!match_finite(&m[i])) return EPR_ERR_NOT_FINITE;
        k++;
        if (sampson_pix(f, &m[i], &d) != 0) return EPR_ERR_NOT_FINITE;
        if (isinf(d)) inf = 1;
        else if (d > 0.0) {
            if (d > scale) { ssq = 1.0 + ssq * (scale / d) * (scale / d); scale = d; }
            else ssq += (d / scale) * (d / scale);
        }
    }
    if (k == 0) return EPR_ERR_SIZE;
    *rms = inf ? HUGE_VAL : scale * sqrt(ssq / (double)k);
    return EPR_OK;
}

epr_status epr_fundamental_sampson_rms(const epr_mat3 *F, const epr_match *m, size_t n,
                                       const unsigned char *mask, double *rms)
{
    double f[9];
    int i;
    if (!F || !m || !rms) return EPR_ERR_NULL;
    if (!epr_k_all_finite(F->m, 9)) return EPR_ERR_NOT_FINITE;
    for (i = 0; i < 9; i++) f[i] = F->m[i];
    if (!unit_sign(f)) return EPR_ERR_RANK;
    return pix_rms(f, m, n, mask, rms);
}

/* ------------------------------------------------------------------ */
/* Levenberg-Marquardt on the Sampson cost, F = U diag(1, s, 0) V^T      */

typedef struct lm_model { double U[9], V[9], s; } lm_model;

static void lm_compose(const lm_model *M, double *F)
{
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            F[3 * r + c] = M->U[3 * r] * M->V[3 * c] + M->s * M->U[3 * r + 1] * M->V[3 * c + 1];
}

static double lm_cost(const epr_match *m, size_t n, const norm_pair *N, const sel *S,
                      const double *F)
{
    double p[4], w, acc = 0.0, w0 = N->t0.s * N->t0.s, w1 = N->t1.s * N->t1.s;
    size_t i;
    for (i = 0; i < n; i++) {
        if (!sel_take(S, N, m, i, p, &w)) continue;
        acc += sampson2(F, p, w0, w1);
    }
    return acc;
}

/* F = U diag(1, s, 0) V^T from a rank-2 Fn, U and V made rotations (their
 * third columns only meet the zero singular value, so flipping is free). */
static int lm_model_from(const double *Fn, lm_model *M)
{
    double sv[3];
    if (EPR_FAILED(svd3(Fn, M->U, sv, M->V)) || !(sv[0] > 0.0)) return 0;
    if (epr_k_m3_det(M->U) < 0.0) { M->U[2] = -M->U[2]; M->U[5] = -M->U[5]; M->U[8] = -M->U[8]; }
    if (epr_k_m3_det(M->V) < 0.0) { M->V[2] = -M->V[2]; M->V[5] = -M->V[5]; M->V[8] = -M->V[8]; }
    M->s = sv[1] / sv[0];
    return 1;
}

/* dF/dparam: U <- U R(wu): U [e_k]x D V^T; V <- V R(wv): -U D [e_k]x V^T;
 * s: U diag(0,1,0) V^T. Into the columns 0..6 of dFt (dFt[j][k]: entry j
 * of direction k; column 7 zero), the layout of epr_k_sampson_signed_grad8. */
static void lm_basis(const lm_model *M, double dFt[9][8])
{
    double g[9], h[9];
    int j, k;
    for (k = 0; k < 3; k++) {
        double E[9], e[3] = {0, 0, 0}, D[9] = {1, 0, 0, 0, 0, 0, 0, 0, 0}, Vt[9], t[9];
        D[4] = M->s;
        e[k] = 1.0;
        epr_k_m3_cross_matrix(e, E);
        epr_k_m3_transpose(M->V, Vt);
        epr_k_m3_mul(M->U, E, t); epr_k_m3_mul(t, D, t); epr_k_m3_mul(t, Vt, g);
        epr_k_m3_mul(M->U, D, t); epr_k_m3_mul(t, E, t); epr_k_m3_mul(t, Vt, h);
        for (j = 0; j < 9; j++) { dFt[j][k] = g[j]; dFt[j][3 + k] = -h[j]; }
    }
    for (j = 0; j < 9; j++) {
        int r = j / 3, c = j % 3;
        dFt[j][6] = M->U[3 * r + 1] * M->V[3 * c + 1];
        dFt[j][7] = 0.0;
    }
}

/* Signed Sampson residual (px) of the normalised match p under F and its
 * gradient J[0..6] along dFt (lm_basis; J[7] is scratch). 0 when the
 * denominator vanishes. */
static int lm_point(const double *F, const double dFt[9][8], const double *p, double w0, double w1,
                    double *res, double *J)
{
    epr_k_epi t;
    double den, sd, r;
    t = epi_terms_of(F, p);
    den = epr_k_epi_den_w(&t, w0, w1);
    if (!epr_k_sampson_signed(t.e, den, &r, &sd)) return 0;
    epr_k_sampson_signed_grad8(&t, dFt, p[0], p[1], p[2], p[3], w0, w1, den, sd, r, J);
    *res = r;
    return 1;
}

/* One row of jtj_add (j constant after inlining: the loop unrolls and
 * pairs up into vector operations, each entry summed as before). */
static inline void jtj_row(double *restrict A, const double *restrict J, int j)
{
    double jj = J[j];
    int k;
    for (k = j; k < 7; k++) A[7 * j + k] += jj * J[k];
}

/* A (7x7, upper triangle) += J J^T. */
static void jtj_add(double *restrict A, const double *restrict J)
{
    jtj_row(A, J, 0); jtj_row(A, J, 1); jtj_row(A, J, 2); jtj_row(A, J, 3);
    jtj_row(A, J, 4); jtj_row(A, J, 5); jtj_row(A, J, 6);
}

/* Leave-one-out view of a least-squares fit: a match with leverage h (its
 * share of the fit, h = J^T (sum J J^T)^-1 J) that is fitted with residual
 * r would have residual r / (1 - h) if left out. A wrong match that happens
 * to lie near its epipolar line pulls a 200-point fit towards itself
 * enough to pass a distance test, yet fails this one; an inlier's deleted
 * residual is only slightly larger than its own. */
typedef struct lev {
    double F[9], dFt[9][8];
    double L[49];           /* Cholesky factor of sum J J^T over the base set */
} lev;

/* Keep p when its leave-one-out residual r / (1 - h) passes the distance
 * test (r / sqrt(1 - h), the studentised form, was tried: too lenient to
 * catch the outliers that matter). */
static int lev_take(const lev *L, const double *p, double w0, double w1, double thr2)
{
    double r, J[8], y[7], h = 0.0;
    int i;
    if (!lm_point(L->F, (const double (*)[8])L->dFt, p, w0, w1, &r, J)) return 0;
    epr_k_chol_forward(L->L, 7, J, y);   /* h = |L^-1 J|^2 */
    for (i = 0; i < 7; i++) h += y[i] * y[i];
    return h < 1.0 && r * r < thr2 * (1.0 - h) * (1.0 - h);
}

/* Build the leave-one-out view of the fit Fn on selection S (no lev). */
static int lev_build(const epr_match *m, size_t n, const norm_pair *N, const sel *S,
                     const double *Fn, lev *L)
{
    lm_model M;
    double A[49], p[4], w, r, J[8];
    double w0 = N->t0.s * N->t0.s, w1 = N->t1.s * N->t1.s;
    size_t i, cnt = 0;
    int j, k;
    if (!lm_model_from(Fn, &M)) return 0;
    lm_compose(&M, L->F);
    lm_basis(&M, L->dFt);
    for (j = 0; j < 49; j++) A[j] = 0.0;
    for (i = 0; i < n; i++) {
        if (!sel_take(S, N, m, i, p, &w)) continue;
        if (!lm_point(L->F, (const double (*)[8])L->dFt, p, w0, w1, &r, J)) continue;
        cnt++;
        jtj_add(A, J);
    }
    if (cnt < 8) return 0;
    for (j = 0; j < 7; j++)
        for (k = 0; k < j; k++) A[7 * j + k] = A[7 * k + j];
    if (!epr_k_chol_factor(A, 7)) return 0;
    for (j = 0; j < 49; j++) L->L[j] = A[j];
    return epr_k_all_finite(L->L, 49);
}

/* Refine Fn (frame N) on the selection S (S->Fref, if any, must not alias
 * Fn). Returns steps taken; *capped set if the cap was hit. */
static int lm_run(const epr_match *m, size_t n, const norm_pair *N, const sel *S,
                  double *Fn, int max_it, int *capped)
{
    lm_model M, T;
    double F[9], dFt[9][8], cost, lambda = epr_k_lm_lambda0;
    double w0 = N->t0.s * N->t0.s, w1 = N->t1.s * N->t1.s;
    int it, steps = 0, j, k, done = 0;
    *capped = 0;
    if (!lm_model_from(Fn, &M)) return 0;
    lm_compose(&M, F);
    cost = lm_cost(m, n, N, S, F);
    if (!isfinite(cost)) return 0;
    for (it = 0; it < max_it && !done; it++) {
        double JtJ[49], Jtr[7], p[4], w;
        size_t i;
        lm_basis(&M, dFt);
        for (j = 0; j < 49; j++) JtJ[j] = 0.0;
        for (j = 0; j < 7; j++) Jtr[j] = 0.0;
        for (i = 0; i < n; i++) {
            double res, J[8];
            if (!sel_take(S, N, m, i, p, &w)) continue;
            if (!lm_point(F, (const double (*)[8])dFt, p, w0, w1, &res, J)) continue;
            for (j = 0; j < 7; j++) Jtr[j] += J[j] * res;
            jtj_add(JtJ, J);
        }
        for (j = 0; j < 7; j++)
            for (k = 0; k < j; k++) JtJ[7 * j + k] = JtJ[7 * k + j];
        for (;;) {
            double A[49], b[7], x[7], Ft[9], c2, R[9];
            epr_k_lm_damped(JtJ, Jtr, 7, lambda, A, b);
            if (epr_k_chol_solve(A, 7, b, x) && epr_k_all_finite(x, 7)) {
                epr_k_rot_exp_cos(&x[0], R); epr_k_m3_mul(M.U, R, T.U);
                epr_k_rot_exp_cos(&x[3], R); epr_k_m3_mul(M.V, R, T.V);
                T.s = M.s + x[6];
                lm_compose(&T, Ft);
                c2 = lm_cost(m, n, N, S, Ft);
                if (c2 < cost) {
                    double rel = (cost - c2) / cost;
                    M = T;
                    for (j = 0; j < 9; j++) F[j] = Ft[j];
                    cost = c2;
                    steps++;
                    lambda = epr_k_lm_accepted(lambda);
                    if (rel < epr_k_lm_rel_tol) done = 1;
                    break;
                }
            }
            if (epr_k_lm_rejected(&lambda)) { done = 1; break; }
        }
    }
    if (!done) *capped = 1;
    for (j = 0; j < 9; j++) Fn[j] = F[j];
    unit_sign(Fn);
    return steps;
}

/* 1 when the caller's start f0 (unit norm) is rank 2 to rounding and no
 * worse than the refined f by the public cost. The LM descends on the
 * Sampson cost in the normalised frame, equal to the pixel one up to
 * rounding; for an F near rank 1 the distances are ratios of tiny terms,
 * and the rank-2 recomposition alone moved the RMS (fuzz finding: sigma_2 =
 * 1e-10 sigma_1, 2.48e-6 px refined to 2.60e-6). */
static int keep_start(const epr_match *m, size_t n, const unsigned char *mask, const double *f0,
                      const double *f)
{
    double u[9], s[3], v[9], c0, c1, g[9];
    int i;
    if (EPR_FAILED(svd3(f0, u, s, v)) || !(s[2] <= k_rank2_round * s[0])) return 0;
    if (pix_rms(f0, m, n, mask, &c0) != EPR_OK) return 0;
    /* f's cost as epr_fundamental_sampson_rms will give it (normalised
     * once more): near rank 1 that rounding alone moved the RMS from
     * 4.3e-7 to 2.8e-6 px (fuzz finding). */
    for (i = 0; i < 9; i++) g[i] = f[i];
    if (!unit_sign(g)) return 1;
    return !(pix_rms(g, m, n, mask, &c1) == EPR_OK && c1 <= c0);
}

epr_status epr_fundamental_refine(const epr_match *m, size_t n, const unsigned char *mask,
                                  int max_iterations, epr_mat3 *F, int *iterations)
{
    norm_pair N;
    sel S;
    double fn[9], f[9], f0[9];
    size_t cnt;
    int i, capped, steps;
    epr_status st;
    if (iterations) *iterations = 0;   /* on every error, as documented */
    if (!m || !F) return EPR_ERR_NULL;
    if (max_iterations < 0) return EPR_ERR_ARG;
    if (max_iterations == 0) max_iterations = k_refine_default_iters;
    if (n < 8) return EPR_ERR_TOO_FEW_MATCHES;
    if (!epr_k_all_finite(F->m, 9)) return EPR_ERR_NOT_FINITE;
    st = check_matches(m, n);
    if (EPR_FAILED(st)) return st;
    st = hartley(m, n, mask, &N, &cnt);
    if (cnt < 8) return EPR_ERR_TOO_FEW_MATCHES;
    if (EPR_FAILED(st)) return st;
    for (i = 0; i < 9; i++) f[i] = F->m[i];
    if (!unit_sign(f)) return EPR_ERR_RANK;
    for (i = 0; i < 9; i++) f0[i] = f[i];
    normalise_F(&N, f, fn);
    if (!unit_sign(fn)) return EPR_ERR_RANK;
    st = rank2(fn);
    if (EPR_FAILED(st)) return st;
    if (!unit_sign(fn)) return EPR_ERR_RANK;
    S.mask = mask; S.Fref = NULL; S.thr2 = 0.0; S.weighted = 0; S.lev = NULL;
    steps = lm_run(m, n, &N, &S, fn, max_iterations, &capped);
    denormalise(&N, fn, f);
    if (!unit_sign(f) || !epr_k_all_finite(f, 9)) return EPR_ERR_NOT_FINITE;
    if (keep_start(m, n, mask, f0, f)) {
        for (i = 0; i < 9; i++) f[i] = f0[i];
        steps = 0;
        capped = 0;   /* the start is returned: no step was taken */
    }
    for (i = 0; i < 9; i++) F->m[i] = f[i];
    if (iterations) *iterations = steps;
    return capped ? EPR_WARN_NOT_CONVERGED : EPR_OK;
}

/* ------------------------------------------------------------------ */
/* Robust estimation                                                     */

epr_status epr_fundamental_ransac_params_default(epr_fundamental_ransac_params *p)
{
    if (!p) return EPR_ERR_NULL;
    p->threshold = 1.0;
    p->confidence = 0.999;
    p->seed = 1;
    p->max_iterations = 5000;
    p->refine = true;
    return EPR_OK;
}

/* Robust-estimation tuning. */
/* Plane transfer tolerance (3 t)^2, in units of the squared threshold t^2. */
static const double k_plane_tol2 = 9.0;
static const int k_plane_rounds = 3;        /* plane recoveries per best sample */
static const int k_lo_sample_iters = 4;     /* local optimisation of a sample model */
static const int k_lo_final_iters = 6;      /* ... of the final model */
static const int k_support_trials = 20;     /* inlier triplets tried for a dominant plane */
static const int k_support_draws = 300;     /* draws to find one triplet's 3 inliers */
static const int k_parallax_trials = 200;   /* 2-point parallax samples (adaptive below) */
static const int k_parallax_draws = 100;    /* draws to find one off-plane point */
static const double k_final_sigmas = 3.0;   /* final threshold in noise sigmas */
static const int k_lm_passes = 3;           /* final LM re-runs on the new inlier set */
static const int k_lm_final_iters = 30;     /* LM step cap in RANSAC */
static const int k_loo_passes = 2;          /* leave-one-out prunes */
static const int k_loo_max_drop = 20;       /* a prune may drop 1/20 of the inliers */
/* |x1 x e'|^2 at or below: the point lies on the epipole (normalised frame),
 * its plane constraint is void. */
static const double k_plane_cross2_min = 1e-24;
/* |det| of the triplet's three points at or below: collinear, no plane. */
static const double k_plane_det_min = 1e-12;
/* Noise estimate: the inliers' mean square at or above this part of
 * uniform's t^2/3 looks uniform in [0, t). */
static const double k_sigma_uniform = 0.95;
static const int k_sigma_iters = 50;          /* fixed-point iterations (cap) */
static const double k_sigma_g_min = 1e-6;     /* the cut factor below: sigma >> t, none */
static const double k_sigma_rel_tol = 1e-9;   /* converged: relative change below */
static const double k_sigma_max_rel = 1e3;    /* sigma beyond this many t: no estimate */

/* A recent plane fit of a run (refit_homography): its selecting H, the
 * threshold, the result (ok 0: no fit), when it was last used. */
typedef struct plane_memo {
    double key[9], out[9], thr2;
    unsigned long used;
    int ok, have;
} plane_memo;
#define PLANE_MEMOS 4

typedef struct rctx {
    const epr_match *m;
    size_t n;
    norm_pair N;
    double w0, w1;     /* squared normalisation scales */
    double t2;         /* squared inlier threshold, px^2 */
    double conf;
    epr_k_prng rng;
    /* The caller's inlier mask (or NULL) as scratch until the output is
     * written: one selection at a time, for the final fit's LM runs. */
    unsigned char *scratch;
    plane_memo *plane;           /* [PLANE_MEMOS], in sample_loop's frame */
    unsigned long plane_clock;
} rctx;

/* Truncated-quadratic (MSAC) cost; stops early once above bound. */
/* Matches per block of the blocked loops below. */
#define SBLK 16

/* The squared pixel Sampson distances under F of m[0..k), k <= SBLK, into
 * d2: sampson2_inl's value where its denominator is positive, else +Inf or
 * NaN (e^2 / 0) where it gives +Inf; both fail every "d2 < t" test as +Inf
 * does. No branch, so that the loop vectorises. */
static void sampson2_block(const rctx *C, const double *F, const epr_match *m, size_t k,
                           double *restrict d2)
{
    size_t j;
    for (j = 0; j < k; j++) {
        double p[4];
        epr_k_epi t;
        to_norm(&C->N, &m[j], p);
        t = epi_terms_of(F, p);
        d2[j] = t.e * t.e / epr_k_epi_den_w(&t, C->w0, C->w1);
    }
}

static double msac(const rctx *C, const double *F, double bound, size_t *inliers)
{
    double cost = 0.0, d2[SBLK];
    size_t i, j, b, k = 0;
    for (i = 0; i < C->n; i += b) {
        b = C->n - i < SBLK ? C->n - i : SBLK;
        sampson2_block(C, F, &C->m[i], b, d2);
        for (j = 0; j < b; j++) {
            if (d2[j] < C->t2) { cost += d2[j]; k++; } else cost += C->t2;
            if (cost > bound) goto done;
        }
    }
done:
    if (inliers) *inliers = k;
    return cost;
}

/* MSAC cost (threshold t2, no bound) of the reference of a selection. */
typedef struct msac_score { double t2, cost; size_t inl; } msac_score;

/* fit_linear on the weighted selection {Fref, thr2} (no mask, no lev) with,
 * in the same pass, *sc = msac of Fref over all matches: the Sampson terms
 * of each match computed once for both. The same sums in the same order
 * as sel_take + fit_linear, and as msac. */
static epr_status fit_scored(const rctx *C, const sel *S, epr_fundamental_8point_solver solver,
                             double *f, msac_score *sc)
{
    double A[81], p[4], r[9], P[9];
    size_t i, k = 0;
    int j, held = 0;
    for (j = 0; j < 81; j++) A[j] = 0.0;
    sc->cost = 0.0; sc->inl = 0;
    for (i = 0; i < C->n; i++) {
        epr_k_epi t;
        double den, d2;
        to_norm(&C->N, &C->m[i], p);
        t = epi_terms_of(S->Fref, p);
        den = epr_k_epi_den_w(&t, C->w0, C->w1);
        d2 = epr_k_sampson2_inl(t.e, den);
        if (d2 < sc->t2) { sc->cost += d2; sc->inl++; } else sc->cost += sc->t2;
        if (!(den > 0.0) || !(t.e * t.e < S->thr2 * den)) continue;
        k++;
        epi_row(p, (C->w0 + C->w1) / den, r);
        if (solver == EPR_FUNDAMENTAL_8POINT_QR) qr_push(A, P, r, &held);
        else normal_add(A, r);
    }
    qr_flush(A, P, held);
    return fit_solve(A, k, solver, f);
}

/* Iterated re-fit: Sampson-weighted 8-point on the inliers of the current
 * estimate (threshold shrinking from 2t to t), kept while MSAC improves.
 * The solver: the normal equations for the many sample LOs (a third of the
 * QR's work per row; the normalised rows keep A^T A well conditioned), QR
 * for the final model's. Each re-fit's pass also scores the previous
 * re-fit (fit_scored); the last one is scored on its own. */
static void local_opt(const rctx *C, double *F, double *cost, size_t *inl, int iters,
                      epr_fundamental_8point_solver solver)
{
    double cur[9], nf[9];
    int k, j, pending = 0;
    for (j = 0; j < 9; j++) cur[j] = F[j];
    for (k = 0; k < iters; k++) {
        sel S;
        msac_score sc;
        epr_status st;
        double mult = k == 0 ? 2.0 : (k == 1 ? 1.5 : 1.0);
        S.mask = NULL; S.Fref = cur; S.thr2 = C->t2 * mult * mult; S.weighted = 1; S.lev = NULL;
        sc.t2 = C->t2;
        st = fit_scored(C, &S, solver, nf, &sc);
        if (pending && sc.cost < *cost) {   /* the score of cur, the last re-fit */
            *cost = sc.cost; *inl = sc.inl;
            for (j = 0; j < 9; j++) F[j] = cur[j];
        }
        pending = 0;
        if (EPR_FAILED(st)) break;
        for (j = 0; j < 9; j++) cur[j] = nf[j];
        pending = 1;
    }
    if (pending) {
        size_t ni;
        double c = msac(C, cur, HUGE_VAL, &ni);
        if (c < *cost) {
            *cost = c; *inl = ni;
            for (j = 0; j < 9; j++) F[j] = cur[j];
        }
    }
}

/* One-image transfer error (px^2, in image 1) of a normalised match under H. */
static double transfer2(const rctx *C, const double *H, const double *p)
{
    return epr_k_h_err2_checked(H, p) / C->w1;   /* HUGE_VAL stays +Inf */
}

/* transfer2 under H of m[0..k), k <= SBLK, into v, for "v < thr2" tests
 * only: where h[2] = 0 (transfer2's HUGE_VAL) the value is +Inf or NaN,
 * which fails them as well. No branch, so that the loop vectorises. */
static void transfer2_block(const rctx *C, const double *H, const epr_match *m, size_t k,
                            double *restrict v)
{
    size_t j;
    for (j = 0; j < k; j++) {
        double p[4];
        to_norm(&C->N, &m[j], p);
        v[j] = epr_k_h_err2(H, p) / C->w1;
    }
}

/* e' (F^T e' = 0) and A = [e']x F: with them, three matches fix the
 * homography of their plane compatible with F (Hartley-Zisserman 13.6). */
static int plane_basis(const double *F, double *e, double *A)
{
    double u[9], s[3], v[9], E[9];
    if (EPR_FAILED(svd3(F, u, s, v))) return 0;
    e[0] = u[2]; e[1] = u[5]; e[2] = u[8];
    epr_k_m3_cross_matrix(e, E);
    epr_k_m3_mul(E, F, A);
    return 1;
}

/* H = A - e' (M^-1 b)^T, M rows x0_i^T, b_i = (x1 x A x0)^T (x1 x e') / |x1 x e'|^2. */
static int h_from_triplet(const double *A, const double *e, const double *q0,
                          const double *q1, const double *q2, double *H)
{
    const double *q[3];
    double M[9], Mi[9], b[3], x[3], det;
    int i, j;
    q[0] = q0; q[1] = q1; q[2] = q2;
    for (i = 0; i < 3; i++) {
        double x0[3], x1[3], Ax[3], c1[3], c2[3], d;
        x0[0] = q[i][0]; x0[1] = q[i][1]; x0[2] = 1.0;
        x1[0] = q[i][2]; x1[1] = q[i][3]; x1[2] = 1.0;
        M[3 * i] = x0[0]; M[3 * i + 1] = x0[1]; M[3 * i + 2] = 1.0;
        epr_k_m3_apply_xy(A, x0[0], x0[1], Ax);
        epr_k_v3_cross(x1, Ax, c1);
        epr_k_v3_cross(x1, e, c2);
        d = c2[0] * c2[0] + c2[1] * c2[1] + c2[2] * c2[2];
        if (!(d > k_plane_cross2_min)) return 0;
        b[i] = (c1[0] * c2[0] + c1[1] * c2[1] + c1[2] * c2[2]) / d;
    }
    det = epr_k_m3_det(M);
    if (!(fabs(det) > k_plane_det_min)) return 0;
    epr_k_m3_adj(M, Mi);
    epr_k_m3_apply(Mi, b, x);
    for (j = 0; j < 3; j++) x[j] /= det;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) H[3 * i + j] = A[3 * i + j] - e[i] * x[j];
    return epr_k_all_finite(H, 9);
}

/* DEGENSAC test (Chum, Werner, Matas 2005): the homographies compatible with
 * the sample's F through five triplets of the sample; if one of them fits 5+
 * of the 7 points the sample is plane-degenerate. Returns 1 with that H. */
static int degenerate_sample(const rctx *C, const double *F, const double p[7][4], double thr2,
                             double *Hout)
{
    static const int trip[5][3] = {{0, 1, 2}, {3, 4, 5}, {0, 1, 6}, {3, 4, 6}, {2, 5, 6}};
    double e[3], A[9], H[9];
    int t, i, j;
    if (!plane_basis(F, e, A)) return 0;
    for (t = 0; t < 5; t++) {
        int cnt = 0;
        if (!h_from_triplet(A, e, p[trip[t][0]], p[trip[t][1]], p[trip[t][2]], H)) continue;
        for (i = 0; i < 7; i++) if (transfer2(C, H, p[i]) < thr2) cnt++;
        if (cnt >= 5) {
            for (j = 0; j < 9; j++) Hout[j] = H[j];
            return 1;
        }
    }
    return 0;
}

/* count_plane when it exceeds floor; otherwise some count <= floor (it
 * stops once the matches left cannot take it above floor). */
static size_t count_plane_above(const rctx *C, const double *H, double thr2, size_t floor)
{
    double v[SBLK];
    size_t i, j, b, cnt = 0;
    for (i = 0; i < C->n && cnt + (C->n - i) > floor; i += b) {
        b = C->n - i < SBLK ? C->n - i : SBLK;
        transfer2_block(C, H, &C->m[i], b, v);
        for (j = 0; j < b; j++) cnt += (size_t)(v[j] < thr2);
    }
    return cnt;
}

/* Matches whose transfer error under H is below thr2. */
static size_t count_plane(const rctx *C, const double *H, double thr2)
{
    return count_plane_above(C, H, thr2, 0);
}

/* The best-supported homography compatible with F among `trials` through
 * triplets of its inliers drawn from rng: H (written when a triplet gives
 * one) and its transfer count (below thr2, over all matches) *best. 0
 * when F has no plane basis or k_support_draws draws find no 3 inliers. */
static int best_plane(const rctx *C, epr_k_prng *rng, const double *F, double thr2, int trials,
                      double *H, size_t *best)
{
    double e[3], A[9], Ht[9], pts[3][4];
    int trial, k, tries, j;
    *best = 0;
    if (!plane_basis(F, e, A)) return 0;
    for (trial = 0; trial < trials; trial++) {
        size_t cnt;
        for (k = 0, tries = 0; tries < k_support_draws && k < 3; tries++) {
            to_norm(&C->N, &C->m[epr_k_prng_index(rng, C->n)], pts[k]);
            if (sampson2_inl(F, pts[k], C->w0, C->w1) < C->t2) k++;
        }
        if (k < 3) return 0;
        if (!h_from_triplet(A, e, pts[0], pts[1], pts[2], Ht)) continue;
        cnt = count_plane_above(C, Ht, thr2, *best);   /* only a count above *best matters */
        if (cnt > *best) { *best = cnt; for (j = 0; j < 9; j++) H[j] = Ht[j]; }
    }
    return 1;
}

/* The local optimisation can turn a sound sample into a plane-degenerate
 * model (an 8-point fit dominated by plane points), which the sample test
 * cannot see. Look for the dominant plane among the model's inliers
 * (best_plane on the run's random stream); the model is suspect when one
 * plane holds half of its support. */
static int degenerate_support(rctx *C, const double *F, size_t inliers, double thr2,
                              double *Hout, size_t *plane_count)
{
    size_t best;
    *plane_count = 0;
    if (!best_plane(C, &C->rng, F, thr2, k_support_trials, Hout, &best)) return 0;
    *plane_count = best;
    return best >= 8 && 2 * best >= inliers;
}

/* 1 when H and G select the same matches (transfer error below thr2). */
static int same_plane_set(const rctx *C, const double *H, const double *G, double thr2)
{
    double u[SBLK], v[SBLK];
    size_t i, j, b;
    for (i = 0; i < C->n; i += b) {
        b = C->n - i < SBLK ? C->n - i : SBLK;
        transfer2_block(C, H, &C->m[i], b, u);
        transfer2_block(C, G, &C->m[i], b, v);
        for (j = 0; j < b; j++) if ((u[j] < thr2) != (v[j] < thr2)) return 0;
    }
    return 1;
}

/* Least-squares homography (DLT in the normalised frame, streaming QR) on
 * the points whose transfer error under Hsel is below thr2, into H.
 * Returns 0 (H untouched) when they do not fix one. */
static int plane_dlt(const rctx *C, const double *Hsel, double thr2, double *H)
{
    double R[81], r[9], q[9], s[9], v[81], p[4];
    size_t i, k = 0;
    int j;
    for (j = 0; j < 81; j++) R[j] = 0.0;
    for (i = 0; i < C->n; i++) {
        to_norm(&C->N, &C->m[i], p);
        if (!(transfer2(C, Hsel, p) < thr2)) continue;
        k++;
        r[0] = 0; r[1] = 0; r[2] = 0;
        r[3] = -p[0]; r[4] = -p[1]; r[5] = -1.0;
        r[6] = p[3] * p[0]; r[7] = p[3] * p[1]; r[8] = p[3];
        q[0] = p[0]; q[1] = p[1]; q[2] = 1.0;
        q[3] = 0; q[4] = 0; q[5] = 0;
        q[6] = -p[2] * p[0]; q[7] = -p[2] * p[1]; q[8] = -p[2];
        epr_k_givens_add2(R, r, q);
    }
    if (k < 5) return 0;
    if (EPR_FAILED(epr_svd_jacobi(R, 9, 9, s, v, 0, NULL))) return 0;
    if (!(s[7] > k_null2_rel * s[0])) return 0;
    for (j = 0; j < 9; j++) r[j] = v[9 * j + 8];
    if (!epr_k_all_finite(r, 9)) return 0;
    for (j = 0; j < 9; j++) H[j] = r[j];
    return 1;
}

/* The plane memo used least recently. */
static plane_memo *plane_oldest(rctx *C)
{
    int e, o = 0;
    for (e = 1; e < PLANE_MEMOS; e++) if (C->plane[e].used < C->plane[o].used) o = e;
    return &C->plane[o];
}

/* plane_dlt, iterated so the plane estimated from a noisy triplet becomes
 * the plane of all its points. The fit depends on the selected set only:
 * a pass that selects the previous pass's set returns its result again
 * (so the loop ends), and one that selects the set of one of the sample
 * loop's last PLANE_MEMOS fits (C->plane; the same plane found again by
 * another model) takes its result without refitting. */
static void refit_homography(rctx *C, double *Hm, double thr2)
{
    double prev[9], out[9];
    int pass, j, ok, e = PLANE_MEMOS;
    for (pass = 0; pass < 3; pass++) {
        plane_memo *M = NULL;
        if (pass > 0 && same_plane_set(C, Hm, prev, thr2)) return;
        for (e = 0; C->plane && e < PLANE_MEMOS; e++) {
            M = &C->plane[e];
            if (M->have && M->thr2 == thr2 && same_plane_set(C, Hm, M->key, thr2)) break;
        }
        if (M && e < PLANE_MEMOS) {
            ok = M->ok;
            for (j = 0; j < 9; j++) out[j] = M->out[j];
        } else {
            for (j = 0; j < 9; j++) out[j] = Hm[j];
            ok = plane_dlt(C, Hm, thr2, out);
            if (C->plane) {   /* replaces the entry used least recently */
                M = plane_oldest(C);
                for (j = 0; j < 9; j++) { M->key[j] = Hm[j]; M->out[j] = out[j]; }
                M->thr2 = thr2; M->ok = ok; M->have = 1;
            }
        }
        if (M) M->used = ++C->plane_clock;
        if (!ok) return;
        for (j = 0; j < 9; j++) { prev[j] = Hm[j]; Hm[j] = out[j]; }
    }
}

/* Plane and parallax: F = [e']x H with e' the intersection of the parallax
 * lines x1 x (H x0) of two points off the plane, drawn at random. */
static void plane_parallax(rctx *C, const double *H, double thr2, double *F, double *cost,
                           size_t *inl)
{
    /* F, *cost, *inl receive the best plane-and-parallax model (cost
     * HUGE_VAL if none). */
    double p[4], q[4], l1[3], l2[3], e[3], E[9], Fc[9], c;
    size_t on_plane, ni;
    int trial, needed = k_parallax_trials, j;
    *cost = HUGE_VAL; *inl = 0;
    on_plane = count_plane(C, H, thr2);
    if (on_plane + 2 > C->n) return;
    for (trial = 0; trial < needed; trial++) {
        double *pp[2];
        double *ll[2];
        int k, ok = 1;
        pp[0] = p; pp[1] = q; ll[0] = l1; ll[1] = l2;
        for (k = 0; k < 2 && ok; k++) {
            int tries;
            ok = 0;
            for (tries = 0; tries < k_parallax_draws; tries++) {
                size_t idx = epr_k_prng_index(&C->rng, C->n);
                to_norm(&C->N, &C->m[idx], pp[k]);
                if (transfer2(C, H, pp[k]) >= thr2) { ok = 1; break; }
            }
            if (ok) {
                double x0[3] = {pp[k][0], pp[k][1], 1.0}, x1[3] = {pp[k][2], pp[k][3], 1.0}, Hx[3];
                epr_k_m3_apply_xy(H, x0[0], x0[1], Hx);
                epr_k_v3_cross(x1, Hx, ll[k]);
            }
        }
        if (!ok) return;
        epr_k_v3_cross(l1, l2, e);
        if (!(epr_k_norm_n(e, 3) > 0.0)) continue;
        epr_k_m3_cross_matrix(e, E);
        epr_k_m3_mul(E, H, Fc);
        if (!unit_sign(Fc)) continue;
        c = msac(C, Fc, *cost, &ni);
        if (c < *cost) {
            double q2, off;
            *cost = c; *inl = ni;
            for (j = 0; j < 9; j++) F[j] = Fc[j];
            /* Adaptive count for 2-point samples among the off-plane points. */
            off = (double)(C->n - on_plane);
            q2 = ni > on_plane ? (double)(ni - on_plane) / off : 0.0;
            q2 *= q2;
            if (q2 > 0.0) {
                double need = q2 >= 1.0 ? 1.0 : log(1.0 - C->conf) / log1p(-q2);
                if (need < (double)needed) needed = (int)ceil(need) > trial + 1 ? (int)ceil(need) : trial + 1;
            }
        }
    }
}

/* Noise level of the inliers of F: Sampson distances of inliers are
 * |N(0, sigma)| cut at t, whose mean square is
 * sigma^2 (1 - 2 c phi(c) / erf(c / sqrt 2)), c = t / sigma; solved for sigma
 * by fixed-point iteration. Returns a huge value when the inliers look
 * uniform in [0, t) (no usable estimate). */
static double noise_sigma(const rctx *C, const double *F)
{
    double p[4], m2 = 0.0, sig, t = sqrt(C->t2);
    size_t i, k = 0;
    int it;
    for (i = 0; i < C->n; i++) {
        double d2;
        to_norm(&C->N, &C->m[i], p);
        d2 = sampson2_inl(F, p, C->w0, C->w1);
        if (d2 < C->t2) { k++; m2 += (d2 - m2) / (double)k; }
    }
    if (k < 8 || !(m2 > 0.0)) return 0.0;
    if (m2 >= k_sigma_uniform * C->t2 / 3.0) return HUGE_VAL;
    sig = sqrt(m2);
    for (it = 0; it < k_sigma_iters; it++) {
        double c = t / sig;
        double g = 1.0 - 2.0 * c * exp(-0.5 * c * c) / (sqrt(2.0 * epr_k_pi) * erf(c / SQRT2));
        double ns;
        if (!(g > k_sigma_g_min)) return HUGE_VAL;
        ns = sqrt(m2 / g);
        if (fabs(ns - sig) <= k_sigma_rel_tol * sig) { sig = ns; break; }
        sig = ns;
        if (sig > k_sigma_max_rel * t) return HUGE_VAL;
    }
    return sig;
}

static int adaptive_count(double conf, size_t inl, size_t n, int cap)
{
    double w = (double)inl / (double)n, w7, need;
    w7 = w * w * w * w * w * w * w;
    if (w7 >= 1.0) return 1;
    if (!(w7 > 0.0)) return cap;
    need = log(1.0 - conf) / log1p(-w7);
    if (!(need < (double)cap)) return cap;
    return need < 1.0 ? 1 : (int)ceil(need);
}

/* Best model of the sample loop. */
typedef struct search {
    double F[9];       /* best locally optimised model (normalised frame) */
    double cost;       /* its MSAC cost */
    double raw;        /* best MSAC cost of a raw 7-point model */
    size_t inl;        /* its inliers */
    int have;
} search;

/* Seven distinct random matches, normalised. */
static void draw_sample(rctx *C, double pts[7][4])
{
    size_t idx[7];
    int k;
    for (k = 0; k < 7; k++) {
        int dup;
        do {
            int q;
            idx[k] = epr_k_prng_index(&C->rng, C->n);
            dup = 0;
            for (q = 0; q < k; q++) if (idx[q] == idx[k]) dup = 1;
        } while (dup);
        to_norm(&C->N, &C->m[idx[k]], pts[k]);
    }
}

/* A plane-degenerate F explains the plane better than any noisy 7-point F
 * explains the scene: recover the true F from the plane's homography and
 * the parallax of off-plane points, let it compete after its own LO, and
 * check the winner again (the recovered model can itself lean on another
 * plane). raw is the sample's model before LO, F (cost *c, *inl inliers)
 * after; F, *c and *inl are replaced by any better recovered model. */
static void plane_recovery(rctx *C, const double *raw, const double pts[7][4], double *F,
                           double *c, size_t *inl)
{
    double H[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, thr2 = k_plane_tol2 * C->t2;
    int round, j, d1 = degenerate_sample(C, raw, pts, thr2, H);
    for (round = 0; round < k_plane_rounds; round++) {
        double H2[9], Fp[9], cp;
        size_t c2 = 0, ip;
        int d2;
        for (j = 0; j < 9; j++) H2[j] = H[j];
        d2 = degenerate_support(C, F, *inl, thr2, H2, &c2);
        /* Take the better-supported of the two planes. */
        if (d2 || (d1 && c2 > count_plane(C, H, thr2)))
            for (j = 0; j < 9; j++) H[j] = H2[j];
        if (!d1 && !d2) break;
        d1 = 0;
        refit_homography(C, H, thr2);
        plane_parallax(C, H, thr2, Fp, &cp, &ip);
        if (!(cp < HUGE_VAL)) break;
        local_opt(C, Fp, &cp, &ip, k_lo_sample_iters, EPR_FUNDAMENTAL_8POINT_NORMAL);
        if (!(cp < *c)) break;
        *c = cp; *inl = ip;
        for (j = 0; j < 9; j++) F[j] = Fp[j];
    }
}

/* Score one 7-point model F of the sample pts; polish it (LO, plane
 * recovery) when it is the best raw model so far. Returns 1 when it became
 * the best model. */
static int try_model(rctx *C, const double pts[7][4], double *F, search *B)
{
    size_t inl;
    double c = msac(C, F, B->raw, &inl), raw[9];
    int j;
    /* So-far-the-best among the raw sample models (not against the locally
     * optimised best: a noisy all-inlier 7-point model rarely beats that,
     * and would never be polished). */
    if (!(c < B->raw)) return 0;
    B->raw = c;
    for (j = 0; j < 9; j++) raw[j] = F[j];
    local_opt(C, F, &c, &inl, k_lo_sample_iters, EPR_FUNDAMENTAL_8POINT_NORMAL);
    plane_recovery(C, raw, pts, F, &c, &inl);
    /* Still the raw model: both steps above replace F only with a model of
     * strictly lower cost, so an unchanged cost means an unchanged F. Its
     * det(F) = 0 holds only as well as its cubic's root, and for a nearly
     * rank-1 pencil that leaves sigma_3 near sigma_2 (fuzz finding: 3e-9
     * and 5e-9), an F of rank 3 the refinement must not start from. The
     * model that may be returned is its rank-2 projection: scored as such. */
    if (c == B->raw) {
        if (EPR_FAILED(rank2(F)) || !unit_sign(F)) return 0;
        c = msac(C, F, HUGE_VAL, &inl);
    }
    if (!(c < B->cost)) return 0;
    for (j = 0; j < 9; j++) B->F[j] = F[j];
    B->cost = c; B->inl = inl; B->have = 1;
    return 1;
}

/* The sample loop: 7-point samples until the adaptive count (capped at
 * max_it) is reached. Returns the samples drawn. */
static int sample_loop(rctx *C, int max_it, search *B)
{
    plane_memo memo[PLANE_MEMOS];
    int it = 0, needed = max_it, e;
    B->cost = HUGE_VAL; B->raw = HUGE_VAL; B->inl = 0; B->have = 0;
    for (e = 0; e < PLANE_MEMOS; e++) { memo[e].have = 0; memo[e].used = 0; }
    C->plane = memo;
    while (it < needed) {
        double pts[7][4], Fs[3][9];
        int k, nr;
        it++;
        draw_sample(C, pts);
        nr = solve7((const double (*)[4])pts, Fs);
        for (k = 0; k < nr; k++) {
            if (!try_model(C, (const double (*)[4])pts, Fs[k], B)) continue;
            needed = adaptive_count(C->conf, B->inl, C->n, max_it);
            if (needed < it) needed = it;
        }
    }
    C->plane = NULL;   /* memo is gone with this frame */
    return it;
}

/* The final threshold: the user's threshold t is often ~2 sigma; the last
 * fits use k_final_sigmas sigma-hat instead, clamped to [t, k_final_sigmas t],
 * so true inliers in the tails still inform F. */
static double final_threshold(const rctx *C, const double *F, double t)
{
    double tf = k_final_sigmas * noise_sigma(C, F);
    if (!(tf > t)) tf = t;
    if (tf > k_final_sigmas * t) tf = k_final_sigmas * t;
    return tf;
}

/* T: the selection S (unweighted, no mask) read from the run's scratch
 * mask, written here, when it has one (else T = S). lm_run gives the same
 * on T as on S (it takes no weights) without re-deriving the selection on
 * each of its passes. */
static void sel_cached(const rctx *C, const sel *S, sel *T)
{
    double p[4], w;
    size_t i;
    *T = *S;
    if (!C->scratch) return;
    for (i = 0; i < C->n; i++) C->scratch[i] = (unsigned char)sel_take(S, &C->N, C->m, i, p, &w);
    T->mask = C->scratch; T->Fref = NULL; T->lev = NULL;
}

/* LM on the inlier set of the current F (fixed during the run), repeated on
 * the refined F's set; kept only if MSAC agrees. */
static void final_lm(const rctx *CF, double *best, double *cost, size_t *inl)
{
    int pass, j;
    for (pass = 0; pass < k_lm_passes; pass++) {
        double ref[9], cand[9], c;
        size_t ni;
        int capped;
        sel S, T;
        for (j = 0; j < 9; j++) { ref[j] = best[j]; cand[j] = best[j]; }
        S.mask = NULL; S.Fref = ref; S.thr2 = CF->t2; S.weighted = 0; S.lev = NULL;
        sel_cached(CF, &S, &T);
        lm_run(CF->m, CF->n, &CF->N, &T, cand, k_lm_final_iters, &capped);
        c = msac(CF, cand, HUGE_VAL, &ni);
        if (!(c < *cost)) break;
        for (j = 0; j < 9; j++) best[j] = cand[j];
        *cost = c; *inl = ni;
    }
}

/* Drop the matches that only pass because they pulled the fit towards
 * themselves (leave-one-out residual above the threshold), refit without
 * them. MSAC cannot judge this step (it counts such matches as inliers): it
 * is kept when it removes at most 1/k_loo_max_drop of the matches. The
 * kept set goes to the run's scratch mask when it has one (sel_cached). */
static void prune_leverage(const rctx *CF, double *best)
{
    int pass, j;
    size_t i;
    for (pass = 0; pass < k_loo_passes; pass++) {
        double ref[9], cand[9], p4[4], w;
        size_t base = 0, kept = 0;
        int capped;
        sel S;
        lev L;
        for (j = 0; j < 9; j++) { ref[j] = best[j]; cand[j] = best[j]; }
        S.mask = NULL; S.Fref = ref; S.thr2 = CF->t2; S.weighted = 0; S.lev = NULL;
        if (!lev_build(CF->m, CF->n, &CF->N, &S, ref, &L)) break;
        for (i = 0; i < CF->n; i++) {
            /* sel_take with S.lev = &L, in one pass with the base set */
            int b = sel_take(&S, &CF->N, CF->m, i, p4, &w);
            int k = b && lev_take(&L, p4, CF->w0, CF->w1, S.thr2);
            base += (size_t)b;
            kept += (size_t)k;
            if (CF->scratch) CF->scratch[i] = (unsigned char)k;
        }
        if (kept == base || kept < 8 || (size_t)k_loo_max_drop * (base - kept) > base) break;
        S.lev = &L;
        if (CF->scratch) { S.mask = CF->scratch; S.Fref = NULL; S.lev = NULL; }
        lm_run(CF->m, CF->n, &CF->N, &S, cand, k_lm_final_iters, &capped);
        for (j = 0; j < 9; j++) best[j] = cand[j];
    }
}

/* Final re-fit on all inliers of B at the final threshold (MSAC cost at
 * that threshold is the criterion from here on), then the optional LM. */
static void final_fit(const rctx *C, const epr_fundamental_ransac_params *P, search *B)
{
    rctx CF = *C;
    double tf = final_threshold(C, B->F, P->threshold);
    CF.t2 = tf * tf;
    B->cost = msac(&CF, B->F, HUGE_VAL, &B->inl);
    local_opt(&CF, B->F, &B->cost, &B->inl, k_lo_final_iters, EPR_FUNDAMENTAL_8POINT_QR);
    if (!P->refine) return;
    final_lm(&CF, B->F, &B->cost, &B->inl);
    prune_leverage(&CF, B->F);
}

/* Validated parameters (NULL: the defaults) and the context of a run. */
static epr_status ransac_setup(const epr_match *m, size_t n, const epr_fundamental_ransac_params *p,
                               epr_fundamental_ransac_params *P, rctx *C)
{
    size_t cnt;
    epr_status st;
    if (p) *P = *p; else epr_fundamental_ransac_params_default(P);
    if (!isfinite(P->threshold) || !(P->threshold > 0.0) || !isfinite(P->confidence) ||
        !(P->confidence > 0.0 && P->confidence < 1.0) || P->max_iterations < 1)
        return EPR_ERR_ARG;
    if (n < 8) return EPR_ERR_TOO_FEW_MATCHES;
    st = check_matches(m, n);
    if (EPR_FAILED(st)) return st;
    st = hartley(m, n, NULL, &C->N, &cnt);
    if (EPR_FAILED(st)) return st;
    C->m = m; C->n = n;
    C->w0 = C->N.t0.s * C->N.t0.s; C->w1 = C->N.t1.s * C->N.t1.s;
    C->t2 = P->threshold * P->threshold;
    C->conf = P->confidence;
    epr_k_prng_seed(&C->rng, P->seed);
    C->scratch = NULL;
    C->plane = NULL;
    C->plane_clock = 0;
    return EPR_OK;
}

/* Plane test of the final model. An F fitted to matches that one plane
 * explains is fixed by the few points off it (or by noise), and a
 * repeated pattern on a plane (a chessboard, tiles) gives "parallax" that
 * is only the pattern shifted by a period: a matched right point, carried
 * back through the plane's homography, lands on another left point of
 * the pattern (an echo) far more often than chance. */
static const int k_planar_trials = 60;          /* inlier triplets tried for the plane */
static const double k_planar_off_part = 0.05;   /* fewer inliers than this part off the plane: planar */
static const size_t k_planar_off_min = 8;       /* ... or fewer than this many */
static const double k_echo_r2 = 9.0;            /* echo radius^2, px^2 */
static const double k_echo_part = 0.2;          /* echoes beyond chance over this part: repeated */
static const size_t k_echo_probes = 128;        /* off-plane inliers probed for echoes (at most) */
/* The chance controls: echoes counted at queries where the pattern has no
 * point. Two sets, as chance is local: fixed offsets (px) around the
 * carried-back point (its neighbourhood at large), and points of the
 * segment from the probe's own left point to it (the points' spread along
 * the parallax: a cloud a few px thin along it, e.g. an image whose scale
 * is a ninth of the other's, meets every query on that segment, and few of
 * the fixed ones). The fractions miss the lattice points of a pattern
 * matched one or two periods off. The larger chance of the two counts. */
#define ECHO_CTL 4
static const double k_echo_ctl[ECHO_CTL][2] = {{11.0, 5.0}, {-5.0, 11.0}, {-11.0, -5.0}, {5.0, -11.0}};
static const double k_echo_seg[ECHO_CTL] = {0.25, 0.4, 0.6, 0.75};
#define ECHO_Q (1 + 2 * ECHO_CTL)

typedef struct echo_tally { int own, ctl, seg; } echo_tally;

/* Echoes of the off-plane inlier i (normalised p) under H^-1 (Hi): is
 * another inlier's left point within the echo radius of p's right point
 * carried back (own), of that point at each fixed offset (ctl) and of each
 * segment point (seg)? One pass over the matches in pixels, a bounding box
 * of the queries first. */
static void echo_count(const rctx *C, const double *F, const double *Hi, size_t i, const double *p,
                       echo_tally *T)
{
    const xform *t = &C->N.t0;
    const epr_match *mi = &C->m[i];
    double h[3], q[ECHO_Q][2], pj[4], dx, dy, lo[2], hi[2];
    double r = sqrt(k_echo_r2);
    int hit[ECHO_Q] = {0}, k;
    size_t j;
    epr_k_m3_apply_xy(Hi, p[2], p[3], h);   /* the right point carried back */
    if (h[2] == 0.0) return;
    q[0][0] = h[0] / (h[2] * t->s) + t->cx;
    q[0][1] = h[1] / (h[2] * t->s) + t->cy;
    dx = q[0][0] - mi->x0; dy = q[0][1] - mi->y0;
    for (k = 0; k < ECHO_CTL; k++) {
        q[1 + k][0] = q[0][0] + k_echo_ctl[k][0];
        q[1 + k][1] = q[0][1] + k_echo_ctl[k][1];
        q[1 + ECHO_CTL + k][0] = mi->x0 + k_echo_seg[k] * dx;
        q[1 + ECHO_CTL + k][1] = mi->y0 + k_echo_seg[k] * dy;
    }
    lo[0] = hi[0] = q[0][0]; lo[1] = hi[1] = q[0][1];
    for (k = 1; k < ECHO_Q; k++) {
        lo[0] = fmin(lo[0], q[k][0]); hi[0] = fmax(hi[0], q[k][0]);
        lo[1] = fmin(lo[1], q[k][1]); hi[1] = fmax(hi[1], q[k][1]);
    }
    for (j = 0; j < C->n; j++) {
        const epr_match *mj = &C->m[j];
        if (j == i || !(mj->x0 > lo[0] - r && mj->x0 < hi[0] + r && mj->y0 > lo[1] - r && mj->y0 < hi[1] + r))
            continue;
        for (k = 0; k < ECHO_Q; k++) {
            double ex = mj->x0 - q[k][0], ey = mj->y0 - q[k][1];
            if (hit[k] || !(ex * ex + ey * ey < k_echo_r2)) continue;
            to_norm(&C->N, mj, pj);
            hit[k] = sampson2_inl(F, pj, C->w0, C->w1) < C->t2;
        }
    }
    T->own += hit[0];
    for (k = 0; k < ECHO_CTL; k++) {
        T->ctl += hit[1 + k];
        T->seg += hit[1 + ECHO_CTL + k];
    }
}

/* Dominant plane among the inliers of F (best_plane on a copy of the
 * random stream, so the caller's is untouched). */
static int planar_plane(const rctx *C, const double *F, double thr2, double *H)
{
    epr_k_prng r = C->rng;
    size_t best;
    return best_plane(C, &r, F, thr2, k_planar_trials, H, &best) && best >= 4;
}

/* Is the normalised match p an inlier of F, and off the plane H? */
static int planar_role(const rctx *C, const double *F, const double *H, double thr2,
                       const epr_match *m, double *p, int *off)
{
    to_norm(&C->N, m, p);
    if (!(sampson2_inl(F, p, C->w0, C->w1) < C->t2)) return 0;
    *off = !(transfer2(C, H, p) < thr2);
    return 1;
}

/* 1 when the inliers of the final model do not determine it: too few of
 * them off its dominant plane, or off-plane inliers that are mostly echoes
 * of the plane's own points (a repeated pattern). At most k_echo_probes
 * off-plane inliers (evenly spread) are probed, so the cost stays
 * O(k_planar_trials n + k_echo_probes n). */
static int planar_model(const rctx *C, const double *F)
{
    double H[9], Hi[9], p[4], thr2 = k_plane_tol2 * C->t2;
    size_t i, in = 0, off = 0, seen = 0, step, probes = 0;
    echo_tally T = {0, 0, 0};
    int o;
    if (!planar_plane(C, F, thr2, H)) return 0;
    epr_k_m3_adj(H, Hi);
    for (i = 0; i < C->n; i++)
        if (planar_role(C, F, H, thr2, &C->m[i], p, &o)) { in++; off += (size_t)o; }
    if (off < k_planar_off_min || (double)off < k_planar_off_part * (double)in) return 1;
    step = (off + k_echo_probes - 1) / k_echo_probes;
    for (i = 0; i < C->n; i++) {
        if (!planar_role(C, F, H, thr2, &C->m[i], p, &o) || !o || seen++ % step != 0) continue;
        probes++;
        echo_count(C, F, Hi, i, p, &T);
    }
    return (double)T.own - (double)(T.ctl > T.seg ? T.ctl : T.seg) / ECHO_CTL >
           k_echo_part * (double)probes;
}

/* Pixel F from the normalised Fn; its inliers, measured in pixels (no frame
 * involved), into mask (may be NULL) and *count. An F of rank 1 is
 * degenerate (rank_below_2). */
static epr_status ransac_output(const rctx *C, const double *Fn, unsigned char *mask,
                                double *f, size_t *count)
{
    size_t i, cnt = 0;
    denormalise(&C->N, Fn, f);
    if (!unit_sign(f) || !epr_k_all_finite(f, 9)) return EPR_ERR_NOT_FINITE;
    if (rank_below_2(Fn, f)) return EPR_ERR_DEGENERATE;
    for (i = 0; i < C->n; i++) {
        int in = sampson2_pix_inl(f, &C->m[i]) < C->t2;
        if (mask) mask[i] = (unsigned char)in;
        cnt += (size_t)in;
    }
    if (cnt < 8) {
        if (mask) for (i = 0; i < C->n; i++) mask[i] = 0;
        return EPR_ERR_TOO_FEW_INLIERS;
    }
    *count = cnt;
    return EPR_OK;
}

epr_status epr_fundamental_ransac(const epr_match *m, size_t n, const epr_fundamental_ransac_params *p,
                                  unsigned char *inlier_mask, epr_fundamental_result *out)
{
    epr_fundamental_ransac_params P;
    rctx C;
    search B;
    double f[9];
    size_t cnt, i;
    int it, j;
    epr_status st;
    if (!m || !out) return EPR_ERR_NULL;
    /* Zero until the end: a failed call leaves no stale inlier set behind. */
    if (inlier_mask) for (i = 0; i < n; i++) inlier_mask[i] = 0;
    st = ransac_setup(m, n, p, &P, &C);
    if (EPR_FAILED(st)) return st;
    it = sample_loop(&C, P.max_iterations, &B);
    if (!B.have || B.inl < 8) return EPR_ERR_TOO_FEW_INLIERS;
    C.scratch = inlier_mask;
    final_fit(&C, &P, &B);
    C.scratch = NULL;
    st = planar_model(&C, B.F) ? EPR_ERR_PLANAR : ransac_output(&C, B.F, inlier_mask, f, &cnt);
    if (EPR_FAILED(st)) {
        if (inlier_mask) for (i = 0; i < n; i++) inlier_mask[i] = 0;   /* the scratch too */
        return st;
    }
    for (j = 0; j < 9; j++) out->F.m[j] = f[j];
    out->inliers = cnt;
    out->iterations = it;
    return EPR_OK;
}

epr_status epr_fundamental_ransac_consensus(const epr_match *m, size_t n,
                                            const epr_fundamental_ransac_params *p,
                                            size_t *inliers, int *iterations)
{
    epr_fundamental_ransac_params P;
    rctx C;
    search B;
    int it;
    epr_status st;
    if (!m || !inliers) return EPR_ERR_NULL;
    st = ransac_setup(m, n, p, &P, &C);
    if (EPR_FAILED(st)) return st;
    it = sample_loop(&C, P.max_iterations, &B);
    *inliers = B.have ? B.inl : 0;
    if (iterations) *iterations = it;
    return EPR_OK;
}

/* ------------------------------------------------------------------ */
/* Epipoles                                                              */

static void epipole_sign(double *e, bool *at_inf)
{
    int i, ib = 0;
    double big = 0.0;
    bool inf = fabs(e[2]) <= k_epipole_inf;
    if (at_inf) *at_inf = inf;
    if (!inf) {
        if (e[2] < 0.0) for (i = 0; i < 3; i++) e[i] = -e[i];
        return;
    }
    /* At infinity the sign is free: make the largest component positive. */
    for (i = 0; i < 3; i++) if (fabs(e[i]) > big) { big = fabs(e[i]); ib = i; }
    if (e[ib] < 0.0) for (i = 0; i < 3; i++) e[i] = -e[i];
}

epr_status epr_fundamental_epipoles(const epr_mat3 *F, epr_vec3 *e0, epr_vec3 *e1,
                                    bool *e0_at_inf, bool *e1_at_inf)
{
    double a[3], b[3];
    int i;
    epr_status st;
    if (!F || !e0 || !e1) return EPR_ERR_NULL;
    if (!epr_k_all_finite(F->m, 9)) return EPR_ERR_NOT_FINITE;
    st = null_vectors(F->m, a, b);
    if (EPR_FAILED(st)) return st;
    {
        double na = epr_k_norm_n(a, 3), nb = epr_k_norm_n(b, 3);
        for (i = 0; i < 3; i++) { a[i] /= na; b[i] /= nb; }
    }
    epipole_sign(a, e0_at_inf);
    epipole_sign(b, e1_at_inf);
    for (i = 0; i < 3; i++) { e0->v[i] = a[i]; e1->v[i] = b[i]; }
    return EPR_OK;
}
