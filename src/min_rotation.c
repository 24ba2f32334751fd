/* min_rotation: the closed-form minimal rotation of section 2.3 (eq. 9-11,
 * homogeneous form of eq. 10) and the in-plane turn that follows it.
 *
 * Sign convention (checked numerically in tests/test_min_rotation.c): with
 * n = (b, -a, 0)/rho, p is orthogonal to n and n x p = (-ac, -bc, rho^2)/rho,
 * so the third component of Rodrigues(n, theta) p is
 * c cos(theta) + rho sin(theta). It vanishes for tan(theta) = -c/rho, i.e.
 * theta = atan(-c/rho): the eq.-10 sign as printed. Negating e negates both
 * n and theta, so the rotation itself does not depend on the sign of e.
 */
#include "epirect/min_rotation.h"
#include "epirect/rotation.h"
#include "kernel/mat3.h"
#include <math.h>
#include <stddef.h>

/* rho <= k_centre_rel |p|: epipole on the principal point. */
static const double k_centre_rel = 1e-12;
static const double k_half_pi = 1.57079632679489661923;

/* Rz(-phi), the turn by -phi about the optical axis. */
static void rot_z_neg(double phi, epr_mat3 *Rz)
{
    double cp = cos(phi), sp = sin(phi);
    Rz->m[0] = cp;  Rz->m[1] = sp;  Rz->m[2] = 0.0;
    Rz->m[3] = -sp; Rz->m[4] = cp;  Rz->m[5] = 0.0;
    Rz->m[6] = 0.0; Rz->m[7] = 0.0; Rz->m[8] = 1.0;
}

epr_status epr_min_rotation_solve(const epr_vec3 *e, const epr_mat3 *K,
                                  epr_min_rotation_result *out)
{
    epr_mat3 Ki, Rmin, Rz, R, M;
    epr_vec3 p, axis, d, me;
    double a, b, c, rho, theta, phi;
    epr_status st;

    if (!e || !K || !out) return EPR_ERR_NULL;
    if (!epr_k_all_finite(e->v, 3) || !epr_k_all_finite(K->m, 9)) return EPR_ERR_NOT_FINITE;
    /* The in-plane turn puts the epipole on the camera x axis; K maps that
     * to the pixel x axis only if its lower triangle is zero. */
    if (K->m[3] != 0.0 || K->m[6] != 0.0 || K->m[7] != 0.0) return EPR_ERR_ARG;
    st = epr_mat3_inverse(K, &Ki);   /* the (relative) singularity test */
    if (st != EPR_OK) return st;
    if (e->v[0] == 0.0 && e->v[1] == 0.0 && e->v[2] == 0.0) return EPR_ERR_SINGULAR;

    /* Only the direction of p matters (theta and the axis are scale-free);
     * normalising keeps huge or tiny homogeneous epipoles in range. */
    /* p = K^-1 e by back-substitution (K is upper triangular): e_x - c_x e_z
     * is then exact when the epipole shares a coordinate with the principal
     * point, which the explicit inverse would blur by an ulp of c_x / f. */
    p.v[2] = e->v[2] / K->m[8];
    p.v[1] = (e->v[1] - K->m[5] * p.v[2]) / K->m[4];
    p.v[0] = (e->v[0] - K->m[1] * p.v[1] - K->m[2] * p.v[2]) / K->m[0];
    if (!epr_k_all_finite(p.v, 3)) return EPR_ERR_NOT_FINITE;
    st = epr_vec3_normalize(&p, &p);
    if (st != EPR_OK) return st;
    a = p.v[0]; b = p.v[1]; c = p.v[2];
    rho = hypot(a, b);
    /* |p| == 1 now, so this is the relative test rho <= 1e-12 |p|. */
    if (!(rho > k_centre_rel)) return EPR_ERR_EPIPOLE_AT_CENTRE;

    /* eq. 11 (a quotient by rho, so the axis is a unit vector) and eq. 10. */
    axis.v[0] = b / rho;
    axis.v[1] = -a / rho;
    axis.v[2] = 0.0;
    theta = atan(-c / rho);
    st = epr_rotation_rodrigues(&axis, theta, &Rmin);   /* eq. 9 */
    if (st != EPR_OK) return st;

    /* Turn about the optical axis so the turned epipole lies on the x axis;
     * phi is reduced to (-pi/2, pi/2] so the image is not turned upside
     * down (the epipole may then land on -x: a point at infinity either way). */
    st = epr_mat3_apply(&Rmin, &p, &d);
    if (st != EPR_OK) return st;
    /* atan of the slope is atan2 already reduced to (-pi/2, pi/2), and odd,
     * so e and -e give bit-identical turns. |d| = 1, so d_x = 0 means a
     * vertical epipolar direction: pi/2. */
    phi = d.v[0] != 0.0 ? atan(d.v[1] / d.v[0]) : k_half_pi;
    /* a slope overflowing to -Inf (or rounding to -pi/2) is vertical too */
    if (phi <= -k_half_pi) phi = k_half_pi;
    rot_z_neg(phi, &Rz);
    st = epr_mat3_mul(&Rz, &Rmin, &R);
    if (st != EPR_OK) return st;
    st = epr_rotation_homography(K, &R, &M);
    if (st != EPR_OK) return st;
    /* e_inf from the rotated direction K R p rather than M e: the same point
     * with one rounding step fewer. */
    st = epr_mat3_apply(&R, &p, &d);
    if (st != EPR_OK) return st;
    st = epr_mat3_apply(K, &d, &me);
    if (st != EPR_OK) return st;
    st = epr_vec3_normalize(&me, &me);
    if (st != EPR_OK) return st;

    out->axis = axis;
    out->theta = theta;
    out->phi = phi;
    out->R_min = Rmin;
    out->R = R;
    out->M = M;
    out->e_inf = me;
    return EPR_OK;
}
