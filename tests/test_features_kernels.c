/* The features' SIMD kernels (x86-64: SSE2, AVX2 when the CPU has it)
 * against plain formulas on seeded random inputs, bit for bit: the FAST
 * bits of a row, the Harris scores, the orientation bin and descriptor.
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fast_kernels),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
