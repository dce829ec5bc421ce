/*
 * lut_albedo.c — from an albedo file to a coefficient texture (SPEC §7 `lut invert`):
 * the file side of lut_invert.h, shared by `skinvdb lut invert` and `skinvdb voxelize
 * --albedo --lut`.
 *
 * The albedo is read through image.h: 8/16-bit PNG, JPEG and TIFF are decoded from sRGB to
 * linear, EXR and HDR are taken as linear. Channels R, G and B are found by name and must
 * be finite. The coefficient image has the channels melanin, blend and hemoglobin and
 * records the table, method, smoothing, albedo and albedo scale as EXR attributes.
 *
 * Exposure. A scanned or painted albedo has no absolute scale: the bundled head's is
 * brighter than any skin the slab model reflects (R 0.79 against the table's 0.63), so
 * taken as it is 95 % of it lies outside the table's gamut. The albedo is therefore
 * multiplied by a scale k first: given, or (auto) the k in [0.2, 2] that minimises the mean
 * CIEDE2000 residual of the inversion over a 64 × 64 grid of texels, found by a
 * golden-section search on log k. Inside the gamut that residual is flat (every scale
 * that keeps the colours in gamut fits them to ~1e-4), so the minimiser alone is
 * arbitrary: an albedo made by `lut forward` came back at 1.02-1.06. The scale taken is
 * the one nearest 1 (in log k, by bisection between 1 and the minimiser) whose mean
 * residual is within AUTO_SCALE_SLACK ΔE00 of the least: the smallest exposure change that
 * brings the albedo into the table's gamut, and 1 for an albedo already in it. The scale
 * is stated on stderr by the callers and recorded in the output.
 */
#include "skin/lut_invert.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "skin/image.h"

#define AUTO_SCALE_SIDE 64 /* the sample: 64 × 64 texels */
#define AUTO_SCALE_STEPS 18
#define AUTO_SCALE_SLACK 0.02 /* ΔE00 of mean residual: "as good as the best" */
#define AUTO_SCALE_BISECTIONS 14

static const char *base_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash ? slash + 1 : path;
}

/* Interleaved linear R, G, B of the albedo (width × height × 3), all finite. */
static skin_result_t read_albedo(skin_context_t *ctx, const char *path, int *width, int *height, float **rgb)
{
    skin_image_t img = {0};
    *rgb = NULL;
    skin_result_t r = skin_image_read(ctx, path, 0, &img);
    if (r != SKIN_OK)
        return r;
    static const char *const names[3] = {"R", "G", "B"};
    r = skin_image_require_channels(ctx, &img, path, names, 3);
    int ch[3] = {0, 0, 0};
    for (int c = 0; c < 3 && r == SKIN_OK; ++c)
        ch[c] = skin_image_find_channel(&img, names[c]);
    size_t n = (size_t)img.width * (size_t)img.height;
    if (r == SKIN_OK && !(*rgb = malloc(3 * n * sizeof **rgb)))
        r = skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", path);
    for (size_t i = 0; r == SKIN_OK && i < n; ++i)
        for (int c = 0; c < 3; ++c) {
            float v = img.pixels[i * (size_t)img.channels + (size_t)ch[c]];
            if (!isfinite(v)) {
                r = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: texel (%zu, %zu) channel %s is not finite", path,
                               i % (size_t)img.width, i / (size_t)img.width, names[c]);
                break;
            }
            (*rgb)[3 * i + (size_t)c] = v;
        }
    if (r != SKIN_OK) {
        free(*rgb);
        *rgb = NULL;
    }
    *width = img.width;
    *height = img.height;
    skin_image_destroy(&img);
    return r;
}

/* Mean residual of inverting the sample scaled by k (the fast method, no smoothing). */
static double sample_residual(skin_context_t *ctx, const skin_lut_t *lut, const skin_lut_invert_params_t *p,
                              const float *sample, int count, double k, float *scaled, float *coef, float *res)
{
    for (int i = 0; i < 3 * count; ++i)
        scaled[i] = (float)(sample[i] * k);
    skin_lut_invert_params_t q = *p;
    q.method = SKIN_LUT_INVERT_FAST;
    q.smooth = SKIN_LUT_SMOOTH_NONE;
    skin_context_t quiet = *ctx;
    quiet.progress = NULL;
    skin_lut_invert_stats_t st;
    if (skin_lut_invert_image(&quiet, lut, &q, count, 1, scaled, coef, res, NULL, &st) != SKIN_OK)
        return INFINITY;
    return st.mean_residual;
}

static skin_result_t auto_scale(skin_context_t *ctx, const skin_lut_t *lut, const skin_lut_invert_params_t *p,
                                const float *rgb, int width, int height, double *scale)
{
    /* a regular grid of texels over the whole image (a stride through the texel order
     * would fall on a few columns of it) */
    int side_x = width < AUTO_SCALE_SIDE ? width : AUTO_SCALE_SIDE;
    int side_y = height < AUTO_SCALE_SIDE ? height : AUTO_SCALE_SIDE;
    int count = side_x * side_y;
    float *buf = malloc(sizeof *buf * (size_t)count * 10);
    if (!buf)
        return skin_error(ctx, SKIN_ERR_NOMEM, "albedo: out of memory");
    float *sample = buf, *scaled = buf + 3 * count, *coef = buf + 6 * count, *res = buf + 9 * count;
    for (int j = 0; j < side_y; ++j)
        for (int i = 0; i < side_x; ++i) {
            size_t x = (size_t)(((double)i + 0.5) * width / side_x), y = (size_t)(((double)j + 0.5) * height / side_y);
            memcpy(sample + 3 * ((size_t)j * (size_t)side_x + (size_t)i), rgb + 3 * (y * (size_t)width + x),
                   3 * sizeof *rgb);
        }
    const double golden = 0.6180339887498949;
    double lo = log(0.2), hi = log(2.0);
    double a = hi - golden * (hi - lo), b = lo + golden * (hi - lo);
    double fa = sample_residual(ctx, lut, p, sample, count, exp(a), scaled, coef, res);
    double fb = sample_residual(ctx, lut, p, sample, count, exp(b), scaled, coef, res);
    for (int step = 0; step < AUTO_SCALE_STEPS; ++step) {
        if (fa < fb) {
            hi = b, b = a, fb = fa;
            a = hi - golden * (hi - lo);
            fa = sample_residual(ctx, lut, p, sample, count, exp(a), scaled, coef, res);
        } else {
            lo = a, a = b, fa = fb;
            b = lo + golden * (hi - lo);
            fb = sample_residual(ctx, lut, p, sample, count, exp(b), scaled, coef, res);
        }
    }
    double log_best = fa < fb ? a : b, f_best = fa < fb ? fa : fb;
    double f_one = sample_residual(ctx, lut, p, sample, count, 1.0, scaled, coef, res);
    f_best = f_one < f_best ? f_one : f_best;
    /* the scale nearest 1 that fits as well: t ∈ [0, 1] along log k = t log_best */
    double t_good = 1.0, t_bad = 0.0;
    if (f_one <= f_best + AUTO_SCALE_SLACK)
        t_good = 0.0;
    for (int step = 0; step < AUTO_SCALE_BISECTIONS && t_good > 0.0; ++step) {
        double t = 0.5 * (t_good + t_bad);
        if (sample_residual(ctx, lut, p, sample, count, exp(t * log_best), scaled, coef, res) <=
            f_best + AUTO_SCALE_SLACK)
            t_good = t;
        else
            t_bad = t;
    }
    *scale = t_good == 0.0 ? 1.0 : exp(t_good * log_best);
    free(buf);
    return SKIN_OK;
}

static skin_result_t describe(skin_context_t *ctx, skin_image_t *out, const char *lut_name,
                              const skin_lut_invert_params_t *p, const char *albedo_path)
{
    int guided = p->smooth == SKIN_LUT_SMOOTH_GUIDED ||
                 (p->smooth == SKIN_LUT_SMOOTH_DEFAULT && p->method == SKIN_LUT_INVERT_MLP);
    skin_result_t r = skin_image_set_string(ctx, out, "skinvdb_lut", base_name(lut_name));
    if (r == SKIN_OK)
        r = skin_image_set_string(ctx, out, "skinvdb_version", SKIN_VERSION);
    if (r == SKIN_OK)
        r = skin_image_set_string(ctx, out, "skinvdb_invert_method", skin_lut_invert_method_name(p->method));
    if (r == SKIN_OK)
        r = skin_image_set_string(ctx, out, "skinvdb_invert_smooth", guided ? "guided" : "none");
    if (r == SKIN_OK)
        r = skin_image_set_string(ctx, out, "skinvdb_albedo", base_name(albedo_path));
    return r;
}

skin_result_t skin_lut_invert_albedo(skin_context_t *ctx, const skin_lut_t *lut, const char *lut_name,
                                     const skin_lut_invert_params_t *params, const char *albedo_path,
                                     skin_image_t *coef, skin_image_t *residual, skin_image_t *gamut,
                                     skin_lut_invert_stats_t *stats)
{
    memset(coef, 0, sizeof *coef);
    if (residual)
        memset(residual, 0, sizeof *residual);
    if (gamut)
        memset(gamut, 0, sizeof *gamut);
    unsigned char *codes = NULL;
    int width = 0, height = 0;
    float *rgb = NULL, *values = NULL, *res = NULL;
    skin_result_t r = read_albedo(ctx, albedo_path, &width, &height, &rgb);
    size_t n = (size_t)width * (size_t)height;
    if (r == SKIN_OK && (!(values = malloc(3 * n * sizeof *values)) || !(res = malloc(n * sizeof *res)) ||
                         !(codes = malloc(n))))
        r = skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", albedo_path);
    double scale = params->albedo_scale;
    if (r == SKIN_OK && scale == 0.0)
        r = auto_scale(ctx, lut, params, rgb, width, height, &scale);
    if (r == SKIN_OK && scale != 1.0)
        for (size_t i = 0; i < 3 * n; ++i)
            rgb[i] = (float)(rgb[i] * scale);
    if (r == SKIN_OK)
        r = skin_lut_invert_image(ctx, lut, params, width, height, rgb, values, res, codes, stats);
    if (r == SKIN_OK)
        stats->albedo_scale = scale;
    static const char *const names[3] = {SKIN_IMAGE_CHANNEL_MELANIN, SKIN_IMAGE_CHANNEL_BLEND,
                                         SKIN_IMAGE_CHANNEL_HEMOGLOBIN};
    if (r == SKIN_OK && (r = skin_image_create(ctx, coef, width, height, 3, names)) == SKIN_OK) {
        memcpy(coef->pixels, values, 3 * n * sizeof *values);
        r = describe(ctx, coef, lut_name, params, albedo_path);
        if (r == SKIN_OK)
            r = skin_image_set_double(ctx, coef, "skinvdb_albedo_scale", scale);
    }
    static const char *const residual_name[1] = {"dE00"};
    if (r == SKIN_OK && residual && (r = skin_image_create(ctx, residual, width, height, 1, residual_name)) == SKIN_OK)
        memcpy(residual->pixels, res, n * sizeof *res);
    static const char *const gamut_name[1] = {"gamut"};
    if (r == SKIN_OK && gamut && (r = skin_image_create(ctx, gamut, width, height, 1, gamut_name)) == SKIN_OK)
        for (size_t i = 0; i < n; ++i)
            gamut->pixels[i] = (float)codes[i];
    if (r != SKIN_OK) {
        skin_image_destroy(coef);
        skin_image_destroy(residual);
        skin_image_destroy(gamut);
    }
    free(codes);
    free(rgb);
    free(values);
    free(res);
    return r;
}
