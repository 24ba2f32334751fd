/* epirect match: two images -> a match file (x0 y0 x1 y1 per line) from
 * the library's features: detection, Hamming matching, robust F, guided
 * re-matching along the epipolar lines, robust F again. */
#include "cli.h"
#include "png_io.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char k_cmd[] = "match";

static const char k_help[] =
    "usage: epirect match LEFT.png RIGHT.png -o MATCHES.txt [--max N] [--all]\n"
    "                     [--json FILE|-]\n"
    "\n"
    "Point matches of a stereo pair from the pixels alone, in the match-file\n"
    "format that fundamental and rectify read: one 'x0 y0 x1 y1' line per match\n"
    "(left point, right point, sub-pixel, %.3f, pixel centres at integers).\n"
    "\n"
    "Pipeline: FAST-9 corners with a Harris score on a 6-level half-octave pyramid,\n"
    "spread over a grid, sub-pixel by a quadratic fit; a steered 256-bit binary\n"
    "descriptor; Hamming nearest neighbour with a ratio test and a mutual\n"
    "check; robust F (MSAC, 1 px Sampson); then guided re-matching: every left\n"
    "feature against the right features within 2 px (Sampson) of its epipolar\n"
    "line, Hamming distance <= 64 and ratio test 0.8 among those; robust F\n"
    "again on the guided matches. Up to five tries (RANSAC seeds 1..5), stopping\n"
    "at the first that succeeds with at least half of the guided matches as\n"
    "inliers; else the one with the most final inliers is kept. Deterministic.\n"
    "Written: the inliers of that last F (--all: every guided match).\n"
    "Colour images are converted to gray (0.30 R + 0.59 G + 0.11 B).\n"
    "\n"
    "options:\n"
    "  -o, --output FILE   match file to write (required)\n"
    "  --max N             features per image, 16..65536 (default 4000)\n"
    "  --fast-threshold T  FAST intensity threshold, 1..254 (default 10)\n"
    "  --ratio R           ratio test of the descriptor matches, 0 < R <= 1\n"
    "                      (default 0.8)\n"
    "  --all               write every guided match, not only the inliers\n"
    "  --json FILE|-       a summary as JSON: status, features_left,\n"
    "                      features_right, matches (descriptor matches),\n"
    "                      guided, inliers, written, F\n"
    "\n"
    "example:\n"
    "  epirect match left.png right.png -o m.txt && epirect rectify left.png right.png --matches m.txt -o out\n";

typedef struct opts {
    const char *in[2], *out, *json;
    int all;
    cli_match_params p;
} opts;

void cli_match_params_default(cli_match_params *p)
{
    p->max = 4000;
    p->fast = 10;
    p->ratio = 0.8;
}

static int parse_args(int argc, char **argv, opts *o)
{
    static const char *const names[] = {"input LEFT.png", "input RIGHT.png"};
    const cli_opt table[] = {
        {"--output", CLI_PATH, .dst = &o->out, .flags = CLI_REQUIRED, .meta = "FILE", .alias = "-o"},
        {"--max", CLI_INT, .dst = &o->p.max, .lo = 16, .hi = EPR_FEATURES_MAX_FEATURES},
        {"--all", CLI_FLAG, .dst = &o->all, .ival = 1},
        {"--fast-threshold", CLI_INT, .dst = &o->p.fast, .lo = 1, .hi = 254},
        {"--ratio", CLI_DOUBLE, .dst = &o->p.ratio, .lo = 0, .hi = 1, .flags = CLI_GT | CLI_LE},
        {"--json", CLI_PATH, .dst = &o->json},
        {0},
    };
    const cli_spec spec = {k_cmd, k_help, table, o->in, 2, 2, names, NULL};
    memset(o, 0, sizeof *o);
    cli_match_params_default(&o->p);
    return cli_parse_or_report(&spec, argc, argv);
}

/* 8-bit gray of any image cli_png_load returns (16-bit: the high byte). */
static unsigned char *to_gray(const cli_image *im)
{
    unsigned char *g = (unsigned char *)malloc((size_t)im->w * (size_t)im->h);
    int x, y, c, bps = im->bitdepth / 8;
    if (!g) return NULL;
    for (y = 0; y < im->h; y++) {
        const unsigned char *row = im->data + (size_t)y * im->stride;
        for (x = 0; x < im->w; x++) {
            unsigned v[3];
            for (c = 0; c < 3; c++) {
                int ch = im->channels >= 3 ? c : 0;
                const unsigned char *p = row + ((size_t)x * (size_t)im->channels + (size_t)ch) * (size_t)bps;
                v[c] = bps == 2 ? (unsigned)(*(const uint16_t *)(const void *)p >> 8) : *p;
            }
            g[(size_t)y * (size_t)im->w + (size_t)x] =
                (unsigned char)((77u * v[0] + 151u * v[1] + 28u * v[2] + 128u) >> 8);
        }
    }
    return g;
}

/* Features of one decoded image into *f (malloc'ed), *n of them. */
static epr_status detect_image(const cli_image *im, const cli_match_params *o, epr_feature **f,
                               size_t *n)
{
    epr_features_config cfg;
    unsigned char *g = NULL;
    void *work = NULL;
    size_t bytes = 0;
    epr_status st;
    epr_features_config_default(&cfg);
    cfg.max_features = o->max;
    cfg.fast_threshold = o->fast;
    /* Room in the cells for twice the features asked for. */
    cfg.cell_cap = (int)((2L * o->max * cfg.cell_size * cfg.cell_size) / ((long)im->w * im->h) + 1);
    if (cfg.cell_cap < 4) cfg.cell_cap = 4;
    if (cfg.cell_cap > 64) cfg.cell_cap = 64;
    st = epr_features_workspace_size(&cfg, im->w, im->h, &bytes);
    g = to_gray(im);
    work = malloc(bytes ? bytes : 1);
    *f = (epr_feature *)malloc((size_t)o->max * sizeof **f);
    if (st == EPR_OK && (!g || !work || !*f)) st = EPR_ERR_WORKSPACE;
    if (st == EPR_OK)
        st = epr_features_detect_frame(&cfg, g, (size_t)im->w, im->w, im->h, work, bytes, *f,
                                       (size_t)o->max, n);
    free(g);
    free(work);
    return st;
}

/* What match reports: the matcher's result and how many lines it wrote. */
typedef struct summary {
    cli_match_result r;
    size_t written;
} summary;

static void write_summary(cli_json *j, const void *ctx)
{
    const summary *u = (const summary *)ctx;
    const cli_match_result *s = &u->r;
    cli_json_begin_object(j);
    cli_json_key(j, "status"); cli_json_string(j, cli_status_name(s->st));
    cli_json_key(j, "features_left"); cli_json_int(j, (long long)s->features_left);
    cli_json_key(j, "features_right"); cli_json_int(j, (long long)s->features_right);
    cli_json_key(j, "matches"); cli_json_int(j, (long long)s->matches);
    cli_json_key(j, "guided"); cli_json_int(j, (long long)s->guided);
    cli_json_key(j, "inliers"); cli_json_int(j, (long long)s->inliers);
    cli_json_key(j, "written"); cli_json_int(j, (long long)u->written);
    cli_json_key(j, "F"); cli_json_numbers(j, s->F.m, 9);
    cli_json_end_object(j);
}

/* Write m (only mask entries set, when mask is not NULL) to path. */
static int write_matches(const char *path, const epr_match *m, size_t n, const unsigned char *mask,
                         size_t *written)
{
    cli_atomic a;
    char err[512];
    size_t i;
    *written = 0;
    if (cli_atomic_open(&a, path, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        return CLI_BAD_INPUT;
    }
    fprintf(a.f, "# epirect match: x0 y0 x1 y1 (left, right)\n");
    for (i = 0; i < n; i++) {
        if (mask && !mask[i]) continue;
        /* NOLINTNEXTLINE(clang-analyzer-core.CallAndMessage): m[0..n) filled */
        fprintf(a.f, "%.3f %.3f %.3f %.3f\n", m[i].x0, m[i].y0, m[i].x1, m[i].y1);
        (*written)++;
    }
    if (cli_atomic_commit(&a, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        return CLI_BAD_INPUT;
    }
    return CLI_OK;
}

/* One try with RANSAC seed `seed`: F on the descriptor matches m[nm],
 * guided matches (library, default band 2 px) into g[cap] (pairs[cap]
 * their indices), F again with its mask; the counts into *s. */
static epr_status attempt(uint32_t seed, const epr_match *m, size_t nm, const epr_feature *fa,
                          size_t na, const epr_feature *fb, size_t nb, epr_match *g,
                          epr_features_pair *pairs, size_t cap, unsigned char *mask,
                          cli_match_result *s)
{
    epr_fundamental_ransac_params rp;
    epr_fundamental_result r;
    epr_status st;
    void *work;
    size_t wb = 0;
    epr_fundamental_ransac_params_default(&rp);
    rp.seed = seed;
    st = epr_fundamental_ransac(m, nm, &rp, mask, &r);
    if (EPR_FAILED(st)) return st;
    st = epr_features_guided_workspace_size(nb, &wb);
    work = st == EPR_OK ? malloc(wb) : NULL;
    if (st == EPR_OK)
        st = work ? epr_features_match_guided_grid(&r.F, fa, na, fb, nb, NULL, work, wb, g, pairs, cap,
                                                   &s->guided)
                  : EPR_ERR_WORKSPACE;
    free(work);
    if (EPR_FAILED(st)) return st;
    memset(mask, 0, cap);
    st = epr_fundamental_ransac(g, s->guided, NULL, mask, &r);
    if (EPR_FAILED(st)) return st;
    s->F = r.F;
    s->inliers = r.inliers;
    return st;
}

/* Descriptor matches, then up to MATCH_TRIES attempts (RANSAC seeds 1..):
 * the one with the most final inliers gives *g and *mask (malloc'ed). The
 * tries stop at the first clean success (status OK, at least half of the
 * guided matches inliers): later seeds rarely do better then, and each
 * try costs two robust fits. */
#define MATCH_TRIES 5
static epr_status pipeline(const cli_match_params *o, const epr_feature *fa, size_t na,
                           const epr_feature *fb, size_t nb, cli_match_result *s, epr_match **g,
                           unsigned char **mask)
{
    size_t cap = (na > nb ? na : nb) + 1;
    epr_match *m = (epr_match *)malloc(cap * sizeof *m), *tg = (epr_match *)malloc(cap * sizeof *tg);
    unsigned char *tm = (unsigned char *)calloc(cap, 1);
    epr_features_pair *pairs = (epr_features_pair *)malloc(cap * sizeof *pairs);
    epr_features_match_config mc;
    epr_status st, best = EPR_ERR_TOO_FEW_MATCHES;
    uint32_t seed;
    epr_features_match_config_default(&mc);
    mc.ratio = o->ratio;
    *g = (epr_match *)malloc(cap * sizeof **g);
    *mask = (unsigned char *)calloc(cap, 1);
    st = !m || !tg || !tm || !pairs || !*g || !*mask ? EPR_ERR_WORKSPACE
                                           : epr_features_match(fa, na, fb, nb, &mc, m, NULL, cap, &s->matches);
    for (seed = 1; st == EPR_OK && seed <= MATCH_TRIES &&
                   !(best == EPR_OK && 2 * s->inliers >= s->guided); seed++) {
        cli_match_result t = *s;
        epr_status ts = attempt(seed, m, s->matches, fa, na, fb, nb, tg, pairs, cap, tm, &t);
        if (!EPR_FAILED(ts) && (EPR_FAILED(best) || t.inliers > s->inliers)) {
            epr_match *sw = *g;
            unsigned char *sm = *mask;
            *g = tg; tg = sw; *mask = tm; tm = sm;
            *s = t;
            best = ts;
        } else if (EPR_FAILED(best)) {
            best = ts;
        }
    }
    free(m); free(tg); free(tm); free(pairs);
    return st == EPR_OK ? best : st;
}

void cli_match_result_free(cli_match_result *r)
{
    free(r->m);
    free(r->mask);
    r->m = NULL;
    r->mask = NULL;
}

int cli_match_images(const cli_image *im[2], const char *const names[2], const cli_match_params *p,
                     cli_match_result *r, char *err, size_t errlen)
{
    epr_feature *f[2] = {NULL, NULL};
    size_t n[2] = {0, 0};
    int k;
    const char *text = "";
    memset(r, 0, sizeof *r);
    for (k = 0, r->st = EPR_OK; k < 2 && r->st == EPR_OK; k++) {
        r->st = detect_image(im[k], p, &f[k], &n[k]);
        if (r->st != EPR_OK) snprintf(err, errlen, "%s: %s", names[k], cli_status_name(r->st));
    }
    r->features_left = n[0];
    r->features_right = n[1];
    if (r->st == EPR_OK) {
        epr_match *g = NULL;
        unsigned char *mask = NULL;
        r->st = pipeline(p, f[0], n[0], f[1], n[1], r, &g, &mask);
        r->m = g;   /* after: pipeline copies whole results */
        r->mask = mask;
        (void)epr_status_message(r->st, &text);
        if (EPR_FAILED(r->st))
            snprintf(err, errlen, "%s, %s: %zu and %zu features, %zu matches: %s", names[0], names[1],
                     n[0], n[1], r->matches, text);
        k = EPR_FAILED(r->st) ? cli_exit_for(r->st) : CLI_OK;
    } else {
        k = r->st == EPR_ERR_SIZE ? CLI_BAD_INPUT : CLI_FAILED;
    }
    free(f[0]); free(f[1]);
    if (k != CLI_OK) cli_match_result_free(r);
    return k;
}

int cmd_match(int argc, char **argv)
{
    opts o;
    cli_image im[2];
    const cli_image *pim[2] = {&im[0], &im[1]};
    summary s;
    int rc;
    char err[512];
    rc = parse_args(argc, argv, &o);
    if (rc != 0) return rc > 0 ? CLI_OK : CLI_BAD_INPUT;
    memset(&s, 0, sizeof s);
    memset(im, 0, sizeof im);
    if (cli_png_load(o.in[0], &im[0], err, sizeof err) != 0 || cli_png_load(o.in[1], &im[1], err, sizeof err) != 0) {
        cli_image_free(&im[0]);
        cli_error(k_cmd, "%s", err);
        return CLI_BAD_INPUT;
    }
    rc = cli_match_images(pim, o.in, &o.p, &s.r, err, sizeof err);
    cli_image_free(&im[0]);
    cli_image_free(&im[1]);
    if (rc != CLI_OK)
        rc = cli_fail_json(k_cmd, o.json, rc, cli_status_name(s.r.st), err, NULL, NULL);
    else
        /* NOLINTNEXTLINE(clang-analyzer-unix.Malloc): s.r freed above */
        rc = write_matches(o.out, s.r.m, s.r.guided, o.all ? NULL : s.r.mask, &s.written);
    if (rc == CLI_OK && o.json && cli_json_write(o.json, write_summary, &s, err, sizeof err) != 0) {
        cli_error(k_cmd, "%s", err);
        rc = CLI_BAD_INPUT;
    }
    cli_match_result_free(&s.r);
    return rc;
}
