/*
 * integrator.h — the volumetric path tracer's per-sample entry point (SPEC §4-§6).
 *
 * One camera sample: a path from the camera through air, across the skin's rough
 * dielectric interface (microfacet.h, radiance mode), through the epidermis and dermis
 * media by free flights (chromatic flights by default: guided in homogeneous layers,
 * per-channel majorants in voxel and uv media; tracking.h's estimators otherwise), back
 * out, to the lights. Next-event estimation with multiple
 * importance sampling (power heuristic) at every surface vertex that is not a delta
 * lobe, from outside and from inside the skin, and (settings.nee) from the volume vertices
 * inside skin through its rough surface; Russian roulette on the throughput from
 * rr_depth bounces; no depth cap unless max_depth > 0.
 *
 * Regions: a path is in air or inside one skin object, in its epidermis (between the
 * outer mesh and the inner offset mesh) or its dermis (inside the inner mesh). Layers
 * are crossed at the inner mesh without an interface event (index-matched); the side is
 * taken from the crossing direction against the inner mesh's outward normal. Inside a
 * layer the medium is the object's layer[l] (homogeneous and uv modes) or, in voxel mode,
 * its one volume over both layers (the sdf decides; no inner mesh).
 *
 * The kernel data is built by the host (render.h) and read-only while rendering; the
 * ray casts go through Embree (rtcIntersect1 / rtcOccluded1). Units: scene units for
 * lengths, coefficients per scene unit (mm⁻¹ × unit_mm), radiance linear RGB.
 */
#ifndef SKIN_INTEGRATOR_H
#define SKIN_INTEGRATOR_H

#include <embree3/rtcore.h>

#include "skin/camera.h"
#include "skin/film.h"
#include "skin/light.h"
#include "skin/medium.h"
#include "skin/mesh.h"
#include "skin/microfacet.h"
#include "skin/rng.h"
#include "skin/scene.h"
#include "skin/tracking.h"

SKIN_EXTERN_C_BEGIN

typedef enum skin_geom_kind {
    SKIN_GEOM_SKIN_OUTER = 0, /* the skin surface: the dielectric interface */
    SKIN_GEOM_SKIN_INNER = 1, /* epidermis/dermis boundary: index-matched, no event */
    SKIN_GEOM_DIFFUSE = 2,    /* Lambertian context surface */
    SKIN_GEOM_DIELECTRIC = 3  /* clear dielectric context surface (no medium inside) */
} skin_geom_kind_t;

/* One Embree geometry (its geomID indexes the kernel's geometry array). */
typedef struct skin_kernel_geom {
    skin_geom_kind_t kind;
    int object;               /* index into skin_kernel_data_t.objects */
    const skin_mesh_t *mesh;  /* positions, shading normals, corners (not owned) */
} skin_kernel_geom_t;

enum { SKIN_LAYER_EPIDERMIS = 0, SKIN_LAYER_DERMIS = 1 };

/* One scene object as the kernel sees it. */
typedef struct skin_kernel_object {
    skin_geom_kind_t kind;          /* SKIN_GEOM_SKIN_OUTER for skin objects */
    skin_interface_t interface;     /* skin and dielectric: the surface BSDF (radiance mode) */
    skin_medium_t layer[2];         /* skin, homogeneous mode: epidermis and dermis, per scene unit */
    int voxel;                      /* skin, voxel mode: `volume` holds both layers (sdf decides) */
    skin_medium_t volume;           /* voxel mode: the VOXEL medium over the whole interior */
    skin_rgb_t albedo;              /* diffuse reflectance */
    const float *normal_map;        /* optional tangent-space normal map, RGB in [0, 1] (not owned) */
    int normal_map_width, normal_map_height;
} skin_kernel_object_t;

typedef struct skin_kernel_settings {
    int estimator;          /* skin_estimator_t: spectral tracking, per channel, or hero + spectral MIS */
    int nee;                /* skin_nee_t: volume NEE through the surface (default), or surfaces only */
    int guide;              /* skin_guide_mode_t: Dwivedi guiding with the chromatic estimator (default), or off */
    int rr_depth;           /* bounces before Russian roulette starts */
    int max_depth;          /* 0: no cap */
    float ray_epsilon;      /* scene units: offset of spawned rays off surfaces */
} skin_kernel_settings_t;

typedef struct skin_kernel_data {
    RTCScene scene;                       /* committed Embree scene (not owned) */
    const skin_kernel_geom_t *geoms;      /* [geom_count], by Embree geomID */
    int geom_count;
    const skin_kernel_object_t *objects;  /* [object_count] */
    int object_count;
    const skin_light_set_t *lights;       /* not owned */
    skin_camera_t camera;
    skin_kernel_settings_t settings;
} skin_kernel_data_t;

/* Work counters of one thread, added to, never reset here. */
typedef struct skin_render_stats {
    skin_tracking_stats_t tracking; /* media: real/null collisions, lookups */
    uint64_t paths;                 /* camera samples */
    uint64_t surface_events;        /* surface vertices */
    uint64_t volume_events;         /* real scattering collisions in media */
    uint64_t rays;                  /* intersection + occlusion queries */
    uint64_t leaks;                 /* paths lost by a missing boundary hit inside a medium */
} skin_render_stats_t;

/* Trace one camera sample through film point (fx, fy) (pixels, continuous). */
void skin_integrator_sample(const skin_kernel_data_t *kd, float fx, float fy, skin_rng_t *rng,
                            skin_render_stats_t *stats, skin_film_sample_t *out);

SKIN_EXTERN_C_END

#endif
