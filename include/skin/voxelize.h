/*
 * voxelize.h — skin mesh + coefficient texture → sparse grids (SPEC §5.3 "voxel" mode).
 *
 * skin_voxelize_run() reads a closed skin mesh with UVs and a coefficient texture (EXR
 * with channels melanin, blend, hemoglobin; optionally oxygenation and thickness) and
 * writes three files: "<base>.vdb" (OpenVDB, opens in Blender/Houdini), "<base>.nvdb"
 * (NanoVDB 32.x, uncompressed, what the C renderer maps through PNanoVDB) and
 * "<base>.nvdb.json" (the sidecar: NanoVDB has no free metadata). The grids, all float,
 * in scene units (a grid's voxel size in scene units is voxel_mm / unit_mm):
 *
 *   sdf          signed distance to the outer surface, negative inside; exact (OpenVDB
 *                meshToVolume) over a narrow band of SKIN_VOXELIZE_SHELL_EXTERIOR voxels
 *                outside and t_max / voxel + SKIN_VOXELIZE_SHELL_INTERIOR voxels inside.
 *                Background: +exterior width outside, -interior width inside, so any
 *                point below the band reads sdf < -t: dermis (a point is epidermis where
 *                sdf > -t(x)).
 *   melanin,     over the sdf's active voxels (the shell band, outside voxels included so
 *   blend        trilinear lookups stay continuous): the texture at the voxel's closest
 *                surface point (closest triangle from meshToVolume's index grid, the
 *                closest point on it, its barycentric per-corner UV, a bilinear texel
 *                lookup with wrap in u and v; OBJ convention, v = 0 is the image's bottom
 *                row). Background: the texture mean.
 *   thickness    (with a thickness map) the same over the shell, in mm.
 *   hemoglobin   over its own band, voxel size dermis_voxel_mm (default 2 × voxel_mm),
 *                SKIN_VOXELIZE_DERMIS_EXTERIOR voxels outside to D / dermis voxel +
 *                SKIN_VOXELIZE_DERMIS_INTERIOR voxels inside; same sampling. Background
 *                (what every point below the band reads): the texture mean.
 *   oxygenation  (when the texture has the channel) over the hemoglobin band, background
 *                the texture mean: oxygenation only enters the dermis (SPEC Eq. 6).
 *   ink_r,       (when the texture has the tattoo ink channels, skin/edit.h's contract)
 *   ink_g,       the ink's μa in mm⁻¹ per rendered channel over the sdf's active voxels,
 *   ink_b        sampled like melanin; background 0 (no ink); active only where the ink
 *                is non-zero (leaves without ink dropped: they read 0). The texture's attributes
 *                ink_depth_min_mm / ink_depth_max_mm (the band [a, b] below the surface)
 *                go into the metadata and the sidecar. The renderer finds a point's depth
 *                from the sdf, so with ink the sdf band is widened to reach b: its interior
 *                width is max(t_max, b) / voxel + SKIN_VOXELIZE_SHELL_INTERIOR voxels, and
 *                every point below it (sdf background < -b) lies deeper than the ink.
 *                Without ink channels nothing changes (same grids, same bytes).
 *
 * The default voxel size is the texel footprint on the mesh, sqrt(surface area in mm² /
 * texel count). Before anything large is allocated the run estimates its peak memory
 * (band voxels from surface area × band width / voxel³, times SKIN_VOXELIZE_BYTES_PER_VOXEL)
 * and refuses a voxel size that would need more than max_memory_gb.
 *
 * Errors (one message naming the file or option; nothing written): SKIN_ERR_BAD_VALUE
 * (an option out of range, the memory estimate over the limit), SKIN_ERR_USAGE (output not
 * ending in .vdb), SKIN_ERR_NOT_FOUND, SKIN_ERR_BAD_INPUT (mesh not closed without
 * repair, no UVs, missing channels, values outside [0, 1] or not finite — with the count
 * and the first bad texel; only some of the three ink channels, negative ink, ink without
 * its depth attributes or with a band outside 0 <= a < b <= 2 mm), SKIN_ERR_INTERRUPTED,
 * SKIN_ERR_IO, SKIN_ERR_NOMEM. All three
 * outputs are written to temporaries and renamed only when all three are complete; a
 * failure leaves none of them (and removes any of the three already renamed).
 *
 * Ownership: options point at caller strings; the summary is a plain struct.
 */
#ifndef SKIN_VOXELIZE_H
#define SKIN_VOXELIZE_H

#include <stddef.h>
#include <stdint.h>

#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

/* Band widths in voxels (SPEC §5.3: "a couple of voxels on each side"). */
#define SKIN_VOXELIZE_SHELL_EXTERIOR 3.0
#define SKIN_VOXELIZE_SHELL_INTERIOR 3.0  /* beyond the epidermis thickness */
#define SKIN_VOXELIZE_DERMIS_EXTERIOR 2.0
#define SKIN_VOXELIZE_DERMIS_INTERIOR 2.0 /* beyond the dermis band depth D */
/* The default voxel size's geometric bound (voxelize.c, curvature_cap): the trilinear
 * epidermis may be off by this share of t at the mesh's median radius of curvature. */
#define SKIN_VOXELIZE_THICKNESS_ERROR 0.05
#define SKIN_VOXELIZE_CURVATURE_QUANTILE 0.5
/* Repair: radius of the level-set round trip, in shell voxels (closes holes up to ~2r). */
#define SKIN_VOXELIZE_REPAIR_VOXELS 2.0
/* Peak bytes per band voxel, for the memory estimate: the bundled head at its default 0.57 mm
 * peaks at 574 MB for 7.3 M band voxels (78 bytes each: grids, closest-triangle index,
 * per-voxel arrays, one NanoVDB copy at a time); 120 leaves margin for curvature and repair. */
#define SKIN_VOXELIZE_BYTES_PER_VOXEL 120.0
/* Peak bytes per shell band voxel added by the three ink grids (grids, sample arrays). */
#define SKIN_VOXELIZE_INK_BYTES_PER_VOXEL 40.0
/* Accepted ink μa, mm⁻¹ (skin_bio_ink_mua gives at most ~700 per tattoo); the ink band's
 * bottom may reach skin/edit.h's SKIN_EDIT_INK_DEPTH_LIMIT_MM. */
#define SKIN_VOXELIZE_INK_MUA_MAX 1.0e5
/* Accepted epidermis thickness, mm (SPEC §3: typical 0.027-0.25). */
#define SKIN_VOXELIZE_THICKNESS_MIN_MM 0.001
#define SKIN_VOXELIZE_THICKNESS_MAX_MM 2.0

#define SKIN_VOXELIZE_MAX_GRIDS 12
#define SKIN_VOXELIZE_PATH_MAX 4096

typedef struct skin_voxelize_options {
    const char *mesh_path;          /* OBJ, PLY or OFF: closed (or repair), with UVs */
    const char *coefficients_path;  /* EXR: melanin, blend, hemoglobin [, oxygenation, thickness,
                                       ink_r, ink_g, ink_b]; with coefficients_image: the name
                                       messages and metadata use */
    const struct skin_image *coefficients_image; /* NULL, or the texture already in memory (e.g.
                                       an albedo inverted through a LUT); not owned, copied */
    const char *thickness_map_path; /* NULL, or an image whose "thickness" channel (or only
                                       channel) is t in mm; overrides thickness_mm */
    const char *output_path;        /* "<base>.vdb"; <base>.nvdb and <base>.nvdb.json beside it */
    double thickness_mm;            /* constant t when there is no map (0.1); when the texture has a
                                       thickness channel and thickness_mm_set is 0, that channel is used */
    int thickness_mm_set;           /* 1: thickness_mm was given explicitly (beats a texture channel) */
    double voxel_mm;                /* shell voxel size, mm; 0: the texel footprint */
    double dermis_depth_mm;         /* D, the hemoglobin band depth (2) */
    double dermis_voxel_mm;         /* hemoglobin voxel size, mm; 0: 2 × voxel_mm */
    double unit_mm;                 /* millimetres per scene unit (1) */
    double max_memory_gb;           /* refuse a run whose estimate exceeds this (8) */
    int half;                       /* 1: .vdb stores floats as half (the .nvdb stays float32) */
    int repair;                     /* 1: close a mesh that is not closed (level-set round trip) */
} skin_voxelize_options_t;

typedef enum skin_voxelize_stage {
    SKIN_VOXELIZE_STAGE_LOAD = 0,      /* mesh, textures, checks */
    SKIN_VOXELIZE_STAGE_SHELL,         /* sdf band: meshToVolume */
    SKIN_VOXELIZE_STAGE_SAMPLE_SHELL,  /* melanin, blend, thickness */
    SKIN_VOXELIZE_STAGE_DERMIS,        /* hemoglobin band: meshToVolume */
    SKIN_VOXELIZE_STAGE_SAMPLE_DERMIS, /* hemoglobin, oxygenation */
    SKIN_VOXELIZE_STAGE_WRITE_VDB,
    SKIN_VOXELIZE_STAGE_WRITE_NVDB,    /* conversion to NanoVDB and the write, sidecar */
    SKIN_VOXELIZE_STAGE_COUNT
} skin_voxelize_stage_t;

typedef struct skin_voxelize_grid_summary {
    char name[64];
    double voxel_mm;
    uint64_t active_voxels;
    uint64_t vdb_bytes;      /* OpenVDB in memory */
    uint64_t nvdb_bytes;     /* NanoVDB grid (= its bytes in the .nvdb) */
    double background;       /* value outside the band (sdf: the exterior value) */
    double value_min, value_max; /* over active voxels */
} skin_voxelize_grid_summary_t;

typedef struct skin_voxelize_summary {
    char vdb_path[SKIN_VOXELIZE_PATH_MAX];
    char nvdb_path[SKIN_VOXELIZE_PATH_MAX];
    char sidecar_path[SKIN_VOXELIZE_PATH_MAX];
    uint32_t triangles;
    double surface_area_mm2;
    uint64_t texels;               /* width × height of the coefficient texture */
    double voxel_mm;               /* shell voxel size used */
    int voxel_from_texels;         /* 1: voxel_mm is the texel-footprint default; 2: that capped by curvature */
    double curvature_radius_mm;    /* the mesh's median radius of curvature (default voxel size only) */
    double dermis_voxel_mm;
    double unit_mm;
    double thickness_min_mm, thickness_max_mm; /* over the map, or both the constant */
    double dermis_depth_mm;
    int has_ink;                   /* 1: the texture had ink channels; ink_r/g/b grids written */
    double ink_depth_min_mm, ink_depth_max_mm; /* the ink band [a, b] (0, 0 without ink) */
    double ink_mua_max[3];         /* largest ink μa per channel over the texture, mm⁻¹ */
    double shell_band_voxels[2];   /* exterior, interior band widths (shell voxels) */
    double dermis_band_voxels[2];  /* exterior, interior (dermis voxels) */
    double sdf_background[2];      /* scene units: outside (+), inside (-) */
    double estimate_bytes;         /* the memory estimate checked against max_memory_gb */
    int repaired;                  /* 1: the mesh was closed by the round trip */
    uint64_t repair_unmatched;     /* shell voxels without a closest triangle (texture mean) */
    int grid_count;
    skin_voxelize_grid_summary_t grids[SKIN_VOXELIZE_MAX_GRIDS];
    uint64_t vdb_file_bytes, nvdb_file_bytes;
    double stage_seconds[SKIN_VOXELIZE_STAGE_COUNT];
    double seconds;                /* the whole run */
} skin_voxelize_summary_t;

/* Defaults: t = 0.1 mm, D = 2 mm, unit_mm = 1, 8 GB, voxel sizes from the texels. */
skin_voxelize_options_t skin_voxelize_options_default(void);

/* Voxelize (see above). `summary` may be NULL. */
skin_result_t skin_voxelize_run(skin_context_t *ctx, const skin_voxelize_options_t *options,
                                skin_voxelize_summary_t *summary);

/* "load", "shell", "sample_shell", "dermis", "sample_dermis", "write_vdb", "write_nvdb". */
const char *skin_voxelize_stage_name(skin_voxelize_stage_t stage);

/*
 * The .nvdb and sidecar paths of a .vdb output ("a/head.vdb" → "a/head.nvdb",
 * "a/head.nvdb.json"). SKIN_ERR_USAGE when `vdb_path` does not end in ".vdb" or is too long.
 */
skin_result_t skin_voxelize_output_paths(skin_context_t *ctx, const char *vdb_path, char *nvdb_path,
                                         char *sidecar_path, size_t size);

/* The peak-memory estimate in bytes for a band of `band_voxels` width (in voxels of
 * `voxel_mm`) over `area_mm2` of surface: area × band / voxel² × SKIN_VOXELIZE_BYTES_PER_VOXEL. */
double skin_voxelize_estimate_band_bytes(double area_mm2, double voxel_mm, double band_voxels);

SKIN_EXTERN_C_END

#endif
