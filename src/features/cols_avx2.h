/* The column update of the AVX2 and AVX-512 descriptor scans (see
 * epr_fcols in features_internal.h): 8 candidates' distances d (32-bit,
 * in candidate order) against their columns' best; a group none of whose
 * candidates is strictly nearer stores nothing. Included by
 * match_avx2.c and match_avx512.c only. */
#ifndef EPR_FEATURES_COLS_AVX2_H
#define EPR_FEATURES_COLS_AVX2_H
#include <immintrin.h>
#include "features_internal.h"

static inline __attribute__((target("avx2"))) void epr_features_cols8(epr_fcols *cols, size_t i, __m256i d)
{
    __m256i cd = _mm256_loadu_si256((const __m256i *)(const void *)(cols->d + i));
    __m256i nearer = _mm256_cmpgt_epi32(cd, d);
    if (_mm256_movemask_epi8(nearer)) {
        __m256i ci = _mm256_loadu_si256((const __m256i *)(const void *)(cols->i + i));
        _mm256_storeu_si256((__m256i *)(void *)(cols->d + i), _mm256_min_epi32(cd, d));
        _mm256_storeu_si256((__m256i *)(void *)(cols->i + i),
                            _mm256_blendv_epi8(ci, _mm256_set1_epi32((int)cols->q), nearer));
    }
}
#endif
