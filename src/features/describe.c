/* Orientation by intensity centroid and the steered binary descriptor. */
#include "features_internal.h"

#define SMOOTH_RADIUS 2
#define PATCH_SIDE (2 * EPR_FEATURES_PATCH_RADIUS + 1)

/* The bin whose direction has the largest dot product with the intensity
 * centroid (m10, m01): an integer argmax, so no atan2 and no libm. */
static uint8_t orientation_bin(const uint8_t *img, size_t stride, int x, int y)
{
    const int r = EPR_FEATURES_PATCH_RADIUS;
    int64_t m10 = 0, m01 = 0, best = INT64_MIN;
    int dx, dy, k;
    uint8_t bin = 0;
    for (dy = -r; dy <= r; dy++) {
        const uint8_t *row = img + (size_t)(y + dy) * stride + x;
        for (dx = -r; dx <= r; dx++) {
            if (dx * dx + dy * dy <= r * r) {
                m10 += (int64_t)dx * row[dx];
                m01 += (int64_t)dy * row[dx];
            }
        }
    }
    for (k = 0; k < EPR_FEATURES_ANGLE_BINS; k++) {
        int64_t d = m10 * epr_features_bin_cs[k][0] + m01 * epr_features_bin_cs[k][1];
        if (d > best) {
            best = d;
            bin = (uint8_t)k;
        }
    }
    return bin;
}

/* 5x5 box mean (rounded half up) of the patch around (x, y): separable sums. */
static void smooth_patch(const uint8_t *img, size_t stride, int x, int y,
                         uint8_t out[PATCH_SIDE * PATCH_SIDE])
{
    enum { ROWS = PATCH_SIDE + 2 * SMOOTH_RADIUS };
    uint16_t hsum[ROWS][PATCH_SIDE];
    const int r = EPR_FEATURES_PATCH_RADIUS, s = SMOOTH_RADIUS;
    int i, j, k;
    for (i = 0; i < ROWS; i++) {
        const uint8_t *row = img + (size_t)(y - r - s + i) * stride + (x - r);
        for (j = 0; j < PATCH_SIDE; j++) {
            uint16_t sum = 0;
            for (k = -s; k <= s; k++)
                sum = (uint16_t)(sum + row[j + k]);
            hsum[i][j] = sum;
        }
    }
    for (i = 0; i < PATCH_SIDE; i++) {
        for (j = 0; j < PATCH_SIDE; j++) {
            unsigned sum = 0;
            for (k = 0; k <= 2 * s; k++)
                sum += hsum[i + k][j];
            out[i * PATCH_SIDE + j] = (uint8_t)((sum + 12) / 25);
        }
    }
}

void epr_features_describe(const uint8_t *img, size_t stride, int x, int y, epr_feature *f)
{
    uint8_t patch[PATCH_SIDE * PATCH_SIDE];
    const uint8_t *c = patch + EPR_FEATURES_PATCH_RADIUS * PATCH_SIDE + EPR_FEATURES_PATCH_RADIUS;
    uint8_t bin = orientation_bin(img, stride, x, y);
    int i;
    smooth_patch(img, stride, x, y, patch);
    for (i = 0; i < EPR_FEATURES_DESC_BYTES; i++)
        f->desc[i] = 0;
    for (i = 0; i < EPR_FEATURES_PAIRS; i++) {
        const int8_t *t = epr_features_pattern[bin][i];
        if (c[t[1] * PATCH_SIDE + t[0]] < c[t[3] * PATCH_SIDE + t[2]])
            f->desc[i >> 3] = (uint8_t)(f->desc[i >> 3] | (1u << (i & 7)));
    }
    f->angle_bin = bin;
    f->angle = (float)bin * (float)(6.283185307179586 / EPR_FEATURES_ANGLE_BINS);
}
