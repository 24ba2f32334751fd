/* AVX2 interior samplers (chosen at run time; the rest of the library stays
 * built for the baseline): taps by byte shuffles of row loads (gray8, when
 * they fit) or hardware gathers at 32-bit offsets,
 * the portable sampler's arithmetic bit for bit (sample.c):
 *   top = p00 (256 - fx) + p01 fx, bot likewise,
 *   out = (top 256 + (bot - top) fy + 32768) >> 16.
 * A gather reads 4 (gray8: 2 used) or 8 (rgb8: 6 used) bytes; near the row
 * end it reads from up to 2 bytes earlier and shifts, so no byte outside
 * the source row is read. Tail groups write through a small buffer. */
#include "remap_simd.h"

#if EPR_RM_HAVE_X86
#include <immintrin.h>
#include <string.h>

#define T2 __attribute__((target("avx2")))

/* Gathered 4-byte words at rows iy, iy + 1, byte column bx (8 lanes),
 * shifted so the taps start at byte 0. */
T2 static void gather32(const simd_run *q, __m256i bx, __m256i iy, int32_t rb, __m256i *a, __m256i *b)
{
    __m256i xa = _mm256_min_epi32(bx, _mm256_set1_epi32(rb - 4));
    __m256i sh = _mm256_slli_epi32(_mm256_sub_epi32(bx, xa), 3);
    __m256i off = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_sub_epi32(iy, _mm256_set1_epi32(q->y0)),
                                                      _mm256_set1_epi32(q->stride)), xa);
    *a = _mm256_srlv_epi32(_mm256_i32gather_epi32((const int *)(const void *)q->r0, off, 1), sh);
    *b = _mm256_srlv_epi32(_mm256_i32gather_epi32((const int *)(const void *)(q->r0 + q->stride), off, 1), sh);
}

/* A tail group's bytes. */
static void put_bytes(unsigned char *o, const void *v, size_t cnt) { memcpy(o, v, cnt); }

/* Gathers are slow on some cores, so a group of 8 pixels whose taps lie
 * within 16 bytes of three consecutive rows (small zoom and turn) takes
 * them as 16-bit pairs p0 | p1 << 16 by byte shuffles of three 16-byte row
 * loads (each starting at most at the row's last 16 bytes); 0 otherwise. */
T2 static int g8_window(const simd_run *q, int32_t k, __m256i ix, __m256i iy, __m256i *pt, __m256i *pb)
{
    int32_t x0 = q->x[k] >> 16, x1 = q->x[k + 7] >> 16, xs = x0 < x1 ? x0 : x1;
    int32_t ya = (q->y[k] < q->y[k + 7] ? q->y[k] : q->y[k + 7]) >> 16, yc;
    __m256i dx, dy, ok, idx, lower, wa, wb, wc;
    const unsigned char *ra;
    if (q->sw < 16) return 0;
    xs = xs < q->sw - 16 ? xs : q->sw - 16;
    dx = _mm256_sub_epi32(ix, _mm256_set1_epi32(xs));
    dy = _mm256_sub_epi32(iy, _mm256_set1_epi32(ya));
    ok = _mm256_and_si256(_mm256_cmpeq_epi32(_mm256_max_epu32(dx, _mm256_set1_epi32(14)), _mm256_set1_epi32(14)),
                          _mm256_cmpeq_epi32(_mm256_max_epu32(dy, _mm256_set1_epi32(1)), _mm256_set1_epi32(1)));
    if (_mm256_movemask_epi8(ok) != -1) return 0;
    ra = q->r0 + (ya - q->y0) * q->stride + xs;
    yc = ya + 2 > q->y1 ? q->y1 : ya + 2;
    wa = _mm256_broadcastsi128_si256(_mm_loadu_si128((const __m128i *)(const void *)ra));
    wb = _mm256_broadcastsi128_si256(_mm_loadu_si128((const __m128i *)(const void *)(ra + q->stride)));
    wc = _mm256_broadcastsi128_si256(_mm_loadu_si128((const __m128i *)(const void *)(ra + (yc - ya) * q->stride)));
    /* the row after: the next output row's taps (as in sample_avx512.c) */
    if (ya + 3 <= q->y1) _mm_prefetch((const char *)(ra + 3 * q->stride), _MM_HINT_T0);
    /* bytes 0, 2 of each lane: dx, dx + 1; bytes 1, 3 zeroed (bit 7) */
    idx = _mm256_or_si256(_mm256_add_epi32(dx, _mm256_slli_epi32(_mm256_add_epi32(dx, _mm256_set1_epi32(1)), 16)),
                          _mm256_set1_epi32((int)0x80008000));
    lower = _mm256_cmpeq_epi32(dy, _mm256_setzero_si256());   /* taps from the first row of the pair */
    *pt = _mm256_blendv_epi8(_mm256_shuffle_epi8(wb, idx), _mm256_shuffle_epi8(wa, idx), lower);
    *pb = _mm256_blendv_epi8(_mm256_shuffle_epi8(wc, idx), _mm256_shuffle_epi8(wb, idx), lower);
    return 1;
}

T2 static void gray8(const simd_run *q, unsigned char *o)
{
    const __m256i m8 = _mm256_set1_epi32(255), half = _mm256_set1_epi32(32768), w256 = _mm256_set1_epi32(256);
    const __m256i pair = _mm256_set_epi32((int)0x800d800c, (int)0x80098008, (int)0x80058004, (int)0x80018000,
                                          (int)0x800d800c, (int)0x80098008, (int)0x80058004, (int)0x80018000);
    const __m256i lo8 = _mm256_setr_epi32(0, 4, 1, 1, 1, 1, 1, 1);
    int32_t k;
    for (k = 0; k < q->n; k += 8) {
        __m256i vx = _mm256_loadu_si256((const __m256i *)(const void *)(q->x + k));
        __m256i vy = _mm256_loadu_si256((const __m256i *)(const void *)(q->y + k));
        __m256i fx = _mm256_and_si256(_mm256_srli_epi32(vx, 8), m8), fy = _mm256_and_si256(_mm256_srli_epi32(vy, 8), m8);
        __m256i wx = _mm256_add_epi32(_mm256_slli_epi32(fx, 16), _mm256_sub_epi32(w256, fx));
        __m256i ix = _mm256_srli_epi32(vx, 16), iy = _mm256_srli_epi32(vy, 16), a, b, top, bot, acc;
        __m128i r;
        if (!g8_window(q, k, ix, iy, &a, &b)) {
            gather32(q, ix, iy, q->sw, &a, &b);
            a = _mm256_shuffle_epi8(a, pair);
            b = _mm256_shuffle_epi8(b, pair);
        }
        top = _mm256_madd_epi16(a, wx);   /* p00 (256 - fx) + p01 fx */
        bot = _mm256_madd_epi16(b, wx);
        acc = _mm256_add_epi32(_mm256_slli_epi32(top, 8), _mm256_mullo_epi32(_mm256_sub_epi32(bot, top), fy));
        acc = _mm256_srli_epi32(_mm256_add_epi32(acc, half), 16);
        acc = _mm256_packus_epi16(_mm256_packus_epi32(acc, acc), acc);   /* bytes 0..3 of each half */
        r = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(acc, lo8));
        if (q->n - k >= 8) _mm_storel_epi64((__m128i *)(void *)(o + k), r);
        else {
            unsigned char t[16];
            _mm_storeu_si128((__m128i *)(void *)t, r);
            put_bytes(o + k, t, (size_t)(q->n - k));
        }
    }
}

T2 static void gray16(const simd_run *q, unsigned char *ob)
{
    const __m256i m8 = _mm256_set1_epi32(255), m16 = _mm256_set1_epi32(0xffff), w256 = _mm256_set1_epi32(256);
    const __m256i half = _mm256_set1_epi32(32768);
    int32_t k;
    for (k = 0; k < q->n; k += 8) {
        __m256i vx = _mm256_loadu_si256((const __m256i *)(const void *)(q->x + k));
        __m256i vy = _mm256_loadu_si256((const __m256i *)(const void *)(q->y + k));
        __m256i fx = _mm256_and_si256(_mm256_srli_epi32(vx, 8), m8), fy = _mm256_and_si256(_mm256_srli_epi32(vy, 8), m8);
        __m256i gx = _mm256_sub_epi32(w256, fx), gy = _mm256_sub_epi32(w256, fy);
        __m256i t, b, top, bot, acc;
        gather32(q, _mm256_slli_epi32(_mm256_srli_epi32(vx, 16), 1), _mm256_srli_epi32(vy, 16), 2 * q->sw, &t, &b);
        /* unsigned, as the portable sampler: at most 65535 * 65536 + 32768 */
        top = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_and_si256(t, m16), gx), _mm256_mullo_epi32(_mm256_srli_epi32(t, 16), fx));
        bot = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_and_si256(b, m16), gx), _mm256_mullo_epi32(_mm256_srli_epi32(b, 16), fx));
        acc = _mm256_add_epi32(_mm256_mullo_epi32(top, gy), _mm256_mullo_epi32(bot, fy));
        acc = _mm256_srli_epi32(_mm256_add_epi32(acc, half), 16);
        acc = _mm256_permute4x64_epi64(_mm256_packus_epi32(acc, acc), 0x08);
        if (q->n - k >= 8) _mm_storeu_si128((__m128i *)(void *)(ob + 2 * k), _mm256_castsi256_si128(acc));
        else {
            unsigned char t16[16];
            _mm_storeu_si128((__m128i *)(void *)t16, _mm256_castsi256_si128(acc));
            put_bytes(ob + 2 * k, t16, 2 * (size_t)(q->n - k));
        }
    }
}

/* rgb8 / rgba8: 4 pixels per group in 16-bit lanes, 4 per pixel (C = 3: the
 * fourth is padding). The vertical step is split exactly as in sample.c's
 * staged sampler: with top = 256 th + tl, bot = 256 bh + bl,
 *   out = (H + (L >> 8) + 128) >> 8, H = (th << 8) + (bh - th) fy,
 *   L = (tl << 8) + (bl - tl) fy, every lane exact mod 2^16. */
T2 static __m256i lerp_c16(__m256i t0, __m256i t1, __m256i b0, __m256i b1, __m256i fx, __m256i fy)
{
    const __m256i m8 = _mm256_set1_epi16(255);
    __m256i top = _mm256_add_epi16(_mm256_slli_epi16(t0, 8), _mm256_mullo_epi16(_mm256_sub_epi16(t1, t0), fx));
    __m256i bot = _mm256_add_epi16(_mm256_slli_epi16(b0, 8), _mm256_mullo_epi16(_mm256_sub_epi16(b1, b0), fx));
    __m256i th = _mm256_srli_epi16(top, 8), bh = _mm256_srli_epi16(bot, 8);
    __m256i tl = _mm256_and_si256(top, m8), bl = _mm256_and_si256(bot, m8);
    __m256i hi = _mm256_add_epi16(_mm256_slli_epi16(th, 8), _mm256_mullo_epi16(_mm256_sub_epi16(bh, th), fy));
    __m256i lo = _mm256_add_epi16(_mm256_slli_epi16(tl, 8), _mm256_mullo_epi16(_mm256_sub_epi16(bl, tl), fy));
    hi = _mm256_add_epi16(_mm256_add_epi16(hi, _mm256_srli_epi16(lo, 8)), _mm256_set1_epi16(128));
    return _mm256_srli_epi16(hi, 8);
}

/* Bits 8..15 of 4 positions, in the four 16-bit lanes of each pixel. */
T2 static __m256i spread_weight(__m128i p)
{
    const __m256i rep = _mm256_set_epi32((int)0x80088008, (int)0x80088008, (int)0x80008000, (int)0x80008000,
                                         (int)0x80088008, (int)0x80088008, (int)0x80008000, (int)0x80008000);
    return _mm256_shuffle_epi8(_mm256_cvtepu32_epi64(_mm_and_si128(_mm_srli_epi32(p, 8), _mm_set1_epi32(255))), rep);
}

T2 static void rgb_n(const simd_run *q, unsigned char *o, int C)
{
    const __m256i sa = C == 3 ? _mm256_set_epi32((int)0xffffff0a, (int)0xff09ff08, (int)0xffffff02, (int)0xff01ff00,
                                                 (int)0xffffff0a, (int)0xff09ff08, (int)0xffffff02, (int)0xff01ff00)
                              : _mm256_set_epi32((int)0xff0bff0a, (int)0xff09ff08, (int)0xff03ff02, (int)0xff01ff00,
                                                 (int)0xff0bff0a, (int)0xff09ff08, (int)0xff03ff02, (int)0xff01ff00);
    const __m256i sb = _mm256_add_epi8(sa, _mm256_set1_epi16((short)C));   /* padding lane: anything */
    /* result bytes: per half, 2 pixels' C channels packed at the bottom */
    const __m256i pk = C == 3 ? _mm256_set_epi32(-1, -1, (int)0xffff0c0a, (int)0x08040200, -1, -1, (int)0xffff0c0a, (int)0x08040200)
                              : _mm256_set_epi32(-1, -1, (int)0x0e0c0a08, (int)0x06040200, -1, -1, (int)0x0e0c0a08, (int)0x06040200);
    const __m128i cc = _mm_set1_epi32(C);
    int32_t k;
    for (k = 0; k < q->n; k += 4) {
        __m128i vx = _mm_loadu_si128((const __m128i *)(const void *)(q->x + k));
        __m128i vy = _mm_loadu_si128((const __m128i *)(const void *)(q->y + k));
        __m128i bx = _mm_mullo_epi32(_mm_srli_epi32(vx, 16), cc), iy = _mm_srli_epi32(vy, 16);
        __m128i xa = _mm_min_epi32(bx, _mm_set1_epi32(C * q->sw - 8));
        __m256i sh = _mm256_cvtepu32_epi64(_mm_slli_epi32(_mm_sub_epi32(bx, xa), 3));
        __m128i off = _mm_add_epi32(_mm_mullo_epi32(_mm_sub_epi32(iy, _mm_set1_epi32(q->y0)), _mm_set1_epi32(q->stride)), xa);
        __m256i a = _mm256_srlv_epi64(_mm256_i32gather_epi64((const long long *)(const void *)q->r0, off, 1), sh);
        __m256i b = _mm256_srlv_epi64(_mm256_i32gather_epi64((const long long *)(const void *)(q->r0 + q->stride), off, 1), sh);
        __m256i r = lerp_c16(_mm256_shuffle_epi8(a, sa), _mm256_shuffle_epi8(a, sb), _mm256_shuffle_epi8(b, sa),
                             _mm256_shuffle_epi8(b, sb), spread_weight(vx), spread_weight(vy));
        __m128i lo, hi, v;
        int32_t cnt = q->n - k >= 4 ? 4 : q->n - k;
        r = _mm256_shuffle_epi8(r, pk);
        lo = _mm256_castsi256_si128(r);
        hi = _mm256_extracti128_si256(r, 1);
        v = C == 3 ? _mm_or_si128(lo, _mm_slli_si128(hi, 6)) : _mm_unpacklo_epi64(lo, hi);
        /* 16 bytes at once when the C = 3 overhang lands on this run's own later pixels */
        if (k + (C == 3 ? 6 : 4) <= q->n) _mm_storeu_si128((__m128i *)(void *)(o + C * k), v);
        else {
            unsigned char t[16];
            _mm_storeu_si128((__m128i *)(void *)t, v);
            put_bytes(o + C * k, t, (size_t)C * (size_t)cnt);
        }
    }
}

int epr_rm_span_avx2(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o)
{
    switch (fmt) {
    case EPR_REMAP_PIX_GRAY8: gray8(q, o); return 1;
    case EPR_REMAP_PIX_RGB8: rgb_n(q, o, 3); return 1;
    case EPR_REMAP_PIX_RGBA8: rgb_n(q, o, 4); return 1;
    case EPR_REMAP_PIX_GRAY16: gray16(q, o); return 1;
    default: return 0;
    }
}

#else
EPR_RM_NO_KERNEL(epr_rm_span_avx2)
#endif
