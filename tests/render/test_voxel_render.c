/*
 * test_voxel_render.c — voxel mode end to end (SPEC §5.3, §6; the voxel issue's tests).
 *
 * A UV sphere with a constant coefficient texture is voxelized (skin_voxelize_run) and
 * rendered in voxel mode and in homogeneous mode with the same fractions: the images
 * agree within 4σ per 4 × 4-pixel block (σ from both films' variance). Local and global
 * majorants give the same image within noise, and local ones do no more coefficient
 * lookups than global ones.
 */
#include <stdio.h>

#include "fixtures.h"
#include "harness.h"
#include "skin/render.h"
#include "skin/voxelize.h"

#define SPHERE_BANDS 32

/* The fractions of the scene's homogeneous mode in every texel of a 16 × 8 texture. */
static const skin_fixture_coefficients_t CONSTANT_COEFFICIENTS = {
    .width = 16, .height = 8, .melanin = 0.05, .blend = 0.6, .hemoglobin = 0.03};

static skin_film_t *render(const char *json, skin_render_summary_t *summary)
{
    skin_fixture_render_options_t how = {.name = "voxel.json", .threads = 2, .estimator = -1};
    skin_film_t *film = NULL;
    SKIN_CHECK(skin_fixture_render(json, &how, &film, summary) == SKIN_OK);
    return film;
}

/* Mean over pixels and channels of the per-pixel variance of the estimate. */
static double mean_variance(const skin_film_t *f)
{
    double sum = 0.0;
    for (int y = 0; y < f->height; ++y)
        for (int x = 0; x < f->width; ++x) {
            skin_film_estimate_t e;
            skin_film_estimate(f, x, y, &e);
            sum += e.variance[0] + e.variance[1] + e.variance[2];
        }
    return sum / (3.0 * f->width * f->height);
}

#define VOXEL_SCENE                                                                                                 \
    "{\"unit_mm\": 10, \"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"fov\": 28, \"resolution\": [24, 24]},"  \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]},"                                             \
    "   {\"type\": \"directional\", \"direction\": [-0.4, -0.5, -1], \"irradiance\": [1.5, 1.5, 1.5]}],"            \
    " \"objects\": [{\"type\": \"skin\", \"mesh\": \"vr_sphere.obj\", \"mode\": \"%s\", \"volume\": \"vr_sphere.nvdb\"," \
    "   \"melanin\": 0.05, \"blend\": 0.6, \"hemoglobin\": 0.03, \"thickness_mm\": 0.1}],"                           \
    " \"integrator\": {\"spp\": %d, \"seed\": 4, \"majorant\": \"%s\", \"estimator\": \"%s\"}}"

static void test_voxel_matches_homogeneous(void)
{
    char obj[1024], coef[1024], vdb[1024];
    skin_fixture_tmp_path(obj, sizeof obj, "vr_sphere.obj");
    skin_fixture_tmp_path(coef, sizeof coef, "vr_coef.exr");
    skin_fixture_tmp_path(vdb, sizeof vdb, "vr_sphere.vdb");
    if (!SKIN_CHECK(skin_fixture_sphere_obj_write(obj, SPHERE_BANDS, 1.0, SKIN_FIXTURE_POLES_ZERO_AREA)) ||
        !SKIN_CHECK(skin_fixture_coefficients_write(coef, &CONSTANT_COEFFICIENTS)))
        return;
    skin_fixture_voxelize_options_t grid = {.unit_mm = 10.0, .voxel_mm = 0.1, .dermis_depth_mm = 2.0};
    if (!SKIN_CHECK(skin_fixture_voxelize(obj, coef, vdb, &grid) == SKIN_OK))
        return;
    char json[4096];
    skin_render_summary_t s_hom, s_local, s_global;
    snprintf(json, sizeof json, VOXEL_SCENE, "homogeneous", 48, "local", "spectral");
    skin_film_t *hom = render(json, &s_hom);
    snprintf(json, sizeof json, VOXEL_SCENE, "voxel", 48, "local", "spectral");
    skin_film_t *local = render(json, &s_local);
    snprintf(json, sizeof json, VOXEL_SCENE, "voxel", 48, "global", "spectral");
    skin_film_t *global = render(json, &s_global);
    skin_render_summary_t s_hero;
    snprintf(json, sizeof json, VOXEL_SCENE, "voxel", 48, "local", "hero");
    skin_film_t *hero = render(json, &s_hero);
    if (hom && local && global && hero) {
        /* Per 4 × 4 block and channel. */
        skin_fixture_agreement_t g = skin_fixture_compare_blocks(hom, local, 4, 0.0);
        SKIN_NOTE("voxel vs homogeneous: %d of %d block-channels beyond 4 sigma", g.bad, g.compared);
        SKIN_CHECK(g.compared > 20);
        SKIN_CHECK(g.bad <= g.compared / 50); /* 4σ: about 0.006 % by chance per block */
        g = skin_fixture_compare_blocks(local, global, 4, 0.0);
        SKIN_NOTE("local vs global majorants: %d of %d block-channels beyond 4 sigma", g.bad, g.compared);
        SKIN_CHECK(g.bad <= g.compared / 50);
        uint64_t lookups_local = s_local.stats.tracking.lookups, lookups_global = s_global.stats.tracking.lookups;
        SKIN_NOTE("lookups: local %llu, global %llu (%.2f x); null collisions local %llu, global %llu",
                  (unsigned long long)lookups_local, (unsigned long long)lookups_global,
                  (double)lookups_global / (double)(lookups_local ? lookups_local : 1),
                  (unsigned long long)s_local.stats.tracking.null_collisions,
                  (unsigned long long)s_global.stats.tracking.null_collisions);
        SKIN_CHECK(lookups_local <= lookups_global);
        SKIN_CHECK(s_local.stats.leaks == 0 && s_local.stats.volume_events > 0);
        /* The hero estimator's null-collision spectral MIS (integrator.c) is unbiased for
         * heterogeneous media too: same image as homogeneous mode within noise. */
        g = skin_fixture_compare_blocks(hom, hero, 4, 0.0);
        SKIN_NOTE("voxel hero vs homogeneous: %d of %d block-channels beyond 4 sigma", g.bad, g.compared);
        SKIN_CHECK(g.bad <= g.compared / 50);
        SKIN_NOTE("mean pixel variance, voxel spectral / voxel hero: %.2f", mean_variance(local) / mean_variance(hero));
    }
    skin_film_destroy(&hero);
    skin_film_destroy(&hom);
    skin_film_destroy(&local);
    skin_film_destroy(&global);
}

int main(void)
{
    SKIN_RUN(test_voxel_matches_homogeneous);
    return skin_test_finish();
}
