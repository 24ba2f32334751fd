/* epirect rectify: matches (+ optional PNG pair) -> rectifying homographies,
 * figures as JSON, and with images the rectified PNGs and check pictures
 * (warped through the library's row-streaming remap, cli_image_warp). */
#define _POSIX_C_SOURCE 200809L  /* getpid, stat */
#include "cli.h"
#include "calib_io.h"
#include "image_warp.h"
#include "png_io.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char k_cmd[] = "rectify";

static const char k_help[] =
        "usage: epirect rectify --matches FILE --size WxH [options] [--json FILE|-]\n"
        "       epirect rectify LEFT.png RIGHT.png -o DIR [--matches FILE] [options] [--json FILE|-]\n"
        "       epirect rectify LEFT.png RIGHT.png --calib FILE [--calib FILE2] -o DIR [--alpha A]\n"
        "                       [--json FILE|-]\n"
        "\n"
        "Uncalibrated epipolar rectification from point matches (x0 y0 x1 y1 per line,\n"
        "left image first). Prints the homographies (original -> rectified pixels,\n"
        "row-major) and the figures as JSON. With two PNGs it writes, all or nothing:\n"
        "  DIR/left.png, DIR/right.png  the rectified images (same format as the input)\n"
        "  DIR/check.png        both rectified images side by side (RGB), with a 1-px\n"
        "                       line at the row of a few inliers spread over the height\n"
        "                       and a cross on each point: the right points sit on them\n"
        "  DIR/check_input.png  the same lines and crosses on the unrectified pair\n"
        "and a summary on stderr (JSON only with --json). DIR is created if missing.\n"
        "Without --matches, the image form first runs the matcher of `epirect match`\n"
        "(its defaults) on the pair and rectifies from its inliers; \"matches_source\"\n"
        "in the JSON says \"matcher\" then, else the match file. Matches outside the\n"
        "images (or --size) are refused: x in [-0.5, W-0.5], y in [-0.5, H-0.5], 2 px of noise allowed.\n"
        "\n"
        "Calibrated (--calib: OpenCV FileStorage YAML with M1 D1 M2 D2 R T, the names\n"
        "of OpenCV's stereo_calib sample; twice to merge intrinsics.yml and\n"
        "extrinsics.yml; a fisheye calibration by its top-level `distortion_model:\n"
        "fisheye` key; or two ROS camera_info files, left then right, the rig from\n"
        "their rectification_matrix and projection_matrix): no estimation; the\n"
        "lenses are undone and the pair rectified in one streaming pass per image\n"
        "(epr_stereo_rectify, then a lens remap plan).\n"
        "--alpha A in [0, 1] frames the output as OpenCV's stereoRectify (0: every\n"
        "pixel valid, default; 1: the whole sources visible). The same four images\n"
        "(the check lines through the matcher's inliers, or --matches); the JSON\n"
        "adds the new camera matrices K_left_new/K_right_new, R1, R2, P1, P2, Q and\n"
        "the vertical error of those matches after rectification.\n"
        "\n"
        "options:\n"
        "  --matches FILE    match file (required with --size; with images: instead of\n"
        "                    the matcher)\n"
        "  --size WxH        image size when no images are given\n"
        "  -o DIR            output directory (image form)\n"
        "  --json FILE|-     write the JSON there (default: stdout in the --size form)\n"
        "  --focal PX        focal length guess in pixels (default: max(W,H) and multiples)\n"
        "  --threshold PX    RANSAC inlier threshold, Sampson px (default 1)\n"
        "  --seed N          RANSAC seed (default 1)\n"
        "  --full            output size holding both whole rectified images\n"
        "  --out-size WxH    output size (default: the input size)\n"
        "  --cost sampson|vertical   refinement cost (default sampson)\n"
        "  --free LIST       extra camera freedom: none, f1, cy1 or f1,cy1 (default f1:\n"
        "                    a second focal length for the right camera)\n"
        "  --start closed|zero       refinement start (default closed: eq. 9-11)\n"
        "  --refit PX        re-classify inliers with the refined model at PX (0: off)\n"
        "  --no-balance      leave the baseline gauge with camera 0 (paper) instead of\n"
        "                    minimising the orthogonality error\n"
        "  --no-shear        rotation only (K' R K^-1, the paper's form); by default a\n"
        "                    horizontal shear per image (rows untouched) zeroes the\n"
        "                    orthogonality error (Loop-Zhang)\n"
        "\n"
        "example:\n"
        "  epirect rectify --matches matches.txt --size 800x600 --json -\n"
        "  epirect rectify left.png right.png -o out\n"
        "  epirect rectify left.png right.png --matches matches.txt -o out\n"
        "\n"
        "Failures: an unreadable PNG or match file, too few matches, images of\n"
        "different sizes or an unusable -o are bad input; no rectification found\n"
        "(degenerate matches, epipole in the image, ...) is a failed computation.\n"
        "The JSON then has \"status\" and \"message\".\n";

typedef struct opts {
    const char *matches, *out_dir, *json, *left, *right, *calib[2];
    double alpha;
    int have_size, w, h;
    epr_rectify_params p;
} opts;

/* The choices of --cost, --start and --free, in the order of their words. */
static const epr_rectify_cost k_costs[] = {EPR_RECTIFY_COST_SAMPSON, EPR_RECTIFY_COST_VERTICAL};
static const epr_rectify_start k_starts[] = {EPR_RECTIFY_START_CLOSED_FORM, EPR_RECTIFY_START_ZERO};
static const unsigned k_frees[] = {0, EPR_RECTIFY_FREE_FOCAL1, EPR_RECTIFY_FREE_CY1,
                                   EPR_RECTIFY_FREE_FOCAL1 | EPR_RECTIFY_FREE_CY1,
                                   EPR_RECTIFY_FREE_FOCAL1 | EPR_RECTIFY_FREE_CY1};

/* Options parsed into plain ints first, then given to the parameters. */
typedef struct raw_opts {
    int size[2], out_size[2], size_at, out_size_at, threshold_at, refit_at;
    int full, shear, balance, cost, start, free_;
} raw_opts;

static void apply_raw(const raw_opts *r, opts *o)
{
    o->have_size = r->size_at > 0;
    o->w = r->size[0];
    o->h = r->size[1];
    if (r->out_size_at) { o->p.out_width = r->out_size[0]; o->p.out_height = r->out_size[1]; }
    /* --threshold also moves the refit threshold, unless --refit came later. */
    if (r->threshold_at > r->refit_at) o->p.refit_threshold = 1.5 * o->p.ransac.threshold;
    if (r->full) o->p.full = 1;
    if (r->shear >= 0) o->p.shear = r->shear;
    if (!r->balance) o->p.balance_gauge = 0;
    if (r->cost >= 0) o->p.cost = k_costs[r->cost];
    if (r->start >= 0) o->p.start = k_starts[r->start];
    if (r->free_ >= 0) o->p.free_flags = k_frees[r->free_];
}

/* The two forms: LEFT RIGHT -o DIR, or --size WxH. 0, or -1 with the
 * reason in msg. */
static int check_form(const opts *o, int npos, char *msg, size_t len)
{
    const char *why = NULL;
    if (npos == 1) why = "give both LEFT.png and RIGHT.png, or --size";
    else if (npos == 2 && o->have_size) why = "--size is for the form without images";
    else if (npos == 2 && !o->out_dir) why = "-o DIR is required with images";
    else if (npos == 0 && !o->have_size) why = "--size WxH is required without images (see --help)";
    else if (npos == 0 && o->out_dir) why = "-o needs LEFT.png RIGHT.png";
    else if (npos == 0 && !o->matches) why = "--matches FILE is required without images";
    else if (o->calib[0] && npos != 2) why = "--calib needs LEFT.png RIGHT.png";
    else if (!o->calib[0] && o->alpha >= 0.0) why = "--alpha is for the calibrated form (--calib)";
    if (why) snprintf(msg, len, "%s", why);
    return why ? -1 : 0;
}

/* 0, CLI_HELP_SHOWN, or -1 with the reason in msg; o->json and the form
 * (o->left) are then what a lenient parse found, for the failure JSON. */
static int parse_args(int argc, char **argv, opts *o, char *msg, size_t len)
{
    raw_opts r = {{0, 0}, {0, 0}, 0, 0, 0, 0, 0, -1, 1, -1, -1, -1};
    const char *pos[2] = {NULL, NULL};
    int npos = 0, rc;
    const cli_opt table[] = {
        {"--matches", CLI_PATH, .dst = &o->matches, .meta = "FILE"},
        {"--size", CLI_SIZE, .dst = r.size, .lo = 2, .hi = INT_MAX, .seen = &r.size_at,
         .expect = "WxH with W, H >= 2"},
        {"--out-size", CLI_SIZE, .dst = r.out_size, .lo = 2, .hi = INT_MAX,
         .seen = &r.out_size_at, .expect = "WxH with W, H >= 2"},
        {"-o", CLI_PATH, .dst = &o->out_dir},
        {"--json", CLI_PATH, .dst = &o->json},
        {"--focal", CLI_DOUBLE, .dst = &o->p.focal, .flags = CLI_GT,
         .expect = "a positive number of pixels"},
        {"--threshold", CLI_DOUBLE, .dst = &o->p.ransac.threshold, .flags = CLI_GT,
         .seen = &r.threshold_at, .expect = "a positive number of pixels"},
        {"--refit", CLI_DOUBLE, .dst = &o->p.refit_threshold, .flags = CLI_GE,
         .seen = &r.refit_at, .expect = "a number of pixels >= 0"},
        {"--seed", CLI_UINT32, .dst = &o->p.ransac.seed, .lo = 0, .hi = 4294967295.0},
        {"--full", CLI_FLAG, .dst = &r.full, .ival = 1},
        {"--shear", CLI_FLAG, .dst = &r.shear, .ival = 1},
        {"--no-shear", CLI_FLAG, .dst = &r.shear, .ival = 0},
        {"--no-balance", CLI_FLAG, .dst = &r.balance, .ival = 0},
        {"--cost", CLI_CHOICE, .dst = &r.cost, .choices = "sampson|vertical"},
        {"--start", CLI_CHOICE, .dst = &r.start, .choices = "closed|zero"},
        {"--free", CLI_CHOICE, .dst = &r.free_, .choices = "none|f1|cy1|f1,cy1|cy1,f1",
         .expect = "none, f1, cy1 or f1,cy1"},
        {"--calib", CLI_PATH, .dst = &o->calib[0], .meta = "FILE"},
        {"--calib2", CLI_PATH, .dst = &o->calib[1], .meta = "FILE"},
        {"--alpha", CLI_DOUBLE, .dst = &o->alpha, .flags = CLI_GE | CLI_LE, .lo = 0, .hi = 1},
        {0},
    };
    char **av = cli_second_calib_argv(argc, argv);
    const cli_spec spec = {k_cmd, k_help, table, pos, 0, 2, NULL, &npos};
    memset(o, 0, sizeof *o);
    o->alpha = -1.0;
    if (!av) {
        snprintf(msg, len, "out of memory");
        return -1;
    }
    argv = av;
    if (epr_rectify_params_default(&o->p) != EPR_OK) {
        free(av);
        snprintf(msg, len, "internal error: no default parameters");
        return -1;
    }
    rc = cli_parse_args(&spec, argc, argv, msg, len);
    if (rc < 0) cli_parse_lenient(&spec, argc, argv);
    free(av);
    if (rc > 0) return rc;
    apply_raw(&r, o);
    o->left = pos[0];
    o->right = pos[1];
    return rc < 0 ? -1 : check_form(o, npos, msg, len);
}

static void json_mat(cli_json *j, const char *key, const epr_mat3 *M)
{
    cli_json_key(j, key);
    cli_json_numbers(j, M->m, 9);
}

static void json_distortion(cli_json *j, const char *key, const epr_rectify_quality *q, int k)
{
    cli_json_key(j, key);
    cli_json_begin_object(j);
    cli_json_key(j, "orthogonality_deg"); cli_json_number(j, q->orthogonality_deg[k]);
    cli_json_key(j, "aspect"); cli_json_number(j, q->aspect[k]);
    cli_json_end_object(j);
}

typedef struct result_doc {
    epr_status st;
    const epr_rectify_result *r;
    const char *source;   /* "matcher" or the match file */
    const epr_stereo_rect *rect;   /* the calibrated form's result, else NULL */
    double vrms, vmax;    /* calibrated: vertical error of the matches */
    size_t vn;            /* ... over this many */
} result_doc;

/* The calibrated form's JSON: new cameras, R1/R2, P1/P2, Q, the vertical
 * error of the matches after rectification. */
static void write_calib_json(cli_json *j, const result_doc *d)
{
    const epr_stereo_rect *r = d->rect;
    cli_json_begin_object(j);
    cli_json_key(j, "status"); cli_json_string(j, cli_status_name(d->st));
    cli_json_key(j, "calibrated"); cli_json_bool(j, 1);
    cli_json_key(j, "width"); cli_json_int(j, r->width);
    cli_json_key(j, "height"); cli_json_int(j, r->height);
    json_mat(j, "K_left_new", &r->Kn0);
    json_mat(j, "K_right_new", &r->Kn1);
    json_mat(j, "R1", &r->R0);
    json_mat(j, "R2", &r->R1);
    cli_json_key(j, "P1"); cli_json_numbers(j, r->P0, 12);
    cli_json_key(j, "P2"); cli_json_numbers(j, r->P1, 12);
    cli_json_key(j, "Q"); cli_json_numbers(j, r->Q, 16);
    cli_json_key(j, "baseline"); cli_json_number(j, r->baseline);
    cli_json_key(j, "matches"); cli_json_int(j, (long long)d->vn);
    cli_json_key(j, "matches_source"); cli_json_string(j, d->source);
    cli_json_key(j, "error");
    cli_json_begin_object(j);
    cli_json_key(j, "rms"); cli_json_number(j, d->vrms);
    cli_json_key(j, "max"); cli_json_number(j, d->vmax);
    cli_json_end_object(j);
    cli_json_end_object(j);
}

static void write_result_json(cli_json *j, const void *ctx)
{
    const result_doc *d = (const result_doc *)ctx;
    const epr_rectify_result *r = d->r;
    if (d->rect) {
        write_calib_json(j, d);
        return;
    }
    cli_json_begin_object(j);
    cli_json_key(j, "status"); cli_json_string(j, cli_status_name(d->st));
    cli_json_key(j, "width"); cli_json_int(j, r->width);
    cli_json_key(j, "height"); cli_json_int(j, r->height);
    json_mat(j, "F", &r->F);
    json_mat(j, "H_left", &r->H0);
    json_mat(j, "H_right", &r->H1);
    cli_json_key(j, "inliers"); cli_json_int(j, (long long)r->inliers);
    cli_json_key(j, "matches"); cli_json_int(j, (long long)r->matches);
    cli_json_key(j, "matches_source"); cli_json_string(j, d->source);
    cli_json_key(j, "error");
    cli_json_begin_object(j);
    cli_json_key(j, "rms"); cli_json_number(j, r->quality.rms);
    cli_json_key(j, "max"); cli_json_number(j, r->quality.max);
    cli_json_end_object(j);
    cli_json_key(j, "distortion");
    cli_json_begin_object(j);
    json_distortion(j, "left", &r->quality, 0);
    json_distortion(j, "right", &r->quality, 1);
    cli_json_end_object(j);
    cli_json_key(j, "focal"); cli_json_number(j, r->focal);
    cli_json_key(j, "focal_right"); cli_json_number(j, r->focal1);
    cli_json_key(j, "iterations"); cli_json_int(j, r->iterations);
    cli_json_end_object(j);
}

/* Report a failure (one line on stderr, JSON where cli_fail_json_path
 * says: the --size form's default output is JSON, the image form's files). */
static int fail(const opts *o, int rc, const char *status, const char *msg)
{
    return cli_fail_json(k_cmd, cli_fail_json_path(o->json, !o->left), rc, status, msg, NULL, NULL);
}

/* ------------------------------------------------------------ image form */

enum { OUT_LEFT, OUT_RIGHT, OUT_CHECK, OUT_CHECK_INPUT, N_OUT };
static const char *const k_out_names[N_OUT] = {"left.png", "right.png", "check.png", "check_input.png"};

/* The four output images in memory, then staged as hidden files in DIR and
 * renamed together at the end, so a failure leaves DIR as it was. */
typedef struct staged {
    cli_image img[N_OUT];
    char *final_path[N_OUT], *tmp_path[N_OUT];
    int saved[N_OUT];
    int made_dir;
} staged;

static void staged_free(staged *s, const char *dir)
{
    int k;
    for (k = 0; k < N_OUT; k++) {
        if (s->saved[k] && s->tmp_path[k]) remove(s->tmp_path[k]);
        cli_image_free(&s->img[k]);
        free(s->final_path[k]);
        free(s->tmp_path[k]);
    }
    if (s->made_dir) remove(dir);  /* only succeeds while it is empty */
    memset(s, 0, sizeof *s);
}

#define MAX_LINES 10

/* Inliers whose rectified points both land in the output, one per
 * horizontal band of the output (the one nearest the band's middle), so
 * the check lines spread over the height. Returns how many were found. */
static int pick_lines(const epr_rectify_result *r, const epr_match *m, size_t n,
                      const unsigned char *mask, size_t pick[MAX_LINES])
{
    int b, count = 0;
    const double band = (double)r->height / MAX_LINES;
    for (b = 0; b < MAX_LINES; b++) {
        double target = (b + 0.5) * band, best = 0.5 * band;
        size_t i, besti = n;
        for (i = 0; i < n; i++) {
            double u0, v0, u1, v1;
            if (!mask[i]) continue;
            if (epr_mat3_apply_point(&r->H0, m[i].x0, m[i].y0, &u0, &v0) != EPR_OK ||
                epr_mat3_apply_point(&r->H1, m[i].x1, m[i].y1, &u1, &v1) != EPR_OK)
                continue;
            if (!(u0 >= 0 && u0 <= r->width - 1 && u1 >= 0 && u1 <= r->width - 1 &&
                  v0 >= 0 && v0 <= r->height - 1 && v1 >= 0 && v1 <= r->height - 1))
                continue;
            if (fabs(v0 - target) < best) { best = fabs(v0 - target); besti = i; }
        }
        if (besti < n) pick[count++] = besti;
    }
    return count;
}

static const unsigned char k_colours[MAX_LINES][3] = {
    {255, 40, 40}, {40, 220, 40}, {60, 120, 255}, {255, 220, 0}, {255, 0, 255},
    {0, 230, 230}, {255, 140, 0}, {160, 255, 60}, {255, 120, 190}, {140, 90, 255},
};

/* Side by side a|b with, for each picked match, a 1-px line across both
 * halves at the left point's row and small crosses on both points (the
 * right one offset by a's width). H0/H1 NULL: the points as matched. */
static int draw_check(const cli_image *a, const cli_image *b, const epr_mat3 *H0, const epr_mat3 *H1,
                      const epr_match *m, const size_t *pick, int npick, cli_image *out,
                      char *err, size_t errlen)
{
    int k, r;
    if (cli_image_side_by_side(a, b, 0, out, err, errlen) != 0) return -1;
    r = 3 + out->h / 150;  /* crosses stay visible on larger pictures */
    for (k = 0; k < npick; k++) {
        const epr_match *p = &m[pick[k]];
        double u0 = p->x0, v0 = p->y0, u1 = p->x1, v1 = p->y1;
        if (H0) (void)epr_mat3_apply_point(H0, p->x0, p->y0, &u0, &v0);
        if (H1) (void)epr_mat3_apply_point(H1, p->x1, p->y1, &u1, &v1);
        cli_image_draw_hline(out, (int)floor(v0 + 0.5), 0, out->w - 1, k_colours[k]);
        cli_image_draw_cross(out, u0, v0, r, k_colours[k]);
        cli_image_draw_cross(out, u1 + a->w, v1, r, k_colours[k]);
    }
    return 0;
}

/* Warp both images to the rectified size. Returns 0, or an exit code with
 * a message naming the image that failed in err. */
static int warp_pair(const opts *o, const cli_image *L, const cli_image *R,
                     const epr_rectify_result *r, staged *s, char *err, size_t errlen)
{
    const char *name = o->left;
    epr_status st = cli_image_warp(L, &r->H0, r->width, r->height, 0, &s->img[OUT_LEFT], NULL);
    if (st >= 0) {
        name = o->right;
        st = cli_image_warp(R, &r->H1, r->width, r->height, 0, &s->img[OUT_RIGHT], NULL);
    }
    if (st >= 0)
        return 0;
    snprintf(err, errlen, "%s: cannot warp to %dx%d: %s%s", name, r->width, r->height,
             cli_status_name(st),
             st == EPR_ERR_W_SIGN ? " (the rectified view would contain the horizon)" : "");
    return st == EPR_ERR_WORKSPACE || st == EPR_ERR_SIZE ? CLI_BAD_INPUT : CLI_FAILED;
}

/* -o DIR (one level is created if missing) and the four images saved
 * there under hidden names. 0, or -1 with a message in err. */
static int stage_files(const opts *o, staged *s, char *err, size_t errlen)
{
    struct stat sb;
    int k, existed = stat(o->out_dir, &sb) == 0;
    char sub[512];
    if (cli_make_dir(o->out_dir, err, errlen) != 0) return -1;
    s->made_dir = !existed;
    for (k = 0; k < N_OUT; k++) {
        char tmpname[64];
        snprintf(tmpname, sizeof tmpname, ".epirect-%ld-%s", (long)getpid(), k_out_names[k]);
        s->final_path[k] = cli_path_join(o->out_dir, k_out_names[k]);
        s->tmp_path[k] = cli_path_join(o->out_dir, tmpname);
        if (!s->final_path[k] || !s->tmp_path[k]) {
            snprintf(err, errlen, "out of memory");
            return -1;
        }
        if (cli_png_save(s->tmp_path[k], &s->img[k], sub, sizeof sub) != 0) {
            snprintf(err, errlen, "%.200s: cannot write (%.250s)", s->final_path[k], sub);
            return -1;
        }
        s->saved[k] = 1;
    }
    return 0;
}

/* Warp both images, draw the check pictures, write everything to hidden
 * files in o->out_dir. Returns 0, or an exit code with a message in err. */
static int rectify_images(const opts *o, const cli_image *L, const cli_image *R,
                          const epr_match *m, size_t n, const unsigned char *mask,
                          const epr_rectify_result *r, staged *s, char *err, size_t errlen)
{
    size_t pick[MAX_LINES];
    int npick, rc;
    char sub[512];

    memset(s, 0, sizeof *s);
    if ((rc = warp_pair(o, L, R, r, s, err, errlen)) != 0)
        return rc;
    npick = pick_lines(r, m, n, mask, pick);
    if (draw_check(&s->img[OUT_LEFT], &s->img[OUT_RIGHT], &r->H0, &r->H1, m, pick, npick,
                   &s->img[OUT_CHECK], sub, sizeof sub) != 0 ||
        draw_check(L, R, NULL, NULL, m, pick, npick, &s->img[OUT_CHECK_INPUT], sub, sizeof sub) != 0) {
        snprintf(err, errlen, "check picture: %.400s", sub);
        return CLI_BAD_INPUT;
    }
    return stage_files(o, s, err, errlen) != 0 ? CLI_BAD_INPUT : 0;
}

/* What a run holds: the inputs, the result and the staged outputs. */
typedef struct run {
    opts o;
    epr_match *m;
    size_t n;
    unsigned char *mask;
    cli_image L, R;
    epr_rectify_result r;
    epr_status st;
    staged stg;
    const char *src;          /* the match file, or k_matcher */
    cli_match_result mr;      /* the matcher's figures (no --matches) */
    epr_stereo_calib sc;      /* calibrated form: the rig, its result, */
    epr_stereo_rect rect;
    epr_match *cm;            /* the matches in rectified pixels (mask: mapped) */
    double vrms, vmax;        /* and their vertical error */
    size_t vn;
} run;

static const char k_matcher[] = "matcher";

static void run_free(run *u)
{
    staged_free(&u->stg, u->o.out_dir);
    cli_image_free(&u->L);
    cli_image_free(&u->R);
    free(u->m);
    free(u->mask);
    free(u->cm);
}

/* The matcher's inliers on the pair as u->m. 0, or an exit code (the
 * failure reported). */
static int match_pair(run *u)
{
    const cli_image *im[2] = {&u->L, &u->R};
    const char *const names[2] = {u->o.left, u->o.right};
    char err[700];
    size_t i;
    cli_match_params p;
    int rc;
    cli_match_params_default(&p);
    rc = cli_match_images(im, names, &p, &u->mr, err, sizeof err);
    if (rc != CLI_OK && u->o.calib[0]) {
        /* calibrated: the matches only draw the check lines */
        cli_match_result_free(&u->mr);
        memset(&u->mr, 0, sizeof u->mr);
        u->m = (epr_match *)malloc(sizeof *u->m);
        return u->m ? 0 : fail(&u->o, CLI_FAILED, "out_of_memory", "out of memory");
    }
    if (rc != CLI_OK)
        return fail(&u->o, rc, cli_status_name(u->mr.st), err);
    u->m = (epr_match *)malloc((u->mr.inliers ? u->mr.inliers : 1) * sizeof *u->m);
    if (!u->m)
        return fail(&u->o, CLI_FAILED, "out_of_memory", "out of memory");
    for (i = 0, u->n = 0; i < u->mr.guided; i++)
        if (u->mr.mask[i]) u->m[u->n++] = u->mr.m[i];
    cli_match_result_free(&u->mr);
    return 0;
}

/* The two PNGs in the image form, then the matches, which must lie in
 * the images (or in --size), or the matcher's. 0, or an exit code (the
 * failure reported). */
static int load_inputs(run *u)
{
    char err[512], msg[700];
    const opts *o = &u->o;
    if (o->left && (cli_png_load(o->left, &u->L, err, sizeof err) != 0 ||
                    cli_png_load(o->right, &u->R, err, sizeof err) != 0))
        return fail(o, CLI_BAD_INPUT, "bad_input", err);
    if (o->left && (u->L.w != u->R.w || u->L.h != u->R.h)) {
        snprintf(msg, sizeof msg, "%s is %dx%d but %s is %dx%d: the images must have the same size",
                 o->left, u->L.w, u->L.h, o->right, u->R.w, u->R.h);
        return fail(o, CLI_BAD_INPUT, "bad_input", msg);
    }
    u->src = o->matches ? o->matches : k_matcher;
    if (!o->matches)
        return match_pair(u);
    if (cli_read_matches_in(o->matches, o->left ? u->L.w : o->w, o->left ? u->L.h : o->h, &u->m,
                            &u->n, err, sizeof err) != 0)
        return fail(o, CLI_BAD_INPUT, "bad_input", err);
    return 0;
}

/* The rectification itself. 0, or an exit code (the failure reported). */
static int estimate(run *u)
{
    const opts *o = &u->o;
    const char *text = "";
    char msg[700];
    int w = o->left ? u->L.w : o->w, h = o->left ? u->L.h : o->h;
    u->mask = (unsigned char *)calloc(u->n ? u->n : 1, 1);
    if (!u->mask)
        return fail(o, CLI_FAILED, "out_of_memory", "out of memory");
    u->st = epr_rectify_uncalibrated(u->m, u->n, w, h, &o->p, u->mask, &u->r);
    if (!EPR_FAILED(u->st))
        return 0;
    (void)epr_status_message(u->st, &text);
    if (u->st == EPR_ERR_TOO_FEW_MATCHES || u->st == EPR_ERR_TOO_FEW_INLIERS)
        cli_fit_failure_message(msg, sizeof msg, u->src, u->n, u->st);
    else if (u->st == EPR_ERR_NO_CONVERGENCE)
        snprintf(msg, sizeof msg, "%s: no rectification fits these matches (RMS residual %.3g px "
                 "after refinement; forward motion, or too few good matches?)", u->src, u->r.cost_rms);
    else
        snprintf(msg, sizeof msg, "%s: %s", u->src, text);
    return fail(o, cli_exit_for(u->st), cli_status_name(u->st), msg);
}

/* ------------------------------------------------------- calibrated form */

/* The matches in rectified pixels and their vertical error. 0, or -1 (memory). */
static int calib_errors(run *u)
{
    size_t i;
    double se = 0.0;
    u->cm = (epr_match *)malloc((u->n ? u->n : 1) * sizeof *u->cm);
    u->mask = (unsigned char *)calloc(u->n ? u->n : 1, 1);
    if (!u->cm || !u->mask) return -1;
    for (i = 0; i < u->n; i++) {
        const epr_match *m = &u->m[i];
        epr_match *c = &u->cm[i];
        double dv;
        if (epr_stereo_rectify_point(&u->sc, &u->rect, 0, m->x0, m->y0, &c->x0, &c->y0) != EPR_OK ||
            epr_stereo_rectify_point(&u->sc, &u->rect, 1, m->x1, m->y1, &c->x1, &c->y1) != EPR_OK)
            continue;
        u->mask[i] = 1;
        dv = fabs(c->y1 - c->y0);
        se += dv * dv;
        if (dv > u->vmax) u->vmax = dv;
        u->vn++;
    }
    u->vrms = u->vn ? sqrt(se / (double)u->vn) : 0.0;
    return 0;
}

/* The rig of the calibration files and its rectification. 0, or an exit
 * code (the failure reported). */
static int estimate_calib(run *u)
{
    const char *paths[2] = {u->o.calib[0], u->o.calib[1]};
    const char *text = "";
    cli_calib c;
    char err[700];
    epr_stereo_params sp;
    if (cli_calib_load(paths, paths[1] ? 2 : 1, &c, err, sizeof err) != 0 ||
        cli_calib_stereo(&c, &u->sc, err, sizeof err) != 0)
        return fail(&u->o, CLI_BAD_INPUT, "bad_calibration", err);
    (void)epr_stereo_params_default(&sp);
    if (u->o.alpha >= 0.0) sp.alpha = u->o.alpha;
    sp.out_width = u->o.p.out_width;
    sp.out_height = u->o.p.out_height;
    u->st = epr_stereo_rectify(&u->sc, u->L.w, u->L.h, &sp, &u->rect);
    if (u->st != EPR_OK) {
        (void)epr_status_message(u->st, &text);
        snprintf(err, sizeof err, "%s: calibrated rectification failed: %s", u->o.calib[0], text);
        return fail(&u->o, u->st == EPR_ERR_ARG || u->st == EPR_ERR_NOT_ROTATION ? CLI_BAD_INPUT : CLI_FAILED,
                    cli_status_name(u->st), err);
    }
    if (calib_errors(u) != 0) return fail(&u->o, CLI_FAILED, "out_of_memory", "out of memory");
    return 0;
}

/* Both images through their lens plans, the check pictures, all staged.
 * 0, or an exit code with a message in err. */
static int rectify_images_calib(run *u, char *err, size_t errlen)
{
    const cli_image *in[2] = {&u->L, &u->R};
    const char *names[2] = {u->o.left, u->o.right};
    staged *s = &u->stg;
    epr_rectify_result frame;
    size_t pick[MAX_LINES];
    int k, npick;
    char sub[512];
    memset(s, 0, sizeof *s);
    for (k = 0; k < 2; k++) {
        cli_lens_map m;
        epr_status st;
        m.K_new = k ? u->rect.Kn1 : u->rect.Kn0;
        m.R = k ? u->rect.R1 : u->rect.R0;
        m.K_src = k ? u->sc.K1 : u->sc.K0;
        m.lens = k ? u->sc.lens1 : u->sc.lens0;
        st = cli_image_warp_lens(in[k], &m, u->rect.width, u->rect.height, 0, 0, &s->img[k], NULL);
        if (st < 0) {
            snprintf(err, errlen, "%s: cannot rectify to %dx%d: %s", names[k], u->rect.width, u->rect.height,
                     cli_status_name(st));
            return st == EPR_ERR_WORKSPACE || st == EPR_ERR_SIZE ? CLI_BAD_INPUT : CLI_FAILED;
        }
    }
    /* the lines: pick_lines on the rectified points, through identities */
    memset(&frame, 0, sizeof frame);
    frame.H0.m[0] = frame.H0.m[4] = frame.H0.m[8] = 1.0;
    frame.H1 = frame.H0;
    frame.width = u->rect.width;
    frame.height = u->rect.height;
    npick = pick_lines(&frame, u->cm, u->n, u->mask, pick);
    if (draw_check(&s->img[OUT_LEFT], &s->img[OUT_RIGHT], NULL, NULL, u->cm, pick, npick, &s->img[OUT_CHECK], sub,
                   sizeof sub) != 0 ||
        draw_check(&u->L, &u->R, NULL, NULL, u->m, pick, npick, &s->img[OUT_CHECK_INPUT], sub, sizeof sub) != 0) {
        snprintf(err, errlen, "check picture: %.400s", sub);
        return CLI_BAD_INPUT;
    }
    return stage_files(&u->o, s, err, errlen) != 0 ? CLI_BAD_INPUT : 0;
}

/* The JSON (finished in a temporary file, or in memory for a target
 * written through) and the images are staged; the images are swapped in
 * (earlier ones set aside), then the JSON is placed. If any step fails,
 * nothing is lost: DIR and the JSON file as they were (DIR removed if this
 * run made it). 0, or an exit code with the message in err. */
static int commit_outputs(run *u, char *err, size_t errlen)
{
    const opts *o = &u->o;
    result_doc doc;
    cli_json_out jo;
    cli_json j;
    cli_swap sw;
    int k;
    doc.st = u->st;
    doc.r = &u->r;
    doc.source = u->src;
    doc.rect = o->calib[0] ? &u->rect : NULL;
    doc.vrms = u->vrms;
    doc.vmax = u->vmax;
    doc.vn = u->vn;
    if (!o->left)
        return cli_json_write(o->json, write_result_json, &doc, err, errlen) != 0 ? CLI_BAD_INPUT : 0;
    memset(&jo, 0, sizeof jo);
    if (o->json) {
        if (cli_json_out_open(&jo, o->json, err, errlen) != 0) return CLI_BAD_INPUT;
        cli_json_init(&j, jo.f);
        write_result_json(&j, &doc);
        cli_json_finish(&j);
        if (jo.atomic ? cli_atomic_finish(&jo.a, err, errlen) != 0 : cli_stdout_check(err, errlen) != 0)
            return CLI_BAD_INPUT;
    }
    if (cli_swap_in(&sw, N_OUT, (const char *const *)u->stg.tmp_path, (const char *const *)u->stg.final_path,
                    err, errlen) != 0) {
        if (jo.atomic) cli_atomic_abort(&jo.a);
        return CLI_BAD_INPUT;
    }
    for (k = 0; k < N_OUT; k++) u->stg.saved[k] = 0;
    if (jo.atomic && cli_atomic_place(&jo.a, err, errlen) != 0) {
        cli_swap_undo(&sw);
        return CLI_BAD_INPUT;
    }
    cli_swap_keep(&sw);
    u->stg.made_dir = 0;   /* everything is in place: DIR stays */
    return 0;
}

static void print_summary(const run *u)
{
    const epr_rectify_result *r = &u->r;
    if (u->o.calib[0]) {
        fprintf(stderr, "epirect rectify: calibrated (%s): focal %.1f px, baseline %.4g; vertical error of %zu "
                "matches RMS %.3f px, max %.3f px\n", u->o.calib[0], u->rect.Kn0.m[0], u->rect.baseline, u->vn,
                u->vrms, u->vmax);
        fprintf(stderr, "epirect rectify: wrote %s/{left,right,check,check_input}.png (rectified %dx%d)\n",
                u->o.out_dir, u->rect.width, u->rect.height);
        return;
    }
    if (u->src == k_matcher)
        fprintf(stderr, "epirect rectify: matches from the matcher: %zu and %zu features, %zu inliers "
                "of %zu guided matches\n", u->mr.features_left, u->mr.features_right, u->mr.inliers,
                u->mr.guided);
    fprintf(stderr, "epirect rectify: %zu of %zu matches are inliers; vertical error RMS %.3f px, max %.3f px%s\n",
            r->inliers, r->matches, r->quality.rms, r->quality.max,
            u->st == EPR_WARN_NOT_CONVERGED ? " (refinement did not converge: best iterate kept)" : "");
    fprintf(stderr, "epirect rectify: distortion left: orthogonality %.2f deg, aspect %.3f; "
            "right: orthogonality %.2f deg, aspect %.3f; focal %.1f px\n",
            r->quality.orthogonality_deg[0], r->quality.aspect[0],
            r->quality.orthogonality_deg[1], r->quality.aspect[1], r->focal);
    fprintf(stderr, "epirect rectify: wrote %s/{left,right,check,check_input}.png (rectified %dx%d)\n",
            u->o.out_dir, r->width, r->height);
}

int cmd_rectify(int argc, char **argv)
{
    run u;
    char err[600];
    int rc;

    memset(&u, 0, sizeof u);
    rc = parse_args(argc, argv, &u.o, err, sizeof err);
    if (rc != 0)
        return rc > 0 ? CLI_OK : fail(&u.o, CLI_BAD_INPUT, "usage_error", err);
    rc = load_inputs(&u);
    if (rc == 0)
        rc = u.o.calib[0] ? estimate_calib(&u) : estimate(&u);
    if (rc == 0 && u.o.left) {
        if (u.o.calib[0])
            rc = rectify_images_calib(&u, err, sizeof err);
        else
            rc = rectify_images(&u.o, &u.L, &u.R, u.m, u.n, u.mask, &u.r, &u.stg, err, sizeof err);
        if (rc != 0)
            fail(&u.o, rc, rc == CLI_FAILED ? "warp_failed" : "io_error", err);
    }
    if (rc == 0) {
        rc = commit_outputs(&u, err, sizeof err);
        if (rc != 0)
            cli_error(k_cmd, "%s", err);
        else if (u.o.left)
            print_summary(&u);
    }
    run_free(&u);
    return rc;
}
