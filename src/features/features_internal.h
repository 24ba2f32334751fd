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

/* A candidate corner of one level (the stream's candidate store). */
typedef struct epr_fcand {
    int64_t score;     /* Harris score at the integer maximum */
    float fx, fy;      /* sub-pixel position in input pixels */
    int16_t x, y;      /* integer maximum on its level */
    uint8_t bin;       /* orientation bin once described */
    uint8_t state;     /* EPR_FCAND_* */
    uint8_t desc[EPR_FEATURES_DESC_BYTES];
} epr_fcand;

enum { EPR_FCAND_FREE = 0, EPR_FCAND_FOUND = 1, EPR_FCAND_DESCRIBED = 2 };

/* One pyramid level of a stream: its ring, FAST bits, the cell buckets of
 * the current band of cells and its candidate store (a pool of slots, a
 * heap of the best finished candidates, the finished ones not yet
 * described). */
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
    uint32_t *bucket;          /* cells_x * cell_cap slot indices */
    uint8_t *counts;           /* per cell of the band */
    epr_fcand *pool;
    uint32_t *free_slots, n_free;
    uint32_t *heap, n_heap, heap_cap;   /* root: the worst kept */
    uint32_t *pending, n_pending;
} epr_flevel;

struct epr_features_stream {
    uint32_t magic;
    int width, height, levels, next_row, finished;
    int cell_size, cell_cap, threshold, max_features;
    epr_flevel lv[EPR_FEATURES_MAX_LEVELS];
    const uint8_t *rowp[EPR_FEATURES_RING_ROWS];   /* scratch: a level's rows, oldest first */
};

/* detect.c: the new corners of row y of level lv (rows[dy] is the row dy
 * away, |dy| <= 5), into the cell buckets; the FAST bits of row y + 1 must
 * be in. */
void epr_features_detect_row(epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y);
/* detect.c: FAST bits of row y (rows as above, |dy| <= 3). */
void epr_features_fast_row(const epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y);
/* stream_pool.c: the candidate store. */
int epr_features_cand_before(const epr_fcand *a, const epr_fcand *b);
uint32_t epr_features_slot_alloc(epr_flevel *lv);
void epr_features_slot_free(epr_flevel *lv, uint32_t s);
/* Whether c can still be reported: false once the heap is full of better. */
int epr_features_cand_viable(const epr_flevel *lv, const epr_fcand *c);
/* The band's bucket survivors into the heap; clears the buckets. */
void epr_features_band_finish(epr_features_stream *st, epr_flevel *lv);
/* Describe the candidates of row y (rows[dy]: the row dy away, |dy| <= 15). */
/* After a band closes: every level's heap cut to what its share can still be. */
void epr_features_caps_update(epr_features_stream *st);
/* The heap in best-first order (finish). */
void epr_features_heap_sort(epr_flevel *lv);
void epr_features_describe_due(epr_features_stream *st, epr_flevel *lv, const uint8_t *const *rows, int y);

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
