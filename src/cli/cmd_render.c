/*
 * cmd_render.c — `skinvdb render`: scene.json → EXR (beauty + AOVs) and a PNG preview.
 */
#define _POSIX_C_SOURCE 200809L
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "cli/cli.h"
#include "skin/render.h"

static skin_result_t parse_crop(skin_cli_t *cli, const char *text, int w, int h, skin_film_crop_t *crop)
{
    int x0, y0, x1, y1;
    char tail;
    if (sscanf(text, "%d,%d,%d,%d%c", &x0, &y0, &x1, &y1, &tail) != 4)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "--crop: expected x0,y0,x1,y1 in pixels, got '%s'", text);
    if (x0 < 0 || y0 < 0 || x1 > w || y1 > h || x0 >= x1 || y0 >= y1)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "--crop: %d,%d,%d,%d is not a non-empty window of the %dx%d frame",
                          x0, y0, x1, y1, w, h);
    crop->x0 = x0;
    crop->y0 = y0;
    crop->x1 = x1;
    crop->y1 = y1;
    return SKIN_OK;
}

static const char *mode_name(const skin_scene_desc_t *scene)
{
    for (int i = 0; i < scene->object_count; ++i)
        if (scene->objects[i].type == SKIN_OBJECT_SKIN)
            switch (scene->objects[i].mode) {
            case SKIN_MODE_UV: return "uv";
            case SKIN_MODE_VOXEL: return "voxel";
            case SKIN_MODE_HOMOGENEOUS: return "homogeneous";
            }
    return "none";
}

/* The PNG next to the EXR: same path with .png in place of the extension. */
static void default_png_path(const char *exr, char *png, size_t size)
{
    snprintf(png, size, "%s", exr);
    char *dot = strrchr(png, '.');
    char *slash = strrchr(png, '/');
    if (dot && (!slash || dot > slash))
        *dot = '\0';
    size_t n = strlen(png);
    if (n + 5 <= size)
        strcat(png, ".png");
}

static void emit_summary(skin_cli_t *cli, const char *exr, const char *png, const skin_render_t *r,
                         const skin_render_summary_t *s, const char *mode)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    double samples = (double)s->stats.paths;
    double collisions = (double)(s->stats.tracking.real_collisions + s->stats.tracking.null_collisions);
    if (!cli->json) {
        printf("render: %s (%dx%d, %d spp, %s, %s) in %.2f s: %.3g samples/s, %.3g collisions/s, peak RSS %.0f MiB\n",
               exr, skin_render_width(r), skin_render_height(r), s->spp, mode, skin_render_estimator_name(r),
               s->seconds, samples / s->seconds, collisions / s->seconds, (double)ru.ru_maxrss / 1024.0);
        if (png)
            printf("preview: %s\n", png);
        return;
    }
    json_t *o = json_object();
    json_object_set_new(o, "exr", json_string(exr));
    json_object_set_new(o, "png", png ? json_string(png) : json_null());
    json_object_set_new(o, "width", json_integer(skin_render_width(r)));
    json_object_set_new(o, "height", json_integer(skin_render_height(r)));
    json_object_set_new(o, "spp", json_integer(s->spp));
    json_object_set_new(o, "seed", json_integer((json_int_t)skin_render_seed(r)));
    json_object_set_new(o, "mode", json_string(mode));
    json_object_set_new(o, "estimator", json_string(skin_render_estimator_name(r)));
    json_object_set_new(o, "seconds", json_real(s->seconds));
    json_object_set_new(o, "build_seconds", json_real(s->build_seconds));
    json_object_set_new(o, "samples", json_integer((json_int_t)s->stats.paths));
    json_object_set_new(o, "samples_per_second", json_real(samples / s->seconds));
    json_object_set_new(o, "real_collisions", json_integer((json_int_t)s->stats.tracking.real_collisions));
    json_object_set_new(o, "null_collisions", json_integer((json_int_t)s->stats.tracking.null_collisions));
    json_object_set_new(o, "lookups", json_integer((json_int_t)s->stats.tracking.lookups));
    json_object_set_new(o, "lookup_casts", json_integer((json_int_t)s->stats.tracking.casts));
    json_object_set_new(o, "collisions_per_second", json_real(collisions / s->seconds));
    json_object_set_new(o, "volume_events", json_integer((json_int_t)s->stats.volume_events));
    json_object_set_new(o, "surface_events", json_integer((json_int_t)s->stats.surface_events));
    json_object_set_new(o, "rays", json_integer((json_int_t)s->stats.rays));
    json_object_set_new(o, "leaks", json_integer((json_int_t)s->stats.leaks));
    json_object_set_new(o, "folded_triangles", json_integer(s->folded_triangles));
    json_object_set_new(o, "interrupted", json_boolean(s->interrupted));
    json_object_set_new(o, "time_limited", json_boolean(s->time_limited));
    json_object_set_new(o, "peak_rss_mib", json_real((double)ru.ru_maxrss / 1024.0));
    skin_json_emit(cli, o);
}

static int run_render(skin_cli_t *cli, int argc, char **argv)
{
    skin_render_options_t opt = skin_render_options_default();
    const char *out = NULL, *png_opt = NULL, *crop_text = NULL, *estimator = NULL, *nee = NULL, *guide = NULL, *mode = NULL, *majorant = NULL;
    long long spp = LLONG_MIN, seed = -1, threads = 0, max_depth = 0; /* spp LLONG_MIN: not given */
    double time_limit = 0.0, exposure = 0.0, max_memory_gb = 8.0;
    int seen_exposure = 0, no_png = 0;
    const skin_option_t options[] = {
        {"-o", SKIN_OPT_STRING, &out, NULL},
        {"--output", SKIN_OPT_STRING, &out, NULL},
        {"--png", SKIN_OPT_STRING, &png_opt, NULL},
        {"--no-png", SKIN_OPT_FLAG, &no_png, NULL},
        {"--spp", SKIN_OPT_INT, &spp, NULL},
        {"--seed", SKIN_OPT_INT, &seed, NULL},
        {"--threads", SKIN_OPT_INT, &threads, NULL},
        {"--estimator", SKIN_OPT_STRING, &estimator, NULL},
        {"--nee", SKIN_OPT_STRING, &nee, NULL},
        {"--guide", SKIN_OPT_STRING, &guide, NULL},
        {"--crop", SKIN_OPT_STRING, &crop_text, NULL},
        {"--time-limit", SKIN_OPT_DOUBLE, &time_limit, NULL},
        {"--exposure", SKIN_OPT_DOUBLE, &exposure, &seen_exposure},
        {"--max-depth", SKIN_OPT_INT, &max_depth, NULL},
        {"--allow-open", SKIN_OPT_FLAG, &opt.allow_open, NULL},
        {"--mode", SKIN_OPT_STRING, &mode, NULL},
        {"--majorant", SKIN_OPT_STRING, &majorant, NULL},
        {"--max-memory-gb", SKIN_OPT_DOUBLE, &max_memory_gb, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    const char *positional[1];
    int npos = 0;
    skin_result_t res = skin_cli_parse(cli, options, argc, argv, positional, 1, &npos);
    if (res == SKIN_OK && npos != 1)
        res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "render: expected one scene file (see 'skinvdb help render')");
    if (res == SKIN_OK && !out)
        res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: required (the output EXR)");
    if (res == SKIN_OK && spp != LLONG_MIN && (spp < 1 || spp > 1000000))
        res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--spp: %lld is not in 1..1000000", spp);
    if (res == SKIN_OK && (threads < 0 || threads > 1024))
        res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--threads: %lld is not in 0..1024", threads);
    if (res == SKIN_OK && (max_depth < 0 || max_depth > 100000))
        res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--max-depth: %lld is not in 0..100000", max_depth);
    if (res == SKIN_OK && !(time_limit >= 0.0 && time_limit < 1e9))
        res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--time-limit: %g is not a number of seconds", time_limit);
    if (res == SKIN_OK && !(max_memory_gb > 0.0 && max_memory_gb <= 1e6))
        res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--max-memory-gb: %g is not a positive size", max_memory_gb);
    if (res == SKIN_OK && !(exposure > -100.0 && exposure < 100.0))
        res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--exposure: %g is not a number of stops", exposure);
    if (res == SKIN_OK && nee) {
        if (strcmp(nee, "volume") == 0)
            opt.nee = SKIN_NEE_VOLUME;
        else if (strcmp(nee, "surface") == 0)
            opt.nee = SKIN_NEE_SURFACE;
        else
            res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--nee: '%s' is not volume or surface", nee);
    }
    if (res == SKIN_OK && guide) {
        if (strcmp(guide, "dwivedi") == 0)
            opt.guide = SKIN_GUIDE_DWIVEDI;
        else if (strcmp(guide, "off") == 0)
            opt.guide = SKIN_GUIDE_OFF;
        else
            res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--guide: '%s' is not dwivedi or off", guide);
    }
    if (res == SKIN_OK && estimator) {
        if (strcmp(estimator, "spectral") == 0)
            opt.estimator = SKIN_ESTIMATOR_SPECTRAL;
        else if (strcmp(estimator, "per-channel") == 0)
            opt.estimator = SKIN_ESTIMATOR_PER_CHANNEL;
        else if (strcmp(estimator, "hero") == 0)
            opt.estimator = SKIN_ESTIMATOR_HERO;
        else if (strcmp(estimator, "chromatic") == 0)
            opt.estimator = SKIN_ESTIMATOR_CHROMATIC;
        else
            res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--estimator: '%s' is not spectral, per-channel, hero or chromatic", estimator);
    }
    skin_medium_mode_t mode_value = SKIN_MODE_HOMOGENEOUS;
    if (res == SKIN_OK && mode) {
        if (strcmp(mode, "homogeneous") == 0)
            mode_value = SKIN_MODE_HOMOGENEOUS;
        else if (strcmp(mode, "uv") == 0)
            mode_value = SKIN_MODE_UV;
        else if (strcmp(mode, "voxel") == 0)
            mode_value = SKIN_MODE_VOXEL;
        else
            res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--mode: '%s' is not homogeneous, uv or voxel", mode);
    }
    if (res == SKIN_OK && majorant && strcmp(majorant, "local") != 0 && strcmp(majorant, "global") != 0)
        res = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--majorant: '%s' is not local or global", majorant);
    if (res != SKIN_OK)
        return skin_cli_fail(cli, res);
    opt.spp = spp > 0 ? (int)spp : 0;
    opt.seed = seed;
    opt.threads = (int)threads;
    opt.time_limit = time_limit;
    opt.max_depth = (int)max_depth;

    skin_scene_desc_t scene;
    if ((res = skin_scene_load(&cli->ctx, positional[0], &scene)) != SKIN_OK)
        return skin_cli_fail(cli, res);
    for (int i = 0; i < scene.object_count; ++i)
        scene.objects[i].allow_open |= opt.allow_open;
    if (majorant)
        scene.integrator.global_majorant = strcmp(majorant, "global") == 0;
    if (mode && (res = skin_scene_set_mode(&cli->ctx, &scene, mode_value)) != SKIN_OK) {
        skin_scene_desc_destroy(&scene);
        return skin_cli_fail(cli, res);
    }
    skin_render_t *r = NULL;
    skin_film_t *film = NULL;
    skin_film_crop_t crop = {0, 0, scene.camera.width_px, scene.camera.height_px};
    if (crop_text)
        res = parse_crop(cli, crop_text, scene.camera.width_px, scene.camera.height_px, &crop);
    /* Refuse up front what the film alone would not fit, before meshes and grids load. */
    double film_bytes = skin_film_estimate_bytes(&crop);
    if (res == SKIN_OK && film_bytes > max_memory_gb * 1e9)
        res = skin_error(&cli->ctx, SKIN_ERR_BAD_VALUE,
                         "%s: a %d x %d film needs about %.1f GB, over --max-memory-gb %g (crop it, or raise the limit)",
                         positional[0], crop.x1 - crop.x0, crop.y1 - crop.y0, film_bytes / 1e9, max_memory_gb);
    if (res == SKIN_OK)
        res = skin_render_create(&cli->ctx, &scene, &opt, &r);
    if (res == SKIN_OK)
        res = skin_film_create(&cli->ctx, scene.camera.width_px, scene.camera.height_px, &crop, &film);
    skin_render_summary_t summary;
    memset(&summary, 0, sizeof summary);
    if (res == SKIN_OK)
        res = skin_render_run(&cli->ctx, r, film, &summary);
    char png_path[4096];
    const char *png = NULL;
    if (!no_png) {
        if (png_opt)
            png = png_opt;
        else {
            default_png_path(out, png_path, sizeof png_path);
            png = png_path;
        }
    }
    const char *mode_text = mode_name(&scene);
    if (res == SKIN_OK) {
        skin_film_meta_t meta;
        skin_film_meta_init(&meta);
        skin_film_meta_set_seed(&meta, skin_render_seed(r));
        snprintf(meta.scene, sizeof meta.scene, "%s", positional[0]);
        snprintf(meta.mode, sizeof meta.mode, "%s", mode_text);
        snprintf(meta.estimator, sizeof meta.estimator, "%s", skin_render_estimator_name(r));
        meta.render_seconds = summary.seconds;
        meta.half = scene.film.half;
        double stops = seen_exposure ? exposure : scene.film.exposure;
        res = skin_film_write(&cli->ctx, film, out, png, (float)stops, &meta);
    }
    if (res == SKIN_OK) {
        if (summary.interrupted)
            skin_note(&cli->ctx, "interrupted: saved %s with %d complete passes", out, summary.spp);
        if (summary.stats.leaks)
            skin_note(&cli->ctx, "%llu paths left a medium without a boundary (open or self-intersecting mesh?)",
                      (unsigned long long)summary.stats.leaks);
        emit_summary(cli, out, png, r, &summary, mode_text);
    }
    skin_film_destroy(&film);
    skin_render_destroy(&r);
    skin_scene_desc_destroy(&scene);
    if (res != SKIN_OK)
        return skin_cli_fail(cli, res);
    return summary.interrupted ? 1 : 0;
}

const skin_command_t skin_cmd_render = {
    "render",
    "path trace a scene (scene.json) into an EXR with AOVs and a PNG preview",
    "usage: skinvdb render SCENE.json -o OUT.exr [options] [--json]\n"
    "\n"
    "Renders the scene with the volumetric path tracer: the skin's rough dielectric\n"
    "surface, epidermis and dermis as participating media (free flights by spectral\n"
    "tracking, or one channel per path), next-event estimation with MIS at surfaces and,\n"
    "through the skin's rough surface, from the volume vertices inside it.\n"
    "Writes OUT.exr (linear float: R,G,B beauty; AOVs subsurface.*, specular.*,\n"
    "variance.* (of the pixel mean), normal.*, depth.Z; metadata spp, seed, scene, mode,\n"
    "estimator, render time) and a PNG preview (sRGB) next to it. Scene keys: scenes/README.md.\n"
    "\n"
    "  -o, --output OUT.exr   the EXR to write (written to a temporary, then renamed)\n"
    "  --png PATH             the preview (default: OUT with .png); --no-png: none\n"
    "  --spp N                samples per pixel (default: the scene's integrator.spp)\n"
    "  --seed S               seed (default: the scene's); same seed → bit-identical image\n"
    "                         for any --threads\n"
    "  --estimator E          chromatic (default: a channel per flight by throughput x\n"
    "                         albedo, mixture weights; in voxel and uv media delta tracking\n"
    "                         on that channel's own majorant), spectral (spectral tracking),\n"
    "                         per-channel (one channel per path) or hero (one hero channel's\n"
    "                         free flights, all channels weighted by spectral MIS)\n"
    "  --nee N                volume (default: lights are also sampled from inside the skin,\n"
    "                         through an exit sampled from the light's side) or surface (at\n"
    "                         surface vertices only: the estimator before volume NEE)\n"
    "  --guide G              dwivedi (default: with the chromatic estimator, half the\n"
    "                         scatterings in homogeneous layers aim at the surface, with\n"
    "                         longer flights that way; MIS with phase sampling) or off\n"
    "  --threads N            worker threads (default: all cores)\n"
    "  --crop x0,y0,x1,y1     render only this window of the frame (pixels, x1/y1 exclusive);\n"
    "                         crops of one frame join with 'skinvdb merge'\n"
    "  --max-memory-gb M      refuse a resolution (crop) whose film would need more than M GB (default 8)\n"
    "  --time-limit S         stop at the first pass boundary after S seconds; the EXR records\n"
    "                         the spp reached\n"
    "  --exposure E           preview exposure in stops (default: the scene's film.exposure)\n"
    "  --max-depth N          cap the path length (default: none; Russian roulette ends paths)\n"
    "  --allow-open           accept skin meshes that are not closed\n"
    "  --mode M               homogeneous, uv or voxel for every skin object (each needs its\n"
    "                         keys: voxel reads `volume`, a .nvdb from 'skinvdb voxelize';\n"
    "                         uv reads `coefficients`, an EXR, through the mesh UVs)\n"
    "  --majorant M           local (default: per-block majorants in voxel mode, per layer\n"
    "                         in uv mode) or global\n"
    "  --json                 summary on stdout: spp, seconds, samples/s, collisions, rays,\n"
    "                         lookups, lookup_casts (uv mode's ray casts), peak_rss_mib, ...\n"
    "\n"
    "Ctrl-C saves the image rendered so far (valid, its spp recorded) and exits with 1.\n"
    "\n"
    "example: skinvdb render scenes/sphere.json -o out/sphere.exr --spp 64\n",
    run_render,
};
