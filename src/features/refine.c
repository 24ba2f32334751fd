/* Sub-pixel refinement of matches on the pixels: an affine Lucas-Kanade
 * (inverse compositional) alignment of a left template to the right image
 * with the intensities normalised (zero mean, equal norm), so that gain
 * and offset between the cameras do not bias it. Only +, -, *, / and sqrt
 * in double: the same output on every IEEE target. */
#include <math.h>
#include <string.h>
#include "features_internal.h"
#include "kernel/chol.h"

epr_status epr_features_refine_config_default(epr_features_refine_config *cfg)
{
    if (!cfg)
        return EPR_ERR_NULL;
    cfg->radius = 8;
    cfg->iterations = 20;
    cfg->max_shift = 3.0;
    cfg->min_ncc = 0.8;
    return EPR_OK;
}

static epr_status refine_cfg(const epr_features_refine_config *in, epr_features_refine_config *c)
{
    if (in)
        *c = *in;
    else
        epr_features_refine_config_default(c);
    if (!isfinite(c->max_shift) || !isfinite(c->min_ncc))
        return EPR_ERR_NOT_FINITE;
    if (c->radius < 2 || c->radius > EPR_FEATURES_REFINE_MAX_RADIUS || c->iterations < 1 ||
        c->iterations > 100 || !(c->max_shift > 0.0) || !(c->min_ncc >= -1.0 && c->min_ncc <= 1.0))
        return EPR_ERR_ARG;
    return EPR_OK;
}

/* Floats per template pixel in the workspace: value, x and y gradient,
 * the right image's sample. */
#define REFINE_FLOATS 4

static size_t refine_bytes(int radius)
{
    size_t side = 2 * (size_t)radius + 1;
    return 3 + side * side * REFINE_FLOATS * sizeof(float);
}

epr_status epr_features_refine_workspace_size(const epr_features_refine_config *cfg, size_t *bytes)
{
    epr_features_refine_config c;
    epr_status s;
    if (!bytes)
        return EPR_ERR_NULL;
    s = refine_cfg(cfg, &c);
    if (s != EPR_OK)
        return s;
    *bytes = refine_bytes(c.radius);
    return EPR_OK;
}

/* Bilinear sample of g at (x, y), inside [0, w - 1) x [0, h - 1). */
static double sample_in(const epr_features_gray *g, double x, double y)
{
    int ix = (int)x, iy = (int)y;
    double fx = x - ix, fy = y - iy;
    const uint8_t *p = g->data + (size_t)iy * g->stride + (size_t)ix;
    return (1.0 - fy) * ((1.0 - fx) * p[0] + fx * p[1]) +
           fy * ((1.0 - fx) * p[g->stride] + fx * p[g->stride + 1]);
}

/* Bilinear sample of g at (x, y); 0 when (x, y) is not inside [0, w - 1)
 * x [0, h - 1) (*ok cleared). */
static double sample(const epr_features_gray *g, double x, double y, int *ok)
{
    if (!(x >= 0.0 && y >= 0.0 && x < (double)(g->width - 1) && y < (double)(g->height - 1))) {
        *ok = 0;
        return 0.0;
    }
    return sample_in(g, x, y);
}

/* One alignment problem: the template (value, gradients; zero mean) and
 * its norm, the 6x6 Gauss-Newton matrix (its Cholesky factor) and the
 * centre-weighted translation block Hw (xx, xy, yy), the warp right = A
 * (u, v) + t of template offsets (u, v); tonly: steps move t only (with
 * the weights), from the current warp. */
typedef struct lk {
    int r, n, tonly;
    float *tv, *tgx, *tgy, *iv;
    double tnorm, H[36], Hw[3], A[4], t[2];
} lk;

/* Centre weight of template offset (u, v): the biweight (1 - d^2 / R^2)^2,
 * R = r + 1 (no libm). */
static double lk_weight(int r, int u, int v)
{
    double q = 1.0 - (double)(u * u + v * v) / (double)((r + 1) * (r + 1));
    return q > 0.0 ? q * q : 0.0;
}

/* The template about (x, y) on the left image and its factored H; 0 when
 * it leaves the image or is flat. */
static int lk_template(lk *k, const epr_features_gray *g, double x, double y)
{
    int u, v, i = 0, j, q, ok = 1;
    double mean = 0.0, ss = 0.0, wt;
    memset(k->H, 0, sizeof k->H);
    memset(k->Hw, 0, sizeof k->Hw);
    for (v = -k->r; v <= k->r; v++)
        for (u = -k->r; u <= k->r; u++, i++) {
            double c = sample(g, x + u, y + v, &ok);
            double gx = 0.5 * (sample(g, x + u + 1, y + v, &ok) - sample(g, x + u - 1, y + v, &ok));
            double gy = 0.5 * (sample(g, x + u, y + v + 1, &ok) - sample(g, x + u, y + v - 1, &ok));
            double J[6];
            k->tv[i] = (float)c;
            k->tgx[i] = (float)gx;
            k->tgy[i] = (float)gy;
            mean += c;
            J[0] = gx * u; J[1] = gy * u; J[2] = gx * v; J[3] = gy * v; J[4] = gx; J[5] = gy;
            for (j = 0; j < 6; j++)
                for (q = 0; q <= j; q++)
                    k->H[j * 6 + q] += J[j] * J[q];
            wt = lk_weight(k->r, u, v);
            k->Hw[0] += wt * gx * gx;
            k->Hw[1] += wt * gx * gy;
            k->Hw[2] += wt * gy * gy;
        }
    if (!ok)
        return 0;
    mean /= k->n;
    for (i = 0; i < k->n; i++) {
        k->tv[i] = (float)(k->tv[i] - mean);
        ss += (double)k->tv[i] * k->tv[i];
    }
    k->tnorm = sqrt(ss);
    /* Flat: under one grey level of contrast per pixel on average. */
    return ss >= (double)k->n && epr_k_chol_factor(k->H, 6);
}


/* The right image under the current warp into k->iv, zero mean; its norm
 * into *norm. 0 when a sample leaves the image (the warp is affine: the
 * patch is inside when its four corners are) or the patch is flat. */
static int lk_warp(lk *k, const epr_features_gray *g, double *norm)
{
    int u, v, i = 0, j;
    double mean = 0.0, ss = 0.0, r = k->r;
    for (j = 0; j < 4; j++) {
        double cu = (j & 1) ? r : -r, cv = (j & 2) ? r : -r;
        double x = k->A[0] * cu + (k->A[1] * cv + k->t[0]), y = k->A[2] * cu + (k->A[3] * cv + k->t[1]);
        if (!(x >= 0.0 && y >= 0.0 && x < (double)(g->width - 1) && y < (double)(g->height - 1)))
            return 0;
    }
    for (v = -k->r; v <= k->r; v++) {
        double rx = k->A[1] * v + k->t[0], ry = k->A[3] * v + k->t[1];
        for (u = -k->r; u <= k->r; u++, i++) {
            double c = sample_in(g, k->A[0] * u + rx, k->A[2] * u + ry);
            k->iv[i] = (float)c;
            mean += c;
        }
    }
    mean /= k->n;
    for (i = 0; i < k->n; i++) {
        k->iv[i] = (float)(k->iv[i] - mean);
        ss += (double)k->iv[i] * k->iv[i];
    }
    *norm = sqrt(ss);
    return ss > 0.0;
}

/* One Gauss-Newton step: the update p solves H p = J^T e, e the right
 * patch scaled to the template's norm minus the template; the warp becomes
 * W o W(p)^-1. Returns 0 when the step is not finite or the update is
 * singular; *step receives the largest change of a right position over
 * the patch's corners (px). */
static int lk_step(lk *k, double inorm, double *step)
{
    double b[6] = {0}, p[6] = {0}, s = k->tnorm / inorm, M[4], det, Mi[4], A[4], d0, d1;
    int u, v, i = 0, j;
    for (v = -k->r; v <= k->r; v++)
        for (u = -k->r; u <= k->r; u++, i++) {
            double e = (s * k->iv[i] - k->tv[i]) * (k->tonly ? lk_weight(k->r, u, v) : 1.0);
            double gx = k->tgx[i] * e, gy = k->tgy[i] * e;
            b[0] += gx * u; b[1] += gy * u; b[2] += gx * v; b[3] += gy * v; b[4] += gx; b[5] += gy;
        }
    if (k->tonly) {
        const double *h = k->Hw;
        double dt = h[0] * h[2] - h[1] * h[1];
        p[0] = p[1] = p[2] = p[3] = 0.0;
        p[4] = (h[2] * b[4] - h[1] * b[5]) / dt;
        p[5] = (h[0] * b[5] - h[1] * b[4]) / dt;
    } else {
        epr_k_chol_forward(k->H, 6, b, p);
        epr_k_chol_backward(k->H, 6, p);
    }
    M[0] = 1.0 + p[0]; M[1] = p[2]; M[2] = p[1]; M[3] = 1.0 + p[3];
    det = M[0] * M[3] - M[1] * M[2];
    if (!(fabs(det) > 1e-6) || !isfinite(det))
        return 0;
    Mi[0] = M[3] / det; Mi[1] = -M[1] / det; Mi[2] = -M[2] / det; Mi[3] = M[0] / det;
    A[0] = k->A[0] * Mi[0] + k->A[1] * Mi[2]; A[1] = k->A[0] * Mi[1] + k->A[1] * Mi[3];
    A[2] = k->A[2] * Mi[0] + k->A[3] * Mi[2]; A[3] = k->A[2] * Mi[1] + k->A[3] * Mi[3];
    d0 = Mi[0] * p[4] + Mi[1] * p[5];
    d1 = Mi[2] * p[4] + Mi[3] * p[5];
    k->t[0] -= k->A[0] * d0 + k->A[1] * d1;
    k->t[1] -= k->A[2] * d0 + k->A[3] * d1;
    *step = 0.0;
    for (j = 0; j < 4; j++) {
        double cu = (j & 1) ? k->r : -k->r, cv = (j & 2) ? k->r : -k->r;
        double ex = fabs((A[0] - k->A[0]) * cu + (A[1] - k->A[1]) * cv) + fabs(d0) + fabs(d1);
        double ey = fabs((A[2] - k->A[2]) * cu + (A[3] - k->A[3]) * cv);
        *step = ex + ey > *step ? ex + ey : *step;
    }
    memcpy(k->A, A, sizeof A);
    return isfinite(k->t[0]) && isfinite(k->t[1]);
}

/* Gauss-Newton on the template in k, affine from the start (lin, (x1,
 * y1)) or (tonly) translation from the current warp: the final NCC into
 * *ncc; 0 when a sample left the image or a step failed. */
static int lk_run(lk *k, const epr_features_refine_config *c, const epr_features_gray *r,
                  const epr_match *m, const float *lin, double *ncc)
{
    double inorm = 0.0, step = 0.0, dot = 0.0;
    int it, i;
    if (!k->tonly) {
        k->A[0] = lin ? lin[0] : 1.0; k->A[1] = lin ? lin[1] : 0.0;
        k->A[2] = lin ? lin[2] : 0.0; k->A[3] = lin ? lin[3] : 1.0;
        k->t[0] = m->x1;
        k->t[1] = m->y1;
    }
    if (!lk_warp(k, r, &inorm))
        return 0;
    for (it = 0; it < c->iterations; it++) {
        if (!lk_step(k, inorm, &step) || !lk_warp(k, r, &inorm))
            return 0;
        if (step < (k->tonly ? 5e-3 : 5e-2))
            break;
    }
    for (i = 0; i < k->n; i++)
        dot += (double)k->iv[i] * k->tv[i];
    *ncc = dot / (inorm * k->tnorm);
    return 1;
}

/* Whether the alignment in k is acceptable for m at correlation ncc. */
static int lk_ok(const lk *k, const epr_features_refine_config *c, const epr_match *m, double ncc)
{
    double dx = k->t[0] - m->x1, dy = k->t[1] - m->y1, det = k->A[0] * k->A[3] - k->A[1] * k->A[2];
    /* A warp folded or scaled beyond the pyramid's range is no match. */
    return dx * dx + dy * dy <= c->max_shift * c->max_shift && det > 1.0 / 64.0 && det < 64.0 &&
           ncc >= c->min_ncc;
}

/* Align one match; 1 when kept, with the right point in (*x1, *y1) and
 * the NCC in *ncc. First the affine alignment of the whole template:
 * the shape (foreshortening, the rest of the start's 12 degree and half
 * octave steps) and the correlation that decides. But an affine fit of a
 * corner patch trades translation against a spurious shape (a few
 * percent of scale absorbs a blur difference): its right point is then
 * off by that shape error times the distance of the patch's texture from
 * its centre. So the point comes from translation steps with that shape
 * kept, each pixel weighted by the biweight of its distance from the
 * centre (on the epirect synth 640x480 pair: held-out error 0.058 px
 * against 0.150 with the affine point). */
static int refine_one(lk *k, const epr_features_refine_config *c, const epr_features_gray *l,
                      const epr_features_gray *r, const epr_match *m, const float *lin, double *x1,
                      double *y1, double *ncc)
{
    double na = -1.0, nw = -1.0;
    *ncc = -1.0;
    if (!lk_template(k, l, m->x0, m->y0))
        return 0;
    k->tonly = 0;
    if (!lk_run(k, c, r, m, lin, &na))
        return 0;
    *ncc = na;
    if (!lk_ok(k, c, m, na))
        return 0;
    k->tonly = 1;
    if (!lk_run(k, c, r, m, lin, &nw) || !lk_ok(k, c, m, na))
        return 0;
    *x1 = k->t[0];
    *y1 = k->t[1];
    return 1;
}

static epr_status refine_check(const epr_features_gray *l, const epr_features_gray *r,
                               const epr_match *in, const float *lin, size_t n)
{
    size_t i;
    const epr_features_gray *g[2] = {l, r};
    for (i = 0; i < 2; i++) {
        if (!g[i]->data)
            return EPR_ERR_NULL;
        if (g[i]->width < 1 || g[i]->height < 1 || g[i]->width > EPR_FEATURES_MAX_DIM ||
            g[i]->height > EPR_FEATURES_MAX_DIM)
            return EPR_ERR_SIZE;
        if (g[i]->stride < (size_t)g[i]->width)
            return EPR_ERR_ARG;
    }
    if (n > EPR_FEATURES_MAX_FEATURES)
        return EPR_ERR_SIZE;
    for (i = 0; i < n; i++)
        if (!isfinite(in[i].x0) || !isfinite(in[i].y0) || !isfinite(in[i].x1) || !isfinite(in[i].y1))
            return EPR_ERR_NOT_FINITE;
    for (i = 0; lin && i < 4 * n; i++)
        if (!isfinite(lin[i]))
            return EPR_ERR_NOT_FINITE;
    return EPR_OK;
}

epr_status epr_features_refine(const epr_features_refine_config *cfg, const epr_features_gray *left,
                               const epr_features_gray *right, const epr_match *in, const float *linear,
                               size_t n, void *work, size_t work_bytes, epr_match *out, float *ncc,
                               uint8_t *kept, size_t *n_kept)
{
    epr_features_refine_config c;
    epr_status s;
    lk k;
    size_t i, side;
    float *w;
    if (!n_kept)
        return EPR_ERR_NULL;
    *n_kept = 0;
    if (!left || !right || !work || !kept || !out || (n > 0 && !in))
        return EPR_ERR_NULL;
    s = refine_cfg(cfg, &c);
    if (s == EPR_OK)
        s = refine_check(left, right, in, linear, n);
    if (s == EPR_OK && work_bytes < refine_bytes(c.radius))
        s = EPR_ERR_WORKSPACE;
    if (s != EPR_OK)
        return s;
    side = 2 * (size_t)c.radius + 1;
    w = (float *)(void *)((uint8_t *)work + ((4 - (uintptr_t)work % 4) % 4));
    k.r = c.radius;
    k.n = (int)(side * side);
    k.tv = w; k.tgx = w + k.n; k.tgy = w + 2 * k.n; k.iv = w + 3 * k.n;
    for (i = 0; i < n; i++) {
        double x1 = in[i].x1, y1 = in[i].y1, q;
        epr_match m = in[i];
        kept[i] = (uint8_t)refine_one(&k, &c, left, right, &m, linear ? linear + 4 * i : NULL, &x1, &y1, &q);
        out[i] = m;
        if (kept[i]) {
            out[i].x1 = x1;
            out[i].y1 = y1;
            (*n_kept)++;
        }
        if (ncc)
            ncc[i] = (float)q;
    }
    return EPR_OK;
}

epr_status epr_features_refine_start(const epr_features_config *cfg, const epr_feature *a,
                                     const epr_feature *b, float linear[4])
{
    epr_features_config c;
    epr_status s;
    double sa, sb, cs, sn;
    int lw, lh, d;
    if (!a || !b || !linear)
        return EPR_ERR_NULL;
    s = epr_features_config_resolve(cfg, &c);
    if (s != EPR_OK)
        return s;
    if (a->level >= c.levels || b->level >= c.levels || a->angle_bin >= EPR_FEATURES_ANGLE_BINS ||
        b->angle_bin >= EPR_FEATURES_ANGLE_BINS)
        return EPR_ERR_ARG;
    epr_features_level_size(c.half_octaves, a->level, 1024, 1024, &lw, &lh, &sa);
    epr_features_level_size(c.half_octaves, b->level, 1024, 1024, &lw, &lh, &sb);
    d = ((int)b->angle_bin - (int)a->angle_bin + EPR_FEATURES_ANGLE_BINS) % EPR_FEATURES_ANGLE_BINS;
    cs = epr_features_bin_cs[d][0] / 16384.0 * (sb / sa);
    sn = epr_features_bin_cs[d][1] / 16384.0 * (sb / sa);
    linear[0] = (float)cs;
    linear[1] = (float)-sn;
    linear[2] = (float)sn;
    linear[3] = (float)cs;
    return EPR_OK;
}
