/* Tests for mat3: hand-computed cases, seeded random properties, scale
 * behaviour of the singularity test, aliasing, and input validation. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "epirect/mat3.h"
#include "testutil.h"
/* The known-answer file is compiled into this test under another name, so the
 * test links whether or not the build also adds kat_mat3.c to it. */
#define kat_mat3 kat_mat3_in_unit_test
#include "kat_mat3.c"
#undef kat_mat3

#define N_RANDOM 2000

static double fro9(const double *x)
{
    double mx = 0.0, acc = 0.0;
    int i;
    for (i = 0; i < 9; i++)
        if (fabs(x[i]) > mx) mx = fabs(x[i]);
    if (mx == 0.0) return 0.0;
    for (i = 0; i < 9; i++) acc += (x[i] / mx) * (x[i] / mx);
    return mx * sqrt(acc);
}

static void assert_mat_near(const epr_mat3 *a, const double *expect, double tol)
{
    int i;
    for (i = 0; i < 9; i++) {
        if (fabs(a->m[i] - expect[i]) > tol)
            fail_msg("entry %d: got %.17g expected %.17g (tol %g)", i, a->m[i], expect[i], tol);
    }
}

/* Random well-conditioned matrix: R1 diag(d) R2, d in [0.5, 2] with random
 * signs, so cond <= 4 and every property below has a known error scale. */
static void random_wellcond(tu_rng *r, epr_mat3 *a)
{
    epr_mat3 r1, r2, d;
    int i;
    tu_random_rotation(r, 3.14159, &r1);
    tu_random_rotation(r, 3.14159, &r2);
    memset(&d, 0, sizeof d);
    for (i = 0; i < 3; i++) {
        double s = tu_uniform(r, 0.5, 2.0);
        d.m[4 * i] = (tu_next(r) & 1) ? s : -s;
    }
    assert_int_equal(epr_mat3_mul(&r1, &d, a), EPR_OK);
    assert_int_equal(epr_mat3_mul(a, &r2, a), EPR_OK);
}

static void random_gauss(tu_rng *r, epr_mat3 *a)
{
    int i;
    for (i = 0; i < 9; i++) a->m[i] = tu_gauss(r);
}

static const epr_mat3 k_a = {{2, 1, 0, 1, 3, 1, 0, 1, 4}};

/* ---- hand-computed cases ---- */

static void test_identity(void **state)
{
    epr_mat3 i3;
    static const double e[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    (void)state;
    memset(&i3, 0x55, sizeof i3);
    assert_int_equal(epr_mat3_identity(&i3), EPR_OK);
    assert_mat_near(&i3, e, 0.0);
}

static void test_mul_hand(void **state)
{
    epr_mat3 a = {{1, 2, 3, 4, 5, 6, 7, 8, 10}}, b = {{1, 0, 2, 0, 1, 0, 3, 0, 1}}, c;
    /* rows of a times columns of b, worked by hand */
    static const double e[9] = {10, 2, 5, 22, 5, 14, 37, 8, 24};
    (void)state;
    assert_int_equal(epr_mat3_mul(&a, &b, &c), EPR_OK);
    assert_mat_near(&c, e, 0.0);
}

static void test_transpose_hand(void **state)
{
    epr_mat3 a = {{1, 2, 3, 4, 5, 6, 7, 8, 9}}, t;
    static const double e[9] = {1, 4, 7, 2, 5, 8, 3, 6, 9};
    (void)state;
    assert_int_equal(epr_mat3_transpose(&a, &t), EPR_OK);
    assert_mat_near(&t, e, 0.0);
}

static void test_det_adj_inverse_hand(void **state)
{
    epr_mat3 adj, inv;
    double d;
    /* det = 2(12-1) - 1(4-0) + 0 = 18; cofactors by hand (a is symmetric). */
    static const double e_adj[9] = {11, -4, 1, -4, 8, -2, 1, -2, 5};
    double e_inv[9];
    int i;
    (void)state;
    assert_int_equal(epr_mat3_det(&k_a, &d), EPR_OK);
    assert_true(d == 18.0);
    assert_int_equal(epr_mat3_adjugate(&k_a, &adj), EPR_OK);
    assert_mat_near(&adj, e_adj, 0.0);
    for (i = 0; i < 9; i++) e_inv[i] = e_adj[i] / 18.0;
    assert_int_equal(epr_mat3_inverse(&k_a, &inv), EPR_OK);
    assert_mat_near(&inv, e_inv, 1e-16);

    /* Non-symmetric case: upper triangular, inverse by back-substitution. */
    {
        epr_mat3 u = {{2, 4, 6, 0, 1, 3, 0, 0, 4}};
        static const double e_u[9] = {0.5, -2, 0.75, 0, 1, -0.75, 0, 0, 0.25};
        assert_int_equal(epr_mat3_det(&u, &d), EPR_OK);
        assert_true(d == 8.0);
        assert_int_equal(epr_mat3_inverse(&u, &inv), EPR_OK);
        assert_mat_near(&inv, e_u, 1e-15);
    }
}

static void test_cross_matrix_hand(void **state)
{
    epr_vec3 v = {{1, 2, 3}};
    epr_mat3 c;
    static const double e[9] = {0, -3, 2, 3, 0, -1, -2, 1, 0};
    (void)state;
    assert_int_equal(epr_mat3_cross_matrix(&v, &c), EPR_OK);
    assert_mat_near(&c, e, 0.0);
}

static void test_apply_hand(void **state)
{
    epr_mat3 h = {{1, 0, 2, 0, 1, 3, 0, 0, 2}};
    epr_vec3 x = {{4, 5, 1}}, y;
    double u = -1, v = -1;
    (void)state;
    assert_int_equal(epr_mat3_apply(&h, &x, &y), EPR_OK);
    assert_true(y.v[0] == 6 && y.v[1] == 8 && y.v[2] == 2);
    assert_int_equal(epr_mat3_apply_point(&h, 4, 5, &u, &v), EPR_OK);
    assert_true(u == 3 && v == 4);

    /* w = x - 4 vanishes at x = 4: the point goes to infinity. */
    {
        epr_mat3 g = {{1, 0, 0, 0, 1, 0, 1, 0, -4}};
        u = 123; v = 456;
        assert_int_equal(epr_mat3_apply_point(&g, 4, 7, &u, &v), EPR_ERR_SINGULAR);
        assert_true(u == 123 && v == 456);
        /* A w so small that the quotient overflows is at infinity too. */
        {
            epr_mat3 t = {{1e300, 0, 0, 0, 1, 0, 0, 0, 1e-300}};
            assert_int_equal(epr_mat3_apply_point(&t, 4, 7, &u, &v), EPR_ERR_SINGULAR);
            assert_true(u == 123 && v == 456);
            /* ... but a small w with a representable quotient is fine. */
            t.m[0] = 1e10;
            t.m[8] = 1e-10;
            assert_int_equal(epr_mat3_apply_point(&t, 4, 7, &u, &v), EPR_OK);
            assert_true(fabs(u - 4e20) <= 1e5 && fabs(v - 7e10) <= 1e-5);
        }
    }
}

static void test_scale_normalize_det_hand(void **state)
{
    epr_mat3 a = {{2, 0, 0, 0, 2, 0, 0, 0, 2}}, o;
    static const double e_i[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    static const double e_s[9] = {-3, 0, 0, 0, -3, 0, 0, 0, -3};
    (void)state;
    assert_int_equal(epr_mat3_normalize_det(&a, &o), EPR_OK);
    assert_mat_near(&o, e_i, 1e-15);
    /* det(-2 I) = -8, cbrt = -2: still the identity, det +1. */
    assert_int_equal(epr_mat3_scale(&a, -1.0, &a), EPR_OK);
    assert_int_equal(epr_mat3_normalize_det(&a, &o), EPR_OK);
    assert_mat_near(&o, e_i, 1e-15);
    assert_int_equal(epr_mat3_scale(&a, 1.5, &o), EPR_OK);
    assert_mat_near(&o, e_s, 0.0);
}

static void test_frobenius_vec_hand(void **state)
{
    epr_mat3 a = {{1, 2, 2, 0, 0, 0, 4, 0, 0}};
    epr_vec3 p = {{3, 4, 12}}, q = {{1, 0, -1}}, c, n;
    double x;
    (void)state;
    assert_int_equal(epr_mat3_frobenius(&a, &x), EPR_OK);
    assert_true(fabs(x - 5.0) <= 1e-15);
    assert_int_equal(epr_vec3_dot(&p, &q, &x), EPR_OK);
    assert_true(x == -9.0);
    assert_int_equal(epr_vec3_cross(&p, &q, &c), EPR_OK);
    assert_true(c.v[0] == -4 && c.v[1] == 15 && c.v[2] == -4);
    assert_int_equal(epr_vec3_norm(&p, &x), EPR_OK);
    assert_true(fabs(x - 13.0) <= 1e-15 * 13);
    assert_int_equal(epr_vec3_normalize(&p, &n), EPR_OK);
    assert_true(fabs(n.v[0] - 3.0 / 13) <= 1e-16 && fabs(n.v[1] - 4.0 / 13) <= 1e-16 &&
                fabs(n.v[2] - 12.0 / 13) <= 1e-16);

    /* Overflow-safe: squares of these overflow / underflow. */
    p.v[0] = 3e300; p.v[1] = 4e300; p.v[2] = 12e300;
    assert_int_equal(epr_vec3_norm(&p, &x), EPR_OK);
    assert_true(fabs(x / 13e300 - 1.0) <= 1e-15);
    p.v[0] = 3e-300; p.v[1] = -4e-300; p.v[2] = 0;
    assert_int_equal(epr_vec3_norm(&p, &x), EPR_OK);
    assert_true(fabs(x / 5e-300 - 1.0) <= 1e-15);
    assert_int_equal(epr_vec3_normalize(&p, &n), EPR_OK);
    assert_true(fabs(n.v[0] - 0.6) <= 1e-15 && fabs(n.v[1] + 0.8) <= 1e-15 && n.v[2] == 0);
    for (int i = 0; i < 9; i++) a.m[i] = (i + 1) * 1e200;
    assert_int_equal(epr_mat3_frobenius(&a, &x), EPR_OK);
    assert_true(fabs(x / (sqrt(285.0) * 1e200) - 1.0) <= 1e-15);

    /* Zero vector: norm 0, no direction. */
    p.v[0] = p.v[1] = p.v[2] = 0;
    assert_int_equal(epr_vec3_norm(&p, &x), EPR_OK);
    assert_true(x == 0.0);
    n.v[0] = 7;
    assert_int_equal(epr_vec3_normalize(&p, &n), EPR_ERR_SINGULAR);
    assert_true(n.v[0] == 7);
}

/* ---- random properties ---- */

static void test_inverse_random(void **state)
{
    tu_rng r;
    int k;
    (void)state;
    tu_seed(&r, 101);
    for (k = 0; k < N_RANDOM; k++) {
        epr_mat3 a, ai, p, q, id;
        double scale = pow(10.0, tu_uniform(&r, -250, 250));
        random_wellcond(&r, &a);
        assert_int_equal(epr_mat3_scale(&a, scale, &a), EPR_OK);
        assert_int_equal(epr_mat3_inverse(&a, &ai), EPR_OK);
        assert_int_equal(epr_mat3_mul(&a, &ai, &p), EPR_OK);
        assert_int_equal(epr_mat3_mul(&ai, &a, &q), EPR_OK);
        epr_mat3_identity(&id);
        /* cond <= 4: the product is I to a few hundred ulps */
        assert_true(tu_mat3_maxdiff(&p, &id) <= 1e-13);
        assert_true(tu_mat3_maxdiff(&q, &id) <= 1e-13);
    }
}

static void test_det_multiplicative_random(void **state)
{
    tu_rng r;
    int k;
    (void)state;
    tu_seed(&r, 202);
    for (k = 0; k < N_RANDOM; k++) {
        epr_mat3 a, b, ab;
        double da, db, dab, fa, fb;
        random_gauss(&r, &a);
        random_gauss(&r, &b);
        assert_int_equal(epr_mat3_mul(&a, &b, &ab), EPR_OK);
        assert_int_equal(epr_mat3_det(&a, &da), EPR_OK);
        assert_int_equal(epr_mat3_det(&b, &db), EPR_OK);
        assert_int_equal(epr_mat3_det(&ab, &dab), EPR_OK);
        fa = fro9(a.m);
        fb = fro9(b.m);
        /* det's rounding is relative to |a|^3 |b|^3, not to det itself */
        assert_true(fabs(dab - da * db) <= 1e-13 * fa * fa * fa * fb * fb * fb);
    }
}

static void test_adjugate_random(void **state)
{
    tu_rng r;
    int k, i;
    (void)state;
    tu_seed(&r, 303);
    for (k = 0; k < N_RANDOM; k++) {
        epr_mat3 a, adj, p, q;
        double d, f;
        random_gauss(&r, &a);
        assert_int_equal(epr_mat3_adjugate(&a, &adj), EPR_OK);
        assert_int_equal(epr_mat3_det(&a, &d), EPR_OK);
        assert_int_equal(epr_mat3_mul(&adj, &a, &p), EPR_OK);
        assert_int_equal(epr_mat3_mul(&a, &adj, &q), EPR_OK);
        f = fro9(a.m);
        for (i = 0; i < 9; i++) {
            double e = (i % 4 == 0) ? d : 0.0;
            assert_true(fabs(p.m[i] - e) <= 1e-13 * f * f * f);
            assert_true(fabs(q.m[i] - e) <= 1e-13 * f * f * f);
        }
    }
}

static void test_cross_random(void **state)
{
    tu_rng r;
    int k, i;
    (void)state;
    tu_seed(&r, 404);
    for (k = 0; k < N_RANDOM; k++) {
        epr_vec3 v, w, c1, c2;
        epr_mat3 vx;
        double nv, nw, d1, d2;
        for (i = 0; i < 3; i++) { v.v[i] = tu_gauss(&r); w.v[i] = tu_gauss(&r); }
        assert_int_equal(epr_mat3_cross_matrix(&v, &vx), EPR_OK);
        assert_int_equal(epr_mat3_apply(&vx, &w, &c1), EPR_OK);
        assert_int_equal(epr_vec3_cross(&v, &w, &c2), EPR_OK);
        assert_int_equal(epr_vec3_norm(&v, &nv), EPR_OK);
        assert_int_equal(epr_vec3_norm(&w, &nw), EPR_OK);
        for (i = 0; i < 3; i++) assert_true(fabs(c1.v[i] - c2.v[i]) <= 1e-15 * nv * nw);
        /* v x w is orthogonal to both */
        assert_int_equal(epr_vec3_dot(&c2, &v, &d1), EPR_OK);
        assert_int_equal(epr_vec3_dot(&c2, &w, &d2), EPR_OK);
        assert_true(fabs(d1) <= 1e-14 * nv * nv * nw);
        assert_true(fabs(d2) <= 1e-14 * nv * nw * nw);
    }
}

static void test_normalize_det_random(void **state)
{
    tu_rng r;
    int k;
    (void)state;
    tu_seed(&r, 505);
    for (k = 0; k < N_RANDOM; k++) {
        epr_mat3 a, n, ns;
        double d, scale = pow(10.0, tu_uniform(&r, -250, 250));
        random_wellcond(&r, &a);
        assert_int_equal(epr_mat3_normalize_det(&a, &n), EPR_OK);
        assert_int_equal(epr_mat3_det(&n, &d), EPR_OK);
        assert_true(fabs(d - 1.0) <= 1e-13);
        /* Scale invariant, even where det(a) itself would overflow/underflow. */
        assert_int_equal(epr_mat3_scale(&a, scale, &a), EPR_OK);
        assert_int_equal(epr_mat3_normalize_det(&a, &ns), EPR_OK);
        assert_true(tu_mat3_maxdiff(&n, &ns) <= 1e-13 * fro9(n.m));
    }
}

static void test_vec_random(void **state)
{
    tu_rng r;
    int k, i;
    (void)state;
    tu_seed(&r, 606);
    for (k = 0; k < N_RANDOM; k++) {
        epr_vec3 v, u;
        double n, d, dn;
        for (i = 0; i < 3; i++) v.v[i] = tu_gauss(&r);
        assert_int_equal(epr_vec3_norm(&v, &n), EPR_OK);
        assert_int_equal(epr_vec3_dot(&v, &v, &d), EPR_OK);
        assert_true(fabs(n - sqrt(d)) <= 1e-15 * n);
        assert_int_equal(epr_vec3_normalize(&v, &u), EPR_OK);
        assert_int_equal(epr_vec3_norm(&u, &dn), EPR_OK);
        assert_true(fabs(dn - 1.0) <= 1e-15);
        for (i = 0; i < 3; i++) assert_true(fabs(u.v[i] * n - v.v[i]) <= 1e-15 * n);
    }
}

static void test_apply_point_random(void **state)
{
    tu_rng r;
    int k;
    (void)state;
    tu_seed(&r, 707);
    for (k = 0; k < N_RANDOM; k++) {
        epr_mat3 h;
        epr_vec3 x, y;
        double u, v;
        random_wellcond(&r, &h);
        x.v[0] = tu_uniform(&r, -1000, 1000);
        x.v[1] = tu_uniform(&r, -1000, 1000);
        x.v[2] = 1.0;
        assert_int_equal(epr_mat3_apply(&h, &x, &y), EPR_OK);
        if (fabs(y.v[2]) < 1e-3) continue;  /* near the horizon: not this test */
        assert_int_equal(epr_mat3_apply_point(&h, x.v[0], x.v[1], &u, &v), EPR_OK);
        assert_true(fabs(u - y.v[0] / y.v[2]) <= 1e-12 * (1 + fabs(u)));
        assert_true(fabs(v - y.v[1] / y.v[2]) <= 1e-12 * (1 + fabs(v)));
    }
}

/* ---- singularity is relative to scale ---- */

static void test_singular_relative(void **state)
{
    tu_rng r;
    int k, i;
    (void)state;
    tu_seed(&r, 808);
    for (k = 0; k < 200; k++) {
        epr_mat3 a, s, ai, p, id, sentinel, out;
        double scales[] = {1e-20, 1e-200, 1.0, 1e20, 1e200};
        random_wellcond(&r, &a);
        for (i = 0; i < 5; i++) {
            assert_int_equal(epr_mat3_scale(&a, scales[i], &s), EPR_OK);
            /* A tiny but well-conditioned matrix is NOT singular. */
            assert_int_equal(epr_mat3_inverse(&s, &ai), EPR_OK);
            assert_int_equal(epr_mat3_normalize_det(&s, &out), EPR_OK);
            assert_int_equal(epr_mat3_mul(&s, &ai, &p), EPR_OK);
            epr_mat3_identity(&id);
            assert_true(tu_mat3_maxdiff(&p, &id) <= 1e-13);
        }
        /* Rank 2 (third row = sum of the first two) IS singular, at any scale. */
        for (i = 0; i < 3; i++) a.m[6 + i] = a.m[i] + a.m[3 + i];
        for (i = 0; i < 5; i++) {
            assert_int_equal(epr_mat3_scale(&a, scales[i], &s), EPR_OK);
            memset(&sentinel, 0x42, sizeof sentinel);
            out = sentinel;
            assert_int_equal(epr_mat3_inverse(&s, &out), EPR_ERR_SINGULAR);
            assert_memory_equal(&out, &sentinel, sizeof out);   /* untouched */
            assert_int_equal(epr_mat3_normalize_det(&s, &out), EPR_ERR_SINGULAR);
            assert_memory_equal(&out, &sentinel, sizeof out);
        }
    }
    /* Zero matrix and a rank-1 matrix. */
    {
        epr_mat3 z, o;
        memset(&z, 0, sizeof z);
        assert_int_equal(epr_mat3_inverse(&z, &o), EPR_ERR_SINGULAR);
        assert_int_equal(epr_mat3_normalize_det(&z, &o), EPR_ERR_SINGULAR);
        for (i = 0; i < 9; i++) z.m[i] = (double)((i / 3 + 1) * (i % 3 + 1));
        assert_int_equal(epr_mat3_inverse(&z, &o), EPR_ERR_SINGULAR);
    }
    /* Just either side of the documented threshold |det| <= 1e-12 * the
     * larger Hadamard bound (here sqrt(2), from the rows). */
    {
        epr_mat3 d = {{1, 0, 0, 0, 1, 0, 1, 1, 0}}, o;
        d.m[8] = 0.5e-12;
        assert_int_equal(epr_mat3_inverse(&d, &o), EPR_ERR_SINGULAR);
        d.m[8] = 2e-12;
        assert_int_equal(epr_mat3_inverse(&d, &o), EPR_OK);
        assert_true(fabs(o.m[8] - 0.5e12) <= 1e-3);
    }
    /* A well-conditioned pixel homography K R K^-1 (f = 12000, det 1, entries
     * from 1e-4 to 1e4) is not singular: the test is not max|a|^3-relative. */
    {
        const double f = 12000.0, cx = 2000.0, cy = 1500.0, t = 1.5;
        const double c = cos(t), sn = sin(t);
        epr_mat3 K = {{f, 0, cx, 0, f, cy, 0, 0, 1}};
        epr_mat3 Ki = {{1 / f, 0, -cx / f, 0, 1 / f, -cy / f, 0, 0, 1}};
        epr_mat3 R = {{c, 0, sn, 0, 1, 0, -sn, 0, c}}, M, o, p, id;
        double det;
        assert_int_equal(epr_mat3_mul(&K, &R, &M), EPR_OK);
        assert_int_equal(epr_mat3_mul(&M, &Ki, &M), EPR_OK);
        assert_int_equal(epr_mat3_inverse(&M, &o), EPR_OK);
        assert_int_equal(epr_mat3_mul(&M, &o, &p), EPR_OK);
        epr_mat3_identity(&id);
        assert_true(tu_mat3_maxdiff(&p, &id) <= 1e-9);
        assert_int_equal(epr_mat3_normalize_det(&M, &o), EPR_OK);
        assert_int_equal(epr_mat3_det(&o, &det), EPR_OK);
        assert_true(fabs(det - 1.0) <= 1e-9);
    }
}

/* ---- outputs may alias inputs ---- */

static void test_aliasing(void **state)
{
    tu_rng r;
    epr_mat3 a, b, ref, x;
    epr_vec3 v, w, vref, y;
    double s;
    int i;
    (void)state;
    tu_seed(&r, 909);
    random_gauss(&r, &a);
    random_gauss(&r, &b);
    for (i = 0; i < 3; i++) { v.v[i] = tu_gauss(&r); w.v[i] = tu_gauss(&r); }

    epr_mat3_mul(&a, &b, &ref); x = a;
    assert_int_equal(epr_mat3_mul(&x, &b, &x), EPR_OK);
    assert_memory_equal(&x, &ref, sizeof x);
    x = b;
    assert_int_equal(epr_mat3_mul(&a, &x, &x), EPR_OK);
    assert_memory_equal(&x, &ref, sizeof x);
    epr_mat3_mul(&a, &a, &ref); x = a;
    assert_int_equal(epr_mat3_mul(&x, &x, &x), EPR_OK);
    assert_memory_equal(&x, &ref, sizeof x);

    epr_mat3_transpose(&a, &ref); x = a;
    assert_int_equal(epr_mat3_transpose(&x, &x), EPR_OK);
    assert_memory_equal(&x, &ref, sizeof x);
    epr_mat3_adjugate(&a, &ref); x = a;
    assert_int_equal(epr_mat3_adjugate(&x, &x), EPR_OK);
    assert_memory_equal(&x, &ref, sizeof x);
    assert_int_equal(epr_mat3_inverse(&a, &ref), EPR_OK); x = a;
    assert_int_equal(epr_mat3_inverse(&x, &x), EPR_OK);
    assert_memory_equal(&x, &ref, sizeof x);
    epr_mat3_scale(&a, -2.5, &ref); x = a;
    assert_int_equal(epr_mat3_scale(&x, -2.5, &x), EPR_OK);
    assert_memory_equal(&x, &ref, sizeof x);
    assert_int_equal(epr_mat3_normalize_det(&a, &ref), EPR_OK); x = a;
    assert_int_equal(epr_mat3_normalize_det(&x, &x), EPR_OK);
    assert_memory_equal(&x, &ref, sizeof x);

    epr_mat3_apply(&a, &v, &vref); y = v;
    assert_int_equal(epr_mat3_apply(&a, &y, &y), EPR_OK);
    assert_memory_equal(&y, &vref, sizeof y);
    epr_vec3_cross(&v, &w, &vref); y = v;
    assert_int_equal(epr_vec3_cross(&y, &w, &y), EPR_OK);
    assert_memory_equal(&y, &vref, sizeof y);
    y = w;
    assert_int_equal(epr_vec3_cross(&v, &y, &y), EPR_OK);
    assert_memory_equal(&y, &vref, sizeof y);
    epr_vec3_normalize(&v, &vref); y = v;
    assert_int_equal(epr_vec3_normalize(&y, &y), EPR_OK);
    assert_memory_equal(&y, &vref, sizeof y);
    /* apply_point writing into one of its own outputs' sources is by value */
    s = 0;
    assert_int_equal(epr_mat3_apply_point(&a, 1.0, 2.0, &s, &s), EPR_OK);
}

/* ---- validation: NULL, NaN, Inf, overflow ---- */

static void test_null(void **state)
{
    epr_mat3 a = k_a, o;
    epr_vec3 v = {{1, 2, 3}}, w;
    double d, u;
    (void)state;
    assert_int_equal(epr_mat3_identity(NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_mul(NULL, &a, &o), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_mul(&a, NULL, &o), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_mul(&a, &a, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_transpose(NULL, &o), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_transpose(&a, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_det(NULL, &d), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_det(&a, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_adjugate(NULL, &o), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_adjugate(&a, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_inverse(NULL, &o), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_inverse(&a, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_cross_matrix(NULL, &o), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_cross_matrix(&v, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_apply(NULL, &v, &w), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_apply(&a, NULL, &w), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_apply(&a, &v, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_apply_point(NULL, 1, 2, &d, &u), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_apply_point(&a, 1, 2, NULL, &u), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_apply_point(&a, 1, 2, &d, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_scale(NULL, 2, &o), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_scale(&a, 2, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_normalize_det(NULL, &o), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_normalize_det(&a, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_frobenius(NULL, &d), EPR_ERR_NULL);
    assert_int_equal(epr_mat3_frobenius(&a, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_vec3_dot(NULL, &v, &d), EPR_ERR_NULL);
    assert_int_equal(epr_vec3_dot(&v, NULL, &d), EPR_ERR_NULL);
    assert_int_equal(epr_vec3_dot(&v, &v, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_vec3_cross(NULL, &v, &w), EPR_ERR_NULL);
    assert_int_equal(epr_vec3_cross(&v, NULL, &w), EPR_ERR_NULL);
    assert_int_equal(epr_vec3_cross(&v, &v, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_vec3_norm(NULL, &d), EPR_ERR_NULL);
    assert_int_equal(epr_vec3_norm(&v, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_vec3_normalize(NULL, &w), EPR_ERR_NULL);
    assert_int_equal(epr_vec3_normalize(&v, NULL), EPR_ERR_NULL);
}

/* Every function, with a NaN or an Inf placed in each input slot in turn:
 * EPR_ERR_NOT_FINITE and the output untouched. */
static void check_not_finite(double bad)
{
    epr_mat3 good = k_a, a, o, sent;
    epr_vec3 gv = {{1, 2, 3}}, v, w, sv;
    double d, u, sd = 777.0;
    int i;
    memset(&sent, 0x33, sizeof sent);
    memset(&sv, 0x33, sizeof sv);
    for (i = 0; i < 9; i++) {
        a = good;
        a.m[i] = bad;
        o = sent;
#define EXPECT_NF_M(call) do { o = sent; assert_int_equal((call), EPR_ERR_NOT_FINITE); \
                               assert_memory_equal(&o, &sent, sizeof o); } while (0)
#define EXPECT_NF_V(call) do { w = sv; assert_int_equal((call), EPR_ERR_NOT_FINITE); \
                               assert_memory_equal(&w, &sv, sizeof w); } while (0)
#define EXPECT_NF_D(call) do { d = sd; assert_int_equal((call), EPR_ERR_NOT_FINITE); \
                               assert_true(d == sd); } while (0)
        EXPECT_NF_M(epr_mat3_mul(&a, &good, &o));
        EXPECT_NF_M(epr_mat3_mul(&good, &a, &o));
        EXPECT_NF_M(epr_mat3_transpose(&a, &o));
        EXPECT_NF_D(epr_mat3_det(&a, &d));
        EXPECT_NF_M(epr_mat3_adjugate(&a, &o));
        EXPECT_NF_M(epr_mat3_inverse(&a, &o));
        EXPECT_NF_V(epr_mat3_apply(&a, &gv, &w));
        d = sd; u = sd;
        assert_int_equal(epr_mat3_apply_point(&a, 1, 2, &d, &u), EPR_ERR_NOT_FINITE);
        assert_true(d == sd && u == sd);
        EXPECT_NF_M(epr_mat3_scale(&a, 2.0, &o));
        EXPECT_NF_M(epr_mat3_normalize_det(&a, &o));
        EXPECT_NF_D(epr_mat3_frobenius(&a, &d));
    }
    d = sd; u = sd;
    assert_int_equal(epr_mat3_apply_point(&good, bad, 2, &d, &u), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_mat3_apply_point(&good, 1, bad, &d, &u), EPR_ERR_NOT_FINITE);
    assert_true(d == sd && u == sd);
    EXPECT_NF_M(epr_mat3_scale(&good, bad, &o));
    for (i = 0; i < 3; i++) {
        v = gv;
        v.v[i] = bad;
        EXPECT_NF_M(epr_mat3_cross_matrix(&v, &o));
        EXPECT_NF_V(epr_mat3_apply(&good, &v, &w));
        EXPECT_NF_D(epr_vec3_dot(&v, &gv, &d));
        EXPECT_NF_D(epr_vec3_dot(&gv, &v, &d));
        EXPECT_NF_V(epr_vec3_cross(&v, &gv, &w));
        EXPECT_NF_V(epr_vec3_cross(&gv, &v, &w));
        EXPECT_NF_D(epr_vec3_norm(&v, &d));
        EXPECT_NF_V(epr_vec3_normalize(&v, &w));
    }
}

static void test_not_finite(void **state)
{
    (void)state;
    check_not_finite(NAN);
    check_not_finite(INFINITY);
    check_not_finite(-INFINITY);
}

static void test_overflow_reported(void **state)
{
    epr_mat3 a, o, sent;
    epr_vec3 v = {{1e200, 1e200, 1e200}}, w;
    double d;
    int i;
    (void)state;
    for (i = 0; i < 9; i++) a.m[i] = 1e200 * (i + 1);
    memset(&sent, 0x21, sizeof sent);
    o = sent;
    assert_int_equal(epr_mat3_mul(&a, &a, &o), EPR_ERR_NOT_FINITE);
    assert_memory_equal(&o, &sent, sizeof o);
    assert_int_equal(epr_mat3_det(&a, &d), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_mat3_adjugate(&a, &o), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_mat3_scale(&a, 1e200, &o), EPR_ERR_NOT_FINITE);
    assert_memory_equal(&o, &sent, sizeof o);
    assert_int_equal(epr_vec3_dot(&v, &v, &d), EPR_ERR_NOT_FINITE);
    /* Intermediate overflow (Inf - Inf) is caught too, not returned as NaN. */
    assert_int_equal(epr_vec3_cross(&v, &v, &w), EPR_ERR_NOT_FINITE);
    {
        epr_vec3 p = {{1e200, 0, 0}}, q = {{0, 1e200, 0}};
        assert_int_equal(epr_vec3_cross(&p, &q, &w), EPR_ERR_NOT_FINITE);
    }
    /* The norm of a finite vector overflows only if |v| > DBL_MAX. */
    v.v[0] = v.v[1] = v.v[2] = 1.5e308;
    assert_int_equal(epr_vec3_norm(&v, &d), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_vec3_normalize(&v, &w), EPR_OK);
    assert_true(fabs(w.v[0] - 1.0 / sqrt(3.0)) <= 1e-15);
}

/* The relative singularity test must not be fooled by underflow: with
 * entries of 1e-170 both det (1e-340) and the Hadamard bound underflow to 0
 * in a direct evaluation, yet the matrix is regular (each row and column
 * has one entry) and its inverse finite. */
static void test_singular_underflow(void **state)
{
    epr_mat3 d = {{1, 0, 0, 0, 1e-170, 0, 0, 0, 1e-170}}, o, p, n;
    epr_mat3 m = {{1, 0, 0, 1e-170, 1e-170, 3e-170, 2e-170, 1e-170, 1e-170}};
    double det;
    (void)state;
    assert_int_equal(epr_mat3_inverse(&d, &o), EPR_OK);
    assert_true(o.m[0] == 1.0 && fabs(o.m[4] - 1e170) <= 1e155 && fabs(o.m[8] - 1e170) <= 1e155);
    assert_true(o.m[1] == 0 && o.m[2] == 0 && o.m[3] == 0 && o.m[5] == 0 && o.m[6] == 0 && o.m[7] == 0);
    /* normalize_det: det(d) = 1e-340, cbrt = 1e-113.33; the result has det 1. */
    assert_int_equal(epr_mat3_normalize_det(&d, &n), EPR_OK);
    assert_true(fabs(n.m[0] * n.m[4] * n.m[8] - 1.0) <= 1e-14);
    assert_true(fabs(n.m[4] / n.m[0] - 1e-170) <= 1e-184);
    /* A non-diagonal one (det = 1 * (1e-340 - 3e-340) = -2e-340; rows and
     * columns each of one scale, so regular): m m^-1 = I (entries of m^-1
     * reach 1.5e170, the products are O(1)). */
    assert_int_equal(epr_mat3_inverse(&m, &o), EPR_OK);
    assert_int_equal(epr_mat3_mul(&m, &o, &p), EPR_OK);
    {
        epr_mat3 id;
        epr_mat3_identity(&id);
        assert_true(tu_mat3_maxdiff(&p, &id) <= 1e-14);
    }
    assert_int_equal(epr_mat3_normalize_det(&m, &n), EPR_OK);
    assert_int_equal(epr_mat3_det(&n, &det), EPR_OK);
    assert_true(fabs(det - 1.0) <= 1e-13);
    /* Still singular when it is: rank 2 at that scale. */
    m.m[6] = 1e-170;     /* rows 2 and 3 equal */
    m.m[7] = 1e-170;
    m.m[8] = 3e-170;
    assert_int_equal(epr_mat3_inverse(&m, &o), EPR_ERR_SINGULAR);
    assert_int_equal(epr_mat3_normalize_det(&m, &o), EPR_ERR_SINGULAR);
    /* And an inverse that overflows is reported, not returned. */
    {
        epr_mat3 t = {{1, 0, 0, 0, 1e-310, 0, 0, 0, 1}};
        assert_int_equal(epr_mat3_inverse(&t, &o), EPR_ERR_NOT_FINITE);
    }
}

static void test_kat(void **state)
{
    (void)state;
    assert_int_equal(kat_mat3_in_unit_test(stderr), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identity),
        cmocka_unit_test(test_mul_hand),
        cmocka_unit_test(test_transpose_hand),
        cmocka_unit_test(test_det_adj_inverse_hand),
        cmocka_unit_test(test_cross_matrix_hand),
        cmocka_unit_test(test_apply_hand),
        cmocka_unit_test(test_scale_normalize_det_hand),
        cmocka_unit_test(test_frobenius_vec_hand),
        cmocka_unit_test(test_inverse_random),
        cmocka_unit_test(test_det_multiplicative_random),
        cmocka_unit_test(test_adjugate_random),
        cmocka_unit_test(test_cross_random),
        cmocka_unit_test(test_normalize_det_random),
        cmocka_unit_test(test_vec_random),
        cmocka_unit_test(test_apply_point_random),
        cmocka_unit_test(test_singular_relative),
        cmocka_unit_test(test_aliasing),
        cmocka_unit_test(test_null),
        cmocka_unit_test(test_not_finite),
        cmocka_unit_test(test_overflow_reported),
        cmocka_unit_test(test_singular_underflow),
        cmocka_unit_test(test_kat),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
