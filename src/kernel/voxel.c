/*
 * voxel.c — trilinear sampling of NanoVDB float grids through PNanoVDB, the two-layer
 * coefficients, and the majorant-block DDA of the voxel medium (see voxel.h).
 *
 * Sampling: p goes to the grid's continuous index space with the grid's float inverse map
 * (as pnanovdb_grid_world_to_indexf does), the eight voxels around it are read through the
 * caller's cached read accessor (consecutive corners mostly hit the cached leaf) and
 * blended trilinearly, x then y then z. Index coordinates are clamped to ±2^30 before they
 * become integers, so far-away or non-finite points read the background and never overflow.
 *
 * DDA (Amanatides-Woo over the blocks): the ray is taken to block coordinates
 * b(t) = (W2I_sdf(o) + t W2I_sdf_linear(d)) / block_size, the same t as in world space.
 * It is clipped to the domain's box; inside, the next crossing on each axis is computed
 * from the integer cell and the ray's start, the nearest one ends the segment and steps
 * that axis. The starting cell is clamped into the domain, and the blocks' 1/16-voxel
 * padding covers the rounding of points near a block face.
 *
 * Ink: the depth test reuses the sdf value the layer rule read (sampled once more only when
 * a block's region hint skipped it), and the three ink grids are read only inside the band.
 *
 * Units: positions in scene units, coefficients per scene unit.
 */
#include "skin/voxel.h"

#define PNANOVDB_C
#include <nanovdb/PNanoVDB.h>

#define SKIN_VOXEL_INDEX_LIMIT 1073741824.0f /* 2^30: clamp of index coordinates */

enum { SKIN_VOXEL_PHASE_BEFORE = 0, SKIN_VOXEL_PHASE_INSIDE, SKIN_VOXEL_PHASE_AFTER, SKIN_VOXEL_PHASE_DONE };

/* ---------------------------------------------------------------- grids */

SKIN_DEVICE pnanovdb_buf_t skin_voxel_buf(const skin_voxel_grid_t *g)
{
    return pnanovdb_make_buf((uint32_t *)g->data, 0u);
}

/* World point → continuous index coordinates: inverse matrix × (p - translation). */
SKIN_DEVICE void skin_voxel_world_to_index(const skin_voxel_grid_t *g, skin_vec3_t p, float u[3])
{
    const float *m = g->world_to_index;
    float x = p.x - m[9], y = p.y - m[10], z = p.z - m[11];
    u[0] = x * m[0] + y * m[1] + z * m[2];
    u[1] = x * m[3] + y * m[4] + z * m[5];
    u[2] = x * m[6] + y * m[7] + z * m[8];
}

SKIN_DEVICE void skin_voxel_accessor_load(const skin_voxel_grid_t *g, const skin_voxel_accessor_t *a,
                                          pnanovdb_readaccessor_t *acc)
{
    acc->key.x = a->key[0];
    acc->key.y = a->key[1];
    acc->key.z = a->key[2];
    acc->leaf.address.byte_offset = a->leaf;
    acc->lower.address.byte_offset = a->lower;
    acc->upper.address.byte_offset = a->upper;
    acc->root.address.byte_offset = g->root;
}

SKIN_DEVICE void skin_voxel_accessor_store(const pnanovdb_readaccessor_t *acc, skin_voxel_accessor_t *a)
{
    a->key[0] = acc->key.x;
    a->key[1] = acc->key.y;
    a->key[2] = acc->key.z;
    a->leaf = acc->leaf.address.byte_offset;
    a->lower = acc->lower.address.byte_offset;
    a->upper = acc->upper.address.byte_offset;
}

SKIN_DEVICE float skin_voxel_read(pnanovdb_buf_t buf, pnanovdb_readaccessor_t *acc, int32_t i, int32_t j, int32_t k)
{
    pnanovdb_coord_t ijk;
    ijk.x = i;
    ijk.y = j;
    ijk.z = k;
    return pnanovdb_read_float(buf, pnanovdb_readaccessor_get_value_address(PNANOVDB_GRID_TYPE_FLOAT, buf, acc, &ijk));
}

SKIN_DEVICE float skin_voxel_lerp(float a, float b, float w) { return a + (b - a) * w; }

/* Trilinear sample of a present grid at p. */
static float skin_voxel_trilinear(const skin_voxel_grid_t *g, skin_voxel_accessor_t *cache, skin_vec3_t p)
{
    float u[3], w[3];
    int32_t i0[3];
    skin_voxel_world_to_index(g, p, u);
    for (int a = 0; a < 3; a++) {
        float c = fmaxf(fminf(u[a], SKIN_VOXEL_INDEX_LIMIT), -SKIN_VOXEL_INDEX_LIMIT);
        float f = floorf(c);
        i0[a] = (int32_t)f;
        w[a] = c - f;
    }
    pnanovdb_buf_t buf = skin_voxel_buf(g);
    pnanovdb_readaccessor_t acc;
    skin_voxel_accessor_load(g, cache, &acc);
    float yz[2][2];
    pnanovdb_coord_t ijk;
    ijk.x = i0[0];
    ijk.y = i0[1];
    ijk.z = i0[2];
    pnanovdb_uint32_t level;
    pnanovdb_address_t first = pnanovdb_readaccessor_get_value_address_and_level(PNANOVDB_GRID_TYPE_FLOAT, buf, &acc,
                                                                                 &ijk, &level);
    if (level == 0u && (i0[0] & 7) != 7 && (i0[1] & 7) != 7 && (i0[2] & 7) != 7) {
        /* All eight corners in the leaf the first one is in (7 times in 10): its value table
         * is x-major, 512 floats, so the corners lie at fixed offsets from the first. */
        for (int dz = 0; dz < 2; dz++) {
            for (int dy = 0; dy < 2; dy++) {
                uint32_t off = 4u * (uint32_t)(dy * 8 + dz);
                float v0 = pnanovdb_read_float(buf, pnanovdb_address_offset(first, off));
                float v1 = pnanovdb_read_float(buf, pnanovdb_address_offset(first, off + 4u * 64u));
                yz[dz][dy] = skin_voxel_lerp(v0, v1, w[0]);
            }
        }
    } else {
        for (int dz = 0; dz < 2; dz++) {
            for (int dy = 0; dy < 2; dy++) {
                float v0 = skin_voxel_read(buf, &acc, i0[0], i0[1] + dy, i0[2] + dz);
                float v1 = skin_voxel_read(buf, &acc, i0[0] + 1, i0[1] + dy, i0[2] + dz);
                yz[dz][dy] = skin_voxel_lerp(v0, v1, w[0]);
            }
        }
    }
    skin_voxel_accessor_store(&acc, cache);
    float z0 = skin_voxel_lerp(yz[0][0], yz[0][1], w[1]);
    float z1 = skin_voxel_lerp(yz[1][0], yz[1][1], w[1]);
    return skin_voxel_lerp(z0, z1, w[2]);
}

/* ---------------------------------------------------------------- point queries */

void skin_voxel_lookup_init(skin_voxel_lookup_t *lookup, const skin_voxel_volume_t *v)
{
    for (int f = 0; f < SKIN_VOXEL_FIELD_COUNT; f++) {
        pnanovdb_readaccessor_t acc;
        pnanovdb_root_handle_t root;
        root.address.byte_offset = v->grid[f].root;
        pnanovdb_readaccessor_init(&acc, root);
        skin_voxel_accessor_store(&acc, &lookup->accessor[f]);
    }
}

float skin_voxel_sample_field(const skin_voxel_volume_t *v, skin_voxel_lookup_t *lookup, skin_voxel_field_t f,
                              skin_vec3_t p)
{
    SKIN_ASSERT(f >= 0 && f < SKIN_VOXEL_FIELD_COUNT);
    const skin_voxel_grid_t *g = &v->grid[f];
    return g->data ? skin_voxel_trilinear(g, &lookup->accessor[f], p) : g->constant;
}

/* The layer rule at p for its sdf value: epidermis where sdf > -t(p). */
SKIN_DEVICE int skin_voxel_layer(const skin_voxel_volume_t *v, skin_voxel_lookup_t *lookup, skin_vec3_t p, float sdf)
{
    float t = skin_voxel_sample_field(v, lookup, SKIN_VOXEL_THICKNESS, p) * v->thickness_scale;
    return sdf > -t ? SKIN_VOXEL_EPIDERMIS : SKIN_VOXEL_DERMIS;
}

int skin_voxel_region(const skin_voxel_volume_t *v, skin_voxel_lookup_t *lookup, skin_vec3_t p)
{
    return skin_voxel_layer(v, lookup, p, skin_voxel_sample_field(v, lookup, SKIN_VOXEL_SDF, p));
}

/* Tattoo ink μa (per scene unit) added to sigma_a at a dermis point whose sdf is `sdf`:
 * the ink fields where the depth -sdf lies in [ink_depth_min, ink_depth_max]. */
SKIN_DEVICE void skin_voxel_add_ink(const skin_voxel_volume_t *v, skin_voxel_lookup_t *lookup, skin_vec3_t p,
                                    float sdf, skin_rgb_t *sigma_a)
{
    float depth = -sdf;
    if (!(depth >= v->ink_depth_min && depth <= v->ink_depth_max))
        return;
    for (int c = 0; c < SKIN_CHANNELS; c++) {
        float ink = skin_voxel_sample_field(v, lookup, (skin_voxel_field_t)(SKIN_VOXEL_INK_R + c), p);
        sigma_a->v[c] += ink * v->ink_scale;
    }
}

void skin_voxel_coefficients(const skin_voxel_volume_t *v, skin_voxel_lookup_t *lookup, skin_vec3_t p,
                             int region_hint, skin_rgb_t *sigma_a, skin_rgb_t *sigma_s, int *region)
{
    int hinted = region_hint == SKIN_VOXEL_EPIDERMIS || region_hint == SKIN_VOXEL_DERMIS;
    float sdf = hinted ? 0.0f : skin_voxel_sample_field(v, lookup, SKIN_VOXEL_SDF, p);
    int layer = hinted ? region_hint : skin_voxel_layer(v, lookup, p, sdf);
    const skin_bio_channels_t *ch = &v->channels;
    if (layer == SKIN_VOXEL_EPIDERMIS) {
        float melanin = skin_voxel_sample_field(v, lookup, SKIN_VOXEL_MELANIN, p);
        float blend = skin_voxel_sample_field(v, lookup, SKIN_VOXEL_BLEND, p);
        for (int c = 0; c < SKIN_CHANNELS; c++) {
            sigma_a->v[c] = skin_bio_mu_a_epidermis(ch, c, melanin, blend);
            sigma_s->v[c] = ch->mu_s_epidermis[c];
        }
    } else {
        float hemoglobin = skin_voxel_sample_field(v, lookup, SKIN_VOXEL_HEMOGLOBIN, p);
        float oxygenation = skin_voxel_sample_field(v, lookup, SKIN_VOXEL_OXYGENATION, p);
        for (int c = 0; c < SKIN_CHANNELS; c++) {
            sigma_a->v[c] = skin_bio_mu_a_dermis(ch, c, hemoglobin, oxygenation);
            sigma_s->v[c] = ch->mu_s_dermis[c];
        }
        if (v->has_ink)
            skin_voxel_add_ink(v, lookup, p, hinted ? skin_voxel_sample_field(v, lookup, SKIN_VOXEL_SDF, p) : sdf,
                               sigma_a);
    }
    *region = layer;
}

/* ---------------------------------------------------------------- majorant blocks */

/* p in block coordinates of the majorant grid. */
SKIN_DEVICE void skin_voxel_block_coords(const skin_voxel_volume_t *v, skin_vec3_t p, float b[3])
{
    skin_voxel_world_to_index(&v->grid[SKIN_VOXEL_SDF], p, b);
    float inv = 1.0f / (float)v->majorants.block_size;
    for (int a = 0; a < 3; a++)
        b[a] *= inv;
}

/* The block at absolute block coordinates (inside the domain). */
SKIN_DEVICE const skin_voxel_block_t *skin_voxel_block(const skin_voxel_majorants_t *m, const int32_t cell[3])
{
    int64_t x = cell[0] - m->origin[0], y = cell[1] - m->origin[1], z = cell[2] - m->origin[2];
    return &m->block[(z * m->dims[1] + y) * m->dims[0] + x];
}

const skin_voxel_block_t *skin_voxel_block_at(const skin_voxel_volume_t *v, skin_vec3_t p)
{
    const skin_voxel_majorants_t *m = &v->majorants;
    float b[3];
    int32_t cell[3];
    skin_voxel_block_coords(v, p, b);
    for (int a = 0; a < 3; a++) {
        float lo = (float)m->origin[a], hi = (float)(m->origin[a] + m->dims[a]);
        if (!(b[a] >= lo && b[a] < hi))
            return &m->exterior;
        cell[a] = (int32_t)floorf(b[a]);
        cell[a] = cell[a] < m->origin[a] ? m->origin[a] : cell[a];
        cell[a] = cell[a] >= m->origin[a] + m->dims[a] ? m->origin[a] + m->dims[a] - 1 : cell[a];
    }
    return skin_voxel_block(m, cell);
}

/* ---------------------------------------------------------------- the DDA */

/* Clip the ray to the domain box: [t_enter, t_exit] within [t_min, t_max]; 0 if it misses. */
static int skin_voxel_dda_clip(skin_voxel_dda_t *dda, const skin_voxel_majorants_t *m, float t_min)
{
    float t0 = t_min, t1 = dda->t_max;
    for (int a = 0; a < 3; a++) {
        float lo = (float)m->origin[a], hi = (float)(m->origin[a] + m->dims[a]);
        if (dda->dir[a] == 0.0f) {
            if (!(dda->origin[a] >= lo && dda->origin[a] <= hi))
                return 0;
            continue;
        }
        float ta = (lo - dda->origin[a]) / dda->dir[a], tb = (hi - dda->origin[a]) / dda->dir[a];
        t0 = fmaxf(t0, fminf(ta, tb));
        t1 = fminf(t1, fmaxf(ta, tb));
    }
    dda->t_enter = t0;
    dda->t_exit = t1;
    return t0 < t1;
}

void skin_voxel_dda_init(skin_voxel_dda_t *dda, const skin_voxel_volume_t *v, skin_vec3_t origin, skin_vec3_t dir,
                         float t_min, float t_max, int global)
{
    const skin_voxel_majorants_t *m = &v->majorants;
    const float *w2i = v->grid[SKIN_VOXEL_SDF].world_to_index;
    float inv = 1.0f / (float)m->block_size;
    skin_voxel_block_coords(v, origin, dda->origin);
    dda->dir[0] = (dir.x * w2i[0] + dir.y * w2i[1] + dir.z * w2i[2]) * inv;
    dda->dir[1] = (dir.x * w2i[3] + dir.y * w2i[4] + dir.z * w2i[5]) * inv;
    dda->dir[2] = (dir.x * w2i[6] + dir.y * w2i[7] + dir.z * w2i[8]) * inv;
    dda->t = t_min;
    dda->t_max = t_max;
    dda->global = global;
    dda->phase = t_max > t_min ? SKIN_VOXEL_PHASE_BEFORE : SKIN_VOXEL_PHASE_DONE;
    if (dda->phase == SKIN_VOXEL_PHASE_DONE)
        return;
    if (!skin_voxel_dda_clip(dda, m, t_min)) {
        dda->phase = SKIN_VOXEL_PHASE_AFTER;
        return;
    }
    /* The cell where the ray enters, clamped into the domain (a point on the entry face may round out). */
    float t_start = dda->t_enter;
    for (int a = 0; a < 3; a++) {
        float b = dda->origin[a] + dda->dir[a] * t_start;
        int32_t c = (int32_t)floorf(fmaxf(fminf(b, SKIN_VOXEL_INDEX_LIMIT), -SKIN_VOXEL_INDEX_LIMIT));
        c = c < m->origin[a] ? m->origin[a] : c;
        c = c >= m->origin[a] + m->dims[a] ? m->origin[a] + m->dims[a] - 1 : c;
        dda->cell[a] = c;
        dda->step[a] = dda->dir[a] > 0.0f ? 1 : (dda->dir[a] < 0.0f ? -1 : 0);
    }
}

/* Ray parameter where the ray leaves the current cell through axis a's next face. */
SKIN_DEVICE float skin_voxel_dda_crossing(const skin_voxel_dda_t *dda, int a)
{
    if (dda->step[a] == 0)
        return INFINITY;
    float face = (float)(dda->cell[a] + (dda->step[a] > 0 ? 1 : 0));
    return (face - dda->origin[a]) / dda->dir[a];
}

/* One step inside the domain: the segment in the current cell, then the move to the next one. */
static void skin_voxel_dda_inside(skin_voxel_dda_t *dda, const skin_voxel_majorants_t *m, float *t1,
                                  const skin_voxel_block_t **bounds)
{
    if (dda->global) {
        *t1 = dda->t_exit;
        *bounds = &m->domain;
        dda->phase = SKIN_VOXEL_PHASE_AFTER;
        return;
    }
    int axis = 0;
    float crossing[3];
    for (int a = 0; a < 3; a++) {
        crossing[a] = skin_voxel_dda_crossing(dda, a);
        axis = crossing[a] < crossing[axis] ? a : axis;
    }
    *t1 = fmaxf(fminf(crossing[axis], dda->t_exit), dda->t);
    *bounds = skin_voxel_block(m, dda->cell);
    if (*t1 >= dda->t_exit) {
        dda->phase = SKIN_VOXEL_PHASE_AFTER;
        return;
    }
    dda->cell[axis] += dda->step[axis];
    if (dda->cell[axis] < m->origin[axis] || dda->cell[axis] >= m->origin[axis] + m->dims[axis])
        dda->phase = SKIN_VOXEL_PHASE_AFTER;
}

int skin_voxel_dda_next(skin_voxel_dda_t *dda, const skin_voxel_volume_t *v, float *t0, float *t1,
                        const skin_voxel_block_t **bounds)
{
    const skin_voxel_majorants_t *m = &v->majorants;
    while (dda->phase != SKIN_VOXEL_PHASE_DONE) {
        float start = dda->t, end;
        switch (dda->phase) {
        case SKIN_VOXEL_PHASE_BEFORE:
            end = dda->t_enter;
            *bounds = &m->exterior;
            dda->phase = SKIN_VOXEL_PHASE_INSIDE;
            break;
        case SKIN_VOXEL_PHASE_INSIDE:
            skin_voxel_dda_inside(dda, m, &end, bounds);
            break;
        default:
            end = dda->t_max;
            *bounds = &m->exterior;
            dda->phase = SKIN_VOXEL_PHASE_DONE;
            break;
        }
        end = fmaxf(end, start);
        dda->t = end;
        if (end > start) {
            *t0 = start;
            *t1 = end;
            return 1;
        }
    }
    return 0;
}
