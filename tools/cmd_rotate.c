/* epirect rotate: reproject a frame as if the camera had turned about its
 * optical centre, M = K R K^-1 (section 1 of the paper), through the
 * library's fixed-point remap. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "image_warp.h"

static const char k_cmd[] = "rotate";

static const char k_help[] =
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
    "  -o OUT.png      output file (written atomically): .png, or .jpg/.jpeg\n"
    "                  (JPEG at quality 95, 8-bit gray or RGB only)\n\n"
    "example (level a frame rolled by 3 degrees, seen by a 1000 px lens):\n"
    "  epirect rotate tilted.png --roll -3 --focal 1000 -o level.png\n\n"
    "A turn that puts the horizon in view is a failed computation.\n";

typedef struct rotate_opts {
    const char *in, *out, *json;
    cli_turn turn;
    int fill, inverse;
} rotate_opts;

static int parse_args(int argc, char **argv, rotate_opts *o)
{
    const cli_opt table[] = {
        {"-o", CLI_PATH, .dst = &o->out, .alias = "--output", .flags = CLI_REQUIRED, .meta = "OUT.png"},
        CLI_TURN_OPTIONS(o->turn),
        {"--inverse", CLI_FLAG, .dst = &o->inverse, .ival = 1},
        CLI_FILL_OPTION(o->fill),
        {"--json", CLI_PATH, .dst = &o->json},
        {0},
    };
    memset(o, 0, sizeof *o);
    return cli_parse_with_input(k_cmd, k_help, table, &o->in, &o->json, argc, argv);
}

typedef struct rotate_doc { epr_mat3 K, R, M; cli_warp_stats st; } rotate_doc;

static void write_rotate_json(cli_json *j, const void *ctx)
{
    const rotate_doc *d = (const rotate_doc *)ctx;
    cli_json_begin_object(j);
    cli_json_key(j, "K"); cli_json_numbers(j, d->K.m, 9);
    cli_json_key(j, "R"); cli_json_numbers(j, d->R.m, 9);
    cli_json_key(j, "M"); cli_json_numbers(j, d->M.m, 9);
    cli_json_key(j, "ring_rows"); cli_json_int(j, d->st.ring_rows);
    cli_json_key(j, "plan_bytes"); cli_json_int(j, (long long)d->st.plan_bytes);
    cli_json_key(j, "ring_bytes"); cli_json_int(j, (long long)d->st.ring_bytes);
    cli_json_end_object(j);
}

/* K, R and M (or M^-1 with --inverse) of the turn for src. */
static epr_status turn_of(const rotate_opts *o, const cli_image *src, rotate_doc *d)
{
    epr_mat3 Mi;
    epr_status s = cli_turn_homography(&o->turn, src->w, src->h, &d->K, &d->R, &d->M);
    if (s >= 0 && o->inverse) {
        s = epr_mat3_inverse(&d->M, &Mi);
        d->M = Mi;
    }
    return s;
}

/* Warp src by d->M into dst. 0, or an exit code (reported). */
static int warp(const void *opts, const cli_image *src, void *doc, cli_image *dst)
{
    const rotate_opts *o = opts;
    rotate_doc *d = doc;
    char msg[700];
    epr_status s = turn_of(o, src, d);
    if (s < 0) {
        snprintf(msg, sizeof msg, "cannot form K R K^-1: %s", cli_status_name(s));
        return cli_fail_json(k_cmd, o->json, CLI_FAILED, cli_status_name(s), msg, NULL, NULL);
    }
    s = cli_image_warp(src, &d->M, src->w, src->h, (unsigned)o->fill, dst, &d->st);
    if (s < 0) {
        snprintf(msg, sizeof msg, "%s: warp failed: %s%s", o->in, cli_status_name(s),
                 s == EPR_ERR_W_SIGN ? " (the turn puts the horizon in view: use a smaller angle or a longer focal)" : "");
        return cli_fail_json(k_cmd, o->json, CLI_FAILED, cli_status_name(s), msg, NULL, NULL);
    }
    return CLI_OK;
}

int cmd_rotate(int argc, char **argv)
{
    rotate_opts o;
    rotate_doc d;
    int rc = parse_args(argc, argv, &o);

    if (rc != 0)
        return rc > 0 ? CLI_OK : CLI_BAD_INPUT;
    return cli_warp_command(k_cmd, o.in, o.out, o.fill, o.json, warp, &o, &d, write_rotate_json);
}
