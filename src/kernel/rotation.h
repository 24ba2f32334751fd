/* kernel/rotation.h: the Rodrigues exponential map (internal, unchecked).
 *
 * R = exp(theta [n]_x) = I + sin(theta) [n]_x + (1 - cos(theta)) [n]_x^2
 * for a unit axis n, written with the diagonal as 1 - C (sum of the other
 * two squares) so that R stays exactly I for theta == 0.
 */
#ifndef EPR_KERNEL_ROTATION_H
#define EPR_KERNEL_ROTATION_H

#include <math.h>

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

#endif
