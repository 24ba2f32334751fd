/* Fuzz target: the JPEG reader (tools/jpeg_io.c, cli_jpeg_load). The bytes
 * are the file. Properties (a failure traps):
 *   - the same file loaded twice gives the same image, byte for byte;
 *   - an accepted image is 8-bit gray or RGB within the size limits;
 *   - saved as JPEG and read again it keeps its size and channels, and as
 *     PNG it comes back bit for bit;
 *   - a refusal has a one-line message and leaves the image zeroed;
 *   - no leak on any path (libjpeg's error exits included). */
#define _POSIX_C_SOURCE 200809L
#include "fuzz_util.h"
#include "fuzz_file.h"
#include "jpeg_io.h"

static int same_image(const cli_image *a, const cli_image *b)
{
    size_t row, y;
    if (a->w != b->w || a->h != b->h || a->channels != b->channels || a->bitdepth != b->bitdepth)
        return 0;
    row = (size_t)a->w * (size_t)a->channels;
    for (y = 0; y < (size_t)a->h; y++)
        if (memcmp(a->data + y * a->stride, b->data + y * b->stride, row) != 0) return 0;
    return 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[128], out[128], err[512];
    cli_image a, b, c;
    int ra, rb;
    fuzz_write("in.jpg", data, size, path, sizeof path);
    ra = cli_jpeg_load(path, &a, err, sizeof err);
    if (ra != 0) FUZZ_CHECK(fuzz_one_line(err) && a.data == NULL);
    rb = cli_jpeg_load(path, &b, err, sizeof err);
    FUZZ_CHECK(ra == rb);
    if (ra != 0) return 0;
    FUZZ_CHECK(a.w >= 1 && a.h >= 1 && (long)a.w * a.h <= CLI_IMAGE_MAX_PIXELS);
    FUZZ_CHECK((a.channels == 1 || a.channels == 3) && a.bitdepth == 8 && a.data != NULL);
    FUZZ_CHECK(same_image(&a, &b));
    cli_image_free(&b);
    snprintf(out, sizeof out, "%s/out.jpg", fuzz_dir());
    FUZZ_CHECK(cli_jpeg_save(out, &a, err, sizeof err) == 0);
    FUZZ_CHECK(cli_jpeg_load(out, &c, err, sizeof err) == 0);
    FUZZ_CHECK(c.w == a.w && c.h == a.h && c.channels == a.channels);
    cli_image_free(&c);
    snprintf(out, sizeof out, "%s/out.png", fuzz_dir());
    FUZZ_CHECK(cli_png_save(out, &a, err, sizeof err) == 0);
    FUZZ_CHECK(cli_png_load(out, &c, err, sizeof err) == 0);
    FUZZ_CHECK(same_image(&a, &c));
    cli_image_free(&a);
    cli_image_free(&c);
    return 0;
}
