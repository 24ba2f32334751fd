/* The plan: parameters, the plan's layout in the caller's buffer, and its
 * row table (geometry -> for every output row the columns that touch the
 * source, the span length N and the source rows read; from those the ring
 * height and the push schedule). The geometry itself is the generator's
 * (homography.c); the rows read come from the very spans the sampler will
 * use. */
#include "remap_internal.h"
#include "kernel/mat3.h"
#include "epirect/rotation.h"
#include <math.h>
#include <string.h>

#define MIN_ERROR_PX (1.0 / 512.0)   /* range of params.max_error_px */
#define MAX_ERROR_PX 1.0
#define FILL_MAX_8BIT 255u
/* Constant border: columns whose exact position lies within this box (1 px
 * beyond the region where any tap is inside) may read the source; the
 * integer positions decide the rest. */
#define TAP_BOX_MARGIN 2.0

epr_status epr_remap_pixel_size(epr_remap_pixel_format format, int *bytes)
{
    if (!bytes) return EPR_ERR_NULL;
    switch (format) {
    case EPR_REMAP_PIX_GRAY8: *bytes = 1; return EPR_OK;
    case EPR_REMAP_PIX_RGB8: *bytes = 3; return EPR_OK;
    case EPR_REMAP_PIX_RGBA8: *bytes = 4; return EPR_OK;
    case EPR_REMAP_PIX_GRAY16: *bytes = 2; return EPR_OK;
    case EPR_REMAP_PIX_NV12: *bytes = 1; return EPR_OK;
    case EPR_REMAP_PIX_YUYV: *bytes = 2; return EPR_OK;
    default: return EPR_ERR_ARG;
    }
}

/* Bytes per pixel of any format, the sub-plans' plane formats included
 * (0: unknown). */
static int fmt_bpp(epr_remap_pixel_format f)
{
    int b;
    if (f == PIX_UV8 || f == PIX_YUYV_Y) return 2;
    if (f == PIX_YUYV_UV) return 4;
    return epr_remap_pixel_size(f, &b) == EPR_OK ? b : 0;
}

/* Rows of a frame in memory numbering (NV12: Y rows, then UV rows). */
static int mem_rows(epr_remap_pixel_format f, int h) { return f == EPR_REMAP_PIX_NV12 ? h + h / 2 : h; }

/* Camera formats: even widths, NV12 even heights. */
static int yuv_sizes_ok(const epr_remap_params *p)
{
    if (!is_yuv_fmt(p->format)) return 1;
    if ((p->src_width & 1) || (p->dst_width & 1)) return 0;
    return p->format != EPR_REMAP_PIX_NV12 || !((p->src_height & 1) || (p->dst_height & 1));
}

epr_status epr_remap_params_default(epr_remap_params *p, int src_width, int src_height,
                                    int dst_width, int dst_height, epr_remap_pixel_format format)
{
    if (!p) return EPR_ERR_NULL;
    memset(p, 0, sizeof *p);
    p->src_width = src_width;
    p->src_height = src_height;
    p->dst_width = dst_width;
    p->dst_height = dst_height;
    p->format = format;
    p->border = EPR_REMAP_BORDER_CONSTANT;
    p->max_ring_rows = 0;
    p->max_error_px = DEFAULT_MAX_ERROR_PX;
    return EPR_OK;
}

static epr_status check_params(const epr_remap_params *p, int *bpp)
{
    int c, i;
    epr_status s;
    if (!p) return EPR_ERR_NULL;
    if (p->src_width < 1 || p->src_width > EPR_REMAP_MAX_SRC_DIM ||
        p->src_height < 1 || p->src_height > EPR_REMAP_MAX_SRC_DIM ||
        p->dst_width < 1 || p->dst_width > EPR_REMAP_MAX_DST_DIM ||
        p->dst_height < 1 || p->dst_height > EPR_REMAP_MAX_DST_DIM)
        return EPR_ERR_SIZE;
    s = epr_remap_pixel_size(p->format, bpp);
    if (s != EPR_OK) return s;
    if (!yuv_sizes_ok(p)) return EPR_ERR_SIZE;
    if (p->border != EPR_REMAP_BORDER_CONSTANT && p->border != EPR_REMAP_BORDER_REPLICATE) return EPR_ERR_ARG;
    if (p->max_ring_rows < 0) return EPR_ERR_SIZE;
    if (!isfinite(p->max_error_px)) return EPR_ERR_NOT_FINITE;
    if (p->max_error_px != 0.0 && (p->max_error_px < MIN_ERROR_PX || p->max_error_px > MAX_ERROR_PX))
        return EPR_ERR_ARG;
    c = channels_of(p->format);
    if (p->format != EPR_REMAP_PIX_GRAY16)
        for (i = 0; i < c; i++)
            if (p->fill[i] > FILL_MAX_8BIT) return EPR_ERR_ARG;
    return EPR_OK;
}

/* The plan's one layout (see carve): the plan, then its row table (and a
 * camera format's two sub-plan buffers, sub[i] of subn[i] bytes). Returns
 * the bytes from the aligned base; sets the plan's rows when carving. */
/* NOLINTNEXTLINE(misc-no-recursion): depth 1, a camera format's planes are never camera formats */
static size_t plan_layout(const epr_remap_params *p, unsigned char *base, void *sub[2], size_t subn[2])
{
    size_t off = 0;
    epr_remap_plan *pl = (epr_remap_plan *)carve(base, &off, sizeof(epr_remap_plan));
    row_info *rows = (row_info *)carve(base, &off, (size_t)mem_rows(p->format, p->dst_height) * sizeof(row_info));
    int i;
    if (pl) pl->rows = rows;
    for (i = 0; i < 2 && is_yuv_fmt(p->format); i++) {
        epr_remap_params sp;
        double pa[4];
        epr_rm_yuv_sub_params(p, i, &sp, pa);
        subn[i] = epr_rm_plan_bytes(&sp);
        sub[i] = carve(base, &off, subn[i]);
    }
    return off;
}

/* NOLINTNEXTLINE(misc-no-recursion): see plan_layout */
size_t epr_rm_plan_bytes(const epr_remap_params *p)
{
    void *sub[2];
    size_t subn[2];
    return MEM_ALIGN + plan_layout(p, NULL, sub, subn);
}

epr_status epr_remap_plan_size(const epr_remap_params *p, size_t *bytes)
{
    int bpp;
    epr_status s;
    if (!p || !bytes) return EPR_ERR_NULL;
    s = check_params(p, &bpp);
    if (s != EPR_OK) return s;
    *bytes = epr_rm_plan_bytes(p);
    return EPR_OK;
}

/* A span reading source rows lo..hi - 1 and hi (clamped as the border
 * reads them) into [*yf, *yl]. */
static void reads_add(const epr_remap_plan *pl, int32_t lo, int32_t hi, int *yf, int *yl)
{
    const int sh = pl->p.src_height;
    if (pl->p.border == EPR_REMAP_BORDER_REPLICATE) {
        lo = lo < 0 ? 0 : lo >= sh ? sh - 1 : lo;
        hi = hi < 0 ? 0 : hi >= sh ? sh - 1 : hi;
    } else {
        if (hi < 0 || lo > sh - 1) return;   /* reads nothing */
        if (lo < 0) lo = 0;
        if (hi > sh - 1) hi = sh - 1;
    }
    if (lo < *yf) *yf = lo;
    if (hi > *yl) *yl = hi;
}

/* Source rows [*yf, *yl] that output row v reads, from the spans the
 * sampler will use (*yf > *yl: none). A lens row's one-pixel spans each
 * read rows ya, ya + 1, so its least and greatest ya among those that read
 * anything (constant border: ya in [-1, sh - 1]) give the same range. */
static void row_reads(const epr_remap_plan *pl, int v, span *spans, int *yf, int *yl)
{
    const int sh = pl->p.src_height, cst = pl->p.border != EPR_REMAP_BORDER_REPLICATE;
    int u = pl->rows[v].u_lo, n, k;
    *yf = sh;
    *yl = -1;
    if (pl->gen == GEN_LENS) {
        int32_t mn, mx;
        epr_rm_lens_reads(pl, v, cst ? -1 : INT32_MIN, cst ? sh - 1 : INT32_MAX, &mn, &mx);
        if (mn <= mx) reads_add(pl, mn, mx + 1, yf, yl);
    } else {
        while ((n = gen_spans(pl, v, &u, spans)) > 0) {
            for (k = 0; k < n; k++) {
                int32_t ya, yb;
                span_rows(&spans[k], &ya, &yb);
                reads_add(pl, ya < yb ? ya : yb, (ya < yb ? yb : ya) + 1, yf, yl);
            }
        }
    }
    if (*yl < *yf) { *yf = 1; *yl = 0; }   /* canonical empty range */
}

/* The constant border's tap box (see TAP_BOX_MARGIN). */
static void tap_box(const epr_remap_plan *pl, double box[4])
{
    box[0] = -TAP_BOX_MARGIN;
    box[1] = (double)pl->p.src_width + TAP_BOX_MARGIN - 1.0;
    box[2] = -TAP_BOX_MARGIN;
    box[3] = (double)pl->p.src_height + TAP_BOX_MARGIN - 1.0;
}

/* Columns and span length of row v (f: the homography's float path, or
 * NULL); returns whether f gave both. */
static int row_columns(epr_remap_plan *pl, int v, double err, const hom_fast *f)
{
    row_info *ri = &pl->rows[v];
    int ulo = 0, uhi = pl->p.dst_width - 1, n = EPR_REMAP_MAX_SPAN, fast = f != NULL;
    ri->knot = 0;   /* a row without columns keeps it: the next row's search starts from it */
    if (pl->p.border == EPR_REMAP_BORDER_CONSTANT && !(fast && epr_rm_hom_columns_fast(pl, f, v, &ulo, &uhi))) {
        double box[4];
        tap_box(pl, box);
        gen_columns(pl, v, box, &ulo, &uhi);
        fast = 0;
    }
    if (uhi >= ulo && !(f && epr_rm_hom_span_len_fast(f, v, ulo, uhi + 1, &n))) {
        n = gen_span_len(pl, v, ulo, uhi + 1, err);
        fast = 0;
    }
    ri->u_lo = (int16_t)ulo;
    ri->u_hi = (int16_t)uhi;
    ri->span = (int16_t)n;
    if (uhi >= ulo) {
        if (ri->span < pl->min_span) pl->min_span = ri->span;
        if (ri->span > pl->max_span) pl->max_span = ri->span;
    }
    return fast;
}

/* The row table and the figures derived from it (ring height, push
 * schedule, windows). A homography's rows take the float path where it
 * decides (hom_rows.c: the same table). */
int epr_rm_build_rows(epr_remap_plan *pl, double err, int fast)
{
    span spans[SPAN_CHUNK];
    hom_fast hf;
    const hom_fast *f = NULL;
    int v, running = -1, nfast = 0;
    pl->min_span = EPR_REMAP_MAX_SPAN;
    pl->max_span = 1;
    pl->ring_rows = pl->window_rows = pl->first_output_after = pl->max_row_lag = 0;
    if (fast && pl->gen == GEN_HOMOGRAPHY) {
        double box[4];
        tap_box(pl, box);
        epr_rm_hom_fast_setup(pl, box, err, &hf);
        f = &hf;
    }
    for (v = 0; v < pl->p.dst_height; v++) {
        int yf, yl, rf = row_columns(pl, v, err, f);
        if (!(f && epr_rm_hom_reads_fast(pl, f, v, &yf, &yl))) {
            row_reads(pl, v, spans, &yf, &yl);
            rf = 0;
        }
        nfast += rf;
        epr_rm_schedule_row(pl, v, yf, yl, &running);
    }
    if (pl->min_span > pl->max_span) pl->min_span = pl->max_span;
    return nfast;
}

void epr_rm_schedule_row(epr_remap_plan *pl, int v, int yf, int yl, int *running)
{
    row_info *ri = &pl->rows[v];
    ri->y_first = (int16_t)yf;
    ri->y_last = (int16_t)yl;
    if (yl >= yf) {
        if (yl > *running) *running = yl;
        if (yl - yf + 1 > pl->window_rows) pl->window_rows = yl - yf + 1;
        /* Push emits v once row `running` is in; the ring must then still
         * hold y_first. */
        if (*running - yf + 1 > pl->ring_rows) pl->ring_rows = *running - yf + 1;
    }
    ri->emit_after = (int16_t)*running;
    if (v == 0) pl->first_output_after = *running + 1;
    if (*running - v > pl->max_row_lag) pl->max_row_lag = *running - v;
}

/* A plan in buf[bytes] for the generator gen_init sets up from geometry:
 * the layout, the generator (or a camera format's sub-plans), then the row
 * table. p is checked by the caller. */
epr_status epr_rm_plan_build(const epr_remap_params *p, const double *pa, gen_init_fn gen_init,
                             const void *geometry, void *buf, size_t bytes, epr_remap_plan **plan)
{
    epr_remap_plan *pl;
    unsigned char *base;
    void *sub[2];
    size_t subn[2], need = epr_rm_plan_bytes(p);
    epr_status s;
    if (bytes < need) return EPR_ERR_WORKSPACE;
    base = align_ptr(buf);
    pl = (epr_remap_plan *)(void *)base;
    memset(pl, 0, sizeof *pl);
    (void)plan_layout(p, base, sub, subn);
    pl->p = *p;
    pl->bpp = fmt_bpp(p->format);
    pl->bytes = need;
    pl->kernel = epr_rm_kernel_best();
    pl->in_rows = mem_rows(p->format, p->src_height);
    pl->out_rows = mem_rows(p->format, p->dst_height);
    if (pa) {
        pl->pa_set = 1;
        memcpy(pl->pa, pa, sizeof pl->pa);
    }
    if (is_yuv_fmt(p->format)) {
        s = epr_rm_yuv_build(pl, sub, subn, gen_init, geometry);
        if (s != EPR_OK) return s;
    } else {
        s = gen_init(pl, geometry);
        if (s != EPR_OK) return s;
        (void)epr_rm_build_rows(pl, p->max_error_px == 0.0 ? DEFAULT_MAX_ERROR_PX : p->max_error_px, 1);
    }
    if (p->max_ring_rows > 0 && (pl->ring_rows > p->max_ring_rows || pl->chroma_ring_rows > p->max_ring_rows))
        return EPR_ERR_RING_LIMIT;
    pl->magic = PLAN_MAGIC;
    *plan = pl;
    return EPR_OK;
}

/* The homography generator, for a plane plan on A^-1 H A (A: pl->pa as a
 * matrix, plane -> luma coordinates). */
static epr_status hom_init(epr_remap_plan *pl, const void *Hv)
{
    const epr_mat3 *H = (const epr_mat3 *)Hv;
    epr_mat3 Hp;
    double A[9] = {0}, Ai[9] = {0}, t[9];
    if (!pl->pa_set) return epr_rm_hom_init(pl, H);
    if (!epr_k_all_finite(H->m, 9)) return EPR_ERR_NOT_FINITE;
    A[0] = pl->pa[0]; A[2] = pl->pa[1]; A[4] = pl->pa[2]; A[5] = pl->pa[3]; A[8] = 1.0;
    Ai[0] = 1.0 / pl->pa[0]; Ai[2] = -pl->pa[1] / pl->pa[0];
    Ai[4] = 1.0 / pl->pa[2]; Ai[5] = -pl->pa[3] / pl->pa[2]; Ai[8] = 1.0;
    epr_k_m3_mul(H->m, A, t);
    epr_k_m3_mul(Ai, t, Hp.m);
    return epr_rm_hom_init(pl, &Hp);
}

epr_status epr_remap_plan_init(const epr_mat3 *H, const epr_remap_params *p,
                               void *buf, size_t bytes, epr_remap_plan **plan)
{
    int bpp;
    epr_status s;
    if (!H || !p || !buf || !plan) return EPR_ERR_NULL;
    s = check_params(p, &bpp);
    if (s != EPR_OK) return s;
    return epr_rm_plan_build(p, NULL, hom_init, H, buf, bytes, plan);
}

static epr_status lens_init(epr_remap_plan *pl, const void *m) { return epr_rm_lens_init(pl, (const epr_rm_lens_map *)m); }

/* K upper triangular, K[8] = 1, fx, fy > 0 (finite checked before). */
static int camera_ok(const epr_mat3 *K)
{
    const double *k = K->m;
    return k[3] == 0.0 && k[6] == 0.0 && k[7] == 0.0 && k[8] == 1.0 && k[0] > 0.0 && k[4] > 0.0;
}

epr_status epr_remap_plan_init_lens(const epr_mat3 *K_new, const epr_mat3 *R, const epr_mat3 *K_src,
                                    const epr_lens *lens, const epr_remap_params *p,
                                    void *buf, size_t bytes, epr_remap_plan **plan)
{
    epr_rm_lens_map m;
    epr_vec3 axis;
    double th;
    int bpp;
    epr_status s;
    if (!K_new || !R || !K_src || !lens || !p || !buf || !plan) return EPR_ERR_NULL;
    s = check_params(p, &bpp);
    if (s != EPR_OK) return s;
    if (!epr_k_all_finite(K_new->m, 9) || !epr_k_all_finite(R->m, 9) || !epr_k_all_finite(K_src->m, 9))
        return EPR_ERR_NOT_FINITE;
    if (!camera_ok(K_new) || !camera_ok(K_src)) return EPR_ERR_ARG;
    if (epr_rotation_axis_angle(R, &axis, &th) != EPR_OK) return EPR_ERR_NOT_ROTATION;
    s = epr_lens_check_radius(lens, 0.0);   /* the lens is one epr_lens_init built */
    if (s != EPR_OK) return s;
    m.K_new = K_new;
    m.R = R;
    m.K_src = K_src;
    m.lens = lens;
    return epr_rm_plan_build(p, NULL, lens_init, &m, buf, bytes, plan);
}

size_t epr_rm_src_row_bytes(const epr_remap_plan *pl)
{
    return (size_t)pl->p.src_width * (size_t)pl->bpp;
}

size_t epr_rm_dst_row_bytes(const epr_remap_plan *pl)
{
    return (size_t)pl->p.dst_width * (size_t)pl->bpp;
}

epr_status epr_remap_plan_info(const epr_remap_plan *plan, epr_remap_info *info)
{
    if (!plan || !info) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    info->ring_rows = plan->ring_rows;
    info->window_rows = plan->window_rows;
    info->first_output_after = plan->first_output_after;
    info->max_row_lag = plan->max_row_lag;
    info->min_span = plan->min_span;
    info->max_span = plan->max_span;
    info->plan_bytes = plan->bytes;
    (void)epr_remap_ring_size(plan, 0, &info->ring_bytes);
    info->scratch_bytes = epr_rm_work_bytes(plan);
    info->src_row_bytes = epr_rm_src_row_bytes(plan);
    info->dst_row_bytes = epr_rm_dst_row_bytes(plan);
    info->int_spans = plan->int_spans != 0;
    info->chroma_ring_rows = plan->chroma_ring_rows;
    return EPR_OK;
}

epr_status epr_remap_row_range(const epr_remap_plan *plan, int v, int *y_first, int *y_last)
{
    if (!plan || !y_first || !y_last) return EPR_ERR_NULL;
    if (!plan_ok(plan)) return EPR_ERR_ARG;
    if (v < 0 || v >= plan->out_rows) return EPR_ERR_SIZE;
    *y_first = plan->rows[v].y_first;
    *y_last = plan->rows[v].y_last;
    return EPR_OK;
}
