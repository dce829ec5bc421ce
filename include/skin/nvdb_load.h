/*
 * nvdb_load.h — the renderer's validating loader of NanoVDB (.nvdb) files: the float
 * grids voxel mode renders (SPEC §5.3; NanoVDB 32.x as shipped with OpenVDB 10.0.1).
 *
 * A file is one or more segments; a segment is a 16-byte header ("NanoVDB0" magic,
 * version, grid count, codec), one 176-byte metadata record plus a NUL-terminated name
 * per grid, then the grid blobs back to back at unaligned offsets. Each blob is copied
 * into 32-byte aligned memory, which is what PNanoVDB.h reads (a large one in huge pages).
 *
 * PNanoVDB does no validation and the kernel reads these grids without bounds checks, so
 * a file is accepted only if: every segment header has the magic, major version 32, at
 * least one grid and codec NONE (ZIP and BLOSC files are refused with a message saying
 * so); every record fits the file, has a printable name, names a float grid and declares
 * an on-disk size equal to its in-memory size that fits in what is left of the file; the
 * segments end exactly at the end of the file; and every blob is a float grid whose own
 * header agrees (magic, version, size, type), whose head checksum (CRC-32 of grid, tree
 * and root, where the file carries one) matches, whose index-to-world map is finite and
 * invertible, and whose tree is a tree: every child offset the read accessor can follow
 * (root tile → upper → lower → leaf) lands on a node of the right level inside the blob
 * (the tree's per-level node arrays), each node reached once, and every stored value
 * (voxels, tiles, background) is finite.
 *
 * Errors are one line naming the file: "<path>: <what>" (for a grid: "<path>: grid
 * 'melanin': <what>"), recorded through skin_error() with SKIN_ERR_BAD_INPUT (or
 * NOT_FOUND, IO, NOMEM).
 *
 * (skin/nvdb.h is voxelize's describing reader for `skinvdb info`, which takes any grid
 * type; this one is the strict path to the kernel.)
 *
 * Ownership: skin_nvdb_load() / skin_nvdb_parse() create a skin_nvdb_grids_t that owns
 * its grids' aligned copies and is read-only afterwards; skin_nvdb_grids_destroy(&g)
 * frees it (NULL is fine) and nulls the handle. Anything made from its grids (a
 * skin_voxel_volume_t) must not outlive it.
 */
#ifndef SKIN_NVDB_LOAD_H
#define SKIN_NVDB_LOAD_H

#include <stddef.h>
#include <stdint.h>

#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_NVDB_GRID_NAME_MAX 256 /* bytes of a grid name, the NUL included */

/* One validated float grid. */
typedef struct skin_nvdb_float_grid {
    char name[SKIN_NVDB_GRID_NAME_MAX]; /* from the file's metadata record */
    const uint32_t *data;               /* the grid blob, 32-byte aligned (owned by the set) */
    uint64_t size;                      /* bytes of the blob */
    uint32_t grid_class;                /* PNANOVDB_GRID_CLASS_* (level set, fog volume, ...) */
    double voxel_size[3];               /* world units (scene units for skinvdb's grids) */
    int32_t index_min[3];               /* bounding box of the active voxels, index space, */
    int32_t index_max[3];               /* inclusive; min > max on an axis: none active */
    float background;                   /* value outside every node */
    float value_min, value_max;         /* over every stored value: voxels, tiles, background */
    uint64_t active_voxels;             /* as the tree records it */
} skin_nvdb_float_grid_t;

/* The grids of one file. */
typedef struct skin_nvdb_grids {
    int count;
    skin_nvdb_float_grid_t *grid; /* count of them, in file order */
} skin_nvdb_grids_t;

/* Read and validate a .nvdb file. */
skin_result_t skin_nvdb_load(skin_context_t *ctx, const char *path, skin_nvdb_grids_t **out);

/* Validate the bytes of a .nvdb file already in memory; `name` is what messages call it. */
skin_result_t skin_nvdb_parse(skin_context_t *ctx, const char *name, const void *bytes, size_t size,
                              skin_nvdb_grids_t **out);

/* Free a set and its grids (NULL is fine); *grids becomes NULL. */
void skin_nvdb_grids_destroy(skin_nvdb_grids_t **grids);

/* The first grid called `name`, or NULL. */
const skin_nvdb_float_grid_t *skin_nvdb_grids_find(const skin_nvdb_grids_t *grids, const char *name);

SKIN_EXTERN_C_END

#endif
