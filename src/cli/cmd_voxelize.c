/*
 * cmd_voxelize.c — `skinvdb voxelize`: mesh + coefficient texture → .vdb, .nvdb (+ sidecar).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <string.h>
#include <sys/resource.h>

#include "cli/cli.h"
#include "skin/lut.h"
#include "skin/lut_invert.h"
#include "skin/voxelize.h"

static double peak_rss_mib(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_maxrss / 1024.0;
}

static const char *voxel_origin(const skin_voxelize_summary_t *s)
{
    if (s->voxel_from_texels == 2)
        return " (texel footprint, capped by curvature)";
    return s->voxel_from_texels ? " (texel footprint)" : "";
}

static void print_summary(const skin_voxelize_summary_t *s)
{
    printf("voxelize: %s, %s (+ %s) in %.2f s, peak RSS %.0f MiB\n", s->vdb_path, s->nvdb_path, s->sidecar_path,
           s->seconds, peak_rss_mib());
    printf("  voxel %.4g mm%s, dermis voxel %.4g mm, unit %g mm, t %g..%g mm, D %g mm, %llu triangles, %.6g mm²\n",
           s->voxel_mm, voxel_origin(s), s->dermis_voxel_mm, s->unit_mm,
           s->thickness_min_mm, s->thickness_max_mm, s->dermis_depth_mm, (unsigned long long)s->triangles,
           s->surface_area_mm2);
    if (s->has_ink)
        printf("  tattoo ink %g..%g mm deep, μa up to %.4g, %.4g, %.4g mm⁻¹ (R, G, B); sdf band widened to reach it\n",
               s->ink_depth_min_mm, s->ink_depth_max_mm, s->ink_mua_max[0], s->ink_mua_max[1], s->ink_mua_max[2]);
    for (int i = 0; i < s->grid_count; ++i) {
        const skin_voxelize_grid_summary_t *g = &s->grids[i];
        printf("  %-12s %10llu active voxels, voxel %.4g mm, %8.2f MiB vdb, %8.2f MiB nvdb, range [%.4g, %.4g], "
               "background %.4g\n",
               g->name, (unsigned long long)g->active_voxels, g->voxel_mm, (double)g->vdb_bytes / 1048576.0,
               (double)g->nvdb_bytes / 1048576.0, g->value_min, g->value_max, g->background);
    }
    printf("  files: %.2f MiB vdb, %.2f MiB nvdb; stages:", (double)s->vdb_file_bytes / 1048576.0,
           (double)s->nvdb_file_bytes / 1048576.0);
    for (int st = 0; st < SKIN_VOXELIZE_STAGE_COUNT; ++st)
        printf(" %s %.2fs", skin_voxelize_stage_name((skin_voxelize_stage_t)st), s->stage_seconds[st]);
    printf("\n");
}

static int emit_json(skin_cli_t *cli, const skin_voxelize_summary_t *s)
{
    json_t *o = json_object();
    json_object_set_new(o, "vdb", json_string(s->vdb_path));
    json_object_set_new(o, "nvdb", json_string(s->nvdb_path));
    json_object_set_new(o, "sidecar", json_string(s->sidecar_path));
    json_object_set_new(o, "voxel_mm", json_real(s->voxel_mm));
    json_object_set_new(o, "voxel_from_texels", json_boolean(s->voxel_from_texels));
    json_object_set_new(o, "voxel_capped_by_curvature", json_boolean(s->voxel_from_texels == 2));
    json_object_set_new(o, "curvature_radius_mm",
                        isfinite(s->curvature_radius_mm) ? json_real(s->curvature_radius_mm) : json_null());
    json_object_set_new(o, "dermis_voxel_mm", json_real(s->dermis_voxel_mm));
    json_object_set_new(o, "unit_mm", json_real(s->unit_mm));
    json_object_set_new(o, "voxel_size", json_real(s->voxel_mm / s->unit_mm));
    json_object_set_new(o, "dermis_voxel_size", json_real(s->dermis_voxel_mm / s->unit_mm));
    json_object_set_new(o, "thickness_min_mm", json_real(s->thickness_min_mm));
    json_object_set_new(o, "thickness_max_mm", json_real(s->thickness_max_mm));
    json_object_set_new(o, "dermis_depth_mm", json_real(s->dermis_depth_mm));
    json_object_set_new(o, "ink", json_boolean(s->has_ink));
    if (s->has_ink) {
        json_object_set_new(o, "ink_depth_min_mm", json_real(s->ink_depth_min_mm));
        json_object_set_new(o, "ink_depth_max_mm", json_real(s->ink_depth_max_mm));
        json_object_set_new(o, "ink_mua_max", skin_json_array(s->ink_mua_max, 3));
    }
    json_object_set_new(o, "triangles", json_integer(s->triangles));
    json_object_set_new(o, "surface_area_mm2", json_real(s->surface_area_mm2));
    json_object_set_new(o, "texels", json_integer((json_int_t)s->texels));
    json_object_set_new(o, "shell_band_voxels", skin_json_array(s->shell_band_voxels, 2));
    json_object_set_new(o, "dermis_band_voxels", skin_json_array(s->dermis_band_voxels, 2));
    json_object_set_new(o, "sdf_background", skin_json_array(s->sdf_background, 2));
    json_object_set_new(o, "estimate_bytes", json_real(s->estimate_bytes));
    json_object_set_new(o, "repaired", json_boolean(s->repaired));
    json_t *grids = json_array();
    for (int i = 0; i < s->grid_count; ++i) {
        const skin_voxelize_grid_summary_t *g = &s->grids[i];
        json_t *j = json_object();
        json_object_set_new(j, "name", json_string(g->name));
        json_object_set_new(j, "voxel_mm", json_real(g->voxel_mm));
        json_object_set_new(j, "active_voxels", json_integer((json_int_t)g->active_voxels));
        json_object_set_new(j, "vdb_bytes", json_integer((json_int_t)g->vdb_bytes));
        json_object_set_new(j, "nvdb_bytes", json_integer((json_int_t)g->nvdb_bytes));
        json_object_set_new(j, "background", json_real(g->background));
        json_object_set_new(j, "min", json_real(g->value_min));
        json_object_set_new(j, "max", json_real(g->value_max));
        json_array_append_new(grids, j);
    }
    json_object_set_new(o, "grids", grids);
    json_object_set_new(o, "vdb_file_bytes", json_integer((json_int_t)s->vdb_file_bytes));
    json_object_set_new(o, "nvdb_file_bytes", json_integer((json_int_t)s->nvdb_file_bytes));
    json_t *stages = json_object();
    for (int st = 0; st < SKIN_VOXELIZE_STAGE_COUNT; ++st)
        json_object_set_new(stages, skin_voxelize_stage_name((skin_voxelize_stage_t)st), json_real(s->stage_seconds[st]));
    json_object_set_new(o, "stage_seconds", stages);
    json_object_set_new(o, "seconds", json_real(s->seconds));
    json_object_set_new(o, "peak_rss_mib", json_real(peak_rss_mib()));
    return skin_json_emit(cli, o);
}

static int run_voxelize(skin_cli_t *cli, int argc, char **argv)
{
    skin_voxelize_options_t opt = skin_voxelize_options_default();
    int seen_thickness = 0;
    const char *albedo = NULL, *lut_path = NULL, *invert_method = "fast";
    const skin_option_t options[] = {
        {"--mesh", SKIN_OPT_STRING, &opt.mesh_path, NULL},
        {"--coefficients", SKIN_OPT_STRING, &opt.coefficients_path, NULL},
        {"--albedo", SKIN_OPT_STRING, &albedo, NULL},
        {"--lut", SKIN_OPT_STRING, &lut_path, NULL},
        {"--invert-method", SKIN_OPT_STRING, &invert_method, NULL},
        {"--thickness-mm", SKIN_OPT_DOUBLE, &opt.thickness_mm, &seen_thickness},
        {"--thickness-map", SKIN_OPT_STRING, &opt.thickness_map_path, NULL},
        {"--voxel-mm", SKIN_OPT_DOUBLE, &opt.voxel_mm, NULL},
        {"--dermis-depth-mm", SKIN_OPT_DOUBLE, &opt.dermis_depth_mm, NULL},
        {"--dermis-voxel-mm", SKIN_OPT_DOUBLE, &opt.dermis_voxel_mm, NULL},
        {"--unit-mm", SKIN_OPT_DOUBLE, &opt.unit_mm, NULL},
        {"--max-memory-gb", SKIN_OPT_DOUBLE, &opt.max_memory_gb, NULL},
        {"--half", SKIN_OPT_FLAG, &opt.half, NULL},
        {"--repair", SKIN_OPT_FLAG, &opt.repair, NULL},
        {"-o", SKIN_OPT_STRING, &opt.output_path, NULL},
        {"--output", SKIN_OPT_STRING, &opt.output_path, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    skin_result_t rc = skin_cli_parse(cli, options, argc, argv, NULL, 0, NULL);
    if (rc == SKIN_OK && !opt.output_path)
        rc = skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: required (the .vdb to write)");
    if (rc == SKIN_OK && seen_thickness && opt.thickness_map_path)
        rc = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--thickness-mm: give either --thickness-mm or --thickness-map");
    if (rc == SKIN_OK && (opt.voxel_mm < 0.0 || opt.dermis_voxel_mm < 0.0))
        rc = skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: must be positive",
                        opt.voxel_mm < 0.0 ? "--voxel-mm" : "--dermis-voxel-mm");
    if (rc == SKIN_OK && (albedo || lut_path) && opt.coefficients_path)
        rc = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--albedo: give either --coefficients or --albedo with --lut");
    if (rc == SKIN_OK && (!albedo != !lut_path))
        rc = skin_error(&cli->ctx, SKIN_ERR_USAGE, albedo ? "--lut: required with --albedo" : "--albedo: required with --lut");
    skin_lut_invert_params_t invert = skin_lut_invert_params_default();
    if (rc == SKIN_OK && albedo && !skin_lut_invert_method_parse(invert_method, &invert.method))
        rc = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--invert-method: '%s' is not fast or nearest", invert_method);
    if (rc == SKIN_OK && albedo && invert.method == SKIN_LUT_INVERT_MLP)
        rc = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--invert-method: mlp needs its weights; run `skinvdb lut invert "
                                                   "--method mlp` and pass --coefficients");
    if (rc != SKIN_OK)
        return skin_cli_fail(cli, rc);
    opt.thickness_mm_set = seen_thickness;
    /* --albedo + --lut: invert in memory (SPEC §7), then voxelize the coefficients. */
    skin_image_t coefficients = {0};
    char source[2 * SKIN_VOXELIZE_PATH_MAX];
    if (albedo) {
        skin_lut_t lut = {0};
        skin_lut_invert_stats_t stats;
        rc = skin_lut_read(&cli->ctx, lut_path, &lut);
        if (rc == SKIN_OK)
            rc = skin_lut_invert_albedo(&cli->ctx, &lut, lut_path, &invert, albedo, &coefficients, NULL, NULL, &stats);
        skin_lut_destroy(&lut);
        if (rc != SKIN_OK)
            return skin_cli_fail(cli, rc);
        skin_note(&cli->ctx,
                  "%s: inverted through %s (%s, albedo scaled by %.3f): %zu texels, %zu out of gamut, mean dE00 "
                  "%.3f, %.2f s",
                  albedo, lut_path, skin_lut_invert_method_name(invert.method), stats.albedo_scale, stats.texels,
                  stats.out_of_gamut, stats.mean_residual, stats.seconds);
        snprintf(source, sizeof source, "%s", albedo);
        opt.coefficients_path = source;
        opt.coefficients_image = &coefficients;
    }
    skin_voxelize_summary_t summary;
    rc = skin_voxelize_run(&cli->ctx, &opt, &summary);
    skin_image_destroy(&coefficients);
    if (rc != SKIN_OK)
        return skin_cli_fail(cli, rc);
    if (summary.repaired)
        skin_note(&cli->ctx, "%s: the grids come from a repaired (closed) stand-in of the mesh", opt.mesh_path);
    if (cli->json)
        return emit_json(cli, &summary);
    print_summary(&summary);
    return 0;
}

const skin_command_t skin_cmd_voxelize = {
    "voxelize",
    "mesh + coefficient texture → sparse grids (.vdb for DCC tools, .nvdb for the renderer)",
    "usage: skinvdb voxelize --mesh head.obj (--coefficients coef.exr | --albedo a.png --lut skin.lut)\n"
    "                        -o head.vdb [options] [--json]\n"
    "\n"
    "Writes head.vdb (OpenVDB), head.nvdb (NanoVDB, what `render --mode voxel` reads) and\n"
    "head.nvdb.json (the metadata NanoVDB cannot hold), all float grids in scene units:\n"
    "  sdf          signed distance to the surface (negative inside), exact over a narrow\n"
    "               band 3 voxels outside to t + 3 voxels inside; background +3 voxels\n"
    "               outside, -(t + 3 voxels) inside, so deeper points read as dermis\n"
    "  melanin,     the texture at each shell voxel's closest surface point (closest\n"
    "  blend        triangle, barycentric UV, bilinear texels, wrapping); background:\n"
    "               the texture mean\n"
    "  hemoglobin   the same over the dermis band (depth D + 2 voxels, its own voxel\n"
    "               size); below the band: the texture mean\n"
    "  thickness    with --thickness-map (or a 'thickness' channel in the texture), mm\n"
    "  oxygenation  when the texture has the channel, over the dermis band\n"
    "  ink_r,       tattoo ink (`skinvdb edit --tattoo`), when the texture has the channels:\n"
    "  ink_g,       μa in mm⁻¹ per channel over the sdf's voxels, sampled like melanin,\n"
    "  ink_b        background 0, active only where inked; the band [a, b] (the texture's\n"
    "               ink_depth_min_mm, ink_depth_max_mm) goes into the metadata and the\n"
    "               sidecar, and the sdf band then reaches max(t, b) + 3 voxels inside, so\n"
    "               that the renderer can tell the depth -sdf of every point the ink may\n"
    "               occupy (keep the .nvdb.json beside the .nvdb: render reads the band there)\n"
    "\n"
    "  --mesh FILE            closed skin mesh with UVs (OBJ, PLY, OFF), scene units\n"
    "  --coefficients FILE    EXR with melanin, blend, hemoglobin in [0, 1] (skinvdb lut invert),\n"
    "                         optionally oxygenation, thickness, ink_r/ink_g/ink_b (skinvdb edit)\n"
    "  --albedo FILE --lut L  instead: invert the albedo (PNG/JPG sRGB, or linear EXR) through\n"
    "                         the table L first (as `lut invert`), in memory\n"
    "  --invert-method M      fast (default) or nearest, for --albedo\n"
    "  --thickness-mm T       epidermis thickness (default 0.1; or the texture's thickness channel)\n"
    "  --thickness-map FILE   per-texel thickness in mm (channel 'thickness', or a one-channel image)\n"
    "  --voxel-mm V           shell voxel size (default: the texel footprint, sqrt(area / texels),\n"
    "                         at most sqrt(0.2 t R) with R the mesh's median radius of curvature:\n"
    "                         coarser voxels move the trilinear epidermis by over 5 % of t)\n"
    "  --dermis-depth-mm D    depth of the hemoglobin band (default 2)\n"
    "  --dermis-voxel-mm Vd   hemoglobin voxel size (default 2 V)\n"
    "  --unit-mm U            millimetres per scene unit, as the scene's unit_mm (default 1)\n"
    "  --half                 store the .vdb's floats as half (the .nvdb stays float32)\n"
    "  --max-memory-gb M      refuse voxel sizes whose memory estimate exceeds M (default 8)\n"
    "  --repair               close a mesh with holes by a level-set round trip (meshToVolume +\n"
    "                         volumeToMesh); textures are still sampled on the original surface\n"
    "  -o, --output FILE.vdb  the .vdb; the .nvdb and .nvdb.json go beside it\n"
    "  --json                 summary on stdout: voxel sizes, active voxels and bytes per grid,\n"
    "                         file sizes, seconds per stage, peak_rss_mib\n"
    "\n"
    "Errors (exit 2, nothing written): mesh not closed (without --repair), no UVs, missing\n"
    "channels, values outside [0, 1] or NaN (with the count and the first bad texel), only some\n"
    "of the ink channels, negative ink, ink without its depth attributes, a voxel size whose\n"
    "estimate exceeds --max-memory-gb.\n"
    "\n"
    "In Blender: blender -b --python tools/blender_import_vdb.py -- head.vdb [--render out.png]\n"
    "(a Volume object in metres, scaled by the sidecar's unit_mm; README: Blender).\n"
    "\n"
    "example: skinvdb voxelize --mesh scenes/head/head.obj --coefficients coef.exr --unit-mm 48 -o head.vdb\n",
    run_voxelize,
};
