/* epr_features_ambiguity_verdict (features.h): known answers on
 * synthetic scenes (a lattice on a plane matched right or a period off
 * beside a right background; a pattern's plane that bends the others' F),
 * seeded scenes, every status. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <math.h>
#include <cmocka.h>

#include "epirect/features.h"
#include "testutil.h"

#define NMAX 256

/* A stereo scene: left camera K [I | 0], right K [R | t]; features a, b
 * (pairs i <-> i), matches m. */
typedef struct scene {
    double K[9], R[9], t[3];
    epr_feature a[NMAX], b[NMAX];
    epr_match m[NMAX];
    epr_features_pair p[NMAX];
    size_t n;
} scene;

static uint8_t g_work[NMAX * 80 + 64 * NMAX + 8192];

static void project(const scene *s, const double *X, int right, double *u)
{
    double Y[3], z;
    int i;
    for (i = 0; i < 3; i++)
        Y[i] = right ? s->R[3 * i] * X[0] + s->R[3 * i + 1] * X[1] + s->R[3 * i + 2] * X[2] + s->t[i] : X[i];
    z = Y[2];
    u[0] = s->K[0] * Y[0] / z + s->K[2];
    u[1] = s->K[4] * Y[1] / z + s->K[5];
}

static void scene_init(scene *s, double ry)
{
    memset(s, 0, sizeof *s);
    s->K[0] = s->K[4] = 500.0;
    s->K[2] = 320.0;
    s->K[5] = 240.0;
    s->K[8] = 1.0;
    s->R[0] = s->R[8] = cos(ry);
    s->R[2] = sin(ry);
    s->R[6] = -sin(ry);
    s->R[4] = 1.0;
    s->t[0] = -1.0;
    s->t[1] = 0.05;
    s->t[2] = 0.02;
}

/* Match n of left point x0 and right point x1; descriptor: random (rng)
 * or all bytes d (a look-alike class) on both sides. */
static void add(scene *s, const double *x0, const double *x1, tu_rng *r, int d)
{
    size_t i = s->n++, k;
    assert_true(i < NMAX);
    s->a[i].x = (float)x0[0];
    s->a[i].y = (float)x0[1];
    s->b[i].x = (float)x1[0];
    s->b[i].y = (float)x1[1];
    s->a[i].score = s->b[i].score = 1;
    for (k = 0; k < EPR_FEATURES_DESC_BYTES; k++)
        s->a[i].desc[k] = s->b[i].desc[k] = (uint8_t)(d >= 0 ? d : (int)(tu_next(r) & 0xff));
    s->m[i].x0 = s->a[i].x;
    s->m[i].y0 = s->a[i].y;
    s->m[i].x1 = s->b[i].x;
    s->m[i].y1 = s->b[i].y;
    s->p[i].a = s->p[i].b = (uint32_t)i;
}

/* k general points (depth 4..12) matched right. */
static void add_background(scene *s, tu_rng *r, size_t k)
{
    size_t i;
    for (i = 0; i < k; i++) {
        double X[3], u0[2], u1[2];
        X[2] = tu_uniform(r, 4.0, 12.0);
        X[0] = tu_uniform(r, -0.6, 0.6) * X[2];
        X[1] = tu_uniform(r, -0.45, 0.45) * X[2];
        project(s, X, 0, u0);
        project(s, X, 1, u1);
        add(s, u0, u1, r, -1);
    }
}

/* A cols x rows lattice on the plane Z = 6 (0.5 apart, about 42 px),
 * corner (i, j) matched to corner (i, j + shift) (0: right), all alike. */
static void add_lattice(scene *s, tu_rng *r, int cols, int rows, int shift)
{
    int i, j;
    for (j = 0; j < rows; j++)
        for (i = 0; i < cols; i++) {
            double X0[3] = {-1.5 + 0.5 * i, -1.2 + 0.5 * j, 6.0}, X1[3] = {X0[0], X0[1] + 0.5 * shift, 6.0};
            double u0[2], u1[2];
            project(s, X0, 0, u0);
            project(s, X1, 1, u1);
            add(s, u0, u1, r, 0xA5);
        }
}

/* F of the scene's matches 0..k-1 (exact: the 8-point on general points). */
static void scene_F(const scene *s, size_t k, epr_mat3 *F)
{
    assert_int_equal(epr_fundamental_8point(s->m, k, F), EPR_OK);
}

static epr_status verdict(const scene *s, const epr_mat3 *F, const epr_features_ambiguity_verdict_config *c,
                          epr_features_ambiguity_verdict_info *info)
{
    size_t wb = 0;
    assert_int_equal(epr_features_ambiguity_verdict_workspace_size(s->n, s->n, &wb), EPR_OK);
    assert_true(wb + 3 <= sizeof g_work);
    /* an odd address: the workspace may have any alignment */
    return epr_features_ambiguity_verdict(F, s->a, s->n, s->b, s->n, s->m, s->p, s->n, c, g_work + 3, wb, info);
}

/* A band over the whole image: the descriptors alone decide the flags. */
static void wide_config(epr_features_ambiguity_verdict_config *c)
{
    assert_int_equal(epr_features_ambiguity_verdict_config_default(c), EPR_OK);
    c->ambiguity.band = 1e4;
}

/* A lattice matched right beside a right background: OK; matched a row
 * off (42 px across the epipolar lines): the background's F keeps none,
 * PLANAR. The same with the defaults (the band of the true F: each
 * corner's row neighbours are its look-alikes). */
static void test_verdict_lattice(void **state)
{
    static scene s;
    epr_features_ambiguity_verdict_config c;
    epr_features_ambiguity_verdict_info in;
    epr_mat3 F;
    tu_rng r;
    int shift, wide;
    (void)state;
    for (wide = 0; wide < 2; wide++)
        for (shift = 0; shift < 2; shift++) {
            tu_seed(&r, 7);
            scene_init(&s, 0.03);
            add_background(&s, &r, 40);
            scene_F(&s, 40, &F);
            add_lattice(&s, &r, 7, 5, shift);
            wide_config(&c);
            if (!wide)
                assert_int_equal(epr_features_ambiguity_verdict_config_default(&c), EPR_OK);
            assert_int_equal(verdict(&s, &F, &c, &in), shift ? EPR_ERR_PLANAR : EPR_OK);
            /* the band of the true F: the first row's own row has no corner */
            assert_int_equal(in.ambiguous, wide || !shift ? 35 : 28);
            assert_int_equal(in.kept, shift ? 0 : 35);
            assert_int_equal(in.on_pattern, 0);
        }
}

/* Fewer ambiguous matches than min_ambiguous: no verdict, OK. */
static void test_verdict_min_ambiguous(void **state)
{
    static scene s;
    epr_features_ambiguity_verdict_config c;
    epr_features_ambiguity_verdict_info in;
    epr_mat3 F;
    tu_rng r;
    (void)state;
    tu_seed(&r, 8);
    scene_init(&s, 0.03);
    add_background(&s, &r, 40);
    scene_F(&s, 40, &F);
    add_lattice(&s, &r, 7, 1, 1);   /* 7 alike, matched off */
    wide_config(&c);
    assert_int_equal(verdict(&s, &F, &c, &in), EPR_OK);
    assert_int_equal(in.ambiguous, 7);
    assert_int_equal(in.kept, 0);
    c.min_ambiguous = 7;
    assert_int_equal(verdict(&s, &F, &c, &in), EPR_ERR_PLANAR);
}

/* H1 = K (R + t n^T / d) K^-1: the homography of the plane n^T X = d. */
static void plane_H(const scene *s, const double *nv, double d, double *H)
{
    double f = s->K[0], cx = s->K[2], cy = s->K[5], Ki[9] = {1 / f, 0, -cx / f, 0, 1 / f, -cy / f, 0, 0, 1};
    double M[9], T[9];
    int i, j, k;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            M[3 * i + j] = s->R[3 * i + j] + s->t[i] * nv[j] / d;
    for (i = 0; i < 9; i++)
        T[i] = H[i] = 0.0;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            for (k = 0; k < 3; k++)
                T[3 * i + j] += s->K[3 * i + k] * M[3 * k + j];
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            for (k = 0; k < 3; k++)
                H[3 * i + j] += T[3 * i + k] * Ki[3 * k + j];
}

static void apply_H(const double *H, const double *x, double *u)
{
    double w = H[6] * x[0] + H[7] * x[1] + H[8];
    u[0] = (H[0] * x[0] + H[1] * x[1] + H[2]) / w;
    u[1] = (H[3] * x[0] + H[4] * x[1] + H[5]) / w;
}

/* A cols x rows lattice beside a 40-point background, every 'every'-th
 * corner a row off (the right point of the corner below); *F the
 * background's. */
static void part_off_scene(scene *s, tu_rng *r, int cols, int rows, size_t every, epr_mat3 *F)
{
    size_t i, k = 40;
    scene_init(s, 0.03);
    add_background(s, r, k);
    scene_F(s, k, F);
    add_lattice(s, r, cols, rows, 0);
    for (i = k; i < s->n; i += every) {
        double X[3] = {-1.5 + 0.5 * (double)((i - k) % (size_t)cols),
                       -1.2 + 0.5 * (double)((i - k) / (size_t)cols) + 0.5, 6.0}, u[2];
        project(s, X, 1, u);
        s->b[i].x = (float)u[0];
        s->b[i].y = (float)u[1];
        s->m[i].x1 = s->b[i].x;
        s->m[i].y1 = s->b[i].y;
    }
}

/* Part of a lattice a row off (chessboard 144: the others' F keeps 46 of
 * 55 ambiguous ones, the 9 it leaves a period off and bending the
 * written F): 35 alike, every third off; the background's F keeps 23,
 * more than half, and leaves 12, at least min_ambiguous and an eighth:
 * PLANAR; with min_ambiguous 13, OK. 80 alike, every ninth off: 9 left,
 * under an eighth, OK (a right F leaves some to noise). */
static void test_verdict_part_off(void **state)
{
    static scene s;
    epr_features_ambiguity_verdict_config c;
    epr_features_ambiguity_verdict_info in;
    epr_mat3 F;
    tu_rng r;
    (void)state;
    tu_seed(&r, 9);
    part_off_scene(&s, &r, 7, 5, 3, &F);
    wide_config(&c);
    assert_int_equal(verdict(&s, &F, &c, &in), EPR_ERR_PLANAR);
    assert_int_equal(in.ambiguous, 35);
    assert_int_equal(in.kept, 23);
    c.min_ambiguous = 13;
    assert_int_equal(verdict(&s, &F, &c, &in), EPR_OK);
    assert_int_equal(in.kept, 23);
    tu_seed(&r, 9);
    part_off_scene(&s, &r, 10, 8, 9, &F);
    wide_config(&c);
    assert_int_equal(verdict(&s, &F, &c, &in), EPR_OK);
    assert_int_equal(in.ambiguous, 80);
    assert_int_equal(in.kept, 71);
}

/* The pattern's plane (cf. chessboard 91 in tools/bench/MATCHER.md): a
 * wall P1 (k_wall matches), a thin right background (k_bg), and a lattice
 * (48 corners) whose right points are those of a plane P2 compatible with
 * the wall under a wrong epipole e: H2 = H1 + e (0, 0, 0.05), so that the
 * wall and the lattice fit one wrong F exactly. 32 lattice matches are
 * alike (ambiguous), 16 not (their look-alikes missed). The others (wall,
 * background, the 16) give the wrong F, which keeps the 32: the first
 * check passes. Without the 16 (on P2, off P1) the rest gives the true F,
 * which keeps none: PLANAR. */
static void pattern_scene(scene *s, tu_rng *r, size_t k_wall, size_t k_bg, epr_mat3 *F)
{
    static const double nv[3] = {-0.2, 0.0, 1.0}, e[3] = {2000.0, 2500.0, 1.0};
    double H1[9], H2[9];
    size_t i;
    int j;
    assert_true(k_bg >= 8);
    scene_init(s, 0.03);
    add_background(s, r, k_bg);
    scene_F(s, k_bg, F);
    plane_H(s, nv, 10.0, H1);
    for (j = 0; j < 9; j++)
        H2[j] = H1[j] + e[j / 3] * (j % 3 == 2 ? 0.05 * H1[8] : 0.0);
    for (i = 0; i < k_wall; i++) {
        double X[3], u0[2], u1[2];
        X[0] = tu_uniform(r, -5.0, 5.0);
        X[1] = tu_uniform(r, -3.5, 3.5);
        X[2] = 10.0 + 0.2 * X[0];
        project(s, X, 0, u0);
        apply_H(H1, u0, u1);
        add(s, u0, u1, r, -1);
    }
    for (j = 0; j < 48; j++) {
        double X[3] = {-1.75 + 0.5 * (j % 8), -1.25 + 0.5 * (j / 8), 6.0}, u0[2], u1[2];
        project(s, X, 0, u0);
        apply_H(H2, u0, u1);
        add(s, u0, u1, r, j % 3 == 0 ? -1 : 0xA5);
    }
}

static void test_verdict_pattern_plane(void **state)
{
    static scene s;
    epr_features_ambiguity_verdict_config c;
    epr_features_ambiguity_verdict_info in;
    epr_mat3 F;
    tu_rng r;
    (void)state;
    tu_seed(&r, 11);
    pattern_scene(&s, &r, 100, 10, &F);
    wide_config(&c);
    assert_int_equal(verdict(&s, &F, &c, &in), EPR_ERR_PLANAR);
    assert_int_equal(in.ambiguous, 32);
    assert_int_equal(in.kept, 32);
    assert_int_equal(in.on_pattern, 16);
    assert_int_equal(in.kept_rest, 0);
}

/* Seeded scenes: a random small motion, a background of 30..60 points and
 * a lattice, matched right (OK, every lattice match kept) and a row off
 * (PLANAR); the pattern's plane with a wall of 80..120: PLANAR, or OK
 * when the rest has no F of its own (a background point near the wall
 * leaves too few off it), on at most 2 of the 12. */
static void test_verdict_random(void **state)
{
    static scene s;
    epr_features_ambiguity_verdict_config c;
    epr_features_ambiguity_verdict_info in;
    epr_mat3 F;
    tu_rng r;
    uint64_t seed;
    int planar = 0;
    (void)state;
    wide_config(&c);
    for (seed = 1; seed <= 12; seed++) {
        int shift;
        for (shift = 0; shift < 2; shift++) {
            double ry;
            size_t k;
            tu_seed(&r, 100 + seed);
            ry = tu_uniform(&r, -0.05, 0.05);
            k = 30 + (size_t)(tu_next(&r) % 31);
            scene_init(&s, ry);
            s.t[1] = tu_uniform(&r, -0.1, 0.1);
            add_background(&s, &r, k);
            scene_F(&s, k, &F);
            add_lattice(&s, &r, 6 + (int)(seed % 3), 4 + (int)(seed % 2), shift);
            assert_int_equal(verdict(&s, &F, &c, &in), shift ? EPR_ERR_PLANAR : EPR_OK);
            assert_int_equal(in.ambiguous, s.n - k);
            if (!shift)
                assert_int_equal(in.kept, s.n - k);
        }
        tu_seed(&r, 200 + seed);
        pattern_scene(&s, &r, 80 + (size_t)(tu_next(&r) % 41), 12, &F);
        {   /* the rest (background and wall, in order): PLANAR when it has an F */
            static unsigned char mk[NMAX];
            epr_fundamental_result fr;
            epr_status rs = epr_fundamental_ransac(s.m, s.n - 48, NULL, mk, &fr);
            assert_int_equal(verdict(&s, &F, &c, &in), EPR_FAILED(rs) ? EPR_OK : EPR_ERR_PLANAR);
            assert_int_equal(in.on_pattern, 16);
            planar += !EPR_FAILED(rs);
        }
    }
    assert_true(planar >= 10);
}

/* Every status of the verdict, its size query and its defaults; info is
 * zero on an input error. */
static void test_verdict_status(void **state)
{
    static scene s;
    epr_features_ambiguity_verdict_config c, d;
    epr_features_ambiguity_verdict_info in;
    epr_mat3 F, Z;
    size_t wb = 0, ab = 0;
    tu_rng r;
    (void)state;
    tu_seed(&r, 5);
    scene_init(&s, 0.03);
    add_background(&s, &r, 20);
    scene_F(&s, 20, &F);
    add_lattice(&s, &r, 4, 3, 1);
    memset(&Z, 0, sizeof Z);
    assert_int_equal(epr_features_ambiguity_verdict_config_default(NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_ambiguity_verdict_config_default(&d), EPR_OK);
    assert_int_equal(d.min_ambiguous, 8);
    assert_true(d.plane_px == 3.0 && d.plane_confidence == 0.999);
    assert_int_equal(d.plane_tries, 500);
    assert_int_equal(d.plane_seed, 1);
    assert_true(d.ambiguity.band == 10.0);
    assert_int_equal(epr_features_ambiguity_verdict_workspace_size(1, 1, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_ambiguity_verdict_workspace_size(EPR_FEATURES_MAX_FEATURES + 1, 1, &wb),
                     EPR_ERR_SIZE);
    assert_int_equal(epr_features_ambiguity_verdict_workspace_size(1, EPR_FEATURES_MAX_FEATURES + 1, &wb),
                     EPR_ERR_SIZE);
    assert_int_equal(epr_features_ambiguity_workspace_size(s.n, &ab), EPR_OK);
    assert_int_equal(epr_features_ambiguity_verdict_workspace_size(s.n, s.n, &wb), EPR_OK);
    assert_int_equal(wb, 66 * s.n + 7 + ab);
#define V(F_, a_, na_, b_, m_, p_, n_, c_, w_, wb_) \
    epr_features_ambiguity_verdict(F_, a_, na_, b_, s.n, m_, p_, n_, c_, w_, wb_, &in)
#define EXPECT(st, call) do { memset(&in, 0x5a, sizeof in); assert_int_equal(call, st); \
        if (st != EPR_OK && st != EPR_ERR_PLANAR) assert_true(in.ambiguous == 0 && in.kept == 0 && \
            in.on_pattern == 0 && in.kept_rest == 0); } while (0)
    EXPECT(EPR_ERR_PLANAR, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, NULL, g_work, wb));
    assert_int_equal(in.ambiguous, 8);   /* the first row's own row has no corner */
    assert_int_equal(epr_features_ambiguity_verdict(&F, s.a, s.n, s.b, s.n, s.m, s.p, s.n, NULL, g_work, wb,
                                                    NULL), EPR_ERR_PLANAR);
    EXPECT(EPR_OK, V(&F, s.a, s.n, s.b, s.m, s.p, 20, NULL, g_work, wb));   /* the background only */
    EXPECT(EPR_OK, V(&F, s.a, s.n, s.b, s.m, s.p, 0, NULL, g_work, wb));
    EXPECT(EPR_ERR_NULL, V(NULL, s.a, s.n, s.b, s.m, s.p, s.n, NULL, g_work, wb));
    EXPECT(EPR_ERR_NULL, V(&F, NULL, s.n, s.b, s.m, s.p, s.n, NULL, g_work, wb));
    EXPECT(EPR_ERR_NULL, V(&F, s.a, s.n, NULL, s.m, s.p, s.n, NULL, g_work, wb));
    EXPECT(EPR_ERR_NULL, V(&F, s.a, s.n, s.b, NULL, s.p, s.n, NULL, g_work, wb));
    EXPECT(EPR_ERR_NULL, V(&F, s.a, s.n, s.b, s.m, NULL, s.n, NULL, g_work, wb));
    EXPECT(EPR_ERR_NULL, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, NULL, NULL, wb));
    EXPECT(EPR_ERR_WORKSPACE, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, NULL, g_work, wb - 1));
    EXPECT(EPR_ERR_RANK, V(&Z, s.a, s.n, s.b, s.m, s.p, s.n, NULL, g_work, wb));
    EXPECT(EPR_ERR_SIZE, V(&F, s.a, EPR_FEATURES_MAX_FEATURES + 1, s.b, s.m, s.p, s.n, NULL, g_work, wb));
    EXPECT(EPR_ERR_SIZE, V(&F, s.a, s.n, s.b, s.m, s.p, EPR_FEATURES_MAX_FEATURES + 1, NULL, g_work, wb));
    F.m[4] = NAN;
    EXPECT(EPR_ERR_NOT_FINITE, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, NULL, g_work, wb));
    scene_F(&s, 20, &F);
    s.a[3].y = (float)INFINITY;
    EXPECT(EPR_ERR_NOT_FINITE, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, NULL, g_work, wb));
    s.a[3].y = (float)s.m[3].y0;
    s.m[25].x1 = NAN;
    EXPECT(EPR_ERR_NOT_FINITE, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, NULL, g_work, wb));
    s.m[25].x1 = s.b[25].x;
    s.p[7].b = (uint32_t)s.n;
    EXPECT(EPR_ERR_ARG, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, NULL, g_work, wb));
    s.p[7].b = 7;
    EXPECT(EPR_ERR_PLANAR, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &d, g_work, wb));
    c = d; c.plane_px = NAN;
    EXPECT(EPR_ERR_NOT_FINITE, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.plane_confidence = INFINITY;
    EXPECT(EPR_ERR_NOT_FINITE, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.ambiguity.band = NAN;
    EXPECT(EPR_ERR_NOT_FINITE, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.ambiguity.ratio = 1.5;
    EXPECT(EPR_ERR_ARG, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.min_ambiguous = 0;
    EXPECT(EPR_ERR_ARG, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.min_ambiguous = EPR_FEATURES_MAX_FEATURES + 1;
    EXPECT(EPR_ERR_ARG, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.plane_px = 0.0;
    EXPECT(EPR_ERR_ARG, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.plane_px = 1e151;
    EXPECT(EPR_ERR_ARG, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.plane_tries = 0;
    EXPECT(EPR_ERR_ARG, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.plane_tries = 100001;
    EXPECT(EPR_ERR_ARG, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.plane_confidence = 0.0;
    EXPECT(EPR_ERR_ARG, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.plane_confidence = 1.0;
    EXPECT(EPR_ERR_ARG, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
    c = d; c.min_ambiguous = 9;   /* 8 ambiguous: no verdict */
    EXPECT(EPR_OK, V(&F, s.a, s.n, s.b, s.m, s.p, s.n, &c, g_work, wb));
#undef V
#undef EXPECT
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_verdict_lattice),
        cmocka_unit_test(test_verdict_min_ambiguous),
        cmocka_unit_test(test_verdict_part_off),
        cmocka_unit_test(test_verdict_pattern_plane),
        cmocka_unit_test(test_verdict_random),
        cmocka_unit_test(test_verdict_status),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
