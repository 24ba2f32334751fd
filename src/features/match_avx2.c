/* The nearest-neighbour scan with AVX2 (taken at run time when the CPU has
 * it, see features_internal.h): a descriptor is one 256-bit register; the
 * bits of its XOR with the query are counted by a 16-entry nibble table
 * (two byte shuffles), summed by vpsadbw, and 8 candidates' distances are
 * packed into one register. Candidates are visited in index order with the
 * portable scan's update rule, and a candidate no nearer than the second
 * best so far changes nothing there, so the vector compare skips such
 * groups of 8: the same nearest, second-best and ties. */
#include "features_internal.h"

#if EPR_FEATURES_HAVE_AVX2
#include <immintrin.h>
#include "cols_avx2.h"

#define TA __attribute__((target("avx2")))

/* Per 64-bit lane, the bits set in q XOR the descriptor d. */
static inline TA __m256i lane_counts(__m256i q, const uint8_t *d, __m256i lut, __m256i nib)
{
    __m256i x = _mm256_xor_si256(q, _mm256_loadu_si256((const __m256i *)(const void *)d));
    __m256i lo = _mm256_shuffle_epi8(lut, _mm256_and_si256(x, nib));
    __m256i hi = _mm256_shuffle_epi8(lut, _mm256_and_si256(_mm256_srli_epi16(x, 4), nib));
    return _mm256_sad_epu8(_mm256_add_epi8(lo, hi), _mm256_setzero_si256());
}

/* The distances of set[0..3] as 32-bit lanes 0..3 of each 128-bit half:
 * the low half holds the sums of the descriptors' first 16 bytes, the
 * high half those of the last 16. */
static inline TA __m256i four(__m256i q, const epr_feature *set, __m256i lut, __m256i nib)
{
    __m256i s0 = lane_counts(q, set[0].desc, lut, nib), s1 = lane_counts(q, set[1].desc, lut, nib);
    __m256i s2 = lane_counts(q, set[2].desc, lut, nib), s3 = lane_counts(q, set[3].desc, lut, nib);
    __m256i u01 = _mm256_or_si256(s0, _mm256_slli_epi64(s1, 32));   /* a0 b0 a1 b1 | a2 b2 a3 b3 */
    __m256i u23 = _mm256_or_si256(s2, _mm256_slli_epi64(s3, 32));
    return _mm256_add_epi32(_mm256_unpacklo_epi64(u01, u23), _mm256_unpackhi_epi64(u01, u23));
}

/* The scan; cols (NULL: none) also keeps the columns (cols_avx2.h). */
static inline TA size_t scan(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1, uint32_t *d2,
                             epr_fcols *cols)
{
    const __m256i lut = _mm256_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4,
                                         0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4);
    const __m256i nib = _mm256_set1_epi8(0x0F);
    const __m256i qv = _mm256_loadu_si256((const __m256i *)(const void *)q);
    epr_fnn s = {0, 257, 257};
    size_t i;
    for (i = 0; i + 8 <= n; i += 8) {
        __m256i v0 = four(qv, set + i, lut, nib), v1 = four(qv, set + i + 4, lut, nib);
        __m256i d = _mm256_add_epi32(_mm256_permute2x128_si256(v0, v1, 0x20),
                                     _mm256_permute2x128_si256(v0, v1, 0x31));
        uint32_t dist[8];
        size_t k;
        if (cols)
            epr_features_cols8(cols, i, d);
        if (!_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32((int)s.d2), d))))
            continue;
        _mm256_storeu_si256((__m256i *)(void *)dist, d);
        for (k = 0; k < 8; k++)
            epr_features_nn_take(&s, dist[k], i + k);
    }
    epr_features_nn_scan_cols(&s, q, set, i, n, cols);
    *d1 = s.d1;
    *d2 = s.d2;
    return s.best;
}

TA size_t epr_features_nearest_avx2(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                    uint32_t *d2)
{
    return scan(q, set, n, d1, d2, NULL);
}

TA size_t epr_features_nearest_avx2_cols(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                         uint32_t *d2, epr_fcols *cols)
{
    return scan(q, set, n, d1, d2, cols);
}
#else
/* Not built for this target (match.c calls it only when it is). */
typedef int epr_features_no_avx2_scan;
#endif
