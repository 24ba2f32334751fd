/* Tests of calibrated rectification with distortion (stereo.h) on
 * synthetic rigs of known truth: 3D points projected through the true
 * distorting cameras are undistorted and rectified with the outputs and
 * must land on the same row (vertical disparity RMS <= 0.05 px required;
 * the exact calibration gives ~1e-9) and Q must give back their depth;
 * alpha 0 and 1 framing properties, never mirrored, every status. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <cmocka.h>

#include "epirect/stereo.h"
#include "epirect/rotation.h"
#include "testutil.h"

#define W 640
#define H 480

/* A rig: camera 1 about 0.12 to the right (T = -R C1), rotations up to
 * max_deg, lens model 0 Brown, 1 rational, 2 fisheye. */
static void make_rig(tu_rng *r, int model, double max_deg, double side, epr_stereo_calib *c)
{
    double d[8], a = max_deg * 3.14159265358979323846 / 180.0;
    epr_mat3 Rb;
    epr_vec3 C1, b;
    int i, cam;
    for (cam = 0; cam < 2; cam++) {
        epr_mat3 *K = cam ? &c->K1 : &c->K0;
        epr_lens *L = cam ? &c->lens1 : &c->lens0;
        do {   /* redraw a lens that folds inside the image (refused, tested below) */
            tu_random_K(r, 650.0, 800.0, W, H, K);
            K->m[4] *= tu_uniform(r, 0.98, 1.02);
            if (model == 2) {
                for (i = 0; i < 4; i++) d[i] = tu_uniform(r, -0.04, 0.02) / (double)(i + 1);
                assert_int_equal(epr_lens_init(EPR_LENS_FISHEYE, d, 4, L), EPR_OK);
            } else {
                d[0] = tu_uniform(r, -0.3, 0.1);
                d[1] = tu_uniform(r, -0.05, 0.1);
                d[2] = tu_uniform(r, -1e-3, 1e-3);
                d[3] = tu_uniform(r, -1e-3, 1e-3);
                d[4] = tu_uniform(r, -0.02, 0.02);
                d[5] = tu_uniform(r, 0.0, 0.2);
                d[6] = tu_uniform(r, 0.0, 0.05);
                d[7] = tu_uniform(r, 0.0, 0.01);
                assert_int_equal(epr_lens_init(model ? EPR_LENS_RATIONAL : EPR_LENS_BROWN, d, model ? 8 : 5, L), EPR_OK);
            }
        } while (epr_lens_check_field(L, K, W, H) != EPR_OK);
    }
    /* R: camera 1's orientation relative to camera 0; C1 (camera-0
     * coordinates) the baseline, itself turned off camera 0's x axis. */
    tu_random_rotation(r, a, &c->R);
    tu_random_rotation(r, a, &Rb);
    b.v[0] = side * 0.12;
    b.v[1] = 0.0;
    b.v[2] = 0.0;
    assert_int_equal(epr_mat3_apply(&Rb, &b, &C1), EPR_OK);
    assert_int_equal(epr_mat3_apply(&c->R, &C1, &c->T), EPR_OK);
    for (i = 0; i < 3; i++) c->T.v[i] = -c->T.v[i];
}

static int inside(double u, double v, double w, double h, double tol)
{
    return u >= -tol && u <= w - 1 + tol && v >= -tol && v <= h - 1 + tol;
}

/* Project X (camera-0 coordinates) into both source images; 0 if either
 * misses its image or its lens's valid field. */
static int project_pair(const epr_stereo_calib *c, const double *X, double *u0, double *v0,
                        double *u1, double *v1)
{
    epr_vec3 x0, x1;
    int i;
    for (i = 0; i < 3; i++) x0.v[i] = X[i];
    assert_int_equal(epr_mat3_apply(&c->R, &x0, &x1), EPR_OK);
    for (i = 0; i < 3; i++) x1.v[i] += c->T.v[i];
    if (epr_lens_project(&c->lens0, &c->K0, &x0, u0, v0) != EPR_OK) return 0;
    if (epr_lens_project(&c->lens1, &c->K1, &x1, u1, v1) != EPR_OK) return 0;
    return inside(*u0, *v0, W, H, 0.0) && inside(*u1, *v1, W, H, 0.0);
}

/* Vertical disparity and Q on true correspondences, per model, both paths. */
static void check_rig_accuracy(tu_rng *r, int model, int minimal, double *worst_rms, double *worst_depth)
{
    epr_stereo_calib c;
    epr_stereo_params p;
    epr_stereo_rect o;
    double s2 = 0.0;
    int n = 0, tries;
    make_rig(r, model, 10.0, 1.0, &c);
    assert_int_equal(epr_stereo_params_default(&p), EPR_OK);
    p.minimal = minimal;
    p.alpha = tu_uniform(r, 0.0, 1.0);
    p.zero_disparity = (tu_next(r) & 1u) != 0;   /* Q's (cx1 - cx0) term is exercised */
    assert_int_equal(epr_stereo_rectify(&c, W, H, &p, &o), EPR_OK);
    for (tries = 0; tries < 4000 && n < 200; tries++) {
        double X[3], u0, v0, u1, v1, a0, b0, a1, b1, q[4], Xr[3], d;
        int i;
        X[2] = tu_uniform(r, 0.8, 8.0);
        X[0] = X[2] * tu_uniform(r, -0.6, 0.6);
        X[1] = X[2] * tu_uniform(r, -0.45, 0.45);
        if (!project_pair(&c, X, &u0, &v0, &u1, &v1)) continue;
        assert_int_equal(epr_stereo_rectify_point(&c, &o, 0, u0, v0, &a0, &b0), EPR_OK);
        assert_int_equal(epr_stereo_rectify_point(&c, &o, 1, u1, v1, &a1, &b1), EPR_OK);
        s2 += (b0 - b1) * (b0 - b1);
        n++;
        d = a0 - a1;
        for (i = 0; i < 4; i++) q[i] = o.Q[4 * i] * a0 + o.Q[4 * i + 1] * b0 + o.Q[4 * i + 2] * d + o.Q[4 * i + 3];
        for (i = 0; i < 3; i++) Xr[i] = o.R0.m[3 * i] * X[0] + o.R0.m[3 * i + 1] * X[1] + o.R0.m[3 * i + 2] * X[2];
        for (i = 0; i < 3; i++) {
            double e = fabs(q[i] / q[3] - Xr[i]) / X[2];
            if (e > *worst_depth) *worst_depth = e;
        }
    }
    assert_true(n >= 100);
    if (sqrt(s2 / n) > *worst_rms) *worst_rms = sqrt(s2 / n);
}

static void test_vertical_disparity_and_depth(void **state)
{
    tu_rng r;
    int model, minimal, k;
    (void)state;
    tu_seed(&r, 2011);
    for (model = 0; model < 3; model++)
        for (minimal = 0; minimal < 2; minimal++) {
            double rms = 0.0, depth = 0.0;
            for (k = 0; k < 10; k++) check_rig_accuracy(&r, model, minimal, &rms, &depth);
            print_message("model %d minimal %d: worst vertical disparity RMS %.3g px, worst Q error %.3g (relative to Z)\n",
                          model, minimal, rms, depth);
            assert_true(rms <= 0.05);
            assert_true(rms <= 1e-6);
            assert_true(depth <= 1e-8);
        }
}

/* Source border -> rectified, and rectified output border -> source. */
static void framing_props(const epr_stereo_calib *c, const epr_stereo_rect *o, double alpha)
{
    int cam, i;
    for (cam = 0; cam < 2; cam++) {
        double lx = HUGE_VAL, rx = -HUGE_VAL, ty = HUGE_VAL, by = -HUGE_VAL, u, v, a, b, a2, b2;
        /* alpha 0: every output pixel (all border pixels of the output and
         * an interior grid) has a source position inside the source image */
        if (alpha == 0.0) {
            for (i = 0; i < 2 * (o->width + o->height); i++) {
                u = i < 2 * o->width ? (double)(i % o->width) : (i % 2 ? o->width - 1.0 : 0.0);
                v = i < 2 * o->width ? (i < o->width ? 0.0 : o->height - 1.0) : (double)((i - 2 * o->width) / 2);
                assert_int_equal(epr_stereo_source_point(c, o, cam, u, v, &a, &b), EPR_OK);
                assert_true(inside(a, b, W, H, 1e-9));
            }
            for (u = 0; u < o->width; u += 7)
                for (v = 0; v < o->height; v += 7) {
                    assert_int_equal(epr_stereo_source_point(c, o, cam, u, v, &a, &b), EPR_OK);
                    assert_true(inside(a, b, W, H, 1e-9));
                }
        }
        /* every source border pixel, rectified */
        for (i = 0; i < 2 * (W + H); i++) {
            u = i < 2 * W ? (double)(i % W) : (i % 2 ? W - 1.0 : 0.0);
            v = i < 2 * W ? (i < W ? 0.0 : H - 1.0) : (double)((i - 2 * W) / 2);
            assert_int_equal(epr_stereo_rectify_point(c, o, cam, u, v, &a, &b), EPR_OK);
            if (alpha == 1.0) assert_true(inside(a, b, o->width, o->height, 1e-6));
            if (a < lx) lx = a;
            if (a > rx) rx = a;
            if (b < ty) ty = b;
            if (b > by) by = b;
        }
        if (alpha == 1.0) assert_true(lx > -1e-6 && rx < o->width - 1 + 1e-6);
        /* never mirrored, never upside down: edge midpoints keep their order */
        assert_int_equal(epr_stereo_rectify_point(c, o, cam, 0.0, 0.5 * (H - 1), &a, &b), EPR_OK);
        assert_int_equal(epr_stereo_rectify_point(c, o, cam, W - 1.0, 0.5 * (H - 1), &a2, &b2), EPR_OK);
        assert_true(a2 > a);
        assert_int_equal(epr_stereo_rectify_point(c, o, cam, 0.5 * (W - 1), 0.0, &a, &b), EPR_OK);
        assert_int_equal(epr_stereo_rectify_point(c, o, cam, 0.5 * (W - 1), H - 1.0, &a2, &b2), EPR_OK);
        assert_true(b2 > b);
    }
}

/* alpha 0: all valid; alpha 1: all visible, and tight (one image touches
 * the output's edge); f decreases from alpha 0 to 1. Both models, both
 * paths, camera 1 to the right or the left (minimal keeps it upright). */
static void test_framing(void **state)
{
    tu_rng r;
    int k;
    (void)state;
    tu_seed(&r, 2012);
    for (k = 0; k < 24; k++) {
        epr_stereo_calib c;
        epr_stereo_params p;
        epr_stereo_rect o0, o1, oh;
        double side = (k % 4 == 3) ? -1.0 : 1.0, tight;
        make_rig(&r, k % 3, 10.0, side, &c);
        assert_int_equal(epr_stereo_params_default(&p), EPR_OK);
        p.minimal = side < 0.0 || (k % 2) == 0;
        p.zero_disparity = (k % 5) != 1;
        if (k % 6 == 5) { p.out_width = 800; p.out_height = 400; }
        p.alpha = 0.0;
        assert_int_equal(epr_stereo_rectify(&c, W, H, &p, &o0), EPR_OK);
        framing_props(&c, &o0, 0.0);
        p.alpha = 1.0;
        assert_int_equal(epr_stereo_rectify(&c, W, H, &p, &o1), EPR_OK);
        framing_props(&c, &o1, 1.0);
        p.alpha = 0.5;
        assert_int_equal(epr_stereo_rectify(&c, W, H, &p, &oh), EPR_OK);
        assert_true(o0.Kn0.m[0] >= oh.Kn0.m[0] && oh.Kn0.m[0] >= o1.Kn0.m[0]);
        assert_true(fabs(oh.Kn0.m[0] - 0.5 * (o0.Kn0.m[0] + o1.Kn0.m[0])) <= 1e-9 * o0.Kn0.m[0]);
        assert_true(o0.width == (p.out_width ? p.out_width : W) && o0.height == (p.out_height ? p.out_height : H));
        if (p.zero_disparity) assert_true(o0.Kn0.m[2] == o0.Kn1.m[2]);
        assert_true((o0.baseline > 0.0) == (side > 0.0));
        /* tight at alpha 1: moving the output by a little more would cut something */
        {
            double a, b, lo = HUGE_VAL, hi = -HUGE_VAL, tp = HUGE_VAL, bt = -HUGE_VAL;
            int cam, i;
            for (cam = 0; cam < 2; cam++)
                for (i = 0; i < 2 * (W + H); i++) {
                    double u = i < 2 * W ? (double)(i % W) : (i % 2 ? W - 1.0 : 0.0);
                    double v = i < 2 * W ? (i < W ? 0.0 : H - 1.0) : (double)((i - 2 * W) / 2);
                    assert_int_equal(epr_stereo_rectify_point(&c, &o1, cam, u, v, &a, &b), EPR_OK);
                    if (p.zero_disparity || cam == 0) { if (a < lo) lo = a; if (a > hi) hi = a; }
                    if (b < tp) tp = b;
                    if (b > bt) bt = b;
                }
            /* with one cx, the joined extents fill one output dimension exactly */
            tight = fmin(fabs(bt - tp - (o1.height - 1)), fabs(hi - lo - (o1.width - 1)));
            if (p.zero_disparity) assert_true(tight <= 1e-6);
        }
    }
}

/* Every status of epr_stereo_rectify and the point maps. */
static void test_statuses(void **state)
{
    tu_rng r;
    epr_stereo_calib c, b;
    epr_stereo_params p, q;
    epr_stereo_rect o;
    static const double fold[5] = {-0.45, 0, 0, 0, 0};
    (void)state;
    tu_seed(&r, 2013);
    make_rig(&r, 0, 5.0, 1.0, &c);
    assert_int_equal(epr_stereo_params_default(&p), EPR_OK);
    assert_int_equal(epr_stereo_params_default(NULL), EPR_ERR_NULL);
    assert_int_equal(epr_stereo_rectify(NULL, W, H, &p, &o), EPR_ERR_NULL);
    assert_int_equal(epr_stereo_rectify(&c, W, H, &p, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_stereo_rectify(&c, W, H, NULL, &o), EPR_OK);
    b = c; b.R.m[4] = NAN;
    assert_int_equal(epr_stereo_rectify(&b, W, H, &p, &o), EPR_ERR_NOT_FINITE);
    b = c; b.T.v[0] = INFINITY;
    assert_int_equal(epr_stereo_rectify(&b, W, H, &p, &o), EPR_ERR_NOT_FINITE);
    b = c; b.K1.m[2] = NAN;
    assert_int_equal(epr_stereo_rectify(&b, W, H, &p, &o), EPR_ERR_NOT_FINITE);
    q = p; q.alpha = NAN;
    assert_int_equal(epr_stereo_rectify(&c, W, H, &q, &o), EPR_ERR_NOT_FINITE);
    b = c; b.K0.m[3] = 1.0;
    assert_int_equal(epr_stereo_rectify(&b, W, H, &p, &o), EPR_ERR_ARG);
    b = c; b.lens1.model = (epr_lens_model)8;
    assert_int_equal(epr_stereo_rectify(&b, W, H, &p, &o), EPR_ERR_ARG);
    q = p; q.alpha = 1.5;
    assert_int_equal(epr_stereo_rectify(&c, W, H, &q, &o), EPR_ERR_ARG);
    q = p; q.alpha = -0.1;
    assert_int_equal(epr_stereo_rectify(&c, W, H, &q, &o), EPR_ERR_ARG);
    q = p; q.border_step = 0;
    assert_int_equal(epr_stereo_rectify(&c, W, H, &q, &o), EPR_ERR_ARG);
    q = p; q.border_step = 65;
    assert_int_equal(epr_stereo_rectify(&c, W, H, &q, &o), EPR_ERR_ARG);
    q = p; q.out_width = -1;
    assert_int_equal(epr_stereo_rectify(&c, W, H, &q, &o), EPR_ERR_ARG);
    q = p; q.epipole_margin = 1.0;
    assert_int_equal(epr_stereo_rectify(&c, W, H, &q, &o), EPR_ERR_ARG);
    assert_int_equal(epr_stereo_rectify(&c, 1, H, &p, &o), EPR_ERR_SIZE);
    assert_int_equal(epr_stereo_rectify(&c, W, 1000001, &p, &o), EPR_ERR_SIZE);
    q = p; q.out_height = 1;
    assert_int_equal(epr_stereo_rectify(&c, W, H, &q, &o), EPR_ERR_SIZE);
    b = c; b.R.m[0] = 2.0;
    assert_int_equal(epr_stereo_rectify(&b, W, H, &p, &o), EPR_ERR_NOT_ROTATION);
    b = c; b.T.v[0] = b.T.v[1] = b.T.v[2] = 0.0;
    assert_int_equal(epr_stereo_rectify(&b, W, H, &p, &o), EPR_ERR_DEGENERATE);
    /* a lens folding inside the image */
    b = c;
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, fold, 5, &b.lens0), EPR_OK);
    b.K0.m[0] = b.K0.m[4] = 300.0;
    assert_int_equal(epr_stereo_rectify(&b, W, H, &p, &o), EPR_ERR_LENS_FOLD);
    /* forward motion: the epipole in the image */
    b = c; epr_mat3_identity(&b.R);
    b.T.v[0] = 0.0; b.T.v[1] = 0.0; b.T.v[2] = -0.1;
    assert_int_equal(epr_stereo_rectify(&b, W, H, &p, &o), EPR_ERR_EPIPOLE_IN_IMAGE);
    /* the section 2.2 path refuses a baseline along camera 0's axis */
    q = p; q.minimal = false; q.epipole_margin = 0.0;
    assert_int_equal(epr_stereo_rectify(&b, W, H, &q, &o), EPR_ERR_EPIPOLE_IN_IMAGE);
}

/* Every status of the point maps. */
static void test_point_statuses(void **state)
{
    tu_rng r;
    epr_stereo_calib c;
    epr_stereo_rect o;
    double u, v;
    (void)state;
    tu_seed(&r, 2014);
    make_rig(&r, 0, 5.0, 1.0, &c);
    assert_int_equal(epr_stereo_rectify(&c, W, H, NULL, &o), EPR_OK);
    assert_int_equal(epr_stereo_rectify_point(NULL, &o, 0, 1, 1, &u, &v), EPR_ERR_NULL);
    assert_int_equal(epr_stereo_rectify_point(&c, NULL, 0, 1, 1, &u, &v), EPR_ERR_NULL);
    assert_int_equal(epr_stereo_rectify_point(&c, &o, 0, 1, 1, NULL, &v), EPR_ERR_NULL);
    assert_int_equal(epr_stereo_rectify_point(&c, &o, 2, 1, 1, &u, &v), EPR_ERR_ARG);
    assert_int_equal(epr_stereo_rectify_point(&c, &o, -1, 1, 1, &u, &v), EPR_ERR_ARG);
    assert_int_equal(epr_stereo_rectify_point(&c, &o, 0, NAN, 1, &u, &v), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_stereo_rectify_point(&c, &o, 1, 1e6, 1, &u, &v), EPR_ERR_NO_CONVERGENCE);
    assert_int_equal(epr_stereo_source_point(NULL, &o, 0, 1, 1, &u, &v), EPR_ERR_NULL);
    assert_int_equal(epr_stereo_source_point(&c, &o, 0, 1, 1, &u, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_stereo_source_point(&c, &o, 3, 1, 1, &u, &v), EPR_ERR_ARG);
    assert_int_equal(epr_stereo_source_point(&c, &o, 0, 1, INFINITY, &u, &v), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_stereo_source_point(&c, &o, 0, 1e7, 1, &u, &v), EPR_ERR_LENS_FOLD);
    {
        epr_stereo_rect ob = o;
        ob.Kn1.m[0] = 0.0;
        assert_int_equal(epr_stereo_source_point(&c, &ob, 1, 1, 1, &u, &v), EPR_ERR_ARG);
        ob = o; ob.R0.m[1] = NAN;
        assert_int_equal(epr_stereo_rectify_point(&c, &ob, 0, 1, 1, &u, &v), EPR_ERR_NOT_FINITE);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vertical_disparity_and_depth),
        cmocka_unit_test(test_framing),
        cmocka_unit_test(test_statuses),
        cmocka_unit_test(test_point_statuses),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
