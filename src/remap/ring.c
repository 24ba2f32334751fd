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
    int rows;                      /* slots (NV12: of Y rows) */
    int crows;                     /* NV12: slots of UV rows */
    int next_seq;                  /* push sequence index of the next source row */
    int next_v;                    /* next output row to emit (NV12: Y row) */
    int next_c;                    /* NV12: next UV output row (memory numbering) */
    int32_t *tags, *ctags;         /* source row held by each slot, NO_ROW none */
    unsigned char *data, *cdata;   /* rows (crows) * src_row_bytes */
    unsigned char *out;            /* one output row */
    size_t src_row_bytes;
    remap_work work;
};

static int is_nv12(const epr_remap_plan *pl) { return pl->p.format == EPR_REMAP_PIX_NV12; }

/* The slot counts of a ring of ring_rows (0: the plan's figures). */
static void ring_counts(const epr_remap_plan *pl, int ring_rows, int *rows, int *crows)
{
    *rows = ring_rows ? ring_rows : pl->ring_rows;
    *crows = !is_nv12(pl) ? 0 : ring_rows ? (ring_rows + 1) / 2 : pl->chroma_ring_rows;
}

/* The ring's one layout (see carve) for ring_rows slots. */
static size_t ring_layout(const epr_remap_plan *pl, int ring_rows, unsigned char *base)
{
    size_t off = 0, rb = epr_rm_src_row_bytes(pl);
    int rows, crows;
    epr_remap_ring *r = (epr_remap_ring *)carve(base, &off, sizeof(epr_remap_ring));
    int32_t *tags, *ctags;
    unsigned char *data, *cdata, *out;
    ring_counts(pl, ring_rows, &rows, &crows);
    tags = (int32_t *)carve(base, &off, (size_t)rows * sizeof(int32_t));
    data = (unsigned char *)carve(base, &off, (size_t)rows * rb);
    ctags = (int32_t *)carve(base, &off, (size_t)crows * sizeof(int32_t));
    cdata = (unsigned char *)carve(base, &off, (size_t)crows * rb);
    out = (unsigned char *)carve(base, &off, epr_rm_dst_row_bytes(pl));
    epr_rm_work_layout(pl, base, &off, r ? &r->work : NULL);
    if (r) {
        r->tags = tags;
        r->data = data;
        r->ctags = ctags;
        r->cdata = cdata;
        r->out = out;
        r->rows = rows;
        r->crows = crows;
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
    base = align_ptr(buf);
    r = (epr_remap_ring *)(void *)base;
    memset(r, 0, sizeof *r);
    (void)ring_layout(plan, ring_rows, base);
    r->magic = RING_MAGIC;
    r->plan = plan;
    r->next_c = plan->p.dst_height;
    r->src_row_bytes = epr_rm_src_row_bytes(plan);
    for (i = 0; i < r->rows; i++) r->tags[i] = NO_ROW;
    for (i = 0; i < r->crows; i++) r->ctags[i] = NO_ROW;
    *ring = r;
    return EPR_OK;
}

/* Memory row of push sequence index q (NV12: Y 2j, Y 2j+1, UV j). */
static int row_of_seq(const epr_remap_plan *pl, int q)
{
    if (!is_nv12(pl)) return q;
    return q % 3 < 2 ? 2 * (q / 3) + q % 3 : pl->p.src_height + q / 3;
}

/* The slot of source row y (memory numbering) and its tag; NULL when its
 * plane has no slots. */
static unsigned char *slot_of(const epr_remap_ring *ring, int y, int32_t **tag)
{
    int n = ring->rows, i = y;
    int32_t *tags = ring->tags;
    unsigned char *data = ring->data;
    if (is_nv12(ring->plan) && y >= ring->plan->p.src_height) {
        n = ring->crows;
        i = y - ring->plan->p.src_height;
        tags = ring->ctags;
        data = ring->cdata;
    }
    if (n == 0) return NULL;
    *tag = &tags[i % n];
    return data + (size_t)(i % n) * ring->src_row_bytes;
}

static int ring_ok(const epr_remap_ring *r) { return r && r->magic == RING_MAGIC && plan_ok(r->plan); }

epr_status epr_remap_ring_slot(epr_remap_ring *ring, int y, void **slot)
{
    int32_t *tag;
    unsigned char *d;
    if (!ring || !slot) return EPR_ERR_NULL;
    if (!ring_ok(ring)) return EPR_ERR_ARG;
    if (y < 0 || y >= ring->plan->in_rows) return EPR_ERR_SIZE;
    if (y != row_of_seq(ring->plan, ring->next_seq)) return EPR_ERR_ORDER;
    d = slot_of(ring, y, &tag);
    if (!d) return EPR_ERR_SIZE;
    *slot = d;
    return EPR_OK;
}

/* Points the ring's row table at the slots of the rows output row v reads;
 * RING_MISS if one of them has been overwritten (or the ring has no slots). */
static epr_status ring_gather(epr_remap_ring *ring, int v)
{
    const row_info *ri = &ring->plan->rows[v];
    int r;
    for (r = ri->y_first; r <= ri->y_last; r++) {
        int32_t *tag;
        const unsigned char *d = slot_of(ring, r, &tag);
        if (!d || *tag != r) return EPR_ERR_RING_MISS;
        ring->work.tab[r] = d;
    }
    return EPR_OK;
}

/* Emits the output rows from *next (below end) whose source rows are in
 * once push sequence index q is. */
static epr_status ring_emit(epr_remap_ring *ring, int *next, int end, int q, epr_remap_emit_fn emit, void *user)
{
    const epr_remap_plan *pl = ring->plan;
    while (*next < end && pl->rows[*next].emit_after <= q) {
        int v = *next;
        epr_status s = ring_gather(ring, v);
        if (s != EPR_OK) return s;
        epr_rm_sample_row(pl, &ring->work, v, ring->out);
        *next = v + 1;
        s = emit(user, v, ring->out);
        if (s < 0) return s;
    }
    return EPR_OK;
}

epr_status epr_remap_push_row(epr_remap_ring *ring, int y, const void *row,
                              epr_remap_emit_fn emit, void *user)
{
    const epr_remap_plan *pl;
    int32_t *tag;
    unsigned char *dst;
    int q;
    epr_status s;
    if (!ring || !emit) return EPR_ERR_NULL;
    if (!ring_ok(ring)) return EPR_ERR_ARG;
    pl = ring->plan;
    if (y < 0 || y >= pl->in_rows) return EPR_ERR_SIZE;
    if (y != row_of_seq(pl, ring->next_seq)) return EPR_ERR_ORDER;
    dst = slot_of(ring, y, &tag);
    if (dst) {
        if (row && row != dst) memcpy(dst, row, ring->src_row_bytes);
        *tag = y;
    }
    q = ring->next_seq++;
    s = ring_emit(ring, &ring->next_v, pl->p.dst_height, q, emit, user);
    if (s == EPR_OK && is_nv12(pl)) s = ring_emit(ring, &ring->next_c, pl->out_rows, q, emit, user);
    return s;
}

epr_status epr_remap_ring_rows_emitted(const epr_remap_ring *ring, int *rows)
{
    if (!ring || !rows) return EPR_ERR_NULL;
    if (!ring_ok(ring)) return EPR_ERR_ARG;
    *rows = ring->next_v + ring->next_c - ring->plan->p.dst_height;
    return EPR_OK;
}
