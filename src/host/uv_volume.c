/*
 * uv_volume.c — the host build of the uv volume (see uv_volume.h): texture checks and
 * packing, UV charts, the two boundary scenes, the per-layer majorants.
 *
 * Charts: every triangle edge is listed with its welded end vertices (sorted pair) and
 * the two corner UVs; the list is sorted by the pair, so the two triangles of a manifold
 * edge sit side by side, and they are joined (union-find, path halving) when both end
 * vertices carry the same UV in both. A seam edge separates charts; so does an edge used
 * by one or more than two triangles. Chart ids are the union-find roots (only equality is
 * ever asked). Per triangle also its UV stretch (uv.h step 4): the UV map's Jacobian in a
 * frame of the triangle's plane, its largest singular value from the Frobenius norm and the
 * determinant.
 *
 * Bounds: σt = σa + μs with μs constant per layer; σa(Eq. 4) is bilinear in (melanin, blend)
 * and σa(Eq. 6) in (hemoglobin, oxygenation), so over the box of field ranges its extremes
 * sit at the four corners. Lookups return convex combinations of texels (uv.h), inside the
 * box. Ink only adds to the dermis's σa, by at most each channel's largest texel.
 *
 * Ink: the channels ink_r, ink_g, ink_b (all three or none; finite, >= 0, mm⁻¹) are packed
 * as 3 floats per texel already in per scene unit (× unit_mm); the band comes from the
 * attributes ink_depth_min_mm / ink_depth_max_mm (skin/edit.h's defaults where absent) and
 * must satisfy 0 <= a < b <= D. The epidermis thickness t (the inner mesh's offset, from
 * which the band's depth counts) is params.thickness_mm, or, when that is not positive,
 * measured: the least distance between an outer vertex and its inner copy (skin_mesh_offset
 * moves every vertex by t times a scale >= 1, exactly 1 on smooth skin).
 */
#include "skin/uv_volume.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "skin/edit.h"

#define UV_CHART_TOLERANCE 1e-6f

/* The volume and what it owns (the kernel struct first, so the handle is its address). */
typedef struct uv_volume_host {
    skin_uv_volume_t volume;
    float *texels;
    float *ink;
    uint32_t *chart;
    float *stretch;
} uv_volume_host_t;

skin_uv_params_t skin_uv_params_default(void)
{
    skin_uv_params_t p;
    p.unit_mm = 1.0;
    p.dermis_depth_mm = 2.0;
    p.oxygenation = SKIN_BIO_DEFAULT_OXYGENATION;
    p.g = 0.0;
    p.channels = NULL;
    p.thickness_mm = NAN;
    return p;
}

/* ---------------------------------------------------------------- texture */

/* Every value of `channel` finite and in [0, hi] (hi INFINITY: only >= 0). */
static skin_result_t check_channel_range(skin_context_t *ctx, const char *name, const skin_image_t *img, int channel,
                                         float hi, const char *range)
{
    size_t n = (size_t)img->width * (size_t)img->height, bad = 0, first = 0;
    for (size_t i = 0; i < n; ++i) {
        float x = img->pixels[i * (size_t)img->channels + (size_t)channel];
        if (!(x >= 0.0f && x <= hi) || !isfinite(x)) {
            if (bad++ == 0)
                first = i;
        }
    }
    if (bad == 0)
        return SKIN_OK;
    return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                      "%s: %zu of %zu values of '%s' are outside %s or not finite (the first at texel (%zu, %zu): %g)",
                      name, bad, n, img->channel_names[channel], range, first % (size_t)img->width,
                      first / (size_t)img->width, (double)img->pixels[first * (size_t)img->channels + (size_t)channel]);
}

static skin_result_t check_channel(skin_context_t *ctx, const char *name, const skin_image_t *img, int channel)
{
    return check_channel_range(ctx, name, img, channel, 1.0f, "[0, 1]");
}

/* Pack melanin, blend, hemoglobin, oxygenation per texel; field ranges and means. */
static skin_result_t pack_texture(skin_context_t *ctx, const char *name, const skin_image_t *img, double oxygenation,
                                  uv_volume_host_t *h, float lo[SKIN_UV_FIELD_COUNT], float hi[SKIN_UV_FIELD_COUNT])
{
    skin_result_t r = skin_image_require_coefficients(ctx, img, name);
    if (r != SKIN_OK)
        return r;
    int channel[SKIN_UV_FIELD_COUNT] = {skin_image_find_channel(img, "melanin"), skin_image_find_channel(img, "blend"),
                                        skin_image_find_channel(img, "hemoglobin"),
                                        skin_image_find_channel(img, "oxygenation")};
    for (int f = 0; f < SKIN_UV_FIELD_COUNT; ++f)
        if (channel[f] >= 0 && (r = check_channel(ctx, name, img, channel[f])) != SKIN_OK)
            return r;
    size_t n = (size_t)img->width * (size_t)img->height;
    h->texels = malloc(sizeof *h->texels * SKIN_UV_FIELD_COUNT * n);
    if (!h->texels)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory for %zu texels", name, n);
    double sum[SKIN_UV_FIELD_COUNT] = {0.0, 0.0, 0.0, 0.0};
    for (int f = 0; f < SKIN_UV_FIELD_COUNT; ++f) {
        lo[f] = INFINITY;
        hi[f] = -INFINITY;
    }
    for (size_t i = 0; i < n; ++i)
        for (int f = 0; f < SKIN_UV_FIELD_COUNT; ++f) {
            float x = channel[f] >= 0 ? img->pixels[i * (size_t)img->channels + (size_t)channel[f]] : (float)oxygenation;
            h->texels[SKIN_UV_FIELD_COUNT * i + (size_t)f] = x;
            sum[f] += x;
            lo[f] = fminf(lo[f], x);
            hi[f] = fmaxf(hi[f], x);
        }
    skin_uv_volume_t *v = &h->volume;
    v->texture.texels = h->texels;
    v->texture.width = img->width;
    v->texture.height = img->height;
    for (int f = 0; f < SKIN_UV_FIELD_COUNT; ++f)
        v->mean.v[f] = (float)(sum[f] / (double)n);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- ink */

/* The ink channels (μa, mm⁻¹) packed per scene unit, their per-channel maxima and the band. */
static skin_result_t pack_ink(skin_context_t *ctx, const char *name, const skin_image_t *img,
                              const skin_uv_params_t *p, uv_volume_host_t *h, skin_rgb_t *ink_max)
{
    static const char *const names[SKIN_CHANNELS] = {SKIN_EDIT_CHANNEL_INK_R, SKIN_EDIT_CHANNEL_INK_G,
                                                     SKIN_EDIT_CHANNEL_INK_B};
    int channel[SKIN_CHANNELS], found = 0;
    for (int c = 0; c < SKIN_CHANNELS; ++c) {
        channel[c] = skin_image_find_channel(img, names[c]);
        found += channel[c] >= 0;
        ink_max->v[c] = 0.0f;
    }
    if (found == 0)
        return SKIN_OK;
    for (int c = 0; c < SKIN_CHANNELS; ++c)
        if (channel[c] < 0)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                              "%s: has tattoo ink channels but not '%s' (ink needs ink_r, ink_g, ink_b)", name,
                              names[c]);
    skin_result_t r;
    for (int c = 0; c < SKIN_CHANNELS; ++c)
        if ((r = check_channel_range(ctx, name, img, channel[c], INFINITY, "[0, inf) per mm")) != SKIN_OK)
            return r;
    double a = SKIN_EDIT_DEFAULT_INK_DEPTH_MIN_MM, b = SKIN_EDIT_DEFAULT_INK_DEPTH_MAX_MM;
    int has_a = skin_image_get_double(img, SKIN_EDIT_ATTR_INK_DEPTH_MIN, &a);
    int has_b = skin_image_get_double(img, SKIN_EDIT_ATTR_INK_DEPTH_MAX, &b);
    if (!(a >= 0.0 && a < b && b <= p->dermis_depth_mm))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: ink depth band %g..%g mm is not 0 <= a < b <= %g mm (the dermis band depth)", name, a, b,
                          p->dermis_depth_mm);
    if (!has_a || !has_b)
        skin_note(ctx, "%s: ink channels without %s / %s: the ink lies %g..%g mm below the surface", name,
                  SKIN_EDIT_ATTR_INK_DEPTH_MIN, SKIN_EDIT_ATTR_INK_DEPTH_MAX, a, b);
    size_t n = (size_t)img->width * (size_t)img->height;
    h->ink = malloc(sizeof *h->ink * SKIN_CHANNELS * n);
    if (!h->ink)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory for the ink of %zu texels", name, n);
    float scale = (float)p->unit_mm;
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < SKIN_CHANNELS; ++c) {
            float x = img->pixels[i * (size_t)img->channels + (size_t)channel[c]] * scale;
            h->ink[SKIN_CHANNELS * i + (size_t)c] = x;
            ink_max->v[c] = fmaxf(ink_max->v[c], x);
        }
    skin_uv_volume_t *v = &h->volume;
    v->ink.texels = h->ink;
    v->ink.depth_min = (float)(a / p->unit_mm);
    v->ink.depth_max = (float)(b / p->unit_mm);
    return SKIN_OK;
}

/* t in scene units: the parameter, else the least vertex displacement between the meshes (0 if they differ). */
static float epidermis_thickness(const skin_mesh_t *outer, const skin_mesh_t *inner, const skin_uv_params_t *p)
{
    if (p->thickness_mm > 0.0 && isfinite(p->thickness_mm))
        return (float)(p->thickness_mm / p->unit_mm);
    if (inner->vertex_count != outer->vertex_count || outer->vertex_count == 0)
        return 0.0f;
    double least = INFINITY;
    for (uint32_t i = 0; i < outer->vertex_count; ++i) {
        double dx = (double)outer->positions[i].x - inner->positions[i].x;
        double dy = (double)outer->positions[i].y - inner->positions[i].y;
        double dz = (double)outer->positions[i].z - inner->positions[i].z;
        least = fmin(least, sqrt(dx * dx + dy * dy + dz * dz));
    }
    return (float)least;
}

/* ---------------------------------------------------------------- charts */

typedef struct uv_edge {
    uint32_t v0, v1;     /* welded vertices, v0 < v1 */
    uint32_t triangle;
    skin_uv_t uv0, uv1;  /* the triangle's UVs at v0 and v1 */
} uv_edge_t;

static int edge_compare(const void *pa, const void *pb)
{
    const uv_edge_t *a = pa, *b = pb;
    if (a->v0 != b->v0)
        return a->v0 < b->v0 ? -1 : 1;
    if (a->v1 != b->v1)
        return a->v1 < b->v1 ? -1 : 1;
    return a->triangle < b->triangle ? -1 : (a->triangle > b->triangle);
}

static uint32_t chart_find(uint32_t *parent, uint32_t t)
{
    while (parent[t] != t) {
        parent[t] = parent[parent[t]];
        t = parent[t];
    }
    return t;
}

static int uv_equal(skin_uv_t a, skin_uv_t b)
{
    return fabsf(a.u - b.u) <= UV_CHART_TOLERANCE && fabsf(a.v - b.v) <= UV_CHART_TOLERANCE;
}

static skin_result_t build_charts(skin_context_t *ctx, const char *name, const skin_mesh_t *mesh, uv_volume_host_t *h)
{
    uint32_t tc = mesh->triangle_count;
    size_t ec = 3 * (size_t)tc;
    uv_edge_t *edges = malloc(sizeof *edges * ec);
    h->chart = malloc(sizeof *h->chart * (size_t)(tc ? tc : 1));
    if (!edges || !h->chart) {
        free(edges);
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory for the UV charts", name);
    }
    for (uint32_t t = 0; t < tc; ++t) {
        h->chart[t] = t;
        for (int k = 0; k < 3; ++k) {
            int k1 = (k + 1) % 3;
            uint32_t a = mesh->triangles[3 * t + (uint32_t)k], b = mesh->triangles[3 * t + (uint32_t)k1];
            skin_uv_t ua = mesh->uvs[3 * t + (uint32_t)k], ub = mesh->uvs[3 * t + (uint32_t)k1];
            uv_edge_t *e = &edges[3 * (size_t)t + (size_t)k];
            e->triangle = t;
            e->v0 = a < b ? a : b;
            e->v1 = a < b ? b : a;
            e->uv0 = a < b ? ua : ub;
            e->uv1 = a < b ? ub : ua;
        }
    }
    qsort(edges, ec, sizeof *edges, edge_compare);
    for (size_t i = 0; i < ec;) {
        size_t j = i + 1;
        while (j < ec && edges[j].v0 == edges[i].v0 && edges[j].v1 == edges[i].v1)
            ++j;
        if (j - i == 2 && uv_equal(edges[i].uv0, edges[i + 1].uv0) && uv_equal(edges[i].uv1, edges[i + 1].uv1)) {
            uint32_t ra = chart_find(h->chart, edges[i].triangle), rb = chart_find(h->chart, edges[i + 1].triangle);
            if (ra != rb)
                h->chart[ra > rb ? ra : rb] = ra < rb ? ra : rb;
        }
        i = j;
    }
    free(edges);
    for (uint32_t t = 0; t < tc; ++t)
        h->chart[t] = chart_find(h->chart, t);
    h->volume.chart = h->chart;
    return SKIN_OK;
}

/* The largest singular value of triangle t's UV map (UV units per scene unit). */
static float triangle_stretch(const skin_mesh_t *m, uint32_t t)
{
    skin_vec3_t p0 = m->positions[m->triangles[3 * t]], p1 = m->positions[m->triangles[3 * t + 1]],
                p2 = m->positions[m->triangles[3 * t + 2]];
    skin_vec3_t e1 = skin_vec3_sub(p1, p0), e2 = skin_vec3_sub(p2, p0);
    /* A 2D frame in the triangle's plane: x along e1, y perpendicular in the plane. */
    double l1 = sqrt((double)skin_vec3_dot(e1, e1));
    skin_vec3_t n = skin_vec3_cross(e1, e2);
    double ln = sqrt((double)skin_vec3_dot(n, n));
    if (!(l1 > 0.0) || !(ln > 0.0))
        return INFINITY; /* degenerate: any UV jump passes (the chart alone decides, as before) */
    double x1 = l1, x2 = (double)skin_vec3_dot(e2, e1) / l1, y2 = ln / l1; /* p1 = (x1, 0), p2 = (x2, y2) */
    const skin_uv_t *uv = m->uvs + 3 * (size_t)t;
    double du1 = uv[1].u - uv[0].u, dv1 = uv[1].v - uv[0].v, du2 = uv[2].u - uv[0].u, dv2 = uv[2].v - uv[0].v;
    /* J = [dUV/dx dUV/dy]: from UV(p1) = J (x1, 0) and UV(p2) = J (x2, y2). */
    double jux = du1 / x1, jvx = dv1 / x1, juy = (du2 - jux * x2) / y2, jvy = (dv2 - jvx * x2) / y2;
    double frob = jux * jux + jvx * jvx + juy * juy + jvy * jvy, det = jux * jvy - jvx * juy;
    double disc = fmax(0.0, frob * frob - 4.0 * det * det);
    return (float)sqrt(0.5 * (frob + sqrt(disc)));
}

static skin_result_t build_stretch(skin_context_t *ctx, const char *name, const skin_mesh_t *mesh, uv_volume_host_t *h)
{
    h->stretch = malloc(sizeof *h->stretch * (size_t)(mesh->triangle_count ? mesh->triangle_count : 1));
    if (!h->stretch)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory for the UV stretch", name);
    for (uint32_t t = 0; t < mesh->triangle_count; ++t)
        h->stretch[t] = triangle_stretch(mesh, t);
    h->volume.stretch = h->stretch;
    return SKIN_OK;
}

/* ---------------------------------------------------------------- boundaries */

static skin_result_t attach_mesh(skin_context_t *ctx, RTCDevice device, RTCScene scene, const skin_mesh_t *mesh)
{
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *vb = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                        mesh->vertex_count);
    unsigned *ib = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                           mesh->triangle_count);
    if (!vb || !ib) {
        rtcReleaseGeometry(g);
        return skin_error(ctx, SKIN_ERR_NOMEM, "embree: cannot allocate the uv boundary buffers");
    }
    for (uint32_t i = 0; i < mesh->vertex_count; ++i) {
        vb[3 * i] = mesh->positions[i].x;
        vb[3 * i + 1] = mesh->positions[i].y;
        vb[3 * i + 2] = mesh->positions[i].z;
    }
    memcpy(ib, mesh->triangles, sizeof(unsigned) * 3 * mesh->triangle_count);
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    return SKIN_OK;
}

static skin_result_t build_boundaries(skin_context_t *ctx, RTCDevice device, const skin_mesh_t *outer,
                                      const skin_mesh_t *inner, skin_uv_volume_t *v)
{
    for (int l = 0; l < 2; ++l) {
        v->boundary[l] = rtcNewScene(device);
        if (!v->boundary[l])
            return skin_error(ctx, SKIN_ERR_RUNTIME, "embree: cannot create the uv boundary scenes");
        rtcSetSceneFlags(v->boundary[l], RTC_SCENE_FLAG_ROBUST);
    }
    skin_result_t r;
    if ((r = attach_mesh(ctx, device, v->boundary[SKIN_UV_EPIDERMIS], outer)) != SKIN_OK ||
        (r = attach_mesh(ctx, device, v->boundary[SKIN_UV_EPIDERMIS], inner)) != SKIN_OK ||
        (r = attach_mesh(ctx, device, v->boundary[SKIN_UV_DERMIS], inner)) != SKIN_OK)
        return r;
    for (int l = 0; l < 2; ++l)
        rtcCommitScene(v->boundary[l]);
    if (rtcGetDeviceError(device) != RTC_ERROR_NONE)
        return skin_error(ctx, SKIN_ERR_RUNTIME, "embree: building the uv boundary scenes failed");
    return SKIN_OK;
}

/* ---------------------------------------------------------------- constants and bounds */

static void scale_channels(skin_uv_volume_t *v, const skin_uv_params_t *p)
{
    skin_bio_channels_t ch;
    if (p->channels)
        ch = *p->channels;
    else
        skin_bio_channels_init(&ch, p->g);
    skin_bio_channels_scale(&ch, (float)p->unit_mm);
    v->channels = ch;
    v->g = (float)p->g;
    v->dermis_depth = (float)(p->dermis_depth_mm / p->unit_mm);
}

/* σt bounds of a layer: σa at the four corners of its two fields' range box, plus μs. */
static void layer_bounds(skin_uv_volume_t *v, int layer, const float lo[SKIN_UV_FIELD_COUNT],
                         const float hi[SKIN_UV_FIELD_COUNT])
{
    const skin_bio_channels_t *ch = &v->channels;
    int f0 = layer == SKIN_UV_EPIDERMIS ? SKIN_UV_MELANIN : SKIN_UV_HEMOGLOBIN;
    int f1 = layer == SKIN_UV_EPIDERMIS ? SKIN_UV_BLEND : SKIN_UV_OXYGENATION;
    skin_uv_bounds_t *b = &v->bounds[layer];
    for (int c = 0; c < SKIN_CHANNELS; c++) {
        float amax = -INFINITY, amin = INFINITY;
        for (int k = 0; k < 4; ++k) {
            float x0 = k & 1 ? hi[f0] : lo[f0], x1 = k & 2 ? hi[f1] : lo[f1];
            float a = layer == SKIN_UV_EPIDERMIS ? skin_bio_mu_a_epidermis(ch, c, x0, x1)
                                                 : skin_bio_mu_a_dermis(ch, c, x0, x1);
            amax = fmaxf(amax, a);
            amin = fminf(amin, a);
        }
        float mu_s = layer == SKIN_UV_EPIDERMIS ? ch->mu_s_epidermis[c] : ch->mu_s_dermis[c];
        /* A relative float margin: the kernel's mixing rounds differently from these corners. */
        b->sigma_maj.v[c] = (amax + mu_s) * (1.0f + 1e-5f);
        b->sigma_min.v[c] = fmaxf(0.0f, (amin + mu_s) * (1.0f - 1e-5f));
    }
}

/* ---------------------------------------------------------------- create */

static skin_result_t check_params(skin_context_t *ctx, const char *name, const skin_mesh_t *outer,
                                  const skin_mesh_t *inner, const skin_uv_params_t *p)
{
    if (!(p->unit_mm > 0.0) || !isfinite(p->unit_mm))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: unit_mm %g must be positive", name, p->unit_mm);
    if (!(p->dermis_depth_mm > 0.0) || !isfinite(p->dermis_depth_mm))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: dermis depth %g mm must be positive", name, p->dermis_depth_mm);
    if (!(p->oxygenation >= 0.0 && p->oxygenation <= 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: oxygenation %g is outside [0, 1]", name, p->oxygenation);
    if (!(p->g > -1.0 && p->g < 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: anisotropy g %g must lie in (-1, 1)", name, p->g);
    if (!outer->has_uvs)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: uv mode needs a mesh with texture coordinates", name);
    if (inner->triangle_count != outer->triangle_count || outer->triangle_count == 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: the inner surface must have the outer one's triangles", name);
    return SKIN_OK;
}

skin_result_t skin_uv_volume_create(skin_context_t *ctx, RTCDevice device, const char *name, const skin_mesh_t *outer,
                                    const skin_mesh_t *inner, const skin_image_t *coefficients,
                                    const skin_uv_params_t *params, skin_uv_volume_t **out)
{
    *out = NULL;
    skin_uv_params_t defaults = skin_uv_params_default();
    const skin_uv_params_t *p = params ? params : &defaults;
    skin_result_t r = check_params(ctx, name, outer, inner, p);
    if (r != SKIN_OK)
        return r;
    if (!(isnan(p->thickness_mm) || (p->thickness_mm > 0.0 && isfinite(p->thickness_mm))))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: epidermis thickness %g mm must be positive", name,
                          p->thickness_mm);
    uv_volume_host_t *h = calloc(1, sizeof *h);
    if (!h)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", name);
    skin_uv_volume_t *v = &h->volume;
    v->outer = outer;
    v->inner = inner;
    scale_channels(v, p);
    v->thickness = epidermis_thickness(outer, inner, p);
    float lo[SKIN_UV_FIELD_COUNT], hi[SKIN_UV_FIELD_COUNT];
    skin_rgb_t ink_max;
    if ((r = pack_texture(ctx, name, coefficients, p->oxygenation, h, lo, hi)) != SKIN_OK ||
        (r = pack_ink(ctx, name, coefficients, p, h, &ink_max)) != SKIN_OK ||
        (r = build_charts(ctx, name, outer, h)) != SKIN_OK || (r = build_stretch(ctx, name, outer, h)) != SKIN_OK ||
        (r = build_boundaries(ctx, device, outer, inner, v)) != SKIN_OK) {
        skin_uv_volume_destroy(&v);
        return r;
    }
    if (v->ink.texels && !(v->thickness > 0.0f)) {
        skin_uv_volume_destroy(&v);
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: the ink's depth band counts from the outer surface, but the inner mesh is not an offset "
                          "of the outer one and no epidermis thickness was given",
                          name);
    }
    if (skin_image_find_channel(coefficients, "thickness") >= 0) {
        if (v->ink.texels)
            skin_note(ctx,
                      "%s: uv mode does not read the 'thickness' channel: the epidermis is the offset by thickness_mm "
                      "(%g mm), and the ink's depth band counts from it",
                      name, (double)v->thickness * p->unit_mm);
        else
            skin_note(ctx,
                      "%s: uv mode does not read the 'thickness' channel: the epidermis is the offset by thickness_mm",
                      name);
    }
    layer_bounds(v, SKIN_UV_EPIDERMIS, lo, hi);
    layer_bounds(v, SKIN_UV_DERMIS, lo, hi);
    for (int c = 0; c < SKIN_CHANNELS; c++) /* ink only adds to the dermis's σa (the minorant keeps) */
        v->bounds[SKIN_UV_DERMIS].sigma_maj.v[c] += ink_max.v[c] * (1.0f + 1e-5f);
    *out = v;
    return SKIN_OK;
}

void skin_uv_volume_destroy(skin_uv_volume_t **volume)
{
    if (!volume || !*volume)
        return;
    uv_volume_host_t *h = (uv_volume_host_t *)*volume;
    for (int l = 0; l < 2; ++l)
        if (h->volume.boundary[l])
            rtcReleaseScene(h->volume.boundary[l]);
    free(h->texels);
    free(h->ink);
    free(h->chart);
    free(h->stretch);
    free(h);
    *volume = NULL;
}
