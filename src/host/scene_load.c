/*
 * scene_load.c — scene.json → a validated skin_scene_desc_t (SPEC §8, see scene.h;
 * every key is documented in scenes/README.md).
 *
 * A load reads the file (at most 16 MiB), parses it with jansson rejecting duplicate
 * keys, then walks the sections in order: top-level keys, camera, lights, objects,
 * integrator, film. Each JSON object is checked against its key table (scene_read.c):
 * keys another type owns or no type owns are errors, required keys must be present,
 * every value is type- and range-checked and stored. Checks that tie keys together
 * (from != to, up not parallel to the view, w x h <= 64 Mpx, exactly one shape,
 * box min < max, the file a medium mode needs) follow the table pass.
 *
 * Units are the file's: lengths in scene units, *_mm in millimetres, angles in degrees.
 * The one conversion is the directional light's direction, normalised. Referenced files
 * are resolved against the scene file's directory and checked to exist, never opened.
 * Invariant: on any error the output is zeroed and nothing stays allocated.
 */
#define _POSIX_C_SOURCE 200809L
#include "skin/scene.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "scene_read.h"
#include "skin/microfacet.h"

#define SCENE_FILE_MAX ((size_t)16 << 20)       /* bytes: larger files are refused unread */
#define SCENE_PIXELS_MAX ((long long)64 << 20) /* 64 Mpx: 8192 x 8192 */
#define SCENE_RES_MAX 16384
#define SCENE_COUNT(a) ((int)(sizeof(a) / sizeof((a)[0])))
#define SCENE_BIT(t) (1u << (t))
#define SCENE_ANY -INFINITY, INFINITY /* range of a key that takes any number */

/* Enum fields are filled as int through memcpy (scene_read.c). */
_Static_assert(sizeof(skin_camera_type_t) == sizeof(int), "enum fields are int-sized");
_Static_assert(sizeof(skin_medium_mode_t) == sizeof(int), "enum fields are int-sized");
_Static_assert(sizeof(skin_estimator_t) == sizeof(int), "enum fields are int-sized");
_Static_assert(sizeof(skin_nee_t) == sizeof(int), "enum fields are int-sized");
_Static_assert(sizeof(skin_guide_mode_t) == sizeof(int), "enum fields are int-sized");
_Static_assert(SKIN_MICROFACET_BECKMANN == 0 && SKIN_MICROFACET_GGX == 1, "distribution words follow the enum");

/* ---------------------------------------------------------------- words */

static const char *const scene_camera_types[] = {"perspective", "orthographic", NULL};
static const char *const scene_light_types[] = {"background", "environment", "directional", "point", NULL};
static const char *const scene_object_types[] = {"skin", "diffuse", "dielectric", NULL};
static const char *const scene_shape_words[] = {"mesh", "sphere", "box", NULL};
static const char *const scene_mode_words[] = {"homogeneous", "uv", "voxel", NULL};
static const char *const scene_distribution_words[] = {"beckmann", "ggx", NULL};
static const char *const scene_estimator_words[] = {"spectral", "per-channel", "hero", "chromatic", NULL};
static const char *const scene_nee_words[] = {"volume", "surface", NULL};
static const char *const scene_guide_words[] = {"dwivedi", "off", NULL};
static const char *const scene_majorant_words[] = {"local", "global", NULL};

/* ---------------------------------------------------------------- key tables */
/* Columns: name, kind, types taking it, flags, field, lo, hi, words. */

#define TOP(f) offsetof(skin_scene_desc_t, f)
static const scene_key_t scene_top_keys[] = {
    {"unit_mm", SCENE_KIND_NUMBER, SCENE_TYPES_ALL, SCENE_OPEN_LO, TOP(unit_mm), 0, INFINITY, NULL},
    {"camera", SCENE_KIND_MANUAL, SCENE_TYPES_ALL, SCENE_REQUIRED, 0, 0, 0, NULL},
    {"lights", SCENE_KIND_MANUAL, SCENE_TYPES_ALL, 0, 0, 0, 0, NULL},
    {"objects", SCENE_KIND_MANUAL, SCENE_TYPES_ALL, 0, 0, 0, 0, NULL},
    {"integrator", SCENE_KIND_MANUAL, SCENE_TYPES_ALL, 0, 0, 0, 0, NULL},
    {"film", SCENE_KIND_MANUAL, SCENE_TYPES_ALL, 0, 0, 0, 0, NULL},
};

#define CAM(f) offsetof(skin_camera_desc_t, f)
#define PERSP SCENE_BIT(SKIN_CAMERA_PERSPECTIVE)
#define ORTHO SCENE_BIT(SKIN_CAMERA_ORTHOGRAPHIC)
static const scene_key_t scene_camera_keys[] = {
    {"type", SCENE_KIND_ENUM, SCENE_TYPES_ALL, 0, CAM(type), 0, 0, scene_camera_types},
    {"from", SCENE_KIND_VEC3, SCENE_TYPES_ALL, SCENE_REQUIRED, CAM(from), SCENE_ANY, NULL},
    {"to", SCENE_KIND_VEC3, SCENE_TYPES_ALL, SCENE_REQUIRED, CAM(to), SCENE_ANY, NULL},
    {"up", SCENE_KIND_VEC3, SCENE_TYPES_ALL, 0, CAM(up), SCENE_ANY, NULL},
    {"fov", SCENE_KIND_NUMBER, PERSP, SCENE_OPEN_LO | SCENE_OPEN_HI, CAM(fov_deg), 0, 180, NULL},
    {"width", SCENE_KIND_NUMBER, ORTHO, SCENE_OPEN_LO, CAM(width), 0, INFINITY, NULL},
    {"resolution", SCENE_KIND_MANUAL, SCENE_TYPES_ALL, SCENE_REQUIRED, 0, 0, 0, NULL},
};

#define LIT(f) offsetof(skin_light_desc_t, f)
#define BACKGROUND SCENE_BIT(SKIN_LIGHT_BACKGROUND)
#define ENVIRONMENT SCENE_BIT(SKIN_LIGHT_ENVIRONMENT)
#define DIRECTIONAL SCENE_BIT(SKIN_LIGHT_DIRECTIONAL)
#define POINT SCENE_BIT(SKIN_LIGHT_POINT)
static const scene_key_t scene_light_keys[] = {
    {"type", SCENE_KIND_MANUAL, SCENE_TYPES_ALL, SCENE_REQUIRED, 0, 0, 0, NULL},
    {"radiance", SCENE_KIND_VEC3, BACKGROUND, SCENE_REQUIRED, LIT(color), 0, INFINITY, NULL},
    {"file", SCENE_KIND_PATH, ENVIRONMENT, SCENE_REQUIRED, LIT(file), 0, 0, NULL},
    {"rotation", SCENE_KIND_NUMBER, ENVIRONMENT, 0, LIT(rotation_deg), SCENE_ANY, NULL},
    {"direction", SCENE_KIND_VEC3, DIRECTIONAL, SCENE_REQUIRED, LIT(direction), SCENE_ANY, NULL},
    {"irradiance", SCENE_KIND_VEC3, DIRECTIONAL, SCENE_REQUIRED, LIT(color), 0, INFINITY, NULL},
    {"position", SCENE_KIND_VEC3, POINT, SCENE_REQUIRED, LIT(position), SCENE_ANY, NULL},
    {"intensity", SCENE_KIND_VEC3, POINT, SCENE_REQUIRED, LIT(color), 0, INFINITY, NULL},
    {"scale", SCENE_KIND_NUMBER, SCENE_TYPES_ALL, 0, LIT(scale), 0, INFINITY, NULL},
};

#define OBJ(f) offsetof(skin_object_desc_t, f)
#define SKIN SCENE_BIT(SKIN_OBJECT_SKIN)
#define DIFFUSE SCENE_BIT(SKIN_OBJECT_DIFFUSE)
#define DIELECTRIC SCENE_BIT(SKIN_OBJECT_DIELECTRIC)
#define UNIT_INTERVAL 0, 1
static const scene_key_t scene_object_keys[] = {
    {"type", SCENE_KIND_MANUAL, SCENE_TYPES_ALL, SCENE_REQUIRED, 0, 0, 0, NULL},
    {"mesh", SCENE_KIND_PATH, SCENE_TYPES_ALL, 0, OBJ(mesh), 0, 0, NULL},
    {"sphere", SCENE_KIND_MANUAL, SCENE_TYPES_ALL, 0, 0, 0, 0, NULL},
    {"box", SCENE_KIND_MANUAL, SCENE_TYPES_ALL, 0, 0, 0, 0, NULL},
    {"translate", SCENE_KIND_VEC3, SCENE_TYPES_ALL, 0, OBJ(translate), SCENE_ANY, NULL},
    {"scale", SCENE_KIND_NUMBER, SCENE_TYPES_ALL, SCENE_OPEN_LO, OBJ(scale), 0, INFINITY, NULL},
    {"allow_open", SCENE_KIND_BOOL, SCENE_TYPES_ALL, 0, OBJ(allow_open), 0, 0, NULL},
    {"mode", SCENE_KIND_ENUM, SKIN, 0, OBJ(mode), 0, 0, scene_mode_words},
    {"thickness_mm", SCENE_KIND_NUMBER, SKIN, SCENE_OPEN_LO, OBJ(thickness_mm), 0, 10, NULL},
    {"dermis_depth_mm", SCENE_KIND_NUMBER, SKIN, SCENE_OPEN_LO, OBJ(dermis_depth_mm), 0, INFINITY, NULL},
    {"ior", SCENE_KIND_NUMBER, SKIN | DIELECTRIC, 0, OBJ(ior), 1, 4, NULL},
    {"roughness", SCENE_KIND_NUMBER, SKIN | DIELECTRIC, 0, OBJ(roughness), UNIT_INTERVAL, NULL},
    {"distribution", SCENE_KIND_ENUM, SKIN | DIELECTRIC, 0, OBJ(distribution), 0, 0, scene_distribution_words},
    {"g", SCENE_KIND_NUMBER, SKIN, SCENE_OPEN_LO | SCENE_OPEN_HI, OBJ(g), -1, 1, NULL},
    {"melanin", SCENE_KIND_NUMBER, SKIN, 0, OBJ(melanin), UNIT_INTERVAL, NULL},
    {"blend", SCENE_KIND_NUMBER, SKIN, 0, OBJ(blend), UNIT_INTERVAL, NULL},
    {"hemoglobin", SCENE_KIND_NUMBER, SKIN, 0, OBJ(hemoglobin), UNIT_INTERVAL, NULL},
    {"oxygenation", SCENE_KIND_NUMBER, SKIN, 0, OBJ(oxygenation), UNIT_INTERVAL, NULL},
    {"mu_a_epidermis", SCENE_KIND_VEC3, SKIN, 0, OBJ(mu_a_epidermis), 0, 1e6, NULL},
    {"mu_s_epidermis", SCENE_KIND_VEC3, SKIN, 0, OBJ(mu_s_epidermis), 0, 1e6, NULL},
    {"mu_a_dermis", SCENE_KIND_VEC3, SKIN, 0, OBJ(mu_a_dermis), 0, 1e6, NULL},
    {"mu_s_dermis", SCENE_KIND_VEC3, SKIN, 0, OBJ(mu_s_dermis), 0, 1e6, NULL},
    {"coefficients", SCENE_KIND_PATH, SKIN, 0, OBJ(coefficients), 0, 0, NULL},
    {"volume", SCENE_KIND_PATH, SKIN, 0, OBJ(volume), 0, 0, NULL},
    {"normal_map", SCENE_KIND_PATH, SKIN, 0, OBJ(normal_map), 0, 0, NULL},
    {"albedo", SCENE_KIND_VEC3, DIFFUSE, SCENE_REQUIRED, OBJ(albedo), UNIT_INTERVAL, NULL},
};

static const scene_key_t scene_sphere_keys[] = {
    {"center", SCENE_KIND_VEC3, SCENE_TYPES_ALL, SCENE_REQUIRED, OBJ(center), SCENE_ANY, NULL},
    {"radius", SCENE_KIND_NUMBER, SCENE_TYPES_ALL, SCENE_REQUIRED | SCENE_OPEN_LO, OBJ(radius), 0, INFINITY, NULL},
    {"subdivisions", SCENE_KIND_INT, SCENE_TYPES_ALL, 0, OBJ(subdivisions), 8, 1024, NULL},
};

static const scene_key_t scene_box_keys[] = {
    {"min", SCENE_KIND_VEC3, SCENE_TYPES_ALL, SCENE_REQUIRED, OBJ(box_min), SCENE_ANY, NULL},
    {"max", SCENE_KIND_VEC3, SCENE_TYPES_ALL, SCENE_REQUIRED, OBJ(box_max), SCENE_ANY, NULL},
};

#define INTEG(f) offsetof(skin_integrator_desc_t, f)
static const scene_key_t scene_integrator_keys[] = {
    {"spp", SCENE_KIND_INT, SCENE_TYPES_ALL, 0, INTEG(spp), 1, 1000000, NULL},
    {"seed", SCENE_KIND_U64, SCENE_TYPES_ALL, 0, INTEG(seed), 0, INFINITY, NULL},
    {"estimator", SCENE_KIND_ENUM, SCENE_TYPES_ALL, 0, INTEG(estimator), 0, 0, scene_estimator_words},
    {"nee", SCENE_KIND_ENUM, SCENE_TYPES_ALL, 0, INTEG(nee), 0, 0, scene_nee_words},
    {"guide", SCENE_KIND_ENUM, SCENE_TYPES_ALL, 0, INTEG(guide), 0, 0, scene_guide_words},
    {"max_depth", SCENE_KIND_INT, SCENE_TYPES_ALL, 0, INTEG(max_depth), 0, 100000, NULL},
    {"rr_depth", SCENE_KIND_INT, SCENE_TYPES_ALL, 0, INTEG(rr_depth), 1, 100000, NULL},
    {"majorant", SCENE_KIND_ENUM, SCENE_TYPES_ALL, 0, INTEG(global_majorant), 0, 0, scene_majorant_words},
};

#define FILM(f) offsetof(skin_film_desc_t, f)
static const scene_key_t scene_film_keys[] = {
    {"exposure", SCENE_KIND_NUMBER, SCENE_TYPES_ALL, 0, FILM(exposure), SCENE_ANY, NULL},
    {"half", SCENE_KIND_BOOL, SCENE_TYPES_ALL, 0, FILM(half), 0, 0, NULL},
};

#define SCENE_TABLE(keys, what, types) {keys, SCENE_COUNT(keys), what, types}
static const scene_table_t scene_top_table = SCENE_TABLE(scene_top_keys, "scene", NULL);
static const scene_table_t scene_camera_table = SCENE_TABLE(scene_camera_keys, "camera", scene_camera_types);
static const scene_table_t scene_light_table = SCENE_TABLE(scene_light_keys, "light", scene_light_types);
static const scene_table_t scene_object_table = SCENE_TABLE(scene_object_keys, "object", scene_object_types);
static const scene_table_t scene_sphere_table = SCENE_TABLE(scene_sphere_keys, "sphere", NULL);
static const scene_table_t scene_box_table = SCENE_TABLE(scene_box_keys, "box", NULL);
static const scene_table_t scene_integrator_table = SCENE_TABLE(scene_integrator_keys, "integrator", NULL);
static const scene_table_t scene_film_table = SCENE_TABLE(scene_film_keys, "film", NULL);

/* ---------------------------------------------------------------- defaults */

static void scene_defaults(skin_scene_desc_t *s)
{
    s->unit_mm = 1.0;
    s->camera.type = SKIN_CAMERA_PERSPECTIVE;
    s->camera.up[1] = 1.0;
    s->camera.fov_deg = 30.0;
    s->camera.width = 4.0;
    s->integrator.spp = 64;
    s->integrator.seed = 1;
    s->integrator.estimator = SKIN_ESTIMATOR_CHROMATIC;
    s->integrator.nee = SKIN_NEE_VOLUME;
    s->integrator.guide = SKIN_GUIDE_DWIVEDI;
    s->integrator.max_depth = 0;
    s->integrator.rr_depth = 8;
    s->integrator.global_majorant = 0;
    s->film.exposure = 0.0;
    s->film.half = 0;
}

static void scene_light_defaults(skin_light_desc_t *l, skin_light_type_t type)
{
    memset(l, 0, sizeof *l);
    l->type = type;
    l->scale = 1.0;
    if (type == SKIN_LIGHT_ENVIRONMENT)
        l->color[0] = l->color[1] = l->color[2] = 1.0; /* the map is the radiance */
}

static void scene_object_defaults(skin_object_desc_t *o, skin_object_type_t type)
{
    memset(o, 0, sizeof *o);
    o->type = type;
    o->scale = 1.0;
    o->subdivisions = 64;
    o->distribution = SKIN_MICROFACET_BECKMANN;
    if (type == SKIN_OBJECT_SKIN) {
        o->mode = SKIN_MODE_HOMOGENEOUS;
        o->thickness_mm = 0.1;
        o->dermis_depth_mm = 2.0;
        o->ior = 1.4;
        o->roughness = 0.35;
        o->melanin = 0.02;
        o->blend = 0.5;
        o->hemoglobin = 0.025;
        o->oxygenation = 0.75;
        for (int c = 0; c < 3; ++c) /* NaN: not given, the biophysical model decides */
            o->mu_a_epidermis[c] = o->mu_s_epidermis[c] = o->mu_a_dermis[c] = o->mu_s_dermis[c] = NAN;
    } else if (type == SKIN_OBJECT_DIELECTRIC) {
        o->ior = 1.5;
    }
}

/* ---------------------------------------------------------------- small checks */

/* Scale v to unit length; 0 if it is zero (or its length does not fit a double). */
static int scene_normalize(double v[3])
{
    const double m = fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
    if (!(m > 0.0) || !isfinite(m))
        return 0;
    const double x = v[0] / m, y = v[1] / m, z = v[2] / m, len = sqrt(x * x + y * y + z * z);
    v[0] = x / len, v[1] = y / len, v[2] = z / len;
    return 1;
}

/* The "type" word of a light or object (required), as its index in `words`. */
static skin_result_t scene_read_type(const scene_reader_t *r, const json_t *object, const char *const *words,
                                     int *type, const char *keypath)
{
    const scene_key_t key = {"type", SCENE_KIND_ENUM, SCENE_TYPES_ALL, SCENE_REQUIRED, 0, 0, 0, words};
    char child[SCENE_KEYPATH_MAX];
    scene_keypath(child, keypath, "type");
    const json_t *value = json_object_get(object, "type");
    if (!value)
        return scene_fail(r, SKIN_ERR_BAD_INPUT, child, "required key is missing");
    return scene_read_value(r, value, &key, type, child);
}

/* The array under `name`, possibly absent (count 0). */
static skin_result_t scene_get_array(const scene_reader_t *r, const json_t *root, const char *name, const json_t **out,
                                     size_t *count)
{
    const json_t *value = json_object_get(root, name);
    *out = value;
    *count = 0;
    if (!value)
        return SKIN_OK;
    if (!json_is_array(value)) {
        char got[64];
        scene_describe(value, got, sizeof got);
        return scene_fail(r, SKIN_ERR_BAD_INPUT, name, "expected an array, got %s", got);
    }
    *count = json_array_size(value);
    if (*count > (size_t)(1 << 20))
        return scene_fail(r, SKIN_ERR_BAD_INPUT, name, "%zu entries, more than %d", *count, 1 << 20);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- camera */

static skin_result_t scene_read_resolution(const scene_reader_t *r, const json_t *camera, skin_camera_desc_t *cam)
{
    const scene_key_t key = {"resolution", SCENE_KIND_INT, SCENE_TYPES_ALL, 0, 0, 1, SCENE_RES_MAX, NULL};
    const json_t *value = json_object_get(camera, "resolution");
    int size[2] = {0, 0};
    int ok = json_is_array(value) && json_array_size(value) == 2;
    for (size_t i = 0; ok && i < 2; ++i) /* a failure here is reworded below */
        ok = scene_read_value(r, json_array_get(value, i), &key, &size[i], "camera.resolution") == SKIN_OK;
    if (!ok) {
        char got[64];
        scene_describe(value, got, sizeof got);
        return scene_fail(r, SKIN_ERR_BAD_INPUT, "camera.resolution", "expected two integers in 1..%d, got %s",
                          SCENE_RES_MAX, got);
    }
    if ((long long)size[0] * size[1] > SCENE_PIXELS_MAX)
        return scene_fail(r, SKIN_ERR_BAD_INPUT, "camera.resolution", "%d x %d is %lld pixels, more than %lld (64 Mpx)",
                          size[0], size[1], (long long)size[0] * size[1], SCENE_PIXELS_MAX);
    cam->width_px = size[0];
    cam->height_px = size[1];
    return SKIN_OK;
}

/* from != to, up neither zero nor parallel to the view direction. */
static skin_result_t scene_check_view(const scene_reader_t *r, const skin_camera_desc_t *cam)
{
    double view[3] = {cam->to[0] - cam->from[0], cam->to[1] - cam->from[1], cam->to[2] - cam->from[2]};
    double up[3] = {cam->up[0], cam->up[1], cam->up[2]};
    if (view[0] == 0.0 && view[1] == 0.0 && view[2] == 0.0)
        return scene_fail(r, SKIN_ERR_BAD_INPUT, "camera.to", "equals camera.from (no view direction)");
    if (!scene_normalize(view))
        return scene_fail(r, SKIN_ERR_BAD_INPUT, "camera.to", "too far from camera.from");
    if (!scene_normalize(up))
        return scene_fail(r, SKIN_ERR_BAD_INPUT, "camera.up", "must not be zero");
    const double cx = view[1] * up[2] - view[2] * up[1], cy = view[2] * up[0] - view[0] * up[2],
                 cz = view[0] * up[1] - view[1] * up[0];
    if (sqrt(cx * cx + cy * cy + cz * cz) < 1e-6)
        return scene_fail(r, SKIN_ERR_BAD_INPUT, "camera.up", "parallel to the view direction (to - from)");
    return SKIN_OK;
}

static skin_result_t scene_read_camera(const scene_reader_t *r, const json_t *camera, skin_camera_desc_t *cam)
{
    skin_result_t rc = scene_expect_object(r, camera, "camera");
    const json_t *type = json_object_get(camera, "type");
    if (rc == SKIN_OK && type)
        rc = scene_read_value(r, type, &scene_camera_keys[0], &cam->type, "camera.type");
    if (rc == SKIN_OK)
        rc = scene_read_keys(r, camera, &scene_camera_table, (int)cam->type, cam, "camera");
    if (rc == SKIN_OK)
        rc = scene_read_resolution(r, camera, cam);
    return rc != SKIN_OK ? rc : scene_check_view(r, cam);
}

/* ---------------------------------------------------------------- lights */

static skin_result_t scene_read_light(const scene_reader_t *r, const json_t *value, skin_light_desc_t *light,
                                      const char *keypath)
{
    int type = 0;
    skin_result_t rc = scene_expect_object(r, value, keypath);
    if (rc == SKIN_OK)
        rc = scene_read_type(r, value, scene_light_types, &type, keypath);
    if (rc != SKIN_OK)
        return rc;
    scene_light_defaults(light, (skin_light_type_t)type);
    rc = scene_read_keys(r, value, &scene_light_table, type, light, keypath);
    if (rc == SKIN_OK && type == SKIN_LIGHT_DIRECTIONAL && !scene_normalize(light->direction)) {
        char child[SCENE_KEYPATH_MAX];
        scene_keypath(child, keypath, "direction");
        rc = scene_fail(r, SKIN_ERR_BAD_INPUT, child, "must not be zero");
    }
    return rc;
}

static skin_result_t scene_read_lights(const scene_reader_t *r, const json_t *root, skin_scene_desc_t *s)
{
    const json_t *array;
    size_t count;
    skin_result_t rc = scene_get_array(r, root, "lights", &array, &count);
    if (rc != SKIN_OK || count == 0)
        return rc;
    s->lights = calloc(count, sizeof *s->lights);
    if (!s->lights)
        return scene_fail(r, SKIN_ERR_NOMEM, "lights", "out of memory for %zu lights", count);
    s->light_count = (int)count;
    for (size_t i = 0; rc == SKIN_OK && i < count; ++i) {
        char keypath[SCENE_KEYPATH_MAX];
        scene_keypath_index(keypath, "lights", i);
        rc = scene_read_light(r, json_array_get(array, i), &s->lights[i], keypath);
    }
    return rc;
}

/* ---------------------------------------------------------------- objects */

/* Exactly one of "mesh", "sphere", "box": its index into scene_shape_words. */
static skin_result_t scene_find_shape(const scene_reader_t *r, const json_t *object, int *shape, const char *keypath)
{
    *shape = -1;
    for (int i = 0; scene_shape_words[i]; ++i) {
        if (!json_object_get(object, scene_shape_words[i]))
            continue;
        if (*shape >= 0)
            return scene_fail(r, SKIN_ERR_BAD_INPUT, keypath,
                              "expected exactly one shape (\"mesh\", \"sphere\" or \"box\"), got \"%s\" and \"%s\"",
                              scene_shape_words[*shape], scene_shape_words[i]);
        *shape = i;
    }
    if (*shape < 0)
        return scene_fail(r, SKIN_ERR_BAD_INPUT, keypath,
                          "expected exactly one shape (\"mesh\", \"sphere\" or \"box\"), got none");
    return SKIN_OK;
}

/* The sphere or box block (a mesh path is read with the other keys). */
static skin_result_t scene_read_primitive(const scene_reader_t *r, const json_t *object, skin_object_desc_t *o,
                                          const char *keypath)
{
    const int sphere = o->shape == SKIN_SHAPE_SPHERE;
    const char *word = scene_shape_words[o->shape];
    const json_t *value = json_object_get(object, word);
    char child[SCENE_KEYPATH_MAX];
    scene_keypath(child, keypath, word);
    skin_result_t rc = scene_expect_object(r, value, child);
    if (rc == SKIN_OK)
        rc = scene_read_keys(r, value, sphere ? &scene_sphere_table : &scene_box_table, 0, o, child);
    for (int axis = 0; rc == SKIN_OK && !sphere && axis < 3; ++axis) {
        if (!(o->box_min[axis] < o->box_max[axis]))
            rc = scene_fail(r, SKIN_ERR_BAD_INPUT, child, "min must be less than max on every axis (axis %c: %g >= %g)",
                            "xyz"[axis], o->box_min[axis], o->box_max[axis]);
    }
    return rc;
}

/* A skin object names the files its medium mode reads. */
static skin_result_t scene_check_mode(const scene_reader_t *r, const skin_object_desc_t *o, const char *keypath)
{
    char child[SCENE_KEYPATH_MAX];
    if (o->type != SKIN_OBJECT_SKIN)
        return SKIN_OK;
    if (o->mode == SKIN_MODE_UV && !o->coefficients[0]) {
        scene_keypath(child, keypath, "coefficients");
        return scene_fail(r, SKIN_ERR_BAD_INPUT, child, "required in uv mode");
    }
    if (o->mode == SKIN_MODE_VOXEL && !o->volume[0]) {
        scene_keypath(child, keypath, "volume");
        return scene_fail(r, SKIN_ERR_BAD_INPUT, child, "required in voxel mode");
    }
    return SKIN_OK;
}

static skin_result_t scene_read_object(const scene_reader_t *r, const json_t *value, skin_object_desc_t *o,
                                       const char *keypath)
{
    int type = 0, shape = 0;
    skin_result_t rc = scene_expect_object(r, value, keypath);
    if (rc == SKIN_OK)
        rc = scene_read_type(r, value, scene_object_types, &type, keypath);
    if (rc != SKIN_OK)
        return rc;
    scene_object_defaults(o, (skin_object_type_t)type);
    rc = scene_check_keys(r, value, &scene_object_table, type, keypath);
    if (rc == SKIN_OK)
        rc = scene_find_shape(r, value, &shape, keypath);
    if (rc != SKIN_OK)
        return rc;
    o->shape = (skin_shape_type_t)shape;
    rc = scene_store_keys(r, value, &scene_object_table, type, o, keypath);
    if (rc == SKIN_OK && o->shape != SKIN_SHAPE_MESH)
        rc = scene_read_primitive(r, value, o, keypath);
    return rc != SKIN_OK ? rc : scene_check_mode(r, o, keypath);
}

static skin_result_t scene_read_objects(const scene_reader_t *r, const json_t *root, skin_scene_desc_t *s)
{
    const json_t *array;
    size_t count;
    skin_result_t rc = scene_get_array(r, root, "objects", &array, &count);
    if (rc != SKIN_OK || count == 0)
        return rc;
    s->objects = calloc(count, sizeof *s->objects);
    if (!s->objects)
        return scene_fail(r, SKIN_ERR_NOMEM, "objects", "out of memory for %zu objects", count);
    s->object_count = (int)count;
    for (size_t i = 0; rc == SKIN_OK && i < count; ++i) {
        char keypath[SCENE_KEYPATH_MAX];
        scene_keypath_index(keypath, "objects", i);
        rc = scene_read_object(r, json_array_get(array, i), &s->objects[i], keypath);
    }
    return rc;
}

/* ---------------------------------------------------------------- the whole file */

/* An optional section that is one flat object (integrator, film). */
static skin_result_t scene_read_section(const scene_reader_t *r, const json_t *root, const scene_table_t *table,
                                        void *base)
{
    const json_t *value = json_object_get(root, table->what);
    if (!value)
        return SKIN_OK;
    skin_result_t rc = scene_expect_object(r, value, table->what);
    return rc != SKIN_OK ? rc : scene_read_keys(r, value, table, 0, base, table->what);
}

static skin_result_t scene_read_root(const scene_reader_t *r, const json_t *root, skin_scene_desc_t *s)
{
    if (!json_is_object(root)) {
        char got[64];
        scene_describe(root, got, sizeof got);
        return scene_fail(r, SKIN_ERR_BAD_INPUT, NULL, "expected a JSON object at the top level, got %s", got);
    }
    skin_result_t rc = scene_read_keys(r, root, &scene_top_table, 0, s, "");
    if (rc == SKIN_OK)
        rc = scene_read_camera(r, json_object_get(root, "camera"), &s->camera);
    if (rc == SKIN_OK)
        rc = scene_read_lights(r, root, s);
    if (rc == SKIN_OK)
        rc = scene_read_objects(r, root, s);
    if (rc == SKIN_OK)
        rc = scene_read_section(r, root, &scene_integrator_table, &s->integrator);
    if (rc == SKIN_OK)
        rc = scene_read_section(r, root, &scene_film_table, &s->film);
    return rc;
}

static int scene_blank(const char *text, size_t length)
{
    for (size_t i = 0; i < length; ++i)
        if (!strchr(" \t\r\n", text[i]) || text[i] == '\0')
            return 0;
    return 1;
}

static skin_result_t scene_parse_text(skin_context_t *ctx, const char *name, const char *dir, const char *text,
                                      size_t length, skin_scene_desc_t *out)
{
    skin_scene_desc_t s;
    memset(&s, 0, sizeof s);
    memset(out, 0, sizeof *out);
    scene_defaults(&s);
    if (strlen(name) >= sizeof s.path || strlen(dir) >= sizeof s.dir)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%.200s...: path longer than %zu bytes", name, sizeof s.path - 1);
    snprintf(s.path, sizeof s.path, "%s", name);
    snprintf(s.dir, sizeof s.dir, "%s", dir);
    if (scene_blank(text, length))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: empty file (expected a JSON object)", name);
    json_error_t error;
    json_t *root = json_loadb(text, length, JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, &error);
    if (!root)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%d:%d: %s", name, error.line, error.column, error.text);
    const scene_reader_t reader = {ctx, s.path, s.dir};
    skin_result_t rc = scene_read_root(&reader, root, &s);
    json_decref(root);
    if (rc != SKIN_OK) {
        skin_scene_desc_destroy(&s);
        return rc;
    }
    *out = s;
    return SKIN_OK;
}

/* Open the scene file; a directory or a regular file over the limit is refused unread. */
static skin_result_t scene_open(skin_context_t *ctx, const char *path, FILE **out)
{
    struct stat st;
    FILE *f = fopen(path, "rb");
    *out = NULL;
    if (!f)
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: %s", path, errno == ENOENT ? "no such file" : strerror(errno));
    skin_result_t rc = SKIN_OK;
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode))
        rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: is a directory, not a scene file", path);
    else if (fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode) && (size_t)st.st_size > SCENE_FILE_MAX)
        rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %lld bytes, more than the 16 MiB a scene file may have", path,
                        (long long)st.st_size);
    if (rc != SKIN_OK)
        fclose(f);
    else
        *out = f;
    return rc;
}

/* Read at most SCENE_FILE_MAX bytes (a stream may be longer than fstat said), NUL-ended. */
static skin_result_t scene_read_file(skin_context_t *ctx, const char *path, char **text, size_t *length)
{
    FILE *f;
    skin_result_t rc = scene_open(ctx, path, &f);
    size_t cap = (size_t)1 << 16, used = 0;
    char *buf = rc == SKIN_OK ? malloc(cap + 1) : NULL;
    if (rc == SKIN_OK && !buf)
        rc = skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", path);
    while (rc == SKIN_OK) {
        if (used == cap && cap > SCENE_FILE_MAX) {
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: more than the 16 MiB a scene file may have", path);
        } else if (used == cap) {
            cap = cap * 2 > SCENE_FILE_MAX ? SCENE_FILE_MAX + 1 : cap * 2;
            char *grown = realloc(buf, cap + 1);
            rc = grown ? SKIN_OK : skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", path);
            buf = grown ? grown : buf;
        }
        size_t got = rc == SKIN_OK ? fread(buf + used, 1, cap - used, f) : 0;
        used += got;
        if (rc == SKIN_OK && got == 0 && ferror(f))
            rc = skin_error(ctx, SKIN_ERR_IO, "%s: read failed", path);
        if (got == 0)
            break;
    }
    if (f)
        fclose(f);
    if (rc != SKIN_OK) {
        free(buf);
        return rc;
    }
    buf[used] = '\0';
    *text = buf;
    *length = used;
    return SKIN_OK;
}

/* The directory part of `path`: "." when there is none. */
static void scene_dirname(const char *path, char out[SKIN_SCENE_PATH_MAX])
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        snprintf(out, SKIN_SCENE_PATH_MAX, ".");
    else if (slash == path)
        snprintf(out, SKIN_SCENE_PATH_MAX, "/");
    else
        snprintf(out, SKIN_SCENE_PATH_MAX, "%.*s", (int)(slash - path), path);
}

/* ---------------------------------------------------------------- public */

skin_result_t skin_scene_load(skin_context_t *ctx, const char *path, skin_scene_desc_t *out)
{
    char dir[SKIN_SCENE_PATH_MAX], *text = NULL;
    size_t length = 0;
    memset(out, 0, sizeof *out);
    if (strlen(path) >= SKIN_SCENE_PATH_MAX)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%.200s...: path longer than %d bytes", path,
                          SKIN_SCENE_PATH_MAX - 1);
    skin_result_t rc = scene_read_file(ctx, path, &text, &length);
    if (rc != SKIN_OK)
        return rc;
    scene_dirname(path, dir);
    rc = scene_parse_text(ctx, path, dir, text, length, out);
    free(text);
    return rc;
}

skin_result_t skin_scene_parse(skin_context_t *ctx, const char *name, const char *dir, const char *json_text,
                               skin_scene_desc_t *out)
{
    const char *text = json_text ? json_text : "";
    return scene_parse_text(ctx, name ? name : "scene", dir && dir[0] ? dir : ".", text, strlen(text), out);
}

skin_result_t skin_scene_set_mode(skin_context_t *ctx, skin_scene_desc_t *scene, skin_medium_mode_t mode)
{
    const scene_reader_t reader = {ctx, scene->path, scene->dir};
    for (int i = 0; i < scene->object_count; ++i) {
        skin_object_desc_t trial = scene->objects[i];
        char keypath[SCENE_KEYPATH_MAX];
        trial.mode = mode;
        scene_keypath_index(keypath, "objects", (size_t)i);
        skin_result_t rc = scene_check_mode(&reader, &trial, keypath);
        if (rc != SKIN_OK)
            return rc;
    }
    for (int i = 0; i < scene->object_count; ++i)
        if (scene->objects[i].type == SKIN_OBJECT_SKIN)
            scene->objects[i].mode = mode;
    return SKIN_OK;
}

void skin_scene_desc_destroy(skin_scene_desc_t *scene)
{
    if (!scene)
        return;
    free(scene->lights);
    free(scene->objects);
    memset(scene, 0, sizeof *scene);
}
