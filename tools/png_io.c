/* PNG I/O through libpng, and small image helpers for the CLI.
 * libpng reports errors by longjmp: every call that can fail runs under a
 * setjmp in this file, so a corrupt or truncated file becomes a message. */
#include "png_io.h"
#include "cli.h"
#if EPR_TOOL_JPEG
#include "jpeg_io.h"
#endif

#include <ctype.h>
#include <errno.h>
#include <png.h>
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>

static void set_err(char *err, size_t errlen, const char *fmt, const char *a, const char *b)
{
    if (err && errlen)
        snprintf(err, errlen, fmt, a, b);
}

static int host_is_little_endian(void)
{
    const uint16_t one = 1;
    return *(const unsigned char *)&one == 1;
}

/* ----------------------------------------------------------- image basics */

int cli_image_bytes_per_pixel(const cli_image *img)
{
    return img->channels * (img->bitdepth / 8);
}

static int check_format(int w, int h, int channels, int bitdepth, char *err, size_t errlen)
{
    char buf[96];
    if (channels < 1 || channels > 4 || (bitdepth != 8 && bitdepth != 16)) {
        snprintf(buf, sizeof buf, "%d channels, %d bits", channels, bitdepth);
        set_err(err, errlen, "unsupported image format (%s)%s", buf, "");
        return -1;
    }
    if (w < 1 || h < 1 || w > CLI_IMAGE_MAX_DIM || h > CLI_IMAGE_MAX_DIM
        || (long)w * (long)h > CLI_IMAGE_MAX_PIXELS) {
        snprintf(buf, sizeof buf, "%dx%d", w, h);
        set_err(err, errlen, "image size %s outside the supported range (1..%s)",
                buf, "32768 per side, 33554432 pixels in all");
        return -1;
    }
    return 0;
}

int cli_image_alloc(cli_image *img, int w, int h, int channels, int bitdepth,
                    char *err, size_t errlen)
{
    memset(img, 0, sizeof *img);
    if (check_format(w, h, channels, bitdepth, err, errlen) != 0)
        return -1;
    img->w = w;
    img->h = h;
    img->channels = channels;
    img->bitdepth = bitdepth;
    img->stride = (size_t)w * (size_t)channels * (size_t)(bitdepth / 8);
    img->data = (unsigned char *)calloc((size_t)h, img->stride);
    if (!img->data) {
        memset(img, 0, sizeof *img);
        set_err(err, errlen, "out of memory for a %s image%s", "large", "");
        return -1;
    }
    return 0;
}

void cli_image_free(cli_image *img)
{
    if (!img)
        return;
    free(img->data);
    memset(img, 0, sizeof *img);
}

/* ------------------------------------------------------------------ load */

typedef struct png_err_ctx {
    jmp_buf jb;
    char msg[160];
} png_err_ctx;

static void on_png_error(png_structp png, png_const_charp msg)
{
    png_err_ctx *ctx = (png_err_ctx *)png_get_error_ptr(png);
    snprintf(ctx->msg, sizeof ctx->msg, "%s", msg ? msg : "libpng error");
    longjmp(ctx->jb, 1);
}

static void on_png_warning(png_structp png, png_const_charp msg)
{
    /* Benign (e.g. an unknown ancillary chunk): the image is still read. */
    (void)png;
    (void)msg;
}

/* State that must survive a longjmp lives here, not in locals. */
typedef struct load_state {
    FILE *fp;
    png_structp png;
    png_infop info;
    png_bytep *rows;
    cli_image img;
    int palette; /* rows are read as 8-bit indices, expanded by expand_palette */
} load_state;

static void load_cleanup(load_state *s)
{
    if (s->png)
        png_destroy_read_struct(&s->png, s->info ? &s->info : NULL, NULL);
    if (s->fp)
        fclose(s->fp);
    free(s->rows);
    cli_image_free(&s->img);
}

/* Opens path and checks the signature, then creates the libpng structs
 * (errors reported through ctx). 0, or -1 with err set. */
static int load_open(load_state *s, png_err_ctx *ctx, const char *path, char *err, size_t errlen)
{
    unsigned char sig[8];
    size_t got;
    s->fp = fopen(path, "rb");
    if (!s->fp) {
        set_err(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    if (cli_is_directory(path)) {
        set_err(err, errlen, "%s: is a directory, not an image file%s", path, "");
        return -1;
    }
    got = fread(sig, 1, sizeof sig, s->fp);
    if (got < sizeof sig || png_sig_cmp(sig, 0, sizeof sig) != 0) {
        set_err(err, errlen, "%s: not a PNG or JPEG file%s", path, got == 0 ? " (empty)" : "");
        return -1;
    }
    memset(ctx, 0, sizeof *ctx);
    s->png = png_create_read_struct(PNG_LIBPNG_VER_STRING, ctx, on_png_error, on_png_warning);
    if (s->png)
        s->info = png_create_info_struct(s->png);
    if (!s->png || !s->info) {
        set_err(err, errlen, "%s: out of memory%s", path, "");
        return -1;
    }
    png_init_io(s->png, s->fp);
    png_set_sig_bytes(s->png, (int)sizeof sig);
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
    /* Fuzz builds only (tests/fuzz): ignore CRCs so mutations reach the decoder. */
    png_set_crc_action(s->png, PNG_CRC_QUIET_USE, PNG_CRC_QUIET_USE);
#endif
    return 0;
}

/* Reads the header, refuses images above the limits and sets up the
 * conversions to 8/16-bit gray, gray+alpha, RGB or RGBA in host order.
 * Called under the caller's setjmp (libpng errors longjmp out). */
static int load_header(load_state *s, const char *path, char *err, size_t errlen)
{
    png_uint_32 w, h;
    int bit_depth, color_type, interlace;
    char sub[64];
    /* libpng's own limit a little above ours: our check below gives the
     * friendlier message for anything in between. */
    png_set_user_limits(s->png, 0x7fffffffL, 0x7fffffffL);
    png_read_info(s->png, s->info);
    png_get_IHDR(s->png, s->info, &w, &h, &bit_depth, &color_type, &interlace, NULL, NULL);
    if (w > CLI_IMAGE_MAX_DIM || h > CLI_IMAGE_MAX_DIM
        || (double)w * (double)h > (double)CLI_IMAGE_MAX_PIXELS) {
        snprintf(sub, sizeof sub, "%lux%lu", (unsigned long)w, (unsigned long)h);
        set_err(err, errlen, "%s: image %s is too large (limit 32768 per side, 33554432 pixels)",
                path, sub);
        return -1;
    }
    /* Palette indices are expanded here, not by libpng, which would only
     * warn about an index beyond PLTE and show its padding colour. */
    s->palette = color_type == PNG_COLOR_TYPE_PALETTE;
    if (s->palette)
        png_set_packing(s->png);
    if (color_type == PNG_COLOR_TYPE_GRAY && bit_depth < 8)
        png_set_expand_gray_1_2_4_to_8(s->png);
    if (!s->palette && png_get_valid(s->png, s->info, PNG_INFO_tRNS))
        png_set_tRNS_to_alpha(s->png);
    if (bit_depth == 16 && host_is_little_endian())
        png_set_swap(s->png);
    png_set_interlace_handling(s->png);
    png_read_update_info(s->png, s->info);
    return 0;
}

/* Rows hold one index byte per pixel at their start; expands them in
 * place (backwards, so no index is overwritten before it is read) to
 * RGB, or RGBA with tRNS. Refuses an index beyond PLTE. */
static int expand_palette(load_state *s, const char *path, char *err, size_t errlen)
{
    png_colorp pal = NULL;
    png_bytep trns = NULL;
    int npal = 0, ntrns = 0, x, y, c = s->img.channels;
    char sub[96];
    if (png_get_PLTE(s->png, s->info, &pal, &npal) != PNG_INFO_PLTE)
        npal = 0;
    if (png_get_tRNS(s->png, s->info, &trns, &ntrns, NULL) != PNG_INFO_tRNS)
        ntrns = 0;
    for (y = 0; y < s->img.h; y++) {
        unsigned char *row = s->img.data + (size_t)y * s->img.stride;
        for (x = 0; x < s->img.w; x++)
            if (row[x] >= npal) {
                snprintf(sub, sizeof sub, "palette index %d beyond the %d-entry palette (pixel %d,%d)",
                         row[x], npal, x, y);
                set_err(err, errlen, "%s: %s", path, sub);
                return -1;
            }
        for (x = s->img.w - 1; x >= 0; x--) {
            unsigned k = row[x];
            unsigned char *px = row + (size_t)x * (size_t)c;
            if (c == 4)
                px[3] = (unsigned char)((int)k < ntrns ? trns[k] : 255);
            px[2] = pal[k].blue;
            px[1] = pal[k].green;
            px[0] = pal[k].red;
        }
    }
    return 0;
}

/* Allocates the image and reads every row, then to IEND. Under the
 * caller's setjmp. */
static int load_pixels(load_state *s, const char *path, char *err, size_t errlen)
{
    png_uint_32 w = png_get_image_width(s->png, s->info), h = png_get_image_height(s->png, s->info);
    int channels = png_get_channels(s->png, s->info), bit_depth = png_get_bit_depth(s->png, s->info);
    int y;
    char sub[160];
    size_t rowbytes = png_get_rowbytes(s->png, s->info);
    if (s->palette) {
        channels = png_get_valid(s->png, s->info, PNG_INFO_tRNS) ? 4 : 3;
        if (bit_depth != 8 || rowbytes != (size_t)w) {
            set_err(err, errlen, "%s: unexpected row size after conversion%s", path, "");
            return -1;
        }
    }
    if (cli_image_alloc(&s->img, (int)w, (int)h, channels, bit_depth, sub, sizeof sub) != 0) {
        set_err(err, errlen, "%s: %s", path, sub);
        return -1;
    }
    if (!s->palette && rowbytes != s->img.stride) {
        set_err(err, errlen, "%s: unexpected row size after conversion%s", path, "");
        return -1;
    }
    s->rows = (png_bytep *)malloc((size_t)h * sizeof *s->rows);
    if (!s->rows) {
        set_err(err, errlen, "%s: out of memory%s", path, "");
        return -1;
    }
    for (y = 0; y < (int)h; y++)
        s->rows[y] = s->img.data + (size_t)y * s->img.stride;
    png_read_image(s->png, s->rows);
    /* Reading to IEND catches a file cut after the image data. */
    png_read_end(s->png, NULL);
    return s->palette ? expand_palette(s, path, err, errlen) : 0;
}

/* The decoding under setjmp: libpng errors longjmp back here. Nothing
 * this frame changes after setjmp lives in a local. */
static int load_decode(load_state *s, png_err_ctx *ctx, const char *path, char *err, size_t errlen)
{
    if (setjmp(ctx->jb)) {
        if (feof(s->fp))
            set_err(err, errlen, "%s: truncated PNG (file ends early; %s)", path, ctx->msg);
        else
            set_err(err, errlen, "%s: corrupt PNG (%s)", path, ctx->msg);
        return -1;
    }
    if (load_header(s, path, err, errlen) != 0) return -1;
    return load_pixels(s, path, err, errlen);
}

static int png_load_file(const char *path, cli_image *out, char *err, size_t errlen)
{
    load_state *s;
    png_err_ctx ctx;
    int rc = -1;

    memset(out, 0, sizeof *out);
    /* Heap, so the state is not a local the longjmp could leave stale. */
    s = (load_state *)calloc(1, sizeof *s);
    if (!s) {
        set_err(err, errlen, "%s: out of memory%s", path, "");
        return -1;
    }
    if (load_open(s, &ctx, path, err, errlen) == 0 && load_decode(s, &ctx, path, err, errlen) == 0) {
        *out = s->img;
        memset(&s->img, 0, sizeof s->img);
        rc = 0;
    }
    load_cleanup(s);
    free(s);
    return rc;
}

/* ------------------------------------------------------------------ save */

typedef struct save_state {
    png_structp png;
    png_infop info;
    cli_atomic out;
} save_state;

static int png_save_file(const char *path, const cli_image *img, char *err, size_t errlen)
{
    save_state *s;
    png_err_ctx ctx;
    int color_type, y;
    char sub[256];

    if (!img || !img->data || check_format(img->w, img->h, img->channels, img->bitdepth, sub, sizeof sub) != 0) {
        set_err(err, errlen, "%s: cannot write: %s", path, img && img->data ? sub : "no image");
        return -1;
    }
    switch (img->channels) {
    case 1: color_type = PNG_COLOR_TYPE_GRAY; break;
    case 2: color_type = PNG_COLOR_TYPE_GRAY_ALPHA; break;
    case 3: color_type = PNG_COLOR_TYPE_RGB; break;
    default: color_type = PNG_COLOR_TYPE_RGB_ALPHA; break;
    }
    s = (save_state *)calloc(1, sizeof *s);
    if (!s) {
        set_err(err, errlen, "%s: out of memory%s", path, "");
        return -1;
    }
    if (cli_atomic_open(&s->out, path, err, errlen) != 0) {
        free(s);
        return -1;
    }
    memset(&ctx, 0, sizeof ctx);
    s->png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &ctx, on_png_error, on_png_warning);
    if (s->png)
        s->info = png_create_info_struct(s->png);
    if (!s->png || !s->info) {
        set_err(err, errlen, "%s: out of memory%s", path, "");
        goto fail;
    }
    if (setjmp(ctx.jb)) {
        set_err(err, errlen, "%s: PNG write failed (%s)", path, ctx.msg);
        goto fail;
    }
    png_init_io(s->png, s->out.f);
    /* Level 3: most of level 6's size at a fraction of its time. */
    png_set_compression_level(s->png, 3);
    png_set_IHDR(s->png, s->info, (png_uint_32)img->w, (png_uint_32)img->h, img->bitdepth,
                 color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(s->png, s->info);
    if (img->bitdepth == 16 && host_is_little_endian())
        png_set_swap(s->png);
    for (y = 0; y < img->h; y++)
        png_write_row(s->png, (png_const_bytep)(img->data + (size_t)y * img->stride));
    png_write_end(s->png, NULL);
    png_destroy_write_struct(&s->png, &s->info);
    if (cli_atomic_commit(&s->out, err, errlen) != 0) {
        free(s);
        return -1;
    }
    free(s);
    return 0;

fail:
    if (s->png)
        png_destroy_write_struct(&s->png, s->info ? &s->info : NULL);
    cli_atomic_abort(&s->out);
    free(s);
    return -1;
}

/* ------------------------------------------- dispatch by signature / name */

#define K_NO_JPEG "built without JPEG support (rebuild with libjpeg, -Djpeg=enabled)"

/* 1 if name ends with ext (case-insensitive). */
static int ends_with_ci(const char *name, const char *ext)
{
    size_t n = strlen(name), e = strlen(ext), i;
    if (n < e)
        return 0;
    for (i = 0; i < e; i++)
        if (tolower((unsigned char)name[n - e + i]) != tolower((unsigned char)ext[i]))
            return 0;
    return 1;
}

static int is_jpeg_name(const char *path)
{
    return ends_with_ci(path, ".jpg") || ends_with_ci(path, ".jpeg");
}

int cli_image_check_save_path(const char *path, char *err, size_t errlen)
{
    if (!path) {
        set_err(err, errlen, "no output file%s%s", "", "");
        return -1;
    }
    if (ends_with_ci(path, ".png"))
        return 0;
    if (is_jpeg_name(path)) {
#if EPR_TOOL_JPEG
        return 0;
#else
        set_err(err, errlen, "%s: cannot write JPEG: %s", path, K_NO_JPEG);
        return -1;
#endif
    }
    set_err(err, errlen, "%s: cannot write this file type (the output name must end in "
            "%s)", path, EPR_TOOL_JPEG ? ".png, .jpg or .jpeg" : ".png");
    return -1;
}

/* 1 if the file starts with the JPEG signature FF D8 FF, 0 if not (or it
 * cannot be read: the PNG path then gives the message). */
static int file_is_jpeg(const char *path)
{
    unsigned char sig[3];
    FILE *f = fopen(path, "rb");
    size_t got;
    if (!f)
        return 0;
    got = fread(sig, 1, sizeof sig, f);
    fclose(f);
    return got == sizeof sig && sig[0] == 0xFF && sig[1] == 0xD8 && sig[2] == 0xFF;
}

int cli_png_load(const char *path, cli_image *img, char *err, size_t errlen)
{
    if (file_is_jpeg(path)) {
#if EPR_TOOL_JPEG
        return cli_jpeg_load(path, img, err, errlen);
#else
        memset(img, 0, sizeof *img);
        set_err(err, errlen, "%s: a JPEG file, but %s", path, K_NO_JPEG);
        return -1;
#endif
    }
    return png_load_file(path, img, err, errlen);
}

int cli_png_save(const char *path, const cli_image *img, char *err, size_t errlen)
{
    if (cli_image_check_save_path(path, err, errlen) != 0)
        return -1;
#if EPR_TOOL_JPEG
    if (is_jpeg_name(path)) {
        if (!img || !img->data) {
            set_err(err, errlen, "%s: cannot write: %s", path, "no image");
            return -1;
        }
        return cli_jpeg_save(path, img, err, errlen);
    }
#endif
    return png_save_file(path, img, err, errlen);
}

/* ---------------------------------------------------------------- helpers */

static unsigned sample_get(const cli_image *img, int x, int y, int c)
{
    const unsigned char *row = img->data + (size_t)y * img->stride;
    if (img->bitdepth == 16)
        return ((const uint16_t *)(const void *)row)[(size_t)x * (size_t)img->channels + (size_t)c];
    return row[(size_t)x * (size_t)img->channels + (size_t)c];
}

static void sample_set(cli_image *img, int x, int y, int c, unsigned v)
{
    unsigned char *row = img->data + (size_t)y * img->stride;
    if (img->bitdepth == 16)
        ((uint16_t *)(void *)row)[(size_t)x * (size_t)img->channels + (size_t)c] = (uint16_t)v;
    else
        row[(size_t)x * (size_t)img->channels + (size_t)c] = (unsigned char)v;
}

int cli_image_extract_plane(const cli_image *src, int c, cli_image *plane,
                            char *err, size_t errlen)
{
    int x, y;
    if (c < 0 || c >= src->channels) {
        set_err(err, errlen, "channel index out of range%s%s", "", "");
        memset(plane, 0, sizeof *plane);
        return -1;
    }
    if (cli_image_alloc(plane, src->w, src->h, 1, src->bitdepth, err, errlen) != 0)
        return -1;
    for (y = 0; y < src->h; y++)
        for (x = 0; x < src->w; x++)
            sample_set(plane, x, y, 0, sample_get(src, x, y, c));
    return 0;
}

int cli_image_insert_plane(cli_image *dst, int c, const cli_image *plane,
                           char *err, size_t errlen)
{
    int x, y;
    if (c < 0 || c >= dst->channels || plane->channels != 1 || plane->w != dst->w
        || plane->h != dst->h || plane->bitdepth != dst->bitdepth) {
        set_err(err, errlen, "plane does not fit the image%s%s", "", "");
        return -1;
    }
    for (y = 0; y < dst->h; y++)
        for (x = 0; x < dst->w; x++)
            sample_set(dst, x, y, c, sample_get(plane, x, y, 0));
    return 0;
}

static unsigned to8(const cli_image *img, unsigned v)
{
    /* Nearest 8-bit value of a 16-bit sample. */
    return img->bitdepth == 16 ? (v * 255u + 32767u) / 65535u : v;
}

int cli_image_to_rgb8(const cli_image *src, cli_image *out, char *err, size_t errlen)
{
    int x, y, c;
    if (cli_image_alloc(out, src->w, src->h, 3, 8, err, errlen) != 0)
        return -1;
    for (y = 0; y < src->h; y++) {
        unsigned char *o = out->data + (size_t)y * out->stride;
        for (x = 0; x < src->w; x++) {
            for (c = 0; c < 3; c++) {
                int sc = src->channels >= 3 ? c : 0;
                o[3 * x + c] = (unsigned char)to8(src, sample_get(src, x, y, sc));
            }
        }
    }
    return 0;
}

int cli_image_side_by_side(const cli_image *a, const cli_image *b, int gap,
                           cli_image *out, char *err, size_t errlen)
{
    cli_image ra, rb;
    int y, h;
    if (gap < 0)
        gap = 0;
    memset(out, 0, sizeof *out);
    if (cli_image_to_rgb8(a, &ra, err, errlen) != 0)
        return -1;
    if (cli_image_to_rgb8(b, &rb, err, errlen) != 0) {
        cli_image_free(&ra);
        return -1;
    }
    h = a->h > b->h ? a->h : b->h;
    if ((long)a->w + gap + b->w > CLI_IMAGE_MAX_DIM
        || cli_image_alloc(out, a->w + gap + b->w, h, 3, 8, err, errlen) != 0) {
        if (err && errlen && out->data == NULL && (long)a->w + gap + b->w > CLI_IMAGE_MAX_DIM)
            snprintf(err, errlen, "side-by-side image would be too wide");
        cli_image_free(&ra);
        cli_image_free(&rb);
        return -1;
    }
    for (y = 0; y < h; y++) {
        unsigned char *o = out->data + (size_t)y * out->stride;
        if (y < ra.h)
            memcpy(o, ra.data + (size_t)y * ra.stride, ra.stride);
        if (y < rb.h)
            memcpy(o + 3 * (size_t)(a->w + gap), rb.data + (size_t)y * rb.stride, rb.stride);
    }
    cli_image_free(&ra);
    cli_image_free(&rb);
    return 0;
}

static void put_colour(cli_image *img, int x, int y, const unsigned char rgb[3])
{
    unsigned scale = img->bitdepth == 16 ? 257u : 1u;
    unsigned maxv = img->bitdepth == 16 ? 65535u : 255u;
    if (img->channels >= 3) {
        sample_set(img, x, y, 0, rgb[0] * scale);
        sample_set(img, x, y, 1, rgb[1] * scale);
        sample_set(img, x, y, 2, rgb[2] * scale);
        if (img->channels == 4)
            sample_set(img, x, y, 3, maxv);
    } else {
        /* BT.601 luma in 8.8 fixed point. */
        unsigned luma = (77u * rgb[0] + 150u * rgb[1] + 29u * rgb[2] + 128u) >> 8;
        sample_set(img, x, y, 0, luma * scale);
        if (img->channels == 2)
            sample_set(img, x, y, 1, maxv);
    }
}

void cli_image_draw_hline(cli_image *img, int y, int x0, int x1, const unsigned char rgb[3])
{
    int x;
    if (!img || !img->data || y < 0 || y >= img->h)
        return;
    if (x0 > x1) {
        int t = x0;
        x0 = x1;
        x1 = t;
    }
    if (x0 < 0)
        x0 = 0;
    if (x1 >= img->w)
        x1 = img->w - 1;
    for (x = x0; x <= x1; x++)
        put_colour(img, x, y, rgb);
}

void cli_image_draw_cross(cli_image *img, double x, double y, int r, const unsigned char rgb[3])
{
    int cx, cy, k;
    if (!img || !img->data || !(x > -1e6 && x < 1e6 && y > -1e6 && y < 1e6))
        return;
    cx = (int)(x < 0 ? x - 0.5 : x + 0.5);
    cy = (int)(y < 0 ? y - 0.5 : y + 0.5);
    cli_image_draw_hline(img, cy, cx - r, cx + r, rgb);
    for (k = -r; k <= r; k++)
        if (cy + k >= 0 && cy + k < img->h && cx >= 0 && cx < img->w)
            put_colour(img, cx, cy + k, rgb);
}
