/*
 * shapes.c — procedural UV sphere and box meshes (see shapes.h).
 *
 * The generators write a plain triangle soup with per-corner UVs (seam vertices appear
 * twice, as in a file) and hand it to skin_mesh_build, which welds, validates and
 * orients it exactly as it does a loaded file.
 */
#include "skin/shapes.h"

#include <math.h>
#include <stdlib.h>

#define SHAPE_PI 3.14159265358979323846

skin_result_t skin_shape_sphere(skin_context_t *ctx, const double center[3], double radius, int bands,
                                skin_mesh_t *out)
{
    if (!(radius > 0.0) || bands < 3 || bands > 4096)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "sphere: radius %g or %d bands out of range", radius, bands);
    int lon = 2 * bands;
    uint32_t vcount = (uint32_t)((bands + 1) * (lon + 1));
    uint32_t tcount = (uint32_t)(2 * bands * lon);
    float *pos = malloc(sizeof(float) * 3 * vcount);
    float *uv = malloc(sizeof(float) * 6 * tcount);
    uint32_t *corners = malloc(sizeof(uint32_t) * 3 * tcount);
    if (!pos || !uv || !corners) {
        free(pos);
        free(uv);
        free(corners);
        return skin_error(ctx, SKIN_ERR_NOMEM, "sphere: out of memory");
    }
    for (int i = 0; i <= bands; ++i) {
        double theta = SHAPE_PI * i / bands; /* from the north pole */
        for (int j = 0; j <= lon; ++j) {
            double phi = 2.0 * SHAPE_PI * j / lon;
            float *p = pos + 3 * (i * (lon + 1) + j);
            p[0] = (float)(center[0] + radius * sin(theta) * sin(phi));
            p[1] = (float)(center[1] + radius * cos(theta));
            p[2] = (float)(center[2] - radius * sin(theta) * cos(phi));
        }
    }
    uint32_t t = 0;
    for (int i = 0; i < bands; ++i)
        for (int j = 0; j < lon; ++j) {
            uint32_t a = (uint32_t)(i * (lon + 1) + j), b = a + 1, c = a + (uint32_t)(lon + 1), d = c + 1;
            /* Two triangles, counter-clockwise seen from outside. */
            const uint32_t quad[2][3] = {{a, c, b}, {b, c, d}};
            for (int k = 0; k < 2; ++k, ++t)
                for (int m = 0; m < 3; ++m) {
                    uint32_t v = quad[k][m];
                    corners[3 * t + m] = v;
                    uv[6 * t + 2 * m] = (float)((double)(v % (uint32_t)(lon + 1)) / lon);
                    uv[6 * t + 2 * m + 1] = (float)(1.0 - (double)(v / (uint32_t)(lon + 1)) / bands);
                }
        }
    skin_result_t r = skin_mesh_build(ctx, "sphere", pos, vcount, corners, uv, tcount, SKIN_MESH_DEFAULT, out, NULL);
    free(pos);
    free(uv);
    free(corners);
    return r;
}

skin_result_t skin_shape_box(skin_context_t *ctx, const double min[3], const double max[3], skin_mesh_t *out)
{
    for (int a = 0; a < 3; ++a)
        if (!(min[a] < max[a]))
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "box: min must be below max on every axis");
    /* Six faces: axis, side; four corners each (counter-clockwise from outside). */
    float pos[6 * 4 * 3], uv[12 * 6];
    uint32_t corners[12 * 3];
    for (int f = 0; f < 6; ++f) {
        int axis = f / 2, positive = f % 2;
        int u_axis = (axis + 1) % 3, v_axis = (axis + 2) % 3;
        const double square[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        for (int k = 0; k < 4; ++k) {
            double su = square[k][0], sv = positive ? square[k][1] : 1.0 - square[k][1];
            float *p = pos + 3 * (4 * f + k);
            p[axis] = (float)(positive ? max[axis] : min[axis]);
            p[u_axis] = (float)(min[u_axis] + su * (max[u_axis] - min[u_axis]));
            p[v_axis] = (float)(min[v_axis] + sv * (max[v_axis] - min[v_axis]));
        }
        const int tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
        for (int k = 0; k < 2; ++k)
            for (int m = 0; m < 3; ++m) {
                int c = tri[k][m];
                corners[3 * (2 * f + k) + m] = (uint32_t)(4 * f + c);
                uv[6 * (2 * f + k) + 2 * m] = (float)square[c][0];
                uv[6 * (2 * f + k) + 2 * m + 1] = (float)square[c][1];
            }
    }
    /* skin_mesh_build orients shells outward by signed volume, so the winding of the
     * negative faces (mirrored above) is made consistent there if needed. */
    return skin_mesh_build(ctx, "box", pos, 24, corners, uv, 12, SKIN_MESH_DEFAULT, out, NULL);
}
