/* Orientation by intensity centroid and the steered binary descriptor, on
 * level rows given by pointer (a ring's rows are not evenly spaced). */
#include "features_internal.h"

#define SMOOTH_RADIUS 2
/* The smoothed values the tests read: +-EPR_FEATURES_TEST_RADIUS. */
#define TEST_SIDE (2 * EPR_FEATURES_TEST_RADIUS + 1)

/* The bin whose direction has the largest dot product with the intensity
 * centroid (m10, m01): an integer argmax, so no atan2 and no libm. */
static uint8_t orientation_bin(const uint8_t *const *rows, int x)
{
    const int r = EPR_FEATURES_PATCH_RADIUS;
    int64_t m10 = 0, m01 = 0, best = INT64_MIN;
    int dx, dy, k;
    uint8_t bin = 0;
    for (dy = -r; dy <= r; dy++) {
        const uint8_t *row = rows[dy] + x;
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

/* 5x5 box mean (rounded half up) of the test area around column x:
 * separable sums. */
static void smooth_patch(const uint8_t *const *rows, int x, uint8_t out[TEST_SIDE * TEST_SIDE])
{
    enum { ROWS = TEST_SIDE + 2 * SMOOTH_RADIUS };
    uint16_t hsum[ROWS][TEST_SIDE];
    const int r = EPR_FEATURES_TEST_RADIUS, s = SMOOTH_RADIUS;
    int i, j, k;
    for (i = 0; i < ROWS; i++) {
        const uint8_t *row = rows[i - r - s] + (x - r);
        for (j = 0; j < TEST_SIDE; j++) {
            uint16_t sum = 0;
            for (k = -s; k <= s; k++)
                sum = (uint16_t)(sum + row[j + k]);
            hsum[i][j] = sum;
        }
    }
    for (i = 0; i < TEST_SIDE; i++) {
        for (j = 0; j < TEST_SIDE; j++) {
            unsigned sum = 0;
            for (k = 0; k <= 2 * s; k++)
                sum += hsum[i + k][j];
            out[i * TEST_SIDE + j] = (uint8_t)((sum + 12) / 25);
        }
    }
}

uint8_t epr_features_describe(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES])
{
    uint8_t patch[TEST_SIDE * TEST_SIDE];
    const uint8_t *c = patch + EPR_FEATURES_TEST_RADIUS * TEST_SIDE + EPR_FEATURES_TEST_RADIUS;
    uint8_t bin = orientation_bin(rows, x);
    int i;
    smooth_patch(rows, x, patch);
    for (i = 0; i < EPR_FEATURES_DESC_BYTES; i++)
        desc[i] = 0;
    for (i = 0; i < EPR_FEATURES_PAIRS; i++) {
        const int8_t *t = epr_features_pattern[bin][i];
        if (c[t[1] * TEST_SIDE + t[0]] < c[t[3] * TEST_SIDE + t[2]])
            desc[i >> 3] = (uint8_t)(desc[i >> 3] | (1u << (i & 7)));
    }
    return bin;
}

float epr_features_bin_angle(uint8_t bin)
{
    return (float)bin * (float)(6.283185307179586 / EPR_FEATURES_ANGLE_BINS);
}
