/*
 * vdb_adapter.h — OpenVDB and NanoVDB behind a C interface, for voxelize/ only.
 *
 * Two objects. A band (skin_vdb_band_t) is the narrow band of a mesh at one voxel size:
 * OpenVDB's exact signed distance (tools::meshToVolume, world units, negative inside)
 * over the active voxels, and the index of the closest mesh triangle at each of them
 * (meshToVolume's closest-polygon Int32Grid; the adapter hands it over in mesh triangle
 * order because the mesh is passed triangle by triangle). The band fixes an order of its
 * active voxels (leaf by leaf, voxel by voxel); every per-voxel array exchanged with C
 * (coordinates, triangles, values) uses that order. A set (skin_vdb_set_t) collects the
 * grids to write: the sdf of a band, and float grids that carry one C-computed value per
 * active voxel of a band and a background everywhere else; it writes them as one .vdb
 * (with metadata) and one .nvdb (NanoVDB 32.4, uncompressed, what PNanoVDB maps).
 *
 * Index space: voxel (i, j, k) has its centre at world (i, j, k) × voxel_size (OpenVDB's
 * linear transform, no offset); the same holds in the .nvdb.
 *
 * Repair (band built with repair = 1, for meshes that are not closed): a level-set round
 * trip. The unsigned distance to the mesh is meshed at iso-distance r (volumeToMesh):
 * near a surface with holes narrower than about 2r this envelope is closed and has an
 * outer sheet (the surface pushed out by r) and inner sheets; the outer sheets, converted
 * back to a signed distance and shifted by -r, are a closed stand-in for the surface
 * (holes capped, features narrower than r rounded). Closest triangles still come from
 * the original mesh (its unsigned band), so textures are sampled on the real surface.
 *
 * Errors: each entry point catches every C++ exception and maps it to a result code and
 * one message through skin_error (std::bad_alloc → SKIN_ERR_NOMEM). Interrupts: long
 * operations poll ctx->interrupted and return SKIN_ERR_INTERRUPTED. Progress: building a
 * band adds OpenVDB's percentages (up to 100 units) to ctx->progress.
 *
 * Ownership: _create/_build/_read hand out an object the caller frees with _destroy(&p), which
 * accepts NULL and nulls the handle. A set shares (does not copy) the sdf grid of a band,
 * so a band may be destroyed after it was added.
 */
#ifndef SKIN_VDB_ADAPTER_H
#define SKIN_VDB_ADAPTER_H

#include <stddef.h>
#include <stdint.h>

#include "skin/context.h"
#include "skin/grid_file.h"
#include "skin/mesh.h"

SKIN_EXTERN_C_BEGIN

typedef struct skin_vdb_band skin_vdb_band_t;
typedef struct skin_vdb_set skin_vdb_set_t;

typedef struct skin_vdb_band_params {
    const skin_mesh_t *mesh;  /* the surface, scene units */
    double voxel_size;        /* scene units per voxel */
    double exterior_voxels;   /* band width outside the surface, voxels */
    double interior_voxels;   /* band width inside the surface, voxels */
    int repair;               /* 1: close the surface by the level-set round trip above */
    double repair_voxels;     /* r of the round trip, voxels (repair only) */
} skin_vdb_band_params_t;

typedef struct skin_vdb_repair_report {
    uint32_t envelope_sheets;   /* connected sheets of the iso-r envelope */
    uint32_t outer_sheets;      /* those kept as the outside (not inside another's box) */
    uint64_t envelope_polygons; /* polygons of the kept sheets */
    uint64_t unmatched_voxels;  /* band voxels with no closest triangle (texture mean used) */
} skin_vdb_repair_report_t;

/*
 * Build the narrow band of params->mesh. `name` labels messages (the mesh file).
 * `repair` may be NULL when params->repair is 0. Errors: SKIN_ERR_BAD_INPUT (repair
 * found no closed envelope: holes too wide for r), SKIN_ERR_NOMEM, SKIN_ERR_INTERRUPTED,
 * SKIN_ERR_RUNTIME (OpenVDB failed).
 */
skin_result_t skin_vdb_band_build(skin_context_t *ctx, const char *name, const skin_vdb_band_params_t *params,
                                  skin_vdb_band_t **band, skin_vdb_repair_report_t *repair);

/* Active voxels of the band. */
uint64_t skin_vdb_band_voxel_count(const skin_vdb_band_t *band);

/* Bytes the band's grids hold in memory (OpenVDB memUsage). */
uint64_t skin_vdb_band_memory(const skin_vdb_band_t *band);

/*
 * Fill ijk[3 * n] with the index coordinates and triangle[n] with the closest mesh
 * triangle of every active voxel (n = voxel count), in band order; triangle -1 where the
 * band has none (only after a repair). Either array may be NULL.
 */
void skin_vdb_band_voxels(const skin_vdb_band_t *band, int32_t *ijk, int32_t *triangle);

void skin_vdb_band_destroy(skin_vdb_band_t **band);

/* Per-grid figures of a set (after skin_vdb_set_write_nvdb for nvdb_bytes). */
typedef struct skin_vdb_grid_stats {
    char name[64];
    double voxel_size;       /* scene units */
    uint64_t active_voxels;
    uint64_t vdb_bytes;      /* OpenVDB in-memory size */
    uint64_t nvdb_bytes;     /* NanoVDB grid size (0 before the .nvdb is written) */
    float background;        /* the value outside the band (a level set: the exterior one) */
    float value_min, value_max; /* over active voxels */
} skin_vdb_grid_stats_t;

skin_result_t skin_vdb_set_create(skin_context_t *ctx, skin_vdb_set_t **set);

/* Add the band's signed distance as level-set grid `name` (shared with the band). */
skin_result_t skin_vdb_set_add_sdf(skin_context_t *ctx, skin_vdb_set_t *set, const char *name,
                                   const skin_vdb_band_t *band);

/* Add float grid `name`: values[i] at the band's i-th active voxel, `background` elsewhere. */
skin_result_t skin_vdb_set_add_values(skin_context_t *ctx, skin_vdb_set_t *set, const char *name,
                                      const skin_vdb_band_t *band, const float *values, float background);

/*
 * skin_vdb_set_add_values for a field that is mostly its background (tattoo ink): voxels
 * whose value equals `background` are left inactive and leaves with no active voxel are
 * dropped, so the grid's size follows the non-background area. Every lookup reads what
 * skin_vdb_set_add_values' grid reads (inactive voxels keep the background value).
 */
skin_result_t skin_vdb_set_add_sparse_values(skin_context_t *ctx, skin_vdb_set_t *set, const char *name,
                                             const skin_vdb_band_t *band, const float *values, float background);

/* Metadata written on every grid and on the file (a later value for a key replaces it). */
skin_result_t skin_vdb_set_meta_string(skin_context_t *ctx, skin_vdb_set_t *set, const char *key, const char *value);
skin_result_t skin_vdb_set_meta_double(skin_context_t *ctx, skin_vdb_set_t *set, const char *key, double value);

int skin_vdb_set_grid_count(const skin_vdb_set_t *set);
void skin_vdb_set_grid_stats(const skin_vdb_set_t *set, int index, skin_vdb_grid_stats_t *stats);

/*
 * Write every grid of the set to `path` exactly (the caller's temporary): OpenVDB's
 * format, floats stored as half when `as_half` is non-zero. Errors: SKIN_ERR_IO, SKIN_ERR_NOMEM.
 */
skin_result_t skin_vdb_set_write_vdb(skin_context_t *ctx, const skin_vdb_set_t *set, const char *path, int as_half);

/* Convert every grid to NanoVDB (float32) and write them, in set order, to `path`. */
skin_result_t skin_vdb_set_write_nvdb(skin_context_t *ctx, skin_vdb_set_t *set, const char *path);

void skin_vdb_set_destroy(skin_vdb_set_t **set);

/* ---------------------------------------------------------------- reading a set back */
/*
 * A set can also come from a .vdb file, to edit its values in C (skin/grid_edit.h) and
 * write it again. A read grid's voxel order is its own leaf order, then voxel order in
 * each leaf (active tiles are voxelized on reading); values exchanged with C use it.
 */

/*
 * Read every grid of the OpenVDB file at `path` into a new set: the file's metadata
 * becomes the set's, *as_half (may be NULL) tells whether the file stored its floats as
 * half. Grids named in order[0..order_count) come first, in that order, the others after
 * by name (OpenVDB hands grids back sorted by name, not in file order). Every grid must
 * be a float grid with a name. Errors: SKIN_ERR_NOT_FOUND, SKIN_ERR_BAD_INPUT ("<path>:
 * <what>": not an OpenVDB file, a truncated one, a grid of another type), SKIN_ERR_NOMEM.
 */
skin_result_t skin_vdb_set_read(skin_context_t *ctx, const char *path, const char *const *order, int order_count,
                                skin_vdb_set_t **set, int *as_half);

/* Index of the first grid called `name`, or -1. */
int skin_vdb_set_find(const skin_vdb_set_t *set, const char *name);

/* Copy out grid `index`'s active values (values[n], n its active voxel count) and, when
 * ijk is not NULL, their index coordinates (ijk[3 n]), in the grid's voxel order. */
void skin_vdb_set_get_values(const skin_vdb_set_t *set, int index, int32_t *ijk, float *values);

/*
 * Replace grid `index`'s active values (same order and count as skin_vdb_set_get_values)
 * and its background: every inactive value equal to the old background (tiles, voxels
 * in leaves) follows it, so every lookup outside the active voxels reads `background`.
 */
skin_result_t skin_vdb_set_put_values(skin_context_t *ctx, skin_vdb_set_t *set, int index, const float *values,
                                      float background);

/* Add float grid `name` with the active topology and transform of grid `like`, every
 * value (active voxels and background) `value`. */
skin_result_t skin_vdb_set_add_constant(skin_context_t *ctx, skin_vdb_set_t *set, const char *name, int like,
                                        float value);

/* A metadata value of the set: non-zero when `key` holds a number (*value) / a string
 * (copied into buf, truncated to size). */
int skin_vdb_set_meta_get_double(const skin_vdb_set_t *set, const char *key, double *value);
int skin_vdb_set_meta_get_string(const skin_vdb_set_t *set, const char *key, char *buf, size_t size);

/* Remove `key` from the set's metadata and from every grid's (absent: nothing happens). */
void skin_vdb_set_meta_remove(skin_vdb_set_t *set, const char *key);

/* Every metadata key of the set whose value is a number or a string, in key order:
 * calls visit(key, number (NULL for a string), string (NULL for a number), user). */
typedef void (*skin_vdb_meta_visit_fn)(const char *key, const double *number, const char *string, void *user);
void skin_vdb_set_meta_each(const skin_vdb_set_t *set, skin_vdb_meta_visit_fn visit, void *user);

/*
 * Describe the OpenVDB file at `path` into `desc` (overwritten; zeroed on failure):
 * every grid read whole for active counts, value ranges and bounding boxes.
 * Errors: SKIN_ERR_NOT_FOUND, SKIN_ERR_BAD_INPUT (not an OpenVDB file), SKIN_ERR_NOMEM.
 */
skin_result_t skin_vdb_describe(skin_context_t *ctx, const char *path, skin_grid_file_t *desc);

SKIN_EXTERN_C_END

#endif
