/* epirect CLI — JPEG files in and out (libjpeg-turbo), private to png_io.c,
 * which dispatches to it: by the file's signature (FF D8 FF) on load, by
 * the output's extension (.jpg, .jpeg) on save. Compiled only when the
 * build found libjpeg (EPR_TOOL_JPEG=1).
 *
 * Load: 8-bit gray stays 1 channel, every other colour JPEG becomes 8-bit
 * RGB; CMYK/YCCK, 12-bit and images over the CLI_IMAGE_MAX_* limits are
 * refused. A truncated or corrupt file (any libjpeg warning included) is
 * refused, never returned with made-up pixels. EXIF orientation is ignored:
 * pixels are used as stored.
 * Save: 8-bit gray or RGB at quality 95, atomically (cli_atomic); 16-bit
 * and images with alpha are refused.
 * Both return 0, or -1 with "FILE: problem" in err. */
#ifndef EPIRECT_JPEG_IO_H
#define EPIRECT_JPEG_IO_H

#include "png_io.h"

#define CLI_JPEG_QUALITY 95

int cli_jpeg_load(const char *path, cli_image *img, char *err, size_t errlen);
int cli_jpeg_save(const char *path, const cli_image *img, char *err, size_t errlen);

#endif
