/* JPEG I/O through libjpeg(-turbo). libjpeg reports errors through
 * error_exit, which must not return: ours longjmps back under a setjmp in
 * this file, so a corrupt or truncated file becomes a message. State that
 * must survive the longjmp lives in a heap struct, not in locals. */
#include "jpeg_io.h"
#include "cli.h"

#include <errno.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>

typedef struct jpeg_err_ctx {
    struct jpeg_error_mgr mgr;   /* first: libjpeg hands back this pointer */
    jmp_buf jb;
    char msg[JMSG_LENGTH_MAX];
} jpeg_err_ctx;

static void on_jpeg_error(j_common_ptr cinfo)
{
    jpeg_err_ctx *ctx = (jpeg_err_ctx *)(void *)cinfo->err;
    (*cinfo->err->format_message)(cinfo, ctx->msg);
    longjmp(ctx->jb, 1);
}

/* Warnings (level -1) are how libjpeg reports a truncated file ("premature
 * end") or damaged entropy data; it would go on with invented pixels, so
 * they are errors here. Trace messages (level >= 0) are ignored. */
static void on_jpeg_message(j_common_ptr cinfo, int level)
{
    if (level < 0)
        on_jpeg_error(cinfo);
}

static void install_errors(jpeg_err_ctx *ctx)
{
    jpeg_std_error(&ctx->mgr);
    ctx->mgr.error_exit = on_jpeg_error;
    ctx->mgr.emit_message = on_jpeg_message;
    ctx->msg[0] = '\0';
}

/* ------------------------------------------------------------------ load */

typedef struct jload_state {
    jpeg_err_ctx ctx;
    struct jpeg_decompress_struct d;
    int created;
    FILE *fp;
    cli_image img;
} jload_state;

/* Header checks before any pixel memory: colour space and size. Sets the
 * output colour space. 0, or -1 with err set. */
static int jload_header(jload_state *s, const char *path, char *err, size_t errlen)
{
    unsigned long w, h;
    jpeg_read_header(&s->d, TRUE);
    w = s->d.image_width;
    h = s->d.image_height;
    if (s->d.jpeg_color_space == JCS_CMYK || s->d.jpeg_color_space == JCS_YCCK) {
        snprintf(err, errlen, "%s: CMYK JPEG is not supported (convert it to RGB or gray first)", path);
        return -1;
    }
    if (w > CLI_IMAGE_MAX_DIM || h > CLI_IMAGE_MAX_DIM
        || (double)w * (double)h > (double)CLI_IMAGE_MAX_PIXELS) {
        snprintf(err, errlen, "%s: image %lux%lu is too large (limit 32768 per side, 33554432 pixels)",
                 path, w, h);
        return -1;
    }
    s->d.out_color_space = s->d.jpeg_color_space == JCS_GRAYSCALE ? JCS_GRAYSCALE : JCS_RGB;
    return 0;
}

static int jload_pixels(jload_state *s, const char *path, char *err, size_t errlen)
{
    char sub[160];
    jpeg_start_decompress(&s->d);
    if (s->d.output_components != 1 && s->d.output_components != 3) {
        snprintf(err, errlen, "%s: unexpected JPEG channel count %d", path, s->d.output_components);
        return -1;
    }
    if (cli_image_alloc(&s->img, (int)s->d.output_width, (int)s->d.output_height,
                        s->d.output_components, 8, sub, sizeof sub) != 0) {
        snprintf(err, errlen, "%s: %s", path, sub);
        return -1;
    }
    while (s->d.output_scanline < s->d.output_height) {
        JSAMPROW row = s->img.data + (size_t)s->d.output_scanline * s->img.stride;
        jpeg_read_scanlines(&s->d, &row, 1);
    }
    jpeg_finish_decompress(&s->d);
    return 0;
}

static int jload_decode(jload_state *s, const char *path, char *err, size_t errlen)
{
    if (setjmp(s->ctx.jb)) {
        if (feof(s->fp))
            snprintf(err, errlen, "%s: truncated JPEG (file ends early; %s)", path, s->ctx.msg);
        else
            snprintf(err, errlen, "%s: corrupt JPEG (%s)", path, s->ctx.msg);
        return -1;
    }
    jpeg_create_decompress(&s->d);
    s->created = 1;
    jpeg_stdio_src(&s->d, s->fp);
    if (jload_header(s, path, err, errlen) != 0)
        return -1;
    return jload_pixels(s, path, err, errlen);
}

int cli_jpeg_load(const char *path, cli_image *out, char *err, size_t errlen)
{
    jload_state *s;
    int rc = -1;
    char dummy[8];
    if (!err || !errlen) {
        err = dummy;
        errlen = sizeof dummy;
    }
    memset(out, 0, sizeof *out);
    s = (jload_state *)calloc(1, sizeof *s);
    if (!s) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    s->fp = fopen(path, "rb");
    if (!s->fp) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
    } else {
        install_errors(&s->ctx);
        s->d.err = &s->ctx.mgr;
        if (jload_decode(s, path, err, errlen) == 0) {
            *out = s->img;
            memset(&s->img, 0, sizeof s->img);
            rc = 0;
        }
    }
    if (s->created)
        jpeg_destroy_decompress(&s->d);
    if (s->fp)
        fclose(s->fp);
    cli_image_free(&s->img);
    free(s);
    return rc;
}

/* ------------------------------------------------------------------ save */

typedef struct jsave_state {
    jpeg_err_ctx ctx;
    struct jpeg_compress_struct c;
    int created;
    cli_atomic out;
} jsave_state;

static int jsave_encode(jsave_state *s, const cli_image *img, const char *path,
                        char *err, size_t errlen)
{
    int y;
    if (setjmp(s->ctx.jb)) {
        snprintf(err, errlen, "%s: JPEG write failed (%s)", path, s->ctx.msg);
        return -1;
    }
    jpeg_create_compress(&s->c);
    s->created = 1;
    jpeg_stdio_dest(&s->c, s->out.f);
    s->c.image_width = (JDIMENSION)img->w;
    s->c.image_height = (JDIMENSION)img->h;
    s->c.input_components = img->channels;
    s->c.in_color_space = img->channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_set_defaults(&s->c);
    jpeg_set_quality(&s->c, CLI_JPEG_QUALITY, TRUE);
    jpeg_start_compress(&s->c, TRUE);
    for (y = 0; y < img->h; y++) {
        JSAMPROW row = img->data + (size_t)y * img->stride;
        jpeg_write_scanlines(&s->c, &row, 1);
    }
    jpeg_finish_compress(&s->c);
    return 0;
}

int cli_jpeg_save(const char *path, const cli_image *img, char *err, size_t errlen)
{
    jsave_state *s;
    int rc;
    char dummy[8];
    if (!err || !errlen) {
        err = dummy;
        errlen = sizeof dummy;
    }
    if (img->bitdepth != 8) {
        snprintf(err, errlen, "%s: cannot write a %d-bit image as JPEG (8 bits only; write a .png)",
                 path, img->bitdepth);
        return -1;
    }
    if (img->channels != 1 && img->channels != 3) {
        snprintf(err, errlen, "%s: cannot write an image with alpha as JPEG (write a .png)", path);
        return -1;
    }
    s = (jsave_state *)calloc(1, sizeof *s);
    if (!s) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    if (cli_atomic_open(&s->out, path, err, errlen) != 0) {
        free(s);
        return -1;
    }
    install_errors(&s->ctx);
    s->c.err = &s->ctx.mgr;
    rc = jsave_encode(s, img, path, err, errlen);
    if (s->created)
        jpeg_destroy_compress(&s->c);
    if (rc == 0)
        rc = cli_atomic_commit(&s->out, err, errlen);
    else
        cli_atomic_abort(&s->out);
    free(s);
    return rc;
}
