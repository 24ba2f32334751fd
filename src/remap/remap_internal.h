/* Internal types of the remap, shared by its stages (not installed).
 *
 * Stages and who may call whom:
 *   plan.c        params, the plan's layout and its row table; calls the
 *                 generator's init, then its functions (gen_columns,
 *                 gen_span_len, gen_spans) to learn the columns, N and
 *                 rows of each output row.
 *   homography.c  the homography coordinate generator: set-up from H,
 *                 columns, span length; its spans are span_int.c's or
 *                 span_double.c's.
 *   hom_rows.c    the homography's row table in float where a bound
 *                 proves it equals the double path's (plan.c calls it).
 *   span_int.c, span_double.c  the two evaluations of a homography's span
 *                 ends (integers; double for extreme plans).
 *   sample.c      the samplers per pixel format and one output row from
 *                 the generator's spans (gen_spans).
 *   work.c        the per-stream scratch (source-row table, span buffer).
 *   drivers.c     frame, pull and row_coords; ring.c the push driver. Both
 *                 call sample.c and work.c only.
 * The plan is read-only after epr_remap_plan_init: everything a driver
 * writes while producing a row lives in a remap_work. */
#ifndef EPIRECT_REMAP_INTERNAL_H
#define EPIRECT_REMAP_INTERNAL_H

#include "epirect/remap.h"
#include "remap_simd.h"
#include "epirect/lens.h"
#include <stdint.h>

#define PLAN_MAGIC 0x52504d31u   /* "RPM1" */
#define RING_MAGIC 0x52494e47u   /* "RING" */
#define SPAN_CHUNK 64            /* spans one generator call writes at most */
#define SAFE ((int32_t)EPR_REMAP_SAFE_MARGIN)
/* Biased positions: 16.16 + SAFE px + 1/512 px so that (pos >> 8) is the
 * position rounded to 1/256 px and always non-negative. */
#define BIAS_ROUND 128           /* 1/512 px in 16.16 */
#define BIAS16 (((int32_t)SAFE << 16) + BIAS_ROUND)
#define MEM_ALIGN 16u            /* alignment of every region carved from a caller buffer */
#define DEFAULT_MAX_ERROR_PX (1.0 / 256.0)

typedef struct row_info {
    int16_t y_first, y_last;   /* source rows read (y_first > y_last: none) */
    int16_t u_lo, u_hi;        /* output columns that may read the source */
    int16_t span;              /* N for this row */
    int16_t emit_after;        /* push: emitted once this source row is in (-1: at once) */
    int16_t knot;              /* lens generator: pixels between exact evaluations */
} row_info;

/* One run of output pixels: position of pixel k is (x + k dx, y + k dy),
 * biased 16.16 (BIAS16 added). interior: every tap of every pixel is inside
 * the source, so the sampler can skip all border logic. */
typedef struct span {
    int32_t u0, n;
    int32_t x, y, dx, dy;
    int32_t interior;
} span;

/* ---------------------------------------------------------------------------
 * The coordinate generator: the one interface between a geometric map and
 * the rest of the remap (plan table, samplers, ring, drivers). A second map
 * (e.g. lens distortion) is a second generator: a gen_kind, its state in
 * gen_state, an init that fills both (plan.c's plan_build takes it), its
 * three functions and their cases in gen_columns, gen_span_len and
 * gen_spans below; nothing else changes. Direct calls through a switch, not
 * function pointers: the call graph stays static (stack analysis of
 * tools/fw_report.sh) and the plan holds no code addresses.
 *
 * Contract of gen_columns, gen_span_len and gen_spans, for a plan pl whose
 * generator is set:
 *  gen_columns(pl, v, box, &ulo, &uhi)   plan time. The output columns u in
 *      [0, dst_width - 1] of row v whose exact source position lies in the
 *      box [box[0], box[1]] x [box[2], box[3]] (source px), as one interval
 *      (*ulo > *uhi: none). Used for the constant border only.
 *  gen_span_len(pl, v, ua, ub, err)   plan time. The span length N in
 *      [1, EPR_REMAP_MAX_SPAN] for columns [ua, ub] of row v: every pixel of
 *      a span of at most N pixels, stepped from its exact (rounded) ends,
 *      lies within err px of its exact source position, for positions
 *      within EPR_REMAP_SAFE_MARGIN px of the source.
 *  gen_spans(pl, v, &u, out)   run time. The spans of output row v from
 *      column *u (pl->rows[v].u_lo <= *u) on, at most SPAN_CHUNK of them, in
 *      ascending u, each of n in [1, rows[v].span] pixels, contiguous, none
 *      past rows[v].u_hi; *u advances past the last one; returns how many (0
 *      when *u > u_hi). Positions biased 16.16, clamped to
 *      [-(SAFE - 1), size - 2 + SAFE] px, interior set by span_set_interior.
 *      A pure function of (pl, v, *u): it reads the plan only (re-entrant),
 *      and the same call gives the same spans, so the plan can derive from
 *      them the source rows the sampler will read.
 * ------------------------------------------------------------------------ */

/* Homography state: output -> source g (w > 0 over the output, w <= 1), and
 * the integer form of its numerators (see span_int.c): at (u, v) the
 * numerators of x + SAFE and y + SAFE are gx[0] u + gx[1] v + gx[2] and
 * likewise gy, in 2^-40 units, and w is gw[0] u + gw[1] v + gw[2] in 2^-61
 * units, used when the plan's int_spans is set. */
typedef struct hom_gen {
    double g[9];
    int64_t gx[3], gy[3], gw[3];
    int clamp_free;    /* every position of the output lies inside the clamp box */
    int chord;         /* span ends from each row's exact chord plus a float deviation (span_int.c) */
    double end_err;    /* bound on a span end's error before its 16.16 rounding */
} hom_gen;

/* Lens state (span_lens.c): output plane pixel (u, v, 1) -> ray in the
 * source camera M = R^T K_new^-1 A; distorted normalised (xd, yd, 1) ->
 * source plane pixel: rows P of A^-1 K_src; the model (kernel/lens.h). */
typedef struct lens_gen {
    double M[9], P[6], k[8];
    int model;
    /* the same in single precision, for the knots of rows whose rows[v].knot
     * is positive (span_lens.c; negative: double knots, |knot| apart) */
    float Mf[9], Pf[6], kf[8];
    int has_f;
} lens_gen;

typedef union gen_state {
    hom_gen hom;
    lens_gen lens;
} gen_state;

typedef struct epr_remap_plan plan_t;

/* The generators. */
typedef enum gen_kind { GEN_HOMOGRAPHY = 1, GEN_LENS = 2 } gen_kind;

/* Plane formats of the camera formats' sub-plans (never in a caller's
 * params): the NV12 chroma plane (U,V interleaved), a YUYV row's luma (byte
 * 2x) and chroma (bytes 4i + 1, 4i + 3). The NV12 luma plane is GRAY8. */
#define PIX_UV8 ((epr_remap_pixel_format)16)
#define PIX_YUYV_Y ((epr_remap_pixel_format)17)
#define PIX_YUYV_UV ((epr_remap_pixel_format)18)

static inline int is_plane_fmt(epr_remap_pixel_format f)
{
    return f == PIX_UV8 || f == PIX_YUYV_Y || f == PIX_YUYV_UV;
}

static inline int is_yuv_fmt(epr_remap_pixel_format f)
{
    return f == EPR_REMAP_PIX_NV12 || f == EPR_REMAP_PIX_YUYV;
}

struct epr_remap_plan {
    uint32_t magic;
    epr_remap_params p;
    int bpp;                       /* bytes per pixel */
    /* Camera formats (see yuv.c): a plan of format NV12 or YUYV is a
     * container of two plane plans, sub[0] luma and sub[1] chroma, built in
     * its buffer; its own rows (out_rows of them, memory-row numbering)
     * carry the push schedule. pa: a plane plan's coordinates -> luma
     * coordinates, x_l = pa[0] x + pa[1], y_l = pa[2] y + pa[3] (source and
     * output alike); the generator's init composes it (identity: pa_set 0). */
    int in_rows, out_rows;         /* source / output rows in memory numbering */
    int pa_set;
    double pa[4];
    const struct epr_remap_plan *sub[2];
    int chroma_ring_rows;          /* NV12 container: the UV ring */
    gen_kind gen;                  /* the coordinate generator (set by its init) */
    gen_state gs;                  /* its fixed tables */
    int int_spans;                 /* epr_remap_info.int_spans, set by the generator */
    int kernel;                    /* interior sampler kind (remap_simd.h), set at plan set-up */
    int ring_rows, window_rows, first_output_after, max_row_lag, min_span, max_span;
    size_t bytes;
    row_info *rows;                /* dst_height */
};

/* Per-stream scratch: what a driver writes while it produces a row. */
typedef struct remap_work {
    const unsigned char **tab;     /* src_height: row pointers for the current output row */
    span *spans;                   /* SPAN_CHUNK */
} remap_work;

static inline size_t align_up(size_t n) { return (n + (MEM_ALIGN - 1u)) & ~(size_t)(MEM_ALIGN - 1u); }

static inline unsigned char *align_ptr(void *buf)
{
    uintptr_t a = (uintptr_t)buf;
    return (unsigned char *)buf + ((MEM_ALIGN - (a & (MEM_ALIGN - 1u))) & (MEM_ALIGN - 1u));
}

/* Reserves n bytes (rounded up to MEM_ALIGN) at offset *off of base and
 * returns them; NULL when only measuring (base NULL). Every layout (plan,
 * ring, work) is one function run twice: to measure, then to carve. */
static inline void *carve(unsigned char *base, size_t *off, size_t n)
{
    void *p = base ? (void *)(base + *off) : NULL;
    *off += align_up(n);
    return p;
}

static inline int channels_of(epr_remap_pixel_format f)
{
    return f == EPR_REMAP_PIX_RGB8 || is_yuv_fmt(f) ? 3 : f == EPR_REMAP_PIX_RGBA8 ? 4 :
           f == PIX_UV8 || f == PIX_YUYV_UV ? 2 : 1;
}

/* pl is a built plan (not just any pointer into a buffer). */
static inline int plan_ok(const plan_t *pl) { return pl && pl->magic == PLAN_MAGIC; }

/* Which side of the clamp box [lo, hi] a (16.16) position is on: 0 inside,
 * 1 at or below lo, 2 at or above hi. */
static inline int clamp_side(int32_t p, int32_t lo, int32_t hi) { return p <= lo ? 1 : p >= hi ? 2 : 0; }

/* Sets s->interior from its first and last pixel (stepping is linear, so
 * they bound the span). */
/* The source pixel (integer part) of the biased position p of a span's
 * pixel k: p = start + k step. */
static inline int32_t span_px(int32_t start, int32_t step, int32_t k)
{
    return (((start + k * step) >> 8) >> 8) - SAFE;
}

/* The source rows of a span's first and last pixels. */
static inline void span_rows(const span *s, int32_t *ya, int32_t *yb)
{
    *ya = ((s->y >> 8) >> 8) - SAFE;
    *yb = span_px(s->y, s->dy, s->n - 1);
}

static inline void span_set_interior(const plan_t *pl, span *s)
{
    /* integer part in [0, size - 2] <=> biased p - SAFE 2^16 in [0, (size - 1) 2^16) */
    const uint32_t lo = (uint32_t)SAFE << 16;
    const uint32_t wx = (uint32_t)(pl->p.src_width - 1) << 16, wy = (uint32_t)(pl->p.src_height - 1) << 16;
    const uint32_t last = (uint32_t)(s->n - 1);
    uint32_t xa = (uint32_t)s->x - lo, ya = (uint32_t)s->y - lo;
    uint32_t xb = (uint32_t)s->x + last * (uint32_t)s->dx - lo, yb = (uint32_t)s->y + last * (uint32_t)s->dy - lo;
    s->interior = (xa < wx) & (xb < wx) & (ya < wy) & (yb < wy);
}

/* plan.c */
size_t epr_rm_src_row_bytes(const plan_t *pl);
size_t epr_rm_dst_row_bytes(const plan_t *pl);

/* plan.c: a plan for params p (any format, plane formats included) in
 * buf[bytes], its generator set up by gen_init from geometry after pl->pa
 * is set from pa (NULL: identity). */
typedef epr_status (*gen_init_fn)(plan_t *pl, const void *geometry);
epr_status epr_rm_plan_build(const epr_remap_params *p, const double *pa, gen_init_fn gen_init,
                             const void *geometry, void *buf, size_t bytes, plan_t **plan);
/* plan.c: row v's source rows [yf, yl] (yf > yl: none) into the row table
 * and the push schedule (running: the last source row needed so far, -1 at
 * the start; ring_rows, window_rows, first_output_after, max_row_lag). */
void epr_rm_schedule_row(plan_t *pl, int v, int yf, int yl, int *running);
/* plan.c: bytes of plan buffer for params p (any format), no checks. */
size_t epr_rm_plan_bytes(const epr_remap_params *p);

/* yuv.c: the camera-format containers. sub_params: the params of plane i
 * (0 luma, 1 chroma) of a container with params p, and its pa (4 doubles).
 * build: sets up the sub-plans in the container pl (layout already carved,
 * sub buffers given) and its schedule. */
void epr_rm_yuv_sub_params(const epr_remap_params *p, int i, epr_remap_params *sp, double *pa);
epr_status epr_rm_yuv_build(plan_t *pl, void *const subbuf[2], const size_t subbytes[2],
                            gen_init_fn gen_init, const void *geometry);
/* yuv.c: output row r (memory numbering) of a container from w. */
void epr_rm_yuv_sample_row(const plan_t *pl, const remap_work *w, int r, unsigned char *dst);
/* sample_yuv.c: one row of a plane plan (format PIX_UV8, PIX_YUYV_Y or
 * PIX_YUYV_UV); writes only that plane's bytes of dst. */
void epr_rm_sample_plane_row(const plan_t *pl, const remap_work *w, int v, unsigned char *dst);

/* homography.c: sets pl->gen, pl->gs.hom and pl->int_spans for H (source ->
 * output) over the output of pl->p. NOT_FINITE, SINGULAR, W_SIGN. */
epr_status epr_rm_hom_init(plan_t *pl, const epr_mat3 *H);

/* span_int.c: the integer form of pl->gs.hom when it fits (sets int_spans,
 * gx, gy, gw, clamp_free, chord, end_err), given the least w over the output. */
void epr_rm_hom_int_setup(plan_t *pl, double wmin);
int epr_rm_hom_spans_int(const plan_t *pl, int v, int *u, span *out);

/* round(d / len) (halves up) for len >= 1: a span's step from its ends. */
static inline int32_t rm_div_round(int32_t d, int32_t len)
{
    int32_t t = d + (int32_t)((uint32_t)len >> 1), q = t / len;
    return q * len > t ? q - 1 : q;
}

/* span_int.c's chord form (pl->gs.hom.chord; the formula is there) as a
 * cursor over one row's span ends, so that a sampler can consume the spans
 * as they come (no span array): epr_rm_chord_begin(pl, v, u, &k) for u a
 * span end of row v (u_lo, or where an earlier span ended) in [u_lo, u_hi];
 * then while k.t < k.L: the next span starts at column u_lo + k.t at
 * (k.px, k.py), len = chord_next(&k) pixels, and ends at the new (k.px,
 * k.py); its step is rm_div_round(end - start, len). */
typedef struct chord_row {
    int64_t cx, cy;        /* chord at the current span end, 2^-32 px (SAFE included), plus
                              CHORD_BIAS (so that >> 16 is the biased 16.16 chord, rounded) */
    int64_t sx, sy;        /* chord step over one span of n px */
    int64_t qxl, qyl;      /* exact far end (t = L) */
    float k, gx, gy, lf;   /* 1 / W(0) dW/du; D k / L in deviation units; L */
} chord_row;

typedef struct chord_cur {
    chord_row c;
    float tf, nf;          /* t, n as floats */
    int t, L, n;           /* columns from u_lo of the current end; the row's; its span */
    int32_t px, py;        /* position at the current end (biased 16.16) */
    int32_t qxe, qye;      /* position at the far end t = L */
} chord_cur;

#define CHORD_BIAS (((int64_t)BIAS_ROUND << 16) + 32768)

/* The biased 16.16 position: chord c (biased, 2^-32 px) plus deviation d
 * (2^-20 px, truncated toward zero), rounded to nearest. */
static inline int32_t chord_fix(int64_t c, float d)
{
    return (int32_t)((c + (int64_t)(int32_t)d * 4096) >> 16);
}

/* The deviation's factor t (L - t) / (1 + k t) at t (0 at t = 0) */
static inline float chord_h(const chord_row *c, float t)
{
    float a = c->lf - t, den = c->k * t;
    a = a * t;
    den = den + 1.0f;
    return a / den;
}

void epr_rm_chord_begin(const plan_t *pl, int v, int u, chord_cur *k);

/* Advances k by one span (k->t < k->L) and returns its length. */
static inline int chord_next(chord_cur *k)
{
    const int len = k->L - k->t < k->n ? k->L - k->t : k->n;
    if (k->t + len == k->L) {   /* the far end: exact */
        k->px = k->qxe;
        k->py = k->qye;
    } else {
        float h;
        k->c.cx += k->c.sx;
        k->c.cy += k->c.sy;
        k->tf = k->tf + k->nf;
        h = chord_h(&k->c, k->tf);
        k->px = chord_fix(k->c.cx, k->c.gx * h);
        k->py = chord_fix(k->c.cy, k->c.gy * h);
    }
    k->t += len;
    return len;
}

/* span_double.c */
int epr_rm_hom_spans_double(const plan_t *pl, int v, int *u, span *out);

/* sample.c: output row v (dst_width pixels) from w->tab, whose entries
 * rows[v].y_first..y_last are set; w->spans is overwritten. */
void epr_rm_sample_row(const plan_t *pl, const remap_work *w, int v, unsigned char *dst);

/* simd.c: samples the interior spans at the start of s[0..n) (contiguous,
 * output row dst) with the plan's SIMD kernel and returns how many; 0
 * (portable kernel, a format or source layout the kernel does not take):
 * s[0] is left to the portable sampler. Targets without SIMD kernels
 * (e.g. Cortex-M) compile it to 0: no call, no stack. */
#if EPR_RM_HAVE_X86 || EPR_RM_HAVE_NEON
int epr_rm_sample_simd(const plan_t *pl, const span *s, int n, const unsigned char *const *tab,
                       unsigned char *dst);
/* simd.c: n (1..SIMD_RUN_MAX) interior pixels at positions xs, ys
 * (unbiased 16.16 with BIAS_ROUND, as simd_run's; SIMD_GROUP entries
 * writable past n), reading source rows [lo, hi], into o with the plan's
 * kernel; returns 1, or 0 to leave them to the caller. */
int epr_rm_sample_coords_simd(const plan_t *pl, int32_t *xs, int32_t *ys, int n, int32_t lo, int32_t hi,
                              const unsigned char *const *tab, unsigned char *o);
#else
static inline int epr_rm_sample_coords_simd(const plan_t *pl, int32_t *xs, int32_t *ys, int n, int32_t lo,
                                            int32_t hi, const unsigned char *const *tab, unsigned char *o)
{
    (void)pl; (void)xs; (void)ys; (void)n; (void)lo; (void)hi; (void)tab; (void)o;
    return 0;
}
static inline int epr_rm_sample_simd(const plan_t *pl, const span *s, int n, const unsigned char *const *tab,
                                     unsigned char *dst)
{
    (void)pl; (void)s; (void)n; (void)tab; (void)dst;
    return 0;
}
#endif

/* work.c: the layout of one remap_work at *off of base (as carve), the
 * bytes a caller's scratch needs for one (alignment slack included), and a
 * remap_work in the caller's buf[bytes] (WORKSPACE if too small). */
void epr_rm_work_layout(const plan_t *pl, unsigned char *base, size_t *off, remap_work *w);
size_t epr_rm_work_bytes(const plan_t *pl);
epr_status epr_rm_work_bind(const plan_t *pl, void *buf, size_t bytes, remap_work *w);

/* homography.c */
void epr_rm_hom_columns(const plan_t *pl, int v, const double box[4], int *ulo, int *uhi);
int epr_rm_hom_span_len(const plan_t *pl, int v, int ua, int ub, double err);

/* hom_rows.c: the homography's row table in float, plan time (on the
 * stack, not in the plan). setup: the constants for plan pl (generator
 * set), the constant border's tap box and error bound err. Each function
 * returns 1 with the double path's answer (epr_rm_hom_columns,
 * epr_rm_hom_span_len, the rows of the row's spans), bit for bit, or 0
 * when its float bound cannot decide: the caller then runs that path. */
typedef struct hom_fast {
    float g[9];
    int cols, len, len_const, reads;      /* which answers it can give (len_const: N of every row) */
    float ca[4], cb1[4], cb0[4], ck[4], cm[4];
    float lx1, lx0, ly1, ly0, ex, ey, ew, d2, b, tmin;
    float ry, e0, err, sp1, sp0, es;
} hom_fast;
void epr_rm_hom_fast_setup(plan_t *pl, const double box[4], double err, hom_fast *f);
int epr_rm_hom_columns_fast(const plan_t *pl, const hom_fast *f, int v, int *ulo, int *uhi);
int epr_rm_hom_span_len_fast(const hom_fast *f, int v, int ua, int ub, int *n);
int epr_rm_hom_reads_fast(const plan_t *pl, const hom_fast *f, int v, int *yf, int *yl);
/* plan.c: (re)builds pl's row table and its figures, with the float path
 * (fast 1) or without; returns how many rows took the float path whole. */
int epr_rm_build_rows(plan_t *pl, double err, int fast);

/* span_lens.c: the lens generator's geometry (epr_remap_plan_init_lens's
 * arguments, checked) and its functions. init: W_SIGN (a ray of the output
 * at or behind the source camera), LENS_FOLD (the output reaches past the
 * lens's valid field). span_len also sets rows[v].knot. */
typedef struct epr_rm_lens_map {
    const epr_mat3 *K_new, *R, *K_src;
    const epr_lens *lens;
} epr_rm_lens_map;
epr_status epr_rm_lens_init(plan_t *pl, const epr_rm_lens_map *m);
void epr_rm_lens_columns(const plan_t *pl, int v, const double box[4], int *ulo, int *uhi);
int epr_rm_lens_span_len(plan_t *pl, int v, int ua, int ub, double err);
int epr_rm_lens_spans(const plan_t *pl, int v, int *u, span *out);
/* Plan time: the least (*mn) and greatest (*mx) source row among output row
 * v's pixels (the row span_rows gives each of its one-pixel spans) that
 * lies in [lo, hi]; *mn > *mx if none. */
void epr_rm_lens_reads(const plan_t *pl, int v, int32_t lo, int32_t hi, int32_t *mn, int32_t *mx);

/* span_lens.c: one knot interval of a lens row, columns [a, a + L): with
 * quad set, the position of pixel a + t (biased as a span's, in 2^-32 px:
 * X >> 16 is the biased 16.16) is X_t = x + t d + t (t - 1) / 2 dd per axis
 * (0 x, 1 y), the same integers whether stepped (X += d, d += dd) or in
 * closed form; quad 0: the pixels are evaluated exactly (near or beyond the
 * clamp box: epr_rm_lens_px). p1: the exact position at a + L. */
#define EPR_RM_LENS_KNOT_MAX 128   /* the largest knot spacing (pixels of a run) */
typedef struct lens_run {
    int a, L, quad;
    int64_t x[2], d[2], dd[2];
    double p1[2];
} lens_run;
/* The interval of row v holding column u (rows[v].u_lo <= u <= u_hi);
 * chain: r holds the interval before (its end is reused, same bits). */
void epr_rm_lens_run(const plan_t *pl, int v, int u, int chain, lens_run *r);
/* Pixel t of r as a one-pixel span (the generator's spans). */
void epr_rm_lens_px(const plan_t *pl, int v, const lens_run *r, int t, span *s);

static inline int32_t lens_run_at(const lens_run *r, int i, int t)
{
    int64_t t64 = t;
    return (int32_t)((r->x[i] + t64 * r->d[i] + (t64 * (t64 - 1) / 2) * r->dd[i]) >> 16);
}

/* sample_lens.c: columns rows[v].u_lo..u_hi of output row v of a lens plan
 * (non-YUV format) from tab, the quadratic stepped per pixel; spans: a
 * SPAN_CHUNK scratch. */
void epr_rm_lens_sample_row(const plan_t *pl, const unsigned char *const *tab, span *spans, int v,
                            unsigned char *dst);
#if EPR_RM_HAVE_X86
/* lens_avx2.c: the positions of run r as run_coords gives them (unbiased
 * 16.16, BIAS_ROUND included) into xs, ys, in whole groups of 8 (room for
 * them); the CPU must have AVX2. */
void epr_rm_lens_coords_avx2(const lens_run *r, int32_t *xs, int32_t *ys);
#endif
/* sample.c: spans s[0..n) (contiguous) of output row dst, any of them. */
void epr_rm_sample_spans(const plan_t *pl, span *s, int n, const unsigned char *const *tab, unsigned char *dst);

/* The generator interface (contract above): one case per generator. */
static inline void gen_columns(const plan_t *pl, int v, const double box[4], int *ulo, int *uhi)
{
    switch (pl->gen) {
    case GEN_HOMOGRAPHY: epr_rm_hom_columns(pl, v, box, ulo, uhi); return;
    case GEN_LENS: epr_rm_lens_columns(pl, v, box, ulo, uhi); return;
    default: *ulo = 1; *uhi = 0; return;   /* unknown generator: no columns */
    }
}

static inline int gen_span_len(plan_t *pl, int v, int ua, int ub, double err)
{
    switch (pl->gen) {
    case GEN_HOMOGRAPHY: return epr_rm_hom_span_len(pl, v, ua, ub, err);
    case GEN_LENS: return epr_rm_lens_span_len(pl, v, ua, ub, err);
    default: return 1;
    }
}

static inline int gen_spans(const plan_t *pl, int v, int *u, span *out)
{
    switch (pl->gen) {
    case GEN_HOMOGRAPHY:
        return pl->int_spans ? epr_rm_hom_spans_int(pl, v, u, out) : epr_rm_hom_spans_double(pl, v, u, out);
    case GEN_LENS: return epr_rm_lens_spans(pl, v, u, out);
    default: return 0;   /* no spans */
    }
}

#endif
