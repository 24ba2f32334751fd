/* Known answers for the fundamental module (host and Cortex-M4 self-test).
 *
 * The scene: F = [e']x H with e' = (3000, 100, 1) and the dyadic
 * H = [1 1/64 4; -1/128 1 -2; 1/8192 0 1], so every entry of F is exact in
 * binary (F_INT below). 24 matches x1 ~ H x0 + lambda e' (x0 on a 1/8 px
 * grid in 640x480, lambda in [-0.02, 0.02]) were computed in exact rational
 * arithmetic and rounded once to double; 8 random pairs (all >= 88 px from
 * their epipolar lines) sit at rows 2, 6, ..., 30. The left epipole
 * H^-1 e' was computed the same way. Cheap: a few dozen small solves. */
#include "kat_fundamental.h"
#include "epirect/fundamental.h"
#include <math.h>
#include <string.h>

#define KAT_N 32

static const double k_F_int[9] = {
    0.02001953125, -1.0, 102.0, 0.6337890625, 0.015625, -2996.0, -123.4375, 2998.4375, -6400.0};
static const double k_e0[3] = {2995.5146672161864, 124.67113151457563, 0.6343365884745866};
static const double k_e1[3] = {3000.0, 100.0, 1.0};

static const epr_match k_m[KAT_N] = {
    {637.75, 130.75, 636.651534170921, 114.58527008588499},
    {367.125, 407.125, 399.50036340200836, 380.87638411075295},
    {600.0, 1.5, 610.25, 347.0},
    {542.75, 14.75, 521.8247350784968, 8.307775525458963},
    {255.0, 332.25, 209.25826064825972, 322.08514600495556},
    {160.5, 57.875, 159.43994397138744, 53.52592449847249},
    {346.0, 33.75, 317.25, 181.75},
    {480.25, 444.625, 446.1438725206608, 416.78361163065404},
    {389.875, 278.375, 342.5903313574608, 263.2176262358797},
    {587.625, 127.625, 508.91155567929314, 113.17110008272948},
    {313.25, 246.0, 323.25, 94.5},
    {221.875, 208.875, 207.59929575321942, 200.2885607608374},
    {186.375, 469.125, 245.0260269227643, 448.7629558501465},
    {398.75, 81.625, 431.8028976042481, 73.43969483208974},
    {492.75, 241.75, 180.25, 29.0},
    {73.625, 71.0, 111.24414432644382, 68.18113065389802},
    {632.25, 227.75, 563.3154220646344, 206.32716496410225},
    {135.375, 0.875, 80.39793361968154, -4.171067760869003},
    {262.25, 11.5, 366.0, 432.5},
    {214.375, 396.0, 194.22783660462275, 384.81831763664053},
    {169.75, 446.625, 144.892399699935, 438.10883573376464},
    {296.125, 160.5, 266.08528276487885, 151.22460791781674},
    {413.75, 9.25, 562.0, 403.25},
    {552.125, 448.5, 561.162457092846, 409.9965938475325},
    {209.625, 93.0, 250.85824212059137, 87.32241334557908},
    {201.5, 457.5, 206.45286289880823, 443.16250371027076},
    {428.75, 187.25, 385.25, 296.0},
    {305.875, 11.0, 294.84489033782603, 6.232308118861487},
    {424.75, 84.875, 377.58723328624666, 75.34079519748576},
    {270.125, 33.25, 257.7806406754403, 27.996863486693133},
    {9.25, 231.75, 47.75, 362.25},
    {308.5, 418.5, 335.3229833778984, 395.9670026131795},
};

static int is_outlier(int i) { return i % 4 == 2; }

/* Largest |a - b| over the 9 entries. */
static double maxdiff(const double *a, const double *b)
{
    double d = 0.0;
    int i;
    for (i = 0; i < 9; i++) d = fmax(d, fabs(a[i] - b[i]));
    return d;
}

/* F_INT at unit Frobenius norm, largest-magnitude entry positive (the
 * library's sign convention). */
static void expected_F(double *F)
{
    double s = 0.0, big = 0.0;
    int i, ib = 0;
    for (i = 0; i < 9; i++) s += k_F_int[i] * k_F_int[i];
    s = sqrt(s);
    for (i = 0; i < 9; i++) {
        F[i] = k_F_int[i] / s;
        if (fabs(F[i]) > big) { big = fabs(F[i]); ib = i; }
    }
    if (F[ib] < 0.0) for (i = 0; i < 9; i++) F[i] = -F[i];
}

static void unit3(const double *v, double *u)
{
    double s = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    u[0] = v[0] / s; u[1] = v[1] / s; u[2] = v[2] / s;
}

int kat_fundamental(FILE *log)
{
    int fails = 0, i, k;
    double Fe[9];
    unsigned char inl[KAT_N], mask[KAT_N];
    epr_mat3 F;
    expected_F(Fe);
    for (i = 0; i < KAT_N; i++) inl[i] = (unsigned char)!is_outlier(i);

    {   /* Sampson distance of a rectified pair: |y0 - y1| / sqrt 2 */
        epr_mat3 R = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};
        epr_match m = {10.0, 20.0, 3.0, 23.0};
        double d = 0.0;
        if (epr_fundamental_sampson_distance(&R, &m, &d) != EPR_OK || fabs(d - 2.1213203435596424) > 1e-12) {
            fprintf(log, "kat_fundamental: sampson %.17g\n", d);
            fails++;
        }
    }
    {   /* 8-point on the 24 exact matches: F itself */
        epr_status st = epr_fundamental_8point_masked(k_m, KAT_N, inl, &F);
        double worst = 0.0;
        if (st == EPR_OK)
            for (i = 0; i < KAT_N; i++) {
                double d = 1.0;
                if (inl[i] && epr_fundamental_sampson_distance(&F, &k_m[i], &d) == EPR_OK) worst = fmax(worst, d);
            }
        if (st != EPR_OK || maxdiff(F.m, Fe) > 1e-9 || worst > 1e-9) {
            fprintf(log, "kat_fundamental: 8-point status %d, |F - F_true| %.3g, worst Sampson %.3g px\n",
                    (int)st, st == EPR_OK ? maxdiff(F.m, Fe) : -1.0, worst);
            fails++;
        }
        /* with the 8 outliers in, something else */
        st = epr_fundamental_8point(k_m, KAT_N, &F);
        if (st != EPR_OK || maxdiff(F.m, Fe) < 1e-3) {
            fprintf(log, "kat_fundamental: 8-point with outliers status %d\n", (int)st);
            fails++;
        }
    }
    {   /* 7-point on the first 7 inliers: one of the solutions is F */
        epr_match s[7];
        epr_mat3 Fs[3];
        int cnt = 0, hit = 0;
        for (i = 0, k = 0; k < 7; i++) if (inl[i]) s[k++] = k_m[i];
        if (epr_fundamental_7point(s, Fs, &cnt) == EPR_OK)
            for (k = 0; k < cnt; k++) if (maxdiff(Fs[k].m, Fe) < 1e-7) hit = 1;
        if (!hit) {
            fprintf(log, "kat_fundamental: 7-point (%d solutions) missed F\n", cnt);
            fails++;
        }
    }
    {   /* robust: exactly the 24 inliers, F to 1e-9 */
        epr_fundamental_result r;
        epr_status st = epr_fundamental_ransac(k_m, KAT_N, NULL, mask, &r);
        if (st != EPR_OK || r.inliers != 24 || memcmp(mask, inl, KAT_N) != 0 ||
            maxdiff(r.F.m, Fe) > 1e-9) {
            fprintf(log, "kat_fundamental: ransac status %d, %d inliers, |F - F_true| %.3g\n",
                    (int)st, st == EPR_OK ? (int)r.inliers : -1, st == EPR_OK ? maxdiff(r.F.m, Fe) : -1.0);
            fails++;
        }
    }
    {   /* LM from a perturbed start on the inliers: back to F */
        epr_status st;
        for (i = 0; i < 9; i++) F.m[i] = Fe[i] + 1e-4 * (double)((i * 7) % 5 - 2);
        st = epr_fundamental_refine(k_m, KAT_N, inl, 0, &F, NULL);
        if (st != EPR_OK || maxdiff(F.m, Fe) > 1e-9) {
            fprintf(log, "kat_fundamental: refine status %d, |F - F_true| %.3g\n", (int)st, maxdiff(F.m, Fe));
            fails++;
        }
    }
    {   /* epipoles: left H^-1 e', right e' */
        epr_mat3 Fi;
        epr_vec3 e0, e1;
        double u0[3], u1[3], d = 0.0;
        bool inf0 = true, inf1 = true;
        epr_status st;
        for (i = 0; i < 9; i++) Fi.m[i] = k_F_int[i];
        st = epr_fundamental_epipoles(&Fi, &e0, &e1, &inf0, &inf1);
        unit3(k_e0, u0);
        unit3(k_e1, u1);
        for (i = 0; i < 3; i++) d = fmax(d, fmax(fabs(e0.v[i] - u0[i]), fabs(e1.v[i] - u1[i])));
        if (st != EPR_OK || d > 1e-12 || inf0 != 0 || inf1 != 0) {
            fprintf(log, "kat_fundamental: epipoles status %d, error %.3g\n", (int)st, d);
            fails++;
        }
    }
    {   /* bad input: distinct statuses, outputs untouched */
        epr_match bad[KAT_N];
        epr_fundamental_result r;
        epr_status s1, s2, s3, s4;
        memcpy(bad, k_m, sizeof bad);
        for (i = 0; i < 9; i++) F.m[i] = 42.0;
        r.F = F; r.inliers = 42; r.iterations = 42;
        s1 = epr_fundamental_8point(k_m, 7, &F);
        bad[5].y1 = NAN;
        s2 = epr_fundamental_ransac(bad, KAT_N, NULL, NULL, &r);
        memcpy(bad, k_m, sizeof bad);
        for (i = 0; i < KAT_N; i++) { bad[i].x0 = 100.0; bad[i].y0 = 50.0; }
        s3 = epr_fundamental_8point(bad, KAT_N, &F);
        s4 = epr_fundamental_ransac(bad, KAT_N, NULL, NULL, &r);
        if (s1 != EPR_ERR_TOO_FEW_MATCHES || s2 != EPR_ERR_NOT_FINITE || s3 != EPR_ERR_DEGENERATE ||
            s4 != EPR_ERR_DEGENERATE || F.m[0] != 42.0 || r.F.m[8] != 42.0 || r.inliers != 42) {
            fprintf(log, "kat_fundamental: bad-input statuses %d %d %d %d\n", (int)s1, (int)s2, (int)s3, (int)s4);
            fails++;
        }
    }
    return fails;
}
