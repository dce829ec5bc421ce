/* fuzz_vdb.c — OpenVDB files through skinvdb's pre-scan and OpenVDB's reader, as `info`
 * (skin_grid_file_describe) and `edit` (skin_vdb_set_read, which reads every grid whole)
 * take them, on arbitrary bytes. */
#include "fuzz.h"
#include "skin/grid_file.h"
#include "voxelize/vdb_adapter.h"

static void check_error(const skin_context_t *ctx)
{
    if (ctx->message[0] == '\0' || strchr(ctx->message, '\n'))
        abort(); /* an error must be one non-empty line */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[512];
    if (skin_fuzz_temp_file(data, size, ".vdb", path, sizeof path) != 0)
        return 0;
    skin_context_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    skin_grid_file_t desc;
    if (skin_grid_file_describe(&ctx, path, &desc) == SKIN_OK)
        skin_grid_file_destroy(&desc);
    else
        check_error(&ctx);
    static const char *const order[] = {"sdf", "melanin", "blend", "hemoglobin"};
    skin_vdb_set_t *set = NULL;
    int as_half = 0;
    if (skin_vdb_set_read(&ctx, path, order, 4, &set, &as_half) == SKIN_OK) {
        for (int i = 0; i < skin_vdb_set_grid_count(set); ++i) {
            skin_vdb_grid_stats_t st;
            skin_vdb_set_grid_stats(set, i, &st);
        }
        skin_vdb_set_destroy(&set);
    } else {
        check_error(&ctx);
    }
    unlink(path);
    return 0;
}
