/* epirect fuzz targets — a tiny byte reader over the fuzzer's input and the
 * property check. Host only (libFuzzer, clang). */
#ifndef EPIRECT_FUZZ_UTIL_H
#define EPIRECT_FUZZ_UTIL_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* A property failure is a finding: trap, so libFuzzer saves the input. */
#include <stdio.h>
#define FUZZ_CHECK(cond) do { if (!(cond)) { fprintf(stderr, "FUZZ_CHECK failed: %s at %s:%d\n", #cond, __FILE__, __LINE__); __builtin_trap(); } } while (0)

typedef struct fuzz_bytes {
    const uint8_t *p;
    size_t n;
} fuzz_bytes;

/* Bytes run out as zeros, so every input decodes to something. */
static inline uint8_t fb_u8(fuzz_bytes *b)
{
    uint8_t v = 0;
    if (b->n > 0) {
        v = b->p[0];
        b->p++;
        b->n--;
    }
    return v;
}

static inline uint32_t fb_u32(fuzz_bytes *b)
{
    uint32_t v = 0;
    int i;
    for (i = 0; i < 4; i++)
        v = (v << 8) | fb_u8(b);
    return v;
}

/* Integer in [lo, hi]. */
static inline int fb_int(fuzz_bytes *b, int lo, int hi)
{
    uint32_t span = (uint32_t)(hi - lo) + 1u;
    uint32_t r = (span <= 256u) ? fb_u8(b) : fb_u32(b);
    return lo + (int)(r % span);
}

/* Uniform in [lo, hi] at 16-bit resolution. */
static inline double fb_unit(fuzz_bytes *b, double lo, double hi)
{
    uint32_t r = (uint32_t)fb_u8(b) << 8;
    r |= fb_u8(b);
    return lo + (hi - lo) * (double)r / 65535.0;
}

/* Any double bit pattern (NaN, Inf, subnormals, huge values included). */
static inline double fb_raw_double(fuzz_bytes *b)
{
    uint64_t u = (uint64_t)fb_u32(b) << 32;
    u |= fb_u32(b);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

/* A double that is usually ordinary and sometimes extreme: the fuzzer
 * picks the class with one byte. */
static inline double fb_double(fuzz_bytes *b, double lo, double hi)
{
    uint8_t k = fb_u8(b);
    if (k < 200)
        return fb_unit(b, lo, hi);
    if (k < 230)
        return fb_raw_double(b);
    switch (k % 6) {
    case 0: return 0.0;
    case 1: return -0.0;
    case 2: return 1e300;
    case 3: return -1e-300;
    case 4: return lo;
    default: return hi;
    }
}

/* xorshift32 for synthetic inputs, seeded from the fuzzer's bytes. */
static inline uint32_t fuzz_rng(uint32_t *s)
{
    uint32_t x = *s ? *s : 0x9e3779b9u;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *s = x;
    return x;
}

static inline double fuzz_rng_unit(uint32_t *s)
{
    return (double)(fuzz_rng(s) >> 8) / 16777216.0;
}

#endif
