/* Tests for the Jacobi SVD and symmetric eigen-solver: seeded random
 * matrices of many shapes, prescribed spectra, rank deficiency, extreme
 * scales, validation and the sweep cap. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "epirect/svd.h"
#include "testutil.h"
/* The known-answer file is compiled into this test under another name, so the
 * test links whether or not the build also adds kat_svd.c to it. */
#define kat_svd kat_svd_in_unit_test
#include "kat_svd.c"
#undef kat_svd

#define MAXM 200
#define NMAX EPR_SVD_MAX_COLS
#define TOL 1e-12

/* Worst figures seen over all checks, printed at the end (for the report). */
static double g_worst_recon, g_worst_orth, g_worst_eig_res, g_worst_eig_orth;
static int g_max_sweeps, g_max_eig_sweeps;
static long g_svd_count, g_eig_count;

/* Frobenius norm without overflow/underflow: scaled by the largest entry. */
static double fro(const double *x, size_t n)
{
    double mx = 0.0, acc = 0.0;
    size_t i;
    for (i = 0; i < n; i++)
        if (fabs(x[i]) > mx) mx = fabs(x[i]);
    if (mx == 0.0) return 0.0;
    for (i = 0; i < n; i++) acc += (x[i] / mx) * (x[i] / mx);
    return mx * sqrt(acc);
}

/* ||Q^T Q - I||_F for the rows x cols matrix q (row-major). */
static double orth_err(const double *q, int rows, int cols)
{
    double e[NMAX * NMAX];
    int i, j, k;
    for (i = 0; i < cols; i++)
        for (j = 0; j < cols; j++) {
            double acc = 0.0;
            for (k = 0; k < rows; k++) acc += q[k * cols + i] * q[k * cols + j];
            e[i * cols + j] = acc - (i == j ? 1.0 : 0.0);
        }
    return fro(e, (size_t)(cols * cols));
}

/* ||A - U diag(s) V^T||_F / ||A||_F (0 for A = 0 if the product is 0 too). */
static double recon_err(const double *a, const double *u, const double *s, const double *v,
                        int m, int n)
{
    static double d[MAXM * NMAX];
    double na;
    int i, j, k;
    for (i = 0; i < m; i++)
        for (j = 0; j < n; j++) {
            double acc = 0.0;
            for (k = 0; k < n; k++) acc += u[i * n + k] * s[k] * v[j * n + k];
            d[i * n + j] = a[i * n + j] - acc;
        }
    na = fro(a, (size_t)(m * n));
    if (na == 0.0) return fro(d, (size_t)(m * n));
    /* Divide by the scale first: the difference may be ~1e-150 and ||A|| ~1e150. */
    for (i = 0; i < m * n; i++) d[i] /= na;
    return fro(d, (size_t)(m * n));
}

/* Random matrix with orthonormal columns (rows x cols, rows >= cols):
 * Gram-Schmidt, two passes, on Gaussian columns. */
static void random_orthonormal(tu_rng *r, double *q, int rows, int cols)
{
    int i, j, k, pass;
    for (i = 0; i < rows * cols; i++) q[i] = tu_gauss(r);
    for (j = 0; j < cols; j++) {
        double nrm = 0.0;
        for (pass = 0; pass < 2; pass++)
            for (k = 0; k < j; k++) {
                double d = 0.0;
                for (i = 0; i < rows; i++) d += q[i * cols + k] * q[i * cols + j];
                for (i = 0; i < rows; i++) q[i * cols + j] -= d * q[i * cols + k];
            }
        for (i = 0; i < rows; i++) nrm += q[i * cols + j] * q[i * cols + j];
        nrm = sqrt(nrm);
        for (i = 0; i < rows; i++) q[i * cols + j] /= nrm;
    }
}

/* a = Q1 diag(sv) Q2^T with random orthonormal Q1 (m x n), Q2 (n x n). */
static void with_singular_values(tu_rng *r, double *a, int m, int n, const double *sv)
{
    static double q1[MAXM * NMAX];
    double q2[NMAX * NMAX];
    int i, j, k;
    random_orthonormal(r, q1, m, n);
    random_orthonormal(r, q2, n, n);
    for (i = 0; i < m; i++)
        for (j = 0; j < n; j++) {
            double acc = 0.0;
            for (k = 0; k < n; k++) acc += q1[i * n + k] * sv[k] * q2[j * n + k];
            a[i * n + j] = acc;
        }
}

static void random_gauss(tu_rng *r, double *a, int count, double scale)
{
    int i;
    for (i = 0; i < count; i++) a[i] = scale * tu_gauss(r);
}

/* Run the SVD on a copy of a and check every documented property. */
static void check_svd(const double *a, int m, int n, const char *what)
{
    static double u[MAXM * NMAX];
    double s[NMAX], v[NMAX * NMAX], re, eu, ev;
    int j, sweeps = -1;
    epr_status st;
    memcpy(u, a, sizeof(double) * (size_t)(m * n));
    st = epr_svd_jacobi(u, m, n, s, v, 0, &sweeps);
    if (st != EPR_OK) fail_msg("%s %dx%d: status %d", what, m, n, (int)st);
    if (sweeps < 1 || sweeps > EPR_SVD_MAX_SWEEPS) fail_msg("%s: sweeps %d", what, sweeps);
    re = recon_err(a, u, s, v, m, n);
    eu = orth_err(u, m, n);
    ev = orth_err(v, n, n);
    g_svd_count++;
    if (re > g_worst_recon) g_worst_recon = re;
    if (eu > g_worst_orth) g_worst_orth = eu;
    if (ev > g_worst_orth) g_worst_orth = ev;
    if (sweeps > g_max_sweeps) g_max_sweeps = sweeps;
    if (!(re <= TOL && eu <= TOL && ev <= TOL))
        fail_msg("%s %dx%d: recon %.3g, |U'U-I| %.3g, |V'V-I| %.3g", what, m, n, re, eu, ev);
    for (j = 0; j < n; j++) {
        if (!(s[j] >= 0.0)) fail_msg("%s: s[%d] = %g", what, j, s[j]);
        if (j > 0 && s[j] > s[j - 1]) fail_msg("%s: s not decreasing at %d", what, j);
    }
}

/* ---- SVD ---- */

static void test_svd_random_shapes(void **state)
{
    static const int shapes[][3] = {   /* m, n, trials */
        {1, 1, 200}, {2, 1, 200}, {7, 1, 200}, {2, 2, 300}, {3, 3, 500}, {4, 3, 300},
        {5, 5, 300}, {8, 8, 300}, {9, 9, 500}, {10, 9, 300}, {12, 9, 300}, {20, 4, 200},
        {50, 7, 100}, {100, 9, 200}, {200, 9, 50},
    };
    static double a[MAXM * NMAX];
    tu_rng r;
    size_t k;
    int t;
    (void)state;
    tu_seed(&r, 1);
    for (k = 0; k < sizeof shapes / sizeof shapes[0]; k++)
        for (t = 0; t < shapes[k][2]; t++) {
            random_gauss(&r, a, shapes[k][0] * shapes[k][1], 1.0);
            check_svd(a, shapes[k][0], shapes[k][1], "gauss");
        }
}

static void test_svd_prescribed_spectrum(void **state)
{
    static double a[MAXM * NMAX];
    static const int shapes[][2] = {{3, 3}, {9, 9}, {40, 9}, {9, 6}};
    tu_rng r;
    size_t k;
    int t, j;
    (void)state;
    tu_seed(&r, 2);
    for (k = 0; k < sizeof shapes / sizeof shapes[0]; k++) {
        int m = shapes[k][0], n = shapes[k][1];
        for (t = 0; t < 200; t++) {
            static double u[MAXM * NMAX];
            double sv[NMAX], s[NMAX], v[NMAX * NMAX];
            /* decreasing; kinds: spread over 1e-10..1, clustered, repeated */
            for (j = 0; j < n; j++) {
                switch (t % 3) {
                case 0: sv[j] = pow(10.0, -10.0 * j / (n > 1 ? n - 1 : 1)); break;
                case 1: sv[j] = 1.0 + 1e-9 * (n - j); break;
                default: sv[j] = (j < n / 2) ? 3.0 : 0.5; break;
                }
            }
            with_singular_values(&r, a, m, n, sv);
            check_svd(a, m, n, "prescribed");
            memcpy(u, a, sizeof(double) * (size_t)(m * n));
            assert_int_equal(epr_svd_jacobi(u, m, n, s, v, 0, NULL), EPR_OK);
            for (j = 0; j < n; j++)
                if (!(fabs(s[j] - sv[j]) <= TOL * sv[0]))
                    fail_msg("%dx%d kind %d: s[%d] = %.17g expected %.17g", m, n, t % 3, j, s[j], sv[j]);
        }
    }
}

static void test_svd_rank_deficient(void **state)
{
    static double a[MAXM * NMAX], b[MAXM * NMAX];
    static const int shapes[][2] = {{3, 3}, {8, 8}, {9, 9}, {9, 9}, {100, 9}, {5, 2}};
    tu_rng r;
    size_t k;
    int rank, t, i, j, l;
    (void)state;
    tu_seed(&r, 3);
    for (k = 0; k < sizeof shapes / sizeof shapes[0]; k++) {
        int m = shapes[k][0], n = shapes[k][1];
        for (rank = 0; rank < n; rank++)
            for (t = 0; t < 20; t++) {
                static double u[MAXM * NMAX];
                double c[NMAX * NMAX], s[NMAX], v[NMAX * NMAX];
                /* a = B C, B m x rank, C rank x n */
                random_gauss(&r, b, m * rank, 1.0);
                random_gauss(&r, c, rank * n, 1.0);
                for (i = 0; i < m; i++)
                    for (j = 0; j < n; j++) {
                        double acc = 0.0;
                        for (l = 0; l < rank; l++) acc += b[i * rank + l] * c[l * n + j];
                        a[i * n + j] = acc;
                    }
                check_svd(a, m, n, "rank-deficient");
                memcpy(u, a, sizeof(double) * (size_t)(m * n));
                assert_int_equal(epr_svd_jacobi(u, m, n, s, v, 0, NULL), EPR_OK);
                for (j = rank; j < n; j++)
                    if (!(s[j] <= 1e-13 * (rank ? s[0] : 1.0)))
                        fail_msg("%dx%d rank %d: s[%d] = %g (s0 %g)", m, n, rank, j, s[j], s[0]);
                /* V's trailing columns span the null space: ||A v_j|| ~ 0 */
                for (j = rank; j < n; j++) {
                    double av[MAXM];
                    for (i = 0; i < m; i++) {
                        double acc = 0.0;
                        for (l = 0; l < n; l++) acc += a[i * n + l] * v[l * n + j];
                        av[i] = acc;
                    }
                    assert_true(fro(av, (size_t)m) <= 1e-13 * (fro(a, (size_t)(m * n)) + 1e-300));
                }
            }
    }
}

static void test_svd_special(void **state)
{
    double a[9 * 9], u[9 * 9], s[9], v[81];
    int i, j;
    (void)state;
    /* Zero matrix: s = 0, U completed to an orthonormal set, V = I. */
    memset(a, 0, sizeof a);
    check_svd(a, 9, 9, "zero");
    memcpy(u, a, sizeof a);
    assert_int_equal(epr_svd_jacobi(u, 9, 9, s, v, 0, NULL), EPR_OK);
    for (j = 0; j < 9; j++) assert_true(s[j] == 0.0);
    /* Identical columns: rank 1, s0 = sqrt(n) |col|. */
    for (i = 0; i < 9; i++)
        for (j = 0; j < 4; j++) a[i * 4 + j] = (double)(i + 1);
    check_svd(a, 9, 4, "equal columns");
    memcpy(u, a, sizeof(double) * 36);
    assert_int_equal(epr_svd_jacobi(u, 9, 4, s, v, 0, NULL), EPR_OK);
    assert_true(fabs(s[0] - sqrt(4.0 * 285.0)) <= 1e-13 * s[0]);
    /* A zero column in the middle and a 1 x 1 negative matrix. */
    for (i = 0; i < 27; i++) a[i] = (i % 3 == 1) ? 0.0 : (double)(i * i % 7) - 3.0;
    check_svd(a, 9, 3, "zero column");
    a[0] = -2.5;
    memcpy(u, a, sizeof(double));
    assert_int_equal(epr_svd_jacobi(u, 1, 1, s, v, 0, NULL), EPR_OK);
    assert_true(s[0] == 2.5 && fabs(u[0] * v[0] + 1.0) == 0.0);
    /* Diagonal with unsorted entries: exact values, sorted. */
    memset(a, 0, sizeof a);
    a[0] = 1; a[4] = -7; a[8] = 3;
    memcpy(u, a, sizeof(double) * 9);
    assert_int_equal(epr_svd_jacobi(u, 3, 3, s, v, 0, NULL), EPR_OK);
    assert_true(s[0] == 7 && s[1] == 3 && s[2] == 1);
    check_svd(a, 3, 3, "diagonal");
}

static void test_svd_scaling(void **state)
{
    static double a[MAXM * NMAX];
    static const double scales[] = {1e-300, 1e-150, 1e-20, 1e20, 1e150, 1e300};
    static const int shapes[][2] = {{3, 3}, {9, 9}, {100, 9}};
    tu_rng r;
    size_t k, q;
    int t, i, j;
    (void)state;
    tu_seed(&r, 4);
    for (q = 0; q < sizeof scales / sizeof scales[0]; q++)
        for (k = 0; k < sizeof shapes / sizeof shapes[0]; k++)
            for (t = 0; t < 30; t++) {
                int m = shapes[k][0], n = shapes[k][1];
                random_gauss(&r, a, m * n, scales[q]);
                check_svd(a, m, n, "uniform scale");
            }
    /* Badly scaled within one matrix: columns (and rows) spread over
     * 1e-150 .. 1e150. Accuracy is relative to ||A||, U must stay orthonormal. */
    for (k = 0; k < sizeof shapes / sizeof shapes[0]; k++)
        for (t = 0; t < 60; t++) {
            int m = shapes[k][0], n = shapes[k][1];
            double cs[NMAX], rs[MAXM];
            for (j = 0; j < n; j++) cs[j] = pow(10.0, tu_uniform(&r, -150, 150));
            for (i = 0; i < m; i++) rs[i] = (t & 1) ? pow(10.0, tu_uniform(&r, -150, 150)) : 1.0;
            for (i = 0; i < m; i++)
                for (j = 0; j < n; j++) a[i * n + j] = tu_gauss(&r) * cs[j] * rs[i];
            check_svd(a, m, n, "graded");
        }
}

static void test_svd_validation(void **state)
{
    double a[100], s[9], v[81];
    int i, sweeps = 12345;
    (void)state;
    for (i = 0; i < 100; i++) a[i] = (double)(i % 11) - 5.0;
    assert_int_equal(epr_svd_jacobi(NULL, 3, 3, s, v, 0, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_svd_jacobi(a, 3, 3, NULL, v, 0, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_svd_jacobi(a, 3, 3, s, NULL, 0, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_svd_jacobi(a, 8, 9, s, v, 0, NULL), EPR_ERR_SIZE);   /* m < n */
    assert_int_equal(epr_svd_jacobi(a, 10, 10, s, v, 0, NULL), EPR_ERR_SIZE); /* n > 9 */
    assert_int_equal(epr_svd_jacobi(a, 3, 0, s, v, 0, NULL), EPR_ERR_SIZE);
    assert_int_equal(epr_svd_jacobi(a, 0, 0, s, v, 0, NULL), EPR_ERR_SIZE);
    assert_int_equal(epr_svd_jacobi(a, -3, 2, s, v, 0, NULL), EPR_ERR_SIZE);
    assert_int_equal(epr_svd_jacobi(a, 3, -1, s, v, 0, NULL), EPR_ERR_SIZE);
    assert_int_equal(epr_svd_jacobi(a, 0x7fffffff, 9, s, v, 0, NULL), EPR_ERR_SIZE);
    assert_int_equal(epr_svd_jacobi(a, 3, 3, s, v, -1, &sweeps), EPR_ERR_ARG);
    assert_int_equal(sweeps, 12345);
    for (i = 0; i < 9; i++) {
        double keep = a[i];
        a[i] = (i & 1) ? NAN : -INFINITY;
        assert_int_equal(epr_svd_jacobi(a, 3, 3, s, v, 0, NULL), EPR_ERR_NOT_FINITE);
        a[i] = keep;
    }
    /* The input is untouched when rejected. */
    for (i = 0; i < 100; i++) assert_true(a[i] == (double)(i % 11) - 5.0);
    /* Finite input whose singular value exceeds DBL_MAX: 2 * 1.5e308. */
    for (i = 0; i < 4; i++) a[i] = 1.5e308;
    assert_int_equal(epr_svd_jacobi(a, 4, 1, s, v, 0, NULL), EPR_ERR_NOT_FINITE);
    /* ... while just below it is fine. */
    for (i = 0; i < 4; i++) a[i] = 0.8e308;
    assert_int_equal(epr_svd_jacobi(a, 4, 1, s, v, 0, NULL), EPR_OK);
    assert_true(fabs(s[0] / 1.6e308 - 1.0) <= 1e-15 && fabs(a[0] - 0.5) <= 1e-15);
}

static void test_svd_sweep_cap(void **state)
{
    double a[81], u[81], s[9], v[81];
    tu_rng r;
    int sweeps = -1, t;
    (void)state;
    tu_seed(&r, 5);
    for (t = 0; t < 20; t++) {
        random_gauss(&r, a, 81, 1.0);
        memcpy(u, a, sizeof a);
        /* One sweep cannot both rotate and confirm convergence. */
        assert_int_equal(epr_svd_jacobi(u, 9, 9, s, v, 1, &sweeps), EPR_ERR_NO_CONVERGENCE);
        assert_int_equal(sweeps, 1);
        /* The last iterate is still a valid factorisation (rotations are orthogonal). */
        assert_true(recon_err(a, u, s, v, 9, 9) <= TOL);
        assert_true(orth_err(v, 9, 9) <= TOL);
        memcpy(u, a, sizeof a);
        assert_int_equal(epr_svd_jacobi(u, 9, 9, s, v, 0, &sweeps), EPR_OK);
        assert_true(sweeps >= 2 && sweeps <= 20);
    }
}

/* ---- symmetric eigen-decomposition ---- */

static void check_eig(const double *a_full, int n, const char *what, const double *expect)
{
    double a[NMAX * NMAX], w[NMAX], v[NMAX * NMAX], res[NMAX * NMAX];
    int i, j, k, sweeps = -1;
    double na, er, eo;
    epr_status st;
    /* Only the upper triangle may be read: poison the strict lower one. */
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) a[i * n + j] = (j >= i) ? a_full[i * n + j] : NAN;
    st = epr_svd_eig_sym(a, n, w, v, 0, &sweeps);
    if (st != EPR_OK) fail_msg("%s n=%d: status %d", what, n, (int)st);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double acc = 0.0;
            for (k = 0; k < n; k++) acc += a_full[i * n + k] * v[k * n + j];
            res[i * n + j] = acc - v[i * n + j] * w[j];
        }
    na = fro(a_full, (size_t)(n * n));
    if (na > 0)
        for (i = 0; i < n * n; i++) res[i] /= na;
    er = fro(res, (size_t)(n * n));
    eo = orth_err(v, n, n);
    g_eig_count++;
    if (er > g_worst_eig_res) g_worst_eig_res = er;
    if (eo > g_worst_eig_orth) g_worst_eig_orth = eo;
    if (sweeps > g_max_eig_sweeps) g_max_eig_sweeps = sweeps;
    if (!(er <= TOL && eo <= TOL))
        fail_msg("%s n=%d: |AV - VW|/|A| %.3g, |V'V-I| %.3g", what, n, er, eo);
    for (j = 1; j < n; j++)
        if (w[j] < w[j - 1]) fail_msg("%s: eigenvalues not increasing at %d", what, j);
    if (expect)
        for (j = 0; j < n; j++)
            if (!(fabs(w[j] - expect[j]) <= TOL * (na > 0 ? na : 1.0)))
                fail_msg("%s n=%d: w[%d] = %.17g expected %.17g", what, n, j, w[j], expect[j]);
}

static void test_eig_random(void **state)
{
    double b[NMAX * NMAX], a[NMAX * NMAX];
    tu_rng r;
    int n, t, i, j, k;
    (void)state;
    tu_seed(&r, 6);
    for (n = 1; n <= NMAX; n++)
        for (t = 0; t < 300; t++) {
            random_gauss(&r, b, n * n, 1.0);
            /* symmetric indefinite, then positive semi-definite B^T B */
            for (i = 0; i < n; i++)
                for (j = 0; j < n; j++) a[i * n + j] = b[i * n + j] + b[j * n + i];
            check_eig(a, n, "symmetric", NULL);
            for (i = 0; i < n; i++)
                for (j = 0; j < n; j++) {
                    double acc = 0.0;
                    for (k = 0; k < n; k++) acc += b[k * n + i] * b[k * n + j];
                    a[i * n + j] = acc;
                }
            check_eig(a, n, "gram", NULL);
        }
}

static void test_eig_prescribed(void **state)
{
    double q[NMAX * NMAX], a[NMAX * NMAX], lam[NMAX];
    static const double scales[] = {1.0, 1e-150, 1e150, 1e-300, 1e300};
    tu_rng r;
    int n, t, i, j, k;
    size_t sc;
    (void)state;
    tu_seed(&r, 7);
    for (sc = 0; sc < sizeof scales / sizeof scales[0]; sc++)
        for (n = 1; n <= NMAX; n++)
            for (t = 0; t < 60; t++) {
                /* increasing: distinct, repeated (with zeros), or clustered */
                for (j = 0; j < n; j++) {
                    switch (t % 3) {
                    case 0: lam[j] = -4.0 + 8.0 * j / n; break;
                    case 1: lam[j] = (j < n / 3) ? -1.0 : (j < 2 * n / 3 ? 0.0 : 2.0); break;
                    default: lam[j] = 1.0 + 1e-10 * j; break;
                    }
                    lam[j] *= scales[sc];
                }
                random_orthonormal(&r, q, n, n);
                for (i = 0; i < n; i++)
                    for (j = 0; j < n; j++) {
                        double acc = 0.0;
                        for (k = 0; k < n; k++) acc += q[i * n + k] * lam[k] * q[j * n + k];
                        a[i * n + j] = acc;
                    }
                /* exact symmetry, as the solver assumes */
                for (i = 0; i < n; i++)
                    for (j = 0; j < i; j++) a[i * n + j] = a[j * n + i];
                check_eig(a, n, "prescribed", lam);
            }
}

static void test_eig_special(void **state)
{
    double a[81], w[9], v[81];
    static const double e[3] = {-1, 2, 5};
    int i;
    (void)state;
    memset(a, 0, sizeof a);
    check_eig(a, 9, "zero", NULL);
    a[0] = 5; a[4] = -1; a[8] = 2;
    check_eig(a, 3, "diagonal", e);
    /* [[0,1],[1,0]]: eigenvalues -1, 1 */
    a[0] = 0; a[1] = 1; a[2] = 1; a[3] = 0;
    assert_int_equal(epr_svd_eig_sym(a, 2, w, v, 0, NULL), EPR_OK);
    assert_true(fabs(w[0] + 1) <= 1e-15 && fabs(w[1] - 1) <= 1e-15);
    /* 1 x 1 */
    a[0] = -3.25;
    assert_int_equal(epr_svd_eig_sym(a, 1, w, v, 0, NULL), EPR_OK);
    assert_true(w[0] == -3.25 && v[0] == 1.0);
    /* Second-difference matrix, n = 9: w_k = 2 - 2 cos(k pi / 10). */
    {
        double t[81], ex[9];
        memset(t, 0, sizeof t);
        for (i = 0; i < 9; i++) {
            t[i * 9 + i] = 2;
            if (i + 1 < 9) t[i * 9 + i + 1] = t[(i + 1) * 9 + i] = -1;
            ex[i] = 2.0 - 2.0 * cos((i + 1) * 3.14159265358979323846 / 10.0);
        }
        check_eig(t, 9, "second difference", ex);
    }
}

static void test_eig_matches_svd(void **state)
{
    /* eig(A^T A) = s^2 (reversed order), on random 20 x 9 */
    double a[180], u[180], s[9], v[81], g[81], w[9], ve[81];
    tu_rng r;
    int t, i, j, k;
    (void)state;
    tu_seed(&r, 8);
    for (t = 0; t < 100; t++) {
        random_gauss(&r, a, 180, 1.0);
        for (i = 0; i < 9; i++)
            for (j = 0; j < 9; j++) {
                double acc = 0.0;
                for (k = 0; k < 20; k++) acc += a[k * 9 + i] * a[k * 9 + j];
                g[i * 9 + j] = acc;
            }
        memcpy(u, a, sizeof a);
        assert_int_equal(epr_svd_jacobi(u, 20, 9, s, v, 0, NULL), EPR_OK);
        assert_int_equal(epr_svd_eig_sym(g, 9, w, ve, 0, NULL), EPR_OK);
        for (j = 0; j < 9; j++)
            assert_true(fabs(w[8 - j] - s[j] * s[j]) <= 1e-12 * s[0] * s[0]);
    }
}

static void test_eig_validation(void **state)
{
    double a[100], w[9], v[81];
    int i, j, sweeps = 777;
    tu_rng r;
    (void)state;
    for (i = 0; i < 100; i++) a[i] = 1.0;
    assert_int_equal(epr_svd_eig_sym(NULL, 3, w, v, 0, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_svd_eig_sym(a, 3, NULL, v, 0, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_svd_eig_sym(a, 3, w, NULL, 0, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_svd_eig_sym(a, 0, w, v, 0, NULL), EPR_ERR_SIZE);
    assert_int_equal(epr_svd_eig_sym(a, -1, w, v, 0, NULL), EPR_ERR_SIZE);
    assert_int_equal(epr_svd_eig_sym(a, 10, w, v, 0, NULL), EPR_ERR_SIZE);
    assert_int_equal(epr_svd_eig_sym(a, 3, w, v, -2, &sweeps), EPR_ERR_ARG);
    assert_int_equal(sweeps, 777);
    /* NaN/Inf in the upper triangle (diagonal included) is rejected. */
    for (i = 0; i < 3; i++)
        for (j = i; j < 3; j++) {
            a[i * 3 + j] = (i == j) ? INFINITY : NAN;
            assert_int_equal(epr_svd_eig_sym(a, 3, w, v, 0, NULL), EPR_ERR_NOT_FINITE);
            a[i * 3 + j] = 1.0;
        }
    /* Sweep cap: one sweep on a random 9 x 9 cannot confirm convergence. */
    tu_seed(&r, 9);
    for (i = 0; i < 81; i++) a[i] = tu_gauss(&r);
    assert_int_equal(epr_svd_eig_sym(a, 9, w, v, 1, &sweeps), EPR_ERR_NO_CONVERGENCE);
    assert_int_equal(sweeps, 1);
}

/* Overlapping a / s / v (or a / w / v) is refused with EPR_ERR_ARG before a
 * is touched; adjacent (non-overlapping) slices of one array are fine. */
static void test_overlap_rejected(void **state)
{
    double buf[9 + 3 + 9], a0[9] = {4, 1, 0, 1, 3, 1, 0, 1, 2}, copy[9];
    double s[3], v[9];
    int i;
    (void)state;
    for (i = 0; i < 9; i++) buf[i] = a0[i];
    memcpy(copy, buf, sizeof copy);
    /* s == a, s inside a, v overlapping a's tail, v overlapping s. */
    assert_int_equal(epr_svd_jacobi(buf, 3, 3, buf, v, 0, NULL), EPR_ERR_ARG);
    assert_int_equal(epr_svd_jacobi(buf, 3, 3, buf + 4, v, 0, NULL), EPR_ERR_ARG);
    assert_int_equal(epr_svd_jacobi(buf, 3, 3, s, buf + 8, 0, NULL), EPR_ERR_ARG);
    assert_int_equal(epr_svd_jacobi(buf, 3, 3, buf + 9, buf + 11, 0, NULL), EPR_ERR_ARG);
    assert_int_equal(epr_svd_jacobi(buf, 3, 3, s, s, 0, NULL), EPR_ERR_ARG);
    assert_memory_equal(buf, copy, sizeof copy);
    assert_int_equal(epr_svd_eig_sym(buf, 3, buf, v, 0, NULL), EPR_ERR_ARG);
    assert_int_equal(epr_svd_eig_sym(buf, 3, s, buf + 1, 0, NULL), EPR_ERR_ARG);
    assert_int_equal(epr_svd_eig_sym(buf, 3, buf + 9, buf + 11, 0, NULL), EPR_ERR_ARG);
    assert_memory_equal(buf, copy, sizeof copy);
    /* Adjacent slices of one buffer: a = buf[0..8], s = buf[9..11], v = buf[12..20]. */
    assert_int_equal(epr_svd_jacobi(buf, 3, 3, buf + 9, buf + 12, 0, NULL), EPR_OK);
    assert_true(buf[9] >= buf[10] && buf[10] >= buf[11] && buf[11] > 0.0);
    memcpy(buf, a0, sizeof a0);
    assert_int_equal(epr_svd_eig_sym(buf, 3, buf + 9, buf + 12, 0, NULL), EPR_OK);
    assert_true(buf[9] <= buf[10] && buf[10] <= buf[11] && buf[9] > 0.0);
}

static void test_kat(void **state)
{
    (void)state;
    assert_int_equal(kat_svd_in_unit_test(stderr), 0);
}

/* The figures come from every test that checks a factorisation: run them
 * all again from zero here, so the figures do not depend on which tests
 * ran before (each test seeds its own generator). */
static void test_report_figures(void **state)
{
    g_worst_recon = g_worst_orth = g_worst_eig_res = g_worst_eig_orth = 0.0;
    g_max_sweeps = g_max_eig_sweeps = 0;
    g_svd_count = g_eig_count = 0;
    test_svd_random_shapes(state);
    test_svd_prescribed_spectrum(state);
    test_svd_rank_deficient(state);
    test_svd_special(state);
    test_svd_scaling(state);
    test_svd_validation(state);
    test_svd_sweep_cap(state);
    test_eig_random(state);
    test_eig_prescribed(state);
    test_eig_special(state);
    test_eig_matches_svd(state);
    test_eig_validation(state);
    test_overlap_rejected(state);
    print_message("svd: %ld factorisations, worst ||A-USV'||/||A|| %.3g, worst ||Q'Q-I|| %.3g, "
                  "max sweeps %d\n", g_svd_count, g_worst_recon, g_worst_orth, g_max_sweeps);
    print_message("eig: %ld decompositions, worst ||AV-VW||/||A|| %.3g, worst ||V'V-I|| %.3g, "
                  "max sweeps %d\n", g_eig_count, g_worst_eig_res, g_worst_eig_orth, g_max_eig_sweeps);
    assert_true(g_svd_count > 0 && g_eig_count > 0);
}

/* ---- the same bits as the plain cyclic order ----------------------------- */

/* FNV-1a over bytes. */
static uint64_t bits_hash(uint64_t h, const void *p, size_t n)
{
    const unsigned char *c = (const unsigned char *)p;
    while (n--) { h ^= *c++; h *= 1099511628211ull; }
    return h;
}

/* Every output bit (values, vectors, U, sweeps, status) of both solvers
 * on seeded inputs of the 8-point fits' shapes (the QR's triangular R,
 * 10 x 9 rows, normal matrices) and others. The golden values are those
 * of the row-by-row cyclic sweeps with every dot product and sqrt
 * computed afresh at each visit (the code before its norms were kept):
 * keeping them, or specialising the 9 x 9 loops, must not move a bit.
 * Only IEEE +, -, *, /, sqrt, ldexp, frexp: the same on every target. */
static void test_bits_golden(void **state)
{
    static const int shapes[6][2] = {{9, 9}, {10, 9}, {9, 9}, {5, 3}, {4, 4}, {7, 2}};
    tu_rng g;
    uint64_t hs = 1469598103934665603ull, he = hs;
    int t, i, j;
    (void)state;
    tu_seed(&g, 0x5bd1);
    for (t = 0; t < 120; t++) {
        int m = shapes[t % 6][0], n = shapes[t % 6][1], sw = -1, k;
        double a[90], s[9], v[81], b[81], w[9];
        epr_status st;
        for (i = 0; i < m * n; i++) a[i] = tu_uniform(&g, -1.0, 1.0);
        if (t % 6 == 0)   /* upper triangular, like the streaming QR's R */
            for (i = 0; i < m; i++) for (j = 0; j < i; j++) a[i * n + j] = 0.0;
        for (i = 0; i < n; i++)   /* b = a^T a, plus a shift for indefinite ones */
            for (j = 0; j < n; j++) {
                double x = 0.0;
                for (k = 0; k < m; k++) x += a[k * n + i] * a[k * n + j];
                b[i * n + j] = x - (i == j && t % 4 == 1 ? 0.5 : 0.0);
            }
        st = epr_svd_jacobi(a, m, n, s, v, 0, &sw);
        hs = bits_hash(hs, &st, sizeof st); hs = bits_hash(hs, &sw, sizeof sw);
        hs = bits_hash(hs, a, sizeof(double) * (size_t)(m * n));
        hs = bits_hash(hs, s, sizeof(double) * (size_t)n);
        hs = bits_hash(hs, v, sizeof(double) * (size_t)(n * n));
        st = epr_svd_eig_sym(b, n, w, v, 0, &sw);
        he = bits_hash(he, &st, sizeof st); he = bits_hash(he, &sw, sizeof sw);
        he = bits_hash(he, w, sizeof(double) * (size_t)n);
        he = bits_hash(he, v, sizeof(double) * (size_t)(n * n));
    }
    if (hs != 0x464bcb9b4376ea38ull || he != 0xd95c2a4d0e06bec9ull)
        printf("svd bits 0x%016llxull, eig bits 0x%016llxull\n", (unsigned long long)hs,
               (unsigned long long)he);
    assert_true(hs == 0x464bcb9b4376ea38ull);
    assert_true(he == 0xd95c2a4d0e06bec9ull);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_svd_random_shapes),
        cmocka_unit_test(test_svd_prescribed_spectrum),
        cmocka_unit_test(test_svd_rank_deficient),
        cmocka_unit_test(test_svd_special),
        cmocka_unit_test(test_svd_scaling),
        cmocka_unit_test(test_svd_validation),
        cmocka_unit_test(test_svd_sweep_cap),
        cmocka_unit_test(test_eig_random),
        cmocka_unit_test(test_eig_prescribed),
        cmocka_unit_test(test_eig_special),
        cmocka_unit_test(test_eig_matches_svd),
        cmocka_unit_test(test_eig_validation),
        cmocka_unit_test(test_overlap_rejected),
        cmocka_unit_test(test_kat),
        cmocka_unit_test(test_report_figures),
        cmocka_unit_test(test_bits_golden),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
