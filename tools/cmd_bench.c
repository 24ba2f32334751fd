/* epirect bench: throughput of the fixed-point remap (whole frame and push),
 * its ring/plan sizes, and the time of robust F estimation and uncalibrated
 * rectification on synthetic data. One JSON object on stdout. Medians of K
 * runs; single thread (but the matcher: --threads). */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "cli_thread.h"
#include "bench/bench_scene.h"
#include "png_io.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const char k_cmd[] = "bench";

static const char k_help[] =
        "usage: epirect bench [--size WxH] [--iterations K] [--matches FILE]\n"
        "                     [--match LEFT RIGHT] [--threads N]\n"
        "\n"
        "Prints one JSON object:\n"
        "  \"remap\": {\"gray8\": {...}, \"rgb8\": {...}, \"ring_by_angle\": [...]}\n"
        "     each format: mpix_per_s (whole frame), push_mpix_per_s (rows pushed one\n"
        "     at a time through the planned ring), ring_rows, ring_bytes, plan_bytes,\n"
        "     under a rotation of 3 deg about the tilted axis (0.8, 0.6, 0.2) through\n"
        "     the optical centre, f = 1.2 * width, principal point at the centre;\n"
        "     ring_by_angle: ring rows/bytes for 2, 3 and 5 deg about the same axis;\n"
        "     gray8_lens: the same with a distorting lens (epr_remap_plan_init_lens,\n"
        "     Brown k1 -0.25 k2 0.08 p1 0.001 p2 -0.0005), gray8_lens_plan_ms its plan.\n"
        "  \"fundamental\": epr_fundamental_ransac on 1000 synthetic matches, 30%\n"
        "     outliers, 0.3 px noise, K runs with seeds 1..K: median_ms, iterations\n"
        "     (median, min, max), inliers (min, max); baseline_median_ms: the plain\n"
        "     8-point on the same matches, and ratio_to_baseline = median_ms / it.\n"
        "  \"rectify\": epr_rectify_uncalibrated on the same matches: median_ms, rms.\n"
        "     With --matches FILE, both are timed on the matches of FILE instead\n"
        "     (x0 y0 x1 y1 per line, as `epirect fundamental` reads), the image size\n"
        "     for rectify being the smallest WxH that holds every point (\"size\");\n"
        "     \"matches_file\" names it. Too few matches: exit 1.\n"
        "  \"match\" (with --match): the matcher of `epirect match` (its defaults) on\n"
        "     the pair, decoding excluded (gray conversion included), K runs:\n"
        "     median_ms, features_left, features_right, matches (descriptor\n"
        "     matches), guided, inliers, threads.\n"
        "\n"
        "options:\n"
        "  --size WxH        frame size for the remap (default 1920x1080)\n"
        "  --iterations K    runs per figure, the median is reported (default 7)\n"
        "  --matches FILE    time F and rectify on these matches (see above)\n"
        "  --match           also time the matcher on the pair LEFT RIGHT (PNG or JPEG)\n"
        "  --threads N       the matcher's threads, as match --threads (default: the\n"
        "                    online cores, at most 4)\n"
        "\n"
        "example:\n"
        "  epirect bench --size 1920x1080 --iterations 9 > bench.json\n"
        "  epirect bench --match left.png right.png --iterations 5\n"
        "  epirect bench --matches matches.txt --iterations 15\n";

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

typedef struct remap_figures {
    double mpix_per_s, push_mpix_per_s, plan_ms;
    epr_remap_info info;
} remap_figures;

/* A failure before the JSON began: stderr and the failure JSON on stdout
 * (the command's default output). */
static void bench_fail(const char *status, const char *fmt, ...)
{
    char msg[300];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    (void)cli_fail_json(k_cmd, cli_fail_json_path(NULL, 1), CLI_FAILED, status, msg, NULL, NULL);
}

/* lens: the distortion plan of bench_lens instead of the homography. */
static int bench_remap(int w, int h, epr_remap_pixel_format fmt, int lens, int iters, remap_figures *out)
{
    epr_mat3 H;
    bench_lens_map lm;
    double tp;
    epr_remap_params p;
    epr_remap_plan *plan = NULL;
    epr_remap_ring *ring = NULL;
    size_t plan_bytes, ring_bytes, scratch_bytes, row;
    void *plan_mem = NULL, *ring_mem = NULL, *scratch = NULL;
    unsigned char *src = NULL, *dst = NULL;
    double *t = NULL;
    int bpp, k, y, rc = -1;
    epr_status s;
    if (bench_homography(w, h, 3.0, &H) || bench_lens(w, h, 3.0, &lm)) return -1;
    epr_remap_params_default(&p, w, h, w, h, fmt);
    epr_remap_pixel_size(fmt, &bpp);
    row = (size_t)w * (size_t)bpp;
    if ((s = epr_remap_plan_size(&p, &plan_bytes)) != EPR_OK) goto done;
    plan_mem = malloc(plan_bytes);
    src = malloc(row * (size_t)h);
    dst = malloc(row * (size_t)h);
    t = malloc(sizeof *t * (size_t)iters);
    if (!plan_mem || !src || !dst || !t) goto done;
    tp = now_s();
    if (lens) s = epr_remap_plan_init_lens(&lm.K_new, &lm.R, &lm.K_src, &lm.lens, &p, plan_mem, plan_bytes, &plan);
    else s = epr_remap_plan_init(&H, &p, plan_mem, plan_bytes, &plan);
    out->plan_ms = 1e3 * (now_s() - tp);
    if (s != EPR_OK) goto done;
    if ((s = epr_remap_plan_info(plan, &out->info)) != EPR_OK) goto done;
    bench_fill_source(src, w, h, bpp);
    if ((s = epr_remap_scratch_size(plan, &scratch_bytes)) != EPR_OK) goto done;
    if (!(scratch = malloc(scratch_bytes))) goto done;
    (void)epr_remap_frame(plan, src, row, dst, row, scratch, scratch_bytes);   /* warm caches */
    for (k = 0; k < iters; k++) {
        double t0 = now_s();
        if ((s = epr_remap_frame(plan, src, row, dst, row, scratch, scratch_bytes)) != EPR_OK) goto done;
        t[k] = now_s() - t0;
    }
    out->mpix_per_s = (double)w * h / median(t, iters) / 1e6;
    /* push: rows in sensor order through the planned ring (includes the copy
     * into the ring, as firmware fed by a sensor would do) */
    if ((s = epr_remap_ring_size(plan, 0, &ring_bytes)) != EPR_OK) goto done;
    ring_mem = malloc(ring_bytes);
    if (!ring_mem) goto done;
    for (k = 0; k < iters; k++) {
        bench_sink sink;
        double t0;
        sink.dst = dst;
        sink.row_bytes = row;
        if ((s = epr_remap_ring_init(plan, 0, ring_mem, ring_bytes, &ring)) != EPR_OK) goto done;
        t0 = now_s();
        for (y = 0; y < h; y++)
            if ((s = epr_remap_push_row(ring, y, src + (size_t)y * row, bench_emit, &sink)) != EPR_OK) goto done;
        t[k] = now_s() - t0;
    }
    out->push_mpix_per_s = (double)w * h / median(t, iters) / 1e6;
    rc = 0;
done:
    if (rc) bench_fail("remap_failed", "remap benchmark failed: %s", cli_status_name(s));
    free(plan_mem); free(ring_mem); free(scratch); free(src); free(dst); free(t);
    return rc;
}

/* ---- synthetic matches: two cameras, 1000 points, 30% outliers ---- */

static unsigned long long bench_rng_next(unsigned long long *s)
{
    unsigned long long z = (*s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static double bench_uniform(unsigned long long *s, double lo, double hi)
{
    return lo + (hi - lo) * ((double)(bench_rng_next(s) >> 11) / 9007199254740992.0);
}

static double bench_gauss(unsigned long long *s)
{
    double u = bench_uniform(s, 1e-12, 1.0), v = bench_uniform(s, 0.0, 1.0);
    return sqrt(-2.0 * log(u)) * cos(2.0 * BENCH_PI * v);
}

static int make_matches(epr_match *m, size_t n, int w, int h)
{
    unsigned long long s = 12345;
    epr_mat3 K, R1;
    epr_vec3 axis = {{0.1, 1.0, 0.05}};
    const double C1[3] = {1.0, 0.05, 0.1};   /* baseline mostly along x */
    size_t i, outliers = (size_t)(0.3 * (double)n);
    if (epr_rotation_intrinsics(1.2 * w, (w - 1) / 2.0, (h - 1) / 2.0, &K) != EPR_OK) return -1;
    if (epr_rotation_rodrigues(&axis, 4.0 * BENCH_PI / 180.0, &R1) != EPR_OK) return -1;
    for (i = 0; i < n; i++) {
        double X[3], Xc[3], x0, y0, x1, y1;
        int r, tries = 0;
        do {   /* a point in front of both cameras, visible in both */
            double u = bench_uniform(&s, 0, w - 1), v = bench_uniform(&s, 0, h - 1);
            double z = bench_uniform(&s, 4.0, 12.0);
            X[0] = (u - K.m[2]) / K.m[0] * z; X[1] = (v - K.m[5]) / K.m[4] * z; X[2] = z;
            x0 = u; y0 = v;
            for (r = 0; r < 3; r++)
                Xc[r] = R1.m[3 * r] * (X[0] - C1[0]) + R1.m[3 * r + 1] * (X[1] - C1[1]) + R1.m[3 * r + 2] * (X[2] - C1[2]);
            x1 = K.m[0] * Xc[0] / Xc[2] + K.m[2];
            y1 = K.m[4] * Xc[1] / Xc[2] + K.m[5];
        } while ((Xc[2] <= 0 || x1 < 0 || x1 > w - 1 || y1 < 0 || y1 > h - 1) && ++tries < 100);
        m[i].x0 = x0 + 0.3 * bench_gauss(&s);
        m[i].y0 = y0 + 0.3 * bench_gauss(&s);
        m[i].x1 = x1 + 0.3 * bench_gauss(&s);
        m[i].y1 = y1 + 0.3 * bench_gauss(&s);
        if (i < outliers) {   /* spread over the set by a shuffle below */
            m[i].x1 = bench_uniform(&s, 0, w - 1);
            m[i].y1 = bench_uniform(&s, 0, h - 1);
        }
    }
    for (i = n - 1; i > 0; i--) {
        size_t j = (size_t)(bench_rng_next(&s) % (i + 1));
        epr_match t = m[i]; m[i] = m[j]; m[j] = t;
    }
    return 0;
}

/* ---- "fundamental": robust F on the synthetic matches, K runs with seeds
 * 1..K (median time, iterations), and the plain normalised 8-point on the
 * same 1000 matches in the same process as the baseline of the ratio. ---- */

typedef struct fund_figures {
    double median_ms, eight_ms;
    int it_median, it_min, it_max;
    size_t inl_min, inl_max;
    epr_status eight_status;
} fund_figures;

static epr_status bench_fundamental(const epr_match *m, size_t nm, int iters, epr_fundamental_ransac_params *rp,
                                    unsigned char *mask, double *t, epr_fundamental_result *fr,
                                    fund_figures *ff)
{
    double *its = malloc(sizeof *its * (size_t)iters);
    epr_status fs = EPR_OK;
    epr_mat3 F;
    int k, r, reps = 20;
    memset(ff, 0, sizeof *ff);
    if (!its) return EPR_ERR_WORKSPACE;
    (void)epr_fundamental_ransac(m, nm, rp, mask, fr);   /* warm caches */
    ff->it_min = 1 << 30;
    ff->inl_min = nm;
    for (k = 0; k < iters && fs >= 0; k++) {
        double t0;
        rp->seed = (uint32_t)(k + 1);
        t0 = now_s();
        fs = epr_fundamental_ransac(m, nm, rp, mask, fr);
        t[k] = now_s() - t0;
        if (fs < 0) break;
        its[k] = fr->iterations;
        if (fr->iterations < ff->it_min) ff->it_min = fr->iterations;
        if (fr->iterations > ff->it_max) ff->it_max = fr->iterations;
        if (fr->inliers < ff->inl_min) ff->inl_min = fr->inliers;
        if (fr->inliers > ff->inl_max) ff->inl_max = fr->inliers;
    }
    rp->seed = 1;
    if (fs >= 0) {
        ff->median_ms = 1e3 * median(t, iters);
        ff->it_median = (int)floor(median(its, iters) + 0.5);
        /* Baseline: 8-point on all matches, timed in batches (~0.1 ms each). */
        for (k = 0; k < iters; k++) {
            double t0 = now_s();
            for (r = 0; r < reps; r++) ff->eight_status = epr_fundamental_8point(m, nm, &F);
            t[k] = (now_s() - t0) / reps;
        }
        ff->eight_ms = 1e3 * median(t, iters);
    }
    free(its);
    return fs;
}

#define k_bench_matches ((size_t)1000)

/* Figures of F estimation and rectification on the synthetic matches. */
typedef struct estimator_figures {
    epr_status fs, rs;
    double f_ms, r_ms;
    fund_figures ff;
    epr_rectify_result rr;
    size_t nm;               /* matches timed */
    int wh[2];               /* their image size */
} estimator_figures;

/* The matches to time: FILE's (size: the smallest that holds every point),
 * or 1000 synthetic ones at 1920x1080. 0, or an exit code (reported). */
static int bench_load_matches(const char *file, epr_match **m, size_t *nm, int wh[2])
{
    char err[600];
    size_t i;
    if (!file) {
        *nm = k_bench_matches;
        wh[0] = 1920, wh[1] = 1080;
        if (!(*m = malloc(sizeof **m * *nm))) { bench_fail("out_of_memory", "out of memory"); return CLI_FAILED; }
        if (make_matches(*m, *nm, 1920, 1080) == 0) return 0;
        bench_fail("bad_input", "synthetic matches failed");
        return CLI_FAILED;
    }
    if (cli_read_matches(file, m, nm, err, sizeof err) != 0) {
        bench_fail("bad_input", "%s", err);
        return CLI_BAD_INPUT;
    }
    wh[0] = wh[1] = 1;
    for (i = 0; i < *nm; i++) {   /* pixel centres at integers: 0..w-1 */
        double x = fmax((*m)[i].x0, (*m)[i].x1), y = fmax((*m)[i].y0, (*m)[i].y1);
        if (x + 1 > wh[0]) wh[0] = (int)ceil(x + 1);
        if (y + 1 > wh[1]) wh[1] = (int)ceil(y + 1);
    }
    return 0;
}

/* Robust F and rectification timed on the matches (bench_load_matches).
 * 0, or an exit code (reported) if the run could not be set up. */
static int bench_estimators(int iters, const char *file, estimator_figures *e)
{
    epr_match *m = NULL;
    unsigned char *mask = NULL;
    double *t = malloc(sizeof *t * (size_t)iters);
    epr_fundamental_ransac_params rp;
    epr_fundamental_result fr;
    epr_rectify_params rcp;
    int i, rc;
    memset(e, 0, sizeof *e);
    if ((rc = bench_load_matches(file, &m, &e->nm, e->wh)) != 0) goto done;
    mask = malloc(e->nm ? e->nm : 1);
    if (!mask || !t) { bench_fail("out_of_memory", "out of memory"); rc = CLI_FAILED; goto done; }
    epr_fundamental_ransac_params_default(&rp);
    e->fs = bench_fundamental(m, e->nm, iters, &rp, mask, t, &fr, &e->ff);
    e->f_ms = e->ff.median_ms;
    epr_rectify_params_default(&rcp);
    for (i = 0; i < iters && e->rs >= 0; i++) {
        double t0 = now_s();
        e->rs = epr_rectify_uncalibrated(m, e->nm, e->wh[0], e->wh[1], &rcp, mask, &e->rr);
        t[i] = now_s() - t0;
    }
    e->r_ms = 1e3 * median(t, i);
done:
    free(m); free(mask); free(t);
    return rc;
}

/* ---- "match": the matcher on a decoded pair, K runs. ---- */

typedef struct match_figures {
    int on;                  /* --match given */
    int threads;             /* --threads, 0: the default */
    const char *in[2];       /* LEFT.png, RIGHT.png */
    double median_ms;
    cli_match_result r;      /* counts of the last run (m, mask freed) */
} match_figures;

/* Decode the pair once, then time cli_match_images K times. 0, or an
 * exit code (reported). */
static int bench_match(int iters, match_figures *mf)
{
    cli_image im[2];
    const cli_image *pim[2] = {&im[0], &im[1]};
    cli_match_params p;
    double *t = malloc(sizeof *t * (size_t)iters);
    char err[600];
    int k, rc = 0;
    memset(im, 0, sizeof im);
    cli_match_params_default(&p);
    if (mf->threads > 0) p.threads = mf->threads;
    mf->threads = p.threads;
    if (!t || cli_png_load(mf->in[0], &im[0], err, sizeof err) != 0 ||
        cli_png_load(mf->in[1], &im[1], err, sizeof err) != 0) {
        bench_fail("bad_input", "%s", t ? err : "out of memory");
        rc = CLI_BAD_INPUT;
    }
    for (k = 0; rc == 0 && k < iters; k++) {
        double t0 = now_s();
        rc = cli_match_images(pim, mf->in, &p, &mf->r, err, sizeof err);
        if (rc != CLI_OK) {
            bench_fail(cli_status_name(mf->r.st), "%s", err);
            break;
        }
        t[k] = now_s() - t0;
        cli_match_result_free(&mf->r);
    }
    if (rc == 0) mf->median_ms = 1e3 * median(t, iters);
    cli_image_free(&im[0]);
    cli_image_free(&im[1]);
    free(t);
    return rc;
}

static void json_match(cli_json *j, const match_figures *mf)
{
    cli_json_key(j, "match");
    cli_json_begin_object(j);
    cli_json_key(j, "left"); cli_json_string(j, mf->in[0]);
    cli_json_key(j, "right"); cli_json_string(j, mf->in[1]);
    cli_json_key(j, "status"); cli_json_string(j, cli_status_name(mf->r.st));
    cli_json_key(j, "median_ms"); cli_json_number(j, floor(mf->median_ms * 1000 + 0.5) / 1000);
    cli_json_key(j, "features_left"); cli_json_int(j, (long long)mf->r.features_left);
    cli_json_key(j, "features_right"); cli_json_int(j, (long long)mf->r.features_right);
    cli_json_key(j, "matches"); cli_json_int(j, (long long)mf->r.matches);
    cli_json_key(j, "guided"); cli_json_int(j, (long long)mf->r.guided);
    cli_json_key(j, "inliers"); cli_json_int(j, (long long)mf->r.inliers);
    cli_json_key(j, "threads"); cli_json_int(j, (long long)mf->threads);
    cli_json_end_object(j);
}

static int parse_args(int argc, char **argv, int wh[2], int *iters, const char **matches, match_figures *mf)
{
    static const char *const names[] = {"input LEFT.png", "input RIGHT.png"};
    const cli_opt table[] = {
        {"--size", CLI_SIZE, .dst = wh, .lo = 2, .hi = EPR_REMAP_MAX_SRC_DIM},
        {"--iterations", CLI_INT, .dst = iters, .lo = 1, .hi = 1000},
        {"--match", CLI_FLAG, .dst = &mf->on, .ival = 1},
        {"--matches", CLI_PATH, .dst = matches},
        {"--threads", CLI_INT, .dst = &mf->threads, .lo = 1, .hi = CLI_THREADS_MAX},
        {0},
    };
    int npos = 0;
    const cli_spec spec = {k_cmd, k_help, table, mf->in, 0, 2, names, &npos};
    char msg[600];
    int rc = cli_parse_args(&spec, argc, argv, msg, sizeof msg);
    if (rc == 0 && mf->on != (npos > 0))
        rc = -1, snprintf(msg, sizeof msg, "%s", mf->on ? "--match needs LEFT.png RIGHT.png"
                                                         : "images are for --match LEFT.png RIGHT.png");
    else if (rc == 0 && mf->on && npos != 2)
        rc = -1, snprintf(msg, sizeof msg, "--match needs LEFT.png RIGHT.png");
    if (rc < 0)
        (void)cli_fail_json(k_cmd, cli_fail_json_path(NULL, 1), CLI_BAD_INPUT, "usage_error", msg,
                            NULL, NULL);
    return rc;
}

/* Throughput rounded to 0.1 Mpix/s, plan and ring figures of one format. */
static void json_remap_format(cli_json *j, const char *key, const remap_figures *r)
{
    cli_json_key(j, key);
    cli_json_begin_object(j);
    cli_json_key(j, "mpix_per_s"); cli_json_number(j, floor(r->mpix_per_s * 10 + 0.5) / 10);
    cli_json_key(j, "push_mpix_per_s"); cli_json_number(j, floor(r->push_mpix_per_s * 10 + 0.5) / 10);
    cli_json_key(j, "ring_rows"); cli_json_int(j, r->info.ring_rows);
    cli_json_key(j, "ring_bytes"); cli_json_int(j, (long long)r->info.ring_bytes);
    cli_json_key(j, "plan_bytes"); cli_json_int(j, (long long)r->info.plan_bytes);
    cli_json_key(j, "window_rows"); cli_json_int(j, r->info.window_rows);
    cli_json_key(j, "max_row_lag"); cli_json_int(j, r->info.max_row_lag);
    cli_json_key(j, "span_min"); cli_json_int(j, r->info.min_span);
    cli_json_key(j, "span_max"); cli_json_int(j, r->info.max_span);
    cli_json_end_object(j);
}

static void json_fundamental(cli_json *j, const char *file, size_t nm, epr_status fs, double f_ms,
                             const fund_figures *ff)
{
    cli_json_key(j, "fundamental");
    cli_json_begin_object(j);
    cli_json_key(j, "matches"); cli_json_int(j, (long long)nm);
    if (file) {
        cli_json_key(j, "matches_file"); cli_json_string(j, file);
    } else {
        cli_json_key(j, "outlier_fraction"); cli_json_number(j, 0.3);
    }
    cli_json_key(j, "status"); cli_json_string(j, cli_status_name(fs));
    cli_json_key(j, "median_ms"); cli_json_number(j, floor(f_ms * 1000 + 0.5) / 1000);
    cli_json_key(j, "seeds"); cli_json_string(j, "1..K, one run each");
    cli_json_key(j, "iterations"); cli_json_int(j, fs >= 0 ? ff->it_median : 0);
    cli_json_key(j, "iterations_min"); cli_json_int(j, fs >= 0 ? ff->it_min : 0);
    cli_json_key(j, "iterations_max"); cli_json_int(j, fs >= 0 ? ff->it_max : 0);
    cli_json_key(j, "inliers_min"); cli_json_int(j, fs >= 0 ? (long long)ff->inl_min : 0);
    cli_json_key(j, "inliers_max"); cli_json_int(j, fs >= 0 ? (long long)ff->inl_max : 0);
    if (fs < 0) {   /* the baseline runs only beside a robust F */
        cli_json_end_object(j);
        return;
    }
    cli_json_key(j, "baseline");
    cli_json_string(j, "epr_fundamental_8point on the same matches (outliers in), same process");
    cli_json_key(j, "baseline_status"); cli_json_string(j, cli_status_name(ff->eight_status));
    cli_json_key(j, "baseline_median_ms"); cli_json_number(j, floor(ff->eight_ms * 1000 + 0.5) / 1000);
    cli_json_key(j, "ratio_to_baseline");
    cli_json_number(j, fs >= 0 && ff->eight_ms > 0 ? floor(f_ms / ff->eight_ms * 10 + 0.5) / 10 : NAN);
    cli_json_end_object(j);
}

static void json_rectify(cli_json *j, epr_status rs, double r_ms, const epr_rectify_result *rr,
                         const int wh[2])
{
    cli_json_key(j, "rectify");
    cli_json_begin_object(j);
    cli_json_key(j, "size");
    cli_json_begin_array(j); cli_json_int(j, wh[0]); cli_json_int(j, wh[1]); cli_json_end_array(j);
    cli_json_key(j, "status"); cli_json_string(j, cli_status_name(rs));
    cli_json_key(j, "median_ms"); cli_json_number(j, floor(r_ms * 1000 + 0.5) / 1000);
    cli_json_key(j, "rms_px"); cli_json_number(j, rs >= 0 ? rr->quality.rms : NAN);
    cli_json_key(j, "inliers"); cli_json_int(j, rs >= 0 ? (long long)rr->inliers : 0);
    cli_json_end_object(j);
}

int cmd_bench(int argc, char **argv)
{
    int wh[2] = {0, 0}, w, h, iters = 7, i, rc = CLI_FAILED;
    const char *matches = NULL;
    const double angles[3] = {2.0, 3.0, 5.0};
    remap_figures g8, c8, g8l;
    cli_json j;
    estimator_figures e;
    match_figures mf;

    memset(&mf, 0, sizeof mf);
    if ((i = parse_args(argc, argv, wh, &iters, &matches, &mf)) != 0)
        return i > 0 ? CLI_OK : CLI_BAD_INPUT;
    if (mf.on && (i = bench_match(iters, &mf)) != 0)
        return i;
    w = wh[0] ? wh[0] : 1920;   /* remap frame: --size, default 1920x1080 */
    h = wh[0] ? wh[1] : 1080;
    if (bench_remap(w, h, EPR_REMAP_PIX_GRAY8, 0, iters, &g8) || bench_remap(w, h, EPR_REMAP_PIX_RGB8, 0, iters, &c8) ||
        bench_remap(w, h, EPR_REMAP_PIX_GRAY8, 1, iters, &g8l))
        return CLI_FAILED;
    if ((i = bench_estimators(iters, matches, &e)) != 0)
        return i;

    cli_json_init(&j, stdout);
    cli_json_begin_object(&j);
    cli_json_key(&j, "size"); cli_json_begin_array(&j); cli_json_int(&j, w); cli_json_int(&j, h); cli_json_end_array(&j);
    cli_json_key(&j, "iterations"); cli_json_int(&j, iters);
    cli_json_key(&j, "remap");
    cli_json_begin_object(&j);
    cli_json_key(&j, "homography");
    cli_json_string(&j, "K R K^-1, R = 3 deg about (0.8,0.6,0.2), f = 1.2*width, centre principal point");
    json_remap_format(&j, "gray8", &g8);
    json_remap_format(&j, "rgb8", &c8);
    cli_json_key(&j, "lens");
    cli_json_string(&j, "epr_remap_plan_init_lens: the same R and K, Brown k1 -0.25 k2 0.08 p1 0.001 p2 -0.0005");
    json_remap_format(&j, "gray8_lens", &g8l);
    cli_json_key(&j, "gray8_lens_plan_ms"); cli_json_number(&j, floor(g8l.plan_ms * 10 + 0.5) / 10);
    cli_json_key(&j, "ring_by_angle");
    cli_json_begin_array(&j);
    for (i = 0; i < 3; i++) {
        epr_mat3 H;
        epr_remap_params p;
        epr_remap_plan *plan;
        epr_remap_info info[2];
        size_t pb;
        void *mem;
        int f;
        for (f = 0; f < 2; f++) {
            epr_status s;
            epr_remap_params_default(&p, w, h, w, h, f ? EPR_REMAP_PIX_RGB8 : EPR_REMAP_PIX_GRAY8);
            if (bench_homography(w, h, angles[i], &H) || epr_remap_plan_size(&p, &pb) != EPR_OK ||
                !(mem = malloc(pb))) { cli_error(k_cmd, "plan failed"); goto done; }
            s = epr_remap_plan_init(&H, &p, mem, pb, &plan);
            if (s == EPR_OK) s = epr_remap_plan_info(plan, &info[f]);
            free(mem);
            if (s != EPR_OK) { cli_error(k_cmd, "plan failed: %s", cli_status_name(s)); goto done; }
        }
        cli_json_begin_object(&j);
        cli_json_key(&j, "degrees"); cli_json_number(&j, angles[i]);
        cli_json_key(&j, "ring_rows"); cli_json_int(&j, info[0].ring_rows);
        cli_json_key(&j, "ring_fraction_of_frame"); cli_json_number(&j, floor(1e4 * info[0].ring_rows / h + 0.5) / 1e4);
        cli_json_key(&j, "gray8_ring_bytes"); cli_json_int(&j, (long long)info[0].ring_bytes);
        cli_json_key(&j, "rgb8_ring_bytes"); cli_json_int(&j, (long long)info[1].ring_bytes);
        cli_json_key(&j, "plan_bytes"); cli_json_int(&j, (long long)info[0].plan_bytes);
        cli_json_end_object(&j);
    }
    cli_json_end_array(&j);
    cli_json_end_object(&j);

    json_fundamental(&j, matches, e.nm, e.fs, e.f_ms, &e.ff);
    json_rectify(&j, e.rs, e.r_ms, &e.rr, e.wh);
    if (mf.on) json_match(&j, &mf);
    cli_json_end_object(&j);
    cli_json_finish(&j);
    rc = e.fs < 0 ? cli_exit_for(e.fs) : (e.rs < 0 ? cli_exit_for(e.rs) : CLI_OK);
done:
    return rc;
}
