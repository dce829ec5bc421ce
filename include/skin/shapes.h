/*
 * shapes.h — procedural meshes for scenes: a UV sphere and an axis-aligned box.
 *
 * Both come back as welded, validated skin meshes (through skin_mesh_build), closed and
 * outward-oriented, with texture coordinates: the sphere's u runs with longitude from
 * the -z axis eastwards (a seam at u = 0/1), v from the south pole (0) to the north
 * pole (1) along +y; each box face maps the whole [0, 1]² square. Scene units.
 */
#ifndef SKIN_SHAPES_H
#define SKIN_SHAPES_H

#include "skin/mesh.h"

SKIN_EXTERN_C_BEGIN

/* A sphere of `radius` at `center` with `bands` latitude bands and 2 × bands longitudes (bands >= 3). */
skin_result_t skin_shape_sphere(skin_context_t *ctx, const double center[3], double radius, int bands,
                                skin_mesh_t *out);

/* The box [min, max] (min < max per axis). */
skin_result_t skin_shape_box(skin_context_t *ctx, const double min[3], const double max[3], skin_mesh_t *out);

SKIN_EXTERN_C_END

#endif
