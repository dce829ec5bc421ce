/*
 * voxel_volume.c — the voxel volume the kernel reads, built from validated grids: grid
 * lookup and range checks, constants in scene units, and the coarse majorant grid (see
 * voxel_volume.h and voxel.h).
 *
 * Majorant blocks live in the sdf grid's index space. For a block k (per axis the
 * continuous sdf index interval [k B, (k + 1) B], padded by 1/16 voxel) and a field f, the
 * padded box is taken to f's index space through the composed affine map
 * sdf-index → world → f-index (its 8 corners; exact for any affine maps), and the range of
 * f is read over the voxels [floor(lo), floor(hi) + 1] — every voxel a trilinear stencil
 * from inside the box touches — leaf cell by leaf cell: a cell inside a leaf is scanned
 * voxel by voxel, a cell under a tile (or the background) contributes that one value.
 * Field ranges become σt bounds at the corners of (melanin, blend) for the epidermis and
 * (hemoglobin, oxygenation) for the dermis, over the layers the (sdf, thickness) ranges
 * allow; bounds are widened by 1e-5 relative against float rounding in the kernel's
 * evaluation. The exterior bound uses every grid's full value range (voxels, tiles,
 * background: whatever a lookup anywhere can return).
 *
 * Tattoo ink: the kernel adds ink × unit_mm to the dermis μa where -sdf ∈ [a, b]; a block
 * whose sdf range meets [-b, -a] (within the sdf tolerance) and that may hold dermis adds
 * the maximum of each ink range to its dermis majorant. Minorants ignore the ink (it only
 * adds, so they stay lower bounds). The band comes from the parameters or the sidecar.
 */
#include "skin/voxel_volume.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PNANOVDB_C
#include <nanovdb/PNanoVDB.h>

#define VOXEL_MAX_BLOCKS (1 << 24)
#define VOXEL_INDEX_LIMIT 1.0e9  /* |index coordinates| the domain may reach */
#define VOXEL_PAD (1.0 / 16.0)   /* block padding, sdf voxels */
#define VOXEL_FRACTION_SLACK 1e-4
#define VOXEL_BOUND_SLACK 1e-5f
#define VOXEL_INK_DEPTH_LIMIT_MM 100.0 /* deepest ink band accepted (voxelize allows 2 mm) */

static const char *const voxel_field_name[SKIN_VOXEL_FIELD_COUNT] = {
    "sdf", "melanin", "blend", "hemoglobin", "thickness", "oxygenation", "ink_r", "ink_g", "ink_b"};

static int field_is_ink(int f) { return f >= SKIN_VOXEL_INK_R && f <= SKIN_VOXEL_INK_B; }

/* A closed interval of field values. */
typedef struct voxel_range {
    float lo, hi;
} voxel_range_t;

/* An affine map between index spaces: y = m x + t (m row-major). */
typedef struct voxel_affine {
    double m[9], t[3];
} voxel_affine_t;

skin_voxel_params_t skin_voxel_params_default(void)
{
    skin_voxel_params_t p;
    p.unit_mm = 1.0;
    p.thickness_mm = SKIN_BIO_DEFAULT_THICKNESS_MM;
    p.oxygenation = SKIN_BIO_DEFAULT_OXYGENATION;
    p.g = 0.0;
    p.block_size = 8;
    p.channels = NULL;
    p.ink_depth_min_mm = NAN;
    p.ink_depth_max_mm = NAN;
    return p;
}

/* ---------------------------------------------------------------- grids */

static double grid_map(const uint32_t *data, uint32_t field, uint32_t i)
{
    double d;
    memcpy(&d, (const unsigned char *)data + PNANOVDB_GRID_OFF_MAP + field + 8u * i, sizeof d);
    return d;
}

static float grid_mapf(const uint32_t *data, uint32_t field, uint32_t i)
{
    float f;
    memcpy(&f, (const unsigned char *)data + PNANOVDB_GRID_OFF_MAP + field + 4u * i, sizeof f);
    return f;
}

/* The kernel's view of a validated grid. */
static void grid_bind(skin_voxel_grid_t *g, const skin_nvdb_float_grid_t *src)
{
    uint64_t root_offset;
    memcpy(&root_offset, (const unsigned char *)src->data + PNANOVDB_GRID_SIZE + PNANOVDB_TREE_OFF_NODE_OFFSET_ROOT,
           sizeof root_offset);
    g->data = src->data;
    g->root = PNANOVDB_GRID_SIZE + root_offset;
    for (uint32_t i = 0; i < 9; i++)
        g->world_to_index[i] = grid_mapf(src->data, PNANOVDB_MAP_OFF_INVMATF, i);
    for (uint32_t i = 0; i < 3; i++)
        g->world_to_index[9 + i] = grid_mapf(src->data, PNANOVDB_MAP_OFF_VECF, i);
    g->constant = 0.0f;
}

/* from-grid index → world → to-grid index, in double. */
static voxel_affine_t grid_compose(const uint32_t *from, const uint32_t *to)
{
    voxel_affine_t a;
    double shift[3];
    for (uint32_t r = 0; r < 3; r++)
        shift[r] = grid_map(from, PNANOVDB_MAP_OFF_VECD, r) - grid_map(to, PNANOVDB_MAP_OFF_VECD, r);
    for (uint32_t r = 0; r < 3; r++) {
        a.t[r] = 0.0;
        for (uint32_t c = 0; c < 3; c++) {
            double sum = 0.0;
            for (uint32_t k = 0; k < 3; k++)
                sum += grid_map(to, PNANOVDB_MAP_OFF_INVMATD, 3 * r + k) * grid_map(from, PNANOVDB_MAP_OFF_MATD, 3 * k + c);
            a.m[3 * r + c] = sum;
            a.t[r] += grid_map(to, PNANOVDB_MAP_OFF_INVMATD, 3 * r + c) * shift[c];
        }
    }
    return a;
}

/* The axis-aligned box around the image of box [lo, hi] under a. */
static void affine_box(const voxel_affine_t *a, const double lo[3], const double hi[3], double out_lo[3],
                       double out_hi[3])
{
    for (int r = 0; r < 3; r++) {
        out_lo[r] = out_hi[r] = a->t[r];
        for (int c = 0; c < 3; c++) {
            double x0 = a->m[3 * r + c] * lo[c], x1 = a->m[3 * r + c] * hi[c];
            out_lo[r] += x0 < x1 ? x0 : x1;
            out_hi[r] += x0 < x1 ? x1 : x0;
        }
    }
}

static void range_add(voxel_range_t *r, float v)
{
    r->lo = v < r->lo ? v : r->lo;
    r->hi = v > r->hi ? v : r->hi;
}

/* Range of a grid's values over the voxel box [lo, hi] (inclusive), cell by leaf-sized cell. */
static voxel_range_t grid_box_range(const skin_voxel_grid_t *g, pnanovdb_readaccessor_t *acc, const int64_t lo[3],
                                    const int64_t hi[3])
{
    voxel_range_t r = {INFINITY, -INFINITY};
    pnanovdb_buf_t buf = pnanovdb_make_buf((uint32_t *)g->data, 0u);
    for (int64_t cz = lo[2] & ~(int64_t)7; cz <= hi[2]; cz += 8) {
        for (int64_t cy = lo[1] & ~(int64_t)7; cy <= hi[1]; cy += 8) {
            for (int64_t cx = lo[0] & ~(int64_t)7; cx <= hi[0]; cx += 8) {
                pnanovdb_coord_t cell = {(int32_t)cx, (int32_t)cy, (int32_t)cz};
                pnanovdb_uint32_t level = 0;
                pnanovdb_address_t at =
                    pnanovdb_readaccessor_get_value_address_and_level(PNANOVDB_GRID_TYPE_FLOAT, buf, acc, &cell, &level);
                if (level != 0) {
                    range_add(&r, pnanovdb_read_float(buf, at));
                    continue;
                }
                pnanovdb_leaf_handle_t leaf = acc->leaf;
                for (int64_t z = cz > lo[2] ? cz : lo[2]; z <= hi[2] && z < cz + 8; z++) {
                    for (int64_t y = cy > lo[1] ? cy : lo[1]; y <= hi[1] && y < cy + 8; y++) {
                        for (int64_t x = cx > lo[0] ? cx : lo[0]; x <= hi[0] && x < cx + 8; x++) {
                            uint32_t n = (uint32_t)(((x & 7) << 6) | ((y & 7) << 3) | (z & 7));
                            range_add(&r, pnanovdb_read_float(
                                              buf, pnanovdb_leaf_get_table_address(PNANOVDB_GRID_TYPE_FLOAT, buf, leaf, n)));
                        }
                    }
                }
            }
        }
    }
    return r;
}

/* ---------------------------------------------------------------- bounds */

/* σt bounds for field ranges r (constants per scene unit in v). */
static skin_voxel_block_t voxel_bounds(const skin_voxel_volume_t *v, const voxel_range_t r[SKIN_VOXEL_FIELD_COUNT],
                                       float sdf_tolerance)
{
    const skin_bio_channels_t *ch = &v->channels;
    float t_lo = r[SKIN_VOXEL_THICKNESS].lo * v->thickness_scale, t_hi = r[SKIN_VOXEL_THICKNESS].hi * v->thickness_scale;
    int pure_epidermis = r[SKIN_VOXEL_SDF].lo + t_lo > sdf_tolerance;
    int pure_dermis = r[SKIN_VOXEL_SDF].hi + t_hi < -sdf_tolerance;
    /* Ink can apply where the sdf range meets [-b, -a] and the block may hold dermis. */
    int inked = v->has_ink && !pure_epidermis && r[SKIN_VOXEL_SDF].lo <= -v->ink_depth_min + sdf_tolerance &&
                r[SKIN_VOXEL_SDF].hi >= -v->ink_depth_max - sdf_tolerance;
    skin_voxel_block_t b;
    b.sigma_maj = skin_rgb_splat(0.0f);
    b.sigma_min = skin_rgb_splat(INFINITY);
    b.region = pure_epidermis ? SKIN_VOXEL_EPIDERMIS : (pure_dermis ? SKIN_VOXEL_DERMIS : SKIN_VOXEL_MIXED);
    for (int corner = 0; corner < 4; corner++) {
        float melanin = (corner & 1) ? r[SKIN_VOXEL_MELANIN].hi : r[SKIN_VOXEL_MELANIN].lo;
        float blend = (corner & 2) ? r[SKIN_VOXEL_BLEND].hi : r[SKIN_VOXEL_BLEND].lo;
        float hemoglobin = (corner & 1) ? r[SKIN_VOXEL_HEMOGLOBIN].hi : r[SKIN_VOXEL_HEMOGLOBIN].lo;
        float oxygenation = (corner & 2) ? r[SKIN_VOXEL_OXYGENATION].hi : r[SKIN_VOXEL_OXYGENATION].lo;
        for (int c = 0; c < SKIN_CHANNELS; c++) {
            if (!pure_dermis) {
                float s = skin_bio_mu_a_epidermis(ch, c, melanin, blend) + ch->mu_s_epidermis[c];
                b.sigma_maj.v[c] = fmaxf(b.sigma_maj.v[c], s);
                b.sigma_min.v[c] = fminf(b.sigma_min.v[c], s);
            }
            if (!pure_epidermis) {
                float s = skin_bio_mu_a_dermis(ch, c, hemoglobin, oxygenation) + ch->mu_s_dermis[c];
                float ink = inked ? r[SKIN_VOXEL_INK_R + c].hi * v->ink_scale : 0.0f;
                b.sigma_maj.v[c] = fmaxf(b.sigma_maj.v[c], s + ink);
                b.sigma_min.v[c] = fminf(b.sigma_min.v[c], s);
            }
        }
    }
    for (int c = 0; c < SKIN_CHANNELS; c++) {
        b.sigma_maj.v[c] *= 1.0f + VOXEL_BOUND_SLACK;
        b.sigma_min.v[c] = fmaxf(b.sigma_min.v[c] * (1.0f - VOXEL_BOUND_SLACK), 0.0f);
    }
    return b;
}

/* ---------------------------------------------------------------- building */

typedef struct voxel_builder {
    skin_voxel_volume_t *v;
    const skin_nvdb_float_grid_t *src[SKIN_VOXEL_FIELD_COUNT]; /* NULL: absent */
    voxel_affine_t from_sdf[SKIN_VOXEL_FIELD_COUNT];            /* sdf index → field index */
    float sdf_tolerance;                                        /* scene units */
} voxel_builder_t;

static skin_result_t builder_check_params(skin_context_t *ctx, const char *name, const skin_voxel_params_t *p)
{
    if (!(p->unit_mm > 0.0) || !isfinite(p->unit_mm))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: unit_mm %g must be positive", name, p->unit_mm);
    if (!(p->thickness_mm > 0.0) || !isfinite(p->thickness_mm))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: epidermis thickness %g mm must be positive", name,
                          p->thickness_mm);
    if (!(p->oxygenation >= 0.0 && p->oxygenation <= 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: oxygenation %g is outside [0, 1]", name, p->oxygenation);
    if (!(p->g > -1.0 && p->g < 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: anisotropy g %g is outside (-1, 1)", name, p->g);
    if (p->block_size < 1 || p->block_size > 64)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: majorant block size %d is outside 1..64", name, p->block_size);
    return SKIN_OK;
}

/* Find the grids, check their ranges, bind them. */
static skin_result_t builder_bind(skin_context_t *ctx, const char *name, const skin_nvdb_grids_t *grids,
                                  const skin_voxel_params_t *p, voxel_builder_t *b)
{
    for (int f = 0; f < SKIN_VOXEL_FIELD_COUNT; f++) {
        const skin_nvdb_float_grid_t *src = skin_nvdb_grids_find(grids, voxel_field_name[f]);
        int optional = f == SKIN_VOXEL_THICKNESS || f == SKIN_VOXEL_OXYGENATION || field_is_ink(f);
        if (!src && !optional)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: no '%s' grid", name, voxel_field_name[f]);
        b->src[f] = src;
        if (src && field_is_ink(f) && !(src->value_min >= 0.0f))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s' holds %g per mm; ink absorption must be >= 0",
                              name, voxel_field_name[f], src->value_min);
        if (src && f != SKIN_VOXEL_SDF && f != SKIN_VOXEL_THICKNESS && !field_is_ink(f) &&
            !(src->value_min >= -VOXEL_FRACTION_SLACK && src->value_max <= 1.0 + VOXEL_FRACTION_SLACK))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s' holds values from %g to %g, outside [0, 1]", name,
                              voxel_field_name[f], src->value_min, src->value_max);
        if (src && f == SKIN_VOXEL_THICKNESS && !(src->value_min > 0.0f))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid 'thickness' holds %g mm; thickness must be positive",
                              name, src->value_min);
        if (src)
            grid_bind(&b->v->grid[f], src);
    }
    int inks = (b->src[SKIN_VOXEL_INK_R] != NULL) + (b->src[SKIN_VOXEL_INK_G] != NULL) +
               (b->src[SKIN_VOXEL_INK_B] != NULL);
    if (inks != 0 && inks != 3)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: has %d of the ink grids 'ink_r', 'ink_g', 'ink_b' (all or none)", name, inks);
    b->v->has_ink = inks == 3;
    const skin_nvdb_float_grid_t *sdf = b->src[SKIN_VOXEL_SDF];
    for (int a = 0; a < 3; a++) {
        if (sdf->index_min[a] > sdf->index_max[a])
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid 'sdf' has no active voxels", name);
    }
    b->v->grid[SKIN_VOXEL_THICKNESS].constant = (float)p->thickness_mm;
    b->v->grid[SKIN_VOXEL_OXYGENATION].constant = (float)p->oxygenation;
    for (int f = 0; f < SKIN_VOXEL_FIELD_COUNT; f++) {
        if (b->src[f])
            b->from_sdf[f] = grid_compose(sdf->data, b->src[f]->data);
    }
    double voxel = fmin(sdf->voxel_size[0], fmin(sdf->voxel_size[1], sdf->voxel_size[2]));
    b->sdf_tolerance = (float)(1e-4 * voxel);
    return SKIN_OK;
}

/* The ink band from the sidecar "<name>.json" (keys ink_depth_min_mm, ink_depth_max_mm). */
skin_result_t skin_voxel_ink_band_read(skin_context_t *ctx, const char *name, double *a, double *b)
{
    char path[4200];
    if (snprintf(path, sizeof path, "%s.json", name) >= (int)sizeof path)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: path too long for its sidecar", name);
    json_error_t err;
    json_t *o = json_load_file(path, 0, &err);
    if (!o)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: ink grids but no ink depth band: cannot read the sidecar %s (skinvdb voxelize writes it "
                          "beside the .nvdb)",
                          name, path);
    json_t *ja = json_is_object(o) ? json_object_get(o, "ink_depth_min_mm") : NULL;
    json_t *jb = json_is_object(o) ? json_object_get(o, "ink_depth_max_mm") : NULL;
    int ok = json_is_number(ja) && json_is_number(jb);
    if (ok) {
        *a = json_number_value(ja);
        *b = json_number_value(jb);
    }
    json_decref(o);
    if (!ok)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: ink grids but no ink depth band: the sidecar %s lacks numbers ink_depth_min_mm / "
                          "ink_depth_max_mm",
                          name, path);
    return SKIN_OK;
}

/* The ink band in scene units, checked, and the sdf's reach below it. */
static skin_result_t builder_ink(skin_context_t *ctx, const char *name, const skin_voxel_params_t *p,
                                 voxel_builder_t *b)
{
    skin_voxel_volume_t *v = b->v;
    if (!v->has_ink)
        return SKIN_OK;
    double a = p->ink_depth_min_mm, d = p->ink_depth_max_mm;
    if (isnan(a) || isnan(d)) {
        skin_result_t rc = skin_voxel_ink_band_read(ctx, name, &a, &d);
        if (rc != SKIN_OK)
            return rc;
    }
    if (!(a >= 0.0 && a < d && d <= VOXEL_INK_DEPTH_LIMIT_MM))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: ink depth band %g..%g mm is not 0 <= a < b <= %g mm", name, a,
                          d, VOXEL_INK_DEPTH_LIMIT_MM);
    v->ink_depth_min = (float)(a / p->unit_mm);
    v->ink_depth_max = (float)(d / p->unit_mm);
    v->ink_scale = (float)p->unit_mm;
    double reach_mm = -(double)b->src[SKIN_VOXEL_SDF]->value_min * p->unit_mm;
    if (!(reach_mm > d))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: the sdf reaches %g mm below the surface, not below the ink band's bottom (%g mm), so "
                          "deeper points would read as inked (voxelize again: it widens the band for ink)",
                          name, reach_mm, d);
    return SKIN_OK;
}

/* Constants per scene unit: every Eq. 4/6 coefficient and μs scales with unit_mm. */
static void builder_channels(skin_voxel_volume_t *v, const skin_voxel_params_t *p)
{
    skin_bio_channels_t ch;
    if (p->channels)
        ch = *p->channels;
    else
        skin_bio_channels_init(&ch, p->g);
    skin_bio_channels_scale(&ch, (float)p->unit_mm);
    v->channels = ch;
    v->thickness_scale = (float)(1.0 / p->unit_mm);
    v->g = (float)p->g;
}

/* The block box: every grid's active voxels (with their stencil reach) in sdf index space. */
static skin_result_t builder_domain(skin_context_t *ctx, const char *name, voxel_builder_t *b, int block_size)
{
    const uint32_t *sdf = b->src[SKIN_VOXEL_SDF]->data;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int f = 0; f < SKIN_VOXEL_FIELD_COUNT; f++) {
        const skin_nvdb_float_grid_t *src = b->src[f];
        if (!src || src->index_min[0] > src->index_max[0] || src->index_min[1] > src->index_max[1] ||
            src->index_min[2] > src->index_max[2])
            continue;
        double box_lo[3], box_hi[3], out_lo[3], out_hi[3];
        for (int a = 0; a < 3; a++) {
            box_lo[a] = (double)src->index_min[a] - 1.0;
            box_hi[a] = (double)src->index_max[a] + 1.0;
        }
        voxel_affine_t to_sdf = grid_compose(src->data, sdf);
        affine_box(&to_sdf, box_lo, box_hi, out_lo, out_hi);
        for (int a = 0; a < 3; a++) {
            lo[a] = fmin(lo[a], out_lo[a] - 1.0);
            hi[a] = fmax(hi[a], out_hi[a] + 1.0);
        }
    }
    skin_voxel_majorants_t *m = &b->v->majorants;
    m->block_size = block_size;
    double blocks = 1.0;
    for (int a = 0; a < 3; a++) {
        if (!(lo[a] > -VOXEL_INDEX_LIMIT && hi[a] < VOXEL_INDEX_LIMIT))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: the grids span too large an index range", name);
        int32_t first = (int32_t)floor(lo[a] / block_size), last = (int32_t)floor(hi[a] / block_size);
        m->origin[a] = first;
        m->dims[a] = last - first + 1;
        blocks *= m->dims[a];
    }
    if (blocks > VOXEL_MAX_BLOCKS)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %.0f majorant blocks of %d voxels; use larger blocks", name,
                          blocks, block_size);
    return SKIN_OK;
}

/* Field ranges over block (x, y, z), absolute block coordinates. */
static void builder_block_ranges(voxel_builder_t *b, pnanovdb_readaccessor_t acc[SKIN_VOXEL_FIELD_COUNT],
                                 const int32_t cell[3], voxel_range_t r[SKIN_VOXEL_FIELD_COUNT])
{
    int B = b->v->majorants.block_size;
    double box_lo[3], box_hi[3];
    for (int a = 0; a < 3; a++) {
        box_lo[a] = (double)cell[a] * B - VOXEL_PAD;
        box_hi[a] = (double)(cell[a] + 1) * B + VOXEL_PAD;
    }
    for (int f = 0; f < SKIN_VOXEL_FIELD_COUNT; f++) {
        if (!b->src[f]) {
            r[f].lo = r[f].hi = b->v->grid[f].constant;
            continue;
        }
        double lo[3], hi[3];
        int64_t v_lo[3], v_hi[3];
        affine_box(&b->from_sdf[f], box_lo, box_hi, lo, hi);
        for (int a = 0; a < 3; a++) {
            v_lo[a] = (int64_t)floor(lo[a]);
            v_hi[a] = (int64_t)floor(hi[a]) + 1;
        }
        r[f] = grid_box_range(&b->v->grid[f], &acc[f], v_lo, v_hi);
    }
}

static skin_result_t builder_blocks(skin_context_t *ctx, const char *name, voxel_builder_t *b)
{
    skin_voxel_majorants_t *m = &b->v->majorants;
    size_t count = (size_t)m->dims[0] * (size_t)m->dims[1] * (size_t)m->dims[2];
    skin_voxel_block_t *blocks = malloc(count * sizeof *blocks);
    if (!blocks)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory for %zu majorant blocks", name, count);
    /* Slices of blocks in parallel (each reads every voxel of its blocks: the head's grids
     * take about a second per core), each thread with its own accessors. */
#pragma omp parallel for schedule(dynamic, 1)
    for (int32_t z = 0; z < m->dims[2]; z++) {
        pnanovdb_readaccessor_t acc[SKIN_VOXEL_FIELD_COUNT];
        for (int f = 0; f < SKIN_VOXEL_FIELD_COUNT; f++) {
            pnanovdb_root_handle_t root;
            root.address.byte_offset = b->v->grid[f].root;
            pnanovdb_readaccessor_init(&acc[f], root);
        }
        size_t i = (size_t)z * (size_t)m->dims[1] * (size_t)m->dims[0];
        for (int32_t y = 0; y < m->dims[1]; y++) {
            for (int32_t x = 0; x < m->dims[0]; x++, i++) {
                int32_t cell[3] = {m->origin[0] + x, m->origin[1] + y, m->origin[2] + z};
                voxel_range_t r[SKIN_VOXEL_FIELD_COUNT];
                builder_block_ranges(b, acc, cell, r);
                blocks[i] = voxel_bounds(b->v, r, b->sdf_tolerance);
            }
        }
    }
    skin_voxel_block_t domain = {skin_rgb_splat(0.0f), skin_rgb_splat(INFINITY), SKIN_VOXEL_MIXED};
    for (size_t i = 0; i < count; i++) {
        for (int c = 0; c < SKIN_CHANNELS; c++) {
            domain.sigma_maj.v[c] = fmaxf(domain.sigma_maj.v[c], blocks[i].sigma_maj.v[c]);
            domain.sigma_min.v[c] = fminf(domain.sigma_min.v[c], blocks[i].sigma_min.v[c]);
        }
    }
    m->block = blocks;
    m->domain = domain;
    return SKIN_OK;
}

/* Anywhere outside the blocks: every grid's full value range. */
static void builder_exterior(voxel_builder_t *b)
{
    voxel_range_t r[SKIN_VOXEL_FIELD_COUNT];
    for (int f = 0; f < SKIN_VOXEL_FIELD_COUNT; f++) {
        if (b->src[f]) {
            r[f].lo = b->src[f]->value_min;
            r[f].hi = b->src[f]->value_max;
        } else {
            r[f].lo = r[f].hi = b->v->grid[f].constant;
        }
    }
    b->v->majorants.exterior = voxel_bounds(b->v, r, b->sdf_tolerance);
}

skin_result_t skin_voxel_volume_create(skin_context_t *ctx, const char *name, const skin_nvdb_grids_t *grids,
                                       const skin_voxel_params_t *params, skin_voxel_volume_t **out)
{
    *out = NULL;
    skin_result_t rc = builder_check_params(ctx, name, params);
    if (rc != SKIN_OK)
        return rc;
    skin_voxel_volume_t *v = calloc(1, sizeof *v);
    if (!v)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", name);
    voxel_builder_t b;
    memset(&b, 0, sizeof b);
    b.v = v;
    builder_channels(v, params);
    rc = builder_bind(ctx, name, grids, params, &b);
    if (rc == SKIN_OK)
        rc = builder_ink(ctx, name, params, &b);
    if (rc == SKIN_OK)
        rc = builder_domain(ctx, name, &b, params->block_size);
    if (rc == SKIN_OK)
        rc = builder_blocks(ctx, name, &b);
    if (rc != SKIN_OK) {
        skin_voxel_volume_destroy(&v);
        return rc;
    }
    builder_exterior(&b);
    *out = v;
    return SKIN_OK;
}

void skin_voxel_volume_destroy(skin_voxel_volume_t **volume)
{
    if (!volume || !*volume)
        return;
    free((void *)(*volume)->majorants.block);
    free(*volume);
    *volume = NULL;
}
