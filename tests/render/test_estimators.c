/*
 * test_estimators.c — the default estimator is unbiased: chromatic flights (a channel per
 * flight in proportion to throughput × albedo, mixture weights) with volume NEE through the
 * skin's surface (integrator.c's strategy C, MIS with the surface's A and B) against the
 * previous default, spectral tracking with NEE at surfaces only, rendered with another
 * seed, for every light type (uniform background, environment map, directional, point) and
 * both surfaces (rough; smooth, where the old estimator sees the sky through refraction and
 * volume NEE does not run). Then the media modes, with the new estimator: voxel and uv
 * equal homogeneous on the same mesh with a constant coefficient texture under a sun (with
 * test_uv's and test_voxel_render's mode comparisons under the old estimator, that closes
 * new = old in every mode).
 *
 * Under small lights (the studio map's lamps, directional and point lights) the old
 * estimator's exits are heavy-tailed at roughness 0.35 — the noise volume NEE removes —
 * so that its sample mean sits low by several of its own (underestimated) σ unless run
 * ten times longer: measured at 16 × 16 px, 1280 spp it was 6 % low in G (3.9σ), at
 * 12800 spp within 0.6 % of the new estimator's 1024 spp. Those cases run at roughness
 * 0.9, where the old estimator's variance is finite in practice; the MIS code is the same
 * for every rough surface.
 *
 * Statistics: per channel, the mean over every pixel of the frame (almost all skin) and its
 * standard error from the films' per-pixel variances; the two renders are independent, so
 * |a - b| <= 4 sqrt(err_a² + err_b²). Power: the combined relative error is asserted below
 * 0.75 %, so that a bias of 3 % in any channel fails (4σ < 3 %); 1.1 % under small lights
 * (4.4 %), where the old estimator's share dominates. Measured once by hand: with volume
 * NEE's contribution scaled by 1.03 in integrator.c (about 2.5 % of these images, since C
 * carries most but not all of the subsurface light), the environment case fails in G at
 * +4.5σ and the sun cases sit at +2.5σ to +3.4σ (without it: -1.1σ to +1.4σ). The
 * sanitizer build renders with an eighth of the samples (SKIN_ESTIMATOR_TEST_SPP_DIVISOR=8):
 * it still asserts agreement, not power.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "harness.h"
#include "skin/render.h"

#define SPHERE_BANDS 48
#define POWER_REL 0.0075      /* 4σ below 3 % */
#define POWER_REL_SMALL_LIGHT 0.011 /* the old estimator under small lights: 4σ below 4.4 % */
#define POWER_REL_STRIPED 0.0095    /* red in the dark striped texture: 4σ below 3.8 % */

/* Lights of the cases; "%s" in the environment's is the map's path. */
#define LIGHT_BACKGROUND "{\"type\": \"background\", \"radiance\": [1, 1, 1]}"
#define LIGHT_ENVIRONMENT "{\"type\": \"environment\", \"file\": \"%s\", \"scale\": 1.5}"
#define LIGHT_DIRECTIONAL                                                                                           \
    "{\"type\": \"background\", \"radiance\": [0.1, 0.1, 0.1]},"                                                   \
    " {\"type\": \"directional\", \"direction\": [-0.5, -0.5, -0.7], \"irradiance\": [3, 3, 3]}"
#define LIGHT_POINT                                                                                                 \
    "{\"type\": \"background\", \"radiance\": [0.1, 0.1, 0.1]},"                                                   \
    " {\"type\": \"point\", \"position\": [2, 2, 3], \"intensity\": [40, 40, 40]}"

/* Scene: lights, mode, object keys (shape first), roughness, spp, seed, estimator, nee. */
#define SCENE                                                                                                       \
    "{\"unit_mm\": 10, \"camera\": {\"from\": [0, 0, 4.2], \"to\": [0, 0, 0], \"fov\": 24, \"resolution\": [16, 16]}," \
    " \"lights\": [%s],"                                                                                            \
    " \"objects\": [{\"type\": \"skin\", %s, \"mode\": \"%s\", \"roughness\": %s, \"thickness_mm\": 0.1,"           \
    "   \"melanin\": 0.05, \"blend\": 0.6, \"hemoglobin\": 0.03, \"dermis_depth_mm\": 2}],"                          \
    " \"integrator\": {\"spp\": %d, \"seed\": %d, \"estimator\": \"%s\", \"nee\": \"%s\"}}"

#define SHAPE_SPHERE "\"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 48}"
#define SHAPE_MESH "\"mesh\": \"est_sphere.obj\", \"coefficients\": \"est_constant.exr\", \"volume\": \"est_sphere.nvdb\""

static int spp_divisor(void)
{
    const char *s = getenv("SKIN_ESTIMATOR_TEST_SPP_DIVISOR");
    int d = s ? atoi(s) : 1;
    return d >= 1 ? d : 1;
}

typedef struct pooled {
    double mean[3], err[3];
} pooled_t;

static int render_pooled(const char *json, pooled_t *out, skin_render_summary_t *summary_out)
{
    skin_fixture_render_options_t how = {.name = "estimators.json", .threads = 2, .estimator = -1};
    skin_film_t *film = NULL;
    skin_render_summary_t summary;
    if (!SKIN_CHECK(skin_fixture_render(json, &how, &film, &summary) == SKIN_OK))
        return 0;
    for (int c = 0; c < 3; ++c)
        skin_fixture_window_mean(film, 0, 0, 16, 16, c, SKIN_FIXTURE_BEAUTY, &out->mean[c], &out->err[c]);
    SKIN_CHECK(summary.stats.leaks == 0);
    if (summary_out)
        *summary_out = summary;
    skin_film_destroy(&film);
    return 1;
}

/* a and b agree per channel within 4σ, σ at most `power` of b's mean (full samples only). */
static void check_pooled(const char *what, const char *a_name, const pooled_t *a, const char *b_name,
                         const pooled_t *b, double power)
{
    for (int c = 0; c < 3; ++c) {
        double sigma = sqrt(a->err[c] * a->err[c] + b->err[c] * b->err[c]);
        SKIN_NOTE("%s, channel %d: %s %.5f ± %.5f, %s %.5f ± %.5f, difference %+.2fσ, σ %.3f %%", what, c, a_name,
                  a->mean[c], a->err[c], b_name, b->mean[c], b->err[c], (a->mean[c] - b->mean[c]) / sigma,
                  100.0 * sigma / b->mean[c]);
        SKIN_CHECK_NEAR(a->mean[c], b->mean[c], 4.0 * sigma);
        if (spp_divisor() == 1)
            SKIN_CHECK(sigma <= power * b->mean[c]);
    }
}

/* The new default against the old estimator on one case; spp of each (the old one is noisier). */
static void agree(const char *what, const char *lights, const char *shape, const char *mode, const char *roughness,
                  int spp_new, int spp_old, double power)
{
    char json[4096];
    pooled_t fresh, old;
    skin_render_summary_t summary;
    int d = spp_divisor();
    snprintf(json, sizeof json, SCENE, lights, shape, mode, roughness, spp_new / d, 1, "chromatic", "volume");
    if (!render_pooled(json, &fresh, &summary))
        return;
    SKIN_CHECK(summary.stats.volume_events > 0);
    snprintf(json, sizeof json, SCENE, lights, shape, mode, roughness, spp_old / d, 2, "spectral", "surface");
    if (!render_pooled(json, &old, NULL))
        return;
    check_pooled(what, "new", &fresh, "old", &old, power);
}

static void test_homogeneous_lights(void)
{
    char env[2048], lights[2300];
    const char *source = getenv("SKIN_SOURCE_DIR");
    snprintf(env, sizeof env, "%s/scenes/studio.exr", source && source[0] ? source : ".");
    snprintf(lights, sizeof lights, LIGHT_ENVIRONMENT, env);
    agree("rough 0.35, background", LIGHT_BACKGROUND, SHAPE_SPHERE, "homogeneous", "0.35", 160, 384, POWER_REL);
    agree("rough 0.9, environment", lights, SHAPE_SPHERE, "homogeneous", "0.9", 160, 1280, POWER_REL_SMALL_LIGHT);
    agree("rough 0.9, directional", LIGHT_DIRECTIONAL, SHAPE_SPHERE, "homogeneous", "0.9", 128, 2560,
          POWER_REL_SMALL_LIGHT);
    agree("rough 0.9, point", LIGHT_POINT, SHAPE_SPHERE, "homogeneous", "0.9", 160, 3200, POWER_REL_SMALL_LIGHT);
    agree("smooth, background", LIGHT_BACKGROUND, SHAPE_SPHERE, "homogeneous", "0", 256, 448, POWER_REL);
}

/* Stripes of melanin along u and of hemoglobin along v (fractions of the fixture's
 * procedural texture): melanin 0.01..0.31, hemoglobin 0.005..0.105, blend 0.6. */
static void striped_texel(double u, double v, const void *user, float fractions[3])
{
    (void)user;
    fractions[0] = (float)(0.01 + 0.3 * (0.5 + 0.5 * sin(12.0 * 3.14159265358979 * u)));
    fractions[1] = 0.6f;
    fractions[2] = (float)(0.005 + 0.1 * (0.5 + 0.5 * cos(8.0 * 3.14159265358979 * v)));
}

/*
 * The chromatic estimator's heterogeneous flight (per-channel majorants, MIS over the
 * whole flight) against spectral tracking (one majorant, tracking.c) in voxel and uv mode
 * on a texture that varies across the frame, so that the majorants are loose and null
 * collisions are most of the tentative ones: the flights differ, everything else is the
 * same. Against a 4096-spp pair (seeds 11, 12) the voxel case agreed within 0.4 % in R
 * (-1.7σ) and 0.1 % in G and B. Power, measured once by hand: with every heterogeneous
 * flight's weight scaled by 1.003 (the long red walks compound it to +4 to 5 % of the red
 * image, +0.7 % in G), red fails at +5.7σ (voxel) and +5.2σ (uv).
 */
static void test_heterogeneous_flights(void)
{
    char obj[1024], coef[1024], vdb[1024];
    skin_fixture_tmp_path(obj, sizeof obj, "est_striped.obj");
    skin_fixture_tmp_path(coef, sizeof coef, "est_striped.exr");
    skin_fixture_tmp_path(vdb, sizeof vdb, "est_striped.vdb");
    if (!SKIN_CHECK(skin_fixture_sphere_obj_write(obj, SPHERE_BANDS, 1.0, SKIN_FIXTURE_POLES_ZERO_AREA)) ||
        !SKIN_CHECK(skin_fixture_coefficients_write_procedural(coef, 128, 64, striped_texel, NULL)))
        return;
    skin_fixture_voxelize_options_t grid = {.unit_mm = 10.0, .voxel_mm = 0.2, .dermis_depth_mm = 2.0};
    if (!SKIN_CHECK(skin_fixture_voxelize(obj, coef, vdb, &grid) == SKIN_OK))
        return;
    const char *shape = "\"mesh\": \"est_striped.obj\", \"coefficients\": \"est_striped.exr\","
                        " \"volume\": \"est_striped.nvdb\"";
    const char *modes[] = {"voxel", "uv"};
    const int spp_fresh[] = {512, 320}, spp_old[] = {384, 320};
    int d = spp_divisor();
    for (int m = 0; m < 2; ++m) {
        char json[4096], what[128];
        pooled_t fresh, old;
        snprintf(json, sizeof json, SCENE, LIGHT_DIRECTIONAL, shape, modes[m], "0.35", spp_fresh[m] / d, 6,
                 "chromatic", "volume");
        int ok = render_pooled(json, &fresh, NULL);
        snprintf(json, sizeof json, SCENE, LIGHT_DIRECTIONAL, shape, modes[m], "0.35", spp_old[m] / d, 7,
                 "spectral", "volume");
        ok &= render_pooled(json, &old, NULL);
        snprintf(what, sizeof what, "%s, striped texture, sun: chromatic vs spectral flights", modes[m]);
        if (ok)
            check_pooled(what, "chromatic", &fresh, "spectral", &old, POWER_REL_STRIPED);
    }
    const char *names[] = {"est_striped.obj", "est_striped.exr", "est_striped.vdb", "est_striped.nvdb",
                           "est_striped.nvdb.json"};
    skin_fixture_tmp_remove(names, sizeof names / sizeof names[0]);
}

static void test_media_modes(void)
{
    char obj[1024], coef[1024], vdb[1024];
    skin_fixture_tmp_path(obj, sizeof obj, "est_sphere.obj");
    skin_fixture_tmp_path(coef, sizeof coef, "est_constant.exr");
    skin_fixture_tmp_path(vdb, sizeof vdb, "est_sphere.vdb");
    skin_fixture_coefficients_t constant = {.width = 128, .height = 64, .melanin = 0.05, .blend = 0.6, .hemoglobin = 0.03};
    if (!SKIN_CHECK(skin_fixture_sphere_obj_write(obj, SPHERE_BANDS, 1.0, SKIN_FIXTURE_POLES_ZERO_AREA)) ||
        !SKIN_CHECK(skin_fixture_coefficients_write(coef, &constant)))
        return;
    skin_fixture_voxelize_options_t grid = {.unit_mm = 10.0, .voxel_mm = 0.2, .dermis_depth_mm = 2.0};
    if (!SKIN_CHECK(skin_fixture_voxelize(obj, coef, vdb, &grid) == SKIN_OK))
        return;
    pooled_t hom, voxel, uv;
    char json[4096];
    int d = spp_divisor();
    snprintf(json, sizeof json, SCENE, LIGHT_DIRECTIONAL, SHAPE_MESH, "homogeneous", "0.35", 512 / d, 3, "chromatic",
             "volume");
    int ok = render_pooled(json, &hom, NULL);
    snprintf(json, sizeof json, SCENE, LIGHT_DIRECTIONAL, SHAPE_MESH, "voxel", "0.35", 512 / d, 4, "chromatic",
             "volume");
    ok &= render_pooled(json, &voxel, NULL);
    snprintf(json, sizeof json, SCENE, LIGHT_DIRECTIONAL, SHAPE_MESH, "uv", "0.35", 320 / d, 5, "chromatic",
             "volume");
    ok &= render_pooled(json, &uv, NULL);
    if (ok) {
        check_pooled("voxel vs homogeneous (constant texture, sun)", "voxel", &voxel, "homogeneous", &hom, POWER_REL);
        check_pooled("uv vs homogeneous (constant texture, sun)", "uv", &uv, "homogeneous", &hom, POWER_REL);
    }
    const char *names[] = {"est_sphere.obj", "est_constant.exr", "est_sphere.vdb", "est_sphere.nvdb",
                           "est_sphere.nvdb.json"};
    skin_fixture_tmp_remove(names, sizeof names / sizeof names[0]);
}

int main(void)
{
    SKIN_RUN(test_homogeneous_lights);
    SKIN_RUN(test_media_modes);
    SKIN_RUN(test_heterogeneous_flights);
    return skin_test_finish();
}
