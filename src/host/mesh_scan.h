/*
 * mesh_scan.h — a first pass over a mesh file, before OpenMesh reads it.
 *
 * OpenMesh 9's readers trust their input: an OBJ face that indexes past the vertex
 * list (or index 0) makes its importer write through an invalid face handle, an ASCII
 * OFF face with a bad index crashes it, and a coordinate it cannot parse ("nan",
 * 1e40) silently drops the vertex (shifting every later index) or zeroes the rest of
 * the file; a vertex line it cannot parse is dropped while its face pass still counts
 * it, and a face then writes a texture coordinate past the vertex array (issue 18). So
 * ASCII files are read once here first. An OBJ must match a strict grammar (mesh_scan.c):
 * exactly the numbers each of v, vt, vn takes, each a plain decimal that is a finite
 * float with nothing glued to it, face corners v, v/vt, v/vt/vn or v//vn with indices
 * naming what precedes them, texture coordinates on all faces or none, no statement
 * but those and o, g, s, l, usemtl, mtllib (whose file must be a regular one). OFF and
 * ASCII PLY vertices must hold finite float coordinates and faces existing vertices.
 * The pass also counts what the file lists, so the caller can check that OpenMesh kept
 * all of it. Binary PLY is counted from its header, and its counts must fit the bytes
 * that follow it; binary OFF is refused; other formats pass through (the host checks
 * positions after reading).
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
