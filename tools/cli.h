/* epirect CLI — shared pieces: subcommand entry points, a small JSON writer,
 * the strict match-file parser and argument helpers. Host only (stdio, heap
 * allowed here; the library in src/ has neither). */
#ifndef EPIRECT_CLI_H
#define EPIRECT_CLI_H

#include <stdio.h>
#include <stddef.h>
#include "epirect/epirect.h"

/* Exit codes of every subcommand. */
enum { CLI_OK = 0, CLI_USAGE = 1, CLI_FAILED = 2 };

/* Subcommands: argv[0] is the subcommand name. Each prints its own --help. */
int cmd_selftest(int argc, char **argv);
int cmd_fundamental(int argc, char **argv);
int cmd_rectify(int argc, char **argv);
int cmd_warp(int argc, char **argv);
int cmd_bench(int argc, char **argv);
int cmd_synth(int argc, char **argv);
int cmd_rotate(int argc, char **argv);
int cmd_interpolate(int argc, char **argv);

/* ---- JSON writer: streaming, comma/nesting handled for the caller. ---- */
#define CLI_JSON_MAX_DEPTH 32
typedef struct cli_json {
    FILE *f;
    int depth;
    int count[CLI_JSON_MAX_DEPTH];  /* members written at each level */
    int after_key;                  /* a key was just written */
} cli_json;

void cli_json_init(cli_json *j, FILE *f);
void cli_json_begin_object(cli_json *j);
void cli_json_end_object(cli_json *j);
void cli_json_begin_array(cli_json *j);
void cli_json_end_array(cli_json *j);
void cli_json_key(cli_json *j, const char *key);
void cli_json_string(cli_json *j, const char *s);   /* escaped */
void cli_json_number(cli_json *j, double v);        /* %.17g; NaN/Inf -> null */
void cli_json_int(cli_json *j, long long v);
void cli_json_bool(cli_json *j, int v);
void cli_json_null(cli_json *j);
void cli_json_numbers(cli_json *j, const double *v, size_t n);  /* array */
void cli_json_finish(cli_json *j);                  /* newline + flush */

/* ---- Match files: "x0 y0 x1 y1" per line, '#' comments and blank lines
 * ignored, anything else rejected with "FILE:LINE: reason" in err.
 * *out is malloc'ed (caller frees). Returns 0 or -1. ---- */
int cli_read_matches(const char *path, epr_match **out, size_t *n, char *err, size_t errlen);

/* ---- Argument helpers (return 0 on success, -1 with a message in err). ---- */
int cli_parse_double(const char *s, double *v);                 /* finite only */
int cli_parse_int(const char *s, long *v);
int cli_parse_size(const char *s, int *w, int *h);              /* "WxH" */
int cli_parse_doubles(const char *s, double *v, int n);         /* "a,b,c,..." exactly n */

/* Print "epirect <cmd>: <message>" to stderr. */
void cli_error(const char *cmd, const char *fmt, ...);

/* Status name for JSON ("ok", "too_few_inliers", ...). */
const char *cli_status_name(epr_status s);

/* ---- Additions (CLI owner): atomic output files and directories. ---- */

/* An output file written atomically: data goes to a temporary file in the
 * same directory, renamed over the target only by cli_atomic_commit, so a
 * failure never leaves a half-written file under the final name. */
typedef struct cli_atomic {
    FILE *f;              /* write here between open and commit/abort */
    char *path;           /* final name (malloc'ed) */
    char *tmp;            /* temporary name (malloc'ed) */
} cli_atomic;

/* Open a temporary file next to path (mode "wb"). Returns 0, or -1 with
 * "PATH: reason" in err. */
int cli_atomic_open(cli_atomic *a, const char *path, char *err, size_t errlen);
/* Flush, close and rename onto the final name. Returns 0, or -1 with a
 * message (the temporary file is removed then). Always releases a. */
int cli_atomic_commit(cli_atomic *a, char *err, size_t errlen);
/* Close and remove the temporary file; safe on a zeroed or released a. */
void cli_atomic_abort(cli_atomic *a);

/* A JSON destination: path NULL or "-" is stdout; a file is written
 * atomically (cli_atomic), committed by cli_json_out_close. */
typedef struct cli_json_out { FILE *f; cli_atomic a; int atomic; } cli_json_out;

/* 0, or -1 with a message in err. */
int cli_json_out_open(cli_json_out *o, const char *path, char *err, size_t errlen);

/* Flush stdout or commit the file: 0, or -1 with a message in err. */
int cli_json_out_close(cli_json_out *o, char *err, size_t errlen);

/* Create directory path if it does not exist (parent must exist). 0 if it
 * exists (as a directory) or was created; -1 with a message otherwise. */
int cli_make_dir(const char *path, char *err, size_t errlen);

/* Join dir and name with '/' into a malloc'ed string (NULL on OOM). */
char *cli_path_join(const char *dir, const char *name);

/* Match-file note: cli_read_matches also rejects a file with no match at
 * all ("FILE: no matches ..."), NUL bytes and lines over 4096 characters;
 * numbers must be finite decimals (no inf/nan/hex). */

/* Camera turn from angles in degrees, for rotate/interpolate:
 * R = Rz(roll) Rx(pitch) Ry(yaw) (right-handed, camera axes x right, y down,
 * z forward), applied to viewing directions, so M = K R K^-1 maps original
 * pixels to turned pixels. Seen on screen, a positive roll turns the
 * content clockwise, a positive pitch moves it up, a positive yaw moves it
 * right. Returns the library status. */
epr_status cli_rotation_from_angles(double roll_deg, double pitch_deg, double yaw_deg, epr_mat3 *R);

#endif
