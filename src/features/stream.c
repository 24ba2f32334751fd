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
    uint32_t weight[EPR_FEATURES_MAX_LEVELS], pool_n[EPR_FEATURES_MAX_LEVELS];
    uint32_t heap_cap[EPR_FEATURES_MAX_LEVELS];
    size_t fast_stride[EPR_FEATURES_MAX_LEVELS];
    size_t ring[EPR_FEATURES_MAX_LEVELS], fast[EPR_FEATURES_MAX_LEVELS];
    size_t bucket[EPR_FEATURES_MAX_LEVELS], counts[EPR_FEATURES_MAX_LEVELS];
    size_t pool[EPR_FEATURES_MAX_LEVELS], lists[EPR_FEATURES_MAX_LEVELS];
    size_t cand_bytes, total;
} layout;

static size_t align_up(size_t n)
{
    return (n + (ALIGN - 1)) & ~(size_t)(ALIGN - 1);
}

static uint32_t min_u32(uint32_t a, uint32_t b)
{
    return a < b ? a : b;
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

/* Candidate slots of level l: the most its share can ever be (all of
 * max_features for the last level, unused shares pass down), bounded by
 * its cells, plus one band of buckets still open. */
static void level_counts(const epr_features_config *c, int l, layout *L)
{
    uint64_t wsum = 0;
    uint32_t share, cells, band;
    int j;
    for (j = l; j < L->levels; j++)
        wsum += L->weight[j];
    share = l == L->levels - 1 ? (uint32_t)c->max_features
                               : (uint32_t)((uint64_t)c->max_features * L->weight[l] / wsum);
    L->cells_x[l] = (L->w[l] + c->cell_size - 1) / c->cell_size;
    cells = (uint32_t)L->cells_x[l] * (uint32_t)((L->h[l] + c->cell_size - 1) / c->cell_size);
    band = (uint32_t)L->cells_x[l] * (uint32_t)c->cell_cap;
    L->heap_cap[l] = min_u32(share, cells * (uint32_t)c->cell_cap);
    L->pool_n[l] = min_u32(L->heap_cap[l] + band, cells * (uint32_t)c->cell_cap);
}

static void make_layout(const epr_features_config *c, int w, int h, layout *L)
{
    size_t off = align_up(sizeof(epr_features_stream)), cand = 0;
    int l;
    make_levels(c, w, h, L);
    for (l = 0; l < L->levels; l++) {
        size_t pool;
        level_counts(c, l, L);
        L->fast_stride[l] = ((size_t)L->w[l] + 7) / 8;
        L->ring[l] = off;
        off = align_up(off + (size_t)EPR_FEATURES_RING_ROWS * (size_t)L->w[l]);
        L->fast[l] = off;
        off = align_up(off + 3 * L->fast_stride[l]);
        L->bucket[l] = off;
        off = align_up(off + (size_t)L->cells_x[l] * (size_t)c->cell_cap * sizeof(uint32_t));
        L->counts[l] = off;
        off = align_up(off + (size_t)L->cells_x[l]);
        pool = align_up((size_t)L->pool_n[l] * sizeof(epr_fcand)) +
               align_up(3 * (size_t)L->pool_n[l] * sizeof(uint32_t));
        L->pool[l] = off;
        L->lists[l] = off + align_up((size_t)L->pool_n[l] * sizeof(epr_fcand));
        off += pool;
        cand += pool;
    }
    L->cand_bytes = cand;
    L->total = off + ALIGN;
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
    return epr_features_stream_workspace_size(cfg, width, height, bytes, NULL);
}

/* Level l's pointers into the workspace, its source and an empty store. */
static void level_init(const epr_features_config *c, const layout *L, uint8_t *base, int l,
                       epr_flevel *lv)
{
    uint32_t i, n = L->pool_n[l];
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
    lv->bucket = (uint32_t *)(void *)(base + L->bucket[l]);
    lv->counts = base + L->counts[l];
    memset(lv->counts, 0, (size_t)lv->cells_x);
    lv->pool = (epr_fcand *)(void *)(base + L->pool[l]);
    lv->free_slots = (uint32_t *)(void *)(base + L->lists[l]);
    lv->heap = lv->free_slots + n;
    lv->pending = lv->heap + n;
    lv->heap_cap = L->heap_cap[l];
    for (i = 0; i < n; i++) {
        lv->free_slots[i] = n - 1 - i;
        lv->pool[i].state = EPR_FCAND_FREE;
    }
    lv->n_free = n;
}

epr_status epr_features_stream_init(epr_features_stream **st, const epr_features_config *cfg, int width,
                                    int height, void *work, size_t work_bytes)
{
    epr_features_config c;
    epr_features_stream *s;
    layout L;
    uint8_t *base;
    epr_status e;
    int l;
    if (!st)
        return EPR_ERR_NULL;
    *st = NULL;
    if (!work)
        return EPR_ERR_NULL;
    e = sizes(cfg, width, height, &c, &L);
    if (e != EPR_OK)
        return e;
    if (work_bytes < L.total)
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
    for (l = 0; l < L.levels; l++)
        level_init(&c, &L, base, l, &s->lv[l]);
    *st = s;
    return EPR_OK;
}

int epr_features_is_stream(const epr_features_stream *st)
{
    return st->magic == STREAM_MAGIC;
}
