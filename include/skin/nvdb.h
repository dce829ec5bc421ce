/*
 * nvdb.h — NanoVDB (.nvdb) files read and validated in C, and host-side voxel lookups
 * (implemented in voxelize/nvdb.c).
 *
 * A file is one or more segments: a 16-byte header (magic "NanoVDB0", version, grid
 * count, codec), one 176-byte metadata record plus name per grid, then the grid blobs.
 * skin_nvdb_read() checks each piece against what was actually read before using it and
 * copies every blob into 32-byte aligned memory; compressed files are refused.
 *
 * Units: voxel sizes and world boxes in the file's world units (scene units for skinvdb's
 * grids); index boxes in voxels, inclusive.
 *
 * Ownership: a skin_nvdb_file_t owns its grids and their data; skin_nvdb_destroy() frees
 * them, accepts NULL or a zeroed struct, and zeroes it. skin_nvdb_read() leaves it zeroed
 * on failure.
 */
#ifndef SKIN_NVDB_H
#define SKIN_NVDB_H

#include <stdint.h>

#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_NVDB_NAME_MAX 256 /* bytes of a grid name, with the NUL */
#define SKIN_NVDB_MAX_GRIDS 64 /* grids per file */
#define SKIN_NVDB_TYPE_FLOAT 1u /* PNANOVDB_GRID_TYPE_FLOAT */

typedef struct skin_nvdb_grid {
    char name[SKIN_NVDB_NAME_MAX];
    uint32_t *data;          /* owned: the grid blob, 32-byte aligned */
    uint64_t size;           /* bytes of the blob */
    uint32_t grid_type;      /* PNANOVDB_GRID_TYPE_* */
    uint32_t grid_class;     /* PNANOVDB_GRID_CLASS_* */
    double voxel_size[3];    /* world units */
    double world_min[3], world_max[3];
    int32_t index_min[3], index_max[3]; /* active voxels, inclusive */
    uint64_t active_voxels;
    uint32_t leaf_count, lower_count, upper_count, root_tiles;
    float background;        /* float grids only */
    float value_min, value_max; /* float grids: over active voxels */
} skin_nvdb_grid_t;

typedef struct skin_nvdb_file {
    uint64_t file_bytes;
    uint32_t version;        /* of the first segment: major << 21 | minor << 10 | patch */
    int grid_count;
    skin_nvdb_grid_t *grids; /* owned */
} skin_nvdb_file_t;

/* Read and validate the .nvdb at `path`. Errors: NOT_FOUND, BAD_INPUT ("<path>: <what>"), IO, NOMEM. */
skin_result_t skin_nvdb_read(skin_context_t *ctx, const char *path, skin_nvdb_file_t *file);

void skin_nvdb_destroy(skin_nvdb_file_t *file);

/* The first grid named `name`, or NULL. */
const skin_nvdb_grid_t *skin_nvdb_find(const skin_nvdb_file_t *file, const char *name);

/* A float grid's value at index (i, j, k); *active (if not NULL) tells whether the voxel is active. */
float skin_nvdb_value(const skin_nvdb_grid_t *grid, int32_t i, int32_t j, int32_t k, int *active);

/* World point → continuous index coordinates (the grid's double-precision inverse map). */
void skin_nvdb_world_to_index(const skin_nvdb_grid_t *grid, double x, double y, double z, double ijk[3]);

/* A float grid sampled trilinearly at a world point. */
float skin_nvdb_sample(const skin_nvdb_grid_t *grid, double x, double y, double z);

SKIN_EXTERN_C_END

#endif
