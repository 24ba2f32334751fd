/* Internal interface between the feature stages (pyramid/ring, detect,
 * describe, match) and the generated pattern table. */
#ifndef EPR_FEATURES_INTERNAL_H
#define EPR_FEATURES_INTERNAL_H

#include <stddef.h>
#include <stdint.h>
#include "epirect/features.h"

/* Test pairs of the descriptor. */
#define EPR_FEATURES_PAIRS 256
/* Radius of the orientation disc. */
#define EPR_FEATURES_PATCH_RADIUS 15
/* Bound of every rotated test point (pattern.c; tests/test_features.c
 * checks it): with the 5x5 smoothing the tests read rows +-15, like the
 * orientation disc, so a ring of 31 rows holds every patch. */
#define EPR_FEATURES_TEST_RADIUS 13
/* Rows per level ring: the patch rows +-15 of the row being described. */
#define EPR_FEATURES_RING_ROWS (2 * EPR_FEATURES_PATCH_RADIUS + 1)
/* Row lags behind the newest row of a level: the row whose corners are
 * found (Harris +-4 of the row below, sub-pixel +-1) and the row whose
 * candidates are described (patch +-15). */
#define EPR_FEATURES_NMS_LAG 5
#define EPR_FEATURES_DESC_LAG EPR_FEATURES_PATCH_RADIUS

/* Q14 cosine and sine of each bin centre (pattern.c, generated). */
extern const int16_t epr_features_bin_cs[EPR_FEATURES_ANGLE_BINS][2];
/* Per bin, per pair: px, py, qx, qy (pattern.c, generated). */
extern const int8_t epr_features_pattern[EPR_FEATURES_ANGLE_BINS][EPR_FEATURES_PAIRS][4];

/* Orientation bin (returned) and descriptor of the corner at column x of
 * the row rows[0]; rows[dy] is the level row dy away, for |dy| <= 15, and
 * x is at least EPR_FEATURES_BORDER px inside the level. */
uint8_t epr_features_describe(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES]);
/* The angle of an orientation bin, radians. */
float epr_features_bin_angle(uint8_t bin);

/* The candidate store is an array of epr_feature (the caller's output
 * array with epr_features_stream_init_into): level l owns the slots
 * [base, base + share). While streaming, a slot's fields x, y (sub-pixel
 * position), score, angle_bin and desc are final; angle holds the integer
 * maximum on the level (two int16, epr_features_cand_xy) and level the
 * EPR_FCAND_* state bits. finish sets both. */
enum { EPR_FCAND_FOUND = 1, EPR_FCAND_DESCRIBED = 2, EPR_FCAND_OPEN = 4 };

/* One pyramid level of a stream: its ring, FAST bits, the cell buckets of
 * the current band of cells and its part of the candidate store: heap[0,
 * n_heap) a heap of the best candidates so far (root: the worst kept),
 * heap[n_heap, share) the free slots. */
typedef struct epr_flevel {
    int w, h, rows;            /* size; rows received so far */
    int src;                   /* level it is made from (-1: the input) */
    int half;                  /* 1: resampled by 181/256, 0: 2x2 box (or the input) */
    double scale;              /* input px per level px */
    uint32_t weight;           /* share of the features, 2^16 / scale */
    uint8_t *ring;             /* EPR_FEATURES_RING_ROWS rows of w */
    uint8_t *fast;             /* 3 rows of FAST bits, row j at j % 3 */
    size_t fast_stride;
    int cells_x;
    uint16_t *bucket;          /* cells_x * cell_cap store slots, each cell by descending score */
    uint8_t *counts;           /* per cell of the band */
    uint32_t base, share;      /* the level's store slots */
    uint16_t *heap;            /* share entries: the heap, then the free slots */
    uint32_t n_heap, n_found;  /* kept; kept but not yet described */
    int due_lo;                /* no kept candidate of an earlier row is undescribed */
} epr_flevel;

struct epr_features_stream {
    uint32_t magic;
    int width, height, levels, next_row, finished;
    int cell_size, cell_cap, threshold, max_features;
    epr_feature *store;
    epr_flevel lv[EPR_FEATURES_MAX_LEVELS];
    const uint8_t *rowp[EPR_FEATURES_RING_ROWS];   /* scratch: a level's rows, oldest first */
};

/* detect.c: the new corners of row y of level lv (rows[dy] is the row dy
 * away, |dy| <= 5), into the cell buckets; the FAST bits of row y + 1 must
 * be in. */
void epr_features_detect_row(epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y);
/* detect.c: FAST bits of row y (rows as above, |dy| <= 3). */
void epr_features_fast_row(const epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y);
/* stream_pool.c: the candidate store. The integer maximum of a slot. */
void epr_features_cand_xy(const epr_feature *f, int *x, int *y);
void epr_features_cand_set_xy(epr_feature *f, int x, int y);
/* Best first: higher score, then smaller y, then smaller x. */
int epr_features_cand_before(const epr_feature *a, const epr_feature *b);
/* Whether a new corner of score at (x, y) of the current band would be
 * kept by its cell and the level's heap; cand_add keeps it (c: its fields
 * but angle and level), dropping whatever it pushes out of both. */
int epr_features_cand_wanted(const epr_features_stream *st, const epr_flevel *lv, int64_t score, int x, int y);
void epr_features_cand_add(epr_features_stream *st, epr_flevel *lv, const epr_feature *c, int x, int y);
/* The band closes: its candidates now compete in the heap only. */
void epr_features_band_finish(epr_features_stream *st, epr_flevel *lv);
/* Describe the kept candidates of row y (rows[dy]: the row dy away, |dy| <= 15). */
void epr_features_describe_due(epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y);
/* finish: the level's kept candidates, best first, moved to out[0, n_heap)
 * (out at or below the level's first slot, or another array). */
void epr_features_level_emit(epr_features_stream *st, int l, epr_feature *out);

/* stream.c: whether st was set up by epr_features_stream_init. */
int epr_features_is_stream(const epr_features_stream *st);
/* detect.c: config validation with defaults for NULL, level geometry. */
epr_status epr_features_config_resolve(const epr_features_config *in, epr_features_config *out);
void epr_features_level_size(int half, int l, int w, int h, int *lw, int *lh, double *scale);

/* Hamming distance of two descriptors (match.c). */
uint32_t epr_features_hamming(const uint8_t *a, const uint8_t *b);

/* EPR_ERR_NOT_FINITE when a position of a[na] or b[nb] is NaN/Inf, else
 * EPR_OK (match.c). */
epr_status epr_features_positions_finite(const epr_feature *a, size_t na, const epr_feature *b,
                                         size_t nb);

#endif
