/* Guided matching's strip scan with AVX2 (taken at run time when the CPU
 * has it and not AVX-512, see features_internal.h): the band test of the
 * portable loop in guided.c on 4 entries per step, in doubles, with the
 * same operations: the same candidates. */
#include "guided_internal.h"

#if EPR_FEATURES_HAVE_AVX2
#include <immintrin.h>

#define TA __attribute__((target("avx2")))

/* As epr_features_strip_scan_avx512 (guided_internal.h); cand has room for
 * nc + (je - j) + 3. */
TA uint32_t epr_features_strip_scan_avx2(const double *f, const double ln[6], double lo, double hi, int vi,
                                         const float *pos, const uint32_t *order, uint32_t j, uint32_t je,
                                         uint32_t *cand, uint32_t nc)
{
    const __m256d a0 = _mm256_set1_pd(ln[0]), a1 = _mm256_set1_pd(ln[1]), a2 = _mm256_set1_pd(ln[2]);
    const __m256d l2 = _mm256_set1_pd(ln[3]), tl = _mm256_set1_pd(ln[4]), t2 = _mm256_set1_pd(ln[5]);
    const __m256d f0 = _mm256_set1_pd(f[0]), f1 = _mm256_set1_pd(f[1]), f3 = _mm256_set1_pd(f[3]);
    const __m256d f4 = _mm256_set1_pd(f[4]), f6 = _mm256_set1_pd(f[6]), f7 = _mm256_set1_pd(f[7]);
    const __m256d vlo = _mm256_set1_pd(lo), vhi = _mm256_set1_pd(hi);
    const __m256i lanes = _mm256_setr_epi32(0, 0, 1, 1, 2, 2, 3, 3);
    for (; j < je; j += 4) {
        uint32_t k = je - j < 4 ? je - j : 4, c;
        __m256 xy = _mm256_maskload_ps(pos + 2 * j, _mm256_cmpgt_epi32(_mm256_set1_epi32((int)k), lanes));
        __m256d p0 = _mm256_cvtps_pd(_mm256_castps256_ps128(xy)), p1 = _mm256_cvtps_pd(_mm256_extractf128_ps(xy, 1));
        __m256d x = _mm256_permute4x64_pd(_mm256_unpacklo_pd(p0, p1), 0xD8);
        __m256d y = _mm256_permute4x64_pd(_mm256_unpackhi_pd(p0, p1), 0xD8), v = vi ? y : x;
        __m256d e = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(x, a0), _mm256_mul_pd(y, a1)), a2);
        __m256d b0 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(f0, x), _mm256_mul_pd(f3, y)), f6);
        __m256d b1 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(f1, x), _mm256_mul_pd(f4, y)), f7);
        __m256d ee = _mm256_mul_pd(e, e);
        __m256d den = _mm256_add_pd(_mm256_add_pd(l2, _mm256_mul_pd(b0, b0)), _mm256_mul_pd(b1, b1));
        __m256d in = _mm256_or_pd(_mm256_cmp_pd(ee, tl, _CMP_LE_OQ), _mm256_cmp_pd(ee, _mm256_mul_pd(t2, den), _CMP_LE_OQ));
        unsigned m;
        in = _mm256_and_pd(in, _mm256_and_pd(_mm256_cmp_pd(v, vlo, _CMP_NLT_UQ), _mm256_cmp_pd(v, vhi, _CMP_NGT_UQ)));
        m = (unsigned)_mm256_movemask_pd(in);
        for (c = 0; c < k; c++) {   /* stored, counted when in (lanes from k on: not read) */
            cand[nc] = order[j + c];
            nc += m >> c & 1u;
        }
    }
    return nc;
}
#else
/* Not built for this target (guided.c calls it only when it is). */
typedef int epr_features_no_avx2_guided;
#endif
