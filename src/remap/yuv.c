/* The camera formats (NV12, YUYV): a plan of such a format is a container
 * of two plane plans built with the same generator and geometry, luma on
 * the pixel grid and chroma on its own grid (pa: chroma -> luma
 * coordinates, per the siting of remap.h). The container's row table, in
 * memory-row numbering, carries what the drivers need: the source rows of
 * each output row and the push schedule. */
#include "remap_internal.h"
#include <string.h>

/* MPEG-2 siting: NV12 chroma (i, j) at luma (2i, 2j + 1/2); YUYV chroma i
 * at luma (2i, y). */
static const double PA_NV12[4] = {2.0, 0.0, 2.0, 0.5};
static const double PA_YUYV[4] = {2.0, 0.0, 1.0, 0.0};

void epr_rm_yuv_sub_params(const epr_remap_params *p, int i, epr_remap_params *sp, double *pa)
{
    const int nv12 = p->format == EPR_REMAP_PIX_NV12;
    *sp = *p;
    sp->max_ring_rows = 0;
    memset(sp->fill, 0, sizeof sp->fill);
    if (i == 0) {
        sp->format = nv12 ? EPR_REMAP_PIX_GRAY8 : PIX_YUYV_Y;
        sp->fill[0] = p->fill[0];
        pa[0] = 1.0; pa[1] = 0.0; pa[2] = 1.0; pa[3] = 0.0;
        return;
    }
    sp->format = nv12 ? PIX_UV8 : PIX_YUYV_UV;
    sp->fill[0] = p->fill[1];
    sp->fill[1] = p->fill[2];
    sp->src_width = p->src_width / 2;
    sp->dst_width = p->dst_width / 2;
    if (nv12) {
        sp->src_height = p->src_height / 2;
        sp->dst_height = p->dst_height / 2;
    }
    memcpy(pa, nv12 ? PA_NV12 : PA_YUYV, 4 * sizeof(double));
}

/* Push sequence index of memory row y of an NV12 source (Y 2j, Y 2j+1, UV
 * j); -1 stays -1 (nothing needed). */
static int nv12_seq(int h, int y)
{
    if (y < 0) return -1;
    return y < h ? y + y / 2 : 3 * (y - h) + 2;
}

/* NV12: the Y rows and UV rows are two independent streams; each plane's
 * ring is its sub-plan's, and the schedule is in sequence indices. */
static void nv12_schedule(plan_t *pl)
{
    const plan_t *L = pl->sub[0], *C = pl->sub[1];
    const int sh = pl->p.src_height, dh = pl->p.dst_height;
    int r;
    for (r = 0; r < pl->out_rows; r++) {
        const row_info *s = r < dh ? &L->rows[r] : &C->rows[r - dh];
        row_info *d = &pl->rows[r];
        *d = *s;
        if (r >= dh && s->y_last >= s->y_first) {
            d->y_first = (int16_t)(s->y_first + sh);
            d->y_last = (int16_t)(s->y_last + sh);
        }
        d->emit_after = (int16_t)nv12_seq(sh, r < dh ? s->emit_after : (s->emit_after < 0 ? -1 : s->emit_after + sh));
    }
    pl->ring_rows = L->ring_rows;
    pl->chroma_ring_rows = C->ring_rows;
    pl->window_rows = L->window_rows > C->window_rows ? L->window_rows : C->window_rows;
    pl->first_output_after = L->first_output_after;
    pl->max_row_lag = L->max_row_lag;
}

/* YUYV: one packed row feeds both planes: each output row reads the union
 * of its two planes' rows. */
static void yuyv_schedule(plan_t *pl)
{
    const plan_t *L = pl->sub[0], *C = pl->sub[1];
    int v, running = -1;
    for (v = 0; v < pl->out_rows; v++) {
        const row_info *a = &L->rows[v], *b = &C->rows[v];
        int yf = a->y_first, yl = a->y_last;
        if (b->y_last >= b->y_first) {
            if (yl < yf) { yf = b->y_first; yl = b->y_last; }
            else {
                if (b->y_first < yf) yf = b->y_first;
                if (b->y_last > yl) yl = b->y_last;
            }
        }
        pl->rows[v] = *a;
        epr_rm_schedule_row(pl, v, yf, yl, &running);
    }
}

epr_status epr_rm_yuv_build(plan_t *pl, void *const subbuf[2], const size_t subbytes[2],
                            gen_init_fn gen_init, const void *geometry)
{
    int i;
    for (i = 0; i < 2; i++) {
        epr_remap_params sp;
        double pa[4];
        plan_t *sub;
        epr_status s;
        epr_rm_yuv_sub_params(&pl->p, i, &sp, pa);
        s = epr_rm_plan_build(&sp, i ? pa : NULL, gen_init, geometry, subbuf[i], subbytes[i], &sub);
        if (s != EPR_OK) return s;
        pl->sub[i] = sub;
    }
    pl->int_spans = pl->sub[0]->int_spans && pl->sub[1]->int_spans;
    pl->min_span = pl->sub[0]->min_span < pl->sub[1]->min_span ? pl->sub[0]->min_span : pl->sub[1]->min_span;
    pl->max_span = pl->sub[0]->max_span > pl->sub[1]->max_span ? pl->sub[0]->max_span : pl->sub[1]->max_span;
    if (pl->p.format == EPR_REMAP_PIX_NV12) nv12_schedule(pl);
    else yuyv_schedule(pl);
    return EPR_OK;
}

void epr_rm_yuv_sample_row(const plan_t *pl, const remap_work *w, int r, unsigned char *dst)
{
    if (pl->p.format == EPR_REMAP_PIX_NV12) {
        if (r < pl->p.dst_height) {
            epr_rm_sample_row(pl->sub[0], w, r, dst);
        } else {
            /* the chroma plane's row j is memory row src_height + j */
            remap_work wc;
            wc.tab = w->tab + pl->p.src_height;
            wc.spans = w->spans;
            epr_rm_sample_row(pl->sub[1], &wc, r - pl->p.dst_height, dst);
        }
        return;
    }
    epr_rm_sample_row(pl->sub[0], w, r, dst);
    epr_rm_sample_row(pl->sub[1], w, r, dst);
}
