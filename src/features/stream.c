/* Row-streaming features: the workspace layout (per level a ring of
 * EPR_FEATURES_RING_ROWS rows, three rows of FAST bits, the buckets of one
 * band of cells, and a candidate store), its size query and set-up. */
#include <string.h>
#include "features_internal.h"

#define MIN_LEVEL_DIM (2 * EPR_FEATURES_BORDER + 1)
#define ALIGN 16u
#define STREAM_MAGIC 0x46535452u

/* Offsets from the aligned base and counts of every part. */
typedef struct layout {
    int levels;
    int w[EPR_FEATURES_MAX_LEVELS], h[EPR_FEATURES_MAX_LEVELS], cells_x[EPR_FEATURES_MAX_LEVELS];
    double scale[EPR_FEATURES_MAX_LEVELS];
    uint32_t weight[EPR_FEATURES_MAX_LEVELS], share[EPR_FEATURES_MAX_LEVELS];
    size_t fast_stride[EPR_FEATURES_MAX_LEVELS];
    size_t ring[EPR_FEATURES_MAX_LEVELS], fast[EPR_FEATURES_MAX_LEVELS];
    size_t bucket[EPR_FEATURES_MAX_LEVELS], counts[EPR_FEATURES_MAX_LEVELS];
    size_t heap, store, slots, cand_bytes, total;
} layout;

static size_t align_up(size_t n)
{
    return (n + (ALIGN - 1)) & ~(size_t)(ALIGN - 1);
}

/* Level sizes, scales and shares; stops at the first level too small. */
static void make_levels(const epr_features_config *c, int w, int h, layout *L)
{
    int l;
    L->levels = 0;
    for (l = 0; l < c->levels; l++) {
        epr_features_level_size(c->half_octaves, l, w, h, &L->w[l], &L->h[l], &L->scale[l]);
        if (L->w[l] < MIN_LEVEL_DIM || L->h[l] < MIN_LEVEL_DIM)
            break;
        L->levels = l + 1;
        L->weight[l] = (uint32_t)(65536.0 / L->scale[l]);
    }
}

/* Cells of a side of n px that meet the detection span [B, n - B). */
static uint32_t span_cells(int n, int cell)
{
    return (uint32_t)((n - EPR_FEATURES_BORDER - 1) / cell - EPR_FEATURES_BORDER / cell + 1);
}

/* The shares, fixed before the first row: level l gets what is left times
 * its weight over the remaining levels' (the last all that is left), at
 * most cell_cap per cell meeting its detection area. */
static void make_shares(const epr_features_config *c, layout *L)
{
    uint32_t left = (uint32_t)c->max_features;
    int l, j;
    L->slots = 0;
    for (l = 0; l < L->levels; l++) {
        uint64_t wsum = 0;
        uint32_t q, most = span_cells(L->w[l], c->cell_size) * span_cells(L->h[l], c->cell_size) *
                           (uint32_t)c->cell_cap;
        for (j = l; j < L->levels; j++)
            wsum += L->weight[j];
        q = l == L->levels - 1 ? left : (uint32_t)((uint64_t)left * L->weight[l] / wsum);
        L->share[l] = q < most ? q : most;
        left -= L->share[l];
        L->slots += L->share[l];
    }
}

/* State, per level ring, FAST bits, buckets and counts, the heaps, then
 * the store (left out when it lives in the caller's feature array). */
static void make_layout(const epr_features_config *c, int w, int h, layout *L)
{
    size_t off = align_up(sizeof(epr_features_stream));
    int l;
    make_levels(c, w, h, L);
    make_shares(c, L);
    for (l = 0; l < L->levels; l++) {
        L->cells_x[l] = (L->w[l] + c->cell_size - 1) / c->cell_size;
        L->fast_stride[l] = ((size_t)L->w[l] + 7) / 8;
        L->ring[l] = off;
        off = align_up(off + (size_t)EPR_FEATURES_RING_ROWS * (size_t)L->w[l]);
        L->fast[l] = off;
        off += 3 * L->fast_stride[l];
        L->counts[l] = off;
        off = align_up(off + (size_t)L->cells_x[l]);
        L->bucket[l] = off;
        off += (size_t)L->cells_x[l] * (size_t)c->cell_cap * sizeof(uint16_t);
    }
    L->heap = off;
    off = align_up(off + L->slots * sizeof(uint16_t));
    L->store = off;
    L->cand_bytes = align_up(L->slots * sizeof(epr_feature));
    L->total = off + L->cand_bytes + ALIGN;
}

static epr_status sizes(const epr_features_config *cfg, int width, int height, epr_features_config *c,
                        layout *L)
{
    epr_status s;
    if (width < 1 || height < 1 || width > EPR_FEATURES_MAX_DIM || height > EPR_FEATURES_MAX_DIM)
        return EPR_ERR_SIZE;
    s = epr_features_config_resolve(cfg, c);
    if (s != EPR_OK)
        return s;
    make_layout(c, width, height, L);
    return EPR_OK;
}

epr_status epr_features_stream_workspace_size(const epr_features_config *cfg, int width, int height,
                                              size_t *bytes, size_t *candidate_bytes)
{
    epr_features_config c;
    layout L;
    epr_status s;
    if (!bytes)
        return EPR_ERR_NULL;
    s = sizes(cfg, width, height, &c, &L);
    if (s != EPR_OK)
        return s;
    *bytes = L.total;
    if (candidate_bytes)
        *candidate_bytes = L.cand_bytes;
    return EPR_OK;
}

epr_status epr_features_workspace_size(const epr_features_config *cfg, int width, int height,
                                       size_t *bytes)
{
    size_t cand = 0;
    epr_status s = epr_features_stream_workspace_size(cfg, width, height, bytes, &cand);
    if (s == EPR_OK)
        *bytes -= cand;
    return s;
}

/* Level l's pointers into the workspace, its source and an empty store. */
static void level_init(const epr_features_config *c, const layout *L, uint8_t *base, uint32_t first,
                       int l, epr_flevel *lv)
{
    uint32_t i;
    memset(lv, 0, sizeof *lv);
    lv->w = L->w[l];
    lv->h = L->h[l];
    lv->src = l == 0 ? -1 : (c->half_octaves && !(l & 1) ? l - 2 : l - 1);
    lv->half = c->half_octaves && (l & 1);
    lv->scale = L->scale[l];
    lv->weight = L->weight[l];
    lv->ring = base + L->ring[l];
    lv->fast = base + L->fast[l];
    lv->fast_stride = L->fast_stride[l];
    lv->cells_x = L->cells_x[l];
    lv->bucket = (uint16_t *)(void *)(base + L->bucket[l]);
    lv->counts = base + L->counts[l];
    memset(lv->counts, 0, (size_t)lv->cells_x);
    lv->base = first;
    lv->share = L->share[l];
    lv->pend_head = lv->pend_tail = EPR_FCAND_NONE;
    lv->heap = (uint16_t *)(void *)(base + L->heap) + first;
    for (i = 0; i < lv->share; i++)
        lv->heap[i] = (uint16_t)(first + i);
}

/* Both set-ups: store NULL puts the store in the workspace. */
static epr_status stream_init(epr_features_stream **st, const epr_features_config *cfg, int width,
                              int height, void *work, size_t work_bytes, epr_feature *store)
{
    epr_features_config c;
    epr_features_stream *s;
    layout L;
    uint8_t *base;
    uint32_t first = 0;
    epr_status e;
    int l;
    e = sizes(cfg, width, height, &c, &L);
    if (e != EPR_OK)
        return e;
    if (work_bytes < L.total - (store ? L.cand_bytes : 0))
        return EPR_ERR_WORKSPACE;
    base = (uint8_t *)work + ((ALIGN - (uintptr_t)work % ALIGN) % ALIGN);
    s = (epr_features_stream *)(void *)base;
    memset(s, 0, sizeof *s);
    s->magic = STREAM_MAGIC;
    s->width = width;
    s->height = height;
    s->levels = L.levels;
    s->cell_size = c.cell_size;
    s->cell_cap = c.cell_cap;
    s->threshold = c.fast_threshold;
    s->max_features = c.max_features;
    s->store = store ? store : (epr_feature *)(void *)(base + L.store);
    for (l = 0; l < L.levels; l++) {
        level_init(&c, &L, base, first, l, &s->lv[l]);
        first += L.share[l];
    }
    *st = s;
    return EPR_OK;
}

epr_status epr_features_stream_init(epr_features_stream **st, const epr_features_config *cfg, int width,
                                    int height, void *work, size_t work_bytes)
{
    if (!st)
        return EPR_ERR_NULL;
    *st = NULL;
    if (!work)
        return EPR_ERR_NULL;
    return stream_init(st, cfg, width, height, work, work_bytes, NULL);
}

epr_status epr_features_stream_init_into(epr_features_stream **st, const epr_features_config *cfg,
                                         int width, int height, void *work, size_t work_bytes,
                                         epr_feature *feat, size_t capacity)
{
    epr_features_config c;
    epr_status e;
    if (!st)
        return EPR_ERR_NULL;
    *st = NULL;
    if (!work || !feat)
        return EPR_ERR_NULL;
    e = epr_features_config_resolve(cfg, &c);
    if (e == EPR_OK && (width < 1 || height < 1 || width > EPR_FEATURES_MAX_DIM || height > EPR_FEATURES_MAX_DIM))
        e = EPR_ERR_SIZE;
    if (e == EPR_OK && capacity < (size_t)c.max_features)
        e = EPR_ERR_SIZE;
    return e == EPR_OK ? stream_init(st, cfg, width, height, work, work_bytes, feat) : e;
}

int epr_features_is_stream(const epr_features_stream *st)
{
    return st->magic == STREAM_MAGIC;
}
