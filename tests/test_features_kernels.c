/* The features' SIMD kernels (x86-64: SSE2, AVX2 when the CPU has it)
 * against plain formulas on seeded random inputs, bit for bit: the FAST
 * bits of a row, the Harris scores, the orientation bin and descriptor,
 * the multi-query descriptor scan, guided matching's strip scan.
 * On other targets and in the portable build the kernels are stubs and
 * these tests check the portable code alone. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "../src/features/features_internal.h"
#include "../src/features/guided_internal.h"

#define KW 320          /* widest row of the random rows */
#define KROWS 31        /* rows of a random patch: +-15 about the middle */

static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s;
}

static int have_avx2(void)
{
    return epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2);
}

/* Random rows of one of four kinds: uniform noise, noise saturated at 0
 * and 255, 4x4 blocks (plateaus and ties), a smooth ramp with little noise. */
static void random_rows(uint32_t *seed, int kind, uint8_t img[KROWS][KW])
{
    int x, y;
    uint8_t block[KROWS / 4 + 1][KW / 4];
    for (y = 0; y <= KROWS / 4; y++)
        for (x = 0; x < KW / 4; x++)
            block[y][x] = (uint8_t)(lcg(seed) >> 24);
    for (y = 0; y < KROWS; y++)
        for (x = 0; x < KW; x++) {
            int v = (int)(lcg(seed) >> 24);
            if (kind == 1)
                v = v < 64 ? 0 : (v > 192 ? 255 : (v - 64) * 2);
            else if (kind == 2)
                v = block[y / 4][x / 4];
            else if (kind == 3)
                v = (x + 3 * y) / 2 + (v & 7);
            img[y][x] = (uint8_t)(v > 255 ? 255 : v);
        }
}

/* The FAST-9 segment test as written in features.h: 9 contiguous circle
 * pixels all brighter than p + t or all darker than p - t. */
static int plain_fast(const uint8_t *const *r, int x, int t)
{
    static const int cx[16] = {0, 1, 2, 3, 3, 3, 2, 1, 0, -1, -2, -3, -3, -3, -2, -1};
    static const int cy[16] = {-3, -3, -2, -1, 0, 1, 2, 3, 3, 3, 2, 1, 0, -1, -2, -3};
    int p = r[0][x], start, k, sign;
    for (sign = -1; sign <= 1; sign += 2)
        for (start = 0; start < 16; start++) {
            for (k = 0; k < 9; k++) {
                int v = r[cy[(start + k) % 16]][x + cx[(start + k) % 16]];
                if (!(sign > 0 ? v > p + t : v < p - t))
                    break;
            }
            if (k == 9)
                return 1;
        }
    return 0;
}

/* Pixels [16, end) of bits against the plain test (0 outside the border). */
static void check_fast_bits(const uint8_t *const *r, int w, int t, const uint8_t *bits, int end)
{
    int x;
    for (x = 16; x < end; x++) {
        int want = x >= EPR_FEATURES_BORDER && x < w - EPR_FEATURES_BORDER ? plain_fast(r, x, t) : 0;
        int got = (bits[x >> 3] >> (x & 7)) & 1;
        if (want != got)
            fail_msg("FAST bit of x = %d (w %d, t %d): %d, want %d", x, w, t, got, want);
    }
}

static void test_fast_kernels(void **state)
{
    static uint8_t img[KROWS][KW];
    const uint8_t *rows[7];
    uint8_t bits[KW / 8 + 8];
    uint32_t seed = 99u;
    int trial, k, avx2 = have_avx2(), done = 0, corners = 0;
    (void)state;
    for (trial = 0; trial < 600; trial++) {
        int w = 38 + (int)(lcg(&seed) % (KW - 38 + 1)), t = 1 + (int)(lcg(&seed) % 60), x, end;
        if (trial % 7 == 0)
            t = 1 + (int)(lcg(&seed) % 254);   /* saturating thresholds too */
        random_rows(&seed, trial % 4, img);
        for (k = 0; k < 7; k++)
            rows[k] = img[k];
        memset(bits, 0, sizeof bits);
        end = epr_features_fast_sse2(rows + 3, 16, w, t, bits);
        check_fast_bits(rows + 3, w, t, bits, end);
        if (avx2) {
            memset(bits, 0, sizeof bits);
            x = epr_features_fast_avx2(rows + 3, 16, w, t, bits);
            assert_true(EPR_FEATURES_HAVE_SSE2 ? x > 16 || w < 16 + 35 : x == 16);
            end = epr_features_fast_sse2(rows + 3, x, w, t, bits);
            check_fast_bits(rows + 3, w, t, bits, end);
        }
        done += end - 16;
        for (x = 16; x < end; x++)
            corners += (bits[x >> 3] >> (x & 7)) & 1;
    }
    printf("FAST kernels: %d pixels, %d corners, SSE2%s = the plain test\n", done, corners,
           avx2 ? " and AVX2" : "");
    if (EPR_FEATURES_HAVE_SSE2)
        assert_true(corners > 2000 && done > 50000);
}

/* The Harris response as written in detect.c: the 7x7 sums of the
 * central differences' products, det - trace^2 / 16 (integer). */
static int64_t plain_harris(const uint8_t *const *r, int x, int32_t *col_a, int j)
{
    int64_t a = 0, b = 0, d = 0;
    int dx, dy;
    for (dy = -3; dy <= 3; dy++)
        for (dx = -3; dx <= 3; dx++) {
            int gx = r[dy][x + dx + 1] - r[dy][x + dx - 1], gy = r[dy + 1][x + dx] - r[dy - 1][x + dx];
            a += gx * gx;
            b += gx * gy;
            d += gy * gy;
            if (col_a && dx == j - x)
                col_a[0] += gx * gx, col_a[1] += gx * gy, col_a[2] += gy * gy;
        }
    return a * d - b * b - ((a + d) * (a + d) >> 4);
}

static void test_harris_kernels(void **state)
{
    static uint8_t img[KROWS][KW];
    const uint8_t *rows[9];
    uint32_t seed = 4242u;
    int trial, k, i, avx2 = have_avx2(), pos = 0, neg = 0;
    (void)state;
    for (trial = 0; trial < 3000; trial++) {
        int x0 = 4 + (int)(lcg(&seed) % (KW - 4 - 14 - 8));   /* reads x0 - 4 .. x0 + 13 */
        int64_t v[8];
        int32_t cs[3][8];
        random_rows(&seed, trial % 4, img);
        if (trial % 5 == 0)   /* the largest gradients: 0 / 255 stripes (edges: < 0) */
            for (k = 0; k < 9; k++)
                for (i = 0; i < KW; i++)
                    img[k][i] = (uint8_t)((((i + (trial / 5 % 2) * k) >> 1) & 1) ? 255 : 0);
        for (k = 0; k < 9; k++)
            rows[k] = img[k];
        if (EPR_FEATURES_HAVE_SSE2) {
            epr_features_harris_cols_sse2(rows + 4, x0, cs);
            for (i = 0; i < 8; i++) {
                int32_t want[3] = {0, 0, 0};
                (void)plain_harris(rows + 4, x0 + i, want, x0 + i);
                assert_int_equal(cs[0][i], want[0]);
                assert_int_equal(cs[1][i], want[1]);
                assert_int_equal(cs[2][i], want[2]);
            }
        }
        if (!avx2)
            continue;
        memset(v, 0xA5, sizeof v);
        epr_features_harris8_avx2(rows + 4, x0, v);
        for (i = 0; i < 8; i++) {
            int64_t want = plain_harris(rows + 4, x0 + i, NULL, 0);
            if (v[i] != want)
                fail_msg("Harris of x0 + %d (x0 %d, trial %d): %lld, want %lld", i, x0, trial, (long long)v[i],
                         (long long)want);
            pos += want > 0;
            neg += want < 0;
        }
    }
    printf("Harris kernels: 3000 rows, SSE2 column sums%s = the plain sums (%d > 0, %d < 0)\n",
           avx2 ? " and AVX2 responses" : "", pos, neg);
    if (avx2)
        assert_true(pos > 1000 && neg > 500);
}

/* The descriptor kernels against the portable code (itself checked against
 * the plain whole-frame reference in test_features.c): the bin and the 256
 * bits, on patches of every kind and every bin. */
static void test_describe_kernels(void **state)
{
    static uint8_t img[KROWS][KW];
    const uint8_t *rows[KROWS];
    uint32_t seed = 777u;
    int trial, k, avx2 = have_avx2(), bins[EPR_FEATURES_ANGLE_BINS] = {0}, nbins = 0, ones = 0, ties = 0;
    (void)state;
    for (k = 0; k < KROWS; k++)
        rows[k] = img[k];
    for (trial = 0; trial < 1500; trial++) {
        int x = 16 + (int)(lcg(&seed) % (KW - 16 - 17));   /* reads x - 16 .. x + 16 */
        uint8_t want[EPR_FEATURES_DESC_BYTES], got[EPR_FEATURES_DESC_BYTES], bw, bg;
        random_rows(&seed, trial % 4, img);
        if (trial % 50 == 7 || trial % 50 == 9)   /* flat: m10 = m01 = 0, every bin ties */
            memset(img, trial % 50 == 7 ? 0 : 255, sizeof img);
        if (trial % 50 == 8 || trial % 50 == 10)   /* rows constant: m10 = 0, bins 7 and 8 tie */
            for (k = 0; k < KROWS; k++)
                memset(img[k], trial % 50 == 8 ? 8 * k : 240 - 8 * k, KW);
        if (trial % 3 == 0 && trial % 50 < 7)   /* a bright blob off centre: every orientation */
            for (k = 0; k < KROWS; k++) {
                int i, cy = 15 + (int)(lcg(&seed) % 17) - 8, cx = x + (int)(lcg(&seed) % 17) - 8;
                for (i = x - 16; i <= x + 16; i++)
                    if ((i - cx) * (i - cx) + (k - cy) * (k - cy) < 40)
                        img[k][i] = (uint8_t)(200 + (img[k][i] & 55));
            }
        bw = EPR_FEATURES_HAVE_SSE2 ? epr_features_describe_portable(rows + 15, x, want)
                                    : epr_features_describe(rows + 15, x, want);
        nbins += !bins[bw]++;
        if (trial % 50 >= 7 && trial % 50 <= 10) {   /* the first of the tied bins */
            assert_int_equal(bw, trial % 50 <= 8 ? (trial % 50 == 7 ? 0 : 7) : (trial % 50 == 9 ? 0 : 22));
            ties++;
        }
        for (k = 0; k < EPR_FEATURES_DESC_BYTES; k++)
            ones += __builtin_popcount(want[k]);
        if (EPR_FEATURES_HAVE_SSE2) {
            memset(got, 0xA5, sizeof got);
            bg = epr_features_describe_sse2(rows + 15, x, got);
            assert_int_equal(bg, bw);
            assert_memory_equal(got, want, sizeof want);
        }
        if (avx2) {
            memset(got, 0x5A, sizeof got);
            bg = epr_features_describe_avx2(rows + 15, x, got);
            assert_int_equal(bg, bw);
            assert_memory_equal(got, want, sizeof want);
        }
    }
    printf("describe kernels: 1500 patches, %d of %d bins, %d bits set; %s = portable\n", nbins,
           EPR_FEATURES_ANGLE_BINS, ones, avx2 ? "SSE2, AVX2" : (EPR_FEATURES_HAVE_SSE2 ? "SSE2" : "none"));
    assert_int_equal(nbins, EPR_FEATURES_ANGLE_BINS);
    assert_int_equal(ties, 4 * 30);
}

/* The disc's chord table against its rule: the largest c with c^2 + dy^2 <= r^2. */
static void test_chords(void **state)
{
    const int r = EPR_FEATURES_PATCH_RADIUS;
    int chord[EPR_FEATURES_PATCH_RADIUS + 1], dy;
    (void)state;
    epr_features_chords(chord);
    for (dy = 0; dy <= r; dy++) {
        assert_true(chord[dy] * chord[dy] + dy * dy <= r * r);
        assert_true((chord[dy] + 1) * (chord[dy] + 1) + dy * dy > r * r);
    }
}

/* The pyramid rows: the 2x2 box mean and the half-octave bilinear row
 * (features.h: 181/256 of the size, source position (x + 1/2) 2^24/181 -
 * 1/2 in 16.16) as plain formulas. */
static void test_pyramid_kernels(void **state)
{
    static uint8_t img[KROWS][KW];
    const int32_t step = (int32_t)((1L << 24) / 181);
    uint8_t d[KW];
    uint32_t seed = 31337u;
    int trial, x, avx2 = have_avx2(), box_done = 0, half_done = 0;
    (void)state;
    for (trial = 0; trial < 2000; trial++) {
        int sw = 1 + (int)(lcg(&seed) % KW), w = sw / 2, hw = (int)(((long)sw * 181) >> 8), fy = (int)(lcg(&seed) % 256);
        int n;
        random_rows(&seed, trial % 4, img);
        memset(d, 0, sizeof d);
        n = epr_features_box_row_sse2(img[0], img[1], w, d);
        assert_true(n <= w && (EPR_FEATURES_HAVE_SSE2 ? n > w - 8 : n == 0));
        for (x = 0; x < n; x++)
            assert_int_equal(d[x], (img[0][2 * x] + img[0][2 * x + 1] + img[1][2 * x] + img[1][2 * x + 1] + 2) >> 2);
        box_done += n;
        if (!avx2)
            continue;
        memset(d, 0, sizeof d);
        n = epr_features_half_row_avx2(img[0], img[1], fy, step / 2 - 32768, step, hw, sw, d);
        {   /* done: the groups of 8 whose every read (bytes ix .. ix + 3) is inside the row */
            int want = 0;
            while (want + 8 <= hw && (int)((((2L * (want + 7) + 1) * step / 2 - 32768) >> 16) + 3) < sw)
                want += 8;
            assert_int_equal(n, want);
            assert_true(n >= (hw - 16 > 0 ? hw - 16 : 0));
        }
        for (x = 0; x < n; x++) {
            long sx = (2L * x + 1) * step / 2 - 32768;
            int ix = (int)(sx >> 16), fx = (int)((sx >> 8) & 255), ix1 = ix + 1 < sw ? ix + 1 : ix;
            unsigned top = (unsigned)(img[0][ix] * (256 - fx) + img[0][ix1] * fx);
            unsigned bot = (unsigned)(img[1][ix] * (256 - fx) + img[1][ix1] * fx);
            assert_int_equal(d[x], (top * (unsigned)(256 - fy) + bot * (unsigned)fy + 32768u) >> 16);
        }
        half_done += n;
    }
    printf("pyramid kernels: %d box pixels (SSE2), %d half-octave pixels (%s) = the formulas\n", box_done,
           half_done, avx2 ? "AVX2" : "no AVX2 here");
}

/* Hamming distance written out: the bits of each byte's XOR, one by one. */
static uint32_t plain_hamming(const uint8_t *a, const uint8_t *b)
{
    uint32_t n = 0;
    int i, k;
    for (i = 0; i < EPR_FEATURES_DESC_BYTES; i++)
        for (k = 0; k < 8; k++)
            n += (uint32_t)(((a[i] ^ b[i]) >> k) & 1);
    return n;
}

/* epr_features_nearest_rows of every kernel (the AVX-512 one: 4 queries
 * per pass) against the scan written out (queries in order, candidates in
 * order; a row takes below its nearest or below its second best, a column
 * only strictly below its best): each query's nearest, distance and
 * second best, and the columns, on sets of near-copies of a few
 * descriptors (ties everywhere), every candidate count modulo 8, every
 * query count modulo 4, columns started at, below or above the distances
 * to come. */
static void test_rows_kernels(void **state)
{
    static epr_feature qs[23], set[150];
    static const int kernels[] = {EPR_FEATURES_KERNEL_PORTABLE, EPR_FEATURES_KERNEL_POPCNT,
                                  EPR_FEATURES_KERNEL_AVX2, EPR_FEATURES_KERNEL_AVX512};
    uint32_t seed = 777u;
    long pairs = 0;
    int trial, k, c;
    (void)state;
    for (trial = 0; trial < 600; trial++) {
        uint8_t base[3][EPR_FEATURES_DESC_BYTES];
        uint32_t wd[150], wi[150], cd0[150], ci0[150];
        size_t na = 1 + (size_t)trial % 23, n = (size_t)(trial / 23) % 150, i, j;
        epr_fnn want[23];
        for (i = 0; i < 3; i++)
            for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++) base[i][c] = (uint8_t)lcg(&seed);
        for (i = 0; i < na + n; i++) {   /* a base with a few bits changed, or (trial % 5 == 0) random */
            epr_feature *f = i < na ? &qs[i] : &set[i - na];
            for (c = 0; c < EPR_FEATURES_DESC_BYTES; c++)
                f->desc[c] = trial % 5 == 0 ? (uint8_t)lcg(&seed)
                                            : (uint8_t)(base[lcg(&seed) % 3][c] ^ (c < 3 ? lcg(&seed) % 4u : 0u));
        }
        for (j = 0; j < n; j++) {
            uint32_t h = plain_hamming(qs[0].desc, set[j].desc), r = lcg(&seed) % 4u;
            cd0[j] = r == 3 ? 257u : (h + r > 0 ? h + r - 1u : 0u);
            ci0[j] = 1000u + (uint32_t)j;
        }
        memcpy(wd, cd0, sizeof wd);
        memcpy(wi, ci0, sizeof wi);
        for (i = 0; i < na; i++) {   /* the scan written out */
            want[i].best = 0;
            want[i].d1 = want[i].d2 = 257;
            for (j = 0; j < n; j++) {
                uint32_t d = plain_hamming(qs[i].desc, set[j].desc);
                if (d < want[i].d1) {
                    want[i].d2 = want[i].d1;
                    want[i].d1 = d;
                    want[i].best = j;
                } else if (d < want[i].d2) {
                    want[i].d2 = d;
                }
                if (d < wd[j]) {
                    wd[j] = d;
                    wi[j] = 50u + (uint32_t)i;
                }
            }
        }
        for (k = 0; k < 4; k++) {
            uint32_t cd[150], ci[150];
            epr_fcols cols = {cd, ci, 0};
            epr_fnn got[23 + EPR_FEATURES_ROWS];
            size_t done = 0, r;
            if (!epr_features_kernel_available(kernels[k]))
                continue;
            memcpy(cd, cd0, sizeof cd);
            memcpy(ci, ci0, sizeof ci);
            while (done < na) {
                cols.q = 50u + (uint32_t)done;
                r = epr_features_nearest_rows(kernels[k], qs + done, na - done, set, n, got + done, &cols);
                assert_true(r >= 1 && r <= na - done);
                done += r;
            }
            for (i = 0; i < na; i++) {
                assert_int_equal(got[i].best, want[i].best);
                assert_int_equal(got[i].d1, want[i].d1);
                assert_int_equal(got[i].d2, want[i].d2);
            }
            assert_memory_equal(cd, wd, n * sizeof *cd);
            assert_memory_equal(ci, wi, n * sizeof *ci);
            pairs += (long)(na * n);
        }
        assert_int_equal(epr_features_nearest_rows(EPR_FEATURES_KERNEL_PORTABLE, qs, 0, set, n, want, NULL), 0);
    }
    printf("nearest rows: %ld query-candidate pairs over the kernels here (AVX-512 %s) = the scan written out\n",
           pairs, epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX512) ? "among them" : "not available");
}

#if EPR_FEATURES_HAVE_AVX2 && EPR_FEATURES_HAVE_AVX512
/* The band test of guided matching's strip scan written out (guided.c's
 * portable loop): entry (x, y), v = y when vi else x, is in when v is in
 * [lo, hi] and e^2 <= tl or e^2 <= t2 (l2 + b0^2 + b1^2). */
static int plain_in_band(const double *f, const double ln[6], double lo, double hi, int vi, float xf, float yf)
{
    double x = xf, y = yf, v = vi ? y : x, e = x * ln[0] + y * ln[1] + ln[2];
    double b0 = f[0] * x + f[3] * y + f[6], b1 = f[1] * x + f[4] * y + f[7];
    return !(v < lo) && !(v > hi) && (e * e <= ln[4] || e * e <= ln[5] * (ln[3] + b0 * b0 + b1 * b1));
}

/* e^2 and the denominator of entry (x, y) under the line ln and f. */
static void plain_terms(const double *f, const double ln[6], float xf, float yf, double *ee, double *den)
{
    double x = xf, y = yf, e = x * ln[0] + y * ln[1] + ln[2];
    double b0 = f[0] * x + f[3] * y + f[6], b1 = f[1] * x + f[4] * y + f[7];
    *ee = e * e;
    *den = ln[3] + b0 * b0 + b1 * b1;
}

typedef uint32_t (*strip_scan_fn)(const double *, const double *, double, double, int, const float *,
                                  const uint32_t *, uint32_t, uint32_t, uint32_t *, uint32_t);

/* epr_features_strip_scan_avx512 and _avx2 (when the CPU has them)
 * against the band test written out on seeded strips: the same candidates
 * in entry order after those already waiting, with ties planted (tl equal
 * to an entry's e^2, t2 making e^2 = t2 den as rounded, lo and hi equal
 * to entries' v) and every start and length modulo 8. */
static void strip_scan_kernel(strip_scan_fn scan, const char *name)
{
    static float pos[2 * 80];
    static uint32_t order[80], cand[80 + 16 + 8];
    uint32_t seed = 99u;
    long in = 0, out = 0;
    int trial;
    for (trial = 0; trial < 4000; trial++) {
        double f[9], ln[6], lo, hi, ee, den;
        uint32_t j0 = lcg(&seed) % 8u, n = lcg(&seed) % 41u, nc0 = lcg(&seed) % 4u, nc, k, want = nc0, p;
        int vi = trial & 1, i;
        for (i = 0; i < 9; i++) f[i] = ((double)(lcg(&seed) % 2001) - 1000.0) * (i % 3 == 2 ? 1e-3 : 1e-6);
        for (i = 0; i < 3; i++) ln[i] = ((double)(lcg(&seed) % 2001) - 1000.0) * (i == 2 ? 0.3 : 1e-3);
        ln[3] = ln[0] * ln[0] + ln[1] * ln[1];
        ln[5] = 0.25 + (double)(lcg(&seed) % 1000) / 100.0;
        ln[4] = ln[5] * ln[3];
        for (k = 0; k < j0 + n; k++) {   /* near the line: x random, y from it plus a little */
            double x = (double)(lcg(&seed) % 64000) / 100.0;
            pos[2 * k] = (float)x;
            pos[2 * k + 1] = (float)(-(ln[0] * x + ln[2]) / (ln[1] != 0.0 ? ln[1] : 1.0) +
                                     ((double)(lcg(&seed) % 2001) - 1000.0) / 200.0);
            order[k] = lcg(&seed);
        }
        lo = -1e9;
        hi = 1e9;
        if (n > 0) {
            p = j0 + lcg(&seed) % n;
            plain_terms(f, ln, pos[2 * p], pos[2 * p + 1], &ee, &den);
            if (trial % 4 == 0) ln[4] = ee;   /* the fast accept's edge */
            if (trial % 4 == 1) { ln[5] = ee / den; ln[4] = 0.5 * ln[5] * ln[3]; }   /* the full test's edge */
            if (trial % 4 == 2) {   /* lo and hi at entries' v */
                lo = pos[2 * p + vi];
                hi = pos[2 * (j0 + lcg(&seed) % n) + vi];
            }
        }
        for (k = 0; k < nc0; k++) cand[k] = 7u * k;
        nc = scan(f, ln, lo, hi, vi, pos, order, j0, j0 + n, cand, nc0);
        for (k = 0; k < nc0; k++) assert_int_equal(cand[k], 7u * k);
        for (k = j0; k < j0 + n; k++) {
            if (!plain_in_band(f, ln, lo, hi, vi, pos[2 * k], pos[2 * k + 1])) {
                out++;
                continue;
            }
            assert_true(want < nc);
            assert_int_equal(cand[want], order[k]);
            want++;
            in++;
        }
        assert_int_equal(nc, want);
    }
    printf("strip scan kernel %s: %ld entries in, %ld out = the band test written out\n", name, in, out);
    assert_true(in > 10000 && out > 10000);
}

#endif

static void test_strip_scan_kernels(void **state)
{
    (void)state;
#if EPR_FEATURES_HAVE_AVX2 && EPR_FEATURES_HAVE_AVX512
    if (epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX512))
        strip_scan_kernel(epr_features_strip_scan_avx512, "AVX-512");
    if (epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2))
        strip_scan_kernel(epr_features_strip_scan_avx2, "AVX2");
#endif
    printf("strip scan kernels: %s\n", epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2) ? "compared" : "none here");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fast_kernels),
        cmocka_unit_test(test_harris_kernels),
        cmocka_unit_test(test_describe_kernels),
        cmocka_unit_test(test_pyramid_kernels),
        cmocka_unit_test(test_chords),
        cmocka_unit_test(test_rows_kernels),
        cmocka_unit_test(test_strip_scan_kernels),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
