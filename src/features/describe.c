/* Orientation by intensity centroid and the steered binary descriptor, on
 * level rows given by pointer (a ring's rows are not evenly spaced). */
#include "features_internal.h"

#define SMOOTH_RADIUS 2
/* The smoothed values the tests read: +-EPR_FEATURES_TEST_RADIUS. */
#define TEST_SIDE (2 * EPR_FEATURES_TEST_RADIUS + 1)
/* Columns of the column sums: the test area and the smoothing margin. */
#define VS_W (TEST_SIDE + 2 * SMOOTH_RADIUS)

/* The centroid over the disc (epr_features_chords). Row sums fit 32 bits. */
static uint8_t orientation_bin(const uint8_t *const *rows, int x)
{
    const int r = EPR_FEATURES_PATCH_RADIUS;
    int32_t m10 = 0, m01 = 0;
    int dx, dy, chord[EPR_FEATURES_PATCH_RADIUS + 1];
    epr_features_chords(chord);
    for (dy = -r; dy <= r; dy++) {
        const uint8_t *row = rows[dy] + x;
        int32_t s0 = 0, s1 = 0;
        int c = chord[dy < 0 ? -dy : dy];
        for (dx = -c; dx <= c; dx++) {
            s0 += row[dx];
            s1 += dx * row[dx];
        }
        m10 += s1;
        m01 += dy * s0;
    }
    return epr_features_bin_of(m10, m01);
}

/* Vertical 5-row sums of the test area's rows (+-TEST_RADIUS) over its
 * columns and the 2 on each side: a running sum down each column. */
static void column_sums(const uint8_t *const *rows, int x, uint16_t vs[TEST_SIDE][VS_W])
{
    const int r = EPR_FEATURES_TEST_RADIUS, s = SMOOTH_RADIUS, x0 = x - r - s;
    int i, j, k;
    for (j = 0; j < VS_W; j++) {
        unsigned sum = 0;
        for (k = -s; k <= s; k++)
            sum += rows[-r + k][x0 + j];
        vs[0][j] = (uint16_t)sum;
    }
    for (i = 1; i < TEST_SIDE; i++) {
        const uint8_t *add = rows[i - r + s] + x0, *sub = rows[i - r - s - 1] + x0;
        for (j = 0; j < VS_W; j++)
            vs[i][j] = (uint16_t)(vs[i - 1][j] + add[j] - sub[j]);
    }
}

/* The 5x5 box mean, rounded half up, at test point (px, py). */
static unsigned box_mean(const uint16_t *vs, int px, int py)
{
    const uint16_t *v = vs + (py + EPR_FEATURES_TEST_RADIUS) * VS_W + px + EPR_FEATURES_TEST_RADIUS;
    return ((unsigned)v[0] + v[1] + v[2] + v[3] + v[4] + 12u) / 25u;
}

/* Inline: on targets without SSE2 epr_features_describe is this code alone. */
static inline uint8_t describe_portable(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES])
{
    uint16_t vs[TEST_SIDE][VS_W];
    uint8_t bin;
    int i;
    bin = orientation_bin(rows, x);
    column_sums(rows, x, vs);
    for (i = 0; i < EPR_FEATURES_DESC_BYTES; i++)
        desc[i] = 0;
    for (i = 0; i < EPR_FEATURES_PAIRS; i++) {
        const int8_t *t = epr_features_pattern[bin][i];
        if (box_mean(vs[0], t[0], t[1]) < box_mean(vs[0], t[2], t[3]))
            desc[i >> 3] = (uint8_t)(desc[i >> 3] | (1u << (i & 7)));
    }
    return bin;
}

uint8_t epr_features_describe(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES])
{
    if (EPR_FEATURES_HAVE_AVX2 && epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2))
        return epr_features_describe_avx2(rows, x, desc);
    if (EPR_FEATURES_HAVE_SSE2)
        return epr_features_describe_sse2(rows, x, desc);
    return describe_portable(rows, x, desc);
}

#if EPR_FEATURES_HAVE_SSE2
uint8_t epr_features_describe_portable(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES])
{
    return describe_portable(rows, x, desc);
}
#endif

float epr_features_bin_angle(uint8_t bin)
{
    return (float)bin * (float)(6.283185307179586 / EPR_FEATURES_ANGLE_BINS);
}
