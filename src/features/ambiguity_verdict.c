/* The ambiguity verdict: whether matches that a repeated pattern makes
 * ambiguous along their epipolar lines (ambiguity.c) bend the robust F of
 * a match set, the pattern's plane (kernel/homography.h) left out too.
 * Measured on chessboard scenes: tools/bench/MATCHER.md. */
#include <math.h>
#include <string.h>
#include "features_internal.h"
#include "kernel/homography.h"

epr_status epr_features_ambiguity_verdict_config_default(epr_features_ambiguity_verdict_config *cfg)
{
    if (!cfg)
        return EPR_ERR_NULL;
    epr_features_ambiguity_config_default(&cfg->ambiguity);
    cfg->min_ambiguous = 8;
    cfg->plane_px = 3.0;
    cfg->plane_tries = 500;
    cfg->plane_confidence = 0.999;
    cfg->plane_seed = 1;
    return EPR_OK;
}

/* Workspace: 7 bytes of alignment slack, 2 n matches (the ambiguous ones
 * then the others, then the ambiguous ones off the first plane), n flags,
 * n bytes of inlier mask, the ambiguity check's workspace. */
static size_t verdict_bytes(size_t n, size_t amb) { return 7 + 2 * n * sizeof(epr_match) + 2 * n + amb; }

epr_status epr_features_ambiguity_verdict_workspace_size(size_t n, size_t nb, size_t *bytes)
{
    size_t amb = 0;
    epr_status s = !bytes ? EPR_ERR_NULL : epr_features_ambiguity_workspace_size(nb, &amb);
    if (s == EPR_OK && n > EPR_FEATURES_MAX_FEATURES)
        s = EPR_ERR_SIZE;
    if (s == EPR_OK)
        *bytes = verdict_bytes(n, amb);
    return s;
}

/* How many of a[na] the robust F of u[nu] (epr_fundamental_ransac
 * defaults: rectify's first fit) keeps as inliers; that fit's status. um:
 * nu bytes. */
static epr_status kept_by(const epr_match *u, size_t nu, const epr_match *a, size_t na, unsigned char *um,
                          size_t *in)
{
    epr_fundamental_ransac_params rp;
    epr_fundamental_result r;
    epr_status st = epr_fundamental_ransac_params_default(&rp);
    size_t i;
    *in = 0;
    if (st == EPR_OK)
        st = epr_fundamental_ransac(u, nu, &rp, um, &r);
    for (i = 0; !EPR_FAILED(st) && i < na; i++) {
        double d;
        *in += epr_fundamental_sampson_distance(&r.F, &a[i], &d) == EPR_OK && d < rp.threshold;
    }
    return st;
}

/* A lattice is planar and its matches a period off are those of another
 * plane, so every match on that plane is as uncertain as its flagged
 * ones, flagged or not (a corner whose look-alike the detector missed, or
 * left just outside the band, is matched a period off like its
 * neighbours). The pattern's plane P2: the dominant plane of the ambiguous ones w[na]
 * off the dominant plane P1 of all of w[n] (the ambiguous ones, then the
 * others u = w + na: P1 a wall, one homography; what fixes F lies off it,
 * and P2 decides F when the rest off P1 is thin). The matches of u on P2
 * and off P1 are moved out of u (u keeps its order) when P2 holds at least
 * min_ambiguous ambiguous ones; *nu: the others left. off: na entries. */
static void plane_out(const epr_features_ambiguity_verdict_config *c, epr_match *w, size_t na, size_t n,
                      epr_match *off, size_t *nu)
{
    epr_k_hom_ransac_cfg hc;
    epr_k_hom H1, H2;
    epr_k_lcg r;
    epr_match *u = w + na;
    size_t i, k = 0, no = 0;
    hc.px2 = c->plane_px * c->plane_px;
    hc.conf = c->plane_confidence;
    hc.tries = c->plane_tries;
    *nu = n - na;
    r.s = c->plane_seed;
    epr_k_hom_ransac(w, n, &hc, &r, &H1);
    for (i = 0; i < na; i++)
        if (!(epr_k_hom_err2(&H1, &w[i]) < hc.px2)) off[no++] = w[i];
    r.s = c->plane_seed;
    if (no < 4 || epr_k_hom_ransac(off, no, &hc, &r, &H2) < c->min_ambiguous)
        return;
    for (i = 0; i < n - na; i++)
        if (!(epr_k_hom_err2(&H2, &u[i]) < hc.px2) || epr_k_hom_err2(&H1, &u[i]) < hc.px2) u[k++] = u[i];
    *nu = k;
}

/* The config's own fields (the ambiguity part: epr_features_ambiguous). */
static epr_status verdict_config_check(const epr_features_ambiguity_verdict_config *c)
{
    if (!isfinite(c->plane_px) || !isfinite(c->plane_confidence))
        return EPR_ERR_NOT_FINITE;
    if (c->min_ambiguous < 1 || c->min_ambiguous > EPR_FEATURES_MAX_FEATURES || !(c->plane_px > 0.0) ||
        c->plane_px > 1e150 || c->plane_tries < 1 || c->plane_tries > 100000 ||
        !(c->plane_confidence > 0.0 && c->plane_confidence < 1.0))
        return EPR_ERR_ARG;
    return EPR_OK;
}

/* Every input but the workspace's size. */
static epr_status verdict_check(const epr_mat3 *F, const epr_feature *a, size_t na, const epr_feature *b, size_t nb,
                                const epr_match *m, const epr_features_pair *pairs, size_t n,
                                const epr_features_ambiguity_verdict_config *c)
{
    size_t i;
    epr_status s = epr_features_ambiguity_check(F, a, na, b, nb, pairs, n, &c->ambiguity);
    if (s == EPR_OK)
        s = verdict_config_check(c);
    for (i = 0; s == EPR_OK && i < n; i++)
        if (!isfinite(m[i].x0) || !isfinite(m[i].y0) || !isfinite(m[i].x1) || !isfinite(m[i].y1))
            s = EPR_ERR_NOT_FINITE;
    return s;
}

/* The verdict on the split matches w[n] (the ambiguous ones first, na of
 * them), from the unambiguous ones' robust F and, with the pattern's
 * plane left out, the rest's. The first must also leave fewer than
 * min_ambiguous or an eighth: so many a period off bend a written F
 * while the rest keep the half (chessboard 144: 9 of 55; a right F
 * leaves at most 10 of 131, synth seed 2 rotation 30); the rest's F gets
 * only the half rule, its own fit being loose when the pattern held F.
 * off: na entries; um: n bytes. */
static epr_status verdict_run(const epr_features_ambiguity_verdict_config *c, epr_match *w, size_t na, size_t n,
                              epr_match *off, unsigned char *um, epr_features_ambiguity_verdict_info *info)
{
    size_t nu = n - na, nr = nu;
    epr_status st = kept_by(w + na, nu, w, na, um, &info->kept);
    if (EPR_FAILED(st) || 2 * info->kept < na || (na - info->kept >= c->min_ambiguous && 8 * (na - info->kept) >= na))
        return EPR_ERR_PLANAR;
    plane_out(c, w, na, n, off, &nr);
    info->on_pattern = nu - nr;
    if (nr < nu) {   /* the rest's verdict, when it has one */
        st = kept_by(w + na, nr, w, na, um, &info->kept_rest);
        if (!EPR_FAILED(st) && 2 * info->kept_rest < na)
            return EPR_ERR_PLANAR;
    }
    return EPR_OK;
}

epr_status epr_features_ambiguity_verdict(const epr_mat3 *F, const epr_feature *a, size_t na,
                                          const epr_feature *b, size_t nb, const epr_match *m,
                                          const epr_features_pair *pairs, size_t n,
                                          const epr_features_ambiguity_verdict_config *cfg, void *work,
                                          size_t work_bytes, epr_features_ambiguity_verdict_info *info)
{
    epr_features_ambiguity_verdict_config c;
    epr_features_ambiguity_verdict_info in;
    epr_match *w;
    uint8_t *flag;
    size_t amb = 0, cnt = 0, i, ka = 0, ku;
    epr_status s;
    memset(&in, 0, sizeof in);
    if (info)
        *info = in;
    if (!F || !a || !b || !m || !pairs || !work)
        return EPR_ERR_NULL;
    if (cfg)
        c = *cfg;
    else
        epr_features_ambiguity_verdict_config_default(&c);
    s = verdict_check(F, a, na, b, nb, m, pairs, n, &c);
    if (s == EPR_OK)
        s = epr_features_ambiguity_workspace_size(nb, &amb);
    if (s == EPR_OK && work_bytes < verdict_bytes(n, amb))
        s = EPR_ERR_WORKSPACE;
    if (s != EPR_OK)
        return s;
    w = (epr_match *)(void *)((uint8_t *)work + ((8 - (uintptr_t)work % 8) % 8));
    flag = (uint8_t *)(w + 2 * n);
    s = epr_features_ambiguous(F, a, na, b, nb, pairs, n, &c.ambiguity, flag + 2 * n, amb, flag, &cnt);
    in.ambiguous = cnt;
    for (i = 0, ku = cnt; s == EPR_OK && i < n; i++)   /* ambiguous first, both in order */
        w[flag[i] ? ka++ : ku++] = m[i];
    if (s == EPR_OK && cnt >= c.min_ambiguous)
        s = verdict_run(&c, w, cnt, n, w + n, flag + n, &in);
    if (info && (s == EPR_OK || s == EPR_ERR_PLANAR))
        *info = in;
    return s;
}
