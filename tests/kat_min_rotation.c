/* Known-answer vectors for epr_min_rotation_solve. Expected values computed once by
 * an independent plain-Python implementation of eq. 9-11 (homogeneous eq. 10)
 * and the in-plane turn, then hard-coded. Tolerance: 1e-12 relative to the
 * largest expected entry of each group (at least 1). Self-contained: public
 * API, stdio and math only. */
#include "kat_min_rotation.h"
#include <math.h>
#include "epirect/min_rotation.h"
#include "epirect/rotation.h"

static int kat_check(FILE *log, const char *what, const char *field, const double *got, const double *want, int n)
{
    double scale = 0.0;
    int i, fails = 0;
    for (i = 0; i < n; i++)
        if (fabs(want[i]) > scale) scale = fabs(want[i]);
    if (scale < 1.0) scale = 1.0;
    for (i = 0; i < n; i++)
        if (!(fabs(got[i] - want[i]) <= 1e-12 * scale)) {
            if (log) fprintf(log, "kat_min_rotation: %s.%s[%d] = %.17g, expected %.17g\n",
                             what, field, i, got[i], want[i]);
            fails++;
        }
    return fails;
}

typedef struct kat_case {
    const char *name;
    double f, cx, cy;
    double e[3];
    double axis[3];
    double theta_phi[2];
    double M[9];
    double e_inf[3];
} kat_case;

static const kat_case kat_cases[] = {
    {"finite", 800.0, 319.5, 239.5, {2500.0, 900.0, 1.0},
     {0.28990384786149503, -0.95705577632398164, 0.0},
     {-0.33768345521065701, 0.29412636962145261},
     {0.77637401124194372, 0.23517314121774996, 262.12248182283849,
      -0.38482810032457182, 0.92830206444511809, 126.59839281082319,
      -0.00039634343408382781, -0.00012005725210381485, 1.0989101121030027},
     {1.0, 0.0, 0.0}},
    /* negative homogeneous scale, phi near +pi/2, epipole lands on -x */
    {"negative", 1200.0, 640.0, 360.0, {-1500.0, -4000.0, -2.0},
     {-0.99775815627663633, 0.066922803164896336, 0.0},
     {0.6306214270452658, 1.5038234685854801},
     {0.033005186303824471, 0.49207732307520069, 1026.2081683920287,
      -1.0095964007806539, -0.10957466034955089, 976.3466212845924,
      -3.2884012511160563e-05, -0.00049027073198457572, 1.0052044733525218},
     {-1.0, 0.0, 0.0}},
    /* already at infinity: theta = 0, only the in-plane turn */
    {"infinity", 800.0, 319.5, 239.5, {1.0, -0.5, 0.0},
     {-0.44721359549995793, -0.89442719099991586, 0.0},
     {0.0, -0.46364760900080609},
     {0.89442719099991597, -0.44721359549995798, 140.83816859776684,
      0.44721359549995798, 0.89442719099991597, -117.60005600671639,
      0.0, 0.0, 1.0},
     {1.0, 0.0, 0.0}},
};

int kat_min_rotation(FILE *log)
{
    int fails = 0;
    size_t k;
    for (k = 0; k < sizeof kat_cases / sizeof kat_cases[0]; k++) {
        const kat_case *c = &kat_cases[k];
        epr_mat3 K;
        epr_vec3 e;
        epr_min_rotation_result r;
        epr_status st;
        double tp[2];
        e.v[0] = c->e[0]; e.v[1] = c->e[1]; e.v[2] = c->e[2];
        st = epr_rotation_intrinsics(c->f, c->cx, c->cy, &K);
        if (st == EPR_OK) st = epr_min_rotation_solve(&e, &K, &r);
        if (st != EPR_OK) {
            if (log) fprintf(log, "kat_min_rotation: %s returned status %d\n", c->name, (int)st);
            fails++;
            continue;
        }
        tp[0] = r.theta; tp[1] = r.phi;
        fails += kat_check(log, c->name, "axis", r.axis.v, c->axis, 3);
        fails += kat_check(log, c->name, "theta_phi", tp, c->theta_phi, 2);
        fails += kat_check(log, c->name, "M", r.M.m, c->M, 9);
        fails += kat_check(log, c->name, "e_inf", r.e_inf.v, c->e_inf, 3);
    }
    return fails;
}
