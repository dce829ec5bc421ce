/* fuzz_sidecar.c — the .nvdb.json sidecar that `info` reads beside a NanoVDB file
 * (skin_grid_file_read_sidecar: jansson, then every key flattened into text), on
 * arbitrary bytes. */
#include "fuzz.h"
#include "skin/grid_file.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[512];
    if (skin_fuzz_temp_file(data, size, ".nvdb.json", path, sizeof path) != 0)
        return 0;
    skin_context_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    skin_grid_file_t desc;
    memset(&desc, 0, sizeof desc);
    if (skin_grid_file_read_sidecar(&ctx, path, &desc) != SKIN_OK &&
        (ctx.message[0] == '\0' || strchr(ctx.message, '\n')))
        abort(); /* an error must be one non-empty line */
    skin_grid_file_destroy(&desc);
    unlink(path);
    return 0;
}
