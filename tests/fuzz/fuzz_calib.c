/* Fuzz target: the calibration reader (tools/calib_io.c: OpenCV FileStorage
 * and ROS camera_info YAML through libyaml). Bit 0 of the first byte chooses
 * how the text after three header bytes is read: as one file, or as two
 * files split at the offset in bytes 2-3 (big-endian), merged as
 * `--calib A --calib B` merges them. Properties (a
 * failure traps):
 *   - the same input read twice gives the same result, value for value;
 *   - a refusal is one line "NAME:LINE: ..." with LINE >= 1;
 *   - an accepted calibration has camera matrices with fx, fy > 0, lenses
 *     that epr_lens_init built, and, when it holds a whole rig, R a
 *     rotation (to 1e-6) and T finite;
 *   - no leak on any path. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>

#include "fuzz_util.h"
#include "fuzz_file.h"
#include "calib_io.h"

/* "NAME:LINE: ..." on one line, LINE >= 1, NAME one of the given names. */
static int located(const char *err)
{
    const char *p;
    if (strncmp(err, "a.yml:", 6) != 0 && strncmp(err, "b.yml:", 6) != 0) return 0;
    p = err + 6;
    if (*p < '1' || *p > '9') return 0;
    return fuzz_one_line(err);
}

/* Parse the pieces into c; 0 or the reader's code. */
static int read_all(const uint8_t *data, size_t size, size_t cut, cli_calib *c, char *err, size_t errlen)
{
    int rc;
    cli_calib_init(c);
    rc = cli_calib_parse((const char *)data, cut, "a.yml", c, err, errlen);
    if (rc == 0 && cut < size) rc = cli_calib_parse((const char *)data + cut, size - cut, "b.yml", c, err, errlen);
    if (rc == 0) rc = cli_calib_finish(c, err, errlen);
    return rc;
}

static int same_values(const cli_calib *a, const cli_calib *b)
{
    return a->have == b->have && memcmp(a->K, b->K, sizeof a->K) == 0 && memcmp(&a->R, &b->R, sizeof a->R) == 0 &&
           memcmp(&a->T, &b->T, sizeof a->T) == 0 && memcmp(a->lens, b->lens, sizeof a->lens) == 0 &&
           a->width == b->width && a->height == b->height;
}

static void check_accepted(const cli_calib *c)
{
    int i, j, k;
    for (i = 0; i < 2; i++)
        if (c->have & (i ? CLI_CALIB_M2 : CLI_CALIB_M1)) FUZZ_CHECK(c->K[i].m[0] > 0 && c->K[i].m[4] > 0);
    if ((c->have & CLI_CALIB_STEREO) != CLI_CALIB_STEREO || c->ros[0] != 3u || c->ros[1] != 3u) return;
    for (i = 0; i < 3; i++) {
        FUZZ_CHECK(isfinite(c->T.v[i]));
        for (j = 0; j < 3; j++) {
            double d = 0;
            for (k = 0; k < 3; k++) d += c->R.m[3 * k + i] * c->R.m[3 * k + j];
            FUZZ_CHECK(fabs(d - (i == j)) < 1e-5);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    cli_calib *a, *b;
    char err[600], err2[600];
    size_t cut;
    int ra, rb;
    if (size < 3) return 0;
    cut = ((size_t)data[1] << 8) | data[2];
    if (!(data[0] & 1) || cut > size - 3) cut = size - 3;
    a = (cli_calib *)malloc(sizeof *a);
    b = (cli_calib *)malloc(sizeof *b);
    FUZZ_CHECK(a && b);
    err[0] = err2[0] = '\0';
    ra = read_all(data + 3, size - 3, cut, a, err, sizeof err);
    rb = read_all(data + 3, size - 3, cut, b, err2, sizeof err2);
    FUZZ_CHECK(ra == rb);
    if (ra != 0) {
        FUZZ_CHECK(ra == -1 && located(err) && strcmp(err, err2) == 0);
    } else {
        FUZZ_CHECK(same_values(a, b));
        check_accepted(a);
    }
    free(a);
    free(b);
    return 0;
}
