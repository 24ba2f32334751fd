/* Shared test helpers: a seeded PRNG (no rand()), random rotations,
 * intrinsics and scenes. Used by every module's tests. */
#ifndef EPR_TESTUTIL_H
#define EPR_TESTUTIL_H
#include <stdint.h>
#include "epirect/mat3.h"

typedef struct tu_rng { uint64_t s; } tu_rng;

void tu_seed(tu_rng *r, uint64_t seed);
uint64_t tu_next(tu_rng *r);                 /* splitmix64 */
double tu_uniform(tu_rng *r, double lo, double hi);
double tu_gauss(tu_rng *r);                  /* N(0, 1), Box-Muller */
void tu_unit_vector(tu_rng *r, epr_vec3 *v); /* uniform on the sphere */
/* R = Rodrigues(random axis, angle uniform in [-max_angle, max_angle]) */
void tu_random_rotation(tu_rng *r, double max_angle, epr_mat3 *R);
/* K with f in [f_lo, f_hi], principal point near (w-1)/2, (h-1)/2 */
void tu_random_K(tu_rng *r, double f_lo, double f_hi, double w, double h, epr_mat3 *K);
/* K as above for a random image of 320..4000 by 240..3000 px, f in [0.3w, 3w] */
void tu_random_K_any(tu_rng *r, epr_mat3 *K);
/* 3-vector helpers on plain arrays */
double tu_dot3(const double *a, const double *b);
void tu_cross3(const double *a, const double *b, double *o);
double tu_norm3(const double *a);
/* Rodrigues for a unit axis n and angle t, written independently of the
 * library (plain 1 - cos: fine at the tolerances the tests use). */
void tu_ref_rodrigues(const double *n, double t, epr_mat3 *R);
/* max |a_i - b_i| */
double tu_mat3_maxdiff(const epr_mat3 *a, const epr_mat3 *b);
#endif
