/*
 * openmesh_load.cpp — OpenMesh reads a mesh file; we copy it out as a triangle soup.
 *
 * The mesh is a PolyMesh so that polygons arrive whole; each face is fan-triangulated
 * here from its first halfedge. OpenMesh keeps per-corner texture coordinates on
 * halfedges (the halfedge pointing at a corner carries that corner's UV), which is how
 * an OBJ's `f v/vt` seams survive; per-vertex texcoords keep only the last value read
 * for a vertex, so they are used only when the file has no per-face ones
 * (DEPENDENCIES.md). Every exception stops at the extern "C" boundary and becomes a
 * result code plus its what() text (SPEC STYLE "Errors").
 */
/* OpenMesh's VectorT leaves its storage uninitialised on purpose; gcc's optimiser then
 * warns inside the library's property containers, which -Werror would make fatal. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "adapters/openmesh_load.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <new>
#include <vector>

namespace {

typedef OpenMesh::PolyMesh_ArrayKernelT<> skin_om_mesh;

/* OpenMesh writes its complaints to stderr; the user gets our one-line error instead. */
class skin_om_quiet {
  public:
    skin_om_quiet()
        : log_(::omlog().is_enabled()), out_(::omout().is_enabled()),
          err_(::omerr().is_enabled())
    {
        ::omlog().disable();
        ::omout().disable();
        ::omerr().disable();
    }
    ~skin_om_quiet()
    {
        if (log_)
            ::omlog().enable();
        if (out_)
            ::omout().enable();
        if (err_)
            ::omerr().enable();
    }
    skin_om_quiet(const skin_om_quiet &) = delete;
    skin_om_quiet &operator=(const skin_om_quiet &) = delete;

  private:
    bool log_, out_, err_;
};

template <typename T> T *skin_om_copy(const std::vector<T> &v)
{
    T *p = static_cast<T *>(std::malloc(v.size() * sizeof(T) + 1));
    if (!p)
        throw std::bad_alloc();
    if (!v.empty())
        std::memcpy(p, v.data(), v.size() * sizeof(T));
    return p;
}

skin_result_t skin_om_convert(skin_context_t *ctx, const char *path, const skin_om_mesh &mesh,
                              skin_openmesh_uv_source_t uv_source, skin_openmesh_soup_t *soup)
{
    const size_t limit = std::numeric_limits<uint32_t>::max() / 4;
    if (mesh.n_vertices() > limit || mesh.n_faces() > limit)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: too many vertices or faces (%zu, %zu)", path,
                          static_cast<size_t>(mesh.n_vertices()), static_cast<size_t>(mesh.n_faces()));

    std::vector<float> positions;
    positions.reserve(3 * mesh.n_vertices());
    for (skin_om_mesh::VertexHandle vh : mesh.vertices()) {
        const skin_om_mesh::Point &p = mesh.point(vh);
        positions.insert(positions.end(), {p[0], p[1], p[2]});
    }

    std::vector<uint32_t> corners;
    std::vector<float> uvs;
    std::vector<skin_om_mesh::HalfedgeHandle> ring;
    for (skin_om_mesh::FaceHandle fh : mesh.faces()) {
        ring.clear();
        for (skin_om_mesh::HalfedgeHandle heh : mesh.fh_range(fh))
            ring.push_back(heh);
        for (size_t k = 1; k + 1 < ring.size(); ++k) {
            const skin_om_mesh::HalfedgeHandle tri[3] = {ring[0], ring[k], ring[k + 1]};
            for (const skin_om_mesh::HalfedgeHandle &heh : tri) {
                skin_om_mesh::VertexHandle vh = mesh.to_vertex_handle(heh);
                corners.push_back(static_cast<uint32_t>(vh.idx()));
                if (uv_source == SKIN_OPENMESH_UV_CORNER) {
                    const skin_om_mesh::TexCoord2D &t = mesh.texcoord2D(heh);
                    uvs.insert(uvs.end(), {t[0], t[1]});
                } else if (uv_source == SKIN_OPENMESH_UV_VERTEX) {
                    const skin_om_mesh::TexCoord2D &t = mesh.texcoord2D(vh);
                    uvs.insert(uvs.end(), {t[0], t[1]});
                }
            }
        }
    }
    if (corners.size() / 3 > limit)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: too many triangles (%zu)", path, corners.size() / 3);

    soup->positions = skin_om_copy(positions);
    soup->corners = skin_om_copy(corners);
    soup->uvs = uv_source == SKIN_OPENMESH_UV_NONE ? nullptr : skin_om_copy(uvs);
    soup->vertex_count = static_cast<uint32_t>(mesh.n_vertices());
    soup->triangle_count = static_cast<uint32_t>(corners.size() / 3);
    soup->face_count = static_cast<uint32_t>(mesh.n_faces());
    soup->uv_source = uv_source;
    return SKIN_OK;
}

skin_result_t skin_om_load(skin_context_t *ctx, const char *path, skin_openmesh_soup_t *soup)
{
    skin_om_mesh mesh;
    mesh.request_vertex_texcoords2D();
    mesh.request_halfedge_texcoords2D();
    OpenMesh::IO::Options options = OpenMesh::IO::Options::VertexTexCoord | OpenMesh::IO::Options::FaceTexCoord;
    bool ok;
    {
        skin_om_quiet quiet;
        ok = OpenMesh::IO::read_mesh(mesh, path, options);
    }
    if (!ok)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: cannot be read as a mesh (OBJ, PLY or OFF expected)", path);

    skin_openmesh_uv_source_t uv_source = SKIN_OPENMESH_UV_NONE;
    if (options.face_has_texcoord())
        uv_source = SKIN_OPENMESH_UV_CORNER;
    else if (options.vertex_has_texcoord())
        uv_source = SKIN_OPENMESH_UV_VERTEX;
    return skin_om_convert(ctx, path, mesh, uv_source, soup);
}

} /* namespace */

extern "C" skin_result_t skin_openmesh_load(skin_context_t *ctx, const char *path, skin_openmesh_soup_t *soup)
{
    std::memset(soup, 0, sizeof *soup);
    skin_result_t rc;
    try {
        rc = skin_om_load(ctx, path, soup);
    } catch (const std::bad_alloc &) {
        rc = skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory while reading the mesh", path);
    } catch (const std::exception &e) {
        rc = skin_error(ctx, SKIN_ERR_RUNTIME, "%s: OpenMesh failed: %s", path, e.what());
    } catch (...) {
        rc = skin_error(ctx, SKIN_ERR_RUNTIME, "%s: OpenMesh failed with an unknown exception", path);
    }
    if (rc != SKIN_OK)
        skin_openmesh_soup_free(soup);
    return rc;
}

extern "C" void skin_openmesh_soup_free(skin_openmesh_soup_t *soup)
{
    if (!soup)
        return;
    std::free(soup->positions);
    std::free(soup->corners);
    std::free(soup->uvs);
    std::memset(soup, 0, sizeof *soup);
}
