/*
 * grid_file.h — what a sparse-grid file holds, for `skinvdb info` (SPEC §8).
 *
 * skin_grid_file_describe() recognises a file by its first bytes, not its name:
 * OpenVDB (.vdb, read through OpenVDB itself) or NanoVDB (.nvdb, read and validated in
 * C by skin/nvdb.h before anything in it is trusted). It fills one description per grid
 * (name, value type, class, voxel size, active voxels, bounding boxes, value range,
 * background, memory) and the file's metadata: the OpenVDB file metadata of a .vdb, or
 * for a .nvdb (NanoVDB 32.x has no free metadata) the sidecar "<file>.json" that
 * `skinvdb voxelize` writes next to it, flattened to key/value text.
 *
 * Units: voxel sizes and world boxes in the file's world units (scene units for files
 * from skinvdb); index boxes in voxels, inclusive.
 *
 * Ownership: a skin_grid_file_t owns its arrays; skin_grid_file_destroy() frees them,
 * accepts NULL or a zeroed struct, and zeroes it. Describe leaves it zeroed on failure.
 */
#ifndef SKIN_GRID_FILE_H
#define SKIN_GRID_FILE_H

#include <stdint.h>

#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_GRID_NAME_MAX 256   /* bytes of a grid name, with the NUL */
#define SKIN_GRID_META_KEY_MAX 64
#define SKIN_GRID_META_VALUE_MAX 1024

typedef enum skin_grid_format {
    SKIN_GRID_FORMAT_UNKNOWN = 0,
    SKIN_GRID_FORMAT_VDB,   /* OpenVDB */
    SKIN_GRID_FORMAT_NVDB,  /* NanoVDB */
    SKIN_GRID_FORMAT_EXR    /* OpenEXR: not a grid file, recognised so `info` can dispatch */
} skin_grid_format_t;

typedef struct skin_grid_meta {
    char key[SKIN_GRID_META_KEY_MAX];
    char type[16];                      /* "string", "double", "int", "vec3i", ... */
    char value[SKIN_GRID_META_VALUE_MAX]; /* as text (numbers with 10 significant digits) */
} skin_grid_meta_t;

typedef struct skin_grid_desc {
    char name[SKIN_GRID_NAME_MAX];
    char value_type[32];       /* "float", "int32", "vec3s", ... */
    char grid_class[32];       /* "level set", "fog volume", "unknown", ... */
    double voxel_size[3];      /* world units */
    uint64_t active_voxels;
    int has_bbox;              /* 0 for an empty grid */
    int32_t index_min[3], index_max[3]; /* active voxels, inclusive */
    double world_min[3], world_max[3];
    int has_range;             /* value range known (scalar grids with active voxels) */
    double value_min, value_max; /* over active voxels */
    int has_background;
    double background;
    uint64_t memory_bytes;     /* in-memory size of the grid */
    int meta_count;
    skin_grid_meta_t *meta;    /* owned: the grid's own metadata (.vdb) */
} skin_grid_desc_t;

typedef struct skin_grid_file {
    skin_grid_format_t format;
    char version[32];          /* file format version as the file states it */
    uint64_t file_bytes;
    int grid_count;
    skin_grid_desc_t *grids;   /* owned */
    int meta_count;
    skin_grid_meta_t *meta;    /* owned: file metadata, or the .nvdb sidecar's keys */
    char sidecar[4096];        /* .nvdb: the sidecar read, "" when there is none */
} skin_grid_file_t;

/* The format of the file at `path` from its magic number; UNKNOWN when unreadable or other. */
skin_grid_format_t skin_grid_file_sniff(const char *path);

/*
 * Describe the .vdb or .nvdb at `path`. Errors: SKIN_ERR_NOT_FOUND ("<path>: no such
 * file"), SKIN_ERR_BAD_INPUT (not a grid file, or a corrupt one: "<path>: <what>"),
 * SKIN_ERR_NOMEM.
 */
skin_result_t skin_grid_file_describe(skin_context_t *ctx, const char *path, skin_grid_file_t *desc);

/*
 * Add the keys of the sidecar JSON at `sidecar` (what describe reads beside a .nvdb) to
 * desc->meta, flattened ("grids.sdf.voxel_mm"), and name it in desc->sidecar. Errors:
 * SKIN_ERR_BAD_INPUT ("<sidecar>:<line>: <what>": unreadable, not JSON, not an object),
 * SKIN_ERR_NOMEM. desc is then released by skin_grid_file_destroy as usual.
 */
skin_result_t skin_grid_file_read_sidecar(skin_context_t *ctx, const char *sidecar, skin_grid_file_t *desc);

void skin_grid_file_destroy(skin_grid_file_t *desc);

/* Add a key/value to a metadata array (grows it). Errors: SKIN_ERR_NOMEM. */
skin_result_t skin_grid_meta_append(skin_context_t *ctx, skin_grid_meta_t **meta, int *count, const char *key,
                                    const char *type, const char *value);

SKIN_EXTERN_C_END

#endif
