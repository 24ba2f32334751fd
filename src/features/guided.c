/* Guided re-matching along the epipolar lines of a known F. */
#include <math.h>
#include <string.h>
#include "features_internal.h"
#include "kernel/sampson.h"

epr_status epr_features_guided_config_default(epr_features_guided_config *cfg)
{
    if (!cfg)
        return EPR_ERR_NULL;
    cfg->tolerance = 2.0;
    cfg->ratio = 0.8;
    cfg->max_distance = 64;
    return EPR_OK;
}

static epr_status guided_check(const epr_mat3 *F, const epr_feature *a, size_t na,
                               const epr_feature *b, size_t nb,
                               const epr_features_guided_config *in, epr_features_guided_config *c)
{
    size_t i;
    double fn = 0.0;
    if (!F || !a || !b)
        return EPR_ERR_NULL;
    if (na > EPR_FEATURES_MAX_FEATURES || nb > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    if (in)
        *c = *in;
    else
        epr_features_guided_config_default(c);
    for (i = 0; i < 9; i++) {
        if (!isfinite(F->m[i]))
            return EPR_ERR_NOT_FINITE;
        fn += F->m[i] * F->m[i];
    }
    if (!isfinite(c->tolerance) || !isfinite(c->ratio))
        return EPR_ERR_NOT_FINITE;
    if (!(fn > 0.0))
        return EPR_ERR_RANK;
    if (!(c->tolerance > 0.0) || !(c->ratio > 0.0 && c->ratio <= 1.0) || c->max_distance < 0 ||
        c->max_distance > 256)
        return EPR_ERR_ARG;
    return epr_features_positions_finite(a, na, b, nb);
}

/* Best and second-best Hamming distance from q to the b[j] within the band
 * (squared Sampson distance <= tol2, tested without a division) of q's
 * epipolar line; returns the best index, nb when none. */
static size_t band_nearest(const double *f, const epr_feature *q, const epr_feature *b, size_t nb,
                           double tol2, uint32_t *d1, uint32_t *d2)
{
    epr_k_epi t = epr_k_epi_terms(f, q->x, q->y, 0.0, 0.0);
    size_t j, best = nb;
    *d1 = 257;
    *d2 = 257;
    for (j = 0; j < nb; j++) {
        double x1 = b[j].x, y1 = b[j].y;
        uint32_t d;
        t.e = x1 * t.a0 + y1 * t.a1 + t.a2;
        t.b0 = f[0] * x1 + f[3] * y1 + f[6];
        t.b1 = f[1] * x1 + f[4] * y1 + f[7];
        if (!(t.e * t.e <= tol2 * epr_k_epi_den(&t)))
            continue;
        d = epr_features_hamming(q->desc, b[j].desc);
        if (d < *d1) {
            *d2 = *d1;
            *d1 = d;
            best = j;
        } else if (d < *d2) {
            *d2 = d;
        }
    }
    return best;
}

/* Add (i, j, d) to pairs[*n] (ordered by i): a right feature already
 * claimed keeps the lower distance (the earlier claim on a tie). */
static void claim(epr_features_pair *pairs, size_t *n, size_t capacity, uint32_t i, uint32_t j,
                  uint32_t d)
{
    size_t k;
    for (k = 0; k < *n && pairs[k].b != j; k++)
        ;
    if (k < *n) {
        if (d >= pairs[k].distance)
            return;
        memmove(&pairs[k], &pairs[k + 1], (*n - k - 1) * sizeof *pairs);
        (*n)--;
    } else if (*n == capacity) {
        return;
    }
    pairs[*n].a = i;
    pairs[*n].b = j;
    pairs[*n].distance = d;
    (*n)++;
}

epr_status epr_features_match_guided(const epr_mat3 *F, const epr_feature *a, size_t na,
                                     const epr_feature *b, size_t nb,
                                     const epr_features_guided_config *cfg, epr_match *m,
                                     epr_features_pair *pairs, size_t capacity, size_t *count)
{
    epr_features_guided_config c;
    size_t i, n = 0;
    double tol2;
    epr_status s;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    if (!pairs)
        return EPR_ERR_NULL;
    s = guided_check(F, a, na, b, nb, cfg, &c);
    if (s != EPR_OK)
        return s;
    tol2 = c.tolerance * c.tolerance;
    for (i = 0; i < na && capacity > 0; i++) {
        uint32_t d1, d2;
        size_t j = band_nearest(F->m, &a[i], b, nb, tol2, &d1, &d2);
        if (j == nb || d1 > (uint32_t)c.max_distance ||
            (d2 <= 256 && !((double)d1 < c.ratio * (double)d2)))
            continue;
        claim(pairs, &n, capacity, (uint32_t)i, (uint32_t)j, d1);
    }
    for (i = 0; m && i < n; i++) {
        m[i].x0 = a[pairs[i].a].x;
        m[i].y0 = a[pairs[i].a].y;
        m[i].x1 = b[pairs[i].b].x;
        m[i].y1 = b[pairs[i].b].y;
    }
    *count = n;
    return EPR_OK;
}
