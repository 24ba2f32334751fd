/* OpenCV FileStorage YAML calibration files (see calib_io.h). */
#include "calib_io.h"

#include "epirect/mat3.h"
#include "epirect/rotation.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if EPR_TOOL_YAML
#include <yaml.h>
#endif

#define K_MAX_BYTES (1L << 20)   /* a calibration file is a few kB */

static const char *const k_key_names[6] = {"M1", "D1", "M2", "D2", "R", "T"};

static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
    va_list ap;
    if (!err || errlen == 0) return;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

void cli_calib_init(cli_calib *out)
{
    int i;
    memset(out, 0, sizeof *out);
    out->model[0] = out->model[1] = -1;
    for (i = 0; i < 2; i++) (void)epr_lens_init(EPR_LENS_NONE, NULL, 0, &out->lens[i]);
}

#if EPR_TOOL_YAML

/* One parse: the document, the file name for messages, the output. */
typedef struct pctx {
    yaml_document_t *doc;
    const char *name;
    cli_calib *out;
    char *err;
    size_t errlen;
    int per_camera;   /* this file has camera_matrix: one camera's file */
    int cam;          /* which camera its per-camera keys fill (0 or 1) */
} pctx;

static int line_of(const yaml_node_t *n) { return (int)n->start_mark.line + 1; }

static int fail(pctx *c, const yaml_node_t *n, const char *fmt, const char *a)
{
    char what[200];
    snprintf(what, sizeof what, fmt, a);
    set_err(c->err, c->errlen, "%s:%d: %s", c->name, n ? line_of(n) : 1, what);
    return -1;
}

static const char *scalar(const yaml_node_t *n)
{
    return (n && n->type == YAML_SCALAR_NODE) ? (const char *)n->data.scalar.value : NULL;
}

static int parse_num(pctx *c, const yaml_node_t *n, const char *key, double *v)
{
    const char *s = scalar(n);
    char *end;
    if (!s) return fail(c, n, "%s: a number expected", key);
    errno = 0;
    *v = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !isfinite(*v))
        return fail(c, n, "%s: not a finite number", key);
    return 0;
}

/* Value of key k in mapping node m, or NULL. */
static yaml_node_t *lookup(pctx *c, const yaml_node_t *m, const char *k)
{
    yaml_node_pair_t *p;
    for (p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        const char *s = scalar(yaml_document_get_node(c->doc, p->key));
        if (s && strcmp(s, k) == 0) return yaml_document_get_node(c->doc, p->value);
    }
    return NULL;
}

static int parse_int(pctx *c, const yaml_node_t *n, const char *key, int lo, int hi, int *v)
{
    double d;
    if (parse_num(c, n, key, &d) != 0) return -1;
    if (d != floor(d) || d < lo || d > hi) return fail(c, n, "%s: an integer in range expected", key);
    *v = (int)d;
    return 0;
}

/* A matrix: !!opencv-matrix {rows, cols, dt, data} or a flat sequence.
 * Up to max values into v; *n their count. */
static int parse_matrix(pctx *c, const yaml_node_t *node, const char *key, double *v, int max, int *n)
{
    const yaml_node_t *data = node;
    int rows = -1, cols = -1;
    yaml_node_item_t *it;
    if (node->type == YAML_MAPPING_NODE) {
        const yaml_node_t *r = lookup(c, node, "rows"), *cl = lookup(c, node, "cols");
        data = lookup(c, node, "data");
        if (!r || !cl || !data) return fail(c, node, "%s: a matrix needs rows, cols and data", key);
        if (parse_int(c, r, key, 0, 64, &rows) != 0 || parse_int(c, cl, key, 0, 64, &cols) != 0) return -1;
    }
    if (data->type != YAML_SEQUENCE_NODE) return fail(c, data, "%s: data must be a sequence [...]", key);
    *n = 0;
    for (it = data->data.sequence.items.start; it < data->data.sequence.items.top; it++) {
        if (*n >= max) return fail(c, data, "%s: too many values", key);
        if (parse_num(c, yaml_document_get_node(c->doc, *it), key, &v[*n]) != 0) return -1;
        (*n)++;
    }
    if (rows >= 0 && rows * cols != *n) {
        char m[64];
        snprintf(m, sizeof m, "%%s: rows x cols = %d but data has %d values", rows * cols, *n);
        return fail(c, data, m, key);
    }
    return 0;
}

/* Record that key bit b was found; a key given in two files is an error. */
static int claim(pctx *c, const yaml_node_t *n, unsigned b, int idx)
{
    if (c->out->have & b) {
        char m[300];
        snprintf(m, sizeof m, "%%s given twice (also in %s)", c->out->key_file[idx]);
        return fail(c, n, m, k_key_names[idx]);
    }
    c->out->have |= b;
    c->out->key_file[idx] = c->name;
    return 0;
}

static int parse_camera_matrix(pctx *c, const yaml_node_t *v, int cam)
{
    double m[64];
    int n, i;
    const char *key = cam ? "M2" : "M1";
    if (parse_matrix(c, v, key, m, 64, &n) != 0) return -1;
    if (n != 9) return fail(c, v, "%s: a 3x3 matrix expected", key);
    for (i = 0; i < 9; i++) c->out->K[cam].m[i] = m[i];
    if (m[3] != 0.0 || m[6] != 0.0 || m[7] != 0.0 || m[8] != 1.0 || !(m[0] > 0.0) || !(m[4] > 0.0))
        return fail(c, v, "%s: not a camera matrix [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0", key);
    return claim(c, v, cam ? CLI_CALIB_M2 : CLI_CALIB_M1, cam ? 2 : 0);
}

static int parse_distortion(pctx *c, const yaml_node_t *v, int cam)
{
    double m[64];
    int n, i;
    const char *key = cam ? "D2" : "D1";
    if (parse_matrix(c, v, key, m, 64, &n) != 0) return -1;
    if (n != 4 && n != 5 && n != 8) {
        char s[160];
        snprintf(s, sizeof s, "%%s: %d coefficients; supported: 4 or 5 (plumb bob), 8 (rational), 4 (fisheye)", n);
        return fail(c, v, s, key);
    }
    for (i = 0; i < n; i++) c->out->d[cam][i] = m[i];
    c->out->nd[cam] = n;
    c->out->d_line[cam] = line_of(v);
    c->out->d_file[cam] = c->name;
    return claim(c, v, cam ? CLI_CALIB_D2 : CLI_CALIB_D1, cam ? 3 : 1);
}

static int parse_RT(pctx *c, const yaml_node_t *v, int isT)
{
    double m[64];
    int n, i;
    if (parse_matrix(c, v, isT ? "T" : "R", m, 64, &n) != 0) return -1;
    if (n != (isT ? 3 : 9)) return fail(c, v, "%s: wrong size", isT ? "T (3 values expected)" : "R (3x3 expected)");
    for (i = 0; i < n; i++) {
        if (isT) c->out->T.v[i] = m[i];
        else c->out->R.m[i] = m[i];
    }
    return claim(c, v, isT ? CLI_CALIB_T : CLI_CALIB_R, isT ? 5 : 4);
}

static int set_model(pctx *c, const yaml_node_t *v, int cam, int m)
{
    if (c->out->model[cam] >= 0 && c->out->model[cam] != m)
        return fail(c, v, "%s: differs from another file's", "distortion_model");
    c->out->model[cam] = m;
    c->out->model_line[cam] = line_of(v);
    return 0;
}

static int parse_model(pctx *c, const yaml_node_t *v)
{
    const char *s = scalar(v);
    int m = -1;
    if (!s) return fail(c, v, "%s: a name expected", "distortion_model");
    if (strcmp(s, "fisheye") == 0 || strcmp(s, "equidistant") == 0) m = EPR_LENS_FISHEYE;
    else if (strcmp(s, "plumb_bob") == 0 || strcmp(s, "radtan") == 0) m = EPR_LENS_BROWN;
    else if (strcmp(s, "rational_polynomial") == 0) m = EPR_LENS_RATIONAL;
    else {
        char shown[61];
        size_t i;
        for (i = 0; i < sizeof shown - 1 && s[i]; i++) {   /* one line: control bytes shown as '?' */
            char ch = s[i];
            if ((unsigned char)ch < 0x20 || ch == 0x7f) ch = '?';
            shown[i] = ch;
        }
        shown[i] = '\0';
        return fail(c, v, "distortion_model: unknown model '%s' (fisheye, equidistant, plumb_bob, radtan, rational_polynomial)", shown);
    }
    if (c->per_camera) return set_model(c, v, c->cam, m);
    if (set_model(c, v, 0, m) != 0) return -1;
    return set_model(c, v, 1, m);
}

/* A rotation by the library's own test (epr_rotation_axis_angle: R^T R = I
 * and det +1 to 1e-6), the one epr_stereo_rectify applies to the rig. */
static int is_rotation(const double *r)
{
    epr_mat3 R;
    epr_vec3 axis;
    double theta;
    memcpy(R.m, r, sizeof R.m);
    return epr_rotation_axis_angle(&R, &axis, &theta) == EPR_OK;
}

/* ROS rectification_matrix (isP 0, 3x3 rotation) or projection_matrix
 * (isP 1, 3x4 K'[I | t]) of this file's camera. */
static int parse_ros(pctx *c, const yaml_node_t *v, int isP)
{
    double m[64];
    int n, i, cam = c->cam;
    const char *key = isP ? "projection_matrix" : "rectification_matrix";
    if (parse_matrix(c, v, key, m, 64, &n) != 0) return -1;
    if (n != (isP ? 12 : 9)) return fail(c, v, "%s: wrong size", isP ? "projection_matrix (3x4 expected)" : "rectification_matrix (3x3 expected)");
    if (!isP && !is_rotation(m)) return fail(c, v, "%s: not a rotation", key);
    if (isP && (m[4] != 0.0 || m[8] != 0.0 || m[9] != 0.0 || m[10] != 1.0 || !(m[0] > 0.0) || !(m[5] > 0.0)))
        return fail(c, v, "%s: not of the form [fx' s cx' Tx; 0 fy' cy' Ty; 0 0 1 Tz]", key);
    if (c->out->ros[cam] & (isP ? 2u : 1u)) return fail(c, v, "%s given twice", key);
    for (i = 0; i < n; i++) (isP ? c->out->proj[cam] : c->out->rect[cam])[i] = m[i];
    c->out->ros[cam] |= isP ? 2u : 1u;
    if (isP) c->out->ros_line[cam] = line_of(v);
    return 0;
}

/* One top-level key. */
static int parse_key(pctx *c, const char *k, const yaml_node_t *v)
{
    if (strcmp(k, "camera_matrix") == 0) return parse_camera_matrix(c, v, c->cam);
    if (strcmp(k, "distortion_coefficients") == 0) return parse_distortion(c, v, c->cam);
    if (c->per_camera && strcmp(k, "rectification_matrix") == 0) return parse_ros(c, v, 0);
    if (c->per_camera && strcmp(k, "projection_matrix") == 0) return parse_ros(c, v, 1);
    if (strcmp(k, "M1") == 0) return parse_camera_matrix(c, v, 0);
    if (strcmp(k, "M2") == 0) return parse_camera_matrix(c, v, 1);
    if (strcmp(k, "D1") == 0) return parse_distortion(c, v, 0);
    if (strcmp(k, "D2") == 0) return parse_distortion(c, v, 1);
    if (strcmp(k, "R") == 0) return parse_RT(c, v, 0);
    if (strcmp(k, "T") == 0) return parse_RT(c, v, 1);
    if (strcmp(k, "distortion_model") == 0) return parse_model(c, v);
    if (strcmp(k, "image_width") == 0) return parse_int(c, v, k, 1, 1000000, &c->out->width);
    if (strcmp(k, "image_height") == 0) return parse_int(c, v, k, 1, 1000000, &c->out->height);
    return 0;   /* R1, R2, P1, P2, Q, E, F, calibration_time, ...: not needed */
}

static int walk(pctx *c)
{
    yaml_node_t *root = yaml_document_get_root_node(c->doc);
    yaml_node_pair_t *p;
    if (!root) return fail(c, NULL, "%s", "no YAML document (empty file?)");
    if (root->type != YAML_MAPPING_NODE) return fail(c, root, "%s", "the top level must be a mapping of keys (M1: ..., D1: ...)");
    c->per_camera = lookup(c, root, "camera_matrix") != NULL;
    c->cam = 0;
    if (c->per_camera) {
        if (c->out->ncam_files >= 2)
            return fail(c, root, "%s", "a third one-camera file (camera_matrix): a rig has two cameras");
        c->cam = c->out->ncam_files++;
        c->out->cam_file[c->cam] = c->name;
    }
    for (p = root->data.mapping.pairs.start; p < root->data.mapping.pairs.top; p++) {
        yaml_node_t *kn = yaml_document_get_node(c->doc, p->key), *vn = yaml_document_get_node(c->doc, p->value);
        const char *k = scalar(kn);
        if (!k) return fail(c, kn, "%s", "a key must be a plain name");
        if (!vn) return fail(c, kn, "%s: no value", k);
        if (parse_key(c, k, vn) != 0) return -1;
    }
    return 0;
}

int cli_calib_parse(const char *text, size_t len, const char *name, cli_calib *out, char *err,
                    size_t errlen)
{
    yaml_parser_t parser;
    yaml_document_t doc;
    unsigned char *buf;
    pctx c;
    int rc;
    if ((long)len > K_MAX_BYTES) {
        set_err(err, errlen, "%s:1: file too large for a calibration (over 1 MiB)", name);
        return -1;
    }
    buf = malloc(len + 1);
    if (!buf) {
        set_err(err, errlen, "%s:1: out of memory", name);
        return -1;
    }
    memcpy(buf, text, len);
    buf[len] = '\0';
    /* OpenCV's "%YAML:1.0" is not a valid directive: read it as a comment
     * (same length, so every line number stays the file's). */
    if (len >= 6 && memcmp(buf, "%YAML:", 6) == 0) buf[0] = '#';
    if (!yaml_parser_initialize(&parser)) {
        free(buf);
        set_err(err, errlen, "%s:1: cannot initialise the YAML parser", name);
        return -1;
    }
    yaml_parser_set_input_string(&parser, buf, len);
    if (!yaml_parser_load(&parser, &doc)) {
        set_err(err, errlen, "%s:%d: YAML error: %s%s%s", name, (int)parser.problem_mark.line + 1,
                parser.problem ? parser.problem : "malformed", parser.context ? " " : "",
                parser.context ? parser.context : "");
        yaml_parser_delete(&parser);
        free(buf);
        return -1;
    }
    c.doc = &doc;
    c.name = name;
    c.out = out;
    c.err = err;
    c.errlen = errlen;
    rc = walk(&c);
    yaml_document_delete(&doc);
    yaml_parser_delete(&parser);
    free(buf);
    return rc;
}

#else  /* no libyaml */

int cli_calib_parse(const char *text, size_t len, const char *name, cli_calib *out, char *err,
                    size_t errlen)
{
    (void)text; (void)len; (void)out;
    set_err(err, errlen, "%s: cannot read calibration files: built without YAML support "
            "(rebuild with libyaml, -Dyaml=enabled)", name);
    return 1;
}

#endif

/* Model of camera cam's coefficients: the distortion_model key, else by count. */
static int build_lens(cli_calib *c, int cam, char *err, size_t errlen)
{
    int n = c->nd[cam], m = c->model[cam];
    const char *key = cam ? "D2" : "D1";
    epr_status st;
    if (n == 0) return 0;
    if (m < 0) m = n == 8 ? EPR_LENS_RATIONAL : EPR_LENS_BROWN;
    if ((m == EPR_LENS_FISHEYE && n != 4) || (m == EPR_LENS_RATIONAL && n != 8) ||
        (m == EPR_LENS_BROWN && n != 4 && n != 5)) {
        set_err(err, errlen, "%s:%d: %s: %d coefficients do not fit distortion_model (line %d)",
                c->d_file[cam], c->d_line[cam], key, n, c->model_line[cam]);
        return -1;
    }
    st = epr_lens_init((epr_lens_model)m, c->d[cam], n, &c->lens[cam]);
    if (st != EPR_OK) {
        const char *msg = "invalid";
        (void)epr_status_message(st, &msg);
        set_err(err, errlen, "%s:%d: %s: lens refused: %s", c->d_file[cam], c->d_line[cam], key, msg);
        return -1;
    }
    return 0;
}

/* t of P = K'[I | t] by back-substitution (K' upper triangular). */
static void ros_translation(const double *P, double t[3])
{
    t[2] = P[11];
    t[1] = (P[7] - P[6] * t[2]) / P[5];
    t[0] = (P[3] - P[1] * t[1] - P[2] * t[2]) / P[0];
}

/* R, T of a rig given as two ROS camera_info files (see calib_io.h). */
static int derive_rig(cli_calib *c, char *err, size_t errlen)
{
    epr_mat3 R1, R2, R2t;
    epr_vec3 d;
    double t1[3], t2[3];
    int i;
    if ((c->have & (CLI_CALIB_R | CLI_CALIB_T)) || c->ros[0] != 3u || c->ros[1] != 3u) return 0;
    ros_translation(c->proj[0], t1);
    ros_translation(c->proj[1], t2);
    for (i = 0; i < 3; i++) d.v[i] = t2[i] - t1[i];
    if (!(d.v[0] * d.v[0] + d.v[1] * d.v[1] + d.v[2] * d.v[2] > 0.0)) {
        set_err(err, errlen, "%s:%d: projection_matrix: the two cameras' P give no baseline (same Tx, Ty, Tz: "
                "monocular calibrations?); give the rig's R and T in another file",
                c->cam_file[1], c->ros_line[1]);
        return -1;
    }
    for (i = 0; i < 9; i++) {
        R1.m[i] = c->rect[0][i];
        R2.m[i] = c->rect[1][i];
    }
    epr_mat3_transpose(&R2, &R2t);
    epr_mat3_mul(&R2t, &R1, &c->R);
    epr_mat3_apply(&R2t, &d, &c->T);
    c->have |= CLI_CALIB_R | CLI_CALIB_T;
    c->key_file[4] = c->key_file[5] = c->cam_file[1];
    return 0;
}

int cli_calib_finish(cli_calib *out, char *err, size_t errlen)
{
    if (build_lens(out, 0, err, errlen) != 0) return -1;
    if (build_lens(out, 1, err, errlen) != 0) return -1;
    return derive_rig(out, err, errlen);
}

/* Whole file into memory (at most K_MAX_BYTES + 1 bytes read). */
static char *read_file(const char *path, size_t *len, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    size_t got;
    if (!f) {
        set_err(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    buf = malloc((size_t)K_MAX_BYTES + 2);
    if (!buf) {
        fclose(f);
        set_err(err, errlen, "%s: out of memory", path);
        return NULL;
    }
    got = fread(buf, 1, (size_t)K_MAX_BYTES + 1, f);
    if (ferror(f)) {
        set_err(err, errlen, "%s: read error", path);
        fclose(f);
        free(buf);
        return NULL;
    }
    fclose(f);
    *len = got;
    return buf;
}

int cli_calib_load(const char *const paths[], int n, cli_calib *out, char *err, size_t errlen)
{
    int i;
    if (n < 1 || n > CLI_CALIB_MAX_FILES) {
        set_err(err, errlen, "calibration: 1 to %d files expected", CLI_CALIB_MAX_FILES);
        return -1;
    }
    cli_calib_init(out);
    for (i = 0; i < n; i++) {
        size_t len = 0;
        char *text = read_file(paths[i], &len, err, errlen);
        int rc;
        if (!text) return -1;
        rc = cli_calib_parse(text, len, paths[i], out, err, errlen);
        free(text);
        if (rc != 0) return rc;
    }
    return cli_calib_finish(out, err, errlen);
}

int cli_calib_stereo(const cli_calib *c, epr_stereo_calib *s, char *err, size_t errlen)
{
    char missing[64] = "";
    size_t used = 0;
    int i;
    for (i = 0; i < 6; i++)
        if (!(c->have & (1u << i)))
            used += (size_t)snprintf(missing + used, sizeof missing - used, "%s%s", used ? " " : "",
                                     k_key_names[i]);
    if (missing[0]) {
        set_err(err, errlen, "calibration: missing %s (a stereo rig needs M1 D1 M2 D2 R T)", missing);
        return -1;
    }
    s->K0 = c->K[0];
    s->K1 = c->K[1];
    s->lens0 = c->lens[0];
    s->lens1 = c->lens[1];
    s->R = c->R;
    s->T = c->T;
    return 0;
}
