/* Known answers for mat3. Expected values were computed once in exact
 * rational arithmetic (Python fractions.Fraction on the exact double inputs;
 * cube roots with mpmath at 50 digits) and rounded to 17 significant digits.
 * Tolerance: 1e-12 relative to the largest expected entry, so host and
 * Cortex-M4 (same IEEE double, -ffp-contract=off, libm within an ulp) agree. */
#include "kat_mat3.h"
#include "epirect/mat3.h"
#include <math.h>

typedef struct kat_m3 {
    const char *name;
    double a[9];
    double det;
    double inv[9];
    double ndet[9];   /* a / cbrt(det a) */
} kat_m3;

static const kat_m3 k_cases[] = {
    {"dense", {4, -2, 1, 3, 6, -4, 2, 1, 8}, 263,
     {0.19771863117870722, 0.064638783269961975, 0.0076045627376425855,
      -0.12167300380228137, 0.11406844106463879, 0.072243346007604556,
      -0.034220532319391636, -0.030418250950570342, 0.11406844106463879},
     {0.62432118950222959, -0.31216059475111479, 0.1560802973755574,
      0.46824089212667219, 0.93648178425334438, -0.62432118950222959,
      0.31216059475111479, 0.1560802973755574, 1.2486423790044592}},
    {"intrinsics", {800, 0, 319.5, 0, 800, 239.5, 0, 0, 1}, 640000,
     {0.00125, 0, -0.39937499999999998, 0, 0.00125, -0.299375, 0, 0, 1},
     {9.2831776672255586, 0, 3.7074690808482069, 0, 9.2831776672255586,
      2.7791513141256514, 0, 0, 0.011603972084031947}},
    {"rotation", {0.36, 0.48, -0.8, -0.8, 0.6, 0, 0.48, 0.64, 0.6}, 1,
     {0.35999999999999999, -0.80000000000000004, 0.47999999999999998,
      0.47999999999999998, 0.59999999999999998, 0.64000000000000001,
      -0.80000000000000004, -1.3322676295501878e-17, 0.59999999999999998},
     {0.35999999999999999, 0.47999999999999998, -0.80000000000000004,
      -0.80000000000000004, 0.59999999999999998, 0,
      0.47999999999999998, 0.64000000000000001, 0.59999999999999998}},
    {"homography", {1.25, -0.03, 12.5, 0.02, 0.97, -3.75, 1e-4, -2e-4, 1.0},
     1.2109112499999999,
     {0.80043025448809724, 0.022710169717227419, -9.9202150446616137,
      -0.016826171199582133, 1.0312481612504634, 4.0775077446840138,
      -8.3408259688726156e-05, 0.00020397861527836992, 1.0018075230534029},
     {1.172751260283964, -0.028146030246815137, 11.72751260283964,
      0.018764020164543423, 0.91005497798035606, -3.5182537808518921,
      9.3820100822717125e-05, -0.00018764020164543425, 0.93820100822717123}},
    /* Well-conditioned but tiny: must not be called singular. */
    {"tiny", {3e-21, 1e-21, -2e-21, 1e-21, 4e-21, 1e-21, -2e-21, 1e-21, 5e-21},
     3.1999999999999998e-62,
     {5.9374999999999993e+20, -2.1875e+20, 2.8124999999999997e+20,
      -2.1875e+20, 3.4375e+20, -1.5625e+20,
      2.8124999999999997e+20, -1.5625e+20, 3.4375e+20},
     {0.94494078742115484, 0.3149802624737183, -0.6299605249474366,
      0.3149802624737183, 1.2599210498948732, 0.3149802624737183,
      -0.6299605249474366, 0.3149802624737183, 1.5749013123685913}},
};

static const double k_tol = 1e-12;

static int near_rel(double got, double expect, double scale)
{
    return fabs(got - expect) <= k_tol * scale;   /* NaN fails */
}

static int check_mat(FILE *log, const char *what, const char *name,
                     const double *got, const double *expect)
{
    double scale = 0.0;
    int i, fails = 0;
    for (i = 0; i < 9; i++)
        if (fabs(expect[i]) > scale) scale = fabs(expect[i]);
    for (i = 0; i < 9; i++) {
        if (!near_rel(got[i], expect[i], scale)) {
            fprintf(log, "kat_mat3: %s(%s)[%d] = %.17g, expected %.17g\n",
                    what, name, i, got[i], expect[i]);
            fails++;
        }
    }
    return fails;
}

static int check_status(FILE *log, const char *what, epr_status got, epr_status expect)
{
    if (got == expect) return 0;
    fprintf(log, "kat_mat3: %s returned status %d, expected %d\n", what, (int)got, (int)expect);
    return 1;
}

int kat_mat3(FILE *log)
{
    int fails = 0;
    size_t k;
    for (k = 0; k < sizeof k_cases / sizeof k_cases[0]; k++) {
        const kat_m3 *c = &k_cases[k];
        epr_mat3 a, o;
        double d = 0.0;
        int i;
        for (i = 0; i < 9; i++) a.m[i] = c->a[i];
        fails += check_status(log, "det", epr_mat3_det(&a, &d), EPR_OK);
        if (!near_rel(d, c->det, fabs(c->det))) {
            fprintf(log, "kat_mat3: det(%s) = %.17g, expected %.17g\n", c->name, d, c->det);
            fails++;
        }
        for (i = 0; i < 9; i++) o.m[i] = 0.0;
        fails += check_status(log, "inverse", epr_mat3_inverse(&a, &o), EPR_OK);
        fails += check_mat(log, "inverse", c->name, o.m, c->inv);
        for (i = 0; i < 9; i++) o.m[i] = 0.0;
        fails += check_status(log, "normalize_det", epr_mat3_normalize_det(&a, &o), EPR_OK);
        fails += check_mat(log, "normalize_det", c->name, o.m, c->ndet);
    }

    /* Singular (rank 2, third row = first + second) at a large scale. */
    {
        epr_mat3 s = {{1e30, 2e30, 3e30, -4e30, 5e30, 6e30, -3e30, 7e30, 9e30}}, o;
        fails += check_status(log, "inverse(rank 2)", epr_mat3_inverse(&s, &o), EPR_ERR_SINGULAR);
        fails += check_status(log, "normalize_det(rank 2)", epr_mat3_normalize_det(&s, &o),
                              EPR_ERR_SINGULAR);
    }

    /* Vectors: overflow-safe norm, cross product. */
    {
        epr_vec3 v = {{1.5e200, -2e200, 6e199}}, p = {{0.1, 0.2, 0.3}}, q = {{-1.5, 2.25, 0.5}}, c;
        static const double e_cross[3] = {-0.57499999999999996, -0.5, 0.52500000000000002};
        double n = 0.0;
        int i;
        fails += check_status(log, "vec3_norm", epr_vec3_norm(&v, &n), EPR_OK);
        if (!near_rel(n, 2.570992026436488e+200, 2.570992026436488e+200)) {
            fprintf(log, "kat_mat3: vec3_norm = %.17g, expected 2.570992026436488e+200\n", n);
            fails++;
        }
        fails += check_status(log, "vec3_cross", epr_vec3_cross(&p, &q, &c), EPR_OK);
        for (i = 0; i < 3; i++) {
            if (!near_rel(c.v[i], e_cross[i], 0.575)) {
                fprintf(log, "kat_mat3: vec3_cross[%d] = %.17g, expected %.17g\n",
                        i, c.v[i], e_cross[i]);
                fails++;
            }
        }
    }

    /* Homography applied to a pixel. */
    {
        epr_mat3 h = {{1.25, -0.03, 12.5, 0.02, 0.97, -3.75, 1e-4, -2e-4, 1.0}};
        double u = 0.0, v = 0.0;
        fails += check_status(log, "apply_point", epr_mat3_apply_point(&h, 640, 480, &u, &v), EPR_OK);
        if (!near_rel(u, 824.48347107438019, 824.5) || !near_rel(v, 490.34090909090907, 824.5)) {
            fprintf(log, "kat_mat3: apply_point = (%.17g, %.17g), expected "
                    "(824.48347107438019, 490.34090909090907)\n", u, v);
            fails++;
        }
    }
    return fails;
}
