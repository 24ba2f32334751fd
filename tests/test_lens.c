/* Tests of the lens models (lens.h): known answers computed independently
 * (plain Python from the formulas of lens.h, agreeing with OpenCV 4.6's
 * cv2.projectPoints / cv2.fisheye.projectPoints to 2e-16), the valid field
 * (fold radii found by dense sampling + bisection in Python), seeded
 * round trips, pixel helpers, and every status. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <cmocka.h>

#include "epirect/lens.h"
#include "epirect/rotation.h"
#include "testutil.h"
#include "kat_lens.h"

static const double k_brown[5] = {-0.28, 0.07, 0.0012, -0.0008, -0.01};
static const double k_rational[8] = {0.3, -0.12, 0.0005, 0.0011, 0.02, 0.55, -0.09, 0.04};
static const double k_fisheye[4] = {-0.013, 0.0021, -0.0005, 0.0001};

typedef struct kat_pt { double x, y, xd, yd; } kat_pt;

static const kat_pt kat_brown[] = {
    {0, 0, 0, 0},
    {0.3, -0.2, 0.28903630899999999, -0.192604206},
    {-0.7, 0.45, -0.58753760732812499, 0.37817760471093753},
    {1.1, 0.8, 0.72278062499999995, 0.52895499999999995},
    {-0.05, 1.3, -0.035420816148437499, 0.88776821985937493},
};
static const kat_pt kat_rational[] = {
    {0, 0, 0, 0},
    {0.3, -0.2, 0.29101496047918057, -0.19384964031945376},
    {-0.7, 0.45, -0.59787745922214419, 0.38518574164280706},
    {1.0, 0.8, 0.68955941711073032, 0.55102433368858428},
    {-0.05, 1.3, -0.031967744345389786, 0.88041310298013431},
};
static const kat_pt kat_fisheye[] = {
    {0, 0, 0, 0},
    {0.3, -0.2, 0.2874886529872091, -0.19165910199147276},
    {-0.7, 0.45, -0.58041801055268438, 0.3731258639267257},
    {1.1, 0.8, 0.75001450850626217, 0.54546509709546331},
    {-0.05, 1.3, -0.034843855798009742, 0.90594025074825324},
};

static void check_kat(epr_lens_model model, const double *k, int n, const kat_pt *p, int np)
{
    epr_lens L;
    int i;
    assert_int_equal(epr_lens_init(model, k, n, &L), EPR_OK);
    for (i = 0; i < np; i++) {
        double xd, yd, x, y;
        int it = -1;
        assert_int_equal(epr_lens_distort(&L, p[i].x, p[i].y, &xd, &yd), EPR_OK);
        assert_true(fabs(xd - p[i].xd) <= 4e-16 && fabs(yd - p[i].yd) <= 4e-16);
        assert_int_equal(epr_lens_undistort(&L, p[i].xd, p[i].yd, &x, &y, &it), EPR_OK);
        assert_true(fabs(x - p[i].x) <= 1e-11 && fabs(y - p[i].y) <= 1e-11);
        assert_true(it >= 0 && it <= 200 + EPR_LENS_UNDISTORT_MAX_ITER);
    }
}

static void test_known_answers(void **state)
{
    (void)state;
    check_kat(EPR_LENS_BROWN, k_brown, 5, kat_brown, 5);
    check_kat(EPR_LENS_RATIONAL, k_rational, 8, kat_rational, 5);
    check_kat(EPR_LENS_FISHEYE, k_fisheye, 4, kat_fisheye, 5);
}

/* Brown with k3 = 0 given as 4 coefficients equals the 5-coefficient form,
 * and NONE is the identity. */
static void test_four_coefficients_and_none(void **state)
{
    const double k4[4] = {-0.2, 0.05, 0.001, 0.002}, k5[5] = {-0.2, 0.05, 0.001, 0.002, 0.0};
    epr_lens a, b, z;
    double x1, y1, x2, y2;
    (void)state;
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, k4, 4, &a), EPR_OK);
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, k5, 5, &b), EPR_OK);
    assert_int_equal(epr_lens_distort(&a, 0.4, -0.3, &x1, &y1), EPR_OK);
    assert_int_equal(epr_lens_distort(&b, 0.4, -0.3, &x2, &y2), EPR_OK);
    assert_true(x1 == x2 && y1 == y2);
    assert_int_equal(epr_lens_init(EPR_LENS_NONE, NULL, 0, &z), EPR_OK);
    assert_int_equal(epr_lens_distort(&z, 0.4, -0.3, &x1, &y1), EPR_OK);
    assert_true(x1 == 0.4 && y1 == -0.3);
    assert_int_equal(epr_lens_undistort(&z, 0.4, -0.3, &x1, &y1, NULL), EPR_OK);
    assert_true(x1 == 0.4 && y1 == -0.3);
    assert_true(z.r_valid == EPR_LENS_R_MAX);
}

/* Fold radii against an independent search (Python: the first sign change,
 * on a 200000-step grid then by bisection, of min(s - 12 P r, g' - 12 P r, D)
 * with g = r s the radial map, P = |p1| + |p2|, D the rational denominator;
 * fisheye: of d theta_d / d theta). The library stops where its polynomials
 * fall below 1e-9 of their terms' scale: within 1e-8. */
static void test_fold_radius(void **state)
{
    static const double k1[5] = {-0.3, 0, 0, 0, 0}, kp[8] = {0, 0, 0, 0, 0, -0.5, 0, 0};
    static const double kf[4] = {-0.2, 0, 0, 0}, kpin[5] = {0.1, 0.01, 0, 0, 0};
    epr_lens L;
    (void)state;
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, k1, 5, &L), EPR_OK);
    assert_true(fabs(L.r_valid - 1.0540925533894598) <= 1e-8);
    assert_true(L.r_valid <= 1.0540925533894598);
    assert_true(fabs(L.rd_valid - 0.70272836892630663) <= 1e-8);
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, k_brown, 5, &L), EPR_OK);
    assert_true(fabs(L.r_valid - 1.5450084820321377) <= 1e-8);
    assert_true(fabs(L.rd_valid - 0.91846444470088795) <= 1e-8);
    assert_int_equal(epr_lens_init(EPR_LENS_RATIONAL, k_rational, 8, &L), EPR_OK);
    assert_true(fabs(L.r_valid - 1.3376896670437339) <= 1e-8);
    assert_true(fabs(L.rd_valid - 0.88048185566197457) <= 1e-8);
    /* the rational denominator's zero (a pole at r = sqrt 2) bounds the field */
    assert_int_equal(epr_lens_init(EPR_LENS_RATIONAL, kp, 8, &L), EPR_OK);
    assert_true(fabs(L.r_valid - 1.4142135623730949) <= 1e-8 && L.rd_valid > 1e6);
    assert_int_equal(epr_lens_init(EPR_LENS_FISHEYE, kf, 4, &L), EPR_OK);
    assert_true(fabs(L.r_valid - 3.4801996880611026) <= 1e-7);
    assert_true(fabs(L.rd_valid - 0.86066296582387036) <= 1e-8);
    /* no fold: the whole searched field */
    assert_int_equal(epr_lens_init(EPR_LENS_FISHEYE, k_fisheye, 4, &L), EPR_OK);
    assert_true(L.r_valid == EPR_LENS_R_MAX);
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, kpin, 5, &L), EPR_OK);
    assert_true(L.r_valid == EPR_LENS_R_MAX);
}

/* Random lenses of each model with coefficients of real calibrations'
 * size (barrel and pincushion, tangential up to 2e-3). */
static void random_lens(tu_rng *r, int which, epr_lens *L)
{
    double k[8];
    int i;
    if (which == 2) {
        for (i = 0; i < 4; i++) k[i] = tu_uniform(r, -0.05, 0.05) / (double)(i + 1);
        assert_int_equal(epr_lens_init(EPR_LENS_FISHEYE, k, 4, L), EPR_OK);
        return;
    }
    k[0] = tu_uniform(r, -0.4, 0.3);
    k[1] = tu_uniform(r, -0.1, 0.2);
    k[2] = tu_uniform(r, -2e-3, 2e-3);
    k[3] = tu_uniform(r, -2e-3, 2e-3);
    k[4] = tu_uniform(r, -0.05, 0.05);
    k[5] = tu_uniform(r, -0.1, 0.5);
    k[6] = tu_uniform(r, -0.05, 0.1);
    k[7] = tu_uniform(r, -0.02, 0.05);
    assert_int_equal(epr_lens_init(which ? EPR_LENS_RATIONAL : EPR_LENS_BROWN, k, which ? 8 : 5, L), EPR_OK);
}

/* undistort(distort(x)) = x and distort(undistort(xd)) = xd over the valid
 * field, to the stated tolerance; the iteration count stays small. */
static void test_round_trip(void **state)
{
    tu_rng r;
    int which, n, maxit = 0;
    long itsum = 0, cnt = 0;
    (void)state;
    tu_seed(&r, 11);
    for (which = 0; which < 3; which++)
        for (n = 0; n < 300; n++) {
            epr_lens L;
            double rmax, a, x, y, xd, yd, bx, by, cx, cy, tol;
            int it, j;
            random_lens(&r, which, &L);
            rmax = L.r_valid < 3.0 ? 0.9 * L.r_valid : 3.0;
            for (j = 0; j < 20; j++) {
                double rr = rmax * sqrt(tu_uniform(&r, 0.0, 1.0));
                a = tu_uniform(&r, -3.14159, 3.14159);
                x = rr * cos(a);
                y = rr * sin(a);
                assert_int_equal(epr_lens_distort(&L, x, y, &xd, &yd), EPR_OK);
                assert_int_equal(epr_lens_undistort(&L, xd, yd, &bx, &by, &it), EPR_OK);
                assert_true(fabs(bx - x) <= 1e-9 * (1.0 + rr) && fabs(by - y) <= 1e-9 * (1.0 + rr));
                assert_int_equal(epr_lens_distort(&L, bx, by, &cx, &cy), EPR_OK);
                tol = EPR_LENS_UNDISTORT_TOL * fmax(1.0, fmax(fabs(xd), fabs(yd)));
                assert_true(fabs(cx - xd) <= tol && fabs(cy - yd) <= tol);
                itsum += it;
                cnt++;
                if (it > maxit) maxit = it;
            }
        }
    print_message("undistort: %ld points, mean %.2f, max %d iterations\n", cnt, (double)itsum / (double)cnt, maxit);
    assert_true(maxit <= 60);
}

/* Independent check of the valid field: the radial map, sampled densely
 * (on the ideal side, through the public distort along the x axis with the
 * tangential terms off), strictly increases up to r_valid; where the field
 * ends before EPR_LENS_R_MAX it stops increasing just beyond. */
static void test_field_monotonic(void **state)
{
    tu_rng r;
    int n, folded = 0;
    (void)state;
    tu_seed(&r, 12);
    for (n = 0; n < 200; n++) {
        epr_lens L;
        double prev = -1.0, k[8];
        int i, which = n % 3;
        random_lens(&r, which, &L);
        for (i = 0; i < 8; i++) k[i] = L.k[i];
        if (which != 2) k[2] = k[3] = 0.0;
        assert_int_equal(epr_lens_init(L.model, k, which == 2 ? 4 : (which ? 8 : 5), &L), EPR_OK);
        for (i = 0; i <= 4000; i++) {
            double x = (i == 4000 ? 1.0 : (double)i / 4000.0) * L.r_valid, xd, yd;
            if (L.r_valid == EPR_LENS_R_MAX && i > 1000) break;  /* huge radii: sampled coarsely enough below */
            assert_int_equal(epr_lens_distort(&L, x, 0.0, &xd, &yd), EPR_OK);
            assert_true(xd > prev || i == 0);
            prev = xd;
        }
        if (L.r_valid < EPR_LENS_R_MAX) {
            /* just beyond r_valid the map falls (a fold) or has passed the
             * rational denominator's zero (r_d negative or huge) */
            epr_lens U = L;
            double r1 = L.r_valid * (1.0 + 1e-4), h = 1e-6 * L.r_valid, xa, xb, xc, y0;
            U.r_valid = EPR_LENS_R_MAX;
            assert_int_equal(epr_lens_distort(&U, r1 - h, 0.0, &xa, &y0), EPR_OK);
            assert_int_equal(epr_lens_distort(&U, r1 + h, 0.0, &xb, &y0), EPR_OK);
            assert_int_equal(epr_lens_distort(&U, r1, 0.0, &xc, &y0), EPR_OK);
            assert_true(xb < xa || xc < 0.0 || xc > 1e6);
            assert_int_equal(epr_lens_distort(&L, r1, 0.0, &xb, &y0), EPR_ERR_LENS_FOLD);
            folded++;
        }
    }
    assert_true(folded > 20);
}

/* Pixel helpers are the normalised functions between K^-1 and K;
 * project/ray agree with them; a skewed K is honoured. */
static void test_pixel_helpers(void **state)
{
    epr_lens L;
    epr_mat3 K = {{800.0, 0.0, 319.5, 0.0, 790.0, 239.5, 0.0, 0.0, 1.0}};
    epr_vec3 ray = {{0.3 * 2.0, -0.2 * 2.0, 2.0}}, back;
    double ud, vd, u, v, pu, pv;
    int s;
    (void)state;
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, k_brown, 5, &L), EPR_OK);
    for (s = 0; s < 2; s++) {
        double y = -0.2, x = 0.3;
        K.m[1] = s ? 3.0 : 0.0;
        assert_int_equal(epr_lens_distort_pixel(&L, &K, 800.0 * x + K.m[1] * y + 319.5, 790.0 * y + 239.5, &ud, &vd), EPR_OK);
        assert_true(fabs(ud - (800.0 * 0.28903630899999999 + K.m[1] * -0.192604206 + 319.5)) <= 1e-9);
        assert_true(fabs(vd - (790.0 * -0.192604206 + 239.5)) <= 1e-9);
        assert_int_equal(epr_lens_project(&L, &K, &ray, &pu, &pv), EPR_OK);
        assert_true(fabs(pu - ud) <= 1e-9 && fabs(pv - vd) <= 1e-9);
        assert_int_equal(epr_lens_undistort_pixel(&L, &K, ud, vd, &u, &v), EPR_OK);
        assert_true(fabs(u - (800.0 * x + K.m[1] * y + 319.5)) <= 1e-8 && fabs(v - (790.0 * y + 239.5)) <= 1e-8);
        assert_int_equal(epr_lens_ray(&L, &K, ud, vd, &back), EPR_OK);
        assert_true(fabs(back.v[0] - 0.3) <= 1e-11 && fabs(back.v[1] + 0.2) <= 1e-11 && back.v[2] == 1.0);
    }
}

/* Fold checks: radius and image field, at and around the boundary. */
static void test_fold_checks(void **state)
{
    static const double k1[5] = {-0.3, 0, 0, 0, 0};
    epr_lens L;
    epr_mat3 K = {{500.0, 0.0, 319.5, 0.0, 500.0, 239.5, 0.0, 0.0, 1.0}};
    (void)state;
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, k1, 5, &L), EPR_OK);
    assert_int_equal(epr_lens_check_radius(&L, 0.0), EPR_OK);
    assert_int_equal(epr_lens_check_radius(&L, L.r_valid), EPR_OK);
    assert_int_equal(epr_lens_check_radius(&L, 1.06), EPR_ERR_LENS_FOLD);
    assert_int_equal(epr_lens_check_radius(&L, -1.0), EPR_ERR_ARG);
    assert_int_equal(epr_lens_check_radius(&L, NAN), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_lens_check_radius(NULL, 1.0), EPR_ERR_NULL);
    /* corner radius of 640x480 at f = 500: 0.8 / 500 * 400 = 0.799 > rd_valid 0.7027 */
    assert_int_equal(epr_lens_check_field(&L, &K, 640, 480), EPR_ERR_LENS_FOLD);
    K.m[0] = K.m[4] = 600.0;   /* 0.666 < 0.7027 */
    assert_int_equal(epr_lens_check_field(&L, &K, 640, 480), EPR_OK);
    /* the field check is what the undistortion of the corners needs */
    {
        double u, v;
        assert_int_equal(epr_lens_undistort_pixel(&L, &K, 0.0, 0.0, &u, &v), EPR_OK);
        K.m[0] = K.m[4] = 500.0;
        assert_int_equal(epr_lens_undistort_pixel(&L, &K, 0.0, 0.0, &u, &v), EPR_ERR_NO_CONVERGENCE);
    }
    assert_int_equal(epr_lens_check_field(&L, &K, 0, 480), EPR_ERR_SIZE);
    assert_int_equal(epr_lens_check_field(&L, &K, 640, 1000001), EPR_ERR_SIZE);
    assert_int_equal(epr_lens_check_field(&L, NULL, 640, 480), EPR_ERR_NULL);
    K.m[8] = 2.0;
    assert_int_equal(epr_lens_check_field(&L, &K, 640, 480), EPR_ERR_ARG);
}

/* Every status of every function. */
static void test_statuses(void **state)
{
    epr_lens L, B;
    epr_mat3 K = {{500.0, 0.0, 319.5, 0.0, 500.0, 239.5, 0.0, 0.0, 1.0}}, Kb;
    epr_vec3 ray = {{0.1, 0.1, 1.0}};
    double a, b, nanc[5] = {-0.1, NAN, 0, 0, 0};
    (void)state;
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, k_brown, 5, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, NULL, 5, &L), EPR_ERR_NULL);
    assert_int_equal(epr_lens_init((epr_lens_model)7, k_brown, 5, &L), EPR_ERR_ARG);
    assert_int_equal(epr_lens_init((epr_lens_model)-1, k_brown, 5, &L), EPR_ERR_ARG);
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, k_brown, 3, &L), EPR_ERR_SIZE);
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, k_rational, 8, &L), EPR_ERR_SIZE);
    assert_int_equal(epr_lens_init(EPR_LENS_RATIONAL, k_brown, 5, &L), EPR_ERR_SIZE);
    assert_int_equal(epr_lens_init(EPR_LENS_FISHEYE, k_brown, 5, &L), EPR_ERR_SIZE);
    assert_int_equal(epr_lens_init(EPR_LENS_NONE, k_brown, 1, &L), EPR_ERR_SIZE);
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, nanc, 5, &L), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, k_brown, 5, &L), EPR_OK);

    assert_int_equal(epr_lens_distort(NULL, 0.1, 0.1, &a, &b), EPR_ERR_NULL);
    assert_int_equal(epr_lens_distort(&L, 0.1, 0.1, NULL, &b), EPR_ERR_NULL);
    assert_int_equal(epr_lens_distort(&L, 0.1, 0.1, &a, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_lens_distort(&L, NAN, 0.1, &a, &b), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_lens_distort(&L, 0.1, INFINITY, &a, &b), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_lens_distort(&L, 2.0, 0.1, &a, &b), EPR_ERR_LENS_FOLD);
    assert_int_equal(epr_lens_distort(&L, 1e300, 1e300, &a, &b), EPR_ERR_LENS_FOLD);
    /* a lens not built by epr_lens_init */
    B = L; B.model = (epr_lens_model)9;
    assert_int_equal(epr_lens_distort(&B, 0.1, 0.1, &a, &b), EPR_ERR_ARG);
    B = L; B.r_valid = 0.0;
    assert_int_equal(epr_lens_distort(&B, 0.1, 0.1, &a, &b), EPR_ERR_ARG);
    B = L; B.r_valid = 2.0 * EPR_LENS_R_MAX;
    assert_int_equal(epr_lens_undistort(&B, 0.1, 0.1, &a, &b, NULL), EPR_ERR_ARG);
    B = L; B.rd_valid = -1.0;
    assert_int_equal(epr_lens_check_radius(&B, 0.1), EPR_ERR_ARG);
    B = L; B.k[4] = NAN;
    assert_int_equal(epr_lens_distort(&B, 0.1, 0.1, &a, &b), EPR_ERR_NOT_FINITE);
    B = L; B.rd_valid = INFINITY;
    assert_int_equal(epr_lens_distort(&B, 0.1, 0.1, &a, &b), EPR_ERR_NOT_FINITE);

    assert_int_equal(epr_lens_undistort(NULL, 0.1, 0.1, &a, &b, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_lens_undistort(&L, 0.1, 0.1, NULL, &b, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_lens_undistort(&L, 0.1, 0.1, &a, NULL, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_lens_undistort(&L, NAN, 0.1, &a, &b, NULL), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_lens_undistort(&L, 0.95, 0.0, &a, &b, NULL), EPR_ERR_NO_CONVERGENCE);
    assert_int_equal(epr_lens_undistort(&L, 1e200, 1e200, &a, &b, NULL), EPR_ERR_NO_CONVERGENCE);

    assert_int_equal(epr_lens_distort_pixel(&L, NULL, 1, 1, &a, &b), EPR_ERR_NULL);
    assert_int_equal(epr_lens_distort_pixel(&L, &K, NAN, 1, &a, &b), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_lens_distort_pixel(&L, &K, 1e5, 1, &a, &b), EPR_ERR_LENS_FOLD);
    assert_int_equal(epr_lens_undistort_pixel(&L, &K, 1, 1, NULL, &b), EPR_ERR_NULL);
    assert_int_equal(epr_lens_undistort_pixel(&L, &K, 1, INFINITY, &a, &b), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_lens_undistort_pixel(&L, &K, 1e5, 1, &a, &b), EPR_ERR_NO_CONVERGENCE);
    Kb = K; Kb.m[3] = 1.0;
    assert_int_equal(epr_lens_distort_pixel(&L, &Kb, 1, 1, &a, &b), EPR_ERR_ARG);
    Kb = K; Kb.m[0] = -500.0;
    assert_int_equal(epr_lens_undistort_pixel(&L, &Kb, 1, 1, &a, &b), EPR_ERR_ARG);
    Kb = K; Kb.m[4] = 0.0;
    assert_int_equal(epr_lens_project(&L, &Kb, &ray, &a, &b), EPR_ERR_ARG);
    Kb = K; Kb.m[2] = NAN;
    assert_int_equal(epr_lens_ray(&L, &Kb, 1, 1, &ray), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_lens_project(&L, &K, NULL, &a, &b), EPR_ERR_NULL);
    ray.v[2] = 0.0;
    assert_int_equal(epr_lens_project(&L, &K, &ray, &a, &b), EPR_ERR_LENS_FOLD);
    ray.v[2] = -1.0;
    assert_int_equal(epr_lens_project(&L, &K, &ray, &a, &b), EPR_ERR_LENS_FOLD);
    ray.v[2] = 1e-320;
    assert_int_equal(epr_lens_project(&L, &K, &ray, &a, &b), EPR_ERR_LENS_FOLD);
    ray.v[0] = NAN;
    assert_int_equal(epr_lens_project(&L, &K, &ray, &a, &b), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_lens_ray(&L, &K, 1, 1, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_lens_ray(&L, &K, 1e5, 1, &ray), EPR_ERR_NO_CONVERGENCE);
}

/* The fisheye's own atan: against libm over a sweep (a few ulp). */
static void test_fisheye_vs_libm(void **state)
{
    epr_lens L;
    int i;
    double worst = 0.0;
    (void)state;
    assert_int_equal(epr_lens_init(EPR_LENS_FISHEYE, k_fisheye, 4, &L), EPR_OK);
    for (i = 1; i <= 20000; i++) {
        double r = pow(10.0, -6.0 + 9.0 * (double)i / 20000.0), xd, yd, th, t2, want, e;
        if (r > L.r_valid) break;
        assert_int_equal(epr_lens_distort(&L, r, 0.0, &xd, &yd), EPR_OK);
        th = atan(r);
        t2 = th * th;
        want = th * (1 + k_fisheye[0] * t2 + k_fisheye[1] * t2 * t2 + k_fisheye[2] * t2 * t2 * t2 +
                     k_fisheye[3] * t2 * t2 * t2 * t2);
        e = fabs(xd - want) / want;
        if (e > worst) worst = e;
        assert_true(yd == 0.0);
    }
    print_message("fisheye theta_d vs libm atan: max relative difference %.3g\n", worst);
    assert_true(worst <= 2e-15);
}

/* The self-test's vectors (also run on the Cortex-M4). */
static void test_kat(void **state)
{
    (void)state;
    assert_int_equal(kat_lens(stdout), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_known_answers),
        cmocka_unit_test(test_four_coefficients_and_none),
        cmocka_unit_test(test_fold_radius),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_field_monotonic),
        cmocka_unit_test(test_pixel_helpers),
        cmocka_unit_test(test_fold_checks),
        cmocka_unit_test(test_statuses),
        cmocka_unit_test(test_fisheye_vs_libm),
        cmocka_unit_test(test_kat),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
