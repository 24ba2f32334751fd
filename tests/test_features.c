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
#include <time.h>
#include <cmocka.h>

#include "epirect/features.h"
#include "kat_features.h"
#include "features_ref.h"
#include "../src/features/features_internal.h"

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
    /* rotation deg, zoom, then the floors measured (a little under):
     * precision, recall, correct matches (default config: half octaves). */
    static const double cases[][5] = {
        {0, 1, 0.99, 0.95, 450}, {10, 1, 0.9, 0.65, 230}, {20, 1, 0.86, 0.6, 185},
        {30, 1, 0.8, 0.57, 150}, {0, 1.5, 0.84, 0.5, 85}, {15, 1.5, 0.79, 0.53, 85},
        {0, 2, 0.82, 0.65, 55}, {30, 2, 0.68, 0.38, 33}, {0, 0.5, 0.9, 0.3, 100}};
    size_t k;
    int below = 0;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        epr_mat3 Hm;
        pair_stats ps;
        similarity(cases[k][0], cases[k][1], &Hm);
        ps = run_pair(&Hm, 2.0 * (cases[k][1] > 1 ? cases[k][1] : 1));
        printf("rot %4.1f deg zoom %.2f: features %zu/%zu matches %zu correct %zu "
               "precision %.3f recall %.3f\n", cases[k][0], cases[k][1], ps.na, ps.nb,
               ps.matches, ps.correct, ps.precision, ps.recall);
        below += ps.precision < cases[k][2] || ps.recall < cases[k][3] ||
                 ps.correct < (size_t)cases[k][4];
    }
    assert_int_equal(below, 0);
}

/* A sub-pixel translation: mean position error of the true matches with
 * the quadratic fit and with the integer maxima it refines. */
static void test_subpixel_accuracy(void **state)
{
    static uint8_t a[W * H], b[W * H], t[W * H];
    static epr_feature fa[MAXF], fb[MAXF];
    static epr_match m[MAXF];
    static epr_features_pair pr[MAXF];
    const double tx = 0.37, ty = -0.61;
    epr_mat3 Hm = {{1, 0, tx, 0, 1, ty, 0, 0, 1}};
    void *work = work_buffer();
    size_t na, nb, nm, i, n = 0;
    double e_sub = 0, e_int = 0;
    (void)state;
    kat_features_texture(4242u, W, H, a, t);
    assert_int_equal(kat_features_warp(&Hm, a, W, H, b, W, H, work, WORK_BYTES), EPR_OK);
    assert_int_equal(epr_features_detect_frame(NULL, a, W, W, H, work, WORK_BYTES, fa, MAXF, &na), EPR_OK);
    assert_int_equal(epr_features_detect_frame(NULL, b, W, W, H, work, WORK_BYTES, fb, MAXF, &nb), EPR_OK);
    assert_int_equal(epr_features_match(fa, na, fb, nb, NULL, m, pr, MAXF, &nm), EPR_OK);
    for (i = 0; i < nm; i++) {
        double ex = m[i].x1 - m[i].x0 - tx, ey = m[i].y1 - m[i].y0 - ty;
        double s = (double)(1 << fa[pr[i].a].level);
        double ix = floor((m[i].x1 + 0.5) / s) - floor((m[i].x0 + 0.5) / s);
        double iy = floor((m[i].y1 + 0.5) / s) - floor((m[i].y0 + 0.5) / s);
        if (hypot(ex, ey) > 2.0 || fa[pr[i].a].level != 0)
            continue;
        e_sub += hypot(ex, ey);
        e_int += hypot(ix - tx, iy - ty);
        n++;
    }
    free(work);
    assert_true(n >= 100);
    e_sub /= (double)n;
    e_int /= (double)n;
    printf("sub-pixel: %zu level-0 matches, mean error %.3f px (integer maxima %.3f px)\n", n,
           e_sub, e_int);
    assert_true(e_sub < 0.8 * e_int);
}

/* Same input, same output: twice, and with a misaligned workspace. */
/* The golden CRCs of the self-test (features, matches, refined matches):
 * in this build too, so that the portable build (EPR_FEATURES_NO_SIMD)
 * proves its bits equal to the SIMD paths'. */
static void test_golden_crcs(void **state)
{
    (void)state;
    assert_int_equal(kat_features(stderr), 0);
}

static void test_determinism(void **state)
{
    static uint8_t a[W * H], t[W * H];
    static epr_feature f1[MAXF], f2[MAXF];
    unsigned char *work = (unsigned char *)work_buffer();
    size_t n1, n2;
    (void)state;
    kat_features_texture(99u, W, H, a, t);
    assert_int_equal(epr_features_detect_frame(NULL, a, W, W, H, work, WORK_BYTES, f1, MAXF, &n1), EPR_OK);
    memset(f2, 0xA5, sizeof f2);
    assert_int_equal(epr_features_detect_frame(NULL, a, W, W, H, work + 3, WORK_BYTES - 3, f2, MAXF, &n2),
                     EPR_OK);
    assert_int_equal(n1, n2);
    assert_true(n1 > 100);
    assert_int_equal(kat_features_crc_features(f1, n1), kat_features_crc_features(f2, n2));
    free(work);
}

static void test_workspace_figures(void **state)
{
    static const int sizes[][2] = {{640, 480}, {1280, 720}};
    epr_features_config cfg;
    size_t k, bytes;
    (void)state;
    epr_features_config_default(&cfg);
    assert_int_equal(cfg.max_features, 500);
    for (k = 0; k < 2; k++) {
        size_t frame, cand;
        assert_int_equal(epr_features_workspace_size(&cfg, sizes[k][0], sizes[k][1], &frame), EPR_OK);
        assert_int_equal(epr_features_stream_workspace_size(&cfg, sizes[k][0], sizes[k][1], &bytes, &cand),
                         EPR_OK);
        printf("workspace %dx%d at %d features: %zu bytes (rings, FAST bits, buckets, heaps and state; "
               "epr_features_detect_frame, epr_features_stream_init_into) + %zu candidate store = %zu "
               "(epr_features_stream_init); the features: %zu bytes\n", sizes[k][0], sizes[k][1],
               cfg.max_features, bytes - cand, cand, bytes, (size_t)cfg.max_features * sizeof(epr_feature));
        assert_int_equal(frame, bytes - cand);   /* the frame detector is a stream into its output */
        /* the store: the features, no more */
        assert_true(cand <= (size_t)cfg.max_features * sizeof(epr_feature) + 16);
        /* no frame buffer: well under the w h bytes of one frame */
        assert_true(bytes < (size_t)sizes[k][0] * (size_t)sizes[k][1] / 2);
        if (k == 0)
            assert_true(bytes - cand < 65536);
    }
}

/* Host time of a 640x480 pair at the default 500 features: detection and
 * description of both images, then matching (printed, not asserted). */
static void test_host_time_640x480(void **state)
{
    enum { TW = 640, TH = 480, REPS = 5 };
    static uint8_t a[TW * TH], b[TW * TH], t[TW * TH];
    static epr_feature fa[MAXF], fb[MAXF];
    static epr_match m[MAXF];
    epr_mat3 Hm;
    void *work = work_buffer();
    size_t na = 0, nb = 0, nm = 0;
    double best_d = 1e9, best_m = 1e9;
    int r;
    (void)state;
    similarity(10, 1.2, &Hm);
    kat_features_texture(31u, TW, TH, a, t);
    assert_int_equal(kat_features_warp(&Hm, a, TW, TH, b, TW, TH, work, WORK_BYTES), EPR_OK);
    for (r = 0; r < REPS; r++) {
        clock_t c0 = clock(), c1, c2;
        assert_int_equal(epr_features_detect_frame(NULL, a, TW, TW, TH, work, WORK_BYTES, fa, MAXF, &na), EPR_OK);
        assert_int_equal(epr_features_detect_frame(NULL, b, TW, TW, TH, work, WORK_BYTES, fb, MAXF, &nb), EPR_OK);
        c1 = clock();
        assert_int_equal(epr_features_match(fa, na, fb, nb, NULL, m, NULL, MAXF, &nm), EPR_OK);
        c2 = clock();
        if ((double)(c1 - c0) < best_d) best_d = (double)(c1 - c0);
        if ((double)(c2 - c1) < best_m) best_m = (double)(c2 - c1);
    }
    printf("host time 640x480 pair, %zu + %zu features: detect+describe both %.1f ms, match %.1f ms "
           "(%zu matches; best of %d)\n", na, nb, 1e3 * best_d / CLOCKS_PER_SEC,
           1e3 * best_m / CLOCKS_PER_SEC, nm, REPS);
    free(work);
}

static void test_statuses(void **state)
{
    static uint8_t img[64 * 64];
    static epr_feature f[MAXF];
    static epr_match m[4];
    unsigned char work[65536];
    epr_features_config cfg, bad;
    epr_features_match_config mc;
    size_t n = 7, bytes;
    (void)state;
    memset(img, 100, sizeof img);
    assert_int_equal(epr_features_config_default(NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_config_default(NULL), EPR_ERR_NULL);
    epr_features_config_default(&cfg);
    assert_int_equal(epr_features_workspace_size(&cfg, 64, 64, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_workspace_size(&cfg, 0, 64, &bytes), EPR_ERR_SIZE);
    assert_int_equal(epr_features_workspace_size(&cfg, 64, EPR_FEATURES_MAX_DIM + 1, &bytes), EPR_ERR_SIZE);
    {   /* the largest workspace (largest frame, smallest cells, most of
         * everything) fits a 32-bit size_t with room: README, "Sizes on
         * 32-bit targets" */
        epr_features_config big = cfg;
        big.max_features = EPR_FEATURES_MAX_FEATURES;
        big.levels = EPR_FEATURES_MAX_LEVELS;
        big.cell_size = 8;
        big.cell_cap = 64;
        assert_int_equal(epr_features_workspace_size(&big, EPR_FEATURES_MAX_DIM, EPR_FEATURES_MAX_DIM, &bytes),
                         EPR_OK);
        print_message("# largest features workspace: %zu bytes\n", bytes);
        assert_true((uint64_t)bytes < ((uint64_t)1 << 28));
        assert_int_equal(epr_features_workspace_size(&big, EPR_FEATURES_MAX_DIM + 1, EPR_FEATURES_MAX_DIM, &bytes),
                         EPR_ERR_SIZE);
    }
    bad = cfg; bad.levels = 0;
    assert_int_equal(epr_features_workspace_size(&bad, 64, 64, &bytes), EPR_ERR_ARG);
    bad = cfg; bad.cell_cap = 65;
    assert_int_equal(epr_features_workspace_size(&bad, 64, 64, &bytes), EPR_ERR_ARG);
    bad = cfg; bad.fast_threshold = 0;
    assert_int_equal(epr_features_detect_frame(&bad, img, 64, 64, 64, work, sizeof work, f, MAXF, &n), EPR_ERR_ARG);
    assert_int_equal(n, 0);
    assert_int_equal(epr_features_detect_frame(&cfg, img, 64, 64, 64, work, sizeof work, f, MAXF, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_detect_frame(&cfg, NULL, 64, 64, 64, work, sizeof work, f, MAXF, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_detect_frame(&cfg, img, 64, 64, 64, NULL, sizeof work, f, MAXF, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_detect_frame(&cfg, img, 64, 64, 64, work, sizeof work, NULL, MAXF, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_detect_frame(&cfg, img, 64, 64, -1, work, sizeof work, f, MAXF, &n), EPR_ERR_SIZE);
    assert_int_equal(epr_features_detect_frame(&cfg, img, 64, 64, 64, work, sizeof work, f, 499, &n), EPR_ERR_SIZE);
    assert_int_equal(epr_features_detect_frame(&cfg, img, 63, 64, 64, work, sizeof work, f, MAXF, &n), EPR_ERR_ARG);
    assert_int_equal(epr_features_workspace_size(&cfg, 64, 64, &bytes), EPR_OK);
    assert_int_equal(epr_features_detect_frame(&cfg, img, 64, 64, 64, work, bytes - 1, f, MAXF, &n),
                     EPR_ERR_WORKSPACE);
    assert_int_equal(epr_features_detect_frame(&cfg, img, 64, 64, 64, work, bytes, f, MAXF, &n), EPR_OK);
    assert_int_equal(n, 0); /* flat image: no corner */
    memset(f, 0, 2 * sizeof f[0]);
    assert_int_equal(epr_features_match(f, 2, f, 2, NULL, m, NULL, 4, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_match(NULL, 2, f, 2, NULL, m, NULL, 4, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_match(f, 2, f, 2, NULL, NULL, NULL, 4, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_match(f, EPR_FEATURES_MAX_FEATURES + 1u, f, 2, NULL, m, NULL, 4, &n),
                     EPR_ERR_SIZE);
    epr_features_match_config_default(&mc);
    mc.ratio = NAN;
    assert_int_equal(epr_features_match(f, 2, f, 2, &mc, m, NULL, 4, &n), EPR_ERR_NOT_FINITE);
    mc.ratio = 1.5;
    assert_int_equal(epr_features_match(f, 2, f, 2, &mc, m, NULL, 4, &n), EPR_ERR_ARG);
    mc.ratio = 0.8;
    mc.max_distance = 257;
    assert_int_equal(epr_features_match(f, 2, f, 2, &mc, m, NULL, 4, &n), EPR_ERR_ARG);
    f[1].x = INFINITY;
    assert_int_equal(epr_features_match(f, 2, f, 2, NULL, m, NULL, 4, &n), EPR_ERR_NOT_FINITE);
    assert_int_equal(n, 0);
    f[1].x = 0;
    assert_int_equal(epr_features_match(f, 0, f, 2, NULL, m, NULL, 4, &n), EPR_OK);
    assert_int_equal(n, 0);
}


static uint32_t xs32(uint32_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return *s;
}

/* kind 0: the synthetic texture; 1: seeded uniform noise (dense corners);
 * 2: noise blurred by a 3x3 box then quantised to 4 levels (plateaus, so
 * equal scores and ties). */
static void test_image(int kind, uint32_t seed, int w, int h, uint8_t *img)
{
    size_t n = (size_t)w * (size_t)h, i;
    uint8_t *tmp = (uint8_t *)malloc(n);
    uint32_t s = seed ? seed : 1u;
    assert_non_null(tmp);
    if (kind == 0) {
        kat_features_texture(seed, w, h, img, tmp);
    } else if (kind == 3) {
        /* low-contrast noise bilinearly enlarged 12x: few corners at the
         * finest levels, more than their shares at coarser ones */
        const int g = 12, gw = w / g + 2;
        uint8_t *coarse = (uint8_t *)malloc((size_t)gw * (size_t)(h / g + 2));
        int x, y;
        assert_non_null(coarse);
        for (i = 0; i < (size_t)gw * (size_t)(h / g + 2); i++)
            coarse[i] = (uint8_t)(78 + (xs32(&s) >> 24) * 100 / 256);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                int cx = x / g, cy = y / g, fx = x % g, fy = y % g;
                int top = coarse[cy * gw + cx] * (g - fx) + coarse[cy * gw + cx + 1] * fx;
                int bot = coarse[(cy + 1) * gw + cx] * (g - fx) + coarse[(cy + 1) * gw + cx + 1] * fx;
                img[(size_t)y * (size_t)w + (size_t)x] = (uint8_t)((top * (g - fy) + bot * fy) / (g * g));
            }
        free(coarse);
    } else {
        for (i = 0; i < n; i++)
            img[i] = (uint8_t)(xs32(&s) >> 24);
        if (kind == 2)
            for (i = 0; i < n; i++)
                img[i] = (uint8_t)((img[i] >> 6) * 85);
    }
    free(tmp);
}

/* Rows pushed one at a time from a row buffer that is overwritten after
 * each push (the stream must copy), into a workspace of exactly the size
 * asked for, at an odd address, filled with junk first. */
static epr_status stream_run(const epr_features_config *cfg, const uint8_t *img, int w, int h,
                             epr_feature *out, size_t cap, size_t *n)
{
    size_t bytes = 0;
    unsigned char *work, *row = (unsigned char *)malloc((size_t)w);
    epr_features_stream *st;
    epr_status s;
    int y;
    assert_int_equal(epr_features_stream_workspace_size(cfg, w, h, &bytes, NULL), EPR_OK);
    work = (unsigned char *)malloc(bytes + 1);
    assert_non_null(work);
    memset(work, 0x5A, bytes + 1);
    s = epr_features_stream_init(&st, cfg, w, h, work + 1, bytes);
    for (y = 0; y < h && s == EPR_OK; y++) {
        memcpy(row, img + (size_t)y * (size_t)w, (size_t)w);
        s = epr_features_stream_push_row(st, y, row);
        memset(row, 0xC3, (size_t)w);
    }
    if (s == EPR_OK)
        s = epr_features_stream_finish(st, out, cap, n);
    free(work);
    free(row);
    return s;
}

/* The same through epr_features_stream_init_into: the store is store[cap]
 * (junk first), finish copies into out, another array. */
static epr_status stream_run_into(const epr_features_config *cfg, const uint8_t *img, int w, int h,
                                  epr_feature *store, epr_feature *out, size_t cap, size_t *n)
{
    size_t bytes = 0, cand = 0;
    unsigned char *work;
    epr_features_stream *st;
    epr_status s;
    int y;
    assert_int_equal(epr_features_stream_workspace_size(cfg, w, h, &bytes, &cand), EPR_OK);
    work = (unsigned char *)malloc(bytes - cand + 3);
    assert_non_null(work);
    memset(work, 0xA5, bytes - cand + 3);
    memset(store, 0x3C, cap * sizeof *store);
    s = epr_features_stream_init_into(&st, cfg, w, h, work + 3, bytes - cand, store, cap);
    for (y = 0; y < h && s == EPR_OK; y++)
        s = epr_features_stream_push_row(st, y, img + (size_t)y * (size_t)w);
    if (s == EPR_OK)
        s = epr_features_stream_finish(st, out, cap, n);
    free(work);
    return s;
}

static void assert_same_features(const epr_feature *a, size_t na, const epr_feature *b, size_t nb)
{
    size_t i;
    assert_int_equal(na, nb);
    for (i = 0; i < na; i++) {
        if (memcmp(&a[i].x, &b[i].x, sizeof a[i].x) || memcmp(&a[i].y, &b[i].y, sizeof a[i].y) ||
            a[i].score != b[i].score || a[i].level != b[i].level || a[i].angle_bin != b[i].angle_bin ||
            memcmp(&a[i].angle, &b[i].angle, sizeof a[i].angle) || memcmp(a[i].desc, b[i].desc, sizeof a[i].desc)) {
            printf("feature %zu differs: (%.3f %.3f l%d s%lld) vs (%.3f %.3f l%d s%lld)\n", i, a[i].x,
                   a[i].y, a[i].level, (long long)a[i].score, b[i].x, b[i].y, b[i].level, (long long)b[i].score);
            fail();
        }
    }
}

/* The stream (rows one at a time) and the whole-frame wrapper against the
 * plain reference (tests/features_ref.c), on textures, noise and plateaus,
 * smooth low-contrast blobs (fine levels short of their shares, coarse
 * ones over them), odd and even sizes, octaves and half octaves, small
 * and large cells, shares that fill up (max_features small) and the
 * defaults. */
static void test_stream_equals_reference(void **state)
{
    static const int sizes[][2] = {{37, 37}, {38, 61}, {64, 48}, {101, 77}, {255, 129}, {333, 251},
                                   {320, 240}, {640, 480}, {600, 200}};
    enum { NCFG = 9 };
    epr_feature *fr = (epr_feature *)malloc(2000 * sizeof *fr), *fs = (epr_feature *)malloc(2000 * sizeof *fs);
    epr_feature *ff = (epr_feature *)malloc(2000 * sizeof *ff);
    size_t k, total = 0, cases = 0;
    int c, kind;
    (void)state;
    assert_true(fr && fs && ff);
    for (k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        const int w = sizes[k][0], h = sizes[k][1];
        uint8_t *img = (uint8_t *)malloc((size_t)w * (size_t)h);
        void *work;
        size_t bytes;
        assert_non_null(img);
        for (kind = 0; kind < 4; kind++) {
            test_image(kind, (uint32_t)(1000 * k + 7 * (size_t)kind + 1), w, h, img);
            for (c = 0; c < NCFG; c++) {
                epr_features_config cfg;
                size_t nr = 0, ns = 0, nf = 0;
                epr_features_config_default(&cfg);
                if (c == 1) { cfg.half_octaves = false; cfg.levels = 4; }
                if (c == 2) { cfg.cell_size = 8; cfg.cell_cap = 1; cfg.max_features = 2000; }
                if (c == 3) { cfg.cell_size = 13; cfg.cell_cap = 3; cfg.max_features = 37; }
                if (c == 4) { cfg.max_features = 1; cfg.levels = 8; }
                if (c == 5) { cfg.fast_threshold = 5; cfg.cell_size = 9; cfg.cell_cap = 64; cfg.max_features = 700; }
                if (c == 6) { cfg.cell_size = 256; cfg.cell_cap = 2; cfg.half_octaves = false; cfg.levels = 8; }
                if (c == 7) cfg.max_features = 100;
                /* at 600x200 level 0's cells (3 x 11) hold less than its share (34):
                 * the share rule's cell bound gives level 1 18, not 17 */
                if (c == 8) { cfg.half_octaves = false; cfg.levels = 3; cfg.cell_size = 256;
                              cfg.cell_cap = 11; cfg.max_features = 60; }
                if (w * h > 100000 && c != 0 && c != 3 && c != 8)
                    continue;
                ref_features_detect(&cfg, img, w, h, fr, &nr);
                assert_int_equal(stream_run(&cfg, img, w, h, fs, 2000, &ns), EPR_OK);
                assert_same_features(fr, nr, fs, ns);
                assert_int_equal(stream_run_into(&cfg, img, w, h, ff, fs, 2000, &ns), EPR_OK);
                assert_same_features(fr, nr, fs, ns);
                assert_int_equal(epr_features_workspace_size(&cfg, w, h, &bytes), EPR_OK);
                work = malloc(bytes);
                assert_int_equal(epr_features_detect_frame(&cfg, img, (size_t)w, w, h, work, bytes, ff, 2000, &nf),
                                 EPR_OK);
                free(work);
                assert_same_features(fr, nr, ff, nf);
                total += nr;
                cases++;
            }
        }
        free(img);
    }
    printf("stream = frame = reference: %zu cases, %zu features in all\n", cases, total);
    assert_true(total > 5000);
    free(fr);
    free(fs);
    free(ff);
}

/* A stride wider than the width, and an image region: the frame wrapper
 * reads rows at img + y * stride. */
static void test_stream_stride(void **state)
{
    enum { SW = 200, SH = 150, STRIDE = 263 };
    static uint8_t img[SW * SH], wide[STRIDE * SH];
    static epr_feature fa[MAXF], fb[MAXF];
    size_t na, nb, bytes;
    void *work;
    int y;
    (void)state;
    test_image(0, 5u, SW, SH, img);
    memset(wide, 0, sizeof wide);
    for (y = 0; y < SH; y++)
        memcpy(wide + (size_t)y * STRIDE, img + (size_t)y * SW, SW);
    ref_features_detect(NULL, img, SW, SH, fa, &na);
    assert_int_equal(epr_features_workspace_size(NULL, SW, SH, &bytes), EPR_OK);
    work = malloc(bytes);
    assert_int_equal(epr_features_detect_frame(NULL, wide, STRIDE, SW, SH, work, bytes, fb, MAXF, &nb), EPR_OK);
    free(work);
    assert_true(na > 50);
    assert_same_features(fa, na, fb, nb);
}

/* The descriptor's rotated test points stay within the radius the ring
 * height is derived from. */
static void test_pattern_bound(void **state)
{
    int b, i, k, worst = 0;
    (void)state;
    for (b = 0; b < EPR_FEATURES_ANGLE_BINS; b++)
        for (i = 0; i < EPR_FEATURES_PAIRS; i++)
            for (k = 0; k < 4; k++) {
                int v = epr_features_pattern[b][i][k];
                worst = v < 0 ? (-v > worst ? -v : worst) : (v > worst ? v : worst);
            }
    assert_true(worst <= EPR_FEATURES_TEST_RADIUS);
    assert_true(EPR_FEATURES_TEST_RADIUS + 2 <= EPR_FEATURES_PATCH_RADIUS);
}

/* Same pixels, same list: twice, from different junk in the workspace. */
static void test_stream_determinism(void **state)
{
    enum { DW = 211, DH = 173 };
    static uint8_t img[DW * DH];
    static epr_feature f1[MAXF], f2[MAXF];
    size_t n1 = 0, n2 = 0, bytes;
    unsigned char *work;
    epr_features_stream *st;
    int y;
    (void)state;
    test_image(1, 77u, DW, DH, img);
    assert_int_equal(stream_run(NULL, img, DW, DH, f1, MAXF, &n1), EPR_OK);
    assert_int_equal(epr_features_stream_workspace_size(NULL, DW, DH, &bytes, NULL), EPR_OK);
    work = (unsigned char *)malloc(bytes + 8);
    memset(work, 0xFF, bytes + 8);
    assert_int_equal(epr_features_stream_init(&st, NULL, DW, DH, work + 8, bytes), EPR_OK);
    for (y = 0; y < DH; y++)
        assert_int_equal(epr_features_stream_push_row(st, y, img + (size_t)y * DW), EPR_OK);
    assert_int_equal(epr_features_stream_finish(st, f2, MAXF, &n2), EPR_OK);
    free(work);
    assert_true(n1 > 100);
    assert_same_features(f1, n1, f2, n2);
}

static void test_stream_statuses(void **state)
{
    static uint8_t img[64 * 64];
    static epr_feature f[MAXF];
    unsigned char *work;
    epr_features_config cfg, bad;
    epr_features_stream *st = (epr_features_stream *)img;
    size_t bytes = 0, cand = 0, n = 9;
    int y;
    (void)state;
    memset(img, 100, sizeof img);
    epr_features_config_default(&cfg);
    assert_int_equal(epr_features_stream_workspace_size(&cfg, 64, 64, NULL, &cand), EPR_ERR_NULL);
    assert_int_equal(epr_features_stream_workspace_size(&cfg, 0, 64, &bytes, NULL), EPR_ERR_SIZE);
    assert_int_equal(epr_features_stream_workspace_size(&cfg, 64, EPR_FEATURES_MAX_DIM + 1, &bytes, NULL), EPR_ERR_SIZE);
    bad = cfg; bad.max_features = 0;
    assert_int_equal(epr_features_stream_workspace_size(&bad, 64, 64, &bytes, NULL), EPR_ERR_ARG);
    assert_int_equal(epr_features_stream_workspace_size(&cfg, 64, 64, &bytes, &cand), EPR_OK);
    assert_true(cand > 0 && cand < bytes);
    work = (unsigned char *)malloc(bytes);
    assert_int_equal(epr_features_stream_init(NULL, &cfg, 64, 64, work, bytes), EPR_ERR_NULL);
    assert_int_equal(epr_features_stream_init(&st, &cfg, 64, 64, NULL, bytes), EPR_ERR_NULL);
    assert_null(st);
    assert_int_equal(epr_features_stream_init(&st, &cfg, 64, -3, work, bytes), EPR_ERR_SIZE);
    assert_int_equal(epr_features_stream_init(&st, &bad, 64, 64, work, bytes), EPR_ERR_ARG);
    assert_int_equal(epr_features_stream_init(&st, &cfg, 64, 64, work, bytes - 1), EPR_ERR_WORKSPACE);
    assert_null(st);
    assert_int_equal(epr_features_stream_init(&st, &cfg, 64, 64, work, bytes), EPR_OK);
    assert_int_equal(epr_features_stream_push_row(NULL, 0, img), EPR_ERR_NULL);
    assert_int_equal(epr_features_stream_push_row(st, 0, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_stream_push_row(st, 64, img), EPR_ERR_SIZE);
    assert_int_equal(epr_features_stream_push_row(st, -1, img), EPR_ERR_SIZE);
    assert_int_equal(epr_features_stream_push_row(st, 1, img), EPR_ERR_ORDER);   /* row 0 first */
    assert_int_equal(epr_features_stream_push_row(st, 0, img), EPR_OK);
    assert_int_equal(epr_features_stream_push_row(st, 0, img), EPR_ERR_ORDER);   /* again */
    assert_int_equal(epr_features_stream_finish(st, f, MAXF, &n), EPR_ERR_ORDER); /* rows missing */
    assert_int_equal(n, 0);
    for (y = 1; y < 64; y++)   /* a refused row leaves the stream as it was */
        assert_int_equal(epr_features_stream_push_row(st, y, img + y), EPR_OK);
    assert_int_equal(epr_features_stream_push_row(st, 63, img), EPR_ERR_ORDER);
    n = 9;
    assert_int_equal(epr_features_stream_finish(st, f, MAXF, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_stream_finish(NULL, f, MAXF, &n), EPR_ERR_NULL);
    assert_int_equal(n, 0);
    assert_int_equal(epr_features_stream_finish(st, NULL, MAXF, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_stream_finish(st, f, MAXF - 1, &n), EPR_ERR_SIZE);
    assert_int_equal(epr_features_stream_finish(st, f, MAXF, &n), EPR_OK);
    assert_int_equal(n, 0);   /* flat image */
    assert_int_equal(epr_features_stream_finish(st, f, MAXF, &n), EPR_ERR_ORDER); /* finished */
    assert_int_equal(epr_features_stream_push_row(st, 0, img), EPR_ERR_ORDER);
    memset(work, 0, bytes);   /* not a stream any more */
    assert_int_equal(epr_features_stream_push_row(st, 0, img), EPR_ERR_ARG);
    assert_int_equal(epr_features_stream_finish(st, f, MAXF, &n), EPR_ERR_ARG);
    /* too small for any level: rows are taken, nothing is found */
    assert_int_equal(epr_features_stream_workspace_size(&cfg, 36, 500, &bytes, NULL), EPR_OK);
    assert_int_equal(epr_features_stream_init(&st, &cfg, 36, 500, work, bytes), EPR_OK);
    for (y = 0; y < 500; y++)
        assert_int_equal(epr_features_stream_push_row(st, y, img), EPR_OK);
    assert_int_equal(epr_features_stream_finish(st, f, MAXF, &n), EPR_OK);
    assert_int_equal(n, 0);
    /* the store in the caller's array: the workspace without it, every status */
    assert_int_equal(epr_features_stream_workspace_size(&cfg, 64, 64, &bytes, &cand), EPR_OK);
    bytes -= cand;
    assert_int_equal(epr_features_stream_init_into(NULL, &cfg, 64, 64, work, bytes, f, MAXF), EPR_ERR_NULL);
    assert_int_equal(epr_features_stream_init_into(&st, &cfg, 64, 64, NULL, bytes, f, MAXF), EPR_ERR_NULL);
    assert_null(st);
    assert_int_equal(epr_features_stream_init_into(&st, &cfg, 64, 64, work, bytes, NULL, MAXF), EPR_ERR_NULL);
    assert_int_equal(epr_features_stream_init_into(&st, &cfg, 64, 64, work, bytes, f, MAXF - 1), EPR_ERR_SIZE);
    assert_int_equal(epr_features_stream_init_into(&st, &cfg, 0, 64, work, bytes, f, MAXF), EPR_ERR_SIZE);
    assert_int_equal(epr_features_stream_init_into(&st, &bad, 64, 64, work, bytes, f, MAXF), EPR_ERR_ARG);
    assert_int_equal(epr_features_stream_init_into(&st, &cfg, 64, 64, work, bytes - 1, f, MAXF),
                     EPR_ERR_WORKSPACE);
    assert_null(st);
    assert_int_equal(epr_features_stream_init_into(&st, &cfg, 64, 64, work, bytes, f, MAXF), EPR_OK);
    for (y = 0; y < 64; y++)
        assert_int_equal(epr_features_stream_push_row(st, y, img + y), EPR_OK);
    assert_int_equal(epr_features_stream_finish(st, f, MAXF, &n), EPR_OK);
    free(work);
}

/* The guided matcher's rule written plainly (the tool's former code):
 * every candidate pair scanned, claims resolved after the scan. */
static size_t guided_reference(const epr_mat3 *Fm, const epr_feature *a, size_t na,
                               const epr_feature *b, size_t nb, double tol, epr_features_pair *out)
{
    static long owner[MAXF];
    static unsigned dist[MAXF];
    static size_t pick[MAXF];
    const double *f = Fm->m;
    size_t i, j, n = 0;
    for (j = 0; j < nb; j++) { owner[j] = -1; dist[j] = 1000; }
    for (i = 0; i < na; i++) {
        double l0 = f[0] * a[i].x + f[1] * a[i].y + f[2], l1 = f[3] * a[i].x + f[4] * a[i].y + f[5];
        double l2 = f[6] * a[i].x + f[7] * a[i].y + f[8];
        unsigned d1 = 1000, d2 = 1000;
        size_t best = nb;
        pick[i] = nb;
        for (j = 0; j < nb; j++) {
            double x1 = b[j].x, y1 = b[j].y, e = x1 * l0 + y1 * l1 + l2;
            double g0 = f[0] * x1 + f[3] * y1 + f[6], g1 = f[1] * x1 + f[4] * y1 + f[7];
            unsigned d = 0;
            int k;
            if (e * e > tol * tol * (l0 * l0 + l1 * l1 + g0 * g0 + g1 * g1)) continue;
            for (k = 0; k < EPR_FEATURES_DESC_BYTES; k++) {
                unsigned v = (unsigned)(a[i].desc[k] ^ b[j].desc[k]);
                for (; v; v &= v - 1) d++;
            }
            if (d < d1) { d2 = d1; d1 = d; best = j; } else if (d < d2) d2 = d;
        }
        if (best == nb || d1 > 64 || (d2 < 1000 && !((double)d1 < 0.8 * (double)d2))) continue;
        pick[i] = best;
        if (d1 < dist[best]) { dist[best] = d1; owner[best] = (long)i; }
    }
    for (i = 0; i < na; i++) {
        if (pick[i] == nb || owner[pick[i]] != (long)i) continue;
        out[n].a = (uint32_t)i; out[n].b = (uint32_t)pick[i]; out[n].distance = dist[pick[i]];
        n++;
    }
    return n;
}

static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

/* F of a pure horizontal translation: epipolar lines are rows (y1 = y0). */
static const epr_mat3 k_rows_F = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};

/* Hand-built cases: the band, the ratio test among band candidates, the
 * claim rule and the capacity. */
static void test_guided_rules(void **state)
{
    static epr_feature a[3], b[4];
    epr_features_pair pr[4];
    epr_match m[4];
    size_t n = 9;
    (void)state;
    memset(a, 0, sizeof a);
    memset(b, 0, sizeof b);
    a[0].x = 10; a[0].y = 20; memset(a[0].desc, 0x0F, sizeof a[0].desc);
    a[1].x = 50; a[1].y = 80; memset(a[1].desc, 0x33, sizeof a[1].desc);
    a[2].x = 60; a[2].y = 80; memset(a[2].desc, 0x33, sizeof a[2].desc);
    a[2].desc[0] = 0x32;                           /* a[2]: 1 bit from b[1] */
    b[0].x = 90; b[0].y = 21.5; memset(b[0].desc, 0x0F, sizeof b[0].desc); b[0].desc[3] = 0x0E;
    b[1].x = 70; b[1].y = 80.5; memset(b[1].desc, 0x33, sizeof b[1].desc); b[1].desc[1] = 0x32;
    b[2].x = 30; b[2].y = 30;   memset(b[2].desc, 0x0F, sizeof b[2].desc);  /* off a[0]'s band */
    b[3].x = 0;  b[3].y = 200;  memset(b[3].desc, 0x33, sizeof b[3].desc);  /* off every band */
    assert_int_equal(epr_features_match_guided(&k_rows_F, a, 3, b, 4, NULL, m, pr, 4, &n), EPR_OK);
    /* a[0] -> b[0] (b[2] has the exact descriptor but lies 10 px off the
     * row); a[1] is 1 bit from b[1], a[2] 2 bits: the claim goes to a[1]. */
    assert_int_equal(n, 2);
    assert_int_equal(pr[0].a, 0); assert_int_equal(pr[0].b, 0); assert_int_equal(pr[0].distance, 1);
    assert_int_equal(pr[1].a, 1); assert_int_equal(pr[1].b, 1); assert_int_equal(pr[1].distance, 1);
    assert_true(m[1].x0 == 50.0 && m[1].y0 == 80.0 && m[1].x1 == 70.0 && m[1].y1 == 80.5);
    /* Capacity 1: a[1] cannot add a second match. */
    assert_int_equal(epr_features_match_guided(&k_rows_F, a, 3, b, 4, NULL, NULL, pr, 1, &n), EPR_OK);
    assert_int_equal(n, 1);
    assert_int_equal(pr[0].a, 0);
    /* A second band candidate as close as the first: the ratio test drops it. */
    b[2].y = 20;
    assert_int_equal(epr_features_match_guided(&k_rows_F, a, 1, b, 3, NULL, NULL, pr, 4, &n), EPR_OK);
    assert_int_equal(n, 1);
    assert_int_equal(pr[0].b, 2);                  /* exact descriptor, 0 vs 1: 0 < 0.8 */
    b[0].desc[3] = 0x0F;                           /* now a tie: 0 vs 0 fails the ratio test */
    assert_int_equal(epr_features_match_guided(&k_rows_F, a, 1, b, 3, NULL, NULL, pr, 4, &n), EPR_OK);
    assert_int_equal(n, 0);
}

/* Seeded random features and a random F: the same pairs, in the same
 * order, as the plain reference rule. */
static void test_guided_matches_reference(void **state)
{
    static epr_feature a[MAXF], b[MAXF];
    static epr_features_pair got[MAXF], want[MAXF];
    uint32_t seed = 12345u;
    size_t total = 0;
    int trial;
    (void)state;
    for (trial = 0; trial < 20; trial++) {
        epr_mat3 Fm;
        size_t i, k, n = 0, nr, na = 100 + lcg(&seed) % 300, nb = 100 + lcg(&seed) % 300;
        epr_features_guided_config gc;
        for (i = 0; i < 9; i++) Fm.m[i] = ((double)(lcg(&seed) % 2001) - 1000.0) / 1000.0;
        /* Lines through the image mostly: a small translation-like F. */
        Fm.m[0] *= 1e-6; Fm.m[1] *= 1e-6; Fm.m[3] *= 1e-6; Fm.m[4] *= 1e-6;
        Fm.m[2] *= 1e-3; Fm.m[5] *= 1e-3; Fm.m[6] *= 1e-3; Fm.m[7] *= 1e-3;
        for (i = 0; i < na || i < nb; i++) {
            epr_feature *f = i < na ? &a[i] : &b[i];
            for (k = 0; k < 2 && (k == 0 ? i < na : i < nb); k++) {
                f = k == 0 ? &a[i] : &b[i];
                f->x = (float)(lcg(&seed) % 64000) / 100.0f;
                f->y = (float)(lcg(&seed) % 48000) / 100.0f;
                for (n = 0; n < EPR_FEATURES_DESC_BYTES; n++)
                    f->desc[n] = (uint8_t)(n < 24 ? ((i % 8u) * 37u + n) & 0xFF : lcg(&seed) & 0xFF);
            }
        }
        epr_features_guided_config_default(&gc);
        gc.tolerance = 3.0;
        nr = guided_reference(&Fm, a, na, b, nb, 3.0, want);
        total += nr;
        assert_int_equal(epr_features_match_guided(&Fm, a, na, b, nb, &gc, NULL, got, MAXF, &n), EPR_OK);
        assert_int_equal(n, nr);
        for (i = 0; i < n; i++) {
            assert_int_equal(got[i].a, want[i].a);
            assert_int_equal(got[i].b, want[i].b);
            assert_int_equal(got[i].distance, want[i].distance);
        }
    }
    printf("guided against the reference: %zu matches over 20 trials\n", total);
    assert_true(total > 200);
}

/* On a textured pair related by a homography Hm, any F = [e']x Hm puts
 * every true match on its epipolar line: guided matching there finds more
 * correct matches than the unguided matcher, at the same precision. */
static void test_guided_recovers_matches(void **state)
{
    static uint8_t a[W * H], b[W * H], t[W * H];
    static epr_feature fa[MAXF], fb[MAXF];
    static epr_match m[MAXF];
    static epr_features_pair pr[MAXF];
    epr_mat3 Hm, E = {{0, -1, 40, 1, 0, -300, -40, 300, 0}}, Fm;   /* e' = (300, 40, 1) */
    void *work = work_buffer();
    size_t na, nb, nm, ng, i, good_m = 0, good_g = 0;
    (void)state;
    similarity(30.0, 1.0, &Hm);
    assert_int_equal(epr_mat3_mul(&E, &Hm, &Fm), EPR_OK);
    kat_features_texture(777u, W, H, a, t);
    assert_int_equal(kat_features_warp(&Hm, a, W, H, b, W, H, work, WORK_BYTES), EPR_OK);
    assert_int_equal(epr_features_detect_frame(NULL, a, W, W, H, work, WORK_BYTES, fa, MAXF, &na), EPR_OK);
    assert_int_equal(epr_features_detect_frame(NULL, b, W, W, H, work, WORK_BYTES, fb, MAXF, &nb), EPR_OK);
    assert_int_equal(epr_features_match(fa, na, fb, nb, NULL, m, NULL, MAXF, &nm), EPR_OK);
    for (i = 0; i < nm; i++) {
        double u, v;
        apply(&Hm, m[i].x0, m[i].y0, &u, &v);
        good_m += hypot(u - m[i].x1, v - m[i].y1) <= 2.0;
    }
    assert_int_equal(epr_features_match_guided(&Fm, fa, na, fb, nb, NULL, m, pr, MAXF, &ng), EPR_OK);
    for (i = 0; i < ng; i++) {
        double u, v;
        apply(&Hm, m[i].x0, m[i].y0, &u, &v);
        good_g += hypot(u - m[i].x1, v - m[i].y1) <= 2.0;
    }
    printf("guided at 30 deg: %zu of %zu correct (unguided %zu of %zu)\n", good_g, ng, good_m, nm);
    assert_true(good_g > good_m + good_m / 10);
    assert_true((double)good_g / (double)ng >= (double)good_m / (double)nm - 0.03);
    free(work);
}

static void test_guided_statuses(void **state)
{
    static epr_feature f[2];
    epr_features_pair pr[2];
    epr_features_guided_config gc;
    epr_mat3 zero = {{0}}, bad = k_rows_F;
    size_t n = 7;
    (void)state;
    memset(f, 0, sizeof f);
    assert_int_equal(epr_features_guided_config_default(NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 2, f, 2, NULL, NULL, pr, 2, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 2, f, 2, NULL, NULL, NULL, 2, &n), EPR_ERR_NULL);
    assert_int_equal(n, 0);
    assert_int_equal(epr_features_match_guided(NULL, f, 2, f, 2, NULL, NULL, pr, 2, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided(&k_rows_F, NULL, 2, f, 2, NULL, NULL, pr, 2, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 2, NULL, 2, NULL, NULL, pr, 2, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, EPR_FEATURES_MAX_FEATURES + 1u, f, 2, NULL,
                                               NULL, pr, 2, &n), EPR_ERR_SIZE);
    assert_int_equal(epr_features_match_guided(&zero, f, 2, f, 2, NULL, NULL, pr, 2, &n), EPR_ERR_RANK);
    bad.m[4] = NAN;
    assert_int_equal(epr_features_match_guided(&bad, f, 2, f, 2, NULL, NULL, pr, 2, &n), EPR_ERR_NOT_FINITE);
    epr_features_guided_config_default(&gc);
    gc.tolerance = 0.0;
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 2, f, 2, &gc, NULL, pr, 2, &n), EPR_ERR_ARG);
    gc.tolerance = INFINITY;
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 2, f, 2, &gc, NULL, pr, 2, &n), EPR_ERR_NOT_FINITE);
    epr_features_guided_config_default(&gc);
    gc.ratio = 0.0;
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 2, f, 2, &gc, NULL, pr, 2, &n), EPR_ERR_ARG);
    gc.ratio = NAN;
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 2, f, 2, &gc, NULL, pr, 2, &n), EPR_ERR_NOT_FINITE);
    epr_features_guided_config_default(&gc);
    gc.max_distance = -1;
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 2, f, 2, &gc, NULL, pr, 2, &n), EPR_ERR_ARG);
    f[1].y = NAN;
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 2, f, 1, NULL, NULL, pr, 2, &n), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 1, f, 2, NULL, NULL, pr, 2, &n), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 1, f, 1, NULL, NULL, pr, 2, &n), EPR_OK);
    assert_int_equal(n, 1);
    assert_int_equal(epr_features_match_guided(&k_rows_F, f, 0, f, 1, NULL, NULL, pr, 2, &n), EPR_OK);
    assert_int_equal(n, 0);
}

/* The matcher's largest image, exactly: EPR_FEATURES_MAX_DIM on either
 * side is sized, one more is EPR_ERR_SIZE, for the frame and the stream
 * workspace queries alike. */
static void test_size_limit_exact(void **state)
{
    const int mx = EPR_FEATURES_MAX_DIM;
    const int ok_sizes[][2] = {{mx, 1}, {1, mx}, {mx, mx}};
    const int bad_sizes[][2] = {{mx + 1, 1}, {1, mx + 1}, {mx + 1, mx}, {mx, mx + 1}};
    size_t bytes, cand, k;
    (void)state;
    assert_int_equal(mx, 8192);
    for (k = 0; k < sizeof ok_sizes / sizeof ok_sizes[0]; k++) {
        bytes = 0;
        assert_int_equal(epr_features_workspace_size(NULL, ok_sizes[k][0], ok_sizes[k][1], &bytes), EPR_OK);
        assert_true(bytes > 0);
        bytes = 0;
        assert_int_equal(epr_features_stream_workspace_size(NULL, ok_sizes[k][0], ok_sizes[k][1], &bytes, &cand),
                         EPR_OK);
        assert_true(bytes > 0 && cand <= bytes);
    }
    for (k = 0; k < sizeof bad_sizes / sizeof bad_sizes[0]; k++) {
        assert_int_equal(epr_features_workspace_size(NULL, bad_sizes[k][0], bad_sizes[k][1], &bytes),
                         EPR_ERR_SIZE);
        assert_int_equal(epr_features_stream_workspace_size(NULL, bad_sizes[k][0], bad_sizes[k][1], &bytes,
                                                            &cand), EPR_ERR_SIZE);
    }
}

/* The 64-bit SWAR Hamming distance against a bit-by-bit count: random
 * descriptors, single bits at every position, 0 and the full 256. */
static void test_hamming_words(void **state)
{
    uint8_t p[EPR_FEATURES_DESC_BYTES], q[EPR_FEATURES_DESC_BYTES];
    uint32_t seed = 99u;
    int trial, k;
    (void)state;
    for (trial = 0; trial < 2000; trial++) {
        unsigned want = 0;
        for (k = 0; k < EPR_FEATURES_DESC_BYTES; k++) {
            p[k] = (uint8_t)lcg(&seed);
            q[k] = (uint8_t)(trial < 256 ? p[k] : lcg(&seed));
            if (trial == 1) q[k] = (uint8_t)~p[k];
        }
        if (trial >= 2 && trial < 256) q[trial >> 3] ^= (uint8_t)(1u << (trial & 7));
        for (k = 0; k < EPR_FEATURES_DESC_BYTES; k++) {
            unsigned v = (unsigned)(p[k] ^ q[k]);
            for (; v; v &= v - 1) want++;
        }
        assert_int_equal(epr_features_hamming(p, q), want);
        if (trial == 1) assert_int_equal(want, 256);
    }
}

/* The plain rule of epr_features_ambiguous: every right feature tested. */
static int amb_ref(const epr_mat3 *F, const epr_feature *fa, const epr_feature *fb, const epr_feature *b, size_t nb,
                   const epr_features_ambiguity_config *c)
{
    const double *f = F->m;
    double a0 = f[0] * fa->x + f[1] * fa->y + f[2], a1 = f[3] * fa->x + f[4] * fa->y + f[5];
    double a2 = f[6] * fa->x + f[7] * fa->y + f[8];
    uint32_t d1 = epr_features_hamming(fa->desc, fb->desc);
    size_t j;
    for (j = 0; j < nb; j++) {
        double b0 = f[0] * b[j].x + f[3] * b[j].y + f[6], b1 = f[1] * b[j].x + f[4] * b[j].y + f[7];
        double e = a0 * b[j].x + a1 * b[j].y + a2, dx = b[j].x - fb->x, dy = b[j].y - fb->y;
        uint32_t d2;
        if (dx * dx + dy * dy <= c->near * c->near ||
            !(e * e <= c->band * c->band * (a0 * a0 + a1 * a1 + b0 * b0 + b1 * b1)))
            continue;
        d2 = epr_features_hamming(fa->desc, b[j].desc);
        if (d2 <= (uint32_t)c->max_distance || !((double)d1 < c->ratio * (double)d2)) return 1;
    }
    return 0;
}

/* Hand-built: rows as epipolar lines; a copy of the right feature along
 * the row makes the match ambiguous, one off the band, one beside its own
 * (the same corner) or one that looks different does not. */
static void test_ambiguity_rules(void **state)
{
    static epr_feature a[1], b[4];
    static uint8_t work[4096];
    epr_features_pair pr[1] = {{0, 0, 0}};
    uint8_t amb[1];
    size_t n = 9, bytes = 0;
    (void)state;
    memset(a, 0, sizeof a);
    memset(b, 0, sizeof b);
    assert_int_equal(epr_features_ambiguity_workspace_size(4, &bytes), EPR_OK);
    assert_true(bytes <= sizeof work);
    a[0].x = 100; a[0].y = 50; memset(a[0].desc, 0x5A, sizeof a[0].desc);
    b[0].x = 90; b[0].y = 50.5f; memset(b[0].desc, 0x5A, sizeof b[0].desc); b[0].desc[0] = 0x5B;
    b[1].x = 93; b[1].y = 50; memset(b[1].desc, 0x5A, sizeof b[1].desc);    /* 3 px from its own */
    b[2].x = 40; b[2].y = 80; memset(b[2].desc, 0x5A, sizeof b[2].desc);    /* 30 px off the row */
    b[3].x = 40; b[3].y = 57; memset(b[3].desc, 0xA5, sizeof b[3].desc);    /* in the band, unlike */
    assert_int_equal(epr_features_ambiguous(&k_rows_F, a, 1, b, 4, pr, 1, NULL, work, bytes, amb, &n), EPR_OK);
    assert_int_equal(n, 0);
    assert_int_equal(amb[0], 0);
    b[3].desc[5] = 0x5A;   /* still 248 bits away: the ratio test keeps the match apart */
    assert_int_equal(epr_features_ambiguous(&k_rows_F, a, 1, b, 4, pr, 1, NULL, work, bytes, amb, &n), EPR_OK);
    assert_int_equal(amb[0], 0);
    memset(b[3].desc, 0x5A, 29);   /* 24 bits: alike */
    assert_int_equal(epr_features_ambiguous(&k_rows_F, a, 1, b, 4, pr, 1, NULL, work, bytes, amb, &n), EPR_OK);
    assert_int_equal(n, 1);
    assert_int_equal(amb[0], 1);
    b[3].y = 61;   /* 11 px off the row: Sampson 11 / sqrt(2) = 7.8, in the band */
    assert_int_equal(epr_features_ambiguous(&k_rows_F, a, 1, b, 4, pr, 1, NULL, work, bytes, amb, &n), EPR_OK);
    assert_int_equal(amb[0], 1);
    b[3].y = 65;   /* 15 px: Sampson 10.6 */
    assert_int_equal(epr_features_ambiguous(&k_rows_F, a, 1, b, 4, pr, 1, NULL, work, bytes, amb, &n), EPR_OK);
    assert_int_equal(amb[0], 0);
    b[2].y = 50;   /* the exact copy 50 px along the row */
    assert_int_equal(epr_features_ambiguous(&k_rows_F, a, 1, b, 4, pr, 1, NULL, work, bytes, amb, &n), EPR_OK);
    assert_int_equal(amb[0], 1);
}

/* Random features (descriptors in six families, so that many look alike)
 * and F of three kinds (lines mostly horizontal, mostly vertical, through
 * an epipole in the image): the flags of the plain rule. */
static void test_ambiguity_reference(void **state)
{
    static epr_feature a[MAXF], b[MAXF];
    static epr_features_pair pr[MAXF];
    static uint8_t work[80 * MAXF + 2048], amb[MAXF];
    uint32_t seed = 4242u;
    size_t flagged = 0, tested = 0;
    int trial;
    (void)state;
    for (trial = 0; trial < 45; trial++) {
        epr_mat3 Fm;
        epr_features_ambiguity_config c;
        size_t i, k, na = 20 + lcg(&seed) % 300, nb = 1 + lcg(&seed) % 450, n = 1 + lcg(&seed) % 200, cnt = 0;
        size_t bytes = 0, want = 0;
        for (i = 0; i < 9; i++) Fm.m[i] = ((double)(lcg(&seed) % 2001) - 1000.0) / 1000.0;
        if (trial % 3 == 0) { Fm.m[0] *= 1e-6; Fm.m[1] *= 1e-6; Fm.m[3] *= 1e-6; Fm.m[4] *= 1e-6;
                              Fm.m[2] *= 1e-3; Fm.m[6] *= 1e-3; Fm.m[8] *= 1e-3; }
        if (trial % 3 == 1) { Fm.m[0] *= 1e-6; Fm.m[1] *= 1e-6; Fm.m[3] *= 1e-6; Fm.m[4] *= 1e-6;
                              Fm.m[5] *= 1e-3; Fm.m[7] *= 1e-3; Fm.m[8] *= 1e-3; }
        for (i = 0; i < MAXF; i++)
            for (k = 0; k < 2; k++) {
                epr_feature *f = k ? &b[i] : &a[i];
                int ch;
                f->x = (float)(lcg(&seed) % 64000) / 100.0f;
                f->y = (float)(lcg(&seed) % 48000) / 100.0f;
                for (ch = 0; ch < EPR_FEATURES_DESC_BYTES; ch++)
                    f->desc[ch] = (uint8_t)(ch < 29 ? ((i % 6u) * 41u + (unsigned)ch) & 0xFF : lcg(&seed) & 0xFF);
            }
        if (trial % 3 == 2) {   /* F = [e]x, e = (300, 200), left feature 0 on it */
            memset(Fm.m, 0, sizeof Fm.m);
            Fm.m[1] = -1.0; Fm.m[2] = 200.0; Fm.m[3] = 1.0; Fm.m[5] = -300.0; Fm.m[6] = -200.0; Fm.m[7] = 300.0;
            a[0].x = 300.0f; a[0].y = 200.0f;
        }
        for (i = 0; i < n; i++) {
            pr[i].a = (uint32_t)(i == 0 ? 0 : lcg(&seed) % na);
            pr[i].b = (uint32_t)(lcg(&seed) % nb);
        }
        epr_features_ambiguity_config_default(&c);
        c.band = 1.0 + (double)(trial % 4) * 4.0;
        c.near = (double)(trial % 5);
        c.max_distance = trial % 2 ? 24 : 0;
        assert_int_equal(epr_features_ambiguity_workspace_size(nb, &bytes), EPR_OK);
        assert_true(bytes <= sizeof work);
        assert_int_equal(epr_features_ambiguous(&Fm, a, na, b, nb, pr, n, &c, work + 3, bytes, amb, &cnt), EPR_OK);
        for (i = 0; i < n; i++) {
            int r = amb_ref(&Fm, &a[pr[i].a], &b[pr[i].b], b, nb, &c);
            assert_int_equal(amb[i], r);
            want += (size_t)r;
        }
        assert_int_equal(cnt, want);
        flagged += want;
        tested += n;
    }
    assert_true(flagged > tested / 10 && flagged < tested - tested / 10);   /* both answers exercised */
}

/* Every status of epr_features_ambiguous and its size query. */
static void test_ambiguity_statuses(void **state)
{
    static epr_feature a[2], b[2];
    static uint8_t work[4096];
    epr_features_pair pr[1] = {{0, 1, 0}};
    epr_features_ambiguity_config c, d;
    epr_mat3 Fb = k_rows_F;
    uint8_t amb[1];
    size_t n = 7, bytes = 0;
    (void)state;
    memset(a, 0, sizeof a);
    memset(b, 0, sizeof b);
    assert_int_equal(epr_features_ambiguity_config_default(NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_ambiguity_config_default(&d), EPR_OK);
    assert_true(d.band == 10.0 && d.near == 4.0 && d.ratio == 0.8 && d.max_distance == 24);
    assert_int_equal(epr_features_ambiguity_workspace_size(2, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_ambiguity_workspace_size(EPR_FEATURES_MAX_FEATURES + 1, &bytes), EPR_ERR_SIZE);
    assert_int_equal(epr_features_ambiguity_workspace_size(2, &bytes), EPR_OK);
#define AMB(F_, a_, na_, b_, nb_, p_, np_, c_, w_, wb_, o_) \
    epr_features_ambiguous(F_, a_, na_, b_, nb_, p_, np_, c_, w_, wb_, o_, &n)
    assert_int_equal(epr_features_ambiguous(&k_rows_F, a, 2, b, 2, pr, 1, NULL, work, bytes, amb, NULL), EPR_ERR_NULL);
    assert_int_equal(AMB(NULL, a, 2, b, 2, pr, 1, NULL, work, bytes, amb), EPR_ERR_NULL);
    assert_int_equal(n, 0);
    assert_int_equal(AMB(&k_rows_F, NULL, 2, b, 2, pr, 1, NULL, work, bytes, amb), EPR_ERR_NULL);
    assert_int_equal(AMB(&k_rows_F, a, 2, NULL, 2, pr, 1, NULL, work, bytes, amb), EPR_ERR_NULL);
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, NULL, 1, NULL, work, bytes, amb), EPR_ERR_NULL);
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, NULL, NULL, bytes, amb), EPR_ERR_NULL);
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, NULL, work, bytes, NULL), EPR_ERR_NULL);
    assert_int_equal(AMB(&k_rows_F, a, EPR_FEATURES_MAX_FEATURES + 1, b, 2, pr, 1, NULL, work, bytes, amb),
                     EPR_ERR_SIZE);
    assert_int_equal(AMB(&k_rows_F, a, 2, b, EPR_FEATURES_MAX_FEATURES + 1, pr, 1, NULL, work, bytes, amb),
                     EPR_ERR_SIZE);
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, EPR_FEATURES_MAX_FEATURES + 1, NULL, work, bytes, amb),
                     EPR_ERR_SIZE);
    Fb.m[4] = NAN;
    assert_int_equal(AMB(&Fb, a, 2, b, 2, pr, 1, NULL, work, bytes, amb), EPR_ERR_NOT_FINITE);
    memset(Fb.m, 0, sizeof Fb.m);
    assert_int_equal(AMB(&Fb, a, 2, b, 2, pr, 1, NULL, work, bytes, amb), EPR_ERR_RANK);
    b[1].y = INFINITY;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, NULL, work, bytes, amb), EPR_ERR_NOT_FINITE);
    b[1].y = 0;
    c = d; c.band = NAN;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, &c, work, bytes, amb), EPR_ERR_NOT_FINITE);
    c = d; c.near = INFINITY;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, &c, work, bytes, amb), EPR_ERR_NOT_FINITE);
    c = d; c.ratio = NAN;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, &c, work, bytes, amb), EPR_ERR_NOT_FINITE);
    c = d; c.band = 0.0;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, &c, work, bytes, amb), EPR_ERR_ARG);
    c = d; c.near = -1.0;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, &c, work, bytes, amb), EPR_ERR_ARG);
    c = d; c.ratio = 1.5;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, &c, work, bytes, amb), EPR_ERR_ARG);
    c = d; c.max_distance = 257;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, &c, work, bytes, amb), EPR_ERR_ARG);
    c = d; c.max_distance = -1;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, &c, work, bytes, amb), EPR_ERR_ARG);
    pr[0].b = 2;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, NULL, work, bytes, amb), EPR_ERR_ARG);
    pr[0].b = 1; pr[0].a = 2;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, NULL, work, bytes, amb), EPR_ERR_ARG);
    pr[0].a = 0;
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, NULL, work, bytes - 1, amb), EPR_ERR_WORKSPACE);
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 2, pr, 1, NULL, work, bytes, amb), EPR_OK);
    assert_int_equal(AMB(&k_rows_F, a, 2, b, 0, pr, 0, NULL, work, bytes, amb), EPR_OK);
    assert_int_equal(n, 0);
#undef AMB
}

/* Random features and F of three kinds (lines mostly horizontal, mostly
 * vertical, through an epipole inside the image, a left feature on the
 * epipole): the grid matcher gives exactly the pairs and positions of the
 * plain one, at every capacity tried; its statuses. */
static void test_guided_grid_same(void **state)
{
    static epr_feature a[MAXF], b[MAXF];
    static epr_features_pair got[MAXF], want[MAXF];
    static epr_match mg[MAXF], mw[MAXF];
    static uint8_t work[40 * MAXF + 1024];
    uint32_t seed = 777u;
    size_t total = 0, bytes = 0, n, nw;
    int trial;
    (void)state;
    for (trial = 0; trial < 60; trial++) {
        epr_mat3 Fm;
        epr_features_guided_config gc;
        size_t i, k, na = 50 + lcg(&seed) % 400, nb = 1 + lcg(&seed) % 450, cap = trial % 5 ? MAXF : 7;
        for (i = 0; i < 9; i++) Fm.m[i] = ((double)(lcg(&seed) % 2001) - 1000.0) / 1000.0;
        if (trial % 3 == 0) { Fm.m[0] *= 1e-6; Fm.m[1] *= 1e-6; Fm.m[3] *= 1e-6; Fm.m[4] *= 1e-6;
                              Fm.m[2] *= 1e-3; Fm.m[6] *= 1e-3; Fm.m[8] *= 1e-3; }
        if (trial % 3 == 1) { Fm.m[0] *= 1e-6; Fm.m[1] *= 1e-6; Fm.m[3] *= 1e-6; Fm.m[4] *= 1e-6;
                              Fm.m[5] *= 1e-3; Fm.m[7] *= 1e-3; Fm.m[8] *= 1e-3; }
        for (i = 0; i < MAXF; i++) {
            for (k = 0; k < 2; k++) {
                epr_feature *f = k ? &b[i] : &a[i];
                int c;
                f->x = (float)(lcg(&seed) % 64000) / 100.0f;
                f->y = (float)(lcg(&seed) % 48000) / 100.0f;
                for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++)
                    f->desc[c] = (uint8_t)(c < 26 ? ((i % 6u) * 41u + (unsigned)c) & 0xFF : lcg(&seed) & 0xFF);
            }
        }
        if (trial % 3 == 2) {   /* F = [e]x with e = (300, 200): the left feature 0 sits on it */
            memset(Fm.m, 0, sizeof Fm.m);
            Fm.m[1] = -1.0; Fm.m[2] = 200.0; Fm.m[3] = 1.0; Fm.m[5] = -300.0; Fm.m[6] = -200.0; Fm.m[7] = 300.0;
            a[0].x = 300.0f; a[0].y = 200.0f;
        }
        epr_features_guided_config_default(&gc);
        gc.tolerance = 0.5 + (double)(trial % 4);
        assert_int_equal(epr_features_guided_workspace_size(nb, &bytes), EPR_OK);
        assert_true(bytes <= sizeof work);
        assert_int_equal(epr_features_match_guided(&Fm, a, na, b, nb, &gc, mw, want, cap, &nw), EPR_OK);
        /* misaligned on purpose */
        assert_int_equal(epr_features_match_guided_grid(&Fm, a, na, b, nb, &gc, work + 1, bytes, mg, got, cap, &n),
                         EPR_OK);
        assert_int_equal(n, nw);
        assert_memory_equal(got, want, n * sizeof *got);
        assert_memory_equal(mg, mw, n * sizeof *mg);
        total += n;
    }
    {   /* dense: 4000 right features, small cells, a tight band across the cells */
        static epr_feature bb[4000];
        static epr_features_pair g2[MAXF], w2[MAXF];
        static uint8_t wk[4000 * 40 + 1024];
        epr_mat3 Fe = {{0, 0, 1, 0, 0, -1, -1, 1, 0}};   /* [(1, 1, 0)]x: parallel lines at 45 deg */
        epr_features_guided_config gc;
        size_t i;
        int c;
        for (i = 0; i < 4000; i++) {
            bb[i].x = (float)(lcg(&seed) % 64000) / 100.0f;
            bb[i].y = (float)(lcg(&seed) % 48000) / 100.0f;
            for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++)
                bb[i].desc[c] = (uint8_t)(c < 30 ? ((i % 6u) * 41u + (unsigned)c) & 0xFF : lcg(&seed) & 0xFF);
        }
        /* bb[i], i < MAXF, carries a[i]'s (otherwise unique) descriptor at
         * 0.97 tolerance (Sampson) off a[i]'s epipolar line, across it:
         * a grid cell skipped loses a match. */
        for (i = 0; i < MAXF; i++) {
            const double *f = Fe.m;
            double l0 = f[0] * a[i].x + f[1] * a[i].y + f[2], l1 = f[3] * a[i].x + f[4] * a[i].y + f[5];
            double l2 = f[6] * a[i].x + f[7] * a[i].y + f[8], ln = sqrt(l0 * l0 + l1 * l1), t = 0.0;
            double px = 320.0 - l0 * (l0 * 320.0 + l1 * 240.0 + l2) / (ln * ln);
            double py = 240.0 - l1 * (l0 * 320.0 + l1 * 240.0 + l2) / (ln * ln);
            double g0 = f[0] * px + f[3] * py + f[6], g1 = f[1] * px + f[4] * py + f[7];
            for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++) a[i].desc[c] = (uint8_t)lcg(&seed);
            if (!(ln > 0.0)) continue;
            t = 0.97 * 3.0 * sqrt(ln * ln + g0 * g0 + g1 * g1) / ln;
            bb[i].x = (float)(px + t * l0 / ln);
            bb[i].y = (float)(py + t * l1 / ln);
            memcpy(bb[i].desc, a[i].desc, sizeof bb[i].desc);
        }
        epr_features_guided_config_default(&gc);
        gc.tolerance = 3.0;
        assert_int_equal(epr_features_guided_workspace_size(4000, &bytes), EPR_OK);
        assert_true(bytes <= sizeof wk);
        assert_int_equal(epr_features_match_guided(&Fe, a, MAXF, bb, 4000, &gc, NULL, w2, MAXF, &nw), EPR_OK);
        assert_int_equal(epr_features_match_guided_grid(&Fe, a, MAXF, bb, 4000, &gc, wk, bytes, NULL, g2, MAXF, &n),
                         EPR_OK);
        assert_int_equal(n, nw);
        assert_memory_equal(g2, w2, n * sizeof *g2);
        printf("dense grid: %zu matches of %d planted\n", n, MAXF);
        assert_true(n > MAXF * 9 / 10);
        total += n;
    }
    printf("guided grid against the plain scan: %zu matches over 60 trials\n", total);
    assert_true(total > 1000);
    assert_int_equal(epr_features_guided_workspace_size(10, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_guided_workspace_size(EPR_FEATURES_MAX_FEATURES + 1u, &bytes), EPR_ERR_SIZE);
    assert_int_equal(epr_features_guided_workspace_size(10, &bytes), EPR_OK);
    assert_int_equal(epr_features_match_guided_grid(&k_rows_F, a, 5, b, 10, NULL, work, bytes - 1, NULL, got,
                                                    MAXF, &n), EPR_ERR_WORKSPACE);
    assert_int_equal(epr_features_match_guided_grid(&k_rows_F, a, 5, b, 10, NULL, NULL, bytes, NULL, got,
                                                    MAXF, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided_grid(&k_rows_F, a, 5, b, 10, NULL, work, bytes, NULL, NULL,
                                                    MAXF, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided_grid(&k_rows_F, a, 5, b, 10, NULL, work, bytes, NULL, got,
                                                    MAXF, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided_grid(NULL, a, 5, b, 10, NULL, work, bytes, NULL, got, MAXF, &n),
                     EPR_ERR_NULL);
    b[3].x = NAN;
    assert_int_equal(epr_features_match_guided_grid(&k_rows_F, a, 5, b, 10, NULL, work, bytes, NULL, got,
                                                    MAXF, &n), EPR_ERR_NOT_FINITE);
    assert_int_equal(n, 0);
    b[3].x = 1e30f;   /* finite but far: every feature is a candidate, still OK */
    assert_int_equal(epr_features_match_guided_grid(&k_rows_F, a, 5, b, 10, NULL, work, bytes, NULL, got,
                                                    MAXF, &n), EPR_OK);
    assert_int_equal(epr_features_match_guided_grid(&k_rows_F, a, 5, b, 0, NULL, work, bytes, NULL, got,
                                                    MAXF, &n), EPR_OK);
    assert_int_equal(n, 0);
}

/* The column-keeping scans (epr_features_nearest_cols) of every kernel
 * against the portable one's columns, started from columns whose best
 * is often equal to the distance (ties: the earlier query stays). */
static void nearest_cols_same(int trial, const uint64_t q[4], const epr_feature *set, size_t n, size_t ia,
                              uint32_t a1, uint32_t a2, const int hw[3])
{
    static uint32_t d0[304], i0[304], dk[304], ik[304];
    static const int kernels[] = {EPR_FEATURES_KERNEL_POPCNT, EPR_FEATURES_KERNEL_AVX2,
                                  EPR_FEATURES_KERNEL_AVX512};
    uint32_t b1, b2, seed = (uint32_t)trial * 31u + 7u;
    epr_fcols c0 = {d0, i0, (uint32_t)trial}, ck = {dk, ik, (uint32_t)trial};
    size_t j, ib;
    int k;
    for (j = 0; j < n; j++) {
        uint32_t h = epr_features_hamming_w(q, set[j].desc), r = lcg(&seed) % 3u;
        d0[j] = h + r > 0 ? h + r - 1u : 0u;   /* one less, equal, one more (at most 257) */
        i0[j] = (uint32_t)j;
    }
    memcpy(dk, d0, sizeof d0);
    memcpy(ik, i0, sizeof i0);
    ib = epr_features_nearest_cols(EPR_FEATURES_KERNEL_PORTABLE, q, set, n, &b1, &b2, &c0);
    assert_int_equal(ia, ib);
    assert_int_equal(a1, b1);
    assert_int_equal(a2, b2);
    for (k = 0; k < 3; k++) {
        uint32_t dd[304], ii[304];
        if (!hw[k]) continue;
        memcpy(dd, dk, sizeof dd);
        memcpy(ii, ik, sizeof ii);
        ck.d = dd;
        ck.i = ii;
        ib = epr_features_nearest_cols(kernels[k], q, set, n, &b1, &b2, &ck);
        assert_int_equal(ia, ib);
        assert_int_equal(a1, b1);
        assert_int_equal(a2, b2);
        assert_memory_equal(dd, d0, n * sizeof *dd);
        assert_memory_equal(ii, i0, n * sizeof *ii);
    }
}

/* A right feature at Sampson distance tol (1 + rel) from a's epipolar line
 * under F, near (px, py): a step along the line's normal, the |F^T x1|
 * term fixed by a few iterations (its float position then lands within
 * rounding of that distance). Returns 0 when a has no line. */
static int plant_at(const epr_mat3 *Fm, const epr_feature *a, double px, double py, double tol, double rel,
                    epr_feature *out)
{
    const double *f = Fm->m;
    double l0 = f[0] * a->x + f[1] * a->y + f[2], l1 = f[3] * a->x + f[4] * a->y + f[5];
    double l2 = f[6] * a->x + f[7] * a->y + f[8], ln = sqrt(l0 * l0 + l1 * l1), t = 0.0, x, y;
    int it;
    if (!(ln > 1e-12))
        return 0;
    x = px - l0 * (l0 * px + l1 * py + l2) / (ln * ln);   /* on the line */
    y = py - l1 * (l0 * px + l1 * py + l2) / (ln * ln);
    for (it = 0; it < 4; it++) {
        double qx = x + t * l0 / ln, qy = y + t * l1 / ln;
        double g0 = f[0] * qx + f[3] * qy + f[6], g1 = f[1] * qx + f[4] * qy + f[7];
        t = tol * (1.0 + rel) * sqrt(ln * ln + g0 * g0 + g1 * g1) / ln;
    }
    out->x = (float)(x + t * l0 / ln);
    out->y = (float)(y + t * l1 / ln);
    return 1;
}

/* Property: the strip search of epr_features_match_guided_grid gives
 * exactly the plain scan's pairs on seeded random F (lines of every
 * direction, |F^T x1| terms from vanishing to dominant) with half of the
 * right features planted at the band's edge (Sampson distance tol (1 +
 * rel), rel from -1e-3 to 1e-3 and within float rounding of 0) of some
 * left feature, carrying that feature's descriptor with a few bits
 * flipped: a candidate missed or let in at the edge changes the pairs;
 * both equal the plain rule written out (guided_reference). */
static void test_guided_grid_band_edge(void **state)
{
    static epr_feature a[MAXF], b[MAXF];
    static epr_features_pair got[MAXF], want[MAXF];
    static epr_match mg[MAXF], mw[MAXF];
    static uint8_t work[40 * MAXF + 1024];
    static const double rels[6] = {-1e-3, -1e-7, 0.0, 1e-9, 1e-7, 1e-3};
    uint32_t seed = 4242u;
    size_t total = 0, planted = 0, bytes = 0, n, nw;
    int trial;
    (void)state;
    for (trial = 0; trial < 80; trial++) {
        epr_mat3 Fm;
        epr_features_guided_config gc;
        size_t i, na = 100 + lcg(&seed) % 300, nb = 100 + lcg(&seed) % 400;
        int c;
        for (i = 0; i < 9; i++) Fm.m[i] = ((double)(lcg(&seed) % 2001) - 1000.0) / 1000.0;
        for (i = 0; i < 4; i++)   /* the quadratic terms: from dominant to tiny */
            Fm.m[i < 2 ? i : i + 1] *= trial % 4 == 0 ? 1e-2 : (trial % 4 == 1 ? 1e-4 : 1e-6);
        Fm.m[2 + 3 * (trial % 3)] *= trial % 2 ? 1e-3 : 1.0;
        if (trial % 5 == 4)   /* one line for every left feature, |F^T x1| ~ 1e-6 |l|: the edge at tol px */
            for (i = 0; i < 9; i++) Fm.m[i] *= i % 3 == 2 ? 1.0 : 1e-9;
        for (i = 0; i < na; i++) {
            a[i].x = (float)(lcg(&seed) % 64000) / 100.0f;
            a[i].y = (float)(lcg(&seed) % 48000) / 100.0f;
            for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++) a[i].desc[c] = (uint8_t)lcg(&seed);
        }
        for (i = 0; i < nb; i++) {
            size_t k = lcg(&seed) % na;
            b[i].x = (float)(lcg(&seed) % 64000) / 100.0f;
            b[i].y = (float)(lcg(&seed) % 48000) / 100.0f;
            for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++) b[i].desc[c] = (uint8_t)lcg(&seed);
            if (i % 2 == 0 && plant_at(&Fm, &a[k], b[i].x, b[i].y, 0.5 + (double)(trial % 3),
                                       rels[lcg(&seed) % 6], &b[i])) {
                memcpy(b[i].desc, a[k].desc, sizeof b[i].desc);
                b[i].desc[lcg(&seed) % EPR_FEATURES_DESC_BYTES] ^= (uint8_t)(1u << (lcg(&seed) % 8));
                planted++;
            }
        }
        epr_features_guided_config_default(&gc);
        gc.tolerance = 0.5 + (double)(trial % 3);
        assert_int_equal(epr_features_guided_workspace_size(nb, &bytes), EPR_OK);
        assert_true(bytes <= sizeof work);
        assert_int_equal(epr_features_match_guided(&Fm, a, na, b, nb, &gc, mw, want, MAXF, &nw), EPR_OK);
        assert_int_equal(epr_features_match_guided_grid(&Fm, a, na, b, nb, &gc, work + (trial % 8), bytes, mg, got,
                                                        MAXF, &n), EPR_OK);
        assert_int_equal(n, nw);
        assert_memory_equal(got, want, n * sizeof *got);
        assert_memory_equal(mg, mw, n * sizeof *mg);
        assert_int_equal(guided_reference(&Fm, a, na, b, nb, gc.tolerance, want), n);   /* the plain rule */
        for (i = 0; i < n; i++) {
            assert_int_equal(got[i].a, want[i].a);
            assert_int_equal(got[i].b, want[i].b);
            assert_int_equal(got[i].distance, want[i].distance);
        }
        total += n;
    }
    printf("guided grid at the band's edge: %zu matches over 80 trials, %zu right features planted\n", total,
           planted);
    assert_true(total > 2000 && planted > 10000);
}

/* The POPCNT, AVX2 and AVX-512 scans (when this build and CPU have them) against
 * the portable one: the same nearest (ties: the lowest index), distance
 * and second best, on sets with many equal distances and every length
 * modulo 8 (the AVX2 scan's groups and tail); the kernel choice. */
static void test_nearest_kernels(void **state)
{
    static epr_feature set[304];   /* n up to 49 * 6 + 7 */
    static const int kernels[] = {EPR_FEATURES_KERNEL_POPCNT, EPR_FEATURES_KERNEL_AVX2,
                                  EPR_FEATURES_KERNEL_AVX512};
    uint32_t seed = 4242u;
    int trial, c, k, hw[3];
    (void)state;
    for (k = 0; k < 3; k++) {
        hw[k] = epr_features_kernel_available(kernels[k]);
        printf("kernel %d %s\n", kernels[k], hw[k] ? "available: compared with the portable one" : "not available");
    }
    assert_true(epr_features_kernel_available(EPR_FEATURES_KERNEL_PORTABLE));
    assert_false(epr_features_kernel_available(99));
    assert_int_equal(epr_features_kernel_best(),
                     hw[2] ? EPR_FEATURES_KERNEL_AVX512
                           : (hw[1] ? EPR_FEATURES_KERNEL_AVX2
                                    : (hw[0] ? EPR_FEATURES_KERNEL_POPCNT : EPR_FEATURES_KERNEL_PORTABLE)));
    for (trial = 0; trial < 400; trial++) {
        uint64_t q[4];
        uint8_t qd[EPR_FEATURES_DESC_BYTES];
        uint32_t a1, a2, b1, b2;
        size_t i, n = (size_t)(trial % 50) * 6 + (size_t)(trial / 50) % 8, ia, ib;
        for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++) qd[c] = (uint8_t)lcg(&seed);
        for (i = 0; i < n; i++)   /* few distinct descriptors: ties; trial % 4 == 3: far ones first */
            for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++)
                set[i].desc[c] = (uint8_t)(qd[c] ^ (trial % 4 == 3 && i < n / 2 ? lcg(&seed) | 0x81u
                                           : (c < 2 ? (lcg(&seed) % 4u) : (trial & 1 ? 0u : lcg(&seed)))));
        epr_features_desc_words(qd, q);
        ia = epr_features_nearest(EPR_FEATURES_KERNEL_PORTABLE, q, set, n, &a1, &a2);
        if (n == 0) { assert_int_equal(a1, 257); assert_int_equal(a2, 257); }
        for (k = 0; k < 3; k++) {
            if (!hw[k]) continue;
            ib = epr_features_nearest(kernels[k], q, set, n, &b1, &b2);
            assert_int_equal(ia, ib);
            assert_int_equal(a1, b1);
            assert_int_equal(a2, b2);
        }
        nearest_cols_same(trial, q, set, n, ia, a1, a2, hw);
    }
}

/* epr_features_match_work against epr_features_match: the same matches
 * and pairs on seeded sets with many equal distances (near-copies of a
 * few descriptors: ties in both directions), every length modulo 8, a
 * capacity that cuts the output, mutual on and off, loose and strict
 * ratios; then its statuses. */
static void test_match_work_same(void **state)
{
    static epr_feature a[203], b[203];
    static epr_match m1[203], m2[203];
    static epr_features_pair p1[203], p2[203];
    static uint8_t work[8 * 406 + 31];
    uint32_t seed = 777u;
    size_t total = 0, bytes = 0, n1, n2;
    int trial;
    (void)state;
    for (trial = 0; trial < 300; trial++) {
        epr_features_match_config mc;
        size_t i, c, na = (size_t)(trial * 7) % 203, nb = (size_t)(trial * 13 + 5) % 203, cap;
        for (i = 0; i < na || i < nb; i++)
            for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++) {
                uint8_t base = (uint8_t)((i % 5u) * 41u + c * 7u);
                if (i < na) a[i].desc[c] = (uint8_t)(base ^ (c < 3 ? lcg(&seed) % 8u : 0u));
                if (i < nb) b[i].desc[c] = (uint8_t)(base ^ (c < 3 ? lcg(&seed) % 8u : (trial & 1) * lcg(&seed)));
            }
        for (i = 0; i < 203; i++) {
            a[i].x = (float)i; a[i].y = 1.0f;
            b[i].x = (float)i; b[i].y = 2.0f;
        }
        epr_features_match_config_default(&mc);
        mc.mutual = trial % 5 != 4;
        mc.ratio = trial % 3 == 0 ? 1.0 : 0.8;
        mc.max_distance = trial % 7 == 0 ? 256 : 64;
        cap = trial % 11 == 0 ? 3 : 203;
        assert_int_equal(epr_features_match_workspace_size(na, nb, &bytes), EPR_OK);
        assert_true(bytes <= sizeof work);
        assert_int_equal(epr_features_match(a, na, b, nb, &mc, m1, p1, cap, &n1), EPR_OK);
        assert_int_equal(epr_features_match_work(a, na, b, nb, &mc, work + trial % 4, bytes, m2, p2, cap, &n2),
                         EPR_OK);
        assert_int_equal(n1, n2);
        assert_memory_equal(m1, m2, n1 * sizeof *m1);
        assert_memory_equal(p1, p2, n1 * sizeof *p1);
        total += n1;
    }
    printf("match with a workspace: the same %zu matches over 300 sets\n", total);
    assert_true(total > 1000);
    assert_int_equal(epr_features_match_workspace_size(10, 20, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_workspace_size(EPR_FEATURES_MAX_FEATURES + 1u, 2, &bytes), EPR_ERR_SIZE);
    assert_int_equal(epr_features_match_workspace_size(2, EPR_FEATURES_MAX_FEATURES + 1u, &bytes), EPR_ERR_SIZE);
    assert_int_equal(epr_features_match_workspace_size(10, 20, &bytes), EPR_OK);
    assert_int_equal(bytes, 31 + 8 * 30);
    n2 = 9;
    assert_int_equal(epr_features_match_work(a, 10, b, 20, NULL, work, bytes - 1, m2, NULL, 8, &n2), EPR_ERR_WORKSPACE);
    assert_int_equal(n2, 0);
    assert_int_equal(epr_features_match_work(a, 10, b, 20, NULL, NULL, bytes, m2, NULL, 8, &n2), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_work(a, 10, b, 20, NULL, work, bytes, NULL, NULL, 8, &n2), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_work(a, 10, b, 20, NULL, work, bytes, m2, NULL, 8, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_work(NULL, 10, b, 20, NULL, work, bytes, m2, NULL, 8, &n2), EPR_ERR_NULL);
    a[3].x = NAN;
    assert_int_equal(epr_features_match_work(a, 10, b, 20, NULL, work, bytes, m2, NULL, 8, &n2), EPR_ERR_NOT_FINITE);
    a[3].x = 3.0f;
    assert_int_equal(epr_features_match_work(a, EPR_FEATURES_MAX_FEATURES + 1u, b, 20, NULL, work, bytes, m2, NULL, 8, &n2),
                     EPR_ERR_SIZE);
}

/* epr_features_match_part + epr_features_match_join: for 1..4 parts
 * (random cuts, empty parts included), the matches of
 * epr_features_match_work; then every status. */
static void match_parts_set(epr_feature *a, size_t na, epr_feature *b, size_t nb, uint32_t *seed, int trial)
{
    size_t i, c;
    for (i = 0; i < na || i < nb; i++)
        for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++) {
            uint8_t base = (uint8_t)((i % 5u) * 41u + c * 7u);
            if (i < na) a[i].desc[c] = (uint8_t)(base ^ (c < 3 ? lcg(seed) % 8u : 0u));
            if (i < nb) b[i].desc[c] = (uint8_t)(base ^ (c < 3 ? lcg(seed) % 8u : (trial & 1) * lcg(seed)));
        }
    for (i = 0; i < 203; i++) {
        a[i].x = (float)i; a[i].y = 1.0f;
        b[i].x = (float)i; b[i].y = 3.0f;
    }
}

static void test_match_parts_same(void **state)
{
    static epr_feature a[203], b[203];
    static epr_match m1[203], m2[203];
    static epr_features_pair p1[203], p2[203];
    static uint8_t work[4][8 * 406 + 32];
    void *w[4] = {work[0], work[1] + 1, work[2] + 2, work[3] + 3};
    epr_features_match_config mc;
    size_t n1, n2, bytes = 0, total = 0;
    uint32_t seed = 11;
    int trial;
    (void)state;
    for (trial = 0; trial < 200; trial++) {
        size_t na = (size_t)(trial * 7) % 203, nb = (size_t)(trial * 13 + 5) % 203, cut[5], k, parts = 1 + (size_t)trial % 4;
        match_parts_set(a, na, b, nb, &seed, trial);
        epr_features_match_config_default(&mc);
        mc.mutual = trial % 5 != 4;
        mc.ratio = trial % 3 == 0 ? 1.0 : 0.8;
        cut[0] = 0;
        cut[parts] = na;
        for (k = 1; k < parts; k++) cut[k] = cut[k - 1] + (na - cut[k - 1] ? lcg(&seed) % (na - cut[k - 1] + 1) : 0);
        assert_int_equal(epr_features_match_workspace_size(na, nb, &bytes), EPR_OK);
        assert_int_equal(epr_features_match_work(a, na, b, nb, &mc, w[0], bytes, m1, p1, 203, &n1), EPR_OK);
        for (k = parts; k-- > 0;)   /* any order of the scans */
            assert_int_equal(epr_features_match_part(a, na, cut[k], cut[k + 1] - cut[k], b, nb, &mc, w[k], bytes), EPR_OK);
        assert_int_equal(epr_features_match_join(a, na, b, nb, &mc, w, parts, bytes, m2, p2, 203, &n2), EPR_OK);
        assert_int_equal(n1, n2);
        assert_memory_equal(m1, m2, n1 * sizeof *m1);
        assert_memory_equal(p1, p2, n1 * sizeof *p1);
        total += n1;
    }
    printf("match in parts: the same %zu matches over 200 sets\n", total);
    assert_true(total > 500);
}

static void test_match_parts_status(void **state)
{
    static epr_feature a[203], b[203];
    static epr_match m[203];
    static uint8_t work[2][8 * 406 + 32];
    void *w[2] = {work[0], work[1]}, *wn[2] = {work[0], NULL}, *ws[2] = {work[1], work[0]};
    size_t n = 9, bytes = 0;
    uint32_t seed = 5;
    (void)state;
    match_parts_set(a, 100, b, 100, &seed, 0);
    assert_int_equal(epr_features_match_workspace_size(100, 100, &bytes), EPR_OK);
    assert_int_equal(epr_features_match_part(a, 100, 0, 40, b, 100, NULL, NULL, bytes), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_part(NULL, 100, 0, 40, b, 100, NULL, w[0], bytes), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_part(a, 100, 0, 40, NULL, 100, NULL, w[0], bytes), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_part(a, 100, 61, 40, b, 100, NULL, w[0], bytes), EPR_ERR_ARG);
    assert_int_equal(epr_features_match_part(a, 100, 101, 0, b, 100, NULL, w[0], bytes), EPR_ERR_ARG);
    assert_int_equal(epr_features_match_part(a, 100, 0, 40, b, 100, NULL, w[0], bytes - 1), EPR_ERR_WORKSPACE);
    assert_int_equal(epr_features_match_part(a, EPR_FEATURES_MAX_FEATURES + 1u, 0, 40, b, 100, NULL, w[0], bytes),
                     EPR_ERR_SIZE);
    a[3].x = NAN;
    assert_int_equal(epr_features_match_part(a, 100, 0, 40, b, 100, NULL, w[0], bytes), EPR_ERR_NOT_FINITE);
    a[3].x = 3.0f;
    memset(work, 0, sizeof work);
    /* unscanned works: not parts */
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, w, 2, bytes, m, NULL, 203, &n), EPR_ERR_ARG);
    assert_int_equal(n, 0);
    assert_int_equal(epr_features_match_part(a, 100, 0, 40, b, 100, NULL, w[0], bytes), EPR_OK);
    assert_int_equal(epr_features_match_part(a, 100, 40, 60, b, 100, NULL, w[1], bytes), EPR_OK);
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, w, 2, bytes, m, NULL, 203, &n), EPR_OK);
    assert_true(n > 0);
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, w, 2, bytes, m, NULL, 203, NULL), EPR_ERR_NULL);
    n = 9;
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, w, 2, bytes, NULL, NULL, 203, &n), EPR_ERR_NULL);
    assert_int_equal(n, 0);
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, NULL, 2, bytes, m, NULL, 203, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, wn, 2, bytes, m, NULL, 203, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_join(NULL, 100, b, 100, NULL, w, 2, bytes, m, NULL, 203, &n), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, w, 0, bytes, m, NULL, 203, &n), EPR_ERR_ARG);
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, w, 1, bytes, m, NULL, 203, &n), EPR_ERR_ARG);   /* a gap */
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, ws, 2, bytes, m, NULL, 203, &n), EPR_ERR_ARG);  /* order */
    assert_int_equal(epr_features_match_join(a, 99, b, 100, NULL, w, 2, bytes, m, NULL, 203, &n), EPR_ERR_ARG);    /* na */
    assert_int_equal(epr_features_match_join(a, 100, b, 99, NULL, w, 2, bytes, m, NULL, 203, &n), EPR_ERR_ARG);    /* nb */
    {
        epr_features_match_config mc;
        epr_features_match_config_default(&mc);
        mc.ratio = 0.7;   /* another config than the parts' */
        assert_int_equal(epr_features_match_join(a, 100, b, 100, &mc, w, 2, bytes, m, NULL, 203, &n), EPR_ERR_ARG);
        mc.ratio = 0.8;
        mc.max_distance = 63;
        assert_int_equal(epr_features_match_join(a, 100, b, 100, &mc, w, 2, bytes, m, NULL, 203, &n), EPR_ERR_ARG);
        mc.max_distance = 64;
        mc.mutual = false;
        assert_int_equal(epr_features_match_join(a, 100, b, 100, &mc, w, 2, bytes, m, NULL, 203, &n), EPR_ERR_ARG);
        mc.mutual = true;
        assert_int_equal(epr_features_match_join(a, 100, b, 100, &mc, w, 2, bytes, m, NULL, 203, &n), EPR_OK);
    }
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, w, 2, bytes - 1, m, NULL, 203, &n), EPR_ERR_WORKSPACE);
    b[7].y = INFINITY;
    assert_int_equal(epr_features_match_join(a, 100, b, 100, NULL, w, 2, bytes, m, NULL, 203, &n), EPR_ERR_NOT_FINITE);
    assert_int_equal(n, 0);
}

/* Seeded sets for the guided parts: right features on a few rows (lines
 * of k_rows_F, or spread under a random F), several left features copying
 * each right one's descriptor with 0..2 bits flipped, so that claims
 * conflict and often tie. */
static void guided_parts_set(epr_feature *a, size_t na, epr_feature *b, size_t nb, uint32_t *seed, int rows)
{
    size_t i;
    int c;
    for (i = 0; i < nb; i++) {
        b[i].x = (float)(lcg(seed) % 64000) / 100.0f;
        b[i].y = rows ? (float)(lcg(seed) % 6) * 40.0f : (float)(lcg(seed) % 48000) / 100.0f;
        for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++) b[i].desc[c] = (uint8_t)lcg(seed);
    }
    for (i = 0; i < na; i++) {
        size_t j = nb ? lcg(seed) % nb : 0, f, flips = lcg(seed) % 3;
        a[i].x = (float)(lcg(seed) % 64000) / 100.0f;
        a[i].y = nb ? b[j].y : 0.0f;
        if (!rows || !nb)
            a[i].y = (float)(lcg(seed) % 48000) / 100.0f;
        for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++) a[i].desc[c] = nb ? b[j].desc[c] : (uint8_t)lcg(seed);
        for (f = 0; f < flips; f++) a[i].desc[lcg(seed) % EPR_FEATURES_DESC_BYTES] ^= (uint8_t)(1u << (lcg(seed) % 8));
    }
}

/* Property: random cuts into 1..4 parts, scanned in any order, joined:
 * the output of one epr_features_match_guided_grid call (any capacity)
 * and, at full capacity, that of the plain reference rule (claims
 * resolved to the lowest distance, the earlier left feature on a tie). */
static void test_guided_parts_same(void **state)
{
    static epr_feature a[MAXF], b[MAXF];
    static epr_match m1[MAXF], m2[MAXF];
    static epr_features_pair p1[MAXF], p2[MAXF], pr[MAXF];
    static uint8_t work[4][48 * MAXF + 2048];
    void *w[4] = {work[0] + 3, work[1] + 1, work[2] + 2, work[3]};
    size_t n1, n2, bytes = 0, gbytes = 0, total = 0, ties = 0;
    uint32_t seed = 2027u;
    int trial;
    (void)state;
    for (trial = 0; trial < 150; trial++) {
        epr_mat3 Fm = k_rows_F;
        epr_features_guided_config gc;
        size_t i, k, na = (size_t)lcg(&seed) % 451, nb = (size_t)lcg(&seed) % 451, cut[5];
        size_t parts = 1 + (size_t)trial % 4, cap = trial % 5 == 3 ? 1 + lcg(&seed) % 20 : MAXF;
        int rows = trial % 3 != 2;
        guided_parts_set(a, na, b, nb, &seed, rows);
        if (!rows)
            for (i = 0; i < 9; i++) Fm.m[i] = ((double)(lcg(&seed) % 2001) - 1000.0) / 1000.0;
        epr_features_guided_config_default(&gc);
        cut[0] = 0;
        cut[parts] = na;
        for (k = 1; k < parts; k++) cut[k] = cut[k - 1] + lcg(&seed) % (na - cut[k - 1] + 1);
        assert_int_equal(epr_features_guided_part_workspace_size(na, nb, &bytes), EPR_OK);
        assert_int_equal(epr_features_guided_workspace_size(nb, &gbytes), EPR_OK);
        assert_true(bytes + 3 <= sizeof work[0] && bytes == 8 * na + 119 + gbytes);
        assert_int_equal(epr_features_match_guided_grid(&Fm, a, na, b, nb, &gc, w[0], gbytes, m1, p1, cap, &n1),
                         EPR_OK);
        for (k = parts; k-- > 0;)   /* any order of the parts */
            assert_int_equal(epr_features_match_guided_part(&Fm, a, na, cut[k], cut[k + 1] - cut[k], b, nb, &gc,
                                                            w[k], bytes), EPR_OK);
        n2 = 999;
        assert_int_equal(epr_features_match_guided_join(&Fm, a, na, b, nb, &gc, w, parts, bytes, m2, p2, cap, &n2),
                         EPR_OK);
        assert_int_equal(n1, n2);
        assert_memory_equal(p1, p2, n1 * sizeof *p1);
        assert_memory_equal(m1, m2, n1 * sizeof *m1);
        if (cap == MAXF) {
            size_t nr = guided_reference(&Fm, a, na, b, nb, gc.tolerance, pr);
            assert_int_equal(nr, n2);
            assert_memory_equal(pr, p2, nr * sizeof *pr);
        }
        for (i = 0; i + 1 < n2; i++)   /* left features claiming the same right one at one distance */
            for (k = 0; k < na && k < 64; k++)
                ties += k != p2[i].a && memcmp(a[k].desc, a[p2[i].a].desc, EPR_FEATURES_DESC_BYTES) == 0 &&
                        a[k].y == a[p2[i].a].y && rows;
        total += n1;
    }
    printf("guided in parts: the same %zu matches over 150 sets (%zu equal-descriptor rivals)\n", total, ties);
    assert_true(total > 2000);
    assert_true(ties > 10);
}

static void test_guided_parts_status(void **state)
{
    static epr_feature a[100], b[100];
    static epr_features_pair p[100];
    static uint8_t work[3][48 * 100 + 2048];
    epr_mat3 Fz, Fn = k_rows_F;
    epr_features_guided_config gc;
    void *w[2] = {work[0], work[1]}, *wn[2] = {work[0], NULL}, *ws[2] = {work[1], work[0]};
    size_t n = 9, bytes = 0;
    uint32_t seed = 5;
    (void)state;
    memset(&Fz, 0, sizeof Fz);
    Fn.m[4] = NAN;
    guided_parts_set(a, 100, b, 100, &seed, 1);
    assert_int_equal(epr_features_guided_part_workspace_size(100, 100, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_guided_part_workspace_size(EPR_FEATURES_MAX_FEATURES + 1u, 100, &bytes), EPR_ERR_SIZE);
    assert_int_equal(epr_features_guided_part_workspace_size(100, EPR_FEATURES_MAX_FEATURES + 1u, &bytes), EPR_ERR_SIZE);
    assert_int_equal(epr_features_guided_part_workspace_size(100, 100, &bytes), EPR_OK);
    assert_true(bytes <= sizeof work[0]);
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, 100, 0, 40, b, 100, NULL, NULL, bytes), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided_part(NULL, a, 100, 0, 40, b, 100, NULL, w[0], bytes), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, NULL, 100, 0, 40, b, 100, NULL, w[0], bytes), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, 100, 0, 40, NULL, 100, NULL, w[0], bytes), EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, 100, 61, 40, b, 100, NULL, w[0], bytes), EPR_ERR_ARG);
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, 100, 101, 0, b, 100, NULL, w[0], bytes), EPR_ERR_ARG);
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, 100, 0, 40, b, 100, NULL, w[0], bytes - 1),
                     EPR_ERR_WORKSPACE);
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, EPR_FEATURES_MAX_FEATURES + 1u, 0, 40, b, 100, NULL,
                                                    w[0], bytes), EPR_ERR_SIZE);
    assert_int_equal(epr_features_match_guided_part(&Fn, a, 100, 0, 40, b, 100, NULL, w[0], bytes), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_features_match_guided_part(&Fz, a, 100, 0, 40, b, 100, NULL, w[0], bytes), EPR_ERR_RANK);
    epr_features_guided_config_default(&gc);
    gc.tolerance = NAN;
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, 100, 0, 40, b, 100, &gc, w[0], bytes), EPR_ERR_NOT_FINITE);
    gc.tolerance = 2.0;
    gc.ratio = 0.0;
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, 100, 0, 40, b, 100, &gc, w[0], bytes), EPR_ERR_ARG);
    gc.ratio = 0.8;
    a[3].x = NAN;
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, 100, 0, 40, b, 100, NULL, w[0], bytes), EPR_ERR_NOT_FINITE);
    a[3].x = 3.0f;
    memset(work, 0, sizeof work);
    /* unscanned works: not parts */
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, w, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_ARG);
    assert_int_equal(n, 0);
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, 100, 0, 40, b, 100, NULL, w[0], bytes), EPR_OK);
    assert_int_equal(epr_features_match_guided_part(&k_rows_F, a, 100, 40, 60, b, 100, NULL, w[1], bytes), EPR_OK);
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, w, 2, bytes, NULL, p, 100, &n), EPR_OK);
    assert_true(n > 0);
    n = 9;
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, w, 2, bytes, NULL, p, 100, NULL),
                     EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, w, 2, bytes, NULL, NULL, 100, &n),
                     EPR_ERR_NULL);
    assert_int_equal(n, 0);
    n = 9;
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, NULL, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_NULL);
    assert_int_equal(n, 0);
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, wn, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided_join(NULL, a, 100, b, 100, NULL, w, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_NULL);
    assert_int_equal(epr_features_match_guided_join(&Fn, a, 100, b, 100, NULL, w, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_features_match_guided_join(&Fz, a, 100, b, 100, NULL, w, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_RANK);
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, w, 2, bytes - 1, NULL, p, 100, &n),
                     EPR_ERR_WORKSPACE);
    n = 9;
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, w, 0, bytes, NULL, p, 100, &n),
                     EPR_ERR_ARG);
    assert_int_equal(n, 0);
    /* out of order, a part missing, another na, nb, cfg or F */
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, ws, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_ARG);
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, w, 1, bytes, NULL, p, 100, &n),
                     EPR_ERR_ARG);
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 99, b, 100, NULL, w, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_ARG);
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 99, NULL, w, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_ARG);
    gc.max_distance = 63;
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, &gc, w, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_ARG);
    gc.max_distance = 64;
    gc.tolerance = 2.5;
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, &gc, w, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_ARG);
    gc.tolerance = 2.0;
    gc.ratio = 0.75;
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, &gc, w, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_ARG);
    gc.ratio = 0.8;
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, &gc, w, 2, bytes, NULL, p, 100, &n), EPR_OK);
    Fz = k_rows_F;
    Fz.m[5] = -2.0;
    assert_int_equal(epr_features_match_guided_join(&Fz, a, 100, b, 100, NULL, w, 2, bytes, NULL, p, 100, &n), EPR_ERR_ARG);
    assert_int_equal(n, 0);
    a[7].y = NAN;
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, 100, b, 100, NULL, w, 2, bytes, NULL, p, 100, &n),
                     EPR_ERR_NOT_FINITE);
    a[7].y = 0.0f;
    assert_int_equal(epr_features_match_guided_join(&k_rows_F, a, EPR_FEATURES_MAX_FEATURES + 1u, b, 100, NULL, w, 2,
                                                    bytes, NULL, p, 100, &n), EPR_ERR_SIZE);
    (void)work[2];
}

/* ---- epr_features_refine ---- */

/* Refine the descriptor matches of the texture and its warp by Hm; the
 * mean error (px, against Hm) of the matches correct to tol before and
 * after (kept ones), how many wrong ones (> 3 tol) were kept. */
typedef struct refine_stats {
    size_t matches, correct, kept_correct, wrong, kept_wrong;
    double before, after;
} refine_stats;

static refine_stats run_refine(const epr_mat3 *Hm, double tol, const epr_features_refine_config *rc)
{
    static uint8_t a[W * H], b[W * H], t[W * H];
    static epr_feature fa[MAXF], fb[MAXF];
    static epr_match m[MAXF], r[MAXF];
    static epr_features_pair pr[MAXF];
    static float lin[4 * MAXF], ncc[MAXF];
    static uint8_t kept[MAXF];
    epr_features_gray ga = {a, W, W, H}, gb = {b, W, W, H};
    refine_stats rs;
    void *work = work_buffer();
    size_t na, nb, i, nk;
    memset(&rs, 0, sizeof rs);
    kat_features_texture(777u, W, H, a, t);
    assert_int_equal(kat_features_warp(Hm, a, W, H, b, W, H, work, WORK_BYTES), EPR_OK);
    assert_int_equal(epr_features_detect_frame(NULL, a, W, W, H, work, WORK_BYTES, fa, MAXF, &na), EPR_OK);
    assert_int_equal(epr_features_detect_frame(NULL, b, W, W, H, work, WORK_BYTES, fb, MAXF, &nb), EPR_OK);
    assert_int_equal(epr_features_match(fa, na, fb, nb, NULL, m, pr, MAXF, &rs.matches), EPR_OK);
    for (i = 0; i < rs.matches; i++)
        assert_int_equal(epr_features_refine_start(NULL, &fa[pr[i].a], &fb[pr[i].b], lin + 4 * i), EPR_OK);
    assert_int_equal(epr_features_refine(rc, &ga, &gb, m, lin, rs.matches, work, WORK_BYTES, r, ncc, kept, &nk),
                     EPR_OK);
    for (i = 0; i < rs.matches; i++) {
        double u, v, e0, e1;
        apply(Hm, m[i].x0, m[i].y0, &u, &v);
        e0 = hypot(u - m[i].x1, v - m[i].y1);
        e1 = hypot(u - r[i].x1, v - r[i].y1);
        assert_true(r[i].x0 == m[i].x0 && r[i].y0 == m[i].y0);
        if (!kept[i]) assert_true(r[i].x1 == m[i].x1 && r[i].y1 == m[i].y1);
        if (e0 > 3.0 * tol) {
            rs.wrong++;
            rs.kept_wrong += kept[i];
        } else if (e0 <= tol) {
            rs.correct++;
            rs.before += e0;
            if (kept[i]) {
                rs.kept_correct++;
                rs.after += e1;
            }
        }
    }
    rs.before /= rs.correct ? (double)rs.correct : 1.0;
    rs.after /= rs.kept_correct ? (double)rs.kept_correct : 1.0;
    free(work);
    return rs;
}

/* The alignment lowers the position error of the true matches (quadratic
 * fit: 0.37-0.87 px mean here) to at most 0.15 px (0.05-0.14 measured)
 * and at most the case's fraction, and keeps 95% of them or more. */
static void test_refine_lowers_error(void **state)
{
    /* rotation deg, zoom; floors: error ratio after/before at most, kept
     * fraction of the correct matches at least */
    static const double cases[][4] = {{0, 1, 0.4, 0.95}, {10, 1, 0.25, 0.95}, {30, 1, 0.15, 0.95},
                                      {0, 1.5, 0.15, 0.95}, {15, 1.25, 0.15, 0.95}, {0, 2, 0.1, 0.95}};
    size_t k;
    int bad = 0;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        epr_mat3 Hm;
        refine_stats rs;
        similarity(cases[k][0], cases[k][1], &Hm);
        Hm.m[2] += 0.37;   /* and a sub-pixel shift */
        Hm.m[5] -= 0.61;
        rs = run_refine(&Hm, 2.0 * (cases[k][1] > 1 ? cases[k][1] : 1), NULL);
        printf("refine rot %4.1f zoom %.2f: %zu matches, %zu correct: error %.3f -> %.3f px, kept %zu; "
               "%zu wrong, kept %zu\n", cases[k][0], cases[k][1], rs.matches, rs.correct, rs.before, rs.after,
               rs.kept_correct, rs.wrong, rs.kept_wrong);
        bad += !(rs.after <= cases[k][2] * rs.before) || !(rs.after <= 0.15) ||
               rs.kept_correct < cases[k][3] * rs.correct || rs.correct < 50;
    }
    assert_int_equal(bad, 0);
}

/* A pure sub-pixel translation (the remap's resampling of the texture),
 * the left points at detected corners, started up to 0.5 px off with the
 * identity: all kept, mean error under 0.12 px (the quadratic fit's: 0.23,
 * test_subpixel_accuracy), none over 0.4. */
static void test_refine_translation(void **state)
{
    static uint8_t a[W * H], b[W * H], t[W * H];
    static epr_feature fa[MAXF];
    const double tx = 3.3, ty = -2.45;
    epr_mat3 Hm = {{1, 0, tx, 0, 1, ty, 0, 0, 1}};
    epr_features_gray ga = {a, W, W, H}, gb = {b, W, W, H};
    epr_match m[64], r[64];
    uint8_t kept[64];
    float ncc[64];
    void *work = work_buffer();
    size_t i, nk, na, n = 0;
    double sum = 0.0, worst = 0.0;
    (void)state;
    kat_features_texture(4242u, W, H, a, t);
    assert_int_equal(kat_features_warp(&Hm, a, W, H, b, W, H, work, WORK_BYTES), EPR_OK);
    assert_int_equal(epr_features_detect_frame(NULL, a, W, W, H, work, WORK_BYTES, fa, MAXF, &na), EPR_OK);
    for (i = 0; i < na && n < 64; i++) {
        if (fa[i].level != 0) continue;
        m[n].x0 = fa[i].x;
        m[n].y0 = fa[i].y;
        m[n].x1 = m[n].x0 + tx + ((n & 1) ? 0.4 : -0.3);
        m[n].y1 = m[n].y0 + ty + ((n & 2) ? -0.4 : 0.25);
        n++;
    }
    assert_int_equal(n, 64);
    assert_int_equal(epr_features_refine(NULL, &ga, &gb, m, NULL, n, work, WORK_BYTES, r, ncc, kept, &nk), EPR_OK);
    assert_int_equal(nk, 64);
    for (i = 0; i < n; i++) {
        double e = hypot(r[i].x1 - (m[i].x0 + tx), r[i].y1 - (m[i].y0 + ty));
        if (!kept[i]) continue;
        assert_true(ncc[i] > 0.95f);
        sum += e;
        worst = e > worst ? e : worst;
    }
    printf("refine translation: %zu of %zu kept, error mean %.4f px, worst %.4f px\n", nk, n, sum / (double)nk, worst);
    assert_true(worst < 0.4 && sum / (double)nk < 0.12);
    free(work);
}

/* A point-sampled (aliased, as epirect synth renders it) chessboard of
 * 30 px squares seen through Hm: grey 40 / 215 by the parity of the
 * square of Hm^-1 (x, y), 128 off the board. */
static void board_image(const epr_mat3 *Hm, uint8_t *img)
{
    epr_mat3 Hi;
    int x, y;
    assert_int_equal(epr_mat3_inverse(Hm, &Hi), EPR_OK);
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            double u, v;
            int i, j;
            apply(&Hi, x, y, &u, &v);
            i = (int)floor((u - 45.0) / 30.0);
            j = (int)floor((v - 45.0) / 30.0);
            img[y * W + x] = (uint8_t)(i < 0 || j < 0 || i >= 13 || j >= 9 ? 128 : ((i + j) & 1 ? 215 : 40));
        }
}

/* Board corners seen from 3-5 px beside them (a coarse level's corner
 * point), the right view turned 2 degrees more, 4% larger (other
 * aliasing) and shifted: the 17x17 patch holds one corner off its
 * centre, a scale about that corner leaves it alike, and the affine fit
 * slides its point along that scale (here 1.6 px on average, up to 2.8,
 * at NCC 0.98-0.99, as on epirect synth --target chessboard --seed 28).
 * Into a and b the views, m[*n] the matches (a detector's right start),
 * lin their start shape (the true one), c[2 i] the corner beside m[i]'s
 * left point, *Hlr left -> right. */
static void board_corners(uint8_t *a, uint8_t *b, epr_match *m, float *lin, double *c, size_t *n,
                          epr_mat3 *Hlr)
{
    static const double off[4][2] = {{4.2, 3.1}, {-3.6, 4.4}, {-4.5, -3.2}, {3.3, -4.1}};
    epr_mat3 Hl, Hr, Hli;
    size_t i, j;
    similarity(3.0, 1.0, &Hl);
    similarity(5.0, 1.04, &Hr);
    Hr.m[2] += 9.3;
    Hr.m[5] -= 4.6;
    board_image(&Hl, a);
    board_image(&Hr, b);
    assert_int_equal(epr_mat3_inverse(&Hl, &Hli), EPR_OK);
    assert_int_equal(epr_mat3_mul(&Hr, &Hli, Hlr), EPR_OK);
    *n = 0;
    for (j = 1; j < 9 && *n < 64; j++)
        for (i = 1; i < 13 && *n < 64; i += 2) {
            double cx, cy, x1, y1;
            size_t k = *n;
            apply(&Hl, 45.0 + 30.0 * (double)(i + (j & 1)), 45.0 + 30.0 * (double)j, &cx, &cy);
            if (i + (j & 1) > 12) continue;
            c[2 * k] = cx;
            c[2 * k + 1] = cy;
            m[k].x0 = cx + off[k % 4][0];
            m[k].y0 = cy + off[k % 4][1];
            apply(Hlr, m[k].x0, m[k].y0, &x1, &y1);
            m[k].x1 = x1 + ((k & 1) ? 0.4 : -0.3);
            m[k].y1 = y1 + ((k & 2) ? -0.35 : 0.3);
            lin[4 * k] = (float)Hlr->m[0]; lin[4 * k + 1] = (float)Hlr->m[1];
            lin[4 * k + 2] = (float)Hlr->m[3]; lin[4 * k + 3] = (float)Hlr->m[4];
            (*n)++;
        }
    assert_true(*n >= 30);
}

/* The error of the kept r[n] against the truth (Hlr of their own left
 * point): mean into e[0], worst into e[1]. */
static void board_errors(const epr_mat3 *Hlr, const epr_match *r, const uint8_t *kept, size_t n, size_t nk,
                         double e[2])
{
    size_t i;
    e[0] = e[1] = 0.0;
    for (i = 0; i < n; i++) {
        double x1, y1, d;
        if (!kept[i]) continue;
        apply(Hlr, r[i].x0, r[i].y0, &x1, &y1);
        d = hypot(r[i].x1 - x1, r[i].y1 - y1);
        e[0] += d / (double)nk;
        e[1] = d > e[1] ? d : e[1];
    }
}

/* The board of board_corners. With loose, the point comes from the
 * start's shape (here the true one): within 0.5 px, the aliased edges'
 * limit. */
static void test_refine_loose_board(void **state)
{
    static uint8_t a[W * H], b[W * H];
    epr_mat3 Hlr;
    epr_features_gray ga = {a, W, W, H}, gb = {b, W, W, H};
    epr_features_refine_config rc;
    epr_match m[64], r[64];
    uint8_t kept[64];
    float ncc[64], lin[4 * 64];
    void *work = work_buffer();
    double err[2][2], cor[2 * 64];
    size_t n, nk[2];
    int pass;
    (void)state;
    board_corners(a, b, m, lin, cor, &n, &Hlr);
    epr_features_refine_config_default(&rc);
    assert_int_equal(rc.loose, 0);
    for (pass = 0; pass < 2; pass++) {
        rc.loose = pass;
        assert_int_equal(epr_features_refine(&rc, &ga, &gb, m, lin, n, work, WORK_BYTES, r, ncc, kept, &nk[pass]),
                         EPR_OK);
        board_errors(&Hlr, r, kept, n, nk[pass], err[pass]);
    }
    printf("refine loose board: %zu corners 3-5 px off centre; default: %zu kept, error mean %.3f worst %.3f px; "
           "loose: %zu kept, mean %.3f worst %.3f px\n",
           n, nk[0], err[0][0], err[0][1], nk[1], err[1][0], err[1][1]);
    assert_true(err[0][0] > 0.8 && err[0][1] > 1.5);   /* the case: the default slides */
    assert_true(nk[1] >= n / 3 && nk[1] + 2 >= nk[0]);
    assert_true(err[1][0] < 0.3 && err[1][1] < 0.5);
    free(work);
}

/* The board of board_corners, recentre set: the left point moves onto
 * the corner it was beside (within 0.75 px: edges point-sampled at 3
 * degrees, a staircase), where a change of shape about the corner moves
 * no point, and the right point is that corner's: within 0.35 px of where
 * Hlr takes the moved left point (the default: 1.6 px mean off its own
 * left point's), for nearly every match the default keeps; the same
 * matches kept (the first fit decides). */
static void test_refine_recentre_board(void **state)
{
    static uint8_t a[W * H], b[W * H];
    epr_mat3 Hlr;
    epr_features_gray ga = {a, W, W, H}, gb = {b, W, W, H};
    epr_features_refine_config rc;
    epr_match m[64], r[64];
    uint8_t kept[64], kept0[64], mv[64] = {0};
    float ncc[64], lin[4 * 64];
    void *work = work_buffer();
    double err[2], cor[2 * 64], worst = 0.0;
    size_t i, n, nk, nk0, moved = 0;
    (void)state;
    board_corners(a, b, m, lin, cor, &n, &Hlr);
    epr_features_refine_config_default(&rc);
    assert_int_equal(rc.recentre, 0);
    assert_int_equal(epr_features_refine(&rc, &ga, &gb, m, lin, n, work, WORK_BYTES, r, ncc, kept0, &nk0), EPR_OK);
    rc.recentre = 1;
    assert_int_equal(epr_features_refine(&rc, &ga, &gb, m, lin, n, work, WORK_BYTES, r, ncc, kept, &nk), EPR_OK);
    for (i = 0; i < n; i++) {
        double d = hypot(r[i].x0 - cor[2 * i], r[i].y0 - cor[2 * i + 1]);
        assert_int_equal(kept[i], kept0[i]);
        mv[i] = (uint8_t)(kept[i] && (r[i].x0 != m[i].x0 || r[i].y0 != m[i].y0));
        if (!mv[i]) continue;
        moved++;
        worst = d > worst ? d : worst;
    }
    board_errors(&Hlr, r, mv, n, moved, err);
    printf("refine recentre board: %zu of %zu kept, %zu moved onto the corner (worst %.3f px from it), "
           "their error mean %.3f worst %.3f px\n", nk, n, moved, worst, err[0], err[1]);
    assert_true(nk >= n / 3 && moved + 2 >= nk && worst < 0.75);
    assert_true(err[0] < 0.2 && err[1] < 0.35);
    free(work);
}

/* What is dropped: a start too far (moves over max_shift or fails), a
 * flat patch (ncc -1), a patch leaving the image, unrelated pixels (low
 * correlation); out may be in; the same output twice. */
static void test_refine_drops(void **state)
{
    static uint8_t a[W * H], b[W * H], c[W * H], t[W * H], flat[W * H];
    epr_features_gray ga = {a, W, W, H}, gb = {b, W, W, H}, gc = {c, W, W, H}, gf = {flat, W, W, H};
    epr_features_refine_config rc;
    epr_match m[8], r[8], r2[8];
    uint8_t kept[8];
    float ncc[8];
    void *work = work_buffer();
    size_t i, nk, nk2;
    (void)state;
    kat_features_texture(4242u, W, H, a, t);
    memcpy(b, a, sizeof a);
    kat_features_texture(99u, W, H, c, t);
    memset(flat, 128, sizeof flat);
    for (i = 0; i < 8; i++) {
        m[i].x0 = m[i].x1 = 100.0 + 37.0 * (double)i;
        m[i].y0 = m[i].y1 = 80.0 + 25.0 * (double)i;
    }
    m[1].x1 += 9.0;                 /* far start */
    m[2].x0 = m[2].x1 = 4.0;        /* template leaves the left image */
    m[3].y1 = H - 3.0;              /* warp leaves the right image */
    epr_features_refine_config_default(&rc);
    assert_int_equal(epr_features_refine(&rc, &ga, &gb, m, NULL, 8, work, WORK_BYTES, r, ncc, kept, &nk), EPR_OK);
    assert_int_equal(kept[0], 1);
    assert_true(fabs(r[0].x1 - m[0].x0) < 1e-3 && ncc[0] > 0.999f);
    assert_int_equal(kept[1] + kept[2] + kept[3], 0);
    assert_true(ncc[2] == -1.0f);
    assert_int_equal(nk, 5);
    memcpy(r2, m, sizeof m);        /* in place, and again: the same */
    assert_int_equal(epr_features_refine(&rc, &ga, &gb, r2, NULL, 8, work, WORK_BYTES, r2, NULL, kept, &nk2), EPR_OK);
    assert_int_equal(nk2, nk);
    assert_memory_equal(r, r2, sizeof r);
    assert_int_equal(epr_features_refine(&rc, &gf, &gf, m, NULL, 8, work, WORK_BYTES, r, ncc, kept, &nk), EPR_OK);
    assert_int_equal(nk, 0);
    assert_true(ncc[0] == -1.0f);
    assert_int_equal(epr_features_refine(&rc, &ga, &gc, m, NULL, 8, work, WORK_BYTES, r, ncc, kept, &nk), EPR_OK);
    assert_true(nk <= 1);
    for (i = 0; i < W * H; i++) {   /* c: a with up to 16 grey levels of noise */
        int v = (int)a[i] + (int)((uint32_t)(i * 2654435761u) >> 27) - 16;
        c[i] = (uint8_t)(v < 0 ? 0 : (v > 255 ? 255 : v));
    }
    assert_int_equal(epr_features_refine(&rc, &ga, &gc, m, NULL, 8, work, WORK_BYTES, r, ncc, kept, &nk), EPR_OK);
    assert_int_equal(kept[0] + kept[4], 2);
    rc.min_ncc = (ncc[0] > ncc[4] ? ncc[0] : ncc[4]) + 1e-3;   /* the floor alone drops them */
    assert_int_equal(epr_features_refine(&rc, &ga, &gc, m, NULL, 8, work, WORK_BYTES, r, ncc, kept, &nk), EPR_OK);
    assert_int_equal(kept[0] + kept[4], 0);
    free(work);
}

/* Random pixels into img[n]; whether the AVX2 kernels run here. */
static int refine_kernel_image(uint8_t *img, int n, uint32_t *seed)
{
    int i;
    for (i = 0; i < n; i++)
        img[i] = (uint8_t)(lcg(seed) >> 16);
#if EPR_FEATURES_HAVE_AVX2
    return epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2);
#else
    return 0;
#endif
}

/* The refinement's alignment pass: the AVX2 kernel gives the portable
 * sums bit for bit (random images, warps and templates, every patch
 * size's tail group), and the portable sums are the plain per-pixel
 * formula's. */
static void test_refine_pass_kernels(void **state)
{
    enum { IW = 96, IH = 80, NMAX = 65 * 65 + 8 };
    static uint8_t img[IW * IH];
    static float u[NMAX], v[NMAX], tv[NMAX], gx[NMAX], gy[NMAX];
    float a[EPR_FLK_SUMS][8];
    uint32_t seed = 12345u;
    int i, t, avx2 = 0, r;
    (void)state;
    avx2 = refine_kernel_image(img, IW * IH, &seed);
    for (t = 0; t < 400; t++) {
        epr_flk_pass q;
        double ref[EPR_FLK_SUMS] = {0}, got[EPR_FLK_SUMS] = {0}, mag[EPR_FLK_SUMS] = {0};
        int side, n, l, j;
        r = 2 + t % 11;
        side = 2 * r + 1;
        n = side * side;
        for (i = 0; i < n + 8; i++) {
            u[i] = i < n ? (float)(i % side - r) : 0.0f;
            v[i] = i < n ? (float)(i / side - r) : 0.0f;
            tv[i] = i < n ? (float)((int)(lcg(&seed) >> 16) - 128) / 7.0f : 0.0f;
            gx[i] = i < n ? (float)((int)(lcg(&seed) >> 16) - 128) / 3.0f : 0.0f;
            gy[i] = i < n ? (float)((int)(lcg(&seed) >> 16) - 128) / 5.0f : 0.0f;
        }
        q.stride = IW;
        q.a[0] = 0.8f + (float)(lcg(&seed) >> 16) / 640.0f;
        q.a[1] = (float)((int)(lcg(&seed) >> 16) - 128) / 1280.0f;
        q.a[2] = (float)((int)(lcg(&seed) >> 16) - 128) / 1280.0f;
        q.a[3] = 0.8f + (float)(lcg(&seed) >> 16) / 640.0f;
        /* Origin at the patch's lowest corner, a sub-pixel margin. */
        q.f[0] = (float)r * (q.a[0] + fabsf(q.a[1])) + (float)(lcg(&seed) >> 16) / 256.0f;
        q.f[1] = (float)r * (q.a[3] + fabsf(q.a[2])) + (float)(lcg(&seed) >> 16) / 256.0f;
        q.p = img + 2 * IW + 3;
        q.piv = 117.25f;
        q.u = u; q.v = v; q.tv = tv; q.gx = gx; q.gy = gy;
        q.n = n;
        epr_features_lk_sums(&q, a);
        for (i = 0; i < n; i++) {   /* the formula, lane by lane */
            float x = (q.a[0] * u[i] + q.a[1] * v[i]) + q.f[0], y = (q.a[2] * u[i] + q.a[3] * v[i]) + q.f[1];
            int ix = (int)x, iy = (int)y;
            float fx = x - (float)ix, fy = y - (float)iy;
            const uint8_t *p = q.p + iy * IW + ix;
            float top = (float)p[0] + fx * ((float)p[1] - (float)p[0]);
            float bot = (float)p[IW] + fx * ((float)p[IW + 1] - (float)p[IW]);
            double c = (double)((top + fy * (bot - top)) - q.piv);
            double term[EPR_FLK_SUMS];
            term[0] = c; term[1] = c * c; term[2] = c * tv[i];
            term[3] = c * gx[i]; term[4] = c * gx[i] * u[i]; term[5] = c * gx[i] * v[i];
            term[6] = c * gy[i]; term[7] = c * gy[i] * u[i]; term[8] = c * gy[i] * v[i];
            for (j = 0; j < EPR_FLK_SUMS; j++) {
                ref[j] += term[j];
                mag[j] += fabs(term[j]);
            }
        }
        for (j = 0; j < EPR_FLK_SUMS; j++) {   /* float sums: rounding of the magnitudes */
            for (l = 0; l < 8; l++)
                got[j] += a[j][l];
            assert_true(fabs(got[j] - ref[j]) <= 1e-5 * mag[j]);
        }
#if EPR_FEATURES_HAVE_AVX2
        if (avx2) {
            float b[EPR_FLK_SUMS][8];
            memset(b, 0xA5, sizeof b);
            epr_features_lk_sums_avx2(&q, b);
            assert_memory_equal(a, b, sizeof a);
        }
#endif
    }
    printf("refine pass: 400 random passes, portable sums = the formula%s\n",
           avx2 ? ", AVX2 = portable bit for bit" : " (no AVX2 here)");
}

/* The refinement's template kernels: the AVX2 samples and gradients, the
 * template sums and the lane reduction give the portable ones bit for bit
 * (random images, sub-pixel offsets, weights, every radius; the rows
 * under 8 pixels wide), and the portable reduction is lane 0 first. */
static void test_refine_template_kernels(void **state)
{
    enum { IW = 64, IH = 48, NP = 25 * 25 + 8, NG = 27 * 27 };
    static uint8_t img[IW * IH];
    static float ws[2][6][NP], gr[2][NG], wt[NP], u[NP], v[NP];
    float a[EPR_FLK_TSUMS][8];
    double S[EPR_FLK_TSUMS];
    uint32_t seed = 777u;
    int i, t, avx2 = 0;
    (void)state;
    avx2 = refine_kernel_image(img, IW * IH, &seed);
    for (t = 0; t < 300; t++) {
        epr_flk_tmpl q[2];
        int r = 2 + t % 11, w = 2 * r + 1, n = w * w, side = w + 2, k, j, l;
        float piv[2];
        memset(ws, 0, sizeof ws);
        for (i = 0; i < NP; i++) {
            u[i] = i < n ? (float)(i % w - r) : 0.0f;
            v[i] = i < n ? (float)(i / w - r) : 0.0f;
            wt[i] = i < n ? (float)(lcg(&seed) >> 16) / 255.0f : 0.0f;
        }
        for (k = 0; k < 2; k++) {
            q[k].p = img + (lcg(&seed) >> 20) * IW + (lcg(&seed) >> 20);
            q[k].stride = IW;
            q[k].fx = (float)lcg(&seed) / 16777216.0f;
            q[k].fy = (float)lcg(&seed) / 16777216.0f;
            q[k].r = r;
            q[k].npad = (n + 7) / 8 * 8;
            q[k].grid = gr[k]; q[k].tv = ws[k][0]; q[k].tgx = ws[k][1]; q[k].tgy = ws[k][2];
            q[k].wgx = ws[k][3]; q[k].wgy = ws[k][4]; q[k].wt = wt; q[k].u = u; q[k].v = v;
        }
        q[1].p = q[0].p; q[1].fx = q[0].fx; q[1].fy = q[0].fy;
        piv[0] = epr_features_lk_tpx(&q[0]);
        assert_true(piv[0] == gr[0][(r + 1) * side + r + 1] && ws[0][0][n / 2] == 0.0f);
        epr_features_lk_tsums(&q[0], a);
        epr_features_lk_lanes(a, EPR_FLK_TSUMS, S);
        for (j = 0; j < EPR_FLK_TSUMS; j++) {   /* lane 0 first, in double */
            double e = 0.0;
            for (l = 0; l < 8; l++)
                e += a[j][l];
            assert_true(S[j] == e);
        }
#if EPR_FEATURES_HAVE_AVX2
        if (avx2) {
            float b[EPR_FLK_TSUMS][8];
            double S2[EPR_FLK_TSUMS];
            memset(b, 0xA5, sizeof b);
            piv[1] = epr_features_lk_tpx_avx2(&q[1]);
            assert_true(piv[1] == piv[0]);
            assert_memory_equal(gr[0], gr[1], sizeof(float) * (size_t)(side * side));
            assert_memory_equal(ws[0], ws[1], sizeof ws[0]);
            epr_features_lk_tsums_avx2(&q[1], b);
            assert_memory_equal(a, b, sizeof a);
            for (j = 0; j < EPR_FLK_TSUMS * 8; j++)   /* lanes 2^-40 to 2^40 apart: the order shows */
                b[j / 8][j % 8] = ldexpf((float)((int)(lcg(&seed) >> 12) - 2048), (int)(lcg(&seed) >> 16) % 80 - 40);
            epr_features_lk_lanes(b, EPR_FLK_TSUMS, S);
            for (j = 1; j <= EPR_FLK_TSUMS; j++) {   /* every row count: the 4-row steps and the rest */
                memset(S2, 0xA5, sizeof S2);
                epr_features_lk_lanes_avx2(b, j, S2);
                assert_memory_equal(S, S2, sizeof(double) * (size_t)j);
            }
        }
#endif
    }
    printf("refine template: 300 random templates%s\n",
           avx2 ? ", AVX2 samples, gradients, sums and lanes = portable bit for bit" : " (no AVX2 here)");
}

/* The start from two features: identity for the same level and bin, the
 * bins' rotation (Q14 table) and the levels' scale ratio. */
static void test_refine_start(void **state)
{
    epr_feature fa, fb;
    epr_features_config cfg;
    float L[4];
    int lw, lh;
    double s1;
    (void)state;
    memset(&fa, 0, sizeof fa);
    fb = fa;
    assert_int_equal(epr_features_refine_start(NULL, &fa, &fb, L), EPR_OK);
    assert_true(L[0] == 1.0f && L[1] == 0.0f && L[2] == 0.0f && L[3] == 1.0f);
    fb.angle_bin = 5;   /* 60 degrees */
    fb.level = 2;       /* half octaves: scale 2 */
    assert_int_equal(epr_features_refine_start(NULL, &fa, &fb, L), EPR_OK);
    assert_true(fabs(L[0] - 1.0) < 1e-3 && fabs(L[2] - 1.7320508) < 1e-3 && fabs(L[1] + L[2]) < 1e-6 &&
                L[0] == L[3]);
    fa.angle_bin = 5;
    fb.angle_bin = 0;   /* the other way round: -60 degrees */
    fa.level = 1;
    fb.level = 0;
    epr_features_level_size(1, 1, 64, 64, &lw, &lh, &s1);
    assert_int_equal(epr_features_refine_start(NULL, &fa, &fb, L), EPR_OK);
    assert_true(fabs(L[0] - 0.5 / s1) < 1e-3 && fabs(L[2] + 0.8660254 / s1) < 1e-3);
    epr_features_config_default(&cfg);
    cfg.half_octaves = false;   /* octaves: level 1 is scale 2 */
    assert_int_equal(epr_features_refine_start(&cfg, &fa, &fb, L), EPR_OK);
    assert_true(fabs(L[0] - 0.25) < 1e-3);
    cfg.levels = 1;
    assert_int_equal(epr_features_refine_start(&cfg, &fa, &fb, L), EPR_ERR_ARG);
    cfg.levels = 0;
    assert_int_equal(epr_features_refine_start(&cfg, &fb, &fb, L), EPR_ERR_ARG);
    fa.level = 0;
    fa.angle_bin = EPR_FEATURES_ANGLE_BINS;
    assert_int_equal(epr_features_refine_start(NULL, &fa, &fb, L), EPR_ERR_ARG);
    assert_int_equal(epr_features_refine_start(NULL, NULL, &fb, L), EPR_ERR_NULL);
    assert_int_equal(epr_features_refine_start(NULL, &fb, NULL, L), EPR_ERR_NULL);
    assert_int_equal(epr_features_refine_start(NULL, &fb, &fb, NULL), EPR_ERR_NULL);
}

static void test_refine_statuses(void **state)
{
    static uint8_t img[64 * 48];
    epr_features_gray g = {img, 64, 64, 48}, bad;
    epr_features_refine_config rc, c;
    epr_match m = {10, 10, 10, 10}, out;
    float lin[4] = {1, 0, 0, 1};
    uint8_t kept;
    size_t bytes = 0, nk = 7, need;
    char work[16384];
    (void)state;
    assert_int_equal(epr_features_refine_config_default(NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_refine_config_default(&rc), EPR_OK);
    assert_int_equal(epr_features_refine_workspace_size(NULL, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_refine_workspace_size(NULL, &need), EPR_OK);
    assert_int_equal(need, 3 + (296 * 8 + 19 * 19) * sizeof(float));
    c = rc; c.radius = 1;
    assert_int_equal(epr_features_refine_workspace_size(&c, &bytes), EPR_ERR_ARG);
    c.radius = EPR_FEATURES_REFINE_MAX_RADIUS + 1;
    assert_int_equal(epr_features_refine_workspace_size(&c, &bytes), EPR_ERR_ARG);
    c = rc; c.iterations = 0;
    assert_int_equal(epr_features_refine(&c, &g, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_ARG);
    c.iterations = 101;
    assert_int_equal(epr_features_refine(&c, &g, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_ARG);
    c = rc; c.max_shift = 0.0;
    assert_int_equal(epr_features_refine(&c, &g, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_ARG);
    c = rc; c.min_ncc = 1.5;
    assert_int_equal(epr_features_refine(&c, &g, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_ARG);
    c = rc; c.loose = 2;
    assert_int_equal(epr_features_refine(&c, &g, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_ARG);
    c.loose = -1;
    assert_int_equal(epr_features_refine_workspace_size(&c, &bytes), EPR_ERR_ARG);
    c = rc; c.recentre = 2;
    assert_int_equal(epr_features_refine(&c, &g, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_ARG);
    c.recentre = -1;
    assert_int_equal(epr_features_refine_workspace_size(&c, &bytes), EPR_ERR_ARG);
    c = rc; c.max_shift = NAN;
    assert_int_equal(epr_features_refine(&c, &g, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_NOT_FINITE);
    c = rc; c.min_ncc = INFINITY;
    assert_int_equal(epr_features_refine_workspace_size(&c, &bytes), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_features_refine(NULL, &g, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_refine(NULL, NULL, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_NULL);
    assert_int_equal(nk, 0);
    assert_int_equal(epr_features_refine(NULL, &g, NULL, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_NULL);
    assert_int_equal(epr_features_refine(NULL, &g, &g, NULL, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_NULL);
    assert_int_equal(epr_features_refine(NULL, &g, &g, NULL, NULL, 0, work, sizeof work, &out, NULL, &kept, &nk), EPR_OK);
    assert_int_equal(epr_features_refine(NULL, &g, &g, &m, NULL, 1, NULL, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_NULL);
    assert_int_equal(epr_features_refine(NULL, &g, &g, &m, NULL, 1, work, sizeof work, NULL, NULL, &kept, &nk), EPR_ERR_NULL);
    assert_int_equal(epr_features_refine(NULL, &g, &g, &m, NULL, 1, work, sizeof work, &out, NULL, NULL, &nk), EPR_ERR_NULL);
    bad = g; bad.data = NULL;
    assert_int_equal(epr_features_refine(NULL, &g, &bad, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_NULL);
    bad = g; bad.width = 0;
    assert_int_equal(epr_features_refine(NULL, &bad, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_SIZE);
    bad = g; bad.height = EPR_FEATURES_MAX_DIM + 1;
    assert_int_equal(epr_features_refine(NULL, &g, &bad, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_SIZE);
    assert_int_equal(epr_features_refine(NULL, &g, &g, &m, NULL, (size_t)EPR_FEATURES_MAX_FEATURES + 1, work, sizeof work,
                                         &out, NULL, &kept, &nk), EPR_ERR_SIZE);
    bad = g; bad.stride = 63;
    assert_int_equal(epr_features_refine(NULL, &bad, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_ARG);
    m.y1 = NAN;
    assert_int_equal(epr_features_refine(NULL, &g, &g, &m, NULL, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_NOT_FINITE);
    m.y1 = 10;
    lin[2] = INFINITY;
    assert_int_equal(epr_features_refine(NULL, &g, &g, &m, lin, 1, work, sizeof work, &out, NULL, &kept, &nk), EPR_ERR_NOT_FINITE);
    lin[2] = 0;
    assert_int_equal(epr_features_refine(NULL, &g, &g, &m, lin, 1, work, need - 1, &out, NULL, &kept, &nk), EPR_ERR_WORKSPACE);
    nk = 7;
    assert_int_equal(epr_features_refine(NULL, &g, &g, &m, lin, 1, work + 1, need, &out, NULL, &kept, &nk), EPR_OK);
    assert_int_equal(nk, 0);   /* a flat image: nothing kept */
}

/* Seeded matches of a rows F (y1 = y0): nt true ones (right point
 * 5..100 px to the left, y within +-0.3 px), the rest random pairs. */
static void verify_scene(uint32_t seed, size_t n, size_t nt, epr_match *m)
{
    size_t i;
    for (i = 0; i < n; i++) {
        m[i].x0 = (double)(lcg(&seed) % 64000) / 100.0;
        m[i].y0 = (double)(lcg(&seed) % 48000) / 100.0;
        m[i].x1 = i < nt ? m[i].x0 - 5.0 - (double)(lcg(&seed) % 9500) / 100.0 : (double)(lcg(&seed) % 64000) / 100.0;
        m[i].y1 = i < nt ? m[i].y0 + ((double)(lcg(&seed) % 601) - 300.0) / 1000.0 : (double)(lcg(&seed) % 48000) / 100.0;
    }
}

/* The chance count written out: n times the share of the sampled pairs
 * (i != j) within t px of F (every pair when n <= the sample). */
static double verify_chance_ref(const epr_mat3 *F, const epr_match *m, size_t n, double t)
{
    size_t i, j, s = n > EPR_FEATURES_SUPPORT_SAMPLE ? EPR_FEATURES_SUPPORT_SAMPLE : n, hits = 0, pairs = 0;
    for (i = 0; i < s; i++)
        for (j = 0; j < s; j++) {
            epr_match p = m[i * n / s];
            double d = 0;
            if (i == j) continue;
            p.x1 = m[j * n / s].x1;
            p.y1 = m[j * n / s].y1;
            assert_int_equal(epr_fundamental_sampson_distance(F, &p, &d), EPR_OK);
            hits += d <= t;
            pairs++;
        }
    return (double)n * (double)hits / (double)pairs;
}

/* A right F: the true matches are inliers, chance is about n times the
 * band's share of the image (2 px of 480 rows), far below; the counts are
 * those of the rule written out, and the same on every call. */
static void test_verify_supports_right_f(void **state)
{
    static epr_match m[600];
    const size_t sizes[3][2] = {{60, 40}, {128, 64}, {600, 300}};
    size_t c;
    (void)state;
    for (c = 0; c < 3; c++) {
        epr_features_support sp, again;
        size_t n = sizes[c][0], nt = sizes[c][1], i, k = 0;
        verify_scene(7u + (uint32_t)c, n, nt, m);
        for (i = 0; i < n; i++) {
            double d = 0;
            assert_int_equal(epr_fundamental_sampson_distance(&k_rows_F, &m[i], &d), EPR_OK);
            k += d <= 1.0;
        }
        assert_int_equal(epr_features_verify(&k_rows_F, m, n, 1.0, &sp), EPR_OK);
        assert_int_equal(sp.inliers, k);
        assert_true(k >= nt);
        assert_true(fabs(sp.chance - verify_chance_ref(&k_rows_F, m, n, 1.0)) <= 1e-12 * (double)n);
        assert_true(sp.chance < 0.02 * (double)n);
        assert_true((double)sp.inliers >= 16.0 * sp.chance);
        assert_int_equal(epr_features_verify(&k_rows_F, m, n, 1.0, &again), EPR_OK);
        assert_true(again.inliers == sp.inliers && again.chance == sp.chance);
    }
}

/* rig_dev's case: the corners of a board (a 10 x 8 lattice) all look
 * alike and each left corner is matched to a random right corner. An F
 * that relates lattice rows (here y1 = y0 - one square: the right view
 * of the board moved a square up) has the matches of the right row
 * difference as inliers, about one in eight, and so far more than the
 * band's share of the image would give; but a left corner paired with
 * another match's right corner falls in that F's band as often. Refused
 * (planar), the counts filled. The board's true matches under the same F
 * are refused too: points on R rows of a rows F give R times chance (8:
 * one plane, F is not determined by them anyway), while 24 rows pass. */
static void test_verify_refuses_repeated_pattern(void **state)
{
    static epr_match m[400];
    const epr_mat3 Fs = {{0, 0, 0, 0, 0, -1, 0, 1, -40}};   /* y1 = y0 - 40 */
    epr_features_support sp;
    uint32_t seed = 99u;
    size_t i, n = 400;
    (void)state;
    for (i = 0; i < n; i++) {
        size_t r = lcg(&seed) % 8, q = lcg(&seed) % 10, r1 = lcg(&seed) % 8, q1 = lcg(&seed) % 10;
        m[i].x0 = 100.0 + 40.0 * (double)q + 0.01 * (double)(i % 7);
        m[i].y0 = 80.0 + 40.0 * (double)r;
        m[i].x1 = 70.0 + 40.0 * (double)q1;
        m[i].y1 = 80.0 + 40.0 * (double)r1 + 0.01 * (double)(i % 5);
    }
    assert_int_equal(epr_features_verify(&Fs, m, n, 1.0, &sp), EPR_ERR_PLANAR);
    assert_true(sp.inliers >= n / 16 && sp.inliers <= n / 4);   /* about n / 8, far above 2 / 480 */
    assert_true((double)sp.inliers < 16.0 * sp.chance);
    assert_true(fabs(sp.chance - verify_chance_ref(&Fs, m, n, 1.0)) <= 1e-12 * (double)n);
    for (i = 0; i < n; i++) {   /* the true matches: each corner one square up */
        m[i].x1 = m[i].x0 - 30.0;
        m[i].y1 = m[i].y0 - 40.0;
    }
    assert_int_equal(epr_features_verify(&Fs, m, n, 1.0, &sp), EPR_ERR_PLANAR);
    assert_int_equal(sp.inliers, n);
    assert_true(sp.chance > (double)n / 16.0 && sp.chance < (double)n / 4.0);   /* n 7/64 */
    for (i = 0; i < n; i++) {   /* 24 rows 20 px apart */
        m[i].y0 = 10.0 + 20.0 * (double)(i % 24);
        m[i].y1 = m[i].y0 - 40.0;
    }
    assert_int_equal(epr_features_verify(&Fs, m, n, 1.0, &sp), EPR_OK);
    assert_int_equal(sp.inliers, n);
    assert_true(sp.chance > (double)n / 32.0 && sp.chance < (double)n / 16.0);
}

/* Every status; *out untouched on errors. */
static void test_verify_statuses(void **state)
{
    static epr_match m[16];
    epr_features_support sp = {77, 7.0}, keep = sp;
    epr_mat3 F = k_rows_F, zero = {{0}};
    (void)state;
    verify_scene(3u, 16, 16, m);
    assert_int_equal(epr_features_verify(NULL, m, 16, 1.0, &sp), EPR_ERR_NULL);
    assert_int_equal(epr_features_verify(&F, NULL, 16, 1.0, &sp), EPR_ERR_NULL);
    assert_int_equal(epr_features_verify(&F, m, 16, 1.0, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_features_verify(&F, m, (size_t)EPR_FEATURES_MAX_FEATURES + 1, 1.0, &sp), EPR_ERR_SIZE);
    assert_int_equal(epr_features_verify(&F, m, 16, NAN, &sp), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_features_verify(&F, m, 16, 0.0, &sp), EPR_ERR_ARG);
    assert_int_equal(epr_features_verify(&F, m, 16, -1.0, &sp), EPR_ERR_ARG);
    assert_int_equal(epr_features_verify(&zero, m, 16, 1.0, &sp), EPR_ERR_RANK);
    assert_int_equal(epr_features_verify(&F, NULL, 0, 1.0, &sp), EPR_ERR_TOO_FEW_MATCHES);
    assert_int_equal(epr_features_verify(&F, m, EPR_FEATURES_SUPPORT_MIN - 1, 1.0, &sp), EPR_ERR_TOO_FEW_MATCHES);
    F.m[4] = INFINITY;
    assert_int_equal(epr_features_verify(&F, m, 16, 1.0, &sp), EPR_ERR_NOT_FINITE);
    F = k_rows_F;
    m[9].x1 = NAN;
    assert_int_equal(epr_features_verify(&F, m, 16, 1.0, &sp), EPR_ERR_NOT_FINITE);
    assert_true(sp.inliers == keep.inliers && sp.chance == keep.chance);
    m[9].x1 = m[9].x0 - 10.0;
    assert_int_equal(epr_features_verify(&F, m, 16, 1.0, &sp), EPR_OK);   /* 16 true matches */
    assert_int_equal(sp.inliers, 16);
    assert_true(sp.chance < 1.0);
    /* MIN inliers needed: 7 true ones among 16 random ones, a ratio far above 16. */
    verify_scene(3u, 16, 7, m);
    assert_int_equal(epr_features_verify(&F, m, 16, 1.0, &sp), EPR_ERR_PLANAR);
    assert_true(sp.inliers == 7 && sp.chance * 16.0 < 7.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_precision_recall_rotation_scale),
        cmocka_unit_test(test_subpixel_accuracy),
        cmocka_unit_test(test_determinism),
        cmocka_unit_test(test_golden_crcs),
        cmocka_unit_test(test_workspace_figures),
        cmocka_unit_test(test_host_time_640x480),
        cmocka_unit_test(test_statuses),
        cmocka_unit_test(test_size_limit_exact),
        cmocka_unit_test(test_stream_equals_reference),
        cmocka_unit_test(test_stream_stride),
        cmocka_unit_test(test_pattern_bound),
        cmocka_unit_test(test_stream_determinism),
        cmocka_unit_test(test_stream_statuses),
        cmocka_unit_test(test_guided_rules),
        cmocka_unit_test(test_guided_matches_reference),
        cmocka_unit_test(test_guided_recovers_matches),
        cmocka_unit_test(test_guided_statuses),
        cmocka_unit_test(test_hamming_words),
        cmocka_unit_test(test_guided_grid_same),
        cmocka_unit_test(test_guided_grid_band_edge),
        cmocka_unit_test(test_nearest_kernels),
        cmocka_unit_test(test_refine_lowers_error),
        cmocka_unit_test(test_refine_translation),
        cmocka_unit_test(test_refine_drops),
        cmocka_unit_test(test_refine_loose_board),
        cmocka_unit_test(test_refine_recentre_board),
        cmocka_unit_test(test_match_work_same),
        cmocka_unit_test(test_match_parts_same),
        cmocka_unit_test(test_match_parts_status),
        cmocka_unit_test(test_guided_parts_same),
        cmocka_unit_test(test_guided_parts_status),
        cmocka_unit_test(test_refine_pass_kernels),
        cmocka_unit_test(test_refine_template_kernels),
        cmocka_unit_test(test_refine_start),
        cmocka_unit_test(test_refine_statuses),
        cmocka_unit_test(test_verify_supports_right_f),
        cmocka_unit_test(test_verify_refuses_repeated_pattern),
        cmocka_unit_test(test_verify_statuses),
        cmocka_unit_test(test_ambiguity_rules),
        cmocka_unit_test(test_ambiguity_reference),
        cmocka_unit_test(test_ambiguity_statuses),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
