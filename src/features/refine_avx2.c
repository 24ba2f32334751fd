/* The refinement's alignment pass with AVX2 (taken at run time when the
 * CPU has it, see features_internal.h): 8 template pixels per step, the
 * two pixels of each bilinear row read by one 32-bit gather (the upper
 * row at its left pixel, the lower one two bytes before it, so that no
 * read leaves the rows the samples use). The same float operations in
 * the same order as epr_features_lk_sums, lane for lane: the same bits.
 * One loop; the last group of 8 masked after it. And the template's
 * kernels (samples, gradients, sums, lane reduction), the same way. */
#include "features_internal.h"

#if EPR_FEATURES_HAVE_AVX2
#include <immintrin.h>

#define TA __attribute__((target("avx2")))

/* The pass's constants: the warp, the origin, the pivot, the row pitch,
 * the image at the samples' upper and lower reads. */
typedef struct pass_k {
    __m256 a0, a1, a2, a3, f0, f1, piv;
    __m256i stride;
    const int *base, *below;
} pass_k;

/* Pixels [i, i + 8) of the pass: their sums added into s; with masked,
 * the lanes at or past n add +0. */
static inline __attribute__((always_inline)) TA void pass8(const pass_k *k, const epr_flk_pass *q, int i,
                                                           int masked, __m256 *s)
{
    const __m256i byte = _mm256_set1_epi32(0xFF);
    const __m256 u = _mm256_loadu_ps(q->u + i), v = _mm256_loadu_ps(q->v + i);
    const __m256 x = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(k->a0, u), _mm256_mul_ps(k->a1, v)), k->f0);
    const __m256 y = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(k->a2, u), _mm256_mul_ps(k->a3, v)), k->f1);
    const __m256i ix = _mm256_cvttps_epi32(x), iy = _mm256_cvttps_epi32(y);
    const __m256 fx = _mm256_sub_ps(x, _mm256_cvtepi32_ps(ix)), fy = _mm256_sub_ps(y, _mm256_cvtepi32_ps(iy));
    const __m256i off = _mm256_add_epi32(_mm256_mullo_epi32(iy, k->stride), ix);
    const __m256i gt = _mm256_i32gather_epi32(k->base, off, 1), gb = _mm256_i32gather_epi32(k->below, off, 1);
    const __m256 p0 = _mm256_cvtepi32_ps(_mm256_and_si256(gt, byte));
    const __m256 p1 = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(gt, 8), byte));
    const __m256 q0 = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(gb, 16), byte));
    const __m256 q1 = _mm256_cvtepi32_ps(_mm256_srli_epi32(gb, 24));
    const __m256 a = _mm256_add_ps(p0, _mm256_mul_ps(fx, _mm256_sub_ps(p1, p0)));
    const __m256 b = _mm256_add_ps(q0, _mm256_mul_ps(fx, _mm256_sub_ps(q1, q0)));
    __m256 c = _mm256_sub_ps(_mm256_add_ps(a, _mm256_mul_ps(fy, _mm256_sub_ps(b, a))), k->piv), ex, ey;
    if (masked) {
        const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        c = _mm256_and_ps(c, _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(q->n - i), lane)));
    }
    ex = _mm256_mul_ps(_mm256_loadu_ps(q->gx + i), c);
    ey = _mm256_mul_ps(_mm256_loadu_ps(q->gy + i), c);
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

TA void epr_features_lk_sums_avx2(const epr_flk_pass *q, float acc[EPR_FLK_SUMS][8])
{
    __m256 s[EPR_FLK_SUMS];
    pass_k k;
    const int n = q->n, full = n & ~7;
    int i, j;
    k.a0 = _mm256_set1_ps(q->a[0]); k.a1 = _mm256_set1_ps(q->a[1]);
    k.a2 = _mm256_set1_ps(q->a[2]); k.a3 = _mm256_set1_ps(q->a[3]);
    k.f0 = _mm256_set1_ps(q->f[0]); k.f1 = _mm256_set1_ps(q->f[1]); k.piv = _mm256_set1_ps(q->piv);
    k.stride = _mm256_set1_epi32((int)q->stride);
    k.base = (const int *)(const void *)q->p;
    k.below = (const int *)(const void *)(q->p + q->stride - 2);
    for (j = 0; j < EPR_FLK_SUMS; j++)
        s[j] = _mm256_setzero_ps();
    for (i = 0; i < full; i += 8)
        pass8(&k, q, i, 0, s);
    if (i < n)
        pass8(&k, q, i, 1, s);
    for (j = 0; j < EPR_FLK_SUMS; j++)
        _mm256_storeu_ps(acc[j], s[j]);
}

/* 8 bilinear samples of the rows at p and p + st (weights fx, fy). */
static TA __m256 bilin8(const uint8_t *p, size_t st, __m256 fx, __m256 fy)
{
    const __m256 p0 = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(const void *)p)));
    const __m256 p1 = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(const void *)(p + 1))));
    const __m256 q0 = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(const void *)(p + st))));
    const __m256 q1 =
        _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(const void *)(p + st + 1))));
    const __m256 a = _mm256_add_ps(p0, _mm256_mul_ps(fx, _mm256_sub_ps(p1, p0)));
    const __m256 b = _mm256_add_ps(q0, _mm256_mul_ps(fx, _mm256_sub_ps(q1, q0)));
    return _mm256_add_ps(a, _mm256_mul_ps(fy, _mm256_sub_ps(b, a)));
}

/* Template pixels [i, i + 8) from the grid at c (the row's pixel at i). */
static TA void tpx8(const epr_flk_tmpl *t, const float *c, int side, int i, __m256 piv)
{
    const __m256 h = _mm256_set1_ps(0.5f);
    const __m256 gx = _mm256_mul_ps(h, _mm256_sub_ps(_mm256_loadu_ps(c + 1), _mm256_loadu_ps(c - 1)));
    const __m256 gy = _mm256_mul_ps(h, _mm256_sub_ps(_mm256_loadu_ps(c + side), _mm256_loadu_ps(c - side)));
    const __m256 wt = _mm256_loadu_ps(t->wt + i);
    _mm256_storeu_ps(t->tv + i, _mm256_sub_ps(_mm256_loadu_ps(c), piv));
    _mm256_storeu_ps(t->tgx + i, gx);
    _mm256_storeu_ps(t->tgy + i, gy);
    _mm256_storeu_ps(t->wgx + i, _mm256_mul_ps(wt, gx));
    _mm256_storeu_ps(t->wgy + i, _mm256_mul_ps(wt, gy));
}

/* epr_features_lk_tpx, 8 columns per step (the last step of a row
 * overlapping the one before: the same values again); rows under 8
 * wide by the portable code. */
TA float epr_features_lk_tpx_avx2(const epr_flk_tmpl *t)
{
    const int r = t->r, side = 2 * r + 3, w = 2 * r + 1;
    const __m256 fx = _mm256_set1_ps(t->fx), fy = _mm256_set1_ps(t->fy);
    __m256 piv;
    int u, v;
    if (w < 8)
        return epr_features_lk_tpx(t);
    for (v = 0; v < side; v++)
        for (u = 0;; u += 8) {
            u = u + 8 > side ? side - 8 : u;
            _mm256_storeu_ps(t->grid + v * side + u, bilin8(t->p + (size_t)v * t->stride + u, t->stride, fx, fy));
            if (u + 8 == side)
                break;
        }
    piv = _mm256_set1_ps(t->grid[(r + 1) * side + r + 1]);
    for (v = 0; v < w; v++)
        for (u = 0;; u += 8) {
            u = u + 8 > w ? w - 8 : u;
            tpx8(t, t->grid + (v + 1) * side + 1 + u, side, v * w + u, piv);
            if (u + 8 == w)
                break;
        }
    return t->grid[(r + 1) * side + r + 1];
}

#define ACC(j, x) s[j] = _mm256_add_ps(s[j], x)

/* epr_features_lk_tsums, 8 lanes per step. */
TA void epr_features_lk_tsums_avx2(const epr_flk_tmpl *t, float acc[EPR_FLK_TSUMS][8])
{
    __m256 s[EPR_FLK_TSUMS];
    int i, j;
    for (j = 0; j < EPR_FLK_TSUMS; j++)
        s[j] = _mm256_setzero_ps();
    for (i = 0; i < t->npad; i += 8) {
        const __m256 c = _mm256_loadu_ps(t->tv + i), gx = _mm256_loadu_ps(t->tgx + i);
        const __m256 gy = _mm256_loadu_ps(t->tgy + i), u = _mm256_loadu_ps(t->u + i), v = _mm256_loadu_ps(t->v + i);
        const __m256 wx = _mm256_loadu_ps(t->wgx + i), wy = _mm256_loadu_ps(t->wgy + i);
        const __m256 uu = _mm256_mul_ps(u, u), uv = _mm256_mul_ps(u, v), vv = _mm256_mul_ps(v, v);
        const __m256 cx = _mm256_mul_ps(gx, c), cy = _mm256_mul_ps(gy, c);
        __m256 p[3];
        p[0] = _mm256_mul_ps(gx, gx);
        p[1] = _mm256_mul_ps(gx, gy);
        p[2] = _mm256_mul_ps(gy, gy);
        ACC(0, c);
        ACC(1, _mm256_mul_ps(c, c));
        for (j = 0; j < 3; j++) {
            ACC(2 + 6 * j, p[j]);
            ACC(3 + 6 * j, _mm256_mul_ps(p[j], u));
            ACC(4 + 6 * j, _mm256_mul_ps(p[j], v));
            ACC(5 + 6 * j, _mm256_mul_ps(p[j], uu));
            ACC(6 + 6 * j, _mm256_mul_ps(p[j], uv));
            ACC(7 + 6 * j, _mm256_mul_ps(p[j], vv));
        }
        ACC(20, gx); ACC(21, _mm256_mul_ps(gx, u)); ACC(22, _mm256_mul_ps(gx, v));
        ACC(23, gy); ACC(24, _mm256_mul_ps(gy, u)); ACC(25, _mm256_mul_ps(gy, v));
        ACC(26, cx); ACC(27, _mm256_mul_ps(cx, u)); ACC(28, _mm256_mul_ps(cx, v));
        ACC(29, cy); ACC(30, _mm256_mul_ps(cy, u)); ACC(31, _mm256_mul_ps(cy, v));
        ACC(32, _mm256_mul_ps(wx, gx)); ACC(33, _mm256_mul_ps(wx, gy)); ACC(34, _mm256_mul_ps(wy, gy));
        ACC(35, wx); ACC(36, wy); ACC(37, _mm256_mul_ps(wx, c)); ACC(38, _mm256_mul_ps(wy, c));
    }
    for (j = 0; j < EPR_FLK_TSUMS; j++)
        _mm256_storeu_ps(acc[j], s[j]);
}

/* epr_features_lk_lanes, 4 rows per step: their lanes transposed, each
 * added in double in lane order. */
TA void epr_features_lk_lanes_avx2(float (*acc)[8], int rows, double *S)
{
    int j = 0, l;
    for (; j + 4 <= rows; j += 4) {
        const __m256 t0 = _mm256_unpacklo_ps(_mm256_loadu_ps(acc[j]), _mm256_loadu_ps(acc[j + 1]));
        const __m256 t1 = _mm256_unpackhi_ps(_mm256_loadu_ps(acc[j]), _mm256_loadu_ps(acc[j + 1]));
        const __m256 t2 = _mm256_unpacklo_ps(_mm256_loadu_ps(acc[j + 2]), _mm256_loadu_ps(acc[j + 3]));
        const __m256 t3 = _mm256_unpackhi_ps(_mm256_loadu_ps(acc[j + 2]), _mm256_loadu_ps(acc[j + 3]));
        __m256 c[4];   /* c[m]: lanes m (low half) and m + 4 (high half) of the 4 rows */
        __m256d sum = _mm256_setzero_pd();
        c[0] = _mm256_shuffle_ps(t0, t2, 0x44);
        c[1] = _mm256_shuffle_ps(t0, t2, 0xEE);
        c[2] = _mm256_shuffle_ps(t1, t3, 0x44);
        c[3] = _mm256_shuffle_ps(t1, t3, 0xEE);
        for (l = 0; l < 4; l++)
            sum = _mm256_add_pd(sum, _mm256_cvtps_pd(_mm256_castps256_ps128(c[l])));
        for (l = 0; l < 4; l++)
            sum = _mm256_add_pd(sum, _mm256_cvtps_pd(_mm256_extractf128_ps(c[l], 1)));
        _mm256_storeu_pd(S + j, sum);
    }
    for (; j < rows; j++) {
        S[j] = 0.0;
        for (l = 0; l < 8; l++)
            S[j] += acc[j][l];
    }
}
#else
/* Not built for this target (refine.c calls it only when it is). */
typedef int epr_features_no_avx2_refine;
#endif
