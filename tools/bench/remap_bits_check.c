/* Check of the remap's integer helpers (src/remap/span_int.c) and of the
 * double generator's divide-free step (src/remap/span_double.c):
 *   recip_refine(w, guess)   |1 - w r 2^-117| < 2^-50.9 for w in
 *                            [2^55, 2^61 + 2^45), from near and wild guesses
 *   mulhi_u64(a, b)          floor(a b 2^-64), against exact 128-bit
 *                            products (GCC/Clang unsigned __int128)
 *   rm_div_round(d, len)     floor(d / len + 1/2)
 *   step_fix16(d, n, n, inv) with to_fix16(d / n) of the plain double code
 * over random and boundary inputs. `meson test` runs it with 2 million
 * cases, with and without __int128 (remap_bits, remap_bits_no_int128); the
 * default count takes several seconds. By hand, from the top of the tree:
 *   cc -O2 -std=c99 -ffp-contract=off -Iinclude tools/bench/remap_bits_check.c -lm -o /tmp/bits_check
 *   /tmp/bits_check [millions of cases, default 20]
 * and again with -DEPR_REMAP_NO_INT128 for the 32-bit-limb mulhi_u64 that
 * 32-bit targets (Cortex-M) use.
 * Exit status 0 when every case agrees. */
#include "../../src/remap/span_int.c"
#include "../../src/remap/span_double.c"

#include <stdio.h>
#include <stdlib.h>

static uint64_t g_state = 0x9e3779b97f4a7c15ull;

static uint64_t next(void)
{
    uint64_t z = (g_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static long g_bad;

/* the plain double code's to_fix16 */
static int32_t plain_fix16(double a)
{
    double t = a * 65536.0 + 0.5;
    int32_t i = (int32_t)t;
    return (double)i > t ? i - 1 : i;
}

static void check_step(double d, int n)
{
    int32_t got = step_fix16(d, n, n, 65536.0 / (double)n), want = plain_fix16(d / (double)n);
    if (got != want && ++g_bad <= 10) printf("step(%.17g, %d) = %ld, want %ld\n", d, n, (long)got, (long)want);
}

__extension__ typedef unsigned __int128 u128;

static void check_recip_int(uint64_t w, uint64_t guess)
{
    uint64_t r = recip_refine(w, guess);
    u128 p = (u128)w * r, one = (u128)1 << 117, e = p > one ? p - one : one - p;
    /* 2^-50.9 2^117 = 2^66.1 */
    if ((double)e >= 0x1p66 * 1.0717734625362931 && ++g_bad <= 10)
        printf("recip_refine(%llu, %llu) = %llu: |1 - w r| = 2^%.2f\n", (unsigned long long)w,
               (unsigned long long)guess, (unsigned long long)r, log2((double)e) - 117.0);
}

static void check_mulhi(uint64_t a, uint64_t b)
{
    uint64_t want = (uint64_t)(((u128)a * b) >> 64);
    if (mulhi_u64(a, b) != want && ++g_bad <= 10)
        printf("mulhi(%llu, %llu) wrong\n", (unsigned long long)a, (unsigned long long)b);
}

static void check_div_round(int32_t d, int32_t len)
{
    int32_t want = (int32_t)floor((double)d / len + 0.5);
    if (rm_div_round(d, len) != want && ++g_bad <= 10) printf("div_round(%ld, %ld) wrong\n", (long)d, (long)len);
}

static void check_int_case(uint64_t r)
{
    uint64_t w = ((uint64_t)1 << 55) + next() % (((uint64_t)1 << 61) + ((uint64_t)1 << 45) - ((uint64_t)1 << 55));
    double rel = ldexp((double)(int64_t)(r >> 11) / 4503599627370496.0 - 1.0, -(int)(next() % 60u));
    /* near guess: 2^117 / w (1 + rel), |rel| <= 1 */
    uint64_t g = (uint64_t)(ldexp(1.0, 117) / (double)w * (1.0 + rel * 0.125));
    check_recip_int(w, g);
    check_recip_int(w, next());
    if (r % 7 == 0) check_recip_int(((uint64_t)1 << 55) + (r % 3), 0);
    if (r % 7 == 1) check_recip_int(((uint64_t)1 << 61) + ((uint64_t)1 << 45) - 1 - (r % 3), ~(uint64_t)0);
    check_mulhi(r, next());
    check_mulhi(~(uint64_t)0 - (r & 255u), ~(uint64_t)0 - (next() & 255u));
    check_div_round((int32_t)(next() % 2147483521u) - 1073741760, 1 + (int32_t)(r % EPR_REMAP_MAX_SPAN));
}

int main(int argc, char **argv)
{
    long millions = argc > 1 ? atol(argv[1]) : 20, i, n = millions * 1000000L;
    for (i = 0; i < n; i++) {
        uint64_t r = next();
        int len = 1 + (int)(next() % EPR_REMAP_MAX_SPAN);
        /* steps: span-end differences in the clamped range, and exact multiples of 2^-17 */
        if (i % 2) check_step(((double)(int64_t)(r >> 11) / 4503599627370496.0 - 1.0) * 16000.0, len);
        else check_step((double)((int64_t)(r % 4294967296u) - 2147483648LL) / 131072.0 * len / 128.0, len);
        check_int_case(r);
    }
    printf("{\"cases\": %ld, \"mismatches\": %ld}\n", n, g_bad);
    return g_bad != 0;
}
