/* The nearest-neighbour scan with the x86-64 POPCNT instruction (taken at
 * run time when the CPU has it, see features_internal.h; the rest of the
 * library stays built for the baseline): the distances of the portable
 * SWAR count, so the same nearest, second-best and ties. */
#include "features_internal.h"

#if EPR_FEATURES_HAVE_POPCNT
#define TP __attribute__((target("popcnt")))

TP size_t epr_features_nearest_popcnt(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                      uint32_t *d2)
{
    size_t i, best = 0;
    uint32_t b1 = 257, b2 = 257;
    for (i = 0; i < n; i++) {
        uint64_t w[4];
        uint32_t d;
        memcpy(w, set[i].desc, sizeof w);
        d = (uint32_t)(__builtin_popcountll(q[0] ^ w[0]) + __builtin_popcountll(q[1] ^ w[1]) +
                       __builtin_popcountll(q[2] ^ w[2]) + __builtin_popcountll(q[3] ^ w[3]));
        if (d < b1) {
            b2 = b1;
            b1 = d;
            best = i;
        } else if (d < b2) {
            b2 = d;
        }
    }
    *d1 = b1;
    *d2 = b2;
    return best;
}
#else
/* Not built for this target: never called (epr_features_kernel_available). */
size_t epr_features_nearest_popcnt(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                   uint32_t *d2)
{
    (void)q; (void)set; (void)n;
    *d1 = 257;
    *d2 = 257;
    return 0;
}
#endif
