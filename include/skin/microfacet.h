/*
 * microfacet.h — the skin's outer interface: a rough dielectric BSDF (SPEC §4).
 *
 * Torrance-Sparrow microfacet reflection AND transmission after Walter et al. 2007
 * ("Microfacet models for refraction through rough surfaces", EGSR), so the specular
 * highlight and the refraction into the skin come from one surface. Distributions:
 * Beckmann (default) and GGX (Trowbridge-Reitz), isotropic. Masking-shadowing is Smith's,
 * height-correlated: G(wo, wi) = 1 / (1 + Λ(wo) + Λ(wi)), with the exact Λ of each
 * distribution (Beckmann's through erfc). Fresnel is the exact unpolarised dielectric term.
 *
 * Frame and conventions (pbrt's, for BSDFs):
 *   - local shading frame, n = +z points OUT of the skin, towards the air;
 *   - wo and wi are unit vectors that both point AWAY from the surface: wo towards where
 *     the path came from (the camera side of a camera path), wi towards where it goes
 *     next (the light side). wo.z > 0: wo lies outside, in air; wo.z < 0: inside the skin;
 *   - eta = n_inside / n_outside (1.4 for skin in air). Light meeting the surface from
 *     inside beyond the critical angle, sin(theta) > 1 / eta, is totally reflected;
 *   - eval returns f(wo, wi) per steradian WITHOUT the |cos(theta_i)| factor; sample
 *     returns weight = f |cos(theta_i)| / pdf, so a path multiplies its throughput by it.
 *
 * Roughness: the user's roughness r in [0, 1] is used as the distribution's alpha
 * directly (alpha = r, the RMS slope for Beckmann); 0.35, the default, models skin oil.
 * Below alpha = SKIN_INTERFACE_SMOOTH_ALPHA (and for an index-matched eta = 1, a pure
 * pass-through) the interface is smooth: exact Fresnel reflection and Snell refraction,
 * two delta lobes. Their samples carry SKIN_INTERFACE_SPECULAR, pdf is the discrete
 * probability of the lobe, and eval/pdf return 0, so the caller must not try MIS with
 * them (skin_interface_is_specular tells it up front).
 *
 * Transport mode: across a refraction, radiance scales by (n_wo side / n_wi side)^2; in
 * SKIN_INTERFACE_RADIANCE mode the transmission term carries that factor (Veach 1997
 * §5.2: f(wo, wi) / n_wo^2 = f(wi, wo) / n_wi^2, with n_w the index on w's side), in
 * SKIN_INTERFACE_IMPORTANCE mode it does not (then f_importance(wo, wi) = f_radiance(wi,
 * wo), the adjoint). The path tracer traces from the camera and uses RADIANCE: a camera
 * path entering the skin is weighted by 1/eta^2, leaving it by eta^2; light tracing and
 * the LUT's slab walks, which carry flux from the light, use IMPORTANCE, where the lobe
 * weights of a smooth interface sum to exactly R + T = 1.
 *
 * Sampling: both distributions sample the normals visible from wo (GGX: Heitz 2018,
 * "Sampling the GGX distribution of visible normals"; Beckmann: the slope-space inversion
 * of Heitz & d'Eon 2014), so the weight G / G1(wo) is at most 1 at every angle — sampling
 * D(m) (m.n) instead gives weights growing like 1 / |wo.z|, the fireflies of light leaving
 * skin at grazing angles from inside. Then
 * reflection or refraction about the sampled normal m is chosen with probability F(wo.m)
 * and 1 - F(wo.m) (exact Fresnel), so the weight is free of F; samples whose normal
 * faces away from wo, or whose outgoing direction lands on the wrong side, are
 * absorbed (flags 0, weight 0), which is the energy single-scattering microfacets lose
 * (and the compensation below puts back).
 *
 * Multiple scattering (on by default, skin_interface_t.multiscatter = 1): light that
 * meets the microsurface more than once is missing from the single-scattering lobes
 * (roughness 0.35, n = 1.4: up to 18 % (Beckmann, near 64 deg) or 28 % (GGX, near
 * 72 deg) of the light meeting the surface from inside; of diffuse light 1.4 % / 4.5 %
 * from outside, 7.6 % / 20 % from inside). Energy compensation after Kulla & Conty 2017
 * ("Revisiting physically based shading at Imageworks"), extended to refraction, adds
 * separable, cosine-weighted lobes
 *   reflection    f = c_R[s] (1 - E_s(|wo.z|)) (1 - E_s(|wi.z|))      (wi on wo's side s)
 *   transmission  f = c_T[s] (1 - E_s(|wo.z|)) (1 - E_s'(|wi.z|))     [/ etap^2, radiance]
 * where E_s(mu) is the single-scattering directional albedo (R + T, importance mode) for
 * wo on side s, tabulated when the interface is made. The constants make the importance-
 * mode albedo 1 for every wo on both sides (exactly for the tabulated E, which is good
 * to a few 1e-4) and keep the lobes reciprocal (derivation at the top of microfacet.c).
 * multiscatter = 0 gives the plain single-scattering model (pbrt's and Mitsuba's rough
 * dielectric) for comparison. The smooth limit conserves energy already: unchanged.
 *
 * Units: directions unitless, f and pdf per steradian. Kernel code: no allocation, no
 * I/O; the distribution pieces and Fresnel are SKIN_DEVICE, the BSDF in microfacet.c.
 * skin_interface_make (through skin_interface_precompute) integrates the albedo tables
 * on the host, ~30 ms: make one interface per object, never per hit.
 */
#ifndef SKIN_MICROFACET_H
#define SKIN_MICROFACET_H

#include "skin/compat.h"
#include "skin/vecmath.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_INTERFACE_DEFAULT_ROUGHNESS 0.35f /* skin oil (SPEC §4) */
#define SKIN_INTERFACE_DEFAULT_IOR 1.4f        /* epidermis and dermis (SPEC §3) */
#define SKIN_INTERFACE_SMOOTH_ALPHA 1e-3f      /* below: specular delta lobes */
/* Nodes of each albedo table: mu_k = sin^2(pi k / (2 (N - 1))), k = 0 .. N - 1, dense
 * towards grazing (features as narrow as alpha) and normal incidence (where E goes as
 * sqrt(1 - mu)); linear interpolation between them is good to ~2e-4. */
#define SKIN_INTERFACE_ALBEDO_NODES 128

typedef enum skin_microfacet_distribution {
    SKIN_MICROFACET_BECKMANN = 0, /* D = exp(-tan^2/a^2) / (pi a^2 cos^4), the default */
    SKIN_MICROFACET_GGX = 1       /* D = a^2 / (pi (a^2 cos^2 + sin^2)^2) */
} skin_microfacet_distribution_t;

typedef enum skin_interface_mode {
    SKIN_INTERFACE_RADIANCE = 0,  /* camera paths (the path tracer): transmission / etap^2 */
    SKIN_INTERFACE_IMPORTANCE = 1 /* light paths and flux walks: no radiance scaling */
} skin_interface_mode_t;

/* Bits of skin_interface_sample_t.flags; 0 means no sample (the path is absorbed). */
enum skin_interface_flag {
    SKIN_INTERFACE_REFLECTION = 1u,   /* wi on wo's side */
    SKIN_INTERFACE_TRANSMISSION = 2u, /* wi on the other side */
    SKIN_INTERFACE_SPECULAR = 4u,     /* delta lobe: pdf is a probability, no MIS */
    SKIN_INTERFACE_GLOSSY = 8u        /* rough lobe: pdf per steradian */
};

/* The energy-compensation data of one interface, written by skin_interface_precompute.
 * Index s of each pair: 0 for wo outside (wo.z > 0), 1 for wo inside. Transport-mode
 * independent (everything is in importance mode; radiance transmission divides by etap^2
 * as the single-scattering lobe does). */
typedef struct skin_interface_energy_s {
    float albedo[2][SKIN_INTERFACE_ALBEDO_NODES]; /* E_s(mu_k): single-scattering R + T, [0, 1] */
    float albedo_average[2]; /* Eavg_s = 2 ∫ E_s(mu) mu dmu of the interpolated table */
    float fresnel_average;   /* Favg = 2 ∫ F(mu) mu dmu, smooth interface lit from outside */
    float reflect[2];        /* c_R[s], per steradian: compensation reflection on side s */
    float transmit[2];       /* c_T[s], per steradian, importance: compensation transmission from s */
    float transmit_share[2]; /* t_s = c_T[s] pi (1 - Eavg_s'): transmitted part of side s's compensation */
} skin_interface_energy_t;

/* The interface parameters; plain data, made by skin_interface_make, read-only after
 * (except mode and multiscatter, which the tables do not depend on: a caller may copy an
 * interface and change them; after changing distribution, alpha or eta by hand, call
 * skin_interface_precompute again). */
typedef struct skin_interface_s {
    skin_microfacet_distribution_t distribution; /* Beckmann or GGX */
    float alpha;                                 /* microfacet alpha = roughness, [0, 1] */
    float eta;                                   /* n_inside / n_outside, > 0 */
    skin_interface_mode_t mode;                  /* radiance (camera paths) or importance */
    int multiscatter;                            /* 1 (default): add the compensation lobes; 0: single */
    skin_interface_energy_t energy;              /* tables and constants of the compensation */
} skin_interface_t;

/* One sampled scattering at the interface. */
typedef struct skin_interface_sample_s {
    skin_vec3_t wi; /* local frame, unit, pointing away from the surface */
    float weight;   /* f |cos(theta_i)| / pdf; 0 when flags == 0 */
    float pdf;      /* per steradian (GLOSSY) or the lobe's probability (SPECULAR) */
    float eta;      /* n on wi's side / n on wo's side: 1 on reflection */
    unsigned flags; /* SKIN_INTERFACE_* bits; 0: absorbed */
} skin_interface_sample_t;

/* ---------------------------------------------------------------- Fresnel */

/* Exact unpolarised Fresnel reflectance of a dielectric boundary, also giving the
 * refracted |cos(theta_t)| (0 on total internal reflection).
 * cos_i: cosine between the normal and the direction towards the incident side (away
 * from the surface); cos_i < 0 means the light meets the surface from the side the normal
 * points away from. eta: index on the side the normal points away from over the index
 * on its side (for the skin frame, n_inside / n_outside). Returns 1 on TIR. */
SKIN_DEVICE float skin_fresnel_dielectric_cos_t(float cos_i, float eta, float *cos_t)
{
    float c = fminf(1.0f, fabsf(cos_i));
    float e = cos_i < 0.0f ? 1.0f / eta : eta; /* n_transmitted / n_incident */
    float sin2_t = (1.0f - c * c) / (e * e);
    if (sin2_t >= 1.0f) {
        *cos_t = 0.0f;
        return 1.0f;
    }
    float ct = sqrtf(1.0f - sin2_t);
    float r_parallel = (e * c - ct) / (e * c + ct);
    float r_perpendicular = (c - e * ct) / (c + e * ct);
    *cos_t = ct;
    return 0.5f * (r_parallel * r_parallel + r_perpendicular * r_perpendicular);
}

/* skin_fresnel_dielectric_cos_t without the refracted cosine: F(cos_i, eta), 1 on TIR. */
SKIN_DEVICE float skin_fresnel_dielectric(float cos_i, float eta)
{
    float cos_t;
    return skin_fresnel_dielectric_cos_t(cos_i, eta, &cos_t);
}

/* ---------------------------------------------------------------- distributions */

/* Normal distribution D(m) per steradian of microfacet normal; m unit, local frame.
 * 0 for m.z <= 0. Normalised: the integral of D(m) m.z over the hemisphere is 1. */
SKIN_DEVICE float skin_microfacet_d(skin_microfacet_distribution_t distribution, float alpha, skin_vec3_t m)
{
    if (m.z <= 0.0f)
        return 0.0f;
    float a2 = alpha * alpha;
    float cos2 = m.z * m.z;
    float sin2 = m.x * m.x + m.y * m.y; /* exact near the normal, unlike 1 - cos2 */
    if (distribution == SKIN_MICROFACET_GGX) {
        float t = a2 * cos2 + sin2;
        return a2 / (SKIN_PI * t * t);
    }
    return expf(-sin2 / (cos2 * a2)) / (SKIN_PI * a2 * cos2 * cos2);
}

/* Smith's Λ(w) for a unit direction w on either side (it depends on |tan(theta)| only);
 * G1(w) = 1 / (1 + Λ(w)). Infinite at grazing (w.z = 0). */
SKIN_DEVICE float skin_microfacet_lambda(skin_microfacet_distribution_t distribution, float alpha, skin_vec3_t w)
{
    float cos2 = w.z * w.z;
    float sin2 = w.x * w.x + w.y * w.y;
    if (cos2 <= 0.0f)
        return INFINITY;
    if (sin2 <= 0.0f)
        return 0.0f;
    if (distribution == SKIN_MICROFACET_GGX) {
        float x = alpha * alpha * sin2 / cos2; /* alpha^2 tan^2 */
        return x / (2.0f * (1.0f + sqrtf(1.0f + x)));
    }
    /* Beckmann: a = 1 / (alpha tan), Λ = (exp(-a^2) / (a sqrt(pi)) - erfc(a)) / 2. */
    float a = sqrtf(cos2 / sin2) / alpha;
    float lambda = 0.5f * (expf(-a * a) / (a * 1.77245385090551602729f) - erfcf(a));
    return fmaxf(0.0f, lambda);
}

/* Smith masking of one direction, G1(w) = 1 / (1 + Λ(w)), in [0, 1]. */
SKIN_DEVICE float skin_microfacet_g1(skin_microfacet_distribution_t distribution, float alpha, skin_vec3_t w)
{
    return 1.0f / (1.0f + skin_microfacet_lambda(distribution, alpha, w));
}

/* Height-correlated Smith masking-shadowing G(wo, wi) = 1 / (1 + Λ(wo) + Λ(wi)). */
SKIN_DEVICE float skin_microfacet_g(skin_microfacet_distribution_t distribution, float alpha, skin_vec3_t wo,
                                    skin_vec3_t wi)
{
    return 1.0f / (1.0f + skin_microfacet_lambda(distribution, alpha, wo) + skin_microfacet_lambda(distribution, alpha, wi));
}

/* ---------------------------------------------------------------- microfacet normals */

/* Sample a microfacet normal m (m.z > 0) visible from wo (either side) from two uniforms
 * in [0, 1). */
skin_vec3_t skin_microfacet_sample_normal(skin_microfacet_distribution_t distribution, float alpha, skin_vec3_t wo,
                                          float u1, float u2);

/* pdf of skin_microfacet_sample_normal per steradian of m: G1(wo) |wo.m| D(m) / |wo.z|
 * (the caller checks that m faces wo). */
float skin_microfacet_pdf_normal(skin_microfacet_distribution_t distribution, float alpha, skin_vec3_t wo,
                                 skin_vec3_t m);

/* ---------------------------------------------------------------- the interface BSDF */

/* The interface for a distribution, a roughness in [0, 1] (alpha = roughness), the
 * indices of refraction inside (skin) and outside (air), both > 0, and a transport mode,
 * with multiscatter = 1 and its tables computed (skin_interface_precompute, ~30 ms).
 * Ranges are the host's to validate; asserted here. */
skin_interface_t skin_interface_make(skin_microfacet_distribution_t distribution, float roughness, float ior_inside,
                                     float ior_outside, skin_interface_mode_t mode);

/* SPEC defaults: Beckmann, roughness 0.35, skin 1.4 under air 1.0, radiance mode,
 * multiple-scattering compensation on. */
skin_interface_t skin_interface_default(void);

/* Host side: fill bsdf->energy from its distribution, alpha and eta. The albedo E_s(mu_k)
 * of every node is integrated deterministically over microfacet normals (Gauss-Legendre
 * panels split where the integrand has kinks; ~1e-4 absolute); a smooth interface gets
 * E = 1 and no compensation. Deterministic: the same inputs give the same bits. */
void skin_interface_precompute(skin_interface_t *bsdf);

/* The tabulated single-scattering directional albedo E(wo) (R + T, importance mode) for
 * a direction with cosine cos_o (> 0 outside, < 0 inside), linearly interpolated; 1 for a
 * smooth interface. A table lookup: cheap enough per sample. */
float skin_interface_single_albedo(const skin_interface_t *bsdf, float cos_o);

/* Non-zero when the interface is smooth (delta lobes only: eval and pdf are 0, no MIS). */
SKIN_DEVICE int skin_interface_is_specular(const skin_interface_t *bsdf)
{
    return bsdf->alpha < SKIN_INTERFACE_SMOOTH_ALPHA || bsdf->eta == 1.0f;
}

/* f(wo, wi) per steradian, without |cos(theta_i)|; wo, wi unit, local frame, pointing
 * away from the surface. 0 for a specular interface and for impossible pairs. */
float skin_interface_eval(const skin_interface_t *bsdf, skin_vec3_t wo, skin_vec3_t wi);

/* The solid-angle pdf with which skin_interface_sample(wo) returns wi. 0 when specular. */
float skin_interface_pdf(const skin_interface_t *bsdf, skin_vec3_t wo, skin_vec3_t wi);

/* eval and pdf at once (they share the half vector, D and F): returns f, writes *pdf. */
float skin_interface_eval_pdf(const skin_interface_t *bsdf, skin_vec3_t wo, skin_vec3_t wi, float *pdf);

/* Sample wi for wo from three uniforms in [0, 1): u1, u2 pick the microfacet normal
 * (unused when smooth), u3 chooses reflection (u3 < F) or transmission. With
 * multiscatter, u3 < 1 - E(wo) picks the compensation lobes instead (u3 rescaled then
 * chooses reflection or transmission by their energy shares, u1, u2 a cosine-weighted
 * direction); pdf is the mixture of both strategies, as skin_interface_pdf returns it,
 * and weight = f |cos(theta_i)| / pdf with f the full BSDF. */
skin_interface_sample_t skin_interface_sample(const skin_interface_t *bsdf, skin_vec3_t wo, float u1, float u2,
                                              float u3);

SKIN_EXTERN_C_END

#endif
