/* Known answers for the rectify module: the calibrated path on exact cameras
 * (rectified F = [1 0 0]_x, matching rows equal) and the distortion figures
 * of simple homographies. Same checks on the host and on Cortex-M4. */
#include "kat_rectify.h"
#include "epirect/rectify.h"
#include "epirect/rotation.h"
#include <math.h>

static int near(double a, double b, double tol) { return fabs(a - b) <= tol; }

/* Uncalibrated path from an exact F with a known K, camera 1 rolled by 150
 * degrees about its optical axis: the two in-plane turns of the closed-form
 * start point opposite ways along the baseline and one must be turned by a
 * further 180 degrees. Twelve exact matches; every rectified row pair must
 * agree, with and without the refinement. */
static int kat_rolled_pair(FILE *log)
{
    static const double X[12][3] = {
        {0.3, -0.2, 5}, {-1.1, 0.7, 8}, {1.5, 1.0, 10}, {0.5, -1.2, 6}, {-0.8, -0.6, 7}, {1.2, 0.3, 9},
        {0.0, 0.9, 11}, {-1.4, -0.1, 6.5}, {0.9, -0.8, 12}, {-0.4, 1.3, 9.5}, {0.7, 0.1, 4.5}, {-0.2, -1.0, 10.5}};
    epr_mat3 K = {{700, 0, 319.5, 0, 700, 239.5, 0, 0, 1}}, R0, R1, Rz, E, Ki, KiT, T, F, tx, R0T;
    epr_vec3 ax0 = {{0.3, 1.0, 0.2}}, axz = {{0, 0, 1}}, C1 = {{1.0, 0.05, 0.1}}, t, c, q;
    epr_match m[12];
    epr_rectify_params p;
    epr_rectify_result r;
    epr_status st;
    double det0, det1;
    int j, k, pass, fails = 0;
    (void)epr_rotation_rodrigues(&ax0, 0.04, &R0);
    (void)epr_rotation_rodrigues(&axz, 150.0 * 3.14159265358979323846 / 180.0, &Rz);
    (void)epr_mat3_mul(&Rz, &R0, &R1);
    for (j = 0; j < 12; j++) {
        for (k = 0; k < 2; k++) {
            epr_vec3 d = {{X[j][0] - (k ? C1.v[0] : 0), X[j][1] - (k ? C1.v[1] : 0), X[j][2] - (k ? C1.v[2] : 0)}};
            (void)epr_mat3_apply(k ? &R1 : &R0, &d, &c);
            (void)epr_mat3_apply(&K, &c, &q);
            if (k) { m[j].x1 = q.v[0] / q.v[2]; m[j].y1 = q.v[1] / q.v[2]; }
            else { m[j].x0 = q.v[0] / q.v[2]; m[j].y0 = q.v[1] / q.v[2]; }
        }
    }
    /* F = K^-T [t]x R1 R0^T K^-1, t = R1 (C0 - C1) */
    {
        epr_vec3 d = {{-C1.v[0], -C1.v[1], -C1.v[2]}};
        (void)epr_mat3_apply(&R1, &d, &t);
    }
    (void)epr_mat3_cross_matrix(&t, &tx);
    (void)epr_mat3_transpose(&R0, &R0T);
    (void)epr_mat3_mul(&R1, &R0T, &E);
    (void)epr_mat3_mul(&tx, &E, &E);
    (void)epr_mat3_inverse(&K, &Ki);
    (void)epr_mat3_transpose(&Ki, &KiT);
    (void)epr_mat3_mul(&E, &Ki, &T);
    (void)epr_mat3_mul(&KiT, &T, &F);
    /* Pass 0: no refinement (max_iterations 0): the closed-form start
     * itself must rectify exact data exactly, and say it did not converge.
     * Pass 1: the default refinement, converged. */
    for (pass = 0; pass < 2; pass++) {
        (void)epr_rectify_params_default(&p);
        p.have_K = 1;
        p.K0 = K;
        p.K1 = K;
        p.refit_threshold = 0.0;
        if (pass == 0) p.max_iterations = 0;
        st = epr_rectify_from_fundamental(&F, m, 12, 640, 480, &p, NULL, &r);
        if (st != (pass == 0 ? EPR_WARN_NOT_CONVERGED : EPR_OK)) {
            fprintf(log, "kat_rectify: rolled pair (pass %d) status %d\n", pass, (int)st);
            fails++;
            continue;
        }
        for (j = 0; j < 12; j++) {
            double u0 = 0, v0 = 0, u1 = 0, v1 = 1e300;
            if (epr_mat3_apply_point(&r.H0, m[j].x0, m[j].y0, &u0, &v0) != EPR_OK ||
                epr_mat3_apply_point(&r.H1, m[j].x1, m[j].y1, &u1, &v1) != EPR_OK || !near(v0, v1, 1e-6)) {
                fprintf(log, "kat_rectify: rolled pair (pass %d) match %d rows %.17g vs %.17g\n", pass, j, v0, v1);
                fails++;
            }
        }
        if (epr_mat3_det(&r.H0, &det0) != EPR_OK || epr_mat3_det(&r.H1, &det1) != EPR_OK ||
            !(det0 * r.H0.m[8] > 0.0) || !(det1 * r.H1.m[8] > 0.0)) {
            fprintf(log, "kat_rectify: rolled pair (pass %d) mirrored (det %.3g %.3g)\n", pass, det0, det1);
            fails++;
        }
    }
    return fails;
}

int kat_rectify(FILE *log)
{
    int fails = 0, i;
    epr_mat3 K = {{700, 0, 319.5, 0, 700, 239.5, 0, 0, 1}}, R0, R1, I;
    epr_vec3 ax0 = {{0.2, 1.0, 0.1}}, ax1 = {{-0.1, 0.9, 0.3}};
    epr_vec3 C0 = {{0, 0, 0}}, C1 = {{1.0, 0.05, 0.1}};
    epr_rectify_result r;
    double o = -1, a = -1;

    if (epr_rotation_rodrigues(&ax0, 0.05, &R0) != EPR_OK || epr_rotation_rodrigues(&ax1, -0.08, &R1) != EPR_OK) {
        fprintf(log, "kat_rectify: rodrigues failed\n");
        return 1;
    }
    for (i = 0; i < 2; i++) {
        epr_status st = epr_rectify_calibrated_pair(&K, &R0, &C0, &K, &R1, &C1, 640, 480, i, NULL, &r);
        if (st != EPR_OK) {
            fprintf(log, "kat_rectify: calibrated (minimal=%d) status %d\n", i, (int)st);
            fails++;
            continue;
        }
        /* Exact points seen by both cameras land on the same rectified row. */
        {
            static const double X[4][3] = {{0.3, -0.2, 5}, {-1.1, 0.7, 8}, {2.0, 1.0, 12}, {0.5, -1.5, 6}};
            int j, k;
            for (j = 0; j < 4; j++) {
                double y[2];
                for (k = 0; k < 2; k++) {
                    const epr_mat3 *Rk = k ? &R1 : &R0;
                    const epr_vec3 *Ck = k ? &C1 : &C0;
                    const epr_mat3 *Hk = k ? &r.H1 : &r.H0;
                    epr_vec3 d = {{X[j][0] - Ck->v[0], X[j][1] - Ck->v[1], X[j][2] - Ck->v[2]}}, c, q;
                    double u, v;
                    (void)epr_mat3_apply(Rk, &d, &c);
                    (void)epr_mat3_apply(&K, &c, &q);
                    if (epr_mat3_apply_point(Hk, q.v[0] / q.v[2], q.v[1] / q.v[2], &u, &v) != EPR_OK) v = 1e300;
                    y[k] = v;
                }
                if (!near(y[0], y[1], 1e-9)) {
                    fprintf(log, "kat_rectify: (minimal=%d) point %d rows %.17g vs %.17g\n", i, j, y[0], y[1]);
                    fails++;
                }
            }
        }
        if (r.width != 640 || r.height != 480) {
            fprintf(log, "kat_rectify: output size %dx%d\n", r.width, r.height);
            fails++;
        }
    }
    (void)epr_mat3_identity(&I);
    if (epr_rectify_distortion(&I, 640, 480, &o, &a) != EPR_OK || !near(o, 0, 1e-12) || !near(a, 1, 1e-12)) {
        fprintf(log, "kat_rectify: identity distortion %.17g %.17g\n", o, a);
        fails++;
    }
    {
        /* A horizontal shear x' = x + 0.1 y: the vertical midline turns by
         * atan(0.1) = 5.7105931374996 deg. */
        epr_mat3 S = {{1, 0.1, 0, 0, 1, 0, 0, 0, 1}};
        if (epr_rectify_distortion(&S, 640, 480, &o, &a) != EPR_OK ||
            !near(o, 5.7105931374996425, 1e-9)) {
            fprintf(log, "kat_rectify: shear orthogonality %.17g\n", o);
            fails++;
        }
    }
    fails += kat_rolled_pair(log);
    return fails;
}
