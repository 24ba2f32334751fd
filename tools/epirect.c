/* epirect — the host tool: subcommand dispatch, --help, --version.
 * Each subcommand parses its own options and prints its own --help. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include "cli.h"

typedef struct subcommand {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} subcommand;

static const subcommand k_commands[] = {
    {"rectify", cmd_rectify, "rectify a PNG pair from its matches (left.png, right.png, check.png)"},
    {"match", cmd_match, "match two PNG images: a match file of sub-pixel point pairs"},
    {"fundamental", cmd_fundamental, "estimate the fundamental matrix of a match file (JSON)"},
    {"warp", cmd_warp, "apply a homography to a PNG through the fixed-point remap"},
    {"rotate", cmd_rotate, "reproject a frame as if the camera turned about its optical centre"},
    {"undistort", cmd_undistort, "remove a camera's lens distortion (OpenCV calibration file)"},
    {"interpolate", cmd_interpolate, "frames of the fractional rotations M(s), s = 0..1"},
    {"synth", cmd_synth, "render a synthetic stereo pair with matches and ground truth"},
    {"bench", cmd_bench, "time F estimation, rectification and the remap (JSON)"},
    {"selftest", cmd_selftest, "quick sanity check of the library"},
};

static void usage(FILE *f)
{
    size_t i;
    fprintf(f,
            "usage: epirect <command> [options]   (epirect <command> --help for details)\n"
            "       epirect --help | --version\n\n"
            "Image reprojection and uncalibrated epipolar rectification.\n\n"
            "commands:\n");
    for (i = 0; i < sizeof k_commands / sizeof k_commands[0]; i++)
        fprintf(f, "  %-12s %s\n", k_commands[i].name, k_commands[i].summary);
    fprintf(f,
            "\nimages: PNG (8/16-bit gray, gray+alpha, RGB, RGBA) and, when built with\n"
            "libjpeg, JPEG (8-bit gray or RGB; CMYK refused), read by the file's\n"
            "signature, not its name. An output image's type follows its extension:\n"
            ".png, or .jpg/.jpeg (JPEG quality 95); other extensions are refused.\n"
            "EXIF orientation is ignored: pixels are used as stored; rotate the file\n"
            "first.\n"
            "\n%s\n%s\n"
            "example:\n"
            "  epirect synth -o demo && epirect rectify demo/left.png demo/right.png \\\n"
            "      --matches demo/matches.txt -o demo/out\n", cli_exit_help, cli_fail_json_help);
}

/* Every write to stdout reached it (a full disk or /dev/full included):
 * else a message and a non-zero exit, whatever the command said. */
static int stdout_closed(int rc)
{
    int bad = fflush(stdout) != 0 || ferror(stdout);
    if (fclose(stdout) != 0) bad = 1;
    if (!bad) return rc;
    if (rc != CLI_OK) return rc;   /* the command has reported its failure */
    fprintf(stderr, "epirect: standard output: write failed: %s\n", strerror(errno ? errno : EIO));
    return CLI_BAD_INPUT;
}

int main(int argc, char **argv)
{
    size_t i;
    if (argc < 2) {
        usage(stderr);
        return CLI_BAD_INPUT;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        /* "epirect help CMD" is the same as "epirect CMD --help". */
        if (!strcmp(argv[1], "help") && argc >= 3) {
            for (i = 0; i < sizeof k_commands / sizeof k_commands[0]; i++) {
                if (!strcmp(argv[2], k_commands[i].name)) {
                    char *sub[3];
                    sub[0] = argv[2];
                    sub[1] = (char *)"--help";
                    sub[2] = NULL;
                    return stdout_closed(k_commands[i].run(2, sub));
                }
            }
            fprintf(stderr, "epirect: unknown command '%s' (see epirect --help)\n", argv[2]);
            return CLI_BAD_INPUT;
        }
        usage(stdout);
        return stdout_closed(CLI_OK);
    }
    if (!strcmp(argv[1], "--version") || !strcmp(argv[1], "-V")) {
        printf("epirect %s\n", EPIRECT_VERSION_STRING);
        return stdout_closed(CLI_OK);
    }
    for (i = 0; i < sizeof k_commands / sizeof k_commands[0]; i++)
        if (!strcmp(argv[1], k_commands[i].name))
            return stdout_closed(k_commands[i].run(argc - 1, argv + 1));
    fprintf(stderr, "epirect: unknown command '%s' (see epirect --help)\n", argv[1]);
    return CLI_BAD_INPUT;
}
