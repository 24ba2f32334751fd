/* kernel/kernel.c: the out-of-line kernel functions (internal). The larger
 * kernels live here once rather than inlined at every call site; the
 * contracts are in the headers. */
#include <math.h>

#include "kernel/chol.h"
#include "kernel/mat3.h"
#include "kernel/rotation.h"

void epr_k_m3_mul(const double *a, const double *b, double *o)
{
    double t[9];
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            t[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
    epr_k_m3_copy(t, o);
}

void epr_k_m3_transpose(const double *a, double *o)
{
    double t[9];
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++) t[3 * c + r] = a[3 * r + c];
    epr_k_m3_copy(t, o);
}

void epr_k_m3_adj(const double *a, double *o)
{
    double t[9];
    t[0] = a[4] * a[8] - a[5] * a[7];
    t[1] = a[2] * a[7] - a[1] * a[8];
    t[2] = a[1] * a[5] - a[2] * a[4];
    t[3] = a[5] * a[6] - a[3] * a[8];
    t[4] = a[0] * a[8] - a[2] * a[6];
    t[5] = a[2] * a[3] - a[0] * a[5];
    t[6] = a[3] * a[7] - a[4] * a[6];
    t[7] = a[1] * a[6] - a[0] * a[7];
    t[8] = a[0] * a[4] - a[1] * a[3];
    epr_k_m3_copy(t, o);
}

int epr_k_m3_inv_upper(const double *K, double *Ki)
{
    double a = K[0], b = K[1], c = K[2], d = K[4], e = K[5], g = K[8];
    if (a == 0.0 || d == 0.0 || g == 0.0) return 0;
    Ki[0] = 1.0 / a; Ki[1] = -b / (a * d); Ki[2] = (b * e - c * d) / (a * d * g);
    Ki[3] = 0.0;     Ki[4] = 1.0 / d;      Ki[5] = -e / (d * g);
    Ki[6] = 0.0;     Ki[7] = 0.0;          Ki[8] = 1.0 / g;
    return 1;
}

int epr_k_m3_scale_lines(const double *a, int stride, int step, double *o, int *r)
{
    int i, j;
    for (i = 0; i < 3; i++) {
        double mx = 0.0;
        for (j = 0; j < 3; j++)
            if (fabs(a[stride * i + step * j]) > mx) mx = fabs(a[stride * i + step * j]);
        if (mx == 0.0) return 0;
        (void)frexp(mx, &r[i]);
        for (j = 0; j < 3; j++) o[stride * i + step * j] = ldexp(a[stride * i + step * j], -r[i]);
    }
    return 1;
}

int epr_k_m3_regular(const double *a, double *rs, int *r, double *d)
{
    double cs[9], pr = 1.0, pc = 1.0, dc;
    int c[3], i;
    if (!epr_k_m3_scale_lines(a, 3, 1, rs, r) || !epr_k_m3_scale_lines(a, 1, 3, cs, c)) return 0;
    for (i = 0; i < 3; i++) {
        pr *= sqrt(rs[3 * i] * rs[3 * i] + rs[3 * i + 1] * rs[3 * i + 1] + rs[3 * i + 2] * rs[3 * i + 2]);
        pc *= sqrt(cs[i] * cs[i] + cs[3 + i] * cs[3 + i] + cs[6 + i] * cs[6 + i]);
    }
    *d = epr_k_m3_det(rs);
    dc = epr_k_m3_det(cs);
    return fabs(*d) > epr_k_sing_rel * pr && fabs(dc) > epr_k_sing_rel * pc;
}

int epr_k_m3_inverse(const double *a, double *o)
{
    double s[9], d;
    int i, r[3];
    if (!epr_k_m3_regular(a, s, r, &d)) return 0;
    /* a = diag(2^r) s, so a^-1 = s^-1 diag(2^-r): column j of s^-1 takes
     * 2^-r[j]. |det s| > 1e-12 * pr >= 1.25e-13 here, so s^-1 is finite. */
    epr_k_m3_adj(s, o);
    for (i = 0; i < 9; i++) o[i] = ldexp(o[i] / d, -r[i % 3]);
    return 1;
}

void epr_k_rot_axis_sc(const double *n, double s, double C, double *R)
{
    double x = n[0], y = n[1], z = n[2];
    R[0] = 1.0 - C * (y * y + z * z);
    R[1] = C * x * y - s * z;
    R[2] = C * x * z + s * y;
    R[3] = C * x * y + s * z;
    R[4] = 1.0 - C * (x * x + z * z);
    R[5] = C * y * z - s * x;
    R[6] = C * x * z - s * y;
    R[7] = C * y * z + s * x;
    R[8] = 1.0 - C * (x * x + y * y);
}

void epr_k_rot_axis_angle(const double *n, double theta, double *R)
{
    double h = sin(0.5 * theta);
    epr_k_rot_axis_sc(n, sin(theta), 2.0 * h * h, R);
}

void epr_k_rot_exp(const double *w, double *R)
{
    double t = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), n[3];
    if (t < 1e-300) {
        int i;
        for (i = 0; i < 9; i++) R[i] = (i % 4 == 0) ? 1.0 : 0.0;
        return;
    }
    n[0] = w[0] / t; n[1] = w[1] / t; n[2] = w[2] / t;
    epr_k_rot_axis_sc(n, sin(t), 1.0 - cos(t), R);
}

void epr_k_rot_exp_cos(const double *w, double *R)
{
    double th = epr_k_norm_n(w, 3), k[3], c, s, C;
    if (th < 1e-300) {
        R[0] = 1; R[1] = -w[2]; R[2] = w[1];
        R[3] = w[2]; R[4] = 1; R[5] = -w[0];
        R[6] = -w[1]; R[7] = w[0]; R[8] = 1;
        return;
    }
    k[0] = w[0] / th; k[1] = w[1] / th; k[2] = w[2] / th;
    c = cos(th); s = sin(th); C = 1.0 - c;
    R[0] = c + k[0] * k[0] * C;        R[1] = k[0] * k[1] * C - k[2] * s; R[2] = k[0] * k[2] * C + k[1] * s;
    R[3] = k[1] * k[0] * C + k[2] * s; R[4] = c + k[1] * k[1] * C;        R[5] = k[1] * k[2] * C - k[0] * s;
    R[6] = k[2] * k[0] * C - k[1] * s; R[7] = k[2] * k[1] * C + k[0] * s; R[8] = c + k[2] * k[2] * C;
}

int epr_k_chol_factor(double *A, int n)
{
    int i, j, k;
    for (j = 0; j < n; j++) {
        double d = A[j * n + j];
        for (k = 0; k < j; k++) d -= A[j * n + k] * A[j * n + k];
        if (!(d > 0.0)) return 0;
        d = sqrt(d);
        A[j * n + j] = d;
        for (i = j + 1; i < n; i++) {
            double v = A[i * n + j];
            for (k = 0; k < j; k++) v -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = v / d;
        }
    }
    return 1;
}

int epr_k_chol_solve(double *A, int n, const double *b, double *x)
{
    if (!epr_k_chol_factor(A, n)) return 0;
    epr_k_chol_forward(A, n, b, x);
    epr_k_chol_backward(A, n, x);
    return 1;
}
