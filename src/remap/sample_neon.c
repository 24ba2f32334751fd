/* NEON interior samplers (aarch64, little-endian): NEON has no gather, so
 * taps are loaded one pixel at a time and the arithmetic runs eight (gray8)
 * or two (rgb8, rgba8) pixels wide, bit for bit the portable sampler's
 * formula (sample.c):
 *   top = (p00 << 8) + (p01 - p00) fx (exact mod 2^16, in [0, 65280]),
 *   out = (top (256 - fy) + bot fy + 32768) >> 16 (widening multiplies,
 *   then a rounding narrowing shift). Loads stay inside the taps' bytes. */
#include "remap_simd.h"

#if EPR_RM_HAVE_NEON
#include <arm_neon.h>
#include <string.h>

static uint16_t load16(const unsigned char *p)
{
    uint16_t v;
    memcpy(&v, p, 2);
    return v;
}

static uint32_t load32(const unsigned char *p)
{
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

/* Bits 8..15 of 8 positions as 16-bit lanes. */
static uint16x8_t weights8(const int32_t *p)
{
    uint32x4_t a = vandq_u32(vshrq_n_u32(vreinterpretq_u32_s32(vld1q_s32(p)), 8), vdupq_n_u32(255));
    uint32x4_t b = vandq_u32(vshrq_n_u32(vreinterpretq_u32_s32(vld1q_s32(p + 4)), 8), vdupq_n_u32(255));
    return vcombine_u16(vmovn_u32(a), vmovn_u32(b));
}

/* (top (256 - fy) + bot fy + 32768) >> 16 on 8 lanes */
static uint16x8_t vertical(uint16x8_t top, uint16x8_t bot, uint16x8_t fy)
{
    uint16x8_t gy = vsubq_u16(vdupq_n_u16(256), fy);
    uint32x4_t lo = vmlal_u16(vmull_u16(vget_low_u16(top), vget_low_u16(gy)), vget_low_u16(bot), vget_low_u16(fy));
    uint32x4_t hi = vmlal_u16(vmull_u16(vget_high_u16(top), vget_high_u16(gy)), vget_high_u16(bot), vget_high_u16(fy));
    return vcombine_u16(vrshrn_n_u32(lo, 16), vrshrn_n_u32(hi, 16));
}

static uint16x8_t horizontal(uint16x8_t a, uint16x8_t b, uint16x8_t fx)
{
    return vmlaq_u16(vshlq_n_u16(a, 8), vsubq_u16(b, a), fx);
}

static void gray8(const simd_run *q, unsigned char *o)
{
    const uint16x8_t m8 = vdupq_n_u16(255);
    int32_t k, j;
    for (k = 0; k < q->n; k += 8) {
        uint16_t tt[8], bb[8];
        uint16x8_t t, b, r;
        uint8x8_t v;
        for (j = 0; j < 8; j++) {
            const unsigned char *p = q->r0 + ((q->y[k + j] >> 16) - q->y0) * q->stride + (q->x[k + j] >> 16);
            tt[j] = load16(p);
            bb[j] = load16(p + q->stride);
        }
        t = vld1q_u16(tt);
        b = vld1q_u16(bb);
        r = vertical(horizontal(vandq_u16(t, m8), vshrq_n_u16(t, 8), weights8(q->x + k)),
                     horizontal(vandq_u16(b, m8), vshrq_n_u16(b, 8), weights8(q->x + k)), weights8(q->y + k));
        v = vmovn_u16(r);
        if (q->n - k >= 8) vst1_u8(o + k, v);
        else {
            unsigned char tmp[8];
            vst1_u8(tmp, v);
            memcpy(o + k, tmp, (size_t)(q->n - k));
        }
    }
}

/* Two pixels' 4-byte words to 8 16-bit lanes. */
static uint16x8_t widen2(uint32_t a, uint32_t b)
{
    return vmovl_u8(vcreate_u8((uint64_t)a | (uint64_t)b << 32));
}

/* rgb8 / rgba8: 16-bit lanes [c0 c1 c2 (c3)] per pixel, 2 pixels per step
 * (C = 3: the fourth lane is padding). The right tap of C = 3 comes from
 * the word at C ix + 2 shifted by a byte, so as not to read past the pair. */
static void rgb_n(const simd_run *q, unsigned char *o, int C)
{
    int32_t k, j;
    for (k = 0; k < q->n; k += 2) {
        uint32_t t0[2], t1[2], b0[2], b1[2], out[2];
        uint16_t fx[8], fy[8];
        uint16x8_t r, wx, wy;
        for (j = 0; j < 2; j++) {
            int32_t x = q->x[k + j], y = q->y[k + j], c;
            const unsigned char *p = q->r0 + ((y >> 16) - q->y0) * q->stride + C * (x >> 16);
            t0[j] = load32(p);
            t1[j] = C == 3 ? load32(p + 2) >> 8 : load32(p + 4);
            b0[j] = load32(p + q->stride);
            b1[j] = C == 3 ? load32(p + q->stride + 2) >> 8 : load32(p + q->stride + 4);
            for (c = 0; c < 4; c++) {
                fx[4 * j + c] = (uint16_t)((x >> 8) & 255);
                fy[4 * j + c] = (uint16_t)((y >> 8) & 255);
            }
        }
        wx = vld1q_u16(fx);
        wy = vld1q_u16(fy);
        r = vertical(horizontal(widen2(t0[0], t0[1]), widen2(t1[0], t1[1]), wx),
                     horizontal(widen2(b0[0], b0[1]), widen2(b1[0], b1[1]), wx), wy);
        vst1_u8((unsigned char *)out, vmovn_u16(r));
        memcpy(o + C * k, &out[0], (size_t)C);
        if (k + 1 < q->n) memcpy(o + C * (k + 1), &out[1], (size_t)C);
    }
}

int epr_rm_span_neon(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o)
{
    switch (fmt) {
    case EPR_REMAP_PIX_GRAY8: gray8(q, o); return 1;
    case EPR_REMAP_PIX_RGB8: rgb_n(q, o, 3); return 1;
    case EPR_REMAP_PIX_RGBA8: rgb_n(q, o, 4); return 1;
    default: return 0;
    }
}

#else
EPR_RM_NO_KERNEL(epr_rm_span_neon)
#endif
