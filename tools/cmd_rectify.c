/* epirect rectify: matches (+ optional PNG pair) -> rectifying homographies,
 * figures as JSON, and with images the rectified PNGs and a check picture. */
#include "cli.h"
#include "png_io.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char k_cmd[] = "rectify";

static void usage(FILE *f)
{
    fprintf(f,
        "usage: epirect rectify --matches FILE --size WxH [options] [--json FILE|-]\n"
        "       epirect rectify LEFT.png RIGHT.png --matches FILE -o DIR [options] [--json FILE|-]\n"
        "\n"
        "Uncalibrated epipolar rectification from point matches (x0 y0 x1 y1 per line,\n"
        "left image first). Prints the homographies (original -> rectified pixels,\n"
        "row-major) and the figures as JSON. With two PNGs it also writes DIR/left.png,\n"
        "DIR/right.png (rectified, same format as the input) and DIR/check.png (side by\n"
        "side with horizontal lines through matched points), and a summary on stderr.\n"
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
        "  --free LIST       extra camera freedom: f1, cy1 or f1,cy1 (default none)\n"
        "  --start closed|zero       refinement start (default closed: eq. 9-11)\n"
        "  --refit PX        re-classify inliers with the refined model at PX (0: off)\n"
        "  --no-balance      leave the baseline gauge with camera 0 (paper) instead of\n"
        "                    minimising the orthogonality error\n"
        "  --shear           add a horizontal shear per image that zeroes the\n"
        "                    orthogonality error (Loop-Zhang)\n"
        "\n"
        "example:\n"
        "  epirect rectify --matches matches.txt --size 800x600 --json -\n"
        "  epirect rectify left.png right.png --matches matches.txt -o out\n"
        "\n"
        "exit status: 0 ok, 1 usage error, 2 failure (JSON has \"status\" and \"message\").\n");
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

/* JSON destination: "-" is stdout; a file is written atomically. */
typedef struct json_out { FILE *f; cli_atomic a; int atomic; } json_out;

static int json_open(json_out *o, const char *path, char *err, size_t errlen)
{
    memset(o, 0, sizeof *o);
    if (!path || !strcmp(path, "-")) { o->f = stdout; return 0; }
    if (cli_atomic_open(&o->a, path, err, errlen) != 0) return -1;
    o->f = o->a.f;
    o->atomic = 1;
    return 0;
}

static int json_close(json_out *o, char *err, size_t errlen)
{
    if (!o->atomic) { fflush(o->f); return 0; }
    return cli_atomic_commit(&o->a, err, errlen);
}

/* Report a failure as JSON (where JSON was asked for) and on stderr. */
static int fail(const char *json_path, int to_stdout_default, const char *status, const char *fmt_msg)
{
    char err[512];
    json_out jo;
    cli_error(k_cmd, "%s", fmt_msg);
    if (json_path || to_stdout_default) {
        if (json_open(&jo, json_path, err, sizeof err) == 0) {
            write_error_json(jo.f, status, fmt_msg);
            if (json_close(&jo, err, sizeof err) != 0) cli_error(k_cmd, "%s", err);
        }
    }
    return CLI_FAILED;
}

static int rectify_images(const opts *o, const epr_match *m, size_t n, const unsigned char *mask,
                   const epr_rectify_result *r, char *err, size_t errlen);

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
    json_out jo;

    rc = parse_args(argc, argv, &o);
    if (rc > 0) return CLI_OK;
    if (rc < 0) return CLI_USAGE;
    images = o.left != NULL;
    memset(&L, 0, sizeof L);
    memset(&R, 0, sizeof R);

    if (cli_read_matches(o.matches, &m, &n, err, sizeof err) != 0)
        return fail(o.json, !images, "bad_input", err);
    if (images) {
        if (cli_png_load(o.left, &L, err, sizeof err) != 0 || cli_png_load(o.right, &R, err, sizeof err) != 0) {
            cli_image_free(&L);
            free(m);
            return fail(o.json, 0, "bad_input", err);
        }
        if (L.w != R.w || L.h != R.h) {
            snprintf(msg, sizeof msg, "%s is %dx%d but %s is %dx%d: the images must have the same size",
                     o.left, L.w, L.h, o.right, R.w, R.h);
            cli_image_free(&L); cli_image_free(&R); free(m);
            return fail(o.json, 0, "bad_input", msg);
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
        return fail(o.json, !images, "out_of_memory", "out of memory");
    }
    memset(&r, 0, sizeof r);
    st = epr_rectify_uncalibrated(m, n, w, h, &o.p, mask, &r);
    if (EPR_FAILED(st)) {
        const char *text = "";
        (void)epr_status_message(st, &text);
        snprintf(msg, sizeof msg, "%s: %s", o.matches, text);
        cli_image_free(&L); cli_image_free(&R); free(m); free(mask);
        return fail(o.json, !images, cli_status_name(st), msg);
    }

    if (images) {
        (void)L; (void)R;
        cli_image_free(&L); cli_image_free(&R);
        if (rectify_images(&o, m, n, mask, &r, err, sizeof err) != 0) {
            free(m); free(mask);
            return fail(o.json, 0, "io_error", err);
        }
        fprintf(stderr, "epirect rectify: %zu of %zu matches inliers; vertical error RMS %.3f px, max %.3f px; "
                "orthogonality %.2f / %.2f deg, aspect %.3f / %.3f; focal %.1f px%s\n",
                r.inliers, r.matches, r.quality.rms, r.quality.max,
                r.quality.orthogonality_deg[0], r.quality.orthogonality_deg[1],
                r.quality.aspect[0], r.quality.aspect[1], r.focal,
                st == EPR_WARN_NOT_CONVERGED ? " (refinement did not converge: closed-form result)" : "");
    }
    free(m);
    free(mask);
    if (o.json || !images) {
        if (json_open(&jo, o.json, err, sizeof err) != 0) {
            cli_error(k_cmd, "%s", err);
            return CLI_FAILED;
        }
        write_result_json(jo.f, st, &r);
        if (json_close(&jo, err, sizeof err) != 0) {
            cli_error(k_cmd, "%s", err);
            return CLI_FAILED;
        }
    }
    return CLI_OK;
}

/* Image form: implemented below once the remap lands. */
static int rectify_images(const opts *o, const epr_match *m, size_t n, const unsigned char *mask,
                   const epr_rectify_result *r, char *err, size_t errlen)
{
    (void)o; (void)m; (void)n; (void)mask; (void)r;
    snprintf(err, errlen, "writing rectified images is not implemented yet");
    return -1;
}
