/* kernel/sampson.h: the Sampson distance of a match (x0, y0) <-> (x1, y1)
 * under a 3x3 F (internal, unchecked).
 *
 * Terms: a = F x0 (the epipolar line of x0 in image 1), b0, b1 = the first
 * two entries of F^T x1, e = x1^T F x0. The distance is |e| / sqrt(den) with
 * den = a0^2 + a1^2 + b0^2 + b1^2, or, when the coordinates are Hartley-
 * normalised (x_n = s (x - c)) but the distance is wanted in pixels,
 * den = w1 (a0^2 + a1^2) + w0 (b0^2 + b1^2) with w_i = s_i^2.
 *
 * Convention for a vanishing denominator (both points on the epipoles):
 *   squared distance: 0 if e == 0 (an exact fit), else +Inf;
 *   signed residual:  not defined; the function returns 0 (failure) and the
 *                     caller decides (skip the match, or refuse the model);
 *   inlier:           never (an inlier's signed residual must be defined):
 *                     inlier tests and truncated costs take epr_k_sampson2_inl.
 * The terms are linear in F, so the terms of a derivative dF are the
 * derivatives of the terms.
 */
#ifndef EPR_KERNEL_SAMPSON_H
#define EPR_KERNEL_SAMPSON_H

#include <math.h>

typedef struct epr_k_epi { double a0, a1, a2, b0, b1, e; } epr_k_epi;

/* The terms of the homogeneous match (x0, y0, z0) <-> (x1, y1, z1) under F.
 * By value from locals: stores through a pointer could alias F and force
 * reloads in hot loops. */
static inline epr_k_epi epr_k_epi_terms_h(const double *F, double x0, double y0, double z0,
                                          double x1, double y1, double z1)
{
    epr_k_epi t;
    double a0 = F[0] * x0 + F[1] * y0 + F[2] * z0;
    double a1 = F[3] * x0 + F[4] * y0 + F[5] * z0;
    double a2 = F[6] * x0 + F[7] * y0 + F[8] * z0;
    t.b0 = F[0] * x1 + F[3] * y1 + F[6] * z1;
    t.b1 = F[1] * x1 + F[4] * y1 + F[7] * z1;
    t.a0 = a0;
    t.a1 = a1;
    t.a2 = a2;
    t.e = x1 * a0 + y1 * a1 + z1 * a2;
    return t;
}

/* The terms of the match (x0, y0) <-> (x1, y1) under F (z = 1: the
 * products by 1 are exact, so these are bit for bit the affine sums). */
static inline epr_k_epi epr_k_epi_terms(const double *F, double x0, double y0,
                                        double x1, double y1)
{
    return epr_k_epi_terms_h(F, x0, y0, 1.0, x1, y1, 1.0);
}

/* The denominator in the coordinates of the terms. */
static inline double epr_k_epi_den(const epr_k_epi *t)
{
    return t->a0 * t->a0 + t->a1 * t->a1 + t->b0 * t->b0 + t->b1 * t->b1;
}

/* The pixel denominator of terms taken in normalised coordinates. */
static inline double epr_k_epi_den_w(const epr_k_epi *t, double w0, double w1)
{
    return w1 * (t->a0 * t->a0 + t->a1 * t->a1) + w0 * (t->b0 * t->b0 + t->b1 * t->b1);
}

/* Squared Sampson distance e^2 / den (convention above for den <= 0). */
static inline double epr_k_sampson2(double e, double den)
{
    if (den > 0.0) return e * e / den;
    return e == 0.0 ? 0.0 : HUGE_VAL;
}

/* Signed residual *r = e / sqrt(den) (its square is the squared distance),
 * and *sd = sqrt(den) unless sd is NULL (the Jacobian needs it). Returns 1,
 * or 0 with *r and *sd untouched when den is not positive. */
static inline int epr_k_sampson_signed(double e, double den, double *r, double *sd)
{
    double q;
    if (!(den > 0.0)) return 0;
    q = sqrt(den);
    *r = e / q;
    if (sd) *sd = q;
    return 1;
}

/* Derivative of the signed residual r = t.e / sd (sd = sqrt(den), den the
 * weighted denominator of t) along a change dF of F whose terms at the same
 * match are d. */
static inline double epr_k_sampson_signed_deriv(const epr_k_epi *t, const epr_k_epi *d,
                                                double w0, double w1, double den,
                                                double sd, double r)
{
    double dden = 2.0 * (w1 * (t->a0 * d->a0 + t->a1 * d->a1) + w0 * (t->b0 * d->b0 + t->b1 * d->b1));
    return d->e / sd - 0.5 * r * dden / den;
}

/* The derivatives J[k] of the signed residual along 8 changes of F at
 * once, change k given as column k of dFt (dFt[j][k]: its entry j), at
 * the match (x0, y0) <-> (x1, y1) with terms t: each J[k] is bit for bit
 * epr_k_sampson_signed_deriv of the terms of change k (the same operations
 * in the same order), the layout only lets the loop over k vectorise. */
static inline void epr_k_sampson_signed_grad8(const epr_k_epi *t, const double dFt[9][8],
                                              double x0, double y0, double x1, double y1,
                                              double w0, double w1, double den, double sd,
                                              double r, double *restrict J)
{
    int k;
    for (k = 0; k < 8; k++) {
        /* epr_k_epi_terms with z = 1 (the products by 1 are exact) */
        epr_k_epi d;
        d.a0 = dFt[0][k] * x0 + dFt[1][k] * y0 + dFt[2][k];
        d.a1 = dFt[3][k] * x0 + dFt[4][k] * y0 + dFt[5][k];
        d.a2 = dFt[6][k] * x0 + dFt[7][k] * y0 + dFt[8][k];
        d.b0 = dFt[0][k] * x1 + dFt[3][k] * y1 + dFt[6][k];
        d.b1 = dFt[1][k] * x1 + dFt[4][k] * y1 + dFt[7][k];
        d.e = x1 * d.a0 + y1 * d.a1 + d.a2;
        J[k] = epr_k_sampson_signed_deriv(t, &d, w0, w1, den, sd, r);
    }
}

/* Squared distance for an inlier test: e^2 / den, +Inf when den is not
 * positive (convention above), so no threshold admits such a match. */
static inline double epr_k_sampson2_inl(double e, double den)
{
    return den > 0.0 ? e * e / den : HUGE_VAL;
}

#endif
