/*
 * envmap.h — environment maps for the renderer: the importance-sampling distribution built
 * from an image, loading a map file, and a procedural studio environment (SPEC §6).
 *
 * skin_envmap_build() turns an equirectangular image (mapping and distribution documented
 * in light.h) into the arrays the kernel's skin_light_envmap_t points at: linear RGB
 * radiance, the per-texel pdf over (u, v), the marginal CDF over rows and one conditional
 * CDF per row. Texel weights are max(Y, 1e-3 × mean Y) × sin(theta at the row centre), Y
 * the Rec. 709 luminance; sums run in double, each CDF ends at exactly 1.
 *
 * Channels: R, G, B (found by name) when the image has them, else Y (or the only channel
 * of a one-channel image) as grey; other channels (A, ...) are ignored. Values must be
 * finite and >= 0: the first texel that is not gives SKIN_ERR_BAD_INPUT
 * "<path>: texel (x, y) channel G is NaN" (x, y in pixels, row 0 the top).
 *
 * Ownership: a skin_envmap_t owns its storage; `map` points into it and stays valid until
 * skin_envmap_destroy(&env), which accepts NULL and a NULL handle and nulls the handle.
 * The image passed to build is only read (it may be destroyed afterwards).
 */
#ifndef SKIN_ENVMAP_H
#define SKIN_ENVMAP_H

#include "skin/context.h"
#include "skin/image.h"
#include "skin/light.h"

SKIN_EXTERN_C_BEGIN

/* Relative floor of the texel luminance in the sampling weights (× the mean luminance). */
#define SKIN_ENVMAP_LUMINANCE_FLOOR 1e-3

typedef struct skin_envmap {
    skin_light_envmap_t map;      /* the kernel's view; every array lives in `storage` */
    double radiance_integral[3];  /* ∫ L dω over the sphere per channel (radiance × sr) */
    float *storage;               /* owned: radiance, pdf_uv, conditional and marginal CDFs */
} skin_envmap_t;

/*
 * Build the distribution of `img` (width, height >= 1). `path` names the image in error
 * messages (its file, or a label). Errors: SKIN_ERR_BAD_INPUT (no usable channels, a
 * non-finite or negative texel), SKIN_ERR_NOMEM. *out is NULL on failure.
 */
skin_result_t skin_envmap_build(skin_context_t *ctx, const skin_image_t *img, const char *path,
                                skin_envmap_t **out);

/* Read the EXR/HDR (anything skin_image_read reads) at `path` and build it. Errors: those of
 * skin_image_read (SKIN_ERR_NOT_FOUND for a missing file) and of skin_envmap_build. */
skin_result_t skin_envmap_load(skin_context_t *ctx, const char *path, skin_envmap_t **out);

void skin_envmap_destroy(skin_envmap_t **env);

/*
 * Fill `img` (overwritten; zeroed on failure) with a width × height RGB equirectangular
 * studio environment in linear radiance, for a subject at the origin seen by a camera on
 * the +z side (world +y up, light.h mapping):
 *   key    warm (1.00, 0.88, 0.72) × 12, a soft disc of radius 18° (soft edge to 26°) at
 *          elevation 35°, azimuth 40° from +z towards -x (camera left, above);
 *   fill   cool (0.70, 0.80, 1.00) × 2.5, radius 30° (edge to 45°), elevation 10°, azimuth
 *          55° from +z towards +x (camera right);
 *   rim    neutral 6, radius 8° (edge to 14°), elevation 25° behind the subject (-z);
 *   sky    a dim grey dome, 0.12 at the zenith to 0.06 at the horizon;
 *   ground a dim warm floor (0.045, 0.040, 0.035) below the horizon (blended over ±3°).
 * Each texel holds the value at its centre. Errors: SKIN_ERR_BAD_VALUE (size), SKIN_ERR_NOMEM.
 */
skin_result_t skin_envmap_make_studio(skin_context_t *ctx, int width, int height, skin_image_t *img);

SKIN_EXTERN_C_END

#endif
