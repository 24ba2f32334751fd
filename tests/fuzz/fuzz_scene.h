/* epirect fuzz targets — a synthetic two-camera scene from fuzzer bytes:
 * cameras x_cam = R_i (X - C_i) with K_i = [f 0 cx; 0 f cy; 0 0 1],
 * camera 0 at the origin looking down +z, camera 1 turned and moved; points
 * in front of both; optional noise, outliers and a planar scene. */
#ifndef EPIRECT_FUZZ_SCENE_H
#define EPIRECT_FUZZ_SCENE_H

#include "fuzz_util.h"
#include "epirect/fundamental.h"
#include "epirect/rotation.h"

#define SCENE_MAX 128

typedef struct scene {
    int w, h;
    epr_mat3 K[2], R[2];
    epr_vec3 C[2];
    size_t n;
    int planar, exact;       /* exact: no noise, no outliers */
    epr_match m[SCENE_MAX];
} scene;

/* Projects X through camera i; 0 if X is not in front of it. */
static inline int scene_project(const scene *s, int i, const double X[3], double *u, double *v)
{
    const double *R = s->R[i].m, *K = s->K[i].m, *C = s->C[i].v;
    double d[3] = {X[0] - C[0], X[1] - C[1], X[2] - C[2]}, c[3];
    int r;
    for (r = 0; r < 3; r++) c[r] = R[3 * r] * d[0] + R[3 * r + 1] * d[1] + R[3 * r + 2] * d[2];
    if (!(c[2] > 1e-3)) return 0;
    *u = K[0] * c[0] / c[2] + K[1] * c[1] / c[2] + K[2];
    *v = K[4] * c[1] / c[2] + K[5];
    return 1;
}

static inline void scene_make(fuzz_bytes *b, scene *s)
{
    epr_vec3 axis;
    double f, noise, outliers, plane[3];
    uint32_t seed;
    size_t want, tries;
    int i;
    s->w = fb_int(b, 16, 1600);
    s->h = fb_int(b, 16, 1200);
    for (i = 0; i < 2; i++) {
        double cx, cy;
        f = fb_unit(b, 0.3, 3.0) * (s->w > s->h ? s->w : s->h);
        /* One read per statement: argument order is the compiler's. */
        cx = (s->w - 1) / 2.0 + fb_unit(b, -0.1, 0.1) * s->w;
        cy = (s->h - 1) / 2.0 + fb_unit(b, -0.1, 0.1) * s->h;
        epr_rotation_intrinsics(f, cx, cy, &s->K[i]);
    }
    epr_mat3_identity(&s->R[0]);
    axis.v[0] = fb_unit(b, -1, 1); axis.v[1] = fb_unit(b, -1, 1); axis.v[2] = fb_unit(b, -1, 1) + 1e-3;
    if (epr_rotation_rodrigues(&axis, fb_unit(b, -0.8, 0.8), &s->R[1]) != EPR_OK)
        epr_mat3_identity(&s->R[1]);
    s->C[0].v[0] = s->C[0].v[1] = s->C[0].v[2] = 0.0;
    s->C[1].v[0] = fb_unit(b, -1, 1); s->C[1].v[1] = fb_unit(b, -0.3, 0.3);
    s->C[1].v[2] = fb_unit(b, -0.5, 0.5);
    if (fabs(s->C[1].v[0]) + fabs(s->C[1].v[1]) + fabs(s->C[1].v[2]) < 0.1) s->C[1].v[0] = 0.5;
    s->planar = fb_u8(b) > 220;
    noise = fb_u8(b) < 128 ? 0.0 : fb_unit(b, 0.0, 2.0);
    outliers = fb_u8(b) < 128 ? 0.0 : fb_unit(b, 0.0, 0.6);
    s->exact = noise == 0.0 && outliers == 0.0;
    plane[0] = fb_unit(b, -0.5, 0.5); plane[1] = fb_unit(b, -0.5, 0.5); plane[2] = fb_unit(b, 3, 10);
    want = (size_t)fb_int(b, 8, SCENE_MAX);
    seed = fb_u32(b);
    s->n = 0;
    for (tries = 0; s->n < want && tries < 20 * SCENE_MAX; tries++) {
        double X[3], z, u0, v0, u1, v1;
        double px = fuzz_rng_unit(&seed) * (s->w - 1), py = fuzz_rng_unit(&seed) * (s->h - 1);
        double rx = (px - s->K[0].m[2]) / s->K[0].m[0], ry = (py - s->K[0].m[5]) / s->K[0].m[4];
        z = s->planar ? plane[2] / (1.0 - plane[0] * rx - plane[1] * ry) : 2.0 + 18.0 * fuzz_rng_unit(&seed);
        if (!(z > 0.5 && z < 100.0)) continue;
        X[0] = rx * z; X[1] = ry * z; X[2] = z;
        if (!scene_project(s, 0, X, &u0, &v0) || !scene_project(s, 1, X, &u1, &v1)) continue;
        if (u1 < 0 || v1 < 0 || u1 > s->w - 1 || v1 > s->h - 1) continue;
        if (fuzz_rng_unit(&seed) < outliers) {
            u1 = fuzz_rng_unit(&seed) * (s->w - 1);
            v1 = fuzz_rng_unit(&seed) * (s->h - 1);
        }
        s->m[s->n].x0 = u0 + noise * (fuzz_rng_unit(&seed) - 0.5);
        s->m[s->n].y0 = v0 + noise * (fuzz_rng_unit(&seed) - 0.5);
        s->m[s->n].x1 = u1 + noise * (fuzz_rng_unit(&seed) - 0.5);
        s->m[s->n].y1 = v1 + noise * (fuzz_rng_unit(&seed) - 0.5);
        s->n++;
    }
}

/* Overwrite a few coordinates with fuzzer-chosen values (NaN, huge, ...). */
static inline void scene_mutate(fuzz_bytes *b, scene *s)
{
    int k, count = fb_int(b, 1, 8);
    for (k = 0; k < count && s->n > 0; k++) {
        size_t i = (size_t)fb_int(b, 0, (int)s->n - 1);
        double *c = &s->m[i].x0;
        double v = fb_double(b, -2.0 * s->w, 2.0 * s->w);   /* value, then index */
        c[fb_u8(b) & 3] = v;
    }
    s->exact = 0;
}

/* Raw matches straight from the bytes. */
static inline void scene_raw(fuzz_bytes *b, scene *s)
{
    size_t i;
    s->w = fb_int(b, 0, 3000);
    s->h = fb_int(b, 0, 3000);
    s->n = (size_t)fb_int(b, 0, 64);
    for (i = 0; i < s->n; i++) {
        s->m[i].x0 = fb_double(b, -100, 1100); s->m[i].y0 = fb_double(b, -100, 1100);
        s->m[i].x1 = fb_double(b, -100, 1100); s->m[i].y1 = fb_double(b, -100, 1100);
    }
    s->exact = 0;
    s->planar = 0;
}

#endif
