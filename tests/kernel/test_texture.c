/*
 * test_texture.c — the one texture lookup (skin/texture.h) that voxelize, the uv medium
 * and normal maps share: against an independent double-precision reading of its
 * convention (texel centres at ((x + 0.5) / w, 1 - (y + 0.5) / h), bilinear between
 * centres, repeat in u and v), at texel centres, at random points on and off [0, 1)², on
 * textures of one texel, one row, one column and odd sizes, with several floats per texel.
 */
#include <math.h>

#include "harness.h"
#include "skin/rng.h"
#include "skin/texture.h"

#define MAX_TEXELS 4096

/* Reference: the value at (u, v) from the texel grid, in double, by positive modulo. */
static double reference(const float *texels, int stride, int w, int h, int f, double u, double v)
{
    double x = u * w - 0.5, y = (1.0 - v) * h - 0.5;
    double fx = floor(x), fy = floor(y), ax = x - fx, ay = y - fy;
    double sum = 0.0;
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 2; i++) {
            long xi = (long)fmod(fmod(fx + i, w) + w, w), yj = (long)fmod(fmod(fy + j, h) + h, h);
            double weight = (i ? ax : 1.0 - ax) * (j ? ay : 1.0 - ay);
            sum += weight * texels[((size_t)yj * (size_t)w + (size_t)xi) * (size_t)stride + (size_t)f];
        }
    return sum;
}

static void test_against_reference(void)
{
    static const int sizes[][2] = {{1, 1}, {7, 1}, {1, 5}, {2, 2}, {13, 9}, {64, 32}};
    static float texels[MAX_TEXELS * 3];
    skin_rng_t rng = skin_rng_make(5u, 1u, 0u);
    for (int s = 0; s < 6; s++) {
        int w = sizes[s][0], h = sizes[s][1], stride = 1 + s % 3;
        for (int i = 0; i < w * h * stride; i++)
            texels[i] = skin_rng_uniform(&rng);
        double worst_centre = 0.0, worst = 0.0;
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++) {
                float u = ((float)x + 0.5f) / (float)w, v = 1.0f - ((float)y + 0.5f) / (float)h;
                skin_texel_bilinear_t b = skin_texel_bilinear_at(w, h, u, v);
                for (int f = 0; f < stride; f++)
                    worst_centre = fmax(worst_centre, fabs(skin_texel_bilinear(texels, stride, &b, f) -
                                                           texels[((size_t)y * w + x) * stride + f]));
            }
        for (int n = 0; n < 20000; n++) {
            float u = 6.0f * skin_rng_uniform(&rng) - 3.0f, v = 6.0f * skin_rng_uniform(&rng) - 3.0f;
            skin_texel_bilinear_t b = skin_texel_bilinear_at(w, h, u, v);
            for (int f = 0; f < stride; f++)
                worst = fmax(worst, fabs(skin_texel_bilinear(texels, stride, &b, f) -
                                         reference(texels, stride, w, h, f, u, v)));
        }
        SKIN_NOTE("%d x %d, %d floats: texel centres off by %.2g, random points by %.2g", w, h, stride,
                  worst_centre, worst);
        SKIN_CHECK(worst_centre <= 1e-5);
        SKIN_CHECK(worst <= 2e-4); /* float (u, v) scaled by up to 64 texels, then wrapped */
    }
}

/* v = 0 is the image's bottom row: just above v = 0 reads the last row, just below v = 1
 * the first; u wraps from the last column to the first. */
static void test_orientation(void)
{
    const int w = 4, h = 3;
    float texels[12];
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            texels[y * w + x] = (float)(10 * y + x);
    skin_texel_bilinear_t bottom = skin_texel_bilinear_at(w, h, 0.125f, 0.5f / 3.0f);
    skin_texel_bilinear_t top = skin_texel_bilinear_at(w, h, 0.125f, 1.0f - 0.5f / 3.0f);
    skin_texel_bilinear_t seam = skin_texel_bilinear_at(w, h, 1.0f, 0.5f);
    SKIN_CHECK_NEAR(skin_texel_bilinear(texels, 1, &bottom, 0), 20.0, 1e-4);
    SKIN_CHECK_NEAR(skin_texel_bilinear(texels, 1, &top, 0), 0.0, 1e-4);
    /* u = 1 lies halfway between the last column's centre and the first's (repeat) */
    SKIN_CHECK_NEAR(skin_texel_bilinear(texels, 1, &seam, 0), 10.0 + 0.5 * (3.0 + 0.0), 1e-4);
}

int main(void)
{
    SKIN_RUN(test_against_reference);
    SKIN_RUN(test_orientation);
    return skin_test_finish();
}
