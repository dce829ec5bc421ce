/*
 * light.h — the lights of the volumetric path tracer as the kernel reads them (SPEC §6):
 * uniform background, equirectangular environment map (importance sampled), directional
 * and point lights, gathered in a light set with a discrete selection distribution.
 *
 * Conventions. World +y is up. A direction handed to or returned by these functions is a
 * unit vector pointing AWAY from the shading point: `wi` points from p towards the light,
 * and eval_infinite(dir) is the radiance arriving at p from direction dir (travelling
 * along -dir). Radiance and irradiance are linear RGB, one value per rendered channel.
 *
 * Equirectangular mapping (map space), for a unit direction d:
 *   u = 0.5 + atan2(d.x, -d.z) / (2 pi)  in [0, 1]   (phi = 2 pi (u - 0.5))
 *   v = acos(clamp(d.y, -1, 1)) / pi     in [0, 1]   (theta = pi v, polar angle from +y)
 * and back: d = (sin theta sin phi, cos theta, -sin theta cos phi).
 * So v = 0 (the top row) is straight up, v = 1 straight down, the image centre
 * (u, v) = (0.5, 0.5) looks along -z, u = 0.75 along +x, u = 0.25 along -x, and the
 * left/right edges (u = 0, 1) along +z. Texel (x, y) covers u in [x/W, (x+1)/W),
 * v in [y/H, (y+1)/H); row 0 is the image's top row (skin_image_t order).
 * Rotation: an environment light's `rotation` (about +y, right-handed, degrees in the scene
 * file) turns the map before the lookup: the radiance from world direction d is the map's
 * value at R_y(-rotation) d. A positive rotation moves the map's centre from -z towards -x
 * (counter-clockwise seen from above).
 *
 * Environment distribution: piecewise constant over the texels in (u, v), with the
 * sin(theta) Jacobian baked into the texel weights (host code builds it, envmap.h):
 * weight(x, y) = max(Y(x, y), floor) sin(theta at the row centre), Y the luminance
 * 0.2126 R + 0.7152 G + 0.0722 B and floor = 1e-3 × the map's mean luminance, so every
 * direction has a non-zero pdf unless the whole map is black (then the weight is
 * sin(theta) alone: uniform over the sphere). Sampling picks a row from the marginal CDF
 * and a texel from that row's conditional CDF (binary searches), then a point uniformly
 * inside the texel; the density over the unit square is pdf_uv (constant per texel) and
 * per solid angle pdf_dir = pdf_uv / (2 pi^2 sin theta), zero at the exact poles. Radiance
 * lookups are NEAREST texel (the texel containing (u, v)) — the same piecewise-constant
 * function the distribution follows, so radiance > 0 implies pdf > 0.
 *
 * Light sampling and its pdf (the one rule the integrator needs):
 *   contribution = f(wi) |cos| Li / pdf, MIS-weighted when !is_delta.
 * `Li` is NOT divided by anything: for an infinite light (background, environment) it is
 * the radiance arriving from wi summed over all infinite lights of the set, for a point
 * light intensity / distance², for a directional light its irradiance. `pdf` INCLUDES the
 * selection probability: for infinite lights it is the solid-angle pdf with which the
 * whole light-sampling strategy produces wi, the mixture sum_j P(select j) pdf_j(wi) over
 * the infinite lights — exactly the number skin_light_eval_infinite() returns for wi, so
 * MIS weights computed on either side agree; for delta lights (point, directional) `pdf`
 * is the selection probability alone (a probability, not a density) and is_delta = 1.
 * Summing the infinite lights' radiance under the mixture pdf makes the one-sample
 * estimator unbiased for any number of infinite lights (one-sample MIS over the lights).
 *
 * Selection: a light is picked from the set's discrete distribution (power estimates or
 * uniform, chosen by host code, light_set.h). Lights of zero power are never picked.
 *
 * Lifetime: host code (light_set.h, envmap.h) fills these structs and owns every array
 * they point at; the kernel only reads them.
 */
#ifndef SKIN_LIGHT_H
#define SKIN_LIGHT_H

#include "skin/compat.h"
#include "skin/vecmath.h"

SKIN_EXTERN_C_BEGIN

/* Luminance weights of linear RGB (Rec. 709), used for importance only. */
#define SKIN_LIGHT_LUMINANCE_R 0.2126f
#define SKIN_LIGHT_LUMINANCE_G 0.7152f
#define SKIN_LIGHT_LUMINANCE_B 0.0722f

typedef enum skin_light_kind {
    SKIN_LIGHT_KIND_BACKGROUND = 0,  /* uniform radiance from every direction; sampled uniformly */
    SKIN_LIGHT_KIND_ENVIRONMENT = 1, /* equirectangular map; sampled by its distribution */
    SKIN_LIGHT_KIND_DIRECTIONAL = 2, /* delta in direction: irradiance on a perpendicular plane */
    SKIN_LIGHT_KIND_POINT = 3        /* delta in position: intensity, isotropic */
} skin_light_kind_t;

/* An environment map and its sampling distribution (arrays owned by host code). */
typedef struct skin_light_envmap {
    int width;                    /* texels per row (u), >= 1 */
    int height;                   /* rows (v), >= 1; row 0 is straight up */
    const float *radiance;        /* width × height × 3 linear RGB, row-major, row 0 first */
    const float *pdf_uv;          /* width × height: density over the unit (u, v) square */
    const float *conditional_cdf; /* height rows of width + 1 entries, each 0 ... 1 */
    const float *marginal_cdf;    /* height + 1 entries, 0 ... 1 */
} skin_light_envmap_t;

/* One light. Which fields matter depends on `kind`. */
typedef struct skin_light {
    skin_light_kind_t kind;
    skin_rgb_t color;            /* background: radiance; environment: radiance scale (times the
                                    map); directional: irradiance; point: intensity (per sr) */
    skin_vec3_t to_light;        /* directional: unit direction towards the light (-travel) */
    skin_vec3_t position;        /* point: position, scene units */
    float rotation_cos;          /* environment: cos and sin of the rotation about +y */
    float rotation_sin;
    skin_light_envmap_t envmap;  /* environment: the map */
} skin_light_t;

/* The lights of a scene and the discrete distribution a light is picked from. */
typedef struct skin_light_set {
    const skin_light_t *lights; /* `count` lights */
    int count;                  /* >= 0; an empty set gives no samples and black escapes */
    const float *select_pmf;    /* count probabilities summing to 1 (all 0 when count == 0) */
    const float *select_cdf;    /* count + 1 entries, 0 ... 1 */
} skin_light_set_t;

/* A light sample at a shading point (see the paragraph above for how to use it). */
typedef struct skin_light_sample_s {
    skin_vec3_t wi;   /* unit direction from p towards the light */
    skin_rgb_t Li;    /* radiance (infinite) or irradiance at p (delta); not divided by pdf */
    float pdf;        /* infinite: solid-angle pdf incl. selection; delta: selection probability */
    float distance;   /* to the light in scene units (shadow ray length); INFINITY if infinite */
    int is_delta;     /* 1 for point and directional lights: no MIS, pdf is a probability */
    int light_index;  /* the light that was picked */
} skin_light_sample_t;

/* A point of the unit (u, v) square. */
typedef struct skin_light_uv {
    float u, v;
} skin_light_uv_t;

/* ---------------------------------------------------------------- mapping */

/* (u, v) of the unit direction d in map space (see the paragraph above). */
SKIN_DEVICE skin_light_uv_t skin_light_equirect_from_dir(skin_vec3_t d)
{
    skin_light_uv_t uv;
    float y = fminf(1.0f, fmaxf(-1.0f, d.y));
    uv.u = 0.5f + atan2f(d.x, -d.z) * (0.5f * SKIN_INV_PI);
    uv.v = acosf(y) * SKIN_INV_PI;
    uv.u = fminf(1.0f, fmaxf(0.0f, uv.u));
    return uv;
}

/* The unit direction in map space of (u, v); the inverse of skin_light_equirect_from_dir. */
SKIN_DEVICE skin_vec3_t skin_light_equirect_to_dir(skin_light_uv_t uv)
{
    float phi = 2.0f * SKIN_PI * (uv.u - 0.5f), theta = SKIN_PI * uv.v;
    float sin_theta = sinf(theta);
    return skin_vec3(sin_theta * sinf(phi), cosf(theta), -sin_theta * cosf(phi));
}

/* Rotate d about +y by the angle whose cos and sin are given (right-handed). Map space to
 * world space is a rotation by +rotation; world to map by -rotation (pass -sin). */
SKIN_DEVICE skin_vec3_t skin_light_rotate_y(skin_vec3_t d, float cos_a, float sin_a)
{
    return skin_vec3(cos_a * d.x + sin_a * d.z, d.y, -sin_a * d.x + cos_a * d.z);
}

SKIN_DEVICE float skin_light_luminance(skin_rgb_t c)
{
    return SKIN_LIGHT_LUMINANCE_R * c.v[0] + SKIN_LIGHT_LUMINANCE_G * c.v[1] + SKIN_LIGHT_LUMINANCE_B * c.v[2];
}

/* ---------------------------------------------------------------- environment map */

/* Radiance of the texel containing (u, v) (nearest lookup; u, v clamped to [0, 1]). */
skin_rgb_t skin_light_envmap_lookup(const skin_light_envmap_t *env, skin_light_uv_t uv);

/* Density over the unit square at (u, v): pdf_uv of the texel containing it. */
float skin_light_envmap_pdf_uv(const skin_light_envmap_t *env, skin_light_uv_t uv);

/* Sample (u, v) from the distribution with two uniforms in [0, 1) (u1 picks the row, u2
 * the texel in it); *pdf_uv receives the density there. */
skin_light_uv_t skin_light_envmap_sample_uv(const skin_light_envmap_t *env, float u1, float u2, float *pdf_uv);

/* Solid-angle density of a map-space unit direction: pdf_uv / (2 pi^2 sin theta); 0 at
 * the poles (sin theta == 0). */
float skin_light_envmap_pdf_dir(const skin_light_envmap_t *env, skin_vec3_t d_map);

/* ---------------------------------------------------------------- light set */

/*
 * Sample a light at point p (scene units) with three uniforms in [0, 1): u1 picks the
 * light, u2 and u3 the direction (unused by delta lights). Returns 1 with *ls filled, or
 * 0 when nothing can be sampled (empty set, a direction of zero pdf such as an exact
 * pole, or a point light at p); then ls->pdf = 0 and ls->Li is black.
 */
int skin_light_sample(const skin_light_set_t *set, skin_vec3_t p, float u1, float u2, float u3,
                      skin_light_sample_t *ls);

/*
 * Radiance arriving from world direction `dir` (unit; the direction a ray escaped along)
 * from every background and environment light of the set, and in *pdf (may be NULL)
 * the solid-angle pdf with which skin_light_sample would have produced `dir`, selection
 * probabilities included: sum over infinite lights j of P(select j) pdf_j(dir).
 */
skin_rgb_t skin_light_eval_infinite(const skin_light_set_t *set, skin_vec3_t dir, float *pdf);

SKIN_EXTERN_C_END

#endif
