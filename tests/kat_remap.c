/* Golden CRC32s of small warped frames (<= 64x48: quick under qemu, small
 * static buffers). Every format, both borders, rotation-like, perspective,
 * shrink, enlarge, flip, strong-perspective and far zoom-out homographies
 * (both span generators), one with the tightest stepping bound (literal
 * coefficients, so no libm result can differ between targets). The frame driver and the push driver
 * (ring of the planned height, one row at a time) must both give the
 * golden CRC. Camera formats (NV12, YUYV) and lens plans (Brown, rational,
 * fisheye through epr_remap_plan_init_lens) too. Public API + stdio only;
 * self-contained. */
#include "kat_remap.h"
#include <stdint.h>
#include <string.h>
#include "epirect/remap.h"
#include "epirect/lens.h"

typedef struct kat_remap_case {
    int sw, sh, dw, dh;
    epr_remap_pixel_format fmt;
    epr_remap_border border;
    uint16_t fill[4];
    double H[9];
    uint32_t crc;        /* golden CRC32 (IEEE, reflected) of the packed output */
    int ring_rows;       /* golden planned ring height */
    double max_error_px; /* 0: default */
    int dbl_spans;       /* 1: the plan must take the double span generator */
} kat_remap_case;

static const kat_remap_case kat_remap_cases[] = {
    /* 3 deg rotation about a tilted axis, f = 1.2 w */
    {64, 48, 64, 48, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, {0, 0, 0, 0},
     {0.99938064, -0.04174139, 1.0904376, 0.04195047, 0.99917164, -1.6224453, -2.7e-05, 3.6e-05, 1.0},
     0xee7bfdfcu, 5, 0.0, 0},
    {48, 32, 48, 32, EPR_REMAP_PIX_RGB8, EPR_REMAP_BORDER_REPLICATE, {0, 0, 0, 0},
     {0.98, 0.12, -2.5, -0.1, 1.03, 1.25, 0.0004, -0.0003, 1.0},
     0x8cb66b20u, 8, 0.0, 0},
    {40, 30, 56, 40, EPR_REMAP_PIX_RGBA8, EPR_REMAP_BORDER_CONSTANT, {10, 20, 30, 255},
     {1.3, 0.2, 3.0, -0.15, 1.25, 2.0, 0.002, 0.001, 1.0},
     0xde0656ffu, 9, 0.0, 0},
    {64, 48, 64, 48, EPR_REMAP_PIX_GRAY16, EPR_REMAP_BORDER_CONSTANT, {4097, 0, 0, 0},
     {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -0.006, 0.002, 1.0},
     0x3445e64eu, 15, 0.0, 0},
    /* 4x shrink of a 64x48 frame into 16x12 */
    {64, 48, 16, 12, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_REPLICATE, {0, 0, 0, 0},
     {0.25, 0.0, 0.375, 0.0, 0.25, 0.375, 0.0, 0.0, 1.0},
     0x3082004eu, 2, 0.0, 0},
    /* 4x enlarge of a 16x12 frame, with a quarter-pixel shift */
    {16, 12, 64, 48, EPR_REMAP_PIX_GRAY16, EPR_REMAP_BORDER_REPLICATE, {0, 0, 0, 0},
     {4.0, 0.0, -1.25, 0.0, 4.0, -0.5, 0.0, 0.0, 1.0},
     0x71bf5818u, 2, 0.0, 0},
    /* 180 deg turn (ring = whole frame) */
    {32, 24, 32, 24, EPR_REMAP_PIX_RGB8, EPR_REMAP_BORDER_CONSTANT, {1, 2, 3, 0},
     {-1.0, 0.0, 31.0, 0.0, -1.0, 23.0, 0.0, 0.0, 1.0},
     0x02a4f12du, 24, 0.0, 0},
    /* strong perspective (w falls to ~0.3 across the output): short spans,
     * many exact span ends (on Cortex-M4 those take the integer path) */
    {64, 48, 64, 48, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, {77, 0, 0, 0},
     {1.1, 0.05, -3.0, 0.02, 1.05, 1.5, 0.011, -0.004, 1.0},
     0x978c3a60u, 21, 0.0, 0},
    /* 25 deg turn, 0.7 scale, odd sizes, replicate */
    {61, 37, 53, 41, EPR_REMAP_PIX_RGB8, EPR_REMAP_BORDER_REPLICATE, {0, 0, 0, 0},
     {0.6344, -0.2958, 12.25, 0.2958, 0.6344, -4.5, 0.0007, 0.0011, 1.0},
     0xc2b116c2u, 35, 0.0, 0},
    /* tightest stepping bound (1/512 px) on a perspective 16-bit warp */
    {50, 50, 47, 45, EPR_REMAP_PIX_GRAY16, EPR_REMAP_BORDER_CONSTANT, {100, 0, 0, 0},
     {0.97, -0.08, 2.0, 0.07, 1.02, -1.0, -0.003, 0.005, 1.0},
     0xda927264u, 13, 1.0 / 512.0, 0},
    /* w of the inverse falls > 63x across the output: the double span
     * generator (soft-float on Cortex-M4), single-pixel spans, positions
     * far beyond the source clamped; replicate */
    {64, 48, 64, 48, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_REPLICATE, {0, 0, 0, 0},
     {0.5, 0.05, 0.0, 0.0, 1.0, 0.0, 0.0077, 0.001, 1.0},
     0x633abd79u, 46, 0.0, 1},
    /* 80x zoom-out, replicate: integer span ends beyond the clamp box, spans
     * straddling its edge cut to single pixels */
    {64, 48, 64, 48, EPR_REMAP_PIX_RGB8, EPR_REMAP_BORDER_REPLICATE, {0, 0, 0, 0},
     {0.012, 0.001, 0.2, -0.0005, 0.015, 0.3, 0.0, 0.0, 1.0},
     0xc3d45a85u, 48, 0.0, 0},
    /* camera formats: NV12 (MPEG-2 chroma siting) under the 3 deg turn,
     * constant border with a YUV fill; YUYV under a perspective warp,
     * replicate; NV12 2x shrink (chroma at source rows 2j + 1/4) */
    {64, 48, 64, 48, EPR_REMAP_PIX_NV12, EPR_REMAP_BORDER_CONSTANT, {16, 128, 240, 0},
     {0.99938064, -0.04174139, 1.0904376, 0.04195047, 0.99917164, -1.6224453, -2.7e-05, 3.6e-05, 1.0},
     0x055c904bu, 5, 0.0, 0},
    {48, 32, 48, 32, EPR_REMAP_PIX_YUYV, EPR_REMAP_BORDER_REPLICATE, {0, 0, 0, 0},
     {0.98, 0.12, -2.5, -0.1, 1.03, 1.25, 0.0004, -0.0003, 1.0},
     0x73de907du, 8, 0.0, 0},
    {64, 48, 32, 24, EPR_REMAP_PIX_NV12, EPR_REMAP_BORDER_REPLICATE, {0, 0, 0, 0},
     {0.5, 0.0, 0.25, 0.0, 0.5, 0.25, 0.0, 0.0, 1.0},
     0x8242dfa6u, 2, 0.0, 0},
};

/* Lens plans (epr_remap_plan_init_lens): K_new = [fn 0 cx; 0 fn cy], K_src
 * = [fs 0 cx; 0 fs*ar cy] (cx = (w-1)/2, cy = (h-1)/2), R literal
 * rotations of 3, 5 and 2 deg, coefficients in OpenCV's order. */
typedef struct kat_lens_case {
    int w, h;
    epr_remap_pixel_format fmt;
    epr_remap_border border;
    double fn, fs, ar, R[9];
    int model, ncoef;
    double coef[8];
    uint32_t crc;
    int ring_rows;
} kat_lens_case;

static const kat_lens_case kat_lens_cases[] = {
    /* strong barrel (Brown), constant border */
    {64, 48, EPR_REMAP_PIX_GRAY8, EPR_REMAP_BORDER_CONSTANT, 40.0, 44.0, 1.01,
     {0.9987386868537671, -0.009482864910265499, 0.049306294270676898, 0.010210545571553729, 0.99984233585672089,
      -0.01452749764093501, -0.049160758138419247, 0.015012618081793831, 0.99867804679865968},
     1, 5, {-0.28, 0.07, 0.0012, -0.0008, -0.01, 0, 0, 0}, 0x4f661e75u, 6},
    /* rational model, RGB8, replicate */
    {48, 32, EPR_REMAP_PIX_RGB8, EPR_REMAP_BORDER_REPLICATE, 42.0, 40.0, 1.0,
     {0.99936578301529089, -0.031190560561297365, -0.017180822742421373, 0.032458994530715518, 0.99632154148868735,
      0.079308257071132468, 0.014643954803585069, -0.079815630658899725, 0.99670207167951286},
     2, 8, {0.12, -0.05, -0.001, 0.002, 0.004, 0.1, -0.02, 0.003}, 0x059a32dau, 4},
    /* fisheye, NV12 */
    {64, 48, EPR_REMAP_PIX_NV12, EPR_REMAP_BORDER_CONSTANT, 30.0, 34.0, 1.0,
     {0.99939679930322223, -0.034549678626977366, 0.0035152879323755095, 0.034561623195230394, 0.99939679930322223,
      -0.0033958422498452669, -0.0033958422498452669, 0.0035152879323755095, 0.99998805543174696},
     3, 4, {0.03, -0.01, 0.004, -0.001, 0, 0, 0, 0}, 0x8cd5edecu, 7},
};

#define KAT_REMAP_MAX_BYTES (64 * 48 * 4)

static uint32_t kat_remap_crc32(const unsigned char *p, size_t n)
{
    uint32_t c = 0xffffffffu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

/* Deterministic integer picture: smooth ramps plus a hashed texture and
 * a few hard edges. */
static unsigned kat_remap_pixel(int x, int y, int c, int wide)
{
    uint32_t h = ((uint32_t)x * 73856093u) ^ ((uint32_t)y * 19349663u) ^ ((uint32_t)c * 83492791u);
    uint32_t v;
    h ^= h >> 13; h *= 0x5bd1e995u; h ^= h >> 15;
    v = (uint32_t)(x * 4 + y * 3 + c * 50) + (h & 31u) + ((((x >> 3) ^ (y >> 2)) & 1) ? 60u : 0u);
    v &= 255u;
    return wide ? (v << 8) | (h >> 24) : v;
}

typedef struct kat_remap_sink { unsigned char *out; size_t row_bytes; } kat_remap_sink;

static epr_status kat_remap_emit(void *user, int v, const void *row)
{
    kat_remap_sink *s = (kat_remap_sink *)user;
    memcpy(s->out + (size_t)v * s->row_bytes, row, s->row_bytes);
    return EPR_OK;
}

/* The lens cases: frame CRC and ring height golden, push equal to frame. */
static int kat_remap_lens(FILE *log, unsigned char *src, unsigned char *out, unsigned char *push, uint64_t *plan64,
                          size_t plan_bytes, uint64_t *ring64, size_t ring_bytes, uint64_t *scratch64, size_t scratch_bytes)
{
    int failures = 0;
    size_t i;
    for (i = 0; i < sizeof kat_lens_cases / sizeof kat_lens_cases[0]; i++) {
        const kat_lens_case *k = &kat_lens_cases[i];
        const double cx = (k->w - 1) / 2.0, cy = (k->h - 1) / 2.0;
        epr_mat3 Kn = {{0}}, Ks = {{0}}, R;
        epr_lens lens;
        epr_remap_params p;
        epr_remap_plan *plan;
        epr_remap_ring *ring;
        epr_remap_info info;
        kat_remap_sink sink;
        int bpp, nv12 = k->fmt == EPR_REMAP_PIX_NV12, y;
        int srows = nv12 ? k->h + k->h / 2 : k->h;
        size_t row, x, need;
        uint32_t crc = 0, crc_push = 0;
        epr_status s;
        Kn.m[0] = Kn.m[4] = k->fn; Kn.m[2] = cx; Kn.m[5] = cy; Kn.m[8] = 1.0;
        Ks.m[0] = k->fs; Ks.m[4] = k->fs * k->ar; Ks.m[2] = cx; Ks.m[5] = cy; Ks.m[8] = 1.0;
        memcpy(R.m, k->R, sizeof R.m);
        epr_remap_params_default(&p, k->w, k->h, k->w, k->h, k->fmt);
        p.border = k->border;
        p.fill[0] = 20; p.fill[1] = 120; p.fill[2] = 220;
        epr_remap_pixel_size(k->fmt, &bpp);
        row = (size_t)k->w * (size_t)bpp;
        for (x = 0; x < row * (size_t)srows; x++)
            src[x] = (unsigned char)kat_remap_pixel((int)(x % row), (int)(x / row), 0, 0);
        s = epr_lens_init((epr_lens_model)k->model, k->coef, k->ncoef, &lens);
        if (s == EPR_OK) s = epr_remap_plan_init_lens(&Kn, &R, &Ks, &lens, &p, plan64, plan_bytes, &plan);
        if (s == EPR_OK) s = epr_remap_frame(plan, src, row, out, row, scratch64, scratch_bytes);
        if (s == EPR_OK) {
            crc = kat_remap_crc32(out, row * (size_t)srows);
            epr_remap_plan_info(plan, &info);
            s = epr_remap_ring_size(plan, 0, &need);
            if (s == EPR_OK && need > ring_bytes) s = EPR_ERR_WORKSPACE;
        }
        if (s == EPR_OK) s = epr_remap_ring_init(plan, 0, ring64, ring_bytes, &ring);
        sink.out = push;
        sink.row_bytes = row;
        for (y = 0; y < srows && s == EPR_OK; y++) {
            int r = !nv12 ? y : y % 3 < 2 ? 2 * (y / 3) + y % 3 : k->h + y / 3;
            s = epr_remap_push_row(ring, r, src + (size_t)r * row, kat_remap_emit, &sink);
        }
        if (s == EPR_OK) crc_push = kat_remap_crc32(push, row * (size_t)srows);
        if (s != EPR_OK || crc != k->crc || info.ring_rows != k->ring_rows || crc_push != crc) {
            fprintf(log, "kat_remap lens case %u: status %d crc 0x%08lx push 0x%08lx ring %d, expected 0x%08lx ring %d\n",
                    (unsigned)i, (int)s, (unsigned long)crc, (unsigned long)crc_push, s == EPR_OK ? info.ring_rows : -1,
                    (unsigned long)k->crc, k->ring_rows);
            failures++;
        }
    }
    return failures;
}

int kat_remap(FILE *log)
{
    /* uint64_t-typed storage keeps every buffer 8-byte aligned. */
    static uint64_t src64[KAT_REMAP_MAX_BYTES / 8], out64[KAT_REMAP_MAX_BYTES / 8],
        push64[KAT_REMAP_MAX_BYTES / 8], plan64[2048], ring64[4096], scratch64[512];
    unsigned char *src = (unsigned char *)src64, *out = (unsigned char *)out64,
                  *push = (unsigned char *)push64;
    int failures = 0;
    size_t i;
    for (i = 0; i < sizeof kat_remap_cases / sizeof kat_remap_cases[0]; i++) {
        const kat_remap_case *k = &kat_remap_cases[i];
        epr_remap_params p;
        epr_remap_plan *plan;
        epr_remap_ring *ring;
        epr_remap_info info;
        epr_mat3 H;
        kat_remap_sink sink;
        size_t need, srow, drow;
        int bpp, C, x, y, c, wide = k->fmt == EPR_REMAP_PIX_GRAY16;
        /* NV12 and YUYV frames are rows of bytes in memory numbering (NV12:
         * Y rows, then UV rows; pushed Y 2j, Y 2j+1, UV j) */
        int nv12 = k->fmt == EPR_REMAP_PIX_NV12, yuv = nv12 || k->fmt == EPR_REMAP_PIX_YUYV;
        int srows = nv12 ? k->sh + k->sh / 2 : k->sh, drows = nv12 ? k->dh + k->dh / 2 : k->dh;
        uint32_t crc, crc_push;
        epr_status s;
        memcpy(H.m, k->H, sizeof H.m);
        epr_remap_params_default(&p, k->sw, k->sh, k->dw, k->dh, k->fmt);
        p.border = k->border;
        if (k->max_error_px != 0.0) p.max_error_px = k->max_error_px;
        memcpy(p.fill, k->fill, sizeof p.fill);
        epr_remap_pixel_size(k->fmt, &bpp);
        C = k->fmt == EPR_REMAP_PIX_RGB8 ? 3 : k->fmt == EPR_REMAP_PIX_RGBA8 ? 4 : 1;
        srow = (size_t)k->sw * (size_t)bpp;
        drow = (size_t)k->dw * (size_t)bpp;
        for (y = 0; y < srows && yuv; y++)
            for (x = 0; x < (int)srow; x++) src[(size_t)y * srow + (size_t)x] = (unsigned char)kat_remap_pixel(x, y, 0, 0);
        for (y = 0; y < k->sh && !yuv; y++)
            for (x = 0; x < k->sw; x++)
                for (c = 0; c < C; c++) {
                    unsigned v = kat_remap_pixel(x, y, c, wide);
                    if (wide) ((uint16_t *)(void *)(src + (size_t)y * srow))[x] = (uint16_t)v;
                    else src[(size_t)y * srow + (size_t)x * C + c] = (unsigned char)v;
                }
        s = epr_remap_plan_size(&p, &need);
        if (s != EPR_OK || need > sizeof plan64) {
            fprintf(log, "kat_remap case %u: plan size %d (%lu bytes)\n", (unsigned)i, (int)s, (unsigned long)need);
            failures++;
            continue;
        }
        s = epr_remap_plan_init(&H, &p, plan64, sizeof plan64, &plan);
        if (s == EPR_OK) s = epr_remap_frame(plan, src, srow, out, drow, scratch64, sizeof scratch64);
        if (s != EPR_OK) {
            fprintf(log, "kat_remap case %u: status %d\n", (unsigned)i, (int)s);
            failures++;
            continue;
        }
        crc = kat_remap_crc32(out, drow * (size_t)drows);
        epr_remap_plan_info(plan, &info);
        if (crc != k->crc || info.ring_rows != k->ring_rows || info.int_spans != !k->dbl_spans) {
            fprintf(log, "kat_remap case %u: crc 0x%08lx ring %d int spans %d, expected 0x%08lx ring %d int spans %d\n",
                    (unsigned)i, (unsigned long)crc, info.ring_rows, info.int_spans, (unsigned long)k->crc,
                    k->ring_rows, !k->dbl_spans);
            failures++;
        }
        /* push, one row at a time, through the planned ring */
        memset(push, 0xa5, drow * (size_t)drows);
        sink.out = push;
        sink.row_bytes = drow;
        s = epr_remap_ring_size(plan, 0, &need);
        if (s == EPR_OK && need > sizeof ring64) s = EPR_ERR_WORKSPACE;
        if (s == EPR_OK) s = epr_remap_ring_init(plan, 0, ring64, sizeof ring64, &ring);
        for (y = 0; y < srows && s == EPR_OK; y++) {
            int r = !nv12 ? y : y % 3 < 2 ? 2 * (y / 3) + y % 3 : k->sh + y / 3;
            s = epr_remap_push_row(ring, r, src + (size_t)r * srow, kat_remap_emit, &sink);
        }
        crc_push = kat_remap_crc32(push, drow * (size_t)drows);
        if (s != EPR_OK || crc_push != crc) {
            fprintf(log, "kat_remap case %u: push status %d crc 0x%08lx, frame crc 0x%08lx\n", (unsigned)i,
                    (int)s, (unsigned long)crc_push, (unsigned long)crc);
            failures++;
        }
    }
    failures += kat_remap_lens(log, src, out, push, plan64, sizeof plan64, ring64, sizeof ring64, scratch64,
                               sizeof scratch64);
    return failures;
}
