/*
 * vdb_adapter.cpp — OpenVDB mesh-to-volume, grid building, .vdb/.nvdb writing, reading a
 * .vdb back for the grid edits, and .vdb description behind a C interface (see
 * vdb_adapter.h). The module's only OpenVDB tree and grid code (the unit costs ~25 s and
 * 1.2 GB to compile); vdb_scan.cpp, the walk of a .vdb before it is read, needs only
 * OpenVDB's metadata and transform registries.
 *
 * Distances: tools::meshToVolume with the mesh in index space (positions / voxel size),
 * exterior and interior band widths in voxels, distances in world (scene) units, and
 * renormalisation disabled so the band holds the exact distance to the nearest triangle
 * (the renormalisation step only smooths bumps from self-intersections, and would bias
 * exact distances by a fraction of a voxel). Backgrounds: +exterior width outside,
 * -interior width inside (meshToVolume's signed flood fill), so every point deeper than
 * the band reads "inside, deeper than the band".
 *
 * Invariants: no exception leaves an extern "C" function (SKIN_VDB_CATCH maps
 * std::bad_alloc to SKIN_ERR_NOMEM and everything else to the call's code plus what());
 * a band's voxel order is the leaf order of its sdf tree, then voxel order in each leaf,
 * fixed once at build time in `leaves` / `offsets`.
 */
#include "voxelize/vdb_adapter.h"
#include "voxelize/vdb_scan.h"

/* skin/progress.h is C11 (_Atomic members): C++ sees only this function of it. */
extern "C" void skin_progress_add(skin_progress_t *p, uint64_t units);

#include <openvdb/openvdb.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <openvdb/util/NullInterrupter.h>

#include <nanovdb/util/IO.h>
#include <nanovdb/util/OpenToNanoVDB.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <new>
#include <string>
#include <vector>

struct skin_vdb_band {
    openvdb::FloatGrid::Ptr sdf;   /* signed distance, world units; its active voxels are the band */
    openvdb::Int32Grid::Ptr index; /* closest triangle, valid where sdf is active (-1: none) */
    std::vector<const openvdb::FloatTree::LeafNodeType *> leaves; /* band order */
    std::vector<uint64_t> offsets; /* first voxel of each leaf in band order; back() = count */
};

struct skin_vdb_set {
    std::vector<openvdb::FloatGrid::Ptr> grids;
    std::vector<uint64_t> nvdb_bytes;
    openvdb::MetaMap meta;
};

#define SKIN_VDB_CATCH(ctx, code, label)                                                                             \
    catch (const std::bad_alloc &) {                                                                                 \
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", label);                                          \
    }                                                                                                                \
    catch (const std::exception &e) {                                                                                \
        return skin_error(ctx, code, "%s: %s", label, e.what());                                                     \
    }                                                                                                                \
    catch (...) {                                                                                                    \
        return skin_error(ctx, code, "%s: unknown OpenVDB error", label);                                            \
    }

namespace {

using openvdb::Coord;
using openvdb::FloatGrid;
using openvdb::FloatTree;
using openvdb::Int32Grid;
using openvdb::Vec3I;
using openvdb::Vec3s;
using openvdb::Vec4I;

/* meshToVolume polls this (from any thread): Ctrl-C stops the conversion early, and the
 * percentages it passes advance ctx->progress (a stage of 100 units). */
struct interrupt_poll : openvdb::util::NullInterrupter {
    explicit interrupt_poll(const skin_context_t *c) : ctx(c) {}
    bool wasInterrupted(int percent = -1) override
    {
        int seen = last.load();
        while (percent > seen && percent <= 100)
            if (last.compare_exchange_weak(seen, percent)) {
                skin_progress_add(ctx->progress, uint64_t(percent - seen));
                break;
            }
        return skin_context_interrupted(ctx) != 0;
    }
    const skin_context_t *ctx;
    std::atomic<int> last{0};
};

using triangle_adapter = openvdb::tools::QuadAndTriangleDataAdapter<Vec3s, Vec3I>;
using polygon_adapter = openvdb::tools::QuadAndTriangleDataAdapter<Vec3s, Vec4I>;

/* Fix the band order: leaves of the sdf tree as the tree iterates them. */
void index_band(skin_vdb_band *band)
{
    FloatTree &tree = band->sdf->tree();
    if (tree.hasActiveTiles())
        tree.voxelizeActiveTiles();
    band->leaves.clear();
    band->offsets.assign(1, 0);
    for (auto it = tree.cbeginLeaf(); it; ++it) {
        band->leaves.push_back(it.getLeaf());
        band->offsets.push_back(band->offsets.back() + it->onVoxelCount());
    }
}

/* ---------------------------------------------------------------- repair */

/* Union-find over the points of the envelope, to split it into connected sheets. */
uint32_t find_root(std::vector<uint32_t> &parent, uint32_t i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

struct sheet {
    openvdb::BBoxd box;
    uint64_t polygons = 0;
    bool outer = true;
};

/* Strictly inside: every side of `inner` within `outer`, and smaller. */
bool box_inside(const openvdb::BBoxd &inner, const openvdb::BBoxd &outer)
{
    return outer.isInside(inner) && inner.volume() < outer.volume();
}

/*
 * The closed stand-in of an open mesh (vdb_adapter.h, "Repair"): returns the signed
 * distance (active band as asked) and fills `index` with the closest original triangle.
 */
skin_result_t build_repaired(skin_context_t *ctx, const char *name, const skin_vdb_band_params_t *p,
                             const triangle_adapter &mesh, const openvdb::math::Transform &xform,
                             interrupt_poll &poll, skin_vdb_band *band, skin_vdb_repair_report_t *report)
{
    const double vs = p->voxel_size, r = p->repair_voxels;
    const float wide = float(r + std::max(p->exterior_voxels, p->interior_voxels) + 2.0);
    Int32Grid::Ptr nearest = Int32Grid::create(-1);
    FloatGrid::Ptr udf = openvdb::tools::meshToVolume<FloatGrid>(
        poll, mesh, xform, wide, wide, openvdb::tools::UNSIGNED_DISTANCE_FIELD, nearest.get());
    if (skin_context_interrupted(ctx))
        return skin_error(ctx, SKIN_ERR_INTERRUPTED, "%s: interrupted", name);

    std::vector<Vec3s> points;
    std::vector<Vec3I> triangles;
    std::vector<Vec4I> quads;
    openvdb::tools::volumeToMesh(*udf, points, triangles, quads, r * vs, 0.0);
    udf.reset();
    std::vector<uint32_t> parent(points.size());
    for (uint32_t i = 0; i < parent.size(); ++i)
        parent[i] = i;
    auto join = [&](uint32_t a, uint32_t b) { parent[find_root(parent, a)] = find_root(parent, b); };
    for (const Vec3I &t : triangles) {
        join(t[0], t[1]);
        join(t[0], t[2]);
    }
    for (const Vec4I &q : quads) {
        join(q[0], q[1]);
        join(q[0], q[2]);
        join(q[0], q[3]);
    }
    std::vector<int64_t> sheet_of(points.size(), -1);
    std::vector<sheet> sheets;
    for (uint32_t i = 0; i < points.size(); ++i) {
        uint32_t root = find_root(parent, i);
        if (sheet_of[root] < 0) {
            sheet_of[root] = int64_t(sheets.size());
            sheets.emplace_back();
        }
        sheet_of[i] = sheet_of[root];
        sheets[size_t(sheet_of[i])].box.expand(openvdb::Vec3d(points[i]));
    }
    for (const Vec3I &t : triangles)
        sheets[size_t(sheet_of[t[0]])].polygons++;
    for (const Vec4I &q : quads)
        sheets[size_t(sheet_of[q[0]])].polygons++;
    uint32_t outer = 0;
    for (sheet &s : sheets) {
        for (const sheet &o : sheets)
            if (&o != &s && box_inside(s.box, o.box))
                s.outer = false;
        outer += s.outer ? 1u : 0u;
    }
    report->envelope_sheets = uint32_t(sheets.size());
    report->outer_sheets = outer;
    if (sheets.empty() || outer == sheets.size())
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: cannot repair: its holes are wider than about %.3g scene units (2 x %.3g voxels of "
                          "%.4g scene units); the round trip found no enclosed inside (try a larger --voxel-mm)",
                          name, 2.0 * r * vs, r, vs);

    /* The outer sheets as one polygon soup in index space. */
    std::vector<Vec3s> index_points(points.size());
    for (size_t i = 0; i < points.size(); ++i)
        index_points[i] = points[i] / float(vs);
    std::vector<Vec4I> kept;
    for (const Vec3I &t : triangles)
        if (sheets[size_t(sheet_of[t[0]])].outer)
            kept.emplace_back(t[0], t[1], t[2], openvdb::util::INVALID_IDX);
    for (const Vec4I &q : quads)
        if (sheets[size_t(sheet_of[q[0]])].outer)
            kept.push_back(q);
    report->envelope_polygons = kept.size();
    polygon_adapter envelope(index_points, kept);
    const float exterior = float(std::max(p->exterior_voxels - r, 1.5)), interior = float(p->interior_voxels + r);
    FloatGrid::Ptr sdf = openvdb::tools::meshToVolume<FloatGrid>(poll, envelope, xform, exterior, interior,
                                                                 openvdb::tools::DISABLE_RENORMALIZATION, nullptr);
    if (skin_context_interrupted(ctx))
        return skin_error(ctx, SKIN_ERR_INTERRUPTED, "%s: interrupted", name);
    /* Shift by r: the envelope lies r outside the surface it stands in for. Then the band
     * and backgrounds of an unrepaired run: voxels beyond the exterior width go inactive. */
    const float shift = float(r * vs), outside = float(p->exterior_voxels * vs);
    for (auto leaf = sdf->tree().beginLeaf(); leaf; ++leaf)
        for (auto v = leaf->beginValueOn(); v; ++v) {
            const float d = *v + shift;
            v.setValue(d > outside ? outside : d);
            if (d > outside)
                v.setValueOff();
        }
    openvdb::tools::changeAsymmetricLevelSetBackground(sdf->tree(), outside, -float(p->interior_voxels * vs));
    band->sdf = sdf;
    index_band(band);

    /* Closest original triangles, from the unsigned band of the original mesh. */
    band->index = Int32Grid::create(-1);
    band->index->setTransform(xform.copy());
    band->index->tree().topologyUnion(sdf->tree());
    auto from = nearest->getConstAccessor();
    auto to = band->index->getAccessor();
    uint64_t unmatched = 0;
    for (const auto *leaf : band->leaves)
        for (auto v = leaf->cbeginValueOn(); v; ++v) {
            int32_t t = -1;
            if (!from.probeValue(v.getCoord(), t))
                t = -1;
            if (t < 0)
                unmatched++;
            to.setValueOn(v.getCoord(), t);
        }
    report->unmatched_voxels = unmatched;
    return SKIN_OK;
}

/* ---------------------------------------------------------------- describe */

std::string one_line(std::string s)
{
    for (char &c : s)
        if (c == '\n' || c == '\r' || c == '\t')
            c = ' ';
    return s;
}

/* Metadata as text; doubles and floats with 10 significant digits (str() keeps 6). */
std::string meta_text(const openvdb::Metadata &m)
{
    char buf[64];
    if (const auto *d = dynamic_cast<const openvdb::DoubleMetadata *>(&m)) {
        std::snprintf(buf, sizeof buf, "%.10g", d->value());
        return buf;
    }
    if (const auto *f = dynamic_cast<const openvdb::FloatMetadata *>(&m)) {
        std::snprintf(buf, sizeof buf, "%.8g", double(f->value()));
        return buf;
    }
    return one_line(m.str());
}

skin_result_t append_meta(skin_context_t *ctx, skin_grid_meta_t **meta, int *count, const openvdb::MetaMap &map)
{
    for (auto it = map.beginMeta(); it != map.endMeta(); ++it) {
        skin_result_t rc = skin_grid_meta_append(ctx, meta, count, it->first.c_str(), it->second->typeName().c_str(),
                                                 meta_text(*it->second).c_str());
        if (rc != SKIN_OK)
            return rc;
    }
    return SKIN_OK;
}

template <typename GridT>
bool scalar_range(const openvdb::GridBase::Ptr &base, skin_grid_desc_t *d)
{
    auto grid = openvdb::gridPtrCast<GridT>(base);
    if (!grid)
        return false;
    d->has_background = 1;
    d->background = double(grid->background());
    if (grid->activeVoxelCount() > 0) {
        auto mm = openvdb::tools::minMax(grid->tree());
        d->has_range = 1;
        d->value_min = double(mm.min());
        d->value_max = double(mm.max());
    }
    return true;
}

skin_result_t describe_grid(skin_context_t *ctx, const openvdb::GridBase::Ptr &g, skin_grid_desc_t *d)
{
    std::snprintf(d->name, sizeof d->name, "%s", g->getName().c_str());
    std::snprintf(d->value_type, sizeof d->value_type, "%s", g->valueType().c_str());
    std::snprintf(d->grid_class, sizeof d->grid_class, "%s",
                  openvdb::GridBase::gridClassToString(g->getGridClass()).c_str());
    openvdb::Vec3d vs = g->voxelSize();
    for (int a = 0; a < 3; ++a)
        d->voxel_size[a] = vs[a];
    d->active_voxels = g->activeVoxelCount();
    d->memory_bytes = g->memUsage();
    openvdb::CoordBBox box = g->evalActiveVoxelBoundingBox();
    if (d->active_voxels > 0 && !box.empty()) {
        d->has_bbox = 1;
        openvdb::Vec3d lo = g->indexToWorld(box.min()), hi = g->indexToWorld(box.max());
        for (int a = 0; a < 3; ++a) {
            d->index_min[a] = box.min()[a];
            d->index_max[a] = box.max()[a];
            d->world_min[a] = std::min(lo[a], hi[a]);
            d->world_max[a] = std::max(lo[a], hi[a]);
        }
    }
    if (!scalar_range<FloatGrid>(g, d) && !scalar_range<openvdb::DoubleGrid>(g, d))
        scalar_range<Int32Grid>(g, d);
    return append_meta(ctx, &d->meta, &d->meta_count, *g);
}

} // namespace

/* ---------------------------------------------------------------- bands */

extern "C" skin_result_t skin_vdb_band_build(skin_context_t *ctx, const char *name, const skin_vdb_band_params_t *p,
                                             skin_vdb_band_t **out, skin_vdb_repair_report_t *repair)
{
    *out = nullptr;
    skin_vdb_band *band = nullptr;
    try {
        openvdb::initialize();
        const skin_mesh_t *m = p->mesh;
        const float inv = float(1.0 / p->voxel_size);
        std::vector<Vec3s> points(m->vertex_count);
        for (uint32_t i = 0; i < m->vertex_count; ++i)
            points[i] = Vec3s(m->positions[i].x, m->positions[i].y, m->positions[i].z) * inv;
        std::vector<Vec3I> triangles(m->triangle_count);
        for (uint32_t t = 0; t < m->triangle_count; ++t)
            triangles[t] = Vec3I(m->triangles[3 * t], m->triangles[3 * t + 1], m->triangles[3 * t + 2]);
        triangle_adapter mesh(points, triangles);
        openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(p->voxel_size);
        interrupt_poll poll(ctx);
        band = new skin_vdb_band;
        skin_result_t rc = SKIN_OK;
        if (p->repair) {
            skin_vdb_repair_report_t unused;
            rc = build_repaired(ctx, name, p, mesh, *xform, poll, band, repair ? repair : &unused);
        } else {
            band->index = Int32Grid::create(-1);
            band->sdf = openvdb::tools::meshToVolume<FloatGrid>(
                poll, mesh, *xform, float(p->exterior_voxels), float(p->interior_voxels),
                openvdb::tools::DISABLE_RENORMALIZATION, band->index.get());
            if (skin_context_interrupted(ctx))
                rc = skin_error(ctx, SKIN_ERR_INTERRUPTED, "%s: interrupted", name);
            else
                index_band(band);
        }
        if (rc == SKIN_OK && band->offsets.back() == 0)
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: the mesh gives no voxels at voxel size %g", name,
                            p->voxel_size);
        if (rc != SKIN_OK) {
            delete band;
            return rc;
        }
        band->sdf->setGridClass(openvdb::GRID_LEVEL_SET);
        *out = band;
        return SKIN_OK;
    } catch (const std::bad_alloc &) {
        delete band;
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory in mesh to volume", name);
    } catch (const std::exception &e) {
        delete band;
        return skin_error(ctx, SKIN_ERR_RUNTIME, "%s: mesh to volume: %s", name, e.what());
    } catch (...) {
        delete band;
        return skin_error(ctx, SKIN_ERR_RUNTIME, "%s: mesh to volume failed", name);
    }
}

extern "C" uint64_t skin_vdb_band_voxel_count(const skin_vdb_band_t *band)
{
    return band->offsets.back();
}

extern "C" uint64_t skin_vdb_band_memory(const skin_vdb_band_t *band)
{
    return uint64_t(band->sdf->memUsage()) + (band->index ? uint64_t(band->index->memUsage()) : 0);
}

extern "C" void skin_vdb_band_voxels(const skin_vdb_band_t *band, int32_t *ijk, int32_t *triangle)
{
    const Int32Grid &index = *band->index;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, band->leaves.size()), [&](const tbb::blocked_range<size_t> &r) {
        auto acc = index.getConstAccessor();
        for (size_t l = r.begin(); l != r.end(); ++l) {
            uint64_t n = band->offsets[l];
            for (auto v = band->leaves[l]->cbeginValueOn(); v; ++v, ++n) {
                const Coord c = v.getCoord();
                if (ijk) {
                    ijk[3 * n] = c.x();
                    ijk[3 * n + 1] = c.y();
                    ijk[3 * n + 2] = c.z();
                }
                if (triangle) {
                    int32_t t = -1;
                    triangle[n] = acc.probeValue(c, t) ? t : -1;
                }
            }
        }
    });
}

extern "C" void skin_vdb_band_destroy(skin_vdb_band_t **band)
{
    if (band) {
        delete *band;
        *band = nullptr;
    }
}

/* ---------------------------------------------------------------- sets */

extern "C" skin_result_t skin_vdb_set_create(skin_context_t *ctx, skin_vdb_set_t **set)
{
    *set = nullptr;
    try {
        openvdb::initialize();
        *set = new skin_vdb_set;
        return SKIN_OK;
    }
    SKIN_VDB_CATCH(ctx, SKIN_ERR_RUNTIME, "grids")
}

extern "C" skin_result_t skin_vdb_set_add_sdf(skin_context_t *ctx, skin_vdb_set_t *set, const char *name,
                                              const skin_vdb_band_t *band)
{
    try {
        band->sdf->setName(name);
        set->grids.push_back(band->sdf);
        set->nvdb_bytes.push_back(0);
        return SKIN_OK;
    }
    SKIN_VDB_CATCH(ctx, SKIN_ERR_RUNTIME, name)
}

extern "C" skin_result_t skin_vdb_set_add_values(skin_context_t *ctx, skin_vdb_set_t *set, const char *name,
                                                 const skin_vdb_band_t *band, const float *values, float background)
{
    try {
        FloatGrid::Ptr grid = FloatGrid::create(background);
        grid->setName(name);
        grid->setTransform(band->sdf->transform().copy());
        grid->setGridClass(openvdb::GRID_UNKNOWN);
        grid->tree().topologyUnion(band->sdf->tree());
        std::vector<FloatTree::LeafNodeType *> targets(band->leaves.size());
        for (size_t l = 0; l < band->leaves.size(); ++l)
            targets[l] = grid->tree().probeLeaf(band->leaves[l]->origin());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, band->leaves.size()), [&](const tbb::blocked_range<size_t> &r) {
            for (size_t l = r.begin(); l != r.end(); ++l) {
                uint64_t n = band->offsets[l];
                if (!targets[l])
                    continue; /* a leaf without active voxels */
                for (auto v = band->leaves[l]->cbeginValueOn(); v; ++v, ++n)
                    targets[l]->setValueOnly(v.pos(), values[n]);
            }
        });
        set->grids.push_back(grid);
        set->nvdb_bytes.push_back(0);
        return SKIN_OK;
    }
    SKIN_VDB_CATCH(ctx, SKIN_ERR_RUNTIME, name)
}

extern "C" skin_result_t skin_vdb_set_add_sparse_values(skin_context_t *ctx, skin_vdb_set_t *set, const char *name,
                                                        const skin_vdb_band_t *band, const float *values,
                                                        float background)
{
    skin_result_t rc = skin_vdb_set_add_values(ctx, set, name, band, values, background);
    if (rc != SKIN_OK)
        return rc;
    try {
        FloatGrid &grid = *set->grids.back();
        for (auto leaf = grid.tree().beginLeaf(); leaf; ++leaf)
            for (auto v = leaf->beginValueOn(); v; ++v)
                if (*v == background)
                    v.setValueOff();
        openvdb::tools::pruneInactive(grid.tree());
        return SKIN_OK;
    }
    SKIN_VDB_CATCH(ctx, SKIN_ERR_RUNTIME, name)
}

extern "C" skin_result_t skin_vdb_set_meta_string(skin_context_t *ctx, skin_vdb_set_t *set, const char *key,
                                                  const char *value)
{
    try {
        set->meta.removeMeta(key);
        set->meta.insertMeta(key, openvdb::StringMetadata(value));
        return SKIN_OK;
    }
    SKIN_VDB_CATCH(ctx, SKIN_ERR_RUNTIME, key)
}

extern "C" skin_result_t skin_vdb_set_meta_double(skin_context_t *ctx, skin_vdb_set_t *set, const char *key,
                                                  double value)
{
    try {
        set->meta.removeMeta(key);
        set->meta.insertMeta(key, openvdb::DoubleMetadata(value));
        return SKIN_OK;
    }
    SKIN_VDB_CATCH(ctx, SKIN_ERR_RUNTIME, key)
}

extern "C" int skin_vdb_set_grid_count(const skin_vdb_set_t *set)
{
    return int(set->grids.size());
}

extern "C" void skin_vdb_set_grid_stats(const skin_vdb_set_t *set, int index, skin_vdb_grid_stats_t *stats)
{
    std::memset(stats, 0, sizeof *stats);
    const FloatGrid &g = *set->grids[size_t(index)];
    std::snprintf(stats->name, sizeof stats->name, "%s", g.getName().c_str());
    stats->voxel_size = g.voxelSize()[0];
    stats->active_voxels = g.activeVoxelCount();
    stats->vdb_bytes = g.memUsage();
    stats->nvdb_bytes = set->nvdb_bytes[size_t(index)];
    stats->background = g.background();
    try {
        if (stats->active_voxels > 0) {
            auto mm = openvdb::tools::minMax(g.tree());
            stats->value_min = mm.min();
            stats->value_max = mm.max();
        }
    } catch (...) {
        stats->value_min = stats->value_max = 0.0f; /* figures for a report only */
    }
}

extern "C" skin_result_t skin_vdb_set_write_vdb(skin_context_t *ctx, const skin_vdb_set_t *set, const char *path,
                                                int as_half)
{
    try {
        openvdb::GridPtrVec grids;
        for (const FloatGrid::Ptr &g : set->grids) {
            for (auto it = set->meta.beginMeta(); it != set->meta.endMeta(); ++it) {
                g->removeMeta(it->first);
                g->insertMeta(it->first, *it->second);
            }
            g->setSaveFloatAsHalf(as_half != 0);
            grids.push_back(g);
        }
        openvdb::io::File file(path);
        file.write(grids, set->meta);
        file.close();
        return SKIN_OK;
    }
    SKIN_VDB_CATCH(ctx, SKIN_ERR_IO, path)
}

extern "C" skin_result_t skin_vdb_set_write_nvdb(skin_context_t *ctx, skin_vdb_set_t *set, const char *path)
{
    try {
        std::ofstream os(path, std::ios::out | std::ios::binary | std::ios::trunc);
        if (!os)
            return skin_error(ctx, SKIN_ERR_IO, "%s: cannot open for writing", path);
        /* One segment per grid: only one NanoVDB copy is alive at a time. */
        for (size_t i = 0; i < set->grids.size(); ++i) {
            if (skin_context_interrupted(ctx))
                return skin_error(ctx, SKIN_ERR_INTERRUPTED, "%s: interrupted", path);
            nanovdb::GridHandle<nanovdb::HostBuffer> handle = nanovdb::openToNanoVDB(*set->grids[i]);
            set->nvdb_bytes[i] = handle.size();
            nanovdb::io::writeGrid(os, handle, nanovdb::io::Codec::NONE);
        }
        os.flush();
        if (!os)
            return skin_error(ctx, SKIN_ERR_IO, "%s: write failed (disk full?)", path);
        return SKIN_OK;
    }
    SKIN_VDB_CATCH(ctx, SKIN_ERR_IO, path)
}

extern "C" void skin_vdb_set_destroy(skin_vdb_set_t **set)
{
    if (set) {
        delete *set;
        *set = nullptr;
    }
}

/* ---------------------------------------------------------------- reading a .vdb

OpenVDB trusts the lengths, counts and chunk sizes it reads: a truncated or corrupted file
makes it size strings, loops and buffers by garbage (a 300-byte head of a real file took
10-54 s of allocation before it failed; a blosc chunk stated 290 TB). Before OpenVDB sees a
file, skin_vdb_scan_file (vdb_scan.h) walks all of it with bounds checks, down to each
compressed chunk's size prefix, and refuses it in one line naming the file. */
namespace {

/* A bad_alloc while OpenVDB reads a file the scan passed: under 1 GiB, a size in the file
 * the scan does not model (bad input, exit 2); past that it may be a real shortage. */
skin_result_t vdb_read_bad_alloc(skin_context_t *ctx, const char *path)
{
    std::ifstream probe(path, std::ios::binary | std::ios::ate);
    const std::streamoff size = probe ? std::streamoff(probe.tellg()) : 0;
    if (size >= 0 && size < (std::streamoff(1) << 30))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: corrupt: a size inside it asks for more memory than there is",
                          path);
    return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", path);
}

} // namespace

/* ---------------------------------------------------------------- reading a set back */

extern "C" skin_result_t skin_vdb_set_read(skin_context_t *ctx, const char *path, const char *const *order,
                                           int order_count, skin_vdb_set_t **out, int *as_half)
{
    *out = nullptr;
    if (as_half)
        *as_half = 0;
    skin_vdb_set *set = nullptr;
    try {
        openvdb::initialize();
        if (!std::ifstream(path, std::ios::binary))
            return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: no such file", path);
        skin_result_t scanned = skin_vdb_scan_file(ctx, path);
        if (scanned != SKIN_OK)
            return scanned;
        openvdb::io::File file(path);
        file.open(false);
        openvdb::MetaMap::Ptr meta = file.getMetadata();
        openvdb::GridPtrVecPtr grids = file.getGrids();
        file.close();
        if (grids->empty())
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: holds no grids", path);
        set = new skin_vdb_set;
        set->meta = *meta;
        for (const openvdb::GridBase::Ptr &base : *grids) {
            FloatGrid::Ptr grid = openvdb::gridPtrCast<FloatGrid>(base);
            if (!grid || base->getName().empty()) {
                skin_result_t rc =
                    skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s' is a %s grid; skinvdb edits float grids", path,
                               base->getName().c_str(), base->valueType().c_str());
                delete set;
                return rc;
            }
            if (grid->tree().hasActiveTiles())
                grid->tree().voxelizeActiveTiles();
            set->grids.push_back(grid);
            set->nvdb_bytes.push_back(0);
        }
        auto rank = [&](const FloatGrid::Ptr &g) {
            for (int i = 0; i < order_count; ++i)
                if (g->getName() == order[i])
                    return i;
            return order_count;
        };
        std::stable_sort(set->grids.begin(), set->grids.end(),
                         [&](const FloatGrid::Ptr &a, const FloatGrid::Ptr &b) { return rank(a) < rank(b); });
        if (as_half)
            *as_half = set->grids.front()->saveFloatAsHalf() ? 1 : 0;
        *out = set;
        return SKIN_OK;
    } catch (const std::bad_alloc &) {
        delete set;
        return vdb_read_bad_alloc(ctx, path);
    } catch (const std::exception &e) {
        delete set;
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: not a readable OpenVDB file (%s)", path,
                          one_line(e.what()).c_str());
    } catch (...) {
        delete set;
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: not a readable OpenVDB file", path);
    }
}

extern "C" int skin_vdb_set_find(const skin_vdb_set_t *set, const char *name)
{
    for (size_t i = 0; i < set->grids.size(); ++i)
        if (set->grids[i]->getName() == name)
            return int(i);
    return -1;
}

extern "C" void skin_vdb_set_get_values(const skin_vdb_set_t *set, int index, int32_t *ijk, float *values)
{
    const FloatTree &tree = set->grids[size_t(index)]->tree();
    uint64_t n = 0;
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf)
        for (auto v = leaf->cbeginValueOn(); v; ++v, ++n) {
            values[n] = *v;
            if (ijk) {
                const Coord c = v.getCoord();
                ijk[3 * n] = c.x();
                ijk[3 * n + 1] = c.y();
                ijk[3 * n + 2] = c.z();
            }
        }
}

extern "C" skin_result_t skin_vdb_set_put_values(skin_context_t *ctx, skin_vdb_set_t *set, int index,
                                                 const float *values, float background)
{
    FloatGrid &grid = *set->grids[size_t(index)];
    try {
        FloatTree &tree = grid.tree();
        uint64_t n = 0;
        for (auto leaf = tree.beginLeaf(); leaf; ++leaf)
            for (auto v = leaf->beginValueOn(); v; ++v, ++n)
                v.setValue(values[n]);
        const float old = tree.background();
        for (auto v = tree.beginValueOff(); v; ++v)
            if (*v == old)
                v.setValue(background);
        tree.root().setBackground(background, false);
        return SKIN_OK;
    }
    SKIN_VDB_CATCH(ctx, SKIN_ERR_RUNTIME, grid.getName().c_str())
}

extern "C" skin_result_t skin_vdb_set_add_constant(skin_context_t *ctx, skin_vdb_set_t *set, const char *name,
                                                   int like, float value)
{
    try {
        const FloatGrid &model = *set->grids[size_t(like)];
        FloatGrid::Ptr grid = FloatGrid::create(value);
        grid->setName(name);
        grid->setTransform(model.transform().copy());
        grid->setGridClass(openvdb::GRID_UNKNOWN);
        grid->tree().topologyUnion(model.tree());
        for (auto leaf = grid->tree().beginLeaf(); leaf; ++leaf)
            for (auto v = leaf->beginValueOn(); v; ++v)
                v.setValue(value);
        set->grids.push_back(grid);
        set->nvdb_bytes.push_back(0);
        return SKIN_OK;
    }
    SKIN_VDB_CATCH(ctx, SKIN_ERR_RUNTIME, name)
}

extern "C" int skin_vdb_set_meta_get_double(const skin_vdb_set_t *set, const char *key, double *value)
{
    openvdb::Metadata::ConstPtr m = set->meta[key];
    if (const auto *d = dynamic_cast<const openvdb::DoubleMetadata *>(m.get())) {
        *value = d->value();
        return 1;
    }
    if (const auto *f = dynamic_cast<const openvdb::FloatMetadata *>(m.get())) {
        *value = double(f->value());
        return 1;
    }
    return 0;
}

extern "C" int skin_vdb_set_meta_get_string(const skin_vdb_set_t *set, const char *key, char *buf, size_t size)
{
    openvdb::Metadata::ConstPtr m = set->meta[key];
    const auto *s = dynamic_cast<const openvdb::StringMetadata *>(m.get());
    if (!s)
        return 0;
    std::snprintf(buf, size, "%s", s->value().c_str());
    return 1;
}

extern "C" void skin_vdb_set_meta_remove(skin_vdb_set_t *set, const char *key)
{
    set->meta.removeMeta(key);
    for (const FloatGrid::Ptr &g : set->grids)
        g->removeMeta(key);
}

extern "C" void skin_vdb_set_meta_each(const skin_vdb_set_t *set, skin_vdb_meta_visit_fn visit, void *user)
{
    for (auto it = set->meta.beginMeta(); it != set->meta.endMeta(); ++it) {
        double number = 0.0;
        if (skin_vdb_set_meta_get_double(set, it->first.c_str(), &number))
            visit(it->first.c_str(), &number, nullptr, user);
        else if (const auto *s = dynamic_cast<const openvdb::StringMetadata *>(it->second.get()))
            visit(it->first.c_str(), nullptr, s->value().c_str(), user);
    }
}

/* ---------------------------------------------------------------- describe */

namespace {

skin_result_t describe_file(skin_context_t *ctx, const char *path, skin_grid_file_t *desc)
{
    try {
        openvdb::initialize();
        skin_result_t scanned = skin_vdb_scan_file(ctx, path);
        if (scanned != SKIN_OK)
            return scanned;
        openvdb::io::File file(path);
        file.open(false);
        desc->format = SKIN_GRID_FORMAT_VDB;
        std::snprintf(desc->version, sizeof desc->version, "OpenVDB %s", file.version().c_str());
        std::ifstream probe(path, std::ios::binary | std::ios::ate);
        desc->file_bytes = probe ? uint64_t(probe.tellg()) : 0;
        openvdb::MetaMap::Ptr meta = file.getMetadata();
        openvdb::GridPtrVecPtr grids = file.getGrids();
        file.close();
        skin_result_t rc = append_meta(ctx, &desc->meta, &desc->meta_count, *meta);
        if (rc != SKIN_OK || grids->empty())
            return rc;
        desc->grids = static_cast<skin_grid_desc_t *>(std::calloc(grids->size(), sizeof *desc->grids));
        if (!desc->grids)
            return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", path);
        for (size_t i = 0; i < grids->size() && rc == SKIN_OK; ++i) {
            desc->grid_count = int(i + 1);
            rc = describe_grid(ctx, (*grids)[i], &desc->grids[i]);
        }
        return rc;
    }
    catch (const std::bad_alloc &) {
        return vdb_read_bad_alloc(ctx, path);
    }
    catch (const std::exception &e) {
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %s", path, e.what());
    }
    catch (...) {
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: unknown OpenVDB error", path);
    }
}

} // namespace

extern "C" skin_result_t skin_vdb_describe(skin_context_t *ctx, const char *path, skin_grid_file_t *desc)
{
    std::memset(desc, 0, sizeof *desc);
    skin_result_t rc = describe_file(ctx, path, desc);
    if (rc != SKIN_OK)
        skin_grid_file_destroy(desc);
    return rc;
}
