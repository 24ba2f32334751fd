/* Guided matching's inner loops with AVX-512 (taken at run time when the
 * CPU has AVX-512 F and VPOPCNTDQ, see features_internal.h): the strip
 * scan's band test on 8 entries per step, in doubles, with the operations
 * of the portable loop in guided.c: the same candidates. */
#include "guided_internal.h"

#if EPR_FEATURES_HAVE_AVX512
#include <immintrin.h>

#define T5 __attribute__((target("avx512f,avx2")))

/* Entries [j, je) of a strip (positions pos, indices order): those in the
 * band (ln: a0 a1 a2 l2 tl t2) with v in [lo, hi] appended to cand from
 * nc, as strip_scan in guided.c decides them; cand has room for nc + (je
 * - j) + 15 (each step stores 16). Returns the new count. */
T5 uint32_t epr_features_strip_scan_avx512(const double *f, const double ln[6], double lo, double hi, int vi,
                                           const float *pos, const uint32_t *order, uint32_t j, uint32_t je,
                                           uint32_t *cand, uint32_t nc)
{
    const __m512i ix = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14), iy = _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15);
    const __m512d a0 = _mm512_set1_pd(ln[0]), a1 = _mm512_set1_pd(ln[1]), a2 = _mm512_set1_pd(ln[2]);
    const __m512d l2 = _mm512_set1_pd(ln[3]), tl = _mm512_set1_pd(ln[4]), t2 = _mm512_set1_pd(ln[5]);
    const __m512d f0 = _mm512_set1_pd(f[0]), f1 = _mm512_set1_pd(f[1]), f3 = _mm512_set1_pd(f[3]);
    const __m512d f4 = _mm512_set1_pd(f[4]), f6 = _mm512_set1_pd(f[6]), f7 = _mm512_set1_pd(f[7]);
    const __m512d vlo = _mm512_set1_pd(lo), vhi = _mm512_set1_pd(hi);
    for (; j < je; j += 8) {
        uint32_t k = je - j < 8 ? je - j : 8;
        __mmask8 m = (__mmask8)((1u << k) - 1u), in;
        __m512 xy = _mm512_maskz_loadu_ps((__mmask16)((1u << (2 * k)) - 1u), pos + 2 * j);
        __m512d p0 = _mm512_cvtps_pd(_mm512_castps512_ps256(xy));
        __m512d p1 = _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(xy), 1)));
        __m512d x = _mm512_permutex2var_pd(p0, ix, p1), y = _mm512_permutex2var_pd(p0, iy, p1), v = vi ? y : x;
        __m512d e = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(x, a0), _mm512_mul_pd(y, a1)), a2);
        __m512d b0 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(f0, x), _mm512_mul_pd(f3, y)), f6);
        __m512d b1 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(f1, x), _mm512_mul_pd(f4, y)), f7);
        __m512d ee = _mm512_mul_pd(e, e);
        __m512d den = _mm512_add_pd(_mm512_add_pd(l2, _mm512_mul_pd(b0, b0)), _mm512_mul_pd(b1, b1));
        __m512i o = _mm512_maskz_loadu_epi32((__mmask16)m, order + j);
        in = (__mmask8)(_mm512_cmp_pd_mask(ee, tl, _CMP_LE_OQ) | _mm512_cmp_pd_mask(ee, _mm512_mul_pd(t2, den), _CMP_LE_OQ));
        in &= _mm512_mask_cmp_pd_mask(m, v, vlo, _CMP_NLT_UQ) & _mm512_cmp_pd_mask(v, vhi, _CMP_NGT_UQ);
        _mm512_storeu_si512((void *)(cand + nc), _mm512_maskz_compress_epi32((__mmask16)in, o));
        nc += (uint32_t)__builtin_popcount(in);
    }
    return nc;
}

#else
/* Not built for this target (guided.c calls it only when it is). */
typedef int epr_features_no_avx512_guided;
#endif
