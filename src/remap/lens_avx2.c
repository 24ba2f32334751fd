/* AVX2 coordinate lists of a lens run (the quadratic of span_lens.c's
 * lens_run): the same integers as the portable stepping (sample_lens.c's
 * run_coords), in 64-bit lanes, so the SIMD kernels' gathers are not fed
 * by a scalar loop. Chosen with the plan's kernel (AVX2 or AVX-512: the
 * CPU has AVX2); the rest of the library stays built for the baseline. */
#include "remap_internal.h"

#if EPR_RM_HAVE_X86
#include <immintrin.h>

#define T2 __attribute__((target("avx2")))

/* Pixels t = 0..7 of axis i in two vectors of 4 int64 (closed form), and
 * their steps to t + 8: 8 d + (8 t + 28) dd. */
T2 static void lanes_init(const lens_run *r, int i, __m256i *x, __m256i *d)
{
    int64_t xv[8], dv[8];
    int t;
    for (t = 0; t < 8; t++) {
        const uint64_t u = (uint64_t)t;
        xv[t] = (int64_t)((uint64_t)r->x[i] + u * (uint64_t)r->d[i] + (u * (u - 1) / 2) * (uint64_t)r->dd[i]);
        dv[t] = (int64_t)(8u * (uint64_t)r->d[i] + (8u * u + 28u) * (uint64_t)r->dd[i]);
    }
    x[0] = _mm256_loadu_si256((const __m256i *)(const void *)xv);
    x[1] = _mm256_loadu_si256((const __m256i *)(const void *)(xv + 4));
    d[0] = _mm256_loadu_si256((const __m256i *)(const void *)dv);
    d[1] = _mm256_loadu_si256((const __m256i *)(const void *)(dv + 4));
}

/* Bits 16..47 of the 8 lanes (x[0] then x[1]), minus b. */
T2 static __m256i pack16(const __m256i *x, __m256i b)
{
    const __m256i idx = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
    __m256i a = _mm256_permutevar8x32_epi32(_mm256_srli_epi64(x[0], 16), idx);
    __m256i c = _mm256_permutevar8x32_epi32(_mm256_srli_epi64(x[1], 16), idx);
    return _mm256_sub_epi32(_mm256_permute2x128_si256(a, c, 0x20), b);
}

T2 void epr_rm_lens_coords_avx2(const lens_run *r, int32_t *xs, int32_t *ys)
{
    const __m256i b = _mm256_set1_epi32((int32_t)((uint32_t)SAFE << 16));
    const __m256i ddx = _mm256_set1_epi64x((int64_t)((uint64_t)r->dd[0] * 64u));
    const __m256i ddy = _mm256_set1_epi64x((int64_t)((uint64_t)r->dd[1] * 64u));
    __m256i x[2], dx[2], y[2], dy[2];
    int g, h;
    lanes_init(r, 0, x, dx);
    lanes_init(r, 1, y, dy);
    for (g = 0; g < r->L; g += 8) {
        _mm256_storeu_si256((__m256i *)(void *)(xs + g), pack16(x, b));
        _mm256_storeu_si256((__m256i *)(void *)(ys + g), pack16(y, b));
        for (h = 0; h < 2; h++) {
            x[h] = _mm256_add_epi64(x[h], dx[h]);
            dx[h] = _mm256_add_epi64(dx[h], ddx);
            y[h] = _mm256_add_epi64(y[h], dy[h]);
            dy[h] = _mm256_add_epi64(dy[h], ddy);
        }
    }
}
#endif
