/* epirect warp: apply a homography to a PNG through the library's
 * fixed-point row-streaming remap (whole-frame driver). */
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "image_warp.h"

static const char k_cmd[] = "warp";

static const char k_help[] =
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
    "  -o OUT.png      output file (written atomically): .png, or .jpg/.jpeg\n"
    "                  (JPEG at quality 95, 8-bit gray or RGB only)\n\n"
    "example (shift right by 10.5 px and shrink by 2):\n"
    "  epirect warp in.png -H 0.5,0,10.5,0,0.5,0,0,0,1 -o out.png\n\n"
    "A homography that cannot be applied (singular, or the horizon is in view)\n"
    "is a failed computation.\n";

typedef struct warp_opts {
    const char *in, *out, *json;
    int fill, size[2], size_at;
    epr_mat3 H;
} warp_opts;

static int parse_args(int argc, char **argv, warp_opts *o)
{
    const cli_opt table[] = {
        {"-o", CLI_PATH, .dst = &o->out, .alias = "--output", .flags = CLI_REQUIRED, .meta = "OUT.png"},
        {"-H", CLI_LIST, .dst = o->H.m, .hi = 9, .flags = CLI_REQUIRED, .meta = "h11,...,h33",
         .expect = "nine finite numbers, comma separated"},
        {"--size", CLI_SIZE, .dst = o->size, .lo = 1, .hi = EPR_REMAP_MAX_DST_DIM, .seen = &o->size_at},
        CLI_FILL_OPTION(o->fill),
        {"--json", CLI_PATH, .dst = &o->json},
        {0},
    };
    memset(o, 0, sizeof *o);
    return cli_parse_with_input(k_cmd, k_help, table, &o->in, &o->json, argc, argv);
}

typedef struct warp_doc { const warp_opts *o; int w, h; cli_warp_stats st; } warp_doc;

static void write_warp_json(cli_json *j, const void *ctx)
{
    const warp_doc *d = (const warp_doc *)ctx;
    cli_json_begin_object(j);
    cli_json_key(j, "H"); cli_json_numbers(j, d->o->H.m, 9);
    cli_json_key(j, "size");
    cli_json_begin_array(j); cli_json_int(j, d->w); cli_json_int(j, d->h); cli_json_end_array(j);
    cli_json_key(j, "passes"); cli_json_int(j, d->st.passes);
    cli_json_key(j, "ring_rows"); cli_json_int(j, d->st.ring_rows);
    cli_json_key(j, "ring_bytes"); cli_json_int(j, (long long)d->st.ring_bytes);
    cli_json_key(j, "plan_bytes"); cli_json_int(j, (long long)d->st.plan_bytes);
    cli_json_end_object(j);
}

/* The checks of the source and output sizes, then the warp. */
static int warp(const void *opts, const cli_image *src, void *doc, cli_image *dst)
{
    const warp_opts *o = opts;
    warp_doc *d = doc;
    epr_status s;
    char msg[700];
    if (src->w > EPR_REMAP_MAX_SRC_DIM || src->h > EPR_REMAP_MAX_SRC_DIM) {
        snprintf(msg, sizeof msg, "%s: %dx%d is above the remap's %dx%d source limit", o->in, src->w,
                 src->h, EPR_REMAP_MAX_SRC_DIM, EPR_REMAP_MAX_SRC_DIM);
        return cli_fail_json(k_cmd, o->json, CLI_BAD_INPUT, "bad_input", msg, NULL, NULL);
    }
    d->w = o->size_at ? o->size[0] : src->w;
    d->h = o->size_at ? o->size[1] : src->h;
    if ((long)d->w * d->h > CLI_IMAGE_MAX_PIXELS) {
        snprintf(msg, sizeof msg, "%s: the %dx%d output is above the tool's image limit of %ld pixels "
                 "(e.g. 8192x4096)", o->in, d->w, d->h, (long)CLI_IMAGE_MAX_PIXELS);
        return cli_fail_json(k_cmd, o->json, CLI_BAD_INPUT, "bad_input", msg, NULL, NULL);
    }
    s = cli_image_warp(src, &o->H, d->w, d->h, (unsigned)o->fill, dst, &d->st);
    if (s < 0) {
        snprintf(msg, sizeof msg, "%s: warp failed: %s%s", o->in, cli_status_name(s),
                 s == EPR_ERR_W_SIGN ? " (H sends part of the output to infinity: the horizon is in view)"
                 : s == EPR_ERR_SINGULAR ? " (H is not invertible)" : "");
        return cli_fail_json(k_cmd, o->json, CLI_FAILED, cli_status_name(s), msg, NULL, NULL);
    }
    return CLI_OK;
}

int cmd_warp(int argc, char **argv)
{
    warp_opts o;
    warp_doc d;
    int rc = parse_args(argc, argv, &o);

    if (rc != 0)
        return rc > 0 ? CLI_OK : CLI_BAD_INPUT;
    d.o = &o;
    return cli_warp_command(k_cmd, o.in, o.out, o.fill, o.json, warp, &o, &d, write_warp_json);
}
