/* epirect — calibrated stereo rectification with lens distortion (what
 * OpenCV's stereoRectify does, on the paper's section 2.2 path or its
 * minimal-rotation variant).
 *
 * A calibrated rig: cameras 0 (left, first) and 1 with intrinsics Ki
 * (upper triangular, Ki[8] = 1, positive diagonal) and lenses lensi
 * (lens.h), and the extrinsics of OpenCV's stereoCalibrate: a point X0 in
 * camera 0's coordinates is X1 = R X0 + T in camera 1's. Both source
 * images are width x height.
 *
 * The result: rotations Ri taking camera i's coordinates to rectified
 * camera i's (OpenCV's R1, R2), one common rectified orientation, so that
 * a scene point has the same rectified row in both images; new cameras
 * Kni = [f 0 cxi; 0 f cy; 0 0 1] (one f, one cy); the 3x4 projections
 * P0 = Kn0 [I | 0], P1 = Kn1 [I | (-B, 0, 0)] where B is camera 1's centre
 * along the rectified x axis (rectified camera-0 coordinates; B > 0 when
 * camera 1 is to the right); and Q, the 4x4 disparity-to-depth matrix:
 * Q (x0, y, d, 1)^T = (X, Y, Z, W) with d = x0 - x1 gives the point
 * (X/W, Y/W, Z/W) in rectified camera-0 coordinates (OpenCV's Q).
 *
 * A source pixel maps to the rectified image by: distorted pixel ->
 * epr_lens_ray -> Ri -> Kni (epr_stereo_rectify_point); the remap's map is
 * the inverse (epr_stereo_source_point).
 *
 * Framing. The source border of each image is sampled every border_step
 * pixels, undistorted and rotated. Inner rectangle (every point of it has
 * a source pixel): x from the largest x of the left edge's image to the
 * smallest of the right edge's, y likewise from the top and bottom edges
 * (the border curve cannot enter it, and its centre is checked to map into
 * the source). Outer rectangle: the bounding box of the border's image.
 * alpha = 0: f is the smallest for which the out_width x out_height output
 * (pixel centres) lies inside the inner rectangles, 0.01 px clear of their
 * edges: every output pixel is valid. alpha = 1: the largest f for which
 * the outer rectangles lie inside the output: the whole source is visible.
 * Between: f and the rectangle centre the output is centred on are blended
 * linearly. zero_disparity: one cx for both images (the x ranges of the
 * two images intersected for the inner, joined for the outer rectangle),
 * so points at infinity have disparity 0; otherwise each image has its own
 * cx centred on its own rectangles. Rotations are proper and f > 0: no
 * image is ever mirrored; with minimal (the default) the common
 * orientation also turns neither camera by more than it must (see
 * epr_rectify_calibrated_pair), so images stay upright.
 */
#ifndef EPIRECT_STEREO_H
#define EPIRECT_STEREO_H

#include <stdbool.h>
#include "epirect/mat3.h"
#include "epirect/lens.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct epr_stereo_calib {
    epr_mat3 K0, K1;          /* OpenCV M1, M2 */
    epr_lens lens0, lens1;    /* OpenCV D1, D2 (built by epr_lens_init) */
    epr_mat3 R;               /* X1 = R X0 + T */
    epr_vec3 T;
} epr_stereo_calib;

typedef struct epr_stereo_params {
    double alpha;             /* framing in [0, 1], default 0 */
    int out_width, out_height; /* output size, 0: the source size (default) */
    bool minimal;             /* minimal-rotation orientation (default true); false: section 2.2 */
    bool zero_disparity;      /* one cx for both images (default true) */
    int border_step;          /* border sampling step in source pixels, 1..64 (default 1) */
    double epipole_margin;    /* refusal margin of epr_rectify_calibrated_pair (default 0.25) */
} epr_stereo_params;

typedef struct epr_stereo_rect {
    epr_mat3 R0, R1;          /* camera i -> rectified camera i (OpenCV R1, R2) */
    epr_mat3 Kn0, Kn1;        /* new cameras */
    double P0[12], P1[12];    /* 3x4 row-major (OpenCV P1, P2) */
    double Q[16];             /* 4x4 row-major */
    double baseline;          /* B, in the units of T */
    int width, height;        /* output size */
} epr_stereo_rect;

/* The defaults above. */
epr_status epr_stereo_params_default(epr_stereo_params *p);

/* Rectify a calibrated rig (p may be NULL: defaults). Errors, in order:
 * EPR_ERR_NULL; EPR_ERR_NOT_FINITE; EPR_ERR_ARG (a K or lens as lens.h
 * refuses, alpha outside [0, 1], border_step outside 1..64, negative
 * out size, epipole_margin outside [0, 1)); EPR_ERR_SIZE (width, height,
 * out size outside 2..1e6 once defaulted); EPR_ERR_NOT_ROTATION (R not a
 * rotation to 1e-6); EPR_ERR_DEGENERATE (T = 0, or for minimal false the
 * baseline along camera 0's axis, or no inner rectangle: the valid parts
 * of the two images do not overlap); EPR_ERR_LENS_FOLD (a source image
 * reaches beyond its lens's valid field, epr_lens_check_field);
 * EPR_ERR_EPIPOLE_IN_IMAGE (see epr_rectify_calibrated_pair);
 * EPR_ERR_W_SIGN (a border ray turned to or behind the rectified image
 * plane); EPR_ERR_NO_CONVERGENCE (a border pixel the lens cannot
 * undistort). *out is written only on EPR_OK. */
epr_status epr_stereo_rectify(const epr_stereo_calib *c, int width, int height,
                              const epr_stereo_params *p, epr_stereo_rect *out);

/* Distorted source pixel (ud, vd) of camera cam (0 or 1) -> rectified
 * pixel (u, v). Errors: EPR_ERR_NULL, EPR_ERR_NOT_FINITE, EPR_ERR_ARG (cam,
 * or a K/lens/Kn as above), the errors of epr_lens_undistort, EPR_ERR_W_SIGN
 * (the ray is turned to or behind the rectified image plane). */
epr_status epr_stereo_rectify_point(const epr_stereo_calib *c, const epr_stereo_rect *r, int cam,
                                    double ud, double vd, double *u, double *v);

/* Rectified pixel (u, v) of camera cam -> distorted source pixel (ud, vd):
 * the remap's map. Errors: as above, and EPR_ERR_LENS_FOLD (the ray is
 * behind camera cam or outside its lens's valid field: no source pixel). */
epr_status epr_stereo_source_point(const epr_stereo_calib *c, const epr_stereo_rect *r, int cam,
                                   double u, double v, double *ud, double *vd);

#ifdef __cplusplus
}
#endif
#endif
