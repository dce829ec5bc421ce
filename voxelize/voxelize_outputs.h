/*
 * voxelize_outputs.h — what voxelize (voxelize.c) and the grid edits (grid_edit.c) share
 * to write a grid set's three files: the per-grid figures, the .nvdb sidecar and the
 * all-or-nothing rename of the three temporaries. For voxelize/ only.
 *
 * Units: voxel sizes in mm (unit_mm millimetres per scene unit) and in scene units.
 */
#ifndef SKIN_VOXELIZE_OUTPUTS_H
#define SKIN_VOXELIZE_OUTPUTS_H

#include <jansson.h>

#include "skin/atomic_file.h"
#include "skin/voxelize.h"
#include "voxelize/vdb_adapter.h"

#define SKIN_VOXELIZE_SIDECAR_FORMAT "skinvdb nvdb sidecar" /* the sidecar's "format" */

/* Figures of the set's grids (at most SKIN_VOXELIZE_MAX_GRIDS) into grids[]; returns how many. */
int skin_voxelize_grid_summaries(const skin_vdb_set_t *set, double unit_mm, skin_voxelize_grid_summary_t *grids);

/* Add the "grids" object (voxel_mm, voxel_size, active_voxels, background per grid) to the
 * sidecar object `o`, write it to `path` and release `o`. Errors: SKIN_ERR_IO. */
skin_result_t skin_voxelize_sidecar_write(skin_context_t *ctx, json_t *o, const skin_voxelize_grid_summary_t *grids,
                                          int count, double unit_mm, const char *path);

/* Reserve the three temporaries (.vdb, .nvdb, sidecar) next to their final paths. */
skin_result_t skin_voxelize_begin_outputs(skin_context_t *ctx, skin_atomic_file_t *const files[3], const char *vdb,
                                          const char *nvdb, const char *sidecar);

/* Remove whatever temporaries are left (after a commit: none). */
void skin_voxelize_abort_outputs(skin_atomic_file_t *const files[3]);

/* Rename the three temporaries (.vdb, .nvdb, sidecar) in order; when one fails, remove the
 * files already renamed, so a failure leaves none of them. */
skin_result_t skin_voxelize_commit_outputs(skin_context_t *ctx, skin_atomic_file_t *const files[3]);

#endif
