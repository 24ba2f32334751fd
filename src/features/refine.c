/* Sub-pixel refinement of matches on the pixels: an affine Lucas-Kanade
 * (inverse compositional) alignment of a left template to the right image
 * with the intensities normalised (zero mean, equal norm), so that gain
 * and offset between the cameras do not bias it. Only +, -, *, / and sqrt,
 * per pixel in float (one pass over the patch per step, its sums taken
 * lane by lane in a fixed order, so refine_avx2.c gives the same bits),
 * the sums and the warp in double: the same output on every IEEE target. */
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
    cfg->loose = 0;
    cfg->recentre = 0;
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
        c->iterations > 100 || !(c->max_shift > 0.0) || !(c->min_ncc >= -1.0 && c->min_ncc <= 1.0) ||
        (c->loose != 0 && c->loose != 1) || (c->recentre != 0 && c->recentre != 1))
        return EPR_ERR_ARG;
    return EPR_OK;
}

/* Floats per template pixel in the workspace (the count rounded up to
 * 8): value, x and y gradient, both weighted, offsets u and v, centre
 * weight; then the (2 radius + 3)^2 left samples the template and its
 * gradients come from. */
#define REFINE_FLOATS 8

static size_t refine_pad(int radius)
{
    size_t side = 2 * (size_t)radius + 1;
    return (side * side + 7) / 8 * 8;
}

static size_t refine_bytes(int radius)
{
    size_t side = 2 * (size_t)radius + 3;
    return 3 + (refine_pad(radius) * REFINE_FLOATS + side * side) * sizeof(float);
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

/* One alignment problem. The template (value with its mean removed,
 * gradients, the gradients times the centre weights wt for the
 * translation stage), its norm and mean, the 6x6 Gauss-Newton matrix
 * (its Cholesky factor) and the centre-weighted translation block Hw
 * (xx, xy, yy), the constant sums of the Jacobian (sj: sum J, sjt: sum J
 * tv; sjw, sjtw: of the weighted translation columns), the warp right =
 * A (u, v) + t of template offsets (u, v); tonly: steps move t only
 * (with the weights), from the current warp. The pass sums of the right
 * patch under the warp: its mean (less the pivot tmean), norm, dot with
 * the template, and bj = sum J (sample - tmean). Ht: the translation
 * block of H (xx, xy, yy) before it is factored. */
typedef struct lk {
    int r, n, npad, tonly, avx2;
    float *tv, *tgx, *tgy, *wgx, *wgy, *u, *v, *wt, *grid;
    double tnorm, tmean, H[36], Hw[3], Ht[3], A[4], t[2], sj[6], sjt[6], sjw[2], sjtw[2];
    double imean, inorm, dot, bj[6];
    double cw[2];   /* the template's corner (lk_corner) less its centre */
    double cmiss;   /* the squared RMS distance of its edges' lines from it */
    int corner;     /* whether cw is determined */
} lk;

/* Centre weight of template offset (u, v): the biweight (1 - d^2 / R^2)^2,
 * R = r + 1 (no libm). */
static float lk_weight(int r, int u, int v)
{
    float q = 1.0f - (float)(u * u + v * v) / (float)((r + 1) * (r + 1));
    return q > 0.0f ? q * q : 0.0f;
}

/* Whether (x, y) is inside [0, w - 1) x [0, h - 1), where a bilinear
 * sample reads only pixels of g. */
static int lk_inside(const epr_features_gray *g, double x, double y)
{
    return x >= 0.0 && y >= 0.0 && x < (double)(g->width - 1) && y < (double)(g->height - 1);
}

/* The template's samples and gradients (see epr_flk_tmpl). */
float epr_features_lk_tpx(const epr_flk_tmpl *t)
{
    int side = 2 * t->r + 3, r = t->r, u, v, i = 0;
    const size_t st = t->stride;
    float piv;
    for (v = 0; v < side; v++) {
        const uint8_t *p = t->p + (size_t)v * st;
        for (u = 0; u < side; u++) {
            float a = (float)p[u] + t->fx * ((float)p[u + 1] - (float)p[u]);
            float b = (float)p[u + st] + t->fx * ((float)p[u + st + 1] - (float)p[u + st]);
            t->grid[v * side + u] = a + t->fy * (b - a);
        }
    }
    piv = t->grid[(r + 1) * side + r + 1];
    for (v = -r; v <= r; v++) {
        const float *c = t->grid + (v + r + 1) * side + r + 1;
        for (u = -r; u <= r; u++, i++) {
            float gx = 0.5f * (c[u + 1] - c[u - 1]), gy = 0.5f * (c[u + side] - c[u - side]);
            t->tv[i] = c[u] - piv;
            t->tgx[i] = gx;
            t->tgy[i] = gy;
            t->wgx[i] = t->wt[i] * gx;
            t->wgy[i] = t->wt[i] * gy;
        }
    }
    return piv;
}

/* S[j] = the 8 lanes of acc[j] added in double, lane 0 first (the one
 * fixed order every kernel's lanes are reduced in). */
void epr_features_lk_lanes(float (*acc)[8], int rows, double *S)
{
    int j, l;
    for (j = 0; j < rows; j++) {
        S[j] = 0.0;
        for (l = 0; l < 8; l++)
            S[j] += acc[j][l];
    }
}

static void lk_lanes(const lk *k, float (*acc)[8], int rows, double *S)
{
#if EPR_FEATURES_HAVE_AVX2
    if (k->avx2) {
        epr_features_lk_lanes_avx2(acc, rows, S);
        return;
    }
#endif
    (void)k;
    epr_features_lk_lanes(acc, rows, S);
}

/* The template's sums (see lk_template), lane i % 8 in float: c, c^2;
 * per gradient product (xx, xy, yy) times 1, u, v, u^2, uv, v^2; gx and
 * gy times 1, u, v; the same times c; the weighted products xx, xy, yy;
 * wgx, wgy and both times c. Lane by lane: no reassociation, so any
 * vectorisation a compiler makes gives the same bits. */
void epr_features_lk_tsums(const epr_flk_tmpl *t, float acc[EPR_FLK_TSUMS][8])
{
    int i, l, j;
    memset(acc, 0, sizeof(float) * EPR_FLK_TSUMS * 8);
    for (i = 0; i < t->npad; i += 8)
        for (l = 0; l < 8; l++) {
            const float c = t->tv[i + l], gx = t->tgx[i + l], gy = t->tgy[i + l], u = t->u[i + l], v = t->v[i + l];
            const float wx = t->wgx[i + l], wy = t->wgy[i + l], uu = u * u, uv = u * v, vv = v * v;
            const float p[3] = {gx * gx, gx * gy, gy * gy}, cx = gx * c, cy = gy * c;
            acc[0][l] += c;
            acc[1][l] += c * c;
            for (j = 0; j < 3; j++) {
                acc[2 + 6 * j][l] += p[j];
                acc[3 + 6 * j][l] += p[j] * u;
                acc[4 + 6 * j][l] += p[j] * v;
                acc[5 + 6 * j][l] += p[j] * uu;
                acc[6 + 6 * j][l] += p[j] * uv;
                acc[7 + 6 * j][l] += p[j] * vv;
            }
            acc[20][l] += gx; acc[21][l] += gx * u; acc[22][l] += gx * v;
            acc[23][l] += gy; acc[24][l] += gy * u; acc[25][l] += gy * v;
            acc[26][l] += cx; acc[27][l] += cx * u; acc[28][l] += cx * v;
            acc[29][l] += cy; acc[30][l] += cy * u; acc[31][l] += cy * v;
            acc[32][l] += wx * gx; acc[33][l] += wx * gy; acc[34][l] += wy * gy;
            acc[35][l] += wx; acc[36][l] += wy; acc[37][l] += wx * c; acc[38][l] += wy * c;
        }
}

/* The template pixels and sums of k about (x, y) on g (inside it), the
 * kernels the CPU has; returns the centre sample. */
static float lk_template_sums(const lk *k, const epr_features_gray *g, double x, double y, float *grid,
                              double S[EPR_FLK_TSUMS])
{
    float acc[EPR_FLK_TSUMS][8], piv;
    epr_flk_tmpl t;
    int r = k->r, ix = (int)(x - r - 1), iy = (int)(y - r - 1);
    t.p = g->data + (size_t)iy * g->stride + (size_t)ix;
    t.stride = g->stride;
    t.fx = (float)(x - r - 1 - ix);
    t.fy = (float)(y - r - 1 - iy);
    t.r = r; t.npad = k->npad; t.grid = grid;
    t.tv = k->tv; t.tgx = k->tgx; t.tgy = k->tgy; t.wgx = k->wgx; t.wgy = k->wgy;
    t.wt = k->wt; t.u = k->u; t.v = k->v;
#if EPR_FEATURES_HAVE_AVX2
    if (k->avx2) {
        piv = epr_features_lk_tpx_avx2(&t);
        epr_features_lk_tsums_avx2(&t, acc);
    } else
#endif
    {
        piv = epr_features_lk_tpx(&t);
        epr_features_lk_tsums(&t, acc);
    }
    lk_lanes(k, acc, EPR_FLK_TSUMS, S);
    return piv;
}

/* H = sum J J^T, J = (gx u, gy u, gx v, gy v, gx, gy), from the moment
 * sums S[2 + 6 q + m] (q: xx, xy, yy; m: 1, u, v, u^2, uv, v^2), lower
 * triangle. */
static void lk_hessian(const double *S, double *H)
{
    /* Per Jacobian entry: its gradient (0 x, 1 y) and factor (0: 1, 1: u, 2: v). */
    static const int gq[6] = {0, 1, 0, 1, 0, 1}, mono[6] = {1, 1, 2, 2, 0, 0};
    /* The monomial index of the product of two factors. */
    static const int prod[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
    int j, q;
    for (j = 0; j < 6; j++)
        for (q = 0; q <= j; q++)
            H[j * 6 + q] = S[2 + 6 * (gq[j] + gq[q]) + prod[mono[j]][mono[q]]];
}

/* Whether the template's gradients fix a point where its edges meet:
 * the one nearest, in least squares, to the lines through each pixel
 * along its edge (sum g g^T (c - p) = 0, Forstner's corner), into k->cw
 * relative to the centre, and the squared gradient-weighted RMS distance
 * of those lines from it into k->cmiss, from the unweighted moment sums
 * S (see lk_hessian). Not when the gradients' matrix is near rank one (an
 * edge): its smaller eigenvalue under REFINE_CORNER_COND of the larger. */
#define REFINE_CORNER_COND 0.05
static int lk_corner(lk *k, const double *S)
{
    double a = S[2], b = S[8], d = S[14], det = a * d - b * b, tr = a + d;
    double bx = S[3] + S[10], by = S[9] + S[16], cx, cy;
    /* det / tr^2 = l1 l2 / (l1 + l2)^2 >= q / (1 + q)^2 for l2 >= q l1 */
    if (!(det * (1.0 + REFINE_CORNER_COND) * (1.0 + REFINE_CORNER_COND) >= REFINE_CORNER_COND * tr * tr) ||
        !(tr > 0.0))
        return 0;
    cx = (d * bx - b * by) / det;
    cy = (a * by - b * bx) / det;
    k->cw[0] = cx;
    k->cw[1] = cy;
    /* sum (g . (p - c))^2 = sum (g . p)^2 - 2 c . sum g g^T p + c^T (sum g g^T) c */
    k->cmiss = ((S[5] + 2.0 * S[12] + S[19]) - 2.0 * (cx * bx + cy * by) +
                (a * cx * cx + 2.0 * b * cx * cy + d * cy * cy)) / tr;
    return isfinite(cx) && isfinite(cy) && isfinite(k->cmiss);
}

/* The template about (x, y) on the left image (grid: (2 r + 3)^2 floats
 * of scratch), its factored H and constant sums: 2; 1 when H is singular
 * (a change of shape leaves the patch alike: a corner at its centre; the
 * translation steps can still be made); 0 when it leaves the image or is
 * flat. Values relative to the centre sample until the mean is known
 * (less cancellation in float). */
static int lk_template(lk *k, const epr_features_gray *g, double x, double y, float *grid)
{
    int i, r = k->r;
    double S[EPR_FLK_TSUMS], mean, ss;
    float piv, fm;
    if (!lk_inside(g, x - r - 1, y - r - 1) || !lk_inside(g, x + r + 1, y + r + 1))
        return 0;
    piv = lk_template_sums(k, g, x, y, grid, S);
    mean = S[0] / k->n;
    fm = (float)mean;
    for (i = 0; i < k->n; i++)
        k->tv[i] -= fm;
    k->tmean = piv + (double)fm;
    ss = S[1] - S[0] * mean;
    lk_hessian(S, k->H);
    k->Hw[0] = S[32]; k->Hw[1] = S[33]; k->Hw[2] = S[34];
    k->Ht[0] = S[2]; k->Ht[1] = S[8]; k->Ht[2] = S[14];
    k->sj[0] = S[21]; k->sj[1] = S[24]; k->sj[2] = S[22]; k->sj[3] = S[25]; k->sj[4] = S[20]; k->sj[5] = S[23];
    k->sjt[0] = S[27]; k->sjt[1] = S[30]; k->sjt[2] = S[28]; k->sjt[3] = S[31]; k->sjt[4] = S[26]; k->sjt[5] = S[29];
    for (i = 0; i < 6; i++)   /* sum J (c - mean) */
        k->sjt[i] -= (double)fm * k->sj[i];
    k->sjw[0] = S[35]; k->sjw[1] = S[36];
    k->sjtw[0] = S[37] - (double)fm * S[35];
    k->sjtw[1] = S[38] - (double)fm * S[36];
    k->tnorm = ss > 0.0 ? sqrt(ss) : 0.0;
    k->corner = lk_corner(k, S);
    /* Flat: under one grey level of contrast per pixel on average. */
    return ss >= (double)k->n ? 1 + epr_k_chol_factor(k->H, 6) : 0;
}

void epr_features_lk_sums(const epr_flk_pass *q, float acc[EPR_FLK_SUMS][8])
{
    int i;
    memset(acc, 0, sizeof(float) * EPR_FLK_SUMS * 8);
    for (i = 0; i < q->n; i++) {
        const float u = q->u[i], v = q->v[i];
        const float x = (q->a[0] * u + q->a[1] * v) + q->f[0], y = (q->a[2] * u + q->a[3] * v) + q->f[1];
        const int ix = (int)x, iy = (int)y, l = i & 7;
        const float fx = x - (float)ix, fy = y - (float)iy;
        const uint8_t *p = q->p + (size_t)iy * q->stride + (size_t)ix, *p1 = p + q->stride;
        const float a = (float)p[0] + fx * ((float)p[1] - (float)p[0]);
        const float b = (float)p1[0] + fx * ((float)p1[1] - (float)p1[0]);
        const float c = (a + fy * (b - a)) - q->piv, ex = q->gx[i] * c, ey = q->gy[i] * c;
        acc[0][l] += c;
        acc[1][l] += c * c;
        acc[2][l] += c * q->tv[i];
        acc[3][l] += ex;
        acc[4][l] += ex * u;
        acc[5][l] += ex * v;
        acc[6][l] += ey;
        acc[7][l] += ey * u;
        acc[8][l] += ey * v;
    }
}

/* One pass over the right image under the current warp: the sums of k
 * (mean, norm, dot, bj). 0 when a sample leaves the image (the warp is
 * affine: the patch is inside when its four corners are, by a margin
 * that the float positions cannot cross) or the patch is flat. */
static int lk_pass(lk *k, const epr_features_gray *g)
{
    double lo[2] = {1e300, 1e300}, sum[EPR_FLK_SUMS], r = k->r, sii;
    float acc[EPR_FLK_SUMS][8];
    epr_flk_pass q;
    int j, ox, oy;
    for (j = 0; j < 4; j++) {
        double cu = (j & 1) ? r : -r, cv = (j & 2) ? r : -r;
        double x = k->A[0] * cu + (k->A[1] * cv + k->t[0]), y = k->A[2] * cu + (k->A[3] * cv + k->t[1]);
        if (!(x >= 0.0 && y >= 0.0 && x < g->width - 1 - 1.0 / 256 && y < g->height - 1 - 1.0 / 256))
            return 0;
        lo[0] = x < lo[0] ? x : lo[0];
        lo[1] = y < lo[1] ? y : lo[1];
    }
    ox = (int)lo[0];
    oy = (int)lo[1];
    q.p = g->data + (size_t)oy * g->stride + (size_t)ox;
    q.stride = g->stride;
    for (j = 0; j < 4; j++)
        q.a[j] = (float)k->A[j];
    q.f[0] = (float)(k->t[0] - ox);
    q.f[1] = (float)(k->t[1] - oy);
    q.piv = (float)k->tmean;
    q.u = k->u; q.v = k->v; q.tv = k->tv;
    q.gx = k->tonly ? k->wgx : k->tgx;
    q.gy = k->tonly ? k->wgy : k->tgy;
    q.n = k->n;
#if EPR_FEATURES_HAVE_AVX2
    if (k->avx2 && g->stride * (size_t)g->height <= 0x7FFFFFFF)
        epr_features_lk_sums_avx2(&q, acc);
    else
#endif
        epr_features_lk_sums(&q, acc);
    lk_lanes(k, acc, EPR_FLK_SUMS, sum);
    k->imean = sum[0] / k->n;
    sii = sum[1] - sum[0] * k->imean;
    k->inorm = sii > 0.0 ? sqrt(sii) : 0.0;
    k->dot = sum[2];   /* sum tv = 0 to rounding: the mean need not be removed */
    k->bj[0] = sum[4]; k->bj[1] = sum[7]; k->bj[2] = sum[5]; k->bj[3] = sum[8];
    k->bj[4] = sum[3]; k->bj[5] = sum[6];
    return sii > 0.0;
}

/* One Gauss-Newton step from the pass sums: the update p solves H p =
 * J^T e, e the right patch (zero mean) scaled to the template's norm
 * minus the template; the warp becomes W o W(p)^-1. Returns 0 when the
 * step is not finite or the update is singular; *step receives the
 * largest change of a right position over the patch's corners (px). */
static int lk_step(lk *k, double *step)
{
    double b[6], p[6] = {0}, s = k->tnorm / k->inorm, M[4], det, Mi[4], A[4], d0, d1;
    int j;
    for (j = 0; j < 6; j++)
        b[j] = s * (k->bj[j] - k->imean * k->sj[j]) - k->sjt[j];
    if (k->tonly) {
        const double *h = k->Hw;
        b[4] = s * (k->bj[4] - k->imean * k->sjw[0]) - k->sjtw[0];
        b[5] = s * (k->bj[5] - k->imean * k->sjw[1]) - k->sjtw[1];
        double dt = h[0] * h[2] - h[1] * h[1];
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

/* Share of the translation's information an affine fit keeps, below
 * which its point is not determined (the board corners of epirect synth
 * --target chessboard --seed 28: 0.006-0.18; its other matches: median
 * 0.76, 5% under 0.19). */
#define REFINE_MIN_TINFO 0.2

/* Whether the affine fit of the template in k leaves its centre's
 * translation undetermined: the information on t once the shape is
 * fitted too (the Schur complement of the shape block, L22 L22^T of the
 * factor L of H, t last) is in some direction under REFINE_MIN_TINFO of
 * that of t alone (Ht): the smaller generalised eigenvalue of the pair.
 * So it is when the patch's edges meet off its centre (a chessboard's
 * corner seen from a point beside it): a change of scale about where
 * they meet leaves the patch as it is and moves the centre, and the
 * affine point slides by that scale error times the distance. */
static int lk_loose(const lk *k)
{
    const double *L = k->H, a = k->Ht[0], b = k->Ht[1], d = k->Ht[2];
    double s00 = L[28] * L[28], s01 = L[34] * L[28], s11 = L[34] * L[34] + L[35] * L[35];
    double det = a * d - b * b, q = s00 * d + s11 * a - 2.0 * s01 * b, sdet = s00 * s11 - s01 * s01;
    double disc = q * q - 4.0 * det * sdet;
    /* the smaller root of det x^2 - q x + sdet, as 2 sdet / (q + sqrt(disc)) */
    return 2.0 * sdet < REFINE_MIN_TINFO * (q + sqrt(disc > 0.0 ? disc : 0.0));
}

/* The warp of k back to the start of match m (lin: its linear part,
 * NULL the identity). */
static void lk_start(lk *k, const epr_match *m, const float *lin)
{
    k->A[0] = lin ? lin[0] : 1.0; k->A[1] = lin ? lin[1] : 0.0;
    k->A[2] = lin ? lin[2] : 0.0; k->A[3] = lin ? lin[3] : 1.0;
    k->t[0] = m->x1;
    k->t[1] = m->y1;
}

/* Gauss-Newton on the template in k, affine from the start (lin, (x1,
 * y1)) or (tonly) translation from the current warp: the final NCC into
 * *ncc; 0 when a sample left the image or a step failed. */
static int lk_run(lk *k, const epr_features_refine_config *c, const epr_features_gray *r,
                  const epr_match *m, const float *lin, double *ncc)
{
    double step = 0.0;
    int it;
    if (!k->tonly)
        lk_start(k, m, lin);
    if (!lk_pass(k, r))
        return 0;
    for (it = 0; it < c->iterations; it++) {
        if (!lk_step(k, &step) || !lk_pass(k, r))
            return 0;
        if (step < (k->tonly ? 5e-3 : 5e-2))
            break;
    }
    *ncc = k->dot / (k->inorm * k->tnorm);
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

/* Align the template about m's left point (made here) from m's right
 * point and lin; 1 when kept, with the right point in (*x1, *y1), the
 * NCC in *ncc and whether the affine fit left it loose (lk_loose) in
 * *loose. First the affine alignment of the whole template: the shape
 * (foreshortening, the rest of the start's 12 degree and half octave
 * steps) and the correlation that decides. But an affine fit of a corner
 * patch trades translation against a spurious shape (a few percent of
 * scale absorbs a blur difference): its right point is then off by that
 * shape error times the distance of the patch's texture from its centre.
 * So the point comes from translation steps with that shape kept, each
 * pixel weighted by the biweight of its distance from the centre (on the
 * epirect synth 640x480 pair: held-out error 0.058 px against 0.150 with
 * the affine point). With c->loose, when the affine fit does not
 * determine the point at all, the translation steps start again from the
 * start's warp, and must correlate too. */
static int refine_at(lk *k, const epr_features_refine_config *c, const epr_features_gray *l,
                     const epr_features_gray *r, const epr_match *m, const float *lin, double *x1,
                     double *y1, double *ncc, int *loose)
{
    double na = -1.0, nw = -1.0;
    int lo;
    *ncc = -1.0;
    *loose = 0;
    if (lk_template(k, l, m->x0, m->y0, k->grid) != 2)
        return 0;
    k->tonly = 0;
    if (!lk_run(k, c, r, m, lin, &na))
        return 0;
    *ncc = na;
    if (!lk_ok(k, c, m, na))
        return 0;
    k->tonly = 1;
    *loose = lk_loose(k);
    lo = c->loose && *loose;
    if (lo)
        lk_start(k, m, lin);
    if (!lk_run(k, c, r, m, lin, &nw) || !lk_ok(k, c, m, lo && nw < na ? nw : na))
        return 0;
    *x1 = k->t[0];
    *y1 = k->t[1];
    return 1;
}

/* Most re-templates of lk_recentre, how far (in template half-sides) its
 * point may move in all, and how far (RMS, px) the edges' lines may miss
 * the corner it ends on: a point-sampled chessboard's corners 0.7-1.2
 * (staircase edges; tests/test_features.c, epirect synth --target
 * chessboard), textured patches 1.06-3.9 (those of epirect synth's
 * 640x480 pair that the affine fit leaves loose; over 2: their recentred
 * matches 0.6-3.7 px off the true F). */
#define REFINE_RECENTRE_STEPS 6
#define REFINE_RECENTRE_REACH 0.75
#define REFINE_CORNER_RMS 1.5

/* Move (*x, *y), whose template is in k, onto the template's corner
 * (lk_corner), re-made there, until the move is under 0.01 px; 0 when no
 * corner is fixed, its edges miss it (REFINE_CORNER_RMS), it leaves the
 * image or lies farther than REFINE_RECENTRE_REACH r from the start. */
static int lk_recentre(lk *k, const epr_features_gray *l, double *x, double *y)
{
    const double x0 = *x, y0 = *y, reach = REFINE_RECENTRE_REACH * k->r;
    int it;
    for (it = 0; it < REFINE_RECENTRE_STEPS; it++) {
        double dx = k->cw[0], dy = k->cw[1];
        if (!k->corner)
            return 0;
        *x += dx;
        *y += dy;
        if ((*x - x0) * (*x - x0) + (*y - y0) * (*y - y0) > reach * reach || !lk_template(k, l, *x, *y, k->grid))
            return 0;
        if (k->corner && k->cw[0] * k->cw[0] + k->cw[1] * k->cw[1] < 1e-4)
            return k->cmiss <= REFINE_CORNER_RMS * REFINE_CORNER_RMS;
    }
    return 0;
}

/* Align one match m into *o (kept: 1) and its NCC into *ncc (see
 * refine_at). With c->recentre, a match the affine fit leaves loose has
 * its left point moved onto its patch's corner (lk_recentre): there a
 * change of shape about the corner moves no point, so translation steps
 * with the first fit's shape (from where that fit's warp takes the moved
 * point) give the right point; it stands when those steps are kept
 * (lk_ok: within max_shift of that start, at min_ncc). Else the first
 * fit's point does. */
static int refine_one(lk *k, const epr_features_refine_config *c, const epr_features_gray *l,
                      const epr_features_gray *r, const epr_match *m, const float *lin, epr_match *o,
                      double *ncc)
{
    epr_match mm = *m;
    double q;
    int loose;
    *o = *m;
    if (!refine_at(k, c, l, r, m, lin, &o->x1, &o->y1, ncc, &loose))
        return 0;
    if (!loose || !c->recentre || !lk_recentre(k, l, &mm.x0, &mm.y0))
        return 1;
    mm.x1 = o->x1 + k->A[0] * (mm.x0 - m->x0) + k->A[1] * (mm.y0 - m->y0);
    mm.y1 = o->y1 + k->A[2] * (mm.x0 - m->x0) + k->A[3] * (mm.y0 - m->y0);
    k->t[0] = mm.x1;
    k->t[1] = mm.y1;
    k->tonly = 1;
    if (!lk_run(k, c, r, &mm, NULL, &q) || !lk_ok(k, c, &mm, q))
        return 1;
    o->x0 = mm.x0;
    o->y0 = mm.y0;
    o->x1 = k->t[0];
    o->y1 = k->t[1];
    *ncc = q;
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

/* The template arrays of k in w (radius r): the pixel offsets, the
 * entries past the pixels zero (the pass reads groups of 8). */
static void lk_layout(lk *k, int r, float *w)
{
    int i, side = 2 * r + 1, pad = (int)refine_pad(r);
    k->r = r;
    k->n = side * side;
    k->npad = pad;
    k->tv = w; k->tgx = w + pad; k->tgy = w + 2 * pad; k->wgx = w + 3 * pad; k->wgy = w + 4 * pad;
    k->u = w + 5 * pad; k->v = w + 6 * pad; k->wt = w + 7 * pad; k->grid = w + 8 * pad;
    memset(w, 0, (size_t)pad * REFINE_FLOATS * sizeof *w);
    for (i = 0; i < k->n; i++) {
        k->u[i] = (float)(i % side - r);
        k->v[i] = (float)(i / side - r);
        k->wt[i] = lk_weight(r, i % side - r, i / side - r);
    }
    k->avx2 = epr_features_kernel_available(EPR_FEATURES_KERNEL_AVX2);
}

epr_status epr_features_refine(const epr_features_refine_config *cfg, const epr_features_gray *left,
                               const epr_features_gray *right, const epr_match *in, const float *linear,
                               size_t n, void *work, size_t work_bytes, epr_match *out, float *ncc,
                               uint8_t *kept, size_t *n_kept)
{
    epr_features_refine_config c;
    epr_status s;
    lk k;
    size_t i;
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
    w = (float *)(void *)((uint8_t *)work + ((4 - (uintptr_t)work % 4) % 4));
    lk_layout(&k, c.radius, w);
    for (i = 0; i < n; i++) {
        double q;
        epr_match m = in[i], o;
        kept[i] = (uint8_t)refine_one(&k, &c, left, right, &m, linear ? linear + 4 * i : NULL, &o, &q);
        out[i] = kept[i] ? o : m;
        *n_kept += kept[i];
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
