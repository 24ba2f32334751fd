/* Fuzz target: fundamental matrix estimation on raw matches (any doubles),
 * synthetic scenes (noise, outliers, planar) and mutated scenes. Properties
 * (a failure traps):
 *   - determinism: the robust estimator twice gives the same bytes;
 *   - on error the result is untouched and the mask all zero (documented);
 *   - an OK F is finite, of unit Frobenius norm and rank 2 (it has
 *     epipoles, null vectors), its mask count equal to `inliers` (>= 8);
 *   - on an exact, non-planar scene the robust F is OK and explains every
 *     match (RMS Sampson distance far below the threshold), unless one
 *     homography explains the scene at the threshold's scale (then
 *     EPR_ERR_PLANAR is the documented answer: e.g. a 206x16 image, f 62 px,
 *     where a plane fits all 59 exact matches within 3.2 px); no repeated
 *     pattern refusal for scenes whose off-plane matches determine F (fuzz
 *     findings: 16 of 95, 17 of 28); every 7-point solution explains its
 *     7 matches;
 *   - the refinement never raises the cost (beyond the cost's rounding);
 *   - the scene moved to x' = 2^k x + off (off up to 1e6 px): an OK
 *     8-point F has epipoles there too, and an exact, non-planar scene
 *     whose 8-point fit is OK stays OK (the rank tests are free of the
 *     pixels' origin and scale) and, from 16 matches, exact to the
 *     rounding of the moved coordinates. */
#include "fuzz_scene.h"
#include <float.h>
#include <stdlib.h>

static double frob(const epr_mat3 *F)
{
    double s = 0.0;
    int i;
    for (i = 0; i < 9; i++) s += F->m[i] * F->m[i];
    return sqrt(s);
}

static int all_finite(const epr_mat3 *F)
{
    int i;
    for (i = 0; i < 9; i++)
        if (!isfinite(F->m[i])) return 0;
    return 1;
}

static void check_unit_f(const epr_mat3 *F)
{
    FUZZ_CHECK(all_finite(F));
    FUZZ_CHECK(fabs(frob(F) - 1.0) < 1e-9);
}

static int largest_positive(const epr_vec3 *e)
{
    int i, ib = 0;
    for (i = 1; i < 3; i++)
        if (fabs(e->v[i]) > fabs(e->v[ib])) ib = i;
    return e->v[ib] > 0.0;
}

/* An OK F has rank 2 by the library's own test (fuzz finding: a rank-1 F
 * from duplicated matches was returned OK), and its epipoles are null
 * vectors. */
static void check_epipoles(const epr_mat3 *F)
{
    epr_vec3 e0, e1;
    bool i0, i1;
    int r;
    FUZZ_CHECK(epr_fundamental_epipoles(F, &e0, &e1, &i0, &i1) == EPR_OK);
    for (r = 0; r < 3; r++) {
        const double *a = F->m + 3 * r;
        FUZZ_CHECK(fabs(a[0] * e0.v[0] + a[1] * e0.v[1] + a[2] * e0.v[2]) < 1e-8);
        FUZZ_CHECK(fabs(F->m[r] * e1.v[0] + F->m[r + 3] * e1.v[1] + F->m[r + 6] * e1.v[2]) < 1e-8);
    }
    FUZZ_CHECK(i0 ? largest_positive(&e0) : e0.v[2] > 0.0);
    FUZZ_CHECK(i1 ? largest_positive(&e1) : e1.v[2] > 0.0);
}

/* Least-squares homography x1 ~ H x0 (h33 = 1) through the matches with
 * use[i] set (all when use is NULL), on coordinates centred on the means of
 * all n; 0 if the normal equations are singular. A reference for "one plane
 * explains the scene", never better than the library's dominant plane. */
static int ls_homography(const scene *s, const unsigned char *use, double h[8], double c[4])
{
    long double A[8][9] = {{0}};
    size_t i;
    int r, k, q;
    c[0] = c[1] = c[2] = c[3] = 0.0;
    for (i = 0; i < s->n; i++) {
        c[0] += s->m[i].x0; c[1] += s->m[i].y0; c[2] += s->m[i].x1; c[3] += s->m[i].y1;
    }
    for (k = 0; k < 4; k++) c[k] /= (double)s->n;
    for (i = 0; i < s->n; i++) {
        double x = s->m[i].x0 - c[0], y = s->m[i].y0 - c[1], u = s->m[i].x1 - c[2], v = s->m[i].y1 - c[3];
        if (use && !use[i]) continue;
        {
        double ru[9] = {x, y, 1, 0, 0, 0, -u * x, -u * y, u}, rv[9] = {0, 0, 0, x, y, 1, -v * x, -v * y, v};
        for (r = 0; r < 8; r++)
            for (k = 0; k < 9; k++) A[r][k] += (long double)ru[r] * ru[k] + (long double)rv[r] * rv[k];
        }
    }
    for (k = 0; k < 8; k++) {   /* Gauss-Jordan with partial pivoting */
        int piv = k;
        for (r = k + 1; r < 8; r++)
            if (fabsl(A[r][k]) > fabsl(A[piv][k])) piv = r;
        if (!(fabsl(A[piv][k]) > 1e-300L)) return 0;
        for (q = 0; q < 9; q++) { long double t = A[k][q]; A[k][q] = A[piv][q]; A[piv][q] = t; }
        for (r = 0; r < 8; r++) {
            long double f = A[r][k] / A[k][k];
            if (r == k) continue;
            for (q = k; q < 9; q++) A[r][q] -= f * A[k][q];
        }
    }
    for (k = 0; k < 8; k++) h[k] = (double)(A[k][8] / A[k][k]);
    return 1;
}

/* Matches more than lim off the homography h (centred by c); use[i] = 1
 * for the others. */
static size_t off_plane(const scene *s, const double h[8], const double c[4], double lim, unsigned char *use)
{
    size_t i, off = 0;
    for (i = 0; i < s->n; i++) {
        double x = s->m[i].x0 - c[0], y = s->m[i].y0 - c[1], w = h[6] * x + h[7] * y + 1.0;
        double u = (h[0] * x + h[1] * y + h[2]) / w, v = (h[3] * x + h[4] * y + h[5]) / w;
        use[i] = hypot(u - (s->m[i].x1 - c[2]), v - (s->m[i].y1 - c[3])) <= lim;
        off += !use[i];
    }
    return off;
}

/* One homography leaves fewer than 2 x max(8, 5% of n) matches more than 3
 * thresholds off (the library's planarity rule, fundamental.h, with a factor
 * 2 for this plane being no better than the dominant one). The plane: the
 * least-squares one of all matches, or the best of 200 through four random
 * matches (as the library searches), refitted to those it explains. */
static int explained_by_a_plane(const scene *s, double threshold)
{
    double h[8], c[4], lim = 3.0 * threshold, allow = 0.05 * (double)s->n;
    size_t nm = s->n ? s->n : 1, off, best, t, k;
    unsigned char *use = (unsigned char *)malloc(nm), *pick = (unsigned char *)malloc(nm);
    uint32_t seed = 12345u;
    if (!use || !pick) abort();
    if (allow < 8.0) allow = 8.0;
    best = ls_homography(s, NULL, h, c) ? off_plane(s, h, c, lim, use) : s->n;
    for (t = 0; t < 200 && s->n >= 8; t++) {
        memset(pick, 0, nm);
        for (k = 0; k < 4; k++) pick[fuzz_rng(&seed) % s->n] = 1;
        if (!ls_homography(s, pick, h, c)) continue;
        off = off_plane(s, h, c, lim, use);
        if (off < best && s->n - off >= 8 && ls_homography(s, use, h, c)) {
            size_t again = off_plane(s, h, c, lim, pick);
            best = again < off ? again : off;
        } else if (off < best) {
            best = off;
        }
    }
    free(use);
    free(pick);
    return (double)best < 2.0 * allow;
}

/* The rounding floor of the Sampson RMS of the matches with mask[i] set
 * (all: mask NULL): e = x1^T F x0 is O(X^2) for coordinates up to X px,
 * its gradient O(X), so a distance carries about eps X px of rounding (a
 * fuzz finding: 6.3e-12 px "raised" to 7.8e-12 px by an exact fit's
 * refinement, X = 1065). Below a few dozen of those, a change of the cost
 * is noise, and an exact fit is exact (another: an exact scene fitted to
 * 8.7e-14 px RMS with a 1.8e-128 px threshold). */
static double cost_floor(const scene *s, const unsigned char *mask)
{
    double x = 1.0;
    size_t i;
    for (i = 0; i < s->n; i++) {
        if (mask && !mask[i]) continue;
        x = fmax(x, fmax(fmax(fabs(s->m[i].x0), fabs(s->m[i].y0)), fmax(fabs(s->m[i].x1), fabs(s->m[i].y1))));
    }
    return 1e-12 + 64.0 * DBL_EPSILON * x;
}

static void pick_ransac(fuzz_bytes *b, epr_fundamental_ransac_params *p)
{
    epr_fundamental_ransac_params_default(p);
    p->max_iterations = 500;   /* keeps one input in milliseconds */
    if (fb_u8(b) < 160) return;
    p->threshold = fb_double(b, 0.1, 5.0);
    p->confidence = fb_u8(b) < 200 ? p->confidence : fb_double(b, 0.5, 1.0);
    p->seed = fb_u32(b);
    p->max_iterations = fb_u8(b) < 200 ? fb_int(b, 1, 500) : fb_int(b, -2, 6000);
    p->refine = fb_u8(b) & 1;
}

static void run_ransac(fuzz_bytes *b, const scene *s)
{
    epr_fundamental_ransac_params p;
    epr_fundamental_result r[2];
    unsigned char *mask[2];
    size_t i, count = 0, nm = s->n ? s->n : 1;
    epr_status st[2];
    int k;
    pick_ransac(b, &p);
    for (k = 0; k < 2; k++) {
        mask[k] = (unsigned char *)malloc(nm);
        if (!mask[k]) abort();
        memset(mask[k], 0x77, nm);
        memset(&r[k], 0x3c, sizeof r[k]);
        st[k] = epr_fundamental_ransac(s->m, s->n, &p, mask[k], &r[k]);
    }
    FUZZ_CHECK(st[0] == st[1] && memcmp(&r[0], &r[1], sizeof r[0]) == 0);
    FUZZ_CHECK(memcmp(mask[0], mask[1], s->n) == 0);
    if (st[0] != EPR_OK) {
        epr_fundamental_result untouched;
        memset(&untouched, 0x3c, sizeof untouched);
        FUZZ_CHECK(memcmp(&r[0], &untouched, sizeof untouched) == 0);
        if (st[0] != EPR_ERR_NULL && st[0] != EPR_ERR_ARG)
            for (i = 0; i < s->n; i++) FUZZ_CHECK(mask[0][i] == 0);
        FUZZ_CHECK(!(s->exact && !s->planar && s->n >= 16 && p.max_iterations >= 100 &&
                     p.threshold >= 0.5 && st[0] != EPR_ERR_ARG &&
                     !(st[0] == EPR_ERR_PLANAR && explained_by_a_plane(s, p.threshold))));
    } else {
        double rms = 0.0, before = 0.0, after = 0.0;
        epr_mat3 F = r[0].F;
        check_unit_f(&r[0].F);
        check_epipoles(&r[0].F);
        for (i = 0; i < s->n; i++) {
            FUZZ_CHECK(mask[0][i] <= 1);
            count += mask[0][i];
        }
        FUZZ_CHECK(count == r[0].inliers && count >= 8);
        if (s->exact && !s->planar) {
            FUZZ_CHECK(epr_fundamental_sampson_rms(&r[0].F, s->m, s->n, NULL, &rms) == EPR_OK);
            FUZZ_CHECK(rms < 0.01 * p.threshold + cost_floor(s, NULL));
        }
        if (epr_fundamental_sampson_rms(&F, s->m, s->n, mask[0], &before) == EPR_OK &&
            isfinite(before)) {
            epr_status rs = epr_fundamental_refine(s->m, s->n, mask[0], 20, &F, NULL);
            if (rs == EPR_OK || rs == EPR_WARN_NOT_CONVERGED) {
                check_unit_f(&F);
                FUZZ_CHECK(epr_fundamental_sampson_rms(&F, s->m, s->n, mask[0], &after) == EPR_OK);
                FUZZ_CHECK(after <= before * (1.0 + 1e-9) + cost_floor(s, mask[0]));
            }
        }
    }
    free(mask[0]);
    free(mask[1]);
}

static void run_minimal(const scene *s)
{
    epr_mat3 F[3], F8;
    int count = -1, k, i;
    epr_status st;
    if (epr_fundamental_8point(s->m, s->n, &F8) == EPR_OK) {
        check_unit_f(&F8);
        check_epipoles(&F8);
        if (s->exact && !s->planar) {
            double rms = 0.0;
            FUZZ_CHECK(epr_fundamental_sampson_rms(&F8, s->m, s->n, NULL, &rms) == EPR_OK);
            FUZZ_CHECK(rms < 1e-3);
        }
    }
    if (s->n < 7) return;
    st = epr_fundamental_7point(s->m, F, &count);
    if (st != EPR_OK) {
        FUZZ_CHECK(count == 0);
        return;
    }
    FUZZ_CHECK(count >= 1 && count <= 3);
    for (k = 0; k < count; k++) {
        check_unit_f(&F[k]);
        if (!s->exact || s->planar) continue;
        for (i = 0; i < 7; i++) {
            double d = 0.0;
            FUZZ_CHECK(epr_fundamental_sampson_distance(&F[k], &s->m[i], &d) == EPR_OK);
            FUZZ_CHECK(d < 1e-3);
        }
    }
}

/* The 8-point on the scene moved by a fuzzer-chosen offset and scale (read
 * last, so the other checks decode every input as before). */
static void run_moved(fuzz_bytes *b, const scene *s)
{
    static scene t;
    epr_mat3 F0, F1;
    double off, k, rms = 0.0;
    size_t i;
    epr_status s0, s1;
    if (fb_u8(b) < 128 || s->n < 8) return;
    off = pow(10.0, fb_unit(b, 0.0, 6.0)) * (fb_u8(b) & 1 ? -1.0 : 1.0);
    k = ldexp(1.0, fb_int(b, -4, 4));
    t = *s;
    for (i = 0; i < t.n; i++) {
        t.m[i].x0 = k * t.m[i].x0 + off; t.m[i].y0 = k * t.m[i].y0 + off;
        t.m[i].x1 = k * t.m[i].x1 + off; t.m[i].y1 = k * t.m[i].y1 + off;
    }
    s0 = epr_fundamental_8point(s->m, s->n, &F0);
    s1 = epr_fundamental_8point(t.m, t.n, &F1);
    if (s1 == EPR_OK) {
        check_unit_f(&F1);
        check_epipoles(&F1);
    }
    if (!s->exact || s->planar || s0 != EPR_OK) return;
    FUZZ_CHECK(s1 == EPR_OK);
    /* The moved coordinates carry eps |off| px of rounding, which the fit
     * amplifies by its conditioning: unbounded for 8 matches (a finding:
     * 8 matches 3 px apart at 9.5e5 px, 6.4e-5 px RMS), moderate once the
     * fit is overdetermined. */
    if (s->n < 16) return;
    FUZZ_CHECK(epr_fundamental_sampson_rms(&F1, t.m, t.n, NULL, &rms) == EPR_OK);
    FUZZ_CHECK(rms < 1e-3 * k + 1e6 * DBL_EPSILON * fabs(off));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static scene s;   /* large; fuzz harness only */
    fuzz_bytes b;
    int mode;
    b.p = data;
    b.n = size;
    mode = fb_u8(&b) % 4;
    if (mode == 0) {
        scene_raw(&b, &s);
    } else {
        scene_make(&b, &s);
        if (mode == 2) scene_mutate(&b, &s);
        if (mode == 3) s.planar = 1, s.exact = 0;  /* scene as is, weaker checks */
    }
    run_minimal(&s);
    run_ransac(&b, &s);
    run_moved(&b, &s);
    return 0;
}
