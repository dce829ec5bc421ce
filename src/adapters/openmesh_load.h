/*
 * openmesh_load.h — the C face of the OpenMesh reader: a mesh file as a triangle soup.
 *
 * skin_openmesh_load() reads OBJ, PLY, OFF (and whatever else OpenMesh knows) and hands
 * back the file's vertices as they are (not welded: an OBJ that splits vertices at UV
 * seams keeps every copy) and its polygons fan-triangulated into corners that index
 * those vertices. Texture coordinates come per corner: from the file's per-face
 * (halfedge) texcoords where it has them, else copied from its per-vertex texcoords,
 * else absent. Positions are in the file's units. No validation happens here beyond
 * "OpenMesh could read it"; src/host/mesh.c checks everything.
 *
 * Ownership: the arrays are malloc'd here and belong to the soup until
 * skin_openmesh_soup_free(), which accepts a zeroed soup and zeroes it again.
 * OpenMesh's own log lines are silenced while it reads, so errors reach the user as one
 * line through the context. No C++ type or exception crosses this header.
 */
#ifndef SKIN_ADAPTERS_OPENMESH_LOAD_H
#define SKIN_ADAPTERS_OPENMESH_LOAD_H

#include <stdint.h>

#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

/* Where a soup's texture coordinates came from. */
typedef enum skin_openmesh_uv_source {
    SKIN_OPENMESH_UV_NONE = 0,   /* the file has no texture coordinates */
    SKIN_OPENMESH_UV_VERTEX,     /* per vertex (PLY u,v; OFF ST): copied to each corner */
    SKIN_OPENMESH_UV_CORNER      /* per face corner (OBJ f v/vt): seams keep both values */
} skin_openmesh_uv_source_t;

typedef struct skin_openmesh_soup {
    float *positions;            /* 3 per file vertex (x, y, z), file units */
    uint32_t vertex_count;       /* vertices as the file lists them */
    uint32_t *corners;           /* 3 per triangle: index into positions */
    float *uvs;                  /* 2 per corner (u, v); NULL when uv_source is NONE */
    uint32_t triangle_count;     /* triangles after fan triangulation */
    uint32_t face_count;         /* polygons OpenMesh kept (it drops faces with repeated vertices) */
    skin_openmesh_uv_source_t uv_source;
} skin_openmesh_soup_t;

/*
 * Read `path` into `soup` (zeroed first). SKIN_ERR_BAD_INPUT when OpenMesh cannot read
 * the file (unknown format, malformed), SKIN_ERR_NOMEM, or SKIN_ERR_RUNTIME for an
 * exception from inside OpenMesh; the message names the file. The caller has already
 * checked that the file exists.
 */
skin_result_t skin_openmesh_load(skin_context_t *ctx, const char *path, skin_openmesh_soup_t *soup);

void skin_openmesh_soup_free(skin_openmesh_soup_t *soup);

SKIN_EXTERN_C_END

#endif
