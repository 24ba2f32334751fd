/* Instructions per pixel of feature detection + description through the
 * row-streaming path (rows pushed one at a time), and of one matching, on
 * Cortex-M4 (qemu mps2-an386 with -icount shift=0; run it
 * with tools/bench/m4_instructions.sh --features, see remap_bench.c for how
 * SysTick is calibrated into instructions). Scene: the seeded texture of
 * tests/kat_features.c at BW x BH and its warp by 10 deg and zoom 1.2,
 * default config (500 features, half octaves). Prints one JSON object. */
#include <stdint.h>
#include <stdio.h>
#include "epirect/epirect.h"
#include "systick.h"
#include "kat_features.h"

#ifndef BW
#define BW 320
#endif
#ifndef BH
#define BH 240
#endif

static uint64_t a64[BW * BH / 8], b64[BW * BH / 8], t64[BW * BH / 8];
static uint64_t work64[(BW * BH * 5 / 4 + 65536) / 8];

/* Detection + description of a frame pushed row by row, as firmware does. */
static epr_status stream_frame(const uint8_t *img, epr_feature *f, size_t *n)
{
    epr_features_stream *st;
    epr_status s = epr_features_stream_init(&st, NULL, BW, BH, work64, sizeof work64);
    int y;
    for (y = 0; y < BH && s == EPR_OK; y++)
        s = epr_features_stream_push_row(st, y, img + (size_t)y * BW);
    return s == EPR_OK ? epr_features_stream_finish(st, f, 500, n) : s;
}
static epr_feature fa[500], fb[500];
static epr_match m[500];

int main(void)
{
    /* cos, sin of 10 deg times 1.2 as literals (no libm in the scene) */
    const double c = 1.2 * 0.984807753012208, s = 1.2 * 0.17364817766693033;
    const double cx = (BW - 1) / 2.0, cy = (BH - 1) / 2.0;
    epr_mat3 H = {{c, -s, cx - c * cx + s * cy, s, c, cy - s * cx - c * cy, 0, 0, 1}};
    const uint32_t loop_n = 1000000u;
    uint64_t t0, t1;
    uint32_t empty, cal, td, tm;
    size_t na = 0, nb = 0, nm = 0, ws = 0, wc = 0;
    double per_tick;
    epr_status st;
    tick_calibrate(loop_n, &empty, &cal);
    per_tick = 2.0 * loop_n / (cal ? cal : 1u);
    kat_features_texture(31u, BW, BH, (uint8_t *)a64, (uint8_t *)t64);
    st = kat_features_warp(&H, (uint8_t *)a64, BW, BH, (uint8_t *)b64, BW, BH, work64, sizeof work64);
    if (st == EPR_OK)
        st = epr_features_stream_workspace_size(NULL, BW, BH, &ws, &wc);
    if (st == EPR_OK)
        st = epr_features_detect_frame(NULL, (uint8_t *)b64, BW, BW, BH, work64, sizeof work64, fb, 500, &nb);
    t0 = tick_now();
    if (st == EPR_OK)
        st = stream_frame((const uint8_t *)a64, fa, &na);
    t1 = tick_now();
    td = tick_diff(t0, t1) - empty;
    t0 = tick_now();
    if (st == EPR_OK)
        st = epr_features_match(fa, na, fb, nb, NULL, m, NULL, 500, &nm);
    t1 = tick_now();
    tm = tick_diff(t0, t1) - empty;
    if (st != EPR_OK) {
        printf("{\"error\": %d}\n", (int)st);
        return 1;
    }
    printf("{\"target\": \"cortex-m4 (qemu mps2-an386, -icount shift=0)\", \"size\": [%d, %d],\n", BW, BH);
    printf(" \"workspace_bytes\": %lu, \"of_which_candidates\": %lu, \"features\": [%lu, %lu], \"matches\": %lu,\n",
           (unsigned long)ws, (unsigned long)wc, (unsigned long)na, (unsigned long)nb, (unsigned long)nm);
    printf(" \"detect_describe_instructions\": %.0f, \"per_pixel\": %.1f,\n", td * per_tick,
           td * per_tick / ((double)BW * BH));
    printf(" \"match_instructions\": %.0f, \"per_feature_pair\": %.1f}\n", tm * per_tick,
           tm * per_tick / ((double)na * (double)nb));
    return 0;
}
