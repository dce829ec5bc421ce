/*
 * mesh_internal.h — what the mesh module's files share (private to src/host/): double
 * precision geometry helpers, allocation of a mesh, and the normals pass.
 */
#ifndef SKIN_HOST_MESH_INTERNAL_H
#define SKIN_HOST_MESH_INTERNAL_H

#include <math.h>

#include "skin/mesh.h"

typedef struct mesh_dvec {
    double x, y, z;
} mesh_dvec_t;

static inline mesh_dvec_t mesh_dsub(skin_vec3_t a, skin_vec3_t b)
{
    mesh_dvec_t r = {(double)a.x - b.x, (double)a.y - b.y, (double)a.z - b.z};
    return r;
}

static inline mesh_dvec_t mesh_dcross(mesh_dvec_t a, mesh_dvec_t b)
{
    mesh_dvec_t r = {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
    return r;
}

static inline double mesh_ddot(mesh_dvec_t a, mesh_dvec_t b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

static inline double mesh_dlength(mesh_dvec_t a) { return sqrt(mesh_ddot(a, a)); }

/* Twice the area of a triangle, as a vector along its normal. */
static inline mesh_dvec_t mesh_triangle_cross(const skin_vec3_t *p, const uint32_t *t)
{
    return mesh_dcross(mesh_dsub(p[t[1]], p[t[0]]), mesh_dsub(p[t[2]], p[t[0]]));
}

static inline double mesh_longest_edge(const skin_vec3_t *p, const uint32_t *t)
{
    double a = mesh_dlength(mesh_dsub(p[t[1]], p[t[0]])), b = mesh_dlength(mesh_dsub(p[t[2]], p[t[1]])),
           c = mesh_dlength(mesh_dsub(p[t[0]], p[t[2]]));
    return fmax(a, fmax(b, c));
}

/* A triangle the offset turned over: its facing reversed, or one of its edges points backwards. */
static inline int mesh_triangle_folded(const skin_vec3_t *before, const skin_vec3_t *after, const uint32_t *t)
{
    if (mesh_ddot(mesh_triangle_cross(before, t), mesh_triangle_cross(after, t)) <= 0.0)
        return 1;
    for (int k = 0; k < 3; k++) {
        uint32_t a = t[k], b = t[(k + 1) % 3];
        if (mesh_ddot(mesh_dsub(before[b], before[a]), mesh_dsub(after[b], after[a])) <= 0.0)
            return 1;
    }
    return 0;
}

static inline void mesh_bounds(const skin_vec3_t *p, uint32_t n, skin_vec3_t *lo, skin_vec3_t *hi)
{
    *lo = *hi = n ? p[0] : skin_vec3(0.0f, 0.0f, 0.0f);
    for (uint32_t i = 1; i < n; i++) {
        *lo = skin_vec3(fminf(lo->x, p[i].x), fminf(lo->y, p[i].y), fminf(lo->z, p[i].z));
        *hi = skin_vec3(fmaxf(hi->x, p[i].x), fmaxf(hi->y, p[i].y), fmaxf(hi->z, p[i].z));
    }
}

/* Allocate every array of `m` for the given counts (arrays uninitialised). */
skin_result_t skin_mesh_internal_allocate(skin_context_t *ctx, const char *name, skin_mesh_t *m, uint32_t vertices,
                                          uint32_t triangles);

/* Vertex normals (angle-weighted) and per-corner shading normals with creases. */
skin_result_t skin_mesh_internal_normals(skin_context_t *ctx, const char *name, skin_mesh_t *m);

#endif
