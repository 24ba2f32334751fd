/* Known answers for the rectify module: the calibrated path on exact cameras
 * (rectified F = [1 0 0]_x, matching rows equal) and the distortion figures
 * of simple homographies. Same checks on the host and on Cortex-M4. */
#include "kat_rectify.h"
#include "epirect/rectify.h"
#include "epirect/rotation.h"
#include <math.h>

static int near(double a, double b, double tol) { return fabs(a - b) <= tol; }

int kat_rectify(FILE *log)
{
    int fails = 0, i;
    epr_mat3 K = {{700, 0, 319.5, 0, 700, 239.5, 0, 0, 1}}, R0, R1, I;
    epr_vec3 ax0 = {{0.2, 1.0, 0.1}}, ax1 = {{-0.1, 0.9, 0.3}};
    epr_vec3 C0 = {{0, 0, 0}}, C1 = {{1.0, 0.05, 0.1}};
    epr_rectify_result r;
    double o = -1, a = -1;

    if (epr_rodrigues(&ax0, 0.05, &R0) != EPR_OK || epr_rodrigues(&ax1, -0.08, &R1) != EPR_OK) {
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
    if (epr_homography_distortion(&I, 640, 480, &o, &a) != EPR_OK || !near(o, 0, 1e-12) || !near(a, 1, 1e-12)) {
        fprintf(log, "kat_rectify: identity distortion %.17g %.17g\n", o, a);
        fails++;
    }
    {
        /* A horizontal shear x' = x + 0.1 y: the vertical midline turns by
         * atan(0.1) = 5.7105931374996 deg. */
        epr_mat3 S = {{1, 0.1, 0, 0, 1, 0, 0, 0, 1}};
        if (epr_homography_distortion(&S, 640, 480, &o, &a) != EPR_OK ||
            !near(o, 5.7105931374996425, 1e-9)) {
            fprintf(log, "kat_rectify: shear orthogonality %.17g\n", o);
            fails++;
        }
    }
    return fails;
}
