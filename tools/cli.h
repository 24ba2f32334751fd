/* epirect CLI — shared pieces: subcommand entry points, the JSON writer,
 * the strict match-file parser and the argument parser. Host only (stdio, heap
 * allowed here; the library in src/ has neither). */
#ifndef EPIRECT_CLI_H
#define EPIRECT_CLI_H

#include <stdio.h>
#include <stddef.h>
#include "epirect/epirect.h"

/* Exit codes of every subcommand (cli_exit_help says them to the user):
 * 0 ok; 1 usage error, bad or unreadable input, unwritable output; 2 the
 * computation failed on valid input. */
enum { CLI_OK = 0, CLI_BAD_INPUT = 1, CLI_FAILED = 2 };

/* Subcommands: argv[0] is the subcommand name. Each prints its own --help. */
int cmd_selftest(int argc, char **argv);
int cmd_fundamental(int argc, char **argv);
int cmd_rectify(int argc, char **argv);
int cmd_warp(int argc, char **argv);
int cmd_bench(int argc, char **argv);
int cmd_synth(int argc, char **argv);
int cmd_rotate(int argc, char **argv);
int cmd_undistort(int argc, char **argv);
/* A copy of argv (free it) whose second "--calib" reads "--calib2", so a
 * one-value option table takes --calib FILE twice (cmd_undistort.c). */
char **cli_second_calib_argv(int argc, char **argv);
int cmd_interpolate(int argc, char **argv);
int cmd_match(int argc, char **argv);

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
void cli_json_flags(cli_json *j, const unsigned char *v, size_t n); /* [1,0,...] one line */
void cli_json_finish(cli_json *j);                  /* newline + flush */

/* ---- Match files: "x0 y0 x1 y1" per line, '#' comments and blank lines
 * ignored, anything else rejected with "FILE:LINE: reason" in err.
 * Also rejected: a file with no match at all ("FILE: no matches ..."), NUL
 * bytes, lines over 4096 characters; numbers must be finite decimals (no
 * inf/nan/hex). *out is malloc'ed (caller frees). Returns 0 or -1. ---- */
int cli_read_matches(const char *path, epr_match **out, size_t *n, char *err, size_t errlen);
/* The same, also rejecting the first match with a point outside a w x h
 * image (pixel centres at integers: x in [-0.5, w-0.5], y in [-0.5, h-0.5])
 * as "FILE:LINE: the left|right point (x, y) is outside the WxH image ...".
 * w or h <= 0: no size check (cli_read_matches). */
int cli_read_matches_in(const char *path, int w, int h, epr_match **out, size_t *n, char *err,
                        size_t errlen);

/* ---- Argument parser: every subcommand describes its options in a table
 * (cli_opt, ended by a zeroed entry) and calls cli_parse_args once.
 * Arguments are read left to right: "--help"/"-h" prints the help and
 * cli_exit_help; an option given twice keeps its last value; a word not
 * starting with '-' (or "-" alone) is positional. Values may start with
 * '-' ("--roll -3"). Errors are one line in msg:
 *   --threshold: expected a number > 0, got 'x'
 *   --seed needs a value / unknown option '--x' / --matches FILE is required */
typedef enum cli_kind {
    CLI_FLAG,     /* no value: *(int *)dst = ival */
    CLI_INT,      /* integer lo..hi -> int */
    CLI_LONG,     /* integer lo..hi -> long */
    CLI_UINT32,   /* integer lo..hi (at most 0..4294967295) -> uint32_t */
    CLI_DOUBLE,   /* finite number (no NaN/Inf) within the flags' bounds -> double */
    CLI_SIZE,     /* "WxH", each lo..hi -> int[2] {W, H} */
    CLI_STRING,   /* any text -> const char * */
    CLI_PATH,     /* a file or directory name -> const char * */
    CLI_LIST,     /* exactly hi comma-separated finite numbers -> double[hi] */
    CLI_CHOICE    /* one of the '|'-separated words in choices -> int (its index) */
} cli_kind;

/* cli_opt.flags: CLI_REQUIRED, and the bounds a CLI_DOUBLE checks
 * (x >= lo, x > lo, x <= hi, x < hi; none: any finite number). */
enum { CLI_REQUIRED = 1, CLI_GE = 2, CLI_GT = 4, CLI_LE = 8, CLI_LT = 16 };

typedef struct cli_opt {
    const char *name;      /* "--threshold" (NULL ends the table) */
    cli_kind kind;
    void *dst;             /* where the value goes (type: see cli_kind) */
    double lo, hi;         /* range (integers, sizes, doubles); CLI_LIST: count */
    unsigned flags;
    const char *meta;      /* "FILE", for "--matches FILE is required" */
    const char *alias;     /* another spelling ("-o" / "--output"), or NULL */
    const char *choices;   /* CLI_CHOICE: "sampson|vertical" */
    const char *expect;    /* what "expected ..." says, when not derived from the range */
    int ival;              /* CLI_FLAG: the value stored */
    int *seen;             /* NULL, or receives the argv index of the last use */
} cli_opt;

#define CLI_MAX_OPTS 32    /* entries of one table */

typedef struct cli_spec {
    const char *cmd;                 /* "rectify" */
    const char *help;                /* --help text (cli_exit_help follows it) */
    const cli_opt *opts;
    const char **pos;                /* positional arguments land here, in order */
    int min_pos, max_pos;
    const char *const *pos_names;    /* "input IN.png": "missing input IN.png" */
    int *npos;                       /* NULL, or receives how many came */
} cli_spec;

enum { CLI_HELP_SHOWN = 1 };

/* 0 parsed, CLI_HELP_SHOWN (help printed on stdout), or -1 with the
 * reason in msg. */
int cli_parse_args(const cli_spec *s, int argc, char **argv, char *msg, size_t len);
/* The same, printing the reason as "epirect CMD: reason" on stderr. */
int cli_parse_or_report(const cli_spec *s, int argc, char **argv);
/* cli_parse_args for a command with one input file (IN.png) into *in,
 * reporting a usage error with cli_fail_json (status usage_error) to *json,
 * the --json the table stores (json NULL: a command without --json). */
int cli_parse_with_input(const char *cmd, const char *help, const cli_opt *table, const char **in,
                         const char *const *json, int argc, char **argv);
/* The same parse after cli_parse_args failed, to learn where the failure
 * JSON goes: stores every value it can read and skips the rest (unknown
 * options, bad values, extra positionals, --help); checks nothing is
 * missing, prints nothing. */
void cli_parse_lenient(const cli_spec *s, int argc, char **argv);

/* The one text on exit codes, shown by `epirect --help` and every --help. */
extern const char cli_exit_help[];

/* The one rule on failure JSON, shown by `epirect --help`. */
extern const char cli_fail_json_help[];

/* Exit code of a failed library estimation: CLI_BAD_INPUT when the input
 * itself is short (too few matches), CLI_FAILED otherwise. */
int cli_exit_for(epr_status s);

/* The message of an estimation on the matches of path (n of them) that
 * failed with st, the same for every command:
 * "PATH: <status message> (N matches given)". */
void cli_fit_failure_message(char *buf, size_t len, const char *path, size_t n, epr_status st);

/* Value parsers (0, or -1 if s is not such a value). */
int cli_parse_double(const char *s, double *v);                 /* finite only */
int cli_parse_int(const char *s, long *v);
int cli_parse_size(const char *s, int *w, int *h);              /* "WxH", W, H >= 1 */
int cli_parse_doubles(const char *s, double *v, int n);         /* "a,b,c,..." exactly n */

/* Print "epirect <cmd>: <message>" to stderr. */
void cli_error(const char *cmd, const char *fmt, ...);

/* Status name for JSON ("ok", "too_few_inliers", ...). */
const char *cli_status_name(epr_status s);

/* ---- Atomic output files and directories. ---- */

/* An output file written atomically: data goes to a temporary file in the
 * same directory, renamed over the target only by cli_atomic_commit, so a
 * failure never leaves a half-written file under the final name. */
typedef struct cli_atomic {
    FILE *f;              /* write here between open and commit/abort */
    char *path;           /* final name (malloc'ed) */
    char *tmp;            /* temporary name (malloc'ed; NULL when writing through) */
    char *buf;            /* writing through: the data, kept in memory until commit */
    size_t len;
} cli_atomic;

/* Open a temporary file next to path (mode "wb"). A path that exists and is
 * a symlink, character device or FIFO is written through instead (renaming
 * over it would replace the link or device): the data is kept in memory and
 * written to the path itself on commit. A directory is refused. Returns 0,
 * or -1 with "PATH: reason" in err. */
int cli_atomic_open(cli_atomic *a, const char *path, char *err, size_t errlen);
/* Flush, close and rename onto the final name. Returns 0, or -1 with a
 * message (the temporary file is removed then). Always releases a. */
int cli_atomic_commit(cli_atomic *a, char *err, size_t errlen);
/* The two halves of commit: finish (flush, sync and close the temporary
 * file; 0 or -1 with a message, a released on failure) and then place it
 * (rename, or write through; always releases a). */
int cli_atomic_finish(cli_atomic *a, char *err, size_t errlen);
int cli_atomic_place(cli_atomic *a, char *err, size_t errlen);

/* Several finished temporaries renamed into place, all or none: a regular
 * file already at a final name is renamed aside first, and put back if any
 * later step fails (cli_swap_undo), removed once all succeeded
 * (cli_swap_keep). So a failed run leaves the earlier outputs as they were. */
#define CLI_SWAP_MAX 8
typedef struct cli_swap {
    int n;
    const char *tmp[CLI_SWAP_MAX], *fin[CLI_SWAP_MAX];
    char *bak[CLI_SWAP_MAX];
    int placed[CLI_SWAP_MAX];
} cli_swap;
/* 0, or -1 with a message in err (then everything is already undone). */
int cli_swap_in(cli_swap *s, int n, const char *const tmp[], const char *const fin[], char *err, size_t errlen);
void cli_swap_keep(cli_swap *s);
void cli_swap_undo(cli_swap *s);
/* 1 if path names a directory (input files are refused with that reason). */
int cli_is_directory(const char *path);
/* 0 if stdout took everything written to it, else -1 with a message. */
int cli_stdout_check(char *err, size_t errlen);
/* Close and remove the temporary file; safe on a zeroed or released a. */
void cli_atomic_abort(cli_atomic *a);

/* A JSON destination: path NULL or "-" is stdout; a file is written
 * atomically (cli_atomic), committed by cli_json_out_close. */
typedef struct cli_json_out { FILE *f; cli_atomic a; int atomic; } cli_json_out;

/* 0, or -1 with a message in err. */
int cli_json_out_open(cli_json_out *o, const char *path, char *err, size_t errlen);

/* Flush stdout or commit the file: 0, or -1 with a message in err. */
int cli_json_out_close(cli_json_out *o, char *err, size_t errlen);

/* Write one JSON document to path (NULL or "-": stdout; a file atomically):
 * body(j, ctx) writes the value, this function the final newline. 0, or -1
 * with a message in err. */
typedef void (*cli_json_body)(cli_json *j, const void *ctx);
int cli_json_write(const char *path, cli_json_body body, const void *ctx, char *err, size_t errlen);

/* The output of a warp command: the PNG img to png_path, then (json_path
 * not NULL) the JSON document body(ctx) to json_path. 0, or CLI_BAD_INPUT with
 * the reason reported as "epirect CMD: ..." (an unwritable output) and, for
 * an unwritable PNG, as failure JSON (io_error) to json_path. */
struct cli_image;
int cli_save_outputs(const char *cmd, const char *png_path, const struct cli_image *img,
                     const char *json_path, cli_json_body body, const void *ctx);

/* Report a failure: "epirect CMD: MSG" on stderr and, when json is not
 * NULL, {"status": STATUS, [extra_key: extra_value,] "message": MSG} written
 * to json ("-": stdout). extra_key may be NULL. Returns rc.
 * Where the failure JSON goes (cli_fail_json_help) is cli_fail_json_path. */
int cli_fail_json(const char *cmd, const char *json, int rc, const char *status, const char *msg,
                  const char *extra_key, const char *extra_value);

/* Where a failure's JSON goes: where the success JSON would have gone.
 * json (the --json FILE|- given, or NULL) if given; else stdout ("-") for a
 * command whose default output is JSON (json_by_default), else NULL (no
 * failure JSON: the command's main output is files). */
const char *cli_fail_json_path(const char *json, int json_by_default);

/* Create directory path if it does not exist (parent must exist). 0 if it
 * exists (as a directory) or was created; -1 with a message otherwise. */
int cli_make_dir(const char *path, char *err, size_t errlen);

/* Join dir and name with '/' into a malloc'ed string (NULL on OOM). */
char *cli_path_join(const char *dir, const char *name);

/* Camera turn from angles in degrees, for rotate/interpolate:
 * R = Rz(roll) Rx(pitch) Ry(yaw) (right-handed, camera axes x right, y down,
 * z forward), applied to viewing directions, so M = K R K^-1 maps original
 * pixels to turned pixels. Seen on screen, a positive roll turns the
 * content clockwise, a positive pitch moves it up, a positive yaw moves it
 * right. Returns the library status. */
epr_status cli_rotation_from_angles(double roll_deg, double pitch_deg, double yaw_deg, epr_mat3 *R);

/* A camera turn as rotate and interpolate take it: focal length (px) and
 * angles (degrees), principal point at the image centre. */
typedef struct cli_turn { double focal, roll, pitch, yaw; } cli_turn;

/* The parser table entry of --fill (a sample value, 0..65535; cli_load_source
 * checks it against the image's bit depth). */
#define CLI_FILL_OPTION(fill) {"--fill", CLI_INT, .dst = &(fill), .lo = 0, .hi = 65535}

/* The parser table entries of a turn t (--focal required). */
#define CLI_TURN_OPTIONS(t) \
    {"--focal", CLI_DOUBLE, .dst = &(t).focal, .flags = CLI_GT | CLI_REQUIRED, .meta = "PX"}, \
    {"--roll", CLI_DOUBLE, .dst = &(t).roll}, \
    {"--pitch", CLI_DOUBLE, .dst = &(t).pitch}, \
    {"--yaw", CLI_DOUBLE, .dst = &(t).yaw}

/* K = [f 0 cx; 0 f cy; 0 0 1] for a w x h image, R from the angles and
 * M = K R K^-1. Returns the library status. */
epr_status cli_turn_homography(const cli_turn *t, int w, int h, epr_mat3 *K, epr_mat3 *R,
                               epr_mat3 *M);

/* Load the image a warp reads (struct cli_image, png_io.h) and check that
 * fill fits its samples (at most 255 for 8 bits). out (may be NULL) is the
 * image the command will write: a file type that cannot be written is
 * refused first, before any work. 0, or -1 with the reason reported by
 * cli_fail_json (bad_input) to json (NULL: stderr only; the image is then
 * released). */
int cli_load_source(const char *cmd, const char *path, const char *out, int fill,
                    const char *json, struct cli_image *img);

/* One warp command's work: the source loaded (cli_load_source), turned
 * into dst by warp(opts, src, doc, dst) (0, or an exit code it has
 * reported), then dst and the JSON body(doc) saved (cli_save_outputs).
 * Returns the exit code; the images are released either way. */
typedef int (*cli_warp_step)(const void *opts, const struct cli_image *src, void *doc,
                             struct cli_image *dst);
int cli_warp_command(const char *cmd, const char *in, const char *out, int fill, const char *json,
                     cli_warp_step warp, const void *opts, void *doc, cli_json_body body);

/* ---- The matcher of `epirect match`, shared by rectify and bench. ---- */
typedef struct cli_match_params {
    int max;        /* features per image */
    int fast;       /* FAST threshold */
    double ratio;   /* ratio test of the descriptor matches */
    int refine;     /* template half-side of the pixel refinement, 0: off */
    double min_ncc; /* its normalised cross-correlation floor */
    double threshold; /* Sampson px of the final robust F */
    int coarse;     /* features per image of the first, coarse pass; 0: off */
    int refine_loose; /* epr_features_refine_config.loose */
    int guided_max; /* guided matches refined and fitted, spread; 0: all */
    int threads;    /* host threads (cli_thread.h); the output is the same for any */
} cli_match_params;

/* match's defaults: max 4000, fast 10, ratio 0.8, refine 8, min_ncc 0.8,
 * threshold 1, coarse 800, refine_loose 0, guided_max 900, threads
 * cli_thread_default(). */
void cli_match_params_default(cli_match_params *p);

typedef struct cli_match_result {
    epr_status st;                  /* of the last robust F (or the failure) */
    size_t features_left, features_right;
    size_t matches;                 /* descriptor matches (of the pass used) */
    int coarse;                     /* 1: the coarse pass's result, 0: the full pass's */
    size_t guided;                  /* guided matches: m[guided] */
    size_t inliers;                 /* of them, inliers of F (mask set) */
    size_t fit_inliers;             /* inliers of the fit at threshold (before the tight one) */
    epr_mat3 F;
    epr_features_support support;   /* of F by the descriptor matches (epr_features_verify) */
    epr_match *m;                   /* malloc'ed; cli_match_result_free */
    unsigned char *mask;
} cli_match_result;

/* Matches of the decoded pair im[0] (left), im[1] (right), names[] for the
 * messages. CLI_OK, or an exit code with the reason in err (r->st says the
 * status; nothing to free then). */
int cli_match_images(const struct cli_image *im[2], const char *const names[2],
                     const cli_match_params *p, cli_match_result *r, char *err, size_t errlen);
void cli_match_result_free(cli_match_result *r);

/* A buffer of bytes for a command to fill (cli_mem.c): on Linux, large
 * ones mapped with their pages provided at once; else malloc. NULL when
 * out of memory. Free it with cli_buf_free and the same size (NULL: no-op). */
void *cli_buf_alloc(size_t bytes);
void cli_buf_free(void *p, size_t bytes);

#endif
