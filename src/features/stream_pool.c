/* The candidate store of a stream level: a pool of slots, a heap of the
 * best finished candidates (root: the worst kept) and the list of finished
 * candidates whose patch is not yet in the ring. */
#include "features_internal.h"

/* Best first: higher score, then smaller y, then smaller x (a total order,
 * so every correct selection gives the same list). */
int epr_features_cand_before(const epr_fcand *a, const epr_fcand *b)
{
    if (a->score != b->score) return a->score > b->score;
    if (a->y != b->y) return a->y < b->y;
    return a->x < b->x;
}

uint32_t epr_features_slot_alloc(epr_flevel *lv)
{
    return lv->free_slots[--lv->n_free];
}

void epr_features_slot_free(epr_flevel *lv, uint32_t s)
{
    lv->pool[s].state = EPR_FCAND_FREE;
    lv->free_slots[lv->n_free++] = s;
}

int epr_features_cand_viable(const epr_flevel *lv, const epr_fcand *c)
{
    return lv->n_heap < lv->heap_cap ||
           (lv->n_heap > 0 && epr_features_cand_before(c, &lv->pool[lv->heap[0]]));
}

/* Restores the heap below node i: a parent ranks after its children. */
static void heap_sift(const epr_fcand *pool, uint32_t *h, uint32_t i, uint32_t n)
{
    for (;;) {
        uint32_t c = 2 * i + 1, t;
        if (c >= n) return;
        if (c + 1 < n && epr_features_cand_before(&pool[h[c]], &pool[h[c + 1]])) c++;
        if (!epr_features_cand_before(&pool[h[i]], &pool[h[c]])) return;
        t = h[i]; h[i] = h[c]; h[c] = t;
        i = c;
    }
}

static void heap_push(epr_flevel *lv, uint32_t s)
{
    uint32_t i = lv->n_heap++;
    while (i > 0) {
        uint32_t p = (i - 1) / 2;
        if (!epr_features_cand_before(&lv->pool[lv->heap[p]], &lv->pool[s])) break;
        lv->heap[i] = lv->heap[p];
        i = p;
    }
    lv->heap[i] = s;
}

/* A finished candidate into the heap (or dropped); an undescribed one
 * that stays is listed as pending. */
static void heap_offer(epr_flevel *lv, uint32_t s)
{
    if (lv->n_heap < lv->heap_cap) {
        heap_push(lv, s);
    } else if (lv->n_heap > 0 && epr_features_cand_before(&lv->pool[s], &lv->pool[lv->heap[0]])) {
        epr_features_slot_free(lv, lv->heap[0]);
        lv->heap[0] = s;
        heap_sift(lv->pool, lv->heap, 0, lv->n_heap);
    } else {
        epr_features_slot_free(lv, s);
        return;
    }
    if (lv->pool[s].state == EPR_FCAND_FOUND)
        lv->pending[lv->n_pending++] = s;
}

void epr_features_band_finish(epr_features_stream *st, epr_flevel *lv)
{
    int cell, k;
    for (cell = 0; cell < lv->cells_x; cell++) {
        const uint32_t *b = lv->bucket + (size_t)cell * (size_t)st->cell_cap;
        for (k = 0; k < lv->counts[cell]; k++)
            heap_offer(lv, b[k]);
        lv->counts[cell] = 0;
    }
}

static void describe_slot(epr_flevel *lv, const uint8_t *const *rows, uint32_t s)
{
    epr_fcand *c = &lv->pool[s];
    c->bin = epr_features_describe(rows, c->x, c->desc);
    c->state = EPR_FCAND_DESCRIBED;
}

void epr_features_describe_due(epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y)
{
    uint32_t i, kept = 0;
    int cell, k;
    for (cell = 0; cell < lv->cells_x; cell++) {
        const uint32_t *b = lv->bucket + (size_t)cell * (size_t)st->cell_cap;
        for (k = 0; k < lv->counts[cell]; k++)
            /* one the heap already beats is never reported: not described */
            if (lv->pool[b[k]].y == y && lv->pool[b[k]].state == EPR_FCAND_FOUND &&
                epr_features_cand_viable(lv, &lv->pool[b[k]]))
                describe_slot(lv, rows, b[k]);
    }
    /* Pending entries freed since (state FREE) or described go. */
    for (i = 0; i < lv->n_pending; i++) {
        uint32_t s = lv->pending[i];
        if (lv->pool[s].state != EPR_FCAND_FOUND)
            continue;
        if (lv->pool[s].y == y)
            describe_slot(lv, rows, s);
        else
            lv->pending[kept++] = s;
    }
    lv->n_pending = kept;
}

/* In-place heapsort of the heap into best-first order. */
void epr_features_heap_sort(epr_flevel *lv)
{
    uint32_t i;
    for (i = lv->n_heap; i-- > 1;) {
        uint32_t t = lv->heap[0];
        lv->heap[0] = lv->heap[i];
        lv->heap[i] = t;
        heap_sift(lv->pool, lv->heap, 0, i);
    }
}

/* Tighten every level's heap to the most its share can still reach. The
 * share of level l is floor(left * weight_l / sum of weight_j, j >= l),
 * left being what the levels above got: min(survivors, share). Bounds on
 * left from bounds on what each level above gets (at least what its heap
 * holds, up to its share; at most its cap) give bounds on each share; a
 * heap over its upper bound drops its worst, which can then never be
 * reported. */
void epr_features_caps_update(epr_features_stream *st)
{
    int64_t ub_left = st->max_features;
    int64_t lb_left = ub_left;
    uint64_t wsum = 0;
    int l;
    for (l = 0; l < st->levels; l++)
        wsum += st->lv[l].weight;
    for (l = 0; l < st->levels; l++) {
        epr_flevel *lv = &st->lv[l];
        int last = l == st->levels - 1;
        int64_t ub_q = last ? ub_left : (int64_t)((uint64_t)ub_left * lv->weight / wsum);
        int64_t lb_q = last ? lb_left : (int64_t)((uint64_t)lb_left * lv->weight / wsum);
        if (ub_q < (int64_t)lv->heap_cap)
            lv->heap_cap = (uint32_t)ub_q;
        while (lv->n_heap > lv->heap_cap) {
            epr_features_slot_free(lv, lv->heap[0]);
            lv->heap[0] = lv->heap[--lv->n_heap];
            heap_sift(lv->pool, lv->heap, 0, lv->n_heap);
        }
        ub_left -= (int64_t)lv->n_heap < lb_q ? (int64_t)lv->n_heap : lb_q;
        lb_left -= (int64_t)lv->heap_cap;
        if (lb_left < 0)
            lb_left = 0;
        wsum -= lv->weight;
    }
}
