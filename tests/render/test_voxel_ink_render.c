/*
 * test_voxel_ink_render.c — a tattoo rendered in voxel mode (the ink issue's render test).
 *
 * A UV sphere of radius 1 scene unit = 40 mm is voxelized twice (0.5 mm voxels) from the
 * same constant melanin 0.02, blend 0.6 and hemoglobin 0.01: once plain, once with a
 * square of tattoo ink (±35° in longitude and latitude; μa 1.5, 4, 6 mm⁻¹ in R, G, B,
 * 0.12 .. 0.9 mm deep, just under the 0.1 mm epidermis). The camera sees the square on
 * one side of the disc and plain skin on the other. Both are rendered under a white sky
 * with different seeds (independent images, so the variances of the block means add).
 * Over the square every 8 × 8 block is darker by more than 4σ in red and green, the
 * light that reaches the ink band; blue mostly returns from the epidermis and the top of
 * the dermis, above the ink, and must only not come out brighter over the whole square
 * (ink only absorbs). Blocks far from it (8 mm or more
 * outside, about four red diffusion lengths) agree within 4σ. A block belongs to a class
 * only when the corners and centre of all its pixels do (analytic hit on the unit sphere,
 * UV as src/host/shapes.c: skin_fixture_sphere_block_class).
 */
#include <math.h>
#include <stdio.h>

#include "fixtures.h"
#include "harness.h"
#include "skin/camera.h"
#include "skin/render.h"
#include "skin/voxelize.h"

#define BANDS 48
#define RES 64
#define BLOCK 8
#ifndef SPP
#define SPP 16
#endif

static const skin_fixture_uv_square_t INK = {{0.2778, 0.4722}, {0.3056, 0.6944}}; /* ±35° about u = 0.375 */
static const double INK_MUA[3] = {1.5, 4.0, 6.0};
static const double FAR_U = 0.0318, FAR_V = 0.0637; /* "far": 8 mm outside the square (6.6 mm in u at 35°) */
static const float CAMERA_FROM[3] = {0.4357787f, 0.0f, 4.9809735f}; /* distance 5 toward u = 0.486, v = 0.5 */
#define CAMERA_FOV 24.5f

/* Constant fractions, and with `ink` the square of ink and its depth band. */
static int write_coefficients(const char *path, int ink)
{
    skin_fixture_coefficients_t spec = {.width = 256, .height = 128, .melanin = 0.02, .blend = 0.6,
                                        .hemoglobin = 0.01, .ink = ink, .ink_square = INK,
                                        .ink_mua = {INK_MUA[0], INK_MUA[1], INK_MUA[2]},
                                        .ink_depth_mm = {0.12, 0.9}};
    return skin_fixture_coefficients_write(path, &spec);
}

static int voxelize(const char *obj, const char *coef, const char *vdb)
{
    skin_fixture_voxelize_options_t grid = {.unit_mm = 40.0, .voxel_mm = 0.5};
    return skin_fixture_voxelize(obj, coef, vdb, &grid) == SKIN_OK;
}

#define INK_SCENE                                                                                                   \
    "{\"unit_mm\": 40, \"camera\": {\"from\": [%.7f, %.7f, %.7f], \"to\": [0, 0, 0], \"fov\": %g, "                \
    "\"resolution\": [%d, %d]},"                                                                                    \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]}],"                                            \
    " \"objects\": [{\"type\": \"skin\", \"mesh\": \"ink_sphere.obj\", \"mode\": \"voxel\", \"volume\": \"%s\","   \
    "   \"thickness_mm\": 0.1}],"                                                                                   \
    " \"integrator\": {\"spp\": %d, \"seed\": %d}}"

static skin_film_t *render(const char *volume, int seed)
{
    char json[4096];
    snprintf(json, sizeof json, INK_SCENE, CAMERA_FROM[0], CAMERA_FROM[1], CAMERA_FROM[2], CAMERA_FOV, RES, RES,
             volume, SPP, seed);
    skin_fixture_render_options_t how = {.name = "ink.json", .threads = 2, .estimator = -1};
    skin_film_t *film = NULL;
    skin_render_summary_t summary;
    SKIN_CHECK(skin_fixture_render(json, &how, &film, &summary) == SKIN_OK);
    return film;
}

static void test_ink_darkens_only_the_square(void)
{
    char obj[1024], plain[1024], inked[1024], vdb_plain[1024], vdb_ink[1024];
    skin_fixture_tmp_path(obj, sizeof obj, "ink_sphere.obj");
    skin_fixture_tmp_path(plain, sizeof plain, "ink_plain_coef.exr");
    skin_fixture_tmp_path(inked, sizeof inked, "ink_coef.exr");
    skin_fixture_tmp_path(vdb_plain, sizeof vdb_plain, "ink_plain.vdb");
    skin_fixture_tmp_path(vdb_ink, sizeof vdb_ink, "ink_tattoo.vdb");
    if (!SKIN_CHECK(skin_fixture_sphere_obj_write(obj, BANDS, 1.0, SKIN_FIXTURE_POLES_ZERO_AREA) &&
                    write_coefficients(plain, 0) && write_coefficients(inked, 1)) ||
        !SKIN_CHECK(voxelize(obj, plain, vdb_plain) && voxelize(obj, inked, vdb_ink)))
        return;
    /* Different seeds: the two images are independent, so their variances add. */
    skin_film_t *a = render("ink_plain.nvdb", 9), *b = render("ink_tattoo.nvdb", 10);
    if (!a || !b) {
        skin_film_destroy(&a);
        skin_film_destroy(&b);
        return;
    }
    skin_camera_t cam = skin_camera_make(0, skin_vec3(CAMERA_FROM[0], CAMERA_FROM[1], CAMERA_FROM[2]),
                                         skin_vec3(0.0f, 0.0f, 0.0f), skin_vec3(0.0f, 1.0f, 0.0f), CAMERA_FOV, 0.0f,
                                         RES, RES);
    int ink_blocks = 0, ink_darker = 0, far_compared = 0, far_bad = 0;
    double square_plain[3] = {0, 0, 0}, square_ink[3] = {0, 0, 0}, square_var[3] = {0, 0, 0};
    for (int by = 0; by + BLOCK <= RES; by += BLOCK)
        for (int bx = 0; bx + BLOCK <= RES; bx += BLOCK) {
            skin_fixture_block_class_t cls = skin_fixture_sphere_block_class(&cam, &INK, FAR_U, FAR_V, bx, by, BLOCK);
            if (cls == SKIN_FIXTURE_BLOCK_MIXED)
                continue;
            for (int c = 0; c < 3; ++c) {
                double sa, sb, va, vb;
                skin_fixture_block_sum(a, bx, by, BLOCK, c, &sa, &va);
                skin_fixture_block_sum(b, bx, by, BLOCK, c, &sb, &vb);
                double sigma = sqrt(va + vb);
                if (cls == SKIN_FIXTURE_BLOCK_INSIDE) {
                    ink_blocks += c == 0;
                    ink_darker += c < 2 && sa - sb > 4.0 * sigma;
                    square_plain[c] += sa, square_ink[c] += sb, square_var[c] += va + vb;
                } else if (sigma > 0.0) {
                    far_compared++;
                    far_bad += fabs(sa - sb) > 4.0 * sigma;
                }
            }
        }
    /* Red and green reach the ink band: every block darker. Blue mostly returns from the
     * epidermis and the top of the dermis, above the ink (about 10 % darker over the
     * square, 3σ at these samples): ink only absorbs, so it must not come out brighter. */
    double sigmas[3];
    for (int c = 0; c < 3; ++c)
        sigmas[c] = (square_plain[c] - square_ink[c]) / sqrt(square_var[c] > 0.0 ? square_var[c] : 1.0);
    SKIN_NOTE("ink: %d blocks over the square, %d of %d darker beyond 4 sigma in red and green; over the square "
              "inked / plain = R %.2f, G %.2f, B %.2f (%.1f, %.1f, %.1f sigma); far: %d of %d block-channels beyond "
              "4 sigma",
              ink_blocks, ink_darker, 2 * ink_blocks, square_ink[0] / square_plain[0], square_ink[1] / square_plain[1],
              square_ink[2] / square_plain[2], sigmas[0], sigmas[1], sigmas[2], far_bad, far_compared);
    SKIN_CHECK(ink_blocks >= 2 && ink_darker == 2 * ink_blocks);
    SKIN_CHECK(sigmas[2] > -4.0);
    SKIN_CHECK(far_compared >= 24 && far_bad <= far_compared / 50); /* 4σ: ~0.006 % by chance per block */
    skin_film_destroy(&a);
    skin_film_destroy(&b);
}

static void remove_fixtures(void)
{
    static const char *const files[] = {"ink_sphere.obj", "ink_plain_coef.exr", "ink_coef.exr",
                                        "ink_plain.vdb", "ink_plain.nvdb", "ink_plain.nvdb.json",
                                        "ink_tattoo.vdb", "ink_tattoo.nvdb", "ink_tattoo.nvdb.json"};
    skin_fixture_tmp_remove(files, sizeof files / sizeof files[0]);
}

int main(void)
{
    SKIN_RUN(test_ink_darkens_only_the_square);
    remove_fixtures();
    return skin_test_finish();
}
