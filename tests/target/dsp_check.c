/* The DSP-extension interior samplers (src/remap/sample_dsp.c) against
 * the portable formula of src/remap/sample.c, pixel by pixel (and no byte
 * written past the span): every
 * (fx, fy) pair with extreme taps (0 and the format's maximum), then random
 * taps, positions and steps, over rows whose table is not in memory order
 * (as in a ring) and with vertical steps, so each pixel's row pair differs. Runs on the target (qemu), where the
 * instructions exist; a build without EPR_REMAP_DSP has nothing to check.
 * Exit status 0 when every pixel matches. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include "remap/sample_dsp.h"

#if EPR_REMAP_DSP
#define W 64                 /* source width (pixels) */
#define R 8                  /* source rows */
#define NMAX 128
static unsigned char rows[R][W * 4];
static const unsigned char *tabv[R];   /* row iy of the source: rows[(3 iy) % R] */
static unsigned char out[NMAX * 4];
static uint32_t rng = 12345u;

static uint32_t next(void)
{
    rng = rng * 1664525u + 1013904223u;
    return rng >> 8;
}

/* sample.c's formula for channel c of C (bytes b per channel) */
static unsigned ref_px(int C, int b, int c, int32_t x, int32_t y)
{
    uint32_t fx = ((uint32_t)x >> 8) & 255u, fy = ((uint32_t)y >> 8) & 255u;
    int ix = x >> 16, iy = y >> 16, k;
    uint32_t t[4], top, bot;
    for (k = 0; k < 4; k++) {
        const unsigned char *p = tabv[iy + (k >> 1)] + (size_t)((ix + (k & 1)) * C + c) * (size_t)b;
        t[k] = b == 2 ? (uint32_t)(p[0] | p[1] << 8) : p[0];
    }
    top = t[0] * (256u - fx) + t[1] * fx;
    bot = t[2] * (256u - fx) + t[3] * fx;
    return (top * (256u - fy) + bot * fy + 32768u) >> 16;
}

/* fmt 0 gray8, 1 rgba8, 2 gray16, 3 rgb8; returns mismatches */
static unsigned run(int fmt, const span *s)
{
    const int C = fmt == 1 ? 4 : fmt == 3 ? 3 : 1, b = fmt == 2 ? 2 : 1;
    unsigned bad = 0;
    int32_t x = s->x - ((int32_t)SAFE << 16), y = s->y - ((int32_t)SAFE << 16);
    int k, c;
    size_t i;
    memset(out, 0xa5, sizeof out);   /* nothing past the span's pixels may change */
    if (fmt == 0) epr_rm_dsp_gray8(s, tabv, out);
    else if (fmt == 1) epr_rm_dsp_rgba8(s, tabv, out);
    else if (fmt == 3) epr_rm_dsp_rgb8(s, tabv, out);
    else epr_rm_dsp_gray16(s, tabv, out);
    for (k = 0; k < s->n; k++, x += s->dx, y += s->dy)
        for (c = 0; c < C; c++) {
            unsigned v = ref_px(C, b, c, x, y);
            size_t o = (size_t)(k * C + c) * (size_t)b;
            unsigned got = b == 2 ? (unsigned)(out[o] | out[o + 1] << 8) : out[o];
            if (got != v) bad++;
        }
    for (i = (size_t)s->n * (size_t)(C * b); i < sizeof out; i++)
        if (out[i] != 0xa5) bad++;
    return bad;
}

static void fill(int mode)
{
    size_t i;
    for (i = 0; i < sizeof rows; i++)
        ((unsigned char *)rows)[i] = (unsigned char)(mode == 0 ? 0 : mode == 1 ? 255 : mode == 2 ? (i & 1 ? 255 : 0) : next());
}

int main(void)
{
    static const char *const names[] = {"gray8", "rgba8", "gray16", "rgb8"};
    unsigned bad = 0, checked = 0;
    int fmt, mode, i, f;
    span s;
    memset(&s, 0, sizeof s);
    for (i = 0; i < R; i++) tabv[i] = rows[(3 * i) % R];
    for (fmt = 0; fmt < 4; fmt++) {
        unsigned before = bad;
        /* every (fx, fy): one span of 256 fx values per fy, taps extreme */
        for (mode = 0; mode < 4; mode++) {
            fill(mode);
            for (f = 0; f < 256; f++)
                for (i = 0; i < 2; i++) {
                    s.n = NMAX;
                    s.x = ((SAFE + 3) << 16) + (i * NMAX << 8);
                    s.dx = 256;
                    s.y = (SAFE << 16) + (f << 8);
                    s.dy = 0;
                    bad += run(fmt, &s);
                    checked += (unsigned)s.n;
                }
        }
        /* random taps, positions, steps (every tap inside the two rows) */
        for (i = 0; i < 4000; i++) {
            int32_t n = 1 + (int32_t)(next() % NMAX), x0, x1;
            if ((i & 63) == 0) fill(3);
            x0 = (int32_t)(next() % ((W - 2) << 16));
            x1 = (int32_t)(next() % ((W - 2) << 16));
            s.n = n;
            s.x = x0 + ((int32_t)SAFE << 16);
            s.dx = n > 1 ? (x1 - x0) / (n - 1) : 0;
            s.y = (int32_t)(next() & 0xffffu) + ((int32_t)SAFE << 16);
            s.dy = 0;
            bad += run(fmt, &s);
            checked += (unsigned)n;
        }
        /* random vertical steps too: the row pair changes along the span */
        for (i = 0; i < 4000; i++) {
            int32_t n = 1 + (int32_t)(next() % NMAX), x0, x1, y0, y1;
            if ((i & 63) == 0) fill(3);
            x0 = (int32_t)(next() % ((W - 2) << 16));
            x1 = (int32_t)(next() % ((W - 2) << 16));
            y0 = (int32_t)(next() % ((R - 1) << 16));
            y1 = (int32_t)(next() % ((R - 1) << 16));
            s.n = n;
            s.x = x0 + ((int32_t)SAFE << 16);
            s.dx = n > 1 ? (x1 - x0) / (n - 1) : 0;
            s.y = y0 + ((int32_t)SAFE << 16);
            s.dy = n > 1 ? (y1 - y0) / (n - 1) : 0;
            bad += run(fmt, &s);
            checked += (unsigned)n;
        }
        printf("dsp_check %s: %u mismatches\n", names[fmt], bad - before);
    }
    printf("dsp_check: %u pixels, %u mismatches\n", checked, bad);
    return bad != 0;
}
#else
int main(void)
{
    printf("dsp_check: no DSP extension in this build, nothing to check\n");
    return 0;
}
#endif
