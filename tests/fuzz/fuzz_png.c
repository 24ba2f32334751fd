/* Fuzz target: the image loader (tools/png_io.c, cli_png_load; JPEG files
 * reach tools/jpeg_io.c through it, fuzz_jpeg.c aims at them). The bytes
 * are the file. Properties (a failure traps):
 *   - the same file loaded twice gives the same image, byte for byte;
 *   - an accepted image is within the documented limits and formats;
 *   - saved as PNG and loaded again, it comes back bit for bit (the
 *     writer keeps channels and depth);
 *   - a refusal has a one-line message and leaves the image zeroed;
 *   - no leak on any path (ASan's leak check). */
#define _POSIX_C_SOURCE 200809L
#include "fuzz_util.h"
#include "fuzz_file.h"
#include "png_io.h"

static int same_image(const cli_image *a, const cli_image *b)
{
    size_t row, y;
    if (a->w != b->w || a->h != b->h || a->channels != b->channels || a->bitdepth != b->bitdepth)
        return 0;
    row = (size_t)a->w * (size_t)a->channels * (size_t)(a->bitdepth / 8);
    for (y = 0; y < (size_t)a->h; y++)
        if (memcmp(a->data + y * a->stride, b->data + y * b->stride, row) != 0) return 0;
    return 1;
}

static void check_valid(const cli_image *im)
{
    FUZZ_CHECK(im->w >= 1 && im->h >= 1 && im->w <= CLI_IMAGE_MAX_DIM && im->h <= CLI_IMAGE_MAX_DIM);
    FUZZ_CHECK((long)im->w * im->h <= CLI_IMAGE_MAX_PIXELS);
    FUZZ_CHECK(im->channels >= 1 && im->channels <= 4);
    FUZZ_CHECK(im->bitdepth == 8 || im->bitdepth == 16);
    FUZZ_CHECK(im->stride >= (size_t)im->w * im->channels * (im->bitdepth / 8) && im->data != NULL);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[128], out[128], err[512];
    cli_image a, b, c;
    int ra, rb;
    fuzz_write("in.img", data, size, path, sizeof path);
    ra = cli_png_load(path, &a, err, sizeof err);
    if (ra != 0) FUZZ_CHECK(fuzz_one_line(err) && a.data == NULL);
    rb = cli_png_load(path, &b, err, sizeof err);
    FUZZ_CHECK(ra == rb);
    if (ra != 0) return 0;
    check_valid(&a);
    FUZZ_CHECK(same_image(&a, &b));
    snprintf(out, sizeof out, "%s/out.png", fuzz_dir());
    FUZZ_CHECK(cli_png_save(out, &a, err, sizeof err) == 0);
    FUZZ_CHECK(cli_png_load(out, &c, err, sizeof err) == 0);
    FUZZ_CHECK(same_image(&a, &c));
    cli_image_free(&a);
    cli_image_free(&b);
    cli_image_free(&c);
    return 0;
}
