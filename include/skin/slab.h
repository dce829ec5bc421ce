/*
 * slab.h — Monte Carlo reflectance of a plane-parallel two-layer skin slab (SPEC §7).
 *
 * Geometry (millimetres): the surface at z = 0 with air above; the epidermis fills
 * -t < z < 0 and the dermis -t - d < z < -t (d = INFINITY: semi-infinite, the default).
 * The layers are index-matched to each other; the top surface (and, for a finite
 * dermis, the bottom one) is the rough dielectric interface of microfacet.h. A
 * collimated unit beam arrives along -z.
 *
 * Reported per channel (R, G, B), as MCML reports them:
 *   specular — light reflected by the first interaction with the top surface;
 *   rd       — diffuse reflectance: light that entered the slab and left through the top;
 *   tt       — total transmittance through the bottom (0 for a semi-infinite dermis);
 * with standard errors estimated from the per-path contributions.
 *
 * The walk is the transport core's: a layered medium (medium.h), free flights by the
 * tracking routines (tracking.h), phase functions (phase.h) and the interface BSDF.
 * Paths are grouped in fixed batches seeded from (seed, path index), and batch sums are
 * reduced in batch order, so a result is bit-identical for any thread count.
 */
#ifndef SKIN_SLAB_H
#define SKIN_SLAB_H

#include <stdint.h>

#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

typedef enum skin_slab_estimator {
    SKIN_SLAB_SPECTRAL = 0,   /* spectral tracking: one path carries all three channels */
    SKIN_SLAB_PER_CHANNEL = 1 /* one delta-tracked path per channel ("wavelength-dependent") */
} skin_slab_estimator_t;

typedef struct skin_slab_params {
    double thickness_mm;          /* epidermis t > 0 */
    double dermis_thickness_mm;   /* > 0, INFINITY for semi-infinite */
    double ior;                   /* tissue refractive index >= 1 (1: no interface at all) */
    double roughness;             /* interface roughness in [0, 1] (alpha = roughness) */
    int distribution;             /* skin_microfacet_distribution_t of microfacet.h */
    double g;                     /* Henyey-Greenstein anisotropy, both layers, (-1, 1) */
    double mu_a_epidermis[3];     /* mm⁻¹ per channel, >= 0 */
    double mu_s_epidermis[3];     /* mm⁻¹ per channel, >= 0 (the scattering coefficient, not μs') */
    double mu_a_dermis[3];
    double mu_s_dermis[3];
    uint64_t paths;               /* paths per channel (per-channel) or in all (spectral) */
    uint64_t seed;
    int threads;                  /* <= 0: all cores */
    skin_slab_estimator_t estimator;
    int channel_mask;             /* bit c set: simulate channel c (per-channel estimator); 7 = all */
} skin_slab_params_t;

typedef struct skin_slab_result {
    double rd[3], rd_stderr[3];
    double tt[3], tt_stderr[3];
    double specular[3];
    double absorbed[3];           /* 1 - rd - tt - specular, including interface energy loss */
    uint64_t paths;               /* paths traced in all */
    uint64_t scattering_events;   /* real scattering collisions, all paths */
    uint64_t null_events;         /* null collisions, all paths */
    uint64_t lost_paths;          /* paths given up after 2^20 scatterings (only without absorption) */
    double seconds;               /* wall time of the walk */
    double events_per_second;     /* (real + null) collisions per second of wall time */
} skin_slab_result_t;

/* Defaults: t 0.1 mm, semi-infinite dermis, ior 1.4, roughness 0.35, Beckmann, g 0,
 * no absorption or scattering set, 1e6 paths, seed 1, all threads, spectral. */
skin_slab_params_t skin_slab_params_default(void);

/* Check every parameter; the message names the option ("--thickness-mm: ..."). */
skin_result_t skin_slab_validate(skin_context_t *ctx, const skin_slab_params_t *params);

/* Validate and run. Reports progress through ctx->progress; honours ctx->interrupted
 * (returns SKIN_ERR_INTERRUPTED with the result of the batches finished so far). */
skin_result_t skin_slab_run(skin_context_t *ctx, const skin_slab_params_t *params, skin_slab_result_t *out);

SKIN_EXTERN_C_END

#endif
