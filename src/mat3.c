/* mat3: fixed-size 3x3 matrices and 3-vectors.
 *
 * Every function computes into a local and copies at the end, so outputs may
 * alias inputs. Results that overflow to Inf/NaN are reported as
 * EPR_ERR_NOT_FINITE and the output is left untouched. Scale-dependent tests
 * (singularity, norms) first scale by a power of two so they neither
 * overflow nor underflow and introduce no rounding.
 */
#include "epirect/mat3.h"
#include <math.h>
#include <stddef.h>

/* Relative singularity threshold: |det a| <= k_sing_rel * h(a), where h(a) is
 * the larger Hadamard bound max(prod of row norms, prod of column norms).
 * Relative to rows and columns rather than to max |a_ij|^3, so homographies
 * K R K^-1 whose entries span 1e-4..1e4 are not called singular. */
static const double k_sing_rel = 1e-12;

static int all_finite(const double *x, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

static double max_abs(const double *x, int n)
{
    double mx = 0.0;
    int i;
    for (i = 0; i < n; i++) {
        double e = fabs(x[i]);
        if (e > mx) mx = e;
    }
    return mx;
}

static double det3(const double *a)
{
    return a[0] * (a[4] * a[8] - a[5] * a[7])
         - a[1] * (a[3] * a[8] - a[5] * a[6])
         + a[2] * (a[3] * a[7] - a[4] * a[6]);
}

static void adj3(const double *a, double *o)
{
    o[0] = a[4] * a[8] - a[5] * a[7];
    o[1] = a[2] * a[7] - a[1] * a[8];
    o[2] = a[1] * a[5] - a[2] * a[4];
    o[3] = a[5] * a[6] - a[3] * a[8];
    o[4] = a[0] * a[8] - a[2] * a[6];
    o[5] = a[2] * a[3] - a[0] * a[5];
    o[6] = a[3] * a[7] - a[4] * a[6];
    o[7] = a[1] * a[6] - a[0] * a[7];
    o[8] = a[0] * a[4] - a[1] * a[3];
}

/* Scale row i of a by 2^-r[i] (stride 3, step 1) or column i (stride 1,
 * step 3) so its largest entry lies in [0.5, 1). Exact (powers of two). 0 if
 * a row/column is zero. */
static int scale_lines(const double *a, int stride, int step, double *o, int *r)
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

/* Relative regularity test |det a| > k_sing_rel * max(prod of row norms,
 * prod of column norms), evaluated as two tests on copies with unit-scaled
 * rows (for the row bound) and columns (for the column bound): scaling a line
 * by 2^-r scales det and that bound alike, so each test is exactly the
 * unscaled one, but neither det nor the bound can underflow (diag(1, 1e-170,
 * 1e-170) is regular). Returns 1 if regular; rs (row-scaled a), r[] (row
 * exponents) and *d = det(rs) are then set for the caller. */
static int regular(const double *a, double *rs, int *r, double *d)
{
    double cs[9], pr = 1.0, pc = 1.0, dc;
    int c[3], i;
    if (!scale_lines(a, 3, 1, rs, r) || !scale_lines(a, 1, 3, cs, c)) return 0;
    for (i = 0; i < 3; i++) {
        pr *= sqrt(rs[3 * i] * rs[3 * i] + rs[3 * i + 1] * rs[3 * i + 1] + rs[3 * i + 2] * rs[3 * i + 2]);
        pc *= sqrt(cs[i] * cs[i] + cs[3 + i] * cs[3 + i] + cs[6 + i] * cs[6 + i]);
    }
    *d = det3(rs);
    dc = det3(cs);
    return fabs(*d) > k_sing_rel * pr && fabs(dc) > k_sing_rel * pc;
}

epr_status epr_mat3_identity(epr_mat3 *out)
{
    int i;
    if (!out) return EPR_ERR_NULL;
    for (i = 0; i < 9; i++) out->m[i] = (i % 4 == 0) ? 1.0 : 0.0;
    return EPR_OK;
}

epr_status epr_mat3_mul(const epr_mat3 *a, const epr_mat3 *b, epr_mat3 *out)
{
    double t[9];
    int r, c;
    if (!a || !b || !out) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9) || !all_finite(b->m, 9)) return EPR_ERR_NOT_FINITE;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            t[3 * r + c] = a->m[3 * r] * b->m[c] + a->m[3 * r + 1] * b->m[3 + c]
                         + a->m[3 * r + 2] * b->m[6 + c];
    if (!all_finite(t, 9)) return EPR_ERR_NOT_FINITE;
    for (r = 0; r < 9; r++) out->m[r] = t[r];
    return EPR_OK;
}

epr_status epr_mat3_transpose(const epr_mat3 *a, epr_mat3 *out)
{
    double t[9];
    int r, c;
    if (!a || !out) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++) t[3 * c + r] = a->m[3 * r + c];
    for (r = 0; r < 9; r++) out->m[r] = t[r];
    return EPR_OK;
}

epr_status epr_mat3_det(const epr_mat3 *a, double *det)
{
    double d;
    if (!a || !det) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    d = det3(a->m);
    if (!isfinite(d)) return EPR_ERR_NOT_FINITE;
    *det = d;
    return EPR_OK;
}

epr_status epr_mat3_adjugate(const epr_mat3 *a, epr_mat3 *out)
{
    double t[9];
    int i;
    if (!a || !out) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    adj3(a->m, t);
    if (!all_finite(t, 9)) return EPR_ERR_NOT_FINITE;
    for (i = 0; i < 9; i++) out->m[i] = t[i];
    return EPR_OK;
}

epr_status epr_mat3_inverse(const epr_mat3 *a, epr_mat3 *out)
{
    double s[9], t[9], d;
    int i, r[3];
    if (!a || !out) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    if (!regular(a->m, s, r, &d)) return EPR_ERR_SINGULAR;
    /* a = diag(2^r) s, so a^-1 = s^-1 diag(2^-r): column j of s^-1 takes
     * 2^-r[j]. |det s| > 1e-12 * pr >= 1.25e-13 here, so s^-1 is finite. */
    adj3(s, t);
    for (i = 0; i < 9; i++) t[i] = ldexp(t[i] / d, -r[i % 3]);
    if (!all_finite(t, 9)) return EPR_ERR_NOT_FINITE;
    for (i = 0; i < 9; i++) out->m[i] = t[i];
    return EPR_OK;
}

epr_status epr_mat3_cross_matrix(const epr_vec3 *v, epr_mat3 *out)
{
    double x, y, z;
    if (!v || !out) return EPR_ERR_NULL;
    if (!all_finite(v->v, 3)) return EPR_ERR_NOT_FINITE;
    x = v->v[0]; y = v->v[1]; z = v->v[2];
    out->m[0] = 0.0; out->m[1] = -z;  out->m[2] = y;
    out->m[3] = z;   out->m[4] = 0.0; out->m[5] = -x;
    out->m[6] = -y;  out->m[7] = x;   out->m[8] = 0.0;
    return EPR_OK;
}

epr_status epr_mat3_apply(const epr_mat3 *a, const epr_vec3 *v, epr_vec3 *out)
{
    double t[3];
    int r;
    if (!a || !v || !out) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9) || !all_finite(v->v, 3)) return EPR_ERR_NOT_FINITE;
    for (r = 0; r < 3; r++)
        t[r] = a->m[3 * r] * v->v[0] + a->m[3 * r + 1] * v->v[1] + a->m[3 * r + 2] * v->v[2];
    if (!all_finite(t, 3)) return EPR_ERR_NOT_FINITE;
    for (r = 0; r < 3; r++) out->v[r] = t[r];
    return EPR_OK;
}

epr_status epr_mat3_apply_point(const epr_mat3 *a, double x, double y, double *u, double *v)
{
    double px, py, w, ru, rv;
    if (!a || !u || !v) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9) || !isfinite(x) || !isfinite(y)) return EPR_ERR_NOT_FINITE;
    px = a->m[0] * x + a->m[1] * y + a->m[2];
    py = a->m[3] * x + a->m[4] * y + a->m[5];
    w  = a->m[6] * x + a->m[7] * y + a->m[8];
    if (!isfinite(px) || !isfinite(py) || !isfinite(w)) return EPR_ERR_NOT_FINITE;
    if (w == 0.0) return EPR_ERR_SINGULAR;
    ru = px / w;
    rv = py / w;
    /* A tiny nonzero w overflows the quotient: the point is at infinity too. */
    if (!isfinite(ru) || !isfinite(rv)) return EPR_ERR_SINGULAR;
    *u = ru;
    *v = rv;
    return EPR_OK;
}

epr_status epr_mat3_scale(const epr_mat3 *a, double s, epr_mat3 *out)
{
    double t[9];
    int i;
    if (!a || !out) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9) || !isfinite(s)) return EPR_ERR_NOT_FINITE;
    for (i = 0; i < 9; i++) t[i] = s * a->m[i];
    if (!all_finite(t, 9)) return EPR_ERR_NOT_FINITE;
    for (i = 0; i < 9; i++) out->m[i] = t[i];
    return EPR_OK;
}

epr_status epr_mat3_normalize_det(const epr_mat3 *a, epr_mat3 *out)
{
    double s[9], t[9], d, c;
    int i, r[3], E, q;
    if (!a || !out) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    if (!regular(a->m, s, r, &d)) return EPR_ERR_SINGULAR;
    /* det a = d 2^E with E = r0 + r1 + r2 = 3q + (E - 3q), 0 <= E - 3q < 3:
     * cbrt(det a) = cbrt(d 2^(E-3q)) 2^q, computed without under/overflow. */
    E = r[0] + r[1] + r[2];
    q = E >= 0 ? E / 3 : -((-E + 2) / 3);
    c = cbrt(ldexp(d, E - 3 * q));
    for (i = 0; i < 9; i++) t[i] = ldexp(s[i] / c, r[i / 3] - q);   /* a_ij = s_ij 2^r_i */
    if (!all_finite(t, 9)) return EPR_ERR_NOT_FINITE;
    for (i = 0; i < 9; i++) out->m[i] = t[i];
    return EPR_OK;
}

epr_status epr_mat3_frobenius(const epr_mat3 *a, double *norm)
{
    double mx, acc = 0.0;
    int i;
    if (!a || !norm) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    mx = max_abs(a->m, 9);
    if (mx == 0.0) { *norm = 0.0; return EPR_OK; }
    for (i = 0; i < 9; i++) {
        double q = a->m[i] / mx;
        acc += q * q;
    }
    acc = mx * sqrt(acc);
    if (!isfinite(acc)) return EPR_ERR_NOT_FINITE;
    *norm = acc;
    return EPR_OK;
}

epr_status epr_vec3_dot(const epr_vec3 *a, const epr_vec3 *b, double *out)
{
    double d;
    if (!a || !b || !out) return EPR_ERR_NULL;
    if (!all_finite(a->v, 3) || !all_finite(b->v, 3)) return EPR_ERR_NOT_FINITE;
    d = a->v[0] * b->v[0] + a->v[1] * b->v[1] + a->v[2] * b->v[2];
    if (!isfinite(d)) return EPR_ERR_NOT_FINITE;
    *out = d;
    return EPR_OK;
}

epr_status epr_vec3_cross(const epr_vec3 *a, const epr_vec3 *b, epr_vec3 *out)
{
    double t[3];
    if (!a || !b || !out) return EPR_ERR_NULL;
    if (!all_finite(a->v, 3) || !all_finite(b->v, 3)) return EPR_ERR_NOT_FINITE;
    t[0] = a->v[1] * b->v[2] - a->v[2] * b->v[1];
    t[1] = a->v[2] * b->v[0] - a->v[0] * b->v[2];
    t[2] = a->v[0] * b->v[1] - a->v[1] * b->v[0];
    if (!all_finite(t, 3)) return EPR_ERR_NOT_FINITE;
    out->v[0] = t[0]; out->v[1] = t[1]; out->v[2] = t[2];
    return EPR_OK;
}

epr_status epr_vec3_norm(const epr_vec3 *a, double *out)
{
    double mx, x, y, z, n;
    if (!a || !out) return EPR_ERR_NULL;
    if (!all_finite(a->v, 3)) return EPR_ERR_NOT_FINITE;
    mx = max_abs(a->v, 3);
    if (mx == 0.0) { *out = 0.0; return EPR_OK; }
    /* Scale by the largest component so squaring can neither overflow nor
     * underflow; the result overflows only if |a| itself exceeds DBL_MAX. */
    x = a->v[0] / mx; y = a->v[1] / mx; z = a->v[2] / mx;
    n = mx * sqrt(x * x + y * y + z * z);
    if (!isfinite(n)) return EPR_ERR_NOT_FINITE;
    *out = n;
    return EPR_OK;
}

epr_status epr_vec3_normalize(const epr_vec3 *a, epr_vec3 *out)
{
    double mx, x, y, z, n;
    if (!a || !out) return EPR_ERR_NULL;
    if (!all_finite(a->v, 3)) return EPR_ERR_NOT_FINITE;
    mx = max_abs(a->v, 3);
    if (mx == 0.0) return EPR_ERR_SINGULAR;
    x = a->v[0] / mx; y = a->v[1] / mx; z = a->v[2] / mx;
    n = sqrt(x * x + y * y + z * z);   /* in [1, sqrt 3] */
    out->v[0] = x / n; out->v[1] = y / n; out->v[2] = z / n;
    return EPR_OK;
}
