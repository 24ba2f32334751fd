/* Tests of the fundamental module: exact and noisy synthetic scenes built
 * here (random cameras, 3-D points in front of both), outliers, a dominant
 * plane, every bad-input status, and the known-answer vectors. */
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <float.h>
#include <math.h>
#include <string.h>
#include <cmocka.h>

#include "epirect/fundamental.h"
#include "epirect/svd.h"
#include "testutil.h"
#include "kat_fundamental.h"
#include "../src/kernel/sampson.h"   /* the convention on both epipoles */
#include "../src/kernel/givens.h"
#include "../src/kernel/homography.h"

#define W 800.0
#define H 600.0
#define MAXN 2000
#define LM_GAIN_SEEDS 40

/* ---- scene construction ------------------------------------------------ */

typedef struct scene {
    epr_mat3 K0, K1, R, F;   /* P0 = K0 [I | 0], P1 = K1 [R | t] */
    double t[3];
    double plane_n[3], plane_d;   /* n . X = d */
} scene;

static void mat_vec(const epr_mat3 *A, const double *x, double *y)
{
    int i;
    for (i = 0; i < 3; i++) y[i] = A->m[3 * i] * x[0] + A->m[3 * i + 1] * x[1] + A->m[3 * i + 2] * x[2];
}

static void mul3(const epr_mat3 *a, const epr_mat3 *b, epr_mat3 *o)
{
    epr_mat3 t;
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            t.m[3 * r + c] = a->m[3 * r] * b->m[c] + a->m[3 * r + 1] * b->m[3 + c] + a->m[3 * r + 2] * b->m[6 + c];
    *o = t;
}

static void inv_K(const epr_mat3 *K, epr_mat3 *Ki)
{
    double f = K->m[0], g = K->m[4], cx = K->m[2], cy = K->m[5];
    memset(Ki, 0, sizeof *Ki);
    Ki->m[0] = 1.0 / f; Ki->m[2] = -cx / f;
    Ki->m[4] = 1.0 / g; Ki->m[5] = -cy / g;
    Ki->m[8] = 1.0;
}

static void unit_F(epr_mat3 *F)
{
    double s = 0.0;
    int i;
    for (i = 0; i < 9; i++) s += F->m[i] * F->m[i];
    s = sqrt(s);
    for (i = 0; i < 9; i++) F->m[i] /= s;
}

/* Random cameras: rotation up to max_rot rad, baseline mostly sideways with
 * a forward component up to fwd; F = K1^-T [t]x R K0^-1. */
static void make_scene(tu_rng *r, double max_rot, double fwd, scene *S)
{
    epr_mat3 Tx, E, K0i, K1i, K1it;
    double n;
    int i, j;
    tu_random_K(r, 500.0, 1200.0, W, H, &S->K0);
    tu_random_K(r, 500.0, 1200.0, W, H, &S->K1);
    tu_random_rotation(r, max_rot, &S->R);
    S->t[0] = tu_uniform(r, 0.0, 1.0) < 0.5 ? -1.0 : 1.0;
    S->t[1] = tu_uniform(r, -0.3, 0.3);
    S->t[2] = tu_uniform(r, -fwd, fwd);
    n = sqrt(S->t[0] * S->t[0] + S->t[1] * S->t[1] + S->t[2] * S->t[2]);
    for (i = 0; i < 3; i++) S->t[i] /= n;
    memset(&Tx, 0, sizeof Tx);
    Tx.m[1] = -S->t[2]; Tx.m[2] = S->t[1];
    Tx.m[3] = S->t[2];  Tx.m[5] = -S->t[0];
    Tx.m[6] = -S->t[1]; Tx.m[7] = S->t[0];
    mul3(&Tx, &S->R, &E);
    inv_K(&S->K0, &K0i);
    inv_K(&S->K1, &K1i);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) K1it.m[3 * i + j] = K1i.m[3 * j + i];
    mul3(&K1it, &E, &S->F);
    mul3(&S->F, &K0i, &S->F);
    unit_F(&S->F);
    /* A plane about 8 units ahead, normal tilted up to ~50 deg. */
    S->plane_n[0] = tu_uniform(r, -0.6, 0.6);
    S->plane_n[1] = tu_uniform(r, -0.6, 0.6);
    S->plane_n[2] = 1.0;
    n = sqrt(S->plane_n[0] * S->plane_n[0] + S->plane_n[1] * S->plane_n[1] + 1.0);
    for (i = 0; i < 3; i++) S->plane_n[i] /= n;
    S->plane_d = 8.0 * S->plane_n[2];
}

/* One correspondence: a pixel in image 0, a depth (or the plane), checked
 * to be in front of camera 1 and near image 1. Returns 0 if rejected. */
static int make_point(tu_rng *r, const scene *S, int on_plane, epr_match *m)
{
    epr_mat3 K0i;
    double u[3], ray[3], X[3], Y[3], y[3], z;
    int i;
    inv_K(&S->K0, &K0i);
    u[0] = tu_uniform(r, 0.0, W - 1.0); u[1] = tu_uniform(r, 0.0, H - 1.0); u[2] = 1.0;
    mat_vec(&K0i, u, ray);
    if (on_plane) {
        double d = S->plane_n[0] * ray[0] + S->plane_n[1] * ray[1] + S->plane_n[2] * ray[2];
        if (fabs(d) < 1e-6) return 0;
        z = S->plane_d / d;
        if (!(z > 0.5)) return 0;
    } else {
        z = tu_uniform(r, 3.0, 15.0);
    }
    for (i = 0; i < 3; i++) X[i] = z * ray[i];
    mat_vec(&S->R, X, Y);
    for (i = 0; i < 3; i++) Y[i] += S->t[i];
    if (Y[2] < 0.5) return 0;
    mat_vec(&S->K1, Y, y);
    y[0] /= y[2]; y[1] /= y[2];
    if (y[0] < -0.25 * W || y[0] > 1.25 * W || y[1] < -0.25 * H || y[1] > 1.25 * H) return 0;
    m->x0 = u[0]; m->y0 = u[1]; m->x1 = y[0]; m->y1 = y[1];
    return 1;
}

typedef struct scene_opts {
    size_t n;             /* matches */
    double noise;         /* px, Gaussian, per coordinate */
    double outliers;      /* fraction of matches replaced by random pairs */
    double plane;         /* fraction of inliers on the plane */
} scene_opts;

/* Fills m[n]; truth[i] = 1 for an inlier. */
static void make_matches(tu_rng *r, const scene *S, const scene_opts *o, epr_match *m,
                         unsigned char *truth)
{
    size_t i;
    size_t n_out = (size_t)floor(o->outliers * (double)o->n + 0.5);
    for (i = 0; i < o->n; i++) {
        if (i < n_out) {
            m[i].x0 = tu_uniform(r, 0, W - 1); m[i].y0 = tu_uniform(r, 0, H - 1);
            m[i].x1 = tu_uniform(r, 0, W - 1); m[i].y1 = tu_uniform(r, 0, H - 1);
            if (truth) truth[i] = 0;
        } else {
            int on_plane = tu_uniform(r, 0.0, 1.0) < o->plane;
            while (!make_point(r, S, on_plane, &m[i])) {}
            m[i].x0 += o->noise * tu_gauss(r); m[i].y0 += o->noise * tu_gauss(r);
            m[i].x1 += o->noise * tu_gauss(r); m[i].y1 += o->noise * tu_gauss(r);
            if (truth) truth[i] = 1;
        }
    }
    /* Shuffle so that outliers are not a prefix. */
    for (i = o->n; i > 1; i--) {
        size_t j = (size_t)(tu_next(r) % (uint64_t)i);
        epr_match t = m[i - 1]; m[i - 1] = m[j]; m[j] = t;
        if (truth) { unsigned char b = truth[i - 1]; truth[i - 1] = truth[j]; truth[j] = b; }
    }
}

/* Relative difference of two F up to sign (both unit norm). */
static double f_diff(const epr_mat3 *a, const epr_mat3 *b)
{
    double dp = 0.0, dm = 0.0;
    int i;
    for (i = 0; i < 9; i++) {
        dp = fmax(dp, fabs(a->m[i] - b->m[i]));
        dm = fmax(dm, fabs(a->m[i] + b->m[i]));
    }
    return fmin(dp, dm);
}

static double rms_on(const epr_mat3 *F, const epr_match *m, size_t n)
{
    double r = -1.0;
    assert_int_equal(epr_fundamental_sampson_rms(F, m, n, NULL, &r), EPR_OK);
    return r;
}

static epr_match g_m[MAXN], g_test[MAXN];
static unsigned char g_truth[MAXN], g_mask[MAXN];

/* ---- 8-point ------------------------------------------------------------ */

static void test_8point_exact(void **state)
{
    tu_rng r;
    int seed;
    (void)state;
    for (seed = 0; seed < 60; seed++) {
        scene S;
        scene_opts o = {0, 0.0, 0.0, 0.0};
        epr_mat3 F;
        size_t i;
        tu_seed(&r, 1000 + (uint64_t)seed);
        make_scene(&r, 0.5, 0.5, &S);
        o.n = 8 + (size_t)(tu_next(&r) % 300);
        make_matches(&r, &S, &o, g_m, NULL);
        assert_int_equal(epr_fundamental_8point(g_m, o.n, &F), EPR_OK);
        assert_true(f_diff(&F, &S.F) < 1e-9);
        for (i = 0; i < o.n; i++) {
            double d;
            assert_int_equal(epr_fundamental_sampson_distance(&F, &g_m[i], &d), EPR_OK);
            assert_true(d < 1e-9);
        }
    }
}

/* Keep the more accurate of the two O(1)-memory solvers as the default:
 * this fails if the normal-matrix route were the better one. */
static void test_8point_qr_vs_normal(void **state)
{
    tu_rng r;
    int seed;
    double worst_qr = 0.0, worst_ne = 0.0, sum_qr = 0.0, sum_ne = 0.0;
    (void)state;
    for (seed = 0; seed < 40; seed++) {
        scene S;
        scene_opts o = {200, 0.0, 0.0, 0.0};
        epr_mat3 Fq, Fn;
        double dq, dn;
        tu_seed(&r, 2000 + (uint64_t)seed);
        /* Mild motion and a narrow field: the worse-conditioned case. */
        make_scene(&r, 0.05, 0.05, &S);
        make_matches(&r, &S, &o, g_m, NULL);
        assert_int_equal(epr_fundamental_8point_with_solver(g_m, o.n, NULL, EPR_FUNDAMENTAL_8POINT_QR, &Fq), EPR_OK);
        assert_int_equal(epr_fundamental_8point_with_solver(g_m, o.n, NULL, EPR_FUNDAMENTAL_8POINT_NORMAL, &Fn), EPR_OK);
        dq = f_diff(&Fq, &S.F);
        dn = f_diff(&Fn, &S.F);
        worst_qr = fmax(worst_qr, dq); worst_ne = fmax(worst_ne, dn);
        sum_qr += dq; sum_ne += dn;
    }
    print_message("8-point exact data, max |F - F_true|: QR %.3g, normal matrix %.3g\n",
                  worst_qr, worst_ne);
    assert_true(worst_qr < 1e-9);
    assert_true(sum_qr <= sum_ne);
}

static void test_8point_masked_and_large(void **state)
{
    tu_rng r;
    scene S;
    scene_opts o = {MAXN, 0.0, 0.3, 0.0};
    epr_mat3 F;
    size_t i;
    (void)state;
    tu_seed(&r, 77);
    make_scene(&r, 0.3, 0.3, &S);
    make_matches(&r, &S, &o, g_m, g_truth);
    assert_int_equal(epr_fundamental_8point_masked(g_m, o.n, g_truth, &F), EPR_OK);
    assert_true(f_diff(&F, &S.F) < 1e-9);
    /* All of them (with outliers) gives something else. */
    assert_int_equal(epr_fundamental_8point(g_m, o.n, &F), EPR_OK);
    assert_true(f_diff(&F, &S.F) > 1e-3);
    /* A mask with 7 entries set is too few. */
    memset(g_mask, 0, sizeof g_mask);
    for (i = 0; i < 7; i++) g_mask[i] = 1;
    assert_int_equal(epr_fundamental_8point_masked(g_m, o.n, g_mask, &F), EPR_ERR_TOO_FEW_MATCHES);
}

/* ---- 7-point ------------------------------------------------------------ */

static void test_7point_exact(void **state)
{
    tu_rng r;
    int seed, found_all = 0;
    (void)state;
    for (seed = 0; seed < 300; seed++) {
        scene S;
        scene_opts o = {7, 0.0, 0.0, 0.0};
        epr_mat3 F[3];
        int cnt = -1, k, hit = 0;
        tu_seed(&r, 3000 + (uint64_t)seed);
        make_scene(&r, 0.6, 0.5, &S);
        make_matches(&r, &S, &o, g_m, NULL);
        assert_int_equal(epr_fundamental_7point(g_m, F, &cnt), EPR_OK);
        assert_true(cnt >= 1 && cnt <= 3);
        for (k = 0; k < cnt; k++) {
            epr_vec3 e0, e1;
            size_t i;
            /* Every solution is rank 2 and fits the 7 points. */
            assert_int_equal(epr_fundamental_epipoles(&F[k], &e0, &e1, NULL, NULL), EPR_OK);
            for (i = 0; i < 7; i++) {
                double d;
                assert_int_equal(epr_fundamental_sampson_distance(&F[k], &g_m[i], &d), EPR_OK);
                assert_true(d < 1e-6);
            }
            if (f_diff(&F[k], &S.F) < 1e-7) hit = 1;
        }
        found_all += hit;
    }
    assert_int_equal(found_all, 300);
}

/* The cubic solver on pencils where det vanishes near the basis ends. */
static void test_7point_ill_posed_pencil(void **state)
{
    /* A pure translation along x (F = [e]x): the pencil is still fine, and
     * for points with equal y in both images every root is real or one. */
    tu_rng r;
    int seed, ok = 0;
    (void)state;
    for (seed = 0; seed < 200; seed++) {
        epr_match m[7];
        epr_mat3 F[3];
        int i, cnt = 0;
        tu_seed(&r, 4000 + (uint64_t)seed);
        for (i = 0; i < 7; i++) {
            double y = tu_uniform(&r, 0, H);
            m[i].x0 = tu_uniform(&r, 0, W); m[i].y0 = y;
            m[i].x1 = m[i].x0 - tu_uniform(&r, 5, 80); m[i].y1 = y;
        }
        if (epr_fundamental_7point(m, F, &cnt) == EPR_OK) {
            int k, hit = 0;
            for (k = 0; k < cnt; k++) {
                epr_mat3 T = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};
                unit_F(&T);
                if (f_diff(&F[k], &T) < 1e-6) hit = 1;
            }
            ok += hit;
        }
    }
    assert_int_equal(ok, 200);
}

/* ---- Sampson ------------------------------------------------------------ */

static void test_sampson_known(void **state)
{
    /* Rectified pair: F = [0 0 0; 0 0 -1; 0 1 0], x1^T F x0 = y0 - y1; the
     * first-order geometric error is |y0 - y1| / sqrt(2) (exact here). */
    epr_mat3 F = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};
    epr_match m = {10.0, 20.0, 3.0, 23.0};
    epr_match ms[2] = {{10.0, 20.0, 3.0, 23.0}, {0.0, 5.0, 1.0, 6.0}};
    double d, rms;
    (void)state;
    assert_int_equal(epr_fundamental_sampson_distance(&F, &m, &d), EPR_OK);
    assert_true(fabs(d - 3.0 / sqrt(2.0)) < 1e-14);
    /* Scale-free. */
    {
        epr_mat3 G;
        int i;
        for (i = 0; i < 9; i++) G.m[i] = 1e-200 * F.m[i];
        assert_int_equal(epr_fundamental_sampson_distance(&G, &m, &d), EPR_OK);
        assert_true(fabs(d - 3.0 / sqrt(2.0)) < 1e-14);
    }
    assert_int_equal(epr_fundamental_sampson_rms(&F, ms, 2, NULL, &rms), EPR_OK);
    assert_true(fabs(rms - sqrt((4.5 + 0.5) / 2.0)) < 1e-14);
    assert_int_equal(epr_fundamental_sampson_rms(&F, ms, 0, NULL, &rms), EPR_ERR_SIZE);
    m.x0 = NAN;
    assert_int_equal(epr_fundamental_sampson_distance(&F, &m, &d), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_fundamental_sampson_distance(NULL, &m, &d), EPR_ERR_NULL);
}

/* A match with both points exactly on the epipoles (F = [e]x, e = (100,
 * 50, 1): F e = F^T e = 0 exactly): den == 0 and e == 0. Its distance is 0
 * (an exact fit), its signed residual undefined, and so it is never an
 * inlier, whatever the threshold (kernel/sampson.h). */
static void test_sampson_on_epipoles(void **state)
{
    epr_mat3 F = {{0, -1, 50, 1, 0, -100, -50, 100, 0}};
    epr_match m = {100.0, 50.0, 100.0, 50.0};
    epr_k_epi t = epr_k_epi_terms(F.m, m.x0, m.y0, m.x1, m.y1);
    double den = epr_k_epi_den(&t), r = 7.0, d = -1.0;
    (void)state;
    assert_true(den == 0.0 && t.e == 0.0);
    assert_true(epr_k_sampson2(t.e, den) == 0.0);
    assert_false(epr_k_sampson_signed(t.e, den, &r, NULL));
    assert_true(r == 7.0);
    assert_false(epr_k_sampson2_inl(t.e, den) < DBL_MAX);
    assert_false(epr_k_sampson2_inl(t.e, epr_k_epi_den_w(&t, 2.0, 3.0)) < DBL_MAX);
    assert_int_equal(epr_fundamental_sampson_distance(&F, &m, &d), EPR_OK);
    assert_true(d == 0.0);
}

/* Huge but finite coordinates: no NaN from Inf/Inf, a finite distance (or
 * EPR_ERR_NOT_FINITE when the distance itself exceeds DBL_MAX). For large t,
 * d(t u) / t -> |u1^T A u0| / sqrt(|A u0|^2 + |A^T u1|^2) with A the upper
 * left 2x2 block of F (the quadratic terms dominate), which is the reference
 * for random u and F here. */
static void test_sampson_huge(void **state)
{
    tu_rng r;
    scene S;
    epr_mat3 Fr = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};
    epr_mat3 Fx = {{0, 0, 1, 0, 0, 0, 1, 0, 0}};   /* e = x0 + x1, den = 2 */
    epr_match m = {1e200, 1e200, 3e200, 2e200}, ms[2];
    double d, rms;
    int k;
    (void)state;
    /* Rectified F: d = |y0 - y1| / sqrt(2) (e^2 = 1e400 overflowed before). */
    assert_int_equal(epr_fundamental_sampson_distance(&Fr, &m, &d), EPR_OK);
    assert_true(fabs(d / (1e200 / sqrt(2.0)) - 1.0) < 1e-14);
    /* The reviewer's case: all four 1e200 under a valid F. */
    tu_seed(&r, 77);
    make_scene(&r, 0.3, 0.3, &S);
    for (k = 0; k < 500; k++) {
        double u[4], t = k % 2 ? 1e300 : 1e200, a0, a1, b0, b1, g;
        const double *f = S.F.m;
        int i;
        for (i = 0; i < 4; i++) u[i] = k == 0 ? 1.0 : tu_uniform(&r, -1, 1);
        m.x0 = t * u[0]; m.y0 = t * u[1]; m.x1 = t * u[2]; m.y1 = t * u[3];
        a0 = f[0] * u[0] + f[1] * u[1]; a1 = f[3] * u[0] + f[4] * u[1];
        b0 = f[0] * u[2] + f[3] * u[3]; b1 = f[1] * u[2] + f[4] * u[3];
        g = fabs(u[2] * a0 + u[3] * a1) / sqrt(a0 * a0 + a1 * a1 + b0 * b0 + b1 * b1);
        assert_int_equal(epr_fundamental_sampson_distance(&S.F, &m, &d), EPR_OK);
        assert_true(isfinite(d));
        assert_true(fabs(d / t - g) <= 1e-13);
        ms[k % 2] = m;
        if (k % 2) {
            /* rms of a 1e200 and a 1e300 match: the 1e300 one (d) dominates. */
            assert_int_equal(epr_fundamental_sampson_rms(&S.F, ms, 2, NULL, &rms), EPR_OK);
            assert_true(fabs(rms - d / sqrt(2.0)) <= 1e-14 * d);
        }
    }
    /* d = |x0 + x1| / sqrt(2): 1.2e308 is representable, 2.4e308 is not. */
    m.x0 = m.x1 = 0.85e308; m.y0 = m.y1 = 0.0;
    assert_int_equal(epr_fundamental_sampson_distance(&Fx, &m, &d), EPR_OK);
    assert_true(fabs(d / (1.7e308 / sqrt(2.0)) - 1.0) < 1e-14);
    ms[0] = m; ms[1] = m;
    assert_int_equal(epr_fundamental_sampson_rms(&Fx, ms, 2, NULL, &rms), EPR_OK);
    assert_true(fabs(rms / d - 1.0) < 1e-14);
    m.x0 = m.x1 = 1.7e308;
    d = -1.0;
    assert_int_equal(epr_fundamental_sampson_distance(&Fx, &m, &d), EPR_ERR_NOT_FINITE);
    assert_true(d == -1.0);
    ms[1] = m;
    assert_int_equal(epr_fundamental_sampson_rms(&Fx, ms, 2, NULL, &rms), EPR_ERR_NOT_FINITE);
    /* Both points on the epipoles (denominator exactly 0): documented +Inf,
     * or 0 when the constraint holds exactly. F = 0: EPR_ERR_RANK. */
    m.x0 = 0; m.y0 = 0; m.x1 = 0; m.y1 = 0;
    {
        epr_mat3 Fe = {{1, 0, 0, 0, 1, 0, 0, 0, 0}}, Z = {{0}};
        assert_int_equal(epr_fundamental_sampson_distance(&Fe, &m, &d), EPR_OK);
        assert_true(d == 0.0);
        Fe.m[8] = 0.0;
        Fe.m[2] = 0.0;
        Fe.m[4] = 0.0;   /* F = diag(1, 0, 0) at the origin: a = b = 0, e = 0 */
        assert_int_equal(epr_fundamental_sampson_distance(&Fe, &m, &d), EPR_OK);
        assert_true(d == 0.0);
        assert_int_equal(epr_fundamental_sampson_distance(&Z, &m, &d), EPR_ERR_RANK);
        assert_int_equal(epr_fundamental_sampson_rms(&Z, &m, 1, NULL, &rms), EPR_ERR_RANK);
    }
}

/* ---- robust estimation -------------------------------------------------- */

/* Held-out error of the robust F vs that of the best fit (8-point then
 * Sampson LM) to the true inliers alone, 0..50% outliers. The held-out
 * error of one scene is itself noisy (one random outlier that happens to lie
 * near its epipolar line is indistinguishable from an inlier), so the 1.2x
 * bound is on the mean over 12 scenes per outlier rate; a single scene may
 * not exceed 2x (1.81 measured). */
static void test_ransac_outliers(void **state)
{
    static const double fracs[6] = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5};
    tu_rng r;
    int f, seed;
    double worst = 0.0;
    (void)state;
    for (f = 0; f < 6; f++) {
        double sum_rob = 0.0, sum_ref = 0.0;
        for (seed = 0; seed < 12; seed++) {
            scene S;
            scene_opts o = {400, 0.5, 0.0, 0.0}, ot = {300, 0.0, 0.0, 0.0};
            epr_fundamental_ransac_params P;
            epr_fundamental_result res;
            epr_mat3 Ft;
            double e_rob, e_ref;
            size_t i, missed = 0;
            o.outliers = fracs[f];
            tu_seed(&r, 5000 + 100 * (uint64_t)f + (uint64_t)seed);
            make_scene(&r, 0.4, 0.4, &S);
            make_matches(&r, &S, &o, g_m, g_truth);
            make_matches(&r, &S, &ot, g_test, NULL);
            epr_fundamental_ransac_params_default(&P);
            P.seed = (uint32_t)seed;
            assert_int_equal(epr_fundamental_ransac(g_m, o.n, &P, g_mask, &res), EPR_OK);
            assert_int_equal(epr_fundamental_8point_masked(g_m, o.n, g_truth, &Ft), EPR_OK);
            assert_true(epr_fundamental_refine(g_m, o.n, g_truth, 0, &Ft, NULL) >= 0);
            e_rob = rms_on(&res.F, g_test, ot.n);
            e_ref = rms_on(&Ft, g_test, ot.n);
            sum_rob += e_rob; sum_ref += e_ref;
            worst = fmax(worst, e_rob / e_ref);
            for (i = 0; i < o.n; i++)
                if (g_truth[i] && !g_mask[i]) missed++;
            assert_true(e_rob <= 2.0 * e_ref);
            assert_true(res.inliers >= 8 && res.iterations >= 1);
            /* 1 px = 2 sigma: about 4.6% of inliers fall outside. */
            assert_true(missed < o.n / 10);
        }
        print_message("outliers %2.0f%%: mean held-out RMS Sampson robust %.4f, true-inlier fit %.4f (ratio %.3f)\n",
                      100.0 * fracs[f], sum_rob / 12.0, sum_ref / 12.0, sum_rob / sum_ref);
        assert_true(sum_rob <= 1.2 * sum_ref);
    }
    print_message("robust / true-inlier held-out RMS Sampson, worst single scene: %.3f\n", worst);
}

/* 80% of all matches on one plane (0.8 / 0.9 of the inliers), 10%
 * outliers: DEGENSAC must still find F for every seed. */
static void test_ransac_dominant_plane(void **state)
{
    tu_rng r;
    int seed, good = 0;
    double worst = 0.0;
    (void)state;
    for (seed = 0; seed < 50; seed++) {
        scene S;
        scene_opts o = {300, 0.5, 0.1, 0.8 / 0.9}, ot = {200, 0.0, 0.0, 0.0};
        epr_fundamental_ransac_params P;
        epr_fundamental_result res;
        double e;
        tu_seed(&r, 6000 + (uint64_t)seed);
        make_scene(&r, 0.3, 0.3, &S);
        make_matches(&r, &S, &o, g_m, g_truth);
        make_matches(&r, &S, &ot, g_test, NULL);
        epr_fundamental_ransac_params_default(&P);
        P.seed = (uint32_t)seed + 1;
        assert_int_equal(epr_fundamental_ransac(g_m, o.n, &P, g_mask, &res), EPR_OK);
        e = rms_on(&res.F, g_test, ot.n);
        worst = fmax(worst, e);
        if (e < 1.0) good++;
    }
    print_message("dominant plane: %d of 50 under 1 px, worst %.3f px\n", good, worst);
    assert_int_equal(good, 50);
}

/* 98% (and then all) of 300 matches on one plane, the rest off it, below
 * the 5% of the inliers a determined F needs: refused, for every seed,
 * with a zero mask. test_ransac_dominant_plane keeps 11% off the plane
 * and must pass. */
static void test_ransac_planar_refused(void **state)
{
    static const double on[2] = {0.98, 1.0};
    tu_rng r;
    int seed, k;
    (void)state;
    for (k = 0; k < 2; k++)
        for (seed = 0; seed < 20; seed++) {
            scene S;
            scene_opts o = {300, 0.5, 0.0, on[k]};
            epr_fundamental_ransac_params P;
            epr_fundamental_result res;
            size_t i;
            tu_seed(&r, 7000 + (uint64_t)seed);
            make_scene(&r, 0.3, 0.3, &S);
            make_matches(&r, &S, &o, g_m, g_truth);
            epr_fundamental_ransac_params_default(&P);
            P.seed = (uint32_t)seed + 1;
            for (i = 0; i < o.n; i++) g_mask[i] = 1;
            assert_int_equal(epr_fundamental_ransac(g_m, o.n, &P, g_mask, &res), EPR_ERR_PLANAR);
            for (i = 0; i < o.n; i++) assert_int_equal(g_mask[i], 0);
        }
}

/* Both images of the grid point (a, b) of period 0.45 on the scene's plane
 * (centred where the optical axis meets it); 0 when either falls outside. */
static int grid_point(const scene *S, double a, double b, double *x0, double *x1)
{
    double u[3], v[3], X[3], Y[3], y[3], c = S->plane_d / S->plane_n[2];
    int i;
    u[0] = S->plane_n[2]; u[1] = 0.0; u[2] = -S->plane_n[0];
    for (i = 0, c = sqrt(u[0] * u[0] + u[2] * u[2]); i < 3; i++) u[i] /= c;
    v[0] = S->plane_n[1] * u[2] - S->plane_n[2] * u[1];
    v[1] = S->plane_n[2] * u[0] - S->plane_n[0] * u[2];
    v[2] = S->plane_n[0] * u[1] - S->plane_n[1] * u[0];
    for (i = 0; i < 3; i++) X[i] = (i == 2 ? S->plane_d / S->plane_n[2] : 0.0) + 0.45 * (a * u[i] + b * v[i]);
    mat_vec(&S->K0, X, y);
    if (!(y[2] > 0.5)) return 0;
    x0[0] = y[0] / y[2]; x0[1] = y[1] / y[2];
    mat_vec(&S->R, X, Y);
    for (i = 0; i < 3; i++) Y[i] += S->t[i];
    mat_vec(&S->K1, Y, y);
    if (!(y[2] > 0.5)) return 0;
    x1[0] = y[0] / y[2]; x1[1] = y[1] / y[2];
    return x0[0] >= 0 && x0[0] <= W - 1 && x0[1] >= 0 && x0[1] <= H - 1 && x1[0] >= 0 &&
           x1[0] <= W - 1 && x1[1] >= 0 && x1[1] <= H - 1;
}

/* A chessboard-like grid on the plane, its corners matched with shifts
 * of 0, 1 or 2 periods along one board axis (a repetitive pattern fools
 * the descriptors), plus n_bg true matches off the plane. Returns n. */
static size_t grid_matches(tu_rng *r, const scene *S, int shifted, size_t n_bg, epr_match *m)
{
    size_t n = 0, i;
    int a, b;
    for (a = -14; a <= 14; a++)
        for (b = -11; b <= 11; b++) {
            double x0[2], x1[2], y0[2], y1[2];
            int k = shifted ? (int)(tu_next(r) % 3u) : 0;
            if (!grid_point(S, a, b, x0, y0) || !grid_point(S, a + k, b, y1, x1)) continue;
            m[n].x0 = x0[0] + 0.3 * tu_gauss(r); m[n].y0 = x0[1] + 0.3 * tu_gauss(r);
            m[n].x1 = x1[0] + 0.3 * tu_gauss(r); m[n].y1 = x1[1] + 0.3 * tu_gauss(r);
            n++;
        }
    for (i = 0; i < n_bg; i++, n++) {
        while (!make_point(r, S, 0, &m[n])) {}
        m[n].x0 += 0.3 * tu_gauss(r); m[n].y0 += 0.3 * tu_gauss(r);
        m[n].x1 += 0.3 * tu_gauss(r); m[n].y1 += 0.3 * tu_gauss(r);
    }
    return n;
}

/* The repeated pattern: its shifted matches fit a wrong F (the board's
 * rows as epipolar lines) better than the true background does; that F is
 * refused as planar for every scene. The same grid matched correctly,
 * with 60 background points, is accepted and the F is right. */
static void test_ransac_repeated_pattern(void **state)
{
    tu_rng r;
    int seed, refused = 0, sized = 0;
    (void)state;
    for (seed = 0; seed < 20; seed++) {
        scene S;
        epr_fundamental_ransac_params P;
        epr_fundamental_result res;
        scene_opts ot = {200, 0.0, 0.0, 0.0};
        size_t n;
        tu_seed(&r, 9100 + (uint64_t)seed);
        make_scene(&r, 0.2, 0.1, &S);
        epr_fundamental_ransac_params_default(&P);
        P.seed = (uint32_t)seed + 1;
        n = grid_matches(&r, &S, 1, 15, g_m);
        sized += n >= 60;
        refused += epr_fundamental_ransac(g_m, n, &P, g_mask, &res) == EPR_ERR_PLANAR;
        n = grid_matches(&r, &S, 0, 60, g_m);
        make_matches(&r, &S, &ot, g_test, NULL);
        assert_int_equal(epr_fundamental_ransac(g_m, n, &P, g_mask, &res), EPR_OK);
        assert_true(rms_on(&res.F, g_test, ot.n) < 1.0);
    }
    print_message("repeated pattern: %d of 20 refused as planar (%d with 60+ matches)\n", refused, sized);
    assert_int_equal(sized, 20);
    assert_int_equal(refused, 20);
}

static void test_ransac_deterministic(void **state)
{
    tu_rng r;
    scene S;
    scene_opts o = {300, 0.5, 0.3, 0.0};
    epr_fundamental_ransac_params P;
    epr_fundamental_result a, b;
    static unsigned char mask2[MAXN];
    (void)state;
    tu_seed(&r, 99);
    make_scene(&r, 0.3, 0.3, &S);
    make_matches(&r, &S, &o, g_m, g_truth);
    epr_fundamental_ransac_params_default(&P);
    P.seed = 1234;
    assert_int_equal(epr_fundamental_ransac(g_m, o.n, &P, g_mask, &a), EPR_OK);
    assert_int_equal(epr_fundamental_ransac(g_m, o.n, &P, mask2, &b), EPR_OK);
    assert_memory_equal(&a.F, &b.F, sizeof a.F);
    assert_memory_equal(g_mask, mask2, o.n);
    assert_int_equal(a.iterations, b.iterations);
    /* NULL params = defaults; NULL mask allowed. */
    assert_int_equal(epr_fundamental_ransac(g_m, o.n, NULL, NULL, &b), EPR_OK);
    P.seed = 1;
    assert_int_equal(epr_fundamental_ransac(g_m, o.n, &P, NULL, &a), EPR_OK);
    assert_memory_equal(&a.F, &b.F, sizeof a.F);
}

/* The robust fit uses the inlier mask as scratch during the call: with a
 * mask (even one holding stale values) and without one, the same F, count
 * and iterations bit for bit, on scenes where the final LM and the
 * leave-one-out prune run (outliers, a dominant plane). */
static void test_ransac_mask_scratch(void **state)
{
    tu_rng r;
    int seed, ok = 0;
    (void)state;
    for (seed = 0; seed < 12; seed++) {
        scene S;
        scene_opts o = {300, 0.5, seed % 2 ? 0.1 : 0.3, seed % 2 ? 0.8 / 0.9 : 0.0};
        epr_fundamental_ransac_params P;
        epr_fundamental_result a, b;
        size_t i;
        epr_status sa, sb;
        tu_seed(&r, 9900 + (uint64_t)seed);
        make_scene(&r, 0.3, 0.3, &S);
        make_matches(&r, &S, &o, g_m, g_truth);
        epr_fundamental_ransac_params_default(&P);
        P.seed = (uint32_t)seed + 1;
        for (i = 0; i < o.n; i++) g_mask[i] = (unsigned char)(i % 3 == 0);
        memset(&a, 0, sizeof a);
        memset(&b, 0, sizeof b);
        sa = epr_fundamental_ransac(g_m, o.n, &P, g_mask, &a);
        sb = epr_fundamental_ransac(g_m, o.n, &P, NULL, &b);
        assert_int_equal(sb, sa);
        ok += sa == EPR_OK;
        assert_memory_equal(&a.F, &b.F, sizeof a.F);
        assert_int_equal(a.inliers, b.inliers);
        assert_int_equal(a.iterations, b.iterations);
        for (i = 0, b.inliers = 0; i < o.n; i++) b.inliers += g_mask[i];
        assert_int_equal(a.inliers, b.inliers);
    }
    assert_int_equal(ok, 12);
}

/* Refinement: rank 2 kept, Sampson cost never above the start. */
static void test_refine(void **state)
{
    tu_rng r;
    int seed;
    (void)state;
    for (seed = 0; seed < 20; seed++) {
        scene S;
        scene_opts o = {150, 1.0, 0.0, 0.0};
        epr_mat3 F, G;
        epr_vec3 e0, e1;
        double c0, c1, d;
        int its = -1;
        epr_status st;
        tu_seed(&r, 7000 + (uint64_t)seed);
        make_scene(&r, 0.4, 0.4, &S);
        make_matches(&r, &S, &o, g_m, NULL);
        assert_int_equal(epr_fundamental_8point(g_m, o.n, &F), EPR_OK);
        G = F;
        st = epr_fundamental_refine(g_m, o.n, NULL, 0, &G, &its);
        assert_true(st == EPR_OK || st == EPR_WARN_NOT_CONVERGED);
        assert_true(its >= 1);
        c0 = rms_on(&F, g_m, o.n);
        c1 = rms_on(&G, g_m, o.n);
        assert_true(c1 <= c0);
        assert_int_equal(epr_fundamental_epipoles(&G, &e0, &e1, NULL, NULL), EPR_OK);
        assert_int_equal(epr_mat3_det(&G, &d), EPR_OK);
        assert_true(fabs(d) < 1e-12);
    }
}

/* ---- epipoles ----------------------------------------------------------- */

static void test_epipoles(void **state)
{
    tu_rng r;
    int seed;
    (void)state;
    for (seed = 0; seed < 30; seed++) {
        scene S;
        epr_vec3 e0, e1;
        epr_mat3 Rt;
        double c1[3], c[3], t0[3], t1[3], n0 = 0, n1 = 0;
        int i, j;
        bool inf0 = true, inf1 = true;
        tu_seed(&r, 8000 + (uint64_t)seed);
        make_scene(&r, 0.4, 0.5, &S);
        assert_int_equal(epr_fundamental_epipoles(&S.F, &e0, &e1, &inf0, &inf1), EPR_OK);
        /* e0 ~ K0 C1 with C1 = -R^T t; e1 ~ K1 t. */
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) Rt.m[3 * i + j] = S.R.m[3 * j + i];
        mat_vec(&Rt, S.t, c1);
        for (i = 0; i < 3; i++) c1[i] = -c1[i];
        mat_vec(&S.K0, c1, t0);
        mat_vec(&S.K1, S.t, t1);
        for (i = 0; i < 3; i++) { n0 += t0[i] * t0[i]; n1 += t1[i] * t1[i]; }
        n0 = sqrt(n0) * (t0[2] < 0 ? -1 : 1); n1 = sqrt(n1) * (t1[2] < 0 ? -1 : 1);
        for (i = 0; i < 3; i++) {
            assert_true(fabs(e0.v[i] - t0[i] / n0) < 1e-9);
            assert_true(fabs(e1.v[i] - t1[i] / n1) < 1e-9);
        }
        assert_true(e0.v[2] >= 0.0 && e1.v[2] >= 0.0);
        assert_int_equal(inf0, 0);
        assert_int_equal(inf1, 0);
        (void)c;
    }
    {
        /* Sideways translation: both epipoles at infinity. */
        epr_mat3 F = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};
        epr_vec3 e0, e1;
        bool inf0 = false, inf1 = false;
        assert_int_equal(epr_fundamental_epipoles(&F, &e0, &e1, &inf0, &inf1), EPR_OK);
        assert_int_equal(inf0, 1);
        assert_int_equal(inf1, 1);
        assert_true(fabs(e0.v[0] - 1.0) < 1e-15 && fabs(e1.v[0] - 1.0) < 1e-15);
    }
}

/* ---- bad input ---------------------------------------------------------- */

static void test_bad_inputs(void **state)
{
    tu_rng r;
    scene S;
    scene_opts o = {50, 0.0, 0.0, 0.0};
    epr_mat3 F, Fs[3];
    epr_vec3 e0, e1;
    epr_fundamental_ransac_params P;
    epr_fundamental_result res;
    epr_match m[50];
    int cnt, i;
    (void)state;
    tu_seed(&r, 9);
    make_scene(&r, 0.3, 0.3, &S);
    make_matches(&r, &S, &o, m, NULL);
    epr_fundamental_ransac_params_default(&P);

    /* NULL */
    assert_int_equal(epr_fundamental_8point(NULL, 50, &F), EPR_ERR_NULL);
    assert_int_equal(epr_fundamental_8point(m, 50, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_fundamental_7point(NULL, Fs, &cnt), EPR_ERR_NULL);
    assert_int_equal(epr_fundamental_7point(m, Fs, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_fundamental_ransac(NULL, 50, &P, NULL, &res), EPR_ERR_NULL);
    assert_int_equal(epr_fundamental_ransac(m, 50, &P, NULL, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_fundamental_epipoles(NULL, &e0, &e1, NULL, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_fundamental_ransac_params_default(NULL), EPR_ERR_NULL);
    assert_int_equal(epr_fundamental_refine(m, 50, NULL, 0, NULL, NULL), EPR_ERR_NULL);
    /* *iterations = 0 on every error, including the argument checks. */
    {
        int its = 77;
        F = S.F;
        assert_int_equal(epr_fundamental_refine(m, 50, NULL, -1, &F, &its), EPR_ERR_ARG);
        assert_int_equal(its, 0);
        its = 77;
        assert_int_equal(epr_fundamental_refine(NULL, 50, NULL, 0, &F, &its), EPR_ERR_NULL);
        assert_int_equal(its, 0);
        its = 77;
        assert_int_equal(epr_fundamental_refine(m, 7, NULL, 0, &F, &its), EPR_ERR_TOO_FEW_MATCHES);
        assert_int_equal(its, 0);
    }

    /* p == NULL means the defaults (documented): same result as &P. */
    {
        epr_fundamental_result r1, r2;
        unsigned char k1[50], k2[50];
        assert_int_equal(epr_fundamental_ransac(m, 50, NULL, k1, &r1), EPR_OK);
        assert_int_equal(epr_fundamental_ransac(m, 50, &P, k2, &r2), EPR_OK);
        assert_memory_equal(&r1.F, &r2.F, sizeof r1.F);
        assert_memory_equal(k1, k2, sizeof k1);
        assert_true(r1.inliers == r2.inliers && r1.iterations == r2.iterations);
    }

    /* Too few matches */
    assert_int_equal(epr_fundamental_8point(m, 7, &F), EPR_ERR_TOO_FEW_MATCHES);
    assert_int_equal(epr_fundamental_8point(m, 0, &F), EPR_ERR_TOO_FEW_MATCHES);
    assert_int_equal(epr_fundamental_ransac(m, 7, &P, NULL, &res), EPR_ERR_TOO_FEW_MATCHES);
    assert_int_equal(epr_fundamental_refine(m, 7, NULL, 0, &S.F, NULL), EPR_ERR_TOO_FEW_MATCHES);

    /* NaN / Inf */
    {
        epr_match bad[50];
        memcpy(bad, m, sizeof bad);
        bad[13].y1 = NAN;
        assert_int_equal(epr_fundamental_8point(bad, 50, &F), EPR_ERR_NOT_FINITE);
        assert_int_equal(epr_fundamental_ransac(bad, 50, &P, NULL, &res), EPR_ERR_NOT_FINITE);
        bad[13].y1 = m[13].y1;
        bad[3].x0 = INFINITY;
        assert_int_equal(epr_fundamental_7point(bad, Fs, &cnt), EPR_ERR_NOT_FINITE);
        assert_int_equal(epr_fundamental_8point(bad, 50, &F), EPR_ERR_NOT_FINITE);
        F = S.F; F.m[4] = NAN;
        assert_int_equal(epr_fundamental_epipoles(&F, &e0, &e1, NULL, NULL), EPR_ERR_NOT_FINITE);
    }

    /* Collinear (in one image) and coincident points */
    {
        epr_match bad[50];
        memcpy(bad, m, sizeof bad);
        for (i = 0; i < 50; i++) { bad[i].x1 = 3.0 * i + 1.0; bad[i].y1 = 0.5 * bad[i].x1 - 7.0; }
        assert_int_equal(epr_fundamental_8point(bad, 50, &F), EPR_ERR_DEGENERATE);
        assert_int_equal(epr_fundamental_ransac(bad, 50, &P, NULL, &res), EPR_ERR_DEGENERATE);
        assert_int_equal(epr_fundamental_7point(bad, Fs, &cnt), EPR_ERR_DEGENERATE);
        memcpy(bad, m, sizeof bad);
        for (i = 0; i < 50; i++) { bad[i].x0 = 100.0; bad[i].y0 = 200.0; }
        assert_int_equal(epr_fundamental_8point(bad, 50, &F), EPR_ERR_DEGENERATE);
        assert_int_equal(epr_fundamental_ransac(bad, 50, &P, NULL, &res), EPR_ERR_DEGENERATE);
        /* All points on one plane (exact): a 3-D null space. */
        {
            scene_opts op = {50, 0.0, 0.0, 1.0};
            make_matches(&r, &S, &op, bad, NULL);
            assert_int_equal(epr_fundamental_8point(bad, 50, &F), EPR_ERR_DEGENERATE);
            assert_int_equal(epr_fundamental_7point(bad, Fs, &cnt), EPR_ERR_DEGENERATE);
        }
    }

    /* Fewer than 8 inliers: pure noise with a tight threshold. */
    {
        epr_match bad[50];
        for (i = 0; i < 50; i++) {
            bad[i].x0 = tu_uniform(&r, 0, W); bad[i].y0 = tu_uniform(&r, 0, H);
            bad[i].x1 = tu_uniform(&r, 0, W); bad[i].y1 = tu_uniform(&r, 0, H);
        }
        P.threshold = 1e-4;   /* only the 7 sample points can fit */
        assert_int_equal(epr_fundamental_ransac(bad, 50, &P, NULL, &res), EPR_ERR_TOO_FEW_INLIERS);
    }

    /* Bad parameters */
    epr_fundamental_ransac_params_default(&P);
    P.threshold = 0.0;
    assert_int_equal(epr_fundamental_ransac(m, 50, &P, NULL, &res), EPR_ERR_ARG);
    P.threshold = NAN;
    assert_int_equal(epr_fundamental_ransac(m, 50, &P, NULL, &res), EPR_ERR_ARG);
    epr_fundamental_ransac_params_default(&P);
    P.confidence = 1.0;
    assert_int_equal(epr_fundamental_ransac(m, 50, &P, NULL, &res), EPR_ERR_ARG);
    epr_fundamental_ransac_params_default(&P);
    P.max_iterations = 0;
    assert_int_equal(epr_fundamental_ransac(m, 50, &P, NULL, &res), EPR_ERR_ARG);
    assert_int_equal(epr_fundamental_8point_with_solver(m, 50, NULL, (epr_fundamental_8point_solver)7, &F), EPR_ERR_ARG);

    /* Rank < 2 */
    {
        epr_mat3 R1 = {{1, 2, 3, 2, 4, 6, -1, -2, -3}}, Z = {{0}};
        assert_int_equal(epr_fundamental_epipoles(&R1, &e0, &e1, NULL, NULL), EPR_ERR_RANK);
        assert_int_equal(epr_fundamental_epipoles(&Z, &e0, &e1, NULL, NULL), EPR_ERR_RANK);
    }
}

/* Each kind of bad input has its own status, the same from every entry
 * point, and no output is written (no half-made F to be mistaken for a
 * result): sentinels survive, the robust mask is all zero. */
typedef struct bad_case { const char *name; epr_status want8, want7, wantr; } bad_case;

static void check_untouched(const epr_match *m, size_t n, const bad_case *c, double thr)
{
    epr_mat3 F, Fs[3], G;
    epr_vec3 e0 = {{7, 7, 7}}, e1 = {{7, 7, 7}};
    epr_fundamental_result res;
    epr_fundamental_ransac_params P;
    size_t i;
    int cnt = 5, j;
    static unsigned char mask[MAXN];
    for (j = 0; j < 9; j++) F.m[j] = 42.0;
    for (j = 0; j < 3; j++) Fs[j] = F;
    res.F = F; res.inliers = 4242; res.iterations = 4242;
    memset(mask, 1, n);
    epr_fundamental_ransac_params_default(&P);
    P.threshold = thr;
    print_message("bad input '%s': 8-point %d, 7-point %d, ransac %d\n", c->name,
                  (int)epr_fundamental_8point(m, n, &F),
                  n >= 7 ? (int)epr_fundamental_7point(m, Fs, &cnt) : 0,
                  (int)epr_fundamental_ransac(m, n, &P, mask, &res));
    assert_int_equal(epr_fundamental_8point(m, n, &F), c->want8);
    assert_int_equal(epr_fundamental_8point_masked(m, n, NULL, &F), c->want8);
    if (n >= 7) {
        assert_int_equal(epr_fundamental_7point(m, Fs, &cnt), c->want7);
        if (EPR_FAILED(c->want7)) assert_int_equal(cnt, 0);
    }
    assert_int_equal(epr_fundamental_ransac(m, n, &P, mask, &res), c->wantr);
    for (j = 0; j < 9; j++) {
        assert_true(F.m[j] == 42.0);
        assert_true(res.F.m[j] == 42.0);
        if (EPR_FAILED(c->want7)) assert_true(Fs[0].m[j] == 42.0 && Fs[2].m[j] == 42.0);
    }
    assert_true(res.inliers == 4242 && res.iterations == 4242);
    for (i = 0; i < n; i++) assert_int_equal(mask[i], 0);
    /* The F-consuming entry points refuse too, and write nothing (the
     * all-42 F has rank 1). */
    assert_int_equal(epr_fundamental_epipoles(&F, &e0, &e1, NULL, NULL), EPR_ERR_RANK);
    assert_true(e0.v[0] == 7 && e1.v[2] == 7);
    if (c->want8 != EPR_OK) {
        G = F;
        for (j = 0; j < 9; j++) G.m[j] = (double)(j % 4) - 1.5;
        F = G;
        assert_true(EPR_FAILED(epr_fundamental_refine(m, n, NULL, 0, &F, NULL)));
        assert_memory_equal(&F, &G, sizeof F);
    }
}

static void test_bad_inputs_distinct(void **state)
{
    static epr_match m[300], bad[300];
    tu_rng r;
    scene S;
    scene_opts o = {300, 0.3, 0.2, 0.0};
    size_t i;
    (void)state;
    tu_seed(&r, 31);
    make_scene(&r, 0.3, 0.3, &S);
    make_matches(&r, &S, &o, m, NULL);
    {
        bad_case c = {"7 matches", EPR_ERR_TOO_FEW_MATCHES, EPR_OK, EPR_ERR_TOO_FEW_MATCHES};
        /* 7 is enough for the minimal solver, not for the others. */
        check_untouched(m, 7, &c, 1.0);
    }
    {
        bad_case c = {"3 matches", EPR_ERR_TOO_FEW_MATCHES, EPR_OK, EPR_ERR_TOO_FEW_MATCHES};
        check_untouched(m, 3, &c, 1.0);
    }
    {
        bad_case c = {"NaN", EPR_ERR_NOT_FINITE, EPR_ERR_NOT_FINITE, EPR_ERR_NOT_FINITE};
        memcpy(bad, m, sizeof bad);
        bad[4].x1 = NAN;
        check_untouched(bad, 300, &c, 1.0);
        bad[4].x1 = m[4].x1;
        bad[299].y0 = NAN;   /* last one too: every match is checked */
        c.want7 = EPR_OK;
        check_untouched(bad, 300, &c, 1.0);
    }
    {
        bad_case c = {"Inf", EPR_ERR_NOT_FINITE, EPR_ERR_NOT_FINITE, EPR_ERR_NOT_FINITE};
        memcpy(bad, m, sizeof bad);
        bad[0].y0 = -INFINITY;
        check_untouched(bad, 300, &c, 1.0);
    }
    {
        bad_case c = {"collinear left", EPR_ERR_DEGENERATE, EPR_ERR_DEGENERATE, EPR_ERR_DEGENERATE};
        memcpy(bad, m, sizeof bad);
        for (i = 0; i < 300; i++) { bad[i].x0 = 2.0 * (double)i; bad[i].y0 = 300.0 - 0.75 * (double)i; }
        check_untouched(bad, 300, &c, 1.0);
    }
    {
        bad_case c = {"coincident right", EPR_ERR_DEGENERATE, EPR_ERR_DEGENERATE, EPR_ERR_DEGENERATE};
        memcpy(bad, m, sizeof bad);
        for (i = 0; i < 300; i++) { bad[i].x1 = 321.5; bad[i].y1 = 17.25; }
        check_untouched(bad, 300, &c, 1.0);
    }
    {
        /* No structure and a tiny threshold: the 7 sample points fit, no more. */
        bad_case c = {"too few inliers", EPR_OK, EPR_OK, EPR_ERR_TOO_FEW_INLIERS};
        for (i = 0; i < 300; i++) {
            bad[i].x0 = tu_uniform(&r, 0, W); bad[i].y0 = tu_uniform(&r, 0, H);
            bad[i].x1 = tu_uniform(&r, 0, W); bad[i].y1 = tu_uniform(&r, 0, H);
        }
        {
            epr_fundamental_result res;
            epr_fundamental_ransac_params P;
            static unsigned char mask[300];
            epr_fundamental_ransac_params_default(&P);
            P.threshold = 1e-4;
            P.max_iterations = 300;
            memset(mask, 1, sizeof mask);
            res.inliers = 4242;
            assert_int_equal(epr_fundamental_ransac(bad, 300, &P, mask, &res), c.wantr);
            assert_true(res.inliers == 4242);
            for (i = 0; i < 300; i++) assert_int_equal(mask[i], 0);
        }
    }
    /* The statuses themselves are distinct. */
    assert_true(EPR_ERR_TOO_FEW_MATCHES != EPR_ERR_NOT_FINITE && EPR_ERR_NOT_FINITE != EPR_ERR_DEGENERATE &&
                EPR_ERR_DEGENERATE != EPR_ERR_TOO_FEW_INLIERS && EPR_ERR_TOO_FEW_INLIERS != EPR_ERR_TOO_FEW_MATCHES);
}

/* What the final LM inside RANSAC buys: on seeded scenes (1 px noise, 30%
 * outliers, threshold 3 sigma), the held-out error of the returned F (RMS
 * Sampson distance of noise-free matches of the true scene) with refinement
 * against the same run without it. The LM minimises the Sampson cost on the
 * inliers, the linear re-fit it polishes only approximates that: about 11%
 * lower on average, better in 33 of 40 scenes (without the LM passes, the
 * leave-one-out prune alone: 4% and 4 of 40). */
static void test_ransac_lm_gain(void **state)
{
    tu_rng r;
    int seed, better = 0;
    double sum_on = 0.0, sum_off = 0.0;
    (void)state;
    for (seed = 0; seed < LM_GAIN_SEEDS; seed++) {
        scene S;
        scene_opts o = {300, 1.0, 0.3, 0.0}, ot = {300, 0.0, 0.0, 0.0};
        epr_fundamental_ransac_params P;
        epr_fundamental_result on, off;
        double e_on, e_off;
        tu_seed(&r, 8000 + (uint64_t)seed);
        make_scene(&r, 0.4, 0.4, &S);
        make_matches(&r, &S, &o, g_m, NULL);
        make_matches(&r, &S, &ot, g_test, NULL);
        epr_fundamental_ransac_params_default(&P);
        P.threshold = 3.0;
        P.seed = (uint32_t)seed + 1;
        assert_int_equal(epr_fundamental_ransac(g_m, o.n, &P, NULL, &on), EPR_OK);
        P.refine = false;
        assert_int_equal(epr_fundamental_ransac(g_m, o.n, &P, NULL, &off), EPR_OK);
        e_on = rms_on(&on.F, g_test, ot.n);
        e_off = rms_on(&off.F, g_test, ot.n);
        sum_on += e_on; sum_off += e_off;
        if (e_on < e_off) better++;
    }
    print_message("RANSAC LM: mean held-out RMS Sampson %.4f px refined, %.4f px not (ratio %.3f); better in %d of %d\n",
                  sum_on / LM_GAIN_SEEDS, sum_off / LM_GAIN_SEEDS, sum_on / sum_off, better, LM_GAIN_SEEDS);
    assert_true(sum_on < 0.93 * sum_off);
    assert_true(better >= LM_GAIN_SEEDS * 7 / 10);
}

static void test_kat(void **state)
{
    (void)state;
    assert_int_equal(kat_fundamental(stderr), 0);
}

/* epr_fundamental_ransac_consensus: the sample stage of the full estimator
 * (same samples for a seed, so the same count drawn), its consensus near
 * the full estimate's inliers, deterministic; input errors leave the
 * outputs untouched. */
static void test_ransac_consensus(void **state)
{
    tu_rng r;
    scene S;
    scene_opts o = {400, 0.5, 0.3, 0.0};
    epr_fundamental_ransac_params P;
    epr_fundamental_result res;
    size_t inl = 7, inl2 = 7, n_true = 0, i;
    int it = -1, it2 = -1, seed;
    epr_match bad[8];
    (void)state;
    tu_seed(&r, 4242);
    make_scene(&r, 0.3, 0.3, &S);
    make_matches(&r, &S, &o, g_m, g_truth);
    for (i = 0; i < o.n; i++) n_true += g_truth[i];
    epr_fundamental_ransac_params_default(&P);
    for (seed = 1; seed <= 4; seed++) {
        P.seed = (uint32_t)seed;
        assert_int_equal(epr_fundamental_ransac(g_m, o.n, &P, NULL, &res), EPR_OK);
        assert_int_equal(epr_fundamental_ransac_consensus(g_m, o.n, &P, &inl, &it), EPR_OK);
        assert_int_equal(it, res.iterations);
        /* The sample stage's model is the final fit's start: about as many
         * inliers (1 px = 2 sigma), and most of the true ones. */
        assert_true(inl + o.n / 20 >= res.inliers && inl <= res.inliers + o.n / 20);
        assert_true(inl >= n_true * 8 / 10);
        assert_int_equal(epr_fundamental_ransac_consensus(g_m, o.n, &P, &inl2, NULL), EPR_OK);
        assert_int_equal(inl2, inl);
    }
    assert_int_equal(epr_fundamental_ransac_consensus(g_m, o.n, NULL, &inl2, &it2), EPR_OK);
    P.seed = 1;
    assert_int_equal(epr_fundamental_ransac_consensus(g_m, o.n, &P, &inl, &it), EPR_OK);
    assert_int_equal(inl2, inl);
    assert_int_equal(it2, it);
    /* Errors: outputs untouched. */
    inl = 77; it = -5;
    assert_int_equal(epr_fundamental_ransac_consensus(NULL, o.n, &P, &inl, &it), EPR_ERR_NULL);
    assert_int_equal(epr_fundamental_ransac_consensus(g_m, o.n, &P, NULL, &it), EPR_ERR_NULL);
    assert_int_equal(epr_fundamental_ransac_consensus(g_m, 7, &P, &inl, &it), EPR_ERR_TOO_FEW_MATCHES);
    P.threshold = NAN;
    assert_int_equal(epr_fundamental_ransac_consensus(g_m, o.n, &P, &inl, &it), EPR_ERR_ARG);
    P.threshold = 1.0; P.confidence = 1.0;
    assert_int_equal(epr_fundamental_ransac_consensus(g_m, o.n, &P, &inl, &it), EPR_ERR_ARG);
    P.confidence = 0.99; P.max_iterations = 0;
    assert_int_equal(epr_fundamental_ransac_consensus(g_m, o.n, &P, &inl, &it), EPR_ERR_ARG);
    P.max_iterations = 100;
    for (i = 0; i < 8; i++) bad[i] = g_m[i];
    bad[3].y1 = INFINITY;
    assert_int_equal(epr_fundamental_ransac_consensus(bad, 8, &P, &inl, &it), EPR_ERR_NOT_FINITE);
    assert_int_equal((int)inl, 77);
    assert_int_equal(it, -5);
}

static const epr_match k_thin_cloud[23] = {
    {93.387508690357208, 5.2555516362190247, 60.196027480847945, 5.5813157866830814},
    {106.9276961684227, 3.119194507598877, 134.34603651369332, 3.9255556691786224},
    {91.952869296073914, 6.9421666860580444, 79.671150042109645, 9.7478784180887104},
    {90.692386627197266, 6.7337080836296082, 67.001765820094704, 8.3009751578003339},
    {106.11070036888123, 6.4520367980003357, 201.16908713016767, 7.6817212572664682},
    {92.739391028881073, 5.6512659788131714, 57.866029669662431, 7.9925851407941657},
    {99.507981836795807, 6.4706084132194519, 134.88848541500391, 10.182335306881885},
    {94.364181756973267, 7.2989299893379211, 102.3688169957977, 12.658633165742145},
    {94.798638820648193, 6.0427308082580566, 104.89266397577876, 1.7423221397423676},
    {100.1598384976387, 2.17620849609375, 29.889659366913051, 8.5244590836332819},
    {95.758584141731262, 6.8891984224319458, 115.23936192334683, 8.8351696865099303},
    {97.476703226566315, 7.2533118724822998, 124.60197627085938, 14.371267560395417},
    {98.274295330047607, 6.506512463092804, 125.27813247823894, 9.926931077148156},
    {94.575508534908295, 6.5088602900505066, 100.90393188174249, 6.6758160742480985},
    {104.56292569637299, 4.0224266052246094, 138.345046185321, 3.0504305964813287},
    {86.678668558597565, 5.5915930867195129, 14.811472777709199, 3.2266312949211731},
    {107.36684530973434, 3.9346459507942204, 168.30105935190232, 0.86251561551640954},
    {112.46477544307709, 4.2272105813026428, 191.69860758609752, 12.747247170447523},
    {100.54522424936295, 7.1923354268074036, 160.90214486347185, 10.672105889628133},
    {101.25095427036285, 6.4946955442428589, 140.56634968141955, 14.140409356543405},
    {92.94991135597229, 7.0718005299568176, 90.847919190401328, 10.157582982204564},
    {103.90437304973602, 7.2967422008514404, 187.65800428455881, 12.939528055180919},
    {94.481337070465088, 7.1087595820426941, 97.008932052964894, 13.219400300484077},
};

static const epr_match k_few_points[24] = {
    {12.941176470588232, 12.941176470588232, -100, -1e-300},
    {-1e-300, -1e-300, -1e-300, -1e-300},
    {-1e-300, 1.3202428078732969e-192, 12.941176470588232, 318.8235294117647},
    {318.8235294117647, 318.8235294117647, 318.8235294117647, 318.8235294117647},
    {318.8235294117647, 318.8235294117647, 318.8235294117647, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 318.8235294117647, 318.8235294117647},
    {318.8235294117647, 318.8235294117647, 318.8235294117647, 318.8235294117647},
    {-0.66376745250629199, 310.94987411306937, 27.370107576104374, 864.4678416113527},
    {317.2854200045777, -27.360952162966356, 863.88189517051956, 1039.9404898146029},
    {973.32570382238509, -64.275577935454336, -100, 725.96475165941865},
    {336.05401693751429, 68.752574959945065, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
};

/* Fuzz findings (tests/fuzz, README "Fuzzing"), reduced. */

/* An exact scene whose image 0 is at a ninth of image 1's scale: its 23
 * left points lie in a 26 x 5 px cloud, 17 of them off the dominant plane
 * (they determine F). Every right point carried back through the plane
 * lands in the cloud, near some left point; the chance control at fixed
 * offsets (11 px, off the cloud) mostly missed it, and the echo test
 * refused the scene as a repeated pattern (EPR_ERR_PLANAR). */
static void test_ransac_thin_cloud(void **state)
{
    int seed;
    (void)state;
    for (seed = 1; seed <= 10; seed++) {
        epr_fundamental_ransac_params P;
        epr_fundamental_result res;
        double rms;
        epr_fundamental_ransac_params_default(&P);
        P.max_iterations = 500;
        P.seed = (uint32_t)seed;
        assert_int_equal(epr_fundamental_ransac(k_thin_cloud, 23, &P, g_mask, &res), EPR_OK);
        assert_int_equal(epr_fundamental_sampson_rms(&res.F, k_thin_cloud, 23, NULL, &rms), EPR_OK);
        assert_true(rms < 0.01);
    }
}

static const epr_match k_near_rank1[40] = {
    {-1.1698476254080418e-224, 543.82696269169151, 162.35751888303957, -36.150148775463492},
    {377.25337605859465, -100, 926.57816433966582, -100},
    {-100, -100, 607.82330052643624, 502.95719844357973},
    {-100, -1e-300, -0, -1e-300},
    {-1e-300, 982.82902265964753, -100, -100},
    {92.428473334859234, 320.37994964522773, 1064.0558480201419, 646.36758983749144},
    {879.59258411535825, 929.34309910734714, -97.656214236667424, 991.74639505607684},
    {-0, -1e-300, -1e-300, -1e-300},
    {-100, -100, -100, -95.330739299610897},
    {-1e-300, -1e-300, -1e-300, -1e-300},
    {-1e-300, -1e-300, -1e-300, -1e-300},
    {-1e-300, -1e-300, -1e-300, -1e-300},
    {-1e-300, -1e-300, -1e-300, -1e-300},
    {-1e-300, -100, -100, -100},
    {-100, -100, 318.8235294117647, 318.8235294117647},
    {318.8235294117647, 318.8235294117647, 318.8235294117647, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 350.44632639047836},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 318.8235294117647, 318.8235294117647},
    {318.8235294117647, 318.8235294117647, 318.8235294117647, 318.8235294117647},
    {12.941176470588232, 12.941176470588232, 13.289082169832909, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 13.362325474937052},
    {973.32570382238509, -64.275577935454336, -100, 725.96475165941865},
    {336.05401693751429, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
    {-100, -100, -100, -100},
};

/* For 100 seeds on m: an OK F has rank 2 and epipoles, and its refinement
 * does not raise the RMS (beyond the cost's rounding, about eps x 1000 px
 * here). Returns the seeds with an OK F. */
static int rank_deficient_case(const epr_match *m, size_t n)
{
    int seed, ok = 0;
    for (seed = 1; seed <= 100; seed++) {
        epr_fundamental_ransac_params P;
        epr_fundamental_result res;
        epr_mat3 F;
        epr_vec3 e0, e1;
        double a[9], sv[3], v[9], before, after;
        int i;
        epr_fundamental_ransac_params_default(&P);
        P.max_iterations = 500;
        P.seed = (uint32_t)seed;
        if (epr_fundamental_ransac(m, n, &P, g_mask, &res) != EPR_OK) continue;
        ok++;
        for (i = 0; i < 9; i++) a[i] = res.F.m[i];
        assert_int_equal(epr_svd_jacobi(a, 3, 3, sv, v, 0, NULL), EPR_OK);
        assert_true(sv[2] <= 1e-12 * sv[0]);
        assert_int_equal(epr_fundamental_epipoles(&res.F, &e0, &e1, NULL, NULL), EPR_OK);
        F = res.F;
        assert_int_equal(epr_fundamental_sampson_rms(&F, m, n, g_mask, &before), EPR_OK);
        assert_false(EPR_FAILED(epr_fundamental_refine(m, n, g_mask, 20, &F, NULL)));
        assert_int_equal(epr_fundamental_sampson_rms(&F, m, n, g_mask, &after), EPR_OK);
        assert_true(after <= before + 1e-11);
    }
    return ok;
}

/* Matches at a few points only (duplicates, four left points on a line):
 * a raw 7-point model that no local optimisation improved was returned
 * with sigma_3 = 3e-9 sigma_1 (not rank 2; the refinement, which forces
 * rank 2 first, went from 1.4e-6 px to 1.5e-4 px from it), and for other
 * seeds an F of rank 1 (sigma_2 = 1e-16 sigma_1: no epipoles). Another
 * such set (k_near_rank1) gives an F with sigma_2 = 1e-10 sigma_1, whose
 * refinement went from 2.48e-6 px to 2.60e-6 px (the refinement now keeps
 * such a start when it is no worse). */
static void test_ransac_rank_deficient(void **state)
{
    int a, b;
    (void)state;
    a = rank_deficient_case(k_few_points, 24);
    b = rank_deficient_case(k_near_rank1, 40);
    print_message("few distinct points: %d and %d of 100 seeds OK, every F of rank 2\n", a, b);
    assert_true(a >= 10 && b >= 5);
}

static const epr_match k_rank1_rows[10] = {
    {904.93476768139158, 252.35523002975509, 414.31448844129091, 1065.0629434653238},
    {329.26070038910507, -1e-300, 12.941176470588232, 12.941176470588232},
    {13.948271915770192, 1001.1215381094071, -1e-300, -1e-300},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 12.941176470588232},
    {12.941176470588232, 725.45204852368965, 12.941176470588232, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 12.941176470588232},
    {12.941176470588232, 12.941176470588232, 12.941176470588232, 12.941176470588232},
    {12.941176470588232, 3.529411764705884, 3.529411764705884, 12.867933165484089},
    {13.801785305561907, 960.83772030212867, -100, -100},
};

/* 10 matches and 31 copies of (-100, -100) <-> (-100, -100) (fuzz finding):
 * the 8-point fit was returned OK with rank 1 (sigma_2 = 1e-16 sigma_1,
 * no epipoles); now EPR_ERR_DEGENERATE, F untouched. */
static void test_8point_rank1_refused(void **state)
{
    epr_match m[41];
    epr_mat3 F;
    size_t i;
    (void)state;
    for (i = 0; i < 41; i++) {
        if (i < 10) m[i] = k_rank1_rows[i];
        else m[i].x0 = m[i].y0 = m[i].x1 = m[i].y1 = -100.0;
    }
    for (i = 0; i < 9; i++) F.m[i] = 7.0;
    assert_int_equal(epr_fundamental_8point(m, 41, &F), EPR_ERR_DEGENERATE);
    for (i = 0; i < 9; i++) assert_true(F.m[i] == 7.0);
}

/* ---- the rank test at any pixel origin and scale ---------------------- */

/* Matches of an exact scene moved to x' = k x + off (both images): the
 * same geometry, so F' = S^-T F S^-1 and e' = S e for S = [k 0 off; 0 k
 * off; 0 0 1]. */
static void move_matches(epr_match *m, size_t n, double k, double off)
{
    size_t i;
    for (i = 0; i < n; i++) {
        m[i].x0 = k * m[i].x0 + off; m[i].y0 = k * m[i].y0 + off;
        m[i].x1 = k * m[i].x1 + off; m[i].y1 = k * m[i].y1 + off;
    }
}

/* sin of the angle between the unit e (pixels of the moved scene), carried
 * back by S^-1, and the homogeneous t (pixels of the original scene). */
static double epipole_error(const epr_vec3 *e, double k, double off, const double *t)
{
    double a[3], d = 0.0, na, nt;
    int i;
    a[0] = (e->v[0] - off * e->v[2]) / k;
    a[1] = (e->v[1] - off * e->v[2]) / k;
    a[2] = e->v[2];
    na = tu_norm3(a); nt = tu_norm3(t);
    for (i = 0; i < 3; i++) d += a[i] / na * t[i] / nt;
    return sqrt(fmax(0.0, 1.0 - d * d));
}

/* The true epipoles of S (pixels): e0 ~ K0 C1 with C1 = -R^T t, e1 ~ K1 t. */
static void true_epipoles(const scene *S, double *t0, double *t1)
{
    epr_mat3 Rt;
    double c1[3];
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) Rt.m[3 * i + j] = S->R.m[3 * j + i];
    mat_vec(&Rt, S->t, c1);
    for (i = 0; i < 3; i++) c1[i] = -c1[i];
    mat_vec(&S->K0, c1, t0);
    mat_vec(&S->K1, S->t, t1);
}

/* sigma_2 / sigma_1 of F (pixels). */
static double sigma21(const epr_mat3 *F)
{
    double a[9], sv[3], v[9];
    int i;
    for (i = 0; i < 9; i++) a[i] = F->m[i];
    assert_int_equal(epr_svd_jacobi(a, 3, 3, sv, v, 0, NULL), EPR_OK);
    return sv[1] / sv[0];
}

/* The fit's F has epipoles (epr_fundamental_epipoles OK), within 1e-6 rad
 * of the true ones; returns its sigma_2 / sigma_1. */
static double check_fit_epipoles(const epr_mat3 *F, const scene *S, double k, double off)
{
    epr_vec3 e0, e1;
    double t0[3], t1[3];
    assert_int_equal(epr_fundamental_epipoles(F, &e0, &e1, NULL, NULL), EPR_OK);
    true_epipoles(S, t0, t1);
    assert_true(epipole_error(&e0, k, off, t0) < 1e-6);
    assert_true(epipole_error(&e1, k, off, t1) < 1e-6);
    return sigma21(F);
}

/* Exact scenes translated by up to 1e5 px and scaled by 0.1 to 10: the
 * 8-point and RANSAC return OK, and their F has epipoles (the two rank
 * tests agree), close to the true ones. The pixel F's sigma_2 / sigma_1
 * falls to about 1e-13 there (a rank test on it alone refused 27% of the
 * 8-point fits at 1e5 px); the fits test their normalised F, the
 * epipoles the equilibrated one. */
static void test_rank_test_free_of_origin(void **state)
{
    static const double offs[4] = {0.0, 1e3, 1e4, 1e5}, ks[3] = {0.1, 1.0, 10.0};
    double low = 1.0;
    int io, ik, seed;
    (void)state;
    for (io = 0; io < 4; io++)
        for (ik = 0; ik < 3; ik++)
            for (seed = 0; seed < 24; seed++) {
                tu_rng r;
                scene S;
                scene_opts o = {0, 0.0, 0.0, 0.0};
                epr_mat3 F;
                tu_seed(&r, 9100 + (uint64_t)seed);
                make_scene(&r, 0.5, 0.5, &S);
                o.n = 8 + (size_t)(tu_next(&r) % 200);
                make_matches(&r, &S, &o, g_m, NULL);
                move_matches(g_m, o.n, ks[ik], offs[io]);
                assert_int_equal(epr_fundamental_8point(g_m, o.n, &F), EPR_OK);
                low = fmin(low, check_fit_epipoles(&F, &S, ks[ik], offs[io]));
                if (seed < 3) {
                    epr_fundamental_ransac_params P;
                    epr_fundamental_result res;
                    epr_fundamental_ransac_params_default(&P);
                    P.max_iterations = 200;
                    P.seed = (uint32_t)seed + 1;
                    P.threshold = ks[ik];   /* 1 px of the unscaled scene */
                    o.n = 100;
                    make_matches(&r, &S, &o, g_m, NULL);
                    move_matches(g_m, o.n, ks[ik], offs[io]);
                    assert_int_equal(epr_fundamental_ransac(g_m, o.n, &P, g_mask, &res), EPR_OK);
                    assert_int_equal(res.inliers, o.n);
                    low = fmin(low, check_fit_epipoles(&res.F, &S, ks[ik], offs[io]));
                }
            }
    print_message("exact scenes at offsets up to 1e5 px, scales 0.1 to 10: all fitted, smallest sigma_2/sigma_1 of a pixel F %.3g\n", low);
    assert_true(low < 1e-12);   /* the cases the pixel test alone refused are here */
}

/* A fit of rank 1 is refused wherever its points lie, and an F of rank 1
 * has no epipoles however its rows and columns are graded (the
 * equilibration must not lift rounding into a second singular value). */
static void test_rank1_refused_anywhere(void **state)
{
    static const double offs[3] = {0.0, 1e3, 1e5}, ks[3] = {0.1, 1.0, 10.0};
    epr_match m[41];
    epr_mat3 F;
    epr_vec3 e0, e1;
    tu_rng r;
    size_t i;
    int io, ik, t, j;
    (void)state;
    for (io = 0; io < 3; io++)
        for (ik = 0; ik < 3; ik++) {
            for (i = 0; i < 41; i++) {
                if (i < 10) m[i] = k_rank1_rows[i];
                else m[i].x0 = m[i].y0 = m[i].x1 = m[i].y1 = -100.0;
            }
            move_matches(m, 41, ks[ik], offs[io]);
            for (j = 0; j < 9; j++) F.m[j] = 7.0;
            assert_int_equal(epr_fundamental_8point(m, 41, &F), EPR_ERR_DEGENERATE);
            assert_true(F.m[0] == 7.0 && F.m[8] == 7.0);
        }
    tu_seed(&r, 4242);
    for (t = 0; t < 3000; t++) {
        double u[3], v[3], spread = (double)(t % 4) * 5.0;   /* up to 1e15 between entries */
        int a, b;
        for (j = 0; j < 3; j++) {
            u[j] = tu_uniform(&r, -1.0, 1.0) * pow(10.0, tu_uniform(&r, -spread, spread));
            v[j] = tu_uniform(&r, -1.0, 1.0) * pow(10.0, tu_uniform(&r, -spread, spread));
        }
        if (t % 5 == 0) u[t % 3] = 0.0;                       /* a zero row */
        if (t % 7 == 0) v[(t / 7) % 3] = 0.0;                 /* a zero column */
        if (t % 11 == 0) for (j = 0; j < 3; j++) { u[j] = round(8.0 * u[j]); v[j] = round(8.0 * v[j]); }
        if (t % 13 == 0) { u[2] = 1e5 * (fabs(u[0]) + 1.0); v[2] = 1e5 * (fabs(v[1]) + 1.0); }   /* far origin */
        if (u[0] == 0.0 && u[1] == 0.0 && u[2] == 0.0) u[0] = 1.0;
        if (v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0) v[2] = 1.0;
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++) F.m[3 * a + b] = u[a] * v[b];
        e0.v[0] = e1.v[0] = 7.0;
        assert_int_equal(epr_fundamental_epipoles(&F, &e0, &e1, NULL, NULL), EPR_ERR_RANK);
        assert_true(e0.v[0] == 7.0 && e1.v[0] == 7.0);
    }
}

/* A RANSAC F of raw duplicated matches near rank 1 (sigma_2 = 4e-9
 * sigma_1; fuzz finding) and its inliers: the refinement's own check
 * measured the refined F before its last normalisation, 4.3e-7 px, while
 * the F returned measures 2.8e-6 px, above the start's 2.39e-6 px. The
 * check now measures what the caller gets, and keeps the start. */
static const epr_match k_refine_renorm[40] = {
    {-0x1.1521b0096c629p-744, 0x1.0fe9d9e9d9e9ep+9, 0x1.44b70cb70cb7p+7, -0x1.2133813381338p+5},
    {0x1.7940dd40dd40ep+8, -0x1.9p+6, 0x1.cf4a014a014ap+9, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, 0x1.2fe961e961e96p+9, 0x1.49793b793b794p+9},
    {-0x1.56e1fc2f8f359p-997, -0x0p+0, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997},
    {-0x1.7f14af14af14bp+6, -0x1.9p+6, -0x1.9p+6, 0x1.9e71e871e871fp+9},
    {0x1.0fe9d9e9d9e9ep+9, 0x1.44b70cb70cb7p+7, -0x1.2133813381338p+5, 0x1.7940dd40dd40ep+8},
    {-0x1.9p+6, 0x1.d0abeaabeaabep+9, -0x1.869ff69ff69ffp+6, 0x1.efdf89df89df8p+9},
    {-0x0p+0, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.7d52ad52ad52bp+6},
    {-0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997},
    {-0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997},
    {-0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997},
    {-0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997, -0x1.56e1fc2f8f359p-997},
    {-0x1.56e1fc2f8f359p-997, -0x1.8e3dfe3dfe3ep+6, 0x1.9e1e1e1e1e1ep+3, 0x1.9e1e1e1e1e1ep+3},
    {0x1.9e1e1e1e1e1ep+3, 0x1.9e1e1e1e1e1ep+3, 0x1.9e1e1e1e1e1ep+3, 0x1.5e72427242724p+8},
    {0x1.9e1e1e1e1e1ep+3, 0x1.9e1e1e1e1e1ep+3, 0x1.9e1e1e1e1e1ep+3, 0x1.9e1e1e1e1e1ep+3},
    {0x1.9e1e1e1e1e1ep+3, 0x1.9e1e1e1e1e1ep+3, 0x1.3ed2d2d2d2d2dp+8, 0x1.3ed2d2d2d2d2dp+8},
    {0x1.3ed2d2d2d2d2dp+8, 0x1.3ed2d2d2d2d2dp+8, 0x1.3ed2d2d2d2d2dp+8, 0x1.3ed2d2d2d2d2dp+8},
    {0x1.9e1e1e1e1e1ep+3, 0x1.9e1e1e1e1e1ep+3, 0x1.a9402940294p+3, 0x1.9e1e1e1e1e1ep+3},
    {0x1.9e1e1e1e1e1ep+3, 0x1.9e1e1e1e1e1ep+3, 0x1.9e1e1e1e1e1ep+3, 0x1.ab982b982b98p+3},
    {0x1.7072ba72ba72cp+9, 0x1.26aa28aa28aa3p+9, 0x1.7326252625262p+9, 0x1.9ca5f0a5f0a6p+8},
    {0x1.e462ac62ac62ap+7, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
    {-0x1.9p+6, -0x1.9p+6, -0x1.9p+6, -0x1.9p+6},
};
static const unsigned char k_refine_renorm_mask[40] = {0, 0, 1, 1, 1, 0, 0, 1, 1, 1, 1, 1, 1, 0, 1, 1, 1, 1, 1, 1, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};

static void test_refine_cost_as_returned(void **state)
{
    epr_mat3 F = {{-0x1.cf62e66945f91p-8, 0x1.cf62e667cc2eap-8, -0x1.13170be491a73p-28, 0x1.5edfe3a91843ep-39, -0x1.2798112a58363p-38, -0x1.777d621d0da1dp-33, -0x1.6a054419223f9p-1, 0x1.6a05443c3ad64p-1, 0x1.748b7f02baa51p-26}};
    double before, after;
    (void)state;
    assert_int_equal(epr_fundamental_sampson_rms(&F, k_refine_renorm, 40, k_refine_renorm_mask, &before), EPR_OK);
    assert_false(EPR_FAILED(epr_fundamental_refine(k_refine_renorm, 40, k_refine_renorm_mask, 20, &F, NULL)));
    assert_int_equal(epr_fundamental_sampson_rms(&F, k_refine_renorm, 40, k_refine_renorm_mask, &after), EPR_OK);
    print_message("near-rank-1 refinement: RMS %.4g px -> %.4g px\n", before, after);
    assert_true(after <= before);
}

/* ---- kernel/givens.h --------------------------------------------------- */

/* A seeded row of kind k: dense (0), the homography DLT's two kinds (1, 2:
 * columns 0-2 or 3-5 zero), some exact zeros at random (3). */
static void givens_row(tu_rng *g, int k, double *r)
{
    int j;
    for (j = 0; j < 9; j++) r[j] = tu_uniform(g, -2.0, 2.0);
    if (k == 1) r[0] = r[1] = r[2] = 0.0;
    if (k == 2) r[3] = r[4] = r[5] = 0.0;
    if (k == 3)
        for (j = 0; j < 9; j++) if (tu_next(g) % 3 == 0) r[j] = 0.0;
}

/* Rows in pairs through epr_k_givens_add2 give R bit for bit as one at a
 * time through epr_k_givens_add, the rows left zero alike. */
static void test_givens_add2_bits(void **state)
{
    tu_rng g;
    int trial, i, j;
    (void)state;
    tu_seed(&g, 0x61e25);
    for (trial = 0; trial < 200; trial++) {
        double R1[81] = {0}, R2[81] = {0};
        int rows = 2 + 2 * (trial % 40);
        for (i = 0; i < rows; i += 2) {
            double a[9], b[9], a2[9], b2[9];
            givens_row(&g, (trial + i) % 4, a);
            givens_row(&g, trial % 2 ? (trial + i + 1) % 4 : 3 - (trial + i) % 4, b);
            memcpy(a2, a, sizeof a); memcpy(b2, b, sizeof b);
            epr_k_givens_add(R1, a); epr_k_givens_add(R1, b);
            epr_k_givens_add2(R2, a2, b2);
            assert_memory_equal(a, a2, sizeof a);
            assert_memory_equal(b, b2, sizeof b);
            for (j = 0; j < 9; j++) assert_true(a[j] == 0.0 && b[j] == 0.0);
        }
        assert_memory_equal(R1, R2, sizeof R1);
    }
}

/* The plain formula: R^T R = sum of r r^T over the rows added, R upper
 * triangular with a non-negative diagonal. */
static void test_givens_normal_equations(void **state)
{
    tu_rng g;
    int trial, i, j, k;
    (void)state;
    tu_seed(&g, 0x9e2b);
    for (trial = 0; trial < 100; trial++) {
        double R[81] = {0}, A[81] = {0}, scale = 0.0;
        int rows = 1 + trial % 30;
        for (i = 0; i < rows; i++) {
            double r[9], a[9];
            givens_row(&g, (trial + i) % 4, r);
            for (j = 0; j < 81; j++) A[j] += r[j / 9] * r[j % 9];
            memcpy(a, r, sizeof r);
            if (i % 2 == 1 || i + 1 == rows) epr_k_givens_add(R, a);
            else {
                double b[9];
                givens_row(&g, trial % 4, b);
                for (j = 0; j < 81; j++) A[j] += b[j / 9] * b[j % 9];
                epr_k_givens_add2(R, a, b);
                i++;
            }
        }
        for (j = 0; j < 81; j++) if (fabs(A[j]) > scale) scale = fabs(A[j]);
        for (j = 0; j < 9; j++) {
            assert_true(R[9 * j + j] >= 0.0);
            for (k = 0; k < 9; k++) {
                double rtr = 0.0;
                int q;
                if (k < j) assert_true(R[9 * j + k] == 0.0);
                for (q = 0; q < 9; q++) rtr += R[9 * q + j] * R[9 * q + k];
                assert_true(fabs(rtr - A[9 * j + k]) <= 1e-13 * scale);
            }
        }
    }
}

/* ---- kernel/homography.h, kernel/prng.h -------------------------------- */

/* A seeded homography of a 640x480 view: near the identity, shifted,
 * with some perspective (w stays in [0.5, 1.5] over the image). */
static void hom_random(tu_rng *g, double *Hm)
{
    int j;
    for (j = 0; j < 9; j++) Hm[j] = (j % 4 == 0 ? 1.0 : 0.0) + tu_uniform(g, -0.2, 0.2);
    Hm[2] = tu_uniform(g, -80.0, 80.0);
    Hm[5] = tu_uniform(g, -80.0, 80.0);
    Hm[6] = tu_uniform(g, -4e-4, 4e-4);
    Hm[7] = tu_uniform(g, -4e-4, 4e-4);
    Hm[8] = 1.0;
}

static void hom_map(const double *Hm, double x, double y, epr_match *m)
{
    double w = Hm[6] * x + Hm[7] * y + Hm[8];
    m->x0 = x; m->y0 = y;
    m->x1 = (Hm[0] * x + Hm[1] * y + Hm[2]) / w;
    m->y1 = (Hm[3] * x + Hm[4] * y + Hm[5]) / w;
}

/* Four points in general position (every triangle of them at least 2000
 * px^2) of a random H: epr_k_hom4 gives H, every other point of the view
 * carried within 1e-6 px; three collinear or two coincident: none. */
static void test_hom4_exact(void **state)
{
    tu_rng g;
    int trial, i;
    (void)state;
    tu_seed(&g, 0x40b4);
    for (trial = 0; trial < 500; trial++) {
        double Hm[9], area = 0.0;
        epr_match m[4];
        const epr_match *q[4] = {&m[0], &m[1], &m[2], &m[3]};
        epr_k_hom h;
        hom_random(&g, Hm);
        while (!(area >= 2000.0)) {
            int a, b, c;
            for (i = 0; i < 4; i++) hom_map(Hm, tu_uniform(&g, 0, 639), tu_uniform(&g, 0, 479), &m[i]);
            area = HUGE_VAL;
            for (a = 0; a < 4; a++)
                for (b = a + 1; b < 4; b++)
                    for (c = b + 1; c < 4; c++) {
                        double t = 0.5 * fabs((m[b].x0 - m[a].x0) * (m[c].y0 - m[a].y0) -
                                              (m[c].x0 - m[a].x0) * (m[b].y0 - m[a].y0));
                        if (t < area) area = t;
                    }
        }
        assert_true(epr_k_hom4(q, &h));
        assert_true(h.h[8] == 1.0);
        for (i = 0; i < 50; i++) {
            epr_match t;
            hom_map(Hm, tu_uniform(&g, 0, 639), tu_uniform(&g, 0, 479), &t);
            assert_true(epr_k_hom_err2(&h, &t) < 1e-12);
        }
        m[3].x0 = 0.5 * (m[0].x0 + m[1].x0);   /* on the line of 0 and 1 */
        m[3].y0 = 0.5 * (m[0].y0 + m[1].y0);
        hom_map(Hm, m[3].x0, m[3].y0, &m[3]);
        assert_false(epr_k_hom4(q, &h));
        m[3] = m[2];
        assert_false(epr_k_hom4(q, &h));
    }
}

/* The transfer error's two forms: the plain formula where w != 0; where
 * w = 0 the unchecked one fails "< t" (+Inf or NaN), the checked one is
 * HUGE_VAL. */
static void test_hom_err2(void **state)
{
    double Hm[9] = {1, 0, 2, 0, 1, -3, 0.01, 0, 1}, p[4] = {4, 5, 7, 1};
    double w = 1.04, dx = 6 / w - 7, dy = 2 / w - 1;
    (void)state;
    assert_true(epr_k_h_err2(Hm, p) == dx * dx + dy * dy);
    assert_true(epr_k_h_err2_checked(Hm, p) == dx * dx + dy * dy);
    p[0] = -100.0;   /* w = 0 */
    assert_false(epr_k_h_err2(Hm, p) < DBL_MAX);
    assert_true(epr_k_h_err2_checked(Hm, p) == HUGE_VAL);
}

/* RANSAC with outliers: k of n matches on a random H, the others
 * anywhere; the plane found holds every one of the k, or 90% of them
 * with noise of 0.3 px (a 4-point sample's H, no re-fit), the same from
 * the same stream; n < 4 or all coincident: 0, H zero. */
static void test_hom_ransac(void **state)
{
    static epr_match m[300];
    epr_k_hom_ransac_cfg c = {9.0, 0.999, 500};
    tu_rng g;
    int trial;
    (void)state;
    tu_seed(&g, 0x5a4c);
    for (trial = 0; trial < 40; trial++) {
        double Hm[9];
        size_t n = 20 + (size_t)(tu_next(&g) % 281), k = n / 2 + (size_t)(tu_next(&g) % (n / 2)), i, cnt, cnt2;
        epr_k_lcg r = {(uint32_t)trial + 1u}, r2 = r;
        epr_k_hom h, h2;
        hom_random(&g, Hm);
        for (i = 0; i < n; i++) {
            hom_map(Hm, tu_uniform(&g, 0, 639), tu_uniform(&g, 0, 479), &m[i]);
            if (i % 2 == 0 && i / 2 < n - k) {   /* outliers spread through the array */
                m[i].x1 = tu_uniform(&g, 0, 639);
                m[i].y1 = tu_uniform(&g, 0, 479);
            } else if (trial % 2) {
                m[i].x1 += 0.3 * tu_gauss(&g);
                m[i].y1 += 0.3 * tu_gauss(&g);
            }
        }
        cnt = epr_k_hom_ransac(m, n, &c, &r, &h);
        for (i = 0, cnt2 = 0; i < n; i++)
            if (!(i % 2 == 0 && i / 2 < n - k)) cnt2 += epr_k_hom_err2(&h, &m[i]) < c.px2;
        assert_true(cnt >= cnt2 && (trial % 2 ? 10 * cnt2 >= 9 * k : cnt2 == k));
        cnt2 = epr_k_hom_ransac(m, n, &c, &r2, &h2);
        assert_true(cnt2 == cnt && r2.s == r.s);
        assert_memory_equal(&h, &h2, sizeof h);
    }
    {
        epr_k_lcg r = {1};
        epr_k_hom h, z;
        size_t i;
        memset(&z, 0, sizeof z);
        assert_int_equal(epr_k_hom_ransac(m, 3, &c, &r, &h), 0);
        assert_memory_equal(&h, &z, sizeof h);
        for (i = 1; i < 8; i++) m[i] = m[0];
        assert_int_equal(epr_k_hom_ransac(m, 8, &c, &r, &h), 0);
        assert_memory_equal(&h, &z, sizeof h);
    }
}

/* The streams, pinned: splitmix64 (as the tests' own generator from the
 * same state) and its seeding; the LCG's indices (the ambiguity verdict's
 * samples, and so its verdicts, depend on them). */
static void test_prng_streams(void **state)
{
    epr_k_prng p;
    epr_k_lcg l = {1};
    tu_rng t;
    uint32_t s = 1;
    int i;
    (void)state;
    epr_k_prng_seed(&p, 1);
    assert_true(p.s == 0xD1B54A32D192ED03ull + 0x8BB84B93962EACC9ull);
    t.s = p.s;
    for (i = 0; i < 1000; i++) assert_true(epr_k_prng_next(&p) == tu_next(&t));
    for (i = 0; i < 1000; i++) {
        s = s * 1664525u + 1013904223u;
        assert_true(epr_k_lcg_index(&l, 997) == (size_t)((s >> 8) % 997));
    }
    for (i = 0; i < 1000; i++) assert_true(epr_k_prng_index(&p, 7) < 7);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_8point_exact),
        cmocka_unit_test(test_8point_qr_vs_normal),
        cmocka_unit_test(test_8point_masked_and_large),
        cmocka_unit_test(test_7point_exact),
        cmocka_unit_test(test_7point_ill_posed_pencil),
        cmocka_unit_test(test_sampson_known),
        cmocka_unit_test(test_ransac_outliers),
        cmocka_unit_test(test_ransac_dominant_plane),
        cmocka_unit_test(test_ransac_planar_refused),
        cmocka_unit_test(test_ransac_repeated_pattern),
        cmocka_unit_test(test_ransac_deterministic),
        cmocka_unit_test(test_ransac_mask_scratch),
        cmocka_unit_test(test_refine),
        cmocka_unit_test(test_sampson_huge),
        cmocka_unit_test(test_epipoles),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_bad_inputs_distinct),
        cmocka_unit_test(test_kat),
        cmocka_unit_test(test_sampson_on_epipoles),
        cmocka_unit_test(test_ransac_lm_gain),
        cmocka_unit_test(test_ransac_consensus),
        cmocka_unit_test(test_ransac_thin_cloud),
        cmocka_unit_test(test_ransac_rank_deficient),
        cmocka_unit_test(test_8point_rank1_refused),
        cmocka_unit_test(test_rank_test_free_of_origin),
        cmocka_unit_test(test_rank1_refused_anywhere),
        cmocka_unit_test(test_refine_cost_as_returned),
        cmocka_unit_test(test_givens_add2_bits),
        cmocka_unit_test(test_givens_normal_equations),
        cmocka_unit_test(test_hom4_exact),
        cmocka_unit_test(test_hom_err2),
        cmocka_unit_test(test_hom_ransac),
        cmocka_unit_test(test_prng_streams),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
