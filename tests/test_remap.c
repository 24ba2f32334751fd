/* Tests for the fixed-point row-streaming remap: the stepping error bound
 * against exact double projection, the integer sampler against an exact
 * formula on its own positions, against a double bilinear reference, the
 * three drivers byte-identical, the ring exactly as planned, hard
 * homographies (flip, 4x shrink/enlarge, horizon) and input validation. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "epirect/remap.h"
#include "epirect/lens.h"
#include "epirect/rotation.h"
#include "testutil.h"
#include "../src/remap/remap_simd.h"   /* internal: the SIMD kernel hooks */
#define kat_remap kat_remap_in_unit_test
#include "kat_remap.c"
#undef kat_remap

/* ---- homographies ---- */

static void mat_mul(const double *a, const double *b, double *o)
{
    double t[9];
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            t[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
    memcpy(o, t, sizeof t);
}

static void rot_axis(const double axis[3], double th, double *R)
{
    double n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    double x = axis[0] / n, y = axis[1] / n, z = axis[2] / n, c = cos(th), s = sin(th), t = 1 - c;
    R[0] = c + x * x * t;     R[1] = x * y * t - z * s; R[2] = x * z * t + y * s;
    R[3] = y * x * t + z * s; R[4] = c + y * y * t;     R[5] = y * z * t - x * s;
    R[6] = z * x * t - y * s; R[7] = z * y * t + x * s; R[8] = c + z * z * t;
}

/* H = K R K^-1 for K = [f 0 cx; 0 f cy; 0 0 1]. */
static void rot_homography(const double axis[3], double th, double f, double cx, double cy,
                           epr_mat3 *H)
{
    double K[9] = {f, 0, cx, 0, f, cy, 0, 0, 1};
    double Ki[9] = {1 / f, 0, -cx / f, 0, 1 / f, -cy / f, 0, 0, 1};
    double R[9];
    rot_axis(axis, th, R);
    mat_mul(K, R, H->m);
    mat_mul(H->m, Ki, H->m);
}

static void random_rot_homography(tu_rng *r, double max_deg, int w, int h, epr_mat3 *H)
{
    double axis[3], th = tu_uniform(r, -max_deg, max_deg) * 3.14159265358979323846 / 180.0;
    double f = tu_uniform(r, 0.8, 1.6) * w;
    axis[0] = tu_uniform(r, -1, 1); axis[1] = tu_uniform(r, -1, 1); axis[2] = tu_uniform(r, -1, 1);
    rot_homography(axis, th, f, (w - 1) / 2.0, (h - 1) / 2.0, H);
}

static void invert(const double *a, double *o)
{
    double c0 = a[4] * a[8] - a[5] * a[7], c1 = a[5] * a[6] - a[3] * a[8], c2 = a[3] * a[7] - a[4] * a[6];
    double id = 1.0 / (a[0] * c0 + a[1] * c1 + a[2] * c2);
    o[0] = c0 * id; o[1] = (a[2] * a[7] - a[1] * a[8]) * id; o[2] = (a[1] * a[5] - a[2] * a[4]) * id;
    o[3] = c1 * id; o[4] = (a[0] * a[8] - a[2] * a[6]) * id; o[5] = (a[2] * a[3] - a[0] * a[5]) * id;
    o[6] = c2 * id; o[7] = (a[1] * a[6] - a[0] * a[7]) * id; o[8] = (a[0] * a[4] - a[1] * a[3]) * id;
}

static void exact_pos(const double *G, int u, int v, double *x, double *y)
{
    double w = G[6] * u + G[7] * v + G[8];
    *x = (G[0] * u + G[1] * v + G[2]) / w;
    *y = (G[3] * u + G[4] * v + G[5]) / w;
}

/* ---- images ---- */

typedef struct img {
    int w, h, bpp, C, wide;
    size_t stride;
    unsigned char *d;
} img;

static img img_new(int w, int h, epr_remap_pixel_format f, size_t pad)
{
    img m;
    assert_int_equal(epr_remap_pixel_size(f, &m.bpp), EPR_OK);
    m.w = w; m.h = h;
    m.C = f == EPR_REMAP_PIX_RGB8 ? 3 : f == EPR_REMAP_PIX_RGBA8 ? 4 : 1;
    m.wide = f == EPR_REMAP_PIX_GRAY16;
    m.stride = (size_t)w * m.bpp + pad;
    m.d = calloc((size_t)h, m.stride);
    assert_non_null(m.d);
    return m;
}

static unsigned get_px(const img *m, int x, int y, int c)
{
    const unsigned char *p = m->d + (size_t)y * m->stride;
    if (m->wide) return ((const uint16_t *)(const void *)p)[x];
    return p[x * m->C + c];
}

static void set_px(img *m, int x, int y, int c, unsigned v)
{
    unsigned char *p = m->d + (size_t)y * m->stride;
    if (m->wide) ((uint16_t *)(void *)p)[x] = (uint16_t)v;
    else p[x * m->C + c] = (unsigned char)v;
}

/* A smooth "natural-looking" picture: a few low-frequency waves and blobs,
 * gradient at most a few grey levels per pixel. */
static void fill_smooth(img *m, tu_rng *r)
{
    double fx[4], fy[4], ph[4], a[4];
    int i, x, y, c;
    double maxv = m->wide ? 65535.0 : 255.0;
    for (i = 0; i < 4; i++) {
        fx[i] = tu_uniform(r, -0.06, 0.06); fy[i] = tu_uniform(r, -0.06, 0.06);
        ph[i] = tu_uniform(r, 0, 6.28); a[i] = tu_uniform(r, 0.05, 0.12);
    }
    for (y = 0; y < m->h; y++)
        for (x = 0; x < m->w; x++)
            for (c = 0; c < m->C; c++) {
                double s = 0.5;
                for (i = 0; i < 4; i++) s += a[i] * sin(fx[i] * x + fy[i] * y + ph[i] + c);
                s = s < 0 ? 0 : s > 1 ? 1 : s;
                set_px(m, x, y, c, (unsigned)floor(s * maxv + 0.5));
            }
}

/* Step edges: 8-px checkerboard, full range. */
static void fill_checker(img *m)
{
    int x, y, c;
    unsigned hi = m->wide ? 65535u : 255u;
    for (y = 0; y < m->h; y++)
        for (x = 0; x < m->w; x++)
            for (c = 0; c < m->C; c++) set_px(m, x, y, c, (((x >> 3) ^ (y >> 3) ^ c) & 1) ? hi : 0u);
}

static void fill_random(img *m, tu_rng *r)
{
    int x, y, c;
    for (y = 0; y < m->h; y++)
        for (x = 0; x < m->w; x++)
            for (c = 0; c < m->C; c++) set_px(m, x, y, c, (unsigned)(tu_next(r) & (m->wide ? 0xffffu : 0xffu)));
}

/* ---- plans ---- */

typedef struct planbuf { void *mem; epr_remap_plan *plan; } planbuf;

static epr_status make_plan(const epr_mat3 *H, const epr_remap_params *p, planbuf *pb)
{
    size_t n;
    epr_status s = epr_remap_plan_size(p, &n);
    if (s != EPR_OK) return s;
    pb->mem = malloc(n + 1);
    assert_non_null(pb->mem);
    /* Odd offset: the plan must align itself. */
    return epr_remap_plan_init(H, p, (unsigned char *)pb->mem + 1, n, &pb->plan);
}

static void plan_free(planbuf *pb) { free(pb->mem); pb->mem = NULL; }

/* The drivers with a scratch of exactly epr_remap_scratch_size bytes at an
 * odd address (the drivers must align inside it; 0 bytes for a non-plan). */
static void *scratch_new(const epr_remap_plan *plan, size_t *n)
{
    unsigned char *m;
    if (epr_remap_scratch_size(plan, n) != EPR_OK) *n = 0;
    m = (unsigned char *)malloc(*n + 1);
    assert_non_null(m);
    return m;
}

static epr_status frame_s(const epr_remap_plan *plan, const void *src, size_t ss, void *dst, size_t ds)
{
    size_t n;
    unsigned char *m = (unsigned char *)scratch_new(plan, &n);
    epr_status s = epr_remap_frame(plan, src, ss, dst, ds, m + 1, n);
    free(m);
    return s;
}

static epr_status pull_s(const epr_remap_plan *plan, int v, epr_remap_src_row_fn f, void *user, void *dst)
{
    size_t n;
    unsigned char *m = (unsigned char *)scratch_new(plan, &n);
    epr_status s = epr_remap_pull_row(plan, v, f, user, dst, m + 1, n);
    free(m);
    return s;
}

static epr_status coords_s(const epr_remap_plan *plan, int v, int32_t *x, int32_t *y, int *lo, int *hi)
{
    size_t n;
    unsigned char *m = (unsigned char *)scratch_new(plan, &n);
    epr_status s = epr_remap_row_coords(plan, v, x, y, lo, hi, m + 1, n);
    free(m);
    return s;
}

/* The value a tap reads: border semantics of the library. */
static double tap(const img *s, int x, int y, int c, epr_remap_border b, const uint16_t *fill)
{
    if (b == EPR_REMAP_BORDER_REPLICATE) {
        x = x < 0 ? 0 : x >= s->w ? s->w - 1 : x;
        y = y < 0 ? 0 : y >= s->h ? s->h - 1 : y;
    } else if (x < 0 || x >= s->w || y < 0 || y >= s->h) {
        return fill[c];
    }
    return get_px(s, x, y, c);
}

/* Exact integer bilinear on a position already rounded to 1/256 px: what
 * the sampler must produce bit for bit. */
static unsigned quantised_ref(const img *s, int32_t x16, int32_t y16, int c, epr_remap_border b,
                              const uint16_t *fill)
{
    int64_t qx = ((int64_t)x16 + 128) >> 8, qy = ((int64_t)y16 + 128) >> 8;
    int64_t ix = qx >> 8, iy = qy >> 8, fx = qx & 255, fy = qy & 255;
    int64_t acc;
    if (b == EPR_REMAP_BORDER_CONSTANT && (ix < -1 || ix > s->w - 1 || iy < -1 || iy > s->h - 1))
        return fill[c];
    acc = (int64_t)tap(s, (int)ix, (int)iy, c, b, fill) * (256 - fx) * (256 - fy)
        + (int64_t)tap(s, (int)ix + 1, (int)iy, c, b, fill) * fx * (256 - fy)
        + (int64_t)tap(s, (int)ix, (int)iy + 1, c, b, fill) * (256 - fx) * fy
        + (int64_t)tap(s, (int)ix + 1, (int)iy + 1, c, b, fill) * fx * fy;
    return (unsigned)((acc + 32768) >> 16);
}

/* Double-precision bilinear at the exact projected position. */
static double double_ref(const img *s, double x, double y, int c, epr_remap_border b, const uint16_t *fill)
{
    double fx, fy, x0, y0;
    int ix, iy;
    if (b == EPR_REMAP_BORDER_CONSTANT && (x <= -1 || x >= s->w || y <= -1 || y >= s->h)) return fill[c];
    if (b == EPR_REMAP_BORDER_REPLICATE) {
        if (x < -2.0) x = -2.0;
        if (x > s->w + 1.0) x = s->w + 1.0;
        if (y < -2.0) y = -2.0;
        if (y > s->h + 1.0) y = s->h + 1.0;
    }
    x0 = floor(x); y0 = floor(y); fx = x - x0; fy = y - y0;
    ix = (int)x0; iy = (int)y0;
    return (1 - fy) * ((1 - fx) * tap(s, ix, iy, c, b, fill) + fx * tap(s, ix + 1, iy, c, b, fill))
         + fy * ((1 - fx) * tap(s, ix, iy + 1, c, b, fill) + fx * tap(s, ix + 1, iy + 1, c, b, fill));
}

static img warp_frame(epr_remap_plan *plan, const epr_remap_params *p, const img *src, size_t pad)
{
    img out = img_new(p->dst_width, p->dst_height, p->format, pad);
    assert_int_equal(frame_s(plan, src->d, src->stride, out.d, out.stride), EPR_OK);
    return out;
}

/* ---- tests ---- */

/* The stepped 16.16 positions stay within max_error_px of the exact
 * projection for every pixel of every row, over random rotations, zooms,
 * shears and strong perspective (w of the inverse falling 2x to 200x across
 * the output), at the default bound and at random bounds in [1/512, 1/16];
 * both span generators (integer and double) are exercised. */
static void test_stepping_error_bound(void **state)
{
    tu_rng r;
    int trial, used[2] = {0, 0};
    double worst = 0.0;
    (void)state;
    tu_seed(&r, 101);
    for (trial = 0; trial < 100; trial++) {
        int w = 64 + (int)(tu_next(&r) % 700), h = 48 + (int)(tu_next(&r) % 500);
        epr_mat3 H;
        epr_remap_params p;
        epr_remap_info info;
        planbuf pb;
        double G[9], bound;
        int32_t *xs = malloc(sizeof(int32_t) * (size_t)w), *ys = malloc(sizeof(int32_t) * (size_t)w);
        int v, u, lo, hi;
        random_rot_homography(&r, trial < 20 ? 6.0 : trial < 60 ? 25.0 : (trial / 2) % 2 ? 0.3 : 3.0, w, h, &H);
        if (trial % 3 == 1) {   /* add a zoom and shear */
            double Z[9] = {tu_uniform(&r, 0.3, 3), tu_uniform(&r, -0.3, 0.3), tu_uniform(&r, -50, 50),
                           tu_uniform(&r, -0.3, 0.3), tu_uniform(&r, 0.3, 3), tu_uniform(&r, -50, 50), 0, 0, 1};
            mat_mul(Z, H.m, H.m);
        }
        if (trial >= 60) {   /* strong perspective: w of the inverse drops by `drop` over the output */
            double drop = 1.0 - pow(10.0, (trial / 2) % 2 ? -tu_uniform(&r, 1.85, 2.3) : -tu_uniform(&r, 0.3, 1.6));
            double a = tu_uniform(&r, 0.0, 1.0);
            double P[9] = {1, 0, 0, 0, 1, 0, a * drop / w, (1.0 - a) * drop / h, 1};
            mat_mul(P, H.m, H.m);
        }
        epr_remap_params_default(&p, w, h, w, h, EPR_REMAP_PIX_GRAY8);
        if (trial % 2) p.border = EPR_REMAP_BORDER_REPLICATE;
        if (trial >= 40 && trial % 4 != 0) p.max_error_px = pow(2.0, -tu_uniform(&r, 4.0, 9.0));
        bound = p.max_error_px;
        if (make_plan(&H, &p, &pb) != EPR_OK) { plan_free(&pb); free(xs); free(ys); continue; }
        assert_int_equal(epr_remap_plan_info(pb.plan, &info), EPR_OK);
        used[info.int_spans != 0]++;
        invert(H.m, G);
        for (v = 0; v < h; v++) {
            assert_int_equal(coords_s(pb.plan, v, xs, ys, &lo, &hi), EPR_OK);
            for (u = lo; u <= hi; u++) {
                double x, y, e;
                exact_pos(G, u, v, &x, &y);
                /* The bound holds inside the safe margin around the source. */
                if (x < -EPR_REMAP_SAFE_MARGIN + 2 || y < -EPR_REMAP_SAFE_MARGIN + 2 ||
                    x > w + EPR_REMAP_SAFE_MARGIN - 3 || y > h + EPR_REMAP_SAFE_MARGIN - 3) continue;
                e = fmax(fabs(xs[u] / 65536.0 - x), fabs(ys[u] / 65536.0 - y));
                if (e / bound > worst) worst = e / bound;
                if (e > bound)
                    fail_msg("trial %d row %d col %d: error %.7f px > %.7f (int spans %d) at (%.2f, %.2f) of %dx%d", trial, v, u, e,
                             bound, info.int_spans, x, y, w, h);
            }
        }
        plan_free(&pb);
        free(xs); free(ys);
    }
    /* Both generators ran, and the bound is used, not vacuous: spans are
     * long enough to get close to it. */
    assert_true(used[0] >= 5 && used[1] >= 40);
    assert_true(worst > 0.5);
    printf("# stepping: worst position error %.3f of the bound; plans with integer / double spans %d / %d\n",
           worst, used[1], used[0]);
}

#define SAMPLER_DRAWS_MIN 22   /* of the 24 draws of test_sampler_exact_on_its_positions */

/* The sampler is bit-exact w.r.t. the integer bilinear formula on the
 * positions the generator reports, for every format and border mode, with
 * random content (exercises interior and edge paths). */
static void test_sampler_exact_on_its_positions(void **state)
{
    tu_rng r;
    int trial, used = 0;
    (void)state;
    tu_seed(&r, 202);
    for (trial = 0; trial < 24; trial++) {
        epr_remap_pixel_format f = (epr_remap_pixel_format)(trial % 4);
        int sw = 20 + (int)(tu_next(&r) % 90), sh = 16 + (int)(tu_next(&r) % 70);
        int dw = 20 + (int)(tu_next(&r) % 90), dh = 16 + (int)(tu_next(&r) % 70);
        epr_mat3 H;
        epr_remap_params p;
        planbuf pb;
        img src = img_new(sw, sh, f, (size_t)(trial % 3) * 2), out;
        int32_t xs[128], ys[128];
        int v, u, c, lo, hi;
        fill_random(&src, &r);
        random_rot_homography(&r, 30.0, sw, sh, &H);
        {   /* move it about so borders are crossed in every direction */
            double T[9] = {tu_uniform(&r, 0.5, 2), 0, tu_uniform(&r, -20, 20),
                           0, tu_uniform(&r, 0.5, 2), tu_uniform(&r, -20, 20), 0, 0, 1};
            mat_mul(T, H.m, H.m);
        }
        epr_remap_params_default(&p, sw, sh, dw, dh, f);
        p.border = (trial / 4) % 2 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        for (c = 0; c < 4; c++) p.fill[c] = (uint16_t)(f == EPR_REMAP_PIX_GRAY16 ? 1000 * (c + 7) : 40 * c + 17);
        if (make_plan(&H, &p, &pb) != EPR_OK) { plan_free(&pb); free(src.d); continue; }
        used++;
        out = warp_frame(pb.plan, &p, &src, 4);
        for (v = 0; v < dh; v++) {
            assert_int_equal(coords_s(pb.plan, v, xs, ys, &lo, &hi), EPR_OK);
            for (u = 0; u < dw; u++)
                for (c = 0; c < src.C; c++) {
                    unsigned want = (u < lo || u > hi) ? p.fill[c]
                                  : quantised_ref(&src, xs[u], ys[u], c, p.border, p.fill);
                    unsigned got = get_px(&out, u, v, c);
                    if (got != want)
                        fail_msg("trial %d fmt %d (%d,%d,%d): got %u want %u", trial, f, u, v, c, got, want);
                }
        }
        plan_free(&pb);
        free(src.d); free(out.d);
    }
    /* The draws whose plan is refused are skipped: most must be used. */
    printf("# sampler: %d of 24 draws used\n", used);
    assert_true(used >= SAMPLER_DRAWS_MIN);
}

/* Against double bilinear at the exact position: <= 1 grey level on smooth
 * pictures; on full-range step edges the position error (<= 1/256 + 1/512
 * px in each axis) times the largest bilinear slope (255/px in each axis)
 * plus rounding bounds it by 3 levels. */
static void check_vs_double(int smooth, epr_remap_pixel_format f, epr_remap_border b, unsigned bound, uint64_t seed)
{
    tu_rng r;
    int trial;
    unsigned worst = 0;
    tu_seed(&r, seed);
    for (trial = 0; trial < 6; trial++) {
        int w = 160 + (int)(tu_next(&r) % 200), h = 120 + (int)(tu_next(&r) % 150);
        epr_mat3 H;
        epr_remap_params p;
        planbuf pb;
        img src = img_new(w, h, f, 0), out;
        double G[9];
        int u, v, c;
        if (smooth) fill_smooth(&src, &r); else fill_checker(&src);
        random_rot_homography(&r, 12.0, w, h, &H);
        epr_remap_params_default(&p, w, h, w, h, f);
        p.border = b;
        p.fill[0] = p.fill[1] = p.fill[2] = p.fill[3] = (uint16_t)(f == EPR_REMAP_PIX_GRAY16 ? 30000 : 128);
        assert_int_equal(make_plan(&H, &p, &pb), EPR_OK);
        out = warp_frame(pb.plan, &p, &src, 0);
        invert(H.m, G);
        for (v = 0; v < h; v++)
            for (u = 0; u < w; u++) {
                double x, y;
                exact_pos(G, u, v, &x, &y);
                for (c = 0; c < src.C; c++) {
                    double ref = double_ref(&src, x, y, c, b, p.fill);
                    long d = labs((long)get_px(&out, u, v, c) - (long)floor(ref + 0.5));
                    if ((unsigned)d > worst) worst = (unsigned)d;
                    if ((unsigned)d > bound)
                        fail_msg("fmt %d (%d,%d,%d): %u vs ref %.3f", f, u, v, c, get_px(&out, u, v, c), ref);
                }
            }
        plan_free(&pb);
        free(src.d); free(out.d);
    }
    printf("# vs double (%s, fmt %d, border %d): max diff %u (bound %u)\n",
           smooth ? "smooth" : "step edges", f, b, worst, bound);
}

static void test_vs_double_smooth(void **state)
{
    (void)state;
    check_vs_double(1, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, 1, 301);
    check_vs_double(1, EPR_REMAP_PIX_RGB8, EPR_REMAP_BORDER_REPLICATE, 1, 302);
    check_vs_double(1, EPR_REMAP_PIX_RGBA8, EPR_REMAP_BORDER_CONSTANT, 1, 303);
}

static void test_vs_double_edges(void **state)
{
    (void)state;
    check_vs_double(0, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, 3, 304);
    check_vs_double(0, EPR_REMAP_PIX_RGB8, EPR_REMAP_BORDER_REPLICATE, 3, 305);
}

/* 16-bit: same bound scaled, 65535/255 * 3 levels on full-range edges; on
 * smooth content 1/256-level accuracy of 8-bit corresponds to 257 levels. */
static void test_vs_double_gray16(void **state)
{
    (void)state;
    check_vs_double(1, EPR_REMAP_PIX_GRAY16, EPR_REMAP_BORDER_CONSTANT, 257, 306);
    check_vs_double(0, EPR_REMAP_PIX_GRAY16, EPR_REMAP_BORDER_REPLICATE, 771, 307);
}

/* ---- drivers ---- */

typedef struct pull_ctx { const img *src; int calls, last; } pull_ctx;

static const void *pull_cb(void *user, int y)
{
    pull_ctx *c = (pull_ctx *)user;
    c->calls++;
    c->last = y;
    return c->src->d + (size_t)y * c->src->stride;
}

typedef struct emit_ctx { img *out; int next_v, bad_order, fail_at; } emit_ctx;

static epr_status emit_cb(void *user, int v, const void *row)
{
    emit_ctx *e = (emit_ctx *)user;
    if (v != e->next_v) e->bad_order = 1;
    e->next_v = v + 1;
    memcpy(e->out->d + (size_t)v * e->out->stride, row, (size_t)e->out->w * e->out->bpp);
    return v == e->fail_at ? EPR_ERR_ARG : EPR_OK;
}

/* Push the whole frame through a ring of ring_rows (0: planned). Returns the
 * first failing status or EPR_OK. */
static epr_status push_frame(epr_remap_plan *plan, int ring_rows, const img *src, img *out, int zero_copy)
{
    size_t n;
    void *mem;
    epr_remap_ring *ring;
    emit_ctx e;
    int y, emitted;
    epr_status s = EPR_OK;
    assert_int_equal(epr_remap_ring_size(plan, ring_rows, &n), EPR_OK);
    mem = malloc(n + 3);
    assert_non_null(mem);
    assert_int_equal(epr_remap_ring_init(plan, ring_rows, (unsigned char *)mem + 3, n, &ring), EPR_OK);
    e.out = out; e.next_v = 0; e.bad_order = 0; e.fail_at = -1;
    for (y = 0; y < src->h && s == EPR_OK; y++) {
        const unsigned char *row = src->d + (size_t)y * src->stride;
        if (zero_copy) {
            void *slot;
            if (epr_remap_ring_slot(ring, y, &slot) == EPR_OK) {
                memcpy(slot, row, (size_t)src->w * src->bpp);
                row = NULL;
            }
        }
        s = epr_remap_push_row(ring, y, row, emit_cb, &e);
    }
    if (s == EPR_OK) {
        assert_int_equal(epr_remap_ring_rows_emitted(ring, &emitted), EPR_OK);
        assert_int_equal(emitted, out->h);
        assert_int_equal(e.next_v, out->h);
    }
    assert_false(e.bad_order);
    free(mem);
    return s;
}

static void test_drivers_identical_and_ring_exact(void **state)
{
    tu_rng r;
    int trial, tight = 0;
    (void)state;
    tu_seed(&r, 404);
    for (trial = 0; trial < 16; trial++) {
        epr_remap_pixel_format f = (epr_remap_pixel_format)(trial % 4);
        int w = 40 + (int)(tu_next(&r) % 200), h = 30 + (int)(tu_next(&r) % 150);
        int dw = w + (int)(tu_next(&r) % 20), dh = h - (int)(tu_next(&r) % 10);
        epr_mat3 H;
        epr_remap_params p;
        planbuf pb;
        epr_remap_info info;
        img src = img_new(w, h, f, 6), o1, o2, o3;
        pull_ctx pc;
        int v;
        fill_random(&src, &r);
        random_rot_homography(&r, 8.0, w, h, &H);
        epr_remap_params_default(&p, w, h, dw, dh, f);
        p.border = trial & 4 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        p.fill[0] = 9; p.fill[1] = 99; p.fill[2] = 199; p.fill[3] = 250;
        assert_int_equal(make_plan(&H, &p, &pb), EPR_OK);
        assert_int_equal(epr_remap_plan_info(pb.plan, &info), EPR_OK);
        assert_true(info.ring_rows >= info.window_rows);
        assert_true(info.ring_rows <= h);
        o1 = warp_frame(pb.plan, &p, &src, 0);
        o2 = img_new(dw, dh, f, 0);
        o3 = img_new(dw, dh, f, 0);
        /* pull, rows in reverse order to show order does not matter */
        pc.src = &src;
        for (v = dh - 1; v >= 0; v--) {
            int yf, yl;
            pc.calls = 0;
            assert_int_equal(pull_s(pb.plan, v, pull_cb, &pc, o2.d + (size_t)v * o2.stride), EPR_OK);
            assert_int_equal(epr_remap_row_range(pb.plan, v, &yf, &yl), EPR_OK);
            assert_int_equal(pc.calls, yl >= yf ? yl - yf + 1 : 0);
        }
        assert_memory_equal(o1.d, o2.d, (size_t)dh * o1.stride);
        /* push with exactly the planned ring, rows one at a time */
        assert_int_equal(push_frame(pb.plan, 0, &src, &o3, trial & 1), EPR_OK);
        assert_memory_equal(o1.d, o3.d, (size_t)dh * o1.stride);
        /* the planned ring is tight: one slot fewer misses (never stale data) */
        if (info.ring_rows > 1) {
            memset(o3.d, 0, (size_t)dh * o3.stride);
            assert_int_equal(push_frame(pb.plan, info.ring_rows - 1, &src, &o3, 0), EPR_ERR_RING_MISS);
            tight++;
        }
        /* a strided output equals the packed one */
        {
            img o4 = warp_frame(pb.plan, &p, &src, 10);
            for (v = 0; v < dh; v++)
                assert_memory_equal(o1.d + (size_t)v * o1.stride, o4.d + (size_t)v * o4.stride, (size_t)dw * o1.bpp);
            free(o4.d);
        }
        plan_free(&pb);
        free(src.d); free(o1.d); free(o2.d); free(o3.d);
    }
    assert_true(tight >= 8);
}

/* One const plan serves two streams at once (left and right camera on two
 * DMA channels): two rings on it, source rows pushed interleaved, plus pull
 * rows with their own scratch in between; each output equals its
 * single-stream frame, and the plan's bytes are not written by any driver. */
static void test_two_streams_on_one_const_plan(void **state)
{
    tu_rng r;
    int trial;
    (void)state;
    tu_seed(&r, 909);
    for (trial = 0; trial < 8; trial++) {
        epr_remap_pixel_format f = (epr_remap_pixel_format)(trial % 4);
        int w = 40 + (int)(tu_next(&r) % 120), h = 30 + (int)(tu_next(&r) % 90), y, k;
        epr_mat3 H;
        epr_remap_params p;
        planbuf pb;
        const epr_remap_plan *plan;
        img src[2], ref[2], out[2], pulled;
        epr_remap_ring *ring[2];
        void *mem[2], *scratch, *plan_copy;
        emit_ctx e[2];
        size_t n, plan_bytes;
        random_rot_homography(&r, 8.0, w, h, &H);
        epr_remap_params_default(&p, w, h, w, h, f);
        p.border = trial & 4 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        assert_int_equal(epr_remap_plan_size(&p, &plan_bytes), EPR_OK);
        assert_int_equal(make_plan(&H, &p, &pb), EPR_OK);
        plan = pb.plan;
        pulled = img_new(w, h, f, 0);
        for (k = 0; k < 2; k++) {
            src[k] = img_new(w, h, f, (size_t)k * 4);
            fill_random(&src[k], &r);
            ref[k] = warp_frame(pb.plan, &p, &src[k], 0);
            out[k] = img_new(w, h, f, 0);
            assert_int_equal(epr_remap_ring_size(plan, 0, &n), EPR_OK);
            mem[k] = malloc(n + 5);
            assert_non_null(mem[k]);
            assert_int_equal(epr_remap_ring_init(plan, 0, (unsigned char *)mem[k] + 5, n, &ring[k]), EPR_OK);
            e[k].out = &out[k]; e[k].next_v = 0; e[k].bad_order = 0; e[k].fail_at = -1;
        }
        assert_int_equal(epr_remap_scratch_size(plan, &n), EPR_OK);
        scratch = malloc(n);
        plan_copy = malloc(plan_bytes);
        assert_non_null(scratch);
        assert_non_null(plan_copy);
        memcpy(plan_copy, (unsigned char *)pb.mem + 1, plan_bytes);   /* make_plan's offset */
        for (y = 0; y < h; y++) {
            pull_ctx pc;
            pc.src = &src[1];
            for (k = 0; k < 2; k++)
                assert_int_equal(epr_remap_push_row(ring[k], y, src[k].d + (size_t)y * src[k].stride,
                                                    emit_cb, &e[k]), EPR_OK);
            assert_int_equal(epr_remap_pull_row(plan, h - 1 - y, pull_cb, &pc,
                                                pulled.d + (size_t)(h - 1 - y) * pulled.stride, scratch, n), EPR_OK);
        }
        assert_memory_equal(plan_copy, (unsigned char *)pb.mem + 1, plan_bytes);
        for (k = 0; k < 2; k++) {
            assert_int_equal(e[k].next_v, h);
            assert_false(e[k].bad_order);
            assert_memory_equal(ref[k].d, out[k].d, (size_t)h * ref[k].stride);
            if (k == 1) assert_memory_equal(ref[1].d, pulled.d, (size_t)h * ref[1].stride);
            free(mem[k]); free(src[k].d); free(ref[k].d); free(out[k].d);
        }
        free(scratch); free(plan_copy); free(pulled.d);
        plan_free(&pb);
    }
}

static void test_push_order_and_callback_errors(void **state)
{
    epr_mat3 H = {{1, 0.05, 0, -0.05, 1, 0, 0, 0, 1}};
    epr_remap_params p;
    planbuf pb;
    size_t n;
    void *mem;
    epr_remap_ring *ring;
    img src = img_new(32, 24, EPR_REMAP_PIX_GRAY8, 0), out = img_new(32, 24, EPR_REMAP_PIX_GRAY8, 0);
    emit_ctx e;
    void *slot;
    int y;
    epr_status s = EPR_OK;
    (void)state;
    epr_remap_params_default(&p, 32, 24, 32, 24, EPR_REMAP_PIX_GRAY8);
    assert_int_equal(make_plan(&H, &p, &pb), EPR_OK);
    assert_int_equal(epr_remap_ring_size(pb.plan, 0, &n), EPR_OK);
    mem = malloc(n);
    assert_int_equal(epr_remap_ring_init(pb.plan, 0, mem, n - 1, &ring), EPR_ERR_WORKSPACE);
    assert_int_equal(epr_remap_ring_init(pb.plan, -1, mem, n, &ring), EPR_ERR_SIZE);
    assert_int_equal(epr_remap_ring_init(pb.plan, 0, mem, n, &ring), EPR_OK);
    e.out = &out; e.next_v = 0; e.bad_order = 0; e.fail_at = 5;
    assert_int_equal(epr_remap_push_row(ring, 1, src.d, emit_cb, &e), EPR_ERR_ORDER);
    assert_int_equal(epr_remap_ring_slot(ring, 1, &slot), EPR_ERR_ORDER);
    assert_int_equal(epr_remap_push_row(ring, 0, src.d, emit_cb, &e), EPR_OK);
    assert_int_equal(epr_remap_push_row(ring, 0, src.d, emit_cb, &e), EPR_ERR_ORDER);
    assert_int_equal(epr_remap_push_row(ring, 24, src.d, emit_cb, &e), EPR_ERR_SIZE);
    assert_int_equal(epr_remap_push_row(NULL, 1, src.d, emit_cb, &e), EPR_ERR_NULL);
    assert_int_equal(epr_remap_push_row(ring, 1, src.d, NULL, &e), EPR_ERR_NULL);
    for (y = 1; y < 24 && s == EPR_OK; y++) s = epr_remap_push_row(ring, y, src.d + y * src.stride, emit_cb, &e);
    assert_int_equal(s, EPR_ERR_ARG);   /* the callback's status stops the push */
    free(mem);
    plan_free(&pb);
    free(src.d); free(out.d);
}

/* ---- hard homographies ---- */

static void run_and_check_exact(const epr_mat3 *H, int sw, int sh, int dw, int dh, epr_remap_pixel_format f,
                                epr_remap_border b, unsigned bound)
{
    epr_remap_params p;
    planbuf pb;
    tu_rng r;
    img src = img_new(sw, sh, f, 0), out, o3;
    double G[9];
    int u, v, c;
    tu_seed(&r, 77);
    fill_smooth(&src, &r);
    epr_remap_params_default(&p, sw, sh, dw, dh, f);
    p.border = b;
    p.fill[0] = p.fill[1] = p.fill[2] = 200;
    assert_int_equal(make_plan(H, &p, &pb), EPR_OK);
    out = warp_frame(pb.plan, &p, &src, 0);
    o3 = img_new(dw, dh, f, 0);
    assert_int_equal(push_frame(pb.plan, 0, &src, &o3, 0), EPR_OK);
    assert_memory_equal(out.d, o3.d, (size_t)dh * out.stride);
    invert(H->m, G);
    for (v = 0; v < dh; v++)
        for (u = 0; u < dw; u++) {
            double x, y;
            exact_pos(G, u, v, &x, &y);
            for (c = 0; c < src.C; c++) {
                double ref = double_ref(&src, x, y, c, b, p.fill);
                long d = labs((long)get_px(&out, u, v, c) - (long)floor(ref + 0.5));
                if ((unsigned)d > bound) fail_msg("(%d,%d,%d): %u vs %.3f", u, v, c, get_px(&out, u, v, c), ref);
            }
        }
    plan_free(&pb);
    free(src.d); free(out.d); free(o3.d);
}

static void test_flips_shrink_enlarge(void **state)
{
    epr_mat3 hflip = {{-1, 0, 99, 0, 1, 0, 0, 0, 1}};
    epr_mat3 vflip = {{1, 0, 0, 0, -1, 79, 0, 0, 1}};
    epr_mat3 rot180 = {{-1, 0, 99, 0, -1, 79, 0, 0, 1}};
    epr_mat3 shrink = {{0.25, 0, 0.375, 0, 0.25, 0.375, 0, 0, 1}};
    epr_mat3 enlarge = {{4, 0, -1.5, 0, 4, -1.5, 0, 0, 1}};
    epr_mat3 transpose = {{0, 1, 0, 1, 0, 0, 0, 0, 1}};
    epr_remap_params p;
    planbuf pb;
    epr_remap_info info;
    (void)state;
    run_and_check_exact(&hflip, 100, 80, 100, 80, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, 1);
    run_and_check_exact(&vflip, 100, 80, 100, 80, EPR_REMAP_PIX_RGB8, EPR_REMAP_BORDER_CONSTANT, 1);
    run_and_check_exact(&rot180, 100, 80, 100, 80, EPR_REMAP_PIX_GRAY16, EPR_REMAP_BORDER_REPLICATE, 257);
    run_and_check_exact(&shrink, 400, 320, 100, 80, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, 1);
    run_and_check_exact(&enlarge, 100, 80, 400, 320, EPR_REMAP_PIX_RGBA8, EPR_REMAP_BORDER_REPLICATE, 1);
    run_and_check_exact(&transpose, 100, 80, 80, 100, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, 1);
    /* a vertical flip needs the whole frame in the ring: a limit refuses it */
    epr_remap_params_default(&p, 100, 80, 100, 80, EPR_REMAP_PIX_GRAY8);
    assert_int_equal(make_plan(&vflip, &p, &pb), EPR_OK);
    assert_int_equal(epr_remap_plan_info(pb.plan, &info), EPR_OK);
    assert_int_equal(info.ring_rows, 80);
    assert_int_equal(info.first_output_after, 80);
    plan_free(&pb);
    p.max_ring_rows = 79;
    assert_int_equal(make_plan(&vflip, &p, &pb), EPR_ERR_RING_LIMIT);
    plan_free(&pb);
    /* identity: 2 rows (bilinear +1), latency 2 rows; a pure shift by a whole pixel: 1 row */
    {
        epr_mat3 I = {{1, 0, 0, 0, 1, 0, 0, 0, 1}};
        p.max_ring_rows = 2;
        assert_int_equal(make_plan(&I, &p, &pb), EPR_OK);
        assert_int_equal(epr_remap_plan_info(pb.plan, &info), EPR_OK);
        assert_int_equal(info.ring_rows, 2);
        assert_int_equal(info.window_rows, 2);
        assert_int_equal(info.max_span, EPR_REMAP_MAX_SPAN);
        plan_free(&pb);
    }
}

static void test_horizon(void **state)
{
    /* w = 1 - u/50 vanishes inside a 100-px-wide output: refused */
    epr_mat3 H;
    double G[9] = {1, 0, 0, 0, 1, 0, -0.02, 0, 1};
    epr_remap_params p;
    planbuf pb;
    (void)state;
    invert(G, H.m);
    epr_remap_params_default(&p, 100, 80, 100, 80, EPR_REMAP_PIX_GRAY8);
    assert_int_equal(make_plan(&H, &p, &pb), EPR_ERR_W_SIGN);
    plan_free(&pb);
    /* w vanishing exactly at the last column: refused */
    G[6] = -0.01;
    invert(G, H.m);
    assert_int_equal(make_plan(&H, &p, &pb), EPR_ERR_W_SIGN);
    plan_free(&pb);
    /* horizon just outside the output: strong perspective, correct output */
    G[6] = -1.0 / 104.0;
    invert(G, H.m);
    run_and_check_exact(&H, 100, 80, 100, 80, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, 1);
    run_and_check_exact(&H, 100, 80, 100, 80, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_REPLICATE, 1);
    /* horizon across the rows */
    {
        double G2[9] = {1, 0, 0, 0, 1, 0, 0, -0.03, 1};
        invert(G2, H.m);
        assert_int_equal(make_plan(&H, &p, &pb), EPR_ERR_W_SIGN);
        plan_free(&pb);
    }
    /* whole output behind the camera (w < 0 everywhere) is just a sign of H */
    {
        epr_mat3 Hn = {{-1, 0, 0, 0, -1, 0, 0, 0, -1}};
        run_and_check_exact(&Hn, 50, 40, 50, 40, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, 1);
    }
}

static void test_far_outside_and_tiny(void **state)
{
    /* output entirely outside the source: all fill, no rows read, ring 0 */
    epr_mat3 T = {{1, 0, 5000, 0, 1, 0, 0, 0, 1}};
    epr_remap_params p;
    planbuf pb;
    epr_remap_info info;
    img src = img_new(60, 40, EPR_REMAP_PIX_RGB8, 0), out, o3;
    int i;
    (void)state;
    epr_remap_params_default(&p, 60, 40, 60, 40, EPR_REMAP_PIX_RGB8);
    p.fill[0] = 1; p.fill[1] = 2; p.fill[2] = 3;
    assert_int_equal(make_plan(&T, &p, &pb), EPR_OK);
    assert_int_equal(epr_remap_plan_info(pb.plan, &info), EPR_OK);
    assert_int_equal(info.ring_rows, 0);
    out = warp_frame(pb.plan, &p, &src, 0);
    for (i = 0; i < 60 * 40 * 3; i++) assert_int_equal(out.d[i], i % 3 + 1);
    o3 = img_new(60, 40, EPR_REMAP_PIX_RGB8, 0);
    assert_int_equal(push_frame(pb.plan, 0, &src, &o3, 1), EPR_OK);
    assert_memory_equal(out.d, o3.d, 60 * 40 * 3);
    plan_free(&pb);
    /* replicate far outside (source x = u - 5000): in-bounds, left-edge values */
    p.border = EPR_REMAP_BORDER_REPLICATE;
    fill_checker(&src);
    assert_int_equal(make_plan(&T, &p, &pb), EPR_OK);
    free(out.d);
    out = warp_frame(pb.plan, &p, &src, 0);
    for (i = 0; i < 40; i++) assert_int_equal(get_px(&out, 10, i, 0), get_px(&src, 0, i, 0));
    plan_free(&pb);
    free(src.d); free(out.d); free(o3.d);
    /* 1x1 source and output */
    {
        epr_mat3 I = {{1, 0, 0, 0, 1, 0, 0, 0, 1}};
        img s1 = img_new(1, 1, EPR_REMAP_PIX_GRAY8, 0), o1;
        s1.d[0] = 77;
        epr_remap_params_default(&p, 1, 1, 3, 2, EPR_REMAP_PIX_GRAY8);
        p.fill[0] = 5;
        assert_int_equal(make_plan(&I, &p, &pb), EPR_OK);
        o1 = warp_frame(pb.plan, &p, &s1, 0);
        assert_int_equal(o1.d[0], 77);
        assert_int_equal(o1.d[1], 5);
        assert_int_equal(o1.d[3], 5);
        plan_free(&pb);
        free(s1.d); free(o1.d);
    }
}

/* A one-row output leaves the v coefficients of the inverse unbounded (v
 * is 0 everywhere): the integer generator must not convert them (a
 * float-to-int64 overflow, undefined behaviour); the plan falls back to the
 * double generator, and the output is still the exact projection. */
static void test_one_row_unbounded_v(void **state)
{
    static const epr_mat3 Hs[] = {{{1, 0, 0, 0, 1, 0, 0, 8191.75, 8191.75}},
                                  {{1, 0, 0, 0, 1, 0, 0, 1e6, 1}}, {{1, 0, 0, 0, 1, 0, 0, -3e7, 1}}};
    static const int dws[] = {1, 64, 17};
    int i;
    (void)state;
    for (i = 0; i < 3; i++) {
        epr_remap_params p;
        planbuf pb;
        epr_remap_info info;
        epr_remap_params_default(&p, 64, 48, dws[i], 1, EPR_REMAP_PIX_GRAY8);
        assert_int_equal(make_plan(&Hs[i], &p, &pb), EPR_OK);
        assert_int_equal(epr_remap_plan_info(pb.plan, &info), EPR_OK);
        assert_false(info.int_spans);
        plan_free(&pb);
        run_and_check_exact(&Hs[i], 64, 48, dws[i], 1, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, 1);
        run_and_check_exact(&Hs[i], 64, 48, dws[i], 1, EPR_REMAP_PIX_RGB8, EPR_REMAP_BORDER_REPLICATE, 1);
    }
}

/* Inverses of extreme scale (reachable from any scale of H since the
 * inverse is scale-free): the numerators of the source position reach
 * 10^298 across most of the output (just inside what the plan accepts;
 * 10^308, where they overflow to inf - inf = NaN, is refused:
 * test_numerators_beyond_range); every converted position must still be
 * in range (UBSan's float-cast-overflow watches), the drivers agree, and
 * the constant border gives the one pixel that maps near the source
 * (u = v = 0) and fill elsewhere. Scaled copies of H give the same output. */
static void test_overflowing_numerators(void **state)
{
    static const double sc[] = {1.0, 1e-100, 1e190};
    tu_rng r;
    int b, k, i;
    (void)state;
    tu_seed(&r, 4242);
    for (b = 0; b < 2; b++) {
        img src = img_new(64, 48, EPR_REMAP_PIX_GRAY8, 0), first, out, o3;
        fill_random(&src, &r);
        first.d = NULL;
        for (k = 0; k < 3; k++) {
            epr_mat3 H = {{1e-200, 1e-200, 0, -1e-200, 1e-200, 0, 0, 0, 1e97}};   /* ~ (1, 1, 0; -1, 1, 0; 0, 0, 1e297) */
            epr_remap_params p;
            planbuf pb;
            for (i = 0; i < 9; i++) H.m[i] *= sc[k];
            epr_remap_params_default(&p, 64, 48, 64, 48, EPR_REMAP_PIX_GRAY8);
            p.border = b ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
            p.fill[0] = 9;
            assert_int_equal(make_plan(&H, &p, &pb), EPR_OK);
            out = warp_frame(pb.plan, &p, &src, 0);
            o3 = img_new(64, 48, EPR_REMAP_PIX_GRAY8, 0);
            assert_int_equal(push_frame(pb.plan, 0, &src, &o3, 0), EPR_OK);
            assert_memory_equal(out.d, o3.d, 48 * out.stride);
            if (!b) {
                assert_int_equal(get_px(&out, 0, 0, 0), get_px(&src, 0, 0, 0));
                for (i = 1; i < 64 * 48; i++) assert_int_equal(get_px(&out, i % 64, i / 64, 0), 9);
            }
            if (k == 0) first = out;
            else {
                assert_memory_equal(first.d, out.d, 48 * out.stride);
                free(out.d);
            }
            plan_free(&pb);
            free(o3.d);
        }
        free(first.d);
        free(src.d);
    }
}

/* Taps at the last pixel pair of a row, on the last row: every output pixel
 * reads ix = sw - 2 .. and iy = sh - 2 at its extreme, all spans interior,
 * moving right and (flipped) left. Each source row sits in its own
 * allocation of exactly sw pixels (pull driver) and the frame is packed with
 * nothing after it, so a read past a row (e.g. a 4-byte copy of a 3-byte
 * pixel) is caught by ASan; the output must still equal the integer formula
 * bit for bit. */
typedef struct rows_ctx { unsigned char **rows; } rows_ctx;

static const void *rows_cb(void *user, int y) { return ((rows_ctx *)user)->rows[y]; }

static void test_taps_at_the_row_end(void **state)
{
    static const int sws[] = {2, 3, 5, 17, 64, 301}, shs[] = {2, 3, 9};
    tu_rng r;
    int f, i, j, flip;
    (void)state;
    tu_seed(&r, 909);
    for (f = 0; f < 4; f++)
        for (i = 0; i < (int)(sizeof sws / sizeof sws[0]); i++)
            for (j = 0; j < (int)(sizeof shs / sizeof shs[0]); j++)
                for (flip = 0; flip < 2; flip++) {
                    int sw = sws[i], sh = shs[j], dw = sw - 1, dh = sh - 1, u, v, c, y, lo, hi;
                    /* source x = u + 0.3 (or sw - 1.7 - u), y = v + 0.6 */
                    epr_mat3 H = {{flip ? -1.0 : 1.0, 0, flip ? sw - 1.7 : -0.3, 0, 1, -0.6, 0, 0, 1}};
                    epr_remap_params p;
                    planbuf pb;
                    img src = img_new(sw, sh, (epr_remap_pixel_format)f, 0), out, o2;
                    int32_t *xs = malloc(sizeof *xs * (size_t)dw), *ys = malloc(sizeof *ys * (size_t)dw);
                    unsigned char **rows = malloc(sizeof *rows * (size_t)sh);
                    rows_ctx rc;
                    assert_non_null(xs); assert_non_null(ys); assert_non_null(rows);
                    fill_random(&src, &r);
                    for (y = 0; y < sh; y++) {
                        rows[y] = malloc(src.stride);
                        assert_non_null(rows[y]);
                        memcpy(rows[y], src.d + (size_t)y * src.stride, src.stride);
                    }
                    rc.rows = rows;
                    epr_remap_params_default(&p, sw, sh, dw, dh, (epr_remap_pixel_format)f);
                    assert_int_equal(make_plan(&H, &p, &pb), EPR_OK);
                    out = warp_frame(pb.plan, &p, &src, 0);
                    o2 = img_new(dw, dh, (epr_remap_pixel_format)f, 0);
                    for (v = 0; v < dh; v++)
                        assert_int_equal(pull_s(pb.plan, v, rows_cb, &rc, o2.d + (size_t)v * o2.stride), EPR_OK);
                    assert_memory_equal(out.d, o2.d, (size_t)dh * out.stride);
                    for (v = 0; v < dh; v++) {
                        assert_int_equal(coords_s(pb.plan, v, xs, ys, &lo, &hi), EPR_OK);
                        assert_int_equal(lo, 0);
                        assert_int_equal(hi, dw - 1);
                        for (u = 0; u < dw; u++)
                            for (c = 0; c < src.C; c++) {
                                unsigned want = quantised_ref(&src, xs[u], ys[u], c, p.border, p.fill);
                                if (get_px(&out, u, v, c) != want)
                                    fail_msg("fmt %d %dx%d flip %d (%d,%d,%d): got %u want %u", f, sw, sh, flip,
                                             u, v, c, get_px(&out, u, v, c), want);
                            }
                    }
                    for (y = 0; y < sh; y++) free(rows[y]);
                    plan_free(&pb);
                    free(rows); free(xs); free(ys); free(src.d); free(out.d); free(o2.d);
                }
}

/* ---- SIMD kernels ---- */

/* A random homography of one of four kinds: turn, zoom (1/4 to 4x) with
 * a turn, mirror, strong perspective. */
static void kernel_homography(tu_rng *r, int kind, int w, int h, epr_mat3 *H)
{
    double s = exp(tu_uniform(r, log(0.25), log(4.0))), a = tu_uniform(r, -0.3, 0.3);
    double c = cos(a) * s, sn = sin(a) * s;
    epr_mat3 Z = {{c, -sn, tu_uniform(r, -8, 8), sn, c, tu_uniform(r, -8, 8), 0, 0, 1}};
    if (kind == 0) random_rot_homography(r, 10.0, w, h, H);
    else if (kind == 1) *H = Z;
    else if (kind == 2) {
        epr_mat3 M = {{-1, 0, w - 1 + tu_uniform(r, -3, 3), 0, tu_next(r) & 1 ? -1.0 : 1.0, 0, 0, 0, 1}};
        if (M.m[4] < 0) M.m[5] = h - 1 + tu_uniform(r, -3, 3);
        *H = M;
    } else {
        epr_mat3 P = {{1.1, 0.05, -3.0, 0.02, 1.05, 1.5, tu_uniform(r, -2, 2) / w, tu_uniform(r, -2, 2) / h, 1.0}};
        *H = P;
    }
}

/* out (frame, pull from separately allocated rows, push through the
 * planned ring) with the plan's current kernel equals ref byte for byte. */
static void kernel_check(epr_remap_plan *plan, const epr_remap_params *p, const img *src, const img *ref,
                         const char *what)
{
    img o = warp_frame(plan, p, src, 0), o2 = img_new(p->dst_width, p->dst_height, p->format, 0);
    unsigned char **rows = malloc(sizeof *rows * (size_t)src->h);
    size_t i, n = (size_t)p->dst_height * ref->stride;
    rows_ctx rc;
    int y, v;
    assert_non_null(rows);
    for (i = 0; i < n && o.d[i] == ref->d[i]; i++) {}
    if (i < n) fail_msg("%s: frame differs at row %d byte %d: %u, portable %u", what, (int)(i / ref->stride),
                        (int)(i % ref->stride), o.d[i], ref->d[i]);
    for (y = 0; y < src->h; y++) {
        rows[y] = malloc((size_t)src->w * src->bpp);
        assert_non_null(rows[y]);
        memcpy(rows[y], src->d + (size_t)y * src->stride, (size_t)src->w * src->bpp);
    }
    rc.rows = rows;
    for (v = 0; v < p->dst_height; v++)
        assert_int_equal(pull_s(plan, v, rows_cb, &rc, o2.d + (size_t)v * o2.stride), EPR_OK);
    if (memcmp(o2.d, ref->d, n)) fail_msg("%s: pull differs", what);
    memset(o2.d, 0, n);
    assert_int_equal(push_frame(plan, 0, src, &o2, 0), EPR_OK);
    if (memcmp(o2.d, ref->d, n)) fail_msg("%s: push differs", what);
    for (y = 0; y < src->h; y++) free(rows[y]);
    free(rows); free(o.d); free(o2.d);
}

/* Every SIMD kernel this build and CPU can run (remap_simd.h) gives the
 * portable sampler's output byte for byte, through all three drivers, on
 * seeded random plans: every format and border, widths on and off the
 * vector widths, sources narrower than a vector, zooms that defeat the
 * AVX-512 row windows (its gather path), mirrors and strong perspective. */
static void test_simd_kernels_identical(void **state)
{
    static const int widths[] = {4, 5, 7, 15, 16, 17, 31, 33, 63, 64, 65, 97, 130, 257};
    tu_rng r;
    int trial, k, kernels = 0;
    (void)state;
    for (k = 1; k < EPR_RM_KERNEL_COUNT; k++) kernels += epr_rm_kernel_available(k);
    print_message("# simd kernels: %d available besides portable (best %d)\n", kernels, epr_rm_kernel_best());
    tu_seed(&r, 1212);
    for (trial = 0; trial < 96; trial++) {
        epr_remap_pixel_format f = (epr_remap_pixel_format)(trial % 4);
        int w = widths[tu_next(&r) % (sizeof widths / sizeof widths[0])], h = 2 + (int)(tu_next(&r) % 60);
        int dw = trial & 1 ? widths[tu_next(&r) % (sizeof widths / sizeof widths[0])] : 1 + (int)(tu_next(&r) % 300);
        int dh = 1 + (int)(tu_next(&r) % 50);
        epr_mat3 H;
        epr_remap_params p;
        planbuf pb;
        img src = img_new(w, h, f, 0), ref;
        char what[160];
        fill_random(&src, &r);
        kernel_homography(&r, (trial / 4) % 4, w, h, &H);
        epr_remap_params_default(&p, w, h, dw, dh, f);
        p.border = trial & 8 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        p.fill[0] = 7; p.fill[1] = 77; p.fill[2] = 177; p.fill[3] = 250;
        if (make_plan(&H, &p, &pb) != EPR_OK) {   /* e.g. the horizon in view */
            plan_free(&pb);
            free(src.d);
            continue;
        }
        assert_int_equal(epr_rm_plan_set_kernel(pb.plan, EPR_RM_KERNEL_PORTABLE), EPR_OK);
        ref = warp_frame(pb.plan, &p, &src, 0);
        for (k = 1; k < EPR_RM_KERNEL_COUNT; k++) {
            if (!epr_rm_kernel_available(k)) {
                assert_int_equal(epr_rm_plan_set_kernel(pb.plan, k), EPR_ERR_ARG);
                continue;
            }
            assert_int_equal(epr_rm_plan_set_kernel(pb.plan, k), EPR_OK);
            snprintf(what, sizeof what, "kernel %d trial %d fmt %d %dx%d -> %dx%d border %d", k, trial, (int)f,
                     w, h, dw, dh, (int)p.border);
            kernel_check(pb.plan, &p, &src, &ref, what);
        }
        plan_free(&pb);
        free(src.d); free(ref.d);
    }
    assert_int_equal(epr_rm_plan_set_kernel(NULL, 0), EPR_ERR_ARG);
}

/* The kernels' arithmetic at its rounding boundaries, called directly: each
 * of NB pixels reads its own 2x2 block, whose taps and weights put the exact
 * weighted sum at 32767 or 32768 mod 65536, where a rounding off by one
 * shows (random images reach it once in 65536 pixels). The blocks of each
 * group of G pixels spread over L + 1 columns (and, with rows, over three
 * rows), L on both sides of each kernel's row-window limits (AVX-512: 32
 * or 16 gray8 pixels within 63 bytes, 8 rgb8/rgba8 pixels within 64 - 2C;
 * AVX2: 8 gray8 pixels within 15; two rows), so both the window and the gather
 * paths and their edges are checked. */
typedef int (*kernel_fn)(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o);

static kernel_fn kernel_of(int k)
{
    switch (k) {
    case EPR_RM_KERNEL_SSE2: return epr_rm_span_sse2;
    case EPR_RM_KERNEL_AVX2: return epr_rm_span_avx2;
    case EPR_RM_KERNEL_AVX512: return epr_rm_span_avx512;
    case EPR_RM_KERNEL_NEON: return epr_rm_span_neon;
    default: return NULL;
    }
}

typedef struct quad { unsigned t[4], fx, fy; } quad;

static uint64_t quad_sum(const quad *q)
{
    uint64_t top = (uint64_t)q->t[0] * (256 - q->fx) + (uint64_t)q->t[1] * q->fx;
    uint64_t bot = (uint64_t)q->t[2] * (256 - q->fx) + (uint64_t)q->t[3] * q->fx;
    return top * (256 - q->fy) + bot * q->fy;
}

static void boundary_quads(tu_rng *r, unsigned maxv, quad *qs, int n)
{
    int i = 0, j;
    while (i < n) {
        quad q;
        for (j = 0; j < 4; j++) q.t[j] = (unsigned)(tu_next(r) % (maxv + 1u));
        q.fx = (unsigned)(tu_next(r) & 255u);
        q.fy = (unsigned)(tu_next(r) & 255u);
        if ((quad_sum(&q) & 0xffffu) == (i & 1 ? 32768u : 32767u)) qs[i++] = q;
    }
}

#define NB 37
static void kernel_boundaries(int fmt, int G, int L, int rows, const quad *qs)
{
    int32_t xs[NB + SIMD_GROUP], ys[NB + SIMD_GROUP], bx[NB], by[NB];
    int C = fmt == EPR_REMAP_PIX_RGB8 ? 3 : fmt == EPR_REMAP_PIX_RGBA8 ? 4 : 1, sw;
    img src;
    simd_run q;
    int i, c, k;
    for (i = 0; i < NB; i++) {
        bx[i] = (i / G) * (L + 2) + (i % G) * L / (G - 1);
        by[i] = rows ? (i % G == G - 1 ? 2 : i & 1) : 0;
    }
    sw = bx[NB - 1] + 2;
    src = img_new(sw, 4, (epr_remap_pixel_format)fmt, 0);
    for (i = 0; i < NB + SIMD_GROUP; i++) {
        int b = i < NB ? i : NB - 1;
        xs[i] = (int32_t)((uint32_t)bx[b] << 16 | qs[b].fx << 8 | 128u);
        ys[i] = (int32_t)((uint32_t)by[b] << 16 | qs[b].fy << 8 | 128u);
        for (c = 0; i < NB && c < C; c++) {
            set_px(&src, bx[i], by[i], c, qs[i].t[0]);
            set_px(&src, bx[i] + 1, by[i], c, qs[i].t[1]);
            set_px(&src, bx[i], by[i] + 1, c, qs[i].t[2]);
            set_px(&src, bx[i] + 1, by[i] + 1, c, qs[i].t[3]);
        }
    }
    q.r0 = src.d; q.stride = (int32_t)src.stride; q.y0 = 0; q.y1 = 3; q.sw = sw; q.n = NB; q.x = xs; q.y = ys;
    for (k = 1; k < EPR_RM_KERNEL_COUNT; k++) {
        img out = img_new(NB, 1, (epr_remap_pixel_format)fmt, 0);
        if (epr_rm_kernel_available(k) && kernel_of(k)((epr_remap_pixel_format)fmt, &q, out.d))
            for (i = 0; i < NB; i++)
                for (c = 0; c < C; c++) {
                    unsigned want = (unsigned)((quad_sum(&qs[i]) + 32768u) >> 16);
                    if (get_px(&out, i, 0, c) != want)
                        fail_msg("kernel %d fmt %d G %d L %d rows %d pixel %d: got %u want %u (sum %% 65536 = %u)",
                                 k, fmt, G, L, rows, i, get_px(&out, i, 0, c), want,
                                 (unsigned)(quad_sum(&qs[i]) & 0xffffu));
                }
        free(out.d);
    }
    free(src.d);
}

static void test_simd_kernel_rounding_boundaries(void **state)
{
    static const int L8[] = {14, 15, 16, 19, 20, 21, 40}, L16[] = {30, 61, 62, 63, 64, 75}, L32[] = {62, 63, 64};
    quad qs[NB];
    tu_rng r;
    int fmt, i, rows;
    (void)state;
    tu_seed(&r, 1313);
    for (fmt = 0; fmt < 4; fmt++) {
        boundary_quads(&r, fmt == EPR_REMAP_PIX_GRAY16 ? 65535u : 255u, qs, NB);
        for (rows = 0; rows < 2; rows++) {
            for (i = 0; i < (int)(sizeof L8 / sizeof L8[0]); i++) kernel_boundaries(fmt, 8, L8[i], rows, qs);
            for (i = 0; i < (int)(sizeof L16 / sizeof L16[0]); i++) kernel_boundaries(fmt, 16, L16[i], rows, qs);
            for (i = 0; i < (int)(sizeof L32 / sizeof L32[0]); i++) kernel_boundaries(fmt, 32, L32[i], rows, qs);
        }
    }
}
#undef NB

static epr_status emit_discard(void *user, int v, const void *row)
{
    (void)user; (void)v; (void)row;
    return EPR_OK;
}

/* Reviewer's cases: the plan's singularity test is relative to the rows
 * (a large shift is not singular); ring sizes beyond the source height and
 * slots past the last row are refused; the source and output size limits
 * hold exactly. */
static void test_validation_limits(void **state)
{
    epr_mat3 T = {{1, 0, 20000, 0, 1, 0, 0, 0, 1}}, S = {{0.25, 0, 4000, 0, 0.25, 0, 0, 0, 1}};
    epr_mat3 I = {{1, 0, 0, 0, 1, 0, 0, 0, 1}};
    epr_remap_params p;
    epr_remap_plan *plan;
    epr_remap_ring *ring;
    static unsigned char buf[1 << 16], rbuf[1 << 16];
    unsigned char row[16];
    void *slot;
    size_t n;
    int y;
    (void)state;
    memset(row, 7, sizeof row);
    epr_remap_params_default(&p, 16, 16, 16, 16, EPR_REMAP_PIX_GRAY8);
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_OK);
    assert_int_equal(epr_remap_plan_init(&T, &p, buf, sizeof buf, &plan), EPR_OK);
    assert_int_equal(epr_remap_plan_init(&S, &p, buf, sizeof buf, &plan), EPR_OK);
    {   /* any scale of H is the same map (det would under/overflow) */
        epr_mat3 Is = I;
        int k;
        for (k = 0; k < 9; k += 4) Is.m[k] = 1e-110;
        assert_int_equal(epr_remap_plan_init(&Is, &p, buf, sizeof buf, &plan), EPR_OK);
        for (k = 0; k < 9; k += 4) Is.m[k] = 1e103;
        assert_int_equal(epr_remap_plan_init(&Is, &p, buf, sizeof buf, &plan), EPR_OK);
    }
    assert_int_equal(epr_remap_plan_init(&I, &p, buf, sizeof buf, &plan), EPR_OK);
    assert_int_equal(epr_remap_ring_size(plan, 17, &n), EPR_ERR_SIZE);
    assert_int_equal(epr_remap_ring_size(plan, 16, &n), EPR_OK);
    assert_int_equal(epr_remap_ring_init(plan, 17, rbuf, sizeof rbuf, &ring), EPR_ERR_SIZE);
    assert_int_equal(epr_remap_ring_init(plan, 0, rbuf, sizeof rbuf, &ring), EPR_OK);
    assert_int_equal(epr_remap_ring_slot(ring, -1, &slot), EPR_ERR_SIZE);
    for (y = 0; y < 16; y++) {
        assert_int_equal(epr_remap_ring_slot(ring, y, &slot), EPR_OK);
        memcpy(slot, row, 16);
        assert_int_equal(epr_remap_push_row(ring, y, NULL, emit_discard, NULL), EPR_OK);
    }
    assert_int_equal(epr_remap_ring_slot(ring, 16, &slot), EPR_ERR_SIZE);
    {   /* the size limits exactly: the largest sized, one more refused */
        int *dims[4];
        const int lim[4] = {EPR_REMAP_MAX_SRC_DIM, EPR_REMAP_MAX_SRC_DIM, EPR_REMAP_MAX_DST_DIM,
                            EPR_REMAP_MAX_DST_DIM};
        int k;
        assert_int_equal(EPR_REMAP_MAX_SRC_DIM, 8192);
        assert_int_equal(EPR_REMAP_MAX_DST_DIM, 16384);
        dims[0] = &p.src_width; dims[1] = &p.src_height; dims[2] = &p.dst_width; dims[3] = &p.dst_height;
        for (k = 0; k < 4; k++) {
            epr_remap_params_default(&p, 16, 16, 16, 16, EPR_REMAP_PIX_GRAY8);
            *dims[k] = lim[k];
            assert_int_equal(epr_remap_plan_size(&p, &n), EPR_OK);
            *dims[k] = lim[k] + 1;
            assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
        }
        epr_remap_params_default(&p, EPR_REMAP_MAX_SRC_DIM, EPR_REMAP_MAX_SRC_DIM, EPR_REMAP_MAX_DST_DIM,
                                 EPR_REMAP_MAX_DST_DIM, EPR_REMAP_PIX_RGBA8);
        assert_int_equal(epr_remap_plan_size(&p, &n), EPR_OK);
    }
}

static void test_validation(void **state)
{
    epr_mat3 I = {{1, 0, 0, 0, 1, 0, 0, 0, 1}}, bad = I, sing = {{1, 2, 3, 2, 4, 6, 0, 0, 1}};
    epr_remap_params p;
    epr_remap_plan *plan;
    size_t n;
    static unsigned char buf[1 << 16];
    int bytes;
    unsigned char row[16];
    (void)state;
    assert_int_equal(epr_remap_params_default(NULL, 1, 1, 1, 1, EPR_REMAP_PIX_GRAY8), EPR_ERR_NULL);
    epr_remap_params_default(&p, 16, 16, 16, 16, EPR_REMAP_PIX_GRAY8);
    assert_int_equal(epr_remap_plan_size(NULL, &n), EPR_ERR_NULL);
    assert_int_equal(epr_remap_plan_size(&p, NULL), EPR_ERR_NULL);
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_OK);
    assert_int_equal(epr_remap_plan_init(&I, &p, buf, n - 1, &plan), EPR_ERR_WORKSPACE);
    assert_int_equal(epr_remap_plan_init(NULL, &p, buf, n, &plan), EPR_ERR_NULL);
    assert_int_equal(epr_remap_plan_init(&I, &p, NULL, n, &plan), EPR_ERR_NULL);
    bad.m[4] = NAN;
    assert_int_equal(epr_remap_plan_init(&bad, &p, buf, n, &plan), EPR_ERR_NOT_FINITE);
    bad.m[4] = INFINITY;
    assert_int_equal(epr_remap_plan_init(&bad, &p, buf, n, &plan), EPR_ERR_NOT_FINITE);
    assert_int_equal(epr_remap_plan_init(&sing, &p, buf, n, &plan), EPR_ERR_SINGULAR);
    p.src_width = 0; assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
    p.src_width = EPR_REMAP_MAX_SRC_DIM + 1; assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
    p.src_width = 16; p.dst_height = -3; assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
    p.dst_height = 16; p.format = (epr_remap_pixel_format)9; assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_ARG);
    p.format = EPR_REMAP_PIX_GRAY8; p.fill[0] = 256; assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_ARG);
    p.format = EPR_REMAP_PIX_GRAY16; assert_int_equal(epr_remap_plan_size(&p, &n), EPR_OK);
    p.format = EPR_REMAP_PIX_GRAY8; p.fill[0] = 0; p.border = (epr_remap_border)5; assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_ARG);
    p.border = EPR_REMAP_BORDER_CONSTANT; p.max_error_px = NAN; assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_NOT_FINITE);
    p.max_error_px = 1e-4; assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_ARG);
    p.max_error_px = 0; p.max_ring_rows = -1; assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
    p.max_ring_rows = 0;
    assert_int_equal(epr_remap_pixel_size(EPR_REMAP_PIX_RGBA8, &bytes), EPR_OK);
    assert_int_equal(bytes, 4);
    assert_int_equal(epr_remap_pixel_size((epr_remap_pixel_format)-1, &bytes), EPR_ERR_ARG);
    assert_int_equal(epr_remap_plan_init(&I, &p, buf, sizeof buf, &plan), EPR_OK);
    assert_int_equal(frame_s(plan, row, 8, row, 16), EPR_ERR_SIZE);   /* stride < row */
    assert_int_equal(frame_s(plan, NULL, 16, row, 16), EPR_ERR_NULL);
    {   /* the caller's scratch: exactly epr_remap_scratch_size bytes, NULL or one byte fewer refused */
        static uint64_t sc[1024];
        int32_t xs[16], ys[16];
        int lo, hi;
        size_t ns;
        epr_remap_info info;
        assert_int_equal(epr_remap_scratch_size(plan, &ns), EPR_OK);
        assert_int_equal(epr_remap_scratch_size(NULL, &ns), EPR_ERR_NULL);
        assert_int_equal(epr_remap_scratch_size(plan, NULL), EPR_ERR_NULL);
        assert_int_equal(epr_remap_plan_info(plan, &info), EPR_OK);
        assert_int_equal(info.scratch_bytes, ns);
        assert_true(ns <= sizeof sc);
        assert_int_equal(epr_remap_frame(plan, row, 16, row, 16, sc, ns - 1), EPR_ERR_WORKSPACE);
        assert_int_equal(epr_remap_frame(plan, row, 16, row, 16, NULL, ns), EPR_ERR_NULL);
        assert_int_equal(epr_remap_pull_row(plan, 0, pull_cb, NULL, row, sc, ns - 1), EPR_ERR_WORKSPACE);
        assert_int_equal(epr_remap_pull_row(plan, 0, pull_cb, NULL, row, NULL, ns), EPR_ERR_NULL);
        assert_int_equal(epr_remap_row_coords(plan, 0, xs, ys, &lo, &hi, sc, ns - 1), EPR_ERR_WORKSPACE);
        assert_int_equal(epr_remap_row_coords(plan, 0, xs, ys, &lo, &hi, NULL, ns), EPR_ERR_NULL);
        assert_int_equal(epr_remap_row_coords(plan, 0, xs, ys, &lo, &hi, (unsigned char *)sc + 3, ns), EPR_OK);
    }
    assert_int_equal(pull_s(plan, 16, pull_cb, NULL, row), EPR_ERR_SIZE);
    assert_int_equal(pull_s(plan, -1, pull_cb, NULL, row), EPR_ERR_SIZE);
    {
        int yf, yl;
        assert_int_equal(epr_remap_row_range(plan, 3, &yf, &yl), EPR_OK);
        assert_int_equal(yf, 3);
        assert_int_equal(yl, 4);
        assert_int_equal(epr_remap_row_range(plan, 15, &yf, &yl), EPR_OK);
        assert_int_equal(yl, 15);   /* the +1 row is clipped at the bottom */
    }
    /* a pull callback that cannot deliver */
    {
        pull_ctx pc;
        img s = img_new(16, 16, EPR_REMAP_PIX_GRAY8, 0);
        pc.src = &s;
        assert_int_equal(pull_s(plan, 2, pull_cb, &pc, row), EPR_OK);
        free(s.d);
    }
    /* a plan buffer that was never initialised is rejected */
    memset(buf, 0, sizeof buf);
    assert_int_equal(frame_s((epr_remap_plan *)(void *)buf, row, 16, row, 16), EPR_ERR_ARG);
    /* 16-bit: odd stride refused */
    epr_remap_params_default(&p, 4, 4, 4, 4, EPR_REMAP_PIX_GRAY16);
    assert_int_equal(epr_remap_plan_init(&I, &p, buf, sizeof buf, &plan), EPR_OK);
    {
        uint16_t s16[32], d16[32];
        assert_int_equal(frame_s(plan, s16, 6, d16, 8), EPR_ERR_SIZE);
        assert_int_equal(frame_s(plan, s16, 11, d16, 8), EPR_ERR_ARG);
        assert_int_equal(frame_s(plan, s16, 8, d16, 8), EPR_OK);
    }
}

static const void *null_cb(void *user, int y) { (void)user; (void)y; return NULL; }

static void test_pull_miss(void **state)
{
    epr_mat3 I = {{1, 0, 0, 0, 1, 0, 0, 0, 1}};
    epr_remap_params p;
    planbuf pb;
    unsigned char row[16];
    (void)state;
    epr_remap_params_default(&p, 16, 16, 16, 16, EPR_REMAP_PIX_GRAY8);
    assert_int_equal(make_plan(&I, &p, &pb), EPR_OK);
    assert_int_equal(pull_s(pb.plan, 2, null_cb, NULL, row), EPR_ERR_RING_MISS);
    plan_free(&pb);
}

/* Ring figures for a rectification-like rotation on 1920x1080 stay a small
 * fraction of the frame (the README quotes these from `epirect bench`). */
static void test_ring_fraction_1080p(void **state)
{
    const double deg[3] = {2.0, 3.0, 5.0};
    const double axis[3] = {0.8, 0.6, 0.0};
    int i;
    (void)state;
    for (i = 0; i < 3; i++) {
        epr_mat3 H;
        epr_remap_params p;
        planbuf pb;
        epr_remap_info info;
        rot_homography(axis, deg[i] * 3.14159265358979323846 / 180.0, 1.2 * 1920, 959.5, 539.5, &H);
        epr_remap_params_default(&p, 1920, 1080, 1920, 1080, EPR_REMAP_PIX_GRAY8);
        assert_int_equal(make_plan(&H, &p, &pb), EPR_OK);
        assert_int_equal(epr_remap_plan_info(pb.plan, &info), EPR_OK);
        printf("# 1920x1080, %.0f deg: ring %d rows (%zu bytes), window %d, lag %d, span %d..%d, plan %zu bytes\n",
               deg[i], info.ring_rows, info.ring_bytes, info.window_rows, info.max_row_lag,
               info.min_span, info.max_span, info.plan_bytes);
        assert_true(info.ring_rows < 1080 / 4);
        assert_true(info.min_span >= 8);
        plan_free(&pb);
    }
}

/* ---- camera formats (NV12, YUYV) ---- */

/* A YUV frame as three GRAY8 planes; chroma cw x ch. */
typedef struct yuv { epr_remap_pixel_format f; int w, h, cw, ch; img P[3]; } yuv;

static int yuv_mem_rows(epr_remap_pixel_format f, int h) { return f == EPR_REMAP_PIX_NV12 ? h + h / 2 : h; }
static size_t yuv_row_bytes(epr_remap_pixel_format f, int w) { return f == EPR_REMAP_PIX_NV12 ? (size_t)w : 2u * (size_t)w; }

static yuv yuv_new(epr_remap_pixel_format f, int w, int h)
{
    yuv m;
    m.f = f; m.w = w; m.h = h; m.cw = w / 2; m.ch = f == EPR_REMAP_PIX_NV12 ? h / 2 : h;
    m.P[0] = img_new(w, h, EPR_REMAP_PIX_GRAY8, 0);
    m.P[1] = img_new(m.cw, m.ch, EPR_REMAP_PIX_GRAY8, 0);
    m.P[2] = img_new(m.cw, m.ch, EPR_REMAP_PIX_GRAY8, 0);
    return m;
}

static void yuv_free(yuv *m) { int i; for (i = 0; i < 3; i++) free(m->P[i].d); }

/* Byte of sample (x, y) of plane c in a packed frame buffer. */
static size_t yuv_offset(const yuv *m, int c, int x, int y, size_t stride)
{
    if (m->f == EPR_REMAP_PIX_NV12)
        return c == 0 ? (size_t)y * stride + (size_t)x : (size_t)(m->h + y) * stride + 2u * (size_t)x + (size_t)(c - 1);
    return (size_t)y * stride + (c == 0 ? 2u * (size_t)x : 4u * (size_t)x + (c == 1 ? 1u : 3u));
}

static unsigned char *yuv_pack(const yuv *m, size_t stride)
{
    unsigned char *b = calloc((size_t)yuv_mem_rows(m->f, m->h), stride);
    int c, x, y;
    assert_non_null(b);
    for (c = 0; c < 3; c++)
        for (y = 0; y < m->P[c].h; y++)
            for (x = 0; x < m->P[c].w; x++) b[yuv_offset(m, c, x, y, stride)] = (unsigned char)get_px(&m->P[c], x, y, 0);
    return b;
}

static unsigned yuv_get(const yuv *m, const unsigned char *b, size_t stride, int c, int x, int y)
{
    return b[yuv_offset(m, c, x, y, stride)];
}

/* Plane c's chroma siting: plane coordinates -> luma coordinates. */
static void yuv_pa(epr_remap_pixel_format f, int c, double pa[4])
{
    pa[0] = c ? 2.0 : 1.0; pa[1] = 0.0;
    pa[2] = c && f == EPR_REMAP_PIX_NV12 ? 2.0 : 1.0;
    pa[3] = c && f == EPR_REMAP_PIX_NV12 ? 0.5 : 0.0;
}

/* Exact source position, in plane c's grid, of output sample (i, j) of plane c. */
static void yuv_exact(const double *G, epr_remap_pixel_format f, int c, int i, int j, double *x, double *y)
{
    double pa[4], u, v, w;
    yuv_pa(f, c, pa);
    u = pa[0] * i + pa[1];
    v = pa[2] * j + pa[3];
    w = G[6] * u + G[7] * v + G[8];
    *x = ((G[0] * u + G[1] * v + G[2]) / w - pa[1]) / pa[0];
    *y = ((G[3] * u + G[4] * v + G[5]) / w - pa[3]) / pa[2];
}

typedef struct yuv_sink { unsigned char *out; size_t stride, row_bytes; int next[2], dh, bad; } yuv_sink;

static epr_status yuv_emit(void *user, int r, const void *row)
{
    yuv_sink *s = (yuv_sink *)user;
    int plane = r >= s->dh;
    if (r != s->next[plane]) s->bad = 1;
    s->next[plane] = r + 1;
    memcpy(s->out + (size_t)r * s->stride, row, s->row_bytes);
    return EPR_OK;
}

/* Push a packed frame (sw x sh, stride ss) in sensor order (NV12: Y 2j,
 * Y 2j+1, UV j) through a ring of ring_rows; out gets rows by memory number. */
typedef struct yuv_io { const unsigned char *src; size_t ss; int sw, sh; unsigned char *out; size_t ds; int dw, dh; } yuv_io;

static epr_status yuv_push(const epr_remap_plan *plan, epr_remap_pixel_format f, int ring_rows, const yuv_io *io,
                           int zero_copy)
{
    size_t n;
    void *mem;
    epr_remap_ring *ring;
    yuv_sink sink;
    int q, emitted, nrows = yuv_mem_rows(f, io->sh);
    epr_status s = EPR_OK;
    assert_int_equal(epr_remap_ring_size(plan, ring_rows, &n), EPR_OK);
    mem = malloc(n + 5);
    assert_non_null(mem);
    assert_int_equal(epr_remap_ring_init(plan, ring_rows, (unsigned char *)mem + 5, n, &ring), EPR_OK);
    sink.out = io->out; sink.stride = io->ds; sink.row_bytes = yuv_row_bytes(f, io->dw);
    sink.next[0] = 0; sink.next[1] = io->dh; sink.dh = f == EPR_REMAP_PIX_NV12 ? io->dh : 1 << 30; sink.bad = 0;
    for (q = 0; q < nrows && s == EPR_OK; q++) {
        int y = f != EPR_REMAP_PIX_NV12 ? q : q % 3 < 2 ? 2 * (q / 3) + q % 3 : io->sh + q / 3;
        const unsigned char *row = io->src + (size_t)y * io->ss;
        void *slot;
        /* any other row is out of order */
        if (y > 0) assert_int_equal(epr_remap_push_row(ring, y - 1, row, yuv_emit, &sink), EPR_ERR_ORDER);
        if (zero_copy && epr_remap_ring_slot(ring, y, &slot) == EPR_OK) {
            memcpy(slot, row, yuv_row_bytes(f, io->sw));
            row = NULL;
        }
        s = epr_remap_push_row(ring, y, row, yuv_emit, &sink);
    }
    if (s == EPR_OK) {
        assert_int_equal(epr_remap_ring_rows_emitted(ring, &emitted), EPR_OK);
        assert_int_equal(emitted, yuv_mem_rows(f, io->dh));
    }
    assert_false(sink.bad);
    free(mem);
    return s;
}

typedef struct yuv_pull_ctx { const unsigned char *src; size_t ss; int rows; } yuv_pull_ctx;

static const void *yuv_pull_cb(void *user, int y)
{
    yuv_pull_ctx *c = (yuv_pull_ctx *)user;
    c->rows++;
    return c->src + (size_t)y * c->ss;
}

/* Frame = pull = push (planned ring, rows one at a time, zero-copy or not),
 * and each plane against a double bilinear at its exact position (smooth
 * planes: within 1 level), over random rotations, sizes, borders. */
static void check_yuv(epr_remap_pixel_format f, uint64_t seed)
{
    tu_rng r;
    int trial, c, worst = 0;
    tu_seed(&r, seed);
    for (trial = 0; trial < 8; trial++) {
        int w = 2 * (20 + (int)(tu_next(&r) % 100)), h = 2 * (15 + (int)(tu_next(&r) % 70));
        int dw = w + 2 * (int)(tu_next(&r) % 8), dh = h - 2 * (int)(tu_next(&r) % 5), i, j, v;
        yuv src = yuv_new(f, w, h), shape = src;
        epr_mat3 H;
        epr_remap_params p;
        planbuf pb;
        epr_remap_info info;
        yuv_io io;
        yuv_pull_ctx pc;
        size_t ss = yuv_row_bytes(f, w) + 3, ds = yuv_row_bytes(f, dw) + (trial & 1);
        size_t obytes = (size_t)yuv_mem_rows(f, dh) * ds;
        unsigned char *sb, *o1 = calloc(1, obytes), *o2 = calloc(1, obytes), *o3 = calloc(1, obytes);
        double G[9];
        assert_true(o1 && o2 && o3);
        for (c = 0; c < 3; c++) fill_smooth(&src.P[c], &r);
        sb = yuv_pack(&src, ss);
        random_rot_homography(&r, 10.0, w, h, &H);
        if (trial == 7) { memset(H.m, 0, sizeof H.m); H.m[0] = 0.5; H.m[4] = 0.5; H.m[8] = 1.0; H.m[2] = 3.0; }
        epr_remap_params_default(&p, w, h, dw, dh, f);
        p.border = trial & 2 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        p.fill[0] = 16; p.fill[1] = 100; p.fill[2] = 200;
        assert_int_equal(make_plan(&H, &p, &pb), EPR_OK);
        assert_int_equal(epr_remap_plan_info(pb.plan, &info), EPR_OK);
        assert_true(f == EPR_REMAP_PIX_NV12 ? info.chroma_ring_rows > 0 : info.chroma_ring_rows == 0);
        assert_int_equal(frame_s(pb.plan, sb, ss, o1, ds), EPR_OK);
        pc.src = sb; pc.ss = ss;
        for (v = yuv_mem_rows(f, dh) - 1; v >= 0; v--) {
            int yf, yl;
            pc.rows = 0;
            assert_int_equal(pull_s(pb.plan, v, yuv_pull_cb, &pc, o2 + (size_t)v * ds), EPR_OK);
            assert_int_equal(epr_remap_row_range(pb.plan, v, &yf, &yl), EPR_OK);
            assert_int_equal(pc.rows, yl >= yf ? yl - yf + 1 : 0);
        }
        assert_memory_equal(o1, o2, obytes);
        io.src = sb; io.ss = ss; io.sw = w; io.sh = h; io.out = o3; io.ds = ds; io.dw = dw; io.dh = dh;
        assert_int_equal(yuv_push(pb.plan, f, 0, &io, trial & 1), EPR_OK);
        assert_memory_equal(o1, o3, obytes);
        /* YUYV: one ring for both planes, exact: a slot fewer misses */
        if (f == EPR_REMAP_PIX_YUYV && info.ring_rows > 1)
            assert_int_equal(yuv_push(pb.plan, f, info.ring_rows - 1, &io, 0), EPR_ERR_RING_MISS);
        invert(H.m, G);
        shape.w = dw; shape.h = dh;   /* the output's layout */
        for (c = 0; c < 3; c++)
            for (j = 0; j < (c ? (f == EPR_REMAP_PIX_NV12 ? dh / 2 : dh) : dh); j++)
                for (i = 0; i < (c ? dw / 2 : dw); i++) {
                    double x, y, ref;
                    int d;
                    yuv_exact(G, f, c, i, j, &x, &y);
                    ref = double_ref(&src.P[c], x, y, 0, p.border, &p.fill[c]);
                    d = abs((int)yuv_get(&shape, o1, ds, c, i, j) - (int)floor(ref + 0.5));
                    if (d > worst) worst = d;
                    if (d > 1) fail_msg("fmt %d plane %d (%d,%d) at (%.3f, %.3f), trial %d: %u vs ref %.3f", f, c, i, j,
                                        x, y, trial, yuv_get(&shape, o1, ds, c, i, j), ref);
                }
        plan_free(&pb);
        yuv_free(&src);
        free(sb); free(o1); free(o2); free(o3);
    }
    printf("# %s vs double per plane: max diff %d (bound 1)\n", f == EPR_REMAP_PIX_NV12 ? "NV12" : "YUYV", worst);
}

static void test_yuv_drivers_and_vs_double(void **state)
{
    (void)state;
    check_yuv(EPR_REMAP_PIX_NV12, 501);
    check_yuv(EPR_REMAP_PIX_YUYV, 502);
}

/* The chroma siting, on known values: a 2x shrink. NV12: output chroma row
 * j sits at luma 2j + 1/2, i.e. source luma 4j + 1, source chroma row
 * 2j + 1/4: a U plane of 8 per row gives 16 j + 2 (left/MPEG-2 siting; a
 * centre-agnostic 2j would give 16 j). YUYV: output chroma i at luma 2i,
 * source luma 4i, source chroma 2i: U = 8 i there gives 16 i. */
static void test_yuv_siting(void **state)
{
    int k;
    (void)state;
    for (k = 0; k < 2; k++) {
        epr_remap_pixel_format f = k ? EPR_REMAP_PIX_YUYV : EPR_REMAP_PIX_NV12;
        const int w = 32, h = 32, dw = 16, dh = 16;
        yuv src = yuv_new(f, w, h), dst = yuv_new(f, dw, dh);
        epr_mat3 H = {{0.5, 0, 0, 0, 0.5, 0, 0, 0, 1}};
        epr_remap_params p;
        planbuf pb;
        size_t ss = yuv_row_bytes(f, w), ds = yuv_row_bytes(f, dw);
        unsigned char *sb, *ob = calloc((size_t)yuv_mem_rows(f, dh), ds);
        int i, j;
        for (j = 0; j < src.ch; j++)
            for (i = 0; i < src.cw; i++) {
                set_px(&src.P[1], i, j, 0, (unsigned)(k ? 8 * i : 8 * j));
                set_px(&src.P[2], i, j, 0, 77);
            }
        sb = yuv_pack(&src, ss);
        epr_remap_params_default(&p, w, h, dw, dh, f);
        p.border = EPR_REMAP_BORDER_REPLICATE;
        assert_int_equal(make_plan(&H, &p, &pb), EPR_OK);
        assert_int_equal(frame_s(pb.plan, sb, ss, ob, ds), EPR_OK);
        for (j = 0; j < dst.ch - 1; j++)
            for (i = 0; i < dst.cw - 1; i++) {
                assert_int_equal(yuv_get(&dst, ob, ds, 1, i, j), k ? 16 * i : 16 * j + 2);
                assert_int_equal(yuv_get(&dst, ob, ds, 2, i, j), 77);
            }
        plan_free(&pb);
        yuv_free(&src); yuv_free(&dst);
        free(sb); free(ob);
    }
}

/* Odd sizes are refused; the pixel size and the memory rows. */
static void test_yuv_validation(void **state)
{
    epr_remap_params p;
    size_t n;
    int b;
    (void)state;
    assert_int_equal(epr_remap_pixel_size(EPR_REMAP_PIX_NV12, &b), EPR_OK);
    assert_int_equal(b, 1);
    assert_int_equal(epr_remap_pixel_size(EPR_REMAP_PIX_YUYV, &b), EPR_OK);
    assert_int_equal(b, 2);
    assert_int_equal(epr_remap_pixel_size((epr_remap_pixel_format)16, &b), EPR_ERR_ARG);
    epr_remap_params_default(&p, 33, 32, 32, 32, EPR_REMAP_PIX_NV12);
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
    epr_remap_params_default(&p, 32, 31, 32, 32, EPR_REMAP_PIX_NV12);
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
    epr_remap_params_default(&p, 32, 32, 32, 31, EPR_REMAP_PIX_NV12);
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
    epr_remap_params_default(&p, 32, 31, 30, 31, EPR_REMAP_PIX_YUYV);
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_OK);
    epr_remap_params_default(&p, 32, 31, 31, 31, EPR_REMAP_PIX_YUYV);
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
    epr_remap_params_default(&p, 32, 32, 32, 32, (epr_remap_pixel_format)17);
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_ARG);
    epr_remap_params_default(&p, 32, 32, 32, 32, EPR_REMAP_PIX_NV12);
    p.fill[2] = 256;
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_ARG);
}

/* ---- lens plans (maps that are not homographies) ---- */

typedef struct lens_case { epr_mat3 Kn, R, Ks; epr_lens lens; } lens_case;

static void cam(double f, double ar, double cx, double cy, epr_mat3 *K)
{
    double k[9] = {f, 0, cx, 0, f * ar, cy, 0, 0, 1};
    memcpy(K->m, k, sizeof k);
}

/* A seeded random lens: Brown (barrel or pincushion, tangential), rational
 * or fisheye, with coefficients of real calibrations. */
static void random_lens(tu_rng *r, int model, epr_lens *L)
{
    double c[8] = {0};
    int n = 5;
    if (model == EPR_LENS_FISHEYE) {
        c[0] = tu_uniform(r, -0.05, 0.1); c[1] = tu_uniform(r, -0.02, 0.02);
        c[2] = tu_uniform(r, -0.01, 0.01); c[3] = tu_uniform(r, -0.004, 0.004);
        n = 4;
    } else {
        c[0] = tu_uniform(r, -0.4, 0.25); c[1] = tu_uniform(r, -0.1, 0.15);
        c[2] = tu_uniform(r, -0.003, 0.003); c[3] = tu_uniform(r, -0.003, 0.003);
        c[4] = tu_uniform(r, -0.03, 0.03);
        if (model == EPR_LENS_RATIONAL) {
            c[5] = tu_uniform(r, -0.2, 0.2); c[6] = tu_uniform(r, -0.05, 0.05); c[7] = tu_uniform(r, -0.02, 0.02);
            n = 8;
        }
    }
    assert_int_equal(epr_lens_init((epr_lens_model)model, c, n, L), EPR_OK);
}

static void random_lens_case(tu_rng *r, int model, int w, int h, lens_case *lc)
{
    double fs = tu_uniform(r, 0.6, 1.2) * w, fn = fs * tu_uniform(r, 0.8, 1.05);
    cam(fs, tu_uniform(r, 0.98, 1.02), (w - 1) / 2.0 + tu_uniform(r, -5, 5), (h - 1) / 2.0 + tu_uniform(r, -5, 5), &lc->Ks);
    cam(fn, 1.0, (w - 1) / 2.0, (h - 1) / 2.0, &lc->Kn);
    tu_random_rotation(r, 10.0 * 3.14159265358979323846 / 180.0, &lc->R);
    random_lens(r, model, &lc->lens);
}

/* Reference: the source position of output (u, v) through the lens
 * module's checked API (not the remap's code), in double. */
static int lens_ref(const lens_case *lc, double u, double v, double *x, double *y)
{
    const double *K = lc->Kn.m, *R = lc->R.m;
    double yn = (v - K[5]) / K[4], xn = (u - K[2] - K[1] * yn) / K[0];
    epr_vec3 ray;
    ray.v[0] = R[0] * xn + R[3] * yn + R[6];
    ray.v[1] = R[1] * xn + R[4] * yn + R[7];
    ray.v[2] = R[2] * xn + R[5] * yn + R[8];
    return epr_lens_project(&lc->lens, &lc->Ks, &ray, x, y) == EPR_OK;
}

static epr_status make_lens_plan(const lens_case *lc, const epr_remap_params *p, planbuf *pb)
{
    size_t n;
    epr_status s = epr_remap_plan_size(p, &n);
    if (s != EPR_OK) return s;
    pb->mem = malloc(n + 1);
    assert_non_null(pb->mem);
    return epr_remap_plan_init_lens(&lc->Kn, &lc->R, &lc->Ks, &lc->lens, p, (unsigned char *)pb->mem + 1, n, &pb->plan);
}

/* The stepped 16.16 positions of lens plans stay within max_error_px of the
 * double reference for every pixel of every row (positions within the
 * source's safe margin), over seeded random lenses of the three models,
 * rotations up to 10 deg, focal lengths and sizes, at the default bound and
 * at random bounds in [1/512, 1/16]. */
static void test_lens_stepping_error_bound(void **state)
{
    tu_rng r;
    int trial, plans = 0, folds = 0;
    double worst_ratio = 0.0, worst = 0.0;
    long evals = 0, pixels = 0;
    (void)state;
    tu_seed(&r, 611);
    for (trial = 0; trial < 60; trial++) {
        int model = 1 + trial % 3, w = 64 + (int)(tu_next(&r) % 400), h = 48 + (int)(tu_next(&r) % 300);
        lens_case lc;
        epr_remap_params p;
        planbuf pb;
        epr_remap_info info;
        int32_t *x16 = malloc(sizeof(int32_t) * (size_t)w), *y16 = malloc(sizeof(int32_t) * (size_t)w);
        double bound;
        int u, v, lo, hi;
        epr_status s;
        random_lens_case(&r, model, w, h, &lc);
        epr_remap_params_default(&p, w, h, w, h, EPR_REMAP_PIX_GRAY8);
        p.border = trial & 1 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        if (trial % 4 == 3) p.max_error_px = tu_uniform(&r, 1.0 / 512.0, 1.0 / 16.0);
        bound = p.max_error_px;
        s = make_lens_plan(&lc, &p, &pb);
        if (s == EPR_ERR_LENS_FOLD) { folds++; free(pb.mem); free(x16); free(y16); continue; }
        assert_int_equal(s, EPR_OK);
        plans++;
        assert_int_equal(epr_remap_plan_info(pb.plan, &info), EPR_OK);
        assert_false(info.int_spans);
        for (v = 0; v < h; v++) {
            assert_int_equal(coords_s(pb.plan, v, x16, y16, &lo, &hi), EPR_OK);
            for (u = lo; u <= hi; u++) {
                double x, y, e;
                assert_true(lens_ref(&lc, u, v, &x, &y));
                if (fabs(x) > EPR_REMAP_SAFE_MARGIN - 8 || fabs(y) > EPR_REMAP_SAFE_MARGIN - 8) continue;
                e = fmax(fabs(x16[u] / 65536.0 - x), fabs(y16[u] / 65536.0 - y));
                if (e > worst) worst = e;
                if (e / bound > worst_ratio) worst_ratio = e / bound;
                pixels++;
                if (e > bound) fail_msg("trial %d model %d (%d,%d): error %.6f > %.6f px", trial, model, u, v, e, bound);
            }
        }
        evals += info.max_span;
        plan_free(&pb);
        free(x16); free(y16);
    }
    printf("# lens plans: %d built, %d refused (fold), %ld pixels, worst error %.6f px, worst error/bound %.3f\n",
           plans, folds, pixels, worst, worst_ratio);
    assert_true(plans >= 45);
    (void)evals;
}

/* Lens plans through every driver: frame = pull = push with the planned
 * ring fed one row at a time, and the pushed output equal, pixel for pixel,
 * to the exact integer bilinear at the plan's own positions (so the push
 * driver never read a row the plan did not hold: a stale slot would show);
 * one slot fewer misses. Barrel distortion bows the rows: the ring is
 * compared with the same camera without distortion. Also NV12 and YUYV. */
static void test_lens_drivers_and_ring(void **state)
{
    tu_rng r;
    int trial, tight = 0;
    (void)state;
    tu_seed(&r, 612);
    for (trial = 0; trial < 12; trial++) {
        int model = 1 + trial % 3, w = 2 * (40 + (int)(tu_next(&r) % 120)), h = 2 * (30 + (int)(tu_next(&r) % 90));
        epr_remap_pixel_format f = trial < 8 ? (epr_remap_pixel_format)(trial % 2) : trial % 2 ? EPR_REMAP_PIX_NV12 : EPR_REMAP_PIX_YUYV;
        int yuv_f = f == EPR_REMAP_PIX_NV12 || f == EPR_REMAP_PIX_YUYV;
        lens_case lc, flat;
        epr_remap_params p;
        planbuf pb, pf;
        epr_remap_info info, finfo;
        size_t rb = yuv_f ? yuv_row_bytes(f, w) : (size_t)w * (f == EPR_REMAP_PIX_RGB8 ? 3 : 1);
        int rows = yuv_f ? yuv_mem_rows(f, h) : h, v, u, i;
        size_t bytes = (size_t)rows * rb;
        unsigned char *sb = malloc(bytes), *o1 = calloc(1, bytes), *o2 = calloc(1, bytes), *o3 = calloc(1, bytes);
        yuv_pull_ctx pc;
        yuv_io io;
        for (i = 0; i < (int)bytes; i++) sb[i] = (unsigned char)(tu_next(&r) & 255u);
        random_lens_case(&r, model, w, h, &lc);
        if (model == EPR_LENS_BROWN) lc.lens.k[0] = -0.3;   /* strong barrel */
        epr_remap_params_default(&p, w, h, w, h, f);
        p.border = trial & 2 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        p.fill[0] = 7; p.fill[1] = 70; p.fill[2] = 170;
        if (make_lens_plan(&lc, &p, &pb) != EPR_OK) { free(pb.mem); free(sb); free(o1); free(o2); free(o3); continue; }
        assert_int_equal(epr_remap_plan_info(pb.plan, &info), EPR_OK);
        flat = lc;
        assert_int_equal(epr_lens_init(EPR_LENS_NONE, NULL, 0, &flat.lens), EPR_OK);
        assert_int_equal(make_lens_plan(&flat, &p, &pf), EPR_OK);
        assert_int_equal(epr_remap_plan_info(pf.plan, &finfo), EPR_OK);
        printf("# lens plan %d (model %d, fmt %d, %dx%d): ring %d rows (undistorted %d), spans %d..%d, plan %zu bytes\n",
               trial, model, f, w, h, info.ring_rows, finfo.ring_rows, info.min_span, info.max_span, info.plan_bytes);
        assert_int_equal(frame_s(pb.plan, sb, rb, o1, rb), EPR_OK);
        pc.src = sb; pc.ss = rb;
        for (v = yuv_f ? yuv_mem_rows(f, h) - 1 : h - 1; v >= 0; v--)
            assert_int_equal(pull_s(pb.plan, v, yuv_pull_cb, &pc, o2 + (size_t)v * rb), EPR_OK);
        assert_memory_equal(o1, o2, bytes);
        io.src = sb; io.ss = rb; io.sw = w; io.sh = h; io.out = o3; io.ds = rb; io.dw = w; io.dh = h;
        if (yuv_f) {
            assert_int_equal(yuv_push(pb.plan, f, 0, &io, trial & 1), EPR_OK);
        } else {
            img s = {0}, o = {0};
            s.w = o.w = w; s.h = o.h = h; s.bpp = o.bpp = s.C = o.C = (int)(rb / (size_t)w);
            s.stride = o.stride = rb; s.d = sb; o.d = o3;
            assert_int_equal(push_frame(pb.plan, 0, &s, &o, trial & 1), EPR_OK);
            if (f == EPR_REMAP_PIX_GRAY8) {
                int32_t *x16 = malloc(sizeof(int32_t) * (size_t)w), *y16 = malloc(sizeof(int32_t) * (size_t)w);
                for (v = 0; v < h; v++) {
                    int lo, hi;
                    assert_int_equal(coords_s(pb.plan, v, x16, y16, &lo, &hi), EPR_OK);
                    for (u = lo; u <= hi; u++)
                        assert_int_equal(o3[(size_t)v * rb + (size_t)u], quantised_ref(&s, x16[u], y16[u], 0, p.border, p.fill));
                }
                free(x16); free(y16);
            }
            if (info.ring_rows > 1) {
                assert_int_equal(push_frame(pb.plan, info.ring_rows - 1, &s, &o, 0), EPR_ERR_RING_MISS);
                tight++;
            }
        }
        assert_memory_equal(o1, o3, bytes);
        plan_free(&pb); plan_free(&pf);
        free(sb); free(o1); free(o2); free(o3);
    }
    assert_true(tight >= 6);
}

/* Lens plans refused: a radial polynomial that folds back inside the
 * output (LENS_FOLD), rays behind the camera (W_SIGN), and every argument
 * check. */
static void test_lens_refusals(void **state)
{
    lens_case lc;
    epr_remap_params p;
    planbuf pb;
    double barrel[5] = {-0.6, 0.0, 0.0, 0.0, 0.0};
    epr_mat3 bad;
    epr_lens junk;
    static unsigned char buf[1 << 16];
    epr_remap_plan *plan;
    (void)state;
    cam(300, 1, 159.5, 119.5, &lc.Kn);
    cam(300, 1, 159.5, 119.5, &lc.Ks);
    memset(&lc.R, 0, sizeof lc.R);
    lc.R.m[0] = lc.R.m[4] = lc.R.m[8] = 1.0;
    assert_int_equal(epr_lens_init(EPR_LENS_BROWN, barrel, 5, &lc.lens), EPR_OK);
    epr_remap_params_default(&p, 320, 240, 320, 240, EPR_REMAP_PIX_GRAY8);
    /* the output corner's ray has r = 0.67 > the fold radius 1/sqrt(3 * 0.6) = 0.75? no: wider output */
    cam(120, 1, 159.5, 119.5, &lc.Kn);   /* r at the corner 1.66: folded */
    assert_int_equal(make_lens_plan(&lc, &p, &pb), EPR_ERR_LENS_FOLD);
    free(pb.mem);
    cam(300, 1, 159.5, 119.5, &lc.Kn);
    assert_int_equal(make_lens_plan(&lc, &p, &pb), EPR_OK);
    plan_free(&pb);
    /* turned 95 deg: part of the output looks backwards */
    {
        epr_vec3 ax = {{0, 1, 0}};
        epr_lens none;
        lens_case l2 = lc;
        assert_int_equal(epr_lens_init(EPR_LENS_NONE, NULL, 0, &none), EPR_OK);
        l2.lens = none;
        assert_int_equal(epr_rotation_rodrigues(&ax, 95.0 * 3.14159265358979323846 / 180.0, &l2.R), EPR_OK);
        assert_int_equal(make_lens_plan(&l2, &p, &pb), EPR_ERR_W_SIGN);
        free(pb.mem);
    }
    assert_int_equal(epr_remap_plan_init_lens(NULL, &lc.R, &lc.Ks, &lc.lens, &p, buf, sizeof buf, &plan), EPR_ERR_NULL);
    assert_int_equal(epr_remap_plan_init_lens(&lc.Kn, &lc.R, &lc.Ks, NULL, &p, buf, sizeof buf, &plan), EPR_ERR_NULL);
    assert_int_equal(epr_remap_plan_init_lens(&lc.Kn, &lc.R, &lc.Ks, &lc.lens, &p, buf, 100, &plan), EPR_ERR_WORKSPACE);
    bad = lc.Kn; bad.m[3] = 0.5;
    assert_int_equal(epr_remap_plan_init_lens(&bad, &lc.R, &lc.Ks, &lc.lens, &p, buf, sizeof buf, &plan), EPR_ERR_ARG);
    bad = lc.Ks; bad.m[4] = -1.0;
    assert_int_equal(epr_remap_plan_init_lens(&lc.Kn, &lc.R, &bad, &lc.lens, &p, buf, sizeof buf, &plan), EPR_ERR_ARG);
    bad = lc.Kn; bad.m[2] = NAN;
    assert_int_equal(epr_remap_plan_init_lens(&bad, &lc.R, &lc.Ks, &lc.lens, &p, buf, sizeof buf, &plan), EPR_ERR_NOT_FINITE);
    bad = lc.R; bad.m[0] = 1.1;
    assert_int_equal(epr_remap_plan_init_lens(&lc.Kn, &bad, &lc.Ks, &lc.lens, &p, buf, sizeof buf, &plan), EPR_ERR_NOT_ROTATION);
    junk = lc.lens; junk.r_valid = 0.0;
    assert_int_equal(epr_remap_plan_init_lens(&lc.Kn, &lc.R, &lc.Ks, &junk, &p, buf, sizeof buf, &plan), EPR_ERR_ARG);
    p.format = (epr_remap_pixel_format)9;
    assert_int_equal(epr_remap_plan_init_lens(&lc.Kn, &lc.R, &lc.Ks, &lc.lens, &p, buf, sizeof buf, &plan), EPR_ERR_ARG);
}

/* The image of a lens plan against a double bilinear at the exact
 * positions (smooth image): within 1 grey level. */
static void test_lens_vs_double(void **state)
{
    tu_rng r;
    int trial;
    unsigned worst = 0;
    (void)state;
    tu_seed(&r, 613);
    for (trial = 0; trial < 6; trial++) {
        int model = 1 + trial % 3, w = 160 + (int)(tu_next(&r) % 200), h = 120 + (int)(tu_next(&r) % 150), u, v;
        lens_case lc;
        epr_remap_params p;
        planbuf pb;
        img src = img_new(w, h, EPR_REMAP_PIX_GRAY8, 0), out;
        fill_smooth(&src, &r);
        random_lens_case(&r, model, w, h, &lc);
        epr_remap_params_default(&p, w, h, w, h, EPR_REMAP_PIX_GRAY8);
        p.fill[0] = 128;
        if (make_lens_plan(&lc, &p, &pb) != EPR_OK) { free(pb.mem); free(src.d); continue; }
        out = warp_frame(pb.plan, &p, &src, 0);
        for (v = 0; v < h; v++)
            for (u = 0; u < w; u++) {
                double x, y, ref;
                unsigned d;
                assert_true(lens_ref(&lc, u, v, &x, &y));
                ref = double_ref(&src, x, y, 0, p.border, p.fill);
                d = (unsigned)labs((long)get_px(&out, u, v, 0) - (long)floor(ref + 0.5));
                if (d > worst) worst = d;
                if (d > 1) fail_msg("lens trial %d (%d,%d): %u vs %.3f", trial, u, v, get_px(&out, u, v, 0), ref);
            }
        plan_free(&pb);
        free(src.d); free(out.d);
    }
    printf("# lens plans vs double bilinear (smooth): max diff %u (bound 1)\n", worst);
}

/* The lens sampler (the quadratic stepped per pixel, SIMD kernels on its
 * coordinate lists) against the plan's own positions (row_coords: the
 * generator's one-pixel spans): every pixel of every plain format, both
 * borders, every kernel this CPU runs, equal to the exact integer bilinear
 * there; fill outside the row's columns. */
static void test_lens_sampler_exact(void **state)
{
    tu_rng r;
    int trial, k, checked = 0;
    (void)state;
    tu_seed(&r, 614);
    for (trial = 0; trial < 16; trial++) {
        int model = 1 + trial % 3, w = 20 + (int)(tu_next(&r) % 300), h = 16 + (int)(tu_next(&r) % 120), u, v, c;
        epr_remap_pixel_format f = (epr_remap_pixel_format)(trial % 4);
        lens_case lc;
        epr_remap_params p;
        planbuf pb;
        img src = img_new(w, h, f, 2), out;
        int32_t *x16 = malloc(sizeof(int32_t) * (size_t)w), *y16 = malloc(sizeof(int32_t) * (size_t)w);
        fill_random(&src, &r);
        random_lens_case(&r, model, w, h, &lc);
        if (trial % 5 == 1) lc.lens.k[0] = -0.3;   /* strong barrel: curved rows, fill at the corners */
        epr_remap_params_default(&p, w, h, w, h, f);
        p.border = trial & 4 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        p.fill[0] = 7; p.fill[1] = 77; p.fill[2] = 177; p.fill[3] = 250;
        if (make_lens_plan(&lc, &p, &pb) != EPR_OK) { free(pb.mem); free(src.d); free(x16); free(y16); continue; }
        for (k = 0; k < EPR_RM_KERNEL_COUNT; k++) {
            if (!epr_rm_kernel_available(k)) continue;
            assert_int_equal(epr_rm_plan_set_kernel(pb.plan, k), EPR_OK);
            out = warp_frame(pb.plan, &p, &src, 4);
            for (v = 0; v < h; v++) {
                int lo, hi;
                assert_int_equal(coords_s(pb.plan, v, x16, y16, &lo, &hi), EPR_OK);
                for (u = 0; u < w; u++)
                    for (c = 0; c < src.C; c++) {
                        unsigned want = u >= lo && u <= hi ? quantised_ref(&src, x16[u], y16[u], c, p.border, p.fill)
                                                           : p.fill[c];
                        if (get_px(&out, u, v, c) != want)
                            fail_msg("lens kernel %d trial %d fmt %d (%d,%d,%d): %u, want %u", k, trial, (int)f, u, v,
                                     c, get_px(&out, u, v, c), want);
                    }
            }
            checked++;
            free(out.d);
        }
        plan_free(&pb);
        free(src.d); free(x16); free(y16);
    }
    assert_true(checked >= 12);
}

/* Wide lens plans (sources to the 8192 px limit), where the single
 * precision knots' rounding (about 1e-3 px at x = 8000) is a large share of
 * the bound: every pixel still within it of the double reference (the
 * knots' measured error is in the row's bound, else double knots). */
static void test_lens_float_knots_bound(void **state)
{
    static const int widths[] = {8192, 6000, 8192, 4096};
    tu_rng r;
    int trial, plans = 0;
    long pixels = 0;
    double worst_ratio = 0.0;
    (void)state;
    tu_seed(&r, 615);
    for (trial = 0; trial < 4; trial++) {
        int model = 1 + trial % 2, w = widths[trial], h = 40, u, v, lo, hi;
        lens_case lc;
        epr_remap_params p;
        planbuf pb;
        int32_t *x16 = malloc(sizeof(int32_t) * (size_t)w), *y16 = malloc(sizeof(int32_t) * (size_t)w);
        random_lens_case(&r, model, w, h, &lc);
        memset(lc.R.m, 0, sizeof lc.R.m);   /* no turn: the band stays on the source */
        lc.R.m[0] = lc.R.m[4] = lc.R.m[8] = 1.0;
        epr_remap_params_default(&p, w, h, w, h, EPR_REMAP_PIX_GRAY8);
        p.max_error_px = trial & 1 ? 1.0 / 256.0 : 1.0 / 512.0;
        if (make_lens_plan(&lc, &p, &pb) != EPR_OK) { free(pb.mem); free(x16); free(y16); continue; }
        plans++;
        for (v = 0; v < h; v++) {
            assert_int_equal(coords_s(pb.plan, v, x16, y16, &lo, &hi), EPR_OK);
            for (u = lo; u <= hi; u++) {
                double x, y, e;
                assert_true(lens_ref(&lc, u, v, &x, &y));
                if (x < 8 - EPR_REMAP_SAFE_MARGIN || x > w + EPR_REMAP_SAFE_MARGIN - 8 ||
                    y < 8 - EPR_REMAP_SAFE_MARGIN || y > h + EPR_REMAP_SAFE_MARGIN - 8)
                    continue;
                e = fmax(fabs(x16[u] / 65536.0 - x), fabs(y16[u] / 65536.0 - y));
                pixels++;
                if (e / p.max_error_px > worst_ratio) worst_ratio = e / p.max_error_px;
                if (e > p.max_error_px) fail_msg("wide trial %d (%d,%d): error %.6f > %.6f px", trial, u, v, e, p.max_error_px);
            }
        }
        plan_free(&pb);
        free(x16); free(y16);
    }
    printf("# wide lens plans: %d built, %ld pixels, worst error/bound %.3f\n", plans, pixels, worst_ratio);
    assert_true(plans >= 3);
}

/* Sizes at the accepted limits fit a 32-bit size_t (README, "Sizes on
 * 32-bit targets"): the largest RGBA8 plan (8192^2 source, 16384^2 output)
 * and its largest ring (one slot per source row, 8192 * 8192 * 4 = 2^28 bytes
 * of rows) stay below 2^32; one more is refused. A stride whose last row
 * offset wraps size_t is refused, not wrapped. */
static void test_sizes_fit_32bit(void **state)
{
    const uint64_t rows_bytes = (uint64_t)EPR_REMAP_MAX_SRC_DIM * EPR_REMAP_MAX_SRC_DIM * 4u;
    epr_mat3 S = {{2, 0, 0, 0, 2, 0, 0, 0, 1}};
    epr_remap_params p;
    planbuf pb;
    size_t n, n1;
    unsigned char px[64];
    (void)state;
    assert_int_equal(epr_remap_params_default(&p, EPR_REMAP_MAX_SRC_DIM, EPR_REMAP_MAX_SRC_DIM,
                                              EPR_REMAP_MAX_DST_DIM, EPR_REMAP_MAX_DST_DIM,
                                              EPR_REMAP_PIX_RGBA8), EPR_OK);
    assert_int_equal(make_plan(&S, &p, &pb), EPR_OK);
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_OK);
    print_message("# largest plan: %zu bytes\n", n);
    assert_true((uint64_t)n < ((uint64_t)1 << 20));   /* row table: 16384 entries */
    assert_int_equal(epr_remap_ring_size(pb.plan, EPR_REMAP_MAX_SRC_DIM, &n), EPR_OK);
    assert_int_equal(epr_remap_ring_size(pb.plan, 1, &n1), EPR_OK);
    /* 8191 more slots of 32 768 bytes, and their tags: 8192 * 4 bytes
     * against one tag's 16 (regions are 16-byte aligned) */
    assert_true((uint64_t)(n - n1) == (uint64_t)(EPR_REMAP_MAX_SRC_DIM - 1) * 32768u + 32768u - 16u);
    print_message("# largest ring: %zu bytes\n", n);
    assert_true((uint64_t)n < rows_bytes + ((uint64_t)1 << 20));
    assert_true((uint64_t)n < ((uint64_t)1 << 32));
    assert_int_equal(epr_remap_ring_size(pb.plan, EPR_REMAP_MAX_SRC_DIM + 1, &n), EPR_ERR_SIZE);
    assert_int_equal(epr_remap_scratch_size(pb.plan, &n), EPR_OK);
    assert_true((uint64_t)n < ((uint64_t)1 << 20));
    /* (8191 rows) * stride past SIZE_MAX: no such buffer */
    assert_int_equal(frame_s(pb.plan, px, SIZE_MAX / (EPR_REMAP_MAX_SRC_DIM - 1) + 1, px, 65536),
                     EPR_ERR_SIZE);
    assert_int_equal(frame_s(pb.plan, px, 32768, px, SIZE_MAX / (EPR_REMAP_MAX_DST_DIM - 1) + 1),
                     EPR_ERR_SIZE);
    plan_free(&pb);
    p.src_width = EPR_REMAP_MAX_SRC_DIM + 1;
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
    p.src_width = EPR_REMAP_MAX_SRC_DIM;
    p.dst_height = EPR_REMAP_MAX_DST_DIM + 1;
    assert_int_equal(epr_remap_plan_size(&p, &n), EPR_ERR_SIZE);
}

static void test_kat(void **state)
{
    (void)state;
    assert_int_equal(kat_remap_in_unit_test(stderr), 0);
}

/* ---- plan set-up: the row table's float path (hom_rows.c) ---- */

#include "../src/remap/remap_internal.h"   /* internal: epr_rm_build_rows */

typedef struct rows_figs { int ring, window, first, lag, mins, maxs; } rows_figs;

static rows_figs figs_of(const epr_remap_plan *pl)
{
    rows_figs f;
    f.ring = pl->ring_rows; f.window = pl->window_rows; f.first = pl->first_output_after;
    f.lag = pl->max_row_lag; f.mins = pl->min_span; f.maxs = pl->max_span;
    return f;
}

/* The plan's row table (built with the float path) equals the double
 * path's byte for byte, figures included; counts the float path's rows. */
static void rows_same_as_double(epr_remap_plan *pl, long *nfast, long *nrows)
{
    const double err = pl->p.max_error_px == 0.0 ? DEFAULT_MAX_ERROR_PX : pl->p.max_error_px;
    const size_t n = (size_t)pl->p.dst_height * sizeof(row_info);
    row_info *saved = malloc(n);
    rows_figs f0 = figs_of(pl), f1;
    int nf;
    assert_non_null(saved);
    memcpy(saved, pl->rows, n);
    (void)epr_rm_build_rows(pl, err, 0);
    f1 = figs_of(pl);
    assert_memory_equal(saved, pl->rows, n);
    assert_memory_equal(&f0, &f1, sizeof f0);
    nf = epr_rm_build_rows(pl, err, 1);
    assert_memory_equal(saved, pl->rows, n);
    assert_true(nf >= 0 && nf <= pl->p.dst_height);
    *nfast += nf;
    *nrows += pl->p.dst_height;
    free(saved);
}

/* Case k of the random set: turns (small and large), zoom and turn,
 * mirrors, strong perspective, translations by near-boundary fractions
 * (rows and columns whose bounds sit just at an integer), a quarter turn. */
static void rows_case(tu_rng *r, int k, int w, int h, epr_mat3 *H)
{
    const int kind = k % 7;
    if (kind == 0) random_rot_homography(r, 3.0, w, h, H);
    else if (kind <= 4) kernel_homography(r, kind - 1, w, h, H);
    else if (kind == 5) {
        const double tx = (double)(int)tu_uniform(r, -9, 9) + (double)(int)tu_uniform(r, -3, 4) / 1024.0;
        const double ty = (double)(int)tu_uniform(r, -9, 9) + (double)(int)tu_uniform(r, -3, 4) / 1024.0;
        epr_mat3 T = {{1, 0, tx, 0, 1, ty, 0, 0, 1}};
        if (tu_next(r) & 1) T.m[6] = tu_uniform(r, -1e-9, 1e-9);   /* (near-)affine: tiny w slope */
        *H = T;
    } else {
        epr_mat3 Q = {{0, -1, h - 1, 1, 0, 0, 0, 0, 1}};
        if (tu_next(r) & 1) random_rot_homography(r, 30.0, w, h, H);
        else *H = Q;
    }
}

static void test_plan_rows_float_path(void **state)
{
    static const epr_remap_pixel_format fmts[] = {EPR_REMAP_PIX_GRAY8, EPR_REMAP_PIX_RGB8,
                                                  EPR_REMAP_PIX_NV12, EPR_REMAP_PIX_YUYV};
    static const double errs[] = {0.0, 1.0 / 512.0, 1.0 / 64.0, 1.0};
    tu_rng r;
    long nfast = 0, nrows = 0, tfast = 0, trows = 0;
    int k, built = 0;
    (void)state;
    tu_seed(&r, 0x706c616e2d726f77u);
    for (k = 0; k < 1400; k++) {
        const int sw = 2 * (int)tu_uniform(&r, 8, 200), sh = 2 * (int)tu_uniform(&r, 8, 160);
        const int dw = 2 * (int)tu_uniform(&r, 1, 200), dh = 2 * (int)tu_uniform(&r, 1, 160);
        epr_remap_params p;
        epr_mat3 H;
        planbuf pb;
        int i;
        rows_case(&r, k, sw, sh, &H);
        epr_remap_params_default(&p, sw, sh, dw, dh, fmts[(k / 7) % 4]);
        p.border = (k / 28) % 2 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        p.max_error_px = errs[(k / 56) % 4];
        if (make_plan(&H, &p, &pb) != EPR_OK) { plan_free(&pb); continue; }
        built++;
        if (is_yuv_fmt(p.format))
            for (i = 0; i < 2; i++) rows_same_as_double((epr_remap_plan *)pb.plan->sub[i], &nfast, &nrows);
        else if (k % 7 == 0 && p.max_error_px == 0.0) rows_same_as_double(pb.plan, &tfast, &trows);
        else rows_same_as_double(pb.plan, &nfast, &nrows);
        plan_free(&pb);
    }
    print_message("# %d plans; float path: %ld of %ld rows (small turns, default error bound: %ld of %ld)\n", built, nfast + tfast,
                  nrows + trows, tfast, trows);
    assert_true(built > 1000);
    /* coarse bounds on curved maps: stepped positions far from the exact
     * ones, so a row margin short of the bound shows */
    for (k = 0; k < 1500; k++) {
        const int sw = 2 * (int)tu_uniform(&r, 16, 120), sh = 2 * (int)tu_uniform(&r, 16, 120);
        epr_remap_params p;
        epr_mat3 H;
        planbuf pb;
        kernel_homography(&r, 3, sw, sh, &H);
        H.m[6] *= 2.0;
        H.m[7] *= 2.0;
        epr_remap_params_default(&p, sw, sh, sw, sh, EPR_REMAP_PIX_GRAY8);
        p.border = k % 2 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        p.max_error_px = tu_uniform(&r, 0.05, 0.2);
        if (make_plan(&H, &p, &pb) == EPR_OK) rows_same_as_double(pb.plan, &nfast, &nrows);
        plan_free(&pb);
    }
    /* nearly flat rows (y slope 1e-6..1e-4 px/px) just above a row boundary,
     * long spans (coarse bounds): interior pixels' rounded steps dip below
     * the row ends' positions */
    for (k = 0; k < 1500; k++) {
        const int sw = 2 * (int)tu_uniform(&r, 100, 200), sh = 2 * (int)tu_uniform(&r, 4, 40);
        const double e = tu_uniform(&r, 1e-6, 1e-4) * (k & 1 ? 1.0 : -1.0);
        const double ty = (double)(int)tu_uniform(&r, -3, 3) - 1.0 / 512.0 + tu_uniform(&r, -0.002, 0.002);
        epr_mat3 H = {{1, 0, tu_uniform(&r, -2, 2), e, 1, ty, tu_uniform(&r, -1e-7, 1e-7), 0, 1}};
        epr_remap_params p;
        planbuf pb;
        epr_remap_params_default(&p, sw, sh, sw, sh, EPR_REMAP_PIX_GRAY8);
        p.border = k % 4 < 2 ? EPR_REMAP_BORDER_REPLICATE : EPR_REMAP_BORDER_CONSTANT;
        p.max_error_px = k % 3 ? 1.0 : 0.25;
        if (make_plan(&H, &p, &pb) == EPR_OK) rows_same_as_double(pb.plan, &nfast, &nrows);
        plan_free(&pb);
    }
    /* the use case (small turns, default bound) takes the float path nearly
     * everywhere (the rows' margin is the error bound: large bounds fall back more) */
    assert_true(tfast * 100 >= trows * 95);
}

/* Inverses whose numerators, scaled to w <= 1 over the output, leave the
 * double range (H's entries spanning 10^400 between rows; issue 13's
 * fuzz-remap finding): the projection forms 0 inf or inf - inf (NaN),
 * which the clamp sends to the low edge, so the one pixel that maps onto
 * the source (u = v = 0) came out about 4 095 px off in an OK plan.
 * Refused with EPR_ERR_SINGULAR at every scale, also on a one-row output
 * (v = 0 times an infinite coefficient); entries spanning 10^290 are
 * planned, and that pixel is exact (position and sample), every other
 * pixel fill. */
static void test_numerators_beyond_range(void **state)
{
    static const epr_mat3 bad[] = {{{1e-200, 0, 0, 0, 1e-200, 0, 0, 0, 1e200}},
                                   {{1e-200, 0, 0, 0, 1, 0, 0, 0, 1e200}},
                                   {{1e-200, 1e-200, 0, -1e-200, 1e-200, 0, 0, 0, 1e107}}};
    static const epr_mat3 one_row = {{1, 0, 0, 0, 1e-200, 0, 0, 0, 1e200}};
    static const epr_mat3 good = {{1e-145, 0, 0, 0, 1e-145, 0, 0, 0, 1e145}};
    static const double sc[] = {1.0, 1e-100, 1e100};
    epr_remap_params p;
    planbuf pb;
    tu_rng r;
    img src = img_new(64, 48, EPR_REMAP_PIX_GRAY8, 0), out;
    int32_t xs[64], ys[64];
    int i, k, lo, hi;
    (void)state;
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++) {
            epr_mat3 H = bad[i];
            int j;
            for (j = 0; j < 9; j++) H.m[j] *= sc[k];
            epr_remap_params_default(&p, 64, 48, 64, 48, EPR_REMAP_PIX_GRAY8);
            assert_int_equal(make_plan(&H, &p, &pb), EPR_ERR_SINGULAR);
            plan_free(&pb);
        }
    epr_remap_params_default(&p, 64, 48, 64, 1, EPR_REMAP_PIX_GRAY8);
    assert_int_equal(make_plan(&one_row, &p, &pb), EPR_ERR_SINGULAR);
    plan_free(&pb);
    tu_seed(&r, 4343);
    fill_random(&src, &r);
    epr_remap_params_default(&p, 64, 48, 64, 48, EPR_REMAP_PIX_GRAY8);
    p.fill[0] = 9;
    assert_int_equal(make_plan(&good, &p, &pb), EPR_OK);
    assert_int_equal(coords_s(pb.plan, 0, xs, ys, &lo, &hi), EPR_OK);
    assert_int_equal(lo, 0);
    assert_int_equal(xs[0], 0);
    assert_int_equal(ys[0], 0);
    out = warp_frame(pb.plan, &p, &src, 0);
    assert_int_equal(get_px(&out, 0, 0, 0), get_px(&src, 0, 0, 0));
    for (i = 1; i < 64 * 48; i++) assert_int_equal(get_px(&out, i % 64, i / 64, 0), 9);
    plan_free(&pb);
    free(out.d);
    free(src.d);
}

/* One output row of an H whose inverse's v coefficient is about 1e428
 * after the scaling by 1 / max w: it overflowed to inf, and inf 0 made
 * every position NaN, clamped to the box corner, in an OK plan (a fuzz
 * finding). Such an H is refused as singular, like those whose numerators
 * leave the range (test_numerators_beyond_range). */
static void test_one_row_huge_v_coefficient(void **state)
{
    static const epr_mat3 H = {{5.0940212454828282e-287, -1.1078922079907297e+273, 2.7693141420217832e-194,
                                8.1367449980384632e-118, 2.7693141420217832e-194, 2.3866768792112037e-117,
                                -8.9397967206276336e+306, 1.0290798610824863e+183, 0}};
    epr_remap_params p;
    planbuf pb;
    (void)state;
    epr_remap_params_default(&p, 2, 1, 18, 1, EPR_REMAP_PIX_GRAY8);
    p.border = EPR_REMAP_BORDER_REPLICATE;
    p.max_error_px = 1.0;
    assert_int_equal(make_plan(&H, &p, &pb), EPR_ERR_SINGULAR);
    plan_free(&pb);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stepping_error_bound),
        cmocka_unit_test(test_sampler_exact_on_its_positions),
        cmocka_unit_test(test_vs_double_smooth),
        cmocka_unit_test(test_vs_double_edges),
        cmocka_unit_test(test_vs_double_gray16),
        cmocka_unit_test(test_drivers_identical_and_ring_exact),
        cmocka_unit_test(test_two_streams_on_one_const_plan),
        cmocka_unit_test(test_push_order_and_callback_errors),
        cmocka_unit_test(test_flips_shrink_enlarge),
        cmocka_unit_test(test_horizon),
        cmocka_unit_test(test_far_outside_and_tiny),
        cmocka_unit_test(test_one_row_unbounded_v),
        cmocka_unit_test(test_overflowing_numerators),
        cmocka_unit_test(test_one_row_huge_v_coefficient),
        cmocka_unit_test(test_taps_at_the_row_end),
        cmocka_unit_test(test_simd_kernels_identical),
        cmocka_unit_test(test_simd_kernel_rounding_boundaries),
        cmocka_unit_test(test_validation),
        cmocka_unit_test(test_validation_limits),
        cmocka_unit_test(test_pull_miss),
        cmocka_unit_test(test_ring_fraction_1080p),
        cmocka_unit_test(test_yuv_drivers_and_vs_double),
        cmocka_unit_test(test_yuv_siting),
        cmocka_unit_test(test_yuv_validation),
        cmocka_unit_test(test_lens_stepping_error_bound),
        cmocka_unit_test(test_lens_drivers_and_ring),
        cmocka_unit_test(test_lens_refusals),
        cmocka_unit_test(test_lens_vs_double),
        cmocka_unit_test(test_lens_sampler_exact),
        cmocka_unit_test(test_lens_float_knots_bound),
        cmocka_unit_test(test_sizes_fit_32bit),
        cmocka_unit_test(test_kat),
        cmocka_unit_test(test_plan_rows_float_path),
        cmocka_unit_test(test_numerators_beyond_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
