/*
 * mesh.h — skin meshes: loading, welding, watertightness, the inner offset surface.
 *
 * The skin surface is a closed triangle mesh with texture coordinates (SPEC §4).
 * skin_mesh_load() reads OBJ, PLY or OFF through OpenMesh, triangulates polygons and
 * welds vertices that sit at the same position (files split a vertex wherever its UV
 * jumps, at seams; the bundled head does), so the mesh is one connected surface:
 * positions and normals live on welded vertices, UVs live on triangle corners (three
 * per triangle), and a seam vertex keeps both of its UVs. Loading validates everything
 * and either repairs with a stated repair (the report) or fails with one message
 * naming the file; skin_mesh_check_closed() then decides whether an open surface is
 * acceptable (`--allow-open`). skin_mesh_offset() makes the inner surface (the
 * epidermis/dermis boundary, SPEC §5.2): every welded vertex moved inwards along its
 * normal by t; same topology and UVs, and no cracks at UV seams because the seam's
 * two sides share one vertex.
 *
 * Units: positions in scene units, as the file stores them; the caller converts
 * millimetres (t) to scene units with the scene's unit_mm before offsetting. UVs are
 * the file's (u, v) unchanged: values outside [0, 1] are allowed (textures wrap), and
 * OBJ's v points up the image.
 *
 * Invariants of a loaded mesh: every position and UV is finite; no triangle has zero
 * area; every vertex is used by some triangle; triangles are consistently oriented
 * (counter-clockwise seen from outside, so the signed volume of each connected shell
 * is positive); normals are unit length (angle-weighted, Thürmer & Wüthrich 1998),
 * pointing out.
 *
 * Ownership: a skin_mesh_t owns its arrays; skin_mesh_destroy() frees them, accepts
 * NULL or a zeroed mesh, and zeroes the struct. Meshes are read-only after load.
 * The inline helpers at the end only read a mesh and may run per sample.
 */
#ifndef SKIN_MESH_H
#define SKIN_MESH_H

#include <stddef.h>
#include <stdint.h>

#include "skin/context.h"
#include "skin/vecmath.h"

SKIN_EXTERN_C_BEGIN

/* Faces meeting at more than this angle (cos 60°) form a crease for shading normals. */
#define SKIN_MESH_CREASE_COS 0.5
/* The inner offset moves a vertex at most this many times the distance (sharp corners). */
#define SKIN_MESH_OFFSET_MAX_SCALE 3.0f
/* ... and only where some face leans more than acos(0.95) = 18° from the vertex normal. */
#define SKIN_MESH_OFFSET_SMOOTH_COS 0.95

/* Texture coordinates of one triangle corner. */
typedef struct skin_uv {
    float u, v;
} skin_uv_t;

typedef struct skin_mesh {
    uint32_t vertex_count;       /* welded vertices */
    uint32_t triangle_count;
    skin_vec3_t *positions;      /* [vertex_count], scene units */
    skin_vec3_t *normals;        /* [vertex_count], unit, outward, angle-weighted (offsets) */
    skin_vec3_t *corner_normals; /* [3 * triangle_count], unit shading normals per corner: the
                                    angle-weighted faces within SKIN_MESH_CREASE_COS of the
                                    corner's face (sharp edges stay sharp) */
    uint32_t *triangles;         /* [3 * triangle_count], welded vertex indices, CCW from outside */
    skin_uv_t *uvs;              /* [3 * triangle_count], per corner; all zero if has_uvs == 0 */
    int has_uvs;                 /* 0 only when loaded with SKIN_MESH_ALLOW_NO_UVS from a file without */
    skin_vec3_t bbox_min;        /* scene units */
    skin_vec3_t bbox_max;
    uint32_t boundary_edges;     /* edges used by exactly one triangle (0 when closed) */
    uint32_t nonmanifold_edges;  /* edges used by more than two triangles */
} skin_mesh_t;

/* What loading found and repaired; the caller prints skin_mesh_report_format(). */
typedef struct skin_mesh_report {
    uint32_t file_vertices;         /* vertices as the file (or caller) lists them */
    uint32_t file_triangles;        /* triangles after triangulating the file's polygons */
    uint32_t merged_vertices;       /* vertices welded into another at the same position */
    uint32_t dropped_faces;         /* polygons OpenMesh drops: a vertex listed twice, or under 3 */
    uint32_t degenerate_triangles;  /* zero-area triangles (flat within weld_tolerance) removed */
    uint32_t unused_vertices;       /* vertices no remaining triangle uses, removed */
    uint32_t flipped_triangles;     /* triangles reversed: inconsistent or inward orientation */
    uint32_t flipped_shells;        /* connected shells reversed because their volume was negative */
    uint32_t shells;                /* connected components (through manifold edges) */
    double weld_tolerance;          /* scene units: 1e-6 x bounding-box diagonal */
    double seconds;                 /* wall time of the whole load */
} skin_mesh_report_t;

typedef enum skin_mesh_flags {
    SKIN_MESH_DEFAULT = 0,
    SKIN_MESH_ALLOW_NO_UVS = 1 << 0  /* a file without texture coordinates is no error */
} skin_mesh_flags_t;

/*
 * Load `path` (OBJ, PLY or OFF). Errors, each one message naming the file:
 * SKIN_ERR_NOT_FOUND (cannot open), SKIN_ERR_BAD_INPUT (unreadable, malformed,
 * "no triangles", "has no texture coordinates", non-finite positions or UVs, all
 * triangles degenerate, not orientable), SKIN_ERR_NOMEM. `report` may be NULL.
 * On failure *mesh is zeroed.
 */
skin_result_t skin_mesh_load(skin_context_t *ctx, const char *path, unsigned flags, skin_mesh_t *mesh,
                             skin_mesh_report_t *report);

/*
 * The same checks and repairs for a triangle soup in memory (procedural meshes, tests):
 * `positions` holds 3 floats per vertex, `corners` 3 vertex indices per triangle,
 * `uvs` 2 floats per corner or NULL. `name` stands in for a file name in messages.
 */
skin_result_t skin_mesh_build(skin_context_t *ctx, const char *name, const float *positions, uint32_t vertex_count,
                              const uint32_t *corners, const float *uvs, uint32_t triangle_count, unsigned flags,
                              skin_mesh_t *mesh, skin_mesh_report_t *report);

/*
 * SKIN_OK when the mesh is closed (no boundary and no non-manifold edges) or when
 * allow_open is non-zero; otherwise SKIN_ERR_BAD_INPUT with
 * "<name>: not closed: N boundary edges, M non-manifold edges (use --allow-open ...)".
 */
skin_result_t skin_mesh_check_closed(skin_context_t *ctx, const char *name, const skin_mesh_t *mesh, int allow_open);

/*
 * The inner surface: each welded vertex moved by -distance × s along its normal (distance
 * in scene units; negative moves outwards), where s = 1 / min over its faces of
 * (n_vertex · n_face), clamped to [1, SKIN_MESH_OFFSET_MAX_SCALE], at sharp vertices
 * (a face leaning more than 18° from the normal) so every face plane there moves by the
 * full distance ("even thickness": a box corner moves sqrt(3) × distance); s = 1 elsewhere. Topology, UVs and edge counts are copied,
 * normals and bounding box recomputed. `folded` (may be NULL) receives the number of
 * triangles the offset turned over (facing reversed, or an edge pointing backwards):
 * there it exceeded the local radius of curvature. SKIN_ERR_BAD_VALUE for a non-finite
 * distance.
 */
skin_result_t skin_mesh_offset(skin_context_t *ctx, const skin_mesh_t *mesh, float distance, skin_mesh_t *inner,
                               uint32_t *folded);

void skin_mesh_destroy(skin_mesh_t *mesh);

/*
 * How tightly the surface curves: per triangle edge, the radius over which the vertex
 * normals at its ends turn by their angle (length / angle: R exactly on a sphere's
 * vertices), and of those the `quantile` (0..1, by count; 0.5 the median, 0.05 the most
 * curved places). Scene units; INFINITY for a flat mesh. Errors: SKIN_ERR_NOMEM.
 */
skin_result_t skin_mesh_curvature_radius(skin_context_t *ctx, const skin_mesh_t *mesh, double quantile,
                                         double *radius);

/*
 * One line stating the repairs in `report` ("<name>: repaired: ...") into buf; returns
 * how many kinds of repair it names (0: nothing was repaired, buf holds "").
 */
int skin_mesh_report_format(const skin_mesh_report_t *report, const char *name, char *buf, size_t size);

/* ---------------------------------------------------------------- per-sample helpers */

/*
 * UV at barycentric (b1, b2) of triangle `tri`: (1 - b1 - b2) weights corner 0, b1
 * corner 1, b2 corner 2 (Embree's hit.u, hit.v convention).
 */
SKIN_DEVICE skin_uv_t skin_mesh_uv_at(const skin_mesh_t *mesh, uint32_t tri, float b1, float b2)
{
    const skin_uv_t *c = mesh->uvs + 3u * tri;
    float b0 = 1.0f - b1 - b2;
    skin_uv_t r;
    r.u = b0 * c[0].u + b1 * c[1].u + b2 * c[2].u;
    r.v = b0 * c[0].v + b1 * c[1].v + b2 * c[2].v;
    return r;
}

/*
 * Closest point to p on triangle `tri`, with its barycentrics (b1, b2) as above
 * (Ericson, Real-Time Collision Detection §5.1.5: Voronoi regions of vertices, edges,
 * face). For a hit point on the triangle this is the point itself.
 */
SKIN_DEVICE skin_vec3_t skin_mesh_closest_point(const skin_mesh_t *mesh, uint32_t tri, skin_vec3_t p, float *b1,
                                                float *b2)
{
    const uint32_t *t = mesh->triangles + 3u * tri;
    skin_vec3_t a = mesh->positions[t[0]], b = mesh->positions[t[1]], c = mesh->positions[t[2]];
    skin_vec3_t ab = skin_vec3_sub(b, a), ac = skin_vec3_sub(c, a), ap = skin_vec3_sub(p, a);
    float d1 = skin_vec3_dot(ab, ap), d2 = skin_vec3_dot(ac, ap);
    if (d1 <= 0.0f && d2 <= 0.0f) { /* vertex a */
        *b1 = 0.0f;
        *b2 = 0.0f;
        return a;
    }
    skin_vec3_t bp = skin_vec3_sub(p, b);
    float d3 = skin_vec3_dot(ab, bp), d4 = skin_vec3_dot(ac, bp);
    if (d3 >= 0.0f && d4 <= d3) { /* vertex b */
        *b1 = 1.0f;
        *b2 = 0.0f;
        return b;
    }
    float vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0f && d1 >= 0.0f && d3 <= 0.0f) { /* edge ab */
        float w = d1 / (d1 - d3);
        *b1 = w;
        *b2 = 0.0f;
        return skin_vec3_madd(a, ab, w);
    }
    skin_vec3_t cp = skin_vec3_sub(p, c);
    float d5 = skin_vec3_dot(ab, cp), d6 = skin_vec3_dot(ac, cp);
    if (d6 >= 0.0f && d5 <= d6) { /* vertex c */
        *b1 = 0.0f;
        *b2 = 1.0f;
        return c;
    }
    float vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0f && d2 >= 0.0f && d6 <= 0.0f) { /* edge ac */
        float w = d2 / (d2 - d6);
        *b1 = 0.0f;
        *b2 = w;
        return skin_vec3_madd(a, ac, w);
    }
    float va = d3 * d6 - d5 * d4;
    if (va <= 0.0f && (d4 - d3) >= 0.0f && (d5 - d6) >= 0.0f) { /* edge bc */
        float w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        *b1 = 1.0f - w;
        *b2 = w;
        return skin_vec3_madd(b, skin_vec3_sub(c, b), w);
    }
    float denom = 1.0f / (va + vb + vc); /* inside the face */
    float v = vb * denom, w = vc * denom;
    *b1 = v;
        *b2 = w;
    return skin_vec3_add(a, skin_vec3_add(skin_vec3_scale(ab, v), skin_vec3_scale(ac, w)));
}

SKIN_EXTERN_C_END

#endif
