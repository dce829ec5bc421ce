/*
 * grid_edit.c — biological edits of voxel grids (see skin/grid_edit.h for the edits, the
 * order they combine in and what is refused).
 *
 * A run: check the parameters, read the .vdb whole into a grid set (vdb_adapter.h),
 * check the grids voxel mode needs, reserve the three temporaries (skin/atomic_file.h),
 * edit, record the history in the metadata, write .vdb (floats as half when the input
 * had them so), .nvdb and sidecar, and rename the three together (voxelize_outputs.h).
 * On any failure every temporary is removed and nothing is renamed.
 *
 * Values: a grid's active values are copied out in its voxel order, changed by the
 * per-value rules of skin/edit.h (skin_edit_value_*) and put back together with the
 * changed background; the adapter moves every inactive value equal to the old
 * background with it, so the grid reads the edited background everywhere off its band.
 *
 * Invariants: only the grid an edit names is written; every other grid keeps its bits
 * (the set holds them as read). Units: thickness and depths in mm, the sdf in scene units
 * (× unit_mm for mm).
 */
#define _POSIX_C_SOURCE 200809L
#include "skin/grid_edit.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "skin/atomic_file.h"
#include "skin/edit.h"
#include "skin/grid_file.h"
#include "skin/progress.h"
#include "voxelize/vdb_adapter.h"
#include "voxelize/voxelize_outputs.h"

/* Everything one run holds; freed by run_release. */
typedef struct grid_edit_run {
    const char *input;
    skin_grid_edit_params_t p;
    skin_grid_edit_summary_t *sum;
    skin_vdb_set_t *set;
    int as_half;          /* the input stored floats as half */
    double unit_mm;       /* the file's unit_mm, 1 when absent */
    char *history;        /* the skinvdb_edits value being built (owned) */
    skin_atomic_file_t out_vdb, out_nvdb, out_json;
    skin_atomic_file_t *outputs[3]; /* the three above, in commit order */
} grid_edit_run_t;

/* How a scaling edit changes one value. */
typedef enum grid_edit_scale {
    GRID_EDIT_TAN = 0,
    GRID_EDIT_FLUSH
} grid_edit_scale_t;

/* ---------------------------------------------------------------- checks */

static skin_result_t check_params(skin_context_t *ctx, const skin_grid_edit_params_t *p)
{
    if (!(p->thickness_set || p->tan_set || p->flush_set || p->oxygenation_set))
        return skin_error(ctx, SKIN_ERR_USAGE, "edit: no edit given (see 'skinvdb help edit')");
    skin_result_t rc = SKIN_OK;
    if (p->thickness_set)
        rc = skin_edit_check_thickness(ctx, "--thickness-mm", p->thickness_mm);
    if (rc == SKIN_OK && p->tan_set)
        rc = skin_edit_check_factor(ctx, "--tan", p->tan);
    if (rc == SKIN_OK && p->flush_set)
        rc = skin_edit_check_factor(ctx, "--flush", p->flush);
    if (rc == SKIN_OK && p->oxygenation_set)
        rc = skin_edit_check_oxygenation(ctx, "--oxygenation", p->oxygenation);
    return rc;
}

static int ends_with(const char *s, const char *tail)
{
    size_t n = strlen(s), m = strlen(tail);
    return n >= m && strcmp(s + n - m, tail) == 0;
}

/* The input is an OpenVDB file from voxelize: the grids voxel mode needs are there. */
static skin_result_t load_input(skin_context_t *ctx, grid_edit_run_t *run)
{
    const char *path = run->input;
    if (ends_with(path, ".nvdb") || skin_grid_file_sniff(path) == SKIN_GRID_FORMAT_NVDB)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: a .nvdb is rewritten from its .vdb: edit the .vdb that voxelize wrote beside it", path);
    if (!skin_file_readable(path))
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: no such file", path);
    /* voxelize's order of grids, so the .nvdb lists them as voxelize wrote them */
    static const char *const order[] = {"sdf",   "melanin", "blend",      "thickness",  "ink_r",
                                        "ink_g", "ink_b",   "hemoglobin", "oxygenation"};
    skin_result_t rc = skin_vdb_set_read(ctx, path, order, (int)(sizeof order / sizeof order[0]), &run->set,
                                         &run->as_half);
    static const char *const required[] = {"sdf", "melanin", "blend", "hemoglobin"};
    for (size_t i = 0; rc == SKIN_OK && i < sizeof required / sizeof required[0]; ++i)
        if (skin_vdb_set_find(run->set, required[i]) < 0)
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: no '%s' grid (skinvdb edits the grids voxelize writes)",
                            path, required[i]);
    if (rc != SKIN_OK)
        return rc;
    run->unit_mm = 1.0;
    double unit = 0.0;
    if (skin_vdb_set_meta_get_double(run->set, "unit_mm", &unit)) {
        if (!(unit > 0.0 && unit <= 1e6))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: metadata unit_mm %g is not in (0, 1e6]", path, unit);
        run->unit_mm = unit;
    }
    return SKIN_OK;
}

/* Active values of grid `index` (malloc'ed, *n of them). */
static skin_result_t grid_values(skin_context_t *ctx, const grid_edit_run_t *run, int index, float **values,
                                 uint64_t *n)
{
    skin_vdb_grid_stats_t st;
    skin_vdb_set_grid_stats(run->set, index, &st);
    *n = st.active_voxels;
    *values = malloc(sizeof **values * (size_t)(st.active_voxels > 0 ? st.active_voxels : 1));
    if (!*values)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: grid '%s': out of memory for %llu voxels", run->input, st.name,
                          (unsigned long long)st.active_voxels);
    skin_vdb_set_get_values(run->set, index, NULL, *values);
    return SKIN_OK;
}

/* Every value and the background finite and in [0, 1] (as the texture edits require). */
static skin_result_t check_fraction_grid(skin_context_t *ctx, const grid_edit_run_t *run, const char *name,
                                         const float *values, uint64_t n, float background)
{
    for (uint64_t i = 0; i <= n; ++i) {
        float v = i < n ? values[i] : background;
        if (!(v >= 0.0f && v <= 1.0f))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s' holds %g%s, outside [0, 1] or not finite",
                              run->input, name, isnan(v) ? NAN : (double)v, i < n ? "" : " as its background");
    }
    return SKIN_OK;
}

/* ---------------------------------------------------------------- the edits */

static skin_grid_edit_report_t *report_begin(grid_edit_run_t *run, const char *edit, const char *grid,
                                             double parameter)
{
    skin_grid_edit_report_t *r = &run->sum->edits[run->sum->edit_count++];
    memset(r, 0, sizeof *r);
    snprintf(r->edit, sizeof r->edit, "%s", edit);
    snprintf(r->grid, sizeof r->grid, "%s", grid);
    r->parameter = parameter;
    r->background_before = NAN;
    return r;
}

/* Append "; text" (or "text" first) to the history. */
static skin_result_t history_add(skin_context_t *ctx, grid_edit_run_t *run, const char *text)
{
    size_t old = run->history ? strlen(run->history) : 0, len = old + 2 + strlen(text) + 1;
    char *joined = malloc(len);
    if (!joined)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", SKIN_EDIT_ATTR_EDITS);
    snprintf(joined, len, "%s%s%s", run->history ? run->history : "", old ? "; " : "", text);
    free(run->history);
    run->history = joined;
    return SKIN_OK;
}

/* melanin or hemoglobin × factor, clamped at 1, voxels and background. */
static skin_result_t edit_scale(skin_context_t *ctx, grid_edit_run_t *run, const char *edit, const char *name,
                                grid_edit_scale_t how, double factor)
{
    int index = skin_vdb_set_find(run->set, name);
    skin_vdb_grid_stats_t st;
    skin_vdb_set_grid_stats(run->set, index, &st);
    float *values = NULL;
    uint64_t n = 0;
    skin_result_t rc = grid_values(ctx, run, index, &values, &n);
    if (rc == SKIN_OK)
        rc = check_fraction_grid(ctx, run, name, values, n, st.background);
    if (rc != SKIN_OK) {
        free(values);
        return rc;
    }
    skin_grid_edit_report_t *r = report_begin(run, edit, name, factor);
    r->active_voxels = n;
    for (uint64_t i = 0; i < n; ++i) {
        int clamped = 0;
        float next = how == GRID_EDIT_TAN ? skin_edit_value_tan(values[i], factor, &clamped)
                                          : skin_edit_value_flush(values[i], factor, 1.0, &clamped);
        r->clamped += (uint64_t)clamped;
        r->changed += next != values[i];
        values[i] = next;
    }
    float background = how == GRID_EDIT_TAN ? skin_edit_value_tan(st.background, factor, &r->background_clamped)
                                            : skin_edit_value_flush(st.background, factor, 1.0, &r->background_clamped);
    r->background_before = st.background;
    r->background_after = background;
    rc = skin_vdb_set_put_values(ctx, run->set, index, values, background);
    free(values);
    char text[64];
    snprintf(text, sizeof text, "%s %g", edit, factor);
    return rc == SKIN_OK ? history_add(ctx, run, text) : rc;
}

/* Grid `name` = value everywhere: overwritten when present, else created over `like`'s voxels. */
static skin_result_t edit_constant(skin_context_t *ctx, grid_edit_run_t *run, const char *edit, const char *name,
                                   const char *like, float value, double parameter)
{
    skin_grid_edit_report_t *r = report_begin(run, edit, name, parameter);
    r->background_after = value;
    int index = skin_vdb_set_find(run->set, name);
    if (index < 0) {
        skin_result_t rc = skin_vdb_set_add_constant(ctx, run->set, name, skin_vdb_set_find(run->set, like), value);
        if (rc != SKIN_OK)
            return rc;
        skin_vdb_grid_stats_t st;
        skin_vdb_set_grid_stats(run->set, skin_vdb_set_grid_count(run->set) - 1, &st);
        r->created = 1;
        r->active_voxels = r->changed = st.active_voxels;
        return SKIN_OK;
    }
    skin_vdb_grid_stats_t st;
    skin_vdb_set_grid_stats(run->set, index, &st);
    float *values = NULL;
    uint64_t n = 0;
    skin_result_t rc = grid_values(ctx, run, index, &values, &n);
    if (rc != SKIN_OK)
        return rc;
    r->active_voxels = n;
    r->background_before = st.background;
    for (uint64_t i = 0; i < n; ++i) {
        r->changed += values[i] != value;
        values[i] = value;
    }
    rc = skin_vdb_set_put_values(ctx, run->set, index, values, value);
    free(values);
    return rc;
}

/* Thickness T: only where the sdf band still covers the boundary at depth T. */
static skin_result_t edit_thickness(skin_context_t *ctx, grid_edit_run_t *run)
{
    double t = run->p.thickness_mm;
    skin_vdb_grid_stats_t sdf;
    skin_vdb_set_grid_stats(run->set, skin_vdb_set_find(run->set, "sdf"), &sdf);
    double voxel_mm = sdf.voxel_size * run->unit_mm;
    double need = t + SKIN_GRID_EDIT_STENCIL_VOXELS * voxel_mm;
    if (!(run->sum->sdf_reach_mm >= need))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE,
                          "--thickness-mm: %s's sdf band reaches %.4g mm below the surface; a boundary at %g mm needs "
                          "%.4g mm (T + %g voxels of %.4g mm), so voxelize again with --thickness-mm %g",
                          run->input, run->sum->sdf_reach_mm, t, need, SKIN_GRID_EDIT_STENCIL_VOXELS, voxel_mm, t);
    double depth = 0.0;
    if (skin_vdb_set_meta_get_double(run->set, "dermis_depth_mm", &depth) && !(t < depth))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE,
                          "--thickness-mm: %g mm is not shallower than %s's hemoglobin band depth (dermis_depth_mm "
                          "%g)",
                          t, run->input, depth);
    skin_result_t rc = edit_constant(ctx, run, "thickness", "thickness", "sdf", (float)t, t);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_double(ctx, run->set, "thickness_mm", t);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_string(ctx, run->set, "thickness_source",
                                      "constant (thickness grid, mm, written by skinvdb edit)");
    if (rc == SKIN_OK)
        skin_vdb_set_meta_remove(run->set, "thickness_map");
    char text[64];
    snprintf(text, sizeof text, "thickness-mm %g", t);
    return rc == SKIN_OK ? history_add(ctx, run, text) : rc;
}

static skin_result_t edit_oxygenation(skin_context_t *ctx, grid_edit_run_t *run)
{
    double g = run->p.oxygenation;
    float value = skin_edit_value_oxygenation(0.0f, g, 1.0);
    skin_result_t rc = edit_constant(ctx, run, "oxygenation", "oxygenation", "hemoglobin", value, g);
    char text[64];
    snprintf(text, sizeof text, "oxygenation %g", g);
    return rc == SKIN_OK ? history_add(ctx, run, text) : rc;
}

static skin_result_t apply_edits(skin_context_t *ctx, grid_edit_run_t *run)
{
    const skin_grid_edit_params_t *p = &run->p;
    skin_vdb_grid_stats_t sdf;
    skin_vdb_set_grid_stats(run->set, skin_vdb_set_find(run->set, "sdf"), &sdf);
    run->sum->sdf_reach_mm = -(double)sdf.value_min * run->unit_mm;
    char old[4096];
    if (skin_vdb_set_meta_get_string(run->set, SKIN_EDIT_ATTR_EDITS, old, sizeof old) && old[0]) {
        run->history = strdup(old);
        if (!run->history)
            return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", run->input);
    }
    skin_result_t rc = SKIN_OK;
    if (p->thickness_set)
        rc = edit_thickness(ctx, run);
    if (rc == SKIN_OK && p->tan_set)
        rc = edit_scale(ctx, run, "tan", "melanin", GRID_EDIT_TAN, p->tan);
    if (rc == SKIN_OK && p->flush_set)
        rc = edit_scale(ctx, run, "flush", "hemoglobin", GRID_EDIT_FLUSH, p->flush);
    if (rc == SKIN_OK && p->oxygenation_set)
        rc = edit_oxygenation(ctx, run);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_string(ctx, run->set, SKIN_EDIT_ATTR_EDITS, run->history);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_string(ctx, run->set, "skinvdb_version", SKIN_VERSION);
    snprintf(run->sum->history, sizeof run->sum->history, "%s", run->history ? run->history : "");
    return rc;
}

/* ---------------------------------------------------------------- the sidecar */

static void meta_to_json(const char *key, const double *number, const char *string, void *user)
{
    json_object_set_new((json_t *)user, key, number ? json_real(*number) : json_string(string));
}

/* The input's sidecar ("<base>.nvdb.json" beside "<base>.vdb") when it reads as a JSON
 * object, else the set's metadata; then the keys the edits changed. */
static json_t *sidecar_object(grid_edit_run_t *run)
{
    json_t *o = NULL;
    char nvdb[SKIN_VOXELIZE_PATH_MAX], sidecar[SKIN_VOXELIZE_PATH_MAX];
    skin_context_t quiet = {0};
    if (ends_with(run->input, ".vdb") &&
        skin_voxelize_output_paths(&quiet, run->input, nvdb, sidecar, sizeof sidecar) == SKIN_OK &&
        skin_file_readable(sidecar)) {
        o = json_load_file(sidecar, 0, NULL);
        if (o && !json_is_object(o)) {
            json_decref(o);
            o = NULL;
        }
    }
    run->sum->sidecar_from_input = o != NULL;
    if (!o) {
        o = json_object();
        json_object_set_new(o, "format", json_string(SKIN_VOXELIZE_SIDECAR_FORMAT));
        skin_vdb_set_meta_each(run->set, meta_to_json, o);
        skin_vdb_grid_stats_t sdf;
        skin_vdb_set_grid_stats(run->set, skin_vdb_set_find(run->set, "sdf"), &sdf);
        json_object_set_new(o, "sdf_background_outside", json_real(sdf.background));
    }
    json_object_set_new(o, "skinvdb_version", json_string(SKIN_VERSION));
    json_object_set_new(o, SKIN_EDIT_ATTR_EDITS, json_string(run->history ? run->history : ""));
    if (run->p.thickness_set) {
        json_object_set_new(o, "thickness_mm", json_real(run->p.thickness_mm));
        json_object_set_new(o, "thickness_min_mm", json_real(run->p.thickness_mm));
        json_object_set_new(o, "thickness_map", json_null());
        char source[256];
        if (skin_vdb_set_meta_get_string(run->set, "thickness_source", source, sizeof source))
            json_object_set_new(o, "thickness_source", json_string(source));
    }
    return o;
}

/* ---------------------------------------------------------------- the run */

static skin_result_t write_outputs(skin_context_t *ctx, grid_edit_run_t *run)
{
    skin_grid_edit_summary_t *s = run->sum;
    skin_progress_begin(ctx->progress, "edit: write vdb", 0);
    skin_result_t rc = skin_vdb_set_write_vdb(ctx, run->set, run->out_vdb.tmp_path, run->as_half);
    if (rc == SKIN_OK)
        skin_progress_end(ctx->progress);
    if (rc == SKIN_OK && skin_context_interrupted(ctx))
        rc = skin_error(ctx, SKIN_ERR_INTERRUPTED, "edit: interrupted");
    if (rc != SKIN_OK)
        return rc;
    skin_progress_begin(ctx->progress, "edit: write nvdb", 0);
    rc = skin_vdb_set_write_nvdb(ctx, run->set, run->out_nvdb.tmp_path);
    if (rc == SKIN_OK)
        skin_progress_end(ctx->progress);
    if (rc == SKIN_OK) {
        s->grid_count = skin_voxelize_grid_summaries(run->set, run->unit_mm, s->grids);
        rc = skin_voxelize_sidecar_write(ctx, sidecar_object(run), s->grids, s->grid_count, run->unit_mm,
                                         run->out_json.tmp_path);
    }
    if (rc == SKIN_OK && skin_context_interrupted(ctx))
        rc = skin_error(ctx, SKIN_ERR_INTERRUPTED, "edit: interrupted");
    if (rc == SKIN_OK)
        rc = skin_voxelize_commit_outputs(ctx, run->outputs);
    return rc;
}

static skin_result_t run_stages(skin_context_t *ctx, grid_edit_run_t *run, const char *output)
{
    skin_grid_edit_summary_t *s = run->sum;
    skin_result_t rc = check_params(ctx, &run->p);
    if (rc == SKIN_OK)
        rc = skin_voxelize_output_paths(ctx, output, s->nvdb_path, s->sidecar_path, sizeof s->nvdb_path);
    if (rc != SKIN_OK)
        return rc;
    snprintf(s->vdb_path, sizeof s->vdb_path, "%s", output);
    skin_progress_begin(ctx->progress, "edit: read vdb", 0);
    rc = load_input(ctx, run);
    if (rc == SKIN_OK) /* a failure stays one line */
        skin_progress_end(ctx->progress);
    if (rc == SKIN_OK)
        rc = skin_voxelize_begin_outputs(ctx, run->outputs, s->vdb_path, s->nvdb_path, s->sidecar_path);
    if (rc == SKIN_OK)
        rc = apply_edits(ctx, run);
    if (rc == SKIN_OK)
        rc = write_outputs(ctx, run);
    return rc;
}

skin_result_t skin_grid_edit_run(skin_context_t *ctx, const char *input, const char *output,
                                 const skin_grid_edit_params_t *params, skin_grid_edit_summary_t *summary)
{
    double t0 = skin_seconds();
    grid_edit_run_t run;
    memset(&run, 0, sizeof run);
    skin_grid_edit_summary_t local;
    run.sum = summary ? summary : &local;
    memset(run.sum, 0, sizeof *run.sum);
    run.input = input;
    run.p = *params;
    run.outputs[0] = &run.out_vdb;
    run.outputs[1] = &run.out_nvdb;
    run.outputs[2] = &run.out_json;
    skin_result_t rc = run_stages(ctx, &run, output);
    skin_voxelize_abort_outputs(run.outputs);
    skin_vdb_set_destroy(&run.set);
    free(run.history);
    run.sum->seconds = skin_seconds() - t0;
    return rc;
}
