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
    epr_fnn s = {0, 257, 257};
    size_t i;
    for (i = 0; i < n; i++) {
        uint64_t w[4];
        memcpy(w, set[i].desc, sizeof w);
        epr_features_nn_take(&s, (uint32_t)(__builtin_popcountll(q[0] ^ w[0]) + __builtin_popcountll(q[1] ^ w[1]) +
                                            __builtin_popcountll(q[2] ^ w[2]) + __builtin_popcountll(q[3] ^ w[3])),
                             i);
    }
    *d1 = s.d1;
    *d2 = s.d2;
    return s.best;
}
#else
/* Not built for this target (match.c calls it only when it is). */
typedef int epr_features_no_popcnt_scan;
#endif
