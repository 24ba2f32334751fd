/* epirect selftest: a quick sanity check of the linked library through its
 * public API (the unit tests are the thorough check). Exit 0 when every
 * check passes, 2 otherwise. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "cli.h"

static const char k_help[] =
    "usage: epirect selftest [--quiet]\n\n"
    "Run a quick sanity check of the library: 3x3 inverse, Jacobi SVD\n"
    "reconstruction, Rodrigues/axis-angle round trip, recovery of the rotation\n"
    "behind K R K^-1, the group law of the fractional power M(s), and the\n"
    "closed-form minimal rotation sending an epipole to infinity, and the\n"
    "normalised 8-point F on exact matches of a fixed two-view scene.\n"
    "Prints one line per check; exit 0 if all pass, 2 if any fails.\n\n"
    "  --quiet   print only failures and the summary\n\n"
    "example:\n  epirect selftest\n";

typedef struct st_ctx { int failures, checks, quiet; } st_ctx;

static void report(st_ctx *c, const char *name, epr_status s, double err, double tol)
{
    int ok = s >= 0 && err <= tol;   /* err NaN fails too */
    c->checks++;
    if (!ok)
        c->failures++;
    if (!ok || !c->quiet) {
        if (s < 0 || tol == 0)
            printf("%s %-44s status %s\n", ok ? "ok  " : "FAIL", name, cli_status_name(s));
        else
            printf("%s %-44s error %.3g (tolerance %.0e)\n", ok ? "ok  " : "FAIL", name, err, tol);
    }
}

static double max_abs_diff(const epr_mat3 *a, const epr_mat3 *b)
{
    double m = 0;
    int i;
    for (i = 0; i < 9; i++) {
        /* NOLINTNEXTLINE(clang-analyzer-core.UndefinedBinaryOperatorResult): TRY-written */
        double d = fabs(a->m[i] - b->m[i]);
        if (!(d <= m))
            m = d;   /* NaN propagates */
    }
    return m;
}

/* First error wins: later steps are skipped once a status fails. */
#define TRY(expr) do { if (s >= 0) s = (expr); } while (0)

static void check_inverse(st_ctx *c)
{
    static const epr_mat3 A = {{4, -2, 1, 3, 6, -4, 2, 1, 8}};
    epr_mat3 Ai, P, I;
    epr_status s = EPR_OK;
    TRY(epr_mat3_inverse(&A, &Ai));
    TRY(epr_mat3_mul(&A, &Ai, &P));
    TRY(epr_mat3_identity(&I));
    report(c, "mat3: A A^-1 = I", s, s >= 0 ? max_abs_diff(&P, &I) : 0, 1e-14);
}

static void check_svd(st_ctx *c)
{
    /* 5 x 3, full rank. */
    static const double A[15] = {1, 2, 3, -4, 5, 6, 7, -8, 9, 0.5, 1.5, -2.5, 3, 1, 4};
    double u[15], sv[3], v[9], err = 0;
    int i, j, k;
    epr_status s;
    memcpy(u, A, sizeof u);
    s = epr_svd_jacobi(u, 5, 3, sv, v, 0, NULL);
    if (s >= 0) {
        for (i = 0; i < 5; i++)
            for (j = 0; j < 3; j++) {
                double r = 0;
                for (k = 0; k < 3; k++)
                    r += u[i * 3 + k] * sv[k] * v[j * 3 + k];
                if (!(fabs(r - A[i * 3 + j]) <= err))
                    err = fabs(r - A[i * 3 + j]);
            }
        if (!(sv[0] >= sv[1] && sv[1] >= sv[2] && sv[2] >= 0))
            err = INFINITY;
    }
    report(c, "svd: U S V^T = A, sorted", s, err, 1e-12);
}

static void check_axis_angle(st_ctx *c)
{
    static const double axes[3][3] = {{1, 2, 3}, {0, 0, 1}, {-0.3, 0.9, 0.1}};
    static const double angles[3] = {0.7, 1e-9, 3.1415};
    double err = 0;
    epr_status s = EPR_OK;
    int i, k;
    for (i = 0; i < 3 && s >= 0; i++) {
        epr_vec3 n = {{axes[i][0], axes[i][1], axes[i][2]}}, un, out;
        epr_mat3 R;
        double th = 0;
        TRY(epr_vec3_normalize(&n, &un));
        TRY(epr_rotation_rodrigues(&un, angles[i], &R));
        TRY(epr_rotation_axis_angle(&R, &out, &th));
        if (s < 0)
            break;
        if (fabs(th - angles[i]) > err)
            err = fabs(th - angles[i]);
        if (angles[i] > 1e-6)   /* the axis is meaningless at theta ~ 0 */
            for (k = 0; k < 3; k++)
                if (fabs(out.v[k] - un.v[k]) > err)
                    err = fabs(out.v[k] - un.v[k]);
    }
    report(c, "rotation: Rodrigues -> axis-angle", s, err, 1e-9);
}

static void check_homography(st_ctx *c)
{
    epr_mat3 K, R, M, Mh, Mh2, Minv, Mneg, I;
    epr_vec3 n = {{0.2, -0.5, 0.84}}, un, axis;
    double th = 0, err = 0, d;
    epr_status s = EPR_OK;
    int k;
    TRY(epr_rotation_intrinsics(900.0, 320.0, 240.0, &K));
    TRY(epr_vec3_normalize(&n, &un));
    TRY(epr_rotation_rodrigues(&un, 0.35, &R));
    TRY(epr_rotation_homography(&K, &R, &M));
    /* Known only up to scale: the recovery must not care. */
    TRY(epr_mat3_scale(&M, -2.5, &Mh));
    TRY(epr_rotation_homography_axis_angle(&Mh, &K, &axis, &th));
    if (s >= 0) {
        err = fabs(th - 0.35);
        for (k = 0; k < 3; k++)
            if (fabs(axis.v[k] - un.v[k]) > err)
                err = fabs(axis.v[k] - un.v[k]);
    }
    report(c, "rotation: (axis, theta) from K R K^-1", s, err, 1e-9);

    /* M(1/2) M(1/2) = M and M(-1/2) M(1/2) = I, relative to |M| ~ f. */
    s = EPR_OK;
    TRY(epr_rotation_power(&M, &K, 0.5, &Mh));
    TRY(epr_mat3_mul(&Mh, &Mh, &Mh2));
    TRY(epr_rotation_power(&M, &K, -0.5, &Mneg));
    TRY(epr_mat3_mul(&Mneg, &Mh, &Minv));
    TRY(epr_mat3_identity(&I));
    if (s >= 0) {
        double scale = 0;
        epr_mat3_frobenius(&M, &scale);
        err = max_abs_diff(&Mh2, &M) / scale;
        d = max_abs_diff(&Minv, &I);
        if (!(d <= err))
            err = d;
    }
    report(c, "rotation: M(s) group law", s, err, 1e-10);
}

static void check_min_rotation(st_ctx *c)
{
    static const double ep[3][3] = {{2500, 400, 1}, {-800, -3000, 1}, {1, 0.2, 0}};
    epr_mat3 K;
    epr_status s = EPR_OK;
    double err = 0;
    int i;
    TRY(epr_rotation_intrinsics(800.0, 320.0, 240.0, &K));
    for (i = 0; i < 3 && s >= 0; i++) {
        epr_vec3 e = {{ep[i][0], ep[i][1], ep[i][2]}}, me;
        epr_min_rotation_result r;
        double nrm = 0;
        TRY(epr_min_rotation_solve(&e, &K, &r));
        TRY(epr_mat3_apply(&r.M, &e, &me));
        TRY(epr_vec3_norm(&me, &nrm));
        if (s < 0)
            break;
        /* At infinity on the x axis: y and w vanish. */
        if (fabs(me.v[1]) / nrm > err)
            err = fabs(me.v[1]) / nrm;
        if (fabs(me.v[2]) / nrm > err)
            err = fabs(me.v[2]) / nrm;
    }
    report(c, "min_rotation: epipole sent to (1, 0, 0)", s, err, 1e-12);

    {
        /* Forward motion must be a status, never a NaN. */
        epr_vec3 e = {{320, 240, 1}};
        epr_min_rotation_result r;
        epr_status fs = epr_min_rotation_solve(&e, &K, &r);
        report(c, "min_rotation: forward motion refused",
               fs == EPR_ERR_EPIPOLE_AT_CENTRE ? EPR_OK : (fs < 0 ? fs : EPR_ERR_ARG), 0, 0);
    }
}

/* Exact matches of a fixed scene seen by two fixed cameras: the 8-point F
 * must put every one on its epipolar line. */
static void check_fundamental(st_ctx *c)
{
    epr_mat3 K, R1, F;
    epr_vec3 ax = {{0.1, 1.0, 0.05}}, uax;
    epr_match m[40];
    const double C1[3] = {0.6, 0.05, 0.1};
    double err = 0;
    epr_status s = EPR_OK;
    int i;
    TRY(epr_rotation_intrinsics(700.0, 320.0, 240.0, &K));
    TRY(epr_vec3_normalize(&ax, &uax));
    TRY(epr_rotation_rodrigues(&uax, 0.08, &R1));
    for (i = 0; i < 40 && s >= 0; i++) {
        /* Points spread over the view at depths 3..9 (deterministic). */
        epr_vec3 X = {{-2.0 + 0.65 * (i % 7), -1.2 + 0.45 * (i % 6),
                       3.0 + 0.15 * i}}, x0, Xc, x1;
        TRY(epr_mat3_apply(&K, &X, &x0));
        Xc.v[0] = X.v[0] - C1[0];
        Xc.v[1] = X.v[1] - C1[1];
        Xc.v[2] = X.v[2] - C1[2];
        TRY(epr_mat3_apply(&R1, &Xc, &x1));
        TRY(epr_mat3_apply(&K, &x1, &x1));
        m[i].x0 = x0.v[0] / x0.v[2];
        m[i].y0 = x0.v[1] / x0.v[2];
        /* NOLINTNEXTLINE(clang-analyzer-core.UndefinedBinaryOperatorResult): TRY-written */
        m[i].x1 = x1.v[0] / x1.v[2];
        m[i].y1 = x1.v[1] / x1.v[2];
    }
    TRY(epr_fundamental_8point(m, 40, &F));
    for (i = 0; i < 40 && s >= 0; i++) {
        double d = 0;
        TRY(epr_fundamental_sampson_distance(&F, &m[i], &d));
        if (!(d <= err))
            err = d;
    }
    report(c, "fundamental: 8-point on exact matches (px)", s, err, 1e-6);
}

int cmd_selftest(int argc, char **argv)
{
    st_ctx c = {0, 0, 0};
    const cli_opt table[] = {
        {"--quiet", CLI_FLAG, .dst = &c.quiet, .alias = "-q", .ival = 1},
        {0},
    };
    const cli_spec spec = {"selftest", k_help, table, NULL, 0, 0, NULL, NULL};
    int rc = cli_parse_or_report(&spec, argc, argv);
    if (rc != 0)
        return rc > 0 ? CLI_OK : CLI_BAD_INPUT;
    check_inverse(&c);
    check_svd(&c);
    check_axis_angle(&c);
    check_homography(&c);
    check_min_rotation(&c);
    check_fundamental(&c);
    printf("selftest: %d of %d checks passed (epirect %s)\n", c.checks - c.failures, c.checks,
           EPIRECT_VERSION_STRING);
    return c.failures ? CLI_FAILED : CLI_OK;
}
