/* kernel/chol.h: small dense Cholesky factor and solves (internal,
 * unchecked), row-major n x n with n <= EPR_K_CHOL_MAX. */
#ifndef EPR_KERNEL_CHOL_H
#define EPR_KERNEL_CHOL_H

#define EPR_K_CHOL_MAX 9

/* In place: the lower triangle of the SPD matrix A becomes L, A = L L^T
 * (the strict upper triangle is not read). Returns 0 when a pivot is not
 * positive (A not positive definite to rounding, or NaN). */
int epr_k_chol_factor(double *A, int n);

/* y = L^-1 b (forward substitution on a factor; y may alias b). */
static inline void epr_k_chol_forward(const double *L, int n, const double *b, double *y)
{
    int i, k;
    for (i = 0; i < n; i++) {
        double t = b[i];
        for (k = 0; k < i; k++) t -= L[i * n + k] * y[k];
        y[i] = t / L[i * n + i];
    }
}

/* x = L^-T y (back substitution, in place). */
static inline void epr_k_chol_backward(const double *L, int n, double *x)
{
    int i, k;
    for (i = n - 1; i >= 0; i--) {
        double t = x[i];
        for (k = i + 1; k < n; k++) t -= L[k * n + i] * x[k];
        x[i] = t / L[i * n + i];
    }
}

/* x = A^-1 b for SPD A (A destroyed: it holds the factor; x may alias b).
 * Returns 0 (x untouched) when A is not positive definite. */
int epr_k_chol_solve(double *A, int n, const double *b, double *x);

#endif
