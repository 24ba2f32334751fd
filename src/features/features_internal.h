/* Internal interface between the feature stages (pyramid/ring, detect,
 * describe, match) and the generated pattern table. */
#ifndef EPR_FEATURES_INTERNAL_H
#define EPR_FEATURES_INTERNAL_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>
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
/* Half-widths of the orientation disc dx^2 + dy^2 <= r^2 per |dy|: the
 * largest such dx, a table for r = 15 (tests/test_features_kernels.c
 * checks it against that rule). */
typedef char epr_features_chords_r15[EPR_FEATURES_PATCH_RADIUS == 15 ? 1 : -1];
static inline void epr_features_chords(int chord[EPR_FEATURES_PATCH_RADIUS + 1])
{
    static const uint8_t k[EPR_FEATURES_PATCH_RADIUS + 1] = {15, 14, 14, 14, 14, 14, 13, 13, 12, 12, 11, 10, 9, 7, 5, 0};
    int dy;
    for (dy = 0; dy <= EPR_FEATURES_PATCH_RADIUS; dy++)
        chord[dy] = k[dy];
}

/* The bin whose direction has the largest dot product with the intensity
 * centroid (m10, m01): an integer argmax, so no atan2 and no libm.
 * Inline: with the radius a constant, the chords fold away. */
static inline uint8_t epr_features_bin_of(int32_t m10, int32_t m01)
{
    int64_t best = INT64_MIN;
    uint8_t bin = 0;
    int k;
    for (k = 0; k < EPR_FEATURES_ANGLE_BINS; k++) {
        int64_t d = (int64_t)m10 * epr_features_bin_cs[k][0] + (int64_t)m01 * epr_features_bin_cs[k][1];
        if (d > best) {
            best = d;
            bin = (uint8_t)k;
        }
    }
    return bin;
}

/* describe_sse2.c: epr_features_describe with SSE2, and with AVX2 (CPU
 * permitting); describe.c: the portable code alone, where SSE2 is built
 * (elsewhere epr_features_describe is that). The same output. */
uint8_t epr_features_describe_sse2(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES]);
uint8_t epr_features_describe_avx2(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES]);
uint8_t epr_features_describe_portable(const uint8_t *const *rows, int x, uint8_t desc[EPR_FEATURES_DESC_BYTES]);
/* The angle of an orientation bin, radians. */
float epr_features_bin_angle(uint8_t bin);

/* The candidate store is an array of epr_feature (the caller's output
 * array with epr_features_stream_init_into): level l owns the slots
 * [base, base + share). While streaming, a slot's fields x, y (sub-pixel
 * position), score, angle_bin and desc are final; angle holds the integer
 * maximum on the level (two int16, epr_features_cand_xy) and level the
 * EPR_FCAND_* state bits. finish sets both. */
enum { EPR_FCAND_FOUND = 1, EPR_FCAND_DESCRIBED = 2, EPR_FCAND_OPEN = 4 };
#define EPR_FCAND_NONE 0xFFFFFFFFu

/* One pyramid level of a stream: its ring, FAST bits, the cell buckets of
 * the current band of cells and its part of the candidate store: heap[0,
 * n_heap) a heap of the best candidates so far (root: the worst kept),
 * heap[n_heap, share) the free slots. */
typedef struct epr_flevel {
    int w, h, rows;            /* size; rows received so far */
    int src;                   /* level it is made from (-1: the input) */
    int half;                  /* 1: resampled by 181/256, 0: 2x2 box (or the input) */
    uint32_t pend_tail;        /* last of the pending list (see pend_head) */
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
    uint32_t pend_head;        /* first kept candidate not yet described (EPR_FCAND_NONE: none); the
                                * list, in the order found (rows ascending), links through
                                * the unused desc bytes (stream_pool.c) */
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

/* A descriptor as four 64-bit words (memcpy: any alignment; a Hamming
 * distance does not depend on the byte order), for the inner loops. */
static inline void epr_features_desc_words(const uint8_t *d, uint64_t w[4])
{
    memcpy(w, d, EPR_FEATURES_DESC_BYTES);
}

/* Hamming distance of the words q to the descriptor d: SWAR popcount, the
 * 2-bit counts of each word pair summed as nibbles, then bytes (at most
 * 32), then folded to 16-bit lanes so that 256 fits. */
static inline uint64_t epr_features_pop8(uint64_t v)
{
    v = v - ((v >> 1) & 0x5555555555555555u);
    return (v & 0x3333333333333333u) + ((v >> 2) & 0x3333333333333333u);
}

static inline uint32_t epr_features_hamming_w(const uint64_t q[4], const uint8_t *d)
{
    uint64_t w0, w1, w2, w3, s, t;
    memcpy(&w0, d, 8);
    memcpy(&w1, d + 8, 8);
    memcpy(&w2, d + 16, 8);
    memcpy(&w3, d + 24, 8);
    s = epr_features_pop8(q[0] ^ w0) + epr_features_pop8(q[1] ^ w1);   /* nibbles <= 8 */
    t = epr_features_pop8(q[2] ^ w2) + epr_features_pop8(q[3] ^ w3);
    s = (s & 0x0F0F0F0F0F0F0F0Fu) + ((s >> 4) & 0x0F0F0F0F0F0F0F0Fu) +
        (t & 0x0F0F0F0F0F0F0F0Fu) + ((t >> 4) & 0x0F0F0F0F0F0F0F0Fu);   /* bytes <= 32 */
    s = (s & 0x00FF00FF00FF00FFu) + ((s >> 8) & 0x00FF00FF00FF00FFu);
    s += s >> 16;
    s += s >> 32;
    return (uint32_t)(s & 0xFFFFu);
}

/* The one switch of the features' platform code (a portable C path always
 * exists; every path gives the same output, bit for bit):
 * - x86-64 with GCC or Clang: match_popcnt.c builds the nearest-neighbour
 *   scan with the POPCNT instruction, match_avx2.c one with AVX2 (a
 *   nibble-table popcount, 8 candidates per step) and match_avx512.c one
 *   with AVX-512 VPOPCNTDQ (valgrind does not run it; 4 queries per pass
 *   for epr_features_match_work), each taken at run time
 *   when the CPU has it; refine_avx2.c the refinement's alignment pass (8
 *   pixels per step, gathers), its template's samples, gradients and sums
 *   and its lane reduction when the CPU has AVX2; the rest of the
 *   library stays built for the baseline.
 * - SSE2 (every x86-64): fast_sse2.c tests 16 pixels at a time for FAST
 *   (32 with AVX2 when the CPU has it),
 *   describe_sse2.c computes the orientation and descriptor (its 256 tests
 *   8 at a time with AVX2 when the CPU has it), harris_sse2.c the Harris
 *   column sums of 8 columns at a time, pyramid_simd.c the 2x2 box rows
 *   (the half-octave rows with AVX2 when the CPU has it).
 * Every other target, and -DEPR_FEATURES_NO_SIMD=1, has the portable code
 * only (the SWAR popcount, the scalar segment test). */
#if !defined(EPR_FEATURES_NO_SIMD) && defined(__x86_64__) && defined(__GNUC__)
#define EPR_FEATURES_HAVE_POPCNT 1
#define EPR_FEATURES_HAVE_AVX2 1
#define EPR_FEATURES_HAVE_AVX512 1
#else
#define EPR_FEATURES_HAVE_POPCNT 0
#define EPR_FEATURES_HAVE_AVX2 0
#define EPR_FEATURES_HAVE_AVX512 0
#endif
#if !defined(EPR_FEATURES_NO_SIMD) && defined(__SSE2__) && defined(__GNUC__)
#define EPR_FEATURES_HAVE_SSE2 1
#else
#define EPR_FEATURES_HAVE_SSE2 0
#endif
enum { EPR_FEATURES_KERNEL_PORTABLE = 0, EPR_FEATURES_KERNEL_POPCNT = 1, EPR_FEATURES_KERNEL_AVX2 = 2,
       EPR_FEATURES_KERNEL_AVX512 = 3 };

/* A nearest-neighbour scan's state: the nearest's index, its distance and
 * the second best (257: none yet). */
typedef struct epr_fnn {
    size_t best;
    uint32_t d1, d2;
} epr_fnn;

/* Every scan's one update rule, candidates taken in index order: below the
 * nearest takes its place (ties: the earlier index stays), below the
 * second best replaces that. A candidate no nearer than d2 changes nothing. */
static inline void epr_features_nn_take(epr_fnn *s, uint32_t d, size_t i)
{
    if (d < s->d1) {
        s->d2 = s->d1;
        s->d1 = d;
        s->best = i;
    } else if (d < s->d2) {
        s->d2 = d;
    }
}

/* The portable scan of set[i, n) to the descriptor words q into s. */
static inline void epr_features_nn_scan(epr_fnn *s, const uint64_t q[4], const epr_feature *set, size_t i,
                                        size_t n)
{
    for (; i < n; i++)
        epr_features_nn_take(s, epr_features_hamming_w(q, set[i].desc), i);
}

/* A scan that also keeps, per candidate j, the nearest query so far: d[j]
 * its distance (257: none), i[j] its index; q is the current query's
 * index. Queries taken in ascending index, a candidate taken only when
 * strictly nearer: d[j], i[j] end as j's nearest query, the lowest index
 * on ties, what a scan of the queries for j gives (the mutual check). */
typedef struct epr_fcols {
    uint32_t *d, *i;
    uint32_t q;
} epr_fcols;

static inline void epr_features_col_take(epr_fcols *c, uint32_t d, size_t j)
{
    if (d < c->d[j]) {
        c->d[j] = d;
        c->i[j] = c->q;
    }
}

/* epr_features_nn_scan, the columns of cols (may be NULL) kept too. */
static inline void epr_features_nn_scan_cols(epr_fnn *s, const uint64_t q[4], const epr_feature *set, size_t i,
                                             size_t n, epr_fcols *cols)
{
    for (; i < n; i++) {
        uint32_t d = epr_features_hamming_w(q, set[i].desc);
        epr_features_nn_take(s, d, i);
        if (cols)
            epr_features_col_take(cols, d, i);
    }
}

/* match.c: the fastest kernel this build and CPU run; whether k runs. */
int epr_features_kernel_best(void);
int epr_features_kernel_available(int k);

/* Nearest of set[n] to the descriptor words q (lowest index on ties), its
 * distance *d1 and the second-best *d2 (257 when there is none), with
 * kernel k (available). match.c; the POPCNT one in match_popcnt.c, the
 * AVX2 one in match_avx2.c, the AVX-512 one in match_avx512.c. */
size_t epr_features_nearest(int k, const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                            uint32_t *d2);
size_t epr_features_nearest_popcnt(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                   uint32_t *d2);
size_t epr_features_nearest_avx2(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                 uint32_t *d2);
size_t epr_features_nearest_avx512(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                   uint32_t *d2);
/* The same with the columns of cols kept (see epr_fcols): the AVX2 and
 * AVX-512 scans with 8 candidates per step, the others the portable one. */
size_t epr_features_nearest_cols(int k, const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                 uint32_t *d2, epr_fcols *cols);
size_t epr_features_nearest_avx2_cols(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                      uint32_t *d2, epr_fcols *cols);
size_t epr_features_nearest_avx512_cols(const uint64_t q[4], const epr_feature *set, size_t n, uint32_t *d1,
                                        uint32_t *d2, epr_fcols *cols);

/* Several queries at once, the columns kept: the scans of a[0, r) (r, the
 * count returned, at least 1 when na > 0) into s[r], each as
 * epr_features_nearest_cols gives it, and cols as after those r scans one
 * by one (cols->q: the index of a[0]). The AVX-512 kernel takes
 * EPR_FEATURES_ROWS queries per pass (each candidate's words loaded once
 * for all of them), the others one. */
#define EPR_FEATURES_ROWS 4
size_t epr_features_nearest_rows(int k, const epr_feature *a, size_t na, const epr_feature *set, size_t n,
                                 epr_fnn *s, epr_fcols *cols);
void epr_features_nearest_avx512_rows(const epr_feature *a, const epr_feature *set, size_t n, epr_fnn *s,
                                      epr_fcols *cols);

/* One pass of the refinement's alignment (refine.c): template pixel i at
 * offset (u[i], v[i]) samples the image bilinearly at x = (a0 u + a1 v)
 * + f0, y = (a2 u + a3 v) + f1 about p (every sample inside, x, y >= 0);
 * c = sample - piv. Pixel i adds to lane i % 8 of acc: c, c^2, c tv,
 * gx c, gx c u, gx c v, gy c, gy c u, gy c v (in that order), in float;
 * the arrays hold n rounded up to 8 entries.
 * refine_avx2.c gives the same bits. */
typedef struct epr_flk_pass {
    const uint8_t *p;
    size_t stride;
    float a[4], f[2], piv;
    const float *u, *v, *tv, *gx, *gy;
    int n;
} epr_flk_pass;
#define EPR_FLK_SUMS 9
void epr_features_lk_sums(const epr_flk_pass *q, float acc[EPR_FLK_SUMS][8]);
void epr_features_lk_sums_avx2(const epr_flk_pass *q, float acc[EPR_FLK_SUMS][8]);
/* The refinement's template (refine.c): the (2 r + 3)^2 bilinear samples
 * of the image at p (row stride), sub-pixel weights fx, fy, into grid row
 * by row; then per template pixel i (row by row, offset in [-r, r]^2): tv
 * = its sample - the centre sample (returned), tgx, tgy = 0.5 (right -
 * left), 0.5 (below - above), wgx, wgy = those times wt[i]. Then the
 * template sums (see lk_template_sums) over the npad pixels into acc;
 * lk_lanes adds the 8 lanes of each of rows sums in double, lane 0
 * first. refine_avx2.c gives the same bits. */
typedef struct epr_flk_tmpl {
    const uint8_t *p;
    size_t stride;
    float fx, fy;
    int r, npad;
    float *grid, *tv, *tgx, *tgy, *wgx, *wgy;
    const float *wt, *u, *v;
} epr_flk_tmpl;
#define EPR_FLK_TSUMS 39
float epr_features_lk_tpx(const epr_flk_tmpl *t);
float epr_features_lk_tpx_avx2(const epr_flk_tmpl *t);
void epr_features_lk_tsums(const epr_flk_tmpl *t, float acc[EPR_FLK_TSUMS][8]);
void epr_features_lk_tsums_avx2(const epr_flk_tmpl *t, float acc[EPR_FLK_TSUMS][8]);
void epr_features_lk_lanes(float (*acc)[8], int rows, double *S);
void epr_features_lk_lanes_avx2(float (*acc)[8], int rows, double *S);

/* fast_sse2.c: the FAST bits (see epr_features_fast_row) of the pixels
 * [x, x + 16) for x = x0, x0 + 16, ... while x + 19 <= w (x0 a multiple
 * of 8, at least 3), those outside [EPR_FEATURES_BORDER, w -
 * EPR_FEATURES_BORDER) cleared; r[dy] is the row dy away (|dy| <= 3).
 * Returns the first x not done. The AVX2 one (CPU permitting): [x, x + 32)
 * while x + 35 <= w. */
int epr_features_fast_sse2(const uint8_t *const *r, int x0, int w, int t, uint8_t *bits);
int epr_features_fast_avx2(const uint8_t *const *r, int x0, int w, int t, uint8_t *bits);
/* harris_sse2.c: cs[0], cs[1], cs[2][i] = the sums over rows |dy| <= 3 of
 * gx^2, gx gy, gy^2 at column j + i (r[dy]: the row dy away, |dy| <= 4). */
void epr_features_harris_cols_sse2(const uint8_t *const *r, int j, int32_t cs[3][8]);
/* harris_sse2.c, AVX2 (CPU permitting): v[i] = the Harris response (detect.c)
 * of pixel x0 + i of the row (r as above; reads columns x0 - 4 .. x0 + 13). */
void epr_features_harris8_avx2(const uint8_t *const *r, int x0, int64_t v[8]);

/* pyramid_simd.c: the first pixels of a pyramid row (stream_push.c's
 * box_row and half_row: r0, r1 the source rows, d the level row of w);
 * returns how many are done. Box: d[x] from source pixels 2x, 2x + 1 (SSE2).
 * Half octave (AVX2, CPU permitting): source row weight fy, source column
 * position sx + x step (16.16) of pixel x, source rows of src_w. */
int epr_features_box_row_sse2(const uint8_t *r0, const uint8_t *r1, int w, uint8_t *d);
int epr_features_half_row_avx2(const uint8_t *r0, const uint8_t *r1, int fy, int32_t sx, int32_t step, int w,
                               int src_w, uint8_t *d);

/* EPR_ERR_NOT_FINITE when a position of a[na] or b[nb] is NaN/Inf, else
 * EPR_OK (match.c). */
epr_status epr_features_positions_finite(const epr_feature *a, size_t na, const epr_feature *b,
                                         size_t nb);

/* EPR_ERR_NOT_FINITE when an entry of F is NaN/Inf, else EPR_OK and
 * *norm2 = the sum of its squared entries in order (match.c); the F
 * checks of guided matching, the ambiguity check and verify. */
epr_status epr_features_F_norm2(const epr_mat3 *F, double *norm2);

/* The input checks of epr_features_ambiguous (ambiguity.c), its statuses
 * but NULL and WORKSPACE: the ambiguity verdict checks before its own
 * workspace test. */
epr_status epr_features_ambiguity_check(const epr_mat3 *F, const epr_feature *a, size_t na, const epr_feature *b,
                                        size_t nb, const epr_features_pair *pairs, size_t n,
                                        const epr_features_ambiguity_config *c);

#endif
