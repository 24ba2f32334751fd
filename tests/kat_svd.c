/* Known answers for epr_svd_jacobi and epr_svd_eig_sym. Expected singular values
 * and eigenvalues were computed once with mpmath (svd_r / eigsy at 60 digits)
 * on the exact double inputs below and rounded to 17 significant digits.
 * Besides the values, each case checks the factorisation itself
 * (reconstruction, orthogonality), all to 1e-12 relative to the largest
 * singular value / eigenvalue magnitude: tight enough to catch a wrong
 * rotation, loose enough for host vs Cortex-M4 libm. */
#include "kat_svd.h"
#include "epirect/svd.h"
#include <math.h>

#define KAT_MAXM 10
#define KAT_MAXN 9

typedef struct kat_svd_case {
    const char *name;
    int m, n;
    double a[KAT_MAXM * KAT_MAXN];
    double s[KAT_MAXN];
} kat_svd_case;

static const kat_svd_case k_svd_cases[] = {
    {"3x2", 3, 2, {3, 0, 4, 5, 0, 0}, {6.7082039324993694, 2.2360679774997898}},
    {"4x3", 4, 3, {1, 2, 3, 4, 5, 6, 7, 8, 10, -1, 0.5, 2},
     {17.453925186009009, 2.1364194231917968, 0.21495964600171641}},
    {"hilbert5", 5, 5,
     {1, 0.5, 0.33333333333333331, 0.25, 0.20000000000000001,
      0.5, 0.33333333333333331, 0.25, 0.20000000000000001, 0.16666666666666666,
      0.33333333333333331, 0.25, 0.20000000000000001, 0.16666666666666666, 0.14285714285714285,
      0.25, 0.20000000000000001, 0.16666666666666666, 0.14285714285714285, 0.125,
      0.20000000000000001, 0.16666666666666666, 0.14285714285714285, 0.125, 0.1111111111111111},
     {1.5670506910982307, 0.20853421861101334, 0.011407491623419802,
      0.00030589804015118541, 3.2879287721758157e-06}},
    /* Rows of the 8-point design matrix for ten fixed matches. */
    {"eightpoint10x9", 10, 9,
     {0.024, -0.10000000000000001, 0.20000000000000001, -0.053999999999999999, 0.22500000000000001, -0.45000000000000001, 0.12, -0.5, 1,
      0.76000000000000001, 0.28499999999999998, 0.94999999999999996, 0.22400000000000003, 0.084000000000000005, 0.28000000000000003, 0.80000000000000004, 0.29999999999999999, 1,
      0.29999999999999999, -0.34999999999999998, -0.5, -0.432, 0.504, 0.71999999999999997, -0.59999999999999998, 0.69999999999999996, 1,
      0.0085000000000000006, 0.0085000000000000006, 0.17000000000000001, 0.0030000000000000001, 0.0030000000000000001, 0.059999999999999998, 0.050000000000000003, 0.050000000000000003, 1,
      0.73799999999999999, 0.65600000000000003, -0.81999999999999995, 0.71100000000000008, 0.63200000000000012, -0.79000000000000004, -0.90000000000000002, -0.80000000000000004, 1,
      0.20800000000000002, -0.46800000000000003, 0.52000000000000002, -0.35200000000000004, 0.79200000000000004, -0.88, 0.40000000000000002, -0.90000000000000002, 1,
      0.053999999999999999, -0.017999999999999999, -0.17999999999999999, -0.035999999999999997, 0.012, 0.12, -0.29999999999999999, 0.10000000000000001, 1,
      0.52800000000000002, 0.52800000000000002, 0.80000000000000004, 0.42900000000000005, 0.42900000000000005, 0.65000000000000002, 0.66000000000000003, 0.66000000000000003, 1,
      -0.001, -0.0034999999999999996, 0.01, 0.033000000000000002, 0.11549999999999999, -0.33000000000000002, -0.10000000000000001, -0.34999999999999998, 1,
      0.097500000000000003, 0.35100000000000003, 0.39000000000000001, 0.22750000000000001, 0.81900000000000006, 0.91000000000000003, 0.25, 0.90000000000000002, 1},
     {3.5965585784257952, 2.8310761134822733, 2.0962700095686082, 1.5456510153213778,
      0.88729079367482622, 0.64386821591412369, 0.031627813296573264, 0.00895460095273614,
      0.0034902699706202654}},
    /* Rank 1: two zero singular values, U still orthonormal. */
    {"rank1", 3, 3, {1, 2, 3, 2, 4, 6, -1, -2, -3}, {9.1651513899116797, 0, 0}},
};

typedef struct kat_eig_case {
    const char *name;
    int n;
    double a[KAT_MAXN * KAT_MAXN];
    double w[KAT_MAXN];
} kat_eig_case;

static const kat_eig_case k_eig_cases[] = {
    {"sym4", 4, {4, 1, -2, 0.5, 1, 3, 0, 1, -2, 0, 5, -1, 0.5, 1, -1, 2},
     {1.0471386409290875, 2.3609454269745442, 3.6025744003397633, 6.9893415317566054}},
    {"second_difference9", 9,
     {2, -1, 0, 0, 0, 0, 0, 0, 0,  -1, 2, -1, 0, 0, 0, 0, 0, 0,  0, -1, 2, -1, 0, 0, 0, 0, 0,
      0, 0, -1, 2, -1, 0, 0, 0, 0,  0, 0, 0, -1, 2, -1, 0, 0, 0,  0, 0, 0, 0, -1, 2, -1, 0, 0,
      0, 0, 0, 0, 0, -1, 2, -1, 0,  0, 0, 0, 0, 0, 0, -1, 2, -1,  0, 0, 0, 0, 0, 0, 0, -1, 2},
     {0.097886967409692854, 0.38196601125010515, 0.82442949541505373, 1.3819660112501051, 2,
      2.6180339887498949, 3.1755705045849463, 3.6180339887498949, 3.9021130325903073}},
};

static const double k_tol = 1e-12;

/* max |Q^T Q - I| for a rows x cols row-major matrix */
static double kat_orth(const double *q, int rows, int cols)
{
    double worst = 0.0;
    int i, j, k;
    for (i = 0; i < cols; i++)
        for (j = 0; j < cols; j++) {
            double acc = 0.0, e;
            for (k = 0; k < rows; k++) acc += q[k * cols + i] * q[k * cols + j];
            e = fabs(acc - (i == j ? 1.0 : 0.0));
            if (!(e <= worst)) worst = e;   /* NaN propagates */
        }
    return worst;
}

static int kat_one_svd(FILE *log, const kat_svd_case *c)
{
    double u[KAT_MAXM * KAT_MAXN], s[KAT_MAXN], v[KAT_MAXN * KAT_MAXN];
    int i, j, k, fails = 0, mn = c->m * c->n;
    double worst = 0.0;
    epr_status st;
    for (i = 0; i < mn; i++) u[i] = c->a[i];
    st = epr_svd_jacobi(u, c->m, c->n, s, v, 0, NULL);
    if (st != EPR_OK) {
        fprintf(log, "kat_svd: %s: status %d\n", c->name, (int)st);
        return 1;
    }
    for (j = 0; j < c->n; j++) {
        if (!(fabs(s[j] - c->s[j]) <= k_tol * c->s[0])) {
            fprintf(log, "kat_svd: %s: s[%d] = %.17g, expected %.17g\n", c->name, j, s[j], c->s[j]);
            fails++;
        }
    }
    for (i = 0; i < c->m; i++)
        for (j = 0; j < c->n; j++) {
            double acc = 0.0, e;
            for (k = 0; k < c->n; k++) acc += u[i * c->n + k] * s[k] * v[j * c->n + k];
            e = fabs(acc - c->a[i * c->n + j]);
            if (!(e <= worst)) worst = e;
        }
    if (!(worst <= k_tol * c->s[0])) {
        fprintf(log, "kat_svd: %s: reconstruction error %.3g\n", c->name, worst);
        fails++;
    }
    if (!(kat_orth(u, c->m, c->n) <= k_tol) || !(kat_orth(v, c->n, c->n) <= k_tol)) {
        fprintf(log, "kat_svd: %s: U or V not orthonormal (%.3g, %.3g)\n", c->name,
                kat_orth(u, c->m, c->n), kat_orth(v, c->n, c->n));
        fails++;
    }
    return fails;
}

static int kat_one_eig(FILE *log, const kat_eig_case *c)
{
    double a[KAT_MAXN * KAT_MAXN], w[KAT_MAXN], v[KAT_MAXN * KAT_MAXN];
    int i, j, k, n = c->n, fails = 0;
    double scale = 0.0, worst = 0.0;
    epr_status st;
    for (i = 0; i < n * n; i++) a[i] = c->a[i];
    st = epr_svd_eig_sym(a, n, w, v, 0, NULL);
    if (st != EPR_OK) {
        fprintf(log, "kat_svd: eig %s: status %d\n", c->name, (int)st);
        return 1;
    }
    for (j = 0; j < n; j++)
        if (fabs(c->w[j]) > scale) scale = fabs(c->w[j]);
    for (j = 0; j < n; j++) {
        if (!(fabs(w[j] - c->w[j]) <= k_tol * scale)) {
            fprintf(log, "kat_svd: eig %s: w[%d] = %.17g, expected %.17g\n", c->name, j, w[j], c->w[j]);
            fails++;
        }
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double acc = 0.0, e;
            for (k = 0; k < n; k++) acc += c->a[i * n + k] * v[k * n + j];
            e = fabs(acc - v[i * n + j] * w[j]);
            if (!(e <= worst)) worst = e;
        }
    if (!(worst <= k_tol * scale) || !(kat_orth(v, n, n) <= k_tol)) {
        fprintf(log, "kat_svd: eig %s: |AV - VW| %.3g, |V'V - I| %.3g\n", c->name, worst,
                kat_orth(v, n, n));
        fails++;
    }
    return fails;
}

int kat_svd(FILE *log)
{
    int fails = 0;
    size_t k;
    for (k = 0; k < sizeof k_svd_cases / sizeof k_svd_cases[0]; k++)
        fails += kat_one_svd(log, &k_svd_cases[k]);
    for (k = 0; k < sizeof k_eig_cases / sizeof k_eig_cases[0]; k++)
        fails += kat_one_eig(log, &k_eig_cases[k]);
    /* Size contract: m < n is rejected, not attempted. */
    {
        double a[72] = {0}, s[9], v[81];
        epr_status st = epr_svd_jacobi(a, 8, 9, s, v, 0, NULL);
        if (st != EPR_ERR_SIZE) {
            fprintf(log, "kat_svd: 8x9 returned status %d, expected %d\n", (int)st, (int)EPR_ERR_SIZE);
            fails++;
        }
    }
    return fails;
}
