/* mat3: fixed-size 3x3 matrices and 3-vectors.
 *
 * Checking wrappers over the unchecked kernels of kernel/mat3.h: every
 * function validates its arguments, computes into a local and copies at the
 * end, so outputs may alias inputs. Results that overflow to Inf/NaN are
 * reported as EPR_ERR_NOT_FINITE and the output is left untouched.
 * Scale-dependent tests (singularity, norms) first scale by a power of two
 * so they neither overflow nor underflow and introduce no rounding.
 */
#include "epirect/mat3.h"
#include "kernel/mat3.h"
#include <math.h>
#include <stddef.h>

/* out = t when t is finite, else EPR_ERR_NOT_FINITE (out untouched). */
static epr_status put9(const double *t, epr_mat3 *out)
{
    if (!epr_k_all_finite(t, 9)) return EPR_ERR_NOT_FINITE;
    epr_k_m3_copy(t, out->m);
    return EPR_OK;
}

static epr_status put3(const double *t, epr_vec3 *out)
{
    if (!epr_k_all_finite(t, 3)) return EPR_ERR_NOT_FINITE;
    out->v[0] = t[0]; out->v[1] = t[1]; out->v[2] = t[2];
    return EPR_OK;
}

epr_status epr_mat3_identity(epr_mat3 *out)
{
    if (!out) return EPR_ERR_NULL;
    epr_k_m3_identity(out->m);
    return EPR_OK;
}

epr_status epr_mat3_mul(const epr_mat3 *a, const epr_mat3 *b, epr_mat3 *out)
{
    double t[9];
    if (!a || !b || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->m, 9) || !epr_k_all_finite(b->m, 9)) return EPR_ERR_NOT_FINITE;
    epr_k_m3_mul(a->m, b->m, t);
    return put9(t, out);
}

epr_status epr_mat3_transpose(const epr_mat3 *a, epr_mat3 *out)
{
    if (!a || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    epr_k_m3_transpose(a->m, out->m);
    return EPR_OK;
}

epr_status epr_mat3_det(const epr_mat3 *a, double *det)
{
    double d;
    if (!a || !det) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    d = epr_k_m3_det(a->m);
    if (!isfinite(d)) return EPR_ERR_NOT_FINITE;
    *det = d;
    return EPR_OK;
}

epr_status epr_mat3_adjugate(const epr_mat3 *a, epr_mat3 *out)
{
    double t[9];
    if (!a || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    epr_k_m3_adj(a->m, t);
    return put9(t, out);
}

epr_status epr_mat3_inverse(const epr_mat3 *a, epr_mat3 *out)
{
    double t[9];
    if (!a || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    if (!epr_k_m3_inverse(a->m, t)) return EPR_ERR_SINGULAR;
    return put9(t, out);
}

epr_status epr_mat3_cross_matrix(const epr_vec3 *v, epr_mat3 *out)
{
    double x[3];
    if (!v || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(v->v, 3)) return EPR_ERR_NOT_FINITE;
    x[0] = v->v[0]; x[1] = v->v[1]; x[2] = v->v[2];   /* v may alias out */
    epr_k_m3_cross_matrix(x, out->m);
    return EPR_OK;
}

epr_status epr_mat3_apply(const epr_mat3 *a, const epr_vec3 *v, epr_vec3 *out)
{
    double t[3];
    if (!a || !v || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->m, 9) || !epr_k_all_finite(v->v, 3)) return EPR_ERR_NOT_FINITE;
    epr_k_m3_apply(a->m, v->v, t);
    return put3(t, out);
}

epr_status epr_mat3_apply_point(const epr_mat3 *a, double x, double y, double *u, double *v)
{
    double h[3], ru, rv;
    if (!a || !u || !v) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->m, 9) || !isfinite(x) || !isfinite(y)) return EPR_ERR_NOT_FINITE;
    epr_k_m3_apply_xy(a->m, x, y, h);
    if (!epr_k_all_finite(h, 3)) return EPR_ERR_NOT_FINITE;
    if (h[2] == 0.0) return EPR_ERR_SINGULAR;
    ru = h[0] / h[2];
    rv = h[1] / h[2];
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
    if (!epr_k_all_finite(a->m, 9) || !isfinite(s)) return EPR_ERR_NOT_FINITE;
    for (i = 0; i < 9; i++) t[i] = s * a->m[i];
    return put9(t, out);
}

epr_status epr_mat3_normalize_det(const epr_mat3 *a, epr_mat3 *out)
{
    double s[9], t[9], d, c;
    int i, r[3], E, q;
    if (!a || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    if (!epr_k_m3_regular(a->m, s, r, &d)) return EPR_ERR_SINGULAR;
    /* det a = d 2^E with E = r0 + r1 + r2 = 3q + (E - 3q), 0 <= E - 3q < 3:
     * cbrt(det a) = cbrt(d 2^(E-3q)) 2^q, computed without under/overflow. */
    E = r[0] + r[1] + r[2];
    q = E >= 0 ? E / 3 : -((-E + 2) / 3);
    c = cbrt(ldexp(d, E - 3 * q));
    for (i = 0; i < 9; i++) t[i] = ldexp(s[i] / c, r[i / 3] - q);   /* a_ij = s_ij 2^r_i */
    return put9(t, out);
}

/* *out = the scaled 2-norm of x[0..n) when finite. */
static epr_status norm_of(const double *x, int n, double *out)
{
    double nn = epr_k_norm_n(x, n);
    if (!isfinite(nn)) return EPR_ERR_NOT_FINITE;
    *out = nn;
    return EPR_OK;
}

epr_status epr_mat3_frobenius(const epr_mat3 *a, double *norm)
{
    if (!a || !norm) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->m, 9)) return EPR_ERR_NOT_FINITE;
    return norm_of(a->m, 9, norm);
}

epr_status epr_vec3_dot(const epr_vec3 *a, const epr_vec3 *b, double *out)
{
    double d;
    if (!a || !b || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->v, 3) || !epr_k_all_finite(b->v, 3)) return EPR_ERR_NOT_FINITE;
    d = epr_k_v3_dot(a->v, b->v);
    if (!isfinite(d)) return EPR_ERR_NOT_FINITE;
    *out = d;
    return EPR_OK;
}

epr_status epr_vec3_cross(const epr_vec3 *a, const epr_vec3 *b, epr_vec3 *out)
{
    double t[3];
    if (!a || !b || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->v, 3) || !epr_k_all_finite(b->v, 3)) return EPR_ERR_NOT_FINITE;
    epr_k_v3_cross(a->v, b->v, t);
    return put3(t, out);
}

epr_status epr_vec3_norm(const epr_vec3 *a, double *out)
{
    if (!a || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->v, 3)) return EPR_ERR_NOT_FINITE;
    /* Scaled by the largest component: overflows only if |a| > DBL_MAX. */
    return norm_of(a->v, 3, out);
}

epr_status epr_vec3_normalize(const epr_vec3 *a, epr_vec3 *out)
{
    double mx, x, y, z, n;
    if (!a || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(a->v, 3)) return EPR_ERR_NOT_FINITE;
    mx = epr_k_max_abs(a->v, 3);
    if (mx == 0.0) return EPR_ERR_SINGULAR;
    x = a->v[0] / mx; y = a->v[1] / mx; z = a->v[2] / mx;
    n = sqrt(x * x + y * y + z * z);   /* in [1, sqrt 3] */
    out->v[0] = x / n; out->v[1] = y / n; out->v[2] = z / n;
    return EPR_OK;
}
