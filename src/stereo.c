/* stereo.h: calibrated rectification with lens distortion. The common
 * orientation comes from epr_rectify_calibrated_pair (section 2.2 or its
 * minimal variant); this file adds the lenses: framing over the undistorted
 * source border, the new cameras, P and Q, and the point maps. */
#include <math.h>
#include <stddef.h>

#include "epirect/stereo.h"
#include "epirect/rectify.h"
#include "epirect/rotation.h"
#include "kernel/mat3.h"

/* Output pixel centres stay this far (output px) inside the inner
 * rectangle at alpha = 0: margin for the border curve between samples. */
static const double k_inner_margin = 0.01;

/* Rectified normalised extents of one image's border. il/ir: largest x of
 * the left edge, smallest of the right; it/ib likewise in y; o*: bounding
 * box of the whole border. */
typedef struct bstat { double il, ir, it, ib, ox0, ox1, oy0, oy1; } bstat;

epr_status epr_stereo_params_default(epr_stereo_params *p)
{
    if (!p) return EPR_ERR_NULL;
    p->alpha = 0.0;
    p->out_width = 0;
    p->out_height = 0;
    p->minimal = true;
    p->zero_disparity = true;
    p->border_step = 1;
    p->epipole_margin = 0.25;
    return EPR_OK;
}

/* Distorted pixel -> rectified normalised point through the turn Rt. */
static epr_status to_rectified(const epr_lens *L, const epr_mat3 *K, const epr_mat3 *Rt,
                               double u, double v, double *x, double *y)
{
    epr_vec3 ray;
    double p[3];
    epr_status st = epr_lens_ray(L, K, u, v, &ray);
    if (st != EPR_OK) return st;
    epr_k_m3_apply(Rt->m, ray.v, p);
    if (!(p[2] > 0.0)) return EPR_ERR_W_SIGN;
    *x = p[0] / p[2];
    *y = p[1] / p[2];
    if (!isfinite(*x) || !isfinite(*y)) return EPR_ERR_W_SIGN;
    return EPR_OK;
}

/* Sample edge e (0 top, 1 bottom, 2 left, 3 right) every step pixels and
 * both ends, folding the rectified points into b. */
static epr_status edge(const epr_lens *L, const epr_mat3 *K, const epr_mat3 *Rt, int w, int h,
                       int e, int step, bstat *b)
{
    int len = e < 2 ? w - 1 : h - 1, s = 0;
    for (;;) {
        double u = e < 2 ? (double)s : (e == 2 ? 0.0 : (double)(w - 1));
        double v = e >= 2 ? (double)s : (e == 0 ? 0.0 : (double)(h - 1)), x, y;
        epr_status st = to_rectified(L, K, Rt, u, v, &x, &y);
        if (st != EPR_OK) return st;
        if (x < b->ox0) b->ox0 = x;
        if (x > b->ox1) b->ox1 = x;
        if (y < b->oy0) b->oy0 = y;
        if (y > b->oy1) b->oy1 = y;
        if (e == 0 && y > b->it) b->it = y;
        if (e == 1 && y < b->ib) b->ib = y;
        if (e == 2 && x > b->il) b->il = x;
        if (e == 3 && x < b->ir) b->ir = x;
        if (s == len) return EPR_OK;
        s = s + step < len ? s + step : len;
    }
}

static epr_status border(const epr_lens *L, const epr_mat3 *K, const epr_mat3 *Rt, int w, int h,
                         int step, bstat *b)
{
    int e;
    b->il = b->it = b->ox1 = b->oy1 = -HUGE_VAL;
    b->ir = b->ib = b->ox0 = b->oy0 = HUGE_VAL;
    for (e = 0; e < 4; e++) {
        epr_status st = edge(L, K, Rt, w, h, e, step, b);
        if (st != EPR_OK) return st;
    }
    return EPR_OK;
}

static double dmax(double a, double b) { return a > b ? a : b; }
static double dmin(double a, double b) { return a < b ? a : b; }

/* f, cx[2], cy from the border extents (see the framing in stereo.h). */
static epr_status frame(const bstat *b, int W, int H, double alpha, bool zd,
                        double *f, double *cx, double *cy)
{
    double ix0[2], ix1[2], ox0[2], ox1[2], iy0, iy1, oy0, oy1, f0, f1, m = k_inner_margin;
    int i;
    iy0 = dmax(b[0].it, b[1].it);
    iy1 = dmin(b[0].ib, b[1].ib);
    oy0 = dmin(b[0].oy0, b[1].oy0);
    oy1 = dmax(b[0].oy1, b[1].oy1);
    for (i = 0; i < 2; i++) {
        ix0[i] = zd ? dmax(b[0].il, b[1].il) : b[i].il;
        ix1[i] = zd ? dmin(b[0].ir, b[1].ir) : b[i].ir;
        ox0[i] = zd ? dmin(b[0].ox0, b[1].ox0) : b[i].ox0;
        ox1[i] = zd ? dmax(b[0].ox1, b[1].ox1) : b[i].ox1;
        if (!(ix1[i] > ix0[i])) return EPR_ERR_DEGENERATE;
    }
    if (!(iy1 > iy0)) return EPR_ERR_DEGENERATE;
    f0 = (H - 1 + 2.0 * m) / (iy1 - iy0);
    f1 = (H - 1) / (oy1 - oy0);
    for (i = 0; i < 2; i++) {
        f0 = dmax(f0, (W - 1 + 2.0 * m) / (ix1[i] - ix0[i]));
        f1 = dmin(f1, (W - 1) / (ox1[i] - ox0[i]));
    }
    *f = (1.0 - alpha) * f0 + alpha * f1;
    *cy = 0.5 * (H - 1) - *f * ((1.0 - alpha) * 0.5 * (iy0 + iy1) + alpha * 0.5 * (oy0 + oy1));
    for (i = 0; i < 2; i++)
        cx[i] = 0.5 * (W - 1) - *f * ((1.0 - alpha) * 0.5 * (ix0[i] + ix1[i]) + alpha * 0.5 * (ox0[i] + ox1[i]));
    if (!(*f > 0.0) || !isfinite(*f) || !isfinite(*cy) || !isfinite(cx[0]) || !isfinite(cx[1]))
        return EPR_ERR_DEGENERATE;
    return EPR_OK;
}

/* The inner rectangle of image i is inside its valid region when its
 * centre is (the border curve does not enter it): map the centre back. */
static epr_status centre_inside(const epr_lens *L, const epr_mat3 *K, const epr_mat3 *Rt,
                                const bstat *b, int w, int h)
{
    epr_vec3 r, s;
    double u, v;
    if (!(b->ir > b->il) || !(b->ib > b->it)) return EPR_ERR_DEGENERATE;
    r.v[0] = 0.5 * (b->il + b->ir);
    r.v[1] = 0.5 * (b->it + b->ib);
    r.v[2] = 1.0;
    /* s = Rt^T r: back to camera coordinates */
    s.v[0] = Rt->m[0] * r.v[0] + Rt->m[3] * r.v[1] + Rt->m[6];
    s.v[1] = Rt->m[1] * r.v[0] + Rt->m[4] * r.v[1] + Rt->m[7];
    s.v[2] = Rt->m[2] * r.v[0] + Rt->m[5] * r.v[1] + Rt->m[8];
    if (epr_lens_project(L, K, &s, &u, &v) != EPR_OK) return EPR_ERR_DEGENERATE;
    if (!(u >= 0.0 && u <= w - 1 && v >= 0.0 && v <= h - 1)) return EPR_ERR_DEGENERATE;
    return EPR_OK;
}

/* K as lens.h wants it: finite, upper triangular, K[8] = 1, positive diagonal. */
static epr_status check_K(const epr_mat3 *K)
{
    if (!epr_k_all_finite(K->m, 9)) return EPR_ERR_NOT_FINITE;
    if (K->m[3] != 0.0 || K->m[6] != 0.0 || K->m[7] != 0.0 || K->m[8] != 1.0) return EPR_ERR_ARG;
    return (K->m[0] > 0.0 && K->m[4] > 0.0) ? EPR_OK : EPR_ERR_ARG;
}

/* Inputs in the documented order. */
static epr_status check_inputs(const epr_stereo_calib *c, int width, int height,
                               const epr_stereo_params *p)
{
    epr_vec3 ax;
    double th;
    epr_status st;
    if (!epr_k_all_finite(c->R.m, 9) || !epr_k_all_finite(c->T.v, 3) || !isfinite(p->alpha) ||
        !isfinite(p->epipole_margin))
        return EPR_ERR_NOT_FINITE;
    st = epr_lens_check_radius(&c->lens0, 0.0);
    if (st == EPR_OK) st = epr_lens_check_radius(&c->lens1, 0.0);
    if (st == EPR_OK) st = check_K(&c->K0);
    if (st == EPR_OK) st = check_K(&c->K1);
    if (st != EPR_OK) return st;
    if (!(p->alpha >= 0.0 && p->alpha <= 1.0) || p->border_step < 1 || p->border_step > 64 ||
        p->out_width < 0 || p->out_height < 0 || p->epipole_margin < 0.0 || p->epipole_margin >= 1.0)
        return EPR_ERR_ARG;
    if (width < 2 || height < 2 || width > 1000000 || height > 1000000 || p->out_width == 1 ||
        p->out_height == 1 || p->out_width > 1000000 || p->out_height > 1000000)
        return EPR_ERR_SIZE;
    if (epr_rotation_axis_angle(&c->R, &ax, &th) != EPR_OK) return EPR_ERR_NOT_ROTATION;
    if (c->T.v[0] == 0.0 && c->T.v[1] == 0.0 && c->T.v[2] == 0.0) return EPR_ERR_DEGENERATE;
    return EPR_OK;
}

/* The turns Ri (camera i -> rectified camera i) and B, camera 1's centre
 * along the rectified x axis, from the calibrated pair with R0 = I, C0 = 0,
 * R1 = R, C1 = -R^T T. */
static epr_status orientation(const epr_stereo_calib *c, int w, int h, const epr_stereo_params *p,
                              epr_mat3 *R0, epr_mat3 *R1, double *B)
{
    epr_rectify_params rp;
    epr_rectify_result res;
    epr_mat3 I;
    epr_vec3 C0 = {{0.0, 0.0, 0.0}}, C1;
    double t[3];
    epr_status st;
    epr_k_m3_identity(I.m);
    C1.v[0] = -(c->R.m[0] * c->T.v[0] + c->R.m[3] * c->T.v[1] + c->R.m[6] * c->T.v[2]);
    C1.v[1] = -(c->R.m[1] * c->T.v[0] + c->R.m[4] * c->T.v[1] + c->R.m[7] * c->T.v[2]);
    C1.v[2] = -(c->R.m[2] * c->T.v[0] + c->R.m[5] * c->T.v[1] + c->R.m[8] * c->T.v[2]);
    st = epr_rectify_params_default(&rp);
    if (st != EPR_OK) return st;
    rp.epipole_margin = p->epipole_margin;
    st = epr_rectify_calibrated_pair(&c->K0, &I, &C0, &c->K1, &c->R, &C1, w, h, p->minimal, &rp, &res);
    if (st != EPR_OK) return st;
    *R0 = res.R0;
    *R1 = res.R1;
    /* Rc = R0 (camera 0 is the world): camera 1's centre is Rc C1 */
    epr_k_m3_apply(R0->m, C1.v, t);
    *B = t[0];
    return EPR_OK;
}

static void build_output(const epr_mat3 *R0, const epr_mat3 *R1, double B, double f,
                         const double *cx, double cy, int W, int H, epr_stereo_rect *o)
{
    int i;
    o->R0 = *R0;
    o->R1 = *R1;
    epr_k_m3_intrinsics(f, cx[0], cy, o->Kn0.m);
    epr_k_m3_intrinsics(f, cx[1], cy, o->Kn1.m);
    for (i = 0; i < 12; i++) o->P0[i] = o->P1[i] = 0.0;
    for (i = 0; i < 3; i++) {
        o->P0[4 * i] = o->Kn0.m[3 * i];
        o->P0[4 * i + 1] = o->Kn0.m[3 * i + 1];
        o->P0[4 * i + 2] = o->Kn0.m[3 * i + 2];
        o->P1[4 * i] = o->Kn1.m[3 * i];
        o->P1[4 * i + 1] = o->Kn1.m[3 * i + 1];
        o->P1[4 * i + 2] = o->Kn1.m[3 * i + 2];
    }
    o->P1[3] = -f * B;
    for (i = 0; i < 16; i++) o->Q[i] = 0.0;
    o->Q[0] = 1.0;
    o->Q[3] = -cx[0];
    o->Q[5] = 1.0;
    o->Q[7] = -cy;
    o->Q[11] = f;
    o->Q[14] = 1.0 / B;
    o->Q[15] = (cx[1] - cx[0]) / B;
    o->baseline = B;
    o->width = W;
    o->height = H;
}

epr_status epr_stereo_rectify(const epr_stereo_calib *c, int width, int height,
                              const epr_stereo_params *p, epr_stereo_rect *out)
{
    epr_stereo_params dp;
    epr_mat3 R0, R1;
    bstat b[2];
    double B, f, cx[2], cy;
    int W, H;
    epr_status st;
    if (!c || !out) return EPR_ERR_NULL;
    if (!p) {
        (void)epr_stereo_params_default(&dp);
        p = &dp;
    }
    st = check_inputs(c, width, height, p);
    if (st != EPR_OK) return st;
    st = epr_lens_check_field(&c->lens0, &c->K0, width, height);
    if (st == EPR_OK) st = epr_lens_check_field(&c->lens1, &c->K1, width, height);
    if (st == EPR_OK) st = orientation(c, width, height, p, &R0, &R1, &B);
    if (st == EPR_OK) st = border(&c->lens0, &c->K0, &R0, width, height, p->border_step, &b[0]);
    if (st == EPR_OK) st = border(&c->lens1, &c->K1, &R1, width, height, p->border_step, &b[1]);
    if (st == EPR_OK) st = centre_inside(&c->lens0, &c->K0, &R0, &b[0], width, height);
    if (st == EPR_OK) st = centre_inside(&c->lens1, &c->K1, &R1, &b[1], width, height);
    if (st != EPR_OK) return st;
    if (!(fabs(B) > 0.0)) return EPR_ERR_DEGENERATE;
    W = p->out_width ? p->out_width : width;
    H = p->out_height ? p->out_height : height;
    st = frame(b, W, H, p->alpha, p->zero_disparity, &f, cx, &cy);
    if (st != EPR_OK) return st;
    build_output(&R0, &R1, B, f, cx, cy, W, H, out);
    return EPR_OK;
}

/* Camera cam's pieces, validated: source lens and K, turn, new camera. */
static epr_status camera_of(const epr_stereo_calib *c, const epr_stereo_rect *r, int cam,
                            const epr_lens **L, const epr_mat3 **K, const epr_mat3 **Rt,
                            const epr_mat3 **Kn)
{
    epr_status st;
    if (cam != 0 && cam != 1) return EPR_ERR_ARG;
    *L = cam ? &c->lens1 : &c->lens0;
    *K = cam ? &c->K1 : &c->K0;
    *Rt = cam ? &r->R1 : &r->R0;
    *Kn = cam ? &r->Kn1 : &r->Kn0;
    if (!epr_k_all_finite((*Rt)->m, 9)) return EPR_ERR_NOT_FINITE;
    st = check_K(*K);
    if (st == EPR_OK) st = check_K(*Kn);
    if (st == EPR_OK) st = epr_lens_check_radius(*L, 0.0);
    return st;
}

epr_status epr_stereo_rectify_point(const epr_stereo_calib *c, const epr_stereo_rect *r, int cam,
                                    double ud, double vd, double *u, double *v)
{
    const epr_lens *L;
    const epr_mat3 *K, *Rt, *Kn;
    double x, y, a, b;
    epr_status st;
    if (!c || !r || !u || !v) return EPR_ERR_NULL;
    st = camera_of(c, r, cam, &L, &K, &Rt, &Kn);
    if (st != EPR_OK) return st;
    if (!isfinite(ud) || !isfinite(vd)) return EPR_ERR_NOT_FINITE;
    st = to_rectified(L, K, Rt, ud, vd, &x, &y);
    if (st != EPR_OK) return st;
    a = Kn->m[0] * x + Kn->m[1] * y + Kn->m[2];
    b = Kn->m[4] * y + Kn->m[5];
    if (!isfinite(a) || !isfinite(b)) return EPR_ERR_W_SIGN;
    *u = a;
    *v = b;
    return EPR_OK;
}

epr_status epr_stereo_source_point(const epr_stereo_calib *c, const epr_stereo_rect *r, int cam,
                                   double u, double v, double *ud, double *vd)
{
    const epr_lens *L;
    const epr_mat3 *K, *Rt, *Kn;
    epr_vec3 s;
    double x, y;
    epr_status st;
    if (!c || !r || !ud || !vd) return EPR_ERR_NULL;
    st = camera_of(c, r, cam, &L, &K, &Rt, &Kn);
    if (st != EPR_OK) return st;
    if (!isfinite(u) || !isfinite(v)) return EPR_ERR_NOT_FINITE;
    y = (v - Kn->m[5]) / Kn->m[4];
    x = (u - Kn->m[2] - Kn->m[1] * y) / Kn->m[0];
    /* s = Rt^T (x, y, 1): the ray in camera cam's coordinates */
    s.v[0] = Rt->m[0] * x + Rt->m[3] * y + Rt->m[6];
    s.v[1] = Rt->m[1] * x + Rt->m[4] * y + Rt->m[7];
    s.v[2] = Rt->m[2] * x + Rt->m[5] * y + Rt->m[8];
    return epr_lens_project(L, K, &s, ud, vd);
}
