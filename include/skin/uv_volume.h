/*
 * uv_volume.h — builds the kernel's uv volume (skin/uv.h) for one skin object: the layer
 * boundaries as Embree scenes, the UV charts, the coefficient texture packed for lookups,
 * the biophysical constants in scene units and the per-layer majorants (SPEC §5.2, §6).
 *
 * Inputs: the outer mesh and its inner offset (skin_mesh_offset of it: same triangle count,
 * same per-corner UVs), a coefficient texture with channels melanin, blend, hemoglobin
 * (required) and oxygenation (optional; else params.oxygenation everywhere), every value
 * finite and in [0, 1]. A `thickness` channel is not read: uv mode's epidermis is the
 * constant-thickness offset (a note says so; with ink, that the ink's depth counts from it).
 * Optional tattoo ink (skin/edit.h's contract): channels ink_r, ink_g, ink_b (μa in mm⁻¹,
 * all three or none, finite and >= 0) and attributes ink_depth_min_mm / ink_depth_max_mm (the
 * band [a, b] below the outer surface; edit.h's 0.3 .. 0.9 mm where absent, with a note),
 * 0 <= a < b <= D. The band's depth counts from the outer surface, so the volume needs t:
 * params.thickness_mm, or where that is NaN the least distance between an outer vertex and
 * the inner mesh's same vertex (skin_mesh_offset moves each by t times a scale >= 1, exactly
 * t at smooth vertices).
 *
 * Built here: boundary[EPIDERMIS] = one Embree scene with the outer (geomID 0) and inner
 * (geomID 1) meshes, boundary[DERMIS] = the inner mesh alone (copies of the positions, on
 * the caller's device); chart[t] = the UV chart of triangle t (union-find over edges whose
 * two triangles give both end vertices the same UV, within 1e-6); stretch[t] = the largest
 * singular value of triangle t's UV map (uv.h step 4); texels as 4 floats
 * (melanin, blend, hemoglobin, oxygenation); the ink as 3 floats per texel, per scene unit;
 * the texel means (the dermis background); σt bounds per layer from each field's texel range
 * at the corners of the range box, the dermis's plus each ink channel's largest texel.
 * Cost: one pass over texels and triangles plus two BVH builds.
 *
 * Units: coefficients per scene unit = mm⁻¹ × unit_mm; D in scene units = mm / unit_mm.
 *
 * Ownership: the volume owns its scenes, texels and charts and points at the two meshes,
 * which must outlive it (and every medium made from it). Read-only once created;
 * skin_uv_volume_destroy(&v) accepts NULL and nulls the handle. Errors name the texture
 * file: "<file>: missing channel 'melanin' (...)", "<file>: 3 of 128 values of 'blend' are
 * outside [0, 1] or not finite (the first at texel (4, 0): 1.5)", "<file>: ink depth band
 * 0.5..3 mm is not 0 <= a < b <= 2 mm (the dermis band depth)".
 */
#ifndef SKIN_UV_VOLUME_H
#define SKIN_UV_VOLUME_H

#include <embree3/rtcore.h>

#include "skin/bio.h"
#include "skin/context.h"
#include "skin/image.h"
#include "skin/mesh.h"
#include "skin/uv.h"

SKIN_EXTERN_C_BEGIN

typedef struct skin_uv_params {
    double unit_mm;                      /* millimetres per scene unit, > 0 */
    double dermis_depth_mm;              /* D, the dermis band depth, > 0 */
    double oxygenation;                  /* γ without an oxygenation channel, [0, 1] */
    double g;                            /* Henyey-Greenstein anisotropy, (-1, 1) */
    const skin_bio_channels_t *channels; /* mm⁻¹ constants; NULL: skin_bio_channels_init(g) */
    double thickness_mm;                 /* t, the inner mesh's offset, mm (> 0); NaN: measured from the meshes */
} skin_uv_params_t;

/* unit_mm 1, D 2 mm, oxygenation 0.75, g 0, the paper's constants, t measured. */
skin_uv_params_t skin_uv_params_default(void);

/* Build a volume over `outer` and `inner` with the texture `coefficients` (read from `name`). */
skin_result_t skin_uv_volume_create(skin_context_t *ctx, RTCDevice device, const char *name, const skin_mesh_t *outer,
                                    const skin_mesh_t *inner, const skin_image_t *coefficients,
                                    const skin_uv_params_t *params, skin_uv_volume_t **out);

/* Free a volume (NULL is fine); *volume becomes NULL. */
void skin_uv_volume_destroy(skin_uv_volume_t **volume);

SKIN_EXTERN_C_END

#endif
