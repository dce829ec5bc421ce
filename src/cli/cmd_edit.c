/*
 * cmd_edit.c — `skinvdb edit`: biological edits of a coefficient texture (skin/edit.h)
 * or of voxelize's grids (skin/grid_edit.h).
 *
 * Reads coef.exr, checks it, loads every mask and map first (so a bad file fails before
 * any work), applies the requested edits in the fixed order of edit.h (thickness, tan,
 * freckles, vitiligo, flush, oxygenation, tattoo), records them in the `skinvdb_edits`
 * attribute and writes the result atomically as a float EXR.
 *
 * A grid file (.vdb or .nvdb by name, or an OpenVDB / NanoVDB file by its magic number)
 * takes the edits that need no UV space (thickness, tan, flush, oxygenation) through
 * skin_grid_edit_run; the others are refused before anything is read.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "skin/edit.h"
#include "skin/grid_edit.h"
#include "skin/grid_file.h"
#include "skin/image.h"

typedef struct edit_args {
    const char *input, *output;
    double tan, vitiligo_floor, feather, flush, oxygenation, thickness_mm, ink_density;
    const char *vitiligo, *freckles_mask, *flush_mask, *oxygenation_mask, *thickness_map, *tattoo, *ink_depth;
    long long freckles, seed;
    double freckle_radius, freckle_strength;
    int has_tan, has_floor, has_feather, has_freckles, has_seed, has_radius, has_strength, has_flush, has_oxygenation,
        has_thickness, has_density;
    skin_edit_tattoo_t ink;
} edit_args_t;

/* What the run did, one entry per edit applied. */
typedef struct edit_report {
    json_t *edits; /* array of {edit, ..., changed, clamped} */
} edit_report_t;

/* "a,b" → two finite numbers. */
static skin_result_t parse_band(skin_context_t *ctx, const char *text, double *a, double *b)
{
    char *end = NULL;
    *a = strtod(text, &end);
    if (end == text || *end != ',')
        return skin_error(ctx, SKIN_ERR_USAGE, "--ink-depth-mm: expected a,b in mm, got '%s'", text);
    const char *second = end + 1;
    *b = strtod(second, &end);
    if (end == second || *end != '\0' || !isfinite(*a) || !isfinite(*b))
        return skin_error(ctx, SKIN_ERR_USAGE, "--ink-depth-mm: expected a,b in mm, got '%s'", text);
    return SKIN_OK;
}

/* Options that only mean something with another one. */
static skin_result_t check_dependencies(skin_context_t *ctx, const edit_args_t *a)
{
    struct {
        int given;
        int needed;
        const char *option, *needs;
    } deps[] = {
        {a->has_floor, a->vitiligo != NULL, "--vitiligo-floor", "--vitiligo"},
        {a->has_seed, a->has_freckles, "--seed", "--freckles"},
        {a->has_radius, a->has_freckles, "--freckle-radius", "--freckles"},
        {a->has_strength, a->has_freckles, "--freckle-strength", "--freckles"},
        {a->freckles_mask != NULL, a->has_freckles, "--freckles-mask", "--freckles"},
        {a->flush_mask != NULL, a->has_flush, "--flush-mask", "--flush"},
        {a->oxygenation_mask != NULL, a->has_oxygenation, "--oxygenation-mask", "--oxygenation"},
        {a->ink_depth != NULL, a->tattoo != NULL, "--ink-depth-mm", "--tattoo"},
        {a->has_density, a->tattoo != NULL, "--ink-density", "--tattoo"},
        {a->has_feather,
         a->vitiligo || a->freckles_mask || a->flush_mask || a->oxygenation_mask, "--feather", "a mask"},
    };
    for (size_t i = 0; i < sizeof deps / sizeof deps[0]; ++i)
        if (deps[i].given && !deps[i].needed)
            return skin_error(ctx, SKIN_ERR_USAGE, "%s: only with %s", deps[i].option, deps[i].needs);
    if (a->has_thickness && a->thickness_map)
        return skin_error(ctx, SKIN_ERR_USAGE, "--thickness-mm: give either --thickness-mm or --thickness-map");
    if (!(a->has_tan || a->vitiligo || a->has_freckles || a->has_flush || a->has_oxygenation || a->has_thickness ||
          a->thickness_map || a->tattoo))
        return skin_error(ctx, SKIN_ERR_USAGE, "edit: no edit given (see 'skinvdb help edit')");
    if (a->has_freckles && !(a->freckles >= 0 && a->freckles <= SKIN_EDIT_FRECKLES_MAX))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--freckles: %lld is not a count in [0, %d]", a->freckles,
                          SKIN_EDIT_FRECKLES_MAX);
    if (a->has_seed && a->seed < 0)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--seed: %lld is negative", a->seed);
    if (a->has_radius && !(a->freckle_radius > 0.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--freckle-radius: %g is not a positive radius in texels",
                          a->freckle_radius);
    if (a->has_strength && !(a->freckle_strength > 0.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--freckle-strength: %g is not positive", a->freckle_strength);
    return SKIN_OK;
}

static skin_result_t parse_args(skin_cli_t *cli, int argc, char **argv, edit_args_t *a)
{
    memset(a, 0, sizeof *a);
    a->vitiligo_floor = SKIN_EDIT_DEFAULT_VITILIGO_FLOOR;
    a->seed = 1;
    a->ink = skin_edit_tattoo_default();
    a->ink_density = a->ink.density;
    const skin_option_t options[] = {
        {"--tan", SKIN_OPT_DOUBLE, &a->tan, &a->has_tan},
        {"--vitiligo", SKIN_OPT_STRING, &a->vitiligo, NULL},
        {"--vitiligo-floor", SKIN_OPT_DOUBLE, &a->vitiligo_floor, &a->has_floor},
        {"--feather", SKIN_OPT_DOUBLE, &a->feather, &a->has_feather},
        {"--freckles", SKIN_OPT_INT, &a->freckles, &a->has_freckles},
        {"--seed", SKIN_OPT_INT, &a->seed, &a->has_seed},
        {"--freckle-radius", SKIN_OPT_DOUBLE, &a->freckle_radius, &a->has_radius},
        {"--freckle-strength", SKIN_OPT_DOUBLE, &a->freckle_strength, &a->has_strength},
        {"--freckles-mask", SKIN_OPT_STRING, &a->freckles_mask, NULL},
        {"--flush", SKIN_OPT_DOUBLE, &a->flush, &a->has_flush},
        {"--flush-mask", SKIN_OPT_STRING, &a->flush_mask, NULL},
        {"--oxygenation", SKIN_OPT_DOUBLE, &a->oxygenation, &a->has_oxygenation},
        {"--oxygenation-mask", SKIN_OPT_STRING, &a->oxygenation_mask, NULL},
        {"--thickness-mm", SKIN_OPT_DOUBLE, &a->thickness_mm, &a->has_thickness},
        {"--thickness-map", SKIN_OPT_STRING, &a->thickness_map, NULL},
        {"--tattoo", SKIN_OPT_STRING, &a->tattoo, NULL},
        {"--ink-depth-mm", SKIN_OPT_STRING, &a->ink_depth, NULL},
        {"--ink-density", SKIN_OPT_DOUBLE, &a->ink_density, &a->has_density},
        {"-o", SKIN_OPT_STRING, &a->output, NULL},
        {"--output", SKIN_OPT_STRING, &a->output, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    const char *positional[1] = {NULL};
    int npos = 0;
    skin_result_t rc = skin_cli_parse(cli, options, argc, argv, positional, 1, &npos);
    if (rc == SKIN_OK && npos != 1)
        rc = skin_error(&cli->ctx, SKIN_ERR_USAGE, "edit: expected one coefficient texture (see 'skinvdb help edit')");
    if (rc == SKIN_OK && !a->output)
        rc = skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: required (the .exr or .vdb to write)");
    if (rc == SKIN_OK && a->ink_depth)
        rc = parse_band(&cli->ctx, a->ink_depth, &a->ink.depth_min_mm, &a->ink.depth_max_mm);
    if (rc == SKIN_OK)
        rc = check_dependencies(&cli->ctx, a);
    a->input = positional[0];
    a->ink.density = a->ink_density;
    return rc;
}

static int ends_with(const char *s, const char *tail)
{
    size_t n = strlen(s), m = strlen(tail);
    return n >= m && strcmp(s + n - m, tail) == 0;
}

/* A grid file: named .vdb / .nvdb, or one by its magic number. */
static int is_grid_input(const char *path)
{
    skin_grid_format_t f = skin_grid_file_sniff(path);
    return ends_with(path, ".vdb") || ends_with(path, ".nvdb") || f == SKIN_GRID_FORMAT_VDB ||
           f == SKIN_GRID_FORMAT_NVDB;
}

/* The output's kind follows the input's; on grids, the edits that need UV space are refused. */
static skin_result_t check_mode(skin_context_t *ctx, const edit_args_t *a, int grid)
{
    if (!grid)
        return ends_with(a->output, ".exr")
                   ? SKIN_OK
                   : skin_error(ctx, SKIN_ERR_USAGE, "%s: the output must be an .exr", a->output);
    struct {
        int given;
        const char *option;
    } uv_only[] = {
        {a->has_freckles, "--freckles"},       {a->vitiligo != NULL, "--vitiligo"},
        {a->tattoo != NULL, "--tattoo"},       {a->thickness_map != NULL, "--thickness-map"},
        {a->flush_mask != NULL, "--flush-mask"}, {a->oxygenation_mask != NULL, "--oxygenation-mask"},
        {a->freckles_mask != NULL, "--freckles-mask"},
    };
    for (size_t i = 0; i < sizeof uv_only / sizeof uv_only[0]; ++i)
        if (uv_only[i].given)
            return skin_error(ctx, SKIN_ERR_USAGE,
                              "%s: %s needs a coefficient texture (edit coef.exr and re-run voxelize)", a->input,
                              uv_only[i].option);
    if (!ends_with(a->output, ".vdb"))
        return skin_error(ctx, SKIN_ERR_USAGE,
                          "%s: a grid edit writes a .vdb (its .nvdb and .nvdb.json beside it), not this", a->output);
    return SKIN_OK;
}

/* The images an edit run reads besides the texture, loaded before any edit. */
typedef struct edit_inputs {
    skin_image_t coef, thickness_map, ink;
    skin_edit_mask_t vitiligo, freckles, flush, oxygenation;
} edit_inputs_t;

static void inputs_destroy(edit_inputs_t *in)
{
    skin_image_destroy(&in->coef);
    skin_image_destroy(&in->thickness_map);
    skin_image_destroy(&in->ink);
    skin_edit_mask_destroy(&in->vitiligo);
    skin_edit_mask_destroy(&in->freckles);
    skin_edit_mask_destroy(&in->flush);
    skin_edit_mask_destroy(&in->oxygenation);
}

static void note_resampled(const skin_context_t *ctx, const char *path, int sw, int sh, const skin_image_t *coef)
{
    skin_note(ctx, "%s: %dx%d resampled bilinearly to the texture's %dx%d", path, sw, sh, coef->width,
              coef->height);
}

static skin_result_t load_mask(skin_cli_t *cli, const edit_args_t *a, const char *path, skin_edit_mask_t *mask,
                               const skin_image_t *coef)
{
    if (!path)
        return SKIN_OK;
    skin_result_t rc = skin_edit_mask_load(&cli->ctx, path, coef->width, coef->height, a->feather, mask);
    if (rc == SKIN_OK && mask->resampled)
        note_resampled(&cli->ctx, path, mask->source_width, mask->source_height, coef);
    return rc;
}

static skin_result_t load_inputs(skin_cli_t *cli, const edit_args_t *a, edit_inputs_t *in)
{
    skin_context_t *ctx = &cli->ctx;
    skin_result_t rc = skin_image_read(ctx, a->input, 0, &in->coef);
    if (rc == SKIN_OK)
        rc = skin_edit_validate(ctx, &in->coef, a->input);
    if (rc == SKIN_OK && a->has_feather && !(a->feather >= 0.0 && a->feather <= SKIN_EDIT_FEATHER_MAX))
        rc = skin_error(ctx, SKIN_ERR_BAD_VALUE, "--feather: %g is not a radius in [0, %g] texels", a->feather,
                        SKIN_EDIT_FEATHER_MAX);
    if (rc == SKIN_OK)
        rc = load_mask(cli, a, a->vitiligo, &in->vitiligo, &in->coef);
    if (rc == SKIN_OK)
        rc = load_mask(cli, a, a->freckles_mask, &in->freckles, &in->coef);
    if (rc == SKIN_OK)
        rc = load_mask(cli, a, a->flush_mask, &in->flush, &in->coef);
    if (rc == SKIN_OK)
        rc = load_mask(cli, a, a->oxygenation_mask, &in->oxygenation, &in->coef);
    if (rc == SKIN_OK && a->thickness_map)
        rc = skin_image_read(ctx, a->thickness_map, SKIN_IMAGE_READ_LINEAR, &in->thickness_map);
    if (rc == SKIN_OK && a->tattoo)
        rc = skin_image_read(ctx, a->tattoo, 0, &in->ink);
    return rc;
}

static void report_add(edit_report_t *report, const char *name, json_t *params, const skin_edit_stats_t *s)
{
    json_object_set_new(params, "edit", json_string(name));
    json_object_set_new(params, "changed", json_integer((json_int_t)s->changed));
    json_object_set_new(params, "clamped", json_integer((json_int_t)s->clamped));
    json_array_append_new(report->edits, params);
}

/* Record `text` in the texture's history and the edit in the report. */
static skin_result_t done(skin_cli_t *cli, skin_image_t *coef, edit_report_t *report, const char *name,
                          const char *text, json_t *params, const skin_edit_stats_t *s)
{
    report_add(report, name, params, s);
    skin_progress_add(cli->ctx.progress, 1);
    return skin_edit_record(&cli->ctx, coef, text);
}

static skin_result_t apply_edits(skin_cli_t *cli, const edit_args_t *a, edit_inputs_t *in, edit_report_t *report)
{
    skin_context_t *ctx = &cli->ctx;
    skin_image_t *coef = &in->coef;
    skin_edit_stats_t s = {0, 0};
    char text[1200];
    skin_result_t rc = SKIN_OK;
    int resampled = 0;
    if (rc == SKIN_OK && (a->has_thickness || a->thickness_map)) {
        rc = skin_edit_thickness(ctx, coef, a->thickness_mm, a->thickness_map ? &in->thickness_map : NULL,
                                 a->thickness_map, &resampled, &s);
        if (rc == SKIN_OK && resampled)
            note_resampled(ctx, a->thickness_map, in->thickness_map.width, in->thickness_map.height, coef);
        if (a->thickness_map)
            snprintf(text, sizeof text, "thickness-map %s", a->thickness_map);
        else
            snprintf(text, sizeof text, "thickness-mm %g", a->thickness_mm);
        json_t *p = json_object();
        json_object_set_new(p, a->thickness_map ? "map" : "thickness_mm",
                            a->thickness_map ? json_string(a->thickness_map) : json_real(a->thickness_mm));
        if (rc == SKIN_OK)
            rc = done(cli, coef, report, "thickness", text, p, &s);
        else
            json_decref(p);
    }
    if (rc == SKIN_OK && a->has_tan) {
        rc = skin_edit_tan(ctx, coef, a->tan, &s);
        snprintf(text, sizeof text, "tan %g", a->tan);
        if (rc == SKIN_OK)
            rc = done(cli, coef, report, "tan", text, json_pack("{s:f}", "factor", a->tan), &s);
    }
    if (rc == SKIN_OK && a->has_freckles) {
        skin_edit_freckles_t fp = {(int)a->freckles, (uint64_t)a->seed, a->freckle_radius, a->freckle_strength};
        rc = skin_edit_freckles(ctx, coef, &fp, a->freckles_mask ? &in->freckles : NULL, &s);
        snprintf(text, sizeof text, "freckles %lld seed %lld%s%s", a->freckles, a->seed,
                 a->freckles_mask ? " mask " : "", a->freckles_mask ? a->freckles_mask : "");
        if (rc == SKIN_OK)
            rc = done(cli, coef, report, "freckles", text,
                      json_pack("{s:I,s:I}", "count", (json_int_t)a->freckles, "seed", (json_int_t)a->seed), &s);
    }
    if (rc == SKIN_OK && a->vitiligo) {
        rc = skin_edit_vitiligo(ctx, coef, &in->vitiligo, a->vitiligo_floor, &s);
        snprintf(text, sizeof text, "vitiligo %s floor %g feather %g", a->vitiligo, a->vitiligo_floor, a->feather);
        if (rc == SKIN_OK)
            rc = done(cli, coef, report, "vitiligo", text,
                      json_pack("{s:s,s:f,s:f}", "mask", a->vitiligo, "floor", a->vitiligo_floor, "feather",
                                a->feather),
                      &s);
    }
    if (rc == SKIN_OK && a->has_flush) {
        rc = skin_edit_flush(ctx, coef, a->flush, a->flush_mask ? &in->flush : NULL, &s);
        snprintf(text, sizeof text, "flush %g%s%s", a->flush, a->flush_mask ? " mask " : "",
                 a->flush_mask ? a->flush_mask : "");
        if (rc == SKIN_OK)
            rc = done(cli, coef, report, "flush", text, json_pack("{s:f}", "factor", a->flush), &s);
    }
    if (rc == SKIN_OK && a->has_oxygenation) {
        rc = skin_edit_oxygenation(ctx, coef, a->oxygenation, a->oxygenation_mask ? &in->oxygenation : NULL, &s);
        snprintf(text, sizeof text, "oxygenation %g%s%s", a->oxygenation, a->oxygenation_mask ? " mask " : "",
                 a->oxygenation_mask ? a->oxygenation_mask : "");
        if (rc == SKIN_OK)
            rc = done(cli, coef, report, "oxygenation", text, json_pack("{s:f}", "oxygenation", a->oxygenation), &s);
    }
    if (rc == SKIN_OK && a->tattoo) {
        rc = skin_edit_tattoo(ctx, coef, &in->ink, a->tattoo, &a->ink, &resampled, &s);
        if (rc == SKIN_OK && resampled)
            note_resampled(ctx, a->tattoo, in->ink.width, in->ink.height, coef);
        snprintf(text, sizeof text, "tattoo %s depth %g,%g mm density %g/mm", a->tattoo, a->ink.depth_min_mm,
                 a->ink.depth_max_mm, a->ink.density);
        if (rc == SKIN_OK)
            rc = done(cli, coef, report, "tattoo", text,
                      json_pack("{s:s,s:[f,f],s:f}", "ink", a->tattoo, "depth_mm", a->ink.depth_min_mm,
                                a->ink.depth_max_mm, "density_per_mm", a->ink.density),
                      &s);
    }
    return rc;
}

static void print_summary(const edit_args_t *a, const skin_image_t *coef, const edit_report_t *report)
{
    printf("edit: %s → %s (%dx%d)\n", a->input, a->output, coef->width, coef->height);
    size_t i;
    json_t *e;
    json_array_foreach(report->edits, i, e)
    {
        printf("  %-12s %10lld texels changed", json_string_value(json_object_get(e, "edit")),
               (long long)json_integer_value(json_object_get(e, "changed")));
        json_int_t clamped = json_integer_value(json_object_get(e, "clamped"));
        if (clamped)
            printf(", %lld clamped", (long long)clamped);
        printf("\n");
    }
}

/* ---------------------------------------------------------------- grids */

static json_t *grid_edit_json(const edit_args_t *a, const skin_grid_edit_summary_t *s)
{
    json_t *o = json_object();
    json_object_set_new(o, "input", json_string(a->input));
    json_object_set_new(o, "output", json_string(s->vdb_path));
    json_object_set_new(o, "nvdb", json_string(s->nvdb_path));
    json_object_set_new(o, "sidecar", json_string(s->sidecar_path));
    json_object_set_new(o, "sidecar_from_input", json_boolean(s->sidecar_from_input));
    json_t *edits = json_array();
    for (int i = 0; i < s->edit_count; ++i) {
        const skin_grid_edit_report_t *r = &s->edits[i];
        const char *key = !strcmp(r->edit, "thickness") ? "thickness_mm"
                          : !strcmp(r->edit, "oxygenation") ? "oxygenation"
                                                            : "factor";
        json_t *e = json_object();
        json_object_set_new(e, "edit", json_string(r->edit));
        json_object_set_new(e, "grid", json_string(r->grid));
        json_object_set_new(e, key, json_real(r->parameter));
        json_object_set_new(e, "created", json_boolean(r->created));
        json_object_set_new(e, "active_voxels", json_integer((json_int_t)r->active_voxels));
        json_object_set_new(e, "changed", json_integer((json_int_t)r->changed));
        json_object_set_new(e, "clamped", json_integer((json_int_t)r->clamped));
        json_object_set_new(e, "background_before", isnan(r->background_before) ? json_null()
                                                                                  : json_real(r->background_before));
        json_object_set_new(e, "background_after", json_real(r->background_after));
        json_object_set_new(e, "background_clamped", json_boolean(r->background_clamped));
        json_array_append_new(edits, e);
    }
    json_object_set_new(o, "edits", edits);
    json_t *grids = json_array();
    for (int i = 0; i < s->grid_count; ++i) {
        const skin_voxelize_grid_summary_t *g = &s->grids[i];
        json_array_append_new(grids, json_pack("{s:s,s:f,s:I,s:f,s:f,s:f}", "name", g->name, "voxel_mm", g->voxel_mm,
                                               "active_voxels", (json_int_t)g->active_voxels, "background",
                                               g->background, "value_min", g->value_min, "value_max", g->value_max));
    }
    json_object_set_new(o, "grids", grids);
    json_object_set_new(o, "edits_recorded", json_string(s->history));
    json_object_set_new(o, "sdf_reach_mm", json_real(s->sdf_reach_mm));
    json_object_set_new(o, "seconds", json_real(s->seconds));
    return o;
}

static void grid_edit_print(const edit_args_t *a, const skin_grid_edit_summary_t *s)
{
    printf("edit: %s → %s (+ %s, %s) in %.2f s\n", a->input, s->vdb_path, s->nvdb_path, s->sidecar_path, s->seconds);
    for (int i = 0; i < s->edit_count; ++i) {
        const skin_grid_edit_report_t *r = &s->edits[i];
        printf("  %-12s grid %-12s %10llu of %llu voxels changed", r->edit, r->grid, (unsigned long long)r->changed,
               (unsigned long long)r->active_voxels);
        if (r->clamped)
            printf(", %llu clamped", (unsigned long long)r->clamped);
        if (r->created)
            printf(" (grid created), background %.6g\n", r->background_after);
        else
            printf(", background %.6g → %.6g%s\n", r->background_before, r->background_after,
                   r->background_clamped ? " (clamped)" : "");
    }
    printf("  skinvdb_edits: %s\n", s->history);
}

static int run_edit_grid(skin_cli_t *cli, const edit_args_t *a)
{
    skin_grid_edit_params_t p = {a->has_thickness, a->thickness_mm, a->has_tan, a->tan,
                                 a->has_flush,     a->flush,        a->has_oxygenation, a->oxygenation};
    skin_grid_edit_summary_t *s = calloc(1, sizeof *s);
    if (!s)
        return skin_cli_fail(cli, skin_error(&cli->ctx, SKIN_ERR_NOMEM, "edit: out of memory"));
    skin_result_t rc = skin_grid_edit_run(&cli->ctx, a->input, a->output, &p, s);
    int code;
    if (rc != SKIN_OK)
        code = skin_cli_fail(cli, rc);
    else if (cli->json)
        code = skin_json_emit(cli, grid_edit_json(a, s));
    else {
        grid_edit_print(a, s);
        code = 0;
    }
    free(s);
    return code;
}

/* ---------------------------------------------------------------- the command */

static int run_edit(skin_cli_t *cli, int argc, char **argv)
{
    edit_args_t a;
    skin_result_t rc = parse_args(cli, argc, argv, &a);
    int grid = rc == SKIN_OK && is_grid_input(a.input);
    if (rc == SKIN_OK)
        rc = check_mode(&cli->ctx, &a, grid);
    if (rc != SKIN_OK)
        return skin_cli_fail(cli, rc);
    if (grid)
        return run_edit_grid(cli, &a);
    double t0 = skin_seconds();
    edit_inputs_t in;
    memset(&in, 0, sizeof in);
    edit_report_t report = {json_array()};
    rc = load_inputs(cli, &a, &in);
    if (rc == SKIN_OK) {
        int count = (a.has_thickness || a.thickness_map) + a.has_tan + a.has_freckles + (a.vitiligo != NULL) +
                    a.has_flush + a.has_oxygenation + (a.tattoo != NULL);
        skin_progress_begin(cli->ctx.progress, "edit", (uint64_t)count);
        rc = apply_edits(cli, &a, &in, &report);
        skin_progress_end(cli->ctx.progress);
    }
    if (rc == SKIN_OK)
        rc = skin_image_set_string(&cli->ctx, &in.coef, "skinvdb_version", SKIN_VERSION);
    if (rc == SKIN_OK)
        rc = skin_image_write_exr(&cli->ctx, &in.coef, a.output, NULL);
    if (rc != SKIN_OK) {
        json_decref(report.edits);
        inputs_destroy(&in);
        return skin_cli_fail(cli, rc);
    }
    int code = 0;
    if (cli->json) {
        json_t *o = json_object();
        json_object_set_new(o, "input", json_string(a.input));
        json_object_set_new(o, "output", json_string(a.output));
        json_object_set_new(o, "width", json_integer(in.coef.width));
        json_object_set_new(o, "height", json_integer(in.coef.height));
        json_t *names = json_array();
        for (int c = 0; c < in.coef.channels; ++c)
            json_array_append_new(names, json_string(in.coef.channel_names[c]));
        json_object_set_new(o, "channels", names);
        json_object_set_new(o, "edits", report.edits);
        json_object_set_new(o, "seconds", json_real(skin_seconds() - t0));
        code = skin_json_emit(cli, o);
    } else {
        print_summary(&a, &in.coef, &report);
        json_decref(report.edits);
    }
    inputs_destroy(&in);
    return code;
}

const skin_command_t skin_cmd_edit = {
    "edit",
    "biological edits of a coefficient texture: tan, vitiligo, freckles, flush, oxygenation, thickness, tattoo",
    "usage: skinvdb edit coef.exr -o coef2.exr [edits] [--json]\n"
    "       skinvdb edit head.vdb -o head2.vdb [--tan F] [--flush F] [--oxygenation G]\n"
    "                                           [--thickness-mm T] [--json]\n"
    "\n"
    "Edits a coefficient texture (melanin, blend, hemoglobin; skinvdb lut invert) the way\n"
    "biology would. Edits combine, always in this order: thickness, tan, freckles, vitiligo,\n"
    "flush, oxygenation, tattoo. Each touches only its own channel; every other channel, and\n"
    "every texel outside a mask, keeps its exact value.\n"
    "\n"
    "  --tan F                    melanin × F (F >= 0), clamped at 1 (the count is reported)\n"
    "  --freckles N               N melanin spots at random UV positions (Gaussian, radius\n"
    "                             and strength log-normal around the medians); only raise melanin\n"
    "    --seed S                 PCG32 seed of the spots (default 1): same seed, same spots\n"
    "    --freckle-radius PX      median radius in texels (default 2 per 1024 texels of width)\n"
    "    --freckle-strength X     median relative melanin increase at a centre (default 1)\n"
    "    --freckles-mask M        where the skin is (weight scales the spots)\n"
    "  --vitiligo M               melanin → the floor under mask M (soft: the mask value is the\n"
    "                             blend weight); never raises melanin\n"
    "    --vitiligo-floor C       melanin left in depigmented skin (default 0.002)\n"
    "  --feather PX               blur every mask by a Gaussian of σ = PX texels (cut at 3σ;\n"
    "                             PX <= 100); texels beyond 3σ of a mask stay untouched\n"
    "  --flush F                  hemoglobin × F (flushing, rashes), clamped at 1\n"
    "    --flush-mask M           only under the mask (weight w: factor 1 + w (F - 1))\n"
    "  --oxygenation G            oxygenation channel γ → G (created at 0.75 when absent)\n"
    "    --oxygenation-mask M     only under the mask (γ ← (1 - w) γ + w G)\n"
    "  --thickness-mm T           epidermis thickness channel = T mm everywhere (aging), or\n"
    "  --thickness-map FILE       per texel, mm (channel 'thickness' or a one-channel image)\n"
    "  --tattoo INK               tattoo ink as a third absorber: INK is the design as printed\n"
    "                             (sRGB PNG or linear EXR; white = no ink; alpha = coverage).\n"
    "                             Adds channels ink_r, ink_g, ink_b = coverage · D · (−ln c), the\n"
    "                             ink's μa in mm⁻¹, and the attributes ink_depth_min_mm,\n"
    "                             ink_depth_max_mm: renderers add it to the dermis at those depths\n"
    "    --ink-depth-mm A,B       the ink band below the surface (default 0.3,0.9: papillary and\n"
    "                             upper reticular dermis)\n"
    "    --ink-density D          mm⁻¹ per optical density (default 1; a straight pass down and up\n"
    "                             through the band attenuates by about c^(2 D (B - A)))\n"
    "  -o, --output FILE.exr      the edited texture (float EXR; attributes kept, the edits\n"
    "                             recorded in 'skinvdb_edits')\n"
    "  --json                     summary on stdout: size, channels, per edit the texels changed\n"
    "                             and clamped\n"
    "\n"
    "Masks are grey images read as linear weights in [0, 1] (PNG grey 128 = 0.5); one of\n"
    "another size than the texture is resampled bilinearly in UV, with a note on stderr.\n"
    "Errors (exit 2, nothing written): missing files, missing channels, NaN or out-of-range\n"
    "values in the texture, a mask or a map, factors below 0, an empty ink band.\n"
    "\n"
    "Grids. Given a .vdb from `skinvdb voxelize`, edit changes its grids directly and writes\n"
    "the edited .vdb, .nvdb and .nvdb.json (all three or none). Each edit changes every\n"
    "active voxel of one grid and its background (what every point off the band reads), by\n"
    "the same arithmetic as on a texel; sdf, blend, ink and every other grid keep their bits:\n"
    "  --tan F                    melanin × F, clamped at 1\n"
    "  --flush F                  hemoglobin × F, clamped at 1\n"
    "  --oxygenation G            the oxygenation grid = G (created over the hemoglobin\n"
    "                             grid's voxels when absent; the renderer reads γ from it)\n"
    "  --thickness-mm T           a thickness grid = T mm (created over the sdf's voxels when\n"
    "                             absent): the epidermis ends at -sdf = T, so T + 2 voxels\n"
    "                             must lie within the sdf band (refused otherwise: voxelize\n"
    "                             again with --thickness-mm T) and be shallower than the\n"
    "                             hemoglobin band depth D\n"
    "The history goes to the 'skinvdb_edits' metadata (and the sidecar). Freckles, vitiligo,\n"
    "tattoos, masks and thickness maps need the texture's UV space: on a grid they are\n"
    "refused (exit 2); edit the coefficient texture and voxelize again. A .nvdb is not an\n"
    "input (it is rewritten from the .vdb). Where nothing clamps, tanning the grids equals\n"
    "tanning the texture before voxelize to float rounding; where F × melanin exceeds 1 the\n"
    "grid clamps interpolated values, the texture each texel. --json: per edit the grid,\n"
    "voxels changed and clamped, background before and after; every grid's figures.\n"
    "\n"
    "example: skinvdb edit coef.exr -o tanned.exr --tan 1.8 --freckles 400 --seed 7\n"
    "         skinvdb edit coef.exr -o inked.exr --tattoo rose.png --ink-depth-mm 0.3,0.9\n"
    "         skinvdb edit head.vdb -o head_tan.vdb --tan 2 --flush 1.5\n",
    run_edit,
};
