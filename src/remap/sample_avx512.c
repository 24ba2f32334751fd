/* AVX-512 interior samplers (avx512f/bw/vl/dq/vbmi, chosen at run time; the
 * rest of the library stays built for the baseline). The arithmetic is the
 * portable sampler's (sample.c), bit for bit:
 *   top = p00 (256 - fx) + p01 fx, bot likewise,
 *   out = (top 256 + (bot - top) fy + 32768) >> 16.
 * Taps: gathers are slow on some cores (tens of cycles each), so a group of
 * pixels whose taps lie within 64 bytes of three consecutive rows (small
 * zoom and turn: nearly every group) picks them with byte permutes from
 * three 64-byte row loads; any other group gathers. Row loads start at most
 * at the row's last 64 bytes; a gather near the row end reads from up to 2
 * bytes earlier and shifts; so no byte outside a source row is read. */
#include "remap_simd.h"

#if EPR_RM_HAVE_X86
#include <immintrin.h>

#define T512 __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx512vbmi")))

T512 static void fill16(int32_t x, int32_t y, int32_t dx, int32_t dy, int32_t n, int32_t *xs, int32_t *ys)
{
    const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    __m512i vx = _mm512_add_epi32(_mm512_set1_epi32(x), _mm512_mullo_epi32(iota, _mm512_set1_epi32(dx)));
    __m512i vy = _mm512_add_epi32(_mm512_set1_epi32(y), _mm512_mullo_epi32(iota, _mm512_set1_epi32(dy)));
    __m512i sx = _mm512_slli_epi32(_mm512_set1_epi32(dx), 4), sy = _mm512_slli_epi32(_mm512_set1_epi32(dy), 4);
    int32_t k;
    for (k = 0; k < n; k += 16) {
        _mm512_storeu_si512((void *)(xs + k), vx);
        _mm512_storeu_si512((void *)(ys + k), vy);
        vx = _mm512_add_epi32(vx, sx);
        vy = _mm512_add_epi32(vy, sy);
    }
}

/* The three 64-byte windows of rows ya, ya + 1, ya + 2 (or y1, the last
 * valid row) from byte xs of each. */
typedef struct windows {
    __m512i a, b, c;
} windows;

T512 static void load_windows(const simd_run *q, int32_t ya, int32_t xs, windows *w)
{
    const unsigned char *ra = q->r0 + (ya - q->y0) * q->stride + xs;
    int32_t yc = ya + 2 > q->y1 ? q->y1 : ya + 2;
    w->a = _mm512_loadu_si512((const void *)ra);
    w->b = _mm512_loadu_si512((const void *)(ra + q->stride));
    w->c = _mm512_loadu_si512((const void *)(ra + (yc - ya) * q->stride));
    /* the row after, which the next output row reads here: a cache miss
     * hidden now instead of a stall then */
    if (ya + 3 <= q->y1) {
        const char *rp = (const char *)(ra + 3 * q->stride);
        _mm_prefetch(rp, _MM_HINT_T0);
        _mm_prefetch(rp + 63, _MM_HINT_T0);
    }
}

/* Window start for byte columns bx of a group (first and last lane: bx0,
 * bx1) in a row of rb bytes: the lesser, moved left to keep 64 bytes. */
static int32_t window_start(int32_t bx0, int32_t bx1, int32_t rb)
{
    int32_t xs = bx0 < bx1 ? bx0 : bx1;
    return xs < rb - 64 ? xs : rb - 64;
}

/* ---- gray8: 16 pixels per group, 32-bit lanes ---- */

/* Horizontal taps as 16-bit pairs (p00 | p01 << 16, p10 | p11 << 16) by
 * permutes; 0 when some lane's taps are outside the windows. */
T512 static int g8_window(const simd_run *q, int32_t k, __m512i ix, __m512i iy, __m512i *pt, __m512i *pb)
{
    const __mmask64 even = 0x5555555555555555ull;
    int32_t xs = window_start(q->x[k] >> 16, q->x[k + 15] >> 16, q->sw);
    int32_t ya = (q->y[k] < q->y[k + 15] ? q->y[k] : q->y[k + 15]) >> 16;
    __m512i dx = _mm512_sub_epi32(ix, _mm512_set1_epi32(xs)), dy = _mm512_sub_epi32(iy, _mm512_set1_epi32(ya));
    __m512i idx;
    windows w;
    if (q->sw < 64) return 0;
    if (_mm512_cmpgt_epu32_mask(dx, _mm512_set1_epi32(62)) | _mm512_cmpgt_epu32_mask(dy, _mm512_set1_epi32(1)))
        return 0;
    load_windows(q, ya, xs, &w);
    idx = _mm512_add_epi32(_mm512_slli_epi32(dy, 6), dx);              /* <= 126 */
    idx = _mm512_add_epi32(_mm512_add_epi32(idx, _mm512_slli_epi32(idx, 16)), _mm512_set1_epi32(0x10000));
    *pt = _mm512_maskz_permutex2var_epi8(even, w.a, idx, w.b);
    *pb = _mm512_maskz_permutex2var_epi8(even, w.b, idx, w.c);
    return 1;
}

/* The same pairs by gathers (4 bytes read, 2 used). */
T512 static void g8_gather(const simd_run *q, __m512i ix, __m512i iy, __m512i *pt, __m512i *pb)
{
    __m512i xa = _mm512_min_epi32(ix, _mm512_set1_epi32(q->sw - 4));
    __m512i sh = _mm512_slli_epi32(_mm512_sub_epi32(ix, xa), 3);
    __m512i off = _mm512_add_epi32(_mm512_mullo_epi32(_mm512_sub_epi32(iy, _mm512_set1_epi32(q->y0)),
                                                      _mm512_set1_epi32(q->stride)), xa);
    __m512i a = _mm512_srlv_epi32(_mm512_i32gather_epi32(off, (const void *)q->r0, 1), sh);
    __m512i b = _mm512_srlv_epi32(_mm512_i32gather_epi32(off, (const void *)(q->r0 + q->stride), 1), sh);
    /* bytes 0, 1 of each lane to its two 16-bit halves */
    const __m512i ctl = _mm512_set4_epi32((int)0x800d800c, (int)0x80098008, (int)0x80058004, (int)0x80018000);
    *pt = _mm512_shuffle_epi8(a, ctl);
    *pb = _mm512_shuffle_epi8(b, ctl);
}

/* ---- gray16: 16 pixels per group, gathers ---- */

T512 static void gray16(const simd_run *q, unsigned char *ob)
{
    const __m512i m8 = _mm512_set1_epi32(255), m16 = _mm512_set1_epi32(0xffff), w256 = _mm512_set1_epi32(256);
    const __m512i y0 = _mm512_set1_epi32(q->y0), st = _mm512_set1_epi32(q->stride), half = _mm512_set1_epi32(32768);
    const unsigned char *r1 = q->r0 + q->stride;
    int32_t k;
    for (k = 0; k < q->n; k += 16) {
        __m512i vx = _mm512_loadu_si512((const void *)(q->x + k)), vy = _mm512_loadu_si512((const void *)(q->y + k));
        __m512i ix = _mm512_srli_epi32(vx, 16), iy = _mm512_srli_epi32(vy, 16);
        __m512i fx = _mm512_and_si512(_mm512_srli_epi32(vx, 8), m8);
        __m512i fy = _mm512_and_si512(_mm512_srli_epi32(vy, 8), m8);
        __m512i gx = _mm512_sub_epi32(w256, fx), gy = _mm512_sub_epi32(w256, fy);
        __m512i off = _mm512_add_epi32(_mm512_mullo_epi32(_mm512_sub_epi32(iy, y0), st), _mm512_slli_epi32(ix, 1));
        __m512i t = _mm512_i32gather_epi32(off, (const void *)q->r0, 1);
        __m512i b = _mm512_i32gather_epi32(off, (const void *)r1, 1);
        /* unsigned, as the portable sampler: at most 65535 * 65536 + 32768 */
        __m512i top = _mm512_add_epi32(_mm512_mullo_epi32(_mm512_and_si512(t, m16), gx),
                                       _mm512_mullo_epi32(_mm512_srli_epi32(t, 16), fx));
        __m512i bot = _mm512_add_epi32(_mm512_mullo_epi32(_mm512_and_si512(b, m16), gx),
                                       _mm512_mullo_epi32(_mm512_srli_epi32(b, 16), fx));
        __m512i acc = _mm512_add_epi32(_mm512_mullo_epi32(top, gy), _mm512_mullo_epi32(bot, fy));
        __m256i r = _mm512_cvtepi32_epi16(_mm512_srli_epi32(_mm512_add_epi32(acc, half), 16));
        if (q->n - k >= 16) _mm256_storeu_si256((__m256i *)(void *)(ob + 2 * k), r);
        else _mm256_mask_storeu_epi16(ob + 2 * k, (__mmask16)((1u << (q->n - k)) - 1u), r);
    }
}

/* ---- rgb8, rgba8: 8 pixels per group, 16-bit lanes, 4 per pixel ---- */

/* The vertical step needs 24 bits; it is split exactly as in sample.c's
 * staged sampler: with top = 256 th + tl, bot = 256 bh + bl,
 *   out = (H + (L >> 8) + 128) >> 8, H = (th << 8) + (bh - th) fy,
 *   L = (tl << 8) + (bl - tl) fy, every lane exact mod 2^16
 * (top = (t0 << 8) + (t1 - t0) fx likewise). */
T512 static __m512i lerp_c16(__m512i t0, __m512i t1, __m512i b0, __m512i b1, __m512i fx, __m512i fy)
{
    const __m512i m8 = _mm512_set1_epi16(255);
    __m512i top = _mm512_add_epi16(_mm512_slli_epi16(t0, 8), _mm512_mullo_epi16(_mm512_sub_epi16(t1, t0), fx));
    __m512i bot = _mm512_add_epi16(_mm512_slli_epi16(b0, 8), _mm512_mullo_epi16(_mm512_sub_epi16(b1, b0), fx));
    __m512i th = _mm512_srli_epi16(top, 8), bh = _mm512_srli_epi16(bot, 8);
    __m512i tl = _mm512_and_si512(top, m8), bl = _mm512_and_si512(bot, m8);
    __m512i hi = _mm512_add_epi16(_mm512_slli_epi16(th, 8), _mm512_mullo_epi16(_mm512_sub_epi16(bh, th), fy));
    __m512i lo = _mm512_add_epi16(_mm512_slli_epi16(tl, 8), _mm512_mullo_epi16(_mm512_sub_epi16(bl, tl), fy));
    hi = _mm512_add_epi16(_mm512_add_epi16(hi, _mm512_srli_epi16(lo, 8)), _mm512_set1_epi16(128));
    return _mm512_srli_epi16(hi, 8);
}

/* gray8, 32 pixels at once in 16-bit lanes (positions relative to the
 * window, 8.8), when all their taps lie in the windows of rows ya..ya + 2
 * (a small roll keeps 32 pixels within one row step); the arithmetic is
 * lerp_c16's. 0: not taken. */
T512 static int g8_window32(const simd_run *q, int32_t k, unsigned char *o)
{
    const __m512i ev = _mm512_set_epi16(62, 60, 58, 56, 54, 52, 50, 48, 46, 44, 42, 40, 38, 36, 34, 32,
                                        30, 28, 26, 24, 22, 20, 18, 16, 14, 12, 10, 8, 6, 4, 2, 0);
    const __mmask64 even = 0x5555555555555555ull;
    int32_t xs = window_start(q->x[k] >> 16, q->x[k + 31] >> 16, q->sw);
    int32_t ya = (q->y[k] < q->y[k + 31] ? q->y[k] : q->y[k + 31]) >> 16;
    __m512i bx = _mm512_set1_epi32((int32_t)((uint32_t)xs << 16)), by = _mm512_set1_epi32((int32_t)((uint32_t)ya << 16));
    __m512i x0 = _mm512_sub_epi32(_mm512_loadu_si512((const void *)(q->x + k)), bx);
    __m512i x1 = _mm512_sub_epi32(_mm512_loadu_si512((const void *)(q->x + k + 16)), bx);
    __m512i y0 = _mm512_sub_epi32(_mm512_loadu_si512((const void *)(q->y + k)), by);
    __m512i y1 = _mm512_sub_epi32(_mm512_loadu_si512((const void *)(q->y + k + 16)), by);
    __m512i lx = _mm512_set1_epi32((62 << 16) | 0xffff), ly = _mm512_set1_epi32((1 << 16) | 0xffff);
    __m512i qx, qy, ix, iy, idx, m8 = _mm512_set1_epi16(255), one = _mm512_set1_epi16(1);
    windows w;
    if (q->sw < 64) return 0;
    if (_mm512_cmpgt_epu32_mask(x0, lx) | _mm512_cmpgt_epu32_mask(x1, lx) | _mm512_cmpgt_epu32_mask(y0, ly) |
        _mm512_cmpgt_epu32_mask(y1, ly))
        return 0;
    load_windows(q, ya, xs, &w);
    qx = _mm512_permutex2var_epi16(_mm512_srli_epi32(x0, 8), ev, _mm512_srli_epi32(x1, 8));
    qy = _mm512_permutex2var_epi16(_mm512_srli_epi32(y0, 8), ev, _mm512_srli_epi32(y1, 8));
    ix = _mm512_srli_epi16(qx, 8);
    iy = _mm512_srli_epi16(qy, 8);
    idx = _mm512_add_epi16(_mm512_slli_epi16(iy, 6), ix);   /* <= 126 */
    {
        __m512i t0 = _mm512_maskz_permutex2var_epi8(even, w.a, idx, w.b);
        __m512i t1 = _mm512_maskz_permutex2var_epi8(even, w.a, _mm512_add_epi16(idx, one), w.b);
        __m512i b0 = _mm512_maskz_permutex2var_epi8(even, w.b, idx, w.c);
        __m512i b1 = _mm512_maskz_permutex2var_epi8(even, w.b, _mm512_add_epi16(idx, one), w.c);
        __m512i r = lerp_c16(t0, t1, b0, b1, _mm512_and_si512(qx, m8), _mm512_and_si512(qy, m8));
        _mm256_storeu_si256((__m256i *)(void *)o, _mm512_cvtepi16_epi8(r));
    }
    return 1;
}

T512 static void gray8(const simd_run *q, unsigned char *o)
{
    const __m512i m8 = _mm512_set1_epi32(255), half = _mm512_set1_epi32(32768), w256 = _mm512_set1_epi32(256);
    int32_t k;
    for (k = 0; k < q->n; k += 16) {
        if (q->n - k >= 32 && g8_window32(q, k, o + k)) {
            k += 16;   /* 32 done */
            continue;
        }
        {
        __m512i vx = _mm512_loadu_si512((const void *)(q->x + k)), vy = _mm512_loadu_si512((const void *)(q->y + k));
        __m512i ix = _mm512_srli_epi32(vx, 16), iy = _mm512_srli_epi32(vy, 16);
        __m512i fx = _mm512_and_si512(_mm512_srli_epi32(vx, 8), m8);
        __m512i fy = _mm512_and_si512(_mm512_srli_epi32(vy, 8), m8);
        __m512i wx = _mm512_add_epi32(_mm512_slli_epi32(fx, 16), _mm512_sub_epi32(w256, fx));
        __m512i pt, pb, top, bot, acc;
        __m128i r;
        if (!g8_window(q, k, ix, iy, &pt, &pb)) g8_gather(q, ix, iy, &pt, &pb);
        top = _mm512_madd_epi16(pt, wx);   /* p00 (256 - fx) + p01 fx, exact */
        bot = _mm512_madd_epi16(pb, wx);
        acc = _mm512_add_epi32(_mm512_slli_epi32(top, 8), _mm512_mullo_epi32(_mm512_sub_epi32(bot, top), fy));
        r = _mm512_cvtepi32_epi8(_mm512_srli_epi32(_mm512_add_epi32(acc, half), 16));
        if (q->n - k >= 16) _mm_storeu_si128((__m128i *)(void *)(o + k), r);
        else _mm_mask_storeu_epi8(o + k, (__mmask16)((1u << (q->n - k)) - 1u), r);
        }
    }
}

/* 16-bit lane 4 i + c of 8 pixels: the low word of 32-bit lane i of v
 * (8 lanes) plus c. */
T512 static __m512i spread4(__m256i v)
{
    const __m512i sel = _mm512_set_epi16(14, 14, 14, 14, 12, 12, 12, 12, 10, 10, 10, 10, 8, 8, 8, 8,
                                         6, 6, 6, 6, 4, 4, 4, 4, 2, 2, 2, 2, 0, 0, 0, 0);
    return _mm512_permutexvar_epi16(sel, _mm512_castsi256_si512(v));
}

/* Taps of 8 pixels (byte columns bx = C ix) as 16-bit lanes by permutes;
 * 0 when some lane's taps are outside the windows. */
T512 static int c_window(const simd_run *q, int32_t k, int C, __m256i bx, __m256i iy, __m512i *t)
{
    const __mmask64 even = 0x5555555555555555ull;
    const __m512i chan = _mm512_set4_epi32(0x00030002, 0x00010000, 0x00030002, 0x00010000);
    int32_t xs = window_start(C * (q->x[k] >> 16), C * (q->x[k + 7] >> 16), C * q->sw);
    int32_t ya = (q->y[k] < q->y[k + 7] ? q->y[k] : q->y[k + 7]) >> 16;
    __m256i dx = _mm256_sub_epi32(bx, _mm256_set1_epi32(xs)), dy = _mm256_sub_epi32(iy, _mm256_set1_epi32(ya));
    __m512i i0, i1, c = _mm512_set1_epi16((short)C);
    windows w;
    if (C * q->sw < 64) return 0;
    /* bytes dx .. dx + 2C - 1 of the window: dx <= 64 - 2C */
    if (_mm256_cmpgt_epu32_mask(dx, _mm256_set1_epi32(64 - 2 * C)) | _mm256_cmpgt_epu32_mask(dy, _mm256_set1_epi32(1)))
        return 0;
    load_windows(q, ya, xs, &w);
    i0 = _mm512_add_epi16(spread4(_mm256_add_epi32(_mm256_slli_epi32(dy, 6), dx)), chan);
    i1 = _mm512_add_epi16(i0, c);   /* C = 3: the padding lane may wrap; its result is unused */
    t[0] = _mm512_maskz_permutex2var_epi8(even, w.a, i0, w.b);
    t[1] = _mm512_maskz_permutex2var_epi8(even, w.a, i1, w.b);
    t[2] = _mm512_maskz_permutex2var_epi8(even, w.b, i0, w.c);
    t[3] = _mm512_maskz_permutex2var_epi8(even, w.b, i1, w.c);
    return 1;
}

/* The same by gathers: 8 bytes per pixel and row (near the row end from up
 * to 2 bytes earlier, then shifted), spread by byte shuffles. */
T512 static void c_gather(const simd_run *q, int C, __m256i bx, __m256i iy, __m512i *t)
{
    const __m512i sa = C == 3 ? _mm512_set4_epi32((int)0xffffff0a, (int)0xff09ff08, (int)0xffffff02, (int)0xff01ff00)
                              : _mm512_set4_epi32((int)0xff0bff0a, (int)0xff09ff08, (int)0xff03ff02, (int)0xff01ff00);
    const __m512i sb = C == 3 ? _mm512_set4_epi32((int)0xffffff0d, (int)0xff0cff0b, (int)0xffffff05, (int)0xff04ff03)
                              : _mm512_set4_epi32((int)0xff0fff0e, (int)0xff0dff0c, (int)0xff07ff06, (int)0xff05ff04);
    __m256i xa = _mm256_min_epi32(bx, _mm256_set1_epi32(C * q->sw - 8));
    __m512i sh = _mm512_cvtepu32_epi64(_mm256_slli_epi32(_mm256_sub_epi32(bx, xa), 3));
    __m256i off = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_sub_epi32(iy, _mm256_set1_epi32(q->y0)),
                                                      _mm256_set1_epi32(q->stride)), xa);
    __m512i a = _mm512_srlv_epi64(_mm512_i32gather_epi64(off, (const void *)q->r0, 1), sh);
    __m512i b = _mm512_srlv_epi64(_mm512_i32gather_epi64(off, (const void *)(q->r0 + q->stride), 1), sh);
    t[0] = _mm512_shuffle_epi8(a, sa);
    t[1] = _mm512_shuffle_epi8(a, sb);
    t[2] = _mm512_shuffle_epi8(b, sa);
    t[3] = _mm512_shuffle_epi8(b, sb);
}

/* Output byte j of 8 pixels: the low byte of 16-bit lane 4 (j / C) + j % C. */
static const unsigned char pack3[64] = {
    0, 2, 4, 8, 10, 12, 16, 18, 20, 24, 26, 28, 32, 34, 36, 40,
    42, 44, 48, 50, 52, 56, 58, 60, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
static const unsigned char pack4[64] = {
    0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30,
    32, 34, 36, 38, 40, 42, 44, 46, 48, 50, 52, 54, 56, 58, 60, 62,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};

/* Bits 8..15 of the 8 positions in p, in all four 16-bit lanes of each pixel. */
T512 static __m512i spread_weight(__m256i p)
{
    return _mm512_and_si512(spread4(_mm256_srli_epi32(p, 8)), _mm512_set1_epi16(255));
}

/* Output bytes of 16 RGB8 pixels from two lerp_c16 results (8 pixels each). */
static const unsigned char pack3x2[64] = {
    0, 2, 4, 8, 10, 12, 16, 18, 20, 24, 26, 28, 32, 34, 36, 40,
    42, 44, 48, 50, 52, 56, 58, 60, 64, 66, 68, 72, 74, 76, 80, 82,
    84, 88, 90, 92, 96, 98, 100, 104, 106, 108, 112, 114, 116, 120, 122, 124,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};

/* RGB8, 16 pixels from one set of windows when all their taps fit (c_window's
 * permutes for two groups of 8, one window set-up and one 48-byte store);
 * 0: not taken. */
T512 static int rgb16_window(const simd_run *q, int32_t k, unsigned char *o)
{
    const __mmask64 even = 0x5555555555555555ull;
    const __m512i chan = _mm512_set4_epi32(0x00030002, 0x00010000, 0x00030002, 0x00010000);
    const __m512i c3 = _mm512_set1_epi16(3);
    __m512i vx = _mm512_loadu_si512((const void *)(q->x + k)), vy = _mm512_loadu_si512((const void *)(q->y + k));
    __m512i ix = _mm512_srli_epi32(vx, 16), bx = _mm512_add_epi32(ix, _mm512_slli_epi32(ix, 1));
    int32_t xs = window_start(3 * (q->x[k] >> 16), 3 * (q->x[k + 15] >> 16), 3 * q->sw);
    int32_t ya = (q->y[k] < q->y[k + 15] ? q->y[k] : q->y[k + 15]) >> 16;
    __m512i dx = _mm512_sub_epi32(bx, _mm512_set1_epi32(xs));
    __m512i dy = _mm512_sub_epi32(_mm512_srli_epi32(vy, 16), _mm512_set1_epi32(ya));
    __m512i base, ia, ib, ta[4], tb[4], ra, rb;
    windows w;
    if (3 * q->sw < 64) return 0;
    if (_mm512_cmpgt_epu32_mask(dx, _mm512_set1_epi32(64 - 6)) | _mm512_cmpgt_epu32_mask(dy, _mm512_set1_epi32(1)))
        return 0;
    load_windows(q, ya, xs, &w);
    base = _mm512_add_epi32(_mm512_slli_epi32(dy, 6), dx);
    ia = _mm512_add_epi16(spread4(_mm512_castsi512_si256(base)), chan);
    ib = _mm512_add_epi16(spread4(_mm512_extracti64x4_epi64(base, 1)), chan);
    /* the padding lane of ia + 3, ib + 3 may wrap; its result is unused */
    ta[0] = _mm512_maskz_permutex2var_epi8(even, w.a, ia, w.b);
    ta[1] = _mm512_maskz_permutex2var_epi8(even, w.a, _mm512_add_epi16(ia, c3), w.b);
    ta[2] = _mm512_maskz_permutex2var_epi8(even, w.b, ia, w.c);
    ta[3] = _mm512_maskz_permutex2var_epi8(even, w.b, _mm512_add_epi16(ia, c3), w.c);
    tb[0] = _mm512_maskz_permutex2var_epi8(even, w.a, ib, w.b);
    tb[1] = _mm512_maskz_permutex2var_epi8(even, w.a, _mm512_add_epi16(ib, c3), w.b);
    tb[2] = _mm512_maskz_permutex2var_epi8(even, w.b, ib, w.c);
    tb[3] = _mm512_maskz_permutex2var_epi8(even, w.b, _mm512_add_epi16(ib, c3), w.c);
    ra = lerp_c16(ta[0], ta[1], ta[2], ta[3], spread_weight(_mm512_castsi512_si256(vx)),
                  spread_weight(_mm512_castsi512_si256(vy)));
    rb = lerp_c16(tb[0], tb[1], tb[2], tb[3], spread_weight(_mm512_extracti64x4_epi64(vx, 1)),
                  spread_weight(_mm512_extracti64x4_epi64(vy, 1)));
    ra = _mm512_permutex2var_epi8(ra, _mm512_loadu_si512((const void *)pack3x2), rb);
    _mm256_storeu_si256((__m256i *)(void *)o, _mm512_castsi512_si256(ra));
    _mm_storeu_si128((__m128i *)(void *)(o + 32), _mm512_extracti32x4_epi32(ra, 2));
    return 1;
}

T512 static void rgb_n(const simd_run *q, unsigned char *o, int C)
{
    const __m512i perm = _mm512_loadu_si512((const void *)(C == 3 ? pack3 : pack4));
    const __m256i cc = _mm256_set1_epi32(C);
    int32_t k;
    for (k = 0; k < q->n; k += 8) {
        __m256i vx = _mm256_loadu_si256((const __m256i *)(const void *)(q->x + k));
        __m256i vy = _mm256_loadu_si256((const __m256i *)(const void *)(q->y + k));
        __m256i bx = _mm256_mullo_epi32(_mm256_srli_epi32(vx, 16), cc), iy = _mm256_srli_epi32(vy, 16);
        int32_t cnt = q->n - k >= 8 ? 8 : q->n - k;
        __m512i t[4], r;
        if (C == 3 && q->n - k >= 16 && rgb16_window(q, k, o + 3 * k)) {
            k += 8;   /* 16 done */
            continue;
        }
        if (!c_window(q, k, C, bx, iy, t)) c_gather(q, C, bx, iy, t);
        r = lerp_c16(t[0], t[1], t[2], t[3], spread_weight(vx), spread_weight(vy));
        r = _mm512_permutexvar_epi8(perm, r);
        /* a whole 32-byte store when its C = 3 overhang (8 bytes) lands on
         * this run's own later pixels */
        if (k + (C == 3 ? 11 : 8) <= q->n) _mm256_storeu_si256((__m256i *)(void *)(o + C * k), _mm512_castsi512_si256(r));
        else _mm512_mask_storeu_epi8(o + C * k, (__mmask64)((1ull << (C * cnt)) - 1u), r);
    }
}

void epr_rm_fill_avx512(int32_t x, int32_t y, int32_t dx, int32_t dy, int32_t n, int32_t *xs, int32_t *ys)
{
    fill16(x, y, dx, dy, n, xs, ys);
}

int epr_rm_span_avx512(epr_remap_pixel_format fmt, const simd_run *q, unsigned char *o)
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
EPR_RM_NO_KERNEL(epr_rm_span_avx512)

void epr_rm_fill_avx512(int32_t x, int32_t y, int32_t dx, int32_t dy, int32_t n, int32_t *xs, int32_t *ys)
{
    (void)x; (void)y; (void)dx; (void)dy; (void)n; (void)xs; (void)ys;
}
#endif
