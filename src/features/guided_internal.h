/* Internal interface of guided matching (guided.c) and its POPCNT kernel
 * (guided_popcnt.c): the candidates of a band, taken in any order. */
#ifndef EPR_FEATURES_GUIDED_INTERNAL_H
#define EPR_FEATURES_GUIDED_INTERNAL_H

#include "features_internal.h"

/* The nearest candidate's index (none: the number of right features),
 * its distance and the second-best distance (257: none yet). */
typedef struct epr_fguided {
    uint32_t best, d1, d2;
} epr_fguided;

/* The update rule of a band: candidates come in any order, so a tie goes
 * to the lower index, and the result is that of any order. */
static inline void epr_features_guided_take(epr_fguided *s, uint32_t d, uint32_t j)
{
    if (d < s->d1 || (d == s->d1 && j < s->best)) {
        s->d2 = s->d1;
        s->d1 = d;
        s->best = j;
    } else if (d < s->d2) {
        s->d2 = d;
    }
}

/* guided_popcnt.c (x86-64 builds, the CPU having POPCNT): the right
 * features b[idx[0, n)] taken into s by their distance to the words q,
 * the distances of the portable SWAR count. */
void epr_features_guided_take_popcnt(epr_fguided *s, const uint64_t q[4], const epr_feature *b,
                                     const uint32_t *idx, size_t n);

/* guided_avx512.c (x86-64 builds, the CPU having AVX-512 F; see
 * features_internal.h): guided.c's strip scan (see there) on 8 entries
 * per step, the same candidates. */
uint32_t epr_features_strip_scan_avx512(const double *f, const double ln[6], double lo, double hi, int vi,
                                        const float *pos, const uint32_t *order, uint32_t j, uint32_t je,
                                        uint32_t *cand, uint32_t nc);
/* guided_avx2.c (x86-64 builds, the CPU having AVX2): the same on 4
 * entries per step. */
uint32_t epr_features_strip_scan_avx2(const double *f, const double ln[6], double lo, double hi, int vi,
                                      const float *pos, const uint32_t *order, uint32_t j, uint32_t je,
                                      uint32_t *cand, uint32_t nc);

#endif
