/* The FAST-9 segment test of 16 pixels at a time with SSE2 (every x86-64
 * has it; see the switch in features_internal.h), 32 at a time with AVX2
 * (taken at run time when the CPU has it). The scalar test's
 * comparisons exactly: p + t and p - t saturate in 8 bits, where the
 * scalar's int thresholds are beyond any pixel value anyway (c > 255 and
 * c < 0 never hold), and the unsigned compares are signed ones on values
 * offset by 128. A 9-arc holds two neighbouring compass pixels (circle
 * pixels 0, 4, 8, 12): groups of 16 with none are skipped. */
#include "features_internal.h"

#if EPR_FEATURES_HAVE_SSE2
#include <emmintrin.h>

/* Circle pixel i (clockwise from 12 o'clock, Bresenham radius 3): dx, dy. */
static const int8_t k_circle[16][2] = {
    {0, -3}, {1, -3}, {2, -2}, {3, -1}, {3, 0}, {3, 1}, {2, 2}, {1, 3},
    {0, 3}, {-1, 3}, {-2, 2}, {-3, 1}, {-3, 0}, {-3, -1}, {-2, -2}, {-1, -3},
};

/* Circle pixels of the 16 pixels at x, offset by 128. */
static __m128i circle(const uint8_t *const *r, int x, int i)
{
    const __m128i bias = _mm_set1_epi8((char)0x80);
    const uint8_t *p = r[k_circle[i][1]] + x + k_circle[i][0];
    return _mm_xor_si128(_mm_loadu_si128((const __m128i *)(const void *)p), bias);
}

/* Lanes with 9 contiguous set masks among m[0..15] (circularly): runs of
 * 2, 4, 8, then 9. */
static __m128i any_arc9(const __m128i m[16])
{
    __m128i a2[16], a4[16], any = _mm_setzero_si128();
    int i;
    for (i = 0; i < 16; i++)
        a2[i] = _mm_and_si128(m[i], m[(i + 1) & 15]);
    for (i = 0; i < 16; i++)
        a4[i] = _mm_and_si128(a2[i], a2[(i + 2) & 15]);
    for (i = 0; i < 16; i++)
        any = _mm_or_si128(any, _mm_and_si128(_mm_and_si128(a4[i], a4[(i + 4) & 15]), m[(i + 8) & 15]));
    return any;
}

/* 16-bit mask of the corners among pixels x .. x + 15. */
static unsigned fast16(const uint8_t *const *r, int x, __m128i t)
{
    const __m128i bias = _mm_set1_epi8((char)0x80);
    __m128i p = _mm_loadu_si128((const __m128i *)(const void *)(r[0] + x)), c[16], b[16], d[16];
    __m128i hi = _mm_xor_si128(_mm_adds_epu8(p, t), bias), lo = _mm_xor_si128(_mm_subs_epu8(p, t), bias);
    __m128i pb, pd;
    int i;
    for (i = 0; i < 16; i += 4) {
        c[i] = circle(r, x, i);
        b[i] = _mm_cmpgt_epi8(c[i], hi);
        d[i] = _mm_cmpgt_epi8(lo, c[i]);
    }
    pb = _mm_and_si128(_mm_or_si128(b[0], b[8]), _mm_or_si128(b[4], b[12]));
    pd = _mm_and_si128(_mm_or_si128(d[0], d[8]), _mm_or_si128(d[4], d[12]));
    if (!_mm_movemask_epi8(_mm_or_si128(pb, pd)))
        return 0;
    for (i = 0; i < 16; i++) {
        if (!(i & 3))
            continue;
        c[i] = circle(r, x, i);
        b[i] = _mm_cmpgt_epi8(c[i], hi);
        d[i] = _mm_cmpgt_epi8(lo, c[i]);
    }
    /* a polarity no lane of which passed the compass test has no arc */
    pb = _mm_movemask_epi8(pb) ? any_arc9(b) : pb;
    pd = _mm_movemask_epi8(pd) ? any_arc9(d) : pd;
    return (unsigned)_mm_movemask_epi8(_mm_or_si128(pb, pd));
}

/* Bits of the pixels [x, x + n) outside [EPR_FEATURES_BORDER, w - EPR_FEATURES_BORDER) cleared from m. */
static uint32_t border_mask(uint32_t m, int x, int n, int w)
{
    const int B = EPR_FEATURES_BORDER;
    if (x < B)
        m &= ~0u << (B - x);
    if (x + n > w - B)
        m &= w - B - x > 0 ? (1u << (w - B - x)) - 1u : 0u;
    return m;
}

int epr_features_fast_sse2(const uint8_t *const *r, int x, int w, int t, uint8_t *bits)
{
    const __m128i tv = _mm_set1_epi8((char)t);
    for (; x + 19 <= w; x += 16) {
        uint32_t m = border_mask(fast16(r, x, tv), x, 16, w);
        bits[x >> 3] = (uint8_t)m;
        bits[(x >> 3) + 1] = (uint8_t)(m >> 8);
    }
    return x;
}

#if EPR_FEATURES_HAVE_AVX2
#include <immintrin.h>

#define TA __attribute__((target("avx2")))

static TA __m256i circle32(const uint8_t *const *r, int x, int i)
{
    const __m256i bias = _mm256_set1_epi8((char)0x80);
    const uint8_t *p = r[k_circle[i][1]] + x + k_circle[i][0];
    return _mm256_xor_si256(_mm256_loadu_si256((const __m256i *)(const void *)p), bias);
}

/* any_arc9 on 32 lanes. */
static TA __m256i any_arc9_32(const __m256i m[16])
{
    __m256i a2[16], a4[16], any = _mm256_setzero_si256();
    int i;
    for (i = 0; i < 16; i++)
        a2[i] = _mm256_and_si256(m[i], m[(i + 1) & 15]);
    for (i = 0; i < 16; i++)
        a4[i] = _mm256_and_si256(a2[i], a2[(i + 2) & 15]);
    for (i = 0; i < 16; i++)
        any = _mm256_or_si256(any, _mm256_and_si256(_mm256_and_si256(a4[i], a4[(i + 4) & 15]), m[(i + 8) & 15]));
    return any;
}

/* fast16 on the 32 pixels at x. */
static TA uint32_t fast32(const uint8_t *const *r, int x, __m256i t)
{
    const __m256i bias = _mm256_set1_epi8((char)0x80);
    __m256i p = _mm256_loadu_si256((const __m256i *)(const void *)(r[0] + x)), c, b[16], d[16];
    __m256i hi = _mm256_xor_si256(_mm256_adds_epu8(p, t), bias), lo = _mm256_xor_si256(_mm256_subs_epu8(p, t), bias);
    __m256i pb, pd;
    int i;
    for (i = 0; i < 16; i += 4) {
        c = circle32(r, x, i);
        b[i] = _mm256_cmpgt_epi8(c, hi);
        d[i] = _mm256_cmpgt_epi8(lo, c);
    }
    pb = _mm256_and_si256(_mm256_or_si256(b[0], b[8]), _mm256_or_si256(b[4], b[12]));
    pd = _mm256_and_si256(_mm256_or_si256(d[0], d[8]), _mm256_or_si256(d[4], d[12]));
    if (!_mm256_movemask_epi8(_mm256_or_si256(pb, pd)))
        return 0;
    for (i = 0; i < 16; i++) {
        if (!(i & 3))
            continue;
        c = circle32(r, x, i);
        b[i] = _mm256_cmpgt_epi8(c, hi);
        d[i] = _mm256_cmpgt_epi8(lo, c);
    }
    /* a polarity no lane of which passed the compass test has no arc */
    pb = _mm256_movemask_epi8(pb) ? any_arc9_32(b) : pb;
    pd = _mm256_movemask_epi8(pd) ? any_arc9_32(d) : pd;
    return (uint32_t)_mm256_movemask_epi8(_mm256_or_si256(pb, pd));
}

TA int epr_features_fast_avx2(const uint8_t *const *r, int x, int w, int t, uint8_t *bits)
{
    const __m256i tv = _mm256_set1_epi8((char)t);
    for (; x + 35 <= w; x += 32) {
        uint32_t m = border_mask(fast32(r, x, tv), x, 32, w);
        memcpy(bits + (x >> 3), &m, sizeof m);   /* little-endian: byte k, pixels x + 8 k .. */
    }
    return x;
}
#else
int epr_features_fast_avx2(const uint8_t *const *r, int x, int w, int t, uint8_t *bits)
{
    (void)r; (void)w; (void)t; (void)bits;
    return x;
}
#endif
#else
/* Not built for this target: no pixel done. */
int epr_features_fast_sse2(const uint8_t *const *r, int x, int w, int t, uint8_t *bits)
{
    (void)r; (void)w; (void)t; (void)bits;
    return x;
}

int epr_features_fast_avx2(const uint8_t *const *r, int x, int w, int t, uint8_t *bits)
{
    (void)r; (void)w; (void)t; (void)bits;
    return x;
}
#endif
