/* fuzz_sidecar.c — the .nvdb.json sidecar, on arbitrary bytes, through both of its readers:
 * `info` beside a NanoVDB file (skin_grid_file_read_sidecar: jansson, then every key
 * flattened into text) and the renderer's ink band for inked grids
 * (skin_voxel_ink_band_read: the two depth keys). */
#include "fuzz.h"

#include <math.h>

#include "skin/grid_file.h"
#include "skin/voxel_volume.h"

static void check_error(const skin_context_t *ctx)
{
    if (ctx->message[0] == '\0' || strchr(ctx->message, '\n'))
        abort(); /* an error must be one non-empty line */
}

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
    if (skin_grid_file_read_sidecar(&ctx, path, &desc) != SKIN_OK)
        check_error(&ctx);
    skin_grid_file_destroy(&desc);

    char nvdb[512]; /* the grid file the sidecar sits beside: the path less ".json" */
    snprintf(nvdb, sizeof nvdb, "%.*s", (int)(strlen(path) - strlen(".json")), path);
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    double a = NAN, b = NAN;
    if (skin_voxel_ink_band_read(&ctx, nvdb, &a, &b) == SKIN_OK) {
        if (isnan(a) || isnan(b))
            abort(); /* a band it accepts is two numbers */
    } else {
        check_error(&ctx);
    }
    unlink(path);
    return 0;
}
