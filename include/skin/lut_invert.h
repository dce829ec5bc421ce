/*
 * lut_invert.h — from albedo to coefficients: inverting the lookup table per texel
 * (SPEC §7 `lut invert`; paper §3.2, §4).
 *
 * Given a linear RGB albedo, find (Cm, βm, Ch) whose interpolated table value
 * (skin_lut_forward) matches it. Three methods:
 *
 *  - SKIN_LUT_INVERT_NEAREST — the paper's brute-force lookup: for every texel the exact
 *    nearest table entry, exhaustive over all entries. Distance: ΔE76 (Euclidean CIELAB of
 *    the linear RGB), because the entries are compared as colours a person sees: equal
 *    linear-RGB distances are very unequal perceptually in the dark blue channel skin
 *    lives in. Outputs node values, so the maps band (by design: it is the baseline).
 *  - SKIN_LUT_INVERT_FAST (the default) — continuous: a coarse inverse table (a 3-D grid
 *    over CIELAB, each cell holding the table node nearest its centre, empty cells filled
 *    from their nearest filled neighbours) gives a start; then damped Gauss-Newton
 *    (Levenberg-Marquardt) steps on the trilinear forward, in the axes' spacing
 *    coordinates u ∈ [0, 1]³ with box constraints (active set on the bounds), minimise
 *        |Lab(F(u)) - Lab(target)|² + w² (u_blend - prior)²
 *    The blend axis is weakly identifiable (at low melanin not at all): the second term
 *    regularises it toward `blend_prior` with the small weight w = `blend_weight`
 *    (ΔE per unit of the blend coordinate), so flat regions get blend 0.5 rather than
 *    noise. Out-of-gamut albedos end at the in-gamut answer of least ΔE76. Because the
 *    blend valley has several basins, each grid cell holds one start per blend group and
 *    the lowest total cost wins (lut_invert.c). Texels of identical colour are solved once.
 *  - SKIN_LUT_INVERT_MLP — the paper's PNNet idea: a small per-texel MLP (mlp.h) maps CIELAB
 *    to coefficients in one pass, no iteration.
 *
 * Then optional smoothing (SKIN_LUT_SMOOTH_GUIDED): He et al.'s guided filter (ECCV 2010,
 * colour guide) on each coefficient map with the sRGB-encoded albedo as the guide —
 * edge-aware, it stands in for the paper's U-Net refinement. Default: guided for mlp
 * (its per-texel output carries regression noise), none for fast (already smooth, and
 * filtering would only add residual) and nearest (the baseline stays as the paper's).
 *
 * The residual of a texel is ΔE00 (CIEDE2000, colour.h) between the target and the
 * forward of the final coefficients; a texel whose residual exceeds `gamut_threshold`
 * (1 ΔE00 by default: about a just-noticeable difference) counts as out of gamut.
 *
 * Threads: OpenMP over texels; every texel's answer is a pure function of its colour
 * (and the guided filter a fixed-order computation), so the output is bit-identical for
 * any thread count.
 */
#ifndef SKIN_LUT_INVERT_H
#define SKIN_LUT_INVERT_H

#include <stddef.h>

#include "skin/compat.h"
#include "skin/context.h"
#include "skin/image.h"
#include "skin/lut.h"

SKIN_EXTERN_C_BEGIN

typedef struct skin_mlp skin_mlp_t;

typedef enum skin_lut_invert_method {
    SKIN_LUT_INVERT_FAST = 0,
    SKIN_LUT_INVERT_NEAREST,
    SKIN_LUT_INVERT_MLP,
    SKIN_LUT_INVERT_JOINT
} skin_lut_invert_method_t;

typedef enum skin_lut_smooth {
    SKIN_LUT_SMOOTH_DEFAULT = 0, /* guided for mlp, none otherwise */
    SKIN_LUT_SMOOTH_NONE,
    SKIN_LUT_SMOOTH_GUIDED
} skin_lut_smooth_t;

typedef struct skin_lut_invert_params {
    skin_lut_invert_method_t method;
    skin_lut_smooth_t smooth;
    int iterations;          /* fast: most Levenberg-Marquardt steps per texel (default 12) */
    double blend_prior;      /* fast, joint: the blend the regulariser pulls toward (0.5) */
    double blend_weight;     /* fast, joint: its weight w, ΔE per unit blend coordinate (0.05) */
    double gamut_threshold;  /* ΔE00 above which a texel counts as out of gamut (1.0) */
    int blend_cells;         /* joint: cells of the blend field along the longer side (8) */
    double field_weight;     /* joint: pull w of the blend field toward blend_prior, ΔE per unit
                                blend per texel (0.5): where colour says nothing, typical skin */
    double blend_smooth;     /* joint: weight s of blend steps between neighbouring field nodes,
                                ΔE per unit blend per texel (0.05) */
    int field_iterations;    /* joint: most Gauss-Newton steps of the blend field (20) */
    int guided_radius;       /* guided filter: box radius in texels (2) */
    double guided_eps;       /* guided filter: regulariser ε on the guide's variance (1e-3) */
    const skin_mlp_t *mlp;   /* mlp: the trained network (required for that method) */
    int threads;             /* <= 0: all cores */
    double albedo_scale;     /* skin_lut_invert_albedo only: the albedo is multiplied by this
                                first; 0 (default): auto, the scale in [0.2, 2] that best fits
                                the table's gamut (a scanned albedo's exposure is arbitrary) */
} skin_lut_invert_params_t;

typedef struct skin_lut_invert_stats {
    size_t texels;
    size_t colours;          /* distinct albedo colours (each is solved once) */
    size_t out_of_gamut;     /* residual > gamut_threshold */
    double mean_residual;    /* mean ΔE00 over all texels */
    double max_residual;
    double mean_residual_in_gamut; /* mean ΔE00 over the texels not out of gamut */
    size_t filled;           /* out-of-gamut texels at an axis end, filled from neighbouring skin */
    double seconds;          /* wall time of the inversion (and smoothing) */
    double albedo_scale;     /* skin_lut_invert_albedo: the scale applied (1: none) */
} skin_lut_invert_stats_t;

skin_lut_invert_params_t skin_lut_invert_params_default(void);

/* Check the parameters (message names the option: "--method: ..."). */
skin_result_t skin_lut_invert_validate(skin_context_t *ctx, const skin_lut_invert_params_t *params);

/* "fast" / "nearest" / "mlp" and back; parse returns 0 on an unknown name. */
const char *skin_lut_invert_method_name(skin_lut_invert_method_t method);
int skin_lut_invert_method_parse(const char *name, skin_lut_invert_method_t *out);

/* ---------------------------------------------------------------- the coarse inverse */

/* What inversion precomputes from a table: CIELAB of every entry and the coarse inverse
 * grid. Owns its arrays; points at (does not own) the table, which must outlive it. */
#define SKIN_LUT_INVERSE_STARTS 3 /* starts per cell: the blend axis cut into this many groups */

typedef struct skin_lut_inverse {
    const skin_lut_t *lut;
    float *entry_lab;        /* 3 × entry_count: L* of every entry, then a*, then b* */
    int dims[3];             /* cells of the grid along L*, a*, b* */
    double lab_lo[3];        /* grid corner (CIELAB) */
    double lab_cell[3];      /* cell size (CIELAB units) */
    float *start;            /* cells × SKIN_LUT_INVERSE_STARTS × 3: start coordinates u per cell and
                                blend group (NaN: the group has no entry) */
} skin_lut_inverse_t;

/* Build it (well under a second for the paper's table). Errors: SKIN_ERR_NOMEM,
 * SKIN_ERR_BAD_INPUT for a table with non-finite values. */
skin_result_t skin_lut_inverse_build(skin_context_t *ctx, const skin_lut_t *lut, skin_lut_inverse_t *out);
void skin_lut_inverse_destroy(skin_lut_inverse_t *inv);

/* ---------------------------------------------------------------- per texel */

/* fast: coefficients (values, not coordinates) for a linear RGB albedo; *residual_e76
 * (may be NULL) receives the final ΔE76 of the fit. */
void skin_lut_invert_texel_fast(const skin_lut_inverse_t *inv, const skin_lut_invert_params_t *params,
                                const double rgb[3], double coef[3], double *residual_e76);

/* nearest: the index of the entry nearest in ΔE76 (lowest index on ties) and its node
 * coefficients. */
size_t skin_lut_invert_texel_nearest(const skin_lut_inverse_t *inv, const double rgb[3], double coef[3]);

/* ---------------------------------------------------------------- images */

/*
 * Invert an image: rgb holds width × height interleaved linear R, G, B (finite; the
 * caller rejects NaN); coef receives width × height × 3 (melanin, blend, hemoglobin);
 * residual (may be NULL) width × height ΔE00; gamut (may be NULL) width × height codes of
 * skin_lut_gamut_fallback, which every method but nearest applies. Progress through ctx->progress; honours
 * ctx->interrupted (SKIN_ERR_INTERRUPTED). Errors: bad params, SKIN_ERR_NOMEM,
 * SKIN_ERR_BAD_VALUE for a non-finite texel ("albedo: texel (x, y) is not finite").
 */
skin_result_t skin_lut_invert_image(skin_context_t *ctx, const skin_lut_t *lut, const skin_lut_invert_params_t *params,
                                    int width, int height, const float *rgb, float *coef, float *residual,
                                    unsigned char *gamut, skin_lut_invert_stats_t *stats);

/*
 * Read an albedo file (PNG/JPEG decoded from sRGB, EXR linear; channels R, G, B by name,
 * all finite) and invert it into `coef`: a coefficient image (melanin, blend, hemoglobin)
 * whose attributes name the table (`lut_name`), method, smoothing and albedo. `residual`
 * (may be NULL) receives a one-channel "dE00" image, `gamut` (may be NULL) a one-channel
 * "gamut" image of the codes below (0, 1, 2). All are zeroed on failure.
 */
skin_result_t skin_lut_invert_albedo(skin_context_t *ctx, const skin_lut_t *lut, const char *lut_name,
                                     const skin_lut_invert_params_t *params, const char *albedo_path,
                                     skin_image_t *coef, skin_image_t *residual, skin_image_t *gamut,
                                     skin_lut_invert_stats_t *stats);

/* Forward an image: coef (width × height × 3: melanin, blend, hemoglobin) → rgb (× 3,
 * linear). Non-finite coefficients: SKIN_ERR_BAD_VALUE naming the texel. */
skin_result_t skin_lut_forward_image(skin_context_t *ctx, const skin_lut_t *lut, int width, int height,
                                     const float *coef, float *rgb);

/* ---------------------------------------------------------------- out of gamut, uncertainty */

/* Gamut codes per texel (lut_gamut.c). "At the upper end": within this fraction of the span. */
#define SKIN_LUT_GAMUT_END 0.01
enum {
    SKIN_LUT_GAMUT_IN = 0,      /* residual <= the gamut threshold */
    SKIN_LUT_GAMUT_NEAREST = 1, /* out of gamut: the nearest skin the model makes (with the prior) */
    SKIN_LUT_GAMUT_FILLED = 2   /* out of gamut with Cm or Ch at its axis' upper end: filled from neighbouring skin */
};

/* Classify every texel by its residual (ΔE00) against `threshold` and fill the texels
 * whose melanin or hemoglobin sits at the upper end of its axis from neighbouring texels
 * (push-pull); their residual is recomputed. *filled counts them. With no texel to take
 * from, nothing is filled. Errors: NOMEM. */
skin_result_t skin_lut_gamut_fallback(skin_context_t *ctx, const skin_lut_t *lut, double threshold, int width,
                                      int height, const float *rgb, float *coef, float *residual,
                                      unsigned char *gamut, size_t *filled);

/* Per texel, how far each coefficient can move (the others following) while the colour
 * stays within ΔE00 SKIN_LUT_UNCERTAINTY_DE, linearised; at most the axis' span
 * (lut_uncertainty.c). out: width × height × 3 (melanin, blend, hemoglobin). */
#define SKIN_LUT_UNCERTAINTY_DE 0.5
void skin_lut_uncertainty_texel(const skin_lut_t *lut, const double coef[3], double half_width[3]);
void skin_lut_uncertainty_image(const skin_lut_t *lut, int width, int height, const float *coef, float *out,
                                int threads);

/* The joint refinement (lut_joint.c): coef (width × height × 3 values) holds per-texel
 * starts (the fast method's answers) and receives the joint answer: blend from a smooth
 * field, melanin and hemoglobin per texel. rgb as skin_lut_invert_image. Errors: NOMEM,
 * INTERRUPTED. */
skin_result_t skin_lut_invert_joint(skin_context_t *ctx, const skin_lut_t *lut, const skin_lut_invert_params_t *params,
                                    int width, int height, const float *rgb, float *coef);

/* He et al.'s guided filter, colour guide: filter `channels` interleaved maps in place
 * (src and dst may not alias; dst receives width × height × channels), guided by
 * width × height × 3 `guide` values. radius >= 0 texels, eps > 0. Errors: NOMEM. */
skin_result_t skin_guided_filter(skin_context_t *ctx, int width, int height, const float *guide, const float *src,
                                 int channels, int radius, double eps, float *dst);

/* ---------------------------------------------------------------- the spacing coordinate */

/* A value's spacing coordinate u ∈ [0, 1] on an axis (the x of lut.h "Axes"; clamped),
 * and back. */
double skin_lut_unit_from_value(const skin_lut_axis_t *axis, double v);
double skin_lut_value_from_unit(const skin_lut_axis_t *axis, double u);

/* The forward interpolant in spacing coordinates u (clamped to [0, 1]³): rgb and, when
 * jacobian is not NULL, jacobian[c][a] = ∂rgb[c] / ∂u[a] (one-sided at cell faces, 0
 * outside [0, 1]). Smooth inside cells, finite everywhere: what Gauss-Newton steps on. */
void skin_lut_forward_unit(const skin_lut_t *lut, const double unit[3], double rgb[3], double jacobian[3][3]);

SKIN_EXTERN_C_END

#endif
