/*
 * phase.h — phase functions of the skin media: isotropic and Henyey-Greenstein.
 *
 * Convention: directions of TRAVEL. `d_in` is the unit direction the light was
 * travelling before the scattering event, `d_out` the one it travels after, and
 * cos(theta) = dot(d_in, d_out): theta = 0 is no deflection. (pbrt's phase functions
 * take wo pointing back along the incoming ray, so its cos(theta) is -dot(wo, wi); we
 * do not.) Values are per steradian; every phase function integrates to 1 over the
 * sphere and is symmetric in its two arguments, so the same function serves camera and
 * light paths.
 *
 *   isotropic          p = 1 / (4 pi)
 *   Henyey-Greenstein  p(cos) = (1 - g^2) / (4 pi (1 + g^2 - 2 g cos)^(3/2)),  g in (-1, 1)
 *
 * g is the mean cosine: g > 0 scatters forward, g < 0 backward, g = 0 is exactly the
 * isotropic function (eval returns 1/(4 pi) to the last bit; sampling switches to the
 * isotropic branch for |g| < SKIN_PHASE_HG_MIN_G, where the inverse CDF cancels badly).
 * Sampling inverts the HG CDF in closed form (no acos: sin(theta) comes from a sqrt),
 * takes two uniforms in [0, 1) and returns d_out with its pdf, which equals eval: the
 * sampling is exact, so a path's weight p / pdf is 1 and the caller needs only the pdf
 * for MIS.
 *
 * A skin_phase_t is a tagged value (kind + g) switched on, not called through a
 * pointer; the medium stores one per layer (SPEC §3: isotropic by default, HG with
 * μs = μs' / (1 - g) when a g is set). Everything per sample here is SKIN_DEVICE.
 */
#ifndef SKIN_PHASE_H
#define SKIN_PHASE_H

#include "skin/compat.h"
#include "skin/vecmath.h"

SKIN_EXTERN_C_BEGIN

/* Below this |g| the HG sampler uses the isotropic inverse CDF (pbrt-v4 uses the same bound). */
#define SKIN_PHASE_HG_MIN_G 1e-3f

typedef enum skin_phase_kind {
    SKIN_PHASE_ISOTROPIC = 0, /* p = 1 / (4 pi); g is ignored (and 0) */
    SKIN_PHASE_HG = 1         /* Henyey-Greenstein with anisotropy g in (-1, 1) */
} skin_phase_kind_t;

typedef struct skin_phase_s {
    skin_phase_kind_t kind; /* which function */
    float g;                /* mean cosine, (-1, 1); 0 for SKIN_PHASE_ISOTROPIC */
} skin_phase_t;

/* A sampled scattering: the new travel direction and its pdf (per steradian, = eval). */
typedef struct skin_phase_sample_s {
    skin_vec3_t d_out; /* unit direction of travel after the event */
    float pdf;         /* pdf of d_out per steradian; equals the phase function value */
} skin_phase_sample_t;

/* The phase function for anisotropy g: SKIN_PHASE_ISOTROPIC when g == 0, SKIN_PHASE_HG
 * otherwise. g must lie in (-1, 1) (host code validates user input; asserted here). */
skin_phase_t skin_phase_make(float g);

/* ---------------------------------------------------------------- building blocks */

/* HG value for cos_theta = dot(d_in, d_out) (travel convention), per steradian. */
SKIN_DEVICE float skin_phase_hg_eval(float g, float cos_theta)
{
    float denom = 1.0f + g * g - 2.0f * g * cos_theta;
    return (1.0f - g * g) * SKIN_INV_4PI / (denom * sqrtf(denom));
}

/* cos(theta) of an HG-distributed deflection from one uniform u in [0, 1) (inverse CDF;
 * cos rises monotonically with u, from -1 at u = 0 to 1 at u -> 1). */
SKIN_DEVICE float skin_phase_hg_sample_cos(float g, float u)
{
    float cos_theta;
    if (fabsf(g) < SKIN_PHASE_HG_MIN_G) {
        cos_theta = 1.0f - 2.0f * u;
    } else {
        float s = (1.0f - g * g) / (1.0f - g + 2.0f * g * u);
        cos_theta = (1.0f + g * g - s * s) / (2.0f * g);
    }
    return fminf(1.0f, fmaxf(-1.0f, cos_theta));
}

/* The direction at deflection cos_theta from the unit d_in and azimuth 2 pi u. */
SKIN_DEVICE skin_vec3_t skin_phase_deflect(skin_vec3_t d_in, float cos_theta, float u)
{
    skin_frame_t frame = skin_frame_from_normal(d_in);
    float sin_theta = sqrtf(fmaxf(0.0f, 1.0f - cos_theta * cos_theta));
    float phi = 2.0f * SKIN_PI * u;
    skin_vec3_t local = skin_vec3(sin_theta * cosf(phi), sin_theta * sinf(phi), cos_theta);
    return skin_frame_to_world(&frame, local);
}

/* ---------------------------------------------------------------- tagged interface */

/* Phase function value for travel directions d_in -> d_out (unit vectors), per sr. */
SKIN_DEVICE float skin_phase_eval(const skin_phase_t *phase, skin_vec3_t d_in, skin_vec3_t d_out)
{
    switch (phase->kind) {
    case SKIN_PHASE_HG:
        return skin_phase_hg_eval(phase->g, skin_vec3_dot(d_in, d_out));
    case SKIN_PHASE_ISOTROPIC:
    default:
        return SKIN_INV_4PI;
    }
}

/* pdf of skin_phase_sample producing d_out from d_in, per sr: identical to eval. */
SKIN_DEVICE float skin_phase_pdf(const skin_phase_t *phase, skin_vec3_t d_in, skin_vec3_t d_out)
{
    return skin_phase_eval(phase, d_in, d_out);
}

/* Sample the travel direction after scattering, given the unit travel direction d_in
 * before it and two uniforms in [0, 1): u1 picks the deflection, u2 the azimuth. */
SKIN_DEVICE skin_phase_sample_t skin_phase_sample(const skin_phase_t *phase, skin_vec3_t d_in, float u1, float u2)
{
    skin_phase_sample_t s;
    float cos_theta;
    if (phase->kind == SKIN_PHASE_HG) {
        cos_theta = skin_phase_hg_sample_cos(phase->g, u1);
        s.pdf = skin_phase_hg_eval(phase->g, cos_theta);
    } else {
        cos_theta = 1.0f - 2.0f * u1;
        s.pdf = SKIN_INV_4PI;
    }
    s.d_out = skin_phase_deflect(d_in, cos_theta, u2);
    return s;
}

SKIN_EXTERN_C_END

#endif
