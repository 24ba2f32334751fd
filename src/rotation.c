/* rotation: Rodrigues, axis-angle, rotation homographies M = K R K^-1 and
 * their fractional powers, and the reprojections of sections 2.1 and 2.2.
 *
 * Every function validates its inputs, computes into locals and writes its
 * outputs only on success.
 */
#include "epirect/rotation.h"
#include "kernel/const.h"
#include "kernel/mat3.h"
#include "kernel/rotation.h"
#include <math.h>
#include <stddef.h>

/* Largest deviation from orthonormality / det 1 accepted as a rotation. */
static const double k_rot_tol = 1e-6;
/* Below this sine the baseline counts as parallel to the optical axis in
 * section 2.2 (r2 = k x r1 would be mostly rounding noise). */
static const double k_parallel_sin = 1e-9;

/* 0 unless R is orthonormal with det +1 to k_rot_tol. */
static int is_rotation(const double *r)
{
    int i, j, k;
    double det;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            double d = 0.0;
            for (k = 0; k < 3; k++) d += r[3 * i + k] * r[3 * j + k];
            if (fabs(d - (i == j ? 1.0 : 0.0)) > k_rot_tol) return 0;
        }
    det = epr_k_m3_det(r);
    return fabs(det - 1.0) <= k_rot_tol;
}

epr_status epr_rotation_intrinsics(double f, double cx, double cy, epr_mat3 *K)
{
    if (!K) return EPR_ERR_NULL;
    if (!isfinite(f) || !isfinite(cx) || !isfinite(cy)) return EPR_ERR_NOT_FINITE;
    if (f <= 0.0) return EPR_ERR_ARG;
    epr_k_m3_intrinsics(f, cx, cy, K->m);
    return EPR_OK;
}

epr_status epr_rotation_rodrigues(const epr_vec3 *axis, double theta, epr_mat3 *R)
{
    epr_vec3 n;
    epr_status st;
    if (!axis || !R) return EPR_ERR_NULL;
    if (!epr_k_all_finite(axis->v, 3) || !isfinite(theta)) return EPR_ERR_NOT_FINITE;
    st = epr_vec3_normalize(axis, &n);
    if (st != EPR_OK) return st;
    epr_k_rot_axis_angle(n.v, theta, R->m);
    return EPR_OK;
}

epr_status epr_rotation_axis_angle(const epr_mat3 *R, epr_vec3 *axis, double *theta)
{
    const double *r;
    double v[3], n[3], s, c, t, len;
    int i;
    if (!R || !axis || !theta) return EPR_ERR_NULL;
    r = R->m;
    if (!epr_k_all_finite(r, 9)) return EPR_ERR_NOT_FINITE;
    if (!is_rotation(r)) return EPR_ERR_NOT_ROTATION;

    /* Skew part: (R - R^T)/2 = sin(theta) [n]x, so v = sin(theta) n. */
    v[0] = 0.5 * (r[7] - r[5]);
    v[1] = 0.5 * (r[2] - r[6]);
    v[2] = 0.5 * (r[3] - r[1]);
    c = 0.5 * (r[0] + r[4] + r[8] - 1.0);
    s = epr_k_v3_len(v);

    if (c >= 0.0) {
        /* theta <= pi/2: sin(theta) is at least as well conditioned as cos. */
        t = atan2(s, c);
        if (s == 0.0) {
            n[0] = 0.0; n[1] = 0.0; n[2] = 1.0;
            t = 0.0;
        } else {
            for (i = 0; i < 3; i++) n[i] = v[i] / s;
        }
    } else {
        /* theta > pi/2: sin(theta) -> 0 near pi, so take the axis from the
         * symmetric part B = (R + R^T)/2 - cos(theta) I = (1 - cos) n n^T,
         * using its largest column; the sign comes from the skew part. */
        double b[9];
        int j, best = 0;
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++)
                b[3 * i + j] = 0.5 * (r[3 * i + j] + r[3 * j + i]) - (i == j ? c : 0.0);
        for (i = 1; i < 3; i++)
            if (b[4 * i] > b[4 * best]) best = i;
        for (i = 0; i < 3; i++) n[i] = b[3 * i + best];
        len = epr_k_v3_len(n);
        /* len >= (1 - c)/3 > 1/3 here, never zero. */
        for (i = 0; i < 3; i++) n[i] /= len;
        /* Projecting the skew part on the axis gives a signed sine. */
        s = epr_k_v3_dot(v, n);
        if (s < 0.0) {
            for (i = 0; i < 3; i++) n[i] = -n[i];
            s = -s;
        }
        t = atan2(s, c);
    }
    for (i = 0; i < 3; i++) axis->v[i] = n[i];
    *theta = t;
    return EPR_OK;
}

epr_status epr_rotation_homography(const epr_mat3 *K, const epr_mat3 *R, epr_mat3 *M)
{
    epr_mat3 Ki, t;
    epr_status st;
    if (!K || !R || !M) return EPR_ERR_NULL;
    if (!epr_k_all_finite(K->m, 9) || !epr_k_all_finite(R->m, 9)) return EPR_ERR_NOT_FINITE;
    st = epr_mat3_inverse(K, &Ki);
    if (st != EPR_OK) return st;
    st = epr_mat3_mul(R, &Ki, &t);
    if (st != EPR_OK) return st;
    return epr_mat3_mul(K, &t, M);
}

/* Axis-angle of R = K^-1 (M / cbrt det M) K. The det normalisation
 * (property 2) is applied to the similar matrix K^-1 M K, which has the same
 * det: its entries are all of one magnitude, whereas M's span ~8 orders
 * (1e-4 .. 1e4 for f ~ 1e3 px), which a max-entry-relative singularity test
 * would wrongly flag. */
static epr_status homography_rotation(const epr_mat3 *M, const epr_mat3 *K,
                                      epr_vec3 *axis, double *theta)
{
    epr_mat3 Ki, t, Q, R;
    epr_status st;
    if (!epr_k_all_finite(M->m, 9) || !epr_k_all_finite(K->m, 9)) return EPR_ERR_NOT_FINITE;
    st = epr_mat3_inverse(K, &Ki);
    if (st != EPR_OK) return st;
    st = epr_mat3_mul(M, K, &t);
    if (st != EPR_OK) return st;
    st = epr_mat3_mul(&Ki, &t, &Q);
    if (st != EPR_OK) return st;
    /* cbrt of a negative det is negative, so the sign of the unknown scale
     * is fixed too: det(R) = +1. */
    st = epr_mat3_normalize_det(&Q, &R);
    if (st != EPR_OK) return st;
    return epr_rotation_axis_angle(&R, axis, theta);
}

epr_status epr_rotation_homography_axis_angle(const epr_mat3 *M, const epr_mat3 *K,
                                              epr_vec3 *axis, double *theta)
{
    epr_vec3 n;
    double t;
    epr_status st;
    if (!M || !K || !axis || !theta) return EPR_ERR_NULL;
    st = homography_rotation(M, K, &n, &t);
    if (st != EPR_OK) return st;
    *axis = n;
    *theta = t;
    return EPR_OK;
}

epr_status epr_rotation_power(const epr_mat3 *M, const epr_mat3 *K, double s, epr_mat3 *Ms)
{
    epr_vec3 n;
    epr_mat3 Rs;
    double t;
    epr_status st;
    if (!M || !K || !Ms) return EPR_ERR_NULL;
    if (!isfinite(s)) return EPR_ERR_NOT_FINITE;
    st = homography_rotation(M, K, &n, &t);
    if (st != EPR_OK) return st;
    epr_k_rot_axis_angle(n.v, s * t, Rs.m);
    return epr_rotation_homography(K, &Rs, Ms);
}

epr_status epr_rotation_reproject(const epr_mat3 *K0, const epr_mat3 *R0,
                                  const epr_mat3 *K1, const epr_mat3 *R1,
                                  epr_mat3 *M)
{
    epr_mat3 K1i, R1t, t, u;
    epr_status st;
    if (!K0 || !R0 || !K1 || !R1 || !M) return EPR_ERR_NULL;
    if (!epr_k_all_finite(K0->m, 9) || !epr_k_all_finite(R0->m, 9) ||
        !epr_k_all_finite(K1->m, 9) || !epr_k_all_finite(R1->m, 9)) return EPR_ERR_NOT_FINITE;
    if (!is_rotation(R0->m) || !is_rotation(R1->m)) return EPR_ERR_NOT_ROTATION;
    st = epr_mat3_inverse(K1, &K1i);
    if (st != EPR_OK) return st;
    /* K0 must be invertible too, or the result is no homography. */
    st = epr_mat3_inverse(K0, &t);
    if (st != EPR_OK) return st;
    st = epr_mat3_transpose(R1, &R1t);
    if (st != EPR_OK) return st;
    st = epr_mat3_mul(&R1t, &K1i, &t);
    if (st != EPR_OK) return st;
    st = epr_mat3_mul(R0, &t, &u);
    if (st != EPR_OK) return st;
    return epr_mat3_mul(K0, &u, M);
}

epr_status epr_rotation_rectify_calibrated(const epr_mat3 *K0, const epr_mat3 *R0, const epr_vec3 *C0,
                                           const epr_mat3 *K1, const epr_mat3 *R1, const epr_vec3 *C1,
                                           const epr_mat3 *Knew,
                                           epr_mat3 *H0, epr_mat3 *H1, epr_mat3 *R)
{
    epr_vec3 base, r1, k, r2, r3;
    epr_mat3 Rc, h0, h1, Kn, tmp;
    double blen, cscale, c0n, c1n, sinang;
    int i;
    epr_status st;
    if (!K0 || !R0 || !C0 || !K1 || !R1 || !C1 || !H0 || !H1) return EPR_ERR_NULL;
    if (!epr_k_all_finite(K0->m, 9) || !epr_k_all_finite(R0->m, 9) || !epr_k_all_finite(C0->v, 3) ||
        !epr_k_all_finite(K1->m, 9) || !epr_k_all_finite(R1->m, 9) || !epr_k_all_finite(C1->v, 3))
        return EPR_ERR_NOT_FINITE;
    Kn = Knew ? *Knew : *K0;
    if (!epr_k_all_finite(Kn.m, 9)) return EPR_ERR_NOT_FINITE;
    if (!is_rotation(R0->m) || !is_rotation(R1->m)) return EPR_ERR_NOT_ROTATION;
    st = epr_mat3_inverse(&Kn, &tmp);   /* Knew must be invertible */
    if (st != EPR_OK) return st;

    for (i = 0; i < 3; i++) base.v[i] = C1->v[i] - C0->v[i];
    if (!epr_k_all_finite(base.v, 3)) return EPR_ERR_NOT_FINITE;
    st = epr_vec3_norm(&base, &blen);
    if (st != EPR_OK) return st;
    st = epr_vec3_norm(C0, &c0n);
    if (st != EPR_OK) return st;
    st = epr_vec3_norm(C1, &c1n);
    if (st != EPR_OK) return st;
    cscale = c0n > c1n ? c0n : c1n;
    if (blen == 0.0 || blen <= epr_k_baseline_rel * cscale) return EPR_ERR_DEGENERATE;
    for (i = 0; i < 3; i++) r1.v[i] = base.v[i] / blen;
    /* The rows of R0 are camera 0's axes in world coordinates; the optical
     * axis is the third. Renormalised so k x r1 has the sine as its length. */
    for (i = 0; i < 3; i++) k.v[i] = R0->m[6 + i];
    st = epr_vec3_normalize(&k, &k);
    if (st != EPR_OK) return st;
    st = epr_vec3_cross(&k, &r1, &r2);
    if (st != EPR_OK) return st;
    st = epr_vec3_norm(&r2, &sinang);
    if (st != EPR_OK) return st;
    if (sinang <= k_parallel_sin) return EPR_ERR_DEGENERATE;
    /* k is not orthogonal to r1 in general: r2 must be normalised. */
    for (i = 0; i < 3; i++) r2.v[i] /= sinang;
    st = epr_vec3_cross(&r1, &r2, &r3);
    if (st != EPR_OK) return st;
    for (i = 0; i < 3; i++) {
        Rc.m[i] = r1.v[i];
        Rc.m[3 + i] = r2.v[i];
        Rc.m[6 + i] = r3.v[i];
    }
    /* H_i = Knew R R_i^T K_i^-1: the 2.1 reprojection onto the common plane. */
    st = epr_rotation_reproject(&Kn, &Rc, K0, R0, &h0);
    if (st != EPR_OK) return st;
    st = epr_rotation_reproject(&Kn, &Rc, K1, R1, &h1);
    if (st != EPR_OK) return st;
    *H0 = h0;
    *H1 = h1;
    if (R) *R = Rc;
    return EPR_OK;
}
