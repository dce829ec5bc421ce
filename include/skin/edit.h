/*
 * edit.h — biological edits of a coefficient texture (SPEC §7 `edit`; paper §4, Fig. 10).
 *
 * A coefficient texture (skin/image.h) holds per texel melanin Cm, blend βm and
 * hemoglobin Ch in [0, 1], optionally `thickness` (epidermis, mm) and `oxygenation` (γ).
 * Each edit below is one biological change, applied in place, deterministic, and touches
 * only the channels it names: every other channel, and every texel the edit does not
 * reach (weight 0), keeps its exact bits.
 *
 *   tan F          Cm ← min(1, Cm · F)                                  (melanin only)
 *   freckles N     N Gaussian melanin spots, Cm ← min(1, Cm + w s (Cm + 0.02)),
 *                  w = exp(-d² / 2r²) (cut at 3r) × mask; only raises Cm (melanin only)
 *   vitiligo M     Cm ← (1 - w) Cm + w · floor where Cm > floor, w the mask (melanin only)
 *   flush F        Ch ← min(1, Ch · (1 + w (F - 1)))                     (hemoglobin only)
 *   oxygenation G  γ ← (1 - w) γ + w G; the channel is created at 0.75 when absent
 *   thickness T    `thickness` ← T mm everywhere, or a per-texel map (created when absent)
 *   tattoo ink     adds the ink channels below (or adds to them); attributes record depth
 *
 * A mask weight w ∈ [0, 1] is 1 everywhere when no mask is given. Edits combine in this
 * fixed order (as `skinvdb edit` applies them): thickness, tan, freckles, vitiligo, flush, oxygenation,
 * tattoo — tanning and freckles first, then vitiligo, because depigmented skin has no
 * melanocytes left to tan or freckle.
 *
 * Masks (skin_edit_mask_t): a grey image (PNG values are read as linear weights, no sRGB
 * decoding: grey 128 is weight 0.5; the mean of R, G, B when it has them, else its `Y` or
 * first channel); values must be finite and in [0, 1]. A mask of another size than the
 * texture is resampled bilinearly in UV (texel centres, clamped at the edges) and the
 * caller is told (skin_edit_mask_t.resampled). An optional feather radius σ (texels)
 * blurs it with a Gaussian cut at 3σ, so texels farther than 3σ from the mask stay
 * untouched.
 *
 * ---------------------------------------------------------------- the ink channel contract
 * Tattoo ink is a third absorber in the dermis (SPEC §7). The texture carries it as three
 * channels, the ink's absorption coefficient in mm⁻¹ per rendered channel:
 *
 *   ink_r, ink_g, ink_b  μa_ink,c = coverage · D · (-ln max(c, ε))  (skin/bio.h,
 *                        skin_bio_ink_mua), c the ink's linear reflectance in channel c,
 *                        coverage the ink image's alpha (1 without alpha), D the density
 *
 * and three EXR attributes:
 *
 *   ink_depth_min_mm, ink_depth_max_mm   the band [a, b] below the outer surface where
 *                                        the ink sits (default 0.3 .. 0.9 mm: papillary and
 *                                        upper reticular dermis)
 *   ink_density_per_mm                   D of the last tattoo applied (informational)
 *
 * A renderer adds μa_ink to the dermis μa (Eq. 6) at points of the dermis whose depth below
 * the outer surface d (−sdf in voxel mode; the distance along the inward normal in UV
 * mode) lies in [a, b]; elsewhere ink adds nothing. White ink pixels (c = 1) add nothing,
 * so a tattoo drawn on white needs no alpha. Channels in mm⁻¹ interpolate physically
 * (they are concentrations), so voxel grids take them trilinearly. A second tattoo adds
 * its μa to the first (the inks' depth bands must agree).
 *
 * Ownership: functions edit the caller's image in place; the edits that add channels
 * (oxygenation, thickness, tattoo) replace img->pixels by a larger buffer the image still
 * owns. Masks own their weights; skin_edit_mask_destroy frees them (NULL and zeroed masks
 * accepted). Errors follow context.h; the message names the file or option.
 */
#ifndef SKIN_EDIT_H
#define SKIN_EDIT_H

#include <stddef.h>
#include <stdint.h>

#include "skin/compat.h"
#include "skin/context.h"
#include "skin/image.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_EDIT_CHANNEL_INK_R "ink_r"
#define SKIN_EDIT_CHANNEL_INK_G "ink_g"
#define SKIN_EDIT_CHANNEL_INK_B "ink_b"
#define SKIN_EDIT_ATTR_INK_DEPTH_MIN "ink_depth_min_mm"
#define SKIN_EDIT_ATTR_INK_DEPTH_MAX "ink_depth_max_mm"
#define SKIN_EDIT_ATTR_INK_DENSITY "ink_density_per_mm"
#define SKIN_EDIT_ATTR_EDITS "skinvdb_edits" /* what was applied, in order ("tan 2; flush 1.5") */

#define SKIN_EDIT_DEFAULT_VITILIGO_FLOOR 0.002 /* Cm left in depigmented skin */
#define SKIN_EDIT_DEFAULT_INK_DEPTH_MIN_MM 0.3
#define SKIN_EDIT_DEFAULT_INK_DEPTH_MAX_MM 0.9
#define SKIN_EDIT_DEFAULT_INK_DENSITY 1.0       /* mm⁻¹ per unit of optical density −ln c */
#define SKIN_EDIT_INK_DEPTH_LIMIT_MM 2.0        /* deepest ink band accepted (the dermis band D) */
#define SKIN_EDIT_INK_DENSITY_MAX 100.0         /* mm⁻¹: beyond this the ink is an opaque wall */
#define SKIN_EDIT_THICKNESS_MIN_MM 0.001        /* the range voxelize accepts */
#define SKIN_EDIT_THICKNESS_MAX_MM 2.0
#define SKIN_EDIT_FACTOR_MAX 1000.0             /* largest --tan / --flush factor */
#define SKIN_EDIT_FEATHER_MAX 100.0             /* largest feather σ, texels (cost: 12σ per texel) */
#define SKIN_EDIT_FRECKLES_MAX 1000000          /* most freckles in one edit */
#define SKIN_EDIT_FRECKLES_WORK_MAX 2e9         /* largest N · (6 r)², texels visited (bounds the run time) */

/* What an edit did, for the report. */
typedef struct skin_edit_stats {
    size_t changed; /* texels whose edited value differs from before */
    size_t clamped; /* texels clamped to the channel's range */
} skin_edit_stats_t;

/* ---------------------------------------------------------------- masks */

typedef struct skin_edit_mask {
    int width, height; /* the texture's size */
    float *weight;     /* owned: width × height weights in [0, 1], row 0 the top */
    int resampled;     /* non-zero: the source image had another size */
    int source_width, source_height;
} skin_edit_mask_t;

/*
 * A mask of width × height weights from `src` (resampled bilinearly if its size differs),
 * feathered by a Gaussian of σ = feather texels (0: none). `label` names src in errors.
 * Errors: SKIN_ERR_BAD_INPUT (a value outside [0, 1] or NaN, with the texel),
 * SKIN_ERR_BAD_VALUE (feather negative, NaN or above SKIN_EDIT_FEATHER_MAX), SKIN_ERR_NOMEM.
 */
skin_result_t skin_edit_mask_make(skin_context_t *ctx, const skin_image_t *src, const char *label, int width,
                                  int height, double feather, skin_edit_mask_t *out);

/* skin_edit_mask_make on the image at `path` (read without sRGB decoding). */
skin_result_t skin_edit_mask_load(skin_context_t *ctx, const char *path, int width, int height, double feather,
                                  skin_edit_mask_t *out);

void skin_edit_mask_destroy(skin_edit_mask_t *mask);

/* ---------------------------------------------------------------- the edits */
/* Every edit requires melanin, blend, hemoglobin (SKIN_ERR_BAD_INPUT otherwise), validates
 * its parameters (SKIN_ERR_BAD_VALUE naming the CLI option) and fills *stats (may be NULL).
 * A mask, where taken, may be NULL (weight 1 everywhere) and must match the image's size. */

/* Tanning: Cm ← min(1, Cm · factor), factor ∈ [0, SKIN_EDIT_FACTOR_MAX]. */
skin_result_t skin_edit_tan(skin_context_t *ctx, skin_image_t *img, double factor, skin_edit_stats_t *stats);

typedef struct skin_edit_freckles {
    int count;               /* N spots, [0, SKIN_EDIT_FRECKLES_MAX] */
    uint64_t seed;           /* PCG32 seed: same seed, same spots */
    double radius_texels;    /* median Gaussian radius r; <= 0: 2 × width / 1024, at least 1 */
    double strength;         /* median s (relative melanin increase at a spot's centre); <= 0: 1 */
} skin_edit_freckles_t;

/*
 * Freckles (ephelides): spot k has its centre uniform in UV [0, 1)², radius
 * r_k = r · exp(0.35 n) and strength s_k = s · exp(0.35 n') (n, n' standard normal, so
 * about 2/3 of the spots lie within ×/÷ 1.4 of the medians; at the head's ~0.5 mm texels
 * the default r is ~1 mm, i.e. spots of 1-4 mm as on real skin). Spots are applied in
 * order; each only raises Cm, clamped at 1. `mask` limits them to skin (its weight scales
 * each spot). N · (6 r)² above SKIN_EDIT_FRECKLES_WORK_MAX is refused (SKIN_ERR_BAD_VALUE).
 */
skin_result_t skin_edit_freckles(skin_context_t *ctx, skin_image_t *img, const skin_edit_freckles_t *params,
                                 const skin_edit_mask_t *mask, skin_edit_stats_t *stats);

/* Vitiligo: Cm ← (1 - w) Cm + w · floor where Cm > floor (never raises Cm); floor ∈ [0, 1]. */
skin_result_t skin_edit_vitiligo(skin_context_t *ctx, skin_image_t *img, const skin_edit_mask_t *mask,
                                 double floor_melanin, skin_edit_stats_t *stats);

/* Flushing / rash: Ch ← min(1, Ch · (1 + w (factor - 1))), factor ∈ [0, SKIN_EDIT_FACTOR_MAX]. */
skin_result_t skin_edit_flush(skin_context_t *ctx, skin_image_t *img, double factor, const skin_edit_mask_t *mask,
                              skin_edit_stats_t *stats);

/* Oxygenation: γ ← (1 - w) γ + w · gamma, gamma ∈ [0, 1]; creates the channel at 0.75. */
skin_result_t skin_edit_oxygenation(skin_context_t *ctx, skin_image_t *img, double gamma,
                                    const skin_edit_mask_t *mask, skin_edit_stats_t *stats);

/*
 * Epidermis thickness (aging): with `map` NULL, thickness ← constant_mm everywhere; else
 * thickness ← the map (its `thickness` channel, or its only channel; resampled bilinearly
 * when its size differs, *resampled set), mm. Values in [SKIN_EDIT_THICKNESS_MIN_MM,
 * SKIN_EDIT_THICKNESS_MAX_MM]. Creates the channel when absent.
 */
skin_result_t skin_edit_thickness(skin_context_t *ctx, skin_image_t *img, double constant_mm,
                                  const skin_image_t *map, const char *map_label, int *resampled,
                                  skin_edit_stats_t *stats);

typedef struct skin_edit_tattoo {
    double depth_min_mm; /* a: top of the ink band below the surface, mm, >= 0 */
    double depth_max_mm; /* b: its bottom, a < b <= SKIN_EDIT_INK_DEPTH_LIMIT_MM */
    double density;      /* D, mm⁻¹, (0, SKIN_EDIT_INK_DENSITY_MAX] */
} skin_edit_tattoo_t;

/* Defaults: 0.3 .. 0.9 mm, D = 1. */
skin_edit_tattoo_t skin_edit_tattoo_default(void);

/*
 * Tattoo: ink channels += μa_ink of `ink` (linear RGB reflectance, optional A coverage;
 * resampled bilinearly when its size differs, *resampled set) and the depth attributes
 * set. Errors: SKIN_ERR_BAD_INPUT (ink without three colour channels, values outside
 * [0, 1] or NaN, ink channels already present with another depth band),
 * SKIN_ERR_BAD_VALUE (a, b, D).
 */
skin_result_t skin_edit_tattoo(skin_context_t *ctx, skin_image_t *img, const skin_image_t *ink,
                               const char *ink_label, const skin_edit_tattoo_t *params, int *resampled,
                               skin_edit_stats_t *stats);

/* ---------------------------------------------------------------- one value */
/* The per-value rules of the edits above, shared with the grid edits (skin/grid_edit.h),
 * so a texel and a voxel change by the same arithmetic: double, stored as float, the plain
 * formula at full weight. `clamped` (may be NULL) is set to 1 when the result was clamped
 * at 1, left alone otherwise. */

/* Tanning: min(1, v · factor). */
float skin_edit_value_tan(float v, double factor, int *clamped);

/* Flushing at mask weight w ∈ (0, 1]: min(1, v · (1 + w (factor - 1))), v · factor at w = 1. */
float skin_edit_value_flush(float v, double factor, double w, int *clamped);

/* Oxygenation at mask weight w ∈ (0, 1]: (1 - w) v + w gamma, gamma itself at w = 1. */
float skin_edit_value_oxygenation(float v, double gamma, double w);

/* Parameter checks of the edits, SKIN_ERR_BAD_VALUE naming `option`: a factor in
 * [0, SKIN_EDIT_FACTOR_MAX], γ in [0, 1], a thickness in [SKIN_EDIT_THICKNESS_MIN_MM,
 * SKIN_EDIT_THICKNESS_MAX_MM] mm. */
skin_result_t skin_edit_check_factor(skin_context_t *ctx, const char *option, double factor);
skin_result_t skin_edit_check_oxygenation(skin_context_t *ctx, const char *option, double gamma);
skin_result_t skin_edit_check_thickness(skin_context_t *ctx, const char *option, double thickness_mm);

/* ---------------------------------------------------------------- helpers */

/*
 * Check a coefficient texture before editing: melanin, blend, hemoglobin present; every
 * value finite; melanin, blend, hemoglobin and oxygenation in [0, 1]; thickness within
 * the thickness range; ink channels >= 0. `label` names it in the message.
 */
skin_result_t skin_edit_validate(skin_context_t *ctx, const skin_image_t *img, const char *label);

/* Append "; text" (or "text" first) to the SKIN_EDIT_ATTR_EDITS attribute. */
skin_result_t skin_edit_record(skin_context_t *ctx, skin_image_t *img, const char *text);

SKIN_EXTERN_C_END

#endif
