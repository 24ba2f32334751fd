/* Tests of the rotation module: Rodrigues, axis-angle, K R K^-1 and its
 * properties 1-4, the fractional power's group laws, and the reprojections
 * of sections 2.1 and 2.2. Seeded random trials; references are written out
 * here (or come from testutil), not taken from the code under test. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <cmocka.h>

#include "epirect/rotation.h"
#include "testutil.h"
#include "kat_rotation.h"

#define PI 3.14159265358979323846

/* ---- small helpers (assert on every library call) ---- */

static void mul(const epr_mat3 *a, const epr_mat3 *b, epr_mat3 *o)
{
    assert_int_equal(epr_mat3_mul(a, b, o), EPR_OK);
}

static void inv(const epr_mat3 *a, epr_mat3 *o)
{
    assert_int_equal(epr_mat3_inverse(a, o), EPR_OK);
}

static void apply(const epr_mat3 *a, const epr_vec3 *v, epr_vec3 *o)
{
    assert_int_equal(epr_mat3_apply(a, v, o), EPR_OK);
}

static double maxabs(const epr_mat3 *a)
{
    double m = 0.0;
    int i;
    for (i = 0; i < 9; i++)
        if (fabs(a->m[i]) > m) m = fabs(a->m[i]);
    return m;
}

/* max |a - b| relative to the larger of the two matrices' largest entries */
static double reldiff(const epr_mat3 *a, const epr_mat3 *b)
{
    double s = maxabs(a) > maxabs(b) ? maxabs(a) : maxabs(b);
    return tu_mat3_maxdiff(a, b) / s;
}

static double orth_err(const epr_mat3 *R)
{
    double e = 0.0;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            double d = tu_dot3(&R->m[3 * i], &R->m[3 * j]) - (i == j ? 1.0 : 0.0);
            if (fabs(d) > e) e = fabs(d);
        }
    return e;
}

static double det(const epr_mat3 *a)
{
    double d;
    assert_int_equal(epr_mat3_det(a, &d), EPR_OK);
    return d;
}

static double trace(const epr_mat3 *a) { return a->m[0] + a->m[4] + a->m[8]; }

/* Unit vector v with M v = v: the cross product of two rows of M - I (the
 * pair with the largest cross product; M - I has rank 2 for theta != 0). */
static void unit_eigvec(const epr_mat3 *M, double *v)
{
    double A[9], c[3][3], best = -1.0;
    int i, k;
    for (i = 0; i < 9; i++) A[i] = M->m[i] - (i % 4 == 0 ? 1.0 : 0.0);
    tu_cross3(&A[0], &A[3], c[0]);
    tu_cross3(&A[0], &A[6], c[1]);
    tu_cross3(&A[3], &A[6], c[2]);
    for (i = 0; i < 3; i++) v[i] = c[0][i];
    for (k = 0; k < 3; k++)
        if (tu_norm3(c[k]) > best) {
            best = tu_norm3(c[k]);
            for (i = 0; i < 3; i++) v[i] = c[k][i];
        }
    for (i = 0; i < 3; i++) v[i] /= best;
}

/* ---- epr_rotation_intrinsics ---- */

static void test_intrinsics(void **state)
{
    epr_mat3 K;
    (void)state;
    assert_int_equal(epr_rotation_intrinsics(800.0, 319.5, 239.5, &K), EPR_OK);
    assert_true(K.m[0] == 800.0 && K.m[4] == 800.0 && K.m[2] == 319.5 && K.m[5] == 239.5);
    assert_true(K.m[1] == 0.0 && K.m[3] == 0.0 && K.m[6] == 0.0 && K.m[7] == 0.0 && K.m[8] == 1.0);
    assert_int_equal(epr_rotation_intrinsics(0.0, 1, 1, &K), EPR_ERR_ARG);
    assert_int_equal(epr_rotation_intrinsics(-5.0, 1, 1, &K), EPR_ERR_ARG);
    assert_int_equal(epr_rotation_intrinsics(NAN, 1, 1, &K), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_intrinsics(1, INFINITY, 1, &K), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_intrinsics(1, 1, NAN, &K), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_intrinsics(1, 1, 1, NULL), EPR_ERR_NULL);
}

/* ---- Rodrigues ---- */

static void test_rodrigues_properties(void **state)
{
    tu_rng rng;
    int t, i;
    double worst_orth = 0, worst_det = 0, worst_fix = 0, worst_turn = 0, worst_ref = 0;
    (void)state;
    tu_seed(&rng, 101);
    for (t = 0; t < 1000; t++) {
        epr_vec3 n, a, Rn, Ru;
        epr_mat3 R, Rr;
        double th = tu_uniform(&rng, -2.0 * PI, 2.0 * PI), scale = tu_uniform(&rng, 1e-3, 1e3);
        double u[3], nu[3], e;
        tu_unit_vector(&rng, &n);
        for (i = 0; i < 3; i++) a.v[i] = scale * n.v[i];   /* axis need not be unit */
        assert_int_equal(epr_rotation_rodrigues(&a, th, &R), EPR_OK);
        e = orth_err(&R); if (e > worst_orth) worst_orth = e;
        e = fabs(det(&R) - 1.0); if (e > worst_det) worst_det = e;
        apply(&R, &n, &Rn);                                 /* the axis is fixed */
        for (i = 0; i < 3; i++) {
            e = fabs(Rn.v[i] - n.v[i]);
            if (e > worst_fix) worst_fix = e;
        }
        /* a vector u orthogonal to n turns by th, right-handed about n */
        {
            double tmp[3] = {1.0, 0.0, 0.0}, ln;
            if (fabs(n.v[0]) > 0.9) { tmp[0] = 0.0; tmp[1] = 1.0; }
            tu_cross3(n.v, tmp, u);
            ln = tu_norm3(u);
            for (i = 0; i < 3; i++) u[i] /= ln;
        }
        tu_cross3(n.v, u, nu);
        {
            epr_vec3 uv = {{u[0], u[1], u[2]}};
            apply(&R, &uv, &Ru);
        }
        for (i = 0; i < 3; i++) {
            e = fabs(Ru.v[i] - (cos(th) * u[i] + sin(th) * nu[i]));
            if (e > worst_turn) worst_turn = e;
        }
        tu_ref_rodrigues(n.v, th, &Rr);
        e = tu_mat3_maxdiff(&R, &Rr); if (e > worst_ref) worst_ref = e;
    }
    assert_true(worst_orth < 1e-14);
    assert_true(worst_det < 1e-14);
    assert_true(worst_fix < 1e-14);
    assert_true(worst_turn < 1e-14);
    assert_true(worst_ref < 1e-14);
}

/* Tiny angles keep the second-order term: the symmetric off-diagonal part
 * of R is (1 - cos theta) n_i n_j, which 1 - cos(theta) in floating point
 * would lose entirely below ~1e-8 rad. */
static void test_rodrigues_small_angles(void **state)
{
    static const double angles[] = {1e-12, 1e-9, 1e-6, 1e-4};
    tu_rng rng;
    size_t k;
    int t;
    double worst = 0;
    (void)state;
    tu_seed(&rng, 102);
    for (k = 0; k < sizeof angles / sizeof angles[0]; k++)
        for (t = 0; t < 200; t++) {
            epr_vec3 n;
            epr_mat3 R;
            double h = sin(0.5 * angles[k]), C = 2.0 * h * h, e;
            tu_unit_vector(&rng, &n);
            assert_int_equal(epr_rotation_rodrigues(&n, angles[k], &R), EPR_OK);
            /* R's entries carry the sin term too, so C is only stored to
             * ~eps theta absolute: measure the error in units of that. */
            double unit = 1.1e-16 * angles[k];
            e = fabs(0.5 * (R.m[1] + R.m[3]) - C * n.v[0] * n.v[1]) / unit;
            if (e > worst) worst = e;
            e = fabs(0.5 * (R.m[5] + R.m[7]) - C * n.v[1] * n.v[2]) / unit;
            if (e > worst) worst = e;
        }
    print_message("Rodrigues second-order term: worst error %.3g x eps theta\n", worst);
    assert_true(worst < 4.0);
}

static void test_rodrigues_errors(void **state)
{
    epr_vec3 z = {{0, 0, 0}}, n = {{0, 0, 1}}, bad = {{0, NAN, 1}};
    epr_mat3 R;
    (void)state;
    assert_int_equal(epr_rotation_rodrigues(&z, 0.3, &R), EPR_ERR_SINGULAR);
    assert_int_equal(epr_rotation_rodrigues(&bad, 0.3, &R), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_rodrigues(&n, INFINITY, &R), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_rodrigues(&n, NAN, &R), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_rodrigues(NULL, 0.3, &R), EPR_ERR_NULL);
    assert_int_equal(epr_rotation_rodrigues(&n, 0.3, NULL), EPR_ERR_NULL);
}

/* ---- axis-angle ---- */

static void test_axis_angle_round_trip(void **state)
{
    static const double angles[] = {
        0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3, 0.5, 1.0,
        PI / 2 - 1e-9, PI / 2, PI / 2 + 1e-9, 2.0, 3.0,
        PI - 1e-3, PI - 1e-6, PI - 1e-9, PI - 1e-12, PI
    };
    tu_rng rng;
    size_t k;
    int t, i;
    double worst_th = 0, worst_ax = 0;
    (void)state;
    tu_seed(&rng, 202);
    for (k = 0; k < sizeof angles / sizeof angles[0]; k++) {
        for (t = 0; t < 100; t++) {
            epr_vec3 n, ax;
            epr_mat3 R, R2;
            double th = angles[k], got, sgn = (t & 1) ? -1.0 : 1.0, e;
            tu_unit_vector(&rng, &n);
            /* negative angles come back as (-axis, |theta|) */
            assert_int_equal(epr_rotation_rodrigues(&n, sgn * th, &R), EPR_OK);
            assert_int_equal(epr_rotation_axis_angle(&R, &ax, &got), EPR_OK);
            assert_true(got >= 0.0 && got <= PI);
            e = fabs(got - th); if (e > worst_th) worst_th = e;
            assert_true(fabs(tu_norm3(ax.v) - 1.0) < 1e-15);
            if (th == 0.0) {
                assert_true(got == 0.0);
                assert_true(ax.v[0] == 0.0 && ax.v[1] == 0.0 && ax.v[2] == 1.0);
                continue;
            }
            if (th >= PI - 1e-12) {
                /* at pi the axis sign is meaningless (R(n, pi) = R(-n, pi)) */
                double sg = tu_dot3(ax.v, n.v) < 0.0 ? -1.0 : 1.0;
                e = 0.0;
                for (i = 0; i < 3; i++) {
                    double ei = fabs(sg * ax.v[i] - n.v[i]);
                    if (ei > e) e = ei;
                }
            } else {
                e = 0.0;
                for (i = 0; i < 3; i++) {
                    double ei = fabs(ax.v[i] - sgn * n.v[i]);
                    if (ei > e) e = ei;
                }
            }
            if (e > worst_ax) worst_ax = e;
            /* and the pair rebuilds R */
            assert_int_equal(epr_rotation_rodrigues(&ax, got, &R2), EPR_OK);
            assert_true(tu_mat3_maxdiff(&R, &R2) < 1e-14);
        }
    }
    print_message("axis-angle round trip: worst |dtheta| %.3g, worst axis error %.3g\n",
                  worst_th, worst_ax);
    assert_true(worst_th < 2e-15);
    assert_true(worst_ax < 1e-14);
}

static void test_axis_angle_random(void **state)
{
    tu_rng rng;
    int t;
    double worst = 0;
    (void)state;
    tu_seed(&rng, 203);
    for (t = 0; t < 2000; t++) {
        epr_mat3 R, R2;
        epr_vec3 ax;
        double th;
        tu_random_rotation(&rng, PI, &R);
        assert_int_equal(epr_rotation_axis_angle(&R, &ax, &th), EPR_OK);
        assert_true(th >= 0.0 && th <= PI);
        tu_ref_rodrigues(ax.v, th, &R2);
        if (tu_mat3_maxdiff(&R, &R2) > worst) worst = tu_mat3_maxdiff(&R, &R2);
    }
    assert_true(worst < 1e-14);
}

static void test_axis_angle_rejects(void **state)
{
    epr_mat3 R, I3 = {{1, 0, 0, 0, 1, 0, 0, 0, 1}};
    epr_vec3 ax;
    double th;
    (void)state;
    R = I3; R.m[8] = -1.0;                         /* reflection, det -1 */
    assert_int_equal(epr_rotation_axis_angle(&R, &ax, &th), EPR_ERR_NOT_ROTATION);
    R = I3; R.m[0] = 1.0 + 1e-5;                   /* not orthonormal */
    assert_int_equal(epr_rotation_axis_angle(&R, &ax, &th), EPR_ERR_NOT_ROTATION);
    R = I3; R.m[1] = 2e-6;                         /* just outside 1e-6 */
    assert_int_equal(epr_rotation_axis_angle(&R, &ax, &th), EPR_ERR_NOT_ROTATION);
    R = I3; R.m[1] = 1e-7;                         /* within tolerance */
    assert_int_equal(epr_rotation_axis_angle(&R, &ax, &th), EPR_OK);
    R = I3; R.m[4] = NAN;
    assert_int_equal(epr_rotation_axis_angle(&R, &ax, &th), EPR_ERR_NOT_FINITE);
    R = I3; R.m[2] = -INFINITY;
    assert_int_equal(epr_rotation_axis_angle(&R, &ax, &th), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_axis_angle(NULL, &ax, &th), EPR_ERR_NULL);
    assert_int_equal(epr_rotation_axis_angle(&I3, NULL, &th), EPR_ERR_NULL);
    assert_int_equal(epr_rotation_axis_angle(&I3, &ax, NULL), EPR_ERR_NULL);
}

/* ---- M = K R K^-1: properties 1, 2, 4 ---- */

static void test_homography_properties(void **state)
{
    tu_rng rng;
    int t, i;
    double worst_det = 0, worst_tr = 0, worst_trM = 0, worst_th = 0, worst_ax = 0, worst_p4 = 0;
    (void)state;
    tu_seed(&rng, 303);
    for (t = 0; t < 1000; t++) {
        epr_mat3 K, Ki, R, M, Ms, t1, t2;
        epr_vec3 n, ax;
        double th, got, lambda, n3[3] = {0, 0, 0}, kn[3], ln, e;
        epr_vec3 n3v, kn3;
        tu_random_K_any(&rng, &K);
        tu_unit_vector(&rng, &n);
        th = tu_uniform(&rng, 1e-3, PI - 1e-3);
        tu_ref_rodrigues(n.v, th, &R);
        assert_int_equal(epr_rotation_homography(&K, &R, &M), EPR_OK);

        /* property 1: det 1 and the eigenvalues 1, e^{+-i theta} show in the
         * traces of M and of the similar K^-1 M K */
        e = fabs(det(&M) - 1.0); if (e > worst_det) worst_det = e;
        inv(&K, &Ki);
        mul(&M, &K, &t1);
        mul(&Ki, &t1, &t2);
        e = fabs(trace(&t2) - (1.0 + 2.0 * cos(th))); if (e > worst_tr) worst_tr = e;
        e = fabs(trace(&M) - (1.0 + 2.0 * cos(th)));
        if (e > worst_trM) worst_trM = e;

        /* properties 1-2: recovery from M known only up to a scale, which may
         * be negative */
        lambda = tu_uniform(&rng, -3.0, 3.0);
        lambda = (lambda < 0 ? -1.0 : 1.0) * pow(10.0, lambda);
        assert_int_equal(epr_mat3_scale(&M, lambda, &Ms), EPR_OK);
        assert_int_equal(epr_rotation_homography_axis_angle(&Ms, &K, &ax, &got), EPR_OK);
        e = fabs(got - th); if (e > worst_th) worst_th = e;
        for (i = 0; i < 3; i++) {
            e = fabs(ax.v[i] - n.v[i]);
            if (e > worst_ax) worst_ax = e;
        }

        /* property 4: axis = K^-1 n3 normalised, n3 the eigenvector of M for
         * the eigenvalue 1 (up to sign) */
        unit_eigvec(&M, n3);
        for (i = 0; i < 3; i++) n3v.v[i] = n3[i];
        apply(&Ki, &n3v, &kn3);
        for (i = 0; i < 3; i++) kn[i] = kn3.v[i];
        ln = tu_norm3(kn);
        e = 0.0;
        if (tu_dot3(kn, ax.v) < 0) ln = -ln;
        for (i = 0; i < 3; i++)
            if (fabs(kn[i] / ln - ax.v[i]) > e) e = fabs(kn[i] / ln - ax.v[i]);
        if (e > worst_p4) worst_p4 = e;
    }
    print_message("K R K^-1: |det-1| %.3g, trace(K^-1MK) %.3g, trace(M) %.3g, "
                  "theta %.3g, axis %.3g, property 4 %.3g\n",
                  worst_det, worst_tr, worst_trM, worst_th, worst_ax, worst_p4);
    assert_true(worst_det < 1e-12);
    assert_true(worst_tr < 1e-12);
    assert_true(worst_trM < 1e-11);   /* M's entries reach ~1e4 */
    assert_true(worst_th < 1e-10);
    assert_true(worst_ax < 1e-9);
    assert_true(worst_p4 < 1e-9);
}

static void test_homography_small_angles(void **state)
{
    /* recovery must hold at tiny angles and next to pi as well */
    static const double angles[] = {0.0, 1e-9, 1e-6, PI - 1e-6, PI - 1e-9};
    tu_rng rng;
    size_t k;
    int t;
    (void)state;
    tu_seed(&rng, 304);
    for (k = 0; k < sizeof angles / sizeof angles[0]; k++)
        for (t = 0; t < 100; t++) {
            epr_mat3 K, R, M;
            epr_vec3 n, ax;
            double got;
            tu_random_K_any(&rng, &K);
            tu_unit_vector(&rng, &n);
            assert_int_equal(epr_rotation_rodrigues(&n, angles[k], &R), EPR_OK);
            assert_int_equal(epr_rotation_homography(&K, &R, &M), EPR_OK);
            assert_int_equal(epr_rotation_homography_axis_angle(&M, &K, &ax, &got), EPR_OK);
            assert_true(fabs(got - angles[k]) < 1e-10);
        }
}

static void test_homography_errors(void **state)
{
    epr_mat3 K, R = {{1, 0, 0, 0, 1, 0, 0, 0, 1}}, M, S = {{1, 2, 3, 2, 4, 6, 1, 1, 1}};
    epr_mat3 Kbad = {{0, 0, 0, 0, 1, 0, 0, 0, 1}};
    epr_mat3 A = {{1, 0.5, 0, 0, 1, 0, 0, 0, 1}};   /* a shear: no rotation */
    epr_vec3 ax;
    double th;
    (void)state;
    assert_int_equal(epr_rotation_intrinsics(700, 320, 240, &K), EPR_OK);
    assert_int_equal(epr_rotation_homography(&Kbad, &R, &M), EPR_ERR_SINGULAR);
    assert_int_equal(epr_rotation_homography(NULL, &R, &M), EPR_ERR_NULL);
    assert_int_equal(epr_rotation_homography(&K, NULL, &M), EPR_ERR_NULL);
    assert_int_equal(epr_rotation_homography(&K, &R, NULL), EPR_ERR_NULL);
    R.m[3] = NAN;
    assert_int_equal(epr_rotation_homography(&K, &R, &M), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_homography_axis_angle(&R, &K, &ax, &th), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_homography_axis_angle(&S, &K, &ax, &th), EPR_ERR_SINGULAR);
    assert_int_equal(epr_rotation_homography_axis_angle(&A, &K, &ax, &th), EPR_ERR_NOT_ROTATION);
    assert_int_equal(epr_rotation_homography_axis_angle(&K, &Kbad, &ax, &th), EPR_ERR_SINGULAR);
    assert_int_equal(epr_rotation_homography_axis_angle(NULL, &K, &ax, &th), EPR_ERR_NULL);
    assert_int_equal(epr_rotation_homography_axis_angle(&K, &K, NULL, &th), EPR_ERR_NULL);
    assert_int_equal(epr_rotation_homography_axis_angle(&K, &K, &ax, NULL), EPR_ERR_NULL);
}

/* ---- property 3: the fractional power ---- */

static void test_power_group_laws(void **state)
{
    tu_rng rng;
    int t;
    double w0 = 0, w1 = 0, wadd = 0, wneg = 0, whalf = 0, wref = 0;
    (void)state;
    tu_seed(&rng, 404);
    for (t = 0; t < 1000; t++) {
        epr_mat3 K, Ki, R, M, Mn, Ms, A, B, C, P, I3, Rr, Ref;
        epr_vec3 n;
        double th, lambda, s1, s2, e;
        assert_int_equal(epr_mat3_identity(&I3), EPR_OK);
        tu_random_K_any(&rng, &K);
        tu_unit_vector(&rng, &n);
        th = tu_uniform(&rng, 0.0, PI * 0.999);
        tu_ref_rodrigues(n.v, th, &R);
        assert_int_equal(epr_rotation_homography(&K, &R, &M), EPR_OK);
        lambda = tu_uniform(&rng, -3.0, 3.0);
        lambda = ((t & 1) ? -1.0 : 1.0) * pow(10.0, lambda);
        assert_int_equal(epr_mat3_scale(&M, lambda, &Ms), EPR_OK);
        s1 = tu_uniform(&rng, -3.0, 3.0);
        s2 = tu_uniform(&rng, -3.0, 3.0);

        /* M(0) = I */
        assert_int_equal(epr_rotation_power(&Ms, &K, 0.0, &A), EPR_OK);
        e = reldiff(&A, &I3); if (e > w0) w0 = e;
        /* M(1) = M / cbrt(det M) */
        assert_int_equal(epr_rotation_power(&Ms, &K, 1.0, &A), EPR_OK);
        /* by hand: epr_mat3_normalize_det's max-entry singularity test
         * rejects some well-conditioned homographies */
        assert_int_equal(epr_mat3_scale(&Ms, 1.0 / cbrt(det(&Ms)), &Mn), EPR_OK);
        e = reldiff(&A, &Mn); if (e > w1) w1 = e;
        /* M(s1 + s2) = M(s1) M(s2) */
        assert_int_equal(epr_rotation_power(&Ms, &K, s1, &A), EPR_OK);
        assert_int_equal(epr_rotation_power(&Ms, &K, s2, &B), EPR_OK);
        assert_int_equal(epr_rotation_power(&Ms, &K, s1 + s2, &C), EPR_OK);
        mul(&A, &B, &P);
        e = reldiff(&C, &P); if (e > wadd) wadd = e;
        /* M(-s) = M(s)^-1 */
        assert_int_equal(epr_rotation_power(&Ms, &K, -s1, &B), EPR_OK);
        mul(&A, &B, &P);
        e = reldiff(&P, &I3); if (e > wneg) wneg = e;
        /* M(1/2)^2 = M(1) */
        assert_int_equal(epr_rotation_power(&Ms, &K, 0.5, &A), EPR_OK);
        mul(&A, &A, &P);
        e = reldiff(&P, &Mn); if (e > whalf) whalf = e;
        /* M(s) = K R(n, s theta) K^-1 against the independent reference */
        assert_int_equal(epr_rotation_power(&Ms, &K, s1, &A), EPR_OK);
        tu_ref_rodrigues(n.v, s1 * th, &Rr);
        inv(&K, &Ki);
        mul(&Rr, &Ki, &P);
        mul(&K, &P, &Ref);
        e = reldiff(&A, &Ref); if (e > wref) wref = e;
    }
    print_message("group laws (relative): M(0) %.3g, M(1) %.3g, M(s1+s2) %.3g, "
                  "M(-s) %.3g, M(1/2)^2 %.3g, vs reference %.3g\n",
                  w0, w1, wadd, wneg, whalf, wref);
    assert_true(w0 < 1e-9);
    assert_true(w1 < 1e-9);
    assert_true(wadd < 1e-9);
    assert_true(wneg < 1e-9);
    assert_true(whalf < 1e-9);
    assert_true(wref < 1e-9);
}

static void test_power_errors(void **state)
{
    epr_mat3 K, M, out, A = {{1, 0.5, 0, 0, 1, 0, 0, 0, 1}};
    (void)state;
    assert_int_equal(epr_rotation_intrinsics(700, 320, 240, &K), EPR_OK);
    assert_int_equal(epr_mat3_identity(&M), EPR_OK);
    assert_int_equal(epr_rotation_power(&M, &K, NAN, &out), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_power(&M, &K, INFINITY, &out), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_power(&A, &K, 0.5, &out), EPR_ERR_NOT_ROTATION);
    assert_int_equal(epr_rotation_power(NULL, &K, 0.5, &out), EPR_ERR_NULL);
    assert_int_equal(epr_rotation_power(&M, NULL, 0.5, &out), EPR_ERR_NULL);
    assert_int_equal(epr_rotation_power(&M, &K, 0.5, NULL), EPR_ERR_NULL);
}

/* ---- section 2.1 ---- */

static void project(const epr_mat3 *K, const epr_mat3 *R, const double *X, double *u, double *v)
{
    epr_vec3 x = {{X[0], X[1], X[2]}}, y, z;
    apply(R, &x, &y);
    apply(K, &y, &z);
    *u = z.v[0] / z.v[2];
    *v = z.v[1] / z.v[2];
}

static void test_reproject_to_parallel(void **state)
{
    tu_rng rng;
    int t, j;
    double worst = 0;
    (void)state;
    tu_seed(&rng, 505);
    for (t = 0; t < 300; t++) {
        epr_mat3 K0, K1, R0, R1, M;
        int same = t & 1;
        tu_random_K_any(&rng, &K0);
        if (same) K1 = K0; else tu_random_K_any(&rng, &K1);
        tu_random_rotation(&rng, PI, &R0);
        {
            epr_mat3 d;
            tu_random_rotation(&rng, 0.6, &d);   /* camera 1 near camera 0 */
            mul(&d, &R0, &R1);
        }
        assert_int_equal(epr_rotation_reproject(&K0, &R0, &K1, &R1, &M), EPR_OK);
        for (j = 0; j < 20; j++) {
            double X[3], u0, v0, u1, v1, ur, vr, e;
            epr_vec3 cam;
            /* a direction in front of camera 0 */
            cam.v[0] = tu_uniform(&rng, -0.5, 0.5);
            cam.v[1] = tu_uniform(&rng, -0.5, 0.5);
            cam.v[2] = 1.0;
            {
                epr_mat3 R0t;
                epr_vec3 w;
                assert_int_equal(epr_mat3_transpose(&R0, &R0t), EPR_OK);
                apply(&R0t, &cam, &w);
                X[0] = w.v[0]; X[1] = w.v[1]; X[2] = w.v[2];
            }
            project(&K0, &R0, X, &u0, &v0);
            project(&K1, &R1, X, &u1, &v1);
            assert_int_equal(epr_mat3_apply_point(&M, u1, v1, &ur, &vr), EPR_OK);
            e = fabs(ur - u0) > fabs(vr - v0) ? fabs(ur - u0) : fabs(vr - v0);
            if (e > worst) worst = e;
        }
    }
    print_message("2.1 reprojection: worst pixel error %.3g\n", worst);
    assert_true(worst < 1e-8);
}

static void test_reproject_errors(void **state)
{
    epr_mat3 K, R, M, bad = {{1, 0.5, 0, 0, 1, 0, 0, 0, 1}}, Kbad = {{0, 0, 0, 0, 1, 0, 0, 0, 1}};
    (void)state;
    assert_int_equal(epr_rotation_intrinsics(700, 320, 240, &K), EPR_OK);
    assert_int_equal(epr_mat3_identity(&R), EPR_OK);
    assert_int_equal(epr_rotation_reproject(&K, &bad, &K, &R, &M), EPR_ERR_NOT_ROTATION);
    assert_int_equal(epr_rotation_reproject(&K, &R, &K, &bad, &M), EPR_ERR_NOT_ROTATION);
    assert_int_equal(epr_rotation_reproject(&K, &R, &Kbad, &R, &M), EPR_ERR_SINGULAR);
    assert_int_equal(epr_rotation_reproject(&Kbad, &R, &K, &R, &M), EPR_ERR_SINGULAR);
    assert_int_equal(epr_rotation_reproject(NULL, &R, &K, &R, &M), EPR_ERR_NULL);
    assert_int_equal(epr_rotation_reproject(&K, &R, &K, &R, NULL), EPR_ERR_NULL);
    K.m[2] = NAN;
    assert_int_equal(epr_rotation_reproject(&K, &R, &K, &R, &M), EPR_ERR_NOT_FINITE);
}

/* ---- section 2.2 ---- */

/* F with x1^T F x0 = 0 for cameras x_i ~ K_i R_i (X - C_i), built from the
 * relative pose: X_1 = R X_0 + t, R = R1 R0^T, t = R1 (C0 - C1). */
static void fundamental_from_cameras(const epr_mat3 *K0, const epr_mat3 *R0, const double *C0,
                                     const epr_mat3 *K1, const epr_mat3 *R1, const double *C1,
                                     epr_mat3 *F)
{
    epr_mat3 R0t, Rrel, tx, E, K0i, K1i, K1it, tmp;
    epr_vec3 dc = {{C0[0] - C1[0], C0[1] - C1[1], C0[2] - C1[2]}}, tv;
    assert_int_equal(epr_mat3_transpose(R0, &R0t), EPR_OK);
    mul(R1, &R0t, &Rrel);
    apply(R1, &dc, &tv);
    assert_int_equal(epr_mat3_cross_matrix(&tv, &tx), EPR_OK);
    mul(&tx, &Rrel, &E);
    inv(K0, &K0i);
    inv(K1, &K1i);
    assert_int_equal(epr_mat3_transpose(&K1i, &K1it), EPR_OK);
    mul(&E, &K0i, &tmp);
    mul(&K1it, &tmp, F);
}

static void project_c(const epr_mat3 *K, const epr_mat3 *R, const double *C, const double *X,
                      double *u, double *v)
{
    double d[3] = {X[0] - C[0], X[1] - C[1], X[2] - C[2]};
    project(K, R, d, u, v);
}

static void test_rectify_calibrated(void **state)
{
    tu_rng rng;
    int t, j, i;
    double worst_y = 0, worst_F = 0, worst_R = 0, worst_r1 = 0;
    (void)state;
    tu_seed(&rng, 606);
    for (t = 0; t < 300; t++) {
        epr_mat3 K0, K1, Kn, R0, R1, d, H0, H1, Rc, F, H0i, H1i, H1it, tmp, Fr;
        epr_vec3 C0, C1, bdir;
        double blen, nf, e, sgn;
        const epr_mat3 *kn = NULL;
        tu_random_K_any(&rng, &K0);
        tu_random_K_any(&rng, &K1);
        if (t % 3 == 0) K1 = K0;
        if (t % 2 == 0) { tu_random_K_any(&rng, &Kn); kn = &Kn; }
        tu_random_rotation(&rng, PI, &R0);
        tu_random_rotation(&rng, 0.3, &d);
        mul(&d, &R0, &R1);
        for (i = 0; i < 3; i++) C0.v[i] = tu_uniform(&rng, -10, 10);
        /* baseline roughly along camera 0's x axis, 20-45 degrees off it */
        {
            epr_vec3 b = {{1.0, tu_uniform(&rng, -0.3, 0.3), tu_uniform(&rng, -0.5, 0.5)}};
            epr_mat3 R0t;
            assert_int_equal(epr_mat3_transpose(&R0, &R0t), EPR_OK);
            apply(&R0t, &b, &bdir);
        }
        blen = tu_uniform(&rng, 0.05, 2.0);
        for (i = 0; i < 3; i++) C1.v[i] = C0.v[i] + blen * bdir.v[i];

        assert_int_equal(epr_rotation_rectify_calibrated(&K0, &R0, &C0, &K1, &R1, &C1, kn,
                                                         &H0, &H1, &Rc), EPR_OK);
        e = orth_err(&Rc); if (e > worst_R) worst_R = e;
        assert_true(fabs(det(&Rc) - 1.0) < 1e-14);
        {
            /* r1 is the baseline direction */
            double nb = tu_norm3(bdir.v);
            for (i = 0; i < 3; i++) {
                e = fabs(Rc.m[i] - bdir.v[i] / nb);
                if (e > worst_r1) worst_r1 = e;
            }
        }
        /* matches of exact 3-D points in front of camera 0 have equal y */
        for (j = 0; j < 20; j++) {
            double X[3], u0, v0, u1, v1, a0, b0, a1, b1;
            epr_vec3 ray = {{tu_uniform(&rng, -0.4, 0.4), tu_uniform(&rng, -0.3, 0.3), 1.0}}, wr;
            epr_mat3 R0t;
            double depth = tu_uniform(&rng, 3.0, 30.0);
            assert_int_equal(epr_mat3_transpose(&R0, &R0t), EPR_OK);
            apply(&R0t, &ray, &wr);
            for (i = 0; i < 3; i++) X[i] = C0.v[i] + depth * wr.v[i];
            project_c(&K0, &R0, C0.v, X, &u0, &v0);
            project_c(&K1, &R1, C1.v, X, &u1, &v1);
            assert_int_equal(epr_mat3_apply_point(&H0, u0, v0, &a0, &b0), EPR_OK);
            assert_int_equal(epr_mat3_apply_point(&H1, u1, v1, &a1, &b1), EPR_OK);
            e = fabs(b0 - b1); if (e > worst_y) worst_y = e;
        }
        /* the rectified F is that of a pure x translation */
        fundamental_from_cameras(&K0, &R0, C0.v, &K1, &R1, C1.v, &F);
        /* adjugates: inverses up to scale, all a fundamental matrix needs */
        assert_int_equal(epr_mat3_adjugate(&H0, &H0i), EPR_OK);
        assert_int_equal(epr_mat3_adjugate(&H1, &H1i), EPR_OK);
        assert_int_equal(epr_mat3_transpose(&H1i, &H1it), EPR_OK);
        mul(&F, &H0i, &tmp);
        mul(&H1it, &tmp, &Fr);
        assert_int_equal(epr_mat3_frobenius(&Fr, &nf), EPR_OK);
        sgn = Fr.m[7] < 0 ? -1.0 : 1.0;
        {
            static const double target[9] = {0, 0, 0, 0, 0, -1, 0, 1, 0};
            for (i = 0; i < 9; i++) {
                e = fabs(sgn * Fr.m[i] * sqrt(2.0) / nf - target[i]);
                if (e > worst_F) worst_F = e;
            }
        }
    }
    print_message("2.2 rectification: worst |dy| %.3g px, rectified F %.3g, "
                  "R orthonormality %.3g, r1 %.3g\n", worst_y, worst_F, worst_R, worst_r1);
    assert_true(worst_y < 1e-9);
    assert_true(worst_F < 1e-9);
    assert_true(worst_R < 1e-14);
    assert_true(worst_r1 < 1e-14);
}

static void test_rectify_calibrated_knew_default(void **state)
{
    /* Knew == NULL means K0 */
    tu_rng rng;
    epr_mat3 K0, K1, R0, R1, A0, A1, B0, B1;
    epr_vec3 C0 = {{0, 0, 0}}, C1 = {{1, 0.1, 0.05}};
    (void)state;
    tu_seed(&rng, 607);
    tu_random_K_any(&rng, &K0);
    tu_random_K_any(&rng, &K1);
    tu_random_rotation(&rng, 0.2, &R0);
    tu_random_rotation(&rng, 0.2, &R1);
    assert_int_equal(epr_rotation_rectify_calibrated(&K0, &R0, &C0, &K1, &R1, &C1, NULL, &A0, &A1, NULL),
                     EPR_OK);
    assert_int_equal(epr_rotation_rectify_calibrated(&K0, &R0, &C0, &K1, &R1, &C1, &K0, &B0, &B1, NULL),
                     EPR_OK);
    assert_true(tu_mat3_maxdiff(&A0, &B0) == 0.0);
    assert_true(tu_mat3_maxdiff(&A1, &B1) == 0.0);
}

static void test_rectify_calibrated_errors(void **state)
{
    epr_mat3 K, R, H0, H1, bad = {{1, 0.5, 0, 0, 1, 0, 0, 0, 1}}, Kbad = {{0, 0, 0, 0, 1, 0, 0, 0, 1}};
    epr_vec3 C0 = {{1, 2, 3}}, C1 = {{2, 2, 3}}, Cz = {{1, 2, 4}}, Cn = {{1, NAN, 3}};
    (void)state;
    assert_int_equal(epr_rotation_intrinsics(700, 320, 240, &K), EPR_OK);
    assert_int_equal(epr_mat3_identity(&R), EPR_OK);
    assert_int_equal(epr_rotation_rectify_calibrated(&K, &R, &C0, &K, &R, &C1, NULL, &H0, &H1, NULL), EPR_OK);
    /* coincident centres */
    assert_int_equal(epr_rotation_rectify_calibrated(&K, &R, &C0, &K, &R, &C0, NULL, &H0, &H1, NULL),
                     EPR_ERR_DEGENERATE);
    /* baseline along the optical axis (forward motion) */
    assert_int_equal(epr_rotation_rectify_calibrated(&K, &R, &C0, &K, &R, &Cz, NULL, &H0, &H1, NULL),
                     EPR_ERR_DEGENERATE);
    assert_int_equal(epr_rotation_rectify_calibrated(&K, &R, &C0, &K, &R, &Cn, NULL, &H0, &H1, NULL),
                     EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rotation_rectify_calibrated(&K, &bad, &C0, &K, &R, &C1, NULL, &H0, &H1, NULL),
                     EPR_ERR_NOT_ROTATION);
    assert_int_equal(epr_rotation_rectify_calibrated(&K, &R, &C0, &Kbad, &R, &C1, NULL, &H0, &H1, NULL),
                     EPR_ERR_SINGULAR);
    assert_int_equal(epr_rotation_rectify_calibrated(&K, &R, &C0, &K, &R, &C1, &Kbad, &H0, &H1, NULL),
                     EPR_ERR_SINGULAR);
    assert_int_equal(epr_rotation_rectify_calibrated(&K, &R, &C0, &K, &R, &C1, NULL, NULL, &H1, NULL),
                     EPR_ERR_NULL);
    assert_int_equal(epr_rotation_rectify_calibrated(&K, &R, NULL, &K, &R, &C1, NULL, &H0, &H1, NULL),
                     EPR_ERR_NULL);
}

static void test_kat(void **state)
{
    (void)state;
    assert_int_equal(kat_rotation(stderr), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_intrinsics),
        cmocka_unit_test(test_rodrigues_properties),
        cmocka_unit_test(test_rodrigues_small_angles),
        cmocka_unit_test(test_rodrigues_errors),
        cmocka_unit_test(test_axis_angle_round_trip),
        cmocka_unit_test(test_axis_angle_random),
        cmocka_unit_test(test_axis_angle_rejects),
        cmocka_unit_test(test_homography_properties),
        cmocka_unit_test(test_homography_small_angles),
        cmocka_unit_test(test_homography_errors),
        cmocka_unit_test(test_power_group_laws),
        cmocka_unit_test(test_power_errors),
        cmocka_unit_test(test_reproject_to_parallel),
        cmocka_unit_test(test_reproject_errors),
        cmocka_unit_test(test_rectify_calibrated),
        cmocka_unit_test(test_rectify_calibrated_knew_default),
        cmocka_unit_test(test_rectify_calibrated_errors),
        cmocka_unit_test(test_kat),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
