/* The samplers of the camera formats' planes that are not GRAY8 (the NV12
 * luma plane is, and takes sample.c's): the NV12 chroma plane (U,V
 * interleaved) and a YUYV row's luma and chroma. Portable C; the same
 * bilinear arithmetic as sample.c (8-bit weights, round-half-up of the
 * exact weighted sum), so a plane's bytes equal those a GRAY8 plan of the
 * same plane would make. Source and output rows share the packing; a
 * plane writes only its own bytes of the output row. */
#include "remap_internal.h"

/* Packing of a plane: ps bytes from one sample to the next, C channels at
 * byte offsets off[c]. */
typedef struct plane_pack {
    int ps, C, off[2];
} plane_pack;

static plane_pack pack_of(epr_remap_pixel_format f)
{
    plane_pack k;
    k.ps = f == PIX_YUYV_UV ? 4 : 2;
    k.C = f == PIX_YUYV_Y ? 1 : 2;
    k.off[0] = f == PIX_YUYV_UV ? 1 : 0;
    k.off[1] = f == PIX_YUYV_UV ? 3 : 1;
    return k;
}

static void plane_interior(const plane_pack *k, const span *s, const unsigned char *const *tab, unsigned char *o)
{
    int32_t x = s->x - ((int32_t)SAFE << 16), y = s->y - ((int32_t)SAFE << 16);
    int32_t dx = s->dx, dy = s->dy, i, n = s->n;
    const int ps = k->ps;
    int c;
    for (i = 0; i < n; i++, o += ps, x += dx, y += dy) {
        uint32_t qx = (uint32_t)x >> 8, qy = (uint32_t)y >> 8;
        int32_t fx = (int32_t)(qx & 255u), fy = (int32_t)(qy & 255u);
        const unsigned char *r0 = tab[qy >> 8] + (qx >> 8) * (uint32_t)ps;
        const unsigned char *r1 = tab[(qy >> 8) + 1] + (qx >> 8) * (uint32_t)ps;
        for (c = 0; c < k->C; c++) {
            const int a = k->off[c];
            int32_t top = ((int32_t)r0[a] << 8) + ((int32_t)r0[a + ps] - r0[a]) * fx;
            int32_t bot = ((int32_t)r1[a] << 8) + ((int32_t)r1[a + ps] - r1[a]) * fx;
            o[a] = (unsigned char)((top * 256 + (bot - top) * fy + 32768) >> 16);
        }
    }
}

/* The value of tap (ix, iy) of channel c, with the border (constant: the
 * fill; replicate: the nearest edge sample). */
static uint32_t plane_tap(const plan_t *pl, const plane_pack *k, const unsigned char *const *tab,
                          int32_t ix, int32_t iy, int c)
{
    const int sw = pl->p.src_width, sh = pl->p.src_height;
    if (pl->p.border == EPR_REMAP_BORDER_REPLICATE) {
        ix = ix < 0 ? 0 : ix >= sw ? sw - 1 : ix;
        iy = iy < 0 ? 0 : iy >= sh ? sh - 1 : iy;
    } else if (ix < 0 || ix >= sw || iy < 0 || iy >= sh) {
        return pl->p.fill[c];
    }
    return tab[iy][ix * k->ps + k->off[c]];
}

/* Border-aware: as sample.c's edge_span (a pixel with no tap inside is
 * exactly the fill). */
static void plane_edge(const plan_t *pl, const plane_pack *k, const span *s, const unsigned char *const *tab,
                       unsigned char *o)
{
    const int sw = pl->p.src_width, sh = pl->p.src_height;
    const int rep = pl->p.border == EPR_REMAP_BORDER_REPLICATE;
    int32_t x = s->x, y = s->y, i;
    int c;
    for (i = 0; i < s->n; i++, o += k->ps, x += s->dx, y += s->dy) {
        int32_t qx = x >> 8, qy = y >> 8;
        uint32_t fx = (uint32_t)qx & 255u, fy = (uint32_t)qy & 255u;
        int32_t ix = (qx >> 8) - SAFE, iy = (qy >> 8) - SAFE;
        int none = ix + 1 < 0 || ix >= sw || iy + 1 < 0 || iy >= sh;
        for (c = 0; c < k->C; c++) {
            uint32_t top, bot;
            if (!rep && none) {
                o[k->off[c]] = (unsigned char)pl->p.fill[c];
                continue;
            }
            top = plane_tap(pl, k, tab, ix, iy, c) * (256u - fx) + plane_tap(pl, k, tab, ix + 1, iy, c) * fx;
            bot = plane_tap(pl, k, tab, ix, iy + 1, c) * (256u - fx) + plane_tap(pl, k, tab, ix + 1, iy + 1, c) * fx;
            o[k->off[c]] = (unsigned char)((top * (256u - fy) + bot * fy + 32768u) >> 16);
        }
    }
}

static void plane_fill(const plan_t *pl, const plane_pack *k, unsigned char *o, int n)
{
    int i, c;
    for (i = 0; i < n; i++, o += k->ps)
        for (c = 0; c < k->C; c++) o[k->off[c]] = (unsigned char)pl->p.fill[c];
}

void epr_rm_sample_plane_row(const plan_t *pl, const remap_work *w, int v, unsigned char *dst)
{
    const row_info *ri = &pl->rows[v];
    const plane_pack k = pack_of(pl->p.format);
    const unsigned char *const *tab = w->tab;
    span *const spans = w->spans;
    int u = ri->u_lo, i, n;
    plane_fill(pl, &k, dst, ri->u_lo);
    while ((n = gen_spans(pl, v, &u, spans)) > 0) {
        for (i = 0; i < n; i++) {
            const span *s = &spans[i];
            unsigned char *o = dst + (size_t)s->u0 * (size_t)k.ps;
            if (s->interior) plane_interior(&k, s, tab, o);
            else plane_edge(pl, &k, s, tab, o);
        }
    }
    if (ri->u_hi >= ri->u_lo)
        plane_fill(pl, &k, dst + (size_t)(ri->u_hi + 1) * (size_t)k.ps, pl->p.dst_width - 1 - ri->u_hi);
    else
        plane_fill(pl, &k, dst + (size_t)ri->u_lo * (size_t)k.ps, pl->p.dst_width - ri->u_lo);
}
