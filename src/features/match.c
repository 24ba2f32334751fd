/* Hamming nearest-neighbour matching with ratio test and mutual check. */
#include <math.h>
#include <string.h>
#include "features_internal.h"

epr_status epr_features_match_config_default(epr_features_match_config *cfg)
{
    if (!cfg)
        return EPR_ERR_NULL;
    cfg->ratio = 0.8;
    cfg->max_distance = 64;
    cfg->mutual = true;
    return EPR_OK;
}

/* Bits set in the XOR of two descriptors: four 64-bit words (memcpy: any
 * alignment; the count does not depend on byte order), SWAR popcount with
 * the byte counts of the four words summed (each byte at most 32), then
 * folded to 16-bit lanes so that 256 fits. */
uint32_t epr_features_hamming(const uint8_t *a, const uint8_t *b)
{
    const uint64_t m1 = 0x5555555555555555u, m2 = 0x3333333333333333u, m4 = 0x0F0F0F0F0F0F0F0Fu;
    uint64_t sum = 0;
    int i;
    for (i = 0; i < EPR_FEATURES_DESC_BYTES; i += 8) {
        uint64_t u, w, v;
        memcpy(&u, a + i, 8);
        memcpy(&w, b + i, 8);
        v = u ^ w;
        v = v - ((v >> 1) & m1);
        v = (v & m2) + ((v >> 2) & m2);
        sum += (v + (v >> 4)) & m4;
    }
    sum = (sum & 0x00FF00FF00FF00FFu) + ((sum >> 8) & 0x00FF00FF00FF00FFu);
    sum += sum >> 16;
    sum += sum >> 32;
    return (uint32_t)(sum & 0xFFFFu);
}

/* Nearest of set[n] to q (lowest index on ties), its distance and the
 * second-best distance (257 when there is none). */
static size_t nearest(const epr_feature *q, const epr_feature *set, size_t n, uint32_t *d1,
                      uint32_t *d2)
{
    size_t i, best = 0;
    *d1 = 257;
    *d2 = 257;
    for (i = 0; i < n; i++) {
        uint32_t d = epr_features_hamming(q->desc, set[i].desc);
        if (d < *d1) {
            *d2 = *d1;
            *d1 = d;
            best = i;
        } else if (d < *d2) {
            *d2 = d;
        }
    }
    return best;
}

epr_status epr_features_positions_finite(const epr_feature *a, size_t na, const epr_feature *b,
                                         size_t nb)
{
    size_t i;
    for (i = 0; i < na; i++)
        if (!isfinite(a[i].x) || !isfinite(a[i].y))
            return EPR_ERR_NOT_FINITE;
    for (i = 0; i < nb; i++)
        if (!isfinite(b[i].x) || !isfinite(b[i].y))
            return EPR_ERR_NOT_FINITE;
    return EPR_OK;
}

static epr_status match_check(const epr_feature *a, size_t na, const epr_feature *b, size_t nb,
                              const epr_features_match_config *in, epr_features_match_config *c)
{
    if (!a || !b)
        return EPR_ERR_NULL;
    if (na > EPR_FEATURES_MAX_FEATURES || nb > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    if (in)
        *c = *in;
    else
        epr_features_match_config_default(c);
    if (!isfinite(c->ratio))
        return EPR_ERR_NOT_FINITE;
    if (!(c->ratio > 0.0 && c->ratio <= 1.0) || c->max_distance < 0 || c->max_distance > 256)
        return EPR_ERR_ARG;
    return epr_features_positions_finite(a, na, b, nb);
}

epr_status epr_features_match(const epr_feature *a, size_t na, const epr_feature *b, size_t nb,
                              const epr_features_match_config *cfg, epr_match *m,
                              epr_features_pair *pairs, size_t capacity, size_t *count)
{
    epr_features_match_config c;
    size_t i, n = 0;
    epr_status s;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    if (!m)
        return EPR_ERR_NULL;
    s = match_check(a, na, b, nb, cfg, &c);
    if (s != EPR_OK)
        return s;
    for (i = 0; i < na && n < capacity && nb > 0; i++) {
        uint32_t d1, d2, r1, r2;
        size_t j = nearest(&a[i], b, nb, &d1, &d2);
        if (d1 > (uint32_t)c.max_distance || (d2 <= 256 && !((double)d1 < c.ratio * (double)d2)))
            continue;
        if (c.mutual && nearest(&b[j], a, na, &r1, &r2) != i)
            continue;
        m[n].x0 = a[i].x;
        m[n].y0 = a[i].y;
        m[n].x1 = b[j].x;
        m[n].y1 = b[j].y;
        if (pairs) {
            pairs[n].a = (uint32_t)i;
            pairs[n].b = (uint32_t)j;
            pairs[n].distance = d1;
        }
        n++;
    }
    *count = n;
    return EPR_OK;
}
