/* 8-bit colour rows to gray for match (cli_gray.h): (77 R + 151 G + 28 B
 * + 128) >> 8, integers only, so every path gives the same bytes. */
#include "cli_gray.h"

#include <stddef.h>

/* The switch: on x86-64 with GCC or clang, the same loop compiled for
 * AVX2 too (the compiler vectorises the strided loads there, not with
 * SSE2) and chosen at run time; EPR_TOOL_NO_SIMD or elsewhere: the
 * portable loop only. */
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(EPR_TOOL_NO_SIMD)
#define CLI_GRAY_AVX2 1
#else
#define CLI_GRAY_AVX2 0
#endif

/* The loop, n channels per pixel (3 or 4: a constant stride once inlined). */
static inline void gray_loop(const unsigned char *row, unsigned char *d, int w, int n)
{
    int x;
    for (x = 0; x < w; x++) {
        const unsigned char *p = row + (size_t)x * (size_t)n;
        d[x] = (unsigned char)((77u * p[0] + 151u * p[1] + 28u * p[2] + 128u) >> 8);
    }
}

static void gray_portable(const unsigned char *row, unsigned char *d, int w, int n)
{
    if (n == 3) gray_loop(row, d, w, 3);
    else if (n == 4) gray_loop(row, d, w, 4);
    else gray_loop(row, d, w, n);
}

#if CLI_GRAY_AVX2
__attribute__((target("avx2"))) static void gray_avx2(const unsigned char *row, unsigned char *d, int w, int n)
{
    if (n == 3) gray_loop(row, d, w, 3);
    else if (n == 4) gray_loop(row, d, w, 4);
    else gray_loop(row, d, w, n);
}
#endif

int cli_gray_simd(void)
{
#if CLI_GRAY_AVX2
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
#else
    return 0;
#endif
}

void cli_gray_row(int simd, const unsigned char *row, unsigned char *d, int w, int channels)
{
#if CLI_GRAY_AVX2
    if (simd) {
        gray_avx2(row, d, w, channels);
        return;
    }
#endif
    (void)simd;
    gray_portable(row, d, w, channels);
}
