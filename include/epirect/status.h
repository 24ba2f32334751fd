/* epirect — status codes shared by every module.
 *
 * Every public function returns an epr_status. Zero is success, negative
 * values are errors (outputs are then unspecified unless a function says
 * otherwise), positive values are warnings: the outputs are valid but the
 * caller should know something (e.g. a refinement stopped before converging
 * and the closed-form result was returned).
 */
#ifndef EPIRECT_STATUS_H
#define EPIRECT_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum epr_status {
    EPR_OK = 0,
    /* warnings (> 0): outputs are valid */
    EPR_WARN_NOT_CONVERGED = 1,      /* iterative refinement hit its cap; best result returned */

    /* errors (< 0) */
    EPR_ERR_NULL = -1,               /* a required pointer was NULL */
    EPR_ERR_NOT_FINITE = -2,         /* an input contained NaN or Inf */
    EPR_ERR_SIZE = -3,               /* a size/count/dimension is out of range */
    EPR_ERR_ARG = -4,                /* any other invalid argument */
    EPR_ERR_WORKSPACE = -5,          /* caller-provided workspace too small */
    EPR_ERR_SINGULAR = -6,           /* matrix (numerically) singular */
    EPR_ERR_NO_CONVERGENCE = -7,     /* iterative solver did not converge; no usable result */
    EPR_ERR_EPIPOLE_AT_CENTRE = -8,  /* epipole on the principal point: no finite minimal rotation */
    EPR_ERR_TOO_FEW_MATCHES = -9,    /* fewer matches than the solver needs */
    EPR_ERR_DEGENERATE = -10,        /* points coincident/collinear or otherwise degenerate */
    EPR_ERR_TOO_FEW_INLIERS = -11,   /* robust estimation kept too few inliers */
    EPR_ERR_RANK = -12,              /* fundamental matrix has rank < 2 */
    EPR_ERR_EPIPOLE_IN_IMAGE = -13,  /* epipole inside/too near the image: no rectifying homography */
    EPR_ERR_W_SIGN = -14,            /* homography's w changes sign over the output (horizon in view) */
    EPR_ERR_RING_LIMIT = -15,        /* remap ring would exceed the caller's limit */
    EPR_ERR_RING_MISS = -16,         /* a needed source row is not in the ring */
    EPR_ERR_ORDER = -17,             /* rows pushed/pulled out of the expected order */
    EPR_ERR_NOT_ROTATION = -18,      /* a matrix that must be a rotation (or K R K^-1) is not */
    EPR_ERR_PLANAR = -19,            /* the matches are explained by one plane (or its repetition): F is not determined */
    EPR_ERR_LENS_FOLD = -20,         /* lens model not monotonic (folds back) over the field, or a point outside its valid field */
    EPR_ERR_IMPLAUSIBLE = -21        /* an input (e.g. intrinsics) or a result fails the library's own checks */
} epr_status;

/* Stable lowercase identifier of a status ("ok", "epipole_in_image", ...).
 * *name receives a pointer to a static string literal (read-only, no state).
 * Returns EPR_OK, EPR_ERR_NULL if name is NULL, EPR_ERR_ARG for an unknown code
 * (*name is then "unknown"). */
epr_status epr_status_name(epr_status s, const char **name);

/* One-sentence English description of a status, same contract as above. */
epr_status epr_status_message(epr_status s, const char **message);

#define EPR_FAILED(s) ((s) < 0)

#ifdef __cplusplus
}
#endif
#endif
