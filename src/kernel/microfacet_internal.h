/*
 * microfacet_internal.h — pieces microfacet.c (evaluation, sampling) and microfacet_albedo.c
 * (the albedo tables and compensation constants) share: scattering about a microfacet normal.
 * Private to src/kernel/.
 */
#ifndef SKIN_KERNEL_MICROFACET_INTERNAL_H
#define SKIN_KERNEL_MICROFACET_INTERNAL_H

#include "skin/microfacet.h"
/* Mirror wo about the microfacet normal m (dot_o = wo.m). */
SKIN_DEVICE skin_vec3_t reflect_about(skin_vec3_t wo, skin_vec3_t m, float dot_o)
{
    return skin_vec3_madd(skin_vec3_neg(wo), m, 2.0f * dot_o);
}

/* Snell about m: wi = -wo / etap + (|wo.m| / etap - cos_t) (+-m), on the far side of m;
 * cos_t from skin_fresnel_dielectric_cos_t, *etap = n on the far side / n on wo's side. */
SKIN_DEVICE skin_vec3_t refract_about(skin_vec3_t wo, skin_vec3_t m, float dot_o, float cos_t, float eta, float *etap)
{
    float side = dot_o > 0.0f ? 1.0f : -1.0f;
    *etap = dot_o > 0.0f ? eta : 1.0f / eta;
    return skin_vec3_madd(skin_vec3_scale(wo, -1.0f / *etap), m, side * (fabsf(dot_o) / *etap - cos_t));
}

#endif
