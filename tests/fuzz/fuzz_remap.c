/* Fuzz target: remap plans on fuzzed homographies, sizes, formats, borders
 * and error bounds, then every driver. Properties (a failure traps):
 *   - a plan built at any buffer alignment in exactly epr_remap_plan_size
 *     bytes; the same output from a plan and scratch built over different
 *     garbage (determinism, no uninitialised reads that matter);
 *   - every output pixel is the documented bilinear sample (1/256 px
 *     positions, 8-bit weights, round-half-up) at the position the span
 *     generator reports (epr_remap_row_coords), fill outside [u_lo, u_hi]
 *     in constant mode;
 *   - that position within max_error_px (+ its 1/65536 px quantum) of the
 *     exact projection wherever the source position is inside the safe
 *     margin;
 *   - frame = pull (rows in a fuzzer-chosen order) = push (rows fed in a
 *     fuzzer-chosen order: out-of-order rows refused with EPR_ERR_ORDER and
 *     without effect; a ring of the plan's size never misses; a smaller one
 *     misses with a status, never stale rows) byte for byte. */
#include "fuzz_util.h"
#include "epirect/remap.h"
#include <stdlib.h>

/* Sources and outputs are kept small so one input runs in milliseconds;
 * one side may still reach the 8192/16384 limits (and one past them). */
#define MAX_PIXELS 65536

typedef struct src_img {
    const unsigned char *data;
    size_t stride;
    int h;
    int calls_bad;   /* the pull callback was asked for a row outside the source */
} src_img;

typedef struct sink {
    const unsigned char *frame;   /* reference output */
    size_t row_bytes;
    int next, bad;
} sink;

static void pick_size(fuzz_bytes *b, int maxdim, int *w, int *h)
{
    if (fb_u8(b) < 232) {
        *w = fb_int(b, 1, 80);
        *h = fb_int(b, 1, 80);
    } else if (fb_u8(b) & 1) {
        *w = fb_int(b, 0, maxdim + 1);
        *h = fb_int(b, 1, *w > 0 ? (MAX_PIXELS / *w > 0 ? MAX_PIXELS / *w : 1) : 4);
    } else {
        *h = fb_int(b, 0, maxdim + 1);
        *w = fb_int(b, 1, *h > 0 ? (MAX_PIXELS / *h > 0 ? MAX_PIXELS / *h : 1) : 4);
    }
}

/* H: raw doubles, a perturbed similarity, or K R K^-1-like perspective;
 * then an overall scale. */
static void pick_h(fuzz_bytes *b, int sw, int sh, epr_mat3 *H)
{
    int i, e, mode = fb_u8(b) % 4;
    double s;
    if (mode == 0) {
        for (i = 0; i < 9; i++) H->m[i] = fb_double(b, -2.0, 2.0);
    } else if (mode == 3) {
        for (i = 0; i < 9; i++) H->m[i] = fb_raw_double(b);
    } else {
        double a = fb_unit(b, -3.2, 3.2), z = fb_unit(b, 0.05, 4.0);
        double ca = cos(a) * z, sa = sin(a) * z;
        H->m[0] = ca + fb_unit(b, -0.3, 0.3); H->m[1] = -sa + fb_unit(b, -0.3, 0.3);
        H->m[3] = sa + fb_unit(b, -0.3, 0.3); H->m[4] = ca + fb_unit(b, -0.3, 0.3);
        H->m[2] = fb_unit(b, -2.0, 2.0) * sw; H->m[5] = fb_unit(b, -2.0, 2.0) * sh;
        H->m[6] = mode == 2 ? fb_unit(b, -4.0, 4.0) / (sw + 1) : 0.0;
        H->m[7] = mode == 2 ? fb_unit(b, -4.0, 4.0) / (sh + 1) : 0.0;
        H->m[8] = 1.0;
    }
    e = fb_int(b, -30, 30);   /* one read per statement: operand order is the compiler's */
    s = pow(10.0, e * (fb_u8(b) < 200 ? 0.0 : 1.0));
    for (i = 0; i < 9; i++) H->m[i] *= s;
}

static void pick_params(fuzz_bytes *b, epr_remap_params *p)
{
    int sw, sh, dw, dh, c, fmt = fb_int(b, 0, 4);
    pick_size(b, EPR_REMAP_MAX_SRC_DIM, &sw, &sh);
    pick_size(b, EPR_REMAP_MAX_DST_DIM, &dw, &dh);
    epr_remap_params_default(p, sw, sh, dw, dh, (epr_remap_pixel_format)(fmt & 3));
    p->border = (epr_remap_border)(fb_u8(b) % 3 == 0 ? EPR_REMAP_BORDER_REPLICATE
                                                        : EPR_REMAP_BORDER_CONSTANT);
    for (c = 0; c < 4; c++) {
        int k = fb_u8(b);
        if (k >= 250) { k = fb_u8(b) << 8; k |= fb_u8(b); }
        p->fill[c] = (uint16_t)k;
    }
    if (fb_u8(b) > 240) p->max_ring_rows = fb_int(b, -1, 40);
    switch (fb_u8(b) % 8) {
    case 0: p->max_error_px = fb_double(b, 1.0 / 512, 1.0); break;
    case 1: p->max_error_px = 1.0; break;
    case 2: p->max_error_px = 1.0 / 512; break;
    default: break;
    }
}

static int bpp_of(const epr_remap_params *p)
{
    int bpp = 0;
    return epr_remap_pixel_size(p->format, &bpp) == EPR_OK ? bpp : 0;
}

/* One source tap (channel c) with the border rule. */
static int64_t tap(const epr_remap_params *p, const unsigned char *src, size_t stride,
                   int bpp, int x, int y, int c)
{
    if (x < 0 || y < 0 || x >= p->src_width || y >= p->src_height) {
        if (p->border == EPR_REMAP_BORDER_CONSTANT) return p->fill[c];
        x = x < 0 ? 0 : (x >= p->src_width ? p->src_width - 1 : x);
        y = y < 0 ? 0 : (y >= p->src_height ? p->src_height - 1 : y);
    }
    if (p->format == EPR_REMAP_PIX_GRAY16) {
        uint16_t v;
        memcpy(&v, src + (size_t)y * stride + (size_t)x * 2, 2);
        return v;
    }
    return src[(size_t)y * stride + (size_t)x * bpp + c];
}

/* Output row v against the reference sampler at the generator's positions,
 * and those positions against the exact projection (long double adjugate). */
static void check_row(const epr_remap_params *p, const long double adj[9], int v,
                      const unsigned char *src, size_t stride, const unsigned char *row,
                      const int32_t *x16, const int32_t *y16, int ulo, int uhi)
{
    int bpp = bpp_of(p), ch = p->format == EPR_REMAP_PIX_GRAY16 ? 1 : bpp, u, c;
    double err = p->max_error_px > 0.0 ? p->max_error_px : 1.0 / 256;
    for (u = 0; u < p->dst_width; u++) {
        const unsigned char *o = row + (size_t)u * bpp;
        for (c = 0; c < ch; c++) {
            int64_t got, want;
            if (p->format == EPR_REMAP_PIX_GRAY16) { uint16_t t; memcpy(&t, o, 2); got = t; }
            else got = o[c];
            if (u < ulo || u > uhi) {
                if (p->border == EPR_REMAP_BORDER_CONSTANT) FUZZ_CHECK(got == p->fill[c]);
                continue;
            } else {
                int64_t qx = ((int64_t)x16[u] + 128) >> 8, qy = ((int64_t)y16[u] + 128) >> 8;
                int ix = (int)(qx >> 8), iy = (int)(qy >> 8);
                int64_t fx = qx & 255, fy = qy & 255;
                int64_t sum = (256 - fx) * (256 - fy) * tap(p, src, stride, bpp, ix, iy, c) +
                              fx * (256 - fy) * tap(p, src, stride, bpp, ix + 1, iy, c) +
                              (256 - fx) * fy * tap(p, src, stride, bpp, ix, iy + 1, c) +
                              fx * fy * tap(p, src, stride, bpp, ix + 1, iy + 1, c);
                want = (sum + 32768) >> 16;
                FUZZ_CHECK(got == want);
            }
        }
        if (u >= ulo && u <= uhi) {
            long double w = adj[6] * u + adj[7] * v + adj[8];
            long double X = (adj[0] * u + adj[1] * v + adj[2]) / w;
            long double Y = (adj[3] * u + adj[4] * v + adj[5]) / w;
            long double m = EPR_REMAP_SAFE_MARGIN - 1;
            if (X > -m && Y > -m && X < p->src_width - 1 + m && Y < p->src_height - 1 + m) {
                long double ex = fabsl((long double)x16[u] / 65536.0L - X);
                long double ey = fabsl((long double)y16[u] / 65536.0L - Y);
                /* 1e-6 px: the plan's double inverse of H against this one */
                FUZZ_CHECK(ex <= err + 1.0 / 65536 + 1e-6 && ey <= err + 1.0 / 65536 + 1e-6);
            }
        }
    }
}

static void adjugate(const epr_mat3 *H, long double a[9])
{
    const double *m = H->m;
    a[0] = (long double)m[4] * m[8] - (long double)m[5] * m[7];
    a[1] = (long double)m[2] * m[7] - (long double)m[1] * m[8];
    a[2] = (long double)m[1] * m[5] - (long double)m[2] * m[4];
    a[3] = (long double)m[5] * m[6] - (long double)m[3] * m[8];
    a[4] = (long double)m[0] * m[8] - (long double)m[2] * m[6];
    a[5] = (long double)m[2] * m[3] - (long double)m[0] * m[5];
    a[6] = (long double)m[3] * m[7] - (long double)m[4] * m[6];
    a[7] = (long double)m[1] * m[6] - (long double)m[0] * m[7];
    a[8] = (long double)m[0] * m[4] - (long double)m[1] * m[3];
}

static const void *pull_src(void *user, int y)
{
    src_img *s = (src_img *)user;
    if (y < 0 || y >= s->h) { s->calls_bad = 1; return NULL; }
    return s->data + (size_t)y * s->stride;
}

static epr_status emit_row(void *user, int v, const void *row)
{
    sink *k = (sink *)user;
    if (v != k->next || memcmp(row, k->frame + (size_t)v * k->row_bytes, k->row_bytes) != 0)
        k->bad = 1;
    k->next++;
    return EPR_OK;
}

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) abort();
    return p;
}

/* Push rows in an order the fuzzer picks: a wrong row is refused, the right
 * one goes in (sometimes through the zero-copy slot). */
static void run_push(fuzz_bytes *b, const epr_remap_plan *plan, const epr_remap_params *p,
                     const epr_remap_info *info, const unsigned char *src, size_t stride,
                     const unsigned char *frame)
{
    int rows = 0, y = 0, k = fb_u8(b), ring_rows = 0;
    size_t need = 0;
    void *buf;
    epr_remap_ring *ring = NULL;
    sink sk;
    epr_status s = EPR_OK;
    if (k > 230) ring_rows = fb_int(b, 1, info->ring_rows > 1 ? info->ring_rows : 1);
    else if (k > 220) ring_rows = fb_int(b, info->ring_rows, p->src_height);
    FUZZ_CHECK(epr_remap_ring_size(plan, ring_rows, &need) == EPR_OK);
    buf = xmalloc(need);
    memset(buf, fb_u8(b), need);
    FUZZ_CHECK(epr_remap_ring_init(plan, ring_rows, buf, need, &ring) == EPR_OK);
    sk.frame = frame; sk.row_bytes = info->dst_row_bytes; sk.next = 0; sk.bad = 0;
    while (y < p->src_height && s == EPR_OK) {
        int c = fb_u8(b);
        if (c >= 224) {
            int wrong = fb_int(b, -1, p->src_height);
            if (wrong != y) {
                epr_status e = epr_remap_push_row(ring, wrong, src, emit_row, &sk);
                FUZZ_CHECK(e == (wrong < 0 || wrong >= p->src_height ? EPR_ERR_SIZE : EPR_ERR_ORDER));
                continue;
            }
        }
        if ((c & 7) == 1 && (ring_rows > 0 || info->ring_rows > 0)) {
            void *slot = NULL;
            FUZZ_CHECK(epr_remap_ring_slot(ring, y, &slot) == EPR_OK && slot != NULL);
            memcpy(slot, src + (size_t)y * stride, info->src_row_bytes);
            s = epr_remap_push_row(ring, y, NULL, emit_row, &sk);
        } else {
            s = epr_remap_push_row(ring, y, src + (size_t)y * stride, emit_row, &sk);
        }
        y++;
    }
    FUZZ_CHECK(!sk.bad);
    if (ring_rows == 0 || ring_rows >= info->ring_rows) {
        FUZZ_CHECK(s == EPR_OK);
        FUZZ_CHECK(epr_remap_ring_rows_emitted(ring, &rows) == EPR_OK && rows == p->dst_height);
        FUZZ_CHECK(sk.next == p->dst_height);
    } else {
        FUZZ_CHECK(s == EPR_OK || s == EPR_ERR_RING_MISS);
    }
    free(buf);
}

/* Output rows pulled in a shuffled order, each equal to the frame's. */
static void run_pull(uint32_t seed, const epr_remap_plan *plan, const epr_remap_params *p,
                     const epr_remap_info *info, src_img *si, const unsigned char *frame,
                     void *scratch, size_t scratch_bytes)
{
    int *order = (int *)xmalloc((size_t)p->dst_height * sizeof *order), i;
    unsigned char *row = (unsigned char *)xmalloc(info->dst_row_bytes);
    for (i = 0; i < p->dst_height; i++) order[i] = i;
    for (i = p->dst_height - 1; i > 0; i--) {
        int j = (int)(fuzz_rng(&seed) % (uint32_t)(i + 1)), t = order[i];
        order[i] = order[j]; order[j] = t;
    }
    for (i = 0; i < p->dst_height && i < 64; i++) {
        int v = order[i];
        FUZZ_CHECK(epr_remap_pull_row(plan, v, pull_src, si, row, scratch, scratch_bytes) == EPR_OK);
        FUZZ_CHECK(memcmp(row, frame + (size_t)v * info->dst_row_bytes, info->dst_row_bytes) == 0);
    }
    FUZZ_CHECK(!si->calls_bad);
    free(row);
    free(order);
}

/* Plan twice over different garbage and at fuzzed alignments. */
static int build_plans(fuzz_bytes *b, const epr_mat3 *H, const epr_remap_params *p,
                       unsigned char *bufs[2], epr_remap_plan *plan[2])
{
    size_t need = 0;
    int i;
    epr_status s = epr_remap_plan_size(p, &need), s2;
    if (s != EPR_OK) return 0;
    for (i = 0; i < 2; i++) {
        size_t off = (size_t)fb_int(b, 0, 15);
        bufs[i] = (unsigned char *)xmalloc(need + off);
        memset(bufs[i], i ? 0xff : 0x00, need + off);
        s2 = epr_remap_plan_init(H, p, bufs[i] + off, need, &plan[i]);
        if (i == 0) s = s2;
        FUZZ_CHECK(s2 == s);
    }
    return s == EPR_OK;
}

static void run(fuzz_bytes *b)
{
    epr_remap_params p;
    epr_mat3 H;
    epr_remap_info info;
    unsigned char *bufs[2] = {NULL, NULL}, *src, *frame[2], *scr[2];
    epr_remap_plan *plan[2];
    src_img si;
    long double adj[9];
    int32_t *x16, *y16;
    size_t stride, sbytes = 0, n, i;
    uint32_t seed;
    int bpp, v, ulo, uhi;
    pick_params(b, &p);
    pick_h(b, p.src_width, p.src_height, &H);
    if (!build_plans(b, &H, &p, bufs, plan)) { free(bufs[0]); free(bufs[1]); return; }
    FUZZ_CHECK(epr_remap_plan_info(plan[0], &info) == EPR_OK);
    FUZZ_CHECK(epr_remap_scratch_size(plan[0], &sbytes) == EPR_OK && sbytes == info.scratch_bytes);
    bpp = bpp_of(&p);
    stride = (size_t)p.src_width * bpp + (size_t)fb_int(b, 0, 3) * 2;
    n = stride * (size_t)p.src_height;
    src = (unsigned char *)xmalloc(n);
    seed = fb_u32(b);
    for (i = 0; i < n; i++) src[i] = (unsigned char)(fuzz_rng(&seed) >> 24);
    for (i = 0; i < 2; i++) {
        frame[i] = (unsigned char *)xmalloc(info.dst_row_bytes * (size_t)p.dst_height);
        scr[i] = (unsigned char *)xmalloc(sbytes);
        memset(scr[i], i ? 0x5a : 0xa5, sbytes);
        FUZZ_CHECK(epr_remap_frame(plan[i], src, stride, frame[i], info.dst_row_bytes,
                                   scr[i], sbytes) == EPR_OK);
    }
    FUZZ_CHECK(memcmp(frame[0], frame[1], info.dst_row_bytes * (size_t)p.dst_height) == 0);
    x16 = (int32_t *)xmalloc((size_t)p.dst_width * sizeof *x16);
    y16 = (int32_t *)xmalloc((size_t)p.dst_width * sizeof *y16);
    adjugate(&H, adj);
    for (v = 0; v < p.dst_height && v < 48; v++) {
        int vv = p.dst_height <= 48 ? v : (int)(fuzz_rng(&seed) % (uint32_t)p.dst_height);
        FUZZ_CHECK(epr_remap_row_coords(plan[0], vv, x16, y16, &ulo, &uhi, scr[0], sbytes) == EPR_OK);
        check_row(&p, adj, vv, src, stride, frame[0] + (size_t)vv * info.dst_row_bytes,
                  x16, y16, ulo, uhi);
    }
    si.data = src; si.stride = stride; si.h = p.src_height; si.calls_bad = 0;
    run_pull(fb_u32(b), plan[1], &p, &info, &si, frame[0], scr[1], sbytes);
    run_push(b, plan[0], &p, &info, src, stride, frame[0]);
    free(x16); free(y16);
    for (i = 0; i < 2; i++) { free(frame[i]); free(scr[i]); free(bufs[i]); }
    free(src);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_bytes b;
    b.p = data;
    b.n = size;
    run(&b);
    return 0;
}
