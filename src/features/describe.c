/* Orientation by intensity centroid and the steered binary descriptor, on
 * level rows given by pointer (a ring's rows are not evenly spaced). */
#include "features_internal.h"

#define SMOOTH_RADIUS 2
/* The smoothed values the tests read: +-EPR_FEATURES_TEST_RADIUS. */
#define TEST_SIDE (2 * EPR_FEATURES_TEST_RADIUS + 1)

/* The bin whose direction has the largest dot product with the intensity
 * centroid (m10, m01) over the disc dx^2 + dy^2 <= r^2: an integer argmax,
 * so no atan2 and no libm. Row sums fit 32 bits. */
static uint8_t orientation_bin(const uint8_t *const *rows, int x)
{
    const int r = EPR_FEATURES_PATCH_RADIUS;
    int32_t m10 = 0, m01 = 0;
    int64_t best = INT64_MIN;
    int dx, dy, k, chord[EPR_FEATURES_PATCH_RADIUS + 1], c = r;
    uint8_t bin = 0;
    for (dy = 0; dy <= r; dy++) {
        while (c * c + dy * dy > r * r)
            c--;
        chord[dy] = c;
    }
    for (dy = -r; dy <= r; dy++) {
        const uint8_t *row = rows[dy] + x;
        int32_t s0 = 0, s1 = 0;
        c = chord[dy < 0 ? -dy : dy];
        for (dx = -c; dx <= c; dx++) {
            s0 += row[dx];
            s1 += dx * row[dx];
        }
        m10 += s1;
        m01 += dy * s0;
    }
    for (k = 0; k < EPR_FEATURES_ANGLE_BINS; k++) {
        int64_t d = (int64_t)m10 * epr_features_bin_cs[k][0] + (int64_t)m01 * epr_features_bin_cs[k][1];
        if (d > best) {
            best = d;
            bin = (uint8_t)k;
        }
    }
    return bin;
}

/* 5x5 box mean (rounded half up) of the test area around column x:
 * separable running sums. */
static void smooth_patch(const uint8_t *const *rows, int x, uint8_t out[TEST_SIDE * TEST_SIDE])
{
    enum { ROWS = TEST_SIDE + 2 * SMOOTH_RADIUS, TAPS = 2 * SMOOTH_RADIUS + 1 };
    uint16_t hsum[ROWS][TEST_SIDE];
    const int r = EPR_FEATURES_TEST_RADIUS, s = SMOOTH_RADIUS;
    int i, j, k;
    for (i = 0; i < ROWS; i++) {
        const uint8_t *row = rows[i - r - s] + (x - r - s);
        unsigned sum = 0;
        for (k = 0; k < TAPS - 1; k++)
            sum += row[k];
        for (j = 0; j < TEST_SIDE; j++) {
            sum += row[j + TAPS - 1];
            hsum[i][j] = (uint16_t)sum;
            sum -= row[j];
        }
    }
    for (j = 0; j < TEST_SIDE; j++) {
        unsigned sum = 0;
        for (k = 0; k < TAPS - 1; k++)
            sum += hsum[k][j];
        for (i = 0; i < TEST_SIDE; i++) {
            sum += hsum[i + TAPS - 1][j];
            out[i * TEST_SIDE + j] = (uint8_t)((sum + 12) / 25);
            sum -= hsum[i][j];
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
