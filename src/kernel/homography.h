/* kernel/homography.h: plane homographies of matches (internal,
 * unchecked): the transfer error (image 1) of a match under H, the exact
 * homography of 4 matches, and a seeded RANSAC of the dominant plane of an
 * epr_match array. H maps a left point x0 to its right point, x1 ~ H x0
 * (row-major double[9]); the arithmetic order is fixed so that every
 * caller computes the same bits. */
#ifndef EPR_KERNEL_HOMOGRAPHY_H
#define EPR_KERNEL_HOMOGRAPHY_H

#include <math.h>
#include <stddef.h>

#include "epirect/fundamental.h"
#include "mat3.h"   /* kernel/: beside this header */
#include "prng.h"

/* The squared transfer error |H x0 - x1|^2 of p = (x0, y0, x1, y1); +Inf or
 * NaN where H x0 is at infinity (w = 0), which fails every "< t" test as
 * well. No branch, so that loops over it vectorise. */
static inline double epr_k_h_err2(const double *H, const double *p)
{
    double h[3], dx, dy;
    epr_k_m3_apply_xy(H, p[0], p[1], h);
    dx = h[0] / h[2] - p[2];
    dy = h[1] / h[2] - p[3];
    return dx * dx + dy * dy;
}

/* epr_k_h_err2, HUGE_VAL where w = 0 (so "> t" tests see it off H too).
 * Out of line: the callers outside loops stay small. */
double epr_k_h_err2_checked(const double *H, const double *p);

/* A homography in coordinates centred on its sample: x1 - c1 ~ h (x0 - c0),
 * h[8] = 1 (the 4-point solve's conditioning without a scaling pass). */
typedef struct epr_k_hom { double h[9], c0[2], c1[2]; } epr_k_hom;

/* m's transfer error under H, squared, px^2 (image 1); as epr_k_h_err2 at
 * infinity. */
static inline double epr_k_hom_err2(const epr_k_hom *H, const epr_match *m)
{
    double p[4];
    p[0] = m->x0 - H->c0[0];
    p[1] = m->y0 - H->c0[1];
    p[2] = m->x1 - H->c1[0];
    p[3] = m->y1 - H->c1[1];
    return epr_k_h_err2(H->h, p);
}

/* The homography through q[0..3] exactly (centred on their means; Gaussian
 * elimination with partial pivoting, a pivot relative to its column's
 * scale); 0 when they do not fix one (three collinear, coincident), *H
 * then unspecified. */
int epr_k_hom4(const epr_match *const q[4], epr_k_hom *H);

/* The RANSAC of epr_k_hom_ransac: a match is on H when its squared
 * transfer error is below px2; at most tries 4-point samples, fewer once
 * an all-inlier sample of the best's share would have been drawn with
 * probability conf (0 < conf < 1). */
typedef struct epr_k_hom_ransac_cfg {
    double px2, conf;
    size_t tries;
} epr_k_hom_ransac_cfg;

/* The homography of the most of m[n], n <= 2^24 (samples of 4 distinct
 * indices drawn from r) into *H; its count (0, *H all zero, when n < 4 or no sample
 * fixes one: every transfer error is then NaN, no match on it). */
size_t epr_k_hom_ransac(const epr_match *m, size_t n, const epr_k_hom_ransac_cfg *c, epr_k_lcg *r,
                        epr_k_hom *H);

#endif
