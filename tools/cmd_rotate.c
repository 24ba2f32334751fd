/* epirect rotate: reproject a frame as if the camera had turned about its
 * optical centre, M = K R K^-1 (section 1 of the paper), through the
 * library's fixed-point remap. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "image_warp.h"

static const char *k_help =
    "usage: epirect rotate IN.png --focal PX [--roll DEG] [--pitch DEG] [--yaw DEG]\n"
    "                      [--inverse] [--fill V] [--json FILE|-] -o OUT.png\n\n"
    "Reproject IN.png as if the camera had turned about its optical centre:\n"
    "OUT = IN warped by M = K R K^-1, K = [f 0 cx; 0 f cy; 0 0 1] with the\n"
    "principal point at the image centre ((W-1)/2, (H-1)/2) and\n"
    "R = Rz(roll) Rx(pitch) Ry(yaw) (camera axes: x right, y down, z forward).\n"
    "On screen a positive roll turns the content clockwise, a positive pitch\n"
    "moves it up, a positive yaw moves it right. Same size and pixel format as\n"
    "the input; pixels that see outside the input get the fill value.\n\n"
    "  --focal PX      focal length in pixels (required)\n"
    "  --roll/--pitch/--yaw DEG   angles in degrees (default 0)\n"
    "  --inverse       apply M^-1 instead (undoes the same rotate command)\n"
    "  --fill V        value of pixels outside the input (default 0)\n"
    "  --json FILE|-   write K, R, M as JSON (- for stdout)\n"
    "  -o OUT.png      output file (written atomically)\n\n"
    "example (level a frame rolled by 3 degrees, seen by a 1000 px lens):\n"
    "  epirect rotate tilted.png --roll -3 --focal 1000 -o level.png\n";

static int write_json(const char *path, const epr_mat3 *K, const epr_mat3 *R, const epr_mat3 *M,
                      const cli_warp_stats *st, char *err, size_t errlen)
{
    cli_atomic a;
    cli_json j;
    FILE *f = stdout;
    int to_stdout = !strcmp(path, "-");
    if (!to_stdout) {
        if (cli_atomic_open(&a, path, err, errlen) != 0)
            return -1;
        f = a.f;
    }
    cli_json_init(&j, f);
    cli_json_begin_object(&j);
    cli_json_key(&j, "K"); cli_json_numbers(&j, K->m, 9);
    cli_json_key(&j, "R"); cli_json_numbers(&j, R->m, 9);
    cli_json_key(&j, "M"); cli_json_numbers(&j, M->m, 9);
    cli_json_key(&j, "ring_rows"); cli_json_int(&j, st->ring_rows);
    cli_json_key(&j, "plan_bytes"); cli_json_int(&j, (long long)st->plan_bytes);
    cli_json_key(&j, "ring_bytes"); cli_json_int(&j, (long long)st->ring_bytes);
    cli_json_end_object(&j);
    cli_json_finish(&j);
    return to_stdout ? 0 : cli_atomic_commit(&a, err, errlen);
}

int cmd_rotate(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *json = NULL;
    double roll = 0, pitch = 0, yaw = 0, focal = 0;
    long fill = 0;
    int inverse = 0, have_focal = 0, i, rc = CLI_FAILED;
    cli_image src, dst;
    epr_mat3 K, R, M, Mi;
    epr_status s;
    cli_warp_stats st;
    char err[512];

    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int bad = 0;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(k_help, stdout);
            return CLI_OK;
        }
        if (!strcmp(a, "--inverse")) {
            inverse = 1;
            continue;
        }
        if (a[0] != '-' || !strcmp(a, "-")) {
            if (in) {
                cli_error("rotate", "unexpected argument '%s' (one input file)", a);
                return CLI_USAGE;
            }
            in = a;
            continue;
        }
        if (!v) {
            cli_error("rotate", "option %s needs a value (see epirect rotate --help)", a);
            return CLI_USAGE;
        }
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) out = v;
        else if (!strcmp(a, "--json")) json = v;
        else if (!strcmp(a, "--roll")) bad = cli_parse_double(v, &roll);
        else if (!strcmp(a, "--pitch")) bad = cli_parse_double(v, &pitch);
        else if (!strcmp(a, "--yaw")) bad = cli_parse_double(v, &yaw);
        else if (!strcmp(a, "--focal")) { bad = cli_parse_double(v, &focal) || !(focal > 0); have_focal = 1; }
        else if (!strcmp(a, "--fill")) bad = cli_parse_int(v, &fill) || fill < 0 || fill > 65535;
        else {
            cli_error("rotate", "unknown option '%s' (see epirect rotate --help)", a);
            return CLI_USAGE;
        }
        if (bad) {
            cli_error("rotate", "bad value '%s' for %s", v, a);
            return CLI_USAGE;
        }
        i++;
    }
    if (!in || !out || !have_focal) {
        cli_error("rotate", "%s (see epirect rotate --help)",
                  !in ? "missing input IN.png" : !out ? "missing -o OUT.png" : "missing --focal PX");
        return CLI_USAGE;
    }
    if (cli_png_load(in, &src, err, sizeof err) != 0) {
        cli_error("rotate", "%s", err);
        return CLI_USAGE;
    }
    if (src.bitdepth == 8 && fill > 255) {
        cli_error("rotate", "--fill %ld is above 255 for the 8-bit image %s", fill, in);
        cli_image_free(&src);
        return CLI_USAGE;
    }
    s = epr_intrinsics(focal, 0.5 * (src.w - 1), 0.5 * (src.h - 1), &K);
    if (s >= 0)
        s = cli_rotation_from_angles(roll, pitch, yaw, &R);
    if (s >= 0)
        s = epr_rotation_homography(&K, &R, &M);
    if (s >= 0 && inverse) {
        s = epr_mat3_inverse(&M, &Mi);
        M = Mi;
    }
    if (s < 0) {
        cli_error("rotate", "cannot form K R K^-1: %s", cli_status_name(s));
        cli_image_free(&src);
        return CLI_FAILED;
    }
    s = cli_image_warp(&src, &M, src.w, src.h, (unsigned)fill, &dst, &st);
    if (s < 0) {
        cli_error("rotate", "%s: warp failed: %s%s", in, cli_status_name(s),
                  s == EPR_ERR_W_SIGN ? " (the turn puts the horizon in view: use a smaller angle or a longer focal)" : "");
        cli_image_free(&src);
        return CLI_FAILED;
    }
    /* Output paths the tool cannot write are bad usage (1), like bad input. */
    if (cli_png_save(out, &dst, err, sizeof err) != 0) {
        cli_error("rotate", "%s", err);
        rc = CLI_USAGE;
    } else if (json && write_json(json, &K, &R, &M, &st, err, sizeof err) != 0) {
        cli_error("rotate", "%s", err);
        rc = CLI_USAGE;
    } else {
        rc = CLI_OK;
    }
    cli_image_free(&src);
    cli_image_free(&dst);
    return rc;
}
