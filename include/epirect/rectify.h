/* epirect — epipolar rectification (after sections 2.2, 2.3 and 3 of
 * Liao, Xu, Liu).
 *
 * A rectifying homography Hi maps ORIGINAL pixels of image i to RECTIFIED
 * pixels (x' ~ Hi x). After rectification a match (x0, x1) satisfies
 * y0' = y1': the rectified fundamental matrix is [1 0 0]_x =
 * [0 0 0; 0 0 -1; 0 1 0] up to scale.
 *
 * Every homography returned here has the form Hi = Ai Knew Ri Ki^-1 with Ri a
 * rotation about camera i's optical centre, Ki the (estimated or given)
 * intrinsics of camera i, Knew = [f 0 cx; 0 f cy; 0 0 1] the common
 * rectified camera and Ai = [s 0 txi; 0 s ty; 0 0 1] the framing (one scale
 * s > 0 and one vertical shift ty for both images so rows stay aligned, one
 * horizontal shift txi per image). det Hi > 0 and w > 0 over the image, so no
 * image is ever mirrored or turned upside down.
 *
 * Pixel convention: x right, y down, centre of the top-left pixel (0, 0).
 * No allocation: the only buffer that grows with the match count is the
 * caller's inlier mask (n bytes).
 *
 * Time grows linearly with the match count n and nothing else grows with
 * it: every step is a pass over the matches (each RANSAC sample scored, at
 * most ransac.max_iterations of them, fewer once the adaptive count is
 * met; each plane-test trial; each Levenberg-Marquardt iteration, at most
 * max_iterations); callers with very many matches may subsample first.
 *
 * Parameters: every function that takes `const epr_rectify_params *p`
 * accepts p == NULL for the defaults of epr_rectify_params_default.
 */
#ifndef EPIRECT_RECTIFY_H
#define EPIRECT_RECTIFY_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "epirect/mat3.h"
#include "epirect/fundamental.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Cost minimised by the refinement. */
typedef enum epr_rectify_cost {
    /* First-order geometric (Sampson) error of the matches under the
     * rectified epipolar constraint F = H1^T [1 0 0]_x H0 (the default). */
    EPR_RECTIFY_COST_SAMPSON = 0,
    /* Isgro-Trucco: the vertical disparity y0' - y1' of the matches, in
     * rectified pixels (the criterion the paper uses). */
    EPR_RECTIFY_COST_VERTICAL = 1
} epr_rectify_cost;

/* Starting point of the refinement. */
typedef enum epr_rectify_start {
    EPR_RECTIFY_START_CLOSED_FORM = 0, /* eq. 9-11 minimal rotations + turn + row alignment */
    EPR_RECTIFY_START_ZERO = 1         /* R0 = R1 = I (the quasi-Euclidean zero start; for comparison) */
} epr_rectify_start;

/* Extra freedom of the camera model, beyond the five rotation angles and
 * one common focal length (bit flags). */
#define EPR_RECTIFY_FREE_FOCAL1 1u  /* a second focal length for the right camera */
#define EPR_RECTIFY_FREE_CY1    2u  /* a vertical principal-point offset of the right camera */

/* Default margin for EPR_ERR_EPIPOLE_IN_IMAGE, see epr_rectify_params. */
#define EPR_RECTIFY_DEFAULT_EPIPOLE_MARGIN 0.25

typedef struct epr_rectify_params {
    epr_fundamental_ransac_params ransac;  /* robust F (threshold, seed, ...); see fundamental.h */
    int ransac_runs;           /* RANSAC runs with seeds seed, seed+1, ...; the one with the
                                  most inliers is kept (default 3, range 1..64). With 2 or
                                  more, the run with seed is kept without further full
                                  runs when the sample stage of seed+1
                                  (epr_fundamental_ransac_consensus) finds no more inliers */
    /* Intrinsics model. If have_K, K0/K1 are the cameras'
     * calibrated intrinsics and are kept fixed (rotations only). Otherwise
     * Ki = [f 0 cx; 0 f cy; 0 0 1] with the principal point at the image
     * centre ((w-1)/2, (h-1)/2) and f estimated. The refinement is
     * started from f = F0 x {1, 0.6, 1.7, 0.3, 3} with F0 = `focal`
     * (0: max(w,h)), and the lowest cost is kept; the starts are refined in
     * order of their starting cost, and when the first two reach the same
     * minimum (cost and intrinsics), the others are skipped. */
    bool have_K;
    epr_mat3 K0, K1;
    double focal;              /* px, >= 0 */
    unsigned free_flags;       /* EPR_RECTIFY_FREE_*; ignored when have_K. Default
                                  EPR_RECTIFY_FREE_FOCAL1 */
    epr_rectify_cost cost;
    epr_rectify_start start;
    int max_iterations;        /* LM iteration cap per run (default 300). A run has
                                  converged when an iteration lowers the cost by a
                                  relative 1e-10 or less, or no step lowers it, or
                                  (a flat valley, e.g. focal lengths the matches
                                  barely fix) the last 20 iterations together
                                  lowered it by less than 0.1 cost / (matches -
                                  parameters) */
    /* Matches are re-classified with the refined model (up to 3 rounds of
     * re-classifying and refining again): inliers are those whose Sampson
     * distance is below refit_threshold px (<= 0: keep the RANSAC
     * inliers). Default 1.5 * ransac.threshold. */
    double refit_threshold;
    /* Gauge: the common rotation of both cameras about the baseline is
     * free. true (default): choose it to minimise the worse image's
     * Mallon-Whelan orthogonality error. false: leave camera 0 without
     * rotation about the baseline (the paper). */
    bool balance_gauge;
    /* true (default): after the rotation, a horizontal shear per image
     * (Knew gets a skew term; rectified rows, hence the rectification
     * error, are untouched) that makes the images of the midlines
     * perpendicular (Loop-Zhang), which rotation-only rectification cannot
     * always do: with independently turned cameras the keystone is set by
     * the geometry. false: Hi = Ai Knew Ri Ki^-1 with a skew-free Knew (the
     * paper's form). */
    bool shear;
    /* Output framing: out_width x out_height (0: the input size). If full,
     * the output size is chosen instead to contain both whole images at the
     * same scale. */
    int out_width, out_height;
    bool full;
    /* EPR_ERR_EPIPOLE_IN_IMAGE when, for either image, the epipole e lies
     * inside the image or so near it that the rectifying rotation would
     * send a corner close to infinity: with d the distance from the image
     * centre to e and r the largest extent of the image (centre to a
     * corner) along the direction towards e, the pair is refused when
     * 1 - r/d < epipole_margin (r/d is the fraction of the way to the
     * horizon line w = 0 that the farthest corner reaches). Default 0.25,
     * i.e. the epipole must be at least 4/3 of the half-extent away; the
     * linear scale across the image then varies by at most ~16x. */
    double epipole_margin;
} epr_rectify_params;

/* Quality figures of a pair of rectifying homographies (see
 * epr_rectify_quality_info). */
typedef struct epr_rectify_quality {
    double rms, max;           /* vertical disparity |y0' - y1'| of the matches, rectified px */
    double orthogonality_deg[2]; /* Mallon-Whelan: |90 - angle| between the images of the lines
                                    joining opposite edge midpoints, degrees (ideal 0) */
    double aspect[2];          /* ratio of the rectified diagonals, >= 1 (ideal 1) */
} epr_rectify_quality;

typedef struct epr_rectify_result {
    epr_mat3 H0, H1;           /* original -> rectified pixels, framed for width x height */
    int width, height;         /* output size */
    epr_mat3 F;                /* F = H1^T [1 0 0]_x H0, unit Frobenius norm (the refined model) */
    epr_mat3 F_ransac;         /* the robust 8-point F it started from (uncalibrated path) */
    epr_mat3 K0, K1;           /* intrinsics used (estimated unless given) */
    epr_mat3 R0, R1;           /* rotations: Hi ~ Ai Knew Ri Ki^-1 */
    epr_mat3 Knew;             /* common rectified camera before framing */
    double focal, focal1;      /* estimated focal lengths (px) of camera 0 and 1 */
    size_t matches, inliers;   /* matches given, inliers used */
    int iterations;            /* LM iterations of the run kept */
    int ransac_iterations;
    double cost_rms;           /* RMS of the final residuals (px) */
    epr_rectify_quality quality; /* on the inliers */
} epr_rectify_result;

/* Fill p with the defaults documented above (ransac defaults, Sampson cost,
 * closed-form start, second focal free, 300 iterations, 3 RANSAC runs,
 * refit at 1.5 x the RANSAC threshold, balanced gauge, shear, input-size
 * output, margin 0.25). */
epr_status epr_rectify_params_default(epr_rectify_params *p);

/* Uncalibrated rectification from n matches of two width x height images:
 * robust F (epr_fundamental_ransac) -> epipoles -> eq. 9-11 minimal rotation
 * of each image + in-plane turn (each within +-90 degrees; if the two x axes
 * then point opposite ways along the baseline, the camera with the larger
 * turn is turned by a further 180 degrees) -> rotation of the right camera
 * about the baseline that aligns rows -> Levenberg-Marquardt on the inliers keeping
 * Hi = Knew Ri Ki^-1 -> re-classification (refit_threshold) -> gauge ->
 * framing. p may be NULL (defaults). inlier_mask[n] (caller buffer, not
 * NULL) receives 1 for the inliers used.
 * Returns EPR_OK, or EPR_WARN_NOT_CONVERGED when the refinement did not
 * converge within max_iterations (the result then holds the best iterate,
 * whose cost is never above the closed-form start's; if that one cannot be
 * framed, the closed-form start itself). Errors:
 * EPR_ERR_NULL, EPR_ERR_NOT_FINITE, EPR_ERR_SIZE (width/height < 2 or
 * > 1e6), EPR_ERR_ARG (bad params), EPR_ERR_TOO_FEW_MATCHES (n < 8),
 * EPR_ERR_TOO_FEW_INLIERS, EPR_ERR_DEGENERATE, EPR_ERR_RANK (the
 * fundamental matrix has rank < 2, see epr_fundamental_epipoles),
 * EPR_ERR_PLANAR (any of the RANSAC runs: see epr_fundamental_ransac),
 * EPR_ERR_EPIPOLE_IN_IMAGE (see epipole_margin), EPR_ERR_EPIPOLE_AT_CENTRE,
 * EPR_ERR_W_SIGN (a rectified image would contain its horizon),
 * EPR_ERR_NO_CONVERGENCE (no usable result: the RMS error of the inliers
 * in rectified pixels, quality.rms, is above 3 x ransac.threshold px,
 * whatever max_iterations is, so a capped refinement is never returned
 * with its inliers off their rows; or, with max_iterations >= 20, the
 * refined cameras leave the inliers with an RMS residual (cost_rms) above
 * the same bound: two cameras turning about their centres do not explain
 * the matches, and a pair so distorted is refused rather than returned),
 * EPR_ERR_IMPLAUSIBLE (have_K with
 * intrinsics implausible for the image size: a focal length outside
 * [1/16, 1000] x max(width, height), fy / fx outside [1/4, 4], |skew| > fx,
 * or the principal point more than one image size outside the image; or
 * an H0 or H1 that epr_mat3_inverse calls singular). On error *out is not
 * a result. */
epr_status epr_rectify_uncalibrated(const epr_match *m, size_t n, int width, int height,
                                    const epr_rectify_params *p,
                                    unsigned char *inlier_mask,
                                    epr_rectify_result *out);

/* Same, from a fundamental matrix the caller already has: inlier_mask[n]
 * selects the matches to refine on (non-zero entries), and receives the
 * re-classified inliers (1/0) when refit_threshold > 0. inlier_mask may be
 * NULL: the refinement starts from all matches, re-classifies them the
 * same way, and out->inliers and out->quality count the final inliers (not
 * stored anywhere else). p may be NULL (defaults); p->ransac is ignored but
 * for ransac.threshold, the unit of the EPR_ERR_NO_CONVERGENCE test. Errors as
 * epr_rectify_uncalibrated; in particular EPR_ERR_RANK for an F of rank
 * < 2 (e.g. rank 1), EPR_ERR_TOO_FEW_INLIERS when fewer than 8 matches
 * (or than the model's parameters + 2) are selected. */
epr_status epr_rectify_from_fundamental(const epr_mat3 *F, const epr_match *m, size_t n,
                                        int width, int height,
                                        const epr_rectify_params *p,
                                        unsigned char *inlier_mask,
                                        epr_rectify_result *out);

/* Calibrated rectification (section 2.2): cameras i = 0, 1 with intrinsics
 * Ki, rotation Ri (x_cam = Ri (X - Ci)) and optical centre Ci; both images
 * width x height. minimal false: the common orientation of section 2.2
 * (epr_rotation_rectify_calibrated: r1 along the baseline, r2 = k x r1 with k camera
 * 0's optical axis). minimal true: the minimal-rotation variant (section
 * 2.3 applied to the pair): a common orientation Rc rectifies iff its x
 * axis is +-(C1 - C0), which leaves the angle about the baseline and the
 * sign free; of these, the one that minimises the larger of the two turns,
 * max_i angle(Rc Ri^T), is taken (closed form). So the worse camera never
 * turns more than without minimal (that orientation is in the family).
 * out->R0/R1 are the turns Rc Ri^T. Knew = K0 (before framing).
 * p supplies only the framing fields (out_width, out_height, full) and the
 * epipole margin; p may be NULL (defaults). out->F is the rectified
 * pair's F, out->matches/inliers are 0 and quality.rms/max are 0.
 * Errors (checked in this order, on both paths): EPR_ERR_NULL,
 * EPR_ERR_NOT_FINITE (NaN/Inf input, or C1 - C0 overflows), EPR_ERR_SIZE,
 * EPR_ERR_ARG (epipole_margin outside [0, 1); a K that is not upper
 * triangular, K[3] = K[6] = K[7] = 0, or that has a non-positive diagonal),
 * EPR_ERR_SINGULAR (singular K, e.g. K = 0: relative test of
 * epr_mat3_inverse), EPR_ERR_IMPLAUSIBLE (a K implausible for the image
 * size, as for epr_rectify_uncalibrated), EPR_ERR_NOT_ROTATION (R0 or R1 not a rotation to
 * 1e-6), EPR_ERR_DEGENERATE (|C1 - C0| <= 1e-12 max(|C0|, |C1|), or, for
 * minimal false, the baseline along camera 0's optical axis),
 * EPR_ERR_EPIPOLE_IN_IMAGE, and the errors of epr_rectify_frame
 * (EPR_ERR_W_SIGN, EPR_ERR_DEGENERATE). */
epr_status epr_rectify_calibrated_pair(const epr_mat3 *K0, const epr_mat3 *R0, const epr_vec3 *C0,
                                       const epr_mat3 *K1, const epr_mat3 *R1, const epr_vec3 *C1,
                                       int width, int height, bool minimal,
                                       const epr_rectify_params *p,
                                       epr_rectify_result *out);

/* Framing of a rectified pair G0, G1 (rows already aligned: a match has
 * equal rectified y) of two in_w x in_h images: Hi = Ai Gi with Ai =
 * [s 0 txi; 0 s ty; 0 0 1]. s makes the mean local linear scale at the two
 * image centres 1 (the resolution at the centre is kept); ty centres the
 * union of the two images' rectified row spans, txi centres image i's
 * rectified column span. full false: output out_w x out_h (0: in_w x
 * in_h). full true: *res_w x *res_h is the smallest size containing both
 * whole rectified images at scale s (capped at 8x the input in each
 * direction, then s is reduced to fit). res_w/res_h may be NULL unless
 * full. Errors: EPR_ERR_NULL, EPR_ERR_NOT_FINITE, EPR_ERR_SIZE, EPR_ERR_W_SIGN
 * (a corner of an input image is sent to or behind infinity, or Gi
 * mirrors the image: det Gi <= 0 once w > 0 at the centre),
 * EPR_ERR_DEGENERATE (the local linear scale of G0 or G1 at the image
 * centre is 0 or not finite). */
epr_status epr_rectify_frame(const epr_mat3 *G0, const epr_mat3 *G1, int in_w, int in_h,
                             int out_w, int out_h, bool full,
                             epr_mat3 *H0, epr_mat3 *H1, int *res_w, int *res_h);

/* Mallon-Whelan distortion of a homography H over a width x height image:
 * the lines joining opposite edge midpoints, (W/2, 0)-(W/2, Hh) and
 * (0, Hh/2)-(W, Hh/2) with W = width-1, Hh = height-1, are mapped and
 * *orthogonality_deg = |90 - their angle| (degrees); *aspect = ratio of the
 * mapped diagonals, >= 1. H is known up to scale (its sign is fixed so that
 * w > 0 at the image centre). Errors: EPR_ERR_NULL, EPR_ERR_NOT_FINITE,
 * EPR_ERR_SIZE, EPR_ERR_W_SIGN (a sample point with w <= 0, or mapped
 * beyond the double range, i.e. sent to infinity: a tiny w as in
 * diag(1, 1, 1e-320), or huge entries as in diag(1e308, 1e308, 1)),
 * EPR_ERR_DEGENERATE (a midline or a diagonal is mapped to a single point,
 * e.g. by a rank-1 H, or the diagonal ratio exceeds the double range). The
 * figures are computed on scaled differences, so mapped points anywhere in
 * the double range give finite results. */
epr_status epr_rectify_distortion(const epr_mat3 *H, int width, int height,
                                  double *orthogonality_deg, double *aspect);

/* Rectification error of the matches with mask[i] != 0 (mask may be NULL:
 * all): *rms and *max of the vertical disparity y0' - y1' (rectified px)
 * with y0' from H0 (x0, y0) and y1' from H1 (x1, y1). *count (may be NULL)
 * receives the number of matches used. w may have either sign (H is known
 * up to scale). The RMS is accumulated without overflow (finite whenever
 * every disparity is). Errors: EPR_ERR_NULL, EPR_ERR_NOT_FINITE (NaN/Inf
 * input, or a disparity y0' - y1' beyond the double range),
 * EPR_ERR_TOO_FEW_MATCHES (no match selected), EPR_ERR_W_SIGN (a match sent
 * to infinity: w == 0, or y' overflows as for H[8] = 1e-320). */
epr_status epr_rectify_error(const epr_mat3 *H0, const epr_mat3 *H1,
                             const epr_match *m, size_t n, const unsigned char *mask,
                             double *rms, double *max, size_t *count);

/* All quality figures at once: error on the masked matches (m may be NULL
 * with n == 0: rms = max = 0) and the distortion of both homographies. */
epr_status epr_rectify_quality_info(const epr_mat3 *H0, const epr_mat3 *H1, int width, int height,
                                    const epr_match *m, size_t n, const unsigned char *mask,
                                    epr_rectify_quality *q);

#ifdef __cplusplus
}
#endif
#endif
