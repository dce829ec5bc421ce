/*
 * voxelize.c — mesh + coefficient texture → sdf, melanin, blend, hemoglobin grids
 * (SPEC §5.3; see voxelize.h for the grids, their bands and backgrounds).
 *
 * The host side of voxelize: option and input checks, sizes (texel-footprint voxel size,
 * band widths, the memory estimate made before anything large is allocated), texture
 * sampling at closest surface points, and the order of the stages; OpenVDB work goes
 * through voxelize/vdb_adapter.h.
 *
 * Sampling: the band hands over each active voxel's index coordinate (its centre is
 * ijk × voxel size, scene units) and the closest triangle. The closest point on that
 * triangle (Ericson §5.1.5, skin_mesh_closest_point) gives barycentrics, the triangle's
 * per-corner UVs give (u, v), and the texture is read through skin/texture.h, the lookup
 * the uv medium makes (bilinear between texel centres, v = 0 the bottom row, wrapping).
 *
 * Tattoo ink (skin/edit.h's channel contract): ink_r, ink_g, ink_b are sampled over the
 * shell band like melanin, at the shell's (finer) voxels because tattoo lines are sharp,
 * background 0; only inked voxels stay active and leaves without ink are dropped (they
 * read 0 either way), so the grids' size follows the tattoo's area, not the skin's. The renderer decides whether a point lies in the ink's depth band [a, b]
 * from the sdf (depth = -sdf), and the sdf band is exact only over its width; so with ink
 * the band's interior width is taken from max(t_max, b) instead of t_max (plus the same
 * SKIN_VOXELIZE_SHELL_INTERIOR voxels, which covers the trilinear stencil at depth b), and
 * below it the sdf background reads deeper than b: no ink. (A separate coarse distance
 * grid would be cheaper for deep bands, but b <= 2 mm is at most a few voxels more.)
 *
 * Units: the mesh and the grids are in scene units; thicknesses, depths and voxel sizes
 * of the options in mm; unit_mm converts (scene = mm / unit_mm). Ink μa stays in mm⁻¹.
 *
 * Atomic output: three temporaries (skin/atomic_file.h) are reserved before the heavy
 * work, filled, and renamed together at the end; on any failure every temporary is
 * removed, and a rename failing part-way removes the files already renamed.
 */
#define _POSIX_C_SOURCE 200809L
#include "skin/voxelize.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "skin/atomic_file.h"
#include "skin/edit.h"
#include "skin/image.h"
#include "skin/mesh.h"
#include "skin/progress.h"
#include "skin/texture.h"
#include "voxelize/vdb_adapter.h"
#include "voxelize/voxelize_outputs.h"

#define VOXELIZE_BLOCK 16384 /* voxels per sampling task (one progress step) */

/* One texture channel read through the mesh UVs. */
typedef struct texture_channel {
    const skin_image_t *image;
    int channel;       /* index into the image's channels */
    double mean;       /* over all texels */
    double background; /* the grid's value outside its band, and at voxels without a triangle */
} texture_channel_t;

#define VOXELIZE_INK_CHANNELS 3

/* Everything one run holds; freed by run_release. */
typedef struct voxelize_run {
    skin_voxelize_options_t opt;
    skin_voxelize_summary_t *sum;
    skin_mesh_t mesh;
    skin_image_t coefficients;
    skin_image_t thickness_map;
    texture_channel_t melanin, blend, hemoglobin, oxygenation, thickness;
    texture_channel_t ink[VOXELIZE_INK_CHANNELS]; /* ink_r, ink_g, ink_b (has_ink) */
    int has_oxygenation, has_thickness_grid, has_ink;
    double voxel_scene, dermis_voxel_scene; /* voxel sizes in scene units */
    skin_vdb_band_t *shell, *dermis;
    skin_vdb_set_t *set;
    skin_atomic_file_t out_vdb, out_nvdb, out_json;
} voxelize_run_t;

skin_voxelize_options_t skin_voxelize_options_default(void)
{
    skin_voxelize_options_t o;
    memset(&o, 0, sizeof o);
    o.thickness_mm = 0.1;
    o.dermis_depth_mm = 2.0;
    o.unit_mm = 1.0;
    o.max_memory_gb = 8.0;
    return o;
}

const char *skin_voxelize_stage_name(skin_voxelize_stage_t stage)
{
    static const char *const names[SKIN_VOXELIZE_STAGE_COUNT] = {
        "load", "shell", "sample_shell", "dermis", "sample_dermis", "write_vdb", "write_nvdb"};
    return (unsigned)stage < SKIN_VOXELIZE_STAGE_COUNT ? names[stage] : "?";
}

skin_result_t skin_voxelize_output_paths(skin_context_t *ctx, const char *vdb_path, char *nvdb_path,
                                         char *sidecar_path, size_t size)
{
    size_t n = vdb_path ? strlen(vdb_path) : 0;
    const char *base = vdb_path ? strrchr(vdb_path, '/') : NULL;
    base = base ? base + 1 : vdb_path;
    if (n < 4 || strcmp(vdb_path + n - 4, ".vdb") != 0 || strlen(base) <= 4)
        return skin_error(ctx, SKIN_ERR_USAGE, "%s: the output must be a file name ending in .vdb",
                          vdb_path ? vdb_path : "-o");
    if (n + 6 >= size)
        return skin_error(ctx, SKIN_ERR_USAGE, "%s: path too long", vdb_path);
    snprintf(nvdb_path, size, "%.*s.nvdb", (int)(n - 4), vdb_path);
    snprintf(sidecar_path, size, "%.*s.nvdb.json", (int)(n - 4), vdb_path);
    return SKIN_OK;
}

double skin_voxelize_estimate_band_bytes(double area_mm2, double voxel_mm, double band_voxels)
{
    return area_mm2 * band_voxels / (voxel_mm * voxel_mm) * SKIN_VOXELIZE_BYTES_PER_VOXEL;
}

/* ---------------------------------------------------------------- textures */

/* The texture lookup the uv medium makes (texture.h), on one channel of the image. */
static float texture_bilinear(const texture_channel_t *t, float u, float v)
{
    const skin_image_t *img = t->image;
    skin_texel_bilinear_t b = skin_texel_bilinear_at(img->width, img->height, u, v);
    return skin_texel_bilinear(img->pixels, img->channels, &b, t->channel);
}

static double channel_mean(const skin_image_t *img, int channel)
{
    double sum = 0.0;
    size_t n = (size_t)img->width * (size_t)img->height;
    for (size_t i = 0; i < n; ++i)
        sum += img->pixels[i * (size_t)img->channels + (size_t)channel];
    return sum / (double)n;
}

static void channel_bind(texture_channel_t *t, const skin_image_t *img, int channel)
{
    t->image = img;
    t->channel = channel;
    t->mean = channel_mean(img, channel);
    t->background = t->mean;
}

/* Every value of `channel` in [lo, hi] and finite; else one message with the count and the first. */
static skin_result_t channel_check_range(skin_context_t *ctx, const char *path, const skin_image_t *img,
                                         int channel, double lo, double hi, const char *unit)
{
    size_t bad = 0, first = 0;
    size_t n = (size_t)img->width * (size_t)img->height;
    for (size_t i = 0; i < n; ++i) {
        float v = img->pixels[i * (size_t)img->channels + (size_t)channel];
        if (!(v >= lo && v <= hi)) {
            if (bad == 0)
                first = i;
            bad++;
        }
    }
    if (bad == 0)
        return SKIN_OK;
    float v = img->pixels[first * (size_t)img->channels + (size_t)channel];
    return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                      "%s: %zu of %zu texels of '%s' are outside [%g, %g]%s or not finite; the first is texel "
                      "(x %zu, y %zu) = %g",
                      path, bad, n, img->channel_names[channel], lo, hi, unit, first % (size_t)img->width,
                      first / (size_t)img->width, (double)v);
}

/* ---------------------------------------------------------------- load and check */

static skin_result_t check_options(skin_context_t *ctx, const skin_voxelize_options_t *o)
{
    if (!o->mesh_path || !o->mesh_path[0])
        return skin_error(ctx, SKIN_ERR_USAGE, "--mesh: required (the skin mesh, OBJ/PLY/OFF)");
    if (!o->coefficients_path || !o->coefficients_path[0])
        return skin_error(ctx, SKIN_ERR_USAGE, "--coefficients: required (the coefficient texture, EXR)");
    if (!(o->unit_mm > 0.0 && o->unit_mm <= 1e6))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--unit-mm: %g is not in (0, 1e6]", o->unit_mm);
    if (!(o->thickness_mm >= SKIN_VOXELIZE_THICKNESS_MIN_MM && o->thickness_mm <= SKIN_VOXELIZE_THICKNESS_MAX_MM))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--thickness-mm: %g is not in [%g, %g] mm", o->thickness_mm,
                          SKIN_VOXELIZE_THICKNESS_MIN_MM, SKIN_VOXELIZE_THICKNESS_MAX_MM);
    if (!(o->voxel_mm == 0.0 || (o->voxel_mm > 0.0 && o->voxel_mm <= 1000.0)))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--voxel-mm: %g is not in (0, 1000] mm", o->voxel_mm);
    if (!(o->dermis_voxel_mm == 0.0 || (o->dermis_voxel_mm > 0.0 && o->dermis_voxel_mm <= 1000.0)))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--dermis-voxel-mm: %g is not in (0, 1000] mm", o->dermis_voxel_mm);
    if (!(o->dermis_depth_mm > 0.0 && o->dermis_depth_mm <= 100.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--dermis-depth-mm: %g is not in (0, 100] mm", o->dermis_depth_mm);
    if (!(o->max_memory_gb > 0.0 && o->max_memory_gb <= 1e6))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--max-memory-gb: %g is not a positive size", o->max_memory_gb);
    return SKIN_OK;
}

static skin_result_t load_mesh(skin_context_t *ctx, voxelize_run_t *run)
{
    const char *path = run->opt.mesh_path;
    skin_result_t rc = skin_mesh_load(ctx, path, SKIN_MESH_DEFAULT, &run->mesh, NULL);
    if (rc != SKIN_OK)
        return rc;
    const skin_mesh_t *m = &run->mesh;
    int closed = m->boundary_edges == 0 && m->nonmanifold_edges == 0;
    if (!closed && !run->opt.repair)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: not closed: %u boundary edges, %u non-manifold edges (use --repair to close it by a "
                          "level-set round trip)",
                          path, m->boundary_edges, m->nonmanifold_edges);
    if (!closed) {
        run->sum->repaired = 1;
    } else if (run->opt.repair) {
        skin_note(ctx, "%s: closed; --repair has nothing to do", path);
    }
    double area = 0.0;
    for (uint32_t t = 0; t < m->triangle_count; ++t) {
        const uint32_t *c = m->triangles + 3u * t;
        skin_vec3_t e1 = skin_vec3_sub(m->positions[c[1]], m->positions[c[0]]);
        skin_vec3_t e2 = skin_vec3_sub(m->positions[c[2]], m->positions[c[0]]);
        area += 0.5 * (double)skin_vec3_length(skin_vec3_cross(e1, e2));
    }
    run->sum->triangles = m->triangle_count;
    run->sum->surface_area_mm2 = area * run->opt.unit_mm * run->opt.unit_mm;
    return SKIN_OK;
}

static skin_result_t load_coefficients(skin_context_t *ctx, voxelize_run_t *run)
{
    const char *path = run->opt.coefficients_path;
    skin_image_t *img = &run->coefficients;
    skin_result_t rc;
    const skin_image_t *given = run->opt.coefficients_image;
    if (given) {
        const char *names[SKIN_IMAGE_MAX_CHANNELS];
        for (int c = 0; c < given->channels && c < SKIN_IMAGE_MAX_CHANNELS; ++c)
            names[c] = given->channel_names[c];
        rc = skin_image_create(ctx, img, given->width, given->height, given->channels, names);
        if (rc == SKIN_OK)
            memcpy(img->pixels, given->pixels,
                   (size_t)given->width * (size_t)given->height * (size_t)given->channels * sizeof *img->pixels);
    } else {
        rc = skin_image_read(ctx, path, SKIN_IMAGE_READ_LINEAR, img);
    }
    if (rc == SKIN_OK)
        rc = skin_image_require_coefficients(ctx, img, path);
    if (rc != SKIN_OK)
        return rc;
    const char *unit_names[] = {SKIN_IMAGE_CHANNEL_MELANIN, SKIN_IMAGE_CHANNEL_BLEND, SKIN_IMAGE_CHANNEL_HEMOGLOBIN,
                                SKIN_IMAGE_CHANNEL_OXYGENATION};
    for (int i = 0; i < 4 && rc == SKIN_OK; ++i) {
        int c = skin_image_find_channel(img, unit_names[i]);
        if (c >= 0)
            rc = channel_check_range(ctx, path, img, c, 0.0, 1.0, "");
    }
    if (rc != SKIN_OK)
        return rc;
    channel_bind(&run->melanin, img, skin_image_find_channel(img, SKIN_IMAGE_CHANNEL_MELANIN));
    channel_bind(&run->blend, img, skin_image_find_channel(img, SKIN_IMAGE_CHANNEL_BLEND));
    channel_bind(&run->hemoglobin, img, skin_image_find_channel(img, SKIN_IMAGE_CHANNEL_HEMOGLOBIN));
    int oxy = skin_image_find_channel(img, SKIN_IMAGE_CHANNEL_OXYGENATION);
    if (oxy >= 0) {
        channel_bind(&run->oxygenation, img, oxy);
        run->has_oxygenation = 1;
    }
    run->sum->texels = (uint64_t)img->width * (uint64_t)img->height;
    return SKIN_OK;
}

/* Tattoo ink: all three channels or none, μa finite and >= 0, and the depth band attributes. */
static skin_result_t load_ink(skin_context_t *ctx, voxelize_run_t *run)
{
    const char *path = run->opt.coefficients_path;
    const skin_image_t *img = &run->coefficients;
    static const char *const names[VOXELIZE_INK_CHANNELS] = {SKIN_EDIT_CHANNEL_INK_R, SKIN_EDIT_CHANNEL_INK_G,
                                                             SKIN_EDIT_CHANNEL_INK_B};
    int found[VOXELIZE_INK_CHANNELS], count = 0;
    for (int k = 0; k < VOXELIZE_INK_CHANNELS; ++k) {
        found[k] = skin_image_find_channel(img, names[k]);
        count += found[k] >= 0;
    }
    if (count == 0)
        return SKIN_OK;
    for (int k = 0; k < VOXELIZE_INK_CHANNELS; ++k) {
        if (found[k] < 0)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                              "%s: has tattoo ink channels but not '%s' (ink needs ink_r, ink_g, ink_b)", path, names[k]);
    }
    skin_voxelize_summary_t *s = run->sum;
    double a = 0.0, b = 0.0;
    if (!skin_image_get_double(img, SKIN_EDIT_ATTR_INK_DEPTH_MIN, &a) ||
        !skin_image_get_double(img, SKIN_EDIT_ATTR_INK_DEPTH_MAX, &b))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: has ink channels but no %s / %s attributes (the ink's depth band)", path, SKIN_EDIT_ATTR_INK_DEPTH_MIN, SKIN_EDIT_ATTR_INK_DEPTH_MAX);
    if (!(a >= 0.0 && a < b && b <= SKIN_EDIT_INK_DEPTH_LIMIT_MM))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: ink depth band %g..%g mm is not 0 <= a < b <= %g mm", path, a,
                          b, SKIN_EDIT_INK_DEPTH_LIMIT_MM);
    for (int k = 0; k < VOXELIZE_INK_CHANNELS; ++k) {
        skin_result_t rc = channel_check_range(ctx, path, img, found[k], 0.0, SKIN_VOXELIZE_INK_MUA_MAX, " mm⁻¹");
        if (rc != SKIN_OK)
            return rc;
        channel_bind(&run->ink[k], img, found[k]);
        run->ink[k].background = 0.0; /* no ink outside the band, nor at voxels without a triangle */
        double hi = 0.0;
        size_t n = (size_t)img->width * (size_t)img->height;
        for (size_t i = 0; i < n; ++i)
            hi = fmax(hi, (double)img->pixels[i * (size_t)img->channels + (size_t)found[k]]);
        s->ink_mua_max[k] = hi;
    }
    run->has_ink = 1;
    s->has_ink = 1;
    s->ink_depth_min_mm = a;
    s->ink_depth_max_mm = b;
    return SKIN_OK;
}

/* The thickness source: a map, else the texture's channel (unless t was given), else the constant. */
static skin_result_t load_thickness(skin_context_t *ctx, voxelize_run_t *run)
{
    const skin_image_t *img = NULL;
    const char *path = NULL;
    int channel = -1;
    if (run->opt.thickness_map_path) {
        path = run->opt.thickness_map_path;
        skin_result_t rc = skin_image_read(ctx, path, SKIN_IMAGE_READ_LINEAR, &run->thickness_map);
        if (rc != SKIN_OK)
            return rc;
        img = &run->thickness_map;
        channel = skin_image_find_channel(img, SKIN_IMAGE_CHANNEL_THICKNESS);
        if (channel < 0 && img->channels == 1)
            channel = 0;
        if (channel < 0)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: no 'thickness' channel (and more than one channel)",
                              path);
    } else if (!run->opt.thickness_mm_set &&
               (channel = skin_image_find_channel(&run->coefficients, SKIN_IMAGE_CHANNEL_THICKNESS)) >= 0) {
        path = run->opt.coefficients_path;
        img = &run->coefficients;
    }
    if (!img) {
        run->sum->thickness_min_mm = run->sum->thickness_max_mm = run->opt.thickness_mm;
        return SKIN_OK;
    }
    skin_result_t rc = channel_check_range(ctx, path, img, channel, SKIN_VOXELIZE_THICKNESS_MIN_MM,
                                           SKIN_VOXELIZE_THICKNESS_MAX_MM, " mm");
    if (rc != SKIN_OK)
        return rc;
    channel_bind(&run->thickness, img, channel);
    run->has_thickness_grid = 1;
    double lo = INFINITY, hi = 0.0;
    size_t n = (size_t)img->width * (size_t)img->height;
    for (size_t i = 0; i < n; ++i) {
        double v = img->pixels[i * (size_t)img->channels + (size_t)channel];
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
    }
    run->sum->thickness_min_mm = lo;
    run->sum->thickness_max_mm = hi;
    return SKIN_OK;
}

/*
 * The default voxel's bound from the geometry. The epidermis is where the trilinear sdf
 * exceeds -t; across a surface of radius of curvature R the sdf bends by about 1 / R in
 * both tangent directions, so its trilinear interpolant over voxels of size h is off by up
 * to h² / (4 R), and the level set -t moves by as much: a thickness error (and, through
 * the melanin it holds, a bias in the render: 5 % in red on the head with 2.26 mm voxels).
 * Keeping that below SKIN_VOXELIZE_THICKNESS_ERROR of the thinnest t at the mesh's median
 * radius of curvature gives h <= sqrt(4 e t R); a texel footprint above it is capped (and
 * said).
 */
static skin_result_t curvature_cap(skin_context_t *ctx, voxelize_run_t *run)
{
    skin_voxelize_summary_t *s = run->sum;
    double radius;
    skin_result_t rc = skin_mesh_curvature_radius(ctx, &run->mesh, SKIN_VOXELIZE_CURVATURE_QUANTILE, &radius);
    if (rc != SKIN_OK)
        return rc;
    s->curvature_radius_mm = radius * run->opt.unit_mm;
    double cap = sqrt(4.0 * SKIN_VOXELIZE_THICKNESS_ERROR * s->thickness_min_mm * s->curvature_radius_mm);
    if (cap < s->voxel_mm) {
        skin_note(ctx, "voxel size %.4g mm: the texel footprint (%.4g mm) capped by the surface's curvature (median "
                       "radius %.4g mm: the trilinear epidermis would be off by %.0f %% of t = %.4g mm)",
                  cap, s->voxel_mm, s->curvature_radius_mm,
                  100.0 * s->voxel_mm * s->voxel_mm / (4.0 * s->curvature_radius_mm * s->thickness_min_mm),
                  s->thickness_min_mm);
        s->voxel_mm = cap;
        s->voxel_from_texels = 2;
    }
    return SKIN_OK;
}

/* Voxel sizes, band widths and the memory estimate, before any large allocation. */
static skin_result_t plan(skin_context_t *ctx, voxelize_run_t *run)
{
    skin_voxelize_summary_t *s = run->sum;
    const skin_voxelize_options_t *o = &run->opt;
    if (o->dermis_depth_mm <= s->thickness_max_mm)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--dermis-depth-mm: %g mm does not reach below the epidermis (%g mm)",
                          o->dermis_depth_mm, s->thickness_max_mm);
    s->voxel_mm = o->voxel_mm;
    if (s->voxel_mm == 0.0) {
        s->voxel_mm = sqrt(s->surface_area_mm2 / (double)s->texels);
        s->voxel_from_texels = 1;
        skin_result_t rc = curvature_cap(ctx, run);
        if (rc != SKIN_OK)
            return rc;
    }
    s->dermis_voxel_mm = o->dermis_voxel_mm > 0.0 ? o->dermis_voxel_mm : 2.0 * s->voxel_mm;
    s->unit_mm = o->unit_mm;
    s->dermis_depth_mm = o->dermis_depth_mm;
    s->shell_band_voxels[0] = SKIN_VOXELIZE_SHELL_EXTERIOR;
    /* With ink the sdf must reach below the ink band: depth = -sdf there (see the top). */
    double shell_depth_mm = run->has_ink ? fmax(s->thickness_max_mm, s->ink_depth_max_mm) : s->thickness_max_mm;
    s->shell_band_voxels[1] = shell_depth_mm / s->voxel_mm + SKIN_VOXELIZE_SHELL_INTERIOR;
    s->dermis_band_voxels[0] = SKIN_VOXELIZE_DERMIS_EXTERIOR;
    s->dermis_band_voxels[1] = o->dermis_depth_mm / s->dermis_voxel_mm + SKIN_VOXELIZE_DERMIS_INTERIOR;
    run->voxel_scene = s->voxel_mm / o->unit_mm;
    run->dermis_voxel_scene = s->dermis_voxel_mm / o->unit_mm;
    s->sdf_background[0] = s->shell_band_voxels[0] * run->voxel_scene;
    s->sdf_background[1] = -s->shell_band_voxels[1] * run->voxel_scene;

    double shell_band = s->shell_band_voxels[0] + s->shell_band_voxels[1];
    double dermis_band = s->dermis_band_voxels[0] + s->dermis_band_voxels[1];
    double texture_bytes = 4.0 * (double)run->coefficients.width * run->coefficients.height * run->coefficients.channels;
    s->estimate_bytes = skin_voxelize_estimate_band_bytes(s->surface_area_mm2, s->voxel_mm, shell_band) +
                        skin_voxelize_estimate_band_bytes(s->surface_area_mm2, s->dermis_voxel_mm, dermis_band) +
                        texture_bytes;
    if (run->has_ink)
        s->estimate_bytes += skin_voxelize_estimate_band_bytes(s->surface_area_mm2, s->voxel_mm, shell_band) *
                             (SKIN_VOXELIZE_INK_BYTES_PER_VOXEL / SKIN_VOXELIZE_BYTES_PER_VOXEL);
    double limit = o->max_memory_gb * 1e9;
    if (!(s->estimate_bytes <= limit)) {
        const char *which = s->voxel_from_texels ? "--voxel-mm (default, from the texels)" : "--voxel-mm";
        return skin_error(ctx, SKIN_ERR_BAD_VALUE,
                          "%s: %.4g mm (dermis %.4g mm) needs about %.3g GB (estimate: %.3g band voxels over %.6g mm² "
                          "of surface), more than --max-memory-gb %g",
                          which, s->voxel_mm, s->dermis_voxel_mm, s->estimate_bytes / 1e9,
                          s->surface_area_mm2 * (shell_band / (s->voxel_mm * s->voxel_mm) +
                                                 dermis_band / (s->dermis_voxel_mm * s->dermis_voxel_mm)),
                          s->surface_area_mm2, o->max_memory_gb);
    }
    /* Index coordinates must stay far from int32 limits. */
    const skin_mesh_t *m = &run->mesh;
    const float corners[6] = {m->bbox_min.x, m->bbox_min.y, m->bbox_min.z, m->bbox_max.x, m->bbox_max.y, m->bbox_max.z};
    double reach = 0.0;
    for (int a = 0; a < 6; ++a)
        reach = fmax(reach, fabs((double)corners[a]));
    if (reach / run->voxel_scene > 1e9)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--voxel-mm: %g mm is too small for a mesh reaching %g scene units",
                          s->voxel_mm, reach);
    if (s->voxel_from_texels == 1)
        skin_note(ctx, "voxel size %.4g mm: the texel footprint, sqrt(%.6g mm² / %llu texels)", s->voxel_mm,
                  s->surface_area_mm2, (unsigned long long)s->texels);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- bands and sampling */

static skin_result_t build_band(skin_context_t *ctx, voxelize_run_t *run, double voxel_scene, const double band[2],
                                skin_vdb_band_t **out)
{
    skin_vdb_band_params_t p;
    memset(&p, 0, sizeof p);
    p.mesh = &run->mesh;
    p.voxel_size = voxel_scene;
    p.exterior_voxels = band[0];
    p.interior_voxels = band[1];
    p.repair = run->sum->repaired;
    /* The same hole size in world units for both bands, at least one voxel. */
    p.repair_voxels = SKIN_VOXELIZE_REPAIR_VOXELS * run->voxel_scene / voxel_scene;
    if (p.repair_voxels < 1.0)
        p.repair_voxels = 1.0;
    skin_vdb_repair_report_t report;
    memset(&report, 0, sizeof report);
    skin_result_t rc = skin_vdb_band_build(ctx, run->opt.mesh_path, &p, out, &report);
    if (rc == SKIN_OK && p.repair) {
        /* Said once the repair worked, so a failure stays one line. */
        skin_note(ctx, "%s: not closed (%u boundary edges, %u non-manifold edges): repaired by a level-set round "
                  "trip at voxel %.4g mm, closing holes up to about %.3g mm (envelope: %u sheets, %u kept as the "
                  "outside); %llu voxels without a closest triangle take the texture mean",
                  run->opt.mesh_path, run->mesh.boundary_edges, run->mesh.nonmanifold_edges,
                  voxel_scene * run->opt.unit_mm, 2.0 * p.repair_voxels * voxel_scene * run->opt.unit_mm,
                  report.envelope_sheets, report.outer_sheets, (unsigned long long)report.unmatched_voxels);
        run->sum->repair_unmatched += report.unmatched_voxels;
    }
    return rc;
}

/*
 * Sample `count` channels at every voxel of `band` into values[c] (malloc'ed, band order).
 * Voxels without a closest triangle take the channel mean.
 */
static skin_result_t sample_band(skin_context_t *ctx, const voxelize_run_t *run, const skin_vdb_band_t *band,
                                 double voxel_scene, const texture_channel_t *const *channels, int count,
                                 float **values, const char *label)
{
    uint64_t n = skin_vdb_band_voxel_count(band);
    int32_t *ijk = malloc(sizeof *ijk * 3 * (size_t)n);
    int32_t *tri = malloc(sizeof *tri * (size_t)n);
    int ok = ijk && tri;
    for (int c = 0; c < count; ++c) {
        values[c] = malloc(sizeof **values * (size_t)n);
        ok = ok && values[c];
    }
    if (!ok) {
        free(ijk);
        free(tri);
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory for %llu voxels", label, (unsigned long long)n);
    }
    skin_vdb_band_voxels(band, ijk, tri);
    skin_progress_begin(ctx->progress, label, n);
    const skin_mesh_t *mesh = &run->mesh;
    int64_t blocks = (int64_t)((n + VOXELIZE_BLOCK - 1) / VOXELIZE_BLOCK);
    float scale = (float)voxel_scene;
#pragma omp parallel for schedule(dynamic, 1)
    for (int64_t b = 0; b < blocks; ++b) {
        if (skin_context_interrupted(ctx))
            continue;
        uint64_t lo = (uint64_t)b * VOXELIZE_BLOCK, hi = lo + VOXELIZE_BLOCK < n ? lo + VOXELIZE_BLOCK : n;
        for (uint64_t i = lo; i < hi; ++i) {
            int32_t t = tri[i];
            if (t < 0 || (uint32_t)t >= mesh->triangle_count) {
                for (int c = 0; c < count; ++c)
                    values[c][i] = (float)channels[c]->background;
                continue;
            }
            skin_vec3_t p = skin_vec3((float)ijk[3 * i] * scale, (float)ijk[3 * i + 1] * scale,
                                      (float)ijk[3 * i + 2] * scale);
            float b1, b2;
            skin_mesh_closest_point(mesh, (uint32_t)t, p, &b1, &b2);
            skin_uv_t uv = skin_mesh_uv_at(mesh, (uint32_t)t, b1, b2);
            for (int c = 0; c < count; ++c)
                values[c][i] = texture_bilinear(channels[c], uv.u, uv.v);
        }
        skin_progress_add(ctx->progress, hi - lo);
    }
    skin_progress_end(ctx->progress);
    free(ijk);
    free(tri);
    if (skin_context_interrupted(ctx))
        return skin_error(ctx, SKIN_ERR_INTERRUPTED, "%s: interrupted", label);
    return SKIN_OK;
}

/* Sample the channels over a band and add one grid per channel to the set (`sparse`: only
 * the voxels off the background stay active, skin_vdb_set_add_sparse_values). */
static skin_result_t add_sampled_grids(skin_context_t *ctx, voxelize_run_t *run, const skin_vdb_band_t *band,
                                       double voxel_scene, const char *const *names,
                                       const texture_channel_t *const *channels, int count, int sparse,
                                       const char *label)
{
    float *values[4] = {NULL, NULL, NULL, NULL};
    SKIN_ASSERT(count <= 4);
    skin_result_t rc = sample_band(ctx, run, band, voxel_scene, channels, count, values, label);
    for (int c = 0; c < count && rc == SKIN_OK; ++c)
        rc = (sparse ? skin_vdb_set_add_sparse_values : skin_vdb_set_add_values)(ctx, run->set, names[c], band,
                                                                                values[c],
                                                                                (float)channels[c]->background);
    for (int c = 0; c < count; ++c)
        free(values[c]);
    return rc;
}

/* ---------------------------------------------------------------- outputs */

static skin_result_t add_metadata(skin_context_t *ctx, voxelize_run_t *run)
{
    const skin_voxelize_summary_t *s = run->sum;
    skin_vdb_set_t *set = run->set;
    skin_result_t rc = skin_vdb_set_meta_string(ctx, set, "units", "scene units");
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_double(ctx, set, "unit_mm", s->unit_mm);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_double(ctx, set, "thickness_mm", s->thickness_max_mm);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_string(ctx, set, "thickness_source",
                                      run->has_thickness_grid ? "map (thickness grid, mm; thickness_mm is its maximum)"
                                                              : "constant");
    if (rc == SKIN_OK && run->opt.thickness_map_path)
        rc = skin_vdb_set_meta_string(ctx, set, "thickness_map", run->opt.thickness_map_path);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_double(ctx, set, "dermis_depth_mm", s->dermis_depth_mm);
    if (rc == SKIN_OK && run->has_ink)
        rc = skin_vdb_set_meta_double(ctx, set, SKIN_EDIT_ATTR_INK_DEPTH_MIN, s->ink_depth_min_mm);
    if (rc == SKIN_OK && run->has_ink)
        rc = skin_vdb_set_meta_double(ctx, set, SKIN_EDIT_ATTR_INK_DEPTH_MAX, s->ink_depth_max_mm);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_double(ctx, set, "voxel_mm", s->voxel_mm);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_double(ctx, set, "dermis_voxel_mm", s->dermis_voxel_mm);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_string(ctx, set, "mesh", run->opt.mesh_path);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_string(ctx, set, "coefficients", run->opt.coefficients_path);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_string(ctx, set, "repaired", s->repaired ? "yes (level-set round trip)" : "no");
    if (rc == SKIN_OK)
        rc = skin_vdb_set_meta_string(ctx, set, "skinvdb_version", SKIN_VERSION);
    return rc;
}

static uint64_t file_bytes(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (uint64_t)st.st_size : 0;
}

/* The sidecar of the .nvdb: the metadata NanoVDB cannot hold, and per-grid figures. */
static skin_result_t write_sidecar(skin_context_t *ctx, const voxelize_run_t *run, const char *path)
{
    const skin_voxelize_summary_t *s = run->sum;
    json_t *o = json_object();
    json_object_set_new(o, "format", json_string(SKIN_VOXELIZE_SIDECAR_FORMAT));
    json_object_set_new(o, "skinvdb_version", json_string(SKIN_VERSION));
    json_object_set_new(o, "units", json_string("scene units"));
    json_object_set_new(o, "unit_mm", json_real(s->unit_mm));
    json_object_set_new(o, "thickness_mm", json_real(s->thickness_max_mm));
    json_object_set_new(o, "thickness_min_mm", json_real(s->thickness_min_mm));
    json_object_set_new(o, "thickness_map", run->opt.thickness_map_path ? json_string(run->opt.thickness_map_path)
                                                                         : json_null());
    json_object_set_new(o, "dermis_depth_mm", json_real(s->dermis_depth_mm));
    if (run->has_ink) { /* the renderer's voxel volume reads the ink band from here */
        json_object_set_new(o, SKIN_EDIT_ATTR_INK_DEPTH_MIN, json_real(s->ink_depth_min_mm));
        json_object_set_new(o, SKIN_EDIT_ATTR_INK_DEPTH_MAX, json_real(s->ink_depth_max_mm));
    }
    json_object_set_new(o, "voxel_mm", json_real(s->voxel_mm));
    json_object_set_new(o, "dermis_voxel_mm", json_real(s->dermis_voxel_mm));
    json_object_set_new(o, "mesh", json_string(run->opt.mesh_path));
    json_object_set_new(o, "coefficients", json_string(run->opt.coefficients_path));
    json_object_set_new(o, "repaired", json_boolean(s->repaired));
    json_object_set_new(o, "sdf_background_outside", json_real(s->sdf_background[0]));
    json_object_set_new(o, "sdf_background_inside", json_real(s->sdf_background[1]));
    return skin_voxelize_sidecar_write(ctx, o, s->grids, s->grid_count, s->unit_mm, path);
}

skin_result_t skin_voxelize_sidecar_write(skin_context_t *ctx, json_t *o, const skin_voxelize_grid_summary_t *grids,
                                          int count, double unit_mm, const char *path)
{
    json_t *figures = json_object();
    for (int i = 0; i < count; ++i) {
        const skin_voxelize_grid_summary_t *g = &grids[i];
        json_t *j = json_object();
        json_object_set_new(j, "voxel_mm", json_real(g->voxel_mm));
        json_object_set_new(j, "voxel_size", json_real(g->voxel_mm / unit_mm));
        json_object_set_new(j, "active_voxels", json_integer((json_int_t)g->active_voxels));
        json_object_set_new(j, "background", json_real(g->background));
        json_object_set_new(figures, g->name, j);
    }
    json_object_set_new(o, "grids", figures);
    int bad = json_dump_file(o, path, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(10));
    json_decref(o);
    if (bad)
        return skin_error(ctx, SKIN_ERR_IO, "%s: cannot write the sidecar", path);
    return SKIN_OK;
}

int skin_voxelize_grid_summaries(const skin_vdb_set_t *set, double unit_mm, skin_voxelize_grid_summary_t *grids)
{
    int count = skin_vdb_set_grid_count(set);
    count = count < SKIN_VOXELIZE_MAX_GRIDS ? count : SKIN_VOXELIZE_MAX_GRIDS;
    for (int i = 0; i < count; ++i) {
        skin_vdb_grid_stats_t st;
        skin_vdb_set_grid_stats(set, i, &st);
        skin_voxelize_grid_summary_t *g = &grids[i];
        snprintf(g->name, sizeof g->name, "%s", st.name);
        g->voxel_mm = st.voxel_size * unit_mm;
        g->active_voxels = st.active_voxels;
        g->vdb_bytes = st.vdb_bytes;
        g->nvdb_bytes = st.nvdb_bytes;
        g->background = st.background;
        g->value_min = st.value_min;
        g->value_max = st.value_max;
    }
    return count;
}

static void collect_grid_stats(voxelize_run_t *run)
{
    run->sum->grid_count = skin_voxelize_grid_summaries(run->set, run->sum->unit_mm, run->sum->grids);
}

skin_result_t skin_voxelize_commit_outputs(skin_context_t *ctx, skin_atomic_file_t *const files[3])
{
    for (int i = 0; i < 3; ++i) {
        skin_result_t rc = skin_atomic_commit(ctx, files[i]);
        if (rc != SKIN_OK) {
            for (int j = 0; j < i; ++j)
                unlink(files[j]->final_path);
            return rc;
        }
    }
    return SKIN_OK;
}

skin_result_t skin_voxelize_begin_outputs(skin_context_t *ctx, skin_atomic_file_t *const files[3], const char *vdb,
                                          const char *nvdb, const char *sidecar)
{
    const char *paths[3] = {vdb, nvdb, sidecar};
    skin_result_t rc = SKIN_OK;
    for (int i = 0; i < 3 && rc == SKIN_OK; ++i)
        rc = skin_atomic_begin(ctx, files[i], paths[i]);
    return rc;
}

void skin_voxelize_abort_outputs(skin_atomic_file_t *const files[3])
{
    for (int i = 0; i < 3; ++i)
        skin_atomic_abort(files[i]);
}

/* Rename all three temporaries; on a failure part-way, remove what was already renamed. */
static skin_result_t commit_outputs(skin_context_t *ctx, voxelize_run_t *run)
{
    skin_atomic_file_t *const files[3] = {&run->out_vdb, &run->out_nvdb, &run->out_json};
    return skin_voxelize_commit_outputs(ctx, files);
}

/* ---------------------------------------------------------------- the run */

static void stage_done(voxelize_run_t *run, skin_voxelize_stage_t stage, double *t)
{
    double now = skin_seconds();
    run->sum->stage_seconds[stage] = now - *t;
    *t = now;
}

static skin_result_t stage_interrupted(skin_context_t *ctx)
{
    return skin_context_interrupted(ctx) ? skin_error(ctx, SKIN_ERR_INTERRUPTED, "voxelize: interrupted") : SKIN_OK;
}

/* A stage of `total` units (0: no natural count; progress shows its time past a second). */
static void stage_begin(skin_context_t *ctx, const char *label, uint64_t total)
{
    skin_progress_begin(ctx->progress, label, total);
}

static void stage_end(skin_context_t *ctx)
{
    skin_progress_end(ctx->progress);
}

static skin_result_t run_stages(skin_context_t *ctx, voxelize_run_t *run)
{
    skin_voxelize_summary_t *s = run->sum;
    double t = skin_seconds();
    stage_begin(ctx, "voxelize: load", 0);
    skin_result_t rc = load_mesh(ctx, run);
    if (rc == SKIN_OK)
        rc = load_coefficients(ctx, run);
    if (rc == SKIN_OK)
        rc = load_thickness(ctx, run);
    if (rc == SKIN_OK)
        rc = load_ink(ctx, run);
    if (rc == SKIN_OK)
        rc = plan(ctx, run);
    skin_atomic_file_t *const outputs[3] = {&run->out_vdb, &run->out_nvdb, &run->out_json};
    if (rc == SKIN_OK)
        rc = skin_voxelize_begin_outputs(ctx, outputs, s->vdb_path, s->nvdb_path, s->sidecar_path);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_create(ctx, &run->set);
    stage_end(ctx);
    stage_done(run, SKIN_VOXELIZE_STAGE_LOAD, &t);
    if (rc != SKIN_OK)
        return rc;

    stage_begin(ctx, "voxelize: shell level set", 100);
    rc = build_band(ctx, run, run->voxel_scene, s->shell_band_voxels, &run->shell);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_add_sdf(ctx, run->set, "sdf", run->shell);
    stage_end(ctx);
    stage_done(run, SKIN_VOXELIZE_STAGE_SHELL, &t);
    if (rc == SKIN_OK) {
        const char *names[2] = {"melanin", "blend"};
        const texture_channel_t *channels[2] = {&run->melanin, &run->blend};
        rc = add_sampled_grids(ctx, run, run->shell, run->voxel_scene, names, channels, 2, 0,
                               "voxelize: sample shell");
        if (rc == SKIN_OK && run->has_thickness_grid) {
            const char *tname[1] = {"thickness"};
            const texture_channel_t *tchan[1] = {&run->thickness};
            rc = add_sampled_grids(ctx, run, run->shell, run->voxel_scene, tname, tchan, 1, 0,
                                   "voxelize: sample thickness");
        }
        if (rc == SKIN_OK && run->has_ink) {
            const char *iname[VOXELIZE_INK_CHANNELS] = {SKIN_EDIT_CHANNEL_INK_R, SKIN_EDIT_CHANNEL_INK_G,
                                                        SKIN_EDIT_CHANNEL_INK_B};
            const texture_channel_t *ichan[VOXELIZE_INK_CHANNELS] = {&run->ink[0], &run->ink[1], &run->ink[2]};
            rc = add_sampled_grids(ctx, run, run->shell, run->voxel_scene, iname, ichan, VOXELIZE_INK_CHANNELS, 1,
                                   "voxelize: sample ink");
        }
    }
    stage_done(run, SKIN_VOXELIZE_STAGE_SAMPLE_SHELL, &t);
    if (rc == SKIN_OK)
        rc = stage_interrupted(ctx);
    if (rc != SKIN_OK)
        return rc;

    stage_begin(ctx, "voxelize: dermis level set", 100);
    rc = build_band(ctx, run, run->dermis_voxel_scene, s->dermis_band_voxels, &run->dermis);
    stage_end(ctx);
    stage_done(run, SKIN_VOXELIZE_STAGE_DERMIS, &t);
    if (rc == SKIN_OK) {
        const char *names[2] = {"hemoglobin", "oxygenation"};
        const texture_channel_t *channels[2] = {&run->hemoglobin, &run->oxygenation};
        rc = add_sampled_grids(ctx, run, run->dermis, run->dermis_voxel_scene, names, channels,
                               run->has_oxygenation ? 2 : 1, 0, "voxelize: sample dermis");
    }
    skin_vdb_band_destroy(&run->dermis);
    stage_done(run, SKIN_VOXELIZE_STAGE_SAMPLE_DERMIS, &t);
    if (rc == SKIN_OK)
        rc = stage_interrupted(ctx);
    if (rc != SKIN_OK)
        return rc;

    stage_begin(ctx, "voxelize: write vdb", 0);
    rc = add_metadata(ctx, run);
    if (rc == SKIN_OK)
        rc = skin_vdb_set_write_vdb(ctx, run->set, run->out_vdb.tmp_path, run->opt.half);
    stage_end(ctx);
    stage_done(run, SKIN_VOXELIZE_STAGE_WRITE_VDB, &t);
    if (rc == SKIN_OK)
        rc = stage_interrupted(ctx);
    if (rc != SKIN_OK)
        return rc;

    stage_begin(ctx, "voxelize: write nvdb", 0);
    rc = skin_vdb_set_write_nvdb(ctx, run->set, run->out_nvdb.tmp_path);
    if (rc == SKIN_OK) {
        collect_grid_stats(run);
        rc = write_sidecar(ctx, run, run->out_json.tmp_path);
    }
    stage_end(ctx);
    if (rc == SKIN_OK)
        rc = stage_interrupted(ctx);
    if (rc == SKIN_OK) {
        s->vdb_file_bytes = file_bytes(run->out_vdb.tmp_path);
        s->nvdb_file_bytes = file_bytes(run->out_nvdb.tmp_path);
        rc = commit_outputs(ctx, run);
    }
    stage_done(run, SKIN_VOXELIZE_STAGE_WRITE_NVDB, &t);
    return rc;
}

static void run_release(voxelize_run_t *run)
{
    skin_atomic_file_t *const outputs[3] = {&run->out_vdb, &run->out_nvdb, &run->out_json};
    skin_voxelize_abort_outputs(outputs);
    skin_vdb_set_destroy(&run->set);
    skin_vdb_band_destroy(&run->shell);
    skin_vdb_band_destroy(&run->dermis);
    skin_image_destroy(&run->thickness_map);
    skin_image_destroy(&run->coefficients);
    skin_mesh_destroy(&run->mesh);
}

skin_result_t skin_voxelize_run(skin_context_t *ctx, const skin_voxelize_options_t *options,
                                skin_voxelize_summary_t *summary)
{
    double t0 = skin_seconds();
    voxelize_run_t run;
    memset(&run, 0, sizeof run);
    skin_voxelize_summary_t local;
    run.sum = summary ? summary : &local;
    memset(run.sum, 0, sizeof *run.sum);
    run.opt = *options;
    skin_result_t rc = check_options(ctx, options);
    if (rc == SKIN_OK)
        rc = skin_voxelize_output_paths(ctx, options->output_path, run.sum->nvdb_path, run.sum->sidecar_path,
                                        sizeof run.sum->nvdb_path);
    if (rc == SKIN_OK) {
        snprintf(run.sum->vdb_path, sizeof run.sum->vdb_path, "%s", options->output_path);
        rc = run_stages(ctx, &run);
    }
    run_release(&run);
    run.sum->seconds = skin_seconds() - t0;
    return rc;
}
