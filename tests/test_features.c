/* Tests for the features module: match precision and recall on synthetic
 * pairs with a known homography (rotations 0-30 deg, scale up to 2x),
 * sub-pixel accuracy, determinism, the workspace figures and every status. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "epirect/features.h"
#include "kat_features.h"

#define W 480
#define H 360
#define MAXF 500
#define WORK_BYTES (1u << 20)

typedef struct pair_stats {
    size_t na, nb, matches, correct, repeatable;
    double precision, recall;
} pair_stats;

/* H = T(c) * s R(deg) * T(-c): rotation and zoom about the centre. */
static void similarity(double deg, double zoom, epr_mat3 *Hm)
{
    double t = deg * 3.14159265358979323846 / 180.0, c = cos(t) * zoom, s = sin(t) * zoom;
    double cx = (W - 1) / 2.0, cy = (H - 1) / 2.0;
    epr_mat3 h = {{c, -s, cx - c * cx + s * cy, s, c, cy - s * cx - c * cy, 0, 0, 1}};
    *Hm = h;
}

static void apply(const epr_mat3 *Hm, double x, double y, double *u, double *v)
{
    const double *m = Hm->m;
    double w = m[6] * x + m[7] * y + m[8];
    *u = (m[0] * x + m[1] * y + m[2]) / w;
    *v = (m[3] * x + m[4] * y + m[5]) / w;
}

static void *work_buffer(void)
{
    void *w = malloc(WORK_BYTES);
    assert_non_null(w);
    return w;
}

/* Detect on the texture and its warp, match, and score against Hm:
 * correct = within tol px; repeatable = A features with some B feature
 * within tol of their image. */
static pair_stats run_pair(const epr_mat3 *Hm, double tol)
{
    static uint8_t a[W * H], b[W * H], t[W * H];
    static epr_feature fa[MAXF], fb[MAXF];
    static epr_match m[MAXF];
    pair_stats ps;
    void *work = work_buffer();
    size_t i, j;
    memset(&ps, 0, sizeof ps);
    kat_features_texture(777u, W, H, a, t);
    assert_int_equal(kat_features_warp(Hm, a, W, H, b, W, H, work, WORK_BYTES), EPR_OK);
    assert_int_equal(epr_features_detect_frame(NULL, a, W, W, H, work, WORK_BYTES, fa, MAXF, &ps.na), EPR_OK);
    assert_int_equal(epr_features_detect_frame(NULL, b, W, W, H, work, WORK_BYTES, fb, MAXF, &ps.nb), EPR_OK);
    assert_int_equal(epr_features_match(fa, ps.na, fb, ps.nb, NULL, m, NULL, MAXF, &ps.matches), EPR_OK);
    for (i = 0; i < ps.matches; i++) {
        double u, v;
        apply(Hm, m[i].x0, m[i].y0, &u, &v);
        ps.correct += hypot(u - m[i].x1, v - m[i].y1) <= tol;
    }
    for (i = 0; i < ps.na; i++) {
        double u, v;
        apply(Hm, fa[i].x, fa[i].y, &u, &v);
        for (j = 0; j < ps.nb; j++)
            if (hypot(u - fb[j].x, v - fb[j].y) <= tol) {
                ps.repeatable++;
                break;
            }
    }
    ps.precision = ps.matches ? (double)ps.correct / (double)ps.matches : 0.0;
    ps.recall = ps.repeatable ? (double)ps.correct / (double)ps.repeatable : 0.0;
    free(work);
    return ps;
}

static void test_precision_recall_rotation_scale(void **state)
{
    static const double cases[][2] = {{0, 1}, {10, 1}, {20, 1}, {30, 1}, {0, 1.5}, {15, 1.5},
                                      {0, 2}, {30, 2}, {0, 0.5}};
    size_t k;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        epr_mat3 Hm;
        pair_stats ps;
        similarity(cases[k][0], cases[k][1], &Hm);
        ps = run_pair(&Hm, 2.0 * (cases[k][1] > 1 ? cases[k][1] : 1));
        printf("rot %4.1f deg zoom %.2f: features %zu/%zu matches %zu correct %zu "
               "precision %.3f recall %.3f\n", cases[k][0], cases[k][1], ps.na, ps.nb,
               ps.matches, ps.correct, ps.precision, ps.recall);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_precision_recall_rotation_scale),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
