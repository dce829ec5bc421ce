/* fuzz_exr.c — EXR files as skinvdb reads them (OpenImageIO pixels + OpenEXRCore header
 * attributes): a coefficient texture's channel checks (melanin, blend, hemoglobin and the
 * optional thickness, oxygenation and ink channels, any order and any extra channels), the
 * attribute-only read of `merge` and `info`, and a partial render read back as a film. */
#include "fuzz_oiio.h"
#include "skin/film.h"
#include "skin/image.h"

static void check_error(const skin_context_t *ctx)
{
    if (ctx->message[0] == '\0' || strchr(ctx->message, '\n'))
        abort(); /* an error must be one non-empty line */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[512];
    if (skin_fuzz_temp_file(data, size, ".exr", path, sizeof path) != 0)
        return 0;
    skin_context_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    skin_image_t img;
    if (skin_image_read(&ctx, path, 0, &img) == SKIN_OK) {
        if (skin_image_require_coefficients(&ctx, &img, path) != SKIN_OK)
            check_error(&ctx);
        size_t first = 0;
        (void)skin_image_count_nonfinite(&img, &first);
        skin_image_destroy(&img);
    } else {
        check_error(&ctx);
    }
    memset(&img, 0, sizeof img);
    if (skin_image_read_exr_attributes(&ctx, path, &img) != SKIN_OK)
        check_error(&ctx);
    skin_image_destroy(&img);
    skin_film_t *film = NULL;
    skin_film_meta_t meta;
    skin_film_meta_init(&meta);
    if (skin_film_read(&ctx, path, &film, &meta) == SKIN_OK)
        skin_film_destroy(&film);
    else
        check_error(&ctx);
    unlink(path);
    return 0;
}
