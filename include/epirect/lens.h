/* epirect — lens distortion models (OpenCV's conventions, so that its
 * calibration files mean the same here).
 *
 * Normalised coordinates: (x, y, 1) = K^-1 (u, v, 1) for an ideal
 * (pinhole) pixel (u, v), K = [fx s cx; 0 fy cy; 0 0 1]: y = (v - cy) / fy,
 * x = (u - cx - s y) / fx (s = 0 in OpenCV's calibrations); r^2 = x^2 + y^2.
 *
 *  EPR_LENS_NONE      x_d = x.
 *  EPR_LENS_BROWN     Brown-Conrady "plumb bob", OpenCV order k1 k2 p1 p2 k3.
 *  EPR_LENS_RATIONAL  OpenCV's 8: k1 k2 p1 p2 k3 k4 k5 k6.
 *      s   = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)
 *      x_d = x s + 2 p1 x y + p2 (r^2 + 2 x^2)
 *      y_d = y s + p1 (r^2 + 2 y^2) + 2 p2 x y
 *  EPR_LENS_FISHEYE   equidistant Kannala-Brandt as cv::fisheye, k1..k4:
 *      theta = atan r, theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
 *      (x_d, y_d) = (theta_d / r) (x, y)   ((x_d, y_d) = (x, y) at r = 0).
 *  A distorted pixel is K (x_d, y_d, 1).
 *
 * Valid field. A radial polynomial folds back far from the centre (barrel
 * distortion: r_d(r) = r s(r) reaches a maximum and falls), where one
 * distorted point has two ideal pre-images. epr_lens_init finds r_valid,
 * the ideal radius up to which the map is proven to be a local
 * diffeomorphism, searched over r <= EPR_LENS_R_MAX (89.94 degrees off
 * axis): Brown/rational: min(s, d r_d / d r) > 12 (|p1| + |p2|) r (the
 * radial Jacobian's singular values exceed a bound on the tangential
 * Jacobian's norm) and the rational denominator > 0; fisheye:
 * d theta_d / d theta > 0. rd_valid is the distorted radius of the radial
 * part there (for the fisheye: theta_d). Points beyond are refused
 * (EPR_ERR_LENS_FOLD from distort, EPR_ERR_NO_CONVERGENCE from undistort).
 *
 * Arithmetic: double only, +, -, *, /, sqrt and the library's own atan/tan
 * (no libm transcendental), compiled without FMA contraction: every result
 * is bit-identical on every IEEE-754 target (host, Cortex-M4).
 *
 * Every function validates its inputs: EPR_ERR_NULL for a NULL pointer,
 * EPR_ERR_NOT_FINITE for NaN/Inf, EPR_ERR_ARG for an epr_lens whose model
 * is unknown or whose r_valid/rd_valid are not those of a lens built by
 * epr_lens_init (not positive), EPR_ERR_ARG for a K that is not upper
 * triangular with K[8] = 1 and K[0], K[4] > 0. Outputs are written only on
 * EPR_OK. Outputs may alias inputs.
 */
#ifndef EPIRECT_LENS_H
#define EPIRECT_LENS_H

#include "epirect/mat3.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum epr_lens_model {
    EPR_LENS_NONE = 0,
    EPR_LENS_BROWN = 1,     /* k1 k2 p1 p2 k3 */
    EPR_LENS_RATIONAL = 2,  /* k1 k2 p1 p2 k3 k4 k5 k6 */
    EPR_LENS_FISHEYE = 3    /* k1 k2 k3 k4 (equidistant) */
} epr_lens_model;

/* Ideal normalised radius up to which the fold is searched (tan 89.94 deg). */
#define EPR_LENS_R_MAX 1000.0
/* Undistortion stops when |distort(x) - x_d| (max norm, normalised units)
 * <= EPR_LENS_UNDISTORT_TOL * max(1, |x_d|); at most
 * EPR_LENS_UNDISTORT_MAX_ITER Newton steps (after a bracketed radial start). */
#define EPR_LENS_UNDISTORT_TOL 1e-12
#define EPR_LENS_UNDISTORT_MAX_ITER 20

/* A lens: a value (no pointers), filled by epr_lens_init and read-only
 * afterwards. */
typedef struct epr_lens {
    epr_lens_model model;
    double k[8];       /* coefficients in the model's order above; unused ones 0 */
    double r_valid;    /* ideal normalised radius of the valid field, (0, EPR_LENS_R_MAX] */
    double rd_valid;   /* its distorted radius (fisheye: theta_d) */
} epr_lens;

/* Build a lens from n coefficients in OpenCV's order: NONE n = 0 (coeffs may
 * be NULL); BROWN n = 4 (k3 = 0) or 5; RATIONAL n = 8; FISHEYE n = 4.
 * Finds the valid field (see above). Errors: EPR_ERR_NULL (lens, or coeffs
 * with n > 0), EPR_ERR_ARG (unknown model), EPR_ERR_SIZE (n not allowed for
 * the model), EPR_ERR_NOT_FINITE. */
epr_status epr_lens_init(epr_lens_model model, const double *coeffs, int n, epr_lens *lens);

/* Ideal -> distorted normalised point. EPR_ERR_LENS_FOLD if r > r_valid
 * (outside the valid field, where the model folds back or is not checked). */
epr_status epr_lens_distort(const epr_lens *lens, double x, double y, double *xd, double *yd);

/* Distorted -> ideal normalised point: the pre-image with r <= r_valid,
 * found by a bracketed (safeguarded Newton) solve of the radial part, then,
 * with tangential terms, Newton on the full model, to the tolerance above.
 * *iterations (may be NULL) receives the iterations of both stages. Errors:
 * EPR_ERR_NO_CONVERGENCE when the point has no pre-image in the valid field
 * (|x_d| > rd_valid for a radial model) or Newton does not reach the
 * tolerance within EPR_LENS_UNDISTORT_MAX_ITER steps inside it. */
epr_status epr_lens_undistort(const epr_lens *lens, double xd, double yd, double *x, double *y,
                              int *iterations);

/* Ideal pixel (u, v) of camera K -> distorted pixel (ud, vd) of the same K. */
epr_status epr_lens_distort_pixel(const epr_lens *lens, const epr_mat3 *K, double u, double v,
                                  double *ud, double *vd);

/* Distorted pixel -> ideal pixel of the same K (as cv::undistortPoints with
 * P = K). Errors of epr_lens_undistort. */
epr_status epr_lens_undistort_pixel(const epr_lens *lens, const epr_mat3 *K, double ud, double vd,
                                    double *u, double *v);

/* Project a ray (camera coordinates, z > 0) through the lens: distorted
 * pixel K distort(X/Z, Y/Z). EPR_ERR_LENS_FOLD for z <= 0 or a ray outside
 * the valid field. */
epr_status epr_lens_project(const epr_lens *lens, const epr_mat3 *K, const epr_vec3 *ray,
                            double *ud, double *vd);

/* Ray of a distorted pixel: (x, y, 1) with (x, y) = undistort(K^-1 (ud, vd)).
 * Errors of epr_lens_undistort. */
epr_status epr_lens_ray(const epr_lens *lens, const epr_mat3 *K, double ud, double vd, epr_vec3 *ray);

/* Fold check over an ideal radius: EPR_OK if the model is monotonic for
 * every ideal normalised radius <= r (r >= 0), EPR_ERR_LENS_FOLD otherwise. */
epr_status epr_lens_check_radius(const epr_lens *lens, double r);

/* Fold check over a source image field: EPR_OK if every point of the
 * width x height image of camera K (pixel centres 0..width-1, 0..height-1)
 * lies inside the distorted valid field (distorted normalised radius <
 * rd_valid), i.e. every source pixel has exactly one ideal pre-image in the
 * monotonic part; EPR_ERR_LENS_FOLD otherwise. EPR_ERR_SIZE for width or
 * height < 1 or > 1e6. */
epr_status epr_lens_check_field(const epr_lens *lens, const epr_mat3 *K, int width, int height);

#ifdef __cplusplus
}
#endif
#endif
