/*
 * film_file.c — a film as a render file: the EXR (means of beauty and AOVs, variance of
 * the mean, header metadata), the PNG preview, and reading such an EXR back into sums
 * (see skin/film.h).
 *
 * Writing stores per channel mean = Σ/n and variance = s²/n as floats (film.c). Reading
 * inverts that with n from samples.count or spp:
 *   Σ L  = mean · n                       (a float times an integer: exact in double)
 *   Σ L² = variance · n · (n − 1) + mean² · n
 * so the means of a film read back and written again are the same floats, and the sums
 * of several files add up to the sums of one film of all their samples, up to the float
 * rounding of what was stored (half files: half rounding).
 *
 * Invariants: a file this module writes always carries every attribute that
 * skin_film_header_parse requires; a film it reads is consistent with its header.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "film_internal.h"
#include "skin/atomic_file.h"
#include "skin/film.h"
#include "skin/image.h"

const char *const skin_film_channel_names[SKIN_FILM_AOV_CHANNELS] = {
    "R",          "G",          "B",          "subsurface.R", "subsurface.G", "subsurface.B",
    "specular.R", "specular.G", "specular.B", "variance.R",   "variance.G",   "variance.B",
    "normal.X",   "normal.Y",   "normal.Z",   "depth.Z"};

/* Largest count a float channel holds exactly. */
#define FILM_FLOAT_EXACT_COUNT 16777216u

/* ---------------------------------------------------------------- header */

/* One required attribute of a render file, missing or of the wrong type. */
static skin_result_t missing_attribute(skin_context_t *ctx, const char *path, const char *name)
{
    return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: no '%s' attribute (not a file made by skinvdb render)", path,
                      name);
}

static skin_result_t require_int(skin_context_t *ctx, const char *path, const skin_image_t *a, const char *name,
                                 int *out)
{
    return skin_image_get_int(a, name, out) ? SKIN_OK : missing_attribute(ctx, path, name);
}

/* A string attribute copied into out[size]; too long is bad input. */
static skin_result_t require_string(skin_context_t *ctx, const char *path, const skin_image_t *a, const char *name,
                                    char *out, size_t size)
{
    const char *value = skin_image_get_string(a, name);
    if (!value)
        return missing_attribute(ctx, path, name);
    if (strlen(value) >= size)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: attribute '%s' is longer than %zu bytes", path, name,
                          size - 1);
    memcpy(out, value, strlen(value) + 1);
    return SKIN_OK;
}

/* String attributes other than the film's own become extras (the first that fit). */
static void collect_extras(const skin_image_t *a, skin_film_meta_t *meta)
{
    for (int i = 0; i < a->attribute_count && meta->extra_count < SKIN_FILM_EXTRA_MAX; ++i) {
        const skin_image_attribute_t *attr = &a->attributes[i];
        if (attr->type != SKIN_IMAGE_ATTRIBUTE_STRING || skin_film_key_reserved(attr->name) ||
            strlen(attr->name) >= SKIN_FILM_NAME_MAX || strlen(attr->value_string) >= SKIN_FILM_VALUE_MAX)
            continue;
        skin_film_extra_t *e = &meta->extra[meta->extra_count++];
        memcpy(e->key, attr->name, strlen(attr->name) + 1);
        memcpy(e->value, attr->value_string, strlen(attr->value_string) + 1);
    }
}

static skin_result_t parse_meta(skin_context_t *ctx, const char *path, const skin_image_t *a, skin_film_meta_t *m)
{
    skin_film_meta_init(m);
    skin_result_t rc = require_string(ctx, path, a, "seed", m->seed, sizeof m->seed);
    if (rc == SKIN_OK)
        rc = require_string(ctx, path, a, "scene", m->scene, sizeof m->scene);
    if (rc == SKIN_OK)
        rc = require_string(ctx, path, a, "skinvdb_version", m->version, sizeof m->version);
    if (rc == SKIN_OK)
        rc = require_string(ctx, path, a, "mode", m->mode, sizeof m->mode);
    if (rc == SKIN_OK)
        rc = require_string(ctx, path, a, "estimator", m->estimator, sizeof m->estimator);
    if (rc == SKIN_OK && !skin_image_get_double(a, "render_seconds", &m->render_seconds))
        rc = missing_attribute(ctx, path, "render_seconds");
    if (rc == SKIN_OK)
        collect_extras(a, m);
    return rc;
}

skin_result_t skin_film_header_parse(skin_context_t *ctx, const char *path, const skin_image_t *attributes,
                                     skin_film_header_t *h, skin_film_meta_t *meta)
{
    memset(h, 0, sizeof *h);
    static const char *const geometry[7] = {"spp",     "full_width", "full_height", "crop_x0",
                                            "crop_y0", "crop_x1",    "crop_y1"};
    int *fields[7] = {&h->spp, &h->full_width, &h->full_height, &h->crop.x0, &h->crop.y0, &h->crop.x1, &h->crop.y1};
    skin_result_t rc = SKIN_OK;
    for (int i = 0; i < 7 && rc == SKIN_OK; ++i)
        rc = require_int(ctx, path, attributes, geometry[i], fields[i]);
    skin_film_meta_t local;
    skin_film_meta_t *m = meta ? meta : &local;
    if (rc == SKIN_OK)
        rc = parse_meta(ctx, path, attributes, m);
    if (rc != SKIN_OK)
        return rc;
    m->spp = h->spp;
    const skin_film_crop_t *c = &h->crop;
    if (h->full_width < 1 || h->full_height < 1 || h->full_width > SKIN_IMAGE_MAX_DIMENSION ||
        h->full_height > SKIN_IMAGE_MAX_DIMENSION)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: frame size %d x %d is out of range", path, h->full_width,
                          h->full_height);
    if (c->x0 < 0 || c->y0 < 0 || c->x1 > h->full_width || c->y1 > h->full_height || c->x0 >= c->x1 ||
        c->y0 >= c->y1)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: crop %d,%d,%d,%d is empty or outside the %d x %d frame", path,
                          c->x0, c->y0, c->x1, c->y1, h->full_width, h->full_height);
    if (h->spp < 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: spp %d is negative", path, h->spp);
    int seeds = 0;
    if (!skin_film_seed_list_parse(m->seed, NULL, SKIN_FILM_SEED_MAX, &seeds))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: seed '%.64s' is not a list of 64-bit decimal integers", path,
                          m->seed);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- writing */

/* Check the meta before anything touches the disk. */
static skin_result_t check_meta(skin_context_t *ctx, const char *path, const skin_film_meta_t *m,
                                float exposure_stops, const char *png_path)
{
    int seeds = 0;
    if (!skin_film_seed_list_parse(m->seed, NULL, SKIN_FILM_SEED_MAX, &seeds))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: seed '%.64s' is not a list of 64-bit decimal integers", path,
                          m->seed);
    if (strnlen(m->scene, sizeof m->scene) == sizeof m->scene || strnlen(m->mode, sizeof m->mode) == sizeof m->mode ||
        strnlen(m->estimator, sizeof m->estimator) == sizeof m->estimator)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: scene, mode or estimator is not NUL-terminated", path);
    if (!isfinite(m->render_seconds))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: render_seconds %g is not finite", path, m->render_seconds);
    if (png_path && !isfinite(exposure_stops))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: exposure %g is not finite", png_path, (double)exposure_stops);
    if (m->extra_count < 0 || m->extra_count > SKIN_FILM_EXTRA_MAX)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: %d extra attributes (at most %d)", path, m->extra_count,
                          SKIN_FILM_EXTRA_MAX);
    return SKIN_OK;
}

/* Reserve and release a temporary next to `path`: its directory exists and is writable. */
static skin_result_t probe_destination(skin_context_t *ctx, const char *path)
{
    skin_atomic_file_t f;
    skin_result_t rc = skin_atomic_begin(ctx, &f, path);
    if (rc == SKIN_OK)
        skin_atomic_abort(&f);
    return rc;
}

/* The film's estimates as a crop-sized image with the film's channels. */
static skin_result_t film_to_image(skin_context_t *ctx, const skin_film_t *film, int with_counts, skin_image_t *img)
{
    const char *names[SKIN_FILM_FILE_CHANNELS_MAX];
    for (int c = 0; c < SKIN_FILM_AOV_CHANNELS; ++c)
        names[c] = skin_film_channel_names[c];
    names[SKIN_FILM_AOV_CHANNELS] = SKIN_FILM_SAMPLES_CHANNEL;
    int channels = SKIN_FILM_AOV_CHANNELS + (with_counts ? 1 : 0);
    skin_result_t rc = skin_image_create(ctx, img, film->width, film->height, channels, names);
    if (rc != SKIN_OK)
        return rc;
    for (int y = 0; y < film->height; ++y) {
        for (int x = 0; x < film->width; ++x) {
            skin_film_estimate_t e;
            skin_film_estimate(film, film->crop.x0 + x, film->crop.y0 + y, &e);
            float *v = skin_image_pixel(img, x, y);
            for (int c = 0; c < 3; ++c) {
                v[c] = (float)e.beauty[c];
                v[3 + c] = (float)e.subsurface[c];
                v[6 + c] = (float)e.specular[c];
                v[9 + c] = (float)e.variance[c];
                v[12 + c] = (float)e.normal[c];
            }
            v[15] = (float)e.depth;
            if (with_counts)
                v[16] = (float)e.samples;
        }
    }
    return SKIN_OK;
}

static skin_result_t set_attributes(skin_context_t *ctx, skin_image_t *img, const skin_film_t *film,
                                    const skin_film_meta_t *m, int spp, uint64_t nonfinite)
{
    const int ints[8] = {spp,           film->full_width, film->full_height, film->crop.x0,
                         film->crop.y0, film->crop.x1,    film->crop.y1,     nonfinite > INT32_MAX ? INT32_MAX
                                                                                                   : (int)nonfinite};
    static const char *const int_names[8] = {"spp",     "full_width", "full_height", "crop_x0",
                                             "crop_y0", "crop_x1",    "crop_y1",     "nonfinite_samples"};
    skin_result_t rc = SKIN_OK;
    for (int i = 0; i < 8 && rc == SKIN_OK; ++i)
        rc = skin_image_set_int(ctx, img, int_names[i], ints[i]);
    if (rc == SKIN_OK)
        rc = skin_image_set_string(ctx, img, "seed", m->seed);
    if (rc == SKIN_OK)
        rc = skin_image_set_string(ctx, img, "scene", m->scene);
    if (rc == SKIN_OK)
        rc = skin_image_set_string(ctx, img, "skinvdb_version", SKIN_VERSION);
    if (rc == SKIN_OK)
        rc = skin_image_set_string(ctx, img, "mode", m->mode);
    if (rc == SKIN_OK)
        rc = skin_image_set_string(ctx, img, "estimator", m->estimator);
    if (rc == SKIN_OK)
        rc = skin_image_set_double(ctx, img, "render_seconds", m->render_seconds);
    for (int i = 0; i < m->extra_count && rc == SKIN_OK; ++i) {
        const skin_film_extra_t *e = &m->extra[i];
        if (!e->key[0] || strnlen(e->key, sizeof e->key) == sizeof e->key ||
            strnlen(e->value, sizeof e->value) == sizeof e->value || skin_film_key_reserved(e->key))
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "film attribute %d: bad or reserved key", i);
        rc = skin_image_set_string(ctx, img, e->key, e->value);
    }
    return rc;
}

skin_result_t skin_film_write(skin_context_t *ctx, const skin_film_t *film, const char *exr_path,
                              const char *png_path, float exposure_stops, const skin_film_meta_t *meta)
{
    if (!exr_path || !exr_path[0])
        return skin_error(ctx, SKIN_ERR_USAGE, "output path: empty");
    skin_result_t rc = check_meta(ctx, exr_path, meta, exposure_stops, png_path);
    if (rc != SKIN_OK)
        return rc;
    uint32_t lo = 0, hi = 0;
    uint64_t nonfinite = 0;
    skin_film_sample_range(film, &lo, &hi, &nonfinite);
    if (lo > INT32_MAX)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: %u samples per pixel do not fit the spp attribute", exr_path,
                          lo);
    if (lo != hi && hi > FILM_FLOAT_EXACT_COUNT)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: uneven sample counts up to %u do not fit a float channel",
                          exr_path, hi);
    rc = probe_destination(ctx, exr_path);
    if (rc == SKIN_OK && png_path)
        rc = probe_destination(ctx, png_path);
    if (rc != SKIN_OK)
        return rc;

    skin_image_t img;
    rc = film_to_image(ctx, film, lo != hi, &img);
    if (rc == SKIN_OK)
        rc = set_attributes(ctx, &img, film, meta, (int)lo, nonfinite);
    skin_image_exr_options_t options = {meta->half ? SKIN_IMAGE_EXR_HALF : SKIN_IMAGE_EXR_FLOAT, SKIN_IMAGE_EXR_ZIP};
    if (rc == SKIN_OK)
        rc = skin_image_write_exr(ctx, &img, exr_path, &options);
    if (rc == SKIN_OK && png_path)
        rc = skin_image_write_png(ctx, &img, png_path, exposure_stops);
    skin_image_destroy(&img);
    return rc;
}

/* ---------------------------------------------------------------- reading */

/* Channel indices of the film's channels in `img` (samples.count: -1 if absent). */
static skin_result_t find_channels(skin_context_t *ctx, const char *path, const skin_image_t *img,
                                   int index[SKIN_FILM_FILE_CHANNELS_MAX])
{
    skin_result_t rc = skin_image_require_channels(ctx, img, path, skin_film_channel_names, SKIN_FILM_AOV_CHANNELS);
    if (rc != SKIN_OK)
        return rc;
    for (int c = 0; c < SKIN_FILM_AOV_CHANNELS; ++c)
        index[c] = skin_image_find_channel(img, skin_film_channel_names[c]);
    index[SKIN_FILM_AOV_CHANNELS] = skin_image_find_channel(img, SKIN_FILM_SAMPLES_CHANNEL);
    return SKIN_OK;
}

/* Refuse NaN or infinite pixels, naming the first one in full-frame coordinates. */
static skin_result_t check_finite(skin_context_t *ctx, const char *path, const skin_image_t *img,
                                  const skin_film_crop_t *crop)
{
    size_t first = 0;
    size_t bad = skin_image_count_nonfinite(img, &first);
    if (bad == 0)
        return SKIN_OK;
    size_t pixel = first / (size_t)img->channels;
    int channel = (int)(first % (size_t)img->channels);
    int x = crop->x0 + (int)(pixel % (size_t)img->width), y = crop->y0 + (int)(pixel / (size_t)img->width);
    return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %zu NaN or infinite values (first: channel %s at pixel %d,%d)",
                      path, bad, img->channel_names[channel], x, y);
}

/* n for one pixel: its samples.count value, or spp. */
static skin_result_t pixel_count(skin_context_t *ctx, const char *path, const float *v, int count_channel, int spp,
                                 uint32_t *n)
{
    if (count_channel < 0) {
        *n = (uint32_t)spp;
        return SKIN_OK;
    }
    float f = v[count_channel];
    if (f < 0.0f || f > (float)FILM_FLOAT_EXACT_COUNT || f != floorf(f))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %s value %g is not a sample count", path,
                          SKIN_FILM_SAMPLES_CHANNEL, (double)f);
    *n = (uint32_t)f;
    return SKIN_OK;
}

/* Rebuild the sums of one pixel from its means, variances and n (see the top). */
static skin_result_t pixel_from_means(skin_context_t *ctx, const char *path, const float *v, const int *index,
                                      uint32_t samples, skin_film_pixel_t *p)
{
    double n = (double)samples;
    for (int c = 0; c < 3; ++c) {
        double mean = (double)v[index[c]];
        double variance = (double)v[index[9 + c]];
        if (variance < 0.0)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: negative variance %g", path, variance);
        p->beauty[c] = mean * n;
        p->beauty_sq[c] = (samples >= 2 ? variance * n * (n - 1.0) : 0.0) + mean * mean * n;
        p->subsurface[c] = (double)v[index[3 + c]] * n;
        p->specular[c] = (double)v[index[6 + c]] * n;
        p->normal[c] = (double)v[index[12 + c]] * n;
    }
    p->depth = (double)v[index[15]] * n;
    p->samples = samples;
    p->nonfinite = 0;
    return SKIN_OK;
}

static skin_result_t image_to_film(skin_context_t *ctx, const char *path, const skin_image_t *img,
                                   const skin_film_header_t *h, skin_film_t *film)
{
    int index[SKIN_FILM_FILE_CHANNELS_MAX];
    skin_result_t rc = find_channels(ctx, path, img, index);
    if (rc == SKIN_OK)
        rc = check_finite(ctx, path, img, &h->crop);
    for (int y = 0; y < img->height && rc == SKIN_OK; ++y) {
        for (int x = 0; x < img->width && rc == SKIN_OK; ++x) {
            const float *v = skin_image_pixel(img, x, y);
            uint32_t n = 0;
            rc = pixel_count(ctx, path, v, index[SKIN_FILM_AOV_CHANNELS], h->spp, &n);
            if (rc == SKIN_OK)
                rc = pixel_from_means(ctx, path, v, index, n, skin_film_pixel(film, h->crop.x0 + x, h->crop.y0 + y));
        }
    }
    return rc;
}

skin_result_t skin_film_read(skin_context_t *ctx, const char *path, skin_film_t **out, skin_film_meta_t *meta)
{
    *out = NULL;
    skin_image_t img;
    skin_result_t rc = skin_image_read(ctx, path, 0, &img);
    if (rc != SKIN_OK)
        return rc;
    skin_film_header_t h;
    rc = skin_film_header_parse(ctx, path, &img, &h, meta);
    int width = h.crop.x1 - h.crop.x0, height = h.crop.y1 - h.crop.y0;
    if (rc == SKIN_OK && (img.width != width || img.height != height))
        rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %d x %d pixels, but the crop %d,%d,%d,%d is %d x %d", path,
                        img.width, img.height, h.crop.x0, h.crop.y0, h.crop.x1, h.crop.y1, width, height);
    skin_film_t *film = NULL;
    if (rc == SKIN_OK) {
        rc = skin_film_create(ctx, h.full_width, h.full_height, &h.crop, &film);
        if (rc == SKIN_ERR_BAD_VALUE)
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: crop of %d x %d pixels is too large", path, width, height);
    }
    if (rc == SKIN_OK)
        rc = image_to_film(ctx, path, &img, &h, film);
    skin_image_destroy(&img);
    if (rc != SKIN_OK) {
        skin_film_destroy(&film);
        if (meta)
            skin_film_meta_init(meta);
        return rc;
    }
    *out = film;
    return SKIN_OK;
}
