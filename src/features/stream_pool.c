/* The candidate store of a stream level: share slots of epr_feature and one
 * heap over every candidate still in the running, those of the open band
 * of cells (which a better corner of the same cell can still push out) and
 * those of closed bands alike. The number of candidates ranked before a
 * given one never falls (a corner leaves its cell only for a better one),
 * so once share rank before it, it can never be reported: a level never
 * holds more than its share, described or not. */
#include <string.h>
#include "features_internal.h"

typedef char float_holds_two_int16[sizeof(float) >= 2 * sizeof(int16_t) ? 1 : -1];

void epr_features_cand_xy(const epr_feature *f, int *x, int *y)
{
    int16_t p[2];
    memcpy(p, &f->angle, sizeof p);
    *x = p[0];
    *y = p[1];
}

void epr_features_cand_set_xy(epr_feature *f, int x, int y)
{
    int16_t p[2];
    p[0] = (int16_t)x;
    p[1] = (int16_t)y;
    memcpy(&f->angle, p, sizeof p);
}

/* Best first: higher score, then smaller y, then smaller x (a total order,
 * so every correct selection gives the same list). */
int epr_features_cand_before(const epr_feature *a, const epr_feature *b)
{
    int ax, ay, bx, by;
    if (a->score != b->score)
        return a->score > b->score;
    epr_features_cand_xy(a, &ax, &ay);
    epr_features_cand_xy(b, &bx, &by);
    if (ay != by)
        return ay < by;
    return ax < bx;
}

/* Restores the heap below node i: a parent ranks after its children. */
static void sift_down(const epr_feature *f, uint16_t *h, uint32_t i, uint32_t n)
{
    for (;;) {
        uint32_t c = 2 * i + 1;
        uint16_t t;
        if (c >= n) return;
        if (c + 1 < n && epr_features_cand_before(&f[h[c]], &f[h[c + 1]])) c++;
        if (!epr_features_cand_before(&f[h[i]], &f[h[c]])) return;
        t = h[i]; h[i] = h[c]; h[c] = t;
        i = c;
    }
}

static void sift_up(const epr_feature *f, uint16_t *h, uint32_t i)
{
    uint16_t s = h[i];
    while (i > 0) {
        uint32_t p = (i - 1) / 2;
        if (!epr_features_cand_before(&f[h[p]], &f[s])) break;
        h[i] = h[p];
        i = p;
    }
    h[i] = s;
}

/* The pending list: a kept candidate not yet described has no descriptor
 * yet, so its desc bytes hold the list's links (next, then previous). */
static uint32_t pend_link(const epr_feature *f, int k)
{
    uint32_t v;
    memcpy(&v, f->desc + 4 * k, sizeof v);
    return v;
}

static void pend_set(epr_feature *f, int k, uint32_t v)
{
    memcpy(f->desc + 4 * k, &v, sizeof v);
}

/* Slot s at the tail (candidates come in row order: the list stays sorted by row). */
static void pend_append(epr_features_stream *st, epr_flevel *lv, uint32_t s)
{
    pend_set(&st->store[s], 0, EPR_FCAND_NONE);
    pend_set(&st->store[s], 1, lv->pend_tail);
    if (lv->pend_tail == EPR_FCAND_NONE)
        lv->pend_head = s;
    else
        pend_set(&st->store[lv->pend_tail], 0, s);
    lv->pend_tail = s;
    lv->n_found++;
}

static void pend_unlink(epr_features_stream *st, epr_flevel *lv, uint32_t s)
{
    uint32_t next = pend_link(&st->store[s], 0), prev = pend_link(&st->store[s], 1);
    if (prev == EPR_FCAND_NONE)
        lv->pend_head = next;
    else
        pend_set(&st->store[prev], 0, next);
    if (next == EPR_FCAND_NONE)
        lv->pend_tail = prev;
    else
        pend_set(&st->store[next], 1, prev);
    lv->n_found--;
}

/* Heap entry i out; its slot joins the free ones just past the heap. */
static void heap_remove_at(epr_features_stream *st, epr_flevel *lv, uint32_t i)
{
    uint32_t last = --lv->n_heap;
    uint16_t s = lv->heap[i];
    if (!(st->store[s].level & EPR_FCAND_DESCRIBED))
        pend_unlink(st, lv, s);
    lv->heap[i] = lv->heap[last];
    lv->heap[last] = s;
    if (i == last)
        return;
    if (i > 0 && epr_features_cand_before(&st->store[lv->heap[(i - 1) / 2]], &st->store[lv->heap[i]]))
        sift_up(st->store, lv->heap, i);
    else
        sift_down(st->store, lv->heap, i, lv->n_heap);
}

static void heap_remove_slot(epr_features_stream *st, epr_flevel *lv, uint16_t s)
{
    uint32_t i = 0;
    while (lv->heap[i] != s)
        i++;
    heap_remove_at(st, lv, i);
}

/* Slot s out of its cell of the open band. */
static void bucket_remove(epr_features_stream *st, epr_flevel *lv, uint16_t s)
{
    int x, y, k, n;
    uint16_t *b;
    size_t cell;
    epr_features_cand_xy(&st->store[s], &x, &y);
    cell = (size_t)(x / st->cell_size);
    b = lv->bucket + cell * (size_t)st->cell_cap;
    n = lv->counts[cell];
    for (k = 0; b[k] != s; k++)
        ;
    for (; k + 1 < n; k++)
        b[k] = b[k + 1];
    lv->counts[cell] = (uint8_t)(n - 1);
}

/* Into the cell sorted by descending score; an equal score found later
 * (raster order) ranks after. */
static void bucket_put(epr_features_stream *st, epr_flevel *lv, size_t cell, uint16_t s)
{
    uint16_t *b = lv->bucket + cell * (size_t)st->cell_cap;
    int i = lv->counts[cell];
    while (i > 0 && st->store[b[i - 1]].score < st->store[s].score) {
        b[i] = b[i - 1];
        i--;
    }
    b[i] = s;
    lv->counts[cell]++;
}

/* A cell keeps its cell_cap best: a corner no better than the last of a
 * full cell is dropped, as is one the level's heap of share already beats
 * (then so is anything it would push out). cand_add takes a wanted one. */
int epr_features_cand_wanted(const epr_features_stream *st, const epr_flevel *lv, int64_t score, int x, int y)
{
    const size_t cell = (size_t)(x / st->cell_size);
    const uint16_t *b = lv->bucket + cell * (size_t)st->cell_cap;
    const int n = lv->counts[cell];
    epr_feature c;
    if (n == st->cell_cap && st->store[b[n - 1]].score >= score)
        return 0;
    if (lv->n_heap < lv->share)
        return 1;
    if (lv->n_heap == 0)
        return 0;
    c.score = score;
    epr_features_cand_set_xy(&c, x, y);
    return epr_features_cand_before(&c, &st->store[lv->heap[0]]);
}

void epr_features_cand_add(epr_features_stream *st, epr_flevel *lv, const epr_feature *c, int x, int y)
{
    const size_t cell = (size_t)(x / st->cell_size);
    const uint16_t *b = lv->bucket + cell * (size_t)st->cell_cap;
    int n = lv->counts[cell];
    uint16_t s;
    if (n == st->cell_cap) {
        /* the cell's last is in the heap and ranks after c: room for c */
        s = b[n - 1];
        lv->counts[cell] = (uint8_t)(n - 1);
        heap_remove_slot(st, lv, s);
    } else if (lv->n_heap == lv->share) {
        s = lv->heap[0];
        if (st->store[s].level & EPR_FCAND_OPEN)
            bucket_remove(st, lv, s);
        heap_remove_at(st, lv, 0);
    }
    s = lv->heap[lv->n_heap];
    st->store[s] = *c;
    epr_features_cand_set_xy(&st->store[s], x, y);
    st->store[s].level = EPR_FCAND_FOUND | EPR_FCAND_OPEN;
    lv->n_heap++;
    pend_append(st, lv, s);
    sift_up(st->store, lv->heap, lv->n_heap - 1);
    bucket_put(st, lv, cell, s);
}

void epr_features_band_finish(epr_features_stream *st, epr_flevel *lv)
{
    int cell, k;
    for (cell = 0; cell < lv->cells_x; cell++) {
        const uint16_t *b = lv->bucket + (size_t)cell * (size_t)st->cell_cap;
        for (k = 0; k < lv->counts[cell]; k++)
            st->store[b[k]].level = (uint8_t)(st->store[b[k]].level & ~EPR_FCAND_OPEN);
        lv->counts[cell] = 0;
    }
}

/* The pending list is sorted by row and the rows come in order: the
 * candidates of row y are at its head (none of an earlier row is left). */
void epr_features_describe_due(epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y)
{
    while (lv->pend_head != EPR_FCAND_NONE) {
        uint32_t s = lv->pend_head;
        epr_feature *f = &st->store[s];
        int cx, cy;
        epr_features_cand_xy(f, &cx, &cy);
        if (cy != y)
            return;
        pend_unlink(st, lv, s);
        f->angle_bin = epr_features_describe(rows, cx, f->desc);
        f->level = (uint8_t)(f->level | EPR_FCAND_DESCRIBED);
    }
}

/* Slot j of the level takes what slot h[j] held: the heap array, sorted
 * then free slots, is a permutation of the level's slots; followed cycle by
 * cycle, each entry set to its own slot once placed. */
static void permute(epr_feature *f, uint16_t *h, uint32_t base, uint32_t n)
{
    uint32_t i;
    for (i = 0; i < n; i++) {
        epr_feature t;
        uint32_t j = i;
        if (h[i] == base + i)
            continue;
        t = f[base + i];
        while (h[j] != base + i) {
            uint32_t k = h[j] - base;
            f[base + j] = f[base + k];
            h[j] = (uint16_t)(base + j);
            j = k;
        }
        f[base + j] = t;
        h[j] = (uint16_t)(base + j);
    }
}

void epr_features_level_emit(epr_features_stream *st, int l, epr_feature *out)
{
    epr_flevel *lv = &st->lv[l];
    uint32_t i;
    /* in-place heapsort: best first */
    for (i = lv->n_heap; i-- > 1;) {
        uint16_t t = lv->heap[0];
        lv->heap[0] = lv->heap[i];
        lv->heap[i] = t;
        sift_down(st->store, lv->heap, 0, i);
    }
    permute(st->store, lv->heap, lv->base, lv->share);
    if (lv->n_heap > 0 && out != st->store + lv->base)
        memmove(out, st->store + lv->base, lv->n_heap * sizeof *out);
    for (i = 0; i < lv->n_heap; i++) {
        out[i].angle = epr_features_bin_angle(out[i].angle_bin);
        out[i].level = (uint8_t)l;
    }
}
