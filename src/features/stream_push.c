/* Row-streaming features: rows pushed in sensor order go into level 0's
 * ring; each level row made feeds the levels below it (2x2 box or the
 * half-octave resampling), and each level, on every new row, describes the
 * candidates whose patch is now whole, finds the corners of the row
 * EPR_FEATURES_NMS_LAG rows up and closes a band of cells when it ends.
 * finish sorts each level's kept candidates; the whole-frame detector is a
 * loop over push_row, its store in the output array. */
#include <string.h>
#include "features_internal.h"

#define HALF_NUM 181
#define HALF_STEP ((1L << 24) / HALF_NUM)
typedef char half_step_odd[HALF_STEP % 2 == 1 ? 1 : -1];

static uint8_t *ring_row(const epr_flevel *lv, int y)
{
    return lv->ring + (size_t)(y % EPR_FEATURES_RING_ROWS) * (size_t)lv->w;
}

/* Source row of level row y by half octaves: bilinear at (y + 1/2) * HALF_STEP - 1/2. */
static int32_t half_pos(int y)
{
    return (int32_t)(((2L * y + 1) * HALF_STEP) / 2 - 32768);
}

/* Last source row level lv's next row reads. */
static int source_last(const epr_flevel *lv, const epr_flevel *src)
{
    int y = lv->rows, iy;
    if (!lv->half)
        return 2 * y + 1;
    iy = half_pos(y) >> 16;
    return iy + 1 < src->h ? iy + 1 : iy;
}

/* Row y of a box level: each pixel the 2x2 box mean of the source, rounded half up. */
static void box_row(const epr_flevel *src, epr_flevel *lv, int y)
{
    const uint8_t *r0 = ring_row(src, 2 * y), *r1 = ring_row(src, 2 * y + 1);
    uint8_t *d = ring_row(lv, y);
    int x = EPR_FEATURES_HAVE_SSE2 ? epr_features_box_row_sse2(r0, r1, lv->w, d) : 0;
    for (; x < lv->w; x++)
        d[x] = (uint8_t)((r0[2 * x] + r0[2 * x + 1] + r1[2 * x] + r1[2 * x + 1] + 2) >> 2);
}

/* Row y of a half-octave level: bilinear in 16.16, 8-bit weights, rounded
 * half up (integers: the same everywhere). HALF_STEP is odd, so
 * half_pos(x) = x HALF_STEP + (HALF_STEP - 1) / 2 - 32768: a step per
 * pixel; a (256 - f) + b f as a 256 + (b - a) f, one product (exact). */
static void half_row(const epr_flevel *src, epr_flevel *lv, int y)
{
    int32_t sy = half_pos(y), sx = half_pos(0);
    int iy = sy >> 16, fy = (sy >> 8) & 255, iy1 = iy + 1 < src->h ? iy + 1 : iy, x;
    const uint8_t *r0 = ring_row(src, iy), *r1 = ring_row(src, iy1);
    uint8_t *d = ring_row(lv, y);
    x = 0;
    if (EPR_FEATURES_HAVE_AVX2 && epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2)) {
        x = epr_features_half_row_avx2(r0, r1, fy, sx, (int32_t)HALF_STEP, lv->w, src->w, d);
        sx += (int32_t)(x * HALF_STEP);
    }
    for (; x < lv->w; x++, sx += HALF_STEP) {
        int ix = sx >> 16, fx = (sx >> 8) & 255, ix1 = ix + 1 < src->w ? ix + 1 : ix;
        int32_t top = r0[ix] * 256 + (r0[ix1] - r0[ix]) * fx;
        int32_t bot = r1[ix] * 256 + (r1[ix1] - r1[ix]) * fx;
        d[x] = (uint8_t)((top * 256 + (bot - top) * fy + 32768) >> 16);
    }
}

/* The work of level row r (just written): describe the candidates of row
 * r - 15, FAST bits of row r - 4, corners of row r - 5, close its band. */
static void level_row(epr_features_stream *st, epr_flevel *lv)
{
    const int B = EPR_FEATURES_BORDER, R = EPR_FEATURES_RING_ROWS;
    int r = lv->rows, k, y = r - EPR_FEATURES_NMS_LAG;
    for (k = 0; k < R; k++)
        st->rowp[k] = ring_row(lv, (r - (R - 1) + k + R) % R);
    if (r >= EPR_FEATURES_DESC_LAG)
        epr_features_describe_due(st, lv, st->rowp + (R - 1 - EPR_FEATURES_DESC_LAG), r - EPR_FEATURES_DESC_LAG);
    if (y + 1 >= 0)
        epr_features_fast_row(st, lv, st->rowp + (R - EPR_FEATURES_NMS_LAG), y + 1);
    if (y >= B && y < lv->h - B) {
        epr_features_detect_row(st, lv, st->rowp + (R - 1 - EPR_FEATURES_NMS_LAG), y);
        if (y % st->cell_size == st->cell_size - 1 || y == lv->h - B - 1)
            epr_features_band_finish(st, lv);
    }
    lv->rows++;
}

epr_status epr_features_stream_push_row(epr_features_stream *st, int y, const uint8_t *row)
{
    int l;
    if (!st || !row)
        return EPR_ERR_NULL;
    if (!epr_features_is_stream(st))
        return EPR_ERR_ARG;
    if (y < 0 || y >= st->height)
        return EPR_ERR_SIZE;
    if (st->finished || y != st->next_row)
        return EPR_ERR_ORDER;
    if (st->levels > 0) {
        memcpy(ring_row(&st->lv[0], y), row, (size_t)st->width);
        level_row(st, &st->lv[0]);
    }
    /* A source always comes before the levels made from it. */
    for (l = 1; l < st->levels; l++) {
        epr_flevel *lv = &st->lv[l];
        const epr_flevel *src = &st->lv[lv->src];
        while (lv->rows < lv->h && source_last(lv, src) < src->rows) {
            if (lv->half)
                half_row(src, lv, lv->rows);
            else
                box_row(src, lv, lv->rows);
            level_row(st, lv);
        }
    }
    st->next_row++;
    return EPR_OK;
}

epr_status epr_features_stream_finish(epr_features_stream *st, epr_feature *feat, size_t capacity,
                                      size_t *count)
{
    size_t n = 0;
    int l;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    if (!st || !feat)
        return EPR_ERR_NULL;
    if (!epr_features_is_stream(st))
        return EPR_ERR_ARG;
    if (st->finished || st->next_row != st->height)
        return EPR_ERR_ORDER;
    if (capacity < (size_t)st->max_features)
        return EPR_ERR_SIZE;
    /* level l's first slot is at or past n: moving down never overwrites a
     * level still to come */
    for (l = 0; l < st->levels; l++) {
        epr_features_level_emit(st, l, feat + n);
        n += st->lv[l].n_heap;
    }
    st->finished = 1;
    *count = n;
    return EPR_OK;
}

epr_status epr_features_detect_frame(const epr_features_config *cfg, const uint8_t *img,
                                     size_t stride, int width, int height, void *work,
                                     size_t work_bytes, epr_feature *feat, size_t capacity,
                                     size_t *count)
{
    epr_features_config c;
    epr_features_stream *st;
    epr_status s;
    int y;
    if (!count)
        return EPR_ERR_NULL;
    *count = 0;
    if (!img || !work || !feat)
        return EPR_ERR_NULL;
    if (width < 1 || height < 1 || width > EPR_FEATURES_MAX_DIM || height > EPR_FEATURES_MAX_DIM)
        return EPR_ERR_SIZE;
    s = epr_features_config_resolve(cfg, &c);
    if (s != EPR_OK)
        return s;
    if (stride < (size_t)width)
        return EPR_ERR_ARG;
    if (capacity < (size_t)c.max_features)
        return EPR_ERR_SIZE;
    s = epr_features_stream_init_into(&st, &c, width, height, work, work_bytes, feat, capacity);
    for (y = 0; y < height && s == EPR_OK; y++)
        s = epr_features_stream_push_row(st, y, img + (size_t)y * stride);
    return s == EPR_OK ? epr_features_stream_finish(st, feat, capacity, count) : s;
}
