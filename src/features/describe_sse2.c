/* Orientation and descriptor with SSE2 (every x86-64; see the switch in
 * features_internal.h): the integers of describe.c's portable code, in
 * another order. The disc moments from rows dy and -dy together (same
 * chord), 8 columns per multiply-add; the 5x5 box means of the whole test
 * area once, (sum + 12) / 25 as (sum + 12) * 5243 >> 17 (exact for every
 * sum up to 25 * 255 + 12), then each test two byte loads. With AVX2
 * (epr_features_describe takes it when the CPU has it) 16 columns per
 * register for the moments and the box sums, and 8 tests per step: their
 * 16 offsets from the pattern, two 32-bit gathers from the table (the low
 * byte), one compare. */
#include "features_internal.h"

#if EPR_FEATURES_HAVE_SSE2
#include <emmintrin.h>

#define TR EPR_FEATURES_TEST_RADIUS
#define SIDE (2 * TR + 1)
#define MT_W 32   /* row stride of the mean table */

/* 32 pixels from p as four vectors of 8 16-bit values. */
static void widen32(const uint8_t *p, __m128i v[4])
{
    const __m128i z = _mm_setzero_si128();
    __m128i a = _mm_loadu_si128((const __m128i *)(const void *)p);
    __m128i b = _mm_loadu_si128((const __m128i *)(const void *)(p + 16));
    v[0] = _mm_unpacklo_epi8(a, z);
    v[1] = _mm_unpackhi_epi8(a, z);
    v[2] = _mm_unpacklo_epi8(b, z);
    v[3] = _mm_unpackhi_epi8(b, z);
}

static int32_t hsum32(__m128i v)
{
    v = _mm_add_epi32(v, _mm_shuffle_epi32(v, _MM_SHUFFLE(1, 0, 3, 2)));
    v = _mm_add_epi32(v, _mm_shuffle_epi32(v, _MM_SHUFFLE(2, 3, 0, 1)));
    return _mm_cvtsi128_si32(v);
}

/* The intensity centroid's bin over columns x - 16 .. x + 15 (dx = -16
 * has weight 0 and is outside every chord). */
static uint8_t orientation_bin(const uint8_t *const *rows, int x)
{
    const __m128i dx[4] = {_mm_setr_epi16(-16, -15, -14, -13, -12, -11, -10, -9),
                           _mm_setr_epi16(-8, -7, -6, -5, -4, -3, -2, -1),
                           _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7),
                           _mm_setr_epi16(8, 9, 10, 11, 12, 13, 14, 15)};
    const __m128i adx[4] = {_mm_setr_epi16(16, 15, 14, 13, 12, 11, 10, 9),
                            _mm_setr_epi16(8, 7, 6, 5, 4, 3, 2, 1),
                            _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7),
                            _mm_setr_epi16(8, 9, 10, 11, 12, 13, 14, 15)};
    int chord[EPR_FEATURES_PATCH_RADIUS + 1], dy, k;
    __m128i m10 = _mm_setzero_si128(), m01 = _mm_setzero_si128(), t[4], b[4];
    epr_features_chords(chord);
    widen32(rows[0] + x - 16, t);
    for (k = 0; k < 4; k++) {
        __m128i in = _mm_cmpgt_epi16(_mm_set1_epi16((short)(chord[0] + 1)), adx[k]);
        m10 = _mm_add_epi32(m10, _mm_madd_epi16(_mm_and_si128(t[k], in), dx[k]));
    }
    for (dy = 1; dy <= EPR_FEATURES_PATCH_RADIUS; dy++) {
        const __m128i c1 = _mm_set1_epi16((short)(chord[dy] + 1)), w = _mm_set1_epi16((short)dy);
        widen32(rows[-dy] + x - 16, t);
        widen32(rows[dy] + x - 16, b);
        for (k = 0; k < 4; k++) {
            __m128i in = _mm_cmpgt_epi16(c1, adx[k]);
            __m128i s = _mm_and_si128(_mm_add_epi16(b[k], t[k]), in);
            __m128i d = _mm_and_si128(_mm_sub_epi16(b[k], t[k]), in);
            m10 = _mm_add_epi32(m10, _mm_madd_epi16(s, dx[k]));
            m01 = _mm_add_epi32(m01, _mm_madd_epi16(d, w));
        }
    }
    return epr_features_bin_of(hsum32(m10), hsum32(m01));
}

/* The 5x5 box means of the test area: mt[(py + TR) * MT_W + px + TR]. */
static void box_means(const uint8_t *const *rows, int x, uint8_t *mt)
{
    static const int jo[4] = {0, 8, 16, SIDE - 8};   /* the last overlaps: same values */
    __m128i vs[SIDE][4], v[4], sub[4];
    const __m128i r12 = _mm_set1_epi16(12), m25 = _mm_set1_epi16(5243);
    const uint8_t *p = NULL;
    int i, j, k, x0 = x - TR - 2;
    for (j = 0; j < 4; j++)
        vs[0][j] = _mm_setzero_si128();
    for (k = -2; k <= 2; k++) {
        widen32(rows[-TR + k] + x0, v);
        for (j = 0; j < 4; j++)
            vs[0][j] = _mm_add_epi16(vs[0][j], v[j]);
    }
    for (i = 1; i < SIDE; i++) {
        widen32(rows[i - TR + 2] + x0, v);
        widen32(rows[i - TR - 3] + x0, sub);
        for (j = 0; j < 4; j++)
            vs[i][j] = _mm_sub_epi16(_mm_add_epi16(vs[i - 1][j], v[j]), sub[j]);
    }
    for (i = 0; i < SIDE; i++)
        for (j = 0; j < 4; j++) {
            __m128i s = r12;
            for (k = 0; k < 5; k++) {
                p = (const uint8_t *)(const void *)vs[i] + 2 * (jo[j] + k);
                s = _mm_add_epi16(s, _mm_loadu_si128((const __m128i *)(const void *)p));
            }
            s = _mm_srli_epi16(_mm_mulhi_epu16(s, m25), 1);
            _mm_storel_epi64((__m128i *)(void *)(mt + i * MT_W + jo[j]), _mm_packus_epi16(s, s));
        }
}

uint8_t epr_features_describe_sse2(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES])
{
    uint8_t mt[SIDE * MT_W];
    const uint8_t *c = mt + TR * MT_W + TR;
    uint8_t bin = orientation_bin(rows, x);
    const int8_t(*t)[4] = epr_features_pattern[bin];
    int i, k;
    box_means(rows, x, mt);
    for (i = 0; i < EPR_FEATURES_DESC_BYTES; i++, t += 8) {
        unsigned byte = 0;
        for (k = 0; k < 8; k++)
            byte |= (unsigned)(c[t[k][1] * MT_W + t[k][0]] < c[t[k][3] * MT_W + t[k][2]]) << k;
        desc[i] = (uint8_t)byte;
    }
    return bin;
}

#if EPR_FEATURES_HAVE_AVX2
#include <immintrin.h>

#define TA __attribute__((target("avx2")))
#if MT_W != 32
#error "tests_avx2 multiplies by MT_W with a shift by 5"
#endif

/* 16 pixels from p as 16-bit lanes. */
static TA __m256i widen16(const uint8_t *p)
{
    return _mm256_cvtepu8_epi16(_mm_loadu_si128((const __m128i *)(const void *)p));
}

/* The dot products m10 c + m01 s (64-bit) of the bins 4 g .. 4 g + 3
 * (n of them, the rest INT64_MIN). */
static TA __m256i dots4(int32_t m10, int32_t m01, int g, int n)
{
    const int16_t *cs = epr_features_bin_cs[4 * g];
    __m128i p = n == 4 ? _mm_loadu_si128((const __m128i *)(const void *)cs)
                       : _mm_loadl_epi64((const __m128i *)(const void *)cs);
    __m256i v = _mm256_cvtepi16_epi32(p);   /* c0 s0 c1 s1 ... */
    __m256i d = _mm256_add_epi64(_mm256_mul_epi32(v, _mm256_set1_epi32(m10)),
                                 _mm256_mul_epi32(_mm256_srli_epi64(v, 32), _mm256_set1_epi32(m01)));
    return n == 4 ? d : _mm256_blend_epi32(d, _mm256_set1_epi64x(INT64_MIN), 0xF0);
}

static TA __m256i max64(__m256i a, __m256i b)
{
    return _mm256_blendv_epi8(a, b, _mm256_cmpgt_epi64(b, a));
}

/* epr_features_bin_of, 4 bins per step: the largest dot product, then
 * the first bin that has it (the scalar argmax keeps the first too). */
#define BIN_GROUPS ((EPR_FEATURES_ANGLE_BINS + 3) / 4)
#if EPR_FEATURES_ANGLE_BINS % 4 != 2
#error "bin_of_avx2 takes the last group as 2 bins"
#endif
static TA uint8_t bin_of_avx2(int32_t m10, int32_t m01)
{
    __m256i d[BIN_GROUPS], m;
    int g, mask;
    for (g = 0; g < BIN_GROUPS; g++)
        d[g] = dots4(m10, m01, g, g == BIN_GROUPS - 1 ? 2 : 4);
    m = d[0];
    for (g = 1; g < BIN_GROUPS; g++)
        m = max64(m, d[g]);
    m = max64(m, _mm256_permute4x64_epi64(m, 0x4E));
    m = max64(m, _mm256_permute4x64_epi64(m, 0xB1));
    for (g = 0; g < BIN_GROUPS - 1; g++)   /* some lane holds m: the last group if no other */
        if (_mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpeq_epi64(d[g], m))))
            break;
    mask = _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpeq_epi64(d[g], m)));
    return (uint8_t)(4 * g + __builtin_ctz((unsigned)mask | 0x10u));
}

/* orientation_bin with 16 columns per register: columns x - 16 .. x - 1, then x .. x + 15. */
static TA uint8_t orientation_avx2(const uint8_t *const *rows, int x)
{
    const __m256i dx[2] = {_mm256_setr_epi16(-16, -15, -14, -13, -12, -11, -10, -9, -8, -7, -6, -5, -4, -3, -2, -1),
                           _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15)};
    const __m256i adx[2] = {_mm256_setr_epi16(16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1), dx[1]};
    int chord[EPR_FEATURES_PATCH_RADIUS + 1], dy, k;
    __m256i m10 = _mm256_setzero_si256(), m01 = _mm256_setzero_si256(), d[2];
    __m128i h10, h01;
    epr_features_chords(chord);
    for (k = 0; k < 2; k++) {
        __m256i in = _mm256_cmpgt_epi16(_mm256_set1_epi16((short)(chord[0] + 1)), adx[k]);
        m10 = _mm256_add_epi32(m10, _mm256_madd_epi16(_mm256_and_si256(widen16(rows[0] + x - 16 + 16 * k), in), dx[k]));
    }
    for (dy = 1; dy <= EPR_FEATURES_PATCH_RADIUS; dy++) {
        const __m256i c1 = _mm256_set1_epi16((short)(chord[dy] + 1)), w = _mm256_set1_epi16((short)dy);
        for (k = 0; k < 2; k++) {
            __m256i t = widen16(rows[-dy] + x - 16 + 16 * k), b = widen16(rows[dy] + x - 16 + 16 * k);
            __m256i in = _mm256_cmpgt_epi16(c1, adx[k]);
            m10 = _mm256_add_epi32(m10, _mm256_madd_epi16(_mm256_and_si256(_mm256_add_epi16(b, t), in), dx[k]));
            d[k] = _mm256_and_si256(_mm256_sub_epi16(b, t), in);
        }
        /* |b - t| <= 255: the two halves' sum fits 16 bits */
        m01 = _mm256_add_epi32(m01, _mm256_madd_epi16(_mm256_add_epi16(d[0], d[1]), w));
    }
    h10 = _mm_add_epi32(_mm256_castsi256_si128(m10), _mm256_extracti128_si256(m10, 1));
    h01 = _mm_add_epi32(_mm256_castsi256_si128(m01), _mm256_extracti128_si256(m01, 1));
    return bin_of_avx2(hsum32(h10), hsum32(h01));
}

/* Plus 12, the 5-column sums of columns o .. o + 15 (o: 0 or 11) from the
 * column sums x (columns 8-23) and v (columns 0-15 for o = 0, 16-31 for
 * o = 11), shifted in registers: a store and unaligned reloads would stall
 * on store forwarding. */
static TA __m256i sum5(__m256i v, __m256i x, __m256i r12, int o)
{
    __m256i s;
    if (o == 0) {
        s = _mm256_add_epi16(_mm256_add_epi16(v, _mm256_alignr_epi8(x, v, 2)), _mm256_alignr_epi8(x, v, 4));
        s = _mm256_add_epi16(s, _mm256_add_epi16(_mm256_alignr_epi8(x, v, 6), _mm256_alignr_epi8(x, v, 8)));
    } else {
        s = _mm256_add_epi16(_mm256_add_epi16(_mm256_alignr_epi8(v, x, 6), _mm256_alignr_epi8(v, x, 8)),
                             _mm256_alignr_epi8(v, x, 10));
        s = _mm256_add_epi16(s, _mm256_add_epi16(_mm256_alignr_epi8(v, x, 12), _mm256_alignr_epi8(v, x, 14)));
    }
    return _mm256_add_epi16(s, r12);
}

/* box_means with AVX2: the running column sums of the 32 columns from
 * x - TR - 2 in two registers, each row's 5-column sums of columns 0-15
 * and 11-26 (overlapping: the same values); columns 27-31 of the table
 * zero (the gathers read them, the tests do not). */
static TA void box_means_avx2(const uint8_t *const *rows, int x, uint8_t *mt)
{
    const __m256i r12 = _mm256_set1_epi16(12), m25 = _mm256_set1_epi16(5243);
    __m256i v[2], s[2], mid;
    int i, j, k, x0 = x - TR - 2;
    v[0] = v[1] = _mm256_setzero_si256();
    for (k = -2; k <= 2; k++)
        for (j = 0; j < 2; j++)
            v[j] = _mm256_add_epi16(v[j], widen16(rows[-TR + k] + x0 + 16 * j));
    for (i = 0; i < SIDE; i++) {
        if (i > 0)
            for (j = 0; j < 2; j++)
                v[j] = _mm256_sub_epi16(_mm256_add_epi16(v[j], widen16(rows[i - TR + 2] + x0 + 16 * j)),
                                        widen16(rows[i - TR - 3] + x0 + 16 * j));
        mid = _mm256_permute2x128_si256(v[0], v[1], 0x21);   /* columns 8-23 */
        s[0] = sum5(v[0], mid, r12, 0);
        s[1] = sum5(v[1], mid, r12, 11);
        for (j = 0; j < 2; j++)
            s[j] = _mm256_srli_epi16(_mm256_mulhi_epu16(s[j], m25), 1);
        s[0] = _mm256_permute4x64_epi64(_mm256_packus_epi16(s[0], s[1]), 0xD8);   /* columns 0-15, 11-26 */
        _mm_storel_epi64((__m128i *)(void *)(mt + i * MT_W + 24), _mm_setzero_si128());
        _mm_storeu_si128((__m128i *)(void *)(mt + i * MT_W), _mm256_castsi256_si128(s[0]));
        _mm_storeu_si128((__m128i *)(void *)(mt + i * MT_W + 11), _mm256_extracti128_si256(s[0], 1));
    }
}

/* The tests of pattern t on the mean table about c (every read inside
 * the table: offsets within +-TR rows and columns, 3 bytes past them). */
static TA void tests_avx2(const uint8_t *c, const int8_t (*t)[4], uint8_t desc[EPR_FEATURES_DESC_BYTES])
{
    const __m256i lo = _mm256_set1_epi32(0xFF), row = _mm256_set1_epi16(MT_W << 8 | 1);
    int i;
    for (i = 0; i < EPR_FEATURES_DESC_BYTES; i++, t += 8) {
        /* per test: px, py, qx, qy bytes of one 32-bit lane; px + 32 py and
         * qx + 32 qy (|.| <= 33 TR) as its two 16-bit halves */
        __m256i o = _mm256_maddubs_epi16(row, _mm256_loadu_si256((const __m256i *)(const void *)t));
        __m256i op = _mm256_srai_epi32(_mm256_slli_epi32(o, 16), 16), oq = _mm256_srai_epi32(o, 16);
        __m256i p = _mm256_and_si256(_mm256_i32gather_epi32((const int *)(const void *)c, op, 1), lo);
        __m256i q = _mm256_and_si256(_mm256_i32gather_epi32((const int *)(const void *)c, oq, 1), lo);
        desc[i] = (uint8_t)_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(q, p)));
    }
}

TA uint8_t epr_features_describe_avx2(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES])
{
    uint8_t mt[SIDE * MT_W], bin;
    box_means_avx2(rows, x, mt);   /* first: its stores drain while the moments are summed */
    bin = orientation_avx2(rows, x);
    tests_avx2(mt + TR * MT_W + TR, epr_features_pattern[bin], desc);
    return bin;
}
#else
uint8_t epr_features_describe_avx2(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES])
{
    (void)rows; (void)x; (void)desc;
    return 0;
}
#endif
#else
/* Not built for this target: never called (epr_features_describe). */
uint8_t epr_features_describe_sse2(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES])
{
    (void)rows; (void)x; (void)desc;
    return 0;
}

uint8_t epr_features_describe_avx2(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES])
{
    (void)rows; (void)x; (void)desc;
    return 0;
}
#endif
