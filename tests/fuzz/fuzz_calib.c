/* Fuzz target: the calibration YAML reader (tools/calib_io.c, OpenCV
 * FileStorage files, libyaml). The bytes are one to three files, split at
 * NUL bytes, parsed and merged as `--calib A B C` would. Properties (a
 * failure traps):
 *   - the same files read twice give the same status, message and values
 *     bit for bit;
 *   - a refusal is one line that starts with the name of one of the files;
 *   - what is accepted is finite: camera matrices upper triangular with
 *     K[8] = 1 and positive focal lengths where given, lenses of a known
 *     model with a valid field; the stereo rig of it is either refused
 *     with a one-line message naming what is missing or complete;
 *   - no leak (libyaml's documents are freed on every path). */
#define _POSIX_C_SOURCE 200809L
#include "fuzz_util.h"
#include "fuzz_file.h"
#include "calib_io.h"

#define MAX_PARTS 3

static const char *const part_name[MAX_PARTS] = {"a.yml", "b.yml", "c.yml"};

static int all_finite(const double *x, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

typedef struct outcome {
    int rc;
    char err[512];
    cli_calib c;
} outcome;

static void load(const uint8_t *data, size_t size, outcome *o)
{
    size_t start = 0, i;
    int k = 0;
    o->err[0] = '\0';
    cli_calib_init(&o->c);
    o->rc = 0;
    for (i = 0; i <= size && o->rc == 0; i++) {
        if (i < size && (data[i] != 0 || k == MAX_PARTS - 1)) continue;
        o->rc = cli_calib_parse((const char *)data + start, i - start, part_name[k], &o->c,
                                o->err, sizeof o->err);
        start = i + 1;
        k++;
    }
    if (o->rc == 0) o->rc = cli_calib_finish(&o->c, o->err, sizeof o->err);
}

static int same_values(const cli_calib *a, const cli_calib *b)
{
    return memcmp(a->K, b->K, sizeof a->K) == 0 && memcmp(&a->R, &b->R, sizeof a->R) == 0 &&
           memcmp(&a->T, &b->T, sizeof a->T) == 0 && a->have == b->have &&
           a->width == b->width && a->height == b->height &&
           a->lens[0].model == b->lens[0].model && a->lens[1].model == b->lens[1].model &&
           memcmp(a->lens[0].k, b->lens[0].k, sizeof a->lens[0].k) == 0 &&
           memcmp(a->lens[1].k, b->lens[1].k, sizeof a->lens[1].k) == 0;
}

static int names_a_file(const char *err)
{
    int k;
    for (k = 0; k < MAX_PARTS; k++) {
        size_t n = strlen(part_name[k]);
        if (strncmp(err, part_name[k], n) == 0 && err[n] == ':') return 1;
    }
    return 0;
}

static void check_camera(const epr_mat3 *K)
{
    const double *m = K->m;
    FUZZ_CHECK(all_finite(m, 9));
    FUZZ_CHECK(m[3] == 0.0 && m[6] == 0.0 && m[7] == 0.0 && m[8] == 1.0);
    FUZZ_CHECK(m[0] > 0.0 && m[4] > 0.0);
}

static void check_accepted(const cli_calib *c)
{
    epr_stereo_calib s;
    char err[512];
    int i, rc;
    if (c->have & CLI_CALIB_M1) check_camera(&c->K[0]);
    if (c->have & CLI_CALIB_M2) check_camera(&c->K[1]);
    if (c->have & CLI_CALIB_R) FUZZ_CHECK(all_finite(c->R.m, 9));
    if (c->have & CLI_CALIB_T) FUZZ_CHECK(all_finite(c->T.v, 3));
    for (i = 0; i < 2; i++) {
        const epr_lens *l = &c->lens[i];
        FUZZ_CHECK(l->model == EPR_LENS_NONE || l->model == EPR_LENS_BROWN ||
                   l->model == EPR_LENS_RATIONAL || l->model == EPR_LENS_FISHEYE);
        FUZZ_CHECK(all_finite(l->k, 8));
        if (l->model != EPR_LENS_NONE) FUZZ_CHECK(l->r_valid > 0.0 && l->r_valid <= EPR_LENS_R_MAX);
    }
    err[0] = '\0';
    rc = cli_calib_stereo(c, &s, err, sizeof err);
    if ((c->have & CLI_CALIB_STEREO) != CLI_CALIB_STEREO) FUZZ_CHECK(rc != 0);
    if (rc != 0) FUZZ_CHECK(fuzz_one_line(err));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static outcome a, b;   /* fuzz harness only: kept off the stack */
    if (size > 65536) return 0;
    load(data, size, &a);
    load(data, size, &b);
    FUZZ_CHECK(a.rc == b.rc && strcmp(a.err, b.err) == 0);
    if (a.rc != 0) {
        FUZZ_CHECK(a.rc == -1);
        FUZZ_CHECK(fuzz_one_line(a.err) && names_a_file(a.err));
        return 0;
    }
    FUZZ_CHECK(same_values(&a.c, &b.c));
    check_accepted(&a.c);
    return 0;
}
