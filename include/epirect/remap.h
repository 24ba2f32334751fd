/* epirect — fixed-point, row-streaming remap: warp an image under a
 * homography from a bounded ring of source rows.
 *
 * BUILD SWITCHES (define to 0 or 1 on the compiler command line, e.g.
 * -DEPR_REMAP_STAGED=0; a bare -DNAME means 1). Every setting gives the
 * same output, bit for bit, on every target: the golden CRCs of
 * tests/kat_remap.c hold for all of them.
 *
 *   EPR_REMAP_STAGED     default: 1 where the compiler has 16-bit vector
 *                        lanes (SSE2, NEON, AltiVec, RISC-V V), else 0.
 *                        1: the RGB8/RGBA8 interior sampler gathers a span's
 *                        taps and weights into staging buffers (about 3 KB
 *                        of stack per span) and interpolates them in a loop
 *                        the compiler vectorises; 0: a scalar per-channel
 *                        loop, no staging (fewer instructions on scalar
 *                        cores such as Cortex-M).
 *   EPR_REMAP_DSP        default: 1 where the core has the Armv7E-M DSP
 *                        extension (__ARM_FEATURE_DSP: Cortex-M4, M7, M33)
 *                        and the build optimizes (-Og and up; its assembly
 *                        loops do not fit GCC's -O0 register allocation),
 *                        else 0. 1: the GRAY8, RGB8, RGBA8 and GRAY16
 *                        interior samplers use its 16-bit lane
 *                        instructions, and rows of chord-form plans are
 *                        sampled as their spans are generated; 1 without
 *                        the extension is a compile error.
 *   EPR_REMAP_NO_INT128  default: 0. 0: the integer span generator's
 *                        64x64 -> 128-bit high product uses unsigned
 *                        __int128 where the compiler has it; 1: 32-bit
 *                        limbs everywhere, as on 32-bit targets (lets a
 *                        64-bit host test that path).
 *   EPR_REMAP_NO_SIMD    default: 0. 0: on x86-64 (GCC or Clang) the
 *                        interior samplers have AVX-512 (f/bw/vl/dq/vbmi)
 *                        and AVX2 kernels, chosen at plan set-up from what
 *                        the CPU reports (stored in the plan; the library
 *                        itself stays built for the SSE2 baseline), and an
 *                        SSE2 kernel (not chosen: no faster than the
 *                        portable path there); on little-endian aarch64 a
 *                        NEON kernel. Elsewhere, and with 1, the portable C
 *                        samplers only. Source files: src/remap/sample_*.c.
 *
 * H maps input (source) pixels to output pixels, x_out ~ H x_in; the plan
 * inverts it. Pixel centres at integer coordinates, (0, 0) the top-left
 * pixel. Bilinear interpolation.
 *
 * Stages:
 *   1. the plan (built once per homography and sizes, in double): for every
 *      output row, the source rows it reads, the span length N and the
 *      output columns that can touch the source;
 *   2. the per-row span generator: for output row v it evaluates the exact
 *      projective source position every N pixels and emits integer spans
 *      (16.16 start + 16.16 step), no per-pixel divide. The ends come from
 *      64-bit integer numerators and a reciprocal carried by Newton steps
 *      (integers only, one 32-bit divide per row); when every position of
 *      the output lies inside the clamp box and rows stay within 512 px of
 *      their chords, only each row's two end points are evaluated so, the
 *      span ends between them being the chord (64-bit integers) plus the
 *      exact rational deviation from it evaluated in IEEE float (one float
 *      divide per span end, bounded in the plan); plans with extreme
 *      perspective or zoom (w of the inverse varying more than 63x over the
 *      output, or homogeneous source coordinates of 2^21 px and more)
 *      evaluate them in double instead (epr_remap_info.int_spans). Either
 *      way the integers are the same on every target;
 *   3. the integer sampler (positions rounded to 1/256 px, 8-bit bilinear
 *      weights, round-half-up of the exact weighted sum) over a table of
 *      source-row pointers, which the drivers fill from a frame (whole
 *      frame), a callback (pull) or a tagged ring (push).
 *
 * Accuracy: N is chosen per row so that the 16.16 stepped position differs
 * from the exact double projection by at most params.max_error_px (default
 * 1/256 px) for every output pixel whose source position lies within
 * EPR_REMAP_SAFE_MARGIN px of the source (always true for pixels that read
 * the source in constant-border mode): curvature of the chord, rounding of
 * the ends and steps and the ends' own error (integer generator: below
 * 2^-19 px, chord form below 2^-11 px, both bounded by the plan) all come
 * off the bound. Source positions
 * are clamped a little beyond that margin; a span whose ends fall on
 * different sides of the clamp is cut to single exactly evaluated pixels.
 * The sampler then rounds the position to 1/256 px: total position error
 * <= max_error_px + 1/512 px.
 *
 * CAMERA FORMATS (NV12, YUYV; source and output in the same format). Each
 * plane or channel is sampled at its own resolution from the same geometry:
 * a chroma sample's output position is mapped to luma coordinates, through
 * the map, and back to the source's chroma grid. Siting (pixel centres at
 * integers, luma coordinates): NV12 chroma sample (i, j) sits at (2i, 2j + 0.5)
 * (MPEG-2 / "left" siting: co-sited with the even luma column, halfway
 * between the two luma rows); YUYV chroma sample i at (2i, y) (co-sited with
 * the even luma pixel). fill[0], fill[1], fill[2] are Y, U, V.
 * Rows are numbered as they lie in memory. YUYV: row y is one packed row of
 * 2 * width bytes. NV12: rows 0..height-1 are the Y rows, rows height + j
 * (j < height / 2) the UV rows, each width bytes; a frame buffer is
 * contiguous (the UV plane starts at row height, same stride, as V4L2 NV12).
 * epr_remap_frame reads and writes such buffers, epr_remap_pull_row makes
 * one output row of that numbering (calling src_row with source rows of it),
 * epr_remap_row_range and epr_remap_row_coords take it (NV12 chroma
 * positions in units of the UV grid). Push, NV12: rows in sensor order Y
 * 2j, Y 2j+1, then UV j (the chroma row of a row pair is complete after its
 * second Y row); the emit callback gets Y rows in order and UV rows in
 * order, each as soon as it can be made, the two interleaved.
 *
 * Memory, all in caller buffers, nothing else: the plan
 * (epr_remap_plan_size), read-only once built; per stream either a ring
 * (epr_remap_ring_size: slots, one output row and the stream's scratch) or,
 * for the frame and pull drivers and epr_remap_row_coords, a scratch
 * buffer (epr_remap_scratch_size: the source-row table and the span
 * buffer). One plan serves any number of streams at once (e.g. two rings on
 * two DMA channels), each with its own ring or scratch; a ring or scratch
 * serves one call at a time. epr_remap_plan_init uses about 2 KB of stack
 * for spans while it builds the row table.
 */
#ifndef EPIRECT_REMAP_H
#define EPIRECT_REMAP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "epirect/status.h"
#include "epirect/mat3.h"
#include "epirect/lens.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest source width/height (keeps 16.16 positions plus margin in int32). */
#define EPR_REMAP_MAX_SRC_DIM 8192
/* Largest output width/height. */
#define EPR_REMAP_MAX_DST_DIM 16384
/* Source positions are clamped to this many px beyond the source before
 * stepping (replicate mode: pixels further out than this get an
 * approximate, still in-bounds, edge value). */
#define EPR_REMAP_SAFE_MARGIN 4096
/* Longest span (pixels between exact evaluations). */
#define EPR_REMAP_MAX_SPAN 128

typedef enum epr_remap_pixel_format {
    EPR_REMAP_PIX_GRAY8 = 0,   /* 1 byte per pixel */
    EPR_REMAP_PIX_RGB8 = 1,    /* 3 interleaved bytes */
    EPR_REMAP_PIX_RGBA8 = 2,   /* 4 interleaved bytes (alpha interpolated like colour) */
    EPR_REMAP_PIX_GRAY16 = 3,  /* one uint16_t in native byte order (raw sensor data) */
    EPR_REMAP_PIX_NV12 = 4,    /* 4:2:0 (see CAMERA FORMATS): a Y plane, then U,V interleaved at half
                                  width and height; widths and heights even */
    EPR_REMAP_PIX_YUYV = 5     /* 4:2:2 packed (see CAMERA FORMATS): Y0 U Y1 V per pixel pair; widths even */
} epr_remap_pixel_format;

typedef enum epr_remap_border {
    EPR_REMAP_BORDER_CONSTANT = 0,   /* taps outside the source take the fill value */
    EPR_REMAP_BORDER_REPLICATE = 1   /* taps outside are clamped to the nearest edge pixel */
} epr_remap_border;

typedef struct epr_remap_params {
    int src_width, src_height;   /* 1..EPR_REMAP_MAX_SRC_DIM */
    int dst_width, dst_height;   /* 1..EPR_REMAP_MAX_DST_DIM */
    epr_remap_pixel_format format;
    epr_remap_border border;
    uint16_t fill[4];            /* per channel; <= 255 for 8-bit formats */
    int max_ring_rows;           /* 0: no limit; else plan refuses a larger ring */
    double max_error_px;         /* stepping error bound, px; 0: 1/256. Range [1/512, 1] */
} epr_remap_params;

/* Defaults: the given sizes and format, constant border, fill 0, no ring
 * limit, max_error_px = 1/256. Does not validate the sizes (plan_init does). */
epr_status epr_remap_params_default(epr_remap_params *p, int src_width, int src_height,
                                    int dst_width, int dst_height, epr_remap_pixel_format format);

/* Bytes per pixel of a format (1, 3, 4 or 2; NV12 1: each Y or UV row is width
 * bytes; YUYV 2). EPR_ERR_ARG for an unknown one. */
epr_status epr_remap_pixel_size(epr_remap_pixel_format format, int *bytes);

typedef struct epr_remap_plan epr_remap_plan;   /* lives in the caller's buffer */

/* Bytes of plan buffer needed for these params (depends on sizes only, so
 * it can be asked before the homography is known). Any alignment is fine:
 * the plan aligns itself inside the buffer. p is required here and in
 * epr_remap_plan_init (it carries the sizes, which have no default; the
 * library's rule "NULL params mean defaults" is for tuning parameters):
 * Errors: NULL, SIZE, ARG. */
epr_status epr_remap_plan_size(const epr_remap_params *p, size_t *bytes);

/* Build a plan for H (source -> output) in buf[bytes]. *plan points into buf.
 * Errors: EPR_ERR_NULL, EPR_ERR_NOT_FINITE (H or max_error_px), EPR_ERR_SIZE,
 * EPR_ERR_ARG (format, border, fill, error bound), EPR_ERR_WORKSPACE (bytes too small),
 * EPR_ERR_SINGULAR (H not invertible: the test of epr_mat3_inverse, or its
 * inverse overflows, or, scaled to w <= 1 over the output, its numerators
 * exceed 2^1000 there: a degenerate map), EPR_ERR_W_SIGN (w of the inverse
 * mapping is zero or changes sign over the output rectangle [0, W] x [0, H-1]
 * — the horizon is in view), EPR_ERR_RING_LIMIT (ring_rows > max_ring_rows). */
epr_status epr_remap_plan_init(const epr_mat3 *H, const epr_remap_params *p,
                               void *buf, size_t bytes, epr_remap_plan **plan);

/* A plan for a map that is not a homography: a camera with lens
 * distortion seen through a new pinhole camera, turned (undistortion,
 * calibrated rectification). Output pixel (u, v) -> ray R^T K_new^-1 (u, v, 1)
 * in the source camera (R: source camera -> output camera, OpenCV's R of
 * initUndistortRectifyMap, R1/R2 of stereoRectify) -> normalised (x/z, y/z)
 * -> lens (lens.h) -> K_src -> source pixel. K_new, K_src: upper triangular,
 * K[8] = 1, fx, fy > 0.
 * Spans: the exact source position (double) at knots every K pixels of a
 * row and each interval's midpoint, a quadratic through them evaluated
 * every n pixels, linear 16.16 steps in between; K and n are chosen per
 * row at plan time so that the measured quadratic error (counted 5/4 times)
 * plus the chord and rounding terms stay <= max_error_px (so the same
 * bound as for homographies, for positions within EPR_REMAP_SAFE_MARGIN px
 * of the source; total with the sampler's rounding <= max_error_px + 1/512).
 * The ring height and row table are exact over each row's curved
 * footprint (derived from the very spans the sampler uses).
 * Errors: those of epr_remap_plan_init, EPR_ERR_ARG (K not a camera matrix,
 * lens not built by epr_lens_init), EPR_ERR_NOT_ROTATION, EPR_ERR_W_SIGN
 * (a ray of the output at or behind the source camera), EPR_ERR_LENS_FOLD
 * (the output's rays reach past the lens's valid field, where the model is
 * not monotonic). Plan time evaluates the lens a few times per output pixel. */
epr_status epr_remap_plan_init_lens(const epr_mat3 *K_new, const epr_mat3 *R, const epr_mat3 *K_src,
                                    const epr_lens *lens, const epr_remap_params *p,
                                    void *buf, size_t bytes, epr_remap_plan **plan);

typedef struct epr_remap_info {
    int ring_rows;         /* push: source rows the ring must hold (exact for this plan) */
    int window_rows;       /* largest source-row range one output row reads (pull/frame) */
    int first_output_after;/* push: source rows fed before output row 0 is emitted */
    int max_row_lag;       /* push: max over v of (last source row needed so far) - v */
    int min_span, max_span;/* span length N over the rows (pixels per exact evaluation) */
    size_t plan_bytes;     /* = epr_remap_plan_size */
    size_t ring_bytes;     /* = epr_remap_ring_size(plan, 0) */
    size_t scratch_bytes;  /* = epr_remap_scratch_size */
    size_t src_row_bytes;  /* packed bytes of one source row in the ring */
    size_t dst_row_bytes;  /* bytes of one output row */
    bool int_spans;        /* true: span ends in integer arithmetic (w of the inverse within
                              1:63 over the output, moderate positions); false: in double
                              (extreme perspective or zoom; see stage 2 above) */
    int chroma_ring_rows;  /* NV12: UV rows the push ring holds besides ring_rows Y rows; else 0 */
} epr_remap_info;

/* Figures of a built plan. */
epr_status epr_remap_plan_info(const epr_remap_plan *plan, epr_remap_info *info);

/* Source rows [*y_first, *y_last] that output row v reads (*y_first > *y_last
 * when it reads none: the row is all fill). Errors: NULL, SIZE (v out of range). */
epr_status epr_remap_row_range(const epr_remap_plan *plan, int v, int *y_first, int *y_last);

/* Bytes of scratch that epr_remap_frame, epr_remap_pull_row and
 * epr_remap_row_coords need for this plan (any alignment: the drivers align
 * inside it). Contents need no initialisation and are not kept between
 * calls. Errors: NULL, ARG (not a plan). */
epr_status epr_remap_scratch_size(const epr_remap_plan *plan, size_t *bytes);

/* The span generator's output for row v, for tests and tools: x16[u], y16[u]
 * (arrays of dst_width) receive the 16.16 source position the sampler steps
 * to for each column u in [*u_lo, *u_hi] (columns outside are all fill in
 * constant mode and are left untouched). The sampler uses
 * floor((p + 128) / 256) / 256 px, i.e. p rounded to 1/256 px.
 * scratch[scratch_bytes]: see epr_remap_scratch_size.
 * Errors: NULL, SIZE (v out of range), WORKSPACE (scratch too small). */
epr_status epr_remap_row_coords(const epr_remap_plan *plan, int v, int32_t *x16, int32_t *y16,
                                int *u_lo, int *u_hi, void *scratch, size_t scratch_bytes);

/* ---- whole frame ---- */

/* Warp a whole frame: src rows at src + y * src_stride, output rows at
 * dst + v * dst_stride (strides in bytes, at least one packed row; even and
 * pointers 2-aligned for GRAY16; (rows - 1) * stride within SIZE_MAX).
 * scratch[scratch_bytes]: see epr_remap_scratch_size. Errors: NULL,
 * SIZE/ARG (stride, alignment), WORKSPACE (scratch too small). */
epr_status epr_remap_frame(const epr_remap_plan *plan, const void *src, size_t src_stride,
                           void *dst, size_t dst_stride, void *scratch, size_t scratch_bytes);

/* ---- pull ---- */

/* Returns a pointer to packed source row y (0 <= y < src_height), or NULL
 * if it cannot (the driver then returns EPR_ERR_RING_MISS). */
typedef const void *(*epr_remap_src_row_fn)(void *user, int y);

/* Produce output row v into dst_row (dst_width pixels), calling src_row for
 * each source row in epr_remap_row_range(v), ascending. Output rows may be
 * produced in any order. scratch[scratch_bytes]: see epr_remap_scratch_size.
 * Errors: NULL, SIZE, RING_MISS (callback NULL), WORKSPACE (scratch too small). */
epr_status epr_remap_pull_row(const epr_remap_plan *plan, int v, epr_remap_src_row_fn src_row,
                              void *user, void *dst_row, void *scratch, size_t scratch_bytes);

/* ---- push (camera firmware) ---- */

typedef struct epr_remap_ring epr_remap_ring;   /* lives in the caller's buffer */

/* Called with each output row as soon as its source rows are in, in order
 * v = 0, 1, ...; row (dst_width pixels, packed) is valid during the call.
 * A negative return stops the push and is returned by epr_remap_push_row. */
typedef epr_status (*epr_remap_emit_fn)(void *user, int v, const void *row);

/* Bytes for a ring of ring_rows slots (0: the plan's ring_rows): slots,
 * their row tags, one output row and the stream's scratch (NV12: ring_rows Y
 * slots and (ring_rows + 1) / 2 UV slots; 0: the plan's two figures).
 * Errors: NULL, ARG (not a plan), SIZE (ring_rows < 0 or > src_height). */
epr_status epr_remap_ring_size(const epr_remap_plan *plan, int ring_rows, size_t *bytes);

/* Set up a ring in buf[bytes] (ring_rows 0: the plan's figure; fewer is
 * allowed and then fails with EPR_ERR_RING_MISS when a row has been
 * overwritten — never stale data). The ring keeps a pointer to plan.
 * Errors: NULL, SIZE (ring_rows < 0 or > src_height), WORKSPACE. */
epr_status epr_remap_ring_init(const epr_remap_plan *plan, int ring_rows, void *buf, size_t bytes,
                               epr_remap_ring **ring);

/* Zero-copy: *slot receives the ring slot where source row y (which must be
 * the next row expected) can be written, e.g. by DMA, before
 * epr_remap_push_row(ring, y, NULL, ...). Errors: NULL, ORDER, SIZE (y
 * outside [0, src_height), or a ring of 0 rows, which has no slots: push
 * with row == NULL directly). */
epr_status epr_remap_ring_slot(epr_remap_ring *ring, int y, void **slot);

/* Feed source row y (rows must come in sensor order 0, 1, ..., src_height-1,
 * NV12: the order of CAMERA FORMATS; anything else is EPR_ERR_ORDER). row: src_width packed pixels, copied into
 * the ring; NULL means it was already written via epr_remap_ring_slot. Then
 * every output row whose source rows are all in is produced and emitted.
 * After row src_height-1 all output rows have been emitted.
 * Errors: NULL, ORDER, SIZE, RING_MISS, or the emit callback's status. */
epr_status epr_remap_push_row(epr_remap_ring *ring, int y, const void *row,
                              epr_remap_emit_fn emit, void *user);

/* Output rows emitted so far (the next v to be emitted; NV12: Y and UV rows
 * together). */
epr_status epr_remap_ring_rows_emitted(const epr_remap_ring *ring, int *rows);

#ifdef __cplusplus
}
#endif
#endif
