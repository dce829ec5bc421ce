/*
 * guide.h — Dwivedi-guided sampling of the walk inside a homogeneous layer (Křivánek &
 * d'Eon 2014, "A zero-variance-based sampling scheme for Monte Carlo subsurface
 * scattering"; Meng, Hanika & Dachsbacher 2016, "Improving the Dwivedi sampling scheme").
 *
 * Far from sources, radiance in a half-space of single-scattering albedo alpha (isotropic
 * scattering) decays with depth z as e^(-z / (nu mfp)): nu > 1 is the diffusion length in
 * mean free paths, the root of the transport equation's dispersion relation
 *     (alpha nu / 2) ln((nu + 1) / (nu - 1)) = 1.
 * The zero-variance walk for light leaving through the surface then
 *   - picks the direction's cosine mu to the outward normal from
 *         p(mu) = 1 / ((nu - mu) L),     L = ln((nu + 1) / (nu - 1)),  mu in [-1, 1]
 *     (per unit mu; per steradian divide by 2 pi: the azimuth is uniform), which favours
 *     the way out the more strongly the more the layer absorbs (nu -> 1), and
 *   - stretches the free flight: distances drawn from sigma_t (1 - mu / nu), longer
 *     towards the surface, shorter away from it.
 * Neither is exact for a curved or layered surface, or for the colour channels other than
 * the one nu is fitted to, so the integrator uses them as one strategy mixed with the
 * phase function's own sampling and classic free flights (one-sample MIS, balance
 * heuristic): the weights are bounded by 1 / (1 - fraction) whatever the geometry.
 *
 * nu is solved once per layer (skin_guide_make, host-time bisection); everything per
 * sample is SKIN_DEVICE. Units: mu and nu are unitless, pdfs per unit mu or per steradian
 * as named.
 */
#ifndef SKIN_GUIDE_H
#define SKIN_GUIDE_H

#include "skin/compat.h"
#include "skin/vecmath.h"

SKIN_EXTERN_C_BEGIN

/* The share of scattering events that sample the guided strategy where the phase function
 * has anisotropy g (Cycles' random walk uses this heuristic, 1 - max(1/2, |g|^(1/8)): half
 * for isotropic scattering, less the more the phase function itself points). */
SKIN_DEVICE float skin_guide_fraction(float g)
{
    float a = fabsf(g);
    float eighth = a > 0.0f ? sqrtf(sqrtf(sqrtf(a))) : 0.0f;
    return 1.0f - fmaxf(0.5f, eighth);
}

/* Guiding for one layer: nu and L of the formulas above; nu = 0 means "do not guide"
 * (albedo 0 or 1 to float precision, where nu is 1 or infinite). */
typedef struct skin_guide {
    float nu;       /* diffusion length, mean free paths, > 1 (0: off) */
    float log_term; /* L = ln((nu + 1) / (nu - 1)) */
} skin_guide_t;

/* nu for single-scattering albedo alpha in (0, 1), by bisection on the dispersion relation
 * to double precision; the guide is off outside that range. */
skin_guide_t skin_guide_make(double alpha);

/* A cosine mu to the outward normal from p(mu), for one uniform u in [0, 1). */
SKIN_DEVICE float skin_guide_sample_cos(const skin_guide_t *guide, float u)
{
    float mu = guide->nu - (guide->nu + 1.0f) * expf(-u * guide->log_term);
    return fminf(1.0f, fmaxf(-1.0f, mu));
}

/* p(mu) per steradian (1 / (2 pi (nu - mu) L)). */
SKIN_DEVICE float skin_guide_pdf(const skin_guide_t *guide, float mu)
{
    return SKIN_INV_2PI / ((guide->nu - mu) * guide->log_term);
}

/* The factor on sigma_t of the guided free flight along a direction of cosine mu. */
SKIN_DEVICE float skin_guide_stretch(const skin_guide_t *guide, float mu)
{
    return 1.0f - mu / guide->nu;
}

SKIN_EXTERN_C_END

#endif
