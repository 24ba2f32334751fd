/* epirect — small dense SVD and symmetric eigen-decomposition (Jacobi).
 *
 * Sized for geometry: at most 9 columns (the 8-point system) and any number
 * of rows the caller stores. No allocation: the caller owns every buffer.
 * Matrices are row-major.
 */
#ifndef EPIRECT_SVD_H
#define EPIRECT_SVD_H

#include "epirect/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EPR_SVD_MAX_COLS 9
#define EPR_SVD_MAX_SWEEPS 60   /* cap used when the caller passes 0 */

/* One-sided cyclic Jacobi SVD of the m x n matrix a (row-major), m >= n,
 * 1 <= n <= EPR_SVD_MAX_COLS: a = U diag(s) V^T.
 * On return a holds U (m x n, orthonormal columns; columns for zero singular
 * values are completed to an orthonormal set), s[n] the singular values in
 * decreasing order, v the n x n orthogonal V (row-major, v[i*n + j] = V_ij).
 * max_sweeps: sweep cap (0 -> EPR_SVD_MAX_SWEEPS). *sweeps (may be NULL)
 * receives the sweeps used. EPR_ERR_NO_CONVERGENCE if the cap is hit (outputs
 * then hold the last iterate, still a valid a = U diag(s) V^T).
 * Converged when a whole sweep finds every column pair orthogonal to
 * |a_p . a_q| <= max(1e-15, sqrt(m) DBL_EPSILON) |a_p| |a_q|. The input is
 * first scaled by a power of two (exact), so any finite scale works; singular
 * values below 1e-140 times the largest |a_ij| are returned as 0 (their U
 * columns completed). a (m*n), s (n) and v (n*n) must not overlap: checked,
 * EPR_ERR_ARG (the check compares addresses as uintptr_t, which C leaves
 * implementation-defined; exact on flat-address targets).
 * Status: EPR_ERR_NULL; EPR_ERR_SIZE (n < 1, n > 9, m < n, m*n > INT_MAX);
 * EPR_ERR_ARG (max_sweeps < 0, overlap); EPR_ERR_NOT_FINITE (NaN/Inf in a, or a
 * singular value overflows); EPR_ERR_NO_CONVERGENCE. a is untouched when an
 * argument is rejected. */
epr_status epr_svd_jacobi(double *a, int m, int n, double *s, double *v,
                          int max_sweeps, int *sweeps);

/* Cyclic Jacobi eigen-decomposition of the symmetric n x n matrix a,
 * 1 <= n <= EPR_SVD_MAX_COLS: a = V diag(w) V^T. Only the upper triangle of a
 * is read; a is destroyed. w[n]: eigenvalues in increasing order; v (n x n,
 * row-major): eigenvectors in columns (v[i*n + j] is component i of vector j).
 * Same sweep cap, status codes and power-of-two prescaling as epr_svd_jacobi
 * (NaN/Inf is checked in the upper triangle only). a_pq counts as zero when
 * |a_pq| <= n DBL_EPSILON sqrt(|a_pp| |a_qq|) or |a_pq| <= DBL_EPSILON^2 ||A||_F.
 * a (n*n), w (n) and v (n*n) must not overlap (checked as in
 * epr_svd_jacobi: EPR_ERR_ARG, a untouched). */
epr_status epr_svd_eig_sym(double *a, int n, double *w, double *v,
                           int max_sweeps, int *sweeps);

#ifdef __cplusplus
}
#endif
#endif
