/* The nearest-neighbour scan with AVX-512 VPOPCNTDQ (taken at run time
 * when the CPU has it, see features_internal.h): two descriptors per
 * 512-bit register, one population count per 64-bit word, 8 candidates'
 * distances summed into one register. As in match_avx2.c, candidates are
 * visited in index order with the portable update rule and a group of 8
 * none of which is nearer than the second best so far is skipped: the same
 * nearest, second-best and ties. epr_features_nearest_avx512_rows takes 4
 * queries per pass over the candidates, each group of 8 candidates
 * transposed to one register per descriptor word: per query and group 4
 * XOR, 4 counts and 3 adds, where the one-query scan also loads and sums
 * across lanes. */
#include "features_internal.h"

#if EPR_FEATURES_HAVE_AVX512
#include <immintrin.h>
#include "cols_avx2.h"

#define T5 __attribute__((target("avx512f,avx512vpopcntdq,avx2")))

/* The descriptors of set[0] (64-bit words 0-3) and set[1] (4-7). */
static inline T5 __m512i pair(const epr_feature *set)
{
    return _mm512_inserti64x4(_mm512_castsi256_si512(_mm256_loadu_si256((const __m256i *)(const void *)set[0].desc)),
                              _mm256_loadu_si256((const __m256i *)(const void *)set[1].desc), 1);
}

/* Per 64-bit word, the bits of q XOR set[0] (words 0-3), set[1] (4-7). */
static inline T5 __m512i two(__m512i q, const epr_feature *set)
{
    return _mm512_popcnt_epi64(_mm512_xor_si512(q, pair(set)));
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

/* Words 0..3 of set[0..7], each as 64-bit lanes, the candidates in the
 * lane order of eight (0 2 1 3 4 6 5 7). */
static inline T5 void words8(const epr_feature *set, __m512i w[4])
{
    __m512i p0 = pair(set), p1 = pair(set + 2), p2 = pair(set + 4), p3 = pair(set + 6);
    __m512i lo01 = _mm512_unpacklo_epi64(p0, p1), hi01 = _mm512_unpackhi_epi64(p0, p1);
    __m512i lo23 = _mm512_unpacklo_epi64(p2, p3), hi23 = _mm512_unpackhi_epi64(p2, p3);
    w[0] = _mm512_shuffle_i64x2(lo01, lo23, _MM_SHUFFLE(2, 0, 2, 0));
    w[1] = _mm512_shuffle_i64x2(hi01, hi23, _MM_SHUFFLE(2, 0, 2, 0));
    w[2] = _mm512_shuffle_i64x2(lo01, lo23, _MM_SHUFFLE(3, 1, 3, 1));
    w[3] = _mm512_shuffle_i64x2(hi01, hi23, _MM_SHUFFLE(3, 1, 3, 1));
}

/* The distances of the query (words qb, each broadcast) to the 8
 * candidates of w (lanes as w's). */
static inline T5 __m512i dist8(const __m512i w[4], const __m512i qb[4])
{
    __m512i c0 = _mm512_popcnt_epi64(_mm512_xor_si512(w[0], qb[0]));
    __m512i c1 = _mm512_popcnt_epi64(_mm512_xor_si512(w[1], qb[1]));
    __m512i c2 = _mm512_popcnt_epi64(_mm512_xor_si512(w[2], qb[2]));
    __m512i c3 = _mm512_popcnt_epi64(_mm512_xor_si512(w[3], qb[3]));
    return _mm512_add_epi64(_mm512_add_epi64(c0, c1), _mm512_add_epi64(c2, c3));
}

/* Candidates i + k of mask m (k in candidate order) into the columns,
 * query r's distances d[r] (lanes as eight's) taken for r = 0, 1, ... in
 * turn: what the queries' scans one by one give. */
static void rows_cols(epr_fcols *cols, size_t i, unsigned m, uint64_t d[4][8])
{
    static const uint8_t lane[8] = {0, 2, 1, 3, 4, 6, 5, 7};
    uint32_t q0 = cols->q;
    size_t k, r;
    for (k = 0; k < 8; k++) {
        if (!(m >> k & 1u))
            continue;
        for (r = 0; r < 4; r++) {
            cols->q = q0 + (uint32_t)r;
            epr_features_col_take(cols, (uint32_t)d[r][lane[k]], i + k);
        }
    }
    cols->q = q0;
}

/* A query's takes of the 8 candidates from i (distances dv, lanes as
 * eight's), in candidate order, when one of them is nearer than its
 * second best (else they change nothing). Returns dv. */
static inline T5 __m512i row8(epr_fnn *s, size_t i, __m512i dv)
{
    static const uint8_t lane[8] = {0, 2, 1, 3, 4, 6, 5, 7};
    uint64_t d[8];
    size_t k;
    if (!_mm512_cmplt_epu64_mask(dv, _mm512_set1_epi64((long long)s->d2)))
        return dv;
    _mm512_storeu_si512((void *)d, dv);
    for (k = 0; k < 8; k++)
        epr_features_nn_take(s, (uint32_t)d[lane[k]], i + k);
    return dv;
}

/* Groups of 8 candidates against EPR_FEATURES_ROWS (4) queries: each
 * group's words transposed once (words8), then per query 4 XOR and
 * population counts; a query none of whose 8 is nearer than its second
 * best skips the takes, a group no query of which is strictly nearer than
 * a column's best skips the columns (both change nothing then). The tail
 * by the portable scan, query by query. */
T5 void epr_features_nearest_avx512_rows(const epr_feature *a, const epr_feature *set, size_t n, epr_fnn *s,
                                         epr_fcols *cols)
{
    const __m512i order = _mm512_setr_epi64(0, 2, 1, 3, 4, 6, 5, 7);
    uint64_t q[4][4], d[4][8];
    __m512i qb[4][4];
    size_t i, r, k;
    for (r = 0; r < 4; r++) {
        epr_features_desc_words(a[r].desc, q[r]);
        for (k = 0; k < 4; k++)
            qb[r][k] = _mm512_set1_epi64((long long)q[r][k]);
        s[r].best = 0;
        s[r].d1 = 257;
        s[r].d2 = 257;
    }
    for (i = 0; i + 8 <= n; i += 8) {
        __m512i w[4], d0, d1, d2, d3;
        unsigned cm;
        words8(set + i, w);
        d0 = row8(&s[0], i, dist8(w, qb[0]));
        d1 = row8(&s[1], i, dist8(w, qb[1]));
        d2 = row8(&s[2], i, dist8(w, qb[2]));
        d3 = row8(&s[3], i, dist8(w, qb[3]));
        cm = _mm512_cmplt_epu64_mask(
            _mm512_permutexvar_epi64(order, _mm512_min_epu64(_mm512_min_epu64(d0, d1), _mm512_min_epu64(d2, d3))),
            _mm512_cvtepu32_epi64(_mm256_loadu_si256((const __m256i *)(const void *)(cols->d + i))));
        if (!cm)
            continue;
        _mm512_storeu_si512((void *)d[0], d0);
        _mm512_storeu_si512((void *)d[1], d1);
        _mm512_storeu_si512((void *)d[2], d2);
        _mm512_storeu_si512((void *)d[3], d3);
        rows_cols(cols, i, cm, d);
    }
    for (r = 0; r < 4; r++) {
        uint32_t q0 = cols->q;
        cols->q = q0 + (uint32_t)r;
        epr_features_nn_scan_cols(&s[r], q[r], set, i, n, cols);
        cols->q = q0;
    }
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
