/* Known-answer vectors for the rotation module. The expected values were
 * computed once by an independent plain-Python implementation of the same
 * formulas (textbook Rodrigues with 1 - cos, cofactor inverse) and are
 * hard-coded here. Tolerance: 1e-12 relative to the largest expected entry
 * of each group, which absorbs libm ulp differences between targets.
 * Self-contained: public API, stdio and math only. */
#include "kat_rotation.h"
#include <math.h>
#include "epirect/rotation.h"

static int kat_check(FILE *log, const char *what, const double *got, const double *want, int n)
{
    double scale = 0.0;
    int i, fails = 0;
    for (i = 0; i < n; i++)
        if (fabs(want[i]) > scale) scale = fabs(want[i]);
    if (scale < 1.0) scale = 1.0;
    for (i = 0; i < n; i++)
        if (!(fabs(got[i] - want[i]) <= 1e-12 * scale)) {
            if (log) fprintf(log, "kat_rotation: %s[%d] = %.17g, expected %.17g\n",
                             what, i, got[i], want[i]);
            fails++;
        }
    return fails;
}

static int kat_status(FILE *log, const char *what, epr_status st)
{
    if (st == EPR_OK) return 0;
    if (log) fprintf(log, "kat_rotation: %s returned status %d\n", what, (int)st);
    return 1;
}

int kat_rotation(FILE *log)
{
    static const double R_want[9] = {
        0.78163917390702509, -0.48292928421421222, 0.39473979817379978,
        0.55011723070435836, 0.83203013377463464, -0.071392499417875857,
        -0.29395787843858057, 0.27295633888831433, 0.91601506688731726};
    static const double axis_want[4] = {
        0.2672612419124244, 0.53452248382484879, 0.80178372573727319, 0.7};
    static const double Rpi_in[9] = {
        -0.27999999999999681, -7.9999999967045311e-08, 0.95999999999999763,
        7.9999999967045311e-08, -0.999999999999995, -5.999999997528397e-08,
        0.95999999999999763, 5.999999997528397e-08, 0.28000000000000214};
    static const double axispi_want[4] = {0.6, 0.0, 0.8, 3.1415925535897933};
    static const double M_want[9] = {
        0.6642397462056171, -0.37391734637069168, 485.78725795262369,
        0.46211359084680831, 0.91374643772932385, -204.21595512651652,
        -0.00036744734804822573, 0.00034119542361039294, 0.95169819063403627};
    static const double M025_want[9] = {
        0.94995688844913873, -0.11621707160778925, 119.15003072828299,
        0.11489756525599445, 1.0049806489395896, -71.198334356368235,
        -0.00011223978705034504, 6.6347657651333165e-05, 1.0145155404211386};
    static const double Rc_want[9] = {
        0.97590007294853309, 0.097590007294853315, 0.19518001458970663,
        -0.099503719020998929, 0.99503719020998915, 0.0,
        -0.19421137330248636, -0.019421137330248639, 0.98076743517755616};
    static const double H0_want[9] = {
        0.89833690573585268, 0.08983369057358527, 160.96539693601591,
        -0.1576457489034308, 0.98922298722174606, 48.342712060062723,
        -0.00024276421662810797, -2.42764216628108e-05, 1.0641448053784799};
    static const double H1_want[9] = {
        0.92920839072313144, 0.087642624949839279, 94.733259235631351,
        -0.12443450092962378, 0.96509559728950822, 42.367412062198156,
        -0.00011625336754953355, -2.3684313817376388e-05, 1.0360535568383786};
    int fails = 0, i;
    epr_status st;
    epr_vec3 n = {{1.0, 2.0, 3.0}}, ax, ny = {{0.0, 1.0, 0.0}}, C0 = {{0, 0, 0}}, C1 = {{1, 0.1, 0.2}};
    epr_mat3 R, Rpi, K, K1, R0, R1, M, Ms, M025, H0, H1, Rc;
    double got[4], th;

    /* Rodrigues of the (unnormalised) axis (1, 2, 3), 0.7 rad */
    st = epr_rotation_rodrigues(&n, 0.7, &R);
    fails += kat_status(log, "rodrigues", st);
    if (st == EPR_OK) fails += kat_check(log, "rodrigues", R.m, R_want, 9);

    /* axis-angle of that literal matrix, and of one 1e-7 short of pi */
    for (i = 0; i < 9; i++) R.m[i] = R_want[i];
    st = epr_rotation_axis_angle(&R, &ax, &th);
    fails += kat_status(log, "axis_angle", st);
    if (st == EPR_OK) {
        got[0] = ax.v[0]; got[1] = ax.v[1]; got[2] = ax.v[2]; got[3] = th;
        fails += kat_check(log, "axis_angle", got, axis_want, 4);
    }
    for (i = 0; i < 9; i++) Rpi.m[i] = Rpi_in[i];
    st = epr_rotation_axis_angle(&Rpi, &ax, &th);
    fails += kat_status(log, "axis_angle_pi", st);
    if (st == EPR_OK) {
        got[0] = ax.v[0]; got[1] = ax.v[1]; got[2] = ax.v[2]; got[3] = th;
        fails += kat_check(log, "axis_angle_pi", got, axispi_want, 4);
    }

    /* M = K R K^-1 for K = (800, 319.5, 239.5), and its recovery from -2.5 M */
    st = epr_rotation_intrinsics(800.0, 319.5, 239.5, &K);
    fails += kat_status(log, "intrinsics", st);
    st = epr_rotation_homography(&K, &R, &M);
    fails += kat_status(log, "rotation_homography", st);
    if (st == EPR_OK) fails += kat_check(log, "rotation_homography", M.m, M_want, 9);
    for (i = 0; i < 9; i++) Ms.m[i] = -2.5 * M_want[i];
    st = epr_rotation_homography_axis_angle(&Ms, &K, &ax, &th);
    fails += kat_status(log, "homography_axis_angle", st);
    if (st == EPR_OK) {
        got[0] = ax.v[0]; got[1] = ax.v[1]; got[2] = ax.v[2]; got[3] = th;
        fails += kat_check(log, "homography_axis_angle", got, axis_want, 4);
    }
    /* M(1/4) of -2.5 M */
    st = epr_rotation_power(&Ms, &K, 0.25, &M025);
    fails += kat_status(log, "rotation_power", st);
    if (st == EPR_OK) fails += kat_check(log, "rotation_power", M025.m, M025_want, 9);

    /* 2.2: camera 0 = (K, I, 0), camera 1 = ((820, 300, 250), Ry(0.1), (1, 0.1, 0.2)) */
    st = epr_rotation_intrinsics(820.0, 300.0, 250.0, &K1);
    fails += kat_status(log, "intrinsics", st);
    st = epr_mat3_identity(&R0);
    fails += kat_status(log, "identity", st);
    st = epr_rotation_rodrigues(&ny, 0.1, &R1);
    fails += kat_status(log, "rodrigues_y", st);
    st = epr_rotation_rectify_calibrated(&K, &R0, &C0, &K1, &R1, &C1, NULL, &H0, &H1, &Rc);
    fails += kat_status(log, "rectify_calibrated", st);
    if (st == EPR_OK) {
        fails += kat_check(log, "rectify_calibrated.R", Rc.m, Rc_want, 9);
        fails += kat_check(log, "rectify_calibrated.H0", H0.m, H0_want, 9);
        fails += kat_check(log, "rectify_calibrated.H1", H1.m, H1_want, 9);
    }
    return fails;
}
