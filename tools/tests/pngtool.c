/* Test helper for the CLI end-to-end tests (not installed).
 *   pngtool info FILE                    -> "W H CHANNELS BITDEPTH"
 *   pngtool psnr A B [--min DB] [--margin M] [--rotate ROLL PITCH YAW FOCAL]
 *        PSNR (dB, peak = max sample value) of B against A. With --rotate,
 *        only pixels p with p and M p (M = K R K^-1 as `epirect rotate`
 *        builds it) at least M px inside the frame count: the area that
 *        survives a rotate / inverse-rotate round trip. Exit 1 if < --min.
 *   pngtool gen OUT KIND W H             -> a test pattern PNG written with
 *        libpng directly, KIND one of gray8 ga8 rgb8 rgba8 gray16 rgb16
 *        palette palette_trns gray1 interlaced palette_bad (a 16-entry
 *        PLTE with indices up to 31, which the loader must refuse)
 *   pngtool same A B                     -> exit 0 iff same size, format, pixels
 *   pngtool mutate IN OUT SEED           -> copy of IN with a few bytes
 *        changed and, for odd seeds, cut at a random length (fuzzing)
 *   pngtool matches FILE                 -> cli_read_matches: "N matches" or
 *        its error message on stderr and exit 1
 *   pngtool gray IN OUT                  -> 8-bit gray (integer luma) copy of IN
 *   pngtool hmat JSON KEY                -> the 9 numbers of "KEY": [...] in
 *        JSON, comma separated (for epirect warp -H)
 *   pngtool rowcheck RECT.json MATCHES TRUTH.json [--max-rms PX] [--max-true-rms PX]
 *        applies H_left / H_right of RECT.json (epirect rectify) to the
 *        matches that TRUTH.json (epirect synth) does not list as outliers,
 *        and to their noise-free versions ("true_matches"); prints the RMS
 *        and max of y_left' - y_right' for both. Exit 1 over a bound.
 */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "png_io.h"

static unsigned sample(const cli_image *im, int x, int y, int c)
{
    const unsigned char *row = im->data + (size_t)y * im->stride;
    if (im->bitdepth == 16)
        return ((const uint16_t *)(const void *)row)[(size_t)x * im->channels + c];
    return row[(size_t)x * im->channels + c];
}

static int load(const char *path, cli_image *im)
{
    char err[512];
    if (cli_png_load(path, im, err, sizeof err) != 0) {
        fprintf(stderr, "pngtool: %s\n", err);
        return -1;
    }
    return 0;
}

static int cmd_psnr(int argc, char **argv)
{
    cli_image a, b;
    double minv = -1, margin = 0, rot[4] = {0, 0, 0, 0}, se = 0, peak, psnr;
    int use_rot = 0, i, x, y, c;
    long n = 0;
    epr_mat3 K, R, M;
    if (argc < 4)
        return 2;
    for (i = 4; i < argc; i++) {
        if (!strcmp(argv[i], "--min") && i + 1 < argc) minv = atof(argv[++i]);
        else if (!strcmp(argv[i], "--margin") && i + 1 < argc) margin = atof(argv[++i]);
        else if (!strcmp(argv[i], "--rotate") && i + 4 < argc) {
            int k;
            for (k = 0; k < 4; k++)
                rot[k] = atof(argv[++i]);
            use_rot = 1;
        } else {
            fprintf(stderr, "pngtool psnr: bad option %s\n", argv[i]);
            return 2;
        }
    }
    if (load(argv[2], &a) || load(argv[3], &b))
        return 2;
    if (a.w != b.w || a.h != b.h || a.channels != b.channels || a.bitdepth != b.bitdepth) {
        fprintf(stderr, "pngtool psnr: images differ in size or format\n");
        return 2;
    }
    if (use_rot) {
        epr_rotation_intrinsics(rot[3], 0.5 * (a.w - 1), 0.5 * (a.h - 1), &K);
        cli_rotation_from_angles(rot[0], rot[1], rot[2], &R);
        epr_rotation_homography(&K, &R, &M);
    }
    for (y = 0; y < a.h; y++)
        for (x = 0; x < a.w; x++) {
            if (x < margin || y < margin || x > a.w - 1 - margin || y > a.h - 1 - margin)
                continue;
            if (use_rot) {
                double u, v;
                if (epr_mat3_apply_point(&M, x, y, &u, &v) != EPR_OK)
                    continue;
                if (u < margin || v < margin || u > a.w - 1 - margin || v > a.h - 1 - margin)
                    continue;
            }
            for (c = 0; c < a.channels; c++) {
                double d = (double)sample(&a, x, y, c) - (double)sample(&b, x, y, c);
                se += d * d;
            }
            n++;
        }
    peak = a.bitdepth == 16 ? 65535.0 : 255.0;
    if (n == 0) {
        fprintf(stderr, "pngtool psnr: empty valid area\n");
        return 2;
    }
    se /= (double)n * a.channels;
    psnr = se > 0 ? 10.0 * log10(peak * peak / se) : 999.0;
    printf("psnr %.2f dB over %ld pixels (%.1f%% of the frame)\n", psnr, n, 100.0 * n / ((double)a.w * a.h));
    cli_image_free(&a);
    cli_image_free(&b);
    if (minv >= 0 && !(psnr >= minv)) {
        fprintf(stderr, "pngtool psnr: %.2f dB is below %.2f dB\n", psnr, minv);
        return 1;
    }
    return 0;
}

static int cmd_same(int argc, char **argv)
{
    cli_image a, b;
    int y, same;
    if (argc < 4 || load(argv[2], &a) || load(argv[3], &b))
        return 2;
    same = a.w == b.w && a.h == b.h && a.channels == b.channels && a.bitdepth == b.bitdepth;
    for (y = 0; same && y < a.h; y++)
        same = !memcmp(a.data + (size_t)y * a.stride, b.data + (size_t)y * b.stride,
                       (size_t)a.w * a.channels * (a.bitdepth / 8));
    printf("%s\n", same ? "same" : "different");
    cli_image_free(&a);
    cli_image_free(&b);
    return same ? 0 : 1;
}

/* libpng part of gen; parameters are not modified after setjmp. */
static int gen_write(FILE *f, const char *kind, int w, int h, int ct, int depth, int interlace,
                     int spp, int bps)
{
    png_structp png;
    png_infop info;
    unsigned char *row;
    int x, y, c;
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png)))
        return -1;
    png_init_io(png, f);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, depth, ct, interlace,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (!strcmp(kind, "palette_bad"))
        png_set_check_for_invalid_index(png, 0); /* libpng would refuse to write it */
    if (ct == PNG_COLOR_TYPE_PALETTE) {
        png_color pal[16];
        png_byte trns[16];
        int k;
        for (k = 0; k < 16; k++) {
            pal[k].red = (png_byte)(k * 16);
            pal[k].green = (png_byte)(255 - k * 16);
            pal[k].blue = (png_byte)(k * 7);
            trns[k] = (png_byte)(k * 17);
        }
        png_set_PLTE(png, info, pal, 16);
        if (!strcmp(kind, "palette_trns"))
            png_set_tRNS(png, info, trns, 16, NULL);
    }
    png_write_info(png, info);
    if (interlace != PNG_INTERLACE_NONE)
        png_set_interlace_handling(png);
    row = (unsigned char *)calloc((size_t)w * spp * bps + 1, 1);
    {
        int passes = interlace != PNG_INTERLACE_NONE ? 7 : 1, p;
        for (p = 0; p < passes; p++)
            for (y = 0; y < h; y++) {
                memset(row, 0, (size_t)w * spp * bps + 1);
                for (x = 0; x < w; x++)
                    for (c = 0; c < spp; c++) {
                        unsigned v = (unsigned)((x * 7 + y * 13 + c * 50) & 255);
                        if (depth == 16) {
                            unsigned v16 = v * 257u ^ (unsigned)(x & 0xff);
                            row[2 * (x * spp + c)] = (unsigned char)(v16 >> 8);   /* PNG is big-endian */
                            row[2 * (x * spp + c) + 1] = (unsigned char)v16;
                        } else if (depth == 1) {
                            if (((x >> 2) ^ (y >> 2)) & 1)
                                row[x >> 3] |= (unsigned char)(0x80 >> (x & 7));
                        } else if (ct == PNG_COLOR_TYPE_PALETTE) {
                            row[x] = (unsigned char)((x + y) & (strcmp(kind, "palette_bad") ? 15 : 31));
                        } else {
                            row[x * spp + c] = (unsigned char)v;
                        }
                    }
                png_write_row(png, row);
            }
    }
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    free(row);
    return 0;
}

/* Written with libpng directly, so the loader is tested against files it
 * did not write itself (palette, 1-bit, interlaced, tRNS). */
static int cmd_gen(int argc, char **argv)
{
    const char *kind;
    int w, h, ct, depth, interlace = PNG_INTERLACE_NONE, spp, bps;
    FILE *f;
    if (argc < 6)
        return 2;
    kind = argv[3];
    w = atoi(argv[4]);
    h = atoi(argv[5]);
    if (w < 1 || h < 1)
        return 2;
    depth = 8;
    if (!strcmp(kind, "gray8")) { ct = PNG_COLOR_TYPE_GRAY; spp = 1; }
    else if (!strcmp(kind, "ga8")) { ct = PNG_COLOR_TYPE_GRAY_ALPHA; spp = 2; }
    else if (!strcmp(kind, "rgb8")) { ct = PNG_COLOR_TYPE_RGB; spp = 3; }
    else if (!strcmp(kind, "rgba8")) { ct = PNG_COLOR_TYPE_RGB_ALPHA; spp = 4; }
    else if (!strcmp(kind, "gray16")) { ct = PNG_COLOR_TYPE_GRAY; spp = 1; depth = 16; }
    else if (!strcmp(kind, "rgb16")) { ct = PNG_COLOR_TYPE_RGB; spp = 3; depth = 16; }
    else if (!strcmp(kind, "palette") || !strcmp(kind, "palette_trns") || !strcmp(kind, "palette_bad")) { ct = PNG_COLOR_TYPE_PALETTE; spp = 1; }
    else if (!strcmp(kind, "gray1")) { ct = PNG_COLOR_TYPE_GRAY; spp = 1; depth = 1; }
    else if (!strcmp(kind, "interlaced")) { ct = PNG_COLOR_TYPE_RGB; spp = 3; interlace = PNG_INTERLACE_ADAM7; }
    else {
        fprintf(stderr, "pngtool gen: unknown kind %s\n", kind);
        return 2;
    }
    bps = depth == 16 ? 2 : 1;
    f = fopen(argv[2], "wb");
    if (!f)
        return 2;
    if (gen_write(f, kind, w, h, ct, depth, interlace, spp, bps) != 0) {
        fclose(f);
        return 2;
    }
    return fclose(f) == 0 ? 0 : 2;
}

static int cmd_mutate(const char *in, const char *out, unsigned long seed)
{
    FILE *f = fopen(in, "rb");
    unsigned char *buf;
    long len, k, nflip;
    unsigned long state = seed * 2654435761ul + 1;
    if (!f)
        return 2;
    fseek(f, 0, SEEK_END);
    len = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = (unsigned char *)malloc((size_t)len + 1);
    if (!buf || fread(buf, 1, (size_t)len, f) != (size_t)len) {
        fclose(f);
        free(buf);
        return 2;
    }
    fclose(f);
    /* Small LCG: reproducible from the seed, no libc rand state. */
#define NEXT() (state = state * 6364136223846793005ul + 1442695040888963407ul, (state >> 33))
    nflip = 1 + (long)(NEXT() % 8);
    for (k = 0; k < nflip && len > 8; k++) {
        /* Mostly in the first kilobyte: headers and chunk lengths. */
        long pos = 8 + (long)(NEXT() % (unsigned long)((k & 1) ? len - 8 : (len < 1024 ? len - 8 : 1016)));
        buf[pos] = (unsigned char)NEXT();
    }
    if (seed & 1)
        len = 8 + (long)(NEXT() % (unsigned long)(len - 8));
#undef NEXT
    f = fopen(out, "wb");
    if (!f)
        return 2;
    fwrite(buf, 1, (size_t)len, f);
    free(buf);
    return fclose(f) == 0 ? 0 : 2;
}

static int cmd_gray(const char *in, const char *out)
{
    cli_image a, rgb, g;
    char err[512];
    int x, y;
    if (load(in, &a))
        return 2;
    if (cli_image_to_rgb8(&a, &rgb, err, sizeof err) != 0 || cli_image_alloc(&g, a.w, a.h, 1, 8, err, sizeof err) != 0) {
        fprintf(stderr, "pngtool gray: %s\n", err);
        cli_image_free(&a);
        cli_image_free(&rgb);
        return 2;
    }
    for (y = 0; y < a.h; y++)
        for (x = 0; x < a.w; x++) {
            const unsigned char *p = rgb.data + (size_t)y * rgb.stride + 3 * (size_t)x;
            g.data[(size_t)y * g.stride + x] = (unsigned char)((77 * p[0] + 150 * p[1] + 29 * p[2] + 128) >> 8);
        }
    x = cli_png_save(out, &g, err, sizeof err);
    if (x != 0)
        fprintf(stderr, "pngtool gray: %s\n", err);
    cli_image_free(&a);
    cli_image_free(&rgb);
    cli_image_free(&g);
    return x != 0 ? 2 : 0;
}

/* Whole file as a NUL-terminated string (malloc'ed), NULL on failure. */
static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    long len;
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    len = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = len >= 0 ? (char *)malloc((size_t)len + 1) : NULL;
    if (!buf || fread(buf, 1, (size_t)len, f) != (size_t)len) {
        fclose(f);
        free(buf);
        return NULL;
    }
    fclose(f);
    buf[len] = '\0';
    return buf;
}

/* Position just after the '[' of "key": [ in text, or NULL. */
static const char *json_array(const char *text, const char *key)
{
    char pat[128];
    const char *p;
    snprintf(pat, sizeof pat, "\"%s\":", key);
    p = strstr(text, pat);
    if (!p)
        return NULL;
    p = strchr(p + strlen(pat), '[');
    return p ? p + 1 : NULL;
}

/* Next number of a JSON array at *p (skipping '[', ',', blanks); -1 at ']'. */
static int json_next_number(const char **p, double *v)
{
    char *end;
    while (**p == ' ' || **p == '\n' || **p == ',' || **p == '[' || **p == '\t' || **p == '\r')
        (*p)++;
    if (**p == ']' || **p == '\0')
        return -1;
    *v = strtod(*p, &end);
    if (end == *p)
        return -1;
    *p = end;
    return 0;
}

static int json_mat3(const char *text, const char *key, epr_mat3 *M)
{
    const char *p = json_array(text, key);
    int k;
    if (!p)
        return -1;
    for (k = 0; k < 9; k++)
        if (json_next_number(&p, &M->m[k]) != 0)
            return -1;
    return 0;
}

static int cmd_hmat(const char *path, const char *key)
{
    char *text = slurp(path);
    epr_mat3 M;
    int k;
    if (!text || json_mat3(text, key, &M) != 0) {
        fprintf(stderr, "pngtool hmat: no \"%s\" matrix in %s\n", key, path);
        free(text);
        return 2;
    }
    for (k = 0; k < 9; k++)
        printf("%s%.17g", k ? "," : "", M.m[k]);
    printf("\n");
    free(text);
    return 0;
}

static double dy_of(const epr_mat3 *H0, const epr_mat3 *H1, double x0, double y0, double x1, double y1)
{
    double u0, v0, u1, v1;
    epr_mat3_apply_point(H0, x0, y0, &u0, &v0);
    epr_mat3_apply_point(H1, x1, y1, &u1, &v1);
    return v0 - v1;
}

static int cmd_rowcheck(int argc, char **argv)
{
    char *rect, *truth, err[512];
    epr_mat3 H0, H1;
    epr_match *m = NULL;
    size_t n = 0, i;
    unsigned char *outlier;
    const char *p;
    double v, max_rms = 1e300, max_true_rms = 1e300;
    double s2 = 0, mx = 0, t2 = 0, tmx = 0;
    long cnt = 0, tcnt = 0;
    int bad, k;
    if (argc < 5)
        return 2;
    for (k = 5; k < argc; k++) {
        if (!strcmp(argv[k], "--max-rms") && k + 1 < argc) max_rms = atof(argv[++k]);
        else if (!strcmp(argv[k], "--max-true-rms") && k + 1 < argc) max_true_rms = atof(argv[++k]);
        else { fprintf(stderr, "pngtool rowcheck: bad option %s\n", argv[k]); return 2; }
    }
    rect = slurp(argv[2]);
    truth = slurp(argv[4]);
    if (!rect || !truth || json_mat3(rect, "H_left", &H0) != 0 || json_mat3(rect, "H_right", &H1) != 0) {
        fprintf(stderr, "pngtool rowcheck: cannot read H_left/H_right from %s or %s\n", argv[2], argv[4]);
        free(rect); free(truth);
        return 2;
    }
    if (cli_read_matches(argv[3], &m, &n, err, sizeof err) != 0) {
        fprintf(stderr, "pngtool rowcheck: %s\n", err);
        free(rect); free(truth);
        return 2;
    }
    outlier = (unsigned char *)calloc(n, 1);
    p = json_array(truth, "outliers");
    if (!outlier || !p) {
        fprintf(stderr, "pngtool rowcheck: no outlier list in %s\n", argv[4]);
        free(rect); free(truth); free(m); free(outlier);
        return 2;
    }
    while (json_next_number(&p, &v) == 0)
        if (v >= 0 && v < (double)n)
            outlier[(size_t)v] = 1;
    for (i = 0; i < n; i++) {
        double d;
        if (outlier[i]) continue;
        d = dy_of(&H0, &H1, m[i].x0, m[i].y0, m[i].x1, m[i].y1);
        s2 += d * d; cnt++;
        if (fabs(d) > mx) mx = fabs(d);
    }
    /* true_matches: [[x0, y0, x1, y1], ...] in match order. */
    p = json_array(truth, "true_matches");
    for (i = 0; p && i < n; i++) {
        double q[4], d;
        for (k = 0; k < 4; k++)
            if (json_next_number(&p, &q[k]) != 0) break;
        if (k < 4) break;
        while (*p == ']' || *p == ' ' || *p == '\n') p++;   /* close this pair */
        if (outlier[i]) continue;
        d = dy_of(&H0, &H1, q[0], q[1], q[2], q[3]);
        t2 += d * d; tcnt++;
        if (fabs(d) > tmx) tmx = fabs(d);
    }
    if (cnt == 0 || tcnt != cnt) {
        fprintf(stderr, "pngtool rowcheck: %ld inliers, %ld noise-free matches\n", cnt, tcnt);
        free(rect); free(truth); free(m); free(outlier);
        return 2;
    }
    printf("%ld inliers: dy RMS %.3f max %.3f px; noise-free: RMS %.3f max %.3f px\n",
           cnt, sqrt(s2 / cnt), mx, sqrt(t2 / tcnt), tmx);
    bad = sqrt(s2 / cnt) > max_rms || sqrt(t2 / tcnt) > max_true_rms;
    free(rect); free(truth); free(m); free(outlier);
    return bad ? 1 : 0;
}

int main(int argc, char **argv)
{
    if (argc >= 3 && !strcmp(argv[1], "info")) {
        cli_image im;
        if (load(argv[2], &im))
            return 2;
        printf("%d %d %d %d\n", im.w, im.h, im.channels, im.bitdepth);
        cli_image_free(&im);
        return 0;
    }
    if (argc >= 3 && !strcmp(argv[1], "matches")) {
        epr_match *m = NULL;
        size_t n = 0;
        char err[512];
        if (cli_read_matches(argv[2], &m, &n, err, sizeof err) != 0) {
            fprintf(stderr, "%s\n", err);
            return 1;
        }
        printf("%lu matches, first %.17g %.17g %.17g %.17g\n", (unsigned long)n, m[0].x0, m[0].y0,
               m[0].x1, m[0].y1);
        free(m);
        return 0;
    }
    if (argc >= 5 && !strcmp(argv[1], "mutate"))
        return cmd_mutate(argv[2], argv[3], strtoul(argv[4], NULL, 10));
    if (argc >= 2 && !strcmp(argv[1], "psnr"))
        return cmd_psnr(argc, argv);
    if (argc >= 2 && !strcmp(argv[1], "gen"))
        return cmd_gen(argc, argv);
    if (argc >= 2 && !strcmp(argv[1], "same"))
        return cmd_same(argc, argv);
    if (argc >= 4 && !strcmp(argv[1], "gray"))
        return cmd_gray(argv[2], argv[3]);
    if (argc >= 4 && !strcmp(argv[1], "hmat"))
        return cmd_hmat(argv[2], argv[3]);
    if (argc >= 2 && !strcmp(argv[1], "rowcheck"))
        return cmd_rowcheck(argc, argv);
    fprintf(stderr, "usage: pngtool info|psnr|gen|same|mutate|matches|gray|hmat|rowcheck ...\n");
    return 2;
}
