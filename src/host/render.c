/*
 * render.c — from a scene description to the kernel's data, and the tile/pass loop
 * (see render.h).
 *
 * Build: per object a mesh (file or procedural), scaled and translated, checked closed
 * for skin; per skin object the inner surface offset inwards by thickness_mm / unit_mm
 * scene units, both attached to one Embree scene (geomIDs index kd.geoms); media from
 * the biophysical model in mm⁻¹ × unit_mm (per scene unit); the interface in radiance
 * mode (camera paths). uv mode keeps homogeneous mode's geometry (outer and inner meshes,
 * layers crossed at the inner one) with one UV medium per layer over a uv volume (its own
 * boundary scenes on the same device, the coefficient texture). Run: passes of one sample per pixel, tiles handed out
 * dynamically to OpenMP threads, per-thread statistics, progress per tile.
 */
#define _POSIX_C_SOURCE 200809L /* sched_yield */
#include "skin/render.h"

#include <math.h>
#include <omp.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "skin/bio.h"
#include "skin/image.h"
#include "skin/light_set.h"
#include "skin/progress.h"
#include "skin/shapes.h"
#include "skin/uv_volume.h"
#include "skin/voxel_volume.h"

struct skin_render {
    RTCDevice device;
    RTCScene scene;
    skin_mesh_t *meshes;            /* [mesh_count]: outer, inner, context meshes */
    int mesh_count;
    skin_kernel_geom_t *geoms;      /* [geom_count], by geomID */
    int geom_count;
    skin_kernel_object_t *objects;  /* [object_count] */
    int object_count;
    skin_light_set_host_t *lights;
    skin_image_t *normal_maps;      /* [object_count], RGB; empty where an object has none */
    skin_nvdb_grids_t **grids;      /* [object_count], voxel mode: the loaded .nvdb (else NULL) */
    skin_voxel_volume_t **volumes;  /* [object_count], voxel mode: majorant blocks, constants */
    skin_uv_volume_t **uv_volumes;  /* [object_count], uv mode: boundary scenes, texture (else NULL) */
    skin_kernel_data_t kd;
    int spp;
    uint64_t seed;
    int threads;
    double time_limit;
    int first_pass;                 /* sample index of the next run's first pass (skin_render_set_passes) */
    double build_seconds;
    uint32_t folded;
};

skin_render_options_t skin_render_options_default(void)
{
    skin_render_options_t o;
    memset(&o, 0, sizeof o);
    o.seed = -1;
    o.estimator = -1;
    o.nee = -1;
    o.guide = -1;
    return o;
}

/* ---------------------------------------------------------------- meshes */

static skin_result_t object_mesh(skin_context_t *ctx, const skin_scene_desc_t *scene, int index, skin_mesh_t *mesh)
{
    const skin_object_desc_t *o = &scene->objects[index];
    skin_result_t r;
    switch (o->shape) {
    case SKIN_SHAPE_SPHERE: r = skin_shape_sphere(ctx, o->center, o->radius, o->subdivisions, mesh); break;
    case SKIN_SHAPE_BOX: r = skin_shape_box(ctx, o->box_min, o->box_max, mesh); break;
    case SKIN_SHAPE_MESH:
    default: {
        skin_mesh_report_t report;
        unsigned flags = o->type == SKIN_OBJECT_SKIN ? SKIN_MESH_DEFAULT : SKIN_MESH_ALLOW_NO_UVS;
        r = skin_mesh_load(ctx, o->mesh, flags, mesh, &report);
        char line[512];
        if (r == SKIN_OK && skin_mesh_report_format(&report, o->mesh, line, sizeof line))
            skin_note(ctx, "%s", line);
        break;
    }
    }
    if (r != SKIN_OK)
        return r;
    for (uint32_t v = 0; v < mesh->vertex_count; ++v) {
        skin_vec3_t p = mesh->positions[v];
        mesh->positions[v] = skin_vec3((float)(p.x * o->scale + o->translate[0]), (float)(p.y * o->scale + o->translate[1]),
                                       (float)(p.z * o->scale + o->translate[2]));
    }
    mesh->bbox_min = skin_vec3((float)(mesh->bbox_min.x * o->scale + o->translate[0]),
                               (float)(mesh->bbox_min.y * o->scale + o->translate[1]),
                               (float)(mesh->bbox_min.z * o->scale + o->translate[2]));
    mesh->bbox_max = skin_vec3((float)(mesh->bbox_max.x * o->scale + o->translate[0]),
                               (float)(mesh->bbox_max.y * o->scale + o->translate[1]),
                               (float)(mesh->bbox_max.z * o->scale + o->translate[2]));
    if (o->type == SKIN_OBJECT_SKIN) {
        char name[SKIN_SCENE_PATH_MAX + 32];
        snprintf(name, sizeof name, "%s", o->shape == SKIN_SHAPE_MESH ? o->mesh : "objects[]");
        r = skin_mesh_check_closed(ctx, name, mesh, o->allow_open);
    }
    return r;
}

static skin_result_t attach(skin_context_t *ctx, skin_render_t *r, const skin_mesh_t *mesh, skin_geom_kind_t kind,
                            int object)
{
    RTCGeometry g = rtcNewGeometry(r->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *v = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                       mesh->vertex_count);
    unsigned *idx = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                            mesh->triangle_count);
    if (!v || !idx) {
        rtcReleaseGeometry(g);
        return skin_error(ctx, SKIN_ERR_NOMEM, "embree: cannot allocate geometry buffers");
    }
    for (uint32_t i = 0; i < mesh->vertex_count; ++i) {
        v[3 * i] = mesh->positions[i].x;
        v[3 * i + 1] = mesh->positions[i].y;
        v[3 * i + 2] = mesh->positions[i].z;
    }
    memcpy(idx, mesh->triangles, sizeof(unsigned) * 3 * mesh->triangle_count);
    rtcCommitGeometry(g);
    unsigned id = rtcAttachGeometry(r->scene, g);
    rtcReleaseGeometry(g);
    skin_kernel_geom_t *kg = &r->geoms[id];
    kg->kind = kind;
    kg->object = object;
    kg->mesh = mesh;
    r->geom_count = (int)id + 1;
    return SKIN_OK;
}

/* ---------------------------------------------------------------- objects */

static skin_rgb_t rgb_scaled(const double *v, double s)
{
    return skin_rgb((float)(v[0] * s), (float)(v[1] * s), (float)(v[2] * s));
}

static skin_result_t build_skin_media(skin_context_t *ctx, const skin_scene_desc_t *scene, int index,
                                      skin_kernel_object_t *ko)
{
    const skin_object_desc_t *o = &scene->objects[index];
    skin_bio_params_t bp = {o->melanin, o->blend, o->hemoglobin, o->oxygenation, o->g};
    skin_bio_optics_t optics;
    skin_result_t r = skin_bio_compute(ctx, &bp, &optics);
    if (r != SKIN_OK)
        return skin_error(ctx, r, "%s: objects[%d]: %s", scene->path, index, ctx->message);
    for (int c = 0; c < 3; ++c) {
        if (!isnan(o->mu_a_epidermis[c]))
            optics.mu_a_epidermis[c] = o->mu_a_epidermis[c];
        if (!isnan(o->mu_s_epidermis[c]))
            optics.mu_s_epidermis[c] = o->mu_s_epidermis[c];
        if (!isnan(o->mu_a_dermis[c]))
            optics.mu_a_dermis[c] = o->mu_a_dermis[c];
        if (!isnan(o->mu_s_dermis[c]))
            optics.mu_s_dermis[c] = o->mu_s_dermis[c];
    }
    skin_medium_init_homogeneous(&ko->layer[SKIN_LAYER_EPIDERMIS], rgb_scaled(optics.mu_a_epidermis, scene->unit_mm),
                                 rgb_scaled(optics.mu_s_epidermis, scene->unit_mm), (float)o->g);
    skin_medium_init_homogeneous(&ko->layer[SKIN_LAYER_DERMIS], rgb_scaled(optics.mu_a_dermis, scene->unit_mm),
                                 rgb_scaled(optics.mu_s_dermis, scene->unit_mm), (float)o->g);
    for (int l = 0; l < 2; ++l) {
        const char *why = skin_medium_commit(&ko->layer[l]);
        if (why)
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: objects[%d]: %s", scene->path, index, why);
    }
    return SKIN_OK;
}

/* The object's tangent-space normal map as linear RGB (8-bit maps store (n + 1) / 2, not sRGB). */
static skin_result_t load_normal_map(skin_context_t *ctx, skin_render_t *r, const skin_scene_desc_t *scene, int i)
{
    const char *path = scene->objects[i].normal_map;
    if (!path[0])
        return SKIN_OK;
    skin_image_t *img = &r->normal_maps[i];
    skin_result_t res = skin_image_read(ctx, path, SKIN_IMAGE_READ_LINEAR, img);
    if (res != SKIN_OK)
        return res;
    if (img->channels < 3)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: a normal map needs 3 channels, has %d", path, img->channels);
    size_t first = 0;
    if (skin_image_count_nonfinite(img, &first))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: non-finite texel values (first at value %zu)", path, first);
    if (img->channels > 3) { /* keep R, G, B */
        for (size_t p = 0; p < (size_t)img->width * (size_t)img->height; ++p)
            for (int c = 0; c < 3; ++c)
                img->pixels[3 * p + (size_t)c] = img->pixels[(size_t)img->channels * p + (size_t)c];
    }
    r->objects[i].normal_map = img->pixels;
    r->objects[i].normal_map_width = img->width;
    r->objects[i].normal_map_height = img->height;
    return SKIN_OK;
}

/* Voxel mode: the object's .nvdb grids (validated on load) as one VOXEL medium. The
 * outer mesh stays the interface; inside, the sdf grid decides the layer. */
static skin_result_t build_voxel_medium(skin_context_t *ctx, skin_render_t *r, const skin_scene_desc_t *scene, int i)
{
    const skin_object_desc_t *o = &scene->objects[i];
    skin_result_t res = skin_nvdb_load(ctx, o->volume, &r->grids[i]);
    if (res != SKIN_OK)
        return res;
    skin_voxel_params_t vp = skin_voxel_params_default();
    vp.unit_mm = scene->unit_mm;
    vp.thickness_mm = o->thickness_mm;
    vp.oxygenation = o->oxygenation;
    vp.g = o->g;
    if ((res = skin_voxel_volume_create(ctx, o->volume, r->grids[i], &vp, &r->volumes[i])) != SKIN_OK)
        return res;
    skin_kernel_object_t *ko = &r->objects[i];
    skin_medium_init_voxel(&ko->volume, r->volumes[i]);
    ko->volume.global_majorant = scene->integrator.global_majorant;
    const char *why = skin_medium_commit(&ko->volume);
    if (why)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %s", o->volume, why);
    ko->voxel = 1;
    return SKIN_OK;
}

/* uv mode: the coefficient texture read through the outer and inner meshes' UVs, one UV
 * medium per layer (the integrator switches layers at the inner mesh as in homogeneous mode). */
static skin_result_t build_uv_media(skin_context_t *ctx, skin_render_t *r, const skin_scene_desc_t *scene, int i,
                                    const skin_mesh_t *outer, const skin_mesh_t *inner)
{
    const skin_object_desc_t *o = &scene->objects[i];
    skin_image_t texture;
    memset(&texture, 0, sizeof texture);
    skin_result_t res = skin_image_read(ctx, o->coefficients, SKIN_IMAGE_READ_LINEAR, &texture);
    if (res != SKIN_OK)
        return res;
    skin_uv_params_t up = skin_uv_params_default();
    up.unit_mm = scene->unit_mm;
    up.dermis_depth_mm = o->dermis_depth_mm;
    up.thickness_mm = o->thickness_mm;
    up.oxygenation = o->oxygenation;
    up.g = o->g;
    res = skin_uv_volume_create(ctx, r->device, o->coefficients, outer, inner, &texture, &up, &r->uv_volumes[i]);
    skin_image_destroy(&texture);
    if (res != SKIN_OK)
        return res;
    skin_kernel_object_t *ko = &r->objects[i];
    for (int l = 0; l < 2; ++l) {
        skin_medium_init_uv(&ko->layer[l], r->uv_volumes[i], l);
        ko->layer[l].global_majorant = scene->integrator.global_majorant;
        const char *why = skin_medium_commit(&ko->layer[l]);
        if (why)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %s", o->coefficients, why);
    }
    return SKIN_OK;
}

static skin_result_t build_objects(skin_context_t *ctx, skin_render_t *r, const skin_scene_desc_t *scene)
{
    int n = scene->object_count;
    r->objects = calloc((size_t)(n ? n : 1), sizeof *r->objects);
    r->meshes = calloc((size_t)(2 * n + 1), sizeof *r->meshes);
    r->geoms = calloc((size_t)(2 * n + 1), sizeof *r->geoms);
    r->normal_maps = calloc((size_t)(n ? n : 1), sizeof *r->normal_maps);
    r->grids = calloc((size_t)(n ? n : 1), sizeof *r->grids);
    r->volumes = calloc((size_t)(n ? n : 1), sizeof *r->volumes);
    r->uv_volumes = calloc((size_t)(n ? n : 1), sizeof *r->uv_volumes);
    if (!r->objects || !r->meshes || !r->geoms || !r->normal_maps || !r->grids || !r->volumes || !r->uv_volumes)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", scene->path);
    r->object_count = n;
    for (int i = 0; i < n; ++i) {
        const skin_object_desc_t *o = &scene->objects[i];
        skin_kernel_object_t *ko = &r->objects[i];
        skin_mesh_t *outer = &r->meshes[r->mesh_count++];
        skin_result_t res = object_mesh(ctx, scene, i, outer);
        if (res != SKIN_OK)
            return res;
        switch (o->type) {
        case SKIN_OBJECT_SKIN: {
            ko->kind = SKIN_GEOM_SKIN_OUTER;
            ko->interface = skin_interface_make((skin_microfacet_distribution_t)o->distribution, (float)o->roughness,
                                                (float)o->ior, 1.0f, SKIN_INTERFACE_RADIANCE);
            if ((res = build_skin_media(ctx, scene, i, ko)) != SKIN_OK ||
                (res = load_normal_map(ctx, r, scene, i)) != SKIN_OK)
                return res;
            if (o->mode == SKIN_MODE_VOXEL) {
                if ((res = build_voxel_medium(ctx, r, scene, i)) != SKIN_OK ||
                    (res = attach(ctx, r, outer, SKIN_GEOM_SKIN_OUTER, i)) != SKIN_OK)
                    return res;
                break;
            }
            skin_mesh_t *inner = &r->meshes[r->mesh_count++];
            uint32_t folded = 0;
            res = skin_mesh_offset(ctx, outer, (float)(o->thickness_mm / scene->unit_mm), inner, &folded);
            if (res != SKIN_OK)
                return res;
            r->folded += folded;
            if ((res = attach(ctx, r, outer, SKIN_GEOM_SKIN_OUTER, i)) != SKIN_OK ||
                (res = attach(ctx, r, inner, SKIN_GEOM_SKIN_INNER, i)) != SKIN_OK)
                return res;
            if (o->mode == SKIN_MODE_UV && (res = build_uv_media(ctx, r, scene, i, outer, inner)) != SKIN_OK)
                return res;
            break;
        }
        case SKIN_OBJECT_DIELECTRIC:
            ko->kind = SKIN_GEOM_DIELECTRIC;
            ko->interface = skin_interface_make((skin_microfacet_distribution_t)o->distribution, (float)o->roughness,
                                                (float)o->ior, 1.0f, SKIN_INTERFACE_RADIANCE);
            if ((res = attach(ctx, r, outer, SKIN_GEOM_DIELECTRIC, i)) != SKIN_OK)
                return res;
            break;
        case SKIN_OBJECT_DIFFUSE:
        default:
            ko->kind = SKIN_GEOM_DIFFUSE;
            ko->albedo = rgb_scaled(o->albedo, 1.0);
            if ((res = attach(ctx, r, outer, SKIN_GEOM_DIFFUSE, i)) != SKIN_OK)
                return res;
            break;
        }
    }
    return SKIN_OK;
}

/* Scene bounds of all meshes (for the ray epsilon and light selection). */
static void scene_bounds(const skin_render_t *r, skin_vec3_t *lo, skin_vec3_t *hi)
{
    *lo = skin_vec3(INFINITY, INFINITY, INFINITY);
    *hi = skin_vec3(-INFINITY, -INFINITY, -INFINITY);
    for (int i = 0; i < r->mesh_count; ++i) {
        const skin_mesh_t *m = &r->meshes[i];
        *lo = skin_vec3(fminf(lo->x, m->bbox_min.x), fminf(lo->y, m->bbox_min.y), fminf(lo->z, m->bbox_min.z));
        *hi = skin_vec3(fmaxf(hi->x, m->bbox_max.x), fmaxf(hi->y, m->bbox_max.y), fmaxf(hi->z, m->bbox_max.z));
    }
    if (r->mesh_count == 0) {
        *lo = skin_vec3(-1.0f, -1.0f, -1.0f);
        *hi = skin_vec3(1.0f, 1.0f, 1.0f);
    }
}

/* ---------------------------------------------------------------- create */

static skin_result_t render_build(skin_context_t *ctx, skin_render_t *r, const skin_scene_desc_t *scene,
                                  const skin_render_options_t *opt)
{
    r->device = rtcNewDevice(NULL);
    if (!r->device)
        return skin_error(ctx, SKIN_ERR_RUNTIME, "embree: cannot create a device (error %d)", rtcGetDeviceError(NULL));
    r->scene = rtcNewScene(r->device);
    rtcSetSceneFlags(r->scene, RTC_SCENE_FLAG_ROBUST);
    skin_result_t res = build_objects(ctx, r, scene);
    if (res != SKIN_OK)
        return res;
    rtcCommitScene(r->scene);
    if (rtcGetDeviceError(r->device) != RTC_ERROR_NONE)
        return skin_error(ctx, SKIN_ERR_RUNTIME, "embree: building the scene failed");

    skin_vec3_t lo, hi;
    scene_bounds(r, &lo, &hi);
    skin_vec3_t center = skin_vec3_scale(skin_vec3_add(lo, hi), 0.5f);
    float diagonal = skin_vec3_length(skin_vec3_sub(hi, lo));
    skin_light_set_options_t lopt = {SKIN_LIGHT_SELECT_POWER, center, fmaxf(0.5f * diagonal, 1e-6f)};
    if ((res = skin_light_set_build(ctx, scene->lights, scene->light_count, &lopt, &r->lights)) != SKIN_OK)
        return res;
    if (scene->light_count == 0)
        skin_note(ctx, "%s: no lights: the image will be black", scene->path);
    if (r->folded)
        skin_note(ctx, "%s: the inner surface folds over at %u triangles (sharp creases thinner than the epidermis)",
                  scene->path, r->folded);

    const skin_camera_desc_t *c = &scene->camera;
    skin_kernel_data_t *kd = &r->kd;
    kd->scene = r->scene;
    kd->geoms = r->geoms;
    kd->geom_count = r->geom_count;
    kd->objects = r->objects;
    kd->object_count = r->object_count;
    kd->lights = &r->lights->set;
    kd->camera = skin_camera_make(c->type == SKIN_CAMERA_ORTHOGRAPHIC,
                                  skin_vec3((float)c->from[0], (float)c->from[1], (float)c->from[2]),
                                  skin_vec3((float)c->to[0], (float)c->to[1], (float)c->to[2]),
                                  skin_vec3((float)c->up[0], (float)c->up[1], (float)c->up[2]), (float)c->fov_deg,
                                  (float)c->width, c->width_px, c->height_px);
    const skin_integrator_desc_t *in = &scene->integrator;
    int estimator = opt->estimator >= 0 ? opt->estimator : (int)in->estimator;
    kd->settings.estimator = estimator;
    kd->settings.nee = opt->nee >= 0 ? opt->nee : (int)in->nee;
    kd->settings.guide = opt->guide >= 0 ? opt->guide : (int)in->guide;
    kd->settings.rr_depth = in->rr_depth;
    kd->settings.max_depth = opt->max_depth > 0 ? opt->max_depth : in->max_depth;
    /* Far below the epidermis (a fraction of t) and above float noise at the scene's scale. */
    float min_thickness = INFINITY;
    for (int i = 0; i < scene->object_count; ++i)
        if (scene->objects[i].type == SKIN_OBJECT_SKIN)
            min_thickness = fminf(min_thickness, (float)(scene->objects[i].thickness_mm / scene->unit_mm));
    float extent = fmaxf(fmaxf(fabsf(lo.x), fabsf(hi.x)), fmaxf(fmaxf(fabsf(lo.y), fabsf(hi.y)),
                                                                fmaxf(fabsf(lo.z), fabsf(hi.z))));
    kd->settings.ray_epsilon = fminf(fmaxf(4e-6f * extent, 1e-7f * diagonal), 0.02f * min_thickness);
    if (!(kd->settings.ray_epsilon > 0.0f))
        kd->settings.ray_epsilon = 1e-5f;

    r->spp = opt->spp > 0 ? opt->spp : in->spp;
    r->seed = opt->seed >= 0 ? (uint64_t)opt->seed : in->seed;
    r->threads = opt->threads > 0 ? opt->threads : omp_get_num_procs();
    r->time_limit = opt->time_limit;
    return SKIN_OK;
}

skin_result_t skin_render_create(skin_context_t *ctx, const skin_scene_desc_t *scene,
                                 const skin_render_options_t *options, skin_render_t **out)
{
    *out = NULL;
    skin_render_options_t defaults = skin_render_options_default();
    if (!options)
        options = &defaults;
    skin_render_t *r = calloc(1, sizeof *r);
    if (!r)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", scene->path);
    double t0 = skin_seconds();
    skin_result_t res = render_build(ctx, r, scene, options);
    if (res != SKIN_OK) {
        skin_render_destroy(&r);
        return res;
    }
    r->build_seconds = skin_seconds() - t0;
    *out = r;
    return SKIN_OK;
}

void skin_render_destroy(skin_render_t **handle)
{
    if (!handle || !*handle)
        return;
    skin_render_t *r = *handle;
    for (int i = 0; r->uv_volumes && i < r->object_count; ++i)
        skin_uv_volume_destroy(&r->uv_volumes[i]);
    free(r->uv_volumes);
    if (r->scene)
        rtcReleaseScene(r->scene);
    if (r->device)
        rtcReleaseDevice(r->device);
    for (int i = 0; i < r->mesh_count; ++i)
        skin_mesh_destroy(&r->meshes[i]);
    free(r->meshes);
    free(r->geoms);
    free(r->objects);
    for (int i = 0; r->normal_maps && i < r->object_count; ++i)
        skin_image_destroy(&r->normal_maps[i]);
    for (int i = 0; r->volumes && i < r->object_count; ++i) {
        skin_voxel_volume_destroy(&r->volumes[i]);
        skin_nvdb_grids_destroy(&r->grids[i]);
    }
    free(r->volumes);
    free(r->grids);
    free(r->normal_maps);
    skin_light_set_destroy(&r->lights);
    free(r);
    *handle = NULL;
}

int skin_render_width(const skin_render_t *r) { return r->kd.camera.width_px; }
int skin_render_height(const skin_render_t *r) { return r->kd.camera.height_px; }
int skin_render_spp(const skin_render_t *r) { return r->spp; }
uint64_t skin_render_seed(const skin_render_t *r) { return r->seed; }
const char *skin_render_estimator_name(const skin_render_t *r)
{
    switch (r->kd.settings.estimator) {
    case SKIN_ESTIMATOR_PER_CHANNEL: return "per-channel";
    case SKIN_ESTIMATOR_HERO: return "hero";
    case SKIN_ESTIMATOR_SPECTRAL: return "spectral";
    default: return "chromatic";
    }
}

/* ---------------------------------------------------------------- run */

void skin_render_set_passes(skin_render_t *r, int first_pass, int count, double time_limit)
{
    r->first_pass = first_pass > 0 ? first_pass : 0;
    r->spp = count > 0 ? count : 1;
    r->time_limit = time_limit > 0.0 ? time_limit : 0.0;
}

static void stats_add(skin_render_stats_t *dst, const skin_render_stats_t *src)
{
    dst->tracking.real_collisions += src->tracking.real_collisions;
    dst->tracking.null_collisions += src->tracking.null_collisions;
    dst->tracking.lookups += src->tracking.lookups;
    dst->tracking.segments += src->tracking.segments;
    dst->tracking.truncated += src->tracking.truncated;
    dst->tracking.casts += src->tracking.casts;
    dst->paths += src->paths;
    dst->surface_events += src->surface_events;
    dst->volume_events += src->volume_events;
    dst->rays += src->rays;
    dst->leaks += src->leaks;
}

/* One pass (sample index `pass`) over one tile. The counters are kept on this stack and
 * added to the thread's once per tile: the threads' records share cache lines, and counting
 * into them per ray cost 7 % of a render in false sharing. */
static void render_tile(const skin_render_t *r, skin_film_t *film, const skin_film_tile_t *tile, int pass,
                        skin_render_stats_t *thread_stats)
{
    skin_render_stats_t tile_stats, *stats = &tile_stats;
    memset(stats, 0, sizeof *stats);
    int width = r->kd.camera.width_px;
    for (int y = tile->y0; y < tile->y1; ++y)
        for (int x = tile->x0; x < tile->x1; ++x) {
            skin_rng_t rng = skin_rng_make(r->seed, (uint64_t)y * (uint64_t)width + (uint64_t)x, (uint64_t)pass);
            float jx = skin_rng_uniform(&rng), jy = skin_rng_uniform(&rng);
            skin_film_sample_t s;
            skin_integrator_sample(&r->kd, (float)x + jx, (float)y + jy, &rng, stats, &s);
            skin_film_add_sample(film, x, y, &s);
        }
    stats_add(thread_stats, stats);
}

/* The shared state of a run's work queue: items are (pass, tile) in pass-major order. */
typedef struct render_queue {
    int next;              /* the next item to hand out */
    int stop;              /* 1: hand out nothing more */
    int interrupted, time_limited;
    double t0;             /* when the run started */
} render_queue_t;

/* The next item for a thread, or -1 (in a critical section: items leave in order, and a
 * pass is only begun when the interrupt and the time limit allow all of it). */
static int render_queue_take(skin_context_t *ctx, const skin_render_t *r, render_queue_t *q, int tiles)
{
    int item = -1;
#pragma omp critical(skin_render_queue)
    {
        if (!q->stop && q->next < r->spp * tiles) {
            int pass = q->next / tiles;
            if (skin_context_interrupted(ctx)) {
                q->interrupted = 1;
                q->stop = 1;
            } else if (q->next % tiles == 0 && pass > 0 && r->time_limit > 0.0) {
                double elapsed = skin_seconds() - q->t0;
                if (elapsed + elapsed / pass > r->time_limit) {
                    q->time_limited = 1;
                    q->stop = 1;
                }
            }
            if (!q->stop)
                item = q->next++;
        }
    }
    return item;
}

skin_result_t skin_render_run(skin_context_t *ctx, skin_render_t *r, skin_film_t *film,
                              skin_render_summary_t *summary)
{
    memset(summary, 0, sizeof *summary);
    summary->build_seconds = r->build_seconds;
    summary->folded_triangles = r->folded;
    int tiles = skin_film_tile_count(film);
    /* One parallel region for the whole run, its (pass, tile) items handed out in order:
     * a thread that finishes a pass's last tiles early goes on with the next pass instead of
     * spinning at a barrier (OpenMP's idle threads spin: 6 % of a render's CPU time went
     * there with a region per pass). A tile takes its passes in order, so the image is the
     * same for any thread count; no more threads than tiles. */
    int threads = r->threads < tiles ? r->threads : (tiles > 0 ? tiles : 1);
    skin_render_stats_t *per_thread = calloc((size_t)r->threads, sizeof *per_thread);
    _Atomic int *tile_pass = calloc(tiles > 0 ? (size_t)tiles : 1, sizeof *tile_pass);
    if (!per_thread || !tile_pass) {
        free(per_thread);
        free((void *)tile_pass);
        return skin_error(ctx, SKIN_ERR_NOMEM, "render: out of memory");
    }
    for (int t = 0; t < tiles; ++t)
        atomic_init(&tile_pass[t], 0);
    skin_progress_begin(ctx->progress, "render", (uint64_t)tiles * (uint64_t)r->spp);
    render_queue_t q = {0, 0, 0, 0, skin_seconds()};
#pragma omp parallel num_threads(threads)
    {
        skin_render_stats_t *stats = &per_thread[omp_get_thread_num()];
        for (int item; (item = render_queue_take(ctx, r, &q, tiles)) >= 0;) {
            int pass = item / tiles, t = item % tiles;
            /* the tile's previous pass may still be running on another thread (rare: only
             * when one tile outlasts all the others of a pass) */
            while (atomic_load_explicit(&tile_pass[t], memory_order_acquire) < pass)
                sched_yield();
            skin_film_tile_t tile;
            skin_film_tile(film, t, &tile);
            render_tile(r, film, &tile, r->first_pass + pass, stats);
            atomic_store_explicit(&tile_pass[t], pass + 1, memory_order_release);
            skin_progress_add(ctx->progress, 1);
        }
    }
    /* An interrupt mid-pass leaves that pass's remaining tiles out: their pixels keep one
     * sample fewer, which their per-pixel counts record; the run's spp is the full passes. */
    int done = tiles > 0 ? r->spp : 0;
    for (int t = 0; t < tiles; ++t) {
        int n = atomic_load(&tile_pass[t]);
        done = n < done ? n : done;
    }
    summary->interrupted = q.interrupted;
    summary->time_limited = q.time_limited;
    summary->seconds = skin_seconds() - q.t0;
    summary->spp = done;
    skin_progress_end(ctx->progress);
    for (int t = 0; t < r->threads; ++t)
        stats_add(&summary->stats, &per_thread[t]);
    free(per_thread);
    free((void *)tile_pass);
    return SKIN_OK;
}
