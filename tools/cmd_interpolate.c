/* epirect interpolate: frames of the fractional rotations M(s), s = 0..1
 * (property 3 of the paper: M(s) = K R(axis, s theta) K^-1, a
 * one-parameter group), each warped through the library's remap. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "image_warp.h"

#define MAX_STEPS 240

static const char *k_help =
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
    "  epirect interpolate in.png --yaw 10 --focal 800 --steps 20 -o pan\n";

int cmd_interpolate(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    double roll = 0, pitch = 0, yaw = 0, focal = 0;
    long fill = 0, steps = 0;
    int have_focal = 0, i, k, rc = CLI_FAILED;
    cli_image src, *frames = NULL;
    epr_mat3 K, R, M, *Ms = NULL;
    epr_status s;
    char err[512];
    char *path = NULL;

    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int bad = 0;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(k_help, stdout);
            return CLI_OK;
        }
        if (a[0] != '-' || !strcmp(a, "-")) {
            if (in) {
                cli_error("interpolate", "unexpected argument '%s' (one input file)", a);
                return CLI_USAGE;
            }
            in = a;
            continue;
        }
        if (!v) {
            cli_error("interpolate", "option %s needs a value (see epirect interpolate --help)", a);
            return CLI_USAGE;
        }
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) out = v;
        else if (!strcmp(a, "--roll")) bad = cli_parse_double(v, &roll);
        else if (!strcmp(a, "--pitch")) bad = cli_parse_double(v, &pitch);
        else if (!strcmp(a, "--yaw")) bad = cli_parse_double(v, &yaw);
        else if (!strcmp(a, "--focal")) { bad = cli_parse_double(v, &focal) || !(focal > 0); have_focal = 1; }
        else if (!strcmp(a, "--steps")) bad = cli_parse_int(v, &steps) || steps < 1 || steps > MAX_STEPS;
        else if (!strcmp(a, "--fill")) bad = cli_parse_int(v, &fill) || fill < 0 || fill > 65535;
        else {
            cli_error("interpolate", "unknown option '%s' (see epirect interpolate --help)", a);
            return CLI_USAGE;
        }
        if (bad) {
            cli_error("interpolate", "bad value '%s' for %s", v, a);
            return CLI_USAGE;
        }
        i++;
    }
    if (!in || !out || !have_focal || steps < 1) {
        cli_error("interpolate", "%s (see epirect interpolate --help)",
                  !in ? "missing input IN.png" : !out ? "missing -o DIR"
                  : !have_focal ? "missing --focal PX" : "missing --steps N");
        return CLI_USAGE;
    }
    if (cli_png_load(in, &src, err, sizeof err) != 0) {
        cli_error("interpolate", "%s", err);
        return CLI_USAGE;
    }
    if (src.bitdepth == 8 && fill > 255) {
        cli_error("interpolate", "--fill %ld is above 255 for the 8-bit image %s", fill, in);
        cli_image_free(&src);
        return CLI_USAGE;
    }
    /* All frames live in memory until every warp has succeeded. */
    if ((double)src.h * (double)src.stride * (double)(steps + 1) > 2.0e9) {
        cli_error("interpolate", "%s: %ld frames of %dx%d would need over 2 GB; use fewer --steps",
                  in, steps + 1, src.w, src.h);
        cli_image_free(&src);
        return CLI_USAGE;
    }
    frames = (cli_image *)calloc((size_t)steps + 1, sizeof *frames);
    Ms = (epr_mat3 *)calloc((size_t)steps + 1, sizeof *Ms);
    if (!frames || !Ms) {
        cli_error("interpolate", "out of memory");
        goto done;
    }
    s = epr_intrinsics(focal, 0.5 * (src.w - 1), 0.5 * (src.h - 1), &K);
    if (s >= 0)
        s = cli_rotation_from_angles(roll, pitch, yaw, &R);
    if (s >= 0)
        s = epr_rotation_homography(&K, &R, &M);
    for (k = 0; k <= steps && s >= 0; k++) {
        s = epr_rotation_power(&M, &K, (double)k / (double)steps, &Ms[k]);
        if (s < 0) {
            cli_error("interpolate", "M(%g) failed: %s", (double)k / (double)steps, cli_status_name(s));
            goto done;
        }
        s = cli_image_warp(&src, &Ms[k], src.w, src.h, (unsigned)fill, &frames[k], NULL);
        if (s < 0) {
            cli_error("interpolate", "%s: warp of frame %d (s = %g) failed: %s%s", in, k,
                      (double)k / (double)steps, cli_status_name(s),
                      s == EPR_ERR_W_SIGN ? " (the turn puts the horizon in view)" : "");
            goto done;
        }
    }
    if (s < 0) {
        cli_error("interpolate", "cannot form K R K^-1: %s", cli_status_name(s));
        goto done;
    }

    if (cli_make_dir(out, err, sizeof err) != 0) {
        cli_error("interpolate", "%s", err);
        rc = CLI_USAGE;
        goto done;
    }
    for (k = 0; k <= steps; k++) {
        char name[32];
        snprintf(name, sizeof name, "frame_%03d.png", k);
        free(path);
        path = cli_path_join(out, name);
        if (!path || cli_png_save(path, &frames[k], err, sizeof err) != 0) {
            cli_error("interpolate", "%s", path ? err : "out of memory");
            rc = CLI_USAGE;
            goto done;
        }
    }
    {
        cli_atomic a;
        cli_json j;
        free(path);
        path = cli_path_join(out, "frames.json");
        if (!path || cli_atomic_open(&a, path, err, sizeof err) != 0) {
            cli_error("interpolate", "%s", path ? err : "out of memory");
            goto done;
        }
        cli_json_init(&j, a.f);
        cli_json_begin_object(&j);
        cli_json_key(&j, "K"); cli_json_numbers(&j, K.m, 9);
        cli_json_key(&j, "R"); cli_json_numbers(&j, R.m, 9);
        cli_json_key(&j, "frames");
        cli_json_begin_array(&j);
        for (k = 0; k <= steps; k++) {
            char name[32];
            snprintf(name, sizeof name, "frame_%03d.png", k);
            cli_json_begin_object(&j);
            cli_json_key(&j, "file"); cli_json_string(&j, name);
            cli_json_key(&j, "s"); cli_json_number(&j, (double)k / (double)steps);
            cli_json_key(&j, "M"); cli_json_numbers(&j, Ms[k].m, 9);
            cli_json_end_object(&j);
        }
        cli_json_end_array(&j);
        cli_json_end_object(&j);
        cli_json_finish(&j);
        if (cli_atomic_commit(&a, err, sizeof err) != 0) {
            cli_error("interpolate", "%s", err);
            goto done;
        }
    }
    fprintf(stderr, "epirect interpolate: wrote %ld frames to %s\n", steps + 1, out);
    rc = CLI_OK;

done:
    if (frames)
        for (k = 0; k <= steps; k++)
            cli_image_free(&frames[k]);
    free(frames);
    free(Ms);
    free(path);
    cli_image_free(&src);
    return rc;
}
