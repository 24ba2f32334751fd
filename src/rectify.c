/* rectify: closed-form minimal rotations (eq. 9-11), a Levenberg-Marquardt
 * refinement that keeps Hi = Knew Ri Ki^-1, gauge choice, framing and the
 * quality figures. No heap, no globals; every buffer is on the stack and of
 * fixed size except the caller's inlier mask.
 *
 * Model (uncalibrated): Ki = [fi 0 cx; 0 fi cy + dyi; 0 0 1] with (cx, cy)
 * the image centre, Knew = [f0 0 cx; 0 f0 cy; 0 0 1], Gi = Knew Ri Ki^-1.
 * The rectified F is [1 0 0]_x, so F = G1^T [1 0 0]_x G0.
 * A rotation Rx(a) of BOTH cameras about the rectified x axis (the baseline)
 * leaves F unchanged (Rx^T [i]_x Rx = [i]_x): that gauge is fixed during the
 * refinement by giving camera 0 no x increment, and chosen afterwards to
 * minimise distortion.
 *
 * In this file, in order: helpers; the selection of matches; the model and
 * its cost; Levenberg-Marquardt; the closed-form start; distortion and
 * rectification error; framing; gauge; parameters and checks; the
 * uncalibrated stages (multi-start refinement, re-classification,
 * framing, refusal) and entry points; the calibrated path.
 */
#include "epirect/rectify.h"
#include "epirect/rotation.h"
#include "epirect/min_rotation.h"
#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include "kernel/const.h"
#include "kernel/lm.h"
#include "kernel/mat3.h"
#include "kernel/rotation.h"
#include "kernel/chol.h"
#include "kernel/sampson.h"

#define N_ROTATION_PARAMS 5      /* 2 for camera 0 (the gauge fixes its x), 3 for camera 1 */
#define NP_MAX 8                 /* parameters of the largest model */
static const double k_diff_step = 1e-6;  /* central differences: rad, log f, dy/f */
static const double k_max_dim = 1e6;     /* largest image side (EPR_ERR_SIZE) */
/* EPR_ERR_NO_CONVERGENCE when the refined cameras leave the inliers with an
 * RMS residual above this many RANSAC thresholds (see rectify.h). */
static const double k_fail_rms_factor = 3.0;
static const int k_fail_min_iterations = 20;
/* An epipole with |ez| * this <= its distance from the centre is at infinity. */
static const double k_epipole_infinite = 1e12;
/* Full framing: output at most this many times the input in each
 * direction; sizes rounded up but for this much rounding slack. */
static const double k_full_cap = 8.0;
static const double k_full_ceil_slack = 1e-9;
/* The shear's quadratic is solved as linear below this relative size of
 * its leading coefficient. */
static const double k_shear_linear_rel = 1e-12;

/* ------------------------------------------------------------ helpers */

/* An image size the library accepts (else EPR_ERR_SIZE). */
static int size_ok(int w, int h)
{
    return w >= 2 && h >= 2 && w <= k_max_dim && h <= k_max_dim;
}

static void rot_x(double a, epr_mat3 *R)
{
    double w[3];
    w[0] = a; w[1] = 0.0; w[2] = 0.0;
    epr_k_rot_exp(w, R->m);
}

/* Re-orthonormalise a rotation that has accumulated rounding (Gram-Schmidt
 * on the rows), so long refinements stay on SO(3). */
static void reorthonormalise(epr_mat3 *R)
{
    double *a = R->m, *b = R->m + 3, *c = R->m + 6, n, d;
    n = epr_k_v3_len(a);
    a[0] /= n; a[1] /= n; a[2] /= n;
    d = epr_k_v3_dot(a, b);
    b[0] -= d * a[0]; b[1] -= d * a[1]; b[2] -= d * a[2];
    n = epr_k_v3_len(b);
    b[0] /= n; b[1] /= n; b[2] /= n;
    epr_k_v3_cross(a, b, c);
}

static int is_upper_K(const epr_mat3 *K)
{
    return K->m[3] == 0.0 && K->m[6] == 0.0 && K->m[7] == 0.0 &&
           K->m[0] > 0.0 && K->m[4] > 0.0 && K->m[8] > 0.0;
}

/* Calibrated K: upper triangular (else EPR_ERR_ARG), regular by the
 * relative test of epr_mat3_inverse (else EPR_ERR_SINGULAR; K = 0 included),
 * positive diagonal (else EPR_ERR_ARG: a mirrored camera). */
static epr_status check_calibrated_K(const epr_mat3 *K)
{
    epr_mat3 Ki;
    epr_status st;
    if (K->m[3] != 0.0 || K->m[6] != 0.0 || K->m[7] != 0.0) return EPR_ERR_ARG;
    st = epr_mat3_inverse(K, &Ki);
    if (st != EPR_OK) return st;
    return is_upper_K(K) ? EPR_OK : EPR_ERR_ARG;
}

static void frob_normalise(epr_mat3 *F)
{
    double s = 0.0;
    int i;
    for (i = 0; i < 9; i++) s += F->m[i] * F->m[i];
    s = sqrt(s);
    if (s > 0.0)
        for (i = 0; i < 9; i++) F->m[i] /= s;
}

/* F = G1^T [1 0 0]_x G0: x1^T F x0 = (G1 x1)_3 (G0 x0)_2 - (G1 x1)_2 (G0 x0)_3. */
static void rectified_F(const epr_mat3 *G0, const epr_mat3 *G1, epr_mat3 *F)
{
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++)
            F->m[3 * r + c] = G1->m[6 + r] * G0->m[3 + c] - G1->m[3 + r] * G0->m[6 + c];
}

/* The Sampson terms of m under F (one copy of the code for both uses). */
static epr_k_epi sampson_terms(const epr_mat3 *F, const epr_match *m)
{
    return epr_k_epi_terms(F->m, m->x0, m->y0, m->x1, m->y1);
}

/* Squared Sampson distance of m under F for an inlier test: +Inf on both
 * epipoles (kernel/sampson.h: never an inlier, so a selected match always
 * has the signed residual the refinement needs). */
static double sampson2_of(const epr_mat3 *F, const epr_match *m)
{
    epr_k_epi t = sampson_terms(F, m);
    return epr_k_sampson2_inl(t.e, epr_k_epi_den(&t));
}

/* Rectified y of (x, y) under the last two rows g of a homography; *ok = 0
 * when w <= 0 (behind the camera). */
static double rect_y(const double *g, double x, double y, int *ok)
{
    double v = g[0] * x + g[1] * y + g[2];
    double w = g[3] * x + g[4] * y + g[5];
    if (!(w > 0.0)) { *ok = 0; return 0.0; }
    return v / w;
}

/* ------------------------------------------------------------ selection */

/* The matches that take part: mask[j] != 0 when there is a mask; else,
 * when by_F, those whose squared Sampson distance under F is below t2 (the
 * re-classified inliers of a caller who gave no mask); else all. */
typedef struct selection {
    const unsigned char *mask;
    bool by_F;
    epr_mat3 F;
    double t2;
} selection;

static int selected(const selection *sel, const epr_match *m, size_t j)
{
    if (sel->mask) return sel->mask[j] != 0;
    return !sel->by_F || sampson2_of(&sel->F, &m[j]) < sel->t2;
}

static size_t count_selected(const selection *sel, const epr_match *m, size_t n)
{
    size_t j, c = 0;
    for (j = 0; j < n; j++) c += (size_t)selected(sel, m, j);
    return c;
}

/* ------------------------------------------------------------ the model */

typedef struct model {
    epr_mat3 R0, R1;
    double f0, f1;      /* focal lengths (px) */
    double dy1;         /* vertical principal-point offset of camera 1 (px) */
} model;

typedef struct setup {
    const epr_match *m;
    size_t n;
    selection sel;      /* the matches refined on */
    double cx, cy;
    bool have_K;
    const epr_mat3 *K0, *K1;  /* fixed intrinsics when have_K */
    unsigned free_flags;
    int np;             /* parameters: 5 rotations (+ f0) (+ f1) (+ dy1) */
    int idx_f0, idx_f1, idx_dy1;  /* -1 when absent */
    epr_rectify_cost cost;
    bool shear;         /* Loop-Zhang shear after the rotation (per image) */
} setup;

typedef struct evalctx { epr_mat3 G0, G1, F; } evalctx;

/* What a residual needs of an evaluated model: F (Sampson cost) or the
 * last two rows of G0 and G1 (vertical cost). The refinement keeps one per
 * perturbed model, so it is kept small. */
typedef union resmodel {
    epr_mat3 F;
    struct { double g0[6], g1[6]; } v;
} resmodel;

static void model_K(const setup *s, const model *md, epr_mat3 *K0, epr_mat3 *K1, epr_mat3 *Kn)
{
    if (s->have_K) {
        *K0 = *s->K0;
        *K1 = *s->K1;
        *Kn = *s->K0;
        return;
    }
    /* NOLINTNEXTLINE(clang-analyzer-core.CallAndMessage): f0 is set when !have_K */
    epr_k_m3_intrinsics(md->f0, s->cx, s->cy, K0->m);
    epr_k_m3_intrinsics(md->f1, s->cx, s->cy + md->dy1, K1->m);
    *Kn = *K0;
}

static epr_status model_eval(const setup *s, const model *md, evalctx *e)
{
    epr_mat3 K0, K1, Kn, K0i, K1i, t;
    model_K(s, md, &K0, &K1, &Kn);
    if (!epr_k_m3_inv_upper(K0.m, K0i.m) || !epr_k_m3_inv_upper(K1.m, K1i.m)) return EPR_ERR_SINGULAR;
    epr_k_m3_mul(Kn.m, md->R0.m, t.m);
    epr_k_m3_mul(t.m, K0i.m, e->G0.m);
    epr_k_m3_mul(Kn.m, md->R1.m, t.m);
    epr_k_m3_mul(t.m, K1i.m, e->G1.m);
    rectified_F(&e->G0, &e->G1, &e->F);
    return EPR_OK;
}

static void resmodel_of(const setup *s, const evalctx *e, resmodel *rm)
{
    int i;
    if (s->cost != EPR_RECTIFY_COST_VERTICAL) {
        rm->F = e->F;
        return;
    }
    for (i = 0; i < 6; i++) {
        rm->v.g0[i] = e->G0.m[3 + i];
        rm->v.g1[i] = e->G1.m[3 + i];
    }
}

/* Residual of match m; 0 on success, -1 if not computable (a point behind
 * its camera, or, for the Sampson cost, both points on the epipoles). */
static int residual(const setup *s, const resmodel *rm, const epr_match *m, double *r)
{
    epr_k_epi t;
    if (s->cost == EPR_RECTIFY_COST_VERTICAL) {
        int ok = 1;
        double y0 = rect_y(rm->v.g0, m->x0, m->y0, &ok);
        double y1 = rect_y(rm->v.g1, m->x1, m->y1, &ok);
        if (!ok) return -1;
        *r = y0 - y1;
        return 0;
    }
    t = sampson_terms(&rm->F, m);
    return epr_k_sampson_signed(t.e, epr_k_epi_den(&t), r, NULL) ? 0 : -1;
}

/* md + delta: left-multiplied rotation increments (camera 0 has no x
 * increment: the gauge), log-focal and offset increments. */
static void model_step(const setup *s, const model *md, const double *d, model *out)
{
    double w[3];
    epr_mat3 dR;
    model o = *md;
    w[0] = 0.0; w[1] = d[0]; w[2] = d[1];
    epr_k_rot_exp(w, dR.m);
    epr_k_m3_mul(dR.m, md->R0.m, o.R0.m);
    w[0] = d[2]; w[1] = d[3]; w[2] = d[4];
    epr_k_rot_exp(w, dR.m);
    epr_k_m3_mul(dR.m, md->R1.m, o.R1.m);
    reorthonormalise(&o.R0);
    reorthonormalise(&o.R1);
    if (s->idx_f0 >= 0) {
        double g = exp(d[s->idx_f0]);
        o.f0 = md->f0 * g;
        o.f1 = md->f1 * g;
    }
    if (s->idx_f1 >= 0) o.f1 *= exp(d[s->idx_f1]);
    else if (!s->have_K) o.f1 = o.f0;
    if (s->idx_dy1 >= 0) o.dy1 = md->dy1 + d[s->idx_dy1] * md->f0;
    *out = o;
}

/* Both image centres must stay in front of the turned cameras: the Sampson
 * cost cannot tell F from -F, and without this the refinement could walk
 * to a camera looking backwards (a mirrored image). */
static int centres_in_front(const setup *s, const evalctx *e)
{
    return e->G0.m[6] * s->cx + e->G0.m[7] * s->cy + e->G0.m[8] > 0.0 &&
           e->G1.m[6] * s->cx + e->G1.m[7] * s->cy + e->G1.m[8] > 0.0;
}

/* Sum of squared residuals over the selected matches; HUGE_VAL if invalid.
 * *count (may be NULL) receives the number of matches summed. */
static double model_cost(const setup *s, const model *md, size_t *count)
{
    evalctx e;
    resmodel rm;
    double sum = 0.0, r;
    size_t j, c = 0;
    if (model_eval(s, md, &e) != EPR_OK) return HUGE_VAL;
    if (!centres_in_front(s, &e)) return HUGE_VAL;
    resmodel_of(s, &e, &rm);
    for (j = 0; j < s->n; j++) {
        if (!selected(&s->sel, s->m, j)) continue;
        if (residual(s, &rm, &s->m[j], &r) != 0) return HUGE_VAL;
        sum += r * r;
        c++;
    }
    if (count) *count = c;
    return isfinite(sum) ? sum : HUGE_VAL;
}

/* ------------------------------------------------------ Levenberg-Marquardt */

/* The damping schedule is kernel/lm.h's (shared with the refinement of F). */
static const double k_lm_step2_tol = 1e-24;    /* converged: squared step below */
/* Converged on a flat valley too: where the data barely fix a parameter
 * (e.g. one focal length of a pair whose cameras hardly turn, whose best
 * value is at infinity) the cost keeps falling by a tiny relative amount
 * per iteration and never meets epr_k_lm_rel_tol. The refinement has
 * stalled when the last LM_FLAT_WINDOW iterations together lowered the
 * cost by less than k_flat_chi2 residual variances (cost / (count - np)):
 * a change of chi^2 by 1 is one standard deviation of one parameter, so
 * what is left to gain is below what the matches can tell apart. */
#define LM_FLAT_WINDOW 20
static const double k_flat_chi2 = 0.1;

typedef struct flat_window {
    double hist[LM_FLAT_WINDOW];   /* hist[i % window]: the cost after i iterations */
    double dof;                    /* selected matches - parameters */
} flat_window;

static void flat_init(flat_window *w, double cost, double dof)
{
    int i;
    for (i = 0; i < LM_FLAT_WINDOW; i++) w->hist[i] = cost;
    w->dof = dof;
}

/* Records the cost after `done` iterations; 1 when the valley is flat. */
static int flat_valley(flat_window *w, int done, double cost)
{
    double *h = &w->hist[done % LM_FLAT_WINDOW];
    int flat = done >= LM_FLAT_WINDOW && (*h - cost) * w->dof < k_flat_chi2 * cost;
    *h = cost;
    return flat;
}

/* The models md + k_diff_step along each parameter, evaluated: 0, or -1
 * if one cannot be. */
static int lm_perturbed(const setup *s, const model *md, resmodel *ep)
{
    double d[NP_MAX];
    int i, k;
    for (k = 0; k < s->np; k++) {
        model mp;
        evalctx e;
        for (i = 0; i < s->np; i++) d[i] = 0.0;
        d[k] = k_diff_step;
        model_step(s, md, d, &mp);
        if (model_eval(s, &mp, &e) != EPR_OK) return -1;
        resmodel_of(s, &e, &ep[k]);
    }
    return 0;
}

/* J^T J (np x np) and J^T r over the selected matches at md, the Jacobian
 * by forward differences (the cost LM compares is exact; a step direction
 * off by O(k_diff_step) costs nothing, and it halves the residuals
 * evaluated): 0, or -1 if a residual cannot be computed. */
static int lm_normal_equations(const setup *s, const model *md, double *JtJ, double *Jtr)
{
    resmodel r0, ep[NP_MAX];
    evalctx e;
    int np = s->np, i, k;
    size_t j;
    if (model_eval(s, md, &e) != EPR_OK) return -1;
    resmodel_of(s, &e, &r0);
    if (lm_perturbed(s, md, ep) != 0) return -1;
    for (i = 0; i < np * np; i++) JtJ[i] = 0.0;
    for (i = 0; i < np; i++) Jtr[i] = 0.0;
    for (j = 0; j < s->n; j++) {
        double r, rp, J[NP_MAX];
        if (!selected(&s->sel, s->m, j)) continue;
        if (residual(s, &r0, &s->m[j], &r) != 0) return -1;
        for (k = 0; k < np; k++) {
            if (residual(s, &ep[k], &s->m[j], &rp) != 0) return -1;
            J[k] = (rp - r) / k_diff_step;
        }
        for (k = 0; k < np; k++) {
            Jtr[k] += J[k] * r;
            for (i = 0; i <= k; i++) JtJ[k * np + i] += J[k] * J[i];
        }
    }
    for (k = 0; k < np; k++)
        for (i = 0; i < k; i++) JtJ[i * np + k] = JtJ[k * np + i];
    return 0;
}

/* One LM step from *md (cost *cost): raise *lambda until a damped step
 * lowers the cost, then take it. Returns 1 when converged (the decrease or
 * the step is negligible, or no step lowers the cost: a minimum). */
static int lm_damped_step(const setup *s, model *md, const double *JtJ, const double *Jtr,
                          double *lambda, double *cost)
{
    int np = s->np, k;
    for (;;) {
        double A[NP_MAX * NP_MAX], dx[NP_MAX], newcost, step2 = 0.0;
        model trial;
        epr_k_lm_damped(JtJ, Jtr, np, *lambda, A, dx);
        if (epr_k_chol_solve(A, np, dx, dx)) {
            model_step(s, md, dx, &trial);
            newcost = model_cost(s, &trial, NULL);
            for (k = 0; k < np; k++) step2 += dx[k] * dx[k];
            if (newcost < *cost) {
                double rel = (*cost - newcost) / (*cost > 0.0 ? *cost : 1.0);
                *md = trial;
                *cost = newcost;
                *lambda = epr_k_lm_accepted(*lambda);
                return rel < epr_k_lm_rel_tol || step2 < k_lm_step2_tol;
            }
            if (step2 < k_lm_step2_tol) return 1;
        }
        if (epr_k_lm_rejected(lambda)) return 1;
    }
}

/* Levenberg-Marquardt from *md on the selected matches, at most max_it
 * iterations (*iters receives the number done, *cost_out the final cost).
 * Returns 1 when converged, 0 when the iteration cap was hit, -1 when the
 * start itself is invalid. */
static int lm_refine(const setup *s, model *md, int max_it, int *iters, double *cost_out)
{
    double lambda = epr_k_lm_lambda0, JtJ[NP_MAX * NP_MAX], Jtr[NP_MAX];
    flat_window fw;
    int it, converged = 0;
    size_t cnt = 0;
    double cost = model_cost(s, md, &cnt);
    *iters = 0;
    if (!(cost < HUGE_VAL) || cnt < (size_t)s->np + 1) return -1;
    flat_init(&fw, cost, (double)(cnt - (size_t)s->np));
    for (it = 0; it < max_it && !converged; it++) {
        if (lm_normal_equations(s, md, JtJ, Jtr) != 0) return -1;
        *iters = it + 1;
        converged = lm_damped_step(s, md, JtJ, Jtr, &lambda, &cost) || flat_valley(&fw, it + 1, cost);
    }
    if (cost_out) *cost_out = cost;
    return converged;
}

/* --------------------------------------------------------- closed form */

/* Fraction 1 - r/d of the way from the farthest corner to the horizon line
 * of the minimal rotation (see epipole_margin in rectify.h); 1 for an
 * epipole at infinity. Returns < 0 for an epipole inside the image. */
static double epipole_clearance(const epr_vec3 *e, int w, int h)
{
    double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1);
    double ex = e->v[0], ey = e->v[1], ez = e->v[2];
    double dx, dy, d, r = 0.0;
    int i;
    /* d = |e/ez - c| computed without dividing by a tiny ez. */
    dx = ex - cx * ez;
    dy = ey - cy * ez;
    d = hypot(dx, dy);
    if (d == 0.0) return -1.0;
    if (fabs(ez) * k_epipole_infinite <= d) return 1.0;
    dx /= d; dy /= d;
    for (i = 0; i < 4; i++) {
        double px = (i & 1) ? (w - 1) - cx : -cx;
        double py = (i & 2) ? (h - 1) - cy : -cy;
        double pr = px * dx + py * dy;
        if (pr > r) r = pr;
    }
    d /= fabs(ez);
    return 1.0 - r / d;
}

/* EPR_ERR_EPIPOLE_IN_IMAGE unless both epipoles clear their image by the
 * margin (epipole_margin in rectify.h). */
static epr_status epipoles_clear(const epr_vec3 *e0, const epr_vec3 *e1, int w, int h, double margin)
{
    if (epipole_clearance(e0, w, h) < margin || epipole_clearance(e1, w, h) < margin)
        return EPR_ERR_EPIPOLE_IN_IMAGE;
    return EPR_OK;
}

/* Each in-plane turn was reduced to (-90, 90] degrees on its own, so the
 * two x axes may point opposite ways along the baseline (a roll near 90
 * degrees, or a relative roll beyond it). Then B (see closed_form_start)
 * is a reflection, det B < 0, and no Rx(b) can align rows: turn one camera
 * by a further 180 degrees about its optical axis: the one whose |phi| is
 * larger, so the larger in-plane turn stays as small as possible. E is
 * updated to match. */
static void align_x_axes(epr_min_rotation_result *mr0, epr_min_rotation_result *mr1, epr_mat3 *E)
{
    epr_mat3 Rz;
    if (!(E->m[4] * E->m[8] - E->m[5] * E->m[7] < 0.0)) return;
    Rz.m[0] = -1.0; Rz.m[1] = 0.0;  Rz.m[2] = 0.0;
    Rz.m[3] = 0.0;  Rz.m[4] = -1.0; Rz.m[5] = 0.0;
    Rz.m[6] = 0.0;  Rz.m[7] = 0.0;  Rz.m[8] = 1.0;
    if (fabs(mr1->phi) >= fabs(mr0->phi)) {
        epr_k_m3_mul(Rz.m, mr1->R.m, mr1->R.m);
        epr_k_m3_mul(Rz.m, E->m, E->m);
    } else {
        epr_k_m3_mul(Rz.m, mr0->R.m, mr0->R.m);
        epr_k_m3_mul(E->m, Rz.m, E->m);   /* Rz^T = Rz */
    }
}

/* Closed-form start: eq. 9-11 minimal rotations with the current K, then the
 * rotation of camera 1 about the (now common) x axis that aligns rows. */
static epr_status closed_form_start(const setup *s, const epr_mat3 *F, const epr_vec3 *e0,
                                    const epr_vec3 *e1, model *md)
{
    epr_min_rotation_result mr0, mr1;
    epr_mat3 K0, K1, Kn, E, t, Rx;
    double A, C, beta;
    epr_status st;
    model_K(s, md, &K0, &K1, &Kn);
    st = epr_min_rotation_solve(e0, &K0, &mr0);
    if (st != EPR_OK) return st;
    st = epr_min_rotation_solve(e1, &K1, &mr1);
    if (st != EPR_OK) return st;
    /* In normalised coordinates the turned pair has E' = R1 K1^T F K0 R0^T
     * = [0 0 0; 0 B] with B ~ [-sin b, -cos b; cos b, -sin b] for the
     * remaining rotation Rx(b) between the cameras; Rx(-b) on camera 1
     * removes it. b is taken in (-pi/2, pi/2]: F's sign is unknown, and the
     * other choice would turn camera 1 to look backwards. */
    epr_k_m3_transpose(K1.m, t.m);
    epr_k_m3_mul(mr1.R.m, t.m, E.m);
    epr_k_m3_mul(E.m, F->m, E.m);
    epr_k_m3_mul(E.m, K0.m, E.m);
    epr_k_m3_transpose(mr0.R.m, t.m);
    epr_k_m3_mul(E.m, t.m, E.m);
    align_x_axes(&mr0, &mr1, &E);
    A = 0.5 * (E.m[4] + E.m[8]);    /* ~ -lambda sin b */
    C = 0.5 * (E.m[7] - E.m[5]);    /* ~  lambda cos b */
    if (A == 0.0 && C == 0.0) return EPR_ERR_DEGENERATE;
    beta = atan2(-A, C);
    if (beta > 0.5 * epr_k_pi) beta -= epr_k_pi;
    else if (beta <= -0.5 * epr_k_pi) beta += epr_k_pi;
    rot_x(-beta, &Rx);
    md->R0 = mr0.R;
    epr_k_m3_mul(Rx.m, mr1.R.m, md->R1.m);
    return EPR_OK;
}

/* ------------------------------------- distortion and rectification error */

/* d = (p - q) 2^-*e with max |d_i| in [0.5, 1) (0 if p == q): the halves
 * cannot overflow and the power-of-two scalings are exact, so angles and
 * ratios computed from d are those of p - q, bit for bit, whenever p - q
 * itself is representable. Returns 0 for p == q. */
static int diff_scaled(const double *p, const double *q, double *d, int *e)
{
    double x = 0.5 * p[0] - 0.5 * q[0], y = 0.5 * p[1] - 0.5 * q[1];
    double mx = fabs(x) > fabs(y) ? fabs(x) : fabs(y);
    if (!(mx > 0.0)) return 0;
    (void)frexp(mx, e);
    d[0] = ldexp(x, -*e);
    d[1] = ldexp(y, -*e);
    return 1;
}

static epr_status distortion(const epr_mat3 *H, int width, int height, double *orth, double *aspect)
{
    double W = width - 1.0, Hh = height - 1.0;
    double px[4][2], pc[4][2], xv[2], yv[2], g1[2], g2[2], nx, ny, cosang, d1, d2, r;
    int i, ex, ey, e1, e2;
    const double mid[4][2] = {{0.5, 0.0}, {1.0, 0.5}, {0.5, 1.0}, {0.0, 0.5}};
    const double cor[4][2] = {{0.0, 0.0}, {1.0, 0.0}, {1.0, 1.0}, {0.0, 1.0}};
    for (i = 0; i < 4; i++) {
        if (!epr_k_m3_map_front(H->m, mid[i][0] * W, mid[i][1] * Hh, &px[i][0], &px[i][1])) return EPR_ERR_W_SIGN;
        if (!epr_k_m3_map_front(H->m, cor[i][0] * W, cor[i][1] * Hh, &pc[i][0], &pc[i][1])) return EPR_ERR_W_SIGN;
    }
    /* Mapped points may be near DBL_MAX: work on scaled differences. */
    if (!diff_scaled(px[1], px[3], xv, &ex) || !diff_scaled(px[2], px[0], yv, &ey))
        return EPR_ERR_DEGENERATE;
    nx = hypot(xv[0], xv[1]);
    ny = hypot(yv[0], yv[1]);
    cosang = (xv[0] * yv[0] + xv[1] * yv[1]) / nx / ny;
    if (cosang > 1.0) cosang = 1.0;
    if (cosang < -1.0) cosang = -1.0;
    *orth = fabs(90.0 - acos(cosang) * (180.0 / epr_k_pi));
    if (!diff_scaled(pc[0], pc[2], g1, &e1) || !diff_scaled(pc[1], pc[3], g2, &e2))
        return EPR_ERR_DEGENERATE;
    d1 = hypot(g1[0], g1[1]);
    d2 = hypot(g2[0], g2[1]);
    r = ldexp(d1 / d2, e1 - e2);
    /* A ratio beyond the double range: one diagonal has collapsed. */
    if (!(r > 0.0) || !isfinite(r)) return EPR_ERR_DEGENERATE;
    *aspect = r >= 1.0 ? r : 1.0 / r;
    return EPR_OK;
}

epr_status epr_rectify_distortion(const epr_mat3 *H, int width, int height,
                                  double *orthogonality_deg, double *aspect)
{
    double o, a;
    epr_status st;
    if (!H || !orthogonality_deg || !aspect) return EPR_ERR_NULL;
    if (!epr_k_all_finite(H->m, 9)) return EPR_ERR_NOT_FINITE;
    if (!size_ok(width, height)) return EPR_ERR_SIZE;
    /* A homography is known up to scale: sign-normalise so w > 0 at the centre. */
    {
        epr_mat3 G = *H;
        double wc = G.m[6] * 0.5 * (width - 1) + G.m[7] * 0.5 * (height - 1) + G.m[8];
        int i;
        if (wc < 0.0)
            for (i = 0; i < 9; i++) G.m[i] = -G.m[i];
        st = distortion(&G, width, height, &o, &a);
    }
    if (st != EPR_OK) return st;
    *orthogonality_deg = o;
    *aspect = a;
    return EPR_OK;
}

/* Vertical disparity of match m under H0, H1: EPR_ERR_W_SIGN if either
 * point is sent to infinity (w == 0, or a quotient that overflows),
 * EPR_ERR_NOT_FINITE if the difference itself overflows. */
static epr_status disparity(const epr_mat3 *H0, const epr_mat3 *H1, const epr_match *m, double *d)
{
    double v0 = H0->m[3] * m->x0 + H0->m[4] * m->y0 + H0->m[5];
    double w0 = H0->m[6] * m->x0 + H0->m[7] * m->y0 + H0->m[8];
    double v1 = H1->m[3] * m->x1 + H1->m[4] * m->y1 + H1->m[5];
    double w1 = H1->m[6] * m->x1 + H1->m[7] * m->y1 + H1->m[8];
    double y0, y1;
    if (!isfinite(v0) || !isfinite(w0) || !isfinite(v1) || !isfinite(w1) || w0 == 0.0 || w1 == 0.0)
        return EPR_ERR_W_SIGN;
    y0 = v0 / w0;
    y1 = v1 / w1;
    if (!isfinite(y0) || !isfinite(y1)) return EPR_ERR_W_SIGN;
    *d = y0 - y1;
    return isfinite(*d) ? EPR_OK : EPR_ERR_NOT_FINITE;
}

/* Sum of squared disparities of the selected matches divided by scale^2
 * (the second, overflow-safe pass of error_sel); all computable. */
static double scaled_square_sum(const epr_mat3 *H0, const epr_mat3 *H1, const epr_match *m,
                                size_t n, const selection *sel, double scale)
{
    double sum = 0.0;
    size_t j;
    for (j = 0; j < n; j++) {
        double d = 0.0;
        if (!selected(sel, m, j)) continue;
        (void)disparity(H0, H1, &m[j], &d);
        sum += (d / scale) * (d / scale);
    }
    return sum;
}

/* epr_rectify_error on the matches of sel. */
static epr_status error_sel(const epr_mat3 *H0, const epr_mat3 *H1, const epr_match *m, size_t n,
                            const selection *sel, double *rms, double *max, size_t *count)
{
    size_t j, c = 0;
    double sum = 0.0, mx = 0.0, r;
    epr_status st;
    if (!H0 || !H1 || !rms || !max || (!m && n > 0)) return EPR_ERR_NULL;
    if (!epr_k_all_finite(H0->m, 9) || !epr_k_all_finite(H1->m, 9)) return EPR_ERR_NOT_FINITE;
    for (j = 0; j < n; j++) {
        double d;
        if (!selected(sel, m, j)) continue;
        if (!isfinite(m[j].x0) || !isfinite(m[j].y0) || !isfinite(m[j].x1) || !isfinite(m[j].y1))
            return EPR_ERR_NOT_FINITE;
        st = disparity(H0, H1, &m[j], &d);
        if (st != EPR_OK) return st;
        sum += d * d;
        if (fabs(d) > mx) mx = fabs(d);
        c++;
    }
    if (c == 0) return EPR_ERR_TOO_FEW_MATCHES;
    r = sqrt(sum / (double)c);
    /* Squares beyond the double range (or lost below it): a second pass on
     * d / max, whose squares are in [0, 1]. */
    if (!isfinite(r) || (mx > 0.0 && !(sum >= DBL_MIN)))
        r = mx * sqrt(scaled_square_sum(H0, H1, m, n, sel, mx) / (double)c);
    *rms = r;
    *max = mx;
    if (count) *count = c;
    return EPR_OK;
}

epr_status epr_rectify_error(const epr_mat3 *H0, const epr_mat3 *H1,
                             const epr_match *m, size_t n, const unsigned char *mask,
                             double *rms, double *max, size_t *count)
{
    selection sel;
    sel.mask = mask;
    sel.by_F = false;
    return error_sel(H0, H1, m, n, &sel, rms, max, count);
}

/* epr_rectify_quality_info on the matches of sel. */
static epr_status quality_sel(const epr_mat3 *H0, const epr_mat3 *H1, int width, int height,
                              const epr_match *m, size_t n, const selection *sel,
                              epr_rectify_quality *q)
{
    epr_status st;
    epr_rectify_quality r;
    if (!H0 || !H1 || !q) return EPR_ERR_NULL;
    r.rms = 0.0;
    r.max = 0.0;
    if (n > 0) {
        st = error_sel(H0, H1, m, n, sel, &r.rms, &r.max, NULL);
        if (st != EPR_OK) return st;
    }
    st = epr_rectify_distortion(H0, width, height, &r.orthogonality_deg[0], &r.aspect[0]);
    if (st != EPR_OK) return st;
    st = epr_rectify_distortion(H1, width, height, &r.orthogonality_deg[1], &r.aspect[1]);
    if (st != EPR_OK) return st;
    *q = r;
    return EPR_OK;
}

epr_status epr_rectify_quality_info(const epr_mat3 *H0, const epr_mat3 *H1, int width, int height,
                                    const epr_match *m, size_t n, const unsigned char *mask,
                                    epr_rectify_quality *q)
{
    selection sel;
    sel.mask = mask;
    sel.by_F = false;
    return quality_sel(H0, H1, width, height, m, n, &sel, q);
}

/* ------------------------------------------------------------ framing */

/* Sign-normalise G so w > 0 at the image centre; fail if any corner has
 * w <= 0 or if G mirrors (det < 0). */
static epr_status orient(epr_mat3 *G, int w, int h)
{
    double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1), det;
    int i;
    double wc = G->m[6] * cx + G->m[7] * cy + G->m[8];
    if (wc < 0.0)
        for (i = 0; i < 9; i++) G->m[i] = -G->m[i];
    for (i = 0; i < 4; i++) {
        double x = (i & 1) ? w - 1.0 : 0.0, y = (i & 2) ? h - 1.0 : 0.0;
        if (!(G->m[6] * x + G->m[7] * y + G->m[8] > 0.0)) return EPR_ERR_W_SIGN;
    }
    if (epr_mat3_det(G, &det) != EPR_OK || !(det > 0.0)) return EPR_ERR_W_SIGN;
    return EPR_OK;
}

/* Linear scale sqrt(|det J|) of G at (x, y): det J = det G / w^3. */
static double local_scale(const epr_mat3 *G, double x, double y)
{
    double det = 0.0, w = G->m[6] * x + G->m[7] * y + G->m[8];
    (void)epr_mat3_det(G, &det);
    return sqrt(fabs(det / (w * w * w)));
}

static void bbox(const epr_mat3 *G, int w, int h, double b[4])
{
    int i;
    b[0] = b[2] = HUGE_VAL;
    b[1] = b[3] = -HUGE_VAL;
    for (i = 0; i < 4; i++) {
        double x = (i & 1) ? w - 1.0 : 0.0, y = (i & 2) ? h - 1.0 : 0.0, u = HUGE_VAL, v = HUGE_VAL;
        if (!epr_k_m3_map_front(G->m, x, y, &u, &v)) u = v = HUGE_VAL;  /* caught by the finite check */
        if (u < b[0]) b[0] = u;
        if (u > b[1]) b[1] = u;
        if (v < b[2]) b[2] = v;
        if (v > b[3]) b[3] = v;
    }
}

static void frame_mat(double s, double tx, double ty, const epr_mat3 *G, epr_mat3 *H)
{
    epr_mat3 A;
    A.m[0] = s;   A.m[1] = 0.0; A.m[2] = tx;
    A.m[3] = 0.0; A.m[4] = s;   A.m[5] = ty;
    A.m[6] = 0.0; A.m[7] = 0.0; A.m[8] = 1.0;
    epr_k_m3_mul(A.m, G->m, H->m);
}

/* A pair being framed: G0, G1 oriented (w > 0, not mirrored), the common
 * scale s, each image's rectified bounding box b = (xmin, xmax, ymin, ymax)
 * and the union of their row spans. */
typedef struct framing {
    epr_mat3 g0, g1;
    double s, b0[4], b1[4], ymin, ymax;
} framing;

/* The framing of G0, G1 before the output size is chosen. The same A
 * (rows 2-3) goes on both images, so rows stay aligned. */
static epr_status frame_prepare(const epr_mat3 *G0, const epr_mat3 *G1, int in_w, int in_h, framing *f)
{
    double cx = 0.5 * (in_w - 1), cy = 0.5 * (in_h - 1), sc0, sc1;
    epr_status st;
    f->g0 = *G0;
    f->g1 = *G1;
    st = orient(&f->g0, in_w, in_h);
    if (st != EPR_OK) return st;
    st = orient(&f->g1, in_w, in_h);
    if (st != EPR_OK) return st;
    sc0 = local_scale(&f->g0, cx, cy);
    sc1 = local_scale(&f->g1, cx, cy);
    if (!(sc0 > 0.0) || !(sc1 > 0.0) || !isfinite(sc0) || !isfinite(sc1)) return EPR_ERR_DEGENERATE;
    f->s = 2.0 / (sc0 + sc1);
    bbox(&f->g0, in_w, in_h, f->b0);
    bbox(&f->g1, in_w, in_h, f->b1);
    if (!epr_k_all_finite(f->b0, 4) || !epr_k_all_finite(f->b1, 4)) return EPR_ERR_W_SIGN;
    f->ymin = f->b0[2] < f->b1[2] ? f->b0[2] : f->b1[2];
    f->ymax = f->b0[3] > f->b1[3] ? f->b0[3] : f->b1[3];
    return EPR_OK;
}

/* full: the smallest output holding both whole images, capped so a
 * near-degenerate pair cannot ask for a huge image (s shrinks to fit). */
static void frame_full(const framing *f, int in_w, int in_h, epr_mat3 *H0, epr_mat3 *H1,
                       int *res_w, int *res_h)
{
    const double *b0 = f->b0, *b1 = f->b1;
    double wspan = (b0[1] - b0[0]) > (b1[1] - b1[0]) ? (b0[1] - b0[0]) : (b1[1] - b1[0]);
    double hspan = f->ymax - f->ymin, cap_w = k_full_cap * in_w, cap_h = k_full_cap * in_h, rw, rh;
    double s = f->s;
    if (s * wspan > cap_w - 1.0) s = (cap_w - 1.0) / wspan;
    if (s * hspan > cap_h - 1.0) s = (cap_h - 1.0) / hspan;
    rw = ceil(s * wspan - k_full_ceil_slack) + 1.0;
    rh = ceil(s * hspan - k_full_ceil_slack) + 1.0;
    frame_mat(s, -s * b0[0] + 0.5 * (rw - 1.0 - s * (b0[1] - b0[0])), -s * f->ymin, &f->g0, H0);
    frame_mat(s, -s * b1[0] + 0.5 * (rw - 1.0 - s * (b1[1] - b1[0])), -s * f->ymin, &f->g1, H1);
    *res_w = (int)rw;
    *res_h = (int)rh;
}

/* A given output size: each image centred in it. */
static void frame_centred(const framing *f, int out_w, int out_h, epr_mat3 *H0, epr_mat3 *H1)
{
    double s = f->s, ty = 0.5 * (out_h - 1) - 0.5 * s * (f->ymin + f->ymax);
    frame_mat(s, 0.5 * (out_w - 1) - 0.5 * s * (f->b0[0] + f->b0[1]), ty, &f->g0, H0);
    frame_mat(s, 0.5 * (out_w - 1) - 0.5 * s * (f->b1[0] + f->b1[1]), ty, &f->g1, H1);
}

epr_status epr_rectify_frame(const epr_mat3 *G0, const epr_mat3 *G1, int in_w, int in_h,
                             int out_w, int out_h, bool full,
                             epr_mat3 *H0, epr_mat3 *H1, int *res_w, int *res_h)
{
    framing f;
    epr_status st;
    if (!G0 || !G1 || !H0 || !H1) return EPR_ERR_NULL;
    if (full && (!res_w || !res_h)) return EPR_ERR_NULL;
    if (!epr_k_all_finite(G0->m, 9) || !epr_k_all_finite(G1->m, 9)) return EPR_ERR_NOT_FINITE;
    if (!size_ok(in_w, in_h)) return EPR_ERR_SIZE;
    if (out_w < 0 || out_h < 0 || out_w > k_max_dim || out_h > k_max_dim) return EPR_ERR_SIZE;
    if (out_w == 0) out_w = in_w;
    if (out_h == 0) out_h = in_h;
    st = frame_prepare(G0, G1, in_w, in_h, &f);
    if (st != EPR_OK) return st;
    if (full) {
        frame_full(&f, in_w, in_h, H0, H1, res_w, res_h);
        return EPR_OK;
    }
    frame_centred(&f, out_w, out_h, H0, H1);
    if (res_w) *res_w = out_w;
    if (res_h) *res_h = out_h;
    return EPR_OK;
}

/* Horizontal shear [1 k 0; 0 1 0; 0 0 1] after G (leaves every rectified y,
 * hence the rectification, unchanged; det 1, so area and orientation are
 * kept) with k chosen so the images of the two midlines are perpendicular
 * (the Loop-Zhang shearing transform): with x, y the mapped horizontal and
 * vertical midline vectors, (xu + k xv)(yu + k yv) + xv yv = 0; the root of
 * smaller |k| is used. Leaves G unchanged if the midlines cannot be mapped. */
static void apply_shear(epr_mat3 *G, int w, int h)
{
    double W = w - 1.0, Hh = h - 1.0, a[2], b[2], c[2], d[2], xu, xv, yu, yv, qa, qb, qc, k;
    int i;
    if (!epr_k_m3_map_front(G->m, 0.5 * W, 0.0, &a[0], &a[1]) ||
        !epr_k_m3_map_front(G->m, W, 0.5 * Hh, &b[0], &b[1]) ||
        !epr_k_m3_map_front(G->m, 0.5 * W, Hh, &c[0], &c[1]) ||
        !epr_k_m3_map_front(G->m, 0.0, 0.5 * Hh, &d[0], &d[1]))
        return;
    xu = b[0] - d[0]; xv = b[1] - d[1];
    yu = c[0] - a[0]; yv = c[1] - a[1];
    qa = xv * yv;
    qb = xu * yv + xv * yu;
    qc = xu * yu + xv * yv;
    if (fabs(qa) <= k_shear_linear_rel * (fabs(qb) + fabs(qc))) {
        if (qb == 0.0) return;
        k = -qc / qb;
    } else {
        double disc = qb * qb - 4.0 * qa * qc, r1, r2, q;
        if (disc < 0.0) return;
        /* Stable roots: q = -(qb + sign(qb) sqrt(disc)) / 2. */
        q = -0.5 * (qb + (qb >= 0.0 ? sqrt(disc) : -sqrt(disc)));
        r1 = q / qa;
        r2 = q != 0.0 ? qc / q : r1;
        k = fabs(r1) < fabs(r2) ? r1 : r2;
    }
    if (!isfinite(k)) return;
    for (i = 0; i < 3; i++) G->m[i] += k * G->m[3 + i];
}

/* ------------------------------------------------------------ gauge */

/* The gauge search: a grid of GAUGE_GRID_STEPS one-degree steps either
 * side of 0, then golden-section iterations within one step of the best. */
#define GAUGE_GRID_STEPS 80
#define GAUGE_GOLDEN_ITERATIONS 40
static const double k_golden = 0.6180339887498949;   /* (sqrt 5 - 1) / 2 */
/* Aspect as a small tie-break so flat orthogonality does not drift. */
static const double k_gauge_aspect_weight = 1e-3;

/* Worse of the two images' orthogonality errors with both cameras turned
 * by Rx(a) about the baseline; HUGE_VAL if an image would leave the view. */
static double gauge_cost(const setup *s, const model *md, double a, int w, int h)
{
    model t = *md;
    epr_mat3 Rx;
    evalctx e;
    double o0, o1, a0, a1;
    rot_x(a, &Rx);
    epr_k_m3_mul(Rx.m, md->R0.m, t.R0.m);
    epr_k_m3_mul(Rx.m, md->R1.m, t.R1.m);
    if (model_eval(s, &t, &e) != EPR_OK) return HUGE_VAL;
    if (orient(&e.G0, w, h) != EPR_OK || orient(&e.G1, w, h) != EPR_OK) return HUGE_VAL;
    if (s->shear) {
        apply_shear(&e.G0, w, h);
        apply_shear(&e.G1, w, h);
    }
    if (distortion(&e.G0, w, h, &o0, &a0) != EPR_OK) return HUGE_VAL;
    if (distortion(&e.G1, w, h, &o1, &a1) != EPR_OK) return HUGE_VAL;
    return (o0 > o1 ? o0 : o1) + k_gauge_aspect_weight * (a0 + a1);
}

static void balance_gauge(const setup *s, model *md, int w, int h)
{
    double best = gauge_cost(s, md, 0.0, w, h), ba = 0.0, lo, hi;
    int i;
    epr_mat3 Rx;
    const double step = epr_k_pi / 180.0;
    for (i = -GAUGE_GRID_STEPS; i <= GAUGE_GRID_STEPS; i++) {
        double c = gauge_cost(s, md, i * step, w, h);
        if (c < best) { best = c; ba = i * step; }
    }
    /* Golden-section refinement within one grid step either side. */
    lo = ba - step;
    hi = ba + step;
    for (i = 0; i < GAUGE_GOLDEN_ITERATIONS; i++) {
        double m1 = hi - k_golden * (hi - lo), m2 = lo + k_golden * (hi - lo);
        if (gauge_cost(s, md, m1, w, h) < gauge_cost(s, md, m2, w, h)) hi = m2;
        else lo = m1;
    }
    if (gauge_cost(s, md, 0.5 * (lo + hi), w, h) <= best) ba = 0.5 * (lo + hi);
    rot_x(ba, &Rx);
    epr_k_m3_mul(Rx.m, md->R0.m, md->R0.m);
    epr_k_m3_mul(Rx.m, md->R1.m, md->R1.m);
}

/* ------------------------------------------------------------ parameters */

static const int k_default_max_iterations = 300;
static const int k_max_max_iterations = 100000;
static const int k_default_ransac_runs = 3;
static const int k_max_ransac_runs = 64;
static const double k_default_refit_factor = 1.5;   /* refit_threshold / ransac.threshold */

epr_status epr_rectify_params_default(epr_rectify_params *p)
{
    epr_status st;
    if (!p) return EPR_ERR_NULL;
    st = epr_fundamental_ransac_params_default(&p->ransac);
    if (st != EPR_OK) return st;
    p->have_K = false;
    epr_k_m3_intrinsics(1.0, 0.0, 0.0, p->K0.m);
    p->K1 = p->K0;
    p->focal = 0.0;
    p->free_flags = EPR_RECTIFY_FREE_FOCAL1;
    p->cost = EPR_RECTIFY_COST_SAMPSON;
    p->start = EPR_RECTIFY_START_CLOSED_FORM;
    p->max_iterations = k_default_max_iterations;
    p->ransac_runs = k_default_ransac_runs;
    p->refit_threshold = k_default_refit_factor * p->ransac.threshold;
    p->balance_gauge = true;
    p->shear = true;
    p->out_width = 0;
    p->out_height = 0;
    p->full = false;
    p->epipole_margin = EPR_RECTIFY_DEFAULT_EPIPOLE_MARGIN;
    return EPR_OK;
}

/* *p, or the defaults in *dp when *p is NULL (the rule of rectify.h). */
static epr_status params_or_defaults(const epr_rectify_params **p, epr_rectify_params *dp)
{
    epr_status st;
    if (*p) return EPR_OK;
    st = epr_rectify_params_default(dp);
    *p = dp;
    return st;
}

static epr_status check_params(const epr_rectify_params *p)
{
    if (p->have_K) {
        if (!epr_k_all_finite(p->K0.m, 9) || !epr_k_all_finite(p->K1.m, 9)) return EPR_ERR_NOT_FINITE;
        if (!is_upper_K(&p->K0) || !is_upper_K(&p->K1)) return EPR_ERR_ARG;
    }
    if (!isfinite(p->focal) || !isfinite(p->refit_threshold) || !isfinite(p->epipole_margin))
        return EPR_ERR_NOT_FINITE;
    if (p->focal < 0.0 || p->max_iterations < 0 || p->max_iterations > k_max_max_iterations) return EPR_ERR_ARG;
    if (p->ransac_runs < 1 || p->ransac_runs > k_max_ransac_runs) return EPR_ERR_ARG;
    if (p->epipole_margin < 0.0 || p->epipole_margin >= 1.0) return EPR_ERR_ARG;
    if (p->cost != EPR_RECTIFY_COST_SAMPSON && p->cost != EPR_RECTIFY_COST_VERTICAL) return EPR_ERR_ARG;
    if (p->start != EPR_RECTIFY_START_CLOSED_FORM && p->start != EPR_RECTIFY_START_ZERO) return EPR_ERR_ARG;
    if (p->free_flags & ~(EPR_RECTIFY_FREE_FOCAL1 | EPR_RECTIFY_FREE_CY1)) return EPR_ERR_ARG;
    if (p->out_width < 0 || p->out_height < 0 || p->out_width > k_max_dim || p->out_height > k_max_dim)
        return EPR_ERR_SIZE;
    return EPR_OK;
}

/* Parameters, then the matches (finite, at least 8). */
static epr_status check_params_matches(const epr_rectify_params *p, const epr_match *m, size_t n)
{
    size_t j;
    epr_status st = check_params(p);
    if (st != EPR_OK) return st;
    for (j = 0; j < n; j++)
        if (!isfinite(m[j].x0) || !isfinite(m[j].y0) || !isfinite(m[j].x1) || !isfinite(m[j].y1))
            return EPR_ERR_NOT_FINITE;
    return n < 8 ? EPR_ERR_TOO_FEW_MATCHES : EPR_OK;
}

/* ------------------------------------------------------------ plausibility */

/* Given intrinsics a width x height image can have (else
 * EPR_ERR_IMPLAUSIBLE): focal lengths within [1/16, 1000] x max(w, h) (a
 * pinhole of less than 1/16 of the image would see over 165 degrees; f = 1
 * px on pixel matches is the K = I of the paper, not a camera), pixel
 * aspect fy / fx within [1/4, 4], skew at most fx, and the principal point
 * within one image size of the image. */
static const double k_K_focal_min_rel = 1.0 / 16.0;
static const double k_K_focal_max_rel = 1000.0;
static const double k_K_aspect_max = 4.0;

static epr_status K_plausible(const epr_mat3 *K, int w, int h)
{
    const double *k = K->m, side = w > h ? w : h;
    double fx = k[0] / k[8], fy = k[4] / k[8], cx = k[2] / k[8], cy = k[5] / k[8];
    if (!(fx >= k_K_focal_min_rel * side && fx <= k_K_focal_max_rel * side &&
          fy >= k_K_focal_min_rel * side && fy <= k_K_focal_max_rel * side))
        return EPR_ERR_IMPLAUSIBLE;
    if (!(fy <= k_K_aspect_max * fx && fx <= k_K_aspect_max * fy) || !(fabs(k[1] / k[8]) <= fx))
        return EPR_ERR_IMPLAUSIBLE;
    if (!(cx >= -(double)w && cx <= 2.0 * w && cy >= -(double)h && cy <= 2.0 * h)) return EPR_ERR_IMPLAUSIBLE;
    return EPR_OK;
}

static epr_status Ks_plausible(const epr_mat3 *K0, const epr_mat3 *K1, int w, int h)
{
    epr_status st = K_plausible(K0, w, h);
    return st != EPR_OK ? st : K_plausible(K1, w, h);
}

/* A result the library's own checks accept: H0 and H1 regular by the one
 * singularity test (epr_mat3_inverse's), else EPR_ERR_IMPLAUSIBLE. The
 * status must not rest on an internal cost alone: a near-singular pair can
 * have a tiny cost and rows hundreds of pixels apart. */
static epr_status result_plausible(const epr_rectify_result *out)
{
    double rs[9], d;
    int r[3];
    if (!epr_k_m3_regular(out->H0.m, rs, r, &d) || !epr_k_m3_regular(out->H1.m, rs, r, &d))
        return EPR_ERR_IMPLAUSIBLE;
    return EPR_OK;
}

/* ------------------------------------------------------------ uncalibrated */

static void setup_init(setup *s, const epr_rectify_params *p, const epr_match *m, size_t n,
                       const unsigned char *mask, int w, int h)
{
    int k = N_ROTATION_PARAMS;
    s->m = m;
    s->n = n;
    s->sel.mask = mask;
    s->sel.by_F = false;
    s->cx = 0.5 * (w - 1);
    s->cy = 0.5 * (h - 1);
    s->have_K = p->have_K;
    s->K0 = &p->K0;
    s->K1 = &p->K1;
    s->free_flags = p->have_K ? 0u : p->free_flags;
    s->cost = p->cost;
    s->shear = p->shear;
    s->idx_f0 = s->idx_f1 = s->idx_dy1 = -1;
    if (!p->have_K) s->idx_f0 = k++;
    if (s->free_flags & EPR_RECTIFY_FREE_FOCAL1) s->idx_f1 = k++;
    if (s->free_flags & EPR_RECTIFY_FREE_CY1) s->idx_dy1 = k++;
    s->np = k;
}

/* Enough matches for the model: 8, and two more than its parameters. */
static int enough_for(const setup *s, size_t count)
{
    return count >= 8 && count >= (size_t)s->np + 2;
}

static void model_init(const setup *s, double f, model *md)
{
    epr_k_m3_identity(md->R0.m);
    md->R1 = md->R0;
    md->f0 = s->have_K ? s->K0->m[0] : f;
    md->f1 = s->have_K ? s->K1->m[0] : f;
    md->dy1 = 0.0;
}

/* The refinement's outcome: the lowest-cost refined model, the first start
 * (the fallback when nothing could be refined or framed). */
typedef struct fit {
    model best, start;
    double cost;        /* of best; HUGE_VAL when no start could be refined */
    int converged;      /* 1, or 0 when best is an iterate at the cap */
    int iterations;
} fit;

/* Focal starts, times the caller's focal or max(w, h): the refinement's
 * basin in f is wide but not unlimited. */
static const double k_focal_starts[] = {1.0, 0.6, 1.7, 0.3, 3.0};
#define N_FOCAL_STARTS ((int)(sizeof k_focal_starts / sizeof k_focal_starts[0]))

/* Two refined starts reached the same minimum when their costs agree to
 * this relative part (LM stops at a relative decrease of 1e-10) and their
 * intrinsics (focal lengths, offset) to k_same_intrinsics_rel: where the
 * cost is flat along the intrinsics, starts stop at different points of
 * the valley, and all starts compete. */
static const double k_same_minimum_rel = 1e-7;
static const double k_same_intrinsics_rel = 1e-3;

static int same_minimum(const model *a, double ca, const model *b, double cb)
{
    double f = fmax(fabs(a->f0), fabs(b->f0));
    return fabs(ca - cb) <= k_same_minimum_rel * fmax(ca, cb) &&
           fabs(a->f0 - b->f0) <= k_same_intrinsics_rel * f &&
           fabs(a->f1 - b->f1) <= k_same_intrinsics_rel * fmax(fabs(a->f1), fabs(b->f1)) &&
           fabs(a->dy1 - b->dy1) <= k_same_intrinsics_rel * f;
}

/* The starts, each from its focal (closed form if asked), with its cost
 * before refinement (HUGE_VAL when invalid). */
static epr_status make_starts(const setup *s, const epr_rectify_params *p, const epr_mat3 *F,
                              const epr_vec3 *e0, const epr_vec3 *e1, double fbase, int nstart,
                              model *md, double *c0)
{
    int k;
    for (k = 0; k < nstart; k++) {
        model_init(s, k_focal_starts[k] * fbase, &md[k]);
        if (p->start == EPR_RECTIFY_START_CLOSED_FORM) {
            epr_status st = closed_form_start(s, F, e0, e1, &md[k]);
            if (st != EPR_OK) return st;
        }
        c0[k] = model_cost(s, &md[k], NULL);
    }
    return EPR_OK;
}

/* order[] = 0..n-1 by ascending c0 (stable: equal costs keep the order of
 * k_focal_starts). */
static void order_starts(const double *c0, int n, int *order)
{
    int i, j;
    for (i = 0; i < n; i++) {
        int k = i;
        for (j = i; j > 0 && c0[order[j - 1]] > c0[k]; j--) order[j] = order[j - 1];
        order[j] = k;
    }
}

/* LM from *md (refined in place); kept in f when it beats f's cost.
 * Returns 2 when it converged, 1 when capped, 0 when the start was
 * invalid. */
static int refine_start(const setup *s, const epr_rectify_params *p, model *md, fit *f,
                        double *cost)
{
    int it = 0, conv = lm_refine(s, md, p->max_iterations, &it, cost);
    if (conv < 0) return 0;
    if (*cost < f->cost) {
        f->cost = *cost;
        f->best = *md;
        f->converged = conv;
        f->iterations = it;
    }
    return conv + 1;
}

/* LM from the starts (one with K given), cheapest start first, keeping the
 * lowest cost. The refinement's basin is wide: once the two cheapest
 * starts converge to the same minimum (same_minimum), the others (which
 * only guard against a local minimum) are skipped. */
static epr_status refine_multistart(const setup *s, const epr_rectify_params *p, const epr_mat3 *F,
                                    const epr_vec3 *e0, const epr_vec3 *e1, int w, int h, fit *f)
{
    double fbase = p->focal > 0.0 ? p->focal : (w > h ? w : h), c0[N_FOCAL_STARTS];
    double cost[N_FOCAL_STARTS];
    model md[N_FOCAL_STARTS];
    int k, order[N_FOCAL_STARTS], ran[N_FOCAL_STARTS], nstart = p->have_K ? 1 : N_FOCAL_STARTS;
    epr_status st = make_starts(s, p, F, e0, e1, fbase, nstart, md, c0);
    if (st != EPR_OK) return st;
    f->start = md[0];   /* before md[0] is refined */
    f->cost = HUGE_VAL;
    f->converged = 0;
    f->iterations = 0;
    order_starts(c0, nstart, order);
    for (k = 0; k < nstart; k++) {
        ran[k] = refine_start(s, p, &md[order[k]], f, &cost[k]);
        if (k == 1 && ran[0] == 2 && ran[1] == 2 &&
            same_minimum(&md[order[0]], cost[0], &md[order[1]], cost[1]))
            break;
    }
    if (!(f->cost < HUGE_VAL)) {
        f->best = f->start;
        f->converged = 0;
        f->iterations = 0;
    }
    return EPR_OK;
}

/* Re-classify the matches by their Sampson distance under F (squared,
 * below t2): mask (or, without one, s->sel) receives the new inliers.
 * Returns how many matches changed class; 0, with nothing changed, when
 * too few inliers would be left for the model. */
static size_t reclassify(setup *s, const epr_mat3 *F, double t2, unsigned char *mask)
{
    size_t j, cnt = 0, changed = 0;
    for (j = 0; j < s->n; j++) cnt += sampson2_of(F, &s->m[j]) < t2;
    if (!enough_for(s, cnt)) return 0;
    for (j = 0; j < s->n; j++) {
        unsigned char v = sampson2_of(F, &s->m[j]) < t2;
        changed += v != (mask ? mask[j] : (unsigned char)selected(&s->sel, s->m, j));
        if (mask) mask[j] = v;
    }
    if (!mask) {
        s->sel.by_F = true;
        s->sel.F = *F;
        s->sel.t2 = t2;
    }
    return changed;
}

/* Rounds of the refined model re-classifying the matches and being refined
 * again on the new inliers: RANSAC's inliers were judged by a noisier F,
 * so matches near its threshold are often misfiled. */
#define REFIT_ROUNDS 3
static void refit_rounds(setup *s, const epr_rectify_params *p, unsigned char *mask, fit *f)
{
    double t2 = p->refit_threshold * p->refit_threshold;
    int round;
    if (!f->converged || !(p->refit_threshold > 0.0)) return;
    for (round = 0; round < REFIT_ROUNDS; round++) {
        evalctx e;
        model md = f->best;
        int it = 0, conv;
        double cost;
        if (model_eval(s, &f->best, &e) != EPR_OK) break;
        if (reclassify(s, &e.F, t2, mask) == 0) break;
        conv = lm_refine(s, &md, p->max_iterations, &it, &cost);
        if (conv < 0) break;
        f->best = md;
        f->converged = conv;
        f->iterations += it;
        f->cost = cost;
        if (!conv) break;
    }
}

/* Homographies, F and quality of a model, framed. */
static epr_status finish(const setup *s, const model *md, int w, int h, const epr_rectify_params *p,
                         epr_rectify_result *out)
{
    evalctx e;
    epr_mat3 K0, K1, Kn;
    epr_status st;
    st = model_eval(s, md, &e);
    if (st != EPR_OK) return st;
    if (s->shear) {
        if (orient(&e.G0, w, h) != EPR_OK || orient(&e.G1, w, h) != EPR_OK) return EPR_ERR_W_SIGN;
        apply_shear(&e.G0, w, h);
        apply_shear(&e.G1, w, h);
    }
    st = epr_rectify_frame(&e.G0, &e.G1, w, h, p->out_width, p->out_height, p->full,
                           &out->H0, &out->H1, &out->width, &out->height);
    if (st != EPR_OK) return st;
    rectified_F(&out->H0, &out->H1, &out->F);
    frob_normalise(&out->F);
    model_K(s, md, &K0, &K1, &Kn);
    out->K0 = K0;
    out->K1 = K1;
    out->Knew = Kn;
    out->R0 = md->R0;
    out->R1 = md->R1;
    out->focal = md->f0;
    out->focal1 = md->f1;
    return quality_sel(&out->H0, &out->H1, w, h, s->m, s->n, &s->sel, &out->quality);
}

/* Gauge and framing of the fit. If the refined cameras cannot be framed
 * (an image would reach its horizon), the closed-form start instead,
 * flagged as not converged. */
static epr_status frame_fit(const setup *s, const epr_rectify_params *p, int w, int h, fit *f,
                            epr_rectify_result *out)
{
    epr_status st;
    if (p->balance_gauge) balance_gauge(s, &f->best, w, h);
    st = finish(s, &f->best, w, h, p, out);
    if (st == EPR_OK || !(f->cost < HUGE_VAL)) return st;
    f->best = f->start;
    f->converged = 0;
    if (p->balance_gauge) balance_gauge(s, &f->best, w, h);
    return finish(s, &f->best, w, h, p, out);
}

/* The inliers fit F within the threshold; cameras that cannot fit them to
 * within a few thresholds do not explain the pair (e.g. forward motion read
 * through a wrong F from few matches): no result rather than a badly
 * distorted one. The rectified-pixel error (quality.rms) is what the
 * caller gets, so it is tested at any max_iterations; the refined cost
 * only once the refinement had k_fail_min_iterations to lower it. */
static int unexplained(const epr_rectify_params *p, const epr_rectify_result *out)
{
    const double limit = k_fail_rms_factor * p->ransac.threshold;
    return !(out->quality.rms <= limit) ||
           (p->max_iterations >= k_fail_min_iterations && !(out->cost_rms <= limit));
}

/* epr_rectify_from_fundamental with p resolved, checked, and n_in >= 8. */
static epr_status rectify_from_F(const epr_mat3 *F, const epr_match *m, size_t n, int width,
                                 int height, const epr_rectify_params *p,
                                 unsigned char *inlier_mask, epr_rectify_result *out)
{
    epr_vec3 e0, e1;
    setup s;
    fit f;
    epr_status st;
    size_t c = 0;
    double sum;
    setup_init(&s, p, m, n, inlier_mask, width, height);
    if (!enough_for(&s, count_selected(&s.sel, m, n))) return EPR_ERR_TOO_FEW_INLIERS;
    st = epr_fundamental_epipoles(F, &e0, &e1, NULL, NULL);
    if (st != EPR_OK) return st;
    st = epipoles_clear(&e0, &e1, width, height, p->epipole_margin);
    if (st != EPR_OK) return st;
    st = refine_multistart(&s, p, F, &e0, &e1, width, height, &f);
    if (st != EPR_OK) return st;
    refit_rounds(&s, p, inlier_mask, &f);
    out->F_ransac = *F;
    frob_normalise(&out->F_ransac);
    st = frame_fit(&s, p, width, height, &f, out);
    if (st != EPR_OK) return st;
    out->matches = n;
    out->inliers = count_selected(&s.sel, m, n);
    out->iterations = f.iterations;
    out->ransac_iterations = 0;
    sum = model_cost(&s, &f.best, &c);
    out->cost_rms = c > 0 && sum < HUGE_VAL ? sqrt(sum / (double)c) : HUGE_VAL;
    st = result_plausible(out);
    if (st != EPR_OK) return st;
    if (unexplained(p, out)) return EPR_ERR_NO_CONVERGENCE;
    return f.converged ? EPR_OK : EPR_WARN_NOT_CONVERGED;
}

epr_status epr_rectify_from_fundamental(const epr_mat3 *F, const epr_match *m, size_t n,
                                        int width, int height,
                                        const epr_rectify_params *p,
                                        unsigned char *inlier_mask,
                                        epr_rectify_result *out)
{
    epr_rectify_params dp;
    epr_status st;
    if (!F || !m || !out) return EPR_ERR_NULL;
    st = params_or_defaults(&p, &dp);
    if (st != EPR_OK) return st;
    if (!size_ok(width, height)) return EPR_ERR_SIZE;
    if (!epr_k_all_finite(F->m, 9)) return EPR_ERR_NOT_FINITE;
    st = check_params_matches(p, m, n);
    if (st == EPR_OK && p->have_K) st = Ks_plausible(&p->K0, &p->K1, width, height);
    if (st != EPR_OK) return st;
    return rectify_from_F(F, m, n, width, height, p, inlier_mask, out);
}

/* Several RANSAC runs (seeds seed..seed+runs-1), keeping the one with the
 * most inliers (the first of equals): one run occasionally locks onto a
 * dominant plane, and a wrong F cannot be refined away. EPR_ERR_PLANAR when
 * any run made says so. fr and the mask end up holding the winner's result
 * with no second n-byte buffer: seed+1 runs first and seed second; when
 * they agree on the count, the mask already holds the choice and the other
 * runs are skipped (independent draws reaching the same consensus); else
 * the rest run, and the best is run again if it was not the last. */
static epr_status ransac_all_runs(const epr_match *m, size_t n, const epr_rectify_params *p,
                                  unsigned char *inlier_mask, epr_fundamental_result *fr)
{
    epr_fundamental_ransac_params rp = p->ransac;
    uint32_t best_seed = rp.seed, last_seed = rp.seed;
    size_t best_in = 0, first_in = 0;
    int run, have = 0, planar = 0;
    epr_status st = EPR_OK, best_st = EPR_OK;
    for (run = 0; run < p->ransac_runs; run++) {
        int k = run == 0 && p->ransac_runs > 1 ? 1 : (run == 1 ? 0 : run);
        rp.seed = p->ransac.seed + (uint32_t)k;
        st = epr_fundamental_ransac(m, n, &rp, inlier_mask, fr);
        planar |= st == EPR_ERR_PLANAR;
        last_seed = rp.seed;
        if (run == 0) first_in = EPR_FAILED(st) ? 0 : fr->inliers + 1;
        if (EPR_FAILED(st)) continue;
        if (!have || fr->inliers > best_in || (fr->inliers == best_in && k < (int)(best_seed - p->ransac.seed))) {
            have = 1;
            best_in = fr->inliers;
            best_seed = rp.seed;
            best_st = st;
        }
        if (run == 1 && first_in == fr->inliers + 1) return st;
    }
    /* One run's model explained by a plane (or a repeated pattern) means
     * the matches do not pin F: another run's model is no more trustworthy. */
    if (planar) return EPR_ERR_PLANAR;
    if (!have) return st;
    if (best_seed == last_seed) return best_st;
    rp.seed = best_seed;
    return epr_fundamental_ransac(m, n, &rp, inlier_mask, fr);
}

/* ransac_all_runs, cheaper when the runs would agree: the run with seed
 * (the one kept when the first two agree) first; then only the sample
 * stage of seed+1. When that finds no larger consensus than the first
 * run's inliers, the first run is the answer (independent draws reaching
 * the same consensus, as above); else, or when the first run failed, all
 * runs as ransac_all_runs. A planar first run is final: any planar run
 * makes the answer EPR_ERR_PLANAR. */
static epr_status ransac_best_of_runs(const epr_match *m, size_t n, const epr_rectify_params *p,
                                      unsigned char *inlier_mask, epr_fundamental_result *fr)
{
    epr_fundamental_ransac_params rp = p->ransac;
    size_t other = 0;
    epr_status st;
    if (p->ransac_runs < 2) return ransac_all_runs(m, n, p, inlier_mask, fr);
    st = epr_fundamental_ransac(m, n, &rp, inlier_mask, fr);
    if (st == EPR_ERR_PLANAR) return st;
    if (EPR_FAILED(st)) return ransac_all_runs(m, n, p, inlier_mask, fr);
    rp.seed = p->ransac.seed + 1u;
    if (epr_fundamental_ransac_consensus(m, n, &rp, &other, NULL) == EPR_OK && other <= fr->inliers)
        return st;
    return ransac_all_runs(m, n, p, inlier_mask, fr);
}

epr_status epr_rectify_uncalibrated(const epr_match *m, size_t n, int width, int height,
                                    const epr_rectify_params *p,
                                    unsigned char *inlier_mask,
                                    epr_rectify_result *out)
{
    epr_rectify_params dp;
    epr_fundamental_result fr;
    epr_status st;
    if (!m || !inlier_mask || !out) return EPR_ERR_NULL;
    st = params_or_defaults(&p, &dp);
    if (st != EPR_OK) return st;
    if (!size_ok(width, height)) return EPR_ERR_SIZE;
    st = check_params_matches(p, m, n);
    if (st == EPR_OK && p->have_K) st = Ks_plausible(&p->K0, &p->K1, width, height);
    if (st != EPR_OK) return st;
    st = ransac_best_of_runs(m, n, p, inlier_mask, &fr);
    if (EPR_FAILED(st)) return st;
    st = rectify_from_F(&fr.F, m, n, width, height, p, inlier_mask, out);
    if (EPR_FAILED(st)) return st;
    out->ransac_iterations = fr.iterations;
    return st;
}

/* ------------------------------------------------------------ calibrated */

/* Trace of Rc(a) Ri^T for the orientation family of minimal_orientation:
 * c + p cos a + q sin a. */
typedef struct trig { double c, p, q; } trig;

static double trig_at(const trig *t, double a) { return t->c + t->p * cos(a) + t->q * sin(a); }

/* The minimal-rotation variant of the calibrated path. A common orientation
 * Rc rectifies the pair iff its x axis is +-b (both epipoles go to
 * infinity on the x axis, which is what eq. 9-11 + the in-plane turn does
 * for one image alone); what is left is the angle a about b and the sign s:
 * rows r1 = s b, r2 = cos a u + sin a v, r3 = r1 x r2 with (b, u, v) right
 * handed. Camera i turns by Rc Ri^T, whose angle acos((tr - 1) / 2) falls
 * as its trace tr_i(a) = c_i + p_i cos a + q_i sin a rises. So the larger of
 * the two turns is smallest where min(tr_0, tr_1) is largest: at the peak
 * of one sinusoid, or where the two cross. Closed form: every candidate
 * (both signs) is evaluated and the best kept. The 2.2 orientation is one
 * member of the family, so this never turns a camera more than 2.2 does
 * in the worse of the two. */
static epr_status minimal_orientation(const epr_mat3 *R0, const epr_mat3 *R1, const epr_vec3 *b,
                                      epr_mat3 *Rc)
{
    double u[3], v[3], nu, best = -HUGE_VAL, best_a = 0.0, best_s = 1.0;
    int i, k, sgn;
    /* u: the world axis least aligned with b, made orthogonal to it. */
    k = 0;
    for (i = 1; i < 3; i++)
        if (fabs(b->v[i]) < fabs(b->v[k])) k = i;
    for (i = 0; i < 3; i++) u[i] = (i == k ? 1.0 : 0.0) - b->v[k] * b->v[i];
    nu = epr_k_v3_len(u);
    if (!(nu > 0.0)) return EPR_ERR_DEGENERATE;
    for (i = 0; i < 3; i++) u[i] /= nu;
    epr_k_v3_cross(b->v, u, v);
    for (sgn = 0; sgn < 2; sgn++) {
        double s = sgn ? -1.0 : 1.0, cand[6], A, B, Rr;
        trig t[2];
        int nc = 0, c;
        for (k = 0; k < 2; k++) {
            const double *x = (k ? R1 : R0)->m, *y = x + 3, *z = x + 6;
            /* r3 = s (cos a v - sin a u) since b x u = v, b x v = -u. */
            t[k].c = s * (b->v[0] * x[0] + b->v[1] * x[1] + b->v[2] * x[2]);
            t[k].p = u[0] * y[0] + u[1] * y[1] + u[2] * y[2] + s * (v[0] * z[0] + v[1] * z[1] + v[2] * z[2]);
            t[k].q = v[0] * y[0] + v[1] * y[1] + v[2] * y[2] - s * (u[0] * z[0] + u[1] * z[1] + u[2] * z[2]);
            cand[nc++] = atan2(t[k].q, t[k].p);
        }
        A = t[0].p - t[1].p;
        B = t[0].q - t[1].q;
        Rr = hypot(A, B);
        if (Rr > 0.0) {
            double r = (t[1].c - t[0].c) / Rr;
            if (r >= -1.0 && r <= 1.0) {
                cand[nc++] = atan2(B, A) + acos(r);
                cand[nc++] = atan2(B, A) - acos(r);
            }
        }
        for (c = 0; c < nc; c++) {
            double g0 = trig_at(&t[0], cand[c]), g1 = trig_at(&t[1], cand[c]), g = g0 < g1 ? g0 : g1;
            if (g > best) { best = g; best_a = cand[c]; best_s = s; }
        }
    }
    if (!isfinite(best)) return EPR_ERR_DEGENERATE;
    for (i = 0; i < 3; i++) {
        Rc->m[i] = best_s * b->v[i];
        Rc->m[3 + i] = cos(best_a) * u[i] + sin(best_a) * v[i];
        Rc->m[6 + i] = best_s * (cos(best_a) * v[i] - sin(best_a) * u[i]);
    }
    return EPR_OK;
}

/* Inputs of the calibrated path, in the documented order: finite, size,
 * margin, the two K, the two rotations. */
static epr_status check_calibrated(const epr_mat3 *K0, const epr_mat3 *R0, const epr_vec3 *C0,
                                   const epr_mat3 *K1, const epr_mat3 *R1, const epr_vec3 *C1,
                                   int width, int height, const epr_rectify_params *p)
{
    epr_vec3 ax;
    double th;
    epr_status st;
    if (!epr_k_all_finite(K0->m, 9) || !epr_k_all_finite(K1->m, 9) || !epr_k_all_finite(R0->m, 9) ||
        !epr_k_all_finite(R1->m, 9) || !epr_k_all_finite(C0->v, 3) || !epr_k_all_finite(C1->v, 3))
        return EPR_ERR_NOT_FINITE;
    if (!size_ok(width, height)) return EPR_ERR_SIZE;
    if (!isfinite(p->epipole_margin)) return EPR_ERR_NOT_FINITE;
    if (p->epipole_margin < 0.0 || p->epipole_margin >= 1.0) return EPR_ERR_ARG;
    st = check_calibrated_K(K0);
    if (st != EPR_OK) return st;
    st = check_calibrated_K(K1);
    if (st == EPR_OK) st = Ks_plausible(K0, K1, width, height);
    if (st != EPR_OK) return st;
    /* Both paths need rotations (minimal_orientation assumes them too);
     * epr_rotation_axis_angle applies the 1e-6 test of epr_rotation_rectify_calibrated. */
    if (epr_rotation_axis_angle(R0, &ax, &th) != EPR_OK || epr_rotation_axis_angle(R1, &ax, &th) != EPR_OK)
        return EPR_ERR_NOT_ROTATION;
    return EPR_OK;
}

/* The epipoles ei = Ki Ri b (image of the other centre) both clear of
 * their image by the margin. */
static epr_status calibrated_epipoles_clear(const epr_mat3 *K0, const epr_mat3 *R0,
                                            const epr_mat3 *K1, const epr_mat3 *R1,
                                            const epr_vec3 *b, int w, int h, double margin)
{
    epr_vec3 e0, e1;
    epr_status st = epr_mat3_apply(R0, b, &e0);
    if (st == EPR_OK) st = epr_mat3_apply(K0, &e0, &e0);
    if (st == EPR_OK) st = epr_mat3_apply(R1, b, &e1);
    if (st == EPR_OK) st = epr_mat3_apply(K1, &e1, &e1);
    if (st != EPR_OK) return st;
    return epipoles_clear(&e0, &e1, w, h, margin);
}

/* b = (C1 - C0) / |C1 - C0|, overflow-safe; EPR_ERR_DEGENERATE when
 * |C1 - C0| <= epr_k_baseline_rel max(|C0|, |C1|) (as epr_rotation_rectify_calibrated). */
static epr_status baseline_unit(const epr_vec3 *C0, const epr_vec3 *C1, epr_vec3 *b)
{
    double bn, c0n, c1n;
    int i;
    epr_status st;
    for (i = 0; i < 3; i++) b->v[i] = C1->v[i] - C0->v[i];
    st = epr_vec3_norm(b, &bn);   /* NOT_FINITE for an overflowing difference too */
    if (st == EPR_OK) st = epr_vec3_norm(C0, &c0n);
    if (st == EPR_OK) st = epr_vec3_norm(C1, &c1n);
    if (st != EPR_OK) return st;
    if (!(bn > 0.0) || bn <= epr_k_baseline_rel * (c0n > c1n ? c0n : c1n)) return EPR_ERR_DEGENERATE;
    for (i = 0; i < 3; i++) b->v[i] /= bn;
    return EPR_OK;
}

/* T = Rc Ri^T, the turn of camera i. */
static void turn_of(const epr_mat3 *Rc, const epr_mat3 *Ri, epr_mat3 *T)
{
    epr_mat3 t;
    epr_k_m3_transpose(Ri->m, t.m);
    epr_k_m3_mul(Rc->m, t.m, T->m);
}

/* Gi = Kn (Rc Ri^T) Ki^-1; EPR_ERR_SINGULAR for a zero on Ki's diagonal. */
static epr_status calibrated_G(const epr_mat3 *Kn, const epr_mat3 *Rc, const epr_mat3 *Ri,
                               const epr_mat3 *Ki, epr_mat3 *G)
{
    epr_mat3 t, Kii;
    if (!epr_k_m3_inv_upper(Ki->m, Kii.m)) return EPR_ERR_SINGULAR;
    turn_of(Rc, Ri, &t);
    epr_k_m3_mul(Kn->m, t.m, t.m);
    epr_k_m3_mul(t.m, Kii.m, G->m);
    return EPR_OK;
}

/* Everything but H0, H1, width, height of a calibrated result. */
static void calibrated_fields(const epr_mat3 *K0, const epr_mat3 *R0, const epr_mat3 *K1,
                              const epr_mat3 *R1, const epr_mat3 *Rc, epr_rectify_result *out)
{
    rectified_F(&out->H0, &out->H1, &out->F);
    frob_normalise(&out->F);
    out->F_ransac = out->F;
    out->K0 = *K0;
    out->K1 = *K1;
    out->Knew = *K0;
    turn_of(Rc, R0, &out->R0);
    turn_of(Rc, R1, &out->R1);
    out->focal = K0->m[0];
    out->focal1 = K1->m[0];
    out->matches = 0;
    out->inliers = 0;
    out->iterations = 0;
    out->ransac_iterations = 0;
    out->cost_rms = 0.0;
}

epr_status epr_rectify_calibrated_pair(const epr_mat3 *K0, const epr_mat3 *R0, const epr_vec3 *C0,
                                       const epr_mat3 *K1, const epr_mat3 *R1, const epr_vec3 *C1,
                                       int width, int height, bool minimal,
                                       const epr_rectify_params *p,
                                       epr_rectify_result *out)
{
    epr_rectify_params dp;
    epr_mat3 G0, G1, Rc;
    epr_vec3 b;
    epr_status st;
    if (!K0 || !R0 || !C0 || !K1 || !R1 || !C1 || !out) return EPR_ERR_NULL;
    st = params_or_defaults(&p, &dp);
    if (st != EPR_OK) return st;
    st = check_calibrated(K0, R0, C0, K1, R1, C1, width, height, p);
    if (st != EPR_OK) return st;
    st = baseline_unit(C0, C1, &b);
    if (st != EPR_OK) return st;
    st = calibrated_epipoles_clear(K0, R0, K1, R1, &b, width, height, p->epipole_margin);
    if (st != EPR_OK) return st;
    if (!minimal) {
        st = epr_rotation_rectify_calibrated(K0, R0, C0, K1, R1, C1, K0, &G0, &G1, &Rc);
        if (st != EPR_OK) return st;
    } else {
        st = minimal_orientation(R0, R1, &b, &Rc);
        if (st != EPR_OK) return st;
        st = calibrated_G(K0, &Rc, R0, K0, &G0);
        if (st == EPR_OK) st = calibrated_G(K0, &Rc, R1, K1, &G1);
        if (st != EPR_OK) return st;
    }
    st = epr_rectify_frame(&G0, &G1, width, height, p->out_width, p->out_height, p->full,
                           &out->H0, &out->H1, &out->width, &out->height);
    if (st != EPR_OK) return st;
    calibrated_fields(K0, R0, K1, R1, &Rc, out);
    return epr_rectify_quality_info(&out->H0, &out->H1, width, height, NULL, 0, NULL, &out->quality);
}
