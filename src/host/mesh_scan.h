/*
 * mesh_scan.h — a first pass over a mesh file, before OpenMesh reads it.
 *
 * OpenMesh 9's readers trust their input: an OBJ face that indexes past the vertex
 * list (or index 0) makes its importer write through an invalid face handle, an ASCII
 * OFF face with a bad index crashes it, and a coordinate it cannot parse ("nan",
 * 1e40) silently drops the vertex (shifting every later index) or zeroes the rest of
 * the file. So ASCII files are read once here: every vertex must hold finite float
 * coordinates, every texture coordinate finite numbers, every face index must name an
 * existing vertex (and, in OBJ, texture coordinate), and an OBJ must give texture
 * coordinates to all faces or to none. The pass also counts what the file lists, so
 * the caller can check that OpenMesh kept all of it. Binary PLY is only counted from
 * its header; binary OFF and other formats pass through (the host checks positions
 * after reading).
 *
 * Errors name the file and, where there is one, the line: "head.obj:17: ...".
 */
#ifndef SKIN_HOST_MESH_SCAN_H
#define SKIN_HOST_MESH_SCAN_H

#include <stdint.h>

#include "skin/context.h"

typedef struct skin_mesh_scan {
    int vertices_known;      /* 1: vertex_count is what the file lists */
    int faces_known;         /* 1: face_count is what the file lists */
    int faces_inspected;     /* 1: every face was read here, so dropped_faces is exact */
    uint32_t vertex_count;   /* vertices the file lists */
    uint32_t face_count;     /* polygons the file lists */
    uint32_t dropped_faces;  /* of those, polygons OpenMesh drops: a vertex twice, < 3 vertices */
} skin_mesh_scan_t;

/* Scan `path` into `scan` (zeroed first). SKIN_ERR_BAD_INPUT on the first problem found. */
skin_result_t skin_mesh_scan_file(skin_context_t *ctx, const char *path, skin_mesh_scan_t *scan);

#endif
