/* kernel/rotation.h: the Rodrigues exponential map (internal, unchecked).
 *
 * R = exp(theta [n]_x) = I + sin(theta) [n]_x + (1 - cos(theta)) [n]_x^2
 * for a unit axis n. epr_k_rot_axis_sc is the one formula, its diagonal
 * written as 1 - C (sum of the other two squares) so that R is exactly I
 * for theta == 0; epr_k_rot_exp_cos (below) is the F refinement's form.
 */
#ifndef EPR_KERNEL_ROTATION_H
#define EPR_KERNEL_ROTATION_H

#include <math.h>
#include "mat3.h"

/* R from a unit axis n, s = sin(theta) and C = 1 - cos(theta). */
static inline void epr_k_rot_axis_sc(const double *n, double s, double C, double *R)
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

/* R about the unit axis n by theta. 1 - cos(theta) is taken as
 * 2 sin^2(theta/2) so tiny angles keep their relative accuracy. */
static inline void epr_k_rot_axis_angle(const double *n, double theta, double *R)
{
    double h = sin(0.5 * theta);
    epr_k_rot_axis_sc(n, sin(theta), 2.0 * h * h, R);
}

/* R = exp([w]_x), the rotation by |w| about w / |w|; exactly I when
 * |w| < 1e-300 (no axis is needed there). */
static inline void epr_k_rot_exp(const double *w, double *R)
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

/* exp([w]_x) in the form cos(t) I + (1 - cos t) k k^T + sin(t) [k]_x
 * (t = |w|, k = w / t), and I + [w]_x (first order) when t < 1e-300.
 * The same rotation as epr_k_rot_exp up to rounding; the F refinement's
 * steps use this form. (Its Levenberg-Marquardt path amplifies the
 * last-bit differences: moving it to epr_k_rot_exp changes the refined F
 * by up to 3e-10 relative and, through the ill-conditioned free-focal
 * rectification of a forward-motion pair, the focal by up to 17%.) */
static inline void epr_k_rot_exp_cos(const double *w, double *R)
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

#endif
