/* lens.h: lens models, distortion and its inverse, fold checks. The
 * arithmetic is kernel/lens.h; this file validates and composes. */
#include <math.h>
#include <stddef.h>

#include "epirect/lens.h"
#include "kernel/lens.h"
#include "kernel/mat3.h"

static int lens_ok(const epr_lens *L)
{
    if ((unsigned)L->model > (unsigned)EPR_LENS_FISHEYE) return 0;  /* negative values wrap above */
    return L->r_valid > 0.0 && L->r_valid <= EPR_LENS_R_MAX && L->rd_valid > 0.0;
}

/* NOT_FINITE / ARG for a lens that epr_lens_init did not build. */
static epr_status check_lens(const epr_lens *L)
{
    if (!epr_k_all_finite(L->k, 8) || !isfinite(L->r_valid) || !isfinite(L->rd_valid))
        return EPR_ERR_NOT_FINITE;
    return lens_ok(L) ? EPR_OK : EPR_ERR_ARG;
}

static epr_status check_K(const epr_mat3 *K)
{
    if (!epr_k_all_finite(K->m, 9)) return EPR_ERR_NOT_FINITE;
    if (K->m[3] != 0.0 || K->m[6] != 0.0 || K->m[7] != 0.0 || K->m[8] != 1.0) return EPR_ERR_ARG;
    return (K->m[0] > 0.0 && K->m[4] > 0.0) ? EPR_OK : EPR_ERR_ARG;
}

static epr_status check_lens_K(const epr_lens *L, const epr_mat3 *K)
{
    epr_status st = check_lens(L);
    return st != EPR_OK ? st : check_K(K);
}

static void to_norm(const epr_mat3 *K, double u, double v, double *x, double *y)
{
    double yy = (v - K->m[5]) / K->m[4];
    *x = (u - K->m[2] - K->m[1] * yy) / K->m[0];
    *y = yy;
}

static void to_pixel(const epr_mat3 *K, double x, double y, double *u, double *v)
{
    *u = K->m[0] * x + K->m[1] * y + K->m[2];
    *v = K->m[4] * y + K->m[5];
}

epr_status epr_lens_init(epr_lens_model model, const double *coeffs, int n, epr_lens *lens)
{
    epr_lens L;
    int i;
    if (!lens || (n > 0 && !coeffs)) return EPR_ERR_NULL;
    if ((unsigned)model > (unsigned)EPR_LENS_FISHEYE) return EPR_ERR_ARG;
    if ((model == EPR_LENS_NONE && n != 0) || (model == EPR_LENS_BROWN && n != 4 && n != 5) ||
        (model == EPR_LENS_RATIONAL && n != 8) || (model == EPR_LENS_FISHEYE && n != 4))
        return EPR_ERR_SIZE;
    if (!epr_k_all_finite(coeffs, n)) return EPR_ERR_NOT_FINITE;
    L.model = model;
    for (i = 0; i < 8; i++) L.k[i] = i < n ? coeffs[i] : 0.0;
    if (model == EPR_LENS_FISHEYE) {
        double th = epr_k_lens_fold_radius((int)model, L.k, EPR_LENS_R_MAX);
        double rv = epr_k_tan(th);
        /* no fold: the whole field, not tan(atan(r_max)) rounded */
        L.r_valid = (rv < EPR_LENS_R_MAX && th < epr_k_atan(EPR_LENS_R_MAX)) ? rv : EPR_LENS_R_MAX;
        L.rd_valid = epr_k_lens_thd(L.k, th, NULL);
    } else {
        L.r_valid = epr_k_lens_fold_radius((int)model, L.k, EPR_LENS_R_MAX);
        L.rd_valid = epr_k_lens_radial((int)model, L.k, L.r_valid, NULL);
    }
    *lens = L;
    return EPR_OK;
}

epr_status epr_lens_distort(const epr_lens *lens, double x, double y, double *xd, double *yd)
{
    double a, b;
    epr_status st;
    if (!lens || !xd || !yd) return EPR_ERR_NULL;
    st = check_lens(lens);
    if (st != EPR_OK) return st;
    if (!isfinite(x) || !isfinite(y)) return EPR_ERR_NOT_FINITE;
    if (!(sqrt(x * x + y * y) <= lens->r_valid)) return EPR_ERR_LENS_FOLD;
    epr_k_lens_distort((int)lens->model, lens->k, x, y, &a, &b, NULL);
    if (!isfinite(a) || !isfinite(b)) return EPR_ERR_NOT_FINITE;
    *xd = a;
    *yd = b;
    return EPR_OK;
}

/* Solve g(r) = rd for r in [0, hi] where the radial map g is strictly
 * increasing and g(hi) >= rd: Newton, falling back to bisection whenever a
 * step would leave the bracket. */
static double radial_solve(int model, const double *k, double rd, double hi, double tol, int *it)
{
    double lo = 0.0, r = rd < hi ? rd : hi;
    int i;
    for (i = 0; i < 200; i++) {
        double dg, f = epr_k_lens_radial(model, k, r, &dg) - rd, nr;
        if (fabs(f) <= tol) break;
        if (f > 0.0) hi = r;
        else lo = r;
        nr = dg > 0.0 ? r - f / dg : lo;
        if (!(nr > lo && nr < hi)) nr = 0.5 * (lo + hi);
        if (nr == r) break;
        r = nr;
    }
    *it += i;
    return r;
}

/* max |distort(x, y) - (xd, yd)|, and the residual vector in f. */
static double residual(const epr_lens *L, double x, double y, double xd, double yd, double *f, double *J)
{
    double a, b;
    epr_k_lens_distort((int)L->model, L->k, x, y, &a, &b, J);
    f[0] = a - xd;
    f[1] = b - yd;
    return fabs(f[0]) > fabs(f[1]) ? fabs(f[0]) : fabs(f[1]);
}

/* Newton on the full (tangential) model from (x, y); 1 when the tolerance
 * is met inside the valid field. */
static int newton2(const epr_lens *L, double xd, double yd, double tol, double *x, double *y, int *it)
{
    double f[2], J[4] = {1.0, 0.0, 0.0, 1.0};
    int i;
    for (i = 0; i <= EPR_LENS_UNDISTORT_MAX_ITER; i++) {
        double e = residual(L, *x, *y, xd, yd, f, J), det;
        if (!(sqrt(*x * *x + *y * *y) <= L->r_valid) || !isfinite(e)) return 0;
        if (e <= tol) return 1;
        if (i == EPR_LENS_UNDISTORT_MAX_ITER) return 0;
        det = J[0] * J[3] - J[1] * J[2];
        if (!(det > 0.0)) return 0;   /* the map folds here */
        *x -= (J[3] * f[0] - J[1] * f[1]) / det;
        *y -= (J[0] * f[1] - J[2] * f[0]) / det;
        (*it)++;
    }
    return 0;
}

epr_status epr_lens_undistort(const epr_lens *lens, double xd, double yd, double *x, double *y,
                              int *iterations)
{
    double rd, tol, r, f[2], ux, uy;
    int it = 0, radial;
    epr_status st;
    if (!lens || !x || !y) return EPR_ERR_NULL;
    st = check_lens(lens);
    if (st != EPR_OK) return st;
    if (!isfinite(xd) || !isfinite(yd)) return EPR_ERR_NOT_FINITE;
    radial = lens->model == EPR_LENS_FISHEYE || (lens->k[2] == 0.0 && lens->k[3] == 0.0);
    rd = sqrt(xd * xd + yd * yd);
    tol = EPR_LENS_UNDISTORT_TOL * (fabs(xd) > fabs(yd) ? (fabs(xd) > 1.0 ? fabs(xd) : 1.0)
                                                        : (fabs(yd) > 1.0 ? fabs(yd) : 1.0));
    if (!isfinite(rd) || (radial && rd > lens->rd_valid)) return EPR_ERR_NO_CONVERGENCE;
    if (lens->model == EPR_LENS_FISHEYE) {
        double th = radial_solve((int)lens->model, lens->k, rd, epr_k_atan(lens->r_valid), 0.25 * tol, &it);
        r = epr_k_tan(th);
        if (r > lens->r_valid) r = lens->r_valid;   /* tan(atan(r_valid)) may round up */
    } else {
        r = radial_solve((int)lens->model, lens->k, rd < lens->rd_valid ? rd : lens->rd_valid,
                         lens->r_valid, 0.25 * tol, &it);
    }
    ux = rd > 0.0 ? xd * (r / rd) : 0.0;
    uy = rd > 0.0 ? yd * (r / rd) : 0.0;
    if (radial) {
        if (!(residual(lens, ux, uy, xd, yd, f, NULL) <= tol) || !(r <= lens->r_valid))
            return EPR_ERR_NO_CONVERGENCE;
    } else if (!newton2(lens, xd, yd, tol, &ux, &uy, &it)) {
        return EPR_ERR_NO_CONVERGENCE;
    }
    *x = ux;
    *y = uy;
    if (iterations) *iterations = it;
    return EPR_OK;
}

/* Pixel -> normalised -> distort (or undistort) -> pixel, the same K. */
static epr_status pixel_map(const epr_lens *lens, const epr_mat3 *K, double u, double v,
                            double *ou, double *ov, int inverse)
{
    double x, y, a, b;
    epr_status st;
    if (!lens || !K || !ou || !ov) return EPR_ERR_NULL;
    st = check_lens_K(lens, K);
    if (st != EPR_OK) return st;
    if (!isfinite(u) || !isfinite(v)) return EPR_ERR_NOT_FINITE;
    to_norm(K, u, v, &x, &y);
    st = inverse ? epr_lens_undistort(lens, x, y, &x, &y, NULL) : epr_lens_distort(lens, x, y, &x, &y);
    if (st != EPR_OK) return st;
    to_pixel(K, x, y, &a, &b);
    if (!isfinite(a) || !isfinite(b)) return EPR_ERR_NOT_FINITE;
    *ou = a;
    *ov = b;
    return EPR_OK;
}

epr_status epr_lens_distort_pixel(const epr_lens *lens, const epr_mat3 *K, double u, double v,
                                  double *ud, double *vd)
{
    return pixel_map(lens, K, u, v, ud, vd, 0);
}

epr_status epr_lens_undistort_pixel(const epr_lens *lens, const epr_mat3 *K, double ud, double vd,
                                    double *u, double *v)
{
    return pixel_map(lens, K, ud, vd, u, v, 1);
}

epr_status epr_lens_project(const epr_lens *lens, const epr_mat3 *K, const epr_vec3 *ray,
                            double *ud, double *vd)
{
    double x, y, a, b;
    epr_status st;
    if (!lens || !K || !ray || !ud || !vd) return EPR_ERR_NULL;
    st = check_lens_K(lens, K);
    if (st != EPR_OK) return st;
    if (!epr_k_all_finite(ray->v, 3)) return EPR_ERR_NOT_FINITE;
    if (!(ray->v[2] > 0.0)) return EPR_ERR_LENS_FOLD;
    x = ray->v[0] / ray->v[2];
    y = ray->v[1] / ray->v[2];
    if (!isfinite(x) || !isfinite(y)) return EPR_ERR_LENS_FOLD;
    st = epr_lens_distort(lens, x, y, &x, &y);
    if (st != EPR_OK) return st;
    to_pixel(K, x, y, &a, &b);
    if (!isfinite(a) || !isfinite(b)) return EPR_ERR_NOT_FINITE;
    *ud = a;
    *vd = b;
    return EPR_OK;
}

epr_status epr_lens_ray(const epr_lens *lens, const epr_mat3 *K, double ud, double vd, epr_vec3 *ray)
{
    double x, y;
    epr_status st;
    if (!lens || !K || !ray) return EPR_ERR_NULL;
    st = check_lens_K(lens, K);
    if (st != EPR_OK) return st;
    if (!isfinite(ud) || !isfinite(vd)) return EPR_ERR_NOT_FINITE;
    to_norm(K, ud, vd, &x, &y);
    st = epr_lens_undistort(lens, x, y, &x, &y, NULL);
    if (st != EPR_OK) return st;
    ray->v[0] = x;
    ray->v[1] = y;
    ray->v[2] = 1.0;
    return EPR_OK;
}

epr_status epr_lens_check_radius(const epr_lens *lens, double r)
{
    epr_status st;
    if (!lens) return EPR_ERR_NULL;
    st = check_lens(lens);
    if (st != EPR_OK) return st;
    if (!isfinite(r)) return EPR_ERR_NOT_FINITE;
    if (r < 0.0) return EPR_ERR_ARG;
    return r <= lens->r_valid ? EPR_OK : EPR_ERR_LENS_FOLD;
}

epr_status epr_lens_check_field(const epr_lens *lens, const epr_mat3 *K, int width, int height)
{
    int i;
    epr_status st;
    if (!lens || !K) return EPR_ERR_NULL;
    st = check_lens_K(lens, K);
    if (st != EPR_OK) return st;
    if (width < 1 || height < 1 || width > 1000000 || height > 1000000) return EPR_ERR_SIZE;
    /* K^-1 is affine, the radius convex: the farthest point is a corner. */
    for (i = 0; i < 4; i++) {
        double x, y;
        to_norm(K, (i & 1) ? (double)(width - 1) : 0.0, (i & 2) ? (double)(height - 1) : 0.0, &x, &y);
        if (!(sqrt(x * x + y * y) < lens->rd_valid)) return EPR_ERR_LENS_FOLD;
    }
    return EPR_OK;
}
