/* epirect — the paper's closed-form minimal rotation (section 2.3, eq. 9-11,
 * with theta's sign as stated at epr_min_rotation_solve): the smallest rotation about the
 * optical centre that sends an epipole to infinity, followed by the in-plane
 * turn that makes epipolar lines horizontal.
 */
#ifndef EPIRECT_MIN_ROTATION_H
#define EPIRECT_MIN_ROTATION_H

#include "epirect/mat3.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct epr_min_rotation_result {
    epr_vec3 axis;   /* eq. 11: (b/rho, -a/rho, 0), in the image plane */
    double theta;    /* eq. 10, homogeneous form: atan(-c/rho), |theta| < pi/2 */
    double phi;      /* in-plane turn applied after it, in (-pi/2, pi/2] */
    epr_mat3 R_min;  /* eq. 9: Rodrigues(axis, theta) */
    epr_mat3 R;      /* Rz(-phi) R_min: the whole rotation */
    epr_mat3 M;      /* K R K^-1: maps original pixels to the turned image */
    epr_vec3 e_inf;  /* M e, normalised: (+-1, 0, 0) up to rounding */
} epr_min_rotation_result;

/* For the homogeneous epipole e (pixels; e[2] == 0 means at infinity) of a
 * camera K: p = K^-1 e = (a, b, c), rho = sqrt(a^2 + b^2).
 * theta's sign is the one for which R_min p lies in the plane z = 0; e and -e
 * give the same R (axis and theta both flip). K must be upper triangular
 * (K[3] = K[6] = K[7] = 0) so the camera x axis is the pixel x axis.
 * Errors: EPR_ERR_NULL, EPR_ERR_NOT_FINITE (NaN/Inf in e or K),
 * EPR_ERR_ARG (K not upper triangular),
 * EPR_ERR_SINGULAR (singular K or e == 0),
 * EPR_ERR_EPIPOLE_AT_CENTRE when rho <= 1e-12 |p| (epipole on the principal
 * point: forward motion, no finite rotation sends it to infinity). */
epr_status epr_min_rotation_solve(const epr_vec3 *e, const epr_mat3 *K,
                                  epr_min_rotation_result *out);

#ifdef __cplusplus
}
#endif
#endif
