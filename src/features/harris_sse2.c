/* The Harris column sums of 8 columns at a time with SSE2 (every x86-64;
 * see the switch in features_internal.h): for columns j .. j + 7 of a row,
 * the sums over its rows dy = -3..3 of gx^2, gx gy and gy^2 (central
 * differences), exact 32-bit products from 16-bit halves: the integers of
 * detect.c's portable col_sums. */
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
#else
/* Not built for this target: never called (detect.c). */
void epr_features_harris_cols_sse2(const uint8_t *const *r, int j, int32_t cs[3][8])
{
    (void)r; (void)j; (void)cs;
}
#endif
