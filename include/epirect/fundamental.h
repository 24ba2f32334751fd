/* epirect — fundamental matrix estimation.
 *
 * Convention: x1^T F x0 = 0 with x0 in the left (first) image and x1 in the
 * right; epipoles F e0 = 0 (left), F^T e1 = 0 (right). Pixel coordinates,
 * centre of the top-left pixel at (0, 0). No allocation: every estimator
 * accumulates what it needs, so memory does not grow with the match count.
 */
#ifndef EPIRECT_FUNDAMENTAL_H
#define EPIRECT_FUNDAMENTAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "epirect/mat3.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct epr_match { double x0, y0, x1, y1; } epr_match;

/* Normalised 8-point (Hartley) on all n >= 8 matches; rank 2 enforced; F
 * scaled to unit Frobenius norm. Errors: EPR_ERR_TOO_FEW_MATCHES (n < 8),
 * EPR_ERR_NOT_FINITE, EPR_ERR_DEGENERATE (coincident/collinear points, a
 * null space of dimension > 1, or a fit of rank 1: sigma_2 <= 1e-10
 * sigma_1 of the F of the normalised points, a test free of the pixels'
 * origin and scale, or no epipoles by epr_fundamental_epipoles, e.g.
 * matches at a few distinct points). An F returned OK always has
 * epipoles. */
epr_status epr_fundamental_8point(const epr_match *m, size_t n, epr_mat3 *F);

/* Same, on the subset with mask[i] != 0 (mask may be NULL: all). */
epr_status epr_fundamental_8point_masked(const epr_match *m, size_t n,
                                         const unsigned char *mask, epr_mat3 *F);

/* 7-point minimal solver on exactly 7 matches: up to three real solutions
 * of det(a F1 + (1 - a) F2) = 0 in F[0..*count-1] (unit Frobenius norm).
 * EPR_ERR_DEGENERATE when the 7 points do not determine a 2-D pencil. */
epr_status epr_fundamental_7point(const epr_match m[7], epr_mat3 F[3], int *count);

/* Sampson distance in pixels (square root of the first-order geometric
 * error) of one match under F (any nonzero scale). Computed scale-safely:
 * any finite coordinates give a finite distance (e.g. 1e200 px), unless the
 * distance itself exceeds DBL_MAX: EPR_ERR_NOT_FINITE then (*d untouched).
 * A match whose Sampson denominator vanishes (both points on the epipoles)
 * gets 0 if it satisfies the constraint exactly, else +Inf (EPR_OK).
 * Errors: EPR_ERR_NULL, EPR_ERR_NOT_FINITE (NaN/Inf in F or m, or the
 * overflow above), EPR_ERR_RANK (F = 0). */
epr_status epr_fundamental_sampson_distance(const epr_mat3 *F, const epr_match *m, double *d);

typedef struct epr_fundamental_ransac_params {
    double threshold;      /* inlier Sampson distance, px (default 1.0) */
    double confidence;     /* for the adaptive iteration count (default 0.999) */
    uint32_t seed;         /* PRNG seed: same seed, same result (default 1) */
    int max_iterations;    /* hard cap (default 5000) */
    bool refine;           /* Sampson LM refinement on the inliers (default true) */
} epr_fundamental_ransac_params;

/* Fill p with the defaults above. */
epr_status epr_fundamental_ransac_params_default(epr_fundamental_ransac_params *p);

typedef struct epr_fundamental_result {
    epr_mat3 F;            /* unit Frobenius norm, rank 2 */
    size_t inliers;        /* number of inliers (mask entries set) */
    int iterations;        /* RANSAC samples drawn */
} epr_fundamental_result;

/* Robust F: MSAC on 7-point samples scored by the Sampson distance,
 * adaptive iteration count, local optimisation, dominant-plane (DEGENSAC)
 * check and a final 8-point re-fit on all inliers (then optional
 * refinement). p may be NULL: the defaults of epr_fundamental_ransac_params_default.
 * inlier_mask[n] (caller buffer) receives 1 for inliers, 0 otherwise.
 * Errors: as 8-point, plus EPR_ERR_TOO_FEW_INLIERS (< 8 inliers), EPR_ERR_ARG
 * (bad parameters), EPR_ERR_PLANAR (the final model's inliers do not
 * determine it: fewer than 8, or than 5%, of them lie more than 3
 * thresholds off the homography of their dominant plane; or the off-plane
 * ones are echoes of a repeated pattern on that plane: carried back
 * through its homography, more than 20% beyond chance land within 3 px of
 * another inlier's left point, e.g. a chessboard matched one square
 * off; chance is the larger hit rate of two controls, fixed offsets around
 * the carried-back point and points between it and the match's own left
 * point); EPR_ERR_DEGENERATE also when the best model is of rank 1 as
 * in the 8-point (e.g. matches at a few distinct points). The plane
 * test costs O(n) per plane trial (60 trials) plus O(n) per
 * probed off-plane inlier (at most 128). On any error *out is untouched and inlier_mask (when
 * out and m are not NULL) is all zero. Every other function here also
 * leaves its outputs untouched on error (7-point: *count = 0; refine:
 * *iterations = 0). */
epr_status epr_fundamental_ransac(const epr_match *m, size_t n,
                                  const epr_fundamental_ransac_params *p,
                                  unsigned char *inlier_mask,
                                  epr_fundamental_result *out);

/* Epipoles of a rank-2 F: e0 (F e0 = 0, left) and e1 (F^T e1 = 0, right),
 * unit-norm homogeneous vectors with the last component > 0, or, at
 * infinity, the largest component > 0 (the last may then be slightly
 * negative). *_at_inf (may be NULL) set to true when |e[2]| <= 1e-12 (at
 * infinity), else false.
 * EPR_ERR_RANK when F has rank < 2: sigma_2 <= 1e-10 sigma_1 both for F
 * and for F with its rows and columns scaled by powers of two to a
 * largest entry near 1 (equilibrated). The second test makes it free of
 * the pixels' origin and scale (the pixel F of points far from the
 * origin, or of a large image, can have a tiny sigma_2 / sigma_1 and yet
 * well-defined epipoles), and keeps an F of rank 1 of rank 1. Every F
 * that epr_fundamental_8point or epr_fundamental_ransac returns OK
 * passes. */
epr_status epr_fundamental_epipoles(const epr_mat3 *F, epr_vec3 *e0, epr_vec3 *e1,
                                    bool *e0_at_inf, bool *e1_at_inf);


/* Linear solver behind the 8-point: a streaming Givens QR of the n x 9
 * system into a 9x9 triangle followed by a Jacobi SVD of the triangle
 * (EPR_FUNDAMENTAL_8POINT_QR, the default and the more accurate), or the 9x9 normal matrix
 * A^T A and its symmetric eigen-decomposition (EPR_FUNDAMENTAL_8POINT_NORMAL: squares the
 * condition number). Both need O(1) memory in n. */
typedef enum epr_fundamental_8point_solver {
    EPR_FUNDAMENTAL_8POINT_QR = 0,
    EPR_FUNDAMENTAL_8POINT_NORMAL = 1
} epr_fundamental_8point_solver;

/* epr_fundamental_8point_masked with an explicit solver. Errors as there,
 * plus EPR_ERR_ARG for an unknown solver. */
epr_status epr_fundamental_8point_with_solver(const epr_match *m, size_t n,
                                              const unsigned char *mask,
                                              epr_fundamental_8point_solver solver, epr_mat3 *F);

/* Root-mean-square Sampson distance (px) of the matches with mask[i] != 0
 * (mask may be NULL: all) under F. EPR_ERR_SIZE when no match is selected,
 * EPR_ERR_NOT_FINITE for NaN/Inf in F or in a selected match, or a selected
 * match whose distance exceeds DBL_MAX (see epr_fundamental_sampson_distance; the sum of
 * squares is accumulated scaled, so the RMS is finite whenever every
 * distance is), EPR_ERR_RANK for F = 0. A match whose Sampson denominator
 * vanishes (both points on the epipoles) counts 0 if it satisfies the
 * constraint exactly, else +Inf (the RMS is then +Inf, EPR_OK). */
epr_status epr_fundamental_sampson_rms(const epr_mat3 *F, const epr_match *m, size_t n,
                                       const unsigned char *mask, double *rms);

/* Non-linear refinement of a fundamental matrix: Levenberg-Marquardt on the
 * sum of squared Sampson distances (px) of the matches with mask[i] != 0
 * (mask may be NULL: all), F kept exactly rank 2 by the parametrisation
 * F = U diag(1, s, 0) V^T (U, V rotations, updated multiplicatively).
 * F is read (start, any scale, rank is forced to 2 first) and overwritten
 * (unit Frobenius norm). The cost never increases: when the start is
 * rank 2 to rounding (sigma_3 <= 1e-12 sigma_1) and the LM result's RMS
 * Sampson distance (epr_fundamental_sampson_rms) is above the start's, the
 * start is returned (0 steps). *iterations (may be NULL) receives the LM
 * steps taken. Returns EPR_OK, EPR_WARN_NOT_CONVERGED when
 * the step cap (max_iterations, 0 -> 50) was reached (F is still the best
 * found), EPR_ERR_ARG for max_iterations < 0, EPR_ERR_TOO_FEW_MATCHES for
 * fewer than 8 selected matches, EPR_ERR_RANK for F = 0, and the input
 * errors of epr_fundamental_8point. On every error F is untouched and
 * *iterations (when not NULL) is 0. */
epr_status epr_fundamental_refine(const epr_match *m, size_t n,
                                  const unsigned char *mask, int max_iterations,
                                  epr_mat3 *F, int *iterations);

/* The sample stage of epr_fundamental_ransac alone (same parameters, same
 * samples for the same seed; no final fit, no plane test): *inliers
 * receives the number of matches within the threshold of its best locally
 * optimised model (0 when no sample gave a model), *iterations (may be
 * NULL) the samples drawn. A cheap second opinion on a consensus: about
 * two thirds of the cost of epr_fundamental_ransac. Errors: those of
 * epr_fundamental_ransac's input checks (NULL, parameters, matches); on
 * error the outputs are untouched. */
epr_status epr_fundamental_ransac_consensus(const epr_match *m, size_t n,
                                            const epr_fundamental_ransac_params *p,
                                            size_t *inliers, int *iterations);

/* Memory: every function above uses a fixed amount of stack (a few KiB),
 * whatever n is; the robust estimator needs no workspace besides the
 * optional inlier mask (it re-derives inlier sets from F on the fly, and
 * uses the mask, when given, as scratch during the call: results are the
 * same with and without it). */

#ifdef __cplusplus
}
#endif
#endif
