/* Warp a cli_image under a homography through the library's remap.
 * The remap takes gray8, RGB8, RGBA8 and gray16; other layouts are split
 * into planes, warped as gray, and merged back. */
#include <stdlib.h>
#include <string.h>
#include "image_warp.h"

/* 1 until the library's remap lands: a plain double-precision bilinear
 * warp with the same conventions stands in (one pass per call). */
#ifndef CLI_WARP_REFERENCE
#define CLI_WARP_REFERENCE 1
#endif

#if CLI_WARP_REFERENCE
#include <math.h>

/* Reference: dst(u, v) = bilinear src at H^-1 (u, v); taps outside the
 * source take fill. Same contract as the remap in constant-border mode. */
static epr_status warp_pass(const unsigned char *src, size_t sstride, int sw, int sh,
                            int channels, int bytes, const epr_mat3 *H, int dw, int dh,
                            unsigned fill, unsigned char *dst, size_t dstride,
                            cli_warp_stats *st)
{
    epr_mat3 Hi;
    epr_status s = epr_mat3_inverse(H, &Hi);
    const double *h;
    double wc[4];
    int u, v, c, k;
    if (s < 0)
        return s;
    h = Hi.m;
    wc[0] = h[8];
    wc[1] = h[6] * dw + h[8];
    wc[2] = h[7] * (dh - 1) + h[8];
    wc[3] = h[6] * dw + h[7] * (dh - 1) + h[8];
    for (k = 1; k < 4; k++)
        if (wc[k] * wc[0] <= 0)
            return EPR_ERR_W_SIGN;
    if (wc[0] == 0)
        return EPR_ERR_W_SIGN;
    for (v = 0; v < dh; v++) {
        unsigned char *orow = dst + (size_t)v * dstride;
        for (u = 0; u < dw; u++) {
            double w = h[6] * u + h[7] * v + h[8];
            double x = (h[0] * u + h[1] * v + h[2]) / w, y = (h[3] * u + h[4] * v + h[5]) / w;
            double fx, fy;
            long x0, y0;
            if (!(x > -2.0 && x < sw + 1.0 && y > -2.0 && y < sh + 1.0)) {
                for (c = 0; c < channels; c++) {
                    if (bytes == 2)
                        ((uint16_t *)(void *)orow)[(size_t)u * channels + c] = (uint16_t)fill;
                    else
                        orow[(size_t)u * channels + c] = (unsigned char)fill;
                }
                continue;
            }
            x0 = (long)floor(x);
            y0 = (long)floor(y);
            fx = x - x0;
            fy = y - y0;
            for (c = 0; c < channels; c++) {
                double tap[4], r;
                int t;
                for (t = 0; t < 4; t++) {
                    long xx = x0 + (t & 1), yy = y0 + (t >> 1);
                    if (xx < 0 || yy < 0 || xx >= sw || yy >= sh) {
                        tap[t] = fill;
                    } else {
                        const unsigned char *row = src + (size_t)yy * sstride;
                        tap[t] = bytes == 2 ? ((const uint16_t *)(const void *)row)[(size_t)xx * channels + c]
                                            : row[(size_t)xx * channels + c];
                    }
                }
                r = (1 - fy) * ((1 - fx) * tap[0] + fx * tap[1]) + fy * ((1 - fx) * tap[2] + fx * tap[3]);
                if (bytes == 2)
                    ((uint16_t *)(void *)orow)[(size_t)u * channels + c] = (uint16_t)floor(r + 0.5);
                else
                    orow[(size_t)u * channels + c] = (unsigned char)floor(r + 0.5);
            }
        }
    }
    if (st)
        st->passes++;
    return EPR_OK;
}
#else

static epr_status warp_pass(const unsigned char *src, size_t sstride, int sw, int sh,
                            int channels, int bytes, const epr_mat3 *H, int dw, int dh,
                            unsigned fill, unsigned char *dst, size_t dstride,
                            cli_warp_stats *st)
{
    epr_remap_params p;
    epr_remap_plan *plan = NULL;
    epr_remap_info info;
    epr_pixel_format fmt;
    size_t bytes_needed = 0;
    void *buf;
    epr_status s;
    int c;

    if (bytes == 2 && channels == 1)
        fmt = EPR_PIX_GRAY16;
    else if (bytes == 1 && channels == 1)
        fmt = EPR_PIX_GRAY8;
    else if (bytes == 1 && channels == 3)
        fmt = EPR_PIX_RGB8;
    else if (bytes == 1 && channels == 4)
        fmt = EPR_PIX_RGBA8;
    else
        return EPR_ERR_ARG;
    s = epr_remap_params_default(&p, sw, sh, dw, dh, fmt);
    if (s < 0)
        return s;
    for (c = 0; c < 4; c++)
        p.fill[c] = (uint16_t)fill;
    s = epr_remap_plan_size(&p, &bytes_needed);
    if (s < 0)
        return s;
    buf = malloc(bytes_needed ? bytes_needed : 1);
    if (!buf)
        return EPR_ERR_WORKSPACE;
    s = epr_remap_plan_init(H, &p, buf, bytes_needed, &plan);
    if (s >= 0)
        s = epr_remap_frame(plan, src, sstride, dst, dstride);
    if (s >= 0 && st && epr_remap_plan_info(plan, &info) >= 0) {
        if (info.ring_rows > st->ring_rows)
            st->ring_rows = info.ring_rows;
        st->plan_bytes = info.plan_bytes;
        st->ring_bytes = info.ring_bytes;
    }
    if (s >= 0 && st)
        st->passes++;
    free(buf);
    return s;
}
#endif

static int remap_takes(const cli_image *img)
{
    if (img->bitdepth == 8)
        return img->channels == 1 || img->channels == 3 || img->channels == 4;
    return img->channels == 1;
}

epr_status cli_image_warp(const cli_image *src, const epr_mat3 *H, int dw, int dh,
                          unsigned fill, cli_image *dst, cli_warp_stats *stats)
{
    unsigned maxv;
    epr_status s = EPR_OK;
    int c;

    if (dst)
        memset(dst, 0, sizeof *dst);
    if (stats)
        memset(stats, 0, sizeof *stats);
    if (!src || !src->data || !H || !dst)
        return EPR_ERR_NULL;
    maxv = src->bitdepth == 16 ? 65535u : 255u;
    if (fill > maxv)
        fill = maxv;
    if (cli_image_alloc(dst, dw, dh, src->channels, src->bitdepth, NULL, 0) != 0)
        return dw < 1 || dh < 1 || dw > CLI_IMAGE_MAX_DIM || dh > CLI_IMAGE_MAX_DIM
                   ? EPR_ERR_SIZE : EPR_ERR_WORKSPACE;
    if (remap_takes(src)) {
        s = warp_pass(src->data, src->stride, src->w, src->h, src->channels, src->bitdepth / 8, H,
                      dw, dh, fill, dst->data, dst->stride, stats);
    } else {
        for (c = 0; c < src->channels && s >= 0; c++) {
            cli_image in, out;
            memset(&in, 0, sizeof in);
            memset(&out, 0, sizeof out);
            if (cli_image_extract_plane(src, c, &in, NULL, 0) != 0)
                s = EPR_ERR_WORKSPACE;
            else if (cli_image_alloc(&out, dw, dh, 1, src->bitdepth, NULL, 0) != 0)
                s = EPR_ERR_WORKSPACE;
            if (s >= 0)
                s = warp_pass(in.data, in.stride, in.w, in.h, 1, src->bitdepth / 8, H, dw, dh, fill,
                              out.data, out.stride, stats);
            if (s >= 0 && cli_image_insert_plane(dst, c, &out, NULL, 0) != 0)
                s = EPR_ERR_WORKSPACE;
            cli_image_free(&in);
            cli_image_free(&out);
        }
    }
    if (s < 0)
        cli_image_free(dst);
    return s;
}
