/*
 * voxel_volume.h — builds the kernel's voxel volume (skin/voxel.h) from validated NanoVDB
 * grids (skin/nvdb_load.h): finds the grids by name, checks their value ranges, scales the
 * biophysical constants to scene units and computes the coarse majorant grid (SPEC §5.3,
 * §6).
 *
 * Grids by name: `sdf`, `melanin`, `blend`, `hemoglobin` are required; `thickness` (mm)
 * and `oxygenation` are optional (else params.thickness_mm and params.oxygenation hold
 * everywhere). Fractions must lie in [0, 1] (1e-4 slack for rounding), thickness above 0.
 *
 * Tattoo ink: `ink_r`, `ink_g`, `ink_b` (μa, mm⁻¹, >= 0) are optional, all three or none.
 * With them the volume needs the ink's depth band [a, b] (mm below the outer surface):
 * params.ink_depth_min_mm / ink_depth_max_mm when both are set (not NaN), else the keys of
 * the same names in the file's sidecar "<name>.json" that `skinvdb voxelize` writes (NanoVDB
 * has no free metadata; the scene needs nothing). The sdf must reach below b: its most
 * negative value (the interior width of its band) must lie deeper than b, else a point below
 * the band would read a depth inside [a, b] (voxelize widens the band when it writes ink).
 *
 * Majorant grid: blocks of block_size³ sdf voxels over a box around the active voxels of
 * every grid; for each block and field the exact range over the voxels a trilinear
 * stencil from inside the block (padded by 1/16 voxel) can touch, read leaf by leaf from
 * the tree, then σt bounds as voxel.h describes. Cost: one pass over those voxels.
 *
 * Units: coefficients per scene unit = mm⁻¹ × unit_mm (how many millimetres one scene unit
 * is); the thickness field in mm becomes scene units through 1 / unit_mm.
 *
 * Ownership: the volume owns its majorant blocks and points into the grids' blobs, so the
 * skin_nvdb_grids_t must outlive it (and any medium made from it). Read-only once created;
 * skin_voxel_volume_destroy(&v) accepts NULL and nulls the handle. Errors name the file:
 * "<file>: no 'sdf' grid", "<file>: grid 'melanin' holds values up to 1.5, outside [0, 1]",
 * "<file>: ink grids but no ink depth band: cannot read <file>.json".
 */
#ifndef SKIN_VOXEL_VOLUME_H
#define SKIN_VOXEL_VOLUME_H

#include "skin/bio.h"
#include "skin/context.h"
#include "skin/nvdb_load.h"
#include "skin/voxel.h"

SKIN_EXTERN_C_BEGIN

typedef struct skin_voxel_params {
    double unit_mm;                      /* millimetres per scene unit, > 0 */
    double thickness_mm;                 /* epidermis thickness without a thickness grid, > 0 */
    double oxygenation;                  /* γ without an oxygenation grid, [0, 1] */
    double g;                            /* Henyey-Greenstein anisotropy, (-1, 1) */
    int block_size;                      /* sdf voxels per majorant block edge, 1..64 */
    const skin_bio_channels_t *channels; /* mm⁻¹ constants; NULL: skin_bio_channels_init(g) */
    double ink_depth_min_mm;             /* the ink band [a, b], mm, 0 <= a < b; NaN (both): */
    double ink_depth_max_mm;             /* from the sidecar, when the grids hold ink */
} skin_voxel_params_t;

/* unit_mm 1, thickness 0.1 mm, oxygenation 0.75, g 0, blocks of 8³, the paper's constants,
 * the ink band from the sidecar. */
skin_voxel_params_t skin_voxel_params_default(void);

/* Build a volume from `grids` (read from the file `name`, which messages cite). */
skin_result_t skin_voxel_volume_create(skin_context_t *ctx, const char *name, const skin_nvdb_grids_t *grids,
                                       const skin_voxel_params_t *params, skin_voxel_volume_t **out);

/* The ink band [*min_mm, *max_mm] from the sidecar "<name>.json" (what create reads when
 * params leave it NaN; create then checks 0 <= a < b <= 100 mm and the sdf's reach). */
skin_result_t skin_voxel_ink_band_read(skin_context_t *ctx, const char *name, double *min_mm, double *max_mm);

/* Free a volume (NULL is fine); *volume becomes NULL. */
void skin_voxel_volume_destroy(skin_voxel_volume_t **volume);

SKIN_EXTERN_C_END

#endif
