/* epirect synth: render a textured 3-D scene from two cameras with known
 * K, R, t (ray cast per pixel in double, 2x2 supersampled) and write the
 * pair, noisy matches with outliers, and the ground truth.
 *
 * Conventions: x_cam = R (X - C), t = -R C, pixels x right / y down with
 * the centre of the top-left pixel at (0, 0), camera y axis pointing down,
 * z forward. Camera 0 sits at the world origin. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "png_io.h"
#include "epirect/lens.h"

static const char k_cmd[] = "synth";

static const char k_help[] =
    "usage: epirect synth -o DIR [--seed N] [--rotation DEG] [--baseline B]\n"
    "                     [--noise PX] [--outliers FRAC] [--size WxH]\n"
    "                     [--count N] [--focal PX] [--direction X,Y,Z]\n"
    "                     [--distortion K1,K2,P1,P2,K3 | --fisheye K1,K2,K3,K4]\n"
    "                     [--target scene|chessboard [--board CxR]]\n\n"
    "Render a textured 3-D scene (floor, back wall, side wall and boxes with\n"
    "multi-scale procedural texture and sharp edges) from two cameras and write\n"
    "  DIR/left.png, DIR/right.png   the views (8-bit RGB)\n"
    "  DIR/matches.txt               \"x0 y0 x1 y1\" per line, noisy, with outliers\n"
    "  DIR/truth.json                K, R, t, C of both cameras, F (x1^T F x0 = 0),\n"
    "                                the calibrated rectifying homographies H0, H1,\n"
    "                                outlier indices and the noise-free matches\n"
    "                                (with a lens: its model and coefficients)\n"
    "  DIR/calib.yml                 with a lens only: the rig as OpenCV's\n"
    "                                stereo_calib writes it (M1 D1 M2 D2 R T)\n"
    "  DIR/corners.txt               with --target chessboard only: the board's\n"
    "                                inner corners seen in both views, row by row,\n"
    "                                noise-free \"x0 y0 x1 y1\" (truth.json \"board\":\n"
    "                                size, square, pose, each corner's index)\n\n"
    "  -o DIR            output directory (created if missing)\n"
    "  --seed N          random seed (default 1): same seed, same files\n"
    "  --rotation DEG    angle of the rotation between the cameras (default 4)\n"
    "  --baseline B      distance between the optical centres, scene units;\n"
    "                    the scene spans about 3..14 units in depth (default 0.5)\n"
    "  --direction X,Y,Z baseline direction in camera-0 axes (default: mostly\n"
    "                    +x with a small random y, z part); 0,0,1 = forward motion\n"
    "  --noise PX        std. dev. of the Gaussian noise on match coordinates (0.5)\n"
    "  --outliers FRAC   fraction of matches replaced by random pairs (0.1)\n"
    "  --count N         number of matches (default 400)\n"
    "  --size WxH        image size (default 640x480)\n"
    "  --focal PX        focal length in pixels (default 0.9 * max(W, H))\n"
    "  --distortion K1,K2,P1,P2,K3  both cameras render through a Brown-Conrady\n"
    "                    lens (OpenCV order); matches are distorted pixels\n"
    "  --fisheye K1,K2,K3,K4  the same through an equidistant fisheye (cv::fisheye)\n"
    "                    A lens that folds back inside the image is refused.\n"
    "  --target chessboard  put a calibration board (black and white squares,\n"
    "                    a white margin) in front of the scene, about 2.5 units\n"
    "                    from camera 0, tilted at random by the seed\n"
    "  --board CxR       its inner corners (default 9x6; 2..40 each)\n\n"
    "example:\n  epirect synth -o demo --seed 7 --rotation 10 --noise 0.3\n\n"
    "Too few matches visible in both views is a failed computation (try a\n"
    "smaller --rotation or --baseline).\n";

/* ------------------------------------------------------------ random numbers */

typedef struct rng { uint64_t s; } rng;

static uint64_t rng_next(rng *r)
{
    /* splitmix64: tiny, seedable, good enough for scene layout and noise. */
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double rng_uniform(rng *r) { return (double)(rng_next(r) >> 11) * (1.0 / 9007199254740992.0); }
static double rng_range(rng *r, double a, double b) { return a + (b - a) * rng_uniform(r); }

static double rng_gauss(rng *r)
{
    double u = rng_uniform(r), v = rng_uniform(r);
    if (u < 1e-300)
        u = 1e-300;
    return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

/* ------------------------------------------------------------ small vectors */

typedef struct v3 { double x, y, z; } v3;

static v3 v3_make(double x, double y, double z) { v3 r; r.x = x; r.y = y; r.z = z; return r; }
static v3 v3_add(v3 a, v3 b) { return v3_make(a.x + b.x, a.y + b.y, a.z + b.z); }
static v3 v3_sub(v3 a, v3 b) { return v3_make(a.x - b.x, a.y - b.y, a.z - b.z); }
static v3 v3_mul(v3 a, double s) { return v3_make(a.x * s, a.y * s, a.z * s); }
static double v3_dot(v3 a, v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static v3 v3_unit(v3 a) { double n = sqrt(v3_dot(a, a)); return v3_mul(a, 1.0 / n); }

static v3 mat_apply(const epr_mat3 *m, v3 a)
{
    const double *q = m->m;
    return v3_make(q[0] * a.x + q[1] * a.y + q[2] * a.z, q[3] * a.x + q[4] * a.y + q[5] * a.z,
                   q[6] * a.x + q[7] * a.y + q[8] * a.z);
}

static v3 mat_apply_t(const epr_mat3 *m, v3 a)
{
    const double *q = m->m;
    return v3_make(q[0] * a.x + q[3] * a.y + q[6] * a.z, q[1] * a.x + q[4] * a.y + q[7] * a.z,
                   q[2] * a.x + q[5] * a.y + q[8] * a.z);
}

/* ------------------------------------------------------------------ texture */

static uint32_t hash3(int32_t x, int32_t y, int32_t z, uint32_t seed)
{
    uint32_t h = seed ^ 0x9E3779B9u;
    h ^= (uint32_t)x * 0x85EBCA6Bu;
    h = (h << 13) | (h >> 19);
    h ^= (uint32_t)y * 0xC2B2AE35u;
    h = (h << 13) | (h >> 19);
    h ^= (uint32_t)z * 0x27D4EB2Fu;
    h ^= h >> 16;
    h *= 0x7FEB352Du;
    h ^= h >> 15;
    h *= 0x846CA68Bu;
    h ^= h >> 16;
    return h;
}

static double lattice(int32_t x, int32_t y, int32_t z, uint32_t seed)
{
    return (double)(hash3(x, y, z, seed) >> 8) * (1.0 / 16777216.0);
}

static double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

/* Trilinear value noise in [0, 1) with smoothstep weights. */
static double value_noise(v3 p, uint32_t seed)
{
    double fx = floor(p.x), fy = floor(p.y), fz = floor(p.z);
    int32_t ix = (int32_t)fx, iy = (int32_t)fy, iz = (int32_t)fz;
    double tx = smooth(p.x - fx), ty = smooth(p.y - fy), tz = smooth(p.z - fz);
    double c[2][2];
    int a, b;
    for (a = 0; a < 2; a++)
        for (b = 0; b < 2; b++) {
            double v0 = lattice(ix, iy + a, iz + b, seed), v1 = lattice(ix + 1, iy + a, iz + b, seed);
            c[a][b] = v0 + tx * (v1 - v0);
        }
    {
        double y0 = c[0][0] + ty * (c[1][0] - c[0][0]);
        double y1 = c[0][1] + ty * (c[1][1] - c[0][1]);
        return y0 + tz * (y1 - y0);
    }
}

/* Octaves from 2 units down to ~4 mm: detail at every scale the cameras
 * resolve, with amplitudes falling slowly so fine detail stays visible. */
static double fractal(v3 p, uint32_t seed)
{
    double sum = 0, amp = 1, norm = 0, freq = 0.5;
    int k;
    for (k = 0; k < 9; k++) {
        sum += amp * value_noise(v3_mul(p, freq), seed + 1013u * (uint32_t)k);
        norm += amp;
        amp *= 0.7;
        freq *= 2.03;   /* not exactly 2: octave lattices do not line up */
    }
    return sum / norm;
}

/* ------------------------------------------------------------------- scene */

enum { OBJ_PLANE, OBJ_BOX, OBJ_BOARD };

typedef struct object {
    int kind;
    v3 n; double d;          /* plane: n.X = d, n facing the cameras */
    v3 centre, half;         /* box: centre, half extents in its own axes */
    double yaw;              /* box: turn about the vertical axis */
    double cy, sy;
    v3 u, v;                 /* board: in-plane axes (unit), centre = centre */
    int sq_x, sq_y;          /* board: squares across and down (inner corners + 1) */
    double square;           /* board: side of a square */
    v3 colour;               /* base colour, 0..1 */
    double checker;          /* period of sharp-edged pattern (0: none) */
    uint32_t seed;
} object;

#define MAX_OBJECTS 12

typedef struct scene {
    object obj[MAX_OBJECTS];
    int n;
    v3 light;                /* unit direction towards the light */
} scene;

static void scene_build(scene *s, rng *r)
{
    int i, nbox = 4 + (int)(rng_uniform(r) * 3.0);
    object *o;
    memset(s, 0, sizeof *s);
    s->light = v3_unit(v3_make(-0.4, -1.0, -0.6));
    /* floor y = 1.6 (y points down), back wall z = 14, left wall x = -7 */
    o = &s->obj[s->n++];
    o->kind = OBJ_PLANE; o->n = v3_make(0, -1, 0); o->d = -1.6;
    o->colour = v3_make(0.75, 0.65, 0.5); o->checker = 1.0; o->seed = 11;
    o = &s->obj[s->n++];
    o->kind = OBJ_PLANE; o->n = v3_make(0, 0, -1); o->d = -14.0;
    o->colour = v3_make(0.55, 0.7, 0.85); o->checker = 0; o->seed = 23;
    o = &s->obj[s->n++];
    o->kind = OBJ_PLANE; o->n = v3_make(1, 0, 0); o->d = -7.0;
    o->colour = v3_make(0.8, 0.55, 0.55); o->checker = 2.0; o->seed = 37;
    for (i = 0; i < nbox && s->n < MAX_OBJECTS; i++) {
        double hx = rng_range(r, 0.3, 0.9), hy = rng_range(r, 0.3, 1.0), hz = rng_range(r, 0.3, 0.9);
        o = &s->obj[s->n++];
        o->kind = OBJ_BOX;
        o->half = v3_make(hx, hy, hz);
        o->centre = v3_make(rng_range(r, -3.0, 3.0), 1.6 - hy - (i % 2 ? 0 : rng_range(r, 0, 0.8)),
                            rng_range(r, 3.5, 10.0));
        o->yaw = rng_range(r, -0.8, 0.8);
        o->cy = cos(o->yaw);
        o->sy = sin(o->yaw);
        o->colour = v3_make(rng_range(r, 0.3, 1.0), rng_range(r, 0.3, 1.0), rng_range(r, 0.3, 1.0));
        o->checker = (i % 2) ? rng_range(r, 0.15, 0.4) : 0;
        o->seed = 100u + 17u * (uint32_t)i;
    }
}

/* Box axes: rotation about y by yaw. */
static v3 box_to_local(const object *o, v3 p)
{
    return v3_make(o->cy * p.x - o->sy * p.z, p.y, o->sy * p.x + o->cy * p.z);
}

static v3 box_to_world(const object *o, v3 p)
{
    return v3_make(o->cy * p.x + o->sy * p.z, p.y, -o->sy * p.x + o->cy * p.z);
}

/* Half extents of a board: its squares plus a margin of one square. */
static double board_half(const object *o, int axis)
{
    return 0.5 * (double)((axis ? o->sq_y : o->sq_x) + 2) * o->square;
}

/* Ray org + t dir against a plane of normal n, where num = n.(p0 - org) for
 * a point p0 of the plane: 1 with t if the ray meets it at t > 1e-9. */
static int plane_hit(double num, v3 n, v3 dir, double *t)
{
    double den = v3_dot(n, dir);
    if (fabs(den) < 1e-15)
        return 0;
    *t = num / den;
    return *t > 1e-9;
}

/* Ray org + t dir against the board's rectangle. */
static int board_hit(const object *o, v3 org, v3 dir, double *t)
{
    v3 q;
    if (!plane_hit(v3_dot(o->n, v3_sub(o->centre, org)), o->n, dir, t))
        return 0;
    q = v3_sub(v3_add(org, v3_mul(dir, *t)), o->centre);
    return fabs(v3_dot(q, o->u)) <= board_half(o, 0) && fabs(v3_dot(q, o->v)) <= board_half(o, 1);
}

/* Board albedo at p: squares alternate black/white, the square at the
 * top-left corner black; the margin white. */
static double board_albedo(const object *o, v3 p)
{
    v3 q = v3_sub(p, o->centre);
    double a = v3_dot(q, o->u) + 0.5 * o->sq_x * o->square, b = v3_dot(q, o->v) + 0.5 * o->sq_y * o->square;
    long i = (long)floor(a / o->square), j = (long)floor(b / o->square);
    if (i < 0 || j < 0 || i >= o->sq_x || j >= o->sq_y)
        return 0.85;
    return ((i + j) & 1) ? 0.85 : 0.04;
}

/* Nearest hit along origin + t dir, t > 1e-9; returns -1 if none. */
static int scene_hit(const scene *s, v3 org, v3 dir, double *t_out, v3 *normal)
{
    int i, best = -1;
    double tbest = INFINITY;
    v3 nbest = v3_make(0, 0, 0);
    for (i = 0; i < s->n; i++) {
        const object *o = &s->obj[i];
        if (o->kind == OBJ_PLANE) {
            double t;
            if (plane_hit(o->d - v3_dot(o->n, org), o->n, dir, &t) && t < tbest) {
                tbest = t;
                best = i;
                nbest = o->n;
            }
        } else if (o->kind == OBJ_BOARD) {
            double t;
            if (board_hit(o, org, dir, &t) && t < tbest) {
                tbest = t;
                best = i;
                nbest = v3_dot(o->n, dir) < 0 ? o->n : v3_mul(o->n, -1.0);
            }
        } else {
            v3 lo = box_to_local(o, v3_sub(org, o->centre)), ld = box_to_local(o, dir);
            double tmin = -INFINITY, tmax = INFINITY;
            double lov[3] = {lo.x, lo.y, lo.z}, ldv[3] = {ld.x, ld.y, ld.z};
            double hv[3] = {o->half.x, o->half.y, o->half.z};
            int axis = -1, k;
            double sign = 0;
            for (k = 0; k < 3; k++) {
                if (fabs(ldv[k]) < 1e-15) {
                    if (fabs(lov[k]) > hv[k])
                        break;
                    continue;
                }
                {
                    double t1 = (-hv[k] - lov[k]) / ldv[k], t2 = (hv[k] - lov[k]) / ldv[k];
                    double sg = -1;
                    if (t1 > t2) {
                        double tt = t1;
                        t1 = t2;
                        t2 = tt;
                        sg = 1;
                    }
                    if (t1 > tmin) {
                        tmin = t1;
                        axis = k;
                        sign = sg;
                    }
                    if (t2 < tmax)
                        tmax = t2;
                }
            }
            if (k < 3 || axis < 0 || tmin > tmax || tmin <= 1e-9 || tmin >= tbest)
                continue;
            tbest = tmin;
            best = i;
            {
                v3 ln = v3_make(axis == 0 ? sign : 0, axis == 1 ? sign : 0, axis == 2 ? sign : 0);
                nbest = box_to_world(o, ln);
            }
        }
    }
    if (best >= 0) {
        *t_out = tbest;
        if (normal)
            *normal = nbest;
    }
    return best;
}

/* Lambertian colour of a surface point: identical from any viewpoint. */
static v3 shade(const scene *s, int idx, v3 p, v3 n)
{
    const object *o = &s->obj[idx];
    v3 q = o->kind == OBJ_BOX ? box_to_local(o, v3_sub(p, o->centre)) : p;
    double tex, lum, diffuse;
    if (o->kind == OBJ_BOARD) {   /* matte print: flat, lit from the front */
        lum = (0.7 + 0.3 * fabs(v3_dot(n, s->light))) * board_albedo(o, p);
        return v3_make(lum, lum, lum);
    }
    /* Octave averaging narrows the spread: stretch it back. */
    tex = 0.5 + 2.4 * (fractal(q, o->seed) - 0.5);
    tex = tex < 0 ? 0 : tex > 1 ? 1 : tex;
    if (o->checker > 0) {
        long cx = (long)floor(q.x / o->checker), cy = (long)floor(q.y / o->checker),
             cz = (long)floor(q.z / o->checker);
        if ((cx + cy + cz) & 1)
            tex = 0.35 * tex;
    }
    diffuse = v3_dot(n, s->light);
    if (diffuse < 0)
        diffuse = 0;
    lum = (0.35 + 0.65 * diffuse) * (0.15 + 1.1 * tex);
    return v3_make(o->colour.x * lum, o->colour.y * lum, o->colour.z * lum);
}

typedef struct camera {
    epr_mat3 K, Kinv, R;
    v3 C;
    epr_lens lens;           /* EPR_LENS_NONE: a pinhole */
} camera;

/* World direction of the (distorted) pixel (x, y); 0 where the lens has
 * no ray (outside its valid field). */
static int pixel_ray(const camera *c, double x, double y, v3 *d)
{
    v3 dc;
    if (c->lens.model != EPR_LENS_NONE) {
        epr_vec3 r;
        if (epr_lens_ray(&c->lens, &c->K, x, y, &r) != EPR_OK)
            return 0;
        dc = v3_make(r.v[0], r.v[1], r.v[2]);
    } else {
        dc = mat_apply(&c->Kinv, v3_make(x, y, 1.0));
    }
    *d = v3_unit(mat_apply_t(&c->R, dc));
    return 1;
}

/* Pixel of world point X, or 0 if behind the camera (or outside the
 * lens's valid field). */
static int project(const camera *c, v3 X, double *u, double *v)
{
    v3 q = mat_apply(&c->R, v3_sub(X, c->C)), p;
    if (c->lens.model != EPR_LENS_NONE) {
        epr_vec3 r;
        r.v[0] = q.x; r.v[1] = q.y; r.v[2] = q.z;
        return q.z > 1e-12 && epr_lens_project(&c->lens, &c->K, &r, u, v) == EPR_OK;
    }
    p = mat_apply(&c->K, q);
    if (p.z <= 1e-12)
        return 0;
    *u = p.x / p.z;
    *v = p.y / p.z;
    return 1;
}

static unsigned char to_byte(double v)
{
    /* Simple gamma so dark texture keeps contrast; clamp to 0..255. */
    double g = v <= 0 ? 0 : pow(v, 1.0 / 2.2);
    long q = (long)floor(g * 255.0 + 0.5);
    return (unsigned char)(q < 0 ? 0 : q > 255 ? 255 : q);
}

static void render(const scene *s, const camera *c, cli_image *img)
{
    static const double off[2] = {-0.25, 0.25};
    int x, y, a, b;
    for (y = 0; y < img->h; y++) {
        unsigned char *row = img->data + (size_t)y * img->stride;
        for (x = 0; x < img->w; x++) {
            v3 acc = v3_make(0, 0, 0);
            for (a = 0; a < 2; a++)
                for (b = 0; b < 2; b++) {
                    v3 d, n;
                    double t;
                    int idx = pixel_ray(c, x + off[b], y + off[a], &d) ? scene_hit(s, c->C, d, &t, &n) : -1;
                    if (idx >= 0)
                        acc = v3_add(acc, shade(s, idx, v3_add(c->C, v3_mul(d, t)), n));
                }
            row[3 * x + 0] = to_byte(acc.x * 0.25);
            row[3 * x + 1] = to_byte(acc.y * 0.25);
            row[3 * x + 2] = to_byte(acc.z * 0.25);
        }
    }
}

/* ------------------------------------------------------------------ output */

static int write_matches(const char *path, const epr_match *m, size_t n, const char *what, long seed,
                         char *err, size_t errlen)
{
    cli_atomic a;
    size_t i;
    if (cli_atomic_open(&a, path, err, errlen) != 0)
        return -1;
    fprintf(a.f, "# epirect synth --seed %ld%s: x0 y0 x1 y1 (left pixel, right pixel)\n", seed, what);
    for (i = 0; i < n; i++)
        fprintf(a.f, "%.4f %.4f %.4f %.4f\n", m[i].x0, m[i].y0, m[i].x1, m[i].y1);
    return cli_atomic_commit(&a, err, errlen);
}

typedef struct synth_opts {
    const char *out;
    long seed, count;
    double rotation_deg, baseline, noise, outliers, focal;
    int w, h, have_dir;
    double dir[3];
    double dist[5], fish[4];
    int dist_at, fish_at;
    int target;                  /* 0 scene, 1 chessboard */
    int board[2];                /* inner corners across, down */
} synth_opts;

#define MAX_BOARD 40             /* inner corners per side */

/* Everything the files are made of. */
typedef struct synth_world {
    rng r;
    scene sc;
    camera cam[2];
    epr_mat3 F, H0, H1, Rrect;
    epr_status rect_status;
    size_t n;
    epr_match *m, *truem;        /* noisy (with outliers), noise-free */
    unsigned char *is_out;       /* 1: match m[k] was replaced by a random pair */
    cli_image img[2];
    int board;                   /* index of the board object, -1: none */
    size_t ncorners;             /* board corners seen in both views: */
    epr_match corner[MAX_BOARD * MAX_BOARD];     /* their pixels */
    int corner_ij[MAX_BOARD * MAX_BOARD][2];     /* their indices (across, down) */
} synth_world;

typedef struct truth_doc { const synth_opts *o; const synth_world *w; } truth_doc;

static void json_cameras(cli_json *j, const camera cam[2])
{
    int i;
    cli_json_key(j, "cameras");
    cli_json_begin_array(j);
    for (i = 0; i < 2; i++) {
        v3 t = v3_sub(v3_make(0, 0, 0), mat_apply(&cam[i].R, cam[i].C));  /* no -0 */
        double tv[3] = {t.x, t.y, t.z}, cv[3] = {cam[i].C.x, cam[i].C.y, cam[i].C.z};
        cli_json_begin_object(j);
        cli_json_key(j, "K"); cli_json_numbers(j, cam[i].K.m, 9);
        cli_json_key(j, "R"); cli_json_numbers(j, cam[i].R.m, 9);
        cli_json_key(j, "t"); cli_json_numbers(j, tv, 3);
        cli_json_key(j, "C"); cli_json_numbers(j, cv, 3);
        cli_json_end_object(j);
    }
    cli_json_end_array(j);
}

/* The outlier indices and the noise-free positions of every match
 * (outliers: their true scene correspondence before being replaced), for
 * scoring. */
static void json_match_truth(cli_json *j, const synth_world *w)
{
    size_t k;
    cli_json_key(j, "matches"); cli_json_int(j, (long long)w->n);
    cli_json_key(j, "outliers");
    cli_json_begin_array(j);
    for (k = 0; k < w->n; k++)
        if (w->is_out[k])
            cli_json_int(j, (long long)k);
    cli_json_end_array(j);
    cli_json_key(j, "true_matches");
    cli_json_begin_array(j);
    for (k = 0; k < w->n; k++) {
        double q[4] = {w->truem[k].x0, w->truem[k].y0, w->truem[k].x1, w->truem[k].y1};
        cli_json_numbers(j, q, 4);
    }
    cli_json_end_array(j);
}

/* The board: size, square, pose (world), and each corner seen in both
 * views as [i, j, x0, y0, x1, y1] (i across, j down, from 0). */
static void json_board(cli_json *j, const synth_world *w)
{
    const object *o = &w->sc.obj[w->board];
    double c[3] = {o->centre.x, o->centre.y, o->centre.z}, u[3] = {o->u.x, o->u.y, o->u.z},
           v[3] = {o->v.x, o->v.y, o->v.z};
    size_t k;
    cli_json_key(j, "board");
    cli_json_begin_object(j);
    cli_json_key(j, "inner_corners");
    cli_json_begin_array(j);
    cli_json_int(j, o->sq_x - 1);
    cli_json_int(j, o->sq_y - 1);
    cli_json_end_array(j);
    cli_json_key(j, "square"); cli_json_number(j, o->square);
    cli_json_key(j, "centre"); cli_json_numbers(j, c, 3);
    cli_json_key(j, "u"); cli_json_numbers(j, u, 3);
    cli_json_key(j, "v"); cli_json_numbers(j, v, 3);
    cli_json_key(j, "corners");
    cli_json_begin_array(j);
    for (k = 0; k < w->ncorners; k++) {
        const epr_match *m = &w->corner[k];
        double q[6] = {w->corner_ij[k][0], w->corner_ij[k][1], m->x0, m->y0, m->x1, m->y1};
        cli_json_numbers(j, q, 6);
    }
    cli_json_end_array(j);
    cli_json_end_object(j);
}

static void write_truth(cli_json *j, const void *ctx)
{
    const synth_opts *o = ((const truth_doc *)ctx)->o;
    const synth_world *w = ((const truth_doc *)ctx)->w;
    cli_json_begin_object(j);
    cli_json_key(j, "generator"); cli_json_string(j, "epirect synth " EPIRECT_VERSION_STRING);
    cli_json_key(j, "seed"); cli_json_int(j, o->seed);
    cli_json_key(j, "width"); cli_json_int(j, o->w);
    cli_json_key(j, "height"); cli_json_int(j, o->h);
    cli_json_key(j, "rotation_deg"); cli_json_number(j, o->rotation_deg);
    cli_json_key(j, "baseline"); cli_json_number(j, o->baseline);
    cli_json_key(j, "noise_px"); cli_json_number(j, o->noise);
    cli_json_key(j, "outlier_fraction"); cli_json_number(j, o->outliers);
    cli_json_key(j, "conventions");
    cli_json_string(j, "x_cam = R (X - C), t = -R C, x1^T F x0 = 0 (x0 left), "
                       "H maps original pixels to rectified pixels, row-major matrices");
    cli_json_key(j, "K"); cli_json_numbers(j, w->cam[0].K.m, 9);
    json_cameras(j, w->cam);
    cli_json_key(j, "F"); cli_json_numbers(j, w->F.m, 9);
    cli_json_key(j, "rectify_status"); cli_json_string(j, cli_status_name(w->rect_status));
    if (w->rect_status >= 0) {
        cli_json_key(j, "H0"); cli_json_numbers(j, w->H0.m, 9);
        cli_json_key(j, "H1"); cli_json_numbers(j, w->H1.m, 9);
        cli_json_key(j, "R_rect"); cli_json_numbers(j, w->Rrect.m, 9);
    } else {
        cli_json_key(j, "H0"); cli_json_null(j);
        cli_json_key(j, "H1"); cli_json_null(j);
    }
    if (w->cam[0].lens.model != EPR_LENS_NONE) {
        const epr_lens *L = &w->cam[0].lens;
        cli_json_key(j, "lens");
        cli_json_begin_object(j);
        cli_json_key(j, "model");
        cli_json_string(j, L->model == EPR_LENS_FISHEYE ? "fisheye" : "plumb_bob");
        cli_json_key(j, "D");
        if (L->model == EPR_LENS_FISHEYE) cli_json_numbers(j, L->k, 4);
        else { double d[5] = {L->k[0], L->k[1], L->k[2], L->k[3], L->k[4]}; cli_json_numbers(j, d, 5); }
        cli_json_end_object(j);
    }
    if (w->board >= 0) json_board(j, w);
    json_match_truth(j, w);
    cli_json_end_object(j);
}

/* One !!opencv-matrix entry, %.17g so the file holds the exact values. */
static void yml_matrix(FILE *f, const char *key, const double *v, int rows, int cols)
{
    int i;
    fprintf(f, "%s: !!opencv-matrix\n   rows: %d\n   cols: %d\n   dt: d\n   data: [", key, rows, cols);
    for (i = 0; i < rows * cols; i++) fprintf(f, "%s %.17g", i ? "," : "", v[i]);
    fprintf(f, " ]\n");
}

/* The rig as OpenCV's stereo_calib writes it: X1 = R X0 + T with
 * R = R1 R0^T, T = -R1 (C1 - C0) (camera i: x = Ri (X - Ci)). */
static int write_calib(const char *path, const synth_world *w, char *err, size_t errlen)
{
    const camera *c = w->cam;
    const epr_lens *L = &c[0].lens;
    epr_mat3 R0t, R;
    v3 t = mat_apply(&c[1].R, v3_sub(c[1].C, c[0].C));
    double T[3] = {-t.x, -t.y, -t.z}, d[5] = {L->k[0], L->k[1], L->k[2], L->k[3], L->k[4]};
    int nd = L->model == EPR_LENS_FISHEYE ? 4 : 5, i;
    cli_atomic a;
    epr_mat3_transpose(&c[0].R, &R0t);
    epr_mat3_mul(&c[1].R, &R0t, &R);
    if (cli_atomic_open(&a, path, err, errlen) != 0)
        return -1;
    fprintf(a.f, "%%YAML:1.0\n---\n");
    if (L->model == EPR_LENS_FISHEYE) fprintf(a.f, "distortion_model: fisheye\n");
    for (i = 0; i < 2; i++) {
        yml_matrix(a.f, i ? "M2" : "M1", c[i].K.m, 3, 3);
        /* fisheye: 4x1 as cv::fisheye::calibrate writes it (and cv2 wants it) */
        yml_matrix(a.f, i ? "D2" : "D1", d, nd == 4 ? 4 : 1, nd == 4 ? 1 : 5);
    }
    yml_matrix(a.f, "R", R.m, 3, 3);
    yml_matrix(a.f, "T", T, 3, 1);
    return cli_atomic_commit(&a, err, errlen);
}

/* ------------------------------------------------------------------ command */

static int parse_args(int argc, char **argv, synth_opts *o)
{
    int size[2] = {640, 480}, dir_at = 0, board_at = 0, rc;
    const cli_opt table[] = {
        {"-o", CLI_PATH, .dst = &o->out, .alias = "--output", .flags = CLI_REQUIRED, .meta = "DIR"},
        {"--seed", CLI_LONG, .dst = &o->seed, .lo = 0, .hi = 4294967295.0},
        {"--count", CLI_LONG, .dst = &o->count, .lo = 1, .hi = 1000000},
        {"--rotation", CLI_DOUBLE, .dst = &o->rotation_deg, .lo = -60, .hi = 60, .flags = CLI_GE | CLI_LE},
        {"--baseline", CLI_DOUBLE, .dst = &o->baseline, .lo = 0, .hi = 5, .flags = CLI_GT | CLI_LE},
        {"--noise", CLI_DOUBLE, .dst = &o->noise, .lo = 0, .hi = 100, .flags = CLI_GE | CLI_LE},
        {"--outliers", CLI_DOUBLE, .dst = &o->outliers, .lo = 0, .hi = 1, .flags = CLI_GE | CLI_LE},
        {"--focal", CLI_DOUBLE, .dst = &o->focal, .flags = CLI_GT},
        {"--size", CLI_SIZE, .dst = size, .lo = 16, .hi = 8192},
        {"--direction", CLI_LIST, .dst = o->dir, .hi = 3, .seen = &dir_at,
         .expect = "X,Y,Z, three finite numbers, not all zero"},
        {"--distortion", CLI_LIST, .dst = o->dist, .hi = 5, .seen = &o->dist_at, .meta = "K1,K2,P1,P2,K3"},
        {"--fisheye", CLI_LIST, .dst = o->fish, .hi = 4, .seen = &o->fish_at, .meta = "K1,K2,K3,K4"},
        {"--target", CLI_CHOICE, .dst = &o->target, .choices = "scene|chessboard"},
        {"--board", CLI_SIZE, .dst = o->board, .lo = 2, .hi = MAX_BOARD, .seen = &board_at, .meta = "CxR"},
        {0},
    };
    const cli_spec spec = {k_cmd, k_help, table, NULL, 0, 0, NULL, NULL};
    memset(o, 0, sizeof *o);
    o->seed = 1;
    o->count = 400;
    o->rotation_deg = 4.0;
    o->baseline = 0.5;
    o->noise = 0.5;
    o->outliers = 0.1;
    o->board[0] = 9;
    o->board[1] = 6;
    rc = cli_parse_or_report(&spec, argc, argv);
    o->w = size[0];
    o->h = size[1];
    o->have_dir = dir_at > 0;
    if (rc == 0 && o->have_dir &&
        !(o->dir[0] * o->dir[0] + o->dir[1] * o->dir[1] + o->dir[2] * o->dir[2] > 0)) {
        cli_error(k_cmd, "--direction: expected X,Y,Z, three finite numbers, not all zero, got '%s'",
                  argv[dir_at + 1]);
        return -1;
    }
    if (rc == 0 && board_at > 0 && o->target != 1) {
        cli_error(k_cmd, "--board: only with --target chessboard");
        return -1;
    }
    if (rc == 0 && o->dist_at > 0 && o->fish_at > 0) {
        cli_error(k_cmd, "--distortion and --fisheye: one lens model only");
        return -1;
    }
    return rc;
}

static epr_mat3 mat_from_rodrigues(v3 axis, double angle)
{
    epr_mat3 R;
    epr_vec3 a;
    a.v[0] = axis.x; a.v[1] = axis.y; a.v[2] = axis.z;
    if (epr_rotation_rodrigues(&a, angle, &R) != EPR_OK)
        epr_mat3_identity(&R);
    return R;
}

/* F = K1^-T [t]x R K0^-1 with R = R1 R0^T, t = t1 - R t0. */
static epr_status fundamental_from_cameras(const camera c[2], epr_mat3 *F)
{
    epr_mat3 R0t, Rrel, tx, K1it, E, tmp;
    epr_vec3 tv;
    v3 t0 = v3_mul(mat_apply(&c[0].R, c[0].C), -1.0), t1 = v3_mul(mat_apply(&c[1].R, c[1].C), -1.0), t;
    double nrm;
    epr_status s;
    epr_mat3_transpose(&c[0].R, &R0t);
    epr_mat3_mul(&c[1].R, &R0t, &Rrel);
    t = v3_sub(t1, mat_apply(&Rrel, t0));
    tv.v[0] = t.x; tv.v[1] = t.y; tv.v[2] = t.z;
    epr_mat3_cross_matrix(&tv, &tx);
    epr_mat3_mul(&tx, &Rrel, &E);
    epr_mat3_transpose(&c[1].Kinv, &K1it);
    epr_mat3_mul(&K1it, &E, &tmp);
    s = epr_mat3_mul(&tmp, &c[0].Kinv, F);
    if (s < 0)
        return s;
    s = epr_mat3_frobenius(F, &nrm);
    if (s < 0)
        return s;
    return epr_mat3_scale(F, 1.0 / nrm, F);
}

/* Camera 0: near the world origin looking down +z with a small tilt;
 * camera 1: moved by the baseline, turned by --rotation about a random
 * axis. Then F and the calibrated rectification of the pair. */
static int place_cameras(const synth_opts *o, synth_world *w)
{
    camera *cam = w->cam;
    epr_vec3 C0v, C1v;
    v3 bdir;
    int i;
    for (i = 0; i < 2; i++) {
        epr_rotation_intrinsics(o->focal, 0.5 * (o->w - 1), 0.5 * (o->h - 1), &cam[i].K);
        epr_mat3_inverse(&cam[i].K, &cam[i].Kinv);
    }
    {
        rng *r = &w->r;
        v3 tilt_axis = v3_unit(v3_make(rng_range(r, -1, 1), rng_range(r, -1, 1), rng_range(r, -1, 1)));
        v3 rot_axis = v3_unit(v3_make(rng_range(r, -0.5, 0.5), rng_range(r, -1, 1), rng_range(r, -0.5, 0.5)));
        epr_mat3 Rrel = mat_from_rodrigues(rot_axis, o->rotation_deg * (3.14159265358979323846 / 180.0));
        cam[0].R = mat_from_rodrigues(tilt_axis, rng_range(r, 0.0, 3.0) * (3.14159265358979323846 / 180.0));
        epr_mat3_mul(&Rrel, &cam[0].R, &cam[1].R);
        cam[0].C = v3_make(0, 0, 0);
        if (o->have_dir)
            bdir = v3_unit(v3_make(o->dir[0], o->dir[1], o->dir[2]));
        else
            bdir = v3_unit(v3_make(1.0, rng_range(r, -0.1, 0.1), rng_range(r, -0.1, 0.1)));
        /* The direction is given in camera-0 axes. */
        cam[1].C = mat_apply_t(&cam[0].R, v3_mul(bdir, o->baseline));
    }
    if (fundamental_from_cameras(cam, &w->F) < 0) {
        cli_error(k_cmd, "internal error: could not form F from the cameras");
        return CLI_FAILED;
    }
    C0v.v[0] = cam[0].C.x; C0v.v[1] = cam[0].C.y; C0v.v[2] = cam[0].C.z;
    C1v.v[0] = cam[1].C.x; C1v.v[1] = cam[1].C.y; C1v.v[2] = cam[1].C.z;
    w->rect_status = epr_rotation_rectify_calibrated(&cam[0].K, &cam[0].R, &C0v, &cam[1].K, &cam[1].R, &C1v,
                                                     NULL, &w->H0, &w->H1, &w->Rrect);
    return CLI_OK;
}

/* Both cameras get the lens of --distortion / --fisheye (if any); refused
 * when it folds back inside the image. */
static int setup_lens(const synth_opts *o, synth_world *w)
{
    epr_lens L;
    epr_status st;
    const char *opt = o->fish_at > 0 ? "--fisheye" : "--distortion";
    int i;
    if (o->dist_at == 0 && o->fish_at == 0)
        st = epr_lens_init(EPR_LENS_NONE, NULL, 0, &L);
    else if (o->fish_at > 0)
        st = epr_lens_init(EPR_LENS_FISHEYE, o->fish, 4, &L);
    else
        st = epr_lens_init(EPR_LENS_BROWN, o->dist, 5, &L);
    if (st == EPR_OK) st = epr_lens_check_field(&L, &w->cam[0].K, o->w, o->h);
    if (st != EPR_OK) {
        cli_error(k_cmd, "%s: %s (at focal %g px over %dx%d; try smaller coefficients or a longer --focal)",
                  opt, st == EPR_ERR_LENS_FOLD ? "the lens folds back inside the image" : cli_status_name(st),
                  o->focal, o->w, o->h);
        return CLI_BAD_INPUT;
    }
    for (i = 0; i < 2; i++) w->cam[i].lens = L;
    return CLI_OK;
}

/* Pixel (x, y) of scene point X in camera c if it lies in the image and
 * nothing occludes it. */
static int visible_in(const synth_opts *o, const scene *sc, const camera *c, v3 X, double *x, double *y)
{
    double t;
    v3 d;
    if (!project(c, X, x, y) || *x < 0 || *y < 0 || *x > o->w - 1 || *y > o->h - 1)
        return 0;
    d = v3_unit(v3_sub(X, c->C));
    if (scene_hit(sc, c->C, d, &t, NULL) < 0)
        return 0;
    return fabs(t - sqrt(v3_dot(v3_sub(X, c->C), v3_sub(X, c->C)))) <= 1e-6 * (1.0 + t);
}

/* Noise-free matches: scene points seen by both cameras (not occluded).
 * Returns how many were found (at most w->n). */
static size_t visible_matches(const synth_opts *o, synth_world *w)
{
    const camera *cam = w->cam;
    rng *r = &w->r;
    size_t k, tries, n = w->n;
    for (k = 0, tries = 0; k < n && tries < 200 * n; tries++) {
        double x0 = rng_range(r, 0, o->w - 1), y0 = rng_range(r, 0, o->h - 1), x1, y1, t;
        v3 d0, X;
        if (!pixel_ray(&cam[0], x0, y0, &d0) || scene_hit(&w->sc, cam[0].C, d0, &t, NULL) < 0)
            continue;
        X = v3_add(cam[0].C, v3_mul(d0, t));
        if (!visible_in(o, &w->sc, &cam[1], X, &x1, &y1))
            continue;   /* outside or occluded in the right view */
        w->truem[k].x0 = x0; w->truem[k].y0 = y0; w->truem[k].x1 = x1; w->truem[k].y1 = y1;
        k++;
    }
    return k;
}

/* --target chessboard: the board in camera 0's view, its centre 2.5 units
 * ahead, turned by up to 25 degrees about each of its axes; with its margin
 * it spans 55% of the view's width or 80% of its height. */
static void place_board(const synth_opts *o, synth_world *w)
{
    const double deg = 3.14159265358979323846 / 180.0, zb = 2.5;
    const camera *c0 = &w->cam[0];
    object *b = &w->sc.obj[w->sc.n];
    epr_mat3 Rx, Ry, Rt;
    double sw, sh;
    w->board = -1;
    if (o->target != 1)
        return;
    Rx = mat_from_rodrigues(v3_make(1, 0, 0), rng_range(&w->r, -25, 25) * deg);
    Ry = mat_from_rodrigues(v3_make(0, 1, 0), rng_range(&w->r, -25, 25) * deg);
    epr_mat3_mul(&Ry, &Rx, &Rt);
    w->board = w->sc.n++;
    memset(b, 0, sizeof *b);
    b->kind = OBJ_BOARD;
    b->sq_x = o->board[0] + 1;
    b->sq_y = o->board[1] + 1;
    sw = 0.55 * zb * o->w / o->focal / (b->sq_x + 2);
    sh = 0.80 * zb * o->h / o->focal / (b->sq_y + 2);
    b->square = sw < sh ? sw : sh;
    /* board axes in camera 0, then world: X = R0^T x + C0 */
    b->u = mat_apply_t(&c0->R, mat_apply(&Rt, v3_make(1, 0, 0)));
    b->v = mat_apply_t(&c0->R, mat_apply(&Rt, v3_make(0, 1, 0)));
    b->n = mat_apply_t(&c0->R, mat_apply(&Rt, v3_make(0, 0, -1)));
    b->centre = v3_add(c0->C, mat_apply_t(&c0->R, v3_make(0, 0, zb)));
}

/* The board's inner corners seen (in the image, not occluded) by both
 * cameras, row by row. */
static void board_corners(const synth_opts *o, synth_world *w)
{
    const object *b;
    int i, j;
    w->ncorners = 0;
    if (w->board < 0)
        return;
    b = &w->sc.obj[w->board];
    for (j = 1; j < b->sq_y; j++)
        for (i = 1; i < b->sq_x; i++) {
            v3 X = v3_add(b->centre, v3_add(v3_mul(b->u, (i - 0.5 * b->sq_x) * b->square),
                                            v3_mul(b->v, (j - 0.5 * b->sq_y) * b->square)));
            epr_match *m = &w->corner[w->ncorners];
            if (!visible_in(o, &w->sc, &w->cam[0], X, &m->x0, &m->y0) ||
                !visible_in(o, &w->sc, &w->cam[1], X, &m->x1, &m->y1))
                continue;
            w->corner_ij[w->ncorners][0] = i - 1;
            w->corner_ij[w->ncorners][1] = j - 1;
            w->ncorners++;
        }
}

static size_t outlier_count(const synth_opts *o, size_t n)
{
    return (size_t)floor(o->outliers * (double)n + 0.5);
}

/* v clamped to [-0.5, n - 0.5], the pixels of an image n wide. */
static double in_range(double v, int n)
{
    return v < -0.5 ? -0.5 : v > n - 0.5 ? n - 0.5 : v;
}

/* The matches: noise-free ones, noisy copies, then exactly
 * round(frac * n) of them replaced by random pairs at random indices. */
static int make_matches(const synth_opts *o, synth_world *w)
{
    size_t n = w->n, k, placed = 0, nout = outlier_count(o, n);
    rng *r = &w->r;
    w->m = (epr_match *)malloc(n * sizeof *w->m);
    w->truem = (epr_match *)malloc(n * sizeof *w->truem);
    w->is_out = (unsigned char *)calloc(n, 1);
    if (!w->m || !w->truem || !w->is_out) {
        cli_error(k_cmd, "out of memory");
        return CLI_FAILED;
    }
    k = visible_matches(o, w);
    if (k < n) {
        cli_error(k_cmd, "only %lu of %ld matches are visible in both views; "
                  "try a smaller --rotation or --baseline", (unsigned long)k, o->count);
        return CLI_FAILED;
    }
    for (k = 0; k < n; k++) {   /* a measured point stays in the image (rectify checks it) */
        w->m[k].x0 = in_range(w->truem[k].x0 + o->noise * rng_gauss(r), o->w);
        w->m[k].y0 = in_range(w->truem[k].y0 + o->noise * rng_gauss(r), o->h);
        w->m[k].x1 = in_range(w->truem[k].x1 + o->noise * rng_gauss(r), o->w);
        w->m[k].y1 = in_range(w->truem[k].y1 + o->noise * rng_gauss(r), o->h);
    }
    while (placed < nout) {
        size_t idx = (size_t)(rng_uniform(r) * (double)n);
        if (idx >= n || w->is_out[idx])
            continue;
        w->is_out[idx] = 1;
        w->m[idx].x0 = rng_range(r, 0, o->w - 1);
        w->m[idx].y0 = rng_range(r, 0, o->h - 1);
        w->m[idx].x1 = rng_range(r, 0, o->w - 1);
        w->m[idx].y1 = rng_range(r, 0, o->h - 1);
        placed++;
    }
    return CLI_OK;
}

/* DIR/name: the PNG img, or (img NULL) matches.txt or truth.json.
 * 0, or -1 (reported). */
static int write_in_dir(const synth_opts *o, const synth_world *w, const char *name,
                        const cli_image *img)
{
    char err[512];
    char *path = cli_path_join(o->out, name);
    truth_doc d;
    int bad;
    d.o = o;
    d.w = w;
    if (!path)
        bad = 1;
    else if (img)
        bad = cli_png_save(path, img, err, sizeof err) != 0;
    else if (!strcmp(name, "matches.txt"))
        bad = write_matches(path, w->m, w->n, "", o->seed, err, sizeof err) != 0;
    else if (!strcmp(name, "corners.txt"))
        bad = write_matches(path, w->corner, w->ncorners, " --target chessboard, the inner corners row by row",
                            o->seed, err, sizeof err) != 0;
    else if (!strcmp(name, "calib.yml"))
        bad = write_calib(path, w, err, sizeof err) != 0;
    else
        bad = cli_json_write(path, write_truth, &d, err, sizeof err) != 0;
    if (bad) cli_error(k_cmd, "%s", path ? err : "out of memory");
    free(path);
    return bad ? -1 : 0;
}

/* Everything is computed: only now touch the output directory. A write
 * failure is an output problem (CLI_BAD_INPUT). */
static int write_outputs(const synth_opts *o, const synth_world *w)
{
    char err[512];
    if (cli_make_dir(o->out, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        return CLI_BAD_INPUT;
    }
    if (write_in_dir(o, w, "left.png", &w->img[0]) != 0 ||
        write_in_dir(o, w, "right.png", &w->img[1]) != 0 ||
        write_in_dir(o, w, "matches.txt", NULL) != 0 ||
        write_in_dir(o, w, "truth.json", NULL) != 0 ||
        (w->cam[0].lens.model != EPR_LENS_NONE && write_in_dir(o, w, "calib.yml", NULL) != 0) ||
        (w->board >= 0 && write_in_dir(o, w, "corners.txt", NULL) != 0))
        return CLI_BAD_INPUT;
    fprintf(stderr, "epirect synth: wrote %s/{left.png,right.png,matches.txt,truth.json%s%s} "
            "(%dx%d, %lu matches, %lu outliers)\n", o->out,
            w->cam[0].lens.model != EPR_LENS_NONE ? ",calib.yml" : "", w->board >= 0 ? ",corners.txt" : "",
            o->w, o->h, (unsigned long)w->n, (unsigned long)outlier_count(o, w->n));
    return CLI_OK;
}

static int render_views(const synth_opts *o, synth_world *w)
{
    char err[512];
    int i;
    for (i = 0; i < 2; i++) {
        if (cli_image_alloc(&w->img[i], o->w, o->h, 3, 8, err, sizeof err) != 0) {
            cli_error(k_cmd, "%s", err);
            return CLI_FAILED;
        }
        render(&w->sc, &w->cam[i], &w->img[i]);
    }
    return CLI_OK;
}

int cmd_synth(int argc, char **argv)
{
    synth_opts o;
    synth_world *w;
    int rc = parse_args(argc, argv, &o);

    if (rc != 0)
        return rc > 0 ? CLI_OK : CLI_BAD_INPUT;
    w = (synth_world *)calloc(1, sizeof *w);
    if (!w) {
        cli_error(k_cmd, "out of memory");
        return CLI_FAILED;
    }
    w->r.s = (uint64_t)o.seed * 0x2545F4914F6CDD1Dull + 12345u;
    scene_build(&w->sc, &w->r);
    if (o.focal <= 0)
        o.focal = 0.9 * (o.w > o.h ? o.w : o.h);
    w->n = (size_t)o.count;
    rc = place_cameras(&o, w);
    if (rc == CLI_OK) rc = setup_lens(&o, w);
    if (rc == CLI_OK) {
        place_board(&o, w);
        board_corners(&o, w);
        rc = make_matches(&o, w);
    }
    if (rc == CLI_OK) rc = render_views(&o, w);
    if (rc == CLI_OK) rc = write_outputs(&o, w);
    free(w->m);
    free(w->truem);
    free(w->is_out);
    cli_image_free(&w->img[0]);
    cli_image_free(&w->img[1]);
    free(w);
    return rc;
}
