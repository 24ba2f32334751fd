/* Calibration files for the CLI: OpenCV FileStorage YAML as the
 * stereo_calib sample writes it (intrinsics.yml: M1 D1 M2 D2;
 * extrinsics.yml: R T, X_right = R X_left + T), parsed with libyaml.
 *
 * Accepted: the non-standard first line `%YAML:1.0` (read as a comment, so
 * line numbers stay those of the file); matrices as `!!opencv-matrix`
 * mappings {rows, cols, dt, data: [...]} or plain sequences; the
 * single-camera sample's camera_matrix / distortion_coefficients (camera 1
 * = M1 / D1) and image_width / image_height. Keys OpenCV also writes (R1,
 * R2, P1, P2, Q, E, F, ...) are ignored. The lens model: a top-level
 * `distortion_model:` key (fisheye or equidistant: Kannala-Brandt with 4
 * coefficients; plumb_bob or radtan: 4 or 5; rational_polynomial: 8), else
 * by the number of coefficients (4 or 5: plumb bob, 8: rational). Several
 * files merge; a key given in two files is an error.
 *
 * Per-camera files (a `camera_matrix` key: OpenCV's single-camera sample or
 * ROS camera_info YAML, one file per camera) fill camera 1, then camera 2,
 * in the order given; their distortion_model is that camera's. When no file
 * gives R or T and both per-camera files carry ROS's rectification_matrix
 * (R_i: camera i -> rectified frame) and projection_matrix
 * (P_i = K'_i [I | t_i], t_i in the common rectified frame), the rig is
 * derived from them: R = R_2^T R_1, T = R_2^T (t_2 - t_1). A rig without a
 * baseline there (t_1 = t_2, as a monocular calibration writes) is refused.
 *
 * Every error is one line "FILE:LINE: what" (LINE of the offending node or
 * of libyaml's problem), never a crash; on error *out is unspecified.
 */
#ifndef EPIRECT_CALIB_IO_H
#define EPIRECT_CALIB_IO_H

#include <stddef.h>
#include "epirect/stereo.h"

#define CLI_CALIB_M1 0x01u
#define CLI_CALIB_D1 0x02u
#define CLI_CALIB_M2 0x04u
#define CLI_CALIB_D2 0x08u
#define CLI_CALIB_R  0x10u
#define CLI_CALIB_T  0x20u
#define CLI_CALIB_STEREO 0x3fu
#define CLI_CALIB_MAX_FILES 8

typedef struct cli_calib {
    epr_mat3 K[2];         /* M1, M2 */
    epr_lens lens[2];      /* D1, D2 (EPR_LENS_NONE when absent) */
    epr_mat3 R;
    epr_vec3 T;
    unsigned have;         /* CLI_CALIB_* bits of the keys found */
    int width, height;     /* image_width / image_height, 0 if absent */
    /* internal: raw coefficients until the model is known */
    double d[2][8];
    int nd[2];
    int model[2];          /* -1 unknown, else an epr_lens_model */
    int model_line[2];
    int ncam_files;        /* per-camera files read so far */
    double rect[2][9], proj[2][12];  /* ROS rectification_matrix, projection_matrix */
    unsigned ros[2];       /* bit 1: rect found, bit 2: proj found */
    int ros_line[2];
    const char *cam_file[2];
    int d_line[2];
    const char *key_file[6];
    const char *d_file[2];
} cli_calib;

/* Load and merge n (1..CLI_CALIB_MAX_FILES) files into *out. Returns 0,
 * or -1 with the message in err. 1 when the tool was built without libyaml
 * (message says so). */
int cli_calib_load(const char *const paths[], int n, cli_calib *out, char *err, size_t errlen);

/* The same for text already in memory (the fuzz target's entry): start
 * with cli_calib_init, parse each buffer (name is used in messages), then
 * cli_calib_finish builds the lenses. */
void cli_calib_init(cli_calib *out);
int cli_calib_parse(const char *text, size_t len, const char *name, cli_calib *out, char *err,
                    size_t errlen);
int cli_calib_finish(cli_calib *out, char *err, size_t errlen);

/* The stereo rig of a merged calibration: M1 D1 M2 D2 R T all required
 * (a missing key is named in err). */
int cli_calib_stereo(const cli_calib *c, epr_stereo_calib *s, char *err, size_t errlen);

#endif
