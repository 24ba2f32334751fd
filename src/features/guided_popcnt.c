/* The Hamming distances of guided matching's band candidates with the
 * x86-64 POPCNT instruction (taken at run time when the CPU has it, see
 * features_internal.h): the same integers as the portable SWAR count. */
#include "guided_internal.h"

#if EPR_FEATURES_HAVE_POPCNT
__attribute__((target("popcnt"))) void epr_features_guided_take_popcnt(epr_fguided *s, const uint64_t q[4],
                                                                        const epr_feature *b, const uint32_t *idx,
                                                                        size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        uint64_t w[4];
        memcpy(w, b[idx[i]].desc, sizeof w);
        epr_features_guided_take(s, (uint32_t)(__builtin_popcountll(q[0] ^ w[0]) + __builtin_popcountll(q[1] ^ w[1]) +
                                               __builtin_popcountll(q[2] ^ w[2]) + __builtin_popcountll(q[3] ^ w[3])),
                                 idx[i]);
    }
}
#else
/* Not built for this target (guided.c calls it only when it is). */
typedef int epr_features_no_popcnt_guided;
#endif
