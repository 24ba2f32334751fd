/* kernel/givens.h: streaming Givens QR of 9-column rows (internal,
 * unchecked): R (9x9 upper triangle, row-major, zero to start) becomes the
 * R of the QR factorisation of the rows added so far (R^T R = sum of
 * a a^T), for least-squares null vectors of 9-parameter linear fits (the
 * 8-point F, the homography DLT). */
#ifndef EPR_KERNEL_GIVENS_H
#define EPR_KERNEL_GIVENS_H

#include <math.h>

/* Column j of the row update: the rotation of row j of R and a that zeroes
 * a[j] (j constant after inlining: the loop over k unrolls and pairs up
 * into vector operations, each entry computed as in scalar code). */
static inline void epr_k_givens_col(double *restrict R, double *restrict a, int j)
{
    double rjj = R[9 * j + j], aj = a[j], h, c, s;
    int k;
    if (aj == 0.0) return;
    /* Rows are O(1) in the normalised frame: plain sqrt (hypot was a
     * sixth of a RANSAC run); hypot only if the squares underflow. */
    h = sqrt(rjj * rjj + aj * aj);
    if (!(h > 0.0)) h = hypot(rjj, aj);
    c = rjj / h; s = aj / h;
    R[9 * j + j] = h;
    a[j] = 0.0;
    for (k = j + 1; k < 9; k++) {
        double rk = R[9 * j + k], ak = a[k];
        R[9 * j + k] = c * rk + s * ak;
        a[k] = c * ak - s * rk;
    }
}

/* R <- the QR update with one more row a (scratch: zero on return). */
void epr_k_givens_add(double *restrict R, double *restrict a);

/* epr_k_givens_add(R, a) then epr_k_givens_add(R, b), the same operations
 * on the same values, interleaved so that the two rows' sqrt/div chains
 * overlap (fundamental.c; out of line: one copy of the unrolled code). */
void epr_k_givens_add2(double *restrict R, double *restrict a, double *restrict b);

#endif
