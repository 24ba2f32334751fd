/* The Harris column sums of 8 columns at a time with SSE2 (every x86-64;
 * see the switch in features_internal.h): for columns j .. j + 7 of a row,
 * the sums over its rows dy = -3..3 of gx^2, gx gy and gy^2 (central
 * differences), exact 32-bit products from 16-bit halves: the integers of
 * detect.c's portable col_sums. With AVX2 (when the CPU has it) the
 * responses of 8 pixels at once: 16 columns' sums by pairs of rows
 * (vpmaddwd: gx0^2 + gx1^2 and the like, exact in 32 bits), the 7-column
 * window sums, then the response in 64-bit lanes: the same integers. */
#include "features_internal.h"

#if EPR_FEATURES_HAVE_SSE2
#include <emmintrin.h>

static __m128i load8(const uint8_t *p)
{
    return _mm_unpacklo_epi8(_mm_loadl_epi64((const __m128i *)(const void *)p), _mm_setzero_si128());
}

/* acc[0], acc[1] += u * v for columns 0-3, 4-7 (int16 in, int32 out). */
static void mul_add(__m128i u, __m128i v, __m128i acc[2])
{
    __m128i lo = _mm_mullo_epi16(u, v), hi = _mm_mulhi_epi16(u, v);
    acc[0] = _mm_add_epi32(acc[0], _mm_unpacklo_epi16(lo, hi));
    acc[1] = _mm_add_epi32(acc[1], _mm_unpackhi_epi16(lo, hi));
}

void epr_features_harris_cols_sse2(const uint8_t *const *r, int j, int32_t cs[3][8])
{
    __m128i acc[3][2];
    int dy, k;
    for (k = 0; k < 3; k++)
        acc[k][0] = acc[k][1] = _mm_setzero_si128();
    for (dy = -3; dy <= 3; dy++) {
        __m128i gx = _mm_sub_epi16(load8(r[dy] + j + 1), load8(r[dy] + j - 1));
        __m128i gy = _mm_sub_epi16(load8(r[dy + 1] + j), load8(r[dy - 1] + j));
        mul_add(gx, gx, acc[0]);
        mul_add(gx, gy, acc[1]);
        mul_add(gy, gy, acc[2]);
    }
    for (k = 0; k < 3; k++) {
        _mm_storeu_si128((__m128i *)(void *)cs[k], acc[k][0]);
        _mm_storeu_si128((__m128i *)(void *)(cs[k] + 4), acc[k][1]);
    }
}

#if EPR_FEATURES_HAVE_AVX2
#include <immintrin.h>

#define TA __attribute__((target("avx2")))

static TA __m256i load16(const uint8_t *p)
{
    return _mm256_cvtepu8_epi16(_mm_loadu_si128((const __m128i *)(const void *)p));
}

/* acc[0..2] += the products of the rows' gradients gx, gy (16-bit, 16
 * columns; row pair (u, v) interleaved): lanes 0-3 | 8-11 in acc[k][0],
 * 4-7 | 12-15 in acc[k][1]. */
static TA void pair_add(__m256i gxu, __m256i gyu, __m256i gxv, __m256i gyv, __m256i acc[3][2])
{
    __m256i xl = _mm256_unpacklo_epi16(gxu, gxv), xh = _mm256_unpackhi_epi16(gxu, gxv);
    __m256i yl = _mm256_unpacklo_epi16(gyu, gyv), yh = _mm256_unpackhi_epi16(gyu, gyv);
    acc[0][0] = _mm256_add_epi32(acc[0][0], _mm256_madd_epi16(xl, xl));
    acc[0][1] = _mm256_add_epi32(acc[0][1], _mm256_madd_epi16(xh, xh));
    acc[1][0] = _mm256_add_epi32(acc[1][0], _mm256_madd_epi16(xl, yl));
    acc[1][1] = _mm256_add_epi32(acc[1][1], _mm256_madd_epi16(xh, yh));
    acc[2][0] = _mm256_add_epi32(acc[2][0], _mm256_madd_epi16(yl, yl));
    acc[2][1] = _mm256_add_epi32(acc[2][1], _mm256_madd_epi16(yh, yh));
}

/* The 7-column window sums of 8 pixels from 16 columns' sums (acc's lane
 * order), shifted in registers (a store and unaligned reloads would stall
 * on store forwarding): v columns 0-7, w 8-15, x 4-11. */
static TA __m256i window7(const __m256i acc[2])
{
    __m256i v = _mm256_permute2x128_si256(acc[0], acc[1], 0x20), w = _mm256_permute2x128_si256(acc[0], acc[1], 0x31);
    __m256i x = _mm256_permute2x128_si256(v, w, 0x21);
    __m256i s = _mm256_add_epi32(_mm256_add_epi32(v, _mm256_alignr_epi8(x, v, 4)), _mm256_alignr_epi8(x, v, 8));
    s = _mm256_add_epi32(_mm256_add_epi32(s, _mm256_alignr_epi8(x, v, 12)), x);
    return _mm256_add_epi32(_mm256_add_epi32(s, _mm256_alignr_epi8(w, x, 4)), _mm256_alignr_epi8(w, x, 8));
}

/* a d - b^2 - ((a + d)^2 >> 4) of the even 32-bit lanes (a, d >= 0, so
 * the logical shift is the arithmetic one). */
static TA __m256i response(__m256i a, __m256i b, __m256i d)
{
    __m256i s = _mm256_add_epi32(a, d);
    __m256i v = _mm256_sub_epi64(_mm256_mul_epi32(a, d), _mm256_mul_epi32(b, b));
    return _mm256_sub_epi64(v, _mm256_srli_epi64(_mm256_mul_epi32(s, s), 4));
}

TA void epr_features_harris8_avx2(const uint8_t *const *r, int x0, int64_t v[8])
{
    __m256i acc[3][2], gx[8], gy[8], a, b, d, ev, od;
    int dy, k;
    for (k = 0; k < 3; k++)
        acc[k][0] = acc[k][1] = _mm256_setzero_si256();
    for (dy = -3; dy <= 3; dy++) {   /* columns x0 - 3 .. x0 + 12 */
        gx[dy + 3] = _mm256_sub_epi16(load16(r[dy] + x0 - 2), load16(r[dy] + x0 - 4));
        gy[dy + 3] = _mm256_sub_epi16(load16(r[dy + 1] + x0 - 3), load16(r[dy - 1] + x0 - 3));
    }
    gx[7] = gy[7] = _mm256_setzero_si256();
    for (k = 0; k < 8; k += 2)
        pair_add(gx[k], gy[k], gx[k + 1], gy[k + 1], acc);
    a = window7(acc[0]);
    b = window7(acc[1]);
    d = window7(acc[2]);
    ev = response(a, b, d);
    od = response(_mm256_srli_epi64(a, 32), _mm256_srli_epi64(b, 32), _mm256_srli_epi64(d, 32));
    a = _mm256_unpacklo_epi64(ev, od);   /* pixels 0 1 | 4 5 */
    b = _mm256_unpackhi_epi64(ev, od);   /* pixels 2 3 | 6 7 */
    _mm256_storeu_si256((__m256i *)(void *)v, _mm256_permute2x128_si256(a, b, 0x20));
    _mm256_storeu_si256((__m256i *)(void *)(v + 4), _mm256_permute2x128_si256(a, b, 0x31));
}
#else
void epr_features_harris8_avx2(const uint8_t *const *r, int x0, int64_t v[8])
{
    (void)r; (void)x0; (void)v;
}
#endif
#else
/* Not built for this target: never called (detect.c). */
void epr_features_harris_cols_sse2(const uint8_t *const *r, int j, int32_t cs[3][8])
{
    (void)r; (void)j; (void)cs;
}

void epr_features_harris8_avx2(const uint8_t *const *r, int x0, int64_t v[8])
{
    (void)r; (void)x0; (void)v;
}
#endif
