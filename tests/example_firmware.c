/* The README's firmware example, kept honest: level a 640x480 gray frame
 * rolled by 4 degrees (an IMU reading) with K R K^-1, plan once in a static
 * buffer, push sensor rows one at a time into a ring sized by the plan, and
 * check every emitted row against the whole-frame driver. No heap. */
#include <stdio.h>
#include <string.h>
#include "epirect/epirect.h"

#define W 640
#define H 480

static unsigned char frame[H][W], ref[H][W], out[H][W];
static unsigned char plan_buf[64 * 1024], ring_buf[64 * 1024], scratch_buf[8 * 1024];

static epr_status emit(void *user, int v, const void *row)
{
    (void)user;
    memcpy(out[v], row, W);  /* firmware: hand the row to the encoder/DMA */
    return EPR_OK;
}

int main(void)
{
    epr_mat3 K, R, M;
    epr_vec3 axis = {{0, 0, 1}};
    epr_remap_params p;
    epr_remap_plan *plan;
    epr_remap_ring *ring;
    epr_remap_info info;
    size_t need;
    int x, y;
    unsigned s = 12345u;

    for (y = 0; y < H; y++)          /* a textured test frame (LCG noise + bars) */
        for (x = 0; x < W; x++) {
            s = s * 1103515245u + 12345u;
            frame[y][x] = (unsigned char)(((x / 16 + y / 16) & 1) * 128 + ((s >> 16) & 63));
        }

    /* README snippet starts here */
    epr_rotation_intrinsics(1.2 * W, (W - 1) / 2.0, (H - 1) / 2.0, &K);
    epr_rotation_rodrigues(&axis, -4.0 * 3.14159265358979 / 180.0, &R); /* undo a 4 deg roll */
    epr_rotation_homography(&K, &R, &M);                                /* M = K R K^-1 */
    epr_remap_params_default(&p, W, H, W, H, EPR_REMAP_PIX_GRAY8);
    if (epr_remap_plan_size(&p, &need) != EPR_OK || need > sizeof plan_buf) return 1;
    if (epr_remap_plan_init(&M, &p, plan_buf, sizeof plan_buf, &plan) != EPR_OK) return 1;
    if (epr_remap_ring_size(plan, 0, &need) != EPR_OK || need > sizeof ring_buf) return 1;
    if (epr_remap_ring_init(plan, 0, ring_buf, sizeof ring_buf, &ring) != EPR_OK) return 1;
    for (y = 0; y < H; y++)                                             /* sensor order */
        if (epr_remap_push_row(ring, y, frame[y], emit, NULL) != EPR_OK) return 1;
    /* README snippet ends here */

    epr_remap_plan_info(plan, &info);
    if (epr_remap_frame(plan, frame, W, ref, W, scratch_buf, sizeof scratch_buf) != EPR_OK) return 1;
    if (memcmp(ref, out, sizeof out) != 0) {
        fprintf(stderr, "example_firmware: push output differs from the whole frame\n");
        return 1;
    }
    printf("example_firmware: %dx%d levelled by push; ring %d rows = %zu bytes (frame %d bytes), plan %zu bytes\n",
           W, H, info.ring_rows, info.ring_bytes, W * H, info.plan_bytes);
    return 0;
}
