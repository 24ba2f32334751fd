/* Whether matches made without F (descriptor matches) support it beyond
 * chance: see epr_features_verify in features.h.
 * Why the chance of another match's right point, not the band's share of
 * the image: on rig_dev (a chessboard whose corners match look-alike
 * corners) the wrong F of `epirect match --max 800` has 23 of 99
 * descriptor matches within 1 px, 40 times what the band's share of the
 * image gives, as many as right F do; against the other right points it
 * is 5 times chance. Why RATIO 16: over the tries of match at --max 300..
 * 4000 on rig_dev the wrong F reach 1.0-6.9 (14.8 for one that the plane
 * test refuses anyway); the right F of 145 synthetic runs (48 chessboard
 * seeds, the other scenes of tools/bench/match_scenes.py, --coarse 0 and
 * 800) 34 or more, books 52; 16 is about their geometric middle. */
#include <math.h>
#include "epirect/features.h"
#include "features_internal.h"
#include "kernel/sampson.h"

/* Whether (x0, y0) <-> (x1, y1) lies within threshold px (Sampson) of F. */
static int within(const epr_mat3 *F, double x0, double y0, double x1, double y1, double t2)
{
    epr_k_epi t = epr_k_epi_terms(F->m, x0, y0, x1, y1);
    return epr_k_sampson2_inl(t.e, epr_k_epi_den(&t)) <= t2;
}

static epr_status verify_check(const epr_mat3 *F, const epr_match *m, size_t n, double threshold,
                               const epr_features_support *out)
{
    size_t i;
    double fn = 0.0;
    if (!F || !out || (!m && n > 0))
        return EPR_ERR_NULL;
    if (n > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    if (epr_features_F_norm2(F, &fn) != EPR_OK)
        return EPR_ERR_NOT_FINITE;
    if (!isfinite(threshold))
        return EPR_ERR_NOT_FINITE;
    for (i = 0; i < n; i++)
        if (!isfinite(m[i].x0) || !isfinite(m[i].y0) || !isfinite(m[i].x1) || !isfinite(m[i].y1))
            return EPR_ERR_NOT_FINITE;
    if (!(threshold > 0.0))
        return EPR_ERR_ARG;
    if (!(fn > 0.0))
        return EPR_ERR_RANK;
    return n < EPR_FEATURES_SUPPORT_MIN ? EPR_ERR_TOO_FEW_MATCHES : EPR_OK;
}

epr_status epr_features_verify(const epr_mat3 *F, const epr_match *m, size_t n, double threshold,
                               epr_features_support *out)
{
    size_t i, j, k = 0, hits = 0, pairs = 0;
    size_t s = n > EPR_FEATURES_SUPPORT_SAMPLE ? EPR_FEATURES_SUPPORT_SAMPLE : n;
    double t2 = threshold * threshold;
    epr_status st = verify_check(F, m, n, threshold, out);
    if (st != EPR_OK)
        return st;
    for (i = 0; i < n; i++)
        k += (size_t)within(F, m[i].x0, m[i].y0, m[i].x1, m[i].y1, t2);
    /* Chance: each sampled left point against the other sampled matches'
     * right points. Look-alike features (a repeated pattern) matched at
     * random land in a wrong F's band about as often as their own match
     * does, so this rate, not the band's share of the image, is the one to
     * beat. Strided samples: at most SAMPLE^2 tests whatever n. */
    for (i = 0; i < s; i++) {
        const epr_match *a = &m[i * n / s];
        for (j = 0; j < s; j++) {
            const epr_match *b = &m[j * n / s];
            if (i == j)
                continue;
            hits += (size_t)within(F, a->x0, a->y0, b->x1, b->y1, t2);
            pairs++;
        }
    }
    out->inliers = k;
    out->chance = (double)n * (double)hits / (double)pairs;
    return (double)k >= EPR_FEATURES_SUPPORT_RATIO * out->chance && k >= EPR_FEATURES_SUPPORT_MIN
               ? EPR_OK
               : EPR_ERR_PLANAR;
}
