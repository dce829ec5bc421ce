/*
 * light.c — sampling and evaluating the lights of light.h per shading point (SPEC §6).
 *
 * Environment maps are sampled by inverting piecewise-constant CDFs (pbrt's
 * Distribution2D idea): a binary search in the marginal CDF picks the row, one in that
 * row's conditional CDF the texel, and the remainder of each uniform places the point
 * linearly inside the texel, so the density over the unit square is pdf_uv of the texel.
 * The solid-angle density follows from dω = 2 pi^2 sin(theta) du dv. The background light
 * is sampled uniformly over the sphere (pdf 1 / (4 pi)); it knows no surface normal.
 *
 * An infinite light's sample is finished by skin_light_eval_infinite at the sampled
 * direction, so its radiance and pdf are bit-identical to what a path escaping along the
 * same direction sees (the MIS weights of both strategies agree exactly).
 *
 * Kernel rules: no allocation, no I/O, no recursion, no function pointers; compiles as C++.
 */
#include "skin/light.h"

#include <stddef.h>

/* ---------------------------------------------------------------- helpers */

/* Largest i in [0, n) with cdf[i] <= x, for a non-decreasing cdf of n + 1 entries with
 * cdf[0] = 0 and x in [0, 1): the bin [cdf[i], cdf[i+1]) holding x, never an empty one. */
static int skin_light_cdf_find(const float *cdf, int n, float x)
{
    int lo = 0, hi = n - 1;
    while (lo < hi) {
        int mid = lo + (hi - lo + 1) / 2;
        if (cdf[mid] <= x)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}

/* Position of x inside bin i as a fraction in [0, 1). */
static float skin_light_cdf_remainder(const float *cdf, int i, float x)
{
    float width = cdf[i + 1] - cdf[i];
    float r = width > 0.0f ? (x - cdf[i]) / width : 0.5f;
    return fminf(fmaxf(r, 0.0f), 0.99999994f);
}

static int skin_light_texel_index(float t, int n)
{
    int i = (int)(t * (float)n);
    return i < 0 ? 0 : (i >= n ? n - 1 : i);
}

static skin_rgb_t skin_light_black(void) { return skin_rgb_splat(0.0f); }

/* Uniform direction on the unit sphere from two uniforms in [0, 1). */
static skin_vec3_t skin_light_uniform_sphere(float u1, float u2)
{
    float z = 1.0f - 2.0f * u1;
    float r = sqrtf(fmaxf(0.0f, 1.0f - z * z));
    float phi = 2.0f * SKIN_PI * u2;
    return skin_vec3(r * cosf(phi), r * sinf(phi), z);
}

static void skin_light_sample_clear(skin_light_sample_t *ls, int index)
{
    ls->wi = skin_vec3(0.0f, 0.0f, 1.0f);
    ls->Li = skin_light_black();
    ls->pdf = 0.0f;
    ls->distance = 0.0f;
    ls->is_delta = 0;
    ls->light_index = index;
}

/* ---------------------------------------------------------------- environment map */

skin_rgb_t skin_light_envmap_lookup(const skin_light_envmap_t *env, skin_light_uv_t uv)
{
    int x = skin_light_texel_index(uv.u, env->width), y = skin_light_texel_index(uv.v, env->height);
    const float *texel = env->radiance + ((size_t)y * (size_t)env->width + (size_t)x) * 3u;
    return skin_rgb(texel[0], texel[1], texel[2]);
}

float skin_light_envmap_pdf_uv(const skin_light_envmap_t *env, skin_light_uv_t uv)
{
    int x = skin_light_texel_index(uv.u, env->width), y = skin_light_texel_index(uv.v, env->height);
    return env->pdf_uv[(size_t)y * (size_t)env->width + (size_t)x];
}

skin_light_uv_t skin_light_envmap_sample_uv(const skin_light_envmap_t *env, float u1, float u2, float *pdf_uv)
{
    skin_light_uv_t uv;
    int y = skin_light_cdf_find(env->marginal_cdf, env->height, u1);
    float dv = skin_light_cdf_remainder(env->marginal_cdf, y, u1);
    const float *row = env->conditional_cdf + (size_t)y * (size_t)(env->width + 1);
    int x = skin_light_cdf_find(row, env->width, u2);
    float du = skin_light_cdf_remainder(row, x, u2);
    uv.u = ((float)x + du) / (float)env->width;
    uv.v = ((float)y + dv) / (float)env->height;
    /* Rounding can put (u, v) on the far edge of texel (x, y), in its neighbour; the pdf is
     * that of the texel the lookup sees, so it always equals skin_light_envmap_pdf_uv. */
    if (pdf_uv)
        *pdf_uv = skin_light_envmap_pdf_uv(env, uv);
    return uv;
}

float skin_light_envmap_pdf_dir(const skin_light_envmap_t *env, skin_vec3_t d_map)
{
    float sin_theta = sqrtf(fmaxf(0.0f, 1.0f - d_map.y * d_map.y));
    if (!(sin_theta > 0.0f))
        return 0.0f;
    return skin_light_envmap_pdf_uv(env, skin_light_equirect_from_dir(d_map)) /
           (2.0f * SKIN_PI * SKIN_PI * sin_theta);
}

/* ---------------------------------------------------------------- infinite lights */

skin_rgb_t skin_light_eval_infinite(const skin_light_set_t *set, skin_vec3_t dir, float *pdf)
{
    skin_rgb_t radiance = skin_light_black();
    float pdf_sum = 0.0f;
    for (int i = 0; i < set->count; i++) {
        const skin_light_t *light = &set->lights[i];
        if (light->kind == SKIN_LIGHT_KIND_BACKGROUND) {
            radiance = skin_rgb_add(radiance, light->color);
            pdf_sum += set->select_pmf[i] * SKIN_INV_4PI;
        } else if (light->kind == SKIN_LIGHT_KIND_ENVIRONMENT) {
            skin_vec3_t d_map = skin_light_rotate_y(dir, light->rotation_cos, -light->rotation_sin);
            skin_light_uv_t uv = skin_light_equirect_from_dir(d_map);
            radiance = skin_rgb_add(radiance, skin_rgb_mul(light->color, skin_light_envmap_lookup(&light->envmap, uv)));
            pdf_sum += set->select_pmf[i] * skin_light_envmap_pdf_dir(&light->envmap, d_map);
        }
    }
    if (pdf)
        *pdf = pdf_sum;
    return radiance;
}

/* Direction towards an infinite light `light`, in world space, from two uniforms. */
static skin_vec3_t skin_light_sample_infinite_dir(const skin_light_t *light, float u2, float u3)
{
    if (light->kind == SKIN_LIGHT_KIND_BACKGROUND)
        return skin_light_uniform_sphere(u2, u3);
    skin_light_uv_t uv = skin_light_envmap_sample_uv(&light->envmap, u2, u3, (float *)0);
    skin_vec3_t d_map = skin_light_equirect_to_dir(uv);
    return skin_vec3_normalize(skin_light_rotate_y(d_map, light->rotation_cos, light->rotation_sin));
}

/* ---------------------------------------------------------------- sampling */

int skin_light_sample(const skin_light_set_t *set, skin_vec3_t p, float u1, float u2, float u3,
                      skin_light_sample_t *ls)
{
    if (set->count <= 0) {
        skin_light_sample_clear(ls, -1);
        return 0;
    }
    int index = skin_light_cdf_find(set->select_cdf, set->count, u1);
    const skin_light_t *light = &set->lights[index];
    float select = set->select_pmf[index];
    skin_light_sample_clear(ls, index);
    if (!(select > 0.0f))
        return 0;

    switch (light->kind) {
    case SKIN_LIGHT_KIND_POINT: {
        skin_vec3_t to = skin_vec3_sub(light->position, p);
        float dist2 = skin_vec3_dot(to, to);
        if (!(dist2 > 0.0f))
            return 0;
        float dist = sqrtf(dist2);
        ls->wi = skin_vec3_scale(to, 1.0f / dist);
        ls->Li = skin_rgb_scale(light->color, 1.0f / dist2);
        ls->pdf = select;
        ls->distance = dist;
        ls->is_delta = 1;
        return 1;
    }
    case SKIN_LIGHT_KIND_DIRECTIONAL:
        ls->wi = light->to_light;
        ls->Li = light->color;
        ls->pdf = select;
        ls->distance = INFINITY;
        ls->is_delta = 1;
        return 1;
    case SKIN_LIGHT_KIND_BACKGROUND:
    case SKIN_LIGHT_KIND_ENVIRONMENT:
    default: {
        float pdf = 0.0f;
        skin_vec3_t wi = skin_light_sample_infinite_dir(light, u2, u3);
        skin_rgb_t radiance = skin_light_eval_infinite(set, wi, &pdf);
        if (!(pdf > 0.0f))
            return 0;
        ls->wi = wi;
        ls->Li = radiance;
        ls->pdf = pdf;
        ls->distance = INFINITY;
        return 1;
    }
    }
}
