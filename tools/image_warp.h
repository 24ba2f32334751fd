/* epirect CLI — warp a cli_image under a homography through the library's
 * fixed-point row-streaming remap (include/epirect/remap.h). */
#ifndef EPIRECT_IMAGE_WARP_H
#define EPIRECT_IMAGE_WARP_H

#include "epirect/epirect.h"
#include "epirect/lens.h"
#include "png_io.h"

/* Figures of the plan(s) a warp used, for reports. */
typedef struct cli_warp_stats {
    int ring_rows;          /* push-mode ring height of the plan (max over passes) */
    size_t plan_bytes;      /* plan buffer */
    size_t ring_bytes;      /* ring buffer a push driver would need */
    int passes;             /* 1, or the number of planes warped one by one */
    int repeat;             /* the repeat of cli_image_warp_lens (0 for cli_image_warp) */
    double plan_ms, frame_ms; /* plan set-up; with repeat > 1, the median frame of the repeats */
} cli_warp_stats;

/* Warp src under H (source pixels -> output pixels, x_out ~ H x_in) into a
 * new dw x dh image of the same channels and bit depth (allocated here;
 * zeroed struct on failure). Bilinear; output pixels whose taps fall
 * outside the source take fill (same value for every channel, clamped to
 * the sample range; alpha channels too). Formats the remap takes directly
 * (gray8, RGB8, RGBA8, gray16) go through it in one pass; the others
 * (gray+alpha, 16-bit RGB/RGBA/gray+alpha) one plane at a time.
 * stats may be NULL.
 * Returns EPR_OK, or a library status: EPR_ERR_W_SIGN when the homography
 * puts the horizon in view of the output, EPR_ERR_SINGULAR, EPR_ERR_SIZE
 * (sizes beyond the remap's limits), EPR_ERR_WORKSPACE (out of memory). */
epr_status cli_image_warp(const cli_image *src, const epr_mat3 *H, int dw, int dh,
                          unsigned fill, cli_image *dst, cli_warp_stats *stats);

/* A lens map for epr_remap_plan_init_lens: output pixel -> R^T K_new^-1 ->
 * lens -> K_src (see remap.h). */
typedef struct cli_lens_map {
    epr_mat3 K_new, R, K_src;
    epr_lens lens;
} cli_lens_map;

/* As cli_image_warp through a lens plan; also EPR_ERR_LENS_FOLD (the output
 * reaches past the lens's valid field). repeat > 1: the frame driver runs
 * that many more times on the built plan, for stats->frame_ms (benchmarks). */
epr_status cli_image_warp_lens(const cli_image *src, const cli_lens_map *lm, int dw, int dh,
                               unsigned fill, int repeat, cli_image *dst, cli_warp_stats *stats);

#endif
