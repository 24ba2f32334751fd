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

/* max(prod_i |row_i|, prod_j |col_j|) of a matrix scaled to max |a| < 1. */
static double hadamard_bound(const double *a)
{
    double pr = 1.0, pc = 1.0;
    int i;
    for (i = 0; i < 3; i++) {
        pr *= sqrt(a[3 * i] * a[3 * i] + a[3 * i + 1] * a[3 * i + 1] + a[3 * i + 2] * a[3 * i + 2]);
        pc *= sqrt(a[i] * a[i] + a[3 + i] * a[3 + i] + a[6 + i] * a[6 + i]);
    }
    return pr > pc ? pr : pc;
}

/* Scale a by 2^-e so that max |a_s| lies in [0.5, 1); returns e through *e.
 * Returns 0 for the zero matrix (a_s then untouched). Exact: powers of two. */
static int scale_to_unit(const double *a, double *a_s, int *e)
{
    int i;
    double mx = max_abs(a, 9);
    if (mx == 0.0) return 0;
    (void)frexp(mx, e);
    for (i = 0; i < 9; i++) a_s[i] = ldexp(a[i], -*e);
    return 1;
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
    int i, e;
    if (!a || !out) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    if (!scale_to_unit(a->m, s, &e)) return EPR_ERR_SINGULAR;
    /* a = 2^e s, so a^-1 = 2^-e s^-1 and the relative test is scale-free. */
    d = det3(s);
    if (fabs(d) <= k_sing_rel * hadamard_bound(s)) return EPR_ERR_SINGULAR;
    adj3(s, t);
    for (i = 0; i < 9; i++) t[i] = ldexp(t[i] / d, -e);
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
    double s[9], d, c;
    int i, e;
    if (!a || !out) return EPR_ERR_NULL;
    if (!all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    if (!scale_to_unit(a->m, s, &e)) return EPR_ERR_SINGULAR;
    /* a / cbrt(det a) == s / cbrt(det s): the power-of-two scale cancels. */
    d = det3(s);
    if (fabs(d) <= k_sing_rel * hadamard_bound(s)) return EPR_ERR_SINGULAR;
    c = cbrt(d);
    for (i = 0; i < 9; i++) out->m[i] = s[i] / c;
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
