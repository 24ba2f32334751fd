/* kernel/rotation.h: the Rodrigues exponential map (internal, unchecked).
 *
 * R = exp(theta [n]_x) = I + sin(theta) [n]_x + (1 - cos(theta)) [n]_x^2
 * for a unit axis n. epr_k_rot_axis_sc is the one formula, its diagonal
 * written as 1 - C (sum of the other two squares) so that R is exactly I
 * for theta == 0; epr_k_rot_exp_cos (below) is the F refinement's form.
 */
#ifndef EPR_KERNEL_ROTATION_H
#define EPR_KERNEL_ROTATION_H

/* R from a unit axis n, s = sin(theta) and C = 1 - cos(theta). */
void epr_k_rot_axis_sc(const double *n, double s, double C, double *R);

/* R about the unit axis n by theta. 1 - cos(theta) is taken as
 * 2 sin^2(theta/2) so tiny angles keep their relative accuracy. */
void epr_k_rot_axis_angle(const double *n, double theta, double *R);

/* R = exp([w]_x), the rotation by |w| about w / |w|; exactly I when
 * |w| < 1e-300 (no axis is needed there). */
void epr_k_rot_exp(const double *w, double *R);

/* exp([w]_x) in the form cos(t) I + (1 - cos t) k k^T + sin(t) [k]_x
 * (t = |w|, k = w / t), and I + [w]_x (first order) when t < 1e-300.
 * The same rotation as epr_k_rot_exp up to rounding; the F refinement's
 * steps use this form. (Its Levenberg-Marquardt path amplifies the
 * last-bit differences: moving it to epr_k_rot_exp changes the refined F
 * by up to 3e-10 relative and, through the ill-conditioned free-focal
 * rectification of a forward-motion pair, the focal by up to 17%.) */
void epr_k_rot_exp_cos(const double *w, double *R);

#endif
