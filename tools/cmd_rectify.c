/* epirect rectify: matches (+ optional PNG pair) -> rectifying homographies,
 * figures as JSON, and with images the rectified PNGs and check pictures
 * (warped through the library's row-streaming remap, cli_image_warp). */
#define _POSIX_C_SOURCE 200809L  /* getpid, stat */
#include "cli.h"
#include "image_warp.h"
#include "png_io.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char k_cmd[] = "rectify";

static void usage(FILE *f)
{
    fprintf(f,
        "usage: epirect rectify --matches FILE --size WxH [options] [--json FILE|-]\n"
        "       epirect rectify LEFT.png RIGHT.png --matches FILE -o DIR [options] [--json FILE|-]\n"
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
        "\n"
        "options:\n"
        "  --matches FILE    match file (required)\n"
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
        "  epirect rectify left.png right.png --matches matches.txt -o out\n"
        "\n"
        "exit status: 0 ok; 1 usage error, unreadable or bad input (PNG, match file,\n"
        "sizes), unwritable output; 2 no rectification found (degenerate matches,\n"
        "epipole in the image, ...). On failure the JSON has \"status\" and \"message\".\n");
}

typedef struct opts {
    const char *matches, *out_dir, *json, *left, *right;
    int have_size, w, h;
    epr_rectify_params p;
} opts;

static int parse_args(int argc, char **argv, opts *o)
{
    int i, npos = 0;
    memset(o, 0, sizeof *o);
    if (epr_rectify_params_default(&o->p) != EPR_OK) return -1;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
#define NEED_VALUE() do { if (!v) { cli_error(k_cmd, "%s needs a value", a); return -1; } i++; } while (0)
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 1;
        } else if (!strcmp(a, "--matches")) {
            NEED_VALUE(); o->matches = v;
        } else if (!strcmp(a, "--size")) {
            NEED_VALUE();
            if (cli_parse_size(v, &o->w, &o->h) != 0 || o->w < 2 || o->h < 2) {
                cli_error(k_cmd, "--size: expected WxH with W, H >= 2, got '%s'", v);
                return -1;
            }
            o->have_size = 1;
        } else if (!strcmp(a, "--out-size")) {
            NEED_VALUE();
            if (cli_parse_size(v, &o->p.out_width, &o->p.out_height) != 0 ||
                o->p.out_width < 2 || o->p.out_height < 2) {
                cli_error(k_cmd, "--out-size: expected WxH, got '%s'", v);
                return -1;
            }
        } else if (!strcmp(a, "-o")) {
            NEED_VALUE(); o->out_dir = v;
        } else if (!strcmp(a, "--json")) {
            NEED_VALUE(); o->json = v;
        } else if (!strcmp(a, "--focal")) {
            NEED_VALUE();
            if (cli_parse_double(v, &o->p.focal) != 0 || !(o->p.focal > 0.0)) {
                cli_error(k_cmd, "--focal: expected a positive number of pixels, got '%s'", v);
                return -1;
            }
        } else if (!strcmp(a, "--threshold")) {
            NEED_VALUE();
            if (cli_parse_double(v, &o->p.ransac.threshold) != 0 || !(o->p.ransac.threshold > 0.0)) {
                cli_error(k_cmd, "--threshold: expected a positive number of pixels, got '%s'", v);
                return -1;
            }
            o->p.refit_threshold = 1.5 * o->p.ransac.threshold;
        } else if (!strcmp(a, "--refit")) {
            NEED_VALUE();
            if (cli_parse_double(v, &o->p.refit_threshold) != 0 || o->p.refit_threshold < 0.0) {
                cli_error(k_cmd, "--refit: expected a number of pixels >= 0, got '%s'", v);
                return -1;
            }
        } else if (!strcmp(a, "--seed")) {
            long s;
            NEED_VALUE();
            if (cli_parse_int(v, &s) != 0 || s < 0 || s > 4294967295L) {
                cli_error(k_cmd, "--seed: expected an integer 0..4294967295, got '%s'", v);
                return -1;
            }
            o->p.ransac.seed = (uint32_t)s;
        } else if (!strcmp(a, "--full")) {
            o->p.full = 1;
        } else if (!strcmp(a, "--shear")) {
            o->p.shear = 1;
        } else if (!strcmp(a, "--no-shear")) {
            o->p.shear = 0;
        } else if (!strcmp(a, "--no-balance")) {
            o->p.balance_gauge = 0;
        } else if (!strcmp(a, "--cost")) {
            NEED_VALUE();
            if (!strcmp(v, "sampson")) o->p.cost = EPR_RECTIFY_COST_SAMPSON;
            else if (!strcmp(v, "vertical")) o->p.cost = EPR_RECTIFY_COST_VERTICAL;
            else { cli_error(k_cmd, "--cost: expected sampson or vertical, got '%s'", v); return -1; }
        } else if (!strcmp(a, "--start")) {
            NEED_VALUE();
            if (!strcmp(v, "closed")) o->p.start = EPR_RECTIFY_START_CLOSED_FORM;
            else if (!strcmp(v, "zero")) o->p.start = EPR_RECTIFY_START_ZERO;
            else { cli_error(k_cmd, "--start: expected closed or zero, got '%s'", v); return -1; }
        } else if (!strcmp(a, "--free")) {
            NEED_VALUE();
            o->p.free_flags = 0;
            if (!strcmp(v, "none")) ;
            else if (!strcmp(v, "f1")) o->p.free_flags = EPR_RECTIFY_FREE_FOCAL1;
            else if (!strcmp(v, "cy1")) o->p.free_flags = EPR_RECTIFY_FREE_CY1;
            else if (!strcmp(v, "f1,cy1") || !strcmp(v, "cy1,f1"))
                o->p.free_flags = EPR_RECTIFY_FREE_FOCAL1 | EPR_RECTIFY_FREE_CY1;
            else { cli_error(k_cmd, "--free: expected none, f1, cy1 or f1,cy1, got '%s'", v); return -1; }
        } else if (a[0] == '-' && a[1] != '\0') {
            cli_error(k_cmd, "unknown option '%s' (see --help)", a);
            return -1;
        } else {
            if (npos == 0) o->left = a;
            else if (npos == 1) o->right = a;
            else { cli_error(k_cmd, "unexpected argument '%s'", a); return -1; }
            npos++;
        }
#undef NEED_VALUE
    }
    if (!o->matches) { cli_error(k_cmd, "--matches FILE is required (see --help)"); return -1; }
    if (npos == 1) { cli_error(k_cmd, "give both LEFT.png and RIGHT.png, or --size"); return -1; }
    if (npos == 2) {
        if (o->have_size) { cli_error(k_cmd, "--size is for the form without images"); return -1; }
        if (!o->out_dir) { cli_error(k_cmd, "-o DIR is required with images"); return -1; }
    } else {
        if (!o->have_size) { cli_error(k_cmd, "--size WxH is required without images (see --help)"); return -1; }
        if (o->out_dir) { cli_error(k_cmd, "-o needs LEFT.png RIGHT.png"); return -1; }
    }
    return 0;
}

static void json_mat(cli_json *j, const char *key, const epr_mat3 *M)
{
    cli_json_key(j, key);
    cli_json_numbers(j, M->m, 9);
}

static void write_result_json(FILE *f, epr_status st, const epr_rectify_result *r)
{
    cli_json j;
    cli_json_init(&j, f);
    cli_json_begin_object(&j);
    cli_json_key(&j, "status"); cli_json_string(&j, cli_status_name(st));
    cli_json_key(&j, "width"); cli_json_int(&j, r->width);
    cli_json_key(&j, "height"); cli_json_int(&j, r->height);
    json_mat(&j, "F", &r->F);
    json_mat(&j, "H_left", &r->H0);
    json_mat(&j, "H_right", &r->H1);
    cli_json_key(&j, "inliers"); cli_json_int(&j, (long long)r->inliers);
    cli_json_key(&j, "matches"); cli_json_int(&j, (long long)r->matches);
    cli_json_key(&j, "error");
    cli_json_begin_object(&j);
    cli_json_key(&j, "rms"); cli_json_number(&j, r->quality.rms);
    cli_json_key(&j, "max"); cli_json_number(&j, r->quality.max);
    cli_json_end_object(&j);
    cli_json_key(&j, "distortion");
    cli_json_begin_object(&j);
    cli_json_key(&j, "left");
    cli_json_begin_object(&j);
    cli_json_key(&j, "orthogonality_deg"); cli_json_number(&j, r->quality.orthogonality_deg[0]);
    cli_json_key(&j, "aspect"); cli_json_number(&j, r->quality.aspect[0]);
    cli_json_end_object(&j);
    cli_json_key(&j, "right");
    cli_json_begin_object(&j);
    cli_json_key(&j, "orthogonality_deg"); cli_json_number(&j, r->quality.orthogonality_deg[1]);
    cli_json_key(&j, "aspect"); cli_json_number(&j, r->quality.aspect[1]);
    cli_json_end_object(&j);
    cli_json_end_object(&j);
    cli_json_key(&j, "focal"); cli_json_number(&j, r->focal);
    cli_json_key(&j, "focal_right"); cli_json_number(&j, r->focal1);
    cli_json_key(&j, "iterations"); cli_json_int(&j, r->iterations);
    cli_json_end_object(&j);
    cli_json_finish(&j);
}

static void write_error_json(FILE *f, const char *status, const char *message)
{
    cli_json j;
    cli_json_init(&j, f);
    cli_json_begin_object(&j);
    cli_json_key(&j, "status"); cli_json_string(&j, status);
    cli_json_key(&j, "message"); cli_json_string(&j, message);
    cli_json_end_object(&j);
    cli_json_finish(&j);
}

/* Report a failure as JSON (where JSON was asked for) and on stderr (one
 * line). rc: CLI_USAGE for bad input, CLI_FAILED when the computation
 * failed. */
static int fail(const char *json_path, int to_stdout_default, int rc, const char *status,
                const char *msg)
{
    char err[512];
    cli_json_out jo;
    cli_error(k_cmd, "%s", msg);
    if (json_path || to_stdout_default) {
        if (cli_json_out_open(&jo, json_path, err, sizeof err) == 0) {
            write_error_json(jo.f, status, msg);
            if (cli_json_out_close(&jo, err, sizeof err) != 0) cli_error(k_cmd, "%s", err);
        }
    }
    return rc;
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

/* Warp both images, draw the check pictures, write everything to hidden
 * files in o->out_dir. Returns 0, or an exit code with a message in err. */
static int rectify_images(const opts *o, const cli_image *L, const cli_image *R,
                          const epr_match *m, size_t n, const unsigned char *mask,
                          const epr_rectify_result *r, staged *s, char *err, size_t errlen)
{
    size_t pick[MAX_LINES];
    int npick, k;
    epr_status st;
    char sub[512];

    memset(s, 0, sizeof *s);
    st = cli_image_warp(L, &r->H0, r->width, r->height, 0, &s->img[OUT_LEFT], NULL);
    if (st >= 0) st = cli_image_warp(R, &r->H1, r->width, r->height, 0, &s->img[OUT_RIGHT], NULL);
    if (st < 0) {
        snprintf(err, errlen, "%s: cannot warp to %dx%d: %s%s", st >= 0 ? o->right : o->left,
                 r->width, r->height, cli_status_name(st),
                 st == EPR_ERR_W_SIGN ? " (the rectified view would contain the horizon)" : "");
        return st == EPR_ERR_WORKSPACE || st == EPR_ERR_SIZE ? CLI_USAGE : CLI_FAILED;
    }
    npick = pick_lines(r, m, n, mask, pick);
    if (draw_check(&s->img[OUT_LEFT], &s->img[OUT_RIGHT], &r->H0, &r->H1, m, pick, npick,
                   &s->img[OUT_CHECK], sub, sizeof sub) != 0 ||
        draw_check(L, R, NULL, NULL, m, pick, npick, &s->img[OUT_CHECK_INPUT], sub, sizeof sub) != 0) {
        snprintf(err, errlen, "check picture: %.400s", sub);
        return CLI_USAGE;
    }
    {   /* -o DIR: one level is created if missing. */
        struct stat sb;
        int existed = stat(o->out_dir, &sb) == 0;
        if (cli_make_dir(o->out_dir, err, errlen) != 0) return CLI_USAGE;
        s->made_dir = !existed;
    }
    for (k = 0; k < N_OUT; k++) {
        char tmpname[64];
        snprintf(tmpname, sizeof tmpname, ".epirect-%ld-%s", (long)getpid(), k_out_names[k]);
        s->final_path[k] = cli_path_join(o->out_dir, k_out_names[k]);
        s->tmp_path[k] = cli_path_join(o->out_dir, tmpname);
        if (!s->final_path[k] || !s->tmp_path[k]) {
            snprintf(err, errlen, "out of memory");
            return CLI_USAGE;
        }
        if (cli_png_save(s->tmp_path[k], &s->img[k], sub, sizeof sub) != 0) {
            snprintf(err, errlen, "%.200s: cannot write (%.250s)", s->final_path[k], sub);
            return CLI_USAGE;
        }
        s->saved[k] = 1;
    }
    return 0;
}

/* Rename the staged files onto their names. */
/* Rename the staged files into place, all or none: first check that no
 * target is in the way (a directory, say), then rename; if a rename still
 * fails, the files already renamed are removed again. */
static int commit_images(staged *s, char *err, size_t errlen)
{
    int k, j;
    struct stat sb;
    for (k = 0; k < N_OUT; k++) {
        if (lstat(s->final_path[k], &sb) == 0 && !S_ISREG(sb.st_mode)) {
            snprintf(err, errlen, "%s: cannot write: exists and is not a regular file", s->final_path[k]);
            return -1;
        }
    }
    for (k = 0; k < N_OUT; k++) {
        if (rename(s->tmp_path[k], s->final_path[k]) != 0) {
            snprintf(err, errlen, "%s: cannot write: %s", s->final_path[k], strerror(errno));
            for (j = 0; j < k; j++) remove(s->final_path[j]);
            return -1;
        }
        s->saved[k] = 0;
    }
    return 0;
}

/* Undo commit_images (the JSON could not be committed after it);
 * staged_free then removes DIR if this run made it. */
static void uncommit_images(staged *s)
{
    int k;
    for (k = 0; k < N_OUT; k++) remove(s->final_path[k]);
}

int cmd_rectify(int argc, char **argv)
{
    opts o;
    epr_match *m = NULL;
    size_t n = 0;
    unsigned char *mask = NULL;
    epr_rectify_result r;
    epr_status st;
    char err[512], msg[700];
    int rc, w, h, images;
    cli_image L, R;
    cli_json_out jo;
    staged stg;

    rc = parse_args(argc, argv, &o);
    if (rc > 0) return CLI_OK;
    if (rc < 0) return CLI_USAGE;
    images = o.left != NULL;
    memset(&L, 0, sizeof L);
    memset(&R, 0, sizeof R);
    memset(&stg, 0, sizeof stg);

    if (cli_read_matches(o.matches, &m, &n, err, sizeof err) != 0)
        return fail(o.json, !images, CLI_USAGE, "bad_input", err);
    if (images) {
        if (cli_png_load(o.left, &L, err, sizeof err) != 0 || cli_png_load(o.right, &R, err, sizeof err) != 0) {
            cli_image_free(&L);
            free(m);
            return fail(o.json, 0, CLI_USAGE, "bad_input", err);
        }
        if (L.w != R.w || L.h != R.h) {
            snprintf(msg, sizeof msg, "%s is %dx%d but %s is %dx%d: the images must have the same size",
                     o.left, L.w, L.h, o.right, R.w, R.h);
            cli_image_free(&L); cli_image_free(&R); free(m);
            return fail(o.json, 0, CLI_USAGE, "bad_input", msg);
        }
        w = L.w;
        h = L.h;
    } else {
        w = o.w;
        h = o.h;
    }
    mask = (unsigned char *)calloc(n ? n : 1, 1);
    if (!mask) {
        cli_image_free(&L); cli_image_free(&R); free(m);
        return fail(o.json, !images, CLI_FAILED, "out_of_memory", "out of memory");
    }
    memset(&r, 0, sizeof r);
    st = epr_rectify_uncalibrated(m, n, w, h, &o.p, mask, &r);
    if (EPR_FAILED(st)) {
        const char *text = "";
        (void)epr_status_message(st, &text);
        if (st == EPR_ERR_TOO_FEW_MATCHES || st == EPR_ERR_TOO_FEW_INLIERS)
            snprintf(msg, sizeof msg, "%s: %s (%zu matches given)", o.matches, text, n);
        else if (st == EPR_ERR_NO_CONVERGENCE)
            snprintf(msg, sizeof msg, "%s: no rectification fits these matches (RMS residual %.3g px "
                     "after refinement; forward motion, or too few good matches?)", o.matches, r.cost_rms);
        else
            snprintf(msg, sizeof msg, "%s: %s", o.matches, text);
        cli_image_free(&L); cli_image_free(&R); free(m); free(mask);
        /* Too few matches or a NaN is the file's fault; the rest is geometry. */
        return fail(o.json, !images, st == EPR_ERR_TOO_FEW_MATCHES ? CLI_USAGE : CLI_FAILED,
                    cli_status_name(st), msg);
    }

    if (images) {
        rc = rectify_images(&o, &L, &R, m, n, mask, &r, &stg, err, sizeof err);
        cli_image_free(&L); cli_image_free(&R);
        if (rc != 0) {
            staged_free(&stg, o.out_dir);
            free(m); free(mask);
            return fail(o.json, 0, rc, rc == CLI_FAILED ? "warp_failed" : "io_error", err);
        }
    }
    free(m);
    free(mask);
    /* The JSON (to a temporary file) and the images are staged; the images
     * are renamed into place, then the JSON. If either step fails, nothing
     * is left: DIR as it was (removed if this run made it), no JSON file. */
    memset(&jo, 0, sizeof jo);
    if (o.json || !images) {
        if (cli_json_out_open(&jo, o.json, err, sizeof err) != 0) {
            staged_free(&stg, o.out_dir);
            cli_error(k_cmd, "%s", err);
            return CLI_USAGE;
        }
        write_result_json(jo.f, st, &r);
    }
    if (images) {
        if (commit_images(&stg, err, sizeof err) != 0) {
            if (jo.atomic) cli_atomic_abort(&jo.a);
            staged_free(&stg, o.out_dir);
            cli_error(k_cmd, "%s", err);
            return CLI_USAGE;
        }
        if (jo.f && cli_json_out_close(&jo, err, sizeof err) != 0) {
            uncommit_images(&stg);
            staged_free(&stg, o.out_dir);
            cli_error(k_cmd, "%s", err);
            return CLI_USAGE;
        }
        stg.made_dir = 0;   /* everything is in place: DIR stays */
        staged_free(&stg, o.out_dir);
        fprintf(stderr, "epirect rectify: %zu of %zu matches are inliers; vertical error RMS %.3f px, max %.3f px%s\n",
                r.inliers, r.matches, r.quality.rms, r.quality.max,
                st == EPR_WARN_NOT_CONVERGED ? " (refinement did not converge: best iterate kept)" : "");
        fprintf(stderr, "epirect rectify: distortion left: orthogonality %.2f deg, aspect %.3f; "
                "right: orthogonality %.2f deg, aspect %.3f; focal %.1f px\n",
                r.quality.orthogonality_deg[0], r.quality.aspect[0],
                r.quality.orthogonality_deg[1], r.quality.aspect[1], r.focal);
        fprintf(stderr, "epirect rectify: wrote %s/{left,right,check,check_input}.png (rectified %dx%d)\n",
                o.out_dir, r.width, r.height);
    } else if (cli_json_out_close(&jo, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        return CLI_USAGE;
    }
    return CLI_OK;
}
