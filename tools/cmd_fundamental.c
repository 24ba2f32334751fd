/* epirect fundamental: a match file -> the fundamental matrix, its inliers
 * and epipoles as one JSON object (robust MSAC by default, or the plain
 * 8-point / 7-point solvers for comparison). */
#include "cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char k_cmd[] = "fundamental";

static const char k_help[] =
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
    "Failures: an unreadable or malformed match file (bad_input) and too few\n"
    "matches (too_few_matches) are bad input; not_finite, degenerate and\n"
    "too_few_inliers mean the estimation failed. The JSON then has \"status\" and\n"
    "\"message\", and the message is on stderr.\n";

typedef enum method { M_RANSAC, M_8POINT, M_7POINT } method;

typedef struct opts {
    const char *matches, *json;
    int meth;   /* a method */
    epr_fundamental_ransac_params p;
} opts;

static const char *method_name(int m)
{
    return m == M_RANSAC ? "ransac" : (m == M_8POINT ? "8point" : "7point");
}

/* Usage problems are written to msg (the caller reports them like any
 * other failure: stderr and JSON); o->json is then what a lenient parse
 * found, so that the failure JSON goes where it was asked for. */
static int parse_args(int argc, char **argv, opts *o, char *msg, size_t len)
{
    int refine = 1, rc;
    const cli_opt table[] = {
        {"--matches", CLI_PATH, .dst = &o->matches, .flags = CLI_REQUIRED, .meta = "FILE"},
        {"--json", CLI_PATH, .dst = &o->json},
        {"--method", CLI_CHOICE, .dst = &o->meth, .choices = "ransac|8point|7point"},
        {"--threshold", CLI_DOUBLE, .dst = &o->p.threshold, .flags = CLI_GT,
         .expect = "a positive number of pixels"},
        {"--confidence", CLI_DOUBLE, .dst = &o->p.confidence, .lo = 0, .hi = 1,
         .flags = CLI_GT | CLI_LT},
        {"--seed", CLI_UINT32, .dst = &o->p.seed, .lo = 0, .hi = 4294967295.0},
        {"--max-iterations", CLI_INT, .dst = &o->p.max_iterations, .lo = 1, .hi = 10000000},
        {"--no-refine", CLI_FLAG, .dst = &refine, .ival = 0},
        {0},
    };
    const cli_spec spec = {k_cmd, k_help, table, NULL, 0, 0, NULL, NULL};
    memset(o, 0, sizeof *o);
    if (epr_fundamental_ransac_params_default(&o->p) != EPR_OK) return -1;
    o->meth = M_RANSAC;
    rc = cli_parse_args(&spec, argc, argv, msg, len);
    if (rc < 0) cli_parse_lenient(&spec, argc, argv);
    if (!refine) o->p.refine = 0;
    return rc;
}

/* Report a failure on stderr and as JSON {"status", "method", "message"}
 * (usage errors: no method). */
static int fail(const opts *o, int code, const char *status, const char *msg)
{
    int usage = code == CLI_BAD_INPUT && !strcmp(status, "usage_error");
    return cli_fail_json(k_cmd, cli_fail_json_path(o->json, 1), code, status, msg,
                         usage ? NULL : "method", method_name(o->meth));
}

/* Inliers of F at threshold t (Sampson, px): mask and count. */
static epr_status classify(const epr_mat3 *F, const epr_match *m, size_t n, double t,
                           unsigned char *mask, size_t *count)
{
    size_t i, k = 0;
    for (i = 0; i < n; i++) {
        double d;
        epr_status st = epr_fundamental_sampson_distance(F, &m[i], &d);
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
            st = epr_fundamental_sampson_distance(&Fs[k], &m[i], &d);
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

/* What the result JSON is made of. */
typedef struct result_doc {
    const opts *o;
    epr_status st;
    const epr_fundamental_result *r;
    const epr_match *m;
    size_t n;
    const unsigned char *mask;
} result_doc;

/* key: the vector, or null when the epipoles are unknown. */
static void json_epipole(cli_json *j, const char *key, int have_e, const epr_vec3 *e)
{
    cli_json_key(j, key);
    if (have_e) cli_json_numbers(j, e->v, 3); else cli_json_null(j);
}

static void json_at_infinity(cli_json *j, const char *key, int have_e, int inf)
{
    cli_json_key(j, key);
    if (have_e) cli_json_bool(j, inf); else cli_json_null(j);
}

static void write_result(cli_json *j, const void *ctx)
{
    const result_doc *d = (const result_doc *)ctx;
    const epr_fundamental_result *r = d->r;
    epr_vec3 e0, e1;
    bool inf0 = false, inf1 = false;
    int have_e;
    double rms = NAN;
    have_e = epr_fundamental_epipoles(&r->F, &e0, &e1, &inf0, &inf1) == EPR_OK;
    if (r->inliers > 0) (void)epr_fundamental_sampson_rms(&r->F, d->m, d->n, d->mask, &rms);
    cli_json_begin_object(j);
    cli_json_key(j, "status"); cli_json_string(j, cli_status_name(d->st));
    cli_json_key(j, "method"); cli_json_string(j, method_name(d->o->meth));
    cli_json_key(j, "F"); cli_json_numbers(j, r->F.m, 9);
    cli_json_key(j, "matches"); cli_json_int(j, (long long)d->n);
    cli_json_key(j, "inliers"); cli_json_int(j, (long long)r->inliers);
    cli_json_key(j, "threshold"); cli_json_number(j, d->o->p.threshold);
    cli_json_key(j, "inlier_rms"); cli_json_number(j, rms);
    cli_json_key(j, "iterations"); cli_json_int(j, r->iterations);
    cli_json_key(j, "seed"); cli_json_int(j, (long long)d->o->p.seed);
    json_epipole(j, "epipole_left", have_e, &e0);
    json_epipole(j, "epipole_right", have_e, &e1);
    json_at_infinity(j, "epipole_left_at_infinity", have_e, inf0);
    json_at_infinity(j, "epipole_right_at_infinity", have_e, inf1);
    cli_json_key(j, "inlier_mask"); cli_json_flags(j, d->mask, d->n);
    cli_json_end_object(j);
}

/* The chosen method on m: F, inliers (mask) and iterations in *r. */
static epr_status estimate(const opts *o, const epr_match *m, size_t n, unsigned char *mask,
                           epr_fundamental_result *r)
{
    epr_status st;
    memset(r, 0, sizeof *r);
    if (o->meth == M_RANSAC)
        return epr_fundamental_ransac(m, n, &o->p, mask, r);
    if (o->meth == M_7POINT)
        return fit_7point(m, n, o->p.threshold, mask, r);
    st = epr_fundamental_8point(m, n, &r->F);
    if (!EPR_FAILED(st)) st = classify(&r->F, m, n, o->p.threshold, mask, &r->inliers);
    r->iterations = 0;
    return st;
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
    result_doc doc;
    int rc;

    rc = parse_args(argc, argv, &o, msg, sizeof msg);
    if (rc > 0) return CLI_OK;
    if (rc < 0) return fail(&o, CLI_BAD_INPUT, "usage_error", msg);
    if (cli_read_matches(o.matches, &m, &n, err, sizeof err) != 0)
        return fail(&o, CLI_BAD_INPUT, "bad_input", err);
    mask = (unsigned char *)calloc(n ? n : 1, 1);
    if (!mask) {
        free(m);
        return fail(&o, CLI_FAILED, "out_of_memory", "out of memory");
    }
    st = estimate(&o, m, n, mask, &r);
    if (EPR_FAILED(st)) {
        cli_fit_failure_message(msg, sizeof msg, o.matches, n, st);
        free(m); free(mask);
        return fail(&o, cli_exit_for(st), cli_status_name(st), msg);
    }
    doc.o = &o; doc.st = st; doc.r = &r; doc.m = m; doc.n = n; doc.mask = mask;
    rc = cli_json_write(o.json, write_result, &doc, err, sizeof err) != 0 ? CLI_BAD_INPUT : CLI_OK;
    if (rc != CLI_OK) cli_error(k_cmd, "%s", err);
    free(m); free(mask);
    return rc;
}
