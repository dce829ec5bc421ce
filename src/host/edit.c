/*
 * edit.c — biological edits of coefficient textures (see skin/edit.h for the equations,
 * the order they combine in and the ink channel contract).
 *
 * Invariants: an edit writes only its own channel(s), and only at texels its weight
 * reaches (w > 0); everything else keeps its bits. Arithmetic is in double, stored as
 * float; at full weight the result is computed as the plain formula (Cm · F, not
 * Cm · (1 + 1 · (F - 1))), so `--tan 2` doubles exactly. Resampling is bilinear on texel
 * centres, clamped at the edges. Everything is deterministic: freckle k draws from its own
 * PCG32 stream (seed, k), so a spot does not move when N changes.
 */
#define _POSIX_C_SOURCE 200809L
#include "skin/edit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "skin/bio.h"
#include "skin/rng.h"

/* ---------------------------------------------------------------- channels */

static size_t texel_count(const skin_image_t *img) { return (size_t)img->width * (size_t)img->height; }

static float *value_at(skin_image_t *img, size_t texel, int channel)
{
    return img->pixels + texel * (size_t)img->channels + (size_t)channel;
}

/* Index of channel `name`, appending it (every texel = init) when absent. */
static skin_result_t ensure_channel(skin_context_t *ctx, skin_image_t *img, const char *name, float init, int *index)
{
    int found = skin_image_find_channel(img, name);
    if (found >= 0) {
        *index = found;
        return SKIN_OK;
    }
    int channels = img->channels + 1;
    if (!skin_image_size_valid(img->width, img->height, channels))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: the texture has too many channels to add it", name);
    size_t n = texel_count(img);
    float *pixels = malloc(n * (size_t)channels * sizeof *pixels);
    if (!pixels)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory adding the channel", name);
    for (size_t i = 0; i < n; ++i) {
        memcpy(pixels + i * (size_t)channels, img->pixels + i * (size_t)img->channels,
               (size_t)img->channels * sizeof *pixels);
        pixels[i * (size_t)channels + (size_t)img->channels] = init;
    }
    free(img->pixels);
    img->pixels = pixels;
    snprintf(img->channel_names[img->channels], SKIN_IMAGE_NAME_MAX, "%s", name);
    *index = img->channels;
    img->channels = channels;
    return SKIN_OK;
}

static void stats_set(skin_edit_stats_t *stats, size_t changed, size_t clamped)
{
    if (stats) {
        stats->changed = changed;
        stats->clamped = clamped;
    }
}

static skin_result_t check_mask(skin_context_t *ctx, const skin_image_t *img, const skin_edit_mask_t *mask,
                                const char *option)
{
    if (mask && (mask->width != img->width || mask->height != img->height || !mask->weight))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: mask is %dx%d, texture %dx%d", option, mask->width,
                          mask->height, img->width, img->height);
    return SKIN_OK;
}

static double mask_weight(const skin_edit_mask_t *mask, size_t texel) { return mask ? mask->weight[texel] : 1.0; }

/* ---------------------------------------------------------------- one value, parameters */

float skin_edit_value_tan(float v, double factor, int *clamped)
{
    double next = (double)v * factor;
    if (next > 1.0) {
        next = 1.0;
        if (clamped)
            *clamped = 1;
    }
    return (float)next;
}

float skin_edit_value_flush(float v, double factor, double w, int *clamped)
{
    double next = (double)v * (w == 1.0 ? factor : 1.0 + w * (factor - 1.0));
    if (next > 1.0) {
        next = 1.0;
        if (clamped)
            *clamped = 1;
    }
    return (float)next;
}

float skin_edit_value_oxygenation(float v, double gamma, double w)
{
    return (float)(w == 1.0 ? gamma : (1.0 - w) * v + w * gamma);
}

skin_result_t skin_edit_check_factor(skin_context_t *ctx, const char *option, double factor)
{
    if (!(factor >= 0.0 && factor <= SKIN_EDIT_FACTOR_MAX))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: %g is not a factor in [0, %g]", option, factor,
                          SKIN_EDIT_FACTOR_MAX);
    return SKIN_OK;
}

skin_result_t skin_edit_check_oxygenation(skin_context_t *ctx, const char *option, double gamma)
{
    if (!(gamma >= 0.0 && gamma <= 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: %g is not a fraction in [0, 1]", option, gamma);
    return SKIN_OK;
}

skin_result_t skin_edit_check_thickness(skin_context_t *ctx, const char *option, double thickness_mm)
{
    if (!(thickness_mm >= SKIN_EDIT_THICKNESS_MIN_MM && thickness_mm <= SKIN_EDIT_THICKNESS_MAX_MM))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: %g is not in [%g, %g] mm", option, thickness_mm,
                          SKIN_EDIT_THICKNESS_MIN_MM, SKIN_EDIT_THICKNESS_MAX_MM);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- planes and resampling */

/* One float per texel of `src`, as a grey value: the mean of R, G, B when present, else
 * the channel `prefer` (may be NULL), else `Y`, else channel 0. */
static float *grey_plane(const skin_image_t *src, const char *prefer)
{
    size_t n = texel_count(src);
    float *plane = malloc(n * sizeof *plane);
    if (!plane)
        return NULL;
    int c = prefer ? skin_image_find_channel(src, prefer) : -1;
    int r = skin_image_find_channel(src, "R"), g = skin_image_find_channel(src, "G"),
        b = skin_image_find_channel(src, "B");
    int rgb = c < 0 && r >= 0 && g >= 0 && b >= 0;
    if (c < 0 && !rgb)
        c = skin_image_find_channel(src, "Y");
    if (c < 0 && !rgb)
        c = 0;
    for (size_t i = 0; i < n; ++i) {
        const float *p = src->pixels + i * (size_t)src->channels;
        plane[i] = rgb ? (float)(((double)p[r] + (double)p[g] + (double)p[b]) / 3.0) : p[c];
    }
    return plane;
}

/* One channel of src as a plane (channel >= 0), or a constant plane (channel < 0). */
static float *channel_plane(const skin_image_t *src, int channel, float constant)
{
    size_t n = texel_count(src);
    float *plane = malloc(n * sizeof *plane);
    if (!plane)
        return NULL;
    for (size_t i = 0; i < n; ++i)
        plane[i] = channel >= 0 ? src->pixels[i * (size_t)src->channels + (size_t)channel] : constant;
    return plane;
}

/* Bilinear resample of a sw × sh plane to w × h (texel centres map to texel centres in UV;
 * clamped at the edges). Returns the input unchanged when the sizes agree. */
static float *resample_plane(float *src, int sw, int sh, int w, int h)
{
    if (sw == w && sh == h)
        return src;
    float *out = malloc((size_t)w * (size_t)h * sizeof *out);
    if (!out) {
        free(src);
        return NULL;
    }
    for (int y = 0; y < h; ++y) {
        double fy = ((double)y + 0.5) * sh / h - 0.5;
        fy = fy < 0.0 ? 0.0 : (fy > sh - 1 ? sh - 1 : fy);
        int y0 = (int)fy, y1 = y0 + 1 < sh ? y0 + 1 : y0;
        double ty = fy - y0;
        for (int x = 0; x < w; ++x) {
            double fx = ((double)x + 0.5) * sw / w - 0.5;
            fx = fx < 0.0 ? 0.0 : (fx > sw - 1 ? sw - 1 : fx);
            int x0 = (int)fx, x1 = x0 + 1 < sw ? x0 + 1 : x0;
            double tx = fx - x0;
            const float *r0 = src + (size_t)y0 * (size_t)sw, *r1 = src + (size_t)y1 * (size_t)sw;
            double top = (1.0 - tx) * r0[x0] + tx * r0[x1], bottom = (1.0 - tx) * r1[x0] + tx * r1[x1];
            out[(size_t)y * (size_t)w + (size_t)x] = (float)((1.0 - ty) * top + ty * bottom);
        }
    }
    free(src);
    return out;
}

/* Check a plane's values are finite and in [lo, hi]; the message gives the first bad texel. */
static skin_result_t check_plane(skin_context_t *ctx, const float *plane, int w, int h, double lo, double hi,
                                 const char *label, const char *what)
{
    size_t n = (size_t)w * (size_t)h;
    for (size_t i = 0; i < n; ++i)
        if (!(plane[i] >= lo && plane[i] <= hi))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %s %.6g at texel (%d, %d) is not in [%g, %g]", label, what,
                              isnan(plane[i]) ? NAN : (double)plane[i], (int)(i % (size_t)w), (int)(i / (size_t)w),
                              lo, hi);
    return SKIN_OK;
}

/* Separable Gaussian blur, σ = sigma texels, taps cut at ceil(3σ), edges clamped. */
static int blur_plane(float *plane, int w, int h, double sigma)
{
    int radius = (int)ceil(3.0 * sigma);
    if (radius < 1)
        return 1;
    double *kernel = malloc((size_t)(2 * radius + 1) * sizeof *kernel);
    float *tmp = malloc((size_t)w * (size_t)h * sizeof *tmp);
    if (!kernel || !tmp) {
        free(kernel);
        free(tmp);
        return 0;
    }
    double sum = 0.0;
    for (int k = -radius; k <= radius; ++k)
        sum += kernel[k + radius] = exp(-0.5 * (double)k * k / (sigma * sigma));
    for (int k = 0; k <= 2 * radius; ++k)
        kernel[k] /= sum;
    for (int pass = 0; pass < 2; ++pass) {
        const float *in = pass == 0 ? plane : tmp;
        float *out = pass == 0 ? tmp : plane;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double acc = 0.0;
                for (int k = -radius; k <= radius; ++k) {
                    int xx = pass == 0 ? x + k : x, yy = pass == 0 ? y : y + k;
                    xx = xx < 0 ? 0 : (xx >= w ? w - 1 : xx);
                    yy = yy < 0 ? 0 : (yy >= h ? h - 1 : yy);
                    acc += kernel[k + radius] * in[(size_t)yy * (size_t)w + (size_t)xx];
                }
                out[(size_t)y * (size_t)w + (size_t)x] = (float)acc;
            }
    }
    free(kernel);
    free(tmp);
    return 1;
}

/* ---------------------------------------------------------------- masks */

skin_result_t skin_edit_mask_make(skin_context_t *ctx, const skin_image_t *src, const char *label, int width,
                                  int height, double feather, skin_edit_mask_t *out)
{
    memset(out, 0, sizeof *out);
    if (!(feather >= 0.0 && feather <= SKIN_EDIT_FEATHER_MAX))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--feather: %g is not a radius in [0, %g] texels", feather,
                          SKIN_EDIT_FEATHER_MAX);
    if (!src->pixels || src->width < 1 || src->height < 1)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: empty mask", label);
    float *plane = grey_plane(src, NULL);
    if (!plane)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", label);
    skin_result_t rc = check_plane(ctx, plane, src->width, src->height, 0.0, 1.0, label, "mask value");
    if (rc != SKIN_OK) {
        free(plane);
        return rc;
    }
    plane = resample_plane(plane, src->width, src->height, width, height);
    if (!plane || !blur_plane(plane, width, height, feather)) {
        free(plane);
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", label);
    }
    out->width = width;
    out->height = height;
    out->weight = plane;
    out->resampled = src->width != width || src->height != height;
    out->source_width = src->width;
    out->source_height = src->height;
    return SKIN_OK;
}

skin_result_t skin_edit_mask_load(skin_context_t *ctx, const char *path, int width, int height, double feather,
                                  skin_edit_mask_t *out)
{
    memset(out, 0, sizeof *out);
    skin_image_t img = {0};
    skin_result_t rc = skin_image_read(ctx, path, SKIN_IMAGE_READ_LINEAR, &img);
    if (rc == SKIN_OK)
        rc = skin_edit_mask_make(ctx, &img, path, width, height, feather, out);
    skin_image_destroy(&img);
    return rc;
}

void skin_edit_mask_destroy(skin_edit_mask_t *mask)
{
    if (!mask)
        return;
    free(mask->weight);
    memset(mask, 0, sizeof *mask);
}

/* ---------------------------------------------------------------- melanin */

skin_result_t skin_edit_tan(skin_context_t *ctx, skin_image_t *img, double factor, skin_edit_stats_t *stats)
{
    skin_result_t rc = skin_image_require_coefficients(ctx, img, "texture");
    if (rc == SKIN_OK)
        rc = skin_edit_check_factor(ctx, "--tan", factor);
    if (rc != SKIN_OK)
        return rc;
    int mel = skin_image_find_channel(img, SKIN_IMAGE_CHANNEL_MELANIN);
    size_t changed = 0, clamped = 0, n = texel_count(img);
    for (size_t i = 0; i < n; ++i) {
        float *v = value_at(img, i, mel);
        int clamp = 0;
        float next = skin_edit_value_tan(*v, factor, &clamp);
        clamped += (size_t)clamp;
        changed += next != *v;
        *v = next;
    }
    stats_set(stats, changed, clamped);
    return SKIN_OK;
}

/* A standard normal deviate (Box-Muller, one of the pair). */
static double normal_deviate(skin_rng_t *rng)
{
    double u1 = 1.0 - skin_rng_uniform_double(rng), u2 = skin_rng_uniform_double(rng);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

skin_result_t skin_edit_freckles(skin_context_t *ctx, skin_image_t *img, const skin_edit_freckles_t *p,
                                 const skin_edit_mask_t *mask, skin_edit_stats_t *stats)
{
    skin_result_t rc = skin_image_require_coefficients(ctx, img, "texture");
    if (rc == SKIN_OK)
        rc = check_mask(ctx, img, mask, "--freckles-mask");
    if (rc == SKIN_OK && !(p->count >= 0 && p->count <= SKIN_EDIT_FRECKLES_MAX))
        rc = skin_error(ctx, SKIN_ERR_BAD_VALUE, "--freckles: %d is not a count in [0, %d]", p->count,
                        SKIN_EDIT_FRECKLES_MAX);
    if (rc == SKIN_OK && !(isfinite(p->radius_texels) && p->radius_texels <= img->width))
        rc = skin_error(ctx, SKIN_ERR_BAD_VALUE, "--freckle-radius: %g is not a radius up to the texture width",
                        p->radius_texels);
    if (rc == SKIN_OK && !(isfinite(p->strength) && p->strength <= 100.0))
        rc = skin_error(ctx, SKIN_ERR_BAD_VALUE, "--freckle-strength: %g is not in (0, 100]", p->strength);
    double radius = p->radius_texels > 0.0 ? p->radius_texels : fmax(1.0, 2.0 * img->width / 1024.0);
    double strength = p->strength > 0.0 ? p->strength : 1.0;
    if (rc == SKIN_OK && p->count * 36.0 * radius * radius > SKIN_EDIT_FRECKLES_WORK_MAX)
        rc = skin_error(ctx, SKIN_ERR_BAD_VALUE,
                        "--freckles: %d spots of radius %g texels are too much work (N (6r)^2 > %g)", p->count, radius,
                        SKIN_EDIT_FRECKLES_WORK_MAX);
    if (rc != SKIN_OK)
        return rc;
    size_t n = texel_count(img);
    unsigned char *flags = calloc(n, 1); /* bit 0 changed, bit 1 clamped */
    if (!flags)
        return skin_error(ctx, SKIN_ERR_NOMEM, "--freckles: out of memory");
    int mel = skin_image_find_channel(img, SKIN_IMAGE_CHANNEL_MELANIN);
    for (int k = 0; k < p->count; ++k) {
        skin_rng_t rng = skin_rng_make(p->seed, (uint64_t)k, 0x66726563u /* "frec" */);
        double cx = skin_rng_uniform_double(&rng) * img->width, cy = skin_rng_uniform_double(&rng) * img->height;
        double r = radius * exp(0.35 * normal_deviate(&rng)), s = strength * exp(0.35 * normal_deviate(&rng));
        int x0 = (int)floor(cx - 3.0 * r), x1 = (int)ceil(cx + 3.0 * r);
        int y0 = (int)floor(cy - 3.0 * r), y1 = (int)ceil(cy + 3.0 * r);
        x0 = x0 < 0 ? 0 : x0;
        y0 = y0 < 0 ? 0 : y0;
        x1 = x1 >= img->width ? img->width - 1 : x1;
        y1 = y1 >= img->height ? img->height - 1 : y1;
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                double dx = x + 0.5 - cx, dy = y + 0.5 - cy, d2 = dx * dx + dy * dy;
                size_t t = (size_t)y * (size_t)img->width + (size_t)x;
                double w = d2 <= 9.0 * r * r ? exp(-0.5 * d2 / (r * r)) * mask_weight(mask, t) : 0.0;
                if (!(w > 0.0))
                    continue;
                float *v = value_at(img, t, mel);
                double next = *v + w * s * (*v + 0.02);
                if (next > 1.0) {
                    next = 1.0;
                    flags[t] |= 2u;
                }
                if ((float)next > *v) {
                    flags[t] |= 1u;
                    *v = (float)next;
                }
            }
    }
    size_t changed = 0, clamped = 0;
    for (size_t i = 0; i < n; ++i) {
        changed += flags[i] & 1u;
        clamped += (flags[i] >> 1) & 1u;
    }
    free(flags);
    stats_set(stats, changed, clamped);
    return SKIN_OK;
}

skin_result_t skin_edit_vitiligo(skin_context_t *ctx, skin_image_t *img, const skin_edit_mask_t *mask,
                                 double floor_melanin, skin_edit_stats_t *stats)
{
    skin_result_t rc = skin_image_require_coefficients(ctx, img, "texture");
    if (rc == SKIN_OK)
        rc = check_mask(ctx, img, mask, "--vitiligo");
    if (rc == SKIN_OK && !(floor_melanin >= 0.0 && floor_melanin <= 1.0))
        rc = skin_error(ctx, SKIN_ERR_BAD_VALUE, "--vitiligo-floor: %g is not a melanin fraction in [0, 1]",
                        floor_melanin);
    if (rc != SKIN_OK)
        return rc;
    int mel = skin_image_find_channel(img, SKIN_IMAGE_CHANNEL_MELANIN);
    size_t changed = 0, n = texel_count(img);
    for (size_t i = 0; i < n; ++i) {
        double w = mask_weight(mask, i);
        float *v = value_at(img, i, mel);
        if (!(w > 0.0) || !(*v > floor_melanin))
            continue;
        float next = (float)((1.0 - w) * *v + w * floor_melanin);
        changed += next != *v;
        *v = next;
    }
    stats_set(stats, changed, 0);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- hemoglobin, oxygenation */

skin_result_t skin_edit_flush(skin_context_t *ctx, skin_image_t *img, double factor, const skin_edit_mask_t *mask,
                              skin_edit_stats_t *stats)
{
    skin_result_t rc = skin_image_require_coefficients(ctx, img, "texture");
    if (rc == SKIN_OK)
        rc = check_mask(ctx, img, mask, "--flush-mask");
    if (rc == SKIN_OK)
        rc = skin_edit_check_factor(ctx, "--flush", factor);
    if (rc != SKIN_OK)
        return rc;
    int hem = skin_image_find_channel(img, SKIN_IMAGE_CHANNEL_HEMOGLOBIN);
    size_t changed = 0, clamped = 0, n = texel_count(img);
    for (size_t i = 0; i < n; ++i) {
        double w = mask_weight(mask, i);
        if (!(w > 0.0))
            continue;
        float *v = value_at(img, i, hem);
        int clamp = 0;
        float next = skin_edit_value_flush(*v, factor, w, &clamp);
        clamped += (size_t)clamp;
        changed += next != *v;
        *v = next;
    }
    stats_set(stats, changed, clamped);
    return SKIN_OK;
}

skin_result_t skin_edit_oxygenation(skin_context_t *ctx, skin_image_t *img, double gamma,
                                    const skin_edit_mask_t *mask, skin_edit_stats_t *stats)
{
    skin_result_t rc = skin_image_require_coefficients(ctx, img, "texture");
    if (rc == SKIN_OK)
        rc = check_mask(ctx, img, mask, "--oxygenation-mask");
    if (rc == SKIN_OK)
        rc = skin_edit_check_oxygenation(ctx, "--oxygenation", gamma);
    int oxy = -1;
    if (rc == SKIN_OK)
        rc = ensure_channel(ctx, img, SKIN_IMAGE_CHANNEL_OXYGENATION, (float)SKIN_BIO_DEFAULT_OXYGENATION, &oxy);
    if (rc != SKIN_OK)
        return rc;
    size_t changed = 0, n = texel_count(img);
    for (size_t i = 0; i < n; ++i) {
        double w = mask_weight(mask, i);
        if (!(w > 0.0))
            continue;
        float *v = value_at(img, i, oxy);
        float next = skin_edit_value_oxygenation(*v, gamma, w);
        changed += next != *v;
        *v = next;
    }
    stats_set(stats, changed, 0);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- thickness */

skin_result_t skin_edit_thickness(skin_context_t *ctx, skin_image_t *img, double constant_mm,
                                  const skin_image_t *map, const char *map_label, int *resampled,
                                  skin_edit_stats_t *stats)
{
    if (resampled)
        *resampled = 0;
    skin_result_t rc = skin_image_require_coefficients(ctx, img, "texture");
    if (rc != SKIN_OK)
        return rc;
    if (!map && (rc = skin_edit_check_thickness(ctx, "--thickness-mm", constant_mm)) != SKIN_OK)
        return rc;
    float *plane = NULL;
    if (map) {
        int c = skin_image_find_channel(map, SKIN_IMAGE_CHANNEL_THICKNESS);
        if (c < 0 && map->channels == 1)
            c = 0;
        if (c < 0)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: no 'thickness' channel (and more than one channel)",
                              map_label);
        plane = channel_plane(map, c, 0.0f);
        if (!plane)
            return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", map_label);
        rc = check_plane(ctx, plane, map->width, map->height, SKIN_EDIT_THICKNESS_MIN_MM, SKIN_EDIT_THICKNESS_MAX_MM,
                         map_label, "thickness (mm)");
        if (rc != SKIN_OK) {
            free(plane);
            return rc;
        }
        plane = resample_plane(plane, map->width, map->height, img->width, img->height);
        if (!plane)
            return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", map_label);
        if (resampled)
            *resampled = map->width != img->width || map->height != img->height;
    }
    int th = -1;
    rc = ensure_channel(ctx, img, SKIN_IMAGE_CHANNEL_THICKNESS, (float)SKIN_BIO_DEFAULT_THICKNESS_MM, &th);
    size_t changed = 0, n = texel_count(img);
    for (size_t i = 0; rc == SKIN_OK && i < n; ++i) {
        float *v = value_at(img, i, th);
        float next = plane ? plane[i] : (float)constant_mm;
        changed += next != *v;
        *v = next;
    }
    free(plane);
    stats_set(stats, changed, 0);
    return rc;
}

/* ---------------------------------------------------------------- tattoo ink */

skin_edit_tattoo_t skin_edit_tattoo_default(void)
{
    skin_edit_tattoo_t t = {SKIN_EDIT_DEFAULT_INK_DEPTH_MIN_MM, SKIN_EDIT_DEFAULT_INK_DEPTH_MAX_MM,
                            SKIN_EDIT_DEFAULT_INK_DENSITY};
    return t;
}

static skin_result_t check_tattoo_params(skin_context_t *ctx, const skin_edit_tattoo_t *p)
{
    if (!(p->depth_min_mm >= 0.0 && p->depth_min_mm < p->depth_max_mm &&
          p->depth_max_mm <= SKIN_EDIT_INK_DEPTH_LIMIT_MM))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--ink-depth-mm: %g,%g is not a band 0 <= a < b <= %g mm",
                          p->depth_min_mm, p->depth_max_mm, SKIN_EDIT_INK_DEPTH_LIMIT_MM);
    if (!(p->density > 0.0 && p->density <= SKIN_EDIT_INK_DENSITY_MAX))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--ink-density: %g is not in (0, %g] per mm", p->density,
                          SKIN_EDIT_INK_DENSITY_MAX);
    return SKIN_OK;
}

/* An image with ink channels already: its band must be this one. */
static skin_result_t check_existing_band(skin_context_t *ctx, const skin_image_t *img, const skin_edit_tattoo_t *p)
{
    if (skin_image_find_channel(img, SKIN_EDIT_CHANNEL_INK_R) < 0)
        return SKIN_OK;
    double a = 0.0, b = 0.0;
    if (!skin_image_get_double(img, SKIN_EDIT_ATTR_INK_DEPTH_MIN, &a) ||
        !skin_image_get_double(img, SKIN_EDIT_ATTR_INK_DEPTH_MAX, &b))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "texture: has ink channels but no %s / %s attributes",
                          SKIN_EDIT_ATTR_INK_DEPTH_MIN, SKIN_EDIT_ATTR_INK_DEPTH_MAX);
    if (fabs(a - p->depth_min_mm) > 1e-9 || fabs(b - p->depth_max_mm) > 1e-9)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE,
                          "--ink-depth-mm: the texture's ink lies at %g,%g mm; a second tattoo must use that band", a,
                          b);
    return SKIN_OK;
}

/* The ink image's colour planes (R, G, B by name, the first three channels, or grey for
 * one or two channels) and its coverage (A, or the second of two channels; else 1),
 * checked and resampled to the texture's size. planes[0..3] are owned by the caller. */
static skin_result_t ink_planes(skin_context_t *ctx, const skin_image_t *ink, const char *label, int w, int h,
                                float *planes[4])
{
    int c[3] = {skin_image_find_channel(ink, "R"), skin_image_find_channel(ink, "G"),
                skin_image_find_channel(ink, "B")};
    int alpha = skin_image_find_channel(ink, "A");
    if (c[0] < 0 || c[1] < 0 || c[2] < 0) {
        if (ink->channels >= 3) {
            c[0] = 0, c[1] = 1, c[2] = 2;
        } else {
            c[0] = c[1] = c[2] = 0;
            if (alpha < 0 && ink->channels == 2)
                alpha = 1;
        }
    }
    for (int k = 0; k < 4; ++k) {
        planes[k] = channel_plane(ink, k < 3 ? c[k] : alpha, 1.0f);
        if (!planes[k])
            return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", label);
        skin_result_t rc = check_plane(ctx, planes[k], ink->width, ink->height, 0.0, 1.0, label,
                                       k < 3 ? "ink reflectance" : "ink coverage (alpha)");
        if (rc != SKIN_OK)
            return rc;
        planes[k] = resample_plane(planes[k], ink->width, ink->height, w, h);
        if (!planes[k])
            return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", label);
    }
    return SKIN_OK;
}

skin_result_t skin_edit_tattoo(skin_context_t *ctx, skin_image_t *img, const skin_image_t *ink,
                               const char *ink_label, const skin_edit_tattoo_t *p, int *resampled,
                               skin_edit_stats_t *stats)
{
    if (resampled)
        *resampled = 0;
    skin_result_t rc = skin_image_require_coefficients(ctx, img, "texture");
    if (rc == SKIN_OK)
        rc = check_tattoo_params(ctx, p);
    if (rc == SKIN_OK)
        rc = check_existing_band(ctx, img, p);
    if (rc == SKIN_OK && (!ink->pixels || ink->width < 1 || ink->height < 1))
        rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: empty ink image", ink_label);
    if (rc != SKIN_OK)
        return rc;
    float *planes[4] = {NULL, NULL, NULL, NULL};
    rc = ink_planes(ctx, ink, ink_label, img->width, img->height, planes);
    const char *names[3] = {SKIN_EDIT_CHANNEL_INK_R, SKIN_EDIT_CHANNEL_INK_G, SKIN_EDIT_CHANNEL_INK_B};
    int index[3] = {-1, -1, -1};
    for (int k = 0; rc == SKIN_OK && k < 3; ++k)
        rc = ensure_channel(ctx, img, names[k], 0.0f, &index[k]);
    size_t changed = 0, n = texel_count(img);
    for (size_t i = 0; rc == SKIN_OK && i < n; ++i) {
        int any = 0;
        for (int k = 0; k < 3; ++k) {
            double mua = planes[3][i] * skin_bio_ink_mua(planes[k][i], p->density);
            if (!(mua > 0.0))
                continue;
            float *v = value_at(img, i, index[k]);
            float next = (float)((double)*v + mua);
            any |= next != *v;
            *v = next;
        }
        changed += (size_t)any;
    }
    for (int k = 0; k < 4; ++k)
        free(planes[k]);
    if (rc == SKIN_OK)
        rc = skin_image_set_double(ctx, img, SKIN_EDIT_ATTR_INK_DEPTH_MIN, p->depth_min_mm);
    if (rc == SKIN_OK)
        rc = skin_image_set_double(ctx, img, SKIN_EDIT_ATTR_INK_DEPTH_MAX, p->depth_max_mm);
    if (rc == SKIN_OK)
        rc = skin_image_set_double(ctx, img, SKIN_EDIT_ATTR_INK_DENSITY, p->density);
    if (rc == SKIN_OK && resampled)
        *resampled = ink->width != img->width || ink->height != img->height;
    stats_set(stats, changed, 0);
    return rc;
}

/* ---------------------------------------------------------------- validation, history */

skin_result_t skin_edit_validate(skin_context_t *ctx, const skin_image_t *img, const char *label)
{
    skin_result_t rc = skin_image_require_coefficients(ctx, img, label);
    if (rc != SKIN_OK)
        return rc;
    size_t n = texel_count(img);
    for (int c = 0; c < img->channels; ++c) {
        const char *name = img->channel_names[c];
        double lo = -INFINITY, hi = INFINITY;
        if (!strcmp(name, SKIN_IMAGE_CHANNEL_MELANIN) || !strcmp(name, SKIN_IMAGE_CHANNEL_BLEND) ||
            !strcmp(name, SKIN_IMAGE_CHANNEL_HEMOGLOBIN) || !strcmp(name, SKIN_IMAGE_CHANNEL_OXYGENATION))
            lo = 0.0, hi = 1.0;
        else if (!strcmp(name, SKIN_IMAGE_CHANNEL_THICKNESS))
            lo = SKIN_EDIT_THICKNESS_MIN_MM, hi = SKIN_EDIT_THICKNESS_MAX_MM;
        else if (!strncmp(name, "ink_", 4))
            lo = 0.0;
        for (size_t i = 0; i < n; ++i) {
            float v = img->pixels[i * (size_t)img->channels + (size_t)c];
            if (!isfinite(v) || v < lo || v > hi)
                return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: channel '%s' is %g at texel (%d, %d)%s", label, name,
                                  isnan(v) ? NAN : (double)v, (int)(i % (size_t)img->width), (int)(i / (size_t)img->width),
                                  isfinite(v) ? " (outside its range)" : "");
        }
    }
    return SKIN_OK;
}

skin_result_t skin_edit_record(skin_context_t *ctx, skin_image_t *img, const char *text)
{
    const char *old = skin_image_get_string(img, SKIN_EDIT_ATTR_EDITS);
    size_t len = (old ? strlen(old) + 2 : 0) + strlen(text) + 1;
    char *joined = malloc(len);
    if (!joined)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", SKIN_EDIT_ATTR_EDITS);
    snprintf(joined, len, "%s%s%s", old ? old : "", old ? "; " : "", text);
    skin_result_t rc = skin_image_set_string(ctx, img, SKIN_EDIT_ATTR_EDITS, joined);
    free(joined);
    return rc;
}
