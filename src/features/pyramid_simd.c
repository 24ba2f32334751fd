/* The pyramid rows with SIMD (x86-64; see the switch in
 * features_internal.h): the 2x2 box mean with SSE2 (every x86-64), 8
 * pixels per step, and the half-octave bilinear row with AVX2 (when the
 * CPU has it), 8 pixels per step, each pixel's two source bytes of both
 * rows by two 32-bit gathers. The integers of stream_push.c's box_row and
 * half_row, in the same order. */
#include "features_internal.h"

#if EPR_FEATURES_HAVE_SSE2
#include <emmintrin.h>

int epr_features_box_row_sse2(const uint8_t *r0, const uint8_t *r1, int w, uint8_t *d)
{
    const __m128i lo = _mm_set1_epi16(0xFF), two = _mm_set1_epi16(2);
    int x;
    for (x = 0; x + 8 <= w; x += 8) {
        __m128i a = _mm_loadu_si128((const __m128i *)(const void *)(r0 + 2 * x));
        __m128i b = _mm_loadu_si128((const __m128i *)(const void *)(r1 + 2 * x));
        __m128i s = _mm_add_epi16(_mm_add_epi16(_mm_and_si128(a, lo), _mm_srli_epi16(a, 8)),
                                  _mm_add_epi16(_mm_and_si128(b, lo), _mm_srli_epi16(b, 8)));
        s = _mm_srli_epi16(_mm_add_epi16(s, two), 2);
        _mm_storel_epi64((__m128i *)(void *)(d + x), _mm_packus_epi16(s, s));
    }
    return x;
}

#if EPR_FEATURES_HAVE_AVX2
#include <immintrin.h>

#define TA __attribute__((target("avx2")))

/* top * 256 + (bot - top) * fy + 32768 >> 16, top and bot the rows'
 * blends a * 256 + (b - a) * fx of the gathered bytes a, b (the low two). */
TA int epr_features_half_row_avx2(const uint8_t *r0, const uint8_t *r1, int fy, int32_t sx, int32_t step, int w,
                                  int src_w, uint8_t *d)
{
    const __m256i lanes = _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_set1_epi32(step));
    const __m256i b8 = _mm256_set1_epi32(0xFF), vfy = _mm256_set1_epi32(fy), half = _mm256_set1_epi32(32768);
    int x;
    /* the gathers read bytes ix .. ix + 3: while ix + 3 < src_w (ix + 1 too, so no clamp) */
    for (x = 0; x + 8 <= w && ((sx + 7 * step) >> 16) + 3 < src_w; x += 8, sx += 8 * step) {
        __m256i s = _mm256_add_epi32(_mm256_set1_epi32(sx), lanes);
        __m256i ix = _mm256_srai_epi32(s, 16), fx = _mm256_and_si256(_mm256_srli_epi32(s, 8), b8);
        __m256i g0 = _mm256_i32gather_epi32((const int *)(const void *)r0, ix, 1);
        __m256i g1 = _mm256_i32gather_epi32((const int *)(const void *)r1, ix, 1);
        __m256i a0 = _mm256_and_si256(g0, b8), a1 = _mm256_and_si256(_mm256_srli_epi32(g0, 8), b8);
        __m256i c0 = _mm256_and_si256(g1, b8), c1 = _mm256_and_si256(_mm256_srli_epi32(g1, 8), b8);
        __m256i top = _mm256_add_epi32(_mm256_slli_epi32(a0, 8), _mm256_mullo_epi32(_mm256_sub_epi32(a1, a0), fx));
        __m256i bot = _mm256_add_epi32(_mm256_slli_epi32(c0, 8), _mm256_mullo_epi32(_mm256_sub_epi32(c1, c0), fx));
        __m256i v = _mm256_add_epi32(_mm256_slli_epi32(top, 8), _mm256_mullo_epi32(_mm256_sub_epi32(bot, top), vfy));
        __m128i p;
        v = _mm256_srli_epi32(_mm256_add_epi32(v, half), 16);   /* 0..255 */
        p = _mm_packs_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
        _mm_storel_epi64((__m128i *)(void *)(d + x), _mm_packus_epi16(p, p));
    }
    return x;
}
#else
int epr_features_half_row_avx2(const uint8_t *r0, const uint8_t *r1, int fy, int32_t sx, int32_t step, int w,
                               int src_w, uint8_t *d)
{
    (void)r0; (void)r1; (void)fy; (void)sx; (void)step; (void)w; (void)src_w; (void)d;
    return 0;
}
#endif
#else
/* Not built for this target: no pixel done. */
int epr_features_box_row_sse2(const uint8_t *r0, const uint8_t *r1, int w, uint8_t *d)
{
    (void)r0; (void)r1; (void)w; (void)d;
    return 0;
}

int epr_features_half_row_avx2(const uint8_t *r0, const uint8_t *r1, int fy, int32_t sx, int32_t step, int w,
                               int src_w, uint8_t *d)
{
    (void)r0; (void)r1; (void)fy; (void)sx; (void)step; (void)w; (void)src_w; (void)d;
    return 0;
}
#endif
