/* kernel/mat3.h: unchecked 3x3 / 3-vector kernels (internal, not installed).
 *
 * Matrices are row-major double[9], vectors double[3]. Nothing here checks
 * for NULL, NaN or Inf: the public epr_mat3_* functions do that and call
 * these. Every output may alias an input (results go through a local).
 * The arithmetic order is fixed (e.g. the product is
 * a[3r] b[c] + a[3r+1] b[3+c] + a[3r+2] b[6+c], left to right) so that every
 * module computes the same bits; do not reorder.
 */
#ifndef EPR_KERNEL_MAT3_H
#define EPR_KERNEL_MAT3_H

#include <math.h>

/* Relative singularity threshold of epr_k_m3_regular (see there). */
static const double epr_k_sing_rel = 1e-12;

/* 1 if all n entries of x are finite. */
static inline int epr_k_all_finite(const double *x, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* max |x_i| (0 for n == 0). */
static inline double epr_k_max_abs(const double *x, int n)
{
    double mx = 0.0;
    int i;
    for (i = 0; i < n; i++)
        if (fabs(x[i]) > mx) mx = fabs(x[i]);
    return mx;
}

/* Euclidean norm of x[0..n) scaled by max |x_i|: squaring can neither
 * overflow nor underflow; 0 for the zero vector. */
static inline double epr_k_norm_n(const double *x, int n)
{
    double mx = epr_k_max_abs(x, n), s = 0.0;
    int i;
    if (mx == 0.0) return 0.0;
    for (i = 0; i < n; i++) {
        double t = x[i] / mx;
        s += t * t;
    }
    return mx * sqrt(s);
}

static inline void epr_k_m3_copy(const double *a, double *o)
{
    int i;
    for (i = 0; i < 9; i++) o[i] = a[i];
}

static inline void epr_k_m3_identity(double *o)
{
    int i;
    for (i = 0; i < 9; i++) o[i] = (i % 4 == 0) ? 1.0 : 0.0;
}

/* o = a b */
void epr_k_m3_mul(const double *a, const double *b, double *o);

/* o = a^T */
void epr_k_m3_transpose(const double *a, double *o);

/* det a, cofactor expansion along the first row. */
static inline double epr_k_m3_det(const double *a)
{
    return a[0] * (a[4] * a[8] - a[5] * a[7])
         - a[1] * (a[3] * a[8] - a[5] * a[6])
         + a[2] * (a[3] * a[7] - a[4] * a[6]);
}

/* o = adj(a) (a adj(a) = det(a) I). */
void epr_k_m3_adj(const double *a, double *o);

/* trace(a b) */
static inline double epr_k_m3_trace_mul(const double *a, const double *b)
{
    double t = 0.0;
    int r, k;
    for (r = 0; r < 3; r++)
        for (k = 0; k < 3; k++) t += a[3 * r + k] * b[3 * k + r];
    return t;
}

/* o = a v */
static inline void epr_k_m3_apply(const double *a, const double *v, double *o)
{
    double t[3];
    int r;
    for (r = 0; r < 3; r++) t[r] = a[3 * r] * v[0] + a[3 * r + 1] * v[1] + a[3 * r + 2] * v[2];
    o[0] = t[0]; o[1] = t[1]; o[2] = t[2];
}

/* o = a (x, y, 1)^T: the homogeneous image of a point (o[2] is its w). */
static inline void epr_k_m3_apply_xy(const double *a, double x, double y, double *o)
{
    double px = a[0] * x + a[1] * y + a[2];
    double py = a[3] * x + a[4] * y + a[5];
    double w  = a[6] * x + a[7] * y + a[8];
    o[0] = px; o[1] = py; o[2] = w;
}

/* (u, v) = the point (x, y) mapped by H, only when it lands in front
 * (w > 0) and everything is finite (a tiny w or huge entries send it to
 * infinity just as w == 0 does). Returns 1 then, else 0 with u, v untouched. */
static inline int epr_k_m3_map_front(const double *H, double x, double y, double *u, double *v)
{
    double h[3], ru, rv;
    epr_k_m3_apply_xy(H, x, y, h);
    if (!(h[2] > 0.0) || !isfinite(h[2]) || !isfinite(h[0]) || !isfinite(h[1])) return 0;
    ru = h[0] / h[2];
    rv = h[1] / h[2];
    if (!isfinite(ru) || !isfinite(rv)) return 0;
    *u = ru;
    *v = rv;
    return 1;
}

static inline double epr_k_v3_dot(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* o = a x b */
static inline void epr_k_v3_cross(const double *a, const double *b, double *o)
{
    double t0 = a[1] * b[2] - a[2] * b[1];
    double t1 = a[2] * b[0] - a[0] * b[2];
    double t2 = a[0] * b[1] - a[1] * b[0];
    o[0] = t0; o[1] = t1; o[2] = t2;
}

/* o = [v]_x, the matrix of w -> v x w (v must not alias o). */
static inline void epr_k_m3_cross_matrix(const double *v, double *o)
{
    o[0] = 0.0;   o[1] = -v[2]; o[2] = v[1];
    o[3] = v[2];  o[4] = 0.0;   o[5] = -v[0];
    o[6] = -v[1]; o[7] = v[0];  o[8] = 0.0;
}

/* K = [f 0 cx; 0 f cy; 0 0 1] */
static inline void epr_k_m3_intrinsics(double f, double cx, double cy, double *K)
{
    K[0] = f;   K[1] = 0.0; K[2] = cx;
    K[3] = 0.0; K[4] = f;   K[5] = cy;
    K[6] = 0.0; K[7] = 0.0; K[8] = 1.0;
}

/* Ki = K^-1 for an upper-triangular K (the lower triangle is not read).
 * Returns 0 (Ki untouched) when a diagonal entry is zero. */
int epr_k_m3_inv_upper(const double *K, double *Ki);

/* Scale line i of a (row: stride 3, step 1; column: stride 1, step 3) by
 * 2^-r[i] so its largest entry lies in [0.5, 1). Exact (powers of two).
 * 0 if a line is zero. */
int epr_k_m3_scale_lines(const double *a, int stride, int step, double *o, int *r);

/* The library's one singularity test for a finite a:
 * regular iff |det a| > epr_k_sing_rel * max(prod of row norms, prod of
 * column norms) (the larger Hadamard bound), relative to rows and columns
 * rather than to max |a_ij|^3 so homographies K R K^-1 whose entries span
 * 1e-4..1e4 are not called singular. Evaluated as two tests on copies with
 * unit-scaled rows and columns: scaling a line by 2^-r scales det and bound
 * alike, so each test is exactly the unscaled one, but neither can underflow
 * (diag(1, 1e-170, 1e-170) is regular). Returns 1 if regular; rs (row-scaled
 * a, a = diag(2^r) rs), r[] and *d = det(rs) are then set. */
int epr_k_m3_regular(const double *a, double *rs, int *r, double *d);

/* o = a^-1 for a finite a that passes epr_k_m3_regular; returns 0 (o
 * untouched) when it does not. o may alias a. The result may still
 * overflow for extreme scalings: callers that need finiteness check o. */
int epr_k_m3_inverse(const double *a, double *o);

/* |a|, unscaled (sqrt of a . a): for vectors whose squares can neither
 * overflow nor underflow (rotation rows, unit-sized axes); else epr_k_norm_n. */
static inline double epr_k_v3_len(const double *a)
{
    return sqrt(epr_k_v3_dot(a, a));
}

#endif
