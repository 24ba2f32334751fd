/* epirect CLI — PNG (libpng) and JPEG (libjpeg, optional) files in and out, and a few image helpers the
 * subcommands share (format conversion, planes, side-by-side, lines).
 *
 * In memory an image is interleaved, row-major, top row first:
 *   channels 1 = gray, 2 = gray+alpha, 3 = RGB, 4 = RGBA;
 *   bitdepth 8 (unsigned char samples) or 16 (uint16_t samples in HOST byte
 *   order, so a 16-bit row can be handed to the remap as uint16_t*).
 * stride is the distance between rows in bytes (>= w * channels * bitdepth/8).
 * Pixel (x, y) of channel c: data + y*stride + (x*channels + c)*(bitdepth/8).
 *
 * Host only (heap, stdio). Every function returns 0 on success or -1 with a
 * one-line "FILE: problem" message in err (err may be NULL).
 */
#ifndef EPIRECT_PNG_IO_H
#define EPIRECT_PNG_IO_H

#include <stddef.h>
#include <stdint.h>

/* Largest image accepted by cli_png_load and cli_image_alloc: each side at
 * most CLI_IMAGE_MAX_DIM pixels and at most CLI_IMAGE_MAX_PIXELS pixels in
 * all (about 256 MiB for 16-bit RGBA). Larger files are refused with a
 * clear message before any pixel memory is allocated. */
#define CLI_IMAGE_MAX_DIM 32768
#define CLI_IMAGE_MAX_PIXELS (1L << 25)   /* 33,554,432 px, e.g. 8192 x 4096 */

typedef struct cli_image {
    int w, h;             /* pixels */
    int channels;         /* 1 gray, 2 gray+alpha, 3 RGB, 4 RGBA */
    int bitdepth;         /* 8 or 16 */
    size_t stride;        /* bytes per row */
    unsigned char *data;  /* malloc'ed, h * stride bytes */
} cli_image;

/* Allocate a zero-filled image (stride = w * channels * bitdepth / 8).
 * Refuses sizes above the limits. img is zeroed on failure. */
int cli_image_alloc(cli_image *img, int w, int h, int channels, int bitdepth,
                    char *err, size_t errlen);

/* Free the pixels and zero the struct (safe on a zeroed struct). */
void cli_image_free(cli_image *img);

/* Bytes per sample (1 or 2) and per pixel. */
int cli_image_bytes_per_pixel(const cli_image *img);

/* Read an image file, PNG or JPEG, chosen by the file's signature (FF D8 FF
 * is JPEG), not its name. JPEG (only when built with libjpeg,
 * EPR_TOOL_JPEG=1; otherwise refused with "built without JPEG support"):
 * 8-bit gray or 8-bit RGB; CMYK and damaged files refused; EXIF
 * orientation ignored (pixels as stored); same size limits.
 * PNG: palette images are expanded to RGB (RGBA if they carry
 * transparency), gray below 8 bits is expanded to 8 bits, a tRNS chunk
 * becomes an alpha channel, 16-bit samples are kept (host byte order),
 * interlaced files are de-interlaced. A missing file, a non-PNG, a
 * truncated or corrupt file, or an image over the limits gives -1 and a
 * message naming the file; never a crash (libpng errors are caught with
 * setjmp). */
int cli_png_load(const char *path, cli_image *img, char *err, size_t errlen);

/* Write img, atomically: into a temporary file in the same directory, then
 * renamed over path. On failure nothing is left under path (an existing
 * file there is kept). The format follows path's extension
 * (case-insensitive): .png writes a PNG with img's own channels and bit
 * depth; .jpg/.jpeg a JPEG at quality 95 (8-bit gray or RGB only: 16-bit
 * and alpha are refused); anything else is refused (see
 * cli_image_check_save_path). */
int cli_png_save(const char *path, const cli_image *img, char *err, size_t errlen);

/* 0 if path names a file type cli_png_save can write in this build (.png,
 * and .jpg/.jpeg when built with libjpeg), else -1 with a message. Lets a
 * command refuse a bad -o before doing any work. */
int cli_image_check_save_path(const char *path, char *err, size_t errlen);

/* Channel plane c of src as a 1-channel image of the same bit depth
 * (allocated here). Lets a caller warp formats the remap does not take
 * directly (gray+alpha, 16-bit RGB) one plane at a time. */
int cli_image_extract_plane(const cli_image *src, int c, cli_image *plane,
                            char *err, size_t errlen);

/* Copy the 1-channel plane into channel c of dst (same w, h, bit depth). */
int cli_image_insert_plane(cli_image *dst, int c, const cli_image *plane,
                           char *err, size_t errlen);

/* Convert any image to 8-bit RGB (allocated here): 16-bit samples are
 * rounded to 8 bits, gray is replicated, alpha is dropped. */
int cli_image_to_rgb8(const cli_image *src, cli_image *out, char *err, size_t errlen);

/* The check picture: a and b (any formats) converted to 8-bit RGB and put
 * side by side, a on the left, with gap columns of black between them.
 * out is (a.w + gap + b.w) x max(a.h, b.h); a shorter image is padded
 * with black below. */
int cli_image_side_by_side(const cli_image *a, const cli_image *b, int gap,
                           cli_image *out, char *err, size_t errlen);

/* Draw a 1-pixel horizontal line at row y from column x0 to x1 inclusive
 * (clipped to the image; nothing drawn if y is outside). The colour is
 * given as 8-bit RGB and mapped to the image format: gray images get its
 * luma, 16-bit images the value scaled by 257, alpha is set opaque. */
void cli_image_draw_hline(cli_image *img, int y, int x0, int x1, const unsigned char rgb[3]);

/* Draw a small '+' of half-size r centred at the rounded (x, y), clipped,
 * same colour rules as cli_image_draw_hline. */
void cli_image_draw_cross(cli_image *img, double x, double y, int r, const unsigned char rgb[3]);

#endif
