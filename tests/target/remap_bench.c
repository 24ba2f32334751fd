/* Instructions per output pixel of the remap on Cortex-M4 (qemu mps2-an386).
 *
 * Not a test: run it with tools/bench/m4_instructions.sh, which starts qemu
 * with -icount shift=0. In that mode qemu's virtual clock advances exactly
 * 1 ns per guest instruction, and SysTick (processor clock, 25 MHz on this
 * board) counts that virtual clock: 1 tick = 40 instructions. The ratio is
 * not assumed but calibrated against a loop of known length (2 instructions
 * per iteration), and the cost of an empty measurement (the two SysTick
 * reads) is subtracted from every figure.
 *
 * Per format (gray8, rgb8, rgba8, gray16, nv12, yuyv; gray8_lens and
 * nv12_lens: the distortion plan of bench_lens, epr_remap_plan_init_lens) at WxH (BW x BH, 320x240 unless
 * defined; the build makes 320x240 and 640x480), under the bench
 * homography of `epirect bench` (3 deg about the axis (0.8, 0.6, 0.2)
 * through the optical centre, f = 1.2 w), constant border: instructions of
 * epr_remap_plan_init, of one whole frame (epr_remap_frame) and of one frame
 * pushed row by row through the planned ring (epr_remap_push_row, including
 * the copy of each row into the ring); and, for the split between span
 * generator and sampler, epr_remap_row_coords over all rows (the span
 * generator plus two stores per pixel). Prints one JSON object. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include "epirect/epirect.h"
#include "systick.h"
#include "bench_scene.h"

/* the core this build is for (tools/bench/m4_instructions.sh picks its qemu board) */
#if defined(__ARM_ARCH_ISA_THUMB) && __ARM_ARCH_ISA_THUMB == 1
#define TARGET_NAME "armv6-m (cortex-m0plus build)"
#elif defined(__ARM_FP) && (__ARM_FP & 8)
#define TARGET_NAME "armv7e-m + double FPU (cortex-m7 build)"
#else
#define TARGET_NAME "armv7e-m (cortex-m4 build)"
#endif

#ifndef BW
#define BW 320
#endif
#ifndef BH
#define BH 240
#endif

static uint64_t src64[BW * BH * 4 / 8], dst64[BW * BH * 4 / 8];
static uint64_t plan64[8192], ring64[16384], scratch64[1024];
static int32_t x16[BW], y16[BW];

typedef struct figures { uint64_t plan, frame, push, coords; } figures;

static uint32_t g_empty;        /* ticks of an empty region */
static uint64_t g_num, g_den;   /* instructions per tick = g_num / g_den */

static uint64_t instructions(uint32_t ticks)
{
    uint32_t t = ticks > g_empty ? ticks - g_empty : 0;
    return ((uint64_t)t * g_num + g_den / 2) / g_den;
}

static int bench_format(const epr_mat3 *H, const bench_lens_map *lm, epr_remap_pixel_format fmt, figures *f,
                        epr_remap_info *info)
{
    epr_remap_params p;
    epr_remap_plan *plan;
    epr_remap_ring *ring;
    unsigned char *src = (unsigned char *)src64, *dst = (unsigned char *)dst64;
    size_t need, row;
    uint64_t t0, t1;
    int bpp, y, rows;
    epr_status s;
    bench_sink sk;
    epr_remap_params_default(&p, BW, BH, BW, BH, fmt);
    epr_remap_pixel_size(fmt, &bpp);
    row = (size_t)BW * (size_t)bpp;
    rows = fmt == EPR_REMAP_PIX_NV12 ? BH + BH / 2 : BH;   /* memory rows (NV12: Y, then UV) */
    bench_fill_source(src, BW, rows, bpp);
    if (epr_remap_plan_size(&p, &need) != EPR_OK || need > sizeof plan64) return -1;
    t0 = tick_now();
    if (lm) s = epr_remap_plan_init_lens(&lm->K_new, &lm->R, &lm->K_src, &lm->lens, &p, plan64, sizeof plan64, &plan);
    else s = epr_remap_plan_init(H, &p, plan64, sizeof plan64, &plan);
    t1 = tick_now();
    if (s != EPR_OK) return -1;
    f->plan = instructions(tick_diff(t0, t1));
    epr_remap_plan_info(plan, info);
    t0 = tick_now();
    s = epr_remap_frame(plan, src, row, dst, row, scratch64, sizeof scratch64);
    t1 = tick_now();
    if (s != EPR_OK) return -1;
    f->frame = instructions(tick_diff(t0, t1));
    /* the span generator alone: every row's coordinates, no sampling (plus
     * two stores per pixel into x16, y16) */
    t0 = tick_now();
    for (y = 0, s = EPR_OK; y < rows && s == EPR_OK; y++) {
        int ulo, uhi;
        s = epr_remap_row_coords(plan, y, x16, y16, &ulo, &uhi, scratch64, sizeof scratch64);
    }
    t1 = tick_now();
    if (s != EPR_OK) return -1;
    f->coords = instructions(tick_diff(t0, t1));
    if (epr_remap_ring_size(plan, 0, &need) != EPR_OK || need > sizeof ring64) return -1;
    if (epr_remap_ring_init(plan, 0, ring64, sizeof ring64, &ring) != EPR_OK) return -1;
    sk.dst = dst;
    sk.row_bytes = row;
    t0 = tick_now();
    for (y = 0, s = EPR_OK; y < rows && s == EPR_OK; y++) {
        /* sensor order; NV12: Y 2j, Y 2j+1, UV j */
        int r = fmt != EPR_REMAP_PIX_NV12 ? y : y % 3 < 2 ? 2 * (y / 3) + y % 3 : BH + y / 3;
        s = epr_remap_push_row(ring, r, src + (size_t)r * row, bench_emit, &sk);
    }
    t1 = tick_now();
    if (s != EPR_OK) return -1;
    f->push = instructions(tick_diff(t0, t1));
    return 0;
}

/* a 64-bit count in decimal (unsigned long is 32 bits here) */
static void print_u64(uint64_t x)
{
    if (x >= 1000000000u)
        printf("%lu%09lu", (unsigned long)(x / 1000000000u), (unsigned long)(x % 1000000000u));
    else
        printf("%lu", (unsigned long)x);
}

/* x / n with two decimals, rounded */
static void print_per_px(uint64_t x, uint32_t n)
{
    uint64_t c = (x * 100u + n / 2) / n;
    print_u64(c / 100u);
    printf(".%02lu", (unsigned long)(c % 100u));
}

int main(void)
{
    static const struct { const char *name; epr_remap_pixel_format fmt; int lens; } fmts[] = {
        {"gray8", EPR_REMAP_PIX_GRAY8, 0}, {"rgb8", EPR_REMAP_PIX_RGB8, 0}, {"rgba8", EPR_REMAP_PIX_RGBA8, 0},
        {"gray16", EPR_REMAP_PIX_GRAY16, 0}, {"nv12", EPR_REMAP_PIX_NV12, 0}, {"yuyv", EPR_REMAP_PIX_YUYV, 0},
        {"gray8_lens", EPR_REMAP_PIX_GRAY8, 1}, {"nv12_lens", EPR_REMAP_PIX_NV12, 1}};
    bench_lens_map lm;
    const uint32_t loop_n = 1000000u;
    epr_mat3 H;
    uint32_t cal;
    unsigned i;
    int rc = 0;

    tick_calibrate(loop_n, &g_empty, &cal);
    g_num = 2u * (uint64_t)loop_n;
    g_den = cal ? cal : 1u;

    if (bench_homography(BW, BH, 3.0, &H) != 0 || bench_lens(BW, BH, 3.0, &lm) != 0) {
        printf("{\"error\": \"homography\"}\n");
        return 1;
    }
    printf("{\"target\": \"%s (qemu, -icount shift=0)\", \"size\": [%d, %d],\n", TARGET_NAME, BW, BH);
    printf(" \"calibration\": {\"loop_instructions\": %lu, \"ticks\": %lu, \"empty_ticks\": %lu},\n",
           (unsigned long)g_num, (unsigned long)cal, (unsigned long)g_empty);
    for (i = 0; i < sizeof fmts / sizeof fmts[0]; i++) {
        figures f;
        epr_remap_info info;
        if (bench_format(&H, fmts[i].lens ? &lm : NULL, fmts[i].fmt, &f, &info)) {
            printf(" \"%s\": {\"error\": \"remap failed\"}%s\n", fmts[i].name, i + 1 < sizeof fmts / sizeof fmts[0] ? "," : "");
            rc = 1;
            continue;
        }
        printf(" \"%s\": {\"frame_instructions\": ", fmts[i].name);
        print_u64(f.frame);
        printf(", \"frame_instr_per_px\": ");
        print_per_px(f.frame, BW * BH);
        printf(", \"push_instructions\": ");
        print_u64(f.push);
        printf(", \"push_instr_per_px\": ");
        print_per_px(f.push, BW * BH);
        printf(", \"row_coords_instr_per_px\": ");
        print_per_px(f.coords, BW * BH);
        printf(", \"plan_init_instructions\": ");
        print_u64(f.plan);
        printf(", \"min_span\": %d, \"max_span\": %d, \"ring_rows\": %d, \"ring_bytes\": %lu, \"plan_bytes\": %lu}%s\n",
               info.min_span, info.max_span, info.ring_rows, (unsigned long)info.ring_bytes, (unsigned long)info.plan_bytes,
               i + 1 < sizeof fmts / sizeof fmts[0] ? "," : "");
    }
    printf("}\n");
    return rc;
}
