/* svd: one-sided cyclic Jacobi SVD (Hestenes) and cyclic Jacobi symmetric
 * eigen-decomposition, for at most EPR_SVD_MAX_COLS columns.
 *
 * Both solvers first scale the input by a power of two (exact) so that its
 * largest entry lies in [0.5, 1): sums of squares can then neither overflow
 * nor lose everything to underflow, whatever the caller's units. The scale
 * is put back on the singular values / eigenvalues at the end.
 */
#include "epirect/svd.h"
#include "kernel/mat3.h"
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

/* Beyond this |zeta|, zeta^2 would overflow; tan(theta) ~ 1/(2 zeta) there. */
static const double k_big_zeta = 1e150;
/* In unit-scaled units, a column of norm <= k_tiny_col has squares near the
 * underflow threshold: its direction and its dot products are unreliable, so
 * it is left out of the rotations, its singular value returned as 0 and its
 * U column rebuilt by completion. The error this allows is <= 1e-140 times the
 * largest entry, far below rounding. */
static const double k_tiny_col = 1e-140;
static const double k_tiny_col2 = 1e-280;
/* Least orthogonality tolerance of a sweep (~4.5 eps): below, rounding of
 * the dot product alone would keep small columns rotating. */
static const double k_orth_tol_min = 1e-15;

/* 1 if the arrays x[nx] and y[ny] share a byte. Comparing pointers into
 * different objects is undefined in C, so the addresses are compared as
 * uintptr_t: implementation-defined, but on every flat-address target
 * (all we build for) exactly the overlap test. */
static int overlap(const double *x, size_t nx, const double *y, size_t ny)
{
    uintptr_t a = (uintptr_t)x, b = (uintptr_t)y;
    return a < b + ny * sizeof(double) && b < a + nx * sizeof(double);
}

/* Power-of-two exponent e with max |x| * 2^-e in [0.5, 1); 0 for all zeros. */
static int unit_exponent(const double *x, size_t n)
{
    double mx = 0.0;
    size_t i;
    int e = 0;
    for (i = 0; i < n; i++)
        if (fabs(x[i]) > mx) mx = fabs(x[i]);
    if (mx == 0.0) return 0;
    (void)frexp(mx, &e);
    return e;
}

/* Smaller root of t^2 + 2 zeta t - 1 = 0: tan of the Jacobi angle (|t| <= 1). */
static double jacobi_tan(double zeta)
{
    double az = fabs(zeta), t;
    if (az > k_big_zeta) t = 0.5 / az;
    else t = 1.0 / (az + sqrt(1.0 + az * az));
    return zeta < 0.0 ? -t : t;
}

static double col_dot(const double *a, size_t m, size_t n, size_t p, size_t q)
{
    double acc = 0.0;
    size_t i;
    for (i = 0; i < m; i++) acc += a[i * n + p] * a[i * n + q];
    return acc;
}

static void swap_cols(double *a, size_t rows, size_t n, size_t p, size_t q)
{
    size_t i;
    for (i = 0; i < rows; i++) {
        double t = a[i * n + p];
        a[i * n + p] = a[i * n + q];
        a[i * n + q] = t;
    }
}

/* Replace column j of U (m x n) by a unit vector orthogonal to the columns
 * flagged in good[]. The start is the basis vector e_k whose row k of the
 * good columns has the smallest norm: its residual^2 is >= 1 - (n-1)/m >= 1/m,
 * so Gram-Schmidt (two passes, for orthogonality to rounding) cannot cancel. */
static void complete_column(double *u, size_t m, size_t n, size_t j, const int *good)
{
    size_t i, k, best = 0, pass;
    double best_r = 0.0, nrm;
    for (i = 0; i < m; i++) {
        double r = 0.0;
        for (k = 0; k < n; k++)
            if (good[k]) r += u[i * n + k] * u[i * n + k];
        if (i == 0 || r < best_r) { best_r = r; best = i; }
    }
    for (i = 0; i < m; i++) u[i * n + j] = (i == best) ? 1.0 : 0.0;
    for (pass = 0; pass < 2; pass++) {
        for (k = 0; k < n; k++) {
            double d;
            if (!good[k] || k == j) continue;
            d = col_dot(u, m, n, k, j);
            for (i = 0; i < m; i++) u[i * n + j] -= d * u[i * n + k];
        }
    }
    nrm = sqrt(col_dot(u, m, n, j, j));
    for (i = 0; i < m; i++) u[i * n + j] /= nrm;
}

/* Columns p, q of the rows x n matrix x <- (c x_p - sn x_q, sn x_p + c x_q). */
static void rotate_cols(double *x, size_t rows, size_t n, size_t p, size_t q, double c, double sn)
{
    size_t i;
    for (i = 0; i < rows; i++) {
        double xp = x[i * n + p], xq = x[i * n + q];
        x[i * n + p] = c * xp - sn * xq;
        x[i * n + q] = sn * xp + c * xq;
    }
}

/* One one-sided Jacobi rotation of columns p, q of a (and of V) unless they
 * are orthogonal to tol already; returns 1 when it rotated. n2[j] and
 * nr[j] hold col_dot(j, j) and its sqrt for every column j (kept up to
 * date here: a column's dot product changes only when it rotates, so the
 * same values as computed afresh at each visit). */
static int svd_rotate_pair(double *a, size_t M, size_t N, double *v, size_t p, size_t q,
                           double tol, double *n2, double *nr)
{
    double alpha = n2[p];
    double beta = n2[q];
    double gamma = col_dot(a, M, N, p, q);
    double zeta, t, c, sn;
    if (alpha <= k_tiny_col2 || beta <= k_tiny_col2 || gamma == 0.0 ||
        fabs(gamma) <= tol * nr[p] * nr[q])
        return 0;
    zeta = (beta - alpha) / (2.0 * gamma);
    t = jacobi_tan(zeta);
    c = 1.0 / sqrt(1.0 + t * t);
    sn = c * t;
    rotate_cols(a, M, N, p, q, c, sn);
    rotate_cols(v, N, N, p, q, c, sn);
    n2[p] = col_dot(a, M, N, p, p); nr[p] = sqrt(n2[p]);
    n2[q] = col_dot(a, M, N, q, q); nr[q] = sqrt(n2[q]);
    return 1;
}

/* Cyclic sweeps until one rotates nothing or cap is hit; returns the sweeps
 * done, *converged set when the last one rotated nothing. */
static int svd_sweeps(double *a, size_t M, size_t N, double *v, int cap, int *converged)
{
    double n2[EPR_SVD_MAX_COLS], nr[EPR_SVD_MAX_COLS];
    int sweep;
    size_t p, q;
    /* Columns p, q count as orthogonal when |a_p.a_q| <= tol |a_p| |a_q|;
     * the dot product's own rounding grows like sqrt(m) eps. */
    double tol = sqrt((double)M) * DBL_EPSILON;
    if (tol < k_orth_tol_min) tol = k_orth_tol_min;
    for (p = 0; p < N; p++) { n2[p] = col_dot(a, M, N, p, p); nr[p] = sqrt(n2[p]); }
    *converged = 0;
    for (sweep = 0; sweep < cap && !*converged; sweep++) {
        int rotated = 0;
        for (p = 0; p + 1 < N; p++)
            for (q = p + 1; q < N; q++) rotated |= svd_rotate_pair(a, M, N, v, p, q, tol, n2, nr);
        if (!rotated) *converged = 1;
    }
    return sweep;
}

/* s = the column norms of a, sorted decreasing (selection sort: n <= 9)
 * with U and V permuted alike; U normalised and the columns of
 * (numerically) zero singular values rebuilt. */
static void svd_finish(double *a, size_t M, size_t N, double *s, double *v)
{
    int good[EPR_SVD_MAX_COLS];
    size_t i, j, p;
    for (j = 0; j < N; j++) s[j] = sqrt(col_dot(a, M, N, j, j));
    for (j = 0; j + 1 < N; j++) {
        size_t best = j;
        for (p = j + 1; p < N; p++)
            if (s[p] > s[best]) best = p;
        if (best != j) {
            double t = s[j]; s[j] = s[best]; s[best] = t;
            swap_cols(a, M, N, j, best);
            swap_cols(v, N, N, j, best);
        }
    }
    for (j = 0; j < N; j++) {
        good[j] = s[j] > k_tiny_col;
        if (!good[j]) {
            s[j] = 0.0;
            continue;
        }
        for (i = 0; i < M; i++) a[i * N + j] /= s[j];
    }
    for (j = 0; j < N; j++) {
        if (good[j]) continue;
        complete_column(a, M, N, j, good);
        good[j] = 1;
    }
}

/* x[i] = x[i] 2^e for i < n; 0 if one overflows. */
static int unscale(double *x, size_t n, int e)
{
    size_t j;
    for (j = 0; j < n; j++) {
        x[j] = ldexp(x[j], e);
        if (!isfinite(x[j])) return 0;
    }
    return 1;
}

static void identity_n(double *v, size_t N)
{
    size_t i;
    for (i = 0; i < N * N; i++) v[i] = (i % (N + 1) == 0) ? 1.0 : 0.0;
}

epr_status epr_svd_jacobi(double *a, int m, int n, double *s, double *v,
                          int max_sweeps, int *sweeps)
{
    size_t M, N, i;
    int e, sweep, converged;

    if (!a || !s || !v) return EPR_ERR_NULL;
    if (n < 1 || n > EPR_SVD_MAX_COLS || m < n || m > INT_MAX / n) return EPR_ERR_SIZE;
    if (max_sweeps < 0) return EPR_ERR_ARG;
    M = (size_t)m;
    N = (size_t)n;
    if (overlap(a, M * N, s, N) || overlap(a, M * N, v, N * N) || overlap(s, N, v, N * N))
        return EPR_ERR_ARG;
    if (!epr_k_all_finite(a, (int)(M * N))) return EPR_ERR_NOT_FINITE;   /* m n <= INT_MAX */

    e = unit_exponent(a, M * N);
    for (i = 0; i < M * N; i++) a[i] = ldexp(a[i], -e);
    identity_n(v, N);
    sweep = svd_sweeps(a, M, N, v, max_sweeps ? max_sweeps : EPR_SVD_MAX_SWEEPS, &converged);
    if (sweeps) *sweeps = sweep;
    svd_finish(a, M, N, s, v);
    if (!unscale(s, N, e)) return EPR_ERR_NOT_FINITE;
    return converged ? EPR_OK : EPR_ERR_NO_CONVERGENCE;
}

/* Scale the upper triangle of a by 2^-*e (max entry in [0.5, 1)) and mirror
 * it; returns the Frobenius norm of the scaled matrix. */
static double eig_prescale(double *a, size_t N, int *e)
{
    double mx = 0.0, fro = 0.0;
    size_t i, j;
    *e = 0;
    for (i = 0; i < N; i++)
        for (j = i; j < N; j++)
            if (fabs(a[i * N + j]) > mx) mx = fabs(a[i * N + j]);
    if (mx > 0.0) (void)frexp(mx, e);
    for (i = 0; i < N; i++)
        for (j = i; j < N; j++) {
            double x = ldexp(a[i * N + j], -*e);
            a[i * N + j] = x;
            a[j * N + i] = x;
            fro += (i == j ? 1.0 : 2.0) * x * x;
        }
    return sqrt(fro);
}

/* One two-sided Jacobi rotation annihilating a_pq (and V updated) unless it
 * is negligible: |a_pq| <= floor_abs, or <= tol sqrt(|a_pp| |a_qq|)
 * (relative accuracy, Demmel-Veselic). Returns 1 when it rotated. rd[j]
 * holds sqrt(|a_jj|) for every j (kept up to date here: a diagonal entry
 * changes only when it rotates). */
static int eig_rotate_pair(double *a, size_t N, double *v, size_t p, size_t q, double tol,
                           double floor_abs, double *rd)
{
    double apq = a[p * N + q], theta, t, c, sn;
    size_t r;
    if (apq == 0.0 || fabs(apq) <= floor_abs || fabs(apq) <= tol * rd[p] * rd[q])
        return 0;
    theta = (a[q * N + q] - a[p * N + p]) / (2.0 * apq);
    t = jacobi_tan(theta);
    c = 1.0 / sqrt(1.0 + t * t);
    sn = c * t;
    a[p * N + p] -= t * apq;
    a[q * N + q] += t * apq;
    a[p * N + q] = 0.0;
    a[q * N + p] = 0.0;
    rd[p] = sqrt(fabs(a[p * N + p]));
    rd[q] = sqrt(fabs(a[q * N + q]));
    for (r = 0; r < N; r++) {
        double x, y;
        if (r == p || r == q) continue;
        x = a[r * N + p];
        y = a[r * N + q];
        a[r * N + p] = a[p * N + r] = c * x - sn * y;
        a[r * N + q] = a[q * N + r] = sn * x + c * y;
    }
    rotate_cols(v, N, N, p, q, c, sn);
    return 1;
}

/* w = diag(a) sorted increasing, V's columns permuted alike. */
static void eig_finish(const double *a, size_t N, double *w, double *v)
{
    size_t j, p;
    for (j = 0; j < N; j++) w[j] = a[j * N + j];
    for (j = 0; j + 1 < N; j++) {
        size_t best = j;
        for (p = j + 1; p < N; p++)
            if (w[p] < w[best]) best = p;
        if (best != j) {
            double t = w[j]; w[j] = w[best]; w[best] = t;
            swap_cols(v, N, N, j, best);
        }
    }
}

epr_status epr_svd_eig_sym(double *a, int n, double *w, double *v,
                           int max_sweeps, int *sweeps)
{
    size_t N, i, j, p, q;
    int e, sweep, cap, converged = 0;
    double tol, floor_abs, fro, rd[EPR_SVD_MAX_COLS];

    if (!a || !w || !v) return EPR_ERR_NULL;
    if (n < 1 || n > EPR_SVD_MAX_COLS) return EPR_ERR_SIZE;
    if (max_sweeps < 0) return EPR_ERR_ARG;
    N = (size_t)n;
    if (overlap(a, N * N, w, N) || overlap(a, N * N, v, N * N) || overlap(w, N, v, N * N))
        return EPR_ERR_ARG;
    /* Only the upper triangle is part of the input. */
    for (i = 0; i < N; i++)
        for (j = i; j < N; j++)
            if (!isfinite(a[i * N + j])) return EPR_ERR_NOT_FINITE;
    cap = max_sweeps ? max_sweeps : EPR_SVD_MAX_SWEEPS;
    fro = eig_prescale(a, N, &e);
    identity_n(v, N);
    /* The norm floor lets exact zero eigenvalues terminate too. */
    tol = (double)N * DBL_EPSILON;
    floor_abs = fro * DBL_EPSILON * DBL_EPSILON;
    for (p = 0; p < N; p++) rd[p] = sqrt(fabs(a[p * N + p]));
    for (sweep = 0; sweep < cap && !converged; sweep++) {
        int rotated = 0;
        for (p = 0; p + 1 < N; p++)
            for (q = p + 1; q < N; q++) rotated |= eig_rotate_pair(a, N, v, p, q, tol, floor_abs, rd);
        if (!rotated) converged = 1;
    }
    if (sweeps) *sweeps = sweep;
    eig_finish(a, N, w, v);
    if (!unscale(w, N, e)) return EPR_ERR_NOT_FINITE;
    return converged ? EPR_OK : EPR_ERR_NO_CONVERGENCE;
}
