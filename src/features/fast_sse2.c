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

/* One body for both vector widths: W the intrinsics' infix ("" for SSE2,
 * 256 for AVX2), B the register bits, attr the function attributes. */
#define V(W, op) _mm##W##_##op
#define VT(B) __m##B##i

/* Circle pixel i of the pixels at x, offset by 128. */
#define DEFINE_CIRCLE(name, attr, W, B)                                                        \
    static attr VT(B) name(const uint8_t *const *r, int x, int i)                              \
    {                                                                                          \
        const uint8_t *p = r[k_circle[i][1]] + x + k_circle[i][0];                             \
        return V(W, xor_si##B)(V(W, loadu_si##B)((const VT(B) *)(const void *)p),              \
                               V(W, set1_epi8)((char)0x80));                                   \
    }

/* Lanes with 9 contiguous set masks among m[0..15] (circularly): runs of
 * 2, 4, 8, then 9. */
#define DEFINE_ANY_ARC9(name, attr, W, B)                                                      \
    static attr VT(B) name(const VT(B) m[16])                                                  \
    {                                                                                          \
        VT(B) a2[16], a4[16], any = V(W, setzero_si##B)();                                     \
        int i;                                                                                 \
        for (i = 0; i < 16; i++)                                                               \
            a2[i] = V(W, and_si##B)(m[i], m[(i + 1) & 15]);                                    \
        for (i = 0; i < 16; i++)                                                               \
            a4[i] = V(W, and_si##B)(a2[i], a2[(i + 2) & 15]);                                  \
        for (i = 0; i < 16; i++)                                                               \
            any = V(W, or_si##B)(any, V(W, and_si##B)(V(W, and_si##B)(a4[i], a4[(i + 4) & 15]), \
                                                      m[(i + 8) & 15]));                       \
        return any;                                                                            \
    }

/* The corner mask of the pixels x .. x + B / 8 - 1: the compass pixels
 * first (none passing: 0), then the rest; a polarity no lane of which
 * passed the compass test has no arc. */
#define DEFINE_FAST(name, attr, W, B, circle_, arc_)                                           \
    static attr uint32_t name(const uint8_t *const *r, int x, VT(B) t)                         \
    {                                                                                          \
        const VT(B) bias = V(W, set1_epi8)((char)0x80);                                        \
        VT(B) p = V(W, loadu_si##B)((const VT(B) *)(const void *)(r[0] + x)), c, b[16], d[16]; \
        VT(B) hi = V(W, xor_si##B)(V(W, adds_epu8)(p, t), bias);                               \
        VT(B) lo = V(W, xor_si##B)(V(W, subs_epu8)(p, t), bias), pb, pd;                       \
        int i;                                                                                 \
        for (i = 0; i < 16; i += 4) {                                                          \
            c = circle_(r, x, i);                                                              \
            b[i] = V(W, cmpgt_epi8)(c, hi);                                                    \
            d[i] = V(W, cmpgt_epi8)(lo, c);                                                    \
        }                                                                                      \
        pb = V(W, and_si##B)(V(W, or_si##B)(b[0], b[8]), V(W, or_si##B)(b[4], b[12]));         \
        pd = V(W, and_si##B)(V(W, or_si##B)(d[0], d[8]), V(W, or_si##B)(d[4], d[12]));         \
        if (!V(W, movemask_epi8)(V(W, or_si##B)(pb, pd)))                                      \
            return 0;                                                                          \
        for (i = 1; i < 16; i++) {                                                             \
            if (!(i & 3))                                                                      \
                continue;                                                                      \
            c = circle_(r, x, i);                                                              \
            b[i] = V(W, cmpgt_epi8)(c, hi);                                                    \
            d[i] = V(W, cmpgt_epi8)(lo, c);                                                    \
        }                                                                                      \
        pb = V(W, movemask_epi8)(pb) ? arc_(b) : pb;                                           \
        pd = V(W, movemask_epi8)(pd) ? arc_(d) : pd;                                           \
        return (uint32_t)V(W, movemask_epi8)(V(W, or_si##B)(pb, pd));                          \
    }

DEFINE_CIRCLE(circle, , , 128)
DEFINE_ANY_ARC9(any_arc9, , , 128)
/* 16-bit mask of the corners among pixels x .. x + 15. */
DEFINE_FAST(fast16, , , 128, circle, any_arc9)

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

DEFINE_CIRCLE(circle32, TA, 256, 256)
DEFINE_ANY_ARC9(any_arc9_32, TA, 256, 256)
DEFINE_FAST(fast32, TA, 256, 256, circle32, any_arc9_32)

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
