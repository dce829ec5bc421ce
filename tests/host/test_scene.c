/*
 * test_scene.c — the scene file loader (src/host/scene_load.c, scene_read.c).
 *
 * A full scene parses with every value checked, a minimal one gets the documented
 * defaults, relative paths resolve against the scene file's directory. Then every
 * error class: each case asserts the result code and the exact message, whose key
 * path (objects[1].roughness) is the point of the test. Scenes and the dummy files
 * they name (only their existence matters) live in a private folder under
 * $SKIN_TEST_TMP (else /tmp), removed at the end.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "harness.h"
#include "skin/microfacet.h"
#include "skin/scene.h"

/* ---------------------------------------------------------------- files */

typedef struct test_dir {
    char path[1024];
} test_dir_t;

static test_dir_t test_dir_;

static const char *const test_dummies[] = {"head.obj", "coef.exr", "head.nvdb", "normal.jpg", "sky.exr",
                                           "sub/inner.obj", "sub/scene.json", "scene.json", "empty.json",
                                           "big.json", NULL};

static const char *test_file(const char *name, char *out, size_t size)
{
    snprintf(out, size, "%s/%s", test_dir_.path, name);
    return out;
}

static void test_write_text(const char *name, const char *text)
{
    char path[1200];
    FILE *f = fopen(test_file(name, path, sizeof path), "wb");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

static void test_dir_init(void)
{
    const char *base = getenv("SKIN_TEST_TMP");
    char sub[1200];
    if (!base || !base[0])
        base = "/tmp";
    mkdir(base, 0755);
    snprintf(test_dir_.path, sizeof test_dir_.path, "%s/test_scene.%ld", base, (long)getpid());
    mkdir(test_dir_.path, 0755);
    mkdir(test_file("sub", sub, sizeof sub), 0755);
    for (int i = 0; i < 6; ++i)
        test_write_text(test_dummies[i], "dummy\n");
}

static void test_dir_remove(void)
{
    char path[1200];
    for (int i = 0; test_dummies[i]; ++i)
        remove(test_file(test_dummies[i], path, sizeof path));
    remove(test_file("sub", path, sizeof path));
    remove(test_dir_.path);
}

/* ---------------------------------------------------------------- helpers */

#define CAMERA "\"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"resolution\": [64, 48]}"
#define SPHERE "\"sphere\": {\"center\": [0, 0, 0], \"radius\": 1}"

/* Parse `json` as "scene.json" in the test folder. */
static skin_result_t test_parse(skin_context_t *ctx, const char *json, skin_scene_desc_t *scene)
{
    return skin_scene_parse(ctx, "scene.json", test_dir_.path, json, scene);
}

static int test_zeroed(const skin_scene_desc_t *s)
{
    return s->lights == NULL && s->objects == NULL && s->light_count == 0 && s->object_count == 0 &&
           s->path[0] == '\0' && s->unit_mm == 0.0;
}

/* The message must equal `expect` exactly ("%s" in it stands for the test folder). */
static void test_expect_error(const char *json, skin_result_t code, const char *expect)
{
    skin_context_t ctx = {0};
    skin_scene_desc_t scene;
    char want[2048];
    snprintf(want, sizeof want, expect, test_dir_.path);
    skin_result_t rc = test_parse(&ctx, json, &scene);
    int ok = SKIN_CHECK(rc == code);
    ok &= SKIN_CHECK(strcmp(ctx.message, want) == 0);
    SKIN_CHECK(test_zeroed(&scene));
    if (!ok)
        fprintf(stderr, "  json:     %s\n  message:  %s\n  expected: %s\n", json, ctx.message, want);
    skin_scene_desc_destroy(&scene);
}

/* ---------------------------------------------------------------- valid scenes */

static const char *const test_full_json =
    "{\n"
    "  \"unit_mm\": 10,\n"
    "  \"camera\": {\"type\": \"perspective\", \"from\": [1, 2, 3], \"to\": [0, 0.5, 0], \"up\": [0, 0, 1],\n"
    "             \"fov\": 45, \"resolution\": [640, 480]},\n"
    "  \"lights\": [\n"
    "    {\"type\": \"background\", \"radiance\": [0.1, 0.2, 0.3], \"scale\": 2},\n"
    "    {\"type\": \"environment\", \"file\": \"sky.exr\", \"scale\": 0.5, \"rotation\": 90},\n"
    "    {\"type\": \"directional\", \"direction\": [0, -3, 4], \"irradiance\": [1, 2, 3]},\n"
    "    {\"type\": \"point\", \"position\": [4, 5, 6], \"intensity\": [7, 8, 9], \"scale\": 3}\n"
    "  ],\n"
    "  \"objects\": [\n"
    "    {\"type\": \"skin\", \"mesh\": \"head.obj\", \"translate\": [1, -1, 2], \"scale\": 0.1,\n"
    "     \"allow_open\": true,"
    "     \"mode\": \"voxel\", \"thickness_mm\": 0.2, \"dermis_depth_mm\": 3, \"ior\": 1.33, \"roughness\": 0.5,\n"
    "     \"distribution\": \"ggx\", \"g\": 0.8, \"melanin\": 0.1, \"blend\": 0.3, \"hemoglobin\": 0.05,\n"
    "     \"oxygenation\": 0.6, \"coefficients\": \"coef.exr\", \"volume\": \"head.nvdb\",\n"
    "     \"normal_map\": \"normal.jpg\"},\n"
    "    {\"type\": \"diffuse\", \"box\": {\"min\": [-10, -1, -10], \"max\": [10, 0, 10]},\n"
    "     \"albedo\": [0.2, 0.4, 0.6]},\n"
    "    {\"type\": \"dielectric\", \"sphere\": {\"center\": [3, 0, 0], \"radius\": 0.5, \"subdivisions\": 32},\n"
    "     \"ior\": 1.7, \"roughness\": 0.1, \"distribution\": \"ggx\"}\n"
    "  ],\n"
    "  \"integrator\": {\"spp\": 256, \"seed\": 42, \"estimator\": \"per-channel\", \"max_depth\": 50,\n"
    "                 \"rr_depth\": 4, \"majorant\": \"global\"},\n"
    "  \"film\": {\"exposure\": -1.5, \"half\": true}\n"
    "}\n";

static void test_check_path(const char *got, const char *name)
{
    char want[1200];
    test_file(name, want, sizeof want);
    if (!SKIN_CHECK(strcmp(got, want) == 0))
        fprintf(stderr, "  path %s, expected %s\n", got, want);
}

static void test_full_camera_lights(const skin_scene_desc_t *s)
{
    const skin_camera_desc_t *c = &s->camera;
    SKIN_CHECK(s->unit_mm == 10.0);
    SKIN_CHECK(c->type == SKIN_CAMERA_PERSPECTIVE);
    SKIN_CHECK(c->from[0] == 1 && c->from[1] == 2 && c->from[2] == 3);
    SKIN_CHECK(c->to[0] == 0 && c->to[1] == 0.5 && c->to[2] == 0);
    SKIN_CHECK(c->up[0] == 0 && c->up[1] == 0 && c->up[2] == 1);
    SKIN_CHECK(c->fov_deg == 45.0 && c->width_px == 640 && c->height_px == 480);
    if (!SKIN_CHECK(s->light_count == 4))
        return;
    const skin_light_desc_t *l = s->lights;
    SKIN_CHECK(l[0].type == SKIN_LIGHT_BACKGROUND && l[0].scale == 2.0);
    SKIN_CHECK(l[0].color[0] == 0.1 && l[0].color[1] == 0.2 && l[0].color[2] == 0.3);
    SKIN_CHECK(l[1].type == SKIN_LIGHT_ENVIRONMENT && l[1].scale == 0.5 && l[1].rotation_deg == 90.0);
    SKIN_CHECK(l[1].color[0] == 1.0 && l[1].color[1] == 1.0 && l[1].color[2] == 1.0);
    test_check_path(l[1].file, "sky.exr");
    SKIN_CHECK(l[2].type == SKIN_LIGHT_DIRECTIONAL && l[2].scale == 1.0);
    SKIN_CHECK_NEAR(l[2].direction[0], 0.0, 1e-15);
    SKIN_CHECK_NEAR(l[2].direction[1], -0.6, 1e-15);
    SKIN_CHECK_NEAR(l[2].direction[2], 0.8, 1e-15);
    SKIN_CHECK(l[2].color[0] == 1 && l[2].color[1] == 2 && l[2].color[2] == 3);
    SKIN_CHECK(l[3].type == SKIN_LIGHT_POINT && l[3].scale == 3.0);
    SKIN_CHECK(l[3].position[0] == 4 && l[3].position[1] == 5 && l[3].position[2] == 6);
    SKIN_CHECK(l[3].color[0] == 7 && l[3].color[1] == 8 && l[3].color[2] == 9);
}

static void test_full_objects(const skin_scene_desc_t *s)
{
    if (!SKIN_CHECK(s->object_count == 3))
        return;
    const skin_object_desc_t *o = s->objects;
    SKIN_CHECK(o[0].type == SKIN_OBJECT_SKIN && o[0].shape == SKIN_SHAPE_MESH);
    test_check_path(o[0].mesh, "head.obj");
    SKIN_CHECK(o[0].translate[0] == 1 && o[0].translate[1] == -1 && o[0].translate[2] == 2);
    SKIN_CHECK(o[0].scale == 0.1 && o[0].allow_open == 1 && o[0].mode == SKIN_MODE_VOXEL);
    SKIN_CHECK(o[0].thickness_mm == 0.2 && o[0].dermis_depth_mm == 3.0 && o[0].ior == 1.33);
    SKIN_CHECK(o[0].roughness == 0.5 && o[0].distribution == SKIN_MICROFACET_GGX && o[0].g == 0.8);
    SKIN_CHECK(o[0].melanin == 0.1 && o[0].blend == 0.3 && o[0].hemoglobin == 0.05 && o[0].oxygenation == 0.6);
    test_check_path(o[0].coefficients, "coef.exr");
    test_check_path(o[0].volume, "head.nvdb");
    test_check_path(o[0].normal_map, "normal.jpg");

    SKIN_CHECK(o[1].type == SKIN_OBJECT_DIFFUSE && o[1].shape == SKIN_SHAPE_BOX);
    SKIN_CHECK(o[1].box_min[0] == -10 && o[1].box_min[1] == -1 && o[1].box_min[2] == -10);
    SKIN_CHECK(o[1].box_max[0] == 10 && o[1].box_max[1] == 0 && o[1].box_max[2] == 10);
    SKIN_CHECK(o[1].albedo[0] == 0.2 && o[1].albedo[1] == 0.4 && o[1].albedo[2] == 0.6);
    SKIN_CHECK(o[1].scale == 1.0 && o[1].allow_open == 0);

    SKIN_CHECK(o[2].type == SKIN_OBJECT_DIELECTRIC && o[2].shape == SKIN_SHAPE_SPHERE);
    SKIN_CHECK(o[2].center[0] == 3 && o[2].center[1] == 0 && o[2].center[2] == 0);
    SKIN_CHECK(o[2].radius == 0.5 && o[2].subdivisions == 32);
    SKIN_CHECK(o[2].ior == 1.7 && o[2].roughness == 0.1 && o[2].distribution == SKIN_MICROFACET_GGX);
}

static void test_full_scene(void)
{
    skin_context_t ctx = {0};
    skin_scene_desc_t s;
    char path[1200];
    test_write_text("scene.json", test_full_json);
    skin_result_t rc = skin_scene_load(&ctx, test_file("scene.json", path, sizeof path), &s);
    if (!SKIN_CHECK(rc == SKIN_OK)) {
        fprintf(stderr, "  %s\n", ctx.message);
        return;
    }
    SKIN_CHECK(strcmp(s.path, path) == 0);
    SKIN_CHECK(strcmp(s.dir, test_dir_.path) == 0);
    test_full_camera_lights(&s);
    test_full_objects(&s);
    SKIN_CHECK(s.integrator.spp == 256 && s.integrator.seed == 42u);
    SKIN_CHECK(s.integrator.estimator == SKIN_ESTIMATOR_PER_CHANNEL && s.integrator.max_depth == 50);
    SKIN_CHECK(s.integrator.rr_depth == 4 && s.integrator.global_majorant == 1);
    SKIN_CHECK(s.film.exposure == -1.5 && s.film.half == 1);
    skin_scene_desc_destroy(&s);
}

static void test_defaults(void)
{
    skin_context_t ctx = {0};
    skin_scene_desc_t s;
    const char *json = "{" CAMERA ", \"objects\": [{\"type\": \"skin\", " SPHERE "}, "
                       "{\"type\": \"dielectric\", \"box\": {\"min\": [0, 0, 0], \"max\": [1, 1, 1]}}]}";
    if (!SKIN_CHECK(test_parse(&ctx, json, &s) == SKIN_OK)) {
        fprintf(stderr, "  %s\n", ctx.message);
        return;
    }
    SKIN_CHECK(s.unit_mm == 1.0 && s.light_count == 0 && s.lights == NULL);
    SKIN_CHECK(s.camera.type == SKIN_CAMERA_PERSPECTIVE && s.camera.fov_deg == 30.0 && s.camera.width == 4.0);
    SKIN_CHECK(s.camera.up[0] == 0 && s.camera.up[1] == 1 && s.camera.up[2] == 0);
    SKIN_CHECK(s.camera.width_px == 64 && s.camera.height_px == 48);
    SKIN_CHECK(s.integrator.spp == 64 && s.integrator.seed == 1u && s.integrator.estimator == SKIN_ESTIMATOR_CHROMATIC && s.integrator.nee == SKIN_NEE_VOLUME);
    SKIN_CHECK(s.integrator.max_depth == 0 && s.integrator.rr_depth == 8 && s.integrator.global_majorant == 0);
    SKIN_CHECK(s.film.exposure == 0.0 && s.film.half == 0);
    if (SKIN_CHECK(s.object_count == 2)) {
        const skin_object_desc_t *o = &s.objects[0];
        SKIN_CHECK(o->subdivisions == 64 && o->scale == 1.0 && o->allow_open == 0);
        SKIN_CHECK(o->translate[0] == 0 && o->translate[1] == 0 && o->translate[2] == 0);
        SKIN_CHECK(o->mode == SKIN_MODE_HOMOGENEOUS && o->thickness_mm == 0.1 && o->dermis_depth_mm == 2.0);
        SKIN_CHECK(o->ior == 1.4 && o->roughness == 0.35 && o->distribution == SKIN_MICROFACET_BECKMANN);
        SKIN_CHECK(o->g == 0.0 && o->melanin == 0.02 && o->blend == 0.5);
        SKIN_CHECK(o->hemoglobin == 0.025 && o->oxygenation == 0.75);
        SKIN_CHECK(o->mesh[0] == 0 && o->coefficients[0] == 0 && o->volume[0] == 0 && o->normal_map[0] == 0);
        SKIN_CHECK(s.objects[1].ior == 1.5 && s.objects[1].roughness == 0.0);
        SKIN_CHECK(s.objects[1].distribution == SKIN_MICROFACET_BECKMANN);
    }
    skin_scene_desc_destroy(&s);

    /* The orthographic camera's width default, and a light's scale default. */
    json = "{\"camera\": {\"type\": \"orthographic\", \"from\": [0, 0, 5], \"to\": [0, 0, 0], \"resolution\": [8, 8]},"
           " \"lights\": [{\"type\": \"point\", \"position\": [0, 1, 0], \"intensity\": [1, 1, 1]}]}";
    if (SKIN_CHECK(test_parse(&ctx, json, &s) == SKIN_OK)) {
        SKIN_CHECK(s.camera.type == SKIN_CAMERA_ORTHOGRAPHIC && s.camera.width == 4.0);
        SKIN_CHECK(s.light_count == 1 && s.lights[0].scale == 1.0 && s.object_count == 0);
    }
    skin_scene_desc_destroy(&s);
}

/* Relative paths start at the scene file's directory; absolute paths stay. */
static void test_paths(void)
{
    skin_context_t ctx = {0};
    skin_scene_desc_t s;
    char path[1200], absolute[1200], json[4096];
    test_file("head.obj", absolute, sizeof absolute);
    snprintf(json, sizeof json,
             "{" CAMERA ", \"objects\": [{\"type\": \"skin\", \"mesh\": \"inner.obj\"},"
             " {\"type\": \"skin\", \"mesh\": \"../head.obj\"}, {\"type\": \"skin\", \"mesh\": \"%s\"}]}",
             absolute);
    test_write_text("sub/scene.json", json);
    skin_result_t rc = skin_scene_load(&ctx, test_file("sub/scene.json", path, sizeof path), &s);
    if (SKIN_CHECK(rc == SKIN_OK) && SKIN_CHECK(s.object_count == 3)) {
        test_check_path(s.dir, "sub");
        test_check_path(s.objects[0].mesh, "sub/inner.obj");
        test_check_path(s.objects[1].mesh, "sub/../head.obj");
        SKIN_CHECK(strcmp(s.objects[2].mesh, absolute) == 0);
    } else {
        fprintf(stderr, "  %s\n", ctx.message);
    }
    skin_scene_desc_destroy(&s);

    /* The same file found from the other folder is missing there: the message shows
     * the resolved path, so the user sees where it was looked for. */
    char want[2048];
    snprintf(want, sizeof want, "scene.json: objects[0].mesh: %s/inner.obj: no such file", test_dir_.path);
    rc = test_parse(&ctx, "{" CAMERA ", \"objects\": [{\"type\": \"skin\", \"mesh\": \"inner.obj\"}]}", &s);
    SKIN_CHECK(rc == SKIN_ERR_NOT_FOUND);
    if (!SKIN_CHECK(strcmp(ctx.message, want) == 0))
        fprintf(stderr, "  %s\n", ctx.message);
    skin_scene_desc_destroy(&s);
}

/* ---------------------------------------------------------------- errors */

typedef struct test_error_case {
    const char *json;
    skin_result_t code;
    const char *message; /* exact; "%s" is the test folder */
} test_error_case_t;

#define BAD SKIN_ERR_BAD_INPUT
#define SKIN_OBJ(keys) "{" CAMERA ", \"objects\": [{\"type\": \"skin\", " SPHERE keys "}]}"
#define DIFFUSE_OBJ(keys)                                                                                            \
    "{" CAMERA ", \"objects\": [{\"type\": \"diffuse\", " SPHERE ", \"albedo\": [1, 1, 1]" keys "}]}"
#define WITH_CAMERA(camera) "{\"camera\": {" camera "}}"
#define CAM_BASE "\"from\": [0, 0, 5], \"to\": [0, 0, 0]"

static const test_error_case_t test_key_cases[] = {
    /* unknown keys, keys of another type */
    {"{" CAMERA ", \"objcts\": []}", BAD,
     "scene.json: objcts: unknown key (scene takes: unit_mm, camera, lights, objects, integrator, film)"},
    {DIFFUSE_OBJ(", \"melanin\": 0.1"), BAD,
     "scene.json: objects[0].melanin: not a key of a diffuse object (only of skin objects)"},
    {SKIN_OBJ(", \"albedo\": [1, 1, 1]"), BAD,
     "scene.json: objects[0].albedo: not a key of a skin object (only of diffuse objects)"},
    {DIFFUSE_OBJ(", \"roughness\": 0.1"), BAD,
     "scene.json: objects[0].roughness: not a key of a diffuse object (only of skin and dielectric objects)"},
    {DIFFUSE_OBJ(", \"colour\": 1"), BAD,
     "scene.json: objects[0].colour: unknown key (a diffuse object takes: type, mesh, sphere, box, translate, "
     "scale, allow_open, albedo)"},
    {"{" CAMERA ", \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, "
     "\"segments\": 8}}]}",
     BAD, "scene.json: objects[0].sphere.segments: unknown key (sphere takes: center, radius, subdivisions)"},
    {WITH_CAMERA("\"type\": \"orthographic\", " CAM_BASE ", \"fov\": 30, \"resolution\": [8, 8]"), BAD,
     "scene.json: camera.fov: not a key of an orthographic camera (only of perspective cameras)"},
    {"{" CAMERA ", \"lights\": [{\"type\": \"point\", \"position\": [0, 0, 0], \"radiance\": [1, 1, 1]}]}", BAD,
     "scene.json: lights[0].radiance: not a key of a point light (only of background lights)"},
    {"{" CAMERA ", \"integrator\": {\"samples\": 4}}", BAD,
     "scene.json: integrator.samples: unknown key (integrator takes: spp, seed, estimator, nee, guide, max_depth, "
     "rr_depth, majorant)"},
    /* wrong types */
    {SKIN_OBJ(", \"roughness\": \"rough\""), BAD,
     "scene.json: objects[0].roughness: expected a number in [0, 1], got \"rough\""},
    {SKIN_OBJ(", \"allow_open\": 1"), BAD, "scene.json: objects[0].allow_open: expected true or false, got 1"},
    {SKIN_OBJ(", \"translate\": [1, 2]"), BAD,
     "scene.json: objects[0].translate: expected an array of 3 numbers, got [1,2]"},
    {SKIN_OBJ(", \"mode\": \"volume\""), BAD,
     "scene.json: objects[0].mode: expected one of \"homogeneous\", \"uv\", \"voxel\", got \"volume\""},
    {SKIN_OBJ(", \"normal_map\": 3"), BAD, "scene.json: objects[0].normal_map: expected a file name, got 3"},
    {"{" CAMERA ", \"objects\": {}}", BAD, "scene.json: objects: expected an array, got {}"},
    {"{" CAMERA ", \"lights\": [3]}", BAD, "scene.json: lights[0]: expected an object, got 3"},
    {"{" CAMERA ", \"film\": []}", BAD, "scene.json: film: expected an object, got []"},
    {"{\"camera\": \"front\"}", BAD, "scene.json: camera: expected an object, got \"front\""},
    {"{" CAMERA ", \"integrator\": {\"spp\": 2.5}}", BAD,
     "scene.json: integrator.spp: expected an integer in 1..1000000, got 2.5"},
    {"{" CAMERA ", \"integrator\": {\"seed\": -1}}", BAD,
     "scene.json: integrator.seed: expected an integer >= 0, got -1"},
};

static const test_error_case_t test_value_cases[] = {
    /* out of range */
    {"{" CAMERA ", \"objects\": [{\"type\": \"diffuse\", " SPHERE ", \"albedo\": [1, 1, 1]},"
     " {\"type\": \"skin\", " SPHERE ", \"roughness\": 1.5}]}",
     BAD, "scene.json: objects[1].roughness: expected a number in [0, 1], got 1.5"},
    {SKIN_OBJ(", \"thickness_mm\": 0"), BAD,
     "scene.json: objects[0].thickness_mm: expected a number in (0, 10], got 0"},
    {SKIN_OBJ(", \"g\": 1"), BAD, "scene.json: objects[0].g: expected a number in (-1, 1), got 1"},
    {SKIN_OBJ(", \"scale\": -2"), BAD, "scene.json: objects[0].scale: expected a number > 0, got -2"},
    {"{\"unit_mm\": 0, " CAMERA "}", BAD, "scene.json: unit_mm: expected a number > 0, got 0"},
    {"{" CAMERA ", \"objects\": [{\"type\": \"diffuse\", " SPHERE ", \"albedo\": [0.5, 1.2, 0.5]}]}", BAD,
     "scene.json: objects[0].albedo: expected an array of 3 numbers in [0, 1], got [0.5,1.2,0.5]"},
    {WITH_CAMERA(CAM_BASE ", \"fov\": 180, \"resolution\": [8, 8]"), BAD,
     "scene.json: camera.fov: expected a number in (0, 180), got 180"},
    {"{" CAMERA ", \"lights\": [{\"type\": \"background\", \"radiance\": [1, -1, 1]}]}", BAD,
     "scene.json: lights[0].radiance: expected an array of 3 numbers >= 0, got [1,-1,1]"},
    {"{" CAMERA ", \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, "
     "\"subdivisions\": 4}}]}",
     BAD, "scene.json: objects[0].sphere.subdivisions: expected an integer in 8..1024, got 4"},
    {"{" CAMERA ", \"integrator\": {\"max_depth\": -1}}", BAD,
     "scene.json: integrator.max_depth: expected an integer in 0..100000, got -1"},
    {WITH_CAMERA(CAM_BASE ", \"resolution\": [100000, 100000]"), BAD,
     "scene.json: camera.resolution: expected two integers in 1..16384, got [100000,100000]"},
    {WITH_CAMERA(CAM_BASE ", \"resolution\": [640]"), BAD,
     "scene.json: camera.resolution: expected two integers in 1..16384, got [640]"},
    {WITH_CAMERA(CAM_BASE ", \"resolution\": [16384, 16384]"), BAD,
     "scene.json: camera.resolution: 16384 x 16384 is 268435456 pixels, more than 67108864 (64 Mpx)"},
    /* missing, shapes, ties between keys */
    {"{\"objects\": []}", BAD, "scene.json: camera: required key is missing"},
    {WITH_CAMERA("\"from\": [0, 0, 5], \"resolution\": [8, 8]"), BAD, "scene.json: camera.to: required key is missing"},
    {"{" CAMERA ", \"objects\": [{" SPHERE "}]}", BAD, "scene.json: objects[0].type: required key is missing"},
    {"{" CAMERA ", \"objects\": [{\"type\": \"diffuse\", " SPHERE "}]}", BAD,
     "scene.json: objects[0].albedo: required key is missing"},
    {"{" CAMERA ", \"objects\": [{\"type\": \"skin\", \"sphere\": {\"radius\": 1}}]}", BAD,
     "scene.json: objects[0].sphere.center: required key is missing"},
    {SKIN_OBJ(", \"mesh\": \"head.obj\""), BAD,
     "scene.json: objects[0]: expected exactly one shape (\"mesh\", \"sphere\" or \"box\"), got \"mesh\" and "
     "\"sphere\""},
    {"{" CAMERA ", \"objects\": [{\"type\": \"skin\"}]}", BAD,
     "scene.json: objects[0]: expected exactly one shape (\"mesh\", \"sphere\" or \"box\"), got none"},
    {"{" CAMERA ", \"objects\": [{\"type\": \"skin\", \"mesh\": \"nohead.obj\"}]}", SKIN_ERR_NOT_FOUND,
     "scene.json: objects[0].mesh: %s/nohead.obj: no such file"},
    {"{" CAMERA ", \"objects\": [{\"type\": \"skin\", \"mesh\": \"sub\"}]}", BAD,
     "scene.json: objects[0].mesh: %s/sub: is a directory, not a file"},
    {SKIN_OBJ(", \"mode\": \"uv\""), BAD, "scene.json: objects[0].coefficients: required in uv mode"},
    {SKIN_OBJ(", \"mode\": \"voxel\", \"coefficients\": \"coef.exr\""), BAD,
     "scene.json: objects[0].volume: required in voxel mode"},
    {"{" CAMERA ", \"objects\": [{\"type\": \"skin\", \"box\": {\"min\": [0, 0, 0], \"max\": [1, 0, 1]}}]}", BAD,
     "scene.json: objects[0].box: min must be less than max on every axis (axis y: 0 >= 0)"},
    {"{" CAMERA ", \"objects\": [{\"type\": \"glass\", " SPHERE "}]}", BAD,
     "scene.json: objects[0].type: expected one of \"skin\", \"diffuse\", \"dielectric\", got \"glass\""},
    {WITH_CAMERA("\"from\": [1, 2, 3], \"to\": [1, 2, 3], \"resolution\": [8, 8]"), BAD,
     "scene.json: camera.to: equals camera.from (no view direction)"},
    {WITH_CAMERA("\"from\": [0, 5, 0], \"to\": [0, 0, 0], \"resolution\": [8, 8]"), BAD,
     "scene.json: camera.up: parallel to the view direction (to - from)"},
    {"{" CAMERA ", \"lights\": [{\"type\": \"directional\", \"direction\": [0, 0, 0], \"irradiance\": [1, 1, 1]}]}",
     BAD, "scene.json: lights[0].direction: must not be zero"},
    {"{" CAMERA ", \"lights\": [{\"type\": \"environment\", \"file\": \"nosky.exr\"}]}", SKIN_ERR_NOT_FOUND,
     "scene.json: lights[0].file: %s/nosky.exr: no such file"},
    /* the top level */
    {"[" CAMERA "]", BAD, "scene.json:1:10: ']' expected near ':'"},
    {"[1, 2]", BAD, "scene.json: expected a JSON object at the top level, got [1,2]"},
    {"", BAD, "scene.json: empty file (expected a JSON object)"},
    {" \n\t ", BAD, "scene.json: empty file (expected a JSON object)"},
};

static void test_error_table(const test_error_case_t *cases, int count)
{
    for (int i = 0; i < count; ++i)
        test_expect_error(cases[i].json, cases[i].code, cases[i].message);
}

static void test_key_errors(void)
{
    test_error_table(test_key_cases, (int)(sizeof test_key_cases / sizeof test_key_cases[0]));
}

static void test_value_errors(void)
{
    test_error_table(test_value_cases, (int)(sizeof test_value_cases / sizeof test_value_cases[0]));
}

/* What jansson reports: the message carries its line and column. */
static void test_json_errors(void)
{
    skin_context_t ctx = {0};
    skin_scene_desc_t s;
    const char *syntax = "{\n  \"camera\": {\n    \"from\": [0, 0, 5],\n    \"to\": [0, 0, 0]\n"
                         "    \"resolution\": [8, 8]\n  }\n}\n";
    SKIN_CHECK(test_parse(&ctx, syntax, &s) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strncmp(ctx.message, "scene.json:5:", 13) == 0);
    SKIN_NOTE("%s", ctx.message);
    SKIN_CHECK(test_zeroed(&s));

    SKIN_CHECK(test_parse(&ctx, "{" CAMERA ", \"unit_mm\": 1e400}", &s) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strncmp(ctx.message, "scene.json:1:", 13) == 0 && strstr(ctx.message, "real number overflow"));
    SKIN_NOTE("%s", ctx.message);

    SKIN_CHECK(test_parse(&ctx, "{" CAMERA ",\n \"integrator\": {\"spp\": 4, \"spp\": 8}}", &s) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strncmp(ctx.message, "scene.json:2:", 13) == 0 && strstr(ctx.message, "duplicate object key"));
    SKIN_NOTE("%s", ctx.message);
    SKIN_CHECK(test_zeroed(&s));
}

/* Errors of the file itself: missing, empty, too large, a directory. */
static void test_file_errors(void)
{
    skin_context_t ctx = {0};
    skin_scene_desc_t s;
    char path[1200], want[2048];

    SKIN_CHECK(skin_scene_load(&ctx, test_file("missing.json", path, sizeof path), &s) == SKIN_ERR_NOT_FOUND);
    snprintf(want, sizeof want, "%s: no such file", path);
    SKIN_CHECK(strcmp(ctx.message, want) == 0);
    SKIN_CHECK(test_zeroed(&s));

    test_write_text("empty.json", "");
    SKIN_CHECK(skin_scene_load(&ctx, test_file("empty.json", path, sizeof path), &s) == SKIN_ERR_BAD_INPUT);
    snprintf(want, sizeof want, "%s: empty file (expected a JSON object)", path);
    SKIN_CHECK(strcmp(ctx.message, want) == 0);

    /* A sparse 17 MiB file: refused from its size, never read. */
    test_write_text("big.json", "{");
    SKIN_CHECK(truncate(test_file("big.json", path, sizeof path), (off_t)17 << 20) == 0);
    SKIN_CHECK(skin_scene_load(&ctx, path, &s) == SKIN_ERR_BAD_INPUT);
    snprintf(want, sizeof want, "%s: 17825792 bytes, more than the 16 MiB a scene file may have", path);
    if (!SKIN_CHECK(strcmp(ctx.message, want) == 0))
        fprintf(stderr, "  %s\n", ctx.message);

    /* A stream has no size to check first: reading stops after 16 MiB. */
    SKIN_CHECK(skin_scene_load(&ctx, "/dev/zero", &s) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strcmp(ctx.message, "/dev/zero: more than the 16 MiB a scene file may have") == 0);

    SKIN_CHECK(skin_scene_load(&ctx, test_file("sub", path, sizeof path), &s) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strstr(ctx.message, "is a directory") != NULL);
    SKIN_CHECK(test_zeroed(&s));
}

/* ---------------------------------------------------------------- numbers, modes, lifetime */

static void test_numbers(void)
{
    skin_context_t ctx = {0};
    skin_scene_desc_t s;
    /* an integral real is an integer; a seed keeps all 63 bits; a huge direction normalises */
    const char *json = "{" CAMERA ", \"integrator\": {\"spp\": 64.0, \"seed\": 9223372036854775807},"
                       " \"lights\": [{\"type\": \"directional\", \"direction\": [1e300, 0, -1e300],"
                       " \"irradiance\": [0, 0, 0]}]}";
    if (SKIN_CHECK(test_parse(&ctx, json, &s) == SKIN_OK)) {
        SKIN_CHECK(s.integrator.spp == 64);
        SKIN_CHECK(s.integrator.seed == UINT64_C(9223372036854775807));
        SKIN_CHECK_NEAR(s.lights[0].direction[0], 0.70710678118654752, 1e-15);
        SKIN_CHECK_NEAR(s.lights[0].direction[2], -0.70710678118654752, 1e-15);
    } else {
        fprintf(stderr, "  %s\n", ctx.message);
    }
    skin_scene_desc_destroy(&s);
}

/* A file larger than the first read buffer (64 KiB): 3000 point lights. */
static void test_large_file(void)
{
    enum { N = 3000 };
    const size_t size = (size_t)N * 96 + 256;
    char *json = malloc(size), path[1200];
    skin_context_t ctx = {0};
    skin_scene_desc_t s;
    if (!SKIN_CHECK(json != NULL))
        return;
    size_t used = (size_t)snprintf(json, size, "{" CAMERA ", \"lights\": [");
    for (int i = 0; i < N; ++i)
        used += (size_t)snprintf(json + used, size - used,
                                 "%s\n{\"type\": \"point\", \"position\": [%d, 0, 0], \"intensity\": [1, 1, 1]}",
                                 i ? "," : "", i);
    snprintf(json + used, size - used, "]}\n");
    SKIN_CHECK(strlen(json) > ((size_t)1 << 17));
    test_write_text("big.json", json);
    free(json);
    SKIN_CHECK(skin_scene_load(&ctx, test_file("big.json", path, sizeof path), &s) == SKIN_OK);
    if (SKIN_CHECK(s.light_count == N))
        SKIN_CHECK(s.lights[N - 1].position[0] == N - 1 && s.lights[N - 1].type == SKIN_LIGHT_POINT);
    skin_scene_desc_destroy(&s);
}

static void test_set_mode(void)
{
    skin_context_t ctx = {0};
    skin_scene_desc_t s;
    const char *json = "{" CAMERA ", \"objects\": [{\"type\": \"diffuse\", " SPHERE ", \"albedo\": [1, 1, 1]},"
                       " {\"type\": \"skin\", " SPHERE ", \"coefficients\": \"coef.exr\"}]}";
    if (!SKIN_CHECK(test_parse(&ctx, json, &s) == SKIN_OK))
        return;
    SKIN_CHECK(skin_scene_set_mode(&ctx, &s, SKIN_MODE_UV) == SKIN_OK);
    SKIN_CHECK(s.objects[1].mode == SKIN_MODE_UV && s.objects[0].mode == SKIN_MODE_HOMOGENEOUS);
    SKIN_CHECK(skin_scene_set_mode(&ctx, &s, SKIN_MODE_VOXEL) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strcmp(ctx.message, "scene.json: objects[1].volume: required in voxel mode") == 0);
    SKIN_CHECK(s.objects[1].mode == SKIN_MODE_UV); /* unchanged on error */
    skin_scene_desc_destroy(&s);
}

static void test_destroy_twice(void)
{
    skin_context_t ctx = {0};
    skin_scene_desc_t s;
    test_write_text("scene.json", test_full_json);
    char path[1200];
    SKIN_CHECK(skin_scene_load(&ctx, test_file("scene.json", path, sizeof path), &s) == SKIN_OK);
    skin_scene_desc_destroy(&s);
    SKIN_CHECK(test_zeroed(&s));
    skin_scene_desc_destroy(&s);
    SKIN_CHECK(test_zeroed(&s));
    skin_scene_desc_destroy(NULL);
}

int main(void)
{
    test_dir_init();
    SKIN_RUN(test_full_scene);
    SKIN_RUN(test_defaults);
    SKIN_RUN(test_paths);
    SKIN_RUN(test_key_errors);
    SKIN_RUN(test_value_errors);
    SKIN_RUN(test_json_errors);
    SKIN_RUN(test_file_errors);
    SKIN_RUN(test_numbers);
    SKIN_RUN(test_large_file);
    SKIN_RUN(test_set_mode);
    SKIN_RUN(test_destroy_twice);
    test_dir_remove();
    return skin_test_finish();
}
