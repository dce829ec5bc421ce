/*
 * test_render.c — the path tracer end to end on small scenes (SPEC §6, §9).
 *
 *   - white furnace: a non-absorbing closed skin object under a uniform sky returns the
 *     sky in every pixel (index-matched; smooth ior 1.4; rough ior 1.4);
 *   - the large box's centre patch, seen from above by an orthographic camera under a
 *     uniform sky, reproduces the slab simulator's Rd (reciprocity, SPEC §7);
 *   - determinism: one and two threads give bit-identical pixel sums; a crop equals
 *     the same window of the full frame.
 * Monte Carlo tolerances: 4 estimated standard errors (from the film's own variance).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fixtures.h"
#include "harness.h"
#include "skin/bio.h"
#include "skin/render.h"
#include "skin/slab.h"

/* Render a scene given as JSON text into a new film (relative paths from "."). */
static skin_film_t *render_text_with(const char *json, int threads, const skin_film_crop_t *crop, int estimator,
                                     skin_render_summary_t *summary)
{
    skin_fixture_render_options_t how = {
        .name = "test.json", .dir = ".", .threads = threads, .estimator = estimator, .crop = crop};
    skin_film_t *film = NULL;
    SKIN_CHECK(skin_fixture_render(json, &how, &film, summary) == SKIN_OK);
    return film;
}

static skin_film_t *render_text(const char *json, int threads, const skin_film_crop_t *crop,
                                skin_render_summary_t *summary)
{
    return render_text_with(json, threads, crop, -1, summary);
}

#define FURNACE_SCENE                                                                                               \
    "{\"unit_mm\": 10, \"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"fov\": 30, \"resolution\": [24, 24]},"  \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]}],"                                            \
    " \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 32},"   \
    "   \"ior\": %s, \"roughness\": %s, \"thickness_mm\": 0.5,"                                                       \
    "   \"mu_a_epidermis\": [0, 0, 0], \"mu_s_epidermis\": %s,"                                                     \
    "   \"mu_a_dermis\": [0, 0, 0], \"mu_s_dermis\": %s}],"                                                         \
    " \"integrator\": {\"spp\": %d, \"seed\": 7, \"max_depth\": 0}}"

/* exact: grey scattering, so every path's throughput stays 1 and each pixel is the sky;
 * otherwise chromatic scattering (spectral tracking weights vary) and a 4σ test. */
static void furnace(const char *ior, const char *roughness, int spp, int exact)
{
    char json[2048];
    const char *mus_e = exact ? "[3, 3, 3]" : "[2, 3, 4]", *mus_d = exact ? "[1.5, 1.5, 1.5]" : "[1, 1.5, 2]";
    snprintf(json, sizeof json, FURNACE_SCENE, ior, roughness, mus_e, mus_d, spp);
    skin_render_summary_t summary;
    skin_film_t *film = render_text(json, 2, NULL, &summary);
    if (!film)
        return;
    double worst = 0.0;
    for (int c = 0; c < 3; ++c) {
        double mean, err;
        skin_fixture_window_mean(film, 6, 6, 18, 18, c, SKIN_FIXTURE_BEAUTY, &mean, &err); /* on the sphere */
        SKIN_NOTE("furnace ior %s roughness %s channel %d: %.5f ± %.5f", ior, roughness, c, mean, err);
        SKIN_CHECK_NEAR(mean, 1.0, exact ? 1e-4 : 4.0 * err + 1e-4);
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 24; ++x) {
                skin_film_estimate_t e;
                skin_film_estimate(film, x, y, &e);
                worst = fmax(worst, fabs(e.beauty[c] - 1.0));
            }
    }
    if (exact)
        SKIN_CHECK(worst < 1e-3); /* every path returns exactly the sky */
    SKIN_CHECK(summary.stats.leaks == 0);
    SKIN_CHECK(summary.stats.volume_events > 0);
    skin_film_destroy(&film);
}

static void test_white_furnace(void)
{
    furnace("1.0", "0.35", 4, 1);  /* index-matched: the surface does nothing */
    furnace("1.4", "0", 4, 1);     /* smooth Fresnel: R + T/eta^2 weights, exact per path */
    furnace("1.0", "0.35", 64, 0); /* chromatic media: spectral tracking on average */
    furnace("1.4", "0.35", 64, 0); /* rough interface (multiple-scattering compensated) */
}

static void test_box_matches_slab(void)
{
    /* A 60 mm box (scene unit = 1 mm), viewed straight down its top face. */
    const char *json =
        "{\"unit_mm\": 1, \"camera\": {\"type\": \"orthographic\", \"from\": [0, 10, 0], \"to\": [0, 0, 0],"
        " \"up\": [0, 0, -1], \"width\": 2, \"resolution\": [8, 8]},"
        " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]}],"
        " \"objects\": [{\"type\": \"skin\", \"box\": {\"min\": [-30, -60, -30], \"max\": [30, 0, 30]},"
        "   \"melanin\": 0.02, \"blend\": 0.5, \"hemoglobin\": 0.025, \"ior\": 1.4, \"roughness\": 0.35}],"
        " \"integrator\": {\"spp\": 256, \"seed\": 3}}";
    skin_context_t ctx = {0};
    skin_slab_params_t p = skin_slab_params_default();
    /* The box's biology through the same model the renderer uses. */
    skin_bio_params_t bio = {0.02, 0.5, 0.025, SKIN_BIO_DEFAULT_OXYGENATION, 0.0};
    skin_bio_optics_t optics;
    SKIN_CHECK(skin_bio_compute(&ctx, &bio, &optics) == SKIN_OK);
    memcpy(p.mu_a_epidermis, optics.mu_a_epidermis, sizeof optics.mu_a_epidermis);
    memcpy(p.mu_s_epidermis, optics.mu_s_epidermis, sizeof optics.mu_s_epidermis);
    memcpy(p.mu_a_dermis, optics.mu_a_dermis, sizeof optics.mu_a_dermis);
    memcpy(p.mu_s_dermis, optics.mu_s_dermis, sizeof optics.mu_s_dermis);
    p.paths = 100000;
    p.threads = 2;
    skin_slab_result_t slab;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &slab) == SKIN_OK);
    const char *names[4] = {"spectral", "per-channel", "hero", "chromatic"};
    for (int estimator = 0; estimator < 4; ++estimator) {
        skin_render_summary_t summary;
        skin_film_t *film = render_text_with(json, 2, NULL, estimator, &summary);
        if (!film)
            return;
        for (int c = 0; c < 3; ++c) {
            double mean, err;
            skin_fixture_window_mean(film, 0, 0, 8, 8, c, SKIN_FIXTURE_SUBSURFACE, &mean, &err);
            double sigma = sqrt(err * err + slab.rd_stderr[c] * slab.rd_stderr[c]);
            SKIN_NOTE("box centre subsurface (%s) channel %d: %.5f ± %.5f, slab Rd %.5f ± %.5f", names[estimator], c,
                      mean, err, slab.rd[c], slab.rd_stderr[c]);
            SKIN_CHECK_NEAR(mean, slab.rd[c], 4.0 * sigma);
        }
        skin_film_destroy(&film);
    }
}

#define SMALL_SCENE                                                                                                 \
    "{\"unit_mm\": 10, \"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"fov\": 30, \"resolution\": [40, 24]},"  \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [0.3, 0.3, 0.3]},"                                       \
    "   {\"type\": \"directional\", \"direction\": [-0.3, -0.5, -1], \"irradiance\": [2, 2, 2]}],"                 \
    " \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 24},"   \
    "   \"melanin\": 0.05, \"blend\": 0.7, \"hemoglobin\": 0.03}],"                                                  \
    " \"integrator\": {\"spp\": 3, \"seed\": 11}}"

static void test_determinism_and_crop(void)
{
    skin_render_summary_t s1, s2, s3;
    skin_film_t *one = render_text(SMALL_SCENE, 1, NULL, &s1);
    skin_film_t *two = render_text(SMALL_SCENE, 2, NULL, &s2);
    skin_film_crop_t crop = {7, 5, 29, 19};
    skin_film_t *part = render_text(SMALL_SCENE, 2, &crop, &s3);
    if (!one || !two || !part) {
        skin_film_destroy(&one);
        skin_film_destroy(&two);
        skin_film_destroy(&part);
        return;
    }
    SKIN_CHECK(memcmp(one->pixels, two->pixels, sizeof *one->pixels * (size_t)(one->width * one->height)) == 0);
    int same = 1;
    for (int y = crop.y0; y < crop.y1; ++y)
        for (int x = crop.x0; x < crop.x1; ++x)
            same &= memcmp(skin_film_pixel(one, x, y), skin_film_pixel(part, x, y), sizeof(skin_film_pixel_t)) == 0;
    SKIN_CHECK(same);
    SKIN_CHECK(s1.spp == 3 && s3.spp == 3);
    /* Skin reflects more red than blue: over the sphere's middle (16 x 12 px, 3 spp), not
     * one pixel, whose 3 samples may say either. */
    double red, red_err, blue, blue_err;
    skin_fixture_window_mean(one, 12, 6, 28, 18, 0, SKIN_FIXTURE_BEAUTY, &red, &red_err);
    skin_fixture_window_mean(one, 12, 6, 28, 18, 2, SKIN_FIXTURE_BEAUTY, &blue, &blue_err);
    SKIN_CHECK(red - blue > 4.0 * sqrt(red_err * red_err + blue_err * blue_err));
    skin_film_destroy(&one);
    skin_film_destroy(&two);
    skin_film_destroy(&part);
}

int main(void)
{
    SKIN_RUN(test_white_furnace);
    SKIN_RUN(test_box_matches_slab);
    SKIN_RUN(test_determinism_and_crop);
    return skin_test_finish();
}
