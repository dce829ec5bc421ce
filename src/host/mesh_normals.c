/*
 * mesh_normals.c — normals and the inner offset surface of skin meshes (see mesh.h):
 * angle-weighted vertex normals (Thürmer & Wüthrich 1998) for offsetting, per-corner
 * shading normals that keep creases sharper than 60°, and the offset that moves every
 * welded vertex inwards (even thickness at sharp vertices), so the inner surface has no
 * cracks at UV seams. Units: scene units.
 */
#include <stdlib.h>
#include <string.h>

#include "host/mesh_internal.h"

/* ---------------------------------------------------------------- normals */

/* The angle between two edge vectors, robust for small and near-straight angles. */
static double mesh_angle(mesh_dvec_t a, mesh_dvec_t b)
{
    return atan2(mesh_dlength(mesh_dcross(a, b)), mesh_ddot(a, b));
}

/* Which triangles use each vertex: CSR offsets [V + 1] and triangle ids [3T]. */
typedef struct mesh_adjacency {
    uint32_t *offset;
    uint32_t *triangle;
} mesh_adjacency_t;

static int mesh_adjacency_build(const skin_mesh_t *m, mesh_adjacency_t *adj)
{
    adj->offset = calloc((size_t)m->vertex_count + 1, sizeof *adj->offset);
    adj->triangle = malloc(3u * (size_t)m->triangle_count * sizeof *adj->triangle + 1);
    uint32_t *fill = calloc((size_t)m->vertex_count + 1, sizeof *fill);
    if (!adj->offset || !adj->triangle || !fill) {
        free(fill);
        return 0;
    }
    for (uint32_t i = 0; i < 3u * m->triangle_count; i++)
        adj->offset[m->triangles[i] + 1]++;
    for (uint32_t v = 0; v < m->vertex_count; v++)
        adj->offset[v + 1] += adj->offset[v];
    for (uint32_t i = 0; i < 3u * m->triangle_count; i++) {
        uint32_t v = m->triangles[i];
        adj->triangle[adj->offset[v] + fill[v]++] = i / 3u;
    }
    free(fill);
    return 1;
}

static void mesh_adjacency_free(mesh_adjacency_t *adj)
{
    free(adj->offset);
    free(adj->triangle);
}

/* Unit normal of triangle t (zero for a degenerate one). */
static mesh_dvec_t mesh_face_normal(const skin_mesh_t *m, uint32_t t)
{
    mesh_dvec_t n = mesh_triangle_cross(m->positions, m->triangles + 3u * t);
    double len = mesh_dlength(n);
    mesh_dvec_t zero = {0.0, 0.0, 0.0};
    if (len <= 0.0)
        return zero;
    mesh_dvec_t u = {n.x / len, n.y / len, n.z / len};
    return u;
}

/* Interior angle of triangle t at its corner that is vertex v. */
static double mesh_corner_angle(const skin_mesh_t *m, uint32_t t, uint32_t v)
{
    const uint32_t *tri = m->triangles + 3u * t;
    int k = tri[0] == v ? 0 : tri[1] == v ? 1 : 2;
    skin_vec3_t p = m->positions[tri[k]];
    return mesh_angle(mesh_dsub(m->positions[tri[(k + 1) % 3]], p), mesh_dsub(m->positions[tri[(k + 2) % 3]], p));
}

static skin_vec3_t mesh_unit(mesh_dvec_t s)
{
    double len = mesh_dlength(s);
    double inv = len > 0.0 ? 1.0 / len : 0.0;
    return skin_vec3((float)(s.x * inv), (float)(s.y * inv), (float)(s.z * inv));
}

/*
 * Angle-weighted unit vertex normals (a vertex whose faces cancel exactly keeps a zero
 * normal), and per-corner shading normals that average only the faces within
 * SKIN_MESH_CREASE_COS of the corner's own face, so a box keeps flat faces and sharp
 * edges while a scanned head stays smooth.
 */
skin_result_t skin_mesh_internal_normals(skin_context_t *ctx, const char *name, skin_mesh_t *m)
{
    mesh_adjacency_t adj = {NULL, NULL};
    if (!mesh_adjacency_build(m, &adj)) {
        mesh_adjacency_free(&adj);
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory while computing normals", name);
    }
    for (uint32_t v = 0; v < m->vertex_count; v++) {
        mesh_dvec_t s = {0.0, 0.0, 0.0};
        for (uint32_t i = adj.offset[v]; i < adj.offset[v + 1]; i++) {
            uint32_t t = adj.triangle[i];
            mesh_dvec_t n = mesh_face_normal(m, t);
            double w = mesh_corner_angle(m, t, v);
            s.x += w * n.x, s.y += w * n.y, s.z += w * n.z;
        }
        m->normals[v] = mesh_unit(s);
    }
    for (uint32_t t = 0; t < m->triangle_count; t++) {
        mesh_dvec_t own = mesh_face_normal(m, t);
        for (int k = 0; k < 3; k++) {
            uint32_t v = m->triangles[3u * t + k];
            mesh_dvec_t s = {0.0, 0.0, 0.0};
            for (uint32_t i = adj.offset[v]; i < adj.offset[v + 1]; i++) {
                uint32_t t2 = adj.triangle[i];
                mesh_dvec_t n = mesh_face_normal(m, t2);
                if (mesh_ddot(n, own) < SKIN_MESH_CREASE_COS)
                    continue;
                double w = mesh_corner_angle(m, t2, v);
                s.x += w * n.x, s.y += w * n.y, s.z += w * n.z;
            }
            m->corner_normals[3u * t + k] = mesh_unit(s);
        }
    }
    mesh_adjacency_free(&adj);
    return SKIN_OK;
}

/* Per vertex, how far to move along the normal so every incident face plane moves by
 * one unit: 1 / min over faces of (n_v . n_f), clamped to [1, SKIN_MESH_OFFSET_MAX_SCALE]
 * (a box corner moves sqrt(3) units). Vertices whose faces all lie within
 * SKIN_MESH_OFFSET_SMOOTH_COS of their normal (tessellated smooth surfaces) move 1. */
static int mesh_offset_scales(const skin_mesh_t *m, float *scale)
{
    mesh_adjacency_t adj = {NULL, NULL};
    if (!mesh_adjacency_build(m, &adj)) {
        mesh_adjacency_free(&adj);
        return 0;
    }
    for (uint32_t v = 0; v < m->vertex_count; v++) {
        double lowest = 1.0;
        mesh_dvec_t nv = {m->normals[v].x, m->normals[v].y, m->normals[v].z};
        for (uint32_t i = adj.offset[v]; i < adj.offset[v + 1]; i++)
            lowest = fmin(lowest, mesh_ddot(nv, mesh_face_normal(m, adj.triangle[i])));
        if (lowest >= SKIN_MESH_OFFSET_SMOOTH_COS)
            scale[v] = 1.0f; /* a smooth vertex: moving exactly `distance` along the normal is right */
        else
            scale[v] = lowest > 1.0 / SKIN_MESH_OFFSET_MAX_SCALE ? (float)(1.0 / lowest) : SKIN_MESH_OFFSET_MAX_SCALE;
    }
    mesh_adjacency_free(&adj);
    return 1;
}

skin_result_t skin_mesh_offset(skin_context_t *ctx, const skin_mesh_t *mesh, float distance, skin_mesh_t *inner,
                               uint32_t *folded)
{
    memset(inner, 0, sizeof *inner);
    if (folded)
        *folded = 0;
    if (!isfinite(distance))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "offset: distance %g is not finite", (double)distance);
    skin_result_t rc = skin_mesh_internal_allocate(ctx, "offset", inner, mesh->vertex_count, mesh->triangle_count);
    if (rc != SKIN_OK) {
        skin_mesh_destroy(inner);
        return rc;
    }
    memcpy(inner->triangles, mesh->triangles, 3u * (size_t)mesh->triangle_count * sizeof *inner->triangles);
    memcpy(inner->uvs, mesh->uvs, 3u * (size_t)mesh->triangle_count * sizeof *inner->uvs);
    float *scale = malloc((size_t)mesh->vertex_count * sizeof *scale + 1);
    if (!scale || !mesh_offset_scales(mesh, scale)) {
        free(scale);
        skin_mesh_destroy(inner);
        return skin_error(ctx, SKIN_ERR_NOMEM, "offset: out of memory");
    }
    for (uint32_t v = 0; v < mesh->vertex_count; v++)
        inner->positions[v] = skin_vec3_madd(mesh->positions[v], mesh->normals[v], -distance * scale[v]);
    free(scale);
    inner->has_uvs = mesh->has_uvs;
    inner->boundary_edges = mesh->boundary_edges;
    inner->nonmanifold_edges = mesh->nonmanifold_edges;
    mesh_bounds(inner->positions, inner->vertex_count, &inner->bbox_min, &inner->bbox_max);
    rc = skin_mesh_internal_normals(ctx, "offset", inner);
    if (rc != SKIN_OK) {
        skin_mesh_destroy(inner);
        return rc;
    }
    for (uint32_t t = 0; folded && t < mesh->triangle_count; t++)
        *folded += (uint32_t)mesh_triangle_folded(mesh->positions, inner->positions, mesh->triangles + 3u * t);
    return SKIN_OK;
}
