/* epirect CLI — warp a cli_image under a homography through the library's
 * fixed-point row-streaming remap (include/epirect/remap.h). */
#ifndef EPIRECT_IMAGE_WARP_H
#define EPIRECT_IMAGE_WARP_H

#include "epirect/epirect.h"
#include "png_io.h"

/* Figures of the plan(s) a warp used, for reports. */
typedef struct cli_warp_stats {
    int ring_rows;          /* push-mode ring height of the plan (max over passes) */
    size_t plan_bytes;      /* plan buffer */
    size_t ring_bytes;      /* ring buffer a push driver would need */
    int passes;             /* 1, or the number of planes warped one by one */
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

#endif
