/* epirect warp: apply a homography to a PNG through the library's
 * fixed-point row-streaming remap (whole-frame driver). */
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "image_warp.h"

static const char k_cmd[] = "warp";

static const char *k_help =
    "usage: epirect warp IN.png -H h11,h12,h13,h21,h22,h23,h31,h32,h33\n"
    "                    [--size WxH] [--fill V] [--json FILE|-] -o OUT.png\n\n"
    "Warp IN.png under the homography H, which maps INPUT pixels to OUTPUT\n"
    "pixels (x_out ~ H x_in, row-major, any scale; pixel centres at integer\n"
    "coordinates, (0,0) the top-left pixel). Bilinear, source positions\n"
    "stepped in 16.16 fixed point within 1/256 px of the exact projection,\n"
    "8-bit weights. Same channels and bit depth as the input (gray, gray+alpha,\n"
    "RGB, RGBA; 8 or 16 bit).\n\n"
    "  -H LIST         the nine coefficients, comma separated (required)\n"
    "  --size WxH      output size (default: the input size)\n"
    "  --fill V        value of output pixels that see outside the input, every\n"
    "                  channel (default 0; at most 255 for 8-bit images)\n"
    "  --json FILE|-   write the plan figures (ring rows/bytes, plan bytes) as JSON\n"
    "  -o OUT.png      output file (written atomically)\n\n"
    "example (shift right by 10.5 px and shrink by 2):\n"
    "  epirect warp in.png -H 0.5,0,10.5,0,0.5,0,0,0,1 -o out.png\n\n"
    "exit status: 0 ok, 1 usage error or unreadable/unwritable file, 2 the\n"
    "homography cannot be applied (singular, or the horizon is in view).\n";

static int write_json(const char *path, const epr_mat3 *H, int w, int h, const cli_warp_stats *st,
                      char *err, size_t errlen)
{
    cli_atomic a;
    cli_json j;
    FILE *f = stdout;
    int to_stdout = !strcmp(path, "-");
    if (!to_stdout) {
        if (cli_atomic_open(&a, path, err, errlen) != 0) return -1;
        f = a.f;
    }
    cli_json_init(&j, f);
    cli_json_begin_object(&j);
    cli_json_key(&j, "H"); cli_json_numbers(&j, H->m, 9);
    cli_json_key(&j, "size"); cli_json_begin_array(&j); cli_json_int(&j, w); cli_json_int(&j, h); cli_json_end_array(&j);
    cli_json_key(&j, "passes"); cli_json_int(&j, st->passes);
    cli_json_key(&j, "ring_rows"); cli_json_int(&j, st->ring_rows);
    cli_json_key(&j, "ring_bytes"); cli_json_int(&j, (long long)st->ring_bytes);
    cli_json_key(&j, "plan_bytes"); cli_json_int(&j, (long long)st->plan_bytes);
    cli_json_end_object(&j);
    cli_json_finish(&j);
    return to_stdout ? 0 : cli_atomic_commit(&a, err, errlen);
}

int cmd_warp(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *json = NULL;
    long fill = 0;
    int have_h = 0, have_size = 0, w = 0, h = 0, i, rc;
    epr_mat3 H;
    cli_image src, dst;
    cli_warp_stats st;
    epr_status s;
    char err[512];

    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int bad = 0;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(k_help, stdout);
            return CLI_OK;
        }
        if (a[0] != '-' || !strcmp(a, "-")) {
            if (in) {
                cli_error(k_cmd, "unexpected argument '%s' (one input file)", a);
                return CLI_USAGE;
            }
            in = a;
            continue;
        }
        if (!v) {
            cli_error(k_cmd, "option %s needs a value (see epirect warp --help)", a);
            return CLI_USAGE;
        }
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) out = v;
        else if (!strcmp(a, "--json")) json = v;
        else if (!strcmp(a, "-H")) { bad = cli_parse_doubles(v, H.m, 9); have_h = 1; }
        else if (!strcmp(a, "--size")) {
            bad = cli_parse_size(v, &w, &h) || w < 1 || h < 1 || w > EPR_REMAP_MAX_DST_DIM || h > EPR_REMAP_MAX_DST_DIM;
            have_size = 1;
        } else if (!strcmp(a, "--fill")) bad = cli_parse_int(v, &fill) || fill < 0 || fill > 65535;
        else {
            cli_error(k_cmd, "unknown option '%s' (see epirect warp --help)", a);
            return CLI_USAGE;
        }
        if (bad) {
            cli_error(k_cmd, "bad value '%s' for %s%s", v, a,
                      !strcmp(a, "-H") ? " (nine finite numbers, comma separated)"
                      : !strcmp(a, "--size") ? " (WxH, each 1..16384)" : "");
            return CLI_USAGE;
        }
        i++;
    }
    if (!in || !out || !have_h) {
        cli_error(k_cmd, "%s (see epirect warp --help)",
                  !in ? "missing input IN.png" : !out ? "missing -o OUT.png" : "missing -H h11,...,h33");
        return CLI_USAGE;
    }
    if (cli_png_load(in, &src, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        return CLI_USAGE;
    }
    if (src.w > EPR_REMAP_MAX_SRC_DIM || src.h > EPR_REMAP_MAX_SRC_DIM) {
        cli_error(k_cmd, "%s: %dx%d is above the remap's %dx%d source limit", in, src.w, src.h,
                  EPR_REMAP_MAX_SRC_DIM, EPR_REMAP_MAX_SRC_DIM);
        cli_image_free(&src);
        return CLI_USAGE;
    }
    if (src.bitdepth == 8 && fill > 255) {
        cli_error(k_cmd, "--fill %ld is above 255 for the 8-bit image %s", fill, in);
        cli_image_free(&src);
        return CLI_USAGE;
    }
    if (!have_size) { w = src.w; h = src.h; }
    s = cli_image_warp(&src, &H, w, h, (unsigned)fill, &dst, &st);
    if (s < 0) {
        cli_error(k_cmd, "%s: warp failed: %s%s", in, cli_status_name(s),
                  s == EPR_ERR_W_SIGN ? " (H sends part of the output to infinity: the horizon is in view)"
                  : s == EPR_ERR_SINGULAR ? " (H is not invertible)" : "");
        cli_image_free(&src);
        return CLI_FAILED;
    }
    if (cli_png_save(out, &dst, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        rc = CLI_USAGE;
    } else if (json && write_json(json, &H, w, h, &st, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        rc = CLI_USAGE;
    } else {
        rc = CLI_OK;
    }
    cli_image_free(&src);
    cli_image_free(&dst);
    return rc;
}
