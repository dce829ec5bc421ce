/*
 * fixtures.c — the render tests' shared scene files, render call and film comparisons
 * (fixtures.h says what each gives). Written once so that every test reads the same
 * sphere, the same textures and the same 4σ block test; the figures they print depend
 * only on the seeds and scenes the tests choose.
 */
#include "fixtures.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "skin/image.h"
#include "skin/scene.h"
#include "skin/voxelize.h"

#define FIXTURE_PI 3.14159265358979323846

/* ---------------------------------------------------------------- files */

const char *skin_fixture_tmp_dir(void)
{
    const char *t = getenv("SKIN_TEST_TMP");
    return t && t[0] ? t : "/tmp";
}

char *skin_fixture_tmp_path(char *buf, size_t size, const char *name)
{
    snprintf(buf, size, "%s/%s", skin_fixture_tmp_dir(), name);
    return buf;
}

void skin_fixture_tmp_remove(const char *const *names, size_t count)
{
    for (size_t i = 0; i < count; ++i) {
        char path[4096];
        remove(skin_fixture_tmp_path(path, sizeof path, names[i]));
    }
}

int skin_fixture_sphere_obj_write(const char *path, int bands, double radius, skin_fixture_poles_t poles)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return 0;
    int lon = 2 * bands;
    for (int i = 0; i <= bands; ++i)
        for (int j = 0; j <= lon; ++j) {
            double th = FIXTURE_PI * i / bands, ph = 2.0 * FIXTURE_PI * j / lon;
            fprintf(f, "v %.9f %.9f %.9f\nvt %.9f %.9f\n", radius * sin(th) * sin(ph), radius * cos(th),
                    -radius * sin(th) * cos(ph), (double)j / lon, 1.0 - (double)i / bands);
        }
    int fans = poles == SKIN_FIXTURE_POLES_FANS;
    for (int i = 0; i < bands; ++i)
        for (int j = 0; j < lon; ++j) {
            int a = i * (lon + 1) + j + 1, b = a + 1, c = a + lon + 1, d = c + 1; /* OBJ counts from 1 */
            if (!fans || i > 0)
                fprintf(f, "f %d/%d %d/%d %d/%d\n", a, a, c, c, b, b);
            if (!fans || i < bands - 1)
                fprintf(f, "f %d/%d %d/%d %d/%d\n", b, b, c, c, d, d);
        }
    return fclose(f) == 0;
}

int skin_fixture_uv_square_contains(const skin_fixture_uv_square_t *square, double u, double v)
{
    return u > square->u[0] && u < square->u[1] && v > square->v[0] && v < square->v[1];
}

int skin_fixture_uv_square_beyond(const skin_fixture_uv_square_t *square, double u, double v, double margin_u,
                                  double margin_v)
{
    return u < square->u[0] - margin_u || u > square->u[1] + margin_u || v < square->v[0] - margin_v ||
           v > square->v[1] + margin_v;
}

void skin_fixture_sphere_uv(skin_vec3_t p, double *u, double *v)
{
    double len = sqrt((double)p.x * p.x + (double)p.y * p.y + (double)p.z * p.z);
    *u = atan2(p.x, -p.z) / (2.0 * FIXTURE_PI);
    *u += *u < 0.0 ? 1.0 : 0.0;
    *v = 1.0 - acos(fmax(-1.0, fmin(1.0, p.y / len))) / FIXTURE_PI;
}

int skin_fixture_coefficients_write(const char *path, const skin_fixture_coefficients_t *spec)
{
    skin_context_t ctx = {0};
    const char *names[6] = {"melanin", "blend", "hemoglobin", "ink_r", "ink_g", "ink_b"};
    skin_image_t img = {0};
    int w = spec->width, h = spec->height, channels = spec->ink ? 6 : 3;
    if (skin_image_create(&ctx, &img, w, h, channels, names) != SKIN_OK)
        return 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float *p = skin_image_pixel(&img, x, y);
            p[0] = (float)spec->melanin, p[1] = (float)spec->blend, p[2] = (float)spec->hemoglobin;
            int inside = spec->ink && skin_fixture_uv_square_contains(&spec->ink_square, (x + 0.5) / w,
                                                                      1.0 - (y + 0.5) / h);
            for (int c = 3; c < channels; ++c)
                p[c] = inside ? (float)spec->ink_mua[c - 3] : 0.0f;
        }
    int ok = !spec->ink || (skin_image_set_double(&ctx, &img, "ink_depth_min_mm", spec->ink_depth_mm[0]) == SKIN_OK &&
                            skin_image_set_double(&ctx, &img, "ink_depth_max_mm", spec->ink_depth_mm[1]) == SKIN_OK);
    ok = ok && skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_OK;
    skin_image_destroy(&img);
    return ok;
}

int skin_fixture_coefficients_write_procedural(const char *path, int width, int height, skin_fixture_texel_fn texel,
                                               const void *user)
{
    skin_context_t ctx = {0};
    const char *names[3] = {"melanin", "blend", "hemoglobin"};
    skin_image_t img = {0};
    if (skin_image_create(&ctx, &img, width, height, 3, names) != SKIN_OK)
        return 0;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            texel((x + 0.5) / width, 1.0 - (y + 0.5) / height, user, skin_image_pixel(&img, x, y));
    int ok = skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_OK;
    skin_image_destroy(&img);
    return ok;
}

skin_result_t skin_fixture_voxelize(const char *mesh, const char *coefficients, const char *output,
                                    const skin_fixture_voxelize_options_t *options)
{
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_voxelize_options_t vo = skin_voxelize_options_default();
    vo.mesh_path = mesh;
    vo.coefficients_path = coefficients;
    vo.output_path = output;
    vo.unit_mm = options->unit_mm;
    vo.voxel_mm = options->voxel_mm;
    vo.dermis_voxel_mm = options->dermis_voxel_mm;
    if (options->dermis_depth_mm > 0.0)
        vo.dermis_depth_mm = options->dermis_depth_mm;
    skin_result_t rc = skin_voxelize_run(&ctx, &vo, NULL);
    if (rc != SKIN_OK)
        fprintf(stderr, "  note: %s\n", ctx.message);
    return rc;
}

/* ---------------------------------------------------------------- renders */

skin_result_t skin_fixture_render(const char *json, const skin_fixture_render_options_t *options, skin_film_t **film,
                                  skin_render_summary_t *summary)
{
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    *film = NULL;
    skin_scene_desc_t scene;
    const char *dir = options->dir ? options->dir : skin_fixture_tmp_dir();
    skin_result_t rc = skin_scene_parse(&ctx, options->name, dir, json, &scene);
    if (rc != SKIN_OK) {
        fprintf(stderr, "  note: %s\n", ctx.message);
        return rc;
    }
    skin_render_options_t opt = skin_render_options_default();
    opt.threads = options->threads;
    opt.estimator = options->estimator;
    skin_render_t *r = NULL;
    rc = skin_render_create(&ctx, &scene, &opt, &r);
    if (rc == SKIN_OK)
        rc = skin_film_create(&ctx, scene.camera.width_px, scene.camera.height_px, options->crop, film);
    if (rc == SKIN_OK)
        rc = skin_render_run(&ctx, r, *film, summary);
    if (rc != SKIN_OK) {
        fprintf(stderr, "  note: %s\n", ctx.message);
        skin_film_destroy(film);
    }
    skin_render_destroy(&r);
    skin_scene_desc_destroy(&scene);
    return rc;
}

/* ---------------------------------------------------------------- films */

void skin_fixture_block_sum(const skin_film_t *film, int x0, int y0, int n, int c, double *sum, double *var)
{
    *sum = 0.0, *var = 0.0;
    for (int y = y0; y < y0 + n; ++y)
        for (int x = x0; x < x0 + n; ++x) {
            skin_film_estimate_t e;
            skin_film_estimate(film, x, y, &e);
            *sum += e.beauty[c], *var += e.variance[c];
        }
}

skin_fixture_agreement_t skin_fixture_compare_blocks(const skin_film_t *a, const skin_film_t *b, int n, double bias)
{
    skin_fixture_agreement_t g = {0, 0, 0.0, 0.0, 0.0, 0.0};
    double var_sum = 0.0;
    for (int by = 0; by + n <= a->height; by += n)
        for (int bx = 0; bx + n <= a->width; bx += n)
            for (int c = 0; c < 3; ++c) {
                double sa, sb, va, vb;
                skin_fixture_block_sum(a, bx, by, n, c, &sa, &va);
                skin_fixture_block_sum(b, bx, by, n, c, &sb, &vb);
                double sigma = sqrt(va + vb);
                if (!(sigma > 0.0) || !(sb > 0.0))
                    continue;
                g.compared++;
                g.bad += fabs(sa - sb) > 4.0 * sigma + bias * sb;
                g.mean_rel += (sa - sb) / sb;
                g.mean_abs += fabs(sa - sb) / sb;
                g.block_sigma += sigma / sb;
                var_sum += (sigma / sb) * (sigma / sb);
            }
    if (g.compared) {
        g.mean_rel /= g.compared;
        g.mean_abs /= g.compared;
        g.block_sigma /= g.compared;
        g.mean_sigma = sqrt(var_sum) / g.compared;
    }
    return g;
}

void skin_fixture_window_mean(const skin_film_t *film, int x0, int y0, int x1, int y1, int c,
                              skin_fixture_estimate_t what, double *mean, double *err)
{
    double sum = 0.0, var = 0.0;
    int n = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            skin_film_estimate_t e;
            skin_film_estimate(film, x, y, &e);
            sum += what == SKIN_FIXTURE_SUBSURFACE ? e.subsurface[c] : e.beauty[c];
            var += e.variance[c];
            ++n;
        }
    *mean = sum / n;
    *err = sqrt(var) / n;
}

/* Where film point (fx, fy) lands: on the square, far from it (or off the sphere), or between. */
static skin_fixture_block_class_t point_class(const skin_camera_t *cam, const skin_fixture_uv_square_t *square,
                                              double far_u, double far_v, float fx, float fy)
{
    skin_vec3_t o, d;
    skin_camera_ray(cam, fx, fy, &o, &d);
    double b = skin_vec3_dot(o, d), c = skin_vec3_dot(o, o) - 1.0, disc = b * b - c;
    if (disc <= 0.0)
        return SKIN_FIXTURE_BLOCK_FAR; /* misses the sphere: the sky */
    double t = -b - sqrt(disc), u, v;
    skin_fixture_sphere_uv(skin_vec3((float)(o.x + t * d.x), (float)(o.y + t * d.y), (float)(o.z + t * d.z)), &u, &v);
    if (skin_fixture_uv_square_contains(square, u, v))
        return SKIN_FIXTURE_BLOCK_INSIDE;
    return skin_fixture_uv_square_beyond(square, u, v, far_u, far_v) ? SKIN_FIXTURE_BLOCK_FAR
                                                                      : SKIN_FIXTURE_BLOCK_MIXED;
}

skin_fixture_block_class_t skin_fixture_sphere_block_class(const skin_camera_t *cam,
                                                           const skin_fixture_uv_square_t *square, double far_u,
                                                           double far_v, int x0, int y0, int n)
{
    static const float at[5][2] = {{0.0f, 0.0f}, {1.0f, 0.0f}, {0.0f, 1.0f}, {1.0f, 1.0f}, {0.5f, 0.5f}};
    skin_fixture_block_class_t cls = point_class(cam, square, far_u, far_v, (float)x0, (float)y0);
    for (int y = y0; y < y0 + n; ++y)
        for (int x = x0; x < x0 + n; ++x)
            for (int k = 0; k < 5; ++k)
                if (point_class(cam, square, far_u, far_v, (float)x + at[k][0], (float)y + at[k][1]) != cls)
                    return SKIN_FIXTURE_BLOCK_MIXED;
    return cls;
}
