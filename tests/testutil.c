#include "testutil.h"
#include <math.h>

void tu_seed(tu_rng *r, uint64_t seed) { r->s = seed * 0x9E3779B97F4A7C15ull + 1; }

uint64_t tu_next(tu_rng *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

double tu_uniform(tu_rng *r, double lo, double hi)
{
    return lo + (hi - lo) * ((double)(tu_next(r) >> 11) * (1.0 / 9007199254740992.0));
}

double tu_gauss(tu_rng *r)
{
    double u1 = tu_uniform(r, 1e-300, 1.0), u2 = tu_uniform(r, 0.0, 1.0);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

void tu_unit_vector(tu_rng *r, epr_vec3 *v)
{
    double n;
    do {
        v->v[0] = tu_gauss(r); v->v[1] = tu_gauss(r); v->v[2] = tu_gauss(r);
        n = sqrt(v->v[0] * v->v[0] + v->v[1] * v->v[1] + v->v[2] * v->v[2]);
    } while (n < 1e-6);
    v->v[0] /= n; v->v[1] /= n; v->v[2] /= n;
}

void tu_random_rotation(tu_rng *r, double max_angle, epr_mat3 *R)
{
    /* Written out here (not via epr_rotation_rodrigues) so tests of the rotation
     * module do not depend on the code under test. */
    epr_vec3 n;
    double t, c, s, C;
    tu_unit_vector(r, &n);
    t = tu_uniform(r, -max_angle, max_angle);
    c = cos(t); s = sin(t); C = 1.0 - c;
    double x = n.v[0], y = n.v[1], z = n.v[2];
    R->m[0] = c + x * x * C;     R->m[1] = x * y * C - z * s; R->m[2] = x * z * C + y * s;
    R->m[3] = y * x * C + z * s; R->m[4] = c + y * y * C;     R->m[5] = y * z * C - x * s;
    R->m[6] = z * x * C - y * s; R->m[7] = z * y * C + x * s; R->m[8] = c + z * z * C;
}

void tu_random_K(tu_rng *r, double f_lo, double f_hi, double w, double h, epr_mat3 *K)
{
    double f = tu_uniform(r, f_lo, f_hi);
    K->m[0] = f;   K->m[1] = 0.0; K->m[2] = (w - 1) * 0.5 + tu_uniform(r, -0.05, 0.05) * w;
    K->m[3] = 0.0; K->m[4] = f;   K->m[5] = (h - 1) * 0.5 + tu_uniform(r, -0.05, 0.05) * h;
    K->m[6] = 0.0; K->m[7] = 0.0; K->m[8] = 1.0;
}

double tu_mat3_maxdiff(const epr_mat3 *a, const epr_mat3 *b)
{
    double d = 0.0;
    int i;
    for (i = 0; i < 9; i++) {
        double e = fabs(a->m[i] - b->m[i]);
        if (e > d) d = e;
    }
    return d;
}

void tu_random_K_any(tu_rng *r, epr_mat3 *K)
{
    double w = tu_uniform(r, 320, 4000), h = tu_uniform(r, 240, 3000);
    tu_random_K(r, 0.3 * w, 3.0 * w, w, h, K);
}

double tu_dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void tu_cross3(const double *a, const double *b, double *o)
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

double tu_norm3(const double *a) { return sqrt(tu_dot3(a, a)); }

void tu_ref_rodrigues(const double *n, double t, epr_mat3 *R)
{
    double c = cos(t), s = sin(t), C = 1.0 - c, x = n[0], y = n[1], z = n[2];
    R->m[0] = c + x * x * C;     R->m[1] = x * y * C - z * s; R->m[2] = x * z * C + y * s;
    R->m[3] = y * x * C + z * s; R->m[4] = c + y * y * C;     R->m[5] = y * z * C - x * s;
    R->m[6] = z * x * C - y * s; R->m[7] = z * y * C + x * s; R->m[8] = c + z * z * C;
}
