/* Warp a cli_image under a homography through the library's remap.
 * The remap takes gray8, RGB8, RGBA8 and gray16; other layouts are split
 * into planes, warped as gray, and merged back. */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "image_warp.h"

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* st->frame_ms: the median of st->repeat more runs of the frame driver. */
static epr_status time_frames(const epr_remap_plan *plan, const unsigned char *src, size_t sstride,
                              unsigned char *dst, size_t dstride, void *scratch, size_t scratch_bytes,
                              cli_warp_stats *st)
{
    double *t = malloc(sizeof *t * (size_t)st->repeat);
    epr_status s = EPR_OK;
    int k;
    if (!t) return EPR_ERR_WORKSPACE;
    for (k = 0; k < st->repeat && s >= 0; k++) {
        double t0 = now_ms();
        s = epr_remap_frame(plan, src, sstride, dst, dstride, scratch, scratch_bytes);
        t[k] = now_ms() - t0;
    }
    qsort(t, (size_t)st->repeat, sizeof *t, cmp_double);
    st->frame_ms = t[st->repeat / 2];
    free(t);
    return s;
}

static epr_status warp_pass(const unsigned char *src, size_t sstride, int sw, int sh,
                            int channels, int bytes, const epr_mat3 *H, const cli_lens_map *lm, int dw, int dh,
                            unsigned fill, unsigned char *dst, size_t dstride,
                            cli_warp_stats *st)
{
    epr_remap_params p;
    epr_remap_plan *plan = NULL;
    epr_remap_info info;
    epr_remap_pixel_format fmt;
    size_t bytes_needed = 0, scratch_bytes = 0;
    void *buf, *scratch = NULL;
    epr_status s;
    int c;

    if (bytes == 2 && channels == 1)
        fmt = EPR_REMAP_PIX_GRAY16;
    else if (bytes == 1 && channels == 1)
        fmt = EPR_REMAP_PIX_GRAY8;
    else if (bytes == 1 && channels == 3)
        fmt = EPR_REMAP_PIX_RGB8;
    else if (bytes == 1 && channels == 4)
        fmt = EPR_REMAP_PIX_RGBA8;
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
    double t0 = now_ms();
    if (lm)
        s = epr_remap_plan_init_lens(&lm->K_new, &lm->R, &lm->K_src, &lm->lens, &p, buf, bytes_needed, &plan);
    else
        s = epr_remap_plan_init(H, &p, buf, bytes_needed, &plan);
    if (st)
        st->plan_ms = now_ms() - t0;
    if (s >= 0)
        s = epr_remap_scratch_size(plan, &scratch_bytes);
    if (s >= 0 && !(scratch = malloc(scratch_bytes)))
        s = EPR_ERR_WORKSPACE;
    if (s >= 0)
        s = epr_remap_frame(plan, src, sstride, dst, dstride, scratch, scratch_bytes);
    if (s >= 0 && st && st->repeat > 1)
        s = time_frames(plan, src, sstride, dst, dstride, scratch, scratch_bytes, st);
    if (s >= 0 && st && epr_remap_plan_info(plan, &info) >= 0) {
        if (info.ring_rows > st->ring_rows)
            st->ring_rows = info.ring_rows;
        st->plan_bytes = info.plan_bytes;
        st->ring_bytes = info.ring_bytes;
    }
    if (s >= 0 && st)
        st->passes++;
    free(scratch);
    free(buf);
    return s;
}

static int remap_takes(const cli_image *img)
{
    if (img->bitdepth == 8)
        return img->channels == 1 || img->channels == 3 || img->channels == 4;
    return img->channels == 1;
}

/* Either map: H, or lm when H is NULL. */
static epr_status image_warp(const cli_image *src, const epr_mat3 *H, const cli_lens_map *lm, int dw, int dh,
                             unsigned fill, int repeat, cli_image *dst, cli_warp_stats *stats)
{
    unsigned maxv;
    epr_status s = EPR_OK;
    int c;

    if (dst)
        memset(dst, 0, sizeof *dst);
    if (stats) {
        memset(stats, 0, sizeof *stats);
        stats->repeat = repeat;
    }
    if (!src || !src->data || (!H && !lm) || !dst)
        return EPR_ERR_NULL;
    maxv = src->bitdepth == 16 ? 65535u : 255u;
    if (fill > maxv)
        fill = maxv;
    if (cli_image_alloc(dst, dw, dh, src->channels, src->bitdepth, NULL, 0) != 0)
        return dw < 1 || dh < 1 || dw > CLI_IMAGE_MAX_DIM || dh > CLI_IMAGE_MAX_DIM
                   ? EPR_ERR_SIZE : EPR_ERR_WORKSPACE;
    if (remap_takes(src)) {
        s = warp_pass(src->data, src->stride, src->w, src->h, src->channels, src->bitdepth / 8, H, lm,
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
                s = warp_pass(in.data, in.stride, in.w, in.h, 1, src->bitdepth / 8, H, lm, dw, dh, fill,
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

epr_status cli_image_warp(const cli_image *src, const epr_mat3 *H, int dw, int dh,
                          unsigned fill, cli_image *dst, cli_warp_stats *stats)
{
    if (!H) {
        if (dst) memset(dst, 0, sizeof *dst);
        return EPR_ERR_NULL;
    }
    return image_warp(src, H, NULL, dw, dh, fill, 0, dst, stats);
}

epr_status cli_image_warp_lens(const cli_image *src, const cli_lens_map *lm, int dw, int dh,
                               unsigned fill, int repeat, cli_image *dst, cli_warp_stats *stats)
{
    if (!lm) {
        if (dst) memset(dst, 0, sizeof *dst);
        return EPR_ERR_NULL;
    }
    return image_warp(src, NULL, lm, dw, dh, fill, repeat, dst, stats);
}
