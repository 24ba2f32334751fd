/* The benchmark scene shared by `epirect bench` (tools/cmd_bench.c) and the
 * Cortex-M4 remap benchmark (tests/target/remap_bench.c), so host and target
 * figures are measured on the same homography and the same picture.
 * Header-only (static functions): the target build links no tools code. */
#ifndef EPIRECT_BENCH_SCENE_H
#define EPIRECT_BENCH_SCENE_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include "epirect/epirect.h"
#include "epirect/lens.h"

#define BENCH_PI 3.14159265358979323846

/* The fixed rectification-like homography: K R K^-1, R a rotation of deg
 * degrees about (0.8, 0.6, 0.2), K with f = 1.2 w and the centre.
 * 0, or -1 if the library refuses. */
static int bench_homography(int w, int h, double deg, epr_mat3 *H)
{
    epr_mat3 K, R;
    epr_vec3 axis = {{0.8, 0.6, 0.2}};
    if (epr_rotation_intrinsics(1.2 * w, (w - 1) / 2.0, (h - 1) / 2.0, &K) != EPR_OK) return -1;
    if (epr_rotation_rodrigues(&axis, deg * BENCH_PI / 180.0, &R) != EPR_OK) return -1;
    if (epr_rotation_homography(&K, &R, H) != EPR_OK) return -1;
    return 0;
}

/* The distortion plan's camera: the bench rotation (deg about (0.8, 0.6,
 * 0.2)), K_new = K_src with f = 1.2 w and the centre, and a barrel lens of
 * a typical calibration (Brown k1 -0.25, k2 0.08, p1 0.001, p2 -0.0005).
 * 0, or -1 if the library refuses. */
typedef struct bench_lens_map { epr_mat3 K_new, R, K_src; epr_lens lens; } bench_lens_map;

static int bench_lens(int w, int h, double deg, bench_lens_map *m)
{
    static const double coef[5] = {-0.25, 0.08, 0.001, -0.0005, 0.0};
    epr_vec3 axis = {{0.8, 0.6, 0.2}};
    if (epr_rotation_intrinsics(1.2 * w, (w - 1) / 2.0, (h - 1) / 2.0, &m->K_src) != EPR_OK) return -1;
    m->K_new = m->K_src;
    if (epr_rotation_rodrigues(&axis, deg * BENCH_PI / 180.0, &m->R) != EPR_OK) return -1;
    if (epr_lens_init(EPR_LENS_BROWN, coef, 5, &m->lens) != EPR_OK) return -1;
    return 0;
}

/* A textured picture (ramps + hashed noise + edges), deterministic, with
 * C interleaved 8-bit channels. */
static void bench_fill_source(unsigned char *img, int w, int h, int C)
{
    int x, y, c;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            for (c = 0; c < C; c++) {
                uint32_t hsh = (uint32_t)x * 2654435761u ^ (uint32_t)y * 2246822519u ^ (uint32_t)c * 3266489917u;
                hsh ^= hsh >> 15;
                img[((size_t)y * w + x) * C + c] =
                    (unsigned char)((x / 4 + y / 3 + 40 * c + (hsh & 63u) + (((x >> 5) ^ (y >> 5)) & 1) * 80) & 255);
            }
}

/* Push-mode emit callback that stores row v of row_bytes into dst. */
typedef struct bench_sink { unsigned char *dst; size_t row_bytes; } bench_sink;

static epr_status bench_emit(void *user, int v, const void *row)
{
    bench_sink *s = (bench_sink *)user;
    memcpy(s->dst + (size_t)v * s->row_bytes, row, s->row_bytes);
    return EPR_OK;
}

#endif
