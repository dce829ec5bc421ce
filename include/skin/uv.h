/*
 * uv.h — the uv-mode skin medium as the kernel reads it: the paper's Eq. 8 (texture
 * coordinates interpolated through the mesh for every medium lookup) with Embree ray casts
 * to the layer boundaries, a bilinear coefficient texture and the biophysical mixing
 * (SPEC §5.2, §6).
 *
 * Geometry: the skin's outer mesh and its inner offset (skin_mesh_offset: same triangles,
 * same per-corner UVs, welded and crack-free). The epidermis is the shell between them, the
 * dermis everything inside the inner mesh. Each layer is its own medium (one
 * skin_medium_t per layer, as in homogeneous mode); the integrator crosses the inner mesh
 * as before (index-matched, the layer changes).
 *
 * One lookup at a point C of layer L (skin_uv_coefficients):
 *   1. a direction d from a hash of C's float bits (see below);
 *   2. two rays, C + s d and C - s d, against the layer's boundary: in the epidermis the
 *      outer and inner meshes together (the first surface either ray meets bounds the
 *      shell), in the dermis the inner mesh alone. Hits A (distance a) and B (distance b).
 *   3. the interpolation on segment AB. The point at distance a from A along AB of length
 *      a + b is the linear interpolation UV_C = (b UV_A + a UV_B) / (a + b): the CLOSER hit
 *      gets the LARGER weight. The paper's printed Eq. 8 writes the weights the other way
 *      round (UV_A weighted by |AC|), which puts C at the mirror image of its true place;
 *      we implement the geometrically correct lerp (skin_uv_lerp). For a locally flat shell
 *      with a locally linear UV map the correct lerp returns the UV of C's perpendicular
 *      foot exactly, whatever d is: A's and B's lateral offsets a sin θ and -b sin θ cancel.
 *   4. UV seams: when A and B lie on different UV charts (connected triangle sets whose
 *      corners agree on UVs across every shared edge; the host labels them), a UV halfway
 *      between them means nothing. Then the looked-up COEFFICIENTS are interpolated with the
 *      same weights: texture(UV_A) b/(a+b) + texture(UV_B) a/(a+b). On one chart the UV is
 *      interpolated and looked up once (the paper's method). Both are convex combinations of
 *      texel values, so every field stays within its texel range (the majorants rely on it).
 *      One chart is not enough: a chart that wraps round (a UV sphere's, cut at u = 0 | 1; a
 *      head's round the back) has both sides of its cut in one connected set, so A at u 0.96
 *      and B at u 0.01 passed as one chart and the lerp read u 0.49, the far side of the
 *      texture. So the UVs are interpolated only when also |UV_A - UV_B| <= 4 s (a + b), s the
 *      larger UV stretch (UV units per scene unit in the most stretched direction, the
 *      largest singular value of the triangle's UV map; the host stores it per triangle) of
 *      the two hit triangles: a locally linear map moves the UV by at most s |AB|; the factor
 *      4 leaves room for the stretch changing between triangles and for the epidermis, whose
 *      A and B lie on two surfaces. A cut's jump, of order 1 in UV, fails it unless |AB|
 *      exceeds 1 / (4 s), a quarter of the texture's span on the surface. Where it fails the
 *      values are interpolated (always safe: a convex combination of the two hits' values).
 *   5. the texture lookup of skin/texture.h (bilinear between texel centres, wrap in u and
 *      v, v = 0 the image's bottom row), the one voxelize samples the texture with; μa from Eq. 4
 *      (epidermis: melanin, blend) or Eq. 6 (dermis: hemoglobin, oxygenation); μs constant
 *      per layer.
 *
 * Dermis band (the dermis rule of SPEC §5.2 with the band depth D of voxel mode). A dermis
 * hit counts when its perpendicular depth — C's distance to the hit triangle's plane,
 * s |d · n| — is at most D. Both count: interpolate as above (thin parts: ears, nose).
 * One counts: that hit's texture value. None: the dermis background, the texture mean (what
 * voxel mode's grids hold below their band). The depth is measured perpendicular, not along
 * the ray, on purpose: one of the two opposite rays always heads into the body and meets
 * the inner mesh on its far side, so "either hit farther than D along the ray" would give
 * the background almost everywhere, and a rule on the nearer ray distance would fade the
 * texture out linearly with depth (a fraction z / D of directions reach past D) — neither
 * is voxel mode's "texture value down to D, background below". With the perpendicular rule
 * a flat boundary gives the texture exactly down to D. The single-hit value is read at a
 * lateral offset z tan θ from C's foot (z the depth, θ the angle of d to the normal; median
 * offset 1.7 z): the dermis texture is blurred by about its depth, which hemoglobin, a smooth
 * field under a diffusing epidermis, tolerates; voxel mode instead blurs by its voxel size.
 *
 * Tattoo ink (skin/edit.h's ink channel contract; optional, ink.texels NULL without it): a
 * third absorber in the dermis, its μa per channel added to Eq. 6 where C's depth below the
 * OUTER surface, d = t + z, lies in the band [a, b] (t the epidermis thickness, the inner
 * mesh's offset; z the perpendicular depth of the band rule above). The ink fields are read
 * exactly like hemoglobin: the same hits, the same A/B weights, the same chart rule (on one
 * chart at the interpolated UV, across charts the looked-up values interpolated), the same
 * bilinear texel weights; with no hit in the band d is infinite and the ink 0 (not the
 * texture mean: ink is local). Never in the epidermis. With both hits counting, z is the
 * SMALLER of the two depths — C's depth below the nearer side, its true depth in a thin part
 * (ear, nose). The weighted depth (b z_A + a z_B) / (a + b) looks natural but is not C's
 * depth: on a flat slab of dermis of thickness T it gives 2 z_A z_B / T, twice the depth of a
 * point near one side. Curvature: the perpendicular depth to the hit triangle's plane is
 * exact on flat skin. Under convex skin it is never less than the true depth (the distance
 * to a convex surface is the least distance to its tangent planes) and reads about
 * z + z² / (2 R cos² θ) for a ray at θ to the normal, R the radius of curvature, up to 2z for
 * grazing rays: at z = 0.5 mm under a 40 mm sphere 22 % of lookups read more than 1.1 z and
 * the mean excess is 9 % of z (the sphere's exact chord geometry, sampled). So on curved
 * skin the ink band sits a little shallower and thinner than [a, b] (concave skin: the
 * other way), and its edges are soft over that spread.
 *
 * Direction from a hash, not an RNG: skin_medium_sample_point has no random numbers, and
 * a hash keeps it a pure function of the point — the medium is one fixed (if
 * sub-micron-noisy) coefficient field, so every tracking estimator is unbiased for it as for
 * any field, repeated queries agree, and renders stay bit-identical for any thread count.
 * Tentative collision points are continuous random positions, so their hashed directions are
 * as good as independent uniform draws: in distribution this is the paper's random direction.
 * Both rays are cast, so d and -d give the same answer (the hash need only cover a sphere).
 *
 * Majorants: per layer, σt bounds over the whole texture — the range of each field over its
 * texels pushed through Eq. 4 or 6 at the corners of the range box (both equations are
 * bilinear in their two fields, so the extremes sit at corners), plus μs. One segment per
 * layer, as the homogeneous layers have; the dermis's adds each ink channel's largest texel
 * (conservative: one segment per layer cannot follow where the ink is). Each lookup casts
 * SKIN_UV_CASTS_PER_LOOKUP rays.
 *
 * State: read-only after the host built it (skin/uv_volume.h); per lookup only stack memory
 * (no allocation, no locks: rtcIntersect1 on committed scenes is thread-safe). Units:
 * scene units, coefficients per scene unit.
 */
#ifndef SKIN_UV_H
#define SKIN_UV_H

#include <embree3/rtcore.h>

#include "skin/bio.h"
#include "skin/compat.h"
#include "skin/mesh.h"
#include "skin/vecmath.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_UV_CASTS_PER_LOOKUP 2
#define SKIN_UV_EPIDERMIS 0
#define SKIN_UV_DERMIS 1

/* The texture's fields, interleaved per texel in this order. */
typedef enum skin_uv_field {
    SKIN_UV_MELANIN = 0, /* Cm */
    SKIN_UV_BLEND,       /* βm */
    SKIN_UV_HEMOGLOBIN,  /* Ch */
    SKIN_UV_OXYGENATION, /* γ (the scene's constant where the texture has no channel) */
    SKIN_UV_FIELD_COUNT
} skin_uv_field_t;

/* The fields at one point. */
typedef struct skin_uv_values {
    float v[SKIN_UV_FIELD_COUNT];
} skin_uv_values_t;

/* The coefficient texture: width × height texels of SKIN_UV_FIELD_COUNT floats, top row first. */
typedef struct skin_uv_texture {
    const float *texels; /* host-owned */
    int width, height;
} skin_uv_texture_t;

/* σt bounds of one layer, per scene unit. */
typedef struct skin_uv_bounds {
    skin_rgb_t sigma_maj;
    skin_rgb_t sigma_min;
} skin_uv_bounds_t;

/* Tattoo ink: width × height texels (the texture's size) of 3 floats, μa per scene unit of
 * R, G, B, top row first, and the band it fills below the outer surface. */
typedef struct skin_uv_ink {
    const float *texels;        /* host-owned; NULL: the texture has no ink */
    float depth_min, depth_max; /* [a, b], scene units, 0 <= a < b <= D */
} skin_uv_ink_t;

typedef struct skin_uv_volume {
    RTCScene boundary[2];         /* [layer]: epidermis: outer (geomID 0) + inner (1); dermis: inner (0) */
    const skin_mesh_t *outer;     /* not owned: the outer surface */
    const skin_mesh_t *inner;     /* not owned: its offset (same triangles and UVs) */
    const uint32_t *chart;        /* [triangle_count]: UV chart of each triangle (both meshes) */
    const float *stretch;         /* [triangle_count]: the outer triangle's UV stretch s, UV per scene unit */
    skin_uv_texture_t texture;
    skin_uv_values_t mean;        /* texel means: the dermis background below the band */
    float dermis_depth;           /* D, scene units */
    float thickness;              /* t, the epidermis (the inner mesh's offset), scene units */
    skin_uv_ink_t ink;            /* tattoo ink (optional) */
    skin_bio_channels_t channels; /* Eqs. 4, 6 constants and μs, per scene unit */
    float g;                      /* Henyey-Greenstein anisotropy of both layers */
    skin_uv_bounds_t bounds[2];   /* [layer] */
} skin_uv_volume_t;

/* What a lookup found along d and -d (for tests and diagnostics). */
typedef struct skin_uv_locate {
    int hits;              /* bit 0: A found (and, in the dermis, within the band), bit 1: B */
    float dist_a, dist_b;  /* distances C→A, C→B, scene units */
    skin_uv_t uv_a, uv_b;  /* texture coordinates at A and B */
    int same_chart;        /* 1: A and B on one UV chart, UVs continuous (UVs interpolated), 0: values interpolated */
    skin_uv_t uv;          /* the interpolated UV when both hit on one chart (else A's or B's) */
    skin_uv_values_t values; /* the fields at C */
    float depth;           /* dermis: d = t + z below the outer surface (INFINITY: no hit in the band);
                            * epidermis: 0 (not measured) */
    skin_rgb_t ink;        /* the ink μa at C, per scene unit: 0 outside [a, b], in the epidermis, without ink */
} skin_uv_locate_t;

/* The correct lerp's weight of A on AB: b / (a + b), the closer hit the larger (1/2 when a + b = 0). */
SKIN_DEVICE float skin_uv_lerp_weight(float dist_a, float dist_b)
{
    float sum = dist_a + dist_b;
    return sum > 0.0f ? dist_b / sum : 0.5f;
}

/* The correct lerp on AB: UV_A weighted by b / (a + b), UV_B by a / (a + b). */
SKIN_DEVICE skin_uv_t skin_uv_lerp(skin_uv_t uv_a, float dist_a, skin_uv_t uv_b, float dist_b)
{
    float w_a = skin_uv_lerp_weight(dist_a, dist_b);
    skin_uv_t r;
    r.u = w_a * uv_a.u + (1.0f - w_a) * uv_b.u;
    r.v = w_a * uv_a.v + (1.0f - w_a) * uv_b.v;
    return r;
}

/* The fields at (u, v): bilinear between texel centres, wrapping in u and v. */
skin_uv_values_t skin_uv_texture_sample(const skin_uv_texture_t *t, skin_uv_t uv);

/* The lookup direction at p for layer `layer` (unit; a hash of p's bits). */
skin_vec3_t skin_uv_direction(skin_vec3_t p, int layer);

/* Steps 2-5 above along a given unit direction d: the hits, the interpolation, the fields. */
void skin_uv_locate(const skin_uv_volume_t *v, int layer, skin_vec3_t p, skin_vec3_t d, skin_uv_locate_t *out);

/* The coefficients of a lookup, per scene unit: Eq. 4 or Eq. 6 of its fields, plus its ink in the dermis. */
void skin_uv_mix(const skin_uv_volume_t *v, int layer, const skin_uv_locate_t *at, skin_rgb_t *sigma_a,
                 skin_rgb_t *sigma_s);

/* Coefficients at p in `layer`, per scene unit (direction from skin_uv_direction). */
void skin_uv_coefficients(const skin_uv_volume_t *v, int layer, skin_vec3_t p, skin_rgb_t *sigma_a,
                          skin_rgb_t *sigma_s);

SKIN_EXTERN_C_END

#endif
