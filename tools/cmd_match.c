/* epirect match: two images -> a match file (x0 y0 x1 y1 per line) from
 * the library's features: detection, Hamming matching, robust F, guided
 * re-matching along the epipolar lines, robust F again. */
#include "cli.h"
#include "cli_gray.h"
#include "cli_thread.h"
#include "png_io.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char k_cmd[] = "match";

static const char k_help[] =
    "usage: epirect match LEFT.png RIGHT.png -o MATCHES.txt [--max N] [--coarse N]\n"
    "                     [--all] [--guided-max N] [--json FILE|-]\n"
    "\n"
    "Point matches of a stereo pair from the pixels alone, in the match-file\n"
    "format that fundamental and rectify read: one 'x0 y0 x1 y1' line per match\n"
    "(left point, right point, sub-pixel, %.3f, pixel centres at integers).\n"
    "\n"
    "Pipeline: FAST-9 corners with a Harris score on a 6-level half-octave pyramid,\n"
    "spread over a grid, sub-pixel by a quadratic fit; a steered 256-bit binary\n"
    "descriptor; Hamming nearest neighbour with a ratio test and a mutual\n"
    "check; each match refined on the pixels (an affine Lucas-Kanade alignment\n"
    "of a 17x17 left patch to the right image, started from the two features'\n"
    "scale and orientation; kept when it moves at most 3 px and its normalised\n"
    "cross-correlation is at least 0.8; a point beside a corner moved to it;\n"
    "of two matches within 2 px on both sides the better);\n"
    "robust F (MSAC, 1 px Sampson); then guided\n"
    "re-matching: every left feature against the right features within 2 px\n"
    "(Sampson) of its epipolar line, Hamming distance <= 64 and ratio test 0.8\n"
    "among those, refined the same way; robust F again, refit at 3 sigma of its\n"
    "inliers (min 0.2 px). That F must be supported\n"
    "by the descriptor matches, made without it (the guided ones are found along\n"
    "its lines and agree with any F): at least 8 of them within 1 px of it and\n"
    "16 times as many as chance (each left point against the other matches'\n"
    "right points), else the try fails, planar. A try is clean when it\n"
    "succeeds with at least half of the guided matches as inliers.\n"
    "Coarse pass first (--coarse N, when an image has at least 2N features):\n"
    "the descriptor matches among N features per image only (in each 80 px\n"
    "cell and pyramid level the strongest first, cells taken in turn), then,\n"
    "if there are at least 32, one try (RANSAC seed 1; guided matching over all\n"
    "features), kept when at least 95% of its guided matches are inliers and\n"
    "those pass the check below. Else the full pass, the same as --coarse 0:\n"
    "descriptor matches among all features, up to five tries (RANSAC seeds\n"
    "1..5), stopping at the first clean one; else the one with the most final\n"
    "inliers is kept. Deterministic. Written: the inliers of that last F\n"
    "(--all: every refined guided match). Those inliers must also pass the\n"
    "robust fit that rectify makes first (MSAC defaults, seed 1): a set it\n"
    "finds explained by a plane or a repeated pattern is refused (status\n"
    "planar, exit 2).\n"
    "Colour images are converted to gray (0.30 R + 0.59 G + 0.11 B).\n"
    "\n"
    "options:\n"
    "  -o, --output FILE   match file to write (required)\n"
    "  --max N             features per image, 16..65536 (default 4000)\n"
    "  --fast-threshold T  FAST intensity threshold, 1..254 (default 10)\n"
    "  --ratio R           the descriptor matches' ratio test, 0 < R <= 1 (def. 0.8)\n"
    "  --all               write every guided match, not only the inliers\n"
    "  --refine R          half-side of the refinement patch, 2..32 (default 8),\n"
    "                      0: no refinement (the detector's positions)\n"
    "  --min-ncc C         correlation a refined match needs, -1..1 (default 0.8)\n"
    "  --refine-loose      a loose point: translation steps, the start's shape\n"
    "  --coarse N          features per image of the coarse pass (def. 800), 0: off\n"
    "  --guided-max N      guided matches refined and fitted per try, spread over\n"
    "                      the image (epr_features_spread); 0: all (default 900)\n"
    "  --threshold PX      last robust F's inlier Sampson px, 0 < PX <= 100 (def. 1)\n"
    "  --threads N         threads, 1..16 (default: cores, at most 4), same output\n"
    "  --json FILE|-       a summary as JSON: status, features_left,\n"
    "                      features_right, matches (descriptor matches of the\n"
    "                      pass used), pass (coarse or full), guided, inliers,\n"
    "                      written, support_inliers and support_chance (the\n"
    "                      descriptor matches within 1 px of F, and by chance), F\n"
    "\n"
    "example:\n"
    "  epirect match l.png r.png -o m.txt && epirect rectify l.png r.png --matches m.txt -o out\n";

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
    p->refine = 8;
    p->min_ncc = 0.8;
    p->threshold = 1.0;
    p->coarse = 800;
    p->refine_loose = 0;
    p->guided_max = 900;
    p->threads = cli_thread_default();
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
        {"--refine", CLI_INT, .dst = &o->p.refine, .lo = 0, .hi = EPR_FEATURES_REFINE_MAX_RADIUS},
        {"--refine-loose", CLI_FLAG, .dst = &o->p.refine_loose, .ival = 1},
        {"--min-ncc", CLI_DOUBLE, .dst = &o->p.min_ncc, .lo = -1, .hi = 1, .flags = CLI_GE | CLI_LE},
        {"--threshold", CLI_DOUBLE, .dst = &o->p.threshold, .lo = 0, .hi = 100, .flags = CLI_GT | CLI_LE},
        {"--coarse", CLI_INT, .dst = &o->p.coarse, .lo = 0, .hi = EPR_FEATURES_MAX_FEATURES},
        {"--guided-max", CLI_INT, .dst = &o->p.guided_max, .lo = 0, .hi = EPR_FEATURES_MAX_FEATURES},
        {"--json", CLI_PATH, .dst = &o->json},
        {"--threads", CLI_INT, .dst = &o->p.threads, .lo = 1, .hi = CLI_THREADS_MAX},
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
    unsigned char *g = (unsigned char *)cli_buf_alloc((size_t)im->w * (size_t)im->h);
    int x, y, c, bps = im->bitdepth / 8, simd = cli_gray_simd();
    if (!g) return NULL;
    for (y = 0; bps == 1 && y < im->h; y++) {   /* 8 bit: the same values, without the general loop */
        const unsigned char *row = im->data + (size_t)y * im->stride;
        unsigned char *d = g + (size_t)y * (size_t)im->w;
        size_t n = (size_t)im->channels;
        if (n < 3) {   /* (77 + 151 + 28) v / 256 = v */
            for (x = 0; x < im->w; x++) d[x] = row[(size_t)x * n];
            continue;
        }
        cli_gray_row(simd, row, d, im->w, (int)n);
    }
    for (y = 0; bps == 2 && y < im->h; y++) {
        const unsigned char *row = im->data + (size_t)y * im->stride;
        for (x = 0; x < im->w; x++) {
            unsigned v[3];
            for (c = 0; c < 3; c++) {
                int ch = im->channels >= 3 ? c : 0;
                const unsigned char *p = row + ((size_t)x * (size_t)im->channels + (size_t)ch) * (size_t)bps;
                v[c] = (unsigned)(*(const uint16_t *)(const void *)p >> 8);
            }
            g[(size_t)y * (size_t)im->w + (size_t)x] =
                (unsigned char)((77u * v[0] + 151u * v[1] + 28u * v[2] + 128u) >> 8);
        }
    }
    return g;
}

/* The detection config of match for a w x h image. */
static void detect_config(const cli_match_params *o, int w, int h, epr_features_config *cfg)
{
    epr_features_config_default(cfg);
    cfg->max_features = o->max;
    cfg->fast_threshold = o->fast;
    /* Room in the cells for twice the features asked for. */
    cfg->cell_cap = (int)((2L * o->max * cfg->cell_size * cfg->cell_size) / ((long)w * h) + 1);
    if (cfg->cell_cap < 4) cfg->cell_cap = 4;
    if (cfg->cell_cap > 64) cfg->cell_cap = 64;
}

/* Features of one decoded image into *f (malloc'ed), *n of them; its gray
 * pixels into *g (malloc'ed, kept for the refinement). */
static epr_status detect_image(const cli_image *im, const cli_match_params *o, epr_feature **f,
                               size_t *n, unsigned char **g)
{
    epr_features_config cfg;
    void *work = NULL;
    size_t bytes = 0;
    epr_status st;
    detect_config(o, im->w, im->h, &cfg);
    st = epr_features_workspace_size(&cfg, im->w, im->h, &bytes);
    *g = to_gray(im);
    work = malloc(bytes ? bytes : 1);
    *f = (epr_feature *)cli_buf_alloc((size_t)o->max * sizeof **f);
    if (st == EPR_OK && (!*g || !work || !*f)) st = EPR_ERR_WORKSPACE;
    if (st == EPR_OK)
        st = epr_features_detect_frame(&cfg, *g, (size_t)im->w, im->w, im->h, work, bytes, *f,
                                       (size_t)o->max, n);
    free(work);
    return st;
}

/* The two images' detect_image, at once with two threads or more. */
typedef struct dpair {
    const cli_image *const *im;
    const cli_match_params *o;
    epr_feature *f[2];
    size_t n[2];
    unsigned char *g[2];
    epr_status st[2];
} dpair;

static void detect_task(void *ctx, int k)
{
    dpair *d = (dpair *)ctx;
    d->st[k] = detect_image(d->im[k], d->o, &d->f[k], &d->n[k], &d->g[k]);
}

/* Both images into *d (zeroed here; free its buffers after, also on
 * failure); the first failure (left first) named in err. */
static epr_status detect_both(const cli_image *const im[2], const char *const names[2],
                              const cli_match_params *p, cli_pool *pool, dpair *d, char *err, size_t errlen)
{
    int k;
    memset(d, 0, sizeof *d);
    d->im = im;
    d->o = p;
    cli_pool_run(pool, 2, detect_task, d);
    for (k = 0; k < 2; k++) {
        if (d->st[k] != EPR_OK) {
            snprintf(err, errlen, "%s: %s", names[k], cli_status_name(d->st[k]));
            return d->st[k];
        }
    }
    return EPR_OK;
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
    cli_json_key(j, "pass"); cli_json_string(j, s->coarse ? "coarse" : "full");
    cli_json_key(j, "guided"); cli_json_int(j, (long long)s->guided);
    cli_json_key(j, "inliers"); cli_json_int(j, (long long)s->inliers);
    cli_json_key(j, "written"); cli_json_int(j, (long long)u->written);
    cli_json_key(j, "support_inliers"); cli_json_int(j, (long long)s->support.inliers);
    cli_json_key(j, "support_chance"); cli_json_number(j, s->support.chance);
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
    for (i = 0; m && i < n; i++) {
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

/* What the tries share: the parameters, the detection config, each
 * image's features and gray pixels. */
typedef struct mside {
    const epr_feature *f;
    size_t n;
    epr_features_gray g;
} mside;

typedef struct rcache rcache;
typedef struct mctx {
    const cli_match_params *o;
    epr_features_config cfg;
    mside a, b;
    rcache *cache;   /* per left feature (refine_set) */
    cli_pool *pool;  /* o->threads (NULL: serial) */
} mctx;

/* Whether match i repeats match j (kept) of higher NCC (the earlier on
 * a tie): both points within DEDUP_PX. The same corner found on two
 * pyramid levels refines to the same pair: twice the weight, and a
 * cluster that the robust F's echo test reads as a repeated pattern. */
#define DEDUP_PX 2.0
static int repeated(const epr_match *m, const float *ncc, size_t i, size_t j)
{
    double a = m[j].x0 - m[i].x0, b = m[j].y0 - m[i].y0, c = m[j].x1 - m[i].x1, d = m[j].y1 - m[i].y1;
    if (a * a + b * b > DEDUP_PX * DEDUP_PX || c * c + d * d > DEDUP_PX * DEDUP_PX) return 0;
    return j < i ? ncc[j] >= ncc[i] : ncc[j] > ncc[i];
}

typedef struct xkey {
    double x0;
    size_t i;
} xkey;

static int by_x0(const void *a, const void *b)
{
    const xkey *p = (const xkey *)a, *q = (const xkey *)b;
    if (p->x0 != q->x0) return p->x0 < q->x0 ? -1 : 1;
    return p->i < q->i ? -1 : p->i > q->i;
}

/* Mark 2 each kept (1) match of m[n] that another kept one repeats (see
 * repeated): the kept ones sorted by x0, each compared with its
 * neighbours within DEDUP_PX in x0 only (the same marks as all pairs). */
static epr_status mark_repeats(const epr_match *m, const float *ncc, uint8_t *kept, size_t n)
{
    xkey *key = (xkey *)malloc((n + 1) * sizeof *key);
    size_t i, k = 0, p, q;
    if (!key) return EPR_ERR_WORKSPACE;
    for (i = 0; i < n; i++)
        if (kept[i]) key[k].x0 = m[i].x0, key[k++].i = i;
    qsort(key, k, sizeof *key, by_x0);
    for (p = 0; p < k; p++) {
        size_t a = key[p].i;
        int rep = 0;
        for (q = p + 1; !rep && q < k && key[q].x0 - m[a].x0 <= DEDUP_PX; q++) rep = repeated(m, ncc, a, key[q].i);
        for (q = p; !rep && q-- > 0 && m[a].x0 - key[q].x0 <= DEDUP_PX;) rep = repeated(m, ncc, a, key[q].i);
        if (rep) kept[a] = 2;   /* still kept for the others' tests */
    }
    free(key);
    return EPR_OK;
}

/* The refinement of a left feature's last refined pair: the right
 * feature plus one (0: none), whether kept, its NCC and points. Descriptor
 * and guided matches share most pairs, and each try re-matches: each pair
 * is refined once. */
struct rcache {
    uint32_t b1;
    uint8_t kept;
    float ncc;
    double x0, y0, x1, y1;   /* the refined match (the left point may move) */
};

/* Refine those of m[n] whose pair is not in the cache into the cache:
 * todo[nt] their indices (caller arrays of n). */
static epr_status refine_new(const mctx *c, rcache *rc_, const epr_match *m, const epr_features_pair *pairs,
                             size_t n, size_t *todo)
{
    epr_features_refine_config rc;
    epr_match *sub = (epr_match *)malloc((n + 1) * sizeof *sub);
    float *lin = (float *)malloc((n + 1) * 4 * sizeof *lin), *ncc = (float *)malloc((n + 1) * sizeof *ncc);
    uint8_t *kept = (uint8_t *)malloc(n + 1);
    size_t i, nt = 0, wb = 0;
    epr_status st;
    epr_features_refine_config_default(&rc);
    rc.radius = c->o->refine;
    rc.min_ncc = c->o->min_ncc;
    rc.loose = c->o->refine_loose;
    rc.recentre = 1;
    st = epr_features_refine_workspace_size(&rc, &wb);   /* the config's check */
    if (st == EPR_OK && (!sub || !lin || !ncc || !kept)) st = EPR_ERR_WORKSPACE;
    for (i = 0; st == EPR_OK && i < n; i++)
        if (rc_[pairs[i].a].b1 != pairs[i].b + 1) {
            sub[nt] = m[i];
            st = epr_features_refine_start(&c->cfg, &c->a.f[pairs[i].a], &c->b.f[pairs[i].b], lin + 4 * nt);
            todo[nt++] = i;
        }
    if (st == EPR_OK && nt > 0)   /* each thread its share of todo, in place */
        st = cli_refine_threads(c->pool, &rc, &c->a.g, &c->b.g, sub, lin, nt, sub, ncc, kept);
    for (i = 0; st == EPR_OK && i < nt; i++) {
        rcache *e = &rc_[pairs[todo[i]].a];
        e->b1 = pairs[todo[i]].b + 1;
        e->kept = kept[i];
        e->ncc = ncc[i];
        e->x0 = sub[i].x0;
        e->y0 = sub[i].y0;
        e->x1 = sub[i].x1;
        e->y1 = sub[i].y1;
    }
    free(sub); free(lin); free(ncc); free(kept);
    return st;
}

/* Refine m[*n] (pairs: their features) on the pixels
 * (through the cache) and keep, in order, those the refinement keeps and
 * that repeat no better one (m and pairs compacted). */
static epr_status refine_set(const mctx *c, rcache *cache, epr_match *m, epr_features_pair *pairs, size_t *n)
{
    size_t *todo = (size_t *)malloc((*n + 1) * sizeof *todo);
    uint8_t *kept = (uint8_t *)malloc(*n + 1);
    float *ncc = (float *)malloc((*n + 1) * sizeof *ncc);
    size_t i, j;
    epr_status st = !todo || !kept || !ncc ? EPR_ERR_WORKSPACE : refine_new(c, cache, m, pairs, *n, todo);
    for (i = 0; st == EPR_OK && i < *n; i++) {
        const rcache *e = &cache[pairs[i].a];
        kept[i] = e->kept;
        ncc[i] = e->ncc;
        if (e->kept) {
            m[i].x0 = e->x0;
            m[i].y0 = e->y0;
            m[i].x1 = e->x1;
            m[i].y1 = e->y1;
        }
    }
    if (st == EPR_OK) st = mark_repeats(m, ncc, kept, *n);   /* marks 2: repeats, dropped below */
    for (i = j = 0; st == EPR_OK && i < *n; i++)
        if (kept[i] == 1) {
            m[j] = m[i];
            pairs[j++] = pairs[i];
        }
    if (st == EPR_OK) *n = j;
    free(todo); free(kept); free(ncc);
    return st;
}

/* st (a try's last robust fit) unless the descriptor matches m[nm],
 * made without F, do not support F beyond chance (epr_features_verify):
 * guided matches are found along F's own lines, so a wrong F (e.g. fitted
 * to a chessboard's corners matched at random) finds matches that agree
 * with it, and its try would look clean. */
#define SUPPORT_PX 1.0
static epr_status supported(const epr_mat3 *F, const epr_match *m, size_t nm, epr_status st,
                            epr_features_support *sp)
{
    epr_status vs = epr_features_verify(F, m, nm, SUPPORT_PX, sp);
    return vs == EPR_OK ? st : vs;
}

/* Side in left-image px of the cells that spread the guided matches. */
#define GUIDED_CELL 80

/* At most o->guided_max (0: all) of the guided matches g[*n] (pairs:
 * their features) go on to the refinement and the last robust fit, spread
 * over the left image (epr_features_spread, GUIDED_CELL cells; within a
 * cell in their order: by left feature, i.e. pyramid level, then
 * detector score): a textured pair finds far more along F than the
 * rectifier needs, and each costs a refinement, a share of two robust
 * fits and of the ambiguity check. */
static epr_status cap_guided(const mctx *c, epr_match *g, epr_features_pair *pairs, size_t *n)
{
    size_t wb = 0;
    void *work;
    epr_status st;
    if (c->o->guided_max <= 0 || *n <= (size_t)c->o->guided_max) return EPR_OK;
    st = epr_features_spread_workspace_size(*n, c->a.g.width, c->a.g.height, GUIDED_CELL, &wb);
    work = st == EPR_OK ? malloc(wb) : NULL;
    if (st == EPR_OK)
        st = work ? epr_features_spread(g, pairs, *n, c->a.g.width, c->a.g.height, GUIDED_CELL,
                                        (size_t)c->o->guided_max, work, wb, n)
                  : EPR_ERR_WORKSPACE;
    free(work);
    return st;
}

static int by_value(const void *a, const void *b)
{
    double p = *(const double *)a, q = *(const double *)b;
    return p < q ? -1 : p > q;
}

/* The fit at --threshold (1 px) takes in matches that are off by a
 * steady fraction of a pixel, far above the refined matches' noise: a
 * chessboard's corners matched a square or two along the epipolar lines,
 * or not precisely on the corner, 0.4-2 px off the true F where the
 * others are 0.01-0.1 (epirect synth --target chessboard, seeds 1-100),
 * and they bend F by 0.5-0.9 px RMS. So F is fitted again (same seed) at
 * TIGHT_K times the inliers' noise (1.4826 times their median Sampson
 * distance, a Gaussian's sigma), at least TIGHT_MIN px, when that is
 * below the threshold. Measured, chessboards 1-100: K 2.5-3 none ok with
 * a wrong F, 3.5-5 two or three; TIGHT_MIN 0.1-0.2 the same, 0.25-0.3 one
 * (seed 91). Only where those errors live: when at least TIGHT_CORNERS
 * inliers are corners the refinement moved its left point onto (a
 * pattern of corners: 37-122 on those chessboards; books 2, synth640 3,
 * where the refit only loses matches: books' held-out norm 0.355 ->
 * 0.78). That fit only narrows the set: when it fails (its plane test,
 * made at a fifth of the threshold, calls near-planar texture planar),
 * the first fit stands; the plane test that decides is rectify's, on the
 * written set (confirm_written). */
#define TIGHT_K 3.0
#define TIGHT_MIN 0.2
#define TIGHT_CORNERS 16
static epr_status tighten(const epr_match *g, size_t n, epr_fundamental_ransac_params *rp, unsigned char *mask,
                          epr_fundamental_result *r)
{
    double *d = (double *)malloc((n + 1) * sizeof *d), t2;
    unsigned char *m2 = (unsigned char *)calloc(n + 1, 1);
    epr_fundamental_result r2;
    size_t i, k = 0;
    int use = 0;
    if (!d || !m2) {
        free(d); free(m2);
        return EPR_ERR_WORKSPACE;
    }
    for (i = 0; i < n; i++)
        if (mask[i] && epr_fundamental_sampson_distance(&r->F, &g[i], &d[k]) == EPR_OK) k++;
    qsort(d, k, sizeof *d, by_value);
    t2 = k > 0 ? TIGHT_K * 1.4826 * d[k / 2] : rp->threshold;
    t2 = t2 > TIGHT_MIN ? t2 : TIGHT_MIN;
    if (t2 < rp->threshold) {
        rp->threshold = t2;
        use = !EPR_FAILED(epr_fundamental_ransac(g, n, rp, m2, &r2));
    }
    if (use) {
        memcpy(mask, m2, n);
        *r = r2;
    }
    free(d); free(m2);
    return EPR_OK;
}

/* How many of g[n] with mask set have a left point off their feature's
 * (pairs): the refinement moved it onto a corner. */
static size_t corners_in(const mctx *c, const epr_match *g, const epr_features_pair *pairs,
                         const unsigned char *mask, size_t n)
{
    size_t i, k = 0;
    for (i = 0; i < n; i++) {
        const epr_feature *f = &c->a.f[pairs[i].a];
        k += mask[i] && (g[i].x0 != (double)f->x || g[i].y0 != (double)f->y);
    }
    return k;
}

/* One try with RANSAC seed `seed`: F on the descriptor matches m[nm],
 * guided matches (library, default band 2 px) into g[cap] (pairs[cap]
 * their indices), refined on the pixels, F again with its mask; the
 * counts into *s. That F must pass supported(). */
static epr_status attempt(const mctx *c, uint32_t seed, const epr_match *m, size_t nm, epr_match *g,
                          epr_features_pair *pairs, size_t cap, unsigned char *mask,
                          cli_match_result *s)
{
    epr_fundamental_ransac_params rp;
    epr_fundamental_result r;
    epr_status st;
    epr_fundamental_ransac_params_default(&rp);
    rp.seed = seed;
    st = epr_fundamental_ransac(m, nm, &rp, mask, &r);
    if (EPR_FAILED(st)) return st;
    st = cli_guided_threads(c->pool, &r.F, c->a.f, c->a.n, c->b.f, c->b.n, g, pairs, cap, &s->guided);
    if (st == EPR_OK) st = cap_guided(c, g, pairs, &s->guided);
    if (st == EPR_OK && c->o->refine > 0) st = refine_set(c, c->cache, g, pairs, &s->guided);
    if (EPR_FAILED(st)) return st;
    memset(mask, 0, cap);
    epr_fundamental_ransac_params_default(&rp);
    rp.threshold = c->o->threshold;
    st = epr_fundamental_ransac(g, s->guided, &rp, mask, &r);
    if (EPR_FAILED(st)) return st;
    s->fit_inliers = r.inliers;   /* what the tries and the coarse pass compare */
    if (corners_in(c, g, pairs, mask, s->guided) >= TIGHT_CORNERS && tighten(g, s->guided, &rp, mask, &r) != EPR_OK)
        return EPR_ERR_WORKSPACE;
    s->F = r.F;
    s->inliers = r.inliers;
    return supported(&r.F, m, nm, st, &s->support);
}

/* The descriptor matches of a[na] and b[nb] (epr_features_match_work,
 * over c's threads). */
static epr_status match_work(const mctx *c, const epr_feature *a, size_t na, const epr_feature *b, size_t nb,
                             const epr_features_match_config *mc, epr_match *m, epr_features_pair *pairs,
                             size_t cap, size_t *count)
{
    return cli_match_threads(c->pool, a, na, b, nb, mc, m, pairs, cap, count);
}

/* Side in input px of the cells of the coarse pass's subset. */
#define COARSE_CELL 80

/* Into idx[*nk] (ascending) a well-spread strong subset of at most k of
 * s's features: each feature ranked among those of its pyramid level in
 * its COARSE_CELL cell (the features come by level, then by descending
 * score), the ranks taken in turn 0, 1, ..., the last one by index. */
static epr_status spread_subset(const mside *s, size_t k, uint32_t *idx, size_t *nk)
{
    size_t gx = (size_t)(s->g.width + COARSE_CELL - 1) / COARSE_CELL;
    size_t gy = (size_t)(s->g.height + COARSE_CELL - 1) / COARSE_CELL;
    uint32_t *cnt = (uint32_t *)malloc((gx * gy + s->n + 1) * sizeof *cnt), *hist, *rank = idx;
    size_t i, r = 0, below = 0, take;
    if (!cnt) return EPR_ERR_WORKSPACE;
    hist = cnt + gx * gy;
    memset(hist, 0, (s->n + 1) * sizeof *hist);
    for (i = 0; i < s->n; i++) {
        size_t cx = (size_t)(s->f[i].x < 0 ? 0 : s->f[i].x) / COARSE_CELL;
        size_t cy = (size_t)(s->f[i].y < 0 ? 0 : s->f[i].y) / COARSE_CELL;
        if (i == 0 || s->f[i].level != s->f[i - 1].level) memset(cnt, 0, gx * gy * sizeof *cnt);
        cx = cx < gx ? cx : gx - 1;
        cy = cy < gy ? cy : gy - 1;
        rank[i] = cnt[cy * gx + cx]++;   /* idx holds the ranks until the selection */
        hist[rank[i]]++;
    }
    while (r < s->n && below + hist[r] < k) below += hist[r++];
    take = k - below;   /* of rank r, in index order */
    for (i = *nk = 0; i < s->n; i++)
        if (rank[i] < r || (rank[i] == r && take > 0 && take--)) idx[(*nk)++] = (uint32_t)i;
    free(cnt);
    return EPR_OK;
}

/* The descriptor matches among the subsets (spread_subset, k per image)
 * of c's features, their pairs indexing the whole feature arrays. */
static epr_status match_subset(const mctx *c, const epr_features_match_config *mc, size_t k, epr_match *m,
                               epr_features_pair *pairs, size_t cap, size_t *count)
{
    uint32_t *ia = (uint32_t *)malloc((c->a.n + c->b.n + 1) * sizeof *ia), *ib = ia ? ia + c->a.n : NULL;
    epr_feature *fa = (epr_feature *)malloc((2 * k + 1) * sizeof *fa);
    size_t na = 0, nb = 0, i;
    epr_status st = !ia || !fa ? EPR_ERR_WORKSPACE : spread_subset(&c->a, k, ia, &na);
    if (st == EPR_OK) st = spread_subset(&c->b, k, ib, &nb);
    for (i = 0; st == EPR_OK && i < na + nb; i++)
        fa[i] = i < na ? c->a.f[ia[i]] : c->b.f[ib[i - na]];
    if (st == EPR_OK) st = match_work(c, fa, na, fa + na, nb, mc, m, pairs, cap, count);
    for (i = 0; st == EPR_OK && i < *count; i++) {
        pairs[i].a = ia[pairs[i].a];
        pairs[i].b = ib[pairs[i].b];
    }
    free(ia); free(fa);
    return st;
}

/* The written inliers g[mask] through the first robust fit that rectify
 * makes of a match file (RANSAC defaults, seed 1): a set it calls planar
 * (one plane or a repeated pattern explains it, e.g. a chessboard matched
 * a square off) is refused here too, so that match never reports ok for
 * matches that do not fix F. */
static epr_status confirm_written(const epr_match *g, const unsigned char *mask, size_t n)
{
    epr_match *w = (epr_match *)malloc((n + 1) * sizeof *w);
    unsigned char *wm = (unsigned char *)malloc(n + 1);
    epr_fundamental_ransac_params rp;
    epr_fundamental_result r;
    size_t i, k = 0;
    epr_status st = !w || !wm ? EPR_ERR_WORKSPACE : epr_fundamental_ransac_params_default(&rp);
    for (i = 0; st == EPR_OK && i < n; i++)
        if (mask[i]) w[k++] = g[i];
    if (st == EPR_OK) st = epr_fundamental_ransac(w, k, &rp, wm, &r);
    free(w); free(wm);
    return st == EPR_ERR_PLANAR || st == EPR_ERR_WORKSPACE ? st : EPR_OK;
}

/* Refuse (planar) written inliers g[mask] (pairs: their features) that
 * an ambiguous part bends: epr_features_ambiguity_verdict, defaults (a
 * repeated pattern along the epipolar lines, a chessboard, tiles, gives
 * matches a period or two off: a fake plane that a bent F takes in; the
 * echo test misses it when the off-plane inliers are not the plane's own
 * points). Measured on chessboard scenes, see MATCHER.md. */
static epr_status check_ambiguous(const mctx *c, const epr_mat3 *F, const epr_match *g,
                                  const epr_features_pair *pairs, const unsigned char *mask, size_t n)
{
    epr_match *w = (epr_match *)malloc((n + 1) * sizeof *w);
    epr_features_pair *p = (epr_features_pair *)malloc((n + 1) * sizeof *p);
    size_t i, k = 0, wb = 0;
    void *work = NULL;
    epr_status st = !w || !p ? EPR_ERR_WORKSPACE : EPR_OK;
    for (i = 0; st == EPR_OK && i < n; i++)
        if (mask[i]) {
            w[k] = g[i];
            p[k++] = pairs[i];
        }
    if (st == EPR_OK) st = epr_features_ambiguity_verdict_workspace_size(k, c->b.n, &wb);
    if (st == EPR_OK) st = (work = malloc(wb)) ? EPR_OK : EPR_ERR_WORKSPACE;
    if (st == EPR_OK)
        st = epr_features_ambiguity_verdict(F, c->a.f, c->a.n, c->b.f, c->b.n, w, p, k, NULL, work, wb, NULL);
    free(w); free(p); free(work);
    return st;
}

/* The buffers of the tries, cap entries each: descriptor matches m and
 * their pairs, the current try's guided matches tg and mask tm, the best
 * try's g and mask (the two swapped when a try is better). */
typedef struct mbufs {
    epr_match *m, *tg, *g;
    unsigned char *tm, *mask;
    epr_features_pair *pairs, *gp;   /* the current try's pairs, the best's */
    size_t cap;
} mbufs;

/* A try that stops the tries: status OK, at least half of the guided
 * matches inliers (of the fit at --threshold). */
static int clean(epr_status st, const cli_match_result *s)
{
    return st == EPR_OK && 2 * s->fit_inliers >= s->guided;
}

/* Up to n attempts (RANSAC seeds 1..n) on the descriptor matches
 * b->m[s->matches]: the one with the most final inliers into b->g,
 * b->mask and *s; its status returned. They stop at the first clean one:
 * later seeds rarely do better then, and each try costs three robust fits. */
static epr_status tries(const mctx *c, mbufs *b, uint32_t n, cli_match_result *s)
{
    epr_status best = EPR_ERR_TOO_FEW_MATCHES;
    uint32_t seed;
    for (seed = 1; seed <= n && !clean(best, s); seed++) {
        cli_match_result t = *s;
        epr_status ts = attempt(c, seed, b->m, s->matches, b->tg, b->pairs, b->cap, b->tm, &t);
        if (!EPR_FAILED(ts) && (EPR_FAILED(best) || t.fit_inliers > s->fit_inliers)) {
            epr_match *sw = b->g;
            unsigned char *sm = b->mask;
            epr_features_pair *sp = b->gp;
            b->g = b->tg; b->tg = sw; b->mask = b->tm; b->tm = sm;
            b->gp = b->pairs; b->pairs = sp;
            *s = t;
            best = ts;
        } else if (EPR_FAILED(best)) {
            best = ts;
        }
    }
    return best;
}

/* The two checks of a try's written inliers g[mask] (gp: their pairs)
 * under F: confirm_written's status returned, check_ambiguous's into *amb
 * (what counts only when the first is OK). With threads, at once (both
 * only read); else the second only when the first passes. */
typedef struct checks {
    const mctx *c;
    const epr_mat3 *F;
    const epr_match *g;
    const epr_features_pair *gp;
    const unsigned char *mask;
    size_t n;
    epr_status st[2];
} checks;

static void check_task(void *ctx, int k)
{
    checks *h = (checks *)ctx;
    h->st[k] = k == 0 ? confirm_written(h->g, h->mask, h->n) : check_ambiguous(h->c, h->F, h->g, h->gp, h->mask, h->n);
}

static epr_status both_checks(const mctx *c, const epr_mat3 *F, const epr_match *g, const epr_features_pair *gp,
                              const unsigned char *mask, size_t n, epr_status *amb)
{
    checks h = {c, F, g, gp, mask, n, {EPR_OK, EPR_OK}};
    if (c->pool) {
        cli_pool_run(c->pool, 2, check_task, &h);
    } else {
        check_task(&h, 0);
        if (h.st[0] == EPR_OK) check_task(&h, 1);
    }
    *amb = h.st[1];
    return h.st[0];
}

/* The coarse pass's try is the answer only when at least COARSE_CLEAN
 * percent of its guided matches are inliers, a stricter test than clean's
 * half: 95.6-99.8% on the synth scenes without a chessboard
 * (match_scenes.py, 1000 features), 87-95% on 22 chessboard scenes and 53%
 * on rig_dev (800), where a wrong F of a subset can still look clean. A
 * subset with fewer than COARSE_MIN descriptor matches (before the
 * refinement) is not tried: books has about a dozen, the clean tries
 * measured 39 or more. */
#define COARSE_CLEAN 95
#define COARSE_MIN 32

/* The coarse pass: descriptor matches among a spread strong subset of
 * o->coarse features per image (match_subset), refined, one try (guided
 * matching over all features). Into *s and b only when that try passes
 * COARSE_CLEAN and confirm_written (*amb: its check_ambiguous, both_checks);
 * else *done 0 and the caller makes the full pass. */
static epr_status coarse_pass(const mctx *c, const epr_features_match_config *mc, mbufs *b,
                              cli_match_result *s, int *done, epr_status *amb)
{
    cli_match_result t = *s;
    epr_status st = match_subset(c, mc, (size_t)c->o->coarse, b->m, b->pairs, b->cap, &t.matches), best;
    *done = 0;
    if (st != EPR_OK || t.matches < COARSE_MIN) return st;
    if (c->o->refine > 0) st = refine_set(c, c->cache, b->m, b->pairs, &t.matches);
    if (st != EPR_OK) return st;
    best = tries(c, b, 1, &t);
    t.coarse = 1;
    if (best != EPR_OK || 100 * t.fit_inliers < COARSE_CLEAN * t.guided) return EPR_OK;
    st = both_checks(c, &t.F, b->g, b->gp, b->mask, t.guided, amb);
    if (st == EPR_OK) *s = t, *done = 1;
    return st == EPR_ERR_PLANAR ? EPR_OK : st;
}

/* Descriptor matches (the coarse pass first when o->coarse is at most
 * half of a side's feature count: else it saves little; then, unless that
 * settled the pair, among every feature), then up to MATCH_TRIES tries:
 * the one with the most final inliers gives *g and *mask (malloc'ed), and
 * its inliers then pass confirm_written. A try of the full pass depends
 * only on its seed: a pair the coarse pass does not settle gets the full
 * pass's answer. */
#define MATCH_TRIES 5
static epr_status pipeline(const mctx *c, cli_match_result *s, epr_match **g, unsigned char **mask)
{
    size_t cap = (c->a.n > c->b.n ? c->a.n : c->b.n) + 1;
    mbufs b;
    epr_features_match_config mc;
    epr_status st, best = EPR_ERR_TOO_FEW_MATCHES, amb = EPR_OK;
    int done = 0;
    epr_features_match_config_default(&mc);
    mc.ratio = c->o->ratio;
    b.cap = cap;
    b.m = (epr_match *)malloc(cap * sizeof *b.m);
    b.tg = (epr_match *)malloc(cap * sizeof *b.tg);
    b.g = (epr_match *)malloc(cap * sizeof *b.g);
    b.tm = (unsigned char *)calloc(cap, 1);
    b.mask = (unsigned char *)calloc(cap, 1);
    b.pairs = (epr_features_pair *)malloc(cap * sizeof *b.pairs);
    b.gp = (epr_features_pair *)malloc(cap * sizeof *b.gp);
    st = !b.m || !b.tg || !b.g || !b.tm || !b.mask || !b.pairs || !b.gp ? EPR_ERR_WORKSPACE : EPR_OK;
    if (st == EPR_OK && c->o->coarse > 0 && 2 * (size_t)c->o->coarse <= (c->a.n > c->b.n ? c->a.n : c->b.n))
        st = coarse_pass(c, &mc, &b, s, &done, &amb);
    if (done) best = EPR_OK;
    if (st == EPR_OK && !done) st = match_work(c, c->a.f, c->a.n, c->b.f, c->b.n, &mc, b.m, b.pairs, cap, &s->matches);
    if (st == EPR_OK && !done && c->o->refine > 0) st = refine_set(c, c->cache, b.m, b.pairs, &s->matches);
    if (st == EPR_OK && !done) best = tries(c, &b, MATCH_TRIES, s);
    *g = b.g;
    *mask = b.mask;
    if (st == EPR_OK && !done && !EPR_FAILED(best)) st = both_checks(c, &s->F, *g, b.gp, *mask, s->guided, &amb);
    if (st == EPR_OK && !EPR_FAILED(best)) st = amb;   /* check_ambiguous's */
    free(b.m); free(b.tg); free(b.tm); free(b.pairs); free(b.gp);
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
    dpair d;
    epr_feature *const *f = d.f;
    unsigned char *const *gray = d.g;
    const size_t *n = d.n;
    int k;
    const char *text = "";
    mctx c;
    memset(r, 0, sizeof *r);
    c.pool = cli_pool_start(p->threads);
    r->st = detect_both(im, names, p, c.pool, &d, err, errlen);
    r->features_left = n[0];
    r->features_right = n[1];
    if (r->st == EPR_OK) {
        epr_match *g = NULL;
        unsigned char *mask = NULL;
        mside sa = {f[0], n[0], {gray[0], (size_t)im[0]->w, im[0]->w, im[0]->h}};
        mside sb = {f[1], n[1], {gray[1], (size_t)im[1]->w, im[1]->w, im[1]->h}};
        c.o = p;
        c.a = sa;
        c.b = sb;
        detect_config(p, im[0]->w, im[0]->h, &c.cfg);
        c.cache = (rcache *)calloc(n[0] + 1, sizeof *c.cache);
        r->st = c.cache ? pipeline(&c, r, &g, &mask) : EPR_ERR_WORKSPACE;
        free(c.cache);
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
    cli_buf_free(f[0], (size_t)p->max * sizeof *f[0]);
    cli_buf_free(f[1], (size_t)p->max * sizeof *f[1]);
    cli_buf_free(gray[0], (size_t)im[0]->w * (size_t)im[0]->h);
    cli_buf_free(gray[1], (size_t)im[1]->w * (size_t)im[1]->h);
    cli_pool_stop(c.pool);
    if (k != CLI_OK) cli_match_result_free(r);
    return k;
}

/* The two images decoded, at once with two threads or more (libpng and
 * libjpeg keep their state per image); the first failure (left first)
 * into err, both freed then. 0 or -1. */
typedef struct lpair {
    const char *const *in;
    cli_image *im;
    int rc[2];
    char err[2][512];
} lpair;

static void load_task(void *ctx, int k)
{
    lpair *l = (lpair *)ctx;
    l->rc[k] = cli_png_load(l->in[k], &l->im[k], l->err[k], sizeof l->err[k]);
}

static int load_both(const char *const in[2], cli_image im[2], int threads, char *err, size_t errlen)
{
    lpair l;
    int k;
    memset(&l, 0, sizeof l);
    l.in = in;
    l.im = im;
    if (threads > 1) cli_thread_run(2, load_task, &l);
    for (k = 0; k < 2; k++) {
        if (threads <= 1) load_task(&l, k);
        if (l.rc[k] != 0) {
            snprintf(err, errlen, "%s", l.err[k]);
            cli_image_free(&im[0]);
            cli_image_free(&im[1]);
            return -1;
        }
    }
    return 0;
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
    if (o.p.refine == 1) {
        cli_error(k_cmd, "--refine: 0 (off) or a patch half-side of 2..%d", EPR_FEATURES_REFINE_MAX_RADIUS);
        return CLI_BAD_INPUT;
    }
    memset(&s, 0, sizeof s);
    memset(im, 0, sizeof im);
    if (load_both(o.in, im, o.p.threads, err, sizeof err) != 0) {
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
