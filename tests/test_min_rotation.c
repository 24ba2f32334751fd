/* Tests of epr_min_rotation_solve (section 2.3, eq. 9-11 with the design notes'
 * corrections): the result sends the epipole exactly to infinity on the x
 * axis, its angle is the angle between K^-1 e and the image plane, no other
 * rotation doing the same is smaller, and bad inputs are rejected. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <cmocka.h>

#include "epirect/min_rotation.h"
#include "epirect/rotation.h"
#include "testutil.h"
#include "kat_min_rotation.h"

#define PI 3.14159265358979323846

static void matvec(const epr_mat3 *a, const double *v, double *o)
{
    int r;
    for (r = 0; r < 3; r++)
        o[r] = a->m[3 * r] * v[0] + a->m[3 * r + 1] * v[1] + a->m[3 * r + 2] * v[2];
}

static void matmul(const epr_mat3 *a, const epr_mat3 *b, epr_mat3 *o)
{
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            o->m[3 * r + c] = a->m[3 * r] * b->m[c] + a->m[3 * r + 1] * b->m[3 + c]
                            + a->m[3 * r + 2] * b->m[6 + c];
}

/* Rotation angle in [0, pi], accurate at both ends: atan2(|skew|, cos). */
static double rot_angle(const epr_mat3 *R)
{
    double v[3] = {0.5 * (R->m[7] - R->m[5]), 0.5 * (R->m[2] - R->m[6]), 0.5 * (R->m[3] - R->m[1])};
    return atan2(tu_norm3(v), 0.5 * (R->m[0] + R->m[4] + R->m[8] - 1.0));
}

/* p = K^-1 e for the zero-skew, square-pixel K of testutil, written out. */
static void back_project(const epr_mat3 *K, const double *e, double *p)
{
    double f = K->m[0];
    p[0] = (e[0] - K->m[2] * e[2]) / f;
    p[1] = (e[1] - K->m[5] * e[2]) / f;
    p[2] = e[2];
}

enum { EP_FINITE, EP_NEAR_INF, EP_AT_INF, EP_KINDS };

/* A homogeneous epipole of the given kind, times a random scale of either
 * sign. Finite epipoles range from near the principal point to far away. */
static void random_epipole(tu_rng *r, const epr_mat3 *K, int kind, double *e)
{
    double scale = pow(10.0, tu_uniform(r, -6.0, 6.0)) * (tu_uniform(r, 0, 1) < 0.5 ? -1.0 : 1.0);
    double a = tu_uniform(r, -PI, PI);
    int i;
    if (kind == EP_FINITE) {
        /* distance from the principal point log-uniform in [1e-3, 1e5] px */
        double d = pow(10.0, tu_uniform(r, -3.0, 5.0));
        e[0] = K->m[2] + d * cos(a);
        e[1] = K->m[5] + d * sin(a);
        e[2] = 1.0;
    } else {
        e[0] = cos(a);
        e[1] = sin(a);
        e[2] = kind == EP_AT_INF ? 0.0
             : pow(10.0, tu_uniform(r, -12.0, -3.0)) * (tu_uniform(r, 0, 1) < 0.5 ? -1.0 : 1.0);
    }
    for (i = 0; i < 3; i++) e[i] *= scale;
}

static void test_sends_epipole_to_x_infinity(void **state)
{
    tu_rng rng;
    int t, i, kind;
    double worst_z = 0, worst_y = 0, worst_th = 0, worst_einf = 0, worst_R = 0, worst_M = 0;
    double worst_axis = 0;
    (void)state;
    tu_seed(&rng, 1001);
    for (kind = 0; kind < EP_KINDS; kind++)
        for (t = 0; t < 1000; t++) {
            epr_mat3 K, Ki, Rz, Rref, Rmin_ref, tmp, Mref;
            epr_vec3 ev;
            epr_min_rotation_result r;
            double e[3], p[3], me[3], nme, pn, expect, err, cp, sp, mx;
            tu_random_K_any(&rng, &K);
            random_epipole(&rng, &K, kind, e);
            for (i = 0; i < 3; i++) ev.v[i] = e[i];
            assert_int_equal(epr_min_rotation_solve(&ev, &K, &r), EPR_OK);

            /* M e = (X, 0, 0): a point at infinity on the x axis */
            matvec(&r.M, e, me);
            nme = tu_norm3(me);
            err = fabs(me[2]) / nme; if (err > worst_z) worst_z = err;
            err = fabs(me[1]) / nme; if (err > worst_y) worst_y = err;
            err = fabs(fabs(r.e_inf.v[0]) - 1.0);
            if (fabs(r.e_inf.v[1]) > err) err = fabs(r.e_inf.v[1]);
            if (fabs(r.e_inf.v[2]) > err) err = fabs(r.e_inf.v[2]);
            if (err > worst_einf) worst_einf = err;
            assert_true(r.e_inf.v[0] * me[0] > 0.0);   /* e_inf is M e, same sign */

            /* |theta| is the angle between K^-1 e and the image plane */
            back_project(&K, e, p);
            pn = tu_norm3(p);
            /* asin(|c|/|p|), switching to the equal acos(rho/|p|) where asin
             * is ill-conditioned (near pi/2) */
            expect = fabs(p[2]) < hypot(p[0], p[1]) ? asin(fabs(p[2]) / pn)
                                                    : acos(hypot(p[0], p[1]) / pn);
            err = fabs(fabs(r.theta) - expect); if (err > worst_th) worst_th = err;
            assert_true(fabs(r.theta) < PI / 2);
            if (kind == EP_AT_INF) assert_true(r.theta == 0.0);

            /* eq. 11: unit axis in the image plane, orthogonal to p */
            err = fabs(tu_norm3(r.axis.v) - 1.0);
            if (fabs(tu_dot3(r.axis.v, p)) / pn > err) err = fabs(tu_dot3(r.axis.v, p)) / pn;
            if (err > worst_axis) worst_axis = err;
            assert_true(r.axis.v[2] == 0.0);

            /* phi reduced to (-pi/2, pi/2] */
            assert_true(r.phi > -PI / 2 && r.phi <= PI / 2);

            /* R_min = Rodrigues(axis, theta), R = Rz(-phi) R_min, M = K R K^-1 */
            tu_ref_rodrigues(r.axis.v, r.theta, &Rmin_ref);
            err = tu_mat3_maxdiff(&Rmin_ref, &r.R_min); if (err > worst_R) worst_R = err;
            cp = cos(r.phi); sp = sin(r.phi);
            Rz.m[0] = cp;  Rz.m[1] = sp; Rz.m[2] = 0;
            Rz.m[3] = -sp; Rz.m[4] = cp; Rz.m[5] = 0;
            Rz.m[6] = 0;   Rz.m[7] = 0;  Rz.m[8] = 1;
            matmul(&Rz, &r.R_min, &Rref);
            err = tu_mat3_maxdiff(&Rref, &r.R); if (err > worst_R) worst_R = err;
            assert_int_equal(epr_mat3_inverse(&K, &Ki), EPR_OK);
            matmul(&r.R, &Ki, &tmp);
            matmul(&K, &tmp, &Mref);
            mx = 0;
            for (i = 0; i < 9; i++)
                if (fabs(Mref.m[i]) > mx) mx = fabs(Mref.m[i]);
            err = tu_mat3_maxdiff(&Mref, &r.M) / mx; if (err > worst_M) worst_M = err;
        }
    print_message("min rotation: |Me_z|/|Me| %.3g, |Me_y|/|Me| %.3g, e_inf %.3g, "
                  "|theta| vs asin %.3g, axis %.3g, R %.3g, M %.3g\n",
                  worst_z, worst_y, worst_einf, worst_th, worst_axis, worst_R, worst_M);
    assert_true(worst_z < 1e-12);
    assert_true(worst_y < 1e-12);
    assert_true(worst_einf < 1e-12);
    assert_true(worst_th < 1e-12);
    assert_true(worst_axis < 1e-14);
    assert_true(worst_R < 1e-14);
    assert_true(worst_M < 1e-14);
}

/* The sign of theta in eq. 10 is the one that works: R_min p lies in z = 0,
 * while the opposite sign leaves it at 2 |c| cos(theta) off the plane. */
static void test_sign_convention(void **state)
{
    tu_rng rng;
    int t, i;
    (void)state;
    tu_seed(&rng, 1002);
    for (t = 0; t < 500; t++) {
        epr_mat3 K, Rwrong;
        epr_vec3 ev;
        epr_min_rotation_result r;
        double e[3], p[3], q[3], pn;
        tu_random_K_any(&rng, &K);
        random_epipole(&rng, &K, EP_FINITE, e);
        for (i = 0; i < 3; i++) ev.v[i] = e[i];
        assert_int_equal(epr_min_rotation_solve(&ev, &K, &r), EPR_OK);
        back_project(&K, e, p);
        pn = tu_norm3(p);
        for (i = 0; i < 3; i++) p[i] /= pn;
        matvec(&r.R_min, p, q);
        assert_true(fabs(q[2]) < 1e-14);
        if (fabs(r.theta) > 1e-6) {
            tu_ref_rodrigues(r.axis.v, -r.theta, &Rwrong);
            matvec(&Rwrong, p, q);
            assert_true(fabs(fabs(q[2]) - 2.0 * fabs(p[2]) * cos(r.theta)) < 1e-12);
        }
    }
}

/* Negating the homogeneous epipole negates axis and theta: same rotation. */
static void test_sign_of_e_irrelevant(void **state)
{
    tu_rng rng;
    int t, i, kind;
    double worst = 0;
    (void)state;
    tu_seed(&rng, 1003);
    for (kind = 0; kind < EP_KINDS; kind++)
        for (t = 0; t < 300; t++) {
            epr_mat3 K;
            epr_vec3 ev, en;
            epr_min_rotation_result r1, r2;
            double e[3], d;
            tu_random_K_any(&rng, &K);
            random_epipole(&rng, &K, kind, e);
            for (i = 0; i < 3; i++) { ev.v[i] = e[i]; en.v[i] = -e[i]; }
            assert_int_equal(epr_min_rotation_solve(&ev, &K, &r1), EPR_OK);
            assert_int_equal(epr_min_rotation_solve(&en, &K, &r2), EPR_OK);
            assert_true(fabs(r1.theta + r2.theta) <= 1e-15);
            assert_true(r1.phi == r2.phi);
            d = tu_mat3_maxdiff(&r1.R, &r2.R);
            if (d > worst) worst = d;
        }
    assert_true(worst < 1e-15);
}

/* Minimality: any rotation Q that sends K^-1 e into the plane z = 0 turns by
 * at least |theta|; the bound is attained, so the test can fail. */
static void test_minimality(void **state)
{
    tu_rng rng;
    int t, j, i, kind;
    double worst_margin = 1e300, worst_tight = 0;
    (void)state;
    tu_seed(&rng, 1004);
    for (kind = 0; kind < EP_KINDS; kind++)
        for (t = 0; t < 200; t++) {
            epr_mat3 K, A, B, Q;
            epr_vec3 ev;
            epr_min_rotation_result r;
            double e[3], p[3], pn, u[3], ax[3], s, c, q[3];
            tu_random_K_any(&rng, &K);
            random_epipole(&rng, &K, kind, e);
            for (i = 0; i < 3; i++) ev.v[i] = e[i];
            assert_int_equal(epr_min_rotation_solve(&ev, &K, &r), EPR_OK);
            back_project(&K, e, p);
            pn = tu_norm3(p);
            for (i = 0; i < 3; i++) p[i] /= pn;
            for (j = 0; j < 51; j++) {
                double psi, gamma, lu;
                if (j == 0) {
                    /* the closest in-plane direction, no extra twist: optimal */
                    lu = hypot(p[0], p[1]);
                    u[0] = p[0] / lu; u[1] = p[1] / lu; u[2] = 0.0;
                    gamma = 0.0;
                } else {
                    psi = tu_uniform(&rng, -PI, PI);
                    u[0] = cos(psi); u[1] = sin(psi); u[2] = 0.0;
                    gamma = (j % 5 == 0) ? 0.0 : tu_uniform(&rng, -PI, PI);
                }
                /* A: the shortest turn p -> u; B: a twist about u */
                tu_cross3(p, u, ax);
                s = tu_norm3(ax);
                c = tu_dot3(p, u);
                if (s > 0) {
                    for (i = 0; i < 3; i++) ax[i] /= s;
                    tu_ref_rodrigues(ax, atan2(s, c), &A);
                } else {
                    ax[0] = 0; ax[1] = 0; ax[2] = 1;
                    tu_ref_rodrigues(ax, c > 0 ? 0.0 : PI, &A);  /* p = -u: half turn */
                }
                tu_ref_rodrigues(u, gamma, &B);
                matmul(&B, &A, &Q);
                matvec(&Q, p, q);
                assert_true(fabs(q[2]) < 1e-12);     /* Q does send p into z = 0 */
                if (j == 0) {
                    double d = fabs(rot_angle(&Q) - fabs(r.theta));
                    if (d > worst_tight) worst_tight = d;
                }
                if (rot_angle(&Q) - fabs(r.theta) < worst_margin)
                    worst_margin = rot_angle(&Q) - fabs(r.theta);
            }
        }
    print_message("minimality: smallest angle(Q) - |theta| = %.3g, optimum attained to %.3g\n",
                  worst_margin, worst_tight);
    assert_true(worst_margin >= -1e-12);
    assert_true(worst_tight < 1e-12);
}

/* Vertical epipolar directions (epipole straight above/below the principal
 * point, or d_x tiny) must give |phi| = pi/2 inside (-pi/2, pi/2], never
 * -pi/2 (a slope of -Inf). */
static void test_vertical_epipole(void **state)
{
    static const double dy[] = {100.0, -100.0, 1e6, -1e6};
    epr_mat3 K;
    epr_vec3 e;
    epr_min_rotation_result r;
    size_t k;
    (void)state;
    assert_int_equal(epr_rotation_intrinsics(1000.0, 639.5, 359.5, &K), EPR_OK);
    for (k = 0; k < sizeof dy / sizeof dy[0]; k++) {
        double me[3];
        e.v[0] = 639.5; e.v[1] = 359.5 + dy[k]; e.v[2] = 1.0;
        assert_int_equal(epr_min_rotation_solve(&e, &K, &r), EPR_OK);
        /* K^-1 e has a rounding-level x, so phi is within an ulp or so of
         * either end of (-pi/2, pi/2], but never -pi/2 itself */
        assert_true(fabs(fabs(r.phi) - PI / 2) < 1e-15);
        assert_true(r.phi > -PI / 2 && r.phi <= PI / 2);
        matvec(&r.M, e.v, me);
        assert_true(fabs(me[1]) <= 1e-12 * tu_norm3(me) && fabs(me[2]) <= 1e-12 * tu_norm3(me));
        /* a hair off vertical on the -y side: the slope is huge and negative */
        e.v[0] = 639.5 + 1e-300 * (dy[k] > 0 ? 1.0 : -1.0);
        assert_int_equal(epr_min_rotation_solve(&e, &K, &r), EPR_OK);
        assert_true(r.phi > -PI / 2 && r.phi <= PI / 2);
    }
    /* at infinity, straight down */
    e.v[0] = 1e-300; e.v[1] = -1.0; e.v[2] = 0.0;
    assert_int_equal(epr_min_rotation_solve(&e, &K, &r), EPR_OK);
    assert_true(r.phi == PI / 2);
    assert_true(r.theta == 0.0);
}

static void test_errors(void **state)
{
    epr_mat3 K, Kbad;
    epr_vec3 e;
    epr_min_rotation_result r;
    int i;
    (void)state;
    assert_int_equal(epr_rotation_intrinsics(1000.0, 639.5, 359.5, &K), EPR_OK);

    /* epipole on the principal point (any homogeneous scale): forward motion */
    e.v[0] = 639.5; e.v[1] = 359.5; e.v[2] = 1.0;
    assert_int_equal(epr_min_rotation_solve(&e, &K, &r), EPR_ERR_EPIPOLE_AT_CENTRE);
    for (i = 0; i < 3; i++) e.v[i] *= -3.0e5;
    assert_int_equal(epr_min_rotation_solve(&e, &K, &r), EPR_ERR_EPIPOLE_AT_CENTRE);
    /* 1e-10 px off: rho = 1e-13 |p|, still the centre */
    e.v[0] = 639.5 + 1e-10; e.v[1] = 359.5; e.v[2] = 1.0;
    assert_int_equal(epr_min_rotation_solve(&e, &K, &r), EPR_ERR_EPIPOLE_AT_CENTRE);
    /* 1e-6 px off is a (very steep) valid epipole */
    e.v[0] = 639.5 + 1e-6;
    assert_int_equal(epr_min_rotation_solve(&e, &K, &r), EPR_OK);

    e.v[0] = NAN; e.v[1] = 0; e.v[2] = 1;
    assert_int_equal(epr_min_rotation_solve(&e, &K, &r), EPR_ERR_NOT_FINITE);
    e.v[0] = 10; e.v[2] = INFINITY;
    assert_int_equal(epr_min_rotation_solve(&e, &K, &r), EPR_ERR_NOT_FINITE);
    e.v[2] = 1;
    Kbad = K; Kbad.m[4] = NAN;
    assert_int_equal(epr_min_rotation_solve(&e, &Kbad, &r), EPR_ERR_NOT_FINITE);
    Kbad = K; Kbad.m[2] = -INFINITY;
    assert_int_equal(epr_min_rotation_solve(&e, &Kbad, &r), EPR_ERR_NOT_FINITE);
    Kbad = K; Kbad.m[0] = 0.0;                /* singular K */
    assert_int_equal(epr_min_rotation_solve(&e, &Kbad, &r), EPR_ERR_SINGULAR);
    Kbad = K; Kbad.m[7] = 1e-3;               /* not upper triangular */
    assert_int_equal(epr_min_rotation_solve(&e, &Kbad, &r), EPR_ERR_ARG);
    e.v[0] = 0; e.v[1] = 0; e.v[2] = 0;       /* no epipole at all */
    assert_int_equal(epr_min_rotation_solve(&e, &K, &r), EPR_ERR_SINGULAR);
    e.v[0] = 1;
    assert_int_equal(epr_min_rotation_solve(NULL, &K, &r), EPR_ERR_NULL);
    assert_int_equal(epr_min_rotation_solve(&e, NULL, &r), EPR_ERR_NULL);
    assert_int_equal(epr_min_rotation_solve(&e, &K, NULL), EPR_ERR_NULL);
}

static void test_kat(void **state)
{
    (void)state;
    assert_int_equal(kat_min_rotation(stderr), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sends_epipole_to_x_infinity),
        cmocka_unit_test(test_sign_convention),
        cmocka_unit_test(test_sign_of_e_irrelevant),
        cmocka_unit_test(test_minimality),
        cmocka_unit_test(test_vertical_epipole),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_kat),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
