/* kernel/homography.c: the out-of-line homography kernels (internal);
 * contracts in kernel/homography.h. */
#include <string.h>

#include "kernel/homography.h"

double epr_k_h_err2_checked(const double *H, const double *p)
{
    double w = H[6] * p[0] + H[7] * p[1] + H[8];
    return w == 0.0 ? HUGE_VAL : epr_k_h_err2(H, p);
}

/* The two rows of q's constraint, centred, into r0 and r1 (last column:
 * the right-hand side). */
static void hom4_rows(const epr_match *q, const epr_k_hom *H, double *r0, double *r1)
{
    double x = q->x0 - H->c0[0], y = q->y0 - H->c0[1], u = q->x1 - H->c1[0], v = q->y1 - H->c1[1];
    r0[0] = x; r0[1] = y; r0[2] = 1; r0[3] = 0; r0[4] = 0; r0[5] = 0;
    r0[6] = -u * x; r0[7] = -u * y; r0[8] = u;
    r1[0] = 0; r1[1] = 0; r1[2] = 0; r1[3] = x; r1[4] = y; r1[5] = 1;
    r1[6] = -v * x; r1[7] = -v * y; r1[8] = v;
}

int epr_k_hom4(const epr_match *const q[4], epr_k_hom *H)
{
    double A[8][9], cm[8] = {0};
    int i, j, k;
    memset(H, 0, sizeof *H);
    for (i = 0; i < 4; i++) {
        H->c0[0] += 0.25 * q[i]->x0; H->c0[1] += 0.25 * q[i]->y0;
        H->c1[0] += 0.25 * q[i]->x1; H->c1[1] += 0.25 * q[i]->y1;
    }
    for (i = 0; i < 4; i++) {
        hom4_rows(q[i], H, A[2 * i], A[2 * i + 1]);
        for (j = 0; j < 8; j++) cm[j] = fmax(cm[j], fmax(fabs(A[2 * i][j]), fabs(A[2 * i + 1][j])));
    }
    for (k = 0; k < 8; k++) {   /* a pivot relative to its column's scale */
        int p = k;
        for (i = k + 1; i < 8; i++) if (fabs(A[i][k]) > fabs(A[p][k])) p = i;
        if (!(fabs(A[p][k]) > 1e-9 * cm[k])) return 0;
        for (j = 0; j < 9 && p != k; j++) { double t = A[k][j]; A[k][j] = A[p][j]; A[p][j] = t; }
        for (i = k + 1; i < 8; i++) {
            double f = A[i][k] / A[k][k];
            for (j = k; j < 9; j++) A[i][j] -= f * A[k][j];
        }
    }
    for (k = 7; k >= 0; k--) {
        double t = A[k][8];
        for (j = k + 1; j < 8; j++) t -= A[k][j] * H->h[j];
        H->h[k] = t / A[k][k];
    }
    H->h[8] = 1.0;
    return 1;
}

/* 4 distinct indices below n (n >= 4) from r into q. */
static void hom_sample(const epr_match *m, size_t n, epr_k_lcg *r, const epr_match *q[4])
{
    size_t id[4];
    int k, j;
    for (k = 0; k < 4; k++) {
        do {
            id[k] = epr_k_lcg_index(r, n);
            for (j = 0; j < k && id[j] != id[k]; j++) {}
        } while (j < k);
        q[k] = &m[id[k]];
    }
}

size_t epr_k_hom_ransac(const epr_match *m, size_t n, const epr_k_hom_ransac_cfg *c, epr_k_lcg *r,
                        epr_k_hom *H)
{
    size_t best = 0, t, i, need = c->tries;
    memset(H, 0, sizeof *H);
    for (t = 0; n >= 4 && t < need; t++) {
        const epr_match *q[4];
        size_t cnt = 0;
        epr_k_hom h;
        hom_sample(m, n, r, q);
        if (!epr_k_hom4(q, &h)) continue;
        for (i = 0; i < n; i++) cnt += (size_t)(epr_k_hom_err2(&h, &m[i]) < c->px2);
        if (cnt > best) {   /* the adaptive count of 4-point samples */
            double w = (double)cnt / (double)n, p4 = w * w * w * w;
            double k = p4 < 1.0 ? ceil(log(1.0 - c->conf) / log(1.0 - p4)) : 1.0;
            best = cnt;
            *H = h;
            need = k >= 1.0 && k < (double)c->tries ? (size_t)k : c->tries;   /* also -Inf: 1 - p4 == 1 */
        }
    }
    return best;
}
