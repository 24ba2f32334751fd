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

/* Bits set in the XOR of two descriptors. */
uint32_t epr_features_hamming(const uint8_t *a, const uint8_t *b)
{
    uint64_t q[4];
    epr_features_desc_words(a, q);
    return epr_features_hamming_w(q, b);
}

int epr_features_kernel_available(int k)
{
    switch (k) {
    case EPR_FEATURES_KERNEL_PORTABLE: return 1;
#if EPR_FEATURES_HAVE_POPCNT
    case EPR_FEATURES_KERNEL_POPCNT:
        __builtin_cpu_init();
        return __builtin_cpu_supports("popcnt") != 0;
#endif
#if EPR_FEATURES_HAVE_AVX2
    case EPR_FEATURES_KERNEL_AVX2:
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx2") != 0;
#endif
#if EPR_FEATURES_HAVE_AVX512
    case EPR_FEATURES_KERNEL_AVX512:
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vpopcntdq");
#endif
    default: return 0;
    }
}

int epr_features_kernel_best(void)
{
    if (epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX512))
        return EPR_FEATURES_KERNEL_AVX512;
    if (epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2))
        return EPR_FEATURES_KERNEL_AVX2;
    return epr_features_kernel_available(EPR_FEATURES_KERNEL_POPCNT) ? EPR_FEATURES_KERNEL_POPCNT
                                                                     : EPR_FEATURES_KERNEL_PORTABLE;
}

size_t epr_features_nearest(int k, const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                            uint32_t *d2)
{
    size_t i, best = 0;
#if EPR_FEATURES_HAVE_POPCNT
    if (k == EPR_FEATURES_KERNEL_POPCNT)
        return epr_features_nearest_popcnt(q, set, n, d1, d2);
#endif
#if EPR_FEATURES_HAVE_AVX2
    if (k == EPR_FEATURES_KERNEL_AVX2)
        return epr_features_nearest_avx2(q, set, n, d1, d2);
#endif
#if EPR_FEATURES_HAVE_AVX512
    if (k == EPR_FEATURES_KERNEL_AVX512)
        return epr_features_nearest_avx512(q, set, n, d1, d2);
#endif
    (void)k;
    *d1 = 257;
    *d2 = 257;
    for (i = 0; i < n; i++) {   /* epr_features_nn_take written out: 1.3 fewer M4 instructions per pair */
        uint32_t d = epr_features_hamming_w(q, set[i].desc);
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

size_t epr_features_nearest_cols(int k, const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                 uint32_t *d2, epr_fcols *cols)
{
    epr_fnn s = {0, 257, 257};
#if EPR_FEATURES_HAVE_AVX2
    if (k == EPR_FEATURES_KERNEL_AVX2)
        return epr_features_nearest_avx2_cols(q, set, n, d1, d2, cols);
#endif
#if EPR_FEATURES_HAVE_AVX512
    if (k == EPR_FEATURES_KERNEL_AVX512)
        return epr_features_nearest_avx512_cols(q, set, n, d1, d2, cols);
#endif
    (void)k;
    epr_features_nn_scan_cols(&s, q, set, 0, n, cols);
    *d1 = s.d1;
    *d2 = s.d2;
    return s.best;
}

size_t epr_features_nearest_rows(int k, const epr_feature *a, size_t na, const epr_feature *set, size_t n,
                                 epr_fnn *s, epr_fcols *cols)
{
    uint64_t qw[4];
#if EPR_FEATURES_HAVE_AVX512
    if (k == EPR_FEATURES_KERNEL_AVX512 && na >= EPR_FEATURES_ROWS) {
        epr_features_nearest_avx512_rows(a, set, n, s, cols);
        return EPR_FEATURES_ROWS;
    }
#endif
    if (na == 0)
        return 0;
    epr_features_desc_words(a[0].desc, qw);
    s[0].best = epr_features_nearest_cols(k, qw, set, n, &s[0].d1, &s[0].d2, cols);
    return 1;
}

/* Nearest of set[n] to q (see epr_features_nearest). */
static size_t nearest(int k, const epr_feature *q, const epr_feature *set, size_t n, uint32_t *d1,
                      uint32_t *d2)
{
    uint64_t qw[4];
    epr_features_desc_words(q->desc, qw);
    return epr_features_nearest(k, qw, set, n, d1, d2);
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

epr_status epr_features_F_norm2(const epr_mat3 *F, double *norm2)
{
    size_t i;
    double fn = 0.0;
    for (i = 0; i < 9; i++) {
        if (!isfinite(F->m[i]))
            return EPR_ERR_NOT_FINITE;
        fn += F->m[i] * F->m[i];
    }
    *norm2 = fn;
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

/* Whether a[i]'s nearest j at d1 (second d2) passes the ratio test and cap. */
static int match_passes(const epr_features_match_config *c, uint32_t d1, uint32_t d2)
{
    return d1 <= (uint32_t)c->max_distance && (d2 > 256 || (double)d1 < c->ratio * (double)d2);
}

static void match_put(const epr_feature *a, size_t i, const epr_feature *b, size_t j, uint32_t d,
                      epr_match *m, epr_features_pair *pairs, size_t n)
{
    m[n].x0 = a[i].x;
    m[n].y0 = a[i].y;
    m[n].x1 = b[j].x;
    m[n].y1 = b[j].y;
    if (pairs) {
        pairs[n].a = (uint32_t)i;
        pairs[n].b = (uint32_t)j;
        pairs[n].distance = d;
    }
}

epr_status epr_features_match(const epr_feature *a, size_t na, const epr_feature *b, size_t nb,
                              const epr_features_match_config *cfg, epr_match *m,
                              epr_features_pair *pairs, size_t capacity, size_t *count)
{
    epr_features_match_config c;
    size_t i, n = 0;
    int k = epr_features_kernel_best();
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
        size_t j = nearest(k, &a[i], b, nb, &d1, &d2);
        if (!match_passes(&c, d1, d2))
            continue;
        if (c.mutual && nearest(k, &b[j], a, na, &r1, &r2) != i)
            continue;
        match_put(a, i, b, j, d1, m, pairs, n++);
    }
    *count = n;
    return EPR_OK;
}

/* Workspace of epr_features_match_work and of each part: 3 bytes of
 * alignment slack, a header (MATCH_TAG, first, n, na, nb, the config's
 * cap and mutual flag, its ratio's bits: what the part scanned), per right feature its nearest left one's distance and index
 * (among the part's), per left one its nearest right one (or none) and
 * the distance. */
#define MATCH_HEAD 7
#define MATCH_TAG 0x4d415443u
static size_t match_work_bytes(size_t na, size_t nb)
{
    return 3 + (MATCH_HEAD + 2 * nb + 2 * na) * sizeof(uint32_t);
}

epr_status epr_features_match_workspace_size(size_t na, size_t nb, size_t *bytes)
{
    if (!bytes)
        return EPR_ERR_NULL;
    if (na > EPR_FEATURES_MAX_FEATURES || nb > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    *bytes = match_work_bytes(na, nb);
    return EPR_OK;
}

/* The header words of cfg c: max_distance and mutual, the ratio's float bits. */
static void match_cfg_words(const epr_features_match_config *c, uint32_t w[2])
{
    float r = (float)c->ratio;
    w[0] = (uint32_t)c->max_distance | (c->mutual ? 0x10000u : 0u);
    memcpy(&w[1], &r, sizeof r);
}

/* The 32-bit words of work (4-aligned). */
static uint32_t *match_words(void *work)
{
    return (uint32_t *)(void *)((uint8_t *)work + ((4 - (uintptr_t)work % 4) % 4));
}

epr_status epr_features_match_part(const epr_feature *a, size_t na, size_t first, size_t n,
                                   const epr_feature *b, size_t nb, const epr_features_match_config *cfg,
                                   void *work, size_t work_bytes)
{
    epr_features_match_config c;
    epr_fcols cols;
    uint32_t *w, *best, *dist;
    size_t i;
    int k = epr_features_kernel_best();
    epr_status s;
    if (!work)
        return EPR_ERR_NULL;
    s = match_check(a, na, b, nb, cfg, &c);
    if (s == EPR_OK && (first > na || n > na - first))
        s = EPR_ERR_ARG;
    if (s == EPR_OK && work_bytes < match_work_bytes(na, nb))
        s = EPR_ERR_WORKSPACE;
    if (s != EPR_OK)
        return s;
    w = match_words(work);
    cols.d = w + MATCH_HEAD;
    cols.i = cols.d + nb;
    best = cols.i + nb;
    dist = best + na;
    for (i = 0; i < nb; i++) {
        cols.d[i] = 257;
        cols.i[i] = 0;
    }
    for (i = first; i < first + n && nb > 0;) {   /* every row: the columns need all of them */
        epr_fnn r[EPR_FEATURES_ROWS];
        size_t q, rn;
        cols.q = (uint32_t)i;
        rn = epr_features_nearest_rows(k, a + i, first + n - i, b, nb, r, &cols);
        for (q = 0; q < rn; q++, i++) {
            best[i] = match_passes(&c, r[q].d1, r[q].d2) ? (uint32_t)r[q].best : UINT32_MAX;
            dist[i] = r[q].d1;
        }
    }
    w[0] = MATCH_TAG;
    w[1] = (uint32_t)first;
    w[2] = (uint32_t)n;
    w[3] = (uint32_t)na;
    w[4] = (uint32_t)nb;
    match_cfg_words(&c, w + 5);
    return EPR_OK;
}

/* Whether works[parts] are parts of a[na] x b[nb] under c covering [0,
 * na) in order. */
static int match_parts_cover(void *const *works, size_t parts, size_t na, size_t nb,
                             const epr_features_match_config *c)
{
    size_t k, next = 0;
    uint32_t cw[2];
    match_cfg_words(c, cw);
    for (k = 0; k < parts; k++) {
        const uint32_t *w = match_words(works[k]);
        if (w[0] != MATCH_TAG || w[1] != next || w[3] != na || w[4] != nb || w[5] != cw[0] || w[6] != cw[1])
            return 0;
        next += w[2];
    }
    return next == na;
}

/* Whether left i is the nearest left one of right j over the parts: the
 * first part with the least distance, as one scan of them all. */
static int match_mutual(void *const *works, size_t parts, size_t nb, uint32_t i, uint32_t j)
{
    size_t k, win = 0;
    uint32_t d = 258;
    for (k = 0; k < parts; k++) {
        const uint32_t *cd = match_words(works[k]) + MATCH_HEAD;
        if (cd[j] < d)
            d = cd[j], win = k;
    }
    return match_words(works[win])[MATCH_HEAD + nb + j] == i;
}

epr_status epr_features_match_join(const epr_feature *a, size_t na, const epr_feature *b, size_t nb,
                                   const epr_features_match_config *cfg, void *const *works, size_t parts,
                                   size_t work_bytes, epr_match *m, epr_features_pair *pairs,
                                   size_t capacity, size_t *count)
{
    epr_features_match_config c;
    size_t i, k, n = 0;
    epr_status s;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    if (!m || !works)
        return EPR_ERR_NULL;
    for (k = 0; k < parts; k++)
        if (!works[k])
            return EPR_ERR_NULL;
    s = match_check(a, na, b, nb, cfg, &c);
    if (s == EPR_OK && work_bytes < match_work_bytes(na, nb))
        s = EPR_ERR_WORKSPACE;
    if (s == EPR_OK && (parts == 0 || !match_parts_cover(works, parts, na, nb, &c)))
        s = EPR_ERR_ARG;
    for (k = 0, i = 0; s == EPR_OK && k < parts && nb > 0; k++) {
        const uint32_t *w = match_words(works[k]), *best = w + MATCH_HEAD + 2 * nb, *dist = best + na;
        for (; i < w[1] + w[2] && n < capacity; i++)
            if (best[i] != UINT32_MAX && (!c.mutual || match_mutual(works, parts, nb, (uint32_t)i, best[i])))
                match_put(a, i, b, best[i], dist[i], m, pairs, n++);
    }
    *count = n;
    return s;
}

epr_status epr_features_match_work(const epr_feature *a, size_t na, const epr_feature *b, size_t nb,
                                   const epr_features_match_config *cfg, void *work, size_t work_bytes,
                                   epr_match *m, epr_features_pair *pairs, size_t capacity, size_t *count)
{
    epr_features_match_config c;
    epr_status s;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    if (!m || !work)
        return EPR_ERR_NULL;
    s = match_check(a, na, b, nb, cfg, &c);
    if (s == EPR_OK && work_bytes < match_work_bytes(na, nb))
        s = EPR_ERR_WORKSPACE;
    if (s != EPR_OK || !c.mutual)
        return s != EPR_OK ? s : epr_features_match(a, na, b, nb, &c, m, pairs, capacity, count);
    s = epr_features_match_part(a, na, 0, na, b, nb, &c, work, work_bytes);
    return s != EPR_OK ? s : epr_features_match_join(a, na, b, nb, &c, &work, 1, work_bytes, m, pairs, capacity, count);
}
