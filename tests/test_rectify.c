/* rectify: synthetic scenes with known cameras (built here), the closed-form
 * vs zero start, the calibrated path, framing, quality figures, failures. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <math.h>
#include <string.h>
#include <cmocka.h>

#include "epirect/rectify.h"
#include "epirect/rotation.h"
#include "testutil.h"
#include "kat_rectify.h"

#define W 800
#define H 600
#define MAXM 400
static const double k_deg = 3.14159265358979323846 / 180.0;

/* ------------------------------------------------------------ scenes */

typedef struct scene {
    epr_mat3 K0, K1, R0, R1;
    epr_vec3 C0, C1;
    epr_match fit[MAXM];     /* noisy, with outliers */
    unsigned char is_in[MAXM];
    size_t n_fit;
    epr_match test[MAXM];    /* exact, held out */
    size_t n_test;
} scene;

static void mat_mul(const epr_mat3 *a, const epr_mat3 *b, epr_mat3 *o)
{
    assert_int_equal(epr_mat3_mul(a, b, o), EPR_OK);
}

/* Rz(c) Ry(b) Rx(a) with each angle uniform in [-max, max]. */
static void euler_rotation(tu_rng *r, double max_rad, epr_mat3 *R)
{
    epr_vec3 ax;
    epr_mat3 A, B, C, T;
    ax.v[0] = 1; ax.v[1] = 0; ax.v[2] = 0;
    assert_int_equal(epr_rotation_rodrigues(&ax, tu_uniform(r, -max_rad, max_rad), &A), EPR_OK);
    ax.v[0] = 0; ax.v[1] = 1;
    assert_int_equal(epr_rotation_rodrigues(&ax, tu_uniform(r, -max_rad, max_rad), &B), EPR_OK);
    ax.v[1] = 0; ax.v[2] = 1;
    assert_int_equal(epr_rotation_rodrigues(&ax, tu_uniform(r, -max_rad, max_rad), &C), EPR_OK);
    mat_mul(&B, &A, &T);
    mat_mul(&C, &T, R);
}

/* Project world point X with camera (K, R, C): x_cam = R (X - C). */
static int project(const epr_mat3 *K, const epr_mat3 *R, const epr_vec3 *C, const double X[3],
                   double *u, double *v)
{
    epr_vec3 d, c, p;
    int i;
    for (i = 0; i < 3; i++) d.v[i] = X[i] - C->v[i];
    assert_int_equal(epr_mat3_apply(R, &d, &c), EPR_OK);
    if (c.v[2] <= 1e-6) return 0;
    assert_int_equal(epr_mat3_apply(K, &c, &p), EPR_OK);
    *u = p.v[0] / p.v[2];
    *v = p.v[1] / p.v[2];
    return *u >= 0 && *u <= W - 1 && *v >= 0 && *v <= H - 1;
}

static void centred_K(double f, epr_mat3 *K)
{
    assert_int_equal(epr_rotation_intrinsics(f, 0.5 * (W - 1), 0.5 * (H - 1), K), EPR_OK);
}

/* Epipole clearance as documented in rectify.h, for scene filtering. */
static double clearance(const epr_mat3 *K, const epr_mat3 *R, const epr_vec3 *b)
{
    epr_vec3 c, e;
    double cx = 0.5 * (W - 1), cy = 0.5 * (H - 1), d, r = 0, dx, dy;
    int i;
    assert_int_equal(epr_mat3_apply(R, b, &c), EPR_OK);
    assert_int_equal(epr_mat3_apply(K, &c, &e), EPR_OK);
    if (fabs(e.v[2]) < 1e-12) return 1.0;
    dx = e.v[0] / e.v[2] - cx;
    dy = e.v[1] / e.v[2] - cy;
    d = hypot(dx, dy);
    for (i = 0; i < 4; i++) {
        double px = (i & 1) ? cx : -cx, py = (i & 2) ? cy : -cy, pr = (px * dx + py * dy) / d;
        if (pr > r) r = pr;
    }
    return 1.0 - r / d;
}

/* Matches for the cameras already in s: random pixels of image 0
 * back-projected at depth d_lo..d_hi (camera 0's z), kept if both images see
 * them; the first n_test exact (held out), then n_fit with noise sigma px
 * on every coordinate and an outlier fraction out_frac (random pairs).
 * Returns 0 if too few points are visible. */
static int fill_matches(tu_rng *r, double d_lo, double d_hi, double sigma, double out_frac,
                        size_t n_fit, size_t n_test, scene *s)
{
    size_t got = 0, tries = 0;
    s->n_fit = s->n_test = 0;
    while (got < n_fit + n_test && tries < 40000) {
        double u0, v0, u1, v1, X[3], depth;
        epr_mat3 Rt;
        epr_vec3 ray, wr;
        int i;
        tries++;
        u0 = tu_uniform(r, 0, W - 1);
        v0 = tu_uniform(r, 0, H - 1);
        depth = tu_uniform(r, d_lo, d_hi);
        ray.v[0] = (u0 - s->K0.m[2]) / s->K0.m[0];
        ray.v[1] = (v0 - s->K0.m[5]) / s->K0.m[4];
        ray.v[2] = 1.0;
        assert_int_equal(epr_mat3_transpose(&s->R0, &Rt), EPR_OK);
        assert_int_equal(epr_mat3_apply(&Rt, &ray, &wr), EPR_OK);
        for (i = 0; i < 3; i++) X[i] = s->C0.v[i] + wr.v[i] * depth;
        if (!project(&s->K0, &s->R0, &s->C0, X, &u0, &v0)) continue;
        if (!project(&s->K1, &s->R1, &s->C1, X, &u1, &v1)) continue;
        if (got < n_test) {
            epr_match *t = &s->test[s->n_test++];
            t->x0 = u0; t->y0 = v0; t->x1 = u1; t->y1 = v1;
        } else {
            epr_match *m = &s->fit[s->n_fit];
            if (tu_uniform(r, 0, 1) < out_frac) {
                m->x0 = tu_uniform(r, 0, W - 1); m->y0 = tu_uniform(r, 0, H - 1);
                m->x1 = tu_uniform(r, 0, W - 1); m->y1 = tu_uniform(r, 0, H - 1);
                s->is_in[s->n_fit] = 0;
            } else {
                m->x0 = u0 + sigma * tu_gauss(r); m->y0 = v0 + sigma * tu_gauss(r);
                m->x1 = u1 + sigma * tu_gauss(r); m->y1 = v1 + sigma * tu_gauss(r);
                s->is_in[s->n_fit] = 1;
            }
            s->n_fit++;
        }
        got++;
    }
    return got == n_fit + n_test;
}

/* Two cameras rotated by up to max_deg about each axis, baseline along world
 * x with a forward component `forward`, points at 4..12 baselines in front
 * of camera 0, noise sigma px on every coordinate, outlier fraction out_frac
 * (random pairs). shared_K: one K with the principal point at the centre
 * (the model's assumption); else two random K (f 600..1000, principal point
 * within 1% of the centre). Returns 0 if no valid scene was drawn. */
static int make_scene(tu_rng *r, double max_deg, double forward, double sigma, double out_frac,
                      int shared_K, size_t n_fit, size_t n_test, scene *s)
{
    int attempt;
    for (attempt = 0; attempt < 50; attempt++) {
        epr_vec3 b;
        double bn;
        memset(s, 0, sizeof *s);
        if (shared_K) {
            centred_K(tu_uniform(r, 600, 1000), &s->K0);
            s->K1 = s->K0;
        } else {
            centred_K(tu_uniform(r, 600, 1000), &s->K0);
            centred_K(tu_uniform(r, 600, 1000), &s->K1);
            s->K0.m[2] += tu_uniform(r, -8, 8); s->K0.m[5] += tu_uniform(r, -6, 6);
            s->K1.m[2] += tu_uniform(r, -8, 8); s->K1.m[5] += tu_uniform(r, -6, 6);
        }
        euler_rotation(r, max_deg * k_deg, &s->R0);
        euler_rotation(r, max_deg * k_deg, &s->R1);
        s->C0.v[0] = s->C0.v[1] = s->C0.v[2] = 0.0;
        s->C1.v[0] = 1.0; s->C1.v[1] = tu_uniform(r, -0.1, 0.1); s->C1.v[2] = forward;
        bn = sqrt(1.0 + s->C1.v[1] * s->C1.v[1] + forward * forward);
        b.v[0] = s->C1.v[0] / bn; b.v[1] = s->C1.v[1] / bn; b.v[2] = s->C1.v[2] / bn;
        if (clearance(&s->K0, &s->R0, &b) < 0.35 || clearance(&s->K1, &s->R1, &b) < 0.35) continue;
        if (fill_matches(r, 4.0, 12.0, sigma, out_frac, n_fit, n_test, s)) return 1;
    }
    return 0;
}

/* Vertical disparity of a match, divided by the mean local vertical scale
 * of the two homographies there (as the shared scoring script does), so
 * shrinking the output cannot hide error. */
static double norm_disparity(const epr_mat3 *H0, const epr_mat3 *H1, const epr_match *m)
{
    double u0, v0, u1, v1, a, b, c, d, s0, s1;
    assert_int_equal(epr_mat3_apply_point(H0, m->x0, m->y0, &u0, &v0), EPR_OK);
    assert_int_equal(epr_mat3_apply_point(H1, m->x1, m->y1, &u1, &v1), EPR_OK);
    assert_int_equal(epr_mat3_apply_point(H0, m->x0, m->y0 + 0.5, &a, &b), EPR_OK);
    assert_int_equal(epr_mat3_apply_point(H1, m->x1, m->y1 + 0.5, &c, &d), EPR_OK);
    s0 = hypot(a - u0, b - v0) / 0.5;
    s1 = hypot(c - u1, d - v1) / 0.5;
    return (v0 - v1) / (0.5 * (s0 + s1));
}

static double rms_norm(const epr_mat3 *H0, const epr_mat3 *H1, const epr_match *m, size_t n,
                       const unsigned char *mask)
{
    double s = 0;
    size_t j, c = 0;
    for (j = 0; j < n; j++) {
        double d;
        if (mask && !mask[j]) continue;
        d = norm_disparity(H0, H1, &m[j]);
        s += d * d;
        c++;
    }
    assert_true(c > 0);
    return sqrt(s / (double)c);
}

/* No mirroring: the Jacobian determinant det(H)/w^3 is positive over the
 * image (corners and centre). */
static void assert_not_mirrored(const epr_mat3 *Hm)
{
    double det;
    int i;
    assert_int_equal(epr_mat3_det(Hm, &det), EPR_OK);
    for (i = 0; i < 5; i++) {
        double x = i == 4 ? 0.5 * (W - 1) : ((i & 1) ? W - 1 : 0), y = i == 4 ? 0.5 * (H - 1) : ((i & 2) ? H - 1 : 0);
        double w = Hm->m[6] * x + Hm->m[7] * y + Hm->m[8];
        assert_true(det / (w * w * w) > 0.0);
    }
}

/* No mirroring and no half turn: "down" in the input stays down. */
static void assert_upright(const epr_mat3 *Hm)
{
    double x0, y0, x1, y1;
    assert_not_mirrored(Hm);
    assert_int_equal(epr_mat3_apply_point(Hm, 0.5 * (W - 1), 0, &x0, &y0), EPR_OK);
    assert_int_equal(epr_mat3_apply_point(Hm, 0.5 * (W - 1), H - 1, &x1, &y1), EPR_OK);
    assert_true(y1 - y0 > fabs(x1 - x0) * 0.2);
}

/* ------------------------------------------------------------ tests */

static void test_defaults_and_args(void **state)
{
    epr_rectify_params p;
    epr_rectify_result r;
    epr_match m[8];
    unsigned char mask[8];
    epr_mat3 I;
    double o, a;
    (void)state;
    assert_int_equal(epr_rectify_params_default(NULL), EPR_ERR_NULL);
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    assert_int_equal(p.cost, EPR_RECTIFY_COST_SAMPSON);
    assert_int_equal(p.start, EPR_RECTIFY_START_CLOSED_FORM);
    assert_true(p.epipole_margin == EPR_RECTIFY_DEFAULT_EPIPOLE_MARGIN);
    memset(m, 0, sizeof m);
    assert_int_equal(epr_rectify_uncalibrated(NULL, 8, W, H, &p, mask, &r), EPR_ERR_NULL);
    assert_int_equal(epr_rectify_uncalibrated(m, 8, W, H, &p, NULL, &r), EPR_ERR_NULL);
    assert_int_equal(epr_rectify_uncalibrated(m, 8, W, H, &p, mask, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_rectify_uncalibrated(m, 8, 1, H, &p, mask, &r), EPR_ERR_SIZE);
    assert_int_equal(epr_rectify_uncalibrated(m, 7, W, H, &p, mask, &r), EPR_ERR_TOO_FEW_MATCHES);
    m[3].y1 = NAN;
    assert_int_equal(epr_rectify_uncalibrated(m, 8, W, H, &p, mask, &r), EPR_ERR_NOT_FINITE);
    m[3].y1 = 0;
    p.focal = -1;
    assert_int_equal(epr_rectify_uncalibrated(m, 8, W, H, &p, mask, &r), EPR_ERR_ARG);
    p.focal = INFINITY;
    assert_int_equal(epr_rectify_uncalibrated(m, 8, W, H, &p, mask, &r), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    p.cost = (epr_rectify_cost)7;
    assert_int_equal(epr_rectify_uncalibrated(m, 8, W, H, &p, mask, &r), EPR_ERR_ARG);
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    p.free_flags = 64;
    assert_int_equal(epr_rectify_uncalibrated(m, 8, W, H, &p, mask, &r), EPR_ERR_ARG);
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    p.epipole_margin = 1.0;
    assert_int_equal(epr_rectify_uncalibrated(m, 8, W, H, &p, mask, &r), EPR_ERR_ARG);

    assert_int_equal(epr_mat3_identity(&I), EPR_OK);
    assert_int_equal(epr_rectify_distortion(&I, W, H, &o, &a), EPR_OK);
    assert_true(o == 0.0 && a == 1.0);
    assert_int_equal(epr_rectify_distortion(NULL, W, H, &o, &a), EPR_ERR_NULL);
    assert_int_equal(epr_rectify_distortion(&I, 0, H, &o, &a), EPR_ERR_SIZE);
    I.m[8] = NAN;
    assert_int_equal(epr_rectify_distortion(&I, W, H, &o, &a), EPR_ERR_NOT_FINITE);
}

/* Distortion and error figures against hand-computed values. */
static void test_quality_figures(void **state)
{
    epr_mat3 S, I;
    epr_match m[3];
    double o, a, rms, mx;
    size_t c;
    unsigned char mask[3] = {1, 0, 1};
    (void)state;
    /* A horizontal shear x' = x + 0.1 y tilts the vertical midline by
     * atan(0.1): orthogonality error atan(0.1) in degrees. */
    assert_int_equal(epr_mat3_identity(&S), EPR_OK);
    S.m[1] = 0.1;
    assert_int_equal(epr_rectify_distortion(&S, W, H, &o, &a), EPR_OK);
    assert_true(fabs(o - atan(0.1) / k_deg) < 1e-9);
    /* diagonals (0,0)-(W-1+0.1(H-1), H-1) and (W-1,0)-(0.1(H-1), H-1) */
    {
        double d1 = hypot(W - 1 + 0.1 * (H - 1), H - 1), d2 = hypot(W - 1 - 0.1 * (H - 1), H - 1);
        assert_true(fabs(a - d1 / d2) < 1e-12);
    }
    /* A homography sending a corner behind the camera. */
    S.m[6] = -1.0 / 100.0;
    S.m[1] = 0;
    assert_int_equal(epr_rectify_distortion(&S, W, H, &o, &a), EPR_ERR_W_SIGN);

    assert_int_equal(epr_mat3_identity(&I), EPR_OK);
    m[0].x0 = 1; m[0].y0 = 2; m[0].x1 = 5; m[0].y1 = 2.5;   /* d = -0.5 */
    m[1].x0 = 1; m[1].y0 = 2; m[1].x1 = 5; m[1].y1 = 100;   /* masked out */
    m[2].x0 = 3; m[2].y0 = 4; m[2].x1 = 5; m[2].y1 = 2.5;   /* d = 1.5 */
    assert_int_equal(epr_rectify_error(&I, &I, m, 3, mask, &rms, &mx, &c), EPR_OK);
    assert_int_equal((int)c, 2);
    assert_true(fabs(rms - sqrt((0.25 + 2.25) / 2)) < 1e-15);
    assert_true(fabs(mx - 1.5) < 1e-15);
    mask[0] = mask[2] = 0;
    assert_int_equal(epr_rectify_error(&I, &I, m, 3, mask, &rms, &mx, &c), EPR_ERR_TOO_FEW_MATCHES);
    assert_int_equal(epr_rectify_error(&I, NULL, m, 3, mask, &rms, &mx, &c), EPR_ERR_NULL);
}

/* Points sent to infinity by huge entries or a tiny w are reported
 * (EPR_ERR_W_SIGN), never returned as NaN/Inf figures; mapped points near
 * the double limits whose differences overflow still give the figures of the
 * same homography at a sane scale. */
static void test_quality_extreme(void **state)
{
    epr_mat3 S, B, I;
    epr_match m[2];
    double o, a, o_ref, a_ref, rms, mx;
    int i;
    (void)state;
    assert_int_equal(epr_mat3_identity(&I), EPR_OK);
    /* homography_distortion: huge scale, tiny w, rank 1 */
    S = I; S.m[0] = 1e308; S.m[4] = 1e308;
    assert_int_equal(epr_rectify_distortion(&S, W, H, &o, &a), EPR_ERR_W_SIGN);
    S = I; S.m[8] = 1e-320;
    assert_int_equal(epr_rectify_distortion(&S, W, H, &o, &a), EPR_ERR_W_SIGN);
    {
        epr_mat3 R1 = {{0, 0, 1, 0, 0, 2, 0, 0, 1}};   /* everything to (1, 2) */
        assert_int_equal(epr_rectify_distortion(&R1, W, H, &o, &a), EPR_ERR_DEGENERATE);
    }
    /* The shear of test_quality_figures, centred, its top rows scaled by
     * 3.5e302 and w = 1e-3: the mapped points stay below 1.51e308 (and so
     * do the products that give them), their differences (up to 3e308) do
     * not. */
    S = I; S.m[1] = 0.1;
    assert_int_equal(epr_rectify_distortion(&S, W, H, &o_ref, &a_ref), EPR_OK);
    B = S;
    for (i = 0; i < 6; i++) B.m[i] *= 3.5e302;
    B.m[2] = -0.5 * 3.5e302 * (W - 1 + 0.1 * (H - 1));
    B.m[5] = -0.5 * 3.5e302 * (H - 1);
    B.m[8] = 1e-3;
    assert_int_equal(epr_rectify_distortion(&B, W, H, &o, &a), EPR_OK);
    assert_true(fabs(o - o_ref) < 1e-9 && fabs(a - a_ref) < 1e-12);

    /* rectify_error: tiny w, overflowing y', overflowing disparity, and an
     * RMS whose squares overflow. */
    m[0].x0 = 3; m[0].y0 = 2; m[0].x1 = 5; m[0].y1 = 1;
    m[1].x0 = 7; m[1].y0 = 4; m[1].x1 = 1; m[1].y1 = 3;
    S = I; S.m[8] = 1e-320;
    assert_int_equal(epr_rectify_error(&S, &I, m, 2, NULL, &rms, &mx, NULL), EPR_ERR_W_SIGN);
    assert_int_equal(epr_rectify_error(&I, &S, m, 2, NULL, &rms, &mx, NULL), EPR_ERR_W_SIGN);
    S = I; S.m[4] = 1e308;
    assert_int_equal(epr_rectify_error(&S, &I, m, 2, NULL, &rms, &mx, NULL), EPR_ERR_W_SIGN);
    S = I; S.m[4] = 1e200;   /* y0' = 2e200, 4e200; y1' = 1e200, 3e200: d = 1e200 each */
    B = S;
    assert_int_equal(epr_rectify_error(&S, &B, m, 2, NULL, &rms, &mx, NULL), EPR_OK);
    assert_true(fabs(rms / 1e200 - 1.0) < 1e-15 && fabs(mx / 1e200 - 1.0) < 1e-15);
    S.m[4] = 0.7e308; B.m[4] = -0.7e308;   /* 1.4e308 - (-0.7e308) > DBL_MAX */
    assert_int_equal(epr_rectify_error(&S, &B, m, 1, NULL, &rms, &mx, NULL), EPR_ERR_NOT_FINITE);
}

/* Statuses the headers list besides the common ones: rectify_frame's
 * EPR_ERR_DEGENERATE (local scale at the centre not finite) and W_SIGN for
 * a mirroring G; from_fundamental's EPR_ERR_RANK for a rank-1 F. */
static void test_documented_statuses(void **state)
{
    epr_mat3 I, G, H0, H1, F1 = {{1, 2, 0, 2, 4, 0, 0, 0, 0}};
    epr_match m[20];
    unsigned char mask[20];
    epr_rectify_params p;
    epr_rectify_result r;
    int i;
    (void)state;
    assert_int_equal(epr_mat3_identity(&I), EPR_OK);
    G = I; G.m[8] = 1e-200;   /* det 1e-200 > 0 but det / w^3 overflows */
    assert_int_equal(epr_rectify_frame(&G, &I, W, H, 0, 0, 0, &H0, &H1, NULL, NULL), EPR_ERR_DEGENERATE);
    G = I; G.m[0] = -1.0;     /* mirrors */
    assert_int_equal(epr_rectify_frame(&G, &I, W, H, 0, 0, 0, &H0, &H1, NULL, NULL), EPR_ERR_W_SIGN);
    assert_int_equal(epr_rectify_frame(&I, &I, W, H, 0, 0, 0, &H0, &H1, NULL, NULL), EPR_OK);
    for (i = 0; i < 20; i++) {
        m[i].x0 = 37.0 * i; m[i].y0 = 11.0 * i * i - 5; m[i].x1 = 300 - 13.0 * i; m[i].y1 = 7.0 * i;
        mask[i] = 1;
    }
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    assert_int_equal(epr_rectify_from_fundamental(&F1, m, 20, W, H, &p, mask, &r), EPR_ERR_RANK);
}

/* epr_rectify_calibrated_pair: statuses as documented, on both paths. */
static void test_calibrated_statuses(void **state)
{
    epr_mat3 K, I, Z, bad;
    epr_vec3 C0 = {{0, 0, 0}}, C1 = {{1, 0, 0}};
    epr_rectify_result r, r1;
    epr_rectify_params p;
    int minimal;
    (void)state;
    centred_K(800, &K);
    assert_int_equal(epr_mat3_identity(&I), EPR_OK);
    memset(&Z, 0, sizeof Z);
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    for (minimal = 0; minimal < 2; minimal++) {
        assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &C0, &K, &I, &C1, W, H, minimal, NULL, &r), EPR_OK);
        /* Not rotations. */
        bad = I; bad.m[0] = 2.0;
        assert_int_equal(epr_rectify_calibrated_pair(&K, &bad, &C0, &K, &I, &C1, W, H, minimal, NULL, &r),
                         EPR_ERR_NOT_ROTATION);
        assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &C0, &K, &bad, &C1, W, H, minimal, NULL, &r),
                         EPR_ERR_NOT_ROTATION);
        bad = I; bad.m[8] = -1.0; bad.m[4] = -1.0; bad.m[0] = -1.0;   /* orthogonal, det -1 */
        assert_int_equal(epr_rectify_calibrated_pair(&K, &bad, &C0, &K, &I, &C1, W, H, minimal, NULL, &r),
                         EPR_ERR_NOT_ROTATION);
        /* Singular K (K = 0 included) vs a K of the wrong form. */
        assert_int_equal(epr_rectify_calibrated_pair(&Z, &I, &C0, &K, &I, &C1, W, H, minimal, NULL, &r),
                         EPR_ERR_SINGULAR);
        bad = K; bad.m[4] = 0.0;
        assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &C0, &bad, &I, &C1, W, H, minimal, NULL, &r),
                         EPR_ERR_SINGULAR);
        bad = K; bad.m[3] = 1.0;
        assert_int_equal(epr_rectify_calibrated_pair(&bad, &I, &C0, &K, &I, &C1, W, H, minimal, NULL, &r),
                         EPR_ERR_ARG);
        bad = K; bad.m[0] = -800.0;
        assert_int_equal(epr_rectify_calibrated_pair(&bad, &I, &C0, &K, &I, &C1, W, H, minimal, NULL, &r),
                         EPR_ERR_ARG);
        p.epipole_margin = 1.0;
        assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &C0, &K, &I, &C1, W, H, minimal, &p, &r),
                         EPR_ERR_ARG);
        p.epipole_margin = EPR_RECTIFY_DEFAULT_EPIPOLE_MARGIN;
        /* Baseline: overflow-safe norm (1e200 m gives the same rectification
         * as 1 m), degeneracy relative to the centres' magnitude. */
        {
            epr_vec3 c0 = {{0, 0, 0}}, c1 = {{1e200, 0, 0}};
            assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &c0, &K, &I, &c1, W, H, minimal, NULL, &r1),
                             EPR_OK);
            assert_true(tu_mat3_maxdiff(&r.H0, &r1.H0) < 1e-9 && tu_mat3_maxdiff(&r.H1, &r1.H1) < 1e-9);
            c0.v[0] = 1e10; c1.v[0] = 1e10 + 1e-3;
            assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &c0, &K, &I, &c1, W, H, minimal, NULL, &r1),
                             EPR_ERR_DEGENERATE);
            c0.v[0] = 1.5e308; c1.v[0] = -1.5e308; c1.v[1] = 0.0;   /* C1 - C0 overflows */
            assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &c0, &K, &I, &c1, W, H, minimal, NULL, &r1),
                             EPR_ERR_NOT_FINITE);
        }
    }
}

/* The main property: synthetic scenes, rotations up to 45 degrees, 0.5 px
 * noise, 20% outliers, two different cameras. The noise floor is the RMS
 * vertical disparity of the noisy inlier matches under the TRUE
 * rectification (calibrated path); ours must be within 1.5x of it on the
 * same matches, and the exact held-out matches must agree to well below
 * the noise (0.75 sigma). */
static void test_synthetic_scenes(void **state)
{
    static scene s;
    static const double rot[4] = {5, 15, 30, 45};
    tu_rng rng;
    int level, k, scored = 0;
    double worst_ratio = 0, worst_test = 0;
    (void)state;
    tu_seed(&rng, 20261212);
    for (level = 0; level < 4; level++) {
        for (k = 0; k < 4; k++) {
            epr_rectify_params p;
            epr_rectify_result r, t;
            unsigned char mask[MAXM], true_in[MAXM];
            double floor, ours, held;
            size_t j;
            epr_status st;
            if (!make_scene(&rng, rot[level], 0.0, 0.5, 0.2, 0, 300, 200, &s)) continue;
            assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
            st = epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r);
            assert_true(st == EPR_OK || st == EPR_WARN_NOT_CONVERGED);
            assert_int_equal(st, EPR_OK);
            assert_int_equal(epr_rectify_calibrated_pair(&s.K0, &s.R0, &s.C0, &s.K1, &s.R1, &s.C1,
                                                         W, H, 0, NULL, &t), EPR_OK);
            for (j = 0; j < s.n_fit; j++) true_in[j] = s.is_in[j];
            floor = rms_norm(&t.H0, &t.H1, s.fit, s.n_fit, true_in);
            ours = rms_norm(&r.H0, &r.H1, s.fit, s.n_fit, true_in);
            held = rms_norm(&r.H0, &r.H1, s.test, s.n_test, NULL);
            if (ours / floor > worst_ratio) worst_ratio = ours / floor;
            if (held > worst_test) worst_test = held;
            assert_true(ours <= 1.5 * floor);
            assert_true(held <= 0.75 * 0.5);
            assert_upright(&r.H0);
            assert_upright(&r.H1);
            assert_int_equal(r.width, W);
            assert_int_equal(r.height, H);
            /* Every true outlier that the model calls an inlier must be
             * consistent with it; no more than a few may slip in. */
            {
                size_t wrong = 0;
                for (j = 0; j < s.n_fit; j++) wrong += mask[j] && !s.is_in[j];
                assert_true(wrong <= s.n_fit / 50);
            }
            scored++;
        }
    }
    print_message("synthetic: %d scenes; worst inlier RMS / noise floor %.3f; worst held-out RMS %.3f px\n",
                  scored, worst_ratio, worst_test);
    assert_true(scored >= 14);
}

/* Best Mallon-Whelan orthogonality error (worse image) that the TRUE
 * cameras allow for a rotation-only rectification Hi ~ A K Q Ri^T K^-1
 * (shared K): Q = Rx(d) Rc, Rc the 2.2 orientation, d (the free rotation
 * about the baseline) on a 0.1 degree grid. The framing A is a similarity
 * and a different Knew focal length a scaling about the centre, so neither
 * changes the figure. */
static double true_orthogonality_bound(const scene *s)
{
    epr_rectify_result t;
    epr_mat3 Rc, Ki, T, Rx, Q, Rt, G0, G1;
    epr_vec3 xa = {{1, 0, 0}};
    double best = HUGE_VAL, o0, o1, a;
    int g;
    assert_int_equal(epr_rectify_calibrated_pair(&s->K0, &s->R0, &s->C0, &s->K1, &s->R1, &s->C1,
                                                 W, H, 0, NULL, &t), EPR_OK);
    mat_mul(&t.R0, &s->R0, &Rc);
    assert_int_equal(epr_mat3_inverse(&s->K0, &Ki), EPR_OK);
    for (g = -900; g <= 900; g++) {
        assert_int_equal(epr_rotation_rodrigues(&xa, g * 0.1 * k_deg, &Rx), EPR_OK);
        mat_mul(&Rx, &Rc, &Q);
        assert_int_equal(epr_mat3_transpose(&s->R0, &Rt), EPR_OK);
        mat_mul(&Q, &Rt, &T); mat_mul(&s->K0, &T, &T); mat_mul(&T, &Ki, &G0);
        assert_int_equal(epr_mat3_transpose(&s->R1, &Rt), EPR_OK);
        mat_mul(&Q, &Rt, &T); mat_mul(&s->K0, &T, &T); mat_mul(&T, &Ki, &G1);
        if (epr_rectify_distortion(&G0, W, H, &o0, &a) != EPR_OK ||
            epr_rectify_distortion(&G1, W, H, &o1, &a) != EPR_OK)
            continue;
        if ((o0 > o1 ? o0 : o1) < best) best = o0 > o1 ? o0 : o1;
    }
    assert_true(best < HUGE_VAL);
    return best;
}

/* Shared K: orthogonality error under 1 degree. With both cameras rotated
 * independently by up to 45 degrees about every axis, the keystone of a
 * rotation-only rectification is set by the geometry, not by the estimate:
 * even the true cameras at their best gauge cannot always reach 1 degree
 * (true_orthogonality_bound; 2.9 and 3.5 degrees on two of these scenes).
 * So the claim is checked where it can hold and bounded where it cannot:
 * - bound < 0.5 deg (the geometry allows it): ours < 1 deg;
 * - every scene: ours <= bound + 1 deg (the estimate and the gauge cost at
 *   most 1 degree over the true cameras);
 * - with the shear option (Loop-Zhang, rows untouched): < 1 deg on every
 *   scene, and the held-out rows still agree to 0.75 sigma. */
static void test_shared_K_orthogonality(void **state)
{
    static scene s;
    tu_rng rng;
    int k, scored = 0, reachable = 0;
    double worst_reach = 0, worst_excess = -HUGE_VAL, worst_shear = 0, worst_f = 0;
    (void)state;
    tu_seed(&rng, 77);
    for (k = 0; k < 16; k++) {
        epr_rectify_params p;
        epr_rectify_result r;
        unsigned char mask[MAXM];
        double rot = 5.0 + 40.0 * k / 15.0, bound, o;
        if (!make_scene(&rng, rot, 0.0, 0.5, 0.2, 1, 300, 50, &s)) continue;
        bound = true_orthogonality_bound(&s);
        assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
        assert_int_equal(p.shear, 1);
        p.shear = 0;   /* first the rotation-only form */
        assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r), EPR_OK);
        o = r.quality.orthogonality_deg[0] > r.quality.orthogonality_deg[1] ? r.quality.orthogonality_deg[0]
                                                                              : r.quality.orthogonality_deg[1];
        print_message("  rot <= %4.1f deg: orthogonality %.3f deg, true cameras' best %.3f deg, f %.0f (true %.0f)\n",
                      rot, o, bound, r.focal, s.K0.m[0]);
        if (bound < 0.5) {
            assert_true(o < 1.0);
            reachable++;
            if (o > worst_reach) worst_reach = o;
        }
        assert_true(o <= bound + 1.0);
        if (o - bound > worst_excess) worst_excess = o - bound;
        /* f is weakly determined by noisy matches; a loose sanity bound. */
        if (fabs(r.focal / s.K0.m[0] - 1.0) > worst_f) worst_f = fabs(r.focal / s.K0.m[0] - 1.0);
        assert_true(fabs(r.focal / s.K0.m[0] - 1.0) < 0.35);
        p.shear = 1;
        assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r), EPR_OK);
        o = r.quality.orthogonality_deg[0] > r.quality.orthogonality_deg[1] ? r.quality.orthogonality_deg[0]
                                                                              : r.quality.orthogonality_deg[1];
        assert_true(o < 1.0);
        if (o > worst_shear) worst_shear = o;
        assert_true(rms_norm(&r.H0, &r.H1, s.test, s.n_test, NULL) <= 0.75 * 0.5);
        assert_upright(&r.H0);
        assert_upright(&r.H1);
        scored++;
    }
    print_message("shared K: %d scenes; %d where the true cameras allow < 0.5 deg: worst %.3f deg there; "
                  "worst excess over the true cameras' best %.3f deg; with shear worst %.2g deg; "
                  "worst focal error %.1f%%\n",
                  scored, reachable, worst_reach, worst_excess, worst_shear, 100.0 * worst_f);
    assert_true(scored >= 14);
    assert_true(reachable >= 5);
}

static void rot_about(int axis, double deg, epr_mat3 *R)
{
    epr_vec3 a = {{0, 0, 0}};
    a.v[axis] = 1.0;
    assert_int_equal(epr_rotation_rodrigues(&a, deg * k_deg, R), EPR_OK);
}

/* One start on scene s with the default parameters (five focal starts,
 * three RANSAC runs). Success: EPR_OK (converged) and held-out rows within
 * 0.5 px (normalised). */
static int start_ok(const scene *s, epr_rectify_start start, double *err)
{
    epr_rectify_params p;
    epr_rectify_result r;
    unsigned char mask[MAXM];
    epr_status st;
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    p.start = start;
    st = epr_rectify_uncalibrated(s->fit, s->n_fit, W, H, &p, mask, &r);
    *err = HUGE_VAL;
    if (EPR_FAILED(st)) return 0;
    *err = rms_norm(&r.H0, &r.H1, s->test, s->n_test, NULL);
    if (start == EPR_RECTIFY_START_CLOSED_FORM) {
        assert_not_mirrored(&r.H0);
        assert_not_mirrored(&r.H1);
    }
    return st == EPR_OK && *err < 0.5;
}

/* Closed-form start vs zero start (R0 = R1 = I), default parameters.
 * Measured (this seed):
 * - both cameras rotated independently by up to 5..45 degrees about every
 *   axis (the range): both starts succeed on every scene; the zero
 *   start never fails there, so that sweep only asserts the closed form;
 * - camera 1 rolled about its optical axis relative to camera 0 (3 degree
 *   jitter on both): the zero start starts failing (LM capped, or a local
 *   minimum that leaves rows metres apart) from about 90 degrees and fails
 *   on every scene near 180, while the closed-form start succeeds on all;
 * - vergence (toed-in cameras) up to 90 degrees: both succeed, the zero
 *   start with an occasional miss.
 * Asserted: the closed form succeeds on every scene of all three sweeps and
 * never mirrors; the zero start fails on at least one roll scene where the
 * closed form succeeds (the boundary is printed). */
static void test_closed_form_vs_zero_start(void **state)
{
    static scene s;
    static const double rot[5] = {5, 15, 25, 35, 45};
    static const double roll[5] = {60, 90, 120, 150, 175};
    static const double verg[3] = {30, 60, 90};
    tu_rng rng;
    int level, k, zero_fail_cf_ok = 0, zero_fail_in_range = 0;
    double first_fail = 0.0;
    (void)state;
    tu_seed(&rng, 4242);
    for (level = 0; level < 5; level++) {
        int zero_ok = 0, cf_ok = 0, n = 0;
        for (k = 0; k < 4; k++) {
            double e_cf, e_zero;
            if (!make_scene(&rng, rot[level], 0.0, 0.5, 0.2, 1, 300, 100, &s)) continue;
            n++;
            cf_ok += start_ok(&s, EPR_RECTIFY_START_CLOSED_FORM, &e_cf);
            zero_ok += start_ok(&s, EPR_RECTIFY_START_ZERO, &e_zero);
            zero_fail_in_range += !(e_zero < 0.5);
        }
        print_message("independent rotations <= %3.0f deg: closed-form start ok %d/%d, zero start ok %d/%d\n",
                      rot[level], cf_ok, n, zero_ok, n);
        assert_true(n >= 3);
        assert_int_equal(cf_ok, n);
    }
    if (zero_fail_in_range == 0)
        print_message("  (the zero start did not fail anywhere in 5..45 deg of independent rotation)\n");
    for (level = 0; level < 5 + 3; level++) {
        int zero_ok = 0, cf_ok = 0, n = 0;
        int is_roll = level < 5;
        double v = is_roll ? roll[level] : verg[level - 5];
        for (k = 0; k < 4; k++) {
            epr_mat3 E0, E1, A, B;
            double e_cf, e_zero, c, d_lo = 4.0, d_hi = 12.0;
            int okc, okz;
            memset(&s, 0, sizeof s);
            centred_K(tu_uniform(&rng, 600, 1000), &s.K0);
            s.K1 = s.K0;
            euler_rotation(&rng, 3 * k_deg, &E0);
            euler_rotation(&rng, 3 * k_deg, &E1);
            s.C1.v[0] = 1.0;
            s.C1.v[1] = tu_uniform(&rng, -0.05, 0.05);
            if (is_roll) {
                s.R0 = E0;
                rot_about(2, v, &A);
                mat_mul(&A, &E1, &s.R1);
            } else {
                /* toed in by v/2 each; points around the convergence distance */
                rot_about(1, -0.5 * v, &A);
                rot_about(1, 0.5 * v, &B);
                mat_mul(&E0, &A, &s.R0);
                mat_mul(&E1, &B, &s.R1);
                c = 0.5 / tan(0.5 * v * k_deg);
                d_lo = 0.6 * c;
                d_hi = 1.8 * c;
            }
            if (!fill_matches(&rng, d_lo, d_hi, 0.5, 0.2, 300, 100, &s)) continue;
            n++;
            okc = start_ok(&s, EPR_RECTIFY_START_CLOSED_FORM, &e_cf);
            okz = start_ok(&s, EPR_RECTIFY_START_ZERO, &e_zero);
            cf_ok += okc;
            zero_ok += okz;
            if (okc && !okz) {
                zero_fail_cf_ok++;
                if (is_roll && (first_fail == 0.0 || v < first_fail)) first_fail = v;
            }
        }
        print_message("%s %3.0f deg: closed-form start ok %d/%d, zero start ok %d/%d\n",
                      is_roll ? "relative roll about the optical axis" : "vergence (toed in)         ",
                      v, cf_ok, n, zero_ok, n);
        assert_true(n >= 3);
        assert_int_equal(cf_ok, n);
    }
    print_message("zero start fails where the closed form succeeds on %d scenes; first at a relative roll of %.0f deg\n",
                  zero_fail_cf_ok, first_fail);
    assert_true(zero_fail_cf_ok > 0);
    assert_true(first_fail > 0.0);
}

/* Both costs work; the vertical (Isgro-Trucco) one too. */
static void test_vertical_cost(void **state)
{
    static scene s;
    tu_rng rng;
    epr_rectify_params p;
    epr_rectify_result r;
    unsigned char mask[MAXM];
    (void)state;
    tu_seed(&rng, 99);
    assert_true(make_scene(&rng, 20, 0.0, 0.5, 0.2, 0, 300, 100, &s));
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    p.cost = EPR_RECTIFY_COST_VERTICAL;
    assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r), EPR_OK);
    assert_true(rms_norm(&r.H0, &r.H1, s.test, s.n_test, NULL) < 0.375);
    /* the shear option zeroes the orthogonality error and keeps rows */
    p.cost = EPR_RECTIFY_COST_SAMPSON;
    p.shear = 1;
    assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r), EPR_OK);
    assert_true(r.quality.orthogonality_deg[0] < 1e-6 && r.quality.orthogonality_deg[1] < 1e-6);
    assert_true(rms_norm(&r.H0, &r.H1, s.test, s.n_test, NULL) < 0.375);
}

/* Largest turn max(angle(Q R0^T), angle(Q R1^T)) of the two cameras for a
 * common orientation Q. */
static double worst_turn(const epr_mat3 *Q, const epr_mat3 *R0, const epr_mat3 *R1)
{
    epr_mat3 Rt, T;
    epr_vec3 ax;
    double a0, a1;
    assert_int_equal(epr_mat3_transpose(R0, &Rt), EPR_OK);
    mat_mul(Q, &Rt, &T);
    assert_int_equal(epr_rotation_axis_angle(&T, &ax, &a0), EPR_OK);
    assert_int_equal(epr_mat3_transpose(R1, &Rt), EPR_OK);
    mat_mul(Q, &Rt, &T);
    assert_int_equal(epr_rotation_axis_angle(&T, &ax, &a1), EPR_OK);
    return a0 > a1 ? a0 : a1;
}

/* Calibrated path: the rectified F is [0 0 0; 0 0 -1; 0 1 0] up to scale to
 * 1e-9 for exact cameras, both variants; the minimal variant turns the
 * cameras no more than the 2.2 one (in the worse camera), and no
 * rectifying orientation (x axis along +-baseline, any angle about it) turns
 * the worse camera less: checked on a 0.25 degree grid of both families. */
static void test_calibrated(void **state)
{
    tu_rng rng;
    int k, both = 0;
    double gain = 0.0, gain_max = 0.0;
    (void)state;
    tu_seed(&rng, 5);
    for (k = 0; k < 40; k++) {
        epr_mat3 K0, K1, R0, R1;
        epr_vec3 C0, C1;
        int minimal;
        double ang[2] = {0, 0};
        tu_random_K(&rng, 500, 1200, W, H, &K0);
        tu_random_K(&rng, 500, 1200, W, H, &K1);
        euler_rotation(&rng, 20 * k_deg, &R0);
        euler_rotation(&rng, 20 * k_deg, &R1);
        C0.v[0] = tu_uniform(&rng, -1, 1); C0.v[1] = tu_uniform(&rng, -1, 1); C0.v[2] = tu_uniform(&rng, -1, 1);
        C1.v[0] = C0.v[0] + tu_uniform(&rng, 0.5, 2); C1.v[1] = C0.v[1] + tu_uniform(&rng, -0.2, 0.2);
        C1.v[2] = C0.v[2] + tu_uniform(&rng, -0.2, 0.2);
        for (minimal = 0; minimal < 2; minimal++) {
            epr_rectify_result r;
            epr_mat3 F, Hi0, Hi1, T, Fr;
            epr_vec3 t, ax;
            double sc = 0, dev = 0, th0, th1;
            int i;
            epr_status st = epr_rectify_calibrated_pair(&K0, &R0, &C0, &K1, &R1, &C1, W, H, minimal, NULL, &r);
            if (st == EPR_ERR_EPIPOLE_IN_IMAGE || st == EPR_ERR_W_SIGN) continue;
            assert_int_equal(st, EPR_OK);
            /* true F = K1^-T [t]x R K0^-1 with R = R1 R0^T, t = R1 (C0 - C1) */
            {
                epr_mat3 K0i, K1i, K1iT, Rrel, R0T, tx;
                epr_vec3 d;
                for (i = 0; i < 3; i++) d.v[i] = C0.v[i] - C1.v[i];
                assert_int_equal(epr_mat3_apply(&R1, &d, &t), EPR_OK);
                assert_int_equal(epr_mat3_cross_matrix(&t, &tx), EPR_OK);
                assert_int_equal(epr_mat3_transpose(&R0, &R0T), EPR_OK);
                mat_mul(&R1, &R0T, &Rrel);
                assert_int_equal(epr_mat3_inverse(&K0, &K0i), EPR_OK);
                assert_int_equal(epr_mat3_inverse(&K1, &K1i), EPR_OK);
                assert_int_equal(epr_mat3_transpose(&K1i, &K1iT), EPR_OK);
                mat_mul(&tx, &Rrel, &T);
                mat_mul(&T, &K0i, &T);
                mat_mul(&K1iT, &T, &F);
            }
            /* rectified F = H1^-T F H0^-1 */
            assert_int_equal(epr_mat3_inverse(&r.H0, &Hi0), EPR_OK);
            assert_int_equal(epr_mat3_inverse(&r.H1, &Hi1), EPR_OK);
            assert_int_equal(epr_mat3_transpose(&Hi1, &T), EPR_OK);
            mat_mul(&T, &F, &Fr);
            mat_mul(&Fr, &Hi0, &Fr);
            sc = Fr.m[7];
            assert_true(fabs(sc) > 0);
            for (i = 0; i < 9; i++) {
                static const double ideal[9] = {0, 0, 0, 0, 0, -1, 0, 1, 0};
                double e = fabs(Fr.m[i] / sc - ideal[i]);
                if (e > dev) dev = e;
            }
            assert_true(dev < 1e-9);
            assert_upright(&r.H0);
            assert_upright(&r.H1);
            /* how far each camera turned */
            assert_int_equal(epr_rotation_axis_angle(&r.R0, &ax, &th0), EPR_OK);
            assert_int_equal(epr_rotation_axis_angle(&r.R1, &ax, &th1), EPR_OK);
            ang[minimal] = th0 > th1 ? th0 : th1;
            if (minimal) {
                /* r.Ri = Rc Ri^T: recover Rc and sweep the family. */
                epr_mat3 Rc, Q, Rx, Rz;
                epr_vec3 xa = {{1, 0, 0}}, za = {{0, 0, 1}};
                int g, flip;
                mat_mul(&r.R0, &R0, &Rc);
                assert_true(fabs(worst_turn(&Rc, &R0, &R1) - ang[1]) < 1e-12);
                assert_int_equal(epr_rotation_rodrigues(&za, 3.14159265358979323846, &Rz), EPR_OK);
                for (flip = 0; flip < 2; flip++)
                    for (g = 0; g < 1440; g++) {
                        assert_int_equal(epr_rotation_rodrigues(&xa, g * 0.25 * k_deg, &Rx), EPR_OK);
                        mat_mul(&Rx, &Rc, &Q);
                        if (flip) mat_mul(&Rz, &Q, &Q);
                        assert_true(worst_turn(&Q, &R0, &R1) >= ang[1] - 1e-9);
                    }
            }
        }
        if (ang[0] > 0 && ang[1] > 0) {
            assert_true(ang[1] <= ang[0] + 1e-9);
            both++;
            gain += (ang[0] - ang[1]) / k_deg;
            if ((ang[0] - ang[1]) / k_deg > gain_max) gain_max = (ang[0] - ang[1]) / k_deg;
        }
    }
    print_message("calibrated: %d pairs; minimal variant turns the worse camera %.2f deg less than 2.2 on average (at most %.2f)\n",
                  both, both ? gain / both : 0.0, gain_max);
    assert_true(both >= 30);
}

/* Forward motion: the epipole in the image -> EPR_ERR_EPIPOLE_IN_IMAGE, on
 * both paths. */
static void test_forward_motion(void **state)
{
    tu_rng rng;
    epr_mat3 K, I;
    epr_vec3 C0, C1;
    epr_match m[MAXM];
    unsigned char mask[MAXM];
    size_t n = 0;
    epr_rectify_params p;
    epr_rectify_result r;
    (void)state;
    tu_seed(&rng, 3);
    centred_K(800, &K);
    assert_int_equal(epr_mat3_identity(&I), EPR_OK);
    C0.v[0] = C0.v[1] = C0.v[2] = 0;
    C1.v[0] = 0.1; C1.v[1] = 0.05; C1.v[2] = 1.0;   /* mostly forward */
    while (n < 200) {
        double X[3], u0, v0, u1, v1;
        X[0] = tu_uniform(&rng, -6, 6); X[1] = tu_uniform(&rng, -4, 4); X[2] = tu_uniform(&rng, 6, 20);
        if (!project(&K, &I, &C0, X, &u0, &v0) || !project(&K, &I, &C1, X, &u1, &v1)) continue;
        m[n].x0 = u0 + 0.3 * tu_gauss(&rng); m[n].y0 = v0 + 0.3 * tu_gauss(&rng);
        m[n].x1 = u1 + 0.3 * tu_gauss(&rng); m[n].y1 = v1 + 0.3 * tu_gauss(&rng);
        n++;
    }
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    assert_int_equal(epr_rectify_uncalibrated(m, n, W, H, &p, mask, &r), EPR_ERR_EPIPOLE_IN_IMAGE);
    assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &C0, &K, &I, &C1, W, H, 0, NULL, &r),
                     EPR_ERR_EPIPOLE_IN_IMAGE);
    assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &C0, &K, &I, &C1, W, H, 1, NULL, &r),
                     EPR_ERR_EPIPOLE_IN_IMAGE);
    /* Epipole just outside the margin: accepted. Lateral motion with a
     * forward part whose epipole sits at clearance ~0.4. */
    C1.v[0] = 1.0; C1.v[1] = 0.0; C1.v[2] = 1.0 / 1.5;  /* e at x = cx + 1200 */
    assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &C0, &K, &I, &C1, W, H, 0, NULL, &r), EPR_OK);
    /* and refused with a larger margin */
    p.epipole_margin = 0.9;
    assert_int_equal(epr_rectify_calibrated_pair(&K, &I, &C0, &K, &I, &C1, W, H, 0, &p, &r),
                     EPR_ERR_EPIPOLE_IN_IMAGE);
}

/* Too few inliers: pure noise matches. */
static void test_too_few_inliers(void **state)
{
    tu_rng rng;
    epr_match m[60];
    unsigned char mask[60];
    epr_rectify_params p;
    epr_rectify_result r;
    epr_status st;
    epr_mat3 F;
    int j;
    (void)state;
    tu_seed(&rng, 8);
    for (j = 0; j < 60; j++) {
        m[j].x0 = tu_uniform(&rng, 0, W - 1); m[j].y0 = tu_uniform(&rng, 0, H - 1);
        m[j].x1 = tu_uniform(&rng, 0, W - 1); m[j].y1 = tu_uniform(&rng, 0, H - 1);
    }
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    /* Ten random matches: no F keeps 8 of them within 1 px (measured). */
    assert_int_equal(epr_rectify_uncalibrated(m, 10, W, H, &p, mask, &r), EPR_ERR_TOO_FEW_INLIERS);
    /* Sixty: random points always fit some F with >= 8 "inliers" at 1 px,
     * whose epipoles then land in the image (measured: EPIPOLE_IN_IMAGE);
     * whatever the reason, it must fail. */
    st = epr_rectify_uncalibrated(m, 60, W, H, &p, mask, &r);
    assert_true(EPR_FAILED(st));
    /* From a given F: 5 selected matches; 8 selected but fewer than the
     * model's parameters + 2 (7 + 2 with both focal lengths free); with K
     * given (5 parameters) 8 are enough. */
    assert_int_equal(epr_mat3_identity(&F), EPR_OK);
    F.m[0] = 0; F.m[4] = 0; F.m[8] = 0; F.m[5] = -1; F.m[7] = 1;
    memset(mask, 0, sizeof mask);
    memset(mask, 1, 5);
    assert_int_equal(epr_rectify_from_fundamental(&F, m, 60, W, H, &p, mask, &r), EPR_ERR_TOO_FEW_INLIERS);
    memset(mask, 1, 8);
    p.refit_threshold = 0.0;
    assert_int_equal(epr_rectify_from_fundamental(&F, m, 60, W, H, &p, mask, &r), EPR_ERR_TOO_FEW_INLIERS);
    p.have_K = 1;
    centred_K(800, &p.K0);
    p.K1 = p.K0;
    st = epr_rectify_from_fundamental(&F, m, 60, W, H, &p, mask, &r);
    assert_true(st != EPR_ERR_TOO_FEW_INLIERS);
}

/* Matches no pair of cameras turning about their centres explains (here:
 * random points, refined from an F whose epipoles are far outside): no
 * result (EPR_ERR_NO_CONVERGENCE) rather than a badly rectified pair. */
static void test_unexplained_matches_refused(void **state)
{
    static epr_match m[200];
    static unsigned char mask[200];
    epr_mat3 F = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};   /* rows aligned: epipoles at x infinity */
    epr_rectify_params p;
    epr_rectify_result r;
    tu_rng rng;
    size_t i;
    (void)state;
    tu_seed(&rng, 5);
    for (i = 0; i < 200; i++) {
        m[i].x0 = tu_uniform(&rng, 0, W - 1);
        m[i].y0 = tu_uniform(&rng, 0, H - 1);
        m[i].x1 = tu_uniform(&rng, 0, W - 1);
        m[i].y1 = tu_uniform(&rng, 0, H - 1);
        mask[i] = 1;
    }
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    p.refit_threshold = 0.0;
    assert_int_equal(epr_rectify_from_fundamental(&F, m, 200, W, H, &p, mask, &r), EPR_ERR_NO_CONVERGENCE);
}

/* The refusal on the rectified error holds whatever max_iterations is: a
 * capped refinement (0, 1, 5, 19 iterations) that leaves the inliers of
 * random matches many px off their rows is EPR_ERR_NO_CONVERGENCE, never
 * OK or a warning, on both entry points. */
static void test_capped_refinement_refused(void **state)
{
    static epr_match m[200];
    static unsigned char mask[200];
    static const int caps[] = {0, 1, 5, 19};
    epr_mat3 F = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};   /* rows aligned: epipoles at x infinity */
    epr_rectify_params p;
    epr_rectify_result r;
    tu_rng rng;
    epr_status st;
    size_t i, k;
    (void)state;
    tu_seed(&rng, 5);
    for (i = 0; i < 200; i++) {
        m[i].x0 = tu_uniform(&rng, 0, W - 1);
        m[i].y0 = tu_uniform(&rng, 0, H - 1);
        m[i].x1 = tu_uniform(&rng, 0, W - 1);
        m[i].y1 = tu_uniform(&rng, 0, H - 1);
    }
    for (k = 0; k < sizeof caps / sizeof caps[0]; k++) {
        assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
        p.refit_threshold = 0.0;
        p.max_iterations = caps[k];
        memset(mask, 1, sizeof mask);
        st = epr_rectify_from_fundamental(&F, m, 200, W, H, &p, mask, &r);
        if (st != EPR_ERR_NO_CONVERGENCE)
            fail_msg("from F, max_iterations %d: status %d, rectified RMS %.1f px (limit %.1f)", caps[k],
                     (int)st, r.quality.rms, 3.0 * p.ransac.threshold);
        st = epr_rectify_uncalibrated(m, 200, W, H, &p, mask, &r);
        if (!EPR_FAILED(st) && !(r.quality.rms <= 3.0 * p.ransac.threshold))
            fail_msg("uncalibrated, max_iterations %d: status %d, rectified RMS %.1f px (limit %.1f)", caps[k],
                     (int)st, r.quality.rms, 3.0 * p.ransac.threshold);
    }
}

/* Implausible intrinsics for the image size are refused on every path
 * (EPR_ERR_IMPLAUSIBLE), K = I (f = 1 px on pixel matches: the paper's
 * K = I) first of all; each bound is exact: on it accepted, just past it
 * refused. */
static void test_implausible_K_refused(void **state)
{
    static scene s;
    epr_mat3 I, K, Kb;
    epr_vec3 C0 = {{0, 0, 0}}, C1 = {{1, 0, 0}};
    epr_rectify_params p;
    epr_rectify_result r;
    unsigned char mask[MAXM];
    tu_rng rng;
    const double side = W, past = 1.0 + 1e-9;
    /* K entry (-1: both focal lengths), value on the bound, value just past it */
    const struct { int i; double on, off; } b[] = {
        {-1, side / 16.0, side / 16.0 / past}, {-1, side * 1000.0, side * 1000.0 * past},
        {4, 4.0 * 800.0, 4.0 * 800.0 * past}, {0, 4.0 * 800.0, 4.0 * 800.0 * past},
        {1, 800.0, 800.0 * past}, {1, -800.0, -800.0 * past},
        {2, -(double)W, -(double)W * past}, {2, 2.0 * W, 2.0 * W * past},
        {5, -(double)H, -(double)H * past}, {5, 2.0 * H, 2.0 * H * past}};
    size_t k;
    int minimal;
    (void)state;
    tu_seed(&rng, 2113);
    assert_true(make_scene(&rng, 10, 0.0, 0.5, 0.1, 1, 300, 10, &s));
    assert_int_equal(epr_mat3_identity(&I), EPR_OK);
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    p.have_K = 1;
    p.K0 = p.K1 = I;
    assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r), EPR_ERR_IMPLAUSIBLE);
    {
        epr_mat3 F = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};
        assert_int_equal(epr_rectify_from_fundamental(&F, s.fit, s.n_fit, W, H, &p, NULL, &r),
                         EPR_ERR_IMPLAUSIBLE);
    }
    for (minimal = 0; minimal < 2; minimal++)
        assert_int_equal(epr_rectify_calibrated_pair(&I, &I, &C0, &I, &I, &C1, W, H, minimal, NULL, &r),
                         EPR_ERR_IMPLAUSIBLE);
    /* the bounds, on the calibrated path (lateral baseline: always rectifiable) */
    centred_K(800, &K);
    for (k = 0; k < sizeof b / sizeof b[0]; k++) {
        const int i = b[k].i < 0 ? 0 : b[k].i;
        Kb = K;
        Kb.m[i] = b[k].on;
        if (b[k].i < 0) Kb.m[4] = b[k].on;
        if (epr_rectify_calibrated_pair(&Kb, &I, &C0, &K, &I, &C1, W, H, 0, NULL, &r) != EPR_OK)
            fail_msg("K[%d] = %.17g refused", b[k].i, b[k].on);
        Kb.m[i] = b[k].off;
        if (b[k].i < 0) Kb.m[4] = b[k].off;
        if (epr_rectify_calibrated_pair(&Kb, &I, &C0, &K, &I, &C1, W, H, 0, NULL, &r) != EPR_ERR_IMPLAUSIBLE ||
            epr_rectify_calibrated_pair(&K, &I, &C0, &Kb, &I, &C1, W, H, 1, NULL, &r) != EPR_ERR_IMPLAUSIBLE)
            fail_msg("K[%d] = %.17g not refused", b[k].i, b[k].off);
    }
    /* the true cameras of the scene are plausible: rectified */
    p.K0 = s.K0;
    p.K1 = s.K1;
    assert_true(!EPR_FAILED(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r)));
}

/* Forward motion with the epipole just outside the image and the margin
 * switched off: the rectified scale varies strongly across the image, so a
 * refined model whose cost (Sampson, original pixels) is well under the
 * refusal threshold can leave the inliers several pixels apart in the
 * rectified images. No OK or warning then: a returned result has regular
 * H0, H1 and an RMS error on its inliers, in rectified pixels, within the
 * same 3 thresholds. */
static void test_status_agrees_with_rectified_error(void **state)
{
    static scene s;
    epr_rectify_params p;
    epr_rectify_result r;
    unsigned char mask[MAXM];
    tu_rng rng;
    int t, ok = 0, refused = 0;
    (void)state;
    tu_seed(&rng, 1801);
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    p.epipole_margin = 0.0;
    for (t = 0; t < 24; t++) {
        epr_status st;
        epr_mat3 inv;
        memset(&s, 0, sizeof s);
        centred_K(tu_uniform(&rng, 500, 900), &s.K0);
        s.K1 = s.K0;
        euler_rotation(&rng, 2 * k_deg, &s.R0);
        euler_rotation(&rng, 2 * k_deg, &s.R1);
        s.C1.v[0] = 1.0;
        s.C1.v[2] = tu_uniform(&rng, 0.9, 1.4);   /* epipole about the image's own size from the centre */
        if (!fill_matches(&rng, 4.0, 12.0, 1.0, 0.1, 300, 10, &s)) continue;
        r.cost_rms = HUGE_VAL;   /* set by a refusal on the rectified error only */
        st = epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r);
        if (EPR_FAILED(st)) {
            refused += st == EPR_ERR_NO_CONVERGENCE && r.cost_rms <= 3.0 * p.ransac.threshold;
            continue;
        }
        ok++;
        if (!(r.quality.rms <= 3.0 * p.ransac.threshold))
            fail_msg("scene %d: status %d with cost %.3f px but %.3f px RMS in rectified pixels", t, (int)st,
                     r.cost_rms, r.quality.rms);
        assert_true(epr_mat3_inverse(&r.H0, &inv) == EPR_OK && epr_mat3_inverse(&r.H1, &inv) == EPR_OK);
    }
    print_message("forward scenes: %d returned, %d refused on the rectified error alone\n", ok, refused);
    assert_true(ok > 0);
    assert_true(refused > 0);
}


/* A flat valley is convergence, a descent cut short is not. Cameras that
 * barely turn (0.2 degrees), principal points off the centre the model
 * assumes: the two focal lengths are hardly fixed by the matches, the
 * cost falls by ever smaller amounts as they grow and never meets the
 * relative-decrease test (this scene used to end at the 300-iteration cap
 * as EPR_WARN_NOT_CONVERGED). The refinement stops once 20 iterations gain
 * less than a tenth of a residual variance: EPR_OK, well before the cap,
 * rectifying the held-out matches to about the noise. Capped at 30
 * iterations, while the cost still falls faster than that, it warns. */
static void test_flat_valley(void **state)
{
    static scene s;
    tu_rng rng;
    epr_rectify_params p;
    epr_rectify_result r, rc;
    unsigned char mask[MAXM];
    double h, hc;
    (void)state;
    tu_seed(&rng, 3);
    assert_true(make_scene(&rng, 0.2, 0.0, 0.5, 0.0, 0, 150, 100, &s));
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    p.refit_threshold = 0.0;   /* the same inliers in both runs, so costs compare */
    assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r), EPR_OK);
    p.max_iterations = 30;
    assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &rc), EPR_WARN_NOT_CONVERGED);
    h = rms_norm(&r.H0, &r.H1, s.test, s.n_test, NULL);
    hc = rms_norm(&rc.H0, &rc.H1, s.test, s.n_test, NULL);
    print_message("flat valley: converged after %d iterations (focal %.0f / %.0f px), held-out %.3f px; "
                  "capped at 30: %.3f px\n", r.iterations, r.focal, r.focal1, h, hc);
    assert_true(r.iterations < 200);
    assert_true(r.cost_rms <= rc.cost_rms);
    assert_true(h < 0.5);
    assert_not_mirrored(&r.H0);
    assert_not_mirrored(&r.H1);
}

/* A refinement that does not converge within max_iterations returns
 * EPR_WARN_NOT_CONVERGED. max_iterations 0: the closed-form start itself
 * (framed); a small cap: the best iterate, whose cost is never above the
 * closed-form start's (rectify.h). Both still rectify, unmirrored, unless
 * the inliers are off their rows by more than the refusal bound: then
 * EPR_ERR_NO_CONVERGENCE, capped or not. */
static void test_not_converged(void **state)
{
    static scene s;
    tu_rng rng;
    epr_rectify_params p;
    epr_rectify_result r0, r1, rf;
    unsigned char mask[MAXM];
    epr_status st;
    int k;
    (void)state;
    tu_seed(&rng, 31);
    assert_true(make_scene(&rng, 30, 0.0, 0.5, 0.2, 0, 300, 100, &s));
    for (k = 0; k < 2; k++) {
        double h0, h1, hf;
        assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
        p.refit_threshold = 0.0;   /* same inliers in all three runs, so costs compare */
        if (k) {
            p.have_K = 1;          /* the true cameras: the closed form is exact up to F's noise */
            p.K0 = s.K0;
            p.K1 = s.K1;
        }
        p.max_iterations = 0;
        st = epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r0);
        /* K estimated: the closed-form start leaves the inliers several px
         * off their rows, refused even though the caller capped the
         * refinement; with the true K it rectifies. */
        assert_int_equal(st, k ? EPR_WARN_NOT_CONVERGED : EPR_ERR_NO_CONVERGENCE);
        if (k) assert_int_equal(r0.iterations, 0);
        p.max_iterations = 1;
        assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r1), EPR_WARN_NOT_CONVERGED);
        if (!k) r0 = r1;   /* no start result to compare: the checks below on r1 */
        p.max_iterations = 300;
        assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &rf), EPR_OK);
        h0 = rms_norm(&r0.H0, &r0.H1, s.test, s.n_test, NULL);
        h1 = rms_norm(&r1.H0, &r1.H1, s.test, s.n_test, NULL);
        hf = rms_norm(&rf.H0, &rf.H1, s.test, s.n_test, NULL);
        print_message("not converged (%s): closed-form start cost %.3f px, held-out %.3f px; after 1 iteration "
                      "%.3f / %.3f; converged (%d iterations) %.3f / %.3f\n",
                      k ? "K given" : "K estimated, start refused, 1 iteration shown for it",
                      r0.cost_rms, h0, r1.cost_rms, h1, rf.iterations, rf.cost_rms, hf);
        assert_true(r1.cost_rms <= r0.cost_rms);
        assert_true(rf.cost_rms <= r1.cost_rms);
        assert_int_equal(r0.width, W);
        assert_int_equal(r0.height, H);
        assert_not_mirrored(&r0.H0);
        assert_not_mirrored(&r0.H1);
        assert_not_mirrored(&r1.H0);
        assert_not_mirrored(&r1.H1);
        /* with the true K the closed form alone rectifies to about the noise */
        if (k) assert_true(h0 < 1.0);
    }
}

/* The framing rule: Hi ~ Ai Gi with Ai = [s 0 txi; 0 s ty; 0 0 1], one
 * scale s > 0 and one vertical shift ty for both images, a horizontal shift
 * per image. */
static void assert_framing_form(const epr_mat3 *G0, const epr_mat3 *G1, const epr_mat3 *H0,
                                const epr_mat3 *H1)
{
    epr_mat3 Gi, A[2];
    double d;
    int i, k;
    for (k = 0; k < 2; k++) {
        assert_int_equal(epr_mat3_inverse(k ? G1 : G0, &Gi), EPR_OK);
        mat_mul(k ? H1 : H0, &Gi, &A[k]);
        d = A[k].m[8];
        assert_true(fabs(d) > 0.0);
        for (i = 0; i < 9; i++) A[k].m[i] /= d;
        assert_true(fabs(A[k].m[1]) < 1e-9 && fabs(A[k].m[3]) < 1e-9);
        assert_true(fabs(A[k].m[6]) < 1e-12 && fabs(A[k].m[7]) < 1e-12);
        assert_true(A[k].m[0] > 0.0 && fabs(A[k].m[4] - A[k].m[0]) < 1e-9 * A[k].m[0]);
    }
    assert_true(fabs(A[1].m[0] - A[0].m[0]) < 1e-9 * A[0].m[0]);
    assert_true(fabs(A[1].m[5] - A[0].m[5]) < 1e-6 * (1.0 + fabs(A[0].m[5])));
}

/* Framing: rows stay aligned, the centre scale is 1, the full option
 * contains both images, nothing mirrors. */
static void test_framing(void **state)
{
    tu_rng rng;
    int k;
    (void)state;
    tu_seed(&rng, 11);
    for (k = 0; k < 30; k++) {
        epr_mat3 G0, G1, H0, H1, K, R0, R1, Ki, T;
        int rw, rh, i;
        double y0, y1, x, y, u, v, s0, s1;
        centred_K(800, &K);
        euler_rotation(&rng, 15 * k_deg, &R0);
        euler_rotation(&rng, 15 * k_deg, &R1);
        assert_int_equal(epr_mat3_inverse(&K, &Ki), EPR_OK);
        mat_mul(&K, &R0, &T); mat_mul(&T, &Ki, &G0);
        mat_mul(&K, &R1, &T); mat_mul(&T, &Ki, &G1);
        assert_int_equal(epr_rectify_frame(&G0, &G1, W, H, 0, 0, 0, &H0, &H1, &rw, &rh), EPR_OK);
        assert_int_equal(rw, W);
        assert_int_equal(rh, H);
        /* same rectified y for points with the same G-rectified y */
        x = tu_uniform(&rng, 0, W - 1); y = tu_uniform(&rng, 0, H - 1);
        assert_int_equal(epr_mat3_apply_point(&G0, x, y, &u, &y0), EPR_OK);
        assert_int_equal(epr_mat3_apply_point(&H0, x, y, &u, &y1), EPR_OK);
        {
            /* y1 = s y0 + ty: the same affine map on image 1 */
            double xb = tu_uniform(&rng, 0, W - 1), yb = tu_uniform(&rng, 0, H - 1), gy, hy, gy0 = y0, hy0 = y1;
            assert_int_equal(epr_mat3_apply_point(&G1, xb, yb, &u, &gy), EPR_OK);
            assert_int_equal(epr_mat3_apply_point(&H1, xb, yb, &u, &hy), EPR_OK);
            assert_int_equal(epr_mat3_apply_point(&G0, 0.5 * (W - 1), 0.5 * (H - 1), &u, &gy0), EPR_OK);
            assert_int_equal(epr_mat3_apply_point(&H0, 0.5 * (W - 1), 0.5 * (H - 1), &u, &hy0), EPR_OK);
            /* slope from image 0's two points equals the map on image 1 */
            assert_true(fabs((hy - hy0) - (y1 - hy0) / (y0 - gy0) * (gy - gy0)) < 1e-6 * (1 + fabs(hy)));
        }
        /* mean centre scale is 1 */
        {
            double d0, d1, c = 0.5 * (W - 1), cy = 0.5 * (H - 1);
            double w0 = H0.m[6] * c + H0.m[7] * cy + H0.m[8], w1 = H1.m[6] * c + H1.m[7] * cy + H1.m[8];
            assert_int_equal(epr_mat3_det(&H0, &d0), EPR_OK);
            assert_int_equal(epr_mat3_det(&H1, &d1), EPR_OK);
            s0 = sqrt(fabs(d0 / (w0 * w0 * w0)));
            s1 = sqrt(fabs(d1 / (w1 * w1 * w1)));
            assert_true(fabs(0.5 * (s0 + s1) - 1.0) < 1e-9);
        }
        assert_upright(&H0);
        assert_upright(&H1);
        assert_framing_form(&G0, &G1, &H0, &H1);
        /* a caller-chosen output size: same form, centred */
        assert_int_equal(epr_rectify_frame(&G0, &G1, W, H, 1000, 500, 0, &H0, &H1, &rw, &rh), EPR_OK);
        assert_int_equal(rw, 1000);
        assert_int_equal(rh, 500);
        assert_framing_form(&G0, &G1, &H0, &H1);
        /* full: every corner inside the output */
        assert_int_equal(epr_rectify_frame(&G0, &G1, W, H, 0, 0, 1, &H0, &H1, &rw, &rh), EPR_OK);
        assert_framing_form(&G0, &G1, &H0, &H1);
        for (i = 0; i < 8; i++) {
            const epr_mat3 *Hm = i < 4 ? &H0 : &H1;
            x = (i & 1) ? W - 1 : 0;
            y = (i & 2) ? H - 1 : 0;
            assert_int_equal(epr_mat3_apply_point(Hm, x, y, &u, &v), EPR_OK);
            assert_true(u > -1e-6 && u < rw - 1 + 1e-6 && v > -1e-6 && v < rh - 1 + 1e-6);
        }
        assert_true(rw >= W / 2 && rh >= H / 2 && rw <= 8 * W && rh <= 8 * H);
    }
    {
        epr_mat3 G, H0, H1;
        int rw, rh;
        assert_int_equal(epr_mat3_identity(&G), EPR_OK);
        assert_int_equal(epr_rectify_frame(&G, &G, W, H, 0, 0, 1, &H0, &H1, NULL, &rh), EPR_ERR_NULL);
        G.m[6] = -0.01;   /* horizon through the image */
        assert_int_equal(epr_rectify_frame(&G, &G, W, H, 0, 0, 0, &H0, &H1, &rw, &rh), EPR_ERR_W_SIGN);
    }
}

/* NULL params mean the defaults on every entry point; a NULL inlier_mask
 * of epr_rectify_from_fundamental starts from all matches and re-classifies
 * them as a mask of ones would, with the same result bit for bit (noisy
 * matches without outliers, so that all of them are a sane start). */
static void test_null_params_and_mask(void **state)
{
    static scene s;
    tu_rng rng;
    epr_rectify_params p;
    epr_rectify_result r, rn;
    epr_mat3 F;
    unsigned char mask[MAXM];
    size_t j, ones = 0;
    (void)state;
    tu_seed(&rng, 41);
    assert_true(make_scene(&rng, 20, 0.0, 0.5, 0.0, 0, 300, 50, &s));
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r), EPR_OK);
    assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, NULL, mask, &rn), EPR_OK);
    assert_memory_equal(&r.H0, &rn.H0, sizeof r.H0);
    assert_memory_equal(&r.H1, &rn.H1, sizeof r.H1);
    assert_int_equal(r.inliers, rn.inliers);
    /* From the robust F: every match selected, by a mask of ones or by NULL. */
    F = r.F_ransac;
    memset(mask, 1, s.n_fit);
    assert_int_equal(epr_rectify_from_fundamental(&F, s.fit, s.n_fit, W, H, &p, mask, &r), EPR_OK);
    for (j = 0; j < s.n_fit; j++) ones += mask[j] == 1;
    assert_true(ones == r.inliers && r.inliers < s.n_fit);   /* re-classified: the worst dropped */
    assert_int_equal(epr_rectify_from_fundamental(&F, s.fit, s.n_fit, W, H, NULL, NULL, &rn), EPR_OK);
    assert_memory_equal(&r.H0, &rn.H0, sizeof r.H0);
    assert_memory_equal(&r.H1, &rn.H1, sizeof r.H1);
    assert_memory_equal(&r.quality, &rn.quality, sizeof r.quality);
    assert_int_equal(r.inliers, rn.inliers);
    assert_int_equal(r.iterations, rn.iterations);
    /* Without re-classification a NULL mask is all matches. */
    p.refit_threshold = 0.0;
    assert_int_equal(epr_rectify_from_fundamental(&F, s.fit, s.n_fit, W, H, &p, NULL, &rn), EPR_OK);
    assert_int_equal(rn.inliers, s.n_fit);
    assert_int_equal(epr_rectify_calibrated_pair(&s.K0, &s.R0, &s.C0, &s.K1, &s.R1, &s.C1, W, H, false,
                                                 NULL, &r), EPR_OK);
}

/* Squared Sampson distance of m under F. */
static double sampson2(const epr_mat3 *F, const epr_match *m)
{
    const double *f = F->m;
    double a0 = f[0] * m->x0 + f[1] * m->y0 + f[2], a1 = f[3] * m->x0 + f[4] * m->y0 + f[5];
    double a2 = f[6] * m->x0 + f[7] * m->y0 + f[8];
    double b0 = f[0] * m->x1 + f[3] * m->y1 + f[6], b1 = f[1] * m->x1 + f[4] * m->y1 + f[7];
    double e = m->x1 * a0 + m->y1 * a1 + a2;
    return e * e / (a0 * a0 + a1 * a1 + b0 * b0 + b1 * b1);
}

/* Outliers near the threshold: a fraction frac of the inlier matches get
 * their right point moved off its true epipolar line (F) by 1.6..4 px. */
static void add_near_outliers(tu_rng *r, const epr_mat3 *F, double frac, scene *s)
{
    size_t j;
    for (j = 0; j < s->n_fit; j++) {
        epr_match *m = &s->fit[j];
        double a, b, n, d;
        if (!s->is_in[j] || tu_uniform(r, 0, 1) >= frac) continue;
        a = F->m[0] * m->x0 + F->m[1] * m->y0 + F->m[2];
        b = F->m[3] * m->x0 + F->m[4] * m->y0 + F->m[5];
        n = hypot(a, b);
        d = tu_uniform(r, 1.6, 4.0) * (tu_uniform(r, 0, 1) < 0.5 ? -1.0 : 1.0);
        m->x1 += d * a / n;
        m->y1 += d * b / n;
        s->is_in[j] = 0;
    }
}

/* What the re-classification rounds buy: RANSAC judges its inliers by a
 * noisy F, so with outliers near the threshold and noise that puts true
 * matches beyond it, its set is misfiled in many places. The refined model
 * re-classifies them (refit_threshold, default 1.5 RANSAC thresholds): on
 * seeded scenes the misfiled matches (true outliers kept, true inliers
 * within refit_threshold of the true F left out) must fall by at least a
 * third against refit_threshold = 0 (the RANSAC set kept), and the held-out
 * rectification error must not rise. */
static void test_reclassification(void **state)
{
    static scene s;
    tu_rng rng;
    int k, scored = 0;
    size_t mis[2] = {0, 0};
    double held[2] = {0, 0};
    (void)state;
    tu_seed(&rng, 2027);
    for (k = 0; k < 10; k++) {
        epr_rectify_params p;
        epr_rectify_result r, t;
        unsigned char mask[MAXM];
        int refit;
        if (!make_scene(&rng, 10.0 + 2.0 * k, 0.0, 0.6, 0.1, 0, 300, 100, &s)) continue;
        assert_int_equal(epr_rectify_calibrated_pair(&s.K0, &s.R0, &s.C0, &s.K1, &s.R1, &s.C1,
                                                     W, H, false, NULL, &t), EPR_OK);
        add_near_outliers(&rng, &t.F, 0.15, &s);
        for (refit = 0; refit < 2; refit++) {
            size_t j;
            double t2;
            epr_status st;
            assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
            t2 = p.refit_threshold * p.refit_threshold;
            if (!refit) p.refit_threshold = 0.0;
            st = epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r);
            assert_true(st == EPR_OK || st == EPR_WARN_NOT_CONVERGED);
            for (j = 0; j < s.n_fit; j++) {
                int good = s.is_in[j] && sampson2(&t.F, &s.fit[j]) < t2;
                mis[refit] += (mask[j] != 0) != good && (s.is_in[j] || mask[j]);
            }
            held[refit] += rms_norm(&r.H0, &r.H1, s.test, s.n_test, NULL);
        }
        scored++;
    }
    print_message("re-classification: %d scenes; misfiled matches %lu with, %lu without; "
                  "mean held-out RMS %.4f px with, %.4f px without\n", scored,
                  (unsigned long)mis[1], (unsigned long)mis[0], held[1] / scored, held[0] / scored);
    assert_true(scored >= 8);
    assert_true(3 * mis[1] <= 2 * mis[0]);
    assert_true(held[1] <= held[0]);
}

static void test_kat(void **state)
{
    (void)state;
    assert_int_equal(kat_rectify(stderr), 0);
}

/* The robust F behind the rectification: with the default three runs, the
 * run with the caller's seed is the answer when the other seeds find no
 * larger consensus (the common case: one RANSAC and one sample stage, not
 * three RANSACs), so F_ransac and the RANSAC samples are that run's; and a
 * scene on one plane (matches related by a homography: a pure rotation)
 * is still refused as planar. */
static void test_ransac_runs_shortcut(void **state)
{
    tu_rng r;
    scene s;
    int k, checked = 0;
    (void)state;
    tu_seed(&r, 8128);
    for (k = 0; k < 6; k++) {
        epr_rectify_params p;
        epr_rectify_result out;
        epr_fundamental_result fr;
        unsigned char mask[MAXM];
        size_t other = 0;
        int i;
        double dp = 0.0, dm = 0.0;
        if (!make_scene(&r, 10.0, 0.1, 0.5, 0.3, 1, 300, 50, &s)) continue;
        assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
        p.ransac.seed = (uint32_t)(11 + k);
        assert_int_equal(epr_fundamental_ransac(s.fit, s.n_fit, &p.ransac, NULL, &fr), EPR_OK);
        p.ransac.seed++;
        assert_int_equal(epr_fundamental_ransac_consensus(s.fit, s.n_fit, &p.ransac, &other, NULL), EPR_OK);
        p.ransac.seed--;
        if (other > fr.inliers) continue;
        assert_false(EPR_FAILED(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &out)));
        for (i = 0; i < 9; i++) {
            dp = fmax(dp, fabs(out.F_ransac.m[i] - fr.F.m[i]));
            dm = fmax(dm, fabs(out.F_ransac.m[i] + fr.F.m[i]));
        }
        assert_true(fmin(dp, dm) < 1e-12);
        assert_int_equal(out.ransac_iterations, fr.iterations);
        checked++;
    }
    assert_true(checked >= 4);
    for (k = 0; k < 3; k++) {
        epr_mat3 Hm, t, K0i, Rt;
        unsigned char mask[MAXM];
        epr_rectify_result out;
        size_t j;
        assert_true(make_scene(&r, 10.0, 0.1, 0.5, 0.3, 1, 300, 0, &s));
        assert_int_equal(epr_mat3_inverse(&s.K0, &K0i), EPR_OK);
        assert_int_equal(epr_mat3_transpose(&s.R0, &Rt), EPR_OK);
        assert_int_equal(epr_mat3_mul(&s.K1, &s.R1, &t), EPR_OK);
        assert_int_equal(epr_mat3_mul(&t, &Rt, &t), EPR_OK);
        assert_int_equal(epr_mat3_mul(&t, &K0i, &Hm), EPR_OK);
        for (j = 0; j < s.n_fit; j++) {
            epr_match *m = &s.fit[j];
            double u, v;
            if (!s.is_in[j]) continue;
            assert_int_equal(epr_mat3_apply_point(&Hm, m->x0, m->y0, &u, &v), EPR_OK);
            m->x1 = u + 0.3 * tu_gauss(&r);
            m->y1 = v + 0.3 * tu_gauss(&r);
        }
        assert_int_equal(epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, NULL, mask, &out),
                         EPR_ERR_PLANAR);
    }
}

/* Intrinsics that pass the plausibility bounds but are wrong for the pair
 * (K0: f = W / 5.6 with skew 0.87 f, K1: f = 908 W with skew 0.78 f,
 * principal points off-centre; the scene's cameras have f 600..1000 and
 * no skew), found by a random search over such K: the refinement fits 26
 * inliers to 0.04 px in rectified pixels, with an H1 that
 * epr_mat3_inverse calls singular. That result must not come back as OK
 * or a warning: the library's own singularity test on H0 and H1 refuses
 * it (EPR_ERR_IMPLAUSIBLE). Without that check this pair returns EPR_OK. */
static void test_singular_H_refused(void **state)
{
    static scene s;
    static const double k0[9] = {142.32022659115643, 123.67831942301123, 878.88128844366611,
                                 0, 142.32022659115643, 279.42003095331836, 0, 0, 1};
    static const double k1[9] = {726039.97035424027, 565513.83230129676, -600.9420593683177,
                                 0, 726039.97035424027, -231.14110935117714, 0, 0, 1};
    epr_rectify_params p;
    epr_rectify_result r;
    unsigned char mask[MAXM];
    tu_rng rng;
    epr_status st;
    (void)state;
    rng.s = 12401998511416154761u;
    assert_true(make_scene(&rng, 10, 0.45138151307271501, 0.5, 0.1, 1, 100, 10, &s));
    assert_int_equal(epr_rectify_params_default(&p), EPR_OK);
    p.have_K = 1;
    memcpy(p.K0.m, k0, sizeof k0);
    memcpy(p.K1.m, k1, sizeof k1);
    st = epr_rectify_uncalibrated(s.fit, s.n_fit, W, H, &p, mask, &r);
    if (!EPR_FAILED(st)) {
        epr_mat3 Hi;
        fail_msg("status %d with H0 %s, H1 %s (inverse status %d, %d), %lu inliers at %.3f px", (int)st,
                 epr_mat3_inverse(&r.H0, &Hi) == EPR_OK ? "regular" : "singular",
                 epr_mat3_inverse(&r.H1, &Hi) == EPR_OK ? "regular" : "singular",
                 (int)epr_mat3_inverse(&r.H0, &Hi), (int)epr_mat3_inverse(&r.H1, &Hi),
                 (unsigned long)r.inliers, r.quality.rms);
    }
    assert_int_equal(st, EPR_ERR_IMPLAUSIBLE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_and_args),
        cmocka_unit_test(test_quality_figures),
        cmocka_unit_test(test_quality_extreme),
        cmocka_unit_test(test_calibrated_statuses),
        cmocka_unit_test(test_documented_statuses),
        cmocka_unit_test(test_framing),
        cmocka_unit_test(test_calibrated),
        cmocka_unit_test(test_forward_motion),
        cmocka_unit_test(test_too_few_inliers),
        cmocka_unit_test(test_not_converged),
        cmocka_unit_test(test_flat_valley),
        cmocka_unit_test(test_unexplained_matches_refused),
        cmocka_unit_test(test_capped_refinement_refused),
        cmocka_unit_test(test_vertical_cost),
        cmocka_unit_test(test_synthetic_scenes),
        cmocka_unit_test(test_shared_K_orthogonality),
        cmocka_unit_test(test_closed_form_vs_zero_start),
        cmocka_unit_test(test_null_params_and_mask),
        cmocka_unit_test(test_reclassification),
        cmocka_unit_test(test_implausible_K_refused),
        cmocka_unit_test(test_status_agrees_with_rectified_error),
        cmocka_unit_test(test_kat),
        cmocka_unit_test(test_ransac_runs_shortcut),
        cmocka_unit_test(test_singular_H_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
