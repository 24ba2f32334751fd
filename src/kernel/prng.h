/* kernel/prng.h: the library's one pseudo-random stream (internal,
 * unchecked): splitmix64, tiny, full period, good enough to draw samples.
 * Same seed, same stream on every target (64-bit integer arithmetic only). */
#ifndef EPR_KERNEL_PRNG_H
#define EPR_KERNEL_PRNG_H

#include <stddef.h>
#include <stdint.h>

typedef struct epr_k_prng { uint64_t s; } epr_k_prng;

/* The stream of a 32-bit seed (an odd multiplier and an offset, so that
 * nearby seeds start far apart). */
static inline void epr_k_prng_seed(epr_k_prng *r, uint32_t seed)
{
    r->s = (uint64_t)seed * 0xD1B54A32D192ED03ull + 0x8BB84B93962EACC9ull;
}

static inline uint64_t epr_k_prng_next(epr_k_prng *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* An index in [0, n), n > 0 (modulo: its bias is below n / 2^64). */
static inline size_t epr_k_prng_index(epr_k_prng *r, size_t n)
{
    return (size_t)(epr_k_prng_next(r) % (uint64_t)n);
}

/* A 32-bit LCG (Numerical Recipes' constants) for the plane samples of
 * the ambiguity verdict: the stream its verdicts were measured with
 * (tools/bench/MATCHER.md; with splitmix64 a chessboard verdict flips).
 * An index from the state's top 24 bits, so n at most 2^24. */
typedef struct epr_k_lcg { uint32_t s; } epr_k_lcg;

static inline size_t epr_k_lcg_index(epr_k_lcg *r, size_t n)
{
    r->s = r->s * 1664525u + 1013904223u;
    return (size_t)(r->s >> 8) % n;
}

#endif
