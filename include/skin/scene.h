/*
 * scene.h — the scene description: what a scene.json file says, validated (SPEC §8).
 *
 * skin_scene_load() parses a JSON scene file (jansson), checks every key and value, and
 * fills a skin_scene_desc_t of plain data: no meshes or images are loaded here, only
 * their paths are resolved (relative to the scene file's directory) and checked to exist.
 * Unknown keys and wrong types are errors naming the key path ("objects[1].roughness:
 * expected a number in [0, 1], got "rough""). Every key is documented in scenes/README.md.
 *
 * Units: positions and lengths in scene units; `unit_mm` says how many millimetres one
 * scene unit is (thickness_mm and the like are in mm, converted by the renderer).
 * Angles in degrees in the file, radians nowhere in this struct but where named *_rad.
 *
 * Ownership: the description owns its arrays and strings; skin_scene_desc_destroy()
 * frees them (accepts a zeroed struct, zeroes it).
 */
#ifndef SKIN_SCENE_H
#define SKIN_SCENE_H

#include <stdint.h>

#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_SCENE_PATH_MAX 4096

typedef enum skin_camera_type {
    SKIN_CAMERA_PERSPECTIVE = 0,
    SKIN_CAMERA_ORTHOGRAPHIC = 1
} skin_camera_type_t;

typedef struct skin_camera_desc {
    skin_camera_type_t type;
    double from[3], to[3], up[3]; /* eye, look-at point, up vector (scene units) */
    double fov_deg;               /* perspective: full horizontal field of view, (0, 180) */
    double width;                 /* orthographic: film width in scene units, > 0 */
    int width_px, height_px;      /* resolution, each in 1..16384 */
} skin_camera_desc_t;

typedef enum skin_light_type {
    SKIN_LIGHT_BACKGROUND = 0,  /* uniform radiance from every direction */
    SKIN_LIGHT_ENVIRONMENT = 1, /* equirectangular map (EXR/HDR), importance sampled */
    SKIN_LIGHT_DIRECTIONAL = 2, /* parallel light from a direction, irradiance */
    SKIN_LIGHT_POINT = 3        /* isotropic point, intensity */
} skin_light_type_t;

typedef struct skin_light_desc {
    skin_light_type_t type;
    double color[3];      /* background/environment: radiance scale; directional: irradiance
                             (W/m² per channel, perpendicular); point: intensity (W/sr) */
    double scale;         /* multiplies color (default 1) */
    double direction[3];  /* directional: direction the light TRAVELS (unit after load) */
    double position[3];   /* point: scene units */
    double rotation_deg;  /* environment: rotation about the up (+y) axis */
    char file[SKIN_SCENE_PATH_MAX]; /* environment: resolved path of the map */
} skin_light_desc_t;

typedef enum skin_object_type {
    SKIN_OBJECT_SKIN = 0,    /* two-layer skin: closed mesh, interface, media */
    SKIN_OBJECT_DIFFUSE = 1, /* Lambertian surface, for context */
    SKIN_OBJECT_DIELECTRIC = 2 /* clear rough dielectric (glass), for context */
} skin_object_type_t;

typedef enum skin_shape_type {
    SKIN_SHAPE_MESH = 0,   /* OBJ/PLY/OFF file */
    SKIN_SHAPE_SPHERE = 1, /* procedural UV sphere (with a seam), meshed at load */
    SKIN_SHAPE_BOX = 2     /* procedural axis-aligned box */
} skin_shape_type_t;

typedef enum skin_medium_mode {
    SKIN_MODE_HOMOGENEOUS = 0, /* constant melanin, blend, hemoglobin per object */
    SKIN_MODE_UV = 1,          /* coefficient texture through mesh UVs (paper Eq. 8) */
    SKIN_MODE_VOXEL = 2        /* sparse grids from `skinvdb voxelize` (.nvdb) */
} skin_medium_mode_t;

typedef struct skin_object_desc {
    skin_object_type_t type;
    skin_shape_type_t shape;
    char mesh[SKIN_SCENE_PATH_MAX];   /* SKIN_SHAPE_MESH: resolved path */
    double center[3], radius;         /* sphere */
    double box_min[3], box_max[3];    /* box */
    int subdivisions;                 /* sphere: latitude bands (longitudes = 2×), default 64 */
    double translate[3];              /* applied after scale */
    double scale;                     /* uniform, > 0, default 1 */
    int allow_open;                   /* accept a non-closed skin mesh */

    /* skin */
    skin_medium_mode_t mode;
    double thickness_mm;              /* epidermis, default 0.1 */
    double dermis_depth_mm;           /* band depth D of uv/voxel modes, default 2 */
    double ior;                       /* default 1.4 */
    double roughness;                 /* default 0.35 */
    int distribution;                 /* skin_microfacet_distribution_t, default Beckmann */
    double g;                         /* default 0 */
    double melanin, blend, hemoglobin, oxygenation; /* homogeneous mode */
    /* homogeneous mode: optical coefficients in mm⁻¹ (R, G, B) that replace the
     * biophysical model's for that layer and quantity; NaN when not given. mu_s is the
     * scattering coefficient (not reduced). */
    double mu_a_epidermis[3], mu_s_epidermis[3], mu_a_dermis[3], mu_s_dermis[3];
    char coefficients[SKIN_SCENE_PATH_MAX]; /* uv mode: coefficient EXR; "" if none */
    char volume[SKIN_SCENE_PATH_MAX];       /* voxel mode: .nvdb; "" if none */
    char normal_map[SKIN_SCENE_PATH_MAX];   /* optional tangent-space normal map; "" if none */

    /* diffuse / dielectric */
    double albedo[3];                 /* diffuse reflectance in [0, 1] */
} skin_object_desc_t;

typedef enum skin_estimator {
    SKIN_ESTIMATOR_SPECTRAL = 0,    /* spectral tracking (Kutz et al. 2017), the default */
    SKIN_ESTIMATOR_PER_CHANNEL = 1, /* one channel per path, delta tracking, weight 3 */
    SKIN_ESTIMATOR_HERO = 2,        /* hero channel + spectral MIS (balance heuristic over channels) */
    SKIN_ESTIMATOR_CHROMATIC = 3    /* per-flight channel ∝ throughput × albedo, mixture weights (Cycles) */
} skin_estimator_t;

/* Where next-event estimation connects to the lights (integrator.c). */
typedef enum skin_nee {
    SKIN_NEE_VOLUME = 0, /* also from volume vertices inside skin, through its rough surface (default) */
    SKIN_NEE_SURFACE = 1 /* at surface vertices only (the estimator before volume NEE) */
} skin_nee_t;

/* How directions and free flights are sampled inside homogeneous skin layers (integrator.c). */
typedef enum skin_guide_mode {
    SKIN_GUIDE_DWIVEDI = 0, /* phase sampling mixed with Dwivedi guiding to the surface (default, guide.h) */
    SKIN_GUIDE_OFF = 1      /* phase sampling and classic free flights only */
} skin_guide_mode_t;

typedef struct skin_integrator_desc {
    int spp;                /* samples per pixel, default 64 */
    uint64_t seed;          /* default 1 */
    skin_estimator_t estimator;
    skin_nee_t nee;         /* default SKIN_NEE_VOLUME */
    skin_guide_mode_t guide; /* default SKIN_GUIDE_DWIVEDI */
    int max_depth;          /* 0: no cap (Russian roulette ends paths), default 0 */
    int rr_depth;           /* Russian roulette from this many bounces, default 8 */
    int global_majorant;    /* 1: medium-wide majorants (comparison) */
} skin_integrator_desc_t;

typedef struct skin_film_desc {
    double exposure;        /* PNG preview exposure in stops, default 0 */
    int half;               /* EXR pixels as half floats, default 0 (float) */
} skin_film_desc_t;

typedef struct skin_scene_desc {
    char path[SKIN_SCENE_PATH_MAX]; /* the scene file as given */
    char dir[SKIN_SCENE_PATH_MAX];  /* its directory (for resolving relative paths) */
    double unit_mm;                 /* millimetres per scene unit, > 0 */
    skin_camera_desc_t camera;
    skin_light_desc_t *lights;
    int light_count;
    skin_object_desc_t *objects;
    int object_count;
    skin_integrator_desc_t integrator;
    skin_film_desc_t film;
} skin_scene_desc_t;

/* Parse and validate `path`. On error the description is zeroed and the message names
 * the file and the key path. */
skin_result_t skin_scene_load(skin_context_t *ctx, const char *path, skin_scene_desc_t *out);

/* The same from a JSON text (`name` is used in messages, `dir` resolves relative paths). */
skin_result_t skin_scene_parse(skin_context_t *ctx, const char *name, const char *dir, const char *json_text,
                               skin_scene_desc_t *out);

/* Set every skin object's medium mode (the `skinvdb render --mode` override), after
 * checking that each names the file the mode reads ("coefficients" for uv, "volume" for
 * voxel); on error nothing changes and the message names the object's key. */
skin_result_t skin_scene_set_mode(skin_context_t *ctx, skin_scene_desc_t *scene, skin_medium_mode_t mode);

/* Free the arrays and zero the struct; accepts NULL and a zeroed or destroyed struct. */
void skin_scene_desc_destroy(skin_scene_desc_t *scene);

SKIN_EXTERN_C_END

#endif
