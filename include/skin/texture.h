/*
 * texture.h — the one bilinear texture lookup. voxelize samples the coefficient textures
 * through it, the uv medium reads the same texture through it at every lookup, and normal
 * maps are read through it, so voxel and uv mode see one texture, not two readings of it.
 *
 * Convention: a texture is width × height texels of `stride` floats, row-major from the
 * top row (as skin_image_t stores images). Texel (x, y) has its centre at
 * u = (x + 0.5) / width, v = 1 - (y + 0.5) / height: v = 0 is the image's bottom row, the
 * convention of OBJ (and Blender, and OpenGL) texture coordinates. The lookup is bilinear
 * between texel centres and wraps in u and v (repeat), so a UV chart touching an edge of
 * the image blends with the opposite edge, as renderers that repeat textures do.
 *
 * Kernel code: no allocation, no host header; (u, v) are plain floats.
 */
#ifndef SKIN_TEXTURE_H
#define SKIN_TEXTURE_H

#include <math.h>
#include <stddef.h>

#include "skin/compat.h"

SKIN_EXTERN_C_BEGIN

/* The four texels around (u, v) (texel indices) and the bilinear weights along x and y. */
typedef struct skin_texel_bilinear {
    size_t i00, i10, i01, i11; /* (x0, y0), (x1, y0), (x0, y1), (x1, y1); y0 the upper row */
    float ax, ay;              /* weights of x1 and of y1, [0, 1) */
} skin_texel_bilinear_t;

/* Where (u, v) falls on a width × height texture (width, height >= 1). */
SKIN_DEVICE skin_texel_bilinear_t skin_texel_bilinear_at(int width, int height, float u, float v)
{
    float x = (u - floorf(u)) * (float)width - 0.5f, y = (1.0f - (v - floorf(v))) * (float)height - 0.5f;
    float fx = floorf(x), fy = floorf(y);
    int x0 = ((int)fx % width + width) % width, y0 = ((int)fy % height + height) % height;
    int x1 = x0 + 1 == width ? 0 : x0 + 1, y1 = y0 + 1 == height ? 0 : y0 + 1;
    skin_texel_bilinear_t b;
    b.i00 = (size_t)y0 * (size_t)width + (size_t)x0;
    b.i10 = (size_t)y0 * (size_t)width + (size_t)x1;
    b.i01 = (size_t)y1 * (size_t)width + (size_t)x0;
    b.i11 = (size_t)y1 * (size_t)width + (size_t)x1;
    b.ax = x - fx;
    b.ay = y - fy;
    return b;
}

/* Float f of texels of `stride` floats, blended at b. */
SKIN_DEVICE float skin_texel_bilinear(const float *texels, int stride, const skin_texel_bilinear_t *b, int f)
{
    size_t n = (size_t)stride;
    float p00 = texels[n * b->i00 + (size_t)f], p10 = texels[n * b->i10 + (size_t)f];
    float p01 = texels[n * b->i01 + (size_t)f], p11 = texels[n * b->i11 + (size_t)f];
    float top = p00 + b->ax * (p10 - p00), bottom = p01 + b->ax * (p11 - p01);
    return top + b->ay * (bottom - top);
}

SKIN_EXTERN_C_END

#endif
