/* kernel/lens.c: the lens kernels that are not inlined: the library's own
 * atan and tan (so that the fisheye model gives the same bits on every
 * target, which libm does not promise) and the fold search. */
#include <math.h>

#include "kernel/lens.h"

/* pi/2 split into a double and its remainder, for pi/2 - t near pi/2. */
static const double k_pio2_hi = 1.57079632679489655800e+00;
static const double k_pio2_lo = 6.12323399573676603587e-17;

/* atan(z) for |z| <= 0.2 by its Taylor series: 13 terms leave < 1e-19. */
static double atan_small(double z)
{
    double z2 = z * z, s = 0.0;
    int j;
    for (j = 12; j >= 0; j--) s = 1.0 / (double)(2 * j + 1) - z2 * s;
    return z * s;
}

double epr_k_atan(double x)
{
    double a = fabs(x), r;
    int inv = a > 1.0, i;
    if (inv) a = 1.0 / a;
    /* Two half-angle steps, atan(a) = 2 atan(a / (1 + sqrt(1 + a^2))),
     * take a <= 1 below tan(pi/16) < 0.2. */
    for (i = 0; i < 2; i++) a = a / (1.0 + sqrt(1.0 + a * a));
    r = 4.0 * atan_small(a);
    if (inv) r = (k_pio2_hi - r) + k_pio2_lo;
    return x < 0.0 ? -r : r;
}

/* tan(t) for 0 <= t <= pi/4 as sin/cos by their Taylor series (t^2 <= 0.62:
 * 12 terms leave < 1e-20 relative). */
static double tan_small(double t)
{
    double t2 = t * t, s = 0.0, c = 0.0;
    int j;
    for (j = 12; j >= 1; j--) {
        s = 1.0 - t2 * s / (double)((2 * j) * (2 * j + 1));
        c = 1.0 - t2 * c / (double)((2 * j - 1) * (2 * j));
    }
    return t * s / c;
}

double epr_k_tan(double t)
{
    double a = fabs(t), r;
    if (a > 0.5 * k_pio2_hi) r = 1.0 / tan_small((k_pio2_hi - a) + k_pio2_lo);
    else r = tan_small(a);
    return t < 0.0 ? -r : r;
}

/* Polynomial helpers on coefficients c[0..n) in t >= 0. */
static double poly(const double *c, int n, double t)
{
    double v = 0.0;
    int j;
    for (j = n - 1; j >= 0; j--) v = v * t + c[j];
    return v;
}

/* sum |c_j| t^j: the scale of the terms, for a relative zero test. */
static double poly_abs(const double *c, int n, double t)
{
    double v = 0.0;
    int j;
    for (j = n - 1; j >= 0; j--) v = v * t + fabs(c[j]);
    return v;
}

/* sum j |c_j| t^(j-1) >= |p'| on [0, t] (t >= 0). */
static double poly_lip(const double *c, int n, double t)
{
    double v = 0.0;
    int j;
    for (j = n - 1; j >= 1; j--) v = v * t + (double)j * fabs(c[j]);
    return v;
}

/* p > 0 on [t, t + h] is proven when p(t) - thr > L(t + h) h. */
static int clear(const double *c, int n, double t, double h)
{
    double p = poly(c, n, t), thr = 1e-9 * poly_abs(c, n, t);
    return p - thr > poly_lip(c, n, t + h) * h;
}

static int positive(const double *c, int n, double t)
{
    return poly(c, n, t) > 1e-9 * poly_abs(c, n, t);
}

/* First t in [0, T] where one of the nq polynomials q[i] (n[i]
 * coefficients) is no longer clearly positive; T if none. Steps double
 * while proven clear, halve otherwise. */
static double first_zero(const double *const *q, const int *n, int nq, double T)
{
    double t = 0.0, h = T / 1024.0;
    long it;
    int i;
    for (it = 0; it < 200000L; it++) {
        for (i = 0; i < nq; i++)
            if (!positive(q[i], n[i], t)) return t;
        if (t >= T) return T;
        if (h > T - t) h = T - t;
        for (i = 0; i < nq; i++)
            while (!clear(q[i], n[i], t, h)) {
                h *= 0.5;
                if (!(t + h > t)) return t;
            }
        t += h;
        h *= 2.0;
    }
    return t;
}

/* o[0..na+nb-1) = a * b */
static void conv(const double *a, int na, const double *b, int nb, double *o)
{
    int i, j;
    for (i = 0; i < na + nb - 1; i++) o[i] = 0.0;
    for (i = 0; i < na; i++)
        for (j = 0; j < nb; j++) o[i + j] += a[i] * b[j];
}

/* Brown/rational, in r: with g = r s(r^2), s = N/D, J = J_rad + J_tan where
 * J_rad has singular values s and g' and |J_tan|_2 <= 12 (|p1| + |p2|) r
 * (each entry <= 6 (|p1| + |p2|) r). So the map is a local diffeomorphism
 * while min(s, g') > 12 (|p1| + |p2|) r and D > 0: as polynomials,
 * g' D^2 - 12 P r D^2, N D - 12 P r D^2 and D. */
static double fold_rational(const double *k, double r_max)
{
    const double A[4] = {1.0, 3.0 * k[0], 5.0 * k[1], 7.0 * k[4]};
    const double N[4] = {1.0, k[0], k[1], k[4]};
    const double E[4] = {0.0, 2.0 * k[5], 4.0 * k[6], 6.0 * k[7]};
    const double Dt[4] = {1.0, k[5], k[6], k[7]};
    double P = 12.0 * (fabs(k[2]) + fabs(k[3])), G[7], H[7], D2[7], Dr[7], q1[14], q2[14];
    const double *q[3];
    int n[3], i, j;
    conv(A, 4, Dt, 4, G);
    conv(N, 4, E, 4, H);
    conv(N, 4, Dt, 4, D2);   /* N D, in t */
    for (i = 0; i < 14; i++) q1[i] = q2[i] = 0.0;
    for (i = 0; i < 7; i++) {
        q1[2 * i] = G[i] - H[i];   /* g' D^2 in t, spread to r */
        q2[2 * i] = D2[i];
    }
    conv(Dt, 4, Dt, 4, D2);      /* D^2, in t */
    for (i = 0; i < 7; i++) {
        q1[2 * i + 1] -= P * D2[i];
        q2[2 * i + 1] -= P * D2[i];
    }
    for (j = 0; j < 7; j++) Dr[j] = (j % 2 == 0) ? Dt[j / 2] : 0.0;
    q[0] = q1; n[0] = 14;
    q[1] = q2; n[1] = 14;
    q[2] = Dr; n[2] = 7;
    return first_zero(q, n, (k[5] != 0.0 || k[6] != 0.0 || k[7] != 0.0) ? 3 : 2, r_max);
}

double epr_k_lens_fold_radius(int model, const double *k, double r_max)
{
    if (model == EPR_K_LENS_NONE) return r_max;
    if (model == EPR_K_LENS_FISHEYE) {
        /* d theta_d / d theta as a polynomial in u = theta^2. */
        const double P[5] = {1.0, 3.0 * k[0], 5.0 * k[1], 7.0 * k[2], 9.0 * k[3]};
        const double *q[1];
        double th_max = epr_k_atan(r_max), T = th_max * th_max, t;
        int n[1];
        q[0] = P;
        n[0] = 5;
        t = first_zero(q, n, 1, T);
        return t >= T ? th_max : sqrt(t);
    }
    return fold_rational(k, r_max);
}
