/*
 * integrator.c — volumetric path tracing through two-layer skin (see integrator.h).
 *
 * One loop per camera sample. Each iteration either
 *   - in air: finds the next surface (or the sky) and handles a surface vertex, or
 *   - inside a skin object: casts to the nearest boundary, runs one free flight in the
 *     current layer's medium up to it (tracking.h), and then either scatters (phase
 *     function) or handles the boundary: the inner mesh switches layers, the outer mesh
 *     is the interface seen from inside.
 * Surface vertices do next-event estimation (one light sample, MIS with the BSDF's
 * pdf, power heuristic) unless their BSDF is a delta lobe, and sample the BSDF to
 * continue. Escaping rays pick up the infinite lights, MIS-weighted against the light
 * sampling of the vertex they left.
 *
 * Volume vertices inside skin with a rough surface connect to a light through the
 * surface (settings.nee == SKIN_NEE_VOLUME, the default; "volume NEE"): a light
 * direction is sampled at the vertex x, then an exit direction from the light's side —
 * the rough interface's own sampling from the light direction, in the frame of the
 * surface normal the path last met (path.skin_normal), refracted into the skin — and the
 * ray from x back along it finds the exit point y on the surface, with the transmittance
 * to it by residual ratio tracking. The path x → y → light is then one of three
 * strategies for the same paths, combined by the power heuristic:
 *   A  phase sampling at x, free flight to y, light sampling at y (surface NEE),
 *   B  phase sampling at x, free flight to y, BSDF sampling at y, escape to the light,
 *   C  light sampling at x, exit sampling from the light's side, transmittance x → y;
 * densities in (direction at x) × (light direction): A = p_phase l, B = p_phase b (p_phase:
 * the scattering's density at x, guided or not: scatter_pdf),
 * C = l p_exit (l the light's solid-angle pdf, b the BSDF's; for a delta light only A and
 * C exist, in the direction at x alone). A and B learn of C through the path's record of
 * its last volume vertex (vnee_*), kept from the scattering to the exit after it. The
 * weights depend on directions only, so A and B may sample the transmittance to y by free
 * flight while C estimates it; each strategy is unbiased for its weighted share. pbrt-v4
 * and Mitsuba 3 stop shadow rays at dielectrics and have no C; it is what lets a sun be
 * seen from inside the skin without the surface's narrow refraction lobe being hit by
 * chance. settings.nee == SKIN_NEE_SURFACE keeps A and B only (the previous estimator).
 *
 * Free flights (chromatic estimator, the default): a channel per flight in proportion to
 * throughput × albedo with mixture weights over the channels; in homogeneous layers the
 * distance is sampled before the scene is cast and half the scatterings are
 * Dwivedi-guided towards the surface (scatter_direction, guide.h), in voxel and uv media
 * delta tracking runs against the sampled channel's own majorant (chromatic_flight_null).
 *
 * Geometric normals come from the mesh (counter-clockwise from outside, so outward);
 * the shading frame is the interpolated vertex normal, and a sample whose direction
 * lands on the wrong geometric side for its lobe is dropped (no light leaks).
 */
#include "skin/integrator.h"

#include <string.h>

#include "kernel/embree_ray.h"

#include "skin/guide.h"
#include "skin/phase.h"
#include "skin/texture.h"

/* Volume NEE is tried with a probability that follows the transmittance its connection
 * can at best have (vnee_probability), never below this floor: C stays a strategy
 * everywhere, and the effort goes where its contributions are. */
#define SKIN_VNEE_MIN_PROBABILITY 0.005f

/* Events after which a path is abandoned as a leak (never reached by sane scenes). */
#define PATH_MAX_EVENTS (1u << 22)

/* The state of one path (camera sample). */
typedef struct path_state {
    skin_vec3_t origin;     /* current ray origin, scene units */
    skin_vec3_t dir;        /* current ray direction, unit */
    skin_rgb_t throughput;  /* product of sampling weights so far, unitless */
    int object;             /* -1 in air, else the skin object the path is inside */
    int layer;              /* SKIN_LAYER_* while object >= 0 */
    int channel;            /* per-channel estimator: the path's channel; -1 for spectral */
    int bounces;            /* scattering events (surface and volume) so far */
    int entered_skin;       /* 1 once the path refracted into skin: subsurface light */
    int specular_path;      /* 1 when the first skin event was a reflection: specular light */
    int first_hit_done;     /* normal/depth AOVs recorded */
    float mis_pdf;          /* solid-angle pdf of the last BSDF sample; 0: camera or delta (no MIS) */
    skin_rgb_t pdf_ratio;   /* hero estimator: p_k(path) / mean_j p_j(path) per channel k (mean 1) */
    skin_vec3_t skin_normal; /* unit, outward: shading normal of the last outer-surface vertex of the
                                object the path is in (volume NEE's exit frame) */
    skin_vec3_t skin_point;  /* that vertex's position, scene units (the depth of volume vertices) */
    /* The last volume vertex while its flight and the exit after it are strategies A and B
     * of volume NEE (see the top of the file); vnee_scatter_pdf = 0 when there is none. */
    float vnee_scatter_pdf;  /* density of the direction sampled there (scatter_pdf), per sr */
    float vnee_probability;  /* the probability with which C was tried there, (0, 1] */
    skin_vec3_t vnee_origin; /* its position, scene units */
    skin_vec3_t vnee_dir;    /* the direction sampled there, unit (its exit frame is skin_normal,
                                which only changes at the outer-surface vertices that end the record) */
    int vnee_object;         /* the skin object it is in */
    /* The next free flight's share in Dwivedi-guided sampling (set by the scattering that
     * chose its direction, consumed by the flight; see scatter_direction). */
    float guide_fraction;    /* probability of the guided strategy there, [0, 1); 0: classic only */
    float guide_ratio;       /* guided direction pdf / phase pdf of the direction taken, unitless */
    float guide_stretch;     /* guided flight's sigma_t factor along it, 1 - mu / nu */
    int guided;              /* 1: this flight's direction and distance come from the guided strategy */
    skin_rgb_t albedo_hint;  /* single-scattering albedo at the last real collision in a heterogeneous
                                medium (1 before one): the chromatic estimator's channel choice there */
} path_state_t;

/* A ray-surface intersection with its frame. */
typedef struct surface_hit {
    float t;          /* ray parameter, scene units */
    skin_vec3_t p;    /* position */
    skin_vec3_t ng;   /* unit geometric normal, outward */
    skin_vec3_t ns;   /* unit shading normal, outward hemisphere of ng */
    int geom;         /* Embree geomID */
    int prim;         /* triangle */
} surface_hit_t;

/* ---------------------------------------------------------------- normal maps */

/* The RGB normal-map texel at (u, v) (texture.h: bilinear, wrapping, v = 0 the bottom row). */
static skin_vec3_t normal_map_texel(const skin_kernel_object_t *obj, skin_uv_t uv)
{
    skin_texel_bilinear_t b = skin_texel_bilinear_at(obj->normal_map_width, obj->normal_map_height, uv.u, uv.v);
    float c[3];
    for (int k = 0; k < 3; ++k)
        c[k] = skin_texel_bilinear(obj->normal_map, 3, &b, k);
    return skin_vec3(2.0f * c[0] - 1.0f, 2.0f * c[1] - 1.0f, 2.0f * c[2] - 1.0f);
}

/* The shading normal ns perturbed by the object's tangent-space normal map (tangent and
 * bitangent from the triangle's UV derivatives, OpenGL convention: +y along +v). */
static skin_vec3_t apply_normal_map(const skin_kernel_object_t *obj, const skin_mesh_t *m, uint32_t prim, float u,
                                    float v, skin_vec3_t ns)
{
    const uint32_t *tri = m->triangles + 3 * prim;
    const skin_uv_t *c = m->uvs + 3 * prim;
    skin_vec3_t e1 = skin_vec3_sub(m->positions[tri[1]], m->positions[tri[0]]);
    skin_vec3_t e2 = skin_vec3_sub(m->positions[tri[2]], m->positions[tri[0]]);
    float du1 = c[1].u - c[0].u, dv1 = c[1].v - c[0].v, du2 = c[2].u - c[0].u, dv2 = c[2].v - c[0].v;
    float det = du1 * dv2 - du2 * dv1;
    if (!(fabsf(det) > 1e-12f))
        return ns;
    skin_vec3_t t = skin_vec3_scale(skin_vec3_sub(skin_vec3_scale(e1, dv2), skin_vec3_scale(e2, dv1)), 1.0f / det);
    t = skin_vec3_normalize(skin_vec3_madd(t, ns, -skin_vec3_dot(t, ns)));
    skin_vec3_t b = skin_vec3_cross(ns, t);
    if (det < 0.0f)
        b = skin_vec3_neg(b);
    skin_vec3_t n = normal_map_texel(obj, skin_mesh_uv_at(m, prim, u, v));
    skin_vec3_t p = skin_vec3_add(skin_vec3_add(skin_vec3_scale(t, n.x), skin_vec3_scale(b, n.y)),
                                  skin_vec3_scale(ns, n.z));
    p = skin_vec3_normalize(p);
    return skin_vec3_dot(p, ns) > 0.05f ? p : ns;
}

/* ---------------------------------------------------------------- ray casts */

static int cast(const skin_kernel_data_t *kd, skin_vec3_t origin, skin_vec3_t dir, float t_far,
                skin_render_stats_t *stats, surface_hit_t *hit)
{
    struct RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    struct RTCRayHit rh = skin_embree_ray(origin, dir, t_far);
    rtcIntersect1(kd->scene, &context, &rh);
    stats->rays++;
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
        return 0;
    const skin_kernel_geom_t *g = &kd->geoms[rh.hit.geomID];
    const skin_mesh_t *m = g->mesh;
    const uint32_t *tri = m->triangles + 3 * rh.hit.primID;
    skin_vec3_t p0 = m->positions[tri[0]], p1 = m->positions[tri[1]], p2 = m->positions[tri[2]];
    float u = rh.hit.u, v = rh.hit.v, w = 1.0f - u - v;
    hit->t = rh.ray.tfar;
    hit->geom = (int)rh.hit.geomID;
    hit->prim = (int)rh.hit.primID;
    hit->p = skin_vec3(w * p0.x + u * p1.x + v * p2.x, w * p0.y + u * p1.y + v * p2.y, w * p0.z + u * p1.z + v * p2.z);
    hit->ng = skin_vec3_normalize(skin_vec3_cross(skin_vec3_sub(p1, p0), skin_vec3_sub(p2, p0)));
    const skin_vec3_t *corner = m->corner_normals + 3 * rh.hit.primID;
    skin_vec3_t n0 = corner[0], n1 = corner[1], n2 = corner[2];
    skin_vec3_t ns = skin_vec3(w * n0.x + u * n1.x + v * n2.x, w * n0.y + u * n1.y + v * n2.y,
                               w * n0.z + u * n1.z + v * n2.z);
    ns = skin_vec3_normalize(ns);
    ns = skin_vec3_dot(ns, hit->ng) > 0.0f ? ns : hit->ng;
    const skin_kernel_object_t *obj = &kd->objects[g->object];
    if (obj->normal_map && g->kind == SKIN_GEOM_SKIN_OUTER)
        ns = apply_normal_map(obj, m, rh.hit.primID, u, v, ns);
    hit->ns = skin_vec3_dot(ns, hit->ng) > 0.0f ? ns : hit->ng;
    return 1;
}

/* 1 when nothing blocks the segment from p towards dir over distance (INFINITY: to the sky). */
static int unoccluded(const skin_kernel_data_t *kd, skin_vec3_t p, skin_vec3_t dir, float distance,
                      skin_render_stats_t *stats)
{
    struct RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    struct RTCRay ray;
    memset(&ray, 0, sizeof ray);
    ray.org_x = p.x;
    ray.org_y = p.y;
    ray.org_z = p.z;
    ray.dir_x = dir.x;
    ray.dir_y = dir.y;
    ray.dir_z = dir.z;
    ray.tnear = 0.0f;
    ray.tfar = distance < INFINITY ? distance * (1.0f - 1e-4f) : INFINITY;
    ray.mask = 0xffffffffu;
    rtcOccluded1(kd->scene, &context, &ray);
    stats->rays++;
    return ray.tfar >= 0.0f; /* Embree sets tfar = -inf when occluded */
}

/* p pushed off the surface along ng to the side `dir` goes. */
static skin_vec3_t spawn(const skin_kernel_data_t *kd, skin_vec3_t p, skin_vec3_t ng, skin_vec3_t dir)
{
    float side = skin_vec3_dot(dir, ng) > 0.0f ? 1.0f : -1.0f;
    return skin_vec3_madd(p, ng, side * kd->settings.ray_epsilon);
}

/* ---------------------------------------------------------------- contributions */

SKIN_DEVICE float power_heuristic(float a, float b)
{
    float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0.0f ? a2 / (a2 + b2) : 0.0f;
}

/* The power heuristic's weight of strategy a among a, b, c (volume NEE's A, B, C). */
SKIN_DEVICE float power_heuristic3(float a, float b, float c)
{
    float a2 = a * a, sum = a2 + b * b + c * c;
    return sum > 0.0f ? a2 / sum : 0.0f;
}

/* `reflects_off_skin`: this light reaches the path by reflecting off skin it has not entered
 * (next-event estimation at the first skin vertex), so it is specular like path->specular_path. */
static void add_light(const path_state_t *path, int reflects_off_skin, skin_rgb_t contribution,
                      skin_film_sample_t *out)
{
    out->beauty = skin_rgb_add(out->beauty, contribution);
    if (path->entered_skin)
        out->subsurface = skin_rgb_add(out->subsurface, contribution);
    else if (path->specular_path || reflects_off_skin)
        out->specular = skin_rgb_add(out->specular, contribution);
}

/* Russian roulette and the depth cap after a scattering event; 0 ends the path. */
static int survive(const skin_kernel_data_t *kd, path_state_t *path, skin_rng_t *rng)
{
    path->bounces++;
    if (kd->settings.max_depth > 0 && path->bounces >= kd->settings.max_depth)
        return 0;
    if (path->bounces < kd->settings.rr_depth)
        return 1;
    /* Radiance inside a medium of index n is n² times the radiance it leaves as, and a
     * camera path carries that 1/n² in its throughput until it exits: judge the path by
     * what it will bring back, or roulette would kill half the paths inside skin. */
    float eta = path->object >= 0 ? kd->objects[path->object].interface.eta : 1.0f;
    float q = fminf(1.0f, skin_rgb_max(path->throughput) * eta * eta);
    if (!(q > 0.0f) || skin_rng_uniform(rng) >= q)
        return 0;
    path->throughput = skin_rgb_scale(path->throughput, 1.0f / q);
    return 1;
}

/* ---------------------------------------------------------------- surfaces */

/* The shading frame of an interface hit met travelling along `dir`, and wo = -dir in it;
 * the geometric normal's frame where the shading normal puts wo on the wrong side. */
static void interface_frame(const surface_hit_t *hit, skin_vec3_t dir, skin_frame_t *frame, skin_vec3_t *wo)
{
    int from_outside = skin_vec3_dot(dir, hit->ng) < 0.0f;
    *frame = skin_frame_from_normal(hit->ns);
    *wo = skin_frame_to_local(frame, skin_vec3_neg(dir));
    if ((wo->z > 0.0f) != from_outside) {
        *frame = skin_frame_from_normal(hit->ng);
        *wo = skin_frame_to_local(frame, skin_vec3_neg(dir));
    }
}

/* ---------------------------------------------------------------- volume NEE: densities */

/* Volume NEE's density (per sr at the volume vertex) of leaving along `d` towards the
 * surface, given the light direction `to_light` and the exit frame's normal: the rough
 * interface's pdf of sampling wi = -d from wo = to_light, 0 where the light lies below the
 * frame's horizon or -d is not a transmission. */
static float vnee_exit_pdf(const skin_interface_t *bsdf, skin_vec3_t normal, skin_vec3_t to_light, skin_vec3_t d)
{
    skin_frame_t frame = skin_frame_from_normal(normal);
    skin_vec3_t wo = skin_frame_to_local(&frame, to_light), wi = skin_frame_to_local(&frame, skin_vec3_neg(d));
    if (!(wo.z > 0.0f) || !(wi.z < 0.0f))
        return 0.0f;
    return skin_interface_pdf(bsdf, wo, wi);
}

/* Light sample `ls`, drawn at another point, as seen from p: the direction to it, its Li
 * there and the shadow ray's length. A point light's position stays where it is; every
 * other light is a direction, unchanged. 0 when p lies on a point light. */
static int light_seen_from(const skin_kernel_data_t *kd, const skin_light_sample_t *ls, skin_vec3_t p,
                           skin_vec3_t *to_light, skin_rgb_t *Li, float *distance)
{
    const skin_light_t *light = &kd->lights->lights[ls->light_index];
    *to_light = ls->wi;
    *Li = ls->Li;
    *distance = ls->distance;
    if (light->kind != SKIN_LIGHT_KIND_POINT)
        return 1;
    skin_vec3_t to = skin_vec3_sub(light->position, p);
    float dist2 = skin_vec3_dot(to, to);
    if (!(dist2 > 0.0f))
        return 0;
    *distance = sqrtf(dist2);
    *to_light = skin_vec3_scale(to, 1.0f / *distance);
    *Li = skin_rgb_scale(light->color, 1.0f / dist2);
    return 1;
}

/* C's density relative to A's in the direction at the volume vertex (p_exit / p_phase) for
 * the path's recorded vertex, light sample `ls` and light direction `to_light` there. */
static float vnee_ratio(const path_state_t *path, const skin_interface_t *bsdf, skin_vec3_t to_light)
{
    return path->vnee_probability * vnee_exit_pdf(bsdf, path->skin_normal, to_light, path->vnee_dir) /
           path->vnee_scatter_pdf;
}

/* Next-event estimation at a dielectric interface vertex: wo (local) is the way back.
 * `vnee`: the path reached this exit from a volume vertex that did volume NEE (A's weight
 * then counts C). */
static void interface_nee(const skin_kernel_data_t *kd, const path_state_t *path, const surface_hit_t *hit,
                          const skin_frame_t *frame, const skin_interface_t *bsdf, skin_vec3_t wo, int vnee,
                          skin_rng_t *rng, skin_render_stats_t *stats, skin_film_sample_t *out)
{
    float u1 = skin_rng_uniform(rng), u2 = skin_rng_uniform(rng), u3 = skin_rng_uniform(rng);
    skin_light_sample_t ls;
    if (!skin_light_sample(kd->lights, hit->p, u1, u2, u3, &ls))
        return;
    /* Lights are outside every object: only directions into air can see them. */
    if (skin_vec3_dot(ls.wi, hit->ng) <= 0.0f)
        return;
    skin_vec3_t wi = skin_frame_to_local(frame, ls.wi);
    if (wi.z <= 0.0f)
        return;
    float bsdf_pdf;
    float f = skin_interface_eval_pdf(bsdf, wo, wi, &bsdf_pdf);
    if (!(f > 0.0f))
        return;
    if (!unoccluded(kd, spawn(kd, hit->p, hit->ng, ls.wi), ls.wi, ls.distance, stats))
        return;
    float weight = ls.is_delta ? 1.0f : power_heuristic(ls.pdf, bsdf_pdf);
    skin_vec3_t to_light_at_x;
    skin_rgb_t Li_at_x;
    float distance_at_x;
    if (vnee && light_seen_from(kd, &ls, path->vnee_origin, &to_light_at_x, &Li_at_x, &distance_at_x)) {
        float r = vnee_ratio(path, bsdf, to_light_at_x);
        float l = ls.is_delta ? 1.0f : ls.pdf, b = ls.is_delta ? 0.0f : bsdf_pdf;
        weight = power_heuristic3(l, b, l * r);
    }
    float scale = f * wi.z * weight / ls.pdf;
    /* Light reflected off skin the path has not entered yet is the specular AOV's, whether
     * the light or the BSDF sampled it. */
    int reflects_off_skin = wo.z > 0.0f && kd->geoms[hit->geom].kind == SKIN_GEOM_SKIN_OUTER;
    add_light(path, reflects_off_skin, skin_rgb_mul(path->throughput, skin_rgb_scale(ls.Li, scale)), out);
}

/* A dielectric interface (the skin's surface or a glass object). 0 ends the path. */
static int shade_interface(const skin_kernel_data_t *kd, path_state_t *path, const surface_hit_t *hit,
                           const skin_kernel_geom_t *geom, skin_rng_t *rng, skin_render_stats_t *stats,
                           skin_film_sample_t *out)
{
    const skin_kernel_object_t *obj = &kd->objects[geom->object];
    int from_outside = skin_vec3_dot(path->dir, hit->ng) < 0.0f;
    skin_frame_t frame;
    skin_vec3_t wo;
    interface_frame(hit, path->dir, &frame, &wo);
    /* The exit after a volume NEE vertex: A and B of its MIS (the record is dropped below
     * unless the path leaves the skin here, for B's escape). */
    int vnee = path->vnee_scatter_pdf > 0.0f && !from_outside && geom->kind == SKIN_GEOM_SKIN_OUTER &&
               geom->object == path->object;
    if (!skin_interface_is_specular(&obj->interface))
        interface_nee(kd, path, hit, &frame, &obj->interface, wo, vnee, rng, stats, out);

    float u1 = skin_rng_uniform(rng), u2 = skin_rng_uniform(rng), u3 = skin_rng_uniform(rng);
    skin_interface_sample_t s = skin_interface_sample(&obj->interface, wo, u1, u2, u3);
    skin_vec3_t wi = skin_frame_to_world(&frame, s.wi);
    int reflected = (s.flags & SKIN_INTERFACE_REFLECTION) != 0;
    if (s.flags && (skin_vec3_dot(wi, hit->ng) > 0.0f) != (reflected ? from_outside : !from_outside)) {
        /* The shading frame sent the sample through the wrong side of the actual surface:
         * sample again (same numbers) about the geometric normal, which never does, so a
         * smooth interface keeps every bit of energy. */
        frame = skin_frame_from_normal(hit->ng);
        wo = skin_frame_to_local(&frame, skin_vec3_neg(path->dir));
        s = skin_interface_sample(&obj->interface, wo, u1, u2, u3);
        wi = skin_frame_to_world(&frame, s.wi);
        reflected = (s.flags & SKIN_INTERFACE_REFLECTION) != 0;
    }
    if (!s.flags || !(s.weight > 0.0f))
        return 0;
    path->throughput = skin_rgb_scale(path->throughput, s.weight);
    path->mis_pdf = (s.flags & SKIN_INTERFACE_SPECULAR) ? 0.0f : s.pdf;
    if (!(vnee && !reflected && !(s.flags & SKIN_INTERFACE_SPECULAR)))
        path->vnee_scatter_pdf = 0.0f;
    if (geom->kind == SKIN_GEOM_SKIN_OUTER) {
        if (!path->entered_skin && from_outside && reflected)
            path->specular_path = 1;
        if (!reflected) {
            path->object = from_outside ? geom->object : -1;
            path->layer = SKIN_LAYER_EPIDERMIS;
            path->entered_skin |= from_outside;
        }
        if (from_outside != reflected) { /* now inside, next to this point */
            path->skin_normal = frame.n;
            path->skin_point = hit->p;
        }
    }
    path->origin = spawn(kd, hit->p, hit->ng, wi);
    path->dir = wi;
    return survive(kd, path, rng);
}

/* A Lambertian surface, seen from either side. 0 ends the path. */
static int shade_diffuse(const skin_kernel_data_t *kd, path_state_t *path, const surface_hit_t *hit,
                         const skin_kernel_geom_t *geom, skin_rng_t *rng, skin_render_stats_t *stats,
                         skin_film_sample_t *out)
{
    const skin_kernel_object_t *obj = &kd->objects[geom->object];
    float side = skin_vec3_dot(path->dir, hit->ng) < 0.0f ? 1.0f : -1.0f;
    skin_vec3_t ng = skin_vec3_scale(hit->ng, side), ns = skin_vec3_scale(hit->ns, side);
    skin_frame_t frame = skin_frame_from_normal(ns);

    float u1 = skin_rng_uniform(rng), u2 = skin_rng_uniform(rng), u3 = skin_rng_uniform(rng);
    skin_light_sample_t ls;
    if (skin_light_sample(kd->lights, hit->p, u1, u2, u3, &ls)) {
        float cos_i = skin_vec3_dot(ls.wi, ns);
        if (cos_i > 0.0f && skin_vec3_dot(ls.wi, ng) > 0.0f &&
            unoccluded(kd, spawn(kd, hit->p, ng, ls.wi), ls.wi, ls.distance, stats)) {
            float bsdf_pdf = cos_i * SKIN_INV_PI;
            float weight = ls.is_delta ? 1.0f : power_heuristic(ls.pdf, bsdf_pdf);
            skin_rgb_t f = skin_rgb_scale(obj->albedo, SKIN_INV_PI * cos_i * weight / ls.pdf);
            add_light(path, 0, skin_rgb_mul(path->throughput, skin_rgb_mul(f, ls.Li)), out);
        }
    }
    /* Cosine-weighted hemisphere: weight = albedo. */
    float r = sqrtf(skin_rng_uniform(rng)), phi = 2.0f * SKIN_PI * skin_rng_uniform(rng);
    skin_vec3_t local = skin_vec3(r * cosf(phi), r * sinf(phi), sqrtf(fmaxf(0.0f, 1.0f - r * r)));
    skin_vec3_t wi = skin_frame_to_world(&frame, local);
    if (skin_vec3_dot(wi, ng) <= 0.0f)
        return 0;
    path->throughput = skin_rgb_mul(path->throughput, obj->albedo);
    path->mis_pdf = local.z * SKIN_INV_PI;
    path->origin = spawn(kd, hit->p, ng, wi);
    path->dir = wi;
    return survive(kd, path, rng);
}

static int shade_surface(const skin_kernel_data_t *kd, path_state_t *path, const surface_hit_t *hit,
                         skin_rng_t *rng, skin_render_stats_t *stats, skin_film_sample_t *out)
{
    const skin_kernel_geom_t *geom = &kd->geoms[hit->geom];
    stats->surface_events++;
    if (geom->kind != SKIN_GEOM_SKIN_OUTER)
        path->vnee_scatter_pdf = 0.0f; /* only the skin's own exit continues a volume NEE record */
    switch (geom->kind) {
    case SKIN_GEOM_SKIN_OUTER:
    case SKIN_GEOM_DIELECTRIC:
        return shade_interface(kd, path, hit, geom, rng, stats, out);
    case SKIN_GEOM_DIFFUSE:
        return shade_diffuse(kd, path, hit, geom, rng, stats, out);
    case SKIN_GEOM_SKIN_INNER:
    default:
        /* An inner surface seen from air (a fold of the offset mesh): pass through. */
        path->origin = spawn(kd, hit->p, hit->ng, path->dir);
        return 1;
    }
}

/* ---------------------------------------------------------------- media */

/*
 * The hero estimator's free flights (spectral MIS, the balance heuristic over channels;
 * Wilkie et al. 2014 for homogeneous media, Miller et al. 2019's null-scattering path
 * integral for heterogeneous ones). The path is sampled with the hero channel's
 * probabilities, and every channel k is weighted by its own path density p_k, kept as the
 * ratio p_k / mean_j p_j. The throughput is f_c / mean_k p_k relative to the path so far,
 * so renormalising the ratios to mean 1 after every factor keeps the throughput equal to
 * the MIS-weighted estimate at all times (no division later). Absorption is folded into
 * the weight (a real collision always scatters).
 */

/* Multiply f_c into the throughput and p_k into the ratios, then renormalise; 0: the path
 * carries nothing (every channel's density vanished). */
static int hero_reweight(path_state_t *path, const float f[3], const float p[3])
{
    float q[3], mean = 0.0f;
    for (int k = 0; k < 3; ++k) {
        q[k] = path->pdf_ratio.v[k] * p[k];
        mean += q[k];
    }
    mean *= 1.0f / 3.0f;
    if (!(mean > 0.0f))
        return 0;
    for (int k = 0; k < 3; ++k) {
        path->pdf_ratio.v[k] = q[k] / mean;
        path->throughput.v[k] *= f[k] / mean;
    }
    return 1;
}

/*
 * Homogeneous layer: the flight is sampled with the hero channel's own delta tracking
 * (exact, no null collisions). Per flight of length d ending in a collision,
 * f_c = sigma_s,c e^(-sigma_t,c d) and p_k = sigma_t,k e^(-sigma_t,k d); at a boundary
 * f = p = e^(-sigma_t d). The layer's coefficients are those at the flight's origin.
 */
static void hero_flight_homogeneous(const skin_medium_t *medium, const skin_tracking_ray_t *ray, path_state_t *path,
                                    skin_rng_t *rng, skin_render_stats_t *stats, skin_tracking_event_t *ev)
{
    skin_tracking_delta(medium, ray, path->channel, rng, &stats->tracking, ev);
    skin_medium_coefficients_t coef;
    if (ev->type == SKIN_TRACKING_COLLISION) {
        coef = ev->coef;
    } else {
        skin_medium_sample_point(medium, ray->origin, SKIN_MEDIUM_REGION_UNKNOWN, &coef);
        stats->tracking.lookups++;
    }
    float d = ev->type == SKIN_TRACKING_COLLISION ? ev->t : ray->t_max;
    int collided = ev->type == SKIN_TRACKING_COLLISION;
    float f[3], p[3];
    for (int k = 0; k < 3; ++k) {
        float sigma_t = coef.sigma_a.v[k] + coef.sigma_s.v[k];
        float transmittance = expf(-sigma_t * d);
        f[k] = collided ? coef.sigma_s.v[k] * transmittance : transmittance;
        p[k] = collided ? sigma_t * transmittance : transmittance;
    }
    if (!hero_reweight(path, f, p))
        ev->type = SKIN_TRACKING_ABSORB;
    else if (collided)
        ev->type = SKIN_TRACKING_SCATTER;
}

/*
 * Heterogeneous medium (voxel, uv): delta tracking against the majorant shared by all
 * channels, mu = max_c sigma_maj,c per segment. At a tentative collision the hero channel
 * h decides: real with probability sigma_t,h / mu, null otherwise. In the null-scattering
 * path integral the majorant transmittance mu e^(-mu s) is the same factor in f and in
 * every p_k (one majorant for all channels), so it cancels; what remains per tentative
 * collision is
 *   real:  f_c = sigma_s,c,        p_k = sigma_t,k
 *   null:  f_c = mu - sigma_t,c,   p_k = mu - sigma_t,k
 * and nothing at the boundary. Spectral tracking's weights, by contrast, are ratios to a
 * mean over the channels' current throughputs and drift apart over the hundreds of real
 * collisions of a path in skin (the coloured speckle of low-spp skin renders); here every
 * factor is bounded by the channels' spread at one point.
 */
static void hero_flight_null(const skin_medium_t *medium, const skin_tracking_ray_t *ray, path_state_t *path,
                             skin_rng_t *rng, skin_render_stats_t *stats, skin_tracking_event_t *ev)
{
    skin_tracking_walker_t w;
    skin_tracking_point_t pt;
    int h = path->channel;
    skin_tracking_walker_init(&w, medium, ray, SKIN_TRACKING_RATE_MAX, 0);
    while (skin_tracking_walker_next(&w, rng, &stats->tracking, &pt)) {
        float sigma_t[3];
        for (int k = 0; k < 3; ++k)
            sigma_t[k] = pt.coef.sigma_a.v[k] + pt.coef.sigma_s.v[k];
        float f[3], p[3];
        if (skin_rng_uniform(rng) * pt.mu < sigma_t[h]) {
            stats->tracking.real_collisions++;
            for (int k = 0; k < 3; ++k) {
                f[k] = pt.coef.sigma_s.v[k];
                p[k] = sigma_t[k];
            }
            ev->type = hero_reweight(path, f, p) ? SKIN_TRACKING_SCATTER : SKIN_TRACKING_ABSORB;
            ev->t = pt.t;
            ev->p = pt.p;
            ev->coef = pt.coef;
            ev->throughput = path->throughput;
            return;
        }
        stats->tracking.null_collisions++;
        for (int k = 0; k < 3; ++k) {
            float sigma_n = pt.mu - sigma_t[k];
            f[k] = sigma_n;
            p[k] = sigma_n > 0.0f ? sigma_n : 0.0f; /* a float-rounding overshoot is no density */
        }
        if (!hero_reweight(path, f, p)) {
            ev->type = SKIN_TRACKING_ABSORB;
            return;
        }
    }
    ev->type = w.truncated ? SKIN_TRACKING_ABSORB : SKIN_TRACKING_ESCAPE;
    ev->t = ray->t_max;
    ev->throughput = path->throughput;
}

static void hero_flight(const skin_medium_t *medium, const skin_tracking_ray_t *ray, path_state_t *path,
                        skin_rng_t *rng, skin_render_stats_t *stats, skin_tracking_event_t *ev)
{
    if (medium->type == SKIN_MEDIUM_HOMOGENEOUS)
        hero_flight_homogeneous(medium, ray, path, rng, stats, ev);
    else
        hero_flight_null(medium, ray, path, rng, stats, ev);
}

/* ---------------------------------------------------------------- guided scattering */

/* The share of Dwivedi-guided directions at a scattering in `medium` (guide.h); 0 where
 * guiding is off: another estimator (the guided flight is the chromatic one's), a
 * heterogeneous medium, a layer with no diffusion length. */
static float guide_fraction(const skin_kernel_data_t *kd, const skin_medium_t *medium, const skin_phase_t *phase)
{
    if (kd->settings.guide != SKIN_GUIDE_DWIVEDI || kd->settings.estimator != SKIN_ESTIMATOR_CHROMATIC ||
        medium->type != SKIN_MEDIUM_HOMOGENEOUS || !(medium->data.homogeneous.guide.nu > 0.0f))
        return 0.0f;
    return skin_guide_fraction(phase->g);
}

/* The density (per sr) of scattering from d_in into d where a share f of the directions is
 * guided: (1 - f) p_phase + f p_guide, the guide about the outward normal the path last
 * met. Volume NEE's MIS weighs its exits against this. */
static float scatter_pdf(const path_state_t *path, const skin_medium_t *medium, const skin_phase_t *phase, float f,
                         skin_vec3_t d_in, skin_vec3_t d)
{
    float p = skin_phase_pdf(phase, d_in, d);
    if (f > 0.0f)
        p = (1.0f - f) * p + f * skin_guide_pdf(&medium->data.homogeneous.guide, skin_vec3_dot(d, path->skin_normal));
    return p;
}

/*
 * The direction after a scattering at the end of path->dir, and its density (*pdf, per
 * sr; scatter_pdf). With guiding on, a share f of the scatterings draws the cosine to
 * path->skin_normal from the guide and the azimuth uniformly, the rest samples the phase
 * function; the next flight then draws its distance from the same strategy and weighs
 * the pair by the mixture density over {classic, guided} x channels (chromatic_flight),
 * which is where the phase function's value cancels. Unguided, the phase sampling's
 * weight is 1 and nothing is left for the flight to do.
 */
static skin_vec3_t scatter_direction(const skin_kernel_data_t *kd, path_state_t *path, const skin_medium_t *medium,
                                     const skin_phase_t *phase, skin_rng_t *rng, float *pdf)
{
    float f = guide_fraction(kd, medium, phase);
    int guided = f > 0.0f && skin_rng_uniform(rng) < f;
    float u1 = skin_rng_uniform(rng), u2 = skin_rng_uniform(rng);
    const skin_guide_t *guide = &medium->data.homogeneous.guide;
    skin_vec3_t d;
    if (guided) {
        float mu = skin_guide_sample_cos(guide, u1), sin_theta = sqrtf(fmaxf(0.0f, 1.0f - mu * mu));
        float phi = 2.0f * SKIN_PI * u2;
        skin_frame_t frame = skin_frame_from_normal(path->skin_normal);
        d = skin_frame_to_world(&frame, skin_vec3(sin_theta * cosf(phi), sin_theta * sinf(phi), mu));
    } else {
        d = skin_phase_sample(phase, path->dir, u1, u2).d_out;
    }
    float phase_pdf = skin_phase_pdf(phase, path->dir, d);
    path->guide_fraction = f;
    path->guided = guided;
    *pdf = phase_pdf;
    if (f > 0.0f) {
        float mu = skin_vec3_dot(d, path->skin_normal), guide_pdf = skin_guide_pdf(guide, mu);
        path->guide_ratio = guide_pdf / phase_pdf;
        path->guide_stretch = skin_guide_stretch(guide, mu);
        *pdf = (1.0f - f) * phase_pdf + f * guide_pdf;
    }
    return d;
}

/* ---------------------------------------------------------------- volume NEE */

/* From x inside the path's skin object along d to the object's outer surface: the hit
 * there (*exit) and the transmittance of the media on the way (*transmittance, residual
 * ratio tracking; exact in homogeneous layers), crossing the index-matched layer boundary
 * as often as it lies across. 0 when the ray meets anything else first (another object,
 * nothing: a leak) or the transmittance vanishes. */
static int trace_to_exit(const skin_kernel_data_t *kd, const path_state_t *path, skin_vec3_t x, skin_vec3_t d,
                         skin_rng_t *rng, skin_render_stats_t *stats, surface_hit_t *exit, skin_rgb_t *transmittance)
{
    const skin_kernel_object_t *obj = &kd->objects[path->object];
    int layer = path->layer;
    skin_vec3_t origin = x;
    *transmittance = skin_rgb_splat(1.0f);
    for (int crossing = 0; crossing < 16; ++crossing) {
        surface_hit_t hit;
        if (!cast(kd, origin, d, INFINITY, stats, &hit))
            return 0;
        const skin_medium_t *medium = obj->voxel ? &obj->volume : &obj->layer[layer];
        skin_tracking_ray_t ray = {origin, d, 0.0f, hit.t};
        skin_rgb_t t = skin_tracking_transmittance(medium, &ray, SKIN_TRACKING_RESIDUAL_RATIO,
                                                   SKIN_TRACKING_MAJORANT_MAX, rng, &stats->tracking);
        *transmittance = skin_rgb_mul(*transmittance, t);
        const skin_kernel_geom_t *geom = &kd->geoms[hit.geom];
        if (!(skin_rgb_max(*transmittance) > 0.0f) || geom->object != path->object)
            return 0;
        int outward = skin_vec3_dot(d, hit.ng) > 0.0f;
        if (geom->kind == SKIN_GEOM_SKIN_OUTER) {
            *exit = hit;
            return outward;
        }
        if (geom->kind != SKIN_GEOM_SKIN_INNER)
            return 0;
        layer = outward ? SKIN_LAYER_EPIDERMIS : SKIN_LAYER_DERMIS;
        origin = spawn(kd, hit.p, hit.ng, d);
    }
    return 0;
}

/* The probability q of trying C at volume vertex x: e^(-sigma depth), the transmittance
 * of the least attenuated channel the path still carries over x's depth below the surface
 * point it last met, along that point's normal (a flat-surface estimate, which only steers
 * effort: measured on the bench's sphere, trying C everywhere costs 1.5x the time for 5 %
 * less variance). A and B take over wherever C is not tried, and the weights count q. */
static float vnee_probability(const path_state_t *path, const skin_medium_t *medium, skin_vec3_t x)
{
    float depth = skin_vec3_dot(skin_vec3_sub(path->skin_point, x), path->skin_normal);
    float sigma = INFINITY;
    for (int k = 0; k < 3; ++k)
        if (path->throughput.v[k] != 0.0f)
            sigma = fminf(sigma, medium->sigma_min_global.v[k]);
    if (!(depth > 0.0f) || !(sigma < INFINITY))
        return 1.0f;
    return fmaxf(SKIN_VNEE_MIN_PROBABILITY, fminf(1.0f, expf(-sigma * depth)));
}

/*
 * Strategy C at volume vertex x (see the top of the file): a light sample at x, an exit
 * direction sampled by the interface from the light's side in the frame of
 * path->skin_normal, the transmittance to the exit point y and the interface there.
 * d_in is the travel direction into x, `phase` the phase function there.
 */
static void volume_nee(const skin_kernel_data_t *kd, const path_state_t *path, const skin_medium_t *medium,
                       skin_vec3_t x, skin_vec3_t d_in, const skin_phase_t *phase, float probability, skin_rng_t *rng,
                       skin_render_stats_t *stats, skin_film_sample_t *out)
{
    const skin_interface_t *bsdf = &kd->objects[path->object].interface;
    float u1 = skin_rng_uniform(rng), u2 = skin_rng_uniform(rng), u3 = skin_rng_uniform(rng);
    float v1 = skin_rng_uniform(rng), v2 = skin_rng_uniform(rng), v3 = skin_rng_uniform(rng);
    skin_light_sample_t ls;
    if (!skin_light_sample(kd->lights, x, u1, u2, u3, &ls))
        return;
    skin_frame_t frame = skin_frame_from_normal(path->skin_normal);
    skin_vec3_t wo = skin_frame_to_local(&frame, ls.wi);
    if (!(wo.z > 0.0f))
        return;
    skin_interface_sample_t s = skin_interface_sample(bsdf, wo, v1, v2, v3);
    if (!(s.flags & SKIN_INTERFACE_TRANSMISSION) || !(s.wi.z < 0.0f) || !(s.pdf > 0.0f))
        return;
    skin_vec3_t d = skin_vec3_neg(skin_frame_to_world(&frame, s.wi));
    float phase_value = skin_phase_eval(phase, d_in, d);

    surface_hit_t y;
    skin_rgb_t transmittance;
    if (!trace_to_exit(kd, path, x, d, rng, stats, &y, &transmittance))
        return;
    skin_frame_t frame_y;
    skin_vec3_t wo_y;
    interface_frame(&y, d, &frame_y, &wo_y);
    skin_vec3_t to_light;
    skin_rgb_t Li;
    float distance;
    if (!light_seen_from(kd, &ls, y.p, &to_light, &Li, &distance) || skin_vec3_dot(to_light, y.ng) <= 0.0f)
        return;
    skin_vec3_t wi_y = skin_frame_to_local(&frame_y, to_light);
    if (wi_y.z <= 0.0f)
        return;
    float bsdf_pdf;
    float f = skin_interface_eval_pdf(bsdf, wo_y, wi_y, &bsdf_pdf);
    if (!(f > 0.0f) || !unoccluded(kd, spawn(kd, y.p, y.ng, to_light), to_light, distance, stats))
        return;
    float phase_pdf = scatter_pdf(path, medium, phase, guide_fraction(kd, medium, phase), d_in, d);
    float l = ls.is_delta ? 1.0f : ls.pdf, b = ls.is_delta ? 0.0f : bsdf_pdf;
    float c = l * probability * s.pdf / phase_pdf; /* C relative to A's p_phase */
    float weight = phase_pdf > 0.0f ? power_heuristic3(c, l, b) : 1.0f;
    float scale = phase_value * f * wi_y.z * weight / (ls.pdf * probability * s.pdf);
    skin_rgb_t contribution = skin_rgb_mul(skin_rgb_mul(path->throughput, transmittance), skin_rgb_scale(Li, scale));
    add_light(path, 0, contribution, out);
}

/* A channel drawn with probability weight[c] / total (total > 0), never one of weight 0. */
static int pick_channel(const float weight[3], float total, skin_rng_t *rng)
{
    float u = skin_rng_uniform(rng) * total;
    int c = u < weight[0] ? 0 : (u < weight[0] + weight[1] ? 1 : 2);
    if (!(weight[c] > 0.0f))
        c = weight[2] > 0.0f ? 2 : (weight[1] > 0.0f ? 1 : 0);
    return c;
}

/*
 * The chromatic estimator's flight in a homogeneous layer (Cycles' random walk; Chiang et
 * al. 2016): a channel c is picked with probability P_c proportional to throughput_c ×
 * albedo_c, the distance t is drawn from Exp(sigma_t,c), and every channel is weighted by
 * the mixture density over the choice,
 *   collision at t:      w_k *= sigma_s,k e^(-sigma_t,k t) / sum_c P_c sigma_t,c e^(-sigma_t,c t)
 *   boundary at d < t:   w_k *= e^(-sigma_t,k d) / sum_c P_c e^(-sigma_t,c d)
 * (one-sample MIS over the channels, balance heuristic). Because P_c follows the
 * throughput, a collision never raises a channel above sum_c w_c albedo_c: the weights stay
 * bounded over the hundreds of collisions of a path in skin. The distance is drawn before
 * the scene is cast, and the cast only reaches that far: deep inside a layer a short ray
 * finds nothing, and costs little. Absorption is folded into the weights.
 */
static int chromatic_flight(const skin_kernel_data_t *kd, const skin_medium_t *medium, path_state_t *path,
                            skin_rng_t *rng, skin_render_stats_t *stats, surface_hit_t *hit,
                            skin_tracking_event_t *ev)
{
    const skin_medium_homogeneous_t *h = &medium->data.homogeneous;
    float sigma_t[3], weight[3], total = 0.0f;
    for (int k = 0; k < 3; ++k) {
        sigma_t[k] = h->sigma_a.v[k] + h->sigma_s.v[k];
        weight[k] = sigma_t[k] > 0.0f ? fabsf(path->throughput.v[k]) * h->sigma_s.v[k] / sigma_t[k] : 0.0f;
        total += weight[k];
    }
    if (!(total > 0.0f)) { /* nothing scatters: the flight can only be absorbed or cross */
        for (int k = 0; k < 3; ++k)
            weight[k] = fabsf(path->throughput.v[k]);
        total = weight[0] + weight[1] + weight[2];
        if (!(total > 0.0f))
            return 0;
    }
    int c = pick_channel(weight, total, rng);
    /* Guided flights (scatter_direction) draw from sigma_t stretched along their direction,
     * and the mixture is over {classic, guided} x channels. */
    float f = path->guide_fraction, r = path->guide_ratio, stretch = path->guide_stretch;
    path->guide_fraction = 0.0f;
    float sigma_sample = sigma_t[c] * (f > 0.0f && path->guided ? stretch : 1.0f);
    float t = sigma_sample > 0.0f ? -logf(1.0f - skin_rng_uniform(rng)) / sigma_sample : INFINITY;
    int has_hit = cast(kd, path->origin, path->dir, t, stats, hit);
    float d = has_hit ? hit->t : t, mixture = 0.0f, transmittance[3];
    if (!has_hit && !(d < INFINITY))
        return -1; /* no boundary in a medium that does not scatter: a leak */
    for (int k = 0; k < 3; ++k) {
        transmittance[k] = expf(-sigma_t[k] * d);
        float p = has_hit ? transmittance[k] : sigma_t[k] * transmittance[k];
        if (f > 0.0f) {
            float sigma_g = sigma_t[k] * stretch, transmittance_g = expf(-sigma_g * d);
            p = (1.0f - f) * p + f * r * (has_hit ? transmittance_g : sigma_g * transmittance_g);
        }
        mixture += weight[k] / total * p;
    }
    stats->tracking.lookups++;
    if (!(mixture > 0.0f))
        return 0;
    for (int k = 0; k < 3; ++k)
        path->throughput.v[k] *= (has_hit ? transmittance[k] : h->sigma_s.v[k] * transmittance[k]) / mixture;
    ev->type = has_hit ? SKIN_TRACKING_ESCAPE : SKIN_TRACKING_SCATTER;
    ev->t = d;
    ev->p = skin_vec3_madd(path->origin, path->dir, d);
    ev->coef.sigma_a = h->sigma_a;
    ev->coef.sigma_s = h->sigma_s;
    ev->coef.g = h->g;
    ev->coef.region = 0;
    ev->throughput = path->throughput;
    if (!has_hit)
        stats->tracking.real_collisions++;
    return has_hit ? 2 : 1;
}

/*
 * The chromatic estimator's flight in a heterogeneous medium (voxel, uv): the channel c
 * is picked as in a homogeneous layer (throughput x the albedo of the path's last real
 * collision), and delta tracking runs against c's own majorant mu_c, each tentative
 * collision real with probability sigma_t,c / mu_c. Every channel k is its own
 * null-scattering integral with its own majorant mu_k (Miller et al. 2019), and the
 * one-sample MIS over the channel choice is over the whole flight: channel j's density
 * of the flight's tentative collisions and their kinds is
 *   Q_j = e^(-integral of mu_j) x prod over nulls (mu_j - sigma_t,j) x (sigma_t,j at a real one),
 * and channel k's contribution is Q_k with sigma_s,k in place of sigma_t,k, so
 *   w_k *= Q_k albedo_k / sum_j P_j Q_j    (a collision; Q_k alone at the boundary).
 * Per-channel majorants matter in skin: the blue epidermis's sigma_t is three times the
 * red dermis's, and with one majorant for all channels a red walk was mostly nulls.
 * The products are rescaled to their maximum at every step (ratios are all that count).
 */
static int chromatic_flight_null(const skin_medium_t *medium, const skin_tracking_ray_t *ray, path_state_t *path,
                                 skin_rng_t *rng, skin_render_stats_t *stats, skin_tracking_event_t *ev)
{
    float weight[3], total = 0.0f, q[3] = {1.0f, 1.0f, 1.0f}, albedo[3] = {1.0f, 1.0f, 1.0f};
    for (int k = 0; k < 3; ++k) {
        weight[k] = fabsf(path->throughput.v[k]) * path->albedo_hint.v[k];
        total += weight[k];
    }
    if (!(total > 0.0f))
        return 0;
    int c = pick_channel(weight, total, rng);
    skin_tracking_walker_t w;
    skin_tracking_point_t pt;
    skin_tracking_walker_init(&w, medium, ray, SKIN_TRACKING_RATE_CHANNEL, c);
    ev->type = SKIN_TRACKING_ESCAPE;
    ev->t = ray->t_max;
    skin_rgb_t tau;
    for (;;) {
        if (!skin_tracking_walker_next(&w, rng, &stats->tracking, &pt)) {
            if (w.truncated)
                return 0;
            tau = w.tau_majorant;
            break;
        }
        float sigma_t[3], peak = 0.0f;
        for (int k = 0; k < 3; ++k)
            sigma_t[k] = pt.coef.sigma_a.v[k] + pt.coef.sigma_s.v[k];
        int real = skin_rng_uniform(rng) * pt.mu < sigma_t[c];
        for (int k = 0; k < 3; ++k) {
            /* a float-rounding overshoot of the majorant is no density */
            q[k] *= real ? sigma_t[k] : fmaxf(0.0f, pt.segment.sigma_maj.v[k] - sigma_t[k]);
            peak = fmaxf(peak, q[k]);
        }
        if (!(peak > 0.0f))
            return 0;
        for (int k = 0; k < 3; ++k)
            q[k] /= peak;
        if (real) {
            stats->tracking.real_collisions++;
            for (int k = 0; k < 3; ++k) {
                albedo[k] = sigma_t[k] > 0.0f ? pt.coef.sigma_s.v[k] / sigma_t[k] : 0.0f;
                tau.v[k] = w.tau_majorant.v[k] + pt.segment.sigma_maj.v[k] * (pt.t - pt.segment.t0);
            }
            ev->type = SKIN_TRACKING_SCATTER;
            ev->t = pt.t;
            ev->p = pt.p;
            ev->coef = pt.coef;
            break;
        }
        stats->tracking.null_collisions++;
    }
    float mixture = 0.0f;
    for (int k = 0; k < 3; ++k) {
        q[k] *= expf(tau.v[c] - tau.v[k]); /* e^(-tau_k) relative to the sampled channel's */
        mixture += weight[k] / total * q[k];
    }
    if (!(mixture > 0.0f) || !(mixture < INFINITY))
        return 0;
    int scattered = ev->type == SKIN_TRACKING_SCATTER;
    for (int k = 0; k < 3; ++k)
        path->throughput.v[k] *= q[k] * (scattered ? albedo[k] : 1.0f) / mixture;
    if (scattered)
        path->albedo_hint = skin_rgb(albedo[0], albedo[1], albedo[2]);
    ev->throughput = path->throughput;
    return 1;
}

/* One flight inside the current skin layer. 0 ends the path. */
static int medium_step(const skin_kernel_data_t *kd, path_state_t *path, skin_rng_t *rng,
                       skin_render_stats_t *stats, skin_film_sample_t *out)
{
    surface_hit_t hit;
    const skin_kernel_object_t *obj = &kd->objects[path->object];
    const skin_medium_t *medium = obj->voxel ? &obj->volume : &obj->layer[path->layer];
    skin_tracking_event_t ev;
    int has_hit;
    if (kd->settings.estimator == SKIN_ESTIMATOR_CHROMATIC && medium->type != SKIN_MEDIUM_HOMOGENEOUS) {
        has_hit = cast(kd, path->origin, path->dir, INFINITY, stats, &hit);
        skin_tracking_ray_t ray = {path->origin, path->dir, 0.0f, has_hit ? hit.t : INFINITY};
        if (!chromatic_flight_null(medium, &ray, path, rng, stats, &ev))
            return 0;
    } else if (kd->settings.estimator == SKIN_ESTIMATOR_CHROMATIC) {
        int flight = chromatic_flight(kd, medium, path, rng, stats, &hit, &ev);
        if (flight <= 0) {
            stats->leaks += flight < 0;
            return 0;
        }
        has_hit = flight == 2;
    } else {
        has_hit = cast(kd, path->origin, path->dir, INFINITY, stats, &hit);
        skin_tracking_ray_t ray = {path->origin, path->dir, 0.0f, has_hit ? hit.t : INFINITY};
        if (kd->settings.estimator == SKIN_ESTIMATOR_HERO) {
            hero_flight(medium, &ray, path, rng, stats, &ev);
        } else if (path->channel >= 0) {
            skin_tracking_per_channel(medium, &ray, path->channel, path->throughput, SKIN_TRACKING_ABSORB_WEIGHT,
                                      rng, &stats->tracking, &ev);
        } else {
            skin_tracking_options_t opt = {SKIN_TRACKING_ABSORB_WEIGHT, 1};
            skin_tracking_spectral(medium, &ray, path->throughput, &opt, rng, &stats->tracking, &ev);
        }
        if (kd->settings.estimator != SKIN_ESTIMATOR_HERO)
            path->throughput = ev.throughput;
    }

    if (ev.type == SKIN_TRACKING_SCATTER) {
        stats->volume_events++;
        skin_phase_t phase = skin_phase_make(ev.coef.g);
        float q = kd->settings.nee == SKIN_NEE_VOLUME && !skin_interface_is_specular(&obj->interface)
                      ? vnee_probability(path, medium, ev.p)
                      : 0.0f;
        int vnee = q > 0.0f;
        if (vnee && (q >= 1.0f || skin_rng_uniform(rng) < q))
            volume_nee(kd, path, medium, ev.p, path->dir, &phase, q, rng, stats, out);
        float pdf;
        skin_vec3_t d = scatter_direction(kd, path, medium, &phase, rng, &pdf);
        path->origin = ev.p;
        path->dir = d;
        path->mis_pdf = 0.0f;
        path->vnee_scatter_pdf = vnee ? pdf : 0.0f;
        path->vnee_probability = q;
        path->vnee_origin = ev.p;
        path->vnee_dir = d;
        path->vnee_object = path->object;
        return survive(kd, path, rng);
    }
    if (ev.type != SKIN_TRACKING_ESCAPE)
        return 0;
    if (!has_hit) {
        stats->leaks++;
        return 0;
    }
    const skin_kernel_geom_t *geom = &kd->geoms[hit.geom];
    if (geom->kind == SKIN_GEOM_SKIN_INNER && geom->object == path->object) {
        /* Index-matched layer boundary: only the region changes. */
        path->layer = skin_vec3_dot(path->dir, hit.ng) < 0.0f ? SKIN_LAYER_DERMIS : SKIN_LAYER_EPIDERMIS;
        path->origin = spawn(kd, hit.p, hit.ng, path->dir);
        return 1;
    }
    return shade_surface(kd, path, &hit, rng, stats, out);
}

/* ---------------------------------------------------------------- the path */

void skin_integrator_sample(const skin_kernel_data_t *kd, float fx, float fy, skin_rng_t *rng,
                            skin_render_stats_t *stats, skin_film_sample_t *out)
{
    memset(out, 0, sizeof *out);
    path_state_t path;
    memset(&path, 0, sizeof path);
    skin_camera_ray(&kd->camera, fx, fy, &path.origin, &path.dir);
    path.object = -1;
    path.channel = -1;
    path.throughput = skin_rgb_splat(1.0f);
    if (kd->settings.estimator == SKIN_ESTIMATOR_PER_CHANNEL)
        path.throughput = skin_tracking_per_channel_begin(rng, &path.channel);
    else if (kd->settings.estimator == SKIN_ESTIMATOR_HERO)
        path.channel = (int)fminf(2.0f, 3.0f * skin_rng_uniform(rng));
    path.pdf_ratio = skin_rgb_splat(1.0f);
    path.albedo_hint = skin_rgb_splat(1.0f);
    stats->paths++;

    for (uint32_t events = 0; events < PATH_MAX_EVENTS; ++events) {
        if (path.object >= 0) {
            if (!medium_step(kd, &path, rng, stats, out))
                return;
            continue;
        }
        surface_hit_t hit;
        if (!cast(kd, path.origin, path.dir, INFINITY, stats, &hit)) {
            float light_pdf = 0.0f;
            skin_rgb_t L = skin_light_eval_infinite(kd->lights, path.dir, &light_pdf);
            float weight = path.mis_pdf > 0.0f ? power_heuristic(path.mis_pdf, light_pdf) : 1.0f;
            if (path.vnee_scatter_pdf > 0.0f && path.mis_pdf > 0.0f) { /* B after a volume NEE vertex */
                float c = light_pdf * vnee_ratio(&path, &kd->objects[path.vnee_object].interface, path.dir);
                weight = power_heuristic3(path.mis_pdf, light_pdf, c);
            }
            add_light(&path, 0, skin_rgb_mul(path.throughput, skin_rgb_scale(L, weight)), out);
            return;
        }
        if (!path.first_hit_done) {
            path.first_hit_done = 1;
            out->normal = hit.ns;
            out->depth = hit.t;
        }
        if (!shade_surface(kd, &path, &hit, rng, stats, out))
            return;
    }
    stats->leaks++;
}
