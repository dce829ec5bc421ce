/*
 * uv.c — one uv-mode medium lookup: hashed direction, the two Embree casts to the layer
 * boundary, the correct Eq. 8 lerp (or the coefficient lerp across UV charts), the bilinear
 * texture read, the tattoo ink's depth band and the biophysical mixing (see uv.h for the
 * method and its reasons).
 *
 * Hash: the three coordinates' float bits (and the layer) go through a 32-bit integer
 * finaliser (the "lowbias32" constants of Wellons' hash prospector), chained; two 24-bit
 * outputs give z = 1 - 2 u1 and φ = 2π u2, a uniform direction on the sphere.
 *
 * Units: scene units, coefficients per scene unit. No allocation, no globals; the Embree
 * scenes are committed and read-only.
 */
#include "skin/uv.h"

#include <math.h>
#include <string.h>

#include "kernel/embree_ray.h"
#include "skin/texture.h"

/* ---------------------------------------------------------------- direction */

SKIN_DEVICE uint32_t skin_uv_hash(uint32_t x)
{
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

SKIN_DEVICE uint32_t skin_uv_bits(float f)
{
    union {
        float f;
        uint32_t u;
    } b;
    b.f = f == 0.0f ? 0.0f : f; /* -0 and +0 are one point */
    return b.u;
}

skin_vec3_t skin_uv_direction(skin_vec3_t p, int layer)
{
    uint32_t h = skin_uv_hash(skin_uv_bits(p.x) ^ 0x9e3779b9u * (uint32_t)(layer + 1));
    h = skin_uv_hash(h ^ skin_uv_bits(p.y));
    h = skin_uv_hash(h ^ skin_uv_bits(p.z));
    uint32_t h2 = skin_uv_hash(h ^ 0x85ebca6bu);
    float u1 = (float)(h >> 8) * (1.0f / 16777216.0f), u2 = (float)(h2 >> 8) * (1.0f / 16777216.0f);
    float z = 1.0f - 2.0f * u1, r = sqrtf(fmaxf(0.0f, 1.0f - z * z)), phi = 2.0f * SKIN_PI * u2;
    return skin_vec3(r * cosf(phi), r * sinf(phi), z);
}

/* ---------------------------------------------------------------- texture */

skin_uv_values_t skin_uv_texture_sample(const skin_uv_texture_t *t, skin_uv_t uv)
{
    skin_texel_bilinear_t b = skin_texel_bilinear_at(t->width, t->height, uv.u, uv.v);
    skin_uv_values_t r;
    for (int f = 0; f < SKIN_UV_FIELD_COUNT; f++)
        r.v[f] = skin_texel_bilinear(t->texels, SKIN_UV_FIELD_COUNT, &b, f);
    return r;
}

/* The ink μa at (u, v): the same texels and weights as skin_uv_texture_sample. */
SKIN_DEVICE skin_rgb_t skin_uv_ink_sample(const skin_uv_volume_t *v, skin_uv_t uv)
{
    skin_texel_bilinear_t b = skin_texel_bilinear_at(v->texture.width, v->texture.height, uv.u, uv.v);
    skin_rgb_t r;
    for (int c = 0; c < SKIN_CHANNELS; c++)
        r.v[c] = skin_texel_bilinear(v->ink.texels, SKIN_CHANNELS, &b, c);
    return r;
}

SKIN_DEVICE skin_rgb_t skin_uv_rgb_lerp(skin_rgb_t a, float dist_a, skin_rgb_t b, float dist_b)
{
    float w_a = skin_uv_lerp_weight(dist_a, dist_b);
    skin_rgb_t r;
    for (int c = 0; c < SKIN_CHANNELS; c++)
        r.v[c] = w_a * a.v[c] + (1.0f - w_a) * b.v[c];
    return r;
}

SKIN_DEVICE skin_uv_values_t skin_uv_values_lerp(skin_uv_values_t a, float dist_a, skin_uv_values_t b, float dist_b)
{
    float w_a = skin_uv_lerp_weight(dist_a, dist_b);
    skin_uv_values_t r;
    for (int f = 0; f < SKIN_UV_FIELD_COUNT; f++)
        r.v[f] = w_a * a.v[f] + (1.0f - w_a) * b.v[f];
    return r;
}

/* ---------------------------------------------------------------- casts */

/* A boundary hit: distance, the triangle, its UV there, and the perpendicular depth of the origin. */
typedef struct skin_uv_hit {
    float dist;     /* along the ray, scene units */
    uint32_t prim;  /* triangle (same index in the outer and inner meshes) */
    skin_uv_t uv;
    float depth;    /* distance from the ray origin to the triangle's plane */
} skin_uv_hit_t;

static int skin_uv_cast(const skin_uv_volume_t *v, int layer, skin_vec3_t origin, skin_vec3_t dir, skin_uv_hit_t *hit)
{
    struct RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    struct RTCRayHit rh = skin_embree_ray(origin, dir, INFINITY);
    rtcIntersect1(v->boundary[layer], &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
        return 0;
    /* Epidermis: geomID 0 is the outer mesh, 1 the inner; dermis: 0 is the inner mesh. */
    const skin_mesh_t *m = layer == SKIN_UV_EPIDERMIS && rh.hit.geomID == 0 ? v->outer : v->inner;
    hit->dist = rh.ray.tfar;
    hit->prim = rh.hit.primID;
    hit->uv = skin_mesh_uv_at(m, rh.hit.primID, rh.hit.u, rh.hit.v);
    float ng_length = sqrtf(rh.hit.Ng_x * rh.hit.Ng_x + rh.hit.Ng_y * rh.hit.Ng_y + rh.hit.Ng_z * rh.hit.Ng_z);
    float cosine = ng_length > 0.0f ? (rh.hit.Ng_x * dir.x + rh.hit.Ng_y * dir.y + rh.hit.Ng_z * dir.z) / ng_length
                                    : 1.0f;
    hit->depth = hit->dist * fabsf(cosine);
    return 1;
}

/* UV lerp allowed on a chart (uv.h step 4): the UVs no farther apart than 4 s (a + b). */
SKIN_DEVICE int skin_uv_continuous(const skin_uv_volume_t *v, const skin_uv_hit_t *a, const skin_uv_hit_t *b)
{
    float du = a->uv.u - b->uv.u, dv = a->uv.v - b->uv.v;
    float reach = 4.0f * fmaxf(v->stretch[a->prim], v->stretch[b->prim]) * (a->dist + b->dist);
    return du * du + dv * dv <= reach * reach;
}

/* ---------------------------------------------------------------- the lookup */

void skin_uv_locate(const skin_uv_volume_t *v, int layer, skin_vec3_t p, skin_vec3_t d, skin_uv_locate_t *out)
{
    skin_uv_hit_t a, b;
    int has_a = skin_uv_cast(v, layer, p, d, &a);
    int has_b = skin_uv_cast(v, layer, p, skin_vec3_neg(d), &b);
    if (layer == SKIN_UV_DERMIS) { /* the band: perpendicular depth at most D */
        has_a = has_a && a.depth <= v->dermis_depth;
        has_b = has_b && b.depth <= v->dermis_depth;
    }
    out->hits = (has_a ? 1 : 0) | (has_b ? 2 : 0);
    out->dist_a = has_a ? a.dist : INFINITY;
    out->dist_b = has_b ? b.dist : INFINITY;
    out->uv_a = has_a ? a.uv : (skin_uv_t){0.0f, 0.0f};
    out->uv_b = has_b ? b.uv : (skin_uv_t){0.0f, 0.0f};
    out->same_chart = 0;
    if (has_a && has_b) {
        out->same_chart = v->chart[a.prim] == v->chart[b.prim] && skin_uv_continuous(v, &a, &b);
        if (out->same_chart) {
            out->uv = skin_uv_lerp(a.uv, a.dist, b.uv, b.dist);
            out->values = skin_uv_texture_sample(&v->texture, out->uv);
        } else {
            out->uv = a.dist <= b.dist ? a.uv : b.uv;
            out->values = skin_uv_values_lerp(skin_uv_texture_sample(&v->texture, a.uv), a.dist,
                                              skin_uv_texture_sample(&v->texture, b.uv), b.dist);
        }
    } else if (has_a || has_b) {
        out->uv = has_a ? a.uv : b.uv;
        out->values = skin_uv_texture_sample(&v->texture, out->uv);
    } else {
        /* Dermis below the band (or, in the epidermis, a ray slipping through an edge: the
         * shell is closed, so only float round-off gets here): the texture mean. */
        out->uv = (skin_uv_t){0.0f, 0.0f};
        out->values = v->mean;
    }
    /* Tattoo ink (uv.h): the depth below the outer surface, d = t + z with z the nearer
     * counted hit's perpendicular depth; ink only inside [a, b], read like the fields above. */
    for (int c = 0; c < SKIN_CHANNELS; c++)
        out->ink.v[c] = 0.0f;
    out->depth = 0.0f;
    if (layer != SKIN_UV_DERMIS)
        return;
    float z = has_a && has_b ? fminf(a.depth, b.depth) : has_a ? a.depth : has_b ? b.depth : INFINITY;
    out->depth = v->thickness + z;
    if (!v->ink.texels || !(out->depth >= v->ink.depth_min && out->depth <= v->ink.depth_max))
        return;
    if (has_a && has_b && !out->same_chart)
        out->ink = skin_uv_rgb_lerp(skin_uv_ink_sample(v, a.uv), a.dist, skin_uv_ink_sample(v, b.uv), b.dist);
    else
        out->ink = skin_uv_ink_sample(v, out->uv);
}

void skin_uv_mix(const skin_uv_volume_t *v, int layer, const skin_uv_locate_t *at, skin_rgb_t *sigma_a,
                 skin_rgb_t *sigma_s)
{
    const skin_bio_channels_t *ch = &v->channels;
    for (int c = 0; c < SKIN_CHANNELS; c++) {
        if (layer == SKIN_UV_EPIDERMIS) {
            sigma_a->v[c] =
                skin_bio_mu_a_epidermis(ch, c, at->values.v[SKIN_UV_MELANIN], at->values.v[SKIN_UV_BLEND]);
            sigma_s->v[c] = ch->mu_s_epidermis[c];
        } else {
            sigma_a->v[c] =
                skin_bio_mu_a_dermis(ch, c, at->values.v[SKIN_UV_HEMOGLOBIN], at->values.v[SKIN_UV_OXYGENATION]) +
                at->ink.v[c];
            sigma_s->v[c] = ch->mu_s_dermis[c];
        }
    }
}

void skin_uv_coefficients(const skin_uv_volume_t *v, int layer, skin_vec3_t p, skin_rgb_t *sigma_a,
                          skin_rgb_t *sigma_s)
{
    skin_uv_locate_t at;
    skin_uv_locate(v, layer, p, skin_uv_direction(p, layer), &at);
    skin_uv_mix(v, layer, &at, sigma_a, sigma_s);
}
