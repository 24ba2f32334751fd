/* kernel/lens.h: the lens models' arithmetic (internal, unchecked).
 *
 * Model numbers and coefficient order as include/epirect/lens.h
 * (0 none, 1 Brown k1 k2 p1 p2 k3, 2 rational k1 k2 p1 p2 k3 k4 k5 k6,
 * 3 fisheye k1..k4); k[8] holds them, unused ones 0, so the Brown model is
 * the rational one with k4 = k5 = k6 = 0 and is evaluated by the same
 * expressions (same bits). Only +, -, *, / and sqrt, plus epr_k_atan and
 * epr_k_tan below (no libm transcendental): results are identical on every
 * IEEE-754 target. The per-pixel users (remap generators) call these
 * directly; the checked API is src/lens.c.
 */
#ifndef EPR_KERNEL_LENS_H
#define EPR_KERNEL_LENS_H

#include <math.h>
#include <stddef.h>

#define EPR_K_LENS_NONE 0
#define EPR_K_LENS_BROWN 1
#define EPR_K_LENS_RATIONAL 2
#define EPR_K_LENS_FISHEYE 3

/* atan(x), |error| a few ulp, odd; finite x. */
double epr_k_atan(double x);
/* tan(t) for |t| < pi/2, a few ulp (relative), odd. */
double epr_k_tan(double t);

/* Radial factor s(r^2) of the Brown/rational model and, if ds is not NULL,
 * ds/d(r^2). */
static inline double epr_k_lens_s(const double *k, double r2, double *ds)
{
    double r4 = r2 * r2, r6 = r4 * r2;
    double num = 1.0 + k[0] * r2 + k[1] * r4 + k[4] * r6;
    double den, s;
    if (k[5] == 0.0 && k[6] == 0.0 && k[7] == 0.0) {
        /* Brown: den is exactly 1 and num / 1 exactly num (same bits, no
         * division: soft-float targets pay most for it) */
        if (ds) *ds = k[0] + 2.0 * k[1] * r2 + 3.0 * k[4] * r4;
        return num;
    }
    den = 1.0 + k[5] * r2 + k[6] * r4 + k[7] * r6;
    s = num / den;
    if (ds) {
        double dn = k[0] + 2.0 * k[1] * r2 + 3.0 * k[4] * r4;
        double dd = k[5] + 2.0 * k[6] * r2 + 3.0 * k[7] * r4;
        *ds = (dn - s * dd) / den;
    }
    return s;
}

/* Fisheye: theta_d(theta) and, if dd is not NULL, d theta_d / d theta. */
static inline double epr_k_lens_thd(const double *k, double th, double *dd)
{
    double t2 = th * th;
    double p = 1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])));
    if (dd) *dd = 1.0 + t2 * (3.0 * k[0] + t2 * (5.0 * k[1] + t2 * (7.0 * k[2] + t2 * 9.0 * k[3])));
    return th * p;
}

/* The radial map of a model: distorted radius of the ideal radius r
 * (fisheye: theta_d of theta = r, the angle) and, if dg is not NULL, its
 * derivative. */
static inline double epr_k_lens_radial(int model, const double *k, double r, double *dg)
{
    double s, ds;
    if (model == EPR_K_LENS_FISHEYE) return epr_k_lens_thd(k, r, dg);
    if (model == EPR_K_LENS_NONE) {
        if (dg) *dg = 1.0;
        return r;
    }
    s = epr_k_lens_s(k, r * r, &ds);
    if (dg) *dg = s + 2.0 * r * r * ds;
    return r * s;
}

/* Ideal -> distorted normalised point (OpenCV's expressions, in its
 * order). If J is not NULL it receives the Jacobian d(xd, yd)/d(x, y),
 * row-major 2x2 (Brown/rational and none only; the fisheye is inverted
 * radially and never needs it). */
static inline void epr_k_lens_distort(int model, const double *k, double x, double y,
                                      double *xd, double *yd, double *J)
{
    double r2 = x * x + y * y;
    if (model == EPR_K_LENS_FISHEYE) {
        double r = sqrt(r2), f = 1.0;
        if (r > 0.0) f = epr_k_lens_thd(k, epr_k_atan(r), NULL) / r;
        *xd = x * f;
        *yd = y * f;
    } else if (model == EPR_K_LENS_NONE) {
        *xd = x;
        *yd = y;
        if (J) { J[0] = 1.0; J[1] = 0.0; J[2] = 0.0; J[3] = 1.0; }
    } else {
        double ds, s = epr_k_lens_s(k, r2, &ds);
        double p1 = k[2], p2 = k[3], a1 = 2.0 * x * y;
        *xd = x * s + p1 * a1 + p2 * (r2 + 2.0 * x * x);
        *yd = y * s + p1 * (r2 + 2.0 * y * y) + p2 * a1;
        if (J) {
            double c = 2.0 * x * y * ds + 2.0 * p1 * x + 2.0 * p2 * y;
            J[0] = s + 2.0 * x * x * ds + 2.0 * p1 * y + 6.0 * p2 * x;
            J[1] = c;
            J[2] = c;
            J[3] = s + 2.0 * y * y * ds + 6.0 * p1 * y + 2.0 * p2 * x;
        }
    }
}

/* Single precision Brown/rational distortion (the remap's knots on FPUs
 * without double): the expressions of epr_k_lens_distort, in float, no
 * Jacobian. k as floats. */
static inline void epr_k_lens_distort_f(const float *k, float x, float y, float *xd, float *yd)
{
    float r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
    float s = 1.0f + k[0] * r2 + k[1] * r4 + k[4] * r6, a1 = 2.0f * x * y;
    if (k[5] != 0.0f || k[6] != 0.0f || k[7] != 0.0f) s = s / (1.0f + k[5] * r2 + k[6] * r4 + k[7] * r6);
    *xd = x * s + k[2] * a1 + k[3] * (r2 + 2.0f * x * x);
    *yd = y * s + k[2] * (r2 + 2.0f * y * y) + k[3] * a1;
}

/* The valid field of a model (see include/epirect/lens.h): the largest
 * ideal radius r <= r_max (fisheye: angle theta <= atan(r_max)) up to
 * which the radial map's derivative (and the rational denominator) stay
 * positive, proven by Lipschitz steps on their polynomials in r^2. */
double epr_k_lens_fold_radius(int model, const double *k, double r_max);

#endif
