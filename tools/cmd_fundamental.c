/* epirect fundamental: a match file -> the fundamental matrix, its inliers
 * and epipoles as one JSON object (robust MSAC by default, or the plain
 * 8-point / 7-point solvers for comparison). */
#include "cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char k_cmd[] = "fundamental";

static void usage(FILE *f)
{
    fprintf(f,
        "usage: epirect fundamental --matches FILE [options] [--json FILE|-]\n"
        "\n"
        "Fundamental matrix of point matches (x0 y0 x1 y1 per line, left image first;\n"
        "'#' comments and blank lines ignored). Prints one JSON object:\n"
        "  status         \"ok\", or the name of the failure (then also \"message\")\n"
        "  method         ransac, 8point or 7point\n"
        "  F              9 numbers, row-major, x1^T F x0 = 0 (x0 left, x1 right),\n"
        "                 unit Frobenius norm, rank 2, largest entry positive\n"
        "  matches        matches in the file\n"
        "  inliers        matches with Sampson distance < threshold under F\n"
        "  inlier_mask    0/1 per match, in file order\n"
        "  inlier_rms     RMS Sampson distance of the inliers (px)\n"
        "  iterations     RANSAC samples drawn (0 for 8point, 1 for 7point)\n"
        "  epipole_left   epipole in image 0 (left): F e = 0, unit homogeneous\n"
        "                 3-vector, last component >= 0\n"
        "  epipole_right  epipole in image 1 (right): F^T e = 0, same normalisation\n"
        "  epipole_left_at_infinity, epipole_right_at_infinity   booleans\n"
        "\n"
        "options:\n"
        "  --matches FILE      match file (required)\n"
        "  --method M          ransac (default: MSAC + local optimisation + DEGENSAC\n"
        "                      + Sampson refinement), 8point (normalised 8-point on\n"
        "                      all matches), 7point (first 7 matches; of up to three\n"
        "                      solutions the one with most support on all matches)\n"
        "  --threshold PX      inlier Sampson distance in px (default 1)\n"
        "  --confidence P      RANSAC confidence, 0 < P < 1 (default 0.999)\n"
        "  --seed N            RANSAC seed, 0..4294967295 (default 1): same seed, same F\n"
        "  --max-iterations N  RANSAC sample cap (default 5000)\n"
        "  --no-refine         skip the final Sampson refinement (ransac)\n"
        "  --json FILE|-       write the JSON there (default: stdout)\n"
        "\n"
        "example:\n"
        "  epirect synth -o demo && epirect fundamental --matches demo/matches.txt --json -\n"
        "\n"
        "exit status: 0 ok, 1 usage error or unreadable/malformed match file,\n"
        "2 estimation failed (too_few_matches, not_finite, degenerate, too_few_inliers);\n"
        "on failure the JSON has \"status\" and \"message\", and the message is on stderr.\n");
}

typedef enum method { M_RANSAC, M_8POINT, M_7POINT } method;

typedef struct opts {
    const char *matches, *json;
    method meth;
    epr_ransac_params p;
} opts;

static const char *method_name(method m)
{
    return m == M_RANSAC ? "ransac" : (m == M_8POINT ? "8point" : "7point");
}

/* Usage problems are written to msg (the caller reports them like any
 * other failure: stderr and JSON). */
static int parse_args(int argc, char **argv, opts *o, char *msg, size_t len)
{
    int i;
    memset(o, 0, sizeof *o);
    if (epr_ransac_params_default(&o->p) != EPR_OK) return -1;
    o->meth = M_RANSAC;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
#define NEED_VALUE() do { if (!v) { snprintf(msg, len, "%s needs a value", a); return -1; } i++; } while (0)
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 1;
        } else if (!strcmp(a, "--matches")) {
            NEED_VALUE(); o->matches = v;
        } else if (!strcmp(a, "--json")) {
            NEED_VALUE(); o->json = v;
        } else if (!strcmp(a, "--method")) {
            NEED_VALUE();
            if (!strcmp(v, "ransac")) o->meth = M_RANSAC;
            else if (!strcmp(v, "8point")) o->meth = M_8POINT;
            else if (!strcmp(v, "7point")) o->meth = M_7POINT;
            else { snprintf(msg, len, "--method: expected ransac, 8point or 7point, got '%s'", v); return -1; }
        } else if (!strcmp(a, "--threshold")) {
            NEED_VALUE();
            if (cli_parse_double(v, &o->p.threshold) != 0 || !(o->p.threshold > 0.0)) {
                snprintf(msg, len, "--threshold: expected a positive number of pixels, got '%s'", v);
                return -1;
            }
        } else if (!strcmp(a, "--confidence")) {
            NEED_VALUE();
            if (cli_parse_double(v, &o->p.confidence) != 0 ||
                !(o->p.confidence > 0.0 && o->p.confidence < 1.0)) {
                snprintf(msg, len, "--confidence: expected a number strictly between 0 and 1, got '%s'", v);
                return -1;
            }
        } else if (!strcmp(a, "--seed")) {
            long s;
            NEED_VALUE();
            if (cli_parse_int(v, &s) != 0 || s < 0 || s > 4294967295L) {
                snprintf(msg, len, "--seed: expected an integer 0..4294967295, got '%s'", v);
                return -1;
            }
            o->p.seed = (uint32_t)s;
        } else if (!strcmp(a, "--max-iterations")) {
            long k;
            NEED_VALUE();
            if (cli_parse_int(v, &k) != 0 || k < 1 || k > 10000000L) {
                snprintf(msg, len, "--max-iterations: expected an integer 1..10000000, got '%s'", v);
                return -1;
            }
            o->p.max_iterations = (int)k;
        } else if (!strcmp(a, "--no-refine")) {
            o->p.refine = 0;
        } else {
            snprintf(msg, len, "unexpected argument '%s' (see --help)", a);
            return -1;
        }
#undef NEED_VALUE
    }
    if (!o->matches) { snprintf(msg, len, "--matches FILE is required (see --help)"); return -1; }
    return 0;
}

/* Report a failure on stderr and as JSON {"status", "message"}. */
static int fail(const opts *o, int code, const char *status, const char *msg)
{
    char err[512];
    cli_json_out jo;
    cli_json j;
    cli_error(k_cmd, "%s", msg);
    if (cli_json_out_open(&jo, o->json, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        return code;
    }
    cli_json_init(&j, jo.f);
    cli_json_begin_object(&j);
    cli_json_key(&j, "status"); cli_json_string(&j, status);
    if (code != CLI_USAGE || strcmp(status, "usage_error") != 0) {
        cli_json_key(&j, "method"); cli_json_string(&j, method_name(o->meth));
    }
    cli_json_key(&j, "message"); cli_json_string(&j, msg);
    cli_json_end_object(&j);
    cli_json_finish(&j);
    if (cli_json_out_close(&jo, err, sizeof err) != 0) cli_error(k_cmd, "%s", err);
    return code;
}

/* Inliers of F at threshold t (Sampson, px): mask and count. */
static epr_status classify(const epr_mat3 *F, const epr_match *m, size_t n, double t,
                           unsigned char *mask, size_t *count)
{
    size_t i, k = 0;
    for (i = 0; i < n; i++) {
        double d;
        epr_status st = epr_sampson_distance(F, &m[i], &d);
        if (EPR_FAILED(st)) return st;
        mask[i] = (unsigned char)(d < t);
        k += mask[i];
    }
    *count = k;
    return EPR_OK;
}

/* 7-point on the first 7 matches; of its solutions the one with the most
 * inliers on all matches (ties: lower truncated Sampson cost). */
static epr_status fit_7point(const epr_match *m, size_t n, double t, unsigned char *mask,
                             epr_fundamental_result *r)
{
    epr_mat3 Fs[3];
    int cnt = 0, k, best = -1;
    size_t best_inl = 0;
    double best_cost = HUGE_VAL;
    epr_status st;
    if (n < 7) return EPR_ERR_TOO_FEW_MATCHES;
    st = epr_fundamental_7point(m, Fs, &cnt);
    if (EPR_FAILED(st)) return st;
    for (k = 0; k < cnt; k++) {
        size_t i, inl = 0;
        double cost = 0.0;
        for (i = 0; i < n; i++) {
            double d;
            st = epr_sampson_distance(&Fs[k], &m[i], &d);
            if (EPR_FAILED(st)) return st;
            if (d < t) { inl++; cost += d * d; } else cost += t * t;
        }
        if (best < 0 || inl > best_inl || (inl == best_inl && cost < best_cost)) {
            best = k; best_inl = inl; best_cost = cost;
        }
    }
    if (best < 0) return EPR_ERR_DEGENERATE;
    r->F = Fs[best];
    r->iterations = 1;
    return classify(&r->F, m, n, t, mask, &r->inliers);
}

static void write_result(FILE *f, const opts *o, epr_status st, const epr_fundamental_result *r,
                         const epr_match *m, size_t n, const unsigned char *mask)
{
    cli_json j;
    epr_vec3 e0, e1;
    int inf0 = 0, inf1 = 0, have_e;
    double rms = NAN;
    size_t i;
    have_e = epr_fundamental_epipoles(&r->F, &e0, &e1, &inf0, &inf1) == EPR_OK;
    if (r->inliers > 0) (void)epr_sampson_rms(&r->F, m, n, mask, &rms);
    cli_json_init(&j, f);
    cli_json_begin_object(&j);
    cli_json_key(&j, "status"); cli_json_string(&j, cli_status_name(st));
    cli_json_key(&j, "method"); cli_json_string(&j, method_name(o->meth));
    cli_json_key(&j, "F"); cli_json_numbers(&j, r->F.m, 9);
    cli_json_key(&j, "matches"); cli_json_int(&j, (long long)n);
    cli_json_key(&j, "inliers"); cli_json_int(&j, (long long)r->inliers);
    cli_json_key(&j, "threshold"); cli_json_number(&j, o->p.threshold);
    cli_json_key(&j, "inlier_rms"); cli_json_number(&j, rms);
    cli_json_key(&j, "iterations"); cli_json_int(&j, r->iterations);
    cli_json_key(&j, "seed"); cli_json_int(&j, (long long)o->p.seed);
    cli_json_key(&j, "epipole_left");
    if (have_e) cli_json_numbers(&j, e0.v, 3); else cli_json_null(&j);
    cli_json_key(&j, "epipole_right");
    if (have_e) cli_json_numbers(&j, e1.v, 3); else cli_json_null(&j);
    cli_json_key(&j, "epipole_left_at_infinity");
    if (have_e) cli_json_bool(&j, inf0); else cli_json_null(&j);
    cli_json_key(&j, "epipole_right_at_infinity");
    if (have_e) cli_json_bool(&j, inf1); else cli_json_null(&j);
    /* One line for the mask: it can be long. */
    cli_json_key(&j, "inlier_mask");
    fputs("[", f);
    for (i = 0; i < n; i++) fputs(i ? (mask[i] ? ",1" : ",0") : (mask[i] ? "1" : "0"), f);
    fputs("]", f);
    j.after_key = 0;   /* the value above was written by hand */
    cli_json_end_object(&j);
    cli_json_finish(&j);
}

int cmd_fundamental(int argc, char **argv)
{
    opts o;
    epr_match *m = NULL;
    size_t n = 0;
    unsigned char *mask = NULL;
    epr_fundamental_result r;
    epr_status st;
    char err[512], msg[700];
    cli_json_out jo;
    int rc;

    rc = parse_args(argc, argv, &o, msg, sizeof msg);
    if (rc > 0) return CLI_OK;
    if (rc < 0) {
        /* The JSON still goes where it was asked for, if --json came at all. */
        int i;
        o.json = NULL;
        for (i = 1; i + 1 < argc; i++) if (!strcmp(argv[i], "--json")) o.json = argv[++i];
        return fail(&o, CLI_USAGE, "usage_error", msg);
    }
    if (cli_read_matches(o.matches, &m, &n, err, sizeof err) != 0)
        return fail(&o, CLI_USAGE, "bad_input", err);
    mask = (unsigned char *)calloc(n ? n : 1, 1);
    if (!mask) {
        free(m);
        return fail(&o, CLI_FAILED, "out_of_memory", "out of memory");
    }
    memset(&r, 0, sizeof r);
    switch (o.meth) {
    case M_RANSAC:
        st = epr_fundamental_ransac(m, n, &o.p, mask, &r);
        break;
    case M_8POINT:
        st = epr_fundamental_8point(m, n, &r.F);
        if (!EPR_FAILED(st)) st = classify(&r.F, m, n, o.p.threshold, mask, &r.inliers);
        r.iterations = 0;
        break;
    default:
        st = fit_7point(m, n, o.p.threshold, mask, &r);
        break;
    }
    if (EPR_FAILED(st)) {
        const char *text = "";
        (void)epr_status_message(st, &text);
        snprintf(msg, sizeof msg, "%s: %zu matches: %s", o.matches, n, text);
        free(m); free(mask);
        return fail(&o, CLI_FAILED, cli_status_name(st), msg);
    }
    if (cli_json_out_open(&jo, o.json, err, sizeof err) != 0) {
        free(m); free(mask);
        cli_error(k_cmd, "%s", err);
        return CLI_USAGE;
    }
    write_result(jo.f, &o, st, &r, m, n, mask);
    free(m); free(mask);
    if (cli_json_out_close(&jo, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        return CLI_FAILED;
    }
    return CLI_OK;
}
