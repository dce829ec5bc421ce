/* fuzz_envmap.c — environment maps (skin_envmap_load: read, channel choice, value checks,
 * the importance-sampling distribution) on arbitrary bytes as EXR, HDR or PNG (the first
 * byte picks the extension); an accepted map is then sampled and looked up like a light. */
#include "fuzz_oiio.h"
#include "skin/envmap.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const suffix[3] = {".exr", ".hdr", ".png"};
    if (size < 1)
        return 0;
    char path[512];
    if (skin_fuzz_temp_file(data + 1, size - 1, suffix[data[0] % 3], path, sizeof path) != 0)
        return 0;
    skin_context_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    skin_envmap_t *env = NULL;
    if (skin_envmap_load(&ctx, path, &env) == SKIN_OK) {
        for (int i = 0; i <= 8; ++i)
            for (int j = 0; j <= 8; ++j) {
                float pdf = 0.0f;
                skin_light_uv_t uv = skin_light_envmap_sample_uv(&env->map, i / 8.0f * 0.999f, j / 8.0f * 0.999f, &pdf);
                (void)skin_light_envmap_lookup(&env->map, uv);
                (void)skin_light_envmap_pdf_uv(&env->map, uv);
            }
        skin_envmap_destroy(&env);
    } else if (ctx.message[0] == '\0' || strchr(ctx.message, '\n')) {
        abort();
    }
    unlink(path);
    return 0;
}
