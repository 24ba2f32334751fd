/* epirect — fixed-size 3x3 matrices and 3-vectors.
 *
 * Matrices are row-major: m[3*r + c]. Homogeneous points are column vectors,
 * x' ~ H x. All functions validate their inputs (NULL -> EPR_ERR_NULL,
 * NaN/Inf -> EPR_ERR_NOT_FINITE), never allocate, and allow the output to
 * alias any input. A result that overflows (Inf or NaN, e.g. from Inf - Inf in
 * an intermediate product) is reported as EPR_ERR_NOT_FINITE and the output
 * is left untouched; only the norms are computed overflow-safe.
 */
#ifndef EPIRECT_MAT3_H
#define EPIRECT_MAT3_H

#include "epirect/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct epr_mat3 { double m[9]; } epr_mat3;
typedef struct epr_vec3 { double v[3]; } epr_vec3;

/* out = I */
epr_status epr_mat3_identity(epr_mat3 *out);
/* out = a b */
epr_status epr_mat3_mul(const epr_mat3 *a, const epr_mat3 *b, epr_mat3 *out);
/* out = a^T */
epr_status epr_mat3_transpose(const epr_mat3 *a, epr_mat3 *out);
/* *det = det(a) */
epr_status epr_mat3_det(const epr_mat3 *a, double *det);
/* out = adj(a) (transpose of the cofactor matrix; a adj(a) = det(a) I). */
epr_status epr_mat3_adjugate(const epr_mat3 *a, epr_mat3 *out);
/* out = a^-1. EPR_ERR_SINGULAR when |det a| <= 1e-12 * max(prod of row norms,
 * prod of column norms) (Hadamard's bounds on |det a|), so homographies
 * whose entries span many decades (K R K^-1 in pixels) are not singular;
 * i.e. the test is relative to the matrix scale (out untouched then). It is
 * evaluated with rows (resp. columns) rescaled by powers of two, so it does
 * not underflow: diag(1, 1e-170, 1e-170) is regular. EPR_ERR_NOT_FINITE if
 * the inverse overflows (e.g. diag(1, 1e-310, 1)). */
epr_status epr_mat3_inverse(const epr_mat3 *a, epr_mat3 *out);
/* out = [v]_x, the matrix with [v]_x w = v x w. */
epr_status epr_mat3_cross_matrix(const epr_vec3 *v, epr_mat3 *out);
/* out = a v (homogeneous, no division). */
epr_status epr_mat3_apply(const epr_mat3 *a, const epr_vec3 *v, epr_vec3 *out);
/* Apply a homography to the pixel (x, y): (u, v) = dehomogenise(a (x, y, 1)).
 * EPR_ERR_SINGULAR if w == 0, or if w is so small that u or v overflows
 * (the point is sent to infinity); *u, *v untouched then. */
epr_status epr_mat3_apply_point(const epr_mat3 *a, double x, double y, double *u, double *v);
/* out = s a */
epr_status epr_mat3_scale(const epr_mat3 *a, double s, epr_mat3 *out);
/* Property 2 of the paper: out = a / cbrt(det a), so det(out) = 1.
 * EPR_ERR_SINGULAR for a singular a (relative test as epr_mat3_inverse;
 * det a itself may be far below DBL_MIN), EPR_ERR_NOT_FINITE if out
 * overflows. */
epr_status epr_mat3_normalize_det(const epr_mat3 *a, epr_mat3 *out);
/* *norm = Frobenius norm of a. */
epr_status epr_mat3_frobenius(const epr_mat3 *a, double *norm);

/* *out = a . b */
epr_status epr_vec3_dot(const epr_vec3 *a, const epr_vec3 *b, double *out);
/* out = a x b */
epr_status epr_vec3_cross(const epr_vec3 *a, const epr_vec3 *b, epr_vec3 *out);
/* *out = |a| (overflow-safe). */
epr_status epr_vec3_norm(const epr_vec3 *a, double *out);
/* out = a / |a|; EPR_ERR_SINGULAR for a zero vector. */
epr_status epr_vec3_normalize(const epr_vec3 *a, epr_vec3 *out);

#ifdef __cplusplus
}
#endif
#endif
