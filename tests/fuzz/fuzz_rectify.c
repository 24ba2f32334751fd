/* Fuzz target: rectification — uncalibrated (estimated or given K), from a
 * fundamental matrix, calibrated — on synthetic, noisy, mutated and raw
 * matches with fuzzed params and intrinsics. Properties (a failure traps):
 *   - determinism: each call twice gives the same bytes (result and mask);
 *   - a returned OK (or warning) has finite, invertible H0 and H1
 *     (epr_mat3_inverse accepts them), det > 0 and w > 0 at the image
 *     corners (no mirroring), and its rows line up the inliers: their
 *     vertical disparity measured in rectified pixels (epr_rectify_error)
 *     is within the refusal threshold (3 x ransac.threshold) and equals
 *     quality.rms; `inliers` equals the mask's count;
 *   - a calibrated pair rectifies its exact scene: every point lands on the
 *     same row in both images. */
#include "fuzz_scene.h"
#include "epirect/rectify.h"
#include "epirect/mat3.h"
#include <stdlib.h>

#define REFUSE_FACTOR 3.0   /* EPR_ERR_NO_CONVERGENCE above 3 x ransac.threshold (rectify.h) */

static int ok_status(epr_status s)
{
    return s == EPR_OK || s == EPR_WARN_NOT_CONVERGED;
}

static void pick_k(fuzz_bytes *b, const scene *s, epr_mat3 *K, int i)
{
    int j, k = fb_u8(b) % 4;
    *K = s->K[i];
    if (k == 1) {
        for (j = 0; j < 9; j++)
            if (j != 3 && j != 6 && j != 7) K->m[j] *= fb_unit(b, 0.5, 1.5);
    } else if (k == 2) {
        epr_mat3_identity(K);   /* f = 1 px at (0, 0): finding 2 of issue 13 */
        K->m[0] = K->m[4] = pow(10.0, fb_unit(b, 0.0, 5.0));
        if (fb_u8(b) & 1) K->m[2] = K->m[5] = 0.0;
    } else if (k == 3) {
        for (j = 0; j < 9; j++) K->m[j] = fb_double(b, -2000, 2000);
    }
}

static void pick_params(fuzz_bytes *b, const scene *s, epr_rectify_params *p)
{
    epr_rectify_params_default(p);
    p->ransac.max_iterations = 300;   /* keeps one input fast */
    p->ransac_runs = 1;
    if (fb_u8(b) < 96) return;
    p->ransac.threshold = fb_double(b, 0.2, 4.0);
    p->ransac.seed = fb_u32(b);
    p->ransac.refine = fb_u8(b) & 1;
    p->ransac_runs = fb_int(b, 0, 3);
    p->have_K = fb_u8(b) < 64;
    if (p->have_K) { pick_k(b, s, &p->K0, 0); pick_k(b, s, &p->K1, 1); }
    p->focal = fb_u8(b) < 200 ? 0.0 : fb_double(b, 0.0, 5000.0);
    p->free_flags = fb_u8(b) & 3u;
    p->cost = (epr_rectify_cost)(fb_u8(b) & 1);
    p->start = (epr_rectify_start)(fb_u8(b) & 1);
    /* caps below 20 too: the rectified-error refusal holds at any cap */
    p->max_iterations = fb_u8(b) < 200 ? 300 : fb_int(b, 0, 60);
    if (fb_u8(b) > 200) p->refit_threshold = fb_double(b, -1.0, 5.0);
    p->balance_gauge = fb_u8(b) & 1;
    p->shear = fb_u8(b) & 1;
    if (fb_u8(b) > 200) { p->out_width = fb_int(b, -1, 3000); p->out_height = fb_int(b, -1, 3000); }
    p->full = fb_u8(b) > 200;
    if (fb_u8(b) > 200) p->epipole_margin = fb_double(b, -0.1, 1.0);
}

static int finite9(const epr_mat3 *H)
{
    int i;
    for (i = 0; i < 9; i++)
        if (!isfinite(H->m[i])) return 0;
    return 1;
}

/* Finite, invertible, det > 0, w > 0 at the corners of a w x h image. */
static void check_h(const epr_mat3 *H, int w, int h)
{
    epr_mat3 Hi;
    double det = 0.0;
    int c;
    FUZZ_CHECK(finite9(H));
    FUZZ_CHECK(epr_mat3_inverse(H, &Hi) == EPR_OK);
    FUZZ_CHECK(epr_mat3_det(H, &det) == EPR_OK && det > 0.0);
    for (c = 0; c < 4; c++) {
        double x = (c & 1) ? w - 1 : 0, y = (c & 2) ? h - 1 : 0;
        FUZZ_CHECK(H->m[6] * x + H->m[7] * y + H->m[8] > 0.0);
    }
}

static void check_result(const epr_rectify_result *r, const scene *s, const epr_rectify_params *p,
                         const unsigned char *mask)
{
    double thr = p->ransac.threshold > 0.0 ? p->ransac.threshold : 1.0;
    check_h(&r->H0, s->w, s->h);
    check_h(&r->H1, s->w, s->h);
    FUZZ_CHECK(r->width > 0 && r->height > 0);
    FUZZ_CHECK(r->quality.rms <= REFUSE_FACTOR * thr);
    if (mask) {
        double rms = 0.0, max = 0.0;
        size_t i, count = 0, used = 0;
        for (i = 0; i < s->n; i++) count += mask[i] != 0;
        FUZZ_CHECK(count == r->inliers);
        FUZZ_CHECK(epr_rectify_error(&r->H0, &r->H1, s->m, s->n, mask, &rms, &max, &used) == EPR_OK);
        FUZZ_CHECK(used == count);
        FUZZ_CHECK(rms <= REFUSE_FACTOR * thr);
        FUZZ_CHECK(fabs(rms - r->quality.rms) <= 1e-9 * (1.0 + rms));
    }
}

/* Uncalibrated (mode 0) or from F (mode 1: the scene's own F or the robust
 * one, with or without a mask), each twice. */
static void run_uncal(fuzz_bytes *b, const scene *s, int from_f)
{
    epr_rectify_params p;
    epr_rectify_result r[2];
    unsigned char *mask[2] = {NULL, NULL};
    epr_mat3 F;
    epr_status st[2];
    size_t nm = s->n ? s->n : 1;
    int k, use_mask = !from_f || fb_u8(b) < 200;
    pick_params(b, s, &p);
    if (from_f) {
        epr_fundamental_result fr;
        unsigned char *fm = (unsigned char *)malloc(nm);
        if (!fm) abort();
        if (epr_fundamental_ransac(s->m, s->n, &p.ransac, fm, &fr) != EPR_OK) { free(fm); return; }
        F = fr.F;
        if (fb_u8(b) > 200) { double v = fb_double(b, -1, 1); F.m[fb_u8(b) % 9] = v; }
        for (k = 0; k < 2 && use_mask; k++) {
            mask[k] = (unsigned char *)malloc(nm);
            if (!mask[k]) abort();
            memcpy(mask[k], fm, s->n);
        }
        free(fm);
    } else {
        for (k = 0; k < 2; k++) {
            mask[k] = (unsigned char *)malloc(nm);
            if (!mask[k]) abort();
            memset(mask[k], 0x55, nm);
        }
    }
    for (k = 0; k < 2; k++) {
        memset(&r[k], 0x3c, sizeof r[k]);
        st[k] = from_f ? epr_rectify_from_fundamental(&F, s->m, s->n, s->w, s->h, &p, mask[k], &r[k])
                       : epr_rectify_uncalibrated(s->m, s->n, s->w, s->h, &p, mask[k], &r[k]);
    }
    FUZZ_CHECK(st[0] == st[1]);
    if (ok_status(st[0])) {
        FUZZ_CHECK(memcmp(&r[0], &r[1], sizeof r[0]) == 0);
        if (mask[0]) FUZZ_CHECK(memcmp(mask[0], mask[1], s->n) == 0);
        check_result(&r[0], s, &p, mask[0]);
    }
    free(mask[0]);
    free(mask[1]);
}

/* Calibrated pair from the scene's cameras (sometimes perturbed). */
static void run_cal(fuzz_bytes *b, const scene *s)
{
    epr_rectify_params p;
    epr_rectify_result r[2];
    epr_mat3 K[2] = {s->K[0], s->K[1]}, R[2] = {s->R[0], s->R[1]};
    epr_vec3 C[2] = {s->C[0], s->C[1]};
    int k, exact = 1;
    bool minimal = fb_u8(b) & 1;
    epr_status st[2];
    epr_rectify_params_default(&p);
    if (fb_u8(b) > 128) { p.full = fb_u8(b) & 1; p.epipole_margin = fb_double(b, 0.0, 0.99); }
    if (fb_u8(b) > 200) { pick_k(b, s, &K[0], 0); pick_k(b, s, &K[1], 1); exact = 0; }
    if (fb_u8(b) > 230) { double v = fb_double(b, -1e-3, 1e-3); R[1].m[fb_u8(b) % 9] += v; exact = 0; }
    if (fb_u8(b) > 230) { double v = fb_double(b, -1, 1); C[1].v[fb_u8(b) % 3] = v; exact = 0; }
    for (k = 0; k < 2; k++) {
        memset(&r[k], 0x3c, sizeof r[k]);
        st[k] = epr_rectify_calibrated_pair(&K[0], &R[0], &C[0], &K[1], &R[1], &C[1],
                                            s->w, s->h, minimal, &p, &r[k]);
    }
    FUZZ_CHECK(st[0] == st[1]);
    if (!ok_status(st[0])) return;
    FUZZ_CHECK(memcmp(&r[0], &r[1], sizeof r[0]) == 0);
    check_h(&r[0].H0, s->w, s->h);
    check_h(&r[0].H1, s->w, s->h);
    if (exact && s->exact) {
        size_t i;
        for (i = 0; i < s->n; i++) {
            double u0, v0, u1, v1;
            FUZZ_CHECK(epr_mat3_apply_point(&r[0].H0, s->m[i].x0, s->m[i].y0, &u0, &v0) == EPR_OK);
            FUZZ_CHECK(epr_mat3_apply_point(&r[0].H1, s->m[i].x1, s->m[i].y1, &u1, &v1) == EPR_OK);
            FUZZ_CHECK(fabs(v0 - v1) <= 1e-6 * (1.0 + fabs(v0)));
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static scene s;   /* large; fuzz harness only */
    fuzz_bytes b;
    int mode;
    b.p = data;
    b.n = size;
    mode = fb_u8(&b) % 6;
    if (mode == 5) scene_raw(&b, &s);
    else scene_make(&b, &s);
    if (mode == 4) scene_mutate(&b, &s);
    if (mode == 2 || mode == 3) run_cal(&b, &s);
    else run_uncal(&b, &s, mode == 1);
    return 0;
}
