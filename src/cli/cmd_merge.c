/*
 * cmd_merge.c — `skinvdb merge`: partial renders of one frame (different seeds, or
 * different crops) into one EXR, and optionally its PNG preview (SPEC §8; skin/film.h).
 *
 * All inputs are checked before anything is written; the output goes through the atomic
 * writer, so a refused or failed merge leaves no file behind.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cli/cli.h"
#include "skin/film.h"

/* Non-zero when `path` ends in `ext` (case-insensitive). */
static int has_extension(const char *path, const char *ext)
{
    size_t n = strlen(path), e = strlen(ext);
    return n > e && strcasecmp(path + n - e, ext) == 0;
}

static skin_result_t check_outputs(skin_cli_t *cli, const char *output, const char *png, double exposure)
{
    if (!output)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: an output EXR is required (merge A.exr B.exr -o OUT.exr)");
    if (!has_extension(output, ".exr"))
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: '%s' is not an .exr path", output);
    if (png && !has_extension(png, ".png"))
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "--png: '%s' is not a .png path", png);
    if (!isfinite(exposure) || fabs(exposure) > 64.0)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "--exposure: %g is not a number of stops in [-64, 64]", exposure);
    return SKIN_OK;
}

static int print_summary(skin_cli_t *cli, const char *output, const char *png, const skin_film_t *film,
                         const skin_film_meta_t *meta, const skin_film_merge_report_t *report)
{
    const skin_film_crop_t *c = &report->crop;
    if (!cli->json) {
        printf("merge: %d part%s (%s) -> %s: %d x %d frame, crop %d,%d,%d,%d, %u spp, seed %.80s%s\n", report->parts,
               report->parts == 1 ? "" : "s", skin_film_merge_kind_name(report->kind), output, film->full_width,
               film->full_height, c->x0, c->y0, c->x1, c->y1, report->spp, meta->seed,
               strlen(meta->seed) > 80 ? "..." : "");
        if (png)
            printf("preview: %s\n", png);
        return 0;
    }
    json_t *o = json_object();
    json_object_set_new(o, "output", json_string(output));
    json_object_set_new(o, "png", png ? json_string(png) : json_null());
    json_object_set_new(o, "kind", json_string(skin_film_merge_kind_name(report->kind)));
    json_object_set_new(o, "parts", json_integer(report->parts));
    json_object_set_new(o, "spp", json_integer((json_int_t)report->spp));
    json_object_set_new(o, "seed", json_string(meta->seed));
    json_t *frame = json_array();
    json_array_append_new(frame, json_integer(film->full_width));
    json_array_append_new(frame, json_integer(film->full_height));
    json_object_set_new(o, "full_size", frame);
    json_t *crop = json_array();
    const int corners[4] = {c->x0, c->y0, c->x1, c->y1};
    for (int i = 0; i < 4; ++i)
        json_array_append_new(crop, json_integer(corners[i]));
    json_object_set_new(o, "crop", crop);
    json_object_set_new(o, "render_seconds", json_real(meta->render_seconds));
    json_object_set_new(o, "scene", json_string(meta->scene));
    json_object_set_new(o, "mode", json_string(meta->mode));
    json_object_set_new(o, "estimator", json_string(meta->estimator));
    return skin_json_emit(cli, o);
}

static int run_merge(skin_cli_t *cli, int argc, char **argv)
{
    const char *output = NULL, *png = NULL;
    double exposure = 0.0;
    int half = 0;
    const skin_option_t options[] = {
        {"-o", SKIN_OPT_STRING, &output, NULL},
        {"--output", SKIN_OPT_STRING, &output, NULL},
        {"--png", SKIN_OPT_STRING, &png, NULL},
        {"--exposure", SKIN_OPT_DOUBLE, &exposure, NULL},
        {"--half", SKIN_OPT_FLAG, &half, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    const char **inputs = malloc((size_t)(argc > 0 ? argc : 1) * sizeof *inputs);
    if (!inputs)
        return skin_cli_fail(cli, skin_error(&cli->ctx, SKIN_ERR_NOMEM, "merge: out of memory"));
    int count = 0;
    skin_result_t r = skin_cli_parse(cli, options, argc, argv, inputs, argc, &count);
    if (r == SKIN_OK && count == 0)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "merge: no input files (merge A.exr B.exr ... -o OUT.exr)");
    if (r == SKIN_OK)
        r = check_outputs(cli, output, png, exposure);
    skin_film_meta_t *meta = r == SKIN_OK ? malloc(sizeof *meta) : NULL;
    if (r == SKIN_OK && !meta)
        r = skin_error(&cli->ctx, SKIN_ERR_NOMEM, "merge: out of memory");
    skin_film_t *film = NULL;
    skin_film_merge_report_t report;
    memset(&report, 0, sizeof report);
    if (r == SKIN_OK)
        r = skin_film_merge_files(&cli->ctx, inputs, count, &film, meta, &report);
    if (r == SKIN_OK) {
        meta->half = half;
        r = skin_film_write(&cli->ctx, film, output, png, (float)exposure, meta);
    }
    int rc = r == SKIN_OK ? print_summary(cli, output, png, film, meta, &report) : skin_cli_fail(cli, r);
    skin_film_destroy(&film);
    free(meta);
    free(inputs);
    return rc;
}

const skin_command_t skin_cmd_merge = {
    "merge",
    "merge partial renders (different seeds or crops) of one frame into one EXR",
    "usage: skinvdb merge PART.exr [PART.exr ...] -o OUT.exr [--png OUT.png] [--exposure E] [--half] [--json]\n"
    "\n"
    "Combines EXRs written by `skinvdb render` for one frame, so a frame can be split\n"
    "across processes or machines (see docs/distributed.md). The kind of merge is read off\n"
    "the files:\n"
    "  seeds  every part has the same --crop (or none) and its own --seed: the samples are\n"
    "         pooled, so the result is the spp-weighted mean of beauty and every AOV, its\n"
    "         variance is that of the pooled mean, spp is the sum and the seed attribute\n"
    "         lists the seeds (\"1,2,3\");\n"
    "  crops  every part has the same seed and spp and its own --crop: the crops are\n"
    "         stitched into their bounding box, which they must cover without overlap.\n"
    "One part is copied. Merged files can be merged again (their seed lists must not meet).\n"
    "\n"
    "Refused (exit 2, one line naming the file): a file not written by skinvdb render (a\n"
    "missing attribute or channel), different frame sizes, modes, estimators or scene\n"
    "files, a seed in two parts of one crop, parts that share neither the crop nor the\n"
    "seed and spp, overlapping crops, crops leaving a gap, NaN or infinite pixels.\n"
    "Nothing is written unless the merge succeeds.\n"
    "\n"
    "  -o, --output OUT.exr    the merged EXR (float; --half for half floats)\n"
    "  --png OUT.png           also an 8-bit sRGB preview of beauty\n"
    "  --exposure E            preview exposure in stops, beauty x 2^E (default 0)\n"
    "  --half                  store the EXR as half floats (smaller, ~3 digits)\n"
    "  --json                  keys output, png, kind, parts, spp, seed, full_size, crop,\n"
    "                          render_seconds (summed over parts), scene, mode, estimator\n"
    "\n"
    "examples:\n"
    "  skinvdb merge seed1.exr seed2.exr seed3.exr -o head.exr --png head.png\n"
    "  skinvdb merge top.exr bottom.exr -o head.exr\n",
    run_merge,
};
