/*
 * vecmath.h — 3-vectors, RGB spectra and orthonormal frames for the kernel.
 *
 * Vectors are float (positions in scene units or mm, as the caller says); spectra hold
 * one value per rendered channel (R, G, B at 700, 546.1, 435.8 nm). Everything here is
 * header-only and SKIN_DEVICE so the tracking loops inline it.
 */
#ifndef SKIN_VECMATH_H
#define SKIN_VECMATH_H

#include "skin/compat.h"

typedef struct skin_vec3_s {
    float x, y, z;
} skin_vec3_t;

/* One value per channel (R, G, B). Coefficients in mm⁻¹, weights unitless. */
typedef struct skin_rgb_s {
    float v[SKIN_CHANNELS];
} skin_rgb_t;

SKIN_DEVICE skin_vec3_t skin_vec3(float x, float y, float z)
{
    skin_vec3_t r = {x, y, z};
    return r;
}
SKIN_DEVICE skin_vec3_t skin_vec3_add(skin_vec3_t a, skin_vec3_t b) { return skin_vec3(a.x + b.x, a.y + b.y, a.z + b.z); }
SKIN_DEVICE skin_vec3_t skin_vec3_sub(skin_vec3_t a, skin_vec3_t b) { return skin_vec3(a.x - b.x, a.y - b.y, a.z - b.z); }
SKIN_DEVICE skin_vec3_t skin_vec3_scale(skin_vec3_t a, float s) { return skin_vec3(a.x * s, a.y * s, a.z * s); }
SKIN_DEVICE skin_vec3_t skin_vec3_neg(skin_vec3_t a) { return skin_vec3(-a.x, -a.y, -a.z); }
SKIN_DEVICE skin_vec3_t skin_vec3_madd(skin_vec3_t a, skin_vec3_t d, float t) { return skin_vec3(a.x + d.x * t, a.y + d.y * t, a.z + d.z * t); }
SKIN_DEVICE float skin_vec3_dot(skin_vec3_t a, skin_vec3_t b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
SKIN_DEVICE skin_vec3_t skin_vec3_cross(skin_vec3_t a, skin_vec3_t b)
{
    return skin_vec3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
SKIN_DEVICE float skin_vec3_length(skin_vec3_t a) { return sqrtf(skin_vec3_dot(a, a)); }
SKIN_DEVICE skin_vec3_t skin_vec3_normalize(skin_vec3_t a)
{
    float len = skin_vec3_length(a);
    return len > 0.0f ? skin_vec3_scale(a, 1.0f / len) : a;
}

SKIN_DEVICE skin_rgb_t skin_rgb(float r, float g, float b)
{
    skin_rgb_t s = {{r, g, b}};
    return s;
}
SKIN_DEVICE skin_rgb_t skin_rgb_splat(float v) { return skin_rgb(v, v, v); }
SKIN_DEVICE skin_rgb_t skin_rgb_mul(skin_rgb_t a, skin_rgb_t b)
{
    return skin_rgb(a.v[0] * b.v[0], a.v[1] * b.v[1], a.v[2] * b.v[2]);
}
SKIN_DEVICE skin_rgb_t skin_rgb_add(skin_rgb_t a, skin_rgb_t b)
{
    return skin_rgb(a.v[0] + b.v[0], a.v[1] + b.v[1], a.v[2] + b.v[2]);
}
SKIN_DEVICE skin_rgb_t skin_rgb_scale(skin_rgb_t a, float s) { return skin_rgb(a.v[0] * s, a.v[1] * s, a.v[2] * s); }
SKIN_DEVICE float skin_rgb_max(skin_rgb_t a)
{
    float m = a.v[0] > a.v[1] ? a.v[0] : a.v[1];
    return m > a.v[2] ? m : a.v[2];
}
SKIN_DEVICE float skin_rgb_average(skin_rgb_t a) { return (a.v[0] + a.v[1] + a.v[2]) * (1.0f / 3.0f); }

/* An orthonormal basis (s, t, n) around a unit normal n (Duff et al. 2017). */
typedef struct skin_frame {
    skin_vec3_t s, t, n;
} skin_frame_t;

SKIN_DEVICE skin_frame_t skin_frame_from_normal(skin_vec3_t n)
{
    float sign = copysignf(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float b = n.x * n.y * a;
    skin_frame_t f;
    f.s = skin_vec3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    f.t = skin_vec3(b, sign + n.y * n.y * a, -n.y);
    f.n = n;
    return f;
}
SKIN_DEVICE skin_vec3_t skin_frame_to_local(const skin_frame_t *f, skin_vec3_t v)
{
    return skin_vec3(skin_vec3_dot(v, f->s), skin_vec3_dot(v, f->t), skin_vec3_dot(v, f->n));
}
SKIN_DEVICE skin_vec3_t skin_frame_to_world(const skin_frame_t *f, skin_vec3_t v)
{
    return skin_vec3(f->s.x * v.x + f->t.x * v.y + f->n.x * v.z, f->s.y * v.x + f->t.y * v.y + f->n.y * v.z,
                     f->s.z * v.x + f->t.z * v.y + f->n.z * v.z);
}

#endif
