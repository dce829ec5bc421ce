/*
 * test_analytic.c — the lights, diffuse objects, normal maps, Russian roulette and the hero
 * estimator end to end, each against a value the renderer does not compute (SPEC §6, §9):
 *
 *   - a diffuse sphere under a uniform environment map (an EXR written here) returns
 *     albedo × radiance in every pixel (energy balance: a convex object sees only the sky);
 *   - a diffuse plane (the top of a large box, seen straight down) under a map whose
 *     radiance varies with latitude, bright below the horizon, returns albedo × Σ over the
 *     upper rows of L_row (sin² θ1 − sin² θ0): the map's irradiance integrated here from
 *     its texels (light.h: nearest texels, row 0 straight up), so the map's orientation, its
 *     sin θ Jacobian and its importance sampling are all checked;
 *   - the same plane under a point light straight above returns albedo / π × I h / (h² + r²)^1.5
 *     (integrated over each pixel's footprint here) and under a directional light
 *     albedo / π × E cos θ;
 *   - a flat tangent-space normal map (0.5, 0.5, 1, an EXR) gives the same image as none
 *     (pooled means, independent seeds), and one tilted by 30° towards +v turns the first-hit
 *     normal AOV by 30° in every pixel (against the flat map's render with the same seed:
 *     the same first hits) and, at the frame's centre (the bitangent +v is world +y there),
 *     lifts it by sin 30° in y;
 *   - Russian roulette from the first bounce (rr_depth 1) on the diffuse sphere under a sky
 *     (a furnace with albedo: every survivor carries 1/q) still returns albedo × radiance,
 *     with more variance than without roulette (it triggered); and inside skin (an absorbing,
 *     index-matched sphere) it returns the image of a render without roulette, with fewer
 *     scattering events per path;
 *   - white furnaces for the hero estimator: grey scattering returns the sky exactly in every
 *     pixel, chromatic scattering on average (4σ).
 *
 * Monte Carlo checks: pooled per-channel means over the frame with their standard error from
 * the film's variance, |mean − expected| <= 4σ (+ a stated quadrature or facet bound), and
 * σ below 0.75 % of the expected value (4σ below 3 %: a 3 % bias fails) where asserted.
 * Power, measured once by hand (release, full samples): with the diffuse albedo scaled by
 * 1.03 inside shade_diffuse (integrator.c; removed again) all 15 diffuse checks failed —
 * uniform map +15.6σ, latitude map +15.7σ/+45σ/+5.2σ, point light +18.2σ, directional
 * exactly 3 % off (its estimate has no noise), roulette +6.6σ — where without it they sit
 * within ±2.2σ. The skin, normal-map and hero checks assert σ <= 0.75 % instead.
 * SKIN_ANALYTIC_TEST_SPP_DIVISOR (the sanitizer build's 8) divides every spp: agreement is
 * still asserted, power is not.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "harness.h"
#include "skin/image.h"
#include "skin/render.h"

#define PI 3.14159265358979323846
#define POWER_REL 0.0075 /* σ at most this share of the expected value: 4σ below 3 % */

static int spp_divisor(void)
{
    const char *s = getenv("SKIN_ANALYTIC_TEST_SPP_DIVISOR");
    int d = s ? atoi(s) : 1;
    return d >= 1 ? d : 1;
}

static int spp(int full) { return full / spp_divisor() > 0 ? full / spp_divisor() : 1; }

static skin_film_t *render(const char *json, skin_render_summary_t *summary)
{
    /* One thread: every frame here is a single 16 × 16 tile, which a second thread would wait on. */
    skin_fixture_render_options_t how = {.name = "analytic.json", .threads = 1, .estimator = -1};
    skin_film_t *film = NULL;
    skin_render_summary_t local;
    SKIN_CHECK(skin_fixture_render(json, &how, &film, summary ? summary : &local) == SKIN_OK);
    return film;
}

typedef struct pooled {
    double mean[3], err[3];
} pooled_t;

static pooled_t pool(const skin_film_t *film)
{
    pooled_t p;
    for (int c = 0; c < 3; ++c)
        skin_fixture_window_mean(film, film->crop.x0, film->crop.y0, film->crop.x1, film->crop.y1, c,
                                 SKIN_FIXTURE_BEAUTY, &p.mean[c], &p.err[c]);
    return p;
}

/* The film's pooled means against expected[c] within 4σ + slack × expected; with power, σ
 * at most POWER_REL of it (full samples only). */
static void check_expected(const char *what, const skin_film_t *film, const double expected[3], double slack,
                           int power)
{
    pooled_t p = pool(film);
    for (int c = 0; c < 3; ++c) {
        SKIN_NOTE("%s, channel %d: %.5f ± %.5f, expected %.5f, difference %+.2fσ, σ %.3f %%", what, c, p.mean[c],
                  p.err[c], expected[c], (p.mean[c] - expected[c]) / p.err[c], 100.0 * p.err[c] / expected[c]);
        SKIN_CHECK_NEAR(p.mean[c], expected[c], 4.0 * p.err[c] + slack * expected[c]);
        if (power && spp_divisor() == 1)
            SKIN_CHECK(p.err[c] <= POWER_REL * expected[c]);
    }
}

/* Two independent films' pooled means within 4σ; with power, σ at most POWER_REL of b's. */
static void check_same(const char *what, const skin_film_t *a, const skin_film_t *b, int power)
{
    pooled_t pa = pool(a), pb = pool(b);
    for (int c = 0; c < 3; ++c) {
        double sigma = sqrt(pa.err[c] * pa.err[c] + pb.err[c] * pb.err[c]);
        SKIN_NOTE("%s, channel %d: %.5f ± %.5f vs %.5f ± %.5f, difference %+.2fσ, σ %.3f %%", what, c, pa.mean[c],
                  pa.err[c], pb.mean[c], pb.err[c], (pa.mean[c] - pb.mean[c]) / sigma, 100.0 * sigma / pb.mean[c]);
        SKIN_CHECK_NEAR(pa.mean[c], pb.mean[c], 4.0 * sigma);
        if (power && spp_divisor() == 1)
            SKIN_CHECK(sigma <= POWER_REL * pb.mean[c]);
    }
}

/* Mean over pixels and channels of the variance of the pixel mean, times the sample count. */
static double sample_variance(const skin_film_t *film)
{
    double sum = 0.0;
    for (int y = film->crop.y0; y < film->crop.y1; ++y)
        for (int x = film->crop.x0; x < film->crop.x1; ++x) {
            skin_film_estimate_t e;
            skin_film_estimate(film, x, y, &e);
            sum += (e.variance[0] + e.variance[1] + e.variance[2]) * e.samples;
        }
    return sum / (3.0 * film->width * film->height);
}

/* ---------------------------------------------------------------- maps written here */

/* An RGB EXR of w × h whose row y (0: the top) is rgb(y); returns 1 written. */
static int write_rows(const char *path, int w, int h, void (*rgb)(int y, int h, float out[3]))
{
    skin_context_t ctx = {0};
    skin_image_t img = {0};
    const char *names[3] = {"R", "G", "B"};
    if (skin_image_create(&ctx, &img, w, h, 3, names) != SKIN_OK)
        return 0;
    for (int y = 0; y < h; ++y) {
        float v[3];
        rgb(y, h, v);
        for (int x = 0; x < w; ++x)
            memcpy(skin_image_pixel(&img, x, y), v, sizeof v);
    }
    int ok = skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_OK;
    skin_image_destroy(&img);
    return ok;
}

static const float UNIFORM_SKY[3] = {0.8f, 0.6f, 0.4f};

static void uniform_rows(int y, int h, float out[3])
{
    (void)y, (void)h;
    memcpy(out, UNIFORM_SKY, sizeof UNIFORM_SKY);
}

/* Upper half: R falls from the zenith to the horizon, B rises, G is flat; lower half 6 (a
 * plane that saw it, a map read upside down, would be far too bright). */
static void latitude_rows(int y, int h, float out[3])
{
    double t = (y + 0.5) / (0.5 * h); /* 0 at the zenith, 1 at the horizon */
    if (y >= h / 2) {
        out[0] = out[1] = out[2] = 6.0f;
        return;
    }
    out[0] = (float)(2.0 - 1.5 * t);
    out[1] = 0.7f;
    out[2] = (float)(0.2 + 1.8 * t * t);
}

static void flat_normal_rows(int y, int h, float out[3])
{
    (void)y, (void)h;
    out[0] = 0.5f, out[1] = 0.5f, out[2] = 1.0f;
}

/* Tangent-space (0, sin 30°, cos 30°): tilted towards +v, stored as (n + 1) / 2. */
static void tilted_normal_rows(int y, int h, float out[3])
{
    (void)y, (void)h;
    out[0] = 0.5f, out[1] = (float)(0.5 + 0.5 * sin(PI / 6.0)), out[2] = (float)(0.5 + 0.5 * cos(PI / 6.0));
}

/* ---------------------------------------------------------------- scenes */

/* A diffuse sphere filling the frame (fov 12 at distance 5: the corners see 0.74 of the
 * radius). Lights, albedo, spp, seed, rr_depth. 128 latitude bands: the shading normals
 * stay within 1.4° of the facets', which loses well under 0.1 % of the sky. */
#define DIFFUSE_SPHERE                                                                                              \
    "{\"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"fov\": 12, \"resolution\": [16, 16]},"                   \
    " \"lights\": [%s],"                                                                                            \
    " \"objects\": [{\"type\": \"diffuse\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 128}," \
    "   \"albedo\": [%s]}],"                                                                                        \
    " \"integrator\": {\"spp\": %d, \"seed\": %d, \"rr_depth\": %d}}"

/* The top face (y = 0) of a large box seen straight down by an orthographic camera 2 units
 * wide: every pixel sees the face, nothing stands above it. Lights, albedo, spp, seed. */
#define DIFFUSE_PLANE                                                                                               \
    "{\"camera\": {\"type\": \"orthographic\", \"from\": [0, 10, 0], \"to\": [0, 0, 0], \"up\": [0, 0, -1],"         \
    "   \"width\": 2, \"resolution\": [8, 8]},"                                                                     \
    " \"lights\": [%s],"                                                                                            \
    " \"objects\": [{\"type\": \"diffuse\", \"box\": {\"min\": [-50, -1, -50], \"max\": [50, 0, 50]},"                \
    "   \"albedo\": [%s]}],"                                                                                        \
    " \"integrator\": {\"spp\": %d, \"seed\": %d}}"

static const double ALBEDO[3] = {0.7, 0.5, 0.3};
#define ALBEDO_TEXT "0.7, 0.5, 0.3"

static void test_environment_uniform(void)
{
    char map[1024], lights[1200], json[4096];
    skin_fixture_tmp_path(map, sizeof map, "an_uniform_sky.exr");
    if (!SKIN_CHECK(write_rows(map, 32, 16, uniform_rows)))
        return;
    snprintf(lights, sizeof lights, "{\"type\": \"environment\", \"file\": \"%s\"}", map);
    snprintf(json, sizeof json, DIFFUSE_SPHERE, lights, ALBEDO_TEXT, spp(64), 1, 8);
    skin_film_t *film = render(json, NULL);
    if (film) {
        double expected[3];
        for (int c = 0; c < 3; ++c)
            expected[c] = ALBEDO[c] * UNIFORM_SKY[c];
        check_expected("diffuse sphere, uniform environment map", film, expected, 0.001, 1);
    }
    skin_film_destroy(&film);
    const char *names[] = {"an_uniform_sky.exr"};
    skin_fixture_tmp_remove(names, 1);
}

static void test_environment_latitude(void)
{
    char map[1024], lights[1200], json[4096];
    const int w = 16, h = 32;
    skin_fixture_tmp_path(map, sizeof map, "an_latitude_sky.exr");
    if (!SKIN_CHECK(write_rows(map, w, h, latitude_rows)))
        return;
    /* E / π = Σ over the upper rows of L_row (sin² θ1 − sin² θ0), θ = π y / h. */
    double expected[3] = {0, 0, 0};
    for (int y = 0; y < h / 2; ++y) {
        float v[3];
        latitude_rows(y, h, v);
        double s0 = sin(PI * y / h), s1 = sin(PI * (y + 1) / h);
        for (int c = 0; c < 3; ++c)
            expected[c] += v[c] * (s1 * s1 - s0 * s0);
    }
    for (int c = 0; c < 3; ++c)
        expected[c] *= ALBEDO[c];
    snprintf(lights, sizeof lights, "{\"type\": \"environment\", \"file\": \"%s\", \"rotation\": 37}", map);
    snprintf(json, sizeof json, DIFFUSE_PLANE, lights, ALBEDO_TEXT, spp(256), 2);
    skin_film_t *film = render(json, NULL);
    if (film)
        check_expected("diffuse plane, latitude map (rotated 37°)", film, expected, 0.0, 1);
    skin_film_destroy(&film);
    const char *names[] = {"an_latitude_sky.exr"};
    skin_fixture_tmp_remove(names, 1);
}

static void test_point_and_directional(void)
{
    /* A point light of intensity I at height h above the centre: E = I h / (h² + r²)^1.5 on the
     * plane, averaged here over the 2 × 2 frame (midpoint rule, 400² cells: well under 1e-4). */
    const double height = 1.5, intensity[3] = {4.0, 3.0, 2.0};
    double mean_e = 0.0;
    const int n = 400;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            double x = -1.0 + 2.0 * (i + 0.5) / n, z = -1.0 + 2.0 * (j + 0.5) / n, d2 = height * height + x * x + z * z;
            mean_e += height / (d2 * sqrt(d2));
        }
    mean_e /= (double)n * n;
    char json[4096], lights[512];
    snprintf(lights, sizeof lights, "{\"type\": \"point\", \"position\": [0, %g, 0], \"intensity\": [%g, %g, %g]}",
             height, intensity[0], intensity[1], intensity[2]);
    snprintf(json, sizeof json, DIFFUSE_PLANE, lights, ALBEDO_TEXT, spp(16), 3);
    skin_film_t *film = render(json, NULL);
    if (film) {
        double expected[3];
        for (int c = 0; c < 3; ++c)
            expected[c] = ALBEDO[c] / PI * intensity[c] * mean_e;
        check_expected("diffuse plane, point light", film, expected, 0.0, 1);
    }
    skin_film_destroy(&film);
    /* A directional light travelling along (1, -2, 0.5) / |.|: cos θ = 2 / sqrt(5.25). */
    const double irradiance[3] = {3.0, 2.0, 1.0}, cos_theta = 2.0 / sqrt(5.25);
    snprintf(lights, sizeof lights,
             "{\"type\": \"directional\", \"direction\": [1, -2, 0.5], \"irradiance\": [%g, %g, %g]}", irradiance[0],
             irradiance[1], irradiance[2]);
    snprintf(json, sizeof json, DIFFUSE_PLANE, lights, ALBEDO_TEXT, spp(4), 4);
    film = render(json, NULL);
    if (film) {
        double expected[3];
        for (int c = 0; c < 3; ++c)
            expected[c] = ALBEDO[c] / PI * irradiance[c] * cos_theta;
        check_expected("diffuse plane, directional light", film, expected, 1e-5, 0);
    }
    skin_film_destroy(&film);
}

/* ---------------------------------------------------------------- normal maps */

/* A homogeneous skin sphere filling the frame under a sky and a sun; the normal_map key
 * (with its comma) or "", spp, seed. */
#define SKIN_SPHERE                                                                                                 \
    "{\"unit_mm\": 10, \"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"fov\": 12, \"resolution\": [16, 16]},"  \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [0.5, 0.5, 0.5]},"                                       \
    "   {\"type\": \"directional\", \"direction\": [-0.4, -0.5, -1], \"irradiance\": [2, 2, 2]}],"                  \
    " \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 64},"   \
    "   %s \"roughness\": 0.9, \"melanin\": 0.05, \"blend\": 0.6, \"hemoglobin\": 0.03}],"                          \
    " \"integrator\": {\"spp\": %d, \"seed\": %d}}"

static double angle_between(const double a[3], const double b[3])
{
    double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    double la = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), lb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    return acos(fmax(-1.0, fmin(1.0, dot / (la * lb))));
}

static void test_normal_map(void)
{
    char flat[1024], tilted[1024], key[2300], json[4096];
    skin_fixture_tmp_path(flat, sizeof flat, "an_flat_normal.exr");
    skin_fixture_tmp_path(tilted, sizeof tilted, "an_tilted_normal.exr");
    if (!SKIN_CHECK(write_rows(flat, 8, 8, flat_normal_rows)) ||
        !SKIN_CHECK(write_rows(tilted, 8, 8, tilted_normal_rows)))
        return;
    int n = spp(240);
    snprintf(json, sizeof json, SKIN_SPHERE, "", n, 1);
    skin_film_t *none = render(json, NULL);
    snprintf(key, sizeof key, "\"normal_map\": \"%s\",", flat);
    snprintf(json, sizeof json, SKIN_SPHERE, key, n, 2);
    skin_film_t *with_flat = render(json, NULL);
    /* 4 spp of the flat and the tilted map with one seed: the same camera samples, so the
     * same first hits (the normal AOV is the pixel mean of their normals). */
    snprintf(key, sizeof key, "\"normal_map\": \"%s\",", flat);
    snprintf(json, sizeof json, SKIN_SPHERE, key, 4, 3);
    skin_film_t *flat_4 = render(json, NULL);
    snprintf(key, sizeof key, "\"normal_map\": \"%s\",", tilted);
    snprintf(json, sizeof json, SKIN_SPHERE, key, 4, 3);
    skin_film_t *with_tilt = render(json, NULL);
    if (none && with_flat && flat_4 && with_tilt) {
        check_same("flat normal map vs none", with_flat, none, 1);
        /* The tilted map turns every first-hit normal by 30°. */
        double worst = 0.0, lift = 0.0;
        int centre = 0;
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 16; ++x) {
                skin_film_estimate_t a, b;
                skin_film_estimate(flat_4, x, y, &a);
                skin_film_estimate(with_tilt, x, y, &b);
                worst = fmax(worst, fabs(angle_between(a.normal, b.normal) - PI / 6.0));
                if (x >= 6 && x < 10 && y >= 6 && y < 10) {
                    lift += b.normal[1] / sqrt(b.normal[0] * b.normal[0] + b.normal[1] * b.normal[1] +
                                               b.normal[2] * b.normal[2]);
                    centre++;
                }
            }
        lift /= centre;
        SKIN_NOTE("tilted normal map: worst |angle - 30°| %.3f°, mean normal y at the centre %.4f (sin 30° = 0.5)",
                  worst * 180.0 / PI, lift);
        SKIN_CHECK(worst < 0.5 * PI / 180.0);
        SKIN_CHECK_NEAR(lift, 0.5, 0.03); /* the centre's own normal has |y| < 0.02 */
    }
    skin_film_destroy(&none);
    skin_film_destroy(&with_flat);
    skin_film_destroy(&flat_4);
    skin_film_destroy(&with_tilt);
    const char *names[] = {"an_flat_normal.exr", "an_tilted_normal.exr"};
    skin_fixture_tmp_remove(names, 2);
}

/* ---------------------------------------------------------------- Russian roulette */

static void test_roulette_diffuse(void)
{
    char json[4096];
    const char *sky = "{\"type\": \"background\", \"radiance\": [1, 1, 1]}";
    snprintf(json, sizeof json, DIFFUSE_SPHERE, sky, ALBEDO_TEXT, spp(64), 5, 1);
    skin_film_t *roulette = render(json, NULL);
    snprintf(json, sizeof json, DIFFUSE_SPHERE, sky, ALBEDO_TEXT, spp(16), 6, 100);
    skin_film_t *plain = render(json, NULL);
    if (roulette && plain) {
        check_expected("diffuse sphere under a sky, roulette from the first bounce", roulette, ALBEDO, 0.001, 1);
        double ratio = sample_variance(roulette) / sample_variance(plain);
        SKIN_NOTE("per-sample variance with roulette / without: %.2f", ratio);
        SKIN_CHECK(ratio > 2.0); /* paths end at the first bounce with probability 1 - q */
    }
    skin_film_destroy(&roulette);
    skin_film_destroy(&plain);
}

/* An index-matched skin sphere of grey scattering with absorption (single-scattering albedo
 * 0.9 in the epidermis, 0.95 in the dermis) under a sky; rr_depth, spp, seed. */
#define ABSORBING_SKIN                                                                                              \
    "{\"unit_mm\": 10, \"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"fov\": 12, \"resolution\": [12, 12]},"  \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]}],"                                            \
    " \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 32},"   \
    "   \"ior\": 1.0, \"thickness_mm\": 0.5, \"mu_a_epidermis\": [0.3, 0.4, 0.5], \"mu_s_epidermis\": [3, 3, 3],"      \
    "   \"mu_a_dermis\": [0.05, 0.08, 0.1], \"mu_s_dermis\": [1.5, 1.5, 1.5]}],"                                     \
    " \"integrator\": {\"spp\": %d, \"seed\": %d, \"rr_depth\": %d}}"

static void test_roulette_skin(void)
{
    char json[4096];
    skin_render_summary_t s_rr, s_plain;
    snprintf(json, sizeof json, ABSORBING_SKIN, spp(448), 7, 1);
    skin_film_t *roulette = render(json, &s_rr);
    snprintf(json, sizeof json, ABSORBING_SKIN, spp(192), 8, 100000);
    skin_film_t *plain = render(json, &s_plain);
    if (roulette && plain) {
        check_same("absorbing skin, roulette from the first bounce vs none", roulette, plain, 1);
        double per_rr = (double)s_rr.stats.volume_events / (double)s_rr.stats.paths;
        double per_plain = (double)s_plain.stats.volume_events / (double)s_plain.stats.paths;
        SKIN_NOTE("scattering events per path: roulette %.1f, none %.1f", per_rr, per_plain);
        SKIN_CHECK(per_rr < 0.9 * per_plain); /* roulette ended paths early (measured 0.71x; millions of paths) */
    }
    skin_film_destroy(&roulette);
    skin_film_destroy(&plain);
}

/* ---------------------------------------------------------------- the hero estimator */

/* test_render.c's furnace: a non-absorbing skin sphere (rough ior 1.4) under a white sky. */
#define HERO_FURNACE                                                                                                \
    "{\"unit_mm\": 10, \"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"fov\": 12, \"resolution\": [12, 12]},"  \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]}],"                                            \
    " \"objects\": [{\"type\": \"skin\", \"sphere\": {\"center\": [0, 0, 0], \"radius\": 1, \"subdivisions\": 32},"   \
    "   \"ior\": 1.4, \"roughness\": %s, \"thickness_mm\": 0.5,"                                                      \
    "   \"mu_a_epidermis\": [0, 0, 0], \"mu_s_epidermis\": %s, \"mu_a_dermis\": [0, 0, 0], \"mu_s_dermis\": %s}],"     \
    " \"integrator\": {\"spp\": %d, \"seed\": 9, \"estimator\": \"hero\"}}"

static void test_hero_furnace(void)
{
    char json[4096];
    const double one[3] = {1.0, 1.0, 1.0};
    /* Grey scattering on a smooth interface: every hero path returns exactly the sky. */
    snprintf(json, sizeof json, HERO_FURNACE, "0", "[3, 3, 3]", "[1.5, 1.5, 1.5]", 4);
    skin_film_t *film = render(json, NULL);
    if (film) {
        double worst = 0.0;
        for (int y = 0; y < 12; ++y)
            for (int x = 0; x < 12; ++x) {
                skin_film_estimate_t e;
                skin_film_estimate(film, x, y, &e);
                for (int c = 0; c < 3; ++c)
                    worst = fmax(worst, fabs(e.beauty[c] - 1.0));
            }
        SKIN_NOTE("hero, grey furnace: worst pixel |L - 1| %.2e", worst);
        SKIN_CHECK(worst < 1e-3);
    }
    skin_film_destroy(&film);
    /* Chromatic scattering on the rough interface: the sky on average. */
    snprintf(json, sizeof json, HERO_FURNACE, "0.35", "[2, 3, 4]", "[1, 1.5, 2]", spp(320));
    film = render(json, NULL);
    if (film)
        check_expected("hero, chromatic furnace", film, one, 1e-4, 1);
    skin_film_destroy(&film);
}

int main(void)
{
    SKIN_RUN(test_environment_uniform);
    SKIN_RUN(test_environment_latitude);
    SKIN_RUN(test_point_and_directional);
    SKIN_RUN(test_normal_map);
    SKIN_RUN(test_roulette_diffuse);
    SKIN_RUN(test_roulette_skin);
    SKIN_RUN(test_hero_furnace);
    return skin_test_finish();
}
