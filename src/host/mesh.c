/*
 * mesh.c — a skin mesh from a file or a triangle soup: checks, welding, orientation,
 * watertightness, angle-weighted normals and the inner offset surface (see mesh.h).
 *
 * The steps of a build, in order:
 *   1. validate: triangles exist, UVs exist (unless allowed), positions and UVs finite,
 *      indices in range;
 *   2. weld: a vertex merges into an earlier one within tol = 1e-6 x the bounding-box
 *      diagonal, found through a hash grid of cells tol wide (so a match lies in one of
 *      the 27 cells around a point): O(n) expected, deterministic in file order;
 *   3. drop triangles that welding made degenerate (two corners on one vertex) or that
 *      are flat within tol (height over the longest edge <= tol), then vertices no
 *      triangle uses;
 *   4. edges: every triangle edge keyed by its two welded vertices and sorted; an edge
 *      used once is a boundary edge, more than twice non-manifold, exactly twice joins
 *      two triangles;
 *   5. orientation: a breadth-first walk over joined triangles makes each shell
 *      (component) consistent with its first triangle (or reports it non-orientable),
 *      then reverses every shell whose signed volume, sum of a.(b x c) about the
 *      bounding-box centre, is negative: outward normals. For an open shell the
 *      volume is only a heuristic, which is right for a head open at the neck;
 *   6. normals: each triangle's unit normal weighted by its angle at the corner
 *      (Thürmer & Wüthrich 1998), so normals do not depend on how a surface is split
 *      into triangles.
 * Lengths are scene units throughout; sums of products run in double.
 */
#define _POSIX_C_SOURCE 200809L
#include "skin/mesh.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "adapters/openmesh_load.h"
#include "host/mesh_scan.h"
#include "skin/rng.h"

#define MESH_NONE UINT32_MAX
#define MESH_MAX_COUNT (UINT32_MAX / 4u)

#include "host/mesh_internal.h"

/* ---------------------------------------------------------------- welding */

typedef struct weld_cell {
    int32_t x, y, z; /* grid cell, in units of the tolerance from the box corner */
    uint32_t head;   /* first welded vertex in this cell (MESH_NONE: empty slot) */
} weld_cell_t;

typedef struct weld_grid {
    weld_cell_t *cells; /* open addressing, linear probing, power-of-two size */
    uint64_t mask;
    uint32_t *next;     /* next welded vertex in the same cell */
} weld_grid_t;

static uint64_t weld_slot(const weld_grid_t *g, int32_t x, int32_t y, int32_t z)
{
    uint64_t key = (uint64_t)(uint32_t)x ^ ((uint64_t)(uint32_t)y << 21) ^ ((uint64_t)(uint32_t)z << 42);
    uint64_t i = skin_hash64(key) & g->mask;
    while (g->cells[i].head != MESH_NONE && (g->cells[i].x != x || g->cells[i].y != y || g->cells[i].z != z))
        i = (i + 1) & g->mask;
    return i;
}

/* The first welded vertex within tol of p among the 27 cells around (x, y, z), or MESH_NONE. */
static uint32_t weld_lookup(const weld_grid_t *g, const skin_vec3_t *welded, skin_vec3_t p, const int32_t c[3],
                            double tol2)
{
    for (int dz = -1; dz <= 1; dz++)
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++) {
                uint64_t s = weld_slot(g, c[0] + dx, c[1] + dy, c[2] + dz);
                for (uint32_t w = g->cells[s].head; w != MESH_NONE; w = g->next[w]) {
                    mesh_dvec_t d = mesh_dsub(p, welded[w]);
                    if (mesh_ddot(d, d) <= tol2)
                        return w;
                }
            }
    return MESH_NONE;
}

/* remap[i]: welded index of input vertex i; welded[]: positions (capacity n). */
static skin_result_t mesh_weld(skin_context_t *ctx, const char *name, const float *positions, uint32_t n,
                               skin_vec3_t lo, double tol, uint32_t *remap, skin_vec3_t *welded, uint32_t *count)
{
    weld_grid_t g;
    uint64_t size = 16;
    while (size < 2u * (uint64_t)n)
        size <<= 1;
    g.mask = size - 1;
    g.cells = malloc(size * sizeof *g.cells);
    g.next = malloc((size_t)n * sizeof *g.next + 1);
    if (!g.cells || !g.next) {
        free(g.cells);
        free(g.next);
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory while welding %u vertices", name, n);
    }
    for (uint64_t i = 0; i < size; i++)
        g.cells[i].head = MESH_NONE;
    double inv = 1.0 / tol, tol2 = tol * tol;
    uint32_t m = 0;
    for (uint32_t i = 0; i < n; i++) {
        skin_vec3_t p = skin_vec3(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
        int32_t c[3] = {(int32_t)floor(((double)p.x - lo.x) * inv), (int32_t)floor(((double)p.y - lo.y) * inv),
                        (int32_t)floor(((double)p.z - lo.z) * inv)};
        uint32_t w = weld_lookup(&g, welded, p, c, tol2);
        if (w == MESH_NONE) {
            w = m++;
            welded[w] = p;
            uint64_t s = weld_slot(&g, c[0], c[1], c[2]);
            g.cells[s].x = c[0];
            g.cells[s].y = c[1];
            g.cells[s].z = c[2];
            g.next[w] = g.cells[s].head;
            g.cells[s].head = w;
        }
        remap[i] = w;
    }
    free(g.cells);
    free(g.next);
    *count = m;
    return SKIN_OK;
}

/* ---------------------------------------------------------------- validation */

static skin_result_t mesh_validate(skin_context_t *ctx, const char *name, const float *positions,
                                   uint32_t vertex_count, const uint32_t *corners, const float *uvs,
                                   uint32_t triangle_count, unsigned flags)
{
    if (triangle_count == 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: no triangles", name);
    if (!uvs && !(flags & SKIN_MESH_ALLOW_NO_UVS))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: has no texture coordinates (a skin mesh needs UVs)", name);
    if (vertex_count > MESH_MAX_COUNT || triangle_count > MESH_MAX_COUNT)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: too many vertices or triangles (%u, %u)", name, vertex_count,
                          triangle_count);
    for (uint32_t i = 0; i < 3u * vertex_count; i++)
        if (!isfinite(positions[i]))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: vertex %u of %u has a non-finite position (NaN or Inf)",
                              name, i / 3 + 1, vertex_count);
    for (uint32_t i = 0; i < 3u * triangle_count; i++)
        if (corners[i] >= vertex_count)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: triangle %u refers to vertex %u, but there are %u", name,
                              i / 3 + 1, corners[i] + 1, vertex_count);
    for (uint32_t i = 0; uvs && i < 6u * triangle_count; i++)
        if (!isfinite(uvs[i]))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: triangle %u has a non-finite texture coordinate (NaN UV)",
                              name, i / 6 + 1);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- triangles after welding */

/*
 * Keep the triangles of welded vertices that have area; returns how many were kept.
 * Zero area means flat within the weld tolerance: two corners on one welded vertex, or
 * a height 2A / (longest edge) <= tol, the third corner within tol of the opposite edge.
 */
static uint32_t mesh_keep_triangles(skin_mesh_t *m, const uint32_t *corners, const float *uvs, uint32_t count,
                                    const uint32_t *remap, double tol)
{
    uint32_t kept = 0;
    for (uint32_t t = 0; t < count; t++) {
        uint32_t *dst = m->triangles + 3u * kept;
        for (int k = 0; k < 3; k++)
            dst[k] = remap[corners[3u * t + k]];
        if (dst[0] == dst[1] || dst[1] == dst[2] || dst[0] == dst[2])
            continue;
        if (mesh_dlength(mesh_triangle_cross(m->positions, dst)) <= tol * mesh_longest_edge(m->positions, dst))
            continue;
        for (int k = 0; k < 3; k++) {
            m->uvs[3u * kept + k].u = uvs ? uvs[6u * t + 2 * k] : 0.0f;
            m->uvs[3u * kept + k].v = uvs ? uvs[6u * t + 2 * k + 1] : 0.0f;
        }
        kept++;
    }
    return kept;
}

/* Drop vertices no triangle uses; returns how many were dropped. `scratch` holds vertex_count entries. */
static uint32_t mesh_drop_unused(skin_mesh_t *m, uint32_t *scratch)
{
    for (uint32_t v = 0; v < m->vertex_count; v++)
        scratch[v] = MESH_NONE;
    for (uint32_t i = 0; i < 3u * m->triangle_count; i++)
        scratch[m->triangles[i]] = 0;
    uint32_t used = 0;
    for (uint32_t v = 0; v < m->vertex_count; v++)
        if (scratch[v] != MESH_NONE) {
            m->positions[used] = m->positions[v];
            scratch[v] = used++;
        }
    for (uint32_t i = 0; i < 3u * m->triangle_count; i++)
        m->triangles[i] = scratch[m->triangles[i]];
    uint32_t dropped = m->vertex_count - used;
    m->vertex_count = used;
    return dropped;
}

/* ---------------------------------------------------------------- edges and orientation */

typedef struct mesh_edge {
    uint64_t key;    /* (smaller vertex << 32) | larger vertex */
    uint32_t corner; /* 3 * triangle + k: the edge from corner k to corner k + 1 */
    uint32_t unused;
} mesh_edge_t;

static int mesh_edge_compare(const void *pa, const void *pb)
{
    const mesh_edge_t *a = pa, *b = pb;
    if (a->key != b->key)
        return a->key < b->key ? -1 : 1;
    return (a->corner > b->corner) - (a->corner < b->corner);
}

static uint32_t mesh_corner_next(uint32_t c) { return c - c % 3u + (c % 3u + 1u) % 3u; }

/* Count boundary and non-manifold edges; adjacent[c] = the corner across a two-triangle edge. */
static skin_result_t mesh_edges(skin_context_t *ctx, const char *name, skin_mesh_t *m, uint32_t *adjacent)
{
    uint32_t n = 3u * m->triangle_count;
    mesh_edge_t *e = malloc((size_t)n * sizeof *e);
    if (!e)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory while counting edges", name);
    for (uint32_t c = 0; c < n; c++) {
        uint64_t a = m->triangles[c], b = m->triangles[mesh_corner_next(c)];
        e[c].key = a < b ? (a << 32) | b : (b << 32) | a;
        e[c].corner = c;
        e[c].unused = 0;
        adjacent[c] = MESH_NONE;
    }
    qsort(e, n, sizeof *e, mesh_edge_compare);
    m->boundary_edges = m->nonmanifold_edges = 0;
    for (uint32_t i = 0, j; i < n; i = j) {
        for (j = i + 1; j < n && e[j].key == e[i].key; j++)
            continue;
        if (j - i == 1)
            m->boundary_edges++;
        else if (j - i > 2)
            m->nonmanifold_edges++;
        else {
            adjacent[e[i].corner] = e[i + 1].corner;
            adjacent[e[i + 1].corner] = e[i].corner;
        }
    }
    free(e);
    return SKIN_OK;
}

static void mesh_reverse_triangle(skin_mesh_t *m, uint32_t t)
{
    uint32_t *v = m->triangles + 3u * t;
    skin_uv_t *uv = m->uvs + 3u * t;
    uint32_t tv = v[1];
    v[1] = v[2];
    v[2] = tv;
    skin_uv_t tu = uv[1];
    uv[1] = uv[2];
    uv[2] = tu;
}

/*
 * Give every shell one facing (flip[t] = 1: reverse t), breadth first from each
 * shell's first triangle. Two triangles joined by an edge agree when they run along
 * it in opposite directions.
 */
static skin_result_t mesh_orient_shells(skin_context_t *ctx, const char *name, const skin_mesh_t *m,
                                        const uint32_t *adjacent, signed char *flip, uint32_t *shell,
                                        uint32_t *queue, uint32_t *shells)
{
    uint32_t count = 0;
    for (uint32_t t = 0; t < m->triangle_count; t++)
        flip[t] = -1;
    for (uint32_t seed = 0; seed < m->triangle_count; seed++) {
        if (flip[seed] >= 0)
            continue;
        uint32_t head = 0, tail = 0;
        flip[seed] = 0;
        shell[seed] = count;
        queue[tail++] = seed;
        while (head < tail) {
            uint32_t t = queue[head++];
            for (uint32_t c = 3u * t; c < 3u * t + 3u; c++) {
                uint32_t o = adjacent[c];
                if (o == MESH_NONE)
                    continue;
                uint32_t u = o / 3u;
                int same_direction = m->triangles[c] == m->triangles[o];
                signed char want = (signed char)(flip[t] ^ same_direction);
                if (flip[u] < 0) {
                    flip[u] = want;
                    shell[u] = count;
                    queue[tail++] = u;
                } else if (flip[u] != want) {
                    return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                                      "%s: not orientable: triangles %u and %u cannot face the same way "
                                      "(a Moebius-like strip)", name, t + 1, u + 1);
                }
            }
        }
        count++;
    }
    *shells = count;
    return SKIN_OK;
}

/* Make triangles consistent per shell, then reverse shells of negative signed volume. */
static skin_result_t mesh_orient(skin_context_t *ctx, const char *name, skin_mesh_t *m, const uint32_t *adjacent,
                                 skin_mesh_report_t *report)
{
    uint32_t n = m->triangle_count, shells = 0;
    signed char *flip = malloc(n);
    uint32_t *shell = malloc((size_t)n * sizeof *shell);
    uint32_t *queue = malloc((size_t)n * sizeof *queue);
    double *volume = NULL;
    skin_result_t rc = SKIN_OK;
    if (!flip || !shell || !queue)
        rc = skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory while orienting triangles", name);
    if (rc == SKIN_OK)
        rc = mesh_orient_shells(ctx, name, m, adjacent, flip, shell, queue, &shells);
    if (rc == SKIN_OK && !(volume = calloc(shells, sizeof *volume)))
        rc = skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory while orienting triangles", name);
    if (rc == SKIN_OK) {
        skin_vec3_t centre = skin_vec3_scale(skin_vec3_add(m->bbox_min, m->bbox_max), 0.5f);
        for (uint32_t t = 0; t < n; t++) {
            const uint32_t *v = m->triangles + 3u * t;
            mesh_dvec_t a = mesh_dsub(m->positions[v[0]], centre), b = mesh_dsub(m->positions[v[1]], centre),
                        c = mesh_dsub(m->positions[v[2]], centre);
            double six_v = mesh_ddot(a, mesh_dcross(b, c));
            volume[shell[t]] += flip[t] ? -six_v : six_v;
        }
        for (uint32_t s = 0; s < shells; s++)
            report->flipped_shells += volume[s] < 0.0;
        for (uint32_t t = 0; t < n; t++)
            if (flip[t] ^ (volume[shell[t]] < 0.0)) {
                mesh_reverse_triangle(m, t);
                report->flipped_triangles++;
            }
        report->shells = shells;
    }
    free(flip);
    free(shell);
    free(queue);
    free(volume);
    return rc;
}

/* ---------------------------------------------------------------- building */

skin_result_t skin_mesh_internal_allocate(skin_context_t *ctx, const char *name, skin_mesh_t *m, uint32_t vertices,
                                   uint32_t triangles)
{
    m->positions = malloc((size_t)vertices * sizeof *m->positions + 1);
    m->normals = malloc((size_t)vertices * sizeof *m->normals + 1);
    m->corner_normals = malloc(3u * (size_t)triangles * sizeof *m->corner_normals + 1);
    m->triangles = malloc(3u * (size_t)triangles * sizeof *m->triangles + 1);
    m->uvs = malloc(3u * (size_t)triangles * sizeof *m->uvs + 1);
    if (!m->positions || !m->normals || !m->corner_normals || !m->triangles || !m->uvs)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory for %u vertices and %u triangles", name, vertices,
                          triangles);
    m->vertex_count = vertices;
    m->triangle_count = triangles;
    return SKIN_OK;
}

/* Steps 2-6 of the file comment on validated input; `report` accumulates. */
static skin_result_t mesh_assemble(skin_context_t *ctx, const char *name, const float *positions,
                                   uint32_t vertex_count, const uint32_t *corners, const float *uvs,
                                   uint32_t triangle_count, skin_mesh_t *m, skin_mesh_report_t *report)
{
    skin_vec3_t lo = skin_vec3(positions[0], positions[1], positions[2]), hi = lo;
    for (uint32_t i = 1; i < vertex_count; i++) {
        skin_vec3_t p = skin_vec3(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
        lo = skin_vec3(fminf(lo.x, p.x), fminf(lo.y, p.y), fminf(lo.z, p.z));
        hi = skin_vec3(fmaxf(hi.x, p.x), fmaxf(hi.y, p.y), fmaxf(hi.z, p.z));
    }
    double tol = 1e-6 * mesh_dlength(mesh_dsub(hi, lo));
    tol = tol > FLT_MIN ? tol : FLT_MIN;
    report->weld_tolerance = tol;

    /* scratch: the weld map (per input vertex), then the unused-vertex map, then corner adjacency */
    uint32_t *scratch = malloc((size_t)(vertex_count > 3u * triangle_count ? vertex_count : 3u * triangle_count) *
                                   sizeof *scratch + 1);
    skin_result_t rc = scratch ? skin_mesh_internal_allocate(ctx, name, m, vertex_count, triangle_count)
                             : skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", name);
    uint32_t welded = 0;
    if (rc == SKIN_OK)
        rc = mesh_weld(ctx, name, positions, vertex_count, lo, tol, scratch, m->positions, &welded);
    if (rc == SKIN_OK) {
        report->merged_vertices = vertex_count - welded;
        m->vertex_count = welded;
        m->triangle_count = mesh_keep_triangles(m, corners, uvs, triangle_count, scratch, tol);
        report->degenerate_triangles = triangle_count - m->triangle_count;
        if (m->triangle_count == 0)
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: all %u triangles are degenerate (zero area)", name,
                            triangle_count);
    }
    if (rc == SKIN_OK) {
        report->unused_vertices = mesh_drop_unused(m, scratch);
        mesh_bounds(m->positions, m->vertex_count, &m->bbox_min, &m->bbox_max);
        rc = mesh_edges(ctx, name, m, scratch);
    }
    if (rc == SKIN_OK)
        rc = mesh_orient(ctx, name, m, scratch, report);
    if (rc == SKIN_OK)
        rc = skin_mesh_internal_normals(ctx, name, m);
    free(scratch);
    return rc;
}

static skin_result_t mesh_build_into(skin_context_t *ctx, const char *name, const float *positions,
                                     uint32_t vertex_count, const uint32_t *corners, const float *uvs,
                                     uint32_t triangle_count, unsigned flags, skin_mesh_t *mesh,
                                     skin_mesh_report_t *report)
{
    memset(mesh, 0, sizeof *mesh);
    report->file_vertices = vertex_count;
    report->file_triangles = triangle_count;
    skin_result_t rc = mesh_validate(ctx, name, positions, vertex_count, corners, uvs, triangle_count, flags);
    if (rc == SKIN_OK)
        rc = mesh_assemble(ctx, name, positions, vertex_count, corners, uvs, triangle_count, mesh, report);
    if (rc != SKIN_OK) {
        skin_mesh_destroy(mesh);
        return rc;
    }
    mesh->has_uvs = uvs != NULL;
    return SKIN_OK;
}

skin_result_t skin_mesh_build(skin_context_t *ctx, const char *name, const float *positions, uint32_t vertex_count,
                              const uint32_t *corners, const float *uvs, uint32_t triangle_count, unsigned flags,
                              skin_mesh_t *mesh, skin_mesh_report_t *report)
{
    skin_mesh_report_t local;
    memset(&local, 0, sizeof local);
    double t0 = skin_seconds();
    skin_result_t rc =
        mesh_build_into(ctx, name, positions, vertex_count, corners, uvs, triangle_count, flags, mesh, &local);
    local.seconds = skin_seconds() - t0;
    if (report)
        *report = local;
    return rc;
}

/* ---------------------------------------------------------------- loading */

static skin_result_t mesh_open_check(skin_context_t *ctx, const char *path)
{
    struct stat st;
    if (stat(path, &st) != 0)
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: cannot open: %s", path, strerror(errno));
    if (S_ISDIR(st.st_mode))
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: is a directory, not a mesh file", path);
    FILE *f = fopen(path, "rb");
    if (!f)
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: cannot open: %s", path, strerror(errno));
    fclose(f);
    return SKIN_OK;
}

/* Did OpenMesh keep what the first pass counted? Faces it dropped (a vertex twice) become a repair. */
static skin_result_t mesh_compare_scan(skin_context_t *ctx, const char *path, const skin_mesh_scan_t *scan,
                                       const skin_openmesh_soup_t *soup, skin_mesh_report_t *report)
{
    if (scan->vertices_known && soup->vertex_count < scan->vertex_count)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: OpenMesh read %u of the %u vertices the file lists", path,
                          soup->vertex_count, scan->vertex_count);
    if (scan->faces_inspected) {
        uint32_t expected = scan->face_count - scan->dropped_faces;
        if (soup->face_count < expected)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: OpenMesh read %u of the %u faces the file lists", path,
                              soup->face_count, expected);
        report->dropped_faces = scan->dropped_faces;
    } else if (scan->faces_known && soup->face_count < scan->face_count) {
        report->dropped_faces = scan->face_count - soup->face_count;
    }
    return SKIN_OK;
}

skin_result_t skin_mesh_load(skin_context_t *ctx, const char *path, unsigned flags, skin_mesh_t *mesh,
                             skin_mesh_report_t *report)
{
    double t0 = skin_seconds();
    skin_mesh_report_t local;
    skin_mesh_scan_t scan;
    skin_openmesh_soup_t soup;
    memset(&local, 0, sizeof local);
    memset(&soup, 0, sizeof soup);
    memset(mesh, 0, sizeof *mesh);
    skin_result_t rc = mesh_open_check(ctx, path);
    if (rc == SKIN_OK)
        rc = skin_mesh_scan_file(ctx, path, &scan);
    if (rc == SKIN_OK)
        rc = skin_openmesh_load(ctx, path, &soup);
    if (rc == SKIN_OK)
        rc = mesh_compare_scan(ctx, path, &scan, &soup, &local);
    if (rc == SKIN_OK)
        rc = mesh_build_into(ctx, path, soup.positions, soup.vertex_count, soup.corners, soup.uvs,
                             soup.triangle_count, flags, mesh, &local);
    if (rc == SKIN_OK && scan.vertices_known) { /* count from the file, not OpenMesh's split copies */
        uint32_t split = soup.vertex_count - scan.vertex_count;
        local.file_vertices = scan.vertex_count;
        local.merged_vertices = local.merged_vertices > split ? local.merged_vertices - split : 0;
    }
    skin_openmesh_soup_free(&soup);
    local.seconds = skin_seconds() - t0;
    if (report)
        *report = local;
    return rc;
}

/* ---------------------------------------------------------------- checks, offset, lifetime */

skin_result_t skin_mesh_check_closed(skin_context_t *ctx, const char *name, const skin_mesh_t *mesh, int allow_open)
{
    if (allow_open || (mesh->boundary_edges == 0 && mesh->nonmanifold_edges == 0))
        return SKIN_OK;
    return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                      "%s: not closed: %u boundary edges, %u non-manifold edges (use --allow-open to accept an "
                      "open surface)", name, mesh->boundary_edges, mesh->nonmanifold_edges);
}


void skin_mesh_destroy(skin_mesh_t *mesh)
{
    if (!mesh)
        return;
    free(mesh->positions);
    free(mesh->normals);
    free(mesh->corner_normals);
    free(mesh->triangles);
    free(mesh->uvs);
    memset(mesh, 0, sizeof *mesh);
}

/* Append printf-style text at *used in buf, never past size. */
static void mesh_append(char *buf, size_t size, size_t *used, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static void mesh_append(char *buf, size_t size, size_t *used, const char *fmt, ...)
{
    if (*used >= size)
        return;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(buf + *used, size - *used, fmt, ap);
    va_end(ap);
    *used = n < 0 ? size : (*used + (size_t)n < size ? *used + (size_t)n : size);
}

int skin_mesh_report_format(const skin_mesh_report_t *r, const char *name, char *buf, size_t size)
{
    size_t used = 0;
    int kinds = 0;
    if (size)
        buf[0] = '\0';
    const char *sep[2] = {"", "; "};
    mesh_append(buf, size, &used, "%s: repaired: ", name);
    if (r->dropped_faces)
        mesh_append(buf, size, &used, "%sdropped %u faces with a repeated vertex or under 3 vertices", sep[kinds++ > 0],
                    r->dropped_faces);
    if (r->degenerate_triangles)
        mesh_append(buf, size, &used, "%sdropped %u zero-area triangles", sep[kinds++ > 0], r->degenerate_triangles);
    if (r->unused_vertices)
        mesh_append(buf, size, &used, "%sremoved %u unused vertices", sep[kinds++ > 0], r->unused_vertices);
    if (r->flipped_triangles)
        mesh_append(buf, size, &used, "%sreversed %u triangles so every shell faces outwards (%u of %u shells had "
                    "faced inwards)", sep[kinds++ > 0], r->flipped_triangles, r->flipped_shells, r->shells);
    if (!kinds && size)
        buf[0] = '\0';
    return kinds;
}

/* ---------------------------------------------------------------- curvature */

static int mesh_double_order(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return a < b ? -1 : (a > b ? 1 : 0);
}

skin_result_t skin_mesh_curvature_radius(skin_context_t *ctx, const skin_mesh_t *mesh, double quantile,
                                         double *radius)
{
    *radius = INFINITY;
    size_t n = 3 * (size_t)mesh->triangle_count;
    double *radii = malloc((n ? n : 1) * sizeof *radii);
    if (!radii)
        return skin_error(ctx, SKIN_ERR_NOMEM, "mesh curvature: out of memory for %zu edges", n);
    for (size_t c = 0; c < n; ++c) {
        uint32_t a = mesh->triangles[c], b = mesh->triangles[mesh_corner_next((uint32_t)c)];
        double angle = acos(fmin(1.0, fmax(-1.0, (double)skin_vec3_dot(mesh->normals[a], mesh->normals[b]))));
        double length = skin_vec3_length(skin_vec3_sub(mesh->positions[b], mesh->positions[a]));
        radii[c] = angle > 1e-9 ? length / angle : INFINITY;
    }
    if (n > 0) {
        qsort(radii, n, sizeof *radii, mesh_double_order);
        double q = quantile < 0.0 ? 0.0 : (quantile > 1.0 ? 1.0 : quantile);
        *radius = radii[(size_t)(q * (double)(n - 1))];
    }
    free(radii);
    return SKIN_OK;
}
