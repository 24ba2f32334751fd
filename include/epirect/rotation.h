/* epirect — rotations about the optical centre and the homographies they
 * induce (sections 1 and 2 of Liao, Xu, Liu, "Image reprojection and its
 * application to epipolar line rectification").
 *
 * Angles are radians. Rotation matrices map world/camera-0 directions to
 * camera directions (x_cam = R x_world). K is an upper-triangular intrinsic
 * matrix in pixels with K[8] = 1 (principal point at K[2], K[5]; pixel
 * centres at integer coordinates, (0,0) the top-left pixel).
 *
 * Every function: EPR_ERR_NULL for a NULL pointer (R in
 * epr_rotation_rectify_calibrated and Knew may be NULL), EPR_ERR_NOT_FINITE for
 * NaN/Inf inputs, EPR_ERR_SINGULAR for a singular K (relative test of
 * epr_mat3_inverse), EPR_ERR_NOT_ROTATION where an argument that must be a
 * rotation (R0, R1) is not one to 1e-6. Outputs are written only on EPR_OK.
 */
#ifndef EPIRECT_ROTATION_H
#define EPIRECT_ROTATION_H

#include "epirect/mat3.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Build K = [f 0 cx; 0 f cy; 0 0 1] (square pixels, zero skew).
 * EPR_ERR_ARG if f <= 0. */
epr_status epr_rotation_intrinsics(double f, double cx, double cy, epr_mat3 *K);

/* Eq. 7 (Rodrigues): R = I + sin(theta) [n]x + (1 - cos(theta)) [n]x^2 for the
 * axis n (normalised here; EPR_ERR_SINGULAR for a zero axis). */
epr_status epr_rotation_rodrigues(const epr_vec3 *axis, double theta, epr_mat3 *R);

/* Axis-angle of a rotation matrix: unit axis, theta in [0, pi]. Stable near
 * 0 (axis from the skew part, any unit axis returned when theta == 0: (0,0,1))
 * and near pi (axis from the symmetric part). EPR_ERR_NOT_ROTATION if R is not
 * orthonormal with det +1 to 1e-6. */
epr_status epr_rotation_axis_angle(const epr_mat3 *R, epr_vec3 *axis, double *theta);

/* M = K R K^-1: the homography a pure rotation R of a camera K induces on its
 * image (eq. 1-2). EPR_ERR_SINGULAR for a singular K. */
epr_status epr_rotation_homography(const epr_mat3 *K, const epr_mat3 *R, epr_mat3 *M);

/* Properties 1 and 4: recover (axis, theta) of the rotation behind a
 * homography M ~ K R K^-1 known up to scale. M is normalised by cbrt(det)
 * (property 2; sign of scale fixed so det > 0), R = K^-1 M K is checked to be
 * a rotation (EPR_ERR_NOT_ROTATION, tolerance 1e-6) and its axis-angle
 * returned. The axis equals K^-1 n3 normalised (n3: M's eigenvector for 1). */
epr_status epr_rotation_homography_axis_angle(const epr_mat3 *M, const epr_mat3 *K,
                                              epr_vec3 *axis, double *theta);

/* Property 3: the fractional power M(s) = K R(axis, s theta) K^-1 of a
 * rotation homography M (known up to scale). A one-parameter group:
 * M(0) = I, M(1) = M / cbrt(det M), M(s1 + s2) = M(s1) M(s2), M(-s) = M(s)^-1.
 * s must be finite. */
epr_status epr_rotation_power(const epr_mat3 *M, const epr_mat3 *K, double s, epr_mat3 *Ms);

/* Section 2.1: the homography M = K0 R0 R1^T K1^-1 that reprojects image 1
 * (camera K1, rotation R1) onto the image plane of camera 0 (K0, R0), same
 * optical centre. Pass K1 == K0 for one camera. */
epr_status epr_rotation_reproject(const epr_mat3 *K0, const epr_mat3 *R0,
                                  const epr_mat3 *K1, const epr_mat3 *R1,
                                  epr_mat3 *M);

/* Section 2.2, calibrated rectification. Cameras i = 0, 1 with intrinsics Ki,
 * rotation Ri and optical centre Ci (world coordinates). The common rotation
 * R = [r1; r2; r3] has r1 = (C1 - C0)/|C1 - C0|, r2 = k x r1 normalised,
 * r3 = r1 x r2, where k is camera 0's optical axis (third row of R0).
 * Hi = Knew R Ri^T Ki^-1 maps original pixels of image i to rectified pixels.
 * Knew may be NULL (then K0 is used). R (may be NULL) receives the common
 * rotation. EPR_ERR_DEGENERATE if C0 == C1 or the baseline is parallel to k. */
epr_status epr_rotation_rectify_calibrated(const epr_mat3 *K0, const epr_mat3 *R0, const epr_vec3 *C0,
                                           const epr_mat3 *K1, const epr_mat3 *R1, const epr_vec3 *C1,
                                           const epr_mat3 *Knew,
                                           epr_mat3 *H0, epr_mat3 *H1, epr_mat3 *R);

#ifdef __cplusplus
}
#endif
#endif
