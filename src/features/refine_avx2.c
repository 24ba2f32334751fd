/* The refinement's alignment pass with AVX2 (taken at run time when the
 * CPU has it, see features_internal.h): 8 template pixels per step, the
 * two pixels of each bilinear row read by one 32-bit gather (the upper
 * row at its left pixel, the lower one two bytes before it, so that no
 * read leaves the rows the samples use). The same float operations in
 * the same order as epr_features_lk_sums, lane for lane: the same bits.
 * Two loops, the samples through q->c, so that the sums stay in
 * registers. */
#include "features_internal.h"

#if EPR_FEATURES_HAVE_AVX2
#include <immintrin.h>

#define TA __attribute__((target("avx2")))

/* The samples less the pivot into q->c, those past n zero. */
static TA void samples(const epr_flk_pass *q)
{
    const __m256 a0 = _mm256_set1_ps(q->a[0]), a1 = _mm256_set1_ps(q->a[1]);
    const __m256 a2 = _mm256_set1_ps(q->a[2]), a3 = _mm256_set1_ps(q->a[3]);
    const __m256 f0 = _mm256_set1_ps(q->f[0]), f1 = _mm256_set1_ps(q->f[1]), piv = _mm256_set1_ps(q->piv);
    const __m256i stride = _mm256_set1_epi32((int)q->stride), byte = _mm256_set1_epi32(0xFF);
    const int *base = (const int *)(const void *)q->p, *below = (const int *)(const void *)(q->p + q->stride - 2);
    int i;
    for (i = 0; i < q->n; i += 8) {
        const __m256 u = _mm256_loadu_ps(q->u + i), v = _mm256_loadu_ps(q->v + i);
        const __m256 x = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a0, u), _mm256_mul_ps(a1, v)), f0);
        const __m256 y = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a2, u), _mm256_mul_ps(a3, v)), f1);
        const __m256i ix = _mm256_cvttps_epi32(x), iy = _mm256_cvttps_epi32(y);
        const __m256 fx = _mm256_sub_ps(x, _mm256_cvtepi32_ps(ix)), fy = _mm256_sub_ps(y, _mm256_cvtepi32_ps(iy));
        const __m256i off = _mm256_add_epi32(_mm256_mullo_epi32(iy, stride), ix);
        const __m256i gt = _mm256_i32gather_epi32(base, off, 1), gb = _mm256_i32gather_epi32(below, off, 1);
        const __m256 p0 = _mm256_cvtepi32_ps(_mm256_and_si256(gt, byte));
        const __m256 p1 = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(gt, 8), byte));
        const __m256 q0 = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(gb, 16), byte));
        const __m256 q1 = _mm256_cvtepi32_ps(_mm256_srli_epi32(gb, 24));
        const __m256 a = _mm256_add_ps(p0, _mm256_mul_ps(fx, _mm256_sub_ps(p1, p0)));
        const __m256 b = _mm256_add_ps(q0, _mm256_mul_ps(fx, _mm256_sub_ps(q1, q0)));
        __m256 c = _mm256_sub_ps(_mm256_add_ps(a, _mm256_mul_ps(fy, _mm256_sub_ps(b, a))), piv);
        if (q->n - i < 8) {   /* the last group: lanes past n add +0 */
            const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            c = _mm256_and_ps(c, _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(q->n - i), lane)));
        }
        _mm256_storeu_ps(q->c + i, c);
    }
}

TA void epr_features_lk_sums_avx2(const epr_flk_pass *q, float acc[EPR_FLK_SUMS][8])
{
    __m256 s[EPR_FLK_SUMS];
    int i, j;
    samples(q);
    for (j = 0; j < EPR_FLK_SUMS; j++)
        s[j] = _mm256_setzero_ps();
    for (i = 0; i < q->n; i += 8) {
        const __m256 c = _mm256_loadu_ps(q->c + i), u = _mm256_loadu_ps(q->u + i), v = _mm256_loadu_ps(q->v + i);
        const __m256 ex = _mm256_mul_ps(_mm256_loadu_ps(q->gx + i), c);
        const __m256 ey = _mm256_mul_ps(_mm256_loadu_ps(q->gy + i), c);
        s[0] = _mm256_add_ps(s[0], c);
        s[1] = _mm256_add_ps(s[1], _mm256_mul_ps(c, c));
        s[2] = _mm256_add_ps(s[2], _mm256_mul_ps(c, _mm256_loadu_ps(q->tv + i)));
        s[3] = _mm256_add_ps(s[3], ex);
        s[4] = _mm256_add_ps(s[4], _mm256_mul_ps(ex, u));
        s[5] = _mm256_add_ps(s[5], _mm256_mul_ps(ex, v));
        s[6] = _mm256_add_ps(s[6], ey);
        s[7] = _mm256_add_ps(s[7], _mm256_mul_ps(ey, u));
        s[8] = _mm256_add_ps(s[8], _mm256_mul_ps(ey, v));
    }
    for (j = 0; j < EPR_FLK_SUMS; j++)
        _mm256_storeu_ps(acc[j], s[j]);
}
#else
/* Not built for this target (refine.c calls it only when it is). */
typedef int epr_features_no_avx2_refine;
#endif
