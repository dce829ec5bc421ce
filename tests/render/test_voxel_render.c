/*
 * test_voxel_render.c — voxel mode end to end (SPEC §5.3, §6; the voxel issue's tests).
 *
 * A UV sphere with a constant coefficient texture is voxelized (skin_voxelize_run) and
 * rendered in homogeneous mode with the same fractions and in voxel mode four ways (local
 * majorants, the global majorant, the hero estimator, the default chromatic estimator) at
 * 120 spp, every film with its own seed so that the films are independent (fixtures.h);
 * the homogeneous film, cheaper, at twice the spp. Each voxel film equals the homogeneous
 * one:
 *
 *   - pooled: per channel, the mean over the whole frame (the sphere fills it) differs from
 *     the homogeneous film's by at most 4σ, σ = sqrt(err_a² + err_b²) from the films'
 *     per-pixel variances; and 4σ stays below 3 % of the mean (asserted at full samples), so a
 *     3 % bias fails;
 *   - per 4 × 4 block and channel within 4σ (at most 1 in 50 beyond: local structure);
 *
 * and local majorants do no more coefficient lookups than the global one.
 *
 * Power, measured once by hand (release build, full samples): with every camera sample's
 * beauty scaled by 1.03 when the scene's skin is a voxel grid (a wrapper around
 * skin_integrator_sample in integrator.c, removed again), the pooled check failed in every
 * channel of all three voxel films — local R/G/B +5.3σ/+6.0σ/+5.0σ, global +7.7σ/+6.6σ/
 * +4.4σ, hero +4.5σ/+6.0σ/+5.5σ (9 of 9 checks) — where without it they sit at -0.9σ to
 * +1.5σ; the block test passed with the injection (0 of 108 block-channels beyond 4σ: a
 * block's σ is 3-4 % of its value). The chromatic film came later (with the estimator's
 * per-channel majorants in voxel media); its σ is asserted the same way (0.45-0.61 %).
 *
 * SKIN_VOXEL_TEST_SPP_DIVISOR (an integer >= 1, the sanitizer build's 8) divides every spp:
 * agreement is still asserted, power is not.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fixtures.h"
#include "harness.h"
#include "skin/render.h"
#include "skin/voxelize.h"

#define SPHERE_BANDS 32
#define RESOLUTION 24
#define POWER_REL 0.0075 /* 4σ of the pooled difference below 3 % */

/* The fractions of the scene's homogeneous mode in every texel of a 16 × 8 texture. */
static const skin_fixture_coefficients_t CONSTANT_COEFFICIENTS = {
    .width = 16, .height = 8, .melanin = 0.05, .blend = 0.6, .hemoglobin = 0.03};

static int spp_divisor(void)
{
    const char *s = getenv("SKIN_VOXEL_TEST_SPP_DIVISOR");
    int d = s ? atoi(s) : 1;
    return d >= 1 ? d : 1;
}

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

/* Film a against the homogeneous film b: pooled means per channel within 4σ, with power. */
static void check_pooled(const char *what, const skin_film_t *a, const skin_film_t *b)
{
    for (int c = 0; c < 3; ++c) {
        double ma, ea, mb, eb;
        skin_fixture_window_mean(a, 0, 0, RESOLUTION, RESOLUTION, c, SKIN_FIXTURE_BEAUTY, &ma, &ea);
        skin_fixture_window_mean(b, 0, 0, RESOLUTION, RESOLUTION, c, SKIN_FIXTURE_BEAUTY, &mb, &eb);
        double sigma = sqrt(ea * ea + eb * eb);
        SKIN_NOTE("%s, channel %d: %.5f ± %.5f, homogeneous %.5f ± %.5f, difference %+.2fσ, σ %.3f %%", what, c, ma, ea,
                  mb, eb, (ma - mb) / sigma, 100.0 * sigma / mb);
        SKIN_CHECK_NEAR(ma, mb, 4.0 * sigma);
        if (spp_divisor() == 1)
            SKIN_CHECK(sigma <= POWER_REL * mb);
    }
}

static void check_blocks(const char *what, const skin_film_t *a, const skin_film_t *b)
{
    skin_fixture_agreement_t g = skin_fixture_compare_blocks(a, b, 4, 0.0);
    SKIN_NOTE("%s: %d of %d block-channels beyond 4 sigma (block sigma %.3f)", what, g.bad, g.compared,
              g.block_sigma);
    SKIN_CHECK(g.compared > 20);
    SKIN_CHECK(g.bad <= g.compared / 50); /* 4σ: about 0.006 % by chance per block */
}

/* A 16° field of view: the sphere fills the 24 × 24 frame. Lit by the sky alone (a sun
 * doubles the noise). Mode, spp, seed, majorant, estimator. */
#define VOXEL_SCENE                                                                                                 \
    "{\"unit_mm\": 10, \"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"fov\": 16, \"resolution\": [24, 24]},"  \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]}],"                                            \
    " \"objects\": [{\"type\": \"skin\", \"mesh\": \"vr_sphere.obj\", \"mode\": \"%s\", \"volume\": \"vr_sphere.nvdb\"," \
    "   \"melanin\": 0.05, \"blend\": 0.6, \"hemoglobin\": 0.03, \"thickness_mm\": 0.1}],"                           \
    " \"integrator\": {\"spp\": %d, \"seed\": %d, \"majorant\": \"%s\", \"estimator\": \"%s\"}}"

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
    int spp = 120 / spp_divisor(); /* each voxel film; the homogeneous one (cheaper) gets twice as many */
    char json[4096];
    skin_render_summary_t s_hom, s_local, s_global, s_hero, s_chromatic;
    snprintf(json, sizeof json, VOXEL_SCENE, "homogeneous", 2 * spp, 1, "local", "spectral");
    skin_film_t *hom = render(json, &s_hom);
    snprintf(json, sizeof json, VOXEL_SCENE, "voxel", spp, 2, "local", "spectral");
    skin_film_t *local = render(json, &s_local);
    snprintf(json, sizeof json, VOXEL_SCENE, "voxel", spp, 3, "global", "spectral");
    skin_film_t *global = render(json, &s_global);
    snprintf(json, sizeof json, VOXEL_SCENE, "voxel", spp, 4, "local", "hero");
    skin_film_t *hero = render(json, &s_hero);
    snprintf(json, sizeof json, VOXEL_SCENE, "voxel", spp, 5, "local", "chromatic");
    skin_film_t *chromatic = render(json, &s_chromatic);
    if (hom && local && global && hero && chromatic) {
        SKIN_NOTE("%d spp; seconds: homogeneous %.2f, local %.2f, global %.2f, hero %.2f, chromatic %.2f", spp,
                  s_hom.seconds, s_local.seconds, s_global.seconds, s_hero.seconds, s_chromatic.seconds);
        check_pooled("voxel (local majorants)", local, hom);
        check_pooled("voxel (global majorant)", global, hom);
        /* The hero estimator's null-collision spectral MIS (integrator.c) is unbiased for
         * heterogeneous media too. */
        check_pooled("voxel (hero)", hero, hom);
        /* The default estimator: in voxel media, spectral tracking against per-channel majorants. */
        check_pooled("voxel (chromatic, the default)", chromatic, hom);
        check_blocks("voxel vs homogeneous", local, hom);
        check_blocks("local vs global majorants", local, global);
        check_blocks("voxel hero vs homogeneous", hero, hom);
        uint64_t lookups_local = s_local.stats.tracking.lookups, lookups_global = s_global.stats.tracking.lookups;
        SKIN_NOTE("lookups: local %llu, global %llu (%.2f x); null collisions local %llu, global %llu",
                  (unsigned long long)lookups_local, (unsigned long long)lookups_global,
                  (double)lookups_global / (double)(lookups_local ? lookups_local : 1),
                  (unsigned long long)s_local.stats.tracking.null_collisions,
                  (unsigned long long)s_global.stats.tracking.null_collisions);
        SKIN_CHECK(lookups_local <= lookups_global);
        SKIN_CHECK(s_local.stats.leaks == 0 && s_local.stats.volume_events > 0);
        SKIN_NOTE("mean pixel variance, voxel spectral / voxel hero: %.2f", mean_variance(local) / mean_variance(hero));
    }
    skin_film_destroy(&hero);
    skin_film_destroy(&chromatic);
    skin_film_destroy(&hom);
    skin_film_destroy(&local);
    skin_film_destroy(&global);
}

int main(void)
{
    SKIN_RUN(test_voxel_matches_homogeneous);
    return skin_test_finish();
}
