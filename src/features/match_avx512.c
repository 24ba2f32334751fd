/* The nearest-neighbour scan with AVX-512 VPOPCNTDQ (taken at run time
 * when the CPU has it, see features_internal.h): two descriptors per
 * 512-bit register, one population count per 64-bit word, 8 candidates'
 * distances summed into one register. As in match_avx2.c, candidates are
 * visited in index order with the portable update rule and a group of 8
 * none of which is nearer than the second best so far is skipped: the same
 * nearest, second-best and ties. */
#include "features_internal.h"

#if EPR_FEATURES_HAVE_AVX512
#include <immintrin.h>
#include "cols_avx2.h"

#define T5 __attribute__((target("avx512f,avx512vpopcntdq,avx2")))

/* Per 64-bit word, the bits of q XOR set[0] (words 0-3), set[1] (4-7). */
static inline T5 __m512i two(__m512i q, const epr_feature *set)
{
    __m512i d = _mm512_inserti64x4(_mm512_castsi256_si512(_mm256_loadu_si256((const __m256i *)(const void *)set[0].desc)),
                                   _mm256_loadu_si256((const __m256i *)(const void *)set[1].desc), 1);
    return _mm512_popcnt_epi64(_mm512_xor_si512(q, d));
}

/* The distances of set[0..7] as 64-bit lanes, in the order 0 2 1 3 4 6 5 7. */
static inline T5 __m512i eight(__m512i q, const epr_feature *set)
{
    __m512i p0 = two(q, set), p1 = two(q, set + 2), p2 = two(q, set + 4), p3 = two(q, set + 6);
    /* 128-bit lanes: [c0 + c1, c'0 + c'1], [c2 + c3, ...] for the candidates of each pair of registers */
    __m512i s01 = _mm512_add_epi64(_mm512_unpacklo_epi64(p0, p1), _mm512_unpackhi_epi64(p0, p1));
    __m512i s23 = _mm512_add_epi64(_mm512_unpacklo_epi64(p2, p3), _mm512_unpackhi_epi64(p2, p3));
    return _mm512_add_epi64(_mm512_shuffle_i64x2(s01, s23, _MM_SHUFFLE(2, 0, 2, 0)),
                            _mm512_shuffle_i64x2(s01, s23, _MM_SHUFFLE(3, 1, 3, 1)));
}

/* The distances d (lanes as eight's) into the columns of cols. */
static inline T5 void columns(__m512i d, size_t i, epr_fcols *cols)
{
    const __m512i order = _mm512_setr_epi64(0, 2, 1, 3, 4, 6, 5, 7);
    epr_features_cols8(cols, i, _mm512_cvtepi64_epi32(_mm512_permutexvar_epi64(order, d)));
}

/* The scan; cols (NULL: none) also keeps the columns. */
static inline T5 size_t scan(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1, uint32_t *d2,
                             epr_fcols *cols)
{
    static const uint8_t lane[8] = {0, 2, 1, 3, 4, 6, 5, 7};   /* candidate k's lane */
    const __m256i qh = _mm256_loadu_si256((const __m256i *)(const void *)q);
    const __m512i qv = _mm512_inserti64x4(_mm512_castsi256_si512(qh), qh, 1);
    epr_fnn s = {0, 257, 257};
    size_t i;
    for (i = 0; i + 8 <= n; i += 8) {
        __m512i d = eight(qv, set + i);
        uint64_t dist[8];
        size_t k;
        if (cols)
            columns(d, i, cols);
        if (!_mm512_cmplt_epu64_mask(d, _mm512_set1_epi64((long long)s.d2)))
            continue;
        _mm512_storeu_si512((void *)dist, d);
        for (k = 0; k < 8; k++)
            epr_features_nn_take(&s, (uint32_t)dist[lane[k]], i + k);
    }
    epr_features_nn_scan_cols(&s, q, set, i, n, cols);
    *d1 = s.d1;
    *d2 = s.d2;
    return s.best;
}

T5 size_t epr_features_nearest_avx512(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                      uint32_t *d2)
{
    return scan(q, set, n, d1, d2, NULL);
}

T5 size_t epr_features_nearest_avx512_cols(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                           uint32_t *d2, epr_fcols *cols)
{
    return scan(q, set, n, d1, d2, cols);
}
#else
/* Not built for this target (match.c calls it only when it is). */
typedef int epr_features_no_avx512_scan;
#endif
