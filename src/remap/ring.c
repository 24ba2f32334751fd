/* The push driver: a ring of tagged source-row slots in the caller's buffer,
 * fed in sensor order; every output row is produced and emitted as soon as
 * the source rows it reads are in. The ring holds its own scratch, so rings
 * on one const plan are independent streams. */
#include "remap_internal.h"
#include <string.h>

#define NO_ROW (-1)   /* tag of an empty slot */

struct epr_remap_ring {
    uint32_t magic;
    const epr_remap_plan *plan;
    int rows;                      /* slots */
    int next_y, next_v;
    int32_t *tags;                 /* source row held by each slot, NO_ROW none */
    unsigned char *data;           /* rows * src_row_bytes */
    unsigned char *out;            /* one output row */
    size_t src_row_bytes;
    remap_work work;
};

/* The ring's one layout (see carve) for ring_rows slots. */
static size_t ring_layout(const epr_remap_plan *pl, int ring_rows, unsigned char *base)
{
    size_t off = 0;
    epr_remap_ring *r = (epr_remap_ring *)carve(base, &off, sizeof(epr_remap_ring));
    int32_t *tags = (int32_t *)carve(base, &off, (size_t)ring_rows * sizeof(int32_t));
    unsigned char *data = (unsigned char *)carve(base, &off, (size_t)ring_rows * epr_rm_src_row_bytes(pl));
    unsigned char *out = (unsigned char *)carve(base, &off, epr_rm_dst_row_bytes(pl));
    epr_rm_work_layout(pl, base, &off, r ? &r->work : NULL);
    if (r) {
        r->tags = tags;
        r->data = data;
        r->out = out;
    }
    return off;
}

epr_status epr_remap_ring_size(const epr_remap_plan *plan, int ring_rows, size_t *bytes)
{
    if (!plan || !bytes) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    /* More slots than source rows are never used; the cap also keeps the
     * size arithmetic far from overflow with a 32-bit size_t. */
    if (ring_rows < 0 || ring_rows > plan->p.src_height) return EPR_ERR_SIZE;
    if (ring_rows == 0) ring_rows = plan->ring_rows;
    *bytes = MEM_ALIGN + ring_layout(plan, ring_rows, NULL);
    return EPR_OK;
}

epr_status epr_remap_ring_init(const epr_remap_plan *plan, int ring_rows, void *buf, size_t bytes,
                               epr_remap_ring **ring)
{
    epr_remap_ring *r;
    unsigned char *base;
    size_t need;
    int i;
    epr_status s;
    if (!plan || !buf || !ring) return EPR_ERR_NULL;
    s = epr_remap_ring_size(plan, ring_rows, &need);
    if (s != EPR_OK) return s;
    if (bytes < need) return EPR_ERR_WORKSPACE;
    if (ring_rows == 0) ring_rows = plan->ring_rows;
    base = align_ptr(buf);
    r = (epr_remap_ring *)(void *)base;
    memset(r, 0, sizeof *r);
    (void)ring_layout(plan, ring_rows, base);
    r->magic = RING_MAGIC;
    r->plan = plan;
    r->rows = ring_rows;
    r->src_row_bytes = epr_rm_src_row_bytes(plan);
    for (i = 0; i < ring_rows; i++) r->tags[i] = NO_ROW;
    *ring = r;
    return EPR_OK;
}

static int ring_ok(const epr_remap_ring *r) { return r && r->magic == RING_MAGIC && plan_ok(r->plan); }

epr_status epr_remap_ring_slot(epr_remap_ring *ring, int y, void **slot)
{
    if (!ring || !slot) return EPR_ERR_NULL;
    if (!ring_ok(ring)) return EPR_ERR_ARG;
    if (y < 0 || y >= ring->plan->p.src_height) return EPR_ERR_SIZE;
    if (y != ring->next_y) return EPR_ERR_ORDER;
    if (ring->rows == 0) return EPR_ERR_SIZE;
    *slot = ring->data + (size_t)(y % ring->rows) * ring->src_row_bytes;
    return EPR_OK;
}

/* Points the ring's row table at the slots of the rows output row v reads;
 * RING_MISS if one of them has been overwritten (or the ring has no slots). */
static epr_status ring_gather(epr_remap_ring *ring, int v)
{
    const row_info *ri = &ring->plan->rows[v];
    int r;
    for (r = ri->y_first; r <= ri->y_last; r++) {
        int slot;
        if (ring->rows == 0) return EPR_ERR_RING_MISS;
        slot = r % ring->rows;
        if (ring->tags[slot] != r) return EPR_ERR_RING_MISS;
        ring->work.tab[r] = ring->data + (size_t)slot * ring->src_row_bytes;
    }
    return EPR_OK;
}

epr_status epr_remap_push_row(epr_remap_ring *ring, int y, const void *row,
                              epr_remap_emit_fn emit, void *user)
{
    const epr_remap_plan *pl;
    if (!ring || !emit) return EPR_ERR_NULL;
    if (!ring_ok(ring)) return EPR_ERR_ARG;
    pl = ring->plan;
    if (y < 0 || y >= pl->p.src_height) return EPR_ERR_SIZE;
    if (y != ring->next_y) return EPR_ERR_ORDER;
    if (ring->rows > 0) {
        int slot = y % ring->rows;
        unsigned char *dst = ring->data + (size_t)slot * ring->src_row_bytes;
        if (row && row != dst) memcpy(dst, row, ring->src_row_bytes);
        ring->tags[slot] = y;
    }
    ring->next_y = y + 1;
    while (ring->next_v < pl->p.dst_height && pl->rows[ring->next_v].emit_after <= y) {
        int v = ring->next_v;
        epr_status s = ring_gather(ring, v);
        if (s != EPR_OK) return s;
        epr_rm_sample_row(pl, &ring->work, v, ring->out);
        ring->next_v = v + 1;
        s = emit(user, v, ring->out);
        if (s < 0) return s;
    }
    return EPR_OK;
}

epr_status epr_remap_ring_rows_emitted(const epr_remap_ring *ring, int *rows)
{
    if (!ring || !rows) return EPR_ERR_NULL;
    if (!ring_ok(ring)) return EPR_ERR_ARG;
    *rows = ring->next_v;
    return EPR_OK;
}
