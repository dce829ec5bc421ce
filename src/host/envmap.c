/*
 * envmap.c — the importance-sampling distribution of an equirectangular environment map
 * (see envmap.h for the interface, light.h for the mapping and how the kernel samples it).
 *
 * Distribution (piecewise constant over texels, pbrt's Distribution2D with the sphere's
 * Jacobian baked in): texel (x, y) gets the weight
 *     w = max(Y, floor) × sin(theta_y),  theta_y = pi (y + 0.5) / H,
 * Y its Rec. 709 luminance, floor = SKIN_ENVMAP_LUMINANCE_FLOOR × the solid-angle mean of
 * Y (a black map uses w = sin(theta_y): uniform over the sphere). Then, with W × H texels
 * and S = Σ w,
 *     pdf_uv(x, y)            = w W H / S            (density over the unit square)
 *     marginal_cdf[y]         = Σ_{y' < y} row(y') / S,   row(y) = Σ_x w(x, y)
 *     conditional_cdf[y][x]   = Σ_{x' < x} w(x', y) / row(y)
 * so sampling a row and then a texel in it has exactly the density pdf_uv. Sums run in
 * double; every CDF starts at 0 and ends at exactly 1.
 * radiance_integral = Σ L × Δω with the exact texel solid angle
 * Δω = (2 pi / W) (cos theta_top - cos theta_bottom).
 */
#include "skin/envmap.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SKIN_ENVMAP_PI 3.14159265358979323846

/* Which image channels hold R, G, B (the same index three times for a grey map). */
typedef struct skin_envmap_channels {
    int index[3];
} skin_envmap_channels_t;

/* ---------------------------------------------------------------- validation */

static skin_result_t skin_envmap_pick_channels(skin_context_t *ctx, const skin_image_t *img, const char *path,
                                               skin_envmap_channels_t *out)
{
    int r = skin_image_find_channel(img, "R"), g = skin_image_find_channel(img, "G");
    int b = skin_image_find_channel(img, "B"), y = skin_image_find_channel(img, "Y");
    if (r >= 0 && g >= 0 && b >= 0) {
        out->index[0] = r;
        out->index[1] = g;
        out->index[2] = b;
        return SKIN_OK;
    }
    if (y < 0 && img->channels == 1)
        y = 0;
    if (y >= 0) {
        out->index[0] = out->index[1] = out->index[2] = y;
        return SKIN_OK;
    }
    char names[256] = "";
    size_t used = 0;
    for (int c = 0; c < img->channels && used + 1 < sizeof names; c++) {
        int wrote = snprintf(names + used, sizeof names - used, "%s%s", c ? ", " : "", img->channel_names[c]);
        if (wrote < 0)
            break;
        used += (size_t)wrote;
    }
    return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: environment map needs channels R, G, B or Y (has: %s)", path,
                      names);
}

/* The first texel value that is not finite and >= 0 gives the error. */
static skin_result_t skin_envmap_check_values(skin_context_t *ctx, const skin_image_t *img, const char *path,
                                              const skin_envmap_channels_t *ch)
{
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            const float *px = skin_image_pixel(img, x, y);
            for (int k = 0; k < 3; k++) {
                float v = px[ch->index[k]];
                const char *name = img->channel_names[ch->index[k]];
                if (isnan(v))
                    return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: texel (%d, %d) channel %s is NaN", path, x, y,
                                      name);
                if (isinf(v))
                    return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: texel (%d, %d) channel %s is infinite", path,
                                      x, y, name);
                if (v < 0.0f)
                    return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: texel (%d, %d) channel %s is negative (%g)",
                                      path, x, y, name, (double)v);
            }
        }
    return SKIN_OK;
}

/* ---------------------------------------------------------------- building */

static double skin_envmap_luminance(const float *rgb)
{
    return SKIN_LIGHT_LUMINANCE_R * (double)rgb[0] + SKIN_LIGHT_LUMINANCE_G * (double)rgb[1] +
           SKIN_LIGHT_LUMINANCE_B * (double)rgb[2];
}

/* Copy the radiance, and return the solid-angle mean luminance; fills radiance_integral. */
static double skin_envmap_copy_radiance(skin_envmap_t *env, const skin_image_t *img,
                                        const skin_envmap_channels_t *ch, float *radiance)
{
    int w = img->width, h = img->height;
    double lum_sum = 0.0, omega_sum = 0.0;
    for (int k = 0; k < 3; k++)
        env->radiance_integral[k] = 0.0;
    for (int y = 0; y < h; y++) {
        double omega = 2.0 * SKIN_ENVMAP_PI / w *
                       (cos(SKIN_ENVMAP_PI * y / h) - cos(SKIN_ENVMAP_PI * (y + 1) / h));
        for (int x = 0; x < w; x++) {
            const float *px = skin_image_pixel(img, x, y);
            float *dst = radiance + ((size_t)y * (size_t)w + (size_t)x) * 3u;
            for (int k = 0; k < 3; k++) {
                dst[k] = px[ch->index[k]];
                env->radiance_integral[k] += dst[k] * omega;
            }
            lum_sum += skin_envmap_luminance(dst) * omega;
            omega_sum += omega;
        }
    }
    return lum_sum / omega_sum;
}

/* Sampling weight of the texel whose radiance is `rgb`, in a row at sin(theta). */
static double skin_envmap_weight(const float *rgb, double sin_theta, double floor_lum, int black)
{
    if (black)
        return sin_theta;
    double lum = skin_envmap_luminance(rgb);
    return (lum > floor_lum ? lum : floor_lum) * sin_theta;
}

/* Fill pdf_uv and both CDFs from the radiance. */
static skin_result_t skin_envmap_build_distribution(skin_context_t *ctx, skin_envmap_t *env, double mean_lum,
                                                    float *pdf_uv, float *conditional, float *marginal)
{
    int w = env->map.width, h = env->map.height, black = !(mean_lum > 0.0);
    const float *radiance = env->map.radiance;
    double floor_lum = SKIN_ENVMAP_LUMINANCE_FLOOR * mean_lum, total = 0.0;
    double *row_sum = (double *)malloc((size_t)h * sizeof *row_sum);
    if (!row_sum)
        return skin_error(ctx, SKIN_ERR_NOMEM, "environment map: out of memory (%d rows)", h);
    for (int y = 0; y < h; y++) {
        double sin_theta = sin(SKIN_ENVMAP_PI * (y + 0.5) / h), sum = 0.0;
        for (int x = 0; x < w; x++)
            sum += skin_envmap_weight(radiance + ((size_t)y * (size_t)w + (size_t)x) * 3u, sin_theta, floor_lum,
                                      black);
        row_sum[y] = sum;
        total += sum;
    }
    double acc_rows = 0.0;
    for (int y = 0; y < h; y++) {
        double sin_theta = sin(SKIN_ENVMAP_PI * (y + 0.5) / h), acc = 0.0;
        float *cdf = conditional + (size_t)y * (size_t)(w + 1);
        cdf[0] = 0.0f;
        for (int x = 0; x < w; x++) {
            size_t texel = (size_t)y * (size_t)w + (size_t)x;
            double weight = skin_envmap_weight(radiance + texel * 3u, sin_theta, floor_lum, black);
            pdf_uv[texel] = (float)(weight * w * h / total);
            acc += weight;
            cdf[x + 1] = (float)(acc / row_sum[y]);
        }
        cdf[w] = 1.0f;
        marginal[y] = (float)(acc_rows / total);
        acc_rows += row_sum[y];
    }
    marginal[h] = 1.0f;
    free(row_sum);
    return SKIN_OK;
}

skin_result_t skin_envmap_build(skin_context_t *ctx, const skin_image_t *img, const char *path,
                                skin_envmap_t **out)
{
    skin_envmap_channels_t ch;
    skin_result_t rc;
    *out = NULL;
    if (!img || img->width < 1 || img->height < 1 || !img->pixels)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: empty environment map", path);
    if ((rc = skin_envmap_pick_channels(ctx, img, path, &ch)) != SKIN_OK)
        return rc;
    if ((rc = skin_envmap_check_values(ctx, img, path, &ch)) != SKIN_OK)
        return rc;

    size_t w = (size_t)img->width, h = (size_t)img->height, texels = w * h;
    size_t floats = texels * 3u + texels + h * (w + 1u) + (h + 1u);
    skin_envmap_t *env = (skin_envmap_t *)calloc(1, sizeof *env);
    float *storage = floats <= SIZE_MAX / sizeof(float) ? (float *)malloc(floats * sizeof(float)) : NULL;
    if (!env || !storage) {
        free(env);
        free(storage);
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory for a %d x %d environment map", path,
                          img->width, img->height);
    }
    float *radiance = storage, *pdf_uv = radiance + texels * 3u;
    float *conditional = pdf_uv + texels, *marginal = conditional + h * (w + 1u);
    env->storage = storage;
    env->map.width = img->width;
    env->map.height = img->height;
    env->map.radiance = radiance;
    env->map.pdf_uv = pdf_uv;
    env->map.conditional_cdf = conditional;
    env->map.marginal_cdf = marginal;

    double mean_lum = skin_envmap_copy_radiance(env, img, &ch, radiance);
    if ((rc = skin_envmap_build_distribution(ctx, env, mean_lum, pdf_uv, conditional, marginal)) != SKIN_OK) {
        skin_envmap_destroy(&env);
        return rc;
    }
    *out = env;
    return SKIN_OK;
}

skin_result_t skin_envmap_load(skin_context_t *ctx, const char *path, skin_envmap_t **out)
{
    skin_image_t img;
    memset(&img, 0, sizeof img);
    *out = NULL;
    skin_result_t rc = skin_image_read(ctx, path, 0u, &img);
    if (rc != SKIN_OK)
        return rc;
    rc = skin_envmap_build(ctx, &img, path, out);
    skin_image_destroy(&img);
    return rc;
}

void skin_envmap_destroy(skin_envmap_t **env)
{
    if (!env || !*env)
        return;
    free((*env)->storage);
    free(*env);
    *env = NULL;
}
