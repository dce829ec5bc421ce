/*
 * camera.h — pinhole perspective and orthographic cameras.
 *
 * Film coordinates: pixel (x, y) with x to the right and y downwards, row 0 at the
 * top; a sample at (x + jx, y + jy), jitter in [0, 1)², makes one primary ray (a box
 * pixel filter). The perspective field of view is the full horizontal angle; the
 * orthographic `width` is the film's horizontal extent in scene units.
 */
#ifndef SKIN_CAMERA_H
#define SKIN_CAMERA_H

#include "skin/compat.h"
#include "skin/vecmath.h"

SKIN_EXTERN_C_BEGIN

typedef struct skin_camera {
    int orthographic;        /* 0 perspective, 1 orthographic */
    skin_vec3_t origin;      /* eye position, scene units */
    skin_vec3_t forward;     /* unit viewing direction */
    skin_vec3_t right;       /* unit, film +x */
    skin_vec3_t down;        /* unit, film +y */
    float half_width;        /* perspective: tan(fov/2); orthographic: width/2 (scene units) */
    int width_px, height_px; /* full film resolution */
} skin_camera_t;

/* A camera looking from `from` to `to` with `up` (not parallel); fov_deg or width by type. */
SKIN_DEVICE skin_camera_t skin_camera_make(int orthographic, skin_vec3_t from, skin_vec3_t to, skin_vec3_t up,
                                           float fov_deg, float width, int width_px, int height_px)
{
    skin_camera_t c;
    c.orthographic = orthographic;
    c.origin = from;
    c.forward = skin_vec3_normalize(skin_vec3_sub(to, from));
    c.right = skin_vec3_normalize(skin_vec3_cross(c.forward, up));
    c.down = skin_vec3_cross(c.forward, c.right);
    c.half_width = orthographic ? 0.5f * width : tanf(0.5f * fov_deg * SKIN_PI / 180.0f);
    c.width_px = width_px;
    c.height_px = height_px;
    return c;
}

/* The primary ray through film point (fx, fy) in pixels (continuous coordinates). */
SKIN_DEVICE void skin_camera_ray(const skin_camera_t *c, float fx, float fy, skin_vec3_t *origin, skin_vec3_t *dir)
{
    float scale = 2.0f * c->half_width / (float)c->width_px; /* per pixel */
    float sx = (fx - 0.5f * (float)c->width_px) * scale;
    float sy = (fy - 0.5f * (float)c->height_px) * scale;
    skin_vec3_t offset = skin_vec3_add(skin_vec3_scale(c->right, sx), skin_vec3_scale(c->down, sy));
    if (c->orthographic) {
        *origin = skin_vec3_add(c->origin, offset);
        *dir = c->forward;
    } else {
        *origin = c->origin;
        *dir = skin_vec3_normalize(skin_vec3_add(c->forward, offset));
    }
}

SKIN_EXTERN_C_END

#endif
