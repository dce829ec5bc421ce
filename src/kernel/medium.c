/*
 * medium.c — coefficients and majorant iterators of the homogeneous, layered and
 * piecewise (test-only) media (see medium.h for the interface and units); the voxel
 * medium dispatches to voxel.c (its coefficients and its majorant-block DDA), the uv
 * medium to uv.c (its coefficients; its majorant is one segment per layer, as here).
 *
 * Plane-parallel media are walked as a list of z planes, the faces of the layers from
 * top to bottom: plane[2i] = z_top of layer i, plane[2i+1] = its z_bottom. Region r is
 * the open slab between plane[r-1] (above; +inf for r = 0) and plane[r] (below; -inf
 * past the last plane): odd regions are layers ((r-1)/2), even ones vacuum (above the
 * stack, the gaps, below a finite stack). A ray crosses the regions in index order
 * (down: r+1, up: r-1), so the iterator steps an integer index and computes each exit
 * from the original origin — the segment ends are monotone and never drift. Gaps of zero
 * thickness give empty segments, which are skipped. Global-majorant mode uses the same
 * walk over two planes (the stack's top and bottom) with the medium-wide extremes.
 *
 * Invariants: segments tile [t_min, t_max]; inside a segment
 * sigma_min <= sigma_t <= sigma_maj per channel (for PIECEWISE_TEST because the density is
 * linear in z, so its extremes over a layer are at the faces).
 */
#include "skin/medium.h"

#include <stddef.h>

/* The voxel DDA lives in the iterator's reserved room. */
_Static_assert(sizeof(skin_voxel_dda_t) <= SKIN_MAJORANT_ITER_RESERVED, "voxel DDA state too large");

/* ---------------------------------------------------------------- small helpers */

static float skin_medium_minf(float a, float b) { return a < b ? a : b; }
static float skin_medium_maxf(float a, float b) { return a > b ? a : b; }

static skin_rgb_t skin_medium_rgb_min(skin_rgb_t a, skin_rgb_t b)
{
    return skin_rgb(skin_medium_minf(a.v[0], b.v[0]), skin_medium_minf(a.v[1], b.v[1]),
                    skin_medium_minf(a.v[2], b.v[2]));
}

static skin_rgb_t skin_medium_rgb_max(skin_rgb_t a, skin_rgb_t b)
{
    return skin_rgb(skin_medium_maxf(a.v[0], b.v[0]), skin_medium_maxf(a.v[1], b.v[1]),
                    skin_medium_maxf(a.v[2], b.v[2]));
}

static int skin_medium_rgb_valid(skin_rgb_t c)
{
    for (int k = 0; k < SKIN_CHANNELS; k++) {
        if (!(c.v[k] >= 0.0f) || !isfinite(c.v[k]))
            return 0;
    }
    return 1;
}

static int skin_medium_is_stack(const skin_medium_t *m)
{
    return m->type == SKIN_MEDIUM_LAYERED || m->type == SKIN_MEDIUM_PIECEWISE_TEST;
}

/* Density of a PIECEWISE_TEST layer at height z (1 at z_top, 1 + ramp at z_bottom). */
static float skin_medium_layer_density(const skin_medium_layer_t *layer, float z)
{
    if (layer->density_ramp == 0.0f)
        return 1.0f;
    float depth = (layer->z_top - z) / (layer->z_top - layer->z_bottom);
    depth = skin_medium_minf(skin_medium_maxf(depth, 0.0f), 1.0f);
    return 1.0f + layer->density_ramp * depth;
}

/* Extremes of sigma_t over a layer: the density is linear, so they sit at the faces. */
static void skin_medium_layer_bounds(const skin_medium_layer_t *layer, skin_rgb_t *sigma_maj, skin_rgb_t *sigma_min)
{
    skin_rgb_t sigma_t = skin_rgb_add(layer->sigma_a, layer->sigma_s);
    float d_bottom = 1.0f + layer->density_ramp;
    *sigma_maj = skin_rgb_scale(sigma_t, skin_medium_maxf(1.0f, d_bottom));
    *sigma_min = skin_rgb_scale(sigma_t, skin_medium_minf(1.0f, d_bottom));
}

/* ---------------------------------------------------------------- building */

/* Every field except the union, which the caller's init fills. */
static void skin_medium_clear(skin_medium_t *m, skin_medium_type_t type)
{
    m->type = type;
    m->global_majorant = 0;
    m->committed = 0;
    m->sigma_maj_global = skin_rgb_splat(0.0f);
    m->sigma_min_global = skin_rgb_splat(0.0f);
}

void skin_medium_init_homogeneous(skin_medium_t *m, skin_rgb_t sigma_a, skin_rgb_t sigma_s, float g)
{
    skin_medium_clear(m, SKIN_MEDIUM_HOMOGENEOUS);
    m->data.homogeneous.sigma_a = sigma_a;
    m->data.homogeneous.sigma_s = sigma_s;
    m->data.homogeneous.g = g;
}

void skin_medium_init_layered(skin_medium_t *m, skin_medium_type_t type, const skin_medium_layer_t *layers,
                              int count)
{
    skin_medium_clear(m, type);
    m->data.layered.count = count;
    for (int i = 0; i < SKIN_MEDIUM_MAX_LAYERS; i++) {
        skin_medium_layer_t none = {0.0f, 0.0f, {{0.0f, 0.0f, 0.0f}}, {{0.0f, 0.0f, 0.0f}}, 0.0f, 0.0f};
        m->data.layered.layer[i] = i < count ? layers[i] : none;
    }
}

void skin_medium_init_voxel(skin_medium_t *m, const skin_voxel_volume_t *volume)
{
    skin_medium_clear(m, SKIN_MEDIUM_VOXEL);
    m->data.voxel.volume = volume;
}

void skin_medium_init_uv(skin_medium_t *m, const skin_uv_volume_t *volume, int layer)
{
    skin_medium_clear(m, SKIN_MEDIUM_UV);
    m->data.uv.volume = volume;
    m->data.uv.layer = layer;
}

static const char *skin_medium_check_layer(const skin_medium_t *m, int i)
{
    const skin_medium_layer_t *layer = &m->data.layered.layer[i];
    int last = i == m->data.layered.count - 1;
    if (!skin_medium_rgb_valid(layer->sigma_a) || !skin_medium_rgb_valid(layer->sigma_s))
        return "layer coefficients must be finite and non-negative";
    if (!(layer->g > -1.0f && layer->g < 1.0f))
        return "layer anisotropy g must lie in (-1, 1)";
    if (!isfinite(layer->z_top))
        return "layer z_top must be finite";
    if (!(layer->z_bottom < layer->z_top) || (isinf(layer->z_bottom) && !last))
        return "layer z_bottom must lie below z_top (only the last layer may be semi-infinite)";
    if (i > 0 && !(layer->z_top <= m->data.layered.layer[i - 1].z_bottom))
        return "layers must be listed top to bottom without overlapping";
    if (!isfinite(layer->density_ramp) || layer->density_ramp < -1.0f)
        return "layer density ramp must be finite and >= -1";
    if (layer->density_ramp != 0.0f && (m->type != SKIN_MEDIUM_PIECEWISE_TEST || isinf(layer->z_bottom)))
        return "a density ramp needs the piecewise test medium and a finite layer";
    return NULL;
}

const char *skin_medium_commit(skin_medium_t *m)
{
    m->committed = 0;
    switch (m->type) {
    case SKIN_MEDIUM_HOMOGENEOUS: {
        const skin_medium_homogeneous_t *h = &m->data.homogeneous;
        if (!skin_medium_rgb_valid(h->sigma_a) || !skin_medium_rgb_valid(h->sigma_s))
            return "coefficients must be finite and non-negative";
        if (!(h->g > -1.0f && h->g < 1.0f))
            return "anisotropy g must lie in (-1, 1)";
        m->sigma_maj_global = skin_rgb_add(h->sigma_a, h->sigma_s);
        m->sigma_min_global = m->sigma_maj_global;
        /* The most scattering channel's nu: guiding fitted to a more absorbing channel
         * than a path carries overshoots (Cycles makes the same choice). */
        double alpha_max = 0.0;
        for (int k = 0; k < SKIN_CHANNELS; ++k) {
            double sigma_t = (double)h->sigma_a.v[k] + (double)h->sigma_s.v[k];
            if (sigma_t > 0.0 && h->sigma_s.v[k] / sigma_t > alpha_max)
                alpha_max = h->sigma_s.v[k] / sigma_t;
        }
        m->data.homogeneous.guide = skin_guide_make(alpha_max);
        break;
    }
    case SKIN_MEDIUM_LAYERED:
    case SKIN_MEDIUM_PIECEWISE_TEST: {
        int count = m->data.layered.count;
        if (count < 1 || count > SKIN_MEDIUM_MAX_LAYERS)
            return "a layered medium holds 1 to 4 layers";
        m->sigma_maj_global = skin_rgb_splat(0.0f);
        m->sigma_min_global = skin_rgb_splat(INFINITY);
        for (int i = 0; i < count; i++) {
            const char *why = skin_medium_check_layer(m, i);
            if (why)
                return why;
            skin_rgb_t sigma_maj, sigma_min;
            skin_medium_layer_bounds(&m->data.layered.layer[i], &sigma_maj, &sigma_min);
            m->sigma_maj_global = skin_medium_rgb_max(m->sigma_maj_global, sigma_maj);
            m->sigma_min_global = skin_medium_rgb_min(m->sigma_min_global, sigma_min);
            /* A vacuum gap inside the stack's extent makes the medium-wide minimum zero. */
            if (i > 0 && m->data.layered.layer[i].z_top < m->data.layered.layer[i - 1].z_bottom)
                m->sigma_min_global = skin_rgb_splat(0.0f);
        }
        break;
    }
    case SKIN_MEDIUM_VOXEL: {
        const skin_voxel_volume_t *v = m->data.voxel.volume;
        if (!v || !v->majorants.block || !v->grid[SKIN_VOXEL_SDF].data)
            return "a voxel medium needs a built volume";
        if (!(v->g > -1.0f && v->g < 1.0f))
            return "anisotropy g must lie in (-1, 1)";
        m->sigma_maj_global = skin_medium_rgb_max(v->majorants.domain.sigma_maj, v->majorants.exterior.sigma_maj);
        m->sigma_min_global = skin_medium_rgb_min(v->majorants.domain.sigma_min, v->majorants.exterior.sigma_min);
        break;
    }
    case SKIN_MEDIUM_UV: {
        const skin_uv_volume_t *v = m->data.uv.volume;
        int layer = m->data.uv.layer;
        if (!v || !v->texture.texels || !v->boundary[0] || !v->boundary[1])
            return "a uv medium needs a built volume";
        if (layer != SKIN_UV_EPIDERMIS && layer != SKIN_UV_DERMIS)
            return "a uv medium is the epidermis or the dermis";
        if (!(v->g > -1.0f && v->g < 1.0f))
            return "anisotropy g must lie in (-1, 1)";
        if (!skin_medium_rgb_valid(v->bounds[layer].sigma_maj) || !skin_medium_rgb_valid(v->bounds[layer].sigma_min))
            return "uv layer bounds must be finite and non-negative";
        m->sigma_maj_global = v->bounds[layer].sigma_maj;
        m->sigma_min_global = v->bounds[layer].sigma_min;
        if (m->global_majorant) { /* one majorant for both layers */
            m->sigma_maj_global = skin_medium_rgb_max(v->bounds[0].sigma_maj, v->bounds[1].sigma_maj);
            m->sigma_min_global = skin_medium_rgb_min(v->bounds[0].sigma_min, v->bounds[1].sigma_min);
        }
        break;
    }
    default:
        return "unknown medium type";
    }
    m->committed = 1;
    return NULL;
}

/* ---------------------------------------------------------------- queries */

int skin_medium_region(const skin_medium_t *m, skin_vec3_t p)
{
    if (m->type == SKIN_MEDIUM_VOXEL) {
        skin_voxel_lookup_t lookup;
        skin_voxel_lookup_init(&lookup, m->data.voxel.volume);
        return skin_voxel_region(m->data.voxel.volume, &lookup, p);
    }
    if (m->type == SKIN_MEDIUM_UV)
        return m->data.uv.layer;
    if (!skin_medium_is_stack(m))
        return 0;
    for (int i = 0; i < m->data.layered.count; i++) {
        const skin_medium_layer_t *layer = &m->data.layered.layer[i];
        if (p.z <= layer->z_top && p.z > layer->z_bottom)
            return i;
    }
    return SKIN_MEDIUM_REGION_VACUUM;
}

void skin_medium_sample_point(const skin_medium_t *m, skin_vec3_t p, int region_hint,
                              skin_medium_coefficients_t *out)
{
    SKIN_ASSERT(m->committed);
    switch (m->type) {
    case SKIN_MEDIUM_HOMOGENEOUS:
        out->sigma_a = m->data.homogeneous.sigma_a;
        out->sigma_s = m->data.homogeneous.sigma_s;
        out->g = m->data.homogeneous.g;
        out->region = 0;
        return;
    case SKIN_MEDIUM_LAYERED:
    case SKIN_MEDIUM_PIECEWISE_TEST: {
        int region = region_hint >= 0 ? region_hint : skin_medium_region(m, p);
        if (region < 0 || region >= m->data.layered.count) {
            out->sigma_a = skin_rgb_splat(0.0f);
            out->sigma_s = skin_rgb_splat(0.0f);
            out->g = 0.0f;
            out->region = SKIN_MEDIUM_REGION_VACUUM;
            return;
        }
        const skin_medium_layer_t *layer = &m->data.layered.layer[region];
        float density = skin_medium_layer_density(layer, p.z);
        out->sigma_a = skin_rgb_scale(layer->sigma_a, density);
        out->sigma_s = skin_rgb_scale(layer->sigma_s, density);
        out->g = layer->g;
        out->region = region;
        return;
    }
    case SKIN_MEDIUM_VOXEL: {
        const skin_voxel_volume_t *v = m->data.voxel.volume;
        skin_voxel_lookup_t lookup; /* per call: sample_point has no place for a cache */
        skin_voxel_lookup_init(&lookup, v);
        skin_voxel_coefficients(v, &lookup, p, region_hint, &out->sigma_a, &out->sigma_s, &out->region);
        out->g = v->g;
        return;
    }
    case SKIN_MEDIUM_UV: {
        const skin_uv_volume_t *v = m->data.uv.volume;
        skin_uv_coefficients(v, m->data.uv.layer, p, &out->sigma_a, &out->sigma_s);
        out->g = v->g;
        out->region = m->data.uv.layer;
        return;
    }
    }
    SKIN_ASSERT(0 && "unknown medium type");
}

int skin_medium_lookup_casts(const skin_medium_t *m)
{
    return m->type == SKIN_MEDIUM_UV ? SKIN_UV_CASTS_PER_LOOKUP : 0;
}

/* ---------------------------------------------------------------- majorant iterators */

/* Regions are counted from the top; a point on a plane belongs to the region the ray enters. */
static int skin_medium_stack_region_of(const skin_majorant_stack_state_t *s, float z)
{
    int region = 0;
    for (int k = 0; k < s->plane_count; k++) {
        int above = s->step < 0 ? s->plane[k] > z : s->plane[k] >= z;
        region += above;
    }
    return region;
}

static void skin_medium_stack_init(skin_majorant_iter_t *it, skin_vec3_t origin, skin_vec3_t dir, float t_min)
{
    const skin_medium_t *m = it->medium;
    skin_majorant_stack_state_t *s = &it->state.stack;
    const skin_medium_layered_t *stack = &m->data.layered;
    if (m->global_majorant) {
        s->plane[0] = stack->layer[0].z_top;
        s->plane[1] = stack->layer[stack->count - 1].z_bottom;
        s->plane_count = 2;
    } else {
        for (int i = 0; i < stack->count; i++) {
            s->plane[2 * i] = stack->layer[i].z_top;
            s->plane[2 * i + 1] = stack->layer[i].z_bottom;
        }
        s->plane_count = 2 * stack->count;
    }
    s->origin_z = origin.z;
    s->dir_z = dir.z;
    s->step = dir.z < 0.0f ? 1 : (dir.z > 0.0f ? -1 : 0);
    s->region = skin_medium_stack_region_of(s, origin.z + dir.z * t_min);
}

/* Bounds and id of stack region r (odd: a layer or, in global mode, the whole stack). */
static void skin_medium_stack_bounds(const skin_majorant_iter_t *it, int r, skin_majorant_segment_t *seg)
{
    const skin_medium_t *m = it->medium;
    if ((r & 1) == 0) {
        seg->sigma_maj = skin_rgb_splat(0.0f);
        seg->sigma_min = skin_rgb_splat(0.0f);
        seg->region = SKIN_MEDIUM_REGION_VACUUM;
    } else if (m->global_majorant) {
        seg->sigma_maj = m->sigma_maj_global;
        seg->sigma_min = m->sigma_min_global;
        seg->region = SKIN_MEDIUM_REGION_UNKNOWN;
    } else {
        int layer = (r - 1) / 2;
        skin_medium_layer_bounds(&m->data.layered.layer[layer], &seg->sigma_maj, &seg->sigma_min);
        seg->region = layer;
    }
}

/* Ray parameter where the ray leaves stack region r (+inf when it never does). */
static float skin_medium_stack_exit(const skin_majorant_stack_state_t *s, int r)
{
    float plane;
    if (s->step > 0 && r < s->plane_count)
        plane = s->plane[r];
    else if (s->step < 0 && r > 0)
        plane = s->plane[r - 1];
    else
        return INFINITY;
    float t = (plane - s->origin_z) / s->dir_z;
    return t == t ? t : INFINITY; /* an infinite face crossed by a parallel-ish ray */
}

static int skin_medium_stack_next(skin_majorant_iter_t *it, skin_majorant_segment_t *seg)
{
    skin_majorant_stack_state_t *s = &it->state.stack;
    while (!it->done) {
        float t0 = it->t;
        float t1 = skin_medium_minf(skin_medium_maxf(skin_medium_stack_exit(s, s->region), t0), it->t_max);
        int r = s->region;
        it->t = t1;
        if (t1 >= it->t_max)
            it->done = 1;
        else
            s->region += s->step;
        if (t1 > t0) {
            seg->t0 = t0;
            seg->t1 = t1;
            skin_medium_stack_bounds(it, r, seg);
            return 1;
        }
    }
    return 0;
}

void skin_medium_majorants_init(skin_majorant_iter_t *it, const skin_medium_t *m, skin_vec3_t origin,
                                skin_vec3_t dir, float t_min, float t_max)
{
    SKIN_ASSERT(m->committed);
    SKIN_ASSERT(fabsf(skin_vec3_length(dir) - 1.0f) < 1e-3f);
    it->medium = m;
    it->t = t_min;
    it->t_max = t_max;
    it->done = !(t_max > t_min);
    if (skin_medium_is_stack(m))
        skin_medium_stack_init(it, origin, dir, t_min);
    else if (m->type == SKIN_MEDIUM_VOXEL)
        skin_voxel_dda_init(&it->state.voxel, m->data.voxel.volume, origin, dir, t_min, t_max, m->global_majorant);
}

/* The voxel DDA's next block as a segment; region 0/1 for a one-layer block, else _UNKNOWN. */
static int skin_medium_voxel_next(skin_majorant_iter_t *it, skin_majorant_segment_t *seg)
{
    const skin_voxel_block_t *bounds = NULL;
    if (!skin_voxel_dda_next(&it->state.voxel, it->medium->data.voxel.volume, &seg->t0, &seg->t1, &bounds)) {
        it->t = it->t_max;
        it->done = 1;
        return 0;
    }
    it->t = seg->t1;
    seg->sigma_maj = bounds->sigma_maj;
    seg->sigma_min = bounds->sigma_min;
    seg->region = bounds->region >= 0 ? bounds->region : SKIN_MEDIUM_REGION_UNKNOWN;
    return 1;
}

int skin_medium_majorants_next(skin_majorant_iter_t *it, skin_majorant_segment_t *seg)
{
    if (it->done)
        return 0;
    switch (it->medium->type) {
    case SKIN_MEDIUM_HOMOGENEOUS:
    case SKIN_MEDIUM_UV:
        seg->t0 = it->t;
        seg->t1 = it->t_max;
        seg->sigma_maj = it->medium->sigma_maj_global;
        seg->sigma_min = it->medium->sigma_min_global;
        seg->region = it->medium->type == SKIN_MEDIUM_UV ? it->medium->data.uv.layer : 0;
        it->t = it->t_max;
        it->done = 1;
        return 1;
    case SKIN_MEDIUM_LAYERED:
    case SKIN_MEDIUM_PIECEWISE_TEST:
        return skin_medium_stack_next(it, seg);
    case SKIN_MEDIUM_VOXEL:
        return skin_medium_voxel_next(it, seg);
    }
    SKIN_ASSERT(0 && "unknown medium type");
    it->done = 1;
    return 0;
}
