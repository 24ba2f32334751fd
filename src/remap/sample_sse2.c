/* SSE2 interior samplers (the x86-64 baseline: no gather, so taps are
 * loaded one pixel at a time and the arithmetic runs four or two pixels
 * wide), bit for bit the portable sampler's formula (sample.c):
 *   top = p00 (256 - fx) + p01 fx, bot likewise,
 *   out = (top 256 + (bot - top) fy + 32768) >> 16,
 * here with the vertical step split into 16-bit halves (SSE2 has no 32-bit
 * multiply): with top = 256 th + tl, bot = 256 bh + bl,
 *   out = (H + (L >> 8) + 128) >> 8, H = th (256 - fy) + bh fy,
 *   L = tl (256 - fy) + bl fy
 * (sample.c's staged sampler shows the identity). Loads stay inside the
 * taps' bytes. */
#include "remap_simd.h"

#if EPR_RM_HAVE_X86
#include <emmintrin.h>
#include <string.h>

static uint32_t load16(const unsigned char *p)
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

/* (256 - f) | f << 16 for the weights f in bits 8..15 of 4 positions */
static __m128i pair_weights(__m128i pos)
{
    __m128i f = _mm_and_si128(_mm_srli_epi32(pos, 8), _mm_set1_epi32(255));
    return _mm_add_epi32(_mm_slli_epi32(f, 16), _mm_sub_epi32(_mm_set1_epi32(256), f));
}

/* Two 8-bit taps in bits 0..15 of each lane to 16-bit pairs t0 | t1 << 16. */
static __m128i to_pairs(__m128i v)
{
    return _mm_or_si128(_mm_and_si128(v, _mm_set1_epi32(255)), _mm_slli_epi32(_mm_srli_epi32(v, 8), 16));
}

/* (iy - y0) stride + ix for 4 lanes: SSE2 has no 32-bit multiply, so the
 * even and odd lanes go through the 32x32 -> 64 one. */
static __m128i offsets(const simd_run *q, __m128i vx, __m128i vy)
{
    __m128i dy = _mm_sub_epi32(_mm_srli_epi32(vy, 16), _mm_set1_epi32(q->y0)), st = _mm_set1_epi32(q->stride);
    __m128i ev = _mm_mul_epu32(dy, st), od = _mm_mul_epu32(_mm_srli_epi64(dy, 32), st);
    __m128i rows = _mm_unpacklo_epi32(_mm_shuffle_epi32(ev, 0x08), _mm_shuffle_epi32(od, 0x08));
    return _mm_add_epi32(rows, _mm_srli_epi32(vx, 16));
}

static void gray8(const simd_run *q, unsigned char *o)
{
    const __m128i m8 = _mm_set1_epi32(255);
    const unsigned char *r0 = q->r0, *r1 = q->r0 + q->stride;
    int32_t k;
    for (k = 0; k < q->n; k += 4) {
        __m128i vx = _mm_loadu_si128((const __m128i *)(const void *)(q->x + k));
        __m128i vy = _mm_loadu_si128((const __m128i *)(const void *)(q->y + k));
        __m128i wx = pair_weights(vx), wy = pair_weights(vy), off = offsets(q, vx, vy), t, b, top, bot, ph, pl, h, l;
        int32_t o0 = _mm_cvtsi128_si32(off), o1 = _mm_cvtsi128_si32(_mm_shuffle_epi32(off, 0x55));
        int32_t o2 = _mm_cvtsi128_si32(_mm_shuffle_epi32(off, 0xaa)), o3 = _mm_cvtsi128_si32(_mm_shuffle_epi32(off, 0xff));
        uint32_t r;
        t = _mm_insert_epi16(_mm_insert_epi16(_mm_insert_epi16(_mm_cvtsi32_si128((int)load16(r0 + o0)),
                             (int)load16(r0 + o1), 2), (int)load16(r0 + o2), 4), (int)load16(r0 + o3), 6);
        b = _mm_insert_epi16(_mm_insert_epi16(_mm_insert_epi16(_mm_cvtsi32_si128((int)load16(r1 + o0)),
                             (int)load16(r1 + o1), 2), (int)load16(r1 + o2), 4), (int)load16(r1 + o3), 6);
        top = _mm_madd_epi16(to_pairs(t), wx);   /* p00 (256 - fx) + p01 fx, exact */
        bot = _mm_madd_epi16(to_pairs(b), wx);
        ph = _mm_or_si128(_mm_srli_epi32(top, 8), _mm_slli_epi32(_mm_srli_epi32(bot, 8), 16));
        pl = _mm_or_si128(_mm_and_si128(top, m8), _mm_slli_epi32(_mm_and_si128(bot, m8), 16));
        h = _mm_madd_epi16(ph, wy);
        l = _mm_madd_epi16(pl, wy);
        h = _mm_srli_epi32(_mm_add_epi32(_mm_add_epi32(h, _mm_srli_epi32(l, 8)), _mm_set1_epi32(128)), 8);
        h = _mm_packs_epi32(h, h);
        r = (uint32_t)_mm_cvtsi128_si32(_mm_packus_epi16(h, h));
        if (q->n - k >= 4) memcpy(o + k, &r, 4);
        else memcpy(o + k, &r, (size_t)(q->n - k));
    }
}

/* One pixel's taps as 16-bit lanes [c0 c1 c2 (c3)]: the left tap from the
 * word at C ix, the right from the word at C ix + C - 1 shifted by a byte
 * (C = 3, so as not to read past the pair), or at C ix + C (C = 4). */
static void c_taps(const unsigned char *p, int C, uint32_t *l, uint32_t *r)
{
    *l = load32(p);
    *r = C == 3 ? load32(p + 2) >> 8 : load32(p + 4);
}

/* rgb8 / rgba8: 2 pixels per step in 16-bit lanes, 4 per pixel (C = 3: the
 * fourth is padding); the same split vertical step on 16-bit lanes. */
static __m128i lerp_c16(__m128i t0, __m128i t1, __m128i b0, __m128i b1, __m128i fx, __m128i fy)
{
    const __m128i m8 = _mm_set1_epi16(255);
    __m128i top = _mm_add_epi16(_mm_slli_epi16(t0, 8), _mm_mullo_epi16(_mm_sub_epi16(t1, t0), fx));
    __m128i bot = _mm_add_epi16(_mm_slli_epi16(b0, 8), _mm_mullo_epi16(_mm_sub_epi16(b1, b0), fx));
    __m128i th = _mm_srli_epi16(top, 8), bh = _mm_srli_epi16(bot, 8);
    __m128i tl = _mm_and_si128(top, m8), bl = _mm_and_si128(bot, m8);
    __m128i hi = _mm_add_epi16(_mm_slli_epi16(th, 8), _mm_mullo_epi16(_mm_sub_epi16(bh, th), fy));
    __m128i lo = _mm_add_epi16(_mm_slli_epi16(tl, 8), _mm_mullo_epi16(_mm_sub_epi16(bl, tl), fy));
    hi = _mm_add_epi16(_mm_add_epi16(hi, _mm_srli_epi16(lo, 8)), _mm_set1_epi16(128));
    return _mm_srli_epi16(hi, 8);
}

/* Two 32-bit words (4 bytes each) to 8 16-bit lanes. */
static __m128i widen2(uint32_t a, uint32_t b)
{
    return _mm_unpacklo_epi8(_mm_unpacklo_epi32(_mm_cvtsi32_si128((int)a), _mm_cvtsi32_si128((int)b)),
                             _mm_setzero_si128());
}

static void rgb_n(const simd_run *q, unsigned char *o, int C)
{
    int32_t k, j;
    for (k = 0; k < q->n; k += 2) {
        uint32_t t0[2], t1[2], b0[2], b1[2], out[4];
        short fx[2], fy[2];
        __m128i r;
        for (j = 0; j < 2; j++) {
            int32_t x = q->x[k + j], y = q->y[k + j];
            const unsigned char *p = q->r0 + ((y >> 16) - q->y0) * q->stride + C * (x >> 16);
            c_taps(p, C, &t0[j], &t1[j]);
            c_taps(p + q->stride, C, &b0[j], &b1[j]);
            fx[j] = (short)((x >> 8) & 255);
            fy[j] = (short)((y >> 8) & 255);
        }
        r = lerp_c16(widen2(t0[0], t0[1]), widen2(t1[0], t1[1]), widen2(b0[0], b0[1]), widen2(b1[0], b1[1]),
                     _mm_set_epi16(fx[1], fx[1], fx[1], fx[1], fx[0], fx[0], fx[0], fx[0]),
                     _mm_set_epi16(fy[1], fy[1], fy[1], fy[1], fy[0], fy[0], fy[0], fy[0]));
        _mm_storeu_si128((__m128i *)(void *)out, _mm_packus_epi16(r, r));
        memcpy(o + C * k, &out[0], (size_t)C);
        if (k + 1 < q->n) memcpy(o + C * (k + 1), &out[1], (size_t)C);
    }
}

int epr_rm_span_sse2(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o)
{
    switch (fmt) {
    case EPR_REMAP_PIX_GRAY8: gray8(q, o); return 1;
    case EPR_REMAP_PIX_RGB8: rgb_n(q, o, 3); return 1;
    case EPR_REMAP_PIX_RGBA8: rgb_n(q, o, 4); return 1;
    default: return 0;
    }
}

#else
EPR_RM_NO_KERNEL(epr_rm_span_sse2)
#endif
