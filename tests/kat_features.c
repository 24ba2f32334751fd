/* Known-answer vectors of the features module: a seeded texture, its warp
 * by a known homography through the integer remap, the features of both
 * and their matches, as CRC32s identical on host and Cortex-M4. */
#include <string.h>
#include "kat_features.h"
#include "epirect/remap.h"

#define KAT_W 256
#define KAT_H 192
#define KAT_MAXF 300
/* Golden values: features of the texture, of its warp, and the matches. */
#define KAT_CRC_A 0x576eecc8u
#define KAT_CRC_B 0x683d1097u
#define KAT_CRC_M 0xd0e24a97u
/* The matches refined on the pixels (epr_features_refine) and their flags. */
#define KAT_CRC_R 0x130db4dcu

static uint32_t xs32(uint32_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return *s;
}

void kat_features_texture(uint32_t seed, int w, int h, uint8_t *img, uint8_t *tmp)
{
    uint32_t s = seed ? seed : 1u;
    int n = w * h / 300, i, x, y;
    memset(tmp, 128, (size_t)w * (size_t)h);
    for (i = 0; i < n; i++) {
        int rw = 3 + (int)(xs32(&s) % 40u), rh = 3 + (int)(xs32(&s) % 40u);
        int x0 = (int)(xs32(&s) % (uint32_t)w) - rw / 2, y0 = (int)(xs32(&s) % (uint32_t)h) - rh / 2;
        uint8_t v = (uint8_t)(xs32(&s) & 255u);
        for (y = y0 < 0 ? 0 : y0; y < y0 + rh && y < h; y++)
            for (x = x0 < 0 ? 0 : x0; x < x0 + rw && x < w; x++)
                tmp[(size_t)y * (size_t)w + (size_t)x] = v;
    }
    for (y = 0; y < h; y++) {
        for (x = 0; x < w; x++) {
            int sum = 0, dx, dy;
            for (dy = -1; dy <= 1; dy++)
                for (dx = -1; dx <= 1; dx++) {
                    int xx = x + dx < 0 ? 0 : (x + dx >= w ? w - 1 : x + dx);
                    int yy = y + dy < 0 ? 0 : (y + dy >= h ? h - 1 : y + dy);
                    sum += tmp[(size_t)yy * (size_t)w + (size_t)xx];
                }
            img[(size_t)y * (size_t)w + (size_t)x] = (uint8_t)((sum + 4) / 9);
        }
    }
}

epr_status kat_features_warp(const epr_mat3 *H, const uint8_t *src, int sw, int sh, uint8_t *dst,
                             int dw, int dh, void *buf, size_t buf_bytes)
{
    epr_remap_params p;
    epr_remap_plan *plan;
    size_t plan_bytes, scratch_bytes;
    epr_status s = epr_remap_params_default(&p, sw, sh, dw, dh, EPR_REMAP_PIX_GRAY8);
    p.border = EPR_REMAP_BORDER_REPLICATE;
    if (s == EPR_OK)
        s = epr_remap_plan_size(&p, &plan_bytes);
    if (s != EPR_OK)
        return s;
    plan_bytes = (plan_bytes + 15u) & ~(size_t)15u;
    if (plan_bytes > buf_bytes)
        return EPR_ERR_WORKSPACE;
    s = epr_remap_plan_init(H, &p, buf, plan_bytes, &plan);
    if (s == EPR_OK)
        s = epr_remap_scratch_size(plan, &scratch_bytes);
    if (s != EPR_OK)
        return s;
    if (plan_bytes + scratch_bytes > buf_bytes)
        return EPR_ERR_WORKSPACE;
    return epr_remap_frame(plan, src, (size_t)sw, dst, (size_t)dw, (unsigned char *)buf + plan_bytes,
                           scratch_bytes);
}

static uint32_t crc_bytes(uint32_t crc, const void *p, size_t n)
{
    const unsigned char *b = (const unsigned char *)p;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        crc ^= b[i];
        for (k = 0; k < 8; k++)
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return crc;
}

/* Fields one by one (no padding), little-endian on both targets. */
uint32_t kat_features_crc_features(const epr_feature *f, size_t n)
{
    uint32_t crc = 0xFFFFFFFFu;
    size_t i;
    for (i = 0; i < n; i++) {
        crc = crc_bytes(crc, &f[i].x, sizeof f[i].x);
        crc = crc_bytes(crc, &f[i].y, sizeof f[i].y);
        crc = crc_bytes(crc, &f[i].score, sizeof f[i].score);
        crc = crc_bytes(crc, &f[i].angle, sizeof f[i].angle);
        crc = crc_bytes(crc, &f[i].level, 1);
        crc = crc_bytes(crc, &f[i].angle_bin, 1);
        crc = crc_bytes(crc, f[i].desc, sizeof f[i].desc);
    }
    return ~crc;
}

uint32_t kat_features_crc_matches(const epr_match *m, size_t n)
{
    return ~crc_bytes(0xFFFFFFFFu, m, n * sizeof *m);
}

/* The ambiguity verdict (epr_features_ambiguity_verdict, defaults) on a
 * rectified pair (F: y1 = y0): 40 background matches of random disparity,
 * and a 6 x 5 lattice of look-alike corners (rows 40 px apart, disparity 20)
 * matched right (OK) or a row off (PLANAR: the background's F keeps
 * none of the 24 ambiguous ones). Returns the number of failures. */
static int kat_verdict(FILE *log, void *work, size_t bytes)
{
    static epr_feature fa[70], fb[70];
    static epr_match m[70];
    static epr_features_pair p[70];
    const epr_mat3 F = {{0, 0, 0, 0, 0, -1, 0, 1, 0}};
    uint32_t r = 777u;
    int shift, fails = 0;
    for (shift = 0; shift < 2; shift++) {
        size_t i, k;
        epr_status st;
        for (i = 0; i < 70; i++) {
            double x = i < 40 ? 8 + xs32(&r) % 240 : 40 + 30.0 * ((i - 40) % 6);
            double y = i < 40 ? 8 + xs32(&r) % 176 : 16 + 40.0 * (double)((i - 40) / 6);
            double d = i < 40 ? 5 + xs32(&r) % 36 : 20;
            fa[i].x = (float)x;
            fa[i].y = (float)y;
            fb[i].x = (float)(x - d);
            fb[i].y = (float)(y + (i < 40 ? 0 : 40 * shift));
            for (k = 0; k < EPR_FEATURES_DESC_BYTES; k++)
                fa[i].desc[k] = fb[i].desc[k] = (uint8_t)(i < 40 ? xs32(&r) : 0xA5);
            m[i].x0 = fa[i].x;
            m[i].y0 = fa[i].y;
            m[i].x1 = fb[i].x;
            m[i].y1 = fb[i].y;
            p[i].a = p[i].b = (uint32_t)i;
            p[i].distance = 0;
        }
        st = epr_features_ambiguity_verdict(&F, fa, 70, fb, 70, m, p, 70, NULL, work, bytes, NULL);
        if (st != (shift ? EPR_ERR_PLANAR : EPR_OK)) {
            fprintf(log, "kat_features: ambiguity verdict, lattice shift %d: status %d\n", shift, (int)st);
            fails++;
        }
    }
    return fails;
}

int kat_features(FILE *log)
{
    /* uint64_t storage keeps the buffers 8-byte aligned. */
    static uint64_t a64[KAT_W * KAT_H / 8], b64[KAT_W * KAT_H / 8], t64[KAT_W * KAT_H / 8];
    static uint64_t work64[65536 / 8];
    static epr_feature fa[KAT_MAXF], fb[KAT_MAXF];
    static epr_match m[KAT_MAXF], mr[KAT_MAXF];
    static epr_features_pair pr[KAT_MAXF];
    static float lin[4 * KAT_MAXF];
    static uint8_t kept[KAT_MAXF];
    uint8_t *a = (uint8_t *)a64, *b = (uint8_t *)b64;
    /* rotation 0.2 rad (literals: no libm in the golden path), zoom 1.25 */
    const double c = 0.9800665778412416, s = 0.19866933079506122, z = 1.25, cx = KAT_W / 2.0, cy = KAT_H / 2.0;
    epr_mat3 H = {{z * c, -z * s, 0, z * s, z * c, 0, 0, 0, 1}};
    epr_features_config cfg;
    size_t na = 0, nb = 0, nm = 0, nk = 0, i;
    uint32_t ca, cb, cm, cr;
    epr_features_gray ga = {NULL, KAT_W, KAT_W, KAT_H}, gb = {NULL, KAT_W, KAT_W, KAT_H};
    epr_status st;
    H.m[2] = cx - H.m[0] * cx - H.m[1] * cy;
    H.m[5] = cy - H.m[3] * cx - H.m[4] * cy;
    kat_features_texture(12345u, KAT_W, KAT_H, a, (uint8_t *)t64);
    st = kat_features_warp(&H, a, KAT_W, KAT_H, b, KAT_W, KAT_H, work64, sizeof work64);
    epr_features_config_default(&cfg);
    cfg.max_features = KAT_MAXF;
    cfg.levels = 3;
    if (st == EPR_OK)
        st = epr_features_detect_frame(&cfg, a, KAT_W, KAT_W, KAT_H, work64, sizeof work64, fa, KAT_MAXF, &na);
    if (st == EPR_OK)
        st = epr_features_detect_frame(&cfg, b, KAT_W, KAT_W, KAT_H, work64, sizeof work64, fb, KAT_MAXF, &nb);
    if (st == EPR_OK)
        st = epr_features_match(fa, na, fb, nb, NULL, m, pr, KAT_MAXF, &nm);
    for (i = 0; st == EPR_OK && i < nm; i++)
        st = epr_features_refine_start(&cfg, &fa[pr[i].a], &fb[pr[i].b], lin + 4 * i);
    ga.data = a;
    gb.data = b;
    if (st == EPR_OK)
        st = epr_features_refine(NULL, &ga, &gb, m, lin, nm, work64, sizeof work64, mr, NULL, kept, &nk);
    ca = kat_features_crc_features(fa, na);
    cb = kat_features_crc_features(fb, nb);
    cm = kat_features_crc_matches(m, nm);
    cr = ~crc_bytes(~kat_features_crc_matches(mr, nm), kept, nm);
    if (st != EPR_OK || ca != KAT_CRC_A || cb != KAT_CRC_B || cm != KAT_CRC_M || cr != KAT_CRC_R) {
        fprintf(log, "kat_features: status %d, %lu/%lu features crc 0x%08lx 0x%08lx, %lu matches crc 0x%08lx,"
                " %lu refined crc 0x%08lx\n",
                (int)st, (unsigned long)na, (unsigned long)nb, (unsigned long)ca, (unsigned long)cb,
                (unsigned long)nm, (unsigned long)cm, (unsigned long)nk, (unsigned long)cr);
        return 1;
    }
    return kat_verdict(log, work64, sizeof work64);
}
