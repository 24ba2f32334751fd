/* epirect — fundamental matrix estimation.
 *
 * Convention: x1^T F x0 = 0 with x0 in the left (first) image and x1 in the
 * right; epipoles F e0 = 0 (left), F^T e1 = 0 (right). Pixel coordinates,
 * centre of the top-left pixel at (0, 0). No allocation: every estimator
 * accumulates what it needs, so memory does not grow with the match count.
 */
#ifndef EPIRECT_FUNDAMENTAL_H
#define EPIRECT_FUNDAMENTAL_H

#include <stddef.h>
#include <stdint.h>
#include "epirect/mat3.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct epr_match { double x0, y0, x1, y1; } epr_match;

/* Normalised 8-point (Hartley) on all n >= 8 matches; rank 2 enforced; F
 * scaled to unit Frobenius norm. Errors: EPR_ERR_TOO_FEW_MATCHES (n < 8),
 * EPR_ERR_NOT_FINITE, EPR_ERR_DEGENERATE (coincident/collinear points or a
 * null space of dimension > 1). */
epr_status epr_fundamental_8point(const epr_match *m, size_t n, epr_mat3 *F);

/* Same, on the subset with mask[i] != 0 (mask may be NULL: all). */
epr_status epr_fundamental_8point_masked(const epr_match *m, size_t n,
                                         const unsigned char *mask, epr_mat3 *F);

/* 7-point minimal solver on exactly 7 matches: up to three real solutions
 * of det(a F1 + (1 - a) F2) = 0 in F[0..*count-1] (unit Frobenius norm).
 * EPR_ERR_DEGENERATE when the 7 points do not determine a 2-D pencil. */
epr_status epr_fundamental_7point(const epr_match m[7], epr_mat3 F[3], int *count);

/* Sampson distance in pixels (square root of the first-order geometric
 * error) of one match under F. */
epr_status epr_sampson_distance(const epr_mat3 *F, const epr_match *m, double *d);

typedef struct epr_ransac_params {
    double threshold;      /* inlier Sampson distance, px (default 1.0) */
    double confidence;     /* for the adaptive iteration count (default 0.999) */
    uint32_t seed;         /* PRNG seed: same seed, same result (default 1) */
    int max_iterations;    /* hard cap (default 5000) */
    int refine;            /* non-zero: non-linear Sampson refinement on the inliers */
} epr_ransac_params;

/* Fill p with the defaults above. */
epr_status epr_ransac_params_default(epr_ransac_params *p);

typedef struct epr_fundamental_result {
    epr_mat3 F;            /* unit Frobenius norm, rank 2 */
    size_t inliers;        /* number of inliers (mask entries set) */
    int iterations;        /* RANSAC samples drawn */
} epr_fundamental_result;

/* Robust F: MSAC on 7-point samples scored by the Sampson distance, adaptive
 * iteration count, local optimisation, dominant-plane (DEGENSAC) check and a
 * final 8-point re-fit on all inliers (then optional refinement).
 * inlier_mask[n] (caller buffer) receives 1 for inliers, 0 otherwise.
 * Errors: as 8-point, plus EPR_ERR_TOO_FEW_INLIERS (< 8 inliers). */
epr_status epr_fundamental_ransac(const epr_match *m, size_t n,
                                  const epr_ransac_params *p,
                                  unsigned char *inlier_mask,
                                  epr_fundamental_result *out);

/* Epipoles of a rank-2 F: e0 (F e0 = 0, left) and e1 (F^T e1 = 0, right),
 * unit-norm homogeneous vectors with the last component >= 0. *_at_inf
 * (may be NULL) set to 1 when |e[2]| <= 1e-12 (at infinity).
 * EPR_ERR_RANK when F has rank < 2 (two smallest singular values both
 * <= 1e-10 of the largest). */
epr_status epr_fundamental_epipoles(const epr_mat3 *F, epr_vec3 *e0, epr_vec3 *e1,
                                    int *e0_at_inf, int *e1_at_inf);

#ifdef __cplusplus
}
#endif
#endif
