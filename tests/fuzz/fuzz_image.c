/* fuzz_image.c — texture loading (OpenImageIO read, sRGB decode, the coefficient-texture
 * checks) on arbitrary bytes as PNG, EXR or JPEG (the first byte picks the extension). */
#include "fuzz_oiio.h"
#include "skin/image.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const suffix[3] = {".png", ".exr", ".jpg"};
    if (size < 1)
        return 0;
    char path[512];
    if (skin_fuzz_temp_file(data + 1, size - 1, suffix[data[0] % 3], path, sizeof path) != 0)
        return 0;
    skin_context_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    skin_image_t img;
    if (skin_image_read(&ctx, path, 0, &img) == SKIN_OK) {
        (void)skin_image_require_coefficients(&ctx, &img, path);
        size_t first = 0;
        (void)skin_image_count_nonfinite(&img, &first);
        skin_image_destroy(&img);
    } else if (ctx.message[0] == '\0' || strchr(ctx.message, '\n')) {
        abort();
    }
    unlink(path);
    return 0;
}
