/* epirect interpolate: frames of the fractional rotations M(s), s = 0..1
 * (property 3 of the paper: M(s) = K R(axis, s theta) K^-1, a
 * one-parameter group), each warped through the library's remap. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "image_warp.h"

#define MAX_STEPS 240

static const char k_cmd[] = "interpolate";

static const char k_help[] =
    "usage: epirect interpolate IN.png --focal PX [--roll DEG] [--pitch DEG] [--yaw DEG]\n"
    "                           --steps N [--fill V] -o DIR\n\n"
    "Write N+1 frames DIR/frame_000.png .. DIR/frame_NNN.png showing IN.png\n"
    "under the fractional rotations M(s) = K R(axis, s theta) K^-1 for\n"
    "s = k/N, k = 0..N (property 3 of the paper, epr_rotation_power): s = 0 is\n"
    "the input, s = 1 the full turn of `epirect rotate` with the same angles.\n"
    "Angles, K and the fill as in `epirect rotate --help`. DIR/frames.json\n"
    "lists s and M(s) of every frame. All frames are computed before DIR is\n"
    "touched, so a failed computation writes nothing; each file is written\n"
    "atomically, but a write error part way keeps the frames already written.\n\n"
    "  --steps N   number of intervals, 1..240 (N+1 frames)\n"
    "  -o DIR      output directory (created if missing)\n\n"
    "example (a smooth 10-degree pan in 20 steps):\n"
    "  epirect interpolate in.png --yaw 10 --focal 800 --steps 20 -o pan\n\n"
    "A turn that puts the horizon in view of a frame is a failed computation;\n"
    "a frame or frames.json that cannot be written is an output problem.\n";

typedef struct interp_opts {
    const char *in, *out;
    cli_turn turn;
    int fill, steps;
} interp_opts;

static int parse_args(int argc, char **argv, interp_opts *o)
{
    const cli_opt table[] = {
        {"-o", CLI_PATH, .dst = &o->out, .alias = "--output", .flags = CLI_REQUIRED, .meta = "DIR"},
        CLI_TURN_OPTIONS(o->turn),
        {"--steps", CLI_INT, .dst = &o->steps, .lo = 1, .hi = MAX_STEPS, .flags = CLI_REQUIRED,
         .meta = "N"},
        CLI_FILL_OPTION(o->fill),
        {0},
    };
    memset(o, 0, sizeof *o);
    return cli_parse_with_input(k_cmd, k_help, table, &o->in, NULL, argc, argv);
}

/* Everything the frames are made of: K, R, M(s) and the warped frames. */
typedef struct frames {
    int steps;
    epr_mat3 K, R, *Ms;
    cli_image *img;
} frames;

static void frames_free(frames *f)
{
    int k;
    if (f->img)
        for (k = 0; k <= f->steps; k++)
            cli_image_free(&f->img[k]);
    free(f->img);
    free(f->Ms);
}

static double frame_s(const frames *f, int k) { return (double)k / (double)f->steps; }

/* M(s) and the warp of every frame, in memory. 0, or an exit code
 * (reported). */
static int compute_frames(const interp_opts *o, const cli_image *src, frames *f)
{
    epr_mat3 M;
    epr_status s;
    int k;
    f->img = (cli_image *)calloc((size_t)f->steps + 1, sizeof *f->img);
    f->Ms = (epr_mat3 *)calloc((size_t)f->steps + 1, sizeof *f->Ms);
    if (!f->img || !f->Ms) {
        cli_error(k_cmd, "out of memory");
        return CLI_FAILED;
    }
    s = cli_turn_homography(&o->turn, src->w, src->h, &f->K, &f->R, &M);
    if (s < 0) {
        cli_error(k_cmd, "cannot form K R K^-1: %s", cli_status_name(s));
        return CLI_FAILED;
    }
    for (k = 0; k <= f->steps; k++) {
        s = epr_rotation_power(&M, &f->K, frame_s(f, k), &f->Ms[k]);
        if (s < 0) {
            cli_error(k_cmd, "M(%g) failed: %s", frame_s(f, k), cli_status_name(s));
            return CLI_FAILED;
        }
        s = cli_image_warp(src, &f->Ms[k], src->w, src->h, (unsigned)o->fill, &f->img[k], NULL);
        if (s < 0) {
            cli_error(k_cmd, "%s: warp of frame %d (s = %g) failed: %s%s", o->in, k, frame_s(f, k),
                      cli_status_name(s), s == EPR_ERR_W_SIGN ? " (the turn puts the horizon in view)" : "");
            return CLI_FAILED;
        }
    }
    return CLI_OK;
}

static void frame_name(char *buf, size_t len, int k)
{
    snprintf(buf, len, "frame_%03d.png", k);
}

static void write_frames_json(cli_json *j, const void *ctx)
{
    const frames *f = (const frames *)ctx;
    int k;
    cli_json_begin_object(j);
    cli_json_key(j, "K"); cli_json_numbers(j, f->K.m, 9);
    cli_json_key(j, "R"); cli_json_numbers(j, f->R.m, 9);
    cli_json_key(j, "frames");
    cli_json_begin_array(j);
    for (k = 0; k <= f->steps; k++) {
        char name[32];
        frame_name(name, sizeof name, k);
        cli_json_begin_object(j);
        cli_json_key(j, "file"); cli_json_string(j, name);
        cli_json_key(j, "s"); cli_json_number(j, frame_s(f, k));
        cli_json_key(j, "M"); cli_json_numbers(j, f->Ms[k].m, 9);
        cli_json_end_object(j);
    }
    cli_json_end_array(j);
    cli_json_end_object(j);
}

/* DIR/name written by save (a PNG or frames.json). 0, or -1 (reported). */
static int write_in_dir(const char *dir, const char *name, const frames *f, int k)
{
    char err[512];
    char *path = cli_path_join(dir, name);
    int bad = !path || (k >= 0 ? cli_png_save(path, &f->img[k], err, sizeof err)
                               : cli_json_write(path, write_frames_json, f, err, sizeof err)) != 0;
    if (bad) cli_error(k_cmd, "%s", path ? err : "out of memory");
    free(path);
    return bad ? -1 : 0;
}

/* DIR, its frames and frames.json. 0, or CLI_BAD_INPUT (reported): a write
 * failure is an output problem. */
static int write_frames(const char *dir, const frames *f)
{
    char err[512], name[32];
    int k;
    if (cli_make_dir(dir, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        return CLI_BAD_INPUT;
    }
    for (k = 0; k <= f->steps; k++) {
        frame_name(name, sizeof name, k);
        if (write_in_dir(dir, name, f, k) != 0) return CLI_BAD_INPUT;
    }
    return write_in_dir(dir, "frames.json", f, -1) != 0 ? CLI_BAD_INPUT : CLI_OK;
}

int cmd_interpolate(int argc, char **argv)
{
    interp_opts o;
    cli_image src;
    frames f;
    int rc = parse_args(argc, argv, &o);

    if (rc != 0)
        return rc > 0 ? CLI_OK : CLI_BAD_INPUT;
    if (cli_load_source(k_cmd, o.in, NULL, o.fill, NULL, &src) != 0)
        return CLI_BAD_INPUT;
    /* All frames live in memory until every warp has succeeded. */
    if ((double)src.h * (double)src.stride * (double)(o.steps + 1) > 2.0e9) {
        cli_error(k_cmd, "%s: %d frames of %dx%d would need over 2 GB; use fewer --steps",
                  o.in, o.steps + 1, src.w, src.h);
        cli_image_free(&src);
        return CLI_BAD_INPUT;
    }
    memset(&f, 0, sizeof f);
    f.steps = o.steps;
    rc = compute_frames(&o, &src, &f);
    cli_image_free(&src);
    if (rc == CLI_OK)
        rc = write_frames(o.out, &f);
    if (rc == CLI_OK)
        fprintf(stderr, "epirect interpolate: wrote %d frames to %s\n", o.steps + 1, o.out);
    frames_free(&f);
    return rc;
}
