/* The frame and pull drivers and row_coords: each fills the source-row
 * table of the caller's scratch and has sample.c produce the row (or, for
 * row_coords, lists the generator's positions). The push driver is ring.c. */
#include "remap_internal.h"

/* A stride whose last row offset (rows - 1) * stride wraps size_t (32 bits
 * on the M4) describes no buffer: refused, not wrapped into a wrong row. */
static int stride_wraps(size_t stride, int rows)
{
    return rows > 1 && stride > SIZE_MAX / (size_t)(rows - 1);
}

static epr_status check_rows(const epr_remap_plan *pl, const void *ptr, size_t stride)
{
    if (stride < epr_rm_src_row_bytes(pl) && pl->p.src_height > 1) return EPR_ERR_SIZE;
    if (stride_wraps(stride, pl->in_rows)) return EPR_ERR_SIZE;
    if (pl->p.format == EPR_REMAP_PIX_GRAY16 && (((uintptr_t)ptr & 1u) || (stride & 1u))) return EPR_ERR_ARG;
    return EPR_OK;
}

/* The plane plan whose positions row_coords lists for output row *v
 * (memory numbering; NV12 chroma rows: the chroma plane's row). */
static const epr_remap_plan *coords_plane(const epr_remap_plan *pl, int *v)
{
    if (!is_yuv_fmt(pl->p.format)) return pl;
    if (*v < pl->p.dst_height) return pl->sub[0];
    *v -= pl->p.dst_height;
    return pl->sub[1];
}

epr_status epr_remap_row_coords(const epr_remap_plan *plan, int v, int32_t *x16, int32_t *y16,
                                int *u_lo, int *u_hi, void *scratch, size_t scratch_bytes)
{
    remap_work w;
    int u, n, i, k;
    epr_status st;
    if (!plan || !x16 || !y16 || !u_lo || !u_hi || !scratch) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    if (v < 0 || v >= plan->out_rows) return EPR_ERR_SIZE;
    st = epr_rm_work_bind(plan, scratch, scratch_bytes, &w);
    if (st != EPR_OK) return st;
    plan = coords_plane(plan, &v);
    *u_lo = plan->rows[v].u_lo;
    *u_hi = plan->rows[v].u_hi;
    u = *u_lo;
    while ((n = gen_spans(plan, v, &u, w.spans)) > 0)
        for (i = 0; i < n; i++) {
            /* locals: the stores could alias the span */
            const span *s = &w.spans[i];
            int32_t x = s->x - BIAS16, y = s->y - BIAS16, dx = s->dx, dy = s->dy, len = s->n;
            int32_t *xo = x16 + s->u0, *yo = y16 + s->u0;
            for (k = 0; k < len; k++, x += dx, y += dy) {
                xo[k] = x;
                yo[k] = y;
            }
        }
    return EPR_OK;
}

epr_status epr_remap_frame(const epr_remap_plan *plan, const void *src, size_t src_stride,
                           void *dst, size_t dst_stride, void *scratch, size_t scratch_bytes)
{
    const unsigned char *s = (const unsigned char *)src;
    unsigned char *d = (unsigned char *)dst;
    remap_work w;
    int v, y;
    epr_status st;
    if (!plan || !src || !dst || !scratch) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    st = check_rows(plan, src, src_stride);
    if (st != EPR_OK) return st;
    if (dst_stride < epr_rm_dst_row_bytes(plan) && plan->p.dst_height > 1) return EPR_ERR_SIZE;
    if (stride_wraps(dst_stride, plan->out_rows)) return EPR_ERR_SIZE;
    if (plan->p.format == EPR_REMAP_PIX_GRAY16 && (((uintptr_t)dst & 1u) || (dst_stride & 1u))) return EPR_ERR_ARG;
    st = epr_rm_work_bind(plan, scratch, scratch_bytes, &w);
    if (st != EPR_OK) return st;
    for (v = 0; v < plan->out_rows; v++) {
        const row_info *ri = &plan->rows[v];
        for (y = ri->y_first; y <= ri->y_last; y++) w.tab[y] = s + (size_t)y * src_stride;
        epr_rm_sample_row(plan, &w, v, d + (size_t)v * dst_stride);
    }
    return EPR_OK;
}

epr_status epr_remap_pull_row(const epr_remap_plan *plan, int v, epr_remap_src_row_fn src_row,
                              void *user, void *dst_row, void *scratch, size_t scratch_bytes)
{
    const row_info *ri;
    remap_work w;
    int y;
    epr_status st;
    if (!plan || !src_row || !dst_row || !scratch) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    if (v < 0 || v >= plan->out_rows) return EPR_ERR_SIZE;
    if (plan->p.format == EPR_REMAP_PIX_GRAY16 && ((uintptr_t)dst_row & 1u)) return EPR_ERR_ARG;
    st = epr_rm_work_bind(plan, scratch, scratch_bytes, &w);
    if (st != EPR_OK) return st;
    ri = &plan->rows[v];
    for (y = ri->y_first; y <= ri->y_last; y++) {
        const void *r = src_row(user, y);
        if (!r) return EPR_ERR_RING_MISS;
        if (plan->p.format == EPR_REMAP_PIX_GRAY16 && ((uintptr_t)r & 1u)) return EPR_ERR_ARG;
        w.tab[y] = (const unsigned char *)r;
    }
    epr_rm_sample_row(plan, &w, v, (unsigned char *)dst_row);
    return EPR_OK;
}
