/*
 * grid_edit.h — biological edits applied to voxel grids directly (`skinvdb edit head.vdb`;
 * SPEC §7 `edit`, issue 7 item 4): the edits of skin/edit.h that need no UV space, on
 * the grids `skinvdb voxelize` writes (skin/voxelize.h).
 *
 * The .vdb is the source of truth: skin_grid_edit_run() reads it whole (OpenVDB, through
 * voxelize/vdb_adapter.h), changes the values of one grid per edit, and writes a new
 * .vdb, .nvdb (what the renderer maps) and .nvdb.json sidecar, all three atomically. An
 * edit changes every active voxel of its grid AND the grid's background (every point
 * outside the band, below it included, reads the background), by the per-value rules of
 * skin/edit.h (skin_edit_value_*), so a voxel changes exactly as a texel would:
 *
 *   thickness T    a `thickness` grid (mm) = T everywhere: created over the sdf's active
 *                  voxels when absent (as voxelize writes one for a texture with a
 *                  thickness channel), else overwritten. Voxel mode puts the epidermis/
 *                  dermis boundary at -sdf = thickness, and the sdf is exact only over its
 *                  band, so T is accepted only where the band still covers it: T plus
 *                  two voxels (a trilinear stencil at depth T reaches √3 voxels deeper)
 *                  must not exceed the band's reach (the deepest active sdf value), and T
 *                  must stay below the hemoglobin band depth D (dermis_depth_mm)
 *   tan F          melanin ← min(1, melanin · F)
 *   flush F        hemoglobin ← min(1, hemoglobin · F)
 *   oxygenation G  an `oxygenation` grid = G everywhere: created over the hemoglobin
 *                  grid's active voxels when absent (the voxel medium reads a per-voxel γ
 *                  from it, params.oxygenation only where it is absent), else overwritten
 *
 * in this order (edit.h's order without the UV edits). Every other grid (sdf, blend, ink,
 * the grids the edits do not name) and every other metadata key keeps its exact bits.
 * Tanning a grid and tanning the texture before voxelize agree to float rounding where
 * nothing clamps (interpolation and the product commute); where melanin · F exceeds 1 the
 * grid clamps the interpolated value, the texture each texel before interpolation.
 *
 * Metadata: `skinvdb_edits` (skin/edit.h's SKIN_EDIT_ATTR_EDITS) gains "; tan 2" etc.
 * (the texture edits' wording), `skinvdb_version` is this build's; a thickness edit sets
 * `thickness_mm` = T, `thickness_source` and drops `thickness_map`. The sidecar is the
 * input's sidecar ("<base>.nvdb.json" beside "<base>.vdb") with those keys and its `grids`
 * figures updated, or, when the input has none, the .vdb's metadata as JSON.
 *
 * Not on grids (they need the texture's UV space; refused by the CLI): masks, vitiligo,
 * freckles, tattoo ink, a thickness map. A .nvdb input is refused: it is rewritten from
 * the .vdb. Units: thickness in mm, voxel sizes in mm via the file's `unit_mm` (1 when
 * absent).
 *
 * Errors (one message naming the file or option; nothing written): SKIN_ERR_USAGE (no
 * edit, output not ending in .vdb), SKIN_ERR_BAD_VALUE (a parameter out of range, a
 * thickness the band does not cover), SKIN_ERR_NOT_FOUND, SKIN_ERR_BAD_INPUT (not an
 * OpenVDB file, a truncated one, a .nvdb, a grid missing or not float, an edited grid
 * with values outside [0, 1] or not finite), SKIN_ERR_IO, SKIN_ERR_NOMEM,
 * SKIN_ERR_INTERRUPTED.
 *
 * Ownership: parameters and summary are plain structs; paths are the caller's.
 */
#ifndef SKIN_GRID_EDIT_H
#define SKIN_GRID_EDIT_H

#include <stdint.h>

#include "skin/context.h"
#include "skin/voxelize.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_GRID_EDIT_MAX 4              /* thickness, tan, flush, oxygenation */
#define SKIN_GRID_EDIT_STENCIL_VOXELS 2.0 /* band reach needed below a thickness, voxels */

typedef struct skin_grid_edit_params {
    int thickness_set;
    double thickness_mm; /* T, [SKIN_EDIT_THICKNESS_MIN_MM, SKIN_EDIT_THICKNESS_MAX_MM] */
    int tan_set;
    double tan;          /* F, [0, SKIN_EDIT_FACTOR_MAX] */
    int flush_set;
    double flush;        /* F, [0, SKIN_EDIT_FACTOR_MAX] */
    int oxygenation_set;
    double oxygenation;  /* γ, [0, 1] */
} skin_grid_edit_params_t;

/* What one edit did to its grid. */
typedef struct skin_grid_edit_report {
    char edit[16];              /* "thickness", "tan", "flush", "oxygenation" */
    char grid[64];              /* the grid written */
    double parameter;           /* T (mm), F or γ */
    int created;                /* 1: the grid was absent and has been added */
    uint64_t active_voxels;
    uint64_t changed;           /* active voxels whose value changed (all of a created grid) */
    uint64_t clamped;           /* active voxels clamped at 1 */
    double background_before;   /* NaN for a created grid */
    double background_after;
    int background_clamped;     /* 1: the background was clamped at 1 */
} skin_grid_edit_report_t;

typedef struct skin_grid_edit_summary {
    char vdb_path[SKIN_VOXELIZE_PATH_MAX];
    char nvdb_path[SKIN_VOXELIZE_PATH_MAX];
    char sidecar_path[SKIN_VOXELIZE_PATH_MAX];
    int edit_count;
    skin_grid_edit_report_t edits[SKIN_GRID_EDIT_MAX]; /* in the order applied */
    char history[2048];          /* the skinvdb_edits value written (truncated here if longer) */
    int sidecar_from_input;      /* 1: the input's sidecar was carried over, 0: built from metadata */
    double sdf_reach_mm;         /* depth the sdf band covers (-its deepest active value), mm */
    int grid_count;
    skin_voxelize_grid_summary_t grids[SKIN_VOXELIZE_MAX_GRIDS]; /* every grid written */
    double seconds;
} skin_grid_edit_summary_t;

/* Apply the edits of `params` to the grids of `input` (.vdb) and write `output` (.vdb)
 * plus its .nvdb and sidecar. `summary` may be NULL. */
skin_result_t skin_grid_edit_run(skin_context_t *ctx, const char *input, const char *output,
                                 const skin_grid_edit_params_t *params, skin_grid_edit_summary_t *summary);

SKIN_EXTERN_C_END

#endif
