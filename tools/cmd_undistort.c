/* epirect undistort: remove one camera's lens distortion from an image (as
 * cv2.undistort), in one pass of the library's streaming remap with a lens
 * plan (epr_remap_plan_init_lens). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "calib_io.h"
#include "image_warp.h"

static const char k_cmd[] = "undistort";

static const char k_help[] =
    "usage: epirect undistort IN.png --calib FILE [--calib FILE2] [--camera 1|2]\n"
    "                         [--alpha A] [--fill V] [--json FILE|-] -o OUT.png\n\n"
    "Remove the lens distortion of camera 1 (M1, D1; or camera_matrix,\n"
    "distortion_coefficients) or 2 (M2, D2) of an OpenCV calibration file from\n"
    "IN.png. Without --alpha the output camera matrix is the input's K (as\n"
    "cv2.undistort); with --alpha A in [0, 1] it is framed as\n"
    "cv2.getOptimalNewCameraMatrix: 0 every output pixel sees the input, 1 the\n"
    "whole input is visible, a blend in between. Same size and pixel format as\n"
    "the input; pixels that see outside the input get the fill value.\n\n"
    "  --calib FILE    OpenCV FileStorage YAML or ROS camera_info YAML; give it\n"
    "                  twice to merge two files (two one-camera files: 1, then 2)\n"
    "  --camera 1|2    which camera of the file (default 1)\n"
    "  --alpha A       frame the output (see above)\n"
    "  --fill V        value of pixels outside the input (default 0)\n"
    "  --json FILE|-   write K, the lens, K_new and the plan's figures as JSON\n"
    "  --iterations K  time K more passes on the built plan (JSON frame_ms_median)\n"
    "  -o OUT.png      output file (written atomically)\n\n"
    "example:\n"
    "  epirect undistort left.png --calib intrinsics.yml -o left_undistorted.png\n";

char **cli_second_calib_argv(int argc, char **argv)
{
    char **av = malloc(sizeof *av * (size_t)(argc + 1));
    int i, n = 0;
    if (!av) return NULL;
    for (i = 0; i < argc; i++) {
        av[i] = argv[i];
        if (strcmp(argv[i], "--calib") == 0 && ++n == 2) av[i] = (char *)"--calib2";
    }
    av[argc] = NULL;
    return av;
}

typedef struct undistort_opts {
    const char *in, *out, *json, *calib[2];
    int camera, fill, has_alpha, iterations;
    double alpha;
} undistort_opts;

static int parse_args(int argc, char **argv, undistort_opts *o)
{
    const char *c2 = NULL;
    const cli_opt table[] = {
        {"-o", CLI_PATH, .dst = &o->out, .alias = "--output", .flags = CLI_REQUIRED, .meta = "OUT.png"},
        {"--calib", CLI_PATH, .dst = &o->calib[0], .flags = CLI_REQUIRED, .meta = "FILE"},
        {"--calib2", CLI_PATH, .dst = &c2, .meta = "FILE"},
        {"--camera", CLI_INT, .dst = &o->camera, .lo = 1, .hi = 2},
        {"--alpha", CLI_DOUBLE, .dst = &o->alpha, .flags = CLI_GE | CLI_LE, .lo = 0, .hi = 1},
        CLI_FILL_OPTION(o->fill),
        {"--json", CLI_PATH, .dst = &o->json},
        {"--iterations", CLI_INT, .dst = &o->iterations, .lo = 1, .hi = 1000},
        {0},
    };
    int rc;
    char **av = cli_second_calib_argv(argc, argv);
    memset(o, 0, sizeof *o);
    o->camera = 1;
    o->alpha = -1.0;
    if (!av) return -1;
    rc = cli_parse_with_input(k_cmd, k_help, table, &o->in, &o->json, argc, av);
    free(av);
    o->calib[1] = c2;
    o->has_alpha = o->alpha >= 0.0;
    return rc;
}

typedef struct undistort_doc {
    cli_lens_map m;
    int camera;
    cli_warp_stats st;
} undistort_doc;

static void write_undistort_json(cli_json *j, const void *ctx)
{
    const undistort_doc *d = (const undistort_doc *)ctx;
    static const char *const models[] = {"none", "plumb_bob", "rational_polynomial", "fisheye"};
    cli_json_begin_object(j);
    cli_json_key(j, "camera"); cli_json_int(j, d->camera);
    cli_json_key(j, "K"); cli_json_numbers(j, d->m.K_src.m, 9);
    cli_json_key(j, "distortion_model"); cli_json_string(j, models[d->m.lens.model]);
    cli_json_key(j, "D"); cli_json_numbers(j, d->m.lens.k, d->m.lens.model == EPR_LENS_RATIONAL ? 8 : d->m.lens.model == EPR_LENS_FISHEYE ? 4 : 5);
    cli_json_key(j, "K_new"); cli_json_numbers(j, d->m.K_new.m, 9);
    cli_json_key(j, "ring_rows"); cli_json_int(j, d->st.ring_rows);
    cli_json_key(j, "plan_bytes"); cli_json_int(j, (long long)d->st.plan_bytes);
    cli_json_key(j, "ring_bytes"); cli_json_int(j, (long long)d->st.ring_bytes);
    cli_json_key(j, "plan_ms"); cli_json_number(j, d->st.plan_ms);
    if (d->st.repeat > 1) {
        cli_json_key(j, "frame_ms_median"); cli_json_number(j, d->st.frame_ms);
    }
    cli_json_end_object(j);
}

/* The undistorted border of a w x h source, normalised: inner rectangle
 * (every point has a source pixel) and outer (bounding box), {x0, x1, y0, y1}. */
static epr_status border_rects(const cli_lens_map *m, int w, int h, double in[4], double out[4])
{
    const double *K = m->K_src.m;
    int i, side;
    in[0] = in[2] = -1e300; in[1] = in[3] = 1e300;
    out[0] = out[2] = 1e300; out[1] = out[3] = -1e300;
    for (side = 0; side < 4; side++) {
        int n = side < 2 ? h : w;
        for (i = 0; i < n; i++) {
            double ud = side == 0 ? 0 : side == 1 ? w - 1 : i, vd = side < 2 ? i : side == 2 ? 0 : h - 1, u, v, x, y;
            epr_status s = epr_lens_undistort_pixel(&m->lens, &m->K_src, ud, vd, &u, &v);
            if (s != EPR_OK) return s;
            y = (v - K[5]) / K[4];
            x = (u - K[2] - K[1] * y) / K[0];
            if (side == 0 && x > in[0]) in[0] = x;
            if (side == 1 && x < in[1]) in[1] = x;
            if (side == 2 && y > in[2]) in[2] = y;
            if (side == 3 && y < in[3]) in[3] = y;
            if (x < out[0]) out[0] = x;
            if (x > out[1]) out[1] = x;
            if (y < out[2]) out[2] = y;
            if (y > out[3]) out[3] = y;
        }
    }
    return in[0] < in[1] && in[2] < in[3] ? EPR_OK : EPR_ERR_DEGENERATE;
}

/* K_new framed by alpha (cv2.getOptimalNewCameraMatrix): the inner (alpha
 * 0) or outer (1) rectangle onto the output's pixel centres, blended. */
static epr_status frame_alpha(cli_lens_map *m, int w, int h, double alpha)
{
    double in[4], out[4], f[2][4];
    int k;
    epr_status s = border_rects(m, w, h, in, out);
    if (s != EPR_OK) return s;
    for (k = 0; k < 2; k++) {
        const double *r = k ? out : in;
        f[k][0] = (w - 1) / (r[1] - r[0]);
        f[k][1] = -f[k][0] * r[0];
        f[k][2] = (h - 1) / (r[3] - r[2]);
        f[k][3] = -f[k][2] * r[2];
    }
    memset(&m->K_new, 0, sizeof m->K_new);
    m->K_new.m[0] = (1 - alpha) * f[0][0] + alpha * f[1][0];
    m->K_new.m[2] = (1 - alpha) * f[0][1] + alpha * f[1][1];
    m->K_new.m[4] = (1 - alpha) * f[0][2] + alpha * f[1][2];
    m->K_new.m[5] = (1 - alpha) * f[0][3] + alpha * f[1][3];
    m->K_new.m[8] = 1.0;
    return EPR_OK;
}

/* The camera's K and lens from the calibration files. 0, or an exit code (reported). */
static int load_camera(const undistort_opts *o, undistort_doc *d)
{
    cli_calib c;
    char err[600];
    const unsigned need = o->camera == 1 ? CLI_CALIB_M1 : CLI_CALIB_M2;
    int rc = cli_calib_load(o->calib, o->calib[1] ? 2 : 1, &c, err, sizeof err);
    if (rc != 0) return cli_fail_json(k_cmd, o->json, CLI_BAD_INPUT, "bad_calibration", err, NULL, NULL);
    if (!(c.have & need)) {
        snprintf(err, sizeof err, "%s: no %s (camera matrix of camera %d)", o->calib[0], o->camera == 1 ? "M1" : "M2",
                 o->camera);
        return cli_fail_json(k_cmd, o->json, CLI_BAD_INPUT, "bad_calibration", err, NULL, NULL);
    }
    d->camera = o->camera;
    d->m.K_src = c.K[o->camera - 1];
    d->m.lens = c.lens[o->camera - 1];
    d->m.K_new = d->m.K_src;
    memset(&d->m.R, 0, sizeof d->m.R);
    d->m.R.m[0] = d->m.R.m[4] = d->m.R.m[8] = 1.0;
    return 0;
}

static int warp(const void *opts, const cli_image *src, void *doc, cli_image *dst)
{
    const undistort_opts *o = opts;
    undistort_doc *d = doc;
    char msg[700];
    epr_status s = o->has_alpha ? frame_alpha(&d->m, src->w, src->h, o->alpha) : EPR_OK;
    if (s == EPR_OK) s = cli_image_warp_lens(src, &d->m, src->w, src->h, (unsigned)o->fill, o->iterations, dst, &d->st);
    if (s < 0) {
        snprintf(msg, sizeof msg, "%s: undistortion failed: %s%s", o->in, cli_status_name(s),
                 s == EPR_ERR_LENS_FOLD ? " (the output reaches where the lens model folds back: use a smaller --alpha)" : "");
        return cli_fail_json(k_cmd, o->json, CLI_FAILED, cli_status_name(s), msg, NULL, NULL);
    }
    return CLI_OK;
}

int cmd_undistort(int argc, char **argv)
{
    undistort_opts o;
    undistort_doc d;
    int rc = parse_args(argc, argv, &o);
    if (rc != 0)
        return rc > 0 ? CLI_OK : CLI_BAD_INPUT;
    memset(&d, 0, sizeof d);
    if ((rc = load_camera(&o, &d)) != 0)
        return rc;
    return cli_warp_command(k_cmd, o.in, o.out, o.fill, o.json, warp, &o, &d, write_undistort_json);
}
