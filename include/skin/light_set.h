/*
 * light_set.h — building the kernel's light set (light.h) from a scene's light
 * descriptions (scene.h), on the host.
 *
 * Each description becomes one skin_light_t: color × scale is the background radiance,
 * the environment's radiance scale, the directional irradiance or the point intensity;
 * a directional light's travel direction is normalised and negated into `to_light`; an
 * environment light's map is loaded with skin_envmap_load and its rotation_deg turned into
 * cos/sin (light.h gives the convention).
 *
 * Selection: SKIN_LIGHT_SELECT_UNIFORM picks every light with probability 1/n.
 * SKIN_LIGHT_SELECT_POWER picks by an estimate of the power each light delivers into the
 * sphere (centre c, radius r) bounding the scene, luminance-weighted:
 *   background   4 pi^2 r^2 Y(L)              (irradiance pi L over the area 4 pi r^2)
 *   environment  pi r^2 Y(color ⊙ ∫ L dω)
 *   directional  pi r^2 Y(E)                  (through the sphere's cross-section)
 *   point        Y(I) Ω, Ω = 2 pi (1 - sqrt(1 - r^2/D^2)) the solid angle the sphere
 *                subtends from the light at distance D > r, 4 pi inside it.
 * Lights of zero power get probability 0; if every light has zero power, selection is
 * uniform (every contribution is black then anyway).
 *
 * Ownership: the skin_light_set_host_t owns the lights, the selection arrays and the
 * environment maps; `set` points into them. skin_light_set_destroy(&h) accepts NULL and a
 * NULL handle and nulls the handle. The descriptions are only read.
 */
#ifndef SKIN_LIGHT_SET_H
#define SKIN_LIGHT_SET_H

#include "skin/context.h"
#include "skin/envmap.h"
#include "skin/light.h"
#include "skin/scene.h"

SKIN_EXTERN_C_BEGIN

typedef enum skin_light_selection {
    SKIN_LIGHT_SELECT_UNIFORM = 0, /* probability 1/n each */
    SKIN_LIGHT_SELECT_POWER = 1    /* by the power estimates above (needs scene_radius > 0) */
} skin_light_selection_t;

typedef struct skin_light_set_options {
    skin_light_selection_t selection;
    skin_vec3_t scene_center; /* centre of a sphere bounding the scene, scene units */
    float scene_radius;       /* its radius, scene units; > 0 for SKIN_LIGHT_SELECT_POWER */
} skin_light_set_options_t;   /* zero-initialised (or NULL) = uniform selection */

typedef struct skin_light_set_host {
    skin_light_set_t set;      /* the kernel's view: pass &host->set */
    skin_light_t *lights;      /* owned: set.count lights */
    float *select_pmf;         /* owned: set.count */
    float *select_cdf;         /* owned: set.count + 1 */
    float *power;              /* owned: set.count power estimates (0 with uniform selection) */
    skin_envmap_t **envmaps;   /* owned: one per light, NULL but for environment lights */
} skin_light_set_host_t;

/*
 * Build the set from descs[0 .. n) (n >= 0; descs may be NULL when n == 0). `options` may
 * be NULL. Errors: SKIN_ERR_BAD_VALUE "lights[i].<key>: <what>" (negative or non-finite
 * color or scale, zero or non-finite direction, non-finite position or rotation, unknown
 * type, bad options), the errors of skin_envmap_load naming the map file (missing file:
 * SKIN_ERR_NOT_FOUND; NaN or negative texel, unusable channels: SKIN_ERR_BAD_INPUT),
 * SKIN_ERR_NOMEM. *out is NULL on failure.
 */
skin_result_t skin_light_set_build(skin_context_t *ctx, const skin_light_desc_t *descs, int n,
                                   const skin_light_set_options_t *options, skin_light_set_host_t **out);

void skin_light_set_destroy(skin_light_set_host_t **host);

SKIN_EXTERN_C_END

#endif
