/*
 * light_set.c — scene light descriptions → the kernel's light set (see light_set.h).
 *
 * Steps: validate each description (messages name "lights[i].<key>"), convert it to a
 * skin_light_t (color × scale; travel direction → unit to_light; rotation in degrees →
 * cos/sin; environment maps loaded and owned here), estimate each light's power into the
 * scene's bounding sphere when selecting by power, and turn the weights into a pmf and a
 * CDF (double sums; the CDF ends at exactly 1). Power estimates use the Rec. 709 luminance
 * of light.h; their formulas are in light_set.h.
 */
#include "skin/light_set.h"

#include <math.h>
#include <stdlib.h>

#define SKIN_LIGHT_SET_PI 3.14159265358979323846

/* ---------------------------------------------------------------- validation */

static int skin_light_set_finite3(const double v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static skin_result_t skin_light_set_check_desc(skin_context_t *ctx, const skin_light_desc_t *desc, int i)
{
    if (desc->type < SKIN_LIGHT_BACKGROUND || desc->type > SKIN_LIGHT_POINT)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "lights[%d].type: unknown light type %d", i, (int)desc->type);
    for (int k = 0; k < 3; k++)
        if (!isfinite(desc->color[k]) || desc->color[k] < 0.0)
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "lights[%d].color: expected finite values >= 0, got %g",
                              i, desc->color[k]);
    if (!isfinite(desc->scale) || desc->scale < 0.0)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "lights[%d].scale: expected a finite number >= 0, got %g", i,
                          desc->scale);
    if (desc->type == SKIN_LIGHT_DIRECTIONAL) {
        const double *d = desc->direction;
        if (!skin_light_set_finite3(d) || !(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 0.0))
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "lights[%d].direction: expected a non-zero finite vector",
                              i);
    }
    if (desc->type == SKIN_LIGHT_POINT && !skin_light_set_finite3(desc->position))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "lights[%d].position: expected finite coordinates", i);
    if (desc->type == SKIN_LIGHT_ENVIRONMENT) {
        if (!isfinite(desc->rotation_deg))
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "lights[%d].rotation: expected a finite angle", i);
        if (desc->file[0] == '\0')
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "lights[%d].file: an environment light needs a map", i);
    }
    return SKIN_OK;
}

static skin_result_t skin_light_set_check_options(skin_context_t *ctx, const skin_light_set_options_t *o)
{
    if (o->selection != SKIN_LIGHT_SELECT_UNIFORM && o->selection != SKIN_LIGHT_SELECT_POWER)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "light selection: unknown strategy %d", (int)o->selection);
    if (o->selection == SKIN_LIGHT_SELECT_POWER &&
        (!(o->scene_radius > 0.0f) || !isfinite(o->scene_radius) || !isfinite(o->scene_center.x) ||
         !isfinite(o->scene_center.y) || !isfinite(o->scene_center.z)))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE,
                          "light selection: power selection needs a finite scene sphere of radius > 0");
    return SKIN_OK;
}

/* ---------------------------------------------------------------- conversion */

static skin_result_t skin_light_set_convert(skin_context_t *ctx, const skin_light_desc_t *desc,
                                            skin_light_t *light, skin_envmap_t **envmap)
{
    switch (desc->type) {
    case SKIN_LIGHT_BACKGROUND: light->kind = SKIN_LIGHT_KIND_BACKGROUND; break;
    case SKIN_LIGHT_ENVIRONMENT: light->kind = SKIN_LIGHT_KIND_ENVIRONMENT; break;
    case SKIN_LIGHT_DIRECTIONAL: light->kind = SKIN_LIGHT_KIND_DIRECTIONAL; break;
    case SKIN_LIGHT_POINT:
    default: light->kind = SKIN_LIGHT_KIND_POINT; break;
    }
    for (int k = 0; k < 3; k++)
        light->color.v[k] = (float)(desc->color[k] * desc->scale);
    light->to_light = skin_vec3(0.0f, 1.0f, 0.0f);
    light->position = skin_vec3((float)desc->position[0], (float)desc->position[1], (float)desc->position[2]);
    light->rotation_cos = 1.0f;
    light->rotation_sin = 0.0f;
    if (desc->type == SKIN_LIGHT_DIRECTIONAL) {
        const double *d = desc->direction;
        double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        light->to_light = skin_vec3((float)(-d[0] / len), (float)(-d[1] / len), (float)(-d[2] / len));
    }
    if (desc->type == SKIN_LIGHT_ENVIRONMENT) {
        double a = desc->rotation_deg * SKIN_LIGHT_SET_PI / 180.0;
        light->rotation_cos = (float)cos(a);
        light->rotation_sin = (float)sin(a);
        skin_result_t rc = skin_envmap_load(ctx, desc->file, envmap);
        if (rc != SKIN_OK)
            return rc;
        light->envmap = (*envmap)->map;
    }
    return SKIN_OK;
}

/* ---------------------------------------------------------------- selection */

static double skin_light_set_luminance3(double r, double g, double b)
{
    return SKIN_LIGHT_LUMINANCE_R * r + SKIN_LIGHT_LUMINANCE_G * g + SKIN_LIGHT_LUMINANCE_B * b;
}

/* Power (luminance-weighted) the light delivers into the sphere (c, r); see light_set.h. */
static double skin_light_set_power(const skin_light_t *light, const skin_envmap_t *envmap,
                                   const skin_light_set_options_t *o)
{
    const double pi = SKIN_LIGHT_SET_PI, r = o->scene_radius;
    const float *c = light->color.v;
    switch (light->kind) {
    case SKIN_LIGHT_KIND_BACKGROUND:
        return 4.0 * pi * pi * r * r * skin_light_set_luminance3(c[0], c[1], c[2]);
    case SKIN_LIGHT_KIND_ENVIRONMENT: {
        const double *e = envmap->radiance_integral;
        return pi * r * r * skin_light_set_luminance3(c[0] * e[0], c[1] * e[1], c[2] * e[2]);
    }
    case SKIN_LIGHT_KIND_DIRECTIONAL:
        return pi * r * r * skin_light_set_luminance3(c[0], c[1], c[2]);
    case SKIN_LIGHT_KIND_POINT:
    default: {
        double dx = (double)light->position.x - o->scene_center.x, dy = (double)light->position.y - o->scene_center.y;
        double dz = (double)light->position.z - o->scene_center.z;
        double dist2 = dx * dx + dy * dy + dz * dz;
        double omega = dist2 > r * r ? 2.0 * pi * (1.0 - sqrt(1.0 - r * r / dist2)) : 4.0 * pi;
        return omega * skin_light_set_luminance3(c[0], c[1], c[2]);
    }
    }
}

/* pmf and CDF from the weights (uniform when they are all zero or selection is uniform). */
static void skin_light_set_fill_selection(skin_light_set_host_t *h, int n, int uniform)
{
    double total = 0.0, acc = 0.0;
    for (int i = 0; i < n; i++)
        total += uniform ? 1.0 : h->power[i];
    if (!(total > 0.0)) {
        uniform = 1;
        total = n;
    }
    h->select_cdf[0] = 0.0f;
    for (int i = 0; i < n; i++) {
        double weight = uniform ? 1.0 : h->power[i];
        h->select_pmf[i] = (float)(weight / total);
        acc += weight;
        h->select_cdf[i + 1] = (float)(acc / total);
    }
    h->select_cdf[n] = 1.0f;
}

/* ---------------------------------------------------------------- lifetime */

skin_result_t skin_light_set_build(skin_context_t *ctx, const skin_light_desc_t *descs, int n,
                                   const skin_light_set_options_t *options, skin_light_set_host_t **out)
{
    skin_light_set_options_t uniform_options = {SKIN_LIGHT_SELECT_UNIFORM, {0.0f, 0.0f, 0.0f}, 0.0f};
    const skin_light_set_options_t *o = options ? options : &uniform_options;
    skin_result_t rc;
    *out = NULL;
    if (n < 0 || (n > 0 && !descs))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "lights: invalid light count %d", n);
    if ((rc = skin_light_set_check_options(ctx, o)) != SKIN_OK)
        return rc;
    for (int i = 0; i < n; i++)
        if ((rc = skin_light_set_check_desc(ctx, &descs[i], i)) != SKIN_OK)
            return rc;

    size_t count = (size_t)n;
    skin_light_set_host_t *h = (skin_light_set_host_t *)calloc(1, sizeof *h);
    if (h) {
        h->lights = (skin_light_t *)calloc(count ? count : 1u, sizeof *h->lights);
        h->select_pmf = (float *)calloc(count ? count : 1u, sizeof *h->select_pmf);
        h->select_cdf = (float *)calloc(count + 1u, sizeof *h->select_cdf);
        h->power = (float *)calloc(count ? count : 1u, sizeof *h->power);
        h->envmaps = (skin_envmap_t **)calloc(count ? count : 1u, sizeof *h->envmaps);
    }
    if (!h || !h->lights || !h->select_pmf || !h->select_cdf || !h->power || !h->envmaps) {
        skin_light_set_destroy(&h);
        return skin_error(ctx, SKIN_ERR_NOMEM, "lights: out of memory for %d lights", n);
    }
    h->set.count = n; /* before any map is loaded, so destroy frees what was */
    for (int i = 0; i < n; i++) {
        if ((rc = skin_light_set_convert(ctx, &descs[i], &h->lights[i], &h->envmaps[i])) != SKIN_OK) {
            skin_light_set_destroy(&h);
            return rc;
        }
        if (o->selection == SKIN_LIGHT_SELECT_POWER)
            h->power[i] = (float)skin_light_set_power(&h->lights[i], h->envmaps[i], o);
    }
    if (n > 0)
        skin_light_set_fill_selection(h, n, o->selection == SKIN_LIGHT_SELECT_UNIFORM);
    h->set.lights = h->lights;
    h->set.select_pmf = h->select_pmf;
    h->set.select_cdf = h->select_cdf;
    *out = h;
    return SKIN_OK;
}

void skin_light_set_destroy(skin_light_set_host_t **host)
{
    if (!host || !*host)
        return;
    skin_light_set_host_t *h = *host;
    if (h->envmaps)
        for (int i = 0; i < h->set.count; i++)
            skin_envmap_destroy(&h->envmaps[i]);
    free(h->envmaps);
    free(h->lights);
    free(h->select_pmf);
    free(h->select_cdf);
    free(h->power);
    free(h);
    *host = NULL;
}
